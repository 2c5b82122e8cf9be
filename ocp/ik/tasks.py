"""Kinematic tasks on a ``SerialChain`` for differential and iterative IK.

The unknown of every IK step is the joint displacement Δq = q̇ Δt (rad or m, shape (n,)). A
task contributes, at the configuration q, either

* equality rows ``A Δq = b`` with ``b = gain · e + Δt · (feed-forward)``: e is the task error
  (target minus current value) and ``gain`` in (0, 1] the fraction of it to remove per step
  (1 is a full Newton step), or
* inequality rows ``l <= C Δq <= u`` (joint-position and joint-velocity limits, a floor on
  the manipulability).

Frames: ``frame=None`` is the chain's tool frame, ``frame=i`` (1..n) the link frame i,
``frame=0`` the base frame; an optional fixed ``offset`` (4, 4) is applied on the right
(a point or frame fixed to that link). Poses and errors are in the world frame unless a task
says otherwise. Orientation error (Hutter 2018, iterative IK): Δφ = log(C* Cᵀ), the rotation
vector (world frame) that takes C to C*. Its rate is Δφ̇ = -E⁻¹(Δφ) ω with E⁻¹ the inverse of
the body-frame rotation-vector rate matrix (``models.spatial.rotvec_rate_matrix_inverse(.,
"body")``); the orientation rows use E⁻¹ J_ω, so a full step is an exact Newton step.

A task asks the stack for kinematic quantities by key (``needs``); the stack evaluates them all
in one compiled CasADi Function per configuration, so no graph is built inside an IK loop.
Floating-base chains plug in the same way: a provider of the same keys for their generalised
velocity is all a task needs.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from solvers.checks import vector
from solvers.errors import DimensionError, InvalidInputError, NonFiniteError

__all__ = ["ComTask", "FrameTask", "JointLimitTask", "JointVelocityTask", "ManipulabilityTask",
           "OrientationTask", "PositionTask", "PostureTask", "RelativePoseTask", "Task",
           "rotation_log", "rotvec_rate_inverse_body"]


# ---------------------------------------------------------------------- rotation helpers
def rotation_log(C: np.ndarray) -> np.ndarray:
    """Rotation vector φ (3,), |φ| in [0, π], of a rotation matrix (numeric fast path).

    Same value as ``models.spatial.matrix_to_rotvec`` (checked in the tests); written for
    numpy arrays only, without input checks, for inner IK loops.
    """
    tr = C[0, 0] + C[1, 1] + C[2, 2]
    v = 0.5 * np.array([C[2, 1] - C[1, 2], C[0, 2] - C[2, 0], C[1, 0] - C[0, 1]])
    s = float(np.sqrt(v @ v))
    c = 0.5 * (tr - 1.0)
    theta = float(np.arctan2(s, c))
    if theta < 1e-6:
        return v * (1.0 + theta * theta / 6.0)
    if theta < np.pi - 1e-4:
        return v * (theta / s)
    # near π: axis from the symmetric part, sign from the skew part
    B = 0.5 * (C + C.T) - c * np.eye(3)
    k = int(np.argmax(np.diag(B)))
    axis = B[:, k] / np.sqrt(max(B[k, k], 1e-300))
    axis /= np.linalg.norm(axis)
    if axis @ v < 0:
        axis = -axis
    return theta * axis


def rotvec_rate_inverse_body(phi: np.ndarray) -> np.ndarray:
    """E⁻¹ (3, 3) with φ̇ = E⁻¹ ω_body for C = exp([φ]x): I + ½[φ]x + c(θ)[φ]x²,
    c = 1/θ² - cot(θ/2)/(2θ) (inverse right Jacobian of SO(3)); numeric fast path."""
    t2 = float(phi @ phi)
    K = np.array([[0.0, -phi[2], phi[1]], [phi[2], 0.0, -phi[0]], [-phi[1], phi[0], 0.0]])
    if t2 < 1e-8:
        c = 1.0 / 12.0 + t2 / 720.0
    else:
        t = np.sqrt(t2)
        c = 1.0 / t2 - np.cos(t / 2) / (2 * t * np.sin(t / 2))
    return np.eye(3) + 0.5 * K + c * (K @ K)


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _transform(value: Any, name: str) -> np.ndarray:
    try:
        T = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name}: expected a (4, 4) homogeneous transform") from exc
    if T.shape != (4, 4):
        raise DimensionError(f"{name}: expected shape (4, 4), got {T.shape}")
    if not np.all(np.isfinite(T)):
        raise NonFiniteError(f"{name}: expected finite values")
    if not _is_rotation(T[:3, :3]):
        raise InvalidInputError(f"{name}: the rotation part is not a rotation matrix")
    return T


def _is_rotation(R: np.ndarray) -> bool:
    """Orthonormal to 1e-6 with determinant +1 (cheap check for inner loops)."""
    if float(np.abs(R.T @ R - _EYE3).max()) > 1e-6:
        return False
    return float(R[0] @ np.cross(R[1], R[2])) > 0


_EYE3 = np.eye(3)


def _rotation(value: Any, name: str) -> np.ndarray:
    try:
        R = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name}: expected a (3, 3) rotation matrix") from exc
    if R.shape != (3, 3):
        raise DimensionError(f"{name}: expected shape (3, 3), got {R.shape}")
    if not np.all(np.isfinite(R)) or not _is_rotation(R):
        raise InvalidInputError(f"{name}: expected a rotation matrix")
    return R


def _vector(value: Any, n: int, name: str) -> np.ndarray:
    """A finite vector (n,) (a scalar is repeated), through the toolbox's one check."""
    return vector(value, n, name, allow_inf=False)

