"""Problems with analytic optima (or optima from an independent scipy computation)."""

from __future__ import annotations

from functools import partial

import casadi as ca
import numpy as np
from scipy.integrate import solve_bvp, solve_ivp
from scipy.linalg import solve_continuous_are
from scipy.optimize import brentq

from ocp.problem import OCP, FreeTime
from problems.base import Problem, model

G = 9.81


def double_integrator(a_max: float | None = None, v_max: float | None = None):  # noqa: ANN201
    opts = {}
    if a_max is not None:
        opts.update(u_lb=[-a_max], u_ub=[a_max])
    if v_max is not None:
        opts.update(x_lb=[-np.inf, -v_max], x_ub=[np.inf, v_max])
    return model("double_integrator", 2, 1, lambda x, u: [x[1], u[0]],
                 state_names=["s", "v"], control_names=["a"], **opts)


# ---------------------------------------------------------------------- Bryson-Denham
def bryson_denham(ell: float) -> OCP:
    """min ½∫u², ẍ = u, (x, v)(0) = (0, 1), (x, v)(1) = (0, -1), x <= ell."""
    o = OCP(double_integrator(), N=30, T=1.0)
    o.running_cost(0.5 * o.u ** 2)
    o.initial_state([0.0, 1.0])
    o.final_state([0.0, -1.0])
    o.set_bounds("s", -np.inf, ell)
    return o


def bryson_denham_optimum(ell: float) -> float:
    """Bryson & Ho (1975) §3.11: J = 4/(9 ell) for ell <= 1/6; 2 when the bound is inactive
    (ell >= 1/4)."""
    return 4.0 / (9.0 * ell) if ell <= 1 / 6 else 2.0


# ---------------------------------------------------------------------- minimum time
def min_time(d: float, a: float, x0: tuple[float, float] = (0.0, 0.0),
             v_max: float | None = None, N: int = 30) -> OCP:
    """min T, ẍ = u, |u| <= a (|v| <= v_max), from x0 to (d, 0)."""
    o = OCP(double_integrator(a, v_max), N=N, T=FreeTime(2.0, 0.05, 20.0))
    o.terminal_cost(o.T)
    o.initial_state(list(x0))
    o.final_state([d, 0.0])
    return o


def min_time_to_origin(x0: float, v0: float) -> float:
    """|u| <= 1 to the origin from (x0, v0) right of the switching curve: T = v0 +
    2 sqrt(x0 + v0²/2) (Bryson & Ho 1975, §7.3)."""
    return v0 + 2.0 * np.sqrt(x0 + 0.5 * v0 ** 2)


def trapezoid_time(d: float, v: float, a: float) -> float:
    """Rest to rest over d with |v| <= v, |a| <= a: trapezoidal (or triangular) profile."""
    return d / v + v / a if d >= v * v / a else 2.0 * np.sqrt(d / a)


# ---------------------------------------------------------------------- minimum energy
def min_energy(T: float, free_v: bool = False) -> OCP:
    """min ½∫u², ẍ = u, rest at 0 to 1 (v(T) free when free_v)."""
    o = OCP(double_integrator(), N=20, T=T)
    o.running_cost(0.5 * o.u ** 2)
    o.initial_state([0.0, 0.0])
    o.final_state([1.0, np.nan] if free_v else [1.0, 0.0])
    return o


def min_energy_integrator() -> OCP:
    """min ½∫u², ẋ = u, x: 0 -> 1 in 1 s: u = 1, J = ½."""
    m = model("integrator", 1, 1, lambda x, u: [u[0]])
    o = OCP(m, N=10, T=1.0)
    o.running_cost(0.5 * o.u ** 2)
    o.initial_state([0.0])
    o.final_state([1.0])
    return o


def min_fuel(T: float, d: float) -> OCP:
    """min ∫|u|, ẍ = u, |u| <= 1, rest to rest over d in T; u = u⁺ - u⁻, u± in [0, 1]."""
    m = model("double_integrator_pm", 2, 2, lambda x, u: [x[1], u[0] - u[1]],
              u_lb=[0.0, 0.0], u_ub=[1.0, 1.0])
    o = OCP(m, N=30, T=T)
    o.running_cost(o.u[0] + o.u[1])
    o.initial_state([0.0, 0.0])
    o.final_state([d, 0.0])
    return o


