"""A structured QP solver for optimal-control QPs: a primal-dual interior point method (Mehrotra
predictor-corrector) whose Newton systems are solved by a Riccati recursion over the stages,
written as CasADi Functions (a stage Function called N times: O(N) work and build, codegen-
and JIT-able).

The QP, stages k = 0..N-1 with w_k = (x_k, u_k) (nx + nu,) and the terminal state x_N:

    min   Σ_k ½ w_kᵀ H_k w_k + g_kᵀ w_k  +  ½ x_Nᵀ H_N x_N + g_Nᵀ x_N
    s.t.  x_0 = x̄_0,   x_{k+1} = A_k x_k + B_k u_k + c_k,
          lb_k <= w_k <= ub_k,   lg_k <= C_k w_k <= ug_k,   (terminal: on x_N, C_N x_N)

Infinite bounds are inactive (masked at run time). Multipliers: λ >= 0 of the inequalities
(upper and lower rows separately), π_k of the dynamics (π_0 of the initial condition), with
the Lagrangian Σ cost + λᵀ(G w - h) + Σ π_{k+1}ᵀ(A_k x_k + B_k u_k + c_k - x_{k+1}) + ...,
so that the stationarity of stage k reads H_k w_k + g_k + G_kᵀ λ_k + [A_k B_k]ᵀ π_{k+1}
- [π_k; 0] = 0.

Accuracy: the KKT residuals reach ~1e-9 relative (rounding with λ/t ~ 1e12). Where a
constraint is active with a (near) zero multiplier (degenerate), an interior point stops
~sqrt(μ) from the vertex (3e-5 measured on the quadrotor MPC's QP, thrusts at their lower
bound with zero multipliers). So the best iterate is finished by one Newton step on its active
set (rows whose multiplier exceeds their slack held as equalities, the others dropped), kept
only if the multipliers keep their signs, every row holds and the KKT residual is no worse:
on that QP it lands on the vertex to 3e-8 (as an active-set solver does). Where it is refused
(its multipliers, from a barrier weight of ~1e11 on the active rows, can lose 1e-8..1e-6 to
rounding) the interior point's answer is returned as it is, up to ~1e-7 off the vertex.

Warm start (``warm_steps``, on by default): given a guess of the multipliers (``solve``'s
``lam0``; in MPC the previous QP's, shifted one stage), the QP with the guessed rows held as
equalities is solved first by the same active-set Newton step (one factorisation, one
refinement), with up to ``warm_steps - 1`` one-row corrections; it is the answer only if it
passes the stopping test above, else the interior point runs cold. In MPC it answers nearly
every QP after the first step (P2: 104 of 104, the quadrotor 126 of 129), at a quarter of the
cold solve's instructions (``benchmarks/README.md``).

The Riccati step of each iteration costs O(N (nx + nu)³) against O((N nu)³) for the dense
condensed QP and a general sparse factorisation of the whole KKT matrix.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from solvers.buffers import FastFunction
from solvers.checks import boolean, float_array, integer, positive
from solvers.errors import DimensionError, InvalidInputError, NonFiniteError
from solvers.jit import jit_options
from solvers.riccati_c import WARM_STEPS, c_available, stage_function

BIG = 1e19
FRACTION = 0.995
"""Fraction of the step to the boundary of t, λ >= 0 taken."""
KEEP_MU = 1e-2
"""The complementarity target is at least KEEP_MU times the KKT residual."""
STALL = 6
"""Iterations without a better iterate after which the method stops (returning the best)."""
GAMMA = 1e-3
"""Every product t_i λ_i stays above GAMMA times their mean (the wide neighbourhood of the
central path), so that no pair reaches the boundary long before the others."""
"""Bounds of magnitude at least BIG are infinite (inactive)."""
POLISH_SLACK = 1e-10
"""Slack given to the active rows in the final active-set Newton step (``_polish``)."""
REFINE = 1
"""Refinements of an active-set step (``_active_step``): the step again from its own point
with the same barrier weights (the same Newton matrix): the first step's rounding, ~eps λ /
``POLISH_SLACK`` in the multipliers (7e-5 of the KKT residual measured on a random QP), is
proportional to the step, the refinement's to the small remainder (4e-11)."""
GUESS = 1e-6
"""The warm start guesses a row active where its multiplier guess exceeds GUESS scale (an
interior point's answer leaves ~μ/t > 0 on the inactive rows)."""


