"""Whole-body inverse dynamics of a floating-base robot as a prioritised QP (Hutter 2018).

Operational space control as a sequence of QPs over x = (u̇ (nu), F_c (3 nc), τ (n)) for a
``models.floating.FloatingBase`` standing on the point contacts ``stance`` (ETH velocity
convention: u = (ᴵv_B, ᴮω_IB, q̇_j), see :mod:`models.floating`). The levels, solved with
strict priorities by :class:`solvers.hqp.HQP` (a lower level never raises a higher one's
residual):

1. physics (equalities): the equations of motion M u̇ + b + g = Sᵀ τ + J_cᵀ F_c and stance
   feet that do not accelerate, J_c u̇ + J̇_c u = 0 (F_c: ground forces on the robot, world);
2. limits (inequalities): per stance foot the linearised friction pyramid n·F >= f_min,
   |t_k·F| <= μ n·F (k = 1, 2: two tangents; ``inner_pyramid`` uses μ/√2 so the pyramid lies
   inside the cone), and torque limits |τ| <= τ_max;
3. the motion tasks, in the priority levels the user gives: task-space PD
   J_i u̇ + J̇_i u = ẍ*_i + K_d (ẋ*_i - ẋ_i) + K_p e_i (:class:`FrameMotionTask`: frame position
   and/or orientation, orientation error log(C* Cᵀ) in world axes; :class:`PostureMotionTask`:
   joint PD; :class:`ContactForceTask`: the force on one stance foot, e.g. to unload it before
   lift-off);
4. regularisation: small torques and forces, ``reg_tau`` ||τ||² + ``reg_force`` ||F_c||²
   (picks the internal forces of the stance, which no task sees).

All kinematic quantities (M, b + g, every contact's J_c and J̇_c u, every task frame's pose,
J and J̇ u) come from one CasADi Function of (q, u) compiled once, bound to buffers; J̇ u of a
task frame is ∂(J u)/∂q · q̇(q, u). The controller is numeric (numpy in, numpy out): it runs
a QP per call and has no symbolic form.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ocp.ik.tasks import rotation_log
from solvers.checks import vector
from solvers.errors import DimensionError, InvalidInputError, UnknownNameError
from solvers.hqp import HQP, HQPResult, Level

__all__ = ["ContactForceTask", "FrameMotionTask", "MotionTask", "PostureMotionTask",
           "WBIDResult", "WholeBodyID"]

Reference = Callable[[float], tuple[Any, Any, Any]]


def _vec(value: Any, size: int, name: str) -> np.ndarray:
    """A finite vector (size,) (a scalar is repeated), through the toolbox's one check."""
    return vector(value, size, name, allow_inf=False)

def _gain(value: Any, name: str) -> float:
    try:
        g = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name}: expected a number >= 0, got {value!r}") from exc
    if not (np.isfinite(g) and g >= 0):
        raise InvalidInputError(f"{name}: expected a finite number >= 0, got {value!r}")
    return g


class MotionTask:
    """Base class of the WBID tasks: rows A u̇ = a over u̇ (nu,) (``space`` "acceleration"),
    or rows over the stance forces (``space`` "force", :class:`ContactForceTask`).

    Attributes: name, kp (1/s²), kd (1/s), weight (scalar > 0), reference (t -> target) or
    None (static target), active (False: the task gives the trivial rows 0 = 0, its level
    stays in the stack).
    """

    space = "acceleration"

    def __init__(self, kp: float, kd: float, weight: float, name: str) -> None:
        self.kp = _gain(kp, f"{name} kp")
        self.kd = _gain(kd, f"{name} kd")
        w = _gain(weight, f"{name} weight")
        if w <= 0:
            raise InvalidInputError(f"{name} weight: expected > 0, got {weight!r}")
        self.weight = w
        self.name = name
        self.reference: Reference | None = None
        self.active = True

    def size(self) -> int:
        """Number of rows."""
        raise NotImplementedError

    def needs(self) -> list[str]:
        """Frames whose pose, Jacobian and J̇ u the task reads."""
        return []

    def update(self, t: float) -> None:
        """Set the target from ``reference(t)`` (nothing without a reference)."""
        if self.reference is not None:
            self.set_target(*self.reference(t))

    def set_target(self, *args: Any) -> None:
        """Set the target (see the subclass)."""
        raise NotImplementedError

    def rows(self, q: np.ndarray, u: np.ndarray, kin: Mapping[str, Any]
             ) -> tuple[np.ndarray, np.ndarray]:
        """(A (m, nu), a (m,)): the task asks A u̇ = a."""
        raise NotImplementedError

    def error(self, q: np.ndarray, kin: Mapping[str, Any]) -> np.ndarray:
        """Task-space error e (m,) (target minus current) at q."""
        raise NotImplementedError


