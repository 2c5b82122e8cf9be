"""Tests of ocp.validate: closed-form trajectories pass, perturbed or infeasible ones fail."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from models.model import Model
from ocp.errors import DimensionError, InvalidInputError, ValidationError
from ocp.polynomial import PiecewisePolynomial
from ocp.trajectory import PathConstraint, Trajectory
from ocp.validate import ValidationReport, validate


def _double_integrator(**bounds: object) -> Model:
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    return Model.from_expressions(
        "double_integrator", x, u, ca.vertcat(x[1], u), state_names=["pos", "vel"],
        control_names=["acc"], state_units=["m", "m/s"], control_units=["m/s^2"], **bounds)


def _pendulum() -> Model:
    """Damped pendulum with torque: theta'' = -g/l sin(theta) - c theta' + u, p = (g/l, c)."""
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    p = ca.SX.sym("p", 2)
    xdot = ca.vertcat(x[1], -p[0] * ca.sin(x[0]) - p[1] * x[1] + u)
    return Model.from_expressions("pendulum", x, u, xdot, p, state_names=["theta", "omega"],
                                  control_names=["tau"], state_units=["rad", "rad/s"],
                                  param_names=["g_over_l", "c"], p_nominal=[9.81, 0.1])


def _zoh_exact(t: np.ndarray, u: np.ndarray, x0: tuple[float, float]) -> np.ndarray:
    """Double integrator under piecewise-constant u: exact node states (K, 2)."""
    x = np.zeros((t.size, 2))
    x[0] = x0
    for k in range(t.size - 1):
        h = t[k + 1] - t[k]
        x[k + 1] = [x[k, 0] + x[k, 1] * h + u[k] * h**2 / 2, x[k, 1] + u[k] * h]
    return x


def _pos_constraint(ub: float) -> PathConstraint:
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    p = ca.SX.sym("p", 0)
    return PathConstraint("height", ca.Function("height", [t, x, u, p], [x[0]]), ub=ub)


# ---------------------------------------------------------------- passing
def test_exact_closed_form_solution_passes() -> None:
    model = _double_integrator(u_lb=-1.0, u_ub=1.0, x_lb=[-1.0, -2.0], x_ub=[1.0, 2.0])
    t = np.linspace(0.0, 2.0, 21)
    u = np.where(t[:-1] < 1.0, 1.0, -1.0)  # bang-bang rest to rest
    x = _zoh_exact(t, u, (0.0, 0.0))
    traj = Trajectory(t, x, u, model=model)
    rep = validate(traj)
    assert isinstance(rep, ValidationReport)
    assert rep.ok, rep.summary()
    assert rep.failures() == []
    assert np.all(rep.max_deviation < 1e-8)
    assert [s.name for s in rep.states] == ["pos", "vel"]
    assert len(rep.bounds) == 6 and rep.worst_violation == 0.0
    assert rep.t_fine.size == 20 * 10 + 1 and rep.x_sim.shape == (201, 2)
    assert "PASSED" in rep.summary() and "pos" in rep.summary()
    # the simulated fine-grid states are the closed form too
    np.testing.assert_allclose(rep.x_sim, traj.x_at(rep.t_fine), atol=1e-8)
    assert traj.validate().ok
    assert rep.raise_if_failed() is rep
    assert rep.simulator == "CVODES" and "re-simulated with CVODES" in rep.summary()


def test_a_discrete_model_is_checked_by_its_map_and_the_report_says_so() -> None:
    """x+ = x + dt u re-applied to the exact discrete sequence: zero deviation, and the report
    names the discrete map (not CVODES) as what re-simulated it."""
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    model = Model.discrete("discrete integrator", x, u, x + 0.1 * u, dt=0.1)
    t = np.linspace(0.0, 1.0, 11)
    controls = np.linspace(-1.0, 1.0, 10)
    states = np.concatenate([[0.0], 0.1 * np.cumsum(controls)])  # the closed form of the map
    rep = validate(Trajectory(t, states[:, None], controls[:, None], model=model))
    assert rep.ok, rep.summary()
    assert rep.simulator == "the discrete map" and "the discrete map" in rep.summary()


