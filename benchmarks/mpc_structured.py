"""Structured (Riccati) QP path against condensing, where condensing should stop paying.

Cases: the quadrotor case of ``benchmarks/mpc.py`` (nx = 13, nu = 4, N = 20) and a 7-DOF arm
(``models.robots.planar(7)``: nx = 14, nu = 7, |τ| <= 30 N m, joint tracking of a sinusoid,
N = 20 stages of 0.02 s, ``--arm-n`` for others, plant RK4 with 10 substeps). Each
controller is ``ocp.MPC`` RTI (QP data by the SX virtual machine: a JIT of the condensed
quadrotor QP takes minutes), in three QP forms:

  * ``condensed``: the dense QP in the controls, DAQP;
  * ``sparse``: the stage-structured sparse QP, qrqp (sparse QR active set);
  * ``riccati``: the same sparse QP solved by ``solvers.riccati``'s interior point (Riccati
    Newton steps) in its C implementation (``solvers.riccati_c``, the default when a C
    compiler is found), ``MPC(qp_solver="riccati")``;
  * ``riccati-casadi``: the same method in its CasADi implementation (stage Functions in the
    VM driven from Python, the fallback without a compiler).

Printed per case and form: build time, median and max step time over ``--steps`` closed-loop
steps, fallback steps and the closed-loop cost Σ l(x_k, u_k) relative to the condensed one.

Run: python benchmarks/mpc_structured.py [--steps 60]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

_HERE = Path(__file__).resolve().parent
if str(_HERE) not in sys.path:
    sys.path.insert(0, str(_HERE))

FORMS = {"condensed": {"condensing": True, "qp_solver": "daqp"},
         "sparse": {"condensing": False, "qp_solver": "qrqp"},
         "riccati": {"qp_solver": "riccati"},
         "riccati-casadi": {"qp_solver": "riccati", "qp_options": {"implementation": "casadi"}}}


def arm_case(N: int) -> dict[str, Any]:
    """The 7-DOF planar arm tracking a joint sinusoid from rest."""
    from models import robots
    from ocp import OCP

    model = robots.planar(7, tau_max=30.0).model()
    dt = 0.02
    q0 = np.linspace(0.3, -0.3, 7)

    def ref(t: float) -> np.ndarray:
        w = 2 * np.pi / 4.0
        return np.concatenate([q0 + 0.3 * np.sin(w * t), 0.3 * w * np.cos(w * t) * np.ones(7)])

    ocp = OCP(model, N=N, T=N * dt)
    r = ocp.parameter("ref", 14, ref(0.0))
    e, wt = ocp.x - r, ca.DM([100.0] * 7 + [1.0] * 7)
    ocp.running_cost(ca.dot(e, wt * e) + 1e-3 * ca.sumsqr(ocp.u))
    ocp.terminal_cost(10 * N * dt * ca.dot(e, wt * e))
    plant = model.discretize(dt, "rk4", 10)
    return {"name": f"7-DOF arm, N = {N}", "ocp": ocp, "x0": np.concatenate([q0, np.zeros(7)]),
            "reference": lambda t: np.array([ref(t + k * dt) for k in range(N + 1)]),
            "plant": lambda x, u: np.array(plant(x, u, model.p_nominal)).ravel(), "dt": dt}


def quad() -> dict[str, Any]:
    """The quadrotor case of ``benchmarks/mpc.py``."""
    import mpc as bench

    case = bench.quad_case()
    return {"name": f"quadrotor, N = {case.N}", "ocp": case.ocp, "x0": case.x0,
            "reference": lambda t: bench._quad_ref(t, case), "dt": case.dt,
            "plant": lambda x, u: np.array(case.plant(x, u, case.p_plant)).ravel()}


def run(case: dict[str, Any], form: str, steps: int) -> dict[str, Any]:
    """One closed loop of ``case`` with the QP ``form``."""
    from ocp import MPC

    t0 = time.perf_counter()
    mpc = MPC(case["ocp"], scheme="rti", reference="ref", **FORMS[form])
    build = time.perf_counter() - t0
    x, times, cost, fails = case["x0"].copy(), [], 0.0, 0
    for k in range(steps):
        t = k * case["dt"]
        R = case["reference"](t)
        s = time.perf_counter()
        u = mpc.step(x, t, reference=R)
        times.append(time.perf_counter() - s)
        fails += int(mpc.last.fallback)
        cost += mpc.last.stage_cost
        x = case["plant"](x, u)
    return {"build_s": build, "median_ms": 1e3 * float(np.median(times[1:])),
            "max_ms": 1e3 * float(np.max(times[1:])), "fails": fails, "cost": cost}


def main(argv: list[str] | None = None) -> int:
    """Run every case and form; print one table per case."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=60)
    parser.add_argument("--arm-n", type=int, nargs="*", default=[20],
                        help="horizons of the arm case (the condensed build grows as N²)")
    args = parser.parse_args(argv)
    for make in [quad] + [lambda n=n: arm_case(n) for n in args.arm_n]:
        case = make()
        rows = {form: run(case, form, args.steps) for form in FORMS}
        ref = rows["condensed"]["cost"]
        print(f"\n{case['name']}: {args.steps} RTI steps")
        print(f"{'QP form':14s} {'build s':>8s} {'median ms':>10s} {'max ms':>8s} "
              f"{'fail':>5s} {'cost/condensed - 1':>19s}")
        for form, r in rows.items():
            print(f"{form:14s} {r['build_s']:8.2f} {r['median_ms']:10.3f} {r['max_ms']:8.2f} "
                  f"{r['fails']:5d} {r['cost'] / ref - 1:19.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
