"""Jerk-limited time-optimal parametrisation of a joint path (third-order TOPP).

Method: the second-order optimum (``ocp.timing.parametrize``, TOPP-RA without the jerk limit)
on the same grid gives the lower bound on the duration and the warm start of the time-optimal
OCP in (s, ṡ, s̈; s⃛) (``ocp.timing.jerk.problem``, IPOPT), which imposes every limit (velocity,
acceleration, torque, tool speed, jerk) at the grid points. The result is then checked exactly
on a fine grid of every interval (``ocp.timing.jerk.check``), and a uniform slow-down t -> k t
removes what little still exceeds a limit between grid points, so that no limit is exceeded
by more than ``tol`` (relative) on the check grid.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ocp.timing.jerk.check import jerk_ratios, jerk_samples, jerk_scale
from ocp.timing.jerk.problem import solve_jerk_ocp, warm_start
from ocp.timing.jerk.result import JerkTimingResult
from ocp.timing.limits import PathLimit
from ocp.timing.limits.jerk import JerkLimit
from ocp.timing.parametrize import make_grid, parametrize, resolve_limits
from ocp.timing.paths import JointPath
from ocp.timing.robot import ChainDynamics
from solvers.errors import InvalidInputError, SolverError

__all__ = ["parametrize_jerk"]


def _jerk_limit(jerk: JerkLimit | None, qddd_max: Any, n: int) -> JerkLimit:
    if (jerk is None) == (qddd_max is None):
        raise InvalidInputError("parametrize_jerk: give exactly one of jerk= (a JerkLimit) "
                                "and qddd_max= (rad/s³)")
    lim = jerk if jerk is not None else JerkLimit(qddd_max, n)
    if not isinstance(lim, JerkLimit):
        raise InvalidInputError(f"jerk: expected a JerkLimit, got {type(lim)!r}")
    lim.check(n)
    if lim.joints.size == 0:
        raise InvalidInputError("parametrize_jerk: the jerk limit has no finite component")
    return lim


def parametrize_jerk(
    path: JointPath,
    limits: Sequence[PathLimit] | None = None,
    *,
    jerk: JerkLimit | None = None,
    qddd_max: Any = None,
    chain: ChainDynamics | None = None,
    qd_max: Any = None,
    qdd_max: Any = None,
    tau_max: Any = None,
    ee_speed_max: float | None = None,
    friction: bool = True,
    grid: Any = 300,
    check_points: int = 8,
    tol: float = 1e-6,
    ocp_tol: float = 1e-9,
    max_iter: int = 500,
) -> JerkTimingResult:
    """Time-optimal, jerk-limited s(t) along ``path`` (rest to rest), verified on a fine grid.

    Args:
        path: joint path q(s), n joints (``ocp.timing.paths`` or ``LinePath``).
        limits, chain, qd_max, qdd_max, tau_max, ee_speed_max, friction: the second-order
            limits, as for ``ocp.timing.parametrize`` (at least one is needed).
        jerk: a ``JerkLimit``, or ``qddd_max``: (n,) joint jerk limits |q⃛| <= qddd_max
            (rad/s³; scalar: every joint).
        grid: number of grid points (Chebyshev-Lobatto spacing) or the (N+1,) grid.
        check_points: the check grid has check_points + 1 samples per interval (and the
            speed peak of each).
        tol: after the correction every ratio |value| / limit <= 1 + tol on the check grid.
        ocp_tol: IPOPT's tolerance; max_iter: its iteration limit.

    Returns:
        ``JerkTimingResult`` (``.duration``, ``.excess_over_second_order``, ``.trajectory()``).

    Raises:
        TimingInfeasibleError: no second-order profile exists; SolverError: IPOPT fails.
    """
    t_start = time.perf_counter()
    lims = resolve_limits(path, limits, chain, qd_max=qd_max, qdd_max=qdd_max,
                          tau_max=tau_max, ee_speed_max=ee_speed_max, friction=friction)
    jlim = _jerk_limit(jerk, qddd_max, path.n)
    if check_points < 2 or not tol > 0:
        raise InvalidInputError(f"check_points >= 2 and tol > 0 expected, got {check_points}, "
                                f"{tol}")
    g = make_grid(path, grid)
    if np.any(np.max(np.abs(path.dq(g[[0, -1]])), axis=1) <= 1e-12):
        raise InvalidInputError(
            "parametrize_jerk: q'(s) = 0 at an end of the path (e.g. a clamped spline), where "
            "the path coordinate is singular for a jerk limit (s̈ unbounded at rest); use a "
            "path with q' != 0 at the ends (SplinePath(..., bc='not-a-knot') or 'natural')")
    second = parametrize(path, lims, grid=g)
    t_second = time.perf_counter() - t_start
    use_fr = any(lim.uses_speed_estimate for lim in lims)
    prof, info = solve_jerk_ocp(path, g, lims, jlim, warm_start(g, second.sd, second.t),
                                second.sd ** 2 if use_fr else None, ocp_tol, max_iter)
    chk = jerk_samples(path, prof, check_points)
    k = jerk_scale(chk, lims, jlim, 1.0 + 0.5 * tol)
    if not np.isfinite(k):
        raise SolverError("parametrize_jerk: the limits cannot be met by slowing down",
                          status="failed", hint="refine the grid or raise the torque limits")
    ocp_duration = prof.duration
    prof = prof.scaled(k)
    worst = jerk_ratios(chk, lims, jlim, k)
    t = np.concatenate([[0.0], np.cumsum(prof.h)])
    chain_used = chain or next((lim.chain for lim in lims if lim.chain is not None), None)
    return JerkTimingResult(
        path=path, grid=g, sd=prof.sd, sdd=prof.sdd, sddd=prof.sddd, t=t,
        duration=float(t[-1]), ratios=worst, time_scale=float(k),
        second_order_duration=second.duration, ocp_duration=ocp_duration,
        limits=tuple(lims), jerk=jlim, chain=chain_used, friction=use_fr,
        stats={"ocp_iterations": info["iterations"], "ocp_solve_s": info["solve_time"],
               "ocp_status": info["status"], "second_order_s": t_second,
               "compute_s": time.perf_counter() - t_start, "grid_points": int(g.size),
               "check_points": check_points})
