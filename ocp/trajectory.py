"""Trajectories and their interpolation.

``PiecewisePolynomial``: x(t) or u(t) exactly as a transcription represents it (piecewise
polynomials on a grid of breaks). ``Trajectory``: an immutable, time-major result of an
optimal control solve (or a simulation, or an MPC log), with names, units, interpolation,
resampling, save/load, validation (``ocp.validate``) and plots (``ocp.plot``).
"""

from __future__ import annotations

import copy
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import casadi as ca
import numpy as np

from ocp.errors import DimensionError, InvalidInputError, NonFiniteError, UnknownNameError
from solvers.checks import vector


def _finite(arr: np.ndarray, what: str) -> np.ndarray:
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{what}: expected finite values")
    return arr


def _breaks(breaks: Any) -> np.ndarray:
    try:
        b = np.asarray(breaks, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"breaks: expected an array of times in s, got {breaks!r}") from exc
    if b.ndim != 1 or b.size < 2:
        raise DimensionError(f"breaks: expected shape (N+1,) with N >= 1, got {b.shape}")
    _finite(b, "breaks")
    if not np.all(np.diff(b) > 0):
        raise InvalidInputError("breaks: expected strictly increasing times")
    return b


def _readonly(arr: np.ndarray) -> np.ndarray:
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
        c = np.asarray(coeffs, dtype=float)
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
        tt = np.asarray(t, dtype=float)
        k = np.searchsorted(self._breaks, tt, side="right") - 1
        return np.clip(k, 0, self.n_intervals - 1)

    def __call__(self, t: Any) -> Any:
        """Value at ``t``: scalar -> (n,); array (M,) -> (M, n); CasADi symbol -> symbol (n, 1)."""
        if isinstance(t, (ca.SX, ca.MX)):
            return self.casadi_function()(t)
        try:
            tt = np.asarray(t, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"t: expected times in s, got {t!r}") from exc
        if tt.ndim > 1:
            raise DimensionError(f"t: expected a scalar or shape (M,), got {tt.shape}")
        _finite(tt, "t")
        flat = tt.reshape(-1)
        k = self.interval(flat)
        s = flat - self._breaks[k]
        c = self._coeffs[k]  # (M, d+1, n)
        val = c[:, -1, :].copy()
        for j in range(self.degree - 1, -1, -1):
            val = val * s[:, None] + c[:, j, :]
        if tt.ndim == 0:
            return val[0]
        return val

    def at_breaks(self) -> np.ndarray:
        """Values at the N+1 breaks (the last one from the last interval), (N+1, n)."""
        return self(self._breaks)

    def derivative(self, order: int = 1) -> PiecewisePolynomial:
        """The ``order``-th time derivative (units of value / s**order)."""
        if order < 0 or int(order) != order:
            raise InvalidInputError(f"order: expected an integer >= 0, got {order}")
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
        v = np.asarray(values, dtype=float)
        if v.ndim == 1:
            v = v.reshape(-1, 1)
        if v.ndim != 2 or v.shape[0] != b.size - 1:
            raise DimensionError(f"values: expected shape (N, n) = ({b.size - 1}, n), "
                                 f"got {np.shape(values)}")
        return cls(b, v[:, None, :])

    @classmethod
    def linear(cls, breaks: Any, values: Any) -> PiecewisePolynomial:
        """Piecewise linear through ``values`` (N+1, n) at the breaks."""
        b = _breaks(breaks)
        v = np.asarray(values, dtype=float)
        if v.ndim == 1:
            v = v.reshape(-1, 1)
        if v.ndim != 2 or v.shape[0] != b.size:
            raise DimensionError(f"values: expected shape (N+1, n) = ({b.size}, n), "
                                 f"got {np.shape(values)}")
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
        xv = np.asarray(x, dtype=float)
        dv = np.asarray(xdot, dtype=float)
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
            d1 = np.asarray(xdot_left, dtype=float)
            if d1.ndim == 1:
                d1 = d1.reshape(-1, 1)
            if d1.shape != (b.size - 1, xv.shape[1]):
                raise DimensionError(f"xdot_left: expected shape ({b.size - 1}, {xv.shape[1]}), "
                                     f"got {np.shape(xdot_left)}")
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
        tau = np.asarray(local_nodes, dtype=float).reshape(-1)
        _finite(tau, "local_nodes")
        if tau.size < 1 or np.any(tau < 0.0) or np.any(tau > 1.0):
            raise InvalidInputError(f"local_nodes: expected values in [0, 1], got {tau}")
        if np.unique(tau).size != tau.size:
            raise InvalidInputError(f"local_nodes: expected distinct values, got {tau}")
        v = np.asarray(values, dtype=float)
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


