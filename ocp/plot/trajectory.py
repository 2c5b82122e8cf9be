"""Figures of trajectories (the only module of ``ocp`` that imports matplotlib).

* ``plot_trajectory``: states and controls against time with names, units and bounds (dashed),
  and, when the model says how, the path in space: the end effector of an arm
  (``model.meta["chain"]``, via ``chain.fk``) in 3-D, or a vehicle's path in the plane
  (``meta["xy"] = (ix, iy)``) or in 3-D (``meta["xyz"] = (ix, iy, iz)``; with
  ``meta["frame"] == "NED"`` z points down, so the height -z is drawn upwards).
* ``plot_phase``: one state against another.
* ``plot_path``: the spatial path alone.

Figures are ``matplotlib.figure.Figure`` objects built without pyplot (no GUI, no global
state); each function saves a PNG when ``path`` is given.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.gridspec import GridSpec

from ocp.errors import InvalidInputError
from ocp.trajectory import Trajectory

BOUND_STYLE: dict[str, Any] = {"color": "0.35", "linestyle": "--", "linewidth": 1.0}
"""Line style of bounds."""


def _check(traj: Any) -> Trajectory:
    if not isinstance(traj, Trajectory):
        raise InvalidInputError(f"traj: expected a Trajectory, got {type(traj).__name__}")
    return traj


def _save(fig: Figure, path: str | os.PathLike[str] | None, dpi: int) -> None:
    if path is None:
        return
    target = Path(path)
    if target.suffix.lower() != ".png":
        target = target.with_suffix(".png")
    target.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(target, dpi=dpi)


def _label(name: str, unit: str) -> str:
    return name if unit in ("", "-") else f"{name} [{unit}]"


def _indices(sel: Sequence[str | int] | None, names: tuple[str, ...], what: str,
             index: Any) -> list[int]:
    if sel is None:
        return list(range(len(names)))
    out = []
    for s in sel:
        if isinstance(s, (int, np.integer)):
            if not 0 <= int(s) < len(names):
                raise InvalidInputError(f"{what}: index {s} out of range 0..{len(names) - 1}")
            out.append(int(s))
        else:
            out.append(index(s))
    return out


def _fine_times(traj: Trajectory, n: int) -> np.ndarray:
    t = traj.t
    extra = np.linspace(t[0], t[-1], max(n, 2))
    return np.union1d(t, extra)


def _control_curve(traj: Trajectory, j: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """u_j(t) drawn with its jumps: left and right values at each break of u_interp."""
    pp = traj.u_interp
    b = pp.breaks
    if pp.degree == 0:
        tt = np.repeat(b, 2)[1:-1]
        vals = np.repeat(pp.coeffs[:, 0, j], 2)
        return tt, vals
    per = max(2, n // pp.n_intervals + 1)
    ts, vs = [], []
    for k in range(pp.n_intervals):
        s = np.linspace(0.0, b[k + 1] - b[k], per)
        c = pp.coeffs[k, :, j]
        v = np.polyval(c[::-1], s)
        ts.append(b[k] + s)
        vs.append(v)
    return np.concatenate(ts), np.concatenate(vs)


def _spatial_kind(traj: Trajectory) -> str | None:
    model = traj.model
    if model is None:
        return None
    meta = getattr(model, "meta", {}) or {}
    if meta.get("chain") is not None:
        return "chain"
    if meta.get("xyz") is not None:
        return "xyz"
    if meta.get("xy") is not None:
        return "xy"
    return None


def spatial_path(traj: Trajectory, n: int = 400) -> tuple[np.ndarray, list[str]]:
    """Points of the spatial path (M, 2 or 3) and axis labels, from ``model.meta``.

    Arms: tool positions from ``chain.fk`` at the interpolated joint angles. Vehicles:
    the states named by ``meta["xy"]`` / ``meta["xyz"]``; in a ``"NED"`` frame the third
    coordinate returned is the height -z.
    """
    kind = _spatial_kind(_check(traj))
    if kind is None:
        raise InvalidInputError("spatial_path: the trajectory's model has no meta['chain'], "
                                "meta['xy'] or meta['xyz']")
    model = traj.model
    tt = _fine_times(traj, n)
    xs = traj.x_at(tt)
    if kind == "chain":
        chain = model.meta["chain"]
        nq = int(getattr(chain, "n", model.nx // 2))
        tips = []
        for q in xs[:, :nq]:
            pose = np.asarray(chain.fk(q), dtype=float)
            tips.append(pose[:3, 3] if pose.shape == (4, 4) else pose.reshape(-1)[:3])
        return np.array(tips), ["x [m]", "y [m]", "z [m]"]
    idx = tuple(int(i) for i in model.meta[kind])
    expected = 3 if kind == "xyz" else 2
    if len(idx) != expected:
        raise InvalidInputError(f"meta[{kind!r}]: expected {expected} state indices, got {idx}")
    pts = xs[:, list(idx)].copy()
    labels = [_label(traj.state_names[i], traj.state_units[i]) for i in idx]
    if kind == "xyz" and str(model.meta.get("frame", "")).upper() == "NED":
        pts[:, 2] = -pts[:, 2]
        labels[2] = _label(f"height -{traj.state_names[idx[2]]}", traj.state_units[idx[2]])
    return pts, labels


def _draw_path(ax: Any, pts: np.ndarray, labels: list[str], title: str) -> None:
    if pts.shape[1] == 3:
        ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], color="C0")
        ax.scatter(*pts[0], color="C2", label="start")
        ax.scatter(*pts[-1], color="C3", label="end")
        ax.set_xlabel(labels[0])
        ax.set_ylabel(labels[1])
        ax.set_zlabel(labels[2])
        ax.set_box_aspect(None, zoom=0.82)  # room for the axis labels inside the panel
    else:
        ax.plot(pts[:, 0], pts[:, 1], color="C0")
        ax.plot(*pts[0], "o", color="C2", label="start")
        ax.plot(*pts[-1], "s", color="C3", label="end")
        ax.set_xlabel(labels[0])
        ax.set_ylabel(labels[1])
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize="small")


def plot_trajectory(
    traj: Trajectory,
    path: str | os.PathLike[str] | None = None,
    *,
    states: Sequence[str | int] | None = None,
    controls: Sequence[str | int] | None = None,
    bounds: bool = True,
    spatial: bool = True,
    report: Any = None,
    n_points: int = 400,
    title: str | None = None,
    dpi: int = 110,
) -> Figure:
    """States and controls against time, one panel each, with bounds dashed.

    Args:
        traj: the trajectory.
        path: write the figure there as PNG (suffix forced to .png).
        states, controls: names or indices to show (default all).
        bounds: draw finite bounds as dashed lines.
        spatial: add the spatial path panel when the model's meta describes one.
        report: a ``ValidationReport``; its simulated states are drawn dotted.
        n_points: points of the interpolated curves.
        title: figure title (default the label, else the model's name).
    Returns:
        the Figure; its axes carry the names and units as labels.
    """
    traj = _check(traj)
    si = _indices(states, traj.state_names, "states", traj.state_index)
    ci = _indices(controls, traj.control_names, "controls", traj.control_index)
    panels = [("x", i) for i in si] + [("u", j) for j in ci]
    if not panels:
        raise InvalidInputError("plot_trajectory: nothing to plot (no states or controls)")
    kind = _spatial_kind(traj) if spatial else None
    ncols = 2 if len(panels) > 3 else 1
    nrows = int(np.ceil(len(panels) / ncols))
    width = 5.0 * ncols + (5.5 if kind else 0.0)
    fig = Figure(figsize=(width, max(2.2 * nrows, 3.5) + 0.6), layout="constrained")
    gs = GridSpec(nrows, ncols + (1 if kind else 0), figure=fig,
                  width_ratios=[1.0] * ncols + ([1.15] if kind else []))
    bnd = traj.bounds()
    tt = _fine_times(traj, n_points)
    xs = traj.x_at(tt)
    for n, (what, i) in enumerate(panels):
        ax = fig.add_subplot(gs[n // ncols, n % ncols])
        if what == "x":
            ax.plot(tt, xs[:, i], color="C0", label="trajectory")
            ax.plot(traj.t, traj.x[:, i], ".", color="C0", markersize=3)
            if report is not None:
                ax.plot(report.t_fine, report.x_sim[:, i], ":", color="C3", label="simulated")
            ax.set_ylabel(_label(traj.state_names[i], traj.state_units[i]))
            lo, hi = bnd["x_lb"][i], bnd["x_ub"][i]
        else:
            tc, vc = _control_curve(traj, i, n_points)
            ax.plot(tc, vc, color="C1", label="control")
            ax.set_ylabel(_label(traj.control_names[i], traj.control_units[i]))
            lo, hi = bnd["u_lb"][i], bnd["u_ub"][i]
        if bounds:
            for val in (lo, hi):
                if np.isfinite(val):
                    ax.axhline(val, **BOUND_STYLE)
        ax.grid(True, alpha=0.3)
        ax.set_xlim(traj.t[0], traj.t[-1])
        if n // ncols == nrows - 1 or n + ncols >= len(panels):
            ax.set_xlabel("t [s]")
        if n == 0 and report is not None:
            ax.legend(loc="best", fontsize="small")
    if kind:
        pts, labels = spatial_path(traj, n_points)
        ax3 = fig.add_subplot(gs[:, -1], projection="3d" if pts.shape[1] == 3 else None)
        _draw_path(ax3, pts, labels, "end-effector path" if kind == "chain" else "path")
    name = title if title is not None else (traj.label or (traj.model.name if traj.model
                                                              else "trajectory"))
    extra = []
    if traj.cost is not None:
        extra.append(f"cost {traj.cost:.6g}")
    if not traj.converged:
        extra.append("NOT CONVERGED")
    if report is not None:
        extra.append("validated" if report.ok else "VALIDATION FAILED")
    fig.suptitle(name + (f" ({', '.join(extra)})" if extra else ""))
    _save(fig, path, dpi)
    return fig


def plot_phase(
    traj: Trajectory,
    i: str | int,
    j: str | int,
    path: str | os.PathLike[str] | None = None,
    *,
    n_points: int = 400,
    bounds: bool = True,
    dpi: int = 110,
) -> Figure:
    """Phase portrait: state ``j`` against state ``i`` (names or indices), bounds dashed."""
    traj = _check(traj)
    (ii,) = _indices([i], traj.state_names, "i", traj.state_index)
    (jj,) = _indices([j], traj.state_names, "j", traj.state_index)
    tt = _fine_times(traj, n_points)
    xs = traj.x_at(tt)
    fig = Figure(figsize=(5.5, 4.5), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(xs[:, ii], xs[:, jj], color="C0")
    ax.plot(traj.x[:, ii], traj.x[:, jj], ".", color="C0", markersize=3)
    ax.plot(traj.x[0, ii], traj.x[0, jj], "o", color="C2", label="start")
    ax.plot(traj.x[-1, ii], traj.x[-1, jj], "s", color="C3", label="end")
    if bounds:
        bnd = traj.bounds()
        for val in (bnd["x_lb"][ii], bnd["x_ub"][ii]):
            if np.isfinite(val):
                ax.axvline(val, **BOUND_STYLE)
        for val in (bnd["x_lb"][jj], bnd["x_ub"][jj]):
            if np.isfinite(val):
                ax.axhline(val, **BOUND_STYLE)
    ax.set_xlabel(_label(traj.state_names[ii], traj.state_units[ii]))
    ax.set_ylabel(_label(traj.state_names[jj], traj.state_units[jj]))
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    ax.set_title(f"{traj.state_names[jj]} vs {traj.state_names[ii]}")
    _save(fig, path, dpi)
    return fig


def plot_path(traj: Trajectory, path: str | os.PathLike[str] | None = None, *,
              n_points: int = 400, dpi: int = 110) -> Figure:
    """The spatial path alone (arm end effector in 3-D, vehicle in the plane or 3-D)."""
    pts, labels = spatial_path(_check(traj), n_points)
    fig = Figure(figsize=(6.0, 5.0), layout="constrained")
    ax = fig.add_subplot(1, 1, 1, projection="3d" if pts.shape[1] == 3 else None)
    kind = _spatial_kind(traj)
    _draw_path(ax, pts, labels, "end-effector path" if kind == "chain" else "path")
    _save(fig, path, dpi)
    return fig