def test_nonlinear_simulation_agrees_with_scipy() -> None:
    # pendulum under a ZOH torque; reference states from scipy's solve_ivp (DOP853, 1e-12)
    model = _pendulum()
    t = np.linspace(0.0, 3.0, 31)
    u = 0.5 * np.sin(2.0 * t[:-1])
    x = np.zeros((31, 2))
    x[0] = [1.0, 0.0]
    for k in range(30):
        sol = solve_ivp(lambda _s, y, uk=u[k]: [y[1], -9.81 * np.sin(y[0]) - 0.1 * y[1] + uk],
                        (t[k], t[k + 1]), x[k], method="DOP853", rtol=1e-12, atol=1e-12)
        x[k + 1] = sol.y[:, -1]
    rep = validate(Trajectory(t, x, u, model=model))
    assert rep.ok, rep.summary()
    assert max(s.max_abs_nodes for s in rep.states) < 1e-7
    # with other parameters the same trajectory is no longer a solution
    rep2 = validate(Trajectory(t, x, u, model=model), p={"g_over_l": 9.0})
    assert not rep2.ok and "theta" in rep2.summary()


def test_rk4_discretisation_error_is_measured_and_meets_the_default_tolerance() -> None:
    # a 1-step RK4 multiple-shooting solution (N = 30) deviates from the truth by its
    # discretisation error; validate must measure exactly |x_rk4 - x_true| at the nodes
    model = _pendulum()
    n = 30
    t = np.linspace(0.0, 3.0, n + 1)
    u = 0.5 * np.sin(2.0 * t[:-1])
    step = model.discretize(0.1, "rk4")
    x_rk = np.zeros((n + 1, 2))
    x_rk[0] = [1.0, 0.0]
    x_true = x_rk.copy()
    for k in range(n):
        x_rk[k + 1] = np.array(step(x_rk[k], u[k], model.p_nominal).full()).ravel()
        sol = solve_ivp(lambda _s, y, uk=u[k]: [y[1], -9.81 * np.sin(y[0]) - 0.1 * y[1] + uk],
                        (t[k], t[k + 1]), x_true[k], method="DOP853", rtol=1e-12, atol=1e-12)
        x_true[k + 1] = sol.y[:, -1]
    rep = validate(Trajectory(t, x_rk, u, model=model))
    expected = np.max(np.abs(x_rk - x_true), axis=0)
    got = np.array([s.max_abs_nodes for s in rep.states])
    np.testing.assert_allclose(got, expected, rtol=1e-3, atol=1e-9)
    assert rep.ok, rep.summary()
    # with a tolerance below the discretisation error it is reported as failing
    assert not validate(Trajectory(t, x_rk, u, model=model), rtol=expected.max() / 100).ok


def test_polynomial_controls_inside_the_integrator() -> None:
    # cubic-in-time control given as a polynomial of degree 3 per interval, x from the
    # closed form of u(t) = c0 + c1 t + c2 t^2 + c3 t^3 integrated twice
    model = _double_integrator()
    c = np.array([0.3, -1.0, 0.6, 0.4])
    t = np.linspace(0.0, 1.5, 4)
    poly_u = np.polynomial.Polynomial(c)
    poly_v = poly_u.integ()
    poly_x = poly_v.integ()
    nodes = t[:-1, None] + np.array([0.0, 1 / 3, 2 / 3, 1.0])[None, :] * 0.5
    u_pp = PiecewisePolynomial.from_nodes(t, [0.0, 1 / 3, 2 / 3, 1.0], poly_u(nodes)[:, :, None])
    x = np.stack([poly_x(t), poly_v(t)], axis=1)
    x_pp = PiecewisePolynomial.from_nodes(
        t, np.linspace(0.0, 1.0, 6),
        np.stack([poly_x(t[:-1, None] + np.linspace(0, 0.5, 6)[None, :]),
                  poly_v(t[:-1, None] + np.linspace(0, 0.5, 6)[None, :])], axis=-1))
    traj = Trajectory(t, x, poly_u(t)[:, None], model=model, x_interp=x_pp, u_interp=u_pp)
    rep = validate(traj)
    assert rep.ok, rep.summary()
    assert rep.max_deviation.max() < 1e-8
    # the same states with the controls held constant (ZOH of the node values) fail
    zoh = Trajectory(t, x, poly_u(t[:-1])[:, None], model=model, x_interp=x_pp)
    assert not validate(zoh).ok


