"""Showcase: PUMA 560 tool waypoints -> IK -> TOPP-RA with torque limits -> computed-torque
tracking in simulation with a 10 % model mismatch.

1. Four tool poses around a home pose (translations of 0.2-0.3 m, turns about z) become
   joint waypoints by iterative IK (``ocp.ik``, joint limits on top, pose below), each solve
   warm-started from the previous one.
2. A C2 spline through them (chord-length knots) is timed by ``ocp.timing.parametrize``
   under 90 % of the joint-rate limits and 85 % of the torque limits (inverse dynamics along
   the path); the margins are for the feedback under mismatch. The limits are then checked
   independently: RNEA at 5000 uniform times.
3. ``ocp.validate_tracking`` simulates the arm (CVODES) under computed-torque control
   (kp = 400, kd = 40: ωn = 20 rad/s, ζ = 1) built on the nominal model, while the simulated
   robot is 10 % heavier (mass, first moments, inertias: M, b, g scaled by 1.1). With the exact
   model the same loop tracks to 1e-6 rad (cross-check).

ok only if every limit holds (profile within 1e-6 of its limits, closed-loop torques within
the robot's full limits) and the tracking error is small (< 1e-2 rad, tool < 5 mm).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ocp.demos import DemoResult

TITLE = "PUMA 560: IK waypoints, TOPP-RA under torque limits, computed-torque tracking"

Q_HOME = np.array([0.0, 0.8, -2.6, 0.0, 0.9, 0.0])
"""Home pose, rad (wrist well away from its q5 = 0 singularity)."""
OFFSETS = np.array([[0.0, 0.0, 0.0, 0.0], [-0.15, 0.20, 0.10, 0.3],
                    [-0.25, -0.10, -0.05, -0.2], [-0.05, -0.25, 0.10, 0.1]])
"""Tool waypoints relative to the home pose: dx, dy, dz (m), turn about world z (rad)."""
QD_SCALE, TAU_SCALE = 0.9, 0.85
MISMATCH = 0.10
KP, KD = 400.0, 40.0
ERROR_TOL, TOOL_TOL = 1e-2, 5e-3


@dataclass
class TimingDemo:
    """Everything the showcase computed."""

    chain: Any
    waypoints: np.ndarray
    ik_error: float
    result: Any
    independent_ratios: dict[str, float]
    exact: Any
    mismatched: Any
    times: dict[str, float]


def tool_targets(chain: Any) -> list[np.ndarray]:
    """The (4, 4) tool poses of ``OFFSETS`` around the home pose."""
    home = chain.fk(Q_HOME)
    out = []
    for dx, dy, dz, yaw in OFFSETS:
        c, s = np.cos(yaw), np.sin(yaw)
        rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        t = home.copy()
        t[:3, :3] = rz @ home[:3, :3]
        t[:3, 3] = home[:3, 3] + np.array([dx, dy, dz])
        out.append(t)
    return out


def joint_waypoints(chain: Any) -> tuple[np.ndarray, float]:
    """Joint waypoints (K, 6) from the tool poses by IK, and the largest IK error."""
    from ocp.ik import FrameTask, JointLimitTask, TaskStack, cartesian_path

    frame = FrameTask(name="tool")
    stack = TaskStack(chain, [JointLimitTask(), frame])
    res = cartesian_path(stack, frame, tool_targets(chain), Q_HOME, tol=1e-10, max_iter=200)
    if not np.all(res.converged):
        raise RuntimeError(f"IK did not converge for waypoints {np.flatnonzero(~res.converged)}")
    return res.q, float(np.max(res.error))


def compute(grid: int = 200) -> TimingDemo:
    """Run the whole pipeline (no figures)."""
    from models.robots import puma560
    from ocp.timing import parametrize
    from ocp.timing.controllers import ComputedTorque
    from ocp.timing.paths import SplinePath
    from ocp.timing.tracking import validate_tracking

    chain = puma560()
    times = {}
    t0 = time.perf_counter()
    wps, ik_err = joint_waypoints(chain)
    times["ik"] = time.perf_counter() - t0
    path = SplinePath.from_waypoints(wps, s="chord")
    t0 = time.perf_counter()
    res = parametrize(path, chain=chain, qd_max=QD_SCALE * chain.qd_max,
                      tau_max=TAU_SCALE * chain.tau_max, grid=grid)
    times["topp"] = time.perf_counter() - t0
    # independent check of the limits: RNEA at 5000 uniform times
    t = np.linspace(0.0, res.duration, 5000)
    q, qd, qdd = res.joints(t)
    tau = chain.batch("rnea", q, qd, qdd) + chain.batch("friction", qd)
    ratios = {"velocity": float(np.max(np.abs(qd) / (QD_SCALE * chain.qd_max))),
              "torque": float(np.max(np.abs(tau) / (TAU_SCALE * chain.tau_max)))}
    ctrl = ComputedTorque(chain, KP, KD)
    t0 = time.perf_counter()
    exact = validate_tracking(chain, res, ctrl, tol=1e-6)
    mism = validate_tracking(chain, res, ctrl, mismatch=MISMATCH, tol=ERROR_TOL)
    times["tracking"] = time.perf_counter() - t0
    return TimingDemo(chain, wps, ik_err, res, ratios, exact, mism, times)


def figures(demo: TimingDemo, outdir: Path) -> list[Path]:
    """Phase plane, limit ratios and tracking figures as PNGs in ``outdir``."""
    from ocp.plot.timing import plot_limits, plot_phase_plane, plot_tracking

    outdir.mkdir(parents=True, exist_ok=True)
    paths = [outdir / "timing_phase_plane.png", outdir / "timing_limits.png",
             outdir / "timing_tracking.png"]
    plot_phase_plane(demo.result, paths[0])
    plot_limits(demo.result, paths[1])
    plot_tracking(demo.mismatched, paths[2])
    return paths


def verdict(demo: TimingDemo) -> tuple[bool, list[str]]:
    """(ok, lines) of the showcase's checks."""
    res, mism, exact = demo.result, demo.mismatched, demo.exact
    limits_ok = (res.worst_ratio <= 1 + 1e-6
                 and max(demo.independent_ratios.values()) <= 1 + 1e-6)
    tool_err = float(np.nanmax(mism.ee_error))
    track_ok = (mism.ok and np.max(mism.torque_ratio) <= 1.0 and tool_err < TOOL_TOL
                and exact.ok)
    ok = bool(limits_ok and track_ok)
    lines = [
        f"IK: {demo.waypoints.shape[0]} tool poses -> joint waypoints, max pose error "
        f"{demo.ik_error:.1e} ({demo.times['ik']:.2f} s)",
        f"TOPP-RA ({res.grid.size} grid points, {demo.times['topp'] * 1e3:.0f} ms): duration "
        f"{res.duration:.4f} s (uncorrected {res.toppra_duration:.4f} s, slow-down "
        f"{res.time_scale - 1:.1e}); limits {100 * QD_SCALE:.0f} % rate, "
        f"{100 * TAU_SCALE:.0f} % torque",
        "worst limit ratio on the check grid "
        + ", ".join(f"{k} {v:.7f}" for k, v in res.ratios.items())
        + "; independent RNEA at 5000 times "
        + ", ".join(f"{k} {v:.7f}" for k, v in demo.independent_ratios.items()),
        f"exact model: max joint error {np.max(exact.max_error):.1e} rad "
        f"({'ok' if exact.ok else 'FAILED'})",
        f"{100 * MISMATCH:.0f} % heavier robot: max joint error {np.max(mism.max_error):.2e} rad "
        f"(< {ERROR_TOL:.0e}), tool error {tool_err * 1e3:.2f} mm (< {TOOL_TOL * 1e3:.0f}), "
        f"max |tau| / tau_max {np.max(mism.torque_ratio):.3f} (simulation "
        f"{demo.times['tracking']:.1f} s)",
        f"-> {'ok' if ok else 'FAILED'}",
    ]
    return ok, lines


def run(outdir: Path) -> DemoResult:
    """Run the showcase, write its figures into ``outdir``."""
    demo = compute()
    ok, lines = verdict(demo)
    return DemoResult("timing", ok, lines, figures(demo, Path(outdir)))
