"""Shared solve-and-report of the Crocoddyl reference runs (in benchmarks/peers/.venv-crocoddyl).

``solve_and_report(name, make_problem, extra, start=...)`` builds the shooting problem (timed:
the build), solves it with FDDP five times (each on a fresh solver; the median is the solve
time) and prints JSON: the start, the optimal cost, the iterations, the stopping value, the
states (N+1, nx) and controls (N, nu) of the last solve and ``extra(solver)``.

Starts (``STARTS``): "crocoddyl", Crocoddyl's default (``solve()`` with no guess: the state
manifold's zero, i.e. the neutral configuration at rest, after x0, and zero controls), and
"toolbox", the toolbox's default guess of the same OCP (``ocp/guess.py``: the straight line
from the initial to the final state, here with no final state the constant x0 at every node,
and zero controls clipped into their bounds, here unbounded).
"""

from __future__ import annotations

import json
import resource
import sys
import time
from collections.abc import Callable
from importlib.metadata import version
from typing import Any

import numpy as np

STARTS = ("crocoddyl", "toolbox")


def start_argument(argv: list[str] | None = None) -> str:
    """The ``--start`` of a reference script's command line (default "crocoddyl")."""
    import argparse

    parser = argparse.ArgumentParser()
    parser.add_argument("--start", choices=STARTS, default="crocoddyl")
    return parser.parse_known_args(argv)[0].start


def toolbox_start(problem: Any) -> tuple[list, list]:
    """The toolbox's default guess of the shooting problem: x0 at the N+1 nodes, zero
    controls (nu,) on the N intervals."""
    x0 = np.asarray(problem.x0, dtype=float)
    us = [np.zeros(model.nu) for model in problem.runningModels]
    return [x0.copy() for _ in range(len(us) + 1)], us


def solve_and_report(name: str, make_problem: Callable[[], Any],
                     extra: Callable[[Any], dict] | None = None, repeats: int = 5,
                     start: str = "crocoddyl") -> None:
    import crocoddyl

    if start not in STARTS:
        raise SystemExit(f"start: expected one of {STARTS}, got {start!r}")
    begin = time.perf_counter()
    problem = make_problem()
    build_s = time.perf_counter() - begin
    times = []
    for _ in range(repeats):
        solver = crocoddyl.SolverFDDP(problem)
        begin = time.perf_counter()
        if start == "crocoddyl":
            converged = solver.solve()
        else:     # the same defaults as solve(): 100 iterations, not feasible, reg. 1e-9
            xs, us = toolbox_start(problem)
            converged = solver.solve(xs, us, 100, False)
        times.append(time.perf_counter() - begin)
    out = {"peer": "crocoddyl", "version": version("crocoddyl"), "pin": version("pin"),
           "example": name, "start": start, "cost": solver.cost, "iterations": solver.iter,
           "converged": bool(converged), "stop": solver.stop,
           "x": np.array(solver.xs).tolist(), "u": np.array(solver.us).tolist(),
           "solve_time_median_s": float(np.median(times)), "build_s": build_s,
           "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    out.update(extra(solver) if extra else {})
    json.dump(out, sys.stdout)
    print()
