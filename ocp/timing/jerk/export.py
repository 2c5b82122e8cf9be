"""A ``JerkTimingResult`` as an ``ocp.trajectory.Trajectory``."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from solvers.checks import integer

if TYPE_CHECKING:
    from ocp.timing.jerk.result import JerkTimingResult

__all__ = ["jerk_trajectory", "joint_trajectory"]


def joint_trajectory(t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                     qddd: np.ndarray, label: str, stats: dict[str, Any],
                     extras: dict[str, np.ndarray] | None = None,
                     tau: np.ndarray | None = None) -> Any:
    """``Trajectory`` with states (q, q̇) (M, 2n) at times t (M,), controls q̈ (or τ), extras
    q̈ and q⃛; x(t) cubic Hermite per sample interval from the exact slopes (q̇, q̈)."""
    from ocp.trajectory import PiecewisePolynomial, Trajectory

    n = q.shape[1]
    h = np.diff(t)[:, None]
    x, m = np.hstack([q, qd]), np.hstack([qd, qdd])
    dx = (x[1:] - x[:-1]) / h
    x_coef = np.stack([x[:-1], m[:-1], (3 * dx - 2 * m[:-1] - m[1:]) / h,
                       (m[:-1] + m[1:] - 2 * dx) / h ** 2], 1)
    u = qdd if tau is None else tau
    u_coef = np.stack([u[:-1], (u[1:] - u[:-1]) / h], 1)
    names = ([f"qdd{i}" for i in range(n)], ["rad/s^2"] * n) if tau is None else \
        ([f"tau{i}" for i in range(n)], ["N m"] * n)
    ex = {"qdd": qdd, "qddd": qddd, **(extras or {})}
    if tau is not None:
        ex["tau"] = tau
    return Trajectory(t, x, u, state_names=[f"q{i}" for i in range(n)]
                      + [f"qd{i}" for i in range(n)], state_units=["rad"] * n + ["rad/s"] * n,
                      control_names=names[0], control_units=names[1], stats=stats,
                      extras=ex, x_interp=PiecewisePolynomial(t, x_coef),
                      u_interp=PiecewisePolynomial(t, u_coef), label=label)


def jerk_trajectory(res: JerkTimingResult, spi: int, label: str) -> Any:
    """The trajectory of ``res`` at ``spi`` samples per grid interval."""
    spi = integer(spi, "samples_per_interval", 1)
    frac = np.arange(spi) / spi
    dt = np.diff(res.t)
    t = np.append((res.t[:-1, None] + frac[None, :] * dt[:, None]).reshape(-1), res.t[-1])
    q, qd, qdd, qddd = res.joints(t)
    s, sd, sdd, sddd = res.sample(t)
    stats = {"duration": res.duration, "time_scale": res.time_scale,
             "second_order_duration": res.second_order_duration,
             **{f"ratio_{k}": v for k, v in res.ratios.items()},
             **{k: v for k, v in res.stats.items() if isinstance(v, (int, float, str))}}
    tau = res.torques(t) if res.chain is not None else None
    return joint_trajectory(t, q, qd, qdd, qddd, label or "jerk-limited time-optimal", stats,
                            {"s": s, "sdot": sd, "sddot": sdd, "sdddot": sddd}, tau)
