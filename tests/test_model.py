"""Model and simulate against closed-form solutions of a harmonic oscillator."""

import casadi as ca
import numpy as np
import pytest

from models import DimensionError, Model, NonFiniteError, UnknownNameError, simulate
from models.errors import InvalidInputError


@pytest.fixture()
def oscillator() -> Model:
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    k = ca.SX.sym("k")
    return Model.from_expressions("osc", x, u, ca.vertcat(x[1], -k * x[0] + u), k,
                                  state_names=["pos", "vel"], control_names=["force"],
                                  param_names=["k"], p_nominal=[4.0])


def test_simulation_matches_closed_form(oscillator):
    t = np.linspace(0, 3, 31)
    sim = simulate(oscillator, [1.0, 0.0], t, np.zeros((30, 1)))
    np.testing.assert_allclose(sim.x[:, 0], np.cos(2 * t), atol=1e-7)
    np.testing.assert_allclose(sim.x[:, 1], -2 * np.sin(2 * t), atol=1e-7)


def test_constant_force_offset(oscillator):
    # x'' + 4 x = 2 from rest at 0: x = 0.5 (1 - cos 2t)
    t = np.linspace(0, 2, 21)
    sim = simulate(oscillator, [0.0, 0.0], t, np.full((20, 1), 2.0))
    np.testing.assert_allclose(sim.x[:, 0], 0.5 * (1 - np.cos(2 * t)), atol=1e-8)


def test_linear_hold_ramp():
    # x' = u with u(t) = t linearly interpolated exactly: x = t^2 / 2
    x = ca.SX.sym("x")
    u = ca.SX.sym("u")
    m = Model.from_expressions("int", x, u, u)
    t = np.linspace(0, 1, 5)
    sim = simulate(m, [0.0], t, t.reshape(-1, 1), hold="linear")
    np.testing.assert_allclose(sim.x[:, 0], t**2 / 2, atol=1e-9)


def test_policy_feedback(oscillator):
    # u = 4 x cancels the spring: constant velocity motion (sampled, but exact for ZOH
    # only at the start); use a fine grid and compare with x = v t
    t = np.linspace(0, 1, 2001)
    sim = simulate(oscillator, [0.0, 1.0], t, policy=lambda ti, xi: [4.0 * xi[0]])
    assert abs(sim.x[-1, 0] - 1.0) < 1e-3


@pytest.mark.parametrize("method,order", [("euler", 1), ("midpoint", 2), ("heun", 2),
                                          ("rk3", 3), ("rk4", 4), ("rk38", 4)])
def test_discretisation_order(oscillator, method, order):
    # global error over a fixed horizon against the closed form: order p means halving the
    # substep divides it by 2^p (observed on two successive halvings)
    exact = np.cos(2 * 0.5)
    errs = []
    for substeps in (8, 16, 32):
        f = oscillator.discretize(0.5, method, substeps)
        errs.append(abs(float(f([1, 0], 0, 4)[0]) - exact))
    for coarse, fine in zip(errs[:-1], errs[1:]):
        assert abs(np.log2(coarse / fine) - order) < 0.2


def test_cvodes_step_and_free_dt(oscillator):
    f = oscillator.discretize(None, "cvodes")
    np.testing.assert_allclose(float(f([1, 0], 0, 4, 0.3)[0]), np.cos(0.6), atol=1e-9)


def test_linearize_against_finite_differences(oscillator):
    a, b = oscillator.linearize([0.3, -0.2], [0.1])
    eps = 1e-6
    fd = np.column_stack([
        (oscillator.rhs([0.3 + eps * (i == 0), -0.2 + eps * (i == 1)], 0.1)
         - oscillator.rhs([0.3 - eps * (i == 0), -0.2 - eps * (i == 1)], 0.1)) / (2 * eps)
        for i in range(2)])
    np.testing.assert_allclose(a, fd, atol=1e-8)
    np.testing.assert_allclose(b, [[0.0], [1.0]])


def test_parameters_by_name(oscillator):
    stiff = oscillator.with_parameters({"k": 9.0})
    np.testing.assert_allclose(stiff.rhs([1, 0], 0), [0, -9])
    with pytest.raises(UnknownNameError, match="'mass'"):
        oscillator.with_parameters({"mass": 1.0})


def test_bad_input_errors(oscillator):
    with pytest.raises(DimensionError, match=r"expected shape \(2,\), got \(3,\)"):
        oscillator.rhs([1, 2, 3], 0)
    with pytest.raises(NonFiniteError):
        simulate(oscillator, [np.nan, 0], [0, 1], [[0.0]])
    with pytest.raises(DimensionError):
        simulate(oscillator, [0, 0], [0, 1, 2], np.zeros((5, 1)))
    with pytest.raises(UnknownNameError):
        oscillator.state_index("angle")


def test_symbolic_in_symbolic_out(oscillator):
    x = ca.SX.sym("x", 2)
    out = oscillator.rhs(x, 0.0)
    assert isinstance(out, ca.SX)


def test_more_bad_input_is_named(oscillator):
    from models import InvalidInputError

    with pytest.raises(InvalidInputError, match="parameter 'k'"):
        oscillator.with_parameters({"k": "stiff"})
    with pytest.raises(InvalidInputError, match="substeps"):
        oscillator.discretize(0.1, "rk4", 2.5)
    with pytest.raises(InvalidInputError, match="dt"):
        oscillator.discretize("a")


def test_model_names_that_casadi_refuses_are_accepted():
    """A hyphen, a space or a leading digit in the name (CasADi Function names cannot have
    them): the model builds, keeps its name and solves (Bryson-Denham with
    x <= l = 1/9: J* = 4 / (9 l) = 4, Bryson & Ho 1975, §3.11)."""
    import ocp

    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    for name in ("bryson-denham", "2 link arm", "x.y"):
        m = Model.from_expressions(name, x, u, ca.vertcat(x[1], u))
        assert m.name == name
    problem = ocp.OCP(m, N=60, T=1.0)
    problem.running_cost(0.5 * problem.u ** 2)
    problem.initial_state([0.0, 1.0])
    problem.final_state([0.0, -1.0])
    problem.path_constraint(problem.x[0], ub=1.0 / 9.0)
    traj = ocp.solve(problem, ocp.Collocation(3, "radau"))
    # Radau-3 at N = 60: the constrained arc is resolved to ~1e-7 of J*; 1e-4 leaves room
    assert abs(traj.cost - 4.0) < 1e-4 * 4.0


def test_model_name_must_be_a_string():
    x = ca.SX.sym("x")
    with pytest.raises(InvalidInputError):
        Model.from_expressions("", x, ca.SX.sym("u"), -x)
    with pytest.raises(InvalidInputError):
        Model.from_expressions(3, x, ca.SX.sym("u"), -x)
