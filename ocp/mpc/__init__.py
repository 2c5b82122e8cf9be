"""Model predictive control on an ``OCP``: the controller, its engines, the closed loop.

    controller        ``MPC`` (construction, step / prepare / feedback, plan, prediction),
                      ``StepInfo``
    options           the construction options' checks (a solver option of another scheme is
                      refused), ``SCHEMES``, ``MPC_QP_SOLVERS``
    inputs            the reference along the horizon and the stage parameters of a step
    stages            the stage Functions the QP builders need, from the OCP and its
                      transcription (through ``ocp.transcription.stages``)
    engine_gn         the Gauss-Newton engines' core: RTI / SQP, QP fallback, dual shift
    engine_condensed  the condensed QP engine (``condensed``: the QP in the controls, dense)
    engine_sparse     the sparse QP engine (``sparse``: the stage-structured QP)
    engine_nlp        the transcription's own NLP as an engine (any transcription)
    health            the step checks (QP data, plan re-simulation, fallback), ``StepChecks``
    scaling           the QP scales: ``OCP.scale`` completed from bounds and nominal values
    closed_loop       ``closed_loop`` against a plant, ``ClosedLoopLog``
"""

import importlib
from typing import TYPE_CHECKING, Any

from ocp.mpc.closed_loop import ClosedLoopLog, closed_loop

if TYPE_CHECKING:
    from ocp.mpc.controller import MPC, StepInfo
    from ocp.mpc.health import StepChecks

_LAZY = {"MPC": "ocp.mpc.controller", "StepInfo": "ocp.mpc.controller",
         "StepChecks": "ocp.mpc.health"}
"""Names imported on first use (PEP 562): the controller loads every QP engine (scipy.sparse),
which ``ocp.mpc.stages`` / ``ocp.mpc.inputs`` users (``ocp.fddp``) need not."""


def __getattr__(name: str) -> Any:
    """A lazy name of ``_LAZY``: its module imported on first use and the name kept here."""
    if name not in _LAZY:
        raise AttributeError(f"module 'ocp.mpc' has no attribute {name!r}")
    value = getattr(importlib.import_module(_LAZY[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = ["MPC", "StepInfo", "StepChecks", "ClosedLoopLog", "closed_loop"]
