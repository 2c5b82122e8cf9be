"""Tests of ocp.timing.paths and ocp.timing: closed-form profiles, limits on a fine time grid
(against plain toppra on the same paths), the Verscheure/IPOPT cross-check, friction,
infeasibility, the Trajectory output."""

from __future__ import annotations

import subprocess
import sys

import casadi as ca
import numpy as np
import pytest
from p3_problem import P3_AMAX, P3_VMAX, P3_WAYPOINTS  # P3 of benchmarks/PROBLEMS.md
from scipy.interpolate import CubicSpline
from topp_implementations import passes_implementation  # noqa: F401 (kernel and numpy runs)

from models.chain import SerialChain
from models.friction import JointFriction
from ocp.timing import (
    JointAccelerationLimit,
    JointVelocityLimit,
    LimitBase,
    TimingInfeasibleError,
    parametrize,
    time_optimal,
    time_optimal_nlp,
)
from ocp.timing.paths import FunctionPath, SplinePath
from solvers.errors import DimensionError, InvalidInputError


def line(q0: np.ndarray, q1: np.ndarray) -> FunctionPath:
    dq = ca.DM(q1 - q0)
    return FunctionPath(lambda s: ca.DM(q0) + s * dq, q0.size)


# ------------------------------------------------------------------------------------ paths
def test_spline_path_matches_scipy_and_casadi_form():
    rng = np.random.default_rng(3)
    w = rng.uniform(-1, 1, (6, 4))
    path = SplinePath.from_waypoints(w, s="chord", bc="clamped")
    ref = CubicSpline(path.s_knots, w, bc_type="clamped")
    s = np.linspace(0, 1, 37)
    for k in range(3):
        np.testing.assert_allclose(path.derivative(s, k), ref(s, k), atol=1e-12)
    fn = path.casadi_function()
    for si in (0.0, 0.13, 0.5, 0.999, 1.0):
        for k in range(3):
            np.testing.assert_allclose(np.array(fn(si)[k]).ravel(), ref(si, k), atol=1e-10)
    np.testing.assert_allclose(path.dq(0.0), 0.0, atol=1e-14)     # clamped ends


def test_function_path_derivatives_by_ad_against_finite_differences():
    path = FunctionPath(lambda s: ca.vertcat(ca.sin(3 * s), s ** 3, ca.exp(-s)), 3)
    s, h = 0.37, 1e-5
    fd1 = (path.q(s + h) - path.q(s - h)) / (2 * h)
    fd2 = (path.q(s + h) - 2 * path.q(s) + path.q(s - h)) / h ** 2
    np.testing.assert_allclose(path.dq(s), fd1, rtol=1e-8)
    np.testing.assert_allclose(path.ddq(s), fd2, rtol=1e-4)
    np.testing.assert_allclose(path.dq(np.array([s, s])), np.vstack([fd1, fd1]), rtol=1e-8)


def test_path_input_errors():
    with pytest.raises(DimensionError):
        SplinePath([0, 1, 2], np.zeros((2, 3)))
    with pytest.raises(InvalidInputError):
        SplinePath([0, 1, 1], np.zeros((3, 2)))
    with pytest.raises(InvalidInputError):
        SplinePath.from_waypoints(np.zeros((3, 2)), bc="periodic")


# ------------------------------------------------------------------------------------ closed form
def test_straight_line_velocity_only_duration():
    # only velocity limits: the path speed jumps to sdot_max = min_j vmax_j / |dq_j| within the
    # first interval and stops within the last; with constant sddot per interval those two
    # intervals take 2 ds / sdot_max each, so T = (N + 1) ds / sdot_max exactly (N intervals),
    # and T -> max_j |dq_j| / vmax_j (the constant-speed time) as N grows.
    q0 = np.array([0.1, -0.4, 0.3, 1.0, 0.0, -0.2])
    q1 = np.array([1.3, 0.2, -0.9, 0.4, 1.5, 0.6])
    vmax = np.array([1.0, 1.5, 2.0, 1.0, 2.5, 3.0])
    t_const = np.max(np.abs(q1 - q0) / vmax)
    for n_points in (51, 401):
        res = parametrize(line(q0, q1), qd_max=vmax, grid=np.linspace(0, 1, n_points))
        n_int = n_points - 1
        assert res.duration == pytest.approx(t_const * (n_int + 2) / n_int, rel=1e-6)
        assert res.worst_ratio <= 1 + 1e-6
    s, sdmax = res.velocity_limit_curve()
    np.testing.assert_allclose(sdmax, 1 / t_const, rtol=1e-6)


