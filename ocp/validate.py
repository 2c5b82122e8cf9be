"""Validation of a trajectory by re-simulation and by checking its constraints on a fine grid.

``validate(traj)`` integrates the model from ``traj.x[0]`` with the trajectory's own control
polynomials (``traj.u_interp``, reproduced exactly inside the integrator) using CVODES at tight
tolerances, compares the result with the trajectory's states at the nodes and, through
``traj.x_interp``, on a fine grid, and checks the state and control bounds and every
``PathConstraint`` on that grid (between the nodes too). A DAE model (``model.nz``) is
integrated with IDAS, its algebraic states made consistent at each segment start; a
discrete model (``Model.discrete``) is re-applied exactly, x_{k+1} = F(x_k, u_k, p), and
checked at its samples (no fine grid).

How the tolerances are chosen (all can be set by the caller):
  * State deviation: a transcription with N intervals has a discretisation error, so the
    simulated truth never equals the solution exactly. State i passes when
    ``max |x_sim,i - x_traj,i| <= atol + rtol * scale_i`` at the nodes and on the fine grid,
    with ``scale_i = max_k |x_i(t_k)|`` the state's peak magnitude. Defaults ``rtol = 1e-3``
    (0.1 % of the state's size) and ``atol = 1e-6`` (in the state's unit, so that states which
    stay at zero are judged absolutely). An unstable system amplifies the discretisation error
    along the horizon; ``restart=True`` restarts every interval from the trajectory's node and so
    measures the local (one-interval) error instead.
  * Bounds and path constraints: a violation passes when it is at most
    ``bound_tol * max(1, |bound|)`` (default ``bound_tol = 1e-6``, the solver's feasibility
    level). They are checked on the trajectory itself (nodes and interpolation on the fine
    grid); the worst violation of the simulated states is reported alongside for information.
  * Node controls: ``traj.u`` must be what is simulated, i.e. ``traj.u_interp`` sampled at
    the nodes (each interval's start for (K-1, nu) controls). Control j passes when
    ``max |u_j - u_interp,j(t_k)| <= control_tol * max(1, max_k |u_j|)`` (default
    ``control_tol = 1e-6``: both come from the same solution, so they agree to rounding; a
    mismatch means the arrays were changed or built inconsistently, e.g. a zeroed ``u``).
  * A trajectory whose solver did not converge fails.

The report and its checks are defined in ``ocp.validation_report`` (re-exported here).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from models.integrators import cvodes, idas
from ocp.errors import DimensionError, InvalidInputError
from ocp.terms import rate_checks
from ocp.trajectory import PathConstraint, Trajectory
from ocp.trajectory_methods import register_method
from ocp.validation_report import BoundCheck, ControlCheck, StateCheck, ValidationReport

__all__ = ["BoundCheck", "ControlCheck", "PathConstraint", "StateCheck", "ValidationReport",
           "validate"]


OPEN_LOOP_GROWTH = 10.0
"""A deviation from x(0) this many times the summed one-interval errors is open-loop growth."""


# ---------------------------------------------------------------------- simulation
@lru_cache(maxsize=32)
def _segment_integrator(model: Any, degree: int, n_sub: int, tol: float) -> ca.Function:
    """F(x0, c, offset, h, p) -> x at tau = 1/n_sub, ..., 1 of one segment, (nx, n_sub).

    The control on the segment is u(s) = sum_j c[:, j] * s**j with s = offset + tau * h, so
    the integrator reproduces a piece of a ``PiecewisePolynomial`` exactly.
    """
    nx, nu, n_p = model.nx, model.nu, model.np
    x = ca.SX.sym("x", nx)
    c = ca.SX.sym("c", nu * (degree + 1))
    off = ca.SX.sym("offset")
    h = ca.SX.sym("h")
    p = ca.SX.sym("p", n_p)
    tau = ca.SX.sym("tau")
    s = off + tau * h
    cm = ca.reshape(c, nu, degree + 1)
    u = cm[:, degree] if nu else ca.SX(0, 1)
    for j in range(degree - 1, -1, -1):
        u = u * s + cm[:, j]
    grid = [float(v) for v in np.linspace(0.0, 1.0, n_sub + 1)[1:]]
    xm, cm_, om, hm, pm = (ca.MX.sym(n, k) for n, k in
                           (("x", nx), ("c", nu * (degree + 1)), ("o", 1), ("h", 1), ("p", n_p)))
    nz = int(getattr(model, "nz", 0) or 0)
    if nz:     # a DAE: IDAS, z started from its consistent value at the segment start
        z = ca.SX.sym("z", nz)
        ode, alg = model.f_dae(x, z, u, p)
        dae = {"x": x, "z": z, "t": tau, "p": ca.vertcat(c, off, h, p), "ode": h * ode,
               "alg": alg}
        integ = idas(f"{model.name}_validate", dae, grid, rtol=tol, atol=tol,
                     max_num_steps=20000)
        u0 = ca.Function("u0", [c, off, h], [ca.substitute(u, tau, 0)])(cm_, om, hm)
        z0 = model.z_function(xm, u0, pm)
        xf = integ(x0=xm, z0=z0, p=ca.vertcat(cm_, om, hm, pm))["xf"]
    else:
        dae = {"x": x, "t": tau, "p": ca.vertcat(c, off, h, p), "ode": h * model.f(x, u, p)}
        integ = cvodes(f"{model.name}_validate", dae, grid, rtol=tol, atol=tol,
                       max_num_steps=20000)
        xf = integ(x0=xm, p=ca.vertcat(cm_, om, hm, pm))["xf"]
    return ca.Function("segment", [xm, cm_, om, hm, pm], [xf])


def _resolve_params(model: Any, traj: Trajectory, p: Any) -> np.ndarray:
    if p is None and traj.p is not None:
        p = traj.p
    return np.array(ca.DM(model.params(p)).full()).reshape(-1)


@dataclass(frozen=True)
class _Settings:
    rtol: float
    atol: float
    bound_tol: float
    control_tol: float
    sim_tol: float
    n_fine: int
    restart: bool


def _tolerance(name: str, value: Any, positive: bool = False) -> float:
    """A finite tolerance >= 0 (> 0 when ``positive``), or InvalidInputError."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if ok:
        v = float(value)
        ok = bool(np.isfinite(v) and (v > 0 if positive else v >= 0))
    if not ok:
        raise InvalidInputError(f"{name}: expected a finite value {'>' if positive else '>='} 0,"
                                f" got {value!r}")
    return v


