"""Benchmark P3 (benchmarks/PROBLEMS.md): time-optimal parametrisation of the
6-DOF spline path with joint velocity and acceleration limits, 100 and 1000 grid points.

Tools, all in this one run (same machine, same load):
  ours            ocp.timing.parametrize (dense constraints, checked, corrected) on the
                  uniform P3 grid
  ours (Chebyshev grid)  the same with its default grid of as many points (denser at the
                  ends; not the P3 grid, shown for the duration it reaches)
  ours (Chebyshev, refine)  the Chebyshev grid with one refinement pass inserting N/4
                  points where the profile switches between limits (``refine=N // 4``)
  toppra          toppra Interpolation discretisation, seidel, ParametrizeConstAccel
  toppra-colloc   toppra Collocation discretisation, same settings
  casadi-nlp      ocp.timing.time_optimal_nlp (Verscheure 2009, IPOPT; limits at the grid
                  points only, so its ratios are reported there)

Reported per tool and grid: duration T [s], worst |qdot|/vmax and |qddot|/amax sampled at 5000
uniform times of the output (toppra: of compute_trajectory's output), compute time (median of
``--repeat`` runs; wall clock, and the process's CPU time, which other jobs on a shared machine
disturb less): ours = the whole parametrize call (set-up, TOPP-RA passes, fine check,
correction); toppra solve_s = compute_parameterization only, as PROBLEMS.md defines it, and
setup+solve = the TOPPRA constructor (constraint parameters) plus compute_parameterization.

The continuous optimum T* is estimated twice, from each method alone: both converge at first
order in the grid spacing, so Richardson's 2 T(2h) ... 2 T(h) - T(2h) on uniform grids (ours:
8,001 and 16,001 points; toppra: 2,001 and 4,001) gives it to ~1e-5; every row's duration is
reported as its excess over T* (ours).

Also reported: how far toppra's outputs exceed their limits (their limits hold at the grid
points only; no test asserts this peer behaviour), and the time of the first ``parametrize``
call in a fresh interpreter, with an empty JIT cache (the TOPP kernel compiles) and a warm one
(it loads).

Jerk section (``--jerk``, or ``--jerk-only``): ``ocp.timing.parametrize_jerk`` against Ruckig
(``ocp.timing.online``; rest-to-rest straight lines: ratio of durations and of compute times)
and against an independent uniform-time-grid NLP (CasADi Opti, IPOPT) on the P3 waypoints
with "not-a-knot" spline ends and jerk limits (50, 50, 50, 80, 80, 80) rad/s³, both methods
("slp", the default: warm-started HiGHS LPs, median of 3 runs; "nlp", IPOPT, one run) with
their time split, iterations, LPs and simplex pivots, and for "slp" the LPs' anatomy (time in
HiGHS, in Python, in the exact profile; knots, rows, pivots and time of every LP); the goal is a
6-DOF 1,000-point path in <= 50 ms (``--jerk-grid``, default 300 and 1000).

Run: .venv/bin/python benchmarks/timing.py [--repeat 7] [--json out.json] [--jerk]
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import subprocess
import sys
import time

import numpy as np

# run as a file, this folder is sys.path[0] and its ocp.py (the P1 benchmark) would shadow the
# ocp package: drop the folder from the path
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or ".") != _HERE]

from ocp.timing import parametrize, time_optimal_nlp  # noqa: E402
from ocp.timing.paths import SplinePath  # noqa: E402

# P3 constants (benchmarks/PROBLEMS.md, benchmarks/common/cartpole.py)
S_WAYPOINTS = np.linspace(0.0, 1.0, 5)
WAYPOINTS = np.array([
    [0.411, -0.691, -1.377, -1.450, 0.940, 1.238],
    [0.320, 0.688, 0.131, 1.305, 0.948, -1.492],
    [1.072, -1.399, 0.689, -0.973, 1.090, 0.124],
    [-0.601, -0.232, -1.415, -1.127, 0.512, 0.442],
    [0.346, -0.349, 1.492, 1.443, 0.557, 0.451],
])
VMAX = np.array([2.0, 2.0, 2.0, 3.0, 3.0, 3.0])
AMAX = np.array([5.0, 5.0, 5.0, 8.0, 8.0, 8.0])
GRIDS = (100, 1000)
SAMPLES = 5000


def ratios(qd: np.ndarray, qdd: np.ndarray) -> tuple[float, float]:
    return float(np.max(np.abs(qd) / VMAX)), float(np.max(np.abs(qdd) / AMAX))


def run_ours(n_points: int, uniform: bool = True, refine: int = 0) -> dict:
    path = SplinePath(S_WAYPOINTS, WAYPOINTS, bc="clamped")
    grid = np.linspace(0.0, 1.0, n_points) if uniform else n_points
    c0, t0 = time.process_time(), time.perf_counter()
    res = parametrize(path, qd_max=VMAX, qdd_max=AMAX, grid=grid, refine=refine)
    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
    t = np.linspace(0.0, res.duration, SAMPLES)
    _, qd, qdd = res.joints(t)
    rv, ra = ratios(qd, qdd)
    return {"T": res.duration, "vel": rv, "acc": ra, "solve_s": dt, "setup_solve_s": dt,
            "cpu_s": cpu, "scale": res.time_scale, "refinements": res.stats["refinements"],
            "points": res.grid.size}


def continuous_optimum() -> tuple[float, float]:
    """(T* from ours, T* from toppra): Richardson extrapolation of first-order convergence
    on uniform grids (ours 8,001 / 16,001 points, toppra 2,001 / 4,001)."""
    ours = [run_ours(n)["T"] for n in (8001, 16001)]
    peer = [run_toppra(n, False)["T"] for n in (2001, 4001)]
    return 2 * ours[1] - ours[0], 2 * peer[1] - peer[0]


def run_toppra(n_points: int, colloc: bool) -> dict:
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    logging.getLogger("toppra").setLevel(logging.ERROR)
    disc = (constraint.DiscretizationType.Collocation if colloc
            else constraint.DiscretizationType.Interpolation)
    path = ta.SplineInterpolator(S_WAYPOINTS, WAYPOINTS, bc_type="clamped")
    t0 = time.perf_counter()
    pv = constraint.JointVelocityConstraint(np.vstack([-VMAX, VMAX]).T)
    pa = constraint.JointAccelerationConstraint(np.vstack([-AMAX, AMAX]).T,
                                                discretization_scheme=disc)
    inst = algo.TOPPRA([pv, pa], path, gridpoints=np.linspace(0, 1, n_points),
                       solver_wrapper="seidel", parametrizer="ParametrizeConstAccel")
    t1, c1 = time.perf_counter(), time.process_time()
    inst.compute_parameterization(0, 0)
    t2, c2 = time.perf_counter(), time.process_time()
    traj = inst.compute_trajectory(0, 0)
    t = np.linspace(0.0, traj.duration, SAMPLES)
    rv, ra = ratios(traj(t, 1), traj(t, 2))
    return {"T": float(traj.duration), "vel": rv, "acc": ra, "solve_s": t2 - t1,
            "setup_solve_s": t2 - t0, "cpu_s": c2 - c1}


def run_nlp(n_points: int) -> dict:
    path = SplinePath(S_WAYPOINTS, WAYPOINTS, bc="clamped")
    out = time_optimal_nlp(path, qd_max=VMAX, qdd_max=AMAX, grid=np.linspace(0, 1, n_points))
    g, sd, sdd = out["grid"], out["sd"], out["sdd"]
    dq, ddq = path.dq(g), path.ddq(g)
    u = np.append(sdd, sdd[-1])
    rv, ra = ratios(dq * sd[:, None], dq * u[:, None] + ddq * (sd ** 2)[:, None])
    st = out["stats"]
    solve = float(st.get("t_wall_total", st.get("t_wall_topp_nlp", float("nan"))))
    return {"T": out["duration"], "vel": rv, "acc": ra, "solve_s": solve,
            "setup_solve_s": solve}


def first_call(cache: str | None = None) -> tuple[float, bool]:
    """(seconds of the first ``parametrize`` call in a fresh interpreter, whether it imported
    matplotlib.pyplot): the TOPP kernel's compilation (empty disk cache) or loading (warm)
    included, the path set-up not. ``cache``: the JIT cache folder (``OCP_CACHE_DIR``), or
    None for the user's."""
    code = ("import sys, time, numpy as np; from ocp import SplinePath, parametrize; "
            "w = np.array([[0.0, 0.3], [0.8, -0.2], [1.5, 0.4]]); "
            "p = SplinePath.from_waypoints(w); t = time.perf_counter(); "
            "parametrize(p, qd_max=[2.0, 2.0], qdd_max=[5.0, 5.0], grid=50); "
            "print(time.perf_counter() - t, 'matplotlib.pyplot' in sys.modules)")
    env = dict(os.environ, PYTHONPATH=os.path.dirname(_HERE))
    if cache is not None:
        env["OCP_CACHE_DIR"] = cache
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env=env, cwd=os.path.dirname(_HERE)).stdout.split()
    return float(out[0]), out[1] == "True"


