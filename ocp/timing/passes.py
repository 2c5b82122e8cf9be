"""TOPP-RA's two reachability passes over the stage rows, with toppra's Seidel 2-D LP solver.

toppra is imported lazily, on the first parametrisation, and only the parts used here (its
constraint classes and the compiled Seidel solver wrapper): ``import toppra`` itself runs
``toppra.algorithm``, which imports ``matplotlib.pyplot`` (about 0.4 s).
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
import types
from collections.abc import Sequence
from typing import Any

import numpy as np

from ocp.timing.limits import PathLimit
from ocp.timing.rows import X_BIG, StageRows

__all__ = ["ReachabilityPasses", "toppra_parts"]

_PARTS: dict[str, Any] = {}


def toppra_parts() -> dict[str, Any]:
    """{"LinearConstraint", "DiscretizationType", "seidelWrapper"} from toppra, imported once
    without running ``toppra/__init__`` (unless toppra is imported already)."""
    if _PARTS:
        return _PARTS
    stub = None
    if "toppra" not in sys.modules:
        spec = importlib.util.find_spec("toppra")
        if spec is None or spec.submodule_search_locations is None:
            raise ImportError("parametrize needs the toppra package (pip install toppra)")
        # a bare parent package: its submodules load, its __init__ (and pyplot) does not
        stub = types.ModuleType("toppra")
        stub.__path__ = list(spec.submodule_search_locations)
        sys.modules["toppra"] = stub
    try:
        constraint = importlib.import_module("toppra.constraint")
        seidel = importlib.import_module("toppra.solverwrapper.cy_seidel_solverwrapper")
    finally:
        if stub is not None and sys.modules.get("toppra") is stub:
            # a later ``import toppra`` runs the real package, reusing the loaded submodules
            del sys.modules["toppra"]
    _PARTS.update(LinearConstraint=constraint.LinearConstraint,
                  DiscretizationType=constraint.DiscretizationType,
                  seidelWrapper=seidel.seidelWrapper)
    return _PARTS


def _constraints(rows: StageRows, length: float, chunk: int = 8) -> list[Any]:
    """The rows as toppra LinearConstraints, plus caps |u| <= 1e7 / L and x <= 1e6 / L^2 for
    a path of length L (a traversal in about 1 ms): they keep toppra's 2-D LPs bounded where
    a path tangent vanishes and no acceleration limit is given. (The caps are rows: toppra's
    ubound / xbound arrays are copied element by element in Python, slowly. The rows go in
    chunks: toppra multiplies each constraint's coefficients by its (rows x rows) F = I, a
    matrix product that is cheap in small chunks and slow, multi-threaded, in one block.)"""
    parts = toppra_parts()
    nst = rows.a.shape[0]
    cap_a = np.tile([1.0, -1.0, 0.0], (nst, 1))
    cap_b = np.tile([0.0, 0.0, 1.0], (nst, 1))
    cap_c = np.tile([-1e7 / length, -1e7 / length, -1e6 / length ** 2], (nst, 1))
    a = np.hstack([rows.a, cap_a])
    b = np.hstack([rows.b, cap_b])
    c = np.hstack([rows.c, cap_c])

    base: Any = parts["LinearConstraint"]

    class _DenseRows(base):  # type: ignore[misc, valid-type]
        def __init__(self, sl: slice) -> None:
            super().__init__()
            self.identical = True
            self.discretization_type = parts["DiscretizationType"].Collocation
            self.abc = (np.ascontiguousarray(a[:, sl]), np.ascontiguousarray(b[:, sl]),
                        np.ascontiguousarray(c[:, sl]))

        def compute_constraint_params(self, path: Any, gridpoints: Any, *args: Any,
                                      **kwargs: Any) -> tuple:
            k = self.abc[0].shape[1]
            return (*self.abc, np.eye(k), np.zeros(k), None, None)

    return [_DenseRows(slice(j, j + chunk)) for j in range(0, a.shape[1], chunk)]


class ReachabilityPasses:
    """TOPP-RA's two passes over the stage rows with toppra's Seidel 2-D LP solver.

    Backward: controllable sets K_i. Forward: greedy largest x_{i+1}, with u_i the LP's exact
    maximiser (no shrinking of x_{i+1}, so the rows hold for the profile's own u_i)."""

    def __init__(self, rows: StageRows, grid: np.ndarray, limits: Sequence[PathLimit]) -> None:
        self.grid = grid
        length = grid[-1] - grid[0]
        # toppra passes the path only to the constraints' parameter functions, which here
        # ignore it (the rows are precomputed)
        self.wrapper = toppra_parts()["seidelWrapper"](_constraints(rows, length), None, grid)
        self.K: np.ndarray | None = None
        # x caps per stage from the speed rows at the grid point (a = 0 there): the backward
        # LPs get them as bounds, which keeps them well scaled where a tangent nearly vanishes
        speed_limits = [k for k, lim in enumerate(limits) if lim.order == 1]
        speed = np.isin(rows.limit, speed_limits)
        at_node = speed[None, :] & (rows.a == 0.0) & (rows.b > 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            caps = np.where(at_node, -rows.c / np.where(at_node, rows.b, 1.0), np.inf)
        self.xcap = np.minimum(np.min(caps, axis=1) if caps.size else np.inf,
                               1e6 / length ** 2)

    def _backward(self, sd_end: float) -> tuple[np.ndarray, int]:
        """Controllable sets K (N+1, 2) of x; (K, -1), or (K, failing stage)."""
        grid = self.grid
        n_st = grid.size - 1
        solve = self.wrapper.solve_stagewise_optim
        K = np.zeros((n_st + 1, 2))
        K[n_st] = (sd_end ** 2, sd_end ** 2)
        g_up = np.array([1e-9, -1.0])
        g_lo = -g_up
        for i in range(n_st - 1, -1, -1):
            lo_n, hi_n = K[i + 1]
            cap = float(self.xcap[i])
            xu = solve(i, None, g_up, 0.0, cap, lo_n, hi_n)[1]
            xl = solve(i, None, g_lo, 0.0, cap, lo_n, hi_n)[1]
            if xl == xl and xu != xu:
                # the Seidel LP can fail on nearly unbounded stages (a path tangent ~ 0 and no
                # acceleration limit): cap x, decreasing, keeping the largest cap that solves
                for e in range(6, -1, -1):
                    xu = solve(i, None, g_up, 0.0, min(cap, max(hi_n, 1.0) * 10.0 ** e), lo_n,
                               hi_n)[1]
                    if xu == xu:
                        break
            if not (xu == xu and xl == xl):                      # NaN: empty set
                return K, i
            K[i] = (max(xl, 0.0), xu)
        return K, -1

    def solve(self, sd_start: float, sd_end: float) -> tuple[np.ndarray | None, int]:
        """(sd (N+1,), -1) or (None, failing stage)."""
        K, fail = self._backward(sd_end)
        self.K = K
        if fail >= 0:
            return None, fail
        solve = self.wrapper.solve_stagewise_optim
        d = np.diff(self.grid)
        n_st = d.size
        x = np.zeros(n_st + 1)
        x[0] = sd_start ** 2
        if x[0] > K[0, 1] * (1 + 1e-9) + 1e-12 or x[0] < K[0, 0] * (1 - 1e-9) - 1e-12:
            return None, 0
        x[0] = min(max(x[0], K[0, 0]), K[0, 1])
        for i in range(n_st):
            gf = np.array([-2.0 * d[i], -1.0])
            for _ in range(200):
                r = solve(i, None, gf, x[i], x[i], K[i + 1, 0], K[i + 1, 1])
                if r[0] == r[0]:
                    break
                x[i] = max(x[i] - 1e-10, 0.999 * x[i])            # rounding: as toppra does
            else:
                return None, i
            x[i + 1] = min(max(x[i] + 2.0 * d[i] * r[0], K[i + 1, 0]), K[i + 1, 1])
        return np.sqrt(np.maximum(x, 0.0)), -1

    def feasible_sets(self) -> np.ndarray:
        """(N+1, 2) bounds of the feasible x at every stage (NaN where empty)."""
        solve = self.wrapper.solve_stagewise_optim
        g_up = np.array([1e-9, -1.0])
        out = np.empty((self.grid.size, 2))
        for i in range(self.grid.size):
            out[i, 1] = solve(i, None, g_up, 0.0, X_BIG, -X_BIG, X_BIG)[1]
            out[i, 0] = solve(i, None, -g_up, 0.0, X_BIG, -X_BIG, X_BIG)[1]
        return out
