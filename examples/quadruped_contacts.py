"""A Solo12 quadruped on hard point contacts
=========================================

Hutter 2017's table, standing, and a foot impact.


Run from the repository root:

    python examples/quadruped_contacts.py              # figure into examples/out/
    python examples/quadruped_contacts.py /tmp/solo   # figure into /tmp/solo

The robot (example-robot-data's ``solo12.urdf``, floating base) starts in a bent stance with
all four feet held by hard contacts (support-consistent dynamics, ``models.floating``). A joint
PD controller holds the stance while the body sags under gravity and settles. The script

1. prints Hutter 2017's table of constraints and uncontrollable base DoFs for 0..4 feet;
2. simulates the stance (CVODES) and reports the drift of the feet and how the vertical ground
   forces approach the robot's weight;
3. lets the fourth foot strike the ground at 0.5 m/s while three feet stand, applies the impact
   map u⁺ = N_c u⁻ and checks the energy loss against -½ Δuᵀ M Δu;

and writes ``quadruped_contacts.png`` (base height, vertical ground forces against the weight,
foot drift). Exit status 1 if a check fails.
"""

from __future__ import annotations

import importlib.metadata
import sys
from pathlib import Path

import numpy as np

from models import simulate
from models.floating import FloatingBase, load_floating

FEET = ("FL", "FR", "HL", "HR")
STANCE = {"HAA": (0.0, 0.0, 0.0, 0.0), "HFE": (0.8, 0.8, -0.8, -0.8),
          "KFE": (-1.6, -1.6, 1.6, 1.6)}


def solo12() -> FloatingBase:
    """Solo12 from example-robot-data with its four feet as contact points."""
    files = importlib.metadata.files("example-robot-data") or []
    path = next(Path(f.locate()) for f in files if str(f).endswith("/solo12.urdf"))
    return load_floating(path, contacts={f: f"{f}_FOOT" for f in FEET})


def stance(fb: FloatingBase) -> np.ndarray:
    """q (nq,) of the bent stance with the feet at z = 0."""
    qj = np.zeros(fb.n)
    for joint, values in STANCE.items():
        for leg, v in zip(FEET, values):
            qj[fb.joint_names.index(f"{leg}_{joint}")] = v
    q = fb.neutral(joints=qj)
    q[2] -= fb.contact_positions(q)[:, 2].mean()
    return q


def main(outdir: Path, seconds: float = 1.0) -> dict:
    """Hutter's table, ``seconds`` s of PD-held stance, the impact; figure into ``outdir``."""
    fb = solo12()
    q0 = stance(fb)
    checks = {}

    print("feet in contact | total constraints | internal | uncontrollable base DoFs")
    table = [fb.controllability(q0, FEET[:k]) for k in range(5)]
    for k, c in enumerate(table):
        print(f"{k:>15} | {c['total']:>17} | {c['internal']:>8} | {c['uncontrollable']:>5}")
    checks["uncontrollable base DoFs 6, 3, 1, 0, 0 (Hutter 2017)"] = [
        c["uncontrollable"] for c in table] == [6, 3, 1, 0, 0]

    # ---- standing on four feet under joint PD control
    kp, kd = 3.0, 0.15
    qj0 = q0[7:].copy()

    def policy(t: float, x: np.ndarray) -> np.ndarray:
        return kp * (qj0 - x[7:fb.nq]) - kd * x[fb.nq + 6:]

    model = fb.model(FEET)
    samples = int(round(seconds / 0.01))
    t = np.linspace(0.0, seconds, samples + 1)
    x0 = np.concatenate([q0, np.zeros(fb.nu)])
    sim = simulate(model, x0, t, policy=policy, rtol=1e-9, atol=1e-9)
    feet0 = fb.contact_positions(q0)
    drift = np.array([np.abs(fb.contact_positions(x[:fb.nq]) - feet0).max() for x in sim.x])
    fz = np.array([fb.constrained_dynamics(x[:fb.nq], x[fb.nq:], policy(0, x))[1][2::3]
                   for x in sim.x])
    weight = -fb.tree.gravity_vector[2] * sum(b.mass for b in fb.tree.bodies)
    print(f"\nstance: base height {q0[2]:.4f} m -> {sim.x[-1, 2]:.4f} m; feet drift at most "
          f"{drift.max():.1e} m")
    print(f"vertical ground forces at the end {fz[-1].sum():.3f} N for a weight of "
          f"{weight:.3f} N")
    checks["stance feet drift < 1e-6 m"] = bool(drift.max() < 1e-6)

    # ---- impact of the fourth foot
    q_imp = q0.copy()
    jc3 = fb.contact_jacobian(q_imp, FEET[:3])
    j4 = fb.contact_jacobian(q_imp, FEET[3:])
    # a velocity that keeps three feet still and moves the fourth down at 0.5 m/s
    stacked = np.vstack([jc3, j4])
    u_minus = np.linalg.lstsq(stacked, np.concatenate([np.zeros(9), [0, 0, -0.5]]),
                              rcond=None)[0]
    u_plus, delta_e, impulse = fb.impact(q_imp, u_minus, FEET)
    m = fb.mass_matrix(q_imp)
    du = u_plus - u_minus
    e_minus, e_plus = fb.kinetic_energy(q_imp, u_minus), fb.kinetic_energy(q_imp, u_plus)
    print(f"\nimpact of {FEET[3]} at 0.5 m/s: kinetic energy {e_minus:.5f} J -> "
          f"{e_plus:.5f} J, loss {-delta_e:.5f} J "
          f"(-1/2 du'M du = {0.5 * du @ m @ du:.5f} J); impulse on {FEET[3]} "
          f"{impulse[9:]} N s")
    checks["impact energy loss = -1/2 du'M du (1e-10 J)"] = bool(
        abs(delta_e + 0.5 * du @ m @ du) < 1e-10)
    path = plot(sim, fz, weight, drift, delta_e, Path(outdir) / "quadruped_contacts.png")
    return {"sim": sim, "robot": fb, "q0": q0, "table": table, "vertical forces": fz,
            "weight [N]": float(weight), "max foot drift [m]": float(drift.max()),
            "u_minus": u_minus, "u_plus": u_plus, "energy change [J]": float(delta_e),
            "figures": [path], "checks": checks}


def plot(sim, fz, weight, drift, delta_e, path: Path) -> Path:
    """Base height, vertical ground forces against the weight, foot drift."""

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    axes[0].plot(sim.t, sim.x[:, 2], label="base height")
    axes[0].set_ylabel("z_B [m]")
    axes[0].set_title("Solo12 standing on four hard point contacts under joint PD control")
    for k, foot in enumerate(FEET):
        axes[1].plot(sim.t, fz[:, k], label=foot)
    axes[1].plot(sim.t, fz.sum(axis=1), "k", label="sum")
    axes[1].axhline(weight, color="k", linestyle="--", label="weight m g")
    axes[1].set_ylabel("vertical ground force [N]")
    axes[1].legend(ncol=3, fontsize=8)
    axes[2].semilogy(sim.t, np.maximum(drift, 1e-16))
    axes[2].set_ylabel("max foot drift [m]")
    axes[2].set_xlabel("t [s]")
    axes[2].text(0.02, 0.9, f"impact of {FEET[3]} at 0.5 m/s: {-delta_e * 1e3:.2f} mJ lost",
                 transform=axes[2].transAxes, fontsize=8, va="top")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


if __name__ == "__main__":
    result = main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "out")
    failed = [check for check, passed in result["checks"].items() if not passed]
    if failed:
        sys.exit(f"{Path(sys.argv[0]).name}: checks failed: {failed}")
