"""Friction identification: least-squares fit of the Stribeck + Coulomb + viscous model of
Mustafa 2015, f(v) = g1 (tanh(g2 v) - tanh(g3 v)) + g4 tanh(g5 v) + g6 v, with the fit
percentage 100 (1 - ‖f - f̂‖ / ‖f - mean f‖) (MATLAB's NRMSE "fit", as in Mustafa 2015's
figures)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from models.friction import JointFriction
from solvers.errors import DimensionError, InvalidInputError, NonFiniteError, SolverError

__all__ = ["FrictionFit", "fit_friction"]


@dataclass(frozen=True)
class FrictionFit:
    """Result of ``fit_friction``.

    Attributes:
        friction: the fitted ``JointFriction``. gammas: its (g1, ..., g6).
        fit_percent: 100 (1 - ‖f - f̂‖ / ‖f - mean f‖) (100 = perfect).
        rmse: root-mean-square residual (force or torque units).
        cost: the least-squares cost ½ ‖f - f̂‖².
    """

    friction: JointFriction
    gammas: tuple[float, ...]
    fit_percent: float
    rmse: float
    cost: float


def _friction_model(g: np.ndarray, v: np.ndarray) -> np.ndarray:
    return (g[0] * (np.tanh(g[1] * v) - np.tanh(g[2] * v)) + g[3] * np.tanh(g[4] * v)
            + g[5] * v)


def fit_friction(v: Any, f: Any, x0: Sequence[float] | None = None,
                 starts: int = 8, seed: int = 0) -> FrictionFit:
    """Fit f(v) = g1 (tanh(g2 v) - tanh(g3 v)) + g4 tanh(g5 v) + g6 v to data.

    Args:
        v: (K,) velocities (rad/s or m/s), f: (K,) measured friction (N m or N).
        x0: initial (g1, ..., g6); default: several starts built from the data (the slope
            and intercept at high speed for g6 and g4, sharpness scales from the velocity
            range).
        starts: number of starts (the best fit is kept). seed: their random seed.

    All gammas are kept >= 0 (g2, g5 > 0): the bump of the Stribeck term then needs g2 > g3.
    """
    from scipy.optimize import least_squares

    vv = np.asarray(v, dtype=float).reshape(-1)
    ff = np.asarray(f, dtype=float).reshape(-1)
    if vv.shape != ff.shape or vv.size < 6:
        raise DimensionError(f"v, f: expected equal shapes with >= 6 samples, got {vv.shape}, "
                             f"{ff.shape}")
    if not (np.all(np.isfinite(vv)) and np.all(np.isfinite(ff))):
        raise NonFiniteError("v, f: expected finite values")
    vmax = float(np.max(np.abs(vv)))
    if vmax == 0:
        raise InvalidInputError("fit_friction: all velocities are zero")
    # data-driven starting values
    fast = np.abs(vv) >= 0.5 * vmax
    if np.count_nonzero(fast) >= 2:
        a = np.column_stack([np.sign(vv[fast]), vv[fast]])
        coul, visc = np.linalg.lstsq(a, ff[fast], rcond=None)[0]
    else:
        coul, visc = float(np.mean(np.abs(ff))), 0.0
    coul, visc = max(coul, 1e-6), max(visc, 0.0)
    rng = np.random.default_rng(seed)
    guesses = [np.array(x0, dtype=float)] if x0 is not None else []
    scale = 1.0 / vmax
    for i in range(starts):
        sharp = scale * 10.0 ** rng.uniform(1.0, 3.0)
        rise_ = scale * 10.0 ** rng.uniform(0.5, 2.5)
        decay = rise_ * 10.0 ** rng.uniform(-2.0, -0.3)
        bump = abs(coul) * (0.5 if i else 0.3) * rng.uniform(0.2, 2.0)
        guesses.append(np.array([bump, rise_, decay, coul, sharp, visc]))
    lo = np.array([0.0, 1e-9, 0.0, 0.0, 1e-9, 0.0])
    hi = np.full(6, np.inf)
    best = None
    for g0 in guesses:
        g0 = np.clip(g0, lo + 1e-12, None)
        try:
            res = least_squares(lambda g: _friction_model(g, vv) - ff, g0, bounds=(lo, hi),
                                x_scale="jac", method="trf", max_nfev=4000, xtol=1e-12,
                                ftol=1e-12, gtol=1e-12)
        except ValueError:
            continue
        if best is None or res.cost < best.cost:
            best = res
    if best is None:
        raise SolverError("fit_friction: every least-squares start failed", status="failed")
    g = best.x
    resid = _friction_model(g, vv) - ff
    denom = float(np.linalg.norm(ff - np.mean(ff)))
    fit = 100.0 * (1.0 - float(np.linalg.norm(resid)) / denom) if denom > 0 else float("nan")
    return FrictionFit(friction=JointFriction.from_gammas(g), gammas=tuple(float(x) for x in g),
                       fit_percent=fit, rmse=float(np.sqrt(np.mean(resid ** 2))),
                       cost=float(best.cost))