class FrameMotionTask(MotionTask):
    """Motion of a frame (a point ``offset`` (3,) m in it for the position rows).

    Rows (world axes): position p̈ = J_v u̇ + J̇_v u = p̈* + kd (ṗ* - ṗ) + kp (p* - p), and/or
    orientation ω̇ = J_ω u̇ + J̇_ω u = ω̇* + kd (ω* - ω) + kp log(C* Cᵀ).

    Args:
        frame: a frame of the floating base's tree (e.g. its root link for the base).
        components: "pose" (6 rows: position, then orientation), "position" or "orientation".
        kp, kd: PD gains (1/s², 1/s). weight: the rows' weight within their level.
        target: static target: position (3,) m, rotation (3, 3), or the pair (p, C) for
            "pose" (see ``set_target``); default: the frame's value at the first solve.
        reference: t -> (position target, velocity, acceleration) for "position";
            (rotation (3, 3), angular velocity, angular acceleration) for "orientation";
            ((p, C), (ṗ, ω), (p̈, ω̇)) for "pose"; None: the static target.
    """

    def __init__(self, frame: str, components: str = "pose", *, kp: float = 100.0,
                 kd: float = 20.0, weight: float = 1.0, offset: Any = (0.0, 0.0, 0.0),
                 target: Any = None, reference: Reference | None = None,
                 name: str | None = None) -> None:
        if components not in ("pose", "position", "orientation"):
            raise InvalidInputError(f"components: expected 'pose', 'position' or "
                                    f"'orientation', got {components!r}")
        super().__init__(kp, kd, weight, name or f"{frame} {components}")
        self.frame = str(frame)
        self.components = components
        self.offset = _vec(offset, 3, f"{self.name} offset")
        self.reference = reference
        self.p_ref: np.ndarray | None = None
        self.v_ref = np.zeros(3)
        self.a_ref = np.zeros(3)
        self.c_ref: np.ndarray | None = None
        self.w_ref = np.zeros(3)
        self.dw_ref = np.zeros(3)
        if target is not None:
            self.set_target(target)

    def size(self) -> int:
        return 6 if self.components == "pose" else 3

    def needs(self) -> list[str]:
        return [self.frame]

    def set_target(self, value: Any, velocity: Any = None, acceleration: Any = None) -> None:
        """Target value, rate and acceleration (world): for "position" p (3,) m, ṗ m/s,
        p̈ m/s²; for "orientation" C (3, 3), ω rad/s, ω̇ rad/s²; for "pose" pairs
        (p, C), (ṗ, ω), (p̈, ω̇) (None: zero rate / acceleration)."""
        if self.components == "pose":
            pairs = [value, velocity, acceleration]
            for i, v in enumerate(pairs):
                if v is None:
                    pairs[i] = (None, None)
                elif not (isinstance(v, (tuple, list)) and len(v) == 2):
                    raise InvalidInputError(f"{self.name}: a pose target is a pair per "
                                            f"argument, got {v!r}")
            self._set_position(pairs[0][0], pairs[1][0], pairs[2][0])
            self._set_rotation(pairs[0][1], pairs[1][1], pairs[2][1])
        elif self.components == "position":
            self._set_position(value, velocity, acceleration)
        else:
            self._set_rotation(value, velocity, acceleration)

    def _set_position(self, p: Any, v: Any, a: Any) -> None:
        if p is not None:
            self.p_ref = _vec(p, 3, f"{self.name} position target")
        self.v_ref = np.zeros(3) if v is None else _vec(v, 3, f"{self.name} velocity")
        self.a_ref = np.zeros(3) if a is None else _vec(a, 3, f"{self.name} acceleration")

    def _set_rotation(self, c: Any, w: Any, dw: Any) -> None:
        if c is not None:
            try:
                cm = np.asarray(c, dtype=float)
            except (TypeError, ValueError) as exc:
                raise InvalidInputError(f"{self.name}: expected a rotation matrix") from exc
            if cm.shape != (3, 3):
                raise DimensionError(f"{self.name} rotation target: expected shape (3, 3), "
                                     f"got {cm.shape}")
            if not np.all(np.isfinite(cm)) or np.abs(cm @ cm.T - np.eye(3)).max() > 1e-6:
                raise InvalidInputError(f"{self.name} rotation target: expected an "
                                        f"orthonormal matrix, got {cm}")
            self.c_ref = cm
        self.w_ref = np.zeros(3) if w is None else _vec(w, 3, f"{self.name} angular velocity")
        self.dw_ref = np.zeros(3) if dw is None else _vec(dw, 3,
                                                          f"{self.name} angular acceleration")

    def _point(self, kin: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                      np.ndarray]:
        """(position, rotation, J (6, nu) of the point, J̇ u (6,) of the point)."""
        pose, jac, jdu, w = kin[self.frame]
        rot = pose[:3, :3]
        if not self.offset.any():
            return pose[:3, 3], rot, jac, jdu
        r = rot @ self.offset
        jv = jac[:3] - np.cross(r[:, None], jac[3:], axis=0)
        # d/dt(ω x r) = ω̇ x r + ω x (ω x r)
        av = jdu[:3] + np.cross(jdu[3:], r) + np.cross(w, np.cross(w, r))
        return pose[:3, 3] + r, rot, np.vstack([jv, jac[3:]]), np.concatenate([av, jdu[3:]])

    def _init_targets(self, p: np.ndarray, rot: np.ndarray) -> None:
        if self.p_ref is None:
            self.p_ref = p.copy()
        if self.c_ref is None:
            self.c_ref = rot.copy()

    def error(self, q: np.ndarray, kin: Mapping[str, Any]) -> np.ndarray:
        p, rot, _, _ = self._point(kin)
        self._init_targets(p, rot)
        assert self.p_ref is not None and self.c_ref is not None
        ep = self.p_ref - p
        eo = rotation_log(self.c_ref @ rot.T)
        return {"pose": np.concatenate([ep, eo]), "position": ep, "orientation": eo}[
            self.components]

    def rows(self, q: np.ndarray, u: np.ndarray, kin: Mapping[str, Any]
             ) -> tuple[np.ndarray, np.ndarray]:
        p, rot, jac, jdu = self._point(kin)
        e = self.error(q, kin)
        vel = jac @ u
        acc_p = self.a_ref + self.kd * (self.v_ref - vel[:3]) - jdu[:3]
        acc_o = self.dw_ref + self.kd * (self.w_ref - vel[3:]) - jdu[3:]
        if self.components == "pose":
            return jac, np.concatenate([acc_p + self.kp * e[:3], acc_o + self.kp * e[3:]])
        if self.components == "position":
            return jac[:3], acc_p + self.kp * e
        return jac[3:], acc_o + self.kp * e


