"""The exact-Hessian SQP on the Riccati QP (``OCPSolver(..., solver="riccati-sqp")``,
``ocp.sqp_riccati``) against outside numbers: P1's published optimum (benchmarks/PROBLEMS.md)
and IPOPT on the same transcription."""

from __future__ import annotations

import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ocp.constraints import FreeTime
from ocp.errors import InvalidInputError, SolverError, UnknownNameError
from ocp.problem import OCP
from ocp.solve import OCPSolver
from ocp.transcription import Collocation, MultipleShooting

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.common import cartpole as cp  # noqa: E402

RK4 = MultipleShooting("rk4", substeps=1)
# IPOPT (tol 1e-8) relaxes bounds by bound_relax_factor 1e-8 and stops 1e-8 (scaled) from
# the KKT point: measured 1.5e-8 (P1) and 1.8e-6 (the bounded problem, u at its bound + 5e-8)
# apart from the SQP's exact KKT point in states and controls
TRAJ_TOL = 1e-5
COST_RTOL = 1e-6       # the published J* has 8 digits; IPOPT's relaxation moves J by 2e-7


def p1(guess: bool = True) -> OCP:
    """P1 of benchmarks/PROBLEMS.md (cart-pole swing-up, N = 100, RK4 multiple shooting)."""
    prob = OCP(cp.model(), N=cp.P1_N, T=cp.P1_T, name="cartpole_p1")
    prob.running_cost(prob.u[0] ** 2)
    prob.initial_state(cp.P1_X0)
    prob.final_state(cp.P1_XF)
    if guess:
        xg, ug = cp.p1_guess()
        prob.guess(x=xg, u=ug)
    return prob


def bounded_move() -> OCP:
    """The cart moved 1 m in 1.5 s and stopped with the pendulum hanging: the force bound
    |F| <= 5.2 N and the nonlinear swing limit sin²θ <= 0.12 are active (unconstrained:
    5.44 N and 0.133), the final state is a terminal constraint."""
    prob = OCP(cp.model(), N=40, T=1.5, name="cartpole_move")
    prob.running_cost(prob.u[0] ** 2)
    prob.control_bounds([-5.2], [5.2])
    prob.path_constraint(ca.sin(prob.x[1]) ** 2, -np.inf, 0.12, name="swing")
    prob.initial_state([0.0, 0.0, 0.0, 0.0])
    prob.final_state([1.0, 0.0, 0.0, 0.0])
    return prob


def flat(traj: object) -> np.ndarray:
    return np.concatenate([np.asarray(traj.x).ravel(), np.asarray(traj.u).ravel()])


def both(make: object) -> tuple[object, object]:
    sqp = OCPSolver(make(), RK4, solver="riccati-sqp").solve()
    ipopt = OCPSolver(make(), RK4, solver="ipopt", tol=1e-8).solve()
    return sqp, ipopt


def test_p1_reaches_the_published_optimum_and_ipopts_trajectory() -> None:
    sqp, ipopt = both(p1)
    assert sqp.stats["status"] == "converged" and sqp.converged and sqp.ok
    assert sqp.cost == pytest.approx(cp.P1_J_REF, rel=COST_RTOL)
    assert np.abs(flat(sqp) - flat(ipopt)).max() < TRAJ_TOL
    raw = sqp.stats["raw"]
    assert max(raw["kkt_stationarity"], raw["kkt_primal"], raw["kkt_complementarity"]) <= 1e-8
    # independent numpy RK4: the dynamics and boundary values hold at the answer
    check = cp.p1_check(sqp.x, sqp.u)
    assert check["max_defect"] < 1e-8 and check["max_bound_viol"] < 1e-8


def test_p1_from_the_default_guess() -> None:
    sqp = OCPSolver(p1(guess=False), RK4, solver="riccati-sqp").solve()
    assert sqp.stats["status"] == "converged"
    assert sqp.cost == pytest.approx(cp.P1_J_REF, rel=COST_RTOL)


def test_active_bounds_and_terminal_constraint_match_ipopt() -> None:
    sqp, ipopt = both(bounded_move)
    # the validation's fine grid sees sin²θ up to 0.1207 between the nodes, for both
    assert sqp.stats["status"] == "converged" and sqp.ok == ipopt.ok
    assert sqp.cost == pytest.approx(ipopt.cost, rel=COST_RTOL)
    assert np.abs(flat(sqp) - flat(ipopt)).max() < TRAJ_TOL
    u, x = np.asarray(sqp.u).ravel(), np.asarray(sqp.x)
    assert np.abs(u).max() == pytest.approx(5.2, abs=1e-8)          # active, not exceeded
    assert (np.sin(x[:, 1]) ** 2).max() == pytest.approx(0.12, abs=1e-8)
    assert np.abs(x[-1] - [1.0, 0.0, 0.0, 0.0]).max() < 1e-8


def test_max_iter_is_not_converged() -> None:
    s = OCPSolver(p1(), RK4, solver="riccati-sqp", max_iter=3)
    traj = s.solve(best_iterate=True, validate=False)
    assert traj.stats["status"] == "max_iter" and not traj.converged
    assert traj.stats["iterations"] == 3
    with pytest.raises(SolverError) as info:
        s.solve(validate=False)
    assert info.value.status == "max_iter"


def test_refuses_what_it_does_not_solve() -> None:
    with pytest.raises(InvalidInputError, match="riccati-sqp.*Collocation"):
        OCPSolver(p1(), Collocation(3), solver="riccati-sqp")
    free = OCP(cp.model(), N=20, T=FreeTime(2.0, 1.0, 4.0), name="free")
    free.running_cost(free.u[0] ** 2)
    free.initial_state(cp.P1_X0)
    with pytest.raises(InvalidInputError, match="riccati-sqp.*free final time"):
        OCPSolver(free, RK4, solver="riccati-sqp")
    prob = p1()
    prob.initial_state([0.0, np.nan, 0.0, 0.0])
    with pytest.raises(InvalidInputError, match="initial state has free entries"):
        OCPSolver(prob, RK4, solver="riccati-sqp")
    with pytest.raises(UnknownNameError, match="expected some of"):
        OCPSolver(p1(), RK4, solver="riccati-sqp", linear_solver="ma27")


def test_without_a_compiler_the_casadi_riccati_path_reaches_the_same_optimum(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """No C compiler: the Riccati QP runs in its CasADi implementation; the SQP's answer is
    P1's published optimum and the compiled path's trajectory (both stop at KKT 1e-8)."""
    compiled = OCPSolver(p1(), RK4, solver="riccati-sqp").solve()
    import solvers.riccati as riccati
    monkeypatch.setattr(riccati, "c_available", lambda: False)
    solver = OCPSolver(p1(), RK4, solver="riccati-sqp")
    assert solver.nlp.engine.conic.structured.implementation == "casadi"
    fallback = solver.solve()
    assert fallback.stats["status"] == "converged" and fallback.ok and compiled.ok
    assert fallback.cost == pytest.approx(cp.P1_J_REF, rel=COST_RTOL)
    assert np.abs(flat(fallback) - flat(compiled)).max() < TRAJ_TOL


def test_multipliers_are_not_made_up() -> None:
    """The NLP multipliers are not mapped back from the QP: empty, not zeros."""
    res, _ = OCPSolver(p1(), RK4, solver="riccati-sqp").solve_nlp()
    assert res.converged and res.lam_x.shape == (0,) and res.lam_g.shape == (0,)
