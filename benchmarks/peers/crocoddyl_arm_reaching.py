"""Crocoddyl's Kinova reach (examples/arm_manipulation_fwddyn.py), run by Crocoddyl.

Run in Crocoddyl's venv (``bash benchmarks/peers/setup_crocoddyl.sh`` first):

    benchmarks/peers/.venv-crocoddyl/bin/python benchmarks/peers/crocoddyl_arm_reaching.py \
        [--start crocoddyl|toolbox] [--warm FILE]

Prints JSON (``crocoddyl_common.solve_and_report``): FDDP's optimal cost of the 100-knot
problem (dt = 0.01 s, semi-implicit Euler, frame-placement, state and control costs) from the
"arm_up" configuration at rest, the reached end-effector position, the trajectory (q in
Pinocchio's layout: cos/sin pairs for the continuous joints), the median solve time of 5 and
the build time. ``--warm FILE`` (JSON {"x": (101, 12) with joint angles, "u": (100, 6)}, e.g. the
toolbox's solution: ``examples/peers/crocoddyl_arm_reaching.py`` writes it as
``crocoddyl_arm_reaching.json`` in its output folder) also reports, as ``warm``, Crocoddyl's
cost of that trajectory (``problem.calc``), the largest gap of Crocoddyl's rollout of its
controls, and FDDP's result started from it. ``--start toolbox``: FDDP started from the
toolbox's default guess ("arm_up" at rest at every node, zero torques) instead of Crocoddyl's
default (the neutral configuration at rest after x0, zero torques).
"""

from __future__ import annotations

from crocoddyl_common import STARTS, solve_and_report

FRAME = "j2s6s200_end_effector"


def make_problem():
    import crocoddyl
    import example_robot_data
    import numpy as np
    import pinocchio

    # --- problem ---
    kinova = example_robot_data.load("kinova")
    robot = kinova.model
    state = crocoddyl.StateMultibody(robot)
    actuation = crocoddyl.ActuationModelFull(state)
    x0 = np.concatenate([robot.referenceConfigurations["arm_up"], np.zeros(robot.nv)])
    nu = state.nv
    goal = pinocchio.SE3(np.eye(3), np.array([0.6, 0.2, 0.5]))
    reach = crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelFramePlacement(
        state, robot.getFrameId(FRAME), goal, nu))
    x_reg = crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelState(state, x0, nu))
    u_reg = crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelControl(state, nu))
    running = crocoddyl.CostModelSum(state)
    terminal = crocoddyl.CostModelSum(state)
    running.addCost("gripperPose", reach, 1)
    running.addCost("xReg", x_reg, 1e-1)
    running.addCost("uReg", u_reg, 1e-1)
    terminal.addCost("gripperPose", reach, 1e3)

    def knot(costs, dt):
        return crocoddyl.IntegratedActionModelEuler(
            crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, costs), dt)

    problem = crocoddyl.ShootingProblem(x0, [knot(running, 1e-2)] * 100, knot(terminal, 0.0))
    # --- end problem ---
    return problem


def reached(solver) -> dict:
    import pinocchio

    model = solver.problem.runningModels[0].state.pinocchio
    data = model.createData()
    q = solver.xs[-1][:model.nq]
    pinocchio.framesForwardKinematics(model, data, q)
    return {"reached": data.oMf[model.getFrameId(FRAME)].translation.tolist(),
            "nq": model.nq, "nv": model.nv}


def warm_start(path: str):
    """``extra`` of ``solve_and_report``: Crocoddyl's view of the trajectory in ``path``."""
    import json

    import crocoddyl
    import numpy as np

    data = json.loads(open(path).read())
    continuous = (True, False, False, True, False, True)  # kinova.urdf's joints 1, 4, 6

    def configuration(x):
        q = [v for th, c in zip(x[:6], continuous)
             for v in ((np.cos(th), np.sin(th)) if c else (th,))]
        return np.concatenate([q, x[6:]])

    def extra(solver) -> dict:
        problem = solver.problem
        xs = [configuration(np.asarray(x)) for x in data["x"]]
        us = [np.asarray(u) for u in data["u"]]
        cost = problem.calc(xs, us)
        gap = max(float(np.abs(a - b).max()) for a, b in zip(problem.rollout(us), xs))
        fddp = crocoddyl.SolverFDDP(problem)
        converged = fddp.solve(xs, us, 100, False)
        return {**reached(solver), "warm": {"calc_cost": cost, "rollout_gap": gap,
                                            "fddp_cost": fddp.cost, "fddp_iterations": fddp.iter,
                                            "fddp_converged": bool(converged)}}

    return extra


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser()
    parser.add_argument("--warm", default=None)
    parser.add_argument("--start", choices=STARTS, default="crocoddyl")
    args = parser.parse_args()
    solve_and_report("kinova reach", make_problem,
                     warm_start(args.warm) if args.warm else reached, start=args.start)
