"""The one place where time stepping is written.

* ``explicit_rk_step``: any explicit Butcher tableau, SX or MX, with an optional quadrature of a
  running cost integrated by the same stages (multiple shooting needs x⁺ and ∫L dt);
* ``implicit_rk_step``: Gauss-Legendre / Radau IIA stages solved by a CasADi rootfinder inside
  a Function (for stiff models, in simulation and shooting), and ``implicit_rk_equations``:
  the same stage equations with the stage variables left free (for an NLP);
* ``semi_implicit_euler_step``: symplectic Euler for x = (q, v);
* ``cvodes`` / ``idas``: the only callers of ``casadi.integrator`` in the toolbox.

Every stepping function here takes ``f(x, u, p) -> ẋ`` (a CasADi Function or any callable on
CasADi expressions), the state x (nx), control u (nu, held over the step), parameters p and the
step h in s. A failure of CVODES, IDAS or a rootfinder at evaluation raises ``SimulationError``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from models.tableaus import ButcherTableau, tableau
from solvers.checks import is_symbolic
from solvers.errors import InvalidInputError, SimulationError
from solvers.names import casadi_identifier

Dynamics = Callable[[Any, Any, Any], Any]
"""f(x, u, p) -> ẋ on CasADi expressions."""

Quadrature = Callable[[Any, Any, Any, Any], Any]
"""L(x, u, p, t) -> running cost (scalar or column) on CasADi expressions."""


class GuardedFunction(ca.Function):
    """A CasADi Function whose numeric evaluation turns a solver failure (CVODES, IDAS, a
    rootfinder) into ``SimulationError``; symbolic calls and everything else are unchanged."""

    def __init__(self, fn: ca.Function, what: str = "") -> None:
        super().__init__(fn)
        self._what = what or fn.name()

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return self._guarded(super().__call__, args, kwargs)

    def call(self, *args: Any, **kwargs: Any) -> Any:
        """As ``casadi.Function.call``, with the failure translated as in ``__call__``."""
        return self._guarded(super().call, args, kwargs)

    def _guarded(self, evaluate: Callable[..., Any], args: tuple[Any, ...],
                 kwargs: dict[str, Any]) -> Any:
        """``evaluate(*args, **kwargs)`` with a solver failure as the toolbox's error."""
        try:
            return evaluate(*args, **kwargs)
        except SimulationError:
            raise
        except RuntimeError as exc:
            if _any_symbolic(args, kwargs):
                raise InvalidInputError(f"{self._what}: cannot be called with these symbols: "
                                        f"{_last_line(exc)}") from None
            raise SimulationError(f"{self._what}: the integration failed: "
                                  f"{_last_line(exc)}") from None


def _any_symbolic(*values: Any) -> bool:
    for v in values:
        if isinstance(v, Mapping):
            if _any_symbolic(*v.values()):
                return True
        elif isinstance(v, (list, tuple)):
            if _any_symbolic(*v):
                return True
        elif is_symbolic(v):
            return True
    return False


def _last_line(exc: BaseException) -> str:
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    return lines[-1] if lines else type(exc).__name__


def guard(fn: ca.Function, what: str = "") -> GuardedFunction:
    """``fn`` as a ``GuardedFunction`` (wrap any Function that embeds an integrator)."""
    return fn if isinstance(fn, GuardedFunction) else GuardedFunction(fn, what)


# ---------------------------------------------------------------------- explicit RK
class Step(NamedTuple):
    """Result of a symbolic step: the end state (nx), the integrated quadrature (0 when none
    was asked) and the states at the start of every substep plus the end, substeps + 1."""

    x_next: Any
    quad: Any
    states: list[Any]


def _check_substeps(substeps: Any) -> int:
    if not isinstance(substeps, (int, np.integer)) or isinstance(substeps, bool) \
            or substeps < 1:
        raise InvalidInputError(f"substeps: expected an integer >= 1, got {substeps!r}")
    return int(substeps)


