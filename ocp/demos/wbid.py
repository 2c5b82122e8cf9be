"""Solo12 takes one step under prioritised whole-body inverse dynamics (Hutter 2018).

Run from the repository root (``examples/quadruped_wbid.py`` calls ``main`` here; ``ocp demo``
runs it at 250 Hz):

    python examples/quadruped_wbid.py                 # figure into examples/out/
    python examples/quadruped_wbid.py --rate 1000 --out /tmp/wbid

The robot (example-robot-data's ``solo12.urdf``, floating base, feet as hard point contacts)
is controlled by ``ocp.ik.WholeBodyID``: a sequence of QPs over (u̇, F_c, τ) with strict
priorities: equations of motion and still stance feet; friction pyramid (μ = 0.7) and torque
limits (2.5 N m); base pose and swing-foot motion (task-space PD); small torques and forces.
The plant is the support-consistent dynamics of ``models.floating`` integrated by CVODES with
the WBID torques held between samples. Three phases:

1. four feet (0 - 0.5 s): the base shifts towards the centroid of the FL-FR-HL triangle,
   then a force task (one level below the motion tasks) ramps HR's ground force to zero;
2. three feet (0.5 - 1.3 s): the HR foot lifts 4 cm and is placed 3 cm forward, the base holds;
3. four feet again (touch-down by the inelastic impact map, 1.3 - 1.6 s): hold.

Writes ``quadruped_wbid.png`` (base pose error, swing-foot tracking, contact forces with the
friction-pyramid bound, torques with their limits). Exit status 1 if a check fails.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import io
import sys
import time
from contextlib import redirect_stdout
from pathlib import Path

import numpy as np

from models.floating import FloatingBase, load_floating
from models.simulate import simulate
from ocp.demos import DemoResult
from ocp.ik import ContactForceTask, FrameMotionTask, WholeBodyID

TITLE = ("Whole-body inverse dynamics: Solo12 lifts and places a foot (prioritised QPs over "
         "(u', F_c, tau), support-consistent simulation)")

FEET = ("FL", "FR", "HL", "HR")
MU, TAU_MAX = 0.7, 2.5
T_SHIFT, T_SWING, T_HOLD = 0.5, 0.8, 0.3


def solo12() -> FloatingBase:
    """Solo12 from example-robot-data with its four feet as contact points."""
    files = importlib.metadata.files("example-robot-data") or []
    path = next(Path(f.locate()) for f in files if str(f).endswith("/solo12.urdf"))
    return load_floating(path, contacts={f: f"{f}_FOOT" for f in FEET})


def stance(fb: FloatingBase) -> np.ndarray:
    """q (nq,) of a bent stance with the feet at z = 0."""
    qj = np.zeros(fb.n)
    for joint, values in {"HFE": (0.8, 0.8, -0.8, -0.8), "KFE": (-1.6, -1.6, 1.6, 1.6)}.items():
        for leg, v in zip(FEET, values):
            qj[fb.joint_names.index(f"{leg}_{joint}")] = v
    q = fb.neutral(joints=qj)
    q[2] -= fb.contact_positions(q)[:, 2].mean()
    return q


def quintic(t: float, t0: float, t1: float) -> tuple[float, float, float]:
    """Rest-to-rest blend s(t) from 0 to 1 on [t0, t1], with ṡ and s̈."""
    d = t1 - t0
    s = min(max((t - t0) / d, 0.0), 1.0)
    return (10 * s**3 - 15 * s**4 + 6 * s**5, (30 * s**2 - 60 * s**3 + 30 * s**4) / d,
            (60 * s - 180 * s**2 + 120 * s**3) / d**2)


def bump(t: float, t0: float, t1: float) -> tuple[float, float, float]:
    """64 s³ (1 - s)³: 0 -> 1 -> 0 on [t0, t1], zero rate and acceleration at both ends."""
    d = t1 - t0
    s = min(max((t - t0) / d, 0.0), 1.0)
    return (64 * s**3 * (1 - s) ** 3, 64 * (3 * s**2 * (1 - s) ** 3 - 3 * s**3 * (1 - s) ** 2) / d,
            64 * (6 * s * (1 - s) ** 3 - 18 * s**2 * (1 - s) ** 2 + 6 * s**3 * (1 - s)) / d**2)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rate", type=float, default=500.0, help="controller rate, Hz")
    parser.add_argument("--out", type=Path, default=Path("examples") / "out",
                        help="folder for the figure (default examples/out/)")
    args = parser.parse_args(argv)
    fb = solo12()
    nq = fb.nq
    q0 = stance(fb)
    feet0 = fb.contact_positions(q0)
    base0 = q0[:3].copy()
    shift = np.concatenate([0.5 * (feet0[:3].mean(axis=0)[:2] - fb.com(q0)[:2]), [0.0]])
    t_a, t_b = T_SHIFT, T_SHIFT + T_SWING
    t_end = t_b + T_HOLD

    def base_ref(t: float):
        s, ds, dds = quintic(t, 0.0, 0.8 * T_SHIFT)
        return ((base0 + s * shift, np.eye(3)), (ds * shift, None), (dds * shift, None))

    step, height = np.array([0.03, 0.0, 0.0]), 0.04

    def foot_ref(t: float):
        s, ds, dds = quintic(t, t_a + 0.05, t_b - 0.05)
        z, dz, ddz = bump(t, t_a + 0.05, t_b - 0.05)
        up = np.array([0.0, 0.0, height])
        return feet0[3] + s * step + z * up, ds * step + dz * up, dds * step + ddz * up

    # unload HR before lift-off: its ground force ramps from its value at T_UNLOAD to zero
    t_unload = 0.8 * T_SHIFT
    f_start: dict[str, np.ndarray] = {}

    def force_ref(t: float) -> np.ndarray:
        return (1.0 - quintic(t, t_unload, t_a - 0.02)[0]) * f_start["HR"]

    base = FrameMotionTask("base_link", "pose", kp=100.0, kd=20.0, reference=base_ref)
    swing = FrameMotionTask("HR_FOOT", "position", kp=400.0, kd=40.0, reference=foot_ref)
    unload = ContactForceTask("HR", reference=force_ref)
    wbid = WholeBodyID(fb, FEET, [[base, swing], unload], mu=MU, tau_max=TAU_MAX)
    last: dict[str, np.ndarray] = {}

    def law(tk: float, xk: np.ndarray) -> np.ndarray:
        unload.active = t_unload <= tk < t_a
        if unload.active and "HR" not in f_start:
            f_start["HR"] = last["forces"][3].copy()
        res = wbid.solve(xk[:nq], xk[nq:], tk)
        last["forces"] = res.forces
        return res.tau

    dt = 1.0 / args.rate
    phases = [(FEET, 0.0, t_a), (FEET[:3], t_a, t_b), (FEET, t_b, t_end)]
    x = np.concatenate([q0, np.zeros(fb.nu)])
    ts, xs, us, stances, solves = [], [], [], [], []
    wall = time.perf_counter()
    for feet, start, stop in phases:
        wbid.set_stance(feet)
        if len(feet) == 4 and start > 0:        # touch-down: inelastic impact of all feet
            x = np.concatenate([x[:nq], fb.impact(x[:nq], x[nq:], feet)[0]])
        t = start + dt * np.arange(int(round((stop - start) / dt)) + 1)

        def timed(tk: float, xk: np.ndarray) -> np.ndarray:
            t0 = time.perf_counter()
            out = law(tk, xk)
            solves.append(time.perf_counter() - t0)
            return out

        sim = simulate(fb.model(feet), x, t, policy=timed, rtol=1e-10, atol=1e-10)
        ts.append(sim.t[:-1])
        xs.append(sim.x[:-1])
        us.append(sim.u)
        stances += [feet] * (len(t) - 1)
        x = sim.x[-1]
    wall = time.perf_counter() - wall
    t, xx, tau = np.concatenate(ts), np.vstack(xs), np.vstack(us)

    # ---- measured quantities (from the plant, not from the controller)
    base_err = np.array([xk[:3] - base_ref(tk)[0][0] for tk, xk in zip(t, xx)])
    rot_err = np.array([2 * np.linalg.norm(xk[4:7]) for xk in xx])   # |angle|, identity target
    foot = np.array([fb.contact_positions(xk[:nq], ["HR"])[0] for xk in xx])
    want = np.array([foot_ref(tk)[0] for tk in t])
    forces = np.full((len(t), 4, 3), np.nan)
    for k, (xk, uk, feet) in enumerate(zip(xx, tau, stances)):
        _, f = fb.constrained_dynamics(xk[:nq], xk[nq:], uk, feet)
        forces[k, :len(feet)] = f.reshape(-1, 3)
    drifts = np.array([np.abs(fb.contact_positions(xk[:nq], FEET[:3]) - feet0[:3]).max()
                       for xk in xx])
    drift = drifts.max()
    fn, ft = forces[..., 2], np.linalg.norm(forces[..., :2], axis=-1)
    fmax = np.abs(forces[..., :2]).max(axis=-1)
    swing_mask = (t >= t_a) & (t < t_b)
    print(f"{len(t)} WBID solves at {args.rate:.0f} Hz: median {1e3 * np.median(solves):.2f} ms,"
          f" max {1e3 * np.max(solves):.2f} ms; simulation wall time {wall:.1f} s")
    print(f"base position error after the shift: max {1e3 * np.abs(base_err[t > t_a]).max():.4f}"
          f" mm; orientation error max {1e3 * rot_err.max():.4f} mrad")
    print(f"swing foot: tracking error max {1e3 * np.abs(foot - want)[swing_mask].max():.4f} mm"
          f", apex {1e3 * (foot[:, 2].max() - feet0[3, 2]):.2f} mm, placed "
          f"{1e3 * (foot[-1, 0] - feet0[3, 0]):.2f} mm forward")
    cone = np.nanmax(fmax - MU * fn)
    print(f"stance feet drift max {drift:.1e} m; min normal force {np.nanmin(fn):.2e} N; "
          f"max (|F_t,k| - mu F_n) {cone:.2e} N (mu = {MU}); HR force at lift-off "
          f"{np.abs(forces[t < t_a][-1, 3]).max():.1e} N; max |tau| {np.abs(tau).max():.3f} "
          f"N m (limit {TAU_MAX})")
    ok = bool(drift < 1e-6 and np.abs(foot - want)[swing_mask].max() < 3e-3
              and np.abs(base_err[t > t_a]).max() < 1e-3 and np.nanmin(fn) > -1e-9
              and cone <= 1e-9 and np.abs(tau).max() <= TAU_MAX + 1e-9)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 1, figsize=(8, 11), sharex=True)
    for ax in axes:
        for edge in (t_a, t_b):
            ax.axvline(edge, color="0.7", linewidth=0.8)
    for k, lab in enumerate("xyz"):
        axes[0].plot(t, 1e3 * base_err[:, k], label=f"base {lab} error")
    axes[0].plot(t, 1e3 * rot_err, "k--", label="orientation error [mrad]")
    axes[0].set_ylabel("base error [mm]")
    axes[0].set_title("Solo12 under prioritised whole-body inverse dynamics: shift, step, hold")
    axes[0].legend(fontsize=8, ncol=2)
    axes[1].plot(t, 1e3 * (foot[:, 0] - feet0[3, 0]), label="HR x (from start)")
    axes[1].plot(t, 1e3 * (foot[:, 2] - feet0[3, 2]), label="HR z")
    axes[1].plot(t, 1e3 * (want[:, 0] - feet0[3, 0]), "k:", label="reference")
    axes[1].plot(t, 1e3 * (want[:, 2] - feet0[3, 2]), "k:")
    err = np.linalg.norm(foot - want, axis=1)
    axes[1].plot(t, 1e4 * err, label="tracking error x 10 [mm]")
    axes[1].set_ylabel("swing foot [mm]")
    axes[1].legend(fontsize=8, ncol=2)
    for k, foot_name in enumerate(FEET):
        line = axes[2].plot(t, fn[:, k], label=f"{foot_name} F_n")[0]
        axes[2].plot(t, ft[:, k], color=line.get_color(), linestyle=":", label="|F_t|")
        axes[2].plot(t, MU * fn[:, k], color=line.get_color(), linestyle="--", linewidth=0.7,
                     label="mu F_n" if k == 0 else None)
    axes[2].set_ylabel("ground force [N]")
    axes[2].set_ylim(-0.5, 1.45 * np.nanmax(fn))
    axes[2].legend(fontsize=7, ncol=5, loc="upper center")
    axes[3].plot(t, tau, linewidth=0.8)
    axes[3].axhline(TAU_MAX, color="k", linestyle="--")
    axes[3].axhline(-TAU_MAX, color="k", linestyle="--")
    axes[3].set_ylabel("joint torques [N m]")
    axes[3].set_xlabel("t [s]")
    fig.tight_layout()
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "quadruped_wbid.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"figure: {path}")
    return 0 if ok else 1


def run(outdir: Path) -> DemoResult:
    """The step at a 250 Hz controller rate; ok when every check of ``main`` passes.

    Skipped when the ``example-robot-data`` package (the Solo12 URDF; in the ``test`` extra,
    130 MB) is not installed."""
    try:
        importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return DemoResult("wbid", False, [], [], skipped="needs the Solo12 URDF of "
                          "example-robot-data: pip install example-robot-data")
    buf = io.StringIO()
    with redirect_stdout(buf):
        code = main(["--rate", "250", "--out", str(outdir)])
    lines = [ln for ln in buf.getvalue().splitlines() if not ln.startswith("figure:")]
    return DemoResult("wbid", code == 0, lines, [Path(outdir) / "quadruped_wbid.png"])


if __name__ == "__main__":
    sys.exit(main())
