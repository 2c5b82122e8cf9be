"""Saving and loading trajectories: one ``.npz`` file of arrays plus JSON metadata.

``write_trajectory(path, traj)`` stores t, x, u, both interpolants, extras, and as JSON the
names, units, cost, statistics, bounds, parameters and path constraints (serialised CasADi
Functions). ``read_trajectory(path, model)`` reads such a file back into the keyword arguments
of ``Trajectory`` and refuses anything else (a missing, truncated or foreign file, a missing
key, a malformed field) with ``InvalidInputError`` naming the file and what is wrong: never a
raw zipfile, numpy, JSON or KeyError. ``Trajectory.save`` / ``Trajectory.load`` call these.
"""

from __future__ import annotations

import json
import os
import zipfile
import zlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from ocp.errors import InvalidInputError
from ocp.polynomial import PiecewisePolynomial

__all__ = ["FORMAT", "VERSION", "read_trajectory", "resampled_extras", "write_trajectory"]

FORMAT = "ocp-toolbox-trajectory"
"""The ``format`` tag of the metadata of every file written here."""
VERSION = 1
"""The metadata version written here (and the only one read)."""

_ARRAYS = ("t", "x", "u", "x_breaks", "x_coeffs", "u_breaks", "u_coeffs")
_META = ("state_names", "control_names", "state_units", "control_units", "cost", "stats",
         "converged", "label", "p", "bounds", "extras", "constraints")
_READ_ERRORS = (OSError, EOFError, ValueError, KeyError, NotImplementedError,
                zipfile.BadZipFile, zlib.error)
"""What reading a damaged file raises (zipfile: NotImplementedError for a corrupt version or
compression field)."""


def json_safe(value: Any) -> Any:
    """Statistics and metadata as JSON-compatible values (±inf, nan as strings; unknown objects
    as their ``str``)."""
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if np.isfinite(v) else str(v)
    if value is None or isinstance(value, str):
        return value
    return str(value)


def _from_json_float(value: Any) -> Any:
    if isinstance(value, str) and value in ("inf", "-inf", "nan"):
        return float(value)
    if isinstance(value, list):
        return [_from_json_float(v) for v in value]
    return value


def _npz_target(path: Any) -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise InvalidInputError(f"save: expected a file path, got {type(path).__name__}")
    target = Path(path)
    if target.suffix != ".npz":
        target = target.with_suffix(target.suffix + ".npz") if target.suffix else \
            target.with_suffix(".npz")
    return target


def write_trajectory(path: str | os.PathLike[str], traj: Any) -> Path:
    """Write ``traj`` (a ``Trajectory``) to ``path`` (.npz added if missing). Returns the path.

    The model is not stored (pass it to ``read_trajectory``); path constraints are stored as
    serialised CasADi Functions.
    """
    target = _npz_target(path)
    meta = {
        "format": FORMAT, "version": VERSION,
        "state_names": list(traj.state_names), "control_names": list(traj.control_names),
        "state_units": list(traj.state_units), "control_units": list(traj.control_units),
        "cost": traj.cost, "stats": json_safe(dict(traj.stats)),
        "converged": traj.converged, "label": traj.label,
        "model_name": traj.model.name if traj.model is not None else None,
        "p": None if traj.p is None else traj.p.tolist(),
        "bounds": {k: json_safe(v) for k, v in traj.bounds().items()},
        "extras": sorted(traj.extras),
        "constraints": [{"name": c.name, "fn": c.fn.serialize(), "lb": json_safe(c.lb),
                         "ub": json_safe(c.ub)} for c in traj.constraints],
    }
    arrays: dict[str, np.ndarray] = {
        "t": traj.t, "x": traj.x, "u": traj.u,
        "x_breaks": traj.x_interp.breaks, "x_coeffs": traj.x_interp.coeffs,
        "u_breaks": traj.u_interp.breaks, "u_coeffs": traj.u_interp.coeffs,
        "meta": np.array(json.dumps(meta)),
    }
    for i, name in enumerate(sorted(traj.extras)):
        arrays[f"extra_{i}"] = np.asarray(traj.extras[name])
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        np.savez(target, **arrays)  # type: ignore[arg-type]
    except (OSError, ValueError) as exc:      # not writable, a file in the way, a NUL byte
        raise InvalidInputError(f"save: cannot write {str(target)!r} ({exc})") from None
    return target