def first_calls() -> None:
    """Print the first call's time with an empty JIT cache (the kernel compiles) and with the
    cache it leaves (the kernel loads)."""
    import tempfile

    with tempfile.TemporaryDirectory(prefix="ocp_topp_cache_") as cache:
        empty, pyplot = first_call(cache)
        warm, _ = first_call(cache)
    print(f"first parametrize call in a fresh process: {1e3 * empty:.0f} ms with an empty JIT "
          f"cache (the TOPP kernel compiles), {1e3 * warm:.0f} ms with a warm one; "
          f"matplotlib.pyplot imported: {pyplot}")


def median_run(fn, repeat: int, *args) -> dict:
    runs = [fn(*args) for _ in range(repeat)]
    out = dict(runs[-1])
    for key in ("solve_s", "setup_solve_s"):
        out[key] = float(np.median([r[key] for r in runs]))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--json", default=None)
    ap.add_argument("--no-nlp", action="store_true", help="skip the IPOPT reference")
    ap.add_argument("--jerk", action="store_true", help="also run the jerk section")
    ap.add_argument("--jerk-only", action="store_true", help="run the jerk section only")
    ap.add_argument("--jerk-grid", type=int, nargs="*", default=[300, 1000])
    args = ap.parse_args()
    if args.jerk_only:
        jerk_section(args.jerk_grid, args.no_nlp)
        return
    # warm up imports and caches of every tool once
    run_ours(100)
    run_toppra(100, False)
    rows = []
    for n_points in GRIDS:
        # interleave the tools so that load changes hit all of them alike
        res = {"ours": [], "ours (Chebyshev grid)": [], "ours (Chebyshev, refine)": [],
               "toppra": [], "toppra-colloc": []}
        for _ in range(args.repeat):
            res["ours"].append(run_ours(n_points))
            res["ours (Chebyshev grid)"].append(run_ours(n_points, uniform=False))
            res["ours (Chebyshev, refine)"].append(run_ours(n_points, False, n_points // 4))
            res["toppra"].append(run_toppra(n_points, False))
            res["toppra-colloc"].append(run_toppra(n_points, True))
        for tool, runs in res.items():
            out = dict(runs[-1])
            for key in ("solve_s", "setup_solve_s", "cpu_s"):
                out[key] = float(np.median([r[key] for r in runs]))
            rows.append({"tool": tool, "N": n_points, **out})
        if not args.no_nlp:
            rows.append({"tool": "casadi-nlp (grid pts)", "N": n_points,
                         **median_run(run_nlp, 1, n_points)})
    t_star, t_star_peer = continuous_optimum()
    print(f"continuous optimum T* (Richardson): ours {t_star:.6f} s, toppra {t_star_peer:.6f} s")
    print(f"{'tool':25s} {'N':>5s} {'T [s]':>9s} {'over T*':>8s} {'vel ratio':>10s} "
          f"{'acc ratio':>10s} {'solve ms':>9s} {'setup+solve ms':>15s} {'cpu ms':>7s}")
    for r in rows:
        cpu = 1e3 * r.get("cpu_s", float("nan"))
        print(f"{r['tool']:25s} {r['N']:5d} {r['T']:9.5f} {100 * (r['T'] / t_star - 1):7.3f}% "
              f"{r['vel']:10.6f} {r['acc']:10.6f} {1e3 * r['solve_s']:9.2f} "
              f"{1e3 * r['setup_solve_s']:15.2f} {cpu:7.2f}")
    for n_points in GRIDS:
        ours = next(r for r in rows if r["tool"] == "ours" and r["N"] == n_points)
        tp = next(r for r in rows if r["tool"] == "toppra" and r["N"] == n_points)
        tc = next(r for r in rows if r["tool"] == "toppra-colloc" and r["N"] == n_points)
        print(f"N={n_points}: ours / toppra time = {ours['solve_s'] / tp['solve_s']:.2f} "
              f"(vs solve only), {ours['setup_solve_s'] / tp['setup_solve_s']:.2f} "
              f"(vs setup+solve), CPU time {ours['cpu_s'] / tp['cpu_s']:.2f} (vs solve "
              f"only); duration ratio {ours['T'] / tp['T']:.5f}; worst ratios "
              f"ours {max(ours['vel'], ours['acc']):.7f}, toppra "
              f"{max(tp['vel'], tp['acc']):.5f}")
        # toppra's own behaviour (reported here, asserted by no test): its limits hold at the
        # grid points only, so its output exceeds them between them
        print(f"N={n_points}: toppra exceeds its limits by "
              f"{100 * (max(tp['vel'], tp['acc']) - 1):+.3f} % (interpolation), "
              f"{100 * (max(tc['vel'], tc['acc']) - 1):+.3f} % (collocation); ours by "
              f"{100 * (max(ours['vel'], ours['acc']) - 1):+.5f} %")
    first_calls()
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    if args.jerk:
        jerk_section(args.jerk_grid, args.no_nlp)


# ---------------------------------------------------------------------------- jerk section
JMAX = np.array([50.0, 50.0, 50.0, 80.0, 80.0, 80.0])


def jerk_lines() -> list[tuple[np.ndarray, np.ndarray, float, float, float]]:
    """(q0, q1, v, a, j) rest-to-rest lines: the issue's case and three seeded random ones."""
    rng = np.random.default_rng(19)
    out = [(np.zeros(6), np.array([0.8, -0.6, 0.5, 0.4, -0.3, 0.2]), 2.0, 5.0, 50.0)]
    for _ in range(3):
        out.append((rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6), 2.0, 5.0, 50.0))
    return out


def jerk_nlp_reference(path, v, a, j, T0: float, steps: int = 200) -> float:
    """Uniform time grid T/K, state (s, ṡ, s̈), constant s⃛ per step, exact integration, joint
    limits at the time nodes from the path's symbolic q', q'', q''' (CasADi Opti, IPOPT)."""
    import casadi as ca

    sym = ca.SX.sym("s")
    d2 = path.ddq(sym)
    f = ca.Function("f", [sym], [path.dq(sym), d2, ca.jacobian(d2, sym)])
    opti = ca.Opti()
    X, U, T = opti.variable(3, steps + 1), opti.variable(1, steps), opti.variable()
    h = T / steps
    for k in range(steps):
        s, sd, sdd, u = X[0, k], X[1, k], X[2, k], U[0, k]
        opti.subject_to(X[:, k + 1] == ca.vertcat(s + sd * h + sdd * h ** 2 / 2 + u * h ** 3 / 6,
                                                  sd + sdd * h + u * h ** 2 / 2, sdd + u * h))
        for node in (k, k + 1):
            p1, p2, p3 = f(X[0, node])
            qddd = p1 * u + 3 * p2 * X[1, node] * X[2, node] + p3 * X[1, node] ** 3
            opti.subject_to(opti.bounded(-j, qddd, j))
        p1, p2, _ = f(s)
        opti.subject_to(opti.bounded(-v, p1 * sd, v))
        opti.subject_to(opti.bounded(-a, p1 * sdd + p2 * sd ** 2, a))
    opti.subject_to(X[:, 0] == 0)
    opti.subject_to(X[:, steps] == ca.vertcat(path.s_range[1], 0, 0))
    opti.subject_to(X[1, :] >= 0)
    opti.subject_to(T >= 1e-2)
    opti.minimize(T)
    tau = np.linspace(0.0, 1.0, steps + 1)
    opti.set_initial(X, np.vstack([3 * tau ** 2 - 2 * tau ** 3, (6 * tau - 6 * tau ** 2) / T0,
                                   (6 - 12 * tau) / T0 ** 2]))
    opti.set_initial(U, -12 / T0 ** 3)
    opti.set_initial(T, T0)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
    return float(opti.solve().value(T))


def _jerk_run(path, n_points: int, method: str, repeat: int):
    """(last result, median compute seconds, median time split) of ``repeat`` runs."""
    from ocp.timing import parametrize_jerk

    runs = [parametrize_jerk(path, qd_max=VMAX, qdd_max=AMAX, qddd_max=JMAX, grid=n_points,
                             method=method) for _ in range(repeat)]
    for r in runs:          # the sequential LPs' part: HiGHS's run, the rest (Python), exact
        if method == "slp":
            r.stats["highs_s"] = sum(entry[3] for entry in r.stats["lp_log"])
            r.stats["lp_python_s"] = r.stats["lp_s"] - r.stats["highs_s"]
    keys = ("second_order_s", "third_order_s", "check_s", "compute_s") + (
        ("highs_s", "lp_python_s", "exact_s") if method == "slp" else ())
    return runs[-1], {k: float(np.median([r.stats[k] for r in runs])) for k in keys}


def _lp_anatomy(res, st: dict) -> str:
    """One line on the sequential LPs of ``res``: time in HiGHS / in Python row building and
    bookkeeping / exact profile (medians, ms), then per LP "knots:rows/pivots/ms" (knots: the
    LP's pairs of unknowns, every grid point up to 400 points)."""
    log = " ".join(f"{pts}:{rows}/{piv}/{1e3 * sec:.1f}"
                   for pts, rows, piv, sec in res.stats["lp_log"])
    return (f"    LPs: HiGHS {1e3 * st['highs_s']:.0f} / Python {1e3 * st['lp_python_s']:.0f} / "
            f"exact profile {1e3 * st['exact_s']:.0f} ms; per LP (knots:working-set "
            f"rows/pivots/ms): {log}")


def jerk_section(grids: list[int], no_nlp: bool, repeat: int = 3) -> None:
    """Print the jerk cases: the sequential-LP method ("slp", median of ``repeat`` runs) and
    the IPOPT method ("nlp", one run: seconds) on the same path, grid and limits."""
    from ocp.timing import LinePath, parametrize_jerk
    from ocp.timing.online import online_motion, through_waypoints

    print("jerk-limited: straight lines, ours (slp, grid 1000) vs Ruckig (phase synchronisation)")
    for q0, q1, v, a, j in jerk_lines():
        m = online_motion(q0, q1, qd_max=v, qdd_max=a, qddd_max=j)
        res = [parametrize_jerk(LinePath(q0, q1), qd_max=v, qdd_max=a, qddd_max=j, grid=1000)
               for _ in range(repeat)]
        comp = float(np.median([r.stats["compute_s"] for r in res]))
        print(f"  T ours {res[-1].duration:.6f} s, Ruckig {m.duration:.6f} s, ratio "
              f"{res[-1].duration / m.duration:.6f}; compute ours {1e3 * comp:.0f} ms, Ruckig "
              f"{1e6 * m.compute_s:.1f} us (ratio {comp / m.compute_s:.0f})")
    path = SplinePath(S_WAYPOINTS, WAYPOINTS, bc="not-a-knot")
    segments = sum(m.duration for m in through_waypoints(WAYPOINTS, qd_max=VMAX, qdd_max=AMAX,
                                                         qddd_max=JMAX))
    ref = None
    if not no_nlp:
        t0 = time.perf_counter()
        ref = jerk_nlp_reference(path, VMAX, AMAX, JMAX, 2 * parametrize(
            path, qd_max=VMAX, qdd_max=AMAX).duration)
        print(f"jerk-limited: independent uniform-time NLP (200 steps) on the P3 waypoints: "
              f"T {ref:.5f} s ({time.perf_counter() - t0:.1f} s)")
    print("jerk-limited: P3 waypoints (not-a-knot spline), 6 DOF; time split in ms "
          "(second order / third order / check / total)")
    for n_points in grids:
        for method in ("slp", "nlp"):
            res, st = _jerk_run(path, n_points, method, repeat if method == "slp" else 1)
            iters = (f"{res.stats['lp_iterations']} SLP iterations (tangent rows), "
                     f"{res.stats['lps']} LPs, {res.stats['lp_pivots']} simplex pivots"
                     if method == "slp"
                     else f"{res.stats['ocp_iterations']} IPOPT iterations")
            vs_ref = "" if ref is None else f", ours / NLP {res.duration / ref:.5f}"
            print(f"  N={n_points} {method}: T {res.duration:.5f} s (before slow-down "
                  f"{res.ocp_duration:.5f}, k = {res.time_scale:.6f}; second order "
                  f"{res.second_order_duration:.5f} s, +{100 * res.excess_over_second_order:.1f}"
                  f" %), worst ratio {res.worst_ratio:.7f}; "
                  + " / ".join(f"{1e3 * st[k]:.0f}" for k in ("second_order_s",
                                                              "third_order_s", "check_s",
                                                              "compute_s"))
                  + f" ms ({iters}); ours / Ruckig segments {res.duration / segments:.4f}"
                  + vs_ref)
            if method == "slp":
                print(_lp_anatomy(res, st))


if __name__ == "__main__":
    main()
