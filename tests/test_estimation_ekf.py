"""EKF: the textbook Kalman filter on a linear system, the steady-state gain of the discrete
algebraic Riccati equation (scipy), a nonlinear pendulum, and input checks."""

import casadi as ca
import numpy as np
import pytest
import scipy.linalg

from models import Model
from ocp.errors import DimensionError, InvalidInputError, NonFiniteError
from ocp.estimation import EKF, Measurement

DT = 0.1
A_C = np.array([[0.0, 1.0, 0.0], [-2.0, -0.3, 1.0], [0.0, 0.0, -0.5]])
B_C = np.array([[0.0], [1.0], [0.5]])
H = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
Q = np.diag([1e-3, 2e-3, 5e-4])
R = np.array([[0.04, 0.01], [0.01, 0.09]])


def linear_model() -> Model:
    x, u = ca.SX.sym("x", 3), ca.SX.sym("u", 1)
    return Model.from_expressions("lin3", x, u, ca.DM(A_C) @ x + ca.DM(B_C) @ u)


def rk4_matrices(h: float) -> tuple[np.ndarray, np.ndarray]:
    """One RK4 step of xdot = A x + B u (u held) is x+ = Ad x + Bd u with the degree-4 Taylor
    polynomials of exp(A h) and of its integral (written here from the RK4 stages' algebra)."""
    M = A_C * h
    I3 = np.eye(3)
    Ad = I3 + M + M @ M / 2 + M @ M @ M / 6 + M @ M @ M @ M / 24
    Bd = h * (I3 + M / 2 + M @ M / 6 + M @ M @ M / 24) @ B_C
    return Ad, Bd


def textbook_kf(y, u, x0, P0, Ad, Bd):
    """Kalman filter, prior (x0, P0) at t0, first correction at t0 (Simon 2006, eq. 5.19)."""
    x, P = x0.copy(), P0.copy()
    xs, Ps, Ks = [], [], []
    for k in range(len(y)):
        if k:
            x = Ad @ x + Bd @ u[k - 1]
            P = Ad @ P @ Ad.T + Q
        K = P @ H.T @ np.linalg.inv(H @ P @ H.T + R)
        x = x + K @ (y[k] - H @ x)
        P = (np.eye(3) - K @ H) @ P
        xs.append(x.copy())
        Ps.append(P.copy())
        Ks.append(K)
    return np.array(xs), np.array(Ps), Ks


def simulate(n, seed=1):
    rng = np.random.default_rng(seed)
    Ad, Bd = rk4_matrices(DT)
    x = np.array([1.0, 0.0, -0.5])
    u = np.sin(0.3 * np.arange(n))[:, None]
    ys = []
    for k in range(n):
        ys.append(H @ x + rng.multivariate_normal(np.zeros(2), R))
        x = Ad @ x + Bd @ u[k] + rng.multivariate_normal(np.zeros(3), Q)
    return np.array(ys), u


def test_linear_ekf_equals_textbook_kalman_filter():
    model = linear_model()
    meas = Measurement(model, lambda x, u, p: ca.DM(H) @ x, R=R)
    x0, P0 = np.zeros(3), np.diag([1.0, 0.5, 0.2])
    ekf = EKF(model, meas, Q, DT, x0, P0)
    y, u = simulate(60)
    xs_ref, Ps_ref, _ = textbook_kf(y, u, x0, P0, *rk4_matrices(DT))
    for k in range(len(y)):
        x_hat, P = ekf.update(y[k], u[k - 1] if k else u[0], k * DT)
        # identical algebra (Joseph vs short form, solve vs inverse): rounding only
        np.testing.assert_allclose(x_hat, xs_ref[k], rtol=0, atol=1e-10)
        np.testing.assert_allclose(P, Ps_ref[k], rtol=0, atol=1e-10)


def test_steady_state_gain_equals_dare():
    model = linear_model()
    meas = Measurement(model, lambda x, u, p: ca.DM(H) @ x, R=R)
    ekf = EKF(model, meas, Q, DT, np.zeros(3), np.eye(3))
    for k in range(400):
        ekf.update(np.zeros(2), [0.0], k * DT)
    Ad, _ = rk4_matrices(DT)
    P_pred = scipy.linalg.solve_discrete_are(Ad.T, H.T, Q, R)   # filter Riccati, prior
    K_inf = P_pred @ H.T @ np.linalg.inv(H @ P_pred @ H.T + R)
    # the Riccati iteration converges geometrically; after 400 steps it is at rounding level
    np.testing.assert_allclose(ekf.gain, K_inf, rtol=0, atol=1e-8)


def pendulum() -> Model:
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 1)
    return Model.from_expressions("pendulum", x, u,
                                  ca.vertcat(x[1], -9.81 * ca.sin(x[0]) - 0.2 * x[1] + u))


def test_nonlinear_pendulum_tracks_truth_within_its_covariance():
    model = pendulum()
    meas = Measurement(model, lambda x, u, p: ca.vertcat(ca.sin(x[0])), R=1e-4)
    dt = 0.02
    F = model.discretize(dt, "rk4", 4)
    rng = np.random.default_rng(3)
    x = np.array([1.0, 0.0])
    ekf = EKF(model, meas, Q=[1e-8, 1e-6], dt=dt, x0=[0.6, 0.3], P0=[0.2, 0.2], substeps=4)
    errs = []
    for k in range(400):
        y = np.sin(x[:1]) + 1e-2 * rng.standard_normal(1)
        x_hat, P = ekf.update(y, [0.0], k * dt)
        if k >= 200:
            errs.append((x - x_hat) / np.sqrt(np.diag(P)))
        x = np.array(F(x, 0.0, ca.DM()).full()).reshape(-1) \
            + rng.normal(0.0, [1e-4, 1e-3])
    z = np.array(errs)
    # normalised errors of a consistent filter have unit variance; 200 correlated samples
    # give a spread of the estimated variance of a few tens of percent: accept 0.2 .. 3
    var = np.mean(z ** 2, axis=0)
    assert np.all(var > 0.2) and np.all(var < 3.0), var


def test_dropped_sample_predicts_only_and_input_errors():
    model = linear_model()
    meas = Measurement(model, lambda x, u, p: ca.DM(H) @ x, R=R)
    ekf = EKF(model, meas, Q, DT, np.ones(3), np.eye(3))
    Ad, Bd = rk4_matrices(DT)
    x_hat, P = ekf.update(None, [2.0], DT)
    np.testing.assert_allclose(x_hat, Ad @ np.ones(3) + Bd @ [2.0], atol=1e-12)
    np.testing.assert_allclose(P, Ad @ Ad.T + Q, atol=1e-12)
    with pytest.raises(InvalidInputError, match="whole number of periods"):
        ekf.update(np.zeros(2), [0.0], 1.5 * DT)
    with pytest.raises(DimensionError):
        ekf.update(np.zeros(3), [0.0], 2 * DT)
    with pytest.raises(NonFiniteError):
        ekf.update([np.nan, 0.0], [0.0], 2 * DT)
    with pytest.raises(InvalidInputError, match="positive definite"):
        EKF(model, meas, -np.eye(3), DT, np.zeros(3), np.eye(3))
    with pytest.raises(InvalidInputError, match="symmetric"):
        Measurement(model, None, R=[[1.0, 0.5, 0], [0, 1.0, 0], [0, 0, 1.0]])
    ekf.reset()
    np.testing.assert_array_equal(ekf.x_hat, np.ones(3))
    assert ekf.t == 0.0 and ekf.gain is None
