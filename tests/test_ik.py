"""ocp.ik: task Jacobians by finite differences, rotations against scipy, IK on the UR5 and the
Panda (targets by forward kinematics, poses checked with Pinocchio), strict priority, limits,
trajectory control against the linear error dynamics, Cartesian paths."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from models.robots import panda, ur5
from ocp.ik import (
    ComTask,
    FrameTask,
    JointLimitTask,
    JointVelocityTask,
    ManipulabilityTask,
    OrientationTask,
    PositionTask,
    PostureTask,
    RelativePoseTask,
    TaskStack,
    cartesian_path,
    differential_ik,
    random_configuration,
    rotation_log,
    solve_ik,
    track_trajectory,
)
from ocp.ik.tasks import rotvec_rate_inverse_body
from solvers.errors import DimensionError, InvalidInputError

PANDA_URDF = None
try:
    import pinocchio as pin

    _root = Path(pin.__file__).resolve().parents[4] / "share" / "example-robot-data" / "robots"
    _urdf = _root / "panda_description" / "urdf" / "panda.urdf"
    if _urdf.exists():
        PANDA_URDF = _urdf
except ImportError:  # pragma: no cover
    pin = None


@pytest.fixture(scope="module")
def ur5_chain():
    return ur5()


@pytest.fixture(scope="module")
def panda_chain():
    return panda()


@pytest.fixture(scope="module")
def pin_panda():
    """Pinocchio's Panda from the example-robot-data URDF, fingers locked (7 joints)."""
    assert PANDA_URDF is not None, "example-robot-data's panda.urdf not found"
    full = pin.buildModelFromUrdf(str(PANDA_URDF))
    locked = [full.getJointId("panda_finger_joint1"), full.getJointId("panda_finger_joint2")]
    model = pin.buildReducedModel(full, locked, pin.neutral(full))
    return model, model.createData(), model.getFrameId("panda_link8")


def _pin_pose(pp, q):
    model, data, fid = pp
    pin.framesForwardKinematics(model, data, np.asarray(q, dtype=float))
    return data.oMf[fid].homogeneous.copy()


def _pose_error(T, Ts):
    dp = np.abs(Ts[:3, 3] - T[:3, 3]).max()
    dr = np.linalg.norm(Rotation.from_matrix(Ts[:3, :3] @ T[:3, :3].T).as_rotvec())
    return max(dp, dr)


# ---------------------------------------------------------------------- rotations
def test_rotation_log_matches_scipy():
    rng = np.random.default_rng(0)
    rots = list(Rotation.random(200, random_state=1).as_matrix())
    for ang in (0.0, 1e-9, 1e-5, np.pi - 1e-3, np.pi - 1e-6, np.pi):
        axis = rng.standard_normal(3)
        rots.append(Rotation.from_rotvec(ang * axis / np.linalg.norm(axis)).as_matrix())
    for R in rots:
        ref = Rotation.from_matrix(R).as_rotvec()
        got = rotation_log(R)
        if np.linalg.norm(ref) > np.pi - 1e-5:  # ±axis at π: compare the rotations
            np.testing.assert_allclose(Rotation.from_rotvec(got).as_matrix(), R, atol=1e-8)
        else:
            np.testing.assert_allclose(got, ref, atol=1e-10)


def test_rotation_log_agrees_with_models_spatial():
    from models.spatial import rotation_error

    for R in Rotation.random(20, random_state=2).as_matrix():
        Rs = Rotation.random(random_state=3).as_matrix()
        np.testing.assert_allclose(rotation_log(Rs @ R.T), rotation_error(Rs, R), atol=1e-12)


def test_rotvec_rate_inverse_by_finite_differences():
    # C(t) = exp(φ) exp(t [ω]x)  (body angular velocity ω)  =>  dφ/dt = E⁻¹(φ) ω
    rng = np.random.default_rng(4)
    for _ in range(10):
        phi = rng.uniform(-1, 1, 3) * 1.2
        w = rng.standard_normal(3)
        h = 1e-6
        R0 = Rotation.from_rotvec(phi)
        fd = (rotation_log((R0 * Rotation.from_rotvec(h * w)).as_matrix())
              - rotation_log((R0 * Rotation.from_rotvec(-h * w)).as_matrix())) / (2 * h)
        np.testing.assert_allclose(rotvec_rate_inverse_body(phi) @ w, fd, atol=1e-7)


