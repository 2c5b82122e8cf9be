"""Exceptions raised by ``models`` (re-exported from the toolbox's single tree)."""

from solvers.errors import (
    DimensionError,
    InvalidInputError,
    NonFiniteError,
    SimulationError,
    SolverError,
    ToolboxError,
    UnknownNameError,
)

__all__ = ["DimensionError", "InvalidInputError", "NonFiniteError", "SimulationError",
           "SolverError", "ToolboxError", "UnknownNameError"]
