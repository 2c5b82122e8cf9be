"""Bodies and DH rows of a chain (private helper of ``models.chain``): data classes with
input checking, and the conversion of a DH table into bodies."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from models._checks import finite_scalar, numeric_matrix, numeric_vector
from models.errors import DimensionError, InvalidInputError, NonFiniteError
from models.friction import JointFriction
from solvers.checks import vector

_JOINT_KINDS = {"R": "R", "revolute": "R", "P": "P", "prismatic": "P", "F": "F",
                "fixed": "F"}


# ---------------------------------------------------------------------------- elementary
def _rx(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    t = np.eye(4)
    t[1:3, 1:3] = [[c, -s], [s, c]]
    return t


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    t = np.eye(4)
    t[0:2, 0:2] = [[c, -s], [s, c]]
    return t


def _tx(d: float) -> np.ndarray:
    t = np.eye(4)
    t[0, 3] = d
    return t


def _tz(d: float) -> np.ndarray:
    t = np.eye(4)
    t[2, 3] = d
    return t


def as_transform(value: Any, name: str) -> np.ndarray:
    """A 4x4 homogeneous transform with an orthonormal rotation, or a toolbox error."""
    if value is None:
        return np.eye(4)
    t = numeric_matrix(value, (4, 4), name)
    r = t[:3, :3]
    if (np.abs(r.T @ r - np.eye(3)).max() > 1e-9 or abs(np.linalg.det(r) - 1) > 1e-9
            or np.abs(t[3] - [0, 0, 0, 1]).max() > 0):
        raise InvalidInputError(f"{name}: expected a homogeneous transform with a proper "
                                f"rotation and last row (0, 0, 0, 1), got\n{t}")
    return t


@dataclass(frozen=True)
class DH:
    """One row of a Denavit-Hartenberg table (lengths in m, angles in rad).

    ``standard``: A_i = Rz(θ_i + q_i) Tz(d_i) Tx(a_i) Rx(α_i).
    ``modified`` (Craig): A_i = Rx(α_{i-1}) Tx(a_{i-1}) Rz(θ_i + q_i) Tz(d_i); the row of
    joint i then holds a = a_{i-1}, alpha = α_{i-1}.
    ``joint="P"``: prismatic, d_i + q_i instead of θ_i + q_i.
    """

    a: float
    alpha: float
    d: float
    theta: float = 0.0
    joint: str = "R"

    def __post_init__(self) -> None:
        for name in ("a", "alpha", "d", "theta"):
            value = float(getattr(self, name))
            if not np.isfinite(value):
                raise NonFiniteError(f"DH.{name}: expected a finite number, got {value}")
            object.__setattr__(self, name, value)
        if self.joint not in ("R", "P"):
            raise InvalidInputError(f"DH.joint: expected 'R' or 'P', got {self.joint!r}")


@dataclass(frozen=True, eq=False)
class Body:
    """A rigid body with the joint that connects it to its parent.

    Attributes:
        name: the joint's name (used for state names), may be empty.
        parent: index of the parent body in the chain's list, -1 for a root; None means
            "the previous body" (a serial chain).
        placement: (4, 4) joint frame in the parent's body frame (roots: in the base frame).
        joint: "revolute", "prismatic" or "fixed" (or "R", "P", "F").
        axis: (3,) joint axis in the joint frame (normalised here).
        mass: kg. com: (3,) centre of mass in the body frame, m.
        inertia: (3, 3) inertia about the centre of mass in body-frame axes, kg m^2.
        q_min, q_max: position limits, rad or m. qd_max: speed limit, rad/s or m/s.
        tau_max: force limit, N m or N. armature: motor inertia reflected to the joint,
            kg m^2 (kg), added to M's diagonal. friction: :class:`JointFriction` or None.
        frame: (4, 4) fixed transform from the body frame to the link frame that
            ``link_poses`` reports (identity by default).
    """

    name: str = ""
    parent: int | None = None
    placement: Any = None
    joint: str = "revolute"
    axis: Any = (0.0, 0.0, 1.0)
    mass: float = 0.0
    com: Any = (0.0, 0.0, 0.0)
    inertia: Any = None
    q_min: float = -np.inf
    q_max: float = np.inf
    qd_max: float = np.inf
    tau_max: float = np.inf
    armature: float = 0.0
    friction: JointFriction | None = None
    frame: Any = None

    def __post_init__(self) -> None:
        label = f"Body {self.name!r}"
        kind = _JOINT_KINDS.get(self.joint)
        if kind is None:
            raise InvalidInputError(f"{label}: joint expected one of {sorted(_JOINT_KINDS)}, "
                                    f"got {self.joint!r}")
        object.__setattr__(self, "joint", {"R": "revolute", "P": "prismatic",
                                           "F": "fixed"}[kind])
        object.__setattr__(self, "placement", as_transform(self.placement,
                                                            f"{label}: placement"))
        object.__setattr__(self, "frame", as_transform(self.frame, f"{label}: frame"))
        axis = numeric_vector(self.axis, 3, f"{label}: axis")
        norm = float(np.linalg.norm(axis))
        if norm < 1e-12:
            raise InvalidInputError(f"{label}: axis expected a non-zero vector, got {axis}")
        object.__setattr__(self, "axis", axis / norm)
        mass = finite_scalar(self.mass, f"{label}: mass")
        if not mass >= 0:
            raise InvalidInputError(f"{label}: mass expected a finite value >= 0, got {mass}")
        object.__setattr__(self, "mass", mass)
        object.__setattr__(self, "com", numeric_vector(self.com, 3, f"{label}: com"))
        inertia = (np.zeros((3, 3)) if self.inertia is None
                   else numeric_matrix(self.inertia, (3, 3), f"{label}: inertia"))
        if np.abs(inertia - inertia.T).max() > 1e-9 * max(1.0, np.abs(inertia).max()):
            raise InvalidInputError(f"{label}: inertia expected symmetric, got\n{inertia}")
        inertia = 0.5 * (inertia + inertia.T)
        if np.linalg.eigvalsh(inertia).min() < -1e-12 * max(1.0, np.abs(inertia).max()):
            raise InvalidInputError(f"{label}: inertia expected positive semidefinite, "
                                    f"got eigenvalues {np.linalg.eigvalsh(inertia)}")
        object.__setattr__(self, "inertia", inertia)
        for nm in ("q_min", "q_max", "qd_max", "tau_max", "armature"):
            value = vector(getattr(self, nm), 1, f"{label}: {nm}")[0]
            if np.isnan(value):
                raise NonFiniteError(f"{label}: {nm} is NaN")
            object.__setattr__(self, nm, value)
        if self.q_min > self.q_max:
            raise InvalidInputError(f"{label}: expected q_min <= q_max, got {self.q_min} > "
                                    f"{self.q_max}")
        if self.qd_max <= 0 or self.tau_max <= 0:
            raise InvalidInputError(f"{label}: expected qd_max > 0 and tau_max > 0, got "
                                    f"{self.qd_max} and {self.tau_max}")
        if not (np.isfinite(self.armature) and self.armature >= 0):
            raise InvalidInputError(f"{label}: armature expected finite >= 0, got "
                                    f"{self.armature}")
        if self.friction is not None and not isinstance(self.friction, JointFriction):
            raise InvalidInputError(f"{label}: friction expected a JointFriction or None, got "
                                    f"{type(self.friction).__name__}")

    @property
    def kind(self) -> str:
        """Joint kind as one letter: "R", "P" or "F"."""
        return _JOINT_KINDS[self.joint]


def dh_bodies(table: Sequence[DH], convention: str, m: np.ndarray, c: np.ndarray,
              inertia: np.ndarray, lims: dict[str, np.ndarray],
              fr: Sequence[JointFriction | None], names: Sequence[str]) -> list[Body]:
    """Bodies of a DH chain: joint frame = DH frame i-1 (standard) or the frame after
    Rx Tx Rz(theta) (modified), link frame (``Body.frame``) = DH frame i; inertial data given
    in link frame i are mapped to the body frame."""
    bodies = []
    previous = np.eye(4)
    for i, row in enumerate(table):
        if convention == "standard":
            if row.joint == "R":
                pre, frame = _rz(row.theta), _tz(row.d) @ _tx(row.a) @ _rx(row.alpha)
            else:
                pre = _rz(row.theta) @ _tz(row.d)
                frame = _tx(row.a) @ _rx(row.alpha)
        else:
            head = _rx(row.alpha) @ _tx(row.a) @ _rz(row.theta)
            if row.joint == "R":
                pre, frame = head, _tz(row.d)
            else:
                pre, frame = head @ _tz(row.d), np.eye(4)
        rf, pf = frame[:3, :3], frame[:3, 3]
        bodies.append(Body(
            name=names[i], parent=i - 1, placement=previous @ pre,
            joint="revolute" if row.joint == "R" else "prismatic", axis=(0, 0, 1),
            mass=m[i], com=rf @ c[i] + pf, inertia=rf @ inertia[i] @ rf.T,
            q_min=lims["q_min"][i], q_max=lims["q_max"][i], qd_max=lims["qd_max"][i],
            tau_max=lims["tau_max"][i], armature=lims["armature"][i], friction=fr[i],
            frame=frame))
        previous = frame
    return bodies


def as_array(value: Any, shape: tuple[int, ...], name: str) -> np.ndarray:
    """A finite float array of ``shape`` or a toolbox error."""
    return numeric_matrix(value, shape, name)


def as_limits(value: Any, n: int, name: str, default: float) -> np.ndarray:
    """Per-joint limits (n,) from None (``default``), a scalar or n values."""
    if value is None:
        return np.full(n, default)
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size == 1 and n != 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape != (n,):
        raise DimensionError(f"{name}: expected {n} values, got shape {arr.shape}")
    return arr


def with_parent(b: Body, parent: int) -> Body:
    """A copy of ``b`` with its parent index resolved."""
    return replace(b, parent=parent)

