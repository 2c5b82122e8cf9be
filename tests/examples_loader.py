"""Load the repository's example scripts for the tests (``examples/`` is a folder of scripts,
not a package): ``load_example("cartpole_swingup")`` imports ``examples/cartpole_swingup.py``.

The tests import the examples directly, never the demo package (the demo only runs them)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
"""The repository's examples folder."""


def load_example(stem: str) -> ModuleType:
    """``examples/<stem>.py`` as the module ``stem`` (loaded once; its folder joins sys.path
    so that it can import its siblings and worker processes can unpickle its functions)."""
    path = EXAMPLES / f"{stem}.py"
    loaded = sys.modules.get(stem)
    if loaded is not None and Path(getattr(loaded, "__file__", "")) == path:
        return loaded
    if str(EXAMPLES) not in sys.path:
        sys.path.insert(0, str(EXAMPLES))
    spec = importlib.util.spec_from_file_location(stem, path)
    if spec is None or spec.loader is None:
        raise FileNotFoundError(f"expected an example {path}, found none")
    module = importlib.util.module_from_spec(spec)
    sys.modules[stem] = module
    spec.loader.exec_module(module)
    return module
