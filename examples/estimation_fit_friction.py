"""Fit the mass and the viscous friction of a cart on a spring from noisy position data.

m ẍ = u - c ẋ - k x with k = 4 N/m known; 10 s of a two-sine force, position sampled at
20 Hz with 1 mm noise. ``fit_parameters`` (multiple shooting, Gauss-Newton) returns the
estimates, their standard deviations and 95 % intervals.

Run: .venv/bin/python examples/estimation_fit_friction.py
"""

import sys

import casadi as ca
import numpy as np

from models import Model
from ocp import Measurement, fit_parameters


def cart_on_spring() -> Model:
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 3)
    m, c, k = p[0], p[1], p[2]
    return Model.from_expressions(
        "cart_spring", x, u, ca.vertcat(x[1], (u - c * x[1] - k * x[0]) / m), p,
        state_names=["pos", "vel"], state_units=["m", "m/s"], param_names=["m", "c", "k"],
        param_units=["kg", "N s/m", "N/m"], p_nominal=[1.0, 0.5, 4.0])


def main() -> int:
    model = cart_on_spring()
    truth = {"m": 1.3, "c": 0.8}
    plant = model.with_parameters(truth)
    dt, K = 0.05, 201
    t = dt * np.arange(K)
    u = (np.sin(1.3 * t) + 0.5 * np.sin(3.7 * t))[:-1, None]
    F = plant.discretize(dt, "rk4", 10)
    xs = [np.array([0.1, 0.0])]
    for k in range(K - 1):
        xs.append(np.array(F(xs[-1], u[k], plant.p_nominal).full()).reshape(-1))
    rng = np.random.default_rng(0)
    y = np.array(xs)[:, :1] + 1e-3 * rng.standard_normal((K, 1))
    meas = Measurement(model, ["pos"], R=1e-6)
    fit = fit_parameters(model, t, y, u, free=["m", "c"], measurement=meas)
    for name, v, s, (lo, hi) in zip(fit.names, fit.values, fit.std, fit.interval):
        print(f"{name}: {v:.5f} ± {s:.5f}  (95 %: [{lo:.5f}, {hi:.5f}], true {truth[name]})")
    print(f"{fit.iterations} Gauss-Newton iterations, residual variance factor {fit.sigma2:.3f}")
    inside = all(lo <= truth[n] <= hi for n, (lo, hi) in zip(fit.names, fit.interval))
    return 0 if inside else 1


if __name__ == "__main__":
    sys.exit(main())
