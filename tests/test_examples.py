"""The examples (``examples/*.py``), each run through its ``main`` in a temporary folder and
checked here against outside truth, recomputed from what it returns (trajectories, logs,
simulations), never from the verdicts the example computes for itself.

* rules: every example is written with the public API (nothing of the demo package, no
  underscore names), has a docstring, a ``main(outdir, ...)`` and a ``__main__`` entry point;
* cart-pole (``models.cartpole``): the equations of PROBLEMS.md written out again here; energy
  conserved without force (physics); P1's objective 58.888336 (every tool of the shared
  benchmark), the plan re-simulated by scipy with those typed-in equations;
* brachistochrone: the analytic cycloid, itself checked by quadrature and by the classic closed
  form from rest; the solved time and nodes against it;
* PUMA fall: energy conservation recomputed, the motion re-integrated by scipy;
* arm, car, truck, quadrotor, fixed-wing: lower bounds from physics (rate limit, thrust-to-
  weight, speed limit), two solvers or transcriptions agreeing, geometry (clearance, dock,
  window) and rolling constraints recomputed here with plain numpy on the simulated motion;
* wheeled robots, flip, trim, IK, timing, WBID, batch: closed forms (circle radius, steady
  turn), attitude from the quaternion, trim derivatives, finite-difference modes, forward
  kinematics of the IK answers, RNEA torques, contact forces re-evaluated;
* estimation (fit, EKF/MHE, multi-stage and offset-free MPC): tests/test_examples_estimation.py.
"""

from __future__ import annotations

import ast

import casadi as ca
import numpy as np
import pytest
from examples_loader import EXAMPLES, load_example
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq

from models import simulate
from models.brachistochrone import brachistochrone, cycloid
from models.cartpole import CARTPOLE_KELLY, cartpole, cartpole_energy, cartpole_rhs
from ocp import Collocation, HermiteSimpson, MultipleShooting, solve
from ocp.errors import InvalidInputError

G = 9.81


def _figures_written(result: dict) -> None:
    for path in result["figures"]:
        assert path.is_file(), path


# ====================================================================== rules
@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.py")), ids=lambda p: p.stem)
def test_every_example_is_written_with_the_public_api(path):
    tree = ast.parse(path.read_text())
    assert ast.get_docstring(tree), f"{path.name}: module docstring"
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if module == "__future__":
                continue
            assert module.split(".")[:2] != ["ocp", "demos"], f"{path.name} imports {module}"
            assert not any(part.startswith("_") for part in module.split(".")), module
            assert not any(a.name.startswith("_") for a in node.names), (path.name, module)
        elif isinstance(node, ast.Import):
            assert not any(a.name.split(".")[:2] == ["ocp", "demos"] for a in node.names), (
                path.name)
    if path.stem == "batch_factories":       # the factory module of the batch examples
        return
    mains = [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "main"]
    assert mains and mains[0].args.args[0].arg == "outdir", f"{path.name}: main(outdir, ...)"
    assert "__main__" in path.read_text(), path.name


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
def _resimulate_zoh(rhs, traj, rtol=1e-10):
    """The plan's controls (piecewise constant) applied by scipy's DOP853 to ``rhs``."""
    x = traj.x[0]
    for k in range(len(traj.t) - 1):
        x = solve_ivp(lambda t, y, k=k: rhs(y, float(traj.u[k, 0]) if traj.nu == 1
                                            else traj.u[k]),
                      (traj.t[k], traj.t[k + 1]), x, method="DOP853", rtol=rtol,
                      atol=rtol).y[:, -1]
    return x


def test_cartpole_swingup_p1_objective(tmp_path):
    result = load_example("cartpole_swingup").main(tmp_path, compare=False)
    traj = result["traj"]
    assert traj.converged
    assert traj.cost == pytest.approx(58.888336, rel=1e-6)          # P1, published
    assert 0.02 * np.sum(traj.u ** 2) == pytest.approx(58.888336, rel=1e-6)   # ∫ u², here
    np.testing.assert_allclose(traj.x[-1], [1.0, np.pi, 0.0, 0.0], atol=1e-8)
    assert np.max(np.abs(traj.u)) <= 20.0 + 1e-9
    # the plan's forces drive PROBLEMS.md's equations (typed in here) to the upright goal;
    # one RK4 step of 0.02 s has a local error ~ h^5 |x^(5)| ~ 1e-6, accumulated over 100
    # steps: 1e-3 covers it with a margin
    np.testing.assert_allclose(_resimulate_zoh(_problems_md_rhs, traj),
                               [1.0, np.pi, 0.0, 0.0], atol=1e-3)
    _figures_written(result)


