"""models.integrators and models.tableaus against closed-form solutions and scipy.

References: closed-form solutions of ODEs and of a DAE, the Padé stability functions of the
collocation methods (Hairer & Wanner, Solving ODEs II, IV.3 and IV.5), the exact energy growth
factor of explicit Euler on a harmonic oscillator, and scipy's Radau on a stiff problem.
"""

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from models import Model, SimulationError, simulate
from models.errors import InvalidInputError, UnknownNameError
from models.integrators import (
    cvodes,
    explicit_rk_step,
    idas,
    implicit_rk_equations,
    implicit_rk_step,
    implicit_step_function,
    semi_implicit_euler_step,
)
from models.tableaus import EXPLICIT_TABLEAUS, IMPLICIT_TABLEAUS, TABLEAUS, tableau

NO_U = ca.DM(0, 1)


@pytest.fixture(scope="module")
def growth() -> Model:
    """ẏ = y cos τ, τ̇ = 1: y(t) = y0 exp(sin t), a non-autonomous ODE made autonomous."""
    x = ca.SX.sym("x", 2)
    return Model.from_expressions("growth-sin", x, ca.SX.sym("u", 0),
                                  ca.vertcat(x[0] * ca.cos(x[1]), 1))


def _end_error(model: Model, method: str, n: int, t_end: float = 3.0) -> float:
    step = model.discretize(t_end / n, method)
    x = ca.DM([1.0, 0.0])
    for _ in range(n):
        x = step(x, NO_U, ca.DM(0, 1))
    return abs(float(x[0]) - np.exp(np.sin(t_end)))


@pytest.mark.parametrize("name", sorted(TABLEAUS))
def test_observed_order_matches_nominal(growth, name):
    tab = TABLEAUS[name]
    # step counts in each method's asymptotic range, with end errors well above round-off
    # (>= 1e-12); the observed order log2(e(N) / e(2N)) must be within 0.3 of the nominal one
    n = 160 if tab.explicit else {1: 40, 2: 40, 3: 20, 4: 20}.get(tab.order, 10)
    order = np.log2(_end_error(growth, name, n) / _end_error(growth, name, 2 * n))
    assert abs(order - tab.order) <= 0.3, (name, order)


def test_tableaus_are_consistent():
    for tab in TABLEAUS.values():
        a = np.array(tab.A)
        assert np.isclose(sum(tab.b), 1.0, atol=1e-14)          # order >= 1 condition
        np.testing.assert_allclose(a.sum(axis=1), tab.c, atol=1e-14)  # row-sum condition
        assert tab.explicit == bool(np.allclose(np.triu(a), 0.0))
    assert set(EXPLICIT_TABLEAUS) == {"euler", "midpoint", "heun", "rk3", "rk4", "rk38"}
    assert set(IMPLICIT_TABLEAUS) == ({f"gauss{s}" for s in (1, 2, 3, 4)}
                                      | {f"radau{s}" for s in (1, 2, 3)})
    with pytest.raises(UnknownNameError):
        tableau("rk5")


@pytest.mark.parametrize("name, stability", [
    ("gauss1", lambda z: (1 + z / 2) / (1 - z / 2)),
    ("gauss2", lambda z: (1 + z / 2 + z**2 / 12) / (1 - z / 2 + z**2 / 12)),
    ("radau1", lambda z: 1 / (1 - z)),
    ("radau2", lambda z: (1 + z / 3) / (1 - 2 * z / 3 + z**2 / 6)),
])
def test_implicit_equations_reproduce_pade_stability(name, stability):
    # ẋ = λ x: the stage equations are linear in K; one step multiplies x by R(hλ)
    lam, h, x0 = -3.0, 0.4, 1.7
    x = ca.SX.sym("x")
    eq = implicit_rk_equations(lambda xs, us, ps: lam * xs, x, ca.SX(0, 1), ca.SX(0, 1), h, name)
    jac = ca.jacobian(eq.residual, eq.stages)
    k = -ca.solve(jac, ca.substitute(eq.residual, eq.stages, ca.DM.zeros(eq.stages.shape)))
    x_next = ca.Function("x_next", [x], [ca.substitute(eq.x_next, eq.stages, k)])
    assert float(x_next(x0)) == pytest.approx(stability(h * lam) * x0, rel=1e-13)  # exact


