"""Input-rate terms of an ``OCP``: the Δu cost and the rate limits, as the problem states them.

    ocp.rate_cost(weight, u_prev=None)                Σ_k Δu_kᵀ R Δu_k
    ocp.rate_bounds(max_rate, min_rate=None, u_prev=None)
                                                      min_rate h <= Δu_k <= max_rate h

Δu_k = u_k - u_{k-1} over the control values the transcription has: the N held controls
u_0..u_{N-1} of multiple shooting and zero-order-hold collocation (the control at the start of
each interval for collocated controls), the N+1 node values u_0..u_N of the piecewise-linear
controls (trapezoidal, Hermite-Simpson, collocation with ``control="linear"``), so k = 1..N-1
(or 1..N); k = 0 is added, with u_{-1} = ``u_prev``, once ``u_prev`` is given (to either
method: it is the one known previous input). R = diag(weight)
for a (nu,) weight or the (nu, nu) matrix itself (symmetric positive semi-definite). The cost is
per sample, not divided by h: do-mpc's ``set_rterm`` (its Δu penalty Σ_k Δu_kᵀ diag(r) Δu_k).
The rate limits are in units of u per second: h the interval length T / N.

The previous control is the problem parameter ``rate.param`` (created by the first rate term,
``"u_prev"`` unless taken): ``OCPSolver.solve(params={"u_prev": u})`` changes it without
rebuilding, and the MPC sets it to the previously applied input every step (and always
includes k = 0, as do-mpc does).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from ocp.errors import InvalidInputError
from ocp.validation_report import BoundCheck
from solvers.checks import float_array, numeric_matrix, numeric_vector, vector


@dataclass(frozen=True)
class RateTerms:
    """The input-rate terms of an OCP (see the module docstring).

    Attributes:
        weight: R (nu, nu), or None without a rate cost.
        max_rate, min_rate: (nu,) limits in units of u per s (±inf: none), or None.
        param: name of the problem parameter holding u_{-1} (nu,).
        first: whether the k = 0 terms (cost and limits) act: u_prev was given (to either
            method), or the problem is an MPC's.
    """

    weight: np.ndarray | None = None
    max_rate: np.ndarray | None = None
    min_rate: np.ndarray | None = None
    param: str = "u_prev"
    first: bool = False

    @property
    def has_bounds(self) -> bool:
        """Whether rate limits are stated."""
        return self.max_rate is not None

    @property
    def has_cost(self) -> bool:
        """Whether a rate cost is stated."""
        return self.weight is not None

    def with_previous_input(self) -> RateTerms:
        """The same terms with the k = 0 terms acting (the MPC's meaning)."""
        return dataclasses.replace(self, first=True)


def rate_weight(weight: Any, nu: int) -> np.ndarray:
    """R (nu, nu) from a scalar, a (nu,) diagonal or a (nu, nu) symmetric PSD matrix."""
    arr = float_array(weight, "rate_cost weight", "numbers")
    if arr.ndim == 2 and arr.shape != (1, 1):
        R = numeric_matrix(arr, (nu, nu), "rate_cost weight")
        if not np.allclose(R, R.T, rtol=0, atol=1e-12 * max(1.0, np.abs(R).max())):
            raise InvalidInputError("rate_cost: weight matrix expected symmetric")
    else:
        R = np.diag(numeric_vector(arr.reshape(-1) if arr.ndim else arr, nu,
                                   "rate_cost weight"))
    eig = np.linalg.eigvalsh(R) if nu else np.zeros(0)
    if eig.size and eig.min() < -1e-12 * max(1.0, float(np.abs(eig).max())):
        raise InvalidInputError(f"rate_cost: weight expected positive semi-definite, got "
                                f"eigenvalue {eig.min():g}")
    return R


def rate_limits(max_rate: Any, min_rate: Any, nu: int) -> tuple[np.ndarray, np.ndarray]:
    """(max_rate, min_rate) as (nu,) each in u per s; min_rate defaults to -max_rate."""
    hi = vector(max_rate, nu, "rate_bounds max_rate")
    lo = -hi if min_rate is None else vector(min_rate, nu, "rate_bounds min_rate")
    bad = np.flatnonzero(lo > hi)
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(f"rate_bounds: min_rate[{i}] = {lo[i]} > max_rate[{i}] = "
                                f"{hi[i]} (units of u per s)")
    return hi, lo


def declare(ocp: Any, *, weight: Any = None, max_rate: Any = None, min_rate: Any = None,
            u_prev: Any = None) -> None:
    """Add the rate cost (``weight``) or the rate limits (``max_rate``) to ``ocp.rate``,
    creating the u_prev parameter on first use; ``u_prev`` (nu,) sets it."""
    nu = ocp.nu
    current: RateTerms = ocp.rate if ocp.rate is not None else RateTerms(
        param=_free_name("u_prev", ocp.params))
    if current.param not in ocp.params:
        ocp.parameter(current.param, nu, np.zeros(nu))
    if u_prev is not None:
        ocp.set_parameter(current.param, numeric_vector(u_prev, nu, "u_prev"))
    changes: dict[str, Any] = {"first": u_prev is not None or current.first}
    if weight is not None:
        changes["weight"] = rate_weight(weight, nu)
    if max_rate is not None:
        changes["max_rate"], changes["min_rate"] = rate_limits(max_rate, min_rate, nu)
    ocp.rate = dataclasses.replace(current, **changes)


def node_sums(ocp: Any) -> str:
    """What in ``ocp`` is summed over the grid nodes (so changes meaning with N): "" if
    nothing, else e.g. "stage costs, rate costs"."""
    parts = []
    if ocp.stage_terms:
        parts.append("stage costs")
    if ocp.rate is not None and ocp.rate.has_cost:
        parts.append("rate costs")
    if any(c.soft is not None for c in ocp.path):
        parts.append("soft path constraints' slacks")
    return ", ".join(parts)


def _free_name(name: str, taken: Any) -> str:
    while name in taken:
        name = f"rate_{name}"
    return name


def rate_checks(traj: Any, bound_tol: float) -> list[BoundCheck]:
    """Validation of the applied control's rate against ``traj.rate_limits``: the jump
    u_k - u_{k-1} of held controls at t_k, or the slope of piecewise-linear ones over
    [t_k, t_k+1], divided by the interval h_k (u_0 - u_prev at t_0 when u_prev is known).
    ``BoundCheck``s of kind ``"control rate"`` (units of u per s), violation allowed
    bound_tol max(1, |bound|)."""
    limits = getattr(traj, "rate_limits", None)
    if limits is None:
        return []
    lo, hi, u_prev = limits
    u, t = np.asarray(traj.u, dtype=float), np.asarray(traj.t, dtype=float)
    h = np.diff(t)
    if traj.controls_on_nodes:
        rates, times = np.diff(u, axis=0) / h[:, None], t[:-1]
    else:
        rates, times = np.diff(u, axis=0) / h[1:, None], t[1:-1]
    if u_prev is not None:
        rates = np.vstack([(u[0] - np.asarray(u_prev, dtype=float)) / h[0], rates])
        times = np.concatenate([t[:1], times])
    checks = []
    for j, name in enumerate(traj.control_names):
        for side, bound in (("lb", lo[j]), ("ub", hi[j])):
            if not np.isfinite(bound) or not rates.shape[0]:
                continue
            excess = rates[:, j] - bound if side == "ub" else bound - rates[:, j]
            i = int(np.argmax(excess))
            violation = max(0.0, float(excess[i]))
            allowed = bound_tol * max(1.0, abs(float(bound)))
            checks.append(BoundCheck(
                name=f"d{name}/dt {'>=' if side == 'lb' else '<='} {bound:g}",
                kind="control rate", bound=float(bound), violation=violation,
                t_worst=float(times[i]), allowed=allowed, violation_sim=float("nan"),
                ok=bool(violation <= allowed)))
    return checks
