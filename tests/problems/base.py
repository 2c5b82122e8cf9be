"""The record of a published problem: how to build it, its source and its optimum."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import casadi as ca

from models import Model
from ocp.problem import OCP


@dataclass(frozen=True)
class Problem:
    """A published optimal control problem.

    Attributes:
        name: short identifier (the test id).
        build: () -> OCP, built with the toolbox's public API.
        optimum: the published (or independently recomputed) optimal value.
        rtol: relative tolerance the source supports (its printed digits, or the accuracy
            of the independent recomputation).
        source: citation.
        value: trajectory -> the objective the source reports (default: the cost).
    """

    name: str
    build: Callable[[], OCP]
    optimum: float
    rtol: float
    source: str
    value: Callable[[Any], float] | None = None

    def objective(self, traj: Any) -> float:
        """The value to compare with ``optimum``."""
        return float(traj.cost if self.value is None else self.value(traj))


def model(name: str, nx: int, nu: int, rhs: Callable[[Any, Any], Any], **options: Any) -> Model:
    """A ``Model`` from ẋ = rhs(x, u) (x (nx,), u (nu,) SX)."""
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u", nu)
    return Model.from_expressions(name, x, u, ca.vertcat(*rhs(x, u)), **options)
