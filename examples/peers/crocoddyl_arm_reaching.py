"""Crocoddyl's Kinova reach
=========================

Crocoddyl's ``examples/arm_manipulation_fwddyn.py`` written with the toolbox.

The robot is example-robot-data's ``kinova.urdf`` (6 joints, joints 1, 4 and 6 continuous:
angles here, cos/sin pairs in Pinocchio), read by ``models.urdf``; it starts at rest in the
SRDF's "arm_up" configuration. As in Crocoddyl, the problem is stated on the discrete action
model: one semi-implicit Euler step of dt = 0.01 s of the arm's dynamics (Crocoddyl's
``IntegratedActionModelEuler``) as a ``Model.discrete``, 100 knots; Crocoddyl sums dt times the
running costs: the frame-placement cost ½|log6(T_goal⁻¹ T(q))|² of the end effector (goal:
identity rotation at (0.6, 0.2, 0.5) m), 0.1 · ½|x ⊖ x0|² (``models.spatial.state_difference``:
continuous joints wrap) and 0.1 · ½|u|²; the terminal cost is 1e3 · ½|log6(T_goal⁻¹ T(q_N))|².
Crocoddyl imposes no joint limits ("arm_up" is outside the URDF range of joint 3), so neither
does the port (the discrete model carries no bounds).

``solve`` runs the toolbox's FDDP here (``solver="auto"``: a discrete model without
inequality constraints; ``ocp.fddp``), as Crocoddyl does. Crocoddyl's FDDP (3.1.0) from its
default start stops at J = 8.1250780; from the toolbox's default start (x0 at every node)
the toolbox reaches J = 3.6984227 (IPOPT too), a lower local optimum of the same problem:
Crocoddyl's own ``problem.calc`` gives that value on this trajectory, its rollout of these
controls reproduces the states, and FDDP started there stops after one iteration at J =
3.69842274892894 (``benchmarks/peers/crocoddyl_arm_reaching.py --warm``).

Run: python examples/peers/crocoddyl_arm_reaching.py [OUTDIR] -> OUTDIR/crocoddyl_arm_reaching.png
"""

import importlib.metadata
import json
import sys
from pathlib import Path

import casadi as ca
import numpy as np

from models import Model
from models.spatial import placement_error, state_difference
from models.urdf import load_urdf
from ocp import OCP, solve

CROCODDYL_COST = 8.125078008410735
"""FDDP's cost from Crocoddyl's default start, Crocoddyl 3.1.0 / Pinocchio 3.8.0
(benchmarks/peers/crocoddyl_arm_reaching.py)."""
CROCODDYL_WARM_COST = 3.6984227489289396
"""FDDP's cost started from the toolbox's solution (it stops at once: a local optimum for
Crocoddyl too; benchmarks/peers/crocoddyl_arm_reaching.py --warm)."""
FRAME = "j2s6s200_end_effector"
ARM_UP = [1.5707, 2.618, -1.5707, 3.1415, 2.618, 0.0]
"""kinova.srdf's "arm_up" joint angles (rad)."""


def kinova():
    """example-robot-data's Kinova arm (``models.tree.KinematicTree``)."""
    # --- problem ---
    files = importlib.metadata.files("example-robot-data") or []
    urdf = next(Path(f.locate()) for f in files if str(f).endswith("/robots/kinova.urdf"))
    return load_urdf(urdf)  # warns: joints 1, 4, 6 are continuous (unbounded)
    # --- end problem ---


def reach(arm=None) -> OCP:
    """The reaching problem of Crocoddyl's example."""
    arm = arm or kinova()
    # --- problem ---
    x0 = np.concatenate([ARM_UP, np.zeros(6)])
    model, x, u = arm.model(), ca.SX.sym("x", 12), ca.SX.sym("u", 6)
    step = model.discretize(0.01, "semi_implicit_euler")  # Crocoddyl's IntegratedActionModelEuler
    ocp = OCP(Model.discrete("kinova (Euler)", x, u, step(x, u, []), dt=0.01), N=100, T=1.0)
    goal = np.eye(4)
    goal[:3, 3] = [0.6, 0.2, 0.5]
    gripper = 0.5 * ca.sumsqr(placement_error(goal, arm.frame_pose(ocp.x[:6], FRAME)))
    x_reg = 0.5 * ca.sumsqr(state_difference(model, ocp.x, x0))
    ocp.stage_cost(ocp.dt * (gripper + 1e-1 * x_reg + 1e-1 * 0.5 * ca.sumsqr(ocp.u)))
    ocp.terminal_cost(1e3 * gripper)
    ocp.initial_state(x0)
    # --- end problem ---
    return ocp


def main(outdir: Path) -> dict:
    """Solve the reach from the toolbox's default start; compare with Crocoddyl."""
    arm = kinova()
    traj = solve(reach(arm))
    reached = np.asarray(arm.frame_pose(traj.x[-1, :6], FRAME))[:3, 3]
    rel = traj.cost / CROCODDYL_WARM_COST - 1.0
    print(f"Kinova reach: J = {traj.cost:.10g} (Crocoddyl from its start {CROCODDYL_COST:.8g}, "
          f"from ours {CROCODDYL_WARM_COST:.10g}: rel. {rel:.2e}); reached {reached}")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    (outdir / "crocoddyl_arm_reaching.json").write_text(json.dumps(
        {"x": traj.x.tolist(), "u": traj.u[:100].tolist()}))  # for the peer's --warm check
    figure = outdir / "crocoddyl_arm_reaching.png"
    traj.plot(figure, title="Crocoddyl's Kinova reach (semi-implicit Euler, dt = 0.01 s)")
    return {"traj": traj, "cost": traj.cost, "reached [m]": reached,
            "crocoddyl cost": CROCODDYL_COST, "figures": [figure],
            "checks": {"converged and validated": bool(traj.ok),
                       "cost = Crocoddyl's at this optimum to 1e-6": abs(rel) <= 1e-6,
                       "cost <= Crocoddyl's from its own start": traj.cost <= CROCODDYL_COST,
                       "within 5 mm of the goal": np.linalg.norm(reached - [0.6, 0.2, 0.5])
                       <= 5e-3}}


if __name__ == "__main__":
    result = main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parents[1] / "out")
    failed = [check for check, passed in result["checks"].items() if not passed]
    if failed:
        sys.exit(f"{Path(sys.argv[0]).name}: checks failed: {failed}")
