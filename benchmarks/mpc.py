"""Benchmark P2 (benchmarks/PROBLEMS.md): closed-loop MPC of the upright cart-pole,
plus a quadrotor tracking case (nx = 13, nu = 4, horizon 20).

P2 exactly: N = 20 intervals of 0.05 s, one RK4 step per interval, x_0 = x_measured,
stage cost (x - x_ref)' Q (x - x_ref) + R u², Q = diag(1, 10, 0.1, 0.1), R = 0.01, Qf = 10 Q,
|u| <= 20 N, |q1| <= 2 m at every node; 100 closed-loop steps from x(0) = (0, π - 0.2, 0, 0)
against the shared plant (``common.cartpole.Plant``: RK4, 10 substeps of 0.005 s). First
guess: every state x(0), u = 0. The peers reuse their previous primal solution unshifted,
without dual warm start, as specified; ``ocp.MPC`` warm-starts from its own plan shifted by
one period (its design). Tools, in one run:

  * this toolbox, ``ocp.MPC``: ``rti`` with DAQP, qpOASES and OSQP, each without and with
    ``jit=True``; the sparse ``rti`` with ``qp_solver="riccati"`` (the structured interior
    point); ``sqp`` (DAQP); ``nlp`` with IPOPT and with FATROP; the sparse ``rti`` with
    qrqp exported as C (``MPC.export_c``) and called through ctypes;
  * CasADi Opti + IPOPT called through ``opti.to_function`` (the reference of the goal) and
    Opti + FATROP through a Function (stage-ordered variables);
  * rockit + IPOPT (``MultipleShooting(N=20, M=1, intg='rk')``), its ``solve()`` per step
    and through ``ocp.to_function``;
  * do-mpc + IPOPT (a ``discrete`` model whose update is the RK4 step), ``make_step`` per step.

All tools of a case are built first; then each tool runs its whole closed loop in turn, and
this is repeated (``--rounds``, default 3; each run restarts from the first guess), so that
load changes on the shared machine hit every tool alike while each run keeps its caches warm
(interleaving tools step by step made a 0.15 ms step 1.8x slower). Step times of all rounds
are pooled.
Printed per tool: median and max per-step wall time of the tool's call (``step_s``), the
closed-loop cost sum_{t=0}^{99} (x_t - x_ref)' Q (x_t - x_ref) + R u_t², its deviation from
5.1857170, the final error ||x_100 - x_ref||, the fallback / failed steps and the ratios of
median step time and cost to Opti + IPOPT through a Function. Goal: median step time <= 0.06x
that of Opti + IPOPT through a Function, with the closed-loop cost within 1 %.

Quadrotor case (``tracking_ocp`` of ``examples/mpc_quadrotor_figure8.py``): the 1.5 kg Iris
with 13 states and the four rotor thrusts as inputs in [0, 7.07 N], tracking a figure-eight
given over the horizon (N = 20 stages of 0.05 s, one RK4 step each), the controller's mass
10 % high, 120 steps against a plant integrated by RK4 with 10 substeps; ours vs Opti +
IPOPT through a Function (same cost, constraints and first guess: hover at the start point,
hover thrust).

    .venv/bin/python benchmarks/mpc.py [--only rti-daqp,opti-ipopt-fn] [--no-jit]
                                       [--no-quad] [--no-p2]
"""

from __future__ import annotations

import time

T_START = time.perf_counter()

import argparse  # noqa: E402
import functools  # noqa: E402
import sys  # noqa: E402
import warnings  # noqa: E402
from collections.abc import Callable  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

# This file is benchmarks/mpc.py: keep its folder off sys.path so that ``import ocp`` finds
# the toolbox, and reach the shared problem definitions as ``benchmarks.common``.
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
sys.path.insert(0, str(_HERE.parent))

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

from benchmarks.common import cartpole as cp  # noqa: E402
from benchmarks.common.loops import (  # noqa: E402
    Loop,
    Result,
    Step,
    quiet,
    report,
    run_round_robin,
)

IMPORT_S = time.perf_counter() - T_START

IPOPT_OPTS, CASADI_OPTS = cp.IPOPT_OPTS, cp.CASADI_OPTS


