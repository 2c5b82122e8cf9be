"""Limits of time parametrisation as objects: one class per limit kind, one file each.

``PathLimit`` is the protocol (rows over the path samples, the exact ratio, unit); the four
kinds the toolbox ships are ``JointVelocityLimit``, ``JointAccelerationLimit``,
``JointTorqueLimit`` (inverse dynamics, friction included) and ``ToolSpeedLimit``; the
third-order ones of ``parametrize_jerk`` (``ThirdOrderLimit``): ``JerkLimit`` (joint jerk)
and ``ToolJerkLimit`` (tool-position jerk).
``limits_from_keywords`` builds them from ``parametrize``'s keyword form.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ocp.timing.limits.base import LimitBase, LimitRows, PathLimit, joint_limit_vector
from ocp.timing.limits.jerk import JerkLimit, ThirdOrderLimit
from ocp.timing.limits.joint_acceleration import JointAccelerationLimit
from ocp.timing.limits.joint_torque import JointTorqueLimit
from ocp.timing.limits.joint_velocity import JointVelocityLimit
from ocp.timing.limits.tool_jerk import ToolJerkLimit
from ocp.timing.limits.tool_speed import ToolSpeedLimit
from ocp.timing.robot import ChainDynamics
from solvers.checks import boolean, vector
from solvers.errors import InvalidInputError

__all__ = ["JerkLimit", "JointAccelerationLimit", "JointTorqueLimit", "JointVelocityLimit",
           "LimitBase", "LimitRows", "PathLimit", "ThirdOrderLimit", "ToolJerkLimit",
           "ToolSpeedLimit", "joint_limit_vector",
           "limits_from_keywords"]


def _finite(value: Any, n: int, name: str) -> np.ndarray | None:
    if value is None:
        return None
    arr, _ = joint_limit_vector(value, n, name)
    return None if np.all(np.isinf(arr)) else arr


def limits_from_keywords(n: int, chain: ChainDynamics | None = None, *, qd_max: Any = None,
                         qdd_max: Any = None, tau_max: Any = None,
                         ee_speed_max: float | None = None,
                         friction: bool = True) -> list[PathLimit]:
    """The limit objects of ``parametrize``'s keywords (None or all-inf: no limit), in the
    order acceleration, velocity, tool speed, torque; torque and tool speed need ``chain``."""
    vel = _finite(qd_max, n, "qd_max")
    acc = _finite(qdd_max, n, "qdd_max")
    tau = _finite(tau_max, n, "tau_max")
    ee = None if ee_speed_max is None else float(vector(ee_speed_max, 1, "ee_speed_max")[0])
    ee = None if ee == np.inf else ee            # inf: no limit; NaN is refused above
    if ee is not None and not ee > 0:
        raise InvalidInputError(f"ee_speed_max: expected > 0, got {ee_speed_max}")
    friction = boolean(friction, "friction")
    if (tau is not None or ee is not None) and chain is None:
        raise InvalidInputError("tau_max and ee_speed_max need a chain")
    out: list[PathLimit] = []
    if acc is not None:
        out.append(JointAccelerationLimit(acc))
    if vel is not None:
        out.append(JointVelocityLimit(vel))
    if ee is not None:
        assert chain is not None
        out.append(ToolSpeedLimit(chain, ee))
    if tau is not None:
        assert chain is not None
        out.append(JointTorqueLimit(chain, tau, friction=friction))
    return out
