"""The stage-wise pieces of an MPC problem, read off an ``OCP`` (part of ``ocp.mpc``).

An MPC problem is a multiple-shooting problem over N stages of length dt = T / N:

    min  sum_k dt L(x_k, u_k, t_k; r_k) + M(x_N; r_N)
    s.t. x_{k+1} = F(x_k, u_k)           (explicit RK of the model, control held)
         x_0 = measured state
         lb <= c_k(x_k, u_k) <= ub       (path constraints, state bounds for k >= 1)
         lb <= c_N(x_N) <= ub            (state bounds, u-free path constraints, terminal set)

With input-rate limits the state is augmented by the previous control z_k = u_{k-1}
(z_{k+1} = u_k), so the rate limit |u_k - z_k| <= rate dt stays inside stage k.

Every function here has the arguments (x, u, P) or (x, P) with
P = [p (model parameters); theta (problem parameters); r (this stage's reference); t; x0]
so that all stages share one Function and differ only in the numbers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ocp.errors import InvalidInputError, UnknownNameError
from ocp.problem import OCP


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
    n_theta: int
    n_r: int
    theta_names: list[str]
    theta_default: np.ndarray
    reference: str | None
    r_default: np.ndarray
    F: ca.Function     # (xa, u, P) -> xa_next
    L: ca.Function     # (xa, u, P) -> dt * L
    M: ca.Function     # (xa, P) -> M
    first: StageRows   # stage 0 (x_0 is fixed: no state bounds)
    mid: StageRows     # stages 1..N-1
    last: StageRows    # stage N
    ua_lb: np.ndarray
    ua_ub: np.ndarray
    xa_lb: np.ndarray
    xa_ub: np.ndarray

    @property
    def nP(self) -> int:
        """Size of the stage parameter vector P."""
        return self.n_p + self.n_theta + self.n_r + 1 + self.nxa


def build_stages(problem: OCP, *, reference: str | None, integrator: str, substeps: int,
                 input_rate: Sequence[float] | None, soft_states: Sequence[str],
                 soft_constraints: Sequence[str]) -> Stages:
    """Read the MPC stages off ``problem`` (fixed horizon T, N intervals)."""
    if problem.free_time is not None:
        raise InvalidInputError("MPC: the OCP must have a fixed horizon T (got a free final "
                                "time); use OCP(model, N, T=horizon_in_s)")
    if np.any(problem.p_free):
        raise InvalidInputError("MPC: free model parameters are not supported; fix them with "
                                "ocp.fix_parameter or pass parameters= to MPC.step")
    model = problem.model
    N, dt = problem.N, problem.T_value / problem.N
    nx, nu, n_p = problem.nx, problem.nu, problem.n_p
    if reference is not None and reference not in problem.params:
        raise UnknownNameError(f"MPC: reference {reference!r} is not a problem parameter; "
                               f"expected one of {list(problem.params)} (ocp.parameter(...))")
    theta_names = [n for n in problem.params if n != reference]
    theta_syms = [problem.params[n][0] for n in theta_names]
    theta = ca.vertcat(*theta_syms) if theta_syms else ca.SX(0, 1)
    theta_default = (np.concatenate([problem.params[n][1] for n in theta_names])
                     if theta_names else np.zeros(0))
    r = problem.params[reference][0] if reference else ca.SX(0, 1)
    r_default = problem.params[reference][1] if reference else np.zeros(0)
    n_theta, n_r = int(theta.numel()), int(r.numel())

    rate = None
    if input_rate is not None:
        rate = np.asarray(input_rate, dtype=float).reshape(-1)
        if rate.size == 1:
            rate = np.full(nu, float(rate[0]))
        if rate.shape != (nu,) or np.any(rate <= 0):
            raise InvalidInputError(f"input_rate: expected {nu} positive rates (units/s), got "
                                    f"{input_rate}")
    nxa = nx + (nu if rate is not None else 0)

    x, u, p, t = problem.x, problem.u, problem.p, problem.t
    x0 = ca.SX.sym("x0m", nxa)
    xa = ca.SX.sym("xa", nxa)
    P = ca.vertcat(p, theta, r, t, x0)
    xs = xa[:nx]
    z = xa[nx:]

    def sub(expr: ca.SX) -> ca.SX:
        """Replace the OCP's own symbols by the stage symbols."""
        return ca.substitute(
            [expr], [x, problem.x0, problem.xf, problem.T],
            [xs, x0[:nx], xs, ca.SX(problem.T_value)])[0]

    step = model.discretize(dt, integrator, substeps)
    x_next = step(xs, u, p)
    if rate is not None:
        x_next = ca.vertcat(x_next, u)
    F = ca.Function("mpc_F", [xa, u, P], [x_next])
    lag = sum(problem.lagrange, ca.SX(0)) if problem.lagrange else ca.SX(0)
    L = ca.Function("mpc_L", [xa, u, P], [dt * sub(lag)])
    may = sum(problem.mayer, ca.SX(0)) if problem.mayer else ca.SX(0)
    M = ca.Function("mpc_M", [xa, P], [sub(may)])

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

    def rows(with_u: bool, with_state_bounds: bool, terminal: bool) -> StageRows:
        exprs, lbs, ubs, soft, names = [], [], [], [], []

        def add(e: ca.SX, lb: np.ndarray, ub: np.ndarray, s: np.ndarray, label: str) -> None:
            keep = np.isfinite(lb) | np.isfinite(ub)
            for i in np.flatnonzero(keep):
                exprs.append(e[int(i)])
                lbs.append(lb[i])
                ubs.append(ub[i])
                soft.append(bool(s[i]))
                names.append(f"{label}[{i}]" if e.numel() > 1 else label)

        for c in problem.path:
            depends_u = bool(nu) and ca.depends_on(c.expr, u)
            if depends_u and not with_u:
                continue
            if not depends_u and with_u and not with_state_bounds:
                continue  # stage 0: x_0 is the measurement, state-only rows cannot act on it
            e = sub(c.expr)
            add(e, c.lb, c.ub, np.full(c.n, c.name in soft_constraints), c.name)
        if with_state_bounds:
            add(xs, x_lb, x_ub, state_soft, "x_bounds")
        if rate is not None and with_u:
            add(u - z, -rate * dt, rate * dt, np.zeros(nu, dtype=bool), "input_rate")
        if terminal:
            for c in problem.boundary:
                if c.name == "initial_state":
                    continue
                e = sub(c.expr)
                if ca.depends_on(e, x0[:nx]) and not ca.depends_on(e, xs):
                    continue  # a pure initial-state condition: x_0 is the measurement in MPC
                add(e, c.lb, c.ub, np.full(c.n, c.name in soft_constraints), c.name)
        e = ca.vertcat(*exprs) if exprs else ca.SX(0, 1)
        args = [xa, u, P] if with_u else [xa, P]
        label = "first" if (with_u and not with_state_bounds) else ("mid" if with_u else "last")
        return StageRows(ca.Function(f"mpc_c_{label}", args, [e]), np.array(lbs, dtype=float),
                         np.array(ubs, dtype=float), np.array(soft, dtype=bool), names)

    first = rows(with_u=True, with_state_bounds=False, terminal=False)
    mid = rows(with_u=True, with_state_bounds=True, terminal=False)
    last = rows(with_u=False, with_state_bounds=True, terminal=True)
    xa_lb = np.concatenate([x_lb, problem.u_lb]) if rate is not None else x_lb.copy()
    xa_ub = np.concatenate([x_ub, problem.u_ub]) if rate is not None else x_ub.copy()
    return Stages(problem, N, dt, nx, nxa, nu, n_p, n_theta, n_r, theta_names, theta_default,
                  reference, np.asarray(r_default, dtype=float), F, L, M, first, mid, last,
                  np.asarray(problem.u_lb, dtype=float), np.asarray(problem.u_ub, dtype=float),
                  xa_lb, xa_ub)
