"""Validation of a timed joint trajectory by closed-loop simulation.

``validate_tracking(chain, reference, controller)`` integrates the chain's forward dynamics
(CVODES, tight tolerances) with the controller acting continuously on the simulated state and
the exact reference, optionally with a model mismatch (the plant's inertial parameters scaled
by 1 + mismatch, or another chain as the plant), and reports the tracking error, the torques
against their limits and a verdict. ``closed_loop_step`` gives a joint step response and its
metrics (``ocp.timing.step_response.step_metrics``). Plots are in ``ocp.plot.timing``.

The reference is a ``Reference``: from a ``TimingResult`` (exact: q(s(t)) with the piecewise
quadratic s(t) of the time parametrisation), from a ``Trajectory`` (the joint part of its
state interpolant, differentiated), or from a ``PiecewisePolynomial`` q(t). Integration runs
interval by interval over the reference's breaks, so its derivative jumps are resolved.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from models.integrators import cvodes
from ocp.timing.controllers import JointController
from ocp.timing.robot import ChainDynamics
from ocp.timing.step_response import StepMetrics, step_metrics
from solvers.errors import DimensionError, InvalidInputError, SolverError

__all__ = ["ClosedLoopSimulation", "Reference", "TrackingReport", "as_reference",
           "closed_loop_step", "simulate_closed_loop", "validate_tracking"]


# ------------------------------------------------------------------------------ reference
class Reference:
    """A joint reference q*(t), q̇*(t), q̈*(t) on [breaks[0], breaks[-1]], smooth between
    breaks. Build with ``from_timing``, ``from_trajectory`` or ``from_polynomial``."""

    def __init__(self, kind: str, breaks: np.ndarray, params: np.ndarray, n: int,
                 path: Any = None, degree: int = 0) -> None:
        self.kind = kind
        self.breaks = np.asarray(breaks, dtype=float)
        self.params = np.asarray(params, dtype=float)      # (N, P) per interval
        self.n = n
        self.path = path
        self.degree = degree

    @classmethod
    def from_timing(cls, result: Any) -> Reference:
        """Exact reference of a ``ocp.timing.TimingResult``: per interval (s_i, ṡ_i, s̈_i)."""
        params = np.column_stack([result.grid[:-1], result.sd[:-1], result.sdd])
        return cls("timing", result.t, params, result.path.n, path=result.path)

    @classmethod
    def from_polynomial(cls, pp: Any) -> Reference:
        """Reference q*(t) = ``pp(t)`` (a ``PiecewisePolynomial`` of n joints), q̇*, q̈* its
        derivatives."""
        coeffs = np.asarray(pp.coeffs)                      # (N, d+1, n)
        return cls("poly", pp.breaks, coeffs.reshape(coeffs.shape[0], -1), coeffs.shape[2],
                   degree=coeffs.shape[1] - 1)

    @classmethod
    def from_trajectory(cls, traj: Any, n: int | None = None) -> Reference:
        """The joint positions of a ``Trajectory`` with states (q, q̇): the first n columns of
        its state interpolant (n = nx / 2 by default), differentiated."""
        from ocp.trajectory import PiecewisePolynomial

        pp = traj.x_interp
        nq = pp.n // 2 if n is None else int(n)
        coeffs = np.asarray(pp.coeffs)[:, :, :nq]
        if coeffs.shape[1] < 3:                             # keep q̈ meaningful
            pad = np.zeros((coeffs.shape[0], 3 - coeffs.shape[1], nq))
            coeffs = np.concatenate([coeffs, pad], axis=1)
        return cls.from_polynomial(PiecewisePolynomial(pp.breaks, coeffs))

    @classmethod
    def constant(cls, q: Any, duration: float, pieces: int = 1) -> Reference:
        """A constant reference q* (a set point), q̇* = q̈* = 0, on [0, duration]."""
        from ocp.trajectory import PiecewisePolynomial

        qv = np.asarray(q, dtype=float).reshape(-1)
        breaks = np.linspace(0.0, float(duration), pieces + 1)
        coeffs = np.zeros((pieces, 3, qv.size))
        coeffs[:, 0, :] = qv
        return cls.from_polynomial(PiecewisePolynomial(breaks, coeffs))

    @property
    def duration(self) -> float:
        """End time minus start time, s."""
        return float(self.breaks[-1] - self.breaks[0])

    def expressions(self, tau: Any, p: Any) -> tuple[Any, Any, Any]:
        """(q*, q̇*, q̈*) as CasADi expressions of the local time tau (s since the interval's
        start) and the interval parameters p (P,)."""
        n = self.n
        if self.kind == "timing":
            s = p[0] + p[1] * tau + 0.5 * p[2] * tau ** 2
            sd = p[1] + p[2] * tau
            q, dq, ddq = self.path.casadi_function()(s)
            return q, dq * sd, dq * p[2] + ddq * sd ** 2
        d = self.degree
        c = [p[j * n:(j + 1) * n] for j in range(d + 1)]
        q = c[d]
        for j in range(d - 1, -1, -1):
            q = c[j] + tau * q
        qd = ca.SX.zeros(n) if d < 1 else _horner([j * c[j] for j in range(1, d + 1)], tau)
        qdd = ca.SX.zeros(n) if d < 2 else _horner([j * (j - 1) * c[j] for j in range(2, d + 1)],
                                                   tau)
        return q, qd, qdd

    def __call__(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q*, q̇*, q̈*), each (M, n), at times t (M,)."""
        tt = np.asarray(t, dtype=float).reshape(-1)
        i = np.clip(np.searchsorted(self.breaks, tt, side="right") - 1, 0,
                    self.breaks.size - 2)
        fn = _reference_function(self)
        out = fn.map(tt.size)(ca.DM(tt - self.breaks[i]).T, ca.DM(self.params[i]).T)
        return tuple(np.asarray(o.full()).T for o in out)  # type: ignore[return-value]


