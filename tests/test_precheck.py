"""Problems say what is wrong before the solve (issue 13 item 5): NaN / Inf in the bounds,
the parameters, the guess or the functions at the guess are named; an infeasible FATROP
solve is reported as infeasible."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from models import Model
from ocp.errors import InfeasibleError, NonFiniteError
from ocp.problem import OCP
from ocp.solve import solve


def model() -> Model:
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    k = ca.SX.sym("k")
    # the drag term sqrt(v) is NaN for v < 0: a dynamics that can be NaN at a guess
    f = ca.vertcat(x[1], k * u - 0.1 * ca.sqrt(x[1]))
    return Model.from_expressions("cart", x, u, f, p=k, p_nominal=[1.0], param_names=["gain"],
                                  state_names=["s", "v"], control_names=["F"])


def problem() -> OCP:
    o = OCP(model(), N=10, T=1.0)
    o.running_cost(o.u ** 2)
    o.initial_state([0.0, 0.0])
    o.final_state([1.0, 0.0])
    o.guess(x=[0.5, 0.5])
    return o


def test_nan_bound_is_named_not_blamed_on_x0() -> None:
    o = problem()
    o.set_bounds("F", np.nan, 5.0)
    with pytest.raises(NonFiniteError, match="control bound F lb is NaN") as err:
        solve(o)
    assert "x0" not in str(err.value)


def test_nan_model_parameter_is_named() -> None:
    o = problem()
    o.fix_parameter("gain", np.nan)
    with pytest.raises(NonFiniteError, match="model parameter gain"):
        solve(o)


def test_nan_dynamics_at_the_guess_names_the_state_and_node() -> None:
    o = problem()
    v = np.linspace(0.5, -0.5, 11)                   # v < 0 from node 6 on: sqrt(v) NaN
    o.guess(x=np.column_stack([np.zeros(11), v]))
    with pytest.raises(NonFiniteError, match=r"dynamics dv/dt is nan at node 6"):
        solve(o)


def test_nan_path_constraint_and_cost_at_the_guess_are_named() -> None:
    o = problem()
    o.path_constraint(ca.log(o.x[0] - 0.7), -10.0, 10.0, name="log_clearance")
    with pytest.raises(NonFiniteError, match="path constraint log_clearance is nan at node 0"):
        solve(o)
    o = problem()
    o.running_cost(1.0 / o.x[0])                      # s = 0.5 guess is fine: no error ...
    o.guess(x=np.column_stack([np.linspace(0.0, 1.0, 11), np.full(11, 0.5)]))
    with pytest.raises(NonFiniteError, match="running cost L is inf at node 0"):
        solve(o)                                      # ... but s = 0 at node 0 is not


def test_infeasible_fatrop_is_reported_as_infeasible() -> None:
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    m = Model.from_expressions("di", x, u, ca.vertcat(x[1], u), u_lb=[-2.0], u_ub=[2.0])
    o = OCP(m, N=20, T=1.0)        # |u| <= 2 reaches at most 0.5 m in 1 s: 10 m is not
    o.running_cost(o.u ** 2)
    o.initial_state([0.0, 0.0])
    o.final_state([10.0, 0.0])
    with pytest.raises(InfeasibleError, match="infeasible"):
        solve(o, solver="fatrop")