def test_gauss4_nodes_and_weights_are_numpys_gauss_legendre_rule():
    # numpy.polynomial.legendre.leggauss: the 4-point rule on [-1, 1], mapped to [0, 1]
    nodes, weights = np.polynomial.legendre.leggauss(4)
    tab = tableau("gauss4")
    np.testing.assert_allclose(tab.c, (nodes + 1) / 2, atol=1e-14)    # round-off only
    np.testing.assert_allclose(tab.b, weights / 2, atol=1e-14)
    assert tab.order == 8 and tab.stages == 4 and not tab.explicit


def _linear_step_matrix(a: np.ndarray, h: float, name: str) -> np.ndarray:
    """The matrix M of one implicit RK step x⁺ = M x on ẋ = a x (stages solved exactly)."""
    x = ca.SX.sym("x", a.shape[0])
    eq = implicit_rk_equations(lambda xs, us, ps: ca.mtimes(ca.DM(a), xs), x, ca.SX(0, 1),
                               ca.SX(0, 1), h, name)
    jac = ca.jacobian(eq.residual, eq.stages)
    k = -ca.solve(jac, ca.substitute(eq.residual, eq.stages, ca.DM.zeros(eq.stages.shape)))
    return np.array(ca.evalf(ca.jacobian(ca.substitute(eq.x_next, eq.stages, k), x)))


def test_gauss4_is_of_order_8_on_a_linear_ode_against_expm():
    from scipy.linalg import expm

    # damped oscillator over 4 s: the global error against scipy's matrix exponential falls
    # by 2^8 per halving of h (observed 7.9 and 8.0 at 4 -> 8 -> 16 steps; errors 6e-5 to 1e-9,
    # far above round-off), so the observed order must be within 0.2 of 8
    a, t_end, x0 = np.array([[0.0, 1.0], [-4.0, -0.3]]), 4.0, np.array([1.0, 0.0])
    exact = expm(t_end * a) @ x0
    errors = [np.linalg.norm(np.linalg.matrix_power(_linear_step_matrix(a, t_end / n, "gauss4"),
                                                    n) @ x0 - exact) for n in (4, 8, 16)]
    observed = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(observed, 8.0, atol=0.2)


def test_explicit_quadrature_matches_integral():
    # ∫_0^h x dt for ẋ = -x, x(0) = 1: 1 - e^{-h}; rk4 local error O(h^5)
    x, h = ca.SX.sym("x"), 0.1
    step = explicit_rk_step(lambda xs, us, ps: -xs, x, ca.SX(0, 1), ca.SX(0, 1), h, "rk4",
                            substeps=2, quad=lambda xs, us, ps, ts: xs)
    fn = ca.Function("q", [x], [step.x_next, step.quad])
    x_next, q = (float(v) for v in fn(1.0))
    assert x_next == pytest.approx(np.exp(-h), abs=1e-8)       # ~ (h/2)^5 / 120 * 2
    assert q == pytest.approx(1 - np.exp(-h), abs=1e-8)
    assert len(step.states) == 3
    # the quadrature sees the stage times: ∫_1^{1+h} t^2 dt, exact for Simpson-like rk4
    t_q = explicit_rk_step(lambda xs, us, ps: 0 * xs, x, ca.SX(0, 1), ca.SX(0, 1), h, "rk4",
                           quad=lambda xs, us, ps, ts: ts**2, t=1.0).quad
    assert float(ca.evalf(t_q)) == pytest.approx(((1 + h) ** 3 - 1) / 3, rel=1e-14)