@pytest.mark.parametrize("vscale", [1.0, 100.0])
def test_straight_line_trapezoid_and_triangle(vscale):
    # path-coordinate limits: sdot <= V = min vmax/|dq|, sddot <= A = min amax/|dq|.
    # A = 1, V = 0.5: trapezoid T = 1/V + V/A = 2.5, switching at s = 0.125 and 0.875 (grid
    # nodes for 8k intervals). Without effective velocity limit (vscale 100): triangle,
    # T = 2 sqrt(1/A) = 2, switching at s = 0.5.
    q0 = np.zeros(3)
    dq = np.array([0.8, -0.4, 0.2])
    amax = np.abs(dq) * np.array([1.0, 3.0, 2.0])          # min over joints: A = 1
    vmax = np.abs(dq) * np.array([0.5, 0.9, 0.7]) * vscale  # V = 0.5 (or 50)
    res = parametrize(line(q0, q0 + dq), qd_max=vmax, qdd_max=amax, grid=np.linspace(0, 1, 161))
    expected = 2.5 if vscale == 1.0 else 2.0
    assert res.duration == pytest.approx(expected, rel=1e-6)
    # the profile: peak path speed V (or sqrt(A) at the middle), |sddot| = A while accelerating
    assert np.max(res.sd) == pytest.approx(0.5 if vscale == 1.0 else 1.0, rel=1e-6)
    assert np.max(np.abs(res.sdd)) == pytest.approx(1.0, rel=1e-6)
    t = np.linspace(0, res.duration, 3001)
    _, qd, qdd = res.joints(t)
    assert np.max(np.abs(qdd) / amax) <= 1 + 1e-6
    assert np.max(np.abs(qd) / vmax) <= 1 + 1e-6


def test_straight_line_from_a_moving_start():
    # sddot <= A = 1, start at sdot = v0 = 1, stop at s = 1: accelerate to v_p, then brake;
    # v_p^2 - v0^2 = 2 A s1 and v_p^2 = 2 A (1 - s1) give v_p^2 = 1.5, s1 = 0.25 (a node of
    # a uniform grid of 4k intervals), T = (v_p - v0) / A + v_p / A = 2 sqrt(1.5) - 1
    q0, dq = np.zeros(2), np.array([0.5, -0.25])
    amax = np.abs(dq) * np.array([1.0, 2.0])
    res = parametrize(line(q0, q0 + dq), qdd_max=amax, grid=np.linspace(0, 1, 201),
                      sd_start=1.0)
    assert res.sd[0] == pytest.approx(1.0, rel=1e-9)
    assert res.duration == pytest.approx(2 * np.sqrt(1.5) - 1, rel=1e-6)


# ------------------------------------------------------------------------------------ limits hold
def toppra_plain(path_w, vmax, amax, n_points, disc):
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    s = np.linspace(0, 1, path_w.shape[0])
    path = ta.SplineInterpolator(s, path_w, bc_type="clamped")
    pv = constraint.JointVelocityConstraint(np.vstack([-vmax, vmax]).T)
    pa = constraint.JointAccelerationConstraint(np.vstack([-amax, amax]).T,
                                                discretization_scheme=disc)
    inst = algo.TOPPRA([pv, pa], path, gridpoints=np.linspace(0, 1, n_points),
                       solver_wrapper="seidel", parametrizer="ParametrizeConstAccel")
    traj = inst.compute_trajectory(0, 0)
    t = np.linspace(0, traj.duration, 20000)
    return traj.duration, max(np.max(np.abs(traj(t, 1)) / vmax),
                              np.max(np.abs(traj(t, 2)) / amax))