# ---------------------------------------------------------------------- task Jacobians
def _fd_check(stack, task, q, h=1e-6, atol=1e-6):
    """Equality task rows A, b=e (gain 1, no feed-forward): e(q + dq) ≈ e(q) - A dq."""
    A, _ = task.rows(q, stack.kinematics(q), 1.0)
    A = A.copy()
    fd = np.zeros_like(A)
    for i in range(stack.n):
        d = np.zeros(stack.n)
        d[i] = h
        ep = task.error(q + d, stack.kinematics(q + d)).copy()
        em = task.error(q - d, stack.kinematics(q - d)).copy()
        fd[:, i] = -(ep - em) / (2 * h)
    np.testing.assert_allclose(A, fd, atol=atol)


def test_task_jacobians_by_finite_differences(panda_chain):
    rng = np.random.default_rng(5)
    c = panda_chain
    offset = np.eye(4)
    offset[:3, :3] = Rotation.from_rotvec([0.1, -0.2, 0.3]).as_matrix()
    offset[:3, 3] = [0.02, -0.05, 0.1]
    far = np.eye(4)
    far[:3, :3] = Rotation.from_rotvec([0.5, 1.0, -1.2]).as_matrix()
    tasks = [FrameTask(c.fk(random_configuration(c, rng))),
             FrameTask(far, frame=4, offset=offset),
             PositionTask([0.3, 0.2, 0.5], frame=5), OrientationTask(far[:3, :3]),
             RelativePoseTask(far, 3, None), RelativePoseTask(far, None, 2),
             ComTask([0.1, 0.0, 0.5]), PostureTask(np.zeros(7))]
    stack = TaskStack(c, [tasks])
    for _ in range(3):
        q = random_configuration(c, rng)
        for t in tasks:
            _fd_check(stack, t, q)


def test_kinematics_match_pinocchio(panda_chain, pin_panda):
    rng = np.random.default_rng(6)
    task = FrameTask(np.eye(4))
    stack = TaskStack(panda_chain, [task])
    model, data, fid = pin_panda
    for _ in range(5):
        q = random_configuration(panda_chain, rng)
        T, J = task.pose(stack.kinematics(q))
        np.testing.assert_allclose(T, _pin_pose(pin_panda, q), atol=1e-12)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        Jp = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(J, Jp, atol=1e-12)


def test_manipulability_gradient_by_finite_differences(ur5_chain, panda_chain):
    rng = np.random.default_rng(7)
    for c in (ur5_chain, panda_chain):
        task = ManipulabilityTask()
        stack = TaskStack(c, [task])
        for _ in range(3):
            q = random_configuration(c, rng)
            w, g = task.value_and_gradient(stack.kinematics(q))
            J = c.jacobian(q)
            assert w == pytest.approx(np.sqrt(np.linalg.det(J @ J.T)), rel=1e-10)
            fd = np.zeros(c.n)
            for i in range(c.n):
                d = np.zeros(c.n)
                d[i] = 1e-6
                wp = task.value_and_gradient(stack.kinematics(q + d))[0]
                wm = task.value_and_gradient(stack.kinematics(q - d))[0]
                fd[i] = (wp - wm) / 2e-6
            np.testing.assert_allclose(g, fd, atol=1e-7)


# ---------------------------------------------------------------------- iterative IK
def _ik_success(chain, n_targets, seed, check_pose):
    rng = np.random.default_rng(seed)
    mid = 0.5 * (np.clip(chain.q_min, -np.pi, np.pi) + np.clip(chain.q_max, -np.pi, np.pi))
    task = FrameTask(np.eye(4))
    stack = TaskStack(chain, [JointLimitTask(), task, PostureTask(mid)])
    ok = 0
    for _ in range(n_targets):
        Ts = chain.fk(random_configuration(chain, rng))
        task.target = Ts
        res = solve_ik(stack, None, tol=1e-10, seed=rng)
        assert np.all(res.q >= chain.q_min - 1e-9) and np.all(res.q <= chain.q_max + 1e-9)
        if res.converged:
            assert _pose_error(check_pose(res.q), Ts) < 1e-8
            ok += 1
    return ok / n_targets


