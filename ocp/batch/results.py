"""``BatchResult``: the table of a sweep, one row per run."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ocp.errors import InvalidInputError, UnknownNameError
from solvers.checks import finite_scalar

__all__ = ["BatchResult"]


@dataclass
class BatchResult:
    """One row per run: the parameters, then ``status``, ``success``, ``objective``,
    ``final_time``, ``iterations``, ``solve_time``, ``valid`` (validation verdict),
    ``max_rel_deviation`` (worst state deviation in the validation, relative to the state
    scale), the ``error`` message of a failed run and the ``flag`` of a row whose objective
    contradicts a looser bound (``ocp.batch.diagnose``)."""

    rows: list[dict[str, Any]]
    parameter_names: list[str]
    wall_time: float = 0.0
    resumed: int = 0
    """rows taken from the results file of an earlier (interrupted) run, not solved again"""
    skipped_lines: int = 0
    """lines of the results file that could not be read (cut, not JSON, not UTF-8)"""

    def __len__(self) -> int:
        return len(self.rows)

    def column(self, name: str) -> np.ndarray:
        """The values of one column over all rows (NaN where missing)."""
        if not isinstance(name, str):
            raise InvalidInputError(f"column: expected a column name (str), got {name!r}")
        if not any(name in r for r in self.rows):
            raise UnknownNameError(f"column: unknown {name!r}; expected one of "
                                   f"{sorted(set().union(*[r.keys() for r in self.rows]))}")
        vals = [r.get(name, np.nan) for r in self.rows]
        try:
            return np.array([np.nan if v is None else v for v in vals], dtype=float)
        except (TypeError, ValueError):
            return np.array(vals, dtype=object)

    def sorted(self) -> BatchResult:
        """The rows sorted by their parameter values (for comparing runs)."""
        rows = sorted(self.rows, key=lambda r: [r[n] for n in self.parameter_names])
        return BatchResult(rows, self.parameter_names, self.wall_time, self.resumed,
                           self.skipped_lines)

    def success_rate(self, confidence: float = 0.95) -> tuple[float, float, float]:
        """Fraction of successful runs with its Clopper-Pearson (exact) confidence interval.

        The Monte Carlo estimate of the reliability of Mustafa 2015 (the probability that the task
        is completed under the stated conditions)."""
        from scipy.stats import binomtest

        n = len(self.rows)
        if n == 0:
            raise InvalidInputError("success_rate: the table has no rows")
        k = int(sum(bool(r.get("success")) for r in self.rows))
        level = finite_scalar(confidence, "confidence")
        if not 0.0 < level < 1.0:
            raise InvalidInputError(f"confidence: expected a level in (0, 1), got {level}")
        ci = binomtest(k, n).proportion_ci(confidence_level=level, method="exact")
        return k / n, float(ci.low), float(ci.high)

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write the table as CSV."""
        import csv

        cols: list[str] = []
        for r in self.rows:
            cols += [c for c in r if c not in cols]
        if not isinstance(path, (str, os.PathLike)) or not os.fspath(path):
            raise InvalidInputError(f"path: expected a file path (str or os.PathLike), got "
                                    f"{path!r}")
        out = Path(path)
        try:
            with out.open("w", newline="") as fh:
                writer = csv.DictWriter(fh, fieldnames=cols)
                writer.writeheader()
                writer.writerows(self.rows)
        except (OSError, ValueError) as exc:     # a folder, no such folder, a NUL byte
            raise InvalidInputError(f"to_csv: cannot write {str(out)!r} ({exc})") from None
        return out

    def plot(self, x: str, y: str = "objective", path: Any = None, **options: Any) -> Any:
        """A metric against one parameter (``x``) or a map over two (``x="a,b"``)."""
        from ocp.plot.batch import plot_sweep

        return plot_sweep(self, x, y, path, **options)

    def flagged(self) -> list[dict[str, Any]]:
        """The rows carrying a ``flag`` (objectives that contradict a looser bound)."""
        return [r for r in self.rows if r.get("flag")]
