"""Motion tasks of whole-body inverse dynamics (:class:`ocp.ik.wbid.WholeBodyID`).

Each task gives, at the state (q, u) of a ``models.floating.FloatingBase``, equality rows over
the stacked unknown x = (u̇ (nu), F_c (3 nc), τ (n)): task-space PD rows
J u̇ + J̇ u = ẍ* + K_d (ẋ* - ẋ) + K_p e for a frame (:class:`FrameMotionTask`), joint PD rows
(:class:`PostureMotionTask`), or a desired ground force on one stance foot
(:class:`ContactForceTask`). Units: m, rad, s, N.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from ocp.ik.tasks import rotation_log
from solvers.checks import vector
from solvers.errors import DimensionError, InvalidInputError

__all__ = ["ContactForceTask", "FrameMotionTask", "MotionTask", "PostureMotionTask", "Reference"]

Reference = Callable[[float], tuple[Any, Any, Any]]


def _vec(value: Any, size: int, name: str) -> np.ndarray:
    """A finite vector (size,) (a scalar is repeated), through the toolbox's one check."""
    return vector(value, size, name, allow_inf=False)

def _gain(value: Any, name: str) -> float:
    try:
        g = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name}: expected a number >= 0, got {value!r}") from exc
    if not (np.isfinite(g) and g >= 0):
        raise InvalidInputError(f"{name}: expected a finite number >= 0, got {value!r}")
    return g


class MotionTask:
    """Base class of the WBID tasks: rows A u̇ = a over u̇ (nu,) (``space`` "acceleration"),
    or rows over the stance forces (``space`` "force", :class:`ContactForceTask`).

    Attributes: name, kp (1/s²), kd (1/s), weight (scalar > 0), reference (t -> target) or
    None (static target), active (False: the task gives the trivial rows 0 = 0, its level
    stays in the stack).
    """

    space = "acceleration"

    def __init__(self, kp: float, kd: float, weight: float, name: str) -> None:
        self.kp = _gain(kp, f"{name} kp")
        self.kd = _gain(kd, f"{name} kd")
        w = _gain(weight, f"{name} weight")
        if w <= 0:
            raise InvalidInputError(f"{name} weight: expected > 0, got {weight!r}")
        self.weight = w
        self.name = name
        self.reference: Reference | None = None
        self.active = True

    def size(self) -> int:
        """Number of rows."""
        raise NotImplementedError

    def needs(self) -> list[str]:
        """Frames whose pose, Jacobian and J̇ u the task reads."""
        return []

    def update(self, t: float) -> None:
        """Set the target from ``reference(t)`` (nothing without a reference)."""
        if self.reference is not None:
            self.set_target(*self.reference(t))

    def set_target(self, *args: Any) -> None:
        """Set the target (see the subclass)."""
        raise NotImplementedError

    def rows(self, q: np.ndarray, u: np.ndarray, kin: Mapping[str, Any]
             ) -> tuple[np.ndarray, np.ndarray]:
        """(A (m, nu), a (m,)): the task asks A u̇ = a."""
        raise NotImplementedError

    def error(self, q: np.ndarray, kin: Mapping[str, Any]) -> np.ndarray:
        """Task-space error e (m,) (target minus current) at q."""
        raise NotImplementedError


