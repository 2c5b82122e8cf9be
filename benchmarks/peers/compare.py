"""Time side by side: each port of rockit, acados and toppra (examples/peers/) with the
toolbox's default settings against the peer's own example run in the peer's venv
(benchmarks/peers/<port>.py), in the peer's fastest configuration: acados' generated C (its
only mode), toppra's default, and for rockit the fastest of its example's solver settings,
IPOPT on the expanded NLP and FATROP (where CasADi can stage the problem).

Times: build (statement + transcription + solver construction, once) and solve (median of 5,
same initial guess each time), in s. Ours: ``OCPSolver(problem, transcription)`` then
``solve(validate=False)`` on the peer's grid, in a fresh Python process per port; the
validation our default ``solve`` adds is timed separately. MPC: the median and maximum time
per closed-loop step (acados: time_tot).

"One run": what one run of the example costs its user, each tool as its example ships (rockit:
the example's own solver setting, not the fastest; acados: its generated C; toppra: its
default): build + the first solve (ours: in a fresh process; rockit's scripts time their first
solve; acados', toppra's first solve is their median), our validation separately. MPC: build +
the closed loop's steps (steps x the median step, both sides; acados' example scheme, RTI).
"imports": the wall time of a fresh ``python -c "import ..."`` of each tool (ours: ``ocp``;
rockit: ``rockit``; toppra: ``toppra``; acados: its template after ``reference``'s library
loading), interpreter start included on both sides, ms; "one run + imports" adds them.

Run: python benchmarks/peers/compare.py [PORT ...]   (needs benchmarks/peers/setup.sh PEER)
     python benchmarks/peers/compare.py --acados-integrators   (acados' OCP transcribed with
     the port's collocation and with Gauss-Legendre 4 multiple shooting, stages as NLP
     variables or eliminated by unrolled Newton steps as in acados' IRK; acados in the same run)
Small runs only (5 solves each); the numbers are noisy on a shared machine.
"""

from __future__ import annotations

import functools
import importlib.util
import json
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

START = time.perf_counter()

ROOT = Path(__file__).resolve().parents[2]
HERE = ROOT / "benchmarks" / "peers"
EXAMPLES = ROOT / "examples" / "peers"
ROCKIT_CONFIGS = ("example", "ipopt-expand", "fatrop")


def _example(name: str) -> Any:
    """examples/peers/<name>.py as a module (its folder on sys.path for its siblings)."""
    if str(EXAMPLES) not in sys.path:
        sys.path.insert(0, str(EXAMPLES))
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def _times(fn: Callable[[], Any], repeats: int = 5) -> tuple[list[float], Any]:
    """(the wall times in s of ``repeats`` calls of ``fn``, the last call's result)."""
    times, out = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return times, out


def _median(fn: Callable[[], Any], repeats: int = 5) -> tuple[float, Any]:
    times, out = _times(fn, repeats)
    return statistics.median(times), out


def _ocp(problem: Any, transcription: Any) -> dict[str, float]:
    """Build, first and median solve (without validation), validation, iterations."""
    from ocp import OCPSolver

    start = time.perf_counter()
    solver = OCPSolver(problem, transcription)
    build = time.perf_counter() - start
    times, traj = _times(lambda: solver.solve(validate=False))
    start = time.perf_counter()
    if hasattr(traj, "validate"):
        traj.validate()
    else:                                   # a multi-phase solution: each phase
        for phase in traj.phases:
            phase.validate()
    return {"build_s": build, "solve_s": statistics.median(times), "first_solve_s": times[0],
            "validate_s": time.perf_counter() - start,
            "iterations": (getattr(traj, "stats", None) or {}).get("iterations", "-")}


def ours(port: str) -> dict[str, float]:
    """Our times for ``port`` with default settings, measured in a fresh Python process
    (``compare.py --ours PORT``: what a user's run of the example meets)."""
    run = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--ours", port],
                         capture_output=True, text=True, cwd=ROOT, timeout=600, check=True)
    return json.loads([ln for ln in run.stdout.splitlines() if ln.startswith("{")][-1])


def _ours_here(port: str) -> dict[str, float]:
    """``ours`` in this process; ``import_s``: from the process's start to the toolbox
    imported (the peers' scripts do not time their imports)."""
    import ocp  # noqa: F401  (the toolbox's import, timed)

    imported = time.perf_counter() - START
    return {"import_s": imported, **_ours_measured(port)}


