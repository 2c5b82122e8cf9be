"""Jerk-limited time-optimal path parametrisation (third-order TOPP).

* ``parametrize_jerk``: from the TOPP-RA optimum, sequential LPs in ṡ² (tangent jerk rows)
  (``frozen``, ``lp``; the default) and the exact constant-jerk profile nearest to them
  (``exact``), or IPOPT on the OCP in (s, ṡ, s̈; s⃛) (``problem``); then the exact fine-grid
  check of every limit (jerk and tool jerk included) and its correction (``check``), giving a
  ``JerkTimingResult`` (``result``, ``export``).
* ``LinePath`` and ``third_derivative`` (``derivatives``): q''' of the toolbox's paths.
"""

from ocp.timing.jerk.derivatives import LinePath, third_derivative
from ocp.timing.jerk.parametrize import parametrize_jerk
from ocp.timing.jerk.result import JerkTimingResult

__all__ = ["JerkTimingResult", "LinePath", "parametrize_jerk", "third_derivative"]
