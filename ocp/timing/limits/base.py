"""The limit protocol of time parametrisation, and a base class with its common parts.

A limit bounds a vector quantity v (r components) along the path. With the path timed as
s(t), u = s̈ and x = ṡ², every quantity used here is, at a path point s, either

* affine in (u, x):  v = a(s) u + b(s) x + c(s)  (joint accelerations, torques: ``order`` 2), or
* a speed whose square is linear in x: v² = b(s) x  (joint or tool speeds: ``order`` 1),

and the limit is ``lo <= a u + b x + c <= hi`` per component (a speed limit v <= v_max gives
b x <= v_max², a = c = 0). ``rows`` returns these coefficients at given path samples; the
parametrisation turns them into the stage rows of TOPP-RA at every sub-point of every
interval. ``normalized`` gives the exact value divided by its limit at any (s, x, u), used by
the fine-grid check and the correction (|normalized| <= 1 holds the limit).

A new limit is one class: subclass ``LimitBase`` (or write the protocol's members yourself).
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from ocp.timing.paths import JointPath
from ocp.timing.robot import ChainDynamics
from ocp.timing.samples import PathSamples
from solvers.checks import float_array, integer
from solvers.errors import DimensionError, InvalidInputError

__all__ = ["LimitBase", "LimitRows", "PathLimit", "joint_limit_vector"]

LimitRows = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""(a, b, c, lo, hi): a, b, c of shape S + (r,) at samples of shape S; lo, hi (r,)."""


@runtime_checkable
class PathLimit(Protocol):
    """A limit of time parametrisation (see the module doc).

    Attributes:
        name: key of the limit in reports (``TimingResult.ratios``), e.g. "velocity".
        unit: unit of the limited quantity, e.g. "rad/s".
        order: 1 for a speed (v ∝ ṡ; rows in x only, v² = b x), 2 for a quantity affine
            in (s̈, ṡ²).
        homogeneous: slowing the timing down by k (t -> k t) divides v by k^order exactly
            (False for torques: gravity does not scale).
        uses_speed_estimate: the rows depend on ``PathSamples.x_estimate`` (friction).
        chain: the chain whose dynamics the limit uses, or None.
        joints: (r,) joint index of each component (-1: not a joint, e.g. the tool).
        bound: (r,) the limit of each component (for reports and messages), in ``unit``.
    """

    name: str
    unit: str
    order: int
    homogeneous: bool
    uses_speed_estimate: bool
    chain: ChainDynamics | None
    joints: np.ndarray
    bound: np.ndarray

    def check(self, path: JointPath) -> None:
        """Raise DimensionError when the limit does not fit the path's joints."""
        ...

    def rows(self, samples: PathSamples) -> LimitRows:
        """(a, b, c, lo, hi) with lo <= a u + b x + c <= hi at the samples (order 1: the
        rows of v², a = c = 0)."""
        ...

    def normalized(self, samples: PathSamples, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """v / limit, S + (r,), at the samples with ṡ² = x (S) and s̈ = u (S)."""
        ...

    def ratio(self, samples: PathSamples, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """|v| / limit, S + (r,) (<= 1: within the limit)."""
        ...

    def static_load(self, samples: PathSamples) -> np.ndarray | None:
        """v at rest (x = u = 0), S + (r,), where a load persists at rest (gravity), else
        None: used to name a static overload."""
        ...


class LimitBase:
    """Common parts of the limits: ``ratio = |normalized|``, no static load, no chain, no
    friction estimate, homogeneous. Subclasses set name, unit, order, joints, bound and write
    ``rows`` and ``normalized``."""

    name: str = ""
    unit: str = ""
    order: int = 2
    homogeneous: bool = True
    uses_speed_estimate: bool = False
    chain: ChainDynamics | None = None
    joints: np.ndarray = np.zeros(0, dtype=int)
    bound: np.ndarray = np.zeros(0)
    n: int | None = None

    def check(self, path: JointPath) -> None:
        """Raise DimensionError when the limit was made for another number of joints."""
        if self.n is not None and self.n != path.n:
            raise DimensionError(f"{self.name} limit: made for {self.n} joints, the path has "
                                 f"{path.n}")

    def rows(self, samples: PathSamples) -> LimitRows:
        raise NotImplementedError

    def normalized(self, samples: PathSamples, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def ratio(self, samples: PathSamples, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """|v| / limit, S + (r,)."""
        return np.abs(self.normalized(samples, x, u))

    def static_load(self, samples: PathSamples) -> np.ndarray | None:
        """None: the quantity vanishes at rest."""
        return None

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name}, {self.bound.tolist()} {self.unit})"


def joint_limit_vector(value: Any, n: int | None, name: str) -> tuple[np.ndarray, int]:
    """(limits (n,), n) from a scalar (needs n) or an (n,) vector of positive limits (inf:
    none)."""
    if n is not None:
        n = integer(n, "n (joints)")
    arr = float_array(value, name, f"a positive number or {n or 'n'} positive numbers (inf "
                                   f"for none)").reshape(-1)
    if arr.size == 1 and n is not None:
        arr = np.full(n, float(arr[0]))
    if n is None:
        n = arr.size
    if arr.shape != (n,):
        raise DimensionError(f"{name}: expected {n} limits, got shape {arr.shape}")
    if np.any(np.isnan(arr)) or np.any(arr <= 0):
        raise InvalidInputError(f"{name}: expected positive limits (inf for none), got {arr}")
    return arr, n