def _horner(coeffs: list[Any], tau: Any) -> Any:
    """Σ_k coeffs[k] tau^k (Horner)."""
    out = coeffs[-1]
    for c in reversed(coeffs[:-1]):
        out = c + tau * out
    return out


_REF_CACHE: dict[int, tuple[Reference, ca.Function]] = {}


def _reference_function(ref: Reference) -> ca.Function:
    hit = _REF_CACHE.get(id(ref))
    if hit is not None and hit[0] is ref:
        return hit[1]
    tau = ca.SX.sym("tau")
    p = ca.SX.sym("p", ref.params.shape[1])
    q, qd, qdd = ref.expressions(tau, p)
    fn = ca.Function("reference", [tau, p], [q, qd, qdd])
    if len(_REF_CACHE) > 32:
        _REF_CACHE.clear()
    _REF_CACHE[id(ref)] = (ref, fn)
    return fn


def as_reference(ref: Any) -> Reference:
    """A ``Reference`` from a Reference, TimingResult, Trajectory or PiecewisePolynomial."""
    if isinstance(ref, Reference):
        return ref
    from ocp.timing.result import TimingResult
    from ocp.trajectory import PiecewisePolynomial, Trajectory

    if isinstance(ref, TimingResult):
        return Reference.from_timing(ref)
    if isinstance(ref, Trajectory):
        return Reference.from_trajectory(ref)
    if isinstance(ref, PiecewisePolynomial):
        return Reference.from_polynomial(ref)
    raise InvalidInputError(f"reference: expected a Reference, TimingResult, Trajectory or "
                            f"PiecewisePolynomial, got {type(ref).__name__}")


# ------------------------------------------------------------------------------ plant
def _plant_qdd(plant: ChainDynamics, scale: float, friction: bool, q: Any, qd: Any,
               tau: Any) -> Any:
    """Forward dynamics of the plant: scale (M q̈ + b + g) + τ_f(q̇) = τ."""
    fr = plant.friction_torque(qd) if friction else 0
    rhs = (tau - fr) / scale
    mass = plant.mass_matrix(q)
    return ca.solve(mass, rhs - plant.bias(q, qd) - plant.gravity(q))


