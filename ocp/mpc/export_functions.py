"""The CasADi Functions of an exported MPC step (``ocp.mpc.export``), built from the engine's own
QP data Function and QP solver, so that the generated C computes what ``MPC.step`` computes.

    iteration(X, U, lam_x, lam_a, P, x0) -> (X+, U+, lam_x+, lam_a+, step_norm, ok, warm)
        one Gauss-Newton QP of the engine (``prep`` then the engine's ``casadi.conic``), judged
        by the KKT residuals of ``solvers.qp.ConicQP`` (the same tolerances); the step applied
        to the plan as the engine applies it; on failure everything is returned unchanged;
        warm: 1 when the structured solver's answer was its warm start's (the active set
        guessed from lam_x, lam_a), else 0
    shift(X, U, lam_x, lam_a, P) -> (X+, U+, lam_x+, lam_a+)
        the warm start one period on (``MPC``'s plan shift and the engine's dual shift)
    parameters(p, user, ref, t, xa) -> P
        the stage parameter matrix of ``ocp.mpc.inputs.stage_matrix``, flattened
    plant(x, u, p) -> x_next
        the model over one period by an explicit RK with substeps (``Model.discretize``)

Shapes: X (nxa (N+1),), U (nu N,), P (nP (N+1),), column-major (stage by stage) as the engine's
flat buffers; lam_x (n_z,), lam_a (m,) the QP's multipliers; ref ((N+1) n_r,) stage by stage.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ocp.mpc.stages import Stages


def iteration_function(engine: Any, name: str, qp_function: ca.Function | None = None
                       ) -> ca.Function:
    """One Gauss-Newton iteration of ``engine`` (a condensed or sparse engine) as an MX
    Function; see the module docstring. ``qp_function``: the compiled structured QP solver
    (``solvers.riccati_c`` conic front-end, ``qp_solver="riccati"``) called in place of the
    engine's ``casadi.conic``; its step is accepted as ``RiccatiConic`` accepts it (the
    interior point's own convergence flag, a finite answer)."""
    st: Stages = engine.st
    N, nxa, nu, nP = st.N, st.nxa, st.nu, st.nP
    qp = engine.qp
    solver = engine.conic
    n_z = int(solver.args["g"].size)
    m = int(solver.args["lba"].size)
    X, U = ca.MX.sym("X", nxa * (N + 1)), ca.MX.sym("U", nu * N)
    lx0, la0 = ca.MX.sym("lam_x", n_z), ca.MX.sym("lam_a", m)
    P, x0 = ca.MX.sym("P", nP * (N + 1)), ca.MX.sym("x0", nxa)
    data = qp.prep(X, U, P, x0)
    h_nz, g, a_nz, lba, uba, lbx, ubx = data[:7]
    H = _matrix(solver.fn.sparsity_in("h"), h_nz)
    A = _matrix(solver.fn.sparsity_in("a"), a_nz)
    if qp_function is None:
        sol = solver.fn(h=H, g=g, a=A, lba=lba, uba=uba, lbx=lbx, ubx=ubx,
                        x0=ca.DM.zeros(n_z), lam_x0=lx0, lam_a0=la0)
        z, la, lx = sol["x"], sol["lam_a"], sol["lam_x"]
        ok = _kkt_ok(H, A, g, lba, uba, lbx, ubx, z, la, lx, solver.tol, solver.primal_tol)
        warm = ca.MX(0)
    else:
        sol = qp_function(h=h_nz, g=g, a=a_nz, lba=lba, uba=uba, lbx=lbx, ubx=ubx,
                          lam_x0=lx0, lam_a0=la0)
        z, la, lx = sol["x"], sol["lam_a"], sol["lam_x"]
        ok = ca.logic_and(sol["stats"][1] > 0.5, ca.sum1(ca.fabs(z)) < ca.inf)
        warm = sol["stats"][3]
    u_scale = ca.DM(np.tile(st.u_scale, N))
    if hasattr(qp, "n_du") and len(data) >= 9:       # condensed: ΔX = G Δu + c
        du = z[:qp.n_du]
        G = ca.reshape(data[7], nxa * (N + 1), qp.n_du)
        X_new = X + ca.mtimes(G, du) + data[8]
    else:                                            # sparse: Δx in the QP's variables
        du = z[list(map(int, qp.u_idx))]
        X_new = X + z[list(map(int, qp.x_idx))] * ca.DM(np.tile(st.xa_scale, N + 1))
    U_new = U + du * u_scale
    norm = ca.mmax(ca.fabs(du)) if du.numel() else ca.MX(0)
    return ca.Function(
        name, [X, U, lx0, la0, P, x0],
        [ca.if_else(ok, X_new, X), ca.if_else(ok, U_new, U), ca.if_else(ok, lx, lx0),
         ca.if_else(ok, la, la0), ca.if_else(ok, norm, ca.inf), ok, warm],
        ["X", "U", "lam_x", "lam_a", "P", "x0"],
        ["X_next", "U_next", "lam_x_next", "lam_a_next", "step_norm", "ok", "warm"])


def _matrix(pattern: ca.Sparsity, nonzeros: ca.MX) -> ca.MX:
    """The matrix with ``pattern`` whose nonzeros (column-major) are ``nonzeros``."""
    return ca.MX(pattern, nonzeros)


