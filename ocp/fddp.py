"""FDDP for an OCP: ``solve(problem, solver="fddp")`` / ``OCPSolver(problem, solver="fddp")``,
and the solver ``solver="auto"`` picks for a problem stated on a discrete model without
inequality constraints (``choose_solver``).

The OCP's stages (``ocp.mpc.stages``: the transcription's one-step map F, the stage cost l
with its integrated running cost, the terminal cost m) are solved by ``solvers.fddp``, the
feasibility-driven DDP of Crocoddyl, with the costs' Gauss-Newton Hessian model
(``solvers.nlp_stages.gauss_newton_hessian``: Σ 2wₖ∇rₖ∇rₖᵀ of the least-squares part, the
exact Hessian of the rest) and no second derivatives of F.

Accepted: one phase, a fixed T, ``MultipleShooting`` with an explicit one-step map (a discrete
model, an explicit RK, ``semi_implicit_euler``, or implicit stages unrolled by
``newton_iterations``), the initial state fixed by numbers, no free model parameters, and no
inequality constraint at all: no finite state or control bound, no path or boundary
constraint besides the initial state, no soft constraint, no input-rate terms. Others raise
``InvalidInputError`` naming what is supported (``solver="auto"`` gives them to IPOPT).

Options (``OCPSolver``'s keyword arguments): ``tol`` (1e-8: the stopping test of
``solvers.fddp``, on the defects, the reduced gradient and the model's decrease),
``max_iter`` (200), ``verbose``, ``jit``, ``jit_flags``, ``use_c`` (the C backward pass;
True).

``jit=None`` (the default): the mapped stage Functions run compiled when a C compiler is
found, one iteration evaluates at least ``JIT_MIN_WORK`` SX instructions in them and the
stage holds at most ``solvers.strategy.STAGE_JIT_MAX_SIZE``. They are loaded from the disk
cache, or, the first time, run in CasADi's VM while one detached process compiles them into
the cache (``solvers.background_compile``); the solves after it has finished, in this process
or a later one, run compiled. So a first solve never waits for gcc: Crocoddyl's Kinova reach
solves in 0.5 s in the VM and 0.10 s compiled, for 0.9 s of gcc. ``jit=True`` compiles them
before the first solve, ``jit=False`` never; ``OCP_JIT`` as for IPOPT;
``stats["raw"]["jit"]`` says which. ``jit_flags``: default
``solvers.strategy.STAGE_JIT_FLAGS`` (-O0; on the Kinova reach -O1 takes 3.1 s of gcc for
a 56 ms solve).

The NLP multipliers are not computed: the ``NLPResult`` of ``OCPSolver.solve_nlp`` carries
empty ``lam_x`` / ``lam_g``, and a warm start reuses the primal point only.
"""

from __future__ import annotations

import os
from typing import Any

import casadi as ca
import numpy as np

from ocp.errors import InvalidInputError, SolverError
from ocp.mpc.inputs import stage_matrix
from ocp.mpc.stages import Stages, build_stages
from ocp.stagewise import check_options, check_supported, node_layout
from solvers.background_compile import cached, sources_compiled_or_later
from solvers.checks import boolean, integer, positive
from solvers.fddp import FDDP, FDDPFunctions, FDDPResult
from solvers.jit import compile_function, function_source, jit_available
from solvers.nlp import NLPResult
from solvers.nlp_stages import gauss_newton_hessian
from solvers.strategy import JIT_ENV, STAGE_JIT_FLAGS, STAGE_JIT_MAX_SIZE

FDDP_NAME = "fddp"
"""The ``OCPSolver`` solver name of FDDP."""
OPTIONS = ("tol", "max_iter", "jit", "jit_flags", "verbose", "use_c")
"""The options of ``solver="fddp"``."""
FDDP_ONLY = ("use_c",)
"""Those of ``OPTIONS`` that IPOPT (``solvers.nlp.NLPSolver``) does not take: left out of
``solver="auto"``'s fallback."""
WHAT = ("solver='fddp' solves single-phase OCPs with a fixed T on a multiple-shooting step, "
        "a numeric initial state and no inequality constraints (no finite bounds, path or "
        "boundary constraints)")


def unsupported(problem: Any, transcription: Any, multiphase: bool) -> str | None:
    """Why FDDP cannot take the problem (a sentence naming it), or None when it can."""
    try:
        check_supported(problem, transcription, multiphase, FDDP_NAME)
    except InvalidInputError as exc:
        return str(exc)
    if np.any(problem.p_free):
        return f"{WHAT}: got free model parameters"
    bounded = [name for name, lb, ub in (("state", problem.x_lb, problem.x_ub),
                                         ("control", problem.u_lb, problem.u_ub))
               if np.isfinite(lb).any() or np.isfinite(ub).any()]
    if bounded:
        return f"{WHAT}: got finite {' and '.join(bounded)} bounds"
    if list(problem.path):
        return f"{WHAT}: got the path constraints {[c.name for c in problem.path]}"
    if not np.isnan(problem.x_final).all():
        return f"{WHAT}: got a final state (OCP.final_state)"
    others = [c.name for c in problem.boundary if c.name != "initial_state"]
    if others:     # the numeric initial state (checked above) is the defect f_0
        return f"{WHAT}: got the boundary constraints {others}"
    return None


