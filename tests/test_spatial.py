"""models.spatial against scipy.spatial.transform.Rotation, round trips and finite differences.

scipy's quaternions are (x, y, z, w); its uppercase Euler sequences are intrinsic, which is
the convention of models.spatial (C = C_1(a) C_2(b) C_3(c)).
"""

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from models import spatial as sp
from models.errors import DimensionError, InvalidInputError, UnknownNameError

SETTINGS = settings(max_examples=60, deadline=None)
angle = st.floats(-np.pi, np.pi, allow_nan=False)
vec3 = st.tuples(angle, angle, angle).map(np.array)
unit = st.tuples(*[st.floats(-1, 1) for _ in range(3)]).map(np.array).filter(
    lambda v: np.linalg.norm(v) > 0.1).map(lambda v: v / np.linalg.norm(v))
quat = st.tuples(*[st.floats(-1, 1) for _ in range(4)]).map(np.array).filter(
    lambda v: np.linalg.norm(v) > 0.1).map(lambda v: v / np.linalg.norm(v))
# rotation angles covering tiny angles, generic ones and angles within 1e-9 of pi
rot_angle = st.one_of(st.floats(0, 1e-5), st.floats(0, np.pi),
                      st.floats(np.pi - 1e-5, np.pi), st.just(0.0), st.just(np.pi))


def scipy_quat(r: Rotation) -> np.ndarray:
    """scipy (x, y, z, w) -> (w, x, y, z) with w >= 0."""
    q = np.roll(r.as_quat(), 1)
    return -q if q[0] < 0 else q


def assert_same_quat(a: np.ndarray, b: np.ndarray, exact_sign: bool) -> None:
    """a == b, or a == ±b where the sign is ambiguous (w = 0: both have w >= 0)."""
    if not exact_sign:
        a = a * (1.0 if a @ b >= 0 else -1.0)
    np.testing.assert_allclose(a, b, atol=1e-12)


def omega_world_fd(c_of_t, h: float = 1e-6) -> np.ndarray:
    """ω_world from [ω]x = Ċ Cᵀ by central differences at t = 0."""
    cdot = (c_of_t(h) - c_of_t(-h)) / (2 * h)
    s = cdot @ c_of_t(0.0).T
    return np.array([s[2, 1] - s[1, 2], s[0, 2] - s[2, 0], s[1, 0] - s[0, 1]]) / 2


