"""Figures (matplotlib is imported only in this package).

* ``ocp.plot.trajectory``: trajectories (``plot_trajectory``, ``plot_phase``, ``plot_path``).
* ``ocp.plot.timing``: time parametrisation and tracking (``plot_phase_plane``,
  ``plot_limits``, ``plot_tracking``).
"""

from ocp.plot.timing import plot_limits, plot_phase_plane, plot_tracking
from ocp.plot.trajectory import plot_path, plot_phase, plot_trajectory, spatial_path

__all__ = ["plot_limits", "plot_path", "plot_phase", "plot_phase_plane", "plot_tracking",
           "plot_trajectory", "spatial_path"]
