"""Module-level problem and scenario factories for the batch examples, demo and benchmark
======================================================================================


``ocp.batch`` sends a factory to its workers by name (pickle stores the module and function
name), so factories live at module level in an importable module: this one. With Dask, make
it importable on the workers with ``client.upload_file(batch_factories.__file__)``.

* ``swingup``: the cart-pole swing-up P1 of benchmarks/PROBLEMS.md (Kelly 2017; multiple
  shooting, one RK4 step per interval, N = 100, T = 2 s, x(0) = 0, x(T) = (1 m, π, 0, 0),
  min ∫ F² dt, states guessed linearly between the boundary values, F = 0, |q1| <= 2 m) with
  the force limit |F| <= ``u_max`` as a problem parameter in a path constraint and the pole
  mass as the model parameter ``m2``. ``swingup_small`` is the same with N = 50 (h = 0.04 s)
  for the quick demo.
* ``quadrotor_wind``: one closed-loop run of a small quadrotor MPC (thrust + body-rate inputs,
  quaternion attitude, RTI on the sparse QP, N = 15 stages of 0.05 s) flying the 3DR Iris
  (1.5 kg) from hover to a waypoint 2 m away under a plant mass and a wind that the
  controller does not know.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from models import Model
from models import quadrotor as qr
from models.cartpole import cartpole
from ocp import MPC, OCP, MultipleShooting

# ====================================================================== cart-pole swing-up
U_MAX_NOMINAL = 20.0
"""Kelly's force limit (N); the model's own bound is widened so that ``u_max`` governs."""

TRANSCRIPTION = MultipleShooting("rk4", 1)
"""P1's transcription: one explicit RK4 step per interval (picklable, for ``solve_many``)."""


def swingup_ocp(n: int) -> OCP:
    """P1 on ``n`` intervals with the force limit ``u_max`` as a problem parameter."""
    ocp = OCP(cartpole(), N=n, T=2.0, name="cartpole swingup")
    u_max = ocp.parameter("u_max", 1, U_MAX_NOMINAL)
    ocp.running_cost(ocp.control("F") ** 2)
    ocp.initial_state([0.0, 0.0, 0.0, 0.0])
    ocp.final_state([1.0, np.pi, 0.0, 0.0])
    ocp.set_bounds("F", -1e3, 1e3)           # the force limit is the path constraint below
    F = ocp.control("F")
    ocp.path_constraint(ca.vertcat(F - u_max, -F - u_max), ub=0.0, name="force_limit")
    ocp.guess(x="linear", u=[0.0])
    return ocp


def swingup() -> OCP:
    """P1 (N = 100) with the problem parameter ``u_max`` (N) and model parameter ``m2`` (kg)."""
    return swingup_ocp(100)


def swingup_small() -> OCP:
    """``swingup`` on N = 50 intervals of 0.04 s (a coarser problem, for quick demos)."""
    return swingup_ocp(50)


# ====================================================================== quadrotor Monte Carlo
QUAD = qr.IRIS
"""The vehicle: the 3DR Iris of PX4's simulator (``models.quadrotor.IRIS``)."""

DRAG = 0.25
"""Linear aerodynamic drag coefficient c (N s/m) of the wind force F = c (v_wind - v) on the
Iris: an assumed, illustrative value (a 5 m/s wind pushes with 1.25 N, 8.5 % of the weight)."""

WAYPOINT = np.array([2.0, 0.0, 1.0])
"""Target position (m, world, z up); the runs start hovering at the origin."""

TOLERANCE = 0.25
"""Success: the position stays within this distance (m) of the waypoint over the last
``HOLD`` s of the run, every MPC step solved, and the thrust within its bounds."""

HOLD = 1.0
"""Length (s) of the final window of the success test."""

DURATION = 5.0
"""Simulated time per run, s."""

MPC_N, MPC_DT = 15, 0.05
"""Stages and period (s) of the quadrotor MPC: a 0.75 s horizon."""


def windy_quadrotor(params: qr.QuadrotorParams = QUAD) -> Model:
    """The thrust-rate quaternion quadrotor (``inputs="thrust_rates"``) with a wind force:
    m v̇ += c (v_w - v), with the extra parameters ``c`` (N s/m) and the wind velocity
    ``wind_x``, ``wind_y``, ``wind_z`` (m/s, world). Nominal: no wind, c = ``DRAG``."""
    base = qr.quadrotor(params, inputs="thrust_rates")
    x, u, p = base.symbols()
    c = ca.SX.sym("c")
    vw = ca.SX.sym("vw", 3)
    m = p[base.param_index("m")]
    force = c * (vw - x[3:6])
    xdot = base.f(x, u, p) + ca.vertcat(ca.SX.zeros(3), force / m, ca.SX.zeros(base.nx - 6))
    return Model.from_expressions(
        base.name + "_wind", x, u, xdot, ca.vertcat(p, c, vw),
        state_names=base.state_names, control_names=base.control_names,
        param_names=[*base.param_names, "c", "wind_x", "wind_y", "wind_z"],
        state_units=base.state_units, control_units=base.control_units,
        param_units=[*base.param_units, "N s/m", "m/s", "m/s", "m/s"],
        x_lb=base.x_lb, x_ub=base.x_ub, u_lb=base.u_lb, u_ub=base.u_ub,
        p_nominal=[*base.p_nominal, DRAG, 0.0, 0.0, 0.0], meta=dict(base.meta))