def test_cartpole_swingup_fatrop_and_collocation_agree():
    ex = load_example("cartpole_swingup")
    ms = solve(ex.swingup(), MultipleShooting("rk4", 1), "fatrop")
    assert ms.converged and ms.validate().ok
    assert ms.cost == pytest.approx(58.888336, rel=1e-6)
    hs = solve(ex.swingup(), HermiteSimpson())
    col = solve(ex.swingup(), Collocation(3))
    assert hs.validate().ok and col.validate().ok
    # two fourth-order-or-better collocations of the same continuous problem agree closely
    assert hs.cost == pytest.approx(col.cost, rel=1e-5)


# ====================================================================== brachistochrone
def test_cycloid_against_quadrature_and_closed_form():
    for v0 in (0.0, 0.5, 2.0):
        c = cycloid(2.0, 1.0, g=G, v0=v0)
        pts = c.path(3)
        np.testing.assert_allclose(pts[0], [0.0, 0.0], atol=1e-10)
        np.testing.assert_allclose(pts[-1], [2.0, 1.0], atol=1e-10)
        r, cy = c.radius, c.cusp[1]

        def dt(phi, r=r, cy=cy, v0=v0):
            ds = r * np.hypot(1 - np.cos(phi), np.sin(phi))
            y = cy + r * (1 - np.cos(phi))
            return ds / np.sqrt(max(v0 ** 2 + 2 * G * y, 1e-300))

        t_quad = quad(dt, c.phi_start, c.phi_end, limit=200)[0]
        assert c.time == pytest.approx(t_quad, rel=1e-8)
        assert cy == pytest.approx(-v0 ** 2 / (2 * G))
    # from rest: (φ - sin φ)/(1 - cos φ) = x/y, R = y/(1 - cos φ), T = sqrt(R/g) φ
    phi = brentq(lambda f: (f - np.sin(f)) - 2.0 * (1 - np.cos(f)), 0.1, 2 * np.pi - 1e-9)
    radius = 1.0 / (1 - np.cos(phi))
    assert cycloid(2.0, 1.0, v0=0.0).time == pytest.approx(np.sqrt(radius / G) * phi, rel=1e-12)


def test_brachistochrone_model_speed_from_energy():
    m = brachistochrone(g=9.81, v0=0.5)
    xd = m.rhs([0.3, 0.8], [0.4])
    v = np.sqrt(0.25 + 2 * 9.81 * 0.8)
    np.testing.assert_allclose(xd, [v * np.sin(0.4), v * np.cos(0.4)], rtol=1e-14)
    with pytest.raises(InvalidInputError):
        brachistochrone(v0=-1.0)


def test_brachistochrone_time_against_cycloid(tmp_path):
    ex = load_example("brachistochrone")
    result = ex.main(tmp_path, compare=False)
    traj, exact = result["traj"], cycloid(2.0, 1.0, g=G, v0=0.5)
    assert traj.converged and result["report"].ok
    assert traj.duration == pytest.approx(exact.time, abs=1e-6)
    # every node on the analytic cycloid (degree-3 Legendre, N = 40: ~1e-8 m observed)
    dist = np.linalg.norm(traj.x - exact.at_time(traj.t - traj.t[0]), axis=1)
    assert np.max(dist) < 1e-5
    hs = solve(ex.descent(), HermiteSimpson())
    assert hs.validate().ok
    assert hs.duration == pytest.approx(exact.time, abs=1e-5)     # fourth order, N = 40
    _figures_written(result)


