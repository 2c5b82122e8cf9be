"""Multi-task inverse kinematics with strict priorities on a ``SerialChain``.

Tasks (:mod:`ocp.ik.tasks`) are stacked in priority levels (:class:`TaskStack`) and solved for
the joint displacement with ``solvers.hqp``: differential IK (one resolved-rate step),
iterative IK (Newton steps with step-size control and random restarts, the best attempt
chosen level by level, non-goal tasks optimised within the goals), task-space
trajectory control, and Cartesian paths to joint waypoints (:mod:`ocp.ik.solve`).
"""

from ocp.ik.iterative import IKResult, random_configuration, solve_ik
from ocp.ik.solve import (
    CartesianPathResult,
    DiffIKResult,
    TrackingResult,
    cartesian_path,
    differential_ik,
    track_trajectory,
)
from ocp.ik.stack import TaskStack
from ocp.ik.tasks import (
    ComTask,
    FrameTask,
    JointLimitTask,
    JointVelocityTask,
    ManipulabilityTask,
    OrientationTask,
    PositionTask,
    PostureTask,
    RelativePoseTask,
    Task,
    rotation_log,
)
from ocp.ik.wbid import (
    ContactForceTask,
    FrameMotionTask,
    MotionTask,
    PostureMotionTask,
    WBIDResult,
    WholeBodyID,
)

__all__ = [
    "ContactForceTask",
    "FrameMotionTask",
    "MotionTask",
    "PostureMotionTask",
    "WBIDResult",
    "WholeBodyID",
    "CartesianPathResult",
    "ComTask",
    "DiffIKResult",
    "FrameTask",
    "IKResult",
    "JointLimitTask",
    "JointVelocityTask",
    "ManipulabilityTask",
    "OrientationTask",
    "PositionTask",
    "PostureTask",
    "RelativePoseTask",
    "Task",
    "TaskStack",
    "TrackingResult",
    "cartesian_path",
    "differential_ik",
    "random_configuration",
    "rotation_log",
    "solve_ik",
    "track_trajectory",
]