def explicit_rk_step(f: Dynamics, x: Any, u: Any, p: Any, h: Any,
                     method: str | ButcherTableau = "rk4", substeps: int = 1,
                     quad: Quadrature | None = None, t: Any = 0.0) -> Step:
    """``substeps`` explicit RK steps of ``h / substeps`` from ``x`` at time ``t`` (s).

    ``quad(x, u, p, t)``, when given, is integrated by the same stages and weights
    (∫_t^{t+h} L dt in the units of L times s). Symbols in, symbols out (SX or MX).
    """
    tab = tableau(method)
    if not tab.explicit:
        raise InvalidInputError(f"explicit_rk_step: {tab.name!r} is implicit; use "
                                "implicit_rk_step")
    m = _check_substeps(substeps)
    step = h / m
    xk, q = x, 0
    states = [x]
    for j in range(m):
        tj = t + j * step
        ks: list[Any] = []
        ls: list[Any] = []
        for row, ci in zip(tab.A, tab.c):
            xs = xk
            for aij, kj in zip(row, ks):
                if aij != 0.0:
                    xs = xs + step * aij * kj
            ks.append(f(xs, u, p))
            if quad is not None:
                ls.append(quad(xs, u, p, tj + ci * step))
        xk = xk + step * sum(bi * ki for bi, ki in zip(tab.b, ks) if bi != 0.0)
        if quad is not None:
            q = q + step * sum(bi * li for bi, li in zip(tab.b, ls) if bi != 0.0)
        states.append(xk)
    return Step(xk, q, states)


# ---------------------------------------------------------------------- implicit RK
class ImplicitStages(NamedTuple):
    """Stage equations of one implicit RK step for an NLP.

    Attributes:
        stages: the stage variables, (nx * s + nz * s) column (k_1; ...; k_s; z_1; ...; z_s):
            the stage derivatives, then (for a DAE) the algebraic states at the stages.
        residual: [k_i - f(X_i, (z_i,) u, p); (alg(X_i, z_i, u, p))]: zero at a consistent
            step, same size as ``stages``.
        x_next: x + h Σ b_i k_i, (nx).
        quad: h Σ b_i L(X_i, u, p, t + c_i h), or 0 when no quadrature was given.
        stage_states: the stage states X_i = x + h Σ_j a_ij k_j, s columns (nx).
    """

    stages: Any
    residual: Any
    x_next: Any
    quad: Any
    stage_states: list[Any]


def implicit_rk_equations(f: Any, x: Any, u: Any, p: Any, h: Any,
                          method: str | ButcherTableau = "radau3", stages: Any = None,
                          quad: Quadrature | None = None, t: Any = 0.0, *,
                          alg: Any = None, nz: int = 0) -> ImplicitStages:
    """The stage equations of one implicit RK step, with the stage variables free.

    ``f(x, u, p) -> ẋ``; for a semi-explicit index-1 DAE (``alg`` given, ``nz`` algebraic
    states) ``f(x, z, u, p) -> ẋ`` and ``alg(x, z, u, p) -> 0`` (nz), imposed at every stage
    (with Radau IIA the last stage is the step's end, so x⁺ is consistent).
    ``stages``: the variables (nx * s + nz * s); fresh symbols of x's type when None. Add
    ``residual == 0`` to an NLP as equality constraints and use ``x_next`` as the step's end.
    """
    tab = tableau(method)
    nx, s = int(x.numel()), tab.stages
    nz = int(nz) if alg is not None else 0
    n = (nx + nz) * s
    if stages is None:
        stages = type(x).sym("K", n) if is_symbolic(x) else ca.SX.sym("K", n)
    if int(stages.numel()) != n:
        raise InvalidInputError(f"stages: expected {n} entries ((nx + nz) * s), "
                                f"got {int(stages.numel())}")
    ks = [stages[i * nx:(i + 1) * nx] for i in range(s)]
    zs = [stages[nx * s + i * nz:nx * s + (i + 1) * nz] for i in range(s)]
    res, algs, q, xs = [], [], 0, []
    for i in range(s):
        xi = x + h * sum(aij * kj for aij, kj in zip(tab.A[i], ks) if aij != 0.0)
        xs.append(xi)
        if alg is None:
            res.append(ks[i] - f(xi, u, p))
        else:
            res.append(ks[i] - f(xi, zs[i], u, p))
            algs.append(alg(xi, zs[i], u, p))
        if quad is not None:
            q = q + h * tab.b[i] * quad(xi, u, p, t + tab.c[i] * h)
    x_next = x + h * sum(bi * ki for bi, ki in zip(tab.b, ks) if bi != 0.0)
    return ImplicitStages(stages, ca.vertcat(*res, *algs), x_next, q, xs)


