"""Cart-pole swing-up over a grid of pole masses and force limits (``ocp.batch.solve_many``).

The problem is P1 of benchmarks/PROBLEMS.md (Kelly 2017; multiple shooting, one RK4 step per
interval, N = 100, T = 2 s, min ∫ F² dt from hanging at q1 = 0 to upright at rest at q1 = 1 m,
|q1| <= 2 m), built by ``examples/batch_factories.swingup``: the force limit |F| <= u_max is a
problem parameter in a path constraint and the pole mass is the model parameter m2. The grid
spans m2 = 0.15..0.45 kg and u_max = 6..20 N; at Kelly's values (0.3 kg, 20 N) the optimum is
J* = 58.888336 N² s with a peak force of 13.9 N, so the force limit is active below ~14 N,
and below ~8 N the swing-up within 2 s on the track is no longer found (IPOPT reports the
problem locally infeasible: those are failed rows, not crashes).

Each worker of the process pool builds the solver once and re-solves along its chunk of the
serpentine grid, warm-started from the previous neighbour; every solution is validated by
re-simulation (``Trajectory.validate``). The rows are appended to a JSON-lines file: run the
script again with ``--resume`` after an interruption and only the missing rows are solved.

Note that P1 has several local minima: a warm-started chain of solves can settle in another
(often better) local minimum than a solve from P1's linear guess at the same parameters.

With ``--dask`` the same call runs on a Dask ``LocalCluster`` of two worker processes (on a
real cluster, connect the ``Client`` to its scheduler instead): ``client.upload_file`` ships
``batch_factories.py`` to the workers so that they can import the factory by name.

Run: .venv/bin/python examples/batch_cartpole_grid.py [OUTDIR] [--resume] [--serial | --dask]
     -> OUTDIR/batch_cartpole_objective.png, batch_cartpole_success.png,
        batch_cartpole_solve_times.png, batch_cartpole.jsonl, batch_cartpole.csv
        (default OUTDIR: examples/out/)
"""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import batch_factories as bf  # noqa: E402

from ocp.batch import BatchResult, grid, solve_many  # noqa: E402
from ocp.plot.batch import plot_solve_times, plot_sweep  # noqa: E402

M2 = np.round(np.linspace(0.15, 0.45, 7), 3)
"""Pole masses, kg."""
U_MAX = np.linspace(6.0, 20.0, 8)
"""Force limits, N."""


def sweep(executor: str, path: Path) -> BatchResult:
    """The grid on ``executor`` ("serial", "process" or "dask": a local Dask cluster)."""
    sets = grid(m2=M2, u_max=U_MAX)
    options = {"transcription": bf.TRANSCRIPTION, "chunk_size": 8,
               "nlp_options": {"max_iter": 300}, "path": path}
    if executor != "dask":
        return solve_many(bf.swingup, sets, executor=executor, **options)
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        client.upload_file(bf.__file__)
        return solve_many(bf.swingup, sets, executor="dask", client=client, **options)


def main(outdir: Path, resume: bool = False, executor: str = "process") -> int:
    import matplotlib

    matplotlib.use("Agg")
    outdir.mkdir(parents=True, exist_ok=True)
    path = outdir / "batch_cartpole.jsonl"
    if not resume and path.exists():
        path.unlink()
    table = sweep(executor, path)
    ok = table.column("success").astype(bool)
    print(f"{len(table)} swing-ups ({table.resumed} resumed from {path.name}) in "
          f"{table.wall_time:.1f} s on the {executor} executor: {int(ok.sum())} solved and "
          f"validated, {int((~ok).sum())} failed")
    width = 9
    print("objective J [N² s] (--- : no solution); rows m2 [kg], columns u_max [N]")
    print(" m2 \\ u_max " + "".join(f"{u:>{width}.1f}" for u in U_MAX))
    by = {(r["m2"], r["u_max"]): r for r in table.rows}
    for m2 in M2:
        cells = []
        for u in U_MAX:
            r = by[(float(m2), float(u))]
            cells.append(f"{r['objective']:>{width}.3f}" if r["success"] else f"{'---':>{width}}")
        print(f"{m2:>11.3f} " + "".join(cells))
    nominal = by[(0.3, 20.0)]
    print(f"nominal (m2 = 0.3 kg, u_max = 20 N): J = {nominal['objective']:.6f} "
          f"(P1 reference 58.888336), validated: {nominal['valid']}")
    failed_valid = [r for r in table.rows if r["status"] == "Solve_Succeeded" and not r["valid"]]
    for r in failed_valid:
        print(f"  converged but failed validation: m2 = {r['m2']}, u_max = {r['u_max']}, "
              f"max rel. deviation {r['max_rel_deviation']:.2e}")
    st = table.column("solve_time")
    print(f"solver time per swing-up: median {1e3 * np.nanmedian(st):.1f} ms, "
          f"max {1e3 * np.nanmax(st):.1f} ms; iterations median "
          f"{np.median(table.column('iterations')):.0f}")
    figs = [plot_sweep(table, "m2,u_max", "objective", outdir / "batch_cartpole_objective.png",
                       title="cart-pole swing-up: objective J [N² s]"),
            plot_sweep(table, "m2,u_max", "iterations", outdir / "batch_cartpole_success.png",
                       title=f"success map ({int(ok.sum())}/{ok.size} solved and validated; "
                             "x: failed), colour: iterations"),
            plot_solve_times(table, outdir / "batch_cartpole_solve_times.png")]
    del figs
    table.to_csv(outdir / "batch_cartpole.csv")
    print("figures: " + ", ".join(str(outdir / n) for n in (
        "batch_cartpole_objective.png", "batch_cartpole_success.png",
        "batch_cartpole_solve_times.png")))
    nominal_ok = nominal["success"] and abs(nominal["objective"] - 58.888336) < 1e-5 * 58.888336
    return 0 if nominal_ok and ok.sum() > 0 else 1


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    default = Path(__file__).resolve().parent / "out"
    chosen = [e for e in ("serial", "dask") if f"--{e}" in sys.argv]
    sys.exit(main(Path(args[0]) if args else default, "--resume" in sys.argv,
                  chosen[0] if chosen else "process"))