def _gain(value: Any, name: str) -> float:
    g = float(value)
    if not (np.isfinite(g) and g > 0):
        raise InvalidInputError(f"{name}: expected a number > 0, got {value!r}")
    return g


def _frame_key(frame: Any) -> int | None:
    if frame is None:
        return None
    if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)) or frame < 0:
        raise InvalidInputError(f"frame: expected None (tool), 0 (base) or a link index >= 1, "
                                f"got {frame!r}")
    return int(frame)


# ---------------------------------------------------------------------- base class
class Task:
    """Base class of IK tasks.

    Attributes:
        name: label. kind: "eq" or "ineq". goal: whether iterative IK must drive its error to
        zero (pose-like tasks) or it only shapes the solution (posture, manipulability, limits).
        weight: scalar or per-row weights inside its level. gain: fraction of the error
        removed per step (equalities).
    """

    kind = "eq"
    goal = False
    dim = 0

    def __init__(self, *, weight: Any = 1.0, gain: float = 1.0, name: str = "") -> None:
        self.weight = weight
        self.gain = _gain(gain, f"{type(self).__name__} gain")
        self.name = name or type(self).__name__

    def needs(self) -> list[tuple[Any, ...]]:
        """Keys of the kinematic quantities this task reads."""
        return []

    def bind(self, n: int) -> None:
        """Check the task against a chain with n joints (called by the stack)."""
        self.bind_weight_check()

    def bind_weight_check(self) -> None:
        """Check ``weight``: a positive scalar or ``dim`` positive numbers."""
        w = np.asarray(self.weight, dtype=float).reshape(-1)
        if w.size not in (1, self.dim) or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise InvalidInputError(f"{self.name} weight: expected a positive scalar or "
                                    f"{self.dim} positive numbers, got {self.weight!r}")

    def weights(self) -> np.ndarray:
        """Per-row weights, (dim,)."""
        w = np.asarray(self.weight, dtype=float).reshape(-1)
        return np.broadcast_to(w, (self.dim,)).copy() if w.size == 1 else w

    def error(self, q: np.ndarray, kin: dict) -> np.ndarray:
        """Task error e (dim,) at q (target minus current), in the task's coordinates."""
        raise NotImplementedError

    def rows(self, q: np.ndarray, kin: dict, dt: float) -> tuple[np.ndarray, ...]:
        """(A, b) for an equality task, (C, l, u) for an inequality task, at q."""
        raise NotImplementedError