def min_fuel_optimum(T: float, d: float) -> float:
    """Bang-off-bang: t1 T - t1² = d, fuel 2 t1."""
    return float(T - np.sqrt(T * T - 4 * d))


# ---------------------------------------------------------------------- brachistochrone
def brachistochrone(xf: float, yf: float) -> OCP:
    """min T, bead from rest at the origin to (xf, yf) under gravity (Bryson & Ho §2.6)."""
    m = model("brachistochrone", 3, 1,
              lambda x, u: [x[2] * ca.sin(u[0]), -x[2] * ca.cos(u[0]), G * ca.cos(u[0])],
              state_names=["x", "y", "v"], control_names=["theta"], u_lb=[0.0], u_ub=[np.pi],
              x_lb=[-np.inf, -np.inf, 0.0], x_ub=[np.inf] * 3)   # v is a speed: v >= 0
    o = OCP(m, N=30, T=FreeTime(1.0, 0.1, 5.0))
    o.terminal_cost(o.T)
    o.initial_state([0.0, 0.0, 0.0])
    o.final_state({"x": xf, "y": yf})
    o.guess(u=[float(np.arctan2(xf, -yf))])   # heading of the straight line to the target
    return o


def cycloid_time(xf: float, yf: float) -> float:
    """T along the cycloid x = R(φ - sin φ), y = -R(1 - cos φ) through (xf, yf)."""
    phi = brentq(lambda p: (p - np.sin(p)) / (1 - np.cos(p)) - xf / -yf, 1e-6,
                 2 * np.pi - 1e-6)
    R = -yf / (1 - np.cos(phi))
    return float(phi * np.sqrt(R / G))


# ---------------------------------------------------------------------- Zermelo
def zermelo(X: float, Y: float, w: float) -> OCP:
    """min T, boat of speed 1 with heading θ (free, enters via cos / sin) in a uniform
    current w along x, from the origin to (X, Y) (Zermelo 1931; Bryson & Ho §2.7)."""
    m = model("zermelo", 2, 1, lambda x, u: [ca.cos(u[0]) + w, ca.sin(u[0])],
              state_names=["x", "y"], control_names=["heading"])
    o = OCP(m, N=20, T=FreeTime(1.0, 0.1, 10.0))
    o.terminal_cost(o.T)
    o.initial_state([0.0, 0.0])
    o.final_state([X, Y])
    o.guess(u=[float(np.arctan2(Y, X))])
    return o


def zermelo_time(X: float, Y: float, w: float) -> float:
    """Uniform current: a constant heading θ with (cos θ + w, sin θ) parallel to (X, Y)."""
    th = brentq(lambda t: np.sin(t) * X - (np.cos(t) + w) * Y, 1e-9, np.pi - 1e-9)
    return float(Y / np.sin(th)) if Y else float(X / (1 + w))


# ---------------------------------------------------------------------- LQ / LQR
def lq_scalar(T: float, a: float = 0.0) -> OCP:
    """min ½∫(x² + u²), ẋ = a x + u, x(0) = 1, x(T) free."""
    m = model("scalar", 1, 1, lambda x, u: [a * x[0] + u[0]])
    o = OCP(m, N=20, T=T)
    o.running_cost(0.5 * (o.x ** 2 + o.u ** 2))
    o.initial_state([1.0])
    return o


def riccati_scalar(T: float, a: float = 0.0) -> float:
    """½ P(0) from the Riccati ODE -Ṗ = 2 a P + 1 - P², P(T) = 0 (scipy, rtol 1e-12)."""
    sol = solve_ivp(lambda t, P: -(2 * a * P + 1 - P ** 2), (T, 0.0), [0.0], rtol=1e-12,
                    atol=1e-14)
    return float(0.5 * sol.y[0, -1])


