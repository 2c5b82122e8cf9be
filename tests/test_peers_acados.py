"""Ports of acados' getting-started examples (examples/peers/acados_*.py) against acados' own
numbers, re-run with acados' Python interface (comma-deps-acados 0.2.2.post92) by
benchmarks/peers/acados_*.py and recorded here, so that acados need not be installed.

* OCP: acados' cost 2242.166372615176 to 1e-6 relative (acados' SQP stops at its default
  tolerances 1e-6, so its optimum is known to about that), the cost recomputed here from the
  returned nodes by the stage sum written out again with numpy, the dynamics re-integrated by
  scipy from the typed-in equations of acados' pendulum_model.py;
* closed loop: acados' closed-loop states after 100 steps and its summed stage cost.
"""

from __future__ import annotations

import ast

import numpy as np
import pytest
from examples_loader import EXAMPLES, load_example
from scipy.integrate import solve_ivp

# acados' AcadosOcpSolver.get_cost() on minimal_example_ocp.py, comma-deps-acados 0.2.2.post92,
# printed by benchmarks/peers/acados_pendulum_ocp.py (2026-12-16)
ACADOS_OCP_COST = 2242.166372615176
ACADOS_OCP_X_FINAL = [-0.007265486390082931, 0.005776803585998, -0.1574766917522382,
                      0.19881298348943005]   # acados' x_N, same run
ACADOS_LINEAR_MASS_COST = 316.5326816395561    # acados_linear_mass_obstacle.py, get_cost()
ACADOS_TOL = 1e-6   # acados' default SQP tolerances (stationarity, feasibility) are 1e-6

Q = np.diag([1e3, 1e3, 1e-2, 1e-2])
R = 1e-2


def _pendulum_rhs(x: np.ndarray, force: float) -> np.ndarray:
    """acados' pendulum_model.py, written out again: M = 1, m = 0.1, l = 0.8, g = 9.81."""
    M, m, g, l = 1.0, 0.1, 9.81, 0.8
    _, theta, v, w = x
    s, c = np.sin(theta), np.cos(theta)
    den = M + m - m * c * c
    return np.array([v, w, (-m * l * s * w * w + m * g * c * s + force) / den,
                     (-m * l * c * s * w * w + force * c + (M + m) * g * s) / (l * den)])


@pytest.mark.parametrize("path", sorted((EXAMPLES / "peers").glob("acados_*.py")),
                         ids=lambda p: p.stem)
def test_port_is_an_example_of_the_public_api(path):
    tree = ast.parse(path.read_text())
    assert ast.get_docstring(tree).splitlines()[1].startswith("==="), "reST title"
    names = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert "main" in names
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            assert not any(part.startswith("_") for part in (node.module or "").split("."))
            assert not any(a.name.startswith("_") for a in node.names)


def test_pendulum_ocp_reaches_acados_cost(tmp_path):
    example = load_example("peers/acados_pendulum_ocp")
    result = example.main(tmp_path)
    traj = result["traj"]
    assert traj.ok and traj.converged
    assert traj.cost == pytest.approx(ACADOS_OCP_COST, rel=ACADOS_TOL)
    np.testing.assert_allclose(traj.x[0], [0.0, np.pi, 0.0, 0.0], atol=1e-9)
    # acados' final state: its SQP tolerance 1e-6 on the KKT residuals, times a state
    # sensitivity of order 1 here (the states agree to 6e-9)
    np.testing.assert_allclose(traj.x[-1], ACADOS_OCP_X_FINAL, atol=1e-6)
    # acados' cost: Σ_k dt (x_kᵀQx_k + R u_k²) + x_NᵀQx_N over the 21 nodes, recomputed here
    dt = 1.0 / 20
    x, u = traj.x, traj.u[:20, 0]
    stage_sum = dt * (np.einsum("ki,ij,kj->", x[:20], Q, x[:20]) + R * np.sum(u ** 2))
    assert stage_sum + x[20] @ Q @ x[20] == pytest.approx(traj.cost, rel=1e-9)  # same sum
    assert np.all(np.abs(u) <= 80 + 1e-6)
    # the nodes follow acados' dynamics with the force held on each interval: scipy, tight
    # tolerances, against the 4-stage Gauss-Legendre step (order 8: error ~1e-7 at dt = 0.05)
    for k in range(20):
        sim = solve_ivp(lambda t, s, f=u[k]: _pendulum_rhs(s, f), (0, dt), x[k], rtol=1e-11,
                        atol=1e-11, method="DOP853")
        np.testing.assert_allclose(sim.y[:, -1], x[k + 1], atol=1e-5)
    for figure in result["figures"]:
        assert figure.is_file()


