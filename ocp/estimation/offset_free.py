"""Offset-free MPC in a loop: plant -> noisy measurement -> estimator of the state and the
disturbance -> MPC of the disturbance model -> plant.

    dist = augment(model, "input", ["thrust"])
    ocp = OCP(dist.controller, N=20, T=1.0)          # cost written with dist.symbol(ocp)
    mpc = MPC(ocp, reference="ref")
    ekf = EKF(dist.estimator, dist.measurement(meas), Q, mpc.dt, x0=xa0, P0=P0)
    log = offset_free_loop(plant, mpc, ekf, meas, x0, 10.0, disturbance=dist, reference=r)

Each period k (t = k dt): the plant's output is sampled, y_k = h(x_k, u_{k-1}) (+ noise
drawn from N(0, R) when ``noise``), the estimator is updated with (y_k, u_{k-1}, t), the MPC is
stepped at the estimated state with the estimated disturbances as parameters, and the plant is
integrated over the period with the control held (explicit RK with substeps, or CVODES).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from models.model import Model
from ocp.errors import DimensionError, InvalidInputError
from ocp.estimation.base import Estimator
from ocp.estimation.disturbance import DisturbanceModel, merge_parameters
from ocp.estimation.measurement import Measurement
from ocp.mpc import MPC
from solvers.buffers import FastFunction
from solvers.checks import numeric_vector


@dataclass
class EstimationLog:
    """A run of ``offset_free_loop``.

    Attributes:
        t: sample times (K+1,) s.
        x: true plant states (K+1, nx).
        u: applied controls (K, nu).
        y: measurements (K, ny).
        x_hat: estimates after each update (K, nxa) (augmented by d where a disturbance
            model is used).
        P_diag: variances of the estimates (K, nxa).
        fallbacks: MPC steps that fell back to the previous plan.
        statuses: the MPC's status string per step.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    y: np.ndarray
    x_hat: np.ndarray
    P_diag: np.ndarray
    fallbacks: int = 0
    statuses: list[str] = field(default_factory=list)

    def estimation_error(self) -> np.ndarray:
        """x_k - x̂_k over the plant states (K, nx)."""
        nx = self.x.shape[1]
        return self.x[:-1] - self.x_hat[:, :nx]


def offset_free_loop(plant: Model, mpc: MPC, estimator: Estimator, measurement: Measurement,
                     x0: Any, duration: float, *, disturbance: DisturbanceModel | None = None,
                     reference: Any = None, parameters: Mapping[str, Any] | None = None,
                     plant_p: Any = None, u0: Any = None, integrator: str = "rk4",
                     substeps: int = 10, noise: bool = True, seed: int = 0) -> EstimationLog:
    """Run ``mpc`` on the estimates of ``estimator`` against ``plant`` for ``duration`` s.

    Args:
        plant: the true system (same states and controls as ``measurement.model``).
        mpc: an ``ocp.MPC`` on the controller model (``disturbance.controller``).
        estimator: an ``EKF`` or ``MHE`` on the estimator model, with the MPC's period.
        measurement: the ``Measurement`` of the plant's states (its R sets the noise).
        x0: initial plant state (nx,).
        duration: simulated time in s (round(duration / dt) periods).
        disturbance: the ``DisturbanceModel``: its estimates go to ``mpc.step`` as parameters.
        reference: passed to ``mpc.step`` each period (a callable r(t) or a constant).
        parameters: further parameters for ``mpc.step`` (problem or model parameters).
        plant_p: the plant's parameters (default its nominal ones).
        u0: the control held before the first period (default: zeros clipped to the bounds).
        integrator, substeps: the plant's integration per period (``Model.discretize``).
        noise: add measurement noise drawn from N(0, R) (generator seeded with ``seed``).
    """
    if not isinstance(mpc, MPC):
        raise InvalidInputError(f"mpc: expected an ocp.MPC, got {type(mpc).__name__}")
    if not isinstance(estimator, Estimator):
        raise InvalidInputError(f"estimator: expected an EKF or MHE, got "
                                f"{type(estimator).__name__}")
    nx, nu = plant.nx, plant.nu
    if (measurement.model.nx, measurement.model.nu) != (nx, nu) or (mpc.nx, mpc.nu) != (nx, nu):
        raise DimensionError(f"plant (nx, nu) = ({nx}, {nu}) differs from the measurement's "
                             f"or the MPC's model")
    if abs(estimator.dt - mpc.dt) > 1e-12 * max(1.0, mpc.dt):
        raise InvalidInputError(f"estimator.dt = {estimator.dt} s differs from the MPC's "
                                f"period {mpc.dt} s")
    dt = mpc.dt
    steps = int(round(float(duration) / dt))
    if steps < 1:
        raise InvalidInputError(f"duration: expected at least one period ({dt} s), got "
                                f"{duration}")
    x = numeric_vector(x0, nx, "x0")
    u = np.clip(np.zeros(nu) if u0 is None else numeric_vector(u0, nu, "u0"), plant.u_lb,
                plant.u_ub)
    step_fn = FastFunction(plant.discretize(dt, integrator, 1 if integrator == "cvodes"
                                            else substeps))
    p_plant = np.array(plant.params(plant_p).full()).reshape(-1)
    p_meas = np.array(measurement.model.params(plant_p).full()).reshape(-1)
    rng = np.random.default_rng(seed)
    nxa, ny = estimator.nx, measurement.ny
    X, U, Y = np.empty((steps + 1, nx)), np.empty((steps, nu)), np.empty((steps, ny))
    XH, PD = np.empty((steps, nxa)), np.empty((steps, nxa))
    X[0] = x
    statuses: list[str] = []
    fallbacks = 0
    t0 = estimator.t
    for k in range(steps):
        t = t0 + k * dt
        y = measurement(x, u, p_meas)
        if noise:
            y = y + np.linalg.cholesky(measurement.R) @ rng.standard_normal(ny)
        xa, P = estimator.update(y, u, t)
        extra = disturbance.parameters(xa) if disturbance is not None else None
        u = mpc.step(xa[:nx], t, reference=reference,
                     parameters=merge_parameters(parameters, extra) or None)
        info = mpc.last
        statuses.append(info.status if info else "")
        fallbacks += int(bool(info and info.fallback))
        x = np.array(step_fn(x, u, p_plant), copy=True)
        if not np.all(np.isfinite(x)):
            raise InvalidInputError(f"the plant state became non-finite at t = {t + dt:.4g} s")
        X[k + 1], U[k], Y[k], XH[k], PD[k] = x, u, y, xa, np.diag(P)
    return EstimationLog(t0 + dt * np.arange(steps + 1), X, U, Y, XH, PD, fallbacks, statuses)