class FrameMotionTask(MotionTask):
    """Motion of a frame (a point ``offset`` (3,) m in it for the position rows).

    Rows (world axes): position p̈ = J_v u̇ + J̇_v u = p̈* + kd (ṗ* - ṗ) + kp (p* - p), and/or
    orientation ω̇ = J_ω u̇ + J̇_ω u = ω̇* + kd (ω* - ω) + kp log(C* Cᵀ).

    Args:
        frame: a frame of the floating base's tree (e.g. its root link for the base).
        components: "pose" (6 rows: position, then orientation), "position" or "orientation".
        kp, kd: PD gains (1/s², 1/s). weight: the rows' weight within their level.
        target: static target: position (3,) m, rotation (3, 3), or the pair (p, C) for
            "pose" (see ``set_target``); default: the frame's value at the first solve.
        reference: t -> (position target, velocity, acceleration) for "position";
            (rotation (3, 3), angular velocity, angular acceleration) for "orientation";
            ((p, C), (ṗ, ω), (p̈, ω̇)) for "pose"; None: the static target.
    """

    def __init__(self, frame: str, components: str = "pose", *, kp: float = 100.0,
                 kd: float = 20.0, weight: float = 1.0, offset: Any = (0.0, 0.0, 0.0),
                 target: Any = None, reference: Reference | None = None,
                 name: str | None = None) -> None:
        if components not in ("pose", "position", "orientation"):
            raise InvalidInputError(f"components: expected 'pose', 'position' or "
                                    f"'orientation', got {components!r}")
        super().__init__(kp, kd, weight, name or f"{frame} {components}")
        self.frame = str(frame)
        self.components = components
        self.offset = _vec(offset, 3, f"{self.name} offset")
        self.reference = reference
        self.p_ref: np.ndarray | None = None
        self.v_ref = np.zeros(3)
        self.a_ref = np.zeros(3)
        self.c_ref: np.ndarray | None = None
        self.w_ref = np.zeros(3)
        self.dw_ref = np.zeros(3)
        if target is not None:
            self.set_target(target)

    def size(self) -> int:
        return 6 if self.components == "pose" else 3

    def needs(self) -> list[str]:
        return [self.frame]

    def set_target(self, value: Any, velocity: Any = None, acceleration: Any = None) -> None:
        """Target value, rate and acceleration (world): for "position" p (3,) m, ṗ m/s,
        p̈ m/s²; for "orientation" C (3, 3), ω rad/s, ω̇ rad/s²; for "pose" pairs
        (p, C), (ṗ, ω), (p̈, ω̇) (None: zero rate / acceleration)."""
        if self.components == "pose":
            pairs = [value, velocity, acceleration]
            for i, v in enumerate(pairs):
                if v is None:
                    pairs[i] = (None, None)
                elif not (isinstance(v, (tuple, list)) and len(v) == 2):
                    raise InvalidInputError(f"{self.name}: a pose target is a pair per "
                                            f"argument, got {v!r}")
            self._set_position(pairs[0][0], pairs[1][0], pairs[2][0])
            self._set_rotation(pairs[0][1], pairs[1][1], pairs[2][1])
        elif self.components == "position":
            self._set_position(value, velocity, acceleration)
        else:
            self._set_rotation(value, velocity, acceleration)

    def _set_position(self, p: Any, v: Any, a: Any) -> None:
        if p is not None:
            self.p_ref = _vec(p, 3, f"{self.name} position target")
        self.v_ref = np.zeros(3) if v is None else _vec(v, 3, f"{self.name} velocity")
        self.a_ref = np.zeros(3) if a is None else _vec(a, 3, f"{self.name} acceleration")

    def _set_rotation(self, c: Any, w: Any, dw: Any) -> None:
        if c is not None:
            try:
                cm = np.asarray(c, dtype=float)
            except (TypeError, ValueError) as exc:
                raise InvalidInputError(f"{self.name}: expected a rotation matrix") from exc
            if cm.shape != (3, 3):
                raise DimensionError(f"{self.name} rotation target: expected shape (3, 3), "
                                     f"got {cm.shape}")
            if not np.all(np.isfinite(cm)) or np.abs(cm @ cm.T - np.eye(3)).max() > 1e-6:
                raise InvalidInputError(f"{self.name} rotation target: expected an "
                                        f"orthonormal matrix, got {cm}")
            self.c_ref = cm
        self.w_ref = np.zeros(3) if w is None else _vec(w, 3, f"{self.name} angular velocity")
        self.dw_ref = np.zeros(3) if dw is None else _vec(dw, 3,
                                                          f"{self.name} angular acceleration")

    def _point(self, kin: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                      np.ndarray]:
        """(position, rotation, J (6, nu) of the point, J̇ u (6,) of the point)."""
        pose, jac, jdu, w = kin[self.frame]
        rot = pose[:3, :3]
        if not self.offset.any():
            return pose[:3, 3], rot, jac, jdu
        r = rot @ self.offset
        jv = jac[:3] - np.cross(r[:, None], jac[3:], axis=0)
        # d/dt(ω x r) = ω̇ x r + ω x (ω x r)
        av = jdu[:3] + np.cross(jdu[3:], r) + np.cross(w, np.cross(w, r))
        return pose[:3, 3] + r, rot, np.vstack([jv, jac[3:]]), np.concatenate([av, jdu[3:]])

    def _init_targets(self, p: np.ndarray, rot: np.ndarray) -> None:
        if self.p_ref is None:
            self.p_ref = p.copy()
        if self.c_ref is None:
            self.c_ref = rot.copy()

    def error(self, q: np.ndarray, kin: Mapping[str, Any]) -> np.ndarray:
        p, rot, _, _ = self._point(kin)
        self._init_targets(p, rot)
        assert self.p_ref is not None and self.c_ref is not None
        ep = self.p_ref - p
        eo = rotation_log(self.c_ref @ rot.T)
        return {"pose": np.concatenate([ep, eo]), "position": ep, "orientation": eo}[
            self.components]

    def rows(self, q: np.ndarray, u: np.ndarray, kin: Mapping[str, Any]
             ) -> tuple[np.ndarray, np.ndarray]:
        p, rot, jac, jdu = self._point(kin)
        e = self.error(q, kin)
        vel = jac @ u
        acc_p = self.a_ref + self.kd * (self.v_ref - vel[:3]) - jdu[:3]
        acc_o = self.dw_ref + self.kd * (self.w_ref - vel[3:]) - jdu[3:]
        if self.components == "pose":
            return jac, np.concatenate([acc_p + self.kp * e[:3], acc_o + self.kp * e[3:]])
        if self.components == "position":
            return jac[:3], acc_p + self.kp * e
        return jac[3:], acc_o + self.kp * e


