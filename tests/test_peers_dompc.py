"""Ports of do-mpc's examples (examples/peers/dompc_*.py) against do-mpc's own closed loops.

The peer values were re-run with do-mpc 5.1.2 (CasADi 3.8.2, IPOPT) by
``benchmarks/peers/dompc_cstr.py``, ``dompc_batch_bioreactor.py`` and
``dompc_oscillating_masses.py`` (see benchmarks/peers/VALUES_dompc.md) and are recorded here:
do-mpc need not be installed. Each test runs the example's full closed loop (do-mpc's number of
steps) with the toolbox's default solver settings. Tolerances: 1e-6 relative (do-mpc solves each
step with IPOPT to tol 1e-8, far inside it), except where stated.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

PEERS = Path(__file__).resolve().parents[1] / "examples" / "peers"

OSCILLATING_X_FINAL = [0.024194357932144136, -0.019494846708412037, 0.006957287832426013,
                       0.03664078662847764]
OSCILLATING_COST = 147.45175875790167
"""do-mpc 5.1.2, benchmarks/peers/dompc_oscillating_masses.py: x_50 and Σ_{k<50} |x_k|²."""
BIOREACTOR_X_FINAL = [3.699999928619315, 0.00016045648891359704, 1.6818834486725462,
                      123.95509637310919]
BIOREACTOR_X_S_MAX = 3.6999999461938975
"""do-mpc 5.1.2, benchmarks/peers/dompc_batch_bioreactor.py: x_150 and max_k X_s,k."""
CSTR_X_FINAL = [0.7048881272425112, 0.5999989757577824, 139.98739987688626, 138.87795172984082]
CSTR_COST = 0.014078317853511166
"""do-mpc 5.1.2, benchmarks/peers/dompc_cstr.py (nominal): x_50 and Σ_{k<50} (C_b,k - 0.6)²."""
DIP_J = 110.29027367327741
DIP_THETA_FINAL = [6.322721684877561, 6.366553851674934]
"""do-mpc 5.1.2, benchmarks/peers/dompc_dip.py: the first MPC step's objective and predicted
θ₁, θ₂ (rad) at the end of the horizon (IPOPT, tol 1e-8, from do-mpc's guess)."""


def _port(stem: str):
    name = f"peers_{stem}"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, PEERS / f"{stem}.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


def _all_converged(log) -> bool:
    """Every step solved: status 0, or 1 only for the MPC's prediction-gap check (the plan's
    first step against the CVODES plant, which the bioreactor's nearly exhausted substrate
    trips around t = 82 h; the solve converged there too)."""
    status = log.extras["status"]
    gap_only = [s.startswith("degraded: prediction gap") for s in log.statuses]
    return bool(np.all((status == 0) | ((status == 1) & np.array(gap_only))))


def test_oscillating_masses_closed_loop_is_dompcs(tmp_path):
    result = _port("dompc_oscillating_masses").main(tmp_path)
    log = result["log"]
    assert _all_converged(log) and log.x.shape == (51, 4)
    # the states are O(1) and decay to O(1e-2): 1e-6 absolute on the last one
    assert np.all(np.abs(log.x[-1] - OSCILLATING_X_FINAL) <= 1e-6)
    assert abs(float(np.sum(log.x[:50] ** 2)) / OSCILLATING_COST - 1.0) <= 1e-6
    # the plant is the discrete model itself: x_{k+1} = A x_k + B u_k, re-applied with numpy
    A = np.array([[0.763, 0.460, 0.115, 0.020], [-0.899, 0.763, 0.420, 0.115],
                  [0.115, 0.020, 0.763, 0.460], [0.420, 0.115, -0.899, 0.763]])
    B = np.array([0.014, 0.063, 0.221, 0.367])
    assert np.allclose(log.x[1:], log.x[:-1] @ A.T + np.outer(log.u[:, 0], B), atol=1e-12)
    assert np.all(np.abs(log.u) <= 0.5 + 1e-9)


def test_batch_bioreactor_closed_loop_is_dompcs_with_the_rate_cost(tmp_path):
    result = _port("dompc_batch_bioreactor").main(tmp_path)
    log = result["log"]
    assert _all_converged(log) and log.x.shape == (151, 4)
    scale = np.maximum(1.0, np.abs(BIOREACTOR_X_FINAL))
    assert np.all(np.abs(log.x[-1] - BIOREACTOR_X_FINAL) <= 1e-6 * scale)
    # X_s <= 3.7 held by the CVODES plant, as do-mpc holds it (its max: 3.7 - 5e-8)
    assert log.x[:, 0].max() <= 3.7 + 1e-7
    assert abs(log.x[:, 0].max() - BIOREACTOR_X_S_MAX) <= 1e-6


def test_cstr_closed_loop_is_dompcs_nominal(tmp_path):
    port = _port("dompc_cstr")
    result = port.main(tmp_path)
    log = result["log"]
    assert _all_converged(log) and log.x.shape == (51, 4)
    tol = port.TOLERANCE  # stated and explained in the example (Q_dot is nearly free)
    assert abs(result["stage cost sum"] / CSTR_COST - 1.0) <= tol["cost (relative)"]
    gap = np.abs(log.x[-1] - CSTR_X_FINAL)
    assert np.all(gap[:2] <= tol["C_a, C_b [mol/l]"])
    assert np.all(gap[2:] <= tol["T_R, T_K [°C]"])
    # the hard bounds hold in the plant: 5 <= F <= 100, -8500 <= Q_dot <= 0, T_K <= 140
    assert np.all((log.u[:, 0] >= 5 - 1e-6) & (log.u[:, 0] <= 100 + 1e-6))
    assert np.all((log.u[:, 1] >= -8500 - 1e-6) & (log.u[:, 1] <= 1e-6))


def _dip_energies(x: np.ndarray) -> tuple[float, float]:
    """do-mpc's E_kin (with its dθ₁ in the second rod's rotational term) and E_pot, typed
    in again: cart 0.6 kg, rods 0.2 kg, 0.5 m."""
    _, t1, t2, dp, w1, w2 = x
    m, L, l, g = 0.2, 0.5, 0.25, 9.80665
    J = m * l**2 / 3
    kin = (0.6 * dp**2 / 2 + m / 2 * ((dp + l * w1 * np.cos(t1))**2 + (l * w1 * np.sin(t1))**2)
           + J / 2 * w1**2 + m / 2 * ((dp + L * w1 * np.cos(t1) + l * w2 * np.cos(t2))**2
                                      + (L * w1 * np.sin(t1) + l * w2 * np.sin(t2))**2)
           + J / 2 * w1**2)
    pot = m * g * l * np.cos(t1) + m * g * (L * np.cos(t1) + l * np.cos(t2))
    return kin, pot


def _dip_rhs(x: np.ndarray, F: float) -> np.ndarray:
    """ẋ of do-mpc's DIP: the Euler-Lagrange equations solved for the accelerations."""
    _, t1, t2, dp, w1, w2 = x
    m, L, l, g = 0.2, 0.5, 0.25, 9.80665
    J = m * l**2 / 3
    h1, h2, h3 = 0.6 + 2 * m, m * l + m * L, m * l
    h4, h5, h6 = m * l**2 + m * L**2 + J, m * l * L, m * l**2 + J
    M = np.array([[h1, h2 * np.cos(t1), h3 * np.cos(t2)],
                  [h2 * np.cos(t1), h4, h5 * np.cos(t1 - t2)],
                  [h3 * np.cos(t2), h5 * np.cos(t1 - t2), h6]])
    b = np.array([h2 * w1**2 * np.sin(t1) + h3 * w2**2 * np.sin(t2) + F,
                  (m * l + m * L) * g * np.sin(t1) - h5 * w2**2 * np.sin(t1 - t2),
                  h5 * w1**2 * np.sin(t1 - t2) + m * l * g * np.sin(t2)])
    return np.concatenate([[dp, w1, w2], np.linalg.solve(M, b)])


def test_dip_swing_up_ocp_is_dompcs(tmp_path):
    from scipy.integrate import solve_ivp

    result = _port("dompc_dip").main(tmp_path)
    traj, colloc = result["traj"], result["collocation"]
    assert traj.converged and colloc.converged
    # the same discrete problem (Radau IIA 3 stages per 0.04 s, obstacle at the nodes), IPOPT
    # to tol 1e-8 on both sides: 1e-6 relative
    assert abs(traj.cost / DIP_J - 1.0) <= 1e-6
    np.testing.assert_allclose(traj.x[-1, 1:3], DIP_THETA_FINAL, atol=1e-4)
    # collocation also holds the obstacle at the collocation points: a smaller feasible set,
    # a cost at most 2e-5 above (measured 1.2e-5: the second rod's tip grazes it at t ≈ 2.2 s)
    assert DIP_J * (1 - 1e-9) <= colloc.cost <= DIP_J * (1 + 2e-5)
    # the cost recomputed here from the nodes: Σ_k stage + terminal + 0.1 Σ_k Δu² (u_{-1} = 0)
    x, F = traj.x, traj.u[:100, 0]
    stage = sum(-_dip_energies(x[k])[1] + 10 * (x[k, 0] + 0.8) ** 2 for k in range(100))
    kin, pot = _dip_energies(x[100])
    rate = 0.1 * np.sum(np.diff(np.concatenate([[0.0], F])) ** 2)
    assert stage + kin - pot + rate == pytest.approx(traj.cost, rel=1e-9)   # same numbers
    assert np.all(np.abs(F) <= 4 + 1e-6)
    # the obstacle at the nodes (5 % margin on r = 0.3 m around (0, 0.6) m)
    t1, t2 = x[:, 1], x[:, 2]
    tips = [(x[:, 0], 0 * t1), (x[:, 0] + 0.5 * np.sin(t1), 0.5 * np.cos(t1)),
            (x[:, 0] + 0.5 * np.sin(t1) + 0.5 * np.sin(t2), 0.5 * np.cos(t1) + 0.5 * np.cos(t2))]
    for px, py in tips:
        assert np.all(np.hypot(px, py - 0.6) - 0.315 >= -1e-6)
    # validation's verdict checked by scipy: restarted at every node, one step of 0.04 s
    # under the held force misses the next node by more than validation's 1e-3 of dθ₁'s range
    # (so the open-loop plan is not a trajectory of the plant), while the angles agree to
    # 2e-3 rad (the model is the same)
    one_step = np.array([solve_ivp(lambda _, s, Fk=F[k]: _dip_rhs(s, Fk), (0, 0.04), x[k],
                                   rtol=1e-10, atol=1e-10).y[:, -1] - x[k + 1]
                         for k in range(100)])
    assert np.max(np.abs(one_step[:, 1:3])) < 2e-3
    assert np.max(np.abs(one_step[:, 4])) > 1e-3 * np.max(np.abs(x[:, 4]))
    assert not traj.ok and not traj.validation.ok
    # ... and the re-simulations ran to the end (IDAS, z made consistent at every segment):
    # without the offset of z0 in models.integrators.idas, IDACalcIC failed on [1.72, 1.76] s
    # of the collocation solution, from an exactly consistent z
    assert traj.validation.error == "" and colloc.validation.error == ""