def _ours_measured(port: str) -> dict[str, float]:
    from ocp import MultipleShooting

    ex = _example(port)
    if port == "acados_pendulum_ocp":
        return _ocp(ex.swing_up(), ex.ACADOS_IRK)
    if port == "acados_closed_loop":
        mpc = ex.controller()
        log = ex.run(mpc)
        steps = log.extras["solve_time"]
        return {"build_s": mpc.build_time, "step_median_s": float(statistics.median(steps)),
                "step_max_s": float(max(steps)), "steps": len(steps)}
    if port == "toppra_kinematics":
        from ocp import parametrize

        path, qd_max, qdd_max = ex.kinematics_problem()
        times, _ = _times(lambda: parametrize(path, qd_max=qd_max, qdd_max=qdd_max))
        return {"build_s": 0.0, "solve_s": statistics.median(times), "first_solve_s": times[0]}
    if port == "rockit_bouncing_ball":
        return _ocp(ex.bouncing_ball(), ex.ROCKIT_METHOD)
    factory = {"rockit_hello_world": "hello_world", "rockit_bang_bang": "bang_bang",
               "rockit_cart_pole": "cart_pole", "rockit_car": "car"}[port]
    return _ocp(getattr(ex, factory)(), MultipleShooting())


def peer(port: str, config: str | None = None) -> dict[str, Any] | None:
    """The peer's JSON line for ``port`` (None when its venv is missing or the run fails)."""
    name = port.split("_")[0]
    python = HERE / f".venv-{name}" / "bin" / "python"
    if not python.is_file():
        return None
    args = [str(python), str(HERE / f"{port}.py")] + ([f"--config={config}"] if config else [])
    run = subprocess.run(args, capture_output=True, text=True, cwd=HERE, timeout=600)
    lines = [ln for ln in run.stdout.splitlines() if ln.startswith("{")]
    return json.loads(lines[-1]) if run.returncode == 0 and lines else None


def peer_runs(port: str) -> tuple[dict[str, Any] | None, dict[str, Any] | None]:
    """(the peer's fastest configuration, its example's own configuration) for ``port``
    (rockit: the fastest of ROCKIT_CONFIGS and "example"; the others have one)."""
    if not port.startswith("rockit_"):
        run = peer(port)
        return run, run
    runs = {c: peer(port, c) for c in ROCKIT_CONFIGS}
    done = [r for r in runs.values() if r is not None]
    return (min(done, key=lambda r: r["solve_s"]) if done else None), runs["example"]


def one_run_s(run: dict[str, Any]) -> float:
    """What one run costs, s: build + first solve (a run without ``first_solve_s``: its
    median; rockit's ``build_s`` holds its first solve less its median), or for an MPC build
    + steps x median step."""
    if "step_median_s" in run:
        return run["build_s"] + run.get("steps", 100) * run["step_median_s"]
    return run["build_s"] + run.get("first_solve_s", run["solve_s"])


PORTS = ("acados_pendulum_ocp", "acados_closed_loop", "toppra_kinematics", "rockit_hello_world",
         "rockit_bang_bang", "rockit_cart_pole", "rockit_car", "rockit_bouncing_ball")


def integrators() -> None:
    """One Markdown row per transcription of acados' OCP (ms): build, median solve, IPOPT
    iterations, cost against acados' and the solve ratio to acados' in this run."""
    from ocp import MultipleShooting, OCPSolver

    ex = _example("acados_pendulum_ocp")
    theirs = peer("acados_pendulum_ocp")
    variants = [("Collocation(4, zoh) (the port)", ex.ACADOS_IRK),
                ("MultipleShooting(gauss4), stages NLP variables", MultipleShooting("gauss4"))]
    variants += [(f"MultipleShooting(gauss4, newton_iterations={k})",
                  MultipleShooting("gauss4", newton_iterations=k)) for k in (1, 2, 3)]
    print("| transcription | NLP variables | build | solve | iterations | J rel. to acados' | "
          "solve ratio |\n|---|---|---|---|---|---|---|")
    for label, transcription in variants:
        start = time.perf_counter()
        solver = OCPSolver(ex.swing_up(), transcription)
        build = time.perf_counter() - start
        solve, traj = _median(functools.partial(solver.solve, validate=False))
        error = (traj.cost - ex.ACADOS_COST) / ex.ACADOS_COST
        ratio = f"{solve / theirs['solve_s']:.1f}" if theirs else "-"
        print(f"| {label} | {solver.nlp.nx} | {1e3 * build:.0f} | {1e3 * solve:.1f} | "
              f"{traj.stats['iterations']} | {error:.1e} | {ratio} |")
    if theirs:
        print(f"| acados (SQP-GN, HPIPM, IRK GL4) | - | {1e3 * theirs['build_s']:.0f} | "
              f"{1e3 * theirs['solve_s']:.2f} | {theirs.get('sqp_iter', '-')} | 0 | 1 |")


