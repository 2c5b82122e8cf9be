"""Joint jerk limits |q⃛_j| <= q⃛_max,j (rad/s³) for jerk-limited path parametrisation.

Along a path q(s) timed as s(t), q⃛ = q' s⃛ + 3 q'' ṡ s̈ + q''' ṡ³: a third-order quantity that
is not affine in (s̈, ṡ²), so it is no ``PathLimit`` row of TOPP-RA; ``ocp.timing.jerk`` imposes
it in its time-optimal OCP in (s, ṡ, s̈; s⃛) and checks it on the fine grid.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ocp.timing.limits.base import joint_limit_vector
from solvers.errors import DimensionError

__all__ = ["JerkLimit"]


class JerkLimit:
    """|q⃛_j| <= qddd_max[j] for every joint with a finite limit.

    Args:
        qddd_max: (n,) limits in rad/s³ (inf: none), or a scalar for every one of ``n`` joints.
        n: number of joints (default: the size of ``qddd_max``).

    Attributes:
        name ("jerk"), unit ("rad/s^3"), order (3: slowing down by k divides q⃛ by k³),
        joints (r,) limited joint indices, bound (r,) their limits.
    """

    name = "jerk"
    unit = "rad/s^3"
    order = 3
    homogeneous = True

    def __init__(self, qddd_max: Any, n: int | None = None) -> None:
        arr, self.n = joint_limit_vector(qddd_max, n, "qddd_max")
        self.joints = np.flatnonzero(np.isfinite(arr))
        self.bound = arr[self.joints]

    def check(self, n: int) -> None:
        """Raise DimensionError when the limit was made for another number of joints."""
        if self.n != n:
            raise DimensionError(f"jerk limit: made for {self.n} joints, the path has {n}")

    def normalized(self, dq: np.ndarray, ddq: np.ndarray, dddq: np.ndarray, sd: np.ndarray,
                   sdd: np.ndarray, sddd: np.ndarray) -> np.ndarray:
        """q⃛ / qddd_max, (M, r), from the path derivatives q', q'', q''' (M, n) and ṡ, s̈, s⃛
        (M,) (1/s, 1/s², 1/s³)."""
        j = self.joints
        jerk = (dq[:, j] * sddd[:, None] + 3.0 * ddq[:, j] * (sd * sdd)[:, None]
                + dddq[:, j] * (sd ** 3)[:, None])
        return jerk / self.bound

    def ratio(self, dq: np.ndarray, ddq: np.ndarray, dddq: np.ndarray, sd: np.ndarray,
              sdd: np.ndarray, sddd: np.ndarray) -> np.ndarray:
        """|q⃛| / qddd_max, (M, r) (<= 1: within the limit)."""
        return np.abs(self.normalized(dq, ddq, dddq, sd, sdd, sddd))

    def __repr__(self) -> str:
        return f"JerkLimit({self.bound.tolist()} {self.unit})"
