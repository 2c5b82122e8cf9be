"""The stage-wise pieces of an MPC problem: what the Gauss-Newton QP builders need, read off
an ``OCP`` and its transcription through the one stage extractor (``ocp.transcription.stages``).

An MPC problem is a multiple-shooting problem over N stages of length dt = T / N:

    min  sum_k l(x_k, u_k, t_k; r_k) + M(x_N; r_N)
    s.t. x_{k+1} = F(x_k, u_k)           (the transcription's integrator, control held)
         x_0 = measured state
         lb <= c_k(x_k, u_k) <= ub       (path constraints, state bounds for k >= 1)
         lb <= c_N(x_N) <= ub            (state bounds, u-free path constraints, terminal set)

F and the stage cost l = ∫_{t_k}^{t_k+dt} L dt (integrated with the integrator's own RK
quadrature) + S(x_k, u_k, t_k) (``OCP.stage_cost``) come from the transcription's interval, so
they are the ones ``OCPSolver`` uses with the same ``MultipleShooting``; M adds the last node's
stage cost (``include_last``).

With input-rate limits or a rate cost (``OCP.rate_bounds``, ``OCP.rate_cost``, or
``MPC(input_rate=...)``) the state is augmented by the previous control z_k = u_{k-1}
(z_{k+1} = u_k, z_0 the previously applied input), so the rate limit
min_rate dt <= u_k - z_k <= max_rate dt and the cost (u_k - z_k)ᵀ R (u_k - z_k) stay inside
stage k. Soft constraints (``soft=`` in the OCP, ``ocp.mpc.declared``) are L1 slacks whose
rows are scaled by weight / soft_weight, so the QP's one slack weight prices each
constraint's violation at its own weight; L2-soft ones need ``scheme="nlp"``.

Every function here has the arguments (x, u, P) or (x, P) with
P = [p (model parameters); P_user (the problem parameters in definition order, the reference's
rows holding this stage's reference); t; x0] so that all stages share one Function and differ
only in the numbers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ocp.errors import InvalidInputError, UnknownNameError
from ocp.mpc.scaling import problem_scales
from ocp.problem import OCP
from ocp.transcription.shooting import MultipleShooting
from ocp.transcription.stages import (
    interval,
    interval_quadrature,
    problem_functions,
    terminal_cost,
)
from solvers.checks import vector


@dataclass
class StageRows:
    """Constraint rows of one kind of stage: c(x, u, P) with constant bounds.

    ``soft`` marks rows handled by exact-penalty slacks (lb - s <= c <= ub + s, s >= 0).
    """

    fn: ca.Function
    lb: np.ndarray
    ub: np.ndarray
    soft: np.ndarray
    names: list[str] = field(default_factory=list)

    @property
    def n(self) -> int:
        """Number of rows."""
        return int(self.lb.size)


@dataclass
class Stages:
    """The MPC problem of one ``OCP``, stage by stage (see the module docstring)."""

    problem: OCP
    N: int
    dt: float
    nx: int            # model states
    nxa: int           # augmented states (nx + nu with rate limits)
    nu: int
    n_p: int
    n_user: int        # problem parameters (the reference included)
    user_default: np.ndarray
    reference: str | None
    ref_rows: slice    # the reference's rows within the problem parameters
    r_default: np.ndarray
    F: ca.Function     # (xa, u, P) -> xa_next
    L: ca.Function     # (xa, u, P) -> the stage cost l
    L_gn: ca.Function  # (xa_lin, u_lin, xa, u, P) -> l with L at linearised quadrature points
    M: ca.Function     # (xa, P) -> M (+ the last node's stage cost)
    first: StageRows   # stage 0 (x_0 is fixed: no state bounds)
    mid: StageRows     # stages 1..N-1
    last: StageRows    # stage N
    ua_lb: np.ndarray
    ua_ub: np.ndarray
    xa_lb: np.ndarray
    xa_ub: np.ndarray
    x_scale: np.ndarray = field(default_factory=lambda: np.zeros(0))   # QP scales (scaling)
    qp_u_scale: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def n_r(self) -> int:
        """Size of the reference parameter."""
        return self.ref_rows.stop - self.ref_rows.start

    @property
    def u_scale(self) -> np.ndarray:
        """Typical control magnitudes of the QP (``OCP.scale(u=...)``, completed by
        ``ocp.mpc.scaling``), (nu,)."""
        return self.qp_u_scale

    @property
    def xa_scale(self) -> np.ndarray:
        """Typical magnitudes of the augmented state (x; the previous control), (nxa,)."""
        x = self.x_scale
        return np.concatenate([x, self.u_scale]) if self.nxa > self.nx else x

    @property
    def nP(self) -> int:
        """Size of the stage parameter vector P."""
        return self.n_p + self.n_user + 1 + self.nxa


def param_offsets(problem: OCP) -> dict[str, slice]:
    """Where each problem parameter sits in ``problem.param_symbols()``."""
    out, off = {}, 0
    for name, (sym, _) in problem.params.items():
        out[name] = slice(off, off + int(sym.numel()))
        off += int(sym.numel())
    return out


def check_predictable(problem: OCP, transcription: Any) -> None:
    """The Gauss-Newton schemes need a fixed horizon, fixed parameters and an explicit
    one-step prediction (multiple shooting with an explicit RK)."""
    if problem.free_time is not None:
        raise InvalidInputError("MPC: the OCP must have a fixed horizon T (got a free final "
                                "time); use OCP(model, N, T=horizon_in_s)")
    if np.any(problem.p_free):
        raise InvalidInputError("MPC: free model parameters are not supported; fix them with "
                                "ocp.fix_parameter or pass parameters= to MPC.step")
    if transcription is not None and (not isinstance(transcription, MultipleShooting)
                                      or transcription.integrator == "cvodes"):
        raise InvalidInputError(f"MPC: the Gauss-Newton schemes ('rti', 'sqp') predict with "
                                f"an explicit multiple-shooting step (one expression per "
                                f"interval, not CVODES); got {transcription!r}. Use "
                                "MultipleShooting(integrator=<explicit or implicit RK, "
                                "semi_implicit_euler>) or "
                                "scheme='nlp' (any transcription)")


def _input_rate(input_rate: Any, nu: int) -> np.ndarray | None:
    """Positive finite rate limits (nu,) in units/s (a scalar applies to every control)."""
    if input_rate is None:
        return None
    rate = vector(input_rate, nu, "input_rate (units/s)", allow_inf=False)
    if np.any(rate <= 0):
        raise InvalidInputError(f"input_rate: expected {nu} positive rates (units/s), got "
                                f"{rate.tolist()}")
    return rate


def build_stages(problem: OCP, *, reference: str | None, transcription: MultipleShooting,
                 input_rate: Sequence[float] | np.ndarray | None, soft_states: Sequence[str],
                 soft_constraints: Sequence[str], soft_weight: float = 1e4,
                 auto_scale: bool = True) -> Stages:
    """Read the MPC stages off ``problem`` (fixed horizon T, N intervals) predicted by
    ``transcription`` (``MultipleShooting`` with an explicit RK); ``auto_scale`` completes
    the OCP's scales (``ocp.mpc.scaling``)."""
    check_predictable(problem, transcription)
    model = problem.model
    N, dt = problem.N, problem.T_value / problem.N
    nx, nu, n_p = problem.nx, problem.nu, problem.n_p
    if reference is not None and (not isinstance(reference, str)
                                  or reference not in problem.params):
        raise UnknownNameError(f"MPC: reference {reference!r} is not a problem parameter; "
                               f"expected one of {list(problem.params)} (ocp.parameter(...))")
    Puser = problem.param_symbols()
    n_user = int(Puser.numel())
    ref_rows = param_offsets(problem)[reference] if reference else slice(0, 0)
    r_default = problem.params[reference][1] if reference else np.zeros(0)
    hi = _input_rate(input_rate, nu)
    terms = problem.rate
    rate: tuple[np.ndarray, np.ndarray] | None = None
    if hi is not None:
        rate = (-hi, hi)
    elif terms is not None and terms.min_rate is not None and terms.max_rate is not None:
        rate = (terms.min_rate, terms.max_rate)
    weight = terms.weight if terms is not None else None
    augmented = rate is not None or weight is not None
    nxa = nx + (nu if augmented else 0)

    u, p, t = problem.u, problem.p, problem.t
    x0 = ca.SX.sym("x0m", nxa)
    xa = ca.SX.sym("xa", nxa)
    P = ca.vertcat(p, Puser, t, x0)
    xs = xa[:nx]
    T = ca.SX(problem.T_value)

    fns = problem_functions(problem, control_on_nodes=False)
    x_next, _, _, cost, _, _ = interval(transcription, problem, fns, xs, None, u, t, dt, p,
                                        Puser, T)
    if augmented:
        x_next = ca.vertcat(x_next, u)
    rate_cost = ca.bilin(ca.DM(weight), u - xa[nx:], u - xa[nx:]) if weight is not None \
        else ca.SX(0)
    F = ca.Function("mpc_F", [xa, u, P], [x_next])
    L = ca.Function("mpc_L", [xa, u, P], [cost + rate_cost])
    L_gn = _gauss_newton_cost(problem, transcription, fns, xa, u, P, dt, T, rate_cost) or \
        ca.Function("mpc_L_gn", [ca.SX.sym("xl", nxa), ca.SX.sym("ul", nu), xa, u, P],
                    [cost + rate_cost])
    M = ca.Function("mpc_M", [xa, P], [terminal_cost(problem, fns, x0[:nx], xs, p, t, T,
                                                     Puser)])

    soft_states = list(soft_states)
    for name in soft_states:
        model.state_index(name)
    known = {c.name for c in problem.path} | {c.name for c in problem.boundary}
    unknown = sorted(set(soft_constraints) - known)
    if unknown:
        raise UnknownNameError(f"soft_constraints: unknown {unknown}; expected names of path or "
                               f"boundary constraints {sorted(known)}")

    x_lb, x_ub = problem.x_lb, problem.x_ub
    state_soft = np.array([n in soft_states for n in model.state_names], dtype=bool)
    ctx = _RowContext(problem, xa, u, P, x0, state_soft, set(soft_constraints), rate, dt,
                      soft_weight)
    first = ctx.rows(with_u=True, with_state_bounds=False, terminal=False)
    mid = ctx.rows(with_u=True, with_state_bounds=True, terminal=False)
    last = ctx.rows(with_u=False, with_state_bounds=True, terminal=True)
    xa_lb = np.concatenate([x_lb, problem.u_lb]) if augmented else x_lb.copy()
    xa_ub = np.concatenate([x_ub, problem.u_ub]) if augmented else x_ub.copy()
    return Stages(problem, N, dt, nx, nxa, nu, n_p, n_user, problem.param_values(), reference,
                  ref_rows, np.asarray(r_default, dtype=float), F, L, L_gn, M, first, mid, last,
                  np.asarray(problem.u_lb, dtype=float), np.asarray(problem.u_ub, dtype=float),
                  xa_lb, xa_ub, *problem_scales(problem, auto_scale))


