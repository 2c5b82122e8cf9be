"""Index-1 DAE models (algebraic states z, residual g(x, z, u, p) = 0).

The pendulum in Cartesian coordinates, state (x, y, vx, vy), algebraic state the tension λ
(per unit mass and length): the constraint x² + y² = L² differentiated twice gives
x ẍ + y ÿ + vx² + vy² = 0, with ẍ = -λ x + F_x and ÿ = -λ y - g + F_y an equation linear in
λ (index 1; the position constraint itself holds only through consistent initial values, so
its drift is what separates the two models below). It is checked against the same pendulum
in the angle θ (x = L sin θ, y = -L cos θ), an ODE written independently, and Betts'
constrained-pendulum DAE optimal control problem against its published optimum.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from models.errors import InvalidInputError
from models.model import Model
from models.simulate import simulate
from ocp import OCP
from ocp.solve import solve
from ocp.transcription import Collocation, MultipleShooting, Trapezoidal

G = 9.81


def _cartesian() -> Model:
    """Unit mass on a unit rod, pushed by a tangential force u (u (-y, x) per unit mass)."""
    s, u, lam = ca.SX.sym("s", 4), ca.SX.sym("u"), ca.SX.sym("lam")
    x, y, vx, vy = ca.vertsplit(s)
    ax, ay = -lam * x - u * y, -lam * y - G + u * x
    return Model.from_expressions("cartesian pendulum", s, u, ca.vertcat(vx, vy, ax, ay),
                                  z=lam, alg=x * ax + y * ay + vx**2 + vy**2,
                                  state_names=["x", "y", "vx", "vy"],
                                  algebraic_names=["tension"])


def _angle() -> Model:
    """The same pendulum in θ (from the downward vertical): θ̈ = -g sin θ + u."""
    s, u = ca.SX.sym("s", 2), ca.SX.sym("u")
    return Model.from_expressions("angle pendulum", s, u,
                                  ca.vertcat(s[1], -G * ca.sin(s[0]) + u))


def test_dae_model_sizes_and_algebraic_states():
    model = _cartesian()
    assert (model.nx, model.nz, model.nu) == (4, 1, 1)
    assert model.algebraic_names == ("tension",)
    # at rest at the bottom the rod carries g; at the side moving at speed 1, v² / L
    np.testing.assert_allclose(model.algebraic([0, -1, 0, 0], [0]), [G], rtol=1e-12)
    np.testing.assert_allclose(model.algebraic([1, 0, 0, 1], [0]), [1.0], rtol=1e-12)
    assert _angle().nz == 0
    assert model.with_parameters([]).algebraic([1, 0, 0, 1], [0])[0] == pytest.approx(1.0)


def test_simulation_with_idas_matches_the_angle_model():
    """IDAS on the DAE against CVODES on the ODE in θ, same control sequence."""
    t = np.linspace(0.0, 3.0, 31)
    controls = np.sin(t[:-1])[:, None]
    cart = simulate(_cartesian(), [1.0, 0.0, 0.0, 0.0], t, controls)
    ang = simulate(_angle(), [np.pi / 2, 0.0], t, controls)
    theta, omega = ang.x[:, 0], ang.x[:, 1]
    # both integrate to 1e-10; the index-reduced DAE's drift off x² + y² = 1 stays below 1e-7
    np.testing.assert_allclose(cart.x[:, 0], np.sin(theta), atol=1e-7)
    np.testing.assert_allclose(cart.x[:, 1], -np.cos(theta), atol=1e-7)
    np.testing.assert_allclose(cart.x[:, 2], np.cos(theta) * omega, atol=1e-7)
    # the tension of a unit pendulum: λ = θ̇² + g cos θ (radial balance), z at the grid
    np.testing.assert_allclose(cart.z[:, 0], omega**2 + G * np.cos(theta), atol=1e-6)
    exact = np.array([np.sin(theta[10]), -np.cos(theta[10])])
    assert _end_error(_cartesian(), "idas", 1, controls, exact) < 1e-8     # tolerance 1e-10
    for method, order in (("radau2", 3), ("gauss2", 4), ("radau3", 5)):
        # the model's implicit steps with z at the stages, at h = 0.1 and 0.05: the error
        # falls as 2^order (Radau IIA 2s - 1, Gauss-Legendre 2s) on the DAE too
        coarse = _end_error(_cartesian(), method, 1, controls, exact)
        fine = _end_error(_cartesian(), method, 2, controls, exact)
        assert np.log2(coarse / fine) == pytest.approx(order, abs=0.4)


def _end_error(model: Model, method: str, substeps: int, controls: np.ndarray,
               exact: np.ndarray) -> float:
    """Position error after 10 steps of 0.1 s of ``model.discretize``."""
    step = model.discretize(0.1, method, substeps)
    xk = np.array([1.0, 0.0, 0.0, 0.0])
    for k in range(10):
        xk = np.array(step(xk, controls[k], []).full()).ravel()
    return float(np.max(np.abs(xk[:2] - exact)))


def _swing(model: Model, N: int) -> OCP:
    """Swing from hanging to horizontal at rest in 2 s with the least ∫u² dt."""
    problem = OCP(model, N, 2.0)
    problem.running_cost(problem.u**2)
    if model.nz:
        problem.initial_state([0.0, -1.0, 0.0, 0.0])
        problem.final_state([1.0, 0.0, 0.0, 0.0])
    else:
        problem.initial_state([0.0, 0.0])
        problem.final_state([np.pi / 2, 0.0])
    return problem


@pytest.mark.parametrize("transcription", [Collocation(3, "radau"),
                                           MultipleShooting("radau3")],
                         ids=["collocation", "shooting"])
def test_dae_ocp_has_the_optimum_of_the_angle_ocp(transcription):
    """The same swing-up in the two models, same transcription and grid: the same optimum
    (the only difference is the DAE's drift off the circle, 1e-6 relative at N = 40)."""
    dae = solve(_swing(_cartesian(), 40), transcription, refine=False)
    ode = solve(_swing(_angle(), 40), transcription, refine=False)
    assert dae.converged and ode.converged and dae.ok
    assert dae.cost == pytest.approx(ode.cost, rel=1e-6)
    theta = ode.x[:, 0]
    np.testing.assert_allclose(dae.x[:, 0], np.sin(theta), atol=1e-4)
    # λ = θ̇² + g cos θ, at the drift of the states (1e-4) times |∂λ/∂x| ~ 20
    np.testing.assert_allclose(dae.z[:, 0], ode.x[:, 1]**2 + G * np.cos(theta), atol=3e-3)


# Betts (2010), Practical Methods for Optimal Control and Estimation Using Nonlinear
# Programming, 2nd ed., SIAM: test problem 10.103 (constrained pendulum, index-1 form,
# as restated in opty's DAE example): ẍ = -2λx + u y, ÿ = -g - 2λy - u x,
# 0 = vx² + vy² - 2λ - g y, λ in [-1, 15]; x(0) = 1, y = vx = vy = 0 at t = 0,
# x(3) = vx(3) = 0; minimise ∫_0^3 u² dt. Published optimum:
BETTS_OPTIMUM = 12.8738850


def _betts(N: int) -> OCP:
    s, u, lam = ca.SX.sym("s", 4), ca.SX.sym("u"), ca.SX.sym("lam")
    ode = ca.vertcat(s[2], s[3], -2 * lam * s[0] + u * s[1], -G - 2 * lam * s[1] - u * s[0])
    model = Model.from_expressions("betts pendulum", s, u, ode, z=lam,
                                   alg=s[2]**2 + s[3]**2 - 2 * lam - G * s[1], z_lb=-1,
                                   z_ub=15)
    problem = OCP(model, N, 3.0)
    problem.running_cost(problem.u**2)
    problem.initial_state([1.0, 0.0, 0.0, 0.0])
    problem.subject_to(problem.final("x0") == 0)
    problem.subject_to(problem.final("x2") == 0)
    t = np.linspace(0.0, 3.0, N + 1)   # guess: a quarter swing down, at constant rate
    theta, rate = np.pi / 2 * (1 - t / 3), -np.pi / 6
    problem.guess(x=np.column_stack([np.sin(theta), -np.cos(theta), np.cos(theta) * rate,
                                     np.sin(theta) * rate]))
    return problem


def test_betts_pendulum_dae_by_collocation_reaches_the_published_optimum():
    traj = solve(_betts(120), Collocation(3, "radau"), refine=False)
    assert traj.converged and traj.ok
    assert traj.validation.simulator == "IDAS"  # a DAE is re-simulated by IDAS, not CVODES
    # Radau collocation of degree 3, u piecewise linear: 4e-7 relative at N = 120
    assert traj.cost == pytest.approx(BETTS_OPTIMUM, rel=2e-6)
    assert np.all(traj.z >= -1 - 1e-6) and np.all(traj.z <= 15 + 1e-6)


def test_betts_pendulum_dae_by_shooting_converges_to_the_published_optimum():
    """Shooting holds u constant per interval: the cost converges as h², so the Richardson
    extrapolation of N = 60 and 120 is compared with the optimum."""
    coarse = solve(_betts(60), MultipleShooting("radau3"), refine=False)
    fine = solve(_betts(120), MultipleShooting("radau3"), refine=False)
    assert coarse.converged and fine.converged and fine.ok
    extrapolated = (4 * fine.cost - coarse.cost) / 3
    assert abs(fine.cost - BETTS_OPTIMUM) > 1e-4 * BETTS_OPTIMUM   # the ZOH error is visible
    assert extrapolated == pytest.approx(BETTS_OPTIMUM, rel=1e-5)   # and is O(h²)


def test_shooting_and_zoh_collocation_are_the_same_radau_method():
    """Radau IIA (3 stages) as a shooting integrator and Radau collocation of degree 3 with
    u held per interval are one method written twice: the same discrete optimum."""
    shooting = solve(_betts(30), MultipleShooting("radau3"), refine=False)
    collocation = solve(_betts(30), Collocation(3, "radau", control="zoh"), refine=False)
    assert shooting.cost == pytest.approx(collocation.cost, rel=1e-9)   # IPOPT tolerance
    np.testing.assert_allclose(shooting.x, collocation.x, atol=1e-7)


def test_dae_models_refuse_what_cannot_carry_algebraic_states():
    model = _cartesian()
    with pytest.raises(InvalidInputError, match="implicit integrator"):
        solve(_swing(model, 10), MultipleShooting("rk4"))
    with pytest.raises(InvalidInputError, match="DAE"):
        solve(_swing(model, 10), Trapezoidal())
    s, u, z = ca.SX.sym("s"), ca.SX.sym("u"), ca.SX.sym("z")
    with pytest.raises(InvalidInputError, match="both z"):
        Model.from_expressions("half", s, u, s, z=z)
    with pytest.raises(InvalidInputError, match="z_lb"):
        Model.from_expressions("crossed", s, u, s + z, z=z, alg=z - s, z_lb=1, z_ub=0)
