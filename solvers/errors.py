"""The toolbox's exception tree, shared by ``models``, ``solvers`` and ``ocp``.

It lives in ``solvers`` because ``solvers`` imports nothing of the toolbox, so every
package may import it without breaking the one-way import rule.
"""

from __future__ import annotations

from typing import Any


class ToolboxError(Exception):
    """Root of every exception the toolbox raises on purpose."""


class InvalidInputError(ToolboxError, ValueError):
    """An argument has the wrong value, type or content."""


class DimensionError(InvalidInputError):
    """An array has the wrong shape: the message names the expected and the given shape."""


class UnknownNameError(InvalidInputError):
    """A state, control, parameter, frame or option name is not known."""


class NonFiniteError(InvalidInputError):
    """An input contains NaN or infinity."""


class SolverError(ToolboxError, RuntimeError):
    """A numerical solver failed. Carries the solver's status and statistics.

    Attributes:
        status: the solver's own return status string.
        stats: the solver's statistics dictionary (iterations, timings, ...).
        hint: a human-readable guess at the cause, or ``""``.
    """

    def __init__(self, message: str, status: str = "", stats: dict[str, Any] | None = None,
                 hint: str = "") -> None:
        self.status = status
        self.stats = dict(stats or {})
        self.hint = hint
        full = message
        if status:
            full += f" (status: {status})"
        iters = self.stats.get("iter_count")
        if iters is not None:
            full += f" after {iters} iterations"
        if hint:
            full += f". Hint: {hint}"
        super().__init__(full)


class InfeasibleError(SolverError):
    """The solver reports the problem as (locally) infeasible."""


class ConflictingBoundsError(SolverError, InvalidInputError):
    """Bounds that no point can satisfy (lb > ub, or a fixed value outside its bounds),
    found before solving: bad input (a ValueError) reported like a failed solve (a
    RuntimeError with ``status == "conflicting_bounds"``), so either ``except`` catches it."""


class SimulationError(ToolboxError, RuntimeError):
    """A time integration failed: CVODES/IDAS or a rootfinder gave up, or a state became
    non-finite (stiffness, blow-up, a singular model)."""


class ValidationError(ToolboxError, RuntimeError):
    """A result failed its validation by simulation and the caller asked for it to raise."""
