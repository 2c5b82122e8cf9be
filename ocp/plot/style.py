"""What every figure of ``ocp.plot`` shares: axis labels with units, titles that say what is
shown and fit, legends that do not cover data, line styles that keep overlapping lines apart,
and figures made without pyplot.

matplotlib is imported inside the functions only, so importing ``ocp.plot`` (which ``import
ocp`` does) does not import matplotlib.
"""

from __future__ import annotations

import os
import re
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ocp.errors import InvalidInputError
from solvers.checks import path_value

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["BOUND_STYLE", "LINE_STYLES", "axis_label", "joint_labels", "legend", "line_style",
           "new_figure", "readable", "save", "set_title", "figure_path", "write_figure"]

BOUND_STYLE: dict[str, Any] = {"color": "0.35", "linestyle": "--", "linewidth": 1.0}
"""Line style of bounds (dashed grey)."""

LINE_STYLES: tuple[tuple[Any, str], ...] = (("-", ""), ("--", "o"), ("-.", "s"), (":", "^"),
                                            ((0, (5, 1, 1, 1)), "v"), ((0, (3, 1)), "D"))
"""(line style, marker) pairs cycled by ``line_style`` for lines that share one axes."""

_REPR = re.compile(r"\s*\(?\b[A-Z][A-Za-z0-9_]*\([^()]*(?:\([^()]*\)[^()]*)*\)\)?")


def new_figure(width: float, height: float) -> Figure:
    """A matplotlib Figure (no pyplot, no GUI) of ``width`` x ``height`` inches, laid out by
    matplotlib's constrained layout (labels and titles are not clipped)."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def save(fig: Any, path: str | os.PathLike[str] | None, dpi: int = 110) -> None:
    """Write ``fig`` to ``path`` (folders created); no-op for None.

    The format follows the suffix when it is .png, .pdf or .svg; any other suffix (or none)
    is replaced by .png.
    """
    if path is None:
        return
    target = figure_path(path)
    if target.suffix.lower() not in (".png", ".pdf", ".svg"):
        target = target.with_suffix(".png")
    write_figure(fig, target, dpi)


def figure_path(path: Any) -> Path:
    """``path`` (str or os.PathLike, not empty, no NUL byte) as a Path, or a toolbox error."""
    return path_value(path, "path", "a file path (str or os.PathLike) or None")


def write_figure(fig: Any, target: Path, dpi: int) -> None:
    """``fig.savefig(target)`` with its folder created, or a toolbox error naming the file
    (a file in the way, not writable, a format matplotlib does not know)."""
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(target, dpi=dpi)
    except (OSError, ValueError) as exc:
        raise InvalidInputError(f"path: cannot write the figure {str(target)!r} ({exc})") \
            from None


def axis_label(name: str, unit: str | None) -> str:
    """``"name [unit]"``; an unknown unit ("" or None) is written "-" (dimensionless or not
    given), so every axis carries a unit."""
    return f"{name} [{unit if unit else '-'}]"


def joint_labels(n: int) -> tuple[list[str], list[str], list[str]]:
    """Labels of n joints, numbered from 1 everywhere: (q1..qn, q̇1..q̇n, τ1..τn)."""
    idx = range(1, n + 1)
    return [f"q{i}" for i in idx], [f"q̇{i}" for i in idx], [f"τ{i}" for i in idx]


def readable(text: str) -> str:
    """``text`` without object representations such as ``MultipleShooting(substeps=1)`` (a
    figure title says what is shown, not how an object prints)."""
    out = _REPR.sub("", str(text)).strip(" ,;:-")
    return re.sub(r"\s{2,}", " ", out)


def set_title(fig: Any, title: str, width_in: float | None = None) -> None:
    """A figure title wrapped to the figure's width (about 12 characters per inch at the
    default size), so it is never clipped."""
    width = width_in if width_in is not None else float(fig.get_figwidth())
    fig.suptitle("\n".join(textwrap.wrap(title, max(24, int(12 * width)))))


def legend(ax: Any, outside: bool = False, **options: Any) -> Any:
    """A legend that does not cover data: beside the axes when ``outside``, else at matplotlib's
    least-covering location with a translucent frame. None when nothing is labelled."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    kw: dict[str, Any] = {"fontsize": "small", "framealpha": 0.8}
    if outside:
        kw.update(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    else:
        kw.update(loc="best")
    kw.update(options)
    return ax.legend(handles, labels, **kw)


def line_style(i: int, markevery: int | Sequence[int] | None = None) -> dict[str, Any]:
    """Keyword arguments of the i-th of several lines in one axes: colour, line style and
    marker all change, so lines that overlap stay distinguishable (also in grey print)."""
    ls, marker = LINE_STYLES[i % len(LINE_STYLES)]
    kw: dict[str, Any] = {"color": f"C{i % 10}", "linestyle": ls}
    if marker:
        kw.update(marker=marker, markersize=4,
                  markevery=markevery if markevery is not None else 0.1)
    return kw