# ====================================================================== PUMA 560
def test_puma_fall_conserves_energy_and_matches_scipy(tmp_path):
    result = load_example("puma_falling").main(tmp_path, seconds=0.5)
    x, t = result["x"], result["t"]
    from models.robots import puma560

    chain = puma560()
    q, qd = x[:, :6], x[:, 6:]
    kinetic = chain.batch("kinetic_energy", q, qd)
    energy = kinetic + chain.batch("potential_energy", q)
    assert kinetic.max() > 1.0                                   # it really falls
    # CVODES at 1e-10: T + V constant to 1e-6 of the energy released
    assert np.max(np.abs(energy - energy[0])) < 1e-6 * kinetic.max()
    model = chain.model(friction=False)
    ref = solve_ivp(lambda _, y: model.rhs(y, np.zeros(6)), (0.0, t[-1]), x[0],
                    method="DOP853", rtol=1e-11, atol=1e-11).y[:, -1]
    np.testing.assert_allclose(x[-1], ref, atol=1e-6)           # two integrators at 1e-10
    _figures_written(result)


def test_arm_min_time_respects_limits_and_bound(tmp_path):
    result = load_example("arm_min_time").main(tmp_path)
    traj, chain = result["traj"], result["chain"]
    assert traj.converged and result["report"].ok
    q_a = np.array([0.0, np.pi / 4, -np.pi / 2, 0.0, np.pi / 4, 0.0])
    q_b = np.array([np.pi / 2, np.pi / 3, -np.pi / 3, 0.5, -0.3, 1.0])
    np.testing.assert_allclose(traj.x[-1], np.r_[q_b, np.zeros(6)], atol=1e-8)
    # no joint can move faster than its rate limit: T >= max |Δq| / qd_max (0.818 s)
    assert traj.duration >= float(np.max(np.abs(q_b - q_a) / chain.qd_max))
    tt = np.linspace(traj.t[0], traj.t[-1], 2000)
    tau_ratio = float(np.max(np.abs(traj.u_at(tt)) / chain.tau_max))
    assert tau_ratio <= 1.0 + 1e-9
    # re-integrated here by scipy under the plan's held torques: the arm arrives at rest at
    # q_b (RK4 with 30 steps: 1e-3 rad) and never exceeds its full rate limits
    model = traj.model
    x, peak = traj.x[0], 0.0
    for k in range(len(traj.t) - 1):
        sol = solve_ivp(lambda _, y, k=k: model.rhs(y, traj.u[k]), (traj.t[k], traj.t[k + 1]),
                        x, method="DOP853", rtol=1e-9, atol=1e-9, dense_output=True)
        s = np.linspace(traj.t[k], traj.t[k + 1], 20)
        peak = max(peak, float(np.max(np.abs(sol.sol(s)[6:].T) / chain.qd_max)))
        x = sol.y[:, -1]
    np.testing.assert_allclose(x, np.r_[q_b, np.zeros(6)], atol=1e-3)
    assert peak <= 1.0
    # a minimum-time motion is limit-bound: some torque or rate limit is (almost) reached
    assert max(tau_ratio, peak) > 0.98
    _figures_written(result)


# ====================================================================== car and truck
def _disc_centres(x, y, theta, rear, front, n=3):
    """Centres of n discs covering a rear/front rectangle about (x, y), heading θ (arrays)."""
    seg = (rear + front) / n
    offsets = -rear + seg * (np.arange(n) + 0.5)
    return (x[:, None] + offsets * np.cos(theta)[:, None],
            y[:, None] + offsets * np.sin(theta)[:, None])


def _min_clearance(x, y, theta, rear, front, width, obstacles, obstacle_radius):
    radius = np.hypot((rear + front) / 6, width / 2)
    cx, cy = _disc_centres(x, y, theta, rear, front)
    d = np.hypot(cx[..., None] - obstacles[:, 0], cy[..., None] - obstacles[:, 1])
    return float(np.min(d - radius - obstacle_radius))


