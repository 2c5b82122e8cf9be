"""Fixed-wing model (Beard & McLain 2012, Aerosonde): trim, linear models, rigid-body physics."""

import casadi as ca
import numpy as np
import pytest

from models import fixedwing as fw
from models import simulate, spatial
from models.errors import InvalidInputError
from solvers.errors import SolverError

VA = 25.0


@pytest.fixture(scope="module")
def model():
    return fw.aerosonde()


@pytest.fixture(scope="module")
def level(model):
    return fw.trim(model, VA)


def test_model_metadata(model):
    assert (model.nx, model.nu) == (12, 4)
    assert model.meta["frame"] == "NED" and model.meta["xyz"] == (0, 1, 2)
    assert model.control_names == ("elevator", "aileron", "rudder", "throttle")
    assert model.state_units[model.state_index("q")] == "rad/s"
    # appendix E values as nominal parameters
    assert model.p_nominal[model.param_index("mass")] == 13.5
    assert model.p_nominal[model.param_index("C_m_alpha")] == -0.38
    np.testing.assert_allclose([model.u_lb[3], model.u_ub[3]], [0.0, 1.0])


@pytest.mark.parametrize("gamma,radius", [(0.0, np.inf), (np.radians(5.0), np.inf),
                                          (0.0, 150.0), (0.0, -150.0)])
def test_trim_residual_and_bounds(model, gamma, radius):
    tr = fw.trim(model, VA, gamma, radius)
    xdot = model.rhs(tr.x, tr.u)  # nominal parameters: still air
    star = np.zeros(12)
    star[2] = -VA * np.sin(gamma)
    star[8] = 0.0 if np.isinf(radius) else VA * np.cos(gamma) / radius
    assert np.linalg.norm(xdot[2:] - star[2:]) < 1e-9
    assert tr.residual < 1e-9
    np.testing.assert_allclose(np.linalg.norm(tr.x[3:6]), VA, rtol=1e-12)
    assert abs(tr.beta) < 1e-12
    assert np.all(tr.u >= model.u_lb) and np.all(tr.u <= model.u_ub)
    # ground velocity in NED from the kinematics: climb rate V_a sin(gamma)
    np.testing.assert_allclose(-xdot[2], VA * np.sin(gamma), atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(xdot[:3]), VA, rtol=1e-12)


def test_level_trim_physics(model, level):
    # wings level, no rates, pitch = angle of attack (gamma = 0), symmetric inputs
    np.testing.assert_allclose(level.x[[6, 9, 10, 11]], 0.0, atol=1e-10)
    np.testing.assert_allclose(level.x[7], level.alpha, atol=1e-12)
    np.testing.assert_allclose(level.u[1:3], 0.0, atol=1e-10)
    # lift ~ weight: C_L = m g / (q S) to within the thrust and elevator contributions
    p = {k: v[0] for k, v in fw.AEROSONDE.items()}
    qs = 0.5 * p["rho"] * VA ** 2 * p["S_wing"]
    cl_needed = p["mass"] * p["g"] / qs
    cl_linear = p["C_L_0"] + p["C_L_alpha"] * level.alpha
    assert abs(cl_linear - cl_needed) / cl_needed < 0.1


def test_climb_needs_more_throttle_and_turn_banks_into_the_turn(model, level):
    climb = fw.trim(model, VA, np.radians(5.0))
    assert climb.u[3] > level.u[3]
    np.testing.assert_allclose(climb.x[7] - climb.alpha, np.radians(5.0), atol=1e-9)
    right, left = fw.trim(model, VA, 0.0, 150.0), fw.trim(model, VA, 0.0, -150.0)
    # coordinated turn: tan(phi) ~ V^2 / (g R) (point-mass relation, Beard & McLain ch. 9)
    phi_pm = np.arctan(VA ** 2 / (9.81 * 150.0))
    assert abs(right.x[6] - phi_pm) < 0.02
    np.testing.assert_allclose(left.x[6], -right.x[6], atol=1e-9)
    # body rates of a steady turn: (p, q, r) = psi_dot (-s_theta, s_phi c_theta, c_phi c_theta)
    psid = VA / 150.0
    ph, th = right.x[6], right.x[7]
    np.testing.assert_allclose(right.x[9:12], psid * np.array(
        [-np.sin(th), np.sin(ph) * np.cos(th), np.cos(ph) * np.cos(th)]), atol=1e-9)


