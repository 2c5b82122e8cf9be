"""What the toolbox's stage-wise solvers (``ocp.sqp_riccati``, ``ocp.fddp``) take: one phase
of multiple shooting with an explicit step, and the NLP's node states and interval controls
(``NodeLayout``). Imports nothing heavy (no QP engines), so that ``ocp.fddp`` builds fast."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ocp.errors import InvalidInputError, UnknownNameError
from ocp.transcription.shooting import MultipleShooting


def check_supported(problem: Any, transcription: Any, multiphase: bool,
                    solver: str = "riccati-sqp") -> None:
    """Refuse what a stage-wise solver (``solver``: riccati-sqp, fddp) does not solve, naming
    what it does."""
    what = (f"solver={solver!r} solves single-phase OCPs with a fixed T, "
            "MultipleShooting with an explicit integrator, a numeric initial state, no soft "
            "constraints and no input-rate terms")
    if multiphase:
        raise InvalidInputError(f"{what}: got a MultiPhaseOCP")
    if not isinstance(transcription, MultipleShooting):
        raise InvalidInputError(f"{what}: got the transcription {transcription!r}")
    if transcription.integrator == "cvodes":
        raise InvalidInputError(f"{what}: got integrator='cvodes' (no expression per interval)")
    if transcription.implicit and transcription.newton_iterations is None:
        raise InvalidInputError(f"{what}: got {transcription!r}, whose implicit stage "
                                "equations are NLP variables; pass newton_iterations=k (the "
                                "Newton solve unrolled into each interval) or an explicit "
                                "integrator")
    if problem.free_time is not None:
        raise InvalidInputError(f"{what}: got a free final time")
    if np.isnan(problem.x_initial).any():
        raise InvalidInputError(f"{what}: the initial state has free entries "
                                f"{problem.x_initial.tolist()} (NaN) or is an expression")
    soft = [c.name for c in list(problem.path) + list(problem.boundary) if c.soft is not None]
    if soft:
        raise InvalidInputError(f"{what}: got the soft constraints {soft}")
    if problem.rate is not None:
        raise InvalidInputError(f"{what}: got input-rate terms (OCP.rate_bounds / rate_cost)")


@dataclass
class NodeLayout:
    """Where a shooting NLP keeps its node states and interval controls (``OCPSolver.indices``
    of phase 0): physical x_k = w[xi[k]] * x_scale, u_k = w[ui[k]] * u_scale."""

    xi: np.ndarray
    ui: np.ndarray
    x_scale: np.ndarray
    u_scale: np.ndarray
    n_w: int

    def split(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(states (N+1, nx), controls (N, nu)) of the NLP point ``w``."""
        return w[self.xi] * self.x_scale, w[self.ui] * self.u_scale

    def join(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The NLP point of states ``x`` and controls ``u``."""
        w = np.zeros(self.n_w)
        w[self.xi], w[self.ui] = x / self.x_scale, u / self.u_scale
        return w


def node_layout(ocp_solver: Any, N: int, solver: str) -> NodeLayout:
    """The ``NodeLayout`` of ``ocp_solver``'s NLP, or ``InvalidInputError`` (naming
    ``solver``) when its variables are not exactly the node states and N interval controls."""
    idx = ocp_solver.indices()
    layout = NodeLayout(idx["x"], idx["u"], idx["x_scale"], idx["u_scale"],
                        int(ocp_solver.n_w))
    if layout.n_w != layout.xi.size + layout.ui.size or layout.ui.shape[0] != N:
        raise InvalidInputError(f"solver={solver!r}: expected an NLP of node states and "
                                f"interval controls ({layout.xi.size + layout.ui.size} "
                                f"variables), got {layout.n_w}")
    return layout


def check_options(options: Any, allowed: tuple[str, ...], solver: str) -> None:
    """``UnknownNameError`` naming the options of ``solver`` not in ``allowed``."""
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise UnknownNameError(f"solver={solver!r}: unknown options {unknown}; expected some "
                               f"of {list(allowed)}")
