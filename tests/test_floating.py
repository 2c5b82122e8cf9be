"""models.floating against Pinocchio with a JointModelFreeFlyer root on the same URDF.

Pinocchio's free-flyer velocity is local: v_pin = (ᴮv_B, ᴮω, q̇_j) = T u with
T = blkdiag(C_IBᵀ, I, P) (P: our joint order -> Pinocchio's), its acceleration the derivative of
those local coordinates, a_lin = C_IBᵀ ᴵa_B - ω x ᴮv_B; its quaternion is (x, y, z, w).
Generalized forces map as h = Tᵀ h_pin and M = Tᵀ M_pin T.

Checked: RNEA, CRBA, gravity, frame poses and Jacobians, energies and the centre of mass
against Pinocchio; Hutter 2017's quadruped table (uncontrollable base DoFs 6, 3, 1, 0, 0);
support-consistent dynamics against a numpy KKT solve with Pinocchio's M and b + g; J̇_c u
against finite differences; contact points still in a CVODES simulation; impact maps against
Pinocchio's kinetic energy (ΔE = -½ Δuᵀ M Δu).
"""

from __future__ import annotations

import importlib.metadata
import itertools
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from robot_files import urdf_path

from models.errors import DimensionError, InvalidInputError, UnknownNameError
from models.floating import FloatingBase, load_floating
from models.simulate import simulate
from models.urdf import load_urdf

TOL = 1e-10
RNG = np.random.default_rng(1)
FEET = ("FL", "FR", "HL", "HR")




_CACHE: dict[str, tuple] = {}


def robot(key: str):
    """(FloatingBase, Pinocchio free-flyer model, joint permutation P)."""
    if key not in _CACHE:
        name, feet = {"solo12": ("solo12.urdf", "{}_FOOT"),
                      "anymal": ("anymal.urdf", "{}_FOOT")}[key]
        path = urdf_path(name)
        fb = load_floating(path, contacts={f: feet.format(f if key == "solo12" else
                                                          {"FL": "LF", "FR": "RF", "HL": "LH",
                                                           "HR": "RH"}[f]) for f in FEET})
        model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
        p = np.zeros((fb.n, fb.n))
        for k, j in enumerate(fb.joint_names):
            p[model.idx_vs[model.getJointId(j)] - 6, k] = 1.0
        _CACHE[key] = (fb, model, p)
    return _CACHE[key]


def random_q(fb: FloatingBase, spread: float = 1.0) -> np.ndarray:
    quat = RNG.normal(size=4)
    return np.concatenate([RNG.normal(size=3), quat / np.linalg.norm(quat),
                           RNG.uniform(-spread, spread, fb.n)])


def rotation(q: np.ndarray) -> np.ndarray:
    return pin.Quaternion(q[3], q[4], q[5], q[6]).toRotationMatrix()


def to_pin(q, u, p):
    """(q_pin, T) with v_pin = T u."""
    r = rotation(q)
    q_pin = np.concatenate([q[:3], q[4:7], [q[3]], p @ q[7:]])
    t = np.zeros((len(u), len(u)))
    t[:3, :3], t[3:6, 3:6], t[6:, 6:] = r.T, np.eye(3), p
    return q_pin, t


