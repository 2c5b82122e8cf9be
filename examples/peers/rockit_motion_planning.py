"""rockit: motion planning around a round obstacle, free final time
==================================================================

rockit's motion-planning example (examples/motion_planning.py of meco-group/rockit): a
kinematic bicycle (LaValle's model, wheelbase L = 1 m)

    ẋ = V cos θ,   ẏ = V sin θ,   θ̇ = V tan(δ) / L,

from (0, 0) m heading π/2 to (0, 10) m (final heading free) around a disc of radius 1 m centred
at (0.2, 5) m, with 0 <= V <= 1 m/s and |δ| <= π/6, minimising T + ∫₀ᵀ x² dt over a free final
time; multiple shooting with N = 20 intervals of M = 4 RK4 steps and rockit's initial guess
(x = 0, y = t, θ = π/2, V = 1, T = 10 s), the obstacle imposed at the grid nodes as rockit
does. rockit's own run (benchmarks/peers/rockit_motion_planning.py) passes the obstacle on its
left (x = -0.8 m at the middle node) and gives J = 11.5130192, T = 10.2881035 s.

Run: python examples/peers/rockit_motion_planning.py [OUTDIR] -> OUTDIR/rockit_motion_planning.png
"""

import sys
from pathlib import Path

import casadi as ca
import numpy as np

from models import Model
from ocp import OCP, FreeTime, MultipleShooting, solve

ROCKIT_J = 11.5130191657405
ROCKIT_T = 10.288103508928492
"""rockit 0.6.7 + IPOPT (tol 1e-8): objective and final time in s
(benchmarks/peers/rockit_motion_planning.py)."""
SAME_OPTIMUM = 1e-6
"""Relative agreement: IPOPT's tol 1e-8 on both sides, the same discrete problem."""


def motion_planning() -> OCP:
    """rockit's bicycle around the obstacle, free time, on rockit's grid (N = 20)."""
    # --- problem ---
    s, u = ca.SX.sym("s", 3), ca.SX.sym("u", 2)
    theta, delta, V = s[2], u[0], u[1]
    bicycle = Model.from_expressions(
        "bicycle", s, u, ca.vertcat(V * ca.cos(theta), V * ca.sin(theta), V * ca.tan(delta)),
        state_names=["x", "y", "theta"], control_names=["delta", "V"],
        u_lb=[-np.pi / 6, 0.0], u_ub=[np.pi / 6, 1.0])
    ocp = OCP(bicycle, N=20, T=FreeTime(10.0))
    ocp.initial_state([0.0, 0.0, np.pi / 2])
    ocp.subject_to(ocp.xf[:2] == ca.vertcat(0.0, 10.0))
    ocp.guess(x=ca.vertcat(0.0, ocp.t, np.pi / 2), u=[0.0, 1.0])
    ocp.subject_to(ca.sumsqr(ocp.x[:2] - ca.vertcat(0.2, 5.0)) >= 1.0)
    ocp.terminal_cost(ocp.T)
    ocp.running_cost(ocp.state("x") ** 2)
    # --- end problem ---
    return ocp


def main(outdir: Path) -> dict:
    """Solve rockit's motion planning (RK4 multiple shooting, M = 4), validate, plot."""
    traj = solve(motion_planning(), MultipleShooting(substeps=4))
    on_grid = traj.refinement.rounds[0]        # rockit's grid, N = 20
    error = abs(on_grid.cost - ROCKIT_J) / ROCKIT_J
    print(f"rockit motion planning: J = {on_grid.cost:.9g} at N = {on_grid.N} (rockit "
          f"{ROCKIT_J:.9g}, relative difference {error:.1e}); returned N = {traj.t.size - 1}, "
          f"T = {traj.duration:.9g} s (rockit {ROCKIT_T:.9g} s), validated: {traj.ok}")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    figure = outdir / "rockit_motion_planning.png"
    traj.plot(figure, title=f"rockit's motion planning: around the obstacle, T = "
                            f"{traj.duration:.4f} s")
    return {"traj": traj, "J at N = 20": on_grid.cost, "rockit J": ROCKIT_J, "figures": [figure],
            "checks": {"validated by simulation": traj.ok,
                       "rockit's J at N = 20 to 1e-6 relative": error <= SAME_OPTIMUM}}


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parents[1] / "out")