@dataclass
class RiccatiSolution:
    """The solution of ``RiccatiQP.solve``.

    Attributes:
        x: states (N+1, nx). u: controls (N, nu). pi: dynamics multipliers (N+1, nx)
        (pi[0]: of x_0 = x̄_0). lam_upper, lam_lower: multipliers >= 0 of the upper and lower
        bounds of the stage vectors w (N, nx+nu) and (terminal) x_N (nx,) stacked as the last
        row's first nx entries; lam_rows_upper, lam_rows_lower: of the rows C w (N+1, ng).
        iterations: interior-point iterations (0 when the warm start's answer was taken).
        success: the KKT residuals and the duality measure are below the tolerance, and the
            answer is finite (False for a stage QP that is not convex on the dynamics: then
            the arrays may hold NaN or inf and must not be used; ``residual`` is inf).
        residual: the largest of them. lam: every inequality row's multiplier, stacked
        (the layout of ``solve``'s ``lam0``: per stage [ub; lb; ug; lg] rows, the terminal
        stage last). warm: the answer is the warm start's (``RiccatiQP``). warm_solves:
        active-set solves that the warm start made (accepted or not).
    """

    x: np.ndarray
    u: np.ndarray
    pi: np.ndarray
    lam_upper: np.ndarray
    lam_lower: np.ndarray
    lam_rows_upper: np.ndarray
    lam_rows_lower: np.ndarray
    iterations: int
    success: bool
    residual: float
    lam: np.ndarray | None = None
    warm: bool = False
    warm_solves: int = 0


def _stage_functions(nx: int, nu: int) -> tuple[ca.Function, ca.Function]:
    """The backward (cost-to-go) and forward (rollout) steps of the Riccati recursion."""
    nw = nx + nu
    Pn, pn = ca.SX.sym("Pn", nx, nx), ca.SX.sym("pn", nx)
    H, g = ca.SX.sym("H", nw, nw), ca.SX.sym("g", nw)
    A, B, d = ca.SX.sym("A", nx, nx), ca.SX.sym("B", nx, nu), ca.SX.sym("d", nx)
    AB = ca.horzcat(A, B)
    F = H + AB.T @ Pn @ AB
    f = g + AB.T @ (Pn @ d + pn)
    Fxx, Fux, Fuu = F[:nx, :nx], F[nx:, :nx], F[nx:, nx:]
    R = ca.chol(Fuu)                                    # Fuu = Rᵀ R (nu x nu)
    sol = -_triangular_solve(R, _triangular_solve(R.T, ca.horzcat(Fux, f[nx:]), lower=True))
    K, kk = sol[:, :nx], sol[:, nx]
    P = Fxx + Fux.T @ K
    P = 0.5 * (P + P.T)
    p = f[:nx] + Fux.T @ kk
    back = ca.Function("riccati_back", [Pn, pn, H, g, A, B, d], [P, p, K, kk])
    dx = ca.SX.sym("dx", nx)
    Ks, ks = ca.SX.sym("K", nu, nx), ca.SX.sym("k", nu)
    du = Ks @ dx + ks
    fwd = ca.Function("riccati_fwd", [dx, Ks, ks, A, B, d], [du, A @ dx + B @ du + d])
    return back, fwd


def _triangular_solve(R: ca.SX, b: ca.SX, lower: bool = False) -> ca.SX:
    """R⁻¹ b for a triangular R (upper, or ``lower``) by substitution."""
    n = R.shape[0]
    x: list[Any] = [None] * n
    order = range(n) if lower else reversed(range(n))
    for i in order:
        s = b[i, :]
        for j in (range(i) if lower else range(i + 1, n)):
            s = s - R[i, j] * x[j]
        x[i] = s / R[i, i]
    return ca.vertcat(*x)


def _ineq_function(nw: int, ng: int) -> ca.Function:
    """Per stage: the inequalities G w <= h with G = [I; -I; C; -C], their masked slack and
    multiplier terms: (w, lam, t, H, g, lb, ub, C, lg, ug, sigma_mu, corr) -> (H + GᵀΣG, the
    gradient of the Newton LQ, G, h - G w - t, the complementarity target r_c, mask)."""
    w, H, g = ca.SX.sym("w", nw), ca.SX.sym("H", nw, nw), ca.SX.sym("g", nw)
    ni = 2 * nw + 2 * ng
    lam, t, corr = ca.SX.sym("lam", ni), ca.SX.sym("t", ni), ca.SX.sym("corr", ni)
    lb, ub, C = ca.SX.sym("lb", nw), ca.SX.sym("ub", nw), ca.SX.sym("C", ng, nw)
    lg, ug, smu = ca.SX.sym("lg", ng), ca.SX.sym("ug", ng), ca.SX.sym("sigma_mu")
    eye = ca.SX.eye(nw)
    G = ca.vertcat(eye, -eye, C, -C)
    h = ca.vertcat(ub, -lb, ug, -lg)
    mask = ca.fabs(h) < BIG
    hm = ca.if_else(mask, h, 0)
    r_t = ca.if_else(mask, hm - G @ w - t, 0)
    r_c = ca.if_else(mask, smu - t * lam - corr, 0)
    sig = ca.if_else(mask, lam / t, 0)
    Ht = H + G.T @ ca.diag(sig) @ G
    gh = H @ w + g + G.T @ (lam * mask) + G.T @ ca.if_else(mask, (r_c - lam * r_t) / t, 0)
    return ca.Function("riccati_ineq", [w, lam, t, H, g, lb, ub, C, lg, ug, smu, corr],
                       [Ht, gh, G, r_t, r_c, mask])


