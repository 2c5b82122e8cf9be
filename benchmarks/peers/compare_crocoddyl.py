"""Solve times side by side: the Crocoddyl ports (examples/peers/crocoddyl_*.py) against Crocoddyl.

Run from the repository root with the project's environment (Crocoddyl's venv made by
``bash benchmarks/peers/setup_crocoddyl.sh``):

    python benchmarks/peers/compare_crocoddyl.py [--repeats 5] [--cold-cache]
        [--config default --config ipopt ...]

For each port: Crocoddyl's FDDP on its example (its own script under benchmarks/peers, in its
venv; compiled C++ action models, Crocoddyl's fastest configuration — the double pendulum's
cost and actuation are the example's Python classes) and ours through ``OCPSolver`` on the
example's discrete action model, in a fresh Python process per row, in each configuration of
``CONFIGS`` asked for (``--config``, repeatable; default: ``default`` and ``ipopt``): the
toolbox's defaults (``solver="auto"``: FDDP on these problems since round r8), IPOPT (the
default before r8), IPOPT with the Gauss-Newton Hessian (r7), FDDP with its stage Functions
compiled at -O1 instead of -O0. Each tool is timed from each start (``crocoddyl_common.STARTS``):
Crocoddyl's default (zero states after x0, zero controls) and the toolbox's default (x0 at
every node, zero controls), so that every start is solved by both tools, with the optimum
each reaches; one more row per port is the pair as the examples ship (the double pendulum's
port takes Crocoddyl's start; the Kinova's the toolbox's, Crocoddyl's script its own).

Printed per row (Markdown): both optimal costs and iteration counts, the median solve time of
``--repeats`` solves, the build time (Crocoddyl: the shooting problem; ours: ``OCPSolver``,
which compiles the Kinova's stage Functions (``solvers.strategy.STAGE_JIT_MIN_REPEAT``) unless
they are in the JIT disk cache: ``--cold-cache`` gives every row a fresh one), the ratios of
solve and of build + solve, and "one run" (what one run of the example costs its user: build +
the first solve; Crocoddyl's first solve is its median: each is on a fresh solver) with our
validation (the default ``solve``'s) in brackets, and "one run + imports" (each tool's import
in a fresh process added: ``compare.import_s``), and each process's peak resident memory
(``resource``'s ``ru_maxrss``: the interpreter and its libraries included). The
configurations run one after the other in each row (a fresh process and, with
``--cold-cache``, a fresh cache each).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from compare import PEER_IMPORTS, import_s

ROOT = Path(__file__).resolve().parents[2]
PEER_PYTHON = ROOT / "benchmarks" / "peers" / ".venv-crocoddyl" / "bin" / "python"
PORTS = {"crocoddyl_double_pendulum": "swing_up", "crocoddyl_arm_reaching": "reach"}
"""Port -> the example's function that states the OCP."""
ROWS = (("crocoddyl_double_pendulum", "crocoddyl", "crocoddyl", "as shipped, same start"),
        ("crocoddyl_double_pendulum", "toolbox", "toolbox", "same start"),
        ("crocoddyl_arm_reaching", "crocoddyl", "toolbox", "as shipped"),
        ("crocoddyl_arm_reaching", "crocoddyl", "crocoddyl", "same start"),
        ("crocoddyl_arm_reaching", "toolbox", "toolbox", "same start"))
"""(port, Crocoddyl's start, our start, what the row is)."""
CONFIGS = {"default": {}, "ipopt": {"solver": "ipopt"},
           "ipopt-gauss-newton": {"solver": "ipopt", "hessian": "gauss-newton"},
           "fddp-O1": {"solver": "fddp", "jit_flags": ["-O1"]}}
"""Our configurations: ``OCPSolver`` keyword arguments."""


def peer(stem: str, start: str = "crocoddyl") -> dict:
    """Crocoddyl's run of its example (JSON of crocoddyl_common.solve_and_report)."""
    out = subprocess.run([str(PEER_PYTHON), str(ROOT / "benchmarks" / "peers" / f"{stem}.py"),
                          "--start", start], capture_output=True, text=True, check=True,
                         cwd=ROOT / "benchmarks" / "peers")
    return json.loads(out.stdout.strip().splitlines()[-1])


