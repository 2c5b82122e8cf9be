"""Rotations, quaternions and homogeneous transforms for numpy arrays and CasADi SX/MX alike.

Conventions:

- A rotation matrix C_AB maps coordinates in frame B to frame A (ᴬr = C_AB ᴮr).
- Euler angles are *intrinsic* sequences as on the ETH "Robot Dynamics" summary sheet
  (Hutter 2018): for ``seq = "zyx"`` and ``angles = (a, b, c)``, C = C_z(a) C_y(b) C_x(c), i.e.
  rotate about z, then about the new y, then about the newest x. scipy's uppercase sequences
  (``Rotation.from_euler("ZYX", ...)``) are the same convention. Sequences: ``"zyz"``,
  ``"zxz"`` (proper Euler), ``"zyx"`` (Tait-Bryan yaw-pitch-roll), ``"xyz"`` (Cardan).
  Singular set: sin b = 0 (b = 0 or π) for the proper sequences, cos b = 0 (b = ±π/2) for
  the Tait-Bryan / Cardan sequences. There the first and third axes coincide, only their sum
  (or difference) is defined, and the rate maps E are not invertible.
- Quaternions are (w, x, y, z) with the Hamilton product; q ⊗ p corresponds to C(q) C(p).
  Functions returning quaternions from matrices or rotation vectors return w >= 0.
- A rotation vector φ = θ n (axis n, angle θ in [0, π]) has C = exp([φ]x).
- Angular velocity: ω (world frame) with [ω]x = Ċ Cᵀ; ω_body = Cᵀ ω_world.
- Twists and Jacobians stack linear over angular velocity.

Every function accepts numbers (numpy / lists / DM; numpy out, vectors as shape (n,),
matrices as (n, m)) or CasADi SX/MX symbols (symbols out, vectors as (n, 1) columns).
Wrong shapes raise ``DimensionError``; unknown sequence or frame names ``UnknownNameError``.
Expressions that are 0/0 at a point (rotation vectors near 0) switch to Taylor series there,
for numbers by a branch and for symbols by ``casadi.if_else``, so values and derivatives
stay finite.

This module is the public facade: the code lives in ``models.rotations`` (matrices, Euler
angles, rotation vectors), ``models.quaternions`` and ``models.transforms`` (homogeneous
transforms, position parametrisations) and ``models.lie`` (SO(3)/SE(3) exp and log,
frame-placement residuals, the manifold state difference).
"""

from models._spatial_core import (
    EULER_SEQUENCES,
)
from models.lie import (
    SEGMENT_KINDS,
    StateLayout,
    exp3,
    exp6,
    log3,
    log6,
    placement_error,
    state_difference,
    state_layout,
)
from models.quaternions import (
    matrix_to_quat,
    quat_angular_velocity,
    quat_conjugate,
    quat_derivative,
    quat_from_rotvec,
    quat_inverse,
    quat_multiply,
    quat_normalize,
    quat_rate_matrix,
    quat_rotate,
    quat_to_matrix,
    quat_to_rotvec,
)
from models.rotations import (
    angle_axis_to_matrix,
    euler_rate_matrix,
    euler_rate_matrix_inverse,
    euler_to_matrix,
    matrix_to_angle_axis,
    matrix_to_euler,
    matrix_to_rotvec,
    rot_axis,
    rot_x,
    rot_y,
    rot_z,
    rotation_error,
    rotvec_rate_matrix,
    rotvec_rate_matrix_inverse,
    rotvec_to_matrix,
    skew,
    unskew,
    vee,
)
from models.transforms import (
    POSITION_PARAMETRISATIONS,
    adjoint,
    cartesian,
    cartesian_rate_matrix,
    cartesian_to_cylindrical,
    cartesian_to_spherical,
    compose,
    cylindrical_rate_matrix,
    cylindrical_rate_matrix_inverse,
    cylindrical_to_cartesian,
    position_rate_matrix,
    rotx_h,
    rotz_h,
    spherical_rate_matrix,
    spherical_rate_matrix_inverse,
    spherical_to_cartesian,
    trans_x,
    trans_z,
    transform,
    transform_inverse,
    transform_point,
)

__all__ = [
    "EULER_SEQUENCES",
    "POSITION_PARAMETRISATIONS",
    "SEGMENT_KINDS",
    "StateLayout",
    "adjoint",
    "angle_axis_to_matrix",
    "cartesian",
    "cartesian_rate_matrix",
    "cartesian_to_cylindrical",
    "cartesian_to_spherical",
    "compose",
    "cylindrical_rate_matrix",
    "cylindrical_rate_matrix_inverse",
    "cylindrical_to_cartesian",
    "euler_rate_matrix",
    "euler_rate_matrix_inverse",
    "euler_to_matrix",
    "exp3",
    "exp6",
    "log3",
    "log6",
    "matrix_to_angle_axis",
    "matrix_to_euler",
    "matrix_to_quat",
    "matrix_to_rotvec",
    "placement_error",
    "position_rate_matrix",
    "quat_angular_velocity",
    "quat_conjugate",
    "quat_derivative",
    "quat_from_rotvec",
    "quat_inverse",
    "quat_multiply",
    "quat_normalize",
    "quat_rate_matrix",
    "quat_rotate",
    "quat_to_matrix",
    "quat_to_rotvec",
    "rot_axis",
    "rot_x",
    "rot_y",
    "rot_z",
    "rotation_error",
    "rotvec_rate_matrix",
    "rotvec_rate_matrix_inverse",
    "rotvec_to_matrix",
    "rotx_h",
    "rotz_h",
    "skew",
    "spherical_rate_matrix",
    "spherical_rate_matrix_inverse",
    "spherical_to_cartesian",
    "state_difference",
    "state_layout",
    "trans_x",
    "trans_z",
    "transform",
    "transform_inverse",
    "transform_point",
    "unskew",
    "vee",
]