# ---------------------------------------------------------------------- pose tasks
class FrameTask(Task):
    """Pose of a frame: position (3) and orientation (3) rows, world frame.

    Args:
        target: (4, 4) desired pose T* of the frame in the world.
        frame: None (tool), 0 (base) or link index 1..n. offset: (4, 4) fixed transform from
            that frame to the controlled frame.
        weight: scalar or (6,) weights (position rows first).
        gain: fraction of the error removed per step (1: Newton step).
        feedforward: (6,) desired twist [v; ω] (m/s, rad/s, world frame) added as Δt · twist.
        exact_rotation: use E⁻¹(Δφ) J_ω for the orientation rows (exact Newton); False uses J_ω
            as in Hutter 2018's iterative IK.

    Error e = [p* - p; log(C* Cᵀ)] (m, rad).
    """

    goal = True
    _mask = np.ones(6, dtype=bool)

    def __init__(self, target: Any = None, frame: int | None = None, *, offset: Any = None,
                 weight: Any = 1.0, gain: float = 1.0, feedforward: Any = None,
                 exact_rotation: bool = True, name: str = "") -> None:
        super().__init__(weight=weight, gain=gain, name=name)
        self.frame = _frame_key(frame)
        self.offset = None if offset is None else _transform(offset, f"{self.name} offset")
        self.exact_rotation = exact_rotation
        self.dim = int(self._mask.sum())
        self._target = np.eye(4)
        if target is not None:
            self.target = target
        self.feedforward = feedforward

    @property
    def target(self) -> np.ndarray:
        """The desired pose (4, 4)."""
        return self._target

    @target.setter
    def target(self, value: Any) -> None:
        self._target = _transform(value, f"{self.name} target")

    @property
    def feedforward(self) -> np.ndarray | None:
        """Desired twist (6,) [v; ω] of the frame, or None."""
        return self._ff

    @feedforward.setter
    def feedforward(self, value: Any) -> None:
        self._ff = None if value is None else _vector(value, 6, f"{self.name} feedforward")

    def needs(self) -> list[tuple[Any, ...]]:
        return [("pose", self.frame)]

    def pose(self, kin: dict) -> tuple[np.ndarray, np.ndarray]:
        """Current pose T (4, 4) and geometric Jacobian J (6, n) of the controlled frame."""
        T, J = kin[("pose", self.frame)]
        if self.offset is None:
            return T, J
        T2 = T @ self.offset
        r = T[:3, :3] @ self.offset[:3, 3]
        J2 = J.copy()
        J2[:3] -= _skew(r) @ J[3:]
        return T2, J2

    def _full_error(self, T: np.ndarray) -> np.ndarray:
        Ts = self._target
        e = np.empty(6)
        e[:3] = Ts[:3, 3] - T[:3, 3]
        e[3:] = rotation_log(Ts[:3, :3] @ T[:3, :3].T)
        return e

    def error(self, q: np.ndarray, kin: dict) -> np.ndarray:
        T, _ = self.pose(kin)
        return self._full_error(T)[self._mask]

    def rows(self, q: np.ndarray, kin: dict, dt: float) -> tuple[np.ndarray, np.ndarray]:
        T, J = self.pose(kin)
        e = self._full_error(T)
        A = J.copy()
        ff = None if self._ff is None else self._ff.copy()
        if self.exact_rotation and self._mask[3:].any():
            Einv = rotvec_rate_inverse_body(e[3:])
            A[3:] = Einv @ J[3:]
            if ff is not None:
                ff[3:] = Einv @ ff[3:]
        b = self.gain * e
        if ff is not None:
            b = b + dt * ff
        m = self._mask
        return A[m], b[m]


class PositionTask(FrameTask):
    """Position of a frame's origin (3 rows, world frame); ``target`` is a (3,) point (m)."""

    _mask = np.array([True, True, True, False, False, False])

    @property
    def target(self) -> np.ndarray:
        """The desired position (3,)."""
        return self._target[:3, 3].copy()

    @target.setter
    def target(self, value: Any) -> None:
        T = np.eye(4)
        T[:3, 3] = _vector(value, 3, f"{self.name} target")
        self._target = T

    @property
    def feedforward(self) -> np.ndarray | None:
        """Desired linear velocity (3,), or None."""
        return None if self._ff is None else self._ff[:3]

    @feedforward.setter
    def feedforward(self, value: Any) -> None:
        if value is None:
            self._ff = None
        else:
            self._ff = np.concatenate([_vector(value, 3, f"{self.name} feedforward"),
                                       np.zeros(3)])


class OrientationTask(FrameTask):
    """Orientation of a frame (3 rows, world frame); ``target`` is a (3, 3) rotation."""

    _mask = np.array([False, False, False, True, True, True])

    @property
    def target(self) -> np.ndarray:
        """The desired rotation (3, 3)."""
        return self._target[:3, :3].copy()

    @target.setter
    def target(self, value: Any) -> None:
        T = np.eye(4)
        T[:3, :3] = _rotation(value, f"{self.name} target")
        self._target = T

    @property
    def feedforward(self) -> np.ndarray | None:
        """Desired angular velocity (3,), or None."""
        return None if self._ff is None else self._ff[3:]

    @feedforward.setter
    def feedforward(self, value: Any) -> None:
        if value is None:
            self._ff = None
        else:
            self._ff = np.concatenate([np.zeros(3),
                                       _vector(value, 3, f"{self.name} feedforward")])


