"""Figures of time parametrisation and tracking (``ocp.timing``).

* ``plot_phase_plane(result)``: the (s, ṡ) profile under the maximum velocity curve.
* ``plot_limits(result)``: every limit of the result over time, each divided by its limit
  (the ±1 lines are the limits).
* ``plot_tracking(report)``: reference against simulated joints, the tracking error, and the
  commanded torques against their limits.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ocp.errors import InvalidInputError
from ocp.plot.style import figure_path, joint_labels, legend, readable, set_title, write_figure
from solvers.checks import integer

__all__ = ["plot_limits", "plot_phase_plane", "plot_tracking"]


def _figure(size: tuple[float, float]) -> Any:
    from matplotlib.figure import Figure

    return Figure(figsize=size, layout="constrained")


def _save(fig: Any, path: str | os.PathLike[str] | None, dpi: int) -> Any:
    if path is not None:              # the format follows the suffix, as matplotlib's
        write_figure(fig, figure_path(path), dpi)
    return fig


def _require(value: Any, attributes: tuple[str, ...], name: str, expected: str) -> None:
    """A toolbox error unless ``value`` has every one of ``attributes`` (e.g. a string)."""
    missing = [a for a in attributes if not hasattr(value, a)]
    if missing:
        raise InvalidInputError(f"{name}: expected {expected}, got {type(value).__name__} "
                                f"(no {', '.join(missing)})")


def plot_phase_plane(result: Any, path: str | os.PathLike[str] | None = None, *,
                     dpi: int = 110) -> Any:
    """(s, ṡ) phase plane of a ``TimingResult``: the profile and the maximum velocity curve
    (largest ṡ at which the limits can still be met at s). Returns the Figure."""
    _require(result, ("grid", "sd", "velocity_limit_curve", "duration", "worst_ratio"),
             "result", "an ocp.timing TimingResult")
    s_fine = np.linspace(result.grid[0], result.grid[-1], max(400, result.grid.size))
    s_mvc, sd_mvc = result.velocity_limit_curve(s_fine)
    fig = _figure((6.5, 4.2))
    ax = fig.add_subplot(1, 1, 1)
    cap = 3.0 * max(float(np.max(result.sd)), 1e-9)
    ax.plot(s_mvc, np.minimum(sd_mvc, cap), color="C3", lw=1.2,
            label="maximum velocity curve")
    ax.plot(result.grid, result.sd, color="C0", lw=1.5, label="time-optimal profile")
    ax.set_ylim(0, 1.15 * min(cap, float(np.max(np.minimum(sd_mvc, cap)))))
    ax.set_xlabel("path coordinate s [-]")
    ax.set_ylabel("path speed ds/dt [1/s]")
    ax.set_title(f"TOPP-RA phase plane: T = {result.duration:.4g} s, "
                 f"worst limit ratio {result.worst_ratio:.6f}")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return _save(fig, path, dpi)


def plot_limits(result: Any, path: str | os.PathLike[str] | None = None, *,
                n_points: int = 2000, dpi: int = 110) -> Any:
    """Every limit of a ``TimingResult`` (``result.limits``: joint velocities,
    accelerations, torques, tool speed, or any ``PathLimit``) over time, each component
    divided by its limit (the dashed ±1 lines are the limits). Returns the Figure."""
    _require(result, ("duration", "normalized", "limits", "joints"), "result",
             "an ocp.timing TimingResult")
    n_points = integer(n_points, "n_points", 2)
    t = np.linspace(0.0, result.duration, n_points)
    values = result.normalized(t)
    panels = []
    for lim in result.limits:                  # joints numbered from 1, as everywhere
        labels = [f"q{j + 1}" if j >= 0 else lim.name for j in lim.joints]
        panels.append((f"{lim.name} / limit [-]", values[lim.name], labels))
    if not panels:
        _, qd, _ = result.joints(t)
        panels.append(("velocity [rad/s]", qd, joint_labels(qd.shape[1])[0]))
    fig = _figure((7.8, 2.2 * len(panels) + 0.9))
    set_title(fig, f"Timed motion (T = {result.duration:.4g} s): each limited quantity divided "
                   "by its limit (dashed: ±1)")
    for k, (name, val, labels) in enumerate(panels):
        ax = fig.add_subplot(len(panels), 1, k + 1)
        for j in range(val.shape[1]):
            ax.plot(t, val[:, j], lw=1.0, label=labels[j])
        if "limit" in name:
            for y in (-1.0, 1.0):
                ax.axhline(y, color="k", ls="--", lw=0.8)
        ax.set_ylabel(name)
        ax.grid(True, alpha=0.3)
        legend(ax, outside=True, fontsize=7)
    ax.set_xlabel("time [s]")
    return _save(fig, path, dpi)


def plot_tracking(report: Any, path: str | os.PathLike[str] | None = None, *,
                  dpi: int = 110) -> Any:
    """A ``TrackingReport``: reference (dashed) against simulated joints, the joint errors,
    and the torques against their limits (dashed). Returns the Figure."""
    _require(report, ("t", "q", "q_ref", "error", "tau", "tau_max", "tol", "mismatch"),
             "report", "an ocp.timing.tracking TrackingReport")
    fig = _figure((8.2, 8.0))
    t = report.t
    n = report.q.shape[1]
    ax1 = fig.add_subplot(3, 1, 1)
    names = joint_labels(n)[0]                 # q1..qn, as in every figure
    for j in range(n):
        line, = ax1.plot(t, report.q[:, j], lw=1.2, label=names[j])
        ax1.plot(t, report.q_ref[:, j], "--", lw=0.9, color=line.get_color())
    ax1.set_ylabel("q [rad] (dashed: reference)")
    robot = (f"robot {100 * report.mismatch:.0f} % heavier than the model" if report.mismatch > 0
             else f"robot {100 * -report.mismatch:.0f} % lighter than the model"
             if report.mismatch < 0 else "exact model")
    set_title(fig, f"Tracking the timed motion by {_words(report.controller)}, {robot}: "
                   f"{'within' if report.ok else 'NOT within'} {report.tol:g} rad")
    legend(ax1, outside=True, fontsize=7)
    ax1.grid(True, alpha=0.3)
    ax2 = fig.add_subplot(3, 1, 2, sharex=ax1)
    for j in range(n):
        ax2.plot(t, report.error[:, j], lw=1.0)
    ax2.axhline(report.tol, color="k", ls=":", lw=0.8)
    ax2.axhline(-report.tol, color="k", ls=":", lw=0.8)
    ax2.set_ylabel("error q_ref - q [rad]\n(dotted: tolerance)")
    ax2.grid(True, alpha=0.3)
    ax3 = fig.add_subplot(3, 1, 3, sharex=ax1)
    for j in range(n):
        line, = ax3.plot(t, report.tau[:, j], lw=1.0)
        if np.isfinite(report.tau_max[j]):
            for sgn in (-1, 1):
                ax3.axhline(sgn * report.tau_max[j], color=line.get_color(), ls="--", lw=0.7)
    ax3.set_ylabel("torque [N m] (dashed: limits)")
    ax3.set_xlabel("time [s]")
    ax3.grid(True, alpha=0.3)
    return _save(fig, path, dpi)


def _words(name: str) -> str:
    """A controller's class name in words: ``ComputedTorque`` -> "computed torque"."""
    import re

    return readable(re.sub(r"(?<=[a-z])(?=[A-Z])", " ", str(name))).lower() or "the controller"
