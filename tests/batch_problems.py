"""Problem and scenario factories for tests/test_batch.py (importable by worker processes)."""

import casadi as ca
import numpy as np

from models.cartpole import cartpole
from ocp.mpc import MPC
from ocp.problem import OCP

N_SWINGUP = 60


def swingup() -> OCP:
    """Kelly's cart-pole swing-up (P1 of benchmarks/PROBLEMS.md) with the force limit as a
    problem parameter ``u_max`` and the pole mass as the model parameter ``m2``."""
    ocp = OCP(cartpole(), N=N_SWINGUP, T=2.0)
    umax = ocp.parameter("u_max", 1, 20.0)
    ocp.running_cost(ocp.u**2)
    ocp.initial_state([0.0, 0.0, 0.0, 0.0])
    ocp.final_state([1.0, np.pi, 0.0, 0.0])
    ocp.set_bounds("F", -100.0, 100.0)
    ocp.subject_to(ocp.u - umax <= 0)
    ocp.subject_to(-ocp.u - umax <= 0)
    return ocp


def stabilise(params):
    """P2-like cart-pole stabilisation from an offset ``angle`` with the plant's pole mass
    ``m2`` (the controller keeps the nominal 0.3 kg) and seeded measurement noise."""
    ocp = OCP(cartpole(), N=20, T=1.0)
    xr = ocp.parameter("x_ref", 4, [0.0, np.pi, 0.0, 0.0])
    q = ca.DM(np.diag([1.0, 10.0, 0.1, 0.1]))
    e = ocp.x - xr
    ocp.stage_cost(ca.bilin(q, e, e) + 0.01 * ocp.u**2)   # P2's plain sum over the stages
    ocp.terminal_cost(10 * ca.bilin(q, ocp.xf - xr, ocp.xf - xr))
    mpc = MPC(ocp, scheme="rti", reference="x_ref")
    return {"plant": cartpole(m2=params["m2"]), "controller": mpc,
            "x0": [0.0, np.pi - params["angle"], 0.0, 0.0], "duration": 3.0,
            "integrator": "rk4", "measurement_noise": [1e-3, 1e-3, 0.0, 0.0],
            "seed": int(params["seed"]),
            "success": lambda log: abs(log.x[-1, 1] - np.pi) < 0.05 and log.failures == 0}


def rows_or_exit(settings, chunk):
    """A chunk task for the worker pool: one row per set, but the worker process exits with
    code 3 (no clean-up, like a crash) on a set with ``die`` = 1."""
    import os

    rows = []
    for params in chunk:
        if params["die"] == 1.0:
            os._exit(3)
        rows.append({**params, "status": "ok", "success": True, "pid": os.getpid()})
    return rows


def rows_or_raise(settings, chunk):
    """A chunk task that raises a foreign exception (a bug in user code) on ``die`` = 1."""
    if any(p["die"] == 1.0 for p in chunk):
        raise ZeroDivisionError("division by zero in user code")
    return [{**p, "status": "ok", "success": True} for p in chunk]


def block_forever(settings, chunk):
    """A chunk task that never returns (for killing its parent)."""
    import time

    while True:
        time.sleep(0.1)


def no_x0(params):
    """A scenario without an initial state."""
    return {"plant": None, "controller": None, "duration": 1.0}
