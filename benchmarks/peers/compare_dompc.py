"""Solve times side by side: the do-mpc ports (examples/peers/dompc_*.py) against do-mpc.

Run from the repository root with the project's environment (do-mpc's venv made by
``bash benchmarks/peers/setup_dompc.sh``):

    python benchmarks/peers/compare_dompc.py [--steps-scale 1.0]

For each port: do-mpc's closed loop (its own example script under benchmarks/peers, in its
venv) with IPOPT as do-mpc sets it up and with the NLP compiled to C (``--jit``, its fastest
configuration), and ours with the toolbox's defaults (the example's ``controller()``), over the
same steps. Prints the median time of one MPC step (do-mpc's ``make_step``, our ``MPC.step``)
and the build time (do-mpc's ``setup()``, compilation included; our ``controller()``, in a
fresh Python process per port), as a Markdown table, with "one run": what one run of the
example costs its user, build + the closed loop's steps (steps x the median step), do-mpc as
its examples ship (without the JIT), and the ratio of ours to it. Small runs on a shared
machine: read the ratios, not the digits. "one run + imports": each tool's import in a fresh
process added (``compare.import_s``).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from compare import PEER_IMPORTS, import_s

ROOT = Path(__file__).resolve().parents[2]
PEER_PYTHON = ROOT / "benchmarks" / "peers" / ".venv-dompc" / "bin" / "python"
PORTS = {"dompc_cstr": 50, "dompc_batch_bioreactor": 150, "dompc_oscillating_masses": 50}
"""Port -> do-mpc's number of closed-loop steps."""


def peer(stem: str, steps: int, jit: bool) -> dict:
    """do-mpc's run of its example (JSON of dompc_common.report)."""
    command = [str(PEER_PYTHON), str(ROOT / "benchmarks" / "peers" / f"{stem}.py"),
               "--steps", str(steps)] + (["--jit"] if jit else [])
    out = subprocess.run(command, capture_output=True, text=True, check=True,
                         cwd=ROOT / "benchmarks" / "peers")
    return json.loads(out.stdout.strip().splitlines()[-1])


def ours(stem: str, steps: int) -> dict:
    """``ours_here`` in a fresh Python process."""
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--ours", stem,
                          "--steps-scale", str(steps)], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    return json.loads(out.stdout.strip().splitlines()[-1])


def ours_here(stem: str, steps: int) -> dict:
    """Our port's closed loop: median MPC.step time and the controller's build time."""
    sys.path.insert(0, str(ROOT))
    spec = importlib.util.spec_from_file_location(stem, ROOT / "examples" / "peers" / f"{stem}.py")
    port = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(port)
    from ocp import closed_loop

    start = time.perf_counter()
    mpc = port.controller()
    build_s = time.perf_counter() - start
    times: list[float] = []

    def timed(t: float, x: np.ndarray) -> np.ndarray:
        begin = time.perf_counter()
        u = mpc.step(x, t)
        times.append(time.perf_counter() - begin)
        return u

    closed_loop(mpc.model, timed, port.X0, steps * mpc.dt, dt=mpc.dt)
    return {"step_time_median_s": float(np.median(times)), "build_s": build_s}


def one_run(run: dict, steps: int) -> float:
    """What one run of the example costs, s: build + steps x the median step."""
    return run["build_s"] + steps * run["step_time_median_s"]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps-scale", type=float, default=1.0,
                        help="fraction of do-mpc's number of steps to run")
    parser.add_argument("--ours", metavar="PORT", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.ours:            # --steps-scale then holds the number of steps
        print(json.dumps(ours_here(args.ours, int(args.steps_scale))))
        return
    print("| port | steps | do-mpc step [ms] | do-mpc + JIT step [ms] | ours step [ms] | "
          "do-mpc build [s] | do-mpc + JIT build [s] | ours build [s] | one run: do-mpc [s] | "
          "one run: ours [s] | one run ratio | imports [s]: do-mpc, ours | one run + imports "
          "ratio |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for stem, full in PORTS.items():
        steps = max(1, int(round(full * args.steps_scale)))
        plain, jit, mine = peer(stem, steps, False), peer(stem, steps, True), ours(stem, steps)
        peer_import = import_s(PEER_PYTHON, PEER_IMPORTS["dompc"])
        our_import = import_s(sys.executable, "import ocp", ROOT)
        with_imports = ((one_run(mine, steps) + our_import)
                        / (one_run(plain, steps) + peer_import))
        print(f"| {stem} | {steps} | {1e3 * plain['step_time_median_s']:.1f} | "
              f"{1e3 * jit['step_time_median_s']:.1f} | {1e3 * mine['step_time_median_s']:.1f} "
              f"| {plain['build_s']:.2f} | {jit['build_s']:.2f} | {mine['build_s']:.2f} | "
              f"{one_run(plain, steps):.2f} | {one_run(mine, steps):.2f} | "
              f"{one_run(mine, steps) / one_run(plain, steps):.2f} | {peer_import:.2f}, "
              f"{our_import:.2f} | {with_imports:.2f} |", flush=True)


if __name__ == "__main__":
    main()
