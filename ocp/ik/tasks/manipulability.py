"""``ManipulabilityTask``: singularity avoidance through Yoshikawa's manipulability."""

from __future__ import annotations

from typing import Any

import numpy as np

from ocp.ik.tasks.arguments import frame_key as _frame_key
from ocp.ik.tasks.base import Task
from solvers.errors import InvalidInputError

__all__ = ["ManipulabilityTask"]


class ManipulabilityTask(Task):
    """Singularity avoidance through Yoshikawa's manipulability w(q) = sqrt(det(J Jᵀ)).

    ``mode="maximize"``: equality rows Δq = gain ∇w(q) / max(w, ε) (gradient ascent on log w;
    put it at the lowest priority). ``mode="threshold"``: one inequality row
    ∇wᵀ Δq >= gain (w_min - w), keeping w above ``w_min`` to first order.
    ∇w comes from ∂w/∂q_i = w tr((JJᵀ)⁻¹ (∂J/∂q_i) Jᵀ), with ∂J/∂q from the compiled chain.
    """

    def __init__(self, frame: int | None = None, *, mode: str = "maximize", w_min: float = 0.0,
                 gain: float = 0.1, weight: Any = 1.0, rows: str = "all",
                 name: str = "", goal: bool | None = None) -> None:
        super().__init__(weight=weight, gain=gain, name=name, goal=goal)
        if mode not in ("maximize", "threshold"):
            raise InvalidInputError(f"{self.name} mode: expected 'maximize' or 'threshold', "
                                    f"got {mode!r}")
        if rows not in ("all", "position", "orientation"):
            raise InvalidInputError(f"{self.name} rows: expected 'all', 'position' or "
                                    f"'orientation', got {rows!r}")
        if mode == "maximize" and self.goal:
            raise InvalidInputError(f"{self.name}: mode 'maximize' has no target to reach and "
                                    "cannot be a goal; use mode='threshold' for a requirement")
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

    def cost(self, q: np.ndarray, kin: dict) -> float:
        """Non-goal cost of iterative IK: -log w (``maximize``, w floored at 1e-12) or
        ½ min(0, w - w_min)² (``threshold``)."""
        w, _ = self.value_and_gradient(kin)
        if self.mode == "threshold":
            return 0.5 * min(0.0, w - self.w_min) ** 2
        return -float(np.log(max(w, 1e-12)))
