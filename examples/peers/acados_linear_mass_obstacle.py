"""acados: a point mass around a round obstacle (a nonlinear constraint)
=======================================================================

acados' linear-mass example (examples/acados_python/linear_mass_model/linear_mass_test_problem.py
of acados/acados, its "Maratos test problem"): a unit point mass in the plane, q̇ = v, v̇ = u,
from q = (0.1, 1.1) m at rest to (0, -1.1) m at rest in 2 s, |u_i| <= 5 N, kept outside the unit
disc at the origin by the nonlinear constraint 1 <= qx² + qy² <= 100 at every node, minimising

    Σ_k dt · 0.5 uₖᵀ R uₖ,  R = 2 diag(10, 10)   (acados' LINEAR_LS cost, scaled by dt),

20 intervals of one RK4 step (acados' ERK). With u held per interval ∫ 10 |u|² dt is that
sum exactly, so the port writes it as a running cost. acados' run
(``benchmarks/peers/acados_linear_mass_obstacle.py``: SQP, Gauss-Newton, merit backtracking)
passes the disc on its right and gives ``get_cost()`` = 316.53268164.

Two differences of statement, both from where the solvers start. acados softens the terminal
state (L1 weight 1e4 and L2 1e6 per component; zero slacks at its optimum) and initialises every
node at x0; IPOPT from x0 everywhere slides straight down onto the top of the disc and stops
there: with the soft terminal state it converges to that point (the goal missed by 2.1 m, paid
with the L1 penalty, J = 21000), with the hard one it reports local infeasibility (the error's
hint names both causes: an infeasible problem or a guess blocked by an obstacle). So the port
states the terminal state as the hard constraint it is at the optimum and keeps the toolbox's
default guess (the straight line from x0 to the goal, which crosses the disc): IPOPT then goes
around on the right, to acados' optimum. The constraint holds at the nodes only; between them
the path cuts into the disc (qx² + qy² down to 1 - 2.9e-4), which validation finds; ``solve``
then imposes qx² + qy² >= 1 + 5.8e-4 at the nodes (``ocp.auto_margin``, still N = 20) and
returns J = 316.7504, clear of the disc everywhere.

Run: python examples/peers/acados_linear_mass_obstacle.py [OUTDIR]
-> OUTDIR/acados_linear_mass_obstacle.png
"""

import sys
from pathlib import Path

import casadi as ca

from models import Model
from ocp import OCP, solve

ACADOS_COST = 316.5326816395561
"""acados (comma-deps-acados 0.2.2.post92) ``get_cost()`` (benchmarks/peers/
acados_linear_mass_obstacle.py)."""
SAME_OPTIMUM = 1e-6
"""Relative agreement: acados' SQP stops at its tolerances 1e-6, IPOPT at 1e-8."""
X0 = [0.1, 1.1, 0.0, 0.0]


def point_mass_around_disc(N: int = 20) -> OCP:
    """acados' point mass around the unit disc, on N intervals over 2 s."""
    # --- problem ---
    x, u = ca.SX.sym("x", 4), ca.SX.sym("u", 2)
    mass = Model.from_expressions("linear_mass", x, u, ca.vertcat(x[2:], u),
                                  state_names=["qx", "qy", "vx", "vy"],
                                  control_names=["ux", "uy"], u_lb=[-5.0, -5.0], u_ub=[5.0, 5.0])
    ocp = OCP(mass, N=N, T=2.0)
    ocp.running_cost(0.5 * 2 * 10 * ca.sumsqr(ocp.u))
    ocp.initial_state(X0)
    ocp.final_state([0.0, -1.1, 0.0, 0.0])
    ocp.path_constraint(ca.sumsqr(ocp.x[:2]), lb=1.0, ub=100.0, name="disc")
    # --- end problem ---
    return ocp


def main(outdir: Path) -> dict:
    """Solve acados' obstacle problem with the defaults, compare with acados, plot."""
    traj = solve(point_mass_around_disc())
    on_grid = traj.refinement.rounds[0]            # acados' grid, N = 20
    error = abs(on_grid.cost - ACADOS_COST) / ACADOS_COST
    print(f"acados linear mass: J = {on_grid.cost:.10g} at N = {on_grid.N} (acados "
          f"{ACADOS_COST:.10g}, relative difference {error:.1e}), validated there: "
          f"{on_grid.ok}; returned N = {traj.t.size - 1}, J = {traj.cost:.6f}, "
          f"validated: {traj.ok}")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    figure = outdir / "acados_linear_mass_obstacle.png"
    traj.plot(figure, title=f"acados' point mass around the disc, J = {traj.cost:.4f}")
    return {"traj": traj, "cost at N = 20": on_grid.cost, "acados cost": ACADOS_COST,
            "figures": [figure],
            "checks": {"acados' cost at N = 20 to 1e-6 relative": error <= SAME_OPTIMUM,
                       "acados' grid flagged: the path cuts into the disc between nodes":
                           not on_grid.ok,
                       "validated by simulation": traj.ok}}


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parents[1] / "out")
