"""Solve times side by side: the Crocoddyl ports (examples/peers/crocoddyl_*.py) against Crocoddyl.

Run from the repository root with the project's environment (Crocoddyl's venv made by
``bash benchmarks/peers/setup_crocoddyl.sh``):

    python benchmarks/peers/compare_crocoddyl.py [--repeats 5]

For each port: Crocoddyl's FDDP on its example (its own script under benchmarks/peers, in its
venv; compiled C++ action models, Crocoddyl's fastest configuration — the double pendulum's
cost and actuation are the example's Python classes) and ours with the toolbox's defaults
(IPOPT through ``OCPSolver``, the example's problem on its discrete action model). Prints the
median solve time of ``--repeats`` solves from the same start and the build time (Crocoddyl:
the shooting problem; ours: ``OCPSolver``, which compiles the Kinova's stage Functions
(``solvers.strategy.STAGE_JIT_MIN_REPEAT``) unless they are in the JIT disk cache:
``--cold-cache`` builds into a fresh one), as a Markdown table, with both optimal costs and
the ratios of solve and of build + solve.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
PEER_PYTHON = ROOT / "benchmarks" / "peers" / ".venv-crocoddyl" / "bin" / "python"
PORTS = {"crocoddyl_double_pendulum": "swing_up", "crocoddyl_arm_reaching": "reach"}
"""Port -> the example's function that states the OCP."""


def peer(stem: str) -> dict:
    """Crocoddyl's run of its example (JSON of crocoddyl_common.solve_and_report)."""
    out = subprocess.run([str(PEER_PYTHON), str(ROOT / "benchmarks" / "peers" / f"{stem}.py")],
                         capture_output=True, text=True, check=True,
                         cwd=ROOT / "benchmarks" / "peers")
    return json.loads(out.stdout.strip().splitlines()[-1])


def ours(stem: str, problem: str, repeats: int) -> dict:
    """Our port: OCPSolver build time, median solve time, cost."""
    sys.path.insert(0, str(ROOT))
    spec = importlib.util.spec_from_file_location(stem, ROOT / "examples" / "peers" / f"{stem}.py")
    port = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(port)
    from ocp import OCPSolver

    start = time.perf_counter()
    solver = OCPSolver(getattr(port, problem)())
    build_s = time.perf_counter() - start
    times, traj = [], None
    for _ in range(repeats):
        begin = time.perf_counter()
        traj = solver.solve(validate=False)
        times.append(time.perf_counter() - begin)
    return {"solve_time_median_s": float(np.median(times)), "build_s": build_s,
            "cost": traj.cost}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cold-cache", action="store_true",
                        help="compile into a fresh JIT cache (the build then includes gcc)")
    args = parser.parse_args()
    if args.cold_cache:
        os.environ["OCP_CACHE_DIR"] = tempfile.mkdtemp(prefix="ocp_cold_cache_")
    print("| port | Crocoddyl cost | ours cost | Crocoddyl solve [s] | ours solve [s] | "
          "Crocoddyl build [s] | ours build [s] | solve ratio | build + solve ratio |")
    print("|---|---|---|---|---|---|---|---|---|")
    for stem, problem in PORTS.items():
        theirs, mine = peer(stem), ours(stem, problem, args.repeats)
        solve_ratio = mine["solve_time_median_s"] / theirs["solve_time_median_s"]
        total_ratio = ((mine["build_s"] + mine["solve_time_median_s"])
                       / (theirs["build_s"] + theirs["solve_time_median_s"]))
        print(f"| {stem} | {theirs['cost']:.10g} | {mine['cost']:.10g} | "
              f"{theirs['solve_time_median_s']:.3f} | {mine['solve_time_median_s']:.3f} | "
              f"{theirs['build_s']:.2f} | {mine['build_s']:.2f} | {solve_ratio:.2f} | "
              f"{total_ratio:.2f} |")


if __name__ == "__main__":
    main()