def jac_fd(f, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    cols = []
    for i in range(len(x)):
        e = np.zeros(len(x))
        e[i] = h
        cols.append((f(x + e) - f(x - e)) / (2 * h))
    return np.column_stack(cols)


# ---------------------------------------------------------------------------- elementary
@SETTINGS
@given(a=angle)
def test_elementary_rotations_match_scipy(a):
    for ax, fn in (("x", sp.rot_x), ("y", sp.rot_y), ("z", sp.rot_z)):
        np.testing.assert_allclose(fn(a), Rotation.from_euler(ax, a).as_matrix(), atol=1e-14)


@SETTINGS
@given(n=unit, a=angle)
def test_rot_axis_matches_scipy(n, a):
    ref = Rotation.from_rotvec(a * n).as_matrix()
    np.testing.assert_allclose(sp.rot_axis(n, a), ref, atol=1e-13)
    np.testing.assert_allclose(sp.rot_axis(3.0 * n, a), ref, atol=1e-13)
    np.testing.assert_allclose(sp.angle_axis_to_matrix(a, n), ref, atol=1e-13)


@SETTINGS
@given(v=vec3, w=vec3)
def test_skew_and_vee(v, w):
    np.testing.assert_allclose(sp.skew(v) @ w, np.cross(v, w), atol=1e-14)
    np.testing.assert_allclose(sp.unskew(sp.skew(v)), v, atol=1e-15)
    np.testing.assert_allclose(sp.vee(sp.skew(v)), v, atol=1e-15)


# ---------------------------------------------------------------------------- Euler
@SETTINGS
@given(a=vec3)
def test_euler_to_matrix_matches_scipy(a):
    for seq in sp.EULER_SEQUENCES:
        np.testing.assert_allclose(sp.euler_to_matrix(a, seq),
                                   Rotation.from_euler(seq.upper(), a).as_matrix(), atol=1e-13)


@SETTINGS
@given(a=vec3)
def test_matrix_to_euler_round_trip_away_from_singularity(a):
    for seq in sp.EULER_SEQUENCES:
        c = Rotation.from_euler(seq.upper(), a).as_matrix()
        got = sp.matrix_to_euler(c, seq)
        proper = seq[0] == seq[2]
        margin = abs(np.sin(got[1])) if proper else abs(np.cos(got[1]))
        if margin > 1e-3:
            ref = Rotation.from_matrix(c).as_euler(seq.upper())
            wrapped = np.angle(np.exp(1j * (got - ref)))  # equal modulo 2 pi
            np.testing.assert_allclose(wrapped, 0.0, atol=1e-9)
        np.testing.assert_allclose(sp.euler_to_matrix(got, seq), c, atol=1e-12)
        if proper:
            assert 0.0 <= got[1] <= np.pi
        else:
            assert -np.pi / 2 <= got[1] <= np.pi / 2


@pytest.mark.parametrize("seq,b", [("zyz", 0.0), ("zyz", np.pi), ("zxz", 0.0), ("zxz", np.pi),
                                   ("zyx", np.pi / 2), ("zyx", -np.pi / 2),
                                   ("xyz", np.pi / 2), ("xyz", -np.pi / 2)])
def test_matrix_to_euler_on_singular_set_reproduces_matrix(seq, b):
    c = Rotation.from_euler(seq.upper(), [0.7, b, -0.4]).as_matrix()
    got = sp.matrix_to_euler(c, seq)
    assert got[0] == 0.0
    np.testing.assert_allclose(sp.euler_to_matrix(got, seq), c, atol=1e-12)


@SETTINGS
@given(a=vec3, adot=vec3)
def test_euler_rate_matrix_finite_differences(a, adot):
    for seq in sp.EULER_SEQUENCES:
        w_fd = omega_world_fd(lambda t, s=seq: sp.euler_to_matrix(a + t * adot, s))
        c = sp.euler_to_matrix(a, seq)
        np.testing.assert_allclose(sp.euler_rate_matrix(a, seq) @ adot, w_fd, atol=1e-7)
        np.testing.assert_allclose(sp.euler_rate_matrix(a, seq, "body") @ adot, c.T @ w_fd,
                                   atol=1e-7)
        e = sp.euler_rate_matrix(a, seq)
        if abs(np.linalg.det(e)) > 1e-2:
            for frame in ("world", "body"):
                np.testing.assert_allclose(
                    sp.euler_rate_matrix_inverse(a, seq, frame)
                    @ sp.euler_rate_matrix(a, seq, frame), np.eye(3), atol=1e-9)


def test_zyx_body_rate_matrix_is_the_seed_tait_bryan_form():
    # Hutter 2018 / Beard & McLain: ω_B = [[1, 0, -sθ], [0, cφ, sφ cθ], [0, -sφ, cφ cθ]] (φ̇, θ̇, ψ̇)
    psi, th, ph = 0.3, -0.4, 0.9
    jr = np.array([[1, 0, -np.sin(th)],
                   [0, np.cos(ph), np.sin(ph) * np.cos(th)],
                   [0, -np.sin(ph), np.cos(ph) * np.cos(th)]])
    e = sp.euler_rate_matrix([psi, th, ph], "zyx", "body")  # columns: ψ̇, θ̇, φ̇
    np.testing.assert_allclose(e[:, ::-1], jr, atol=1e-14)
    assert abs(np.linalg.det(sp.euler_rate_matrix([psi, np.pi / 2, ph], "zyx"))) < 1e-15


# ---------------------------------------------------------------------------- rotation vector
@SETTINGS
@given(n=unit, t=rot_angle)
def test_rotvec_matrix_round_trip_near_zero_and_pi(n, t):
    phi = t * n
    c = sp.rotvec_to_matrix(phi)
    np.testing.assert_allclose(c, Rotation.from_rotvec(phi).as_matrix(), atol=1e-13)
    back = sp.matrix_to_rotvec(c)
    np.testing.assert_allclose(sp.rotvec_to_matrix(back), c, atol=1e-13)
    assert np.linalg.norm(back) <= np.pi + 1e-12
    if t < np.pi - 1e-6:
        np.testing.assert_allclose(back, phi, atol=1e-12 + 1e-9 * t)
        np.testing.assert_allclose(back, Rotation.from_matrix(c).as_rotvec(), atol=1e-10)
    else:  # at pi, phi and -phi are the same rotation
        err = min(np.linalg.norm(back - phi), np.linalg.norm(back + phi))
        assert err < 1e-6
    ang, ax = sp.matrix_to_angle_axis(c)
    np.testing.assert_allclose(sp.angle_axis_to_matrix(ang, ax), c, atol=1e-13)


def test_matrix_to_angle_axis_of_identity():
    ang, ax = sp.matrix_to_angle_axis(np.eye(3))
    assert ang == 0.0
    np.testing.assert_allclose(ax, [1, 0, 0])


@SETTINGS
@given(n=unit, t=rot_angle, d=vec3)
def test_rotvec_rate_matrix_finite_differences(n, t, d):
    phi = min(t, 3.0) * n  # keep phi ± h inside |phi| < pi for the finite differences
    w_fd = omega_world_fd(lambda s: sp.rotvec_to_matrix(phi + s * d))
    c = sp.rotvec_to_matrix(phi)
    np.testing.assert_allclose(sp.rotvec_rate_matrix(phi) @ d, w_fd, atol=1e-7)
    np.testing.assert_allclose(sp.rotvec_rate_matrix(phi, "body") @ d, c.T @ w_fd, atol=1e-7)
    for frame in ("world", "body"):
        np.testing.assert_allclose(
            sp.rotvec_rate_matrix_inverse(phi, frame) @ sp.rotvec_rate_matrix(phi, frame),
            np.eye(3), atol=1e-10)


# ---------------------------------------------------------------------------- quaternions
@SETTINGS
@given(q=quat)
def test_quat_matrix_round_trip_with_sign(q):
    r = Rotation.from_quat(np.roll(q, -1))
    c = sp.quat_to_matrix(q)
    np.testing.assert_allclose(c, r.as_matrix(), atol=1e-13)
    np.testing.assert_allclose(sp.quat_to_matrix(-q), c, atol=1e-15)
    back = sp.matrix_to_quat(c)
    assert back[0] >= 0
    assert_same_quat(back, q if q[0] >= 0 else -q, exact_sign=abs(q[0]) > 1e-9)
    assert_same_quat(back, scipy_quat(r), exact_sign=abs(q[0]) > 1e-9)


@SETTINGS
@given(n=unit, t=rot_angle)
def test_matrix_to_quat_near_pi_and_zero(n, t):
    c = Rotation.from_rotvec(t * n).as_matrix()
    q = sp.matrix_to_quat(c)
    np.testing.assert_allclose(np.linalg.norm(q), 1.0, atol=1e-14)
    np.testing.assert_allclose(sp.quat_to_matrix(q), c, atol=1e-13)


@SETTINGS
@given(q=quat, p=quat, v=vec3)
def test_quat_product_conjugate_rotate(q, p, v):
    np.testing.assert_allclose(sp.quat_to_matrix(sp.quat_multiply(q, p)),
                               sp.quat_to_matrix(q) @ sp.quat_to_matrix(p), atol=1e-13)
    rq, rp = Rotation.from_quat(np.roll(q, -1)), Rotation.from_quat(np.roll(p, -1))
    prod = sp.quat_multiply(q, p)
    assert_same_quat(prod if prod[0] >= 0 else -prod, scipy_quat(rq * rp),
                     exact_sign=abs(prod[0]) > 1e-9)
    np.testing.assert_allclose(sp.quat_rotate(q, v), rq.apply(v), atol=1e-13)
    np.testing.assert_allclose(sp.quat_multiply(q, sp.quat_conjugate(q)), [1, 0, 0, 0],
                               atol=1e-14)
    big = 2.5 * q
    np.testing.assert_allclose(sp.quat_multiply(big, sp.quat_inverse(big)), [1, 0, 0, 0],
                               atol=1e-14)
    np.testing.assert_allclose(sp.quat_normalize(big), q, atol=1e-15)


@SETTINGS
@given(n=unit, t=rot_angle)
def test_quat_rotvec_round_trip(n, t):
    phi = t * n
    q = sp.quat_from_rotvec(phi)
    assert_same_quat(q, scipy_quat(Rotation.from_rotvec(phi)), exact_sign=abs(q[0]) > 1e-9)
    back = sp.quat_to_rotvec(q)
    if t < np.pi - 1e-6:
        np.testing.assert_allclose(back, phi, atol=1e-12 + 1e-9 * t)
        np.testing.assert_allclose(sp.quat_to_rotvec(-q), phi, atol=1e-12 + 1e-9 * t)
    np.testing.assert_allclose(sp.rotvec_to_matrix(back), sp.quat_to_matrix(q), atol=1e-13)


@SETTINGS
@given(q=quat, w=vec3)
def test_quaternion_rate_finite_differences(q, w):
    c = sp.quat_to_matrix(q)
    for frame, w_world in (("world", w), ("body", c @ w)):
        qdot = sp.quat_derivative(q, w, frame)
        np.testing.assert_allclose(qdot, 0.5 * sp.quat_rate_matrix(w, frame) @ q, atol=1e-15)
        assert abs(q @ qdot) < 1e-14  # stays on the unit sphere
        w_fd = omega_world_fd(lambda s, qd=qdot: sp.quat_to_matrix(q + s * qd))
        np.testing.assert_allclose(w_fd, w_world, atol=1e-7)
        np.testing.assert_allclose(sp.quat_angular_velocity(q, qdot, frame), w, atol=1e-13)


# ---------------------------------------------------------------------------- transforms
@SETTINGS
@given(a=vec3, b=vec3, r1=vec3, r2=vec3, p=vec3)
def test_transforms(a, b, r1, r2, p):
    t1 = sp.transform(sp.rotvec_to_matrix(a), r1)
    t2 = sp.transform(sp.rotvec_to_matrix(b), r2)
    np.testing.assert_allclose(sp.compose(t1, t2), t1 @ t2, atol=1e-14)
    np.testing.assert_allclose(sp.compose(t1, sp.transform_inverse(t1)), np.eye(4), atol=1e-13)
    np.testing.assert_allclose(sp.transform_inverse(t1), np.linalg.inv(t1), atol=1e-12)
    np.testing.assert_allclose(sp.transform_point(t1, p), (t1 @ np.append(p, 1))[:3],
                               atol=1e-13)


def _hat6(xi: np.ndarray) -> np.ndarray:
    out = np.zeros((4, 4))
    out[:3, :3] = sp.skew(xi[3:])
    out[:3, 3] = xi[:3]
    return out


@SETTINGS
@given(a=vec3, r=vec3, v=vec3, w=vec3)
def test_adjoint_definition(a, r, v, w):
    t = sp.transform(sp.rotvec_to_matrix(a), r)
    xi = np.concatenate([v, w])
    np.testing.assert_allclose(_hat6(sp.adjoint(t) @ xi), t @ _hat6(xi) @ np.linalg.inv(t),
                               atol=1e-11)


# ---------------------------------------------------------------------------- positions
pos_chi = st.tuples(st.floats(0.2, 3.0), st.floats(-3.0, 3.0), st.floats(0.2, 2.9)).map(np.array)


@SETTINGS
@given(chi=pos_chi)
def test_position_parametrisations_and_rate_maps(chi):
    cyl = chi.copy()
    sph = chi.copy()
    r_cyl = sp.cylindrical_to_cartesian(cyl)
    np.testing.assert_allclose(r_cyl, [cyl[0] * np.cos(cyl[1]), cyl[0] * np.sin(cyl[1]), cyl[2]])
    np.testing.assert_allclose(sp.cartesian_to_cylindrical(r_cyl), cyl, atol=1e-12)
    r_sph = sp.spherical_to_cartesian(sph)
    np.testing.assert_allclose(np.linalg.norm(r_sph), sph[0], atol=1e-12)
    np.testing.assert_allclose(np.arccos(r_sph[2] / sph[0]), sph[2], atol=1e-9)
    np.testing.assert_allclose(sp.cartesian_to_spherical(r_sph), sph, atol=1e-12)
    for kind, fwd, e, einv in (
            ("cylindrical", sp.cylindrical_to_cartesian, sp.cylindrical_rate_matrix,
             sp.cylindrical_rate_matrix_inverse),
            ("spherical", sp.spherical_to_cartesian, sp.spherical_rate_matrix,
             sp.spherical_rate_matrix_inverse)):
        np.testing.assert_allclose(e(chi), jac_fd(fwd, chi), atol=1e-8)
        np.testing.assert_allclose(sp.position_rate_matrix(chi, kind), e(chi))
        np.testing.assert_allclose(einv(chi) @ e(chi), np.eye(3), atol=1e-10)
    np.testing.assert_allclose(sp.cartesian_rate_matrix(chi), jac_fd(sp.cartesian, chi),
                               atol=1e-8)


# ---------------------------------------------------------------------------- rotation error
@SETTINGS
@given(a=vec3, b=vec3)
def test_rotation_error(a, b):
    cd, c = sp.rotvec_to_matrix(a), sp.rotvec_to_matrix(b)
    np.testing.assert_allclose(sp.rotation_error(c, c), np.zeros(3), atol=1e-12)
    err = sp.rotation_error(cd, c)
    np.testing.assert_allclose(sp.rotvec_to_matrix(err) @ c, cd, atol=1e-12)
    ref = (Rotation.from_matrix(cd) * Rotation.from_matrix(c).inv()).as_rotvec()
    if np.linalg.norm(ref) < np.pi - 1e-6:
        np.testing.assert_allclose(err, ref, atol=1e-10)


# ---------------------------------------------------------------------------- symbolic
def _numeric_cases():
    rng = np.random.default_rng(3)
    a = rng.uniform(-1, 1, 3)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    c = Rotation.from_rotvec(rng.uniform(-1, 1, 3)).as_matrix()
    c_pi = Rotation.from_rotvec([0.0, np.pi - 1e-7, 0.0]).as_matrix()
    t = sp.transform(c, a)
    chi = np.array([1.3, 0.4, 1.1])
    cases = [
        ("rot_x", sp.rot_x, [0.3]), ("rot_y", sp.rot_y, [0.3]), ("rot_z", sp.rot_z, [0.3]),
        ("rot_axis", sp.rot_axis, [a, 0.7]), ("skew", sp.skew, [a]), ("unskew", sp.unskew, [c]),
        ("rotvec_to_matrix", sp.rotvec_to_matrix, [a]),
        ("rotvec_to_matrix0", sp.rotvec_to_matrix, [np.zeros(3)]),
        ("matrix_to_rotvec", sp.matrix_to_rotvec, [c]),
        ("matrix_to_rotvec_pi", sp.matrix_to_rotvec, [c_pi]),
        ("matrix_to_rotvec_0", sp.matrix_to_rotvec, [np.eye(3)]),
        ("rotvec_rate", sp.rotvec_rate_matrix, [a]),
        ("rotvec_rate0", sp.rotvec_rate_matrix, [np.zeros(3)]),
        ("rotvec_rate_inv", sp.rotvec_rate_matrix_inverse, [a]),
        ("quat_multiply", sp.quat_multiply, [q, q[::-1]]),
        ("quat_conjugate", sp.quat_conjugate, [q]), ("quat_inverse", sp.quat_inverse, [2 * q]),
        ("quat_normalize", sp.quat_normalize, [2 * q]), ("quat_to_matrix", sp.quat_to_matrix, [q]),
        ("quat_from_rotvec", sp.quat_from_rotvec, [a]),
        ("quat_from_rotvec0", sp.quat_from_rotvec, [np.zeros(3)]),
        ("quat_to_rotvec", sp.quat_to_rotvec, [q]), ("quat_rotate", sp.quat_rotate, [q, a]),
        ("quat_rate_matrix", sp.quat_rate_matrix, [a]),
        ("quat_derivative_w", lambda x, y: sp.quat_derivative(x, y, "world"), [q, a]),
        ("quat_angular_velocity", sp.quat_angular_velocity, [q, a[[0, 1, 2, 0]]]),
        ("transform", sp.transform, [c, a]), ("transform_inverse", sp.transform_inverse, [t]),
        ("compose", sp.compose, [t, t]), ("transform_point", sp.transform_point, [t, a]),
        ("adjoint", sp.adjoint, [t]), ("rotation_error", sp.rotation_error, [c, c.T]),
        ("cyl", sp.cylindrical_to_cartesian, [chi]), ("cyl_inv", sp.cartesian_to_cylindrical, [a]),
        ("sph", sp.spherical_to_cartesian, [chi]), ("sph_inv", sp.cartesian_to_spherical, [a]),
        ("E_cyl", sp.cylindrical_rate_matrix, [chi]),
        ("E_cyl_inv", sp.cylindrical_rate_matrix_inverse, [chi]),
        ("E_sph", sp.spherical_rate_matrix, [chi]),
        ("E_sph_inv", sp.spherical_rate_matrix_inverse, [chi]),
    ]
    for i, qq in enumerate([q, -q, np.array([0.01, 0.99995, 0.0, 0.0]),
                            np.array([0.0, 0.0, 0.6, 0.8]), np.array([0, 0, 1.0, 0])]):
        qq = qq / np.linalg.norm(qq)
        cases.append((f"matrix_to_quat{i}", sp.matrix_to_quat, [sp.quat_to_matrix(qq)]))
    for seq in sp.EULER_SEQUENCES:
        cases += [
            (f"euler_to_matrix_{seq}", lambda x, s=seq: sp.euler_to_matrix(x, s), [a]),
            (f"matrix_to_euler_{seq}", lambda x, s=seq: sp.matrix_to_euler(x, s), [c]),
            (f"euler_rate_{seq}", lambda x, s=seq: sp.euler_rate_matrix(x, s, "body"), [a]),
            (f"euler_rate_inv_{seq}", lambda x, s=seq: sp.euler_rate_matrix_inverse(x, s), [a]),
        ]
    return cases


@pytest.mark.parametrize("kind", [ca.SX, ca.MX])
@pytest.mark.parametrize("name,fn,args", _numeric_cases(), ids=lambda v: v if isinstance(v, str)
                         else "")
def test_symbolic_in_symbolic_out_agrees_with_numeric(kind, name, fn, args):
    syms = [kind.sym(f"a{i}", *np.atleast_1d(np.asarray(v)).reshape(
        np.shape(v) if np.ndim(v) == 2 else (-1, 1)).shape) for i, v in enumerate(args)]
    out = fn(*syms)
    outs = out if isinstance(out, tuple) else (out,)
    for o in outs:
        assert isinstance(o, kind), f"{name}: {type(o)}"
    f = ca.Function("f", syms, list(outs))
    got = f(*[np.atleast_1d(np.asarray(v, dtype=float)) for v in args])
    got = got if isinstance(got, tuple) else (got,)
    num = fn(*args)
    nums = num if isinstance(num, tuple) else (num,)
    for g, n in zip(got, nums):
        assert isinstance(n, (np.ndarray, float))
        np.testing.assert_allclose(np.array(g.full()).reshape(np.shape(n)), n, atol=1e-12)


def test_symbolic_log_map_has_finite_derivatives_at_zero_and_is_exact_near_pi():
    x = ca.SX.sym("x", 3)
    f = ca.Function("f", [x], [ca.jacobian(sp.matrix_to_rotvec(sp.rotvec_to_matrix(x)), x)])
    np.testing.assert_allclose(np.array(f(np.zeros(3)).full()), np.eye(3), atol=1e-12)
    np.testing.assert_allclose(np.array(f([0.1, -0.2, 0.3]).full()), np.eye(3), atol=1e-12)
    g = ca.Function("g", [x], [sp.matrix_to_rotvec(sp.rotvec_to_matrix(x))])
    phi = np.array([0.0, np.pi - 1e-9, 0.0])
    np.testing.assert_allclose(np.array(g(phi).full()).ravel(), phi, atol=1e-8)


def test_symbolic_euler_rate_matrix_matches_jacobian_of_rotation():
    a = ca.SX.sym("a", 3)
    ad = ca.SX.sym("ad", 3)
    for seq in sp.EULER_SEQUENCES:
        c = sp.euler_to_matrix(a, seq)
        cdot = ca.reshape(ca.jtimes(ca.vec(c), a, ad), 3, 3)
        w = sp.unskew(ca.mtimes(cdot, c.T))
        f = ca.Function("f", [a, ad], [w - ca.mtimes(sp.euler_rate_matrix(a, seq), ad)])
        assert np.abs(np.array(f([0.3, -0.7, 1.2], [0.5, 0.1, -2.0]).full())).max() < 1e-13


# ---------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("call", [
    lambda: sp.skew([1, 2]), lambda: sp.rotvec_to_matrix(np.zeros(4)),
    lambda: sp.matrix_to_rotvec(np.eye(4)), lambda: sp.quat_to_matrix([1, 0, 0]),
    lambda: sp.euler_to_matrix([1, 2], "zyx"), lambda: sp.matrix_to_euler(np.eye(2), "zyx"),
    lambda: sp.transform_inverse(np.eye(3)), lambda: sp.adjoint(np.eye(3)),
    lambda: sp.quat_multiply([1, 0, 0, 0], [1, 0, 0]), lambda: sp.rot_x([0.1, 0.2]),
    lambda: sp.rotvec_to_matrix(ca.SX.sym("p", 4)), lambda: sp.quat_to_matrix(ca.MX.sym("q", 3)),
    lambda: sp.matrix_to_quat(ca.SX.sym("c", 3, 2)), lambda: sp.compose(np.eye(4), np.eye(3)),
    lambda: sp.spherical_to_cartesian([1, 2]), lambda: sp.transform(np.eye(2), [0, 0, 0]),
])
def test_bad_shapes_raise_dimension_error(call):
    with pytest.raises(DimensionError, match="expected"):
        call()


def test_bad_names_and_values():
    with pytest.raises(UnknownNameError, match="zyz"):
        sp.euler_to_matrix([0, 0, 0], "yxy")
    with pytest.raises(UnknownNameError, match="world"):
        sp.quat_derivative([1, 0, 0, 0], [0, 0, 1], frame="inertial")
    with pytest.raises(UnknownNameError):
        sp.position_rate_matrix([1, 0, 0], "polar")
    with pytest.raises(InvalidInputError):
        sp.rot_axis([0, 0, 0], 1.0)
    # uppercase (scipy's intrinsic notation) is accepted as the same sequence
    np.testing.assert_allclose(sp.euler_to_matrix([0.1, 0.2, 0.3], "ZYX"),
                               sp.euler_to_matrix([0.1, 0.2, 0.3], "zyx"))
