"""SerialChain: kinematics against finite differences and closed forms, dynamics identities
(RNEA = M q̈ + b + g, M SPD, Ṁ - 2C skew, power balance) and two independent derivations of
M, b, g (Lagrange by CasADi differentiation of the energies, projected Newton-Euler of
Hutter 2018). Pinocchio comparisons are in test_chain_pinocchio.py."""

from __future__ import annotations

import pickle
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from models.chain import DH, Body, FastFunction, SerialChain
from models.errors import DimensionError, InvalidInputError, NonFiniteError, UnknownNameError
from models.friction import JointFriction
from models.simulate import simulate

PI = np.pi
H = 1e-6


def _inertials(rng, n):
    masses = rng.uniform(0.5, 5.0, n)
    coms = rng.uniform(-0.2, 0.2, (n, 3))
    inertias = []
    for _ in range(n):
        a = rng.normal(size=(3, 3))
        inertias.append(0.05 * a @ a.T + 0.01 * np.eye(3))
    return masses, coms, np.array(inertias)


def _pose(rng):
    t = np.eye(4)
    t[:3, :3] = Rotation.from_rotvec(rng.uniform(-1, 1, 3)).as_matrix()
    t[:3, 3] = rng.uniform(-0.3, 0.3, 3)
    return t


PUMA = [DH(0, PI / 2, 0), DH(0.4318, 0, 0), DH(0.0203, -PI / 2, 0.15005),
        DH(0, PI / 2, 0.4318, 0.3), DH(0, -PI / 2, 0), DH(0, 0, 0.05, -0.2)]
STANFORD = [DH(0, -PI / 2, 0.412), DH(0, PI / 2, 0.154), DH(0, 0, 0.3, -PI / 2, "P"),
            DH(0, -PI / 2, 0), DH(0, PI / 2, 0), DH(0, 0, 0.263)]


def _build(rows, convention, seed, armature=True):
    rng = np.random.default_rng(seed)
    n = len(rows)
    m, c, inertia = _inertials(rng, n)
    chain = SerialChain.from_dh(
        rows, convention, masses=m, coms=c, inertias=inertia, base=_pose(rng),
        tool=_pose(rng), armature=rng.uniform(0, 0.2, n) if armature else None,
        q_min=-np.full(n, 2.5), q_max=np.full(n, 2.5), qd_max=np.full(n, 3.0),
        tau_max=np.full(n, 50.0))
    return chain, (m, c, inertia)


@pytest.fixture(scope="module", params=["puma_standard", "stanford_standard",
                                        "puma_modified"])
def chain(request):
    rows, conv = {"puma_standard": (PUMA, "standard"),
                  "stanford_standard": (STANFORD, "standard"),
                  "puma_modified": (PUMA, "modified")}[request.param]
    return _build(rows, conv, seed=len(request.param))[0]


@pytest.fixture(scope="module")
def plain():
    """PUMA-like chain without armature, with its inertial data in link frames."""
    return _build(PUMA, "standard", seed=3, armature=False)


def _states(n, count=3, seed=0):
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-2, 2, n), rng.normal(size=n), rng.normal(size=n))
            for _ in range(count)]


def _vee(s):
    return 0.5 * np.array([s[2, 1] - s[1, 2], s[0, 2] - s[2, 0], s[1, 0] - s[0, 1]])


def _fd_jacobian(pose_of_q, q):
    """Geometric Jacobian by central differences of a pose function."""
    n = q.size
    jac = np.zeros((6, n))
    rot = pose_of_q(q)[:3, :3]
    for k in range(n):
        e = np.zeros(n)
        e[k] = H
        tp, tm = pose_of_q(q + e), pose_of_q(q - e)
        jac[:3, k] = (tp[:3, 3] - tm[:3, 3]) / (2 * H)
        jac[3:, k] = _vee((tp[:3, :3] - tm[:3, :3]) / (2 * H) @ rot.T)
    return jac


