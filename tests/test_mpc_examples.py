"""The MPC examples (``examples/mpc_*.py``) reach their goals.

Every number asserted comes from the problem statements: the shared benchmark P2
(benchmarks/PROBLEMS.md: closed-loop cost 5.1857170, final error 0.00386, |u| <=
20 N, |q1| <= 2 m), the rotor limits of the Iris (PX4 iris.sdf: b = 5.84e-6 N/(rad/s)², 1100
rad/s), the TurtleBot3 Burger footprint (138 mm x 178 mm) and wheel-speed bound (0.22 m/s /
0.033 m), obstacle positions and torque limits as stated in each example. Plant logs are
re-simulated by independent means (numpy RK4 of Kelly's equations, closed-form unicycle arcs,
the textbook two-link equations with scipy) before constraints are checked on them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from examples_loader import load_example
from scipy.integrate import solve_ivp

P2_COST = 5.1857170          # PROBLEMS.md, P2
P2_FINAL_ERROR = 0.00386     # PROBLEMS.md, P2
X_REF = np.array([0.0, np.pi, 0.0, 0.0])
Q = np.diag([1.0, 10.0, 0.1, 0.1])
R = 0.01


# ---------------------------------------------------------------------- cart-pole (P2)
def _kelly_rhs(x: np.ndarray, u: float) -> np.ndarray:
    """Kelly (2017) eqs. E.1-E.2, m1 = 1, m2 = 0.3, l = 0.5, g = 9.81 (PROBLEMS.md)."""
    m1, m2, ll, g = 1.0, 0.3, 0.5, 9.81
    s, c = np.sin(x[1]), np.cos(x[1])
    den = m1 + m2 * (1 - c * c)
    dd1 = (ll * m2 * s * x[3] ** 2 + u + m2 * g * c * s) / den
    dd2 = -(ll * m2 * c * s * x[3] ** 2 + u * c + (m1 + m2) * g * s) / (ll * den)
    return np.array([x[2], x[3], dd1, dd2])


def _rk4_plant(x: np.ndarray, u: float, dt: float = 0.05, sub: int = 10) -> np.ndarray:
    h = dt / sub
    for _ in range(sub):
        k1 = _kelly_rhs(x, u)
        k2 = _kelly_rhs(x + h / 2 * k1, u)
        k3 = _kelly_rhs(x + h / 2 * k2, u)
        k4 = _kelly_rhs(x + h * k3, u)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


@pytest.mark.parametrize("scheme, options, rel_tol", [
    ("rti", {}, 1e-5),                       # one Gauss-Newton QP per step: +6.0e-6
    ("sqp", {}, 1e-6),                       # converged: P2's value
    ("nlp", {"solver": "ipopt"}, 1e-6),
    ("nlp", {"solver": "fatrop"}, 1e-6),
])
def test_cartpole_p2(scheme: str, options: dict, rel_tol: float) -> None:
    log = load_example("mpc_cartpole").stabilise(scheme=scheme, **options)
    assert log.x.shape == (101, 4) and log.failures == 0
    # the plant log is the P2 plant (numpy RK4, 10 substeps) driven by the logged inputs
    np.testing.assert_allclose(log.x[0], [0.0, np.pi - 0.2, 0.0, 0.0], atol=0)
    for k in range(100):
        x = _rk4_plant(log.x[k], float(log.u[k, 0]))
        np.testing.assert_allclose(log.x[k + 1], x, rtol=0, atol=1e-12)
    cost = sum((log.x[k] - X_REF) @ Q @ (log.x[k] - X_REF) + R * log.u[k, 0] ** 2
               for k in range(100))
    assert abs(cost - P2_COST) <= rel_tol * P2_COST
    # P2's final error is published to 3 digits: within half a unit of the last one
    assert abs(float(np.linalg.norm(log.x[-1] - X_REF)) - P2_FINAL_ERROR) <= 5e-6
    assert np.all(np.abs(log.u) <= 20.0 + 1e-9)
    assert np.all(np.abs(log.x[:, 0]) <= 2.0)


# ---------------------------------------------------------------------- quadrotor
@pytest.fixture(scope="module")
def quad_run(tmp_path_factory) -> dict:
    return load_example("mpc_quadrotor_figure8").main(tmp_path_factory.mktemp("quad"),
                                                      duration=6.0)


def _figure8(t: float) -> np.ndarray:
    """Gerono's lemniscate of the example: 1.5 m, 8 s per lap, 1 m up."""
    w = 2 * np.pi / 8.0
    return np.array([1.5 * np.sin(w * t), 1.5 * np.sin(w * t) * np.cos(w * t), 1.0])


