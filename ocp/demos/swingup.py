"""Showcase: the cart-pole swing-up (Kelly 2017) and the brachistochrone, solved, validated by
simulation and plotted.

Cart-pole (``models.cartpole``, Kelly 2017 Appendix E: m1 = 1 kg, m2 = 0.3 kg, l = 0.5 m,
g = 9.81 m/s², |u| <= 20 N, |q1| <= 2 m): from hanging at rest at q1 = 0 to upright at rest
at q1 = d = 1 m in T = 2 s, minimising ∫ u² dt. With multiple shooting (one RK4 step per
interval, N = 100) and the states linearly interpolated between the boundary values as the
guess (u = 0), every tool in benchmarks/PROBLEMS.md finds J* = 58.888336 N² s
(benchmarks/PROBLEMS.md, P1).

Brachistochrone (``models.brachistochrone``): minimum time from (0, 0) to (2 m, 1 m below)
starting at v0 = 0.5 m/s, against the analytic cycloid (``models.brachistochrone.cycloid``).

The scenario functions here are also what ``examples/cartpole_swingup.py`` and
``examples/brachistochrone.py`` run; ``OCPRun`` and ``run_lines`` are shared by the other OCP
showcases (``ocp.demos.ocp_vehicles``, ``ocp.demos.arm_min_time``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from models.brachistochrone import Cycloid, brachistochrone, cycloid
from models.cartpole import cartpole
from ocp.demos import DemoResult
from ocp.problem import OCP, FreeTime
from ocp.solve import OCPSolver
from ocp.transcription import Collocation, MultipleShooting

TITLE = "Trajectory optimisation: cart-pole swing-up (Kelly 2017) and the brachistochrone"

CARTPOLE_REFERENCE = 58.888336
"""P1 objective (N² s) found by every tool in benchmarks/PROBLEMS.md (PROBLEMS.md)."""


@dataclass
class OCPRun:
    """One solved and validated optimal control problem.

    Attributes:
        name: short label.
        traj: the solved ``Trajectory`` (or a ``MultiPhaseSolution``).
        reports: one ``ValidationReport`` per phase.
        objective: the NLP objective.
        iterations: NLP iterations.
        solver_s: the solver's own wall time (``t_wall_total``), s.
        build_s: transcription and solver construction, s.
        wall_s: build + solve + decode, s.
        reference: an outside value for ``objective`` (nan when none).
        extras: other measured numbers, by name.
    """

    name: str
    traj: Any
    reports: list[Any]
    objective: float
    iterations: int
    solver_s: float
    build_s: float
    wall_s: float
    reference: float = float("nan")
    extras: dict[str, float] = field(default_factory=dict)

    @property
    def converged(self) -> bool:
        """Whether the NLP solver converged."""
        return bool(self.traj.converged)

    @property
    def validated(self) -> bool:
        """Whether every phase passed validation by simulation."""
        return all(r.ok for r in self.reports)

    @property
    def ok(self) -> bool:
        """Converged and validated."""
        return self.converged and self.validated

    def summary(self) -> str:
        """Objective, times and every validation summary."""
        return "\n".join(run_lines(self) + [r.summary() for r in self.reports])


def solve_and_validate(name: str, problem: Any, transcription: Any, solver: str = "ipopt", *,
                       reference: float = float("nan"), validate_options: dict | None = None,
                       **nlp_options: Any) -> OCPRun:
    """Build, solve (``OCPSolver``) and validate every phase by simulation (``traj.validate``)."""
    t0 = time.perf_counter()
    s = OCPSolver(problem, transcription, solver, **nlp_options)
    t1 = time.perf_counter()
    traj = s.solve()
    t2 = time.perf_counter()
    phases = list(traj.phases) if hasattr(traj, "phases") else [traj]
    reports = [ph.validate(**(validate_options or {})) for ph in phases]
    stats = traj.stats
    objective = float(s.last.f) if s.last is not None else float("nan")
    return OCPRun(name, traj, reports, objective, int(stats["iterations"]),
                  float(stats["solve_time"]), t1 - t0, t2 - t0, reference)


def run_lines(run: OCPRun) -> list[str]:
    """Short lines: objective (and reference), iterations, times, validation verdicts."""
    ref = ""
    if np.isfinite(run.reference):
        rel = abs(run.objective - run.reference) / max(abs(run.reference), 1e-12)
        ref = f" (reference {run.reference:.9g}, rel. diff {rel:.1e})"
    lines = [f"{run.name}: objective {run.objective:.9g}{ref}; {run.iterations} iterations; "
             f"solver {1e3 * run.solver_s:.1f} ms, build+solve {run.wall_s:.2f} s; "
             f"{'converged' if run.converged else 'NOT CONVERGED'}"]
    for i, r in enumerate(run.reports):
        tag = f" phase {i}" if len(run.reports) > 1 else ""
        lines.append(f"  validation{tag}: {'PASSED' if r.ok else 'FAILED'}; max rel. state "
                     f"deviation {np.nanmax(r.max_rel_deviation):.2e}, worst bound violation "
                     f"{r.worst_violation:.1e}")
        lines += [f"    {f}" for f in r.failures()]
    for key, val in run.extras.items():
        lines.append(f"  {key}: {val:.6g}")
    return lines


# ====================================================================== cart-pole
def cartpole_problem(N: int = 100, T: float = 2.0, d: float = 1.0) -> OCP:
    """P1: from x(0) = 0 to x(T) = (d, π, 0, 0), min ∫ F² dt, Kelly bounds; linear guess."""
    ocp = OCP(cartpole(), N=N, T=T, name="cartpole swingup")
    ocp.running_cost(ocp.control("F") ** 2)
    ocp.initial_state([0.0, 0.0, 0.0, 0.0])
    ocp.final_state([d, np.pi, 0.0, 0.0])
    ocp.guess(x="linear", u=[0.0])
    return ocp


def cartpole_swingup(N: int = 100, transcription: Any = None, solver: str = "ipopt",
                     **nlp_options: Any) -> OCPRun:
    """Solve P1 (default: multiple shooting, one RK4 step per interval, IPOPT) and validate."""
    tr = transcription if transcription is not None else MultipleShooting("rk4", 1)
    reference = CARTPOLE_REFERENCE if (isinstance(tr, MultipleShooting) and tr.substeps == 1
                                       and tr.integrator == "rk4" and N == 100) else np.nan
    run = solve_and_validate("cart-pole swing-up", cartpole_problem(N), tr, solver,
                             reference=reference, **nlp_options)
    traj = run.traj
    run.extras["peak |F| [N]"] = float(np.max(np.abs(traj.u)))
    run.extras["peak |q1| [m]"] = float(np.max(np.abs(traj.state("q1"))))
    return run


def plot_cartpole_snapshots(traj: Any, path: Path, n_frames: int = 11) -> Path:
    """Stroboscopic picture of the swing-up: cart and pole at ``n_frames`` instants (PNG)."""
    from matplotlib.figure import Figure

    length = float(traj.p[2]) if traj.p is not None else 0.5
    fig = Figure(figsize=(9.0, 3.6), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    times = np.linspace(traj.t[0], traj.t[-1], n_frames)
    xs = traj.x_at(times)
    fine = traj.x_at(np.linspace(traj.t[0], traj.t[-1], 400))
    tip = np.column_stack([fine[:, 0] + length * np.sin(fine[:, 1]),
                           -length * np.cos(fine[:, 1])])
    ax.plot(tip[:, 0], tip[:, 1], color="C1", lw=1, alpha=0.6, label="pole tip path")
    for k, (tk, xk) in enumerate(zip(times, xs)):
        shade = 0.25 + 0.75 * k / max(n_frames - 1, 1)
        q1, q2 = xk[0], xk[1]
        ax.add_patch(_rect(q1 - 0.1, -0.05, 0.2, 0.1, shade))
        ax.plot([q1, q1 + length * np.sin(q2)], [0, -length * np.cos(q2)], "-o",
                color=(0.1, 0.2, 0.7, shade), ms=4, lw=2)
        if k in (0, n_frames - 1):
            ax.annotate(f"t = {tk:.2f} s", (q1, 0.62 if k else -0.7), ha="center",
                        fontsize="small")
    ax.axhline(0, color="0.4", lw=0.8)
    ax.axvline(-2, color="0.35", ls="--", lw=1)
    ax.axvline(2, color="0.35", ls="--", lw=1, label="track limits")
    ax.set_aspect("equal")
    ax.set_xlim(-0.8, 2.2)
    ax.set_ylim(-0.8, 0.8)
    ax.set_xlabel("cart position q1 [m]")
    ax.set_ylabel("height [m]")
    ax.legend(loc="lower right", fontsize="small")
    ax.set_title(f"cart-pole swing-up, {n_frames} snapshots over {traj.duration:.2f} s")
    path = Path(path).with_suffix(".png")
    fig.savefig(path, dpi=110)
    return path


def _rect(x: float, y: float, w: float, h: float, alpha: float) -> Any:
    from matplotlib.patches import Rectangle

    return Rectangle((x, y), w, h, facecolor=(0.3, 0.3, 0.3, alpha * 0.6),
                     edgecolor=(0, 0, 0, alpha))


# ====================================================================== brachistochrone
BRACHISTOCHRONE_END = (2.0, 1.0)
"""End point (x, y) in m, y measured downwards from the start."""

BRACHISTOCHRONE_V0 = 0.5
"""Start speed, m/s (v0 > 0 keeps the speed-from-energy ODE regular at the start)."""


def brachistochrone_problem(N: int = 40, end: tuple[float, float] = BRACHISTOCHRONE_END,
                            v0: float = BRACHISTOCHRONE_V0) -> OCP:
    """Minimum time from (0, 0) to ``end`` (m, y down) with start speed v0 (m/s)."""
    ocp = OCP(brachistochrone(v0=v0), N=N, T=FreeTime(1.0, 0.05, 10.0), name="brachistochrone")
    ocp.terminal_cost(ocp.T)
    ocp.initial_state([0.0, 0.0])
    ocp.final_state([end[0], end[1]])
    ocp.guess(u=[np.pi / 2])
    return ocp


def brachistochrone_descent(N: int = 40, transcription: Any = None, solver: str = "ipopt",
                            end: tuple[float, float] = BRACHISTOCHRONE_END,
                            v0: float = BRACHISTOCHRONE_V0,
                            **nlp_options: Any) -> tuple[OCPRun, Cycloid]:
    """Solve the brachistochrone (default Legendre collocation of degree 3) and compare it with
    the cycloid: the time, and the largest distance of the solved nodes from the cycloid."""
    tr = transcription if transcription is not None else Collocation(3)
    exact = cycloid(end[0], end[1], g=9.81, v0=v0)
    run = solve_and_validate("brachistochrone", brachistochrone_problem(N, end, v0), tr, solver,
                             reference=exact.time, **nlp_options)
    traj = run.traj
    run.extras["time error [s]"] = run.objective - exact.time
    dev = np.linalg.norm(traj.x - exact.at_time(traj.t - traj.t[0]), axis=1)
    run.extras["max distance from the cycloid at the nodes [m]"] = float(np.max(dev))
    return run, exact


def plot_brachistochrone(traj: Any, exact: Cycloid, path: Path) -> Path:
    """The solved path (nodes and interpolation) over the analytic cycloid, y downwards (PNG)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 4.2), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    c = exact.path(300)
    ax.plot(c[:, 0], c[:, 1], color="0.2", lw=3, alpha=0.35, label="cycloid (analytic)")
    fine = traj.x_at(np.linspace(traj.t[0], traj.t[-1], 400))
    ax.plot(fine[:, 0], fine[:, 1], color="C0", lw=1.2, label="solved")
    ax.plot(traj.x[:, 0], traj.x[:, 1], ".", color="C0", ms=4)
    ax.plot([0, traj.x[-1, 0]], [0, traj.x[-1, 1]], ":", color="0.5", label="straight line")
    ax.invert_yaxis()
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y (down) [m]")
    ax.legend(loc="upper right", fontsize="small")
    ax.set_title(f"brachistochrone: T = {traj.duration:.6f} s (cycloid {exact.time:.6f} s)")
    path = Path(path).with_suffix(".png")
    fig.savefig(path, dpi=110)
    return path


# ====================================================================== demo
def run(outdir: Path) -> DemoResult:
    """Solve, validate and plot both problems; ok when both converge, validate and match their
    outside references (58.888336 to 1e-6 relative; the cycloid time to 1e-6 s)."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    lines: list[str] = []
    figures: list[Path] = []
    cp = cartpole_swingup()
    lines += run_lines(cp)
    cp.traj.plot(outdir / "cartpole_swingup.png", report=cp.reports[0])
    figures.append(outdir / "cartpole_swingup.png")
    figures.append(plot_cartpole_snapshots(cp.traj, outdir / "cartpole_snapshots.png"))
    cp_match = abs(cp.objective - CARTPOLE_REFERENCE) <= 1e-6 * CARTPOLE_REFERENCE
    br, exact = brachistochrone_descent()
    lines += run_lines(br)
    figures.append(plot_brachistochrone(br.traj, exact, outdir / "brachistochrone.png"))
    br_match = abs(br.objective - exact.time) <= 1e-6
    ok = cp.ok and br.ok and cp_match and br_match
    return DemoResult("swingup", ok, lines, figures)
