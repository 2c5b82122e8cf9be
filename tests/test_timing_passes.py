"""Tests of the closed-form TOPP-RA stages (ocp.timing.polygons, ocp.timing.passes), of the grid
refinement pass (parametrize(refine=...)) and of clustered grids: against scipy's LP solver,
toppra (its own passes and Seidel LP) and closed-form profiles."""

from __future__ import annotations

import logging

import casadi as ca
import numpy as np
import pytest
from p3_problem import P3_AMAX, P3_VMAX, P3_WAYPOINTS  # P3 of benchmarks/PROBLEMS.md
from scipy.interpolate import CubicSpline
from scipy.optimize import linprog
from topp_implementations import passes_implementation  # noqa: F401 (kernel and numpy runs)

from ocp.timing import parametrize
from ocp.timing.parametrize import make_grid
from ocp.timing.passes import ReachabilityPasses
from ocp.timing.paths import FunctionPath, SplinePath
from ocp.timing.polygons import stage_lines, x_range
from solvers.errors import InvalidInputError


def random_stages(seed: int, n_stages: int = 40, n_rows: int = 12):
    """Rows a u + b x + c <= 0 of random bounded polygons that contain (0, 0) (c < 0), with a
    few rows of a = 0 (x bounds) and the speed-row shape (a = 2 θ Δ b, b > 0)."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n_stages, n_rows))
    b = rng.normal(size=(n_stages, n_rows))
    c = -rng.uniform(0.2, 2.0, size=(n_stages, n_rows))
    a[:, 0] = 0.0
    b[:, 0] = np.abs(b[:, 0]) + 0.1                      # x <= -c / b
    b[:, 1] = np.abs(b[:, 1]) + 0.1
    a[:, 1] = 0.5 * b[:, 1]                                # a speed row inside the interval
    a[::7, 2] = 0.0                                        # scattered rows with a = 0
    return a, b, c


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_stage_x_range_matches_an_lp_solver(seed):
    # the x range of every stage polygon by Newton on its width against scipy's HiGHS LP
    # (max x and min x over the rows); both are exact up to rounding: 1e-9 relative
    a, b, c = random_stages(seed)
    u_cap, x_cap = 50.0, 40.0
    w = np.full(a.shape[0], 0.02)
    x_min, x_max, _ = x_range(stage_lines(a, b, c, w, u_cap, x_cap))
    for i in range(a.shape[0]):
        rows = np.column_stack([a[i], b[i]])
        bounds = [(-u_cap, u_cap), (0.0, x_cap)]
        hi = linprog([0.0, -1.0], A_ub=rows, b_ub=-c[i], bounds=bounds, method="highs")
        lo = linprog([0.0, 1.0], A_ub=rows, b_ub=-c[i], bounds=bounds, method="highs")
        assert hi.status == 0 and lo.status == 0
        assert x_max[i] == pytest.approx(hi.x[1], rel=1e-9, abs=1e-12)
        assert x_min[i] == pytest.approx(lo.x[1], rel=1e-9, abs=1e-12)


def test_empty_stage_polygon_is_nan():
    # u >= 1 and u <= -1 at every x: empty; x >= 2 and x <= 1: empty
    a = np.array([[-1.0, 1.0], [0.0, 0.0]])
    b = np.array([[0.0, 0.0], [-1.0, 1.0]])
    c = np.array([[1.0, 1.0], [2.0, -1.0]])
    x_min, x_max, _ = x_range(stage_lines(a, b, c, np.ones(2), 1e3, 1e3))
    assert np.all(np.isnan(x_min)) and np.all(np.isnan(x_max))


def test_controllable_sets_match_toppra():
    # the backward pass against toppra's own (compute_controllable_sets, Seidel LP) on the P3
    # path with rows at the grid points only (toppra's collocation): same sets to 1e-7
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    logging.getLogger("toppra").setLevel(logging.ERROR)
    grid = np.linspace(0, 1, 60)
    path = SplinePath.from_waypoints(P3_WAYPOINTS, bc="clamped")
    from ocp.timing.parametrize import resolve_limits
    from ocp.timing.rows import build_rows

    lims = resolve_limits(path, None, None, qd_max=P3_VMAX, qdd_max=P3_AMAX)
    rows, _ = build_rows(path, grid, lims, np.zeros(1))
    passes = ReachabilityPasses(rows, grid, lims)
    sd, fail = passes.solve(0.0, 0.0)
    assert fail == -1
    tp = ta.SplineInterpolator(np.linspace(0, 1, 5), P3_WAYPOINTS, bc_type="clamped")
    colloc = constraint.DiscretizationType.Collocation
    inst = algo.TOPPRA([constraint.JointVelocityConstraint(np.vstack([-P3_VMAX, P3_VMAX]).T),
                        constraint.JointAccelerationConstraint(
                            np.vstack([-P3_AMAX, P3_AMAX]).T, discretization_scheme=colloc)],
                       tp, gridpoints=grid, solver_wrapper="seidel",
                       parametrizer="ParametrizeConstAccel")
    K_ref = inst.compute_controllable_sets(0, 0)
    np.testing.assert_allclose(passes.K, K_ref, rtol=1e-7, atol=1e-9)
    # the forward pass in x = ṡ²: toppra's LP leaves x up to ~1e-8 inside its rows (it stops
    # at x ~ 1e-8 where ours reaches 0, grid point 2), and where the largest reachable x_{i+1}
    # falls steeply with x_i (slope -30 at grid point 43) that moves x_{i+1} by ~3e-7
    _, sd_ref, _, _ = inst.compute_parameterization(0, 0, return_data=True)
    np.testing.assert_allclose(sd ** 2, sd_ref ** 2, rtol=1e-5, atol=1e-6)


def cheb(u: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 - np.cos(np.pi * u))


@pytest.mark.parametrize("n_points,depth", [(100, 3), (1000, 2)])
def test_clustered_grids_are_not_spuriously_infeasible(n_points, depth):
    # the Chebyshev map applied 2-3 times: the end intervals shrink to 1e-11..1e-14. toppra's
    # Seidel LP (absolute tolerances, rows in u scaled by 2 Δ) called the last stage "not
    # controllable"; the closed-form stages, in y = x + 2 Δ u, are scale-free. Checked: the
    # limits by the chain rule on 20,000 instants (tolerance 1e-6: parametrize's tol), and
    # the duration against toppra's on a uniform 4,001-point grid (the clustered grids are
    # coarse in the middle: 3 % above it at most; never below the continuous optimum)
    grid = np.linspace(0, 1, n_points)
    for _ in range(depth):
        grid = cheb(grid)
    grid[0], grid[-1] = 0.0, 1.0
    assert np.min(np.diff(grid)) < 1e-10
    ref = CubicSpline(np.linspace(0, 1, 5), P3_WAYPOINTS, bc_type="clamped")
    res = parametrize(SplinePath.from_waypoints(P3_WAYPOINTS, bc="clamped"),
                      qd_max=P3_VMAX, qdd_max=P3_AMAX, grid=grid)
    t = np.linspace(0, res.duration, 20_000)
    s, sd, sdd = res.sample(t)
    qd = ref(s, 1) * sd[:, None]
    qdd = ref(s, 1) * sdd[:, None] + ref(s, 2) * sd[:, None] ** 2
    assert np.max(np.abs(qd) / P3_VMAX) <= 1 + 1e-6
    assert np.max(np.abs(qdd) / P3_AMAX) <= 1 + 1e-6
    t_toppra_4001 = 5.683090049755158     # toppra 0.6.10, interpolation, seidel (run here)
    assert t_toppra_4001 * (1 - 1e-3) < res.duration < 1.03 * t_toppra_4001


def toppra_duration(n_points: int) -> float:
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    logging.getLogger("toppra").setLevel(logging.ERROR)
    path = ta.SplineInterpolator(np.linspace(0, 1, 5), P3_WAYPOINTS, bc_type="clamped")
    inst = algo.TOPPRA([constraint.JointVelocityConstraint(np.vstack([-P3_VMAX, P3_VMAX]).T),
                        constraint.JointAccelerationConstraint(
                            np.vstack([-P3_AMAX, P3_AMAX]).T)],
                       path, gridpoints=np.linspace(0, 1, n_points), solver_wrapper="seidel",
                       parametrizer="ParametrizeConstAccel")
    return float(inst.compute_trajectory(0, 0).duration)


def test_refinement_brings_p3_within_half_a_percent_of_the_continuous_optimum():
    # the continuous optimum from toppra alone (an outside method): its duration converges
    # at first order in the grid spacing (2001 -> 4001 -> 8001 points: differences 6.1e-3,
    # 3.1e-3), so Richardson's 2 T(4001) - T(2001) estimates it to ~1e-5 relative
    t_star = 2 * toppra_duration(4001) - toppra_duration(2001)
    path = SplinePath.from_waypoints(P3_WAYPOINTS, bc="clamped")
    plain = parametrize(path, qd_max=P3_VMAX, qdd_max=P3_AMAX, grid=100)
    refined = parametrize(path, qd_max=P3_VMAX, qdd_max=P3_AMAX, grid=100, refine=25)
    assert refined.stats["refine_inserted"] == 25
    assert refined.stats["grid_points"] == 125 and refined.grid.size == 125
    assert refined.worst_ratio <= 1 + 1e-6
    # limits everywhere, so never faster than the optimum (1e-5: the estimate's accuracy)
    assert refined.duration >= t_star * (1 - 1e-5)
    assert refined.duration / t_star - 1 < 5e-3                 # the goal: within 0.5 %
    assert plain.duration / t_star - 1 > 7e-3                   # 0.8 % without refinement
    # the inserted points beat as many more Chebyshev points
    more = parametrize(path, qd_max=P3_VMAX, qdd_max=P3_AMAX, grid=125)
    assert refined.duration < more.duration


def test_refinement_on_a_straight_line_approaches_the_bang_bang_optimum():
    # |q̈| limits only, straight line: s̈ = ±A with A = 1, T = 2 (switch at s = 0.5). On 20
    # uniform points the switch falls inside an interval (a node is off by half a spacing);
    # refining inserts points around it and the duration comes closer to 2, never below it
    q0, dq = np.zeros(2), np.array([0.5, -0.25])
    line = FunctionPath(lambda s: ca.DM(q0) + s * ca.DM(dq), 2)
    amax = np.abs(dq) * np.array([1.0, 2.0])
    grid = np.linspace(0, 1, 20)
    plain = parametrize(line, qdd_max=amax, grid=grid)
    refined = parametrize(line, qdd_max=amax, grid=grid, refine=4)
    assert plain.duration > 2.0 * (1 + 1e-4)
    assert 2.0 * (1 - 1e-9) <= refined.duration < 2.0 + 0.5 * (plain.duration - 2.0)
    assert 0 < refined.stats["refine_inserted"] <= 4


def test_refine_input_errors():
    path = SplinePath.from_waypoints(P3_WAYPOINTS, bc="clamped")
    for bad in (-1, 2.5, True, "3"):
        with pytest.raises(InvalidInputError):
            parametrize(path, qd_max=P3_VMAX, refine=bad)
    assert make_grid(path, 5).size == 5
