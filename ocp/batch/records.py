"""The results file of a sweep: one JSON record per line, read back to resume.

Each line is ``{"__params__": [names], "row": {...}}``. Reading is tolerant: a line cut by an
interruption, a line that is not JSON or not such a record, or bytes that are not UTF-8 are
skipped and counted, never fatal. Before new records are appended, a file that does not end
in a newline (its last write was cut) gets one, so the next record starts on its own line.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ocp.errors import InvalidInputError

__all__ = ["append_rows", "json_row", "load_rows", "row_key", "results_file"]


def row_key(params: Mapping[str, float]) -> str:
    """The identity of a parameter set (its values by sorted name)."""
    return json.dumps({k: float(params[k]) for k in sorted(params)}, sort_keys=True)


def results_file(path: str | os.PathLike[str] | None) -> Path | None:
    """``path`` as a results file (None stays None); a directory is refused."""
    if path is None:
        return None
    try:
        file = Path(path)
    except TypeError as exc:
        raise InvalidInputError(f"path: expected a file path, got {path!r}") from exc
    if file.is_dir():
        raise InvalidInputError(f"path: expected a JSON-lines file, got the directory {file}")
    if not file.parent.is_dir():
        raise InvalidInputError(f"path: the folder {file.parent} of {file} does not exist")
    return file


def load_rows(file: Path | None) -> tuple[dict[str, dict[str, Any]], int]:
    """The rows already in ``file`` by :func:`row_key`, and the number of lines skipped
    (cut, not JSON, not a record, not UTF-8)."""
    done: dict[str, dict[str, Any]] = {}
    if file is None or not file.exists():
        return done, 0
    skipped = 0
    for raw in file.read_bytes().split(b"\n"):
        if not raw.strip():
            continue
        try:
            rec = json.loads(raw.decode("utf-8"))
            row, names = rec["row"], rec["__params__"]
            key = row_key({n: row[n] for n in names})
        except (UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError, ValueError):
            skipped += 1
            continue
        done[key] = row
    return done, skipped


def _end_line(file: Path) -> None:
    """Give a file whose last line was cut its newline."""
    if not file.exists() or file.stat().st_size == 0:
        return
    with file.open("rb") as fh:
        fh.seek(-1, os.SEEK_END)
        last = fh.read(1)
    if last != b"\n":
        with file.open("ab") as fh:
            fh.write(b"\n")


def append_rows(file: Path | None, names: list[str], rows: Iterable[dict[str, Any]]) -> None:
    """Append one record per row to ``file`` (flushed and synced)."""
    if file is None:
        return
    _end_line(file)
    with file.open("ab") as fh:
        for row in rows:
            line = json.dumps({"__params__": names, "row": json_row(row)}) + "\n"
            fh.write(line.encode("utf-8"))
        fh.flush()
        os.fsync(fh.fileno())


def json_row(row: Mapping[str, Any]) -> dict[str, Any]:
    """The row with numpy scalars as Python numbers and NaN/inf as None."""
    out = {}
    for k, v in row.items():
        if isinstance(v, (np.floating, float)):
            out[k] = None if not np.isfinite(v) else float(v)
        elif isinstance(v, (np.integer,)):
            out[k] = int(v)
        elif isinstance(v, np.bool_):
            out[k] = bool(v)
        else:
            out[k] = v
    return out
