"""Feasibility-driven differential dynamic programming (FDDP, Mastalli et al., "Crocoddyl: an
efficient and versatile framework for multi-contact optimal control", ICRA 2020) for

    min  Σ_{k<N} l(x_k, u_k, P_k) + m(x_N, P_N)   s.t.  x_{k+1} = F(x_k, u_k, P_k),  x_0 = x̂_0

with no other constraints, from any guess of the states and controls: the guess's defects
f_{k+1} = F(x_k, u_k) - x_{k+1} (and f_0 = x̂_0 - x_0) are kept in the linear-quadratic model
and closed by the rollouts.

One iteration:

1. derivatives at the iterate: F, ∂F/∂x, ∂F/∂u, l, ∇l, a Hessian model of l (the caller's:
   Gauss-Newton of the least-squares part in ``ocp.fddp``), m, ∇m, its Hessian model; no
   second derivatives of F (as FDDP);
2. the backward pass (``solvers.fddp_kernel``) with the regularisation ρ on Q_uu and V_xx;
   where a Q_uu is not positive definite ρ grows by ``REG_FACTOR`` (``failed`` above
   ``REG_MAX``);
3. the stopping test: every defect at most ``tol`` and either the largest reduced gradient
   |∂J/∂u_k| (the cost's gradient through the rollout) at most ``tol``, or, once it has not
   fallen for ``STALL`` iterations, the model's predicted decrease of a full step
   -(d1 + ½ d2) at most ``tol`` |J| (scipy's ``least_squares`` ``ftol`` test) with the
   reduced gradient at most √``tol`` and ρ at most ``FLAT_REG``. On an unstable
   system the reduced gradient has a rounding floor (a pendulum's swing-up: 3e-8 to 7e-8 for
   100 iterations at the optimum to 10 digits, after 1e4 at the first step); the second test
   then leaves the cost exact to about ``tol`` relative and the controls to about √``tol``;
4. the line search over α = 1, ½, ..., 2⁻⁹ (``ALPHAS``): the nonlinear rollout
   x̃_0 = x_0 + α f_0, ũ_k = u_k - α k_k - K_k (x̃_k - x_k),
   x̃_{k+1} = F(x̃_k, ũ_k) - (1 - α) f_{k+1} (the defects shrink to (1 - α) f), accepted when
   the cost decrease is at least ``ACCEPT`` times the model's, -(α d1 + ½α² d2) (the model pass),
   or, where the model predicts an increase (closing defects can cost), when the increase is
   at most ``ACCEPT_INCREASE`` times the model's (the published FDDP's test); a rollout with
   a non-finite value is refused;
5. ρ divided by ``REG_FACTOR`` after a step α > ½ (down to ``REG_MIN``), multiplied after a
   step α <= 1/100 or when no step was taken.

Status: ``"converged"`` (the test of 3), ``"max_iter"``, ``"failed"`` (ρ above ``REG_MAX``,
or non-finite derivatives at the iterate). The result is the last iterate (it only ever moves
to accepted steps).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from solvers import fddp_kernel
from solvers.buffers import BoundBuffers
from solvers.checks import boolean, integer, positive
from solvers.errors import DimensionError, InvalidInputError

ALPHAS = tuple(0.5 ** i for i in range(10))
"""Step fractions tried, largest first (Crocoddyl's FDDP's)."""
ACCEPT, ACCEPT_INCREASE = 0.1, 2.0
"""Line-search thresholds (the published FDDP's ``th_acceptstep`` / ``th_acceptnegstep``)."""
REG_MIN, REG_MAX, REG_FACTOR = 1e-9, 1e9, 10.0
"""The regularisation ρ's range and its change factor."""
STEP_GOOD, STEP_BAD = 0.5, 0.01
"""ρ falls after a step longer than STEP_GOOD, rises after one at most STEP_BAD."""
STALL = 5
"""Iterations without a smaller reduced gradient after which a negligible model decrease
stops the solve (step 3)."""
FLAT_REG = 1e-6
"""The second stopping test needs ρ at most this: a heavily regularised model predicts
small decreases anywhere (measured on a cost with |u|: ρ = 1e8 and a predicted decrease of
2e-7 at J = 11.10, where the optimum is 9.68)."""


@dataclass
class FDDPFunctions:
    """The problem, as CasADi Functions of dense arguments (SX or MX, compiled or not).

    Attributes:
        stage: (x (nx,), u (nu,), P (nP,)) -> (F (nx,), vec ∂F/∂x (nx nx,), vec ∂F/∂u
            (nx nu,), l (1,), ∇l (nz,), vec H (nz nz,)): one stage, z = (x, u), matrices
            column-major (``ca.vec``).
        terminal: (x (nx,), P (nP,)) -> (m (1,), ∇m (nx,), vec H_N (nx nx,)).
        step: (x (nx,), u (nu,), P (nP,)) -> (F (nx,), l (1,)): the values only (the
            rollouts).
    """

    stage: ca.Function
    terminal: ca.Function
    step: ca.Function


@dataclass
class FDDPResult:
    """The end of ``FDDP.solve``.

    Attributes:
        x: states (N+1, nx). u: controls (N, nu). cost: the objective at (x, u).
        status: "converged", "max_iter" or "failed". iterations: backward passes done.
        stationarity: the largest reduced gradient (step 3). gap: the largest defect.
        stats: counts and times (s) of the parts.
    """

    x: np.ndarray
    u: np.ndarray
    cost: float
    status: str
    iterations: int
    stationarity: float
    gap: float
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """True when converged."""
        return self.status == "converged"


def _rollout_function(step: ca.Function, N: int, nx: int, nu: int, nP: int) -> ca.Function:
    """(x̂_0 (nx,), D (nd, N)) -> (F(x̃_k, ũ_k) (nx, N), [x̃; ũ; l] (nx+nu+1, N)):
    the forward pass of step 4 as one ``mapaccum``; D's rows per stage: x_k, u_k, k_k, vec K_k
    (nu x nx), f_k, P_k, α."""
    xp = ca.SX.sym("x_prev", nx)
    d = ca.SX.sym("d", 2 * nx + 2 * nu + nu * nx + nP + 1)
    o = 0
    x, o = d[o:o + nx], o + nx
    u, o = d[o:o + nu], o + nu
    k, o = d[o:o + nu], o + nu
    K, o = ca.reshape(d[o:o + nu * nx], nu, nx), o + nu * nx
    f, o = d[o:o + nx], o + nx
    P, a = d[o:o + nP], d[o + nP]
    xt = xp + (a - 1) * f
    ut = u - a * k - ca.mtimes(K, xt - x)
    x_next, cost = step(xt, ut, P)
    one = ca.Function("fddp_rollout_step", [xp, d], [x_next, ca.vertcat(xt, ut, cost)])
    return one.mapaccum("fddp_rollout", N, [0], [0])


class FDDP:
    """FDDP (module docstring) for N stages of the ``functions``.

    Args:
        functions: the problem's Functions (``FDDPFunctions``).
        N: stages. tol: the stopping test's tolerance (step 3).
        max_iter: iterations at most. verbose: a line per iteration.
        compile: a callable [Function] -> [Function] given the mapped derivative and the
            rollout Functions (a JIT, e.g. ``solvers.jit.compile_function`` on each; it may
            return them as they are), or None. The terminal Functions are called as given.
        use_c: the C passes where a compiler is found (else numpy).
    """

    def __init__(self, functions: FDDPFunctions, N: int, *, tol: float = 1e-8,
                 max_iter: int = 200, verbose: bool = False, compile: Any = None,
                 use_c: bool = True) -> None:
        if not isinstance(functions, FDDPFunctions):
            raise InvalidInputError(f"functions: expected FDDPFunctions, got "
                                    f"{type(functions).__name__}")
        self.N = integer(N, "N", minimum=1)
        self.tol = positive(tol, "tol")
        self.max_iter = integer(max_iter, "max_iter", minimum=0)
        self.verbose = boolean(verbose, "verbose")
        self.use_c = boolean(use_c, "use_c")
        stage = functions.stage
        self.nx, self.nu, self.nP = (int(stage.nnz_in(i)) for i in range(3))
        nx, nu, nP, N = self.nx, self.nu, self.nP, self.N
        nz = nx + nu
        expected = [nx, nx * nx, nx * nu, 1, nz, nz * nz]
        got = [int(stage.nnz_out(i)) for i in range(stage.n_out())]
        if got != expected:
            raise DimensionError(f"FDDPFunctions.stage: expected outputs of {expected} "
                                 f"nonzeros (dense), got {got}")
        mapped = stage.map(N)
        rollout = _rollout_function(functions.step, N, nx, nu, nP)
        terminal = functions.terminal
        if compile is not None:
            mapped, rollout = compile([mapped, rollout])
        value = terminal
        if terminal.is_a("SXFunction"):       # the rollouts' terminal cost: its value only
            args = terminal.sx_in()
            value = ca.Function("fddp_terminal_value", args, [terminal(*args)[0]])
        # buffers: stage-major arrays whose rows are the mapped Functions' columns
        self.X, self.U = np.zeros((N + 1, nx)), np.zeros((N, nu))
        self.P = np.zeros((N + 1, nP))
        self.F, self.A, self.B = np.zeros((N, nx)), np.zeros((N, nx * nx)), np.zeros((N, nx * nu))
        self.l, self.g, self.H = np.zeros(N), np.zeros((N, nz)), np.zeros((N, nz * nz))
        self.m, self.gN, self.HN = np.zeros(1), np.zeros(nx), np.zeros(nx * nx)
        self._xs, self._us, self._ps = np.zeros(N * nx), np.zeros(N * nu), np.zeros(N * nP)
        self._derivs: BoundBuffers
        self._rollout: BoundBuffers
        self._x0 = np.zeros(nx)
        self.D = np.zeros((N, 2 * nx + 2 * nu + nu * nx + nP + 1))
        self._next, self._roll = np.zeros((N, nx)), np.zeros((N, nz + 1))
        self._end = self._next[N - 1]
        self.use_functions(mapped, rollout)
        self._xN, self._pN = np.zeros(nx), np.zeros(nP)
        self._terminal = BoundBuffers(terminal, [self._xN, self._pN], [self.m, self.gN,
                                                                         self.HN])
        self._trial_m = BoundBuffers(value, [np.zeros(nx), self._pN],
                                     [np.zeros(1)] + [np.zeros(int(value.nnz_out(i)))
                                                      for i in range(1, value.n_out())])
        self.gap = np.zeros((N + 1, nx))
        self.kff, self.K = np.zeros((N, nu)), np.zeros((N, nu * nx))
        self.Vx, self.Vxx = np.zeros((N + 1, nx)), np.zeros((N + 1, nx * nx))
        self.grad_u = np.zeros((N, nu))

    def use_functions(self, mapped: ca.Function, rollout: ca.Function) -> None:
        """Evaluate with these mapped derivative and rollout Functions from now on (e.g.
        their compiled copies, once built: the same inputs and outputs as the ones given
        to ``compile``)."""
        self._derivs = BoundBuffers(mapped, [self._xs, self._us, self._ps], [
            self.F.reshape(-1), self.A.reshape(-1), self.B.reshape(-1), self.l,
            self.g.reshape(-1), self.H.reshape(-1)])
        self._rollout = BoundBuffers(rollout, [self._x0, self.D.reshape(-1)],
                                     [self._next.reshape(-1), self._roll.reshape(-1)])

    # ------------------------------------------------------------------ evaluations
    def _evaluate(self, x0: np.ndarray) -> tuple[float, bool]:
        """Derivatives, defects and the cost at (X, U); (the cost, every derivative finite)."""
        N = self.N
        self._xs[:], self._us[:] = self.X[:N].reshape(-1), self.U.reshape(-1)
        self._ps[:] = self.P[:N].reshape(-1)
        self._derivs.evaluate()
        self._xN[:], self._pN[:] = self.X[N], self.P[N]
        self._terminal.evaluate()
        self.gap[0] = x0 - self.X[0]
        self.gap[1:] = self.F - self.X[1:]
        cost = float(self.l.sum() + self.m[0])
        finite = np.isfinite(cost) and all(np.isfinite(a).all() for a in (
            self.F, self.A, self.B, self.g, self.H, self.gN, self.HN))
        return cost, bool(finite)

    def _try(self, alpha: float) -> float:
        """The rollout of step fraction ``alpha`` into ``_roll`` / ``_end``; its cost."""
        self.D[:, -1] = alpha
        self._rollout.evaluate()
        xN = self._end + (alpha - 1.0) * self.gap[self.N]
        trial = self._trial_m
        trial.args[0][:] = xN
        trial.evaluate()
        return float(self._roll[:, -1].sum() + trial.results[0][0])

    # ------------------------------------------------------------------ solve
    def solve(self, x: np.ndarray, u: np.ndarray, x0: np.ndarray, P: np.ndarray) -> FDDPResult:
        """From the guess ``x`` (N+1, nx), ``u`` (N, nu) with the initial state ``x0`` (nx,)
        and the stage parameters ``P`` (N+1, nP)."""
        N, nx, nu = self.N, self.nx, self.nu
        for name, arr, shape in (("x", x, (N + 1, nx)), ("u", u, (N, nu)), ("x0", x0, (nx,)),
                                 ("P", P, (N + 1, self.nP))):
            if np.shape(arr) != shape:
                raise DimensionError(f"FDDP.solve: {name} expected shape {shape}, got "
                                     f"{np.shape(arr)}")
        t_start = time.perf_counter()
        self.X[:], self.U[:], self.P[:] = x, u, P
        x0 = np.asarray(x0, dtype=float)
        self._x0[:] = x0
        times = dict.fromkeys(("derivatives", "backward", "model", "rollout"), 0.0)
        counts = {"rollouts": 0, "regularizations": 0}
        reg, (cost, finite) = REG_MIN, self._evaluate(x0)
        best_grad, best_at = float("inf"), 0
        status, it, stat = "failed", 0, float("inf")
        while finite:
            t = time.perf_counter()
            reg_used = self._backward(reg, counts)
            times["backward"] += time.perf_counter() - t
            if reg_used is None:
                break
            reg = reg_used
            t = time.perf_counter()
            d1, d2 = fddp_kernel.model(self.A, self.B, self.H, self.g, self.HN, self.gN,
                                       self.gap, self.kff, self.K, self.grad_u, self.use_c)
            times["model"] += time.perf_counter() - t
            stat = float(np.abs(self.grad_u).max(initial=0.0))
            decrease = -(d1 + 0.5 * d2)
            gap = float(np.abs(self.gap).max())
            if self.verbose:
                print(f"fddp {it:3d}: cost {cost:.10g} grad {stat:.2e} gap {gap:.2e} "
                      f"reg {reg:.1e} model decrease {decrease:.2e}")
            if gap <= self.tol and stat < best_grad:
                best_grad, best_at = stat, it
            flat = (decrease <= self.tol * abs(cost) and it - best_at >= STALL
                    and stat <= np.sqrt(self.tol) and reg <= FLAT_REG)
            if gap <= self.tol and (stat <= self.tol or flat):
                status = "converged"
                break
            if it == self.max_iter:
                status = "max_iter"
                break
            t = time.perf_counter()
            alpha, cost = self._line_search(cost, d1, d2, counts)
            times["rollout"] += time.perf_counter() - t
            it += 1
            if alpha is None or alpha <= STEP_BAD:
                reg = min(reg * REG_FACTOR, REG_MAX * REG_FACTOR)
                if reg > REG_MAX:
                    break
            elif alpha > STEP_GOOD:
                reg = max(reg / REG_FACTOR, REG_MIN)
            if alpha is not None:
                t = time.perf_counter()
                self.X[:N], self.U[:] = self._roll[:, :nx], self._roll[:, nx:nx + nu]
                self.X[N] = self._end + (alpha - 1.0) * self.gap[N]
                cost, finite = self._evaluate(x0)
                times["derivatives"] += time.perf_counter() - t
        gap = float(np.abs(self.gap).max())
        stats = {"t_wall": time.perf_counter() - t_start, "regularization": reg,
                 **{f"t_{k}": v for k, v in times.items()}, **counts}
        return FDDPResult(self.X.copy(), self.U.copy(), cost, status, it, stat, gap, stats)

    def _backward(self, reg: float, counts: dict[str, int]) -> float | None:
        """The backward pass, ρ raised until every Q_uu is positive definite: the ρ used, or
        None above ``REG_MAX``."""
        while True:
            if fddp_kernel.backward(self.A, self.B, self.H, self.g, self.HN, self.gN,
                                    self.gap, reg, self.kff, self.K, self.Vx, self.Vxx,
                                    self.use_c) == 0:
                return reg
            counts["regularizations"] += 1
            reg *= REG_FACTOR
            if reg > REG_MAX:
                return None

    def _line_search(self, cost: float, d1: float, d2: float,
                     counts: dict[str, int]) -> tuple[float | None, float]:
        """Step 4: (the step fraction taken or None, the cost after it)."""
        D, o, N = self.D, 0, self.N
        for block in (self.X[:N], self.U, self.kff, self.K, self.gap[:N], self.P[:N]):
            D[:, o:o + block.shape[1]] = block
            o += block.shape[1]
        for alpha in ALPHAS:
            counts["rollouts"] += 1
            trial = self._try(alpha)
            if not (np.isfinite(trial) and np.isfinite(self._roll).all()):
                continue
            decrease = cost - trial
            expected = -(alpha * d1 + 0.5 * alpha * alpha * d2)
            if expected >= 0.0:
                ok = decrease > ACCEPT * expected or abs(d1) < 1e-12
            else:
                ok = decrease > ACCEPT_INCREASE * expected
            if ok:
                return alpha, trial
        return None, cost
