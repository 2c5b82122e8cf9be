"""Jerk-limited time-optimal parametrisation (ocp.timing.jerk): checked against the closed-form
1-D jerk-limited rest-to-rest duration, finite differences of the returned motion, and an
independent uniform-time-grid NLP written here with CasADi Opti."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ocp.timing import JerkLimit, LinePath, SplinePath, ToolJerkLimit, parametrize_jerk
from ocp.timing.jerk import third_derivative
from solvers.errors import DimensionError, InvalidInputError

Q1 = np.array([0.8, -0.6, 0.5, 0.4, -0.3, 0.2])
WAYPOINTS = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.5, -0.3, 0.4, 0.2, -0.2, 0.1],
                      [0.9, -0.6, 0.2, 0.5, -0.4, 0.3], [0.6, -0.2, -0.1, 0.3, 0.0, 0.5]])


def jerk_limited_duration(dist: float, v: float, a: float, j: float) -> float:
    """Closed-form time-optimal rest-to-rest duration of a 1-D triple integrator over
    ``dist`` with |v|, |a|, |j| limits (the classical 7-phase profile and its degenerations)."""
    t_acc = v / a + a / j if v * j >= a * a else 2 * np.sqrt(v / j)
    if dist >= v * t_acc:                       # cruise at v
        return dist / v + t_acc
    vp = 0.5 * a * (-a / j + np.sqrt((a / j) ** 2 + 4 * dist / a))
    if vp >= a * a / j:                         # a reached, v not
        return 2 * (vp / a + a / j)
    return 4 * (dist / (2 * j)) ** (1 / 3)      # neither reached


def line_limits(q1: np.ndarray, v: float, a: float, j: float) -> tuple[float, float, float]:
    """Path-coordinate limits of the line q = s q1 under per-joint limits (s in [0, 1])."""
    m = np.max(np.abs(q1))
    return v / m, a / m, j / m


@pytest.mark.parametrize("method, grid", [("slp", 1000), ("nlp", 300)])
def test_straight_line_equals_closed_form(method, grid):
    res = parametrize_jerk(LinePath(np.zeros(6), Q1), qd_max=2.0, qdd_max=5.0, qddd_max=50.0,
                           grid=grid, method=method)
    expected = jerk_limited_duration(1.0, *line_limits(Q1, 2.0, 5.0, 50.0))
    assert expected == pytest.approx(0.906226, abs=1e-6)     # the value
    # 1e-4, the bound: "nlp" (exact intervals) places the 7 jerk switches on the
    # 300-point grid to about 3e-5; "slp" (s̈ linear in s per interval, then the projection
    # onto exact intervals) is 5.5e-5 off at 1000 points (unknowns on knots: every 4th point
    # and 24 at each end), 1.0e-4 at 300 (every point)
    assert res.duration == pytest.approx(expected, rel=1e-4)
    assert res.duration >= expected * (1 - 1e-9)            # never faster than the optimum
    # second order: bang-bang at 6.25 s^-2 over s = 1: T = 2 sqrt(1/6.25) = 0.8 s
    assert res.second_order_duration == pytest.approx(0.8, rel=1e-4)
    assert res.excess_over_second_order == pytest.approx(expected / 0.8 - 1, rel=1e-3)
    assert res.worst_ratio <= 1 + 1e-6


def test_lp_log_accounts_for_every_lp_on_the_knots():
    """``stats["lp_log"]``: one entry per LP with the number of knots (the LP's unknown
    pairs: every 4th of the 500 points, the end points and the 24 next to each end), the
    pivots and LPs add up to the reported counts, HiGHS's time lies within the LP part's."""
    res = parametrize_jerk(LinePath(np.zeros(6), Q1), qd_max=2.0, qdd_max=5.0,
                           qddd_max=50.0, grid=500)
    log = res.stats["lp_log"]
    knots = set(range(0, 500, 4)) | set(range(24)) | set(range(476, 500))
    assert len(log) == res.stats["lps"] and sum(e[2] for e in log) == res.stats["lp_pivots"]
    assert [entry[0] for entry in log] == [len(knots)] * len(log)
    assert 0 < sum(e[3] for e in log) <= res.stats["lp_s"]


def test_jerk_only_degenerate_case_and_scalar_limits():
    # v, a far away: only the jerk limit acts: T = 4 (D / 2j)^(1/3)
    q1 = np.array([0.1, 0.05])
    res = parametrize_jerk(LinePath(np.zeros(2), q1), qd_max=100.0, qdd_max=100.0,
                           qddd_max=[5.0, 5.0], grid=300)
    expected = jerk_limited_duration(1.0, *line_limits(q1, 100.0, 100.0, 5.0))
    assert expected == pytest.approx(4 * (0.1 / 10) ** (1 / 3), rel=1e-12)
    assert res.duration == pytest.approx(expected, rel=1e-4)   # grid placement as above


@pytest.fixture(scope="module")
def spline_result():
    path = SplinePath.from_waypoints(WAYPOINTS, s="chord", bc="not-a-knot")
    return path, parametrize_jerk(path, qd_max=2.0, qdd_max=5.0, qddd_max=50.0, grid=200)


def test_spline_limits_hold_by_finite_differences(spline_result):
    path, res = spline_result
    assert res.worst_ratio <= 1 + 1e-6
    assert max(res.check(64).values()) <= 1 + 1e-4   # denser check than the correction's
    t = np.linspace(0.0, res.duration, 20001)
    q, qd, qdd, qddd = res.joints(t)
    dt = t[1] - t[0]
    # central differences of the returned q, q̇, q̈: O(dt²) ≈ 1e-8 relative on smooth parts
    fd_qd = (q[2:] - q[:-2]) / (2 * dt)
    fd_qddd = (qdd[2:] - qdd[:-2]) / (2 * dt)
    assert np.allclose(fd_qd, qd[1:-1], atol=1e-5)
    # the jerk jumps at grid times: compare where both neighbours share the interval
    i = np.clip(np.searchsorted(res.t, t, side="right") - 1, 0, res.t.size - 2)
    same = (i[2:] == i[:-2])
    assert np.allclose(fd_qddd[same], qddd[1:-1][same], atol=1e-3 * 50)
    assert np.max(np.abs(qd)) <= 2.0 * (1 + 1e-6)
    assert np.max(np.abs(qdd)) <= 5.0 * (1 + 1e-6)
    # finite-difference jerk: a 1e-3 margin for the O(dt²) difference error
    assert np.max(np.abs(fd_qddd[same])) <= 50.0 * (1 + 1e-3)
    assert np.allclose(q[-1], WAYPOINTS[-1], atol=1e-9)
    assert res.duration >= res.second_order_duration


def opti_reference(path: SplinePath, v: float, a: float, j: float, T0: float,
                   n_steps: int = 160) -> float:
    """Independent fine-mesh NLP: uniform time grid h = T/K, state (s, ṡ, s̈), piecewise
    constant s⃛, exact integration, joint limits at the time nodes from the path's symbolic
    q', q'', q'''."""
    sym = ca.SX.sym("s")
    d1 = path.dq(sym)
    d2 = path.ddq(sym)
    d3 = ca.jacobian(d2, sym)
    f = ca.Function("f", [sym], [d1, d2, d3])
    opti = ca.Opti()
    K = n_steps
    X = opti.variable(3, K + 1)
    U = opti.variable(1, K)
    T = opti.variable()
    h = T / K
    for k in range(K):
        s, sd, sdd = X[0, k], X[1, k], X[2, k]
        u = U[0, k]
        opti.subject_to(X[:, k + 1] == ca.vertcat(s + sd * h + sdd * h ** 2 / 2 + u * h ** 3 / 6,
                                                  sd + sdd * h + u * h ** 2 / 2, sdd + u * h))
        for node in (k, k + 1):
            p1, p2, p3 = f(X[0, node])
            jerk = p1 * u + 3 * p2 * X[1, node] * X[2, node] + p3 * X[1, node] ** 3
            opti.subject_to(opti.bounded(-j, jerk, j))
        opti.subject_to(opti.bounded(-v, f(s)[0] * sd, v))
        opti.subject_to(opti.bounded(-a, f(s)[0] * sdd + f(s)[1] * sd ** 2, a))
    opti.subject_to(X[:, 0] == ca.vertcat(0, 0, 0))
    opti.subject_to(X[:, K] == ca.vertcat(1, 0, 0))
    opti.subject_to(X[1, :] >= 0)
    opti.subject_to(T >= 0.1)
    opti.minimize(T)
    # start: the smooth rest-to-rest s(t) = 3τ² - 2τ³ of duration T0 (independent of ours)
    tau = np.linspace(0.0, 1.0, K + 1)
    opti.set_initial(X, np.vstack([3 * tau ** 2 - 2 * tau ** 3, (6 * tau - 6 * tau ** 2) / T0,
                                   (6 - 12 * tau) / T0 ** 2]))
    opti.set_initial(U, -12 / T0 ** 3)
    opti.set_initial(T, T0)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes",
                                                  "max_iter": 3000})
    return float(opti.solve().value(T))


def test_sequential_lp_agrees_with_the_ipopt_method(spline_result):
    path, res = spline_result
    nlp = parametrize_jerk(path, qd_max=2.0, qdd_max=5.0, qddd_max=50.0, grid=200, method="nlp")
    assert res.stats["method"] == "slp" and nlp.stats["method"] == "nlp"
    # the two optima of the same grid before the slow-down (which depends on how each
    # profile behaves between grid points): 1e-3, the two discretisations of s⃛ in an
    # interval differing by O(Δ²)
    assert res.ocp_duration == pytest.approx(nlp.ocp_duration, rel=1e-3)
    assert nlp.worst_ratio <= 1 + 1e-6 and res.worst_ratio <= 1 + 1e-6
    for r in (res, nlp):
        assert r.stats["compute_s"] >= r.stats["second_order_s"] + r.stats["check_s"]


def test_spline_within_one_percent_of_independent_nlp(spline_result):
    path, res = spline_result
    ref = opti_reference(path, 2.0, 5.0, 50.0, T0=2.0 * res.second_order_duration)
    # 1 %: the bound; both are discretisations of the same continuous optimum
    assert res.duration == pytest.approx(ref, rel=1e-2)


def test_third_derivative_of_spline_matches_finite_differences(spline_result):
    path, _ = spline_result
    s = np.linspace(0.05, 0.95, 37)
    h = 1e-5
    fd = (path.ddq(s + h) - path.ddq(s - h)) / (2 * h)
    assert np.allclose(third_derivative(path, s), fd, atol=1e-4)   # exact away from knots


def test_trajectory_has_jerk_extra(spline_result):
    _, res = spline_result
    traj = res.trajectory(2)
    assert traj.t[-1] == pytest.approx(res.duration)
    assert traj.extras["qddd"].shape == (traj.t.size, 6)
    assert np.max(np.abs(traj.extras["qddd"])) <= 50.0 * (1 + 1e-6)


def test_input_errors():
    line = LinePath(np.zeros(2), [1.0, 0.5])
    with pytest.raises(InvalidInputError):
        parametrize_jerk(line, qd_max=1.0)                                   # no jerk limit
    with pytest.raises(InvalidInputError):
        parametrize_jerk(line, qd_max=1.0, qddd_max=1.0, jerk=JerkLimit(1.0, 2))
    with pytest.raises(DimensionError):
        parametrize_jerk(line, qd_max=1.0, jerk=JerkLimit([1.0, 1.0, 1.0]))
    with pytest.raises(InvalidInputError):
        JerkLimit([1.0, -1.0])
    clamped = SplinePath.from_waypoints(WAYPOINTS[:, :2], bc="clamped")
    with pytest.raises(InvalidInputError, match="not-a-knot"):
        parametrize_jerk(clamped, qd_max=1.0, qddd_max=1.0)
    with pytest.raises(InvalidInputError):
        LinePath([0.0, 1.0], [0.0, 1.0])


def test_example_puma_limits_by_rnea_and_torque_rates(tmp_path):
    from examples_loader import load_example

    result = load_example("timing_jerk_limited").main(tmp_path, grid=100)
    chain, jerk, second = result["chain"], result["jerk_limited"], result["second_order"]
    t = np.linspace(0.0, jerk.duration, 8001)
    q, qd, qdd, _ = jerk.joints(t)
    # torques by RNEA + friction (the chain's own recursive algorithm, not the limit's rows)
    tau = chain.batch("rnea", q, qd, qdd) + chain.batch("friction", qd)
    assert np.max(np.abs(tau) / (0.85 * chain.tau_max)) <= 1 + 1e-5   # dense-grid margin
    assert np.max(np.abs(qd) / (0.9 * chain.qd_max)) <= 1 + 1e-6
    dt = t[1] - t[0]
    fd_jerk = (qdd[2:] - qdd[:-2]) / (2 * dt)
    # the finite difference smears the jerk jumps at grid times: a 1e-3 margin
    assert np.max(np.abs(fd_jerk)) <= 40.0 * (1 + 1e-3)
    assert jerk.duration >= second.duration
    for key in ("tracking_second_order", "tracking_jerk_limited"):
        rep = result[key]
        assert np.max(np.abs(rep.q - rep.q_ref)) < 1e-6
    rates = []
    for key in ("tracking_second_order", "tracking_jerk_limited"):
        rep = result[key]
        h = np.diff(rep.t)
        rates.append(np.max(np.abs(np.diff(rep.tau, axis=0)[h > 1e-12] / h[h > 1e-12, None])))
    assert rates[1] < 0.1 * rates[0]          # the jerk limit bounds dτ/dt; TOPP-RA's does not
    assert all(result["checks"].values())
    assert all(p.is_file() for p in result["figures"])


def test_third_derivative_of_function_paths_against_calculus():
    from ocp.timing import FunctionPath

    s = np.linspace(0.1, 0.9, 9)
    exact = np.column_stack([-np.cos(s), np.full(s.size, 6.0)])   # (sin s, s³)'''
    symbolic = FunctionPath(lambda x: ca.vertcat(ca.sin(x), x ** 3), 2)
    assert np.allclose(third_derivative(symbolic, s), exact, atol=1e-12)   # AD: exact
    numeric = FunctionPath(lambda x: np.column_stack([np.sin(x), x ** 3]), 2,
                           dq_fn=lambda x: np.column_stack([np.cos(x), 3 * x ** 2]),
                           ddq_fn=lambda x: np.column_stack([-np.sin(x), 6 * x]))
    # central difference of q'' with h = 1e-4: error h² |q⁽⁵⁾| / 6 ≈ 2e-9
    assert np.allclose(third_derivative(numeric, s), exact, atol=1e-7)


# ------------------------------------------------------------------ tool-space jerk limit
PUMA_HOME = np.array([0.0, 0.8, -2.6, 0.0, 0.9, 0.0])
PUMA_STEPS = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.4, -0.2, 0.3, 0.3, -0.2, 0.4],
                       [0.7, 0.1, 0.5, -0.2, 0.1, 0.8], [0.3, 0.3, 0.2, 0.1, 0.3, 0.2]])


@pytest.fixture(scope="module")
def puma_path():
    from models.robots import puma560

    chain = puma560()
    return chain, SplinePath.from_waypoints(PUMA_HOME + PUMA_STEPS, s="chord", bc="not-a-knot")


def tool_positions(chain, q: np.ndarray) -> np.ndarray:
    """(K, 3) tool positions of the chain's own forward kinematics."""
    return np.asarray(chain.batch("fk", q))[:, :3, 3]