# ---------------------------------------------------------------------------- kinematics
def test_seed001_planar_three_link_closed_form():
    """Hutter 2017: planar arm rotating about y, x = Σ l sin, z = l0 + Σ l cos, φ = q1+q2+q3."""
    l0, l1, l2, l3 = 0.3, 0.5, 0.4, 0.2

    def tz(d):
        t = np.eye(4)
        t[2, 3] = d
        return t

    bodies = [Body("q1", placement=tz(l0), axis=(0, 1, 0)),
              Body("q2", placement=tz(l1), axis=(0, 1, 0)),
              Body("q3", placement=tz(l2), axis=(0, 1, 0))]
    arm = SerialChain(bodies, tool=tz(l3), name="planar3")
    for q in np.random.default_rng(1).uniform(-PI, PI, (5, 3)):
        s1, s12, s123 = np.sin(q[0]), np.sin(q[0] + q[1]), np.sin(q.sum())
        c1, c12, c123 = np.cos(q[0]), np.cos(q[0] + q[1]), np.cos(q.sum())
        t = arm.fk(q)
        assert np.allclose(t[:3, 3], [l1 * s1 + l2 * s12 + l3 * s123, 0,
                                      l0 + l1 * c1 + l2 * c12 + l3 * c123], atol=1e-14)
        assert np.allclose(t[:3, :3], Rotation.from_rotvec([0, q.sum(), 0]).as_matrix(),
                           atol=1e-14)
        expected = np.array([
            [l1 * c1 + l2 * c12 + l3 * c123, l2 * c12 + l3 * c123, l3 * c123],
            [0, 0, 0],
            [-l1 * s1 - l2 * s12 - l3 * s123, -l2 * s12 - l3 * s123, -l3 * s123],
            [0, 0, 0], [1, 1, 1], [0, 0, 0]])
        assert np.allclose(arm.jacobian(q), expected, atol=1e-14)
    assert arm.joint_names == ("q1", "q2", "q3")


def test_jacobian_matches_finite_differences(chain):
    for q, _, _ in _states(chain.n):
        assert np.allclose(chain.jacobian(q), _fd_jacobian(chain.fk, q), atol=1e-8)
        for link in range(1, chain.n + 1):
            fd = _fd_jacobian(lambda x, k=link: chain.link_poses(x)[k - 1], q)
            assert np.allclose(chain.jacobian(q, link=link), fd, atol=1e-8)


def test_link_poses_are_dh_products():
    rng = np.random.default_rng(5)
    rows = [DH(*rng.uniform(-1, 1, 4), j) for j in "RRPR"]
    base, tool = _pose(rng), _pose(rng)
    for convention in ("standard", "modified"):
        ch = SerialChain.from_dh(rows, convention, base=base, tool=tool)
        q = rng.uniform(-2, 2, 4)
        t = base.copy()
        for row, qi, pose in zip(rows, q, ch.link_poses(q)):
            theta = row.theta + (qi if row.joint == "R" else 0.0)
            d = row.d + (qi if row.joint == "P" else 0.0)
            rz = Rotation.from_euler("z", theta).as_matrix()
            rx = Rotation.from_euler("x", row.alpha).as_matrix()
            a_z = np.eye(4)
            a_z[:3, :3] = rz
            a_x = np.eye(4)
            a_x[:3, :3] = rx
            tz, tx = np.eye(4), np.eye(4)
            tz[2, 3], tx[0, 3] = d, row.a
            t = t @ (a_z @ tz @ tx @ a_x if convention == "standard" else a_x @ tx @ a_z @ tz)
            assert np.allclose(pose, t, atol=1e-13)
        assert np.allclose(ch.link_poses(q)[-1], t @ tool, atol=1e-13)
        assert np.allclose(ch.fk(q), t @ tool, atol=1e-13)


def _chi(rotation, rot):
    r = Rotation.from_matrix(rot)
    if rotation == "quat":
        x, y, z, w = r.as_quat()
        return np.array([w, x, y, z]) * (1 if w >= 0 else -1)
    if rotation == "rotvec":
        return r.as_rotvec()
    return r.as_euler(rotation.upper())