def test_ik_ur5_random_targets(ur5_chain):
    rate = _ik_success(ur5_chain, 200, 10, ur5_chain.fk)
    assert rate >= 0.99


def test_ik_panda_random_targets(panda_chain, pin_panda):
    rate = _ik_success(panda_chain, 200, 11, lambda q: _pin_pose(pin_panda, q))
    assert rate >= 0.99


@pytest.mark.slow
def test_ik_panda_random_targets_large(panda_chain, pin_panda):
    rate = _ik_success(panda_chain, 1000, 12, lambda q: _pin_pose(pin_panda, q))
    assert rate >= 0.99


def test_ik_from_given_start_reports_levels(panda_chain):
    rng = np.random.default_rng(13)
    q_true = random_configuration(panda_chain, rng)
    task = FrameTask(panda_chain.fk(q_true))
    stack = TaskStack(panda_chain, [JointLimitTask(), task])
    q0 = np.clip(q_true + 0.2, panda_chain.q_min, panda_chain.q_max)
    res = solve_ik(stack, q0, restarts=0)
    assert res.converged and res.restarts == 0
    assert res.level_errors.shape == (2,) and res.level_errors[1] < 1e-10
    assert res.history[0] > res.history[-1]


# ---------------------------------------------------------------------- priorities
def test_posture_does_not_disturb_pose_differential(panda_chain):
    rng = np.random.default_rng(14)
    c = panda_chain
    for _ in range(20):
        q = random_configuration(c, rng, margin=0.2)
        task = FrameTask(c.fk(random_configuration(c, rng)), gain=0.5)
        lim = JointLimitTask()
        with_posture = TaskStack(c, [lim, task, PostureTask(np.zeros(7))])
        without = TaskStack(c, [lim, task])
        a = differential_ik(with_posture, q, 0.01, damping=0.0)
        b = differential_ik(without, q, 0.01, damping=0.0)
        assert a.residuals[1] == pytest.approx(b.residuals[1], abs=1e-9)
        # a weighted (equal-priority) solution does disturb it
        A, rhs = task.rows(q, with_posture.kinematics(q), 0.01)
        dq_w = np.linalg.lstsq(np.vstack([A, np.eye(7)]),
                               np.concatenate([rhs, 0.5 * -q]), rcond=None)[0]
        assert np.linalg.norm(A @ dq_w - rhs) > b.residuals[1] + 1e-6


def test_posture_optimal_on_self_motion_manifold(panda_chain, pin_panda):
    # iterative IK with a posture level: the pose is met, and the posture error cannot be
    # lowered without breaking the pose (checked with scipy's SLSQP and first-order KKT)
    rng = np.random.default_rng(15)
    c = panda_chain
    q_nom = 0.5 * (c.q_min + c.q_max)
    checked = 0
    for _ in range(4):
        Ts = c.fk(random_configuration(c, rng, margin=0.3))
        task = FrameTask(Ts)
        stack = TaskStack(c, [JointLimitTask(), task, PostureTask(q_nom)])
        res = solve_ik(stack, None, seed=rng, max_iter=300, step_tol=1e-10)
        assert res.converged
        q = res.q
        assert _pose_error(_pin_pose(pin_panda, q), Ts) < 1e-8
        if np.any(q <= c.q_min + 1e-6) or np.any(q >= c.q_max - 1e-6):
            continue  # a limit is active: the unconstrained KKT check does not apply
        J = c.jacobian(q)
        N = np.eye(7) - np.linalg.pinv(J) @ J
        assert np.linalg.norm(N @ (q - q_nom)) < 1e-6

        def cons(x, Ts=Ts):
            T = _pin_pose(pin_panda, x)
            return np.concatenate([T[:3, 3] - Ts[:3, 3],
                                   Rotation.from_matrix(T[:3, :3] @ Ts[:3, :3].T).as_rotvec()])

        opt = minimize(lambda x: np.sum((x - q_nom) ** 2), q, method="SLSQP",
                       constraints=[{"type": "eq", "fun": cons}],
                       bounds=list(zip(c.q_min, c.q_max)), options={"ftol": 1e-14})
        assert opt.fun >= np.sum((q - q_nom) ** 2) - 1e-6
        checked += 1
    assert checked >= 2


