"""Symbolic-or-numeric helpers of the model code; the numeric checks are ``solvers.checks``."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from models.errors import DimensionError
from solvers.checks import (
    finite_scalar,
    is_symbolic,
    numeric_matrix,
    numeric_vector,
    ordered_bounds,
    positive,
    time_major,
)

__all__ = ["column", "finite_scalar", "is_symbolic", "numeric_matrix", "numeric_vector",
           "ordered_bounds", "positive", "require_finite", "require_positive", "time_major",
           "to_output"]


def column(value: Any, n: int, name: str) -> Any:
    """A CasADi column of length ``n`` (symbolic kept symbolic, numbers as DM)."""
    if is_symbolic(value):
        v = value
        if v.shape == (1, n):
            v = v.T
        if v.shape != (n, 1):
            raise DimensionError(f"{name}: expected a ({n}, 1) column, got {v.shape}")
        return v
    return ca.DM(numeric_vector(value, n, name))


def to_output(value: Any, symbolic: bool) -> Any:
    """Symbols stay CasADi; numbers become numpy (vectors flattened, matrices kept 2-D)."""
    if symbolic:
        return value
    arr = np.array(ca.DM(value).full())
    if arr.shape[1] == 1:
        return arr[:, 0]
    return arr


def require_positive(where: str, **values: Any) -> None:
    """Each given value (None skipped) must be a finite number > 0 (masses, lengths, radii,
    limits of constructors); the error names ``where`` and the parameter."""
    for key, value in values.items():
        if value is not None:
            positive(value, f"{where}: {key}")


def require_finite(where: str, **values: Any) -> None:
    """Each given value (None skipped) must be a finite number."""
    for key, value in values.items():
        if value is not None:
            finite_scalar(value, f"{where}: {key}")
