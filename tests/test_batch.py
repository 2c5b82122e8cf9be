"""Batch solves: identical tables on every executor, resumption, failures as rows, and the
Monte Carlo success rate with its exact binomial interval."""

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import batch_problems  # noqa: E402

from ocp.batch import BatchResult, closed_loop_many, grid, monte_carlo, solve_many  # noqa: E402
from ocp.errors import InvalidInputError  # noqa: E402
from ocp.solve import OCPSolver  # noqa: E402

SETS = grid(m2=[0.25, 0.3, 0.35], u_max=[15.0, 30.0])


def test_grid_is_serpentine_and_complete():
    g = grid(a=[1, 2, 3], b=[10, 20])
    assert [(r["a"], r["b"]) for r in g] == [(1, 10), (1, 20), (2, 20), (2, 10), (3, 10),
                                             (3, 20)]


@pytest.fixture(scope="module")
def serial_table():
    return solve_many(batch_problems.swingup, SETS, executor="serial", chunk_size=3,
                      validate=False)


def test_rows_equal_independent_single_solves(serial_table):
    solver = OCPSolver(batch_problems.swingup())
    for row in serial_table.rows[:3]:
        pv = np.array(solver.blocks[0].ocp.p_value)
        pv[solver.blocks[0].ocp.model.param_index("m2")] = row["m2"]
        ref = solver.solve(params={"u_max": row["u_max"]}, p=pv)
        assert row["success"]
        assert abs(row["objective"] - ref.cost) < 1e-6 * ref.cost


def test_process_pool_gives_the_same_table(serial_table):
    pool = solve_many(batch_problems.swingup, SETS, executor="process", workers=2,
                      chunk_size=3, validate=False)
    for a, b in zip(serial_table.rows, pool.rows):
        assert (a["m2"], a["u_max"]) == (b["m2"], b["u_max"])
        assert a["iterations"] == b["iterations"]
        assert abs(a["objective"] - b["objective"]) <= 1e-12 * abs(a["objective"])


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_table(serial_table):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        client.upload_file(str(Path(__file__).parent / "batch_problems.py"))
        table = solve_many(batch_problems.swingup, SETS, executor="dask", client=client,
                           chunk_size=3, validate=False)
    for a, b in zip(serial_table.rows, table.rows):
        assert a["iterations"] == b["iterations"]
        assert abs(a["objective"] - b["objective"]) <= 1e-12 * abs(a["objective"])


def test_warm_start_takes_fewer_iterations(serial_table):
    cold = solve_many(batch_problems.swingup, SETS, executor="serial", chunk_size=3,
                      warm_start=False, validate=False)
    assert np.sum(serial_table.column("iterations")) < np.sum(cold.column("iterations"))
    np.testing.assert_allclose(serial_table.column("objective"), cold.column("objective"),
                               rtol=1e-6)


def test_infeasible_set_is_a_failed_row():
    sets = [{"m2": 0.3, "u_max": 20.0}, {"m2": 0.3, "u_max": 0.5}]
    table = solve_many(batch_problems.swingup, sets, executor="serial", chunk_size=1,
                       nlp_options={"max_iter": 150}, validate=False)
    assert table.rows[0]["success"] and not table.rows[1]["success"]
    assert table.rows[1]["status"] and np.isnan(table.rows[1]["objective"])


def test_reported_infeasibility_is_confirmed_from_extra_starts():
    # u_max = -1 asks u <= -1 and u >= 1: infeasible (linear constraints, so every start's
    # restoration phase sees it); u_max = 20 is feasible and keeps its solver status
    sets = [{"m2": 0.3, "u_max": 20.0}, {"m2": 0.3, "u_max": -1.0}]
    table = solve_many(batch_problems.swingup, sets, executor="serial", chunk_size=1,
                       validate=False, feasibility_starts=2, loosens={"u_max": "increasing"})
    ok, bad = table.rows
    assert ok["success"] and ok["status"] == "Solve_Succeeded"
    assert bad["status"] == "infeasible" and not bad["success"]
    assert bad["solver_status"] == "Infeasible_Problem_Detected"
    assert "infeasible, infeasible" in bad["error"] and table.flagged() == []
    # without extra starts there is no evidence: a local failure
    none = solve_many(batch_problems.swingup, sets[1:], executor="serial", validate=False,
                      feasibility_starts=0)
    assert none.rows[0]["status"] == "local failure"


