"""The default state guess measured on the problem library (tests/problems) and the ports:
IPOPT's iterations and the optimum from the default straight-line guess ("linear", ocp/guess.py)
and from the constant initial state ("constant": the same guess with the final state left
out), on each problem's default transcription, one solve without validation
(``OCPSolver(problem).solve(validate=False)``: the first round of ``solve``). Problems with a
guess of their own are solved once (the variants do not apply).

Run: python benchmarks/peers/compare_guess.py [NAME ...]   (prints a Markdown table)
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "examples" / "peers"))


def _phases(problem: Any) -> list[Any]:
    return list(getattr(problem, "phases", None) or [problem])


def _constant(problem: Any) -> bool:
    """Guess the constant initial state on every phase without a state guess; False when
    every phase has its own guess."""
    from ocp.guess import default_state

    changed = False
    for phase in _phases(problem):
        if getattr(phase, "guess_x", "given") is None:
            phase.guess(x=default_state(phase, phase.x_initial))
            changed = True
    return changed


def _free_time(problem: Any) -> bool:
    return any(getattr(p, "free_time", None) is not None for p in _phases(problem))


def _solve(build: Any, variant: str) -> tuple[Any, str]:
    """(iterations, cost, converged, seconds) of one solve of ``build()`` with ``variant``;
    None when the variant does not apply."""
    from ocp import OCPSolver
    from ocp.errors import SolverError

    problem = build()
    if variant == "constant" and not _constant(problem):
        return None, "-"
    start = time.perf_counter()
    try:
        traj = OCPSolver(problem).solve(validate=False)
    except SolverError as exc:
        return (None, None, False, time.perf_counter() - start), f"failed: {exc}"[:60]
    stats = getattr(traj, "stats", None) or {}
    return (stats.get("iterations"), float(getattr(traj, "cost", np.nan)),
            bool(getattr(traj, "converged", False)), time.perf_counter() - start), ""


def cases() -> list[tuple[str, Any, float | None]]:
    """(name, build, published optimum or None) of the library's problems and the ports."""
    from problems import PROBLEMS

    out: list[tuple[str, Any, float | None]] = [(p.name, p.build, p.optimum) for p in PROBLEMS]
    import rockit_bang_bang
    import rockit_car
    import rockit_cart_pole
    import rockit_hello_world

    out += [("port rockit_car", rockit_car.car, None),
            ("port rockit_hello_world", rockit_hello_world.hello_world, None),
            ("port rockit_bang_bang", rockit_bang_bang.bang_bang, None),
            ("port rockit_cart_pole", rockit_cart_pole.cart_pole, None)]
    return out


def main(names: list[str]) -> None:
    print("| problem | free T | linear: it., cost | constant: it., cost | note |\n"
          "|---|---|---|---|---|")
    for name, build, _ in cases():
        if names and name not in names:
            continue
        lin, note = _solve(build, "linear")
        const, note2 = _solve(build, "constant")

        def cell(r: Any) -> str:
            if r is None:
                return "(own guess)"
            if r[1] is None:
                return "solver failed"
            return f"{r[0]}{'' if r[2] else ' not conv.'}, {r[1]:.8g}"
        print(f"| {name} | {'yes' if _free_time(build()) else ''} | {cell(lin)} | "
              f"{cell(const)} | {note} {note2} |", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