class RelativePoseTask(Task):
    """Pose of frame b relative to frame a, T_ab = T_a⁻¹ T_b, in frame a (6 rows).

    Error [p_ab* - p_ab; log(C_ab* C_abᵀ)], expressed in frame a. Jacobian:
    ṗ_ab = C_aᵀ(v_b - v_a + [p_b - p_a]x ω_a), ω_ab = C_aᵀ(ω_b - ω_a).
    """

    goal = True
    dim = 6

    def __init__(self, target: Any, frame_a: int | None, frame_b: int | None, *,
                 weight: Any = 1.0, gain: float = 1.0, exact_rotation: bool = True,
                 name: str = "") -> None:
        super().__init__(weight=weight, gain=gain, name=name)
        self.frame_a = _frame_key(frame_a)
        self.frame_b = _frame_key(frame_b)
        if self.frame_a == self.frame_b:
            raise InvalidInputError(f"{self.name}: frame_a and frame_b must differ, both are "
                                    f"{frame_a!r}")
        self.exact_rotation = exact_rotation
        self.target = target

    @property
    def target(self) -> np.ndarray:
        """Desired relative pose T_ab* (4, 4)."""
        return self._target

    @target.setter
    def target(self, value: Any) -> None:
        self._target = _transform(value, f"{self.name} target")

    def needs(self) -> list[tuple[Any, ...]]:
        return [("pose", self.frame_a), ("pose", self.frame_b)]

    def relative(self, kin: dict) -> tuple[np.ndarray, np.ndarray]:
        """T_ab (4, 4) and its Jacobian (6, n) in frame a."""
        Ta, Ja = kin[("pose", self.frame_a)]
        Tb, Jb = kin[("pose", self.frame_b)]
        Ca = Ta[:3, :3]
        r = Tb[:3, 3] - Ta[:3, 3]
        Tab = np.eye(4)
        Tab[:3, :3] = Ca.T @ Tb[:3, :3]
        Tab[:3, 3] = Ca.T @ r
        J = np.empty_like(Ja)
        J[:3] = Ca.T @ (Jb[:3] - Ja[:3] + _skew(r) @ Ja[3:])
        J[3:] = Ca.T @ (Jb[3:] - Ja[3:])
        return Tab, J

    def error(self, q: np.ndarray, kin: dict) -> np.ndarray:
        Tab, _ = self.relative(kin)
        e = np.empty(6)
        e[:3] = self._target[:3, 3] - Tab[:3, 3]
        e[3:] = rotation_log(self._target[:3, :3] @ Tab[:3, :3].T)
        return e

    def rows(self, q: np.ndarray, kin: dict, dt: float) -> tuple[np.ndarray, np.ndarray]:
        Tab, J = self.relative(kin)
        e = np.empty(6)
        e[:3] = self._target[:3, 3] - Tab[:3, 3]
        e[3:] = rotation_log(self._target[:3, :3] @ Tab[:3, :3].T)
        A = J.copy()
        if self.exact_rotation:
            A[3:] = rotvec_rate_inverse_body(e[3:]) @ J[3:]
        return A, self.gain * e


class ComTask(Task):
    """Centre of mass of the chain (world frame, m); ``axes`` selects components (e.g. "xy").

    Needs a chain with masses (``chain.com``).
    """

    goal = True

    def __init__(self, target: Any, *, axes: str = "xyz", weight: Any = 1.0, gain: float = 1.0,
                 name: str = "") -> None:
        super().__init__(weight=weight, gain=gain, name=name)
        if not axes or any(a not in "xyz" for a in axes) or len(set(axes)) != len(axes):
            raise InvalidInputError(f"{self.name} axes: expected distinct letters of 'xyz', got "
                                    f"{axes!r}")
        self._idx = np.array(["xyz".index(a) for a in axes])
        self.dim = len(axes)
        self.target = target

    @property
    def target(self) -> np.ndarray:
        """Desired centre of mass components, (len(axes),)."""
        return self._target

    @target.setter
    def target(self, value: Any) -> None:
        self._target = _vector(value, self.dim, f"{self.name} target")

    def needs(self) -> list[tuple[Any, ...]]:
        return [("com",)]

    def error(self, q: np.ndarray, kin: dict) -> np.ndarray:
        c, _ = kin[("com",)]
        return self._target - c[self._idx]

    def rows(self, q: np.ndarray, kin: dict, dt: float) -> tuple[np.ndarray, np.ndarray]:
        c, Jc = kin[("com",)]
        return Jc[self._idx].copy(), self.gain * (self._target - c[self._idx])


