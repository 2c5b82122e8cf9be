"""solvers.nlp_stages: the gradient, Jacobian and Lagrangian Hessian of a stage-structured NLP
from its stage Functions, checked against CasADi's own MX automatic differentiation of the same
NLP and against finite differences, and the same optimum solved both ways."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from models.cartpole import cartpole
from models.robots import puma560
from ocp import OCP, Collocation, FreeTime, HermiteSimpson, MultipleShooting
from ocp.solve import OCPSolver
from solvers import jit
from solvers.errors import DimensionError, InvalidInputError
from solvers.nlp import NLPSolver
from solvers.nlp_stages import (
    StageTerm,
    check_same_nlp,
    check_terms,
    stage_derivatives,
    stage_values,
)
from solvers.strategy import MUMPS_ORDERING


def puma_p2p(N: int) -> OCP:
    """PUMA 560 rest to rest in 2 s, min ∫ Σ (τ/τ_max)² dt (``benchmarks/scale.py``'s case)."""
    chain = puma560()
    q_a = np.array([0.0, np.pi / 4, -np.pi / 2, 0.0, np.pi / 4, 0.0])
    q_b = np.array([np.pi / 2, np.pi / 3, -np.pi / 3, 0.5, -0.3, 1.0])
    ocp = OCP(chain.model(friction=False), N=N, T=2.0, name="puma_p2p")
    ocp.running_cost(sum((ocp.u[i] / chain.tau_max[i]) ** 2 for i in range(6)))
    ocp.initial_state(np.r_[q_a, np.zeros(6)])
    ocp.final_state(np.r_[q_b, np.zeros(6)])
    ocp.state_bounds(np.r_[chain.q_min, -chain.qd_max], np.r_[chain.q_max, chain.qd_max])
    ocp.control_bounds(-chain.tau_max, chain.tau_max)
    ocp.scale(u=chain.tau_max, x=np.r_[np.ones(6), chain.qd_max])
    return ocp


def cartpole_rich(N: int) -> OCP:
    """A cart-pole swing-up with every piece a stage term carries: free final time, a path
    constraint at the nodes and collocation points, a stage cost, a rate cost (carried
    u_{k-1}), a terminal cost in x0 and xf (a carried copy of x0) and a user parameter."""
    ocp = OCP(cartpole(), N=N, T=FreeTime(guess=2.0, lb=1.0, ub=4.0), name="rich")
    w = ocp.parameter("w", value=0.3)
    ocp.running_cost(w * ocp.u[0] ** 2 + 0.1 * ocp.x[0] ** 2)
    ocp.stage_cost(0.01 * ocp.x[3] ** 2)
    ocp.rate_cost(0.05)
    ocp.terminal_cost(ocp.T + 0.1 * ca.sumsqr(ocp.xf[:2] - ocp.x0[:2]))
    ocp.path_constraint(ocp.x[0] ** 2 - 1.0, ub=0.0)
    ocp.initial_state([0.0, 0.0, 0.0, 0.0])
    ocp.final_state([0.5, np.pi, 0.0, 0.0])
    ocp.control_bounds([-20.0], [20.0])
    return ocp


def _dense(v) -> np.ndarray:
    return np.array(ca.DM(v).full())


def casadi_reference(solver: OCPSolver) -> ca.Function:
    """IPOPT built on the same NLP without stage terms: its derivatives are CasADi's MX AD."""
    return NLPSolver(solver._nlp, "ipopt", lbg=solver.lbg, ubg=solver.ubg, expand=False,
                     jit=False).function


CASES = [("puma radau3", lambda: puma_p2p(4), lambda: Collocation(3, "radau")),
         ("puma rk4", lambda: puma_p2p(4), lambda: MultipleShooting("rk4")),
         ("rich radau3", lambda: cartpole_rich(6), lambda: Collocation(3, "radau")),
         ("rich hermite", lambda: cartpole_rich(6), lambda: HermiteSimpson()),
         ("rich rk4", lambda: cartpole_rich(6), lambda: MultipleShooting("rk4", substeps=2))]


@pytest.mark.parametrize("label,problem,transcription", CASES, ids=[c[0] for c in CASES])
def test_stage_derivatives_equal_casadi_ad(label, problem, transcription):
    s = OCPSolver(problem(), transcription(), expand=False, jit=False)
    assert s.nlp.strategy.stage_derivatives
    der = stage_derivatives(s.blocks[0].stage_terms(), s._nlp["x"], s._nlp["p"])
    ref = casadi_reference(s)
    rng = np.random.default_rng(7)
    x = s._w0() + 0.05 * rng.standard_normal(s.n_w)
    p = s.blocks[0].P_value
    lam_f, lam_g = 0.7, rng.standard_normal(s.lbg.size)
    for key, name, args in (("grad_f", "nlp_grad_f", [x, p]), ("jac_g", "nlp_jac_g", [x, p]),
                            ("hess_lag", "nlp_hess_l", [x, p, lam_f, lam_g])):
        ours, theirs = der[key](*args), ref.get_function(name)(*args)
        ours = ours if isinstance(ours, (list, tuple)) else [ours]
        theirs = theirs if isinstance(theirs, (list, tuple)) else [theirs]
        for a, b in zip(ours, theirs):
            a, b = _dense(a), _dense(b)
            if key == "hess_lag":      # nlpsol's Hessian is its upper triangle
                a, b = np.triu(a), np.triu(b)
            # two AD orders of the same SX expressions: equal to rounding
            np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-10 * max(1.0, np.abs(b).max()))
    # the same sparsity patterns as CasADi's (no structural entry lost or added)
    assert der["jac_g"].sparsity_out(1) == ref.get_function("nlp_jac_g").sparsity_out(1)
    ours_h = der["hess_lag"].sparsity_out(0)
    theirs_h = ref.get_function("nlp_hess_l").sparsity_out(0)
    assert ours_h.nnz() <= theirs_h.nnz() and ours_h.is_subset(theirs_h)