def _p2_loop(res: Result, step: Step, restart: Callable[[], None]) -> Loop:
    """P2's closed loop: the shared plant, P2's stage cost and final error."""
    plant = cp.Plant()
    return Loop(res, step, cp.P2_X0, plant.step, lambda x, u, r: cp.p2_stage_cost(x, u),
                lambda x: float(np.linalg.norm(x - cp.P2_XREF)), restart=restart)


# =============================================================================== P2
def _p2_ocp() -> Any:
    """P2 as an ``ocp.OCP`` on the shared model (``common.cartpole.model``)."""
    from ocp.problem import OCP

    model = cp.model()
    ocp = OCP(model, N=cp.P2_N, T=cp.P2_N * cp.P2_DT)
    q = ca.DM(cp.P2_Q)
    e = ocp.x - ca.DM(cp.P2_XREF)
    ocp.stage_cost(ca.dot(e, q @ e) + cp.P2_R * ocp.u[0] ** 2)   # P2's plain sum over the nodes
    ef = ocp.xf - ca.DM(cp.P2_XREF)
    ocp.terminal_cost(ca.dot(ef, ca.DM(cp.P2_QF) @ ef))
    return ocp


def _ours(problem: Any, scheme: str, solver: str, qp_solver: str | None, jit: bool,
          condensing: bool | None, **extra: Any) -> tuple[Any, Result]:
    """Build ``ocp.MPC``; the result is named after what was built (scheme, solver, QP form)."""
    from ocp.mpc import MPC

    t0 = time.perf_counter()
    opts: dict[str, Any] = {"jit": jit, **extra}
    if scheme == "nlp":
        opts["solver"] = solver   # IPOPT: MUMPS, tol 1e-8 (solvers.nlp's defaults, as P2)
    else:
        if qp_solver is not None:
            opts["qp_solver"] = qp_solver
        if condensing is not None:
            opts["condensing"] = condensing
    mpc = MPC(problem, scheme=scheme, **opts)
    build = time.perf_counter() - t0
    name = f"{scheme}-{mpc.solver_name}"
    if scheme != "nlp" and hasattr(mpc, "condensing"):
        name += "-cond" if mpc.condensing else "-sparse"
    res = Result(name + ("-jit" if jit else ""), peer=False, build_s=build)
    return mpc, res


def p2_ours(scheme: str, solver: str = "ipopt", qp_solver: str | None = None,
            jit: bool = False, condensing: bool | None = None) -> Loop:
    """``ocp.MPC`` on P2."""
    mpc, res = _ours(_p2_ocp(), scheme, solver, qp_solver, jit, condensing)

    def step(x: np.ndarray, k: int, ref: Any) -> tuple[float, int, bool]:
        u = mpc.step(x, k * cp.P2_DT)
        info = mpc.last
        return float(u[0]), info.iterations, not info.fallback

    return _p2_loop(res, step, mpc.reset)


def _exported_c(problem: Any, name: str, qp_solver: str = "qrqp",
                **options: Any) -> tuple[Any, Result]:
    """``MPC.export_c`` of the sparse RTI with ``qp_solver`` (no QP fallback), compiled
    by the system C compiler (-O2) as a shared library, loaded through ctypes."""
    import ctypes
    import shutil
    import subprocess
    import tempfile

    from ocp.mpc import MPC

    t0 = time.perf_counter()
    mpc = MPC(problem, scheme="rti", qp_solver=qp_solver, qp_fallback=None, condensing=False,
              **options)
    folder = Path(tempfile.mkdtemp(prefix=f"{name}_export_"))
    mpc.export_c(folder, name=name)
    lib_path = folder / f"lib{name}.so"
    subprocess.run([shutil.which("cc") or "gcc", "-O2", "-shared", "-fPIC", "-o", str(lib_path),
                    *map(str, sorted(folder.glob(f"{name}*.c"))), "-lm"], check=True)
    lib = ctypes.CDLL(str(lib_path))
    vec = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
    getattr(lib, f"{name}_step_at").argtypes = [ctypes.c_double, vec, ctypes.c_void_p, vec]
    return lib, Result(f"rti-{qp_solver}-sparse-exported-c", peer=False,
                       build_s=time.perf_counter() - t0)


