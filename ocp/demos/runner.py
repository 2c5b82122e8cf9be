"""Find, load and run the example scripts that the ``ocp demo`` sections name.

Where the examples are: ``examples/`` is a folder of scripts, not a package, so it is not
installed. It is found next to the ``ocp`` package in the repository checkout
(``<checkout>/examples``): the editable install that the README uses (``pip install -e .``)
keeps the package in the checkout, so ``ocp demo`` finds it from any working directory. A
non-editable install has no ``examples/``; the demo then stops with a message that says so
(set ``OCP_EXAMPLES`` to the folder to point it elsewhere).

Every example exposes ``main(outdir: Path, **sizes) -> dict``; the dict holds the numbers it
computed (floats and ints), ``"checks"`` ({statement: bool}: the outcome the example
expects, e.g. the published optimum reached) and ``"figures"`` (the PNG paths), besides the
objects it solved (trajectories, logs) for tests to check independently.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import os
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from ocp.demos.sections import SECTIONS, Section
from ocp.errors import InvalidInputError, UnknownNameError


@dataclass
class DemoResult:
    """Outcome of one section: whether its checks passed, what it measured, its figures."""

    name: str
    ok: bool
    lines: list[str] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)
    skipped: str = ""
    """why the section could not run here (an optional package missing); empty if it ran"""
    seconds: float = 0.0


def examples_dir() -> Path:
    """The repository's ``examples/`` folder (``OCP_EXAMPLES`` overrides it).

    Raises:
        InvalidInputError: the folder does not exist (the package is not a checkout).
    """
    folder = Path(os.environ.get("OCP_EXAMPLES", Path(__file__).resolve().parents[2]
                                 / "examples"))
    if not folder.is_dir():
        raise InvalidInputError(
            f"ocp demo: expected the examples folder of the repository at {folder}, found none;"
            " install from a checkout with `pip install -e .` or set OCP_EXAMPLES")
    return folder


def load_example(stem: str) -> ModuleType:
    """Import ``examples/<stem>.py`` as the module ``stem`` (its folder joins ``sys.path``, so
    that it can import its sibling modules and process pools can unpickle its functions)."""
    folder = examples_dir()
    path = folder / f"{stem}.py"
    if not path.is_file():
        raise UnknownNameError(f"ocp demo: expected an example {path}, found none")
    loaded = sys.modules.get(stem)
    if loaded is not None and Path(getattr(loaded, "__file__", "")) == path:
        return loaded
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))
    spec = importlib.util.spec_from_file_location(stem, path)
    assert spec is not None and spec.loader is not None   # a .py file always has a loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[stem] = module
    spec.loader.exec_module(module)
    return module


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_))


def summary_lines(stem: str, result: dict[str, Any]) -> list[str]:
    """The numbers and checks of one example's ``main`` result, one line each."""
    lines = [f"{stem}: {key} = {float(value):.6g}" for key, value in result.items()
             if _is_number(value)]
    for statement, passed in result.get("checks", {}).items():
        lines.append(f"{stem}: check {statement}: {'ok' if passed else 'FAILED'}")
    return lines


def missing_requirement(section: Section) -> str:
    """Why ``section`` cannot run here (its optional distribution is absent), or ""."""
    if not section.requires:
        return ""
    try:
        importlib.metadata.distribution(section.requires)
    except importlib.metadata.PackageNotFoundError:
        return section.hint or f"needs {section.requires}"
    return ""


def run_section(name: str, outdir: Path) -> DemoResult:
    """Run every example of section ``name`` with its sizes; ok when none raised and every
    check of every example holds. An example that raises is reported, not re-raised."""
    section = SECTIONS[name]
    start = time.perf_counter()
    skip = missing_requirement(section)
    if skip:
        return DemoResult(name, False, skipped=skip)
    result = DemoResult(name, True)
    for stem, kwargs in section.examples:
        try:
            out = load_example(stem).main(Path(outdir), **kwargs)
        except Exception:  # an example that crashes is reported, the others still run
            traceback.print_exc()
            result.ok = False
            result.lines.append(f"{stem}: crashed (traceback above)")
            continue
        result.lines += summary_lines(stem, out)
        result.figures += [Path(f) for f in out.get("figures", [])]
        checks = out.get("checks", {})
        result.ok = result.ok and bool(checks) and all(bool(v) for v in checks.values())
    result.seconds = time.perf_counter() - start
    return result