def chain_terms(n: int) -> tuple[dict, list[StageTerm]]:
    """A chain NLP written twice: as MX over x (n + 1) and as stage terms.

    f = Σ_k (x_k - p)^4 + sin(x_k x_{k+1}),  g_k = x_{k+1} - x_k - 0.1 x_k^2 cos(x_k)
    (k < n),  g_n = x_0 + 0.1 x_0 x_n - 0.7."""
    z, q = ca.SX.sym("z", 2), ca.SX.sym("q")
    link = ca.Function("link", [z, q], [z[1] - z[0] - 0.1 * z[0] ** 2 * ca.cos(z[0]),
                                        (z[0] - q) ** 4 + ca.sin(z[0] * z[1])])
    e = ca.SX.sym("e", 2)
    close = ca.Function("close", [e], [e[0] + 0.1 * e[0] * e[1] - 0.7, ca.SX(0)])
    x, p = ca.MX.sym("x", n + 1), ca.MX.sym("p")
    f = sum((x[k] - p) ** 4 + ca.sin(x[k] * x[k + 1]) for k in range(n))
    g = ca.vertcat(*[x[k + 1] - x[k] - 0.1 * x[k] ** 2 * ca.cos(x[k]) for k in range(n)],
                   x[0] + 0.1 * x[0] * x[n] - 0.7)
    terms = [StageTerm(link, np.arange(n)[:, None] + np.arange(2), np.arange(n)[:, None], (p,)),
             StageTerm(close, np.array([[0, n]]), np.array([[n]]))]
    return {"x": x, "p": p, "f": f, "g": g}, terms


