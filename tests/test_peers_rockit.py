"""Ports of rockit's examples (examples/peers/rockit_*.py) against rockit's own numbers, re-run
with rockit-meco 0.6.7 + IPOPT (MUMPS, tol 1e-8) by benchmarks/peers/rockit_*.py and recorded
here, so that rockit need not be installed. Each value to 1e-6 relative: IPOPT's tol 1e-8 on
both sides, same discretisation, so the optima agree to ~1e-9.

Outside checks beside rockit's number: the bang-bang optimum in closed form (least-norm
accelerations of the discrete double integrator), the bouncing ball's flights in closed form,
the hello-world cost recomputed by an RK4 quadrature written out here, and scipy
re-simulations of the returned controls for the cart-pole and the car.

rockit's hello world and cart-pole grids are too coarse for their dynamics: the toolbox reaches
rockit's optimum on rockit's grid (its first refinement round), re-simulation rejects it
(checked here with scipy), and ``solve`` returns the refined trajectory.
"""

from __future__ import annotations

import ast

import numpy as np
import pytest
from examples_loader import EXAMPLES, load_example
from scipy.integrate import solve_ivp

from ocp import MultipleShooting, solve

# rockit 0.6.7 + IPOPT 3.14.19, printed by benchmarks/peers/rockit_<name>.py (2026-12-16)
ROCKIT_HELLO_WORLD = 4.0321262927645805          # rockit_hello_world.py, objective
ROCKIT_BANG_BANG = 0.024242424242424246          # rockit_bang_bang.py, MultipleShooting(N=10)
ROCKIT_CART_POLE = 31.46652497839437             # rockit_cart_pole.py, objective
ROCKIT_CAR_T = 36.31544594340444                 # rockit_car.py, T in s
ROCKIT_BALL_FLIGHTS = [0.788334391443959, 0.7095009525394554, 0.3192754287004517]  # s
ROCKIT_MOTION_J = 11.5130191657405               # rockit_motion_planning.py, objective
ROCKIT_MOTION_T = 10.288103508928492             # rockit_motion_planning.py, T in s
SAME_OPTIMUM = 1e-6    # both sides converge to IPOPT's tol 1e-8: the optima agree to ~1e-9


@pytest.mark.parametrize("path", sorted((EXAMPLES / "peers").glob("rockit_*.py")),
                         ids=lambda p: p.stem)
