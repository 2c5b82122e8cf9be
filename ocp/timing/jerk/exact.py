"""From a path-domain solution (x = ṡ², a = s̈ at the grid points) to an exact
piecewise-constant-jerk profile in time.

The profile (``JerkProfile``) holds ṡ, s̈ at the grid points and a constant s⃛ = j_i over the
time h_i of each interval; it is exact when, on every interval,

    v_i h + a_i h²/2 + j h³/6 = Δ_i,   v_{i+1} = v_i + a_i h + j h²/2,   a_{i+1} = a_i + j h

(3N equations in the 4N + 2 unknowns; rest at both ends fixes four). The path-domain values
give the start (v = √x, h from the mean speed, j from the s̈ difference), and Gauss-Newton
minimum-norm steps, each one banded Cholesky solve (the normal matrix J D² Jᵀ couples
only neighbouring intervals: with the equations ordered by interval its half-bandwidth is 5),
move it onto these equations with the least
relative change, the jerk j changed least (quadratic convergence; a few steps to 1e-13).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.linalg import solveh_banded

from ocp.timing.jerk.problem import JerkProfile
from solvers.errors import SolverError

__all__ = ["exact_profile"]


def _residual(z: np.ndarray, d: np.ndarray) -> np.ndarray:
    N = d.size
    v, a, j, h = z[:N + 1], z[N + 1:2 * N + 2], z[2 * N + 2:3 * N + 2], z[3 * N + 2:]
    v0, a0 = v[:-1], a[:-1]
    return np.concatenate([v0 * h + a0 * h ** 2 / 2 + j * h ** 3 / 6 - d,
                           v[1:] - v0 - a0 * h - j * h ** 2 / 2,
                           a[1:] - a0 - j * h])


def _jacobian(z: np.ndarray, d: np.ndarray) -> sp.csc_matrix:
    N = d.size
    v, a, j, h = z[:N + 1], z[N + 1:2 * N + 2], z[2 * N + 2:3 * N + 2], z[3 * N + 2:]
    v0, a0 = v[:-1], a[:-1]
    k = np.arange(N)
    iv0, iv1, ia0, ia1 = k, k + 1, N + 1 + k, N + 2 + k
    ij, ih = 2 * N + 2 + k, 3 * N + 2 + k
    one = np.ones(N)
    entries = [  # (row block, column, value)
        (0, iv0, h), (0, ia0, h ** 2 / 2), (0, ij, h ** 3 / 6),
        (0, ih, v0 + a0 * h + j * h ** 2 / 2),
        (1, iv1, one), (1, iv0, -one), (1, ia0, -h), (1, ij, -h ** 2 / 2), (1, ih, -a0 - j * h),
        (2, ia1, one), (2, ia0, -one), (2, ij, -h), (2, ih, -j)]
    rows = np.concatenate([blk * N + k for blk, _, _ in entries])
    cols = np.concatenate([c for _, c, _ in entries])
    vals = np.concatenate([val for _, _, val in entries])
    return sp.csc_matrix((vals, (rows, cols)), shape=(3 * N, 4 * N + 2))


# weights of the relative changes of (v, a, j, h); the jerk of the intervals where the LP put
# it on its limit is kept (weight KEEP_JERK: a change costs 1e3 as much): on the line of the
# tests this cuts the duration loss of the projection from 2.5e-4 to 3e-5 (300 points),
# keeping every jerk instead makes the speeds absorb the corrections (2 % over the limit on
# the P3 path)
WEIGHTS = (1.0, 1.0, 1.0, 1.0)
KEEP_JERK = 1e-3


BAND = 5
"""Half-bandwidth of the normal matrix with the equations ordered by interval."""


def _normal_solve(J: sp.csc_matrix, scale: np.ndarray, r: np.ndarray, order: np.ndarray,
                  ) -> np.ndarray:
    """y with (J D² Jᵀ) y = r, D = diag(scale), by banded Cholesky in the interval order
    ``order`` of the equations."""
    Jo = J[order]
    M = (Jo @ sp.diags(scale ** 2) @ Jo.T).tocsr()
    size = r.size
    ab = np.zeros((BAND + 1, size))
    for k in range(BAND + 1):
        ab[BAND - k, k:] = M.diagonal(k)
    y = np.empty(size)
    y[order] = solveh_banded(ab, r[order], check_finite=False)
    return y


def _relative(values: np.ndarray) -> np.ndarray:
    """|values| with a floor of 1e-3 of their largest: the scale of a relative change."""
    mag = np.abs(values)
    return mag + 1e-3 * np.max(mag) + 1e-300


def exact_profile(grid: np.ndarray, x: np.ndarray, a: np.ndarray,
                  keep_jerk: np.ndarray | None = None, max_iter: int = 12,
                  ) -> tuple[JerkProfile, int]:
    """The exact profile nearest (relatively) to the path-domain (x, a) (N+1,) at rest at
    both ends, changing least the jerk of the intervals marked in ``keep_jerk`` (N,) bool;
    returns (profile, Gauss-Newton steps). Raises SolverError if it does not converge."""
    N = grid.size - 1
    d = np.diff(grid)
    v = np.sqrt(np.maximum(x, 0.0))
    f = np.full(N, 2.0)
    f[0] = f[-1] = 3.0                                  # constant-jerk phase from/to rest
    h = f * d / np.maximum(v[:-1] + v[1:], 1e-300)
    z = np.concatenate([v, a, np.diff(a) / h, h])
    z[[0, N, N + 1, 2 * N + 1]] = 0.0
    free = np.ones(z.size, bool)
    free[[0, N, N + 1, 2 * N + 1]] = False
    jerk_weight = np.full(N, WEIGHTS[2])
    if keep_jerk is not None:
        jerk_weight[keep_jerk] = KEEP_JERK
    order = (np.arange(3)[None, :] * N + np.arange(N)[:, None]).ravel()   # by interval
    steps = 0
    while steps < max_iter:
        steps += 1
        scale = np.concatenate([_relative(z[:N + 1]) * WEIGHTS[0],
                                _relative(z[N + 1:2 * N + 2]) * WEIGHTS[1],
                                _relative(z[2 * N + 2:3 * N + 2]) * jerk_weight,
                                z[3 * N + 2:] * WEIGHTS[3]]) * free
        J = _jacobian(z, d)
        y = _normal_solve(J, scale, _residual(z, d), order)
        z = z - (J.T @ y) * scale ** 2
        if np.max(np.abs(_residual(z, d))) <= 1e-13 * max(np.max(d), 1.0):
            break
    if np.any(z[3 * N + 2:] <= 0) or np.max(np.abs(_residual(z, d))) > 1e-9 * np.max(d):
        raise SolverError("jerk-limited profile: the exact interval equations did not "
                          "converge", status="failed", hint="refine the grid")
    v = np.maximum(z[:N + 1], 0.0)
    return JerkProfile(grid, v, z[N + 1:2 * N + 2], z[2 * N + 2:3 * N + 2], z[3 * N + 2:]), steps
