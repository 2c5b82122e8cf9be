"""Checks of the arguments of ``ocp.trajectory.Trajectory`` (one function per argument).

Each returns the argument normalised (float arrays, tuples, read-only mappings) or raises the
toolbox's own error naming the argument, what was expected and what was given.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any

import numpy as np

from ocp.errors import DimensionError, InvalidInputError
from ocp.polynomial import PiecewisePolynomial, _finite, _floats, _readonly
from solvers.checks import vector


def names_for(given: Sequence[str] | None, from_model: Sequence[str] | None, prefix: str, n: int,
               what: str) -> tuple[str, ...]:
    if isinstance(given, str):
        raise InvalidInputError(f"{what}: expected a sequence of {n} strings, got the string "
                                f"{given!r}")
    if given is not None:
        if not isinstance(given, Sequence) and not isinstance(given, np.ndarray):
            raise InvalidInputError(f"{what}: expected a sequence of {n} strings, got "
                                    f"{given!r}")
        names = tuple(str(v) for v in given)
    elif from_model is not None:
        names = tuple(from_model)
    else:
        names = tuple(f"{prefix}{i}" for i in range(n))
    if len(names) != n:
        raise DimensionError(f"{what}: expected {n} entries, got {len(names)}")
    if what.endswith("names") and len(set(names)) != n:
        raise InvalidInputError(f"{what}: expected unique names, got {names}")
    return names


def optional_vector(value: Any, n: int, what: str) -> np.ndarray | None:
    if value is None:
        return None
    return _readonly(vector(value, n, what))


def check_model(model: Any) -> None:
    if model is None:
        return
    missing = [a for a in ("nx", "nu", "np", "f", "name") if not hasattr(model, a)]
    if missing:
        raise InvalidInputError(f"model: expected a models.Model (with nx, nu, np, f, name), got "
                                f"{type(model).__name__} without {missing}")


def states_array(x: Any, k: int, model: Any) -> np.ndarray:
    """(K, nx) finite states; a 1-D x is one state when the model has one (or none is given)."""
    xx = _floats(x, "x", "a (K, nx) array of states")
    if xx.ndim == 1 and (model is None or model.nx == 1):
        xx = xx.reshape(-1, 1)
    nx = model.nx if model is not None else (xx.shape[1] if xx.ndim == 2 else -1)
    if xx.ndim != 2 or xx.shape != (k, nx):
        raise DimensionError(f"x: expected shape ({k}, {nx if nx >= 0 else 'nx'}), "
                             f"got {xx.shape}")
    return _finite(xx, "x")


def controls_array(u: Any, k: int, model: Any) -> np.ndarray:
    """(K-1, nu) interval or (K, nu) node controls, finite."""
    nu_model = model.nu if model is not None else None
    if u is None:
        if nu_model:
            raise DimensionError(f"u: expected shape ({k - 1}, {nu_model}) or ({k}, "
                                 f"{nu_model}), got None")
        return np.zeros((k - 1, 0))
    uu = _floats(u, "u", "a (K-1, nu) or (K, nu) array of controls")
    if uu.ndim == 1 and (nu_model in (None, 1)):
        uu = uu.reshape(-1, 1)
    nu = nu_model if nu_model is not None else (uu.shape[1] if uu.ndim == 2 else -1)
    if uu.ndim != 2 or uu.shape[1] != nu or uu.shape[0] not in (k - 1, k):
        raise DimensionError(f"u: expected shape ({k - 1}, {nu}) or ({k}, {nu}), "
                             f"got {uu.shape}")
    return _finite(uu, "u")


def parameter_vector(p: Any, model: Any) -> np.ndarray | None:
    if p is None:
        return None
    parr = _floats(p, "p", "parameter values").reshape(-1)
    n_p = model.np if model is not None else None
    if n_p is not None and parr.shape != (n_p,):
        raise DimensionError(f"p: expected {n_p} values, got {parr.shape}")
    return _readonly(_finite(parr, "p"))


def cost_value(cost: Any) -> float | None:
    if cost is None:
        return None
    value = _floats(cost, "cost", "a number")
    if value.size != 1:
        raise DimensionError(f"cost: expected one number, got shape {value.shape}")
    return float(_finite(value.reshape(-1), "cost")[0])


def extras_mapping(extras: Any, k: int) -> Mapping[str, np.ndarray]:
    if extras is None:
        return MappingProxyType({})
    if not isinstance(extras, Mapping):
        raise InvalidInputError(f"extras: expected a mapping name -> array, got "
                                f"{type(extras).__name__}")
    out: dict[str, np.ndarray] = {}
    for name, val in extras.items():
        arr = np.asarray(val)
        if arr.ndim == 0 or arr.shape[0] not in (k - 1, k):
            raise DimensionError(f"extras[{name!r}]: expected {k} or {k - 1} rows (time-"
                                 f"major on the grid), got shape {arr.shape}")
        ro = np.array(arr, copy=True)
        ro.setflags(write=False)
        out[str(name)] = ro
    return MappingProxyType(out)


def check_interpolant(what: str, pp: Any, n: int, t: np.ndarray) -> None:
    if pp is None:
        return
    if not isinstance(pp, PiecewisePolynomial):
        raise InvalidInputError(f"{what}: expected a PiecewisePolynomial, got "
                                f"{type(pp).__name__}")
    if pp.n != n:
        raise DimensionError(f"{what}: expected values of dimension {n}, got {pp.n}")
    t0, t1 = pp.domain
    slack = 1e-9 * max(1.0, t[-1] - t[0])
    if abs(t0 - t[0]) > slack or abs(t1 - t[-1]) > slack:
        raise InvalidInputError(f"{what}: domain [{t0:g}, {t1:g}] s differs from the "
                                f"time grid [{t[0]:g}, {t[-1]:g}] s")


def flag(value: Any, what: str) -> bool:
    if isinstance(value, (bool, np.bool_)) or (isinstance(value, (int, np.integer))
                                                and value in (0, 1)):
        return bool(value)
    raise InvalidInputError(f"{what}: expected True or False, got {value!r}")
