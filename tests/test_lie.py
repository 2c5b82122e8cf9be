"""SO(3)/SE(3) exp and log, frame-placement residuals and the manifold state difference
(models.lie, re-exported by models.spatial), checked against Pinocchio (``pin.exp6``,
``pin.log6``, ``pin.exp3``, ``pin.log3``, ``pin.difference``) and finite differences."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from models import spatial
from models.errors import DimensionError, InvalidInputError, UnknownNameError
from models.lie import StateLayout, state_layout

RNG = np.random.default_rng(20261216)
# exp/log are closed-form: agreement with Pinocchio to a few ulps of O(1) numbers
EXACT = 1e-12


def _twists(n: int) -> list[np.ndarray]:
    out = [RNG.normal(size=6) for _ in range(n)]
    # rotations near 0 and near pi, where the 0/0 and the wrap cases live
    out.append(np.r_[RNG.normal(size=3), 1e-9 * RNG.normal(size=3)])
    axis = RNG.normal(size=3)
    out.append(np.r_[RNG.normal(size=3), (np.pi - 1e-6) * axis / np.linalg.norm(axis)])
    return out


@pytest.mark.parametrize("twist", _twists(6))
def test_exp6_log6_match_pinocchio(twist: np.ndarray) -> None:
    m = pin.exp6(pin.Motion(twist))
    t = spatial.exp6(twist)
    assert np.allclose(t, m.homogeneous, atol=EXACT, rtol=0)
    assert np.allclose(spatial.log6(m.homogeneous), pin.log6(m).vector, atol=1e-9, rtol=0)
    if np.linalg.norm(twist[3:]) < 3.0:   # inside the principal branch |w| < pi: log inverts
        assert np.allclose(spatial.log6(t), twist, atol=1e-9, rtol=0)


def test_exp3_log3_match_pinocchio() -> None:
    for _ in range(5):
        w = RNG.normal(size=3)
        assert np.allclose(spatial.exp3(w), pin.exp3(w), atol=EXACT, rtol=0)
        assert np.allclose(spatial.log3(pin.exp3(w)), pin.log3(pin.exp3(w)), atol=1e-10)


def test_symbolic_exp6_log6_equal_numeric() -> None:
    nu = ca.SX.sym("nu", 6)
    f = ca.Function("f", [nu], [spatial.exp6(nu), spatial.log6(spatial.exp6(nu))])
    for twist in _twists(3)[:-1]:
        t_sym, log_sym = f(twist)
        assert np.allclose(np.array(t_sym), spatial.exp6(twist), atol=EXACT, rtol=0)
        assert np.allclose(np.array(log_sym).ravel(), spatial.log6(spatial.exp6(twist)),
                           atol=1e-9, rtol=0)


def _cost_and_gradient(t_target: np.ndarray, kind: type) -> ca.Function:
    """|placement_error(T_target, T_target exp6(δ))|² of δ (6,), with gradient and Hessian."""
    nu = kind.sym("delta", 6)
    t = spatial.compose(t_target, spatial.exp6(nu))
    cost = ca.sumsqr(spatial.placement_error(t_target, t))
    return ca.Function("c", [nu], [cost, ca.gradient(cost, nu), ca.hessian(cost, nu)[0]])


def _central_difference(f: ca.Function, x: np.ndarray, h: float) -> np.ndarray:
    return np.array([(float(f(x + h * e)[0]) - float(f(x - h * e)[0])) / (2 * h)
                     for e in np.eye(x.size)])


@pytest.mark.parametrize("kind", [ca.SX, ca.MX])
@pytest.mark.parametrize("offset", [0.0, 1e-8, 1e-4, 0.7])
def test_placement_error_gradient_by_finite_differences(kind: type, offset: float) -> None:
    t_target = spatial.exp6(RNG.normal(size=6))
    f = _cost_and_gradient(t_target, kind)
    x = offset * RNG.normal(size=6)
    value, grad, hess = f(x)
    assert np.all(np.isfinite(np.array(hess)))
    # central differences, h = 1e-6: truncation ~h² |f'''| plus rounding ~1e-16/h: 1e-8 on
    # gradients of O(1)
    assert np.allclose(np.array(grad).ravel(), _central_difference(f, x, 1e-6), atol=1e-7)
    if offset == 0.0:
        assert float(value) < 1e-24
        # log6(exp6(δ)) = δ near 0, so the cost is |δ|² there and its Hessian is 2 I
        assert np.allclose(np.array(hess), 2 * np.eye(6), atol=1e-9)


def test_placement_error_is_zero_only_at_target_and_matches_pinocchio() -> None:
    m_target = pin.SE3.Random()
    m = pin.SE3.Random()
    expected = pin.log6(m_target.inverse() * m).vector
    got = spatial.placement_error(m_target.homogeneous, m.homogeneous)
    assert np.allclose(got, expected, atol=1e-10)
    assert np.allclose(spatial.placement_error(m.homogeneous, m.homogeneous), 0, atol=1e-12)


def test_log6_refuses_non_rigid_and_wrong_shapes() -> None:
    with pytest.raises(DimensionError):
        spatial.log6(np.eye(3))
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(InvalidInputError):
        spatial.log6(bad)
    with pytest.raises(DimensionError):
        spatial.exp6(np.zeros(5))


# ---------------------------------------------------------------------------- state difference
def _pin_model() -> pin.Model:
    """Free-flyer base, a continuous joint (cos/sin in q) and a revolute joint."""
    model = pin.Model()
    base = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    cont = model.addJoint(base, pin.JointModelRUBZ(), pin.SE3.Random(), "wheel")
    model.addJoint(cont, pin.JointModelRZ(), pin.SE3.Random(), "elbow")
    return model


def _ours_to_pin(x: np.ndarray) -> np.ndarray:
    """(p, quat wxyz, angle, q) -> Pinocchio's (p, quat xyzw, cos, sin, q)."""
    w, qx, qy, qz = x[3:7]
    return np.r_[x[0:3], qx, qy, qz, w, np.cos(x[7]), np.sin(x[7]), x[8]]


