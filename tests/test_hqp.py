"""solvers.hqp against independent lexicographic solutions (scipy null spaces, numpy lstsq,
scipy BVLS), analytic cases, and the strict-priority property on random stacks."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import lsq_linear

from solvers.errors import DimensionError, InvalidInputError
from solvers.hqp import (
    HQP,
    Level,
    damped_pinv,
    nullspace_projection,
    solve_hqp,
    weighted_pseudo_inverse,
)


def _reference_equality_stack(tasks):
    """Lexicographic min-norm solution: level by level lstsq in the null space of the levels
    above (scipy.linalg.null_space, numpy.linalg.lstsq)."""
    n = tasks[0][0].shape[1]
    x = np.zeros(n)
    Z = np.eye(n)
    for A, b in tasks:
        if Z.shape[1] == 0:
            break
        M = A @ Z
        z = np.linalg.lstsq(M, b - A @ x, rcond=1e-10)[0]
        x = x + Z @ z
        N = sla.null_space(M, rcond=1e-10)
        Z = Z @ N
    return x


def _random_tasks(rng, n, sizes):
    return [(rng.standard_normal((m, n)), rng.standard_normal(m)) for m in sizes]


@pytest.mark.parametrize("seed", range(5))
def test_equality_stack_matches_nullspace_lstsq_reference(seed):
    rng = np.random.default_rng(seed)
    tasks = _random_tasks(rng, 7, [3, 2, 4])
    ref = _reference_equality_stack(tasks)
    res = solve_hqp([Level.equality(A, b) for A, b in tasks])
    np.testing.assert_allclose(res.x, ref, atol=1e-10)
    # the two closed-form methods of Hutter 2018 give the same answer
    np.testing.assert_allclose(nullspace_projection(tasks), ref, atol=1e-10)
    assert res.satisfied == [True, True, False]
    assert res.ranks == [4, 2, 0]


def test_two_task_closed_form_of_the_seed():
    # q = J1+ w1 + N1 (J2 N1)+ (w2 - J2 J1+ w1), N1 = I - J1+ J1
    rng = np.random.default_rng(11)
    J1, J2 = rng.standard_normal((2, 5)), rng.standard_normal((4, 5))
    w1, w2 = rng.standard_normal(2), rng.standard_normal(4)
    P1 = np.linalg.pinv(J1)
    N1 = np.eye(5) - P1 @ J1
    q = P1 @ w1 + N1 @ np.linalg.pinv(J2 @ N1) @ (w2 - J2 @ P1 @ w1)
    np.testing.assert_allclose(nullspace_projection([(J1, w1), (J2, w2)]), q, atol=1e-12)
    res = solve_hqp([Level.equality(J1, w1), Level.equality(J2, w2)])
    np.testing.assert_allclose(res.x, q, atol=1e-10)


@pytest.mark.parametrize("solver", ["daqp", "qpoases", "osqp"])
def test_bounded_level_matches_scipy_bvls(solver):
    # level 1: bounds (hard, feasible); level 2: A x = b in least squares -> BVLS problem
    rng = np.random.default_rng(3)
    A, b = rng.standard_normal((10, 6)), 3 * rng.standard_normal(10)
    lb, ub = -0.5 * np.ones(6), np.array([0.5, 1.0, 0.1, 2.0, 0.3, 0.4])
    ref = lsq_linear(A, b, bounds=(lb, ub), method="bvls", tol=1e-14)
    res = solve_hqp([Level.bounds(lb, ub), Level.equality(A, b)], solver=solver)
    tol = 1e-6 if solver == "osqp" else 1e-9
    np.testing.assert_allclose(res.x, ref.x, atol=tol)
    assert res.residuals[0] <= 1e-9
    assert res.residuals[1] == pytest.approx(np.linalg.norm(A @ ref.x - b), abs=tol)


def test_underdetermined_bounded_level_residual_matches_bvls():
    # rank-deficient level: x is not unique but the optimal residual is
    rng = np.random.default_rng(4)
    A, b = rng.standard_normal((3, 7)), 4 * rng.standard_normal(3)
    lb, ub = -0.3 * np.ones(7), 0.3 * np.ones(7)
    ref = lsq_linear(A, b, bounds=(lb, ub), method="bvls", tol=1e-14)
    res = solve_hqp([Level.bounds(lb, ub), Level.equality(A, b)])
    assert res.residuals[1] == pytest.approx(np.linalg.norm(A @ ref.x - b), abs=1e-8)
    assert np.all(res.x >= lb - 1e-9) and np.all(res.x <= ub + 1e-9)


def test_soft_inequalities_match_scipy_reformulation():
    # one level min ||Ax-b||^2 + ||dist(Cx, [l,u])||^2  ==  min over (x, s), l<=s<=u, of
    # ||Ax-b||^2 + ||Cx-s||^2: a bounded least-squares problem scipy solves exactly
    rng = np.random.default_rng(6)
    n, me, mi = 4, 3, 5
    A, b = rng.standard_normal((me, n)), rng.standard_normal(me)
    C = rng.standard_normal((mi, n))
    l, u = -0.2 * np.ones(mi), 0.1 * np.ones(mi)
    l[0], u[0] = 2.0, 3.0  # conflicts with the equality part
    M = np.block([[A, np.zeros((me, mi))], [C, -np.eye(mi)]])
    rhs = np.concatenate([b, np.zeros(mi)])
    lo = np.concatenate([-np.inf * np.ones(n), l])
    hi = np.concatenate([np.inf * np.ones(n), u])
    ref = lsq_linear(M, rhs, bounds=(lo, hi), method="bvls", tol=1e-14)
    res = solve_hqp([Level(A=A, b=b, C=C, l=l, u=u)])
    np.testing.assert_allclose(res.x, ref.x[:n], atol=1e-8)
    assert res.residuals[0] ** 2 == pytest.approx(2 * ref.cost, abs=1e-8)
    assert res.satisfied == [False]


def test_infeasible_level_least_squares_and_reported():
    # level 1 asks x0 >= 1 and x0 <= -1: least squares gives x0 = 0 with violations +-1
    C = np.array([[1.0, 0, 0], [1.0, 0, 0]])
    lev1 = Level.inequality(C, [1.0, -np.inf], [np.inf, -1.0])
    lev2 = Level.equality(np.eye(3), [5.0, 2.0, -1.0])
    res = solve_hqp([lev1, lev2])
    np.testing.assert_allclose(res.x, [0.0, 2.0, -1.0], atol=1e-8)
    np.testing.assert_allclose(res.violations[0], [-1.0, 1.0], atol=1e-8)
    assert res.residuals[0] == pytest.approx(np.sqrt(2), abs=1e-8)
    assert res.residuals[1] == pytest.approx(5.0, abs=1e-8)
    assert res.satisfied == [False, False]


def test_conflicting_equalities_respect_priority():
    lev1 = Level.equality([[1.0, 0.0]], [1.0])
    lev2 = Level.equality([[1.0, 0.0], [0.0, 1.0]], [2.0, 3.0])
    res = solve_hqp([lev1, lev2])
    np.testing.assert_allclose(res.x, [1.0, 3.0], atol=1e-12)
    assert res.satisfied == [True, False]
    # the same tasks in one level with weights: equal priority, weighted compromise
    w = weighted_pseudo_inverse([([[1.0, 0.0]], [1.0]), ([[1.0, 0.0]], [2.0])], [3.0, 1.0])
    np.testing.assert_allclose(w, [(3 * 1 + 1 * 2) / 4, 0.0], atol=1e-12)


def test_weighted_pseudo_inverse_normal_equations():
    rng = np.random.default_rng(8)
    J1, J2 = rng.standard_normal((3, 4)), rng.standard_normal((3, 4))
    w1, w2 = rng.standard_normal(3), rng.standard_normal(3)
    W = np.diag([1, 1, 1, 10, 10, 10.0])
    Jb, wb = np.vstack([J1, J2]), np.concatenate([w1, w2])
    ref = np.linalg.solve(Jb.T @ W @ Jb, Jb.T @ W @ wb)
    np.testing.assert_allclose(weighted_pseudo_inverse([(J1, w1), (J2, w2)], [1.0, 10.0]),
                               ref, atol=1e-10)


def test_damping_is_tikhonov():
    rng = np.random.default_rng(2)
    J, w = rng.standard_normal((3, 6)), rng.standard_normal(3)
    lam = 0.3
    ref = J.T @ np.linalg.solve(J @ J.T + lam**2 * np.eye(3), w)
    np.testing.assert_allclose(damped_pinv(J, lam) @ w, ref, atol=1e-12)
    np.testing.assert_allclose(solve_hqp([Level.equality(J, w)], damping=lam).x, ref,
                               atol=1e-12)
    np.testing.assert_allclose(damped_pinv(J), np.linalg.pinv(J), atol=1e-12)


def test_rank_cutoff_near_singularity():
    # the second row of task 1 is numerically zero: the direction stays free for task 2
    J1 = np.array([[1.0, 0, 0], [0, 1e-13, 0]])
    tasks = [(J1, np.array([1.0, 1.0])), (np.eye(3), np.array([0.0, 5.0, 5.0]))]
    np.testing.assert_allclose(nullspace_projection(tasks), [1.0, 5.0, 5.0], atol=1e-9)
    res = solve_hqp([Level.equality(*tasks[0]), Level.equality(*tasks[1])])
    np.testing.assert_allclose(res.x, [1.0, 5.0, 5.0], atol=1e-9)
    # with damping λ each singular direction gets the gain σ/(σ² + λ²) (Tikhonov, closed form
    # for this diagonal J), at most 1/(2λ) = 50 however small σ becomes
    lam = 1e-2
    for eps in (1e-2, 1e-4, 1e-6, 1e-8):
        J = np.array([[1.0, 0, 0], [0, eps, 0]])
        q = nullspace_projection([(J, [1.0, 1.0])], damping=lam)
        np.testing.assert_allclose(q, [1 / (1 + lam**2), eps / (eps**2 + lam**2), 0.0],
                                   rtol=1e-12, atol=1e-15)
        assert abs(q[1]) <= 1 / (2 * lam) * (1 + 1e-12)
        np.testing.assert_allclose(solve_hqp([Level.equality(J, [1.0, 1.0])], damping=lam).x,
                                   q, rtol=1e-10, atol=1e-15)


def _mixed_stack_reference(J, e, t, lb, ub):
    """Independent lexicographic solution of [lb <= x <= ub; J x = e; x = t] with scipy:
    level 2 by bounded least squares (BVLS; its optimal J x is unique), level 3 by SLSQP
    over the bounded points with that J x. Returns the residuals of levels 2 and 3."""
    from scipy.optimize import minimize

    lvl2 = lsq_linear(J, e, bounds=(lb, ub), method="bvls", tol=1e-14)
    fit = J @ lvl2.x
    lvl3 = minimize(lambda x: 0.5 * np.sum((x - t) ** 2), lvl2.x, jac=lambda x: x - t,
                    method="SLSQP", bounds=list(zip(lb, ub)),
                    constraints=[{"type": "eq", "fun": lambda x: J @ x - fit,
                                  "jac": lambda x: J}],
                    options={"ftol": 1e-15, "maxiter": 500})
    assert lvl3.success
    return np.linalg.norm(fit - e), np.linalg.norm(lvl3.x - t), lvl3.x


@pytest.mark.parametrize("solver", ["daqp", "qpoases", "osqp"])
def test_solvers_agree_on_mixed_stack(solver):
    # reference from scipy (BVLS, then SLSQP on the level-2 optimal set), not from a QP
    # backend of the code under test
    rng = np.random.default_rng(12)
    n = 7
    q = rng.uniform(-1, 1, n)
    J, e = rng.standard_normal((6, n)), 2 * rng.standard_normal(6)
    t = 0.1 * rng.uniform(-1, 1, n)
    lb, ub = -1 - q, 1 - q
    levels = [Level.bounds(lb, ub), Level.equality(J, e), Level.equality(np.eye(n), t)]
    r2, r3, x3 = _mixed_stack_reference(J, e, t, lb, ub)
    res = HQP(n, solver=solver).solve(levels)
    # OSQP is a first-order method at its default 1e-6 accuracy (scaled by the data, ~10);
    # the active-set solvers and BVLS/SLSQP agree to ~1e-9 (SLSQP's ftol on ½||x - t||²)
    tol = 1e-5 if solver == "osqp" else 1e-7
    assert res.residuals[0] <= tol
    assert res.residuals[1] == pytest.approx(r2, abs=tol)
    assert res.residuals[2] == pytest.approx(r3, abs=tol)
    np.testing.assert_allclose(res.x, x3, atol=10 * tol)


@st.composite
def _stacks(draw):
    n = draw(st.integers(2, 7))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    levels = []
    for k in range(draw(st.integers(2, 4))):
        kind = draw(st.sampled_from(["eq", "ineq", "both", "bounds"]))
        me = draw(st.integers(1, n))
        mi = draw(st.integers(1, n))
        A = rng.standard_normal((me, n)) if kind in ("eq", "both") else None
        if A is not None and draw(st.booleans()):
            A[-1] = A[0]  # a rank-deficient task
        b = 2 * rng.standard_normal(me) if A is not None else None
        if kind == "bounds":
            c = rng.uniform(-1, 1, n)
            levels.append(Level.bounds(c - rng.uniform(0.1, 1, n), c + rng.uniform(0, 1, n),
                                       name=f"L{k}"))
            continue
        C = rng.standard_normal((mi, n)) if kind in ("ineq", "both") else None
        lo = rng.uniform(-2, 1, mi) if C is not None else None
        hi = lo + rng.uniform(0, 1, mi) if C is not None else None
        w = rng.uniform(0.5, 2, me) if A is not None else None
        levels.append(Level(A=A, b=b, C=C, l=lo, u=hi, weight=w, name=f"L{k}"))
    return n, levels


def _scale(levels):
    """Size of the data of a stack: 1 + the largest |b|, finite |l|, |u| and row norm. The
    HQP's residuals are exact to round-off of this size times the conditioning the rank
    cut-off (1e-10) allows, and to the QP solver's accuracy (DAQP ~1e-9 relative)."""
    s = 1.0
    for lev in levels:
        for arr in (lev.b, lev.l, lev.u):
            if arr is not None and np.isfinite(arr).any():
                s = max(s, float(np.abs(arr[np.isfinite(arr)]).max()))
        for M in (lev.A, lev.C):
            if M is not None:
                s = max(s, float(np.linalg.norm(M, axis=1).max()))
    return s


