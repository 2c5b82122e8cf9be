"""Optimal control problems built from ``models`` and solved with ``solvers``."""

from ocp import plot  # registers Trajectory.plot; matplotlib is imported only when drawing
from ocp.batch import BatchResult, closed_loop_many, grid, monte_carlo, solve_many
from ocp.errors import (
    DimensionError,
    InfeasibleError,
    InvalidInputError,
    NonFiniteError,
    SolverError,
    ToolboxError,
    UnknownNameError,
    ValidationError,
)
from ocp.estimation import (
    EKF,
    MHE,
    Measurement,
    augment,
    fit_parameters,
    offset_free_loop,
)
from ocp.mpc import MPC, ClosedLoopLog, StepInfo, closed_loop
from ocp.multistage import MultiStageMPC
from ocp.phases import Link, MultiPhaseOCP, MultiPhaseSolution
from ocp.polynomial import PiecewisePolynomial
from ocp.problem import OCP, FreeTime
from ocp.solve import OCPSolver, solve
from ocp.timing import TimingInfeasibleError, TimingResult, parametrize, time_optimal
from ocp.timing.paths import FunctionPath, SplinePath
from ocp.timing.tracking import TrackingReport, validate_tracking
from ocp.trajectory import PathConstraint, Trajectory
from ocp.transcription import Collocation, HermiteSimpson, MultipleShooting, Trapezoidal
from ocp.validate import ValidationReport, validate

__all__ = ["DimensionError", "InfeasibleError", "InvalidInputError", "NonFiniteError",
           "SolverError", "ToolboxError", "UnknownNameError", "ValidationError"]
__all__ += ["PathConstraint", "PiecewisePolynomial", "Trajectory", "ValidationReport", "validate",
            "plot"]
__all__ += ["OCP", "FreeTime", "Collocation", "HermiteSimpson", "MultipleShooting",
            "Trapezoidal", "Link", "MultiPhaseOCP", "MultiPhaseSolution", "OCPSolver", "solve"]
__all__ += ["MPC", "StepInfo", "ClosedLoopLog", "closed_loop", "BatchResult", "solve_many",
            "closed_loop_many", "grid", "monte_carlo"]
__all__ += ["FunctionPath", "SplinePath", "TimingInfeasibleError", "TimingResult", "parametrize",
            "time_optimal", "TrackingReport", "validate_tracking"]
__all__ += ["EKF", "MHE", "Measurement", "augment", "fit_parameters", "offset_free_loop",
            "MultiStageMPC"]