def test_implicit_on_stiff_robertson_matches_scipy_radau():
    y = ca.SX.sym("y", 3)
    rhs = ca.vertcat(-0.04 * y[0] + 1e4 * y[1] * y[2],
                     0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] ** 2, 3e7 * y[1] ** 2)
    model = Model.from_expressions("robertson", y, ca.SX.sym("u", 0), rhs)
    fn = ca.Function("f", [y], [rhs])
    ref = solve_ivp(lambda t, v: np.array(fn(v)).ravel(), (0.0, 40.0), [1.0, 0.0, 0.0],
                    method="Radau", rtol=1e-10, atol=1e-14)
    grid = np.concatenate([[0.0], np.geomspace(1e-6, 40.0, 200)])
    for method, tol in (("radau3", 1e-8), ("rk4", None)):
        step = model.discretize(None, method)
        v = ca.DM([1.0, 0.0, 0.0])
        for h in np.diff(grid):
            v = step(v, NO_U, NO_U, h)
        end = np.array(v).ravel()
        if tol is None:   # explicit RK4 is unstable at these steps: the test can tell
            assert not np.all(np.abs(end - ref.y[:, -1]) < 1e-3 * np.abs(ref.y[:, -1]))
        else:
            # radau3 (order 5, L-stable) on 200 geometric steps: 3e-9 relative at 100 steps,
            # ~3e-10 at 200; scipy's reference to 1e-10
            np.testing.assert_allclose(end, ref.y[:, -1], rtol=tol)


def test_implicit_step_function_and_symbolic_step():
    f = lambda x, u, p: -p * x  # noqa: E731
    fn = implicit_step_function(f, 1, 0, 1, "gauss2", substeps=4)
    z = -2.0 * 0.25
    r = (1 + z / 2 + z**2 / 12) / (1 - z / 2 + z**2 / 12)
    assert float(fn(1.0, NO_U, 2.0, 1.0)) == pytest.approx(r**4, rel=1e-11)   # Newton to 1e-12
    xm = ca.MX.sym("x")
    out = ca.Function("g", [xm], [implicit_rk_step(f, xm, ca.DM(0, 1), 2.0, 1.0, "gauss2", 4)])
    assert float(out(1.0)) == pytest.approx(r**4, rel=1e-11)
    with pytest.raises(InvalidInputError):
        implicit_rk_step(f, ca.SX.sym("x"), ca.DM(0, 1), 2.0, 1.0)


def _oscillator_energy(method: str, h: float, n: int, omega: float = 1.0) -> np.ndarray:
    x = ca.SX.sym("x", 2)
    model = Model.from_expressions("harmonic", x, ca.SX.sym("u", 0),
                                   ca.vertcat(x[1], -omega**2 * x[0]), meta={"n_q": 1})
    step = model.discretize(h, method)
    run = step.mapaccum(n)
    xs = np.array(run(ca.DM([1.0, 0.0]), ca.DM.zeros(0, n), ca.DM.zeros(0, n)))
    return 0.5 * (xs[1] ** 2 + omega**2 * xs[0] ** 2)


def test_symplectic_euler_energy_bounded_explicit_euler_grows():
    h, n = 0.01, 10_000
    e0 = 0.5
    sym = _oscillator_energy("semi_implicit_euler", h, n)
    # symplectic Euler conserves H - (h ω^2 / 2) q v exactly, so |E - E0| / E0 <= h ω (O(h))
    assert np.max(np.abs(sym - e0)) / e0 <= h
    assert np.max(np.abs(sym - e0)) / e0 > 0.1 * h        # and it is O(h), not exact
    expl = _oscillator_energy("euler", h, n)
    # explicit Euler multiplies the energy by exactly (1 + h^2 ω^2) per step
    assert expl[-1] == pytest.approx(e0 * (1 + h**2) ** n, rel=1e-9)