def test_velocity_and_position_limits_hold(panda_chain):
    rng = np.random.default_rng(16)
    c = panda_chain
    task = FrameTask(c.fk(random_configuration(c, rng)))
    stack = TaskStack(c, [[JointLimitTask(), JointVelocityTask()], task])
    dt = 0.01
    q = random_configuration(c, rng, margin=0.05)
    for _ in range(50):
        step = differential_ik(stack, q, dt)
        assert np.all(np.abs(step.qd) <= c.qd_max + 1e-9)
        q = q + step.dq
        assert np.all(q >= c.q_min - 1e-9) and np.all(q <= c.q_max + 1e-9)


def test_differential_methods_agree_on_equality_stacks(panda_chain):
    rng = np.random.default_rng(17)
    c = panda_chain
    q = random_configuration(c, rng)
    pos = PositionTask(c.fk(random_configuration(c, rng))[:3, 3])
    ori = OrientationTask(np.eye(3))
    stack = TaskStack(c, [pos, ori, PostureTask(np.zeros(7))])
    a = differential_ik(stack, q, 0.01, method="hqp", damping=0.0)
    b = differential_ik(stack, q, 0.01, method="nullspace", damping=0.0)
    np.testing.assert_allclose(a.qd, b.qd, atol=1e-8)
    w = differential_ik(stack, q, 0.01, method="weighted", damping=0.0,
                        level_weights=[1.0, 1e-6, 1e-12])
    np.testing.assert_allclose(w.qd, a.qd, atol=1e-3 * np.abs(a.qd).max())
    with pytest.raises(InvalidInputError, match="equality tasks only"):
        differential_ik(TaskStack(c, [JointLimitTask(), pos]), q, 0.01, method="nullspace")


def test_manipulability_maximised_in_null_space(panda_chain):
    c = panda_chain
    rng = np.random.default_rng(18)
    q = random_configuration(c, rng, margin=0.3)
    pose = FrameTask(c.fk(q))
    man = ManipulabilityTask(gain=0.05)
    stack = TaskStack(c, [JointLimitTask(), pose, man])
    w0 = man.value_and_gradient(stack.kinematics(q))[0]
    for _ in range(30):
        step = differential_ik(stack, q, 0.01)
        assert step.satisfied[:2] == [True, True]  # to first order the pose is untouched
        q = q + step.dq
    w1 = man.value_and_gradient(stack.kinematics(q))[0]
    assert w1 > w0
    # what remains is the second-order drift of the null-space motion, corrected each step
    assert _pose_error(c.fk(q), pose.target) < 1e-4


def test_manipulability_threshold_is_a_constraint(ur5_chain):
    # below w_min the step must raise w at the rate the row asks for (to first order)
    c = ur5_chain
    rng = np.random.default_rng(22)
    q = random_configuration(c, rng)
    man = ManipulabilityTask(mode="threshold", gain=0.5)
    stack = TaskStack(c, [man])
    w, grad = man.value_and_gradient(stack.kinematics(q))
    man.w_min = 2.0 * w
    pos = PositionTask(c.fk(q)[:3, 3])  # hold the position at low priority
    stack = TaskStack(c, [man, pos])
    step = differential_ik(stack, q, 0.01, damping=0.0)
    assert grad @ step.dq >= 0.5 * (2.0 * w - w) * (1 - 1e-9)
    assert step.satisfied[0]


def test_posture_subset_of_joints(panda_chain):
    c = panda_chain
    task = PostureTask([0.3, -0.2], joints=[1, 4])
    stack = TaskStack(c, [task])
    q = np.zeros(7)
    step = differential_ik(stack, q, 0.1, damping=0.0)
    expected = np.zeros(7)
    expected[[1, 4]] = [0.3, -0.2]
    np.testing.assert_allclose(step.dq, expected, atol=1e-12)


