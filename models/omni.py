"""Omnidirectional bases driven by Swedish (omni or mecanum) wheels, from the wheel Jacobian
of Muir & Neuman (1986) (Lynch & Park 2017, Eq. 13.10). Frames and units: ``models.wheeled``."""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from models._checks import require_finite, require_positive
from models.errors import InvalidInputError
from models.model import Model
from models.rolling import _POSE_UNITS, _build_rolling, _offset, _Wheel
from models.vehicle_params import MECANUM_YOUBOT


# ====================================================================== omnidirectional
@dataclass(frozen=True)
class OmniWheel:
    """A Swedish (omni or mecanum) wheel of an omnidirectional base.

    Attributes:
        x, y: wheel-centre position in the body frame, m.
        drive_angle: direction in which the wheel rolls when it spins, from body x, rad.
        roller_angle: angle γ of the roller axis (at the contact) from the rolling direction,
            rad: 0 for an omni-wheel (rollers across the axle), ±π/4 for mecanum wheels.
        radius: wheel radius, m.
    """

    x: float
    y: float
    drive_angle: float
    roller_angle: float
    radius: float

    def __post_init__(self) -> None:
        require_finite("OmniWheel", x=self.x, y=self.y, drive_angle=self.drive_angle,
                       roller_angle=self.roller_angle)
        require_positive("OmniWheel", radius=self.radius)


def wheel_jacobian(wheels: Sequence[OmniWheel] | Model) -> np.ndarray:
    """Wheel Jacobian J (n, 3): wheel speeds [rad/s] = J (v_x, v_y, ω) body twist.

    Row i: (1 / (r_i cos γ_i)) a_iᵀ [[1, 0, -y_i], [0, 1, x_i]], with a_i the roller-axis
    direction at angle β_i + γ_i: the wheel-centre velocity along a_i must be produced by
    the wheel's spin (Muir & Neuman 1986; Lynch & Park 2017, Eq. 13.10).
    """
    if isinstance(wheels, Model):
        jac = wheels.meta.get("wheel_jacobian")
        if jac is None:
            raise InvalidInputError(f"{wheels.name}: not an omnidirectional model of this module")
        return np.array(jac)
    rows = []
    for w in wheels:
        if abs(np.cos(w.roller_angle)) < 1e-9:
            raise InvalidInputError(f"roller_angle: ±90° rollers cannot drive, got {w}")
        a = np.array([np.cos(w.drive_angle + w.roller_angle),
                      np.sin(w.drive_angle + w.roller_angle)])
        rows.append(a @ np.array([[1.0, 0.0, -w.y], [0.0, 1.0, w.x]])
                    / (w.radius * np.cos(w.roller_angle)))
    return np.array(rows)


def omni_robot(wheels: Sequence[OmniWheel], *, name: str = "omni",
               wheel_speed_max: float = 20.0) -> Model:
    """Omnidirectional base driven by Swedish wheels, from its wheel Jacobian.

    x = (X, Y, θ) [m, m, rad]; u = wheel speeds (n,) [rad/s]. The body twist is the least-
    squares one, (v_x, v_y, ω) = J⁺ u (J⁺ the pseudo-inverse of ``wheel_jacobian``); it is
    exact when u lies in the range of J, otherwise the wheels slip and ``check_rolling``
    reports by how much. World rates: (Ẋ, Ẏ) = R(θ) (v_x, v_y), θ̇ = ω. No parameters
    (the geometry is fixed at construction). meta["wheel_jacobian"] holds J.
    """
    wheels = list(wheels)
    jac = wheel_jacobian(wheels)
    if np.linalg.matrix_rank(jac) < 3:
        raise InvalidInputError(f"{name}: the wheel Jacobian has rank "
                                f"{np.linalg.matrix_rank(jac)} < 3; the base is not holonomic")
    pinv = np.linalg.pinv(jac)
    n = len(wheels)
    x = ca.SX.sym("x", 3)
    u = ca.SX.sym("u", n)
    p = ca.SX.sym("p", 0)
    twist = ca.DM(pinv) @ u
    th = x[2]
    xdot = ca.vertcat(ca.cos(th) * twist[0] - ca.sin(th) * twist[1],
                      ca.sin(th) * twist[0] + ca.cos(th) * twist[1], twist[2])
    def centre(q: Any, w: OmniWheel) -> Any:
        return _offset(q, w.x, w.y)

    def head(q: Any, w: OmniWheel) -> Any:
        return q[2] + w.drive_angle

    rolling = [_Wheel(f"w{i}", functools.partial(centre, w=w), functools.partial(head, w=w),
                      w.radius, spin=u[i], gamma=w.roller_angle) for i, w in enumerate(wheels)]
    rc = _build_rolling(x, ("X", "Y", "theta"), xdot, rolling, x, u, p)
    return Model.from_expressions(
        name, x, u, xdot, p, state_names=["X", "Y", "theta"],
        control_names=[f"omega_{i}" for i in range(n)], state_units=_POSE_UNITS,
        control_units=["rad/s"] * n, u_lb=[-wheel_speed_max] * n, u_ub=[wheel_speed_max] * n,
        meta={"xy": (0, 1), "heading": 2, "rolling": rc, "wheel_jacobian": jac,
              "wheels": tuple(wheels)})


def mecanum_robot(*, wheel_radius: float = MECANUM_YOUBOT["wheel_radius"],
                  half_length: float = MECANUM_YOUBOT["half_length"],
                  half_width: float = MECANUM_YOUBOT["half_width"],
                  wheel_speed_max: float = 20.0) -> Model:
    """Four mecanum wheels (45° rollers) at (±l, ±w), rolling along body x.

    Wheel order: front-left, front-right, rear-left, rear-right; roller angles -45°, +45°,
    +45°, -45° (the usual "X" roller pattern seen from above), so that
    u = (1/r) [v_x - v_y - (l+w) ω, v_x + v_y + (l+w) ω, v_x + v_y - (l+w) ω,
    v_x - v_y + (l+w) ω]. Defaults: KUKA youBot (``MECANUM_YOUBOT``); the speed bound is
    illustrative.
    """
    q = np.pi / 4
    geo = [(half_length, half_width, -q), (half_length, -half_width, q),
           (-half_length, half_width, q), (-half_length, -half_width, -q)]
    wheels = [OmniWheel(xw, yw, 0.0, g, wheel_radius) for xw, yw, g in geo]
    return omni_robot(wheels, name="mecanum", wheel_speed_max=wheel_speed_max)


def three_wheel_omni(*, wheel_radius: float = 0.05, base_radius: float = 0.2,
                     wheel_speed_max: float = 20.0) -> Model:
    """Three omni-wheels (γ = 0) at 120° on a circle of ``base_radius``, rolling tangentially.

    Wheel i sits at angle π/2 + 2π i / 3 from body x (wheel 0 on the +y axis) and rolls
    perpendicular to its radius, counter-clockwise about the centre. Illustrative dimensions.
    """
    wheels = []
    for i in range(3):
        ang = np.pi / 2 + 2 * np.pi * i / 3
        wheels.append(OmniWheel(base_radius * np.cos(ang), base_radius * np.sin(ang),
                                ang + np.pi / 2, 0.0, wheel_radius))
    return omni_robot(wheels, name="omni3", wheel_speed_max=wheel_speed_max)
