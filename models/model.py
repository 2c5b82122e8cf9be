"""``Model``: a continuous-time system xdot = f(x, u, p) as a CasADi Function.

One object serves trajectory optimisation, MPC, linearisation and simulation. States,
controls and parameters have names, units, default bounds and nominal values.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import casadi as ca
import numpy as np

from models._checks import column, is_symbolic, numeric_vector, to_output
from models.errors import DimensionError, InvalidInputError, UnknownNameError
from solvers.names import casadi_identifier

EXPLICIT_RK_TABLEAUS: dict[str, tuple[list[list[float]], list[float]]] = {
    "euler": ([[]], [1.0]),
    "midpoint": ([[], [0.5]], [0.0, 1.0]),
    "heun": ([[], [1.0]], [0.5, 0.5]),
    "rk3": ([[], [0.5], [-1.0, 2.0]], [1 / 6, 2 / 3, 1 / 6]),
    "rk4": ([[], [0.5], [0.0, 0.5], [0.0, 0.0, 1.0]], [1 / 6, 1 / 3, 1 / 3, 1 / 6]),
    "rk38": ([[], [1 / 3], [-1 / 3, 1.0], [1.0, -1.0, 1.0]], [1 / 8, 3 / 8, 3 / 8, 1 / 8]),
}
"""Butcher tableaus (lower-triangular A rows, weights b) of the explicit RK methods."""


def _names(given: Sequence[str] | None, prefix: str, n: int, what: str) -> tuple[str, ...]:
    if given is None:
        return tuple(f"{prefix}{i}" for i in range(n))
    names = tuple(given)
    if len(names) != n:
        raise DimensionError(f"{what}: expected {n} names, got {len(names)}")
    if len(set(names)) != n:
        raise InvalidInputError(f"{what}: names must be unique, got {names}")
    return names


def _check_name(name: Any) -> None:
    if not isinstance(name, str) or not name.strip():
        raise InvalidInputError(f"model name: expected a non-empty string, got {name!r}")


def _units(given: Sequence[str] | None, n: int, what: str) -> tuple[str, ...]:
    if not given:
        return ("-",) * n
    units = tuple(given)
    if len(units) != n:
        raise DimensionError(f"{what}: expected {n} unit strings, got {len(units)}")
    return units


def _bounds(given: Any, n: int, default: float, what: str) -> np.ndarray:
    if given is None:
        return np.full(n, default)
    arr = np.asarray(given, dtype=float).reshape(-1)
    if arr.size == 1 and n != 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape != (n,):
        raise DimensionError(f"{what}: expected {n} values, got {arr.shape}")
    if np.any(np.isnan(arr)):
        raise InvalidInputError(f"{what}: NaN in bounds {arr}")
    return arr


@dataclass(frozen=True, eq=False)
class Model:
    """Continuous-time system ẋ = f(x, u, p).

    Attributes:
        name: short name of the system.
        f: CasADi Function ``f(x[nx], u[nu], p[np]) -> xdot[nx]``.
        state_names, control_names, param_names: names, in order.
        state_units, control_units, param_units: SI unit strings, in order.
        x_lb, x_ub, u_lb, u_ub: default bounds, shape (nx,) and (nu,); ±inf where free.
        p_nominal: nominal parameter values, shape (np,).
        meta: free-form hints for other code (e.g. ``{"xy": (0, 1)}`` for a planar path,
            ``{"chain": chain}`` for an arm). Never used for the physics.
    """

    name: str
    f: ca.Function
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    param_names: tuple[str, ...] = ()
    state_units: tuple[str, ...] = ()
    control_units: tuple[str, ...] = ()
    param_units: tuple[str, ...] = ()
    x_lb: np.ndarray = field(default_factory=lambda: np.zeros(0))
    x_ub: np.ndarray = field(default_factory=lambda: np.zeros(0))
    u_lb: np.ndarray = field(default_factory=lambda: np.zeros(0))
    u_ub: np.ndarray = field(default_factory=lambda: np.zeros(0))
    p_nominal: np.ndarray = field(default_factory=lambda: np.zeros(0))
    meta: Mapping[str, Any] = field(default_factory=dict)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_expressions(
        cls,
        name: str,
        x: ca.SX | ca.MX,
        u: ca.SX | ca.MX,
        xdot: ca.SX | ca.MX,
        p: ca.SX | ca.MX | None = None,
        *,
        state_names: Sequence[str] | None = None,
        control_names: Sequence[str] | None = None,
        param_names: Sequence[str] | None = None,
        state_units: Sequence[str] | None = None,
        control_units: Sequence[str] | None = None,
        param_units: Sequence[str] | None = None,
        x_lb: Any = None,
        x_ub: Any = None,
        u_lb: Any = None,
        u_ub: Any = None,
        p_nominal: Any = None,
        meta: Mapping[str, Any] | None = None,
    ) -> Model:
        """Build a model from symbolic x (nx), u (nu), p (np) and the expression xdot (nx)."""
        if p is None:
            p = type(x).sym("p", 0)
        nx = x.numel()
        if xdot.numel() != nx:
            raise DimensionError(f"{name}: xdot must have nx = {nx} entries, got {xdot.numel()}")
        _check_name(name)
        f = ca.Function(f"{casadi_identifier(name)}_f", [x, u, p], [ca.vec(xdot)],
                        ["x", "u", "p"], ["xdot"])
        return cls.from_function(
            name, f, state_names=state_names, control_names=control_names,
            param_names=param_names, state_units=state_units, control_units=control_units,
            param_units=param_units, x_lb=x_lb, x_ub=x_ub, u_lb=u_lb, u_ub=u_ub,
            p_nominal=p_nominal, meta=meta)

    @classmethod
    def from_function(
        cls,
        name: str,
        f: ca.Function,
        *,
        state_names: Sequence[str] | None = None,
        control_names: Sequence[str] | None = None,
        param_names: Sequence[str] | None = None,
        state_units: Sequence[str] | None = None,
        control_units: Sequence[str] | None = None,
        param_units: Sequence[str] | None = None,
        x_lb: Any = None,
        x_ub: Any = None,
        u_lb: Any = None,
        u_ub: Any = None,
        p_nominal: Any = None,
        meta: Mapping[str, Any] | None = None,
    ) -> Model:
        """Build a model from a Function ``f(x, u, p) -> xdot`` (p may have 0 entries)."""
        _check_name(name)
        if not isinstance(f, ca.Function):
            raise InvalidInputError(f"{name}: f must be a casadi.Function, got {type(f).__name__}")
        if f.n_in() == 2:
            x, u = f.sx_in() if f.is_a("SXFunction") else f.mx_in()
            p = type(x).sym("p", 0)
            f = ca.Function(f"{casadi_identifier(name)}_f", [x, u, p], [f(x, u)],
                            ["x", "u", "p"], ["xdot"])
        if f.n_in() != 3 or f.n_out() != 1:
            raise InvalidInputError(
                f"{name}: f must map (x, u, p) -> xdot, got {f.n_in()} inputs, {f.n_out()} outputs")
        nx, nu, n_p = f.numel_in(0), f.numel_in(1), f.numel_in(2)
        if f.numel_out(0) != nx:
            raise DimensionError(f"{name}: xdot must have nx = {nx} entries, got {f.numel_out(0)}")
        return cls(
            name=name,
            f=f,
            state_names=_names(state_names, "x", nx, "state_names"),
            control_names=_names(control_names, "u", nu, "control_names"),
            param_names=_names(param_names, "p", n_p, "param_names"),
            state_units=_units(state_units, nx, "state_units"),
            control_units=_units(control_units, nu, "control_units"),
            param_units=_units(param_units, n_p, "param_units"),
            x_lb=_bounds(x_lb, nx, -np.inf, "x_lb"),
            x_ub=_bounds(x_ub, nx, np.inf, "x_ub"),
            u_lb=_bounds(u_lb, nu, -np.inf, "u_lb"),
            u_ub=_bounds(u_ub, nu, np.inf, "u_ub"),
            p_nominal=_bounds(p_nominal, n_p, 0.0, "p_nominal"),
            meta=dict(meta or {}),
        )

    # ------------------------------------------------------------------ dimensions
    @property
    def nx(self) -> int:
        """Number of states."""
        return self.f.numel_in(0)

    @property
    def nu(self) -> int:
        """Number of controls."""
        return self.f.numel_in(1)

    @property
    def np(self) -> int:
        """Number of parameters."""
        return self.f.numel_in(2)

    def state_index(self, name: str) -> int:
        """Index of the state called ``name``."""
        return self._index(name, self.state_names, "state")

    def control_index(self, name: str) -> int:
        """Index of the control called ``name``."""
        return self._index(name, self.control_names, "control")

    def param_index(self, name: str) -> int:
        """Index of the parameter called ``name``."""
        return self._index(name, self.param_names, "parameter")

    def _index(self, name: str, names: tuple[str, ...], what: str) -> int:
        try:
            return names.index(name)
        except ValueError:
            raise UnknownNameError(
                f"{self.name}: unknown {what} {name!r}; expected one of {list(names)}") from None

    # ------------------------------------------------------------------ evaluation
    def params(self, p: Any = None) -> Any:
        """Parameters to use: ``p`` if given (vector or {name: value}), else the nominal ones."""
        if p is None:
            return ca.DM(self.p_nominal)
        if isinstance(p, Mapping):
            values = self.p_nominal.copy()
            for key, val in p.items():
                values[self.param_index(key)] = numeric_vector(val, 1, f"{self.name}: "
                                                               f"parameter {key!r}")[0]
            return ca.DM(values)
        return column(p, self.np, f"{self.name}: p")

    def rhs(self, x: Any, u: Any, p: Any = None) -> Any:
        """ẋ = f(x, u, p): numbers in, numpy (nx,) out; symbols in, symbols out."""
        symbolic = is_symbolic(x, u, p)
        xc = column(x, self.nx, f"{self.name}: x")
        uc = column(u, self.nu, f"{self.name}: u")
        return to_output(self.f(xc, uc, self.params(p)), symbolic)

    __call__ = rhs

    def with_parameters(self, values: Mapping[str, float] | Any) -> Model:
        """A copy whose nominal parameters are replaced (by name or as a full vector)."""
        new = np.array(ca.DM(self.params(values)).full()).reshape(-1)
        return replace(self, p_nominal=new)

    def with_bounds(self, *, x_lb: Any = None, x_ub: Any = None, u_lb: Any = None,
                    u_ub: Any = None) -> Model:
        """A copy with some default bounds replaced."""
        return replace(
            self,
            x_lb=self.x_lb if x_lb is None else _bounds(x_lb, self.nx, -np.inf, "x_lb"),
            x_ub=self.x_ub if x_ub is None else _bounds(x_ub, self.nx, np.inf, "x_ub"),
            u_lb=self.u_lb if u_lb is None else _bounds(u_lb, self.nu, -np.inf, "u_lb"),
            u_ub=self.u_ub if u_ub is None else _bounds(u_ub, self.nu, np.inf, "u_ub"),
        )

    # ------------------------------------------------------------------ discretisation
    def discretize(self, dt: float | None = None, method: str = "rk4",
                   substeps: int = 1) -> ca.Function:
        """One step of length ``dt`` with the control held constant.

        Returns ``F(x, u, p) -> x_next`` when ``dt`` is a number, or
        ``F(x, u, p, dt) -> x_next`` when ``dt`` is None (a free step, for free final time).
        ``method``: an explicit RK name of ``EXPLICIT_RK_TABLEAUS`` (``substeps`` steps of
        ``dt / substeps``), or ``"cvodes"`` (adaptive BDF, tolerances 1e-10).
        """
        if not isinstance(substeps, (int, np.integer)) or isinstance(substeps, bool) \
                or substeps < 1:
            raise InvalidInputError(f"substeps: expected an integer >= 1, got {substeps!r}")
        if dt is not None and (not isinstance(dt, (int, float, np.floating, np.integer))
                               or isinstance(dt, bool) or not np.isfinite(dt) or not dt > 0):
            raise InvalidInputError(f"dt: expected a positive step in s, got {dt!r}")
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        p = ca.SX.sym("p", self.np)
        h = ca.SX.sym("dt")
        if method == "cvodes":
            return self._cvodes_step(dt)
        if method not in EXPLICIT_RK_TABLEAUS:
            raise UnknownNameError(
                f"method: unknown {method!r}; expected 'cvodes' or one of "
                f"{sorted(EXPLICIT_RK_TABLEAUS)}")
        a_rows, b = EXPLICIT_RK_TABLEAUS[method]
        step = h / substeps
        xk = x
        for _ in range(substeps):
            ks: list[Any] = []
            for row in a_rows:
                xs = xk
                for aij, kj in zip(row, ks):
                    if aij != 0.0:
                        xs = xs + step * aij * kj
                ks.append(self.f(xs, u, p))
            xk = xk + step * sum(bi * ki for bi, ki in zip(b, ks) if bi != 0.0)
        fn = ca.Function(f"{self.name}_{method}", [x, u, p, h], [xk],
                         ["x", "u", "p", "dt"], ["x_next"])
        if dt is None:
            return fn
        return ca.Function(f"{self.name}_{method}_dt", [x, u, p], [fn(x, u, p, dt)],
                           ["x", "u", "p"], ["x_next"])

    def _cvodes_step(self, dt: float | None) -> ca.Function:
        x = ca.MX.sym("x", self.nx)
        u = ca.MX.sym("u", self.nu)
        p = ca.MX.sym("p", self.np)
        h = ca.MX.sym("dt")
        xs = ca.SX.sym("x", self.nx)
        us = ca.SX.sym("u", self.nu)
        ps = ca.SX.sym("p", self.np)
        hs = ca.SX.sym("dt")
        # time scaled to [0, 1] so that the step length is a parameter
        dae = {"x": xs, "p": ca.vertcat(us, ps, hs), "ode": hs * self.f(xs, us, ps)}
        integ = ca.integrator(f"{casadi_identifier(self.name)}_cvodes", "cvodes", dae, 0.0, 1.0,
                              {"abstol": 1e-10, "reltol": 1e-10})
        out = integ(x0=x, p=ca.vertcat(u, p, h))["xf"]
        fn = ca.Function(f"{self.name}_cvodes_step", [x, u, p, h], [out],
                         ["x", "u", "p", "dt"], ["x_next"])
        if dt is None:
            return fn
        return ca.Function(f"{self.name}_cvodes_dt", [x, u, p], [fn(x, u, p, dt)],
                           ["x", "u", "p"], ["x_next"])

    def linearize(self, x: Any, u: Any, p: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """Jacobians A = ∂f/∂x (nx, nx) and B = ∂f/∂u (nx, nu) at a numeric point."""
        xv = numeric_vector(x, self.nx, f"{self.name}: x")
        uv = numeric_vector(u, self.nu, f"{self.name}: u")
        a, b = self._jacobians()(xv, uv, self.params(p))
        return np.array(a.full()), np.array(b.full())

    def _jacobians(self) -> ca.Function:
        """(x, u, p) -> (∂f/∂x, ∂f/∂u), built once per model."""
        cached = self.__dict__.get("_jacobian_fn")
        if cached is None:
            xs, us, ps = self.symbols()
            fx = self.f(xs, us, ps)
            cached = ca.Function("linearization", [xs, us, ps],
                                 [ca.jacobian(fx, xs), ca.jacobian(fx, us)])
            object.__setattr__(self, "_jacobian_fn", cached)   # frozen dataclass: a cache
        return cached

    def symbols(self, kind: type = ca.SX) -> tuple[Any, Any, Any]:
        """Fresh symbols (x, u, p) of this model's sizes."""
        return kind.sym("x", self.nx), kind.sym("u", self.nu), kind.sym("p", self.np)