@pytest.mark.parametrize("rotation", ["zyx", "zyz", "zxz", "xyz", "quat", "rotvec"])
def test_analytical_jacobian_matches_finite_differences(plain, rotation):
    chain = plain[0]
    rng = np.random.default_rng(7)
    checked = 0
    while checked < 3:
        q = rng.uniform(-2, 2, chain.n)
        chi = _chi(rotation, chain.fk(q)[:3, :3])
        # stay away from the parametrisations' singular sets and branch cuts
        if rotation in ("zyx", "xyz") and abs(abs(chi[1]) - PI / 2) < 0.3:
            continue
        if rotation in ("zyz", "zxz") and min(abs(chi[1]), abs(PI - chi[1])) < 0.3:
            continue
        if rotation == "rotvec" and np.linalg.norm(chi) > PI - 0.3:
            continue
        if rotation == "quat" and chi[0] < 0.2:
            continue
        if rotation not in ("quat", "rotvec") and np.max(np.abs(chi)) > PI - 0.3:
            continue
        fd = np.zeros((chi.size, chain.n))
        pos = np.zeros((3, chain.n))
        for k in range(chain.n):
            e = np.zeros(chain.n)
            e[k] = H
            tp, tm = chain.fk(q + e), chain.fk(q - e)
            fd[:, k] = (_chi(rotation, tp[:3, :3]) - _chi(rotation, tm[:3, :3])) / (2 * H)
            pos[:, k] = (tp[:3, 3] - tm[:3, 3]) / (2 * H)
        ja = chain.analytical_jacobian(q, rotation)
        assert ja.shape == (3 + chi.size, chain.n)
        assert np.allclose(ja[:3], pos, atol=1e-8)
        assert np.allclose(ja[3:], fd, atol=1e-7)
        checked += 1


def test_jdot_qdot_matches_finite_differences(chain):
    for q, qd, _ in _states(chain.n):
        jp, jm = chain.jacobian(q + H * qd), chain.jacobian(q - H * qd)
        assert np.allclose(chain.jdot_qdot(q, qd), (jp - jm) / (2 * H) @ qd, atol=1e-7)
        for link in (1, chain.n):
            jp, jm = chain.jacobian(q + H * qd, link), chain.jacobian(q - H * qd, link)
            assert np.allclose(chain.jdot_qdot(q, qd, link), (jp - jm) / (2 * H) @ qd,
                               atol=1e-7)


def test_statics_is_virtual_work_and_tool_wrench(chain):
    rng = np.random.default_rng(2)
    for q, _, _ in _states(chain.n):
        wrench = rng.normal(size=6)
        tau = chain.statics(q, wrench)
        # virtual work: τ·δq = F·(J δq), J from finite differences
        assert np.allclose(tau, _fd_jacobian(chain.fk, q).T @ wrench, atol=1e-8)
        # holding the robot still against an applied wrench: rnea(q, 0, 0, F) = g - JᵀF
        zero = np.zeros(chain.n)
        assert np.allclose(chain.rnea(q, zero, zero, wrench), chain.gravity(q) - tau,
                           atol=1e-10)


# ---------------------------------------------------------------------------- dynamics
def test_rnea_equals_mass_matrix_bias_gravity(chain):
    for q, qd, qdd in _states(chain.n):
        m = chain.mass_matrix(q)
        lhs = chain.rnea(q, qd, qdd)
        assert np.allclose(lhs, m @ qdd + chain.bias(q, qd) + chain.gravity(q), atol=1e-10)
        assert np.allclose(m, m.T, atol=1e-12)
        assert np.linalg.eigvalsh(m).min() > 0
        assert np.allclose(chain.forward_dynamics(q, qd, lhs + chain.friction_torque(qd)),
                           qdd, atol=1e-9)


def test_coriolis_matrix_christoffel_properties(chain):
    for q, qd, _ in _states(chain.n):
        c = chain.coriolis_matrix(q, qd)
        assert np.allclose(c @ qd, chain.bias(q, qd), atol=1e-10)
        mdot = (chain.mass_matrix(q + H * qd) - chain.mass_matrix(q - H * qd)) / (2 * H)
        skew = mdot - 2 * c
        assert np.allclose(skew, -skew.T, atol=1e-7)


