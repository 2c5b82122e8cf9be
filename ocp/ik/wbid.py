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

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ocp.ik.motion_tasks import (
    ContactForceTask,
    FrameMotionTask,
    MotionTask,
    PostureMotionTask,
    _gain,
    _vec,
)
from solvers.buffers import BoundBuffers
from solvers.errors import DimensionError, InvalidInputError, UnknownNameError
from solvers.hqp import HQP, HQPResult, Level

__all__ = ["ContactForceTask", "FrameMotionTask", "MotionTask", "PostureMotionTask",
           "WBIDResult", "WholeBodyID"]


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
        self._buf = BoundBuffers(self.function)
        self._eval = self._buf.evaluate
        self._q, self._u = self._buf.args
        flat = self._buf.results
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