def test_node_controls_must_be_the_simulated_ones() -> None:
    # the bang-bang closed form validates; the same trajectory with its u array zeroed but
    # its u_interp kept (what was simulated) must fail, naming the control and the mismatch
    # (1 m/s^2 at the first node, the node value being 0 and the simulated one +1)
    model = _double_integrator(u_lb=-1.0, u_ub=1.0)
    t = np.linspace(0.0, 2.0, 21)
    u = np.where(t[:-1] < 1.0, 1.0, -1.0)
    good = Trajectory(t, _zoh_exact(t, u, (0.0, 0.0)), u, model=model)
    rep = validate(good)
    assert rep.ok and [c.name for c in rep.controls] == ["acc"]
    assert rep.controls[0].max_abs == 0.0
    zeroed = good.replace(u=np.zeros_like(u), u_interp=good.u_interp, x_interp=good.x_interp)
    np.testing.assert_array_equal(zeroed.u_at(t[:-1]), good.u_at(t[:-1]))  # u_interp kept
    bad = validate(zeroed)
    assert not bad.ok
    (check,) = bad.controls
    assert not check.ok and check.max_abs == 1.0 and check.t_worst == 0.0
    assert any("control acc" in line and "u_interp" in line for line in bad.failures())
    assert "FAIL" in bad.summary()
    # the re-simulation itself (of u_interp) still matches the states: only u is wrong
    assert all(s.ok for s in bad.states)
    # node controls (K rows, piecewise linear u_interp) are checked at every node, the last too
    lin = Trajectory(t, _zoh_exact(t, np.zeros(20), (0.0, 0.0)), np.zeros(21), model=model)
    assert validate(lin).ok
    shifted = lin.replace(u=np.r_[np.zeros(20), 0.5], u_interp=lin.u_interp)
    (c_last,) = validate(shifted).controls
    assert not c_last.ok and c_last.t_worst == 2.0 and c_last.max_abs == 0.5


# ---------------------------------------------------------------- failing
def test_perturbed_state_fails_and_names_the_state() -> None:
    model = _double_integrator()
    t = np.linspace(0.0, 2.0, 21)
    u = np.where(t[:-1] < 1.0, 1.0, -1.0)
    x = _zoh_exact(t, u, (0.0, 0.0))
    x[12, 1] += 0.01  # 1 % of the peak speed of 1 m/s
    rep = validate(Trajectory(t, x, u, model=model))
    assert not rep.ok
    vel = rep.states[1]
    assert not vel.ok and vel.name == "vel"
    assert vel.max_abs_nodes == pytest.approx(0.01, rel=1e-6)
    assert vel.t_worst == pytest.approx(t[12])
    assert any("state vel" in line for line in rep.failures())
    assert "FAILED" in rep.summary() and "FAIL" in rep.summary().splitlines()[4]
    with pytest.raises(ValidationError, match="vel"):
        rep.raise_if_failed()


def test_control_bound_violation_fails_and_names_the_bound() -> None:
    model = _double_integrator(u_lb=-1.0, u_ub=1.0)
    t = np.linspace(0.0, 1.0, 11)
    u = np.full(10, 0.5)
    u[3] = 1.01
    rep = validate(Trajectory(t, _zoh_exact(t, u, (0.0, 0.0)), u, model=model))
    assert not rep.ok
    assert all(s.ok for s in rep.states)  # dynamics consistent: only the bound fails
    (bad,) = [b for b in rep.bounds if not b.ok]
    assert bad.name == "acc <= 1" and bad.kind == "control bound"
    assert bad.violation == pytest.approx(0.01, rel=1e-9)
    assert t[3] <= bad.t_worst < t[4]
    assert any("acc <= 1" in line for line in rep.failures())


def test_state_bound_violation_between_nodes_is_caught() -> None:
    # u = -1, v0 = 0.5: pos(t) = 0.5 t - t^2/2 peaks at t = 0.5 (0.125 m) between nodes
    model = _double_integrator(x_ub=[0.121, np.inf])
    t = np.array([0.0, 0.4, 0.8, 1.2])
    u = -np.ones(3)
    x = _zoh_exact(t, u, (0.0, 0.5))
    assert x[:, 0].max() < 0.121  # the nodes alone satisfy the bound
    rep = validate(Trajectory(t, x, u, model=model), n_fine=40)
    assert not rep.ok
    (bad,) = [b for b in rep.bounds if not b.ok]
    assert bad.name == "pos <= 0.121" and bad.kind == "state bound"
    assert bad.violation == pytest.approx(0.125 - 0.121, abs=1e-5)
    assert bad.t_worst == pytest.approx(0.5, abs=0.011)
    assert bad.violation_sim == pytest.approx(bad.violation, abs=1e-8)
    # a bound above the peak passes
    ok_model = model.with_bounds(x_ub=[0.1251, np.inf])
    assert validate(Trajectory(t, x, u, model=ok_model)).ok


