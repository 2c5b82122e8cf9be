"""The uncondensed (sparse, stage-structured) Gauss-Newton QP of a multiple-shooting MPC
problem (part of ``ocp.mpc``).

Variables in stage order w = (Δx_0, Δu_0, s_0, Δx_1, Δu_1, s_1, ..., Δx_N, s_N), constraints in
stage order (gap_0, rows_0, gap_1, rows_1, ..., rows_N) with the gap-closing rows

    Δx_{k+1} - A_k Δx_k - B_k Δu_k = F(x̄_k, ū_k) - x̄_{k+1},

and Δx_0 fixed to x_meas - x̄_0 through its simple bounds. The Hessian is the generalised
Gauss-Newton Hessian of the cost (``Stages.L_gn``; block diagonal per stage), the constraint
matrix block banded: the QP data cost O(N) to build, and a sparse solver exploits the
structure (CasADi's OSQP or qrqp here; HPIPM is not offered, see ``solvers.qp.QP_BACKENDS``).
This is the form to use when the state is large (condensing costs O(N²) in building and a
dense QP of N·nu variables).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ocp.errors import InvalidInputError
from ocp.mpc.stages import StageRows, Stages


@dataclass
class SparseQP:
    """QP-building Function and layout.

    ``prep(Xb, Ub, Pm, x0) -> (H_nz, g, A_nz, lba, uba, lbw, ubw)``, nonzeros in the
    sparsity patterns ``h_sp`` and ``a_sp``; ``x_idx`` / ``u_idx`` locate Δx and Δu in w,
    ``var_stage`` / ``row_stage`` give the stage of every variable and row.
    """

    prep: ca.Function
    h_sp: ca.Sparsity
    a_sp: ca.Sparsity
    nw: int
    m: int
    x_idx: np.ndarray
    u_idx: np.ndarray
    var_stage: np.ndarray
    row_stage: np.ndarray


def build_sparse(st: Stages, soft_weight: float, regularization: float,
                 soft_quadratic: float = 1e-2, exact_hessian: bool = False) -> SparseQP:
    """Build the uncondensed Gauss-Newton QP of the stages ``st``.

    ``exact_hessian`` (no soft constraints): the Hessian is the exact one of the Lagrangian,
    cost (``Stages.L``) + lamᵀ (the rows' nonlinear functions: the gap rows
    Δx_{k+1} - F(x_k, u_k), the path rows c(x, u)) with ``prep``'s fifth input ``lam`` (m,),
    the multipliers of the QP's rows (CasADi's convention), in dense stage blocks
    (``stage_hessians``); ``prep``'s eighth output ``grad_lag`` is the Lagrangian's gradient
    g + Aᵀ lam. The diagonal is kept structurally in either case (``ocp.sqp_riccati`` adds
    its regularisation there)."""
    N, nxa, nu, nP = st.N, st.nxa, st.nu, st.nP
    Xb = ca.SX.sym("Xb", nxa, N + 1)
    Ub = ca.SX.sym("Ub", nu, N)
    Pm = ca.SX.sym("Pm", nP, N + 1)
    x0 = ca.SX.sym("x0", nxa)
    xs, us, ps = ca.SX.sym("x", nxa), ca.SX.sym("u", nu), ca.SX.sym("P", nP)
    fx = st.F(xs, us, ps)
    lin = ca.Function("mpc_lin", [xs, us, ps], [fx, ca.jacobian(fx, xs), ca.jacobian(fx, us)])

    w, lbw, ubw = [], [], []
    g, lba, uba, row_stage = [], [], [], []
    cost = ca.SX(0)
    x_idx, u_idx = [], []
    var_stage: list[int] = []
    off = 0
    # the QP's variables are Δx / x_scale and Δu / u_scale (OCP.scale)
    dXs = [ca.SX.sym(f"dx{k}", nxa) for k in range(N + 1)]
    dUs = [ca.SX.sym(f"du{k}", nu) for k in range(N)]
    x_sc, u_sc = ca.DM(st.xa_scale), ca.DM(st.u_scale)
    dX = [x_sc * d for d in dXs]
    dU = [u_sc * d for d in dUs]
    for k in range(N + 1):
        rows = st.first if k == 0 else (st.mid if k < N else st.last)
        soft = np.flatnonzero(rows.soft)
        sk = ca.SX.sym(f"s{k}", soft.size)
        # variables of stage k
        w.append(dXs[k])
        x_idx.append(np.arange(off, off + nxa))
        off += nxa
        if k == 0:
            lbw.append((x0 - Xb[:, 0]) / x_sc)
            ubw.append((x0 - Xb[:, 0]) / x_sc)
        else:
            lbw.append(ca.DM(np.full(nxa, -np.inf)))
            ubw.append(ca.DM(np.full(nxa, np.inf)))
        if k < N:
            w.append(dUs[k])
            u_idx.append(np.arange(off, off + nu))
            off += nu
            lbw.append((ca.DM(st.ua_lb) - Ub[:, k]) / u_sc)
            ubw.append((ca.DM(st.ua_ub) - Ub[:, k]) / u_sc)
        w.append(sk)
        off += soft.size
        var_stage += [k] * (off - len(var_stage))
        lbw.append(ca.DM.zeros(soft.size))
        ubw.append(ca.DM(np.full(soft.size, np.inf)))
        # cost of stage k, second order in (dx, du)
        xk = Xb[:, k] + dX[k]
        if k < N and exact_hessian:
            cost += st.L(xk, Ub[:, k] + dU[k], Pm[:, k])
        elif k < N:
            cost += st.L_gn(Xb[:, k], Ub[:, k], xk, Ub[:, k] + dU[k], Pm[:, k])
        else:
            cost += st.M(xk, Pm[:, k])
        cost += soft_weight * ca.sum1(sk) + 0.5 * soft_quadratic * ca.sumsqr(sk)
        # gap of stage k before its rows (stage order)
        if k < N:
            fk, ak, bk = lin(Xb[:, k], Ub[:, k], Pm[:, k])
            g.append(dX[k + 1] - ak @ dX[k] - bk @ dU[k])
            lba.append(fk - Xb[:, k + 1])
            uba.append(fk - Xb[:, k + 1])
            row_stage += [k] * nxa
        if rows.n:
            args = [xk, Ub[:, k] + dU[k], Pm[:, k]] if k < N else [xk, Pm[:, k]]
            v = ca.vertcat(dXs[k], dUs[k]) if k < N else dXs[k]
            n_rows = _linear_rows(rows, rows.fn(*args), v, sk, g, lba, uba)
            row_stage += [k] * n_rows

    wv = ca.vertcat(*w)
    gv = ca.vertcat(*g)
    inputs = [ca.vec(Xb), ca.vec(Ub), ca.vec(Pm), x0]
    if exact_hessian and any(r.soft.any() for r in (st.first, st.mid, st.last)):
        raise InvalidInputError("build_sparse: the exact Hessian takes no soft constraints")
    prep, h_sp, a_sp = _qp_function(inputs, wv, gv, cost, st if exact_hessian else None,
                                    regularization, [lba, uba, lbw, ubw])
    return SparseQP(prep, h_sp, a_sp, int(wv.numel()), int(gv.numel()),
                    np.concatenate(x_idx), np.concatenate(u_idx) if u_idx else
                    np.zeros(0, dtype=int), np.array(var_stage, dtype=int),
                    np.array(row_stage, dtype=int))


def _qp_function(inputs: list[Any], wv: ca.SX, gv: ca.SX, cost: ca.SX, exact: Stages | None,
                 regularization: float, bounds: list[list[Any]]
                 ) -> tuple[ca.Function, ca.Sparsity, ca.Sparsity]:
    """``prep`` of ``build_sparse`` and the patterns of H and A. With the stages ``exact``
    (the exact Hessian): ``prep`` has the ``lam`` input and the ``grad_lag`` output, and H
    comes from ``stage_hessians`` (dense stage blocks, one stage Function mapped)."""
    zero_w = ca.SX.zeros(wv.shape)
    grad = ca.gradient(cost, wv)
    gq = ca.substitute([grad], [wv], [zero_w])[0]
    A = ca.jacobian(gv, wv)
    names = ["Xb", "Ub", "Pm", "x0"]
    outputs = [ca.densify(gq), ca.vertcat(*A.nonzeros()) if A.nnz() else ca.SX(0, 1)]
    outputs += [ca.densify(ca.vertcat(*b)) for b in bounds]
    out_names = ["h", "g", "a", "lba", "uba", "lbx", "ubx"]
    if exact is None:
        hess = ca.hessian(cost, wv)[0]
        diag = ca.SX(ca.Sparsity.diag(wv.numel()), regularization)      # structurally kept
        H = ca.substitute([hess], [wv], [zero_w])[0] + diag
        prep = ca.Function("mpc_sparse_qp", inputs, [ca.vertcat(*H.nonzeros())] + outputs,
                           names, out_names)
        return prep, H.sparsity(), A.sparsity()
    lam = ca.SX.sym("lam", gv.numel())            # + the Lagrangian's gradient g + Aᵀ lam
    rest = ca.Function("mpc_sparse_qp_rest", inputs + [lam],
                       outputs + [ca.densify(gq + A.T @ lam)])
    sym = [ca.MX.sym(n, int(v.numel())) for n, v in zip(names + ["lam"], inputs + [lam])]
    h, h_sp = stage_hessians(exact, *sym[:3], sym[4], regularization)
    prep = ca.Function("mpc_sparse_qp", sym, [h] + list(rest(*sym)), names + ["lam"],
                       out_names + ["grad_lag"])
    return prep, h_sp, A.sparsity()


def stage_hessians(st: Stages, Xb: ca.MX, Ub: ca.MX, Pm: ca.MX, lam: ca.MX,
                   regularization: float) -> tuple[ca.MX, ca.Sparsity]:
    """The exact Hessian of the Lagrangian of the sparse QP without slacks, in its scaled
    variables: per stage k < N the dense (nxa+nu)² block of L(x, u) - π_{k+1}ᵀ F(x, u)
    + λ_kᵀ c_k(x, u) (π, λ: the multipliers ``lam`` of the gap and path rows, CasADi's
    signs), the terminal block of M(x) + λ_Nᵀ c_N(x); one stage Function per kind of stage
    (the middle one mapped over N-1 stages). Returns the nonzeros (block-diagonal pattern,
    column-major) and that pattern; ``regularization`` is added on the diagonal."""
    N, nxa, nu, nP = st.N, st.nxa, st.nu, st.nP
    x, u, P = ca.SX.sym("x", nxa), ca.SX.sym("u", nu), ca.SX.sym("P", nP)
    w = ca.vertcat(x, u)
    scale = ca.DM(np.concatenate([st.xa_scale, st.u_scale]))

    def block(rows: StageRows) -> ca.Function:
        pi, mult = ca.SX.sym("pi", nxa), ca.SX.sym("mult", rows.n)
        lag = st.L(x, u, P) - ca.dot(pi, st.F(x, u, P)) + ca.dot(mult, rows.fn(x, u, P))
        H = ca.diag(scale) @ ca.densify(ca.hessian(lag, w)[0]) @ ca.diag(scale)
        return ca.Function("mpc_stage_hessian", [x, u, P, ca.vertcat(pi, mult)], [ca.vec(H)])

    lagN = st.M(x, P)
    mN = ca.SX.sym("mult", st.last.n)
    if st.last.n:
        lagN += ca.dot(mN, st.last.fn(x, P))
    sN = ca.DM(st.xa_scale)
    HN = ca.diag(sN) @ ca.densify(ca.hessian(lagN, x)[0]) @ ca.diag(sN)
    terminal = ca.Function("mpc_terminal_hessian", [x, P, mN], [ca.vec(HN)])
    X, U, Pr = ca.reshape(Xb, nxa, N + 1), ca.reshape(Ub, nu, N), ca.reshape(Pm, nP, N + 1)
    n0, n1 = nxa + st.first.n, nxa + st.mid.n
    parts = [block(st.first)(X[:, 0], U[:, 0], Pr[:, 0], lam[:n0])]
    if N > 1:
        mid = ca.reshape(lam[n0:n0 + n1 * (N - 1)], n1, N - 1)
        parts.append(ca.vec(block(st.mid).map(N - 1)(X[:, 1:N], U[:, 1:], Pr[:, 1:N], mid)))
    parts.append(terminal(X[:, N], Pr[:, N], lam[n0 + n1 * (N - 1):]))
    nw = nxa + nu
    pattern = ca.diagcat(*([ca.DM.ones(nw, nw)] * N + [ca.DM.ones(nxa, nxa)])).sparsity()
    eye = np.concatenate([np.tile(np.eye(nw).ravel(order="F"), N), np.eye(nxa).ravel(order="F")])
    return ca.vertcat(*parts) + regularization * ca.DM(eye), pattern


def _linear_rows(rows: StageRows, e: ca.SX, v: ca.SX, sk: ca.SX, g: list[Any],
                 lba: list[Any], uba: list[Any]) -> int:
    """Append the rows ``e`` of one stage, linearised in the stage's steps ``v``
    (lb - e0 <= J v <= ub - e0; soft rows with their slacks ``sk``); returns their count."""
    soft = np.flatnonzero(rows.soft)
    hard = np.flatnonzero(~rows.soft)
    zero = ca.SX.zeros(v.numel())
    e0 = ca.substitute([e], [v], [zero])[0]
    jac = ca.substitute([ca.jacobian(e, v)], [v], [zero])[0]
    lin_e = jac @ v
    if hard.size:
        hl = hard.tolist()
        g.append(lin_e[hl])
        lba.append(ca.DM(rows.lb[hard]) - e0[hl])
        uba.append(ca.DM(rows.ub[hard]) - e0[hl])
    if soft.size:
        sl = soft.tolist()
        es = lin_e[sl]
        g.append(es + sk)
        lba.append(ca.DM(rows.lb[soft]) - e0[sl])
        uba.append(ca.DM(np.full(soft.size, np.inf)))
        g.append(es - sk)
        lba.append(ca.DM(np.full(soft.size, -np.inf)))
        uba.append(ca.DM(rows.ub[soft]) - e0[sl])
    return int(hard.size + 2 * soft.size)
