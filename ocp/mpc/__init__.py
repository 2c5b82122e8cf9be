"""Model predictive control on an ``OCP``: the controller, its QP/NLP engines, the closed loop.

    controller   ``MPC`` (construction, step / prepare / feedback, plan, prediction), ``StepInfo``
    stages       the stage Functions the QP builders need, from the OCP and its transcription
    condensed    the condensed Gauss-Newton QP (controls only, dense)
    sparse       the stage-structured Gauss-Newton QP (sparse)
    closed_loop  ``closed_loop`` against a plant, ``ClosedLoopLog``
"""

from ocp.mpc.closed_loop import ClosedLoopLog, closed_loop
from ocp.mpc.controller import MPC, StepInfo

__all__ = ["MPC", "StepInfo", "ClosedLoopLog", "closed_loop"]
