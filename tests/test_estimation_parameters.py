"""Parameter estimation by multiple shooting: a mass and a friction coefficient recovered
from noisy position data within the 95 % intervals, interval widths against a Monte-Carlo
over noise seeds, and the same estimate as scipy.optimize.least_squares (single shooting,
written independently)."""

import casadi as ca
import numpy as np
import pytest
import scipy.optimize

from models import Model
from ocp.errors import DimensionError, InvalidInputError, UnknownNameError
from ocp.estimation import Measurement, fit_parameters

DT, K, SIGMA = 0.05, 201, 1e-3
TRUE = {"m": 1.3, "c": 0.8}
K_SPRING = 4.0


def msd() -> Model:
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 3)
    m, c, k = p[0], p[1], p[2]
    return Model.from_expressions("msd", x, u, ca.vertcat(x[1], (u - c * x[1] - k * x[0]) / m),
                                  p, param_names=["m", "c", "k"],
                                  p_nominal=[1.0, 0.5, K_SPRING])


def rk4(x, u, m, c, h=DT, substeps=4):
    """Classical RK4 in numpy of the mass-spring-damper, u held."""
    def f(z):
        return np.array([z[1], (u - c * z[1] - K_SPRING * z[0]) / m])
    s = h / substeps
    for _ in range(substeps):
        k1 = f(x)
        k2 = f(x + s / 2 * k1)
        k3 = f(x + s / 2 * k2)
        k4 = f(x + s * k3)
        x = x + s / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def experiment():
    t = DT * np.arange(K)
    U = (np.sin(1.3 * t) + 0.5 * np.sin(3.7 * t))[:-1, None]
    X = [np.array([0.1, 0.0])]
    for k in range(K - 1):
        X.append(rk4(X[-1], U[k, 0], TRUE["m"], TRUE["c"]))
    return t, np.array(X), U


def noisy(X, seed):
    return X[:, :1] + SIGMA * np.random.default_rng(seed).standard_normal((K, 1))


def test_recovers_mass_and_friction_within_interval_and_matches_monte_carlo():
    model = msd()
    meas = Measurement(model, ["x0"], R=SIGMA ** 2)
    t, X, U = experiment()
    fits = [fit_parameters(model, t, noisy(X, seed), U, free=["m", "c"], measurement=meas)
            for seed in range(40)]
    truth = np.array([TRUE["m"], TRUE["c"]])
    inside = np.array([(f.interval[:, 0] <= truth) & (truth <= f.interval[:, 1]) for f in fits])
    # 95 % intervals: of 40 fits about 38 cover the truth; binomial(40, 0.95) >= 34 with
    # probability > 0.99
    assert np.all(inside.sum(axis=0) >= 34), inside.sum(axis=0)
    assert np.all(inside[0])                     # the first seed's fit, as a single check
    mc_std = np.std([f.values for f in fits], axis=0, ddof=1)
    predicted = np.mean([f.std for f in fits], axis=0)
    # the sample std of 40 draws has a relative spread of ~11 %: agreement within a factor
    # 1.4 (over 3 spreads) is what the covariance must give
    ratio = mc_std / predicted
    assert np.all(ratio > 1 / 1.4) and np.all(ratio < 1.4), ratio
    # weighted residuals of the right noise level: σ̂² ≈ 1 (chi-square of 197 dof, ±20 %)
    assert 0.8 < fits[0].sigma2 < 1.2


def test_same_estimate_as_scipy_least_squares():
    model = msd()
    meas = Measurement(model, ["x0"], R=SIGMA ** 2)
    t, X, U = experiment()
    Y = noisy(X, 123)
    fit = fit_parameters(model, t, Y, U, free=["m", "c"], measurement=meas)

    def residuals(z):
        xs = [z[:2]]
        for k in range(K - 1):
            xs.append(rk4(xs[-1], U[k, 0], z[2], z[3]))
        return (Y[:, 0] - np.array(xs)[:, 0]) / SIGMA

    sol = scipy.optimize.least_squares(residuals, [0.0, 0.0, 1.0, 0.5], xtol=1e-14,
                                       ftol=1e-14, gtol=1e-14)
    # two solvers of the same least-squares problem, each converged to ~1e-10 relative
    np.testing.assert_allclose(fit.values, sol.x[2:], rtol=1e-7)
    np.testing.assert_allclose(fit.states[0][0], sol.x[:2], atol=1e-8)
    # scipy's Gauss-Newton covariance (JᵀJ)⁻¹ of the single-shooting problem is the same
    cov = np.linalg.inv(sol.jac.T @ sol.jac)[2:, 2:]
    np.testing.assert_allclose(fit.covariance, cov, rtol=1e-4)


def test_two_experiments_full_state_and_scaled_covariance():
    model = msd()
    t, X, U = experiment()
    rng = np.random.default_rng(5)
    Y1 = X + 1e-3 * rng.standard_normal(X.shape)
    Y2 = X[:100] + 1e-3 * rng.standard_normal((100, 2))
    fit = fit_parameters(model, [t, t[:100]], [Y1, Y2], [U, U[:99]], free=["m", "c"],
                         scale_covariance=True)
    # R = I is wrong by 1e6 here: the scaled covariance carries σ̂² ≈ 1e-6
    assert fit.sigma2 == pytest.approx(1e-6, rel=0.2)
    assert np.all(np.abs(fit.values - [TRUE["m"], TRUE["c"]]) < 4 * fit.std)
    assert fit.model.p_nominal[0] == pytest.approx(fit.values[0])
    assert len(fit.states) == 2 and fit.states[1].shape == (100, 2)


def test_fit_input_checks():
    model = msd()
    t, X, U = experiment()
    with pytest.raises(UnknownNameError):
        fit_parameters(model, t, X, U, free=["mass"])
    with pytest.raises(DimensionError):
        fit_parameters(model, t, X[:, :1], U, free=["m"])
    with pytest.raises(InvalidInputError, match="increasing"):
        fit_parameters(model, t[::-1], X, U, free=["m"])
    with pytest.raises(InvalidInputError, match="confidence"):
        fit_parameters(model, t, X, U, free=["m"], confidence=1.5)