@lru_cache(maxsize=16)
def _segment_integrator(ref: Reference, controller: JointController,
                        plant: ChainDynamics, scale: float, friction: bool,
                        saturate: tuple | None,
                        m: int, tol: float) -> ca.Function:
    """F(x0 (2n), p_ref (P), h) -> (x at m+1 equally spaced times of [0, h]) (2n, m+1)."""
    n = ref.n
    x = ca.SX.sym("x", 2 * n)
    p = ca.SX.sym("p", ref.params.shape[1])
    h = ca.SX.sym("h")
    r = ca.SX.sym("r")                                  # normalised time in [0, 1]
    q_r, qd_r, qdd_r = ref.expressions(r * h, p)
    q, qd = x[:n], x[n:]
    tau = controller.function()(q, qd, q_r, qd_r, qdd_r)
    if saturate is not None:
        lim = ca.DM(np.asarray(saturate))
        tau = ca.fmin(ca.fmax(tau, -lim), lim)
    qdd = _plant_qdd(plant, scale, friction, q, qd, tau)
    dae = {"x": x, "t": r, "p": ca.vertcat(p, h), "ode": h * ca.vertcat(qd, qdd)}
    grid = list(np.linspace(0.0, 1.0, m + 1)[1:])
    integ = cvodes("closed_loop", dae, grid, rtol=tol, atol=tol, max_num_steps=100000)
    xm, pm, hm = ca.MX.sym("x", 2 * n), ca.MX.sym("p", ref.params.shape[1]), ca.MX.sym("h")
    xf = integ(x0=xm, p=ca.vertcat(pm, hm))["xf"]
    return ca.Function("segment", [xm, pm, hm], [ca.horzcat(xm, xf)])


