"""Step-response metrics of a joint: rise time, settling time, overshoot (Mustafa 2015)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from solvers.errors import DimensionError, InvalidInputError, NonFiniteError

__all__ = ["StepMetrics", "step_metrics"]


@dataclass(frozen=True)
class StepMetrics:
    """Step-response metrics.

    Attributes:
        rise_time: time from 10 % to 90 % of the step (the ``rise`` fractions), s.
        settling_time: time after which the response stays within the band around its final
            value (``settle`` fraction of the step), s from the step.
        overshoot: peak excess over the final value, percent of the step (0 if none).
        peak_time: time of the extreme value, s. peak: the extreme value.
        final: the final value used; step: final - initial.
    """

    rise_time: float
    settling_time: float
    overshoot: float
    peak_time: float
    peak: float
    final: float
    step: float


def _crossing(t: np.ndarray, y: np.ndarray, level: float) -> float:
    """First time y crosses ``level`` upwards (linear interpolation), nan if never."""
    above = np.flatnonzero(y >= level)
    if above.size == 0:
        return float("nan")
    i = int(above[0])
    if i == 0:
        return float(t[0])
    y0, y1 = y[i - 1], y[i]
    return float(t[i - 1] + (level - y0) / (y1 - y0) * (t[i] - t[i - 1]))


def step_metrics(t: Any, y: Any, *, initial: float | None = None, final: float | None = None,
                 rise: tuple[float, float] = (0.1, 0.9), settle: float = 0.02) -> StepMetrics:
    """Rise time, settling time and overshoot of a scalar step response y(t).

    Args:
        t: (K,) times, s (the step at t[0]).
        y: (K,) response.
        initial, final: the values before and after the step (default y[0] and y[-1]).
        rise: fractions of the step between which the rise time is measured.
        settle: half-width of the settling band, as a fraction of the step.
    """
    tt = np.asarray(t, dtype=float).reshape(-1)
    yy = np.asarray(y, dtype=float).reshape(-1)
    if tt.shape != yy.shape or tt.size < 3:
        raise DimensionError(f"t and y: expected equal shapes (K >= 3,), got {tt.shape}, "
                             f"{yy.shape}")
    if not (np.all(np.isfinite(tt)) and np.all(np.isfinite(yy))):
        raise NonFiniteError("t, y: expected finite values")
    y0 = float(yy[0] if initial is None else initial)
    yf = float(yy[-1] if final is None else final)
    step = yf - y0
    if step == 0:
        raise InvalidInputError("step_metrics: the response has no step (final == initial)")
    z = (yy - y0) / step                        # normalised: 0 -> 1
    tr = _crossing(tt, z, rise[1]) - _crossing(tt, z, rise[0])
    outside = np.flatnonzero(np.abs(z - 1.0) > settle)
    if outside.size == 0:
        ts = 0.0
    elif outside[-1] == tt.size - 1:
        ts = float("nan")                        # never settles within the record
    else:
        i = int(outside[-1])
        # interpolate where |z - 1| re-enters the band between samples i and i + 1
        d0, d1 = abs(z[i] - 1.0) - settle, abs(z[i + 1] - 1.0) - settle
        ts = float(tt[i] + d0 / (d0 - d1) * (tt[i + 1] - tt[i]) - tt[0])
    k = int(np.argmax(z))
    return StepMetrics(rise_time=float(tr), settling_time=ts,
                       overshoot=float(max(0.0, 100.0 * (z[k] - 1.0))),
                       peak_time=float(tt[k] - tt[0]), peak=float(yy[k]), final=yf, step=step)
