"""Time-optimal parametrisation of a joint path with TOPP-RA, with verified limits.

A geometric path q(s), s in [s0, s1] (``ocp.timing.paths``), is timed as s(t) so that the
traversal time is minimal under the given limits (``ocp.timing.limits``: joint velocity,
acceleration, torque, tool speed, or any class of the ``PathLimit`` protocol).

Method. The path coordinate is gridded, s_0 < ... < s_N, and on each interval the path
acceleration u_i = s̈ is constant (x = ṡ² is linear in s, toppra's ``ParametrizeConstAccel``
output). Every limit is then an affine function of the stage variables (u_i, x_i) at *any*
point s_i + θ Δ_i of the interval, because x(θ) = x_i + 2 θ Δ_i u_i. Instead of toppra's
constraints at the grid points (collocation) or at both interval ends (interpolation), the rows
here hold at ``subpoints + 1`` points of every interval, and TOPP-RA's two reachability passes
solve that problem, every stage's 2-variable LP in closed form (``ocp.timing.polygons``,
``ocp.timing.passes``: numpy over all stages, no LP solver). The result is then checked on a
finer grid of every interval (with a parabolic estimate of each peak between samples); what
little still exceeds a limit (between sub-points, the friction estimate) is removed by
tightening the offending intervals and, last, by a uniform time scaling s(t) -> s(t / k), so
that no limit is exceeded by more than ``tol`` (relative) on the check grid. Friction depends
on ṡ = √x nonlinearly: it is evaluated at the previous pass's speed profile (a fixed-point
iteration), and checked exactly at the end.

The duration converges at first order in the grid spacing (constant s̈ per interval cannot
follow the continuous optimum's s̈ through a switch between limits, nor the rise from rest);
the default Chebyshev grid is dense at the ends, and ``refine=k`` inserts k points where the
profile switches between limits (``refined_grid``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ocp.timing.check import check_samples, ratios, tightening, uniform_scale
from ocp.timing.diagnose import diagnose, static_overload
from ocp.timing.limits import PathLimit, limits_from_keywords
from ocp.timing.passes import ReachabilityPasses
from ocp.timing.paths import JointPath
from ocp.timing.result import TimingResult
from ocp.timing.robot import ChainDynamics
from ocp.timing.rows import StageRows, build_rows
from ocp.timing.samples import PathSamples
from solvers.checks import float_array, integer, positive
from solvers.errors import DimensionError, InvalidInputError, SolverError

__all__ = ["MAX_GRID_POINTS", "make_grid", "parametrize", "refined_grid", "resolve_limits",
           "time_optimal"]

MAX_GRID_POINTS = 1_000_000
"""The most grid points ``make_grid`` takes: TOPP-RA needs about 3 kB per point (measured:
178 MB at 20,000 points), so 10⁶ points take about 3 GB; a larger grid would exhaust the
memory (the process is killed) instead of raising."""


def make_grid(path: JointPath, grid: Any) -> np.ndarray:
    """The (N+1,) grid: ``grid`` points with Chebyshev-Lobatto spacing, or the given array
    (strictly increasing, spanning the path)."""
    s0, s1 = path.s_range
    if isinstance(grid, (int, np.integer)):
        if grid < 3 or grid > MAX_GRID_POINTS:
            raise InvalidInputError(f"grid: expected 3 to {MAX_GRID_POINTS} points, got {grid}")
        # Chebyshev-Lobatto spacing: dense near the ends, where the path speed rises from and
        # falls to rest fastest (with a clamped path, q' = 0 there); on the P3 path this cuts
        # the duration excess over the converged optimum from 4 % to 0.7 % at 100 points
        k = np.arange(int(grid)) / (int(grid) - 1)
        g = s0 + (s1 - s0) * 0.5 * (1.0 - np.cos(np.pi * k))
        g[0], g[-1] = s0, s1
        return g
    g = float_array(grid, "grid", "a number of points or an (N+1,) array of path "
                    "coordinates").reshape(-1)
    if g.size < 3 or g.size > MAX_GRID_POINTS or not np.all(np.diff(g) > 0):
        raise InvalidInputError(f"grid: expected 3 to {MAX_GRID_POINTS} strictly increasing "
                                f"path coordinates, got {g.size} values")
    if abs(g[0] - s0) > 1e-12 or abs(g[-1] - s1) > 1e-12:
        raise InvalidInputError(f"grid: expected to span the path {path.s_range}, got "
                                f"[{g[0]}, {g[-1]}]")
    g[0], g[-1] = s0, s1
    return g


def resolve_limits(path: JointPath, limits: Sequence[PathLimit] | None,
                   chain: ChainDynamics | None, **keywords: Any) -> list[PathLimit]:
    """The keyword limits (``limits_from_keywords``) followed by ``limits``, checked against
    the path; limits without components (all inf) are dropped; names must be unique."""
    if not isinstance(path, JointPath):
        raise InvalidInputError(f"path: expected an ocp.timing.paths.JointPath, got "
                                f"{type(path)!r}")
    if chain is not None and getattr(chain, "n", path.n) != path.n:
        raise DimensionError(f"chain has {chain.n} joints, the path {path.n}")
    out = limits_from_keywords(path.n, chain, **keywords)
    for lim in limits or ():
        if not isinstance(lim, PathLimit):
            raise InvalidInputError(f"limits: expected PathLimit objects, got {type(lim)!r}")
        out.append(lim)
    out = [lim for lim in out if len(lim.joints) > 0]
    names = [lim.name for lim in out]
    if len(set(names)) != len(names):
        raise InvalidInputError(f"limits: expected unique names, got {names}")
    for lim in out:
        lim.check(path)
    if not out:
        raise InvalidInputError("parametrize: give at least one finite limit (qd_max, qdd_max, "
                                "tau_max, ee_speed_max or limits=[...])")
    return out


def _duration(grid: np.ndarray, sd: np.ndarray) -> float:
    with np.errstate(divide="ignore"):
        return float(np.sum(2 * np.diff(grid) / (sd[1:] + sd[:-1])))


def _toppra(path: JointPath, g: np.ndarray, limits: list[PathLimit], theta: np.ndarray,
            sd_start: float, sd_end: float,
            ) -> tuple[np.ndarray, StageRows, PathSamples, int]:
    """TOPP-RA with dense rows; friction by fixed-point iteration on the speed profile.
    Returns (sd (N+1,), the last rows, their path samples, passes)."""
    use_fr = any(lim.uses_speed_estimate for lim in limits)
    x_hat = np.zeros(g.size) if use_fr else None
    passes, prev = 0, np.inf
    while True:
        rows, smp = build_rows(path, g, limits, theta, x_hat)
        solver = ReachabilityPasses(rows, g, limits)
        sd, fail = solver.solve(sd_start, sd_end)
        if solver.static if solver.static is not None else static_overload(rows):
            raise diagnose(rows, g, limits, smp, solver, 0)
        passes += 1
        if sd is None:
            raise diagnose(rows, g, limits, smp, solver, fail)
        dur = _duration(g, sd)
        if not use_fr or abs(dur - prev) <= 1e-4 * dur or passes >= 4:
            return sd, rows, smp, passes
        prev = dur
        x_hat = sd ** 2


def _check_options(subpoints: Any, check_points: Any, refine: Any, sd_start: Any,
                   sd_end: Any, tolerances: dict[str, Any]) -> None:
    """``parametrize``'s counts (integers), end speeds (finite, >= 0) and ``tolerances``
    (``tol``: finite > 0, ``refine_above``: finite >= 0, ``max_refine``: an integer >= 0),
    or a toolbox error naming the argument."""
    integer(subpoints, "subpoints", 1)
    integer(check_points, "check_points", 2)
    if isinstance(refine, bool) or not isinstance(refine, (int, np.integer)) or refine < 0:
        raise InvalidInputError(f"refine: expected a number of grid points >= 0, got "
                                f"{refine!r}")
    for name, value in (("sd_start", sd_start), ("sd_end", sd_end)):
        positive(value, name, allow_zero=True)
    positive(tolerances["tol"], "tol")
    positive(tolerances["refine_above"], "refine_above", allow_zero=True)
    integer(tolerances["max_refine"], "max_refine", 0)


def _solve_refined(path: JointPath, g: np.ndarray, limits: list[PathLimit],
                   theta: np.ndarray, sd_ends: tuple[float, float], refine: int,
                   ) -> tuple[np.ndarray, np.ndarray, StageRows, PathSamples, int, int]:
    """TOPP-RA on g, and with ``refine`` > 0 once more on ``refined_grid``. Returns (grid,
    sd, rows, their samples, passes, points inserted)."""
    sd, rows, smp, passes = _toppra(path, g, limits, theta, *sd_ends)
    if refine <= 0:
        return g, sd, rows, smp, passes, 0
    g_new = refined_grid(g, sd, refine)
    if g_new.size == g.size:
        return g, sd, rows, smp, passes, 0
    sd, rows, smp, more = _toppra(path, g_new, limits, theta, *sd_ends)
    return g_new, sd, rows, smp, passes + more, g_new.size - g.size


def refined_grid(grid: np.ndarray, sd: np.ndarray, points: int) -> np.ndarray:
    """``grid`` (N+1,) with up to ``points`` midpoints inserted, one per interval, where the
    profile ṡ = sd (N+1,) switches between limits: the score of interval i is Δ_i times the
    jumps of the path acceleration s̈ at its two ends (constant s̈ per interval cannot follow
    a switch inside an interval, the main discretisation error away from the ends)."""
    d = np.diff(grid)
    with np.errstate(invalid="ignore"):
        u = np.diff(sd ** 2) / (2.0 * d)
    jump = np.abs(np.diff(u))
    score = d * (np.concatenate([[0.0], jump]) + np.concatenate([jump, [0.0]]))
    score = np.where(np.isfinite(score), score, 0.0)
    k = min(int(points), d.size)
    top = np.argsort(score)[::-1][:k]
    top = top[score[top] > 0]
    return np.sort(np.concatenate([grid, 0.5 * (grid[top] + grid[top + 1])]))


def _correct(path: JointPath, g: np.ndarray, sd: np.ndarray, rows: StageRows,
             limits: list[PathLimit], sd_ends: tuple[float, float], check_points: int,
             tol: float, max_refine: int, refine_above: float,
             rows_samples: tuple[PathSamples, np.ndarray] | None = None,
             ) -> tuple[np.ndarray, float, dict[str, float], int]:
    """Check on the fine grid; tighten the offending intervals and re-solve; last, a uniform
    slow-down. Returns (sd before the slow-down, k, the ratios after it, refinements).
    ``rows_samples``: (the rows' path samples on g, their sub-points θ), reused by the
    check where its samples coincide."""
    target = 1.0 + 0.5 * tol
    refines = 0
    while True:
        chk = check_samples(path, g, sd, limits, check_points, 1e-2, *(rows_samples or ()))
        k = uniform_scale(chk, limits, target)
        if k - 1.0 <= refine_above or refines >= max_refine:
            break
        delta = tightening(chk, rows, limits, tol, target)
        if not np.any(delta > 0):
            break
        rows = rows.tightened(delta)
        sd_new, _ = ReachabilityPasses(rows, g, limits).solve(*sd_ends)
        refines += 1
        if sd_new is None:
            break
        sd = sd_new
    if not np.isfinite(k):
        raise SolverError("parametrize: the limits cannot be met by slowing down (a static "
                          "load exceeds a torque limit between grid points)", status="failed",
                          hint="refine the grid or raise the torque limits")
    return sd, k, ratios(chk, limits, k), refines


def parametrize(
    path: JointPath,
    limits: Sequence[PathLimit] | None = None,
    *,
    chain: ChainDynamics | None = None,
    qd_max: Any = None,
    qdd_max: Any = None,
    tau_max: Any = None,
    ee_speed_max: float | None = None,
    friction: bool = True,
    grid: Any = 200,
    sd_start: float = 0.0,
    sd_end: float = 0.0,
    subpoints: int = 4,
    check_points: int = 8,
    tol: float = 1e-6,
    max_refine: int = 3,
    refine_above: float = 1e-3,
    refine: int = 0,
) -> TimingResult:
    """Time-optimal s(t) along ``path`` under the given limits, verified on a fine grid.

    Args:
        path: joint path q(s) (``ocp.timing.paths``), n joints.
        limits: limit objects (``ocp.timing.limits``: ``JointVelocityLimit``,
            ``JointAccelerationLimit``, ``JointTorqueLimit``, ``ToolSpeedLimit`` or any
            ``PathLimit``), in addition to the keyword limits below.
        chain: ``SerialChain`` for the keyword torque and end-effector speed limits (its
            inverse dynamics M q̈ + b + g (+ friction) along the path), or None.
        qd_max, qdd_max, tau_max: (n,) symmetric limits |q̇| <= qd_max (rad/s),
            |q̈| <= qdd_max (rad/s²), |τ| <= tau_max (N m); a scalar applies to every joint,
            inf (or None) means no limit.
        ee_speed_max: limit of the tool point's linear speed ||J_v q̇|| (m/s), needs ``chain``.
        friction: include the chain's friction torques in the keyword torque limits.
        grid: number of grid points (Chebyshev-Lobatto spacing, denser near the ends) or the
            (N+1,) grid itself (e.g. ``np.linspace(s0, s1, N + 1)`` for a uniform one).
        sd_start, sd_end: path speeds ṡ at the ends (0: rest to rest), 1/s.
        subpoints: constraints hold at subpoints + 1 evenly spaced points of every interval.
        check_points: the check grid has check_points + 1 samples per interval.
        tol: relative tolerance: after correction every ratio |value| / limit <= 1 + tol.
        max_refine: at most this many re-solves with locally tightened limits.
        refine_above: re-solve when the uniform slow-down needed exceeds 1 + refine_above
            (otherwise the slow-down alone is applied).
        refine: one grid refinement pass: solve, insert up to this many grid points where
            the profile switches between limits (``refined_grid``), solve again on the
            refined grid (about twice the cost). On the P3 path of
            ``benchmarks/PROBLEMS.md`` 100 Chebyshev points and refine=25 come within
            0.5 % of the continuous optimum (0.8 % without). 0: no refinement.

    Returns:
        ``TimingResult``; ``.trajectory()`` gives the ``Trajectory``.

    Raises:
        TimingInfeasibleError: no profile satisfies the limits (names the first infeasible
            grid point and the limit there).
    """
    t_start = time.perf_counter()
    lims = resolve_limits(path, limits, chain, qd_max=qd_max, qdd_max=qdd_max,
                          tau_max=tau_max, ee_speed_max=ee_speed_max, friction=friction)
    _check_options(subpoints, check_points, refine, sd_start, sd_end,
                   {"tol": tol, "refine_above": refine_above, "max_refine": max_refine})
    theta = np.linspace(0.0, 1.0, subpoints + 1)
    g, sd, rows, smp, passes, inserted = _solve_refined(path, make_grid(path, grid), lims,
                                                        theta, (sd_start, sd_end), refine)
    toppra_dur = _duration(g, sd)
    sd, k, worst, refines = _correct(path, g, sd, rows, lims, (sd_start, sd_end),
                                     check_points, tol, max_refine, refine_above, (smp, theta))
    sd = sd / k
    x = sd ** 2
    d = np.diff(g)
    with np.errstate(divide="ignore"):
        dt = 2 * d / (sd[1:] + sd[:-1])
    if not np.all(np.isfinite(dt)):
        raise SolverError("parametrize: zero path speed inside the path (a stop between grid "
                          "points); the profile has no finite duration", status="failed",
                          hint="refine the grid")
    t = np.concatenate([[0.0], np.cumsum(dt)])
    if chain is None:
        chain = next((lim.chain for lim in lims if lim.chain is not None), None)
    return TimingResult(path=path, grid=g, sd=sd, sdd=(x[1:] - x[:-1]) / (2 * d), t=t,
                        duration=float(t[-1]), ratios=worst, time_scale=float(k),
                        toppra_duration=toppra_dur, chain=chain,
                        friction=any(lim.uses_speed_estimate for lim in lims),
                        limits=tuple(lims),
                        stats={"passes": passes, "refinements": refines,
                               "compute_s": time.perf_counter() - t_start,
                               "grid_points": int(g.size), "refine_inserted": inserted,
                               "subpoints": subpoints,
                               "check_points": check_points})


def time_optimal(path: JointPath, limits: Sequence[PathLimit] | None = None, *,
                 samples_per_interval: int = 2, label: str = "", **kwargs: Any) -> Any:
    """``parametrize(path, limits, **kwargs).trajectory(samples_per_interval)``: the
    time-optimal ``Trajectory`` (states q, q̇; controls τ; extras q̈, s, ṡ, s̈)."""
    return parametrize(path, limits, **kwargs).trajectory(samples_per_interval, label)
