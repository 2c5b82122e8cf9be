"""Benchmark P1 (benchmarks/PROBLEMS.md): cart-pole swing-up, minimum effort.

Multiple shooting, one RK4 step per interval, N = 100, T = 2 s, the specified initial guess
(states linear from x(0) to x(T), u = 0), IPOPT with MUMPS and tol = 1e-8, other solvers with
their default tolerances. Solved in one run by

  * CasADi Opti + IPOPT, Opti + FATROP (stage-ordered variables and constraints),
  * rockit + IPOPT, rockit + FATROP (``MultipleShooting(N=100, M=1, intg='rk')``),
  * do-mpc (a ``discrete`` model whose update is the RK4 step, horizon 100),
  * this toolbox (``ocp.OCP`` + multiple shooting + ``ocp.solve``), with each solver it offers
    (``ours-riccati-sqp``: its exact-Hessian SQP on the C Riccati QP, ``ocp.sqp_riccati``, JIT),

printing per tool the objective, the NLP iterations, the median over repeats of the solver's
own wall time (``t_wall_total``, the ``solve_s`` of PROBLEMS.md) and of the wall time of the
tool's solve call, an independent feasibility check (numpy RK4 defects and bounds), and the
ratios to the fastest peer. Goal: ours <= 0.5x the fastest peer, same objective to 1e-6.

    .venv/bin/python benchmarks/ocp.py [--repeats 21] [--only opti-ipopt,ours-fatrop-jit]
                                       [--jit-peer]   # adds Opti + FATROP with JIT (slow build)

Tools are built first, then solved round-robin (one solve of each tool per round) so that
load changes on a shared machine hit every tool alike; the first solve of each tool (lazy
construction) is reported separately and kept out of the medians.
"""

from __future__ import annotations

import time

T_START = time.perf_counter()

import argparse  # noqa: E402
import io  # noqa: E402
import os  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import warnings  # noqa: E402
from collections.abc import Callable, Iterator  # noqa: E402
from contextlib import contextmanager, nullcontext, redirect_stdout  # noqa: E402
from dataclasses import dataclass, field  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

# This file is benchmarks/ocp.py: keep its folder off sys.path so that ``import ocp`` finds
# the toolbox, and reach the shared problem definitions as ``benchmarks.common``.
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
sys.path.insert(0, str(_HERE.parent))

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

from benchmarks.common import cartpole as cp  # noqa: E402

IMPORT_S = time.perf_counter() - T_START

IPOPT_OPTS, CASADI_OPTS = cp.IPOPT_OPTS, cp.CASADI_OPTS


@dataclass
class Result:
    """One tool's outcome on P1."""

    tool: str
    objective: float = float("nan")
    iterations: int = -1
    solve_s: list[float] = field(default_factory=list)  # solver's t_wall_total per repeat
    call_s: list[float] = field(default_factory=list)  # wall time of the solve call per repeat
    first_call_s: float = float("nan")  # first solve call (lazy construction included)
    build_s: float = float("nan")
    x: np.ndarray | None = None  # (N+1, 4)
    u: np.ndarray | None = None  # (N,)
    status: str = ""
    error: str = ""
    peer: bool = True
    note: str = ""

    @property
    def solve_med(self) -> float:
        return statistics.median(self.solve_s) if self.solve_s else float("nan")

    @property
    def call_med(self) -> float:
        return statistics.median(self.call_s) if self.call_s else float("nan")


@dataclass
class Tool:
    """A built tool: ``step()`` solves once from the specified guess and returns
    (solver wall time s, iterations, status); ``finish()`` returns (objective, x, u)."""

    result: Result
    step: Callable[[], tuple[float, int, str]]
    finish: Callable[[], tuple[float, np.ndarray, np.ndarray]]


def _quiet(fn: Callable[[], Any]) -> Any:
    """Run fn with its stdout (solver banners) swallowed."""
    buf = io.StringIO()
    with redirect_stdout(buf):
        return fn()


