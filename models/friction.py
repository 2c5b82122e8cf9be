"""Joint friction: viscous, Coulomb and the Stribeck + Coulomb + viscous tanh model.

The smooth model of Mustafa 2015 (Makkar, Dixon, Sawyer & Hu, "A new continuously differentiable
friction model for control systems design", AIM 2005) reads, for a joint velocity v::

    tau_f(v) = g1 (tanh(g2 v) - tanh(g3 v))      Stribeck bump (g2 > g3)
             + g4 tanh(g5 v)                     Coulomb, smoothed
             + g6 v                              viscous

Every term is smooth (tanh instead of sign), so the model can sit inside an optimal control
problem. The torque opposes motion: it is the friction torque *consumed* by the joint, so the
dynamics read M q̈ + b + g + tau_f(q̇) = τ.

Units: v in rad/s (m/s for a prismatic joint), torques in N m (N), g2, g3, g5 in s/rad (s/m),
g6 in N m s/rad (N s/m).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from models._checks import is_symbolic
from models.errors import DimensionError, InvalidInputError

DEFAULT_SHARPNESS = 100.0
"""Default tanh sharpness g5 of the smoothed Coulomb term, s/rad: tanh(100 v) > 0.99 for
|v| > 0.027 rad/s."""


@dataclass(frozen=True)
class JointFriction:
    """Friction of one joint: ``g1 (tanh(g2 v) - tanh(g3 v)) + g4 tanh(g5 v) + g6 v``.

    Attributes:
        viscous: g6, viscous coefficient, N m s/rad (N s/m).
        coulomb: g4, Coulomb level, N m (N).
        coulomb_sharpness: g5 > 0, slope of the smoothed sign, s/rad.
        stribeck: g1, height scale of the Stribeck bump, N m (N).
        stribeck_rise: g2 > 0, fast tanh of the bump, s/rad.
        stribeck_decay: g3 >= 0, slow tanh of the bump, s/rad (g3 < g2 for a bump).
    """

    viscous: float = 0.0
    coulomb: float = 0.0
    coulomb_sharpness: float = DEFAULT_SHARPNESS
    stribeck: float = 0.0
    stribeck_rise: float = DEFAULT_SHARPNESS
    stribeck_decay: float = 1.0

    def __post_init__(self) -> None:
        for name in ("viscous", "coulomb", "coulomb_sharpness", "stribeck", "stribeck_rise",
                     "stribeck_decay"):
            value = getattr(self, name)
            if not np.isfinite(float(value)):
                raise InvalidInputError(f"JointFriction.{name}: expected a finite number, "
                                        f"got {value}")
            object.__setattr__(self, name, float(value))
        if self.coulomb_sharpness <= 0 or self.stribeck_rise <= 0:
            raise InvalidInputError(
                "JointFriction: expected coulomb_sharpness > 0 and stribeck_rise > 0, got "
                f"{self.coulomb_sharpness} and {self.stribeck_rise}")
        if self.viscous < 0 or self.coulomb < 0 or self.stribeck < 0:
            raise InvalidInputError(
                "JointFriction: friction dissipates, expected viscous, coulomb and stribeck >= 0,"
                f" got {self.viscous}, {self.coulomb} and {self.stribeck}")
        if self.stribeck_decay < 0:
            raise InvalidInputError(
                f"JointFriction.stribeck_decay: expected >= 0, got {self.stribeck_decay}")

    # ------------------------------------------------------------------ constructors
    @classmethod
    def viscous_only(cls, b: float) -> JointFriction:
        """Pure viscous friction ``b v`` (b in N m s/rad)."""
        return cls(viscous=b)

    @classmethod
    def coulomb_viscous(cls, coulomb: float, viscous: float = 0.0,
                        sharpness: float = DEFAULT_SHARPNESS) -> JointFriction:
        """Smoothed Coulomb ``coulomb tanh(sharpness v)`` plus viscous ``viscous v``."""
        return cls(viscous=viscous, coulomb=coulomb, coulomb_sharpness=sharpness)

    @classmethod
    def from_gammas(cls, gammas: Sequence[float]) -> JointFriction:
        """The Makkar (as in Mustafa 2015) model from its six coefficients (g1, ..., g6)."""
        g = [float(v) for v in gammas]
        if len(g) != 6:
            raise DimensionError(f"JointFriction.from_gammas: expected 6 coefficients, "
                                 f"got {len(g)}")
        return cls(stribeck=g[0], stribeck_rise=g[1], stribeck_decay=g[2], coulomb=g[3],
                   coulomb_sharpness=g[4], viscous=g[5])

    @property
    def gammas(self) -> tuple[float, float, float, float, float, float]:
        """The six coefficients (g1, ..., g6) of the Makkar form (Mustafa 2015)."""
        return (self.stribeck, self.stribeck_rise, self.stribeck_decay, self.coulomb,
                self.coulomb_sharpness, self.viscous)

    @property
    def is_zero(self) -> bool:
        """True when the joint has no friction at all."""
        return self.viscous == 0.0 and self.coulomb == 0.0 and self.stribeck == 0.0

    # ------------------------------------------------------------------ evaluation
    def torque(self, v: Any) -> Any:
        """Friction torque at joint velocity ``v`` (scalar or array, or a CasADi symbol)."""
        lib = ca if is_symbolic(v) else np
        if lib is np:
            v = np.asarray(v, dtype=float)
        out = self.viscous * v
        if self.coulomb != 0.0:
            out = out + self.coulomb * lib.tanh(self.coulomb_sharpness * v)
        if self.stribeck != 0.0:
            out = out + self.stribeck * (lib.tanh(self.stribeck_rise * v)
                                         - lib.tanh(self.stribeck_decay * v))
        return out

    __call__ = torque

    def derivative(self, v: Any) -> Any:
        """d tau_f / d v (N m s/rad), analytic."""
        lib = ca if is_symbolic(v) else np
        if lib is np:
            v = np.asarray(v, dtype=float)

        def dtanh(k: float) -> Any:
            return k * (1 - lib.tanh(k * v) ** 2)

        out = self.viscous + 0 * v
        if self.coulomb != 0.0:
            out = out + self.coulomb * dtanh(self.coulomb_sharpness)
        if self.stribeck != 0.0:
            out = out + self.stribeck * (dtanh(self.stribeck_rise)
                                         - dtanh(self.stribeck_decay))
        return out


def friction_torques(frictions: Sequence[JointFriction | None], qd: Any) -> Any:
    """Friction torques (n,) of n joints at velocities ``qd`` (n,); None means frictionless."""
    n = len(frictions)
    if is_symbolic(qd):
        if qd.numel() != n:
            raise DimensionError(f"friction: expected {n} joint velocities, got {qd.numel()}")
        parts = [0 if f is None else f.torque(qd[i]) for i, f in enumerate(frictions)]
        return ca.vertcat(*parts) if n else type(qd)(0, 1)
    v = np.asarray(qd, dtype=float).reshape(-1)
    if v.shape != (n,):
        raise DimensionError(f"friction: expected {n} joint velocities, got shape {v.shape}")
    return np.array([0.0 if f is None else float(f.torque(v[i]))
                     for i, f in enumerate(frictions)])
