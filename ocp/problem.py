"""``OCP``: the statement of an optimal control problem. It describes; it does not solve.

    min   ∫_{t0}^{t0+T} L(x, u, p, t) dt + Σ_k S(x_k, u_k, p, t_k) + M(x(t0), x(t0+T), p, T)
    s.t.  ẋ = f(x, u, p)                       (the model)
          lb <= h(x, u, p, t) <= ub           (path constraints, at the grid nodes)
          lb <= b(x(t0), x(t0+T), p, T) <= ub (boundary constraints)
          x_lb <= x <= x_ub, u_lb <= u <= u_ub, T_lb <= T <= T_ub, p_lb <= p_free <= p_ub
          + Σ_k Δu_kᵀ R Δu_k, min_rate h <= Δu_k <= max_rate h   (``rate_cost``,
                                                  ``rate_bounds``: ``ocp.terms``)

Any constraint may be soft (``soft="l1"`` or ``"l2"``, ``weight``): lb - s <= g <= ub + s with
slacks s >= 0 (one per component, per node for path constraints) and weight * Σ s (L1) or
weight * Σ s² (L2) added to the cost. The slacks of a path constraint are summed over the
nodes, not integrated over time (they do not scale with h). L1 is an exact penalty: when
weight exceeds the dual norm of the hard constraint's multipliers (the largest |λ| of its
rows, summed over the rows of one node sharing a slack) the soft problem has the hard
problem's solution, s = 0; a smaller weight, or an infeasible hard problem, gives the
violation that balances the cost. L2 is smooth but always violates an active constraint a
little (s = λ / (2 weight)). The solution reports the slacks (``traj.slack[name]``) and
validation reports a violated soft constraint as "soft, violated by v", not as a failure.

Expressions are written with the symbol handles of the problem, as in CasADi Opti::

    ocp = OCP(cartpole, N=100, T=2.0)
    ocp.running_cost(ocp.u ** 2)
    ocp.initial_state([0, 0, 0, 0])
    ocp.final_state([1, pi, 0, 0])
    ocp.subject_to(ocp.state("q1") <= 2)

``ocp.x``, ``ocp.u``, ``ocp.p``, ``ocp.t``, ``ocp.T`` are SX symbols (state, control, model
parameters, time in s, duration in s); ``ocp.x0`` and ``ocp.xf`` are the initial and final
states for boundary constraints and terminal costs. ``ocp.parameter(name, n, value)`` adds a
value that can change between solves without rebuilding (e.g. the measured state in MPC).
A transcription (``ocp.transcription``) turns the statement into an NLP; ``ocp.solve`` solves it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np

from ocp import guess as guesses
from ocp import terms
from ocp.constraints import (
    Constraint,
    FreeTime,
    _float_vector,
    _margin,
    parse_relation,
    soft_option,
)
from ocp.errors import DimensionError, InvalidInputError, NonFiniteError, UnknownNameError
from ocp.terms import RateTerms
from solvers.checks import float_array, integer, mapping

__all__ = ["OCP", "Constraint", "Expr", "FreeTime", "RateTerms"]

Expr = Any
"""A CasADi SX expression of the problem's symbols, or a callable returning one."""


def _check_discrete_horizon(model: Any, N: Any, T: Any) -> None:
    """A discrete model (x+ = F(x, u, p), sample time dt) fixes the grid: T = N dt."""
    if isinstance(T, FreeTime):
        raise InvalidInputError(
            f"model {model.name!r} is discrete-time (dt = {model.dt} s): its horizon is N dt, "
            "a free final time cannot be optimised; give T = N * dt")
    try:
        ok = abs(float(T) - float(N) * model.dt) <= 1e-9 * float(N) * model.dt
    except (TypeError, ValueError):
        return                      # the checks of N and T below give the error
    if not ok:
        raise InvalidInputError(
            f"model {model.name!r} is discrete-time (dt = {model.dt} s): the OCP grid must "
            f"step by dt, T = N dt = {float(N) * model.dt:g} s for N = {N}; got T = {T}")


