"""solvers.nlp guards: default iteration and wall-time caps, and NaN/inf found before solving
and named by entry (issue 13). Reference problems: the stage-ordered LQ problem of test_nlp and
Rosenbrock's function (minimum 0 at (1, 1))."""

from __future__ import annotations

import time

import casadi as ca
import numpy as np
import pytest
from test_nlp import lq_stage_nlp

from solvers.errors import ConflictingBoundsError, InvalidInputError, NonFiniteError, SolverError
from solvers.nlp import DEFAULT_MAX_ITER, DEFAULT_MAX_WALL_TIME, NLPSolver


def rosenbrock() -> dict:
    x = ca.SX.sym("x", 2)
    return {"x": x, "f": (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2}


@pytest.mark.parametrize("solver", ["ipopt", "fatrop", "sqpmethod"])
def test_every_solver_has_an_iteration_cap_by_default(solver):
    nlp, lbg, ubg, _, _ = lq_stage_nlp(4)
    s = NLPSolver(nlp, solver, lbg=lbg, ubg=ubg)
    plugin = {"ipopt": s.options.get("ipopt", {}), "fatrop": s.options.get("fatrop", {}),
              "sqpmethod": s.options}[solver]
    assert plugin["max_iter"] == DEFAULT_MAX_ITER[solver]
    if solver == "ipopt":
        assert plugin["max_wall_time"] == DEFAULT_MAX_WALL_TIME


def test_iteration_cap_stops_ipopt_and_reports_its_status():
    # Rosenbrock from (-1.2, 1) needs ~20 IPOPT iterations; a cap of 3 must stop it there
    s = NLPSolver(rosenbrock(), max_iter=3)
    with pytest.raises(SolverError) as info:
        s.solve([-1.2, 1.0])
    assert info.value.status == "Maximum_Iterations_Exceeded"
    assert info.value.stats["iter_count"] == 3
    full = NLPSolver(rosenbrock()).solve([-1.2, 1.0])
    np.testing.assert_allclose(full.x, [1.0, 1.0], atol=1e-6)   # IPOPT tol 1e-8 on the KKT


def test_wall_time_cap_is_ipopts():
    s = NLPSolver(rosenbrock(), max_wall_time=1e-9)
    with pytest.raises(SolverError) as info:
        s.solve([-1.2, 1.0])
    assert "WallTime" in info.value.status
    with pytest.raises(InvalidInputError):
        NLPSolver(rosenbrock(), max_wall_time=-1.0)
    with pytest.raises(InvalidInputError):
        NLPSolver(rosenbrock(), max_iter=0)


def _nan_dynamics_lq(n: int = 10) -> tuple[dict, np.ndarray, np.ndarray]:
    """The LQ problem whose first dynamics row gains sqrt(x0[0] - 5): NaN at the zero guess."""
    nlp, lbg, ubg, _, _ = lq_stage_nlp(n)
    w, g = nlp["x"], nlp["g"]
    return {"x": w, "f": nlp["f"], "g": ca.vertcat(g[0] + ca.sqrt(w[0] - 5.0), g[1:])}, lbg, ubg


def test_fatrop_on_nan_dynamics_raises_quickly_naming_the_row():
    # without the check FATROP loops on the NaN for ever (max_iter does not stop it)
    nlp, lbg, ubg = _nan_dynamics_lq()
    s = NLPSolver(nlp, "fatrop", lbg=lbg, ubg=ubg)
    start = time.perf_counter()
    with pytest.raises(SolverError) as info:
        s.solve()
    assert time.perf_counter() - start < 5.0       # generous: the check takes ~1 ms
    assert info.value.status == "nonfinite_initial_point"
    assert "g[0]" in str(info.value)


def test_nan_objective_and_guess_entries_are_named():
    x = ca.SX.sym("x", 3)
    s = NLPSolver({"x": x, "f": ca.log(x[1]) + ca.sumsqr(x), "g": ca.vertcat(x[0], 1 / x[2])})
    with pytest.raises(SolverError) as info:
        s.solve([1.0, -1.0, 0.0])
    msg = str(info.value)
    assert "objective" in msg and "g[1]" in msg and "g[0]" not in msg
    with pytest.raises(NonFiniteError, match=r"\[2\]"):
        s.solve([1.0, 1.0, np.inf])
    with pytest.raises(NonFiniteError, match=r"\[1\]"):
        s.solve([1.0, 1.0, 1.0], lbx=[0.0, np.nan, 0.0])


def test_impossible_infinite_bounds_are_named():
    s = NLPSolver(rosenbrock())
    with pytest.raises(ConflictingBoundsError, match=r"lbx\[1\]"):
        s.solve([0.0, 0.0], lbx=[-1.0, np.inf])
    with pytest.raises(ConflictingBoundsError, match=r"ubx\[0\]"):
        s.solve([0.0, 0.0], ubx=[-np.inf, 1.0])