def test_chain_derivatives_match_central_differences():
    nlp, terms = chain_terms(5)
    der = stage_derivatives(terms, nlp["x"], nlp["p"])
    fg = ca.Function("fg", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
    rng = np.random.default_rng(3)
    x0, p, lam = rng.uniform(-1, 1, 6), 0.4, rng.standard_normal(6)
    h = 1e-6

    def grad_lag(x):
        f, g = fg(x, p)
        grad = np.zeros(6)
        for i in range(6):
            e = np.zeros(6)
            e[i] = h
            fp, gp = fg(x + e, p)
            fm, gm = fg(x - e, p)
            grad[i] = (float(fp - fm) + lam @ _dense(gp - gm).ravel()) / (2 * h)
        return grad

    f_grad = _dense(der["grad_f"](x0, p)[1]).ravel()
    J = _dense(der["jac_g"](x0, p)[1])
    H = _dense(der["hess_lag"](x0, p, 1.0, lam))
    fd_grad = np.array([float(fg(x0 + h * np.eye(6)[i], p)[0] - fg(x0 - h * np.eye(6)[i], p)[0])
                        for i in range(6)]) / (2 * h)
    fd_J = np.column_stack([_dense(fg(x0 + h * np.eye(6)[i], p)[1]
                                   - fg(x0 - h * np.eye(6)[i], p)[1]).ravel()
                            for i in range(6)]) / (2 * h)
    step = 1e-4 * np.eye(6)
    H_fd = np.column_stack([(grad_lag(x0 + step[i]) - grad_lag(x0 - step[i])) / 2e-4
                            for i in range(6)])
    # central differences: O(h²) truncation plus O(eps/h) rounding, ~1e-9 at h = 1e-6
    np.testing.assert_allclose(f_grad, fd_grad, atol=1e-7)
    np.testing.assert_allclose(J, fd_J, atol=1e-7)
    # nested differences (outer step 1e-4): ~1e-5 from rounding of the inner ones
    np.testing.assert_allclose(np.triu(H), np.triu(H_fd), atol=1e-4)
    assert np.allclose(np.tril(H, -1), 0.0)        # the upper triangle only, as nlpsol wants


def test_stage_values_equal_the_nlps_f_and_g():
    nlp, terms = chain_terms(5)
    values = stage_values(terms, nlp["x"], nlp["p"])
    fg = ca.Function("fg", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
    rng = np.random.default_rng(5)
    for _ in range(3):
        x0, p = rng.uniform(-1, 1, 6), rng.uniform(-1, 1)
        (f_new, g_new), (f_ref, g_ref) = values(x0, p), fg(x0, p)
        # the same stage expressions summed in another grouping: rounding only
        assert float(f_new) == pytest.approx(float(f_ref), rel=1e-13, abs=1e-14)
        np.testing.assert_allclose(_dense(g_new).ravel(), _dense(g_ref).ravel(), atol=1e-14)
    der = stage_derivatives(terms, nlp["x"], nlp["p"])
    wrong = stage_values(terms[:1] + [StageTerm(terms[0].fn, np.array([[1, 5]]),
                                                np.array([[5]]), (nlp["p"],))],
                         nlp["x"], nlp["p"])
    check_same_nlp(der, fg, values)            # the right values pass the guard
    with pytest.raises(InvalidInputError, match="do not describe this NLP: f"):
        check_same_nlp(der, fg, wrong)         # the closing row replaced by another link


def test_chain_solved_both_ways_reaches_the_same_point():
    nlp, terms = chain_terms(40)
    args = {"lbg": np.zeros(41), "ubg": np.zeros(41)}
    ours = NLPSolver(nlp, expand=False, jit=False, stages=terms, **args)
    theirs = NLPSolver(nlp, expand=False, jit=False, **args)
    assert ours.strategy.stage_derivatives and not theirs.strategy.stage_derivatives
    x0 = np.full(41, 0.3)
    a, b = ours.solve(x0, p=0.3), theirs.solve(x0, p=0.3)
    assert a.success and b.success
    # both converge to IPOPT's tolerance 1e-8 from the same start, the same local optimum
    assert a.f == pytest.approx(b.f, rel=1e-8, abs=1e-10)
    np.testing.assert_allclose(a.x, b.x, atol=1e-6)


def test_puma_optimum_with_stage_derivatives_equals_casadi_ad():
    s = OCPSolver(puma_p2p(20), Collocation(3, "radau"), expand=False, jit=False)
    assert s.nlp.strategy.stage_derivatives
    assert s.nlp.options["ipopt"]["mumps_pivot_order"] == MUMPS_ORDERING
    ours, _ = s.solve_nlp()
    ref = NLPSolver(s._nlp, "ipopt", lbg=s.lbg, ubg=s.ubg, expand=True, jit=False)
    theirs = ref.solve(s._w0(), lbx=s.lbw, ubx=s.ubw, p=s.blocks[0].P_value)
    assert not ref.strategy.stage_derivatives and ref.expanded
    # the scale benchmark's optimum 0.03320609 at N >= 100; here N = 20, both to IPOPT's tol
    assert ours.f == pytest.approx(theirs.f, rel=1e-7)
    np.testing.assert_allclose(ours.x, theirs.x, atol=1e-5)


def test_small_problems_keep_the_expanded_path():
    s = OCPSolver(cartpole_rich(10), Collocation(3, "radau"))
    assert s.nlp.expanded and not s.nlp.strategy.stage_derivatives
    assert "mumps_pivot_order" not in s.nlp.options["ipopt"]
    assert "hess_lag" not in s.nlp.options


def test_terms_that_describe_another_nlp_are_refused():
    nlp, terms = chain_terms(5)
    wrong = nlp | {"f": nlp["f"] + nlp["x"][2]}
    with pytest.raises(InvalidInputError, match="do not describe this NLP: f"):
        NLPSolver(wrong, expand=False, jit=False, stages=terms, lbg=0, ubg=0)
    short = nlp | {"g": nlp["g"][:5]}
    with pytest.raises(InvalidInputError, match="row 5 belongs to 0"):
        check_terms(terms[:1], 6, 6)       # the closing row 5 has no term
    der = stage_derivatives(terms, nlp["x"], nlp["p"])
    with pytest.raises(DimensionError, match="expected 5 values of g"):
        check_same_nlp(der, ca.Function("fg", [nlp["x"], nlp["p"]], [short["f"], short["g"]]))


def test_term_shapes_and_indices_are_checked():
    nlp, terms = chain_terms(3)
    link = terms[0]
    with pytest.raises(DimensionError, match="expected var"):
        check_terms([StageTerm(link.fn, link.var[:, :1], link.rows, link.data), terms[1]], 4, 4)
    with pytest.raises(InvalidInputError, match="increase strictly"):
        check_terms([StageTerm(link.fn, link.var[:, ::-1], link.rows, link.data), terms[1]], 4, 4)
    with pytest.raises(InvalidInputError, match="exactly one"):
        check_terms([link, link, terms[1]], 4, 4)
    z = ca.MX.sym("z", 2)
    mx = ca.Function("m", [z], [z[0], ca.MX(0)])
    with pytest.raises(InvalidInputError, match="SX Function"):
        check_terms([StageTerm(mx, link.var, link.rows)], 4, 3)


@pytest.mark.skipif(jit.find_compiler() is None, reason="no C compiler")
def test_jit_compiles_the_stage_functions_only(monkeypatch):
    import solvers.nlp as nlp_module

    compiled_names: list[str] = []

    def record(fn, flags):
        compiled_names.append(fn.name())
        return jit.compile_function(fn, flags)

    def whole_nlp(*args, **kwargs):
        raise AssertionError("the whole NLP was compiled")

    monkeypatch.setattr(nlp_module, "compile_function", record)
    monkeypatch.setattr(nlp_module, "_compiled", whole_nlp)
    nlp, terms = chain_terms(40)
    args = {"lbg": np.zeros(41), "ubg": np.zeros(41), "stages": terms}
    compiled = NLPSolver(nlp, expand=False, jit=True, jit_flags=("-O0",), name="chain", **args)
    # the gradient, Jacobian and Hessian Functions of each of the two terms and the terms
    # themselves (f and g: ``stage_values``), nothing else
    assert sorted(compiled_names) == sorted([f"chain_term{t}_{d}" for t in (0, 1)
                                             for d in ("grad", "jac", "hess")]
                                            + ["link", "close"])
    assert compiled.jit and compiled.strategy.stage_derivatives
    assert compiled.options["no_nlp_grad"] and "no_nlp_grad" not in NLPSolver(
        nlp, expand=False, jit=False, **args).options      # the VM keeps CasADi's f and g
    vm = NLPSolver(nlp, expand=False, jit=False, **args)
    a, b = compiled.solve(np.full(41, 0.3), p=0.3), vm.solve(np.full(41, 0.3), p=0.3)
    # the same arithmetic compiled at -O0 (no reassociation): the same iterates to rounding
    assert a.iterations == b.iterations
    np.testing.assert_allclose(a.x, b.x, atol=1e-10)


def test_stage_parameters_per_node_are_read_per_instance():
    """An MPC-style block whose parameter w takes one value per node (``stage_parameters``):
    instance k must read column k of the parameter matrix."""
    block = Collocation(3, "radau").build(cartpole_rich(5), stage_parameters=["w"])
    x = ca.vertcat(block.w_int, block.w_last)
    nlp = {"x": x, "f": block.cost, "p": block.P,
           "g": ca.vertcat(block.g_first, block.g_mid, block.g_last)}
    der = stage_derivatives(block.stage_terms(), x, block.P)
    ref = ca.nlpsol("ref", "ipopt", nlp, {"ipopt.print_level": 0, "print_time": False})
    rng = np.random.default_rng(11)
    xv = block.w0 + 0.05 * rng.standard_normal(block.n_w)
    pv = block.P_value.copy()
    pv[-6:] = rng.uniform(0.1, 1.0, 6)        # w at the six nodes, all different
    lam = rng.standard_normal(int(nlp["g"].numel()))
    for key, name, args in (("grad_f", "nlp_grad_f", [xv, pv]), ("jac_g", "nlp_jac_g", [xv, pv]),
                            ("hess_lag", "nlp_hess_l", [xv, pv, 1.3, lam])):
        ours, theirs = der[key](*args), ref.get_function(name)(*args)
        ours = ours if isinstance(ours, (list, tuple)) else [ours]
        theirs = theirs if isinstance(theirs, (list, tuple)) else [theirs]
        for a, b in zip(ours, theirs):
            a, b = np.triu(_dense(a)) if key == "hess_lag" else _dense(a), \
                np.triu(_dense(b)) if key == "hess_lag" else _dense(b)
            # the same SX expressions differentiated in two orders: equal to rounding
            np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-10 * max(1.0, np.abs(b).max()))


def test_a_callable_without_terms_keeps_casadis_derivatives():
    nlp, _ = chain_terms(10)
    s = NLPSolver(nlp, expand=False, jit=False, stages=lambda: None, lbg=0, ubg=0)
    assert not s.strategy.stage_derivatives and "no stage terms" in s.strategy.reason
    assert "hess_lag" not in s.options
    ref = NLPSolver(nlp, expand=False, jit=False, lbg=0, ubg=0)
    # the same NLP built the same way: the same iterates
    np.testing.assert_allclose(s.solve(np.full(11, 0.3), p=0.3).x,
                               ref.solve(np.full(11, 0.3), p=0.3).x, atol=1e-12)


def mapped_chain(n: int, depth: int = 30) -> tuple[dict, list[StageTerm]]:
    """A chain NLP whose n links are one SX Function mapped over the horizon (as a
    transcription builds it), with its stage terms: link k couples x_k and x_{k+1},
    r_k = x_{k+1} - x_k - 0.01 s(x_k), c_k = (x_k - p)^4 + sin(x_k x_{k+1}), s the ``depth``-fold
    nest t -> sin(t) + p t (about 3 SX instructions a level)."""
    z, q = ca.SX.sym("z", 2), ca.SX.sym("q")
    t = z[0]
    for _ in range(depth):
        t = ca.sin(t) + q * t
    link = ca.Function("link", [z, q], [z[1] - z[0] - 0.01 * t,
                                        (z[0] - q) ** 4 + ca.sin(z[0] * z[1])])
    x, p = ca.MX.sym("x", n + 1), ca.MX.sym("p")
    r, c = link.map(n)(ca.horzcat(x[:n], x[1:]).T, p)
    terms = [StageTerm(link, np.arange(n)[:, None] + np.arange(2), np.arange(n)[:, None], (p,))]
    return {"x": x, "p": p, "f": ca.sum2(c), "g": ca.vec(r)}, terms


def test_stage_terms_jit_from_fifty_repeated_stages(monkeypatch):
    """The automatic JIT rule with stage terms: from STAGE_JIT_MIN_REPEAT repeated stages (the
    whole NLP's rule waits for JIT_MIN_REPEAT); never for an expanded NLP; the VM with a
    notice when no compiler is found."""
    from solvers import strategy

    monkeypatch.delenv("OCP_JIT", raising=False)
    monkeypatch.setattr(strategy, "jit_available", lambda: True)
    depth = 400                                  # ~1,200 instructions a stage
    below, _ = mapped_chain(strategy.STAGE_JIT_MIN_REPEAT - 5, depth)
    above, _ = mapped_chain(strategy.STAGE_JIT_MIN_REPEAT + 5, depth)
    for nlp in (below, above):
        assert nlp_size(nlp) > strategy.EXPAND_LIMIT          # both stay MX
    assert not strategy.choose(below, None, None, stages=True).jit
    chosen = strategy.choose(above, None, None, stages=True)
    assert chosen.jit and chosen.stage_derivatives and not chosen.expand
    assert f">= {strategy.STAGE_JIT_MIN_REPEAT} times" in chosen.reason
    # without stage terms, or expanded, the whole NLP would be compiled: the old threshold
    assert not strategy.choose(above, None, None, stages=False).jit
    assert not strategy.choose(above, True, None, stages=True).jit
    monkeypatch.setattr(strategy, "jit_available", lambda: False)
    fallback = strategy.choose(above, None, None, stages=True)
    assert not fallback.jit and "no C compiler" in fallback.reason


def nlp_size(nlp: dict) -> int:
    from solvers.strategy import expanded_size

    return expanded_size(ca.Function("fg", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]]))


