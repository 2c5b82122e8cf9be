"""EKF and moving-horizon estimation of a pendulum from a noisy horizontal-position sensor.

The pendulum θ̈ = -(g/l) sin θ - c θ̇ + u is measured through y = sin θ + v (σ = 0.02), and
both estimators start from a wrong guess (0.3 rad for 1 rad). The MHE (10 periods, IPOPT)
also knows that |θ̇| <= 4 rad/s and bounds the process disturbances; in this run those bounds
stay inactive, so both reach the same accuracy (the MHE's bounds matter where the data would
push the estimate out of them: tests/test_estimation_mhe.py). Printed: RMS estimation errors,
the largest |θ̇| estimate and the last MHE solve.

Run: .venv/bin/python examples/estimation_mhe_pendulum.py
"""

import sys

import casadi as ca
import numpy as np

from models import Model
from ocp import EKF, MHE, Measurement


def pendulum() -> Model:
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 1)
    return Model.from_expressions("pendulum", x, u,
                                  ca.vertcat(x[1], -9.81 * ca.sin(x[0]) - 0.2 * x[1] + u),
                                  state_names=["theta", "omega"], state_units=["rad", "rad/s"],
                                  x_lb=[-np.inf, -4.0], x_ub=[np.inf, 4.0])


def main() -> int:
    model = pendulum()
    dt = 0.05
    meas = Measurement(model, lambda x, u, p: ca.vertcat(ca.sin(x[0])), R=0.02 ** 2)
    Q = np.diag([1e-6, 1e-4])
    x0_guess, P0 = [0.3, 0.0], np.diag([0.5, 1.0])
    ekf = EKF(model, meas, Q, dt, x0_guess, P0, substeps=2)
    mhe = MHE(model, meas, Q, dt, x0_guess, P0, horizon=10, substeps=2, w_lb=-0.05, w_ub=0.05)
    F = model.discretize(dt, "rk4", 10)
    rng = np.random.default_rng(2)
    x = np.array([1.0, 0.0])
    err_ekf, err_mhe, w_ekf, w_mhe = [], [], 0.0, 0.0
    for k in range(200):
        u = np.array([0.5 * np.sin(0.5 * k * dt)])
        y = meas.sample(x, u, rng=rng)
        xe, _ = ekf.update(y, u, k * dt)
        xm, _ = mhe.update(y, u, k * dt)
        err_ekf.append(xe - x)
        err_mhe.append(xm - x)
        w_ekf, w_mhe = max(w_ekf, abs(xe[1])), max(w_mhe, abs(xm[1]))
        x = np.array(F(x, u, ca.DM()).full()).reshape(-1) + rng.normal(0, [1e-3, 1e-2])
    rms = [np.sqrt(np.mean(np.array(e)[20:] ** 2, axis=0)) for e in (err_ekf, err_mhe)]
    print(f"RMS error after 1 s (theta rad, omega rad/s): EKF {rms[0]}, MHE {rms[1]}")
    print(f"largest |omega| estimate: EKF {w_ekf:.3f}, MHE {w_mhe:.3f} (bound 4 rad/s)")
    res = mhe.last_result
    print(f"last MHE solve: {res.status}, {res.iterations} iterations, {res.solve_time:.4f} s")
    return 0 if w_mhe <= 4.0 + 1e-6 else 1


if __name__ == "__main__":
    sys.exit(main())
