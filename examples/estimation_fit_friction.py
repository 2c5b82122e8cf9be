"""Fit the mass and the viscous friction of a cart on a spring from noisy position data
====================================================================================


Problem: m ẍ = u - c ẋ - k x with k = 4 N/m known; the true plant has m = 1.3 kg and
c = 0.8 N s/m. 10 s of a two-sine force u = sin(1.3 t) + 0.5 sin(3.7 t) N (held between
samples) from x(0) = 0.1 m at rest; the position is sampled at 20 Hz with σ = 1 mm noise.
``fit_parameters`` (multiple shooting, Gauss-Newton, start m = 1, c = 0.5) returns the
estimates, their standard deviations and 95 % intervals. Source of the known numbers: the
simulation itself (the true m and c). Expected: each 95 % interval contains its true value,
and the residual variance factor |r|²/(m - n) is about 1 (the noise level R is right).

Run: python examples/estimation_fit_friction.py [OUTDIR]
     -> OUTDIR/estimation_fit_friction.png (default examples/out/)
"""

import sys
from pathlib import Path

import casadi as ca
import numpy as np

from models import Model
from ocp import Measurement, fit_parameters

TRUTH = {"m": 1.3, "c": 0.8}
"""The plant's mass (kg) and viscous friction (N s/m) that the data are simulated with."""
NOISE = 1e-3
"""Position measurement noise σ, m."""


def cart_on_spring() -> Model:
    """Cart on a spring, states (pos m, vel m/s), force u N, parameters (m kg, c N s/m, k N/m)."""
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 3)
    m, c, k = p[0], p[1], p[2]
    return Model.from_expressions(
        "cart_spring", x, u, ca.vertcat(x[1], (u - c * x[1] - k * x[0]) / m), p,
        state_names=["pos", "vel"], state_units=["m", "m/s"], param_names=["m", "c", "k"],
        param_units=["kg", "N s/m", "N/m"], p_nominal=[1.0, 0.5, 4.0])


def force(t: np.ndarray) -> np.ndarray:
    """The excitation, N, at the sample times ``t`` (K,), held to the next sample: (K-1, 1)."""
    return (np.sin(1.3 * t) + 0.5 * np.sin(3.7 * t))[:-1, None]


def main(outdir: Path, seconds: float = 10.0, rate: float = 20.0, seed: int = 0) -> dict:
    """Simulate the experiment for ``seconds`` s sampled at ``rate`` Hz and fit m and c."""
    model = cart_on_spring()
    plant = model.with_parameters(TRUTH)
    dt = 1.0 / rate
    t = dt * np.arange(int(round(seconds * rate)) + 1)
    u = force(t)
    step = plant.discretize(dt, "rk4", 10)
    states = [np.array([0.1, 0.0])]
    for uk in u:
        states.append(np.array(step(states[-1], uk, plant.p_nominal).full()).reshape(-1))
    x_true = np.array(states)
    y = x_true[:, :1] + NOISE * np.random.default_rng(seed).standard_normal((t.size, 1))
    fit = fit_parameters(model, t, y, u, free=["m", "c"],
                         measurement=Measurement(model, ["pos"], R=NOISE ** 2))
    for name, v, s, (lo, hi) in zip(fit.names, fit.values, fit.std, fit.interval):
        print(f"{name}: {v:.5f} ± {s:.5f}  (95 %: [{lo:.5f}, {hi:.5f}], true {TRUTH[name]})")
    print(f"{fit.iterations} Gauss-Newton iterations, residual variance factor {fit.sigma2:.3f}")
    inside = {n: bool(lo <= TRUTH[n] <= hi) for n, (lo, hi) in zip(fit.names, fit.interval)}
    figures = plot_fit(t, y, x_true, fit, Path(outdir))
    return {"t": t, "u": u, "y": y, "x_true": x_true, "truth": dict(TRUTH),
            "fit": fit, "model": model, "figures": figures,
            "m estimate [kg]": float(fit.values[0]), "m std [kg]": float(fit.std[0]),
            "c estimate [N s/m]": float(fit.values[1]), "c std [N s/m]": float(fit.std[1]),
            "residual variance factor": fit.sigma2, "iterations": fit.iterations,
            "checks": {"95 % interval of m contains the true 1.3 kg": inside["m"],
                       "95 % interval of c contains the true 0.8 N s/m": inside["c"],
                       "residual variance factor within 0.8..1.25": 0.8 < fit.sigma2 < 1.25}}


def plot_fit(t, y, x_true, fit, outdir: Path) -> list[Path]:
    """Data, fitted and true positions; residuals against the ±2σ noise; the estimates with
    their 95 % intervals relative to the true values."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    outdir.mkdir(parents=True, exist_ok=True)
    path = outdir / "estimation_fit_friction.png"
    fig = plt.figure(figsize=(10, 6.5))
    grid = fig.add_gridspec(2, 3)
    ax, ax_r, ax_p = fig.add_subplot(grid[0, :]), fig.add_subplot(grid[1, :2]), \
        fig.add_subplot(grid[1, 2])
    fitted = fit.states[0][:, 0]
    ax.plot(t, 1e3 * y[:, 0], ".", ms=3, color="0.55", label="measured position (σ = 1 mm)")
    ax.plot(t, 1e3 * x_true[:, 0], "k-", lw=2.5, alpha=0.35, label="true position")
    ax.plot(t, 1e3 * fitted, "C0--", lw=1.2, label="fitted model (shooting states)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("cart position [mm]")
    ax.set_title("Cart on a spring: position data and the fitted model")
    ax.legend(fontsize=8, loc="upper left", ncol=3)
    residual = 1e3 * (y[:, 0] - fitted)
    ax_r.plot(t, residual, ".", ms=3, color="C1", label="residual y - fit")
    ax_r.axhspan(-2e3 * NOISE, 2e3 * NOISE, color="C0", alpha=0.12, label="±2σ noise")
    ax_r.set_xlabel("time [s]")
    ax_r.set_ylabel("residual [mm]")
    ax_r.set_ylim(-5e3 * NOISE, 5e3 * NOISE)
    ax_r.set_title(f"residuals: variance factor {fit.sigma2:.2f} (≈ 1 expected)", fontsize=9)
    ax_r.legend(fontsize=8, loc="upper right", ncol=2)
    names = [f"{n} [{u}]" for n, u in zip(fit.names, ("kg", "N s/m"))]
    truth = np.array([TRUTH[n] for n in fit.names])
    rel = 100 * (fit.values - truth) / truth
    half = 100 * (fit.interval[:, 1] - fit.values) / truth
    ax_p.errorbar(np.arange(2), rel, yerr=half, fmt="o", capsize=6,
                  label="estimate, 95 % interval")
    ax_p.axhline(0.0, color="k", lw=0.8, label="true value")
    ax_p.set_xticks(np.arange(2), names)
    ax_p.set_xlim(-0.6, 1.6)
    extent = float(np.max(np.abs(rel) + half))
    ax_p.set_ylim(-1.2 * extent, 2.2 * extent)          # room for the legend above the bars
    ax_p.set_ylabel("error relative to truth [%]")
    ax_p.set_title("parameter estimates", fontsize=9)
    ax_p.legend(fontsize=7, loc="upper center")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


if __name__ == "__main__":
    result = main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "out")
    failed = [check for check, passed in result["checks"].items() if not passed]
    if failed:
        sys.exit(f"{Path(sys.argv[0]).name}: checks failed: {failed}")