def test_tool_path_derivatives_match_finite_differences(puma_path):
    from ocp.timing.samples import PathSamples

    chain, path = puma_path
    lim = ToolJerkLimit(chain, 2.0, norm=False)
    s = np.array([0.07, 0.21, 0.43, 0.58, 0.86]) * path.s_range[1]
    p1, p2, p3 = (2.0 * t for t in lim.terms(PathSamples(path, s), third_derivative(path, s)))
    h = 1e-3 * path.s_range[1]
    p = [tool_positions(chain, path.q(s + k * h)) for k in (-2, -1, 0, 1, 2)]
    # central differences in s of p(q(s)): errors h² p⁽³⁾/6, h² p⁽⁴⁾/12, h² p⁽⁵⁾/4, about
    # 1e-6 of the derivatives here, and rounding 1e-16 / h³ ≈ 1e-7 for the third
    assert np.allclose(p1, (p[3] - p[1]) / (2 * h), rtol=0, atol=1e-5)
    assert np.allclose(p2, (p[3] - 2 * p[2] + p[1]) / h ** 2, rtol=0, atol=1e-4)
    assert np.allclose(p3, (p[4] - 2 * p[3] + 2 * p[1] - p[0]) / (2 * h ** 3), rtol=0,
                       atol=1e-3 * max(1.0, np.max(np.abs(p3))))


