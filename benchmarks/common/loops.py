"""The closed-loop benchmark harness of ``benchmarks/mpc.py``: one tool's run (``Loop``,
``Result``), the round-robin over tools and the printed table."""

from __future__ import annotations

import io
import os
import sys
import time
from collections.abc import Callable
from contextlib import redirect_stdout
from dataclasses import dataclass, field
from typing import Any

import numpy as np

REFERENCE_TOOL = "opti-ipopt-fn"
"""The tool the ratios are taken to: CasADi Opti + IPOPT through ``opti.to_function``."""


@dataclass
class Result:
    """One tool's closed loop."""

    tool: str
    step_s: list[float] = field(default_factory=list)
    x: np.ndarray | None = None      # (steps + 1, nx) plant states
    u: np.ndarray | None = None      # (steps, nu) applied inputs
    iterations: list[int] = field(default_factory=list)
    failed: int = 0                  # steps whose solver reported failure (or fell back)
    build_s: float = float("nan")
    objective: float = float("nan")
    final_error: float = float("nan")
    error: str = ""
    peer: bool = True

    @property
    def median(self) -> float:
        """Median per-step wall time, s."""
        return float(np.median(self.step_s)) if self.step_s else float("nan")

    @property
    def max(self) -> float:
        """Largest per-step wall time, s."""
        return float(np.max(self.step_s)) if self.step_s else float("nan")


def quiet(fn: Callable[[], Any]) -> Any:
    """Run fn with its stdout (solver banners) swallowed."""
    buf = io.StringIO()
    with redirect_stdout(buf):
        return fn()


# =============================================================================== loops
Step = Callable[[np.ndarray, int, Any], tuple[Any, int, bool]]
"""A tool's per-step call: (measured x, step index, reference or None) -> (u, iterations, ok)."""


class Loop:
    """One tool's closed loop, run several times (rounds) in turn with the other tools'.

    ``plant(x, u) -> x_next``; ``stage_cost(x, u, ref) -> float``; ``reference(k)`` the
    reference passed to the step (outside the timed call); ``final_error(x_last)``;
    ``restart()`` puts the tool back to its first-step state (first guess, no warm start).
    """

    def __init__(self, res: Result, step: Step, x0: np.ndarray,
                 plant: Callable[[np.ndarray, Any], np.ndarray],
                 stage_cost: Callable[[np.ndarray, Any, Any], float],
                 final_error: Callable[[np.ndarray], float],
                 reference: Callable[[int], Any] = lambda k: None,
                 restart: Callable[[], None] = lambda: None) -> None:
        self.res, self.step = res, step
        self.x0 = np.array(x0, dtype=float)
        self.restart = restart
        self.plant, self.stage_cost, self.final_error = plant, stage_cost, final_error
        self.reference = reference
        self.begin(first=True)

    def begin(self, first: bool = False) -> None:
        """Start a closed-loop run from x(0) (the tool restarted unless ``first``)."""
        if not first:
            self.restart()
        self.x = self.x0.copy()
        self.xs: list[np.ndarray] = [self.x.copy()]
        self.us: list[np.ndarray] = []
        self.cost = 0.0

    def advance(self, k: int) -> None:
        """Step k: measure, call the tool (timed), apply u to the plant."""
        ref = self.reference(k)
        t0 = time.perf_counter()
        u, iters, ok = self.step(self.x, k, ref)
        self.res.step_s.append(time.perf_counter() - t0)
        self.res.iterations.append(iters)
        self.res.failed += 0 if ok else 1
        u = np.atleast_1d(np.asarray(u, dtype=float)).reshape(-1)
        self.cost += self.stage_cost(self.x, u, ref)
        self.us.append(u)
        self.x = self.plant(self.x, u)
        self.xs.append(self.x.copy())

    def finish(self) -> Result:
        """Fill the result's trajectory, closed-loop cost and final error."""
        self.res.x, self.res.u = np.array(self.xs), np.array(self.us)
        self.res.objective = float(self.cost)
        self.res.final_error = float(self.final_error(self.x))
        return self.res


# =============================================================================== report
class _Silenced:
    """Discard the process's stdout (C-level banners such as qpOASES') inside the block."""

    def __enter__(self) -> None:
        sys.stdout.flush()
        self.saved = os.dup(1)
        self.devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(self.devnull, 1)

    def __exit__(self, *exc: Any) -> None:
        sys.stdout.flush()
        os.dup2(self.saved, 1)
        os.close(self.saved)
        os.close(self.devnull)


def _error(name: str, exc: Exception) -> Result:
    return Result(name, error=f"{type(exc).__name__}: {str(exc).splitlines()[0][:120]}")


def run_round_robin(tools: dict[str, Callable[[], Loop]], steps: int,
                    rounds: int) -> list[Result]:
    """Build every tool, then run each tool's whole closed loop in turn, ``rounds`` times
    (the per-step times of all rounds are pooled; the trajectory is the last round's)."""
    loops: list[Loop | Result] = []
    with _Silenced():
        for name, build in tools.items():
            print(f"... building {name}", file=sys.stderr, flush=True)
            try:
                loops.append(build())
            except Exception as exc:  # a tool that fails is reported, the others still run
                loops.append(_error(name, exc))
        for r in range(rounds):
            print(f"... round {r + 1} of {rounds}", file=sys.stderr, flush=True)
            for i, lp in enumerate(loops):
                if not isinstance(lp, Loop):
                    continue
                try:
                    lp.begin(first=r == 0)
                    for k in range(steps):
                        lp.advance(k)
                except Exception as exc:
                    loops[i] = _error(lp.res.tool, exc)
    return [lp.finish() if isinstance(lp, Loop) else lp for lp in loops]


def report(title: str, results: list[Result], ref_cost: float | None,
           goal: float | None) -> None:
    """Print one table: per-step times, costs, ratios to Opti + IPOPT through a Function."""
    base = next((r for r in results if r.tool == REFERENCE_TOOL and not r.error), None)
    print(title)
    print(f"{'tool':<20} {'median ms':>9} {'max ms':>8} {'cost':>11} {'dcost':>9} "
          f"{'final err':>9} {'iters':>6} {'fail':>4} {'build s':>7} {'step/ref':>8} "
          f"{'cost/ref':>9}")
    for r in results:
        if r.error:
            print(f"{r.tool:<20} FAILED: {r.error}")
            continue
        dcost = (r.objective - ref_cost) / ref_cost if ref_cost else float("nan")
        ratio = r.median / base.median if base else float("nan")
        cratio = r.objective / base.objective if base else float("nan")
        print(f"{r.tool:<20} {1e3 * r.median:9.3f} {1e3 * r.max:8.2f} {r.objective:11.7f} "
              f"{dcost:9.1e} {r.final_error:9.2e} {np.mean(r.iterations):6.1f} {r.failed:4d} "
              f"{r.build_s:7.2f} {ratio:8.3f} {cratio:9.5f}")
    if base is None or goal is None:
        print()
        return
    print(f"reference: {REFERENCE_TOOL}, median step {1e3 * base.median:.3f} ms")
    for r in results:
        if r.peer or r.error:
            continue
        ratio = r.median / base.median
        same = abs(r.objective - base.objective) <= 0.01 * abs(base.objective)
        verdict = "MET" if ratio <= goal and same and r.failed == 0 else "NOT MET"
        print(f"goal for {r.tool:<20}: step {ratio:.3f}x (goal <= {goal}), cost "
              f"{'within' if same else 'NOT within'} 1 %, {r.failed} failed steps: {verdict}")
    print()
