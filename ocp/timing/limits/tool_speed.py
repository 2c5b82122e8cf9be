"""Tool (end-effector) linear speed limit ‖J_v(q) q̇‖ <= v_max (m/s): ‖J_v q'‖² x <= v_max²."""

from __future__ import annotations

import numpy as np

from ocp.timing.limits.base import LimitBase, LimitRows
from ocp.timing.robot import ChainDynamics
from ocp.timing.samples import PathSamples
from solvers.errors import InvalidInputError

__all__ = ["ToolSpeedLimit"]


class ToolSpeedLimit(LimitBase):
    """‖v_tool‖ <= speed_max, the linear speed of the chain's tool point (its ``fk`` frame).

    Args:
        chain: the chain (its ``jacobian``: linear rows first).
        speed_max: the limit, m/s (> 0).
    """

    name = "ee_speed"
    unit = "m/s"
    order = 1

    def __init__(self, chain: ChainDynamics, speed_max: float) -> None:
        if chain is None:
            raise InvalidInputError("a tool speed limit needs a chain")
        v = float(speed_max)
        if not v > 0:
            raise InvalidInputError(f"ee_speed_max: expected > 0, got {speed_max}")
        self.chain = chain
        self.n = chain.n
        self.joints = np.array([-1])
        self.bound = np.array([v])

    def rows(self, samples: PathSamples) -> LimitRows:
        """‖J_v q'‖² x <= speed_max²."""
        assert self.chain is not None
        jv = samples.chain_terms(self.chain)[3]
        e = np.sum(jv ** 2, axis=-1)[..., None]
        zero = np.zeros_like(e)
        return zero, e, zero, np.array([-np.inf]), self.bound ** 2

    def normalized(self, samples: PathSamples, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """‖J_v q'‖ ṡ / speed_max (>= 0)."""
        assert self.chain is not None
        jv = samples.chain_terms(self.chain)[3]
        sd = np.sqrt(np.maximum(x, 0.0))[..., None]
        return np.sqrt(np.sum(jv ** 2, axis=-1))[..., None] * sd / self.bound