def problem(stem: str, start: str):
    """The port's OCP with the guess of ``start``: the toolbox's default or Crocoddyl's
    (zero states after x0, zero controls)."""
    sys.path.insert(0, str(ROOT))
    spec = importlib.util.spec_from_file_location(stem, ROOT / "examples" / "peers" / f"{stem}.py")
    port = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(port)
    if stem == "crocoddyl_double_pendulum":
        return port.swing_up(crocoddyl_start=start == "crocoddyl")
    ocp = port.reach()
    if start == "crocoddyl":
        x0 = np.asarray(ocp.x_initial, dtype=float)
        ocp.guess(x=np.vstack([x0, np.zeros((ocp.N, x0.size))]), u=np.zeros(ocp.nu))
    return ocp


def ours_here(stem: str, start: str, repeats: int, config: str = "default") -> dict:
    """Our port in this process: build, first and median solve, validation, cost,
    iterations."""
    ocp = problem(stem, start)
    from ocp import OCPSolver

    begin = time.perf_counter()
    solver = OCPSolver(ocp, **CONFIGS[config])
    build_s = time.perf_counter() - begin
    times, traj = [], None
    for _ in range(repeats):
        begin = time.perf_counter()
        traj = solver.solve(validate=False)
        times.append(time.perf_counter() - begin)
    begin = time.perf_counter()
    traj.validate()
    return {"solve_time_median_s": float(np.median(times)), "first_solve_s": times[0],
            "build_s": build_s, "validate_s": time.perf_counter() - begin, "cost": traj.cost,
            "iterations": traj.stats["iterations"], "converged": bool(traj.converged),
            "solver": traj.stats["solver"],
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def ours(stem: str, start: str, repeats: int, cold_cache: bool, config: str = "default") -> dict:
    """``ours_here`` in a fresh Python process (with a fresh JIT cache if ``cold_cache``)."""
    env = dict(os.environ)
    if cold_cache:
        env["OCP_CACHE_DIR"] = tempfile.mkdtemp(prefix="ocp_cold_cache_")
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--ours", stem, start,
                          config, "--repeats", str(repeats)], capture_output=True, text=True,
                         check=True, cwd=ROOT, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cold-cache", action="store_true",
                        help="compile into a fresh JIT cache (the build then includes gcc)")
    parser.add_argument("--config", action="append", choices=tuple(CONFIGS),
                        help="our configuration (repeatable; default: default, ipopt)")
    parser.add_argument("--ours", nargs=3, metavar=("PORT", "START", "CONFIG"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args()
    configs = args.config or ["default", "ipopt"]
    if args.ours:
        stem, start, config = args.ours
        print(json.dumps(ours_here(stem, start, args.repeats, config)))
        return
    print("| port | start: Crocoddyl / ours | row | ours: config (solver) | "
          "Crocoddyl cost (it.) | "
          "ours cost (it.) | "
          "Crocoddyl solve [s] | ours solve [s] | Crocoddyl build [s] | ours build [s] | "
          "solve ratio | build + solve ratio | one run ratio (with validate) | imports [s]: "
          "Crocoddyl, ours | one run + imports ratio | peak RSS [MB]: Crocoddyl, ours |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    peers: dict = {}
    for (stem, peer_start, our_start, what), config in (
            (row, c) for row in ROWS for c in configs):
        theirs = peers.setdefault((stem, peer_start), peer(stem, peer_start))
        mine = ours(stem, our_start, args.repeats, args.cold_cache, config)
        solve_ratio = mine["solve_time_median_s"] / theirs["solve_time_median_s"]
        peer_total = theirs["build_s"] + theirs["solve_time_median_s"]
        total_ratio = (mine["build_s"] + mine["solve_time_median_s"]) / peer_total
        one_run = mine["build_s"] + mine["first_solve_s"]
        peer_import = import_s(PEER_PYTHON, PEER_IMPORTS["crocoddyl"])
        our_import = import_s(sys.executable, "import ocp", ROOT)
        print(f"| {stem} | {peer_start} / {our_start} | {what} | {config} ({mine['solver']}) | "
              f"{theirs['cost']:.10g} "
              f"({theirs['iterations']}{'' if theirs['converged'] else ', not converged'}) | "
              f"{mine['cost']:.10g} ({mine['iterations']}) | "
              f"{theirs['solve_time_median_s']:.3f} | {mine['solve_time_median_s']:.3f} | "
              f"{theirs['build_s']:.2f} | {mine['build_s']:.2f} | {solve_ratio:.2f} | "
              f"{total_ratio:.2f} | {one_run / peer_total:.2f} "
              f"({(one_run + mine['validate_s']) / peer_total:.2f}) | {peer_import:.2f}, "
              f"{our_import:.2f} | {(one_run + our_import) / (peer_total + peer_import):.2f} | "
              f"{theirs['peak_rss_mb']:.0f}, {mine['peak_rss_mb']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
