"""Rotation matrices, Euler angles and rotation vectors, with their rate maps E.

Conventions (frames, sequences, singular sets): ``models.spatial``. Numbers in, numpy out;
CasADi symbols in, symbols out.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from models._checks import (
    is_symbolic,
)
from models._spatial_core import (
    _AXIS,
    _SMALL,
    _ca,
    _col,
    _dot3,
    _eye,
    _frame,
    _inv3,
    _mat,
    _mat_in,
    _mm,
    _refuse_singular,
    _rotation_in,
    _scalar_in,
    _seq,
    _vec_in,
)
from models.errors import (
    InvalidInputError,
)
from models.quaternions import (
    matrix_to_quat,
    quat_to_rotvec,
)


# ---------------------------------------------------------------------------- elementary
def skew(v: Any) -> Any:
    """Skew-symmetric matrix [v]x (3x3) with [v]x w = v x w; v has 3 entries."""
    v, sym = _vec_in(v, 3, "v")
    return _mat([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]], sym)


def unskew(s: Any) -> Any:
    """The vector v (3,) of a skew matrix [v]x (3x3); of a general matrix, that of its
    skew-symmetric part (S - Sᵀ)/2."""
    s, sym = _mat_in(s, (3, 3), "S")
    return _col([(s[2, 1] - s[1, 2]) / 2, (s[0, 2] - s[2, 0]) / 2, (s[1, 0] - s[0, 1]) / 2],
                sym)


vee = unskew


def rot_x(angle: Any) -> Any:
    """Elementary rotation about x by ``angle`` rad (3x3)."""
    angle, sym = _scalar_in(angle, "angle")
    lib = ca if sym else np
    c, s = lib.cos(angle), lib.sin(angle)
    return _mat([[1, 0, 0], [0, c, -s], [0, s, c]], sym)


def rot_y(angle: Any) -> Any:
    """Elementary rotation about y by ``angle`` rad (3x3)."""
    angle, sym = _scalar_in(angle, "angle")
    lib = ca if sym else np
    c, s = lib.cos(angle), lib.sin(angle)
    return _mat([[c, 0, s], [0, 1, 0], [-s, 0, c]], sym)


def rot_z(angle: Any) -> Any:
    """Elementary rotation about z by ``angle`` rad (3x3)."""
    angle, sym = _scalar_in(angle, "angle")
    lib = ca if sym else np
    c, s = lib.cos(angle), lib.sin(angle)
    return _mat([[c, -s, 0], [s, c, 0], [0, 0, 1]], sym)


_ROT = {"x": rot_x, "y": rot_y, "z": rot_z}


def rot_axis(axis: Any, angle: Any) -> Any:
    """Rotation by ``angle`` rad about ``axis`` (3,; normalised here), Rodrigues' formula:
    C = I + sin θ [n]x + (1 - cos θ) [n]x²."""
    axis, s1 = _vec_in(axis, 3, "axis")
    angle, s2 = _scalar_in(angle, "angle")
    sym = s1 or s2
    if sym:
        n = _ca(axis) / ca.norm_2(_ca(axis))
        k = _ca(skew(n))
        return ca.DM.eye(3) + ca.sin(angle) * k + (1 - ca.cos(angle)) * ca.mtimes(k, k)
    norm = float(np.linalg.norm(axis))
    if norm == 0.0:
        raise InvalidInputError("axis: expected a non-zero vector, got (0, 0, 0)")
    k = skew(axis / norm)
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


# ---------------------------------------------------------------------------- Euler angles
def euler_to_matrix(angles: Any, seq: str) -> Any:
    """Rotation matrix (3x3) of intrinsic Euler ``angles`` (a, b, c) rad for ``seq``:
    C = C_{seq[0]}(a) C_{seq[1]}(b) C_{seq[2]}(c)."""
    seq = _seq(seq)
    a, sym = _vec_in(angles, 3, "angles")
    c1, c2, c3 = (_ROT[ax](a[i]) for i, ax in enumerate(seq))
    return _mm(_mm(c1, c2, sym), c3, sym)


def _axis_angle_of(m: np.ndarray, axis: int) -> float:
    """Angle of a numeric elementary rotation matrix about coordinate ``axis``."""
    i, j = (axis + 1) % 3, (axis + 2) % 3
    return float(np.arctan2(m[j, i], m[i, i]))


def matrix_to_euler(c: Any, seq: str) -> Any:
    """Intrinsic Euler angles (3,) rad of a rotation matrix, formulas of Hutter 2018.

    The middle angle b is in [0, π] (``"zyz"``, ``"zxz"``) or [-π/2, π/2] (``"zyx"``,
    ``"xyz"``); a and c in (-π, π]. For numbers c is recomputed from C_2(b)ᵀ C_1(a)ᵀ C so
    that C is reproduced to rounding also near the singular set, where a = 0 is chosen
    (see module docstring); symbols use the plain formulas (atan2(0, 0) on the singular set).
    """
    seq = _seq(seq)
    c, sym = _rotation_in(c, "C")
    atan2 = ca.atan2 if sym else np.arctan2
    sqrt = ca.sqrt if sym else np.sqrt
    if seq == "zyz":
        s = sqrt(c[0, 2] ** 2 + c[1, 2] ** 2)
        a, b, g = atan2(c[1, 2], c[0, 2]), atan2(s, c[2, 2]), atan2(c[2, 1], -c[2, 0])
    elif seq == "zxz":
        s = sqrt(c[0, 2] ** 2 + c[1, 2] ** 2)
        a, b, g = atan2(c[0, 2], -c[1, 2]), atan2(s, c[2, 2]), atan2(c[2, 0], c[2, 1])
    elif seq == "zyx":
        s = sqrt(c[2, 1] ** 2 + c[2, 2] ** 2)
        a, b, g = atan2(c[1, 0], c[0, 0]), atan2(-c[2, 0], s), atan2(c[2, 1], c[2, 2])
    else:  # xyz
        s = sqrt(c[0, 0] ** 2 + c[0, 1] ** 2)
        a, b, g = atan2(-c[1, 2], c[2, 2]), atan2(c[0, 2], s), atan2(-c[0, 1], c[0, 0])
    if sym:
        return ca.vertcat(a, b, g)
    if s < 1e-15:
        a = 0.0  # singular: only a ± c is defined
    # c from C_2(b)ᵀ C_1(a)ᵀ C = C_3(c): consistent with a and b, so C is reproduced to
    # rounding also close to the singular set
    m = _ROT[seq[1]](b).T @ _ROT[seq[0]](a).T @ c
    g = _axis_angle_of(m, _AXIS[seq[2]])
    return np.array([a, b, g], dtype=float)


def euler_rate_matrix(angles: Any, seq: str, frame: str = "world") -> Any:
    """E (3x3) with ω = E(angles) · angles_dot, ω in the world (default) or body frame.

    World frame, C = C_1(a) C_2(b) C_3(c): E = [e_1, C_1(a) e_2, C_1(a) C_2(b) e_3].
    Singular (det E = 0) on the singular set of the sequence.
    """
    seq = _seq(seq)
    frame = _frame(frame)
    a, sym = _vec_in(angles, 3, "angles")
    eye = _eye(sym)
    c1 = _ROT[seq[0]](a[0])
    c12 = _mm(c1, _ROT[seq[1]](a[1]), sym)
    cols = [eye[:, _AXIS[seq[0]]], _mm(c1, eye[:, _AXIS[seq[1]]], sym),
            _mm(c12, eye[:, _AXIS[seq[2]]], sym)]
    e = ca.horzcat(*cols) if sym else np.column_stack(cols)
    if frame == "body":
        e = _mm(euler_to_matrix(a, seq).T, e, sym)
    return e


def euler_rate_matrix_inverse(angles: Any, seq: str, frame: str = "world") -> Any:
    """E⁻¹ (3x3) with angles_dot = E⁻¹ ω (see ``euler_rate_matrix``); undefined on the
    singular set."""
    e = euler_rate_matrix(angles, seq, frame)
    return _inv3(e, is_symbolic(e))


# ---------------------------------------------------------------------------- rotation vector
def _rodrigues_coeffs(t2: Any, sym: bool) -> tuple[Any, Any]:
    """sin θ / θ and (1 - cos θ) / θ² from θ² with a Taylor branch at small θ."""
    small = _SMALL ** 2
    s_series = 1 - t2 / 6 + t2 ** 2 / 120
    c_series = 0.5 - t2 / 24 + t2 ** 2 / 720
    if sym:
        ts = ca.sqrt(ca.if_else(t2 < small, 1, t2))
        return (ca.if_else(t2 < small, s_series, ca.sin(ts) / ts),
                ca.if_else(t2 < small, c_series, (1 - ca.cos(ts)) / ts ** 2))
    if t2 < small:
        return s_series, c_series
    t = np.sqrt(t2)
    return np.sin(t) / t, (1 - np.cos(t)) / t2


def rotvec_to_matrix(phi: Any) -> Any:
    """Exponential map: C = exp([φ]x) (3x3) of a rotation vector φ (3,) rad."""
    phi, sym = _vec_in(phi, 3, "phi")
    k = skew(phi)
    a, b = _rodrigues_coeffs(_dot3(phi, phi), sym)
    return _eye(sym) + a * k + b * _mm(k, k, sym)


def matrix_to_rotvec(c: Any) -> Any:
    """Logarithm map: the rotation vector φ (3,) with |φ| in [0, π] of a rotation matrix.

    Computed through the Shepperd quaternion (``matrix_to_quat``) and 2·atan2(|v|, w), which
    is accurate near 0 and near π; at exactly π the sign of φ is arbitrary.
    """
    return quat_to_rotvec(matrix_to_quat(c))


def angle_axis_to_matrix(angle: Any, axis: Any) -> Any:
    """Rotation matrix (3x3) of ``angle`` rad about ``axis`` (3,; normalised here)."""
    return rot_axis(axis, angle)


def matrix_to_angle_axis(c: Any) -> tuple[Any, Any]:
    """(angle in [0, π] rad, unit axis (3,)) of a rotation matrix; axis (1, 0, 0) at angle 0.

    Hutter 2018's θ = acos((tr C - 1)/2), n = vee(C - Cᵀ)/(2 sin θ), evaluated robustly
    through ``matrix_to_rotvec``.
    """
    phi = matrix_to_rotvec(c)
    sym = is_symbolic(phi)
    if sym:
        t2 = _dot3(phi, phi)
        t = ca.sqrt(ca.if_else(t2 < 1e-30, 1, t2))
        axis = ca.if_else(t2 < 1e-30, ca.DM([1, 0, 0]), phi / t)
        return ca.if_else(t2 < 1e-30, 0, t), axis
    t = float(np.linalg.norm(phi))
    if t < 1e-15:
        return 0.0, np.array([1.0, 0.0, 0.0])
    return t, phi / t


def rotvec_rate_matrix(phi: Any, frame: str = "world") -> Any:
    """E (3x3) with ω = E(φ) φ̇ for C = exp([φ]x).

    World frame (left Jacobian of SO(3)): E = I + (1 - cos θ)/θ² [φ]x + (θ - sin θ)/θ³ [φ]x²;
    body frame: Eᵀ (the same with -[φ]x). θ = |φ|.
    """
    frame = _frame(frame)
    phi, sym = _vec_in(phi, 3, "phi")
    k = skew(phi)
    t2 = _dot3(phi, phi)
    small = _SMALL ** 2
    a_ser = 0.5 - t2 / 24 + t2 ** 2 / 720
    b_ser = 1 / 6 - t2 / 120 + t2 ** 2 / 5040
    if sym:
        ts = ca.sqrt(ca.if_else(t2 < small, 1, t2))
        a = ca.if_else(t2 < small, a_ser, (1 - ca.cos(ts)) / ts ** 2)
        b = ca.if_else(t2 < small, b_ser, (ts - ca.sin(ts)) / ts ** 3)
    elif t2 < small:
        a, b = a_ser, b_ser
    else:
        t = np.sqrt(t2)
        a, b = (1 - np.cos(t)) / t2, (t - np.sin(t)) / t ** 3
    sign = 1 if frame == "world" else -1
    return _eye(sym) + sign * a * k + b * _mm(k, k, sym)


def rotvec_rate_matrix_inverse(phi: Any, frame: str = "world") -> Any:
    """E⁻¹ (3x3) with φ̇ = E⁻¹ ω (see ``rotvec_rate_matrix``):
    E⁻¹ = I ∓ ½[φ]x + (1/θ² - cot(θ/2)/(2θ)) [φ]x² (- for world, + for body); singular
    only at θ = 2π."""
    frame = _frame(frame)
    phi, sym = _vec_in(phi, 3, "phi")
    k = skew(phi)
    t2 = _dot3(phi, phi)
    small = _SMALL ** 2
    c_ser = 1 / 12 + t2 / 720 + t2 ** 2 / 30240
    if sym:
        ts = ca.sqrt(ca.if_else(t2 < small, 1, t2))
        c = ca.if_else(t2 < small, c_ser,
                       1 / ts ** 2 - ca.cos(ts / 2) / (2 * ts * ca.sin(ts / 2)))
    elif t2 < small:
        c = c_ser
    else:
        t = np.sqrt(t2)
        _refuse_singular(np.sin(t / 2), sym, "the rotation-vector E inverse (|phi| = 2 pi k)")
        c = 1 / t2 - np.cos(t / 2) / (2 * t * np.sin(t / 2))
    sign = -1 if frame == "world" else 1
    return _eye(sym) + sign * 0.5 * k + c * _mm(k, k, sym)



# ---------------------------------------------------------------------------- errors
def rotation_error(c_desired: Any, c: Any) -> Any:
    """Rotation vector Δφ (3,) of C_desired Cᵀ, in the world frame (Hutter 2018's iterative-IK
    orientation error, zero when C = C_desired): C_desired = exp([Δφ]x) C."""
    cd, s1 = _mat_in(c_desired, (3, 3), "C_desired")
    cc, s2 = _mat_in(c, (3, 3), "C")
    return matrix_to_rotvec(_mm(cd, cc.T, s1 or s2))
