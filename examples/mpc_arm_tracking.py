"""MPC joint-space tracking by a planar two-link arm with torque limits
====================================================================


``models.robots.planar(2)``: two 1 m, 1 kg uniform rods in a vertical plane, angles from the
vertical. From rest at q = (π/2 - 0.5, 0.5) the arm tracks q1 = π/2 + 0.5 sin ωt,
q2 = -0.6 + 0.5 sin ωt (4 s period) with |τ1| <= 25 N m, |τ2| <= 7 N m (the reference needs
at most 21.8 and 6.0 N m by inverse dynamics along one period, so it is feasible, and the
limits bind in the transient from rest). N = 20 stages of 0.02 s, RTI, plant integrated by
CVODES for 6 s. Goal: joint error below 0.01 rad over the last 2 s.

Run: python examples/mpc_arm_tracking.py [OUTDIR] -> OUTDIR/mpc_arm.png
"""

import sys
from pathlib import Path

import casadi as ca
import numpy as np

from models import robots
from ocp import MPC, OCP, closed_loop

TAU_MAX = (25.0, 7.0)
"""Torque limits, N m."""


def joint_reference(t, period: float = 4.0) -> np.ndarray:
    """(q1, q2, q̇1, q̇2) at t s: q1 = π/2 + 0.5 sin ωt, q2 = -0.6 + 0.5 sin ωt."""
    w = 2 * np.pi / period
    s, c = np.sin(w * float(t)), np.cos(w * float(t))
    return np.array([np.pi / 2 + 0.5 * s, -0.6 + 0.5 * s, 0.5 * w * c, 0.5 * w * c])


def controller(model, **options) -> MPC:
    """Tracking MPC, reference "ref" = (q, q̇) per stage."""
    ocp = OCP(model, N=20, T=0.4)
    ref = ocp.parameter("ref", 4, joint_reference(0.0))
    e, w = ocp.x - ref, ca.DM([100.0, 100.0, 1.0, 1.0])
    ocp.running_cost(ca.dot(e, w * e) + 1e-3 * ca.sumsqr(ocp.u))
    ocp.terminal_cost(0.4 * 10 * ca.dot(e, w * e))
    return MPC(ocp, reference="ref", **options)


def main(outdir: Path, duration: float = 6.0, **options) -> dict:
    """Track for ``duration`` s; ``options`` go to ``MPC`` (default RTI)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    model = robots.planar(2, tau_max=TAU_MAX).model()
    log = closed_loop(model, controller(model, **options), [np.pi / 2 - 0.5, 0.5, 0.0, 0.0],
                      duration, reference=joint_reference)
    last = log.t >= duration - 2.0
    q_ref = np.array([joint_reference(t)[:2] for t in log.t[last]])
    error = float(np.max(np.abs(log.x[last, :2] - q_ref)))
    print(f"two-link arm: max joint error over the last 2 s {error:.2e} rad, peak |tau| "
          f"{np.abs(log.u).max(axis=0).round(3)} N m")
    path = Path(outdir) / "mpc_arm.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    plt.close(log.plot(path, title="two-link arm tracking a joint sinusoid by RTI MPC under "
                       "torque limits (closed loop)"))
    return {"log": log, "max joint error, last 2 s [rad]": error, "figures": [path],
            "checks": {"joint error < 0.01 rad over the last 2 s": error < 0.01,
                       "no fallback step": log.failures == 0}}


if __name__ == "__main__":
    result = main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "out")
    failed = [check for check, passed in result["checks"].items() if not passed]
    if failed:
        sys.exit(f"{Path(sys.argv[0]).name}: checks failed: {failed}")