def p2_exported_c(qp_solver: str = "qrqp") -> Loop:
    """P2 by the exported C step (``_exported_c``), called through ctypes per step."""
    lib, res = _exported_c(_p2_ocp(), "p2", qp_solver)
    u = np.zeros(cp.NU)

    def step(x: np.ndarray, k: int, ref: Any) -> tuple[float, int, bool]:
        flag = lib.p2_step_at(k * cp.P2_DT, np.ascontiguousarray(x, dtype=float), None, u)
        return float(u[0]), int(lib.p2_last_iterations()), flag == 0

    lib.p2_init()
    return _p2_loop(res, step, lib.p2_init)


def _opti_p2(solver: str) -> tuple[ca.Function, float]:
    """P2 as an Opti problem wrapped by ``opti.to_function``: (x0, X guess, U guess) ->
    (X, U, success)."""
    t0 = time.perf_counter()
    opti = ca.Opti()
    F = cp.rk4_function(cp.P2_DT)
    n = cp.P2_N
    x0 = opti.parameter(cp.NX)
    q, qf = ca.DM(cp.P2_Q), ca.DM(cp.P2_QF)
    if solver == "fatrop":   # stage order: x_0, u_0, x_1, u_1, ..., x_N
        xs, us = [], []
        for _ in range(n):
            xs.append(opti.variable(cp.NX))
            us.append(opti.variable(cp.NU))
        xs.append(opti.variable(cp.NX))
        opti.subject_to(xs[0] == x0)
        for k in range(n):
            opti.subject_to(xs[k + 1] == F(xs[k], us[k]))
            opti.subject_to(opti.bounded(-cp.U_MAX, us[k], cp.U_MAX))
            opti.subject_to(opti.bounded(-cp.D_MAX, xs[k][0], cp.D_MAX))
        opti.subject_to(opti.bounded(-cp.D_MAX, xs[n][0], cp.D_MAX))
        X, U = ca.horzcat(*xs), ca.horzcat(*us)
    else:
        X = opti.variable(cp.NX, n + 1)
        U = opti.variable(cp.NU, n)
        opti.subject_to(X[:, 0] == x0)
        for k in range(n):
            opti.subject_to(X[:, k + 1] == F(X[:, k], U[:, k]))
        opti.subject_to(opti.bounded(-cp.U_MAX, U, cp.U_MAX))
        opti.subject_to(opti.bounded(-cp.D_MAX, X[0, :], cp.D_MAX))
    cost: Any = 0
    for k in range(n):
        e = X[:, k] - cp.P2_XREF
        cost += ca.dot(e, q @ e) + cp.P2_R * U[0, k] ** 2
    ef = X[:, n] - cp.P2_XREF
    opti.minimize(cost + ca.dot(ef, qf @ ef))
    if solver == "ipopt":
        opti.solver("ipopt", dict(CASADI_OPTS), dict(IPOPT_OPTS))
    else:
        opts = dict(CASADI_OPTS)
        opts.update({"structure_detection": "auto", "debug": False,
                     "fatrop": {"print_level": 0}})
        opti.solver("fatrop", opts)
    fn = opti.to_function(f"p2_{solver}", [x0, X, U], [X, U], ["x0", "X0", "U0"], ["X", "U"])
    return fn, time.perf_counter() - t0


def p2_opti_fn(solver: str) -> Loop:
    """Opti + ``solver`` called through ``opti.to_function``; previous solution unshifted."""
    res = Result(f"opti-{solver}-fn")
    fn, res.build_s = _opti_p2(solver)
    guess: dict[str, Any] = {}

    def restart() -> None:   # P2's first guess: every state x(0), u = 0
        guess["X"] = np.tile(cp.P2_X0[:, None], (1, cp.P2_N + 1))
        guess["U"] = np.zeros((1, cp.P2_N))

    def step(x: np.ndarray, k: int, ref: Any) -> tuple[float, int, bool]:
        Xs, Us = fn(x, guess["X"], guess["U"])
        guess["X"], guess["U"] = Xs, Us
        st = fn.stats()
        return float(Us[0, 0]), int(st.get("iter_count", -1)), bool(st.get("success", True))

    restart()
    return _p2_loop(res, step, restart)


