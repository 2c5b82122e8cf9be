"""The condensed Gauss-Newton QP of a multiple-shooting MPC problem (part of ``ocp.mpc``).

Around a plan (X̄, Ū) the dynamics are linearised stage by stage,

    Δx_0 = x_meas - x̄_0,    Δx_{k+1} = A_k Δx_k + B_k Δu_k + (F(x̄_k, ū_k) - x̄_{k+1}),

so that ΔX = G ΔU + c is affine in the control steps alone (condensing). The cost is
expanded to second order in ΔU through this affine map, with the running cost evaluated at
the integrator's quadrature points linearised too (``Stages.L_gn``): the generalised
Gauss-Newton Hessian, exact for quadratic costs on linear dynamics and positive semi-definite
for convex costs; constraint curvature is neglected. Constraints
are linearised. Soft rows get slacks s >= 0 with an exact L1 penalty. The result is one dense
QP in z = (ΔU / u_scale, s) (``OCP.scale(u=...)``):

    min 1/2 zᵀ H z + gᵀ z   s.t.  lba <= A z <= uba,  lbz <= z <= ubz.

All of it is one SX Function of the plan, the stage parameters and the measured state, so
building the QP costs one compiled call and no Python loop over the horizon.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ocp.mpc.stages import StageRows, Stages


@dataclass
class CondensedQP:
    """The QP-building Function and the layout of its rows and variables.

    ``prep(Xb, Ub, Pm, x0) -> (H, g, A, lba, uba, lbz, ubz, G, c)`` with Xb (nxa*(N+1)),
    Ub (nu*N), Pm (nP*(N+1)) column-major flattened, x0 (nxa).
    ``prep_sensitivity`` has the same inputs and returns the same outputs followed by the
    Jacobians of g, lba, uba and c with respect to x0 (for the RTI feedback correction).
    """

    prep: ca.Function
    prep_sensitivity: ca.Function
    nz: int
    n_du: int
    n_slack: int
    m: int
    row_stage: np.ndarray      # stage index (0..N) of every QP row
    var_stage: np.ndarray      # stage index of every QP variable (Δu_k: k; slacks: their row's)


def _stage_rows(rows: StageRows, args: list[ca.SX]) -> ca.SX:
    return rows.fn(*args) if rows.n else ca.SX(0, 1)


def build_condensed(st: Stages, soft_weight: float, regularization: float,
                    soft_quadratic: float = 1e-2) -> CondensedQP:
    """Build the condensed Gauss-Newton QP Function of the stages ``st``.

    Slacks cost ``soft_weight * s + soft_quadratic / 2 * s²``: the L1 term makes the penalty
    exact, the small quadratic term keeps the QP strictly convex for dual active-set solvers.
    """
    N, nxa, nu, nP = st.N, st.nxa, st.nu, st.nP
    Xb = ca.SX.sym("Xb", nxa, N + 1)
    Ub = ca.SX.sym("Ub", nu, N)
    Pm = ca.SX.sym("Pm", nP, N + 1)
    x0 = ca.SX.sym("x0", nxa)
    dUs = ca.SX.sym("dU", nu, N)               # the QP's variables: Δu / u_scale
    u_sc = st.u_scale
    dU = dUs * ca.DM(np.tile(u_sc.reshape(-1, 1), (1, N))) if np.any(u_sc != 1.0) else dUs

    X, U, dX = _condensed_states(st, Xb, Ub, Pm, x0, dU)
    cost = st.M(X[N], Pm[:, N])
    for k in range(N):
        cost += st.L_gn(Xb[:, k], Ub[:, k], X[k], U[k], Pm[:, k])
    hard_e, hard_lb, hard_ub, hard_stage, soft_e, soft_lb, soft_ub, soft_stage = \
        _split_rows(st, X, U, Pm)

    du = ca.vec(dUs)
    n_du = nu * N
    ns = len(soft_e)
    zero = ca.SX.zeros(n_du)

    def at_zero(expr: ca.SX) -> ca.SX:
        return ca.substitute([expr], [du], [zero])[0]

    hess, grad = ca.hessian(cost, du)
    H = at_zero(hess) + regularization * ca.SX.eye(n_du)
    g = at_zero(grad)
    blocks_a, lba, uba = [], [], []
    if hard_e:
        he = ca.vertcat(*hard_e)
        c0 = at_zero(he)
        blocks_a.append(ca.horzcat(at_zero(ca.jacobian(he, du)), ca.SX.zeros(len(hard_e), ns)))
        lba.append(ca.DM(hard_lb) - c0)
        uba.append(ca.DM(hard_ub) - c0)
    if soft_e:
        se = ca.vertcat(*soft_e)
        c0 = at_zero(se)
        js = at_zero(ca.jacobian(se, du))
        eye = ca.SX.eye(ns)
        blocks_a.append(ca.horzcat(js, eye))        # c + s >= lb
        lba.append(ca.DM(soft_lb) - c0)
        uba.append(ca.DM.inf(ns))
        blocks_a.append(ca.horzcat(js, -eye))       # c - s <= ub
        lba.append(-ca.DM.inf(ns))
        uba.append(ca.DM(soft_ub) - c0)
    m = len(hard_e) + 2 * ns
    A = ca.vertcat(*blocks_a) if blocks_a else ca.SX(0, n_du + ns)
    lba_e = ca.vertcat(*lba) if lba else ca.SX(0, 1)
    uba_e = ca.vertcat(*uba) if uba else ca.SX(0, 1)
    Hz = ca.blockcat([[H, ca.SX.zeros(n_du, ns)],
                      [ca.SX.zeros(ns, n_du), (regularization + soft_quadratic) * ca.SX.eye(ns)]])
    gz = ca.vertcat(g, soft_weight * ca.SX.ones(ns))
    u_lb = ca.repmat(ca.DM(st.ua_lb), N, 1)
    u_ub = ca.repmat(ca.DM(st.ua_ub), N, 1)
    scale = ca.DM(np.tile(u_sc, N))
    lbz = ca.vertcat((u_lb - ca.vec(Ub)) / scale, ca.SX.zeros(ns))
    ubz = ca.vertcat((u_ub - ca.vec(Ub)) / scale, ca.SX.inf(ns))
    dx_all = ca.vertcat(*dX)
    G = at_zero(ca.jacobian(dx_all, du))
    c = at_zero(dx_all)

    def dense(e: ca.SX) -> ca.SX:
        return ca.densify(e)

    prep = ca.Function(
        "mpc_condensed_qp", [ca.vec(Xb), ca.vec(Ub), ca.vec(Pm), x0],
        [dense(Hz), dense(gz), dense(A), dense(lba_e), dense(uba_e), dense(lbz), dense(ubz),
         dense(G), dense(c)],
        ["Xb", "Ub", "Pm", "x0"], ["H", "g", "A", "lba", "uba", "lbz", "ubz", "G", "c"])
    lba_d, uba_d = dense(lba_e), dense(uba_e)
    sens = ca.Function(
        "mpc_condensed_qp_sens", [ca.vec(Xb), ca.vec(Ub), ca.vec(Pm), x0],
        [dense(Hz), dense(gz), dense(A), lba_d, uba_d, dense(lbz), dense(ubz), dense(G), dense(c),
         dense(ca.jacobian(gz, x0)), dense(ca.jacobian(_finite_part(lba_e), x0)),
         dense(ca.jacobian(_finite_part(uba_e), x0)), dense(ca.jacobian(c, x0))])
    row_stage = np.array(hard_stage + soft_stage + soft_stage, dtype=int)
    var_stage = np.array([k for k in range(N) for _ in range(nu)] + soft_stage, dtype=int)
    return CondensedQP(prep, sens, n_du + ns, n_du, ns, m, row_stage, var_stage)


def _condensed_states(st: Stages, Xb: ca.SX, Ub: ca.SX, Pm: ca.SX, x0: ca.SX,
                      dU: ca.SX) -> tuple[list[ca.SX], list[ca.SX], list[ca.SX]]:
    """X_k = X̄_k + ΔX_k and U_k = Ū_k + ΔU_k with ΔX affine in ΔU (linearised dynamics)."""
    N, nxa, nu, nP = st.N, st.nxa, st.nu, st.nP
    xs, us = ca.SX.sym("x", nxa), ca.SX.sym("u", nu)
    ps = ca.SX.sym("P", nP)
    fx = st.F(xs, us, ps)
    lin = ca.Function("mpc_lin", [xs, us, ps], [fx, ca.jacobian(fx, xs), ca.jacobian(fx, us)])
    dX = [x0 - Xb[:, 0]]
    for k in range(N):
        fk, ak, bk = lin(Xb[:, k], Ub[:, k], Pm[:, k])
        dX.append(ak @ dX[k] + bk @ dU[:, k] + fk - Xb[:, k + 1])
    return ([Xb[:, k] + dX[k] for k in range(N + 1)], [Ub[:, k] + dU[:, k] for k in range(N)],
            dX)


def _split_rows(st: Stages, X: list[ca.SX], U: list[ca.SX], Pm: ca.SX) -> tuple[Any, ...]:
    """The constraint rows of all stages, split into hard and soft ones (with their bounds
    and stages): (hard_e, hard_lb, hard_ub, hard_stage, soft_e, soft_lb, soft_ub,
    soft_stage)."""
    hard_e, hard_lb, hard_ub, soft_e, soft_lb, soft_ub = [], [], [], [], [], []
    hard_stage, soft_stage = [], []
    for k in range(st.N + 1):
        rows = st.first if k == 0 else (st.mid if k < st.N else st.last)
        if not rows.n:
            continue
        args = [X[k], U[k], Pm[:, k]] if k < st.N else [X[k], Pm[:, k]]
        e = _stage_rows(rows, args)
        for i in range(rows.n):
            if rows.soft[i]:
                soft_e.append(e[i])
                soft_lb.append(rows.lb[i])
                soft_ub.append(rows.ub[i])
                soft_stage.append(k)
            else:
                hard_e.append(e[i])
                hard_lb.append(rows.lb[i])
                hard_ub.append(rows.ub[i])
                hard_stage.append(k)
    return hard_e, hard_lb, hard_ub, hard_stage, soft_e, soft_lb, soft_ub, soft_stage


def _finite_part(e: ca.SX) -> ca.SX:
    """``e`` with its infinite constant entries replaced by 0 (their derivative is 0)."""
    parts = []
    for i in range(e.numel()):
        ei = e[i]
        parts.append(ca.SX(0) if ei.is_constant() and not np.isfinite(float(ca.DM(ei))) else ei)
    return ca.vertcat(*parts) if parts else e
