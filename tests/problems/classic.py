"""Classic problems of the trajectory-optimisation literature and the peers' examples."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ocp.problem import OCP
from problems.base import Problem, model

G = 9.81


def orbit_raising() -> OCP:
    """Max radius after T = 3.32 of constant low thrust (Bryson & Ho 1975 §2.5, Moyer):
    r, vr, vt, mass; heading φ free (enters via sin / cos); μ = 1."""
    thrust, mdot = 0.1405, 0.0749

    def rhs(x, u):  # noqa: ANN001, ANN202
        r, vr, vt, mass = x[0], x[1], x[2], x[3]
        return [vr, vt ** 2 / r - 1 / r ** 2 + thrust * ca.sin(u[0]) / mass,
                -vr * vt / r + thrust * ca.cos(u[0]) / mass, -mdot]

    m = model("orbit_raising", 4, 1, rhs, state_names=["r", "vr", "vt", "m"],
              control_names=["phi"], x_lb=[0.5, -np.inf, -np.inf, 0.1],
              x_ub=[5.0, np.inf, np.inf, 1.0])
    o = OCP(m, N=40, T=3.32)
    o.terminal_cost(-o.x[0])
    o.initial_state([1.0, 0.0, 1.0, 1.0])
    o.boundary_constraint(o.xf[1], 0.0, 0.0)
    o.boundary_constraint(o.xf[2] - 1 / ca.sqrt(o.xf[0]), 0.0, 0.0)
    o.guess(u=[0.5])
    return o


def cartpole_p1() -> OCP:
    """Benchmark P1 of benchmarks/PROBLEMS.md (the cart-pole swing-up shipped, in variants,
    by rockit, acados and do-mpc): J* = 58.888336 reached by every peer tool."""
    mc, mp, ell = 1.0, 0.3, 0.5

    def rhs(x, u):  # noqa: ANN001, ANN202
        s, c = ca.sin(x[1]), ca.cos(x[1])
        ddq1 = (ell * mp * s * x[3] ** 2 + u[0] + mp * G * c * s) / (mc + mp * (1 - c ** 2))
        ddq2 = -(ell * mp * c * s * x[3] ** 2 + u[0] * c + (mc + mp) * G * s) / (
            ell * mc + ell * mp * (1 - c ** 2))
        return [x[2], x[3], ddq1, ddq2]

    m = model("cartpole", 4, 1, rhs, x_lb=[-2.0, -np.inf, -np.inf, -np.inf],
              x_ub=[2.0, np.inf, np.inf, np.inf], u_lb=[-20.0], u_ub=[20.0])
    o = OCP(m, N=100, T=2.0)
    o.running_cost(o.u ** 2)
    o.initial_state([0.0, 0.0, 0.0, 0.0])
    o.final_state([1.0, np.pi, 0.0, 0.0])
    o.guess(x="linear", u=[0.0])
    return o


def _final_r(traj: object) -> float:
    return float(traj.x[-1, 0])  # type: ignore[attr-defined]


PROBLEMS = [
    Problem("orbit_raising", orbit_raising, 1.5252, 1e-3,
            "Bryson & Ho (1975) §2.5: r(T) = 1.525", value=_final_r),
    Problem("cartpole_p1", cartpole_p1, 58.888336, 1e-3,
            "benchmarks/PROBLEMS.md P1 (rockit, acados, CasADi Opti agree)"),
]
