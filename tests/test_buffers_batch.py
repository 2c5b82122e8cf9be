"""``solvers.buffers.BatchFunction``: which engine evaluates a batch, and that both engines
return the same arrays (shapes, layouts and numbers) through every batch entry point.

References: CasADi's VM (``vectorize=False``) and, for the engine choice, the documented
rule (SX Function, serial, K >= ``VECTORIZE_MIN_K``). Tolerance as in test_vectorized.py:
the two engines perform the same IEEE operations in the same order, so 1e-13 relative to
the output's largest entry (ulps of a transcendental function grown through the algorithm).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from models.floating import load_floating
from models.robots import puma560
from solvers.buffers import VECTORIZE_FIRST_CALL_K, VECTORIZE_MIN_K, BatchFunction
from solvers.errors import InvalidInputError
from tests.robot_files import urdf_path

RNG = np.random.default_rng(11)
REL = 1e-13


def close(a: np.ndarray, b: np.ndarray) -> None:
    assert a.shape == b.shape
    np.testing.assert_allclose(a, b, rtol=0, atol=REL * max(1.0, float(np.abs(b).max())))


def shapes_function() -> ca.Function:
    """A scalar, a vector and a non-square matrix output (a transposed layout would show)."""
    x = ca.SX.sym("x", 3)
    y = ca.SX.sym("y", 2)
    mat = ca.vertcat(ca.horzcat(x[0], x[1] * y[0], ca.sin(x[2])),
                     ca.horzcat(y[1], x[0] - y[0], ca.cos(x[1])))          # 2 x 3
    return ca.Function("shapes", [x, y], [ca.dot(x, x), ca.vertcat(x * y[0], y), mat])


def test_the_evaluator_is_chosen_from_the_threshold_for_serial_sx_functions():
    fn = shapes_function()
    assert BatchFunction(fn, VECTORIZE_FIRST_CALL_K).vectorized is not None   # translates
    assert BatchFunction(fn, VECTORIZE_MIN_K).vectorized is not None          # cached now
    assert BatchFunction(fn, VECTORIZE_MIN_K - 1).vectorized is None
    assert BatchFunction(fn, 10 * VECTORIZE_MIN_K, "thread").vectorized is None
    assert BatchFunction(fn, 10 * VECTORIZE_MIN_K, "unroll").vectorized is None
    assert BatchFunction(fn, 3, vectorize=True).vectorized is not None
    assert BatchFunction(fn, 10 * VECTORIZE_FIRST_CALL_K, vectorize=False).vectorized is None
    mx = ca.MX.sym("x", 3)
    assert BatchFunction(ca.Function("m", [mx], [ca.sin(mx)]), 10 * VECTORIZE_FIRST_CALL_K,
                         vectorize=True).vectorized is None


def test_a_small_batch_of_a_new_function_translates_after_its_first_call():
    fn = shapes_function()                          # a new Function: nothing translated
    k = VECTORIZE_MIN_K
    x, y = RNG.normal(size=(k, 3)), RNG.normal(size=(k, 2))
    batch = BatchFunction(fn, k)
    assert batch.vectorized is None
    first = batch(x, y)                             # on the VM
    assert batch.vectorized is None
    second = batch(x, y)                            # translated, on the evaluator
    assert batch.vectorized is not None
    for a, b in zip(first, second):
        close(b, a)


@pytest.mark.parametrize("k", [1, 7, VECTORIZE_MIN_K, 3000])
def test_both_engines_return_the_same_shapes_and_numbers(k):
    fn = shapes_function()
    x, y = RNG.normal(size=(k, 3)), RNG.normal(size=(k, 2))
    vm = BatchFunction(fn, k, vectorize=False)(x, y)
    ours = BatchFunction(fn, k, vectorize=True)(x, y)
    assert [o.shape for o in ours] == [(k,), (k, 5), (k, 2, 3)]
    for o, r in zip(ours, vm):
        close(o, r)
    np.testing.assert_allclose(ours[2][:, 0, 2], np.sin(x[:, 2]), rtol=1e-15)   # numpy's sin
    np.testing.assert_allclose(ours[2][:, 1, 1], x[:, 0] - y[:, 0], rtol=0)     # exact


def test_a_function_the_evaluator_cannot_translate_keeps_the_vm_silently():
    x = ca.SX.sym("x", 2)
    inner = ca.Function("inner", [x], [ca.sin(x)])
    calling = ca.Function("calling", [x], [2 * inner.call([x], False, True)[0]])
    pts = RNG.normal(size=(500, 2))
    batch = BatchFunction(calling, 500, vectorize=True)
    assert batch.vectorized is None
    close(batch(pts), 2 * np.sin(pts))


def test_chain_batch_both_engines_agree():
    chain = puma560()
    k = 2 * VECTORIZE_MIN_K + 3
    q, qd, qdd = (RNG.uniform(-np.pi, np.pi, (k, 6)) for _ in range(3))
    for name, args in (("rnea", (q, qd, qdd)), ("mass_matrix", (q,)), ("fk", (q,)),
                       ("rnea_derivatives", (q, qd, qdd)), ("kinetic_energy", (q, qd))):
        ours = chain.batch(name, *args, vectorize=True)
        vm = chain.batch(name, *args, vectorize=False)
        for o, r in zip(*((v,) if isinstance(v, np.ndarray) else v for v in (ours, vm))):
            close(o, r)
    assert chain.batch("fk", q[:0]).shape == (0, 4, 4)
    assert chain.batch("rnea", q[:1], qd[:1], qdd[:1], vectorize=True).shape == (1, 6)


def test_floating_batch_both_engines_agree():
    fb = load_floating(urdf_path("solo12.urdf"))
    k = VECTORIZE_MIN_K + 40
    quat = RNG.normal(size=(k, 4))
    q = np.hstack([RNG.normal(size=(k, 3)), quat / np.linalg.norm(quat, axis=1, keepdims=True),
                   RNG.uniform(-1, 1, (k, fb.n))])
    u, tau = RNG.normal(size=(k, fb.nu)), RNG.normal(size=(k, fb.n))
    close(fb.batch("forward_dynamics", q, u, tau, vectorize=True),
          fb.batch("forward_dynamics", q, u, tau, vectorize=False))
    close(fb.batch("mass_matrix", q, vectorize=True), fb.batch("mass_matrix", q,
                                                               vectorize=False))
    one = fb.batch("forward_dynamics", q[:1], u[:1], tau[:1])         # below the threshold
    close(one[0], np.asarray(fb.function("forward_dynamics")(q[0], u[0], tau[0])).ravel())


def test_a_vectorize_flag_that_is_not_a_bool_gets_the_toolbox_error():
    with pytest.raises(InvalidInputError, match=r"vectorize: expected None, True or False, "
                                                r"got 'yes'"):
        puma560().batch("fk", np.zeros((3, 6)), vectorize="yes")
