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

Step-response metrics: ``ocp.timing.step_response``; friction identification:
``ocp.timing.friction_fit``.

Gains: a scalar (k I), an (n,) vector (diagonal) or an (n, n) matrix (task gains: task size).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ocp.timing.robot import ChainDynamics, ChainKinematics
from solvers.checks import integer, is_symbolic
from solvers.errors import DimensionError, InvalidInputError, NonFiniteError, SolverError

__all__ = ["ComputedTorque", "JointController", "JointPD", "OperationalSpace", "PDGravity",
           "ResolvedRate", "gain_matrix", "orientation_error"]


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
        self.n = integer(n, "n (joints)", 1)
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
