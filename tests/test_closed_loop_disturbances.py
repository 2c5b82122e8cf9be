"""``closed_loop``'s input disturbance, process noise and measurement noise, checked against the
closed-form discrete propagation of a scalar linear plant (exact zero-order-hold discretisation
by scipy's matrix exponential), not against the loop's own code.

Plant ẋ = a x + u, controller u = -k x_measured, period h: with Φ = e^{a h} and
Γ = (e^{a h} - 1) / a, the sampled plant is x⁺ = Φ x + Γ (u + d) (+ w): exact for a held input.
The loop integrates the plant with CVODES at 1e-10, so the two agree to ~1e-9.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.linalg import expm

from models import Model
from ocp import closed_loop

A, K, H = -0.5, 2.0, 0.1
PHI = float(expm(np.array([[A * H]]))[0, 0])
GAMMA = (PHI - 1.0) / A


def plant() -> Model:
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    return Model.from_expressions("scalar plant", x, u, A * x + u)


def policy(t, x):
    return np.array([-K * x[0]])


def test_constant_input_disturbance_reaches_the_closed_form_steady_state():
    d = 0.3
    log = closed_loop(plant(), policy, [1.0], 20.0, dt=H, input_disturbance=lambda t: [d])
    # x⁺ = Φ x + Γ(-k x + d): steady state x* = Γ d / (1 - Φ + Γ k)
    x_star = GAMMA * d / (1.0 - PHI + GAMMA * K)
    x = np.array([1.0])
    for _ in range(200):
        x = PHI * x + GAMMA * (-K * x + d)
    np.testing.assert_allclose(log.x[:, 0][-1], x[0], atol=1e-8)
    assert log.x[-1, 0] == pytest.approx(x_star, abs=1e-8)
    assert abs(x_star) > 0.05                      # the disturbance moved the state


def test_process_and_measurement_noise_follow_their_draws():
    # the loop draws, each period, the measurement noise first and the process noise after the
    # step, from numpy.random.default_rng(seed): the same draws replayed here through the
    # closed-form propagation give the same states and measurements
    sw, sv, seed = 0.02, 0.05, 7
    log = closed_loop(plant(), policy, [1.0], 5.0, dt=H, process_noise=[sw],
                      measurement_noise=[sv], seed=seed)
    rng = np.random.default_rng(seed)
    x, xs, xms = 1.0, [1.0], []
    for _ in range(50):
        xm = x + rng.normal(0.0, sv)
        xms.append(xm)
        x = PHI * x + GAMMA * (-K * xm) + rng.normal(0.0, sw)
        xs.append(x)
    np.testing.assert_allclose(log.x[:, 0], xs, atol=1e-8)
    np.testing.assert_allclose(log.extras["x_measured"][:, 0], xms, atol=1e-8)  # x to CVODES 1e-10
    # and the noise is there: measured minus true has about the given standard deviation
    dev = np.array(xms) - np.array(xs[:-1])
    assert 0.5 * sv < dev.std() < 1.5 * sv          # 50 draws: sampling spread ~10 %


def test_noise_standard_deviations_are_checked():
    with pytest.raises(ValueError):
        closed_loop(plant(), policy, [1.0], 1.0, dt=H, process_noise=[-1.0])
    with pytest.raises(ValueError):
        closed_loop(plant(), policy, [1.0], 1.0, dt=H, measurement_noise=[np.nan])