@contextmanager
def _no_fd_output() -> Iterator[None]:
    """Silence file descriptors 1 and 2 (C compiler warnings of JIT, C-level solver prints)."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        os.dup2(null.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])


def _timed(call: Callable[[], Any], res: Result) -> Any:
    t1 = time.perf_counter()
    out = _quiet(call)
    dt = time.perf_counter() - t1
    if np.isnan(res.first_call_s):
        res.first_call_s = dt
    else:
        res.call_s.append(dt)
    return out


# ------------------------------------------------------------------------------- Opti
def _opti(solver: str, jit: bool = False) -> Tool:
    res = Result(f"opti-{solver}{'-jit' if jit else ''}")
    if jit:  # not part of PROBLEMS.md: shown to separate what JIT alone gives
        res.peer = False
        res.note = "extra peer (JIT is not part of PROBLEMS.md): not used for the ratios"
    t0 = time.perf_counter()
    opti = ca.Opti()
    F = cp.rk4_function(cp.P1_H)
    xg, ug = cp.p1_guess()
    n = cp.P1_N
    xs, us = [], []
    if solver == "fatrop":
        # stage order: x_0, u_0, x_1, u_1, ..., x_N; constraints of stage k follow its gap
        for _k in range(n):
            xs.append(opti.variable(cp.NX))
            us.append(opti.variable(cp.NU))
        xs.append(opti.variable(cp.NX))
        opti.subject_to(xs[0] == cp.P1_X0)
        for k in range(n):
            opti.subject_to(xs[k + 1] == F(xs[k], us[k]))
            opti.subject_to(opti.bounded(-cp.U_MAX, us[k], cp.U_MAX))
            opti.subject_to(opti.bounded(-cp.D_MAX, xs[k][0], cp.D_MAX))
        opti.subject_to(opti.bounded(-cp.D_MAX, xs[n][0], cp.D_MAX))
        opti.subject_to(xs[n] == cp.P1_XF)
        X = ca.horzcat(*xs)
        U = ca.horzcat(*us)
    else:
        X = opti.variable(cp.NX, n + 1)
        U = opti.variable(cp.NU, n)
        opti.subject_to(X[:, 0] == cp.P1_X0)
        for k in range(n):
            opti.subject_to(X[:, k + 1] == F(X[:, k], U[:, k]))
        opti.subject_to(opti.bounded(-cp.U_MAX, U, cp.U_MAX))
        opti.subject_to(opti.bounded(-cp.D_MAX, X[0, :], cp.D_MAX))
        opti.subject_to(X[:, n] == cp.P1_XF)
    opti.minimize(cp.P1_H * ca.sumsqr(U))
    for k in range(n + 1):
        opti.set_initial(X[:, k], xg[k])
    opti.set_initial(U, ug.T)
    opts = dict(CASADI_OPTS)
    if jit:
        opts.update({"jit": True, "compiler": "shell",
                     "jit_options": {"flags": ["-O2", "-w"], "verbose": False}})
    if solver == "ipopt":
        opti.solver("ipopt", opts, dict(IPOPT_OPTS))
    else:
        opts.update({"structure_detection": "auto", "debug": False,
                     "fatrop": {"print_level": 0}})
        opti.solver("fatrop", opts)
    res.build_s = time.perf_counter() - t0
    box: dict[str, Any] = {}

    def step() -> tuple[float, int, str]:
        with _no_fd_output() if (jit and np.isnan(res.first_call_s)) else nullcontext():
            sol = _timed(opti.solve, res)  # Opti restarts from the values set by set_initial
        box["sol"] = sol
        st = sol.stats()
        return float(st["t_wall_total"]), int(st["iter_count"]), str(st["return_status"])

    def finish() -> tuple[float, np.ndarray, np.ndarray]:
        sol = box["sol"]
        return (float(sol.value(opti.f)), np.array(sol.value(X)).reshape(cp.NX, n + 1).T,
                np.array(sol.value(U)).reshape(-1))

    return Tool(res, step, finish)


# ------------------------------------------------------------------------------- rockit
def _rockit(solver: str) -> Tool:
    import rockit

    res = Result(f"rockit-{solver}")
    t0 = time.perf_counter()
    ocp = rockit.Ocp(T=cp.P1_T)
    x = ocp.state(cp.NX)
    u = ocp.control(cp.NU)
    ocp.set_der(x, cp.ode(x, u))
    ocp.add_objective(ocp.integral(u**2))
    ocp.subject_to(ocp.at_t0(x) == cp.P1_X0)
    ocp.subject_to(ocp.at_tf(x) == cp.P1_XF)
    ocp.subject_to(-cp.U_MAX <= (u <= cp.U_MAX))
    ocp.subject_to(-cp.D_MAX <= (x[0] <= cp.D_MAX))
    ocp.method(rockit.MultipleShooting(N=cp.P1_N, M=1, intg="rk"))
    # the specified guess: a linear ramp in time from x(0) to x(T), sampled on the grid
    ocp.set_initial(x, ca.DM(cp.P1_X0) + ca.DM(cp.P1_XF - cp.P1_X0) * ocp.t / cp.P1_T)
    ocp.set_initial(u, 0.0)
    opts = dict(CASADI_OPTS)
    if solver == "ipopt":
        opts["ipopt"] = dict(IPOPT_OPTS)
    else:
        opts.update({"structure_detection": "auto", "fatrop": {"print_level": 0}})
    ocp.solver(solver, opts)
    res.build_s = time.perf_counter() - t0
    box: dict[str, Any] = {}

    def step() -> tuple[float, int, str]:
        sol = _timed(ocp.solve, res)
        box["sol"] = sol
        st = sol.stats
        return float(st["t_wall_total"]), int(st["iter_count"]), str(st["return_status"])

    def finish() -> tuple[float, np.ndarray, np.ndarray]:
        sol = box["sol"]
        _, xs = sol.sample(x, grid="control")
        _, us = sol.sample(u, grid="control")
        return (float(sol.value(ocp.objective)),
                np.asarray(xs, dtype=float).reshape(cp.P1_N + 1, cp.NX),
                np.asarray(us, dtype=float).reshape(-1)[: cp.P1_N])

    return Tool(res, step, finish)


# ------------------------------------------------------------------------------- do-mpc
def _dompc() -> Tool:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import do_mpc

    res = Result("do-mpc-ipopt")
    t0 = time.perf_counter()
    model = do_mpc.model.Model("discrete", "SX")
    x = model.set_variable("_x", "x", (cp.NX, 1))
    u = model.set_variable("_u", "u", (cp.NU, 1))
    model.set_rhs("x", cp.rk4_step(x, u, cp.P1_H))
    model.setup()
    mpc = do_mpc.controller.MPC(model)
    mpc.settings.n_horizon = cp.P1_N
    mpc.settings.t_step = cp.P1_H
    mpc.settings.store_full_solution = False
    mpc.settings.nlpsol_opts = {"ipopt.tol": cp.IPOPT_TOL, "ipopt.linear_solver": "mumps",
                                "ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
                                "record_time": True, "expand": True}
    mpc.set_objective(lterm=cp.P1_H * u[0] ** 2, mterm=ca.DM(0.0))
    mpc.bounds["lower", "_u", "u"] = -cp.U_MAX
    mpc.bounds["upper", "_u", "u"] = cp.U_MAX
    lb = np.array([-cp.D_MAX, -np.inf, -np.inf, -np.inf])
    mpc.bounds["lower", "_x", "x"] = lb
    mpc.bounds["upper", "_x", "x"] = -lb
    mpc.terminal_bounds["lower", "x"] = cp.P1_XF
    mpc.terminal_bounds["upper", "x"] = cp.P1_XF
    _quiet(mpc.setup)  # builds the nlpsol eagerly
    res.build_s = time.perf_counter() - t0
    xg, ug = cp.p1_guess()

    def step() -> tuple[float, int, str]:
        # do-mpc warm-starts from its last solution: put the specified guess back first
        for k in range(cp.P1_N + 1):
            mpc.opt_x_num["_x", k, 0, 0] = xg[k]
        for k in range(cp.P1_N):
            mpc.opt_x_num["_u", k, 0] = ug[k]
        mpc.flags["set_initial_guess"] = True
        _timed(lambda: mpc.make_step(cp.P1_X0.reshape(-1, 1)), res)
        st = mpc.solver_stats
        return float(st["t_wall_total"]), int(st["iter_count"]), str(st["return_status"])

    def finish() -> tuple[float, np.ndarray, np.ndarray]:
        opt = mpc.opt_x_num
        xs = np.array([np.array(opt["_x", k, 0, 0]).reshape(-1) for k in range(cp.P1_N + 1)])
        us = np.array([float(np.array(opt["_u", k, 0]).reshape(-1)[0]) for k in range(cp.P1_N)])
        return cp.p1_objective(us), xs, us

    return Tool(res, step, finish)


# ------------------------------------------------------------------------------- ours
def _ours(solver: str, jit: bool) -> Tool:
    from ocp.problem import OCP
    from ocp.solve import OCPSolver
    from ocp.transcription import MultipleShooting

    # riccati-sqp: always JIT-compiled (ocp.sqp_riccati), named without the suffix
    suffix = "-jit" if jit and solver != "riccati-sqp" else ""
    res = Result(f"ours-{solver}{suffix}", peer=False)
    t0 = time.perf_counter()
    model = cp.model()  # bounds |u| <= 20 N, |q1| <= 2 m are the model's defaults
    prob = OCP(model, N=cp.P1_N, T=cp.P1_T, name="cartpole_p1")
    prob.running_cost(prob.u[0] ** 2)
    prob.initial_state(cp.P1_X0)
    prob.final_state(cp.P1_XF)
    xg, ug = cp.p1_guess()
    prob.guess(x=xg, u=ug)
    with _no_fd_output():
        solver_obj = OCPSolver(prob, MultipleShooting("rk4", substeps=1), solver=solver, jit=jit)
    res.build_s = time.perf_counter() - t0
    box: dict[str, Any] = {}

    def step() -> tuple[float, int, str]:
        # from the OCP's guess every time; validation (on by default in solve) is timed
        # separately in finish(): the peers' solve calls do not validate
        traj = _timed(lambda: solver_obj.solve(validate=False), res)
        box["traj"] = traj
        st = traj.stats
        return float(st["solve_time"]), int(st["iterations"]), str(st["status"])

    def finish() -> tuple[float, np.ndarray, np.ndarray]:
        traj = box["traj"]
        t_val = time.perf_counter()
        rep = traj.validate()
        t_val = time.perf_counter() - t_val
        res.note = (f"validate() {1e3 * t_val:.1f} ms (not in the solve call): "
                    f"{'PASSED' if rep.ok else 'FAILED'}, max rel state deviation "
                    f"{np.nanmax(rep.max_rel_deviation):.1e}, worst violation "
                    f"{rep.worst_violation:.1e}")
        return float(traj.cost), np.array(traj.x), np.array(traj.u).reshape(-1)

    return Tool(res, step, finish)


TOOLS: dict[str, Callable[[], Tool]] = {
    "opti-ipopt": lambda: _opti("ipopt"),
    "opti-fatrop": lambda: _opti("fatrop"),
    "opti-fatrop-jit": lambda: _opti("fatrop", jit=True),
    "rockit-ipopt": lambda: _rockit("ipopt"),
    "rockit-fatrop": lambda: _rockit("fatrop"),
    "do-mpc-ipopt": _dompc,
    "ours-ipopt": lambda: _ours("ipopt", False),
    "ours-fatrop": lambda: _ours("fatrop", False),
    "ours-ipopt-jit": lambda: _ours("ipopt", True),
    "ours-fatrop-jit": lambda: _ours("fatrop", True),
    "ours-riccati-sqp": lambda: _ours("riccati-sqp", True),
}


def main(argv: list[str] | None = None) -> int:
    """Build every selected tool, solve round-robin ``repeats`` times, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=21, help="solves per tool (median)")
    parser.add_argument("--only", default="", help="comma-separated tool names")
    parser.add_argument("--jit-peer", action="store_true",
                        help="also run opti-fatrop-jit (its JIT build takes about a minute)")
    args = parser.parse_args(argv)
    names = [n for n in TOOLS if (n in args.only.split(",")) or
             (not args.only and (n != "opti-fatrop-jit" or args.jit_peer))]
    tools: list[Tool] = []
    failed: list[Result] = []
    for name in names:
        print(f"... building {name}", file=sys.stderr, flush=True)
        try:
            tools.append(TOOLS[name]())
        except Exception as exc:  # a tool that fails is reported, the others still run
            failed.append(Result(name, error=_describe(exc)))
    # round-robin, so that a change of machine load hits every tool alike; the first
    # round (lazy construction in Opti / rockit) is kept out of the medians
    for _ in range(max(2, args.repeats) + 1):
        for tool in list(tools):
            res = tool.result
            try:
                solve_s, iters, status = tool.step()
            except Exception as exc:
                res.error = _describe(exc)
                tools.remove(tool)
                failed.append(res)
                continue
            if not np.isnan(res.first_call_s) and res.call_s:
                res.solve_s.append(solve_s)
            res.iterations, res.status = iters, status
    for tool in tools:
        res = tool.result
        try:
            res.objective, res.x, res.u = tool.finish()
        except Exception as exc:
            res.error = _describe(exc)
    report([t.result for t in tools] + failed)
    return 0


