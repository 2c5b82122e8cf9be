"""Offset-free MPC of a hovering quadrotor whose controller believes it 10 % heavier
=================================================================================


Problem: the Iris quadrotor (1.5 kg) with collective thrust and body-rate inputs
(``models.quadrotor``, ``inputs="thrust_rates"``, 10 states) hovers from (0, 0, 0.8) m to the
set point (0.5, -0.3, 1.0) m under an MPC at 20 Hz whose model is 10 % heavier. The plain MPC
(state feedback, no disturbance model) settles ~4 cm above the set point; the MPC on the
input-disturbance model (thrust T + d), fed by an EKF that estimates the state and d from
noisy measurements of every state (1 mm, 1 mm/s, 1e-3), settles on it. Known number
(physics of hover): the true thrust holds m g, the controller's model needs T + d = 1.1 m g,
so the estimate must approach d = 0.1 m g = 1.4715 N. The figure shows the altitude, its
estimate with the ±2σ band, the horizontal position and the thrust offset with its band.

Run: python examples/estimation_offset_free_quadrotor.py [OUTDIR]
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


def main(outdir: Path, seconds: float = 8.0, seed: int = 1) -> dict:
    """Both loops on the true quadrotor for ``seconds`` s (MPC at 20 Hz); positions in m."""
    plant = qr.quadrotor(qr.IRIS, inputs="thrust_rates")
    m_true = float(plant.p_nominal[plant.param_index("m")])
    g = float(plant.p_nominal[plant.param_index("g")])
    model = plant.with_parameters({"m": 1.1 * m_true})
    x0, _ = qr.hover(plant, (0.0, 0.0, 0.8))

    plain = closed_loop(plant, MPC(hover_ocp(model)), x0, seconds, integrator="rk4")
    print(f"plain MPC:       final position error {plain.x[-1, :3] - SET_POINT} m")

    dist = augment(model, "input", ["thrust"])
    mpc = MPC(hover_ocp(dist.controller, dist))
    meas = Measurement(plant, None, R=np.full(10, 1e-6))     # 1 mm, 1 mm/s, 1e-3 noise
    ekf = EKF(dist.estimator, dist.measurement(meas), Q=np.r_[np.full(10, 1e-8), 1e-4],
              dt=mpc.dt, x0=np.r_[x0, 0.0], P0=np.r_[np.full(10, 1e-4), 1.0])
    log = offset_free_loop(plant, mpc, ekf, meas, x0, seconds, disturbance=dist, seed=seed)
    late = log.t >= seconds - 2.0
    offset = (log.x[late, :3] - SET_POINT).mean(axis=0)
    plain_offset = plain.x[-1, :3] - SET_POINT
    print(f"offset-free MPC: mean position error over the last 2 s {offset} m")
    print(f"thrust offset: estimated {log.x_hat[-1, -1]:.4f} N, "
          f"analytic 0.1 m g = {0.1 * m_true * g:.4f} N")
    figures = plot_loops(plain, log, 0.1 * m_true * g, Path(outdir))
    return {"plain": plain, "log": log, "plant": plant, "set point [m]": SET_POINT,
            "true mass [kg]": m_true, "g [m/s^2]": g, "figures": figures,
            "plain MPC final altitude error [m]": float(plain_offset[2]),
            "offset-free largest mean error, last 2 s [m]": float(np.max(np.abs(offset))),
            "estimated thrust offset [N]": float(log.x_hat[-1, -1]),
            "analytic thrust offset 0.1 m g [N]": 0.1 * m_true * g,
            "checks": {"offset-free MPC: mean position error over the last 2 s below 1 mm":
                           float(np.max(np.abs(offset))) < 1e-3,
                       "plain MPC keeps an altitude offset above 1 cm":
                           abs(float(plain_offset[2])) > 1e-2}}


def plot_loops(plain, log, d_analytic: float, outdir: Path) -> list[Path]:
    """Altitude of both loops with the EKF's estimate and ±2σ band; the horizontal position;
    the estimated thrust offset with its ±2σ band against the analytic 0.1 m g."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    outdir.mkdir(parents=True, exist_ok=True)
    path = outdir / "estimation_offset_free_quadrotor.png"
    fig, (ax_z, ax_xy, ax_d) = plt.subplots(3, 1, sharex=True, figsize=(8, 8))
    t = log.t[:-1]                                   # the estimates' times
    sd_z, sd_d = np.sqrt(log.P_diag[:, 2]), np.sqrt(log.P_diag[:, -1])
    ax_z.plot(plain.t, plain.x[:, 2], "C1", label="plain MPC (true altitude)")
    ax_z.plot(log.t, log.x[:, 2], "C0", label="offset-free MPC (true altitude)")
    ax_z.plot(t, log.x_hat[:, 2], "C2--", lw=1.0, label="EKF estimate")
    ax_z.fill_between(t, log.x_hat[:, 2] - 2 * sd_z, log.x_hat[:, 2] + 2 * sd_z, color="C2",
                      alpha=0.3, label="EKF ±2σ")
    ax_z.axhline(SET_POINT[2], color="k", lw=0.8, ls=":", label="set point 1 m")
    ax_z.set_ylim(0.75, 1.2)
    ax_z.set_ylabel("altitude z [m]")
    for i, (name, colour) in enumerate((("x", "C0"), ("y", "C4"))):
        ax_xy.plot(log.t, log.x[:, i], colour, label=f"offset-free MPC {name}")
        ax_xy.plot(plain.t, plain.x[:, i], colour, ls="--", lw=1.0, label=f"plain MPC {name}")
        ax_xy.axhline(SET_POINT[i], color=colour, lw=0.8, ls=":",
                      label=f"set point {name} = {SET_POINT[i]:g} m")
    ax_xy.set_ylim(-0.5, 0.9)
    ax_xy.set_ylabel("horizontal position [m]")
    ax_d.plot(t, log.x_hat[:, -1], "C2", label="EKF estimate of d")
    ax_d.fill_between(t, log.x_hat[:, -1] - 2 * sd_d, log.x_hat[:, -1] + 2 * sd_d, color="C2",
                      alpha=0.3, label="±2σ")
    ax_d.axhline(d_analytic, color="k", lw=0.8, ls=":",
                 label=f"analytic 0.1 m g = {d_analytic:.3f} N")
    ax_d.set_ylim(-1.0, 2.5 * d_analytic)
    ax_d.set_ylabel("thrust offset d [N]")
    ax_d.set_xlabel("time [s]")
    ax_z.set_title("Iris quadrotor, controller model 10 % heavier: plain vs offset-free MPC")
    for ax in (ax_z, ax_xy, ax_d):
        ax.legend(fontsize=7, loc="upper right", ncol=3, framealpha=0.9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


if __name__ == "__main__":
    result = main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "out")
    failed = [check for check, passed in result["checks"].items() if not passed]
    if failed:
        sys.exit(f"{Path(sys.argv[0]).name}: checks failed: {failed}")
