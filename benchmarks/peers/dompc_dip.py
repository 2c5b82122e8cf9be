"""do-mpc's double inverted pendulum (examples/double_inverted_pendulum of do-mpc), run by do-mpc
itself: the swing-up MPC's first step, i.e. its optimal control problem (the "OCP core").

Run in do-mpc's venv (``bash benchmarks/peers/setup_dompc.sh`` first):

    benchmarks/peers/.venv-dompc/bin/python benchmarks/peers/dompc_dip.py [--steps K]

The model is do-mpc's: a cart (0.6 kg) with two rods (0.2 kg, 0.5 m each) as an index-1 DAE (the
Euler-Lagrange equations with the accelerations as algebraic states), the rods' masses m1, m2 as
parameters (nominal 0.2 kg; ``n_robust = 0`` uses the first value of each). The MPC: horizon
100 steps of 0.04 s, Radau collocation of degree 3, one element per step; stage cost
``-E_pot + 10 (pos - pos_set)²`` and terminal cost ``E_kin - E_pot`` summed at the nodes (no dt),
``set_rterm(force=0.1)`` (Δu from u_prev = 0), |force| <= 4 N, and the obstacle (a circle at
(0, 0.6) m of radius 0.3 m, kept 5 % clear) at the three nodes of the pendulum at every x_k,
k = 0..99. Scenario 1: from x0 = (pos 0, both rods at 0.9π, at rest), pos_set = -0.8 m over the
first horizon. Prints JSON: the first step's objective ``J`` (IPOPT from do-mpc's initial guess:
x0, u = 0, z = 0 at every node), its predicted x_k (101, 6) and u_k (100,), the force applied,
the median of 3 cold solves' times and the setup time; with ``--steps K`` also the closed
loop of K steps against do-mpc's IDAS simulator (``x``, ``u``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from importlib.metadata import version

import numpy as np

X0 = [0.0, 0.9 * np.pi, 0.9 * np.pi, 0.0, 0.0, 0.0]
"""do-mpc's scenario 1: pos (m), theta1, theta2 (rad, 0 = up), dpos, dtheta1, dtheta2."""
OBSTACLES = [{"x": 0.0, "y": 0.6, "r": 0.3}]


def build():
    import casadi as ca
    import do_mpc

    # --- problem ---
    model = do_mpc.model.Model("continuous", "SX")
    m0, m1, m2, L1, L2 = 0.6, 0.2, 0.2, 0.5, 0.5
    l1, l2 = L1 / 2, L2 / 2
    J1, J2 = (m1 * l1**2) / 3, (m2 * l2**2) / 3
    m1 = model.set_variable("_p", "m1")
    m2 = model.set_variable("_p", "m2")
    g = 9.80665
    h1, h2, h3 = m0 + m1 + m2, m1 * l1 + m2 * L1, m2 * l2
    h4, h5, h6 = m1 * l1**2 + m2 * L1**2 + J1, m2 * l2 * L1, m2 * l2**2 + J2
    h7, h8 = (m1 * l1 + m2 * L1) * g, m2 * l2 * g
    model.set_variable("_tvp", "pos_set")
    pos = model.set_variable("_x", "pos")
    theta = model.set_variable("_x", "theta", (2, 1))
    dpos = model.set_variable("_x", "dpos")
    dtheta = model.set_variable("_x", "dtheta", (2, 1))
    ddpos = model.set_variable("_z", "ddpos")
    ddtheta = model.set_variable("_z", "ddtheta", (2, 1))
    u = model.set_variable("_u", "force")
    model.set_rhs("pos", dpos)
    model.set_rhs("theta", dtheta)
    model.set_rhs("dpos", ddpos)
    model.set_rhs("dtheta", ddtheta)
    model.set_alg("euler_lagrange", ca.vertcat(
        h1 * ddpos + h2 * ddtheta[0] * ca.cos(theta[0]) + h3 * ddtheta[1] * ca.cos(theta[1])
        - (h2 * dtheta[0]**2 * ca.sin(theta[0]) + h3 * dtheta[1]**2 * ca.sin(theta[1]) + u),
        h2 * ca.cos(theta[0]) * ddpos + h4 * ddtheta[0]
        + h5 * ca.cos(theta[0] - theta[1]) * ddtheta[1]
        - (h7 * ca.sin(theta[0]) - h5 * dtheta[1]**2 * ca.sin(theta[0] - theta[1])),
        h3 * ca.cos(theta[1]) * ddpos + h5 * ca.cos(theta[0] - theta[1]) * ddtheta[0]
        + h6 * ddtheta[1]
        - (h5 * dtheta[0]**2 * ca.sin(theta[0] - theta[1]) + h8 * ca.sin(theta[1]))))
    E_kin_cart = 1 / 2 * m0 * dpos**2
    E_kin_p1 = 1 / 2 * m1 * ((dpos + l1 * dtheta[0] * ca.cos(theta[0]))**2
                             + (l1 * dtheta[0] * ca.sin(theta[0]))**2) \
        + 1 / 2 * J1 * dtheta[0]**2
    E_kin_p2 = 1 / 2 * m2 * (
        (dpos + L1 * dtheta[0] * ca.cos(theta[0]) + l2 * dtheta[1] * ca.cos(theta[1]))**2
        + (L1 * dtheta[0] * ca.sin(theta[0]) + l2 * dtheta[1] * ca.sin(theta[1]))**2) \
        + 1 / 2 * J2 * dtheta[0]**2
    model.set_expression("E_kin", E_kin_cart + E_kin_p1 + E_kin_p2)
    model.set_expression("E_pot", m1 * g * l1 * ca.cos(theta[0])
                         + m2 * g * (L1 * ca.cos(theta[0]) + l2 * ca.cos(theta[1])))
    node_x = [pos, pos + L1 * ca.sin(theta[0])]
    node_y = [0.0, L1 * ca.cos(theta[0])]
    node_x.append(node_x[1] + L2 * ca.sin(theta[1]))
    node_y.append(node_y[1] + L2 * ca.cos(theta[1]))
    distance = [ca.sqrt((nx - obs["x"])**2 + (ny - obs["y"])**2) - obs["r"] * 1.05
                for obs in OBSTACLES for nx, ny in zip(node_x, node_y)]
    model.set_expression("obstacle_distance", ca.vertcat(*distance))
    model.setup()

    mpc = do_mpc.controller.MPC(model)
    mpc.set_param(n_horizon=100, n_robust=0, open_loop=0, t_step=0.04,
                  state_discretization="collocation", collocation_type="radau",
                  collocation_deg=3, collocation_ni=1, store_full_solution=True)
    mpc.set_objective(mterm=model.aux["E_kin"] - model.aux["E_pot"],
                      lterm=-model.aux["E_pot"] + 10 * (model.x["pos"] - model.tvp["pos_set"])**2)
    mpc.set_rterm(force=0.1)
    mpc.bounds["lower", "_u", "force"] = -4
    mpc.bounds["upper", "_u", "force"] = 4
    mpc.set_nl_cons("obstacles", -model.aux["obstacle_distance"], 0)
    mpc.set_uncertainty_values(m1=0.2 * np.array([1, 0.95, 1.05]),
                               m2=0.2 * np.array([1, 0.95, 1.05]))
    tvp_template = mpc.get_tvp_template()

    def tvp_fun(t_now):
        tvp_template["_tvp", :, "pos_set"] = -0.8 if t_now // 0.04 <= 4 // 0.04 else 0.8
        return tvp_template
    mpc.set_tvp_fun(tvp_fun)
    # --- end problem ---
    mpc.settings.supress_ipopt_output()
    start = time.perf_counter()
    mpc.setup()
    build_s = time.perf_counter() - start

    simulator = do_mpc.simulator.Simulator(model)
    simulator.set_param(integration_tool="idas", abstol=1e-8, reltol=1e-8, t_step=0.04)
    p_num = simulator.get_p_template()
    p_num["m1"], p_num["m2"] = 0.2, 0.2
    simulator.set_p_fun(lambda t: p_num)
    tvp_sim = simulator.get_tvp_template()
    simulator.set_tvp_fun(lambda t: tvp_sim)
    simulator.setup()
    return model, mpc, simulator, build_s