def _lateral_slip(t, x, y, theta, nodes=()):
    """max |ẋ sin θ - ẏ cos θ| by central differences: the no-side-slip condition. Samples at
    ``nodes`` are left out: a speed held per interval jumps there, so ẋ has no value."""
    dx, dy = np.gradient(x, t), np.gradient(y, t)
    keep = ~np.isin(t, nodes)
    keep[[0, -1]] = False
    return float(np.max(np.abs(dx * np.sin(theta) - dy * np.cos(theta))[keep]))


def test_car_parking_reaches_the_slot_without_collision(tmp_path):
    ex = load_example("car_parking")
    result = ex.main(tmp_path, compare=False)
    traj, rep = result["traj"], result["report"]
    assert traj.converged and rep.ok
    # the parked cars' discs, typed in: 0.55 m cars centred 1.6 m apart at y = 0.2 m
    offsets = np.array([-0.18333, 0.0, 0.18333])
    parked = np.array([(c + o, 0.2) for c in (-0.8, 0.8) for o in offsets])
    np.testing.assert_allclose(ex.PARKED, parked, atol=1e-5)
    sx = rep.x_sim                   # the motion simulated on the validation's fine grid
    worst = _min_clearance(sx[:, 0], sx[:, 1], sx[:, 2], 0.10, 0.45, 0.30, parked,
                           np.hypot(0.55 / 6, 0.15))
    assert worst > -1e-4             # CVODES at rtol 1e-3 on a 0.5 m/s motion
    cx, cy = _disc_centres(sx[:, 0], sx[:, 1], sx[:, 2], 0.10, 0.45)
    assert np.min(cy) - np.hypot(0.55 / 6, 0.15) > -1e-4          # above the curb y = 0
    np.testing.assert_allclose(traj.x[-1], [-0.175, 0.2, 0.0, 0.0], atol=1e-8)
    # a speed limit of 0.5 m/s bounds the time below by distance / speed
    assert traj.duration >= np.hypot(*(traj.x[-1, :2] - traj.x[0, :2])) / 0.5
    # the rear axle never slips sideways (central differences on 10 points per interval)
    assert _lateral_slip(rep.t_fine, sx[:, 0], sx[:, 1], sx[:, 2]) < 2e-3
    other = solve(ex.parking(), MultipleShooting("rk4", 1), "fatrop")
    assert other.cost == pytest.approx(traj.cost, rel=1e-6)
    _figures_written(result)


def test_truck_trailer_parks_in_the_dock(tmp_path):
    result = load_example("truck_trailer_parking").main(tmp_path, compare=False, N=50)
    traj, rep = result["traj"], result["report"]
    assert traj.converged and rep.ok
    L1 = 1.5
    x = traj.x[-1]
    th1 = x[2] - x[3]
    axle = x[:2] - L1 * np.array([np.cos(th1), np.sin(th1)])
    np.testing.assert_allclose(axle, [0.0, -2.0], atol=1e-8)
    assert th1 == pytest.approx(np.pi / 2, abs=1e-8)
    # the trailer (1.8 m x 1.0 m about its axle) lies between the walls x = ±1.3 m (0.2 m
    # discs) at the end: its corners have |x| < 1.1 m
    c, s = np.cos(th1), np.sin(th1)
    corners = [axle + a * np.array([c, s]) + b * np.array([-s, c])
               for a in (-0.5, 1.3) for b in (-0.5, 0.5)]
    assert np.all(np.abs(np.array(corners)[:, 0]) < 1.1)
    # clearance of truck and trailer from the walls on the simulated fine grid, recomputed
    walls = np.array([(sg * 1.3, y) for sg in (-1, 1) for y in np.linspace(-3, 0, 9)]
                     + [(xw, -3.1) for xw in np.linspace(-0.9, 0.9, 4)])
    sx = rep.x_sim
    th_trailer = sx[:, 2] - sx[:, 3]
    tx, ty = sx[:, 0] - L1 * np.cos(th_trailer), sx[:, 1] - L1 * np.sin(th_trailer)
    assert _min_clearance(sx[:, 0], sx[:, 1], sx[:, 2], 0.5, 1.5, 1.0, walls, 0.2) > -1e-4
    assert _min_clearance(tx, ty, th_trailer, 0.5, 1.3, 1.0, walls, 0.2) > -1e-4
    # neither axle slips sideways
    assert _lateral_slip(rep.t_fine, sx[:, 0], sx[:, 1], sx[:, 2], traj.t) < 2e-3
    assert _lateral_slip(rep.t_fine, tx, ty, th_trailer, traj.t) < 2e-3
    _figures_written(result)


