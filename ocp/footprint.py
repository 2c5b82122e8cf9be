"""Rectangular vehicle footprints covered by discs, for collision constraints in the plane.

A footprint is a rectangle fixed to a reference point of the vehicle (a car's rear axle, a
trailer's axle): ``rear`` behind and ``front`` ahead of it along the heading, ``width``
across. ``n`` equal discs on the centre line cover it, so that "the vehicle stays clear of
an obstacle disc" becomes n smooth inequalities on the pose (X, Y, θ): the distance from each
covering disc to the obstacle minus both radii stays non-negative.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ocp.errors import InvalidInputError
from solvers.checks import is_symbolic, time_major


@dataclass(frozen=True)
class Footprint:
    """A rectangle about a reference point: ``rear`` and ``front`` (m) along the heading,
    ``width`` (m) across, covered by ``n`` discs on its centre line."""

    rear: float
    front: float
    width: float
    n: int = 3

    def __post_init__(self) -> None:
        if not self.rear + self.front > 0 or not self.width > 0:
            raise InvalidInputError(f"Footprint: expected rear + front > 0 and width > 0 (m), "
                                    f"got rear {self.rear}, front {self.front}, "
                                    f"width {self.width}")
        if int(self.n) != self.n or self.n < 1:
            raise InvalidInputError(f"Footprint: expected n >= 1 discs, got {self.n}")

    @property
    def length(self) -> float:
        """rear + front, m."""
        return float(self.rear + self.front)

    @property
    def offsets(self) -> np.ndarray:
        """(n,) disc centres along the heading from the reference point, m."""
        seg = self.length / self.n
        return -self.rear + seg * (np.arange(self.n) + 0.5)

    @property
    def radius(self) -> float:
        """Radius of the covering discs, m (each covers a length/n x width cell)."""
        return float(np.hypot(self.length / self.n / 2, self.width / 2))

    def discs(self, X: Any, Y: Any, theta: Any) -> list[tuple[Any, Any]]:
        """Disc centres (x, y), m, at the pose (X m, Y m, θ rad); numbers or CasADi symbols."""
        c, s = ((ca.cos(theta), ca.sin(theta)) if is_symbolic(theta)
                else (np.cos(theta), np.sin(theta)))
        return [(X + o * c, Y + o * s) for o in self.offsets]

    def outline(self, X: float, Y: float, theta: float) -> np.ndarray:
        """(5, 2) closed outline of the rectangle at the pose, m."""
        pts = np.array([[-self.rear, -self.width / 2], [self.front, -self.width / 2],
                        [self.front, self.width / 2], [-self.rear, self.width / 2],
                        [-self.rear, -self.width / 2]])
        c, s = np.cos(theta), np.sin(theta)
        return pts @ np.array([[c, s], [-s, c]]) + np.array([X, Y])

    def clearances(self, X: Any, Y: Any, theta: Any, obstacles: Any,
                   obstacle_radius: float) -> Any:
        """Distance (m) between every covering disc and every obstacle disc minus both radii:
        (n * M,) for the (M, 2) obstacle centres, disc-major; a CasADi column for symbols."""
        obs = time_major(obstacles, 2, "obstacles")
        if not obstacle_radius >= 0:
            raise InvalidInputError(f"obstacle_radius: expected >= 0 m, got {obstacle_radius}")
        out = []
        for px, py in self.discs(X, Y, theta):
            for ox, oy in obs:
                d2 = (px - ox) ** 2 + (py - oy) ** 2
                dist = ca.sqrt(d2) if is_symbolic(d2) else np.sqrt(d2)
                out.append(dist - self.radius - obstacle_radius)
        return ca.vertcat(*out) if is_symbolic(*out) else np.array(out, dtype=float)
