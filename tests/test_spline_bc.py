"""SplinePath end conditions: the default is toppra's (not-a-knot), so the same waypoints give
``toppra.SplineInterpolator``'s path, and toppra's own kinematics example (examples/
plot_kinematics.py of hungpham2511/toppra, re-run here) gets toppra's duration. The other
conditions are checked against their defining equations."""

from __future__ import annotations

import numpy as np
import pytest

from ocp.timing.paths import SplinePath
from solvers.errors import DimensionError, InvalidInputError, NonFiniteError

# both sides evaluate the same scipy piecewise cubic: equal to rounding
SAME_SPLINE = 1e-12


def _toppra_kinematics_problem() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """toppra's examples/plot_kinematics.py: generate_new_problem(seed=9)."""
    np.random.seed(9)   # the example's own (legacy, global) seeding, for its numbers
    way_pts = np.random.randn(5, 7)
    vlims = 10 + np.random.rand(7) * 20
    alims = 10 + np.random.rand(7) * 2
    return np.linspace(0, 1, 5), way_pts, vlims, alims


def test_default_equals_toppra_spline_interpolator_at_random_s() -> None:
    import toppra as ta

    rng = np.random.default_rng(14)
    for k, n in ((5, 7), (4, 2), (9, 3)):
        knots = np.sort(np.r_[0.0, rng.uniform(0, 2, k - 2), 2.0])
        waypoints = rng.normal(size=(k, n))
        ours = SplinePath(knots, waypoints)
        theirs = ta.SplineInterpolator(knots, waypoints)
        s = rng.uniform(0, 2, 50)
        np.testing.assert_allclose(ours.q(s), theirs(s), atol=SAME_SPLINE, rtol=0)
        np.testing.assert_allclose(ours.dq(s), theirs(s, 1), atol=SAME_SPLINE, rtol=0)
        np.testing.assert_allclose(ours.ddq(s), theirs(s, 2), atol=SAME_SPLINE, rtol=0)
        assert SplinePath.from_waypoints(waypoints, s=knots).bc == "not-a-knot"


def test_toppra_kinematics_example_duration() -> None:
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    from ocp import parametrize

    ss, way_pts, vlims, alims = _toppra_kinematics_problem()
    instance = algo.TOPPRA([constraint.JointVelocityConstraint(vlims),
                            constraint.JointAccelerationConstraint(alims)],
                           ta.SplineInterpolator(ss, way_pts),
                           parametrizer="ParametrizeConstAccel")
    toppra_duration = instance.compute_trajectory().duration      # 3.5248 s
    grid = instance.problem_data.gridpoints                        # toppra's own grid
    ours = parametrize(SplinePath(ss, way_pts), qd_max=vlims, qdd_max=alims, grid=grid)
    # same path, same grid, same reachability recursion: the durations differ only by our
    # fine-grid verification, which rescales time by at most its tolerance 1e-6 per limit
    # (time_scale - 1 = 2.4e-6 here): 1e-5 relative
    assert ours.duration == pytest.approx(toppra_duration, rel=1e-5)
    # the clamped spline is another path: 3.426 s on this grid (3.399 s on 200 uniform
    # points, the number the issue reports), 2.8 % shorter
    clamped = parametrize(SplinePath(ss, way_pts, bc="clamped"), qd_max=vlims, qdd_max=alims,
                          grid=grid)
    assert clamped.duration < 0.98 * toppra_duration


def test_end_conditions_hold() -> None:
    rng = np.random.default_rng(5)
    knots, w = np.array([0.0, 0.3, 0.55, 1.0]), rng.normal(size=(4, 3))
    # clamped: q' = 0 at both ends; natural: q'' = 0 at both ends (to rounding of the
    # tridiagonal solve on O(1) data)
    clamped = SplinePath(knots, w, bc="clamped")
    np.testing.assert_allclose(clamped.dq(np.array([0.0, 1.0])), 0, atol=1e-12)
    natural = SplinePath(knots, w, bc="natural")
    np.testing.assert_allclose(natural.ddq(np.array([0.0, 1.0])), 0, atol=1e-12)
    # not-a-knot: q''' continuous at the second and second-to-last knots; q''' is constant on
    # each piece, so one-sided differences of q'' (exact for a linear q'') compare it
    nak = SplinePath(knots, w)
    for knot, left, right in ((0.3, 0.1, 0.45), (0.55, 0.45, 0.8)):
        before = (nak.ddq(knot - 1e-9) - nak.ddq(left)) / (knot - 1e-9 - left)
        after = (nak.ddq(right) - nak.ddq(knot + 1e-9)) / (right - knot - 1e-9)
        np.testing.assert_allclose(before, after, rtol=1e-6, atol=1e-6)
    # explicit derivatives: q'(0) = (1, 2, 3) and q''(1) = 0.5 for every joint
    given = SplinePath(knots, w, bc=((1, [1.0, 2.0, 3.0]), (2, 0.5)))
    np.testing.assert_allclose(given.dq(0.0), [1.0, 2.0, 3.0], atol=1e-12)
    np.testing.assert_allclose(given.ddq(1.0), [0.5, 0.5, 0.5], atol=1e-12)
    np.testing.assert_allclose(given.q(knots), w, atol=1e-12)
    # the symbolic form follows the same end conditions
    fn = given.casadi_function()
    np.testing.assert_allclose(np.array(fn(0.0)[1]).ravel(), [1.0, 2.0, 3.0], atol=1e-12)


def test_end_condition_errors() -> None:
    w = np.zeros((3, 2))
    with pytest.raises(InvalidInputError, match="not-a-knot"):
        SplinePath.from_waypoints(w, bc="periodic")
    with pytest.raises(InvalidInputError, match="order 1 or 2"):
        SplinePath.from_waypoints(w, bc=((3, 0.0), (1, 0.0)))
    with pytest.raises(DimensionError):
        SplinePath.from_waypoints(w, bc=((1, [0.0, 0.0, 0.0]), (1, 0.0)))
    with pytest.raises(NonFiniteError):
        SplinePath.from_waypoints(w, bc=((1, np.nan), (1, 0.0)))
    with pytest.raises(InvalidInputError):
        SplinePath.from_waypoints(w, bc=42)