def test_failure_labels_follow_the_documented_rule():
    from ocp.batch import classify_failure

    assert classify_failure(["infeasible", "infeasible", "infeasible"]) == "infeasible"
    assert classify_failure(["infeasible", "failed", "infeasible"]) == "local failure"
    assert classify_failure([]) == "local failure"


def test_objectives_that_contradict_a_looser_bound_are_flagged():
    from ocp.batch import flag_monotonicity

    # synthetic rows: at m2 = 0.3 loosening u_max from 15 to 20 raises the objective
    rows = [{"m2": 0.3, "u_max": 15.0, "objective": 10.0, "success": True},
            {"m2": 0.3, "u_max": 20.0, "objective": 12.0, "success": True},
            {"m2": 0.3, "u_max": 30.0, "objective": 9.0, "success": True},
            {"m2": 0.4, "u_max": 15.0, "objective": 11.0, "success": True},
            {"m2": 0.4, "u_max": 20.0, "objective": 11.0 + 1e-9, "success": True}]
    assert flag_monotonicity(rows, {"u_max": "increasing"}, ["m2", "u_max"]) == 1
    assert "from 15.0 to 20.0" in rows[1]["flag"] and not rows[1]["success"]
    assert all("flag" not in r for i, r in enumerate(rows) if i != 1)
    # "decreasing": a smaller value is looser, so here the 30 -> 20 -> 15 order is checked
    rows2 = [dict(r, success=True) for r in rows[:3]]
    for r in rows2:
        r.pop("flag", None)
    assert flag_monotonicity(rows2, {"u_max": "decreasing"}, ["m2", "u_max"]) == 2
    with pytest.raises(InvalidInputError, match="swept parameter"):
        flag_monotonicity(rows, {"mass": "increasing"}, ["m2", "u_max"])
    with pytest.raises(InvalidInputError, match="increasing"):
        flag_monotonicity(rows, {"u_max": "up"}, ["m2", "u_max"])


def test_real_sweep_is_monotone_in_the_force_limit(serial_table):
    # the swing-up's optimal effort cannot rise when the force limit is loosened: the
    # converged sweep has no flags, and its objectives do decrease with u_max
    rows = [dict(r) for r in serial_table.rows]
    assert flag_monotonicity_count(rows) == 0
    for m2 in (0.25, 0.3, 0.35):
        obj = {r["u_max"]: r["objective"] for r in rows if r["m2"] == m2}
        assert obj[30.0] <= obj[15.0]


def flag_monotonicity_count(rows):
    from ocp.batch import flag_monotonicity

    return flag_monotonicity(rows, {"u_max": "increasing"}, ["m2", "u_max"])


def test_validated_rows():
    # every swept solution is re-simulated: rows pass, and the deviation is the RK4 error
    # of h = 2/60 s (well under the default 1e-3 relative tolerance, but not zero)
    table = solve_many(batch_problems.swingup, SETS[:3], executor="serial", validate=True)
    for row in table.rows:
        assert row["success"] and row["valid"]
        assert 1e-6 < row["max_rel_deviation"] < 1e-3


def _records(path):
    """The parseable records of a results file."""
    out = []
    for raw in path.read_bytes().split(b"\n"):
        try:
            out.append(json.loads(raw.decode())["row"])
        except (UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError):
            pass
    return out