def newton_iterations(residual: Any, w: Any, w0: Any, iterations: int) -> Any:
    """``iterations`` simplified Newton steps on residual(w) = 0 from ``w0``, unrolled as an
    expression (SX or MX: no rootfinder, so it expands and differentiates like any
    expression): w ← w - J(w0)⁻¹ r(w), the Jacobian at the start inverted once. Exact after
    one step when the residual is affine in w; linear convergence otherwise, at a rate of
    the Jacobian's change over the step (O(h) for RK stage equations)."""
    jac_inv = ca.inv(ca.substitute(ca.jacobian(residual, w), w, w0))
    wk = w0
    for _ in range(int(iterations)):
        wk = wk - ca.mtimes(jac_inv, ca.substitute(residual, w, wk))
    return wk


def implicit_rk_newton_step(f: Any, x: Any, u: Any, p: Any, h: Any,
                            method: str | ButcherTableau = "radau3", substeps: int = 1,
                            iterations: int = 4, quad: Quadrature | None = None,
                            t: Any = 0.0, *, alg: Any = None, nz: int = 0,
                            z_guess: Any = None) -> Step:
    """``substeps`` implicit RK steps whose stage equations are solved by ``iterations``
    unrolled simplified Newton steps (``newton_iterations``) from k_i = f(x) (and z_i =
    ``z_guess``):
    an explicit expression of (x, u, p, h), as acados' IRK with a fixed Newton count.
    Arguments as ``implicit_rk_equations``; returns the ``Step`` (x⁺, quadrature, substep
    states)."""
    tab = tableau(method)
    m = _check_substeps(substeps)
    step = h / m
    nz = int(nz) if alg is not None else 0
    zg = ca.DM.zeros(nz) if z_guess is None else ca.DM(z_guess)
    xk, q, states = x, 0, [x]
    for j in range(m):
        eq = implicit_rk_equations(f, xk, u, p, step, tab, None, None, alg=alg, nz=nz)
        if alg is None:
            k0 = ca.repmat(f(xk, u, p), tab.stages, 1)
        else:
            k0 = ca.vertcat(ca.repmat(f(xk, zg, u, p), tab.stages, 1),
                            ca.repmat(zg, tab.stages, 1))
        w = newton_iterations(eq.residual, eq.stages, k0, iterations)
        if quad is not None:      # L at the solved stage states (expressions of x, u, p)
            tj = t + j * step
            for bi, ci, xi in zip(tab.b, tab.c, eq.stage_states):
                q = q + step * bi * quad(ca.substitute(xi, eq.stages, w), u, p, tj + ci * step)
        xk = ca.substitute(eq.x_next, eq.stages, w)
        states.append(xk)
    return Step(xk, q, states)


def implicit_step_function(f: Any, nx: int, nu: int, n_p: int,
                           method: str | ButcherTableau = "radau3", substeps: int = 1, *,
                           solver: str = "newton", tol: float = 1e-12, max_iter: int = 50,
                           name: str = "implicit_rk", alg: Any = None, nz: int = 0,
                           z_guess: Any = None) -> GuardedFunction:
    """``F(x, u, p, h) -> x_next``: ``substeps`` implicit RK steps whose stage equations are
    solved by the rootfinder ``solver`` ("newton" or "kinsol") to ``tol`` (in units of ẋ).

    For a DAE (``alg`` given, ``nz`` algebraic states) ``f(x, z, u, p)`` and the algebraic
    states at the stages are solved with the stages (guess ``z_guess``, default 0). The
    stage guess is ẋ at the step start. Non-convergence raises ``SimulationError``.
    """
    tab = tableau(method)
    if solver not in ("newton", "kinsol"):
        raise InvalidInputError(f"solver: expected 'newton' or 'kinsol', got {solver!r}")
    m = _check_substeps(substeps)
    s = tab.stages
    nz = int(nz) if alg is not None else 0
    zg = ca.DM.zeros(nz) if z_guess is None else ca.DM(z_guess)
    xs, us, ps, hs = ca.SX.sym("x", nx), ca.SX.sym("u", nu), ca.SX.sym("p", n_p), ca.SX.sym("h")
    eq = implicit_rk_equations(f, xs, us, ps, hs, tab, alg=alg, nz=nz)
    base = casadi_identifier(name)
    g = ca.Function(f"{base}_stages", [eq.stages, ca.vertcat(xs, us, ps, hs)], [eq.residual])
    opts: dict[str, Any] = {"error_on_fail": True}
    if solver == "newton":
        opts.update({"abstol": tol, "abstolStep": tol * 1e-2, "max_iter": max_iter})
    else:
        opts.update({"abstol": tol, "max_iter": max_iter})
    rf = ca.rootfinder(f"{base}_{solver}", solver, g, opts)
    step_end = ca.Function(f"{base}_end", [eq.stages, xs, hs], [eq.x_next])
    xm, um, pm, hm = ca.MX.sym("x", nx), ca.MX.sym("u", nu), ca.MX.sym("p", n_p), ca.MX.sym("h")
    xk, dt = xm, hm / m
    for _ in range(m):
        if alg is None:
            k0 = ca.repmat(f(xk, um, pm), s, 1)
        else:
            k0 = ca.vertcat(ca.repmat(f(xk, zg, um, pm), s, 1), ca.repmat(zg, s, 1))
        k = rf(k0, ca.vertcat(xk, um, pm, dt))
        xk = step_end(k, xk, dt)
    fn = ca.Function(f"{base}_step", [xm, um, pm, hm], [xk], ["x", "u", "p", "dt"], ["x_next"])
    return guard(fn, f"{name} ({tab.name}, {solver})")