@dataclass(frozen=True)
class ClosedLoopSimulation:
    """Samples of a closed-loop run: t (K,) s; q, qd, tau (commanded), q_ref, qd_ref, qdd_ref
    each (K, n)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    qdd_ref: np.ndarray


def simulate_closed_loop(chain: ChainDynamics, reference: Any, controller: JointController,
                         *, mismatch: float = 0.0, plant: ChainDynamics | None = None,
                         friction: bool = True,
                         saturate: bool = False, x0: Any = None,
                         samples_per_interval: int = 4, tol: float = 1e-10,
                         ) -> ClosedLoopSimulation:
    """Integrate the plant under ``controller`` tracking ``reference``; returns samples
    (t (K,), q, q̇, τ, q*, q̇*, q̈* each (K, n)). See ``validate_tracking`` for the
    arguments."""
    ref = as_reference(reference)
    if controller.n != ref.n or chain.n != ref.n:
        raise DimensionError(f"controller ({controller.n}), chain ({chain.n}) and reference "
                             f"({ref.n}) joint counts differ")
    if not np.isfinite(mismatch) or mismatch <= -1:
        raise InvalidInputError(f"mismatch: expected a number > -1, got {mismatch}")
    body = chain if plant is None else plant
    if body.n != ref.n:
        raise DimensionError(f"plant has {body.n} joints, the reference {ref.n}")
    n = ref.n
    m = int(samples_per_interval)
    if m < 1:
        raise InvalidInputError(f"samples_per_interval: expected >= 1, got {m}")
    sat = tuple(float(v) for v in body.tau_max) if saturate else None
    seg = _segment_integrator(ref, controller, body, 1.0 + float(mismatch),
                              bool(friction), sat, m, float(tol))
    q0, qd0, _ = ref(np.array([ref.breaks[0]]))
    x = np.concatenate([q0[0], qd0[0]]) if x0 is None else np.asarray(x0, dtype=float)
    if x.shape != (2 * n,):
        raise DimensionError(f"x0: expected ({2 * n},), got {x.shape}")
    nseg = ref.breaks.size - 1
    xs = np.empty((nseg * m + 1, 2 * n))
    ts = np.empty(nseg * m + 1)
    xs[0], ts[0] = x, ref.breaks[0]
    frac = np.linspace(0.0, 1.0, m + 1)[1:]
    for k in range(nseg):
        h = ref.breaks[k + 1] - ref.breaks[k]
        try:
            out = np.asarray(seg(x, ref.params[k], h).full())
        except RuntimeError as exc:
            raise SolverError(f"closed-loop simulation failed on interval {k} (t = "
                              f"{ref.breaks[k]:.6g} s)", status="integrator failed",
                              hint="the loop may be unstable; lower the mismatch or retune"
                              ) from exc
        xs[1 + k * m: 1 + (k + 1) * m] = out[:, 1:].T
        ts[1 + k * m: 1 + (k + 1) * m] = ref.breaks[k] + frac * h
        x = out[:, -1]
        if not np.all(np.isfinite(x)):
            raise SolverError(f"closed-loop state became non-finite on interval {k}",
                              status="non-finite")
    q_r, qd_r, qdd_r = ref(ts)
    # torques the controller commands at the samples (right after each break)
    law = controller.function().map(ts.size)
    tau = np.asarray(law(xs[:, :n].T, xs[:, n:].T, q_r.T, qd_r.T, qdd_r.T).full()).T
    if saturate:
        lim = np.asarray(body.tau_max)
        tau = np.clip(tau, -lim, lim)
    return ClosedLoopSimulation(ts, xs[:, :n], xs[:, n:], tau, q_r, qd_r, qdd_r)


# ------------------------------------------------------------------------------ report
@dataclass(frozen=True)
class TrackingReport:
    """Outcome of ``validate_tracking``.

    Attributes:
        ok: verdict: tracking error within ``tol`` and torques within the limits.
        t: (K,) sample times, s. q, qd, tau: simulated joints and commanded torques (K, n).
        q_ref, qd_ref: the reference at the samples (K, n).
        error: q_ref - q (K, n), rad. max_error, rms_error: (n,) per joint.
        ee_error: (K,) tool position error ‖p(q_ref) - p(q)‖, m (NaN without kinematics).
        torque_ratio: (n,) max |τ| / τ_max per joint (0 where unlimited).
        tol: the joint error tolerance used, rad. mismatch: the plant's inertial scale - 1.
        lines: a human-readable summary.
    """

    ok: bool
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    error: np.ndarray
    max_error: np.ndarray
    rms_error: np.ndarray
    ee_error: np.ndarray
    torque_ratio: np.ndarray
    tau_max: np.ndarray
    tol: float
    mismatch: float
    controller: str
    lines: list[str] = field(default_factory=list)

    def summary(self) -> str:
        """The report as text."""
        return "\n".join(self.lines)

    def __repr__(self) -> str:
        return (f"TrackingReport(ok={self.ok}, max_error={np.max(self.max_error):.3g} rad, "
                f"torque_ratio={np.max(self.torque_ratio):.3g})")


def validate_tracking(chain: ChainDynamics, reference: Any, controller: JointController, *,
                      mismatch: float = 0.0, plant: ChainDynamics | None = None,
                      friction: bool = True,
                      saturate: bool = False, tol: float = 1e-2, torque_tol: float = 1e-6,
                      x0: Any = None, samples_per_interval: int = 4,
                      sim_tol: float = 1e-10) -> TrackingReport:
    """Simulate the chain tracking ``reference`` under ``controller`` and judge it.

    Args:
        chain: the ``SerialChain`` (the true plant unless ``plant`` is given).
        reference: ``Reference``, ``TimingResult``, ``Trajectory`` (states (q, q̇)) or
            ``PiecewisePolynomial`` q*(t).
        controller: a ``JointController`` (built on the controller's model of the chain).
        mismatch: the plant's mass, first moments and inertias are (1 + mismatch) times the
            chain's: M, b, g scale by that factor (friction unchanged). 0.1: a 10 % heavier
            robot than the controller's model.
        plant: another chain to simulate instead (then ``mismatch`` scales it).
        friction: include the plant's friction.
        saturate: clip the applied torques at the plant's tau_max.
        tol: allowed max joint error, rad. torque_tol: allowed relative torque excess.
        x0: initial state (2n,) (default: on the reference).
        samples_per_interval: output samples per reference interval.
        sim_tol: CVODES relative and absolute tolerance.

    Returns:
        ``TrackingReport``.
    """
    sim = simulate_closed_loop(chain, reference, controller, mismatch=mismatch, plant=plant,
                               friction=friction, saturate=saturate, x0=x0,
                               samples_per_interval=samples_per_interval, tol=sim_tol)
    body = chain if plant is None else plant
    err = sim.q_ref - sim.q
    max_err = np.max(np.abs(err), axis=0)
    rms = np.sqrt(np.mean(err ** 2, axis=0))
    tau_max = np.asarray(body.tau_max, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.isfinite(tau_max), np.max(np.abs(sim.tau), axis=0) / tau_max, 0.0)
    try:
        p_ref = body.batch("fk", sim.q_ref)[:, :3, 3]
        p_sim = body.batch("fk", sim.q)[:, :3, 3]
        ee = np.linalg.norm(p_ref - p_sim, axis=1)
    except Exception:  # noqa: BLE001 - the tool error is extra information
        ee = np.full(sim.t.size, np.nan)
    err_ok = bool(np.max(max_err) <= tol)
    tau_ok = bool(np.max(ratio) <= 1.0 + torque_tol)
    ok = err_ok and tau_ok
    lines = [
        f"tracking {'OK' if ok else 'FAILED'}: {type(controller).__name__}, mismatch "
        f"{100 * mismatch:+.1f} %, {sim.t.size} samples over {sim.t[-1] - sim.t[0]:.4g} s",
        f"  max joint error {np.max(max_err):.3e} rad (allowed {tol:.1e})"
        + ("" if err_ok else "  FAIL"),
        f"  rms joint error {np.max(rms):.3e} rad, max tool position error "
        f"{np.nanmax(ee) if np.any(np.isfinite(ee)) else float('nan'):.3e} m",
        f"  max |tau| / tau_max {np.max(ratio):.4f}" + ("" if tau_ok else "  FAIL")
        + ("  (saturated)" if saturate else ""),
    ]
    for j in range(err.shape[1]):
        lines.append(f"  joint {j}: max error {max_err[j]:.3e} rad, rms {rms[j]:.3e} rad, "
                     f"torque ratio {ratio[j]:.4f}")
    return TrackingReport(ok=ok, t=sim.t, q=sim.q, qd=sim.qd, tau=sim.tau, q_ref=sim.q_ref,
                          qd_ref=sim.qd_ref, error=err, max_error=max_err, rms_error=rms,
                          ee_error=ee, torque_ratio=ratio, tau_max=tau_max, tol=float(tol),
                          mismatch=float(mismatch), controller=type(controller).__name__,
                          lines=lines)


def closed_loop_step(chain: ChainDynamics, controller: JointController, q0: Any, joint: int,
                     amplitude: float, *, duration: float = 2.0, samples: int = 2000,
                     mismatch: float = 0.0, friction: bool = True,
                     ) -> tuple[np.ndarray, np.ndarray, StepMetrics]:
    """Step response of one joint: the set point jumps from q0 to q0 + amplitude e_joint at
    t = 0 (the robot at rest at q0). Returns (t (K,), q_joint (K,), StepMetrics)."""
    q0v = np.asarray(q0, dtype=float).reshape(-1)
    if q0v.shape != (chain.n,):
        raise DimensionError(f"q0: expected ({chain.n},), got {q0v.shape}")
    if not 0 <= joint < chain.n:
        raise InvalidInputError(f"joint: expected 0..{chain.n - 1}, got {joint}")
    target = q0v.copy()
    target[joint] += amplitude
    pieces = max(1, samples // 10)
    ref = Reference.constant(target, duration, pieces=pieces)
    sim = simulate_closed_loop(chain, ref, controller, mismatch=mismatch, friction=friction,
                               x0=np.concatenate([q0v, np.zeros(chain.n)]),
                               samples_per_interval=10)
    y = sim.q[:, joint]
    return sim.t, y, step_metrics(sim.t, y, initial=q0v[joint], final=target[joint])
