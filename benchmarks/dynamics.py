"""Speed of the chain's kinematics and dynamics against Pinocchio, in one run.

Robots: PUMA 560 (``models.robots.puma560``) and Franka Panda (``models.robots.panda``).
Pinocchio is built here from the *same* chain (joint placements, axes, masses, centres of mass,
inertias, armature, base and tool), so both libraries compute the same numbers; the script
checks that they agree before timing.

Operations (ours -> Pinocchio):
    fk        chain "fk" (tool pose, 4x4)       -> framesForwardKinematics + oMf[tool]
    jacobian  chain "jacobian" (tool, world)    -> computeFrameJacobian(LOCAL_WORLD_ALIGNED)
    rnea      chain "rnea"                      -> rnea
    M         chain "mass_matrix"               -> crba
    fd        chain "forward_dynamics"          -> aba
    drnea     chain "rnea_derivatives"          -> computeRNEADerivatives (dτ/dq, dτ/dq̇, M)

Two regimes, time per configuration:
    single   one call from Python: ours through ``chain.fast(name)`` (a CasADi Function
             bound to numpy buffers), Pinocchio through its Python bindings; best of R
             repeats of N calls at fixed arguments.
    batched  K = 10,000 random configurations: ours one ``chain.batch(name, ...)`` call
             (without JIT the vectorised evaluator ``solvers.vectorized``: each VM
             instruction one numpy ufunc over a chunk of configurations), "vm" the same call
             on CasADi's VM (``Function.map`` over K, serial, ``vectorize=False``);
             Pinocchio has no batched Python API, so its batched time is a Python loop over
             the K configurations.
Goal: batched <= 1.0x and single <= 3x Pinocchio's time (issue 16 without a compiler:
batched <= 1.5x).

A third column, "jit", times the *same* chain Functions compiled to C by CasADi's JIT
(``{"jit": True, "compiler": "shell"}``, the system C compiler at -O2), wrapped the same two
ways (buffer-bound single calls, a buffered ``Function.map`` for the batch). The chain does not
offer JIT itself yet; the column measures what such an option would give. ``--no-jit`` skips
it (no C compiler needed).

    python benchmarks/dynamics.py            # full run (about a minute)
    python benchmarks/dynamics.py --quick    # smoke run (K = 1,000, fewer repeats)
    python benchmarks/dynamics.py --crossover   # evaluator / VM time at small K only

A separate URDF section (see "URDF section" below; ``--urdf-only``, ``--no-urdf``) times the
Panda and Solo12 URDFs read by ``models.load_urdf`` against Pinocchio's own parser, including
the RNEA derivatives and the floating-base Solo12.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Callable

import casadi as ca
import numpy as np
import pinocchio as pin

from models.chain import FastFunction, SerialChain
from models.robots import panda, puma560
from solvers.buffers import BatchFunction

OPS = ("fk", "jacobian", "rnea", "M", "fd", "drnea")
_CHAIN_FN = {"fk": "fk", "jacobian": "jacobian", "rnea": "rnea", "M": "mass_matrix",
             "fd": "forward_dynamics", "drnea": "rnea_derivatives"}
_ARGS = {"fk": ("q",), "jacobian": ("q",), "rnea": ("q", "qd", "qdd"), "M": ("q",),
         "fd": ("q", "qd", "tau"), "drnea": ("q", "qd", "qdd")}


def pinocchio_model(chain: SerialChain) -> tuple[pin.Model, int]:
    """Pinocchio model of ``chain`` from its bodies (placement, axis, inertial data), with
    the tool as an operational frame. Returns (model, tool frame id)."""
    model = pin.Model()
    ids = []
    for k, body in enumerate(chain.bodies):
        if body.kind == "F":
            raise ValueError("benchmark: fixed joints not supported")
        parent = 0 if body.parent == -1 else ids[int(body.parent or 0)]
        placement = chain.base @ body.placement if body.parent == -1 else body.placement
        axis = np.asarray(body.axis, dtype=float)
        if np.allclose(axis, [0, 0, 1]):
            joint = pin.JointModelRZ() if body.kind == "R" else pin.JointModelPZ()
        elif body.kind == "R":
            joint = pin.JointModelRevoluteUnaligned(axis)
        else:
            joint = pin.JointModelPrismaticUnaligned(axis)
        jid = model.addJoint(parent, joint, pin.SE3(placement[:3, :3], placement[:3, 3]),
                             f"j{k + 1}")
        model.appendBodyToJoint(jid, pin.Inertia(body.mass, np.asarray(body.com),
                                                 np.asarray(body.inertia)), pin.SE3.Identity())
        ids.append(jid)
    model.armature = np.asarray(chain.armature, dtype=float).copy()
    tool = chain.bodies[chain.tool_body].frame @ chain.tool
    fid = model.addFrame(pin.Frame("tool", ids[chain.tool_body], 0,
                                   pin.SE3(tool[:3, :3], tool[:3, 3]), pin.FrameType.OP_FRAME))
    return model, fid


def pinocchio_ops(model: pin.Model, fid: int) -> dict[str, Callable[..., np.ndarray]]:
    """One Python callable per operation, each returning the result as numpy."""
    data = model.createData()
    frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def fk(q):
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[fid].homogeneous

    def jacobian(q):
        return pin.computeFrameJacobian(model, data, q, fid, frame)

    return {"fk": fk, "jacobian": jacobian,
            "rnea": lambda q, qd, qdd: pin.rnea(model, data, q, qd, qdd),
            "M": lambda q: pin.crba(model, data, q),
            "fd": lambda q, qd, tau: pin.aba(model, data, q, qd, tau),
            "drnea": lambda q, qd, qdd: pin.computeRNEADerivatives(model, data, q, qd, qdd)}


def _symmetric_last(op: str, ref: object) -> list[np.ndarray]:
    """Pinocchio's result as a list of arrays, with its M (upper triangle only) mirrored."""
    out = [np.array(r) for r in (ref if isinstance(ref, tuple) else [ref])]
    if op in ("M", "drnea"):
        out[-1] = np.triu(out[-1]) + np.triu(out[-1], 1).T
    return out


