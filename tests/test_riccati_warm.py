"""The warm start of the structured QP solver (``RiccatiQP(warm_steps=...)``: the
equality-constrained QP on a guessed active set, accepted only by the interior point's own
stopping test, else the cold interior point), in C and in CasADi, against outside answers.

* random feasible OCP QPs: guessed from the cold answer's active set the warm path is taken
  (one active-set solve) and its answer equals OSQP's (polished at 1e-12), in both
  implementations, which agree;
* a wrong guess (rows flipped at random, or every finite row guessed active: an infeasible
  equality system) still gives OSQP's answer, corrected or from the cold interior point;
* the QPs of the P2 closed loop and of a quadrotor loop (nx = 13) as the MPC solves them (the
  guess: the engine's multipliers of the previous QP, shifted one stage): the warm path is
  taken on most of them and every answer equals qrqp's (active set, exact) on the same QP;
  the CasADi implementation takes the same path on each of them with the same answer.
"""

from __future__ import annotations

import numpy as np
import pytest
from examples_loader import load_example
from test_riccati import _osqp, _osqp_stage, _quadrotor_mpc, _random_ocp_qp, _z

from ocp.mpc.structured import StructuredQP
from solvers import jit
from solvers.riccati import RiccatiQP

needs_cc = pytest.mark.skipif(jit.find_compiler() is None, reason="no C compiler")
SIZES = (15, 4, 2, 1)
"""N, nx, nu, ng of the random QPs (those of test_riccati)."""


def _implementations():
    return ["c", "casadi"] if jit.find_compiler() is not None else ["casadi"]


@pytest.mark.parametrize("seed", [0, 2, 3])
def test_a_right_guess_takes_the_warm_path_to_osqps_answer(seed):
    N, nx, nu, ng = SIZES
    d = _random_ocp_qp(np.random.default_rng(seed), N, nx, nu, ng)
    ref = _osqp_stage(d, N, nx, nu, ng)
    answers = []
    for implementation in _implementations():
        qp = RiccatiQP(N, nx, nu, ng, implementation=implementation)
        cold = RiccatiQP(N, nx, nu, ng, warm_steps=0, implementation=implementation).solve(**d)
        assert not cold.warm and cold.warm_solves == 0 and cold.iterations > 5
        warm = qp.solve(**d, lam0=cold.lam)
        assert warm.warm and warm.success and warm.iterations == 0 and warm.warm_solves == 1
        # a KKT point at the stopping test's 1e-9 relative (max|g| ~ 15) and OSQP polished at
        # 1e-12: within 1e-8 of each other
        np.testing.assert_allclose(_z(warm, N), ref, atol=1e-8)
        # on its active set the warm answer has exact zeros where rows are inactive
        assert (warm.lam == 0).sum() > 0.5 * warm.lam.size
        answers.append(warm)
    if len(answers) == 2:           # the same algorithm in C and CasADi: rounding, 1e-9
        np.testing.assert_allclose(answers[0].x, answers[1].x, atol=1e-9)
        np.testing.assert_allclose(answers[0].u, answers[1].u, atol=1e-9)
        np.testing.assert_allclose(answers[0].lam, answers[1].lam, atol=1e-6)