@pytest.mark.parametrize("seed,n_points", [(0, 100), (1, 150), (2, 400)])
def test_limits_never_exceeded_on_random_paths(seed, n_points):
    import toppra.constraint as constraint

    rng = np.random.default_rng(seed)
    w = rng.uniform(-1.5, 1.5, (5, 6))
    vmax = rng.uniform(1.0, 3.0, 6)
    amax = rng.uniform(3.0, 9.0, 6)
    res = parametrize(SplinePath.from_waypoints(w, bc="clamped"), qd_max=vmax, qdd_max=amax,
                      grid=np.linspace(0, 1, n_points))
    # independent check: 20000 uniform times, q(s(t)) differentiated by the chain rule here
    t = np.linspace(0, res.duration, 20000)
    s, sd, sdd = res.sample(t)
    ref = CubicSpline(np.linspace(0, 1, 5), w, bc_type="clamped")
    qd = ref(s, 1) * sd[:, None]
    qdd = ref(s, 1) * sdd[:, None] + ref(s, 2) * sd[:, None] ** 2
    assert np.max(np.abs(qd) / vmax) <= 1 + 1e-6
    assert np.max(np.abs(qdd) / amax) <= 1 + 1e-6
    # plain toppra on the same grid (its own duration, an outside reference): we stay within
    # 1 % of it (toppra's limits themselves are reported by benchmarks/timing.py, not here)
    t_int, _ = toppra_plain(w, vmax, amax, n_points, constraint.DiscretizationType.Interpolation)
    assert abs(res.duration / t_int - 1) < 0.01
    assert res.time_scale - 1 < 1e-3          # the final correction costs < 0.1 %
    # the profile stays under the maximum velocity curve
    s_g, sd_max = res.velocity_limit_curve()
    assert np.all(res.sd <= sd_max * (1 + 1e-6) + 1e-9)


def test_p3_duration_matches_verscheure_nlp_within_discretisation_error():
    # two independent methods on the P3 path: reachability (ours) and IPOPT on the convex
    # b = sdot^2 program (collocation at the grid points). Their gap is the discretisation
    # error, O(1/N): it must shrink with the grid and be small on the fine grid.
    path = SplinePath.from_waypoints(P3_WAYPOINTS, bc="clamped")
    gaps = []
    for n_points in (250, 1000):
        ours = parametrize(path, qd_max=P3_VMAX, qdd_max=P3_AMAX,
                           grid=np.linspace(0, 1, n_points)).duration
        nlp = time_optimal_nlp(path, qd_max=P3_VMAX, qdd_max=P3_AMAX,
                               grid=np.linspace(0, 1, n_points))
        gaps.append(ours / nlp["duration"] - 1)
    assert 0 <= gaps[1] < 3e-3
    assert gaps[1] < 0.5 * gaps[0]


# ------------------------------------------------------------------------------------ dynamics
def two_link(friction=None):
    rows = [(0.5, 0.0, 0.0), (0.4, 0.0, 0.0)]
    inertias = np.array([np.diag([0.01, 0.03, 0.03]), np.diag([0.01, 0.02, 0.02])])
    # the arm moves in the vertical x-z plane: base rotated so the joint axes are horizontal
    base = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float)
    return SerialChain.from_dh(rows, masses=[2.0, 1.5], coms=[[-0.25, 0, 0], [-0.2, 0, 0]],
                               inertias=inertias, base=base, friction=friction,
                               tau_max=[40.0, 15.0], qd_max=[3.0, 4.0], name="two_link")


def inverse_dynamics(chain, q, qd, qdd, friction):
    tau = chain.batch("rnea", q, qd, qdd)
    if friction:
        tau = tau + chain.batch("friction", qd)
    return tau


