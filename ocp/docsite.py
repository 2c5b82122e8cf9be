"""``ocp docs``: build the documentation site of the checkout with Sphinx.

The sources are the repository's ``docs/`` folder (found next to the ``ocp`` package, as the
README's editable install keeps it); the site goes to ``docs/_build/html``. The build treats
warnings as errors and executes the examples for the gallery (``gallery=False`` skips running
them). Sphinx and its extensions come with the ``docs`` extra: ``pip install -e ".[docs]"``.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

from ocp.errors import InvalidInputError

__all__ = ["build_docs", "docs_dir"]

REQUIRED = ("sphinx", "myst_parser", "furo", "sphinx_gallery", "sphinx_design")
"""Import names of the packages the build needs (the ``docs`` extra)."""


def docs_dir() -> Path:
    """The ``docs/`` folder of the checkout, or a toolbox error saying how to get it."""
    folder = Path(__file__).resolve().parent.parent / "docs"
    if not (folder / "conf.py").is_file():
        raise InvalidInputError(f"ocp docs: no docs/conf.py next to the ocp package ({folder}); "
                                "build from a checkout installed with pip install -e .")
    return folder


def build_docs(out: Path | None = None, *, gallery: bool = True, builder: str = "html") -> int:
    """Build the site (``builder`` ``"html"``, or ``"doctest"`` to run the page snippets);
    returns Sphinx's exit status (0: built without warnings)."""
    missing = [name for name in REQUIRED if importlib.util.find_spec(name) is None]
    if missing:
        raise InvalidInputError(f"ocp docs: missing {missing}; install the docs extra: "
                                "pip install -e \".[docs]\"")
    source = docs_dir()
    target = out if out is not None else source / "_build" / builder
    env = dict(os.environ, MPLBACKEND="Agg",
               OCP_DOCS_RUN_EXAMPLES="True" if gallery else "False")
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", builder,
           str(source), str(target)]
    return subprocess.call(cmd, env=env, cwd=source.parent)
