"""acados' point mass around a round obstacle (examples/acados_python/linear_mass_model/
linear_mass_test_problem.py of acados/acados, its "Maratos test problem"), written again with
acados' Python API: a point mass (q̇ = v, v̇ = u) from (0.1, 1.1) m to (0, -1.1) m at rest in
2 s over 20 intervals, |u_i| <= 5, kept outside the unit disc at the origin by the nonlinear
constraint 1 <= qx² + qy² <= 100 (``con_h_expr``, stages 1..N), the terminal state soft (L1
1e4, L2 1e6 per component), LINEAR_LS cost 0.5 Σ dt ||u||²_R, R = 2 diag(10, 10); ERK, SQP with
Gauss-Newton, merit backtracking, HPIPM; initialised at x0 on every node (the example's
``INITIALIZE``). Run in benchmarks/peers/.venv-acados (``setup.sh acados``); prints one JSON
line: ``get_cost()``, the states (21, 4), the controls (20, 2), SQP iterations, build time and
the median of 5 solves (each from the same initialisation)."""

from __future__ import annotations

import numpy as np
from reference import acados_environment, median_time, report, timed

acados_environment()
import casadi as ca  # noqa: E402  (acados' own casadi, after the environment is set)
from acados_template import AcadosModel, AcadosOcp, AcadosOcpSolver  # noqa: E402

# --- problem ---
qx, qy, vx, vy = (ca.SX.sym(n) for n in ("qx", "qy", "vx", "vy"))
ux, uy = ca.SX.sym("ux"), ca.SX.sym("uy")
model = AcadosModel()
model.name = "linear_mass"
model.x, model.u = ca.vertcat(qx, qy, vx, vy), ca.vertcat(ux, uy)
model.f_expl_expr = ca.vertcat(vx, vy, ux, uy)
ocp = AcadosOcp()
ocp.model = model
N, Tf = 20, 2.0
ocp.dims.N = N
ocp.solver_options.tf = Tf
ocp.cost.cost_type = "LINEAR_LS"
ocp.cost.cost_type_e = "LINEAR_LS"
ocp.cost.W = 2 * np.diag([1e1, 1e1])
ocp.cost.W_e = np.zeros((0, 0))
ocp.cost.Vx = np.zeros((2, 4))
ocp.cost.Vu = np.eye(2)
ocp.cost.yref = np.zeros(2)
ocp.cost.Vx_e = np.zeros((0, 4))
ocp.cost.yref_e = np.zeros(0)
ocp.constraints.lbu = -5.0 * np.ones(2)
ocp.constraints.ubu = 5.0 * np.ones(2)
ocp.constraints.idxbu = np.arange(2)
x0 = np.array([1e-1, 1.1, 0, 0])
ocp.constraints.x0 = x0
x_goal = np.array([0, -1.1, 0, 0])
ocp.constraints.idxbx_e = np.arange(4)
ocp.constraints.lbx_e = x_goal
ocp.constraints.ubx_e = x_goal
ocp.constraints.idxsbx_e = np.arange(4)
ocp.cost.zl_e = ocp.cost.zu_e = 1e4 * np.ones(4)
ocp.cost.Zl_e = ocp.cost.Zu_e = 1e6 * np.ones(4)
ocp.model.con_h_expr = qx**2 + qy**2
ocp.constraints.lh, ocp.constraints.uh = np.array([1.0]), np.array([100.0])
ocp.model.con_h_expr_e = ocp.model.con_h_expr
ocp.constraints.lh_e, ocp.constraints.uh_e = ocp.constraints.lh, ocp.constraints.uh
ocp.solver_options.qp_solver = "PARTIAL_CONDENSING_HPIPM"
ocp.solver_options.hessian_approx = "GAUSS_NEWTON"
ocp.solver_options.integrator_type = "ERK"
ocp.solver_options.nlp_solver_type = "SQP"
ocp.solver_options.globalization = "MERIT_BACKTRACKING"
ocp.solver_options.nlp_solver_max_iter = 200
ocp.solver_options.qp_solver_iter_max = 400
ocp.solver_options.qp_solver_cond_N = 0
for tol in ("stat", "eq", "ineq", "comp"):
    setattr(ocp.solver_options, f"qp_solver_tol_{tol}", 5e-7)
# --- end problem ---


def solve_once(solver: AcadosOcpSolver) -> int:
    """The example's initialisation (x0 at every node, u = 0, zero multipliers), then solve."""
    for k in range(N + 1):
        solver.set(k, "x", x0)
        if k < N:
            solver.set(k, "u", np.zeros(2))
        solver.set(k, "lam", np.zeros_like(solver.get(k, "lam")))
    return solver.solve()


if __name__ == "__main__":
    build_s, solver = timed(lambda: AcadosOcpSolver(ocp, json_file="linear_mass.json",
                                                    verbose=False))
    solve_s, status = median_time(lambda: solve_once(solver))
    if status != 0:
        raise SystemExit(f"acados returned status {status}")
    import acados_template
    report("acados", getattr(acados_template, "__version__", "comma-deps-acados 0.2.2.post92"),
           objective=solver.get_cost(),
           x=np.array([solver.get(k, "x") for k in range(N + 1)]),
           u=np.array([solver.get(k, "u") for k in range(N)]),
           sqp_iter=int(np.ravel(solver.get_stats("sqp_iter"))[0]),
           build_s=build_s, solve_s=solve_s)