# ====================================================================== path constraints
@dataclass(frozen=True)
class PathConstraint:
    """A path constraint lb <= g(t, x, u, p) <= ub that ``validate`` checks on its fine grid.

    Attributes:
        name: label used in reports.
        fn: CasADi Function ``(t, x[nx], u[nu], p[np]) -> g[ng]``.
        lb, ub: (ng,) bounds (±inf where one-sided).
    """

    name: str
    fn: ca.Function
    lb: Any = -np.inf
    ub: Any = np.inf

    def __post_init__(self) -> None:
        if not isinstance(self.fn, ca.Function):
            raise InvalidInputError(
                f"PathConstraint {self.name!r}: fn must be a casadi.Function (t, x, u, p) -> g, "
                f"got {type(self.fn).__name__}")
        if self.fn.n_in() != 4 or self.fn.n_out() < 1:
            raise InvalidInputError(
                f"PathConstraint {self.name!r}: fn must map (t, x, u, p) -> g, got "
                f"{self.fn.n_in()} inputs and {self.fn.n_out()} outputs")
        ng = self.fn.numel_out(0)
        for side in ("lb", "ub"):
            arr = np.asarray(getattr(self, side), dtype=float).reshape(-1)
            if arr.size == 1:
                arr = np.full(ng, float(arr[0]))
            if arr.shape != (ng,):
                raise DimensionError(f"PathConstraint {self.name!r}: {side} expected {ng} "
                                     f"values, got {arr.shape}")
            object.__setattr__(self, side, _readonly(arr))

    @property
    def ng(self) -> int:
        """Number of constraint components."""
        return int(self.fn.numel_out(0))

    def evaluate(self, t: Any, x: Any, u: Any, p: Any) -> np.ndarray:
        """g on a grid: t (M,), x (M, nx), u (M, nu), p (np,) -> (M, ng)."""
        tt = np.asarray(t, dtype=float).reshape(-1)
        m = tt.size
        fm = self.fn.map(m)
        pp = np.tile(np.asarray(p, dtype=float).reshape(-1, 1), (1, m))
        out = fm(tt.reshape(1, -1), np.asarray(x, dtype=float).T, np.asarray(u, dtype=float).T, pp)
        return np.array(ca.DM(out).full()).T.reshape(m, self.ng)


# ====================================================================== trajectory
def _names_for(given: Sequence[str] | None, from_model: Sequence[str] | None, prefix: str, n: int,
               what: str) -> tuple[str, ...]:
    if given is not None:
        names = tuple(str(v) for v in given)
    elif from_model is not None:
        names = tuple(from_model)
    else:
        names = tuple(f"{prefix}{i}" for i in range(n))
    if len(names) != n:
        raise DimensionError(f"{what}: expected {n} entries, got {len(names)}")
    if what.endswith("names") and len(set(names)) != n:
        raise InvalidInputError(f"{what}: expected unique names, got {names}")
    return names


def _vector_or_none(value: Any, n: int, what: str, default: float) -> np.ndarray | None:
    if value is None:
        return None
    return _readonly(vector(value, n, what))