# ---------------------------------------------------------------------- joint-space tasks
class PostureTask(Task):
    """Joint posture q* (rows Δq_j = gain (q*_j - q_j) for the selected joints).

    Args:
        target: (n,) desired joint positions (or (len(joints),) with ``joints``).
        joints: indices of the joints to control (default all).
    """

    def __init__(self, target: Any, *, joints: Any = None, weight: Any = 1.0,
                 gain: float = 1.0, name: str = "") -> None:
        super().__init__(weight=weight, gain=gain, name=name)
        self.joints = None if joints is None else np.asarray(joints, dtype=int).reshape(-1)
        self._raw_target = target
        self._target: np.ndarray | None = None

    @property
    def target(self) -> np.ndarray | None:
        """Desired joint positions of the controlled joints."""
        return self._target

    @target.setter
    def target(self, value: Any) -> None:
        self._target = _vector(value, self.dim, f"{self.name} target")

    def bind(self, n: int) -> None:
        if self.joints is None:
            self._sel = np.arange(n)
        else:
            if np.any(self.joints < 0) or np.any(self.joints >= n) or \
                    len(set(self.joints.tolist())) != self.joints.size:
                raise InvalidInputError(f"{self.name} joints: expected distinct indices in "
                                        f"0..{n - 1}, got {self.joints.tolist()}")
            self._sel = self.joints
        self.dim = int(self._sel.size)
        self._A = np.eye(n)[self._sel]
        if self._target is None:
            self.target = self._raw_target
        super().bind(n)

    def error(self, q: np.ndarray, kin: dict) -> np.ndarray:
        return self._target - q[self._sel]

    def rows(self, q: np.ndarray, kin: dict, dt: float) -> tuple[np.ndarray, np.ndarray]:
        return self._A, self.gain * (self._target - q[self._sel])


class JointLimitTask(Task):
    """Joint-position limits as inequalities: gain (q_min + margin - q) <= Δq <= gain (q_max -
    margin - q). ``q_min``/``q_max`` default to the chain's."""

    kind = "ineq"

    def __init__(self, q_min: Any = None, q_max: Any = None, *, margin: float = 0.0,
                 gain: float = 1.0, weight: Any = 1.0, name: str = "") -> None:
        super().__init__(weight=weight, gain=gain, name=name)
        if self.gain > 1:
            raise InvalidInputError(f"{self.name} gain: expected a number in (0, 1], got {gain}")
        self._q_min_in, self._q_max_in = q_min, q_max
        self.margin = float(margin)

    def bind_chain(self, chain: Any) -> None:
        n = chain.n
        lo = chain.q_min if self._q_min_in is None else self._q_min_in
        hi = chain.q_max if self._q_max_in is None else self._q_max_in
        lo = np.asarray(lo, dtype=float).reshape(-1)
        hi = np.asarray(hi, dtype=float).reshape(-1)
        if lo.shape != (n,) or hi.shape != (n,):
            raise DimensionError(f"{self.name}: expected q_min, q_max of shape ({n},), got "
                                 f"{lo.shape}, {hi.shape}")
        self.q_min = lo + self.margin
        self.q_max = hi - self.margin
        if np.any(self.q_min > self.q_max):
            raise InvalidInputError(f"{self.name}: q_min + margin > q_max - margin")
        self.dim = n
        self._C = np.eye(n)

    def error(self, q: np.ndarray, kin: dict) -> np.ndarray:
        """Violation of the limits at q: q - clip(q, q_min, q_max)."""
        return q - np.clip(q, self.q_min, self.q_max)

    def rows(self, q: np.ndarray, kin: dict, dt: float) -> tuple[np.ndarray, ...]:
        return self._C, self.gain * (self.q_min - q), self.gain * (self.q_max - q)


