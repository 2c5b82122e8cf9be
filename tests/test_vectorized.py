"""The vectorised evaluator (``solvers.vectorized``) against CasADi's own SX virtual machine.

The reference is always an independent evaluation: ``Function.map`` run by CasADi's VM on
the same points (``BatchFunction(..., vectorize=False)``), and for the robot models also
Pinocchio. The evaluator performs the VM's IEEE operations in the VM's order, so its results
equal the VM's to rounding: the tolerance, 1e-13 relative to the output's largest entry,
allows the transcendental functions of numpy and of the C library (exp, tanh, pow, ...) to
differ by an ulp or two (~2e-16 each) and that difference to grow through a few hundred
operations; the robot Functions use only + - * / sqrt sin cos and agree bit for bit here.
"""

from __future__ import annotations

import warnings

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from models.floating import load_floating
from models.robots import panda, puma560
from models.urdf import load_urdf
from solvers.buffers import BatchFunction
from solvers.errors import DimensionError, InvalidInputError
from solvers.vectorized import SUPPORTED_OPCODES, VectorizedFunction, vectorizable
from tests.robot_files import urdf_path

RNG = np.random.default_rng(7)
REL = 1e-13      # relative to the output's largest entry (module docstring)
OPNAMES = {getattr(ca, n): n for n in dir(ca) if n.startswith("OP_")}


def vm(fn: ca.Function, arrays: list[np.ndarray]) -> list[np.ndarray]:
    """CasADi's VM over the K points (Function.map bound to buffers), as (K, nnz) arrays."""
    out = BatchFunction(fn, arrays[0].shape[0], vectorize=False)(*arrays)
    out = out if isinstance(out, tuple) else (out,)
    k = arrays[0].shape[0]
    return [o.reshape(k, -1, order="F") if o.ndim == 3 else o.reshape(k, -1) for o in out]


def assert_same_as_vm(fn: ca.Function, arrays: list[np.ndarray], chunk: int | None = None,
                      rel: float = REL) -> None:
    ours = VectorizedFunction(fn, chunk)(*arrays)
    for j, (o, r) in enumerate(zip(ours, vm(fn, arrays))):
        assert o.shape == r.shape
        np.testing.assert_array_equal(np.isnan(o), np.isnan(r), err_msg=f"{fn.name()} {j}")
        finite = np.isfinite(r)
        np.testing.assert_array_equal(o[~finite], r[~finite])     # inf and NaN where the VM's
        scale = max(1.0, float(np.abs(r[finite]).max(initial=0.0)))
        err = float(np.abs(o[finite] - r[finite]).max(initial=0.0))
        assert err <= rel * scale, f"{fn.name()} output {j}: {err:.2e} (scale {scale:.2e})"


def inputs(fn: ca.Function, k: int, spread: float = 1.0) -> list[np.ndarray]:
    return [RNG.uniform(-spread, spread, (k, fn.nnz_in(i))) for i in range(fn.n_in())]