@pytest.mark.parametrize("with_friction", [False, True])
def test_torque_limits_hold_by_rnea(with_friction):
    fr = [JointFriction.from_gammas([0.8, 50.0, 2.0, 1.2, 100.0, 0.6]),
          JointFriction.coulomb_viscous(0.5, 0.3)] if with_friction else None
    chain = two_link(fr)
    w = np.array([[-0.3, 0.4], [0.6, -0.8], [1.4, 0.5], [0.9, 1.2]])
    path = SplinePath.from_waypoints(w)
    res = parametrize(path, chain=chain, qd_max=chain.qd_max, tau_max=chain.tau_max, grid=150)
    t = np.linspace(0, res.duration, 6000)
    q, qd, qdd = res.joints(t)
    tau = inverse_dynamics(chain, q, qd, qdd, with_friction)
    assert np.max(np.abs(tau) / chain.tau_max) <= 1 + 1e-6
    assert np.max(np.abs(qd) / chain.qd_max) <= 1 + 1e-6
    # the torque limit binds somewhere (else this would test nothing)
    assert np.max(np.abs(tau) / chain.tau_max) > 0.99
    np.testing.assert_allclose(res.torques(t), tau, atol=1e-8)
    if with_friction:
        plain = parametrize(path, chain=chain, qd_max=chain.qd_max, tau_max=chain.tau_max,
                            grid=150, friction=False)
        # friction brakes as well as it resists, so the duration may go either way; but the
        # frictionless profile violates the limits once friction is present
        tp = np.linspace(0, plain.duration, 6000)
        tau_p = inverse_dynamics(chain, *plain.joints(tp), True)
        assert np.max(np.abs(tau_p) / chain.tau_max) > 1.01


def test_ee_speed_limit_holds():
    chain = two_link()
    w = np.array([[-0.3, 0.4], [0.6, -0.8], [1.4, 0.5]])
    res = parametrize(SplinePath.from_waypoints(w), chain=chain, qd_max=chain.qd_max,
                      ee_speed_max=0.8, grid=120)
    t = np.linspace(0, res.duration, 4000)
    q, qd, _ = res.joints(t)
    v = np.array([chain.jacobian(qi)[:3] @ qdi for qi, qdi in zip(q, qd)])
    speed = np.linalg.norm(v, axis=1)
    assert np.max(speed) <= 0.8 * (1 + 1e-6)
    assert np.max(speed) > 0.8 * 0.999


def test_infeasible_torque_names_point_and_limit():
    chain = two_link()
    # holding the stretched arm horizontal needs about 2*9.81*0.25 + 1.5*9.81*0.7 = 15.2 N m
    # at joint 0: a 10 N m limit fails at the first grid point
    w = np.array([[0.0, 0.0], [0.3, 0.2]])
    with pytest.raises(TimingInfeasibleError) as info:
        parametrize(SplinePath.from_waypoints(w), chain=chain, tau_max=[10.0, 15.0], grid=50)
    err = info.value
    assert err.index == 0 and err.s == 0.0
    assert err.kind == "torque" and err.joint == 0 and err.limit == 10.0
    assert "joint 0" in str(err) and "s = 0" in str(err)


def test_infeasible_mid_path_names_the_first_overloaded_point():
    # a 1 m, 1 kg rod swinging from 0.2 to 1.4 rad off the vertical: gravity torque
    # 4.905 sin q exceeds a 4 N m limit from q* = asin(4 / 4.905) on, i.e. from
    # s* = (q* - 0.2) / 1.2. Decelerating can carry it a little way in, never through.
    from models.robots import planar

    chain = planar(1, lengths=[1.0], masses=[1.0])
    path = FunctionPath(lambda s: 0.2 + 1.2 * s, 1)
    grid = np.linspace(0, 1, 101)
    with pytest.raises(TimingInfeasibleError) as info:
        parametrize(path, chain=chain, tau_max=[4.0], grid=grid)
    s_star = (np.arcsin(4.0 / (9.81 * 0.5)) - 0.2) / 1.2
    err = info.value
    assert err.index == int(np.flatnonzero(grid >= s_star)[0])
    assert err.kind == "torque" and err.joint == 0 and err.limit == 4.0
    assert f"s = {grid[err.index]:.6g}" in str(err)
    # a 5 N m limit holds the rod everywhere: feasible
    res = parametrize(path, chain=chain, tau_max=[5.0], grid=grid)
    assert res.worst_ratio <= 1 + 1e-6


def test_timing_input_errors():
    path = SplinePath.from_waypoints(P3_WAYPOINTS, bc="clamped")
    with pytest.raises(DimensionError):
        parametrize(path, qd_max=np.ones(5))
    with pytest.raises(InvalidInputError):
        parametrize(path)
    with pytest.raises(InvalidInputError):
        parametrize(path, tau_max=np.ones(6))
    with pytest.raises(InvalidInputError):
        parametrize(path, qd_max=-np.ones(6))
    # limit objects: made for another joint count, not a limit, two limits of one name
    with pytest.raises(DimensionError):
        parametrize(path, [JointVelocityLimit(np.ones(5))])
    with pytest.raises(InvalidInputError):
        parametrize(path, [np.ones(6)])
    with pytest.raises(InvalidInputError):
        parametrize(path, [JointVelocityLimit(np.ones(6))], qd_max=np.ones(6))


