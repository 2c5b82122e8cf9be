"""Direct multiple shooting as a transcription: explicit RK of any tableau, implicit RK
(Gauss-Legendre, Radau IIA: stiff models and DAEs), semi-implicit Euler, CVODES; and the
exact step of a discrete model."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from models.integrators import (
    cvodes,
    explicit_rk_step,
    implicit_rk_equations,
    implicit_rk_newton_step,
    semi_implicit_euler_step,
)
from models.tableaus import EXPLICIT_TABLEAUS, IMPLICIT_TABLEAUS, tableau
from ocp.errors import InvalidInputError, UnknownNameError
from ocp.polynomial import PiecewisePolynomial
from ocp.problem import OCP
from ocp.transcription.base import PhaseBlock, Transcription, _f_rows

INTEGRATORS = tuple(sorted(EXPLICIT_TABLEAUS)) + tuple(sorted(IMPLICIT_TABLEAUS)) + (
    "semi_implicit_euler", "cvodes")
"""The integrators of ``MultipleShooting`` (and of the MPC's prediction)."""


class MultipleShooting(Transcription):
    """Direct multiple shooting: u constant on each interval, x_{k+1} = F(x_k, u_k).

    Args:
        integrator: one of ``INTEGRATORS``: an explicit RK of ``models.tableaus`` (``"rk4"``
            default, euler, midpoint, heun, rk3, rk38); an implicit one (``"gauss1"``..
            ``"gauss4"``, ``"radau1"``..``"radau3"``: for stiff models, and required for a
            DAE model, whose algebraic states are then stage variables too);
            ``"semi_implicit_euler"`` (x = (q, v), n_q = ``model.position_count()``:
            ``meta["n_q"]`` or nx / 2; v⁺ = v + h a, q⁺ = q + h v⁺); or ``"cvodes"``
            (adaptive; no SX expansion or FATROP then).
        substeps: integrator steps per interval.
        newton_iterations: how the stage equations of an implicit RK are solved. None (the
            default): the stage derivatives (and algebraic states) of every substep are NLP
            variables and the stage equations NLP equality constraints, exact at the
            solution. An integer: that many simplified Newton steps (the stage Jacobian at
            the step start) unrolled in the step expression (acados' IRK with a fixed Newton
            count; exact after one step for dynamics affine in x, approximate otherwise, and
            slow to differentiate in an NLP). The MPC's Gauss-Newton prediction (which has
            no stage variables) always takes the unrolled form, with 4 steps when None.
    The running cost is integrated with the same RK stages (exact h u² for u² and ZOH u;
    semi-implicit Euler: h L at the start of each substep). A discrete model
    (``Model.discrete``) is stepped by its own F whatever the integrator: x_{k+1} =
    F(x_k, u_k, p), with the running cost dt L(x_k, u_k, t_k) (the rectangle sum).
    """

    name = "multiple_shooting"
    _model: Any = None     # the model being transcribed (set by build / stages.interval)

    def __init__(self, integrator: str = "rk4", substeps: int = 1,
                 newton_iterations: int | None = None) -> None:
        if integrator not in INTEGRATORS:
            raise UnknownNameError(f"integrator: unknown {integrator!r}; expected one of "
                                   f"{list(INTEGRATORS)}")
        if not isinstance(substeps, (int, np.integer)) or isinstance(substeps, bool) \
                or substeps < 1:
            raise InvalidInputError(f"substeps: expected a positive integer, got {substeps!r}")
        if newton_iterations is not None and (
                not isinstance(newton_iterations, (int, np.integer))
                or isinstance(newton_iterations, bool) or newton_iterations < 1):
            raise InvalidInputError(f"newton_iterations: expected None or a positive integer, "
                                    f"got {newton_iterations!r}")
        self.integrator = integrator
        self.substeps = int(substeps)
        self.newton_iterations = None if newton_iterations is None else int(newton_iterations)
        self.symbolic = ca.MX if integrator == "cvodes" else ca.SX

    def __repr__(self) -> str:
        extra = "" if self.newton_iterations is None else \
            f", newton_iterations={self.newton_iterations}"
        return (f"MultipleShooting(integrator={self.integrator!r}, substeps={self.substeps}"
                f"{extra})")

    # -- what the model needs ---------------------------------------------------------------
    @property
    def implicit(self) -> bool:
        """True for a Gauss-Legendre / Radau IIA integrator."""
        return self.integrator in IMPLICIT_TABLEAUS

    def _nz(self) -> int:
        return int(getattr(self._model, "nz", 0) or 0)

    def _discrete(self) -> bool:
        return bool(getattr(self._model, "is_discrete", False))

    def _stage_variables(self, nx: int) -> int:
        """Stage variables per interval in the NLP (implicit RK without unrolled Newton)."""
        if self._discrete() or not self.implicit or self.newton_iterations is not None:
            return 0
        return self.substeps * tableau(self.integrator).stages * (nx + self._nz())

    def check_model(self, model: Any) -> None:
        """Refuse a DAE model with an integrator that cannot carry algebraic states."""
        if getattr(model, "nz", 0) and not getattr(model, "is_discrete", False) \
                and not self.implicit:
            raise InvalidInputError(
                f"{model.name}: a DAE model (nz = {model.nz}) needs an implicit integrator in "
                f"multiple shooting, one of {sorted(IMPLICIT_TABLEAUS)} (e.g. "
                f"MultipleShooting(integrator='radau3')); got {self.integrator!r}")

    def build(self, ocp: OCP, **options: Any) -> PhaseBlock:
        """Transcribe ``ocp`` (the model decides the stage variables)."""
        self.check_model(ocp.model)
        self._model = ocp.model
        return super().build(ocp, **options)

    def n_helpers(self, nx: int, nu: int) -> int:
        return nu + self._stage_variables(nx)

    def guess(self, block: PhaseBlock, T: float | None = None, p: Any = None,
              traj: Any = None) -> np.ndarray:
        """The base guess, with this block's model deciding the stage variables."""
        self._model = block.ocp.model
        return super().guess(block, T, p, traj)

    # -- one interval -----------------------------------------------------------------------
    def interval(self, f: Any, L: Any, x: Any, uc: Any, v: Any, t: Any, h: Any, p: Any,
                 P: Any, nx: int, nu: int) -> tuple[Any, Any, Any, Any, Any, list[Any]]:
        u = v[:nu]
        if self.integrator == "cvodes" and not self._discrete():
            x_next, q = self._cvodes(f, L, x, u, t, h, p, P, nx, nu)
            return x_next, None, type(x)(0, 1), q, u, []
        x_next, q, eqs, _ = self._step(f, L, x, v, t, h, p, P, nx, nu)
        return x_next, None, eqs, q, u, []

    def _step(self, f: Any, L: Any, x: Any, v: Any, t: Any, h: Any, p: Any, P: Any, nx: int,
              nu: int) -> tuple[Any, Any, Any, list[Any]]:
        """(x_next, ∫L dt, stage equations, states at the substeps and the end) of one
        interval; v = [u; stage variables]."""
        u = v[:nu]

        def quad(xs: Any, us: Any, ps: Any, ts: Any) -> Any:
            return L(xs, us, ps, ts, P)

        none = type(x)(0, 1)
        if self._discrete():
            return f(x, u, p), h * quad(x, u, p, t), none, [x, f(x, u, p)]
        self.check_model(self._model)
        if self.integrator == "semi_implicit_euler":
            return self._semi_implicit(f, quad, x, u, t, h, p)
        if not self.implicit:
            step = explicit_rk_step(f, x, u, p, h, self.integrator, self.substeps, quad=quad,
                                    t=t)
            return step.x_next, step.quad, none, step.states
        ode, alg, nz = self._dae_parts(f)
        if self._stage_variables(nx) and int(v.numel()) > nu:
            return self._implicit_equations(ode, alg, nz, quad, x, u, v[nu:], t, h, p)
        step = implicit_rk_newton_step(ode, x, u, p, h, self.integrator, self.substeps,
                                       self.newton_iterations or 4, quad, t, alg=alg, nz=nz,
                                       z_guess=getattr(self._model, "z_guess", None))
        return step.x_next, step.quad, none, step.states

    def _dae_parts(self, f: Any) -> tuple[Any, Any, int]:
        """(ode, alg, nz): the model's DAE functions, or (f, None, 0) for an ODE."""
        nz = self._nz()
        if not nz:
            return f, None, 0
        f_dae = self._model.f_dae
        return (lambda x, z, u, p: f_dae(x, z, u, p)[0],
                lambda x, z, u, p: f_dae(x, z, u, p)[1], nz)

    def _implicit_equations(self, ode: Any, alg: Any, nz: int, quad: Any, x: Any, u: Any,
                            w: Any, t: Any, h: Any, p: Any) -> tuple[Any, Any, Any, list[Any]]:
        """Implicit RK substeps with the stage variables ``w`` free: their equations."""
        m = self.substeps
        step = h / m
        n = int(w.numel()) // m
        xk, q, eqs, states = x, 0, [], [x]
        for j in range(m):
            eq = implicit_rk_equations(ode, xk, u, p, step, self.integrator,
                                       w[j * n:(j + 1) * n], quad, t + j * step, alg=alg, nz=nz)
            eqs.append(eq.residual)
            xk, q = eq.x_next, q + eq.quad
            states.append(xk)
        return xk, q, ca.vertcat(*eqs), states

    def _semi_implicit(self, f: Any, quad: Any, x: Any, u: Any, t: Any, h: Any,
                       p: Any) -> tuple[Any, Any, Any, list[Any]]:
        n_q = self._model.position_count()
        step = h / self.substeps
        xk, q, states = x, 0, [x]
        for j in range(self.substeps):
            q = q + step * quad(xk, u, p, t + j * step)
            xk = semi_implicit_euler_step(f, xk, u, p, step, n_q)
            states.append(xk)
        return xk, q, type(x)(0, 1), states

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

    # -- bounds, guesses, decoding ----------------------------------------------------------
    def helper_bounds(self, ocp: OCP) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = self._stage_variables(ocp.nx)
        if not n:
            return ocp.u_lb, ocp.u_ub, ocp.u_scale
        s, m, nz = tableau(self.integrator).stages, self.substeps, self._nz()
        free = np.full(s * ocp.nx, np.inf)
        z_lb, z_ub = (np.tile(getattr(self._model, w), s) if nz else np.zeros(0)
                      for w in ("z_lb", "z_ub"))
        one = np.concatenate([np.tile(ocp.x_scale, s), np.ones(s * nz)])
        return (np.concatenate([ocp.u_lb] + [np.concatenate([-free, z_lb])] * m),
                np.concatenate([ocp.u_ub] + [np.concatenate([free, z_ub])] * m),
                np.concatenate([ocp.u_scale, np.tile(one, m)]))

    def helper_guess(self, fx: Any, fu: Any, t: float, h: float) -> np.ndarray:
        u0 = fu(np.array([t]))[0]
        if self._model is None or not self._stage_variables(self._model.nx):
            return u0
        s, m = tableau(self.integrator).stages, self.substeps
        ends = fx(t + h * np.arange(m + 1) / m)
        slopes = np.diff(ends, axis=0) / (h / m)          # the guess's mean ẋ per substep
        z = np.asarray(getattr(self._model, "z_guess", np.zeros(0)), dtype=float)
        parts = [u0] + [np.concatenate([np.tile(slopes[j], s), np.tile(z, s)])
                        for j in range(m)]
        return np.concatenate(parts)

    def _substep_states(self, ocp: OCP, nv: int) -> ca.Function:
        """The states at every substep start of every interval, ``(x, v, p, h)`` mapped over
        the N intervals -> (nx, N * substeps); built once per model and size (decoding a
        solution is called on every solve)."""
        key = (id(ocp.model), nv, ocp.n_p, ocp.N)
        cache: dict[tuple[int, int, int, int], tuple[Any, ca.Function]]
        cache = self.__dict__.setdefault("_substep_cache", {})
        hit = cache.get(key)
        if hit is not None and hit[0] is ocp.model:
            return hit[1]
        if len(cache) > 16:
            cache.clear()
        nx, nu = ocp.nx, ocp.nu
        xs, ps, hs = ca.SX.sym("x", nx), ca.SX.sym("p", ocp.n_p), ca.SX.sym("h")
        vs = ca.SX.sym("v", nv)

        def zero(*args: Any, **kwargs: Any) -> Any:
            return ca.SX(0)

        _, _, _, states = self._step(ocp.model.f, zero, xs, vs, ca.SX(0), hs, ps,
                                     ca.SX(0, 1), nx, nu)
        mapped = ca.Function("sub", [xs, vs, ps, hs], [ca.horzcat(*states[:-1])]).map(ocp.N)
        cache[key] = (ocp.model, mapped)
        return mapped

    def interpolants(self, ocp: OCP, t: np.ndarray, x: np.ndarray, uc: Any, v: np.ndarray,
                     p: np.ndarray) -> tuple[np.ndarray, PiecewisePolynomial, PiecewisePolynomial]:
        nu, nx, N = ocp.nu, ocp.nx, ocp.N
        u = v[:, :nu]
        if ocp.model.is_discrete:       # x exists at the samples only
            return u, PiecewisePolynomial.linear(t, x), PiecewisePolynomial.zoh(t, u)
        self._model = ocp.model
        m = self.substeps if self.integrator != "cvodes" else 1
        f = ocp.model.f
        if m == 1:
            xsub, usub, tsub = x, u, t
        else:
            h = np.diff(t)
            vals = self._substep_states(ocp, v.shape[1])(
                x[:-1].T, v.T, np.tile(p.reshape(-1, 1), (1, N)), h.reshape(1, -1))
            arr = np.array(ca.DM(vals).full())  # (nx, N * m)
            xsub = np.vstack([arr.T.reshape(N * m, nx), x[-1:]])
            usub = np.repeat(u, m, axis=0)
            tsub = np.concatenate([t[k] + h[k] * np.arange(m) / m for k in range(N)] + [t[-1:]])
        d_right = _f_rows(f, xsub[:-1], usub, p)
        d_left = _f_rows(f, xsub[1:], usub, p)
        xdot = np.vstack([d_right, d_left[-1:]])
        xi = PiecewisePolynomial.cubic_hermite(tsub, xsub, xdot, xdot_left=d_left)
        return u, xi, PiecewisePolynomial.zoh(t, u)