class PostureMotionTask(MotionTask):
    """Joint PD: q̈_j = q̈* + kd (q̇* - q̇_j) + kp (q* - q_j) (n rows; default target: the
    joint positions at the first solve; ``reference``: t -> (q*, q̇*, q̈*))."""

    def __init__(self, n: int, *, kp: float = 100.0, kd: float = 20.0, weight: float = 1.0,
                 target: Any = None, reference: Reference | None = None,
                 name: str = "posture") -> None:
        super().__init__(kp, kd, weight, name)
        if not (isinstance(n, (int, np.integer)) and n >= 1):
            raise InvalidInputError(f"n: expected a positive integer, got {n!r}")
        self.n = int(n)
        self.reference = reference
        self.q_ref = None if target is None else _vec(target, self.n, f"{name} target")
        self.qd_ref = np.zeros(self.n)
        self.qdd_ref = np.zeros(self.n)

    def size(self) -> int:
        return self.n

    def set_target(self, value: Any, velocity: Any = None, acceleration: Any = None) -> None:
        """q* (n,) rad, q̇* (n,) rad/s, q̈* (n,) rad/s² (None: zero)."""
        self.q_ref = _vec(value, self.n, f"{self.name} target")
        self.qd_ref = np.zeros(self.n) if velocity is None else _vec(velocity, self.n,
                                                                     f"{self.name} velocity")
        self.qdd_ref = np.zeros(self.n) if acceleration is None else _vec(
            acceleration, self.n, f"{self.name} acceleration")

    def error(self, q: np.ndarray, kin: Mapping[str, Any]) -> np.ndarray:
        if self.q_ref is None:
            self.q_ref = q[7:].copy()
        return self.q_ref - q[7:]

    def rows(self, q: np.ndarray, u: np.ndarray, kin: Mapping[str, Any]
             ) -> tuple[np.ndarray, np.ndarray]:
        nu = self.n + 6
        a = np.zeros((self.n, nu))
        a[:, 6:] = np.eye(self.n)
        e = self.error(q, kin)
        return a, self.qdd_ref + self.kd * (self.qd_ref - u[6:]) + self.kp * e


