"""``Model``: a continuous-time system xdot = f(x, u, p) as a CasADi Function, or a
discrete-time one x⁺ = F(x, u, p) with its sample time (``Model.discrete``).

One object serves trajectory optimisation, MPC, linearisation and simulation. States,
controls and parameters have names, units, default bounds and nominal values.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import casadi as ca
import numpy as np

from models._checks import (
    column,
    is_symbolic,
    numeric_vector,
    ordered_bounds,
    time_major,
    to_output,
)
from models.dae import algebraic_solver, dae_step
from models.errors import DimensionError, InvalidInputError, NonFiniteError, UnknownNameError
from models.integrators import (
    GuardedFunction,
    cvodes,
    explicit_rk_step,
    guard,
    implicit_step_function,
    semi_implicit_euler_step,
)
from models.tableaus import EXPLICIT_TABLEAUS, IMPLICIT_TABLEAUS, TABLEAUS
from solvers.checks import vector
from solvers.names import casadi_identifier


def _names(given: Sequence[str] | None, prefix: str, n: int, what: str) -> tuple[str, ...]:
    if given is None:
        return tuple(f"{prefix}{i}" for i in range(n))
    names = tuple(given)
    if len(names) != n:
        raise DimensionError(f"{what}: expected {n} names, got {len(names)}")
    if len(set(names)) != n:
        raise InvalidInputError(f"{what}: names must be unique, got {names}")
    return names


def _integer_at_least(value: Any, low: int, what: str) -> int:
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < low:
        raise InvalidInputError(f"{what}: expected an integer >= {low}, got {value!r}")
    return int(value)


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
    """(n,) bounds: None gives ``default``, a scalar is repeated, NaN is refused."""
    return vector(given, n, what, default)


def _sample_time(dt: Any, what: str) -> float:
    """A positive finite sample time in s."""
    if not isinstance(dt, (int, float, np.floating, np.integer)) or isinstance(dt, bool) \
            or not np.isfinite(dt) or not dt > 0:
        raise InvalidInputError(f"{what}: expected a positive sample time in s, got {dt!r}")
    return float(dt)


def _checked_bounds(lb: np.ndarray, ub: np.ndarray, what: str) -> tuple[np.ndarray, np.ndarray]:
    ordered_bounds(lb, ub, what)
    return lb, ub


@dataclass(frozen=True, eq=False)
class Model:
    """Continuous-time system ẋ = f(x, u, p), or discrete-time x⁺ = F(x, u, p).

    Attributes:
        name: short name of the system.
        f: CasADi Function ``f(x[nx], u[nu], p[np]) -> xdot[nx]``; for a discrete model
            (``is_discrete``, built by ``Model.discrete``) the step ``F(x, u, p) -> x_next``
            over one sample time ``dt``.
        state_names, control_names, param_names: names, in order.
        state_units, control_units, param_units: SI unit strings, in order.
        x_lb, x_ub, u_lb, u_ub: default bounds, shape (nx,) and (nu,); ±inf where free.
        p_nominal: nominal parameter values, shape (np,).
        meta: free-form hints for other code (e.g. ``{"xy": (0, 1)}`` for a planar path,
            ``{"chain": chain}`` for an arm). Never used for the physics.
        dt: sample time (s) of a discrete model; None for a continuous one.
        f_dae: for a semi-explicit index-1 DAE (``from_expressions(..., z=, alg=)``) the
            Function ``(x, z, u, p) -> (ode[nx], alg[nz])``: ẋ = ode, 0 = alg; then ``f`` is
            the same ODE with z eliminated (z solved from alg = 0 by Newton from ``z_guess``:
            an MX Function, numeric or MX use only). None for an ODE.
        algebraic_names: names of the algebraic states z, in order (nz).
        z_guess: (nz,) start of the Newton iteration that solves alg = 0 for z.
        z_lb, z_ub: (nz,) bounds of the algebraic states, imposed where a transcription has
            them as variables (collocation points, implicit RK stages); ±inf where free.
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
    dt: float | None = None
    f_dae: ca.Function | None = None
    algebraic_names: tuple[str, ...] = ()
    z_guess: np.ndarray = field(default_factory=lambda: np.zeros(0))
    z_lb: np.ndarray = field(default_factory=lambda: np.zeros(0))
    z_ub: np.ndarray = field(default_factory=lambda: np.zeros(0))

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
        z: ca.SX | ca.MX | None = None,
        alg: ca.SX | ca.MX | None = None,
        algebraic_names: Sequence[str] | None = None,
        z_guess: Any = None,
        z_lb: Any = None,
        z_ub: Any = None,
    ) -> Model:
        """Build a model from symbolic x (nx), u (nu), p (np) and the expression xdot (nx).

        A semi-explicit index-1 DAE: ``z`` the algebraic states (nz symbols, xdot may depend
        on them) and ``alg`` the residual g(x, z, u, p) (nz entries, ∂g/∂z invertible), so
        that ẋ = xdot(x, z, u, p), 0 = g(x, z, u, p); ``z_guess`` (nz,) starts the Newton
        iteration that solves g = 0 for z (default 0); ``z_lb``, ``z_ub`` its bounds.
        Collocation and multiple shooting (implicit RK) keep z as NLP variables (bounded);
        simulation and validation use IDAS.
        """
        if p is None:
            p = type(x).sym("p", 0)
        nx = x.numel()
        if xdot.numel() != nx:
            raise DimensionError(f"{name}: xdot must have nx = {nx} entries, got {xdot.numel()}")
        _check_name(name)
        options = dict(state_names=state_names, control_names=control_names,
                       param_names=param_names, state_units=state_units,
                       control_units=control_units, param_units=param_units, x_lb=x_lb,
                       x_ub=x_ub, u_lb=u_lb, u_ub=u_ub, p_nominal=p_nominal, meta=meta)
        if (z is None) != (alg is None):
            raise InvalidInputError(f"{name}: give both z (algebraic states) and alg (their "
                                    "residual), or neither")
        if z is not None:
            model = cls._from_dae(name, x, z, u, p, xdot, alg, algebraic_names, z_guess,
                                  options)
            nz = model.nz
            lb, ub = _checked_bounds(_bounds(z_lb, nz, -np.inf, "z_lb"),
                                     _bounds(z_ub, nz, np.inf, "z_ub"), f"{name}: z_lb/z_ub")
            return replace(model, z_lb=lb, z_ub=ub)
        f = ca.Function(f"{casadi_identifier(name)}_f", [x, u, p], [ca.vec(xdot)],
                        ["x", "u", "p"], ["xdot"])
        return cls.from_function(name, f, **options)

    @classmethod
    def _from_dae(cls, name: str, x: Any, z: Any, u: Any, p: Any, xdot: Any, alg: Any,
                  algebraic_names: Sequence[str] | None, z_guess: Any,
                  options: dict[str, Any]) -> Model:
        """The DAE model: f_dae, and f with z eliminated by a Newton rootfinder."""
        nz = int(z.numel())
        if nz < 1 or int(alg.numel()) != nz:
            raise DimensionError(f"{name}: alg must have nz = {nz} entries (one per algebraic "
                                 f"state, nz >= 1), got {int(alg.numel())}")
        base = casadi_identifier(name)
        try:
            f_dae = ca.Function(f"{base}_dae", [x, z, u, p], [ca.vec(xdot), ca.vec(alg)],
                                ["x", "z", "u", "p"], ["ode", "alg"])
        except RuntimeError as exc:
            raise InvalidInputError(f"{name}: x, z, u, p must be symbols and xdot, alg "
                                    f"expressions of them: {str(exc).splitlines()[-1]}") \
                from None
        guess = vector(z_guess, nz, "z_guess", 0.0, allow_inf=False)
        z_of = algebraic_solver(name, f_dae, guess)
        xm, um, pm = (ca.MX.sym(n, f_dae.numel_in(i)) for n, i in (("x", 0), ("u", 2),
                                                                  ("p", 3)))
        f = guard(ca.Function(f"{base}_f", [xm, um, pm], [f_dae(xm, z_of(xm, um, pm), um,
                                                                 pm)[0]],
                              ["x", "u", "p"], ["xdot"]), f"{name}: algebraic states")
        return replace(cls.from_function(name, f, **options), f_dae=f_dae,
                       algebraic_names=_names(algebraic_names, "z", nz, "algebraic_names"),
                       z_guess=guess)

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
        x_lb, x_ub = _checked_bounds(_bounds(x_lb, nx, -np.inf, "x_lb"),
                                     _bounds(x_ub, nx, np.inf, "x_ub"), f"{name}: x_lb/x_ub")
        u_lb, u_ub = _checked_bounds(_bounds(u_lb, nu, -np.inf, "u_lb"),
                                     _bounds(u_ub, nu, np.inf, "u_ub"), f"{name}: u_lb/u_ub")
        return cls(
            name=name,
            f=f,
            state_names=_names(state_names, "x", nx, "state_names"),
            control_names=_names(control_names, "u", nu, "control_names"),
            param_names=_names(param_names, "p", n_p, "param_names"),
            state_units=_units(state_units, nx, "state_units"),
            control_units=_units(control_units, nu, "control_units"),
            param_units=_units(param_units, n_p, "param_units"),
            x_lb=x_lb,
            x_ub=x_ub,
            u_lb=u_lb,
            u_ub=u_ub,
            p_nominal=vector(p_nominal, n_p, "p_nominal", 0.0, allow_inf=False),
            meta=dict(meta or {}),
        )

    @classmethod
    def discrete(
        cls,
        name: str,
        x: Any,
        u: Any,
        x_next: Any,
        p: Any = None,
        dt: float | None = None,
        **options: Any,
    ) -> Model:
        """A discrete-time model x⁺ = F(x, u, p) with sample time ``dt`` (s), from symbolic
        x (nx), u (nu), p (np) and the expression ``x_next`` (nx): do-mpc's discrete models,
        Crocoddyl's action models. ``options``: the keywords of ``from_expressions`` (names,
        units, bounds, p_nominal, meta).

        The model is marked (``is_discrete``, ``dt``) so that transcriptions and simulation
        use F as it is: ``discretize(dt)`` returns F for the model's own dt and refuses any
        other, ``models.simulate.simulate`` steps F, ``next_state`` evaluates it; ``rhs``
        (ẋ) is refused.
        """
        _check_name(name)
        step = _sample_time(dt, f"{name}: dt")
        if p is None:
            p = type(x).sym("p", 0)
        if x_next.numel() != x.numel():
            raise DimensionError(f"{name}: x_next must have nx = {x.numel()} entries, got "
                                 f"{x_next.numel()}")
        f = ca.Function(f"{casadi_identifier(name)}_F", [x, u, p], [ca.vec(x_next)],
                        ["x", "u", "p"], ["x_next"])
        return replace(cls.from_function(name, f, **options), dt=step)

    @property
    def is_discrete(self) -> bool:
        """True for a discrete-time model x⁺ = F(x, u, p) (``Model.discrete``)."""
        return self.dt is not None

    # ------------------------------------------------------------------ dimensions
    @property
    def nz(self) -> int:
        """Number of algebraic states (0 for an ODE or a discrete model)."""
        return 0 if self.f_dae is None else int(self.f_dae.numel_in(1))

    @property
    def z_function(self) -> ca.Function:
        """``(x, u, p) -> z`` solving g(x, z, u, p) = 0 by Newton from ``z_guess`` (an MX
        Function; its failure at a numeric call raises SimulationError). DAE models only."""
        if self.f_dae is None:
            raise InvalidInputError(f"{self.name}: z_function needs a DAE model (nz = 0)")
        cached = self.__dict__.get("_z_function")
        if cached is None:
            cached = algebraic_solver(self.name, self.f_dae, self.z_guess)
            object.__setattr__(self, "_z_function", cached)   # frozen dataclass: a cache
        return cached

    def algebraic(self, x: Any, u: Any, p: Any = None) -> np.ndarray:
        """The algebraic states z solving g(x, z, u, p) = 0 at numeric points: x (nx,) and u
        (nu,) give (nz,); x (K, nx) and u (K, nu) give (K, nz). SimulationError when Newton
        fails to converge."""
        if self.f_dae is None:
            raise InvalidInputError(f"{self.name}: algebraic needs a DAE model (nz = 0)")
        xa, ua = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
        if xa.ndim == 1:
            xv = numeric_vector(xa, self.nx, f"{self.name}: x")
            uv = numeric_vector(ua, self.nu, f"{self.name}: u")
            return np.array(self.z_function(xv, uv, self.params(p)).full()).reshape(-1)
        xt = time_major(xa, self.nx, f"{self.name}: x", rows=None)
        ut = time_major(ua, self.nu, f"{self.name}: u", rows=xt.shape[0])
        fn = self.z_function.map(xt.shape[0])
        out = fn(xt.T, ut.T, ca.repmat(self.params(p), 1, xt.shape[0]))
        return np.array(ca.DM(out).full()).T.reshape(xt.shape[0], self.nz)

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
        """ẋ = f(x, u, p): numbers in, numpy (nx,) out; symbols in, symbols out. Refused for
        a discrete model (it has no ẋ: ``next_state``)."""
        if self.is_discrete:
            raise InvalidInputError(f"{self.name}: a discrete model (dt = {self.dt} s) has no "
                                    "xdot; use next_state(x, u, p) or discretize(dt)")
        return self._evaluate(x, u, p, "xdot")

    __call__ = rhs

    def next_state(self, x: Any, u: Any, p: Any = None) -> Any:
        """x⁺ = F(x, u, p) of a discrete model, one sample time ``dt`` later: numbers in,
        numpy (nx,) out; symbols in, symbols out."""
        if not self.is_discrete:
            raise InvalidInputError(f"{self.name}: next_state needs a discrete model; a "
                                    "continuous one steps through discretize(dt)")
        return self._evaluate(x, u, p, "x_next")

    def _evaluate(self, x: Any, u: Any, p: Any, what: str) -> Any:
        symbolic = is_symbolic(x, u, p)
        xc = column(x, self.nx, f"{self.name}: x")
        uc = column(u, self.nu, f"{self.name}: u")
        out = to_output(self.f(xc, uc, self.params(p)), symbolic)
        if not symbolic and not np.all(np.isfinite(out)):
            raise NonFiniteError(
                f"{self.name}: {what} is not finite at x = {np.asarray(ca.DM(xc).full()).ravel()},"
                f" u = {np.asarray(ca.DM(uc).full()).ravel()} (entries "
                f"{np.flatnonzero(~np.isfinite(out)).tolist()}): a singular model at this point "
                "(e.g. a zero mass or length)")
        return out

    def with_parameters(self, values: Mapping[str, float] | Any) -> Model:
        """A copy whose nominal parameters are replaced (by name or as a full vector)."""
        new = np.array(ca.DM(self.params(values)).full()).reshape(-1)
        return replace(self, p_nominal=new)

    def with_bounds(self, *, x_lb: Any = None, x_ub: Any = None, u_lb: Any = None,
                    u_ub: Any = None) -> Model:
        """A copy with some default bounds replaced (lower <= upper is checked)."""
        new_x_lb = self.x_lb if x_lb is None else _bounds(x_lb, self.nx, -np.inf, "x_lb")
        new_x_ub = self.x_ub if x_ub is None else _bounds(x_ub, self.nx, np.inf, "x_ub")
        new_u_lb = self.u_lb if u_lb is None else _bounds(u_lb, self.nu, -np.inf, "u_lb")
        new_u_ub = self.u_ub if u_ub is None else _bounds(u_ub, self.nu, np.inf, "u_ub")
        _checked_bounds(new_x_lb, new_x_ub, f"{self.name}: x_lb/x_ub")
        _checked_bounds(new_u_lb, new_u_ub, f"{self.name}: u_lb/u_ub")
        return replace(self, x_lb=new_x_lb, x_ub=new_x_ub, u_lb=new_u_lb, u_ub=new_u_ub)

    # ------------------------------------------------------------------ discretisation
    def discretize(self, dt: float | None = None, method: str = "rk4", substeps: int = 1, *,
                   n_q: int | None = None) -> ca.Function:
        """One step of length ``dt`` (s) with the control held constant.

        Returns ``F(x, u, p) -> x_next`` when ``dt`` is a number, or
        ``F(x, u, p, dt) -> x_next`` when ``dt`` is None (a free step, for free final time).
        ``method``: a tableau of ``models.tableaus.TABLEAUS`` (explicit: euler, midpoint, heun,
        rk3, rk4, rk38; implicit: gauss1-4, radau1-3, stages solved by Newton), or
        ``"semi_implicit_euler"`` (x = (q, v) with ``n_q`` positions, from the argument or
        ``meta["n_q"]``), each with ``substeps`` steps of ``dt / substeps``; or ``"cvodes"``
        (adaptive BDF, tolerances 1e-10). Integration failures raise ``SimulationError``.
        A DAE model (nz > 0) steps with IDAS for ``"cvodes"`` / ``"idas"``, with z at the
        stages for an implicit tableau, on the ODE with z eliminated for an explicit one.

        A discrete model is its own discretisation: its F for ``dt`` equal to the model's
        (to 1e-12 relative); any other dt, a free step (None) or substeps > 1 are refused.
        """
        substeps = _integer_at_least(substeps, 1, "substeps")
        if self.is_discrete:
            return self._own_step(dt, substeps)
        if dt is not None and (not isinstance(dt, (int, float, np.floating, np.integer))
                               or isinstance(dt, bool) or not np.isfinite(dt) or not dt > 0):
            raise InvalidInputError(f"dt: expected a positive step in s, got {dt!r}")
        if not isinstance(method, str):
            raise UnknownNameError(f"method: expected an integrator name (str), got {method!r}")
        base = f"{casadi_identifier(self.name)}_{method}"
        if self.nz:
            fn: ca.Function = dae_step(self, method, substeps, base)
        elif method == "cvodes":
            fn = self._cvodes_step()
        elif method in IMPLICIT_TABLEAUS:
            fn = implicit_step_function(self.f, self.nx, self.nu, self.np, method, substeps,
                                        name=base)
        elif method in EXPLICIT_TABLEAUS or method == "semi_implicit_euler":
            x, u, p = self.symbols()
            h = ca.SX.sym("dt")
            if method == "semi_implicit_euler":
                x_next = semi_implicit_euler_step(self.f, x, u, p, h, self._n_q(n_q), substeps)
            else:
                x_next = explicit_rk_step(self.f, x, u, p, h, method, substeps).x_next
            fn = ca.Function(base, [x, u, p, h], [x_next], ["x", "u", "p", "dt"], ["x_next"])
        else:
            raise UnknownNameError(
                f"method: unknown {method!r}; expected 'cvodes', 'semi_implicit_euler' or one "
                f"of {sorted(TABLEAUS)}")
        if dt is None:
            return fn
        x, u, p = self.symbols(ca.MX if fn.is_a("MXFunction") else ca.SX)
        fixed = ca.Function(f"{base}_dt", [x, u, p], [fn(x, u, p, float(dt))],
                            ["x", "u", "p"], ["x_next"])
        return guard(fixed, f"{self.name}: {method} step") if isinstance(fn, GuardedFunction) \
            else fixed

    def _own_step(self, dt: Any, substeps: int) -> ca.Function:
        """F of a discrete model, for its own sample time only."""
        own = float(self.dt)  # type: ignore[arg-type]
        if dt is None or substeps != 1 or not isinstance(dt, (int, float, np.floating,
                                                             np.integer)) \
                or not abs(float(dt) - own) <= 1e-12 * own:
            raise InvalidInputError(
                f"{self.name}: a discrete model steps with its own sample time dt = {own} s "
                f"(one substep); got dt = {dt!r}, substeps = {substeps}")
        return self.f

    def _n_q(self, n_q: int | None) -> int:
        return self.position_count() if n_q is None else _integer_at_least(n_q, 1, "n_q")

    def position_count(self) -> int:
        """n_q of a state x = (q, v) (semi-implicit Euler): ``meta["n_q"]`` when given, else
        nx / 2 for an even nx (a mechanical model's positions and velocities)."""
        value = self.meta.get("n_q")
        if value is None:
            if self.nx % 2:
                raise InvalidInputError(
                    f"{self.name}: semi_implicit_euler needs x = (q, v): nx = {self.nx} is odd; "
                    "state the number of positions in meta['n_q'] (or the argument n_q)")
            return self.nx // 2
        return _integer_at_least(value, 1, "meta['n_q']")

    def _cvodes_step(self) -> GuardedFunction:
        xs, us, ps = self.symbols()
        hs = ca.SX.sym("dt")
        # time scaled to [0, 1] so that the step length is a parameter
        dae = {"x": xs, "p": ca.vertcat(us, ps, hs), "ode": hs * self.f(xs, us, ps)}
        integ = cvodes(f"{self.name}_cvodes", dae, 1.0, rtol=1e-10, atol=1e-10)
        x, u, p = self.symbols(ca.MX)
        h = ca.MX.sym("dt")
        out = integ(x0=x, p=ca.vertcat(u, p, h))["xf"]
        fn = ca.Function(f"{casadi_identifier(self.name)}_cvodes_step", [x, u, p, h], [out],
                         ["x", "u", "p", "dt"], ["x_next"])
        return guard(fn, f"{self.name}: cvodes step")

    def linearize(self, x: Any, u: Any, p: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """Jacobians A = ∂f/∂x (nx, nx) and B = ∂f/∂u (nx, nu) at a numeric point (of the step
        F for a discrete model: the discrete-time A and B)."""
        xv = numeric_vector(x, self.nx, f"{self.name}: x")
        uv = numeric_vector(u, self.nu, f"{self.name}: u")
        a, b = self._jacobians()(xv, uv, self.params(p))
        return np.array(a.full()), np.array(b.full())

    def _jacobians(self) -> ca.Function:
        """(x, u, p) -> (∂f/∂x, ∂f/∂u), built once per model."""
        cached = self.__dict__.get("_jacobian_fn")
        if cached is None:
            xs, us, ps = self.symbols(ca.MX if self.nz else ca.SX)
            fx = self.f(xs, us, ps)
            cached = ca.Function("linearization", [xs, us, ps],
                                 [ca.jacobian(fx, xs), ca.jacobian(fx, us)])
            object.__setattr__(self, "_jacobian_fn", cached)   # frozen dataclass: a cache
        return cached

    def symbols(self, kind: type = ca.SX) -> tuple[Any, Any, Any]:
        """Fresh symbols (x, u, p) of this model's sizes; ``kind``: ``casadi.SX`` or ``MX``."""
        if kind not in (ca.SX, ca.MX):
            raise InvalidInputError(f"kind: expected casadi.SX or casadi.MX, got {kind!r}")
        return kind.sym("x", self.nx), kind.sym("u", self.nu), kind.sym("p", self.np)
