"""Minimum-time parametrisation as the convex program of Verscheure et al. (2009), solved by
IPOPT through ``solvers.nlp.NLPSolver``: an independent cross-check of ``parametrize``."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np

from ocp.timing.limits import PathLimit
from ocp.timing.parametrize import make_grid, resolve_limits
from ocp.timing.paths import JointPath
from ocp.timing.robot import ChainDynamics
from ocp.timing.rows import build_rows, max_feasible_x
from solvers.checks import mapping
from solvers.nlp import NLPSolver

__all__ = ["time_optimal_nlp"]


def _nested(options: Mapping[str, Any] | None) -> dict[str, Any]:
    """Plugin options as nested dictionaries: ``{"ipopt.tol": 1e-9}`` -> ``{"ipopt":
    {"tol": 1e-9}}`` (both forms accepted)."""
    out: dict[str, Any] = {}
    for key, val in mapping(options, "solver_options").items():
        head, dot, tail = key.partition(".")
        if dot:
            out.setdefault(head, {})[tail] = val
        elif isinstance(val, Mapping):
            out.setdefault(key, {}).update(val)
        else:
            out[key] = val
    return out


def time_optimal_nlp(
    path: JointPath,
    limits: Sequence[PathLimit] | None = None,
    *,
    chain: ChainDynamics | None = None,
    qd_max: Any = None,
    qdd_max: Any = None,
    tau_max: Any = None,
    grid: Any = 200,
    solver_options: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Minimum-time parametrisation by IPOPT: variables b_i = ṡ_i² >= 0 at the grid points
    and a_i = s̈ on each interval, b_{i+1} = b_i + 2 a_i Δ_i, every limit's rows at the grid
    points (collocation; the keyword torque limit M q' a + (M q'' + C q') b + g without
    friction), rest to rest, objective T = Σ 2 Δ_i / (√b_i + √b_{i+1}).

    Args:
        path, limits, chain, qd_max, qdd_max, tau_max, grid: as for ``parametrize``.
        solver_options: extra options of ``NLPSolver`` (``{"ipopt": {...}}`` or the flat
            ``{"ipopt.max_iter": ...}`` form).

    Returns a dict: ``duration`` (s), ``grid``, ``sd`` (N+1,), ``sdd`` (N,), ``stats``
    (IPOPT's). Raises ``SolverError`` when IPOPT fails.
    """
    lims = resolve_limits(path, limits, chain, qd_max=qd_max, qdd_max=qdd_max, tau_max=tau_max,
                          friction=False)
    g = make_grid(path, grid)
    N = g.size - 1
    d = np.diff(g)
    rows, _ = build_rows(path, g, lims, np.zeros(1), None)
    b = ca.MX.sym("b", N + 1)
    a = ca.MX.sym("a", N)
    n_rows = rows.a.shape[1]
    # rows hold at grid point i with the interval's a_i (node N: a_{N-1})
    a_node = ca.vertcat(a, a[N - 1])
    row_expr = (ca.DM(rows.a) * ca.repmat(a_node, 1, n_rows)
                + ca.DM(rows.b) * ca.repmat(b, 1, n_rows) + ca.DM(rows.c))
    cons = ca.vertcat(b[1:] - b[:-1] - 2 * a * d, ca.vec(row_expr))
    eps = 1e-9
    T = ca.sum1(2 * d / (ca.sqrt(b[:-1] + eps) + ca.sqrt(b[1:] + eps)))
    ng = N + rows.a.size
    solver = NLPSolver({"x": ca.vertcat(b, a), "f": T, "g": cons},
                       lbg=np.concatenate([np.zeros(N), np.full(ng - N, -np.inf)]),
                       ubg=np.zeros(ng), tol=1e-8, max_iter=3000,
                       options=_nested(solver_options), name="topp_nlp")
    lbw = np.concatenate([np.zeros(N + 1), np.full(N, -np.inf)])
    ubw = np.concatenate([[0.0], np.full(N - 1, np.inf), [0.0], np.full(N, np.inf)])
    # feasible-ish start: a fraction of the velocity limit curve
    b0 = 0.1 * np.minimum(max_feasible_x(rows), 1e3)
    b0[0] = b0[-1] = 0.0
    res = solver.solve(np.concatenate([b0, np.diff(b0) / (2 * d)]), lbx=lbw, ubx=ubw)
    bv = np.maximum(res.x[:N + 1], 0.0)
    return {"duration": float(res.f), "grid": g, "sd": np.sqrt(bv), "sdd": res.x[N + 1:],
            "stats": res.stats}
