"""The toolbox's one set of input checks: vectors, matrices, time-major arrays, options.

Every public function of ``solvers``, ``models`` and ``ocp`` checks its numeric input through
these, so a bad input always gets the same kind of error: a subclass of ``ValueError`` from
``solvers.errors`` that names what was expected and what was given.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from solvers.errors import DimensionError, InvalidInputError, NonFiniteError


def is_symbolic(*values: Any) -> bool:
    """True if any value is a CasADi SX or MX (a DM counts as numeric)."""
    return any(isinstance(v, (ca.SX, ca.MX)) for v in values)


def float_array(value: Any, name: str, expected: str) -> np.ndarray:
    """``value`` (numbers, nested lists, a numpy array or a CasADi DM) as a float array of any
    shape, or the toolbox's error "<name>: expected <expected>, got <value>" (a CasADi symbol,
    a string, a dict, a ragged list)."""
    if hasattr(value, "full") and not is_symbolic(value):    # a CasADi DM
        value = value.full()
    if is_symbolic(value):
        raise InvalidInputError(f"{name}: expected {expected}, got a CasADi symbol {value}")
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name}: expected {expected}, got {value!r}") from exc


def vector(value: Any, n: int, name: str, fill: float | None = None, *,
           allow_inf: bool = True, broadcast: bool = True) -> np.ndarray:
    """``value`` as a float vector (n,).

    None gives ``fill`` everywhere (an error when ``fill`` is None); a scalar is repeated when
    ``broadcast``; (n,), (n, 1) and (1, n) are accepted, any other shape is refused (a (2, 2)
    array is not silently flattened into 4 values). NaN is always refused; ±inf only when
    ``allow_inf`` is False (bounds may be infinite, data may not).
    """
    if value is None:
        if fill is None:
            raise InvalidInputError(f"{name}: expected {n} numbers, got None")
        return np.full(n, float(fill))
    arr = float_array(value, name, f"{n} numbers")
    if arr.ndim == 0 or arr.size == 1 and n != 1 and arr.ndim <= 1:
        if not (broadcast or n == 1):
            raise DimensionError(f"{name}: expected shape ({n},), got a scalar")
        arr = np.full(n, float(arr.reshape(-1)[0]))
    elif arr.ndim == 2 and 1 in arr.shape:
        arr = arr.reshape(-1)
    if arr.shape != (n,):
        raise DimensionError(f"{name}: expected shape ({n},), got {arr.shape}")
    bad = np.isnan(arr) if allow_inf else ~np.isfinite(arr)
    if np.any(bad):
        raise NonFiniteError(f"{name}: expected {'non-NaN' if allow_inf else 'finite'} values, "
                             f"bad at indices {np.flatnonzero(bad)[:10].tolist()}")
    return arr


def numeric_vector(value: Any, n: int, name: str) -> np.ndarray:
    """``value`` as a finite float vector (n,) (a scalar only when n = 1), or a toolbox error."""
    return vector(value, n, name, None, allow_inf=False, broadcast=False)


def numeric_matrix(value: Any, shape: tuple[int, ...], name: str) -> np.ndarray:
    """``value`` as a finite float array of ``shape``, or a toolbox error."""
    arr = float_array(value, name, f"an array of shape {shape}")
    if arr.shape != shape:
        raise DimensionError(f"{name}: expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{name}: expected finite values")
    return arr


def time_major(value: Any, width: int, name: str, rows: int | None = None) -> np.ndarray:
    """A time-major (K, width) finite float array; a 1-D array is accepted when width is 1."""
    arr = float_array(value, name, f"a (K, {width}) array")
    if arr.ndim == 1 and width == 1:
        arr = arr.reshape(-1, 1)
    if arr.ndim != 2 or arr.shape[1] != width or (rows is not None and arr.shape[0] != rows):
        want = f"({rows if rows is not None else 'K'}, {width})"
        raise DimensionError(f"{name}: expected shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{name}: expected finite values")
    return arr


def path_value(value: Any, name: str, expected: str) -> Path:
    """``value`` (a str or os.PathLike: not empty, no NUL byte) as a Path, or
    ``InvalidInputError`` "<name>: expected <expected>, got <value>"."""
    if not isinstance(value, (str, os.PathLike)) or not os.fspath(value) \
            or "\0" in str(os.fspath(value)):
        raise InvalidInputError(f"{name}: expected {expected}, got {value!r}")
    return Path(value)


def merge_options(base: Mapping[str, Any], extra: Mapping[str, Any] | None) -> dict[str, Any]:
    """``base`` updated by ``extra``, nested option dictionaries merged recursively."""
    out = dict(base)
    for key, val in (extra or {}).items():
        if isinstance(val, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge_options(out[key], val)
        else:
            out[key] = val
    return out


def finite_scalar(value: Any, name: str) -> float:
    """``value`` as a finite float, or a toolbox error naming ``name`` and the value."""
    if isinstance(value, bool) or value is None:
        raise InvalidInputError(f"{name}: expected a number, got {value!r}")
    arr = float_array(value, name, "a number")
    if arr.size != 1:
        raise DimensionError(f"{name}: expected a scalar, got shape {arr.shape}")
    out = float(arr.reshape(-1)[0])
    if not np.isfinite(out):
        raise NonFiniteError(f"{name}: expected a finite number, got {out}")
    return out


def positive(value: Any, name: str, *, allow_zero: bool = False) -> float:
    """``value`` as a finite float > 0 (>= 0 with ``allow_zero``), or a toolbox error."""
    out = finite_scalar(value, name)
    if out < 0 or (out == 0 and not allow_zero):
        raise InvalidInputError(f"{name}: expected a finite number {'>=' if allow_zero else '>'}"
                                f" 0, got {out}")
    return out


def ordered_bounds(lower: np.ndarray, upper: np.ndarray, name: str) -> None:
    """Raise ``InvalidInputError`` naming the first index where lower > upper."""
    bad = np.flatnonzero(np.asarray(lower) > np.asarray(upper))
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(f"{name}: expected lower <= upper, got lower[{i}] = "
                                f"{lower[i]} > upper[{i}] = {upper[i]} ({bad.size} entries)")


def integer(value: Any, name: str, minimum: int = 1) -> int:
    """``value`` as an int >= ``minimum`` (a Python or numpy integer, not a bool, a float or a
    string), or ``InvalidInputError`` naming ``name`` and the value."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) \
            or value < minimum:
        raise InvalidInputError(f"{name}: expected an integer >= {minimum}, got {value!r}")
    return int(value)


def boolean(value: Any, name: str) -> bool:
    """``value`` as a bool (True, False or a numpy bool; not 0/1, None or a string), or
    ``InvalidInputError`` naming ``name`` and the value."""
    if not isinstance(value, (bool, np.bool_)):
        raise InvalidInputError(f"{name}: expected True or False, got {value!r}")
    return bool(value)


def mapping(value: Any, name: str) -> dict[str, Any]:
    """An options mapping as a new dict (None: empty), or ``InvalidInputError`` naming
    ``name`` (a string or a list is not a mapping of options)."""
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise InvalidInputError(f"{name}: expected a mapping of options or None, got "
                                f"{value!r}")
    return dict(value)
