"""Crocoddyl's double-pendulum swing-up (examples/double_pendulum_fwddyn.py), run by Crocoddyl.

Run in Crocoddyl's venv (``bash benchmarks/peers/setup_crocoddyl.sh`` first):

    benchmarks/peers/.venv-crocoddyl/bin/python benchmarks/peers/crocoddyl_double_pendulum.py \
        [--start crocoddyl|toolbox]

Prints JSON (``crocoddyl_common.solve_and_report``): FDDP's optimal cost of the 100-knot
problem (dt = 0.01 s, semi-implicit Euler, only the first joint actuated) from x0 = (3.14, 0, 0,
0), the trajectory, the median solve time of 5 and the build time. ``--start toolbox``: FDDP
started from the toolbox's default guess (x0 at every node, zero torque) instead of
Crocoddyl's default (zero states after x0, zero torque).
"""

from __future__ import annotations

from crocoddyl_common import solve_and_report, start_argument


def make_problem():
    import crocoddyl
    import example_robot_data
    import numpy as np
    from crocoddyl.utils.pendulum import ActuationModelDoublePendulum, CostModelDoublePendulum

    # --- problem ---
    state = crocoddyl.StateMultibody(example_robot_data.load("double_pendulum").model)
    actuation = ActuationModelDoublePendulum(state, actLink=1)
    nu = actuation.nu
    running = crocoddyl.CostModelSum(state, nu)
    terminal = crocoddyl.CostModelSum(state, nu)
    u_reg = crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelControl(state, nu))
    x_goal = CostModelDoublePendulum(
        state, crocoddyl.ActivationModelWeightedQuad(np.array([1.0] * 4 + [0.1] * 2)), nu)
    dt = 1e-2
    running.addCost("uReg", u_reg, 1e-4 / dt)
    running.addCost("xGoal", x_goal, 1e-5 / dt)
    terminal.addCost("xGoal", x_goal, 100.0)

    def knot(costs):
        return crocoddyl.IntegratedActionModelEuler(
            crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, costs), dt)

    x0 = np.array([3.14, 0.0, 0.0, 0.0])
    problem = crocoddyl.ShootingProblem(x0, [knot(running)] * 100, knot(terminal))
    # --- end problem ---
    return problem


if __name__ == "__main__":
    solve_and_report("double pendulum", make_problem, start=start_argument())
