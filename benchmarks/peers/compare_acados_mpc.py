"""P2 (cart-pole MPC) and the quadrotor MPC (nx = 13) of ``benchmarks/mpc.py``: the toolbox's
``ocp.MPC`` against acados' real-time iteration on the same problem, in one run.

Ours: the closed loops of ``benchmarks/mpc.py`` (default RTI, with and without ``jit=True``,
the structured ``qp_solver="riccati"`` (its C implementation, ``solvers.riccati_c``, called
from Python), on the quadrotor the condensed DAQP too, and the sparse RTI exported as C by
``MPC.export_c`` with qrqp and with the Riccati solver, called through ctypes), 2 rounds,
per-step wall time of ``MPC.step`` (of the C step), and for the exported Riccati step the QPs
answered by its warm start (the previous step's active set).
acados: ``acados_mpc.py`` in ``benchmarks/peers/.venv-acados`` (``setup.sh acados``) on a case
file written here: the same dynamics (the toolbox's SX expressions, ``sx_transfer``), costs,
bounds, plant, references and first guess; each of ``ACADOS_QP`` in turn, the fastest is the
peer's time. Per-step wall time of the Python calls of a step (set x0 and the references,
solve, get u) and acados' own ``time_tot``.

Run: python benchmarks/peers/compare_acados_mpc.py [--no-quad] [--no-p2] [--rounds 2]
[--exported-only] (of ours only the exported C step with the Riccati solver)
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
HERE = ROOT / "benchmarks" / "peers"
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

from benchmarks import mpc as bench  # noqa: E402
from benchmarks.common import cartpole as cp  # noqa: E402
from benchmarks.common.loops import run_round_robin  # noqa: E402
from benchmarks.peers import sx_transfer  # noqa: E402

ACADOS_QP = ("PARTIAL_CONDENSING_HPIPM", "FULL_CONDENSING_HPIPM", "FULL_CONDENSING_QPOASES")
"""acados' QP solvers tried (its default first); the fastest is reported as the peer."""


def _fn(name: str, inputs: list[Any], output: Any) -> dict[str, Any]:
    return sx_transfer.dump(ca.Function(name, inputs, [ca.densify(output)]))


def p2_case() -> dict[str, Any]:
    """P2 for acados: W = 2 diag(Q, R) / dt (acados multiplies the stage cost by dt)."""
    x, u, r = ca.SX.sym("x", cp.NX), ca.SX.sym("u", cp.NU), ca.SX.sym("r", 1)
    xn = x
    for _ in range(cp.P2_PLANT_SUBSTEPS):
        xn = cp.rk4_step(xn, u, cp.P2_DT / cp.P2_PLANT_SUBSTEPS)
    e = x - ca.DM(cp.P2_XREF)
    steps, N = cp.P2_STEPS, cp.P2_N
    yref = np.concatenate([cp.P2_XREF, [0.0]])
    return {"name": "p2", "nx": cp.NX, "nu": cp.NU, "N": N, "dt": cp.P2_DT, "steps": steps,
            "f": _fn("f", [x, u], cp.ode(x, u)), "plant": _fn("plant", [x, u], xn),
            "cost": _fn("l", [x, u, r], ca.dot(e, ca.DM(cp.P2_Q) @ e) + cp.P2_R * u[0] ** 2),
            "W": list(2 * np.concatenate([np.diag(cp.P2_Q), [cp.P2_R]]) / cp.P2_DT),
            "Vx_e": np.eye(cp.NX).tolist(), "W_e": list(2 * np.diag(cp.P2_QF)),
            "yref": np.tile(yref, (steps, N, 1)).tolist(),
            "yref_e": np.tile(cp.P2_XREF, (steps, 1)).tolist(),
            "ref": np.zeros((steps, 1)).tolist(),
            "u_lb": [-cp.U_MAX], "u_ub": [cp.U_MAX], "idxbx": [0], "x_lb": [-cp.D_MAX],
            "x_ub": [cp.D_MAX], "x0": cp.P2_X0.tolist(), "u_guess": [0.0]}


def quad_case(case: Any) -> dict[str, Any]:
    """The quadrotor case: L = 20|p - p_r|² + |v - v_r|² + |q - q_0|² + 0.1|ω|² +
    0.01|T - mg/4|² (stage cost dt L: acados' dt scaling), terminal dt 10 (20|p - p_r|² +
    |v - v_r|²), thrusts in [0, u_max]."""
    model = case.ocp.model
    p = ca.DM(case.p_ctrl)
    x, u, r = ca.SX.sym("x", 13), ca.SX.sym("u", 4), ca.SX.sym("r", 6)
    steps, N, dt = bench.QUAD_STEPS, case.N, case.dt
    refs = np.array([bench._quad_ref(k * dt, case) for k in range(steps)])   # (steps, N+1, 6)
    rest = np.concatenate([[1.0, 0, 0, 0], np.zeros(3), case.u_hover])
    finite = [i for i in range(13) if np.isfinite(model.x_lb[i]) or np.isfinite(model.x_ub[i])]
    return {"name": "quad", "nx": 13, "nu": 4, "N": N, "dt": dt, "steps": steps,
            "f": _fn("f", [x, u], model.f(x, u, p)),
            "plant": _fn("plant", [x, u], case.plant(x, u, ca.DM(case.p_plant))),
            "cost": _fn("l", [x, u, r], dt * case.L(x, u, p, r)),
            "W": list(2 * np.array([20.0] * 3 + [1.0] * 7 + [0.1] * 3 + [0.01] * 4)),
            "Vx_e": np.eye(6, 13).tolist(),
            "W_e": list(2 * dt * 10 * np.array([20.0] * 3 + [1.0] * 3)),
            "yref": np.concatenate([refs[:, :N], np.tile(rest, (steps, N, 1))], axis=2).tolist(),
            "yref_e": refs[:, N].tolist(), "ref": refs[:, 0].tolist(),
            "u_lb": [0.0] * 4, "u_ub": [case.u_max] * 4, "idxbx": finite,
            "x_lb": [float(model.x_lb[i]) for i in finite],
            "x_ub": [float(model.x_ub[i]) for i in finite],
            "x0": np.asarray(case.x0).tolist(), "u_guess": np.asarray(case.u_hover).tolist()}