def every_opcode_function() -> ca.Function:
    """One output per supported operation, plus the structural cases: an input passed
    straight out, a constant output, one value in two outputs, a matrix output, an unused
    input entry and a scalar output."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")       # x in (0.1, 0.9), y in (0.5, 2)
    w, v = ca.SX.sym("w"), ca.SX.sym("v")       # any sign, exact zeros, ties with each other
    m = ca.SX.sym("m", 3)
    exprs = [x + y, x - y, x * y, x / y, x ** y, x ** 3.5, ca.fmin(w, v), ca.fmax(w, v),
             ca.atan2(w, v), ca.hypot(w, v), ca.copysign(x, w), ca.fmod(w, y), w < v,
             w <= v, w == v, w != v, ca.logic_and(w, v), ca.logic_or(w, v), -w, ca.exp(w),
             ca.log(x), ca.sqrt(y), ca.sin(w), ca.cos(w), ca.tan(x), ca.asin(x), ca.acos(x),
             ca.atan(w), ca.floor(3 * w), ca.ceil(3 * w), ca.fabs(w), ca.sign(w), ca.sinh(w),
             ca.cosh(w), ca.tanh(w), ca.asinh(w), ca.acosh(1 + y), ca.atanh(x),
             ca.expm1(w), ca.log1p(y), ca.logic_not(w), w ** 2, 2 * w, 1 / y,
             ca.if_else(w, y, 0), ca.if_else(w > v, x, y)]
    shared = ca.sin(x) * y
    mat = ca.horzcat(ca.vertcat(shared, w), ca.vertcat(m[0], 2.5))
    return ca.Function("every_op", [ca.vertcat(x, y), ca.vertcat(w, v), m],
                       [ca.vertcat(*exprs), mat, shared, m[1], ca.SX(-1.25)],
                       ["xy", "wv", "m"], ["ops", "mat", "shared", "m1", "c"])


def every_opcode_inputs(k: int) -> list[np.ndarray]:
    xy = np.column_stack([RNG.uniform(0.1, 0.9, k), RNG.uniform(0.5, 2.0, k)])
    wv = RNG.normal(size=(k, 2))
    wv[::5, 0] = 0.0                             # zeros: sign, logic, if_else branches
    wv[1::7, 1] = 0.0
    wv[2::6, 1] = wv[2::6, 0]                    # ties: ==, <=, fmin/fmax
    wv[3::11, 0] = np.nan                        # NaN semantics of fmin, sign, logic, ...
    wv[4::13, 1] = np.nan
    return [xy, wv, RNG.normal(size=(k, 3))]


def test_the_synthetic_function_uses_every_supported_opcode():
    fn = every_opcode_function()
    used = {fn.instruction_id(i) for i in range(fn.n_instructions())}
    assert used == set(SUPPORTED_OPCODES), sorted(OPNAMES[o] for o in
                                                  set(SUPPORTED_OPCODES) ^ used)


@pytest.mark.parametrize("k, chunk", [(1, None), (300, 64), (256, 256), (257, 256),
                                      (1000, None)])
def test_every_opcode_matches_the_vm(k, chunk):
    """Chunks of 64 over 300 points (4 full chunks and a short one), one chunk, one point
    beyond a chunk, one point."""
    assert_same_as_vm(every_opcode_function(), every_opcode_inputs(k), chunk)


def _random_graph(draw_ops: list[tuple[int, int, int, int]], n_out: int) -> ca.Function:
    """A DAG over 4 inputs in [-1, 1] whose every value stays in [-1, 1] (sums and
    differences halved), so errors stay absolute ulps whatever the depth."""
    x = ca.SX.sym("x", 4)
    nodes = [x[i] for i in range(4)]
    for op, i, j, k in draw_ops:
        a, b, c = nodes[i % len(nodes)], nodes[j % len(nodes)], nodes[k % len(nodes)]
        nodes.append([0.5 * (a + b), 0.5 * (a - b), a * b, ca.sin(a), ca.cos(a), ca.tanh(a),
                      -a, a * a, ca.fmin(a, b), ca.fmax(a, b), ca.if_else(a > b, c, a),
                      a / (2 + b), ca.sqrt(0.5 * (1 + a)), ca.fabs(a) * c][op])
    return ca.Function("graph", [x], [ca.vertcat(*nodes[-n_out:])])


@settings(max_examples=25)
@given(st.lists(st.tuples(st.integers(0, 13), st.integers(0, 400), st.integers(0, 400),
                          st.integers(0, 400)), min_size=1, max_size=120),
       st.integers(1, 6), st.integers(1, 70))
def test_random_expression_graphs_match_the_vm(ops, n_out, k):
    fn = _random_graph(ops, n_out)
    assert_same_as_vm(fn, inputs(fn, k), chunk=16)


# ------------------------------------------------------------------ the toolbox's models
CHAIN_FUNCTIONS = ("fk", "jacobian", "jdot_qdot", "analytical_jacobian_quat", "rnea", "rnea_ext",
                   "mass_matrix", "bias", "gravity", "coriolis", "forward_dynamics",
                   "forward_dynamics_ext", "kinetic_energy", "potential_energy", "com",
                   "com_jacobian", "rnea_derivatives", "rnea_derivatives_ad")
_ROBOTS: dict[str, object] = {}


def robot(key: str):
    if key not in _ROBOTS:
        _ROBOTS[key] = {"puma560": puma560, "panda": panda,
                        "panda.urdf": lambda: load_urdf(urdf_path("panda.urdf")),
                        "solo12.urdf": lambda: load_urdf(urdf_path("solo12.urdf"))}[key]()
    return _ROBOTS[key]


@pytest.mark.parametrize("key", ["puma560", "panda", "panda.urdf", "solo12.urdf"])
def test_chain_and_tree_functions_match_the_vm(key):
    """DH chains (standard and modified DH) and URDF trees: each Function is translated
    (no opcode left to the VM) and gives the VM's numbers over 3 chunks."""
    chain = robot(key)
    for name in CHAIN_FUNCTIONS:
        fn = chain.functions[name]
        assert vectorizable(fn), name
        assert_same_as_vm(fn, inputs(fn, 700, spread=np.pi), chunk=256)