def test_time_optimal_trajectory_matches_the_bang_bang_closed_form():
    # rest to rest along a straight line under joint acceleration limits only: the path
    # acceleration bound is A = min_j amax_j / |dq_j| = 1, so the time-optimal motion is
    # bang-bang, s(t) = t^2 / 2 up to t = 1 (s = 0.5, a node of the grid), then
    # s = 1 - (2 - t)^2 / 2, T = 2. States (q, q̇) and q̈ (the controls without a chain) at
    # every output sample against that closed form; the tolerance 1e-6 is the correction's
    # (a slow-down by at most 1 + tol, tol = 1e-6, and limits met to 1e-6 relative).
    q0, dq = np.array([0.3, -0.2]), np.array([0.8, -0.4])
    amax = np.abs(dq) * np.array([1.0, 3.0])
    traj = time_optimal(line(q0, q0 + dq), qdd_max=amax, grid=np.linspace(0, 1, 161),
                        samples_per_interval=3)
    assert traj.final_time == pytest.approx(2.0, rel=1e-6)
    t = traj.t
    s = np.where(t <= 1, t ** 2 / 2, 1 - (2 - t) ** 2 / 2)
    sd = np.where(t <= 1, t, 2 - t)
    np.testing.assert_allclose(traj.x[:, :2], q0 + s[:, None] * dq, atol=1e-6)
    np.testing.assert_allclose(traj.x[:, 2:], sd[:, None] * dq, atol=1e-6)
    away = np.abs(t - 1) > 1e-3                      # q̈ switches sign at t = 1
    np.testing.assert_allclose(traj.extras["qdd"][away],
                               np.where(t[away] < 1, 1.0, -1.0)[:, None] * dq, atol=1e-6)
    np.testing.assert_allclose(traj.u, traj.extras["qdd"], atol=0)


def test_time_optimal_torques_reproduce_the_states_by_forward_dynamics():
    chain = two_link()
    w = np.array([[-0.3, 0.4], [0.6, -0.8], [1.4, 0.5]])
    path = SplinePath.from_waypoints(w)
    # re-simulating the torques through the chain's forward dynamics (CVODES, an outside
    # integration) reproduces the states interval by interval at the default tolerance
    # (1e-3 of each state's peak), and the torque and speed bounds hold. The torques are
    # linear between the output samples: the state error of an interval is O(h^3), so
    # doubling the samples must cut it by about 8 (at least 4 asserted)
    devs = []
    for spi in (3, 6):
        traj = time_optimal(path, chain=chain, qd_max=chain.qd_max, tau_max=chain.tau_max,
                            grid=120, samples_per_interval=spi)
        assert traj.x.shape == (traj.t.size, 4) and traj.u.shape == (traj.t.size, 2)
        rep = traj.validate(restart=True)
        assert rep.ok, rep
        devs.append(np.max(rep.max_rel_deviation))
    assert devs[1] < devs[0] / 4


