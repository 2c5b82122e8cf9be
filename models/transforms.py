"""Homogeneous transforms (4x4) and position parametrisations (Cartesian, cylindrical,
spherical) with their rate maps E_P.

Conventions: ``models.spatial``. Numbers in, numpy out; CasADi symbols in, symbols out.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from models._checks import (
    finite_scalar,
    is_symbolic,
)
from models._spatial_core import (
    _ca,
    _col,
    _eye,
    _mat,
    _mat_in,
    _mm,
    _refuse_singular,
    _vec_in,
)
from models.errors import (
    UnknownNameError,
)
from models.rotations import (
    rot_x,
    rot_z,
    skew,
)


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
    v[axis] = finite_scalar(d, "d (translation)")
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
    """E_P⁻¹ (3x3), χ̇ = E_P⁻¹ ṙ; singular at ρ = 0 (refused for numbers)."""
    chi, sym = _vec_in(chi, 3, "chi")
    _refuse_singular(chi[0], sym, "the cylindrical E_P inverse (rho = 0)")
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
    """E_P⁻¹ (3x3), χ̇ = E_P⁻¹ ṙ; singular at r = 0 and sin φ = 0 (on the z axis; refused
    for numbers)."""
    chi, sym = _vec_in(chi, 3, "chi")
    lib = ca if sym else np
    rr, th, ph = chi[0], chi[1], chi[2]
    _refuse_singular(rr * lib.sin(ph), sym, "the spherical E_P inverse (r = 0 or sin phi = 0)")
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