def _gauss_newton_cost(problem: OCP, transcription: Any, fns: Any, xa: ca.SX, u: ca.SX,
                       P: ca.SX, dt: float, T: ca.SX, rate_cost: ca.SX) -> ca.Function | None:
    """l(xa, u) with the running cost evaluated at the integrator's quadrature points
    linearised at (xa_lin, u_lin): its Hessian is the generalised Gauss-Newton one (L's
    curvature only), positive semi-definite for a convex L; value and gradient at the
    linearisation point are exact. None when the quadrature cannot be read off."""
    nx, n_p = problem.nx, problem.n_p
    p = P[:n_p]
    Puser = P[n_p:n_p + int(problem.param_symbols().numel())]
    t = P[n_p + int(Puser.numel())]
    quad = interval_quadrature(transcription, problem, xa[:nx], u, t, dt, p, Puser)
    if quad is None:
        return None
    points, weights = quad
    xl, ul = ca.SX.sym("xl", xa.numel()), ca.SX.sym("ul", u.numel())
    cost = ca.SX(0)
    if points:
        Y = ca.vertcat(*[y for y, _, _ in points])
        z, zl = ca.vertcat(xa, u), ca.vertcat(xl, ul)
        Jy = ca.substitute(ca.jacobian(Y, z), z, zl)
        Ylin = ca.substitute(Y, z, zl) + ca.mtimes(Jy, z - zl)
        for j, (_, uj, tj) in enumerate(points):
            yj = Ylin[j * nx:(j + 1) * nx]
            cost += float(weights[j]) * fns.running(yj, uj, p, tj, T, Puser)
    if problem.stage_terms:
        cost += fns.node(xa[:nx], u, p, t, T, Puser)
    return ca.Function("mpc_L_gn", [xl, ul, xa, u, P], [cost + rate_cost])


