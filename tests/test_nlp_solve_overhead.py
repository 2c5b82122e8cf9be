"""Per-solve work of ``OCPSolver.solve`` that does not depend on the solve: the pre-solve check
of the OCP's own guess (``ocp.precheck``) runs once per distinct parameter values and is
remembered, and every solve still refuses what is not finite."""

from __future__ import annotations

import importlib

import casadi as ca
import numpy as np
import pytest

from models import Model
from ocp.errors import NonFiniteError
from ocp.problem import OCP
from ocp.solve import OCPSolver

solve_module = importlib.import_module("ocp.solve")   # the module (ocp.solve is the function)


def problem() -> OCP:
    """A double integrator with a gain parameter k and a problem parameter w on the cost."""
    x, u, k = ca.SX.sym("x", 2), ca.SX.sym("u"), ca.SX.sym("k")
    m = Model.from_expressions("di", x, u, ca.vertcat(x[1], k * u), p=k, p_nominal=[1.0],
                               param_names=["gain"], state_names=["s", "v"],
                               control_names=["F"])
    o = OCP(m, N=10, T=1.0)
    w = o.parameter("w", value=1.0)
    o.running_cost(w * o.u ** 2)
    o.initial_state([0.0, 0.0])
    o.final_state([1.0, 0.0])
    return o


def counted(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    calls: list[int] = []
    real = solve_module.precheck

    def spy(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(solve_module, "precheck", spy)
    return calls


def test_the_check_of_the_own_guess_runs_once_per_parameter_values(monkeypatch):
    calls = counted(monkeypatch)
    s = OCPSolver(problem())
    first = s.solve(validate=False)
    again = s.solve(validate=False)
    assert len(calls) == 1
    # the same solve twice from the same start: the same numbers
    np.testing.assert_array_equal(first.x, again.x)
    s.solve(params={"w": 2.0}, validate=False)          # new values: checked
    s.solve(params={"w": 2.0}, validate=False)          # remembered
    s.solve(p=[2.0], validate=False)
    assert len(calls) == 3
    s.solve(guess=first, validate=False)                # a given guess: always checked
    s.solve(guess=first, validate=False)
    assert len(calls) == 5
    # the exact discrete optimum of min Σ h u_k² with s: 0 -> 1, v: 0 -> 0 in 1 s, u held on
    # N = 10 intervals (RK4 integrates the double integrator exactly): the minimum-norm
    # solution u_k = (6 - 12 t_k+½) N² / (N² - 1); to IPOPT's tolerance (1e-8)
    t_mid = 0.5 * (first.t[:-1] + first.t[1:])
    np.testing.assert_allclose(first.u[:10, 0], (6 - 12 * t_mid) * 100 / 99, atol=1e-6)


def test_every_solve_still_refuses_what_is_not_finite(monkeypatch):
    calls = counted(monkeypatch)
    s = OCPSolver(problem())
    s.solve(validate=False)
    with pytest.raises(NonFiniteError, match="'w'"):
        s.solve(params={"w": np.nan}, validate=False)
    with pytest.raises(NonFiniteError, match="gain"):
        s.solve(p=[np.inf], validate=False)
    with pytest.raises(NonFiniteError, match="'w'"):                 # a failure is not kept
        s.solve(params={"w": np.nan}, validate=False)
    assert len(calls) == 4


def test_the_initial_point_is_evaluated_once_per_guess_and_parameters():
    """``NLPSolver`` evaluates f and g at a guess once; a new guess or new parameters are
    evaluated (and a NaN there refused) again."""
    from solvers.errors import SolverError
    from solvers.nlp import NLPSolver

    x, p = ca.MX.sym("x", 2), ca.MX.sym("p")
    s = NLPSolver({"x": x, "p": p, "f": ca.sumsqr(x - p), "g": ca.sqrt(x[0])}, lbg=0.0, ubg=2.0)
    calls: list[int] = []
    real = s._fg

    def counting(*args):
        calls.append(1)
        return real(*args)

    s._fg = counting
    a = s.solve([1.0, 1.0], p=0.5)
    b = s.solve([1.0, 1.0], p=0.5)
    assert len(calls) == 1
    # min (x - p)² with 0 <= sqrt(x0) <= 2 at p = 0.5: x = (0.5, 0.5), IPOPT's tol 1e-8
    np.testing.assert_allclose(a.x, [0.5, 0.5], atol=1e-7)
    np.testing.assert_array_equal(a.x, b.x)
    s.solve([1.0, 1.0], p=0.7)
    assert len(calls) == 2
    with pytest.raises(SolverError, match="not finite at the initial guess"):
        s.solve([-1.0, 1.0], p=0.7)                   # sqrt(-1): NaN
    with pytest.raises(SolverError, match="not finite at the initial guess"):
        s.solve([-1.0, 1.0], p=0.7)                   # a failure is not remembered
    assert len(calls) == 4
