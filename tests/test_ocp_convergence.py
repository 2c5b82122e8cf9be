"""Observed order of convergence of every transcription on a smooth problem with an analytic
solution, and agreement of the transcriptions with each other."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from models import Model
from ocp.problem import OCP
from ocp.solve import solve
from ocp.transcription import Collocation, HermiteSimpson, MultipleShooting, Trapezoidal

T = 1.0


def lq_model() -> Model:
    x = ca.SX.sym("x")
    u = ca.SX.sym("u")
    return Model.from_expressions("integrator", x, u, u, state_names=["x"],
                                  control_names=["u"])


def lq_problem(N: int) -> OCP:
    """min ½∫(x² + u²), ẋ = u, x(0) = 1, x(T) free: x*(t) = cosh(T - t)/cosh(T),
    J* = tanh(T)/2 (the Riccati solution of the scalar LQ problem)."""
    o = OCP(lq_model(), N=N, T=T)
    o.running_cost(0.5 * (o.x**2 + o.u**2))
    o.initial_state([1.0])
    return o


def x_exact(t: np.ndarray) -> np.ndarray:
    return np.cosh(T - t) / np.cosh(T)


# expected order of the state error at the nodes
ORDERS = [
    pytest.param(MultipleShooting(), 2, id="shooting_zoh"),
    pytest.param(Trapezoidal(), 2, id="trapezoidal"),
    pytest.param(HermiteSimpson(control="polynomial"), 4, id="hermite_simpson_poly"),
    pytest.param(Collocation(1, "legendre"), 2, id="legendre1"),
    pytest.param(Collocation(2, "legendre", control="collocated"), 4, id="legendre2_poly"),
    pytest.param(Collocation(2, "radau", control="collocated"), 3, id="radau2_poly"),
    pytest.param(Collocation(3, "radau", control="collocated"), 5, id="radau3_poly"),
    # the default first-order-hold controls: the control error is O(h^2) and enters the
    # states and the cost at second order of it, so the schemes stay fourth order on this
    # smooth problem, and Radau 3 (fifth order with polynomial controls) drops to four
    pytest.param(HermiteSimpson(), 4, id="hermite_simpson"),
    pytest.param(Collocation(2, "legendre"), 4, id="legendre2"),
    pytest.param(Collocation(2, "radau"), 3, id="radau2"),
    pytest.param(Collocation(3, "radau"), 4, id="radau3"),
    pytest.param(Collocation(3, "radau", control="zoh"), 2, id="radau3_zoh"),
]


@pytest.mark.parametrize("tr,order", ORDERS)
def test_observed_order_of_convergence(tr: object, order: int) -> None:
    errors, cost_errors = [], []
    grids = (4, 8, 16)
    for N in grids:
        traj = solve(lq_problem(N), tr, tol=1e-12, refine=False)   # the grid under test
        errors.append(np.max(np.abs(traj.x[:, 0] - x_exact(traj.t))))
        cost_errors.append(abs(traj.cost - 0.5 * np.tanh(T)))
    errors_a = np.array(errors)
    observed = np.log2(errors_a[:-1] / errors_a[1:])
    assert observed[-1] == pytest.approx(order, abs=0.15), observed
    cost_order = np.log2(cost_errors[-2] / cost_errors[-1])
    assert cost_order >= order - 0.15
    report = traj.validate(rtol=10 * errors_a[-1] + 1e-6)
    assert report.ok, report.summary()


def test_interpolation_matches_the_analytic_solution_between_nodes() -> None:
    """x_interp is the transcription's own polynomial: between the nodes its error has the
    order of the polynomial (cubic Hermite for Hermite-Simpson, degree 3 for Legendre 3)."""
    t_fine = np.linspace(0.0, T, 401)
    # (transcription, state error bound, control error bound); Hermite-Simpson's midpoint
    # control is known to be less accurate than its states
    for tr, tol, utol in ((HermiteSimpson("polynomial"), 2e-6, 1e-3),
                          (Collocation(3, "legendre", control="collocated"), 2e-8, 5e-6),
                          (Trapezoidal(), 2e-3, 5e-2)):
        traj = solve(lq_problem(16), tr, tol=1e-12, refine=False)
        assert traj.validate(rtol=5e-3).ok
        err = np.max(np.abs(traj.x_at(t_fine)[:, 0] - x_exact(t_fine)))
        assert err < tol, (tr, err)
        # and the control is the derivative of the state: u* = ẋ* = -sinh(T - t)/cosh(T)
        u_err = np.max(np.abs(traj.u_at(t_fine[:-1])[:, 0]
                              + np.sinh(T - t_fine[:-1]) / np.cosh(T)))
        assert u_err < utol, (tr, u_err)


@pytest.mark.parametrize("solver", ["ipopt", "fatrop"])
def test_transcriptions_agree_on_a_nonlinear_problem(solver: str) -> None:
    """Pendulum swing to rest: high-order transcriptions agree to 1e-6, low-order ones to
    their discretisation error."""
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    pend = Model.from_expressions("pendulum", x, u, ca.vertcat(x[1], -9.81 * ca.sin(x[0]) + u),
                                  state_names=["q", "dq"], control_names=["tau"],
                                  u_lb=[-6.0], u_ub=[6.0])
    results = {}
    for name, tr in [("hs", HermiteSimpson("polynomial")),
                     ("leg3", Collocation(3, "legendre", control="collocated")),
                     ("rad3", Collocation(3, "radau", control="collocated")),
                     ("trap", Trapezoidal()),
                     ("ms4", MultipleShooting(substeps=4))]:
        o = OCP(pend, N=40, T=2.0)
        o.running_cost(o.u**2)
        o.initial_state([0.0, 0.0])
        o.final_state([np.pi / 2, 0.0])
        traj = solve(o, tr, solver)
        assert traj.validate(rtol=5e-3).ok
        results[name] = traj
    ref = results["leg3"]
    t_check = np.linspace(0.0, 2.0, 41)
    for name in ("hs", "rad3"):
        assert results[name].cost == pytest.approx(ref.cost, rel=1e-5)
        np.testing.assert_allclose(results[name].x_at(t_check), ref.x_at(t_check), atol=1e-5)
    for name in ("trap", "ms4"):
        assert results[name].cost == pytest.approx(ref.cost, rel=1e-2)
        np.testing.assert_allclose(results[name].x_at(t_check), ref.x_at(t_check), atol=3e-2)