def _rockit_p2() -> tuple[Any, Any, Any, Any]:
    """P2 in rockit: (ocp, x, u, x0 parameter)."""
    import rockit

    ocp = rockit.Ocp(T=cp.P2_N * cp.P2_DT)
    x = ocp.state(cp.NX)
    u = ocp.control(cp.NU)
    x0 = ocp.parameter(cp.NX)
    ocp.set_der(x, cp.ode(x, u))
    e = x - cp.P2_XREF
    q, qf = ca.DM(cp.P2_Q), ca.DM(cp.P2_QF)
    ocp.add_objective(ocp.sum(ca.dot(e, q @ e) + cp.P2_R * u[0] ** 2))
    ocp.add_objective(ocp.at_tf(ca.dot(e, qf @ e)))
    ocp.subject_to(ocp.at_t0(x) == x0)
    ocp.subject_to(-cp.U_MAX <= (u <= cp.U_MAX))
    ocp.subject_to(-cp.D_MAX <= (x[0] <= cp.D_MAX), include_last=True)
    ocp.method(rockit.MultipleShooting(N=cp.P2_N, M=1, intg="rk"))
    ocp.set_initial(x, cp.P2_X0)
    ocp.set_initial(u, 0.0)
    opts = dict(CASADI_OPTS)
    opts["ipopt"] = dict(IPOPT_OPTS)
    ocp.solver("ipopt", opts)
    return ocp, x, u, x0


def p2_rockit() -> Loop:
    """rockit + IPOPT, ``solve()`` each step; previous solution unshifted as the guess."""
    res = Result("rockit-ipopt")
    t0 = time.perf_counter()
    ocp, x, u, x0 = _rockit_p2()
    res.build_s = time.perf_counter() - t0

    def step(xm: np.ndarray, k: int, ref: Any) -> tuple[float, int, bool]:
        ocp.set_value(x0, xm)
        sol = quiet(ocp.solve)
        _, xs = sol.sample(x, grid="control")
        _, us = sol.sample(u, grid="control")
        ocp.set_initial(x, np.asarray(xs).T)
        ocp.set_initial(u, np.asarray(us).reshape(1, -1)[:, :cp.P2_N])
        st = sol.stats
        return (float(np.asarray(us).reshape(-1)[0]), int(st["iter_count"]),
                bool(st.get("success", True)))

    def restart() -> None:
        ocp.set_initial(x, cp.P2_X0)
        ocp.set_initial(u, 0.0)

    return _p2_loop(res, step, restart)


def p2_rockit_fn() -> Loop:
    """rockit + IPOPT through ``ocp.to_function`` (x0, X guess, U guess) -> (X, U)."""
    res = Result("rockit-ipopt-fn")
    t0 = time.perf_counter()
    ocp, x, u, x0 = _rockit_p2()
    ocp.set_value(x0, cp.P2_X0)   # rockit requires a value even for a Function argument
    xs = ocp.sample(x, grid="control")[1]
    us = ocp.sample(u, grid="control-")[1]
    fn = ocp.to_function("p2_rockit", [x0, xs, us], [xs, us])
    res.build_s = time.perf_counter() - t0
    guess: dict[str, Any] = {}

    def restart() -> None:
        guess["X"] = np.tile(cp.P2_X0[:, None], (1, cp.P2_N + 1))
        guess["U"] = np.zeros((1, cp.P2_N))

    def step(xm: np.ndarray, k: int, ref: Any) -> tuple[float, int, bool]:
        Xs, Us = fn(xm, guess["X"], guess["U"])
        guess["X"], guess["U"] = Xs, Us
        st = fn.stats()
        return (float(np.asarray(Us).reshape(-1)[0]), int(st.get("iter_count", -1)),
                bool(st.get("success", True)))

    restart()
    return _p2_loop(res, step, restart)


