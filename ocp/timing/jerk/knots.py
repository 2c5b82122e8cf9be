"""A path-domain profile with fewer unknowns than grid points: (x = ṡ², a = s̈) on knots.

The sequential LPs (``ocp.timing.jerk.frozen``) impose every limit at every point of the
grid s_0 < ... < s_N, but on a fine grid their unknowns need not be the values at every
point. ``Knots`` holds a subset of the grid points (always both ends and their neighbours, so
that the constant-jerk phases from and to rest stay single grid intervals), and
``Knots.map`` the linear map from the knot values to the grid values at the frozen times
h_i = Δ_i / (mean speed) of the grid intervals: between knots k and k+1, s̈ is linear in that
time,

    a_p = (1 - w_p) a_k + w_p a_{k+1},   w_p = (time from knot k to p) / (time from k to k+1),

(a constant s⃛ over the knot interval, as the grid's own frozen-speed rows see it), and x
follows the grid's trapezoid dynamics x_{p+1} = x_p + Δ_p (a_p + a_{p+1}) from x_k, so that
x_p = x_k + α_p a_k + β_p a_{k+1}; the knots' dynamics row is the same sum up to knot k+1.
Every row of one grid interval (both ends in one knot interval k) is then a row over
(x_k or x_{k+1}, a_k, a_{k+1}): three entries, like the grid's own rows (``KnotMap.rows``).
With every point a knot the map is the identity and the rows are the grid's. (s̈ linear in
s instead of in time, measured on the straight lines of the tests at 1,000 points with every
4th point a knot: 1.4-1.9 % slower than Ruckig; near rest s̈ grows like s^(1/3).)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["KnotMap", "Knots", "RowMap", "make_knots", "node_row_map", "row_map"]


@dataclass
class KnotMap:
    """The map of ``Knots.map`` at one set of frozen interval times.

    Attributes:
        w, alpha, beta: (2, N) the weight of a_{k+1} in a, and of a_k and a_{k+1} in x, at the
            start (row 0) and the end (row 1) of every grid interval, k its knot interval.
        xcol: (2, N) the knot whose x enters x there (k, or k+1 at the end knot).
        interval: (N,) k of every grid interval.
        dyn: (K, 2) the weights of a_k and a_{k+1} in x_{k+1} - x_k (the knots' dynamics).
    """

    w: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    xcol: np.ndarray
    interval: np.ndarray
    dyn: np.ndarray

    @property
    def knots(self) -> int:
        """K + 1."""
        return int(self.dyn.shape[0]) + 1

    def _node(self) -> tuple[np.ndarray, np.ndarray]:
        """(side, interval) from which each grid node's values are read (node N: the end of
        the last interval)."""
        N = self.interval.size
        node = np.arange(N + 1)
        return (node == N).astype(int), np.minimum(node, N - 1)

    def prolong(self, y: np.ndarray) -> np.ndarray:
        """(x, a) on the grid (2(N+1),) from (x, a) on the knots y (2(K+1),)."""
        side, i = self._node()
        K1 = self.knots
        k = self.interval[i]
        ak, ak1 = y[K1 + k], y[K1 + 1 + k]
        x = (y[self.xcol[side, i]] + self.alpha[side, i] * ak + self.beta[side, i] * ak1)
        a = (1.0 - self.w[side, i]) * ak + self.w[side, i] * ak1
        return np.concatenate([x, a])

    def restrict_x(self, c: np.ndarray) -> np.ndarray:
        """The cost c · x_grid (c (N+1,)) as a cost over the knots' (x, a) (2(K+1),)."""
        side, i = self._node()
        K1 = self.knots
        k = self.interval[i]
        out = np.bincount(self.xcol[side, i], c, minlength=K1)
        a = (np.bincount(k, c * self.alpha[side, i], minlength=K1)
             + np.bincount(k + 1, c * self.beta[side, i], minlength=K1))
        return np.concatenate([out, a])


@dataclass
class RowMap:
    """Rows of grid intervals, as rows over the knots: per row its grid interval i and the
    side of its node e (0: e = i, 1: e = i + 1), its three knot columns (a_k, a_{k+1},
    x_k or x_{k+1}; fixed by the knots) and the flat indices of its weights in a ``KnotMap``'s
    (2, N) arrays (only the weights change with the frozen times). Built once per LP shape
    (``row_map``); ``values`` maps the rows' grid coefficients at each iteration."""

    cols: np.ndarray
    at_start: np.ndarray
    at_end: np.ndarray
    at_node: np.ndarray

    def values(self, km: KnotMap, v1: np.ndarray | float, v0: np.ndarray, *vx: np.ndarray,
               out: np.ndarray | Sequence[np.ndarray] | None = None) -> np.ndarray:
        """The coefficients on the rows' knot columns of v1 a_{i+1} + v0 a_i + vx x_e (grid
        coefficients, each of the index arrays' shape S or broadcast to it (a map of shape
        (M, 1) serves rows (M, r)); v1 may be a scalar), S + (3,). With several vx, one such
        block of rows per vx in turn (each vx of shape (M_j, ...), M_j <= M: the first M_j
        rows with that x coefficient; rows that differ only in it, such as the two sides of a
        tangent row, share their a parts), stacked along the first axis, or written into
        ``out``: one array for the stack, or one per vx (then the last one is returned)."""
        w1 = km.w.ravel().take(self.at_end)
        w0 = km.w.ravel().take(self.at_start)
        al, be = km.alpha.ravel().take(self.at_node), km.beta.ravel().take(self.at_node)
        on_k = v1 * (1.0 - w1) + v0 * (1.0 - w0)
        on_k1 = v1 * w1 + v0 * w0
        if out is None:
            out = np.empty((sum(v.shape[0] for v in vx), *on_k.shape[1:], 3))
        if isinstance(out, np.ndarray):
            ends = np.cumsum([0] + [v.shape[0] for v in vx])
            blocks = [out[ends[j]:ends[j + 1]] for j in range(len(vx))]
        else:
            blocks = list(out)
        for v, block in zip(vx, blocks):
            m = v.shape[0]
            np.add(on_k[:m], v * al[:m], out=block[..., 0])
            np.add(on_k1[:m], v * be[:m], out=block[..., 1])
            block[..., 2] = v
        return out if isinstance(out, np.ndarray) else blocks[-1]