def _settings(rtol: Any, tol: Any, atol: Any, bound_tol: Any, control_tol: Any, sim_tol: Any,
              n_fine: Any, restart: Any) -> _Settings:
    if rtol is not None and tol is not None and rtol != tol:
        raise InvalidInputError(f"give rtol or its alias tol, not both ({rtol} vs {tol})")
    rtol_v = _tolerance("rtol", rtol if rtol is not None else (tol if tol is not None else 1e-3))
    integral = isinstance(n_fine, (int, np.integer)) or (
        isinstance(n_fine, (float, np.floating)) and float(n_fine).is_integer())
    if isinstance(n_fine, bool) or not integral or n_fine < 1:
        raise InvalidInputError(f"n_fine: expected an integer >= 1, got {n_fine!r}")
    if not isinstance(restart, (bool, np.bool_)):
        raise InvalidInputError(f"restart: expected True or False, got {restart!r}")
    return _Settings(rtol=rtol_v, atol=_tolerance("atol", atol),
                     bound_tol=_tolerance("bound_tol", bound_tol),
                     control_tol=_tolerance("control_tol", control_tol),
                     sim_tol=_tolerance("sim_tol", sim_tol, positive=True),
                     n_fine=int(n_fine), restart=bool(restart))


def _model_for(traj: Any, model: Any) -> Any:
    if not isinstance(traj, Trajectory):
        raise InvalidInputError(f"traj: expected a Trajectory, got {type(traj).__name__}")
    model = model if model is not None else traj.model
    if model is None:
        raise InvalidInputError("validate: the trajectory has no model; pass model=")
    missing = [a for a in ("nx", "nu", "np", "f", "name", "params") if not hasattr(model, a)]
    if missing:
        raise InvalidInputError(f"validate: model: expected a models.Model, got "
                                f"{type(model).__name__} without {missing}")
    if model.nx != traj.nx or model.nu != traj.nu:
        raise DimensionError(f"validate: model {model.name!r} has (nx, nu) = ({model.nx}, "
                             f"{model.nu}), the trajectory ({traj.nx}, {traj.nu})")
    return model


