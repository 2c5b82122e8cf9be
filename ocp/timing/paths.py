"""Geometric joint paths q(s) with their first and second derivatives.

A path maps a path coordinate s in [s0, s1] (dimensionless) to joint positions q(s) (rad or
m, shape (n,)). Time parametrisation (``ocp.timing``) needs q, q' = dq/ds and q'' = d²q/ds².

* ``SplinePath``: a C2 cubic spline through joint waypoints (``from_waypoints``), end
  conditions selectable (default "not-a-knot", as toppra's ``SplineInterpolator``).
* ``FunctionPath``: any q(s) given as a Python function that works on CasADi symbols (its
  derivatives by automatic differentiation), or as three numeric callables q, q', q''.

Evaluation: ``path.q(s)``, ``path.dq(s)``, ``path.ddq(s)`` return (n,) for a scalar s and
(M, n) for an array of M values; ``path.casadi_function()`` gives s -> (q, q', q'') for symbolic
use (a CasADi SX/MX s gives symbols out through ``path.q(s_sym)`` as well).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

from solvers.checks import float_array, is_symbolic
from solvers.errors import DimensionError, InvalidInputError, NonFiniteError

__all__ = ["SPLINE_END_CONDITIONS", "FunctionPath", "JointPath", "SplinePath"]


def _as_s(s: Any) -> tuple[np.ndarray, bool]:
    arr = float_array(s, "s", "a path coordinate or an (M,) array of them")
    if arr.ndim > 1:
        raise DimensionError(f"s: expected a scalar or a 1-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError("s: expected finite path coordinates")
    return arr.reshape(-1), arr.ndim == 0


class JointPath:
    """Base class of joint paths q(s) on ``[s0, s1]`` with n joints.

    Subclasses implement ``_eval(s (M,), order) -> (M, n)`` for order 0, 1, 2 and
    ``_symbolic(s_sym, order)`` for CasADi symbols.
    """

    def __init__(self, n: int, s_range: tuple[float, float]) -> None:
        s0, s1 = float(s_range[0]), float(s_range[1])
        if not (np.isfinite(s0) and np.isfinite(s1) and s1 > s0):
            raise InvalidInputError(f"s_range: expected finite s0 < s1, got {s_range}")
        if n < 1:
            raise InvalidInputError(f"path: expected at least 1 joint, got {n}")
        self._n = int(n)
        self._range = (s0, s1)
        self._fn: ca.Function | None = None

    @property
    def n(self) -> int:
        """Number of joints."""
        return self._n

    @property
    def s_range(self) -> tuple[float, float]:
        """(s0, s1), the path coordinate interval."""
        return self._range

    @property
    def breakpoints(self) -> np.ndarray:
        """Interior path coordinates where q''' may jump (spline knots); empty if smooth."""
        return np.zeros(0)

    # ------------------------------------------------------------------ evaluation
    def _eval(self, s: np.ndarray, order: int) -> np.ndarray:
        raise NotImplementedError

    def _symbolic(self, s: Any, order: int) -> Any:
        raise NotImplementedError

    def _get(self, s: Any, order: int) -> Any:
        if is_symbolic(s):
            return self._symbolic(s, order)
        arr, scalar = _as_s(s)
        out = self._eval(arr, order)
        return out[0] if scalar else out

    def q(self, s: Any) -> Any:
        """Joint positions q(s): (n,) for a scalar s, (M, n) for M values; symbols for symbols."""
        return self._get(s, 0)

    def dq(self, s: Any) -> Any:
        """First derivative q'(s) = dq/ds, same shapes as ``q``."""
        return self._get(s, 1)

    def ddq(self, s: Any) -> Any:
        """Second derivative q''(s) = d²q/ds², same shapes as ``q``."""
        return self._get(s, 2)

    def derivative(self, s: Any, order: int) -> Any:
        """q (order 0), q' (1) or q'' (2) at s."""
        if order not in (0, 1, 2):
            raise InvalidInputError(f"order: expected 0, 1 or 2, got {order}")
        return self._get(s, order)

    def casadi_function(self) -> ca.Function:
        """CasADi Function ``s -> (q, dq, ddq)``, each (n, 1)."""
        if self._fn is None:
            s = ca.SX.sym("s")
            self._fn = ca.Function("path", [s], [self._symbolic(s, k) for k in range(3)],
                                   ["s"], ["q", "dq", "ddq"])
        return self._fn

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n={self.n}, s_range={self.s_range})"


SPLINE_END_CONDITIONS: tuple[str, ...] = ("not-a-knot", "clamped", "natural")
"""Named end conditions of ``SplinePath`` (scipy ``CubicSpline``'s names)."""

_BC_EXPECTED = (f"one of {list(SPLINE_END_CONDITIONS)} or ((order, values), (order, values)) "
                "with order 1 or 2")


def _end_condition(bc: Any, n: int) -> Any:
    """``bc`` checked, in scipy's form: a name, or ((order, (n,)), (order, (n,)))."""
    if isinstance(bc, str):
        if bc not in SPLINE_END_CONDITIONS:
            raise InvalidInputError(f"bc: expected {_BC_EXPECTED}, got {bc!r}")
        return bc
    try:
        (o0, v0), (o1, v1) = bc
    except (TypeError, ValueError):
        raise InvalidInputError(f"bc: expected {_BC_EXPECTED}, got {bc!r}") from None
    ends = []
    for where, order, values in (("start", o0, v0), ("end", o1, v1)):
        if isinstance(order, bool) or order not in (1, 2):
            raise InvalidInputError(f"bc ({where}): expected derivative order 1 or 2, got "
                                    f"{order!r}")
        arr = np.asarray(values, dtype=float).reshape(-1)
        if arr.size == 1:
            arr = np.full(n, float(arr[0]))
        if arr.size != n:
            raise DimensionError(f"bc ({where}): expected {n} values of the derivative of "
                                 f"order {order}, got {arr.size}")
        if not np.all(np.isfinite(arr)):
            raise NonFiniteError(f"bc ({where}): expected finite values, got {arr}")
        ends.append((int(order), arr))
    return tuple(ends)


class SplinePath(JointPath):
    """A C2 cubic spline q(s) through waypoints.

    Args:
        s_knots: (K,) strictly increasing path coordinates of the waypoints.
        waypoints: (K, n) joint positions at the knots (rad or m).
        bc: end conditions, scipy ``CubicSpline``'s ``bc_type``: ``"not-a-knot"`` (the
            default, as ``toppra.SplineInterpolator``'s: the third derivative is continuous
            at the second and the second-to-last knot; the same waypoints give toppra's
            path and toppra's duration), ``"clamped"`` (q'(s0) = q'(s1) = 0: at rest in s
            at both ends), ``"natural"`` (q'' = 0 at both ends), or ``((order, values),
            (order, values))``: q' (order 1) or q'' (order 2) given at the start and at the
            end, values (n,) or one number for every joint. With two waypoints
            "not-a-knot" gives the straight line (scipy's rule), with three one parabola.
    """

    def __init__(self, s_knots: Any, waypoints: Any, bc: Any = "not-a-knot") -> None:
        from scipy.interpolate import CubicSpline

        s = np.asarray(s_knots, dtype=float).reshape(-1)
        w = np.asarray(waypoints, dtype=float)
        if w.ndim == 1:
            w = w.reshape(-1, 1)
        if w.ndim != 2 or w.shape[0] != s.size:
            raise DimensionError(f"waypoints: expected shape ({s.size}, n), got {w.shape}")
        if s.size < 2:
            raise InvalidInputError(f"waypoints: expected at least 2, got {s.size}")
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(w))):
            raise NonFiniteError("waypoints and s_knots must be finite")
        if not np.all(np.diff(s) > 0):
            raise InvalidInputError("s_knots: expected strictly increasing values")
        bc = _end_condition(bc, w.shape[1])
        super().__init__(w.shape[1], (s[0], s[-1]))
        self._spline = CubicSpline(s, w, bc_type=bc, axis=0)
        self._d = (self._spline.derivative(1), self._spline.derivative(2))
        self.s_knots = s
        self.waypoints = w
        self.bc = bc

    @classmethod
    def from_waypoints(cls, waypoints: Any, s: Any = "uniform", bc: Any = "not-a-knot",
                       ) -> SplinePath:
        """Spline through (K, n) waypoints; ``s`` = "uniform" (K points evenly on [0, 1]),
        "chord" (cumulative joint-space distance, normalised to [0, 1]) or an explicit (K,)
        array; ``bc`` as for ``SplinePath`` (default "not-a-knot", toppra's)."""
        w = float_array(waypoints, "waypoints", "a (K, n) array")
        if w.ndim != 2 or w.shape[0] < 2:
            raise DimensionError(f"waypoints: expected shape (K >= 2, n), got {w.shape}")
        if isinstance(s, str):
            if s == "uniform":
                knots = np.linspace(0.0, 1.0, w.shape[0])
            elif s == "chord":
                seg = np.linalg.norm(np.diff(w, axis=0), axis=1)
                if np.any(seg <= 0):
                    raise InvalidInputError("waypoints: consecutive waypoints must differ for "
                                            "chord-length parametrisation")
                knots = np.concatenate([[0.0], np.cumsum(seg)]) / np.sum(seg)
            else:
                raise InvalidInputError(f"s: expected 'uniform', 'chord' or an array, got {s!r}")
        else:
            knots = s
        return cls(knots, w, bc=bc)

    @property
    def breakpoints(self) -> np.ndarray:
        """The interior knots: q''' jumps there."""
        return self.s_knots[1:-1].copy()

    def _eval(self, s: np.ndarray, order: int) -> np.ndarray:
        f = self._spline if order == 0 else self._d[order - 1]
        return np.asarray(f(s)).reshape(s.size, self.n)

    def _symbolic(self, s: Any, order: int) -> Any:
        # piecewise cubic: on interval k, q = sum_j c[3-j, k] (s - x_k)^j (scipy PPoly layout)
        c = self._spline.c            # (4, K-1, n)
        x = self._spline.x
        nk = x.size - 1
        out = type(s).zeros(self.n, 1)
        for k in range(nk):
            ds = s - x[k]
            coef = [ca.DM(c[3 - j, k]) for j in range(4)]   # coef[j] multiplies ds**j
            if order == 0:
                poly = coef[0] + ds * (coef[1] + ds * (coef[2] + ds * coef[3]))
            elif order == 1:
                poly = coef[1] + ds * (2 * coef[2] + ds * 3 * coef[3])
            else:
                poly = 2 * coef[2] + 6 * coef[3] * ds
            if k == 0:
                inside = s < x[1] if nk > 1 else 1
            elif k == nk - 1:
                inside = s >= x[k]
            else:
                inside = ca.logic_and(s >= x[k], s < x[k + 1])
            out = (out + ca.if_else(inside, poly, 0)) if nk > 1 else poly
        return out


class FunctionPath(JointPath):
    """A path from functions of s.

    Either ``q_fn`` works on CasADi symbols (``q_fn(SX s) -> n-vector``) and the derivatives
    come from automatic differentiation, or all three of ``q_fn``, ``dq_fn``, ``ddq_fn`` are
    numeric callables ``s (M,) -> (M, n)``.

    Args:
        q_fn: q(s).
        n: number of joints.
        s_range: (s0, s1), default (0, 1).
        dq_fn, ddq_fn: optional numeric derivatives (then all evaluation is numeric).
    """

    def __init__(self, q_fn: Callable[[Any], Any], n: int,
                 s_range: tuple[float, float] = (0.0, 1.0),
                 dq_fn: Callable[[Any], Any] | None = None,
                 ddq_fn: Callable[[Any], Any] | None = None) -> None:
        super().__init__(n, s_range)
        self._numeric: Any = None
        if (dq_fn is None) != (ddq_fn is None):
            raise InvalidInputError("give both dq_fn and ddq_fn, or neither")
        if dq_fn is not None:
            self._numeric = (q_fn, dq_fn, ddq_fn)
            self._sym_fn = None
            return
        s = ca.SX.sym("s")
        try:
            qs = ca.vec(ca.SX(q_fn(s)))
        except Exception as exc:  # noqa: BLE001 - report any failure of the user's function
            raise InvalidInputError(
                "q_fn: expected a function that accepts a CasADi SX symbol (or give dq_fn and "
                f"ddq_fn); calling it failed with {exc!r}") from exc
        if qs.numel() != n:
            raise DimensionError(f"q_fn: expected {n} outputs, got {qs.numel()}")
        dqs = ca.jacobian(qs, s)
        ddqs = ca.jacobian(dqs, s)
        self._sym_fn = ca.Function("path", [s], [qs, dqs, ddqs], ["s"], ["q", "dq", "ddq"])
        self._fn = self._sym_fn

    def _eval(self, s: np.ndarray, order: int) -> np.ndarray:
        if self._numeric is not None:
            out = np.asarray(self._numeric[order](s), dtype=float).reshape(s.size, self.n)
            return out
        assert self._sym_fn is not None
        res = self._sym_fn.map(s.size)(s.reshape(1, -1))[order]
        return np.asarray(res.full()).T.reshape(s.size, self.n)

    def _symbolic(self, s: Any, order: int) -> Any:
        if self._sym_fn is None:
            raise InvalidInputError("this FunctionPath was built from numeric callables; "
                                    "it has no symbolic form")
        return self._sym_fn(s)[order]

    def casadi_function(self) -> ca.Function:
        """CasADi Function ``s -> (q, dq, ddq)`` (only for paths given symbolically)."""
        if self._sym_fn is None:
            raise InvalidInputError("this FunctionPath was built from numeric callables; "
                                    "it has no CasADi form")
        return self._sym_fn
