"""The Aerosonde climbing 30 m while turning 90° right, from wings-level trim, in 8 s
==================================================================================


Model: ``models.fixedwing.aerosonde()`` (Beard & McLain, "Small Unmanned Aircraft", 2012,
chapters 3-5, appendix E parameters), trimmed at 25 m/s straight and level with
``models.fixedwing.trim``. Goal: the same trim 30 m higher with heading +90° (north and east
free). min ∫ Σ ((u - u_trim)/range)² + 0.01 |ω|² dt with airspeed in [18, 35] m/s, angle of
attack in [-5°, 12°], sideslip within ±5°, roll within ±60°; Legendre collocation of degree 4
(the roll mode is fast, about 0.05 s: one RK4 step per 0.13 s interval would be unstable),
N = 60, IPOPT; validated by simulation. With ``compare`` also solved with degree 5 and N = 40
(two converged collocations of one continuous problem: the objectives agree to ~1e-8).

Run: python examples/fixedwing_climb_turn.py [OUTDIR] -> OUTDIR/fixedwing_climb_turn.png
"""

import sys
from pathlib import Path

import casadi as ca
import numpy as np

from models import fixedwing as fw
from ocp import OCP, Collocation, solve

CLIMB, TURN, AIRSPEED, DURATION = 30.0, np.pi / 2, 25.0, 8.0
"""Altitude gain (m), heading change (rad, right), trim airspeed (m/s), duration (s)."""


def climb_and_turn(N: int = 60) -> OCP:
    """From trim at AIRSPEED to the same trim CLIMB higher and turned by TURN."""
    model = fw.aerosonde()
    tr = fw.trim(model, AIRSPEED)
    ocp = OCP(model, N=N, T=DURATION, name="fixedwing climb turn")
    span = np.asarray(model.u_ub) - np.asarray(model.u_lb)
    x = ocp.x
    ocp.running_cost(sum(((ocp.u[i] - tr.u[i]) / span[i]) ** 2 for i in range(4))
                     + 0.01 * (x[9] ** 2 + x[10] ** 2 + x[11] ** 2))
    va = ca.sqrt(x[3] ** 2 + x[4] ** 2 + x[5] ** 2)
    ocp.path_constraint(va, 18.0, 35.0, name="airspeed")
    ocp.path_constraint(ca.atan2(x[5], x[3]), np.radians(-5.0), np.radians(12.0), name="alpha")
    ocp.path_constraint(ca.asin(x[4] / va), np.radians(-5.0), np.radians(5.0), name="beta")
    ocp.set_bounds("phi", -np.radians(60.0), np.radians(60.0))
    ocp.initial_state(tr.x)
    goal = tr.x.copy()
    goal[[0, 1]] = np.nan                       # north and east free
    goal[2], goal[8] = -CLIMB, TURN             # down = -altitude; heading
    ocp.final_state(goal)
    s = np.linspace(0.0, 1.0, N + 1)            # guess: a climbing circular arc
    radius = AIRSPEED * DURATION / TURN
    guess = np.tile(tr.x, (N + 1, 1))
    guess[:, 0], guess[:, 1] = radius * np.sin(TURN * s), radius * (1 - np.cos(TURN * s))
    guess[:, 2], guess[:, 8] = -CLIMB * s, TURN * s
    ocp.guess(x=guess, u=tr.u)
    ocp.scale(x=np.r_[np.full(3, 50.0), np.full(3, 10.0), np.ones(6)], u=span)
    return ocp


def main(outdir: Path, compare: bool = True, N: int = 60) -> dict:
    """Solve (without SX expansion: builds 4x faster), validate, plot; ``compare``: degree 5."""
    traj = solve(climb_and_turn(N), Collocation(4), expand=False)
    report = traj.validate()
    print(f"fixed-wing climb and turn: objective {traj.cost:.9g}, "
          f"{traj.stats['iterations']} iterations\n{report.summary()}")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    traj.plot(outdir / "fixedwing_climb_turn.png", report=report,
              title="Aerosonde climbing 30 m and turning 90° in 8 s: states and inputs")
    result = {"traj": traj, "report": report, "objective": traj.cost,
              "peak roll [deg]": float(np.degrees(np.max(np.abs(traj.x[:, 6])))),
              "figures": [outdir / "fixedwing_climb_turn.png"],
              "checks": {"converged and validated by simulation": report.ok}}
    if compare:
        other = solve(climb_and_turn(40), Collocation(5), expand=False)
        result["degree 5, N = 40 objective"] = other.cost
        result["checks"]["degree 5, N = 40 validated"] = other.validate().ok
    return result


if __name__ == "__main__":
    result = main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "out")
    failed = [check for check, passed in result["checks"].items() if not passed]
    if failed:
        sys.exit(f"{Path(sys.argv[0]).name}: checks failed: {failed}")