def _random_state() -> np.ndarray:
    quat = RNG.normal(size=4)
    return np.r_[RNG.normal(size=3), quat / np.linalg.norm(quat), RNG.uniform(-9, 9),
                 RNG.normal()]


LAYOUT = StateLayout((("floating", 1), ("angle", 1), ("euclidean", 1)))


@pytest.mark.parametrize("trial", range(4))
def test_state_difference_matches_pinocchio_difference(trial: int) -> None:
    model = _pin_model()
    x, x_ref = _random_state(), _random_state()
    if trial == 0:   # antipodal quaternion: the same orientation, no difference from it
        x_ref = x.copy()
        x_ref[3:7] *= -1
    expected = pin.difference(model, _ours_to_pin(x_ref), _ours_to_pin(x))
    got = spatial.state_difference(LAYOUT, x, x_ref)
    assert got.shape == (LAYOUT.ndx,) == (8,)
    assert np.allclose(got, expected, atol=1e-10)


def test_state_difference_symbolic_equals_numeric() -> None:
    x, x_ref = _random_state(), _random_state()
    xs = ca.SX.sym("x", LAYOUT.nx)
    f = ca.Function("d", [xs], [spatial.state_difference(LAYOUT, xs, x_ref)])
    assert np.allclose(np.array(f(x)).ravel(), spatial.state_difference(LAYOUT, x, x_ref),
                       atol=1e-12)


def test_wrapped_angle_and_quaternion_segments() -> None:
    layout = [("angle", 2), ("quaternion", 1)]
    half = np.array([np.cos(0.3), 0, 0, np.sin(0.3)])     # rotation of 0.6 rad about z
    d = spatial.state_difference(layout, np.r_[np.pi - 0.1, 0.2, half],
                                 np.r_[-np.pi + 0.1, 0.2 + 4 * np.pi, 1, 0, 0, 0])
    # pi - 0.1 and -pi + 0.1 are 0.2 apart across the cut; 4 pi is a full turn twice
    assert np.allclose(d, [-0.2, 0.0, 0.0, 0.0, 0.6], atol=1e-12)


def test_state_layout_of_models() -> None:
    from models.model import Model

    x, u = ca.SX.sym("x", 13), ca.SX.sym("u", 1)
    # models.floating marks its models with meta["floating"]: base (7) then Euclidean
    floating = Model.from_expressions("fb", x, u, ca.SX.zeros(13), meta={"floating": "base"})
    assert state_layout(floating).segments == (("floating", 1), ("euclidean", 6))
    assert state_layout(floating).ndx == 12
    plain = Model.from_expressions("plain", x, u, ca.SX.zeros(13))
    assert state_layout(plain).segments == (("euclidean", 13),)
    marked = Model.from_expressions("wheel", x, u, ca.SX.zeros(13),
                                    meta={"state_layout": [("angle", 1), ("euclidean", 12)]})
    assert spatial.state_difference(marked, np.r_[3.0, np.zeros(12)],
                                    np.r_[-3.0, np.zeros(12)])[0] == pytest.approx(
        6.0 - 2 * np.pi, abs=1e-12)
    with pytest.raises(UnknownNameError):
        StateLayout((("torus", 1),))
    with pytest.raises(DimensionError):
        spatial.state_difference(LAYOUT, np.zeros(3), np.zeros(3))


def test_urdf_continuous_joints_wrap_in_the_model_state_difference() -> None:
    from models.urdf import load_urdf

    link = ('<link name="{0}"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" '
            'iyy="0.01" iyz="0" izz="0.01"/></inertial></link>')
    joint = ('<joint name="{0}" type="{1}"><parent link="{2}"/><child link="{3}"/>'
             '<origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>{4}</joint>')
    limit = '<limit lower="-3" upper="3" velocity="2" effort="5"/>'
    xml = ('<robot name="r">' + "".join(link.format(f"l{i}") for i in range(4))
           + joint.format("a", "revolute", "l0", "l1", limit)
           + joint.format("b", "continuous", "l1", "l2", "")
           + joint.format("c", "revolute", "l2", "l3", limit) + "</robot>")
    with pytest.warns(UserWarning, match="b: position"):
        model = load_urdf(xml).model()
    assert state_layout(model).segments == (("euclidean", 1), ("angle", 1), ("euclidean", 4))
    x = np.array([3.0, 3.0, 3.0, 0.1, 0.2, 0.3])
    x_ref = np.array([-3.0, -3.0, -3.0, 0.0, 0.0, 0.0])
    # only the continuous joint b wraps: 6 rad is 6 - 2 pi across the cut
    np.testing.assert_allclose(spatial.state_difference(model, x, x_ref),
                               [6.0, 6.0 - 2 * np.pi, 6.0, 0.1, 0.2, 0.3], atol=1e-12)
