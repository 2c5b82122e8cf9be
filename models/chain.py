"""``SerialChain``: kinematics and dynamics of a chain (or tree) of rigid bodies on CasADi.

A chain is stored as a list of :class:`Body` objects, each with a parent index, a fixed joint
placement in the parent's body frame, a joint (revolute, prismatic or fixed) with its axis,
and its inertial parameters. A Denavit-Hartenberg table is one way to build it
(:meth:`SerialChain.from_dh`, both conventions); a URDF loader or a floating-base model
builds the body list directly.

Frames: the *body frame* of body i is its joint frame after the joint's motion; the *link
frame* of body i is a fixed transform ``Body.frame`` away from it (for a DH chain: the DH
frame i, which for the standard convention sits at the distal end of the link). ``link_poses``
and ``jacobian(q, link=i)`` report link frames. World frame: z up, gravity (0, 0, -9.81) by
default; the base transform places the chain in the world.

Dynamics: M(q) q̈ + b(q, q̇) + g(q) + τ_f(q̇) = τ + J_toolᵀ f_tool, with M including the
motor armature on its diagonal, τ_f the joint friction (:mod:`models.friction`), and f_tool
the external wrench [force; moment about the tool point] applied *to* the robot at the tool,
in world coordinates. ``rnea`` returns M q̈ + b + g - J_toolᵀ f_tool (no friction),
``inverse_dynamics`` adds the friction, ``forward_dynamics`` solves for q̈.

Every method takes numbers (numpy out; vectors (n,), matrices (r, c)) or CasADi SX/MX
symbols (symbols out). Numeric calls go through compiled CasADi Functions bound to buffers;
``chain.functions`` exposes the Functions, ``chain.fast(name)`` an unchecked buffered caller,
``chain.batch(name, *arrays)`` a ``Function.map`` over (K, n) arrays.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import casadi as ca
import numpy as np

from models import _kinematics as kin
from models._bodies import DH, Body, as_array, as_limits, as_transform, dh_bodies, with_parent
from models._checks import column, is_symbolic, numeric_vector, time_major
from models._functions import ROTATIONS, Builder, ChainFunctions, safe_name
from models.errors import DimensionError, InvalidInputError, NonFiniteError, UnknownNameError
from models.friction import JointFriction
from models.model import Model
from solvers.buffers import BatchFunction, FastFunction
from solvers.jit import compile_function as jit_compile

__all__ = ["DH", "Body", "SerialChain", "FastFunction", "ROTATIONS", "JointFriction"]

SX = ca.SX


# ---------------------------------------------------------------------------- the chain
class SerialChain:
    """Kinematics and dynamics of a chain (or tree) of rigid bodies; see the module doc.

    Attributes:
        name: the chain's name. bodies: the :class:`Body` list (parents resolved).
        n: number of joint coordinates (revolute and prismatic joints). nb: number of bodies.
        joint_names: (n,) names. q_min, q_max, qd_max, tau_max, armature: (n,) arrays,
            ±inf where unlimited. friction: (n,) list of JointFriction or None.
        gravity_vector: (3,) gravity, m/s^2, world frame. base: (4, 4) world to base.
        tool: (4, 4) tool in the link frame of ``tool_body``. tool_body: 0-based body index.
        functions: :class:`ChainFunctions`, the compiled CasADi Functions.
    """

    def __init__(self, bodies: Sequence[Body], *, base: Any = None, tool: Any = None,
                 tool_body: int | None = None, gravity: Any = (0.0, 0.0, -9.81),
                 name: str = "chain", joint_names: Sequence[str] | None = None,
                 jit: bool = False) -> None:
        """Build from a list of bodies in topological order (every parent before its
        children). ``base``: (4, 4) pose of the base frame in the world (roots are placed
        in the base frame). ``tool``: (4, 4) tool frame in the link frame of ``tool_body``
        (0-based index, default the last body). ``jit``: compile the numeric paths to
        machine code with the system C compiler (about 0.2 s per Function on first use,
        then several times faster calls); symbolic use is unaffected."""
        if isinstance(bodies, (str, bytes)) or not hasattr(bodies, "__iter__"):
            raise InvalidInputError(f"SerialChain: expected a list of Body, got "
                                    f"{type(bodies).__name__}")
        bodies = list(bodies)
        if not bodies:
            raise InvalidInputError("SerialChain: expected at least one body, got none")
        for i, b in enumerate(bodies):
            if not isinstance(b, Body):
                raise InvalidInputError(f"SerialChain: body {i} expected a Body, got "
                                        f"{type(b).__name__}")
        resolved = []
        for i, b in enumerate(bodies):
            parent = i - 1 if b.parent is None else int(b.parent)
            if not -1 <= parent < i:
                raise InvalidInputError(f"SerialChain: body {i} ({b.name!r}) has parent "
                                        f"{parent}; expected -1 <= parent < {i} (topological "
                                        "order)")
            if parent != b.parent:
                b = with_parent(b, parent)
            resolved.append(b)
        self.bodies: tuple[Body, ...] = tuple(resolved)
        self.name = str(name)
        self._fname = safe_name(self.name)
        self.base = as_transform(base, "base")
        self.tool = as_transform(tool, "tool")
        nb = len(resolved)
        self.tool_body = nb - 1 if tool_body is None else int(tool_body)
        if not 0 <= self.tool_body < nb:
            raise InvalidInputError(f"tool_body: expected 0 <= tool_body < {nb}, got "
                                    f"{tool_body}")
        self.gravity_vector = numeric_vector(gravity, 3, "gravity")
        moving = [b for b in resolved if b.kind != "F"]
        self.n = len(moving)
        if joint_names is None:
            given = [b.name for b in moving]
            ok = all(given) and len(set(given)) == len(given)
            joint_names = given if ok else [f"joint{k + 1}" for k in range(self.n)]
        self.joint_names: tuple[str, ...] = tuple(str(s) for s in joint_names)
        if len(self.joint_names) != self.n:
            raise DimensionError(f"joint_names: expected {self.n} names, got "
                                 f"{len(self.joint_names)}")
        if len(set(self.joint_names)) != self.n:
            raise InvalidInputError(f"joint_names: expected unique names, got "
                                    f"{self.joint_names}")
        self.q_min = np.array([b.q_min for b in moving])
        self.q_max = np.array([b.q_max for b in moving])
        self.qd_max = np.array([b.qd_max for b in moving])
        self.tau_max = np.array([b.tau_max for b in moving])
        self.armature = np.array([b.armature for b in moving])
        self.friction: list[JointFriction | None] = [b.friction for b in moving]
        qidx, k = [], 0
        for b in resolved:
            qidx.append(k if b.kind != "F" else -1)
            k += b.kind != "F"
        placements = [self.base @ b.placement if b.parent == -1 else b.placement
                      for b in resolved]
        self._tree = kin.Tree(
            parents=tuple(int(b.parent) for b in resolved),  # type: ignore[arg-type]
            rot0=tuple(kin.snap(t[:3, :3]) for t in placements),
            pos0=tuple(kin.snap(t[:3, 3]) for t in placements),
            kinds=tuple(b.kind for b in resolved),
            axes=tuple(kin.snap(b.axis) for b in resolved),
            qidx=tuple(qidx),
            masses=tuple(b.mass for b in resolved),
            coms=tuple(b.com for b in resolved),
            inertias=tuple(b.inertia for b in resolved),
            gravity=self.gravity_vector.copy(),
        )
        self._frames = [kin.snap(b.frame) for b in resolved]
        self._tool_offset = kin.snap(self._frames[self.tool_body] @ self.tool)
        self.functions = ChainFunctions(self)
        self.jit = bool(jit)
        self._numeric: dict[str, ca.Function] = {}
        self._fast: dict[str, FastFunction] = {}
        self._records: dict[str, tuple[FastFunction, tuple[int, ...], tuple[str, ...]]] = {}
        self._batch: dict[tuple[str, int, str, bool | None], BatchFunction] = {}

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_dh(cls, rows: Sequence[DH | Sequence[Any]], convention: str = "standard", *,
                masses: Any = None, coms: Any = None, inertias: Any = None,
                base: Any = None, tool: Any = None, q_min: Any = None, q_max: Any = None,
                qd_max: Any = None, tau_max: Any = None, armature: Any = None,
                friction: Sequence[JointFriction | None] | None = None,
                gravity: Any = (0.0, 0.0, -9.81), name: str = "chain",
                joint_names: Sequence[str] | None = None, jit: bool = False) -> SerialChain:
        """A chain from a DH table (see :class:`DH`; rows may be DH or (a, alpha, d[,
        theta[, joint]]) tuples).

        ``masses`` (n,) kg; ``coms`` (n, 3) m and ``inertias`` (n, 3, 3) kg m^2 about the
        centre of mass, both in DH link frame i; limits (n,) each; ``armature`` (n,);
        ``friction`` list of n JointFriction or None. Missing inertial data mean massless
        links (kinematics only). The link frames of ``link_poses`` are the DH frames.
        """
        if convention not in ("standard", "modified"):
            raise UnknownNameError(f"convention: expected 'standard' or 'modified', got "
                                   f"{convention!r}")
        table = [r if isinstance(r, DH) else DH(*r) for r in rows]
        n = len(table)
        if n == 0:
            raise InvalidInputError("from_dh: expected at least one DH row, got none")
        m = np.zeros(n) if masses is None else numeric_vector(masses, n, "masses")
        c = np.zeros((n, 3)) if coms is None else as_array(coms, (n, 3), "coms")
        inertia = (np.zeros((n, 3, 3)) if inertias is None
                   else as_array(inertias, (n, 3, 3), "inertias"))
        lims = {nm: as_limits(v, n, nm, default)
                for nm, v, default in (("q_min", q_min, -np.inf), ("q_max", q_max, np.inf),
                                       ("qd_max", qd_max, np.inf),
                                       ("tau_max", tau_max, np.inf),
                                       ("armature", armature, 0.0))}
        fr = [None] * n if friction is None else list(friction)
        if len(fr) != n:
            raise DimensionError(f"friction: expected {n} entries, got {len(fr)}")
        names = list(joint_names) if joint_names is not None else [""] * n
        if len(names) != n:
            raise DimensionError(f"joint_names: expected {n} names, got {len(names)}")
        bodies = dh_bodies(table, convention, m, c, inertia, lims, fr, names)
        chain = cls(bodies, base=base, tool=tool, gravity=gravity, name=name,
                    joint_names=joint_names, jit=jit)
        chain.dh = tuple(table)
        chain.convention = convention
        return chain

    dh: tuple[DH, ...] = ()
    """The DH table the chain was built from (empty when built from bodies)."""
    convention: str = ""
    """The DH convention the chain was built with ("standard", "modified" or "")."""

    @property
    def nb(self) -> int:
        """Number of bodies (= n for a DH chain)."""
        return len(self.bodies)

    def __repr__(self) -> str:
        kinds = "".join(b.kind for b in self.bodies)
        return f"SerialChain({self.name!r}, n={self.n}, joints={kinds})"

    _CACHES = ("functions", "_numeric", "_fast", "_records", "_batch")

    def __getstate__(self) -> dict[str, Any]:
        """Pickle support: the compiled Functions and buffers are rebuilt on demand."""
        return {k: v for k, v in self.__dict__.items() if k not in self._CACHES}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.functions = ChainFunctions(self)
        self._numeric, self._fast, self._records, self._batch = {}, {}, {}, {}

    # ------------------------------------------------------------------ fast paths
    def use_jit(self, enabled: bool = True) -> SerialChain:
        """Switch the numeric paths to JIT-compiled Functions (or back); returns ``self``.

        E.g. ``chain = puma560().use_jit()``. Buffers handed out by ``fast`` before the
        switch keep working with the previous Functions."""
        self.jit = bool(enabled)
        self._numeric, self._fast, self._records, self._batch = {}, {}, {}, {}
        return self

    def numeric_function(self, name: str) -> ca.Function:
        """The Function used for numeric calls of ``name``: ``functions[name]``, or its
        JIT-compiled copy (C compiler, -O2) when the chain was built with ``jit=True``."""
        fn = self._numeric.get(name)
        if fn is None:
            fn = self.functions[name]
            if self.jit:
                fn = jit_compile(fn)
            self._numeric[name] = fn
        return fn

    def fast(self, name: str) -> FastFunction:
        """Unchecked buffered caller of ``functions[name]`` (cached): numbers in, views of
        internal buffers out (overwritten by the next call; copy to keep). The fastest
        single-call path, for inner loops: ``rnea = chain.fast("rnea"); rnea(q, qd, qdd)``."""
        ff = self._fast.get(name)
        if ff is None:
            ff = FastFunction(self.numeric_function(name))
            self._fast[name] = ff
        return ff

    def batch(self, name: str, *arrays: Any, parallelization: str = "serial",
              vectorize: bool | None = None) -> Any:
        """Evaluate ``functions[name]`` at K points: each argument a (K, n_i) array (time-
        major), result (K, k) for vectors, (K, r, c) for matrices, (K,) for scalars (a
        tuple for several outputs). E.g. ``chain.batch("rnea", Q, QD, QDD)`` -> (K, n).

        Through ``solvers.buffers.BatchFunction``: without JIT and from K = 256 points the
        vectorised evaluator (``solvers.vectorized``, numpy over the points, 3-8x faster
        than CasADi's VM), else ``Function.map`` bound to buffers (``parallelization``:
        "serial", "unroll" or "thread"; on 2 shared cores "thread" measured no faster than
        "serial"). ``vectorize`` True / False forces the evaluator / the map.
        """
        fn = self.functions[name]
        if len(arrays) != fn.n_in():
            raise DimensionError(f"batch {name}: expected {fn.n_in()} arrays "
                                 f"({', '.join(fn.name_in())}), got {len(arrays)}")
        if parallelization not in ("serial", "unroll", "thread"):
            raise UnknownNameError(f"parallelization: expected 'serial', 'unroll' or "
                                   f"'thread', got {parallelization!r}")
        checked = [time_major(a, fn.nnz_in(i), f"batch {name}: {fn.name_in(i)}")
                   for i, a in enumerate(arrays)]
        k = checked[0].shape[0] if checked else 1
        for i, a in enumerate(checked):
            if a.shape[0] != k:
                raise DimensionError(f"batch {name}: {fn.name_in(i)} expected {k} rows, got "
                                     f"{a.shape[0]}")
        if k == 0:
            return self._empty_batch(fn)
        key = (name, k, parallelization, vectorize)
        bf = self._batch.get(key)
        if bf is None:
            if len(self._batch) > 16:
                self._batch.clear()
            bf = BatchFunction(self.numeric_function(name), k, parallelization,
                               vectorize=vectorize)
            self._batch[key] = bf
        return bf(*checked)

    @staticmethod
    def _empty_batch(fn: ca.Function) -> Any:
        outs = []
        for i in range(fn.n_out()):
            r, c = fn.size1_out(i), fn.size2_out(i)
            shape = (0,) if r * c == 1 else (0, r * c) if 1 in (r, c) else (0, r, c)
            outs.append(np.zeros(shape))
        return outs[0] if len(outs) == 1 else tuple(outs)

    def _record(self, key: str) -> tuple[FastFunction, tuple[int, ...], tuple[str, ...]]:
        rec = self._records.get(key)
        if rec is None:
            ff = self.fast(key)
            fn = ff.function
            rec = (ff, tuple(fn.nnz_in(i) for i in range(fn.n_in())),
                   tuple(f"{self.name}: {nm}" for nm in fn.name_in()))
            self._records[key] = rec
        return rec

    def _call(self, key: str, *args: Any) -> Any:
        """Evaluate functions[key]: symbols in, symbols out; numbers in, numpy copies out.

        Numeric inputs are shape-checked; a non-finite result is traced back to the inputs
        (NonFiniteError when an input is not finite, else the result is returned as is).
        """
        for a in args:
            if isinstance(a, (ca.SX, ca.MX)):
                fn = self.functions[key]
                cols = [column(v, fn.nnz_in(i), f"{self.name}: {fn.name_in(i)}")
                        for i, v in enumerate(args)]
                return fn(*cols)
        ff, sizes, labels = self._records.get(key) or self._record(key)
        inputs = ff.inputs
        for i, a in enumerate(args):
            if type(a) is np.ndarray and a.shape == (sizes[i],) and a.dtype.kind == "f":
                inputs[i][:] = a
            else:
                inputs[i][:] = numeric_vector(a, sizes[i], labels[i])
        ff._eval()
        if ff._single:
            out = ff.outputs[0]
            if not math.isfinite(ff._flats[0].sum()):
                self._check_inputs(inputs, labels)
            return out.copy()
        for flat in ff._flats:
            if not math.isfinite(flat.sum()):
                self._check_inputs(inputs, labels)
        return [o.copy() for o in ff.outputs]

    def _check_inputs(self, inputs: list[np.ndarray], labels: tuple[str, ...]) -> None:
        """A non-finite result: blame a non-finite input, else the point (never return NaN)."""
        for arr, label in zip(inputs, labels):
            if not np.isfinite(arr).all():
                raise NonFiniteError(f"{label}: expected finite values, got {arr}")
        raise NonFiniteError(f"{self.name}: the result is not finite at these finite inputs "
                             f"({', '.join(labels)}): a singular point of the chain (e.g. a "
                             "singular mass matrix)")

    def _require_inertia(self) -> None:
        """Refuse forward dynamics when a joint moves no mass, no inertia and no armature
        (its row of M is zero: q̈ is undefined)."""
        inert = [b.mass + float(np.trace(np.asarray(b.inertia))) for b in self.bodies]
        for i in reversed(range(len(self.bodies))):
            parent = self.bodies[i].parent
            if parent is not None and parent >= 0:
                inert[parent] += inert[i]
        k = 0
        for i, b in enumerate(self.bodies):
            if b.kind == "F":
                continue
            if inert[i] <= 0 and self.armature[k] <= 0:
                raise InvalidInputError(
                    f"{self.name}: joint {self.joint_names[k]!r} moves no mass, inertia or "
                    "armature, so the mass matrix is singular and forward dynamics is "
                    "undefined; give the links mass (or the joint armature)")
            k += 1

    # ------------------------------------------------------------------ kinematics
    def fk(self, q: Any) -> Any:
        """Pose (4, 4) of the tool in the world: base, joints and tool transforms."""
        return self._call("fk", q)

    def link_poses(self, q: Any) -> list[Any]:
        """World poses (4, 4) of every link frame 1..nb, then of the tool (nb + 1 items)."""
        out = self._call("link_poses", q)
        return list(out) if isinstance(out, (list, tuple)) else [out]

    def _link_key(self, base: str, link: int | None) -> str:
        if link is None:
            return base
        if isinstance(link, bool) or not isinstance(link, (int, np.integer)) \
                or not 1 <= int(link) <= self.nb:
            raise InvalidInputError(f"link: expected an integer in 1..{self.nb} or None, got "
                                    f"{link!r}")
        return f"{base}_{int(link)}"

    def jacobian(self, q: Any, link: int | None = None) -> Any:
        """Geometric Jacobian (6, n), [linear; angular] velocity in the world frame, of the
        tool point (``link=None``) or of the origin of link frame ``link`` (1..nb)."""
        return self._call(self._link_key("jacobian", link), q)

    def jdot_qdot(self, q: Any, qd: Any, link: int | None = None) -> Any:
        """J̇(q, q̇) q̇ (6,): the [linear; angular] acceleration of the point at q̈ = 0
        (same point and frame as ``jacobian``), by propagation."""
        return self._call(self._link_key("jdot_qdot", link), q, qd)

    def analytical_jacobian(self, q: Any, rotation: str = "zyx") -> Any:
        """Analytical Jacobian (3 + k, n) of the tool: d/dt [p; χ] = J_A q̇, with p the tool
        position (world) and χ the tool orientation as ``rotation`` in ROTATIONS (k = 3,
        or 4 for "quat"). J_A = blkdiag(I, E⁻¹(χ)) J with the E maps of models.spatial
        (ω = E(χ) χ̇, world frame); singular where the parametrisation is."""
        if rotation not in ROTATIONS:
            raise UnknownNameError(f"rotation: expected one of {list(ROTATIONS)}, got "
                                   f"{rotation!r}")
        return self._call(f"analytical_jacobian_{rotation}", q)

    def statics(self, q: Any, wrench: Any, link: int | None = None) -> Any:
        """Joint forces τ = Jᵀ F (n,) equivalent to the wrench F = [force; moment] (6,)
        (world frame, moment about the tool point / link origin): the torques the motors
        supply for the robot to exert F on its environment, gravity aside."""
        jac = self.jacobian(q, link)
        if is_symbolic(q, wrench) or link is not None:
            w = column(wrench, 6, f"{self.name}: wrench") if is_symbolic(wrench) \
                else numeric_vector(wrench, 6, f"{self.name}: wrench")
            return jac.T @ w
        return self._call("statics", q, wrench)

    # ------------------------------------------------------------------ dynamics
    def rnea(self, q: Any, qd: Any, qdd: Any, f_tool: Any = None) -> Any:
        """Inverse dynamics (n,) by recursive Newton-Euler: τ = M q̈ + b + g - J_toolᵀ f_tool
        (armature included, friction not). ``f_tool``: (6,) [force N; moment N m about the
        tool point], world frame, applied to the robot by the environment."""
        if f_tool is None:
            return self._call("rnea", q, qd, qdd)
        return self._call("rnea_ext", q, qd, qdd, f_tool)

    def rnea_derivatives(self, q: Any, qd: Any, qdd: Any) -> Any:
        """First derivatives of :meth:`rnea` (no tool wrench), each (n, n):
        (∂τ/∂q, ∂τ/∂q̇, ∂τ/∂q̈ = M), row i column j = ∂τ_i/∂(·)_j; analytical (Carpentier &
        Mansard's recursion, ``models.rnea_derivatives``) or by reverse-mode AD, whichever
        expression graph is smaller."""
        return tuple(self._call("rnea_derivatives", q, qd, qdd))

    def inverse_dynamics(self, q: Any, qd: Any, qdd: Any, f_tool: Any = None) -> Any:
        """Joint forces (n,) including friction: rnea(q, qd, qdd, f_tool) + τ_f(qd)."""
        if f_tool is None:
            return self._call("inverse_dynamics", q, qd, qdd)
        return self._call("inverse_dynamics_ext", q, qd, qdd, f_tool)

    def mass_matrix(self, q: Any) -> Any:
        """Joint-space inertia matrix M(q) (n, n), composite rigid body algorithm, with the
        armature on the diagonal."""
        return self._call("mass_matrix", q)

    def bias(self, q: Any, qd: Any) -> Any:
        """Coriolis and centrifugal forces b(q, q̇) (n,) (no gravity)."""
        return self._call("bias", q, qd)

    def gravity(self, q: Any) -> Any:
        """Gravity forces g(q) (n,) (what the motors hold at rest)."""
        return self._call("gravity", q)

    def coriolis_matrix(self, q: Any, qd: Any) -> Any:
        """Coriolis matrix C(q, q̇) (n, n) from the Christoffel symbols of M: C q̇ = b and
        Ṁ - 2C is skew-symmetric."""
        return self._call("coriolis", q, qd)

    def friction_torque(self, qd: Any) -> Any:
        """Joint friction τ_f(q̇) (n,) (zero for joints without friction)."""
        return self._call("friction", qd)

    def forward_dynamics(self, q: Any, qd: Any, tau: Any, f_tool: Any = None) -> Any:
        """Joint accelerations q̈ (n,) solving M q̈ = τ - b - g - τ_f + J_toolᵀ f_tool
        (explicit LDLᵀ of M). A chain with a massless joint subtree is refused."""
        self._require_inertia()
        if f_tool is None:
            return self._call("forward_dynamics", q, qd, tau)
        return self._call("forward_dynamics_ext", q, qd, tau, f_tool)

    def kinetic_energy(self, q: Any, qd: Any) -> Any:
        """Kinetic energy (J) of the links from their velocities (armature included as
        ½ Σ I_a q̇²)."""
        return self._scalar(self._call("kinetic_energy", q, qd))

    def potential_energy(self, q: Any) -> Any:
        """Gravitational potential energy (J), zero with every centre of mass at the world
        origin."""
        return self._scalar(self._call("potential_energy", q))

    def com(self, q: Any) -> Any:
        """Centre of mass (3,) of all links in the world, m."""
        return self._call("com", q)

    def com_jacobian(self, q: Any) -> Any:
        """Jacobian (3, n) of the centre of mass."""
        return self._call("com_jacobian", q)

    @staticmethod
    def _scalar(v: Any) -> Any:
        if isinstance(v, np.ndarray):
            return float(v.reshape(-1)[0])
        return v

    # ------------------------------------------------------------------ model
    def model(self, friction: bool = True) -> Model:
        """The ``Model`` ẋ = f(x, u): x = (q, q̇) (2n), u = τ (n), with the limits as
        default bounds and ``meta={"chain": self}``."""
        self._require_inertia()
        n = self.n
        x = SX.sym("x", 2 * n)
        u = SX.sym("u", n)
        key = "forward_dynamics" if friction else "forward_dynamics_frictionless"
        qdd = self.functions[key](x[:n], x[n:], u)
        xdot = ca.vertcat(x[n:], qdd)
        lin = [b.kind == "P" for b in self.bodies if b.kind != "F"]
        pos_u = ["m" if p else "rad" for p in lin]
        vel_u = ["m/s" if p else "rad/s" for p in lin]
        tau_u = ["N" if p else "N m" for p in lin]
        return Model.from_expressions(
            self._fname, x, u, xdot,
            state_names=[f"q_{j}" for j in self.joint_names]
            + [f"qd_{j}" for j in self.joint_names],
            control_names=[f"tau_{j}" for j in self.joint_names],
            state_units=pos_u + vel_u, control_units=tau_u,
            x_lb=np.concatenate([self.q_min, -self.qd_max]),
            x_ub=np.concatenate([self.q_max, self.qd_max]),
            u_lb=-self.tau_max, u_ub=self.tau_max, meta={"chain": self})

    # ------------------------------------------------------------------ building (hooks)
    # Expression builders live in models._functions.Builder; these methods are the hooks
    # that subclasses (models.tree.KinematicTree) override or reuse.
    def _build(self, key: str) -> ca.Function:
        """The CasADi Function for ``functions[key]`` (called once per key)."""
        return Builder(self).build(key)

    def _point(self, body: int, offset: np.ndarray,
               world: list[tuple[SX, SX]]) -> tuple[SX, SX]:
        """World (R, p) of a frame at ``offset`` (4, 4) in the body frame of ``body``."""
        return Builder(self)._point(body, offset, world)

    def _wrench(self, rel: list[tuple[SX, SX]], f_tool: SX) -> tuple[int, SX, SX, SX]:
        """The tool wrench (world) as RNEA's (body, point, force, moment) in body axes."""
        return Builder(self)._wrench(rel, f_tool)

    def _mass_expr(self, rel: list[tuple[SX, SX]]) -> SX:
        """M (n, n) as SX, armature included."""
        return Builder(self)._mass_expr(rel)

    def _friction_expr(self, qd: SX) -> SX:
        """Friction torques (n,) as SX."""
        return Builder(self)._friction_expr(qd)