# ---------------------------------------------------------------------- conflicting levels
# Panda with joint 4 at 0.03 rad from its upper limit: the flange position p is reachable (it is
# the forward kinematics of Q_STRETCHED), the orientation R together with it is not.
Q_STRETCHED = np.array([1.075, 0.53, 1.092, -0.1, -2.114, 2.703, 0.147])
R_CONFLICT = Rotation.from_rotvec([0.092, 0.909, -1.811]).as_matrix()


def _angle(R, Rs):
    return float(np.linalg.norm(Rotation.from_matrix(Rs @ R.T).as_rotvec()))


@pytest.fixture(scope="module")
def best_orientation_with_position(panda_chain, pin_panda):
    """Independent reference: min over q of the angle between R_CONFLICT and the flange
    orientation subject to the flange position = p and the joint limits (scipy SLSQP on
    Pinocchio's kinematics, 12 random starts, the best kept)."""
    c = panda_chain
    p = _pin_pose(pin_panda, Q_STRETCHED)[:3, 3]
    rng = np.random.default_rng(5)
    best = np.inf
    for _ in range(12):
        opt = minimize(lambda x: _angle(_pin_pose(pin_panda, x)[:3, :3], R_CONFLICT) ** 2,
                       random_configuration(c, rng), method="SLSQP",
                       constraints=[{"type": "eq",
                                     "fun": lambda x: _pin_pose(pin_panda, x)[:3, 3] - p}],
                       bounds=list(zip(c.q_min, c.q_max)),
                       options={"ftol": 1e-12, "maxiter": 500})
        x = opt.x
        if opt.success and np.abs(_pin_pose(pin_panda, x)[:3, 3] - p).max() < 1e-8:
            best = min(best, _angle(_pin_pose(pin_panda, x)[:3, :3], R_CONFLICT))
    assert np.isfinite(best)
    return p, best


def test_position_kept_when_orientation_conflicts(panda_chain, pin_panda,
                                                  best_orientation_with_position):
    # limits > position > orientation, position reachable alone: the position is met and
    # the orientation is the best the position allows, never better (that would need to give
    # up some of the position, as the old pick by the largest goal error did: 3.8 mm off, 0.25°)
    p, best = best_orientation_with_position
    stack = TaskStack(panda_chain, [JointLimitTask(), PositionTask(p),
                                    OrientationTask(R_CONFLICT)])
    res = solve_ik(stack, None, seed=1)
    assert not res.converged  # the orientation cannot be met
    T = _pin_pose(pin_panda, res.q)
    assert np.abs(T[:3, 3] - p).max() < 1e-6
    angle = _angle(T[:3, :3], R_CONFLICT)
    # cannot beat the constrained optimum (1e-6 rad: SLSQP's accuracy on θ² at ftol 1e-12);
    # the goal phase stops at a stall within 1 % of it (its line search on the error norm)
    assert angle >= best - 1e-6
    assert angle <= 1.01 * best
    assert np.all(res.q >= panda_chain.q_min) and np.all(res.q <= panda_chain.q_max)


def test_non_goal_orientation_optimised_within_position(panda_chain, pin_panda,
                                                         best_orientation_with_position):
    # the same orientation as a preference (goal=False): the position is met to tol and the
    # orientation reaches the constrained optimum scipy finds (the old solver stopped at the
    # goals and returned 56° where 3.75° is reachable)
    p, best = best_orientation_with_position
    stack = TaskStack(panda_chain, [JointLimitTask(), PositionTask(p),
                                    OrientationTask(R_CONFLICT, goal=False)])
    res = solve_ik(stack, None, seed=1)
    assert res.converged and res.shaping_iterations > 0
    T = _pin_pose(pin_panda, res.q)
    assert np.abs(T[:3, 3] - p).max() < 1e-9
    # the shaping phase converges linearly here (a non-zero residual); it stops within 1e-3
    # of the optimum (measured 6e-5 relative)
    assert _angle(T[:3, :3], R_CONFLICT) <= best * (1 + 1e-3)
    assert res.costs[2] == pytest.approx(0.5 * _angle(T[:3, :3], R_CONFLICT) ** 2, rel=1e-9)