def implicit_rk_step(f: Dynamics, x: Any, u: Any, p: Any, h: Any,
                     method: str | ButcherTableau = "radau3", substeps: int = 1, *,
                     solver: str = "newton", tol: float = 1e-12) -> Any:
    """x after ``substeps`` implicit RK steps of ``h / substeps`` (stage equations solved by a
    rootfinder). x, u, p, h: MX symbols or numbers (not SX: a rootfinder has no SX form)."""
    if any(isinstance(v, ca.SX) for v in (x, u, p, h)):
        raise InvalidInputError("implicit_rk_step: give MX symbols or numbers (a rootfinder "
                                "cannot be expanded to SX); use implicit_rk_equations in SX")
    xc, uc, pc = (ca.MX(v) if isinstance(v, ca.MX) else ca.DM(v) for v in (x, u, p))
    fn = implicit_step_function(f, int(xc.numel()), int(uc.numel()), int(pc.numel()), method,
                                substeps, solver=solver, tol=tol)
    return fn(xc, uc, pc, h)


# ---------------------------------------------------------------------- symplectic Euler
def semi_implicit_euler_step(f: Dynamics, x: Any, u: Any, p: Any, h: Any, n_q: int,
                             substeps: int = 1) -> Any:
    """Symplectic (semi-implicit) Euler for x = (q, v), q the first ``n_q`` entries:
    v⁺ = v + h · f_v(q, v, u),  q⁺ = q + h · f_q(q, v⁺, u) (= q + h v⁺ when q̇ = v).

    Energy stays bounded (error O(h)) on Hamiltonian systems, where explicit Euler's grows.
    """
    nx = int(x.numel())
    if not isinstance(n_q, int) or isinstance(n_q, bool) or not 0 < n_q < nx:
        raise InvalidInputError(f"n_q: expected an integer in 1..{nx - 1} (nx = {nx}), "
                                f"got {n_q!r}")
    m = _check_substeps(substeps)
    step = h / m
    xk = x
    for _ in range(m):
        q, v = xk[:n_q], xk[n_q:]
        v_next = v + step * f(xk, u, p)[n_q:]
        q_next = q + step * f(ca.vertcat(q, v_next), u, p)[:n_q]
        xk = ca.vertcat(q_next, v_next)
    return xk


# ---------------------------------------------------------------------- SUNDIALS
_DAE_KEYS = ("x", "z", "p", "t", "u", "ode", "alg", "quad")


