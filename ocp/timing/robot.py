"""What time parametrisation, tracking and the controllers call on a robot.

``models.chain.SerialChain`` (and every chain built by ``models.robots``) satisfies both
protocols; any object with these methods (CasADi symbols in, symbols out; numbers in, numbers
out) can stand in for it.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

__all__ = ["ChainDynamics", "ChainKinematics"]


class ChainKinematics(Protocol):
    """Kinematics of a chain of n joints (q (n,) in rad or m)."""

    @property
    def n(self) -> int:
        """Number of joint coordinates."""
        ...

    def __hash__(self) -> int:
        """Chains are hashable (their compiled functions are cached per chain)."""
        ...

    def fk(self, q: Any) -> Any:
        """Tool pose (4, 4) at joint position q (n,)."""
        ...

    def jacobian(self, q: Any) -> Any:
        """Tool Jacobian (6, n): rows linear velocity (m/s), then angular (rad/s)."""
        ...

    def jdot_qdot(self, q: Any, qd: Any) -> Any:
        """J̇(q, q̇) q̇ (6,), m/s² then rad/s²."""
        ...


class ChainDynamics(ChainKinematics, Protocol):
    """Rigid-body dynamics M(q) q̈ + b(q, q̇) + g(q) + τ_f(q̇) = τ of a chain (N m)."""

    @property
    def tau_max(self) -> np.ndarray:
        """Joint torque limits (n,), N m (inf: none)."""
        ...

    def mass_matrix(self, q: Any) -> Any:
        """Joint-space inertia M(q) (n, n)."""
        ...

    def bias(self, q: Any, qd: Any) -> Any:
        """Coriolis and centrifugal torques b(q, q̇) = C(q, q̇) q̇ (n,)."""
        ...

    def gravity(self, q: Any) -> Any:
        """Gravity torques g(q) (n,)."""
        ...

    def friction_torque(self, qd: Any) -> Any:
        """Joint friction torques τ_f(q̇) (n,) (zeros for a frictionless chain)."""
        ...

    def batch(self, name: str, *arrays: Any) -> Any:
        """The chain function ``name`` ("fk", "rnea", ...) over rows of (K, ·) arrays."""
        ...