@pytest.mark.skipif(jit.find_compiler() is None, reason="no C compiler")
def test_automatic_stage_jit_and_its_fallback_give_the_same_solution(monkeypatch):
    """Stage JIT chosen by the rule (compiled stage Functions) and the VM fallback when no
    compiler is found (forced by monkeypatching) solve to the same point."""
    from solvers import strategy

    monkeypatch.delenv("OCP_JIT", raising=False)
    nlp, terms = mapped_chain(600)
    args = {"lbg": np.zeros(600), "ubg": np.zeros(600), "stages": terms}
    compiled = NLPSolver(nlp, name="chain_auto", **args)
    assert compiled.jit and compiled.strategy.stage_derivatives
    monkeypatch.setattr(strategy, "jit_available", lambda: False)
    vm = NLPSolver(nlp, name="chain_auto", **args)
    assert not vm.jit and vm.strategy.stage_derivatives
    x0 = np.full(601, 0.3)
    a, b = compiled.solve(x0, lbx=np.r_[0.3, np.full(600, -np.inf)],
                          ubx=np.r_[0.3, np.full(600, np.inf)], p=0.3), \
        vm.solve(x0, lbx=np.r_[0.3, np.full(600, -np.inf)],
                 ubx=np.r_[0.3, np.full(600, np.inf)], p=0.3)
    # the same arithmetic at -O0 (no reassociation) and in the VM: the same iterates
    assert a.success and b.success and a.iterations == b.iterations
    np.testing.assert_allclose(a.x, b.x, atol=1e-10)
    # the solution satisfies the chain's own recursion (independent numpy evaluation)
    s = a.x[:-1]
    for _ in range(30):
        s = np.sin(s) + 0.3 * s
    np.testing.assert_allclose(a.x[1:] - a.x[:-1] - 0.01 * s, 0.0, atol=1e-8)


