"""A ``TimingResult`` as an ``ocp.trajectory.Trajectory`` (states q, q̇; controls τ or q̈)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from solvers.checks import integer

if TYPE_CHECKING:
    from ocp.timing.result import TimingResult

__all__ = ["to_trajectory"]


def to_trajectory(res: TimingResult, spi: int, label: str) -> Any:
    """The trajectory of ``res`` sampled at ``spi`` points per grid interval (see
    ``TimingResult.trajectory``)."""
    from ocp.trajectory import PiecewisePolynomial, Trajectory

    spi = integer(spi, "samples_per_interval", 1)
    frac = np.arange(spi) / spi
    dt = np.diff(res.t)
    t = np.append((res.t[:-1, None] + frac[None, :] * dt[:, None]).reshape(-1), res.t[-1])
    q, qd, qdd = res.joints(t)
    _, qd_l, qdd_l = res.joints(t, side="left")       # limits from the left (q̈ jumps)
    s, sd, sdd = res.sample(t)
    n = res.path.n
    h = np.diff(t)[:, None]
    # x(t): cubic Hermite per sample interval with the exact end slopes of each side
    x0, x1 = np.hstack([q, qd])[:-1], np.hstack([q, qd_l])[1:]
    m0, m1 = np.hstack([qd, qdd])[:-1], np.hstack([qd_l, qdd_l])[1:]
    dx = (x1 - x0) / h
    x_coef = np.stack([x0, m0, (3 * dx - 2 * m0 - m1) / h, (m0 + m1 - 2 * dx) / h ** 2], 1)
    extras: dict[str, np.ndarray] = {"qdd": qdd, "s": s, "sdot": sd, "sddot": sdd}
    model = None
    kw: dict[str, Any] = {}
    if res.chain is not None:
        u = res.torques(t)
        u_left = res.torques(t, side="left")
        extras["tau"] = u
        try:
            build = getattr(res.chain, "model", None)
            model = build(friction=res.friction) if build is not None else None
        except Exception:  # noqa: BLE001 - the model is optional metadata
            model = None
        if model is None:
            kw.update(control_names=[f"tau{i}" for i in range(n)], control_units=["N m"] * n)
    else:
        u, u_left = qdd, qdd_l
        kw.update(control_names=[f"qdd{i}" for i in range(n)], control_units=["rad/s^2"] * n)
    if model is None:
        kw.update(state_names=[f"q{i}" for i in range(n)] + [f"qd{i}" for i in range(n)],
                  state_units=["rad"] * n + ["rad/s"] * n)
    u_coef = np.stack([u[:-1], (u_left[1:] - u[:-1]) / h], 1)
    stats = {"duration": res.duration, "time_scale": res.time_scale,
             "toppra_duration": res.toppra_duration,
             **{f"ratio_{k}": v for k, v in res.ratios.items()},
             **{k: v for k, v in res.stats.items() if isinstance(v, (int, float, str))}}
    return Trajectory(t, np.hstack([q, qd]), u, model=model, stats=stats, extras=extras,
                      x_interp=PiecewisePolynomial(t, x_coef),
                      u_interp=PiecewisePolynomial(t, u_coef),
                      label=label or "time-optimal (TOPP-RA)", **kw)