def test_port_is_an_example_of_the_public_api(path):
    tree = ast.parse(path.read_text())
    assert ast.get_docstring(tree).splitlines()[1].startswith("==="), "reST title"
    assert "main" in {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            assert not any(part.startswith("_") for part in (node.module or "").split("."))
            assert not any(a.name.startswith("_") for a in node.names)


def _vdp(x: np.ndarray, u: float) -> np.ndarray:
    """rockit's hello-world dynamics, typed in again."""
    return np.array([(1 - x[1] ** 2) * x[0] - x[1] + u, x[0]])


def test_hello_world(tmp_path):
    example = load_example("peers/rockit_hello_world")
    result = example.main(tmp_path)
    rounds = result["traj"].refinement.rounds
    assert rounds[0].N == 10 and rounds[0].converged
    assert rounds[0].cost == pytest.approx(ROCKIT_HELLO_WORLD, rel=SAME_OPTIMUM)
    # rockit's grid itself: the cost by an RK4 quadrature written out here, and scipy's
    # verdict on it (the toolbox's validation rejects it: 41 % deviation)
    coarse = solve(example.hello_world(), MultipleShooting(), validate=False)
    x, u = coarse.x, coarse.u[:10, 0]
    J, h = x[10, 0] ** 2, 1.0
    for k in range(10):
        def L(z, uk=u[k]):
            return z @ z + uk ** 2
        k1 = _vdp(x[k], u[k])
        k2 = _vdp(x[k] + h / 2 * k1, u[k])
        k3 = _vdp(x[k] + h / 2 * k2, u[k])
        J += h / 6 * (L(x[k]) + 2 * L(x[k] + h / 2 * k1) + 2 * L(x[k] + h / 2 * k2)
                      + L(x[k] + h * k3))
    assert J == pytest.approx(ROCKIT_HELLO_WORLD, rel=SAME_OPTIMUM)
    z, worst = x[0], 0.0
    for k in range(10):
        z = solve_ivp(lambda t, s, uk=u[k]: _vdp(s, uk), (0, 1), z, rtol=1e-10,
                      atol=1e-10).y[:, -1]
        worst = max(worst, float(np.max(np.abs(z - x[k + 1]))))
    assert worst > 0.05       # one RK4 step of 1 s misses the oscillator by ~0.1
    # the returned trajectory, refined until it follows the simulation to validation's 1e-3
    assert rounds[-1].max_rel_deviation < 1e-3


def test_bang_bang_against_closed_form(tmp_path):
    example = load_example("peers/rockit_bang_bang")
    traj = example.main(tmp_path)["traj"]
    assert traj.ok
    assert traj.cost == pytest.approx(ROCKIT_BANG_BANG, rel=SAME_OPTIMUM)
    # closed form: per axis, p_N = Σ h²(N - k - 1/2) a_k = 1, v_N = Σ h a_k = 0 (exact for
    # held a); the least-norm a solves it; the bounds |v| <= 1, |a| <= 10 stay inactive
    N, h = 10, 1.0
    A = np.vstack([h ** 2 * (N - np.arange(N) - 0.5), h * np.ones(N)])
    a = A.T @ np.linalg.solve(A @ A.T, [1.0, 0.0])
    assert 2 * a @ a == pytest.approx(4 / 165, rel=1e-12)          # two axes
    assert traj.cost == pytest.approx(4 / 165, rel=1e-8)           # IPOPT tol 1e-8
    np.testing.assert_allclose(traj.u[:N], np.column_stack([a, a]), atol=1e-7)


def _rockit_cart(x: np.ndarray, F: float) -> np.ndarray:
    """rockit's mpc_example pendulum (θ = 0 upright), typed in again: cart 0.5, bob 1, L 2."""
    mcart, m, L, g = 0.5, 1.0, 2.0, 9.81
    _, th, v, w = x
    s, c = np.sin(th), np.cos(th)
    den = mcart + m - m * c * c
    return np.array([v, w, (-m * L * s * w * w + m * g * c * s + F) / den,
                     (-m * L * c * s * w * w + F * c + (mcart + m) * g * s) / (L * den)])


def test_cart_pole(tmp_path):
    example = load_example("peers/rockit_cart_pole")
    traj = example.main(tmp_path)["traj"]
    rounds = traj.refinement.rounds
    assert rounds[0].N == 50
    assert rounds[0].cost == pytest.approx(ROCKIT_CART_POLE, rel=SAME_OPTIMUM)
    assert traj.ok
    # the returned controls re-simulated by scipy in rockit's coordinates (θ = q2 - π)
    t, F = traj.t, traj.u[:, 0]
    z = np.array([0.5, 0.0, 0.0, 0.0])
    for k in range(t.size - 1):
        z = solve_ivp(lambda _, s, Fk=F[k]: _rockit_cart(s, Fk), (t[k], t[k + 1]), z,
                      rtol=1e-10, atol=1e-10).y[:, -1]
    # validation's tolerance: 1e-3 relative to the states' range (pos ~0.5 m, speeds ~1)
    np.testing.assert_allclose(z, [0.0, 0.0, 0.0, 0.0], atol=2e-3)
    assert np.all(np.abs(F) <= 2 + 1e-6) and np.all(np.abs(traj.x[:, 0]) <= 2 + 1e-6)


def test_car(tmp_path):
    example = load_example("peers/rockit_car")
    traj = example.main(tmp_path)["traj"]
    assert traj.ok
    assert traj.refinement.rounds[0].cost == pytest.approx(ROCKIT_CAR_T, rel=SAME_OPTIMUM)
    assert traj.duration == pytest.approx(ROCKIT_CAR_T, rel=SAME_OPTIMUM)   # N = 20 kept
    t, F = traj.t, traj.u[:, 0]
    z = np.zeros(2)
    for k in range(t.size - 1):
        z = solve_ivp(lambda _, s, Fk=F[k]: [s[1], (Fk - 2 * s[1] ** 2) / 500], (t[k], t[k + 1]),
                      z, rtol=1e-10, atol=1e-10).y[:, -1]
    # validation's tolerance, 1e-3 of each state's range (1000 m, 35 m/s top speed); RK4 with
    # h = 1.8 s on the drag lands 0.06 m and 3e-3 m/s off
    assert abs(z[0] - 1000.0) <= 1.0 and abs(z[1]) <= 0.035
    assert np.all(np.abs(F) <= 2500 * (1 + 1e-8)) and np.all(traj.x[:, 1] >= -1e-6)


def test_bouncing_ball_against_closed_form(tmp_path):
    example = load_example("peers/rockit_bouncing_ball")
    solution = example.main(tmp_path)["solution"]
    assert all(phase.ok for phase in solution.phases)
    durations = np.array([phase.duration for phase in solution.phases])
    np.testing.assert_allclose(durations, ROCKIT_BALL_FLIGHTS, rtol=SAME_OPTIMUM)
    g = 9.81
    v3 = np.sqrt(2 * g * 0.5)
    v1 = v3 / 0.81
    np.testing.assert_allclose(durations, [2 * v1 / g, 2 * 0.9 * v1 / g, v3 / g], rtol=1e-8)
    np.testing.assert_allclose(solution.phases[0].x[0], [0.0, v1], atol=1e-7)
    np.testing.assert_allclose(solution.phases[2].x[-1], [0.5, 0.0], atol=1e-9)
    np.testing.assert_allclose(np.cumsum(durations), [p.t[-1] for p in solution.phases],
                               rtol=1e-9)   # the flights follow each other (IPOPT feasibility)


def test_motion_planning(tmp_path):
    example = load_example("peers/rockit_motion_planning")
    traj = example.main(tmp_path)["traj"]
    assert traj.ok
    assert traj.refinement.rounds[0].N == 20
    assert traj.cost == pytest.approx(ROCKIT_MOTION_J, rel=SAME_OPTIMUM)
    assert traj.duration == pytest.approx(ROCKIT_MOTION_T, rel=SAME_OPTIMUM)
    # rockit's controls re-applied by scipy (the bicycle typed in again), sampled finely:
    # the path reaches (0, 10) m and keeps out of the disc between the nodes too, and the
    # cost T + ∫ x² dt by scipy's quadrature equals the returned one to RK4's accuracy
    # (4 steps of 0.13 s per interval: ~1e-6 relative)
    t, u = traj.t, traj.u
    z, cost, inside = np.array([0.0, 0.0, np.pi / 2, 0.0]), traj.duration, np.inf
    for k in range(t.size - 1):
        delta, V = u[k]
        sol = solve_ivp(lambda _, s, d=delta, v=V: [v * np.cos(s[2]), v * np.sin(s[2]),
                                                     v * np.tan(d), s[0] ** 2],
                        (t[k], t[k + 1]), z, rtol=1e-11, atol=1e-11, dense_output=True)
        path = sol.sol(np.linspace(t[k], t[k + 1], 50))
        inside = min(inside, float(np.min((path[0] - 0.2) ** 2 + (path[1] - 5) ** 2 - 1)))
        z = sol.y[:, -1]
    cost += z[3]
    # validation's tolerances: 1e-3 of each state's range, constraints to 1e-6
    np.testing.assert_allclose(z[:2], [0.0, 10.0], atol=1e-3)
    assert inside >= -1e-6
    assert cost == pytest.approx(traj.cost, rel=1e-6)
    assert np.all(np.abs(u[:, 0]) <= np.pi / 6 + 1e-8)
    assert np.all((u[:, 1] >= -1e-8) & (u[:, 1] <= 1 + 1e-8))
    assert np.min(traj.x[:, 0]) == pytest.approx(-0.8, abs=1e-6)   # round the disc's left