def test_power_balance(chain):
    """dE/dt = q̇ᵀ(τ - τ_f) along the forward dynamics, E = T + U (central differences)."""
    friction = [JointFriction.coulomb_viscous(0.5, 0.3)] * chain.n
    fric_chain = SerialChain([replace(b, friction=f) for b, f in zip(chain.bodies, friction)],
                             base=chain.base, tool=chain.tool, name="with_friction")
    rng = np.random.default_rng(4)
    for ch in (chain, fric_chain):
        for q, qd, _ in _states(ch.n, 2):
            tau = rng.normal(size=ch.n) * 5
            qdd = ch.forward_dynamics(q, qd, tau)

            def energy(s, q=q, qd=qd, qdd=qdd, ch=ch):
                return ch.kinetic_energy(q + s * qd, qd + s * qdd) \
                    + ch.potential_energy(q + s * qd)

            de = (energy(H) - energy(-H)) / (2 * H)
            assert abs(de - qd @ (tau - ch.friction_torque(qd))) < 1e-6


def test_lagrange_equations_agree(chain):
    """M = ∂²T/∂q̇², g = ∂U/∂q, b = (∂²T/∂q̇∂q) q̇ - ∂T/∂q, by CasADi differentiation."""
    q, qd = ca.SX.sym("q", chain.n), ca.SX.sym("qd", chain.n)
    t = chain.kinetic_energy(q, qd)
    u = chain.potential_energy(q)
    m = ca.hessian(t, qd)[0]
    g = ca.gradient(u, q)
    b = ca.jacobian(ca.gradient(t, qd), q) @ qd - ca.gradient(t, q)
    f = ca.Function("lagrange", [q, qd], [m, b, g])
    for qv, qdv, _ in _states(chain.n):
        mv, bv, gv = (np.array(x) for x in f(qv, qdv))
        assert np.allclose(mv, chain.mass_matrix(qv), atol=1e-10)
        assert np.allclose(bv.ravel(), chain.bias(qv, qdv), atol=1e-10)
        assert np.allclose(gv.ravel(), chain.gravity(qv), atol=1e-10)


def test_projected_newton_euler_agrees(plain):
    """Hutter 2018: M = Σ J_Sᵀ m J_S + J_Rᵀ Θ J_R, b = Σ J_Sᵀ m J̇_S q̇ + J_Rᵀ(Θ J̇_R q̇ + ω×Θω),
    g = -Σ J_Sᵀ m g, with J_S = ∂r_S/∂q from the link poses and J_R from jacobian(link)."""
    chain, (masses, coms, inertias) = plain
    n = chain.n
    q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
    poses = chain.link_poses(q)
    grav = ca.DM(chain.gravity_vector)
    m_tot, b_tot, g_tot = ca.SX.zeros(n, n), ca.SX.zeros(n, 1), ca.SX.zeros(n, 1)
    for i in range(n):
        rot, pos = poses[i][:3, :3], poses[i][:3, 3]
        r_s = pos + rot @ ca.DM(coms[i])
        j_s = ca.jacobian(r_s, q)
        j_r = chain.jacobian(q, link=i + 1)[3:, :]
        theta = rot @ ca.DM(inertias[i]) @ rot.T
        omega = j_r @ qd
        jdot_s = ca.jtimes(j_s @ qd, q, qd)
        jdot_r = ca.jtimes(j_r @ qd, q, qd)
        m_tot += j_s.T @ (masses[i] * j_s) + j_r.T @ theta @ j_r
        b_tot += j_s.T @ (masses[i] * jdot_s) + j_r.T @ (theta @ jdot_r
                                                          + ca.cross(omega, theta @ omega))
        g_tot += -j_s.T @ (masses[i] * grav)
    f = ca.Function("pne", [q, qd], [m_tot, b_tot, g_tot])
    for qv, qdv, _ in _states(n):
        mv, bv, gv = (np.array(x) for x in f(qv, qdv))
        assert np.allclose(mv, chain.mass_matrix(qv), atol=1e-10)
        assert np.allclose(bv.ravel(), chain.bias(qv, qdv), atol=1e-10)
        assert np.allclose(gv.ravel(), chain.gravity(qv), atol=1e-10)


