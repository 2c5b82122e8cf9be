"""Why no time parametrisation exists: the first infeasible grid point and the limit there."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ocp.timing.limits import PathLimit
from ocp.timing.passes import ReachabilityPasses
from ocp.timing.result import TimingInfeasibleError
from ocp.timing.rows import X_BIG, StageRows
from ocp.timing.samples import PathSamples

__all__ = ["diagnose", "static_overload"]


def _joint_of(lim: PathLimit, component: int) -> int | None:
    j = int(lim.joints[component])
    return j if j >= 0 else None


def _what(lim: PathLimit, component: int) -> str:
    joint = _joint_of(lim, component)
    return (f"the {lim.name} limit" + (f" of joint {joint}" if joint is not None else "")
            + f" ({float(lim.bound[component]):.4g} {lim.unit})")


def static_overload(rows: StageRows) -> bool:
    """Some row no (u, x) can satisfy (a = b = 0 < c): a load at rest above its limit."""
    return bool(np.any((np.abs(rows.a) < 1e-12) & (np.abs(rows.b) < 1e-12) & (rows.c > 1e-12)))


def _unreachable(grid: np.ndarray, limits: Sequence[PathLimit], smp: PathSamples,
                 fail: int) -> TimingInfeasibleError:
    """Every point alone admits some (u, x), yet no profile gets through: typically a stretch
    where a static load exceeds its limit, passable only while the path speed falls (u < 0),
    until the speed runs out. Names its first grid point."""
    for lim in limits:
        load = lim.static_load(smp)
        if load is None or load.shape[-1] == 0:
            continue
        over = np.abs(load[:, 0, :]) / lim.bound - 1.0            # at rest, grid points
        hit = np.flatnonzero(np.max(over, axis=1) > 0)
        if hit.size:
            i = int(hit[0])
            comp = int(np.argmax(over[i]))
            return TimingInfeasibleError(
                f"parametrize: path infeasible from grid point {i} (s = {grid[i]:.6g}) on: "
                f"{_what(lim, comp)} is below the static load there "
                f"({float(load[i, 0, comp]):.4g} {lim.unit}, gravity); the arm could pass only "
                "while slowing down, and the path speed runs out before the load falls",
                index=i, s=float(grid[i]), kind=lim.name, joint=_joint_of(lim, comp),
                limit=float(lim.bound[comp]), hint=f"raise that {lim.name} limit or change "
                "the path")
    i = max(fail, 0)
    return TimingInfeasibleError(
        f"parametrize: the limits can be met at every grid point, but no profile joins the "
        f"start and end path speeds (not controllable at stage {fail}, s = {grid[i]:.6g})",
        index=i, s=float(grid[i]), hint="check sd_start / sd_end, or refine the grid")


def diagnose(rows: StageRows, grid: np.ndarray, limits: Sequence[PathLimit],
             smp: PathSamples, passes: ReachabilityPasses, fail: int) -> TimingInfeasibleError:
    """The error to raise when TOPP-RA finds no profile (``fail``: its failing stage)."""
    from scipy.optimize import linprog

    static = np.any((np.abs(rows.a) < 1e-12) & (np.abs(rows.b) < 1e-12) & (rows.c > 1e-12),
                    axis=1)
    X = passes.feasible_sets()
    bad = np.flatnonzero(static | ~np.all(np.isfinite(X), axis=1) | (X[:, 1] < X[:, 0] - 1e-9))
    if bad.size == 0:
        return _unreachable(grid, limits, smp, fail)
    i = int(bad[0])
    s_i = float(grid[i])
    # least-violation point (u, x >= 0, t): minimise t s.t. rows <= t
    a, b, c = rows.a[i], rows.b[i], rows.c[i]
    res = linprog(np.array([0.0, 0.0, 1.0]), A_ub=np.column_stack([a, b, -np.ones_like(a)]),
                  b_ub=-c, bounds=[(-1e8, 1e8), (0.0, X_BIG), (None, None)], method="highs")
    r = -1
    extra = ""
    if np.max(c) > 0:                     # rows violated at rest (u = x = 0): static loads
        r = int(np.argmax(c))
        extra = (f" (the static load at rest exceeds it by {100 * float(c[r]):.3g} %, and no "
                 "path acceleration relieves every joint at once)")
    elif res.status == 0:
        u, x, _ = res.x
        viol = a * u + b * x + c
        r = int(np.argmax(viol))
        extra = f" (least possible excess: {100 * float(viol[r]):.3g} % of the limit)"
    if r < 0:
        return TimingInfeasibleError(
            f"parametrize: path infeasible at grid point {i} (s = {s_i:.6g}): the limits cannot "
            "be met at any path speed", index=i, s=s_i,
            hint="raise a limit or change the path; no slower timing can help")
    lim = limits[int(rows.limit[r])]
    comp = int(rows.component[r])
    load = lim.static_load(smp)
    if load is not None:
        joint = _joint_of(lim, comp)
        who = f"joint {joint}" if joint is not None else lim.name
        extra += f"; gravity load of {who} there: {float(load[i, 0, comp]):.4g} {lim.unit}"
    return TimingInfeasibleError(
        f"parametrize: path infeasible at grid point {i} (s = {s_i:.6g}): {_what(lim, comp)} "
        f"cannot be met at any path speed{extra}",
        index=i, s=s_i, kind=lim.name, joint=_joint_of(lim, comp),
        limit=float(lim.bound[comp]), hint="raise that limit or change the path; no slower "
        "timing can help")