class ContactForceTask(MotionTask):
    """Ground force on one stance contact: F_c,k = F* (3 rows over the force variables, world
    axes, N; default target zero: unload the foot before lift-off). ``reference``: t -> F*
    (3,). The contact must be in the stance while the task is active."""

    space = "force"

    def __init__(self, contact: str, *, target: Any = (0.0, 0.0, 0.0), weight: float = 1.0,
                 reference: Callable[[float], Any] | None = None,
                 name: str | None = None) -> None:
        super().__init__(0.0, 0.0, weight, name or f"{contact} force")
        self.contact = str(contact)
        self.force_ref = _vec(target, 3, f"{self.name} target")
        self.force_reference = reference

    def size(self) -> int:
        return 3

    def update(self, t: float) -> None:
        """Set the target from ``reference(t)`` (nothing without a reference)."""
        if self.force_reference is not None:
            self.set_target(self.force_reference(t))

    def set_target(self, value: Any, *unused: Any) -> None:
        """F* (3,) N, world axes."""
        self.force_ref = _vec(value, 3, f"{self.name} target")

    def force_rows(self, stance: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """(A (3, 3 nc), F*) over the stacked stance forces."""
        if self.contact not in stance:
            raise InvalidInputError(f"{self.name}: contact {self.contact!r} is not in the "
                                    f"stance {tuple(stance)}")
        a = np.zeros((3, 3 * len(stance)))
        k = list(stance).index(self.contact)
        a[:, 3 * k:3 * k + 3] = np.eye(3)
        return a, self.force_ref.copy()

    def error(self, q: np.ndarray, kin: Mapping[str, Any]) -> np.ndarray:
        """Not defined from q alone: the force is a decision variable (zeros (0,))."""
        return np.zeros(0)


@dataclass(frozen=True)
class WBIDResult:
    """One whole-body inverse-dynamics solution.

    Attributes:
        du: (nu,) generalized acceleration u̇. forces: (nc, 3) ground forces on the stance
        feet, world axes, N (rows in ``stance`` order). tau: (n,) joint torques, N m.
        x: (nu + 3 nc + n,) the stacked solution (u̇, F_c, τ).
        stance: the contact names. level_names: one per HQP level.
        residuals: weighted residual per level (``HQPResult.residuals``).
        hqp: the full :class:`solvers.hqp.HQPResult`.
    """

    du: np.ndarray
    forces: np.ndarray
    tau: np.ndarray
    x: np.ndarray
    stance: tuple[str, ...]
    level_names: list[str]
    residuals: list[float]
    hqp: HQPResult


class _Kinematics:
    """One compiled Function (q, u) -> M, b + g, all contacts' J_c and J̇_c u, the task
    frames' pose, J, J̇ u and angular velocity; evaluated through buffers."""

    def __init__(self, fb: Any, frames: list[str]) -> None:
        nq, nu = fb.nq, fb.nu
        q, u = ca.SX.sym("q", nq), ca.SX.sym("u", nu)
        names = list(fb.contacts)
        outs = [fb.mass_matrix(q), fb.rnea(q, u, ca.SX.zeros(nu))]
        if names:
            outs += [fb.contact_jacobian(q, names), fb.contact_drift(q, u, names)]
        qdot = fb.qdot(q, u)
        for f in frames:
            pose = fb.frame_pose(q, f)
            jac = fb.frame_jacobian(q, f)
            jdu = ca.jacobian(jac @ u, q) @ qdot
            outs += [pose, jac, jdu, jac[3:, :] @ u]
        outs = [ca.densify(o) for o in outs]
        self.function = ca.Function("wbid_kinematics", [q, u], outs, ["q", "u"],
                                    [f"o{i}" for i in range(len(outs))], {"cse": True})
        self._buf, self._eval = self.function.buffer()
        self._q, self._u = np.zeros(nq), np.zeros(nu)
        self._buf.set_arg(0, memoryview(self._q))
        self._buf.set_arg(1, memoryview(self._u))
        flat = [np.zeros(o.numel()) for o in outs]
        for i, buf in enumerate(flat):
            self._buf.set_res(i, memoryview(buf))
        views = [buf if o.size2() == 1 else buf.reshape((o.size1(), o.size2()), order="F")
                 for buf, o in zip(flat, outs)]
        self.mass, self.h0 = views[0], views[1]
        k = 2
        self.jc_all = views[2] if names else np.zeros((0, nu))
        self.jdu_all = views[3] if names else np.zeros(0)
        if names:
            k = 4
        self.frames = {f: tuple(views[k + 4 * i: k + 4 * i + 4]) for i, f in enumerate(frames)}

    def __call__(self, q: np.ndarray, u: np.ndarray) -> None:
        self._q[:] = q
        self._u[:] = u
        self._eval()


class WholeBodyID:
    """Prioritised whole-body inverse dynamics (see the module docstring).

    Args:
        floating: a ``models.floating.FloatingBase`` with named contacts.
        stance: the contacts on the ground (names of ``floating.contacts``).
        levels: task priority levels, highest first, each a :class:`MotionTask` or a sequence
            of them (same-level tasks are traded off by their weights); they come after the
            physics and limit levels and before the regularisation.
        mu: friction coefficient. normal: (3,) contact normal, world (default +z).
        f_min: smallest normal force, N (>= 0). inner_pyramid: use μ/√2 (pyramid inside the
            cone) instead of μ (|F_t,k| <= μ F_n per tangent, circumscribing it).
        tau_max: (n,) or scalar torque limits, N m (default the tree's ``tau_max``).
        reg_tau, reg_force: weights of the regularisation level (||τ||, ||F_c||).
        solver, damping: passed to :class:`solvers.hqp.HQP`.
    """

    def __init__(self, floating: Any, stance: Sequence[str], levels: Sequence[Any] = (), *,
                 mu: float = 0.7, normal: Any = (0.0, 0.0, 1.0), f_min: float = 0.0,
                 inner_pyramid: bool = False, tau_max: Any = None, reg_tau: float = 1e-3,
                 reg_force: float = 1e-3, solver: str = "daqp", damping: float = 0.0) -> None:
        if not (hasattr(floating, "contacts") and hasattr(floating, "nu")):
            raise InvalidInputError(f"floating: expected a FloatingBase, got "
                                    f"{type(floating).__name__}")
        self.floating = floating
        self.n, self.nq, self.nu = floating.n, floating.nq, floating.nu
        self.mu = _gain(mu, "mu")
        self.f_min = _gain(f_min, "f_min")
        nrm = _vec(normal, 3, "normal")
        if np.linalg.norm(nrm) < 1e-12:
            raise InvalidInputError("normal: expected a non-zero vector")
        nrm = nrm / np.linalg.norm(nrm)
        helper = np.array([1.0, 0, 0]) if abs(nrm[0]) < 0.9 else np.array([0, 1.0, 0])
        t1 = np.cross(helper, nrm)
        t1 /= np.linalg.norm(t1)
        self.frame_axes = np.vstack([t1, np.cross(nrm, t1), nrm])   # rows t1, t2, n
        self.inner_pyramid = bool(inner_pyramid)
        lim = floating.tree.tau_max if tau_max is None else tau_max
        self.tau_max = _vec(lim, self.n, "tau_max")
        if np.any(self.tau_max <= 0):
            raise InvalidInputError(f"tau_max: expected > 0, got {self.tau_max}")
        self.reg_tau = _gain(reg_tau, "reg_tau")
        self.reg_force = _gain(reg_force, "reg_force")
        if self.reg_tau <= 0 or self.reg_force <= 0:
            raise InvalidInputError(f"reg_tau, reg_force: expected > 0, got {reg_tau!r}, "
                                    f"{reg_force!r}")
        self.levels: list[list[MotionTask]] = []
        for k, lev in enumerate(levels):
            tasks = [lev] if isinstance(lev, MotionTask) else list(lev)
            if not tasks or not all(isinstance(t, MotionTask) for t in tasks):
                raise InvalidInputError(f"levels[{k}]: expected MotionTask objects, got {lev!r}")
            for t in tasks:
                if isinstance(t, PostureMotionTask) and t.n != self.n:
                    raise DimensionError(f"{t.name}: expected n = {self.n}, got {t.n}")
                for f in t.needs():
                    if f not in floating.tree.frames:
                        raise UnknownNameError(f"{t.name}: unknown frame {f!r}")
                if isinstance(t, ContactForceTask) and t.contact not in floating.contacts:
                    raise UnknownNameError(f"{t.name}: unknown contact {t.contact!r}; expected "
                                           f"one of {list(floating.contacts)}")
            self.levels.append(tasks)
        self.stance = self._check_stance(stance)
        frames: list[str] = []
        for t in self.tasks:
            for f in t.needs():
                if f not in frames:
                    frames.append(f)
        self._kin = _Kinematics(floating, frames)
        self._hqp = HQP(self.nu + 3 * len(self.stance) + self.n, solver=solver, damping=damping)
        self._solver, self._damping = solver, damping

    @property
    def tasks(self) -> list[MotionTask]:
        """All motion tasks, highest priority first."""
        return [t for lev in self.levels for t in lev]

    @property
    def level_names(self) -> list[str]:
        """Names of the HQP levels: physics, limits, one per task level, regularisation."""
        return ["physics", "limits"] + [" + ".join(t.name for t in lev) for lev in self.levels] \
            + ["regularisation"]

    def _check_stance(self, stance: Sequence[str]) -> tuple[str, ...]:
        names = (stance,) if isinstance(stance, str) else tuple(stance)
        for c in names:
            if c not in self.floating.contacts:
                raise UnknownNameError(f"stance: unknown contact {c!r}; expected one of "
                                       f"{list(self.floating.contacts)}")
        if len(set(names)) != len(names):
            raise InvalidInputError(f"stance: contacts repeated in {names}")
        return names

    def set_stance(self, stance: Sequence[str]) -> None:
        """Change the contacts on the ground (the next solve uses them)."""
        self.stance = self._check_stance(stance)
        self._hqp = HQP(self.nu + 3 * len(self.stance) + self.n, solver=self._solver,
                        damping=self._damping)

    def _state(self, q: Any, u: Any) -> tuple[np.ndarray, np.ndarray]:
        return _vec(q, self.nq, "q"), _vec(u, self.nu, "u")

    def contact_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """(J_c (3 nc, nu), J̇_c u (3 nc,)) of the stance at the last evaluated state."""
        idx = [list(self.floating.contacts).index(c) for c in self.stance]
        rows = np.array([3 * i + k for i in idx for k in range(3)], dtype=int)
        return self._kin.jc_all[rows], self._kin.jdu_all[rows]

    def friction_rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(C (5 nc, 3 nc), l, u): the pyramid rows over F_c (normal, then ±t1, ±t2 per foot)."""
        nc = len(self.stance)
        mu = self.mu / np.sqrt(2.0) if self.inner_pyramid else self.mu
        t1, t2, nrm = self.frame_axes
        block = np.vstack([nrm, t1 - mu * nrm, -t1 - mu * nrm, t2 - mu * nrm, -t2 - mu * nrm])
        c = np.kron(np.eye(nc), block)
        lo = np.tile([self.f_min, -np.inf, -np.inf, -np.inf, -np.inf], nc)
        hi = np.tile([np.inf, 0.0, 0.0, 0.0, 0.0], nc)
        return c, lo, hi

    def hqp_levels(self, q: Any, u: Any, t: float | None = None) -> list[Level]:
        """The HQP levels over x = (u̇, F_c, τ) at (q, u) (targets updated to time t if
        given)."""
        q, u = self._state(q, u)
        self._kin(q, u)
        kin = self._kin.frames
        nu, n, nc = self.nu, self.n, len(self.stance)
        nx = nu + 3 * nc + n
        jc, jdu = self.contact_rows()
        a1 = np.zeros((nu + 3 * nc, nx))
        a1[:nu, :nu] = self._kin.mass
        a1[:nu, nu:nu + 3 * nc] = -jc.T
        a1[6:nu, nu + 3 * nc:] = -np.eye(n)
        a1[nu:, :nu] = jc
        b1 = np.concatenate([-self._kin.h0, -jdu])
        out = [Level.trusted(a1, b1, np.ones(nu + 3 * nc), None, None, None, None, "physics")]
        cf, lf, uf = self.friction_rows()
        c2 = np.zeros((5 * nc + n, nx))
        c2[:5 * nc, nu:nu + 3 * nc] = cf
        c2[5 * nc:, nu + 3 * nc:] = np.eye(n)
        l2 = np.concatenate([lf, -self.tau_max])
        u2 = np.concatenate([uf, self.tau_max])
        out.append(Level.trusted(None, None, None, c2, l2, u2, np.ones(c2.shape[0]), "limits"))
        for lev, lname in zip(self.levels, self.level_names[2:-1]):
            a_rows, b_rows, w_rows = [], [], []
            for task in lev:
                if not task.active:
                    a_rows.append(np.zeros((task.size(), nx)))
                    b_rows.append(np.zeros(task.size()))
                    w_rows.append(np.full(task.size(), task.weight))
                    continue
                if t is not None:
                    task.update(t)
                full = np.zeros((task.size(), nx))
                if isinstance(task, ContactForceTask):
                    a, b = task.force_rows(self.stance)
                    full[:, nu:nu + 3 * nc] = a
                else:
                    a, b = task.rows(q, u, kin)
                    full[:, :nu] = a
                a_rows.append(full)
                b_rows.append(b)
                w_rows.append(np.full(a.shape[0], task.weight))
            out.append(Level.trusted(np.vstack(a_rows), np.concatenate(b_rows),
                                     np.concatenate(w_rows), None, None, None, None, lname))
        a4 = np.zeros((3 * nc + n, nx))
        a4[:, nu:] = np.eye(3 * nc + n)
        w4 = np.concatenate([np.full(3 * nc, self.reg_force), np.full(n, self.reg_tau)])
        out.append(Level.trusted(a4, np.zeros(3 * nc + n), w4, None, None, None, None,
                                 "regularisation"))
        return out

    def solve(self, q: Any, u: Any, t: float | None = None) -> WBIDResult:
        """Solve the stack at (q (nq,), u (nu,)); ``t`` (s): update the tasks' references.
        Raises :class:`solvers.errors.SolverError` when a level's QP fails."""
        levels = self.hqp_levels(q, u, t)
        res = self._hqp.solve(levels)
        nu, nc = self.nu, len(self.stance)
        x = res.x
        return WBIDResult(du=x[:nu].copy(), forces=x[nu:nu + 3 * nc].reshape(nc, 3).copy(),
                          tau=x[nu + 3 * nc:].copy(), x=x, stance=self.stance,
                          level_names=self.level_names, residuals=res.residuals, hqp=res)

    def policy(self) -> Callable[[float, np.ndarray], np.ndarray]:
        """A feedback law (t, x = (q, u)) -> τ (n,) for ``models.simulate.simulate`` (the
        tasks follow their references at t)."""
        nq = self.nq

        def law(t: float, x: np.ndarray) -> np.ndarray:
            return self.solve(x[:nq], x[nq:], t).tau

        return law

    def frame_terms(self, q: Any, u: Any, frame: str) -> tuple[np.ndarray, np.ndarray,
                                                                np.ndarray]:
        """(pose (4, 4), J (6, nu), J̇ u (6,)) of a task frame at (q, u), world axes (linear
        over angular rows), as the tasks see them."""
        if frame not in self._kin.frames:
            raise UnknownNameError(f"frame: expected a task frame, one of "
                                   f"{list(self._kin.frames)}, got {frame!r}")
        q, u = self._state(q, u)
        self._kin(q, u)
        pose, jac, jdu, _ = self._kin.frames[frame]
        return pose.copy(), jac.copy(), jdu.copy()

    def task_errors(self, q: Any) -> dict[str, np.ndarray]:
        """Task-space error (target minus current) of every motion task at q (after one solve
        has fixed the default targets); force tasks are left out."""
        q, _ = self._state(q, np.zeros(self.nu))
        self._kin(q, np.zeros(self.nu))
        return {t.name: t.error(q, self._kin.frames) for t in self.tasks
                if t.space == "acceleration"}