def test_killed_run_resumes_without_redoing_rows(tmp_path):
    # the third chunk blocks until the test kills the run: exactly two rows are on file, on
    # any machine speed (no polling window)
    path = tmp_path / "sweep.jsonl"
    marker = tmp_path / "third-chunk-started"
    script = textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        import batch_problems
        import ocp.batch.sweep as sweep
        original, calls = sweep.solve_chunk, [0]

        def chunk(factory, settings, sets):
            calls[0] += 1
            if calls[0] == 3:
                open({str(marker)!r}, "w").close()
                while True:
                    time.sleep(0.1)
            return original(factory, settings, sets)

        sweep.solve_chunk = chunk
        sweep.solve_many(batch_problems.swingup, {SETS!r}, executor="serial", chunk_size=1,
                         validate=False, path={str(path)!r})
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], env=dict(os.environ))
    try:
        deadline = time.time() + 600
        while not marker.exists() and proc.poll() is None and time.time() < deadline:
            time.sleep(0.05)
        assert marker.exists(), "the run did not reach its third chunk"
    finally:
        proc.kill()
        proc.wait()
    finished = _records(path)
    assert len(finished) == 2
    # the kill may also cut a write: append half a record without its newline
    with path.open("ab") as fh:
        fh.write(b'{"__params__": ["m2", "u_max"], "row": {"m2": 0.3')
    table = solve_many(batch_problems.swingup, SETS, executor="serial", chunk_size=1,
                       validate=False, path=path)
    assert table.resumed == 2 and table.skipped_lines == 1
    rows = _records(path)
    assert len(rows) == len(SETS)             # every row once; none glued to the cut line
    assert len({(r["m2"], r["u_max"]) for r in rows}) == len(SETS)
    fresh = solve_many(batch_problems.swingup, SETS, executor="serial", chunk_size=1,
                       validate=False)
    np.testing.assert_allclose(table.column("objective"), fresh.column("objective"),
                               rtol=1e-9)
    # a malformed line, a JSON line that is no record and non-UTF-8 bytes are skipped too
    with path.open("ab") as fh:
        fh.write(b"\nnot json\n[1, 2]\n\xff\xfe\x00garbage\n")
    again = solve_many(batch_problems.swingup, SETS, executor="serial", chunk_size=1,
                       validate=False, path=path)
    assert again.resumed == len(SETS) and again.skipped_lines == 4
    np.testing.assert_array_equal(again.column("objective"), table.column("objective"))


def test_results_path_that_is_a_directory_is_refused(tmp_path):
    with pytest.raises(InvalidInputError, match="directory"):
        solve_many(batch_problems.swingup, SETS[:1], executor="serial", path=tmp_path)
    with pytest.raises(InvalidInputError, match="does not exist"):
        solve_many(batch_problems.swingup, SETS[:1], executor="serial",
                   path=tmp_path / "missing" / "sweep.jsonl")


def _children(pid):
    """Process ids whose parent is ``pid`` (from /proc)."""
    kids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            kids.append(int(stat.parent.name))
    return kids


def test_dead_worker_gives_failed_rows_and_no_orphans():
    from ocp.batch import run_chunks

    sets = [{"die": 0.0, "k": float(k)} for k in range(6)]
    sets[3]["die"] = 1.0
    chunks = [sets[i:i + 2] for i in range(0, 6, 2)]     # the second chunk holds the crash
    got = []
    results = run_chunks(batch_problems.rows_or_exit, ({},), chunks, executor="process",
                         workers=2, on_rows=got.extend)
    rows = [r for chunk in results for r in chunk]
    assert [r["k"] for r in rows] == [float(k) for k in range(6)]
    assert [r["success"] for r in rows] == [True, True, False, False, True, True]
    assert {rows[2]["status"], rows[3]["status"]} == {"worker died"}
    assert "exited with code 3" in rows[3]["error"]
    assert len(got) == 6                                  # every chunk reported
    workers = {r["pid"] for r in rows if "pid" in r}
    assert workers and not [w for w in workers if w in _children(os.getpid())]  # all reaped
    # a foreign exception of user code is a failed row too, on every executor
    for executor in ("serial", "process"):
        out = run_chunks(batch_problems.rows_or_raise, ({},), chunks, executor=executor,
                         workers=2)
        assert [r["status"] for r in out[1]] == ["error", "error"]
        assert "ZeroDivisionError" in out[1][0]["error"] and out[0][0]["success"]


