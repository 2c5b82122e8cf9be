"""Pose tasks of one frame: ``FrameTask`` (6 rows), ``PositionTask`` and ``OrientationTask``
(3 rows each), world frame."""

from __future__ import annotations

from typing import Any

import numpy as np

from ocp.ik.tasks.arguments import finite_vector as _vector
from ocp.ik.tasks.arguments import frame_key as _frame_key
from ocp.ik.tasks.arguments import rotation as _rotation
from ocp.ik.tasks.arguments import transform as _transform
from ocp.ik.tasks.base import Task
from ocp.ik.tasks.rotations import rotation_log, rotvec_rate_inverse_body
from ocp.ik.tasks.rotations import skew as _skew

__all__ = ["FrameTask", "OrientationTask", "PositionTask"]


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
                 exact_rotation: bool = True, name: str = "", goal: bool | None = None) -> None:
        super().__init__(weight=weight, gain=gain, name=name, goal=goal)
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