def test_lexicographic_order_with_tolerances():
    from ocp.ik.iterative import lex_compare

    assert lex_compare(np.array([0.0, 5.0]), np.array([1e-3, 0.0]), 1e-9) == -1
    assert lex_compare(np.array([1.0, 2.0]), np.array([1.0, 3.0]), 1e-9) == -1
    assert lex_compare(np.array([1.0, 3.0]), np.array([1.0 + 1e-12, 2.0]), 1e-9) == 1
    assert lex_compare(np.array([1.0, 2.0]), np.array([1.0, 2.0]), 1e-9) == 0


def test_per_level_tolerance_and_goal_flag(panda_chain):
    c = panda_chain
    rng = np.random.default_rng(23)
    q_true = random_configuration(c, rng)
    task = FrameTask(c.fk(q_true))
    stack = TaskStack(c, [JointLimitTask(), task])
    res = solve_ik(stack, np.clip(q_true + 0.2, c.q_min, c.q_max), tol=[1e-12, 1e-4],
                   restarts=0)
    assert res.converged and res.level_errors[1] <= np.sqrt(6) * 1e-4
    with pytest.raises(DimensionError, match="per-level"):
        solve_ik(stack, None, tol=[1e-6, 1e-6, 1e-6])
    with pytest.raises(InvalidInputError, match="goal"):
        PositionTask(np.zeros(3), goal="yes")
    with pytest.raises(InvalidInputError, match="cannot be a goal"):
        ManipulabilityTask(goal=True)
    assert not PostureTask(np.zeros(7)).goal and OrientationTask(np.eye(3)).goal
    assert not OrientationTask(np.eye(3), goal=False).goal


# ---------------------------------------------------------------------- trajectory control
def test_resolved_rate_error_decays_like_linear_theory(panda_chain):
    # constant target, small initial error: e_k = (1 - kp dt)^k e_0 to first order
    c = panda_chain
    rng = np.random.default_rng(19)
    q0 = random_configuration(c, rng, margin=0.3)
    Ts = c.fk(q0)
    Ts[:3, 3] += [1e-4, -2e-4, 1e-4]
    task = FrameTask(Ts)
    stack = TaskStack(c, [task])
    kp, dt = 5.0, 0.01
    t = np.arange(0, 0.5 + 1e-12, dt)
    res = track_trajectory(stack, task, q0, t, lambda _t: (Ts, None), kp=kp, damping=0.0)
    ratio = np.linalg.norm(res.error[-1]) / np.linalg.norm(res.error[0])
    assert ratio == pytest.approx((1 - kp * dt) ** (len(t) - 1), rel=1e-2)


def test_tracking_with_and_without_feedforward(panda_chain):
    # circle at speed v: with feed-forward the error is O(dt); without it the lag is v / kp
    c = panda_chain
    q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.8])
    T0 = c.fk(q0)
    radius, omega = 0.05, 2.0
    centre = T0[:3, 3] - np.array([radius, 0.0, 0.0])

    def ref(t):
        T = T0.copy()
        T[:3, 3] = centre + radius * np.array([np.cos(omega * t), np.sin(omega * t), 0.0])
        v = radius * omega * np.array([-np.sin(omega * t), np.cos(omega * t), 0.0])
        return T, np.concatenate([v, np.zeros(3)])

    task = FrameTask(T0)
    stack = TaskStack(c, [JointLimitTask(), task])
    kp, dt = 10.0, 0.002
    t = np.arange(0, 2.0 + 1e-12, dt)
    ff = track_trajectory(stack, task, q0, t, ref, kp=kp)
    lag = track_trajectory(stack, task, q0, t, lambda s: (ref(s)[0], None), kp=kp)
    late = t > 1.0
    assert np.abs(ff.error[late, :3]).max() < 1e-4
    lag_norm = np.linalg.norm(lag.error[late, :3], axis=1)
    # discrete first-order loop: steady lag |e| = v dt / (1 - (1 - kp dt)) = v / kp
    np.testing.assert_allclose(lag_norm, radius * omega / kp, rtol=0.1)
    assert ff.q.shape == (t.size, 7) and ff.qd.shape == (t.size - 1, 7)