def choose_solver(problem: Any, transcription: Any, multiphase: bool,
                  options: Any = ()) -> str:
    """``solver="auto"``: ``"fddp"`` for a problem stated on a discrete model (the shooting
    problem is the problem: no transcription to choose) that FDDP accepts, when every option
    given is one of FDDP's (``OPTIONS``; IPOPT's options ask for IPOPT), else ``"ipopt"``."""
    discrete = not multiphase and getattr(getattr(problem, "model", None), "is_discrete",
                                          False)
    if discrete and set(options) <= set(OPTIONS) \
            and unsupported(problem, transcription, multiphase) is None:
        return FDDP_NAME
    return "ipopt"


def stage_functions(st: Stages) -> FDDPFunctions:
    """The ``FDDPFunctions`` of the stages (dense outputs, Gauss-Newton cost Hessians)."""
    nx, nu, nP = st.nxa, st.nu, st.nP
    x, u, P = ca.SX.sym("x", nx), ca.SX.sym("u", nu), ca.SX.sym("P", nP)
    z = ca.vertcat(x, u)
    f, l, m = st.F(x, u, P), st.L(x, u, P), st.M(x, P)
    dense = ca.densify
    stage = ca.Function("fddp_stage", [x, u, P], [
        dense(f), dense(ca.vec(ca.jacobian(f, x))), dense(ca.vec(ca.jacobian(f, u))),
        dense(l), dense(ca.gradient(l, z)), dense(ca.vec(gauss_newton_hessian(l, z)))])
    terminal = ca.Function("fddp_terminal", [x, P], [
        dense(m), dense(ca.gradient(m, x)), dense(ca.vec(gauss_newton_hessian(m, x)))])
    step = ca.Function("fddp_step", [x, u, P], [dense(f), dense(l)])
    return FDDPFunctions(stage, terminal, step)


JIT_MIN_WORK = 500_000
"""SX instructions of one iteration's stage evaluations (stage + rollout step, times N) from
which ``jit=None`` compiles them. Measured 2026-12-17 on Crocoddyl's examples: the double
pendulum (496 x 100) solves in 21 ms in the VM and 12 ms compiled, for about 0.25 s of gcc
on a cold cache; the Kinova reach (19,881 x 100) in 0.33 s and 0.10 s, for about 0.9 s."""


def _want_jit(jit: Any, functions: FDDPFunctions, N: int) -> bool:
    """The JIT choice of the module docstring."""
    if jit is not None:
        return boolean(jit, "jit")
    env = os.environ.get(JIT_ENV, "").strip()
    if env in ("0", "1"):
        return env == "1" and jit_available()
    size = functions.stage.n_instructions() + functions.step.n_instructions()
    return jit_available() and size * N >= JIT_MIN_WORK and size <= STAGE_JIT_MAX_SIZE


