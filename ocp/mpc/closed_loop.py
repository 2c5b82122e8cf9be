"""Closed-loop simulation of a controller (an ``MPC`` or any feedback law) against a plant.

    log = closed_loop(plant, mpc, x0, duration=5.0)
    log.plot("loop.png")                      # states, inputs, references, horizons, timing

The plant is any ``Model``; it may differ from the controller's model (other parameters,
``plant_p``), be disturbed at its input (``input_disturbance(t) -> (nu,)``), get process noise
on its state after every sample, and be measured with noise (``measurement_noise``). Noise is
drawn from ``numpy.random.default_rng(seed)``, so a run is repeatable. The plant is integrated
over each sample with CVODES (default) or an explicit RK with substeps, the control held.

With an estimator the controller acts on an estimate instead of the (noisy) state:

    log = closed_loop(plant, mpc, x0, 5.0, estimator=ekf, measurement=meas, delay=2,
                      dropped=0.1, disturbance=dist)
    log.plot_estimate("estimate.png")         # true and estimated states, ±2σ band

The plant's output y = h(x, u, p) + v of ``measurement`` (noise N(0, R)) is sampled each
period, arrives ``delay`` periods later or is lost (``dropped``), updates the ``EKF``/``MHE``,
and the estimate predicted to the present is what the controller sees
(``ocp.estimation.loop`` states the order of the events). The log then holds the true states,
the estimates ``x_hat`` and their variances ``P_diag`` (the diagonal of P), and the
measurements ``y`` (NaN where dropped).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, TypeGuard, cast

import numpy as np

from models.simulate import SimulationError
from ocp.errors import DimensionError, InvalidInputError
from ocp.trajectory import Trajectory
from solvers.buffers import FastFunction
from solvers.checks import float_array, positive

if TYPE_CHECKING:      # ocp.estimation loads scipy.sparse: imported where an estimator is given
    from ocp.estimation.base import Estimator
    from ocp.estimation.disturbance import DisturbanceModel
    from ocp.estimation.loop import SensedState
    from ocp.estimation.measurement import Measurement
    from ocp.mpc.controller import MPC  # the MPC's engines too: imported on use (_is_mpc)

Policy = Callable[[float, np.ndarray], Any]
"""A feedback law u = policy(t, x_measured)."""

STATUS_OK, STATUS_NOT_CONVERGED, STATUS_FALLBACK = 0, 1, 2


def _is_mpc(controller: Any) -> TypeGuard[MPC]:
    """True for an ``ocp.mpc.MPC`` (its module imported here, on use: it loads the QP
    engines, which ``ocp.mpc.stages`` users need not)."""
    from ocp.mpc.controller import MPC
    return isinstance(controller, MPC)


class ClosedLoopLog(Trajectory):
    """The log of a closed-loop run: a ``Trajectory`` of the true plant states (K+1, nx) and
    the applied controls (K, nu), plus per-step ``extras``:

      * ``solve_time`` (K,) s, ``feedback_time`` (K,) s, ``iterations`` (K,),
      * ``status`` (K,) 0 ok, 1 degraded or not converged, 2 failed (the MPC's fallback
        applied; ``StepInfo.health``),
      * ``x_measured`` (K, nx) the states the controller saw (the estimates with an
        estimator),
      * ``reference`` (K+1, n_r) the reference at each sample (MPC with a reference only),
      * with an estimator: ``x_hat`` (K, nxa) the estimates the controller acted on (the
        estimator's states: plant states, then disturbances), ``P_diag`` (K, nxa) their
        variances, ``y`` (K, ny) the measurements by their sample time (NaN: dropped).

    ``predictions`` maps a step index to the controller's predicted ``Trajectory`` at that step;
    ``statuses`` holds the solver status strings; ``cost`` is the controller's stage cost summed
    along the run at the plant's states (MPC only): Σ_k l(x_k, u_k) (``MPC.stage_cost``).
    """

    predictions: dict[int, Trajectory]
    statuses: list[str]

    def plot(self, path: Any = None, **options: Any) -> Any:
        """States, inputs, references, predicted horizons and a solve-time histogram."""
        from ocp.plot.mpc import plot_closed_loop

        return plot_closed_loop(self, path, **options)

    def plot_estimate(self, path: Any = None, **options: Any) -> Any:
        """True and estimated states with the ±2σ band of the estimate, and the measurements
        (a run with an estimator; see ``ocp.plot.estimation.plot_estimate``)."""
        from ocp.plot.estimation import plot_estimate

        return plot_estimate(self, path, **options)

    @property
    def x_hat(self) -> np.ndarray:
        """The estimates (K, nxa) the controller acted on (a run with an estimator)."""
        return self._estimation_extra("x_hat")

    @property
    def P_diag(self) -> np.ndarray:
        """The variances (K, nxa) of those estimates (a run with an estimator)."""
        return self._estimation_extra("P_diag")

    def estimation_error(self) -> np.ndarray:
        """x_k - x̂_k over the plant's states (K, nx) (a run with an estimator)."""
        return self.x[:-1] - self.x_hat[:, :self.nx]

    def _estimation_extra(self, name: str) -> np.ndarray:
        if name not in self.extras:
            raise InvalidInputError(f"{name}: this run had no estimator (closed_loop(..., "
                                    "estimator=..., measurement=...))")
        return np.asarray(self.extras[name])

    @property
    def failures(self) -> int:
        """Number of failed steps (the MPC's fallback applied, ``StepInfo.health``)."""
        return int(np.count_nonzero(self.extras["status"] == STATUS_FALLBACK))


def _std(value: Any, n: int, name: str) -> np.ndarray | None:
    if value is None:
        return None
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape != (n,) or np.any(arr < 0) or not np.all(np.isfinite(arr)):
        raise DimensionError(f"{name}: expected {n} non-negative standard deviations, got "
                             f"{value!r}")
    return arr


def closed_loop(
    plant: Any,
    controller: MPC | Policy,
    x0: Any,
    duration: float,
    *,
    dt: float | None = None,
    reference: Any = None,
    parameters: Mapping[str, Any] | None = None,
    plant_p: Any = None,
    integrator: str = "cvodes",
    substeps: int = 10,
    input_disturbance: Callable[[float], Any] | None = None,
    process_noise: Any = None,
    measurement_noise: Any = None,
    seed: int = 0,
    keep_predictions: int | Sequence[int] = 10,
    progress: bool | None = None,
    estimator: Estimator | None = None,
    measurement: Measurement | None = None,
    delay: int = 0,
    dropped: Any = None,
    disturbance: DisturbanceModel | None = None,
    u0: Any = None,
) -> ClosedLoopLog:
    """Run ``controller`` against ``plant`` from ``x0`` for ``duration`` s.

    Args:
        plant: the ``Model`` simulated as the true system (same states and controls as the
            controller's model).
        controller: an ``MPC`` (its period is dt) or a policy ``u = f(t, x)`` (give ``dt``).
        x0: (nx,) initial plant state.
        duration: simulated time in s; the run has round(duration / dt) steps.
        dt: control period in s (default: the MPC's).
        reference: passed to ``MPC.step`` each step: a callable r(t), a constant (n_r,), or an
            array (M, n_r) sampled at the control period from t = 0 (rows past the end repeat
            the last).
        parameters: passed to ``MPC.step`` each step.
        plant_p: the plant's parameters (default: its nominal ones): model mismatch.
        integrator, substeps: ``"cvodes"`` (tolerances 1e-10) or an explicit RK name of
            ``Model.discretize`` with ``substeps`` per sample.
        input_disturbance: t -> (nu,) added to the applied control inside the plant.
        process_noise, measurement_noise: standard deviations (nx,) of Gaussian noise added to
            the plant state after each sample / to the measured state. With a
            ``measurement``: None draws its noise from the measurement's R; standard
            deviations (ny,) replace it (0: noise-free samples).
        seed: seed of the noise generator.
        keep_predictions: keep the MPC prediction every this many steps, or at these steps.
        progress: show a progress bar (default: for runs of more than 200 steps on a tty).
        estimator: an ``EKF`` or ``MHE`` (period dt, prior for t = 0; reset at the start);
            the controller acts on its estimate. Needs ``measurement``.
        measurement: the ``Measurement`` y = h(x, u, p) + v of the plant.
        delay: periods between a sample and its arrival at the estimator (>= 0); the
            estimate is predicted over the controls applied since (delay compensation).
        dropped: lost samples: a probability in [0, 1) (drawn each period) or a boolean
            mask (K,), True where lost; the estimator then only predicts.
        disturbance: the ``DisturbanceModel`` of an offset-free MPC: its estimated
            disturbances go to ``MPC.step`` as parameters each period.
        u0: the control held before t = 0, seen by the first sample and the estimator's
            first update (default zeros clipped to the plant's bounds).
    """
    xk = _initial_state(plant, x0, integrator)
    dt, steps = _period(controller, dt, duration, plant)
    nx, nu = plant.nx, plant.nu
    pn = _std(process_noise, nx, "process_noise")
    rng = np.random.default_rng(seed)
    step_fn = FastFunction(plant.discretize(dt, integrator, 1 if integrator == "cvodes"
                                            else substeps))
    p_plant = np.array(plant.params(plant_p).full()).reshape(-1)
    sensed = _sensing(plant, steps, dt, plant_p, rng, estimator, measurement,
                      measurement_noise, delay, dropped, disturbance, u0)
    mn = None if sensed is not None else _std(measurement_noise, nx, "measurement_noise")
    keep = set(range(0, steps, max(1, keep_predictions))) if isinstance(keep_predictions, int) \
        else {int(k) for k in keep_predictions}
    rec = _Record(steps, nx, nu)
    rec.X[0] = xk
    limits = controller.rate_limits if _is_mpc(controller) else None   # at the start
    bar = _progress_bar(progress, steps)
    for k in range(steps):
        t = k * dt
        xm, params_k = _observed(sensed, k, xk, mn, rng, parameters)
        rec.XM[k] = xm
        u = _control(controller, rec, k, t, xm, xk, _reference_at(reference, k, t, dt),
                     params_k, k in keep, mn is not None or sensed is not None)
        if u.shape != (nu,) or not np.all(np.isfinite(u)):
            raise InvalidInputError(f"controller returned {u!r} at t = {t:.4g} s; expected {nu} "
                                    "finite numbers")
        rec.U[k] = u
        if sensed is not None:
            sensed.applied(u)
        xk = _advance(step_fn, xk, u, t, dt, p_plant, input_disturbance, pn, rng)
        rec.X[k + 1] = xk
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    _last_reference(controller, rec, reference, steps, dt)
    return _final_log(controller, rec, plant, p_plant, dt, sensed, limits)


def _final_log(controller: Any, rec: _Record, plant: Any, p_plant: Any, dt: float,
               sensed: SensedState | None, limits: Any) -> ClosedLoopLog:
    """The run's log, carrying the MPC's rate limits as they were at the start (u_{-1} the
    input held before t = 0), so validation checks the applied inputs' rate."""
    log = rec.log(plant, p_plant, dt, _is_mpc(controller),
                  sensed.extras() if sensed is not None else None)
    return log if limits is None else cast(ClosedLoopLog, log.with_reports(rate_limits=limits))


def _progress_bar(progress: bool | None, steps: int) -> Any:
    """A tqdm bar (default: for runs of more than 200 steps on a tty), or None."""
    show = progress if progress is not None else (steps > 200 and sys.stderr.isatty())
    if not show:
        return None
    from tqdm import tqdm

    return tqdm(total=steps, desc="closed loop", unit="step")


def _advance(step_fn: FastFunction, xk: np.ndarray, u: np.ndarray, t: float, dt: float,
             p_plant: np.ndarray, input_disturbance: Callable[[float], Any] | None,
             pn: np.ndarray | None, rng: np.random.Generator) -> np.ndarray:
    """The plant one period on from ``xk`` under ``u`` held (plus the input disturbance),
    with process noise after the step."""
    u_plant = u if input_disturbance is None else u + np.asarray(
        input_disturbance(t), dtype=float).reshape(u.size)
    xn = np.array(step_fn(xk, u_plant, p_plant), copy=True)
    if pn is not None:
        xn = xn + rng.normal(0.0, pn)
    if not np.all(np.isfinite(xn)):
        raise SimulationError(f"the plant state became non-finite at t = {t + dt:.4g} s")
    return xn


def _last_reference(controller: Any, rec: _Record, reference: Any, steps: int,
                    dt: float) -> None:
    """The reference at the final sample, so the log's reference has K+1 rows."""
    if _is_mpc(controller) and rec.refs:
        last = controller.reference_at(_reference_at(reference, steps, steps * dt, dt),
                                       steps * dt)
        if last is not None:
            rec.refs.append(last)


def _sensing(plant: Any, steps: int, dt: float, plant_p: Any, rng: np.random.Generator,
             estimator: Estimator | None, measurement: Measurement | None,
             measurement_noise: Any, delay: int, dropped: Any,
             disturbance: DisturbanceModel | None, u0: Any) -> SensedState | None:
    """The estimator's side of the loop, or None for full-state feedback."""
    if estimator is None:
        if measurement is not None or disturbance is not None or delay or dropped is not None:
            raise InvalidInputError("measurement, disturbance, delay, dropped: these need an "
                                    "estimator (closed_loop(..., estimator=EKF(...)))")
        return None
    if measurement is None:
        raise InvalidInputError("measurement: an estimator needs the Measurement of the plant "
                                "(closed_loop(..., estimator=..., measurement=...))")
    if (measurement.model.nx, measurement.model.nu) != (plant.nx, plant.nu):
        raise DimensionError(f"measurement: built for (nx, nu) = ({measurement.model.nx}, "
                             f"{measurement.model.nu}), the plant has ({plant.nx}, {plant.nu})")
    from ocp.estimation.loop import SensedState, initial_control
    p_meas = np.array(measurement.model.params(plant_p).full()).reshape(-1)
    u_before = initial_control(u0, plant.nu, plant.u_lb, plant.u_ub)
    return SensedState(estimator, measurement, plant.nx, steps, dt, p_meas, u_before,
                       noise=measurement_noise, delay=delay, dropped=dropped,
                       disturbance=disturbance, rng=rng)


def _observed(sensed: SensedState | None, k: int, xk: np.ndarray, mn: np.ndarray | None,
              rng: np.random.Generator, parameters: Any) -> tuple[np.ndarray, Any]:
    """What the controller sees at step k (the state, noisy, or the estimate) and the step's
    parameters (with the estimated disturbances)."""
    if sensed is None:
        return (xk if mn is None else xk + rng.normal(0.0, mn)), parameters
    xa = sensed.estimate(k, xk)
    return sensed.controller_state(xa), sensed.parameters(xa, parameters)


def _initial_state(plant: Any, x0: Any, integrator: Any) -> np.ndarray:
    """x0 (nx,) of ``plant`` (a ``models.Model``) as finite floats, with the plant and the
    integrator name checked, or a toolbox error naming the argument."""
    if not all(hasattr(plant, a) for a in ("nx", "nu", "discretize", "params")):
        raise InvalidInputError(f"plant: expected a models.Model, got {type(plant).__name__}")
    if not isinstance(integrator, str):
        raise InvalidInputError(f"integrator: expected an integrator name (str), got "
                                f"{integrator!r}")
    xk = float_array(x0, "x0", f"{plant.nx} finite numbers").reshape(-1)
    if xk.shape != (plant.nx,) or not np.all(np.isfinite(xk)):
        raise DimensionError(f"x0: expected {plant.nx} finite numbers, got {x0!r}")
    return xk


def _period(controller: Any, dt: float | None, duration: float, plant: Any) -> tuple[float, int]:
    """The control period (s) and the number of steps, checked against the controller."""
    is_mpc = _is_mpc(controller)
    duration = positive(duration, "duration (s)")
    if dt is None:
        if not is_mpc:
            raise InvalidInputError("dt: give the control period in s for a policy controller")
        dt = controller.dt
    else:
        dt = positive(dt, "dt (s)")
        if is_mpc and abs(dt - controller.dt) > 1e-12 * max(1.0, controller.dt):
            raise InvalidInputError(f"dt: the MPC's period is {controller.dt} s (T / N), got "
                                    f"dt = {dt} s; leave dt out to use the MPC's")
    if not dt > 0 or not duration > 0:
        raise InvalidInputError(f"dt and duration: expected positive times in s, got dt={dt}, "
                                f"duration={duration}")
    if not is_mpc and not callable(controller):
        raise InvalidInputError(f"controller: expected an MPC or a callable policy(t, x), "
                                f"got {type(controller).__name__}")
    if is_mpc and (controller.nx, controller.nu) != (plant.nx, plant.nu):
        raise DimensionError(f"plant has (nx, nu) = ({plant.nx}, {plant.nu}) but the "
                             f"controller's model has ({controller.nx}, {controller.nu})")
    steps = int(round(duration / dt))
    if steps < 1:
        raise InvalidInputError(f"duration {duration} s is shorter than one period {dt} s")
    return float(dt), steps


class _Record:
    """The arrays of a run, filled step by step."""

    def __init__(self, steps: int, nx: int, nu: int) -> None:
        self.X = np.empty((steps + 1, nx))
        self.U = np.empty((steps, nu))
        self.XM = np.empty((steps, nx))
        self.solve_t = np.zeros(steps)
        self.fb_t = np.zeros(steps)
        self.iters = np.zeros(steps)
        self.status = np.zeros(steps)
        self.statuses: list[str] = []
        self.predictions: dict[int, Trajectory] = {}
        self.refs: list[np.ndarray] = []
        self.cost = 0.0

    def log(self, plant: Any, p_plant: np.ndarray, dt: float, is_mpc: bool,
            more: dict[str, np.ndarray] | None = None) -> ClosedLoopLog:
        steps = self.U.shape[0]
        extras: dict[str, np.ndarray] = {"solve_time": self.solve_t,
                                         "feedback_time": self.fb_t, "iterations": self.iters,
                                         "status": self.status, "x_measured": self.XM,
                                         **(more or {})}
        if self.refs:
            extras["reference"] = np.vstack(self.refs)
        log = ClosedLoopLog(dt * np.arange(steps + 1), self.X, self.U, model=plant, p=p_plant,
                            extras=extras, cost=self.cost if is_mpc else None,
                            stats={"steps": steps, "dt": dt,
                                   "failures": int(np.count_nonzero(
                                       self.status == STATUS_FALLBACK)),
                                   "median_solve_time": float(np.median(self.solve_t)),
                                   "max_solve_time": float(np.max(self.solve_t))},
                            converged=bool(np.all(self.status == STATUS_OK)),
                            label=f"closed loop, {steps} steps of {dt:g} s")
        log.predictions = self.predictions
        log.statuses = self.statuses
        return log


def _control(controller: Any, rec: _Record, k: int, t: float, xm: np.ndarray, xk: np.ndarray,
             ref_k: Any, parameters: Any, keep: bool, noisy: bool) -> np.ndarray:
    """Step the controller at sample k on the measurement ``xm`` and record what it did."""
    if not _is_mpc(controller):
        start = time.perf_counter()
        u = np.asarray(controller(t, xm.copy()), dtype=float).reshape(-1)
        rec.solve_t[k] = rec.fb_t[k] = time.perf_counter() - start
        rec.statuses.append("ok")
        return u
    u = controller.step(xm, t, reference=ref_k, parameters=parameters)
    info = controller.last
    assert info is not None
    rec.solve_t[k] = info.solve_time
    rec.fb_t[k] = info.feedback_time
    rec.iters[k] = info.iterations
    rec.status[k] = (STATUS_FALLBACK if info.fallback else
                     STATUS_OK if info.success and info.health == "ok" else
                     STATUS_NOT_CONVERGED)
    rec.statuses.append(info.status)
    if keep:
        pred = controller.prediction()
        if pred is not None:
            rec.predictions[k] = pred
    if info.reference is not None:
        rec.refs.append(info.reference)
    # the step's own stage cost is at the measured state; with measurement noise the log
    # counts the cost of the true state
    rec.cost += (controller.stage_cost(xk, u, t, ref_k, parameters) if noisy
                 else info.stage_cost)
    return u


def _reference_at(reference: Any, k: int, t: float, dt: float) -> Any:
    """The reference argument for the MPC step k (time t)."""
    if reference is None or callable(reference):
        return reference
    arr = np.asarray(reference, dtype=float)
    if arr.ndim <= 1:
        return arr
    return arr[min(k, arr.shape[0] - 1):]
