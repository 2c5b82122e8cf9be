"""``ocp demo``: sections that run the repository's example scripts and report their numbers.

The problems live in ``examples/`` (public API only); this package only knows which examples
each section runs (``sections``) and how to find, load and run them (``runner``).
"""

from __future__ import annotations

from ocp.demos.runner import DemoResult, examples_dir, load_example, run_section
from ocp.demos.sections import SECTIONS, Section

__all__ = ["SECTIONS", "DemoResult", "Section", "examples_dir", "load_example", "run_section"]