class JointVelocityTask(Task):
    """Joint-velocity limits as inequalities: -q̇_max Δt <= Δq <= q̇_max Δt (``qd_max``
    defaults to the chain's; in iterative IK Δt = 1 s makes it a per-iteration step limit)."""

    kind = "ineq"

    def __init__(self, qd_max: Any = None, *, scale: float = 1.0, weight: Any = 1.0,
                 name: str = "") -> None:
        super().__init__(weight=weight, gain=1.0, name=name)
        self._qd_in = qd_max
        self.scale = _gain(scale, f"{self.name} scale")

    def bind_chain(self, chain: Any) -> None:
        n = chain.n
        qd = chain.qd_max if self._qd_in is None else self._qd_in
        qd = np.asarray(qd, dtype=float).reshape(-1)
        if qd.size == 1:
            qd = np.full(n, float(qd[0]))
        if qd.shape != (n,) or np.any(qd <= 0):
            raise InvalidInputError(f"{self.name}: expected qd_max of shape ({n},) with "
                                    f"positive entries, got {qd}")
        self.qd_max = self.scale * qd
        self.dim = n
        self._C = np.eye(n)

    def error(self, q: np.ndarray, kin: dict) -> np.ndarray:
        return np.zeros(self.dim)

    def rows(self, q: np.ndarray, kin: dict, dt: float) -> tuple[np.ndarray, ...]:
        return self._C, -self.qd_max * dt, self.qd_max * dt


class ManipulabilityTask(Task):
    """Singularity avoidance through Yoshikawa's manipulability w(q) = sqrt(det(J Jᵀ)).

    ``mode="maximize"``: equality rows Δq = gain ∇w(q) / max(w, ε) (gradient ascent on log w;
    put it at the lowest priority). ``mode="threshold"``: one inequality row
    ∇wᵀ Δq >= gain (w_min - w), keeping w above ``w_min`` to first order.
    ∇w comes from ∂w/∂q_i = w tr((JJᵀ)⁻¹ (∂J/∂q_i) Jᵀ), with ∂J/∂q from the compiled chain.
    """

    def __init__(self, frame: int | None = None, *, mode: str = "maximize", w_min: float = 0.0,
                 gain: float = 0.1, weight: Any = 1.0, rows: str = "all",
                 name: str = "") -> None:
        super().__init__(weight=weight, gain=gain, name=name)
        if mode not in ("maximize", "threshold"):
            raise InvalidInputError(f"{self.name} mode: expected 'maximize' or 'threshold', "
                                    f"got {mode!r}")
        if rows not in ("all", "position", "orientation"):
            raise InvalidInputError(f"{self.name} rows: expected 'all', 'position' or "
                                    f"'orientation', got {rows!r}")
        self.frame = _frame_key(frame)
        self.mode = mode
        self.kind = "eq" if mode == "maximize" else "ineq"
        self.w_min = float(w_min)
        self._rows = {"all": slice(0, 6), "position": slice(0, 3),
                      "orientation": slice(3, 6)}[rows]

    def bind(self, n: int) -> None:
        self.dim = n if self.mode == "maximize" else 1
        self._n = n
        super().bind(n)

    def needs(self) -> list[tuple[Any, ...]]:
        return [("manip", self.frame)]

    def value_and_gradient(self, kin: dict) -> tuple[float, np.ndarray]:
        """w(q) and ∇w(q) (n,)."""
        J, dJ = kin[("manip", self.frame)]
        n = self._n
        Js = J[self._rows]
        M = Js @ Js.T
        det = float(np.linalg.det(M))
        w = float(np.sqrt(max(det, 0.0)))
        if w < 1e-12:
            return w, np.zeros(n)
        X = np.linalg.solve(M, Js)  # (JJᵀ)⁻¹ J
        grad = np.empty(n)
        for i in range(n):
            dJi = dJ[:, i].reshape((6, n), order="F")[self._rows]
            grad[i] = w * float(np.sum(X * dJi))
        return w, grad

    def error(self, q: np.ndarray, kin: dict) -> np.ndarray:
        w, _ = self.value_and_gradient(kin)
        if self.mode == "threshold":
            return np.array([min(0.0, w - self.w_min)])
        return np.array([w])

    def rows(self, q: np.ndarray, kin: dict, dt: float) -> tuple[np.ndarray, ...]:
        w, grad = self.value_and_gradient(kin)
        if self.mode == "maximize":
            return np.eye(self._n), self.gain * grad / max(w, 1e-6)
        return grad.reshape(1, -1), np.array([self.gain * (self.w_min - w)]), np.array([np.inf])