class RiccatiQP:
    """The interior point method of the module docstring for fixed sizes.

    Args:
        N: stages. nx, nu: states and controls per stage. ng, ng_N: general rows per stage
            and at the terminal state. tol: KKT residuals and duality measure at the answer.
        max_iter: interior-point iterations at most.
        warm_steps: the warm start's active-set solves at most (0: none). Before the interior
            point, the equality-constrained QP on the active set guessed from ``solve``'s
            ``lam0`` (rows with lam0 > ``GUESS`` scale; in MPC the previous solution's
            multipliers shifted one stage) is solved by one Riccati factorisation (the Newton
            step of ``_polish``, refined once), followed by up to ``warm_steps - 1``
            active-set corrections (the row with the most negative multiplier dropped, the
            most violated row added). Its answer is taken only if it passes the
            interior point's own stopping test (every row feasible, multipliers >= 0,
            stationarity and complementarity to ``tol``); else the interior point runs from
            its cold start. So the answer is a verified KKT point either way.
        jit: compile the stage Functions with the system C compiler (``solvers.jit``; the
            ``"casadi"`` implementation only).
        implementation: ``"c"`` (the same method in hand-written C, ``solvers.riccati_c``,
            compiled for these sizes and cached on disk), ``"casadi"`` (CasADi Functions
            driven from Python), or None: ``"c"`` when a C compiler is found, else
            ``"casadi"``. Both give the same numbers to rounding.
    """

    def __init__(self, N: int, nx: int, nu: int, ng: int = 0, ng_N: int = 0, *,
                 tol: float = 1e-9, max_iter: int = 60, warm_steps: int = WARM_STEPS,
                 jit: bool = False, implementation: str | None = None) -> None:
        for name, value, low in (("N", N, 1), ("nx", nx, 1), ("nu", nu, 1), ("ng", ng, 0),
                                 ("ng_N", ng_N, 0)):
            integer(value, f"RiccatiQP {name}", low)
        if N < 1 or nx < 1 or nu < 1 or ng < 0 or ng_N < 0:
            raise InvalidInputError(f"RiccatiQP: expected N, nx, nu >= 1 and ng, ng_N >= 0, "
                                    f"got N={N}, nx={nx}, nu={nu}, ng={ng}, ng_N={ng_N}")
        self.N, self.nx, self.nu, self.ng, self.ng_N = N, nx, nu, ng, ng_N
        self.tol = positive(tol, "RiccatiQP tol")
        if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) \
                or max_iter < 1:
            raise InvalidInputError(f"RiccatiQP max_iter: expected an integer >= 1, got "
                                    f"{max_iter!r}")
        self.max_iter = int(max_iter)
        if isinstance(warm_steps, bool) or not isinstance(warm_steps, (int, np.integer)) \
                or warm_steps < 0:
            raise InvalidInputError(f"RiccatiQP warm_steps: expected an integer >= 0, got "
                                    f"{warm_steps!r}")
        self.warm_steps = int(warm_steps)
        self.nw = nx + nu
        self.jit = boolean(jit, "RiccatiQP jit")
        self.ni, self.ni_N = 2 * self.nw + 2 * ng, 2 * nx + 2 * ng_N
        self.implementation = choose_implementation(implementation)
        self._c_solver: FastFunction | None = None      # compiled at the first solve
        if self.implementation == "casadi":
            self._iteration = FastFunction(self._build_iteration())

    # ------------------------------------------------------------------ the Newton step
    def _build_iteration(self) -> ca.Function:
        N, nx, nu, nw, ni, niN = self.N, self.nx, self.nu, self.nw, self.ni, self.ni_N
        stage_fns = [*_stage_functions(nx, nu), _ineq_function(nw, self.ng),
                     _ineq_function(nx, self.ng_N)]
        back, fwd, ineq, ineq_N = stage_fns
        sym = ca.MX.sym
        W, XN = sym("W", nw, N), sym("xN", nx)
        LAM, T = sym("lam", ni * N + niN), sym("t", ni * N + niN)
        PI = sym("pi", nx, N + 1)
        H, g = sym("H", nw, nw * N), sym("g", nw, N)
        HN, gN = sym("HN", nx, nx), sym("gN", nx)
        A, B, c = sym("A", nx, nx * N), sym("B", nx, nu * N), sym("c", nx, N)
        x0 = sym("x0", nx)
        lb, ub, lbN, ubN = sym("lb", nw, N), sym("ub", nw, N), sym("lbN", nx), sym("ubN", nx)
        C, lg, ug = sym("C", self.ng, nw * N), sym("lg", self.ng, N), sym("ug", self.ng, N)
        CN, lgN, ugN = sym("CN", self.ng_N, nx), sym("lgN", self.ng_N), sym("ugN", self.ng_N)
        smu, CORR = sym("sigma_mu"), sym("corr", ni * N + niN)
        data = [H, g, HN, gN, A, B, c, x0, lb, ub, lbN, ubN, C, lg, ug, CN, lgN, ugN]
        names = ["H", "g", "HN", "gN", "A", "B", "c", "x0", "lb", "ub", "lbN", "ubN", "C", "lg",
                 "ug", "CN", "lgN", "ugN"]
        # inequality terms of every stage
        sl = [slice(k * ni, (k + 1) * ni) for k in range(N)] + [slice(N * ni, N * ni + niN)]
        stage = []
        for k in range(N):
            stage.append(ineq(W[:, k], LAM[sl[k]], T[sl[k]], H[:, k * nw:(k + 1) * nw], g[:, k],
                              lb[:, k], ub[:, k], C[:, k * nw:(k + 1) * nw], lg[:, k], ug[:, k],
                              smu, CORR[sl[k]]))
        stage.append(ineq_N(XN, LAM[sl[N]], T[sl[N]], HN, gN, lbN, ubN, CN, lgN, ugN, smu,
                            CORR[sl[N]]))
        Xs = [W[:nx, k] for k in range(N)] + [XN]
        Ak = [A[:, k * nx:(k + 1) * nx] for k in range(N)]
        Bk = [B[:, k * nu:(k + 1) * nu] for k in range(N)]
        d = [Ak[k] @ Xs[k] + Bk[k] @ W[nx:, k] + c[:, k] - Xs[k + 1] for k in range(N)]
        # Riccati: backward, then the rollout from Δx_0 = x̄_0 - x_0
        P, p = stage[N][0], stage[N][1]
        Ps: list[Any] = [None] * (N + 1)
        ps: list[Any] = [None] * (N + 1)
        Ks: list[Any] = [None] * N
        ks: list[Any] = [None] * N
        Ps[N], ps[N] = P, p
        for k in reversed(range(N)):
            P, p, Ks[k], ks[k] = back(P, p, stage[k][0], stage[k][1], Ak[k], Bk[k], d[k])
            Ps[k], ps[k] = P, p
        dx = x0 - Xs[0]
        dW, pis = [], []
        for k in range(N):
            pis.append(Ps[k] @ dx + ps[k])
            du, dxn = fwd(dx, Ks[k], ks[k], Ak[k], Bk[k], d[k])
            dW.append(ca.vertcat(dx, du))
            dx = dxn
        pis.append(Ps[N] @ dx + ps[N])
        dWm, dXN = ca.horzcat(*dW), dx
        # slack and multiplier steps
        dT, dL = [], []
        for k in range(N + 1):
            Ht, gh, G, r_t, r_c, mask = stage[k]
            Gdw = G @ (dW[k] if k < N else dXN)
            t_k, l_k = T[sl[k]], LAM[sl[k]]
            dT.append(ca.if_else(mask, r_t - Gdw, 0))
            dL.append(ca.if_else(mask, (l_k * Gdw + r_c - l_k * r_t) / t_k, 0))
        dTv, dLv = ca.vertcat(*dT), ca.vertcat(*dL)
        # stationarity residual at the current point (the convergence test)
        res = self._residuals(W, XN, LAM, PI, H, g, HN, gN, Ak, Bk, d, x0, stage, sl, T)
        return ca.Function(
            "riccati_ipm_step",
            [W, XN, LAM, T, PI, smu, CORR] + data,
            [dWm, dXN, dLv, dTv, ca.horzcat(*pis), res],
            ["W", "xN", "lam", "t", "pi", "sigma_mu", "corr"] + names,
            ["dW", "dxN", "dlam", "dt", "pi_full", "residual"],
            jit_options(("-O2",)) if self.jit else {})

    def _residuals(self, W, XN, LAM, PI, H, g, HN, gN, Ak, Bk, d, x0, stage, sl, T) -> ca.MX:
        """max |stationarity|, |dynamics|, |x_0 - x̄_0|, |h - G w - t| at the current point."""
        N, nx, nw = self.N, self.nx, self.nw
        parts = []
        for k in range(N):
            G, r_t, mask = stage[k][2], stage[k][3], stage[k][5]
            grad = H[:, k * nw:(k + 1) * nw] @ W[:, k] + g[:, k] + G.T @ (LAM[sl[k]] * mask)
            grad += ca.horzcat(Ak[k], Bk[k]).T @ PI[:, k + 1]
            grad -= ca.vertcat(PI[:, k], ca.DM.zeros(nw - nx))
            parts += [grad, d[k], r_t]
        G, r_t, mask = stage[N][2], stage[N][3], stage[N][5]
        parts += [HN @ XN + gN + G.T @ (LAM[sl[N]] * mask) - PI[:, N], r_t, x0 - W[:nx, 0]]
        return ca.mmax(ca.fabs(ca.vertcat(*parts)))

    # ------------------------------------------------------------------ solving
    def solve(self, H: np.ndarray, g: np.ndarray, A: np.ndarray, B: np.ndarray, c: np.ndarray,
              x0: np.ndarray, HN: np.ndarray, gN: np.ndarray, lb: np.ndarray | None = None,
              ub: np.ndarray | None = None, lbN: np.ndarray | None = None,
              ubN: np.ndarray | None = None, C: np.ndarray | None = None,
              lg: np.ndarray | None = None, ug: np.ndarray | None = None,
              CN: np.ndarray | None = None, lgN: np.ndarray | None = None,
              ugN: np.ndarray | None = None, lam0: np.ndarray | None = None) -> RiccatiSolution:
        """Solve the QP. Shapes: H (N, nw, nw), g (N, nw), A (N, nx, nx), B (N, nx, nu),
        c (N, nx), x0 (nx,), HN (nx, nx), gN (nx,), lb/ub (N, nw), lbN/ubN (nx,), C (N, ng, nw),
        lg/ug (N, ng), CN (ng_N, nx), lgN/ugN (ng_N,); bounds default to ±inf. lam0
        (N (2 nw + 2 ng) + 2 nx + 2 ng_N,): the warm start's guess (``RiccatiSolution.lam``'s
        layout; rows > ``GUESS`` scale guessed active), default none active."""
        N, nx, nu, nw, ng, ngN = self.N, self.nx, self.nu, self.nw, self.ng, self.ng_N
        inf = np.inf
        arrays = {
            "H": (H, (N, nw, nw), None), "g": (g, (N, nw), None), "A": (A, (N, nx, nx), None),
            "B": (B, (N, nx, nu), None), "c": (c, (N, nx), None), "x0": (x0, (nx,), None),
            "HN": (HN, (nx, nx), None), "gN": (gN, (nx,), None), "lb": (lb, (N, nw), -inf),
            "ub": (ub, (N, nw), inf), "lbN": (lbN, (nx,), -inf), "ubN": (ubN, (nx,), inf),
            "C": (C, (N, ng, nw), 0.0), "lg": (lg, (N, ng), -inf), "ug": (ug, (N, ng), inf),
            "CN": (CN, (ngN, nx), 0.0), "lgN": (lgN, (ngN,), -inf), "ugN": (ugN, (ngN,), inf)}
        v = {key: _array(val, shape, fill, key) for key, (val, shape, fill) in arrays.items()}
        n_rows = N * self.ni + self.ni_N
        guess = _array(lam0, (n_rows,), 0.0, "lam0")
        data = [np.hstack(list(v["H"])), v["g"].T, v["HN"], v["gN"], np.hstack(list(v["A"])),
                np.hstack(list(v["B"])), v["c"].T, v["x0"], v["lb"].T, v["ub"].T, v["lbN"],
                v["ubN"], np.hstack(list(v["C"])) if ng else np.zeros((0, nw * N)),
                v["lg"].T, v["ug"].T, v["CN"], v["lgN"], v["ugN"]]
        h = np.concatenate([np.concatenate([v["ub"][k], -v["lb"][k], v["ug"][k], -v["lg"][k]])
                            for k in range(N)] + [v["ubN"], -v["lbN"], v["ugN"], -v["lgN"]])
        flat = [np.ravel(a, order="F") for a in data]
        finite = np.abs(h) < BIG
        if self.implementation == "c":
            if self._c_solver is None:
                self._c_solver = FastFunction(stage_function(N, nx, nu, ng, ngN, self.tol,
                                                             self.max_iter, self.warm_steps))
            W, XN, pi, lam, stats = self._c_solver(*flat, guess)
            return self._solution(W.reshape((nw, N), order="F"), XN.copy(),
                                  pi.reshape((nx, N + 1), order="F"), lam.copy(),
                                  int(stats[0]), bool(stats[1]), float(stats[2]),
                                  bool(stats[3]), int(stats[4]))
        scale = 1.0 + max(np.max(np.abs(v["g"]), initial=0.0), np.max(np.abs(v["gN"])),
                          np.max(np.abs(h[finite]), initial=0.0))
        warm, solves = self._warm(guess, flat, data, finite, h, scale)
        if warm is not None:
            W, XN, pi, lam, residual = warm
            return self._solution(W, XN, pi, lam, 0, True, residual, True, solves)
        sol = self._interior_point(flat, data, finite, h, scale)
        sol.warm_solves = solves
        return sol

    def _interior_point(self, flat: list[np.ndarray], data: list[np.ndarray],
                        mask: np.ndarray, h: np.ndarray, scale: float) -> RiccatiSolution:
        N, nx, nw = self.N, self.nx, self.nw
        W, XN = np.zeros((nw, N)), np.zeros(nx)
        n_act = max(int(mask.sum()), 1)
        t = np.where(mask, np.maximum(np.where(mask, h, 0.0) - self._gw(W, XN, data), 1.0), 1.0)
        lam = np.where(mask, 1.0, 0.0)
        pi = np.zeros((nx, N + 1))
        zero = np.zeros_like(t)
        it = 0
        best: tuple[Any, ...] = (np.inf, 0, W, XN, pi, lam, t)
        for it in range(self.max_iter + 1):
            mu = float(t[mask] @ lam[mask]) / n_act if mask.any() else 0.0
            dW, dXN, dl, dt, pi_full, res = (np.array(a, copy=True) for a in
                                             self._call(W, XN, lam, t, pi, 0.0, zero, flat))
            residual = max(float(res[0]) / scale, mu)
            if residual < best[0]:         # the best iterate: rounding may undo progress
                best = (residual, it, W.copy(), XN.copy(), pi.copy(), lam.copy(), t.copy())
            if residual <= self.tol or it == self.max_iter or it - best[1] > STALL:
                break
            a_aff = _step_length(t, dt, lam, dl, 1.0)
            mu_aff = float((t + a_aff * dt)[mask] @ (lam + a_aff * dl)[mask]) / n_act \
                if mask.any() else 0.0
            sigma = (mu_aff / mu) ** 3 if mu > 0 else 0.0
            # the complementarity target stays above a fraction of the KKT residual (a μ far
            # below the infeasibility makes λ/t huge before the residual is small)
            target = max(sigma * mu, KEEP_MU * float(res[0]) / scale)
            dW, dXN, dl, dt, pi_full, _ = (np.array(a, copy=True) for a in self._call(
                W, XN, lam, t, pi, target, dt * dl, flat))
            alpha = _neighbourhood(t, dt, lam, dl, mask, _step_length(t, dt, lam, dl,
                                                                       FRACTION))
            W += alpha * dW
            XN += alpha * dXN
            t += alpha * dt
            lam += alpha * dl
            pi += alpha * (pi_full - pi)
        residual, _, W, XN, pi, lam, t = best
        polished = self._polish(W, XN, pi, lam, t, flat, data, mask, h, scale, residual)
        if polished is not None:
            W, XN, pi, lam, residual = polished
        return self._solution(W, XN, pi, lam, it, residual <= self.tol, residual)

    def _polish(self, W: np.ndarray, XN: np.ndarray, pi: np.ndarray, lam: np.ndarray,
                t: np.ndarray, flat: list[np.ndarray], data: list[np.ndarray],
                mask: np.ndarray, h: np.ndarray, scale: float,
                residual: float) -> tuple[Any, ...] | None:
        """One Newton step on the active set of the interior point's answer (rows whose
        multiplier exceeds their slack): the active rows as equalities (``_active_step``),
        the others dropped. It moves a point that sits ~sqrt(μ) off a degenerate vertex onto
        it. Returned (W, XN, pi, lam, residual) only if the multipliers keep their signs, every
        row holds and the KKT residual is no worse than ``max(residual, tol)``; else None."""
        active = mask & (lam > t)
        if not active.any():
            return None
        W1, XN1, pi1, lam1, slack = self._active_step(W, XN, pi, lam, active, flat, data,
                                                      mask, h, scale)
        polished, lam1 = self._active_residual(W1, XN1, pi1, lam1, slack, flat, mask, scale)
        if not polished <= max(residual, self.tol):
            return None
        return W1, XN1, pi1, lam1, polished

    def _warm(self, guess: np.ndarray, flat: list[np.ndarray], data: list[np.ndarray],
              mask: np.ndarray, h: np.ndarray, scale: float) -> tuple[Any, int]:
        """The warm start of the class docstring: ((W, XN, pi, lam, residual) or None, the
        active-set solves made). From w = 0 on the rows with ``guess`` > ``GUESS`` scale;
        after a step that fails the test, the row with the most negative multiplier (below
        -tol scale) is dropped and the most violated row (by more than tol scale) added; it
        gives up when there is neither."""
        N, nx, nw = self.N, self.nx, self.nw
        W, XN, pi = np.zeros((nw, N)), np.zeros(nx), np.zeros((nx, N + 1))
        active, lam = mask & (guess > GUESS * scale), guess
        tol = self.tol * scale
        for solves in range(1, self.warm_steps + 1):
            W, XN, pi, lam, slack = self._active_step(W, XN, pi, lam, active, flat, data,
                                                      mask, h, scale)
            negative = np.where(mask & active & (lam < -tol), lam, np.inf)
            violated = np.where(mask & ~active & (slack < -tol), slack, np.inf)
            residual, lam_c = self._active_residual(W, XN, pi, lam, slack, flat, mask, scale)
            if residual <= self.tol:
                return (W, XN, pi, lam_c, residual), solves
            if np.isinf(negative).all() and np.isinf(violated).all():
                return None, solves
            active = active.copy()
            if np.isfinite(negative).any():
                active[np.argmin(negative)] = False
            if np.isfinite(violated).any():
                active[np.argmin(violated)] = True
        return None, self.warm_steps

    def _active_step(self, W: np.ndarray, XN: np.ndarray, pi: np.ndarray, lam: np.ndarray,
                     active: np.ndarray, flat: list[np.ndarray], data: list[np.ndarray],
                     mask: np.ndarray, h: np.ndarray, scale: float) -> tuple[Any, ...]:
        """One Newton step from (W, XN, pi) with the ``active`` rows held as equalities
        (multiplier max(lam, scale), slack ``POLISH_SLACK``: a barrier weight ~1e10 scale) and
        the others dropped (multiplier 0, slack 1: they add nothing): the QP restricted to the
        active set, solved by one Riccati factorisation, refined ``REFINE`` times. Returns
        (W, XN, pi, lam, slack) of the step's point: the active rows' new multipliers (0
        elsewhere) and h - G w of the finite rows (1 elsewhere), unclipped."""
        lam_a = np.where(active, np.maximum(lam, scale), 0.0)
        t_a = np.where(active, POLISH_SLACK, 1.0)
        zero = np.zeros_like(t_a)
        for _ in range(1 + REFINE):
            dW, dXN, dl, _, pi, _ = (np.array(a, copy=True) for a in
                                     self._call(W, XN, lam_a, t_a, pi, 0.0, zero, flat))
            W, XN = W + dW, XN + dXN
        lam1 = np.where(active, lam_a + dl, 0.0)
        slack = np.where(mask, h - self._gw(W, XN, data), 1.0)
        return W, XN, pi, lam1, slack

    def _active_residual(self, W: np.ndarray, XN: np.ndarray, pi: np.ndarray,
                         lam: np.ndarray, slack: np.ndarray, flat: list[np.ndarray],
                         mask: np.ndarray, scale: float) -> tuple[float, np.ndarray]:
        """The interior point's stopping measure max(KKT residual / scale, mean t λ) at a
        point of ``_active_step`` with λ and the slacks clipped at 0, and the clipped λ;
        inf when a multiplier or a slack is below -tol scale or not finite."""
        tol = self.tol * scale
        if not (np.isfinite(lam).all() and np.isfinite(slack).all()) or \
                (lam < -tol).any() or (slack[mask] < -tol).any():
            return np.inf, lam
        lam = np.maximum(lam, 0.0)
        t = np.where(mask, np.maximum(slack, 0.0), 1.0)
        res = np.array(self._call(W, XN, lam, t, pi, 0.0, np.zeros_like(t), flat)[5])
        mu = float(t[mask] @ lam[mask]) / max(int(mask.sum()), 1)
        residual = max(float(res.ravel()[0]) / scale, mu)
        return (residual if residual == residual else np.inf), lam

    def _call(self, W: np.ndarray, XN: np.ndarray, lam: np.ndarray, t: np.ndarray,
              pi: np.ndarray, smu: float, corr: np.ndarray, flat: list[np.ndarray]) -> Any:
        """One evaluation of the Newton step (flat column-major arguments)."""
        return self._iteration(W.ravel(order="F"), XN, lam, t, pi.ravel(order="F"), smu, corr,
                               *flat)

    def _gw(self, W: np.ndarray, XN: np.ndarray, data: list[np.ndarray]) -> np.ndarray:
        """G w of every stage (the rows [w; -w; C w; -C w])."""
        parts = []
        C, CN = data[12], data[15]
        for k in range(self.N):
            cw = C[:, k * self.nw:(k + 1) * self.nw] @ W[:, k]
            parts.append(np.concatenate([W[:, k], -W[:, k], cw, -cw]))
        cw = CN @ XN
        parts.append(np.concatenate([XN, -XN, cw, -cw]))
        return np.concatenate(parts)

    def _solution(self, W: np.ndarray, XN: np.ndarray, pi: np.ndarray, lam: np.ndarray,
                  it: int, success: bool, residual: float, warm: bool = False,
                  warm_solves: int = 0) -> RiccatiSolution:
        N, nx, nw, ng, ngN, ni = self.N, self.nx, self.nw, self.ng, self.ng_N, self.ni
        stages = lam[:N * ni].reshape(N, ni)
        last = lam[N * ni:]
        up = np.vstack([stages[:, :nw], np.concatenate([last[:nx], np.zeros(nw - nx)])])
        lo = np.vstack([stages[:, nw:2 * nw],
                        np.concatenate([last[nx:2 * nx], np.zeros(nw - nx)])])
        width = max(ng, ngN)
        rows_up, rows_lo = np.zeros((N + 1, width)), np.zeros((N + 1, width))
        rows_up[:N, :ng], rows_lo[:N, :ng] = stages[:, 2 * nw:2 * nw + ng], stages[:, 2 * nw + ng:]
        rows_up[N, :ngN], rows_lo[N, :ngN] = last[2 * nx:2 * nx + ngN], last[2 * nx + ngN:]
        X = np.vstack([W[:nx].T, XN])
        if not (np.all(np.isfinite(W)) and np.all(np.isfinite(XN)) and np.all(np.isfinite(pi))):
            success, residual = False, float("inf")     # e.g. a non-convex H: never "solved"
        return RiccatiSolution(X, W[nx:].T.copy(), pi.T.copy(), up, lo, rows_up, rows_lo,
                               it, success, residual, lam.copy(), warm, warm_solves)