@pytest.mark.parametrize("norm", [True, False])
def test_tool_jerk_limit_holds_by_finite_differences(puma_path, norm):
    chain, path = puma_path
    limit = 3.0                                             # m/s³
    res = parametrize_jerk(path, qd_max=chain.qd_max, qdd_max=10.0,
                           jerk=ToolJerkLimit(chain, limit, norm=norm), grid=150)
    assert res.ratios["tool_jerk"] <= 1 + 1e-6
    assert res.duration > res.second_order_duration        # the tool jerk limit acts
    spi = 64
    traj = res.trajectory(spi)
    p = tool_positions(chain, traj.x[:, :6])
    dt = np.diff(traj.t)
    k = np.arange(traj.t.size - 3)
    same = (k // spi == (k + 3) // spi)                     # stencil inside one grid interval
    k = k[same]
    fd = (p[k + 3] - 3 * p[k + 2] + 3 * p[k + 1] - p[k]) / dt[k, None] ** 3
    size = np.linalg.norm(fd, axis=1) if norm else np.max(np.abs(fd), axis=1)
    # the 4-point difference at dt = h_i / 64 ≈ 3e-4 s: O(dt²) truncation and 8 ε |p| / dt³
    # ≈ 2e-5 m/s³ of rounding, below 1e-3 relative
    assert np.max(size) <= limit * (1 + 1e-3)
    assert np.max(size) >= 0.99 * limit                     # active somewhere


def test_tool_jerk_limit_both_methods_agree(puma_path):
    chain, path = puma_path
    runs = [parametrize_jerk(path, qd_max=chain.qd_max, qdd_max=10.0, grid=60, method=method,
                             jerk=ToolJerkLimit(chain, 3.0, norm=False))
            for method in ("slp", "nlp")]
    # the same grid's optimum by the two methods: 1e-3 as for the joint jerk (measured 2e-5)
    assert runs[0].ocp_duration == pytest.approx(runs[1].ocp_duration, rel=1e-3)
    assert all(r.ratios["tool_jerk"] <= 1 + 1e-6 for r in runs)


def test_tool_jerk_limit_input_errors(puma_path):
    chain, path = puma_path
    with pytest.raises(InvalidInputError):
        ToolJerkLimit(chain, -1.0)
    with pytest.raises(InvalidInputError):
        ToolJerkLimit(chain, [1.0, 2.0, 3.0], norm=True)
    q = ca.SX.sym("q", 2)
    with pytest.raises(InvalidInputError):
        ToolJerkLimit(ca.Function("f", [q], [q]), 1.0)             # p must be (3,)
    with pytest.raises(InvalidInputError):
        ToolJerkLimit("not a chain", 1.0)
    with pytest.raises(DimensionError):
        parametrize_jerk(SplinePath.from_waypoints(WAYPOINTS[:, :2], bc="not-a-knot"),
                         qd_max=1.0, jerk=ToolJerkLimit(chain, 1.0))
    with pytest.raises(InvalidInputError, match="method"):
        parametrize_jerk(path, qd_max=1.0, qddd_max=1.0, method="fast")
