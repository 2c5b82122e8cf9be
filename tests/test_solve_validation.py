"""solve() validates what it returns (issue 18 #1): the report is attached, ``ok`` means
converged and validated, ``validate=False`` opts out, options reach ``validate``."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from models import Model
from ocp import MultiPhaseOCP
from ocp.errors import InvalidInputError
from ocp.problem import OCP, FreeTime
from ocp.solve import OCPSolver, solve
from ocp.transcription import Collocation, HermiteSimpson, MultipleShooting


def double_integrator(a_max: float = 2.0) -> Model:
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    return Model.from_expressions("di", x, u, ca.vertcat(x[1], u), state_names=["s", "v"],
                                  control_names=["a"], u_lb=[-a_max], u_ub=[a_max])


def min_time(N: int = 21, d: float = 1.0) -> OCP:
    """Rest to rest over d m with |a| <= 2: T* = 2 sqrt(d/2) (bang-bang)."""
    o = OCP(double_integrator(), N=N, T=FreeTime(1.0, 0.1, 10.0))
    o.terminal_cost(o.T)
    o.initial_state([0.0, 0.0])
    o.final_state([d, 0.0])
    return o


def test_solve_attaches_a_validation_report_and_ok() -> None:
    traj = solve(min_time(), MultipleShooting())
    assert traj.validation is not None
    assert traj.validation.ok and traj.ok
    # the attached report is the one validate() computes itself
    again = traj.validate()
    assert again.ok
    np.testing.assert_allclose(traj.validation.max_deviation, again.max_deviation,
                               rtol=1e-12, atol=1e-15)


def test_validate_false_opts_out_and_ok_is_then_false() -> None:
    traj = solve(min_time(), MultipleShooting(), validate=False)
    assert traj.validation is None and traj.converged and not traj.ok


def test_validation_options_reach_validate() -> None:
    # an impossible tolerance makes the same solution fail: the options were used
    strict = solve(min_time(), MultipleShooting(), validate={"rtol": 0.0, "atol": 0.0})
    assert strict.converged and not strict.ok
    assert strict.validation.rtol == 0.0 and strict.validation.atol == 0.0
    with pytest.raises(InvalidInputError):
        solve(min_time(), MultipleShooting(), validate="yes")


def test_polynomial_control_overshoot_is_reported_by_the_default_validation() -> None:
    # the quadratic control leaves |a| <= 2 between its points at the switch (issue 13:
    # by 0.127 to 0.24; measured here on a fine grid): solve() must not report ok
    traj = solve(min_time(20, 1.5), HermiteSimpson(control="polynomial"))
    grid = np.linspace(0.0, traj.final_time, 4001)
    overshoot = float(np.max(np.abs(traj.u_at(grid)))) - 2.0
    assert overshoot > 1e-3
    assert traj.converged and not traj.ok
    assert any("a <= 2" in line or "a >= -2" in line for line in traj.validation.failures())
    held = solve(min_time(20, 1.5), HermiteSimpson())        # the default: first-order hold
    assert np.max(np.abs(held.u_at(grid[grid <= held.final_time]))) <= 2.0 + 1e-7
    assert held.validation.worst_violation <= 1e-7


def test_ocpsolver_validates_each_solve_and_multiphase_phases() -> None:
    s = OCPSolver(min_time(20), Collocation(3))
    assert s.solve().ok and s.solve(warm_start=True).validation is not None
    first, second = min_time(10), min_time(10)
    first.final_state([np.nan, np.nan])
    second.initial_state([np.nan, np.nan])
    mp = MultiPhaseOCP([first, second])
    sol = solve(mp, MultipleShooting())
    assert all(ph.validation is not None for ph in sol.phases)