def p2_dompc() -> Loop:
    """do-mpc + IPOPT on a ``discrete`` model whose update is the RK4 step."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import do_mpc

    res = Result("do-mpc-ipopt")
    t0 = time.perf_counter()
    model = do_mpc.model.Model("discrete", "SX")
    x = model.set_variable("_x", "x", (cp.NX, 1))
    u = model.set_variable("_u", "u", (cp.NU, 1))
    model.set_rhs("x", cp.rk4_step(x, u, cp.P2_DT))
    model.setup()
    mpc = do_mpc.controller.MPC(model)
    mpc.settings.n_horizon = cp.P2_N
    mpc.settings.t_step = cp.P2_DT
    mpc.settings.store_full_solution = False
    mpc.settings.nlpsol_opts = {"ipopt.tol": cp.IPOPT_TOL, "ipopt.linear_solver": "mumps",
                                "ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
                                "record_time": True, "expand": True}
    e = x - cp.P2_XREF
    mpc.set_objective(lterm=ca.dot(e, ca.DM(cp.P2_Q) @ e) + cp.P2_R * u[0] ** 2,
                      mterm=ca.dot(e, ca.DM(cp.P2_QF) @ e))
    mpc.set_rterm(u=0.0)
    mpc.bounds["lower", "_u", "u"] = -cp.U_MAX
    mpc.bounds["upper", "_u", "u"] = cp.U_MAX
    lb = np.array([-cp.D_MAX, -np.inf, -np.inf, -np.inf])
    mpc.bounds["lower", "_x", "x"] = lb
    mpc.bounds["upper", "_x", "x"] = -lb
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        quiet(mpc.setup)

    def restart() -> None:
        mpc.x0 = cp.P2_X0.reshape(-1, 1)
        mpc.u0 = np.zeros((cp.NU, 1))
        mpc.set_initial_guess()   # every state x(0), u = 0 (P2's first guess)

    restart()
    res.build_s = time.perf_counter() - t0

    def step(xm: np.ndarray, k: int, ref: Any) -> tuple[float, int, bool]:
        uo = quiet(lambda: mpc.make_step(xm.reshape(-1, 1)))
        st = mpc.solver_stats
        return float(np.asarray(uo).reshape(-1)[0]), int(st["iter_count"]), bool(st["success"])

    return _p2_loop(res, step, restart)


P2_TOOLS: dict[str, Callable[[], Loop]] = {
    "rti-daqp": lambda: p2_ours("rti", qp_solver="daqp"),
    "rti-qpoases": lambda: p2_ours("rti", qp_solver="qpoases"),
    "rti-osqp": lambda: p2_ours("rti", qp_solver="casadi_osqp"),
    "rti-daqp-jit": lambda: p2_ours("rti", qp_solver="daqp", jit=True),
    "rti-qpoases-jit": lambda: p2_ours("rti", qp_solver="qpoases", jit=True),
    "rti-osqp-jit": lambda: p2_ours("rti", qp_solver="casadi_osqp", jit=True),
    "sqp-daqp": lambda: p2_ours("sqp", qp_solver="daqp"),
    "rti-qrqp-sparse": lambda: p2_ours("rti", qp_solver="qrqp", condensing=False),
    "rti-riccati": lambda: p2_ours("rti", qp_solver="riccati"),
    "rti-qrqp-sparse-exported-c": p2_exported_c,
    "nlp-ipopt": lambda: p2_ours("nlp", solver="ipopt"),
    "nlp-fatrop": lambda: p2_ours("nlp", solver="fatrop"),
    "opti-ipopt-fn": lambda: p2_opti_fn("ipopt"),
    "opti-fatrop-fn": lambda: p2_opti_fn("fatrop"),
    "rockit-ipopt": p2_rockit,
    "rockit-ipopt-fn": p2_rockit_fn,
    "do-mpc-ipopt": p2_dompc,
}


# =============================================================================== quadrotor
QUAD_STEPS = 120
QUAD_MASS_ERROR = 0.10


@dataclass
class QuadCase:
    """The quadrotor case: controller OCP, its pieces as Functions, plant and reference."""

    ocp: Any
    F: ca.Function          # (x, u, p) -> x_next, one RK4 step of dt (the controller's model)
    L: ca.Function          # (x, u, p, ref) -> L (running cost integrand)
    M: ca.Function          # (x, p, ref) -> terminal cost
    p_ctrl: np.ndarray
    plant: ca.Function      # (x, u, p) -> x_next, RK4 with 10 substeps
    p_plant: np.ndarray
    x0: np.ndarray
    u_hover: np.ndarray
    u_max: float
    dt: float
    N: int


@functools.cache
def _figure8_example() -> Any:
    """``examples/mpc_quadrotor_figure8.py`` (the quadrotor case's problem), loaded by path."""
    import importlib.util

    path = _HERE.parent / "examples" / "mpc_quadrotor_figure8.py"
    spec = importlib.util.spec_from_file_location("mpc_quadrotor_figure8", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def quad_case() -> QuadCase:
    """Build the quadrotor case from ``examples/mpc_quadrotor_figure8.py`` (problem only)."""
    from models import quadrotor as qr

    ex = _figure8_example()
    figure8, quadrotor_ocp = ex.figure8, ex.tracking_ocp
    plant = qr.quadrotor_thrusts(qr.IRIS)
    m_true = float(plant.p_nominal[plant.param_index("m")])
    ctrl = plant.with_parameters({"m": (1 + QUAD_MASS_ERROR) * m_true})
    ocp = quadrotor_ocp(ctrl)
    dt, n = ocp.T_value / ocp.N, ocp.N
    ref = ocp.params["ref"][0]
    integrand = ocp.lagrange[0]
    # every tool here sums dt * L at the nodes (the peers' rectangle rule): the controller's
    # OCP states its cost the same way, as a stage cost, instead of integrating L
    ocp.lagrange = []
    ocp.stage_cost(ocp.dt * integrand)
    L = ca.Function("L", [ocp.x, ocp.u, ocp.p, ref], [integrand])
    M = ca.Function("M", [ocp.xf, ocp.p, ref], [ocp.mayer[0]])
    x0, _ = qr.hover(qr.quadrotor(qr.IRIS), figure8(0.0)[:3])
    m, g = ctrl.p_nominal[ctrl.param_index("m")], ctrl.p_nominal[ctrl.param_index("g")]
    return QuadCase(ocp, ctrl.discretize(dt, "rk4", 1), L, M, np.array(ctrl.p_nominal),
                    plant.discretize(dt, "rk4", 10), np.array(plant.p_nominal), x0,
                    np.full(4, m * g / 4), float(plant.u_ub[0]), dt, n)


def _quad_ref(t: float, case: QuadCase) -> np.ndarray:
    """The figure-eight reference over the horizon from t: (N + 1, 6)."""
    figure8 = _figure8_example().figure8
    return np.array([figure8(t + j * case.dt) for j in range(case.N + 1)])


def _quad_loop(res: Result, case: QuadCase, step: Step, restart: Callable[[], None]) -> Loop:
    """The quadrotor's closed loop: RK4 plant with the true mass, cost sum dt L."""
    end = _figure8_example().figure8(QUAD_STEPS * case.dt)[:3]
    return Loop(res, step, case.x0,
                lambda x, u: np.array(case.plant(x, u, case.p_plant)).reshape(-1),
                lambda x, u, R: case.dt * float(case.L(x, u, case.p_ctrl, R[0])),
                lambda x: float(np.linalg.norm(x[:3] - end)),
                lambda k: _quad_ref(k * case.dt, case), restart)


def quad_ours(case: QuadCase, scheme: str, solver: str = "ipopt", qp_solver: str | None = None,
              jit: bool = False, condensing: bool | None = None) -> Loop:
    """``ocp.MPC`` on the quadrotor case."""
    mpc, res = _ours(case.ocp, scheme, solver, qp_solver, jit, condensing, reference="ref")

    def restart() -> None:   # first guess: hover at the start (x(0), hover thrust)
        mpc.reset(u_guess=case.u_hover)

    def step(x: np.ndarray, k: int, R: np.ndarray) -> tuple[np.ndarray, int, bool]:
        u = mpc.step(x, k * case.dt, reference=R)
        return u, mpc.last.iterations, not mpc.last.fallback

    restart()
    return _quad_loop(res, case, step, restart)


def quad_exported_c(case: QuadCase, qp_solver: str = "qrqp") -> Loop:
    """The quadrotor case by the exported C step (``_exported_c``; the reference passed per
    step, stage-major), called through ctypes; first guess u = 0 clipped to the bounds (the
    exported init's, not hover), its first step iterated as in Python."""
    lib, res = _exported_c(case.ocp, "quad", qp_solver, reference="ref")
    u = np.zeros(4)

    def step(x: np.ndarray, k: int, R: np.ndarray) -> tuple[np.ndarray, int, bool]:
        ref = np.ascontiguousarray(R, dtype=float)
        flag = lib.quad_step_at(k * case.dt, np.ascontiguousarray(x, dtype=float),
                                ref.ctypes.data, u)
        return u.copy(), int(lib.quad_last_iterations()), flag == 0

    lib.quad_init()
    return _quad_loop(res, case, step, lib.quad_init)


def quad_opti_fn(case: QuadCase) -> Loop:
    """Opti + IPOPT through ``opti.to_function`` on the quadrotor case (unshifted guess)."""
    res = Result("opti-ipopt-fn")
    t0 = time.perf_counter()
    opti = ca.Opti()
    n, nx, nu = case.N, 13, 4
    X = opti.variable(nx, n + 1)
    U = opti.variable(nu, n)
    x0 = opti.parameter(nx)
    R = opti.parameter(6, n + 1)
    p = ca.DM(case.p_ctrl)
    opti.subject_to(X[:, 0] == x0)
    cost: Any = 0
    for k in range(n):
        opti.subject_to(X[:, k + 1] == case.F(X[:, k], U[:, k], p))
        cost += case.dt * case.L(X[:, k], U[:, k], p, R[:, k])
    cost += case.M(X[:, n], p, R[:, n])
    opti.subject_to(opti.bounded(0.0, ca.vec(U), case.u_max))
    opti.minimize(cost)
    opti.solver("ipopt", dict(CASADI_OPTS), dict(IPOPT_OPTS))
    fn = opti.to_function("quad_ipopt", [x0, R, X, U], [X, U])
    res.build_s = time.perf_counter() - t0
    guess: dict[str, Any] = {}

    def restart() -> None:
        guess["X"] = np.tile(case.x0[:, None], (1, n + 1))
        guess["U"] = np.tile(case.u_hover[:, None], (1, n))

    def step(x: np.ndarray, k: int, Rk: np.ndarray) -> tuple[np.ndarray, int, bool]:
        Xs, Us = fn(x, Rk.T, guess["X"], guess["U"])
        guess["X"], guess["U"] = Xs, Us
        st = fn.stats()
        return (np.array(Us[:, 0]).reshape(-1), int(st.get("iter_count", -1)),
                bool(st.get("success", True)))

    restart()
    return _quad_loop(res, case, step, restart)


QUAD_TOOLS: dict[str, Callable[[QuadCase], Loop]] = {
    "rti": lambda c: quad_ours(c, "rti"),
    "rti-jit": lambda c: quad_ours(c, "rti", jit=True),
    "rti-daqp-cond": lambda c: quad_ours(c, "rti", qp_solver="daqp", condensing=True),
    "rti-osqp": lambda c: quad_ours(c, "rti", qp_solver="casadi_osqp"),
    "rti-riccati": lambda c: quad_ours(c, "rti", qp_solver="riccati"),
    "rti-qrqp-sparse-exported-c": quad_exported_c,
    "sqp": lambda c: quad_ours(c, "sqp"),
    "nlp-fatrop": lambda c: quad_ours(c, "nlp", solver="fatrop"),
    "opti-ipopt-fn": quad_opti_fn,
}


def main(argv: list[str] | None = None) -> int:
    """Run the selected tools on P2 and the quadrotor case and print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default="", help="comma-separated tool names")
    parser.add_argument("--no-jit", action="store_true", help="skip the jit=True variants")
    parser.add_argument("--no-quad", action="store_true", help="skip the quadrotor case")
    parser.add_argument("--no-p2", action="store_true", help="skip the cart-pole case")
    parser.add_argument("--rounds", type=int, default=3,
                        help="closed-loop runs per tool, taken in turn (times pooled)")
    args = parser.parse_args(argv)
    only = set(filter(None, args.only.split(",")))

    def selected(name: str) -> bool:
        return (not only or name in only) and not (args.no_jit and name.endswith("-jit"))

    p2 = [] if args.no_p2 else run_round_robin(
        {n: fn for n, fn in P2_TOOLS.items() if selected(n)}, cp.P2_STEPS, args.rounds)
    if p2:
        report(f"P2 cart-pole MPC: N = {cp.P2_N}, dt = {cp.P2_DT} s, {cp.P2_STEPS} steps; "
               f"reference cost {cp.P2_COST_REF}, final error 0.00386; import {IMPORT_S:.2f} s",
               p2, cp.P2_COST_REF, 0.06)
    if not args.no_quad:
        case = quad_case()
        chosen: dict[str, Callable[[], Loop]] = {
            n: functools.partial(fn, case) for n, fn in QUAD_TOOLS.items() if selected(n)}
        quad = run_round_robin(chosen, QUAD_STEPS, args.rounds)
        report(f"quadrotor figure-eight: nx = 13, nu = 4, N = {case.N}, dt = {case.dt} s, "
               f"{QUAD_STEPS} steps, controller mass +{100 * QUAD_MASS_ERROR:.0f} %", quad,
               None, 0.06)
    return 0


if __name__ == "__main__":
    sys.exit(main())