def _json_safe(value: Any) -> Any:
    """Statistics and metadata as JSON-compatible values (unknown objects as strings)."""
    if isinstance(value, Mapping):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return _json_safe(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if np.isfinite(v) else str(v)
    if value is None or isinstance(value, str):
        return value
    return str(value)


def _from_json_float(value: Any) -> Any:
    if isinstance(value, str) and value in ("inf", "-inf", "nan"):
        return float(value)
    if isinstance(value, list):
        return [_from_json_float(v) for v in value]
    return value


class Trajectory:
    """An immutable, time-major trajectory: times, states, controls and how they interpolate.

    Args:
        t: (K,) strictly increasing times, s.
        x: (K, nx) states at the nodes.
        u: (K-1, nu) controls held on each interval, or (K, nu) at the nodes.
        model: the ``Model`` it belongs to (names, units, bounds and validation come from it).
        state_names, control_names, state_units, control_units: override the model's.
        p: (np,) parameter values used (default: the model's nominal ones).
        cost: objective value; stats: solver statistics; extras: name -> (K, ...) or
            (K-1, ...) time-major arrays on the same grid.
        x_interp, u_interp: ``PiecewisePolynomial`` giving x(t), u(t) as the transcription
            represents them. Defaults: x cubic Hermite with slopes f(x, u) when a model is
            given (piecewise linear otherwise); u piecewise constant for (K-1, nu), piecewise
            linear for (K, nu).
        constraints: ``PathConstraint``s checked by ``validate``.
        x_lb, x_ub, u_lb, u_ub: bounds of the problem solved (default: the model's).
        converged: whether the solver reported success. label: a short description.
    """

    _reports: Mapping[str, Any] = MappingProxyType({})   # attached by with_reports

    def __init__(
        self,
        t: Any,
        x: Any,
        u: Any = None,
        *,
        model: Any = None,
        state_names: Sequence[str] | None = None,
        control_names: Sequence[str] | None = None,
        state_units: Sequence[str] | None = None,
        control_units: Sequence[str] | None = None,
        p: Any = None,
        cost: float | None = None,
        stats: Mapping[str, Any] | None = None,
        extras: Mapping[str, Any] | None = None,
        x_interp: PiecewisePolynomial | None = None,
        u_interp: PiecewisePolynomial | None = None,
        constraints: Sequence[PathConstraint] = (),
        x_lb: Any = None,
        x_ub: Any = None,
        u_lb: Any = None,
        u_ub: Any = None,
        converged: bool = True,
        label: str = "",
    ) -> None:
        tt = np.asarray(t, dtype=float)
        if tt.ndim != 1 or tt.size < 2:
            raise DimensionError(f"t: expected shape (K,) with K >= 2, got {tt.shape}")
        _finite(tt, "t")
        if not np.all(np.diff(tt) > 0):
            raise InvalidInputError("t: expected strictly increasing times")
        k = tt.size
        xx = np.asarray(x, dtype=float)
        if xx.ndim == 1 and (model is None or model.nx == 1):
            xx = xx.reshape(-1, 1)
        nx = model.nx if model is not None else (xx.shape[1] if xx.ndim == 2 else -1)
        if xx.ndim != 2 or xx.shape != (k, nx):
            raise DimensionError(f"x: expected shape ({k}, {nx if nx >= 0 else 'nx'}), "
                                 f"got {xx.shape}")
        _finite(xx, "x")
        nu_model = model.nu if model is not None else None
        if u is None:
            if nu_model:
                raise DimensionError(f"u: expected shape ({k - 1}, {nu_model}) or ({k}, "
                                     f"{nu_model}), got None")
            uu = np.zeros((k - 1, 0))
        else:
            uu = np.asarray(u, dtype=float)
            if uu.ndim == 1 and (nu_model in (None, 1)):
                uu = uu.reshape(-1, 1)
            nu = nu_model if nu_model is not None else (uu.shape[1] if uu.ndim == 2 else -1)
            if uu.ndim != 2 or uu.shape[1] != nu or uu.shape[0] not in (k - 1, k):
                raise DimensionError(f"u: expected shape ({k - 1}, {nu}) or ({k}, {nu}), "
                                     f"got {uu.shape}")
        _finite(uu, "u")
        nu = uu.shape[1]
        self._t = _readonly(tt)
        self._x = _readonly(xx)
        self._u = _readonly(uu)
        self._model = model
        self._state_names = _names_for(state_names, model.state_names if model else None, "x",
                                       nx, "state_names")
        self._control_names = _names_for(control_names, model.control_names if model else None,
                                         "u", nu, "control_names")
        self._state_units = _names_for(
            state_units, (model.state_units if model is not None else ()) or ("-",) * nx,
            "", nx, "state_units")
        self._control_units = _names_for(
            control_units, (model.control_units if model is not None else ()) or ("-",) * nu,
            "", nu, "control_units")
        n_p = model.np if model is not None else None
        if p is not None:
            parr = np.asarray(p, dtype=float).reshape(-1)
            if n_p is not None and parr.shape != (n_p,):
                raise DimensionError(f"p: expected {n_p} values, got {parr.shape}")
            _finite(parr, "p")
            self._p: np.ndarray | None = _readonly(parr)
        else:
            self._p = None
        self._bounds = {
            "x_lb": _vector_or_none(x_lb, nx, "x_lb", -np.inf),
            "x_ub": _vector_or_none(x_ub, nx, "x_ub", np.inf),
            "u_lb": _vector_or_none(u_lb, nu, "u_lb", -np.inf),
            "u_ub": _vector_or_none(u_ub, nu, "u_ub", np.inf),
        }
        self._cost = None if cost is None else float(cost)
        self._stats = MappingProxyType(dict(stats or {}))
        ex: dict[str, np.ndarray] = {}
        for name, val in (extras or {}).items():
            arr = np.asarray(val)
            if arr.ndim == 0 or arr.shape[0] not in (k - 1, k):
                raise DimensionError(f"extras[{name!r}]: expected {k} or {k - 1} rows (time-"
                                     f"major on the grid), got shape {arr.shape}")
            ro = np.array(arr, copy=True)
            ro.setflags(write=False)
            ex[str(name)] = ro
        self._extras = MappingProxyType(ex)
        self._constraints = tuple(constraints)
        for c in self._constraints:
            if not isinstance(c, PathConstraint):
                raise InvalidInputError(f"constraints: expected PathConstraint entries, got "
                                        f"{type(c).__name__}")
        self._converged = bool(converged)
        self._label = str(label)
        self._x_interp_given = x_interp
        self._u_interp_given = u_interp
        for what, pp, n in (("x_interp", x_interp, nx), ("u_interp", u_interp, nu)):
            if pp is None:
                continue
            if not isinstance(pp, PiecewisePolynomial):
                raise InvalidInputError(f"{what}: expected a PiecewisePolynomial, got "
                                        f"{type(pp).__name__}")
            if pp.n != n:
                raise DimensionError(f"{what}: expected values of dimension {n}, got {pp.n}")
            t0, t1 = pp.domain
            span = tt[-1] - tt[0]
            if abs(t0 - tt[0]) > 1e-9 * max(1.0, span) or abs(t1 - tt[-1]) > 1e-9 * max(1.0,
                                                                                          span):
                raise InvalidInputError(f"{what}: domain [{t0:g}, {t1:g}] s differs from the "
                                        f"time grid [{tt[0]:g}, {tt[-1]:g}] s")
        self._u_interp = u_interp if u_interp is not None else self._default_u_interp()
        self._x_interp = x_interp if x_interp is not None else self._default_x_interp()

    # ------------------------------------------------------------------ defaults
    def _default_u_interp(self) -> PiecewisePolynomial:
        if self._u.shape[0] == self._t.size - 1:
            return PiecewisePolynomial.zoh(self._t, self._u)
        return PiecewisePolynomial.linear(self._t, self._u)

    def _default_x_interp(self) -> PiecewisePolynomial:
        if self._model is None:
            return PiecewisePolynomial.linear(self._t, self._x)
        k = self._t.size
        u_right = self._u_interp(self._t)
        # left limits of u at the ends of the intervals (differ from u_right for a ZOH u)
        h = np.diff(self._t)
        c = self._u_interp.coeffs
        if self._u_interp.n_intervals == k - 1 and np.allclose(self._u_interp.breaks, self._t):
            powers = h[:, None] ** np.arange(c.shape[1])[None, :]
            u_left = np.einsum("kjn,kj->kn", c, powers)
        else:
            u_left = self._u_interp(self._t[1:] - 1e-12 * np.maximum(h, 1.0))
        pv = np.asarray(self.p if self.p is not None else self._model.p_nominal, dtype=float)
        fm = self._model.f.map(k)
        ptile = np.tile(pv.reshape(-1, 1), (1, k))
        d_right = np.array(ca.DM(fm(self._x.T, u_right.T, ptile)).full()).T.reshape(k, -1)
        fl = self._model.f.map(k - 1)
        d_left = np.array(ca.DM(fl(self._x[1:].T, u_left.T, ptile[:, 1:])).full()).T.reshape(
            k - 1, -1)
        if not (np.all(np.isfinite(d_right)) and np.all(np.isfinite(d_left))):
            return PiecewisePolynomial.linear(self._t, self._x)
        return PiecewisePolynomial.cubic_hermite(self._t, self._x, d_right, xdot_left=d_left)

    # ------------------------------------------------------------------ data
    @property
    def t(self) -> np.ndarray:
        """(K,) times, s (read-only)."""
        return self._t

    @property
    def x(self) -> np.ndarray:
        """(K, nx) states at the nodes (read-only)."""
        return self._x

    @property
    def u(self) -> np.ndarray:
        """(K-1, nu) interval controls or (K, nu) node controls (read-only)."""
        return self._u

    @property
    def model(self) -> Any:
        """The ``Model`` or None (a loaded trajectory has none unless one was passed)."""
        return self._model

    @property
    def p(self) -> np.ndarray | None:
        """Parameter values given at construction, (np,), or None."""
        return self._p

    @property
    def nx(self) -> int:
        """Number of states."""
        return self._x.shape[1]

    @property
    def nu(self) -> int:
        """Number of controls."""
        return self._u.shape[1]

    @property
    def n_nodes(self) -> int:
        """Number of time nodes K."""
        return self._t.size

    @property
    def controls_on_nodes(self) -> bool:
        """True when u has one row per node (K), False for one row per interval (K-1)."""
        return self._u.shape[0] == self._t.size

    @property
    def final_time(self) -> float:
        """t[-1], s."""
        return float(self._t[-1])

    @property
    def duration(self) -> float:
        """t[-1] - t[0], s."""
        return float(self._t[-1] - self._t[0])

    @property
    def cost(self) -> float | None:
        """The objective value, or None."""
        return self._cost

    @property
    def stats(self) -> Mapping[str, Any]:
        """Solver statistics (read-only mapping)."""
        return self._stats

    @property
    def extras(self) -> Mapping[str, np.ndarray]:
        """Extra time-major arrays on the grid (read-only mapping of read-only arrays)."""
        return self._extras

    @property
    def constraints(self) -> tuple[PathConstraint, ...]:
        """Path constraints checked by ``validate``."""
        return self._constraints

    @property
    def converged(self) -> bool:
        """Whether the solver reported success."""
        return self._converged

    @property
    def label(self) -> str:
        """Short description."""
        return self._label

    @property
    def state_names(self) -> tuple[str, ...]:
        """State names, in order."""
        return self._state_names

    @property
    def control_names(self) -> tuple[str, ...]:
        """Control names, in order."""
        return self._control_names

    @property
    def state_units(self) -> tuple[str, ...]:
        """State unit strings, in order."""
        return self._state_units

    @property
    def control_units(self) -> tuple[str, ...]:
        """Control unit strings, in order."""
        return self._control_units

    @property
    def x_interp(self) -> PiecewisePolynomial:
        """x(t) as a piecewise polynomial."""
        return self._x_interp

    @property
    def u_interp(self) -> PiecewisePolynomial:
        """u(t) as a piecewise polynomial."""
        return self._u_interp

    def bounds(self) -> dict[str, np.ndarray]:
        """Bounds ``x_lb, x_ub`` (nx,), ``u_lb, u_ub`` (nu,): given, else the model's, else ±inf."""
        out = {}
        for key, n, default in (("x_lb", self.nx, -np.inf), ("x_ub", self.nx, np.inf),
                                ("u_lb", self.nu, -np.inf), ("u_ub", self.nu, np.inf)):
            val = self._bounds[key]
            if val is None and self._model is not None:
                val = np.asarray(getattr(self._model, key), dtype=float)
            out[key] = _readonly(np.full(n, default) if val is None else val)
        return out

    def state_index(self, name: str) -> int:
        """Index of the state called ``name``."""
        return _index(name, self._state_names, "state")

    def control_index(self, name: str) -> int:
        """Index of the control called ``name``."""
        return _index(name, self._control_names, "control")

    def state(self, name: str) -> np.ndarray:
        """The state called ``name`` at the nodes, (K,)."""
        return self._x[:, self.state_index(name)]

    def control(self, name: str) -> np.ndarray:
        """The control called ``name``, (K-1,) or (K,) like ``u``."""
        return self._u[:, self.control_index(name)]

    def x_at(self, t: Any) -> np.ndarray:
        """Interpolated states: scalar t -> (nx,), (M,) -> (M, nx)."""
        return self._x_interp(t)

    def u_at(self, t: Any) -> np.ndarray:
        """Interpolated controls: scalar t -> (nu,), (M,) -> (M, nu)."""
        return self._u_interp(t)

    def __repr__(self) -> str:
        name = self._label or (self._model.name if self._model is not None else "")
        cost = "" if self._cost is None else f", cost={self._cost:.6g}"
        return (f"Trajectory({name!r}, K={self.n_nodes}, nx={self.nx}, nu={self.nu}, "
                f"t=[{self._t[0]:g}, {self._t[-1]:g}] s{cost}, converged={self._converged})")

    # ------------------------------------------------------------------ derived
    def replace(self, **changes: Any) -> Trajectory:
        """A new trajectory with some constructor arguments changed.

        Interpolants are kept only when t, x and u are unchanged (or given anew).
        """
        args: dict[str, Any] = {
            "t": self._t, "x": self._x, "u": self._u, "model": self._model,
            "state_names": self._state_names, "control_names": self._control_names,
            "state_units": self._state_units, "control_units": self._control_units,
            "p": self._p, "cost": self._cost, "stats": dict(self._stats),
            "extras": dict(self._extras), "x_interp": self._x_interp_given,
            "u_interp": self._u_interp_given, "constraints": self._constraints,
            "converged": self._converged, "label": self._label, **self._bounds,
        }
        unknown = sorted(set(changes) - set(args))
        if unknown:
            raise UnknownNameError(f"replace: unknown field(s) {unknown}; expected some of "
                                   f"{sorted(args)}")
        if {"t", "x", "u"} & set(changes):
            args["x_interp"] = None
            args["u_interp"] = None
        if "model" in changes and changes["model"] is not self._model:
            if "state_names" not in changes:
                args["state_names"] = None
                args["state_units"] = None
            if "control_names" not in changes:
                args["control_names"] = None
                args["control_units"] = None
        args.update(changes)
        return Trajectory(**args)

    def resample(self, t_new: Any) -> Trajectory:
        """The same trajectory on a new grid ``t_new`` (K',) inside [t[0], t[-1]].

        States come from ``x_interp``; controls from ``u_interp`` (at the interval starts when
        the controls are per interval, at the nodes otherwise). The interpolants are kept when
        ``t_new`` spans the same interval, so x(t), u(t) are unchanged. Extras with K rows are
        interpolated linearly, extras with K-1 rows held per interval.
        """
        tn = np.asarray(t_new, dtype=float)
        if tn.ndim != 1 or tn.size < 2:
            raise DimensionError(f"t_new: expected shape (K',) with K' >= 2, got {tn.shape}")
        _finite(tn, "t_new")
        if not np.all(np.diff(tn) > 0):
            raise InvalidInputError("t_new: expected strictly increasing times")
        eps = 1e-12 * max(1.0, abs(self._t[-1]))
        if tn[0] < self._t[0] - eps or tn[-1] > self._t[-1] + eps:
            raise InvalidInputError(f"t_new: expected times in [{self._t[0]:g}, "
                                    f"{self._t[-1]:g}] s, got [{tn[0]:g}, {tn[-1]:g}]")
        xn = self._x_interp(tn)
        un = self._u_interp(tn if self.controls_on_nodes else tn[:-1])
        extras: dict[str, np.ndarray] = {}
        k = self._t.size
        for name, arr in self._extras.items():
            flat = np.asarray(arr, dtype=float).reshape(arr.shape[0], -1)
            if arr.shape[0] == k:
                cols = [np.interp(tn, self._t, flat[:, j]) for j in range(flat.shape[1])]
                extras[name] = np.stack(cols, axis=-1).reshape((tn.size,) + arr.shape[1:])
            else:
                idx = np.clip(np.searchsorted(self._t, tn[:-1], side="right") - 1, 0, k - 2)
                extras[name] = flat[idx].reshape((tn.size - 1,) + arr.shape[1:])
        same_span = abs(tn[0] - self._t[0]) <= eps and abs(tn[-1] - self._t[-1]) <= eps
        return self.replace(
            t=tn, x=xn, u=un, extras=extras,
            x_interp=self._x_interp if same_span else None,
            u_interp=self._u_interp if same_span else None)

    # ------------------------------------------------------------------ save / load
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write to ``path`` (.npz): arrays, interpolants, and metadata as JSON. Returns the path.

        The model is not stored (pass it to ``load``); path constraints are stored as
        serialised CasADi Functions.
        """
        target = Path(path)
        if target.suffix != ".npz":
            target = target.with_suffix(target.suffix + ".npz") if target.suffix else \
                target.with_suffix(".npz")
        meta = {
            "format": "ocp-toolbox-trajectory", "version": 1,
            "state_names": list(self._state_names), "control_names": list(self._control_names),
            "state_units": list(self._state_units), "control_units": list(self._control_units),
            "cost": self._cost, "stats": _json_safe(dict(self._stats)),
            "converged": self._converged, "label": self._label,
            "model_name": self._model.name if self._model is not None else None,
            "p": None if self._p is None else self._p.tolist(),
            "bounds": {k: (None if v is None else _json_safe(v)) for k, v in
                       self.bounds().items()},
            "extras": sorted(self._extras),
            "constraints": [{"name": c.name, "fn": c.fn.serialize(), "lb": _json_safe(c.lb),
                             "ub": _json_safe(c.ub)} for c in self._constraints],
        }
        arrays: dict[str, np.ndarray] = {
            "t": self._t, "x": self._x, "u": self._u,
            "x_breaks": self._x_interp.breaks, "x_coeffs": self._x_interp.coeffs,
            "u_breaks": self._u_interp.breaks, "u_coeffs": self._u_interp.coeffs,
            "meta": np.array(json.dumps(meta)),
        }
        for i, name in enumerate(sorted(self._extras)):
            arrays[f"extra_{i}"] = np.asarray(self._extras[name])
        target.parent.mkdir(parents=True, exist_ok=True)
        np.savez(target, **arrays)  # type: ignore[arg-type]
        return target

    @classmethod
    def load(cls, path: str | os.PathLike[str], model: Any = None) -> Trajectory:
        """Read a trajectory written by ``save``; it has a model only if ``model`` is given."""
        src = Path(path)
        if not src.exists():
            raise InvalidInputError(f"load: no such file {str(src)!r}")
        with np.load(src, allow_pickle=False) as data:
            if "meta" not in data.files:
                raise InvalidInputError(f"load: {str(src)!r} is not a saved Trajectory")
            meta = json.loads(str(data["meta"]))
            arrays = {k: np.array(data[k]) for k in data.files if k != "meta"}
        if meta.get("format") != "ocp-toolbox-trajectory":
            raise InvalidInputError(f"load: {str(src)!r} is not a saved Trajectory")
        bounds = {k: (None if v is None else np.asarray(_from_json_float(v), dtype=float))
                  for k, v in meta["bounds"].items()}
        if model is not None:
            # keep the model's defaults where the stored bounds are exactly the model's
            for key in list(bounds):
                mb = np.asarray(getattr(model, key), dtype=float)
                stored = bounds[key]
                if stored is not None and np.array_equal(stored, mb):
                    bounds[key] = None
        constraints = [PathConstraint(c["name"], ca.Function.deserialize(c["fn"]),
                                      np.asarray(_from_json_float(c["lb"]), dtype=float),
                                      np.asarray(_from_json_float(c["ub"]), dtype=float))
                       for c in meta["constraints"]]
        extras = {name: arrays[f"extra_{i}"] for i, name in enumerate(meta["extras"])}
        return cls(
            arrays["t"], arrays["x"], arrays["u"], model=model,
            state_names=meta["state_names"], control_names=meta["control_names"],
            state_units=meta["state_units"], control_units=meta["control_units"],
            p=meta["p"], cost=meta["cost"], stats=meta["stats"], extras=extras,
            x_interp=PiecewisePolynomial(arrays["x_breaks"], arrays["x_coeffs"]),
            u_interp=PiecewisePolynomial(arrays["u_breaks"], arrays["u_coeffs"]),
            constraints=constraints, converged=meta["converged"], label=meta["label"],
            **bounds)

    # ------------------------------------------------------------------ attached reports
    @property
    def validation(self) -> Any:
        """The ``ValidationReport`` ``ocp.solve`` attached (None when not validated)."""
        return self._reports.get("validation")

    @property
    def refinement(self) -> Any:
        """The ``RefinementReport`` of ``ocp.solve(..., refine=...)`` (None without one)."""
        return self._reports.get("refinement")

    @property
    def ok(self) -> bool:
        """True when the solver converged and the attached validation passed; False when
        either failed or when the trajectory was not validated."""
        v = self.validation
        return bool(self._converged and v is not None and v.ok)

    def with_reports(self, **reports: Any) -> Trajectory:
        """A copy carrying ``reports`` (``validation=``, ``refinement=``); arrays shared."""
        new = copy.copy(self)
        new._reports = MappingProxyType({**self._reports, **reports})
        return new

    # ------------------------------------------------------------------ delegation
    def validate(self, model: Any = None, p: Any = None, **options: Any) -> Any:
        """Re-simulate and check bounds and constraints: see ``ocp.validate.validate``."""
        from ocp.validate import validate

        return validate(self, model=model, p=p, **options)

    def plot(self, path: str | os.PathLike[str] | None = None, **options: Any) -> Any:
        """Plot states and controls (matplotlib Figure): see ``ocp.plot.plot_trajectory``."""
        from ocp.plot import plot_trajectory

        return plot_trajectory(self, path=path, **options)


def _index(name: str, names: tuple[str, ...], what: str) -> int:
    try:
        return names.index(name)
    except ValueError:
        raise UnknownNameError(f"unknown {what} {name!r}; expected one of {list(names)}") from None