PEER_IMPORTS = {"acados": "import reference; reference.acados_environment(); "
                          "import acados_template",
                "rockit": "import rockit", "toppra": "import toppra",
                "crocoddyl": "import crocoddyl, example_robot_data, pinocchio",
                "dompc": "import do_mpc"}
"""The import statement of each peer's example, run by ``import_s``."""


def import_s(python: str | Path, statement: str, cwd: Path = HERE) -> float:
    """Wall time in s of a fresh ``python -c statement`` (interpreter start included)."""
    start = time.perf_counter()
    subprocess.run([str(python), "-c", statement], capture_output=True, check=True, cwd=cwd,
                   timeout=600)
    return time.perf_counter() - start


def imports_s(port: str) -> tuple[float, float]:
    """(our import, the peer's import) of ``port``'s example, s."""
    name = port.split("_")[0]
    return (import_s(sys.executable, "import ocp", ROOT),
            import_s(HERE / f".venv-{name}" / "bin" / "python", PEER_IMPORTS[name]))


def one_run_cells(mine: dict[str, Any], example: dict[str, Any] | None) -> str:
    """The "one run" cells (ms): ours build + first solve (+validate), the peer's example,
    the ratio (validation left out; with it in brackets)."""
    ours_s = one_run_s(mine)
    check = mine.get("validate_s", 0.0)
    cell = f"{1e3 * ours_s:.0f} (+{1e3 * check:.0f})"
    if example is None:
        return f"{cell} | - | -"
    theirs_s = one_run_s(example)
    return (f"{cell} | {1e3 * theirs_s:.0f} | {ours_s / theirs_s:.2f} "
            f"({(ours_s + check) / theirs_s:.2f})")


def imports_cells(mine: dict[str, Any], example: dict[str, Any] | None, port: str) -> str:
    """The imports (ms) and the ratio of one run with them."""
    if example is None:
        return "- | -"
    ours_import, peer_import = imports_s(port)
    ratio = (one_run_s(mine) + ours_import) / (one_run_s(example) + peer_import)
    return f"{1e3 * ours_import:.0f}, {1e3 * peer_import:.0f} | {ratio:.2f}"


def main(argv: list[str]) -> None:
    """Print one Markdown table row per port (ms): the solve ratio, for the OCPs the ratio of
    build + solve against the fastest configuration, and what one run of the example costs
    its user on both sides (``one_run_s``)."""
    print("| port | ours build | ours solve (+validate) | ours iterations | peer build | peer "
          "solve | peer config | solve ratio | build + solve ratio | one run: ours (+validate)"
          " | one run: peer's example | one run ratio (with validate) | imports: ours, peer | "
          "one run + imports ratio |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for port in argv or PORTS:
        mine, (theirs, example) = ours(port), peer_runs(port)
        solve_key = "step_median_s" if "step_median_s" in mine else "solve_s"
        ms = 1e3 * mine[solve_key]
        extra = f" (+{1e3 * mine['validate_s']:.1f})" if "validate_s" in mine else ""
        its = mine.get("iterations", "-")
        if port == "acados_closed_loop" and example is not None:
            example = {**example["rti"], "steps": mine["steps"]}
        if theirs is None:
            print(f"| {port} | {1e3 * mine['build_s']:.0f} | {ms:.2f}{extra} | {its} | - | - | "
                  f"- | - | - | {one_run_cells(mine, None)} | - | - |")
            continue
        data = theirs.get("sqp", theirs) if port == "acados_closed_loop" else theirs
        peer_ms = 1e3 * data[solve_key]
        total = ("-" if solve_key == "step_median_s" else
                 f"{(mine['build_s'] + mine[solve_key]) / (data['build_s'] + data[solve_key]):.2f}")
        print(f"| {port} | {1e3 * mine['build_s']:.0f} | {ms:.2f}{extra} | {its} | "
              f"{1e3 * data['build_s']:.0f} | {peer_ms:.2f} | {theirs.get('config', 'default')}"
              f" | {ms / peer_ms:.2f} | {total} | {one_run_cells(mine, example)} | "
              f"{imports_cells(mine, example, port)} |", flush=True)


if __name__ == "__main__":
    if sys.argv[1:] == ["--acados-integrators"]:
        integrators()
    elif sys.argv[1:2] == ["--ours"]:
        print(json.dumps(_ours_here(sys.argv[2])))
    else:
        main(sys.argv[1:])
