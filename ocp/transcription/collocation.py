"""Collocation transcriptions: trapezoidal, Hermite-Simpson and Legendre/Radau of any degree."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ocp.errors import InvalidInputError, UnknownNameError
from ocp.polynomial import PiecewisePolynomial
from ocp.problem import OCP
from ocp.transcription.base import PhaseBlock, Transcription, _f_rows


class Trapezoidal(Transcription):
    """Trapezoidal collocation: u piecewise linear, x piecewise quadratic (Kelly 2017, §3).

    x_{k+1} = x_k + h/2 (f_k + f_{k+1}); cost h/2 (L_k + L_{k+1}).
    """

    name = "trapezoidal"
    control_on_nodes = True

    def n_helpers(self, nx: int, nu: int) -> int:
        return nu + nx  # u_{k+1}, x_{k+1} as seen from stage k

    def interval(self, f: Any, L: Any, x: Any, uc: Any, v: Any, t: Any, h: Any, p: Any,
                 P: Any, nx: int, nu: int) -> tuple[Any, Any, Any, Any, Any, list[Any]]:
        ue, xe = v[:nu], v[nu:nu + nx]
        fk, fe = f(x, uc, p), f(xe, ue, p)
        eq = xe - x - h / 2 * (fk + fe)
        cost = h / 2 * (L(x, uc, p, t, P) + L(xe, ue, p, t + h, P))
        return xe, ue, eq, cost, uc, []

    def helper_bounds(self, ocp: OCP) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = ocp.nu + ocp.nx
        return np.full(n, -np.inf), np.full(n, np.inf), np.concatenate([ocp.u_scale,
                                                                         ocp.x_scale])

    def helper_guess(self, fx: Any, fu: Any, t: float, h: float) -> np.ndarray:
        te = np.array([t + h])
        return np.concatenate([fu(te)[0], fx(te)[0]])

    def interpolants(self, ocp: OCP, t: np.ndarray, x: np.ndarray, uc: Any, v: np.ndarray,
                     p: np.ndarray) -> tuple[np.ndarray, PiecewisePolynomial, PiecewisePolynomial]:
        fk = _f_rows(ocp.model.f, x, uc, p)
        h = np.diff(t)[:, None]
        # x(t_k + s) = x_k + f_k s + (f_{k+1} - f_k) s^2 / (2 h)
        coeffs = np.stack([x[:-1], fk[:-1], (fk[1:] - fk[:-1]) / (2 * h)], axis=1)
        return uc, PiecewisePolynomial(t, coeffs), PiecewisePolynomial.linear(t, uc)


# ====================================================================== Hermite-Simpson
class HermiteSimpson(Transcription):
    """Hermite-Simpson collocation (separated form): u piecewise quadratic through u_k,
    u_{k+1/2}, u_{k+1}; x the cubic Hermite through (x_k, f_k), (x_{k+1}, f_{k+1}).

    x_m = (x_k + x_{k+1})/2 + h/8 (f_k - f_{k+1}); x_{k+1} = x_k + h/6 (f_k + 4 f_m + f_{k+1}).
    """

    name = "hermite_simpson"
    control_on_nodes = True

    def n_helpers(self, nx: int, nu: int) -> int:
        return 2 * nu + 2 * nx  # u_m, u_e, x_m, x_e

    def interval(self, f: Any, L: Any, x: Any, uc: Any, v: Any, t: Any, h: Any, p: Any,
                 P: Any, nx: int, nu: int) -> tuple[Any, Any, Any, Any, Any, list[Any]]:
        um, ue = v[:nu], v[nu:2 * nu]
        xm, xe = v[2 * nu:2 * nu + nx], v[2 * nu + nx:]
        fk, fm, fe = f(x, uc, p), f(xm, um, p), f(xe, ue, p)
        eq = ca.vertcat(xm - (x + xe) / 2 - h / 8 * (fk - fe),
                        xe - x - h / 6 * (fk + 4 * fm + fe))
        cost = h / 6 * (L(x, uc, p, t, P) + 4 * L(xm, um, p, t + h / 2, P)
                        + L(xe, ue, p, t + h, P))
        return xe, ue, eq, cost, uc, [(xm, um, t + h / 2)]

    def helper_bounds(self, ocp: OCP) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        nu, nx = ocp.nu, ocp.nx
        lb = np.concatenate([ocp.u_lb, np.full(nu, -np.inf), ocp.x_lb, np.full(nx, -np.inf)])
        ub = np.concatenate([ocp.u_ub, np.full(nu, np.inf), ocp.x_ub, np.full(nx, np.inf)])
        sc = np.concatenate([ocp.u_scale, ocp.u_scale, ocp.x_scale, ocp.x_scale])
        return lb, ub, sc

    def helper_guess(self, fx: Any, fu: Any, t: float, h: float) -> np.ndarray:
        tt = np.array([t + h / 2, t + h])
        uu, xx = fu(tt), fx(tt)
        return np.concatenate([uu[0], uu[1], xx[0], xx[1]])

    def interpolants(self, ocp: OCP, t: np.ndarray, x: np.ndarray, uc: Any, v: np.ndarray,
                     p: np.ndarray) -> tuple[np.ndarray, PiecewisePolynomial, PiecewisePolynomial]:
        nu = ocp.nu
        fk = _f_rows(ocp.model.f, x, uc, p)
        xi = PiecewisePolynomial.cubic_hermite(t, x, fk)
        um = v[:, :nu]
        vals = np.stack([uc[:-1], um, uc[1:]], axis=1)
        ui = PiecewisePolynomial.from_nodes(t, np.array([0.0, 0.5, 1.0]), vals)
        return uc, xi, ui


# ====================================================================== orthogonal collocation
class Collocation(Transcription):
    """Orthogonal collocation of ``degree`` d at Legendre or Radau points; x a Lagrange
    polynomial through x_k and the d collocation states.

    Args:
        degree: number of collocation points per interval (>= 1).
        scheme: ``"legendre"`` (Gauss) or ``"radau"`` (Radau IIA).
        control: ``"collocated"`` (the default: one control per collocation point, u the
            Lagrange polynomial through them; the scheme keeps its order, 2d for Legendre and
            2d-1 for Radau at the nodes, but control bounds hold at the collocation points
            only: on bang-bang arcs the polynomial overshoots them in between, by 30-70 %,
            which ``validate()`` reports), ``"zoh"`` (u constant on each interval, as in
            rockit: bounds hold everywhere, first-order accurate in u) or ``"auto"``
            (``"zoh"`` when the problem bounds a control, else ``"collocated"``; resolved
            when the problem is transcribed).
    Path constraints are imposed at the nodes and at the collocation points.
    """

    name = "collocation"

    def __init__(self, degree: int = 3, scheme: str = "legendre",
                 control: str = "collocated") -> None:
        if scheme not in ("legendre", "radau"):
            raise UnknownNameError(f"scheme: unknown {scheme!r}; expected 'legendre' or 'radau'")
        if control not in ("collocated", "zoh", "auto"):
            raise UnknownNameError(f"control: unknown {control!r}; expected 'auto', "
                                   "'collocated' or 'zoh'")
        if not isinstance(degree, (int, np.integer)) or degree < 1:
            raise InvalidInputError(f"degree: expected a positive integer, got {degree!r}")
        self.degree = int(degree)
        self.scheme = scheme
        self.requested_control = control
        self.control = "collocated" if control == "auto" else control
        tau = np.array([0.0] + list(ca.collocation_points(self.degree, scheme)))
        d = self.degree
        self.tau = tau
        C = np.zeros((d + 1, d + 1))
        D = np.zeros(d + 1)
        B = np.zeros(d + 1)
        for j in range(d + 1):
            poly = np.poly1d([1.0])
            for r in range(d + 1):
                if r != j:
                    poly *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
            D[j] = poly(1.0)
            dpoly = np.polyder(poly)
            for r in range(d + 1):
                C[j, r] = dpoly(tau[r])
            B[j] = np.polyint(poly)(1.0)
        self.C, self.D, self.B = C, D, B
        # weights extrapolating the collocated controls to the start of the interval
        E = np.ones(d)
        for j in range(d):
            for r in range(d):
                if r != j:
                    E[j] *= (0.0 - tau[1 + r]) / (tau[1 + j] - tau[1 + r])
        self.E = E

    def __repr__(self) -> str:
        return (f"Collocation(degree={self.degree}, scheme={self.scheme!r}, "
                f"control={self.requested_control!r})")

    def build(self, ocp: OCP, **options: Any) -> PhaseBlock:
        """Transcribe ``ocp``, first resolving ``control="auto"`` from its control bounds."""
        if self.requested_control == "auto":
            bounded = bool(np.any(np.isfinite(ocp.u_lb) | np.isfinite(ocp.u_ub)))
            self.control = "zoh" if bounded else "collocated"
        return super().build(ocp, **options)

    def _n_u(self, nu: int) -> int:
        return nu * self.degree if self.control == "collocated" else nu

    def n_helpers(self, nx: int, nu: int) -> int:
        return self._n_u(nu) + self.degree * nx

    def interval(self, f: Any, L: Any, x: Any, uc: Any, v: Any, t: Any, h: Any, p: Any,
                 P: Any, nx: int, nu: int) -> tuple[Any, Any, Any, Any, Any, list[Any]]:
        d = self.degree
        nuv = self._n_u(nu)
        if self.control == "collocated":
            us = [v[j * nu:(j + 1) * nu] for j in range(d)]
            u0 = sum(self.E[j] * us[j] for j in range(d))
        else:
            us = [v[:nu]] * d
            u0 = v[:nu]
        Z = [x] + [v[nuv + j * nx:nuv + (j + 1) * nx] for j in range(d)]
        eqs = []
        cost = 0
        points = []
        x_end = self.D[0] * x
        for j in range(1, d + 1):
            xp = sum(self.C[r, j] * Z[r] for r in range(d + 1))
            tj = t + self.tau[j] * h
            eqs.append(h * f(Z[j], us[j - 1], p) - xp)
            cost = cost + self.B[j] * h * L(Z[j], us[j - 1], p, tj, P)
            x_end = x_end + self.D[j] * Z[j]
            points.append((Z[j], us[j - 1], tj))
        return x_end, None, ca.vertcat(*eqs), cost, u0, points

    def helper_bounds(self, ocp: OCP) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        d = self.degree
        m = d if self.control == "collocated" else 1
        lb = np.concatenate([ocp.u_lb] * m + [ocp.x_lb] * d)
        ub = np.concatenate([ocp.u_ub] * m + [ocp.x_ub] * d)
        sc = np.concatenate([ocp.u_scale] * m + [ocp.x_scale] * d)
        return lb, ub, sc

    def helper_guess(self, fx: Any, fu: Any, t: float, h: float) -> np.ndarray:
        tt = t + self.tau[1:] * h
        ug = fu(tt).reshape(-1) if self.control == "collocated" else fu(np.array([t]))[0]
        return np.concatenate([ug, fx(tt).reshape(-1)])

    def interpolants(self, ocp: OCP, t: np.ndarray, x: np.ndarray, uc: Any, v: np.ndarray,
                     p: np.ndarray) -> tuple[np.ndarray, PiecewisePolynomial, PiecewisePolynomial]:
        nu, nx, N, d = ocp.nu, ocp.nx, ocp.N, self.degree
        nuv = self._n_u(nu)
        Z = v[:, nuv:].reshape(N, d, nx)
        vals = np.concatenate([x[:-1, None, :], Z], axis=1)
        xi = PiecewisePolynomial.from_nodes(t, self.tau, vals)
        if self.control == "zoh":
            u = v[:, :nu]
            return u, xi, PiecewisePolynomial.zoh(t, u)
        U = v[:, :nuv].reshape(N, d, nu)
        u = np.einsum("j,kjn->kn", self.E, U)  # the control at the start of each interval
        return u, xi, PiecewisePolynomial.from_nodes(t, self.tau[1:], U)