LQR_SYSTEMS = {
    "double_integrator": (np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])),
    "oscillator": (np.array([[0.0, 1.0], [-4.0, -0.2]]), np.array([[0.0], [1.0]])),
    "chain3": (np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, -2.0, -1.5]]),
               np.array([[0.0], [0.0], [1.0]])),
}


def lqr(system: str) -> OCP:
    """min ∫(xᵀx + uᵀu) + x(T)ᵀ P x(T), P the ARE solution: J* = x0ᵀ P x0 for any T."""
    A, B = LQR_SYSTEMS[system]
    n = A.shape[0]
    P = solve_continuous_are(A, B, np.eye(n), np.eye(1))
    m = model(f"lqr_{system}", n, 1, lambda x, u: [ca.mtimes(ca.DM(A), x) +
                                                     ca.mtimes(ca.DM(B), u)])
    o = OCP(m, N=30, T=2.0)
    o.running_cost(ca.sumsqr(o.x) + ca.sumsqr(o.u))
    o.terminal_cost(ca.mtimes([o.x.T, ca.DM(P), o.x]))
    o.initial_state(np.ones(n))
    return o


def lqr_optimum(system: str) -> float:
    A, B = LQR_SYSTEMS[system]
    n = A.shape[0]
    P = solve_continuous_are(A, B, np.eye(n), np.eye(1))
    return float(np.ones(n) @ P @ np.ones(n))


def tracking_lq() -> OCP:
    """min ∫(x - sin t)² + u², ẋ = u, x(0) = 0, T = 2."""
    m = model("integrator", 1, 1, lambda x, u: [u[0]])
    o = OCP(m, N=20, T=2.0)
    o.running_cost((o.x - ca.sin(o.t)) ** 2 + o.u ** 2)
    o.initial_state([0.0])
    return o


def tracking_lq_optimum() -> float:
    """From scipy's solve_bvp of the Euler-Lagrange equations ẍ = x - sin t, x(0) = 0,
    ẋ(2) = 0, the cost by quadrature of its solution."""
    sol = solve_bvp(lambda t, y: np.vstack([y[1], y[0] - np.sin(t)]),
                    lambda ya, yb: np.array([ya[0], yb[1]]), np.linspace(0, 2, 50),
                    np.zeros((2, 50)), tol=1e-10)
    t = np.linspace(0.0, 2.0, 20001)
    x, u = sol.sol(t)
    return float(np.trapezoid((x - np.sin(t)) ** 2 + u ** 2, t))


# ---------------------------------------------------------------------- moon lander
def moon_lander(h0: float, v0: float, g: float = 1.5, u_max: float = 3.0) -> OCP:
    """Meditch (1964): min fuel ∫u, ḣ = v, v̇ = u - g, u in [0, u_max], soft landing."""
    m = model("moon_lander", 2, 1, lambda x, u: [x[1], u[0] - g], state_names=["h", "v"],
              control_names=["thrust"], u_lb=[0.0], u_ub=[u_max],
              x_lb=[0.0, -np.inf], x_ub=[np.inf, np.inf])
    o = OCP(m, N=30, T=FreeTime(4.0, 0.1, 20.0))
    o.running_cost(o.u)
    o.initial_state([h0, v0])
    o.final_state([0.0, 0.0])
    return o


def moon_lander_optimum(h0: float, v0: float, g: float = 1.5, u_max: float = 3.0) -> float:
    """Free fall for t1, then full thrust: (−v0 + g t1)² = 2 (u_max − g) h(t1)."""
    b = u_max - g

    def gap(t1: float) -> float:
        v1 = v0 - g * t1
        h1 = h0 + v0 * t1 - 0.5 * g * t1 ** 2
        return v1 ** 2 - 2 * b * h1

    t1 = brentq(gap, 0.0, 20.0)
    return float(u_max * (-(v0 - g * t1)) / b)