@pytest.mark.parametrize("key", ["solo12", "anymal"])
def test_floating_rnea_crba_match_pinocchio_free_flyer(key):
    fb, model, p = robot(key)
    data = model.createData()
    for _ in range(3):
        q = random_q(fb)
        u, du = RNG.normal(size=fb.nu), RNG.normal(size=fb.nu)
        qp, t = to_pin(q, u, p)
        r = rotation(q)
        vp = t @ u
        ap = t @ du
        ap[:3] -= np.cross(u[3:6], vp[:3])
        np.testing.assert_allclose(fb.rnea(q, u, du), t.T @ pin.rnea(model, data, qp, vp, ap),
                                   atol=TOL)
        m = pin.crba(model, data, qp)
        m = np.triu(m) + np.triu(m, 1).T
        np.testing.assert_allclose(fb.mass_matrix(q), t.T @ m @ t, atol=TOL)
        np.testing.assert_allclose(fb.gravity(q), t.T @ pin.computeGeneralizedGravity(
            model, data, qp), atol=TOL)
        # unconstrained forward dynamics against Pinocchio's ABA (accelerations mapped back)
        tau = RNG.normal(size=fb.n)
        a_pin = pin.aba(model, data, qp, vp, np.concatenate([np.zeros(6), p @ tau]))
        ref = np.concatenate([r @ (a_pin[:3] + np.cross(u[3:6], vp[:3])), a_pin[3:6],
                              p.T @ a_pin[6:]])
        np.testing.assert_allclose(fb.forward_dynamics(q, u, tau), ref,
                                   atol=TOL * max(1.0, np.abs(ref).max()))
        for method in ("forward_dynamics_aba", "forward_dynamics_ldl"):   # both, whichever
            np.testing.assert_allclose(                                   # one is the default
                np.array(fb.function(method)(q, u, tau)).ravel(), ref,
                atol=TOL * max(1.0, np.abs(ref).max()), err_msg=method)
        # energies and centre of mass
        assert fb.kinetic_energy(q, u) == pytest.approx(
            pin.computeKineticEnergy(model, data, qp, vp), abs=TOL)
        assert fb.potential_energy(q) == pytest.approx(
            pin.computePotentialEnergy(model, data, qp), abs=TOL)
        np.testing.assert_allclose(fb.com(q), pin.centerOfMass(model, data, qp), atol=TOL)


def test_frames_and_contact_jacobians_match_pinocchio():
    fb, model, p = robot("solo12")
    data = model.createData()
    q = random_q(fb)
    qp, t = to_pin(q, np.zeros(fb.nu), p)
    pin.framesForwardKinematics(model, data, qp)
    pin.computeJointJacobians(model, data, qp)
    rows = []
    for frame in ("base_link", "FL_FOOT", "HR_LOWER_LEG", "FR_KFE"):
        fid = model.getFrameId(frame)
        np.testing.assert_allclose(fb.frame_pose(q, frame), data.oMf[fid].homogeneous, atol=TOL)
        jac = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED) @ t
        np.testing.assert_allclose(fb.frame_jacobian(q, frame), jac, atol=TOL)
        if frame.endswith("FOOT"):
            rows.append(jac[:3])
    np.testing.assert_allclose(fb.contact_jacobian(q, ["FL"]), rows[0], atol=TOL)
    np.testing.assert_allclose(fb.contact_positions(q, ["FL"])[0],
                               data.oMf[model.getFrameId("FL_FOOT")].translation, atol=TOL)


def test_contact_drift_equals_finite_differences():
    """J̇_c u = d/dt (J_c(q(t)) u) along q̇ = qdot(q, u), by central differences."""
    fb = robot("solo12")[0]
    q, u = random_q(fb), RNG.normal(size=fb.nu)
    h = 1e-6
    qdot = fb.qdot(q, u)

    def jac_u(s):
        qs = q + s * qdot
        qs[3:7] /= np.linalg.norm(qs[3:7])
        return fb.contact_jacobian(qs) @ u

    np.testing.assert_allclose(fb.contact_drift(q, u), (jac_u(h) - jac_u(-h)) / (2 * h),
                               atol=1e-6)


# ------------------------------------------------------------------ Hutter 2017's table
def standing(fb: FloatingBase) -> np.ndarray:
    """A generic standing posture of Solo12 (legs bent, feet not collinear)."""
    joints = np.array([0.1, 0.8, -1.6, -0.15, 0.7, -1.5, 0.05, -0.9, 1.7, -0.1, -0.8, 1.6])
    idx = [fb.joint_names.index(j) for j in [f"{leg}_{j}" for leg in FEET
                                             for j in ("HAA", "HFE", "KFE")]]
    qj = np.zeros(fb.n)
    qj[idx] = joints
    quat = np.array([0.98, 0.05, -0.1, 0.15])
    return np.concatenate([[0.1, -0.2, 0.3], quat / np.linalg.norm(quat), qj])