# ====================================================================== quadrotor window
def test_quadrotor_window_solvers_agree_and_time_bound(tmp_path):
    ex = load_example("quadrotor_window")
    result = ex.main(tmp_path, compare=False)
    sol = result["solution"]
    assert sol.converged and all(r.ok for r in result["reports"])
    other = solve(ex.window_flight(), MultipleShooting("rk4", 1), "fatrop")
    assert other.cost == pytest.approx(sol.cost, rel=1e-6)
    mid = sol.phases[0].x[-1]
    assert mid[0] == pytest.approx(1.5, abs=1e-9)
    assert abs(mid[1] - 0.6) <= 0.15 - 0.06 + 1e-8          # 0.3 m window, 6 cm kept
    assert abs(mid[2] - 1.6) <= 0.15 - 0.06 + 1e-8
    # the simulated flight stays on its side of the wall (x = 1.5 m) in each phase
    assert np.max(result["reports"][0].x_sim[:, 0]) <= 1.5 + 1e-3
    assert np.min(result["reports"][1].x_sim[:, 0]) >= 1.5 - 1e-3
    # thrust-to-weight 2.25 (Förster's Crazyflie: 0.027 kg, rotor limit from 2.25 m g / 4)
    # bounds the horizontal acceleration by g sqrt(2.25² - 1); rest to rest over 3 m then
    # takes >= 2 sqrt(3 / a)
    model = sol.phases[0].model
    tw = 4 * model.u_ub[0] * model.p_nominal[model.param_index("b")] / (0.027 * G)
    assert tw == pytest.approx(2.25, rel=1e-3)
    assert float(np.sum(sol.durations)) >= 2 * np.sqrt(3.0 / (G * np.sqrt(tw ** 2 - 1)))
    _figures_written(result)


# ====================================================================== fixed-wing
def test_fixedwing_climb_turn_two_collocations_agree(tmp_path):
    ex = load_example("fixedwing_climb_turn")
    result = ex.main(tmp_path, compare=False)
    traj, rep = result["traj"], result["report"]
    assert traj.converged and rep.ok
    # two high-order collocations with polynomial controls (their order holds at the nodes;
    # the default first-order-hold controls are second order) agree to 1e-5 on the optimum
    five = solve(ex.climb_and_turn(40), Collocation(5, control="collocated"), expand=False,
                 refine=False)
    other = solve(ex.climb_and_turn(30), Collocation(6, "radau", control="collocated"),
                  expand=False, refine=False)
    assert five.converged and other.converged
    assert other.cost == pytest.approx(five.cost, rel=1e-5)
    # the default (bound-keeping, first-order-hold) controls are second order in h = T / 60:
    # their optimum is 3.4e-3 (relative) above the polynomial one here, consistent with
    # (1/60)^2 times an O(10) constant; 1e-2 bounds that constant by 36
    assert traj.cost == pytest.approx(five.cost, rel=1e-2)
    x = traj.x[-1]
    assert -(x[2] - traj.x[0, 2]) == pytest.approx(30.0, abs=1e-8)
    assert x[8] - traj.x[0, 8] == pytest.approx(np.pi / 2, abs=1e-8)
    # airspeed, angle of attack and sideslip recomputed on the simulated motion; the bounds
    # hold at the collocation points, between them to the validation's accuracy (1e-3)
    sx = rep.x_sim
    va = np.linalg.norm(sx[:, 3:6], axis=1)
    assert np.all((va > 18.0 - 1e-3) & (va < 35.0 + 1e-3))
    alpha = np.degrees(np.arctan2(sx[:, 5], sx[:, 3]))
    assert np.all((alpha > -5.0 - 1e-2) & (alpha < 12.0 + 1e-2))
    assert np.max(np.abs(np.degrees(np.arcsin(sx[:, 4] / va)))) < 5.0 + 1e-2
    _figures_written(result)