@dataclass(frozen=True)
class _Simulation:
    t_fine: np.ndarray
    x_sim: np.ndarray
    x_sim_nodes: np.ndarray
    error: str


def _segments(traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Integration segments: the nodes plus the control breaks that are not (nearly) nodes;
    and the index in the segment grid of each node."""
    t, upp = traj.t, traj.u_interp
    eps = 1e-12 * max(1.0, float(np.max(np.abs(t))))
    inner = upp.breaks[(upp.breaks > t[0] + eps) & (upp.breaks < t[-1] - eps)]
    near = np.abs(inner[:, None] - t[None, :]).min(axis=1) <= eps if inner.size else inner
    seg = np.union1d(t, inner[~near]) if inner.size else t.copy()
    return seg, np.searchsorted(seg, t)


def _simulate_discrete(traj: Trajectory, model: Any, pv: np.ndarray,
                       st: _Settings) -> _Simulation:
    """A discrete model re-applied exactly: x_{k+1} = F(x_k, u_k, p) from x_0 (from each
    node with ``restart``); its states exist at the samples only (no fine grid)."""
    t, x = traj.t, np.asarray(traj.x, dtype=float)
    u = np.asarray(traj.u, dtype=float)
    x_sim = np.full_like(x, np.nan)
    x_sim[0] = x[0]
    error = ""
    for k in range(t.size - 1):
        start = x[k] if st.restart else x_sim[k]
        x_sim[k + 1] = np.array(model.f(start, u[k], pv).full()).reshape(-1)
        if not np.all(np.isfinite(x_sim[k + 1])):
            error = f"the re-applied step gave a non-finite state at t = {t[k + 1]:.6g} s"
            break
    return _Simulation(t_fine=t.copy(), x_sim=x_sim, x_sim_nodes=x_sim.copy(), error=error)


def _simulate(traj: Trajectory, model: Any, pv: np.ndarray, st: _Settings) -> _Simulation:
    """CVODES (IDAS for a DAE model) along the segments, with the control polynomial
    reproduced exactly."""
    upp, n_fine = traj.u_interp, st.n_fine
    seg, node_at = _segments(traj)
    n_seg = seg.size - 1
    integ = _segment_integrator(model, upp.degree, n_fine, st.sim_tol)
    t_fine = np.empty(n_seg * n_fine + 1)
    x_sim = np.full((n_seg * n_fine + 1, model.nx), np.nan)
    t_fine[0], t_fine[-1] = seg[0], seg[-1]
    x_sim[0] = traj.x[0]
    x_seg_start = np.full((seg.size, model.nx), np.nan)
    x_seg_start[0] = traj.x[0]
    error = ""
    xk = np.array(traj.x[0], dtype=float)
    node_index = {int(j): i for i, j in enumerate(node_at)}
    for s_i in range(n_seg):
        a, b = seg[s_i], seg[s_i + 1]
        rows = slice(1 + s_i * n_fine, 1 + (s_i + 1) * n_fine)
        t_fine[rows] = a + (b - a) * np.arange(1, n_fine + 1) / n_fine
        if error:
            continue
        if st.restart and s_i in node_index:
            xk = np.array(traj.x[node_index[s_i]], dtype=float)
        k = int(upp.interval(a + 0.5 * (b - a)))
        coeffs = upp.coeffs[k].reshape(-1)  # value index fastest = (nu, d+1) column-major
        try:
            out = np.array(integ(xk, coeffs, a - upp.breaks[k], b - a, pv).full())
        except RuntimeError as exc:
            error = (f"{_simulator_name(model)} failed on [{a:.6g}, {b:.6g}] s: "
                     f"{str(exc).splitlines()[-1][:200]}")
            continue
        if not np.all(np.isfinite(out)):
            error = f"the simulated state became non-finite on [{a:.6g}, {b:.6g}] s"
            continue
        x_sim[rows] = out.T
        xk = out[:, -1].copy()
        x_seg_start[s_i + 1] = xk
    t_fine[-1] = seg[-1]
    return _Simulation(t_fine=t_fine, x_sim=x_sim, x_sim_nodes=x_seg_start[node_at],
                       error=error)


def _state_checks(traj: Trajectory, sim: _Simulation, x_fine: np.ndarray,
                  st: _Settings) -> list[StateCheck]:
    scale = np.max(np.abs(traj.x), axis=0)
    dev_nodes = np.abs(sim.x_sim_nodes - traj.x)
    dev_fine = np.abs(sim.x_sim - x_fine)
    states = []
    for i in range(traj.nx):
        dn = float(np.max(dev_nodes[:, i])) if np.all(np.isfinite(dev_nodes[:, i])) else np.inf
        df = float(np.max(dev_fine[:, i])) if np.all(np.isfinite(dev_fine[:, i])) else np.inf
        if np.isfinite(df):
            t_w = float(sim.t_fine[int(np.argmax(dev_fine[:, i]))])
        else:
            t_w = float(sim.t_fine[int(np.argmax(~np.isfinite(dev_fine[:, i])))])
        if np.isfinite(dn) and dn > df:
            t_w = float(traj.t[int(np.argmax(dev_nodes[:, i]))])
        worst = max(dn, df)
        if scale[i] > 0:
            rel = worst / scale[i]
        else:
            rel = 0.0 if worst == 0 else float("inf")
        allowed = st.atol + st.rtol * float(scale[i])
        states.append(StateCheck(
            name=traj.state_names[i], unit=traj.state_units[i], max_abs_nodes=dn,
            max_abs_fine=df, max_rel=rel, t_worst=t_w, scale=float(scale[i]), allowed=allowed,
            ok=bool(np.isfinite(worst) and worst <= allowed)))
    return states


def _control_checks(traj: Trajectory, st: _Settings) -> list[ControlCheck]:
    """The node controls ``u`` against ``u_interp`` at the nodes (each interval's start for
    (K-1, nu) controls; at the final node the last interval's end value)."""
    times = traj.t if traj.controls_on_nodes else traj.t[:-1]
    simulated = traj.u_at(times)
    if simulated.ndim == 1:
        simulated = simulated.reshape(times.size, -1)
    diff = np.abs(np.asarray(traj.u) - simulated)
    checks = []
    for j in range(traj.nu):
        i = int(np.argmax(diff[:, j]))
        allowed = st.control_tol * max(1.0, float(np.max(np.abs(traj.u[:, j]))))
        checks.append(ControlCheck(
            name=traj.control_names[j], unit=traj.control_units[j], max_abs=float(diff[i, j]),
            t_worst=float(times[i]), allowed=allowed, ok=bool(diff[i, j] <= allowed)))
    return checks


def _bound_checks(traj: Trajectory, sim: _Simulation, x_fine: np.ndarray, u_fine: np.ndarray,
                  bound_tol: float) -> list[BoundCheck]:
    """State and control bounds on the nodes and the fine grid (node controls exactly as
    given, interpolated ones on the grid); the simulated states' violation for information."""
    bnd = traj.bounds()
    t, t_fine = traj.t, sim.t_fine
    t_x = np.concatenate([t, t_fine])
    x_all = np.concatenate([np.asarray(traj.x), x_fine])
    t_u = np.concatenate([t if traj.controls_on_nodes else t[:-1], t_fine])
    u_all = np.concatenate([np.asarray(traj.u), u_fine])
    checks = []
    for kind, names, values, times, lb, ub, xs in (
            ("state bound", traj.state_names, x_all, t_x, bnd["x_lb"], bnd["x_ub"], sim.x_sim),
            ("control bound", traj.control_names, u_all, t_u, bnd["u_lb"], bnd["u_ub"], None)):
        for i, name in enumerate(names):
            for side, bound in (("lb", lb[i]), ("ub", ub[i])):
                if not np.isfinite(bound):
                    continue
                checks.append(dataclasses.replace(_bound_check(
                    f"{name} {'>=' if side == 'lb' else '<='} {bound:g}", kind, float(bound),
                    side, values[:, i], times, bound_tol, None if xs is None else xs[:, i]),
                    target=name))
    return checks


def _constraint_checks(traj: Trajectory, t_fine: np.ndarray, x_fine: np.ndarray,
                       u_fine: np.ndarray, pv: np.ndarray, bound_tol: float) -> list[BoundCheck]:
    checks = []
    soft = traj.slack          # soft constraints: reported, not failed ("soft, violated by")
    for con in traj.constraints:
        g = con.evaluate(t_fine, x_fine, u_fine, pv)
        for j in range(con.ng):
            label = con.name if con.ng == 1 else f"{con.name}[{j}]"
            for side, bound in (("lb", con.lb[j]), ("ub", con.ub[j])):
                if not np.isfinite(bound):
                    continue
                check = dataclasses.replace(_bound_check(
                    f"{label} {'>=' if side == 'lb' else '<='} {bound:g}", "path constraint",
                    float(bound), side, g[:, j], t_fine, bound_tol, None),
                    target=con.name, component=j)
                if con.name in soft:
                    check = dataclasses.replace(check, kind="soft constraint", ok=True)
                checks.append(check)
    return checks + rate_checks(traj, bound_tol)


def validate(
    traj: Trajectory,
    model: Any = None,
    p: Any = None,
    *,
    rtol: float | None = None,
    atol: float = 1e-6,
    bound_tol: float = 1e-6,
    n_fine: int = 10,
    restart: bool = False,
    sim_tol: float = 1e-10,
    tol: float | None = None,
    control_tol: float = 1e-6,
) -> ValidationReport:
    """Re-simulate ``traj`` and check its controls, bounds and path constraints on a fine grid.

    Args:
        traj: the trajectory (K nodes, nx states, nu controls).
        model: the ``Model`` to simulate (default ``traj.model``; one of them is required).
        p: parameters (vector (np,) or {name: value}); default ``traj.p``, else nominal.
        rtol: allowed state deviation relative to each state's peak magnitude (default 1e-3;
            ``tol`` is an alias).
        atol: allowed absolute state deviation (state units; default 1e-6).
        bound_tol: allowed bound / constraint violation, relative to max(1, |bound|).
        n_fine: fine-grid points per interval (between consecutive nodes or control breaks).
        restart: restart the simulation of each interval from the trajectory's node (local
            error) instead of integrating once from x(0) (global error).
        sim_tol: CVODES relative and absolute tolerance (> 0).
        control_tol: allowed |u - u_interp| at the control nodes, relative to max(1, max |u|).

    Returns:
        ``ValidationReport`` (``.ok``, ``.summary()``, per-state, per-control and
        per-constraint numbers).
    """
    st = _settings(rtol, tol, atol, bound_tol, control_tol, sim_tol, n_fine, restart)
    model = _model_for(traj, model)
    pv = _resolve_params(model, traj, p)
    sim = (_simulate_discrete if getattr(model, "is_discrete", False) else _simulate)(
        traj, model, pv, st)
    x_fine = traj.x_at(sim.t_fine)
    u_fine = traj.u_at(sim.t_fine)
    states = _state_checks(traj, sim, x_fine, st)
    controls = _control_checks(traj, st)
    bounds = _bound_checks(traj, sim, x_fine, u_fine, st.bound_tol)
    constraints = _constraint_checks(traj, sim.t_fine, x_fine, u_fine, pv, st.bound_tol)
    ok = (not sim.error and traj.converged and all(s.ok for s in states)
          and all(c.ok for c in controls) and all(c.ok for c in bounds)
          and all(c.ok for c in constraints))
    local_ok = _local_verdict(traj, model, pv, st, states, sim.error)
    return ValidationReport(
        ok=bool(ok), converged=traj.converged, states=tuple(states), bounds=tuple(bounds),
        constraints=tuple(constraints), t_fine=_ro(sim.t_fine), x_sim=_ro(sim.x_sim),
        x_fine=_ro(x_fine), x_sim_nodes=_ro(sim.x_sim_nodes), rtol=st.rtol, atol=st.atol,
        bound_tol=st.bound_tol, n_fine=st.n_fine, restart=st.restart, label=traj.label,
        error=sim.error, controls=tuple(controls), control_tol=st.control_tol,
        local_ok=local_ok, simulator=_simulator_name(model))


def _simulator_name(model: Any) -> str:
    """The name of what re-simulates ``model`` in ``validate`` (for the report)."""
    if getattr(model, "is_discrete", False):
        return "the discrete map"
    return "IDAS" if getattr(model, "nz", 0) else "CVODES"


def _local_verdict(traj: Trajectory, model: Any, pv: np.ndarray, st: _Settings,
                   states: list[StateCheck], error: str) -> bool | None:
    """When the re-simulation from x(0) misses a state tolerance (and ran): is that the
    open-loop growth of small errors? True when, restarted at every node, the states pass and
    the deviation from x(0) exceeds ``OPEN_LOOP_GROWTH`` times the sum of the one-interval
    errors (what they add up to without amplification: a stable or neutral system stays
    below it); False otherwise; None when there is nothing to tell apart."""
    if st.restart or error or all(s.ok for s in states) or getattr(model, "is_discrete", False):
        return None
    local = replace(st, restart=True)
    sim = _simulate(traj, model, pv, local)
    if sim.error or not all(s.ok for s in _state_checks(traj, sim, traj.x_at(sim.t_fine),
                                                       local)):
        return False
    one_interval = np.abs(sim.x_sim_nodes[1:] - traj.x[1:])       # (K-1, nx)
    accumulated = np.sum(one_interval, axis=0) + st.atol
    growth = np.array([s.max_abs for s in states]) / accumulated
    return bool(np.max(growth) > OPEN_LOOP_GROWTH)


def _ro(arr: np.ndarray) -> np.ndarray:
    out = np.array(arr, dtype=float)
    out.setflags(write=False)
    return out


def _bound_check(name: str, kind: str, bound: float, side: str, values: np.ndarray,
                 times: np.ndarray, bound_tol: float, sim: np.ndarray | None) -> BoundCheck:
    """Worst violation of one side of one bound; a non-finite value counts as an infinite
    violation (never as satisfied)."""
    excess = values - bound if side == "ub" else bound - values
    excess = np.where(np.isfinite(excess), excess, np.inf)
    i = int(np.argmax(excess))
    violation = max(0.0, float(excess[i]))
    allowed = bound_tol * max(1.0, abs(bound))
    v_sim = float("nan")
    if sim is not None:
        ex_sim = sim - bound if side == "ub" else bound - sim
        v_sim = max(0.0, float(np.nanmax(ex_sim))) if np.any(np.isfinite(ex_sim)) else np.inf
    return BoundCheck(name=name, kind=kind, bound=bound, violation=violation,
                      t_worst=float(times[i]), allowed=allowed, violation_sim=v_sim,
                      ok=bool(violation <= allowed))


register_method("validate", validate)
