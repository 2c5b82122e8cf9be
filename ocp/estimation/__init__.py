"""State and parameter estimation: measurement models, EKF, moving-horizon estimation,
disturbance models for offset-free MPC, and parameter fitting by multiple shooting."""

from ocp.estimation.base import Estimator
from ocp.estimation.disturbance import DisturbanceModel, augment
from ocp.estimation.ekf import EKF
from ocp.estimation.measurement import Measurement
from ocp.estimation.mhe import MHE
from ocp.estimation.offset_free import EstimationLog, offset_free_loop

__all__ = ["EKF", "DisturbanceModel", "EstimationLog", "Estimator", "MHE", "Measurement", "augment",
           "offset_free_loop"]
