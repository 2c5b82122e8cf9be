"""Rolling without slipping for wheeled models: J_c(q) q̇ = 0 built from wheel-centre
geometry by differentiation (the derivation is in ``models.wheeled``), and its checks."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from models._checks import column, is_symbolic, time_major, to_output
from models.errors import DimensionError, InvalidInputError
from models.model import Model


# ====================================================================== rolling constraints
@dataclass(frozen=True)
class RollingConstraints:
    """The rolling-without-slipping constraints J_c(q) q̇ = 0 of a wheeled model.

    Attributes:
        coord_names: names of the generalised coordinates q (configuration, then the spin
            angles of the wheels whose spin rate is known).
        row_names: one name per constraint row (``"<wheel>.roll"``, ``"<wheel>.slip"``).
        config: Function ``(x, u, p) -> q_config`` (the configuration part of q).
        jacobian: Function ``(x, u, p) -> J_c`` of shape (rows, nq).
        qdot: Function ``(x, u, p) -> q̇`` (nq): configuration rates from the model's
            velocities, wheel spin rates from the controls or states.
        n_config: number of configuration coordinates (the first entries of q).
    """

    coord_names: tuple[str, ...]
    row_names: tuple[str, ...]
    config: ca.Function
    jacobian: ca.Function
    qdot: ca.Function
    n_config: int


@dataclass(frozen=True)
class _Wheel:
    name: str
    center: Callable[[Any], Any]     # q_config (SX) -> (2,) wheel centre in W
    heading: Callable[[Any], Any]    # q_config (SX) -> rolling-direction angle in W
    radius: Any                      # SX or float, m
    spin: Any = None                 # SX expression of the spin rate (rad/s) or None (passive)
    gamma: float | None = None       # roller angle (rad) for a Swedish wheel


def _build_rolling(cfg: Any, cfg_names: Sequence[str], cfg_rate: Any, wheels: Sequence[_Wheel],
                   x: Any, u: Any, p: Any) -> RollingConstraints:
    """Assemble J_c from wheel-centre geometry by differentiation (see module docstring)."""
    nc = len(cfg_names)
    qs = ca.SX.sym("q", nc)
    spinning = [w for w in wheels if w.spin is not None]
    nq = nc + len(spinning)
    rows: list[Any] = []
    names: list[str] = []
    k = 0
    for w in wheels:
        jc = ca.jacobian(w.center(qs), qs)  # (2, nc)
        h = w.heading(qs)
        d = ca.horzcat(ca.cos(h), ca.sin(h))
        n = ca.horzcat(-ca.sin(h), ca.cos(h))
        spin_col = ca.SX.zeros(1, nq - nc)
        if w.spin is not None:
            spin_col[0, k] = -w.radius * (1.0 if w.gamma is None else np.cos(w.gamma))
            k += 1
        if w.gamma is not None:
            a = ca.horzcat(ca.cos(h + w.gamma), ca.sin(h + w.gamma))
            rows.append(ca.horzcat(a @ jc, spin_col))
            names.append(f"{w.name}.roll")
            continue
        if w.spin is not None:
            rows.append(ca.horzcat(d @ jc, spin_col))
            names.append(f"{w.name}.roll")
        rows.append(ca.horzcat(n @ jc, ca.SX.zeros(1, nq - nc)))
        names.append(f"{w.name}.slip")
    jac = ca.substitute(ca.vertcat(*rows), qs, cfg)
    spins = [w.spin for w in spinning]
    qdot = ca.vertcat(cfg_rate, *spins)
    coord_names = tuple(cfg_names) + tuple(f"phi_{w.name}" for w in spinning)
    return RollingConstraints(
        coord_names=coord_names,
        row_names=tuple(names),
        config=ca.Function("rolling_config", [x, u, p], [cfg], ["x", "u", "p"], ["q"]),
        jacobian=ca.Function("rolling_jacobian", [x, u, p], [jac], ["x", "u", "p"], ["J_c"]),
        qdot=ca.Function("rolling_qdot", [x, u, p], [qdot], ["x", "u", "p"], ["qdot"]),
        n_config=nc,
    )


def rolling_constraints(model: Model) -> RollingConstraints:
    """The ``RollingConstraints`` of a wheeled model built by this module."""
    rc = model.meta.get("rolling") if isinstance(model, Model) else None
    if not isinstance(rc, RollingConstraints):
        raise InvalidInputError(
            f"expected a wheeled Model from models.wheeled (meta['rolling']), got "
            f"{getattr(model, 'name', type(model).__name__)!r}")
    return rc


def contact_jacobian(model: Model, x: Any, u: Any, p: Any = None) -> Any:
    """Contact Jacobian J_c(q) (rows, nq) at state x (nx) and control u (nu)."""
    rc = rolling_constraints(model)
    sym = is_symbolic(x, u, p)
    out = rc.jacobian(column(x, model.nx, "x"), column(u, model.nu, "u"), model.params(p))
    return out if sym else np.array(ca.DM(out).full())


def rolling_residual(model: Model, x: Any, u: Any, p: Any = None) -> Any:
    """J_c(q) q̇ (rows,) in m/s: the contact-point velocities that should vanish."""
    rc = rolling_constraints(model)
    xc, uc, pc = column(x, model.nx, "x"), column(u, model.nu, "u"), model.params(p)
    return to_output(rc.jacobian(xc, uc, pc) @ rc.qdot(xc, uc, pc), is_symbolic(x, u, p))


def check_rolling(model: Model, states: Any, controls: Any, *, p: Any = None,
                  t: Any = None) -> float:
    """Worst rolling-constraint violation max_k ||J_c(q_k) q̇_k||_∞ (m/s) along a trajectory.

    Args:
        model: a wheeled model of this module.
        states: (K, nx) time-major states.
        controls: (K, nu) controls at the same times, or (K-1, nu) held on each interval
            (then each interval is checked at both of its ends with its control).
        p: parameters (default: nominal).
        t: optional times (K,) s. If given, the configuration rates are taken from the
            trajectory itself (second-order finite differences of q_config), so a trajectory
            from any source (a plant model, logged data) is checked against the wheel
            geometry; otherwise they come from the model's velocities. With ``t`` the
            controls must have K rows.
    """
    rc = rolling_constraints(model)
    xs = time_major(states, model.nx, "states")
    us = time_major(controls, model.nu, "controls")
    k = xs.shape[0]
    pv = model.params(p)
    if t is not None:
        tg = np.asarray(t, dtype=float).reshape(-1)
        if tg.shape != (k,) or k < 3 or not np.all(np.diff(tg) > 0):
            raise DimensionError(f"t: expected {k} >= 3 increasing times, got shape {tg.shape}")
        if us.shape[0] != k:
            raise DimensionError(f"controls: expected {k} rows with t given, got {us.shape[0]}")
        cfg = np.array(rc.config.map(k)(xs.T, us.T, pv).full()).T
        rates = np.gradient(cfg, tg, axis=0, edge_order=2)
        qd = np.array(rc.qdot.map(k)(xs.T, us.T, pv).full()).T
        qd[:, :rc.n_config] = rates
        jacs = np.array(rc.jacobian.map(k)(xs.T, us.T, pv).full())
        m = len(rc.row_names)
        res = np.einsum("rkq,kq->kr", jacs.reshape(m, k, -1), qd)
        return float(np.max(np.abs(res))) if res.size else 0.0
    if us.shape[0] == k:
        pairs = [(xs, us)]
    elif us.shape[0] == k - 1:
        pairs = [(xs[:-1], us), (xs[1:], us)]
    else:
        raise DimensionError(f"controls: expected {k} or {k - 1} rows, got {us.shape[0]}")
    res_map = _residual_function(rc, model)
    worst = 0.0
    for xa, ua in pairs:
        res = np.array(res_map.map(xa.shape[0])(xa.T, ua.T, pv).full())
        if res.size:
            worst = max(worst, float(np.max(np.abs(res))))
    return worst


def _residual_function(rc: RollingConstraints, model: Model) -> ca.Function:
    x, u, p = model.symbols()
    return ca.Function("rolling_residual", [x, u, p], [rc.jacobian(x, u, p) @ rc.qdot(x, u, p)])


# ====================================================================== helpers
def _planar(x: Any) -> tuple[Any, Any, Any]:
    return x[0], x[1], x[2]


def _offset(q: Any, bx: Any, by: Any, heading_index: int = 2) -> Any:
    """World position of the body point (bx, by) of the body whose pose is q[0:2], q[h]."""
    th = q[heading_index]
    return ca.vertcat(q[0] + ca.cos(th) * bx - ca.sin(th) * by,
                      q[1] + ca.sin(th) * bx + ca.cos(th) * by)


_POSE_UNITS = ("m", "m", "rad")
