"""Jerk-limited time-optimal parametrisation of a joint path (third-order TOPP).

Method: the second-order optimum (``ocp.timing.parametrize``, TOPP-RA without the jerk limit)
on the same grid gives the lower bound on the duration and the start. Then

* ``method="slp"`` (default): sequential linear programming in x = ṡ² with the leading ṡ of
  every jerk term frozen (``ocp.timing.jerk.frozen``, a few sparse HiGHS LPs), and the exact
  piecewise-constant-jerk profile nearest to it (``ocp.timing.jerk.exact``);
* ``method="nlp"``: the time-optimal OCP in (s, ṡ, s̈; s⃛) by IPOPT
  (``ocp.timing.jerk.problem``), warm-started from the second-order profile.

Both impose every limit (velocity, acceleration, torque, tool speed, and the third-order
ones: joint jerk ``JerkLimit``, tool jerk ``ToolJerkLimit``) at the grid points. The result is
then checked exactly on a fine grid of every interval (``ocp.timing.jerk.check``), and a
uniform slow-down t -> k t removes what still exceeds a limit between grid points, so that no
limit is exceeded by more than ``tol`` (relative) on the check grid.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ocp.timing.jerk.check import check_samples, jerk_ratios, jerk_scale
from ocp.timing.jerk.exact import exact_profile
from ocp.timing.jerk.frozen import end_terms, frozen_speed_lp
from ocp.timing.jerk.problem import JerkProfile, solve_jerk_ocp, warm_start
from ocp.timing.jerk.result import JerkTimingResult
from ocp.timing.limits import PathLimit
from ocp.timing.limits.jerk import JerkLimit, ThirdOrderLimit
from ocp.timing.parametrize import make_grid, parametrize, resolve_limits
from ocp.timing.paths import JointPath
from ocp.timing.robot import ChainDynamics
from solvers.checks import integer, positive
from solvers.errors import InvalidInputError, SolverError

__all__ = ["parametrize_jerk"]


def _split_limits(limits: Sequence[Any] | None) -> tuple[list[Any] | None, list[Any]]:
    """(second-order limits or None, third-order limits) of a ``limits=`` list."""
    if limits is None:
        return None, []
    third = [lim for lim in limits if isinstance(lim, ThirdOrderLimit)]
    return [lim for lim in limits if not isinstance(lim, ThirdOrderLimit)], third


def _jerk_limits(jerk: Any, qddd_max: Any, n: int, listed: list[Any],
                 ) -> tuple[ThirdOrderLimit, ...]:
    """The third-order limits from ``jerk=`` (one or a sequence), ``qddd_max=`` and the ones
    given in ``limits=``."""
    if jerk is not None and qddd_max is not None:
        raise InvalidInputError("parametrize_jerk: give jerk= (a JerkLimit or ToolJerkLimit) "
                                "or qddd_max= (rad/s³), not both")
    given = [] if jerk is None else list(jerk) if isinstance(jerk, (list, tuple)) else [jerk]
    out = [*given, *listed] + ([] if qddd_max is None else [JerkLimit(qddd_max, n)])
    if not out:
        raise InvalidInputError("parametrize_jerk: give a jerk limit (jerk=, qddd_max= or a "
                                "ThirdOrderLimit in limits=)")
    for lim in out:
        if not isinstance(lim, ThirdOrderLimit):
            raise InvalidInputError(f"jerk: expected a JerkLimit or ToolJerkLimit, got "
                                    f"{type(lim)!r}")
        lim.check(n)
        if lim.bound.size == 0:
            raise InvalidInputError(f"parametrize_jerk: the {lim.name} limit has no finite "
                                    "component")
    if len({lim.name for lim in out}) != len(out):
        raise InvalidInputError("parametrize_jerk: two third-order limits of the same kind; "
                                "merge them into one")
    return tuple(out)


def _refuse_interior_stop(second: Any) -> None:
    """The second-order optimum caps ṡ; where it comes to rest inside the path no jerk-limited
    profile exists on this grid (s̈ unbounded at rest, as at a path end with q' = 0)."""
    stops = np.flatnonzero(second.sd[1:-1] <= 1e-9 * max(float(np.max(second.sd)), 1e-300)) + 1
    if stops.size:
        raise InvalidInputError(
            f"parametrize_jerk: the second-order time-optimal profile comes to rest inside the "
            f"path (ṡ = 0 at s = {second.grid[stops[:5]].round(6).tolist()}), where the path "
            "coordinate is singular for a jerk limit; give a finer grid (the velocity limit's "
            "peaks between coarse grid points stop it), acceleration limits, or split the path "
            "there if it must stop (q'(s) = 0)")


def _solve(method: str, path: JointPath, g: np.ndarray, lims: list[PathLimit],
           jerk: tuple[ThirdOrderLimit, ...], second: Any, use_fr: bool, ocp_tol: float,
           max_iter: int) -> tuple[JerkProfile, dict[str, Any]]:
    """The third-order profile on grid g by ``method``, and its statistics."""
    x_est = second.sd ** 2 if use_fr else None
    if method == "nlp":
        prof, info = solve_jerk_ocp(path, g, lims, jerk, end_terms(path, g, jerk),
                                    warm_start(g, second.sd, second.t), x_est, ocp_tol,
                                    max_iter)
        return prof, {"ocp_iterations": info["iterations"], "ocp_solve_s": info["solve_time"],
                      "ocp_status": info["status"]}
    t0 = time.perf_counter()
    sol = frozen_speed_lp(path, g, lims, jerk, second.sd ** 2, x_est)
    t1 = time.perf_counter()
    prof, steps = exact_profile(g, sol.x, sol.a, sol.jerk_active)
    return prof, {"lp_iterations": sol.iterations, "lps": sol.lps, "lp_pivots": sol.pivots,
                  "lp_s": t1 - t0, "lp_log": sol.lp_log,
                  "exact_steps": steps, "exact_s": time.perf_counter() - t1}


def parametrize_jerk(
    path: JointPath,
    limits: Sequence[Any] | None = None,
    *,
    jerk: Any = None,
    qddd_max: Any = None,
    chain: ChainDynamics | None = None,
    qd_max: Any = None,
    qdd_max: Any = None,
    tau_max: Any = None,
    ee_speed_max: float | None = None,
    friction: bool = True,
    grid: Any = 300,
    method: str = "slp",
    check_points: int = 8,
    tol: float = 1e-6,
    ocp_tol: float = 1e-9,
    max_iter: int = 500,
) -> JerkTimingResult:
    """Time-optimal, jerk-limited s(t) along ``path`` (rest to rest), verified on a fine grid.

    Args:
        path: joint path q(s), n joints (``ocp.timing.paths`` or ``LinePath``).
        limits, chain, qd_max, qdd_max, tau_max, ee_speed_max, friction: the second-order
            limits, as for ``ocp.timing.parametrize`` (at least one is needed); ``limits``
            may also hold third-order limits.
        jerk: a ``JerkLimit`` or ``ToolJerkLimit`` (or a sequence of them), or ``qddd_max``:
            (n,) joint jerk limits |q⃛| <= qddd_max (rad/s³; scalar: every joint).
        grid: number of grid points (Chebyshev-Lobatto spacing) or the (N+1,) grid.
        method: "slp" (sequential LPs in ṡ², fast; default) or "nlp" (IPOPT on the OCP in
            time, the previous method): see the module doc.
        check_points: the check grid has check_points + 1 samples per interval, the speed
            peak of each and the parabolic estimate of its worst peak between samples.
        tol: after the correction every ratio |value| / limit <= 1 + tol on the check grid.
        ocp_tol: IPOPT's tolerance; max_iter: its iteration limit (method "nlp").

    Returns:
        ``JerkTimingResult`` (``.duration``, ``.excess_over_second_order``, ``.trajectory()``;
        ``.stats`` with the time split: second_order_s, third_order_s, check_s, compute_s).

    Raises:
        TimingInfeasibleError: no second-order profile exists; SolverError: the solver fails.
    """
    t_start = time.perf_counter()
    second_order, listed = _split_limits(limits)
    lims = resolve_limits(path, second_order, chain, qd_max=qd_max, qdd_max=qdd_max,
                          tau_max=tau_max, ee_speed_max=ee_speed_max, friction=friction)
    jlims = _jerk_limits(jerk, qddd_max, path.n, listed)
    if method not in ("slp", "nlp"):
        raise InvalidInputError(f"method: expected 'slp' or 'nlp', got {method!r}")
    check_points = integer(check_points, "check_points", 2)
    tol = positive(tol, "tol")
    if method == "nlp":
        ocp_tol = positive(ocp_tol, "ocp_tol")
        max_iter = integer(max_iter, "max_iter", 1)
    g = make_grid(path, grid)
    if np.any(np.max(np.abs(path.dq(g[[0, -1]])), axis=1) <= 1e-12):
        raise InvalidInputError(
            "parametrize_jerk: q'(s) = 0 at an end of the path (e.g. a clamped spline), where "
            "the path coordinate is singular for a jerk limit (s̈ unbounded at rest); use a "
            "path with q' != 0 at the ends (SplinePath(..., bc='not-a-knot') or 'natural')")
    second = parametrize(path, lims, grid=g)
    _refuse_interior_stop(second)
    t_second = time.perf_counter()
    use_fr = any(lim.uses_speed_estimate for lim in lims)
    prof, info = _solve(method, path, g, lims, jlims, second, use_fr, ocp_tol, max_iter)
    t_third = time.perf_counter()
    chk = check_samples(path, prof, check_points, lims, jlims)
    k = jerk_scale(chk, lims, jlims, 1.0 + 0.5 * tol)
    if not np.isfinite(k):
        raise SolverError("parametrize_jerk: the limits cannot be met by slowing down",
                          status="failed", hint="refine the grid or raise the torque limits")
    ocp_duration = prof.duration
    prof = prof.scaled(k)
    worst = jerk_ratios(chk, lims, jlims, k)
    t = np.concatenate([[0.0], np.cumsum(prof.h)])
    chain_used = chain or next((lim.chain for lim in lims if lim.chain is not None), None)
    t_end = time.perf_counter()
    return JerkTimingResult(
        path=path, grid=g, sd=prof.sd, sdd=prof.sdd, sddd=prof.sddd, t=t,
        duration=float(t[-1]), ratios=worst, time_scale=float(k),
        second_order_duration=second.duration, ocp_duration=ocp_duration,
        limits=tuple(lims), jerk_limits=jlims, chain=chain_used, friction=use_fr,
        stats={"method": method, **info, "second_order_s": t_second - t_start,
               "third_order_s": t_third - t_second, "check_s": t_end - t_third,
               "compute_s": t_end - t_start, "grid_points": int(g.size),
               "check_points": check_points})
