"""An SQP solver for single-phase multiple-shooting OCPs on the structured (Riccati) path:
``OCPSolver(problem, MultipleShooting(integrator="rk4"), solver="riccati-sqp")``.

Each iteration solves the stage-structured QP of ``ocp.mpc.sparse`` (built with
``exact_hessian=True``: the Hessian of the Lagrangian, cost + the multipliers of the QP's
dynamics and path rows from the previous QP, per stage) by the C Riccati interior point of
``ocp.mpc.structured`` (``solvers.riccati``), i.e. the MPC's sparse engine
(``ocp.mpc.engine_sparse.SparseEngine``) with its stages (``ocp.mpc.stages``).

- **Convexification.** The Riccati recursion needs every stage's reduced Hessian F_uu
  positive definite (the QP convex on the null space of the dynamics). The QP is tried with
  the exact Hessian first (+ 1e-8 on its diagonal, always); if the solver refuses it, δ I
  is added to the Hessian's diagonal (Levenberg-Marquardt), δ starting at
  max(``DELTA_MIN``, the last δ / 3) and multiplied by ``DELTA_GROWTH`` until the QP is
  solved (at most ``DELTA_MAX``, or θ below ``THETA_MIN``: then the solve fails).
- **Infeasible linearisations** (P1 from its guess: the terminal state is out of reach of
  the linearised dynamics within the bounds) are met by the same retries: each refused QP is
  retried with δ raised and the rows' corrections relaxed to a fraction θ (halved, ``relax``).
- **Globalisation.** A backtracking (Armijo) line search on the l1 merit
  f + ρ ‖c‖₁ (c: the dynamics gaps, the path rows' and bounds' violations; ρ at least
  ``RHO_MARGIN`` times the largest multiplier of the QP, never decreased). The multipliers
  move with the same step fraction as the primal variables.
- **Stopping** on IPOPT's KKT test: stationarity of the Lagrangian (scaled variables, with
  the QP's multipliers) over s_d, the rows' and bounds' violation, and complementarity over
  s_d, all <= ``tol`` (default 1e-8; s_d = max(100, mean |λ|) / 100 as IPOPT's). The status in
  ``Trajectory.stats`` is ``"converged"``, ``"max_iter"`` or ``"failed"`` (the QP refused at
  ``DELTA_MAX`` or non-finite data; the line search never fails: it takes its last step).

Accepted: one-phase OCPs with a fixed T, multiple shooting with an explicit integrator, the
initial state fixed by numbers, no free model parameters, no soft constraints and no
input-rate terms (the MPC's sparse stages without slacks); others raise
``InvalidInputError`` naming what is supported.

The NLP multipliers are not mapped back from the QP's rows: the ``NLPResult`` of
``OCPSolver.solve_nlp`` carries empty ``lam_x`` / ``lam_g`` (shape (0,)), never made-up
values, and a warm start reuses the primal point only.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ocp.errors import SolverError
from ocp.mpc.engine_gn import engine_options
from ocp.mpc.engine_sparse import SparseEngine
from ocp.mpc.inputs import stage_matrix
from ocp.mpc.stages import Stages, build_stages
from ocp.stagewise import check_options, check_supported, node_layout
from solvers.buffers import BoundBuffers
from solvers.checks import boolean, integer, positive
from solvers.jit import compile_function
from solvers.nlp import NLPResult

RICCATI_SQP = "riccati-sqp"
"""The ``OCPSolver`` solver name of this SQP."""
OPTIONS = ("tol", "max_iter", "jit", "verbose", "qp_tol")
"""The options of ``solver="riccati-sqp"`` (``OCPSolver``'s keyword arguments)."""
DELTA_MIN, DELTA_GROWTH, DELTA_MAX = 1e-4, 8.0, 1e10
"""The Hessian regularisation δ I when the QP refuses the exact Hessian (see above)."""
RHO_MARGIN = 2.0
ARMIJO = 1e-4
"""Sufficient decrease of the l1 merit: φ(α) <= φ(0) + ARMIJO α Dφ."""
RELAX, THETA_MIN = 0.5, 1e-4
"""The fraction of the linearised constraints' correction asked for halves on each refused
QP (``relax``), down to THETA_MIN."""
MIN_STEP = 1e-8
"""The line search's smallest step fraction (taken when no larger one decreases the merit)."""


@dataclass
class KKT:
    """The scaled KKT errors of an iterate (IPOPT's definitions)."""

    stationarity: float
    primal: float
    complementarity: float

    @property
    def error(self) -> float:
        """The largest of the three."""
        return max(self.stationarity, self.primal, self.complementarity)


class RiccatiSQP:
    """The SQP of the module docstring for the one phase of ``ocp_solver`` (an
    ``OCPSolver`` whose transcription is built); ``solve`` has ``NLPSolver.solve``'s
    interface and returns an ``NLPResult`` in the OCP's NLP variables.

    Args:
        ocp_solver: the ``OCPSolver`` (its problem, transcription and NLP layout).
        tol: the KKT test's tolerance (scaled, as IPOPT's ``tol``).
        max_iter: SQP iterations at most. qp_tol: the Riccati QP's tolerance.
        jit: compile the QP-building and merit Functions (``solvers.jit``).
        verbose: print one line per iteration.
    """

    solver = RICCATI_SQP

    def __init__(self, ocp_solver: Any, **options: Any) -> None:
        check_options(options, OPTIONS, RICCATI_SQP)
        problem, tr = ocp_solver.problem, ocp_solver.transcriptions[0]
        check_supported(problem, tr, ocp_solver.multiphase)
        self.tol = positive(options.get("tol", 1e-8), "tol")
        self.max_iter = integer(options.get("max_iter", 200), "max_iter")
        self.verbose = boolean(options.get("verbose", False), "verbose")
        jit = options.get("jit")         # None: the default (no JIT), as NLPSolver's jit=None
        jit = False if jit is None else boolean(jit, "jit")
        qp_tol = positive(options.get("qp_tol", 1e-9), "qp_tol")
        st = build_stages(problem, reference=None, transcription=tr, input_rate=None,
                          soft_states=(), soft_constraints=())
        self.st, self.problem = st, problem
        layout = node_layout(ocp_solver, st.N, RICCATI_SQP)
        self.xi, self.ui, self.n_w = layout.xi, layout.ui, layout.n_w
        self.w_x_scale, self.w_u_scale = layout.x_scale, layout.u_scale
        qp_options = {"tol": qp_tol, "max_iter": 100}
        self.engine = SparseEngine(st, soft_weight=1.0, regularization=1e-8, exact_hessian=True,
                                   **engine_options("riccati", None, qp_options, "sqp", 1,
                                                    0.0, jit))
        self._trial_x, self._trial_u = np.zeros_like(self.engine.Xf), np.zeros_like(self.engine.Uf)
        self._merit_out = np.zeros(2)
        merit = merit_function(st)
        merit = compile_function(merit, ("-O1",)) if jit else merit
        self._merit = BoundBuffers(merit, [self._trial_x, self._trial_u, self.engine.Pf,
                                           self.engine.x0], [self._merit_out[:1],
                                                             self._merit_out[1:]])
        colind, row = self.engine.qp.h_sp.get_ccs()
        col = np.repeat(np.arange(len(colind) - 1), np.diff(colind))
        self._diag = np.flatnonzero(np.asarray(row) == col)
        nlp = ocp_solver._nlp
        self._g = ca.Function("riccati_sqp_g", [nlp["x"], nlp["p"]], [nlp["g"]])
        self.n_g = int(nlp["g"].numel())
        self.delta = 0.0
        self._current = (np.nan, np.nan)
        """(f, ‖c‖₁) at the plan (the merit's parts)."""

    # ------------------------------------------------------------------ interface
    def solve(self, w0: np.ndarray, *, p: np.ndarray, best_iterate: bool = False,
              **_ignored: Any) -> NLPResult:
        """Solve from the NLP point ``w0`` (n_w,) with the NLP parameters ``p``
        (``OCPSolver.parameter_vector``). The NLP's ``lbx`` / ``ubx`` / multiplier guesses
        are not read (the bounds are the OCP's own, in the stages). Raises ``SolverError``
        unless converged or ``best_iterate``."""
        t0 = time.perf_counter()
        e, st = self.engine, self.st
        e.X[:st.nx] = (w0[self.xi] * self.w_x_scale).T
        e.U[:] = (w0[self.ui] * self.w_u_scale).T
        x_init = self.problem.x_initial.astype(float)
        e.P[:] = stage_matrix(st, p[:st.n_p], p[st.n_p:], np.zeros((st.N + 1, 0)), x_init,
                              self.problem.t0)
        e.x0[:] = x_init
        status, iterations, kkt, info = self._iterate()
        w = np.zeros(self.n_w)
        w[self.xi] = e.X[:st.nx].T / self.w_x_scale
        w[self.ui] = e.U.T / self.w_u_scale
        wall = time.perf_counter() - t0
        success = status == "converged"
        stats = {"return_status": status, "success": success, "iter_count": iterations,
                 "t_wall_total": wall, "kkt_stationarity": kkt.stationarity,
                 "kkt_primal": kkt.primal, "kkt_complementarity": kkt.complementarity, **info}
        result = NLPResult(x=w, f=self._current[0],
                           g=np.asarray(self._g(w, p)).reshape(-1), lam_x=np.zeros(0),
                           lam_g=np.zeros(0), status=status, success=success,
                           converged=success, iterations=iterations, solve_time=wall,
                           stats=stats)
        if success or best_iterate:
            return result
        raise SolverError(f"riccati-sqp did not converge (KKT error {kkt.error:.2e}, tol "
                          f"{self.tol:g}, after {iterations} iterations)", status=status,
                          stats=stats, hint="raise max_iter, give a better guess or use "
                                            "solver='ipopt'" if status == "max_iter" else
                          "the QP was refused even regularised: use solver='ipopt'")

    # ------------------------------------------------------------------ iteration
    def _iterate(self) -> tuple[str, int, KKT, dict[str, Any]]:
        """SQP iterations on the engine's plan; (status, iterations, KKT, statistics)."""
        e = self.engine
        lam_a, lam_x = np.zeros(e.qp.m), np.zeros(e.qp.nw)
        e.lam_in[:] = 0.0
        self.delta, rho = 0.0, 0.0
        self._trial_x[:], self._trial_u[:] = e.Xf, e.Uf
        self._merit.evaluate()
        self._current = (float(self._merit_out[0]), float(self._merit_out[1]))
        info = {"qp_iterations": 0, "regularized": 0, "line_search_backtracks": 0}
        kkt = KKT(np.inf, np.inf, np.inf)
        for it in range(self.max_iter + 1):
            e.eval()
            if e.data_check() is not None:
                return "failed", it, kkt, info
            kkt = self.kkt(lam_a, lam_x, full=self.verbose or it == self.max_iter)
            if self.verbose:
                print(f"riccati-sqp {it:3d}: KKT {kkt.error:.2e} (stat {kkt.stationarity:.1e}"
                      f" primal {kkt.primal:.1e} compl {kkt.complementarity:.1e}) "
                      f"delta {self.delta:.1e}")
            if kkt.error <= self.tol:
                return "converged", it, kkt, info
            if it == self.max_iter:
                break
            ok, qp_iters, theta = self._solve_qp(lam_a, lam_x)
            info["qp_iterations"] += qp_iters
            info["regularized"] += int(theta < 1.0)
            if not ok:
                return "failed", it, kkt, info
            res = e.conic.res
            la, lx = res["lam_a"], res["lam_x"]       # both non-empty (gap rows, variables)
            rho = max(rho, RHO_MARGIN * max(la.max(), -la.min(), lx.max(), -lx.min()))
            alpha, backtracks = self._line_search(res["x"], rho, theta)
            info["line_search_backtracks"] += backtracks
            e.apply(alpha * res["x"])
            lam_a += alpha * (res["lam_a"] - lam_a)
            lam_x += alpha * (res["lam_x"] - lam_x)
            e.lam_in[:] = lam_a
        return "max_iter", self.max_iter, kkt, info

    def _solve_qp(self, lam_a: np.ndarray, lam_x: np.ndarray) -> tuple[bool, int, float]:
        """The QP in the engine's buffers, warm-started from the multipliers; where the
        Riccati solver refuses it, retried regularised and relaxed (``relax``) at once, as the
        failure may be a non-convex reduced Hessian or an infeasible linearisation (measured
        on P1: raising δ alone where the factorisation failed and halving θ alone where the
        solver did not converge takes 12 SQP iterations instead of 9); (solved, QP
        iterations, θ)."""
        qp = self.engine.conic
        a = qp.args
        h = a["h"]
        a["lam_x0"][:], a["lam_a0"][:] = lam_x, lam_a
        base: np.ndarray | None = None
        bounds: dict[str, np.ndarray] = {}
        delta, theta, iters = 0.0, 1.0, 0
        while True:
            ok, _, n = qp.solve()
            iters += n
            if ok and np.isfinite(qp.res["x"]).all():
                self.delta = delta
                return True, iters, theta
            if base is None:             # the exact QP's data, kept for the retries
                base = h[self._diag].copy()
                bounds = {key: a[key].copy() for key in ("lba", "uba", "lbx", "ubx")}
            delta = max(DELTA_MIN, self.delta / 3) if delta == 0 else delta * DELTA_GROWTH
            theta *= RELAX
            if delta > DELTA_MAX or theta < THETA_MIN:
                return False, iters, theta
            h[self._diag] = base + delta
            relax(a, bounds, theta)

    def _merit_at(self, z: np.ndarray, alpha: float, rho: float) -> float:
        """The l1 merit at the plan + alpha z (z: the QP step, scaled)."""
        e = self.engine
        self._trial_x[:] = e.Xf + alpha * z[e.qp.x_idx] * e.x_scale
        self._trial_u[:] = e.Uf + alpha * z[e.qp.u_idx] * e.u_scale
        self._merit.evaluate()
        return float(self._merit_out[0] + rho * self._merit_out[1])

    def _line_search(self, z: np.ndarray, rho: float, theta: float) -> tuple[float, int]:
        """Backtracking on the l1 merit from the QP step ``z`` of the rows relaxed by
        ``theta``; (step fraction, backtracks). ``_current`` becomes (f, ‖c‖₁) at the step
        taken."""
        f0, v0 = self._current
        phi0 = f0 + rho * v0
        slope = float(self.engine.conic.args["g"] @ z) - rho * theta * v0
        alpha, backtracks = 1.0, 0
        while True:
            phi = self._merit_at(z, alpha, rho)
            if phi <= phi0 + ARMIJO * alpha * min(slope, 0.0) or alpha <= MIN_STEP:
                break
            alpha *= 0.5
            backtracks += 1
        self._current = (float(self._merit_out[0]), float(self._merit_out[1]))
        return alpha, backtracks

    def kkt(self, lam_a: np.ndarray, lam_x: np.ndarray, full: bool = True) -> KKT:
        """IPOPT's scaled KKT errors at the plan (the QP data in the buffers are its
        linearisation: ``grad_lag`` = g + Aᵀ lam_a the Lagrangian's gradient, lba / uba the
        rows' bounds minus their values) with the multipliers (lam_a = the engine's
        ``lam_in``, lam_x) (CasADi's signs). Unless ``full``, complementarity is not
        computed (inf) where stationarity or feasibility already fail the test."""
        qp = self.engine.conic
        a = qp.args
        x0 = self.engine.qp.x_idx[:self.st.nxa]
        grad = self.engine.grad_lag + lam_x      # the engine's lam_in is lam_a
        grad[x0] = 0.0                  # x_0 is fixed: its bound multiplier is free
        n = lam_a.size + lam_x.size
        s_d = max(100.0, (np.abs(lam_a).sum() + np.abs(lam_x).sum()) / max(n, 1)) / 100.0
        primal = max(0.0, a["lba"].max(), -a["uba"].min(), a["lbx"].max(), -a["ubx"].min())
        stationarity = float(max(grad.max(), -grad.min()) / s_d)
        if not full and max(stationarity, primal) > self.tol:
            return KKT(stationarity, float(primal), np.inf)
        lx = lam_x.copy()
        lx[x0] = 0.0
        comp = max(_complementarity(lam_a, a["lba"], a["uba"]),
                   _complementarity(lx, a["lbx"], a["ubx"]))
        return KKT(stationarity, float(primal), float(comp / s_d))


def relax(args: dict[str, np.ndarray], bounds: dict[str, np.ndarray], theta: float) -> None:
    """The QP's rows and bounds (``bounds``: lba, uba, lbx, ubx, the constraints' bounds
    minus their values at the iterate) relaxed to ask for the fraction ``theta`` of the
    correction (written into ``args``): equalities lo = hi = v become θ v, a violated lower
    bound lo > 0 becomes θ lo, a violated upper one hi < 0 θ hi; the others are kept, so the
    step 0 is feasible up to the equalities' θ v (an infeasible linearisation becomes feasible
    for θ small enough)."""
    for lo_key, hi_key in (("lba", "uba"), ("lbx", "ubx")):
        lo, hi = bounds[lo_key], bounds[hi_key]
        equal = lo == hi
        args[lo_key][:] = np.where(equal | (lo > 0), theta * lo, lo)
        args[hi_key][:] = np.where(equal | (hi < 0), theta * hi, hi)


def _complementarity(lam: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """max |λ| times the slack of its active side (λ > 0: upper, λ < 0: lower; the
    bounds minus the values: upper >= 0 >= lower when feasible)."""
    up = np.where(lam > 0, lam * np.where(np.isfinite(upper), upper, 0.0), 0.0)
    low = np.where(lam < 0, lam * np.where(np.isfinite(lower), lower, 0.0), 0.0)
    return float(max(np.abs(up).max(initial=0.0), np.abs(low).max(initial=0.0)))


def merit_function(st: Stages) -> ca.Function:
    """(X (nxa (N+1),), U (nu N,), Pm (nP (N+1),), x0 (nxa,)) -> (f, ‖c‖₁): the objective
    (stage costs + terminal cost) and the l1 violation of the dynamics gaps, the stage rows,
    the control bounds (scaled by ``u_scale``) and the initial state."""
    N, nxa, nu, nP = st.N, st.nxa, st.nu, st.nP
    X, U = ca.MX.sym("X", nxa * (N + 1)), ca.MX.sym("U", nu * N)
    P, x0 = ca.MX.sym("P", nP * (N + 1)), ca.MX.sym("x0", nxa)
    Xm, Um, Pm = (ca.reshape(X, nxa, N + 1), ca.reshape(U, nu, N), ca.reshape(P, nP, N + 1))
    f = ca.sum2(st.L.map(N)(Xm[:, :N], Um, Pm[:, :N])) + st.M(Xm[:, N], Pm[:, N])
    viol = ca.sum1(ca.sum2(ca.fabs(st.F.map(N)(Xm[:, :N], Um, Pm[:, :N]) - Xm[:, 1:])))
    viol += ca.sum1(ca.fabs(Xm[:, 0] - x0))

    def excess(c: Any, lb: np.ndarray, ub: np.ndarray) -> Any:
        lo, hi = ca.DM(lb), ca.DM(ub)
        return ca.sum1(ca.sum2(ca.fmax(lo - c, 0) + ca.fmax(c - hi, 0)))
    usc = ca.DM(st.u_scale)
    viol += excess(Um / usc, st.ua_lb / st.u_scale, st.ua_ub / st.u_scale) if nu else 0
    if st.first.n:
        viol += excess(st.first.fn(Xm[:, 0], Um[:, 0], Pm[:, 0]), st.first.lb, st.first.ub)
    if st.mid.n and N > 1:
        c = st.mid.fn.map(N - 1)(Xm[:, 1:N], Um[:, 1:], Pm[:, 1:N])
        viol += excess(c, np.tile(st.mid.lb[:, None], (1, N - 1)),
                       np.tile(st.mid.ub[:, None], (1, N - 1)))
    if st.last.n:
        viol += excess(st.last.fn(Xm[:, N], Pm[:, N]), st.last.lb, st.last.ub)
    return ca.Function("riccati_sqp_merit", [X, U, P, x0], [f, viol])