# ---------------------------------------------------------------------- Cartesian paths
def test_cartesian_line_to_joint_waypoints(panda_chain, pin_panda):
    c = panda_chain
    q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.8])
    T0 = c.fk(q0)
    poses = []
    for s in np.linspace(0, 1, 25):
        T = T0.copy()
        T[:3, 3] = T0[:3, 3] + s * np.array([0.0, 0.25, -0.15])
        T[:3, :3] = T0[:3, :3] @ Rotation.from_rotvec([0, 0, 0.6 * s]).as_matrix()
        poses.append(T)
    task = FrameTask(T0)
    stack = TaskStack(c, [JointLimitTask(), task, PostureTask(q0)])
    path = cartesian_path(stack, task, poses, q0)
    assert path.ok and path.q.shape == (25, 7)
    for q, T in zip(path.q, poses):
        assert _pose_error(_pin_pose(pin_panda, q), T) < 1e-8
    assert path.max_joint_step.max() < 0.2
    spline = path.to_path()
    np.testing.assert_allclose(spline.q(0.0), path.q[0], atol=1e-12)


def test_relative_pose_ik(panda_chain):
    c = panda_chain
    rng = np.random.default_rng(20)
    q_true = random_configuration(c, rng)
    Ta, Tb = c.link_poses(q_true)[2], c.fk(q_true)
    rel = np.linalg.inv(Ta) @ Tb
    task = RelativePoseTask(rel, 3, None)
    stack = TaskStack(c, [JointLimitTask(), task])
    res = solve_ik(stack, None, seed=rng)
    assert res.converged
    La, Lb = c.link_poses(res.q)[2], c.fk(res.q)
    assert _pose_error(np.linalg.inv(La) @ Lb, rel) < 1e-8


def test_com_task_reaches_reachable_com(panda_chain):
    c = panda_chain
    rng = np.random.default_rng(21)
    target = c.com(random_configuration(c, rng))
    task = ComTask(target[:2], axes="xy")
    stack = TaskStack(c, [JointLimitTask(), task])
    res = solve_ik(stack, None, seed=rng)
    assert res.converged
    np.testing.assert_allclose(c.com(res.q)[:2], target[:2], atol=1e-9)


# ---------------------------------------------------------------------- bad input
def test_bad_input(panda_chain):
    c = panda_chain
    with pytest.raises(DimensionError, match=r"\(4, 4\)"):
        FrameTask(np.eye(3))
    with pytest.raises(InvalidInputError, match="rotation"):
        FrameTask(np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(InvalidInputError, match="gain"):
        FrameTask(np.eye(4), gain=0.0)
    with pytest.raises(InvalidInputError, match="frame"):
        FrameTask(np.eye(4), frame=-1)
    with pytest.raises(InvalidInputError, match="Task objects"):
        TaskStack(c, [[np.eye(4)]])
    with pytest.raises(InvalidInputError, match="joints"):
        TaskStack(c, [PostureTask(np.zeros(2), joints=[0, 9])])
    with pytest.raises(DimensionError, match=r"expected shape \(7,\)"):
        TaskStack(c, [PostureTask(np.zeros(3))])
    stack = TaskStack(c, [FrameTask(np.eye(4))])
    with pytest.raises(DimensionError, match=r"q: expected shape \(7,\)"):
        differential_ik(stack, np.zeros(6), 0.01)
    with pytest.raises(InvalidInputError, match="dt"):
        differential_ik(stack, np.zeros(7), 0.0)
    with pytest.raises(InvalidInputError, match="method"):
        differential_ik(stack, np.zeros(7), 0.01, method="magic")
    with pytest.raises(InvalidInputError, match="weight"):
        TaskStack(c, [FrameTask(np.eye(4), weight=[1.0, 2.0])])
