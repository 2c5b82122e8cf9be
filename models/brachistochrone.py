"""The brachistochrone as a ``Model`` (speed from energy).

A bead slides without friction along a wire in a vertical plane under gravity. Its speed is
not a state: energy conservation gives it from the drop below the start,

    v(y) = sqrt(v0² + 2 g y),
    ẋ = v sin θ,   ẏ = v cos θ,

with x horizontal (m), y the drop below the start (m, positive downwards), and the control
θ (rad) the direction of travel measured from the downward vertical (θ = π/2 horizontal).
Parameters p = (g, v0): gravity (m/s², nominal 9.81) and the speed at the start (m/s).

The classic problem starts from rest (v0 = 0), where ẋ = ẏ = 0 and ∂v/∂y is infinite at the
start, so neither an integrator nor a shooting transcription can leave y = 0 (y ≡ 0 solves the
ODE too). A small positive v0 removes the singularity; the optimum is still a cycloid, whose
cusp lies at the height where the speed would be zero, h = v0² / (2 g) above the start
(``cycloid``).

Reference: J. Bernoulli (1696); the cycloid solution as in A. E. Bryson and Y.-C. Ho,
"Applied Optimal Control", 1975, sec. 2.7 (the brachistochrone): x = R (φ - sin φ),
y = R (1 - cos φ) from the cusp, descent time sqrt(R / g) Δφ.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from models._checks import finite_scalar, positive
from models.errors import InvalidInputError
from models.model import Model

__all__ = ["Cycloid", "brachistochrone", "cycloid"]


def brachistochrone(*, g: float = 9.81, v0: float = 0.0) -> Model:
    """The brachistochrone ``Model``: x = (x, y) (m, y down), u = (theta,) (rad), p = (g, v0).

    Args:
        g: gravity, m/s² (> 0).
        v0: speed at the start (y = 0), m/s (>= 0); use v0 > 0 for simulation and
            shooting (see the module docstring).
    Returns:
        the ``Model``; bounds: y >= -v0²/(2g) (where the speed vanishes), θ in [0, π];
        ``meta["xy"] = (0, 1)`` and ``meta["y_down"] = True``.
    """
    g = positive(g, "brachistochrone: g (m/s^2)")
    v0 = positive(v0, "brachistochrone: v0 (m/s)", allow_zero=True)
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", 2)
    v = ca.sqrt(p[1] ** 2 + 2 * p[0] * x[1])
    xdot = ca.vertcat(v * ca.sin(u[0]), v * ca.cos(u[0]))
    return Model.from_expressions(
        "brachistochrone", x, u, xdot, p,
        state_names=("x", "y"), control_names=("theta",), param_names=("g", "v0"),
        state_units=("m", "m"), control_units=("rad",), param_units=("m/s^2", "m/s"),
        x_lb=[-np.inf, -v0 ** 2 / (2 * g)], x_ub=[np.inf, np.inf],
        u_lb=[0.0], u_ub=[np.pi], p_nominal=[g, v0],
        meta={"xy": (0, 1), "y_down": True, "source": "speed from energy, v = sqrt(v0^2+2gy)"})


@dataclass(frozen=True)
class Cycloid:
    """The analytic brachistochrone from (0, 0) to (x_end, y_end) (y down).

    Attributes:
        time: the minimum descent time, s.
        radius: R of the generating circle, m.
        phi_start, phi_end: the cycloid parameter at the two ends, rad.
        cusp: (x, y) of the cusp (where the speed would vanish), m.
        g: gravity, m/s².
    """

    time: float
    radius: float
    phi_start: float
    phi_end: float
    cusp: tuple[float, float]
    g: float

    def path(self, n: int = 200) -> np.ndarray:
        """(n, 2) points (x, y) of the arc from the start to the end, m."""
        phi = np.linspace(self.phi_start, self.phi_end, n)
        r = self.radius
        return np.column_stack([self.cusp[0] + r * (phi - np.sin(phi)),
                                self.cusp[1] + r * (1 - np.cos(phi))])

    def at_time(self, t: np.ndarray) -> np.ndarray:
        """(M, 2) position at times t (s) from the start (φ grows at sqrt(g / R))."""
        phi = self.phi_start + np.sqrt(self.g / self.radius) * np.asarray(t, dtype=float)
        r = self.radius
        return np.column_stack([self.cusp[0] + r * (phi - np.sin(phi)),
                                self.cusp[1] + r * (1 - np.cos(phi))])


def cycloid(x_end: float, y_end: float, *, g: float = 9.81, v0: float = 0.0) -> Cycloid:
    """Solve the cycloid through (0, 0) and (x_end, y_end) (m, y down) with start speed v0.

    The cusp is at height h = v0²/(2g) above the start; with φ_a, φ_b the parameters of the
    ends: R (1 - cos φ_a) = h, R (1 - cos φ_b) = y_end + h,
    R (φ_b - sin φ_b) - R (φ_a - sin φ_a) = x_end; time = sqrt(R/g) (φ_b - φ_a).
    Solved by Newton's method (scipy ``fsolve``) from the v0 = 0 solution.
    """
    from scipy.optimize import brentq, fsolve

    x_end = finite_scalar(x_end, "cycloid: x_end")
    y_end = finite_scalar(y_end, "cycloid: y_end")
    g = positive(g, "cycloid: g")
    v0 = positive(v0, "cycloid: v0", allow_zero=True)
    if not x_end > 0:
        raise InvalidInputError(f"cycloid: expected x_end > 0 and finite y_end, got "
                                f"({x_end}, {y_end})")
    h = v0 ** 2 / (2 * g)
    if y_end + h <= 0:
        raise InvalidInputError(f"cycloid: the end (y_end = {y_end} m) lies above the height "
                                f"where the speed vanishes (-{h:.4g} m)")
    # start from rest: (φ - sin φ) / (1 - cos φ) = x_end / y_end (monotone in φ on (0, 2π))
    ratio = x_end / max(y_end + h, 1e-12)
    phi_b = brentq(lambda f: (f - np.sin(f)) - ratio * (1 - np.cos(f)), 1e-3, 2 * np.pi - 1e-9)
    radius = (y_end + h) / (1 - np.cos(phi_b))
    phi_a = 0.0
    if h > 0:
        def res(z: np.ndarray) -> list[float]:
            r, fa, fb = z
            return [r * (1 - np.cos(fa)) - h, r * (1 - np.cos(fb)) - (y_end + h),
                    r * ((fb - np.sin(fb)) - (fa - np.sin(fa))) - x_end]
        fa0 = np.arccos(max(-1.0, 1 - h / radius))
        sol, _, _, msg = fsolve(res, [radius, fa0, phi_b], full_output=True, xtol=1e-14)
        if not (np.max(np.abs(res(sol))) < 1e-10 * max(1.0, x_end, y_end)
                and sol[0] > 0 and 0 <= sol[1] < sol[2] < 2 * np.pi):
            raise InvalidInputError(f"cycloid: no solution found ({msg})")
        radius, phi_a, phi_b = (float(v) for v in sol)
    cusp = (-radius * (phi_a - np.sin(phi_a)), -h)
    return Cycloid(float(np.sqrt(radius / g) * (phi_b - phi_a)), float(radius), float(phi_a),
                   float(phi_b), (float(cusp[0]), float(cusp[1])), float(g))