def test_longitudinal_modes_are_stable_short_period_faster(model, level):
    a, b = fw.linearize_longitudinal(model, level)
    assert a.shape == (5, 5) and b.shape == (5, 2)
    eig = np.linalg.eigvals(a)
    pairs = sorted([lam for lam in eig if lam.imag > 1e-6], key=abs)
    assert len(pairs) == 2, eig
    phugoid, short = pairs
    assert phugoid.real < 0 and short.real < 0
    assert abs(short) > 3 * abs(phugoid)
    # against textbook approximations from the published derivatives (not the model code):
    p = {k: v[0] for k, v in fw.AEROSONDE.items()}
    qs = 0.5 * p["rho"] * VA ** 2 * p["S_wing"]
    m_alpha = qs * p["c"] * p["C_m_alpha"] / p["Jy"]
    m_q = qs * p["c"] * p["C_m_q"] * p["c"] / (2 * VA) / p["Jy"]
    z_alpha = -qs * p["C_L_alpha"] / p["mass"]
    w_sp = np.sqrt(z_alpha * m_q / VA - m_alpha)  # short-period approximation
    assert abs(abs(short) - w_sp) / w_sp < 0.1
    w_ph = np.sqrt(2) * p["g"] / VA  # Lanchester's phugoid frequency
    assert abs(abs(phugoid) - w_ph) / w_ph < 0.15
    # h is a pure integrator: one zero eigenvalue
    assert min(abs(eig)) < 1e-9


def test_lateral_modes(model, level):
    a, b = fw.linearize_lateral(model, level)
    assert a.shape == (5, 5) and b.shape == (5, 2)
    eig = np.linalg.eigvals(a)
    real = sorted([lam.real for lam in eig if abs(lam.imag) < 1e-9])
    dutch = [lam for lam in eig if lam.imag > 1e-6]
    assert len(dutch) == 1 and dutch[0].real < 0  # a damped dutch roll
    assert real[0] < -5  # a fast, stable roll subsidence
    assert min(abs(eig)) < 1e-9  # heading is a pure integrator


def _fd_jacobians(model, x, u, h=1e-6):
    a = np.column_stack([(model.rhs(x + h * e, u) - model.rhs(x - h * e, u)) / (2 * h)
                         for e in np.eye(12)])
    b = np.column_stack([(model.rhs(x, u + h * e) - model.rhs(x, u - h * e)) / (2 * h)
                         for e in np.eye(4)])
    return a, b


def test_linearize_agrees_with_finite_differences(model):
    tr = fw.trim(model, VA, np.radians(5.0), 150.0)
    x = tr.x + np.array([5, -3, -100, 0.3, 0.5, -0.4, 0.05, -0.02, 0.7, 0.1, -0.05, 0.02])
    for xp in (tr.x, x):
        a, b = model.linearize(xp, tr.u)
        a_fd, b_fd = _fd_jacobians(model, xp, tr.u)
        np.testing.assert_allclose(a, a_fd, atol=1e-6 * (1 + np.abs(a_fd).max()))
        np.testing.assert_allclose(b, b_fd, atol=1e-6 * (1 + np.abs(b_fd).max()))
    a_lon, _ = fw.linearize_longitudinal(model, tr)
    a_fd, _ = _fd_jacobians(model, tr.x, tr.u)
    # h = -down: dh_dot/du = -d(down_dot)/du, d(u_dot)/dh = -d(u_dot)/d(down)
    np.testing.assert_allclose(a_lon[4, 0], -a_fd[2, 3], atol=1e-6)
    np.testing.assert_allclose(a_lon[0, 4], -a_fd[3, 2], atol=1e-6)
    np.testing.assert_allclose(a_lon[2, 1], a_fd[10, 5], atol=1e-6)


