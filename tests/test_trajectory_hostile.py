"""Hostile inputs to PiecewisePolynomial, Trajectory, PathConstraint, validate and the
trajectory plots: each gets the toolbox's own error (a subclass of ``ocp.errors.ToolboxError``
naming the argument), never a raw numpy/CasADi/Python error, and never a NaN result.

Each case is (call, expected toolbox error class, a word the message must contain).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np
import pytest

from models.model import Model
from ocp import BatchResult, ClosedLoopLog
from ocp.errors import (
    DimensionError,
    InvalidInputError,
    NonFiniteError,
    ToolboxError,
    UnknownNameError,
)
from ocp.plot import plot_closed_loop, plot_envelope, plot_sweep, plot_trajectory
from ocp.polynomial import PiecewisePolynomial
from ocp.trajectory import PathConstraint, Trajectory
from ocp.validate import validate

NAN, INF = float("nan"), float("inf")
T4 = np.linspace(0.0, 1.0, 4)


def _model() -> Model:
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    p = ca.SX.sym("p")
    return Model.from_expressions(
        "double_integrator", x, u, ca.vertcat(x[1], p * u), p, state_names=["pos", "vel"],
        control_names=["acc"], state_units=["m", "m/s"], control_units=["m/s^2"],
        param_names=["gain"], p_nominal=[1.0], u_lb=-1.0, u_ub=1.0)


def _traj(**kw: Any) -> Trajectory:
    return Trajectory(T4, np.zeros((4, 2)), np.zeros((3, 1)), model=_model(), **kw)


def _constraint(**kw: Any) -> PathConstraint:
    t, x, u, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("u"), ca.SX.sym("p")
    return PathConstraint(kw.pop("name", "clearance"),
                          ca.Function("g", [t, x, u, p], [ca.vertcat(x[0], x[1])]), **kw)


_LIN = PiecewisePolynomial.linear([0.0, 1.0], [[0.0], [1.0]])
_CUBIC = PiecewisePolynomial([0.0, 1.0], [[[0.0], [0.0], [0.0], [1.0]]])

def _log() -> ClosedLoopLog:
    t = np.linspace(0.0, 1.0, 5)
    return ClosedLoopLog(t, np.zeros((5, 2)), np.zeros((4, 1)), state_names=["p", "v"],
                         extras={"solve_time": np.full(4, 1e-3), "status": np.zeros(4),
                                 "reference": np.zeros((5, 1))})


def _mc_table() -> BatchResult:
    t = [0.0, 0.5, 1.0]
    rows = [{"a": 1.0, "success": True, "t": t, "x": np.zeros((3, 2))},
            {"a": 2.0, "success": False, "t": t, "x": np.ones((3, 2))}]
    return BatchResult(rows, ["a"])


CASES: list[tuple[str, Callable[[], Any], type[Exception], str]] = [
    # ---------------------------------------------------------------- PiecewisePolynomial
    ("pp breaks NaN", lambda: PiecewisePolynomial([0.0, NAN], np.zeros((1, 1, 1))),
     NonFiniteError, "breaks"),
    ("pp breaks inf", lambda: PiecewisePolynomial([0.0, INF], np.zeros((1, 1, 1))),
     NonFiniteError, "breaks"),
    ("pp breaks decreasing", lambda: PiecewisePolynomial([1.0, 0.0], np.zeros((1, 1, 1))),
     InvalidInputError, "increasing"),
    ("pp breaks repeated", lambda: PiecewisePolynomial.zoh([0.0, 1.0, 1.0], [[1.0], [2.0]]),
     InvalidInputError, "increasing"),
    ("pp breaks 2-D", lambda: PiecewisePolynomial(np.zeros((2, 2)), np.zeros((1, 1, 1))),
     DimensionError, "breaks"),
    ("pp one break", lambda: PiecewisePolynomial([0.0], np.zeros((0, 1, 1))),
     DimensionError, "breaks"),
    ("pp breaks text", lambda: PiecewisePolynomial(["a", "b"], np.zeros((1, 1, 1))),
     InvalidInputError, "breaks"),
    ("pp coeffs text", lambda: PiecewisePolynomial([0.0, 1.0], "abc"),
     InvalidInputError, "coeffs"),
    ("pp coeffs NaN", lambda: PiecewisePolynomial([0.0, 1.0], [[[NAN]]]),
     NonFiniteError, "coeffs"),
    ("pp coeffs 2-D", lambda: PiecewisePolynomial([0.0, 1.0], np.zeros((1, 2))),
     DimensionError, "coeffs"),
    ("pp evaluated at NaN", lambda: _LIN(NAN), NonFiniteError, "t"),
    ("pp evaluated at text", lambda: _LIN("now"), InvalidInputError, "t"),
    ("pp evaluated on a 2-D grid", lambda: _LIN(np.zeros((2, 2))), DimensionError, "t"),
    ("pp overflow far outside", lambda: _CUBIC(1e200), NonFiniteError, "overflow"),
    ("pp interval at NaN", lambda: _LIN.interval([0.5, NAN]), NonFiniteError, "t"),
    ("pp derivative order text", lambda: _LIN.derivative("1"), InvalidInputError, "order"),
    ("pp derivative order 1.5", lambda: _LIN.derivative(1.5), InvalidInputError, "order"),
    ("pp derivative order True", lambda: _LIN.derivative(True), InvalidInputError, "order"),
    ("pp zoh values NaN", lambda: PiecewisePolynomial.zoh([0.0, 1.0], [[NAN]]),
     NonFiniteError, "values"),
    ("pp linear values rows", lambda: PiecewisePolynomial.linear([0.0, 1.0], [[0.0]]),
     DimensionError, "values"),
    ("pp hermite slope NaN", lambda: PiecewisePolynomial.cubic_hermite(
        [0.0, 1.0], [[0.0], [1.0]], [[0.0], [NAN]]), NonFiniteError, "xdot"),
    ("pp hermite x text", lambda: PiecewisePolynomial.cubic_hermite(
        [0.0, 1.0], "ab", [[0.0], [1.0]]), InvalidInputError, "x"),
    ("pp nodes NaN", lambda: PiecewisePolynomial.from_nodes(
        [0.0, 1.0], [0.0, NAN], np.zeros((1, 2, 1))), NonFiniteError, "local_nodes"),
    ("pp nodes text", lambda: PiecewisePolynomial.from_nodes(
        [0.0, 1.0], ["a", "b"], np.zeros((1, 2, 1))), InvalidInputError, "local_nodes"),
    ("pp node values NaN", lambda: PiecewisePolynomial.from_nodes(
        [0.0, 1.0], [0.0, 1.0], [[[0.0], [NAN]]]), NonFiniteError, "values"),
    # ---------------------------------------------------------------- Trajectory
    ("traj t NaN", lambda: Trajectory([0.0, NAN, 1.0], np.zeros((3, 1))), NonFiniteError, "t"),
    ("traj t not increasing", lambda: Trajectory([0.0, 2.0, 1.0], np.zeros((3, 1))),
     InvalidInputError, "increasing"),
    ("traj t text", lambda: Trajectory("abc", np.zeros((3, 1))), InvalidInputError, "t"),
    ("traj t scalar", lambda: Trajectory(1.0, np.zeros((1, 1))), DimensionError, "t"),
    ("traj x NaN", lambda: Trajectory(T4, np.full((4, 2), NAN), np.zeros((3, 1)),
                                      model=_model()), NonFiniteError, "x"),
    ("traj x text", lambda: Trajectory(T4, "xxxx"), InvalidInputError, "x"),
    ("traj x shape", lambda: Trajectory(T4, np.zeros((4, 3)), np.zeros((3, 1)),
                                        model=_model()), DimensionError, "x"),
    ("traj u inf", lambda: Trajectory(T4, np.zeros((4, 2)), np.full((3, 1), INF),
                                      model=_model()), NonFiniteError, "u"),
    ("traj u rows", lambda: Trajectory(T4, np.zeros((4, 2)), np.zeros((5, 1)),
                                       model=_model()), DimensionError, "u"),
    ("traj p NaN", lambda: _traj(p=[NAN]), NonFiniteError, "p"),
    ("traj p length", lambda: _traj(p=[1.0, 2.0]), DimensionError, "p"),
    ("traj p text", lambda: _traj(p="gain"), InvalidInputError, "p"),
    ("traj x_lb NaN", lambda: _traj(x_lb=[NAN, 0.0]), NonFiniteError, "x_lb"),
    ("traj x_lb above x_ub", lambda: _traj(x_lb=[2.0, 0.0], x_ub=[1.0, 1.0]),
     InvalidInputError, "lb <= ub"),
    ("traj u_lb above the model's u_ub", lambda: _traj(u_lb=5.0), InvalidInputError,
     "lb <= ub"),
    ("traj cost NaN", lambda: _traj(cost=NAN), NonFiniteError, "cost"),
    ("traj cost text", lambda: _traj(cost="low"), InvalidInputError, "cost"),
    ("traj stats not a mapping", lambda: _traj(stats=[1, 2]), InvalidInputError, "stats"),
    ("traj extras not a mapping", lambda: _traj(extras=[np.zeros(4)]), InvalidInputError,
     "extras"),
    ("traj one constraint not in a sequence", lambda: _traj(constraints=_constraint()),
     InvalidInputError, "constraints"),
    ("traj model not a Model", lambda: Trajectory(T4, np.zeros((4, 2)), model="cartpole"),
     InvalidInputError, "model"),
    ("traj state_names a string", lambda: _traj(state_names="pv"), InvalidInputError,
     "state_names"),
    ("traj state_names duplicated", lambda: _traj(state_names=["a", "a"]), InvalidInputError,
     "unique"),
    ("traj converged text", lambda: _traj(converged="yes"), InvalidInputError, "converged"),
    ("traj u_interp not a polynomial", lambda: _traj(u_interp=np.zeros(3)), InvalidInputError,
     "u_interp"),
    ("traj resample NaN", lambda: _traj().resample([0.0, NAN, 1.0]), NonFiniteError, "t_new"),
    ("traj resample text", lambda: _traj().resample("fine"), InvalidInputError, "t_new"),
    ("traj unknown state", lambda: _traj().state("height"), UnknownNameError, "height"),
    # ---------------------------------------------------------------- PathConstraint
    ("constraint lb NaN", lambda: _constraint(lb=NAN), NonFiniteError, "lb"),
    ("constraint lb above ub", lambda: _constraint(lb=[0.0, 2.0], ub=[1.0, 1.0]),
     InvalidInputError, "lb <= ub"),
    ("constraint lb text", lambda: _constraint(lb="low"), InvalidInputError, "lb"),
    ("constraint lb length", lambda: _constraint(lb=[0.0, 0.0, 0.0]), DimensionError, "lb"),
    ("constraint empty name", lambda: _constraint(name=""), InvalidInputError, "name"),
    ("constraint fn not a Function", lambda: PathConstraint("c", lambda t, x, u, p: x),
     InvalidInputError, "casadi.Function"),
    ("constraint evaluated with a wrong x", lambda: _constraint().evaluate(
        [0.0, 1.0], np.zeros((2, 3)), np.zeros((2, 1)), [1.0]), DimensionError, "x"),
    # ---------------------------------------------------------------- validate
    ("validate rtol NaN", lambda: validate(_traj(), rtol=NAN), InvalidInputError, "rtol"),
    ("validate atol inf", lambda: validate(_traj(), atol=INF), InvalidInputError, "atol"),
    ("validate bound_tol NaN", lambda: validate(_traj(), bound_tol=NAN), InvalidInputError,
     "bound_tol"),
    ("validate bound_tol text", lambda: validate(_traj(), bound_tol="1e-6"), InvalidInputError,
     "bound_tol"),
    ("validate control_tol negative", lambda: validate(_traj(), control_tol=-1.0),
     InvalidInputError, "control_tol"),
    ("validate sim_tol zero", lambda: validate(_traj(), sim_tol=0.0), InvalidInputError,
     "sim_tol"),
    ("validate n_fine NaN", lambda: validate(_traj(), n_fine=NAN), InvalidInputError, "n_fine"),
    ("validate n_fine text", lambda: validate(_traj(), n_fine="10"), InvalidInputError,
     "n_fine"),
    ("validate n_fine 2.5", lambda: validate(_traj(), n_fine=2.5), InvalidInputError, "n_fine"),
    ("validate restart text", lambda: validate(_traj(), restart="no"), InvalidInputError,
     "restart"),
    ("validate model not a Model", lambda: validate(_traj(), model="double_integrator"),
     InvalidInputError, "model"),
    ("validate p NaN", lambda: validate(_traj(), p=[NAN]), NonFiniteError, "p"),
    ("validate p unknown name", lambda: validate(_traj(), p={"mass": 2.0}), UnknownNameError,
     "mass"),
    ("validate unknown option", lambda: _traj().validate(tolerance=1e-3), UnknownNameError,
     "tolerance"),
    ("validate a non-trajectory", lambda: validate({"t": T4}), InvalidInputError, "Trajectory"),
    # ---------------------------------------------------------------- plots
    ("plot n_points NaN", lambda: plot_trajectory(_traj(), n_points=NAN), InvalidInputError,
     "n_points"),
    ("plot state index out of range", lambda: plot_trajectory(_traj(), states=[5]),
     InvalidInputError, "out of range"),
    ("plot report of another trajectory", lambda: plot_trajectory(
        _traj(), report=validate(Trajectory(np.linspace(0.0, 1.0, 6), np.zeros((6, 2)),
                                            np.zeros((5, 1)), model=_model()), n_fine=3)),
     InvalidInputError, "report"),
    ("plot unknown option", lambda: _traj().plot(colour="red"), UnknownNameError, "colour"),
    ("mpc plot of a plain trajectory", lambda: plot_closed_loop(_traj()), InvalidInputError,
     "solve_time"),
    ("mpc plot horizons text", lambda: plot_closed_loop(_log(), horizons="all"),
     InvalidInputError, "horizons"),
    ("mpc plot reference on an unknown state", lambda: plot_closed_loop(
        _log(), reference_states=["height"]), UnknownNameError, "height"),
    ("envelope reference of two lengths", lambda: plot_envelope(
        _mc_table(), 0, reference=([0.0, 1.0], [1.0, 2.0, 3.0])), InvalidInputError,
     "reference"),
    ("envelope state out of range", lambda: plot_envelope(_mc_table(), 5), InvalidInputError,
     "state"),
    ("sweep over three parameters", lambda: plot_sweep(_mc_table(), "a,b,c"),
     InvalidInputError, "one or two"),
    ("load with a non-model", lambda: Trajectory.load("missing.npz", model="cartpole"),
     InvalidInputError, "model"),
]


@pytest.mark.parametrize(("call", "error", "word"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_hostile_input_gets_a_toolbox_error(call: Callable[[], Any], error: type[Exception],
                                            word: str) -> None:
    with pytest.raises(error, match=word) as info:
        call()
    assert isinstance(info.value, ToolboxError)


def test_case_count() -> None:
    # the report states this count; at least 25 hostile cases are required
    assert len(CASES) >= 25


def test_sanitised_casadi_name_evaluates_like_numpy() -> None:
    # a user label with spaces and a hyphen becomes a valid CasADi Function name; the
    # Function evaluates the same polynomial as the numpy path (same arithmetic, 1e-14)
    pp = PiecewisePolynomial.cubic_hermite([0.0, 0.5, 1.0], [[0.0], [1.0], [0.0]],
                                           [[1.0], [0.0], [-1.0]])
    fn = pp.casadi_function("my control-1")
    assert fn.name() == "my_control_1"
    for t in (0.1, 0.5, 0.77):
        assert float(fn(t)) == pytest.approx(float(pp(t)[0]), abs=1e-14)


def test_nan_path_constraint_values_fail_validation() -> None:
    # g = sqrt(x0 - 1) is NaN for x0 = 0 < 1: a NaN constraint value must count as violated
    # (infinitely), never as satisfied
    t, x, u, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("u"), ca.SX.sym("p")
    con = PathConstraint("root", ca.Function("g", [t, x, u, p], [ca.sqrt(x[0] - 1.0)]), lb=0.0)
    rep = validate(_traj(constraints=[con]))
    (check,) = rep.constraints
    assert not check.ok and check.violation == INF and not rep.ok


def test_zero_dimensional_array_tolerances_are_numbers() -> None:
    rep = validate(_traj(), rtol=np.array(1e-3), bound_tol=np.float64(1e-6))
    assert rep.ok and rep.rtol == 1e-3 and rep.bound_tol == 1e-6