@settings(max_examples=60, deadline=None)
@given(_stacks())
def test_lower_levels_never_raise_higher_residuals(stack):
    n, levels = stack
    solver = HQP(n, solver="daqp")
    full = solver.solve(levels)
    tol = 1e-7 * _scale(levels)  # DAQP's accuracy relative to the data (see _scale)
    for k in range(1, len(levels)):
        part = solver.solve(levels[:k])
        for j in range(k):
            # the residual of level j is its optimum given the levels above: the same with or
            # without the levels below it
            assert full.residuals[j] <= part.residuals[j] + tol
            assert full.residuals[j] == pytest.approx(part.residuals[j], abs=10 * tol)


def _kept_directions(levels, x, tol):
    """Orthonormal directions along which every row of ``levels`` that is an equality, or an
    inequality active or violated at x, keeps its value (moving along them, small enough not
    to activate the other inequalities, leaves those levels' residuals unchanged)."""
    n = x.size
    rows = [np.zeros((0, n))]
    for lev in levels:
        if lev.A is not None:
            rows.append(lev.A)
        if lev.C is not None:
            cx = lev.C @ x
            tight = (cx <= lev.l + tol) | (cx >= lev.u - tol)
            rows.append(lev.C[tight])
    M = np.vstack(rows)
    return sla.null_space(M, rcond=1e-10) if M.shape[0] else np.eye(n)


