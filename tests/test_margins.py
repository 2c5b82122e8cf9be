"""margin= on bounds and path constraints: tightened in the NLP, validated against the true
constraint (issue 13 item 2). Violations are measured independently: scipy re-simulates the
returned controls and the constraint is evaluated on that simulation."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from models import Model
from ocp.errors import InvalidInputError
from ocp.problem import OCP
from ocp.solve import solve
from ocp.transcription import MultipleShooting


def van_der_pol() -> Model:
    """CasADi's direct-collocation example: ẋ1 = (1 - x2²) x1 - x2 + u, ẋ2 = x1."""
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    f = ca.vertcat((1 - x[1] ** 2) * x[0] - x[1] + u, x[0])
    return Model.from_expressions("vdp", x, u, f, state_names=["x1", "x2"],
                                  control_names=["u"], u_lb=[-1.0], u_ub=[1.0])


def vdp_problem(margin: float) -> OCP:
    o = OCP(van_der_pol(), N=20, T=10.0)
    o.running_cost(o.x[0] ** 2 + o.x[1] ** 2 + o.u ** 2)
    o.initial_state([0.0, 1.0])
    o.set_bounds("x1", -0.25, np.inf, margin=margin)
    return o


def simulated(traj: object, model: Model, n: int = 4001) -> tuple[np.ndarray, np.ndarray]:
    """scipy (RK45, rtol 1e-10) under the trajectory's control u(t): (t, x) on n points."""
    f = model.f

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        u = traj.u_at(np.array([min(t, traj.t[-1])]))[0]
        return np.array(f(x, u, model.p_nominal)).reshape(-1)

    grid = np.linspace(traj.t[0], traj.t[-1], n)
    sol = solve_ivp(rhs, (grid[0], grid[-1]), traj.x[0], t_eval=grid, rtol=1e-10,
                    atol=1e-12, max_step=float(np.min(np.diff(traj.t))) / 4)
    return grid, sol.y.T


def test_van_der_pol_state_bound_margin_keeps_the_true_bound_between_nodes() -> None:
    model = van_der_pol()
    rk4 = MultipleShooting(substeps=4)     # the default's single RK4 step is too coarse here
    plain = solve(vdp_problem(0.0), rk4, refine=False)       # the grid under test
    _, xs = simulated(plain, model)
    # without a margin the bound holds at the nodes only (issue 13: 1.7e-3 below)
    assert np.min(plain.x[:, 0]) >= -0.25 - 1e-8
    assert np.min(xs[:, 0]) < -0.25 - 1e-4
    assert not plain.ok and any("x1 >= -0.25" in s for s in plain.validation.failures())
    margin = 0.01          # a few times the between-node violation
    safe = solve(vdp_problem(margin), rk4, refine=False)
    assert safe.ok, safe.validation.summary()
    assert np.min(safe.x[:, 0]) >= -0.25 + margin - 1e-8          # tightened at the nodes
    _, xs = simulated(safe, model)
    assert np.min(xs[:, 0]) >= -0.25                              # the true bound holds
    assert safe.bounds()["x_lb"][0] == -0.25                      # and is what is checked
    assert safe.cost >= plain.cost - 1e-9                         # a tighter problem


def obstacle_problem(margin: float) -> OCP:
    """A point mass (double integrator in the plane) from rest at (0, 0) to rest at (1, 1)
    in 2 s with min ∫|a|², around a disc of radius 0.3 at (0.5, 0.45)."""
    x = ca.SX.sym("x", 4)
    u = ca.SX.sym("u", 2)
    m = Model.from_expressions("point", x, u, ca.vertcat(x[2], x[3], u[0], u[1]),
                               state_names=["px", "py", "vx", "vy"], control_names=["ax", "ay"])
    o = OCP(m, N=15, T=2.0)
    o.running_cost(ca.sumsqr(o.u))
    o.initial_state([0.0, 0.0, 0.0, 0.0])
    o.final_state([1.0, 1.0, 0.0, 0.0])
    d2 = (o.x[0] - 0.5) ** 2 + (o.x[1] - 0.45) ** 2
    o.path_constraint(d2, 0.3 ** 2, np.inf, name="clearance", margin=margin)
    s = np.linspace(0.0, 2.0, 16)          # around the disc: along y = 0, then up x = 1
    o.guess(x=np.column_stack([np.minimum(s, 1.0), np.maximum(s - 1.0, 0.0), 0 * s, 0 * s]))
    return o


def test_obstacle_margin_validates_the_true_clearance() -> None:
    plain = solve(obstacle_problem(0.0), refine=False)
    model = plain.model
    _, xs = simulated(plain, model)
    d2 = (xs[:, 0] - 0.5) ** 2 + (xs[:, 1] - 0.45) ** 2
    assert np.min(d2) < 0.09 - 1e-6                  # cuts the corner between nodes
    assert not plain.ok
    safe = solve(obstacle_problem(0.01), refine=False)
    assert safe.ok, safe.validation.summary()
    _, xs = simulated(safe, model)
    d2 = (xs[:, 0] - 0.5) ** 2 + (xs[:, 1] - 0.45) ** 2
    assert np.min(d2) >= 0.09
    con = safe.constraints[0]
    assert con.lb[0] == pytest.approx(0.09) and con.name == "clearance"


def test_margin_input_checks() -> None:
    o = vdp_problem(0.0)
    with pytest.raises(InvalidInputError):
        o.set_bounds("u", -1.0, 1.0, margin=-0.1)
    with pytest.raises(InvalidInputError):
        o.set_bounds("u", -1.0, 1.0, margin=1.5)        # nothing left of [-1, 1]
    with pytest.raises(InvalidInputError):
        o.path_constraint(o.x[0], -1.0, 1.0, margin=np.nan)
    with pytest.raises(InvalidInputError):
        o.bounded(0.0, o.xf[0], 1.0, margin=0.1)        # a boundary constraint
    o.set_bounds("u", -1.0, 1.0, margin=0.1)
    assert o.u_lb[0] == pytest.approx(-0.9) and o.u_margin[0] == pytest.approx(0.1)
    o.control_bounds([-2.0], [2.0])                     # replacing the bounds drops it
    assert o.u_lb[0] == -2.0 and o.u_margin[0] == 0.0