class PostureMotionTask(MotionTask):
    """Joint PD: q̈_j = q̈* + kd (q̇* - q̇_j) + kp (q* - q_j) (n rows; default target: the
    joint positions at the first solve; ``reference``: t -> (q*, q̇*, q̈*))."""

    def __init__(self, n: int, *, kp: float = 100.0, kd: float = 20.0, weight: float = 1.0,
                 target: Any = None, reference: Reference | None = None,
                 name: str = "posture") -> None:
        super().__init__(kp, kd, weight, name)
        if not (isinstance(n, (int, np.integer)) and n >= 1):
            raise InvalidInputError(f"n: expected a positive integer, got {n!r}")
        self.n = int(n)
        self.reference = reference
        self.q_ref = None if target is None else _vec(target, self.n, f"{name} target")
        self.qd_ref = np.zeros(self.n)
        self.qdd_ref = np.zeros(self.n)

    def size(self) -> int:
        return self.n

    def set_target(self, value: Any, velocity: Any = None, acceleration: Any = None) -> None:
        """q* (n,) rad, q̇* (n,) rad/s, q̈* (n,) rad/s² (None: zero)."""
        self.q_ref = _vec(value, self.n, f"{self.name} target")
        self.qd_ref = np.zeros(self.n) if velocity is None else _vec(velocity, self.n,
                                                                     f"{self.name} velocity")
        self.qdd_ref = np.zeros(self.n) if acceleration is None else _vec(
            acceleration, self.n, f"{self.name} acceleration")

    def error(self, q: np.ndarray, kin: Mapping[str, Any]) -> np.ndarray:
        if self.q_ref is None:
            self.q_ref = q[7:].copy()
        return self.q_ref - q[7:]

    def rows(self, q: np.ndarray, u: np.ndarray, kin: Mapping[str, Any]
             ) -> tuple[np.ndarray, np.ndarray]:
        nu = self.n + 6
        a = np.zeros((self.n, nu))
        a[:, 6:] = np.eye(self.n)
        e = self.error(q, kin)
        return a, self.qdd_ref + self.kd * (self.qd_ref - u[6:]) + self.kp * e


class ContactForceTask(MotionTask):
    """Ground force on one stance contact: F_c,k = F* (3 rows over the force variables, world
    axes, N; default target zero: unload the foot before lift-off). ``reference``: t -> F*
    (3,). The contact must be in the stance while the task is active."""

    space = "force"

    def __init__(self, contact: str, *, target: Any = (0.0, 0.0, 0.0), weight: float = 1.0,
                 reference: Callable[[float], Any] | None = None,
                 name: str | None = None) -> None:
        super().__init__(0.0, 0.0, weight, name or f"{contact} force")
        self.contact = str(contact)
        self.force_ref = _vec(target, 3, f"{self.name} target")
        self.force_reference = reference

    def size(self) -> int:
        return 3

    def update(self, t: float) -> None:
        """Set the target from ``reference(t)`` (nothing without a reference)."""
        if self.force_reference is not None:
            self.set_target(self.force_reference(t))

    def set_target(self, value: Any, *unused: Any) -> None:
        """F* (3,) N, world axes."""
        self.force_ref = _vec(value, 3, f"{self.name} target")

    def force_rows(self, stance: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """(A (3, 3 nc), F*) over the stacked stance forces."""
        if self.contact not in stance:
            raise InvalidInputError(f"{self.name}: contact {self.contact!r} is not in the "
                                    f"stance {tuple(stance)}")
        a = np.zeros((3, 3 * len(stance)))
        k = list(stance).index(self.contact)
        a[:, 3 * k:3 * k + 3] = np.eye(3)
        return a, self.force_ref.copy()

    def error(self, q: np.ndarray, kin: Mapping[str, Any]) -> np.ndarray:
        """Not defined from q alone: the force is a decision variable (zeros (0,))."""
        return np.zeros(0)
