"""do-mpc's double inverted pendulum: the swing-up's optimal control problem
=========================================================================

do-mpc's ``examples/double_inverted_pendulum`` written with the toolbox: the problem its MPC
solves at the first step (the "OCP core" of the swing-up).

A cart (0.6 kg) carries two rods in series (0.2 kg, 0.5 m each, θ = 0 upright), pushed by a
force |F| <= 4 N. do-mpc states the model as an index-1 DAE: the accelerations are algebraic
states solving the three Euler-Lagrange equations, so the port does too (``z``, ``alg``); the
rods' masses are parameters (nominal 0.2 kg). From both rods hanging at 0.9π the controller
minimises, over 100 steps of 0.04 s,

    Σ_k [-E_pot(x_k) + 10 (pos_k + 0.8)²] + E_kin(x_N) - E_pot(x_N) + 0.1 Σ_k (F_k - F_{k-1})²

(stage and terminal cost summed at the nodes: do-mpc's lterm and mterm; F_{-1} = 0) while
the cart and both rod tips keep 1.05 × 0.3 m from a circular obstacle at (0, 0.6) m; Radau
collocation of degree 3 with F held on each step, as do-mpc. E_kin keeps do-mpc's own
expression, in which the second rod's rotational energy reads dθ₁ (not dθ₂).
do-mpc's run (``benchmarks/peers/dompc_dip.py``) swings both rods up, over the top, in one
revolution: J = 110.290274 from its initial guess (x0, F = 0 everywhere).

Run: python examples/peers/dompc_dip.py [OUTDIR] -> OUTDIR/dompc_dip.png
"""

import sys
from pathlib import Path

import casadi as ca
import numpy as np

from models import Model
from ocp import OCP, Collocation, solve

X0 = [0.0, 0.9 * np.pi, 0.9 * np.pi, 0.0, 0.0, 0.0]
"""do-mpc's scenario 1: pos (m), θ₁, θ₂ (rad, 0 = upright), dpos (m/s), dθ₁, dθ₂ (rad/s)."""
DOMPC_J = 110.29027367327741
"""do-mpc 5.1.2 + IPOPT (tol 1e-8): the first step's objective (benchmarks/peers/dompc_dip.py)."""
DOMPC_THETA_FINAL = [6.322721684877561, 6.366553851674934]
"""do-mpc's predicted θ₁, θ₂ at the end of the horizon (rad): upright after one revolution."""
M0, L1, L2, G = 0.6, 0.5, 0.5, 9.80665
"""Cart mass (kg), rod lengths (m), gravity (m/s²)."""
l1, l2 = L1 / 2, L2 / 2
J1 = J2 = 0.2 * l1**2 / 3
"""Centres of the rods (m) and their inertias (kg m²), with do-mpc's nominal 0.2 kg."""
SAME_OPTIMUM = 1e-6
"""Relative agreement of J: IPOPT's tol 1e-8 on both sides, the same discrete problem."""


def double_pendulum_on_cart() -> Model:
    """do-mpc's DIP as a DAE model: x (6,), the accelerations z (3,), F, p = (m1, m2)."""
    # --- problem ---
    x, z, F, p = ca.SX.sym("x", 6), ca.SX.sym("z", 3), ca.SX.sym("F"), ca.SX.sym("p", 2)
    _, th1, th2, dpos, dth1, dth2 = ca.vertsplit(x)
    m1, m2 = p[0], p[1]
    h1, h2, h3 = M0 + m1 + m2, m1 * l1 + m2 * L1, m2 * l2
    h4, h5, h6 = m1 * l1**2 + m2 * L1**2 + J1, m2 * l2 * L1, m2 * l2**2 + J2
    h7, h8 = (m1 * l1 + m2 * L1) * G, m2 * l2 * G
    euler_lagrange = ca.vertcat(
        h1 * z[0] + h2 * z[1] * ca.cos(th1) + h3 * z[2] * ca.cos(th2)
        - (h2 * dth1**2 * ca.sin(th1) + h3 * dth2**2 * ca.sin(th2) + F),
        h2 * ca.cos(th1) * z[0] + h4 * z[1] + h5 * ca.cos(th1 - th2) * z[2]
        - (h7 * ca.sin(th1) - h5 * dth2**2 * ca.sin(th1 - th2)),
        h3 * ca.cos(th2) * z[0] + h5 * ca.cos(th1 - th2) * z[1] + h6 * z[2]
        - (h5 * dth1**2 * ca.sin(th1 - th2) + h8 * ca.sin(th2)))
    return Model.from_expressions(
        "dip", x, F, ca.vertcat(dpos, dth1, dth2, z), p, z=z, alg=euler_lagrange,
        state_names=["pos", "theta1", "theta2", "dpos", "dtheta1", "dtheta2"],
        control_names=["force"], param_names=["m1", "m2"], p_nominal=[0.2, 0.2],
        algebraic_names=["ddpos", "ddtheta1", "ddtheta2"], u_lb=[-4.0], u_ub=[4.0])
    # --- end problem ---


