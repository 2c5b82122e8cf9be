"""Hierarchical (lexicographic) least squares and QPs with strict priorities.

A stack is an ordered list of :class:`Level` objects; level 1 has the highest priority. Each level
holds equality tasks ``A x = b`` and inequality tasks ``l <= C x <= u`` with optional per-row
weights. :class:`HQP` solves level k as

    min_{x, v}  1/2 ||W_A (A x - b)||² + 1/2 ||W_C v||² + 1/2 λ² ||x - x_{k-1}||²
    s.t.        l <= C x - v <= u,       (the slack v measures the violation)
                every level j < k keeps its optimum (frozen),

where x_{k-1} is the solution of the levels above. The optimum of a higher level is frozen
exactly: its equality rows by restricting x to x_{k-1} + Z z with Z an orthonormal basis of the
null space of all higher equality rows (SVD with a rank cut-off), its inequality rows by bounds
that allow at most the violation that level reached (the optimal slack is unique). So no lower
level can raise the residual of a higher one. A level that cannot be met is solved in the
least-squares sense and reported (``HQPResult.satisfied``). Levels without active inequalities
are solved by a damped least-squares SVD; the others go to a dense QP solver (default DAQP
through ``casadi.conic``, built once per problem size and reused; qpOASES as fallback). DAQP
was the fastest robust choice on the Panda's IK levels (``benchmarks/ik.py`` compares every
solver of ``solvers.qp``).

Also here: the two closed-form methods of the Hutter 2018 ( multi-task
inverse differential kinematics): :func:`nullspace_projection` (prioritised, equality-only) and
:func:`weighted_pseudo_inverse` (stacked, weighted, equal priority), and :func:`damped_pinv`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from solvers.checks import merge_options, vector
from solvers.errors import DimensionError, InvalidInputError, NonFiniteError, SolverError
from solvers.qp import QP_SOLVERS, QPSolver

__all__ = ["HQP", "HQPResult", "Level", "damped_pinv", "nullspace_projection", "solve_hqp",
           "weighted_pseudo_inverse"]


def _arr2(value: Any, cols: int | None, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name}: expected a 2-D array of numbers") from exc
    if arr.ndim == 1:
        arr = arr.reshape(1, -1)
    if arr.ndim != 2 or (cols is not None and arr.shape[1] != cols):
        want = f"(rows, {cols})" if cols is not None else "(rows, n)"
        raise DimensionError(f"{name}: expected shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{name}: expected finite values")
    return arr


@dataclass(frozen=True)
class Level:
    """One priority level: equalities ``A x = b`` and inequalities ``l <= C x <= u``.

    Args:
        A: (me, n) equality rows, or None. b: (me,) targets.
        C: (mi, n) inequality rows, or None. l, u: (mi,) bounds (±inf allowed).
        weight: (me,) or scalar positive weights of the equality rows (W_A = diag(weight)).
        c_weight: (mi,) or scalar positive weights of the inequality slacks.
        name: a label used in results.

    Simple bounds ``lb <= x <= ub`` are written with C = identity.
    """

    A: np.ndarray | None = None
    b: np.ndarray | None = None
    C: np.ndarray | None = None
    l: np.ndarray | None = None
    u: np.ndarray | None = None
    weight: Any = None
    c_weight: Any = None
    name: str = ""

    def __post_init__(self) -> None:
        A, C = self.A, self.C
        if A is None and C is None:
            raise InvalidInputError(f"Level {self.name!r}: expected A or C, got neither")
        n = None
        if A is not None:
            A = _arr2(A, None, f"Level {self.name!r} A")
            n = A.shape[1]
            object.__setattr__(self, "A", A)
            object.__setattr__(self, "b", vector(self.b, A.shape[0], f"Level {self.name!r} b",
                                                0.0, allow_inf=False))
            w = vector(self.weight, A.shape[0], f"Level {self.name!r} weight", 1.0, allow_inf=False)
            if np.any(w <= 0):
                raise InvalidInputError(f"Level {self.name!r} weight: expected > 0, got {w}")
            object.__setattr__(self, "weight", w)
        if C is not None:
            C = _arr2(C, n, f"Level {self.name!r} C")
            mi = C.shape[0]
            object.__setattr__(self, "C", C)
            lo = vector(self.l, mi, f"Level {self.name!r} l", -np.inf, allow_inf=True)
            hi = vector(self.u, mi, f"Level {self.name!r} u", np.inf, allow_inf=True)
            if np.any(lo > hi):
                raise InvalidInputError(f"Level {self.name!r}: expected l <= u, got l={lo}, "
                                        f"u={hi}")
            object.__setattr__(self, "l", lo)
            object.__setattr__(self, "u", hi)
            cw = vector(self.c_weight, mi, f"Level {self.name!r} c_weight", 1.0, allow_inf=False)
            if np.any(cw <= 0):
                raise InvalidInputError(f"Level {self.name!r} c_weight: expected > 0, got {cw}")
            object.__setattr__(self, "c_weight", cw)

    @classmethod
    def trusted(cls, A: np.ndarray | None, b: np.ndarray | None, weight: np.ndarray | None,
                C: np.ndarray | None, l: np.ndarray | None, u: np.ndarray | None,
                c_weight: np.ndarray | None, name: str = "") -> Level:
        """A level from arrays that are already valid (float, matching shapes, weights given
        for every present part), without any checks: for inner loops that build levels."""
        lev = object.__new__(cls)
        for key, val in (("A", A), ("b", b), ("C", C), ("l", l), ("u", u), ("weight", weight),
                         ("c_weight", c_weight), ("name", name)):
            object.__setattr__(lev, key, val)
        return lev

    @property
    def n(self) -> int:
        """Number of variables."""
        return int((self.A if self.A is not None else self.C).shape[1])

    @classmethod
    def equality(cls, A: Any, b: Any, weight: Any = None, name: str = "") -> Level:
        """A level with equalities only."""
        return cls(A=A, b=b, weight=weight, name=name)

    @classmethod
    def inequality(cls, C: Any, l: Any = None, u: Any = None, weight: Any = None,
                   name: str = "") -> Level:
        """A level with inequalities only."""
        return cls(C=C, l=l, u=u, c_weight=weight, name=name)

    @classmethod
    def bounds(cls, lb: Any, ub: Any, weight: Any = None, name: str = "") -> Level:
        """A level ``lb <= x <= ub`` (C = identity)."""
        lb = np.asarray(lb, dtype=float).reshape(-1)
        return cls(C=np.eye(lb.size), l=lb, u=ub, c_weight=weight, name=name)

    def equality_residual(self, x: np.ndarray) -> np.ndarray:
        """A x - b, (me,) (empty without equalities)."""
        if self.A is None:
            return np.zeros(0)
        return self.A @ x - self.b

    def violation(self, x: np.ndarray) -> np.ndarray:
        """C x - clip(C x, l, u), (mi,): positive above u, negative below l."""
        if self.C is None:
            return np.zeros(0)
        cx = self.C @ x
        return cx - np.clip(cx, self.l, self.u)

    def residual(self, x: np.ndarray) -> float:
        """Weighted residual of the level at x: sqrt(||W_A(Ax-b)||² + ||W_C viol||²)."""
        r = 0.0
        if self.A is not None:
            r += float(np.sum((self.weight * self.equality_residual(x)) ** 2))
        if self.C is not None:
            r += float(np.sum((self.c_weight * self.violation(x)) ** 2))
        return float(np.sqrt(r))


def _within(rows: np.ndarray, lower: Any, upper: Any, x: np.ndarray,
            tiny: float) -> bool:
    """lower - tiny <= rows x <= upper + tiny for every row (True when there are none)."""
    if not rows.shape[0]:
        return True
    val = rows @ x
    return bool((val >= lower - tiny).all() and (val <= upper + tiny).all())


def _residuals(levels: Sequence[Level], x: np.ndarray
               ) -> tuple[list[np.ndarray], list[np.ndarray], list[float]]:
    """Per level: equality residuals A x - b, inequality violations, weighted residual norm."""
    eq, viol, res = [], [], []
    for lev in levels:
        e = lev.A @ x - lev.b if lev.A is not None else np.zeros(0)
        if lev.C is not None:
            cx = lev.C @ x
            v = cx - np.clip(cx, lev.l, lev.u)
        else:
            v = np.zeros(0)
        s2 = 0.0
        if e.size:
            we = lev.weight * e
            s2 += float(we @ we)
        if v.size:
            wv = lev.c_weight * v
            s2 += float(wv @ wv)
        eq.append(e)
        viol.append(v)
        res.append(float(np.sqrt(s2)))
    return eq, viol, res


@dataclass(frozen=True)
class HQPResult:
    """Solution of a hierarchical problem.

    Attributes:
        x: (n,) solution.
        residuals: weighted residual of every level at x (see :meth:`Level.residual`).
        eq_residuals: A x - b per level. violations: inequality violation per level.
        satisfied: per level, whether its residual is below the tolerance (False: the level
            was infeasible given the levels above and was solved in least squares).
        ranks: dimension of the free space left after each level.
        stats: per level, how it was solved ("lstsq", "qp", "fixed") and the QP statistics.
        solve_time: wall time of the whole solve, s.
    """

    x: np.ndarray
    residuals: list[float]
    eq_residuals: list[np.ndarray]
    violations: list[np.ndarray]
    satisfied: list[bool]
    ranks: list[int]
    stats: list[dict[str, Any]] = field(default_factory=list)
    solve_time: float = 0.0


def _damped_solve(M: np.ndarray, r: np.ndarray, damping: float, rank_tol: float
                  ) -> tuple[np.ndarray, int, np.ndarray]:
    """min ||M z - r||² + damping² ||z||² by SVD; also the numerical rank and Vt (full)."""
    U, s, Vt = np.linalg.svd(M, full_matrices=True)
    k = s.size
    tol = rank_tol * max(1.0, float(s[0]) if k else 0.0)
    keep = s > tol
    inv = np.zeros(k)
    inv[keep] = s[keep] / (s[keep] ** 2 + damping ** 2)
    z = Vt[:k].T @ (inv * (U[:, :k].T @ r))
    return z, int(np.sum(keep)), Vt


# The level QPs are only positive semi-definite when damping is 0 (directions a level does not
# see): DAQP then needs its proximal-point iterations, qpOASES its semi-definite mode.
_HQP_QP_DEFAULTS: dict[str, dict[str, Any]] = {
    "daqp": {"daqp": {"eps_prox": 1e-3, "eta_prox": 1e-12}},
    "qpoases": {"hessian_type": "semidef"},
}


class HQP:
    """Lexicographic QP solver with strict priorities (see the module docstring).

    Args:
        n: number of variables.
        damping: Tikhonov damping λ >= 0 of every level (step regularisation, keeps the
            solution bounded at singular configurations).
        solver: QP solver for levels with inequalities (one of ``solvers.qp.QP_SOLVERS``).
        rank_tol: singular values of a level's (weighted) equality rows at or below
            ``rank_tol * max(1, σ_max)`` count as zero: those directions stay free for lower
            levels (they change the level's residual by at most rank_tol per unit step).
        feas_tol: a level whose residual is at most this is reported satisfied.
        qp_options: options for the QP solvers.
        regularization: the smallest λ² added to the QP Hessians (0 by default: the QP
            solvers are set up for semi-definite Hessians, DAQP with proximal iterations).
        fallback: QP solver tried when ``solver`` fails on a level (None: raise at once).
    """

    def __init__(self, n: int, *, damping: float = 0.0, solver: str = "daqp",
                 rank_tol: float = 1e-10, feas_tol: float = 1e-9,
                 qp_options: dict[str, Any] | None = None,
                 regularization: float = 0.0, fallback: str | None = "qpoases") -> None:
        if not (isinstance(n, (int, np.integer)) and n >= 1):
            raise InvalidInputError(f"n: expected a positive integer, got {n!r}")
        if solver not in QP_SOLVERS:
            raise InvalidInputError(f"solver: expected one of {QP_SOLVERS}, got {solver!r}")
        if not (np.isfinite(damping) and damping >= 0):
            raise InvalidInputError(f"damping: expected a finite number >= 0, got {damping!r}")
        self.n = int(n)
        self.damping = float(damping)
        self.solver = solver
        self.rank_tol = float(rank_tol)
        self.feas_tol = float(feas_tol)
        self.qp_options = qp_options
        self.regularization = float(regularization)
        if fallback is not None and fallback not in QP_SOLVERS:
            raise InvalidInputError(f"fallback: expected one of {QP_SOLVERS} or None, got "
                                    f"{fallback!r}")
        self.fallback = fallback
        self._qps: dict[tuple[int, int, str], QPSolver] = {}
        self._eyes: dict[int, np.ndarray] = {}

    def _eye(self, k: int) -> np.ndarray:
        e = self._eyes.get(k)
        if e is None:
            e = np.eye(k)
            e.flags.writeable = False
            self._eyes[k] = e
        return e

    def _qp(self, nv: int, nc: int, solver: str | None = None) -> QPSolver:
        solver = solver or self.solver
        key = (nv, nc, solver)
        qp = self._qps.get(key)
        if qp is None:
            extra = self.qp_options if solver == self.solver else None
            opts = merge_options(_HQP_QP_DEFAULTS.get(solver, {}), extra)
            qp = QPSolver(nv, nc, solver, options=opts, warm_start=False,
                          raise_on_failure=False)
            self._qps[key] = qp
        return qp

    def _check_levels(self, levels: Sequence[Level]) -> None:
        if len(levels) == 0:
            raise InvalidInputError("levels: expected at least one level, got none")
        for k, lev in enumerate(levels):
            if not isinstance(lev, Level):
                raise InvalidInputError(f"levels[{k}]: expected a Level, got {type(lev)}")
            if lev.n != self.n:
                raise DimensionError(f"levels[{k}] ({lev.name!r}): expected {self.n} columns, "
                                     f"got {lev.n}")

    def solve(self, levels: Sequence[Level], x0: Any = None,
              damping: float | None = None) -> HQPResult:
        """Solve the stack; level 0 of ``levels`` has the highest priority.

        Args:
            levels: the levels, each over the same n variables.
            x0: (n,) the point the damping pulls towards (default 0): the solution is the
                one closest to x0 among the lexicographic optima when damping is small.
            damping: this solve's damping λ instead of the solver's (e.g. adaptive
                Levenberg-Marquardt damping).

        Returns:
            :class:`HQPResult`. Raises :class:`SolverError` when a level's QP fails.
        """
        t_start = time.perf_counter()
        n = self.n
        self._check_levels(levels)
        x = np.zeros(n) if x0 is None else vector(x0, n, "x0", 0.0, allow_inf=False)
        lam = self.damping if damping is None else float(damping)
        if not (np.isfinite(lam) and lam >= 0):
            raise InvalidInputError(f"damping: expected a finite number >= 0, got {damping!r}")
        Z: np.ndarray | None = None  # None: identity (nothing frozen yet)
        r = n
        F = np.zeros((0, n))  # frozen inequality rows and their absolute bounds
        Fl = np.zeros(0)
        Fu = np.zeros(0)
        stats: list[dict[str, Any]] = []
        ranks: list[int] = []
        tiny = 1e-12
        for k, lev in enumerate(levels):
            info: dict[str, Any] = {"level": k, "name": lev.name, "free_dim": r}
            A, C = lev.A, lev.C
            rank = 0
            Vt = None
            if r == 0:
                info["method"] = "fixed"
            else:
                if A is not None:
                    WA = lev.weight[:, None] * A
                    Ab = WA if Z is None else WA @ Z
                    bb = lev.weight * (lev.b - A @ x)
                    z, rank, Vt = _damped_solve(Ab, bb, lam, self.rank_tol)
                    dx = z if Z is None else Z @ z
                else:
                    Ab = np.zeros((0, r))
                    bb = np.zeros(0)
                    z = np.zeros(r)
                    dx = None
                # is the unconstrained step feasible for the frozen and this level's rows?
                xt = x if dx is None else x + dx
                if _within(F, Fl, Fu, xt, tiny) and (C is None
                                                     or _within(C, lev.l, lev.u, xt, tiny)):
                    info["method"] = "lstsq"
                    x = xt
                else:
                    FC = F if Z is None else F @ Z
                    fx = F @ x
                    if C is not None:
                        CC = C if Z is None else C @ Z
                        cx0 = C @ x
                        cl, cu = lev.l - cx0, lev.u - cx0
                    else:
                        CC = np.zeros((0, r))
                        cl = cu = np.zeros(0)
                    z = self._level_qp(Ab, bb, CC, cl, cu, FC, Fl - fx, Fu - fx, lev, lam, info)
                    x = x + (z if Z is None else Z @ z)
                # freeze this level's equalities: restrict to the null space of its rows
                if rank > 0 and Vt is not None:
                    N = Vt[rank:].T
                    Z = N if Z is None else Z @ N
                    r = Z.shape[1]
            if C is not None:
                # freeze its inequalities at the violation reached (none where satisfied)
                cxn = C @ x
                F = np.vstack([F, C])
                Fl = np.concatenate([Fl, np.minimum(lev.l, cxn) - tiny])
                Fu = np.concatenate([Fu, np.maximum(lev.u, cxn) + tiny])
            ranks.append(r)
            stats.append(info)
        eq, viol, res = _residuals(levels, x)
        sat = [rv <= self.feas_tol for rv in res]
        return HQPResult(x=x, residuals=res, eq_residuals=eq, violations=viol, satisfied=sat,
                         ranks=ranks, stats=stats, solve_time=time.perf_counter() - t_start)

    def _level_qp(self, Ab: np.ndarray, bb: np.ndarray, CC: np.ndarray, cl: np.ndarray,
                  cu: np.ndarray, FC: np.ndarray, fl: np.ndarray, fu: np.ndarray, lev: Level,
                  lam: float, info: dict[str, Any]) -> np.ndarray:
        """The QP of one level in (z, v): v are the slacks of the level's inequalities."""
        r = Ab.shape[1]
        mi = CC.shape[0]
        nf = FC.shape[0]
        nv = r + mi
        # frozen rows that are the identity (simple bounds, e.g. joint limits seen before any
        # equality was frozen) go to the solver as variable bounds
        as_bounds = nf == r and nf > 0 and np.array_equal(FC, self._eye(r))
        nc = mi if as_bounds else mi + nf
        H = np.zeros((nv, nv))
        H[:r, :r] = Ab.T @ Ab
        d = max(lam * lam, self.regularization)
        if d:
            H[:r, :r] += d * self._eye(r)
        g = np.zeros(nv)
        g[:r] = -(Ab.T @ bb)
        if mi:
            H[r:, r:] = np.diag(lev.c_weight ** 2)
        A = np.zeros((nc, nv))
        A[:mi, :r] = CC
        if mi:
            A[:mi, r:] = -self._eye(mi)
        lbx, ubx = np.full(nv, -np.inf), np.full(nv, np.inf)
        if as_bounds:
            lo, hi = cl, cu
            lbx[:r], ubx[:r] = fl, fu
        else:
            A[mi:, :r] = FC
            lo = np.concatenate([cl, fl])
            hi = np.concatenate([cu, fu])
        qp = self._qp(nv, nc)
        res = qp.solve_dense(H, g, A, lo, hi, lbx, ubx)
        if not res.success and self.fallback and self.fallback != self.solver:
            first = res.status
            qp = self._qp(nv, nc, self.fallback)
            res = qp.solve_dense(H, g, A, lo, hi, lbx, ubx)
            info["fallback_from"] = (self.solver, first)
        info.update(method="qp", solver=qp.solver, qp_status=res.status,
                    qp_iterations=res.iterations, qp_time=res.solve_time)
        if not res.success:
            raise SolverError(f"HQP level {info['level']} ({lev.name!r}): the QP failed",
                              status=res.status, stats=res.stats,
                              hint="the frozen constraints of the higher levels may be "
                                   "numerically inconsistent; try a larger rank_tol")
        return res.x[:r]


def solve_hqp(levels: Sequence[Level], *, damping: float = 0.0, solver: str = "daqp",
              rank_tol: float = 1e-10, feas_tol: float = 1e-9, x0: Any = None) -> HQPResult:
    """Solve a stack once (see :class:`HQP`); build an :class:`HQP` to reuse its QP solvers."""
    _check_sequence(levels, "levels", "Level objects")
    if not all(isinstance(level, Level) for level in levels):
        raise InvalidInputError(f"levels: expected Level objects, got "
                                f"{[type(level).__name__ for level in levels]}")
    if len(levels) == 0:
        raise InvalidInputError("levels: expected at least one level, got none")
    return HQP(levels[0].n, damping=damping, solver=solver, rank_tol=rank_tol,
               feas_tol=feas_tol).solve(levels, x0=x0)


# ---------------------------------------------------------------------- closed-form methods
def damped_pinv(J: Any, damping: float = 0.0, rcond: float = 1e-12) -> np.ndarray:
    """Damped pseudo-inverse Jᵀ(JJᵀ + λ²I)⁻¹ (the Moore-Penrose inverse for λ = 0), (n, m).

    Computed by SVD: singular values σ map to σ/(σ² + λ²); those at or below
    ``rcond * σ_max`` map to 0. It minimises ||w - J q̇||² + λ²||q̇||².
    """
    J = _arr2(J, None, "J")
    if not (np.isfinite(damping) and damping >= 0):
        raise InvalidInputError(f"damping: expected a finite number >= 0, got {damping!r}")
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    smax = s[0] if s.size else 0.0
    keep = s > rcond * smax
    inv = np.zeros_like(s)
    inv[keep] = s[keep] / (s[keep] ** 2 + damping ** 2)
    return (Vt.T * inv) @ U.T


def weighted_pseudo_inverse(tasks: Sequence[tuple[Any, Any]], weights: Sequence[Any] | None = None,
                            *, damping: float = 0.0, rcond: float = 1e-12) -> np.ndarray:
    """Equal-priority multi-task solution q̇ = (J̄ᵀWJ̄)⁺J̄ᵀW w̄ of the stacked tasks, (n,).

    Args:
        tasks: pairs (J_i (m_i, n), w_i (m_i,)).
        weights: per task a scalar or (m_i,) weights (W = diag of them; default 1).
        damping: λ: minimises ||W^½(w̄ - J̄q̇)||² + λ²||q̇||².
    """
    _check_tasks(tasks)
    if len(tasks) == 0:
        raise InvalidInputError("tasks: expected at least one (J, w) pair")
    Js, ws, Ws = [], [], []
    n = None
    for i, (J, w) in enumerate(tasks):
        J = _arr2(J, n, f"tasks[{i}] J")
        n = J.shape[1]
        Js.append(J)
        ws.append(vector(w, J.shape[0], f"tasks[{i}] w", 0.0, allow_inf=False))
        wt = 1.0 if weights is None else weights[i]
        wt = vector(wt, J.shape[0], f"weights[{i}]", 1.0, allow_inf=False)
        if np.any(wt < 0):
            raise InvalidInputError(f"weights[{i}]: expected >= 0, got {wt}")
        Ws.append(np.sqrt(wt))
    Jb = np.vstack(Js)
    wb = np.concatenate(ws)
    sw = np.concatenate(Ws)
    return damped_pinv(sw[:, None] * Jb, damping, rcond) @ (sw * wb)


def nullspace_projection(tasks: Sequence[tuple[Any, Any]], *, damping: float = 0.0,
                         rcond: float = 1e-10) -> np.ndarray:
    """Prioritised multi-task solution by null-space projection (Hutter 2018), (n,).

    q̇ = Σ_i N̄_i q̇_i with q̇_i = (J_i N̄_i)⁺ (w_i - J_i Σ_{k<i} N̄_k q̇_k), N̄_1 = I and N̄_{i+1}
    the projector onto the null space of [J_1; ...; J_i]. The pseudo-inverses are damped
    (λ = ``damping``) and truncated: singular values of J_i N̄_i at or below
    ``rcond * max(1, σ_max)`` count as zero, both in the pseudo-inverse and when the
    null-space projector is updated, so a direction a task cannot use stays free for the tasks
    below it, and the gain of a direction that becomes singular goes to 0 continuously when
    damping > 0 (σ/(σ² + λ²)).

    Args:
        tasks: pairs (J_i (m_i, n), w_i (m_i,)), highest priority first.
    """
    _check_tasks(tasks)
    if len(tasks) == 0:
        raise InvalidInputError("tasks: expected at least one (J, w) pair")
    n = _arr2(tasks[0][0], None, "tasks[0] J").shape[1]
    q = np.zeros(n)
    N = np.eye(n)
    for i, (J, w) in enumerate(tasks):
        J = _arr2(J, n, f"tasks[{i}] J")
        w = vector(w, J.shape[0], f"tasks[{i}] w", 0.0, allow_inf=False)
        M = J @ N
        U, s, Vt = np.linalg.svd(M, full_matrices=False)
        tol = rcond * max(1.0, s[0] if s.size else 0.0)
        keep = s > tol
        inv = np.zeros_like(s)
        inv[keep] = s[keep] / (s[keep] ** 2 + damping ** 2)
        Mp = (Vt.T * inv) @ U.T
        q = q + N @ (Mp @ (w - J @ q))
        Vk = Vt[keep]
        N = N - Vk.T @ Vk
        N = 0.5 * (N + N.T)
    return q


def _check_sequence(value: Any, name: str, what: str) -> None:
    """A toolbox error unless ``value`` is a list or tuple (of ``what``)."""
    if not isinstance(value, (list, tuple)):
        raise InvalidInputError(f"{name}: expected a list of {what}, got "
                                f"{type(value).__name__}")


def _check_tasks(tasks: Any) -> None:
    """``tasks``: a list of (J, w) pairs, or a toolbox error naming the first bad entry."""
    _check_sequence(tasks, "tasks", "(J, w) pairs")
    for i, task in enumerate(tasks):
        if not isinstance(task, (list, tuple)) or len(task) != 2:
            raise InvalidInputError(f"tasks[{i}]: expected a pair (J, w), got {task!r}")