def test_every_puma_function_is_translated():
    chain = puma560()
    refused = [n for n in chain.functions.names() if not vectorizable(chain.functions[n])]
    assert refused == []


def _floating():
    feet = ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")
    return load_floating(urdf_path("solo12.urdf"), contacts={f: f for f in feet})


def _floating_inputs(fb, k: int) -> dict[str, np.ndarray]:
    quat = RNG.normal(size=(k, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    q = np.hstack([RNG.normal(size=(k, 3)), quat, RNG.uniform(-1, 1, (k, fb.n))])
    return {"q": q, "u": RNG.normal(size=(k, fb.nu)), "du": RNG.normal(size=(k, fb.nu)),
            "tau": RNG.normal(size=(k, fb.n))}


def test_floating_base_and_constrained_dynamics_match_the_vm():
    fb = _floating()
    data = _floating_inputs(fb, 600)
    feet = "FL_FOOT,FR_FOOT,HL_FOOT,HR_FOOT"
    for key in ("rnea", "mass_matrix", "forward_dynamics", "forward_dynamics_aba",
                "kinetic_energy", "frame_jacobian:FL_FOOT", f"contact_drift:{feet}",
                f"constrained:{feet}", "constrained:FL_FOOT,HR_FOOT", f"impact:{feet}"):
        fn = fb.function(key)
        assert vectorizable(fn), key
        assert_same_as_vm(fn, [data[nm] for nm in fn.name_in()], chunk=256)


def test_batched_tree_dynamics_match_pinocchio():
    """chain.batch on the evaluator (K = 400 >= the threshold) against Pinocchio's rnea,
    crba and aba on the same URDF (a Python loop), to 1e-10 (the accuracy
    tests/test_urdf.py asks of the VM against Pinocchio)."""
    path = urdf_path("panda.urdf")
    tree = robot("panda.urdf")
    model = pin.buildModelFromUrdf(str(path))
    pdata = model.createData()
    perm = np.zeros((tree.n, tree.n))
    for j, joint in enumerate(tree.joint_names):
        perm[model.idx_qs[model.getJointId(joint)], j] = 1.0
    k = 400
    q, qd, qdd = (RNG.uniform(-1, 1, (k, tree.n)) for _ in range(3))
    tau = tree.batch("rnea", q, qd, qdd, vectorize=True)
    mass = tree.batch("mass_matrix", q, vectorize=True)
    acc = tree.batch("forward_dynamics", q, qd, tau, vectorize=True)
    for i in range(0, k, 37):
        qp, vp, ap = perm @ q[i], perm @ qd[i], perm @ qdd[i]
        np.testing.assert_allclose(perm @ tau[i], pin.rnea(model, pdata, qp, vp, ap),
                                   atol=1e-10)
        m = pin.crba(model, pdata, qp)
        np.testing.assert_allclose(perm @ mass[i] @ perm.T, np.triu(m) + np.triu(m, 1).T,
                                   atol=1e-10)
        np.testing.assert_allclose(perm @ acc[i], pin.aba(model, pdata, qp, vp, perm @ tau[i]),
                                   atol=1e-10 * max(1.0, np.abs(qdd[i]).max()))
        np.testing.assert_allclose(acc[i], qdd[i], atol=1e-9)   # fd(q, qd, rnea) = qdd


def test_batched_floating_mass_matrix_matches_pinocchio():
    fb = _floating()
    model = pin.buildModelFromUrdf(str(urdf_path("solo12.urdf")), pin.JointModelFreeFlyer())
    pdata = model.createData()
    perm = np.zeros((fb.n, fb.n))
    for j, joint in enumerate(fb.joint_names):
        perm[model.idx_vs[model.getJointId(joint)] - 6, j] = 1.0
    q = _floating_inputs(fb, 300)["q"]
    mass = fb.batch("mass_matrix", q, vectorize=True)
    for i in range(0, 300, 29):
        rot = pin.Quaternion(q[i, 3], q[i, 4], q[i, 5], q[i, 6]).toRotationMatrix()
        qp = np.concatenate([q[i, :3], q[i, 4:7], [q[i, 3]], perm @ q[i, 7:]])
        t = np.zeros((fb.nu, fb.nu))
        t[:3, :3], t[3:6, 3:6], t[6:, 6:] = rot.T, np.eye(3), perm
        m = pin.crba(model, pdata, qp)
        np.testing.assert_allclose(mass[i], t.T @ (np.triu(m) + np.triu(m, 1).T) @ t,
                                   atol=1e-10)


def test_overflow_division_by_zero_and_invalid_values_give_the_vms_inf_and_nan_silently():
    x = ca.SX.sym("x")
    fn = ca.Function("edge", [x], [ca.vertcat(ca.exp(x), 1 / x, ca.sqrt(x), ca.log(x),
                                              x * 1e308)])
    pts = np.array([[1000.0], [0.0], [-1.0], [-0.0], [np.inf], [-np.inf], [np.nan]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")             # no RuntimeWarning from numpy either
        assert_same_as_vm(fn, [pts], chunk=3)


# ------------------------------------------------------------------ refusals and errors
def test_functions_the_evaluator_cannot_translate_are_refused():
    x = ca.SX.sym("x", 2)
    inner = ca.Function("inner", [x], [ca.sin(x)])
    calling = ca.Function("calling", [x], [2 * inner.call([x], False, True)[0]])
    assert ca.OP_CALL in {calling.instruction_id(i) for i in range(calling.n_instructions())}
    mx = ca.MX.sym("x", 2)
    sparse = ca.Function("sparse", [x], [ca.diag(x)])
    for fn in (calling, ca.Function("mx", [mx], [ca.sin(mx)]), sparse):
        assert not vectorizable(fn)
        with pytest.raises(InvalidInputError, match=fn.name()):
            VectorizedFunction(fn)


def test_wrong_arrays_get_the_toolbox_errors():
    fn = every_opcode_function()
    vf = VectorizedFunction(fn)
    good = every_opcode_inputs(5)
    with pytest.raises(DimensionError, match="expected 3 arrays, got 2"):
        vf(*good[:2])
    with pytest.raises(DimensionError, match=r"expected \(5, 3\)"):
        vf(good[0], good[1], good[2][:, :2])
    with pytest.raises(InvalidInputError, match="chunk"):
        VectorizedFunction(fn, chunk=0)
