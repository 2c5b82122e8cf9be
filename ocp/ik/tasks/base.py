"""``Task``: the base class of the IK tasks."""

from __future__ import annotations

from typing import Any

import numpy as np

from ocp.ik.tasks.arguments import gain as _gain
from solvers.errors import InvalidInputError

__all__ = ["Task"]


class Task:
    """Base class of IK tasks.

    Attributes:
        name: label. kind: "eq" or "ineq".
        goal: what iterative IK (``ocp.ik.solve_ik``) does with the task. A goal task defines
            the solution: its error must reach zero (``tol``), and attempts are ranked by the
            goal errors level by level. A non-goal task shapes the solution: once every goal
            is met, ``solve_ik`` lowers the non-goal costs (:meth:`cost`), level by level,
            over the configurations that keep the goals met. Defaults: pose, position,
            orientation, relative-pose and centre-of-mass tasks and joint-position limits are
            goals; posture, manipulability and joint-velocity limits are not. Pass
            ``goal=False`` to make e.g. an orientation a preference instead of a requirement.
            Differential IK (one HQP step) does not read it.
        weight: scalar or per-row weights inside its level. gain: fraction of the error
            removed per step (equalities).
    """

    kind = "eq"
    goal = False
    dim = 0

    def __init__(self, *, weight: Any = 1.0, gain: float = 1.0, name: str = "",
                 goal: bool | None = None) -> None:
        self.weight = weight
        self.gain = _gain(gain, f"{type(self).__name__} gain")
        self.name = name or type(self).__name__
        if goal is not None:
            if not isinstance(goal, (bool, np.bool_)):
                raise InvalidInputError(f"{self.name} goal: expected True or False, got "
                                        f"{goal!r}")
            self.goal = bool(goal)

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

    def cost(self, q: np.ndarray, kin: dict) -> float:
        """What iterative IK lowers for a non-goal task: ½ ||W e||² (units of the error
        squared; W the per-row weights)."""
        e = self.weights() * self.error(q, kin)
        return 0.5 * float(e @ e)