def acados(case: dict[str, Any]) -> dict[str, Any] | None:
    """acados' runs on ``case`` (None when its venv is missing or the run fails)."""
    python = HERE / ".venv-acados" / "bin" / "python"
    if not python.is_file():
        print("acados: no benchmarks/peers/.venv-acados (run setup.sh acados)", file=sys.stderr)
        return None
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as fh:
        json.dump(case, fh)
    try:
        run = subprocess.run([str(python), str(HERE / "acados_mpc.py"), fh.name, *ACADOS_QP],
                             capture_output=True, text=True, cwd=HERE, timeout=600)
    finally:
        os.unlink(fh.name)
    lines = [ln for ln in run.stdout.splitlines() if ln.startswith("{")]
    if run.returncode != 0 or not lines:
        print(f"acados failed: {run.stderr[-2000:]}", file=sys.stderr)
        return None
    return json.loads(lines[-1])["runs"]


def warm_starts(name: str) -> tuple[int, int] | None:
    """(QPs answered by the Riccati solver's warm start, QPs) of the exported library
    ``lib<name>.so`` loaded in this process since its last init (the last round), or None
    when it is not loaded or the process's maps cannot be read (Linux only). Loading the same
    file again returns the loaded library."""
    try:
        with open("/proc/self/maps") as maps:
            paths = {line.split()[-1] for line in maps
                     if line.rstrip().endswith(f"/lib{name}.so")}
    except OSError:
        return None
    if not paths:
        return None
    lib = ctypes.CDLL(paths.pop())
    counts = []
    for what in ("qp_warm_solves", "qp_solves"):
        fn = getattr(lib, f"{name}_{what}")
        fn.restype = ctypes.c_long
        counts.append(int(fn()))
    return counts[0], counts[1]


def table(title: str, ours: list[Any], peer: dict[str, Any] | None,
          warm: tuple[int, int] | None = None) -> None:
    """Print ours and acados' runs with the ratio to acados' fastest RTI."""
    best = min(peer.values(), key=lambda r: r["step_median_s"]) if peer else None
    print(f"{title}\n{'tool':<34} {'median ms':>9} {'max ms':>8} {'cost':>12} {'build s':>8} "
          f"{'/acados':>8}")
    for name, run in (peer or {}).items():
        print(f"{'acados-rti-' + name.lower():<34} {1e3 * run['step_median_s']:9.3f} "
              f"{1e3 * run['step_max_s']:8.2f} {run['closed_loop_cost']:12.7f} "
              f"{run['build_s']:8.2f} {run['step_median_s'] / best['step_median_s']:8.3f}"
              f"   (time_tot {1e3 * run['time_tot_median_s']:.3f} ms)")
    for r in ours:
        if r.error:
            print(f"{r.tool:<34} FAILED: {r.error}")
            continue
        ratio = r.median / best["step_median_s"] if best else float("nan")
        print(f"{r.tool:<34} {1e3 * r.median:9.3f} {1e3 * r.max:8.2f} {r.objective:12.7f} "
              f"{r.build_s:8.2f} {ratio:8.3f}   ({r.failed} failed steps)")
    if warm is not None:
        print(f"rti-riccati-sparse-exported-c: {warm[0]} of {warm[1]} QPs of the last round "
              "answered by the warm start (the previous step's active set), the others by the "
              "interior point")
    print()


def main(argv: list[str] | None = None) -> int:
    """Run both cases (or one) and print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-quad", action="store_true")
    parser.add_argument("--no-p2", action="store_true")
    parser.add_argument("--no-jit", action="store_true")
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--exported-only", action="store_true",
                        help="of ours, only the exported C step with the Riccati solver")
    args = parser.parse_args(argv)
    jit = () if args.no_jit else ("-jit",)
    if not args.no_p2:
        tools = {n: bench.P2_TOOLS[n] for n in ("rti-daqp", *("rti-daqp" + j for j in jit),
                                                "rti-riccati", "rti-qrqp-sparse-exported-c")}
        tools["rti-riccati-sparse-exported-c"] = lambda: bench.p2_exported_c("riccati")
        if args.exported_only:
            tools = {"rti-riccati-sparse-exported-c": tools["rti-riccati-sparse-exported-c"]}
        ours = run_round_robin(tools, cp.P2_STEPS, args.rounds)
        table(f"P2 cart-pole MPC, {cp.P2_STEPS} steps", ours, acados(p2_case()),
              warm_starts("p2"))
    if not args.no_quad:
        case = bench.quad_case()
        names = ("rti", *("rti" + j for j in jit), "rti-riccati", "rti-daqp-cond",
                 "rti-qrqp-sparse-exported-c")
        tools = {n: (lambda fn=bench.QUAD_TOOLS[n]: fn(case)) for n in names}
        tools["rti-riccati-sparse-exported-c"] = lambda: bench.quad_exported_c(case, "riccati")
        if args.exported_only:
            tools = {"rti-riccati-sparse-exported-c": tools["rti-riccati-sparse-exported-c"]}
        ours = run_round_robin(tools, bench.QUAD_STEPS, args.rounds)
        table(f"quadrotor figure-eight (nx = 13), {bench.QUAD_STEPS} steps", ours,
              acados(quad_case(case)), warm_starts("quad"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