def test_workers_die_with_their_parent(tmp_path):
    # a parent killed (SIGKILL, no clean-up) while its workers are busy: they exit by
    # themselves (parent-death signal / watchdog) instead of running on as orphans
    ready = tmp_path / "pids"
    script = textwrap.dedent(f"""
        import os, sys, threading, time
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        import batch_problems
        from ocp.batch import run_chunks

        def report():
            time.sleep(1.0)
            open({str(ready)!r}, "w").write(str(os.getpid()))

        threading.Thread(target=report, daemon=True).start()
        run_chunks(batch_problems.block_forever, ({{}},), [[{{"k": 0.0}}], [{{"k": 1.0}}]],
                   executor="process", workers=2)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], env=dict(os.environ))
    try:
        deadline = time.time() + 120
        workers = []
        while time.time() < deadline and len(workers) < 2 and proc.poll() is None:
            if ready.exists():
                workers = _children(proc.pid)
            time.sleep(0.1)
        assert len(workers) == 2, "the parent did not start its two workers"
    finally:
        proc.kill()
        proc.wait()
    deadline = time.time() + 20
    alive = workers
    while alive and time.time() < deadline:
        alive = [w for w in workers if Path(f"/proc/{w}").exists()
                 and "Z" not in Path(f"/proc/{w}/stat").read_text().rsplit(")", 1)[1][:3]]
        time.sleep(0.1)
    assert alive == [], f"orphaned workers {alive} outlived their parent"


def test_scenario_without_x0_is_a_toolbox_error():
    with pytest.raises(InvalidInputError, match="x0"):
        closed_loop_many(batch_problems.no_x0, [{"k": 0.0}], executor="serial")
    with pytest.raises(InvalidInputError, match="x0"):
        closed_loop_many(batch_problems.no_x0, [{"k": 0.0}, {"k": 1.0}], executor="process",
                         workers=2, chunk_size=1)


def test_success_rate_interval_is_the_exact_binomial_one():
    rows = [{"success": i < 7} for i in range(10)]
    rate, lo, hi = BatchResult(rows, []).success_rate()
    assert rate == 0.7
    # Clopper-Pearson bounds for 7/10 from the beta quantiles (published tables: 0.348, 0.933)
    from scipy.stats import beta
    assert abs(lo - beta.ppf(0.025, 7, 4)) < 1e-12 and abs(hi - beta.ppf(0.975, 8, 3)) < 1e-12
    assert abs(lo - 0.3475) < 1e-3 and abs(hi - 0.9333) < 1e-3
    none = BatchResult([{"success": False}] * 10, []).success_rate()
    assert abs(none[2] - (1 - 0.025 ** (1 / 10))) < 1e-12   # closed form for k = 0


def test_closed_loop_monte_carlo(tmp_path):
    sets = monte_carlo(6, seed=1, m2=lambda r: r.uniform(0.25, 0.35),
                       angle=lambda r: r.uniform(0.05, 0.2))
    table = closed_loop_many(batch_problems.stabilise, sets, executor="process", workers=2,
                             chunk_size=3)
    again = closed_loop_many(batch_problems.stabilise, sets, executor="serial", chunk_size=3)
    np.testing.assert_array_equal(table.column("cost"), again.column("cost"))
    rate, lo, hi = table.success_rate()
    assert rate == 1.0 and lo > 0.5
    from ocp.plot.batch import plot_envelope, plot_solve_times, plot_sweep
    plot_envelope(table, 1, tmp_path / "env.png")
    plot_solve_times(table, tmp_path / "times.png", column="median_solve_time")
    plot_sweep(table, "m2,angle", "cost", tmp_path / "map.png")
    assert all((tmp_path / n).stat().st_size > 10000 for n in ("env.png", "times.png",
                                                              "map.png"))


def test_bad_input():
    with pytest.raises(InvalidInputError):
        solve_many(batch_problems.swingup, [], executor="serial")
    with pytest.raises(InvalidInputError, match="names"):
        solve_many(batch_problems.swingup, [{"m2": 0.3}, {"u_max": 2.0}], executor="serial")
    with pytest.raises(InvalidInputError, match="client"):
        solve_many(batch_problems.swingup, [{"m2": 0.3}], executor="dask")
