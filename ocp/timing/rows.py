"""Stage rows of TOPP-RA from the limit objects: a u_i + b x_i + c <= 0 on every stage i.

On interval i the path acceleration u_i is constant and x = ṡ² is linear in s, so at the
point s_i + θ Δ_i of the interval x = x_i + 2 θ Δ_i u_i and every limit row
lo <= a u + b x + c <= hi becomes a row in the stage variables (u_i, x_i). Each side is
normalised by its bound (an upper row (a u + b x + c) / |hi| - 1 <= 0), so that a row's value
is the relative excess of its limit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ocp.timing.limits import PathLimit
from ocp.timing.paths import JointPath
from ocp.timing.polygons import stage_lines, x_range
from ocp.timing.samples import PathSamples
from solvers.errors import InvalidInputError

__all__ = ["X_BIG", "StageRows", "build_rows", "max_feasible_x"]

X_BIG = 1e8        # toppra's Seidel wrapper keeps x below 1e8


@dataclass
class RowBlock:
    """One limit's rows at the sub-points, as its ``rows`` gave them, and how they become
    normalised one-sided stage rows (``StageRows``).

    Attributes:
        a, b, c: (N+1, m+1, r) the limit's coefficients lo <= a u + b x + c <= hi.
        comp: (r',) the component of every one-sided row, upper rows first.
        scale: (r',) 1 / |hi| for an upper row, -1 / |lo| for a lower one (1 for a zero bound).
        sign: (r',) sign(hi) for an upper row, -sign(lo) for a lower one.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    comp: np.ndarray
    scale: np.ndarray
    sign: np.ndarray

    def dense(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C), each (N+1, (m+1) r'), columns by sub-point then row: B = b' scale,
        C = c' scale - sign, A = a' scale + w B (w (N+1, m+1) = 2 θ Δ)."""
        nst = self.a.shape[0]
        a, b, c = (m[..., self.comp] for m in (self.a, self.b, self.c))
        B = b * self.scale
        A = a * self.scale + w[..., None] * B
        C = c * self.scale - self.sign
        return A.reshape(nst, -1), B.reshape(nst, -1), C.reshape(nst, -1)


class StageRows:
    """Stage constraints ``a u + b x + c <= 0`` (normalised by the limits), each (N+1, R),
    held as the limits' blocks (``RowBlock``) and made dense on first use of a, b or c (the
    compiled passes read the blocks directly, ``ocp.timing.kernel``).

    Attributes:
        blocks: the limits' row blocks, in column order. w: (N+1, m+1) 2 θ Δ at the
            sub-points.
        limit: (R,) index of each row's limit in the limit list.
        component: (R,) index of the row's component within its limit.
        c_dense: (N+1, R) the tightened c (``tightened``), or None.
    """

    def __init__(self, blocks: Sequence[RowBlock], w: np.ndarray, limit: np.ndarray,
                 component: np.ndarray, c_dense: np.ndarray | None = None) -> None:
        self.blocks = tuple(blocks)
        self.w = w
        self.limit = limit
        self.component = component
        self.c_dense = c_dense
        self._abc: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def _dense(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._abc is None:
            parts = [blk.dense(self.w) for blk in self.blocks]
            a, b, c = (np.hstack([part[k] for part in parts]) for k in range(3))
            self._abc = (a, b, c if self.c_dense is None else self.c_dense)
        return self._abc

    @property
    def a(self) -> np.ndarray:
        """(N+1, R) coefficients of u."""
        return self._dense()[0]

    @property
    def b(self) -> np.ndarray:
        """(N+1, R) coefficients of x."""
        return self._dense()[1]

    @property
    def c(self) -> np.ndarray:
        """(N+1, R) constant terms."""
        return self._dense()[2]

    @property
    def shape(self) -> tuple[int, int]:
        """(N+1, R)."""
        return self.w.shape[0], self.limit.size

    def tightened(self, delta: np.ndarray) -> StageRows:
        """The rows with c + delta (N+1, R): a positive delta tightens a row."""
        return StageRows(self.blocks, self.w, self.limit, self.component, self.c + delta)


def _block(a: np.ndarray, b: np.ndarray, c: np.ndarray, lo: np.ndarray, hi: np.ndarray,
           ) -> RowBlock:
    """The one-sided rows of lo <= a u + b x + c <= hi (upper rows, then lower rows), each
    normalised by its bound: (a u + b x + c) / |hi| - sign(hi) <= 0 and
    (-a u - b x - c) / |lo| + sign(lo) <= 0."""
    up, dn = np.flatnonzero(np.isfinite(hi)), np.flatnonzero(np.isfinite(lo))
    inv_up = 1.0 / np.where(hi[up] != 0, np.abs(hi[up]), 1.0)
    inv_dn = 1.0 / np.where(lo[dn] != 0, np.abs(lo[dn]), 1.0)
    return RowBlock(a, b, c, np.concatenate([up, dn]), np.concatenate([inv_up, -inv_dn]),
                    np.concatenate([np.sign(hi[up]), -np.sign(lo[dn])]))


def build_rows(path: JointPath, grid: np.ndarray, limits: Sequence[PathLimit],
               theta: np.ndarray, x_hat: np.ndarray | None = None,
               ) -> tuple[StageRows, PathSamples]:
    """The stage rows of ``limits`` at the points θ (m+1,) in [0, 1] of every interval of
    ``grid`` (N+1,) (stage N: the last grid point), with the friction estimate x_hat (N+1,)
    (ṡ² at the grid points, linear in between) or None. Returns (rows, samples (N+1, m+1))."""
    d = np.append(np.diff(grid), 0.0)                     # stage N has no interval
    S = grid[:, None] + theta[None, :] * d[:, None]       # (N+1, m+1)
    S[-1, :] = grid[-1]
    w = 2.0 * theta[None, :] * d[:, None]                 # x(theta) = x_i + w u_i
    x_est = None
    if x_hat is not None and any(lim.uses_speed_estimate for lim in limits):
        x_est = np.maximum(x_hat[:, None] + theta[None, :]
                           * np.append(np.diff(x_hat), 0.0)[:, None], 0.0)
    smp = PathSamples(path, S, x_est)
    blocks: list[RowBlock] = []
    lim_idx, comp_idx = [], []
    for k, lim in enumerate(limits):
        a, b, c, lo, hi = lim.rows(smp)
        if a.shape[-1] == 0:
            continue
        blk = _block(a, b, c, np.asarray(lo, dtype=float), np.asarray(hi, dtype=float))
        if blk.comp.size == 0:
            continue
        blocks.append(blk)
        lim_idx.append(np.full(theta.size * blk.comp.size, k))
        comp_idx.append(np.tile(blk.comp, theta.size))
    if not blocks:
        raise InvalidInputError("parametrize: give at least one finite limit (qd_max, qdd_max, "
                                "tau_max, ee_speed_max or limits=[...])")
    return StageRows(blocks, w, np.concatenate(lim_idx), np.concatenate(comp_idx)), smp


def max_feasible_x(rows: StageRows) -> np.ndarray:
    """Per stage, the largest x in [0, 1e8] for which some u satisfies every row (0 where no
    x does): the upper end of the stage polygon's x range (``ocp.timing.polygons``), with u
    unbounded (caps at 1e300)."""
    lines = stage_lines(rows.a, rows.b, rows.c, np.ones(rows.a.shape[0]), 1e300, X_BIG)
    _, x_max, _ = x_range(lines)
    return np.where(np.isfinite(x_max), x_max, 0.0)