def test_path_constraint_violation_between_nodes_is_caught() -> None:
    model = _double_integrator()
    t = np.array([0.0, 0.4, 0.8, 1.2])
    u = -np.ones(3)
    x = _zoh_exact(t, u, (0.0, 0.5))
    traj = Trajectory(t, x, u, model=model, constraints=[_pos_constraint(0.121)])
    rep = traj.validate(n_fine=20)
    assert not rep.ok
    (bad,) = rep.constraints
    assert not bad.ok and bad.kind == "path constraint" and bad.name == "height <= 0.121"
    assert bad.violation == pytest.approx(0.004, abs=1e-4)
    assert bad.t_worst == pytest.approx(0.5, abs=0.021)
    assert "height <= 0.121" in rep.summary()
    ok = Trajectory(t, x, u, model=model, constraints=[_pos_constraint(0.126)])
    assert ok.validate().ok


def test_time_dependent_path_constraint() -> None:
    # g(t, x) = pos - t / 10 <= 0 with pos = t^2 / 2 (u = 1): violated for t > 0.2
    model = _double_integrator()
    tt = ca.SX.sym("t")
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    p = ca.SX.sym("p", 0)
    con = PathConstraint("ramp", ca.Function("ramp", [tt, x, u, p], [x[0] - tt / 10]), ub=0.0)
    t = np.linspace(0.0, 0.2, 5)
    u_ = np.ones(4)
    assert validate(Trajectory(t, _zoh_exact(t, u_, (0.0, 0.0)), u_, model=model,
                               constraints=[con])).ok
    t2 = np.linspace(0.0, 0.4, 5)
    rep = validate(Trajectory(t2, _zoh_exact(t2, u_, (0.0, 0.0)), u_, model=model,
                              constraints=[con]))
    assert not rep.ok
    # max of t^2/2 - t/10 on [0, 0.4] is at t = 0.4: 0.04
    assert rep.constraints[0].violation == pytest.approx(0.04, rel=1e-9)


def test_unconverged_solution_fails() -> None:
    model = _double_integrator()
    t = np.linspace(0.0, 1.0, 5)
    u = np.ones(4)
    traj = Trajectory(t, _zoh_exact(t, u, (0.0, 0.0)), u, model=model, converged=False)
    rep = validate(traj)
    assert not rep.ok and all(s.ok for s in rep.states)
    assert "did not converge" in rep.summary()


def test_restart_measures_the_local_error_of_an_unstable_system() -> None:
    # xdot = 5 x (unstable): a tiny error at the first node grows by e^5 over the horizon in
    # a simulation from x(0), but restarting at each node sees only the local error
    xs = ca.SX.sym("x")
    us = ca.SX.sym("u", 0)
    model = Model.from_expressions("growth", xs, us, 5.0 * xs)
    t = np.linspace(0.0, 1.0, 11)
    x = np.exp(5.0 * t)[:, None]
    x[1:] *= 1.0 + 1e-5  # a 1e-5 relative error made on the first interval, then exact
    traj = Trajectory(t, x, None, model=model)
    glob = validate(traj)
    local = validate(traj, restart=True)
    assert glob.states[0].max_abs_nodes == pytest.approx(1e-5 * np.exp(5.0), rel=1e-2)
    assert local.states[0].max_abs_nodes == pytest.approx(1e-5 * np.exp(0.5), rel=1e-2)
    assert glob.restart is False and local.restart is True


def test_validate_bad_input() -> None:
    model = _double_integrator()
    t = np.linspace(0.0, 1.0, 3)
    traj = Trajectory(t, np.zeros((3, 2)), np.zeros(2))
    with pytest.raises(InvalidInputError, match="model"):
        validate(traj)
    with pytest.raises(DimensionError, match="nx, nu"):
        validate(Trajectory(t, np.zeros((3, 3)), np.zeros(2)), model=model)
    with pytest.raises(InvalidInputError, match="rtol"):
        validate(traj, model=model, rtol=-1.0)
    with pytest.raises(InvalidInputError, match="n_fine"):
        validate(traj, model=model, n_fine=0)
    with pytest.raises(InvalidInputError, match="Trajectory"):
        validate("not a trajectory", model=model)  # type: ignore[arg-type]
    # tol is an alias of rtol
    assert validate(traj, model=model, tol=1e-2).rtol == 1e-2