def test_fixed_joint_body_equals_lumped_inertia():
    """A point mass on a fixed joint equals the parent body with the parallel-axis sum."""
    rng = np.random.default_rng(8)
    m, c, inertia = _inertials(rng, 2)
    point = np.array([0.1, -0.2, 0.3])
    mp = 1.7
    fixed_pose = np.eye(4)
    fixed_pose[:3, 3] = point
    a = Body("a", placement=_pose(rng), mass=m[0], com=c[0], inertia=inertia[0])
    b = Body("b", placement=_pose(rng), axis=(1, 0, 0), mass=m[1], com=c[1],
             inertia=inertia[1])
    tip = Body("tip", placement=fixed_pose, joint="fixed", mass=mp)
    with_fixed = SerialChain([a, b, tip])
    m_sum = m[1] + mp
    com = (m[1] * c[1] + mp * point) / m_sum
    d1, d2 = c[1] - com, point - com
    lumped_inertia = (inertia[1] + m[1] * (d1 @ d1 * np.eye(3) - np.outer(d1, d1))
                      + mp * (d2 @ d2 * np.eye(3) - np.outer(d2, d2)))
    b2 = Body("b", placement=b.placement, axis=(1, 0, 0), mass=m_sum, com=com,
              inertia=lumped_inertia)
    lumped = SerialChain([a, b2], tool=fixed_pose)
    assert with_fixed.n == 2 and with_fixed.nb == 3
    for q, qd, qdd in _states(2):
        assert np.allclose(with_fixed.rnea(q, qd, qdd), lumped.rnea(q, qd, qdd), atol=1e-12)
        assert np.allclose(with_fixed.mass_matrix(q), lumped.mass_matrix(q), atol=1e-12)
        assert np.allclose(with_fixed.fk(q), lumped.fk(q), atol=1e-14)


# ---------------------------------------------------------------------------- API
def test_symbolic_inputs_give_symbols(plain):
    chain = plain[0]
    q, qd, qdd = ca.SX.sym("q", chain.n), ca.SX.sym("qd", chain.n), ca.SX.sym("qdd", chain.n)
    tau = chain.rnea(q, qd, qdd)
    assert isinstance(tau, ca.SX) and tau.shape == (chain.n, 1)
    f = ca.Function("f", [q, qd, qdd], [tau])
    qv, qdv, qddv = _states(chain.n)[0]
    assert np.allclose(np.array(f(qv, qdv, qddv)).ravel(), chain.rnea(qv, qdv, qddv),
                       atol=1e-12)
    qm = ca.MX.sym("q", chain.n)
    tm = chain.fk(qm)
    assert isinstance(tm, ca.MX)
    g = ca.Function("g", [qm], [tm])
    assert np.allclose(np.array(g(qv)), chain.fk(qv), atol=1e-14)
    assert isinstance(chain.kinetic_energy(q, qd), ca.SX)
    assert isinstance(chain.link_poses(q)[0], ca.SX)


def test_batch_and_fast_paths_match_single_calls(plain):
    chain = plain[0]
    rng = np.random.default_rng(9)
    k = 7
    qs, qds, qdds = (rng.normal(size=(k, chain.n)) for _ in range(3))
    tau = chain.batch("rnea", qs, qds, qdds)
    fk = chain.batch("fk", qs)
    mass = chain.batch("mass_matrix", qs)
    ke = chain.batch("kinetic_energy", qs, qds)
    assert tau.shape == (k, chain.n) and fk.shape == (k, 4, 4) and ke.shape == (k,)
    for i in range(k):
        assert np.allclose(tau[i], chain.rnea(qs[i], qds[i], qdds[i]), atol=1e-12)
        assert np.allclose(fk[i], chain.fk(qs[i]), atol=1e-14)
        assert np.allclose(mass[i], chain.mass_matrix(qs[i]), atol=1e-12)
        assert abs(ke[i] - chain.kinetic_energy(qs[i], qds[i])) < 1e-12
    threaded = chain.batch("rnea", qs, qds, qdds, parallelization="thread")
    assert np.allclose(threaded, tau, atol=1e-12)
    fast = chain.fast("rnea")
    assert isinstance(fast, FastFunction)
    first = fast(qs[0], qds[0], qdds[0])
    kept = first.copy()
    second = fast(qs[1], qds[1], qdds[1])
    assert second is first  # documented: a view, overwritten by the next call
    assert np.allclose(kept, tau[0]) and np.allclose(second, tau[1])
    assert set(["fk", "rnea", "mass_matrix"]) <= set(chain.functions.built())
    assert chain.batch("fk", np.zeros((0, chain.n))).shape == (0, 4, 4)
    clone = pickle.loads(pickle.dumps(chain))
    assert np.allclose(clone.rnea(qs[2], qds[2], qdds[2]), tau[2], atol=1e-12)
    assert "forward_dynamics" in chain.functions and "nope" not in chain.functions