@dataclass
class _RowContext:
    """The stage symbols from which the constraint rows of each kind of stage are built."""

    problem: OCP
    xa: ca.SX
    u: ca.SX
    P: ca.SX
    x0: ca.SX
    state_soft: np.ndarray
    soft_constraints: set[str]
    rate: tuple[np.ndarray, np.ndarray] | None   # (min, max) in u per s
    dt: float
    soft_weight: float = 1e4

    def sub(self, expr: ca.SX) -> ca.SX:
        """Replace the OCP's own symbols by the stage symbols."""
        pr, nx = self.problem, self.problem.nx
        xs = self.xa[:nx]
        return ca.substitute([expr], [pr.x, pr.x0, pr.xf, pr.T],
                             [xs, self.x0[:nx], xs, ca.SX(pr.T_value)])[0]

    def rows(self, with_u: bool, with_state_bounds: bool, terminal: bool) -> StageRows:
        """The rows of stage 0 (with u, no state bounds), of stages 1..N-1 or of stage N."""
        pr, nx, nu, u = self.problem, self.problem.nx, self.problem.nu, self.u
        xs = self.xa[:nx]
        exprs, lbs, ubs, soft, names = [], [], [], [], []

        def add(e: ca.SX, lb: np.ndarray, ub: np.ndarray, s: np.ndarray, label: str,
                c: Any = None) -> None:
            if c is not None and c.soft is not None:    # the OCP's soft declaration (L1:
                scale = c.weight / self.soft_weight   # ocp.mpc.declared) priced at its weight
                e, lb, ub, s = e * scale, lb * scale, ub * scale, np.ones(c.n, dtype=bool)
            keep = np.isfinite(lb) | np.isfinite(ub)
            for i in np.flatnonzero(keep):
                exprs.append(e[int(i)])
                lbs.append(lb[i])
                ubs.append(ub[i])
                soft.append(bool(s[i]))
                names.append(f"{label}[{i}]" if e.numel() > 1 else label)

        for c in pr.path:
            depends_u = bool(nu) and ca.depends_on(c.expr, u)
            if depends_u and not with_u:
                continue
            if not depends_u and with_u and not with_state_bounds:
                continue  # stage 0: x_0 is the measurement, state-only rows cannot act on it
            add(self.sub(c.expr), c.lb, c.ub, np.full(c.n, c.name in self.soft_constraints),
                c.name, c)
        if with_state_bounds:
            add(xs, pr.x_lb, pr.x_ub, self.state_soft, "x_bounds")
        if self.rate is not None and with_u:
            add(u - self.xa[nx:], self.rate[0] * self.dt, self.rate[1] * self.dt,
                np.zeros(nu, dtype=bool), "input_rate")
        if terminal:
            for c in pr.boundary:
                if c.name == "initial_state":
                    continue
                e = self.sub(c.expr)
                if ca.depends_on(e, self.x0[:nx]) and not ca.depends_on(e, xs):
                    continue  # a pure initial-state condition: x_0 is the measurement in MPC
                add(e, c.lb, c.ub, np.full(c.n, c.name in self.soft_constraints), c.name, c)
        e = ca.vertcat(*exprs) if exprs else ca.SX(0, 1)
        args = [self.xa, u, self.P] if with_u else [self.xa, self.P]
        label = "first" if (with_u and not with_state_bounds) else ("mid" if with_u else "last")
        return StageRows(ca.Function(f"mpc_c_{label}", args, [e]), np.array(lbs, dtype=float),
                         np.array(ubs, dtype=float), np.array(soft, dtype=bool), names)
