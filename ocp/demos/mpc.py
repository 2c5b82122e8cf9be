"""Showcase: model predictive control in closed loop (``ocp.MPC`` + ``ocp.closed_loop``).

Five scenarios, each a function returning an ``MPCRun`` (the closed-loop log, the goal checks
and a summary). ``run`` (the ``ocp demo`` section) runs the fast ones: the cart-pole, the
differential-drive robot among obstacles and the two-link arm. The examples
``examples/mpc_*.py`` run one scenario each and write its figures.

* ``cartpole_stabilisation``: problem P2 of benchmarks/PROBLEMS.md (benchmarks/PROBLEMS.md):
  Kelly's (2017) cart-pole from 0.2 rad off upright, N = 20 stages of 0.05 s, Q = diag(1, 10,
  0.1, 0.1), R = 0.01, Qf = 10 Q, |F| <= 20 N, |q1| <= 2 m, 100 steps; plant RK4 with 10
  substeps. Every tool of the benchmark reaches the closed-loop cost 5.1857170 and the final
  error 0.00386.
* ``quadrotor_figure8``: a 1.5 kg quadrotor (3DR Iris of PX4's simulator, ``models.quadrotor``)
  with its 13 states (position, velocity, quaternion, body rates) and the four rotor thrusts
  as inputs, bounded by the rotors' maximum speed, tracks a figure-eight; the controller's
  model has the mass 10 % too high.
* ``diffdrive_obstacles``: a TurtleBot3 Burger (``models.wheeled.differential_drive``) follows
  a straight path through two circular obstacles, kept clear by soft path constraints.
* ``arm_tracking``: a planar two-link arm (``models.robots.planar``) tracks a joint-space
  sinusoid from rest with torque limits that saturate during the transient.
* ``fixedwing_manoeuvre``: the Aerosonde (``models.fixedwing``) climbs 10 m and turns 60°
  from straight and level trim at 25 m/s, bank angle kept within 35° (soft bound).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from models import quadrotor as qr
from models import robots
from models.cartpole import D_MAX, U_MAX, cartpole
from models.fixedwing import aerosonde, trim
from models.model import Model
from models.wheeled import differential_drive
from ocp.demos import DemoResult
from ocp.mpc import MPC, ClosedLoopLog, closed_loop
from ocp.problem import OCP

TITLE = "Model predictive control: cart-pole stabilisation, obstacle avoidance, arm tracking"

P2_COST = 5.1857170
"""Closed-loop cost of P2 found by every tool in benchmarks/PROBLEMS.md (PROBLEMS.md)."""
P2_FINAL_ERROR = 0.00386
"""Final error ||x_100 - x_ref|| of P2 found by every tool in benchmarks/PROBLEMS.md."""


@dataclass
class MPCRun:
    """One closed-loop MPC run and its goal checks.

    Attributes:
        name: short label.
        log: the ``ClosedLoopLog`` (plant states, applied inputs, per-step timing).
        mpc: the controller.
        checks: {name: (value, limit, passed, "<=" or ">=")} of the goal checks.
        info: other measured numbers (for the summary).
        build_s: seconds to build the controller.
    """

    name: str
    log: ClosedLoopLog
    mpc: MPC
    checks: dict[str, tuple[float, float, bool, str]] = field(default_factory=dict)
    info: dict[str, float] = field(default_factory=dict)
    build_s: float = 0.0

    @property
    def ok(self) -> bool:
        """Every check passed and no step fell back to the previous plan."""
        return all(c[2] for c in self.checks.values()) and self.log.failures == 0

    def check(self, name: str, value: float, limit: float, below: bool = True) -> None:
        """Record the check value <= limit (``below``) or value >= limit."""
        passed = bool(value <= limit) if below else bool(value >= limit)
        self.checks[name] = (float(value), float(limit), passed, "<=" if below else ">=")

    def summary(self) -> list[str]:
        """One line per fact: timing, failures, checks."""
        st = 1e3 * self.log.extras["solve_time"]
        lines = [f"{self.name}: {self.log.stats['steps']} steps of {self.log.stats['dt']:g} s, "
                 f"{self.mpc.scheme}/{self.mpc.solver_name}, build {self.build_s:.2f} s, "
                 f"step median {np.median(st):.3f} ms, max {np.max(st):.3f} ms, "
                 f"{self.log.failures} fallback steps"]
        for k, v in self.info.items():
            lines.append(f"  {k} = {v:.6g}")
        for k, (v, lim, ok, rel) in self.checks.items():
            lines.append(f"  {k} = {v:.4g} ({rel} {lim:.4g}: {'ok' if ok else 'FAILED'})")
        return lines


def _build(ocp: OCP, **options: Any) -> tuple[MPC, float]:
    t0 = time.perf_counter()
    mpc = MPC(ocp, **options)
    return mpc, time.perf_counter() - t0


# ====================================================================== cart-pole (P2)
def cartpole_stabilisation(scheme: str = "rti", **options: Any) -> MPCRun:
    """P2 of benchmarks/PROBLEMS.md with ``MPC(scheme=scheme, **options)``.

    Checks: closed-loop cost sum_k (x_k - x_ref)' Q (x_k - x_ref) + R u_k² within 1 % of
    ``P2_COST``, final error within 10 % of ``P2_FINAL_ERROR``, |F| <= 20 N, |q1| <= 2 m.
    """
    model = cartpole()
    dt, n = 0.05, 20
    q = np.diag([1.0, 10.0, 0.1, 0.1])
    r = 0.01
    x_ref = np.array([0.0, np.pi, 0.0, 0.0])
    ocp = OCP(model, N=n, T=n * dt)
    xr = ocp.parameter("x_ref", 4, x_ref)
    e = ocp.x - xr
    ocp.stage_cost(ca.dot(e, q @ e) + r * ocp.u[0] ** 2)      # P2's plain sum over the nodes
    ocp.terminal_cost(ca.dot(ocp.xf - xr, 10 * q @ (ocp.xf - xr)))
    mpc, build = _build(ocp, scheme=scheme, reference="x_ref", **options)
    log = closed_loop(model, mpc, [0.0, np.pi - 0.2, 0.0, 0.0], 100 * dt,
                      integrator="rk4", substeps=10)
    run = MPCRun("cart-pole P2", log, mpc, build_s=build)
    cost = float(sum(_quad(log.x[k] - x_ref, q) + r * log.u[k, 0] ** 2 for k in range(100)))
    final = float(np.linalg.norm(log.x[-1] - x_ref))
    run.info["closed-loop cost"] = cost
    run.check("|cost - 5.1857170| / 5.1857170", abs(cost - P2_COST) / P2_COST, 0.01)
    run.check("final error ||x_100 - x_ref||", final, 1.1 * P2_FINAL_ERROR)
    run.check("max |F| - 20 N", float(np.max(np.abs(log.u))) - U_MAX, 1e-9)
    run.check("max |q1| - 2 m", float(np.max(np.abs(log.x[:, 0]))) - D_MAX, 0.0)
    return run


def _quad(e: np.ndarray, w: np.ndarray) -> float:
    return float(e @ w @ e)


# ====================================================================== quadrotor
def rotor_thrust_quadrotor(params: qr.QuadrotorParams = qr.IRIS) -> Model:
    """The 13-state quaternion quadrotor of ``models.quadrotor`` with the four rotor thrusts
    T_i = b ω_i² (N) as inputs, bounded by [0, b ω_max²] (the rotors' thrust limits).

    Same states and parameters as ``quadrotor(params)``; thrusts are better scaled than ω².
    """
    base = qr.quadrotor(params)
    x, u, p = base.symbols()
    b = p[base.param_index("b")]
    xdot = base.f(x, u / b, p)
    t_max = params.thrust_coeff * params.rotor_speed_max ** 2
    return Model.from_expressions(
        base.name + "_thrusts", x, u, xdot, p, state_names=base.state_names,
        control_names=[f"T{i}" for i in range(1, 5)], param_names=base.param_names,
        state_units=base.state_units, control_units=["N"] * 4, param_units=base.param_units,
        x_lb=base.x_lb, x_ub=base.x_ub, u_lb=np.zeros(4), u_ub=np.full(4, t_max),
        p_nominal=base.p_nominal, meta=dict(base.meta))


def figure8(t: Any, size: float = 1.5, period: float = 8.0, height: float = 1.0) -> np.ndarray:
    """Gerono's lemniscate (figure-eight) at ``height`` m: position and velocity (6,) at t s.

    p = (a sin ωt, a sin ωt cos ωt, h), ω = 2π / period; a = ``size`` m.
    """
    w = 2 * np.pi / period
    s, c = np.sin(w * t), np.cos(w * t)
    return np.array([size * s, size * s * c, height,
                     size * w * c, size * w * (c * c - s * s), 0.0])


def quadrotor_ocp(model: Model, n: int = 20, dt: float = 0.05) -> OCP:
    """Tracking OCP of the rotor-thrust quadrotor: reference "ref" = (p, v) (6,) per stage.

    L = 20 |p - p_r|² + |v - v_r|² + |q - (1,0,0,0)|² + 0.1 |ω|² + 0.01 |T - T_hover|² (the
    hover thrust m g / 4 of ``model``'s own mass); terminal weight 10x on p, v.
    """
    ocp = OCP(model, N=n, T=n * dt)
    ref = ocp.parameter("ref", 6, figure8(0.0))
    m, g = ocp.p[model.param_index("m")], ocp.p[model.param_index("g")]
    ep, ev = ocp.x[0:3] - ref[0:3], ocp.x[3:6] - ref[3:6]
    eq = ocp.x[6:10] - ca.DM([1.0, 0.0, 0.0, 0.0])
    om = ocp.x[10:13]
    eu = ocp.u - m * g / 4
    ocp.running_cost(20 * ca.sumsqr(ep) + ca.sumsqr(ev) + ca.sumsqr(eq) + 0.1 * ca.sumsqr(om)
                     + 0.01 * ca.sumsqr(eu))
    fp, fv = ocp.xf[0:3] - ref[0:3], ocp.xf[3:6] - ref[3:6]
    ocp.terminal_cost(dt * 10 * (20 * ca.sumsqr(fp) + ca.sumsqr(fv)))
    return ocp


def quadrotor_figure8(duration: float = 10.0, scheme: str = "rti", mass_error: float = 0.10,
                      **options: Any) -> MPCRun:
    """Figure-eight tracking (``figure8``, 1.5 m, 8 s per lap, 1 m up) by the rotor-thrust
    Iris quadrotor, the controller's model mass (1 + ``mass_error``) times the plant's.

    The plant (CVODES) starts hovering at the figure's start. Checks: every applied thrust
    within [0, b ω_max²] (7.07 N per rotor for the Iris); after the first 2 s (the start
    from hover at 1.2 m/s behind the reference) the position error below 0.1 m and its RMS
    below 0.05 m.
    """
    plant = rotor_thrust_quadrotor(qr.IRIS)
    m_true = float(plant.p_nominal[plant.param_index("m")])
    ctrl_model = plant.with_parameters({"m": (1 + mass_error) * m_true})
    ocp = quadrotor_ocp(ctrl_model)
    mpc, build = _build(ocp, scheme=scheme, reference="ref", **options)
    x0, _ = qr.hover(qr.quadrotor(qr.IRIS), figure8(0.0)[:3])
    g = ctrl_model.p_nominal[ctrl_model.param_index("g")]
    mpc.reset(u_guess=np.full(4, (1 + mass_error) * m_true * g / 4))   # the model's hover
    log = closed_loop(plant, mpc, x0, duration, reference=figure8)
    run = MPCRun("quadrotor figure-eight", log, mpc, build_s=build)
    pref = np.array([figure8(t)[:3] for t in log.t])
    err = np.linalg.norm(log.x[:, :3] - pref, axis=1)
    late = log.t >= 2.0
    t_max = qr.IRIS.thrust_coeff * qr.IRIS.rotor_speed_max ** 2
    run.info["controller mass / plant mass"] = 1 + mass_error
    run.check("max thrust - b w_max^2 (N)", float(np.max(log.u)) - t_max, 1e-9)
    run.check("min thrust (N)", float(np.min(log.u)), -1e-9, below=False)
    run.info["RMS position error over the run (m)"] = float(np.sqrt(np.mean(err ** 2)))
    run.check("max position error after 2 s (m)", float(np.max(err[late])), 0.10)
    run.check("RMS position error after 2 s (m)", float(np.sqrt(np.mean(err[late] ** 2))),
              0.05)
    return run


# ====================================================================== differential drive
ROBOT_RADIUS = 0.113
"""Radius (m) of the circle around a TurtleBot3 Burger: half the diagonal of its 138 mm x
178 mm footprint (ROBOTIS TurtleBot3 e-manual, specifications)."""

OBSTACLES = ((1.0, 0.04, 0.20), (2.3, -0.05, 0.25))
"""Circular obstacles (x m, y m, radius m) on the path of ``diffdrive_obstacles``."""


def path_reference(t: Any, speed: float = 0.15, length: float = 3.5) -> np.ndarray:
    """The straight path along world x: pose (X, Y, θ) at t s, moving at ``speed`` m/s and
    stopping at X = ``length`` m."""
    return np.array([min(speed * float(t), length), 0.0, 0.0])


def diffdrive_obstacles(duration: float = 30.0, scheme: str = "rti", margin: float = 0.03,
                        **options: Any) -> MPCRun:
    """A TurtleBot3 Burger tracks ``path_reference`` through ``OBSTACLES``.

    Each obstacle is a soft path constraint (X - x_o)² + (Y - y_o)² >= (r_o + ROBOT_RADIUS +
    margin)² (exact L1 penalty). Checks on the plant log (CVODES): the robot's circle never
    overlaps an obstacle (distance >= r_o + ROBOT_RADIUS), every wheel speed within the
    model's ±6.67 rad/s, and the final position within 0.05 m of the path's end.
    """
    model = differential_drive()
    dt, n = 0.1, 30
    ocp = OCP(model, N=n, T=n * dt)
    ref = ocp.parameter("ref", 3, path_reference(0.0))
    e = ocp.x - ref
    ocp.running_cost(10 * (e[0] ** 2 + e[1] ** 2) + 0.1 * e[2] ** 2 + 0.01 * ca.sumsqr(ocp.u))
    ocp.terminal_cost(n * dt * 10 * (e[0] ** 2 + e[1] ** 2))
    X, Y = ocp.x[0], ocp.x[1]
    dist2 = ca.vertcat(*[(X - ox) ** 2 + (Y - oy) ** 2 for ox, oy, _ in OBSTACLES])
    need = np.array([(ro + ROBOT_RADIUS + margin) ** 2 for _, _, ro in OBSTACLES])
    ocp.path_constraint(dist2, lb=need, ub=np.inf, name="obstacles")
    mpc, build = _build(ocp, scheme=scheme, reference="ref", soft_constraints=["obstacles"],
                        **options)
    log = closed_loop(model, mpc, [0.0, 0.0, 0.0], duration, reference=path_reference)
    run = MPCRun("differential drive among obstacles", log, mpc, build_s=build)
    clear = min(float(np.min(np.hypot(log.x[:, 0] - ox, log.x[:, 1] - oy) - ro - ROBOT_RADIUS))
                for ox, oy, ro in OBSTACLES)
    run.check("min clearance robot-obstacle (m)", clear, 0.0, below=False)
    run.check("max |wheel speed| - bound (rad/s)", float(np.max(np.abs(log.u)) - model.u_ub[0]),
              1e-9)
    end = path_reference(np.inf)
    run.check("final position error (m)", float(np.hypot(*(log.x[-1, :2] - end[:2]))), 0.05)
    return run


# ====================================================================== arm
ARM_TAU_MAX = (25.0, 7.0)
"""Torque limits (N m) of the two-link arm of ``arm_tracking``. Following ``joint_reference``
needs at most 21.8 N m and 6.0 N m (inverse dynamics along one period), so the limits leave
the reference feasible and bind in the transient from rest."""


def joint_reference(t: Any, period: float = 4.0) -> np.ndarray:
    """Joint-space reference (q1, q2, q̇1, q̇2) at t s: q1 = π/2 + 0.5 sin ωt (from the
    vertical), q2 = -0.6 + 0.5 sin ωt, ω = 2π / period."""
    w = 2 * np.pi / period
    s, c = np.sin(w * float(t)), np.cos(w * float(t))
    return np.array([np.pi / 2 + 0.5 * s, -0.6 + 0.5 * s, 0.5 * w * c, 0.5 * w * c])


def arm_tracking(duration: float = 6.0, scheme: str = "rti", **options: Any) -> MPCRun:
    """A planar two-link arm (``robots.planar(2)``: 1 m, 1 kg uniform rods, gravity in the
    plane) starts at rest at q = (π/2 - 0.5, 0.5) and tracks ``joint_reference`` with |τ| <=
    ``ARM_TAU_MAX``.

    Checks on the plant log (CVODES): every applied torque within its limit, the limits
    reached during the transient (the constraint is active), and the joint error below
    0.01 rad over the last 2 s.
    """
    chain = robots.planar(2, tau_max=ARM_TAU_MAX)
    model = chain.model()
    dt, n = 0.02, 20
    ocp = OCP(model, N=n, T=n * dt)
    ref = ocp.parameter("ref", 4, joint_reference(0.0))
    e = ocp.x - ref
    w = ca.DM([100.0, 100.0, 1.0, 1.0])
    ocp.running_cost(ca.dot(e, w * e) + 1e-3 * ca.sumsqr(ocp.u))
    ocp.terminal_cost(n * dt * 10 * ca.dot(e, w * e))
    mpc, build = _build(ocp, scheme=scheme, reference="ref", **options)
    log = closed_loop(model, mpc, [np.pi / 2 - 0.5, 0.5, 0.0, 0.0], duration,
                      reference=joint_reference)
    run = MPCRun("two-link arm tracking", log, mpc, build_s=build)
    tau = np.abs(log.u)
    lim = np.array(ARM_TAU_MAX)
    qref = np.array([joint_reference(t)[:2] for t in log.t])
    last = log.t >= duration - 2.0
    run.check("max |tau| / tau_max", float(np.max(tau / lim)), 1.0 + 1e-9)
    run.check("steps at a torque limit", float(np.count_nonzero(np.any(tau >= lim - 1e-6, 1))),
              1.0, below=False)
    run.check("max joint error, last 2 s (rad)",
              float(np.max(np.abs(log.x[last, :2] - qref[last]))), 0.01)
    return run


# ====================================================================== fixed wing
BANK_MAX = np.radians(35.0)
"""Bank-angle bound (rad) of ``fixedwing_manoeuvre``, a soft state bound."""


def fixedwing_manoeuvre(climb: float = 10.0, turn: float = np.radians(60.0),
                        duration: float = 20.0, scheme: str = "rti",
                        horizon: tuple[float, int] = (0.15, 12), **options: Any) -> MPCRun:
    """The Aerosonde climbs ``climb`` m and turns by ``turn`` rad from straight and level trim
    at V_a = 25 m/s (``models.fixedwing.trim``), |φ| <= ``BANK_MAX`` as a soft bound.

    Reference: the trim state with altitude and heading ramping to the targets (climb at
    2.5 m/s, heading at 20°/s), the trim inputs. Checks on
    the plant log (CVODES): altitude within 0.5 m and heading within 1° of the targets and
    airspeed within 1 m/s of 25 m/s at the end, bank within 35° + 1° throughout (soft bound),
    inputs within their bounds. The prediction model is RK4 with 2 substeps per stage.
    """
    model = aerosonde()
    tr = trim(model, 25.0)
    dt, n = horizon
    target = tr.x.copy()
    target[2] = tr.x[2] - climb
    target[8] = tr.x[8] + turn
    ocp = OCP(model, N=n, T=n * dt)
    ocp.set_bounds("phi", -BANK_MAX, BANK_MAX)
    ref = ocp.parameter("ref", 12, target)
    e = ocp.x - ref
    w = ca.DM([0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 20.0, 0.1, 0.1, 0.1])
    eu = ocp.u - ca.DM(tr.u)
    ocp.running_cost(ca.dot(e, w * e) + ca.dot(eu, ca.DM([10.0, 10.0, 10.0, 1.0]) * eu))
    ocp.terminal_cost(n * dt * 10 * ca.dot(ocp.xf - ref, w * (ocp.xf - ref)))
    options.setdefault("qp_solver", "daqp")   # sparse qrqp hit its iteration limit here
    options.setdefault("substeps", 2)   # one RK4 step of 0.15 s misses the roll: bank +2.8°
    mpc, build = _build(ocp, scheme=scheme, reference="ref", soft_states=["phi"], **options)
    mpc.reset(u_guess=tr.u)   # the first plan: trim state and trim inputs at every stage
    climb_time, turn_time = climb / 2.5, abs(turn) / np.radians(20.0)

    def command(t: float) -> np.ndarray:
        # the command ramps to the target: climb at 2.5 m/s, heading rate 20°/s
        r = target.copy()
        r[2] = tr.x[2] - climb * min(1.0, t / climb_time)
        r[8] = tr.x[8] + turn * min(1.0, t / turn_time)
        return r

    log = closed_loop(model, mpc, tr.x, duration, reference=command)
    run = MPCRun("fixed-wing climb and turn", log, mpc, build_s=build)
    xf = log.x[-1]
    run.info["trim throttle"] = float(tr.u[3])
    run.check("final altitude error (m)", abs(xf[2] - target[2]), 0.5)
    run.check("final heading error (deg)", float(np.degrees(abs(xf[8] - target[8]))), 1.0)
    run.check("final airspeed error (m/s)", abs(float(np.linalg.norm(xf[3:6])) - 25.0), 1.0)
    run.check("max |bank| (deg)", float(np.degrees(np.max(np.abs(log.x[:, 6])))),
              float(np.degrees(BANK_MAX)) + 1.0)
    run.check("max input bound violation",
              float(max(np.max(log.u - model.u_ub), np.max(model.u_lb - log.u))), 1e-9)
    return run


# ====================================================================== figures
def plot_plane_path(run: MPCRun, path: Path, reference: Callable[[float], np.ndarray],
                    obstacles: tuple[tuple[float, float, float], ...] = (),
                    robot_radius: float = 0.0) -> Path:
    """The plant's path in the plane (first two states) against the reference's, with
    circular obstacles (grown by ``robot_radius`` as dashed circles); saved to ``path``."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    log = run.log
    ref = np.array([reference(t)[:2] for t in np.linspace(0.0, log.t[-1], 400)])
    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    ax.plot(ref[:, 0], ref[:, 1], "k:", lw=1.0, label="reference")
    ax.plot(log.x[:, 0], log.x[:, 1], color="C0", lw=1.6, label="plant")
    for k, pred in sorted(log.predictions.items())[::3]:
        ax.plot(pred.x[:, 0], pred.x[:, 1], color="C1", lw=0.8, ls="--", alpha=0.7,
                label="predictions" if k == 0 else None)
    for ox, oy, ro in obstacles:
        ax.add_patch(plt.Circle((ox, oy), ro, color="C3", alpha=0.35))
        ax.add_patch(plt.Circle((ox, oy), ro + robot_radius, color="C3", fill=False, ls="--"))
    ax.set_aspect("equal")
    ax.set_xlabel(f"{log.state_names[0]} [{log.state_units[0]}]")
    ax.set_ylabel(f"{log.state_names[1]} [{log.state_units[1]}]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(run.name)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ====================================================================== demo section
def run(outdir: Path) -> DemoResult:
    """The cart-pole P2 (RTI), the differential drive among obstacles and the two-link arm:
    ok when each meets its goal checks with no fallback step."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    lines: list[str] = []
    figures: list[Path] = []
    runs = [cartpole_stabilisation(), diffdrive_obstacles(), arm_tracking()]
    for r, stem in zip(runs, ("mpc_cartpole", "mpc_diffdrive", "mpc_arm")):
        lines += r.summary()
        fig = r.log.plot(outdir / f"{stem}.png", title=r.name)
        plt.close(fig)
        figures.append(outdir / f"{stem}.png")
    figures.append(plot_plane_path(runs[1], outdir / "mpc_diffdrive_path.png", path_reference,
                                   OBSTACLES, ROBOT_RADIUS))
    lines.append(f"Published reference (benchmarks/PROBLEMS.md, P2): closed-loop cost "
                 f"{P2_COST}, final error {P2_FINAL_ERROR}")
    return DemoResult("mpc", all(r.ok for r in runs), lines, figures)
