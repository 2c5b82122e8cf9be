"""The OCP examples and their models, checked against outside truth.

* cart-pole (``models.cartpole``): the equations of PROBLEMS.md written out again here; energy
  conserved without force (physics); the swing-up P1 objective 58.888336 (every tool of the
  shared benchmark) under the specified guess with multiple shooting RK4, N = 100.
* brachistochrone: the analytic cycloid, itself checked by quadrature of ∫ ds / v along the arc
  and by the classic closed form from rest; the solved time and path against it.
* arm, car, truck, quadrotor, fixed-wing: lower bounds from physics (rate limit, thrust-to-weight,
  speed limit), agreement of two solvers or two transcriptions, geometry recomputed here
  (window, dock, clearance), rolling constraints.
Every solved trajectory is validated by simulation (``traj.validate``) and the report printed.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from models import simulate
from models.brachistochrone import brachistochrone, cycloid
from models.cartpole import CARTPOLE_KELLY, cartpole, cartpole_energy, cartpole_rhs
from ocp.errors import InvalidInputError
from ocp.transcription import Collocation, HermiteSimpson


def _report(run) -> None:
    print(run.summary())
    for rep in run.reports:
        assert rep.ok, rep.summary()
    assert run.converged


# ====================================================================== cart-pole model
def _problems_md_rhs(x, u):
    """PROBLEMS.md, shared cart-pole model (Kelly 2017 Appendix E), typed in again."""
    m1, m2, l, g = 1.0, 0.3, 0.5, 9.81  # noqa: E741
    q2, dq2 = x[1], x[3]
    ddq1 = (l * m2 * np.sin(q2) * dq2 ** 2 + u + m2 * g * np.cos(q2) * np.sin(q2)) / (
        m1 + m2 * (1 - np.cos(q2) ** 2))
    ddq2 = -(l * m2 * np.cos(q2) * np.sin(q2) * dq2 ** 2 + u * np.cos(q2)
             + (m1 + m2) * g * np.sin(q2)) / (l * m1 + l * m2 * (1 - np.cos(q2) ** 2))
    return np.array([x[2], x[3], ddq1, ddq2])


def test_cartpole_matches_problems_md():
    model = cartpole()
    assert model.state_names == ("q1", "q2", "dq1", "dq2")
    np.testing.assert_array_equal(model.p_nominal, [1.0, 0.3, 0.5, 9.81])
    np.testing.assert_array_equal(model.u_ub, [20.0])
    np.testing.assert_array_equal(model.x_ub[:1], [2.0])
    rng = np.random.default_rng(1)
    for _ in range(20):
        x = rng.uniform(-3, 3, 4)
        u = rng.uniform(-20, 20)
        expected = _problems_md_rhs(x, u)
        np.testing.assert_allclose(model.rhs(x, [u]), expected, rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(cartpole_rhs(x, [u]), expected, rtol=1e-13, atol=1e-12)
    # symbols in, symbols out
    xs = ca.SX.sym("x", 4)
    assert isinstance(cartpole_rhs(xs, ca.SX.sym("u")), ca.SX)


def test_cartpole_parameters_stay_parameters():
    model = cartpole()
    x = np.array([0.1, 0.7, -0.3, 0.4])
    heavier = [2.0, 0.3, 0.5, 9.81]
    # a heavier cart accelerates less under the same force (hanging pole, no gravity torque)
    x_down = np.array([0.0, 0.0, 0.0, 0.0])
    a1 = model.rhs(x_down, [1.0])[2]
    a2 = model.rhs(x_down, [1.0], heavier)[2]
    assert a1 == pytest.approx(1.0 / 1.0) and a2 == pytest.approx(1.0 / 2.0)
    assert not np.allclose(model.rhs(x, [0.0]), model.rhs(x, [0.0], heavier))
    with pytest.raises(InvalidInputError):
        cartpole(m1=-1.0)


def test_cartpole_conserves_energy_without_force():
    model = cartpole()
    t = np.linspace(0.0, 3.0, 301)
    sim = simulate(model, [0.0, 2.5, 0.3, 0.0], t, np.zeros((300, 1)))
    e = cartpole_energy(sim.x)
    assert np.max(np.abs(e - e[0])) < 1e-6 * max(1.0, abs(e[0]))
    # and the energy changes at the power of the force: dE/dt = F dq1
    x = np.array([0.2, 1.0, 0.5, -0.7])
    f = model.rhs(x, [3.0])
    grad = np.array([(cartpole_energy(x + 1e-6 * e_) - cartpole_energy(x - 1e-6 * e_)) / 2e-6
                     for e_ in np.eye(4)])
    assert grad @ f == pytest.approx(3.0 * x[2], rel=1e-7)
    assert CARTPOLE_KELLY["m2"] == 0.3


# ====================================================================== cart-pole swing-up
def test_cartpole_swingup_p1_objective():
    from ocp.demos.swingup import cartpole_swingup

    run = cartpole_swingup()
    _report(run)
    assert run.objective == pytest.approx(58.888336, rel=1e-6)
    traj = run.traj
    np.testing.assert_allclose(traj.x[-1], [1.0, np.pi, 0.0, 0.0], atol=1e-8)
    assert np.max(np.abs(traj.u)) <= 20.0 + 1e-9
    # ∫ u² with piecewise-constant u recomputed here
    assert 0.02 * np.sum(traj.u ** 2) == pytest.approx(58.888336, rel=1e-6)


def test_cartpole_swingup_fatrop_and_collocation_agree():
    from ocp.demos.swingup import cartpole_swingup

    ms = cartpole_swingup(solver="fatrop")
    _report(ms)
    assert ms.objective == pytest.approx(58.888336, rel=1e-6)
    hs = cartpole_swingup(transcription=HermiteSimpson())
    col = cartpole_swingup(transcription=Collocation(3))
    _report(hs)
    _report(col)
    # two fourth-order-or-better collocations of the same continuous problem agree closely
    assert hs.objective == pytest.approx(col.objective, rel=1e-5)


# ====================================================================== brachistochrone
def test_cycloid_against_quadrature_and_closed_form():
    g = 9.81
    for v0 in (0.0, 0.5, 2.0):
        c = cycloid(2.0, 1.0, g=g, v0=v0)
        pts = c.path(3)
        np.testing.assert_allclose(pts[0], [0.0, 0.0], atol=1e-10)
        np.testing.assert_allclose(pts[-1], [2.0, 1.0], atol=1e-10)
        r, cy = c.radius, c.cusp[1]

        def dt(phi, r=r, cy=cy, v0=v0):
            ds = r * np.hypot(1 - np.cos(phi), np.sin(phi))
            y = cy + r * (1 - np.cos(phi))
            return ds / np.sqrt(max(v0 ** 2 + 2 * g * y, 1e-300))

        t_quad = quad(dt, c.phi_start, c.phi_end, limit=200)[0]
        assert c.time == pytest.approx(t_quad, rel=1e-8)
        assert cy == pytest.approx(-v0 ** 2 / (2 * g))
    # from rest: (φ - sin φ)/(1 - cos φ) = x/y, R = y/(1 - cos φ), T = sqrt(R/g) φ
    phi = brentq(lambda f: (f - np.sin(f)) - 2.0 * (1 - np.cos(f)), 0.1, 2 * np.pi - 1e-9)
    radius = 1.0 / (1 - np.cos(phi))
    assert cycloid(2.0, 1.0, v0=0.0).time == pytest.approx(np.sqrt(radius / g) * phi, rel=1e-12)


def test_brachistochrone_model_speed_from_energy():
    m = brachistochrone(g=9.81, v0=0.5)
    xd = m.rhs([0.3, 0.8], [0.4])
    v = np.sqrt(0.25 + 2 * 9.81 * 0.8)
    np.testing.assert_allclose(xd, [v * np.sin(0.4), v * np.cos(0.4)], rtol=1e-14)
    with pytest.raises(InvalidInputError):
        brachistochrone(v0=-1.0)


def test_brachistochrone_time_against_cycloid():
    from ocp.demos.swingup import brachistochrone_descent

    run, exact = brachistochrone_descent()
    _report(run)
    assert run.objective == pytest.approx(exact.time, abs=1e-6)
    assert run.extras["max distance from the cycloid at the nodes [m]"] < 1e-5
    hs, _ = brachistochrone_descent(transcription=HermiteSimpson())
    _report(hs)
    assert hs.objective == pytest.approx(exact.time, abs=1e-5)


# ====================================================================== arm
def test_arm_min_time_respects_limits_and_bound():
    from ocp.demos.arm_min_time import Q_A, Q_B, arm_min_time

    run = arm_min_time()
    _report(run)
    ch = run.traj.model.meta["chain"]
    # no joint can move faster than its rate limit: T >= max |Δq| / qd_max
    bound = float(np.max(np.abs(Q_B - Q_A) / ch.qd_max))
    assert run.traj.duration >= bound
    # a minimum-time motion is limit-bound: some torque or rate limit is reached
    assert max(run.extras["peak |tau|/tau_max"],
               run.extras["peak |qd|/qd_max (simulated)"]) > 0.98
    np.testing.assert_allclose(run.traj.x[-1, :6], Q_B, atol=1e-8)


# ====================================================================== car and truck
def test_car_parking_reaches_the_slot_without_collision():
    from ocp.demos.ocp_vehicles import CAR, car_parking

    run, parked = car_parking()
    _report(run)
    traj = run.traj
    # clearance recomputed here on a fine grid of the simulated motion: every corner of the
    # footprint stays outside every obstacle disc
    rep = run.reports[0]
    worst = np.inf
    for X, Y, th in rep.x_sim[:, :3]:
        for cx, cy in CAR.discs(X, Y, th):
            d = np.min(np.hypot(parked[:, 0] - cx, parked[:, 1] - cy)) - 2 * CAR.radius
            worst = min(worst, d)
    assert worst > -1e-4
    # a speed limit of 0.5 m/s bounds the time below by distance / speed
    dist = np.hypot(*(traj.x[-1, :2] - traj.x[0, :2]))
    assert traj.duration >= dist / 0.5
    assert run.extras["rolling-constraint residual [m/s]"] < 1e-12
    other, _ = car_parking(solver="fatrop")
    assert other.objective == pytest.approx(run.objective, rel=1e-6)


def test_truck_trailer_parks_in_the_dock():
    from ocp.demos.ocp_vehicles import DOCK_HALF_WIDTH, TRAILER, WALL_RADIUS, truck_trailer_parking

    run, walls = truck_trailer_parking(N=50, solver="fatrop")
    _report(run)
    x = run.traj.x[-1]
    L1 = 1.5
    th1 = x[2] - x[3]
    trailer_axle = x[:2] - L1 * np.array([np.cos(th1), np.sin(th1)])
    np.testing.assert_allclose(trailer_axle, [0.0, -2.0], atol=1e-8)
    assert th1 == pytest.approx(np.pi / 2, abs=1e-8)
    # the trailer's footprint lies between the walls at the end
    corners = TRAILER.outline(*trailer_axle, th1)
    assert np.all(np.abs(corners[:, 0]) < DOCK_HALF_WIDTH - WALL_RADIUS)
    assert run.extras["min clearance on the fine grid [m]"] >= 0.0
    assert run.extras["rolling-constraint residual [m/s]"] < 1e-12
    assert len(walls) > 0


# ====================================================================== quadrotor
def test_quadrotor_window_solvers_agree_and_time_bound():
    from models.quadrotor import CRAZYFLIE_2
    from ocp.demos.ocp_vehicles import QUAD_CLEARANCE, WALL_X, WINDOW, quadrotor_window

    run = quadrotor_window()
    _report(run)
    other = quadrotor_window(solver="fatrop")
    _report(other)
    assert other.objective == pytest.approx(run.objective, rel=1e-6)
    sol = run.traj
    mid = sol.phases[0].x[-1]
    yc, zc, w, h = WINDOW
    assert mid[0] == pytest.approx(WALL_X, abs=1e-9)
    assert abs(mid[1] - yc) <= w / 2 - QUAD_CLEARANCE + 1e-8
    assert abs(mid[2] - zc) <= h / 2 - QUAD_CLEARANCE + 1e-8
    # thrust-to-weight 2.25 (the Crazyflie parameters' rotor limit) bounds the horizontal
    # acceleration by g sqrt(2.25² - 1); rest to rest over 3 m then takes >= 2 sqrt(3 / a)
    p = CRAZYFLIE_2
    g = float(sol.phases[0].model.p_nominal[7])
    tw = 4 * p.thrust_coeff * p.rotor_speed_max ** 2 / (p.mass * g)
    a = g * np.sqrt(tw ** 2 - 1)
    assert tw == pytest.approx(2.25, rel=1e-3)
    assert sum(sol.durations) >= 2 * np.sqrt(3.0 / a)


# ====================================================================== fixed-wing
def test_fixedwing_climb_turn_two_collocations_agree():
    from ocp.demos.ocp_vehicles import CLIMB, TURN, fixedwing_climb_turn

    run = fixedwing_climb_turn(N=40, transcription=Collocation(5, control="collocated"))
    _report(run)
    other = fixedwing_climb_turn(N=30, transcription=Collocation(6, "radau",
                                                                 control="collocated"))
    _report(other)
    assert other.objective == pytest.approx(run.objective, rel=1e-5)
    x = run.traj.x[-1]
    assert -x[2] == pytest.approx(CLIMB, abs=1e-8)
    assert x[8] == pytest.approx(TURN, abs=1e-8)

