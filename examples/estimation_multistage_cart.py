"""Robust multi-stage MPC
======================

a cart of uncertain mass must not hit a wall at 1 m.


Problem: a cart m ẍ = u (|u| <= 1 N), from rest at 0 m, is driven towards 1.5 m, beyond a
wall at 1 m (state bound pos <= 1 m); the MPC runs at 10 Hz with a 2 s horizon
(20 intervals). Its mass is 0.8, 1.0 or 1.25 kg, and the true one is 1.25 kg (the hardest to
stop: its braking deceleration is only 0.8 m/s²). The nominal MPC (1 kg) brakes too late
and crosses the wall; the multi-stage MPC, one branch per mass over a robust horizon of one
stage, stops at it. Known numbers (physics of the double integrator): a cart at p moving at
v > 0 cannot stop before p + m v² / (2 u_max), 0.8 m/s² of braking for 1.25 kg; the nominal
MPC plans with 1 m/s² and so starts braking too late. The bound is imposed at the 10 Hz
samples (the transcription's nodes): between two samples the cart may pass it slightly
(here by less than 1 mm), which tests/test_examples_estimation.py computes exactly.

Run: python examples/estimation_multistage_cart.py [OUTDIR]
     -> OUTDIR/estimation_multistage_cart.png (default examples/out/)
"""

import sys
from pathlib import Path

import casadi as ca
import numpy as np

from models import Model
from ocp import MPC, OCP, MultiStageMPC

WALL = 1.0
"""Position of the wall, m (the state bound pos <= 1 m)."""
MASSES = (0.8, 1.0, 1.25)
"""The masses the multi-stage MPC branches on, kg."""
TRUE_MASS = 1.25
"""The plant's mass, kg."""
DT = 0.1
"""Control period, s."""


def cart() -> Model:
    """Cart, states (pos m, vel m/s), force u N (|u| <= 1), parameter m kg (nominal 1)."""
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    return Model.from_expressions("cart", x, u, ca.vertcat(x[1], u / p[0]), p,
                                  state_names=["pos", "vel"], state_units=["m", "m/s"],
                                  param_names=["m"], param_units=["kg"], p_nominal=[1.0],
                                  x_ub=[WALL, np.inf], u_lb=[-1.0], u_ub=[1.0])


def problem(model: Model) -> OCP:
    """Drive to 1.5 m (behind the wall) and stop there, gently."""
    ocp = OCP(model, N=20, T=2.0)
    ocp.running_cost((ocp.x[0] - 1.5) ** 2 + 0.1 * ocp.x[1] ** 2 + 0.01 * ocp.u[0] ** 2)
    return ocp


def run(plant: Model, controller: MPC | MultiStageMPC, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """The plant (RK4 over each period) under ``controller``: states (steps+1, 2), forces
    (steps, 1)."""
    step = plant.discretize(DT, "rk4")
    xs, us = [np.zeros(2)], []
    for k in range(steps):
        u = np.asarray(controller.step(xs[-1], DT * k), dtype=float).reshape(-1)
        us.append(u)
        xs.append(np.array(step(xs[-1], u, plant.p_nominal).full()).reshape(-1))
    return np.array(xs), np.array(us)


def main(outdir: Path, steps: int = 60) -> dict:
    """Both controllers on the 1.25 kg cart for ``steps`` periods of 0.1 s."""
    model = cart()
    plant = model.with_parameters({"m": TRUE_MASS})
    controllers: dict[str, MPC | MultiStageMPC] = {
        "nominal MPC": MPC(problem(model), scheme="nlp"),
        "multi-stage MPC": MultiStageMPC(problem(model), {"m": list(MASSES)})}
    runs = {name: run(plant, ctrl, steps) for name, ctrl in controllers.items()}
    tops = {name: float(np.max(x[:, 0])) for name, (x, _) in runs.items()}
    for name, (x, _) in runs.items():
        print(f"{name}: farthest position {tops[name]:.4f} m (wall {WALL:g} m), "
              f"final {x[-1, 0]:.4f} m")
    t = DT * np.arange(steps + 1)
    figures = plot_runs(t, runs, Path(outdir))
    return {"t": t, "runs": runs, "controllers": controllers, "plant": plant,
            "true mass [kg]": TRUE_MASS, "wall [m]": WALL, "figures": figures,
            "nominal farthest position [m]": tops["nominal MPC"],
            "multi-stage farthest position [m]": tops["multi-stage MPC"],
            "checks": {"multi-stage MPC stays behind the wall (pos <= 1 m)":
                           tops["multi-stage MPC"] <= WALL + 1e-6,
                       "nominal MPC crosses the wall (brakes too late)":
                           tops["nominal MPC"] > WALL + 1e-2}}


def plot_runs(t, runs, outdir: Path) -> list[Path]:
    """Position (with the wall), velocity and force of both closed loops."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    outdir.mkdir(parents=True, exist_ok=True)
    path = outdir / "estimation_multistage_cart.png"
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for colour, (name, (x, u)) in zip(("C1", "C0"), runs.items()):
        axes[0].plot(t, x[:, 0], color=colour, label=name)
        axes[1].plot(t, x[:, 1], color=colour, label=name)
        axes[2].step(t[:-1], u[:, 0], where="post", color=colour, label=name)
    axes[0].axhline(WALL, color="k", lw=2, label="wall (1 m)")
    axes[0].axhline(1.5, color="0.5", ls=":", label="target 1.5 m")
    axes[0].set_ylim(-0.05, 2.6)
    axes[0].set_ylabel("position [m]")
    axes[1].set_ylabel("velocity [m/s]")
    for bound in (-1.0, 1.0):
        axes[2].axhline(bound, color="0.5", ls="--", lw=0.8,
                        label="force limit ±1 N" if bound > 0 else None)
    axes[2].set_ylim(-1.3, 1.9)
    axes[2].set_ylabel("force u [N]")
    axes[2].set_xlabel("time [s]")
    axes[0].set_title(f"Cart of true mass {TRUE_MASS} kg, nominal MPC (1 kg) vs multi-stage MPC "
                      f"over {', '.join(f'{m:g}' for m in MASSES)} kg")
    for ax in axes:
        ax.legend(fontsize=8, loc="upper right", ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


if __name__ == "__main__":
    result = main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "out")
    failed = [check for check, passed in result["checks"].items() if not passed]
    if failed:
        sys.exit(f"{Path(sys.argv[0]).name}: checks failed: {failed}")
