"""State and parameter estimation: measurement models, EKF, moving-horizon estimation,
disturbance models for offset-free MPC, and parameter fitting by multiple shooting."""

from ocp.estimation.base import Estimator
from ocp.estimation.ekf import EKF
from ocp.estimation.measurement import Measurement

__all__ = ["EKF", "Estimator", "Measurement"]
