"""Rotations, quaternions and homogeneous transforms for numpy arrays and CasADi SX/MX alike.

Conventions:

- A rotation matrix C_AB maps coordinates in frame B to frame A (ᴬr = C_AB ᴮr).
- Euler angles are *intrinsic* sequences as on the ETH "Robot Dynamics" summary sheet
  (Hutter 2018): for ``seq = "zyx"`` and ``angles = (a, b, c)``, C = C_z(a) C_y(b) C_x(c), i.e.
  rotate about z, then about the new y, then about the newest x. scipy's uppercase sequences
  (``Rotation.from_euler("ZYX", ...)``) are the same convention. Sequences: ``"zyz"``,
  ``"zxz"`` (proper Euler), ``"zyx"`` (Tait-Bryan yaw-pitch-roll), ``"xyz"`` (Cardan).
  Singular set: sin b = 0 (b = 0 or π) for the proper sequences, cos b = 0 (b = ±π/2) for
  the Tait-Bryan / Cardan sequences. There the first and third axes coincide, only their sum
  (or difference) is defined, and the rate maps E are not invertible.
- Quaternions are (w, x, y, z) with the Hamilton product; q ⊗ p corresponds to C(q) C(p).
  Functions returning quaternions from matrices or rotation vectors return w >= 0.
- A rotation vector φ = θ n (axis n, angle θ in [0, π]) has C = exp([φ]x).
- Angular velocity: ω (world frame) with [ω]x = Ċ Cᵀ; ω_body = Cᵀ ω_world.
- Twists and Jacobians stack linear over angular velocity.

Every function accepts numbers (numpy / lists / DM; numpy out, vectors as shape (n,),
matrices as (n, m)) or CasADi SX/MX symbols (symbols out, vectors as (n, 1) columns).
Wrong shapes raise ``DimensionError``; unknown sequence or frame names ``UnknownNameError``.
Expressions that are 0/0 at a point (rotation vectors near 0) switch to Taylor series there,
for numbers by a branch and for symbols by ``casadi.if_else``, so values and derivatives
stay finite.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from models._checks import is_symbolic, numeric_matrix, numeric_vector
from models.errors import DimensionError, InvalidInputError, UnknownNameError

EULER_SEQUENCES: tuple[str, ...] = ("zyz", "zxz", "zyx", "xyz")
"""Supported intrinsic Euler sequences."""

_AXIS = {"x": 0, "y": 1, "z": 2}
_SMALL = 1e-6
"""Below this angle (rad) the 0/0-type coefficients use their Taylor series."""


# ---------------------------------------------------------------------------- helpers
def _mat(rows: list[list[Any]], symbolic: bool) -> Any:
    if symbolic:
        return ca.vertcat(*[ca.horzcat(*r) for r in rows])
    return np.array(rows, dtype=float)


def _col(items: list[Any], symbolic: bool) -> Any:
    if symbolic:
        return ca.vertcat(*items)
    return np.array(items, dtype=float)


def _vec_in(v: Any, n: int, name: str) -> tuple[Any, bool]:
    """(vector, symbolic): a (n, 1) column for symbols, a finite (n,) array for numbers."""
    if is_symbolic(v):
        if v.shape == (1, n):
            v = v.T
        if v.shape != (n, 1):
            raise DimensionError(f"{name}: expected a vector of {n} entries, got shape {v.shape}")
        return v, True
    if isinstance(v, ca.DM):
        v = np.array(v.full())
    return numeric_vector(v, n, name), False


def _mat_in(m: Any, shape: tuple[int, int], name: str) -> tuple[Any, bool]:
    """(matrix, symbolic) of the given shape."""
    if is_symbolic(m):
        if m.shape != shape:
            raise DimensionError(f"{name}: expected shape {shape}, got {m.shape}")
        return m, True
    if isinstance(m, ca.DM):
        m = np.array(m.full())
    return numeric_matrix(m, shape, name), False


def _scalar_in(a: Any, name: str) -> tuple[Any, bool]:
    if is_symbolic(a):
        if a.numel() != 1:
            raise DimensionError(f"{name}: expected a scalar, got shape {a.shape}")
        return a, True
    if isinstance(a, ca.DM):
        a = np.array(a.full())
    return float(numeric_vector(a, 1, name)[0]), False


def _ca(x: Any) -> Any:
    """A CasADi operand (numpy arrays become DM)."""
    return ca.DM(x) if isinstance(x, np.ndarray) else x


def _mm(a: Any, b: Any, sym: bool) -> Any:
    """Matrix product of mixed numpy / CasADi operands."""
    if sym:
        return ca.mtimes(_ca(a), _ca(b))
    return np.asarray(a) @ np.asarray(b)


def _eye(sym: bool) -> Any:
    return ca.DM.eye(3) if sym else np.eye(3)


def _dot3(a: Any, b: Any) -> Any:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross_list(a: Any, b: Any) -> list[Any]:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _inv3(m: Any, sym: bool) -> Any:
    """Closed-form inverse of a 3x3 matrix (adjugate over determinant)."""
    if not sym:
        return np.linalg.inv(m)
    return ca.inv(m) if isinstance(m, ca.MX) else ca.solve(m, ca.SX.eye(3))


def _seq(seq: str) -> str:
    if not isinstance(seq, str) or seq.lower() not in EULER_SEQUENCES:
        raise UnknownNameError(f"seq: unknown Euler sequence {seq!r}; expected one of "
                               f"{list(EULER_SEQUENCES)} (intrinsic)")
    return seq.lower()


def _frame(frame: str) -> str:
    if frame not in ("world", "body"):
        raise UnknownNameError(f"frame: expected 'world' or 'body', got {frame!r}")
    return frame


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
    c, sym = _mat_in(c, (3, 3), "C")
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

    Seed 002's θ = acos((tr C - 1)/2), n = vee(C - Cᵀ)/(2 sin θ), evaluated robustly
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
        c = 1 / t2 - np.cos(t / 2) / (2 * t * np.sin(t / 2))
    sign = -1 if frame == "world" else 1
    return _eye(sym) + sign * 0.5 * k + c * _mm(k, k, sym)


# ---------------------------------------------------------------------------- quaternions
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
    q, sym = _vec_in(q, 4, "q")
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
    q, sym = _vec_in(q, 4, "q")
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
    c, sym = _mat_in(c, (3, 3), "C")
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
    q, sym = _vec_in(q, 4, "q")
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
    q, s1 = _vec_in(q, 4, "q")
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


# ---------------------------------------------------------------------------- transforms
def transform(rotation: Any = None, translation: Any = None) -> Any:
    """Homogeneous transform T = [[C, r], [0, 1]] (4x4) from C (3x3) and r (3,)."""
    sym = is_symbolic(rotation, translation)
    if sym:
        kind: Any = ca.MX if isinstance(rotation, ca.MX) or isinstance(translation, ca.MX) \
            else ca.SX
        c: Any
        r: Any
        if rotation is None:
            c = kind.eye(3)
        else:
            c = _ca(_mat_in(rotation, (3, 3), "rotation")[0])
        if translation is None:
            r = kind.zeros(3, 1)
        else:
            r = _ca(_vec_in(translation, 3, "translation")[0])
        return ca.vertcat(ca.horzcat(c, r), ca.horzcat(0, 0, 0, 1))
    t = np.eye(4)
    if rotation is not None:
        t[:3, :3] = _mat_in(rotation, (3, 3), "rotation")[0]
    if translation is not None:
        t[:3, 3] = _vec_in(translation, 3, "translation")[0]
    return t


def _t_in(t: Any, name: str = "T") -> tuple[Any, bool]:
    return _mat_in(t, (4, 4), name)


def transform_inverse(t: Any) -> Any:
    """Inverse of a homogeneous transform: [[Cᵀ, -Cᵀ r], [0, 1]] (4x4)."""
    t, sym = _t_in(t)
    c, r = t[:3, :3], t[:3, 3]
    return transform(c.T, -_mm(c.T, r, sym))


def compose(*transforms: Any) -> Any:
    """Product T_1 T_2 ... T_n (4x4) of homogeneous transforms (identity if none)."""
    sym = is_symbolic(*transforms)
    out: Any = ca.DM.eye(4) if sym else np.eye(4)
    for i, t in enumerate(transforms):
        t, _ = _t_in(t, f"transforms[{i}]")
        out = _mm(out, t, sym)
    return out


def transform_point(t: Any, point: Any) -> Any:
    """T applied to a point: C p + r (3,)."""
    t, s1 = _t_in(t)
    p, s2 = _vec_in(point, 3, "point")
    sym = s1 or s2
    out = _mm(t[:3, :3], p, sym) + (_ca(t[:3, 3]) if sym else t[:3, 3])
    return out


def adjoint(t: Any) -> Any:
    """Adjoint Ad_T (6x6) mapping a twist (v, ω) in frame B to frame A for T = T_AB,
    linear over angular: [[C, [r]x C], [0, C]]."""
    t, sym = _t_in(t)
    c, r = t[:3, :3], t[:3, 3]
    rc = _mm(skew(r), c, sym)
    if sym:
        z = ca.DM.zeros(3, 3)
        return ca.vertcat(ca.horzcat(c, rc), ca.horzcat(z, c))
    return np.block([[c, rc], [np.zeros((3, 3)), c]])


def trans_x(d: Any) -> Any:
    """Pure translation by ``d`` along x (4x4)."""
    return transform(None, _vec3(d, 0))


def trans_z(d: Any) -> Any:
    """Pure translation by ``d`` along z (4x4)."""
    return transform(None, _vec3(d, 2))


def _vec3(d: Any, axis: int) -> Any:
    if is_symbolic(d):
        parts = [0, 0, 0]
        parts[axis] = d
        return ca.vertcat(*parts)
    v = np.zeros(3)
    v[axis] = float(d)
    return v


def rotx_h(angle: Any) -> Any:
    """Homogeneous rotation about x (4x4)."""
    return transform(rot_x(angle), None)


def rotz_h(angle: Any) -> Any:
    """Homogeneous rotation about z (4x4)."""
    return transform(rot_z(angle), None)


# ---------------------------------------------------------------------------- positions
POSITION_PARAMETRISATIONS: tuple[str, ...] = ("cartesian", "cylindrical", "spherical")
"""Cartesian (x, y, z); cylindrical (ρ, θ, z); spherical (r, θ azimuth, φ polar from +z)."""


def cartesian(chi: Any) -> Any:
    """Position r (3,) of Cartesian coordinates (x, y, z): the identity, E_P = I."""
    return _vec_in(chi, 3, "chi")[0]


def cartesian_rate_matrix(chi: Any) -> Any:
    """E_P = I (3x3) for Cartesian coordinates."""
    _, sym = _vec_in(chi, 3, "chi")
    return _eye(sym)


def cylindrical_to_cartesian(chi: Any) -> Any:
    """r = (ρ cos θ, ρ sin θ, z) (3,) of cylindrical coordinates (ρ m, θ rad, z m)."""
    chi, sym = _vec_in(chi, 3, "chi")
    lib = ca if sym else np
    return _col([chi[0] * lib.cos(chi[1]), chi[0] * lib.sin(chi[1]), chi[2]], sym)


def cartesian_to_cylindrical(r: Any) -> Any:
    """(ρ >= 0, θ in (-π, π], z) (3,) of a position r (3,)."""
    r, sym = _vec_in(r, 3, "r")
    if sym:
        return ca.vertcat(ca.sqrt(r[0] ** 2 + r[1] ** 2), ca.atan2(r[1], r[0]), r[2])
    return np.array([np.hypot(r[0], r[1]), np.arctan2(r[1], r[0]), r[2]])


def cylindrical_rate_matrix(chi: Any) -> Any:
    """E_P (3x3) with ṙ = E_P(χ) χ̇ for cylindrical χ = (ρ, θ, z)."""
    chi, sym = _vec_in(chi, 3, "chi")
    lib = ca if sym else np
    c, s = lib.cos(chi[1]), lib.sin(chi[1])
    return _mat([[c, -chi[0] * s, 0], [s, chi[0] * c, 0], [0, 0, 1]], sym)


def cylindrical_rate_matrix_inverse(chi: Any) -> Any:
    """E_P⁻¹ (3x3), χ̇ = E_P⁻¹ ṙ; singular at ρ = 0."""
    chi, sym = _vec_in(chi, 3, "chi")
    lib = ca if sym else np
    c, s = lib.cos(chi[1]), lib.sin(chi[1])
    return _mat([[c, s, 0], [-s / chi[0], c / chi[0], 0], [0, 0, 1]], sym)


def spherical_to_cartesian(chi: Any) -> Any:
    """r = (r cos θ sin φ, r sin θ sin φ, r cos φ) (3,) of spherical coordinates
    (r m, θ azimuth rad, φ polar angle from +z rad), as in Hutter 2018."""
    chi, sym = _vec_in(chi, 3, "chi")
    lib = ca if sym else np
    rr, th, ph = chi[0], chi[1], chi[2]
    return _col([rr * lib.cos(th) * lib.sin(ph), rr * lib.sin(th) * lib.sin(ph),
                 rr * lib.cos(ph)], sym)


def cartesian_to_spherical(r: Any) -> Any:
    """(r >= 0, θ in (-π, π], φ in [0, π]) (3,) of a position (3,)."""
    r, sym = _vec_in(r, 3, "r")
    if sym:
        rho = ca.sqrt(r[0] ** 2 + r[1] ** 2)
        return ca.vertcat(ca.sqrt(rho ** 2 + r[2] ** 2), ca.atan2(r[1], r[0]),
                          ca.atan2(rho, r[2]))
    rho = np.hypot(r[0], r[1])
    return np.array([np.hypot(rho, r[2]), np.arctan2(r[1], r[0]), np.arctan2(rho, r[2])])


def spherical_rate_matrix(chi: Any) -> Any:
    """E_P (3x3) with ṙ = E_P(χ) χ̇ for spherical χ = (r, θ, φ)."""
    chi, sym = _vec_in(chi, 3, "chi")
    lib = ca if sym else np
    rr, th, ph = chi[0], chi[1], chi[2]
    ct, st, cp, sp = lib.cos(th), lib.sin(th), lib.cos(ph), lib.sin(ph)
    return _mat([[ct * sp, -rr * st * sp, rr * ct * cp],
                 [st * sp, rr * ct * sp, rr * st * cp],
                 [cp, 0, -rr * sp]], sym)


def spherical_rate_matrix_inverse(chi: Any) -> Any:
    """E_P⁻¹ (3x3), χ̇ = E_P⁻¹ ṙ; singular at r = 0 and sin φ = 0 (on the z axis)."""
    chi, sym = _vec_in(chi, 3, "chi")
    lib = ca if sym else np
    rr, th, ph = chi[0], chi[1], chi[2]
    ct, st, cp, sp = lib.cos(th), lib.sin(th), lib.cos(ph), lib.sin(ph)
    return _mat([[ct * sp, st * sp, cp],
                 [-st / (rr * sp), ct / (rr * sp), 0],
                 [cp * ct / rr, cp * st / rr, -sp / rr]], sym)


_POS = {
    "cartesian": (cartesian, cartesian, cartesian_rate_matrix),
    "cylindrical": (cylindrical_to_cartesian, cartesian_to_cylindrical, cylindrical_rate_matrix),
    "spherical": (spherical_to_cartesian, cartesian_to_spherical, spherical_rate_matrix),
}


def position_rate_matrix(chi: Any, kind: str) -> Any:
    """E_P(χ) (3x3) of the parametrisation ``kind`` in ``POSITION_PARAMETRISATIONS``."""
    if kind not in _POS:
        raise UnknownNameError(f"kind: unknown {kind!r}; expected one of "
                               f"{list(POSITION_PARAMETRISATIONS)}")
    return _POS[kind][2](chi)


# ---------------------------------------------------------------------------- errors
def rotation_error(c_desired: Any, c: Any) -> Any:
    """Rotation vector Δφ (3,) of C_desired Cᵀ, in the world frame (Hutter 2018's iterative-IK
    orientation error, zero when C = C_desired): C_desired = exp([Δφ]x) C."""
    cd, s1 = _mat_in(c_desired, (3, 3), "C_desired")
    cc, s2 = _mat_in(c, (3, 3), "C")
    return matrix_to_rotvec(_mm(cd, cc.T, s1 or s2))
