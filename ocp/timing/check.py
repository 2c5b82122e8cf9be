"""The exact check of a profile on a fine grid, and its correction.

The samples are every interval's ``points + 1`` uniform ones, the path's breakpoints (spline
knots, where q''' jumps) inside it, and for every near-active (interval, limit component)
pair the vertex of the parabola through the largest uniform sample and its neighbours
(evaluated exactly, so every sample is a true value of the profile). ``uniform_scale`` finds
the smallest slow-down t -> k t that brings every ratio under the target: in closed form for
homogeneous limits (v ∝ 1/k^order), by bisection when a limit is not homogeneous (torques).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ocp.timing.limits import PathLimit
from ocp.timing.paths import JointPath
from ocp.timing.rows import StageRows
from ocp.timing.samples import PathSamples

__all__ = ["CheckSamples", "check_samples", "ratios", "tightening", "uniform_scale"]


@dataclass
class CheckSamples:
    """Samples of a profile: per sample its interval, x = ṡ², u = s̈ and the path terms
    (``smp``: the parts' samples joined on first use)."""

    idx: np.ndarray         # (M,) interval of each sample
    x: np.ndarray           # (M,)
    u: np.ndarray           # (M,)
    parts: list[PathSamples]
    n_int: int
    # per part of ``parts``: name -> its samples' ratios (M_part, r) of the profile itself
    ratio_parts: list[dict[str, np.ndarray]] | None = None
    _smp: PathSamples | None = None

    def own_ratios(self, name: str) -> np.ndarray | None:
        """(M, r) the ratios of limit ``name`` at every sample (k = 1), or None if not kept."""
        if self.ratio_parts is None or any(name not in p for p in self.ratio_parts):
            return None
        return np.concatenate([p[name] for p in self.ratio_parts], axis=0)

    def worst_own(self, name: str) -> float | None:
        """The largest ratio of limit ``name`` over the samples (k = 1), or None."""
        if self.ratio_parts is None or any(name not in p for p in self.ratio_parts):
            return None
        return max(float(np.max(p[name])) for p in self.ratio_parts)

    @property
    def smp(self) -> PathSamples:
        """The path terms at all M samples."""
        if self._smp is None:
            self._smp = (self.parts[0] if len(self.parts) == 1
                         else PathSamples.concatenate(self.parts))
        return self._smp


def _point_ratios(limits: Sequence[PathLimit], smp: PathSamples, x: np.ndarray, u: np.ndarray,
                  ) -> dict[str, np.ndarray]:
    return {lim.name: lim.ratio(smp, x, u) for lim in limits}


def _uniform_samples(path: JointPath, s: np.ndarray, theta: np.ndarray,
                     rows_samples: PathSamples | None, rows_theta: np.ndarray | None,
                     ) -> PathSamples:
    """Path terms at s (N, P+1) = the points θ (P+1,) of every interval; q', q'' taken from
    the rows' samples (N+1, m+1) at their sub-points θ_rows where those are the same path
    coordinates (the default θ_rows = every other θ), evaluated at the others."""
    if rows_samples is None or rows_theta is None:
        return PathSamples(path, s.reshape(-1))
    n_int, cols = s.shape
    same = [(j, int(np.flatnonzero(rows_theta == t)[0])) for j, t in enumerate(theta)
            if np.any(rows_theta == t)]
    same = [(j, jr) for j, jr in same
            if np.array_equal(rows_samples.s[:n_int, jr], s[:, j])]
    if not same:
        return PathSamples(path, s.reshape(-1))
    n = path.n
    dq, ddq = np.empty((n_int, cols, n)), np.empty((n_int, cols, n))
    for j, jr in same:
        dq[:, j], ddq[:, j] = rows_samples.dq[:n_int, jr], rows_samples.ddq[:n_int, jr]
    other = np.setdiff1d(np.arange(cols), [j for j, _ in same])
    if other.size:
        rest = PathSamples(path, s[:, other])
        dq[:, other], ddq[:, other] = rest.dq, rest.ddq
    return PathSamples.from_derivatives(path, s.reshape(-1), dq.reshape(-1, n),
                                        ddq.reshape(-1, n))


def _vertices(r: dict[str, np.ndarray], n_int: int, theta: np.ndarray, near: float,
              ) -> tuple[np.ndarray, np.ndarray]:
    """(interval, θ) of the parabola's vertex through the largest uniform sample and its
    neighbours, for every near-active (interval, limit row) of the uniform ratios r."""
    points = theta.size - 1
    out_i, out_t = [], []
    for v in r.values():
        allr = v.reshape(n_int, points + 1, -1)
        # the first largest sample of every (interval, row), one sub-point at a time (numpy's
        # argmax along a middle axis is slow); the near-active ones with a sample either side
        best = allr[:, 0].copy()
        kmax = np.zeros(best.shape, dtype=int)
        for j in range(1, points + 1):
            col = allr[:, j]
            up = col > best
            kmax[up] = j
            np.maximum(best, col, out=best)
        ii, rr = np.nonzero((best >= 1.0 - near) & (kmax >= 1) & (kmax <= points - 1))
        kk = kmax[ii, rr]
        if not ii.size:
            continue
        ym, y0, yp = allr[ii, kk - 1, rr], allr[ii, kk, rr], allr[ii, kk + 1, rr]
        curv = ym - 2 * y0 + yp
        h = 1.0 / points
        with np.errstate(divide="ignore", invalid="ignore"):
            shift = np.where(curv < 0, 0.5 * h * (ym - yp) / curv, 0.0)
        out_i.append(ii)
        out_t.append(theta[kk] + np.clip(shift, -h, h))
    if not out_i:
        return np.zeros(0, dtype=int), np.zeros(0)
    return np.concatenate(out_i), np.concatenate(out_t)


def check_samples(path: JointPath, grid: np.ndarray, sd: np.ndarray,
                  limits: Sequence[PathLimit], points: int, near: float = 1e-2,
                  rows_samples: PathSamples | None = None,
                  rows_theta: np.ndarray | None = None) -> CheckSamples:
    """The check samples of the profile ṡ = sd (N+1,) on ``grid`` (see the module doc).
    ``rows_samples`` (N+1, m+1) at the sub-points ``rows_theta`` (m+1,) (``build_rows``'s on
    the same grid), if given, lend their path derivatives where the samples coincide."""
    th = np.linspace(0.0, 1.0, points + 1)
    d = np.diff(grid)
    x = sd ** 2
    u = (x[1:] - x[:-1]) / (2 * d)
    n_int = d.size

    def group(idx: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, PathSamples]:
        s = grid[idx] + theta * d[idx]
        X = np.maximum(x[idx] + 2 * u[idx] * theta * d[idx], 0.0)
        return idx, X, PathSamples(path, s)

    # the uniform samples, interval by interval (group's arithmetic, broadcast)
    s_u = grid[:-1, None] + th[None, :] * d[:, None]                        # (N, P+1)
    X_u = np.maximum(x[:-1, None] + 2 * u[:, None] * th[None, :] * d[:, None], 0.0)
    groups = [(np.repeat(np.arange(n_int), points + 1), X_u.reshape(-1),
               _uniform_samples(path, s_u, th, rows_samples, rows_theta))]
    bps = np.asarray(path.breakpoints, dtype=float)
    if bps.size:
        k = np.clip(np.searchsorted(grid, bps, side="right") - 1, 0, n_int - 1)
        inside = (bps > grid[k]) & (bps < grid[k + 1])
        if np.any(inside):
            groups.append(group(k[inside], (bps[inside] - grid[k[inside]]) / d[k[inside]]))
    idx0, X0, smp0 = groups[0]
    r = _point_ratios(limits, smp0, X0, u[idx0])
    parts = [r] + [_point_ratios(limits, g[2], g[1], u[g[0]]) for g in groups[1:]]
    ii, theta_v = _vertices(r, n_int, th, near)         # parabolic vertices
    if ii.size:
        groups.append(group(ii, theta_v))
        parts.append(_point_ratios(limits, groups[-1][2], groups[-1][1], u[ii]))
    idx = np.concatenate([g[0] for g in groups])
    X = np.concatenate([g[1] for g in groups])
    return CheckSamples(idx, X, u[idx], [g[2] for g in groups], n_int, parts)


def _sample_ratios(chk: CheckSamples, limits: Sequence[PathLimit], k: float = 1.0,
                   ) -> dict[str, np.ndarray]:
    """Per-sample ratios (M, r) of the profile slowed down by k: those of the profile itself
    (kept by ``check_samples``) where k = 1, else evaluated at x / k², u / k²."""
    own = {lim.name: chk.own_ratios(lim.name) for lim in limits} if k == 1.0 else {}
    if k == 1.0 and all(v is not None for v in own.values()):
        return own
    return _point_ratios(limits, chk.smp, chk.x / k ** 2, chk.u / k ** 2)


def ratios(chk: CheckSamples, limits: Sequence[PathLimit], k: float = 1.0) -> dict[str, float]:
    """Worst ratio |value| / limit per limit for the profile slowed down by k (t -> k t).
    A homogeneous limit's ratios scale by 1 / k^order exactly: the worst of the profile's own
    (kept by ``check_samples``) divided by k^order; the others are evaluated at k."""
    out = {}
    rest = []
    for lim in limits:
        worst = chk.worst_own(lim.name) if lim.homogeneous else None
        if worst is not None:
            out[lim.name] = worst / k ** lim.order
        else:
            rest.append(lim)
    if rest:
        for name, v in _sample_ratios(chk, rest, k).items():
            out[name] = float(np.max(v))
    return {lim.name: out[lim.name] for lim in limits}


def interval_ratios(chk: CheckSamples, limits: Sequence[PathLimit]) -> dict[str, np.ndarray]:
    """Worst ratio per limit on every interval, name -> (N,)."""
    out = {}
    for name, v in _sample_ratios(chk, limits).items():
        acc = np.full(chk.n_int, -np.inf)
        np.maximum.at(acc, chk.idx, np.max(v, axis=-1))
        out[name] = acc
    return out


def uniform_scale(chk: CheckSamples, limits: Sequence[PathLimit], target: float) -> float:
    """Smallest k >= 1 (to ~1e-12) with every ratio <= target, for the profile slowed by k."""
    r = ratios(chk, limits)
    if max(r.values()) <= target:
        return 1.0
    k = 1.0
    for lim in limits:
        if lim.homogeneous:
            k = max(k, (r[lim.name] / target) ** (1.0 / lim.order))
    if all(lim.homogeneous for lim in limits):
        return k * (1 + 1e-12)

    def ok(kk: float) -> bool:
        return max(ratios(chk, limits, kk).values()) <= target

    if ok(k):
        return k
    lo, hi = k, 2 * k
    while not ok(hi):
        lo, hi = hi, 2 * hi
        if hi > 1e6:
            return float("inf")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if ok(mid):
            hi = mid
        else:
            lo = mid
        if hi - lo < 1e-12 * hi:
            break
    return hi


def tightening(chk: CheckSamples, rows: StageRows, limits: Sequence[PathLimit], tol: float,
               target: float) -> np.ndarray:
    """delta (N+1, R) for ``rows.tightened``: on every interval where a limit's ratio r
    exceeds the target, its rows shrink by the factor r (r² for speed rows, which are in
    ṡ²), at most 5 %."""
    per = interval_ratios(chk, limits)
    delta = np.zeros_like(rows.c)
    for k, lim in enumerate(limits):
        r = per[lim.name]
        power = 2.0 if lim.order == 1 else 1.0
        scale = np.minimum(np.maximum(r * (1 + 0.5 * tol), 1.0) ** power, 1.05)
        scale[r <= target] = 1.0
        mask = rows.limit == k
        delta[:-1, mask] = (1.0 - 1.0 / scale)[:, None]
    return delta
