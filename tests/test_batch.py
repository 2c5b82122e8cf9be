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


def test_validated_rows():
    # every swept solution is re-simulated: rows pass, and the deviation is the RK4 error
    # of h = 2/60 s (well under the default 1e-3 relative tolerance, but not zero)
    table = solve_many(batch_problems.swingup, SETS[:3], executor="serial", validate=True)
    for row in table.rows:
        assert row["success"] and row["valid"]
        assert 1e-6 < row["max_rel_deviation"] < 1e-3


def test_killed_run_resumes_without_redoing_rows(tmp_path):
    path = tmp_path / "sweep.jsonl"
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        import batch_problems
        from ocp.batch import solve_many, grid
        solve_many(batch_problems.swingup, grid(m2=[0.25, 0.3, 0.35], u_max=[15.0, 30.0]),
                   executor="serial", chunk_size=1, validate=False, path={str(path)!r})
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], env=dict(os.environ))
    deadline = time.time() + 120
    while time.time() < deadline:
        if path.exists() and len(path.read_text().splitlines()) >= 2:
            break
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    proc.kill()
    proc.wait()
    finished = [json.loads(line)["row"] for line in path.read_text().splitlines()
                if line.strip()]
    assert 2 <= len(finished) < len(SETS), "the run was not interrupted half-way"
    table = solve_many(batch_problems.swingup, SETS, executor="serial", chunk_size=1,
                       validate=False, path=path)
    assert table.resumed == len(finished)
    lines = path.read_text().splitlines()
    assert len(lines) == len(SETS)             # every row written exactly once
    fresh = solve_many(batch_problems.swingup, SETS, executor="serial", chunk_size=1,
                       validate=False)
    np.testing.assert_allclose(table.column("objective"), fresh.column("objective"),
                               rtol=1e-9)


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