def test_duration_matches_a_path_coordinate_ocp_by_orthogonal_collocation():
    # the same problem stated for ocp.OCP with the path coordinate as the independent
    # variable: state (b = sdot^2, t), control a = sddot, db/ds = 2 a, dt/ds = 1 / sqrt(b),
    # minimise t(1); solved by Legendre collocation (degree 3) and IPOPT. Its duration and
    # ours (fine uniform grid, and the default grid of 200 points) agree to the discretisation.
    from models.model import Model
    from ocp.problem import OCP
    from ocp.solve import solve
    from ocp.transcription import Collocation

    rng = np.random.default_rng(4)
    w = rng.uniform(-1.5, 1.5, (5, 6))
    vmax, amax = rng.uniform(1, 3, 6), rng.uniform(3, 9, 6)
    # clamped (written when it was the default; the 3e-3 below is the OCP's node-only
    # constraint error on this path: on the not-a-knot path it is 1.9 % at 60 intervals)
    path = SplinePath.from_waypoints(w, bc="clamped")
    fine = parametrize(path, qd_max=vmax, qdd_max=amax, grid=np.linspace(0, 1, 2000))
    default = parametrize(path, qd_max=vmax, qdd_max=amax)
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u")
    model = Model.from_expressions(
        "path_coordinate", x, u, ca.vertcat(2 * u, 1 / ca.sqrt(ca.fmax(x[0], 0) + 1e-12)),
        state_names=["b", "t"], control_names=["a"], x_lb=[0, 0], x_ub=[np.inf, np.inf])
    n_int = 60
    ocp = OCP(model, n_int, 1.0)
    ocp.terminal_cost(ocp.x[1])
    ocp.initial_state([0, 0])
    ocp.boundary_constraint(ocp.xf[0], 0, 0)
    _, dq, ddq = path.casadi_function()(ocp.t)
    ocp.path_constraint(dq ** 2 * ocp.x[0] / ca.DM(vmax ** 2), -np.inf, 1)
    ocp.path_constraint((dq * ocp.u + ddq * ocp.x[0]) / ca.DM(amax), -1, 1)
    sg = np.linspace(0, 1, n_int + 1)
    b = np.interp(sg, fine.grid, fine.sd ** 2)
    ocp.guess(x=np.column_stack([b, np.interp(sg, fine.grid, fine.t)]),
              u=np.gradient(b, sg)[:, None] / 2)
    traj = solve(ocp, Collocation(3, "legendre", control="collocated"), refine=False)
    assert traj.converged
    t_ocp = traj.x[-1, 1]
    assert fine.duration == pytest.approx(t_ocp, rel=3e-3)
    assert default.duration == pytest.approx(t_ocp, rel=1e-2)   # within 1 % of the optimum


# ------------------------------------------------------------------------------------ new limits
class ScaledJointSpeed(LimitBase):
    """|gain * q̇_j| <= limit for one joint: a limit written in the test, one class."""

    name = "scaled_speed"
    unit = "rad/s"
    order = 1

    def __init__(self, joint: int, gain: float, limit: float) -> None:
        self.joints = np.array([joint])
        self.bound = np.array([limit])
        self.gain = gain

    def rows(self, samples):
        v2 = (self.gain * samples.dq[..., self.joints]) ** 2        # (gain q'_j)^2 x <= limit^2
        zero = np.zeros_like(v2)
        return zero, v2, zero, np.array([-np.inf]), self.bound ** 2

    def normalized(self, samples, x, u):
        sd = np.sqrt(np.maximum(x, 0.0))[..., None]
        return self.gain * samples.dq[..., self.joints] * sd / self.bound


class ToolAcceleration(LimitBase):
    """|p̈_k| <= a_max on the tool's x and z axes (m/s^2): p̈ = J_v q' s̈ + (J_v q'' + J̇ q') ṡ²,
    affine in (s̈, ṡ²), from the chain's Jacobian and J̇ q̇."""

    name = "tool_acceleration"
    unit = "m/s^2"
    order = 2

    def __init__(self, chain, a_max: float) -> None:
        self.chain = chain
        self.n = chain.n
        self.axes = [0, 2]
        self.joints = np.array([-1, -1])
        self.bound = np.array([a_max, a_max])
        q, dq, ddq = ca.SX.sym("q", chain.n), ca.SX.sym("dq", chain.n), ca.SX.sym("ddq", chain.n)
        jv = chain.jacobian(q)[:3, :]
        self._fn = ca.Function("tool_terms", [q, dq, ddq],
                               [jv @ dq, jv @ ddq + chain.jdot_qdot(q, dq)[:3]])

    def _terms(self, samples):
        n = self.n
        out = self._fn.map(samples.s.size)(samples.q.reshape(-1, n).T,
                                           samples.dq.reshape(-1, n).T,
                                           samples.ddq.reshape(-1, n).T)
        return [np.asarray(o.full()).T.reshape(*samples.shape, 3)[..., self.axes] for o in out]

    def rows(self, samples):
        p1, p2 = self._terms(samples)
        return p1, p2, np.zeros_like(p1), -self.bound, self.bound

    def normalized(self, samples, x, u):
        p1, p2 = self._terms(samples)
        return (p1 * u[..., None] + p2 * x[..., None]) / self.bound


