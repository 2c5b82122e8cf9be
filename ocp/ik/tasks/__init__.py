"""Kinematic tasks on a ``SerialChain`` for differential and iterative IK.

The unknown of every IK step is the joint displacement Δq = q̇ Δt (rad or m, shape (n,)). A
task contributes, at the configuration q, either

* equality rows ``A Δq = b`` with ``b = gain · e + Δt · (feed-forward)``: e is the task error
  (target minus current value) and ``gain`` in (0, 1] the fraction of it to remove per step
  (1 is a full Newton step), or
* inequality rows ``l <= C Δq <= u`` (joint-position and joint-velocity limits, a floor on
  the manipulability).

Frames: ``frame=None`` is the chain's tool frame, ``frame=i`` (1..n) the link frame i,
``frame=0`` the base frame; an optional fixed ``offset`` (4, 4) is applied on the right
(a point or frame fixed to that link). Poses and errors are in the world frame unless a task
says otherwise. Orientation error (Hutter 2018, iterative IK): Δφ = log(C* Cᵀ), the rotation
vector (world frame) that takes C to C*. Its rate is Δφ̇ = -E⁻¹(Δφ) ω with E⁻¹ the inverse of
the body-frame rotation-vector rate matrix (``models.spatial.rotvec_rate_matrix_inverse(.,
"body")``); the orientation rows use E⁻¹ J_ω, so a full step is an exact Newton step.

A task asks the stack for kinematic quantities by key (``needs``); the stack evaluates them all
in one compiled CasADi Function per configuration, so no graph is built inside an IK loop.
Floating-base chains plug in the same way: a provider of the same keys for their generalised
velocity is all a task needs.
"""

from __future__ import annotations

from ocp.ik.tasks.base import Task
from ocp.ik.tasks.com import ComTask
from ocp.ik.tasks.frame import FrameTask, OrientationTask, PositionTask
from ocp.ik.tasks.limits import JointLimitTask, JointVelocityTask
from ocp.ik.tasks.manipulability import ManipulabilityTask
from ocp.ik.tasks.posture import PostureTask
from ocp.ik.tasks.relative import RelativePoseTask
from ocp.ik.tasks.rotations import rotation_log, rotvec_rate_inverse_body

__all__ = ["ComTask", "FrameTask", "JointLimitTask", "JointVelocityTask", "ManipulabilityTask",
           "OrientationTask", "PositionTask", "PostureTask", "RelativePoseTask", "Task",
           "rotation_log", "rotvec_rate_inverse_body"]