def test_quadrotor_figure8(quad_run: dict) -> None:
    log = quad_run["log"]
    assert log.x.shape == (121, 13) and log.failures == 0
    # the controller's model is 10 % heavier than the plant (Iris: 1.5 kg)
    m_ctrl = quad_run["mpc"].model.p_nominal[quad_run["mpc"].model.param_index("m")]
    m_plant = log.model.p_nominal[log.model.param_index("m")]
    assert m_plant == pytest.approx(1.5) and m_ctrl == pytest.approx(1.65)
    # rotor thrust limits b ω_max² of the Iris, applied inputs inside them and reached
    t_max = 5.84e-6 * 1100.0 ** 2
    assert np.all(log.u >= -1e-9) and np.all(log.u <= t_max + 1e-9)
    assert np.any(log.u >= t_max - 1e-6)
    # tracking goal: within 0.1 m of the figure-eight after the first 2 s
    err = np.array([np.linalg.norm(log.x[k, :3] - _figure8(t)) for k, t in enumerate(log.t)])
    assert np.max(err[log.t >= 2.0]) <= 0.10
    # the unit quaternion stays unit on the plant
    assert np.max(np.abs(np.linalg.norm(log.x[:, 6:10], axis=1) - 1.0)) <= 1e-6
    # the reference varies over the horizon: a late prediction follows the figure-eight
    k = max(log.predictions)
    pred = log.predictions[k]
    ref = np.array([_figure8(t) for t in pred.t])
    assert np.sum(np.linalg.norm(np.diff(ref, axis=0), axis=1)) > 0.5   # moves > 0.5 m
    assert np.max(np.linalg.norm(pred.x[:, :3] - ref, axis=1)) <= 0.15


# ---------------------------------------------------------------------- differential drive
OBSTACLES = ((1.0, 0.04, 0.20), (2.3, -0.05, 0.25))   # as stated in the example (x, y, r), m
ROBOT_RADIUS = 0.5 * np.hypot(0.138, 0.178)           # TurtleBot3 Burger footprint
WHEEL_R, TRACK = 0.033, 0.160                          # TurtleBot3 Burger, m


def _arc(pose: np.ndarray, wr: float, wl: float, tau: np.ndarray) -> np.ndarray:
    """Closed-form pose after tau s with constant wheel speeds (unicycle arc)."""
    v = WHEEL_R * (wr + wl) / 2
    om = WHEEL_R * (wr - wl) / TRACK
    x, y, th = pose
    if abs(om) < 1e-12:
        return np.stack([x + v * tau * np.cos(th), y + v * tau * np.sin(th),
                         th + 0 * tau], axis=1)
    return np.stack([x + v / om * (np.sin(th + om * tau) - np.sin(th)),
                     y - v / om * (np.cos(th + om * tau) - np.cos(th)), th + om * tau], axis=1)


def test_diffdrive_obstacles(tmp_path: Path) -> None:
    log = load_example("mpc_diffdrive_obstacles").main(tmp_path)["log"]
    assert log.failures == 0
    dt = log.t[1] - log.t[0]
    tau = np.linspace(0.0, dt, 11)
    clearance = np.inf
    for k in range(log.u.shape[0]):
        arc = _arc(log.x[k], float(log.u[k, 0]), float(log.u[k, 1]), tau)
        np.testing.assert_allclose(arc[-1], log.x[k + 1], atol=1e-7)   # CVODES plant
        for ox, oy, ro in OBSTACLES:
            d = np.hypot(arc[:, 0] - ox, arc[:, 1] - oy) - ro - ROBOT_RADIUS
            clearance = min(clearance, float(np.min(d)))
    assert clearance >= 0.0          # never touched an obstacle, between samples included
    assert np.all(np.abs(log.u) <= 0.22 / 0.033 + 1e-9)
    assert np.hypot(log.x[-1, 0] - 3.5, log.x[-1, 1]) <= 0.05
    # the obstacles were in the way: the straight path would have hit the first one
    assert abs(OBSTACLES[0][1]) < OBSTACLES[0][2] + ROBOT_RADIUS
    assert np.max(np.abs(log.x[:, 1])) > 0.2


