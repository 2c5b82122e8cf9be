"""Online jerk-limited state-to-state motions by Ruckig, in the toolbox's types.

Ruckig (``pip install ruckig``, an optional dependency: the ``online`` extra) computes the
time-optimal motion from a joint state (q, q̇, q̈) to a target state under per-joint limits of
velocity, acceleration and jerk in microseconds: references for MPC, hand-guiding and
reactive re-planning. ``online_motion`` wraps it as an ``OnlineMotion``: ``sample`` /
``trajectory()`` (an ``ocp.trajectory.Trajectory`` with states q, q̇, controls q̈, extra q⃛),
and, for a phase-synchronised rest-to-rest motion (every joint on the straight line between
the two positions), ``path()``: the ``LinePath`` for the TOPP machinery
(``parametrize``, ``parametrize_jerk``). ``through_waypoints`` follows waypoints segment by
segment, at rest at each (the free Ruckig has no intermediate waypoints).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ocp.timing.jerk.derivatives import LinePath
from ocp.timing.jerk.export import joint_trajectory
from solvers.checks import float_array, integer, numeric_vector, vector
from solvers.errors import DimensionError, InvalidInputError, NonFiniteError, SolverError

__all__ = ["OnlineMotion", "online_motion", "ruckig_available", "through_waypoints"]

_SYNC = ("phase", "time", "none")
MAX_SAMPLES = 1_000_000
"""The most samples ``OnlineMotion.trajectory`` takes (two Ruckig evaluations each, 32 bytes
per joint and sample in four arrays: 10⁶ samples of 7 joints are 0.2 GB)."""


def ruckig_available() -> bool:
    """Whether the optional ``ruckig`` package can be imported."""
    try:
        import ruckig  # noqa: F401
    except ImportError:
        return False
    return True


def _ruckig() -> Any:
    try:
        import ruckig
    except ImportError as exc:
        raise SolverError("online generation needs the optional ruckig package",
                          status="missing_dependency",
                          hint="pip install ruckig (or the toolbox's extra: pip install "
                               "'ocp-toolbox[online]')") from exc
    return ruckig


@dataclass
class OnlineMotion:
    """A Ruckig motion of n joints (rad). ``duration`` in s, ``synchronization`` as asked,
    ``compute_s`` Ruckig's computation time (s); ``start``, ``target``: (3, n) (q, q̇, q̈)."""

    duration: float
    synchronization: str
    start: np.ndarray
    target: np.ndarray
    compute_s: float
    _trajectory: Any

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.start.shape[1])

    def sample(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈, q⃛), each (M, n), at times t (M,) clipped to [0, duration]; q⃛ is the
        forward difference of Ruckig's piecewise-linear q̈ (exact between its switches).
        A non-finite or 2-D t is refused (Ruckig crashes the process on a NaN time)."""
        tt = float_array(t, "t (s)", "a time or an (M,) array of times")
        if tt.ndim > 1:
            raise DimensionError(f"t (s): expected a scalar or shape (M,), got {tt.shape}")
        if not np.all(np.isfinite(tt)):
            raise NonFiniteError("t (s): expected finite times, bad at indices "
                                 f"{np.flatnonzero(~np.isfinite(tt.reshape(-1)))[:10].tolist()}")
        tt = np.clip(tt.reshape(-1), 0.0, self.duration)
        eps = 1e-7 * max(self.duration, 1e-3)
        out = np.empty((4, tt.size, self.n))
        for i, ti in enumerate(tt):
            out[:3, i] = np.asarray(self._trajectory.at_time(float(ti)))
            step = eps if ti + eps <= self.duration else -eps
            a2 = np.asarray(self._trajectory.at_time(float(ti + step))[2])
            out[3, i] = (a2 - out[2, i]) / step
        return out[0], out[1], out[2], out[3]

    def trajectory(self, n_samples: int = 401, label: str = "") -> Any:
        """The motion as an ``ocp.trajectory.Trajectory`` at ``n_samples`` uniform times."""
        n_samples = integer(n_samples, "n_samples", 2)
        if n_samples > MAX_SAMPLES:
            raise InvalidInputError(f"n_samples: expected at most {MAX_SAMPLES}, got {n_samples}")
        t = np.linspace(0.0, self.duration, n_samples)
        q, qd, qdd, qddd = self.sample(t)
        return joint_trajectory(t, q, qd, qdd, qddd, label or "Ruckig", {
            "duration": self.duration, "compute_s": self.compute_s,
            "synchronization": self.synchronization})

    def path(self) -> LinePath:
        """The straight joint path of a phase-synchronised rest-to-rest motion."""
        if self.synchronization != "phase" or np.any(self.start[1:] != 0) or np.any(
                self.target[1:] != 0):
            raise InvalidInputError("path: only a phase-synchronised rest-to-rest motion is a "
                                    "straight joint path")
        return LinePath(self.start[0], self.target[0])


def _state(value: Any, n: int, name: str) -> np.ndarray:
    return np.zeros(n) if value is None else numeric_vector(value, n, name)


def _limit(value: Any, n: int, name: str) -> np.ndarray:
    arr = vector(value, n, name, None, allow_inf=False, broadcast=True)
    if np.any(arr <= 0):
        raise InvalidInputError(f"{name}: expected positive finite limits, got {arr}")
    return arr


def online_motion(q0: Any, q1: Any, *, qd_max: Any, qdd_max: Any, qddd_max: Any,
                  qd0: Any = None, qdd0: Any = None, qd1: Any = None, qdd1: Any = None,
                  synchronization: str = "phase") -> OnlineMotion:
    """The time-optimal jerk-limited motion from (q0, qd0, qdd0) to (q1, qd1, qdd1) by Ruckig.

    Args:
        q0, q1: (n,) start and target positions, rad. qd0, qdd0, qd1, qdd1: (n,) velocities
            (rad/s) and accelerations (rad/s²), default 0.
        qd_max, qdd_max, qddd_max: (n,) or scalar symmetric limits, rad/s, rad/s², rad/s³.
        synchronization: "phase" (every joint on the straight line when possible: Ruckig's
            ``Synchronization.Phase``), "time" (all joints end together) or "none".

    Raises:
        SolverError: ruckig is not installed (status ``missing_dependency``) or fails.
    """
    if synchronization not in _SYNC:
        raise InvalidInputError(f"synchronization: expected one of {_SYNC}, got "
                                f"{synchronization!r}")
    start_q = numeric_vector(q0, int(np.size(q0)), "q0")
    n = start_q.size
    start = np.stack([start_q, _state(qd0, n, "qd0"), _state(qdd0, n, "qdd0")])
    target = np.stack([numeric_vector(q1, n, "q1"), _state(qd1, n, "qd1"),
                       _state(qdd1, n, "qdd1")])
    rk = _ruckig()
    inp = rk.InputParameter(n)
    inp.current_position, inp.current_velocity, inp.current_acceleration = start.tolist()
    inp.target_position, inp.target_velocity, inp.target_acceleration = target.tolist()
    inp.max_velocity = _limit(qd_max, n, "qd_max").tolist()
    inp.max_acceleration = _limit(qdd_max, n, "qdd_max").tolist()
    inp.max_jerk = _limit(qddd_max, n, "qddd_max").tolist()
    inp.synchronization = {"phase": rk.Synchronization.Phase, "time": rk.Synchronization.Time,
                           "none": rk.Synchronization.No}[synchronization]
    traj, otg = rk.Trajectory(n), rk.Ruckig(n)
    t0 = time.perf_counter()
    result = otg.calculate(inp, traj)
    elapsed = time.perf_counter() - t0
    if result not in (rk.Result.Working, rk.Result.Finished):
        raise SolverError(f"ruckig: no motion found ({result})", status=str(result),
                          hint="check that the target state is reachable within the limits")
    return OnlineMotion(float(traj.duration), synchronization, start, target, elapsed, traj)


def through_waypoints(waypoints: Any, *, qd_max: Any, qdd_max: Any, qddd_max: Any,
                      synchronization: str = "phase") -> list[OnlineMotion]:
    """Ruckig segment by segment through (K, n) waypoints, at rest at each: K - 1 motions
    (the total duration is the sum of their durations)."""
    w = float_array(waypoints, "waypoints", "a (K, n) array")
    if w.ndim != 2 or w.shape[0] < 2:
        raise InvalidInputError(f"waypoints: expected shape (K >= 2, n), got {w.shape}")
    return [online_motion(w[i], w[i + 1], qd_max=qd_max, qdd_max=qdd_max, qddd_max=qddd_max,
                          synchronization=synchronization) for i in range(w.shape[0] - 1)]