def first_step(mpc, x0: np.ndarray) -> tuple[float, np.ndarray]:
    """One cold MPC step from ``x0`` (do-mpc's initial guess, no dual warm start): (solve time
    in s, the force applied)."""
    mpc.reset_history()
    mpc.flags["initial_run"] = False
    mpc.x0, mpc.u0, mpc.z0 = x0, np.zeros((1, 1)), np.zeros((3, 1))
    mpc.set_initial_guess()
    start = time.perf_counter()
    u0 = mpc.make_step(x0)
    return time.perf_counter() - start, np.asarray(u0).ravel()


def main() -> None:
    import casadi as ca

    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=0, help="closed-loop steps after the first")
    args = parser.parse_args()
    model, mpc, simulator, build_s = build()
    x0 = np.array(X0).reshape(-1, 1)
    times = []
    for _ in range(3):
        solve_s, u0 = first_step(mpc, x0)
        times.append(solve_s)
    objective = ca.Function("J", [mpc._opt_x, mpc._opt_p], [mpc._nlp_obj])
    J = float(objective(mpc.opt_x_num, mpc.opt_p_num))
    xs = np.array([np.asarray(mpc.opt_x_num_unscaled["_x", k, 0, -1]).ravel()
                   for k in range(101)])
    us = np.array([float(mpc.opt_x_num_unscaled["_u", k, 0]) for k in range(100)])
    out = {"peer": "do-mpc", "version": version("do-mpc"), "casadi": version("casadi"),
           "example": "double inverted pendulum (first step: the OCP)",
           "status": mpc.solver_stats["return_status"],
           "iterations": mpc.solver_stats["iter_count"], "J": J, "u0": u0.tolist(),
           "x_pred": xs.tolist(), "u_pred": us.tolist(),
           "x_pred_final": xs[-1].tolist(), "solve_s": float(np.median(times)),
           "build_s": build_s}
    if args.steps:
        import do_mpc
        estimator = do_mpc.estimator.StateFeedback(model)
        mpc.reset_history()
        simulator.x0 = estimator.x0 = mpc.x0 = x0
        mpc.flags["initial_run"] = False
        mpc.set_initial_guess()
        xk, xs_cl, us_cl = x0, [x0.ravel()], []
        for _ in range(args.steps):
            uk = mpc.make_step(xk)
            xk = estimator.make_step(simulator.make_step(uk))
            xs_cl.append(np.asarray(xk).ravel())
            us_cl.append(float(np.asarray(uk).ravel()[0]))
        out.update({"x": np.array(xs_cl).tolist(), "u": us_cl})
    json.dump(out, sys.stdout)
    print()


if __name__ == "__main__":
    main()