def test_blow_up_is_reported_as_a_failed_simulation() -> None:
    # xdot = x^2 from x(0) = 1 blows up at t = 1; the "trajectory" claims a calm x = 1 + t
    xs = ca.SX.sym("x")
    us = ca.SX.sym("u", 0)
    model = Model.from_expressions("blowup", xs, us, xs**2)
    t = np.linspace(0.0, 2.0, 9)
    rep = validate(Trajectory(t, (1.0 + t)[:, None], None, model=model))
    assert not rep.ok and rep.error
    assert "simulation failed" in rep.summary()
    assert not rep.states[0].ok


def test_control_breaks_between_nodes_are_integrated_exactly() -> None:
    # nodes every 0.5 s but the control switches every 0.25 s: the re-simulation must follow
    # the control polynomial's own breaks, giving the closed form at the nodes
    model = _double_integrator()
    tb = np.linspace(0.0, 1.0, 5)
    ub = np.array([1.0, -1.0, 2.0, 0.0])
    x_fine = _zoh_exact(tb, ub, (0.0, 0.0))
    t = tb[::2]
    u_pp = PiecewisePolynomial.zoh(tb, ub[:, None])
    traj = Trajectory(t, x_fine[::2], ub[::2], model=model, u_interp=u_pp)
    rep = validate(traj)
    assert max(s.max_abs_nodes for s in rep.states) < 1e-8
    assert rep.t_fine.size == 4 * 10 + 1


def test_open_loop_unstable_plan_is_told_apart_from_a_coarse_grid():
    """x' = 2x + u over 10 s: the plan (RK4 shooting, N = 100) is accurate interval by
    interval, but applied open loop its small errors grow like e^{2t}. scipy confirms both:
    from x(0) the zero-order-hold controls drift far from the plan, restarted at each node they
    land on the next node. Validation must fail (the plan cannot be applied as is), say why,
    and the refinement's advice must name feedback, not only a finer grid."""
    import sys
    from pathlib import Path

    from scipy.integrate import solve_ivp

    sys.path.insert(0, str(Path(__file__).parent))
    from problems.base import model as scalar_model

    from ocp.problem import OCP
    from ocp.solve import solve

    m = scalar_model("unstable", 1, 1, lambda x, u: [2.0 * x[0] + u[0]])
    o = OCP(m, N=100, T=10.0)
    o.running_cost(o.x[0] ** 2 + o.u[0] ** 2)
    o.initial_state([1.0])
    o.final_state([0.0])
    traj = solve(o)

    def rhs_on(k):  # noqa: ANN001, ANN202
        return lambda t, x: 2.0 * x + traj.u[k]

    x, local = np.array([1.0]), 0.0
    for k in range(traj.t.size - 1):
        span = (traj.t[k], traj.t[k + 1])
        x = solve_ivp(rhs_on(k), span, x, rtol=1e-11, atol=1e-13).y[:, -1]
        step = solve_ivp(rhs_on(k), span, traj.x[k], rtol=1e-11, atol=1e-13).y[:, -1]
        local = max(local, float(abs(step[0] - traj.x[k + 1, 0])))
    scale = float(np.max(np.abs(traj.x)))
    assert abs(x[0] - traj.x[-1, 0]) > 1e-3 * scale      # open loop: far off the plan
    assert local < 1e-3 * scale                           # each interval: on the plan
    report = traj.validation
    assert not traj.ok and report.local_ok is True
    assert "open loop unstable" in report.summary()
    assert not traj.refinement.ok and "feedback" in traj.refinement.advice


def test_a_stable_plan_gets_no_open_loop_verdict():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from problems.base import model as scalar_model

    from ocp.problem import OCP
    from ocp.solve import solve

    m = scalar_model("stable", 1, 1, lambda x, u: [-2.0 * x[0] + u[0]])
    o = OCP(m, N=100, T=10.0)
    o.running_cost(o.x[0] ** 2 + o.u[0] ** 2)
    o.initial_state([1.0])
    o.final_state([0.5])
    traj = solve(o)
    assert traj.ok and traj.validation.local_ok is None