def _sundials(plugin: str, name: str, dae: Mapping[str, Any], grid: Any, t0: float,
              rtol: float, atol: float, max_num_steps: int | None,
              options: Mapping[str, Any] | None) -> GuardedFunction:
    unknown = sorted(set(dae) - set(_DAE_KEYS))
    if unknown:
        raise InvalidInputError(f"dae: unknown keys {unknown}; expected some of {_DAE_KEYS}")
    if "x" not in dae or "ode" not in dae:
        raise InvalidInputError("dae: expected at least 'x' and 'ode'")
    for tol, what in ((rtol, "rtol"), (atol, "atol")):
        if not isinstance(tol, (int, float)) or not 0 < tol < 1:
            raise InvalidInputError(f"{what}: expected a tolerance in (0, 1), got {tol!r}")
    opts: dict[str, Any] = {"abstol": float(atol), "reltol": float(rtol)}
    if max_num_steps is not None:
        opts["max_num_steps"] = int(max_num_steps)
    opts.update(options or {})
    out = [float(v) for v in grid] if isinstance(grid, (list, tuple)) else float(grid)
    try:
        integ = ca.integrator(casadi_identifier(name), plugin, dict(dae), float(t0), out, opts)
    except RuntimeError as exc:
        raise InvalidInputError(f"{name}: CasADi refused the {plugin} integrator: "
                                f"{_last_line(exc)}") from None
    return guard(integ, f"{name} ({plugin})")


def cvodes(name: str, dae: Mapping[str, Any], grid: Any = 1.0, *, t0: float = 0.0,
           rtol: float = 1e-10, atol: float = 1e-10, max_num_steps: int | None = None,
           options: Mapping[str, Any] | None = None) -> GuardedFunction:
    """CVODES (adaptive BDF/Adams) for the ODE ``dae`` = {"x", "p", "t", "ode", "quad"}.

    ``grid``: the end time, or a list of output times (then ``xf`` is (nx, len(grid))), in
    the units of the DAE's time (often s, or 1 when time is scaled to [0, 1]).
    ``rtol``/``atol``: relative / absolute local error tolerances (atol in state units).
    Returns the integrator Function (x0, p, ... -> xf, qf, ...); its failure at a numeric
    evaluation raises ``SimulationError``.
    """
    if "z" in dae or "alg" in dae:
        raise InvalidInputError(f"{name}: algebraic states need idas, not cvodes")
    return _sundials("cvodes", name, dae, grid, t0, rtol, atol, max_num_steps, options)


IDAS_Z0_OFFSET = 1e-6
"""Relative and absolute offset of the algebraic states' guess z0 before IDACalcIC (``idas``)."""


def idas(name: str, dae: Mapping[str, Any], grid: Any = 1.0, *, t0: float = 0.0,
         rtol: float = 1e-10, atol: float = 1e-10, max_num_steps: int | None = None,
         options: Mapping[str, Any] | None = None) -> GuardedFunction:
    """IDAS for the semi-explicit index-1 DAE ẋ = ode(x, z, u, p), 0 = alg(x, z, u, p).

    ``dae`` = {"x", "z", "p", "t", "ode", "alg", "quad"}; z0 given at the call is the guess of
    the algebraic states, made consistent by IDAS before the first step. Arguments as for
    ``cvodes``; a failure at a numeric evaluation raises ``SimulationError``.

    z0 reaches IDAS offset by ``IDAS_Z0_OFFSET`` (relative, and absolute): IDACalcIC fails
    with IDA_LINESEARCH_FAIL when it starts from an already consistent z whose residual sits
    just above its tolerance at roundoff (its Newton step is then below SUNDIALS' step
    tolerance), which the toolbox's callers hit because they pass z solved to 1e-12 (do-mpc's
    double-pendulum DAE, 1 of 100 segments); from the offset IDAS converges in one step.
    """
    if "z" not in dae or "alg" not in dae:
        raise InvalidInputError(f"{name}: idas expects algebraic states 'z' and equations "
                                "'alg' (use cvodes for an ODE)")
    if int(dae["z"].numel()) != int(dae["alg"].numel()):
        raise InvalidInputError(f"{name}: expected as many algebraic equations as algebraic "
                                f"states ({int(dae['z'].numel())}), got "
                                f"{int(dae['alg'].numel())}")
    integ = _sundials("idas", name, dae, grid, t0, rtol, atol, max_num_steps, options)
    inputs = integ.mx_in()
    z0 = integ.index_in("z0")
    offset = list(inputs)
    offset[z0] = inputs[z0] * (1.0 + IDAS_Z0_OFFSET) + IDAS_Z0_OFFSET
    shifted = ca.Function(integ.name(), inputs, integ.call(offset), integ.name_in(),
                          integ.name_out())
    return guard(shifted, f"{name} (idas)")
