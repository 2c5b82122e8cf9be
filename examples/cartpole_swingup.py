"""Cart-pole swing-up (Kelly 2017): min ∫ F² dt from hanging to upright in T = 2 s.

Model: ``models.cartpole`` with Kelly's (2017, SIAM Review 59(4), Appendix E) parameters:
cart 1 kg, pole point mass 0.3 kg, pole 0.5 m, g = 9.81 m/s², |F| <= 20 N, |q1| <= 2 m.
x(0) = 0, x(2 s) = (1 m, π, 0, 0). Transcription: multiple shooting, one RK4 step per interval,
N = 100, the states' guess interpolated linearly between the boundary values and F = 0 (the
problem P1 of benchmarks/PROBLEMS.md, benchmarks/PROBLEMS.md, whose tools all reach
J* = 58.888336 N² s). The same problem is then solved with Hermite-Simpson collocation and
FATROP for comparison (a different discretisation, so a slightly different optimum).

Run: .venv/bin/python examples/cartpole_swingup.py [OUTDIR]
     -> OUTDIR/cartpole_swingup.png, cartpole_snapshots.png (default examples/out/)
"""

import sys
from pathlib import Path

from ocp.demos.swingup import CARTPOLE_REFERENCE, cartpole_swingup, plot_cartpole_snapshots
from ocp.transcription import HermiteSimpson


def main(outdir: Path) -> int:
    import matplotlib

    matplotlib.use("Agg")
    outdir.mkdir(parents=True, exist_ok=True)
    run = cartpole_swingup()
    print(run.summary())
    print(f"reference J* = {CARTPOLE_REFERENCE} (PROBLEMS.md P1)")
    other = cartpole_swingup(transcription=HermiteSimpson(), solver="fatrop")
    print(f"Hermite-Simpson + FATROP: objective {other.objective:.9g}, {other.iterations} "
          f"iterations, solver {1e3 * other.solver_s:.1f} ms, validation "
          f"{'PASSED' if other.validated else 'FAILED'}")
    run.traj.plot(outdir / "cartpole_swingup.png", report=run.reports[0])
    snaps = plot_cartpole_snapshots(run.traj, outdir / "cartpole_snapshots.png")
    print(f"figures: {outdir / 'cartpole_swingup.png'}, {snaps}")
    return 0 if run.ok and other.ok else 1


if __name__ == "__main__":
    default = Path(__file__).resolve().parent / "out"
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else default))
