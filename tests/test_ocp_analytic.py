"""Optimal control problems with analytic optima, solved with every transcription, by IPOPT
and FATROP, and validated by CVODES re-simulation."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import brentq

from models import Model
from ocp.problem import OCP, FreeTime
from ocp.solve import OCPSolver, solve
from ocp.transcription import Collocation, HermiteSimpson, MultipleShooting, Trapezoidal

G = 9.81

TRANSCRIPTIONS = [
    pytest.param(MultipleShooting(), id="shooting"),
    pytest.param(MultipleShooting(substeps=4), id="shooting4"),
    pytest.param(Trapezoidal(), id="trapezoidal"),
    pytest.param(HermiteSimpson(), id="hermite_simpson"),
    pytest.param(HermiteSimpson(control="polynomial"), id="hermite_simpson_poly"),
    pytest.param(Collocation(3, "legendre"), id="legendre3"),
    pytest.param(Collocation(3, "radau"), id="radau3"),
    pytest.param(Collocation(3, "legendre", control="collocated"), id="legendre3_collocated"),
    pytest.param(Collocation(3, "radau", control="collocated"), id="radau3_collocated"),
    pytest.param(Collocation(3, "legendre", control="zoh"), id="legendre3_zoh"),
]
HIGH_ORDER = (HermiteSimpson, Collocation)


def high_order(tr: object) -> bool:
    """Fourth order or more in the states (the default linear controls included)."""
    return isinstance(tr, HIGH_ORDER) and getattr(tr, "control", "") != "zoh"


def polynomial_controls(tr: object) -> bool:
    """Free controls between the nodes (bounds hold at the points only)."""
    return getattr(tr, "control", "") in ("polynomial", "collocated")


def linear_controls(tr: object) -> bool:
    """First-order hold: u piecewise linear between bounded node values."""
    return isinstance(tr, Trapezoidal) or getattr(tr, "control", "") == "linear"


def double_integrator(a_max: float | None = None) -> Model:
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    bounds = {} if a_max is None else {"u_lb": [-a_max], "u_ub": [a_max]}
    return Model.from_expressions("double_integrator", x, u, ca.vertcat(x[1], u),
                                  state_names=["s", "v"], control_names=["a"],
                                  state_units=["m", "m/s"], control_units=["m/s^2"], **bounds)


# ---------------------------------------------------------------------- brachistochrone
def brachistochrone_model() -> Model:
    x = ca.SX.sym("x", 3)
    th = ca.SX.sym("theta")
    xdot = ca.vertcat(x[2] * ca.sin(th), -x[2] * ca.cos(th), G * ca.cos(th))
    return Model.from_expressions("brachistochrone", x, th, xdot, state_names=["x", "y", "v"],
                                  control_names=["theta"], u_lb=[0.0], u_ub=[np.pi])


def cycloid_time(xf: float, yf: float) -> float:
    """Analytic minimum time along the cycloid x = R(φ - sin φ), y = -R(1 - cos φ)."""
    phi = brentq(lambda p: (p - np.sin(p)) / (1 - np.cos(p)) - xf / -yf, 1e-6, 2 * np.pi - 1e-6)
    R = -yf / (1 - np.cos(phi))
    return float(phi * np.sqrt(R / G))


@pytest.mark.parametrize("solver", ["ipopt", "fatrop"])
@pytest.mark.parametrize("tr", TRANSCRIPTIONS)
def test_brachistochrone_final_time_is_the_cycloid_time(tr: object, solver: str) -> None:
    xf, yf = 2.0, -1.0
    T_star = cycloid_time(xf, yf)
    o = OCP(brachistochrone_model(), N=30, T=FreeTime(1.0, 0.1, 5.0))
    o.terminal_cost(o.T)
    o.initial_state([0.0, 0.0, 0.0])
    o.final_state({"x": xf, "y": yf})
    # not u = π/2 exactly (horizontal): with v(0) = 0 that guess gives v̇ = g cos u = 0, a
    # singular point of the dynamics from which IPOPT stalled with Radau 3 (3000 iterations)
    o.guess(u=[1.5])
    traj = solve(o, tr, solver)
    assert traj.converged
    rel = 1e-6 if high_order(tr) else 5e-4
    assert traj.final_time == pytest.approx(T_star, rel=rel)
    assert traj.cost == pytest.approx(traj.final_time, rel=1e-9)
    report = traj.validate(rtol=1e-3 if high_order(tr) else 3e-3)
    assert report.ok, report.summary()


# ---------------------------------------------------------------------- minimum time
@pytest.mark.parametrize("solver", ["ipopt", "fatrop", "sqp"])
@pytest.mark.parametrize("tr", TRANSCRIPTIONS)
def test_minimum_time_double_integrator_is_bang_bang(tr: object, solver: str) -> None:
    d, a = 1.5, 2.0
    T_star = 2 * np.sqrt(d / a)  # accelerate to the midpoint, brake to rest
    o = OCP(double_integrator(a), N=20, T=FreeTime(1.0, 0.1, 10.0))
    o.terminal_cost(o.T)
    o.initial_state([0.0, 0.0])
    o.final_state([d, 0.0])
    traj = solve(o, tr, solver)
    # a linear control cannot switch within an interval: it spends part of one interval on
    # the switch, which costs O(h) in T (2.5e-3 for trapezoidal, 1.7e-3 for the fourth-order
    # schemes at N = 20); piecewise-constant and polynomial controls switch exactly
    assert traj.final_time == pytest.approx(T_star, rel=5e-3 if linear_controls(tr)
                                            else 1e-6)
    # bang-bang: full acceleration in the first half, full braking in the second
    t_mid = traj.t[:-1] + 0.5 * np.diff(traj.t)
    u = traj.u_at(t_mid)[:, 0]
    first = t_mid < 0.4 * T_star
    second = t_mid > 0.6 * T_star
    np.testing.assert_allclose(u[first], a, atol=1e-5)
    np.testing.assert_allclose(u[second], -a, atol=1e-5)
    grid = np.linspace(0.0, traj.final_time, 2001)
    overshoot = np.max(np.abs(traj.u_at(grid))) - a
    if polynomial_controls(tr):
        # a quadratic / collocated control may leave |u| <= a between its points at the
        # switch (issue 13: Hermite-Simpson by 12 % of a): validation must say so exactly
        # when the overshoot, measured here on a 2001-point grid, exceeds bound_tol
        report = traj.validate(bound_tol=1e-5, rtol=3e-3)
        assert report.ok == (overshoot <= 1e-5 * a), (overshoot, report.summary())
        return
    # the bound holds everywhere (solver tolerance 1e-8 on the node values)
    assert overshoot <= 1e-6
    # trapezoidal's state is O(h^2) exact: 3e-3 of the peak
    report = traj.validate(bound_tol=1e-5, rtol=3e-3 if isinstance(tr, Trapezoidal)
                           else 1e-3)
    assert report.ok, report.summary()


# ---------------------------------------------------------------------- Bryson-Denham
@pytest.mark.parametrize("tr", TRANSCRIPTIONS)
def test_bryson_denham_state_constraint_cost(tr: object) -> None:
    """min ½∫u², ẍ = u, x(0) = 0, v(0) = 1, x(1) = 0, v(1) = -1, x <= l: J* = 4 / (9 l)
    for l <= 1/6 (Bryson & Ho 1975, §3.11)."""
    ell = 1.0 / 9.0
    o = OCP(double_integrator(), N=30, T=1.0)
    o.running_cost(0.5 * o.u**2)
    o.initial_state([0.0, 1.0])
    o.final_state([0.0, -1.0])
    o.set_bounds("s", -np.inf, ell)
    traj = solve(o, tr)
    J_star = 4.0 / (9.0 * ell)
    assert traj.cost == pytest.approx(J_star, rel=1e-6 if high_order(tr) else 1.5e-2)
    assert np.max(traj.x[:, 0]) <= ell + 1e-7
    if high_order(tr):
        report = traj.validate()
    else:
        # low order: the state constraint holds at the nodes only and x(t) is exact to O(h²)
        report = traj.validate(rtol=1e-2, bound_tol=5e-4)
    assert report.ok, report.summary()


# ---------------------------------------------------------------------- cart-pole P1
@pytest.mark.parametrize("solver,options", [
    ("ipopt", {}), ("fatrop", {}), ("fatrop", {"jit": True}),
    # SQP with the convexified exact Hessian reaches J* but converges only linearly near it:
    # its iterate after 150 iterations is compared (best_iterate)
    ("sqp", {"qp_solver": "qrqp", "max_iter": 150})])
def test_cartpole_swing_up_reference_objective(solver: str, options: dict) -> None:
    """Benchmark P1 (benchmarks/PROBLEMS.md): J* = 58.888336 found by every peer tool
    from the specified guess (states linear between the boundary values, u = 0)."""
    mc, mp, ell = 1.0, 0.3, 0.5
    x = ca.SX.sym("x", 4)
    u = ca.SX.sym("u")
    s, c = ca.sin(x[1]), ca.cos(x[1])
    ddq1 = (ell * mp * s * x[3] ** 2 + u + mp * G * c * s) / (mc + mp * (1 - c**2))
    ddq2 = -(ell * mp * c * s * x[3] ** 2 + u * c + (mc + mp) * G * s) / (
        ell * mc + ell * mp * (1 - c**2))
    model = Model.from_expressions("cartpole", x, u, ca.vertcat(x[2], x[3], ddq1, ddq2),
                                   state_names=["q1", "q2", "dq1", "dq2"], control_names=["F"],
                                   x_lb=[-2.0, -np.inf, -np.inf, -np.inf],
                                   x_ub=[2.0, np.inf, np.inf, np.inf], u_lb=[-20.0], u_ub=[20.0])
    o = OCP(model, N=100, T=2.0)
    o.running_cost(o.control("F") ** 2)
    o.initial_state([0.0, 0.0, 0.0, 0.0])
    o.final_state([1.0, np.pi, 0.0, 0.0])
    o.guess(x="linear", u=[0.0])
    s_ = OCPSolver(o, MultipleShooting(), solver, **options)
    traj = s_.solve(best_iterate=solver == "sqp")
    if not traj.converged:
        # SQP (qrqp, convexified exact Hessian; also tried: regularised Hessian, tol 1e-6,
        # OSQP, L-BFGS) stops at max_iter unconverged: the toolbox must say so, in the
        # validation attached by solve() and in traj.ok, not pass it off as a solution
        assert solver == "sqp"
        assert not traj.ok
        assert "the solver did not converge" in traj.validation.failures()
    assert traj.cost == pytest.approx(58.888336, rel=1e-6)
    again = s_.solve(best_iterate=solver == "sqp")  # the built solver is reusable
    assert again.cost == pytest.approx(traj.cost, rel=1e-10)
    report = traj.validate()
    if solver == "sqp":  # the report fails a non-converged solve; its numbers still count
        assert np.max(report.max_rel_deviation) < 1e-3 and report.worst_violation < 1e-6
    else:
        assert report.ok, report.summary()


def test_collocated_controls_overshoot_between_points_and_validation_says_so():
    # minimum-time double integrator with an odd N: the switch falls inside an interval.
    # Collocated (polynomial) controls break |u| <= 2 between the collocation points and the
    # validation must fail; zero-order-hold controls keep the bound and validate.
    from ocp.transcription import Collocation as Col

    def problem():
        x = ca.SX.sym("x", 2)
        u = ca.SX.sym("u")
        m = Model.from_expressions("di", x, u, ca.vertcat(x[1], u), u_lb=[-2.0], u_ub=[2.0])
        o = OCP(m, N=21, T=FreeTime(2.0, 0.1, 10.0))
        o.terminal_cost(o.T)
        o.initial_state([0.0, 0.0])
        o.final_state([1.0, 0.0])
        return o

    t_star = 2.0 * np.sqrt(1.0 / 2.0)        # rest to rest, distance 1, |u| <= 2
    poly = solve(problem(), Col(3, "legendre", control="collocated"), refine=False)
    assert poly.converged and not poly.validate().ok
    for control in ("zoh", "auto"):
        held = solve(problem(), Col(3, "legendre", control=control))
        grid = np.linspace(0.0, held.final_time, 4000)
        assert np.max(np.abs(held.u_at(grid))) <= 2.0 + 1e-7
        assert held.validate().ok
        assert held.final_time == pytest.approx(t_star, rel=5e-3)