@pytest.mark.skipif(jit.find_compiler() is None, reason="no C compiler")
def test_stage_jit_below_the_whole_nlp_threshold_is_capped_by_compile_size(monkeypatch):
    """Below JIT_MIN_REPEAT the stage rule compiles only derivative Functions of at most
    STAGE_JIT_MAX_SIZE instructions together; over it they stay in the VM (reason says so),
    with the same solution; an explicit jit=True is never capped."""
    import solvers.nlp as nlp_module
    from solvers import strategy

    monkeypatch.delenv("OCP_JIT", raising=False)
    nlp, terms = mapped_chain(600)
    args = {"lbg": np.zeros(600), "ubg": np.zeros(600), "stages": terms}
    assert NLPSolver(nlp, name="chain_cap", **args).strategy.jit_limit == \
        strategy.STAGE_JIT_MAX_SIZE
    monkeypatch.setattr(strategy, "STAGE_JIT_MAX_SIZE", 10)
    compiled_names: list[str] = []
    real = nlp_module.compile_function
    monkeypatch.setattr(nlp_module, "compile_function",
                        lambda fn, flags: compiled_names.append(fn.name()) or real(fn, flags))
    capped = NLPSolver(nlp, name="chain_cap", **args)
    assert not capped.jit and not compiled_names and capped.strategy.stage_derivatives
    assert "over 10 SX instructions" in capped.strategy.reason
    forced = NLPSolver(nlp, name="chain_cap", jit=True, jit_flags=("-O0",), **args)
    assert forced.jit and compiled_names and forced.strategy.jit_limit is None
    bounds = {"lbx": np.r_[0.3, np.full(600, -np.inf)], "ubx": np.r_[0.3, np.full(600, np.inf)],
              "p": 0.3}
    a, b = capped.solve(np.full(601, 0.3), **bounds), forced.solve(np.full(601, 0.3), **bounds)
    # the VM and the code compiled at -O0 (no reassociation): the same iterates
    assert a.iterations == b.iterations
    np.testing.assert_allclose(a.x, b.x, atol=1e-10)
