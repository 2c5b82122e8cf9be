"""Direct multiple shooting (explicit RK of any tableau, or CVODES) as a transcription."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from models.integrators import cvodes, explicit_rk_step
from models.tableaus import EXPLICIT_TABLEAUS
from ocp.errors import InvalidInputError, UnknownNameError
from ocp.polynomial import PiecewisePolynomial
from ocp.problem import OCP
from ocp.transcription.base import Transcription, _f_rows


class MultipleShooting(Transcription):
    """Direct multiple shooting: u constant on each interval, x_{k+1} = F(x_k, u_k).

    Args:
        integrator: an explicit RK method of ``models.tableaus.EXPLICIT_TABLEAUS`` (``"rk4"``
            default) or ``"cvodes"`` (adaptive; no SX expansion or FATROP then).
        substeps: RK steps per interval.
    The running cost is integrated with the same RK steps (exact h u² for u² and ZOH u).
    """

    name = "multiple_shooting"

    def __init__(self, integrator: str = "rk4", substeps: int = 1) -> None:
        if integrator != "cvodes" and integrator not in EXPLICIT_TABLEAUS:
            raise UnknownNameError(f"integrator: unknown {integrator!r}; expected 'cvodes' or "
                                   f"one of {sorted(EXPLICIT_TABLEAUS)}")
        if not isinstance(substeps, (int, np.integer)) or substeps < 1:
            raise InvalidInputError(f"substeps: expected a positive integer, got {substeps!r}")
        self.integrator = integrator
        self.substeps = int(substeps)
        self.symbolic = ca.MX if integrator == "cvodes" else ca.SX

    def __repr__(self) -> str:
        return f"MultipleShooting(integrator={self.integrator!r}, substeps={self.substeps})"

    def n_helpers(self, nx: int, nu: int) -> int:
        return nu

    def _rk(self, f: Any, L: Any, x: Any, u: Any, t: Any, h: Any, p: Any, P: Any,
            keep: bool = False) -> tuple[Any, Any, list[Any]]:
        step = explicit_rk_step(f, x, u, p, h, self.integrator, self.substeps,
                                quad=lambda xs, us, ps, ts: L(xs, us, ps, ts, P), t=t)
        return step.x_next, step.quad, step.states

    def interval(self, f: Any, L: Any, x: Any, uc: Any, v: Any, t: Any, h: Any, p: Any,
                 P: Any, nx: int, nu: int) -> tuple[Any, Any, Any, Any, Any, list[Any]]:
        u = v[:nu]
        if self.integrator == "cvodes":
            x_next, q = self._cvodes(f, L, x, u, t, h, p, P, nx, nu)
        else:
            x_next, q, _ = self._rk(f, L, x, u, t, h, p, P)
        return x_next, None, type(x)(0, 1), q, u, []

    def _cvodes(self, f: Any, L: Any, x: Any, u: Any, t: Any, h: Any, p: Any, P: Any, nx: int,
                nu: int) -> tuple[Any, Any]:
        xs = ca.SX.sym("x", nx)
        tau = ca.SX.sym("tau")
        n_par = int(p.numel() + P.numel())
        par = ca.SX.sym("par", nu + n_par + 2)
        us = par[:nu]
        ps = par[nu:nu + int(p.numel())]
        Ps = par[nu + int(p.numel()):nu + n_par]
        ts, hs = par[nu + n_par], par[nu + n_par + 1]
        dae = {"x": xs, "t": tau, "p": par, "ode": hs * f(xs, us, ps),
               "quad": hs * L(xs, us, ps, ts + tau * hs, Ps, TT=hs * self._N)}
        integ = cvodes("cvodes_step", dae, 1.0, rtol=1e-10, atol=1e-10)
        res = integ(x0=x, p=ca.vertcat(u, p, P, t, h))
        return res["xf"], res["qf"]

    def helper_bounds(self, ocp: OCP) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return ocp.u_lb, ocp.u_ub, ocp.u_scale

    def helper_guess(self, fx: Any, fu: Any, t: float, h: float) -> np.ndarray:
        return fu(np.array([t]))[0]

    def interpolants(self, ocp: OCP, t: np.ndarray, x: np.ndarray, uc: Any, v: np.ndarray,
                     p: np.ndarray) -> tuple[np.ndarray, PiecewisePolynomial, PiecewisePolynomial]:
        nu, nx, N = ocp.nu, ocp.nx, ocp.N
        u = v[:, :nu]
        m = self.substeps if self.integrator != "cvodes" else 1
        f = ocp.model.f
        if m == 1:
            d_right = _f_rows(f, x[:-1], u, p)
            d_left = _f_rows(f, x[1:], u, p)
            xdot = np.vstack([d_right, d_left[-1:]])
            xi = PiecewisePolynomial.cubic_hermite(t, x, xdot, xdot_left=d_left)
        else:
            xs = ca.SX.sym("x", nx)
            us = ca.SX.sym("u", nu)
            ps = ca.SX.sym("p", ocp.n_p)
            hs = ca.SX.sym("h")
            zero = ca.Function("zero", [xs, us, ps, ca.SX.sym("t"), ca.SX.sym("P", 0)],
                               [ca.SX(0)])
            _, _, states = self._rk(f, lambda a, b_, c, d, e: zero(a, b_, c, d, e), xs, us,
                                    ca.SX(0), hs, ps, ca.SX(0, 1))
            sub = ca.Function("sub", [xs, us, ps, hs], [ca.horzcat(*states[:-1])])
            h = np.diff(t)
            vals = sub.map(N)(x[:-1].T, u.T, np.tile(p.reshape(-1, 1), (1, N)), h.reshape(1, -1))
            arr = np.array(ca.DM(vals).full())  # (nx, N * m)
            xsub = np.vstack([arr.T.reshape(N * m, nx), x[-1:]])
            usub = np.repeat(u, m, axis=0)
            tsub = np.concatenate([t[k] + h[k] * np.arange(m) / m for k in range(N)] + [t[-1:]])
            d_right = _f_rows(f, xsub[:-1], usub, p)
            d_left = _f_rows(f, xsub[1:], usub, p)
            xdot = np.vstack([d_right, d_left[-1:]])
            xi = PiecewisePolynomial.cubic_hermite(tsub, xsub, xdot, xdot_left=d_left)
        return u, xi, PiecewisePolynomial.zoh(t, u)
