"""The structured QP solver in C (``solvers.riccati_c``) against its CasADi implementation and
against independent solvers, and its fallback without a compiler.

* random box- and row-constrained OCP QPs: the C and the CasADi implementation of the same
  interior point give the same answer (both at the method's accuracy), and the C answer is
  checked against OSQP and the KKT conditions in ``test_riccati`` (its default there);
* the cart-pole MPC's sparse QP (P2, and with an input-rate limit: linear rows) and one
  quadrotor QP (nx = 13) solved by the C conic front-end from the conic buffers against qrqp
  (active set) and OSQP, with CasADi's multiplier conventions, by both implementations; the
  quadrotor's thrusts sit on their lower bound with zero multipliers, so agreement to 1e-7
  needs the final active-set step;
* the AVX2 clones of the C kernels and the baseline build give the same bits;
* without a C compiler (``find_compiler`` monkeypatched to None) the default is the CasADi
  implementation, with the same answers; ``implementation="c"`` is then refused by name.
"""

from __future__ import annotations

import numpy as np
import pytest
from examples_loader import load_example
from test_riccati import _osqp, _quadrotor_mpc, _random_ocp_qp

import solvers.riccati_c as riccati_c
from ocp.errors import InvalidInputError
from solvers import jit
from solvers.riccati import RiccatiQP

needs_cc = pytest.mark.skipif(jit.find_compiler() is None, reason="no C compiler")


@needs_cc
@pytest.mark.parametrize("seed", [0, 2, 3, 4])
def test_c_and_casadi_implementations_agree(seed):
    rng = np.random.default_rng(seed)
    N, nx, nu, ng = 15, 4, 2, 1
    d = _random_ocp_qp(rng, N, nx, nu, ng)
    c = RiccatiQP(N, nx, nu, ng, implementation="c").solve(**d)
    v = RiccatiQP(N, nx, nu, ng, implementation="casadi").solve(**d)
    assert c.success and v.success
    # the same iteration in another order of operations: two answers of one method at its
    # 1e-9 relative KKT accuracy (max|g| ~ 15): within 1e-7 in (x, u)
    np.testing.assert_allclose(c.x, v.x, atol=1e-7)
    np.testing.assert_allclose(c.u, v.u, atol=1e-7)
    # multipliers: less well determined near the active set's edge, 1e-5 absolute on O(10)
    np.testing.assert_allclose(c.pi, v.pi, atol=1e-5)
    np.testing.assert_allclose(c.lam_upper - c.lam_lower, v.lam_upper - v.lam_lower,
                               atol=1e-5)



@needs_cc
@pytest.mark.parametrize("sizes", [(15, 4, 2, 1), (8, 13, 4, 0)])
def test_the_avx2_and_the_baseline_builds_give_the_same_bits(monkeypatch, sizes):
    # riccati_dense.c builds its factorisation kernels twice (AVX2 and the baseline ISA, chosen
    # at load time on x86-64 Linux) and promises the same numbers from both: no FMA, no
    # reordered reduction. The library built without the clones (RQ_NO_CLONES) must agree
    # bit for bit with the default one, on row-constrained and on quadrotor-sized QPs.
    N, nx, nu, ng = sizes
    d = _random_ocp_qp(np.random.default_rng(7), N, nx, nu, ng)
    cloned = RiccatiQP(N, nx, nu, ng, implementation="c").solve(**d)
    monkeypatch.setattr(riccati_c, "FLAGS", (*riccati_c.FLAGS, "-DRQ_NO_CLONES"))
    baseline = RiccatiQP(N, nx, nu, ng, implementation="c").solve(**d)
    assert cloned.success and baseline.success
    assert cloned.iterations == baseline.iterations
    for name in ("x", "u", "pi", "lam_lower", "lam_upper"):
        np.testing.assert_array_equal(getattr(cloned, name), getattr(baseline, name))

def _solve_copy(a, b):
    """Copy the QP in conic ``a``'s buffers into ``b``'s and solve it there (must succeed)."""
    for key in ("h", "g", "a", "lba", "uba", "lbx", "ubx"):
        b.args[key][:] = a.args[key]
    ok, _, _ = b.solve()
    assert ok


def _kkt(qp):
    """max |H z + g + Aᵀλ_a + λ_x| (CasADi's conventions) relative to 1 + max|g|."""
    a, r = qp.args, qp.res
    grad = qp.H @ r["x"] + a["g"] + qp.A.T @ r["lam_a"] + r["lam_x"]
    return float(np.max(np.abs(grad)) / (1.0 + np.max(np.abs(a["g"]))))


