"""MPC of a quadrotor tracking a figure-eight, with rotor thrust limits and a 10 % mass error
==========================================================================================


The 3DR Iris of PX4's simulator (1.5 kg, ``models.quadrotor.IRIS``; rotor constant b =
5.84e-6 N/(rad/s)², 1100 rad/s), 13 states (position, velocity, unit quaternion, body rates)
and the four rotor thrusts T_i = b ω_i² as inputs (``models.quadrotor.quadrotor_thrusts``),
each within [0, b ω_max²] = [0, 7.07 N]. The reference is Gerono's lemniscate (1.5 m, 8 s per
lap, 1 m up) given over the whole horizon (N = 20 stages of 0.05 s); the controller's model
believes the vehicle 10 % heavier than the plant (CVODES). RTI. Goal: within 0.1 m of the
figure-eight after the first 2 s (the start from hover lags the moving reference).

Run: python examples/mpc_quadrotor_figure8.py [OUTDIR]
     -> OUTDIR/mpc_quadrotor.png, mpc_quadrotor_path.png (default examples/out/)
"""

import sys
from pathlib import Path

import casadi as ca
import numpy as np

from models import quadrotor as qr
from ocp import MPC, OCP, closed_loop


def figure8(t, size: float = 1.5, period: float = 8.0, height: float = 1.0) -> np.ndarray:
    """Gerono's lemniscate at ``height`` m: position and velocity (6,) at t s,
    p = (a sin ωt, a sin ωt cos ωt, h), ω = 2π / period, a = ``size`` m."""
    w = 2 * np.pi / period
    s, c = np.sin(w * t), np.cos(w * t)
    return np.array([size * s, size * s * c, height, size * w * c, size * w * (c * c - s * s),
                     0.0])


def tracking_ocp(model, n: int = 20, dt: float = 0.05) -> OCP:
    """Tracking OCP with the reference "ref" = (p, v) (6,) per stage: L = 20 |p - p_r|² +
    |v - v_r|² + |q - (1,0,0,0)|² + 0.1 |ω|² + 0.01 |T - m g / 4|² (the model's own mass);
    terminal weight 10x on p, v."""
    ocp = OCP(model, N=n, T=n * dt)
    ref = ocp.parameter("ref", 6, figure8(0.0))
    m, g = ocp.p[model.param_index("m")], ocp.p[model.param_index("g")]
    ep, ev = ocp.x[0:3] - ref[0:3], ocp.x[3:6] - ref[3:6]
    eq = ocp.x[6:10] - ca.DM([1.0, 0.0, 0.0, 0.0])
    ocp.running_cost(20 * ca.sumsqr(ep) + ca.sumsqr(ev) + ca.sumsqr(eq)
                     + 0.1 * ca.sumsqr(ocp.x[10:13]) + 0.01 * ca.sumsqr(ocp.u - m * g / 4))
    fp, fv = ocp.xf[0:3] - ref[0:3], ocp.xf[3:6] - ref[3:6]
    ocp.terminal_cost(dt * 10 * (20 * ca.sumsqr(fp) + ca.sumsqr(fv)))
    return ocp


def main(outdir: Path, duration: float = 16.0, mass_error: float = 0.10, **options) -> dict:
    """Fly ``duration`` s; ``options`` go to ``MPC`` (default RTI)."""
    plant = qr.quadrotor_thrusts(qr.IRIS)
    m_true = float(plant.p_nominal[plant.param_index("m")])
    model = plant.with_parameters({"m": (1 + mass_error) * m_true})
    mpc = MPC(tracking_ocp(model), reference="ref", **options)
    g = float(model.p_nominal[model.param_index("g")])
    mpc.reset(u_guess=np.full(4, (1 + mass_error) * m_true * g / 4))   # the model's hover
    x0, _ = qr.hover(qr.quadrotor(qr.IRIS), figure8(0.0)[:3])
    log = closed_loop(plant, mpc, x0, duration, reference=figure8)
    err = np.linalg.norm(log.x[:, :3] - np.array([figure8(t)[:3] for t in log.t]), axis=1)
    late = float(np.max(err[log.t >= 2.0]))
    print(f"quadrotor figure-eight: max position error after 2 s {late:.3f} m, "
          f"{log.failures} fallback steps")
    figures = plot(log, Path(outdir))
    return {"log": log, "mpc": mpc, "max position error after 2 s [m]": late,
            "figures": figures,
            "checks": {"within 0.1 m of the figure-eight after 2 s": late <= 0.10,
                       "no fallback step": log.failures == 0}}


def plot(log, outdir: Path) -> list[Path]:
    """The closed-loop log, and the flown path over the figure-eight in the plane."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    outdir.mkdir(parents=True, exist_ok=True)
    paths = [outdir / "mpc_quadrotor.png", outdir / "mpc_quadrotor_path.png"]
    plt.close(log.plot(paths[0], title="Iris quadrotor tracking a figure-eight by RTI MPC "
                       "(closed loop, 10 % mass error)"))
    ref = np.array([figure8(t)[:2] for t in np.linspace(0.0, log.t[-1], 400)])
    fig, ax = plt.subplots(figsize=(7.0, 4.5), layout="constrained")
    ax.plot(ref[:, 0], ref[:, 1], "k:", lw=1.0, label="reference")
    ax.plot(log.x[:, 0], log.x[:, 1], color="C0", lw=1.6, label="plant")
    ax.set_aspect("equal")
    ax.set_xlabel("px [m]")
    ax.set_ylabel("py [m]")
    ax.legend(fontsize=8)
    ax.set_title("quadrotor figure-eight seen from above: flown path and reference")
    fig.savefig(paths[1], dpi=110)
    plt.close(fig)
    return paths


if __name__ == "__main__":
    result = main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "out")
    failed = [check for check, passed in result["checks"].items() if not passed]
    if failed:
        sys.exit(f"{Path(sys.argv[0]).name}: checks failed: {failed}")
