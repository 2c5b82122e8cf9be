"""Showcase: many solves at once (``ocp.batch``) on the local process pool.

* A small sweep of the cart-pole swing-up (P1 of benchmarks/PROBLEMS.md, N = 100)
  over pole masses m2 (model parameter) and force limits u_max (problem parameter in a path
  constraint), plus one set with u_max = 0 N: then F = 0 is the only admissible control, the
  cart-pole stays hanging at rest and the upright final state is unreachable, so that row must
  come back as a failed row (not a crash). The same sets are also solved on the serial
  executor: the tables must be identical; the row at Kelly's (0.3 kg, 20 N) must have P1's
  J* = 58.888336 N² s.
* A small Monte Carlo of a quadrotor MPC (the Iris, thrust + body rates, RTI) flying to a
  waypoint under an unknown plant mass (1.3..1.7 kg, the controller keeps 1.5 kg) and wind
  (0..6 m/s): the success rate with its exact 95 % confidence interval, and the envelope.

The factories are those of ``examples/batch_factories.py`` (module-level, importable by the
worker processes); the full-size studies are ``examples/batch_cartpole_grid.py`` and
``examples/batch_quadrotor_mc.py``, and the timing is ``benchmarks/batch.py``.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ocp.demos import DemoResult

TITLE = "Batch solves: a swing-up parameter sweep and a quadrotor MPC Monte Carlo"

P1_REFERENCE = 58.888336
"""P1's objective (N² s) at Kelly's m2 = 0.3 kg, u_max = 20 N, found by every tool of the
shared benchmark (benchmarks/PROBLEMS.md)."""

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
"""Where ``batch_factories.py`` lives (the repository's examples folder)."""


def factories() -> Any:
    """The ``examples/batch_factories`` module (its folder is put on ``sys.path``, which the
    process pool's workers inherit)."""
    if not (EXAMPLES / "batch_factories.py").exists():
        raise FileNotFoundError(f"batch demo: {EXAMPLES / 'batch_factories.py'} not found; "
                                "run from a checkout of the repository")
    if str(EXAMPLES) not in sys.path:
        sys.path.insert(0, str(EXAMPLES))
    return importlib.import_module("batch_factories")


def sweep(workers: int = 2) -> tuple[Any, Any, list[dict[str, float]]]:
    """The swing-up sweep on the process pool and on the serial executor, and the sets."""
    from ocp.batch import grid, solve_many

    bf = factories()
    sets = grid(m2=[0.2, 0.3, 0.4], u_max=[10.0, 15.0, 20.0]) + [{"m2": 0.3, "u_max": 0.0}]
    opts = {"transcription": bf.TRANSCRIPTION, "chunk_size": 5, "nlp_options": {"max_iter": 200}}
    pool = solve_many(bf.swingup, sets, executor="process", workers=workers, **opts)
    serial = solve_many(bf.swingup, sets, executor="serial", **opts)
    return pool, serial, sets


def monte_carlo_runs(n: int = 16, workers: int = 2) -> Any:
    """``n`` quadrotor closed loops over mass 1.3..1.7 kg and wind 0..6 m/s (process pool)."""
    from ocp.batch import closed_loop_many, monte_carlo

    bf = factories()
    sets = monte_carlo(n, seed=7, mass=lambda r: r.uniform(1.3, 1.7),
                       wind=lambda r: r.uniform(0.0, 6.0),
                       heading=lambda r: r.uniform(0.0, 2 * np.pi))
    return closed_loop_many(bf.quadrotor_wind, sets, executor="process", workers=workers,
                            chunk_size=4)


def run(outdir: Path) -> DemoResult:
    """Both studies; ok when every feasible swing-up row converged and passed validation,
    the u_max = 0 row failed, the serial and process tables agree, the (0.3 kg, 20 N) row
    has P1's published objective, and every Monte Carlo run completed its task."""
    from ocp.plot.batch import plot_envelope, plot_sweep

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    lines: list[str] = []
    figures: list[Path] = []
    pool, serial, sets = sweep()
    feasible = [r for r in pool.rows if r["u_max"] > 0]
    infeasible = [r for r in pool.rows if r["u_max"] == 0]
    all_ok = all(r["success"] and r.get("valid", False) for r in feasible)
    failed_row = all(not r["success"] for r in infeasible)
    same = all(a["iterations"] == b["iterations"] and (
        (np.isnan(a["objective"]) and np.isnan(b["objective"]))
        or abs(a["objective"] - b["objective"]) <= 1e-9 * abs(b["objective"]))
        for a, b in zip(pool.rows, serial.rows))
    lines.append(f"swing-up sweep (N = 100): {len(sets)} sets in {pool.wall_time:.2f} s on 2 "
                 f"processes ({serial.wall_time:.2f} s serial); {len(feasible)} feasible: "
                 f"{sum(bool(r['success']) for r in feasible)} converged and validated")
    for r in pool.rows:
        obj = f"J = {r['objective']:.5f} N² s" if r["success"] else f"failed ({r['status']})"
        lines.append(f"  m2 = {r['m2']:.2f} kg, u_max = {r['u_max']:4.1f} N: {obj}, "
                     f"{r['iterations']} iterations")
    nominal = next(r for r in pool.rows if (r["m2"], r["u_max"]) == (0.3, 20.0))
    matches = bool(nominal["success"]) and abs(nominal["objective"] - P1_REFERENCE) <= (
        1e-6 * P1_REFERENCE)
    lines.append(f"  u_max = 0 reported as a failed row: {failed_row}; serial and process "
                 f"tables identical: {same}; (0.3 kg, 20 N) matches the published "
                 f"J* = {P1_REFERENCE} (benchmarks/PROBLEMS.md, P1): "
                 f"{matches}")
    grid_only = type(pool)([r for r in pool.rows if r["u_max"] > 0], pool.parameter_names)
    figures.append(outdir / "batch_sweep_objective.png")
    plot_sweep(grid_only, "m2,u_max", "objective", figures[-1],
               title="swing-up objective J [N² s] over m2 [kg] and u_max [N]")

    mc = monte_carlo_runs()
    rate, lo, hi = mc.success_rate()
    errors = [r for r in mc.rows if r["status"] != "ok"]
    lines.append(f"quadrotor MPC Monte Carlo: {len(mc)} runs in {mc.wall_time:.1f} s; success "
                 f"{100 * rate:.1f} %, exact 95 % CI [{100 * lo:.1f} %, {100 * hi:.1f} %]; "
                 f"{len(errors)} runs raised")
    figures.append(outdir / "batch_mc_envelope.png")
    plot_envelope(mc, 2, figures[-1], label="z [m]")
    ok = all_ok and failed_row and same and matches and not errors and rate == 1.0
    return DemoResult("batch", ok, lines, figures)
