"""Many solves at once: parameter sweeps of OCPs and Monte Carlo closed-loop runs.

    def make_problem():                      # module-level: it travels to the workers by name
        ocp = OCP(cartpole(), N=100, T=2.0)
        umax = ocp.parameter("u_max", 1, 20.0)
        ...
        return ocp

    table = solve_many(make_problem, grid(m2=[0.2, 0.3, 0.4], u_max=[15, 20]),
                       executor="process", path="sweep.jsonl")
    table.column("objective"); table.plot("m2", "objective")

Problems are built once per worker process by calling the factory, then re-solved with each
parameter set: names are problem parameters (``OCP.parameter``) or model parameters (by the
model's names). The parameter sets are ordered so that neighbours follow each other
(serpentine order through a grid), cut into chunks of ``chunk_size`` and every chunk is solved
by one worker, each solve warm-started from the previous one of its chunk (primal and dual).
The chunks do not depend on the executor, so the serial, process-pool and Dask runs give the
same table. Each finished row is appended to ``path`` (JSON lines); a run given the same path
skips the rows already there, so an interrupted sweep resumes where it stopped. A failed or
infeasible solve is a row with ``status`` and ``success=False``, never an exception.
"""

from __future__ import annotations

import itertools
import json
import os
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ocp.errors import InvalidInputError, SolverError, ToolboxError, UnknownNameError

EXECUTORS = ("serial", "process", "dask")

ProblemFactory = Callable[[], Any]
"""A picklable (module-level) callable returning a fresh ``OCP``."""


def grid(**axes: Sequence[float]) -> list[dict[str, float]]:
    """All combinations of the given parameter values, in serpentine (boustrophedon) order so
    that consecutive sets differ in one parameter by one step: good for warm starts."""
    if not axes:
        raise InvalidInputError("grid: give at least one parameter axis, e.g. grid(m=[1, 2])")
    names = list(axes)
    values = [list(np.atleast_1d(np.asarray(v, dtype=float))) for v in axes.values()]
    for name, vals in zip(names, values):
        if not vals:
            raise InvalidInputError(f"grid: axis {name!r} has no values")
    rows: list[dict[str, float]] = [{}]
    for name, vals in zip(names, values):
        new = []
        for i, r in enumerate(rows):
            seq = vals if i % 2 == 0 else vals[::-1]
            new += [{**r, name: float(v)} for v in seq]
        rows = new
    return rows


def _key(params: Mapping[str, float]) -> str:
    return json.dumps({k: float(params[k]) for k in sorted(params)}, sort_keys=True)