@pytest.mark.parametrize("newton_iterations", [None, 3])
def test_gauss4_shooting_is_acados_irk_and_reaches_acados_cost(newton_iterations):
    """acados' IRK as the toolbox's shooting: one 4-stage Gauss-Legendre step per interval,
    its stages NLP variables (None) or eliminated by 3 unrolled Newton steps (acados' 84 + 20
    variables): the same discretisation as the port's collocation, so acados' cost and x_N."""
    from ocp import MultipleShooting, OCPSolver

    example = load_example("peers/acados_pendulum_ocp")
    solver = OCPSolver(example.swing_up(), MultipleShooting("gauss4",
                                                            newton_iterations=newton_iterations))
    assert solver.nlp.nx == (424 if newton_iterations is None else 104)
    traj = solver.solve()
    assert traj.ok and traj.converged
    assert traj.cost == pytest.approx(ACADOS_OCP_COST, rel=ACADOS_TOL)
    # acados' KKT tolerance 1e-6 times a state sensitivity of order 1 (observed 1e-8)
    np.testing.assert_allclose(traj.x[-1], ACADOS_OCP_X_FINAL, atol=1e-6)


# acados' closed loop of minimal_example_closed_loop.py with nlp_solver_type = "SQP" (every
# step converged), printed by benchmarks/peers/acados_closed_loop.py (2026-12-16): the cost
# Σ_k dt (x_kᵀQx_k + R u_k²) over the 100 periods and x after them. (Its example's SQP_RTI
# gives 3041.45: one iteration per step from the unshifted previous solution, the first from
# zero, a different algorithm from the toolbox's RTI.)
ACADOS_SQP_LOOP_COST = 2047.4631776808749
ACADOS_SQP_LOOP_X_FINAL = [-0.002780713866063136, -0.0008869575059851703, 0.006679794778133988,
                           0.006153562027417245]


def test_closed_loop_reaches_acados_sqp_loop(tmp_path):
    example = load_example("peers/acados_closed_loop")
    result = example.main(tmp_path)
    for key, x_tol in (("log", 1e-5), ("log sqp", 1e-6)):
        log = result[key]
        assert log.failures == 0
        x, u = log.x, log.u[:, 0]
        assert x.shape == (101, 4)
        cost = 0.02 * (np.einsum("ki,ij,kj->", x[:100], Q, x[:100]) + R * np.sum(u ** 2))
        assert cost == pytest.approx(ACADOS_SQP_LOOP_COST, rel=ACADOS_TOL)
        # final state: acados' per-step tolerance 1e-6 accumulated over the loop; the default
        # RTI takes one Gauss-Newton step per period from the shifted plan (1.2e-6 off)
        np.testing.assert_allclose(x[-1], ACADOS_SQP_LOOP_X_FINAL, atol=x_tol)
        assert np.all(np.abs(u) <= 80 + 1e-6)
    # the plant: the applied forces re-simulated by scipy (2 RK4 steps of 10 ms per period
    # against DOP853: 1e-5 over the loop)
    log = result["log"]
    z = log.x[0]
    for k in range(100):
        z = solve_ivp(lambda t, s, f=log.u[k, 0]: _pendulum_rhs(s, f), (0, 0.02), z,
                      rtol=1e-11, atol=1e-11, method="DOP853").y[:, -1]
        np.testing.assert_allclose(z, log.x[k + 1], atol=1e-5)
        z = log.x[k + 1]


