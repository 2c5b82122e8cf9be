"""The outcome of a time parametrisation: ``TimingResult``, and ``TimingInfeasibleError``."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ocp.timing.limits import PathLimit
from ocp.timing.paths import JointPath
from ocp.timing.robot import ChainDynamics
from ocp.timing.rows import build_rows, max_feasible_x
from ocp.timing.samples import PathSamples, chain_functions, friction_torques, map_eval
from solvers.checks import float_array, integer
from solvers.errors import InfeasibleError, InvalidInputError, NonFiniteError

__all__ = ["TimingInfeasibleError", "TimingResult"]


class TimingInfeasibleError(InfeasibleError):
    """No time parametrisation satisfies the limits.

    Attributes:
        index: first infeasible grid point.
        s: its path coordinate.
        kind: the name of the limit that cannot be met there ("torque", ...), or "".
        joint: the joint of that limit (None for the end-effector speed or unknown).
        limit: the limit value, or nan.
    """

    def __init__(self, message: str, *, index: int, s: float, kind: str = "",
                 joint: int | None = None, limit: float = float("nan"), hint: str = "") -> None:
        self.index = index
        self.s = s
        self.kind = kind
        self.joint = joint
        self.limit = limit
        super().__init__(message, status="infeasible", hint=hint)


@dataclass(frozen=True)
class TimingResult:
    """A time parametrisation s(t) of a joint path, piecewise constant s̈ on the grid.

    Attributes:
        path: the geometric path.
        grid: (N+1,) path coordinates of the grid.
        sd: (N+1,) path speed ṡ at the grid points, 1/s.
        sdd: (N,) path acceleration s̈ on each interval, 1/s².
        t: (N+1,) times of the grid points, s (t[0] = 0).
        duration: traversal time, s.
        ratios: worst |value| / limit per limit name on the check grid (<= 1 + tol).
        time_scale: the uniform slow-down k >= 1 applied last (1.0 if none was needed).
        toppra_duration: duration of the first TOPP-RA solution, before any correction, s.
        chain: the chain whose dynamics gave the torques, or None.
        friction: whether friction torques were included.
        limits: the limit objects (``ocp.timing.limits``) the profile satisfies.
        stats: passes, refinements, timings (``compute_s``), grid size (``grid_points``) and
            the points the grid refinement inserted (``refine_inserted``, 0 without ``refine``).
    """

    path: JointPath
    grid: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray
    t: np.ndarray
    duration: float
    ratios: dict[str, float]
    time_scale: float
    toppra_duration: float
    chain: ChainDynamics | None = None
    friction: bool = False
    limits: tuple[PathLimit, ...] = ()
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def worst_ratio(self) -> float:
        """Largest |value| / limit over all limits on the check grid."""
        return max(self.ratios.values())

    def sample(self, t: Any, side: str = "right") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(s, ṡ, s̈) at times t (M,) in s, clipped to [0, duration]. s̈ jumps at the grid
        times: ``side="right"`` gives the values of the interval starting there, "left" of
        the one ending there."""
        tt = float_array(t, "t (s)", "a time or an (M,) array of times").reshape(-1)
        if not np.all(np.isfinite(tt)):
            raise NonFiniteError("t (s): expected finite times")
        tt = np.clip(tt, 0.0, self.duration)
        if side not in ("right", "left"):
            raise InvalidInputError(f"side: expected 'right' or 'left', got {side!r}")
        i = np.clip(np.searchsorted(self.t, tt, side=side) - 1,  # type: ignore[call-overload]
                    0, self.grid.size - 2)
        tau = tt - self.t[i]
        u = self.sdd[i]
        s = self.grid[i] + self.sd[i] * tau + 0.5 * u * tau ** 2
        sd = np.maximum(self.sd[i] + u * tau, 0.0)
        return np.minimum(s, self.grid[-1]), sd, u

    def joints(self, t: Any, side: str = "right") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈), each (M, n), at times t (M,), exactly on the piecewise profile (q̈ at a
        grid time: see ``sample``)."""
        s, sd, sdd = self.sample(t, side)
        dq = self.path.dq(s)
        q = self.path.q(s)
        return q, dq * sd[:, None], dq * sdd[:, None] + self.path.ddq(s) * (sd ** 2)[:, None]

    def torques(self, t: Any, side: str = "right") -> np.ndarray:
        """Joint torques (M, n) by inverse dynamics (friction as configured) at times t."""
        if self.chain is None:
            raise InvalidInputError("torques: this parametrisation has no chain")
        q, qd, qdd = self.joints(t, side)
        dyn, _ = chain_functions(self.chain)
        _, b, g, _ = map_eval(dyn, [q, qd, qdd])
        # with (dq, ddq) = (q̇, q̈): b = M q̈ + C(q, q̇) q̇
        tau = b + g
        if self.friction:
            fr = friction_torques(self.chain, qd)
            if fr is not None:
                tau = tau + fr
        return tau

    def normalized(self, t: Any) -> dict[str, np.ndarray]:
        """Every limit's value / limit (M, r) at times t (M,), by limit name."""
        s, sd, sdd = self.sample(t)
        smp = PathSamples(self.path, s)
        return {lim.name: lim.normalized(smp, sd ** 2, sdd) for lim in self.limits}

    def check(self, n_points: int = 5000) -> dict[str, float]:
        """Worst |value| / limit per limit at ``n_points`` uniform times (independent of the
        internal check grid)."""
        t = np.linspace(0.0, self.duration, integer(n_points, "n_points", 2))
        return {name: float(np.max(np.abs(v))) for name, v in self.normalized(t).items()}

    def velocity_limit_curve(self, s: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """(s, ṡ_max): the maximum velocity curve, the largest ṡ at which some s̈ meets every
        limit at s (speed limits directly, acceleration/torque through s̈). Defaults to the
        grid. Returns arrays (M,)."""
        ss = self.grid if s is None else float_array(s, "s", "path coordinates").reshape(-1)
        x_hat = np.interp(ss, self.grid, self.sd ** 2) if self.friction else None
        rows, _ = build_rows(self.path, ss, self.limits, np.zeros(1), x_hat)
        return ss, np.sqrt(max_feasible_x(rows))

    def trajectory(self, samples_per_interval: int = 2, label: str = "") -> Any:
        """The timed trajectory as an ``ocp.trajectory.Trajectory``: states (q, q̇), controls
        τ on the nodes (q̈ when there is no chain), extras q̈, s, ṡ, s̈ (and τ)."""
        from ocp.timing.export import to_trajectory

        return to_trajectory(self, samples_per_interval, label)