def _describe(exc: Exception) -> str:
    lines = [ln for ln in str(exc).splitlines() if ln.strip()]
    return f"{type(exc).__name__}: {(lines[0] if lines else '')[:160]}"


def report(results: list[Result]) -> None:
    """Print the table and the goal verdict."""
    peers = [r for r in results if r.peer and not r.error and np.isfinite(r.solve_med)]
    fastest = min(peers, key=lambda r: r.solve_med) if peers else None
    fastest_call = min(peers, key=lambda r: r.call_med) if peers else None
    print(f"P1 cart-pole swing-up (N = {cp.P1_N}, T = {cp.P1_T} s); J* = {cp.P1_J_REF}; "
          f"import {IMPORT_S:.2f} s")
    print(f"{'tool':<16} {'objective':>12} {'|dJ|/J*':>9} {'iter':>5} {'solve ms':>9} "
          f"{'call ms':>9} {'first ms':>9} {'build ms':>9} {'defect':>8} {'viol':>8} "
          f"{'solve/best':>10} {'call/best':>9}")
    for r in results:
        if r.error:
            print(f"{r.tool:<16} FAILED: {r.error}")
            continue
        chk = cp.p1_check(r.x, r.u) if r.x is not None else {"max_defect": np.nan,
                                                              "max_bound_viol": np.nan}
        rel = abs(r.objective - cp.P1_J_REF) / cp.P1_J_REF
        ratio = r.solve_med / fastest.solve_med if fastest else float("nan")
        cratio = r.call_med / fastest_call.call_med if fastest_call else float("nan")
        print(f"{r.tool:<16} {r.objective:12.6f} {rel:9.1e} {r.iterations:5d} "
              f"{1e3 * r.solve_med:9.2f} {1e3 * r.call_med:9.2f} {1e3 * r.first_call_s:9.1f} "
              f"{1e3 * r.build_s:9.1f} {chk['max_defect']:8.1e} {chk['max_bound_viol']:8.1e} "
              f"{ratio:10.2f} {cratio:9.2f}")
    if fastest and fastest_call:
        print(f"fastest peer: {fastest.tool} (solver {1e3 * fastest.solve_med:.2f} ms); "
              f"fastest peer call: {fastest_call.tool} ({1e3 * fastest_call.call_med:.2f} ms)")
    for r in results:
        if r.note:
            print(f"note {r.tool}: {r.note}")
    for r in results:
        if r.peer or r.error or not fastest or not r.tool.startswith("ours"):
            continue
        same = abs(r.objective - fastest.objective) <= 1e-6 * abs(fastest.objective)
        ratio = r.solve_med / fastest.solve_med
        verdict = "MET" if (ratio <= 0.5 and same) else "NOT MET"
        jit_peer = [q for q in results if q.tool == "opti-fatrop-jit" and not q.error]
        extra = (f"; vs opti-fatrop-jit {r.solve_med / jit_peer[0].solve_med:.2f}x"
                 if jit_peer else "")
        print(f"goal for {r.tool}: solve {ratio:.2f}x the fastest peer (goal <= 0.5), "
              f"objective {'equal' if same else 'DIFFERENT'} to 1e-6: {verdict}{extra}")


if __name__ == "__main__":
    sys.exit(main())
