"""Test-suite settings: reproducible property-based tests.

Hypothesis draws its examples from a fixed seed (``derandomize=True``), so a run on any
machine draws the same cases as a run here, and a failure can be reproduced. The profile
``explore`` (``HYPOTHESIS_PROFILE=explore``) draws fresh random cases for local searching.
"""

import atexit
import os
import shutil
import tempfile

from hypothesis import settings

settings.register_profile("reproducible", derandomize=True, deadline=None,
                          print_blob=True)
settings.register_profile("explore", derandomize=False, deadline=None, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "reproducible"))

# JIT-compiled Functions are cached on disk (solvers.jit): the suite uses its own fresh cache
# folder, so a test never loads what another run compiled and never writes the user's cache.
# Automatic JIT (solvers.strategy) is left to its size rule, not switched off with OCP_JIT=0:
# a whole NLP compiles from 1000 repeated stages (only tests/test_jit_cache.py reaches it),
# the stage Functions of an unexpanded NLP from 50 (solvers.strategy.STAGE_JIT_MIN_REPEAT).
os.environ["OCP_CACHE_DIR"] = tempfile.mkdtemp(prefix="ocp_test_cache_")
atexit.register(shutil.rmtree, os.environ["OCP_CACHE_DIR"], ignore_errors=True)