class OCP:
    """An optimal control problem on ``model`` with ``N`` intervals.

    Args:
        model: the ``models.Model`` (ẋ = f(x, u, p)); bounds default to the model's.
        N: number of intervals of the time grid (uniform).
        T: duration in s (a number), or ``FreeTime(guess, lb, ub)`` for a free final time.
        t0: start time in s.
        name: label of the problem.
    """

    def __init__(self, model: Any, N: int, T: float | FreeTime, *, t0: float = 0.0,
                 name: str = "") -> None:
        if not hasattr(model, "f") or not hasattr(model, "nx"):
            raise InvalidInputError(f"model: expected a models.Model, got {type(model).__name__}")
        if getattr(model, "is_discrete", False):
            _check_discrete_horizon(model, N, T)
        if not isinstance(N, (int, np.integer)) or isinstance(N, bool) or N < 1:
            raise InvalidInputError(f"N: expected a positive integer number of intervals, "
                                    f"got {N!r}")
        self.model = model
        self.N = int(N)
        self.t0 = float(t0)
        if name is not None and not isinstance(name, str):
            raise InvalidInputError(f"name: expected a string or None, got {name!r}")
        self.name = name or model.name
        if isinstance(T, FreeTime):
            self.free_time: FreeTime | None = T
            self.T_value = float(T.guess)
        else:
            try:
                tv = float(T)
            except (TypeError, ValueError) as exc:
                raise InvalidInputError(f"T: expected a duration in s or FreeTime, got {T!r}") \
                    from exc
            if not (np.isfinite(tv) and tv > 0):
                raise InvalidInputError(f"T: expected a positive finite duration in s, got {T}")
            self.free_time = None
            self.T_value = tv
        nx, nu, n_p = model.nx, model.nu, model.np
        self.x = ca.SX.sym("x", nx)
        self.u = ca.SX.sym("u", nu)
        self.p = ca.SX.sym("p", n_p)
        self.t = ca.SX.sym("t")
        self.T = ca.SX.sym("T")
        self.x0 = ca.SX.sym("x0", nx)
        self.xf = ca.SX.sym("xf", nx)
        self.x_lb = np.array(model.x_lb, dtype=float)
        self.x_ub = np.array(model.x_ub, dtype=float)
        self.u_lb = np.array(model.u_lb, dtype=float)
        self.u_ub = np.array(model.u_ub, dtype=float)
        self.x_margin, self.u_margin = np.zeros(nx), np.zeros(nu)  # set_bounds(margin=)
        self.p_value = np.array(model.p_nominal, dtype=float)
        self.p_free = np.zeros(n_p, dtype=bool)
        self.p_lb = np.full(n_p, -np.inf)
        self.p_ub = np.full(n_p, np.inf)
        self.x_scale = np.ones(nx)
        self.u_scale = np.ones(nu)
        self.T_scale = 1.0
        self.p_scale = np.ones(n_p)
        self.lagrange: list[ca.SX] = []
        self.mayer: list[ca.SX] = []
        self.stage_terms: list[ca.SX] = []
        self.stage_terms_last: list[ca.SX] = []
        self.path: list[Constraint] = []
        self.boundary: list[Constraint] = []
        self.params: dict[str, tuple[ca.SX, np.ndarray]] = {}
        self.x_initial = np.full(nx, np.nan)
        self.x_final = np.full(nx, np.nan)
        self.guess_x: Any = None
        self.guess_u: Any = None
        self.guess_p: np.ndarray | None = None
        self.rate: RateTerms | None = None

    # ------------------------------------------------------------------ sizes, names
    @property
    def nx(self) -> int:
        """Number of states."""
        return int(self.model.nx)

    @property
    def nu(self) -> int:
        """Number of controls."""
        return int(self.model.nu)

    @property
    def n_p(self) -> int:
        """Number of model parameters."""
        return int(self.model.np)

    def __repr__(self) -> str:
        time = (f"T free in [{self.free_time.lb}, {self.free_time.ub}]" if self.free_time
                else f"T = {self.T_value} s")
        return (f"OCP({self.name!r}, N={self.N}, {time}, {len(self.path)} path and "
                f"{len(self.boundary)} boundary constraints)")

    def state(self, name: str) -> ca.SX:
        """The symbol of the state called ``name`` (an entry of ``ocp.x``)."""
        return self.x[self.model.state_index(name)]

    def control(self, name: str) -> ca.SX:
        """The symbol of the control called ``name`` (an entry of ``ocp.u``)."""
        return self.u[self.model.control_index(name)]

    def param(self, name: str) -> ca.SX:
        """The symbol of the model parameter ``name`` or of a problem parameter ``name``."""
        if not isinstance(name, str):
            raise InvalidInputError(f"param: expected a parameter name (str), got {name!r}")
        if name in self.params:
            return self.params[name][0]
        return self.p[self.model.param_index(name)]

    def initial(self, name: str) -> ca.SX:
        """x(t0) of the state ``name`` (an entry of ``ocp.x0``), for boundary expressions."""
        return self.x0[self.model.state_index(name)]

    def final(self, name: str) -> ca.SX:
        """x(t0 + T) of the state ``name`` (an entry of ``ocp.xf``)."""
        return self.xf[self.model.state_index(name)]

    # ------------------------------------------------------------------ expressions
    def _expr(self, expr: Expr, what: str, terminal: bool = False) -> ca.SX:
        if callable(expr) and not isinstance(expr, (ca.SX, ca.MX, ca.DM)):
            expr = expr(self.xf, self.p, self.T) if terminal else expr(self.x, self.u, self.p,
                                                                          self.t)
        if isinstance(expr, ca.MX):
            raise InvalidInputError(f"{what}: expected an SX expression of ocp.x, ocp.u, ... "
                                    "(got MX); build expressions from the OCP's symbols")
        if isinstance(expr, (int, float, np.ndarray, ca.DM, list, tuple)):
            expr = ca.SX(ca.DM(float_array(expr, what, "an SX expression or numbers")))
        if not isinstance(expr, ca.SX):
            raise InvalidInputError(f"{what}: expected a CasADi SX expression, got "
                                    f"{type(expr).__name__}")
        expr = ca.vec(expr)
        allowed = [self.x, self.u, self.p, self.t, self.T, self.x0, self.xf,
                   *[s for s, _ in self.params.values()]]
        prims = [e for a in allowed for e in ca.symvar(a)]
        for sym in ca.symvar(expr):
            if not any(ca.is_equal(sym, e) for e in prims):
                raise InvalidInputError(
                    f"{what}: the expression uses the symbol {sym.name()!r}, which is not one "
                    "of this OCP's (ocp.x, ocp.u, ocp.p, ocp.t, ocp.T, ocp.x0, ocp.xf, "
                    "parameters)")
        return expr

    def _check_free_of(self, expr: ca.SX, symbols: Sequence[ca.SX], names: str, what: str) -> None:
        for s in symbols:
            if s.numel() and ca.depends_on(expr, s):
                raise InvalidInputError(f"{what}: must not depend on {names}")

    # ------------------------------------------------------------------ costs
    def running_cost(self, expr: Expr) -> OCP:
        """Add ∫ L dt: ``expr`` of ocp.x, ocp.u, ocp.p, ocp.t, ocp.T and parameters, or a
        callable ``(x, u, p, t) -> L``."""
        e = self._expr(expr, "running_cost")
        if e.numel() != 1:
            raise DimensionError(f"running_cost: expected a scalar, got {e.shape}")
        self._check_free_of(e, [self.x0, self.xf], "ocp.x0 / ocp.xf", "running_cost")
        self.lagrange.append(e)
        return self

    def stage_cost(self, expr: Expr, include_last: bool = False) -> OCP:
        """Add Σ_k L(x_k, u_k, p, t_k), summed at the grid nodes k = 0..N-1 (not integrated,
        not multiplied by dt): rockit's ``ocp.sum``, do-mpc's ``lterm``. acados and Crocoddyl
        sum dt · L: write ``stage_cost(ocp.dt * L)`` for their meaning. ``include_last`` adds
        L(x_N, t_N) at the last node (then L must not depend on ocp.u: x_N has no control).
        Every transcription and the MPC sum the same terms."""
        e = self._expr(expr, "stage_cost")
        if e.numel() != 1:
            raise DimensionError(f"stage_cost: expected a scalar, got {e.shape}")
        self._check_free_of(e, [self.x0, self.xf], "ocp.x0 / ocp.xf", "stage_cost")
        if include_last:
            self._check_free_of(e, [self.u], "ocp.u (include_last=True: the last node has no "
                                "control)", "stage_cost")
            self.stage_terms_last.append(e)
        self.stage_terms.append(e)
        return self

    def rate_cost(self, weight: Any, u_prev: Any = None) -> OCP:
        """Add Σ_k Δu_kᵀ R Δu_k, Δu_k = u_k - u_{k-1} (per sample, not divided by h: do-mpc's
        ``set_rterm``), R = diag(weight) for a (nu,) weight, or the (nu, nu) PSD matrix;
        k = 0 with u_{-1} = ``u_prev`` (nu,) when given. See ``ocp.terms`` for which control
        values each transcription differences; in MPC u_prev is the applied input. A second
        call replaces the weight."""
        terms.declare(self, weight=weight, u_prev=u_prev)
        return self

    def rate_bounds(self, max_rate: Any, min_rate: Any = None, u_prev: Any = None) -> OCP:
        """min_rate h <= u_k - u_{k-1} <= max_rate h (units of u per s, (nu,) or one value;
        min_rate defaults to -max_rate; ±inf: no limit), with k = 0 when ``u_prev`` is
        given. ``MPC`` imposes the same limits (its ``input_rate=`` overrides them). A second
        call replaces the limits."""
        terms.declare(self, max_rate=max_rate, min_rate=min_rate, u_prev=u_prev)
        return self

    @property
    def dt(self) -> Any:
        """The grid step T / N in s: a float, or an SX expression of ocp.T when T is free."""
        if self.free_time is not None:
            return self.T / self.N
        return self.T_value / self.N

    def terminal_cost(self, expr: Expr) -> OCP:
        """Add M: ``expr`` of ocp.xf (ocp.x also means x(t0+T) here), ocp.x0, ocp.p, ocp.T and
        parameters, or a callable ``(xf, p, T) -> M``. Minimum time: ``terminal_cost(ocp.T)``."""
        e = self._expr(expr, "terminal_cost", terminal=True)
        if e.numel() != 1:
            raise DimensionError(f"terminal_cost: expected a scalar, got {e.shape}")
        self._check_free_of(e, [self.u, self.t], "ocp.u or ocp.t", "terminal_cost")
        self.mayer.append(ca.substitute(e, self.x, self.xf))
        return self

    # ------------------------------------------------------------------ constraints
    def path_constraint(self, expr: Expr, lb: Any = -np.inf, ub: Any = 0.0,
                        name: str = "", margin: Any = 0.0, soft: str | None = None,
                        weight: float = 1e3) -> OCP:
        """lb <= h(x, u, p, t) <= ub at every node of the grid (and interior collocation
        points where the transcription has them). A constraint free of ocp.u is also imposed
        at the final node. ``margin`` (>= 0, one or per component, units of h): the NLP
        imposes [lb + margin, ub - margin], validation checks the true [lb, ub]. ``soft``
        (``"l1"``, ``"l2"``) with ``weight`` (cost per unit (L1) or unit² (L2) of violation of
        h, per node): a soft constraint (see the module docstring)."""
        soft, weight = soft_option(soft, weight, "path_constraint")
        e = self._expr(expr, "path_constraint")
        self._check_free_of(e, [self.x0, self.xf], "ocp.x0 / ocp.xf (use boundary_constraint)",
                            "path_constraint")
        lbv, ubv = self._bounds_pair(lb, ub, e.numel(), "path_constraint")
        mv = _margin(margin, e.numel(), lbv, ubv, "path_constraint")
        self.path.append(Constraint(name or f"path{len(self.path)}", e, lbv + mv, ubv - mv,
                                    mv if np.any(mv) else None, soft, weight))
        return self

    def bounded(self, lb: Any, expr: Expr, ub: Any, name: str = "", margin: Any = 0.0,
                soft: str | None = None, weight: float = 1e3) -> OCP:
        """lb <= expr <= ub: a path constraint, or a boundary one if it uses ocp.x0 / ocp.xf
        (``margin``: see ``path_constraint``; path constraints only; ``soft``, ``weight``:
        a soft constraint)."""
        e = self._expr(expr, "bounded")
        if ca.depends_on(e, ca.vertcat(self.x0, self.xf)):
            if np.any(np.asarray(margin, dtype=float) != 0):
                raise InvalidInputError("bounded: margin is for path constraints only")
            return self.boundary_constraint(e, lb, ub, name, soft=soft, weight=weight)
        return self.path_constraint(e, lb, ub, name, margin, soft=soft, weight=weight)

    def boundary_constraint(self, expr: Expr, lb: Any = 0.0, ub: Any = 0.0,
                            name: str = "", soft: str | None = None,
                            weight: float = 1e3) -> OCP:
        """lb <= b(x0, xf, p, T) <= ub, with ocp.x0, ocp.xf, ocp.p, ocp.T and parameters
        (``soft``, ``weight``: a soft constraint, one slack per component)."""
        soft, weight = soft_option(soft, weight, "boundary_constraint")
        e = self._expr(expr, "boundary_constraint", terminal=True)
        self._check_free_of(e, [self.x, self.u, self.t], "ocp.x, ocp.u or ocp.t (use ocp.x0 and "
                            "ocp.xf)", "boundary_constraint")
        lbv, ubv = self._bounds_pair(lb, ub, e.numel(), "boundary_constraint")
        self.boundary.append(Constraint(name or f"boundary{len(self.boundary)}", e, lbv, ubv,
                                        soft=soft, weight=weight))
        return self

    def subject_to(self, relation: ca.SX, name: str = "", soft: str | None = None,
                   weight: float = 1e3) -> OCP:
        """Add ``a <= b``, ``a >= b`` or ``a == b`` (element-wise), as in Opti, or a chain
        ``lb <= (expr <= ub)`` (write the parentheses: Python turns ``lb <= e <= ub`` into
        ``(lb <= e) and (e <= ub)``, which CasADi refuses). ``soft``, ``weight``: a soft
        constraint. Relations using ocp.x0 / ocp.xf become boundary constraints, others path
        constraints.
        """
        expr, lbs, ubs = parse_relation(relation)
        return self.bounded(lbs, expr, ubs, name, soft=soft, weight=weight)

    def initial_state(self, value: Any) -> OCP:
        """x(t0) = value: (nx,) numbers (NaN leaves an entry free), {name: value}, or an SX
        expression of problem parameters (e.g. ``ocp.parameter("x_meas", nx)``). Replaces an
        earlier ``initial_state``."""
        return self._boundary_state(value, "initial")

    def final_state(self, value: Any) -> OCP:
        """x(t0 + T) = value, like ``initial_state``."""
        return self._boundary_state(value, "final")

    def _boundary_state(self, value: Any, which: str) -> OCP:
        sym = self.x0 if which == "initial" else self.xf
        store = self.x_initial if which == "initial" else self.x_final
        # a new initial / final state replaces the previous one
        self.boundary = [b for b in self.boundary if b.name != f"{which}_state"]
        store[:] = np.nan
        if isinstance(value, ca.SX):
            e = self._expr(value, f"{which}_state")
            if e.numel() != self.nx:
                raise DimensionError(f"{which}_state: expected {self.nx} entries, got {e.numel()}")
            return self.boundary_constraint(sym - e, 0.0, 0.0, name=f"{which}_state")
        if isinstance(value, Mapping):
            vals = np.full(self.nx, np.nan)
            for key, v in value.items():
                vals[self.model.state_index(key)] = float(v)
        else:
            vals = _float_vector(value, self.nx, f"{which}_state")
        if np.any(np.isinf(vals)):
            raise NonFiniteError(f"{which}_state: expected finite values or NaN (free), got {vals}")
        idx = np.flatnonzero(~np.isnan(vals))
        store[:] = vals
        if idx.size:
            self.boundary_constraint(ca.vertcat(*[sym[int(i)] for i in idx]), vals[idx], vals[idx],
                                     name=f"{which}_state")
        return self

    # ------------------------------------------------------------------ bounds, parameters
    def set_bounds(self, name: str, lb: float = -np.inf, ub: float = np.inf,
                   margin: float = 0.0, soft: str | None = None, weight: float = 1e3) -> OCP:
        """Bounds of the state or control called ``name`` (replacing the model's); with
        ``margin`` (>= 0) the NLP imposes (and ``x_lb`` ... hold) [lb + margin, ub - margin],
        validation checks the true [lb, ub] (x_lb - x_margin, ...). ``soft`` (``"l1"``,
        ``"l2"``; states only) with ``weight``: the bounds become the soft path constraint
        ``"<name>_bounds"`` (x_lb, x_ub of the state are then infinite)."""
        if lb > ub:
            raise InvalidInputError(f"set_bounds({name!r}): lb = {lb} > ub = {ub}")
        m = float(_margin(margin, 1, np.array([lb]), np.array([ub]), f"set_bounds({name!r})")[0])
        soft, weight = soft_option(soft, weight, f"set_bounds({name!r})")
        self.path = [c for c in self.path if c.name != f"{name}_bounds"]
        if soft is not None:
            if name not in self.model.state_names:
                raise InvalidInputError(f"set_bounds({name!r}): soft bounds are for states "
                                        f"{list(self.model.state_names)}; a control's bounds "
                                        "are its physical limits")
            i = self.model.state_index(name)
            self.x_lb[i], self.x_ub[i], self.x_margin[i] = -np.inf, np.inf, 0.0
            return self.path_constraint(self.x[i], lb, ub, f"{name}_bounds", m, soft, weight)
        if name in self.model.state_names:
            i = self.model.state_index(name)
            self.x_lb[i], self.x_ub[i] = lb + m, ub - m
            self.x_margin[i] = m
        elif name in self.model.control_names:
            i = self.model.control_index(name)
            self.u_lb[i], self.u_ub[i] = lb + m, ub - m
            self.u_margin[i] = m
        else:
            raise UnknownNameError(f"set_bounds: unknown name {name!r}; expected a state "
                                   f"{list(self.model.state_names)} or control "
                                   f"{list(self.model.control_names)}")
        return self

    def state_bounds(self, lb: Any, ub: Any) -> OCP:
        """Bounds of all states, (nx,) each."""
        self.x_lb, self.x_ub = self._bounds_pair(lb, ub, self.nx, "state_bounds")
        self.x_margin = np.zeros(self.nx)
        soft_bounds = {f"{n}_bounds" for n in self.model.state_names}
        self.path = [c for c in self.path if c.name not in soft_bounds]
        return self

    def control_bounds(self, lb: Any, ub: Any) -> OCP:
        """Bounds of all controls, (nu,) each."""
        self.u_lb, self.u_ub = self._bounds_pair(lb, ub, self.nu, "control_bounds")
        self.u_margin = np.zeros(self.nu)
        return self

    def fix_parameter(self, name: str, value: float) -> OCP:
        """Hold the model parameter ``name`` at ``value``."""
        i = self.model.param_index(name)
        self.p_value[i] = float(value)
        self.p_free[i] = False
        return self

    def free_parameter(self, name: str, lb: float = -np.inf, ub: float = np.inf,
                       guess: float | None = None, scale: float = 1.0) -> OCP:
        """Make the model parameter ``name`` a decision variable in [lb, ub]."""
        i = self.model.param_index(name)
        if lb > ub:
            raise InvalidInputError(f"free_parameter({name!r}): lb = {lb} > ub = {ub}")
        self.p_free[i] = True
        self.p_lb[i], self.p_ub[i] = lb, ub
        if guess is not None:
            self.p_value[i] = float(guess)
        self.p_scale[i] = float(scale)
        return self

    def parameter(self, name: str, n: int = 1, value: Any = 0.0) -> ca.SX:
        """A problem parameter: a symbol of ``n`` entries whose value may change between solves
        (``OCPSolver.solve(params={name: value})``) without rebuilding."""
        if not isinstance(name, str) or not name:
            raise InvalidInputError(f"parameter: expected a non-empty name (str), got {name!r}")
        n = integer(n, f"parameter {name!r}: n", 1)
        if name in self.params:
            raise InvalidInputError(f"parameter: {name!r} already defined")
        sym = ca.SX.sym(name, n)
        self.params[name] = (sym, _float_vector(value, n, f"parameter {name!r}"))
        return sym

    def set_parameter(self, name: str, value: Any) -> OCP:
        """Default value of the problem parameter ``name``."""
        if name not in self.params:
            raise UnknownNameError(f"set_parameter: unknown {name!r}; expected one of "
                                   f"{list(self.params)}")
        sym, _ = self.params[name]
        self.params[name] = (sym, _float_vector(value, sym.numel(), f"parameter {name!r}"))
        return self

    # ------------------------------------------------------------------ scaling, guess
    def scale(self, *, x: Any = None, u: Any = None, T: float | None = None) -> OCP:
        """Typical magnitudes: the NLP works with x / x_scale, u / u_scale, T / T_scale."""
        if x is not None:
            self.x_scale = self._positive(x, self.nx, "scale x")
        if u is not None:
            self.u_scale = self._positive(u, self.nu, "scale u")
        if T is not None:
            self.T_scale = float(self._positive(T, 1, "scale T")[0])
        return self

    def guess(self, *, x: Any = None, u: Any = None, T: float | None = None,
              p: Any = None) -> OCP:
        """Initial guess. ``x``: (nx,) constant, (N+1, nx) on the nodes, ``"linear"``
        (interpolate between the initial and final state; the default), a ``Trajectory``, a
        callable of t (numpy times (M,) in s -> (M, nx), or a scalar t -> (nx,)) or an SX
        expression of ``ocp.t``; ``u``: the same with nu ((N, nu) / (N+1, nu) arrays); ``T``:
        duration for a free final time; ``p``: (np,) model parameters. See ``ocp.guess``."""
        if x is not None:
            self.guess_x = guesses.check_guess(self, x, self.nx, "x")
        if u is not None:
            self.guess_u = guesses.check_guess(self, u, self.nu, "u")
        if T is not None:
            if self.free_time is None:
                raise InvalidInputError("guess: T is fixed in this problem; use FreeTime")
            if not T > 0:
                raise InvalidInputError(f"guess: T must be a positive duration, got {T}")
            self.T_value = float(T)
        if p is not None:
            self.p_value = _float_vector(p, self.n_p, "guess p")
        return self

    def guess_functions(self) -> tuple[Callable[[np.ndarray], np.ndarray],
                                       Callable[[np.ndarray], np.ndarray]]:
        """x(t) and u(t) guesses as functions of times (M,) s -> (M, nx) / (M, nu)."""
        return guesses.guess_functions(self)

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def _positive(value: Any, n: int, what: str) -> np.ndarray:
        arr = _float_vector(value, n, what)
        if not np.all(np.isfinite(arr) & (arr > 0)):
            raise InvalidInputError(f"{what}: expected positive finite values, got {arr}")
        return arr

    @staticmethod
    def _bounds_pair(lb: Any, ub: Any, n: int, what: str) -> tuple[np.ndarray, np.ndarray]:
        lbv = _float_vector(lb, n, f"{what} lb")
        ubv = _float_vector(ub, n, f"{what} ub")
        if np.any(np.isnan(lbv)) or np.any(np.isnan(ubv)):
            raise NonFiniteError(f"{what}: NaN in bounds")
        bad = np.flatnonzero(lbv > ubv)
        if bad.size:
            i = int(bad[0])
            raise InvalidInputError(f"{what}: lb[{i}] = {lbv[i]} > ub[{i}] = {ubv[i]}")
        return lbv, ubv

    def param_symbols(self) -> ca.SX:
        """All problem parameters stacked (in definition order)."""
        syms = [s for s, _ in self.params.values()]
        return ca.vertcat(*syms) if syms else ca.SX(0, 1)

    def param_values(self, overrides: Mapping[str, Any] | None = None) -> np.ndarray:
        """Values of the problem parameters (definition order), with ``overrides`` by name."""
        vals = []
        overrides = mapping(overrides, "params")
        for key, (sym, v) in self.params.items():
            if key in overrides:
                v = _float_vector(overrides.pop(key), sym.numel(), f"parameter {key!r}")
            vals.append(v)
        if overrides:
            raise UnknownNameError(f"params: unknown {sorted(overrides)}; expected names from "
                                   f"{list(self.params)}")
        return np.concatenate(vals) if vals else np.zeros(0)
