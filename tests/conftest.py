"""Test-suite settings: reproducible property-based tests.

Hypothesis draws its examples from a fixed seed (``derandomize=True``), so a run on any
machine draws the same cases as a run here, and a failure can be reproduced. The profile
``explore`` (``HYPOTHESIS_PROFILE=explore``) draws fresh random cases for local searching.
"""

import os

from hypothesis import settings

settings.register_profile("reproducible", derandomize=True, deadline=None,
                          print_blob=True)
settings.register_profile("explore", derandomize=False, deadline=None, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "reproducible"))
