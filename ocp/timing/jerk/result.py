"""``JerkTimingResult``: a jerk-limited time parametrisation (piecewise-constant path jerk),
with the public API of ``TimingResult`` (sample, joints, torques, check, trajectory)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ocp.timing.jerk.check import check_samples, jerk_ratios, profile_at
from ocp.timing.jerk.derivatives import third_derivative
from ocp.timing.jerk.problem import JerkProfile
from ocp.timing.limits import PathLimit
from ocp.timing.limits.jerk import ThirdOrderLimit
from ocp.timing.paths import JointPath
from ocp.timing.robot import ChainDynamics
from ocp.timing.samples import chain_functions, friction_torques, map_eval
from solvers.checks import float_array, integer
from solvers.errors import InvalidInputError, NonFiniteError

__all__ = ["JerkTimingResult"]


@dataclass(frozen=True)
class JerkTimingResult:
    """A jerk-limited s(t) along a joint path: s⃛ constant on each grid interval.

    Attributes:
        path: the geometric path.
        grid: (N+1,) path coordinates of the grid.
        sd, sdd: (N+1,) path speed ṡ (1/s) and acceleration s̈ (1/s²) at the grid points.
        sddd: (N,) path jerk s⃛ on each interval, 1/s³.
        t: (N+1,) times of the grid points, s (t[0] = 0).
        duration: traversal time, s.
        ratios: worst |value| / limit per limit name ("jerk" included) on the check grid.
        time_scale: the uniform slow-down k >= 1 applied after the OCP (1.0 if none).
        second_order_duration: the second-order (TOPP-RA, ``parametrize``) optimum without
            the jerk limit, s.
        ocp_duration: the OCP's duration before the slow-down, s.
        limits: the second-order limit objects; jerk_limits: the third-order ones
            (``JerkLimit``, ``ToolJerkLimit``).
        chain, friction: the chain of the torque limits (or None), friction included.
        stats: the method, its iterations, the time split (``second_order_s``,
            ``third_order_s``, ``check_s``, ``compute_s``; "slp": ``lp_s``, ``exact_s``),
            grid size; "slp" also ``lp_log``: per LP (knots, i.e. the LP's pairs of unknowns
            (x, a), working-set rows, simplex pivots, seconds in HiGHS).
    """

    path: JointPath
    grid: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray
    sddd: np.ndarray
    t: np.ndarray
    duration: float
    ratios: dict[str, float]
    time_scale: float
    second_order_duration: float
    ocp_duration: float
    limits: tuple[PathLimit, ...]
    jerk_limits: tuple[ThirdOrderLimit, ...]
    chain: ChainDynamics | None = None
    friction: bool = False
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def worst_ratio(self) -> float:
        """Largest |value| / limit over all limits on the check grid."""
        return max(self.ratios.values())

    @property
    def excess_over_second_order(self) -> float:
        """duration / second_order_duration - 1: the price of the jerk limit (>= 0)."""
        return self.duration / self.second_order_duration - 1.0

    def profile(self) -> JerkProfile:
        """The (ṡ, s̈, s⃛, h) profile on the grid."""
        return JerkProfile(self.grid, self.sd, self.sdd, self.sddd, np.diff(self.t))

    def sample(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(s, ṡ, s̈, s⃛), each (M,), at times t (M,) in s, clipped to [0, duration] (s⃛ of the
        interval that starts at a grid time)."""
        tt = float_array(t, "t (s)", "a time or an (M,) array of times").reshape(-1)
        if not np.all(np.isfinite(tt)):
            raise NonFiniteError("t (s): expected finite times, bad at indices "
                                 f"{np.flatnonzero(~np.isfinite(tt))[:10].tolist()}")
        tt = np.clip(tt, 0.0, self.duration)
        i = np.clip(np.searchsorted(self.t, tt, side="right") - 1, 0, self.grid.size - 2)
        return profile_at(self.profile(), i, tt - self.t[i])

    def joints(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈, q⃛), each (M, n) in rad, rad/s, rad/s², rad/s³, at times t (M,)."""
        s, sd, sdd, sddd = self.sample(t)
        dq, ddq = self.path.dq(s), self.path.ddq(s)
        d3 = third_derivative(self.path, s)
        return (self.path.q(s), dq * sd[:, None], dq * sdd[:, None] + ddq * (sd ** 2)[:, None],
                dq * sddd[:, None] + 3 * ddq * (sd * sdd)[:, None] + d3 * (sd ** 3)[:, None])

    def torques(self, t: Any) -> np.ndarray:
        """Joint torques (M, n), N m, by inverse dynamics (friction as configured)."""
        if self.chain is None:
            raise InvalidInputError("torques: this parametrisation has no chain")
        q, qd, qdd, _ = self.joints(t)
        dyn, _ = chain_functions(self.chain)
        _, b, g, _ = map_eval(dyn, [q, qd, qdd])
        tau = b + g
        fr = friction_torques(self.chain, qd) if self.friction else None
        return tau if fr is None else tau + fr

    def check(self, points: int = 64) -> dict[str, float]:
        """Worst |value| / limit per limit at ``points`` + 1 uniform times of every interval,
        its speed peak and its parabolic peak estimate (denser than the correction's grid)."""
        chk = check_samples(self.path, self.profile(), integer(points, "points", 2), self.limits,
                            self.jerk_limits)
        return jerk_ratios(chk, self.limits, self.jerk_limits)

    def trajectory(self, samples_per_interval: int = 2, label: str = "") -> Any:
        """The timed trajectory as an ``ocp.trajectory.Trajectory``: states (q, q̇), controls
        q̈ (τ with a chain), extras q̈, q⃛, s, ṡ, s̈, s⃛ (and τ)."""
        from ocp.timing.jerk.export import jerk_trajectory

        return jerk_trajectory(self, samples_per_interval, label)
