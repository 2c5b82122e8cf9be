"""The pieces an ``OCP`` statement is made of: a free duration, constraints with their
planning margins and softening, the parsing of relations (``a <= b``, chained
``lb <= (e <= ub)``), and the vector checks they share."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ocp.errors import DimensionError, InvalidInputError
from solvers.checks import vector


@dataclass(frozen=True)
class FreeTime:
    """A free duration T (s) with bounds and an initial guess."""

    guess: float
    lb: float = 0.0
    ub: float = np.inf

    def __post_init__(self) -> None:
        for name in ("guess", "lb", "ub"):        # numbers (ub may be inf), not text or arrays
            vector(getattr(self, name), 1, f"FreeTime.{name}", broadcast=False)
        if not (np.isfinite(self.guess) and self.guess > 0):
            raise InvalidInputError(f"FreeTime.guess: expected a positive duration in s, "
                                    f"got {self.guess}")
        if self.lb < 0 or self.lb > self.ub:
            raise InvalidInputError(f"FreeTime: expected 0 <= lb <= ub, got lb={self.lb}, "
                                    f"ub={self.ub}")
        if not self.lb <= self.guess <= self.ub:
            raise InvalidInputError(f"FreeTime.guess: expected within [{self.lb}, {self.ub}], "
                                    f"got {self.guess}")


SOFT_KINDS = ("l1", "l2")
"""Soft constraint penalties: weight * s (exact penalty) or weight * s² (quadratic)."""


@dataclass(frozen=True)
class Constraint:
    """lb <= expr <= ub (SX column); lb, ub as the NLP imposes them: tightened by margin.

    ``soft`` (None, ``"l1"`` or ``"l2"``): the NLP imposes lb - s <= expr <= ub + s with a
    slack s >= 0 per component (per node for a path constraint) and adds ``weight`` * s
    (L1) or ``weight`` * s² (L2) to the cost.
    """

    name: str
    expr: ca.SX
    lb: np.ndarray
    ub: np.ndarray
    margin: np.ndarray | None = None
    soft: str | None = None
    weight: float = 1e3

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


def soft_option(soft: Any, weight: Any, what: str) -> tuple[str | None, float]:
    """Checked ``soft`` (None, "l1", "l2") and ``weight`` (> 0, finite)."""
    if soft is not None and soft not in SOFT_KINDS:
        raise InvalidInputError(f"{what}: soft expected None, 'l1' or 'l2', got {soft!r}")
    try:
        w = float(weight)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{what}: weight expected a positive number, got "
                                f"{weight!r}") from exc
    if not (np.isfinite(w) and w > 0):
        raise InvalidInputError(f"{what}: weight expected a positive finite number, got {w}")
    return soft, w


def _constant(e: ca.SX) -> float | None:
    return float(ca.DM(e)) if e.is_constant() else None


def _one_relation(r: ca.SX, i: int) -> list[tuple[ca.SX, float, float]]:
    """Rows (expr, lb, ub) of one scalar relation: a == b, a <= b (< alike), or a chain
    lb <= (e <= ub) / (lb <= e) <= ub as CasADi nests it."""
    if r.is_op(ca.OP_EQ):
        return [(r.dep(0) - r.dep(1), 0.0, 0.0)]
    if not (r.is_op(ca.OP_LE) or r.is_op(ca.OP_LT)):
        raise InvalidInputError(f"subject_to: expected a relation built with <=, >= or == "
                                f"(entry {i} is not one: {r})")
    a, b = r.dep(0), r.dep(1)
    nested = [d for d in (a, b) if d.is_op(ca.OP_LE) or d.is_op(ca.OP_LT) or d.is_op(ca.OP_EQ)]
    if nested:
        inner = nested[0]
        if len(nested) > 1 or inner.is_op(ca.OP_EQ) or any(
                d.is_op(ca.OP_LE) or d.is_op(ca.OP_LT) or d.is_op(ca.OP_EQ)
                for d in (inner.dep(0), inner.dep(1))):
            raise InvalidInputError(f"subject_to: entry {i} ({r}) is not a chain lb <= e <= ub "
                                    "of three terms; write ocp.bounded(lb, expr, ub)")
        low, mid, high = (a, inner.dep(0), inner.dep(1)) if inner is b else \
            (inner.dep(0), inner.dep(1), b)
        lo, hi = _constant(low), _constant(high)
        if lo is not None and hi is not None and mid.is_constant() is False:
            if lo > hi:
                raise InvalidInputError(f"subject_to: entry {i}: {lo} <= e <= {hi} is empty")
            return [(mid, lo, hi)]
        return _pair(low, mid) + _pair(mid, high)
    return _pair(a, b)


def _pair(a: ca.SX, b: ca.SX) -> list[tuple[ca.SX, float, float]]:
    """a <= b as one row with the constant side as the bound."""
    lo, hi = _constant(a), _constant(b)
    if lo is not None and hi is None:
        return [(b, lo, np.inf)]
    if hi is not None and lo is None:
        return [(a, -np.inf, hi)]
    return [(a - b, -np.inf, 0.0)]


def parse_relation(relation: Any) -> tuple[ca.SX, np.ndarray, np.ndarray]:
    """(expr, lb, ub) of an element-wise relation (``a <= b``, ``a >= b``, ``a == b`` or a
    chain ``lb <= (e <= ub)``), refused with ``InvalidInputError`` when it is none of them.

    Python evaluates ``lb <= e <= ub`` as ``(lb <= e) and (e <= ub)``, which CasADi refuses
    (a symbolic truth value) before any function sees it: write ``lb <= (e <= ub)`` or
    ``ocp.bounded(lb, e, ub)``."""
    if not isinstance(relation, ca.SX):
        raise InvalidInputError(f"subject_to: expected a relation like ocp.x[0] <= 1 (an SX), "
                                f"got {type(relation).__name__}; for lb <= e <= ub write "
                                "lb <= (e <= ub) or use ocp.bounded(lb, expr, ub)")
    rel = ca.vec(relation)
    rows = [row for i in range(rel.numel()) for row in _one_relation(rel[i], i)]
    if not rows:
        raise InvalidInputError("subject_to: the relation has no entries")
    return (ca.vertcat(*[e for e, _, _ in rows]), np.array([lo for _, lo, _ in rows]),
            np.array([hi for _, _, hi in rows]))