def _kkt_ok(H: ca.MX, A: ca.MX, g: ca.MX, lba: ca.MX, uba: ca.MX, lbx: ca.MX, ubx: ca.MX,
            z: ca.MX, la: ca.MX, lx: ca.MX, tol: float, primal_tol: float) -> ca.MX:
    """1 where ``ConicQP.solve`` would accept the solution (finite, primal feasible, stationary,
    no negative curvature along z), else 0: the same residuals and tolerances."""
    Az, Hz = ca.mtimes(A, z), ca.mtimes(H, z)

    def big(e: ca.MX) -> ca.MX:              # max(e, 0) of a possibly empty vector
        return ca.mmax(ca.fmax(e, 0)) if e.numel() else ca.MX(0)

    def absmax(e: ca.MX) -> ca.MX:
        return ca.mmax(ca.fabs(e)) if e.numel() else ca.MX(0)

    primal = ca.fmax(ca.fmax(big(lbx - z), big(z - ubx)), ca.fmax(big(lba - Az), big(Az - uba)))
    stationarity = Hz + g + ca.mtimes(A.T, la) + lx
    dual = absmax(stationarity)
    scale = 1 + absmax(g)
    size = 1 + ca.fmax(absmax(z), absmax(Az))
    finite = ca.sum1(ca.fabs(z)) + ca.sum1(ca.fabs(stationarity)) < ca.inf   # NaN, inf: false
    convex = ca.dot(z, Hz) >= -tol * (1 + ca.fabs(ca.dot(g, z)))
    return ca.logic_and(ca.logic_and(finite, convex),
                        ca.logic_and(primal <= primal_tol * size, dual <= tol * scale))


def shift_function(engine: Any, name: str) -> ca.Function:
    """The warm start one period on: the plan shifted (the last state predicted by the stage
    dynamics, kept where that is not finite), the last control repeated, the multipliers moved
    by the engine's own dual shift. An SX Function: straight-line generated C."""
    st: Stages = engine.st
    N, nxa, nu, nP = st.N, st.nxa, st.nu, st.nP
    n_z = int(engine.conic.args["g"].size)
    m = int(engine.conic.args["lba"].size)
    X, U = ca.SX.sym("X", nxa * (N + 1)), ca.SX.sym("U", nu * N)
    lx, la = ca.SX.sym("lam_x", n_z), ca.SX.sym("lam_a", m)
    P = ca.SX.sym("P", nP * (N + 1))
    Xm, Um, Pm = ca.reshape(X, nxa, N + 1), ca.reshape(U, nu, N), ca.reshape(P, nP, N + 1)
    xn = st.F(Xm[:, N], Um[:, N - 1], Pm[:, N])
    last = ca.if_else(ca.sum1(ca.fabs(xn)) < ca.inf, xn, Xm[:, N])
    X_new = ca.vec(ca.horzcat(Xm[:, 1:], last))
    U_new = ca.vec(ca.horzcat(Um[:, 1:], Um[:, N - 1]))
    src_x, src_a = dual_shift_map(engine, n_z, m)
    return ca.Function(name, [X, U, lx, la, P],
                       [X_new, U_new, _gather(lx, src_x), _gather(la, src_a)],
                       ["X", "U", "lam_x", "lam_a", "P"],
                       ["X_next", "U_next", "lam_x_next", "lam_a_next"])


def dual_shift_map(engine: Any, n_z: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Where each multiplier comes from after ``engine.shift()`` (-1: set to 0), read off the
    engine itself by shifting the multipliers 1..n (so that the export follows the engine)."""
    saved = engine.lam
    try:
        engine.lam = (np.arange(1.0, n_z + 1), np.arange(1.0, m + 1))
        engine.shift()
        lx, la = engine.lam
        return np.rint(lx).astype(int) - 1, np.rint(la).astype(int) - 1
    finally:
        engine.lam = saved


def _gather(v: Any, src: np.ndarray) -> Any:
    """v[src] with zeros where src < 0."""
    if src.size == 0:
        return v
    picked = v[[int(max(s, 0)) for s in src]]
    return picked * ca.DM((src >= 0).astype(float))


def parameters_function(st: Stages, name: str) -> ca.Function:
    """(p, user, ref, t, xa) -> P (nP (N+1),): [p; problem parameters with the reference's rows
    per stage; t_k = t + k dt; xa] at every stage, as ``ocp.mpc.inputs.stage_matrix``. An SX
    Function: straight-line generated C (an MX one calls a matrix product per row block)."""
    K = st.N + 1
    p, user = ca.SX.sym("p", st.n_p), ca.SX.sym("user", st.n_user)
    ref, t, xa = ca.SX.sym("ref", K * st.n_r), ca.SX.sym("t"), ca.SX.sym("xa", st.nxa)
    R = ca.reshape(ref, st.n_r, K)                     # column k: the reference at stage k
    a, b = st.ref_rows.start, st.ref_rows.stop
    ones = ca.DM.ones(1, K)
    rows = [ca.mtimes(p, ones)]
    if st.n_user:
        parts = []
        if a > 0:
            parts.append(ca.mtimes(user[:a], ones))
        if st.n_r:
            parts.append(R)
        if b < st.n_user:
            parts.append(ca.mtimes(user[b:], ones))
        rows.append(ca.vertcat(*parts))
    rows += [t + st.dt * ca.DM(np.arange(K)).T, ca.mtimes(xa, ones)]
    return ca.Function(name, [p, user, ref, t, xa], [ca.vec(ca.vertcat(*rows))],
                       ["p", "user", "ref", "t", "xa"], ["P"])


def plant_function(model: Any, dt: float, integrator: str, substeps: int,
                   name: str) -> ca.Function:
    """The model over one period ``dt`` (s), ``Model.discretize(dt, integrator, substeps)``:
    (x, u, p) -> x_next."""
    F = model.discretize(dt, integrator, substeps)
    x, u, p = ca.MX.sym("x", model.nx), ca.MX.sym("u", model.nu), ca.MX.sym("p", model.np)
    return ca.Function(name, [x, u, p], [F(x, u, p)], ["x", "u", "p"], ["x_next"])