def test_rigid_body_without_air_is_ballistic_and_torque_free():
    # rho = 0 and no thrust: gravity only. Closed forms: parabola in NED, constant
    # angular momentum C J omega in NED, constant rotational kinetic energy.
    m = fw.fixedwing({"rho": 0.0})
    x0 = np.array([0, 0, -100, 20, 1, 2, 0.2, 0.1, 0.3, 0.4, -0.3, 0.5])
    t = np.linspace(0, 2, 41)
    sim = simulate(m, x0, t, np.zeros((40, 4)))
    p = {k: v[0] for k, v in fw.AEROSONDE.items()}
    jm = np.array([[p["Jx"], 0, -p["Jxz"]], [0, p["Jy"], 0], [-p["Jxz"], 0, p["Jz"]]])

    def c_nb(x):
        return spatial.euler_to_matrix([x[8], x[7], x[6]], "zyx")

    v0 = c_nb(x0) @ x0[3:6]
    h0 = c_nb(x0) @ jm @ x0[9:12]
    e0 = 0.5 * x0[9:12] @ jm @ x0[9:12]
    for tk, xk in zip(t, sim.x):
        ballistic = x0[:3] + v0 * tk + 0.5 * np.array([0, 0, 9.81]) * tk ** 2
        np.testing.assert_allclose(xk[:3], ballistic, atol=1e-6)
        np.testing.assert_allclose(c_nb(xk) @ jm @ xk[9:12], h0, atol=1e-8)
        np.testing.assert_allclose(0.5 * xk[9:12] @ jm @ xk[9:12], e0, atol=1e-8)


def test_euler_kinematics_match_spatial_rate_map(model):
    # the model's (phi, theta, psi) rates against models.spatial's ZYX body-frame E inverse
    x = np.array([0, 0, 0, 25, 0, 2, 0.3, -0.2, 0.9, 0.4, -0.3, 0.5])
    xdot = model.rhs(x, [0, 0, 0, 0.4])
    einv = spatial.euler_rate_matrix_inverse([x[8], x[7], x[6]], "zyx", "body")
    rates = einv @ x[9:12]  # (psi_dot, theta_dot, phi_dot)
    np.testing.assert_allclose(xdot[6:9], rates[::-1], atol=1e-12)


def test_wind_enters_through_the_airspeed(model):
    # forces depend on the air-relative velocity only: with zero rates and body x pointing
    # north (phi = theta = psi = 0), ground velocity u + 7 in a 7 m/s north wind (or a 7 m/s
    # body-x gust) gives the same accelerations as u in still air
    x = np.array([0, 0, 0, 25, 0, 1.0, 0, 0, 0, 0, 0, 0])
    u = [-0.1, 0, 0, 0.4]
    still = model.rhs(x, u)
    xw = x.copy()
    xw[3] += 7.0
    windy = model.rhs(xw, u, {"wind_n": 7.0})
    np.testing.assert_allclose(windy[3:], still[3:], atol=1e-12)
    gusty = model.rhs(xw, u, {"gust_u": 7.0})
    np.testing.assert_allclose(gusty[3:], still[3:], atol=1e-12)


def test_symbolic_model_and_bad_requests(model):
    x, u, _ = model.symbols()
    assert isinstance(model.rhs(x, u), ca.SX)
    with pytest.raises(InvalidInputError):
        fw.trim(model, -3.0)
    with pytest.raises(InvalidInputError):
        fw.trim(model, VA, np.pi)
    with pytest.raises(InvalidInputError):
        fw.fixedwing({"wingspan": 3.0})
    with pytest.raises(SolverError) as info:
        fw.trim(model, 5.0)  # far below stall speed: no trim within the input bounds
    assert info.value.stats


def test_elevator_doublet_response_returns_to_trim(model, level):
    t = np.linspace(0.0, 40.0, 401)
    controls = fw.elevator_doublet(t, level, amplitude=0.05, start=1.0, width=0.5)
    assert controls.shape == (400, 4)
    np.testing.assert_allclose(controls[[0, 10, 15, 20], 0] - level.u[0], [0, 0.05, -0.05, 0])
    np.testing.assert_allclose(controls[:, 1:], np.tile(level.u[1:], (400, 1)))
    sim = simulate(model, level.x, t, controls)
    # the doublet excites the short period (pitch rate) and leaves lateral states untouched
    assert np.abs(sim.x[:, 10]).max() > 0.1
    np.testing.assert_allclose(sim.x[:, [4, 6, 8, 9, 11]], 0.0, atol=1e-8)
    # a stable aircraft returns to its trim (up to an altitude offset)
    np.testing.assert_allclose(sim.x[-1, 3:12], level.x[3:12], atol=1e-3)


def test_failed_trim_reports_a_failure_status_not_ipopt_success(model):
    # 5 m/s is far below the Aerosonde's stall speed: IPOPT may converge to a least-squares
    # minimum with a non-zero residual; that is a failed trim, never "Solve_Succeeded"
    with pytest.raises(SolverError) as info:
        fw.trim(model, 5.0)
    assert info.value.status == "trim_not_found"
    assert "Solve_Succeeded" not in info.value.status
    assert "ipopt" in info.value.stats and info.value.stats["ipopt"]