def _room(levels, x, d):
    """The largest step t along d that keeps the inactive inequalities of ``levels`` inactive."""
    t = 1e-2
    for lev in levels:
        if lev.C is None:
            continue
        cx, cd = lev.C @ x, lev.C @ d
        with np.errstate(divide="ignore", invalid="ignore"):
            up = np.where(cd > 1e-14, (lev.u - cx) / cd, np.inf)
            down = np.where(cd < -1e-14, (lev.l - cx) / cd, np.inf)
        slack = np.concatenate([up[up > 0], down[down > 0], [t]])
        t = min(t, 0.5 * float(slack.min()))
    return t


@st.composite
def _stacks_with_freedom(draw):
    """Stacks whose higher levels leave the last one some freedom (one to three directions
    fewer equality rows above it than variables)."""
    n, levels = draw(_stacks())
    free = draw(st.integers(1, 3))
    above = levels[:-1]
    rows = sum(lev.A.shape[0] for lev in above if lev.A is not None)
    while rows > n - free and any(lev.A is not None for lev in above):
        k = max(i for i, lev in enumerate(above) if lev.A is not None)
        lev = above[k]
        keep = lev.A.shape[0] - min(lev.A.shape[0], rows - (n - free))
        if keep == 0 and lev.C is None:
            above.pop(k)
        else:
            above[k] = Level(A=lev.A[:keep] if keep else None, b=lev.b[:keep] if keep else None,
                             C=lev.C, l=lev.l, u=lev.u,
                             weight=lev.weight[:keep] if keep else None, c_weight=lev.c_weight,
                             name=lev.name)
        rows = sum(lev.A.shape[0] for lev in above if lev.A is not None)
    return n, above + [levels[-1]]