def row_map(knots: Knots, cols: np.ndarray) -> RowMap:
    """The ``RowMap`` of rows with three entries on (a_{i+1}, a_i, x_e) of one grid interval
    i (grid columns ``cols`` (..., 3): the layout of ``frozen._jerk_columns``, e = i or i + 1;
    the map's index arrays have the shape (...))."""
    N = knots.interval.size
    i = cols[..., 1] - (N + 1)
    side = cols[..., 2] - i
    return _row_map(knots, i, side, i + N)


def node_row_map(knots: Knots, node: np.ndarray) -> RowMap:
    """The ``RowMap`` of rows v0 a_p + vx x_p at grid nodes p (M,) (v1 = 0)."""
    N = knots.interval.size
    side, i = (node == N).astype(int), np.minimum(node, N - 1)
    flat = side * N + i
    return _row_map(knots, i, side, flat, start=flat)


def _row_map(knots: Knots, i: np.ndarray, side: np.ndarray, end: np.ndarray,
             start: np.ndarray | None = None) -> RowMap:
    N, K1 = knots.interval.size, knots.index.size
    k = knots.interval[i]
    is_knot = np.zeros(N + 1, bool)
    is_knot[knots.index] = True
    xcol = np.where((side == 1) & is_knot[np.minimum(i + 1, N)], k + 1, k)
    cols = np.stack([K1 + k, K1 + 1 + k, xcol], axis=-1)
    return RowMap(cols, i if start is None else start, end, side * N + i)


@dataclass
class Knots:
    """The knots of a grid of N + 1 points.

    Attributes:
        index: (K+1,) grid indices of the knots (0, 1, N-1, N among them).
        interval: (N,) the knot interval k of each grid interval.
        grid: (N+1,) the grid.
    """

    index: np.ndarray
    interval: np.ndarray
    grid: np.ndarray

    @property
    def identity(self) -> bool:
        """True when every grid point is a knot."""
        return self.index.size == self.grid.size

    def map(self, h: np.ndarray, end_factor: float = 1.5) -> KnotMap:
        """The map of the module doc at the frozen times h (N,) of the grid intervals, s;
        the first and last grid intervals' dynamics weighted by ``end_factor``."""
        N = h.size
        k = self.interval
        at_start = np.zeros(N + 1, bool)
        at_start[self.index] = True
        cum_h = np.concatenate([[0.0], np.cumsum(h)])
        knot_t = cum_h[self.index]
        total = np.diff(knot_t)[k]
        w = np.empty((2, N))
        w[0] = (cum_h[:-1] - knot_t[k]) / total
        w[1] = np.where(at_start[1:], 1.0, (cum_h[1:] - knot_t[k]) / total)
        w[0, at_start[:-1]] = 0.0
        d = np.diff(self.grid)
        step = np.stack([d * (2.0 - w[0] - w[1]), d * (w[0] + w[1])])   # (2, N) on a_k, a_k+1
        step[:, [0, -1]] *= end_factor
        cum = np.concatenate([np.zeros((2, 1)), np.cumsum(step, axis=1)], axis=1)
        base = cum[:, self.index[k]]                                    # at knot k, (2, N)
        alpha, beta = np.empty((2, N)), np.empty((2, N))
        alpha[0], beta[0] = cum[0, :-1] - base[0], cum[1, :-1] - base[1]
        end = at_start[1:]
        alpha[1] = np.where(end, 0.0, cum[0, 1:] - base[0])
        beta[1] = np.where(end, 0.0, cum[1, 1:] - base[1])
        xcol = np.stack([k, np.where(end, k + 1, k)])
        dyn = np.stack([np.diff(cum[0, self.index]), np.diff(cum[1, self.index])], axis=1)
        return KnotMap(w, alpha, beta, xcol, k, dyn)


def make_knots(grid: np.ndarray, index: np.ndarray) -> Knots:
    """The knots at the grid points ``index`` of ``grid`` (N+1,) (the ends and their
    neighbours are added)."""
    N = grid.size - 1
    idx = np.unique(np.concatenate([np.asarray(index, dtype=int), [0, 1, N - 1, N]]))
    idx = idx[(idx >= 0) & (idx <= N)]
    interval = np.searchsorted(idx, np.arange(N), side="right") - 1
    return Knots(idx, interval, grid)
