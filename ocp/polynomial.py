"""Piecewise polynomials in time: x(t) or u(t) exactly as a transcription represents them.

``PiecewisePolynomial`` holds, on a grid of N+1 strictly increasing breaks (s), one vector
polynomial per interval in powers of the local time ``t - breaks[k]``. It evaluates on numbers
(numpy) and on CasADi symbols, differentiates and integrates exactly, and is built from zero- or
first-order holds, cubic Hermite data or Lagrange nodes.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ocp.errors import DimensionError, InvalidInputError, NonFiniteError
from solvers.names import casadi_identifier

__all__ = ["PiecewisePolynomial"]


def _floats(value: Any, what: str, expected: str) -> np.ndarray:
    """``value`` as a float array, or InvalidInputError naming ``what`` and ``expected``."""
    if isinstance(value, (ca.SX, ca.MX)):
        raise InvalidInputError(f"{what}: expected {expected}, got a CasADi symbol {value}")
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{what}: expected {expected}, got {value!r}") from exc


def _finite(arr: np.ndarray, what: str) -> np.ndarray:
    """``arr`` itself when every entry is finite, else NonFiniteError naming the bad entries."""
    bad = ~np.isfinite(arr)
    if np.any(bad):
        where = np.argwhere(bad)[:5].tolist()
        raise NonFiniteError(f"{what}: expected finite values, got {arr[bad][:5].tolist()} at "
                             f"index {where}")
    return arr


def _breaks(breaks: Any, what: str = "breaks", shape: str = "(N+1,) with N >= 1") -> np.ndarray:
    """Finite, strictly increasing times (s) of ``shape`` (at least two), or a toolbox error."""
    b = _floats(breaks, what, "an array of times in s")
    if b.ndim != 1 or b.size < 2:
        raise DimensionError(f"{what}: expected shape {shape}, got {b.shape}")
    _finite(b, what)
    steps = np.diff(b)
    if not np.all(steps > 0):
        k = int(np.argmax(steps <= 0))
        raise InvalidInputError(f"{what}: expected strictly increasing times, got "
                                f"{b[k]:g} then {b[k + 1]:g} s at index {k}")
    return b


def _readonly(arr: np.ndarray) -> np.ndarray:
    """A read-only float copy of ``arr``."""
    out = np.array(arr, dtype=float, copy=True)
    out.setflags(write=False)
    return out


class PiecewisePolynomial:
    """A vector-valued piecewise polynomial in time.

    On interval k, ``breaks[k] <= t < breaks[k+1]``,
    ``value(t) = sum_j coeffs[k, j] * (t - breaks[k])**j``. Intervals are closed on the left:
    at an interior break the polynomial of the interval starting there is used, and at the
    final break the last interval's. Outside ``[breaks[0], breaks[-1]]`` the first or last
    polynomial is extended.

    Args:
        breaks: (N+1,) strictly increasing times, s.
        coeffs: (N, d+1, n) coefficients in powers of the local time ``t - breaks[k]`` (s).
    """

    __slots__ = ("_breaks", "_coeffs", "_fn_cache")

    def __init__(self, breaks: Any, coeffs: Any) -> None:
        b = _breaks(breaks)
        c = _floats(coeffs, "coeffs", "an (N, d+1, n) array")
        if c.ndim != 3 or c.shape[0] != b.size - 1 or c.shape[1] < 1:
            raise DimensionError(
                f"coeffs: expected shape (N, d+1, n) = ({b.size - 1}, d+1, n), got {c.shape}")
        _finite(c, "coeffs")
        self._breaks = _readonly(b)
        self._coeffs = _readonly(c)
        self._fn_cache: dict[str, ca.Function] = {}

    # ------------------------------------------------------------------ properties
    @property
    def breaks(self) -> np.ndarray:
        """(N+1,) break times, s (read-only)."""
        return self._breaks

    @property
    def coeffs(self) -> np.ndarray:
        """(N, d+1, n) coefficients in powers of local time (read-only)."""
        return self._coeffs

    @property
    def n_intervals(self) -> int:
        """Number of intervals N."""
        return self._coeffs.shape[0]

    @property
    def degree(self) -> int:
        """Polynomial degree d (number of coefficients minus one)."""
        return self._coeffs.shape[1] - 1

    @property
    def n(self) -> int:
        """Dimension of the value."""
        return self._coeffs.shape[2]

    @property
    def domain(self) -> tuple[float, float]:
        """(t_start, t_end), s."""
        return float(self._breaks[0]), float(self._breaks[-1])

    def __repr__(self) -> str:
        t0, t1 = self.domain
        return (f"PiecewisePolynomial(N={self.n_intervals}, degree={self.degree}, n={self.n}, "
                f"t=[{t0:g}, {t1:g}])")

    # ------------------------------------------------------------------ evaluation
    def interval(self, t: Any) -> np.ndarray:
        """Index of the interval used at each time of ``t`` (same shape as ``t``)."""
        tt = _finite(_floats(t, "t", "times in s"), "t")
        k = np.searchsorted(self._breaks, tt, side="right") - 1
        return np.clip(k, 0, self.n_intervals - 1)

    def __call__(self, t: Any) -> Any:
        """Value at ``t``: scalar -> (n,); array (M,) -> (M, n); CasADi symbol -> symbol (n, 1)."""
        if isinstance(t, (ca.SX, ca.MX)):
            return self.casadi_function()(t)
        tt = _floats(t, "t", "times in s")
        if tt.ndim > 1:
            raise DimensionError(f"t: expected a scalar or shape (M,), got {tt.shape}")
        _finite(tt, "t")
        flat = tt.reshape(-1)
        k = self.interval(flat)
        s = flat - self._breaks[k]
        c = self._coeffs[k]  # (M, d+1, n)
        val = c[:, -1, :].copy()
        with np.errstate(over="ignore", invalid="ignore"):   # overflow is raised below
            for j in range(self.degree - 1, -1, -1):
                val = val * s[:, None] + c[:, j, :]
        if not np.all(np.isfinite(val)):
            where = flat[~np.isfinite(val).all(axis=1)][:3]
            raise NonFiniteError(f"t: the polynomial overflows at t = {where} s (domain "
                                 f"[{self._breaks[0]:g}, {self._breaks[-1]:g}] s)")
        if tt.ndim == 0:
            return val[0]
        return val

    def at_breaks(self) -> np.ndarray:
        """Values at the N+1 breaks (the last one from the last interval), (N+1, n)."""
        return self(self._breaks)

    def derivative(self, order: int = 1) -> PiecewisePolynomial:
        """The ``order``-th time derivative (units of value / s**order)."""
        if (isinstance(order, bool) or not isinstance(order, (int, float, np.integer, np.floating))
                or not float(order).is_integer() or order < 0):
            raise InvalidInputError(f"order: expected an integer >= 0, got {order!r}")
        c = np.array(self._coeffs)
        for _ in range(int(order)):
            d = c.shape[1] - 1
            if d == 0:
                c = np.zeros((c.shape[0], 1, c.shape[2]))
                continue
            powers = np.arange(1, d + 1, dtype=float)
            c = c[:, 1:, :] * powers[None, :, None]
        return PiecewisePolynomial(self._breaks, c)

    def antiderivative(self) -> PiecewisePolynomial:
        """The integral from ``breaks[0]``: continuous, zero at the first break (value * s)."""
        n_int, dp1, n = self._coeffs.shape
        c = np.zeros((n_int, dp1 + 1, n))
        c[:, 1:, :] = self._coeffs / np.arange(1, dp1 + 1, dtype=float)[None, :, None]
        h = np.diff(self._breaks)
        # integral over each full interval, then accumulate as constants of integration
        full = np.einsum("kjn,kj->kn", c[:, 1:, :], h[:, None] ** np.arange(1, dp1 + 1)[None, :])
        c[1:, 0, :] = np.cumsum(full, axis=0)[:-1]
        return PiecewisePolynomial(self._breaks, c)

    def integral(self) -> np.ndarray:
        """Integral over the whole domain, (n,) (value * s)."""
        return self.antiderivative()(self._breaks[-1])

    # ------------------------------------------------------------------ CasADi
    def casadi_function(self, name: str = "u") -> ca.Function:
        """CasADi Function ``name(t) -> (n, 1)`` evaluating this polynomial (same conventions).

        It is an SX function whose interval look-up is two linear ``interpolant`` calls
        (binary search, O(log N)), so it stays cheap inside CVODES for N in the thousands.
        It may be called with SX or MX arguments (for example inside an integrator's ODE).
        """
        name = casadi_identifier(name, prefix="pp")
        if name in self._fn_cache:
            return self._fn_cache[name]
        t = ca.SX.sym("t")
        n_int, dp1, n = self._coeffs.shape
        b = self._breaks
        if n_int == 1:
            start = ca.SX(b[0])
            cs = ca.SX(ca.DM(self._coeffs[0].T.reshape(-1)))  # j fastest, then value
        else:
            index = ca.interpolant(f"{name}_index", "linear", [b.tolist()],
                                   np.arange(n_int + 1, dtype=float).tolist())
            k = ca.fmin(ca.fmax(ca.floor(index(t)), 0), n_int - 1)
            # table of [start, coeffs (j fastest, then value)] per interval, on the grid 0..N-1
            table = np.concatenate(
                [b[:-1, None], self._coeffs.transpose(0, 2, 1).reshape(n_int, dp1 * n)], axis=1)
            lookup = ca.interpolant(f"{name}_coeffs", "linear",
                                    [np.arange(n_int, dtype=float).tolist()],
                                    table.reshape(-1).tolist())
            row = lookup(k)
            start = row[0]
            cs = row[1:]
        s = t - start
        vals = []
        for i in range(n):
            acc = cs[i * dp1 + dp1 - 1]
            for j in range(dp1 - 2, -1, -1):
                acc = acc * s + cs[i * dp1 + j]
            vals.append(acc)
        fn = ca.Function(name, [t], [ca.vertcat(*vals) if vals else ca.SX(0, 1)], ["t"], [name])
        self._fn_cache[name] = fn
        return fn

    # ------------------------------------------------------------------ constructors
    @classmethod
    def zoh(cls, breaks: Any, values: Any) -> PiecewisePolynomial:
        """Piecewise constant: ``values`` (N, n) held on each interval."""
        b = _breaks(breaks)
        v = _floats(values, "values", "an (N, n) or (N+1, n) array")
        if v.ndim == 1:
            v = v.reshape(-1, 1)
        if v.ndim != 2 or v.shape[0] != b.size - 1:
            raise DimensionError(f"values: expected shape (N, n) = ({b.size - 1}, n), "
                                 f"got {np.shape(values)}")
        return cls(b, _finite(v, "values")[:, None, :])

    @classmethod
    def linear(cls, breaks: Any, values: Any) -> PiecewisePolynomial:
        """Piecewise linear through ``values`` (N+1, n) at the breaks."""
        b = _breaks(breaks)
        v = _floats(values, "values", "an (N, n) or (N+1, n) array")
        if v.ndim == 1:
            v = v.reshape(-1, 1)
        if v.ndim != 2 or v.shape[0] != b.size:
            raise DimensionError(f"values: expected shape (N+1, n) = ({b.size}, n), "
                                 f"got {np.shape(values)}")
        _finite(v, "values")
        h = np.diff(b)[:, None]
        c = np.stack([v[:-1], (v[1:] - v[:-1]) / h], axis=1)
        return cls(b, c)

    @classmethod
    def cubic_hermite(cls, breaks: Any, x: Any, xdot: Any,
                      xdot_left: Any = None) -> PiecewisePolynomial:
        """Piecewise cubic matching values ``x`` (N+1, n) and slopes ``xdot`` (N+1, n/s).

        ``xdot_left`` (N, n), optional: the slope at the *end* of each interval, when it differs
        from the slope at the start of the next (e.g. ẋ = f(x, u) with u jumping at the
        breaks); by default ``xdot[1:]``.
        """
        b = _breaks(breaks)
        xv = _floats(x, "x", "an (N+1, n) array")
        dv = _floats(xdot, "xdot", "an (N+1, n) array")
        if xv.ndim == 1:
            xv = xv.reshape(-1, 1)
        if dv.ndim == 1:
            dv = dv.reshape(-1, 1)
        if xv.ndim != 2 or xv.shape[0] != b.size:
            raise DimensionError(f"x: expected shape (N+1, n) = ({b.size}, n), got {np.shape(x)}")
        if dv.shape != xv.shape:
            raise DimensionError(f"xdot: expected shape {xv.shape} (like x), got {np.shape(xdot)}")
        d1 = dv[1:]
        if xdot_left is not None:
            d1 = _floats(xdot_left, "xdot_left", "an (N, n) array")
            if d1.ndim == 1:
                d1 = d1.reshape(-1, 1)
            if d1.shape != (b.size - 1, xv.shape[1]):
                raise DimensionError(f"xdot_left: expected shape ({b.size - 1}, {xv.shape[1]}), "
                                     f"got {np.shape(xdot_left)}")
        _finite(xv, "x")
        _finite(dv, "xdot")
        _finite(d1, "xdot_left")
        h = np.diff(b)[:, None]
        x0, x1, d0 = xv[:-1], xv[1:], dv[:-1]
        slope = (x1 - x0) / h
        c2 = (3.0 * slope - 2.0 * d0 - d1) / h
        c3 = (d0 + d1 - 2.0 * slope) / h**2
        return cls(b, np.stack([x0, d0, c2, c3], axis=1))

    @classmethod
    def from_nodes(cls, breaks: Any, local_nodes: Any, values: Any) -> PiecewisePolynomial:
        """Lagrange polynomial of degree m-1 on each interval through m nodes.

        Args:
            breaks: (N+1,) times, s.
            local_nodes: (m,) distinct node positions as fractions of each interval, in [0, 1].
            values: (N, m, n) values at the nodes of each interval.
        """
        b = _breaks(breaks)
        tau = _floats(local_nodes, "local_nodes", "fractions in [0, 1]").reshape(-1)
        _finite(tau, "local_nodes")
        if tau.size < 1 or np.any(tau < 0.0) or np.any(tau > 1.0):
            raise InvalidInputError(f"local_nodes: expected values in [0, 1], got {tau}")
        if np.unique(tau).size != tau.size:
            raise InvalidInputError(f"local_nodes: expected distinct values, got {tau}")
        v = _floats(values, "values", "an (N, m, n) array")
        m = tau.size
        if v.ndim == 2 and m == v.shape[1] and v.shape[0] == b.size - 1:
            v = v[:, :, None]
        if v.ndim != 3 or v.shape[:2] != (b.size - 1, m):
            raise DimensionError(f"values: expected shape (N, m, n) = ({b.size - 1}, {m}, n), "
                                 f"got {np.shape(values)}")
        _finite(v, "values")
        vander = tau[:, None] ** np.arange(m)[None, :]  # (m, m): row i = powers of tau_i
        # coefficients in the local fraction s in [0, 1]: vander @ a = values
        a = np.linalg.solve(vander, v.transpose(1, 0, 2).reshape(m, -1))
        a = a.reshape(m, v.shape[0], v.shape[2]).transpose(1, 0, 2)  # (N, m, n)
        h = np.diff(b)
        scale = h[:, None] ** -np.arange(m, dtype=float)[None, :]  # s = (t - b_k) / h_k
        return cls(b, a * scale[:, :, None])
