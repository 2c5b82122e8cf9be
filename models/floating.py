"""Floating-base robots with point contacts (Hutter 2017, Hutter 2018): a legged robot's dynamics.

A :class:`FloatingBase` wraps a :class:`models.tree.KinematicTree` whose root body (the
URDF root link) is the floating base: 6 unactuated base DoFs plus the tree's n joints.

Coordinates (the ETH "Robot Dynamics" convention of Hutter 2017 and 2018):

- configuration q = (ᴵr_B (3), quaternion (w, x, y, z) of C_IB (4), q_j (n)), nq = n + 7:
  the base frame origin in the world (inertial) frame I, the base orientation (C_IB maps base
  coordinates to world coordinates), the joint positions.
- generalized velocity u = (ᴵv_B (3), ᴮω_IB (3), q̇_j (n)), nu = n + 6: the base origin's
  velocity in world axes, the base angular velocity in base axes, the joint rates. Then
  ṙ_B = ᴵv_B, quaternion rate ½ q ⊗ (0, ᴮω), and u̇ = (ᴵa_B, ᴮω̇, q̈_j) (classical acceleration of
  the base origin in world axes).
- generalized forces h (nu): (world force on the base, N; moment about the base origin in
  base axes, N m; joint torques). Actuation S = [0_{n x 6}, I_n], τ (n).

Dynamics: M(q) u̇ + b(q, u) + g(q) = Sᵀ τ + J_cᵀ F_c, with F_c (3 n_c) the forces the ground
exerts on the robot at the contact points, world axes. Point contact c at ``frame`` with
``offset`` (3,) in that frame: J_c (3, nu) maps u to the point's world velocity; for the base
columns J = [I₃, -C_IB [ᴮr_BC]ₓ] (Hutter 2017).

- Support-consistent (hard-contact) dynamics: J_c u̇ + J̇_c u = 0 gives
  F_c = -Λ (J_c M⁻¹ (Sᵀτ - b - g) + J̇_c u), Λ = (J_c M⁻¹ J_cᵀ)⁻¹, and
  u̇ = M⁻¹ (Sᵀτ - b - g + J_cᵀ F_c) (Hutter 2018 prints F_c without the minus sign: there F_c
  acts on the ground). Solved with explicit LDLᵀ factors of M and of Λ⁻¹, which needs J_c of
  full row rank 3 n_c (point feet of a quadruped away from leg singularities).
- Impacts (perfectly inelastic): u⁺ = N_c u⁻, N_c = I - M⁻¹ J_cᵀ Λ J_c; kinetic energy change
  ΔE = -½ Δuᵀ M Δu (Δu = u⁺ - u⁻).
- Controllability (Hutter 2017): rank(J_c) constraints in total, rank(J_c,b) of them act on the
  base (J_c,b: the 6 base columns), rank(J_c) - rank(J_c,b) internal ones (on the joints);
  6 - rank(J_c,b) base DoFs cannot be controlled through the contacts.

Every method takes numbers (numpy out) or CasADi SX/MX symbols (symbols out); numeric calls go
through compiled Functions bound to buffers, ``batch`` maps over (K, ·) arrays.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np

from models import _aba, spatial
from models import _dynamics as dyn
from models import _floating_dynamics as fdyn
from models import _kinematics as kin
from models._checks import column, numeric_vector, time_major
from models.errors import DimensionError, InvalidInputError, NonFiniteError, UnknownNameError
from models.model import Model
from models.tree import KinematicTree
from solvers.buffers import BatchFunction, FastFunction
from solvers.names import casadi_identifier

__all__ = ["FloatingBase", "load_floating"]

SX = ca.SX


class FloatingBase:
    """A floating-base tree with named point contacts; see the module docstring.

    Attributes:
        tree: the fixed-base :class:`KinematicTree` (its root body is the base).
        n: joints; nq = n + 7; nu = n + 6. joint_names: (n,).
        contacts: name -> (frame, offset (3,) in the frame), the contact points.
        gravity_vector: (3,) m/s^2, world.
    """

    def __init__(self, tree: KinematicTree,
                 contacts: Mapping[str, str | tuple[str, Any]] | None = None, *,
                 name: str | None = None) -> None:
        """``tree``: a KinematicTree with one root body (body 0, the base) at the identity
        base transform. ``contacts``: name -> frame name, or (frame name, offset (3,) m)."""
        if not isinstance(tree, KinematicTree):
            raise InvalidInputError(f"FloatingBase: expected a KinematicTree, got "
                                    f"{type(tree).__name__}")
        roots = [i for i, b in enumerate(tree.bodies) if b.parent == -1]
        if roots != [0] or tree.bodies[0].kind != "F":
            raise InvalidInputError(f"FloatingBase: expected one fixed root body (the base), "
                                    f"got roots {roots}")
        if np.abs(tree.base - np.eye(4)).max() > 0 or \
                np.abs(tree.bodies[0].placement - np.eye(4)).max() > 0:
            raise InvalidInputError("FloatingBase: the tree's base transform and root placement"
                                    " must be the identity (the base pose is in q)")
        self.tree = tree
        self.name = name or f"{tree.name}_floating"
        self._fname = casadi_identifier(self.name, "fb")
        self.n = tree.n
        self.nq, self.nu = tree.n + 7, tree.n + 6
        self.joint_names = tree.joint_names
        self.gravity_vector = tree.gravity_vector.copy()
        self.contacts: dict[str, tuple[str, np.ndarray]] = {}
        for cname, spec in (contacts or {}).items():
            frame, offset = (spec, np.zeros(3)) if isinstance(spec, str) else spec
            tree.frame_index(frame)
            self.contacts[str(cname)] = (frame, numeric_vector(offset, 3, f"contact {cname}"))
        self._cache: dict[str, ca.Function] = {}
        self._fast: dict[str, FastFunction] = {}
        self._batch: dict[tuple[str, int, bool | None], BatchFunction] = {}

    def __repr__(self) -> str:
        return (f"FloatingBase({self.name!r}, n={self.n}, nq={self.nq}, nu={self.nu}, "
                f"contacts={list(self.contacts)})")

    # ------------------------------------------------------------------ configurations
    def neutral(self, position: Any = (0.0, 0.0, 0.0), joints: Any = None) -> np.ndarray:
        """q (nq,) with the base at ``position`` (3,), identity orientation, joints at
        ``joints`` (n,) (default zeros)."""
        qj = np.zeros(self.n) if joints is None else numeric_vector(joints, self.n, "joints")
        return np.concatenate([numeric_vector(position, 3, "position"), [1.0, 0, 0, 0], qj])

    def _contact_set(self, contacts: Sequence[str] | str | None) -> tuple[str, ...]:
        if contacts is None:
            return tuple(self.contacts)
        if isinstance(contacts, str):
            contacts = (contacts,)
        out = tuple(contacts)
        for c in out:
            if c not in self.contacts:
                raise UnknownNameError(f"{self.name}: unknown contact {c!r}; expected one of "
                                       f"{list(self.contacts)}")
        if len(set(out)) != len(out):
            raise InvalidInputError(f"{self.name}: contacts repeated in {out}")
        return out

    # ------------------------------------------------------------------ symbolic core
    def _rel(self, q: SX) -> list[tuple[SX, SX]]:
        quat = q[3:7] / ca.norm_2(q[3:7])
        rot = spatial.quat_to_matrix(quat)
        rel = kin.relative_transforms(self.tree._tree, q[7:])
        rel[0] = (rot, q[0:3])
        return rel

    def _motion(self, rel: list[tuple[SX, SX]], u: SX | None, du: SX | None,
                gravity: bool) -> kin.Motion:
        """Body-coordinate w, v, dw, dv (classical) of every body, root from u and du."""
        return fdyn.motion(self.tree._tree, rel, u, du, gravity)

    def _rnea(self, rel: list[tuple[SX, SX]], u: SX | None, du: SX | None,
              gravity: bool = True) -> SX:
        """Generalized forces h (nu,) = M u̇ + b + g by Newton-Euler (None: zero u / u̇)."""
        return fdyn.rnea(self.tree._tree, self.tree.armature, rel, u, du, gravity)

    def _crba(self, rel: list[tuple[SX, SX]]) -> SX:
        """M (nu, nu) by the composite rigid body algorithm, armature on the joint diagonal."""
        return fdyn.crba(self.tree._tree, self.tree.armature, rel)

    def _point(self, rel: list[tuple[SX, SX]], frame: str, offset: np.ndarray
               ) -> tuple[int, SX, SX, SX]:
        """(body, point in body coordinates, world rotation of the frame, world position)."""
        body, off = self.tree.frames[frame]
        world = kin.world_transforms(self.tree._tree, rel)
        r, p = world[body]
        point = off[:3, 3] + off[:3, :3] @ offset
        return body, kin.const(point), r @ kin.const(off[:3, :3]), p + r @ kin.const(point)

    def _jacobian(self, rel: list[tuple[SX, SX]], body: int, pos: SX) -> SX:
        """(6, nu): [world velocity of the world point ``pos`` fixed to ``body``; world
        angular velocity of the body]."""
        tree = self.tree._tree
        world = kin.world_transforms(tree, rel)
        rot, base = rel[0]
        joints = kin.point_jacobian(tree, world, body, pos)
        d = pos - base
        lin = ca.horzcat(SX.eye(3), -kin.skew(d) @ rot, joints[0:3, :])
        ang = ca.horzcat(SX.zeros(3, 3), rot, joints[3:6, :])
        return ca.vertcat(lin, ang)

    def _contact_terms(self, rel: list[tuple[SX, SX]], u: SX, names: tuple[str, ...]
                       ) -> tuple[SX, SX]:
        """Stacked contact Jacobian J_c (3 nc, nu) and J̇_c u (3 nc,)."""
        mo = self._motion(rel, u, None, gravity=False)
        world = kin.world_transforms(self.tree._tree, rel)
        jacs, accs = [], []
        for c in names:
            frame, offset = self.contacts[c]
            body, point, _, pos = self._point(rel, frame, offset)
            jacs.append(self._jacobian(rel, body, pos)[0:3, :])
            w, dw = mo.w[body], mo.dw[body]
            acc = mo.dv[body] + kin.cross(dw, point) + kin.cross(w, kin.cross(w, point))
            accs.append(world[body][0] @ acc)
        if not names:
            return SX(0, self.nu), SX(0, 1)
        return ca.vertcat(*jacs), ca.vertcat(*accs)

    def _aba(self, rel: list[tuple[SX, SX]], u: SX, tau: SX) -> SX:
        """u̇ without contacts by the floating-base articulated-body algorithm (O(n))."""
        rot = rel[0][0]
        w0, v0 = u[3:6], rot.T @ u[0:3]
        acc0, qdd = _aba.aba_floating(self.tree._tree, rel, w0, v0, u[6:],
                                      tau - self._joint_friction(u), armature=self.tree.armature)
        lin = rot @ (acc0[3:6] + kin.cross(w0, v0))   # classical, world axes
        return ca.vertcat(lin, acc0[0:3], qdd)

    def _qdot(self, q: SX, u: SX, stabilization: float = 0.0) -> SX:
        quat = q[3:7]
        dquat = spatial.quat_derivative(quat, u[3:6], "body")
        if stabilization:
            dquat = dquat - stabilization * (ca.dot(quat, quat) - 1) * quat
        return ca.vertcat(u[0:3], dquat, u[6:])

    def _joint_friction(self, u: SX) -> SX:
        """The joints' friction torques (n,) at the joint rates u[6:] (zero without friction)."""
        return self.tree._friction_expr(u[6:]) if self.n else SX(0, 1)

    def _constrained(self, rel: list[tuple[SX, SX]], u: SX, tau: SX,
                     names: tuple[str, ...], damping: float = 0.0) -> tuple[SX, SX]:
        m = self._crba(rel)
        rhs = ca.vertcat(SX.zeros(6, 1), tau - self._joint_friction(u)) - self._rnea(rel, u,
                                                                                      None)
        fac = self._mass_factor(m)
        if not names:
            return self._mass_solve(fac, rhs), SX(0, 1)
        jc, jdu = self._contact_terms(rel, u, names)
        minv_jt = self._mass_solve(fac, jc.T)
        minv_rhs = self._mass_solve(fac, rhs)
        lam_inv = jc @ minv_jt
        target = jc @ minv_rhs + jdu
        if damping:
            target = target + damping * (jc @ u)
        force = -dyn.ldl_solve_factored(dyn.ldl_factor(lam_inv), target)
        return minv_rhs + minv_jt @ force, force

    def _mass_factor(self, m: SX) -> tuple[list[int], Any]:
        """LDLᵀ factors of M with the joints ordered first and the 6 base coordinates last:
        M is then an arrowhead (the branches couple only through the base), so the factors
        have no fill-in between branches (Solo12, constrained dynamics with four contacts:
        10,688 VM instructions against 16,318 in the natural order). Returns (order,
        factors)."""
        order = list(range(6, self.nu)) + list(range(6))
        return order, dyn.ldl_factor(m[order, order])

    def _mass_solve(self, factored: tuple[list[int], Any], rhs: SX) -> SX:
        """M⁻¹ rhs (nu, k) with the factors of ``_mass_factor``."""
        order, fac = factored
        inverse = [0] * len(order)
        for k, o in enumerate(order):
            inverse[o] = k
        return dyn.ldl_solve_factored(fac, rhs[order, :])[inverse, :]

    def _impact(self, rel: list[tuple[SX, SX]], u: SX, names: tuple[str, ...]
                ) -> tuple[SX, SX, SX]:
        m = self._crba(rel)
        jc, _ = self._contact_terms(rel, u, names)
        fac = self._mass_factor(m)
        minv_jt = self._mass_solve(fac, jc.T)
        impulse = -dyn.ldl_solve_factored(dyn.ldl_factor(jc @ minv_jt), jc @ u)
        u_plus = u + minv_jt @ impulse
        du = u_plus - u
        return u_plus, -0.5 * ca.dot(du, m @ du), impulse

    # ------------------------------------------------------------------ Functions
    def function(self, key: str) -> ca.Function:
        """The compiled Function ``key`` (cached): "rnea" (q, u, du), "mass_matrix" (q),
        "bias" (q, u), "gravity" (q), "forward_dynamics" (q, u, tau) (the floating-base
        ABA or the LDLᵀ of M, whichever has fewer VM instructions), "forward_dynamics_aba",
        "forward_dynamics_ldl" (q, u, tau) (always that method), "qdot" (q, u),
        "kinetic_energy" (q, u), "potential_energy" (q), "com" (q),
        "frame_pose:<frame>", "frame_jacobian:<frame>" (q), "contact_jacobian:<c1,c2,..>"
        (q), "contact_drift:<...>" (q, u) = J̇_c u, "constrained:<...>" (q, u, tau) ->
        (du, F_c), "impact:<...>" (q, u) -> (u_plus, delta_E, impulse)."""
        fn = self._cache.get(key)
        if fn is None:
            fn = self._build(key)
            self._cache[key] = fn
        return fn

    def _build(self, key: str) -> ca.Function:
        n, nq, nu = self.n, self.nq, self.nu
        q, u, du, tau = SX.sym("q", nq), SX.sym("u", nu), SX.sym("du", nu), SX.sym("tau", n)
        rel = self._rel(q)
        head, _, arg = key.partition(":")
        names: tuple[str, ...] = tuple(a for a in arg.split(",") if a) if arg else ()
        if head in ("contact_jacobian", "contact_drift", "constrained", "impact"):
            names = self._contact_set(names)
        if head == "impact" and not names:
            raise InvalidInputError(f"{self.name}: 'impact:<c1,c2,..>' needs the contacts that "
                                    f"touch down, from {list(self.contacts)}; got {key!r}")
        ins: list[tuple[str, SX]]
        if head == "rnea":
            ins, outs, onames = [("q", q), ("u", u), ("du", du)], [self._rnea(rel, u, du)], ["h"]
        elif head == "mass_matrix":
            ins, outs, onames = [("q", q)], [self._crba(rel)], ["M"]
        elif head == "bias":
            ins, outs, onames = [("q", q), ("u", u)], [self._rnea(rel, u, None, False)], ["b"]
        elif head == "gravity":
            ins, outs, onames = [("q", q)], [self._rnea(rel, None, None)], ["g"]
        elif head == "forward_dynamics":
            # the floating-base ABA, unless the arrowhead LDLᵀ of M gives the smaller graph
            aba = self.function("forward_dynamics_aba")
            ldl = self.function("forward_dynamics_ldl")
            best = aba if aba.n_instructions() <= ldl.n_instructions() else ldl
            ins, outs, onames = [("q", q), ("u", u), ("tau", tau)], [best(q, u, tau)], ["du"]
        elif head == "forward_dynamics_aba":
            ins, outs, onames = [("q", q), ("u", u), ("tau", tau)], [self._aba(rel, u, tau)], \
                ["du"]
        elif head == "forward_dynamics_ldl":
            acc, _ = self._constrained(rel, u, tau, ())
            ins, outs, onames = [("q", q), ("u", u), ("tau", tau)], [acc], ["du"]
        elif head == "qdot":
            ins, outs, onames = [("q", q), ("u", u)], [self._qdot(q, u)], ["qdot"]
        elif head == "kinetic_energy":
            ins, outs, onames = [("q", q), ("u", u)], [0.5 * ca.dot(u, self._crba(rel) @ u)], \
                ["T"]
        elif head in ("potential_energy", "com"):
            tree = self.tree._tree
            world = kin.world_transforms(tree, rel)
            out = dyn.potential_energy(tree, world) if head == "potential_energy" \
                else dyn.center_of_mass(tree, world)
            ins, outs, onames = [("q", q)], [out], ["U" if head == "potential_energy" else "c"]
        elif head in ("frame_pose", "frame_jacobian"):
            self.tree.frame_index(arg)
            body, _, r, p = self._point(rel, arg, np.zeros(3))
            out = kin.homogeneous(r, p) if head == "frame_pose" else \
                self._jacobian(rel, body, p)
            ins, outs, onames = [("q", q)], [out], ["T" if head == "frame_pose" else "J"]
        elif head == "contact_jacobian":
            ins, outs, onames = [("q", q)], [self._contact_terms(rel, u, names)[0]], ["J_c"]
        elif head == "contact_drift":
            ins, outs, onames = [("q", q), ("u", u)], [self._contact_terms(rel, u, names)[1]], \
                ["Jdot_u"]
        elif head == "constrained":
            acc, force = self._constrained(rel, u, tau, names)
            ins, outs, onames = [("q", q), ("u", u), ("tau", tau)], [acc, force], ["du", "F_c"]
        elif head == "impact":
            ins, outs, onames = [("q", q), ("u", u)], list(self._impact(rel, u, names)), \
                ["u_plus", "delta_E", "impulse"]
        else:
            raise UnknownNameError(f"{self.name}: unknown function {key!r}")
        outs = [ca.densify(o) for o in ca.cse(outs)]
        label = casadi_identifier(key)
        return ca.Function(f"{self._fname}_{label}", [s for _, s in ins], outs,
                           [nm for nm, _ in ins], onames)

    def fast(self, key: str) -> FastFunction:
        """Unchecked buffered caller of ``function(key)`` (outputs are reused views)."""
        ff = self._fast.get(key)
        if ff is None:
            ff = FastFunction(self.function(key))
            self._fast[key] = ff
        return ff

    def batch(self, key: str, *arrays: Any, vectorize: bool | None = None) -> Any:
        """``function(key)`` at K points: each argument (K, size), results (K, ...); through
        ``solvers.buffers.BatchFunction`` (the vectorised evaluator from K = 256 points,
        else CasADi's VM; ``vectorize`` True / False forces one)."""
        fn = self.function(key)
        if len(arrays) != fn.n_in():
            raise DimensionError(f"batch {key}: expected {fn.n_in()} arrays, got {len(arrays)}")
        checked = [time_major(a, fn.nnz_in(i), f"batch {key}: {fn.name_in(i)}")
                   for i, a in enumerate(arrays)]
        k = checked[0].shape[0]
        if any(a.shape[0] != k for a in checked):
            raise DimensionError(f"batch {key}: expected the same number of rows")
        bf = self._batch.get((key, k, vectorize))
        if bf is None:
            bf = BatchFunction(fn, k, vectorize=vectorize)
            self._batch[(key, k, vectorize)] = bf
        return bf(*checked)

    def _call(self, key: str, *args: Any) -> Any:
        fn = self.function(key)
        if any(isinstance(a, (ca.SX, ca.MX)) for a in args):
            cols = [column(a, fn.nnz_in(i), f"{self.name}: {fn.name_in(i)}")
                    for i, a in enumerate(args)]
            out = fn(*cols)
            return out
        ff = self.fast(key)
        for i, a in enumerate(args):
            ff.inputs[i][:] = numeric_vector(a, fn.nnz_in(i), f"{self.name}: {fn.name_in(i)}")
        ff._eval()
        outs = [o.copy() for o in ff.outputs]
        if not all(math.isfinite(float(np.sum(o))) for o in outs):
            raise NonFiniteError(f"{self.name}: {key} is not finite at these inputs (a singular"
                                 " mass matrix or contact Jacobian?)")
        return outs[0] if len(outs) == 1 else tuple(outs)

    # ------------------------------------------------------------------ public API
    def frame_pose(self, q: Any, frame: str) -> Any:
        """World pose (4, 4) of a frame of the tree."""
        return self._call(f"frame_pose:{frame}", q)

    def frame_jacobian(self, q: Any, frame: str) -> Any:
        """(6, nu): [world velocity of the frame origin; world angular velocity] = J u."""
        return self._call(f"frame_jacobian:{frame}", q)

    def contact_positions(self, q: Any, contacts: Sequence[str] | None = None) -> Any:
        """World positions (nc, 3) of the contact points (numbers only)."""
        names = self._contact_set(contacts)
        out = []
        for c in names:
            frame, offset = self.contacts[c]
            t = self.frame_pose(q, frame)
            out.append(t[:3, :3] @ offset + t[:3, 3])
        return np.array(out).reshape(len(names), 3)

    def contact_jacobian(self, q: Any, contacts: Sequence[str] | None = None) -> Any:
        """Stacked point-contact Jacobian J_c (3 nc, nu), world axes (default: all
        contacts, in ``self.contacts`` order)."""
        return self._call(f"contact_jacobian:{','.join(self._contact_set(contacts))}", q)

    def contact_drift(self, q: Any, u: Any, contacts: Sequence[str] | None = None) -> Any:
        """J̇_c u (3 nc,): the contact points' acceleration at u̇ = 0, world axes."""
        return self._call(f"contact_drift:{','.join(self._contact_set(contacts))}", q, u)

    def rnea(self, q: Any, u: Any, du: Any) -> Any:
        """Generalized forces h = M u̇ + b + g (nu,) by Newton-Euler (base row: world force,
        base-frame moment; then joint torques; armature included, friction not)."""
        return self._call("rnea", q, u, du)

    def mass_matrix(self, q: Any) -> Any:
        """M(q) (nu, nu) by the composite rigid body algorithm."""
        return self._call("mass_matrix", q)

    def bias(self, q: Any, u: Any) -> Any:
        """b(q, u) (nu,): Coriolis and centrifugal forces."""
        return self._call("bias", q, u)

    def gravity(self, q: Any) -> Any:
        """g(q) (nu,)."""
        return self._call("gravity", q)

    def forward_dynamics(self, q: Any, u: Any, tau: Any) -> Any:
        """u̇ (nu,) without contacts (the robot flies): M u̇ = Sᵀ (τ - τ_f) - b - g (τ_f the
        joint friction, M with the armature), by the floating-base articulated-body
        algorithm or the LDLᵀ of M (joints first, base last), whichever expression graph is
        smaller (``function("forward_dynamics_aba")`` / ``("forward_dynamics_ldl")``: always
        that method; the same numbers to rounding)."""
        return self._call("forward_dynamics", q, u, tau)

    def constrained_dynamics(self, q: Any, u: Any, tau: Any,
                             contacts: Sequence[str] | None = None) -> Any:
        """Support-consistent dynamics with hard point contacts: (u̇ (nu,), F_c (3 nc,)),
        F_c the ground forces on the robot (world axes), J_c u̇ + J̇_c u = 0."""
        return self._call(f"constrained:{','.join(self._contact_set(contacts))}", q, u, tau)

    def impact(self, q: Any, u: Any, contacts: Sequence[str] | None = None) -> Any:
        """Inelastic impact of the contact points: (u⁺ = N_c u⁻ (nu,), ΔE (J, <= 0),
        contact impulse (3 nc,), N s)."""
        out = self._call(f"impact:{','.join(self._contact_set(contacts))}", q, u)
        if isinstance(out[1], np.ndarray):
            return out[0], float(out[1].reshape(-1)[0]), out[2]
        return out

    def kinetic_energy(self, q: Any, u: Any) -> Any:
        """½ uᵀ M u (J)."""
        out = self._call("kinetic_energy", q, u)
        return float(np.asarray(out).reshape(-1)[0]) if isinstance(out, np.ndarray) else out

    def potential_energy(self, q: Any) -> Any:
        """Gravitational potential energy (J), zero with all mass at the world origin."""
        out = self._call("potential_energy", q)
        return float(np.asarray(out).reshape(-1)[0]) if isinstance(out, np.ndarray) else out

    def com(self, q: Any) -> Any:
        """Centre of mass (3,), world, m."""
        return self._call("com", q)

    def qdot(self, q: Any, u: Any) -> Any:
        """q̇ (nq,) from u: (ᴵv_B, ½ quat ⊗ (0, ᴮω), q̇_j)."""
        return self._call("qdot", q, u)

    def controllability(self, q: Any, contacts: Sequence[str] | None = None,
                        tol: float = 1e-9) -> dict[str, int]:
        """Hutter 2017's counts at q for the contact set: ``total`` = rank(J_c), ``base`` =
        rank(J_c,b), ``internal`` = total - base, ``uncontrollable`` = 6 - base."""
        names = self._contact_set(contacts)
        if not names:
            return {"total": 0, "base": 0, "internal": 0, "uncontrollable": 6}
        jac = np.asarray(self.contact_jacobian(q, names))

        def rank(a: np.ndarray) -> int:
            s = np.linalg.svd(a, compute_uv=False)
            return int(np.sum(s > tol * max(1.0, s.max())))

        total, base = rank(jac), rank(jac[:, :6])
        return {"total": total, "base": base, "internal": total - base,
                "uncontrollable": 6 - base}

    def model(self, contacts: Sequence[str] | None = (), *, quat_stabilization: float = 1.0,
              contact_damping: float = 0.0) -> Model:
        """``Model`` ẋ = f(x, τ) with x = (q, u) (nq + nu), controls τ (n): the
        support-consistent dynamics for the fixed contact set ``contacts`` (default none:
        flight). ``quat_stabilization`` k adds -k (|quat|² - 1) quat to the quaternion rate
        (zero on the unit sphere, pulls drift back); ``contact_damping`` α replaces the
        constraint J_c u̇ + J̇_c u = 0 by = -α J_c u (damps contact velocity drift)."""
        names = self._contact_set(contacts)
        x = SX.sym("x", self.nq + self.nu)
        tau = SX.sym("tau", self.n)
        q, u = x[:self.nq], x[self.nq:]
        rel = self._rel(q)
        acc, _ = self._constrained(rel, u, tau, names, damping=contact_damping)
        xdot = ca.vertcat(self._qdot(q, u, quat_stabilization), acc)
        jn = list(self.joint_names)
        lim = self.tree
        return Model.from_expressions(
            f"{self._fname}_{'_'.join(names) if names else 'flight'}", x, tau, xdot,
            state_names=["x_B", "y_B", "z_B", "qw_B", "qx_B", "qy_B", "qz_B"]
            + [f"q_{j}" for j in jn] + ["vx_B", "vy_B", "vz_B", "wx_B", "wy_B", "wz_B"]
            + [f"qd_{j}" for j in jn],
            control_names=[f"tau_{j}" for j in jn],
            state_units=["m"] * 3 + ["-"] * 4 + ["rad"] * self.n + ["m/s"] * 3
            + ["rad/s"] * 3 + ["rad/s"] * self.n,
            control_units=["N m"] * self.n,
            x_lb=np.concatenate([np.full(7, -np.inf), lim.q_min, np.full(6, -np.inf),
                                 -lim.qd_max]),
            x_ub=np.concatenate([np.full(7, np.inf), lim.q_max, np.full(6, np.inf),
                                 lim.qd_max]),
            u_lb=-lim.tau_max, u_ub=lim.tau_max,
            meta={"floating": self, "contacts": names})


def load_floating(path_or_xml: Any, contacts: Mapping[str, str | tuple[str, Any]] | None = None,
                  **kwargs: Any) -> FloatingBase:
    """A :class:`FloatingBase` from a URDF: the root link is the base; a ``floating`` joint
    from a massless "world" root link is accepted and dropped (its child is the base).
    ``kwargs`` go to :func:`models.urdf.tree_from_urdf` (mimic, joint_dynamics,
    invalid_inertia, gravity, name)."""
    from models.urdf import parse_urdf, tree_from_urdf

    snap = bool(kwargs.pop("snap_angles", False))
    robot = parse_urdf(path_or_xml, snap_angles=snap, floating_root=True)
    return FloatingBase(tree_from_urdf(robot, **kwargs), contacts)