IMPLEMENTATIONS = ("c", "casadi")
"""``RiccatiQP(implementation=...)``: hand-written C (``solvers.riccati_c``) or CasADi."""


def choose_implementation(implementation: str | None) -> str:
    """``implementation`` checked (``IMPLEMENTATIONS``); None: ``"c"`` when a C compiler is
    found, else ``"casadi"``."""
    if implementation is None:
        return "c" if c_available() else "casadi"
    if implementation not in IMPLEMENTATIONS:
        raise InvalidInputError(f"RiccatiQP implementation: expected one of "
                                f"{list(IMPLEMENTATIONS)} or None, got {implementation!r}")
    if implementation == "c" and not c_available():
        raise InvalidInputError("RiccatiQP implementation='c': no C compiler (gcc, cc, clang "
                                "or $CC) found; use implementation='casadi'")
    return implementation


def _step_length(t: np.ndarray, dt: np.ndarray, lam: np.ndarray, dl: np.ndarray,
                 fraction: float) -> float:
    """The largest step in (0, 1] keeping t and lam positive, times ``fraction``."""
    alpha = 1.0
    for v, dv in ((t, dt), (lam, dl)):
        neg = dv < 0
        if neg.any():
            alpha = min(alpha, fraction * float(np.min(-v[neg] / dv[neg])))
    return alpha


