"""Shared pieces of the spatial-maths modules: input coercion for numbers or CasADi symbols,
mixed numpy/CasADi products, sequence and frame names. Conventions: ``models.spatial``."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from models._checks import is_symbolic, numeric_matrix, numeric_vector
from models.errors import DimensionError, InvalidInputError, UnknownNameError

EULER_SEQUENCES: tuple[str, ...] = ("zyz", "zxz", "zyx", "xyz")
"""Supported intrinsic Euler sequences."""

_AXIS = {"x": 0, "y": 1, "z": 2}
_SMALL = 1e-6
"""Below this angle (rad) the 0/0-type coefficients use their Taylor series."""



# ---------------------------------------------------------------------------- helpers
def _mat(rows: list[list[Any]], symbolic: bool) -> Any:
    if symbolic:
        return ca.vertcat(*[ca.horzcat(*r) for r in rows])
    return np.array(rows, dtype=float)


def _col(items: list[Any], symbolic: bool) -> Any:
    if symbolic:
        return ca.vertcat(*items)
    return np.array(items, dtype=float)


def _vec_in(v: Any, n: int, name: str) -> tuple[Any, bool]:
    """(vector, symbolic): a (n, 1) column for symbols, a finite (n,) array for numbers."""
    if is_symbolic(v):
        if v.shape == (1, n):
            v = v.T
        if v.shape != (n, 1):
            raise DimensionError(f"{name}: expected a vector of {n} entries, got shape {v.shape}")
        return v, True
    if isinstance(v, ca.DM):
        v = np.array(v.full())
    return numeric_vector(v, n, name), False


def _mat_in(m: Any, shape: tuple[int, int], name: str) -> tuple[Any, bool]:
    """(matrix, symbolic) of the given shape."""
    if is_symbolic(m):
        if m.shape != shape:
            raise DimensionError(f"{name}: expected shape {shape}, got {m.shape}")
        return m, True
    if isinstance(m, ca.DM):
        m = np.array(m.full())
    return numeric_matrix(m, shape, name), False


def _scalar_in(a: Any, name: str) -> tuple[Any, bool]:
    if is_symbolic(a):
        if a.numel() != 1:
            raise DimensionError(f"{name}: expected a scalar, got shape {a.shape}")
        return a, True
    if isinstance(a, ca.DM):
        a = np.array(a.full())
    return float(numeric_vector(a, 1, name)[0]), False


def _ca(x: Any) -> Any:
    """A CasADi operand (numpy arrays become DM)."""
    return ca.DM(x) if isinstance(x, np.ndarray) else x


def _mm(a: Any, b: Any, sym: bool) -> Any:
    """Matrix product of mixed numpy / CasADi operands."""
    if sym:
        return ca.mtimes(_ca(a), _ca(b))
    return np.asarray(a) @ np.asarray(b)


def _eye(sym: bool) -> Any:
    return ca.DM.eye(3) if sym else np.eye(3)


def _dot3(a: Any, b: Any) -> Any:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross_list(a: Any, b: Any) -> list[Any]:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _inv3(m: Any, sym: bool) -> Any:
    """Closed-form inverse of a 3x3 matrix (adjugate over determinant)."""
    if not sym:
        _refuse_singular(np.linalg.det(m) / max(1.0, float(np.max(np.abs(m)))) ** 3, sym,
                         "the 3x3 rate map")
        return np.linalg.inv(m)
    return ca.inv(m) if isinstance(m, ca.MX) else ca.solve(m, ca.SX.eye(3))


def _seq(seq: str) -> str:
    if not isinstance(seq, str) or seq.lower() not in EULER_SEQUENCES:
        raise UnknownNameError(f"seq: unknown Euler sequence {seq!r}; expected one of "
                               f"{list(EULER_SEQUENCES)} (intrinsic)")
    return seq.lower()


def _frame(frame: str) -> str:
    if frame not in ("world", "body"):
        raise UnknownNameError(f"frame: expected 'world' or 'body', got {frame!r}")
    return frame


_NOT_ROTATION = 1e-6
"""A numeric matrix C with max |CᵀC - I| above this (or det C < 0) is not a rotation."""


def _rotation_in(m: Any, name: str) -> tuple[Any, bool]:
    """(C, symbolic) like ``_mat_in`` (3, 3); a numeric C that is not a rotation is refused."""
    m, sym = _mat_in(m, (3, 3), name)
    if not sym:
        err = float(np.max(np.abs(m.T @ m - np.eye(3))))
        if err > _NOT_ROTATION or np.linalg.det(m) <= 0:
            raise InvalidInputError(
                f"{name}: expected a rotation matrix (orthonormal, det +1), got max|CᵀC - I| = "
                f"{err:.2e}, det = {np.linalg.det(m):.3g}")
    return m, sym


_SINGULAR = 1e-12
"""A numeric pivot below this in magnitude makes an inverse rate map singular: refused."""


def _refuse_singular(pivot: Any, sym: bool, what: str) -> None:
    """Raise ``InvalidInputError`` for a numeric point where ``what`` is singular
    (|pivot| < _SINGULAR); symbols pass (the expression is the caller's to guard)."""
    if not sym and abs(float(pivot)) < _SINGULAR:
        raise InvalidInputError(f"{what} is singular at this point (pivot {float(pivot):.3g});"
                                " choose a point off the singular set")
