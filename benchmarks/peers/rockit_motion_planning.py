"""rockit's motion planning (examples/motion_planning.py of meco-group/rockit), written again
with rockit's API: a kinematic bicycle (wheelbase 1 m) from (0, 0), heading π/2, to (0, 10) m
around a round obstacle (centre (0.2, 5) m, radius 1 m), minimising T + ∫ x² dt with a free
final time (guess 10 s), 0 <= V <= 1 m/s, |δ| <= π/6; multiple shooting with N = 20 intervals
of M = 4 RK4 steps, rockit's initial guess (x = 0, y = t, θ = π/2, V = 1), IPOPT. Run in
benchmarks/peers/.venv-rockit; prints one JSON line."""

from __future__ import annotations

import importlib.metadata
import sys

from casadi import cos, sin, sumsqr, tan, vertcat
from numpy import pi
from reference import median_time, report, rockit_config, rockit_configure, timed
from rockit import FreeTime, MultipleShooting, Ocp


def build() -> tuple[Ocp, list]:
    """rockit's statement; returns (ocp, [x, y, theta, delta, V])."""
    # --- problem ---
    ocp = Ocp(T=FreeTime(10.0))
    x = ocp.state()
    y = ocp.state()
    theta = ocp.state()
    delta = ocp.control()
    V = ocp.control()
    L = 1
    ocp.set_der(x, V * cos(theta))
    ocp.set_der(y, V * sin(theta))
    ocp.set_der(theta, V / L * tan(delta))
    ocp.subject_to(ocp.at_t0(x) == 0)
    ocp.subject_to(ocp.at_t0(y) == 0)
    ocp.subject_to(ocp.at_t0(theta) == pi / 2)
    ocp.subject_to(ocp.at_tf(x) == 0)
    ocp.subject_to(ocp.at_tf(y) == 10)
    ocp.set_initial(x, 0)
    ocp.set_initial(y, ocp.t)
    ocp.set_initial(theta, pi / 2)
    ocp.set_initial(V, 1)
    ocp.subject_to(0 <= (V <= 1))
    ocp.subject_to(-pi / 6 <= (delta <= pi / 6))
    p0 = vertcat(0.2, 5)
    r0 = 1
    p = vertcat(x, y)
    ocp.subject_to(sumsqr(p - p0) >= r0**2)
    ocp.add_objective(ocp.T)
    ocp.add_objective(ocp.integral(x**2))
    ocp.solver("ipopt")
    ocp.method(MultipleShooting(N=20, M=4, intg="rk"))
    # --- end problem ---
    return ocp, [x, y, theta, delta, V]


if __name__ == "__main__":
    config = rockit_config(sys.argv[1:])
    build_s, (ocp, (x, y, theta, delta, V)) = timed(build)
    rockit_configure(ocp, config)
    first_s, sol = timed(ocp.solve)
    solve_s, sol = median_time(ocp.solve)
    _, xs = sol.sample(x, grid="control")
    _, ys = sol.sample(y, grid="control")
    _, ds = sol.sample(delta, grid="control")
    _, Vs = sol.sample(V, grid="control")
    report("rockit", importlib.metadata.version("rockit-meco"), config=config,
           objective=float(sol.value(ocp.objective)), T=float(sol.value(ocp.T)), x=xs, y=ys,
           delta=ds[:-1], V=Vs[:-1], build_s=build_s + first_s - solve_s, solve_s=solve_s)
