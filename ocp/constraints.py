"""The pieces an ``OCP`` statement is made of: a free duration, constraints with their
planning margins, and the vector checks they share."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ocp.errors import DimensionError, InvalidInputError


@dataclass(frozen=True)
class FreeTime:
    """A free duration T (s) with bounds and an initial guess."""

    guess: float
    lb: float = 0.0
    ub: float = np.inf

    def __post_init__(self) -> None:
        if not (np.isfinite(self.guess) and self.guess > 0):
            raise InvalidInputError(f"FreeTime.guess: expected a positive duration in s, "
                                    f"got {self.guess}")
        if self.lb < 0 or self.lb > self.ub:
            raise InvalidInputError(f"FreeTime: expected 0 <= lb <= ub, got lb={self.lb}, "
                                    f"ub={self.ub}")
        if not self.lb <= self.guess <= self.ub:
            raise InvalidInputError(f"FreeTime.guess: expected within [{self.lb}, {self.ub}], "
                                    f"got {self.guess}")


@dataclass(frozen=True)
class Constraint:
    """lb <= expr <= ub (SX column); lb, ub as the NLP imposes them: tightened by margin."""

    name: str
    expr: ca.SX
    lb: np.ndarray
    ub: np.ndarray
    margin: np.ndarray | None = None

    @property
    def true_lb(self) -> np.ndarray:
        """lb - margin: the bound validation checks."""
        return self.lb if self.margin is None else self.lb - self.margin

    @property
    def true_ub(self) -> np.ndarray:
        """ub + margin."""
        return self.ub if self.margin is None else self.ub + self.margin

    @property
    def n(self) -> int:
        """Number of components."""
        return int(self.expr.numel())


def _float_vector(value: Any, n: int, what: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{what}: expected {n} numbers, got {value!r}") from exc
    if arr.size == 1 and n != 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape != (n,):
        raise DimensionError(f"{what}: expected {n} values, got shape {arr.shape}")
    return arr


def _margin(value: Any, n: int, lb: np.ndarray, ub: np.ndarray, what: str) -> np.ndarray:
    """A margin vector (n,) >= 0, finite, that leaves lb + m <= ub - m."""
    m = _float_vector(value, n, f"{what} margin")
    bad = np.flatnonzero(~np.isfinite(m) | (m < 0) | (lb + m > ub - m))
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(f"{what}: margin expected finite, >= 0 and leaving part of "
                                f"[{lb[i]}, {ub[i]}], got {m[i]}")
    return m
