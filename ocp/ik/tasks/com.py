"""``ComTask``: the centre of mass of the chain."""

from __future__ import annotations

from typing import Any

import numpy as np

from ocp.ik.tasks.arguments import finite_vector as _vector
from ocp.ik.tasks.base import Task
from solvers.errors import InvalidInputError

__all__ = ["ComTask"]


class ComTask(Task):
    """Centre of mass of the chain (world frame, m); ``axes`` selects components (e.g. "xy").

    Needs a chain with masses (``chain.com``).
    """

    goal = True

    def __init__(self, target: Any, *, axes: str = "xyz", weight: Any = 1.0, gain: float = 1.0,
                 name: str = "", goal: bool | None = None) -> None:
        super().__init__(weight=weight, gain=gain, name=name, goal=goal)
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