@pytest.mark.parametrize("implementation", _implementations())
def test_a_wrong_guess_still_gives_osqps_answer(implementation):
    N, nx, nu, ng = SIZES
    rng = np.random.default_rng(4)
    d = _random_ocp_qp(rng, N, nx, nu, ng)
    ref = _osqp_stage(d, N, nx, nu, ng)
    qp = RiccatiQP(N, nx, nu, ng, implementation=implementation)
    right = RiccatiQP(N, nx, nu, ng, warm_steps=0, implementation=implementation).solve(**d)
    # every finite row guessed active: upper and lower bounds at once, an equality system
    # without a feasible answer; the cold interior point answers
    everything = qp.solve(**d, lam0=np.ones_like(right.lam))
    assert not everything.warm and everything.success and everything.iterations > 5
    np.testing.assert_allclose(_z(everything, N), ref, atol=1e-8)
    # a quarter of the rows flipped (active <-> inactive) at random, five times
    for _ in range(5):
        guess = right.lam.copy()
        flip = rng.permutation(guess.size)[:guess.size // 4]
        guess[flip] = np.where(guess[flip] > 1e-6, 0.0, 1.0)
        sol = qp.solve(**d, lam0=guess)
        assert sol.success and 1 <= sol.warm_solves <= qp.warm_steps
        np.testing.assert_allclose(_z(sol, N), ref, atol=1e-8)


def test_corrections_repair_a_guess_short_of_one_row():
    # each active row of the answer left out of the guess in turn: the equality-constrained
    # QP then violates rows; a correction adds the most violated one (and drops the most
    # negative multiplier). Every answer equals OSQP's; some are repaired to a warm answer
    # after corrections (the others go cold), the same ones in C and CasADi
    N, nx, nu, ng = SIZES
    d = _random_ocp_qp(np.random.default_rng(4), N, nx, nu, ng)
    ref = _osqp_stage(d, N, nx, nu, ng)
    paths = {}
    for implementation in _implementations():
        qp = RiccatiQP(N, nx, nu, ng, implementation=implementation)
        right = qp.solve(**d, lam0=RiccatiQP(N, nx, nu, ng, warm_steps=0,
                                              implementation=implementation).solve(**d).lam)
        assert right.warm
        path = []
        for row in np.flatnonzero(right.lam > 0):
            guess = right.lam.copy()
            guess[row] = 0.0
            sol = qp.solve(**d, lam0=guess)
            assert sol.success
            np.testing.assert_allclose(_z(sol, N), ref, atol=1e-8)
            path.append((sol.warm, sol.warm_solves))
        assert any(warm and solves > 1 for warm, solves in path)
        paths[implementation] = path
    if len(paths) == 2:
        assert paths["c"] == paths["casadi"]


def _record(mpc, run):
    """The QPs that ``mpc`` solves while ``run()`` runs: (its conic buffers, its answer,
    stats) of each, copied when solved."""
    conic = mpc.engine.conic
    solve, out = conic.solve, []

    def recording():
        result = solve()
        out.append(({k: v.copy() for k, v in conic.args.items()},
                    {k: v.copy() for k, v in conic.res.items()}, conic.stats.copy()))
        return result
    conic.solve = recording
    run()
    conic.solve = solve
    return out


def _check_recorded(qps, ours, reference, casadi, min_warm, atol_x, atol_lam):
    """Every recorded QP against qrqp (``reference``'s conic) and the CasADi implementation
    (``casadi``: a ``StructuredQP`` on ``ours``' engine); at least ``min_warm`` warm."""
    a, b = reference.engine.conic, ours.engine.conic
    warm = 0
    for args, res, stats in qps:
        for key in ("h", "g", "a", "lba", "uba", "lbx", "ubx"):
            a.args[key][:] = args[key]
        ok, _, _ = a.solve()
        assert ok and stats[1] == 1
        np.testing.assert_allclose(res["x"], a.res["x"], atol=atol_x)
        np.testing.assert_allclose(res["lam_x"], a.res["lam_x"], atol=atol_lam)
        np.testing.assert_allclose(res["lam_a"], a.res["lam_a"], atol=atol_lam)
        warm += int(stats[3])
        for key, value in args.items():
            b.args[key][:] = value
        z, _, _, sol = casadi.solve()
        assert sol.warm == bool(stats[3])
        np.testing.assert_allclose(z, res["x"], atol=atol_x)
    assert warm >= min_warm


@needs_cc
def test_p2_closed_loop_qps_warm_and_equal_to_qrqp():
    mpc_cartpole = load_example("mpc_cartpole")
    ours = mpc_cartpole.controller(qp_solver="riccati", qp_fallback=None)
    qrqp = mpc_cartpole.controller(qp_solver="qrqp", qp_fallback=None, condensing=False)
    from models.cartpole import cartpole
    from ocp import closed_loop

    qps = _record(ours, lambda: closed_loop(cartpole(), ours, [0.0, np.pi - 0.2, 0.0, 0.0],
                                            40 * mpc_cartpole.DT, integrator="rk4",
                                            substeps=10))
    assert len(qps) >= 40
    casadi = StructuredQP(ours.engine, implementation="casadi")
    # qrqp exact, ours a KKT point at 1e-9 relative: 1e-8 on z, 1e-7 on the multipliers;
    # all but the first step's cold QPs warm (measured: every one of 104 in P2's 100 steps)
    _check_recorded(qps, ours, qrqp, casadi, len(qps) - 10, 1e-8, 1e-7)


@needs_cc
def test_quadrotor_qps_warm_and_equal_to_qrqp():
    ours, x0, _ = _quadrotor_mpc(qp_solver="riccati")
    qrqp, _, _ = _quadrotor_mpc(qp_solver="qrqp", condensing=False)
    ex = load_example("mpc_quadrotor_figure8")
    plant = ours.model.discretize(ours.dt, "rk4", 4)
    p = ours.model.p_nominal

    def run():
        x = np.asarray(x0, dtype=float)
        for k in range(12):
            R = np.array([ex.figure8((k + j) * ours.dt) for j in range(ours.N + 1)])
            u = ours.step(x, k * ours.dt, reference=R)
            x = np.array(plant(x, u, p)).ravel()
    qps = _record(ours, run)
    assert len(qps) == 12
    casadi = StructuredQP(ours.engine, implementation="casadi")
    # degenerate thrust bounds (zero multipliers on the vertex): the cold interior point's
    # answer is finished by its active-set step to ~1e-7 (test_riccati_c), the warm one is
    # on the vertex; 1e-7 on z (O(1) scaled), 1e-6 on the multipliers
    _check_recorded(qps, ours, qrqp, casadi, 10, 1e-7, 1e-6)
    z = qps[-1][1]["x"]
    np.testing.assert_allclose(z, _osqp(ours.engine.conic), atol=1e-7)
