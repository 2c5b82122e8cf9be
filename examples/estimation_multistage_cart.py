"""Robust multi-stage MPC: a cart of uncertain mass must not hit a wall at 1 m.

The cart (|u| <= 1 N) is driven towards 1.5 m, beyond the wall; its mass is 0.8, 1.0 or
1.25 kg, and the true one is 1.25 kg (the hardest to stop). The nominal MPC (1 kg) brakes too
late and crosses the wall; the multi-stage MPC, one branch per mass over a robust horizon of
one stage, stops at it.

Run: .venv/bin/python examples/estimation_multistage_cart.py
"""

import sys

import casadi as ca
import numpy as np

from models import Model
from ocp import MPC, OCP, MultiStageMPC


def cart() -> Model:
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    return Model.from_expressions("cart", x, u, ca.vertcat(x[1], u / p[0]), p,
                                  state_names=["pos", "vel"], param_names=["m"],
                                  p_nominal=[1.0], x_ub=[1.0, np.inf], u_lb=[-1.0], u_ub=[1.0])


def problem(model: Model) -> OCP:
    ocp = OCP(model, N=20, T=2.0)
    ocp.running_cost((ocp.x[0] - 1.5) ** 2 + 0.1 * ocp.x[1] ** 2 + 0.01 * ocp.u[0] ** 2)
    return ocp


def main() -> int:
    model = cart()
    plant = model.with_parameters({"m": 1.25})
    F = plant.discretize(0.1, "rk4")
    tops = {}
    for name, ctrl in (("nominal MPC", MPC(problem(model), scheme="nlp")),
                       ("multi-stage MPC", MultiStageMPC(problem(model),
                                                         {"m": [0.8, 1.0, 1.25]}))):
        x = np.zeros(2)
        top = -np.inf
        for k in range(60):
            x = np.array(F(x, ctrl.step(x, 0.1 * k), plant.p_nominal).full()).reshape(-1)
            top = max(top, x[0])
        tops[name] = top
        print(f"{name}: farthest position {top:.4f} m (wall 1 m), final {x[0]:.4f} m")
    return 0 if tops["multi-stage MPC"] <= 1.0 + 1e-6 else 1


if __name__ == "__main__":
    sys.exit(main())