@needs_cc
@pytest.mark.parametrize("implementation", ["c", "casadi"])
def test_p2_qp_from_the_conic_buffers_matches_qrqp(implementation):
    mpc_cartpole = load_example("mpc_cartpole")
    x, ref = [0.1, np.pi - 0.2, 0.0, 0.3], mpc_cartpole.X_REF
    qrqp = mpc_cartpole.controller(qp_solver="qrqp", qp_fallback=None, condensing=False)
    ours = mpc_cartpole.controller(qp_solver="riccati", qp_fallback=None,
                                   qp_options={"implementation": implementation})
    assert ours.engine.conic.structured.implementation == implementation
    qrqp.step(x, 0.0, reference=ref)
    ours.step(x, 0.0, reference=ref)
    a, b = qrqp.engine.conic, ours.engine.conic
    # the same QP: qrqp's last QP copied into our buffers and solved there
    _solve_copy(a, b)
    # qrqp's active set answer is exact, the interior point's at 1e-9 relative: 1e-8
    np.testing.assert_allclose(b.res["x"], a.res["x"], atol=1e-8)
    np.testing.assert_allclose(b.res["lam_x"], a.res["lam_x"], atol=1e-7)
    np.testing.assert_allclose(b.res["lam_a"], a.res["lam_a"], atol=1e-7)
    assert _kkt(b) < 1e-9


@needs_cc
@pytest.mark.parametrize("implementation", ["c", "casadi"])
def test_qp_with_linear_rows_matches_qrqp(implementation):
    # an input-rate limit: the control becomes a state (nx = 5) and |Δu| <= rate dt two
    # linear rows per stage and one at the terminal stage (the front-end's row maps), ten of
    # them active on this QP
    mpc_cartpole = load_example("mpc_cartpole")
    x, ref = [0.1, np.pi - 0.2, 0.0, 0.3], mpc_cartpole.X_REF
    qrqp = mpc_cartpole.controller(qp_solver="qrqp", qp_fallback=None, condensing=False,
                                   input_rate=20.0)
    ours = mpc_cartpole.controller(qp_solver="riccati", qp_fallback=None, input_rate=20.0,
                                   qp_options={"implementation": implementation})
    structured = ours.engine.conic.structured
    assert structured.ng == 2 and len(structured.lin[structured.N]) == 1
    qrqp.step(x, 0.0, reference=ref)
    a, b = qrqp.engine.conic, ours.engine.conic
    _solve_copy(a, b)
    Az = a.A @ a.res["x"]
    rows = np.flatnonzero(np.isin(np.arange(Az.size), np.concatenate(structured.lin)))
    active = (Az[rows] >= a.args["uba"][rows] - 1e-9) | (Az[rows] <= a.args["lba"][rows] + 1e-9)
    assert active.sum() >= 5                      # the rows are exercised
    # qrqp exact, the interior point at 1e-9 relative: 1e-8 on z, 1e-7 on the multipliers
    np.testing.assert_allclose(b.res["x"], a.res["x"], atol=1e-8)
    np.testing.assert_allclose(b.res["lam_a"], a.res["lam_a"], atol=1e-7)
    np.testing.assert_allclose(b.res["lam_x"], a.res["lam_x"], atol=1e-7)
    assert b.residuals[1] < 1e-9


@needs_cc
def test_quadrotor_qp_in_c_lands_on_the_vertex_like_osqp():
    ours, x0, R = _quadrotor_mpc(qp_solver="riccati", qp_options={"implementation": "c"})
    vm, _, _ = _quadrotor_mpc(qp_solver="riccati", qp_options={"implementation": "casadi"})
    u = ours.step(x0, 0.0, reference=R)
    u_vm = vm.step(x0, 0.0, reference=R)
    assert ours.last.success and vm.last.success
    qp = ours.engine.conic
    z = qp.res["x"]
    # OSQP polished at 1e-12 and the interior point finished by its active-set step: both
    # on the vertex, 1e-7 in the scaled QP variables (O(1)); without that step ~3e-5
    np.testing.assert_allclose(z, _osqp(qp), atol=1e-7)
    assert _kkt(qp) < 1e-8
    assert (z <= qp.args["lbx"] + 1e-9).any()    # thrusts on their lower bound: exercised
    # both implementations: the same thrusts (scale 7 N) to 1e-6 N
    np.testing.assert_allclose(u, u_vm, atol=1e-6)


@needs_cc
def test_without_a_compiler_the_casadi_implementation_gives_the_same_closed_loop(
        monkeypatch):
    mpc_cartpole = load_example("mpc_cartpole")
    log_c = mpc_cartpole.stabilise(qp_solver="riccati", qp_fallback=None)
    monkeypatch.setattr(riccati_c, "find_compiler", lambda: None)
    assert not riccati_c.c_available()
    mpc = mpc_cartpole.controller(qp_solver="riccati", qp_fallback=None)
    assert mpc.engine.conic.structured.implementation == "casadi"
    assert RiccatiQP(3, 2, 1).implementation == "casadi"
    with pytest.raises(InvalidInputError, match="compiler"):
        RiccatiQP(3, 2, 1, implementation="c")
    log_vm = mpc_cartpole.stabilise(qp_solver="riccati", qp_fallback=None)
    assert log_c.failures == 0 and log_vm.failures == 0
    # every QP to 1e-9 by the same method in two implementations: 1e-8 on the cost
    assert mpc_cartpole.closed_loop_cost(log_vm) == pytest.approx(
        mpc_cartpole.closed_loop_cost(log_c), rel=1e-8)


def test_unknown_implementation_is_refused():
    with pytest.raises(InvalidInputError, match="implementation"):
        RiccatiQP(3, 2, 1, implementation="fortran")
