"""Unit quaternions (w, x, y, z), Hamilton product: algebra, conversions, kinematics.

Conventions: ``models.spatial``. Numbers in, numpy out; CasADi symbols in, symbols out.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from models._checks import (
    is_symbolic,
)
from models._spatial_core import (
    _SMALL,
    _col,
    _cross_list,
    _dot3,
    _frame,
    _mat,
    _mm,
    _rotation_in,
    _vec_in,
)
from models.errors import (
    InvalidInputError,
)

# ---------------------------------------------------------------------------- quaternions
_ZERO_NORM = 1e-12
"""A quaternion whose norm is below this has no rotation: refused."""


def _rotation_quat(q: Any) -> tuple[Any, bool]:
    """(q, symbolic) like ``_vec_in``; a numeric q of norm (almost) 0 is refused."""
    q, sym = _vec_in(q, 4, "q")
    if not sym and float(np.linalg.norm(q)) < _ZERO_NORM:
        raise InvalidInputError(f"q: expected a non-zero (unit) quaternion, got {q.tolist()}: "
                                "a quaternion of norm 0 describes no rotation")
    return q, sym


def quat_multiply(q: Any, p: Any) -> Any:
    """Hamilton product q ⊗ p (4,) of quaternions (w, x, y, z); C(q ⊗ p) = C(q) C(p)."""
    q, s1 = _vec_in(q, 4, "q")
    p, s2 = _vec_in(p, 4, "p")
    w1, x1, y1, z1 = q[0], q[1], q[2], q[3]
    w2, x2, y2, z2 = p[0], p[1], p[2], p[3]
    return _col([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                 w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                 w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                 w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], s1 or s2)


def quat_conjugate(q: Any) -> Any:
    """Conjugate (w, -x, -y, -z) (4,)."""
    q, sym = _vec_in(q, 4, "q")
    return _col([q[0], -q[1], -q[2], -q[3]], sym)


def quat_inverse(q: Any) -> Any:
    """Inverse q* / |q|² (4,); equals the conjugate for unit quaternions."""
    q, sym = _rotation_quat(q)
    n2 = q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2
    return quat_conjugate(q) / n2


def quat_normalize(q: Any) -> Any:
    """q / |q| (4,)."""
    q, sym = _vec_in(q, 4, "q")
    if sym:
        return q / ca.norm_2(q)
    n = float(np.linalg.norm(q))
    if n == 0.0:
        raise InvalidInputError("q: expected a non-zero quaternion, got (0, 0, 0, 0)")
    return q / n


def quat_to_matrix(q: Any) -> Any:
    """Rotation matrix (3x3) of a unit quaternion (w, x, y, z)."""
    q, sym = _rotation_quat(q)
    w, x, y, z = q[0], q[1], q[2], q[3]
    return _mat([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                 [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                 [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]], sym)


def _shepperd_branch(c: Any, k: int, sqrt: Any) -> list[Any]:
    """Shepperd candidate (w, x, y, z) pivoting on component k (0: w, 1: x, 2: y, 3: z)."""
    d21, d02, d10 = c[2, 1] - c[1, 2], c[0, 2] - c[2, 0], c[1, 0] - c[0, 1]
    s01, s02, s12 = c[0, 1] + c[1, 0], c[0, 2] + c[2, 0], c[1, 2] + c[2, 1]
    signs = [(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)][k]
    p = 0.5 * sqrt(1 + signs[0] * c[0, 0] + signs[1] * c[1, 1] + signs[2] * c[2, 2])
    f = 4 * p
    return [[p, d21 / f, d02 / f, d10 / f],
            [d21 / f, p, s01 / f, s02 / f],
            [d02 / f, s01 / f, p, s12 / f],
            [d10 / f, s02 / f, s12 / f, p]][k]


def matrix_to_quat(c: Any) -> Any:
    """Unit quaternion (w, x, y, z) (4,) of a rotation matrix, with w >= 0.

    Shepperd's method: pivot on the largest of (tr C, c11, c22, c33), which keeps the
    square root argument >= 1 and the division well conditioned for every rotation. For
    symbols the same selection is written with ``casadi.if_else`` (all four candidates are
    built with their square-root arguments clipped at 1e-12, the pivot selects one), then
    the sign is flipped to w >= 0: exact for every rotation, smooth except where the
    pivot or the sign of w changes.
    """
    c, sym = _rotation_in(c, "C")
    tr = c[0, 0] + c[1, 1] + c[2, 2]
    if sym:
        cands = [ca.vertcat(*_shepperd_branch(c, k, lambda a: ca.sqrt(ca.fmax(a, 1e-12))))
                 for k in range(4)]
        d0, d1, d2 = c[0, 0], c[1, 1], c[2, 2]
        q = ca.if_else(tr >= ca.fmax(d0, ca.fmax(d1, d2)), cands[0],
                       ca.if_else(ca.logic_and(d0 >= d1, d0 >= d2), cands[1],
                                  ca.if_else(d1 >= d2, cands[2], cands[3])))
        return ca.if_else(q[0] < 0, -q, q)
    pivots = [tr, c[0, 0], c[1, 1], c[2, 2]]
    k = int(np.argmax(pivots))
    q = np.array(_shepperd_branch(c, k, np.sqrt), dtype=float)
    q = q / np.linalg.norm(q)
    return -q if q[0] < 0 else q


def quat_from_rotvec(phi: Any) -> Any:
    """Unit quaternion (cos(θ/2), sin(θ/2) n) (4,) of a rotation vector φ = θ n (3,) rad."""
    phi, sym = _vec_in(phi, 3, "phi")
    t2 = _dot3(phi, phi)
    small = _SMALL ** 2
    w_ser = 1 - t2 / 8 + t2 ** 2 / 384
    s_ser = 0.5 - t2 / 48 + t2 ** 2 / 3840
    if sym:
        ts = ca.sqrt(ca.if_else(t2 < small, 1, t2))
        w = ca.if_else(t2 < small, w_ser, ca.cos(ts / 2))
        s = ca.if_else(t2 < small, s_ser, ca.sin(ts / 2) / ts)
    elif t2 < small:
        w, s = w_ser, s_ser
    else:
        t = np.sqrt(t2)
        w, s = np.cos(t / 2), np.sin(t / 2) / t
    return _col([w, s * phi[0], s * phi[1], s * phi[2]], sym)


def quat_to_rotvec(q: Any) -> Any:
    """Rotation vector φ (3,) with |φ| in [0, π] of a unit quaternion (q and -q agree):
    φ = 2 atan2(|v|, |w|) sign(w) v / |v|."""
    q, sym = _rotation_quat(q)
    w, v = q[0], [q[1], q[2], q[3]]
    n2 = v[0] ** 2 + v[1] ** 2 + v[2] ** 2
    small = 1e-16
    if sym:
        sgn = ca.if_else(w < 0, -1, 1)
        wa = sgn * w
        ns = ca.sqrt(ca.if_else(n2 < small, 1, n2))
        r2 = n2 / wa ** 2
        ser = 2 / wa * (1 - r2 / 3 + r2 ** 2 / 5)
        f = sgn * ca.if_else(n2 < small, ser, 2 * ca.atan2(ns, wa) / ns)
    else:
        sgn = -1.0 if w < 0 else 1.0
        wa = sgn * w
        if n2 < small:
            r2 = n2 / wa ** 2
            f = sgn * 2 / wa * (1 - r2 / 3 + r2 ** 2 / 5)
        else:
            ns = np.sqrt(n2)
            f = sgn * 2 * np.arctan2(ns, wa) / ns
    return _col([f * v[0], f * v[1], f * v[2]], sym)


def quat_rotate(q: Any, v: Any) -> Any:
    """C(q) v (3,) for a unit quaternion q and a vector v (3,), without forming C:
    v + 2w (u × v) + 2 u × (u × v), u the vector part."""
    q, s1 = _rotation_quat(q)
    v, s2 = _vec_in(v, 3, "v")
    sym = s1 or s2
    u = [q[1], q[2], q[3]]
    t = _cross_list(u, v)
    t = [2 * ti for ti in t]
    ut = _cross_list(u, t)
    return _col([v[i] + q[0] * t[i] + ut[i] for i in range(3)], sym)


def quat_rate_matrix(omega: Any, frame: str = "body") -> Any:
    """Ω(ω) (4x4) with q̇ = ½ Ω(ω) q.

    ``frame="body"``: q̇ = ½ q ⊗ (0, ω_B), Ω the right-multiplication matrix of (0, ω);
    ``frame="world"``: q̇ = ½ (0, ω_W) ⊗ q, Ω the left-multiplication matrix.
    """
    frame = _frame(frame)
    w, sym = _vec_in(omega, 3, "omega")
    x, y, z = w[0], w[1], w[2]
    if frame == "body":
        rows = [[0, -x, -y, -z], [x, 0, z, -y], [y, -z, 0, x], [z, y, -x, 0]]
    else:
        rows = [[0, -x, -y, -z], [x, 0, -z, y], [y, z, 0, -x], [z, -y, x, 0]]
    return _mat(rows, sym)


def quat_derivative(q: Any, omega: Any, frame: str = "body") -> Any:
    """q̇ (4,) of a unit quaternion rotating with angular velocity ω (3,) rad/s, given in
    the ``"body"`` or ``"world"`` frame (see ``quat_rate_matrix``)."""
    qv, s1 = _vec_in(q, 4, "q")
    om = quat_rate_matrix(omega, frame)
    sym = s1 or is_symbolic(om)
    return 0.5 * _mm(om, qv, sym)


def quat_angular_velocity(q: Any, q_dot: Any, frame: str = "body") -> Any:
    """ω (3,) from a unit quaternion and its rate (the inverse map of ``quat_derivative``):
    body: 2 vec(q* ⊗ q̇); world: 2 vec(q̇ ⊗ q*)."""
    frame = _frame(frame)
    qc = quat_conjugate(q)
    prod = quat_multiply(qc, q_dot) if frame == "body" else quat_multiply(q_dot, qc)
    return 2 * prod[1:4]