# ---------------------------------------------------------------------- arm
def _two_link_rhs(x: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Planar two-link arm of uniform 1 m, 1 kg rods, angles from the vertical (x = l sin q,
    z = l cos q), gravity -z: M(q) q̈ + c(q, q̇) + ∂V/∂q = τ (textbook Lagrange form)."""
    m, ll, g = 1.0, 1.0, 9.81
    lc, inertia = ll / 2, m * ll ** 2 / 12
    q1, q2, d1, d2 = x
    c2, s2 = np.cos(q2), np.sin(q2)
    m11 = m * lc ** 2 + inertia + m * (ll ** 2 + lc ** 2 + 2 * ll * lc * c2) + inertia
    m12 = m * (lc ** 2 + ll * lc * c2) + inertia
    m22 = m * lc ** 2 + inertia
    h = m * ll * lc * s2
    cor = np.array([-h * (2 * d1 * d2 + d2 ** 2), h * d1 ** 2])
    grav = np.array([-m * g * lc * np.sin(q1) - m * g * (ll * np.sin(q1) + lc * np.sin(q1 + q2)),
                     -m * g * lc * np.sin(q1 + q2)])
    qdd = np.linalg.solve([[m11, m12], [m12, m22]], tau - cor - grav)
    return np.array([d1, d2, *qdd])


def test_arm_tracking(tmp_path: Path) -> None:
    log = load_example("mpc_arm_tracking").main(tmp_path)["log"]
    assert log.failures == 0
    tau_max = np.array([25.0, 7.0])   # the limits stated in the example
    dt = log.t[1] - log.t[0]
    for k in range(0, log.u.shape[0], 15):   # the plant is the arm (independent equations)
        sol = solve_ivp(lambda t, x, k=k: _two_link_rhs(x, log.u[k]), (0.0, dt), log.x[k],
                        rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(sol.y[:, -1], log.x[k + 1], atol=1e-7)
    assert np.all(np.abs(log.u) <= tau_max + 1e-9)
    assert np.any(np.abs(log.u) >= tau_max - 1e-6)     # the limits bind
    w = 2 * np.pi / 4.0
    late = log.t >= log.t[-1] - 2.0
    t = log.t[late]
    q_ref = np.stack([np.pi / 2 + 0.5 * np.sin(w * t), -0.6 + 0.5 * np.sin(w * t)], axis=1)
    assert np.max(np.abs(log.x[late, :2] - q_ref)) <= 0.01


# ---------------------------------------------------------------------- fixed wing
def test_fixedwing_manoeuvre() -> None:
    log = load_example("mpc_fixedwing").climb_and_turn()
    assert log.failures == 0
    x0, xf = log.x[0], log.x[-1]
    assert np.linalg.norm(x0[3:6]) == pytest.approx(25.0, abs=1e-9)      # trim airspeed
    assert -(xf[2] - x0[2]) == pytest.approx(10.0, abs=0.5)              # climbed 10 m
    assert np.degrees(xf[8] - x0[8]) == pytest.approx(60.0, abs=1.0)     # turned 60°
    assert np.linalg.norm(xf[3:6]) == pytest.approx(25.0, abs=1.0)
    bank = np.abs(log.x[:, 6])
    assert np.max(bank) <= np.radians(35.0 + 1.0)                         # soft bank bound
    # a coordinated 20°/s turn at 25 m/s needs atan(V ψ̇ / g) = 41.7° of bank: the bound binds
    assert np.degrees(np.arctan(25.0 * np.radians(20.0) / 9.81)) > 40.0
    assert np.max(bank) >= np.radians(35.0 - 1.0)
    lb = np.array([-np.radians(30.0)] * 3 + [0.0])
    ub = np.array([np.radians(30.0)] * 3 + [1.0])
    assert np.all(log.u >= lb - 1e-9) and np.all(log.u <= ub + 1e-9)