def test_seed_quadruped_table_of_uncontrollable_base_dofs():
    """Hutter 2017: 0..4 feet in contact -> total constraints 0, 3, 6, 9, 12; internal 0, 0, 1,
    3, 6; uncontrollable base DoFs 6, 3, 1, 0, 0 (for every choice of the feet)."""
    fb = robot("solo12")[0]
    q = standing(fb)
    table = {0: (0, 0, 6), 1: (3, 0, 3), 2: (6, 1, 1), 3: (9, 3, 0), 4: (12, 6, 0)}
    for k, (total, internal, unctrl) in table.items():
        for feet in itertools.combinations(FEET, k):
            c = fb.controllability(q, feet)
            assert (c["total"], c["internal"], c["uncontrollable"]) == (total, internal,
                                                                        unctrl), feet


# ------------------------------------------------------------------ contact dynamics
def test_constrained_dynamics_equals_kkt_solve_with_pinocchio_terms():
    fb, model, p = robot("solo12")
    data = model.createData()
    q = standing(fb)
    u, tau = RNG.normal(size=fb.nu), RNG.normal(size=fb.n)
    qp, t = to_pin(q, u, p)
    m = pin.crba(model, data, qp)
    m = t.T @ (np.triu(m) + np.triu(m, 1).T) @ t
    vp = t @ u
    # b + g in our coordinates: the RNEA at our u̇ = 0 (Pinocchio acceleration -ω x v)
    a0 = np.zeros(fb.nu)
    a0[:3] = -np.cross(u[3:6], vp[:3])
    nle = t.T @ pin.rnea(model, data, qp, vp, a0)
    for feet in (FEET, FEET[:3], FEET[:1]):
        jc = fb.contact_jacobian(q, feet)
        drift = fb.contact_drift(q, u, feet)
        nc = jc.shape[0]
        kkt = np.block([[m, -jc.T], [jc, np.zeros((nc, nc))]])
        rhs = np.concatenate([np.concatenate([np.zeros(6), tau]) - nle, -drift])
        sol = np.linalg.solve(kkt, rhs)
        du, force = fb.constrained_dynamics(q, u, tau, feet)
        np.testing.assert_allclose(du, sol[:fb.nu], atol=1e-9 * max(1, np.abs(sol).max()))
        np.testing.assert_allclose(force, sol[fb.nu:], atol=1e-9 * max(1, np.abs(sol).max()))
        np.testing.assert_allclose(jc @ du + drift, 0, atol=1e-9)


def test_contact_points_stay_still_in_simulation():
    """Four feet on the ground, no joint torques: the robot sags, the feet do not move."""
    fb = robot("solo12")[0]
    q0 = standing(fb)
    jc = fb.contact_jacobian(q0)
    u0 = RNG.normal(size=fb.nu) * 0.5
    u0 -= np.linalg.pinv(jc) @ (jc @ u0)          # a velocity the contacts allow
    model = fb.model(FEET)
    t = np.linspace(0, 0.2, 21)
    sim = simulate(model, np.concatenate([q0, u0]), t, np.zeros((20, fb.n)))
    feet0 = fb.contact_positions(q0)
    worst = 0.0
    for x in sim.x:
        worst = max(worst, np.abs(fb.contact_positions(x[:fb.nq]) - feet0).max())
        assert abs(np.linalg.norm(x[3:7]) - 1) < 1e-8
    assert worst < 1e-7
    assert np.abs(sim.x[-1, :3] - q0[:3]).max() > 1e-3       # while the base moved


def test_impact_map_energy_loss_against_pinocchio():
    """u⁺ = N_c u⁻ stops the feet; the energy Pinocchio computes before and after drops by
    exactly -½ Δuᵀ M Δu (M from Pinocchio)."""
    fb, model, p = robot("solo12")
    data = model.createData()
    q = standing(fb)
    for feet in (FEET[:1], FEET[:2], FEET):
        u_minus = RNG.normal(size=fb.nu)
        u_plus, delta_e, impulse = fb.impact(q, u_minus, feet)
        np.testing.assert_allclose(fb.contact_jacobian(q, feet) @ u_plus, 0, atol=1e-10)
        qp, t = to_pin(q, u_minus, p)
        e0 = pin.computeKineticEnergy(model, data, qp, t @ u_minus)
        e1 = pin.computeKineticEnergy(model, data, qp, t @ u_plus)
        m = pin.crba(model, data, qp)
        m = t.T @ (np.triu(m) + np.triu(m, 1).T) @ t
        du = u_plus - u_minus
        assert delta_e < 0
        assert e1 - e0 == pytest.approx(delta_e, abs=1e-10)
        assert delta_e == pytest.approx(-0.5 * du @ m @ du, abs=1e-10)
        # the impulse is the momentum change: M Δu = J_cᵀ Λ
        np.testing.assert_allclose(m @ du, fb.contact_jacobian(q, feet).T @ impulse,
                                   atol=1e-10)
        # the projector N_c is idempotent: a second impact changes nothing
        again, de2, _ = fb.impact(q, u_plus, feet)
        np.testing.assert_allclose(again, u_plus, atol=1e-10)
        assert abs(de2) < 1e-12


