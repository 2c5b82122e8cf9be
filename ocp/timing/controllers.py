"""Tracking controllers for serial chains, step-response metrics, and friction fitting.

Joint-space laws (Hutter 2018, "Dynamic control"; Mustafa 2015, computed-torque PD), all of the form
``tau = controller(q, qd, q_ref, qd_ref, qdd_ref)`` with (n,) arguments, numbers in and numpy
out, or CasADi symbols in and symbols out:

* ``JointPD``          joint impedance  τ = Kp (q* - q) + Kd (q̇* - q̇)
* ``PDGravity``        the same plus the model's gravity ĝ(q)
* ``ComputedTorque``   inverse dynamics τ = M̂ (q̈* + Kd ė + Kp e) + b̂ + ĝ (+ τ̂_f)
* ``OperationalSpace`` τ = Jᵀ (Λ ẇ* + μ + p) with Λ = (J M⁻¹ Jᵀ)⁻¹, μ = Λ J M⁻¹ b - Λ J̇ q̇,
  p = Λ J M⁻¹ g and ẇ* = ẇ_ref + Kd (w_ref - w) + Kp e (task-space PD); the task reference
  is the tool motion of the joint reference (fk, J q̇*, J q̈* + J̇ q̇*)

Kinematic: ``ResolvedRate``, q̇ = J⁺ (v* + Kp e) with a damped pseudo-inverse (Hutter 2018,
trajectory control; Mustafa 2015, resolved-rate via J⁻¹).

``step_metrics``: rise time, settling time and overshoot of a step response (Mustafa 2015).
``fit_friction``: least-squares fit of the Stribeck + Coulomb + viscous model of Mustafa 2015,
f(v) = g1 (tanh(g2 v) - tanh(g3 v)) + g4 tanh(g5 v) + g6 v, with the fit percentage
100 (1 - ‖f - f̂‖ / ‖f - mean f‖) (MATLAB's NRMSE "fit" of the seed's figures).

Gains: a scalar (k I), an (n,) vector (diagonal) or an (n, n) matrix (task gains: task size).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from models.friction import JointFriction
from ocp.timing.robot import ChainDynamics, ChainKinematics
from solvers.checks import is_symbolic
from solvers.errors import DimensionError, InvalidInputError, NonFiniteError, SolverError

__all__ = ["ComputedTorque", "FrictionFit", "JointController", "JointPD", "OperationalSpace",
           "PDGravity", "ResolvedRate", "StepMetrics", "fit_friction", "gain_matrix",
           "orientation_error", "step_metrics"]


def gain_matrix(k: Any, n: int, name: str = "gain") -> np.ndarray:
    """An (n, n) gain from a scalar, an (n,) diagonal or an (n, n) matrix; finite, >= 0
    on the diagonal."""
    arr = np.asarray(k, dtype=float)
    if arr.ndim == 0:
        arr = float(arr) * np.eye(n)
    elif arr.shape == (n,):
        arr = np.diag(arr)
    elif arr.shape != (n, n):
        raise DimensionError(f"{name}: expected a scalar, ({n},) or ({n}, {n}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{name}: expected finite gains")
    if np.any(np.diag(arr) < 0):
        raise InvalidInputError(f"{name}: expected non-negative diagonal gains, got "
                                f"{np.diag(arr)}")
    return arr


def orientation_error(c_ref: Any, c: Any) -> Any:
    """Orientation error ½ Σ_i c_i × c_ref,i (3,) of rotation C against C_ref (columns c_i;
    Siciliano et al., Robotics, eq. 3.85): sin(θ) n for a rotation by θ about n, smooth (also
    symbolically) and zero at C = C_ref."""
    sym = is_symbolic(c_ref, c)
    if sym:
        out = 0
        for i in range(3):
            out = out + ca.cross(c[:, i], c_ref[:, i])
        return 0.5 * out
    a, b = np.asarray(c, dtype=float), np.asarray(c_ref, dtype=float)
    return 0.5 * sum(np.cross(a[:, i], b[:, i]) for i in range(3))


# ------------------------------------------------------------------------------ joint laws
class JointController:
    """Base class: a control law ``tau = law(q, qd, q_ref, qd_ref, qdd_ref)`` on n joints.

    Subclasses define ``_law`` on CasADi SX symbols; the compiled Function serves numeric
    calls (numpy out) and symbolic calls (symbols out, e.g. inside a closed-loop ODE)."""

    name = "controller"

    def __init__(self, n: int) -> None:
        self.n = int(n)
        self._fn: ca.Function | None = None

    def _law(self, q: Any, qd: Any, qr: Any, qdr: Any, qddr: Any) -> Any:
        raise NotImplementedError

    def function(self) -> ca.Function:
        """CasADi Function ``(q, qd, q_ref, qd_ref, qdd_ref) -> tau``, all (n, 1)."""
        if self._fn is None:
            args = [ca.SX.sym(nm, self.n) for nm in ("q", "qd", "q_ref", "qd_ref", "qdd_ref")]
            self._fn = ca.Function(self.name, args, [self._law(*args)],
                                   ["q", "qd", "q_ref", "qd_ref", "qdd_ref"], ["tau"])
        return self._fn

    def __call__(self, q: Any, qd: Any, q_ref: Any, qd_ref: Any = None,
                 qdd_ref: Any = None) -> Any:
        """Joint torques (n,) for the state (q, q̇) and the reference (q*, q̇*, q̈*)
        (q̇* and q̈* default to zero: regulation)."""
        n = self.n
        zero = np.zeros(n)
        args = [q, qd, q_ref, zero if qd_ref is None else qd_ref,
                zero if qdd_ref is None else qdd_ref]
        fn = self.function()
        if is_symbolic(*args):
            return fn(*args)
        vals = []
        for nm, a in zip(("q", "qd", "q_ref", "qd_ref", "qdd_ref"), args):
            v = np.asarray(a, dtype=float).reshape(-1)
            if v.shape != (n,):
                raise DimensionError(f"{self.name}: {nm} expected ({n},), got {v.shape}")
            vals.append(v)
        return np.asarray(fn(*vals).full()).reshape(-1)


class JointPD(JointController):
    """Joint impedance control τ = Kp (q* - q) + Kd (q̇* - q̇) (no model)."""

    name = "joint_pd"

    def __init__(self, n: int, kp: Any, kd: Any) -> None:
        super().__init__(n)
        self.kp = gain_matrix(kp, n, "kp")
        self.kd = gain_matrix(kd, n, "kd")

    def _law(self, q: Any, qd: Any, qr: Any, qdr: Any, qddr: Any) -> Any:
        return ca.mtimes(ca.DM(self.kp), qr - q) + ca.mtimes(ca.DM(self.kd), qdr - qd)


class PDGravity(JointPD):
    """PD plus gravity compensation τ = Kp (q* - q) + Kd (q̇* - q̇) + ĝ(q) (``chain``: the
    controller's model)."""

    name = "pd_gravity"

    def __init__(self, chain: ChainDynamics, kp: Any, kd: Any) -> None:
        super().__init__(chain.n, kp, kd)
        self.chain = chain

    def _law(self, q: Any, qd: Any, qr: Any, qdr: Any, qddr: Any) -> Any:
        return super()._law(q, qd, qr, qdr, qddr) + self.chain.gravity(q)


class ComputedTorque(JointController):
    """Inverse-dynamics control τ = M̂(q) (q̈* + Kd (q̇* - q̇) + Kp (q* - q)) + b̂(q, q̇) + ĝ(q)
    (+ the model's friction τ̂_f(q̇) when ``friction``). With an exact model every joint error
    obeys ë + Kd ė + Kp e = 0 (ωn = √kp, ζ = kd / (2 √kp) for scalar gains)."""

    name = "computed_torque"

    def __init__(self, chain: ChainDynamics, kp: Any, kd: Any, friction: bool = True) -> None:
        super().__init__(chain.n)
        self.chain = chain
        self.kp = gain_matrix(kp, self.n, "kp")
        self.kd = gain_matrix(kd, self.n, "kd")
        self.friction = friction

    def _law(self, q: Any, qd: Any, qr: Any, qdr: Any, qddr: Any) -> Any:
        ch = self.chain
        v = qddr + ca.mtimes(ca.DM(self.kd), qdr - qd) + ca.mtimes(ca.DM(self.kp), qr - q)
        tau = ca.mtimes(ch.mass_matrix(q), v) + ch.bias(q, qd) + ch.gravity(q)
        if self.friction:
            tau = tau + ch.friction_torque(qd)
        return tau


class OperationalSpace(JointController):
    """Operational-space control of the tool (Hutter 2018): τ = Jᵀ (Λ ẇ* + μ + p),
    Λ = (J M⁻¹ Jᵀ)⁻¹, μ = Λ J M⁻¹ b - Λ J̇ q̇, p = Λ J M⁻¹ g, with the task-space PD
    ẇ* = ẇ_ref + Kd (w_ref - w) + Kp e.

    Args:
        chain: the controller's model.
        kp, kd: task gains (task size m = 6 for ``task="pose"``, 3 for "position").
        task: "pose" (position error p_ref - p, orientation error ``orientation_error``) or
            "position".
        null_kp, null_kd: joint PD towards the joint reference, projected into the dynamic
            null space of the task, N = I - Jᵀ J̄ᵀ with J̄ = M⁻¹ Jᵀ Λ (redundant chains or a
            position task).
        friction: add the model's friction torque τ̂_f(q̇).

    The call takes the joint reference (q*, q̇*, q̈*) like the joint controllers; the task
    reference is its tool motion: pose fk(q*), twist J(q*) q̇*, acceleration
    J(q*) q̈* + J̇(q*, q̇*) q̇*.
    """

    name = "operational_space"

    def __init__(self, chain: ChainDynamics, kp: Any, kd: Any, task: str = "pose",
                 null_kp: Any = 0.0, null_kd: Any = 0.0, friction: bool = True) -> None:
        super().__init__(chain.n)
        if task not in ("pose", "position"):
            raise InvalidInputError(f"task: expected 'pose' or 'position', got {task!r}")
        self.chain = chain
        self.task = task
        m = 6 if task == "pose" else 3
        if m > self.n:
            raise InvalidInputError(f"task {task!r} needs at least {m} joints, chain has "
                                    f"{self.n}")
        self.m = m
        self.kp = gain_matrix(kp, m, "kp")
        self.kd = gain_matrix(kd, m, "kd")
        self.null_kp = gain_matrix(null_kp, self.n, "null_kp")
        self.null_kd = gain_matrix(null_kd, self.n, "null_kd")
        self.friction = friction

    def _task(self, q: Any, qd: Any) -> tuple[Any, Any, Any, Any]:
        """(pose (4, 4), J (m, n), J̇ q̇ (m,), twist (m,)) of the tool."""
        ch = self.chain
        jac = ch.jacobian(q)
        jdqd = ch.jdot_qdot(q, qd)
        if self.task == "position":
            jac, jdqd = jac[:3, :], jdqd[:3]
        return ch.fk(q), jac, jdqd, ca.mtimes(jac, qd)

    def _law(self, q: Any, qd: Any, qr: Any, qdr: Any, qddr: Any) -> Any:
        ch = self.chain
        t_ref, j_ref, jd_ref, w_ref = self._task(qr, qdr)
        a_ref = ca.mtimes(j_ref, qddr) + jd_ref
        pose, jac, jdqd, w = self._task(q, qd)
        e = t_ref[:3, 3] - pose[:3, 3]
        if self.task == "pose":
            e = ca.vertcat(e, orientation_error(t_ref[:3, :3], pose[:3, :3]))
        wd_star = a_ref + ca.mtimes(ca.DM(self.kd), w_ref - w) + ca.mtimes(ca.DM(self.kp), e)
        mass = ch.mass_matrix(q)
        minv_jt = ca.solve(mass, jac.T)
        lam = ca.inv(ca.mtimes(jac, minv_jt))
        b = ch.bias(q, qd)
        g = ch.gravity(q)
        jbar_t = ca.mtimes(lam, minv_jt.T)                   # J̄ᵀ = Λ J M⁻¹
        mu = ca.mtimes(jbar_t, b) - ca.mtimes(lam, jdqd)
        p = ca.mtimes(jbar_t, g)
        tau = ca.mtimes(jac.T, ca.mtimes(lam, wd_star) + mu + p)
        if np.any(self.null_kp) or np.any(self.null_kd):
            tau0 = (ca.mtimes(ca.DM(self.null_kp), qr - q) + ca.mtimes(ca.DM(self.null_kd),
                                                                        qdr - qd))
            null = ca.DM.eye(self.n) - ca.mtimes(jac.T, jbar_t)
            tau = tau + ca.mtimes(null, tau0)
        if self.friction:
            tau = tau + ch.friction_torque(qd)
        return tau


# ------------------------------------------------------------------------------ resolved rate
class ResolvedRate:
    """Resolved-rate (inverse differential kinematics) control of the tool:
    q̇ = J⁺(q) (v* + Kp e), J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹ (damped for λ > 0). With λ = 0 and a
    full-rank J the task error obeys ė = -Kp e.

    Args:
        chain: the chain (kinematics only).
        kp: task gain (m = 3 for ``task="position"``, 6 for "pose"), 1/s.
        task: "position" or "pose" (orientation error ``orientation_error``).
        damping: λ of the damped pseudo-inverse, in the task's units (m, rad); 0 for the
            plain pseudo-inverse.
    """

    def __init__(self, chain: ChainKinematics, kp: Any, task: str = "position",
                 damping: float = 0.0) -> None:
        if task not in ("pose", "position"):
            raise InvalidInputError(f"task: expected 'pose' or 'position', got {task!r}")
        if not np.isfinite(damping) or damping < 0:
            raise InvalidInputError(f"damping: expected >= 0, got {damping}")
        self.chain = chain
        self.task = task
        self.m = 6 if task == "pose" else 3
        self.kp = gain_matrix(kp, self.m, "kp")
        self.damping = float(damping)
        self._fn: ca.Function | None = None

    def function(self) -> ca.Function:
        """CasADi Function ``(q, target (4, 4) pose, v_ref (m,)) -> qd``."""
        if self._fn is None:
            n = self.chain.n
            q = ca.SX.sym("q", n)
            target = ca.SX.sym("target", 4, 4)
            v = ca.SX.sym("v_ref", self.m)
            pose = self.chain.fk(q)
            jac = self.chain.jacobian(q)
            e = target[:3, 3] - pose[:3, 3]
            if self.task == "pose":
                e = ca.vertcat(e, orientation_error(target[:3, :3], pose[:3, :3]))
            else:
                jac = jac[:3, :]
            lhs = ca.mtimes(jac, jac.T) + self.damping ** 2 * ca.DM.eye(self.m)
            qd = ca.mtimes(jac.T, ca.solve(lhs, v + ca.mtimes(ca.DM(self.kp), e)))
            self._fn = ca.Function("resolved_rate", [q, target, v], [qd],
                                   ["q", "target", "v_ref"], ["qd"])
        return self._fn

    def velocity(self, q: Any, target: Any, v_ref: Any = None) -> Any:
        """Joint velocity command (n,) towards ``target``: a (4, 4) pose, or a (3,) position
        for the position task; ``v_ref`` (m,) the reference tool velocity (default 0)."""
        tgt = target
        if not is_symbolic(target):
            arr = np.asarray(target, dtype=float)
            if arr.shape == (3,):
                tgt = np.eye(4)
                tgt[:3, 3] = arr
            elif arr.shape != (4, 4):
                raise DimensionError(f"target: expected (4, 4) or (3,), got {arr.shape}")
            else:
                tgt = arr
        v = np.zeros(self.m) if v_ref is None else v_ref
        out = self.function()(q, tgt, v)
        if is_symbolic(q, target, v):
            return out
        return np.asarray(out.full()).reshape(-1)

    def simulate(self, q0: Any, t: Any, target: Any, v_ref: Any = None,
                 rtol: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
        """Integrate q̇ = velocity(q, target, v_ref) (fixed target) on times t (K,) with
        scipy's DOP853; returns (t (K,), q (K, n))."""
        from scipy.integrate import solve_ivp

        tt = np.asarray(t, dtype=float).reshape(-1)
        sol = solve_ivp(lambda _t, q: self.velocity(q, target, v_ref), (tt[0], tt[-1]),
                        np.asarray(q0, dtype=float), t_eval=tt, rtol=rtol, atol=rtol,
                        method="DOP853")
        if not sol.success:
            raise SolverError("ResolvedRate.simulate: integration failed", status=sol.message)
        return tt, sol.y.T


# ------------------------------------------------------------------------------ step response
@dataclass(frozen=True)
class StepMetrics:
    """Step-response metrics.

    Attributes:
        rise_time: time from 10 % to 90 % of the step (the ``rise`` fractions), s.
        settling_time: time after which the response stays within the band around its final
            value (``settle`` fraction of the step), s from the step.
        overshoot: peak excess over the final value, percent of the step (0 if none).
        peak_time: time of the extreme value, s. peak: the extreme value.
        final: the final value used; step: final - initial.
    """

    rise_time: float
    settling_time: float
    overshoot: float
    peak_time: float
    peak: float
    final: float
    step: float


def _crossing(t: np.ndarray, y: np.ndarray, level: float) -> float:
    """First time y crosses ``level`` upwards (linear interpolation), nan if never."""
    above = np.flatnonzero(y >= level)
    if above.size == 0:
        return float("nan")
    i = int(above[0])
    if i == 0:
        return float(t[0])
    y0, y1 = y[i - 1], y[i]
    return float(t[i - 1] + (level - y0) / (y1 - y0) * (t[i] - t[i - 1]))


def step_metrics(t: Any, y: Any, *, initial: float | None = None, final: float | None = None,
                 rise: tuple[float, float] = (0.1, 0.9), settle: float = 0.02) -> StepMetrics:
    """Rise time, settling time and overshoot of a scalar step response y(t).

    Args:
        t: (K,) times, s (the step at t[0]).
        y: (K,) response.
        initial, final: the values before and after the step (default y[0] and y[-1]).
        rise: fractions of the step between which the rise time is measured.
        settle: half-width of the settling band, as a fraction of the step.
    """
    tt = np.asarray(t, dtype=float).reshape(-1)
    yy = np.asarray(y, dtype=float).reshape(-1)
    if tt.shape != yy.shape or tt.size < 3:
        raise DimensionError(f"t and y: expected equal shapes (K >= 3,), got {tt.shape}, "
                             f"{yy.shape}")
    if not (np.all(np.isfinite(tt)) and np.all(np.isfinite(yy))):
        raise NonFiniteError("t, y: expected finite values")
    y0 = float(yy[0] if initial is None else initial)
    yf = float(yy[-1] if final is None else final)
    step = yf - y0
    if step == 0:
        raise InvalidInputError("step_metrics: the response has no step (final == initial)")
    z = (yy - y0) / step                        # normalised: 0 -> 1
    tr = _crossing(tt, z, rise[1]) - _crossing(tt, z, rise[0])
    outside = np.flatnonzero(np.abs(z - 1.0) > settle)
    if outside.size == 0:
        ts = 0.0
    elif outside[-1] == tt.size - 1:
        ts = float("nan")                        # never settles within the record
    else:
        i = int(outside[-1])
        # interpolate where |z - 1| re-enters the band between samples i and i + 1
        d0, d1 = abs(z[i] - 1.0) - settle, abs(z[i + 1] - 1.0) - settle
        ts = float(tt[i] + d0 / (d0 - d1) * (tt[i + 1] - tt[i]) - tt[0])
    k = int(np.argmax(z))
    return StepMetrics(rise_time=float(tr), settling_time=ts,
                       overshoot=float(max(0.0, 100.0 * (z[k] - 1.0))),
                       peak_time=float(tt[k] - tt[0]), peak=float(yy[k]), final=yf, step=step)


# ------------------------------------------------------------------------------ friction fit
@dataclass(frozen=True)
class FrictionFit:
    """Result of ``fit_friction``.

    Attributes:
        friction: the fitted ``JointFriction``. gammas: its (g1, ..., g6).
        fit_percent: 100 (1 - ‖f - f̂‖ / ‖f - mean f‖) (100 = perfect).
        rmse: root-mean-square residual (force or torque units).
        cost: the least-squares cost ½ ‖f - f̂‖².
    """

    friction: JointFriction
    gammas: tuple[float, ...]
    fit_percent: float
    rmse: float
    cost: float


def _friction_model(g: np.ndarray, v: np.ndarray) -> np.ndarray:
    return (g[0] * (np.tanh(g[1] * v) - np.tanh(g[2] * v)) + g[3] * np.tanh(g[4] * v)
            + g[5] * v)


def fit_friction(v: Any, f: Any, x0: Sequence[float] | None = None,
                 starts: int = 8, seed: int = 0) -> FrictionFit:
    """Fit f(v) = g1 (tanh(g2 v) - tanh(g3 v)) + g4 tanh(g5 v) + g6 v to data.

    Args:
        v: (K,) velocities (rad/s or m/s), f: (K,) measured friction (N m or N).
        x0: initial (g1, ..., g6); default: several starts built from the data (the slope
            and intercept at high speed for g6 and g4, sharpness scales from the velocity
            range).
        starts: number of starts (the best fit is kept). seed: their random seed.

    All gammas are kept >= 0 (g2, g5 > 0): the bump of the Stribeck term then needs g2 > g3.
    """
    from scipy.optimize import least_squares

    vv = np.asarray(v, dtype=float).reshape(-1)
    ff = np.asarray(f, dtype=float).reshape(-1)
    if vv.shape != ff.shape or vv.size < 6:
        raise DimensionError(f"v, f: expected equal shapes with >= 6 samples, got {vv.shape}, "
                             f"{ff.shape}")
    if not (np.all(np.isfinite(vv)) and np.all(np.isfinite(ff))):
        raise NonFiniteError("v, f: expected finite values")
    vmax = float(np.max(np.abs(vv)))
    if vmax == 0:
        raise InvalidInputError("fit_friction: all velocities are zero")
    # data-driven starting values
    fast = np.abs(vv) >= 0.5 * vmax
    if np.count_nonzero(fast) >= 2:
        a = np.column_stack([np.sign(vv[fast]), vv[fast]])
        coul, visc = np.linalg.lstsq(a, ff[fast], rcond=None)[0]
    else:
        coul, visc = float(np.mean(np.abs(ff))), 0.0
    coul, visc = max(coul, 1e-6), max(visc, 0.0)
    rng = np.random.default_rng(seed)
    guesses = [np.array(x0, dtype=float)] if x0 is not None else []
    scale = 1.0 / vmax
    for i in range(starts):
        sharp = scale * 10.0 ** rng.uniform(1.0, 3.0)
        rise_ = scale * 10.0 ** rng.uniform(0.5, 2.5)
        decay = rise_ * 10.0 ** rng.uniform(-2.0, -0.3)
        bump = abs(coul) * (0.5 if i else 0.3) * rng.uniform(0.2, 2.0)
        guesses.append(np.array([bump, rise_, decay, coul, sharp, visc]))
    lo = np.array([0.0, 1e-9, 0.0, 0.0, 1e-9, 0.0])
    hi = np.full(6, np.inf)
    best = None
    for g0 in guesses:
        g0 = np.clip(g0, lo + 1e-12, None)
        try:
            res = least_squares(lambda g: _friction_model(g, vv) - ff, g0, bounds=(lo, hi),
                                x_scale="jac", method="trf", max_nfev=4000, xtol=1e-12,
                                ftol=1e-12, gtol=1e-12)
        except ValueError:
            continue
        if best is None or res.cost < best.cost:
            best = res
    if best is None:
        raise SolverError("fit_friction: every least-squares start failed", status="failed")
    g = best.x
    resid = _friction_model(g, vv) - ff
    denom = float(np.linalg.norm(ff - np.mean(ff)))
    fit = 100.0 * (1.0 - float(np.linalg.norm(resid)) / denom) if denom > 0 else float("nan")
    return FrictionFit(friction=JointFriction.from_gammas(g), gammas=tuple(float(x) for x in g),
                       fit_percent=fit, rmse=float(np.sqrt(np.mean(resid ** 2))),
                       cost=float(best.cost))
