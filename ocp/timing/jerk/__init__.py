"""Jerk-limited time-optimal path parametrisation (third-order TOPP).

* ``parametrize_jerk``: the time-optimal OCP in (s, ṡ, s̈; s⃛) warm-started from TOPP-RA, the
  exact fine-grid check of every limit (jerk included) and its correction
  (``problem``, ``check``), giving a ``JerkTimingResult`` (``result``, ``export``).
* ``LinePath`` and ``third_derivative`` (``derivatives``): q''' of the toolbox's paths.
"""

from ocp.timing.jerk.derivatives import LinePath, third_derivative
from ocp.timing.jerk.parametrize import parametrize_jerk
from ocp.timing.jerk.result import JerkTimingResult

__all__ = ["JerkTimingResult", "LinePath", "parametrize_jerk", "third_derivative"]