# ------------------------------------------------------------------ API
def test_symbols_model_and_errors():
    fb = robot("solo12")[0]
    q, u = ca.SX.sym("q", fb.nq), ca.SX.sym("u", fb.nu)
    assert isinstance(fb.bias(q, u), ca.SX)
    assert isinstance(fb.contact_jacobian(q, ["FL"]), ca.SX)
    model = fb.model()
    assert (model.nx, model.nu) == (fb.nq + fb.nu, fb.n)
    x = np.concatenate([fb.neutral((0, 0, 1.0)), np.zeros(fb.nu)])
    xdot = np.asarray(model.rhs(x, np.zeros(fb.n))).ravel()
    np.testing.assert_allclose(xdot[fb.nq:fb.nq + 3], [0, 0, -9.81], atol=1e-12)  # free fall
    batch = fb.batch("gravity", np.tile(fb.neutral(), (3, 1)))
    np.testing.assert_allclose(batch[1], fb.gravity(fb.neutral()), atol=1e-14)
    with pytest.raises(UnknownNameError, match="contact"):
        fb.contact_jacobian(fb.neutral(), ["nose"])
    with pytest.raises(DimensionError):
        fb.mass_matrix(np.zeros(5))
    with pytest.raises(InvalidInputError, match="identity"):
        tree = load_urdf(urdf_path("solo12.urdf"), world=np.diag([1.0, -1.0, -1.0, 1.0]))
        FloatingBase(tree)
    with pytest.raises(InvalidInputError, match="KinematicTree"):
        FloatingBase("solo")  # type: ignore[arg-type]
    for key in ("impact", "impact:"):      # an impact needs the contacts that touch down
        with pytest.raises(InvalidInputError, match="needs the contacts"):
            fb.function(key)


def test_contact_damping_decays_contact_velocity_exponentially():
    """With contact_damping α the constraint reads d/dt (J_c u) = -α J_c u, so a contact
    velocity present at t = 0 decays as exp(-α t) (analytic)."""
    fb = robot("solo12")[0]
    q0 = standing(fb)
    u0 = np.zeros(fb.nu)
    u0[2] = 0.3                        # the whole robot moving up: every foot at 0.3 m/s
    alpha = 20.0
    model = fb.model(FEET, contact_damping=alpha)
    t = np.linspace(0, 0.1, 3)
    sim = simulate(model, np.concatenate([q0, u0]), t, np.zeros((2, fb.n)))
    v0 = fb.contact_jacobian(q0) @ u0
    for tk, x in zip(t, sim.x):
        v = fb.contact_jacobian(x[:fb.nq]) @ x[fb.nq:]
        np.testing.assert_allclose(v, v0 * np.exp(-alpha * tk), atol=1e-7)


def test_floating_joint_from_a_world_link_is_accepted_by_load_floating():
    """URDFs often attach the base to a dummy "world" link by a floating joint: load_urdf
    refuses it (clear error), load_floating drops the pair and gets the same robot."""
    import re

    text = urdf_path("solo12.urdf").read_text()
    head = re.search(r"<robot[^>]*>", text)
    assert head is not None
    extra = ('<link name="world"/><joint name="root_joint" type="floating">'
             '<parent link="world"/><child link="base_link"/></joint>')
    xml = text[:head.end()] + extra + text[head.end():]
    with pytest.raises(InvalidInputError, match="floating"):
        load_urdf(xml)
    fb_world = load_floating(xml)
    fb = robot("solo12")[0]
    q = random_q(fb)
    np.testing.assert_allclose(fb_world.mass_matrix(q), fb.mass_matrix(q), atol=1e-14)
    bad = xml.replace('<link name="world"/>', '<link name="world"><inertial><mass value="1"/>'
                      '</inertial></link>')
    with pytest.raises(InvalidInputError, match="massless root"):
        load_floating(bad)