def energies(x: ca.SX, p: ca.SX) -> tuple[ca.SX, ca.SX]:
    """do-mpc's E_kin, E_pot (J) of the states x (6,) and masses p (2,)."""
    # --- problem ---
    _, th1, th2, dpos, dth1, dth2 = ca.vertsplit(x)
    m1, m2 = p[0], p[1]
    E_kin = (M0 * dpos**2 / 2
             + m1 / 2 * ((dpos + l1 * dth1 * ca.cos(th1))**2 + (l1 * dth1 * ca.sin(th1))**2)
             + J1 / 2 * dth1**2
             + m2 / 2 * ((dpos + L1 * dth1 * ca.cos(th1) + l2 * dth2 * ca.cos(th2))**2
                         + (L1 * dth1 * ca.sin(th1) + l2 * dth2 * ca.sin(th2))**2)
             + J2 / 2 * dth1**2)
    E_pot = m1 * G * l1 * ca.cos(th1) + m2 * G * (L1 * ca.cos(th1) + l2 * ca.cos(th2))
    # --- end problem ---
    return E_kin, E_pot


def obstacle_distance(x: ca.SX) -> ca.SX:
    """(3,) distances (m) of the cart and the two rod tips from the obstacle, 5 % margin."""
    # --- problem ---
    pos, th1, th2 = x[0], x[1], x[2]
    nodes = [(pos, 0.0), (pos + L1 * ca.sin(th1), L1 * ca.cos(th1)),
             (pos + L1 * ca.sin(th1) + L2 * ca.sin(th2), L1 * ca.cos(th1) + L2 * ca.cos(th2))]
    return ca.vertcat(*[ca.sqrt(px**2 + (py - 0.6)**2) - 0.3 * 1.05 for px, py in nodes])
    # --- end problem ---


def swing_up() -> OCP:
    """The first step of do-mpc's swing-up MPC (set-point pos = -0.8 m over the horizon)."""
    # --- problem ---
    ocp = OCP(double_pendulum_on_cart(), N=100, T=100 * 0.04)
    E_kin, E_pot = energies(ocp.x, ocp.p)
    ocp.stage_cost(-E_pot + 10 * (ocp.state("pos") + 0.8) ** 2)
    ocp.terminal_cost(E_kin - E_pot)
    ocp.rate_cost([0.1], u_prev=[0.0])
    ocp.path_constraint(obstacle_distance(ocp.x), lb=0.0, ub=np.inf, name="obstacle")
    ocp.initial_state(X0)
    ocp.guess(x=X0, u=[0.0])          # do-mpc's set_initial_guess: x0, u = 0 at every node
    # --- end problem ---
    return ocp


def main(outdir: Path) -> dict:
    """Solve do-mpc's DIP swing-up OCP two ways, compare with do-mpc's J, plot."""
    # do-mpc's discretisation, as do-mpc states it: Radau-3 collocation, F held per step
    colloc = solve(swing_up(), Collocation(3, "radau", control="zoh"))
    # the default transcription for a DAE (multiple shooting, Radau IIA 3 stages: the same
    # polynomial per step as do-mpc's collocation, the obstacle at the nodes as do-mpc),
    # started from the collocation solution: do-mpc's discrete problem exactly
    traj = solve(swing_up(), guess=colloc)
    error = abs(traj.cost - DOMPC_J) / DOMPC_J
    excess = (colloc.cost - DOMPC_J) / DOMPC_J
    theta_final = traj.x[-1, 1:3]
    print(f"do-mpc DIP: J = {traj.cost:.9g} (do-mpc {DOMPC_J:.9g}, relative difference "
          f"{error:.1e}); Radau-3 collocation with the obstacle also at the collocation points: "
          f"J = {colloc.cost:.9g} (+{excess:.1e}); θ(4 s) = {np.round(theta_final, 4)} rad")
    print(f"validation on do-mpc's 0.04 s grid: {traj.ok} ({traj.validation.summary()})")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    figure = outdir / "dompc_dip.png"
    traj.plot(figure, title=f"do-mpc's double inverted pendulum: swing-up, J = {traj.cost:.4f}")
    return {"traj": traj, "collocation": colloc, "J": traj.cost, "do-mpc J": DOMPC_J,
            "figures": [figure],
            "checks": {"both solves converged": traj.converged and colloc.converged,
                       "do-mpc's J to 1e-6 relative": error <= SAME_OPTIMUM,
                       "collocation J above do-mpc's by < 2e-5 (obstacle at more points)":
                           0.0 <= excess <= 2e-5,
                       "both rods upright after one revolution":
                           bool(np.all(np.abs(theta_final - DOMPC_THETA_FINAL) < 0.01)),
                       "validation rejects do-mpc's grid, with a reason":
                           not traj.ok and bool(traj.validation.summary())}}


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parents[1] / "out")
