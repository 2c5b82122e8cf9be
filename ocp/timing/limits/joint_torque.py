"""Joint torque limits |τ_j| <= τ_max,j (N m) by the chain's inverse dynamics along the path.

τ = M q̈ + C(q, q̇) q̇ + g + τ_f(q̇) with q̇ = q' ṡ, q̈ = q' s̈ + q'' ṡ²:
τ = (M q') u + (M q'' + C(q, q') q') x + g + τ_f(q' √x). The friction term is nonlinear in x:
the rows evaluate it at an estimate of the speed profile (``PathSamples.x_estimate``, the
previous TOPP-RA pass), the exact check at the profile itself.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ocp.timing.limits.base import LimitBase, LimitRows, joint_limit_vector
from ocp.timing.robot import ChainDynamics
from ocp.timing.samples import PathSamples, chain_functions, friction_torques
from solvers.checks import boolean
from solvers.errors import InvalidInputError

__all__ = ["JointTorqueLimit"]


class JointTorqueLimit(LimitBase):
    """|τ_j| <= tau_max[j] for every joint with a finite limit.

    Args:
        chain: the chain whose inverse dynamics give τ (n joints).
        tau_max: (n,) limits in N m (inf: none) or a scalar; default ``chain.tau_max``.
        friction: include the chain's friction torques (if it has any).
    """

    name = "torque"
    unit = "N m"
    order = 2
    homogeneous = False

    def __init__(self, chain: ChainDynamics, tau_max: Any = None, friction: bool = True,
                 ) -> None:
        if not (hasattr(chain, "tau_max") and hasattr(chain, "n")):
            raise InvalidInputError(f"chain: a torque limit needs a chain (with n and tau_max), "
                                    f"got {type(chain).__name__}")
        self.chain = chain
        arr, self.n = joint_limit_vector(chain.tau_max if tau_max is None else tau_max,
                                         chain.n, "tau_max")
        self.joints = np.flatnonzero(np.isfinite(arr))
        self.bound = arr[self.joints]
        self.friction = boolean(friction, "friction") and chain_functions(chain)[1] is not None
        self.uses_speed_estimate = self.friction

    def rows(self, samples: PathSamples) -> LimitRows:
        """-tau_max <= (M q') u + (M q'' + C q') x + g (+ τ_f at the speed estimate)."""
        assert self.chain is not None
        a, b, g, _ = samples.chain_terms(self.chain)
        static = g
        if self.friction and samples.x_estimate is not None:
            sd = np.sqrt(np.maximum(samples.x_estimate, 0.0))[..., None]
            fr = friction_torques(self.chain, samples.dq * sd)
            if fr is not None:
                static = static + fr
        j = self.joints
        return a[..., j], b[..., j], static[..., j], -self.bound, self.bound

    def torques(self, samples: PathSamples, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """τ (S + (n,)), N m, at the samples with ṡ² = x and s̈ = u."""
        assert self.chain is not None
        a, b, g, _ = samples.chain_terms(self.chain)
        tau = a * u[..., None] + b * x[..., None] + g
        if self.friction:
            sd = np.sqrt(np.maximum(x, 0.0))[..., None]
            fr = friction_torques(self.chain, samples.dq * sd)
            if fr is not None:
                tau = tau + fr
        return tau

    def normalized(self, samples: PathSamples, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """τ_j / tau_max_j."""
        return self.torques(samples, x, u)[..., self.joints] / self.bound

    def static_load(self, samples: PathSamples) -> np.ndarray:
        """Gravity torques g(q) of the limited joints, N m."""
        assert self.chain is not None
        return samples.chain_terms(self.chain)[2][..., self.joints]