def quadrotor_ocp(model: Model, n: int = MPC_N, dt: float = MPC_DT) -> OCP:
    """Waypoint OCP of the thrust-rate quadrotor: reference parameter ``ref`` (3,) position.

    L = 10 |p - p_r|² + |v|² + 2 |q - (1,0,0,0)|² + 0.1 |ω|² + 0.05 (T - m g)² with the
    model's own (nominal) mass m; terminal cost 10 dt-weighted on p and v."""
    ocp = OCP(model, N=n, T=n * dt)
    ref = ocp.parameter("ref", 3, WAYPOINT)
    m, g = ocp.p[model.param_index("m")], ocp.p[model.param_index("g")]
    ep, v = ocp.x[0:3] - ref, ocp.x[3:6]
    eq = ocp.x[6:10] - ca.DM([1.0, 0.0, 0.0, 0.0])
    thrust, rates = ocp.u[0], ocp.u[1:4]
    ocp.running_cost(10 * ca.sumsqr(ep) + ca.sumsqr(v) + 2 * ca.sumsqr(eq)
                     + 0.1 * ca.sumsqr(rates) + 0.05 * (thrust - m * g) ** 2)
    fp, fv = ocp.xf[0:3] - ref, ocp.xf[3:6]
    ocp.terminal_cost(n * dt * (10 * ca.sumsqr(fp) + ca.sumsqr(fv)))
    return ocp


CONTROLLERS: dict[str, MPC] = {}


def controller() -> MPC:
    """The MPC, built once per worker process and reset before each run."""
    if "mpc" not in CONTROLLERS:
        model = qr.quadrotor(QUAD, inputs="thrust_rates")   # nominal mass, no wind model
        # the MPC's default QP for this size: stage-structured sparse, solved by qrqp
        CONTROLLERS["mpc"] = MPC(quadrotor_ocp(model), scheme="rti", reference="ref")
    mpc = CONTROLLERS["mpc"]
    mpc.reset(u_guess=qr.hover(mpc.model)[1])
    return mpc


PLANTS: dict[str, Model] = {}


def plant() -> Model:
    """The windy plant, built once per worker process."""
    if "plant" not in PLANTS:
        PLANTS["plant"] = windy_quadrotor(QUAD)
    return PLANTS["plant"]


def wind_velocity(speed: float, direction: float) -> np.ndarray:
    """Horizontal wind velocity (3,) m/s from a speed (m/s) and a heading (rad from x)."""
    return np.array([speed * np.cos(direction), speed * np.sin(direction), 0.0])


def reached(log: Any) -> bool:
    """The success test of ``quadrotor_wind`` (see ``TOLERANCE``)."""
    late = log.t >= log.t[-1] - HOLD - 1e-9
    dist = np.linalg.norm(log.x[late, :3] - WAYPOINT, axis=1)
    model = log.model
    inside = bool(np.all(log.u >= model.u_lb - 1e-9) and np.all(log.u <= model.u_ub + 1e-9))
    return bool(np.max(dist) <= TOLERANCE) and log.failures == 0 and inside


def quadrotor_wind(params: dict[str, float]) -> dict[str, Any]:
    """One Monte Carlo scenario (for ``closed_loop_many``).

    params: ``mass`` (kg, the plant's; the controller keeps the Iris's 1.5 kg), ``wind``
    (m/s) and ``heading`` (rad) of a constant horizontal wind, ``seed`` of the measurement
    noise (standard deviations 1 cm, 0.01 m/s and 0.002 on the quaternion).
    """
    windy = plant()
    pv = np.array(windy.p_nominal, dtype=float)
    pv[windy.param_index("m")] = params["mass"]
    mean = wind_velocity(params["wind"], params["heading"])
    x0, _ = qr.hover(qr.quadrotor(QUAD, inputs="thrust_rates"))
    pv[windy.param_index("wind_x"):windy.param_index("wind_z") + 1] = mean

    noise = np.r_[np.full(3, 0.01), np.full(3, 0.01), np.full(4, 0.002)]
    scenario: dict[str, Any] = {
        "plant": windy, "controller": controller(), "x0": x0, "duration": DURATION,
        "plant_p": pv, "integrator": "rk4", "substeps": 4, "measurement_noise": noise,
        "seed": int(params["seed"]), "keep_predictions": [], "success": reached}
    return scenario