def test_quadruped_example_recomputed_from_its_data(tmp_path):
    """examples/quadruped_contacts.py (short run), judged from what it returns, not from its
    own checks: Hutter 2017's table of uncontrollable base DoFs with 0-4 feet in contact
    (6, 3, 1, 0, 0); the feet held still during the stance (recomputed from the simulated
    states: CVODES at 1e-9 with constraint stabilisation, measured 1.5e-9 m); and the impact
    of the fourth foot, plastic: after it every foot is at rest (J_c u+ = 0, rounding) and the
    kinetic energy drops by Carnot's loss 1/2 (u+ - u-)' M (u+ - u-) (rounding, 1e-12 J)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "quadruped_contacts", Path(__file__).parents[1] / "examples" / "quadruped_contacts.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = module.main(tmp_path, seconds=0.1)
    assert (tmp_path / "quadruped_contacts.png").exists()
    fb, q0, feet = out["robot"], out["q0"], module.FEET
    assert [c["uncontrollable"] for c in out["table"]] == [6, 3, 1, 0, 0]
    feet0 = fb.contact_positions(q0)
    drift = max(np.abs(fb.contact_positions(x[:fb.nq]) - feet0).max() for x in out["sim"].x)
    assert drift < 1e-6
    u_minus, u_plus = out["u_minus"], out["u_plus"]
    before = fb.contact_jacobian(q0, feet) @ u_minus
    np.testing.assert_allclose(before, np.r_[np.zeros(9), 0.0, 0.0, -0.5], atol=1e-12)
    np.testing.assert_allclose(fb.contact_jacobian(q0, feet) @ u_plus, 0.0, atol=1e-12)
    m = fb.mass_matrix(q0)
    du = u_plus - u_minus
    loss = 0.5 * u_minus @ m @ u_minus - 0.5 * u_plus @ m @ u_plus
    assert loss > 1e-3                                       # a real impact
    assert abs(loss - 0.5 * du @ m @ du) < 1e-12


def test_armature_and_friction_enter_the_floating_dynamics():
    # Solo12 with motor inertia and viscous friction on every joint: the armature adds exactly
    # to M's joint diagonal, and the ABA result satisfies Newton-Euler (RNEA) and the
    # mass-matrix solve (two independent algorithms) with the friction torque c qd removed
    import dataclasses
    from pathlib import Path

    import numpy as np

    from models.floating import FloatingBase
    from models.friction import JointFriction
    from models.urdf import load_urdf

    files = importlib.metadata.files("example-robot-data") or []
    path = next(Path(f.locate()) for f in files if str(f).endswith("/solo12.urdf"))
    plain = FloatingBase(load_urdf(path))
    tree = plain.tree
    arm, visc = 0.05, 0.3
    bodies = [b if b.kind == "F" else dataclasses.replace(
        b, armature=arm, friction=JointFriction(viscous=visc)) for b in tree.bodies]
    heavy = FloatingBase(type(tree)(bodies, tree.frames, gravity=tree.gravity_vector,
                                    name="solo12_arm"))
    rng = np.random.default_rng(4)
    q = heavy.neutral()
    q[7:] = rng.uniform(-0.5, 0.5, heavy.n)
    u = rng.normal(size=heavy.nu) * 0.3
    tau = rng.normal(size=heavy.n)
    m_plain, m_heavy = plain.mass_matrix(q), heavy.mass_matrix(q)
    np.testing.assert_allclose(m_heavy - m_plain,
                               np.diag(np.r_[np.zeros(6), np.full(heavy.n, arm)]), atol=1e-12)
    du = heavy.forward_dynamics(q, u, tau)
    # the equation of motion with friction moved to the torques, evaluated by rnea
    h = heavy.rnea(q, u, du)
    np.testing.assert_allclose(h, np.r_[np.zeros(6), tau - visc * u[6:]], atol=1e-9)
    # and the same through the independent mass-matrix solve
    rhs = np.r_[np.zeros(6), tau - visc * u[6:]] - heavy.bias(q, u) - heavy.gravity(q)
    np.testing.assert_allclose(du, np.linalg.solve(m_heavy, rhs), atol=1e-9)