_JIT_DIR = tempfile.TemporaryDirectory(prefix="ocp_bench_jit_")


def jit_compiled(fn: ca.Function) -> ca.Function:
    """The same SX Function compiled to C by CasADi's JIT (system compiler, -O2); its
    temporary files go to a private folder removed at exit."""
    ins = fn.sx_in()
    options = {"flags": ["-O2"], "directory": _JIT_DIR.name + "/"}
    return ca.Function(f"{fn.name()}_jit", ins, fn.call(ins), fn.name_in(), fn.name_out(),
                       {"jit": True, "compiler": "shell", "jit_options": options,
                        "jit_name": f"jit_{fn.name()}"})


def best_time(fn: Callable[[], object], calls: int, repeats: int) -> float:
    """Best over ``repeats`` of the mean time of ``calls`` calls of ``fn``, s."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - start) / calls)
    return best


def check_agreement(chain: SerialChain, pops: dict, data_in: dict) -> float:
    """Largest difference between ours and Pinocchio on a few configurations."""
    worst = 0.0
    for k in range(3):
        args = {a: data_in[a][k] for a in ("q", "qd", "qdd", "tau")}
        ours = {"fk": chain.fk(args["q"]), "jacobian": chain.jacobian(args["q"]),
                "rnea": chain.rnea(args["q"], args["qd"], args["qdd"]),
                "M": chain.mass_matrix(args["q"]),
                "fd": chain.forward_dynamics(args["q"], args["qd"], args["tau"]),
                "drnea": chain.rnea_derivatives(args["q"], args["qd"], args["qdd"])}
        for op in OPS:
            refs = _symmetric_last(op, pops[op](*[args[a] for a in _ARGS[op]]))
            mine = ours[op] if isinstance(ours[op], tuple) else [ours[op]]
            for o, r in zip(mine, refs):
                worst = max(worst, float(np.abs(o - r).max()))
    return worst


def bench_robot(chain: SerialChain, k: int, calls: int, repeats: int,
                jit: bool = True) -> list[dict]:
    """Time every operation of ``chain`` single and batched, ours and Pinocchio's."""
    rng = np.random.default_rng(0)
    lo, hi = np.maximum(chain.q_min, -np.pi), np.minimum(chain.q_max, np.pi)
    data_in = {"q": rng.uniform(lo, hi, (k, chain.n)), "qd": rng.normal(size=(k, chain.n)),
               "qdd": rng.normal(size=(k, chain.n)), "tau": rng.normal(size=(k, chain.n))}
    model, fid = pinocchio_model(chain)
    pops = pinocchio_ops(model, fid)
    worst = check_agreement(chain, pops, data_in)
    if worst > 1e-8:
        raise SystemExit(f"{chain.name}: ours and Pinocchio disagree by {worst:.2e}")
    rows = []
    for op in OPS:
        name = _CHAIN_FN[op]
        arrays = [data_in[a] for a in _ARGS[op]]
        single_args = [a[0].copy() for a in arrays]
        fast = chain.fast(name)
        fast(*single_args)
        ours_single = best_time(lambda f=fast, s=single_args: f(*s), calls, repeats)
        method = {"fk": chain.fk, "jacobian": chain.jacobian, "rnea": chain.rnea,
                  "M": chain.mass_matrix, "fd": chain.forward_dynamics,
                  "drnea": chain.rnea_derivatives}[op]
        checked = best_time(lambda f=method, s=single_args: f(*s), calls // 2, repeats)
        pfn = pops[op]
        pfn(*single_args)
        pin_single = best_time(lambda f=pfn, s=single_args: f(*s), calls, repeats)
        start = time.perf_counter()
        chain.batch(name, *arrays)                    # builds and caches the evaluator
        setup = time.perf_counter() - start
        ours_batch = best_time(lambda a=arrays, nm=name: chain.batch(nm, *a), 1, repeats) / k
        chain.batch(name, *arrays, vectorize=False)
        vm_batch = best_time(lambda a=arrays, nm=name: chain.batch(nm, *a, vectorize=False),
                             1, repeats) / k
        columns = [list(a) for a in arrays]

        def pin_loop(f=pfn, cols=columns):
            for args in zip(*cols):
                f(*args)

        pin_batch = best_time(pin_loop, 1, max(1, repeats // 2)) / k
        jit_single = jit_batch = jit_setup = np.nan
        if jit:
            start = time.perf_counter()
            compiled = jit_compiled(chain.functions[name])
            jit_setup = time.perf_counter() - start
            jfast = FastFunction(compiled)
            ref = np.array(fast(*single_args))
            if np.abs(np.asarray(jfast(*single_args)) - np.asarray(ref)).max() > 1e-9:
                raise SystemExit(f"{chain.name} {op}: JIT result differs")
            jit_single = best_time(lambda f=jfast, s=single_args: f(*s), calls, repeats)
            jbatch = BatchFunction(compiled, k)
            jit_batch = best_time(lambda b=jbatch, a=arrays: b(*a), 1, repeats) / k
        rows.append({"robot": chain.name, "op": op, "ours_single": ours_single,
                     "checked": checked, "instr": chain.functions[name].n_instructions(),
                     "jit_single": jit_single, "pin_single": pin_single,
                     "ours_batch": ours_batch, "vm_batch": vm_batch, "jit_batch": jit_batch,
                     "pin_batch": pin_batch, "map_setup": setup, "jit_setup": jit_setup,
                     "agree": worst})
    return rows


def time_batch(fn: ca.Function, arrays: list[np.ndarray], repeats: int
               ) -> tuple[float, float, float]:
    """(setup s, ours s, vm s) per configuration of ``fn`` over the (K, n) ``arrays``: ours
    = ``BatchFunction`` as the models use it (the vectorised evaluator for an SX Function),
    vm = the same on CasADi's VM (``vectorize=False``); setup = build and first call."""
    k = arrays[0].shape[0]
    start = time.perf_counter()
    batch = BatchFunction(fn, k)
    batch(*arrays)
    setup = time.perf_counter() - start
    ours = best_time(lambda b=batch, a=arrays: b(*a), 1, repeats) / k
    vm = BatchFunction(fn, k, vectorize=False)
    return setup, ours, best_time(lambda b=vm, a=arrays: b(*a), 1, repeats) / k


def report(rows: list[dict], k: int) -> str:
    """The table: µs per configuration and ratios ours / Pinocchio (plain and JIT)."""
    head = (f"{'robot':<8} {'op':<8} | {'single: method':>14} {'fast':>6} {'jit':>6} {'pin':>6} "
            f"{'ratio':>6} {'jit':>6} | {'batch: ours':>11} {'vm':>6} {'jit':>6} {'pin':>6} "
            f"{'ratio':>6} {'vm':>6} {'jit':>6} | {'jit build':>9} | {'instr':>6}")
    lines = [f"time per configuration in µs; batched over K = {k:,}; goal: single <= 3x, "
             "batched <= 1.5x without a compiler (ours, vm), <= 1.0x with JIT (* = missed)",
             head, "-" * len(head)]

    def ratio(a: float, b: float, goal: float) -> str:
        if np.isnan(a):
            return f"{'-':>6}"
        r = a / b
        return f"{r:>5.2f}{'*' if r > goal else ' '}"

    def us(v: float, width: int, digits: int) -> str:
        return f"{'-':>{width}}" if np.isnan(v) else f"{1e6 * v:>{width}.{digits}f}"

    for r in rows:
        lines.append(
            f"{r['robot']:<8} {r['op']:<8} | {us(r['checked'], 14, 2)} "
            f"{us(r['ours_single'], 6, 2)} "
            f"{us(r['jit_single'], 6, 2)} {us(r['pin_single'], 6, 2)} "
            f"{ratio(r['ours_single'], r['pin_single'], 3)} "
            f"{ratio(r['jit_single'], r['pin_single'], 3)} | "
            f"{us(r['ours_batch'], 11, 3)} {us(r['vm_batch'], 6, 2)} "
            f"{us(r['jit_batch'], 6, 3)} {us(r['pin_batch'], 6, 3)} "
            f"{ratio(r['ours_batch'], r['pin_batch'], 1.5)} "
            f"{ratio(r['vm_batch'], r['pin_batch'], 1.5)} "
            f"{ratio(r['jit_batch'], r['pin_batch'], 1)} | "
            + (f"{'-':>9}" if np.isnan(r['jit_setup']) else f"{r['jit_setup']:>8.2f}s")
            + f" | {r['instr']:>6}")
    lines.append("method = the checked call (chain.rnea(q, qd, qdd), ...); fast = chain.fast(name) "
                 "(CasADi SX virtual machine); batch ours = chain.batch(name, ...) (the "
                 "vectorised evaluator, solvers.vectorized), vm = the same on the VM "
                 "(vectorize=False); jit = the same Functions compiled to C; ratios use "
                 "fast/ours, vm and jit; "
                 "pin batched = a Python loop over Pinocchio calls (it has no batched API); "
                 "instr = VM instructions of our Function (Function.n_instructions()).")
    return "\n".join(lines)


# ============================================================================ URDF section
# (models.urdf / models.tree, issue 8) Robots loaded from the URDFs of example-robot-data by
# ``models.load_urdf`` and by Pinocchio's own parser (``pin.buildModelFromUrdf``), so each
# library reads the file itself: the Panda (9 joints, fingers included) and the Solo12
# quadruped (12 joints in four branches, fixed base). Operations: rnea, M (CRBA), fd (ours:
# the articulated-body algorithm or the LDLᵀ of M, whichever is smaller, Pinocchio: aba), and
# drnea, the first derivatives of the RNEA: ours tree.functions["rnea_derivatives"] (dtau/dq,
# dtau/dqd, dtau/dqdd in one Function: the analytical recursion of models.rnea_derivatives or
# reverse-mode AD of the RNEA, whichever has fewer instructions), Pinocchio's analytical
# computeRNEADerivatives (the same three matrices).
URDF_ROBOTS = ("panda.urdf", "solo12.urdf")
URDF_OPS = ("rnea", "M", "fd", "drnea")


def urdf_file(name: str) -> str:
    """Path of a URDF shipped by the example-robot-data package."""
    import importlib.metadata

    files = importlib.metadata.files("example-robot-data") or []
    hits = [str(f.locate()) for f in files if str(f).endswith(f"/{name}")]
    if not hits:
        raise SystemExit(f"example-robot-data ships no {name}")
    return hits[0]


def bench_urdf_robot(name: str, k: int, calls: int, repeats: int,
                     jit: bool = True) -> list[dict]:
    """Time rnea, M, fd and drnea of one URDF, single and batched, ours and Pinocchio's."""
    from models.urdf import load_urdf

    path = urdf_file(name)
    tree = load_urdf(path)
    model = pin.buildModelFromUrdf(path)
    data = model.createData()
    perm = np.zeros((tree.n, tree.n))
    for j, joint in enumerate(tree.joint_names):
        perm[model.idx_qs[model.getJointId(joint)], j] = 1.0
    rng = np.random.default_rng(0)
    lo, hi = np.maximum(tree.q_min, -np.pi), np.minimum(tree.q_max, np.pi)
    ours_in = {"q": rng.uniform(lo, hi, (k, tree.n)), "qd": rng.normal(size=(k, tree.n)),
               "qdd": rng.normal(size=(k, tree.n)), "tau": rng.normal(size=(k, tree.n))}
    pin_in = {a: v @ perm.T for a, v in ours_in.items()}

    def drnea(q, qd, qdd):
        return pin.computeRNEADerivatives(model, data, q, qd, qdd)

    pops = {"rnea": lambda q, qd, qdd: pin.rnea(model, data, q, qd, qdd),
            "M": lambda q: pin.crba(model, data, q),
            "fd": lambda q, qd, tau: pin.aba(model, data, q, qd, tau), "drnea": drnea}
    fns = {"rnea": tree.functions["rnea"], "M": tree.functions["mass_matrix"],
           "fd": tree.functions["forward_dynamics"],
           "drnea": tree.functions["rnea_derivatives"]}
    args = {"rnea": ("q", "qd", "qdd"), "M": ("q",), "fd": ("q", "qd", "tau"),
            "drnea": ("q", "qd", "qdd")}
    worst = 0.0                                       # agreement before timing
    for i in range(3):
        for op in URDF_OPS:
            ours = fns[op](*[ours_in[a][i] for a in args[op]])
            ours = [np.array(o) for o in (ours if isinstance(ours, (list, tuple)) else [ours])]
            ref = pops[op](*[pin_in[a][i] for a in args[op]])
            ref = [np.array(r) for r in (ref if isinstance(ref, tuple) else [ref])]
            for o, r in zip(ours, ref):
                if r.ndim == 2:
                    if op in ("M", "drnea") and r is ref[-1]:
                        r = np.triu(r) + np.triu(r, 1).T
                    worst = max(worst, float(np.abs(perm @ o @ perm.T - r).max()))
                else:
                    worst = max(worst, float(np.abs(perm @ o.ravel() - r).max()
                                             / max(1.0, np.abs(r).max())))
    if worst > 1e-8:
        raise SystemExit(f"{name}: ours and Pinocchio disagree by {worst:.2e}")
    rows = []
    label = name.removesuffix(".urdf")
    for op in URDF_OPS:
        fn = fns[op]
        arrays = [ours_in[a] for a in args[op]]
        parrays = [pin_in[a] for a in args[op]]
        single = [a[0].copy() for a in arrays]
        psingle = [a[0].copy() for a in parrays]
        fast = FastFunction(fn)
        fast(*single)
        ours_single = best_time(lambda f=fast, s=single: f(*s), calls, repeats)
        pfn = pops[op]
        pfn(*psingle)
        pin_single = best_time(lambda f=pfn, s=psingle: f(*s), calls, repeats)
        setup, ours_batch, vm_batch = time_batch(fn, arrays, repeats)
        columns = [list(a) for a in parrays]

        def pin_loop(f=pfn, cols=columns):
            for row in zip(*cols):
                f(*row)

        pin_batch = best_time(pin_loop, 1, max(1, repeats // 2)) / k
        jit_single = jit_batch = jit_setup = np.nan
        if jit:
            start = time.perf_counter()
            compiled = jit_compiled(fn)
            jit_setup = time.perf_counter() - start
            jfast = FastFunction(compiled)
            jit_single = best_time(lambda f=jfast, s=single: f(*s), calls, repeats)
            jbatch = BatchFunction(compiled, k)
            jit_batch = best_time(lambda b=jbatch, a=arrays: b(*a), 1, repeats) / k
        rows.append({"robot": label, "op": op, "ours_single": ours_single, "checked": np.nan,
                     "instr": fn.n_instructions(),
                     "jit_single": jit_single, "pin_single": pin_single,
                     "ours_batch": ours_batch, "vm_batch": vm_batch, "jit_batch": jit_batch,
                     "pin_batch": pin_batch, "map_setup": setup, "jit_setup": jit_setup,
                     "agree": worst})
    return rows


def bench_floating(name: str, k: int, calls: int, repeats: int, jit: bool = True) -> list[dict]:
    """Floating-base rnea, M and forward dynamics (models.floating, floating-base ABA) against
    Pinocchio with a JointModelFreeFlyer root on the same URDF (inputs mapped between the
    world-linear / local-linear velocity conventions for the agreement check)."""
    from models.floating import load_floating

    path = urdf_file(name)
    fb = load_floating(path)
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    data = model.createData()
    rng = np.random.default_rng(0)
    quat = rng.normal(size=(k, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    qs = np.hstack([rng.normal(size=(k, 3)), quat, rng.uniform(-1, 1, (k, fb.n))])
    us, dus = rng.normal(size=(k, fb.nu)), rng.normal(size=(k, fb.nu))
    taus = rng.normal(size=(k, fb.n))
    perm = np.zeros((fb.n, fb.n))
    for j, joint in enumerate(fb.joint_names):
        perm[model.idx_vs[model.getJointId(joint)] - 6, j] = 1.0

    def to_pin(q, u, du):
        rot = pin.Quaternion(q[3], q[4], q[5], q[6]).toRotationMatrix()
        qp = np.concatenate([q[:3], q[4:7], [q[3]], perm @ q[7:]])
        v = np.concatenate([rot.T @ u[:3], u[3:6], perm @ u[6:]])
        a = np.concatenate([rot.T @ du[:3] - np.cross(u[3:6], v[:3]), du[3:6], perm @ du[6:]])
        t = np.zeros((fb.nu, fb.nu))
        t[:3, :3], t[3:6, 3:6], t[6:, 6:] = rot.T, np.eye(3), perm
        return qp, v, a, t

    worst = 0.0
    for i in range(3):
        qp, v, a, t = to_pin(qs[i], us[i], dus[i])
        h = np.asarray(fb.function("rnea")(qs[i], us[i], dus[i])).ravel()
        worst = max(worst, float(np.abs(h - t.T @ pin.rnea(model, data, qp, v, a)).max()))
        m = pin.crba(model, data, qp)
        m = t.T @ (np.triu(m) + np.triu(m, 1).T) @ t
        worst = max(worst, float(np.abs(np.asarray(fb.function("mass_matrix")(qs[i])) - m)
                                 .max()))
    if worst > 1e-8:
        raise SystemExit(f"{name} floating: ours and Pinocchio disagree by {worst:.2e}")
    pin_in = [to_pin(qs[i], us[i], dus[i])[:3] for i in range(k)]
    pin_q = np.array([p[0] for p in pin_in])
    pin_v = np.array([p[1] for p in pin_in])
    pin_a = np.array([p[2] for p in pin_in])
    pin_tau = np.hstack([np.zeros((k, 6)), taus @ perm.T])
    ours_in = {"rnea": [qs, us, dus], "M": [qs], "fd": [qs, us, taus]}
    theirs = {"rnea": [pin_q, pin_v, pin_a], "M": [pin_q], "fd": [pin_q, pin_v, pin_tau]}
    fns = {"rnea": fb.function("rnea"), "M": fb.function("mass_matrix"),
           "fd": fb.function("forward_dynamics")}
    pops = {"rnea": lambda q, v, a: pin.rnea(model, data, q, v, a),
            "M": lambda q: pin.crba(model, data, q),
            "fd": lambda q, v, tau: pin.aba(model, data, q, v, tau)}
    rows = []
    for op in ("rnea", "M", "fd"):
        fn, arrays, parrays = fns[op], ours_in[op], theirs[op]
        single = [a[0].copy() for a in arrays]
        psingle = [a[0].copy() for a in parrays]
        fast = FastFunction(fn)
        ours_single = best_time(lambda f=fast, s=single: f(*s), calls, repeats)
        pfn = pops[op]
        pin_single = best_time(lambda f=pfn, s=psingle: f(*s), calls, repeats)
        setup, ours_batch, vm_batch = time_batch(fn, arrays, repeats)
        columns = [list(a) for a in parrays]

        def pin_loop(f=pfn, cols=columns):
            for row in zip(*cols):
                f(*row)

        pin_batch = best_time(pin_loop, 1, max(1, repeats // 2)) / k
        jit_single = jit_batch = jit_setup = np.nan
        if jit:
            start = time.perf_counter()
            compiled = jit_compiled(fn)
            jit_setup = time.perf_counter() - start
            jfast = FastFunction(compiled)
            jit_single = best_time(lambda f=jfast, s=single: f(*s), calls, repeats)
            jbatch = BatchFunction(compiled, k)
            jit_batch = best_time(lambda b=jbatch, a=arrays: b(*a), 1, repeats) / k
        rows.append({"robot": name.removesuffix(".urdf") + "-ff", "op": op,
                     "ours_single": ours_single, "checked": np.nan, "jit_single": jit_single,
                     "instr": fn.n_instructions(),
                     "pin_single": pin_single, "ours_batch": ours_batch,
                     "vm_batch": vm_batch, "jit_batch": jit_batch, "pin_batch": pin_batch,
                     "map_setup": setup, "jit_setup": jit_setup, "agree": worst})
    return rows
# ======================================================================== end URDF section


def crossover(ks: tuple[int, ...], repeats: int) -> str:
    """Time of the vectorised evaluator over CasADi's VM map (both ``BatchFunction``, best
    of ``repeats``) per benchmark Function and batch size K: where ``VECTORIZE_MIN_K``
    (solvers.buffers) comes from."""
    from models.floating import load_floating
    from models.urdf import load_urdf

    fns = []
    for chain in (puma560(), panda(), load_urdf(urdf_file("panda.urdf")),
                  load_urdf(urdf_file("solo12.urdf"))):
        fns += [chain.functions[_CHAIN_FN[op]] for op in OPS]
    floating = load_floating(urdf_file("solo12.urdf"))
    fns += [floating.function(key) for key in ("rnea", "mass_matrix", "forward_dynamics")]
    rng = np.random.default_rng(0)
    lines = [f"{'function':<32} {'instr':>6} | " + " ".join(f"{f'K={k}':>7}" for k in ks)]
    worst = dict.fromkeys(ks, 0.0)
    for fn in fns:
        cells = []
        for k in ks:
            arrays = [rng.normal(size=(k, fn.nnz_in(i))) for i in range(fn.n_in())]
            ours = BatchFunction(fn, k, vectorize=True)
            vm = BatchFunction(fn, k, vectorize=False)
            calls = max(1, 20_000 // (k * max(1, fn.n_instructions() // 100)))
            r = (best_time(lambda b=ours, a=arrays: b(*a), calls, repeats)
                 / best_time(lambda b=vm, a=arrays: b(*a), calls, repeats))
            worst[k] = max(worst[k], r)
            cells.append(f"{r:>7.2f}")
        lines.append(f"{fn.name():<32} {fn.n_instructions():>6} | " + " ".join(cells))
    lines.append(f"{'worst':<32} {'':>6} | " + " ".join(f"{worst[k]:>7.2f}" for k in ks))
    lines.append("time of the vectorised evaluator / time of CasADi's VM map, same K")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke run: K = 1,000")
    parser.add_argument("--k", type=int, default=None, help="batch size (default 10,000)")
    parser.add_argument("--no-jit", action="store_true", help="skip the JIT columns")
    parser.add_argument("--no-urdf", action="store_true", help="skip the URDF section")
    parser.add_argument("--urdf-only", action="store_true", help="only the URDF section")
    parser.add_argument("--crossover", action="store_true",
                        help="only the evaluator / VM ratio at small K (K = 64 ... 512)")
    args = parser.parse_args(argv)
    if args.crossover:
        print(crossover((64, 128, 192, 256, 384, 512), 5))
        return 0
    k = args.k or (1000 if args.quick else 10_000)
    calls, repeats = (500, 3) if args.quick else (2000, 15)
    rows = []
    for make in () if args.urdf_only else (puma560, panda):
        chain = make()
        rows += bench_robot(chain, k, calls, repeats, jit=not args.no_jit)
        print(f"{chain.name}: ours and Pinocchio agree to {rows[-1]['agree']:.1e}", flush=True)
    if rows:
        print(report(rows, k))
    if not args.no_urdf:                                             # URDF section
        urdf_rows = []
        for urdf in URDF_ROBOTS:
            urdf_rows += bench_urdf_robot(urdf, k, calls, repeats, jit=not args.no_jit)
            print(f"{urdf}: ours and Pinocchio agree to {urdf_rows[-1]['agree']:.1e}",
                  flush=True)
        urdf_rows += bench_floating("solo12.urdf", k, calls, repeats, jit=not args.no_jit)
        print(f"solo12.urdf floating base: ours and Pinocchio (free-flyer) agree to "
              f"{urdf_rows[-1]['agree']:.1e}", flush=True)
        print("\nURDF robots (models.load_urdf vs pin.buildModelFromUrdf; fd = ABA or LDLᵀ of "
              "M, whichever is smaller; drnea = RNEA derivatives; -ff: floating base "
              "(models.floating) vs a JointModelFreeFlyer root; no checked method column)")
        print(report(urdf_rows, k))
    return 0


if __name__ == "__main__":
    sys.exit(main())
