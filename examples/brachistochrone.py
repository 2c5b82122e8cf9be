"""Brachistochrone
===============

the curve of fastest descent from (0, 0) to (2 m, 1 m below).


Model: ``models.brachistochrone`` (speed from energy, v = sqrt(v0² + 2 g y), g = 9.81 m/s²)
with start speed v0 = 0.5 m/s; minimum time with a free final time, Legendre collocation of
degree 3, N = 40. The analytic answer is the cycloid whose cusp lies v0²/(2g) above the start
(Bernoulli 1696; Bryson & Ho 1975, sec. 2.7), T* = 0.7541894 s here
(``models.brachistochrone.cycloid``). With ``compare`` the example also runs the other
transcriptions.

Run: python examples/brachistochrone.py [OUTDIR]
     -> OUTDIR/brachistochrone.png, brachistochrone_states.png (default examples/out/)
"""

import sys
from pathlib import Path

import numpy as np

from models.brachistochrone import brachistochrone, cycloid
from ocp import OCP, Collocation, FreeTime, HermiteSimpson, MultipleShooting, Trapezoidal, solve

END, V0 = (2.0, 1.0), 0.5
"""End point (x, y) in m, y measured downwards; start speed in m/s."""


def descent(N: int = 40) -> OCP:
    """Minimum time from (0, 0) to ``END`` starting at ``V0``."""
    ocp = OCP(brachistochrone(v0=V0), N=N, T=FreeTime(1.0, 0.05, 10.0), name="brachistochrone")
    ocp.terminal_cost(ocp.T)
    ocp.initial_state([0.0, 0.0])
    ocp.final_state(list(END))
    ocp.guess(u=[np.pi / 2])
    return ocp


def main(outdir: Path, compare: bool = True) -> dict:
    """Solve, validate, compare with the cycloid; with ``compare`` every other transcription."""
    exact = cycloid(*END, g=9.81, v0=V0)
    traj = solve(descent(), Collocation(3))
    report = traj.validate()
    print(f"brachistochrone: T = {traj.duration:.9f} s, cycloid {exact.time:.9f} s\n"
          f"{report.summary()}")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    traj.plot(outdir / "brachistochrone_states.png", report=report,
              title="brachistochrone: states and path angle, validated by simulation")
    result = {"traj": traj, "report": report, "cycloid": exact, "duration [s]": traj.duration,
              "cycloid time [s]": exact.time,
              "figures": [plot_path(traj, exact, outdir / "brachistochrone.png"),
                          outdir / "brachistochrone_states.png"],
              "checks": {"converged and validated by simulation": report.ok,
                         "T = cycloid time to 1e-6 s": abs(traj.duration - exact.time) <= 1e-6}}
    if compare:
        for tr in (MultipleShooting("rk4", 4), Trapezoidal(), HermiteSimpson(),
                   Collocation(4, "radau")):
            other = solve(descent(), tr)
            result[f"T with {tr!r} [s]"] = other.duration
            result["checks"][f"{tr!r} validated"] = other.validate().ok
    return result


def plot_path(traj, exact, path: Path) -> Path:
    """The solved path (nodes and interpolation) over the analytic cycloid, y downwards."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.2), layout="constrained")
    c = exact.path(300)
    ax.plot(c[:, 0], c[:, 1], color="0.2", lw=3, alpha=0.35, label="cycloid (analytic)")
    fine = traj.x_at(np.linspace(traj.t[0], traj.t[-1], 400))
    ax.plot(fine[:, 0], fine[:, 1], color="C0", lw=1.2, label="solved")
    ax.plot(traj.x[:, 0], traj.x[:, 1], ".", color="C0", ms=4, label="nodes")
    ax.plot([0, END[0]], [0, END[1]], ":", color="0.5", label="straight line")
    ax.invert_yaxis()
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y (down) [m]")
    ax.legend(loc="upper right", fontsize="small")
    ax.set_title(f"brachistochrone: T = {traj.duration:.6f} s (cycloid {exact.time:.6f} s)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


if __name__ == "__main__":
    result = main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "out")
    failed = [check for check, passed in result["checks"].items() if not passed]
    if failed:
        sys.exit(f"{Path(sys.argv[0]).name}: checks failed: {failed}")
