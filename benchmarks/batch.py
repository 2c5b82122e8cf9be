"""Benchmark of ``ocp.batch.solve_many``: 200 cart-pole swing-ups on three executors.

The problem is P1 of benchmarks/PROBLEMS.md (multiple shooting, one RK4 step per
interval, N = 100, T = 2 s, P1's linear initial guess, IPOPT with MUMPS, tol = 1e-8) built by
``examples/batch_factories.swingup``: the force limit |F| <= u_max is a problem parameter (a
path constraint) and the pole mass m2 a model parameter. The 200 parameter sets are the grid
m2 = 0.2..0.4 kg (20 values) x u_max = 10..20 N (10 values) around P1's (0.3 kg, 20 N), in
``grid``'s serpentine order, cut into chunks of ``--chunk`` sets (the same chunks on every
executor). Every solution is validated by re-simulation unless ``--no-validate``.

Executors, timed in one run on the same machine: ``serial`` (this process), ``process``
(``concurrent.futures`` pool of ``--workers`` processes) and ``dask`` (a ``distributed``
``LocalCluster`` of ``--workers`` single-threaded worker processes, started before the clock
and given the factory module with ``client.upload_file``). Each executor sweeps warm
(each solve of a chunk starts from the previous solution, primal and dual) and cold (every solve
from P1's guess). The solver is built once per worker process before the timed sweeps (a
2-set warm-up sweep on each executor; the process pool's forked workers inherit the built
solver of this process), so the timings compare sweeping, not building.

Reported per sweep: wall time, throughput (solves/s), speed-up over the serial sweep of the
same kind and speed-up per worker (ideal 1.0; the goal of issue 9 is >= 0.9), the CPU seconds
of every process involved and the "CPU-bound" speed-up serial CPU / (CPU / workers) (what the
speed-up would be with one idle core per worker and balanced chunks: on a machine shared with
other jobs the wall-clock speed-up mostly measures the others' load), summed NLP iterations,
IPOPT's wall time and time per iteration, rows that succeeded, rows identical to the serial
table (iterations and objective to 1e-9), and the warm / cold speed-up of each executor in wall
and CPU time (goal >= 2x); for Dask also the busiest worker's CPU time (chunk balance).

A third start, ``warm+ipopt``, is warm with IPOPT's own warm-start options as well
(``warm_start_init_point``, small ``mu_init`` and bound pushes; off with ``--no-ipopt-warm``),
passed through ``nlp_options``: without them IPOPT ignores the given multipliers and pushes the
start away from its bounds (see the report of benchmarks/README.md).

    .venv/bin/python benchmarks/batch.py [--chunk 20] [--workers 2] [--repeats 3]
                                         [--no-validate] [--no-dask] [--no-ipopt-warm]

The sweeps run round-robin (every executor and start in each round) and the best wall time
and best CPU time of the rounds are reported, so that load changes on a shared machine hit
every configuration alike.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
from pathlib import Path
from typing import Any

# This file's folder holds benchmarks/ocp.py: keep it off sys.path so that ``import ocp``
# finds the toolbox; the factories come from examples/.
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
_EXAMPLES = _HERE.parent / "examples"
sys.path.insert(0, str(_EXAMPLES))

import batch_factories as bf  # noqa: E402
import numpy as np  # noqa: E402

from ocp.batch import BatchResult, grid, solve_many  # noqa: E402

SETS = grid(m2=np.round(np.linspace(0.2, 0.4, 20), 6), u_max=np.linspace(10.0, 20.0, 10))
"""The 200 parameter sets (serpentine order)."""

IPOPT_WARM = {"warm_start_init_point": "yes", "mu_init": 1e-3, "warm_start_bound_push": 1e-9,
              "warm_start_mult_bound_push": 1e-9, "warm_start_slack_bound_push": 1e-9}
"""IPOPT options of the ``--ipopt-warm`` sweep."""


def _options(kind: str) -> dict[str, Any]:
    return {"options": {"ipopt": IPOPT_WARM}} if kind == "warm+ipopt" else {}


def sweep(executor: str, warm: bool, args: argparse.Namespace, client: Any = None,
          sets: list[dict[str, float]] | None = None, nlp_options: dict | None = None,
          chunk: int | None = None) -> BatchResult:
    """One timed sweep (``BatchResult.wall_time`` is its wall time)."""
    opts = {"max_iter": 500, **(nlp_options or {})}
    return solve_many(bf.swingup, SETS if sets is None else sets,
                      transcription=bf.TRANSCRIPTION, executor=executor, workers=args.workers,
                      client=client, chunk_size=chunk or args.chunk, warm_start=warm,
                      validate=not args.no_validate, nlp_options=opts, progress=False)


def same_table(a: BatchResult, b: BatchResult) -> int:
    """Rows with the same iterations and objective (to 1e-9 relative) in both tables."""
    n = 0
    for ra, rb in zip(a.rows, b.rows):
        oa, ob = ra["objective"], rb["objective"]
        same_obj = (np.isnan(oa) and np.isnan(ob)) or abs(oa - ob) <= 1e-9 * abs(ob)
        n += int(ra["iterations"] == rb["iterations"] and same_obj)
    return n


def load() -> str:
    """The 1, 5 and 15 min load averages (other jobs share this machine)."""
    return "load {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())


def cpu_clock(client: Any = None) -> dict[str, float]:
    """CPU seconds so far of this process, its reaped children (the process pool's workers
    after the pool is shut down) and of each Dask worker."""
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = {"self": time.process_time(), "children": ch.ru_utime + ch.ru_stime}
    if client is not None:
        out.update({f"dask:{k}": v for k, v in client.run(time.process_time).items()})
    return out


def timed(fn: Any, client: Any = None) -> tuple[BatchResult, float, float, float]:
    """Run ``fn()``; its result, the total CPU s, and the largest and summed CPU s of the Dask
    worker processes (NaN without Dask)."""
    a = cpu_clock(client)
    res = fn()
    b = cpu_clock(client)
    d = {k: b[k] - a.get(k, 0.0) for k in b}
    workers = [v for k, v in d.items() if k.startswith("dask:")]
    total = sum(d.values())
    if not workers:
        return res, total, np.nan, np.nan
    return res, total, max(workers), sum(workers)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--chunk", type=int, default=20, help="parameter sets per chunk")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--no-validate", action="store_true", help="skip validation")
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--no-ipopt-warm", action="store_true")
    ap.add_argument("--repeats", type=int, default=3, help="rounds; the best of each is kept")
    args = ap.parse_args()
    cores = os.cpu_count() or 1
    print(f"{len(SETS)} cart-pole swing-ups (P1, N = 100, IPOPT/MUMPS), chunks of {args.chunk}, "
          f"{args.workers} workers on {cores} cores, validation "
          f"{'off' if args.no_validate else 'on'}; {load()}", flush=True)
    results: dict[tuple[str, str], BatchResult] = {}
    executors = ["serial", "process"] + ([] if args.no_dask else ["dask"])
    client = cluster = None
    if not args.no_dask:
        import distributed

        t0 = time.perf_counter()
        cluster = distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                           processes=True, dashboard_address=None)
        client = distributed.Client(cluster)
        client.upload_file(str(_EXAMPLES / "batch_factories.py"))
        print(f"dask LocalCluster of {args.workers} workers started in "
              f"{time.perf_counter() - t0:.1f} s (not timed)", flush=True)
    kinds = ["cold", "warm"] + ([] if args.no_ipopt_warm else ["warm+ipopt"])
    best: dict[tuple[str, str], tuple[float, float, float, float]] = {}
    try:
        for ex in executors:
            # build the solvers in every worker before the clock (2 sets per worker)
            t0 = time.perf_counter()
            for kind in kinds[1:]:
                sweep(ex, True, args, client, sets=SETS[:2 * args.workers], chunk=2,
                      nlp_options=_options(kind))
            print(f"{ex}: warm-up (solver builds) {time.perf_counter() - t0:.1f} s", flush=True)
        for rep in range(args.repeats):
            for ex in executors:
                for kind in kinds:
                    res, c_total, c_max, c_workers = timed(
                        lambda: sweep(ex, kind != "cold", args, client,  # noqa: B023
                                      nlp_options=_options(kind)),  # noqa: B023
                        client if ex == "dask" else None)
                    results[(ex, kind)] = res
                    old = best.get((ex, kind), (np.inf,) * 4)
                    best[(ex, kind)] = (min(old[0], res.wall_time), min(old[1], c_total),
                                        min(old[2], c_max), min(old[3], c_workers))
                    print(f"  round {rep + 1}: {ex:7s} {kind:10s} {res.wall_time:6.2f} s wall, "
                          f"{c_total:6.2f} s CPU, {int(res.column('success').sum())}/{len(res)}"
                          f" succeeded; {load()}", flush=True)
    finally:
        if client is not None:
            client.close()
            cluster.close()
    wall = {k: v[0] for k, v in best.items()}
    cpu = {k: (v[1], v[2], v[3]) for k, v in best.items()}

    print(f"\nbest of {args.repeats} rounds (wall and CPU separately)")
    hdr = (f"{'executor':8s} {'start':10s} | {'wall s':>7s} {'solves/s':>8s} {'speed-up':>8s} "
           f"{'per worker':>10s} | {'CPU s':>6s} {'CPU-bound':>9s} | {'iters':>6s} "
           f"{'IPOPT s':>7s} {'ok':>7s} {'=serial':>7s}")
    print(hdr)
    print("-" * len(hdr))
    for ex in executors:
        for kind in kinds:
            r = results[(ex, kind)]
            base = results[("serial", kind)]
            speed = wall[("serial", kind)] / wall[(ex, kind)]
            nw = 1 if ex == "serial" else args.workers
            c_total = cpu[(ex, kind)][0]
            bound = cpu[("serial", kind)][0] / (c_total / nw)
            it = float(np.sum(r.column("iterations")))
            ipopt = float(np.nansum(r.column("solve_time")))
            print(f"{ex:8s} {kind:10s} | {wall[(ex, kind)]:7.2f} "
                  f"{len(r) / wall[(ex, kind)]:8.1f} {speed:8.2f} {speed / nw:10.2f} | "
                  f"{c_total:6.2f} {bound:9.2f} | {it:6.0f} {ipopt:7.2f} "
                  f"{int(r.column('success').sum()):3d}/{len(r):3d} "
                  f"{same_table(r, base):3d}/{len(r):3d}")
    print()
    for ex in executors:
        c = results[(ex, "cold")]
        for kind in kinds[1:]:
            w = results[(ex, kind)]
            iw, ic = np.sum(w.column("iterations")), np.sum(c.column("iterations"))
            tw, tc = np.nansum(w.column("solve_time")), np.nansum(c.column("solve_time"))
            print(f"{kind} / cold, {ex:7s}: wall {wall[(ex, 'cold')] / wall[(ex, kind)]:.2f}x "
                  f"faster, CPU {cpu[(ex, 'cold')][0] / cpu[(ex, kind)][0]:.2f}x less, "
                  f"iterations {ic / iw:.2f}x fewer, IPOPT time {tc / tw:.2f}x less")
    for kind in kinds:
        if ("dask", kind) in cpu:
            _, c_max, c_workers = cpu[("dask", kind)]
            print(f"dask {kind}: busiest worker {c_max:.2f} CPU s of {c_workers:.2f} (balance "
                  f"{c_workers / (args.workers * c_max):.2f}; speed-up bound with idle cores "
                  f"{cpu[('serial', kind)][0] / c_max:.2f} on {args.workers} workers)")
    c = results[("serial", "cold")]
    for kind in kinds[1:]:
        w = results[("serial", kind)]
        oc, ow = c.column("objective"), w.column("objective")
        differ = np.abs(ow - oc) > 1e-6 * np.abs(oc)
        print(f"{kind} and cold objectives differ (another local minimum) at "
              f"{int(np.sum(differ))} of {len(SETS)} sets")
    rows = np.sum(c.column("wall_time"))
    ipopt = np.nansum(c.column("solve_time"))
    print(f"cold serial, last round: per row {1e3 * rows / len(c):.1f} ms wall, of which IPOPT "
          f"{1e3 * ipopt / len(c):.1f} ms (the rest: "
          f"{'validation by re-simulation, ' if not args.no_validate else ''}parameter "
          "handling, decoding; the same for warm rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
