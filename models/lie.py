"""Lie-group maps of SO(3) and SE(3), frame-placement residuals and a manifold-aware state
difference, for numbers and CasADi SX/MX alike.

Conventions (as Pinocchio's ``exp3``/``log3``/``exp6``/``log6``):

- A rotation vector ω (3,) rad has C = exp3(ω) = exp([ω]x); ``log3`` is its inverse with
  |ω| in [0, π].
- A twist ν = (v, ω) (6,) stacks linear (m) over angular (rad) parts. exp6(ν) is the
  homogeneous transform T (4x4) with rotation exp3(ω) and translation J(ω) v, J the left
  Jacobian of SO(3): J = I + (1 - cos θ)/θ² [ω]x + (θ - sin θ)/θ³ [ω]x², θ = |ω|.
  ``log6(T)`` returns ν with exp6(ν) = T, |ω| in [0, π].
- ``placement_error(T_target, T) = log6(T_target⁻¹ T)``: the twist, in the target frame,
  that moves the target placement onto T; zero iff T = T_target. Near θ = 0 every 0/0
  coefficient switches to its Taylor series (``casadi.if_else`` for symbols), so the value,
  its gradient and its Hessian stay finite and smooth there: usable in CasADi costs.

State difference ``state_difference(layout, x, x_ref)`` = x ⊖ x_ref, in the tangent space:
Euclidean entries subtract, continuous-joint angles subtract wrapped to (-π, π], unit
quaternions (w, x, y, z) give log3(C(q_ref)ᵀ C(q)) (3 entries per quaternion, q and -q
agree), and floating bases (position (3), quaternion (4)) give log6(T_ref⁻¹ T) (6 entries),
Pinocchio's ``difference`` for a free-flyer joint.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from models._checks import is_symbolic
from models._spatial_core import _mm, _vec_in
from models.errors import InvalidInputError, UnknownNameError
from models.quaternions import quat_inverse, quat_multiply, quat_to_matrix, quat_to_rotvec
from models.rotations import (
    matrix_to_rotvec,
    rotvec_rate_matrix,
    rotvec_rate_matrix_inverse,
    rotvec_to_matrix,
)
from models.transforms import _t_in, transform, transform_inverse

__all__ = ["SEGMENT_KINDS", "StateLayout", "exp3", "exp6", "log3", "log6", "placement_error",
           "state_difference", "state_layout"]


def exp3(omega: Any) -> Any:
    """SO(3) exponential: the rotation matrix exp([ω]x) (3x3) of a rotation vector ω (3,) rad."""
    return rotvec_to_matrix(omega)


def log3(c: Any) -> Any:
    """SO(3) logarithm: the rotation vector ω (3,) rad, |ω| in [0, π], of a rotation matrix."""
    return matrix_to_rotvec(c)


def exp6(twist: Any) -> Any:
    """SE(3) exponential: the transform T (4x4) of a twist ν = (v (m), ω (rad)) (6,):
    rotation exp3(ω), translation J(ω) v (J the left Jacobian of SO(3))."""
    nu, sym = _vec_in(twist, 6, "twist")
    v, w = nu[0:3], nu[3:6]
    return transform(rotvec_to_matrix(w), _mm(rotvec_rate_matrix(w, "world"), v, sym))


def log6(t: Any) -> Any:
    """SE(3) logarithm: the twist ν = (v (m), ω (rad)) (6,) with exp6(ν) = T, |ω| in [0, π]:
    ω = log3(R), v = J(ω)⁻¹ p (as ``pin.log6``)."""
    t, sym = _t_in(t, "T")
    w = matrix_to_rotvec(t[0:3, 0:3])
    v = _mm(rotvec_rate_matrix_inverse(w, "world"), t[0:3, 3], sym)
    return ca.vertcat(v, w) if sym else np.concatenate([np.ravel(v), np.ravel(w)])


def placement_error(t_target: Any, t: Any) -> Any:
    """Frame-placement residual log6(T_target⁻¹ T) (6,): linear (m) over angular (rad) parts,
    in the target frame; zero iff T = T_target. Smooth near T = T_target (Taylor branches),
    for CasADi costs such as ``sumsqr(placement_error(T_goal, fk(q)))``."""
    return log6(_mm(transform_inverse(t_target), _t_in(t, "T")[0],
                    is_symbolic(t_target) or is_symbolic(t)))


# ---------------------------------------------------------------------------- state difference
SEGMENT_KINDS: dict[str, tuple[int, int]] = {
    "euclidean": (1, 1),
    "angle": (1, 1),
    "quaternion": (4, 3),
    "floating": (7, 6),
}
"""Segment kind -> (entries in x, entries in the difference) per item."""


@dataclass(frozen=True)
class StateLayout:
    """How a state vector is laid out on its manifold: consecutive segments (kind, count).

    Kinds (``SEGMENT_KINDS``): ``"euclidean"`` (count entries, plain difference), ``"angle"``
    (count continuous-joint angles in rad, wrapped difference), ``"quaternion"`` (count unit
    quaternions (w, x, y, z), 4 entries each, 3 in the difference) and ``"floating"`` (count
    floating bases: position (3, m) then quaternion (4), 7 entries each, 6 in the difference).
    """

    segments: tuple[tuple[str, int], ...]

    def __post_init__(self) -> None:
        if isinstance(self.segments, (str, bytes)) or not hasattr(self.segments, "__iter__"):
            raise InvalidInputError(f"layout: expected (kind, count) pairs, got "
                                    f"{self.segments!r}")
        segs = tuple(self.segments)
        for seg in segs:
            if not (isinstance(seg, (tuple, list)) and len(seg) == 2):
                raise InvalidInputError(f"layout: expected (kind, count) pairs, got {seg!r}")
            kind, count = seg
            if kind not in SEGMENT_KINDS:
                raise UnknownNameError(f"layout: unknown segment kind {kind!r}; expected one "
                                       f"of {sorted(SEGMENT_KINDS)}")
            if not isinstance(count, (int, np.integer)) or isinstance(count, bool) or count < 0:
                raise InvalidInputError(f"layout: expected a count >= 0 for {kind!r}, got "
                                        f"{count!r}")
        object.__setattr__(self, "segments", tuple((k, int(c)) for k, c in segs))

    @property
    def nx(self) -> int:
        """Entries of the state vector."""
        return sum(SEGMENT_KINDS[k][0] * c for k, c in self.segments)

    @property
    def ndx(self) -> int:
        """Entries of the state difference (the tangent-space dimension)."""
        return sum(SEGMENT_KINDS[k][1] * c for k, c in self.segments)


def _joint_layout(continuous: tuple[bool, ...]) -> StateLayout:
    """x = (q, q̇) of a chain: angles where a joint is continuous, the rest Euclidean."""
    segments: list[tuple[str, int]] = []
    for flag in (*continuous, *(False,) * len(continuous)):   # q, then q̇ (Euclidean)
        kind = "angle" if flag else "euclidean"
        if segments and segments[-1][0] == kind:
            segments[-1] = (kind, segments[-1][1] + 1)
        else:
            segments.append((kind, 1))
    return StateLayout(tuple(segments))


def state_layout(model_or_layout: Any) -> StateLayout:
    """The ``StateLayout`` of a model or of a layout given as a ``StateLayout`` or a sequence
    of (kind, count). A model's: ``meta["state_layout"]`` if set; a floating-base model of
    ``models.floating``: base (7) then Euclidean; a URDF tree's model (x = (q, q̇)): angles
    for its continuous joints (``chain.continuous_joints``), the rest Euclidean; else all
    Euclidean."""
    if isinstance(model_or_layout, StateLayout):
        return model_or_layout
    meta = getattr(model_or_layout, "meta", None)
    if meta is not None:
        given = meta.get("state_layout")
        if given is not None:
            return state_layout(given)
        nx = int(model_or_layout.nx)
        if meta.get("floating") is not None:
            return StateLayout((("floating", 1), ("euclidean", nx - 7)))
        continuous = getattr(meta.get("chain"), "continuous_joints", None)
        if continuous is not None and any(continuous) and 2 * len(continuous) == nx:
            return _joint_layout(tuple(bool(c) for c in continuous))
        return StateLayout((("euclidean", nx),))
    if isinstance(model_or_layout, Sequence) and not isinstance(model_or_layout, str):
        return StateLayout(tuple(tuple(s) for s in model_or_layout))  # type: ignore[misc]
    raise InvalidInputError(f"model_or_layout: expected a Model, a StateLayout or (kind, count)"
                            f" pairs, got {type(model_or_layout).__name__}")


def _segment_difference(kind: str, x: Any, r: Any, sym: bool) -> list[Any]:
    """Tangent entries of one item of ``kind``: x ⊖ r."""
    if kind == "euclidean":
        return [x[0] - r[0]]
    if kind == "angle":
        d = x[0] - r[0]
        return [ca.atan2(ca.sin(d), ca.cos(d)) if sym else float(np.arctan2(np.sin(d),
                                                                             np.cos(d)))]
    if kind == "quaternion":
        rel = quat_to_rotvec(quat_multiply(quat_inverse(r), x))
        return [rel[i] for i in range(3)]
    t_x = transform(quat_to_matrix(x[3:7]), x[0:3])
    t_r = transform(quat_to_matrix(r[3:7]), r[0:3])
    nu = placement_error(t_r, t_x)
    return [nu[i] for i in range(6)]


def state_difference(model_or_layout: Any, x: Any, x_ref: Any) -> Any:
    """x ⊖ x_ref (ndx,) on the state manifold of a model or layout (see ``state_layout``):
    Euclidean entries subtract, angles (rad) subtract wrapped to (-π, π], quaternions give
    log3(C(q_ref)ᵀ C(q)) (rad), floating bases log6(T_ref⁻¹ T) (m, rad). Numbers in, numpy
    out; symbols in, a column out. Zero iff x and x_ref are the same point (q ~ -q)."""
    layout = state_layout(model_or_layout)
    xv, s1 = _vec_in(x, layout.nx, "x")
    rv, s2 = _vec_in(x_ref, layout.nx, "x_ref")
    sym = s1 or s2
    if sym:
        xv, rv = ca.DM(xv) if not s1 else xv, ca.DM(rv) if not s2 else rv
    out: list[Any] = []
    i = 0
    for kind, count in layout.segments:
        size = SEGMENT_KINDS[kind][0]
        for _ in range(count):
            out += _segment_difference(kind, xv[i:i + size], rv[i:i + size], sym)
            i += size
    if sym:
        return ca.vertcat(*out) if out else ca.DM.zeros(0, 1)
    return np.array([float(np.asarray(e).reshape(-1)[0]) for e in out], dtype=float)