def test_a_limit_defined_here_gives_the_closed_form_trapezoid():
    # |2 q̇_1| <= 0.4 on a straight line with dq_1 = -0.4: path speed bound V = 0.4 / (2 * 0.4)
    # = 0.5; the joint acceleration limits give A = 1 (as in the trapezoid test above):
    # T = 1 / V + V / A = 2.5, switching at s = 0.125 and 0.875 (grid nodes)
    q0, dq = np.zeros(3), np.array([0.8, -0.4, 0.2])
    amax = np.abs(dq) * np.array([1.0, 3.0, 2.0])
    res = parametrize(line(q0, q0 + dq), [ScaledJointSpeed(1, 2.0, 0.4),
                                          JointAccelerationLimit(amax)],
                      grid=np.linspace(0, 1, 161))
    assert res.duration == pytest.approx(2.5, rel=1e-6)
    assert set(res.ratios) == {"scaled_speed", "acceleration"}
    t = np.linspace(0, res.duration, 4001)
    _, qd, qdd = res.joints(t)
    assert np.max(np.abs(2.0 * qd[:, 1])) == pytest.approx(0.4, rel=1e-6)   # it binds
    assert np.max(np.abs(qdd) / amax) <= 1 + 1e-6


def test_a_tool_acceleration_limit_holds_by_finite_differences_of_the_tool_position():
    chain = two_link()
    w = np.array([[-0.3, 0.4], [0.6, -0.8], [1.4, 0.5]])
    a_max = 3.0
    res = parametrize(SplinePath.from_waypoints(w),
                      [JointVelocityLimit(chain.qd_max), ToolAcceleration(chain, a_max)],
                      grid=120)
    assert res.chain is chain and "tool_acceleration" in res.ratios
    # independent: the tool position by forward kinematics at uniform times, differentiated
    # twice by central differences. p is C1 with p̈ jumping at grid times, so a difference
    # across a jump is a mean of the two sides and stays within the bound; the truncation
    # error h^2 |p''''| / 12 (h ~ 1e-4 s) and the rounding 4 eps |p| / h^2 are below 1e-5.
    t = np.linspace(0, res.duration, 20001)
    h = t[1] - t[0]
    p = chain.batch("fk", res.joints(t)[0])[:, :3, 3]
    acc = (p[2:] - 2 * p[1:-1] + p[:-2]) / h ** 2
    worst = np.max(np.abs(acc[:, [0, 2]])) / a_max
    assert worst <= 1 + 1e-5
    assert worst > 0.999                                  # the limit binds
    np.testing.assert_allclose(acc[:, 1], 0.0, atol=1e-6)  # planar: no y motion


def test_parametrize_imports_neither_matplotlib_nor_all_of_toppra():
    # toppra's package __init__ imports matplotlib.pyplot; parametrize loads only the parts
    # it uses. A later ``import toppra`` still gives the whole package.
    code = ("import sys, numpy as np; from ocp import SplinePath, parametrize; "
            "p = SplinePath.from_waypoints(np.array([[0.0, 0.3], [0.8, -0.2], [1.5, 0.4]])); "
            "r = parametrize(p, qd_max=[2.0, 2.0], qdd_max=[5.0, 5.0], grid=30); "
            "print('matplotlib' in sys.modules); import toppra; "
            "print(hasattr(toppra, 'SplineInterpolator') and hasattr(toppra, 'algorithm'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.split() == ["False", "True"]


@pytest.mark.parametrize("bad", ["x", {"a": 1}, ca.SX.sym("z"), [[1.0, "b"]]])
def test_limits_that_are_not_numbers_get_the_toolboxs_error(bad):
    # a string, a dict, a CasADi symbol or a ragged list as a joint limit is refused by name
    path = SplinePath.from_waypoints(P3_WAYPOINTS[:3, :2], bc="not-a-knot")
    with pytest.raises(InvalidInputError, match="qd_max"):
        parametrize(path, qd_max=bad, qdd_max=2.0, grid=30)
    from ocp.timing import parametrize_jerk
    with pytest.raises(InvalidInputError, match="qddd_max"):
        parametrize_jerk(path, qd_max=1.0, qdd_max=2.0, qddd_max=bad, grid=30)