# ---------------------------------------------------------------------- geometry
def dubins_half_turn() -> OCP:
    """min T, unicycle ẋ = cos θ, ẏ = sin θ, θ̇ = ω, |ω| <= 1, from (0, 0, 0) to (0, 2, π):
    a half circle of radius 1, T* = π (Dubins 1957)."""
    m = model("unicycle", 3, 1, lambda x, u: [ca.cos(x[2]), ca.sin(x[2]), u[0]],
              state_names=["x", "y", "theta"], control_names=["omega"], u_lb=[-1.0],
              u_ub=[1.0])
    # T guessed as the straight-line distance at unit speed (from T = 3 IPOPT claims
    # infeasibility at a point with violation 6e-8: a false status, see the report)
    o = OCP(m, N=30, T=FreeTime(2.0, 0.5, 10.0))
    o.terminal_cost(o.T)
    o.initial_state([0.0, 0.0, 0.0])
    o.final_state([0.0, 2.0, np.pi])
    o.guess(u=[1.0])
    return o


def shortest_path() -> OCP:
    """min T at unit speed, heading free: the straight line to (3, 4), T* = 5."""
    m = model("unit_speed", 2, 1, lambda x, u: [ca.cos(u[0]), ca.sin(u[0])])
    o = OCP(m, N=10, T=FreeTime(4.0, 0.5, 10.0))
    o.terminal_cost(o.T)
    o.initial_state([0.0, 0.0])
    o.final_state([3.0, 4.0])
    return o


def dido() -> OCP:
    """max ∫₀¹ y dt, y(0) = y(1) = 0, length ∫√(1 + ẏ²) = π/2: a half circle of radius
    1/2, area π/8 (Dido's problem)."""
    m = model("dido", 2, 1, lambda x, u: [u[0], ca.sqrt(1 + u[0] ** 2)],
              state_names=["y", "length"], control_names=["slope"])
    o = OCP(m, N=40, T=1.0)
    o.running_cost(-o.x[0])
    o.initial_state([0.0, 0.0])
    o.final_state([0.0, np.pi / 2])
    s = np.linspace(0, np.pi, 41)           # a consistent start: y, its length, its slope
    y = 0.5 * np.sin(s)
    o.guess(x=np.column_stack([y, np.linspace(0, np.pi / 2, 41)]),
            u=(0.5 * np.pi * np.cos(s))[:, None])
    return o


def _neg(traj: object) -> float:
    return -float(traj.cost)  # type: ignore[attr-defined]