@dataclass
class BatchResult:
    """One row per run: the parameters, then ``status``, ``success``, ``objective``,
    ``final_time``, ``iterations``, ``solve_time``, ``valid`` (validation verdict),
    ``max_rel_deviation`` (worst state deviation in the validation, relative to the state
    scale) and the ``error`` message of a failed run."""

    rows: list[dict[str, Any]]
    parameter_names: list[str]
    wall_time: float = 0.0
    resumed: int = 0
    """rows taken from the results file of an earlier (interrupted) run, not solved again"""

    def __len__(self) -> int:
        return len(self.rows)

    def column(self, name: str) -> np.ndarray:
        """The values of one column over all rows (NaN where missing)."""
        if not any(name in r for r in self.rows):
            raise UnknownNameError(f"column: unknown {name!r}; expected one of "
                                   f"{sorted(set().union(*[r.keys() for r in self.rows]))}")
        vals = [r.get(name, np.nan) for r in self.rows]
        try:
            return np.array([np.nan if v is None else v for v in vals], dtype=float)
        except (TypeError, ValueError):
            return np.array(vals, dtype=object)

    def sorted(self) -> BatchResult:
        """The rows sorted by their parameter values (for comparing runs)."""
        rows = sorted(self.rows, key=lambda r: [r[n] for n in self.parameter_names])
        return BatchResult(rows, self.parameter_names, self.wall_time, self.resumed)

    def success_rate(self, confidence: float = 0.95) -> tuple[float, float, float]:
        """Fraction of successful runs with its Clopper-Pearson (exact) confidence interval.

        The Monte Carlo estimate of the reliability of Mustafa 2015 (the probability that the task
        is completed under the stated conditions)."""
        from scipy.stats import binomtest

        n = len(self.rows)
        if n == 0:
            raise InvalidInputError("success_rate: the table has no rows")
        k = int(sum(bool(r.get("success")) for r in self.rows))
        ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method="exact")
        return k / n, float(ci.low), float(ci.high)

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write the table as CSV."""
        import csv

        cols: list[str] = []
        for r in self.rows:
            cols += [c for c in r if c not in cols]
        out = Path(path)
        with out.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=cols)
            writer.writeheader()
            writer.writerows(self.rows)
        return out

    def plot(self, x: str, y: str = "objective", path: Any = None, **options: Any) -> Any:
        """A metric against one parameter (``x``) or a map over two (``x="a,b"``)."""
        from ocp.plot_batch import plot_sweep

        return plot_sweep(self, x, y, path, **options)


# ---------------------------------------------------------------------- workers
_WORKER_CACHE: dict[tuple[str, str], Any] = {}


IPOPT_WARM_START = {"warm_start_init_point": "yes", "mu_init": 1e-3,
                    "warm_start_bound_push": 1e-9, "warm_start_mult_bound_push": 1e-9,
                    "warm_start_slack_bound_push": 1e-9}
"""IPOPT options of the warm-started solves: use the given multipliers and start the barrier
low. Without them IPOPT drops the duals (8 iterations to re-solve a problem from its own
solution instead of 1); with them a cold solve from zero multipliers gets slower, hence two
solvers per worker."""


def _solver_for(factory: ProblemFactory, settings: Mapping[str, Any],
                warm: bool = False) -> Any:
    """The worker's OCPSolver for ``factory`` (the warm-start variant when ``warm``), built
    on first use and kept for the process."""
    from ocp.solve import OCPSolver

    key = (f"{factory.__module__}.{getattr(factory, '__qualname__', repr(factory))}",
           json.dumps(settings, sort_keys=True, default=str) + ("/warm" if warm else ""))
    if key not in _WORKER_CACHE:
        problem = factory()
        tr = settings.get("transcription")
        opts = dict(settings.get("nlp_options", {}))
        if warm and settings.get("solver", "ipopt") == "ipopt":
            user = dict(opts.get("options") or {})
            user["ipopt"] = {**IPOPT_WARM_START, **dict(user.get("ipopt") or {})}
            opts["options"] = user
        _WORKER_CACHE[key] = OCPSolver(problem, tr, settings.get("solver", "ipopt"), **opts)
    return _WORKER_CACHE[key]


def _split(solver: Any, params: Mapping[str, float]) -> tuple[dict[str, Any], np.ndarray]:
    """Problem parameters by name, and the model parameter vector with the named ones set."""
    ocp = solver.blocks[0].ocp
    pv = np.array(ocp.p_value, dtype=float)
    problem_params: dict[str, Any] = {}
    for name, value in params.items():
        if name in ocp.params:
            problem_params[name] = value
        elif name in ocp.model.param_names:
            pv[ocp.model.param_index(name)] = float(value)
        else:
            raise UnknownNameError(
                f"parameter {name!r}: expected a problem parameter {list(ocp.params)} or a model "
                f"parameter {list(ocp.model.param_names)}")
    return problem_params, pv


def solve_chunk(factory: ProblemFactory, settings: Mapping[str, Any],
                chunk: Sequence[Mapping[str, float]]) -> list[dict[str, Any]]:
    """Solve the parameter sets of one chunk in order, each warm-started (primal and dual)
    from the previous one, the first and any after a failure cold. A warm solve that fails is
    retried cold before it becomes a failed row. Returns one row per set; never raises for a
    failed solve."""
    cold = _solver_for(factory, settings)
    use_warm = bool(settings.get("warm_start", True))
    hot = _solver_for(factory, settings, warm=True) if use_warm else cold
    rows = []
    prev = None
    for params in chunk:
        row: dict[str, Any] = {**params}
        start = time.perf_counter()
        try:
            problem_params, pv = _split(cold, params)
            traj = None
            if prev is not None:
                hot.last = prev
                try:
                    traj = hot.solve(params=problem_params, p=pv, warm_start=True)
                    prev = hot.last
                except SolverError:
                    traj = None
            if traj is None:
                traj = cold.solve(params=problem_params, p=pv)
                prev = cold.last
            row.update(status=str(traj.stats.get("status", "")), success=bool(traj.converged),
                       objective=float(traj.cost), final_time=float(traj.final_time),
                       iterations=int(traj.stats.get("iterations", -1)),
                       solve_time=float(traj.stats.get("solve_time", np.nan)))
            if settings.get("validate", True):
                report = traj.validate(p=pv)
                row.update(valid=bool(report.ok),
                           max_rel_deviation=float(np.max(report.max_rel_deviation)))
                row["success"] = row["success"] and row["valid"]
            if not use_warm:
                prev = None
        except SolverError as exc:
            row.update(status=exc.status or "failed", success=False, objective=np.nan,
                       final_time=np.nan, iterations=int(exc.stats.get("iter_count", -1)),
                       solve_time=np.nan, valid=False, error=str(exc).splitlines()[0])
            prev = None
        except ToolboxError as exc:
            row.update(status="error", success=False, objective=np.nan, final_time=np.nan,
                       iterations=-1, solve_time=np.nan, valid=False,
                       error=str(exc).splitlines()[0])
            prev = None
        row["wall_time"] = time.perf_counter() - start
        rows.append(row)
    return rows


# ---------------------------------------------------------------------- driver
def _load_done(path: Path | None) -> dict[str, dict[str, Any]]:
    done: dict[str, dict[str, Any]] = {}
    if path is None or not path.exists():
        return done
    for line in path.read_text().splitlines():
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            continue  # a line cut by an interruption
        row = rec["row"]
        done[_key({n: row[n] for n in rec["__params__"]})] = row
    return done


def _append(path: Path | None, names: list[str], rows: Iterable[dict[str, Any]]) -> None:
    if path is None:
        return
    with path.open("a") as fh:
        for row in rows:
            fh.write(json.dumps({"__params__": names, "row": _json_row(row)}) + "\n")
        fh.flush()
        os.fsync(fh.fileno())


def _json_row(row: Mapping[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in row.items():
        if isinstance(v, (np.floating, float)):
            out[k] = None if not np.isfinite(v) else float(v)
        elif isinstance(v, (np.integer,)):
            out[k] = int(v)
        elif isinstance(v, np.bool_):
            out[k] = bool(v)
        else:
            out[k] = v
    return out


def run_chunks(task: Callable[..., list[dict[str, Any]]], args: tuple[Any, ...],
               chunks: list[list[Mapping[str, float]]], *, executor: str | Any = "process",
               workers: int | None = None, client: Any = None,
               on_rows: Callable[[list[dict[str, Any]]], None] | None = None
               ) -> list[list[dict[str, Any]]]:
    """Run ``task(*args, chunk)`` for every chunk on the executor; results in chunk order."""
    results: list[list[dict[str, Any]] | None] = [None] * len(chunks)
    if not chunks:
        return []
    if executor == "serial":
        for i, ch in enumerate(chunks):
            results[i] = task(*args, ch)
            if on_rows:
                on_rows(results[i])
    elif executor == "process":
        n = workers or os.cpu_count() or 1
        with ProcessPoolExecutor(max_workers=min(n, len(chunks))) as pool:
            futs = {pool.submit(task, *args, ch): i for i, ch in enumerate(chunks)}
            for fut in as_completed(futs):
                i = futs[fut]
                results[i] = fut.result()
                if on_rows:
                    on_rows(results[i])
    elif executor == "dask":
        if client is None:
            raise InvalidInputError("executor='dask': pass client=distributed.Client(...) (for "
                                    "a local test: Client(LocalCluster(n_workers=2)))")
        from distributed import as_completed as dask_completed

        futs = [client.submit(task, *args, ch, pure=False) for ch in chunks]
        index = {f.key: i for i, f in enumerate(futs)}
        for fut in dask_completed(futs):
            i = index[fut.key]
            results[i] = fut.result()
            if on_rows:
                on_rows(results[i])
    else:
        raise UnknownNameError(f"executor: unknown {executor!r}; expected one of "
                               f"{list(EXECUTORS)}")
    return [r or [] for r in results]


def solve_many(factory: ProblemFactory, parameter_sets: Sequence[Mapping[str, float]], *,
               transcription: Any = None, solver: str = "ipopt",
               nlp_options: Mapping[str, Any] | None = None, executor: str = "process",
               workers: int | None = None, client: Any = None, chunk_size: int = 8,
               warm_start: bool = True, validate: bool = True,
               path: str | os.PathLike[str] | None = None,
               progress: bool | None = None) -> BatchResult:
    """Solve the OCP of ``factory`` for every parameter set (see the module docstring).

    Args:
        factory: module-level callable returning the ``OCP`` (built once per worker).
        parameter_sets: list of {name: value} (e.g. from ``grid``); all with the same names.
        transcription, solver, nlp_options: as for ``OCPSolver`` (a transcription *object*
            must be picklable; the default is multiple shooting).
        executor: ``"serial"``, ``"process"`` (local process pool, ``workers`` defaults to the
            cores) or ``"dask"`` (give ``client``, a ``distributed.Client``).
        chunk_size: parameter sets per task; warm starts run along a chunk.
        warm_start: warm-start each solve from the previous one of its chunk.
        validate: validate every solution by simulation (``Trajectory.validate``).
        path: JSON-lines file the rows are appended to; rows already there are not redone.
        progress: show a progress bar (default: on a tty).
    """
    sets, names = _check_sets(parameter_sets, chunk_size)
    file = Path(path) if path is not None else None
    done = _load_done(file)
    todo = [s for s in sets if _key(s) not in done]
    chunks = [todo[i:i + chunk_size] for i in range(0, len(todo), chunk_size)]
    settings = {"transcription": transcription, "solver": solver,
                "nlp_options": dict(nlp_options or {}), "warm_start": warm_start,
                "validate": validate}
    bar = _progress(len(todo), progress, "solves")

    def record(rows: list[dict[str, Any]]) -> None:
        _append(file, names, rows)
        if bar is not None:
            bar.update(len(rows))

    start = time.perf_counter()
    results = run_chunks(solve_chunk, (factory, settings), chunks, executor=executor,
                         workers=workers, client=client, on_rows=record)
    if bar is not None:
        bar.close()
    new = {_key({n: r[n] for n in names}): r for rows in results for r in rows}
    table = [new.get(_key(s)) or done[_key(s)] for s in sets]
    return BatchResult(table, names, time.perf_counter() - start, len(sets) - len(todo))


def _check_sets(parameter_sets: Sequence[Mapping[str, float]], chunk_size: int
                ) -> tuple[list[dict[str, float]], list[str]]:
    """The parameter sets as dicts, all with the same names, and a valid chunk size."""
    sets = [dict(s) for s in parameter_sets]
    if not sets:
        raise InvalidInputError("parameter_sets: expected at least one parameter set")
    names = sorted(sets[0])
    for s in sets:
        if sorted(s) != names:
            raise InvalidInputError(f"parameter_sets: every set needs the names {names}, got "
                                    f"{sorted(s)}")
    if not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise InvalidInputError(f"chunk_size: expected an integer >= 1, got {chunk_size!r}")
    return sets, names


def _progress(total: int, progress: bool | None, unit: str) -> Any:
    import sys

    show = progress if progress is not None else sys.stderr.isatty()
    if not show or total == 0:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit=unit)


# ---------------------------------------------------------------------- Monte Carlo MPC
ScenarioFactory = Callable[[Mapping[str, float]], Mapping[str, Any]]
"""(parameters) -> {"plant", "controller", "x0", "duration", optional closed_loop kwargs,
optional "success": callable(log) -> bool}."""


def closed_loop_chunk(factory: ScenarioFactory, settings: Mapping[str, Any],
                      chunk: Sequence[Mapping[str, float]]) -> list[dict[str, Any]]:
    """Run the closed loops of one chunk; one row per run, failures as rows."""
    from ocp.mpc import closed_loop

    rows = []
    for params in chunk:
        row: dict[str, Any] = {**params}
        start = time.perf_counter()
        try:
            sc = dict(factory(params))
            success = sc.pop("success", None)
            plant, ctrl = sc.pop("plant"), sc.pop("controller")
            x0, duration = sc.pop("x0"), sc.pop("duration")
            log = closed_loop(plant, ctrl, x0, duration, **sc)
            ok = bool(success(log)) if success is not None else log.failures == 0
            row.update(status="ok", success=ok, cost=float(log.cost) if log.cost is not None
                       else np.nan, failures=log.failures,
                       median_solve_time=float(np.median(log.extras["solve_time"])),
                       max_solve_time=float(np.max(log.extras["solve_time"])))
            if settings.get("keep_trajectories", True):
                row["t"] = log.t.tolist()
                row["x"] = log.x.tolist()
        except ToolboxError as exc:
            row.update(status="error", success=False, cost=np.nan, failures=-1,
                       error=str(exc).splitlines()[0])
        row["wall_time"] = time.perf_counter() - start
        rows.append(row)
    return rows


def closed_loop_many(factory: ScenarioFactory, parameter_sets: Sequence[Mapping[str, float]],
                     *, executor: str = "process", workers: int | None = None,
                     client: Any = None, chunk_size: int = 4,
                     path: str | os.PathLike[str] | None = None,
                     keep_trajectories: bool = True, progress: bool | None = None
                     ) -> BatchResult:
    """Monte Carlo / sweep of closed-loop runs: ``factory(params)`` builds each scenario.

    Rows hold ``success`` (the scenario's ``success(log)`` or no fallback step), ``cost``,
    ``failures`` and solve times; ``keep_trajectories`` also stores t and x for envelopes
    (``ocp.plot_batch.plot_envelope``). The factory is called in the worker (controllers are
    built there) and must be module-level (picklable by name).
    """
    sets, names = _check_sets(parameter_sets, chunk_size)
    file = Path(path) if path is not None else None
    done = _load_done(file)
    todo = [s for s in sets if _key(s) not in done]
    chunks = [todo[i:i + chunk_size] for i in range(0, len(todo), chunk_size)]
    bar = _progress(len(todo), progress, "runs")

    def record(rows: list[dict[str, Any]]) -> None:
        _append(file, names, rows)
        if bar is not None:
            bar.update(len(rows))

    start = time.perf_counter()
    results = run_chunks(closed_loop_chunk, (factory, {"keep_trajectories": keep_trajectories}),
                         chunks, executor=executor, workers=workers, client=client,
                         on_rows=record)
    if bar is not None:
        bar.close()
    new = {_key({n: r[n] for n in names}): r for rows in results for r in rows}
    table = [new.get(_key(s)) or done[_key(s)] for s in sets]
    return BatchResult(table, names, time.perf_counter() - start, len(sets) - len(todo))


def monte_carlo(n: int, seed: int = 0, **distributions: Callable[[np.random.Generator], float]
                ) -> list[dict[str, float]]:
    """``n`` parameter sets drawn from ``distributions`` (name -> rng -> value), seeded,
    each with its own ``seed`` entry for the run's noise."""
    if n < 1:
        raise InvalidInputError(f"n: expected >= 1 runs, got {n}")
    rng = np.random.default_rng(seed)
    return [{**{k: float(d(rng)) for k, d in distributions.items()}, "seed": float(i)}
            for i in itertools.islice(itertools.count(), n)]