def _open(src: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The metadata and every array of the file, or InvalidInputError."""
    where = f"load: {str(src)!r}"
    if not src.exists():
        raise InvalidInputError(f"load: no such file {str(src)!r}")
    if not src.is_file():
        raise InvalidInputError(f"{where} is not a file")
    text, arrays = _read_npz(src, where)
    try:
        meta = json.loads(text)
    except ValueError as exc:
        raise InvalidInputError(f"{where}: its metadata is not valid JSON ({exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise InvalidInputError(f"{where} is not a saved Trajectory (format tag "
                                f"{meta.get('format') if isinstance(meta, dict) else meta!r})")
    if meta.get("version") != VERSION:
        raise InvalidInputError(f"{where}: unsupported version {meta.get('version')!r}; "
                                f"expected {VERSION}")
    missing = [k for k in _META if k not in meta] + [k for k in _ARRAYS if k not in arrays]
    missing += [f"extra_{i}" for i in range(len(meta.get("extras") or []))
                if f"extra_{i}" not in arrays]
    if missing:
        raise InvalidInputError(f"{where}: missing entries {missing}")
    return meta, arrays


def _read_npz(src: Path, where: str) -> tuple[str, dict[str, np.ndarray]]:
    """The metadata text and the arrays of the .npz file ``src``, or InvalidInputError. The
    file is opened here, so it is closed whatever numpy or zipfile raise while reading."""
    try:
        with open(src, "rb") as handle:
            try:
                data = np.load(handle, allow_pickle=False)
            except _READ_ERRORS as exc:
                raise InvalidInputError(f"{where} is not a readable .npz file ({exc})") from None
            if not isinstance(data, np.lib.npyio.NpzFile):
                raise InvalidInputError(f"{where} is a single .npy array, not a saved "
                                        "Trajectory (.npz)")
            with data:
                if "meta" not in data.files:
                    raise InvalidInputError(f"{where} is not a saved Trajectory: no 'meta' "
                                            f"entry (entries: {sorted(data.files)[:10]})")
                return str(data["meta"]), {k: np.array(data[k]) for k in data.files
                                           if k != "meta"}
    except InvalidInputError:
        raise
    except _READ_ERRORS as exc:
        raise InvalidInputError(f"{where} is truncated or corrupt ({exc})") from None


def _bounds(meta: dict[str, Any], model: Any, where: str) -> dict[str, Any]:
    raw = meta["bounds"]
    if not isinstance(raw, dict) or set(raw) - {"x_lb", "x_ub", "u_lb", "u_ub"}:
        raise InvalidInputError(f"{where}: malformed bounds {raw!r}")
    bounds = {k: (None if v is None else np.asarray(_from_json_float(v), dtype=float))
              for k, v in raw.items()}
    if model is not None:
        # keep the model's defaults where the stored bounds are exactly the model's
        for key, stored in bounds.items():
            mb = np.asarray(getattr(model, key), dtype=float)
            if stored is not None and np.array_equal(stored, mb):
                bounds[key] = None
    return bounds


def _constraints(meta: dict[str, Any], where: str) -> list[tuple[str, ca.Function, Any, Any]]:
    out = []
    for c in meta["constraints"]:
        try:
            fn = ca.Function.deserialize(c["fn"])
        except (RuntimeError, TypeError, KeyError) as exc:
            raise InvalidInputError(f"{where}: path constraint {c.get('name', '?')!r} cannot "
                                    f"be read ({str(exc).splitlines()[-1][:120]})") from None
        out.append((c["name"], fn, np.asarray(_from_json_float(c["lb"]), dtype=float),
                    np.asarray(_from_json_float(c["ub"]), dtype=float)))
    return out


def read_trajectory(path: str | os.PathLike[str], model: Any = None) -> dict[str, Any]:
    """The ``Trajectory`` keyword arguments stored in ``path`` (without ``model``).

    ``constraints`` is a list of (name, fn, lb, ub) tuples. With a ``model``, stored bounds equal
    to the model's are returned as None (the model's defaults). Raises ``InvalidInputError``
    naming the file and the problem when the file is missing, unreadable, truncated, not a
    saved Trajectory, or lacks an entry.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise InvalidInputError(f"load: expected a file path, got {type(path).__name__}")
    src = Path(path)
    where = f"load: {str(src)!r}"
    meta, arrays = _open(src)
    try:
        interps = {
            "x_interp": PiecewisePolynomial(arrays["x_breaks"], arrays["x_coeffs"]),
            "u_interp": PiecewisePolynomial(arrays["u_breaks"], arrays["u_coeffs"]),
        }
        fields = {
            "t": arrays["t"], "x": arrays["x"], "u": arrays["u"],
            "state_names": meta["state_names"], "control_names": meta["control_names"],
            "state_units": meta["state_units"], "control_units": meta["control_units"],
            "p": meta["p"], "cost": meta["cost"], "stats": meta["stats"],
            "extras": {name: arrays[f"extra_{i}"] for i, name in enumerate(meta["extras"])},
            "converged": meta["converged"], "label": meta["label"],
            **interps, **_bounds(meta, model, where),
            "constraints": _constraints(meta, where),
        }
    except InvalidInputError as exc:
        if str(exc).startswith(where):
            raise
        raise InvalidInputError(f"{where} holds an inconsistent trajectory: {exc}") from exc
    except (TypeError, ValueError, KeyError, AttributeError) as exc:
        raise InvalidInputError(f"{where}: malformed entry ({type(exc).__name__}: {exc})") from None
    return fields


def resampled_extras(extras: Mapping[str, np.ndarray], t: np.ndarray,
                      tn: np.ndarray) -> dict[str, np.ndarray]:
    """Extras on the new grid ``tn``: numeric (K, ...) arrays interpolated linearly, the rest
    (K-1 rows, or non-numeric) held from the last node at or before each new time."""
    k = t.size
    out: dict[str, np.ndarray] = {}
    for name, arr in extras.items():
        rows = tn.size if arr.shape[0] == k else tn.size - 1
        if arr.shape[0] == k and arr.dtype.kind in "biuf":
            flat = np.asarray(arr, dtype=float).reshape(k, -1)
            cols = [np.interp(tn, t, flat[:, j]) for j in range(flat.shape[1])]
            out[name] = np.stack(cols, axis=-1).reshape((tn.size,) + arr.shape[1:])
        else:
            idx = np.clip(np.searchsorted(t, tn[:rows], side="right") - 1, 0, arr.shape[0] - 1)
            out[name] = np.asarray(arr)[idx]
    return out