BH = "Bryson & Ho, Applied Optimal Control (1975)"
PROBLEMS = [
    *[Problem(f"bryson_denham_l{k}", partial(bryson_denham, 1.0 / k),
              bryson_denham_optimum(1.0 / k), 1e-3, f"{BH} §3.11 (J = 4/(9 l))")
      for k in (7, 9, 10, 12)],
    Problem("bryson_denham_inactive", partial(bryson_denham, 0.3), 2.0, 1e-3,
            f"{BH} §3.11 (bound inactive: u = -2)"),
    Problem("min_time_di_1.5_2", partial(min_time, 1.5, 2.0), 2 * np.sqrt(1.5 / 2.0), 1e-3,
            f"{BH} §7.3 (bang-bang, T = 2 sqrt(d/a))"),
    Problem("min_time_di_1_1", partial(min_time, 1.0, 1.0), 2.0, 1e-3, f"{BH} §7.3"),
    Problem("min_time_to_origin", partial(min_time, 0.0, 1.0, (1.0, 1.0)),
            min_time_to_origin(1.0, 1.0), 1e-3, f"{BH} §7.3 (T = v0 + 2 sqrt(x0 + v0²/2))"),
    Problem("min_time_to_origin_from_rest", partial(min_time, 0.0, 1.0, (2.0, 0.0)),
            min_time_to_origin(2.0, 0.0), 1e-3, f"{BH} §7.3"),
    Problem("trapezoid_profile", partial(min_time, 2.0, 1.0, v_max=1.0), trapezoid_time(2, 1, 1),
            1e-3, "toppra's 1-DoF case: T = d/v + v/a (Pham & Pham 2018)"),
    Problem("trapezoid_profile_4", partial(min_time, 4.0, 2.0, v_max=1.0),
            trapezoid_time(4, 1, 2), 1e-3, "toppra's 1-DoF case: T = d/v + v/a"),
    Problem("triangle_profile", partial(min_time, 1.0, 1.0, v_max=2.0), trapezoid_time(1, 2, 1),
            1e-3, "toppra's 1-DoF case, velocity bound inactive: T = 2 sqrt(d/a)"),
    Problem("min_energy_T1", partial(min_energy, 1.0), 6.0, 1e-3,
            "Euler-Lagrange: u = 6 - 12 t, J = 6 d²/T³"),
    Problem("min_energy_T2", partial(min_energy, 2.0), 6.0 / 8.0, 1e-3,
            "Euler-Lagrange: J = 6 d²/T³"),
    Problem("min_energy_free_v", partial(min_energy, 1.0, True), 1.5, 1e-3,
            "Euler-Lagrange, v(T) free: u = 3(1 - t), J = 3/2"),
    Problem("min_energy_integrator", min_energy_integrator, 0.5, 1e-3, "u = 1, J = 1/2"),
    Problem("min_fuel_di", partial(min_fuel, 3.0, 1.0), min_fuel_optimum(3.0, 1.0), 1e-3,
            "Athans & Falb, Optimal Control (1966) §8.5 (bang-off-bang)"),
    *[Problem(f"brachistochrone_{xf:g}_{yf:g}", partial(brachistochrone, xf, yf),
              cycloid_time(xf, yf), 1e-3, f"{BH} §2.6 (cycloid)")
      for xf, yf in ((2.0, -1.0), (1.0, -1.0), (3.0, -1.0))],
    Problem("zermelo_across", partial(zermelo, 0.0, 1.0, 0.5), zermelo_time(0.0, 1.0, 0.5),
            1e-3, "Zermelo (1931); Bryson & Ho §2.7 (uniform current: constant heading)"),
    Problem("zermelo_strong_current", partial(zermelo, 0.0, 1.0, 0.8),
            zermelo_time(0.0, 1.0, 0.8), 1e-3, "Zermelo (1931), uniform current"),
    Problem("zermelo_diagonal", partial(zermelo, 1.0, 1.0, 0.5), zermelo_time(1.0, 1.0, 0.5),
            1e-3, "Zermelo (1931), uniform current"),
    Problem("lq_scalar_T1", partial(lq_scalar, 1.0), 0.5 * np.tanh(1.0), 1e-3,
            "Riccati: J = tanh(T)/2"),
    Problem("lq_scalar_T3", partial(lq_scalar, 3.0), 0.5 * np.tanh(3.0), 1e-3,
            "Riccati: J = tanh(T)/2"),
    Problem("lq_scalar_unstable", partial(lq_scalar, 2.0, 1.0), riccati_scalar(2.0, 1.0), 1e-3,
            "Riccati ODE solved by scipy (independent)"),
    *[Problem(f"lqr_{s}", partial(lqr, s), lqr_optimum(s), 1e-3,
              "x0ᵀ P x0, P from scipy.linalg.solve_continuous_are") for s in LQR_SYSTEMS],
    Problem("tracking_lq", tracking_lq, tracking_lq_optimum(), 1e-3,
            "Euler-Lagrange BVP solved by scipy.integrate.solve_bvp"),
    *[Problem(f"moon_lander_{h0:g}_{v0:g}", partial(moon_lander, h0, v0),
              moon_lander_optimum(h0, v0), 1e-3, "Meditch (1964), bang-bang fuel optimum")
      for h0, v0 in ((10.0, -2.0), (5.0, 0.0), (20.0, -5.0))],
    Problem("dubins_half_turn", dubins_half_turn, np.pi, 1e-3, "Dubins (1957): half circle"),
    Problem("shortest_path", shortest_path, 5.0, 1e-3, "straight line"),
    Problem("dido", dido, np.pi / 8, 1e-3, "Dido's isoperimetric problem: half circle",
            value=_neg),
]