@settings(max_examples=40, deadline=None)
@given(_stacks_with_freedom())
def test_level_is_optimal_against_perturbations(stack):
    # no point that keeps the higher levels' residuals can lower a level's residual: move
    # along every direction that keeps them (null space of their equality rows and active
    # inequality rows, within the room the inactive ones leave) and check, in every case
    n, levels = stack
    res = solve_hqp(levels)
    x = res.x
    scale = _scale(levels)
    tol = 1e-7 * scale  # DAQP's accuracy relative to the data (see _scale)
    D = _kept_directions(levels[:-1], x, tol)
    # active inequalities above can take every direction (about half the drawn stacks):
    # those draws are replaced by new ones, so every counted example asserts
    assume(D.shape[1] > 0)
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(20):
        d = D @ rng.standard_normal(D.shape[1])
        d /= np.linalg.norm(d)
        t = _room(levels[:-1], x, d)
        for y in (x + t * d, x - t * d):
            for lev, r in zip(levels[:-1], res.residuals[:-1]):
                assert lev.residual(y) <= r + tol  # the construction keeps the levels above
            assert levels[-1].residual(y) >= res.residuals[-1] - tol
            checked += 1
    assert checked == 40


def test_bad_input():
    with pytest.raises(InvalidInputError, match="expected A or C"):
        Level()
    with pytest.raises(DimensionError, match=r"expected shape \(2,\)"):
        Level.equality(np.eye(2), [1.0, 2.0, 3.0])
    with pytest.raises(InvalidInputError, match="l <= u"):
        Level.inequality(np.eye(2), [1, 1], [0, 0])
    with pytest.raises(InvalidInputError, match="weight"):
        Level.equality(np.eye(2), [0, 0], weight=[-1, 1])
    with pytest.raises(DimensionError, match="expected 3 columns"):
        HQP(3).solve([Level.equality(np.eye(2), [0, 0])])
    with pytest.raises(InvalidInputError, match="at least one level"):
        HQP(3).solve([])
    with pytest.raises(InvalidInputError, match="damping"):
        HQP(3, damping=-1.0)
