"""The cart-pole of Kelly (2017) as a ``Model``.

A cart of mass m1 moves on a horizontal track under a force u; a pole of length l with a
point mass m2 at its tip swings freely about a pin on the cart.

State x = (q1, q2, dq1, dq2): cart position q1 (m), pole angle q2 (rad; q2 = 0 hanging straight
down, q2 = π upright), and their rates. Control u: horizontal force on the cart (N).
Parameters p = (m1, m2, l, g):

    ddq1 = ( l m2 sin(q2) dq2² + u + m2 g cos(q2) sin(q2) ) / ( m1 + m2 (1 - cos² q2) )
    ddq2 = -( l m2 cos(q2) sin(q2) dq2² + u cos(q2) + (m1 + m2) g sin(q2) )
           / ( l m1 + l m2 (1 - cos² q2) )

Nominal values (Kelly 2017, Appendix E; the benchmark problems P1/P2 of
benchmarks/PROBLEMS.md): m1 = 1.0 kg, m2 = 0.3 kg, l = 0.5 m, g = 9.81 m/s²;
bounds |u| <= 20 N and |q1| <= 2 m (the track).

Reference: M. Kelly, "An Introduction to Trajectory Optimization: How to Do Your Own Direct
Collocation", SIAM Review 59(4), 2017, Appendix E (eq. E.1, E.2).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from models._checks import numeric_vector
from models.errors import InvalidInputError
from models.model import Model

__all__ = ["CARTPOLE_KELLY", "D_MAX", "U_MAX", "cartpole", "cartpole_energy", "cartpole_rhs"]

CARTPOLE_KELLY: dict[str, float] = {"m1": 1.0, "m2": 0.3, "l": 0.5, "g": 9.81}
"""Kelly (2017) Appendix E: cart mass m1 (kg), pole point mass m2 (kg), pole length l (m),
gravity g (m/s²)."""

U_MAX = 20.0
"""Force bound |u| <= U_MAX, N (Kelly 2017, Appendix E)."""

D_MAX = 2.0
"""Track bound |q1| <= D_MAX, m (Kelly 2017, Appendix E)."""

_PARAMS = ("m1", "m2", "l", "g")
_PARAM_UNITS = ("kg", "kg", "m", "m/s^2")


def _positive(value: float, what: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{what}: expected a positive number, got {value!r}") from exc
    if not (np.isfinite(v) and v > 0):
        raise InvalidInputError(f"{what}: expected a positive finite number, got {value!r}")
    return v


def cartpole(*, m1: float = CARTPOLE_KELLY["m1"], m2: float = CARTPOLE_KELLY["m2"],
             l: float = CARTPOLE_KELLY["l"], g: float = CARTPOLE_KELLY["g"],  # noqa: E741
             u_max: float = U_MAX, d_max: float = D_MAX) -> Model:
    """The Kelly (2017) cart-pole ``Model``: x = (q1, q2, dq1, dq2), u = (F,), p = (m1, m2, l, g).

    Args:
        m1, m2, l, g: nominal parameters (kg, kg, m, m/s²); they stay model parameters, so
            ``model.with_parameters`` or a free parameter of an OCP can change them.
        u_max: force bound (N), |u| <= u_max.
        d_max: track bound (m), |q1| <= d_max; ``np.inf`` for an unbounded track.
    Returns:
        the ``Model`` (``meta["xy"]`` is not set: the cart moves on a line).
    """
    pn = [_positive(m1, "m1"), _positive(m2, "m2"), _positive(l, "l"), _positive(g, "g")]
    umax = _positive(u_max, "u_max")
    dmax = _positive(d_max, "d_max") if np.isfinite(d_max) else np.inf
    x = ca.SX.sym("x", 4)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", 4)
    xdot = cartpole_rhs(x, u, p)
    return Model.from_expressions(
        "cartpole", x, u, xdot, p,
        state_names=("q1", "q2", "dq1", "dq2"), control_names=("F",),
        param_names=_PARAMS, state_units=("m", "rad", "m/s", "rad/s"), control_units=("N",),
        param_units=_PARAM_UNITS,
        x_lb=[-dmax, -np.inf, -np.inf, -np.inf], x_ub=[dmax, np.inf, np.inf, np.inf],
        u_lb=[-umax], u_ub=[umax], p_nominal=pn,
        meta={"source": "Kelly 2017, SIAM Review 59(4), Appendix E", "pole_angle": 1})


def cartpole_rhs(x: Any, u: Any, p: Any = None) -> Any:
    """ẋ of the cart-pole, (4,) from x (4,), u (1,), p = (m1, m2, l, g) (default nominal).

    Numbers in, numpy out; CasADi symbols in, symbols out.
    """
    symbolic = any(isinstance(v, (ca.SX, ca.MX)) for v in (x, u, p))
    if p is None:
        p = [CARTPOLE_KELLY[k] for k in _PARAMS]
    if not symbolic:
        x = numeric_vector(x, 4, "cartpole_rhs: x")
        u = numeric_vector(u, 1, "cartpole_rhs: u")
        p = numeric_vector(p, 4, "cartpole_rhs: p")
        if p[2] <= 0 or p[0] <= 0 or p[1] < 0:
            raise InvalidInputError(f"cartpole_rhs: expected m1 > 0, m2 >= 0, l > 0, got "
                                    f"p = {p.tolist()}")
    m1, m2, length, g = p[0], p[1], p[2], p[3]
    q2, dq1, dq2 = x[1], x[2], x[3]
    uu = u[0]
    s = ca.sin(q2) if symbolic else np.sin(q2)
    c = ca.cos(q2) if symbolic else np.cos(q2)
    ddq1 = (length * m2 * s * dq2 ** 2 + uu + m2 * g * c * s) / (m1 + m2 * (1 - c ** 2))
    ddq2 = -(length * m2 * c * s * dq2 ** 2 + uu * c + (m1 + m2) * g * s) / (
        length * m1 + length * m2 * (1 - c ** 2))
    if symbolic:
        return ca.vertcat(dq1, dq2, ddq1, ddq2)
    return np.array([dq1, dq2, ddq1, ddq2], dtype=float)


def cartpole_energy(x: Any, p: Any = None) -> Any:
    """Total mechanical energy (J) of the cart-pole at state x (4,) or states (K, 4).

    Pole tip at (q1 + l sin q2, -l cos q2); zero potential at the pivot height. Numbers in,
    numpy out (scalar or (K,)); symbols in, symbols out.
    """
    pv = [CARTPOLE_KELLY[k] for k in _PARAMS] if p is None else p
    m1, m2, length, g = pv[0], pv[1], pv[2], pv[3]
    q2: Any
    dq1: Any
    dq2: Any
    s: Any
    c: Any
    if isinstance(x, (ca.SX, ca.MX)):
        q2, dq1, dq2 = x[1], x[2], x[3]
        s, c = ca.sin(q2), ca.cos(q2)
    else:
        xa = np.asarray(x, dtype=float)
        if xa.shape[-1] != 4:
            raise InvalidInputError(f"cartpole_energy: expected x (4,) or (K, 4), got {xa.shape}")
        q2, dq1, dq2 = xa[..., 1], xa[..., 2], xa[..., 3]
        s, c = np.sin(q2), np.cos(q2)
    vx = dq1 + length * c * dq2
    vy = length * s * dq2
    kinetic = 0.5 * m1 * dq1 ** 2 + 0.5 * m2 * (vx ** 2 + vy ** 2)
    return kinetic - m2 * g * length * c