# ====================================================================== wheeled robots
def test_wheeled_circle_and_steady_turn_against_closed_forms(tmp_path):
    result = load_example("unicycle_circle").main(tmp_path)
    circle, turn = result["circle"], result["turn"]
    # TurtleBot3 Burger (r = 33 mm, b = 160 mm) on R = 0.5 m at 0.15 m/s: ω = v / R and the
    # wheel speeds (v ± ω b / 2) / r
    omega = 0.15 / 0.5
    np.testing.assert_allclose(result["wheel speeds"],
                               [(0.15 + omega * 0.08) / 0.033, (0.15 - omega * 0.08) / 0.033],
                               rtol=1e-12)
    radius = np.hypot(circle.x[:, 0], circle.x[:, 1] - 0.5)
    assert np.max(np.abs(radius - 0.5)) < 1e-6                   # CVODES at its tolerance
    assert circle.x[-1, 2] == pytest.approx(2 * np.pi, abs=1e-6)  # one full turn
    assert _lateral_slip(circle.t, *circle.x.T) < 1e-4            # FD on 200 steps: O(h²)
    # truck (L0 = 1 m) + two 1.5 m trailers at δ = 0.3 rad: every axle turns about one
    # centre, R0 = L0 / tan δ, R_i = sqrt(R_{i-1}² - L_i²), β_i = asin(L_i / R_{i-1})
    r0 = 1.0 / np.tan(0.3)
    r1 = np.sqrt(r0 ** 2 - 1.5 ** 2)
    steady = [np.arcsin(1.5 / r0), np.arcsin(1.5 / r1)]
    np.testing.assert_allclose(turn.x[-1, 3:], steady, atol=1e-4)   # after 40 s (≈ e^-10)
    _figures_written(result)


def test_quadrotor_flip_turns_once_and_recovers(tmp_path):
    result = load_example("quadrotor_flip").main(tmp_path, dt=0.004)
    sim, x_hover, u_hover = result["sim"], result["x_hover"], result["u_hover"]
    # hover of Förster's Crazyflie: four rotors carry m g, ω² = m g / (4 k_F), with
    # k_F = 3.16e-10 N/rpm² converted to N/(rad/s)²
    k_f = 3.16e-10 / (2 * np.pi / 60) ** 2
    np.testing.assert_allclose(u_hover, np.full(4, 0.027 * G / (4 * k_f)), rtol=1e-12)
    # the roll angle read from the quaternion (w, x, y, z), unwrapped: one turn about x
    w, qx, qy, qz = (sim.x[:, 6:10] / np.linalg.norm(sim.x[:, 6:10], axis=1)[:, None]).T
    roll = np.unwrap(np.arctan2(2 * (w * qx + qy * qz), 1 - 2 * (qx ** 2 + qy ** 2)))
    assert roll[-1] - roll[0] == pytest.approx(2 * np.pi, abs=0.05)
    assert np.linalg.norm(sim.x[-1, :3] - x_hover[:3]) < 0.01      # back at its hover point
    assert np.max(np.abs(np.linalg.norm(sim.x[:, 6:10], axis=1) - 1)) < 1e-6
    _figures_written(result)


def test_fixedwing_trims_modes_and_doublet(tmp_path):
    result = load_example("fixedwing_trim").main(tmp_path, seconds=20.0)
    model, trims = result["model"], result["trims"]
    for name, tr in trims.items():
        xdot = model.rhs(tr.x, tr.u)
        assert np.linalg.norm(tr.x[3:6]) == pytest.approx(25.0, rel=1e-9)
        np.testing.assert_allclose(xdot[3:6], 0.0, atol=1e-9)      # steady body velocity
        np.testing.assert_allclose(xdot[9:12], 0.0, atol=1e-9)     # steady body rates
        assert np.linalg.norm(xdot[:3]) == pytest.approx(25.0, rel=1e-9)
        if name.startswith("climb"):                               # 5° flight-path angle
            assert -xdot[2] / 25.0 == pytest.approx(np.sin(np.radians(5.0)), rel=1e-9)
        if name.startswith("turn"):                                # ψ̇ = V / R
            assert xdot[8] == pytest.approx(25.0 / 150.0, rel=1e-6)
    # the longitudinal modes are eigenvalues of the full model's finite-difference Jacobian
    level = trims["level"]
    jac = np.column_stack([(model.rhs(level.x + 1e-6 * e, level.u)
                            - model.rhs(level.x - 1e-6 * e, level.u)) / 2e-6
                           for e in np.eye(12)])
    full = np.linalg.eigvals(jac)
    for lam in result["modes"]:
        assert lam.real < 0                                        # stable
        assert np.min(np.abs(full - lam)) < 1e-4 * abs(lam)        # central differences
    sim = result["sim"]
    assert np.max(np.abs(sim.x[-1, 3:12] - level.x[3:12])) < 0.05  # dying out after 20 s
    _figures_written(result)


