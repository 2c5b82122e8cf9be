"""Crocoddyl's double-pendulum swing-up
======================================

Crocoddyl's ``examples/double_pendulum_fwddyn.py`` written with the toolbox.

The robot is example-robot-data's ``double_pendulum.urdf`` (read by ``models.urdf``), only the
first joint actuated. As in Crocoddyl, the problem is stated on the discrete action model: one
semi-implicit Euler step of dt = 0.01 s (v⁺ = v + dt·a, q⁺ = q + dt·v⁺, Crocoddyl's
``IntegratedActionModelEuler``) as a ``Model.discrete``, 100 knots from x0 = (3.14, 0, 0, 0);
validation re-applies that map. (The same OCP on the continuous model with
``MultipleShooting(integrator="semi_implicit_euler")`` has the same optimum, but its CVODES
re-simulation deviates by 5.7 rad: Euler at 10 ms does not resolve this swing-up.) Crocoddyl
sums dt times its running costs: the control regularisation 1e-4/dt · ½u² and the goal cost
1e-5/dt · ½ Σ wᵢ rᵢ² with r = (sin q, 1 - cos q, q̇), w = (1, 1, 1, 1, 0.1, 0.1); the terminal
cost is 100 · ½ Σ wᵢ rᵢ². ``solve`` runs the toolbox's FDDP here (``solver="auto"``: a
discrete model without inequality constraints; ``ocp.fddp``). Crocoddyl's FDDP (3.1.0) starts
from zero states after x0 and zero controls and stops at J = 0.0205875084
(``benchmarks/peers/crocoddyl_double_pendulum.py``); the toolbox is given the same start. From
its own default start (the constant x0) the toolbox finds a better local optimum of the same
problem (``better_start``).

Run: python examples/peers/crocoddyl_double_pendulum.py [OUTDIR]
     -> OUTDIR/crocoddyl_double_pendulum.png
"""

import importlib.metadata
import sys
from pathlib import Path

import casadi as ca
import numpy as np

from models import Model
from models.urdf import load_urdf
from ocp import OCP, solve

CROCODDYL_COST = 0.020587508422885602
"""FDDP's optimal cost, Crocoddyl 3.1.0 / Pinocchio 3.8.0
(benchmarks/peers/crocoddyl_double_pendulum.py)."""
X0 = [3.14, 0.0, 0.0, 0.0]
"""Initial state (q1, q2 rad, q̇1, q̇2 rad/s): hanging down."""


def double_pendulum() -> Model:
    """example-robot-data's double pendulum, ẋ = f(x, u), torque on the first joint only
    (u (1,) N m). ``models.urdf`` warns that the URDF's "0 0" limits are read as unbounded."""
    # --- problem ---
    files = importlib.metadata.files("example-robot-data") or []
    urdf = next(Path(f.locate()) for f in files if str(f).endswith("/double_pendulum.urdf"))
    full = load_urdf(urdf).model()
    x, u = ca.SX.sym("x", 4), ca.SX.sym("u")
    return Model.from_expressions("double pendulum", x, u, full.f(x, ca.vertcat(u, 0), []),
                                  meta={"n_q": 2})
    # --- end problem ---


def action_model(dt: float = 0.01) -> Model:
    """Crocoddyl's ``IntegratedActionModelEuler`` of it: the discrete model x⁺ = F(x, u), F one
    semi-implicit Euler step of ``dt`` s (``Model.discretize``, ``Model.discrete``)."""
    # --- problem ---
    robot, x, u = double_pendulum(), ca.SX.sym("x", 4), ca.SX.sym("u")
    step = robot.discretize(dt, "semi_implicit_euler")
    return Model.discrete("double pendulum (Euler)", x, u, step(x, u, []), dt=dt)
    # --- end problem ---


def swing_up(crocoddyl_start: bool = True) -> OCP:
    """The swing-up; ``crocoddyl_start``: guess Crocoddyl's default start (zero states)."""
    # --- problem ---
    ocp = OCP(action_model(0.01), N=100, T=100 * 0.01)
    x, dt = ocp.x, ocp.dt
    w = ca.DM([1.0] * 4 + [0.1] * 2)
    goal = 0.5 * ca.sum1(w * ca.vertcat(ca.sin(x[:2]), 1 - ca.cos(x[:2]), x[2:]) ** 2)
    ocp.stage_cost(dt * (1e-4 / dt * 0.5 * ca.sumsqr(ocp.u) + 1e-5 / dt * goal))
    ocp.terminal_cost(100.0 * goal)
    ocp.initial_state(X0)
    # --- end problem ---
    if crocoddyl_start:
        ocp.guess(x=np.vstack([X0, np.zeros((100, 4))]), u=[0.0])
    return ocp


def euler_gap(traj) -> float:
    """Largest |x_{k+1} - F(x_k, u_k)| over the nodes, F the model's own semi-implicit Euler
    step of the continuous model (``Model.discretize``): zero when the trajectory solves
    Crocoddyl's discrete problem."""
    step = double_pendulum().discretize(0.01, "semi_implicit_euler").map(100)
    x_next = np.array(step(traj.x[:-1].T, traj.u[:100].T, np.zeros((0, 100))).full()).T
    return float(np.abs(x_next - traj.x[1:]).max())


def main(outdir: Path, better_start: bool = True) -> dict:
    """Solve from Crocoddyl's start (and, with ``better_start``, from the toolbox's default)."""
    traj = solve(swing_up())
    rel = traj.cost / CROCODDYL_COST - 1.0
    print(f"double pendulum: J = {traj.cost:.10g}, Crocoddyl {CROCODDYL_COST:.10g} "
          f"(rel. {rel:.2e})")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    figure = outdir / "crocoddyl_double_pendulum.png"
    traj.plot(figure, title="Crocoddyl's double pendulum: swing-up (semi-implicit Euler)")
    result = {"traj": traj, "cost": traj.cost, "crocoddyl cost": CROCODDYL_COST,
              "figures": [figure],
              "discrete gap": euler_gap(traj),
              "checks": {"converged and validated": bool(traj.ok),
                         "solves the semi-implicit Euler map to 1e-9": euler_gap(traj) <= 1e-9,
                         "cost = Crocoddyl's to 1e-6 relative": abs(rel) <= 1e-6}}
    if better_start:
        other = solve(swing_up(crocoddyl_start=False))
        result["cost from the default start"] = other.cost
        result["checks"]["default start reaches a cost <= Crocoddyl's"] = \
            bool(other.converged) and other.cost <= CROCODDYL_COST
    return result


if __name__ == "__main__":
    result = main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parents[1] / "out")
    failed = [check for check, passed in result["checks"].items() if not passed]
    if failed:
        sys.exit(f"{Path(sys.argv[0]).name}: checks failed: {failed}")