class FDDPSolver:
    """FDDP for the one phase of ``ocp_solver`` (an ``OCPSolver`` whose transcription is
    built); ``solve`` has ``NLPSolver.solve``'s interface and returns an ``NLPResult`` in the
    OCP's NLP variables (module docstring for the options)."""

    solver = FDDP_NAME

    def __init__(self, ocp_solver: Any, **options: Any) -> None:
        check_options(options, OPTIONS, FDDP_NAME)
        problem, tr = ocp_solver.problem, ocp_solver.transcriptions[0]
        why = unsupported(problem, tr, ocp_solver.multiphase)
        if why is not None:
            raise InvalidInputError(f"{why}; use solver='ipopt' (or 'auto')")
        st = build_stages(problem, reference=None, transcription=tr, input_rate=None,
                          soft_states=(), soft_constraints=())
        rows = st.first.n + st.mid.n + st.last.n
        if rows:
            raise InvalidInputError(f"{WHAT}: got {rows} constraint rows in the stages; use "
                                    "solver='ipopt' (or 'auto')")
        self.st, self.problem = st, problem
        self.layout = node_layout(ocp_solver, st.N, FDDP_NAME)
        functions = stage_functions(st)
        jit = options.get("jit")
        want = _want_jit(jit, functions, st.N)
        given = options.get("jit_flags")
        flags = STAGE_JIT_FLAGS if given is None else (given,) if isinstance(given, str) \
            else given
        if not isinstance(flags, (list, tuple)) or not all(isinstance(f, str) for f in flags):
            raise InvalidInputError(f"jit_flags: expected compiler flags (str), got {given!r}")
        flags = tuple(flags)
        self.jit = "compiled" if want else "VM"
        self._pending: tuple[list[tuple[str, str]], tuple[str, ...]] | None = None
        """(the generated sources, the flags) of libraries compiling in the background."""
        compile_fn: Any = None
        if want and jit is None:          # automatic: never wait for gcc (module docstring)
            compile_fn = self._compiled_or_vm(flags)
        elif want:
            def compile_fn(fns: list[ca.Function]) -> list[ca.Function]:
                return [compile_function(fn, flags) for fn in fns]
        self.fddp = FDDP(functions, st.N, tol=positive(options.get("tol", 1e-8), "tol"),
                         max_iter=integer(options.get("max_iter", 200), "max_iter", minimum=0),
                         verbose=boolean(options.get("verbose", False), "verbose"),
                         compile=compile_fn, use_c=boolean(options.get("use_c", True),
                                                           "use_c"))
        nlp = ocp_solver._nlp
        self._g = ca.Function("fddp_g", [nlp["x"], nlp["p"]], [nlp["g"]])

    def _compiled_or_vm(self, flags: tuple[str, ...]) -> Any:
        """The automatic JIT: the Functions' compiled copies when they are in the disk cache,
        else the Functions themselves (the VM) while one detached process compiles them
        (``solvers.background_compile``); ``self.jit`` says which."""
        def compiled(fns: list[ca.Function]) -> list[ca.Function]:
            sources = [function_source(fn) for fn in fns]     # generated once (~40 ms)
            out = sources_compiled_or_later(sources, flags)
            if any(f is None for f in out):
                self.jit = "VM (compiling into the disk cache in the background)"
                self._pending = (sources, flags)
            return [fn if c is None else c for fn, c in zip(fns, out)]
        return compiled

    def _swap_if_compiled(self) -> None:
        """Once the background compile has put every library in the cache, solve with them."""
        if self._pending is None:
            return
        ready = cached(*self._pending)
        if ready is not None:
            self.fddp.use_functions(*ready)
            self.jit, self._pending = "compiled", None

    def solve(self, w0: np.ndarray, *, p: np.ndarray, best_iterate: bool = False,
              **_ignored: Any) -> NLPResult:
        """Solve from the NLP point ``w0`` (n_w,) with the NLP parameters ``p``; the NLP's
        bounds and multiplier guesses are not read (the problem has no bounds). Raises
        ``SolverError`` unless converged or ``best_iterate``."""
        self._swap_if_compiled()
        st = self.st
        x_init = self.problem.x_initial.astype(float)
        P = stage_matrix(st, p[:st.n_p], p[st.n_p:], np.zeros((st.N + 1, 0)), x_init,
                         self.problem.t0).T
        res = self.fddp.solve(*self.layout.split(w0), x_init, P)
        return self._result(res, self.layout.join(res.x, res.u), p, best_iterate)

    def _result(self, res: FDDPResult, w: np.ndarray, p: np.ndarray,
                best_iterate: bool) -> NLPResult:
        stats = {"return_status": res.status, "success": res.success,
                 "iter_count": res.iterations, "t_wall_total": res.stats["t_wall"],
                 "stationarity": res.stationarity, "gap": res.gap, "jit": self.jit,
                 **res.stats}
        result = NLPResult(x=w, f=res.cost, g=np.asarray(self._g(w, p)).reshape(-1),
                           lam_x=np.zeros(0), lam_g=np.zeros(0), status=res.status,
                           success=res.success, converged=res.success,
                           iterations=res.iterations, solve_time=res.stats["t_wall"],
                           stats=stats)
        if res.success or best_iterate:
            return result
        hint = ("raise max_iter or give a better guess" if res.status == "max_iter" else
                "the backward pass needed more regularisation than allowed, or a value was "
                "not finite: give a better guess or use solver='ipopt'")
        raise SolverError(f"fddp did not converge ({res.status}: reduced gradient "
                          f"{res.stationarity:.2e}, largest defect {res.gap:.2e}, tol "
                          f"{self.fddp.tol:g}, after {res.iterations} iterations)",
                          status=res.status, stats=stats, hint=hint)


class AutoSolver:
    """``solver="auto"`` where it chose FDDP: FDDP first; where it does not converge, IPOPT
    (built on first need by ``fallback``, a callable returning an ``NLPSolver``) solves from
    the same start, and its result is returned with ``stats["fddp"]``, FDDP's status and
    iterations. ``last_solver`` names the solver whose result was returned."""

    solver = "auto"

    def __init__(self, fddp: FDDPSolver, fallback: Any) -> None:
        self.fddp, self._fallback = fddp, fallback
        self._ipopt: Any = None
        self.last_solver = FDDP_NAME

    def solve(self, w0: np.ndarray, *, p: np.ndarray, best_iterate: bool = False,
              **kwargs: Any) -> NLPResult:
        """``NLPSolver.solve``'s interface (module docstring of ``ocp.fddp``)."""
        first = self.fddp.solve(w0, p=p, best_iterate=True)
        if first.success:
            self.last_solver = FDDP_NAME
            return first
        if self._ipopt is None:
            self._ipopt = self._fallback()
        kwargs.pop("lam_x0", None)
        kwargs.pop("lam_g0", None)
        res = self._ipopt.solve(w0, p=p, best_iterate=best_iterate, **kwargs)
        self.last_solver = "ipopt"
        res.stats["fddp"] = {"status": first.status, "iterations": first.iterations,
                             "solve_time": first.solve_time}
        return res
