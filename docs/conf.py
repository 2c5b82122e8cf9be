"""Sphinx configuration of the ocp-toolbox documentation (build: ``ocp docs`` or
``python -m sphinx -W -b html docs docs/_build/html``)."""

from __future__ import annotations

import os
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("MPLBACKEND", "Agg")

project = "ocp-toolbox"
author = "the ocp-toolbox developers"
copyright = "2026, the ocp-toolbox developers"
release = "0.2.0"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.doctest",
    "sphinx.ext.viewcode",
    "sphinx_gallery.gen_gallery",
    "sphinx_design",
]
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "auto_examples/*.ipynb",
                    "auto_examples/*.py", "auto_examples/*.zip", "auto_examples/*.json",
                    "auto_examples/*.md5", "sg_execution_times.rst",
                    "auto_examples/sg_execution_times.rst"]
html_theme = "furo"
html_title = "ocp-toolbox"
html_static_path: list[str] = []
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options: dict[str, object] = {}
napoleon_google_docstring = True
napoleon_numpy_docstring = True
napoleon_use_ivar = True
nitpicky = False
suppress_warnings = ["myst.header", "autodoc.import_object", "ref.python",
                     "docutils", "autosectionlabel.*", "config.cache"]

sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": os.environ.get("OCP_DOCS_GALLERY_PATTERN", r".*\.py"),
    "ignore_pattern": r"(__init__|_common|conftest)\.py",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "plot_gallery": os.environ.get("OCP_DOCS_RUN_EXAMPLES", "True"),
    "image_scrapers": ("matplotlib",),
    "abort_on_example_error": True,
    "show_memory": False,
    "min_reported_time": 3600,
}


def _write_api_pages() -> None:
    """One API page per public module of the three packages, regenerated at every build so
    the reference always covers the code (a module whose name starts with ``_`` is private
    and documented through the public module that re-exports it)."""
    out = pathlib.Path(__file__).resolve().parent / "api"
    out.mkdir(exist_ok=True)
    for old in out.glob("*.md"):
        old.unlink()
    entries = []
    for pkg in ("solvers", "models", "ocp"):
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            if any(p.startswith("_") for p in parts) or "demos" in parts:
                continue
            name = ".".join(parts)
            entries.append(name)
            # a package page shows its docstring; its names are documented where they live
            members = "" if path.name == "__init__.py" else "   :members:\n   :show-inheritance:\n"
            (out / f"{name}.md").write_text(
                f"# `{name}`\n\n```{{eval-rst}}\n.. automodule:: {name}\n{members}```\n")
    toc = "\n".join(f"api/{n}" for n in entries)
    (pathlib.Path(__file__).resolve().parent / "api.md").write_text(
        "# API reference\n\nGenerated from the docstrings, one page per public module. Arrays "
        "are time-major numpy arrays; units are SI.\n\n```{toctree}\n:maxdepth: 1\n\n"
        f"{toc}\n```\n")


_write_api_pages()