def test_quadrotor_thrusts_is_the_rotor_speed_model_in_newtons():
    from models import quadrotor as qr

    base, thrusts = qr.quadrotor(qr.IRIS), qr.quadrotor_thrusts(qr.IRIS)
    b = 5.84e-6                                     # PX4 iris.sdf: N/(rad/s)²
    np.testing.assert_allclose(thrusts.u_ub, np.full(4, b * 1100.0 ** 2), rtol=1e-12)
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = rng.normal(size=13)
        x[6:10] /= np.linalg.norm(x[6:10])
        t = rng.uniform(0.0, 7.0, 4)
        np.testing.assert_allclose(thrusts.rhs(x, t), base.rhs(x, t / b), rtol=1e-12,
                                   atol=1e-12)
    x_hover = np.r_[np.zeros(6), 1.0, np.zeros(6)]
    np.testing.assert_allclose(thrusts.rhs(x_hover, np.full(4, 1.5 * G / 4)), 0.0, atol=1e-12)
    with pytest.raises(InvalidInputError, match="rotor speeds squared"):
        qr.quadrotor_thrusts(qr.IRIS, inputs="thrust_rates")


# ====================================================================== IK and timing
def _pose_error(a, b):
    """max of the position error (m) and the rotation angle between two poses (rad)."""
    r = a[:3, :3].T @ b[:3, :3]
    s = np.linalg.norm([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2
    angle = np.arctan2(s, (np.trace(r) - 1) / 2)     # well conditioned near 0, unlike arccos
    return max(float(np.max(np.abs(a[:3, 3] - b[:3, 3]))), float(angle))


def test_ik_panda_reaches_every_pose_within_the_limits(tmp_path):
    ex = load_example("ik_panda")
    result = ex.main(tmp_path, n_random=12)
    chain, q, qd, steps = result["chain"], result["q"], result["qd"], result["steps per target"]
    # every target pose (FK of a configuration inside the limits) reached at its segment end
    for i, target in enumerate(ex.WAYPOINTS):
        assert _pose_error(chain.fk(q[(i + 1) * steps]), chain.fk(target)) < 1e-6
    assert np.all(q >= chain.q_min - 1e-9) and np.all(q <= chain.q_max + 1e-9)
    assert np.max(np.abs(qd) / chain.qd_max) <= 1 + 1e-9
    np.testing.assert_allclose(np.diff(q, axis=0), qd * result["dt"], atol=1e-12)
    assert result["posture gap"] <= 1e-9       # strict priority: the posture never hurts
    # random reachable targets: the answers' forward kinematics hits the targets
    for target, res in zip(result["random targets"], result["random results"]):
        assert _pose_error(chain.fk(res.q), target) < 1e-8
        assert np.all(res.q >= chain.q_min - 1e-9) and np.all(res.q <= chain.q_max + 1e-9)
    # the Cartesian line's joint waypoints: FK on the line
    for pose, qi in zip(result["line poses"], result["line"].q):
        assert _pose_error(chain.fk(qi), pose) < 1e-6
    _figures_written(result)


def test_puma_timing_limits_by_rnea_and_tracking(tmp_path):
    result = load_example("puma_topp_tracking").main(tmp_path, grid=100)
    chain, timing, heavy = result["chain"], result["timing"], result["mismatched"]
    # the timed path within 90 % of the rate and 85 % of the torque limits: RNEA (+ friction)
    # at 5000 uniform times, the limit exact to the check-grid accuracy (1e-6)
    t = np.linspace(0.0, timing.duration, 5000)
    q, qd, qdd = timing.joints(t)
    tau = chain.batch("rnea", q, qd, qdd) + chain.batch("friction", qd)
    assert np.max(np.abs(qd) / (0.9 * chain.qd_max)) <= 1 + 1e-6
    assert np.max(np.abs(tau) / (0.85 * chain.tau_max)) <= 1 + 1e-6
    # IK waypoints: FK of each on its tool pose
    ex = load_example("puma_topp_tracking")
    for target, qi in zip(ex.tool_targets(chain), result["ik"].q):
        assert _pose_error(chain.fk(qi), target) < 1e-8
    # tracking of the 10 % heavier robot, from the simulated joints: within 1e-2 rad and a
    # tool error (FK of simulated vs reference joints) below 5 mm; torques within the limits
    assert np.max(np.abs(heavy.q - heavy.q_ref)) < 1e-2
    tool = np.array([np.linalg.norm(chain.fk(a)[:3, 3] - chain.fk(b)[:3, 3])
                     for a, b in zip(heavy.q[::10], heavy.q_ref[::10])])
    assert np.max(tool) < 5e-3
    assert np.max(np.abs(heavy.tau) / chain.tau_max) <= 1.0 + 1e-9
    assert np.max(np.abs(result["exact"].q - result["exact"].q_ref)) < 1e-6
    _figures_written(result)


# ====================================================================== whole-body ID
def test_quadruped_wbid_step(tmp_path):
    result = load_example("quadruped_wbid").main(tmp_path, rate=125.0)
    fb, t, x, tau = result["robot"], result["t"], result["x"], result["tau"]
    nq = fb.nq
    feet0 = fb.contact_positions(result["q0"])
    # stance feet still, on the plant's states
    drift = max(np.abs(fb.contact_positions(xk[:nq], ["FL", "FR", "HL"]) - feet0[:3]).max()
                for xk in x)
    assert drift < 1e-6
    # the swing foot lifts about 4 cm and lands 3 cm forward (references of the example)
    foot = np.array([fb.contact_positions(xk[:nq], ["HR"])[0] for xk in x])
    assert np.max(foot[:, 2] - feet0[3, 2]) == pytest.approx(0.04, abs=3e-3)
    assert foot[-1, 0] - feet0[3, 0] == pytest.approx(0.03, abs=3e-3)
    assert np.max(np.abs(tau)) <= 2.5 + 1e-9
    # contact forces re-evaluated here every 10th sample: unilateral, inside the pyramid
    # (DAQP's accuracy ~1e-9 relative to the ~6 N per foot)
    for k in range(0, len(t), 10):
        feet = result["stances"][k]
        f = fb.constrained_dynamics(x[k, :nq], x[k, nq:], tau[k], feet)[1].reshape(-1, 3)
        assert np.all(f[:, 2] >= -1e-8)
        assert np.all(np.abs(f[:, :2]).max(axis=1) <= 0.7 * f[:, 2] + 1e-8)
    _figures_written(result)


# ====================================================================== batch
def test_batch_examples_rows(tmp_path):
    grid = load_example("batch_cartpole_grid").main(tmp_path, executor="serial", m2=(0.3,),
                                                     u_max=(0.0, 20.0))
    rows = {r["u_max"]: r for r in grid["table"].rows}
    # Kelly's values: P1's published optimum; with u_max = 0 the upright goal is unreachable
    assert rows[20.0]["success"] and rows[20.0]["objective"] == pytest.approx(58.888336,
                                                                                rel=1e-6)
    assert not rows[0.0]["success"] and rows[0.0]["status"] != "error"
    mc = load_example("batch_quadrotor_mc").main(tmp_path, runs=2, executor="serial")
    assert len(mc["table"]) == 2 and all(r["status"] == "ok" for r in mc["table"].rows)
    _figures_written(grid)
    _figures_written(mc)