def _neighbourhood(t: np.ndarray, dt: np.ndarray, lam: np.ndarray, dl: np.ndarray,
                   mask: np.ndarray, alpha: float) -> float:
    """``alpha`` shortened (by 0.8, at most 30 times) until t λ >= GAMMA mean(t λ)."""
    if not mask.any():
        return alpha
    for _ in range(30):
        prod = ((t + alpha * dt) * (lam + alpha * dl))[mask]
        if prod.min() >= GAMMA * prod.mean():
            break
        alpha *= 0.8
    return alpha


def _array(value: np.ndarray | None, shape: tuple[int, ...], fill: float | None,
           name: str) -> np.ndarray:
    """``value`` as a float array of ``shape`` (``fill`` where None and allowed); NaN is
    refused, ±inf too except in the bounds (those filled with ±inf by default)."""
    if value is None:
        if fill is None:
            raise InvalidInputError(f"RiccatiQP.solve: {name} is required")
        return np.full(shape, fill)
    arr = float_array(value, f"RiccatiQP.solve: {name}", f"an array of shape {shape}")
    if arr.shape != shape:
        raise DimensionError(f"RiccatiQP.solve: {name}: expected shape {shape}, got {arr.shape}")
    bad = np.isnan(arr) if fill in (np.inf, -np.inf) else ~np.isfinite(arr)
    if bad.any():
        raise NonFiniteError(f"RiccatiQP.solve: {name}: expected "
                             f"{'non-NaN' if fill in (np.inf, -np.inf) else 'finite'} values, "
                             f"bad at flat indices {np.flatnonzero(bad)[:10].tolist()}")
    return arr
