"""Offset-free MPC of a hovering quadrotor whose controller believes it 10 % heavier.

The Iris quadrotor with collective thrust and body-rate inputs (``models.quadrotor``,
``inputs="thrust_rates"``), 10 states. The plain MPC (state feedback, no disturbance model)
settles ~4 cm above the set point; the MPC on the input-disturbance model, fed by an EKF that
estimates the state and the thrust offset from noisy measurements of every state, settles on
it. The figure shows the altitude, its estimate with the ±2σ band, and the thrust offset.

Run: .venv/bin/python examples/estimation_offset_free_quadrotor.py [OUTDIR]
     -> OUTDIR/estimation_offset_free_quadrotor.png (default examples/out/)
"""

import sys
from pathlib import Path

import casadi as ca
import numpy as np

from models import quadrotor as qr
from ocp import EKF, MPC, OCP, Measurement, augment, closed_loop, offset_free_loop

SET_POINT = np.array([0.5, -0.3, 1.0])


def hover_ocp(model, disturbance=None):
    """Position tracking; the thrust weighed about its steady value T + d = m g."""
    ocp = OCP(model, N=20, T=1.0)
    m, g = ocp.p[model.param_index("m")], ocp.p[model.param_index("g")]
    thrust = ocp.u[0] + (disturbance.symbol(ocp) if disturbance else 0.0)
    ocp.running_cost(20 * ca.sumsqr(ocp.x[0:3] - SET_POINT) + ca.sumsqr(ocp.x[3:6])
                     + ca.sumsqr(ocp.x[6:10] - ca.DM([1, 0, 0, 0]))
                     + 0.01 * (thrust - m * g) ** 2 + 0.1 * ca.sumsqr(ocp.u[1:4]))
    ocp.terminal_cost(10 * ca.sumsqr(ocp.x[0:3] - SET_POINT))
    return ocp


def main(outdir: Path) -> int:
    plant = qr.quadrotor(qr.IRIS, inputs="thrust_rates")
    m_true = float(plant.p_nominal[plant.param_index("m")])
    model = plant.with_parameters({"m": 1.1 * m_true})
    x0, _ = qr.hover(plant, (0.0, 0.0, 0.8))

    plain = closed_loop(plant, MPC(hover_ocp(model)), x0, 8.0, integrator="rk4")
    print(f"plain MPC:       final position error {plain.x[-1, :3] - SET_POINT} m")

    dist = augment(model, "input", ["thrust"])
    mpc = MPC(hover_ocp(dist.controller, dist))
    meas = Measurement(plant, None, R=np.full(10, 1e-6))     # 1 mm, 1 mm/s, 1e-3 noise
    ekf = EKF(dist.estimator, dist.measurement(meas), Q=np.r_[np.full(10, 1e-8), 1e-4],
              dt=mpc.dt, x0=np.r_[x0, 0.0], P0=np.r_[np.full(10, 1e-4), 1.0])
    log = offset_free_loop(plant, mpc, ekf, meas, x0, 8.0, disturbance=dist, seed=1)
    late = log.x[-40:, :3] - SET_POINT
    print(f"offset-free MPC: mean position error over the last 2 s {late.mean(axis=0)} m")
    print(f"thrust offset: estimated {log.x_hat[-1, -1]:.4f} N, "
          f"analytic 0.1 m g = {0.1 * m_true * 9.81:.4f} N")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    outdir.mkdir(parents=True, exist_ok=True)
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    t = log.t[:-1]
    sd = np.sqrt(log.P_diag[:, 2])
    ax1.plot(plain.t, plain.x[:, 2], label="plain MPC")
    ax1.plot(log.t, log.x[:, 2], label="offset-free MPC (true)")
    ax1.fill_between(t, log.x_hat[:, 2] - 2 * sd, log.x_hat[:, 2] + 2 * sd, alpha=0.3,
                     label="EKF estimate ±2σ")
    ax1.axhline(SET_POINT[2], color="k", lw=0.8)
    ax1.set_ylabel("altitude (m)")
    ax1.legend()
    ax2.plot(t, log.x_hat[:, -1])
    ax2.set_ylabel("thrust offset d (N)")
    ax2.set_xlabel("t (s)")
    path = outdir / "estimation_offset_free_quadrotor.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(f"figure: {path}")
    return 0 if np.max(np.abs(late.mean(axis=0))) < 1e-3 else 1


if __name__ == "__main__":
    default = Path(__file__).resolve().parent / "out"
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else default))
