"""``RelativePoseTask``: the pose of one frame relative to another."""

from __future__ import annotations

from typing import Any

import numpy as np

from ocp.ik.tasks.arguments import frame_key as _frame_key
from ocp.ik.tasks.arguments import transform as _transform
from ocp.ik.tasks.base import Task
from ocp.ik.tasks.rotations import rotation_log, rotvec_rate_inverse_body
from ocp.ik.tasks.rotations import skew as _skew
from solvers.errors import InvalidInputError

__all__ = ["RelativePoseTask"]


class RelativePoseTask(Task):
    """Pose of frame b relative to frame a, T_ab = T_a⁻¹ T_b, in frame a (6 rows).

    Error [p_ab* - p_ab; log(C_ab* C_abᵀ)], expressed in frame a. Jacobian:
    ṗ_ab = C_aᵀ(v_b - v_a + [p_b - p_a]x ω_a), ω_ab = C_aᵀ(ω_b - ω_a).
    """

    goal = True
    dim = 6

    def __init__(self, target: Any, frame_a: int | None, frame_b: int | None, *,
                 weight: Any = 1.0, gain: float = 1.0, exact_rotation: bool = True,
                 name: str = "", goal: bool | None = None) -> None:
        super().__init__(weight=weight, gain=gain, name=name, goal=goal)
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
