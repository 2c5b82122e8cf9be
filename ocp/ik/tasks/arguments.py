"""Checks of the IK tasks' arguments (transforms, rotations, vectors, gains, frames)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ocp.ik.tasks.rotations import is_rotation
from solvers.checks import vector
from solvers.errors import DimensionError, InvalidInputError, NonFiniteError

__all__ = ["finite_vector", "frame_key", "gain", "rotation", "transform"]


def transform(value: Any, name: str) -> np.ndarray:
    """``value`` as a finite (4, 4) homogeneous transform with a proper rotation part."""
    try:
        T = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name}: expected a (4, 4) homogeneous transform") from exc
    if T.shape != (4, 4):
        raise DimensionError(f"{name}: expected shape (4, 4), got {T.shape}")
    if not np.all(np.isfinite(T)):
        raise NonFiniteError(f"{name}: expected finite values")
    if not is_rotation(T[:3, :3]):
        raise InvalidInputError(f"{name}: the rotation part is not a rotation matrix")
    return T


def rotation(value: Any, name: str) -> np.ndarray:
    """``value`` as a (3, 3) rotation matrix (orthonormal to 1e-6, determinant +1)."""
    try:
        R = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name}: expected a (3, 3) rotation matrix") from exc
    if R.shape != (3, 3):
        raise DimensionError(f"{name}: expected shape (3, 3), got {R.shape}")
    if not np.all(np.isfinite(R)) or not is_rotation(R):
        raise InvalidInputError(f"{name}: expected a rotation matrix")
    return R


def finite_vector(value: Any, n: int, name: str) -> np.ndarray:
    """A finite vector (n,) (a scalar is repeated), through the toolbox's one check."""
    return vector(value, n, name, allow_inf=False)


def gain(value: Any, name: str) -> float:
    """``value`` as a finite number > 0."""
    try:
        g = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name}: expected a number > 0, got {value!r}") from exc
    if not (np.isfinite(g) and g > 0):
        raise InvalidInputError(f"{name}: expected a number > 0, got {value!r}")
    return g


def frame_key(frame: Any) -> int | None:
    """A frame index: None (tool), 0 (base) or a link index >= 1."""
    if frame is None:
        return None
    if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)) or frame < 0:
        raise InvalidInputError(f"frame: expected None (tool), 0 (base) or a link index >= 1, "
                                f"got {frame!r}")
    return int(frame)