def _sx_transfer():
    """benchmarks/peers/sx_transfer.py (a script folder, not a package), loaded by path."""
    import importlib.util

    path = EXAMPLES.parent / "benchmarks" / "peers" / "sx_transfer.py"
    spec = importlib.util.spec_from_file_location("sx_transfer", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_sx_transfer_replays_the_pendulum_and_the_quadrotor():
    """The acados comparison (benchmarks/peers/compare_acados_mpc.py) hands acados the
    toolbox's SX expressions by replaying their algorithm: replayed here in the same CasADi, the
    pendulum model equals the equations typed in above from acados' pendulum_model.py, and the
    quadrotor equals the toolbox's own Function, at random points."""
    import casadi as ca

    from models import quadrotor as qr

    sx = _sx_transfer()
    model = load_example("peers/acados_pendulum_ocp").pendulum_on_cart()
    x, u = ca.SX.sym("x", 4), ca.SX.sym("u", 1)
    f = sx.load(sx.dump(ca.Function("f", [x, u], [ca.densify(model.f(x, u, []))])), ca)
    rng = np.random.default_rng(0)
    for _ in range(5):
        xv, fv = rng.normal(size=4), float(rng.normal(scale=20))
        # the same arithmetic in another order (numpy): rounding only
        np.testing.assert_allclose(np.ravel(f(xv, fv)), _pendulum_rhs(xv, fv), rtol=1e-12,
                                   atol=1e-12)
    quad = qr.quadrotor_thrusts(qr.IRIS)
    xq, uq = ca.SX.sym("x", 13), ca.SX.sym("u", 4)
    original = ca.Function("q", [xq, uq], [ca.densify(quad.f(xq, uq, quad.p_nominal))])
    replayed = sx.load(sx.dump(original), ca)
    for _ in range(5):
        xv, uv = rng.normal(size=13), rng.uniform(0, 7, size=4)
        # the same operations replayed in the same order: equal to the last bit
        assert np.array_equal(np.ravel(replayed(xv, uv)), np.ravel(original(xv, uv)))


def _double_integrator_path(x0: np.ndarray, u: np.ndarray, h: float, samples: int = 20
                            ) -> tuple[np.ndarray, np.ndarray]:
    """Exact motion of the unit point mass under held u (closed form, not RK4): the nodes
    (N+1, 4) and min over each interval of qx² + qy² sampled at ``samples`` points (N,)."""
    x, nodes, inner = np.array(x0, float), [np.array(x0, float)], []
    tau = np.linspace(0.0, h, samples)[:, None]
    for uk in u:
        q = x[:2] + x[2:] * tau + uk * tau ** 2 / 2
        inner.append(float(np.min(np.sum(q ** 2, axis=1))))
        x = np.concatenate([x[:2] + h * x[2:] + h ** 2 / 2 * uk, x[2:] + h * uk])
        nodes.append(x)
    return np.array(nodes), np.array(inner)


def test_linear_mass_obstacle(tmp_path):
    from ocp import InfeasibleError, solve

    example = load_example("peers/acados_linear_mass_obstacle")
    result = example.main(tmp_path)
    traj = result["traj"]
    rounds = traj.refinement.rounds
    assert rounds[0].N == 20 and rounds[0].converged
    assert rounds[0].cost == pytest.approx(ACADOS_LINEAR_MASS_COST, rel=ACADOS_TOL)
    goal = [0.0, -1.1, 0.0, 0.0]
    # acados' grid itself: the exact motion under its controls reaches the goal (RK4 is exact
    # on the double integrator) and its cost is Σ dt 10 |u|², but it enters the disc between
    # the nodes (validation's finding, checked here in closed form)
    coarse = solve(example.point_mass_around_disc(), validate=False)
    nodes, inner = _double_integrator_path(example.X0, coarse.u[:20], 0.1)
    np.testing.assert_allclose(nodes, coarse.x, atol=1e-9)
    assert 0.1 * 10 * np.sum(coarse.u[:20] ** 2) == pytest.approx(coarse.cost, rel=1e-9)
    assert np.min(inner) < 1 - 1e-4
    assert np.all(np.sum(coarse.x[:, :2] ** 2, axis=1) >= 1 - 1e-6)
    # the returned trajectory: the goal reached, the disc kept clear between the nodes too
    # (validation's bound_tol 1e-6), the bounds held; its cost above acados' by the margin's
    # price (< 0.1 %)
    assert traj.ok
    nodes, inner = _double_integrator_path(example.X0, traj.u[:traj.t.size - 1],
                                           float(traj.t[1] - traj.t[0]))
    np.testing.assert_allclose(nodes[-1], goal, atol=1e-6)
    assert np.min(inner) >= 1 - 1e-6
    assert np.all(np.abs(traj.u) <= 5 * (1 + 1e-6))     # IPOPT relaxes bounds by 1e-8 rel.
    assert ACADOS_LINEAR_MASS_COST < traj.cost < ACADOS_LINEAR_MASS_COST * 1.001
    # acados' initialisation (x0 at every node) leaves IPOPT on top of the disc: the error
    # says the problem may be infeasible or the guess blocked, not that it is infeasible
    blocked = example.point_mass_around_disc()
    blocked.guess(x=example.X0, u=[0.0, 0.0])
    with pytest.raises(InfeasibleError) as info:
        solve(blocked, validate=False)
    assert "guess" in info.value.hint and "obstacle" in info.value.hint