def test_jit_matches_virtual_machine(plain):
    chain = plain[0]
    jitted = SerialChain(chain.bodies, base=chain.base, tool=chain.tool, jit=True)
    again = SerialChain(chain.bodies, base=chain.base, tool=chain.tool).use_jit()
    for q, qd, qdd in _states(chain.n, 2):
        assert np.allclose(jitted.rnea(q, qd, qdd), chain.rnea(q, qd, qdd), atol=1e-12)
        assert np.allclose(again.batch("rnea", q[None], qd[None], qdd[None])[0],
                           chain.rnea(q, qd, qdd), atol=1e-12)
    assert again.numeric_function("rnea") is jitted.numeric_function("rnea")  # shared cache


def test_model_matches_forward_dynamics(chain):
    model = chain.model()
    n = chain.n
    assert model.nx == 2 * n and model.nu == n and model.meta["chain"] is chain
    assert np.allclose(model.x_lb, np.r_[chain.q_min, -chain.qd_max])
    assert np.allclose(model.u_ub, chain.tau_max)
    assert model.state_names[0] == f"q_{chain.joint_names[0]}"
    rng = np.random.default_rng(6)
    for q, qd, _ in _states(n, 2):
        tau = rng.normal(size=n)
        xdot = model.rhs(np.r_[q, qd], tau)
        assert np.allclose(xdot[:n], qd) and np.allclose(xdot[n:],
                                                         chain.forward_dynamics(q, qd, tau))


def test_bad_inputs_raise_toolbox_errors(plain):
    chain = plain[0]
    n = chain.n
    with pytest.raises(DimensionError, match="expected shape"):
        chain.fk(np.zeros(n + 1))
    with pytest.raises(NonFiniteError):
        chain.rnea(np.full(n, np.nan), np.zeros(n), np.zeros(n))
    with pytest.raises(UnknownNameError):
        chain.analytical_jacobian(np.zeros(n), "abc")
    with pytest.raises(InvalidInputError):
        chain.jacobian(np.zeros(n), link=n + 1)
    with pytest.raises(UnknownNameError):
        chain.functions["nope"]
    with pytest.raises(UnknownNameError):
        SerialChain.from_dh(PUMA, "craig")
    with pytest.raises(InvalidInputError):
        DH(0, 0, 0, 0, "X")
    with pytest.raises(InvalidInputError):
        Body(inertia=-np.eye(3))
    with pytest.raises(InvalidInputError):
        SerialChain([Body(parent=1), Body()])
    with pytest.raises(DimensionError):
        SerialChain.from_dh(PUMA, masses=np.ones(3))
    with pytest.raises(DimensionError):
        chain.batch("rnea", np.zeros((3, n)), np.zeros((4, n)), np.zeros((3, n)))


def test_model_simulation_conserves_energy(plain):
    """Free fall (τ = 0, no friction) from rest: T + U stays constant under CVODES."""
    chain = plain[0]
    model = chain.model(friction=False)
    q0 = np.array([0.3, -0.5, 0.8, 0.2, -0.4, 0.6])
    t = np.linspace(0.0, 0.5, 11)
    sim = simulate(model, np.r_[q0, np.zeros(6)], t, np.zeros((10, 6)))
    energy = chain.batch("kinetic_energy", sim.x[:, :6], sim.x[:, 6:]) \
        + chain.batch("potential_energy", sim.x[:, :6])
    assert np.ptp(sim.x[:, 0:6], axis=0).max() > 0.1  # it really moved
    assert np.abs(energy - energy[0]).max() < 1e-6