def test_semi_implicit_euler_step_uses_new_velocity():
    x = ca.SX.sym("x", 2)
    out = semi_implicit_euler_step(lambda xs, us, ps: ca.vertcat(xs[1], -xs[0]), x,
                                   ca.SX(0, 1), ca.SX(0, 1), 0.1, 1)
    q, v = (float(c) for c in ca.evalf(ca.substitute(out, x, ca.DM([1.0, 0.0]))).nz)
    assert v == pytest.approx(-0.1)          # v + h * (-q)
    assert q == pytest.approx(1.0 - 0.01)    # q + h * v⁺
    with pytest.raises(InvalidInputError):
        semi_implicit_euler_step(lambda *a: a[0], x, ca.SX(0, 1), ca.SX(0, 1), 0.1, 2)
    # without meta['n_q'] an even state splits in halves (q, v); an odd one is refused
    halves = Model.from_expressions("no-nq", x, ca.SX.sym("u", 0), ca.vertcat(x[1], -x[0]))
    step = halves.discretize(0.1, "semi_implicit_euler")
    np.testing.assert_allclose(np.array(step([1.0, 0.0], [], []).full()).ravel(),
                               [0.99, -0.1], rtol=0, atol=1e-15)   # the same two lines
    x3 = ca.SX.sym("x", 3)
    odd = Model.from_expressions("odd", x3, ca.SX.sym("u", 0), x3)
    with pytest.raises(InvalidInputError, match="n_q"):
        odd.discretize(0.1, "semi_implicit_euler")
    assert odd.discretize(0.1, "semi_implicit_euler", n_q=1) is not None


def test_idas_index1_dae_closed_form():
    # ẋ = -z, 0 = z - x^2: x = x0 / (1 + x0 t), z = x^2; z0 guess inconsistent on purpose
    x, z = ca.SX.sym("x"), ca.SX.sym("z")
    grid = [0.5, 1.0, 2.0]
    integ = idas("dae-test", {"x": x, "z": z, "ode": -z, "alg": z - x**2}, grid,
                 rtol=1e-10, atol=1e-12)
    res = integ(x0=2.0, z0=0.0)
    t = np.array(grid)
    exact = 2.0 / (1 + 2.0 * t)
    np.testing.assert_allclose(np.array(res["xf"]).ravel(), exact, rtol=1e-8)   # tol 1e-10
    np.testing.assert_allclose(np.array(res["zf"]).ravel(), exact**2, rtol=1e-8)
    with pytest.raises(InvalidInputError):
        idas("bad", {"x": x, "ode": -x})
    with pytest.raises(InvalidInputError):
        cvodes("bad", {"x": x, "z": z, "ode": -z, "alg": z - x})


def test_cvodes_failure_is_a_simulation_error():
    x = ca.SX.sym("x")
    integ = cvodes("blow-up", {"x": x, "ode": x**2}, 2.0, max_num_steps=1000)
    with pytest.raises(SimulationError):
        integ(x0=1.0)          # x = 1 / (1 - t) blows up at t = 1
    model = Model.from_expressions("blow-up", x, ca.SX.sym("u", 0), x**2)
    with pytest.raises(SimulationError):
        model.discretize(2.0, "cvodes")(1.0, NO_U, NO_U)
    with pytest.raises(SimulationError):
        simulate(model, [1.0], [0.0, 2.0])


@pytest.mark.parametrize("method", ["rk4", "euler", "radau2", "gauss1", "cvodes",
                                    "semi_implicit_euler"])
def test_hyphenated_model_name_discretizes_and_simulates(method):
    # CasADi refuses Function names like "bryson-denham": every name goes through
    # casadi_identifier. x'' = u from rest with u = 1: x(t) = t^2 / 2
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    model = Model.from_expressions("bryson-denham", x, u, ca.vertcat(x[1], u), meta={"n_q": 1})
    step = model.discretize(0.1, method)
    free = model.discretize(None, method)
    a = np.array(step([0.0, 0.0], 1.0, NO_U)).ravel()
    b = np.array(free([0.0, 0.0], 1.0, NO_U, 0.1)).ravel()
    np.testing.assert_allclose(a, b, rtol=1e-12)
    # every method but the first-order ones is exact on this quadratic; those are O(h)
    tol = 0.02 if method in ("euler", "semi_implicit_euler") else 1e-9
    np.testing.assert_allclose(a, [0.005, 0.1], atol=tol)
    sim = simulate(model, [0.0, 0.0], [0.0, 0.1], [[1.0]])
    np.testing.assert_allclose(sim.x[-1], [0.005, 0.1], atol=1e-9)   # CVODES at 1e-10
