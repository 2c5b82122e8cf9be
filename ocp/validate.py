"""Validation of a trajectory by re-simulation and by checking its constraints on a fine grid.

``validate(traj)`` integrates the model from ``traj.x[0]`` with the trajectory's own control
polynomials (``traj.u_interp``, reproduced exactly inside the integrator) using CVODES at tight
tolerances, compares the result with the trajectory's states at the nodes and, through
``traj.x_interp``, on a fine grid, and checks the state and control bounds and every
``PathConstraint`` on that grid (between the nodes too).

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
  * A trajectory whose solver did not converge fails.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from models.integrators import cvodes
from ocp.errors import DimensionError, InvalidInputError, ValidationError
from ocp.trajectory import PathConstraint, Trajectory

__all__ = ["BoundCheck", "PathConstraint", "StateCheck", "ValidationReport", "validate"]


@dataclass(frozen=True)
class StateCheck:
    """Deviation of one state between the re-simulation and the trajectory.

    Attributes:
        name, unit: the state's name and unit.
        max_abs_nodes: max |x_sim - x| at the nodes (state unit).
        max_abs_fine: max |x_sim - x_interp| on the fine grid (state unit).
        max_abs: the larger of the two.
        max_rel: max_abs / scale, with scale the state's peak magnitude (nan when zero).
        t_worst: time of the largest deviation, s.
        allowed: atol + rtol * scale (state unit).
        ok: max_abs <= allowed.
    """

    name: str
    unit: str
    max_abs_nodes: float
    max_abs_fine: float
    max_rel: float
    t_worst: float
    scale: float
    allowed: float
    ok: bool

    @property
    def max_abs(self) -> float:
        """The larger of the node and fine-grid deviation."""
        return max(self.max_abs_nodes, self.max_abs_fine)


@dataclass(frozen=True)
class BoundCheck:
    """Worst violation of one bound or one component of a path constraint.

    Attributes:
        name: e.g. ``"q1 <= 2"`` or ``"clearance[0] >= 0"``.
        kind: ``"state bound"``, ``"control bound"`` or ``"path constraint"``.
        bound: the bound's value.
        violation: worst violation on the trajectory (nodes and fine grid), >= 0.
        t_worst: time where the constraint is closest to (or furthest beyond) its bound, s.
        allowed: bound_tol * max(1, |bound|).
        violation_sim: worst violation of the simulated states (state bounds only; nan
            otherwise), for information.
        ok: violation <= allowed.
    """

    name: str
    kind: str
    bound: float
    violation: float
    t_worst: float
    allowed: float
    violation_sim: float
    ok: bool


@dataclass(frozen=True, eq=False)
class ValidationReport:
    """Result of ``validate``: the verdict ``ok`` and the numbers behind it.

    Attributes:
        ok: True only when the solver converged, every state deviation is within its
            tolerance and every bound and path constraint holds on the fine grid.
        converged: the trajectory's ``converged`` flag.
        states: one ``StateCheck`` per state.
        bounds: one ``BoundCheck`` per finite state / control bound.
        constraints: one ``BoundCheck`` per finite side of each path-constraint component.
        max_deviation: (nx,) max absolute deviation per state.
        max_rel_deviation: (nx,) max deviation relative to each state's scale.
        t_fine: (M,) fine grid, s; x_sim: (M, nx) simulated states on it; x_fine: (M, nx)
            the trajectory's interpolation on it; x_sim_nodes: (K, nx) simulated at the nodes.
        rtol, atol, bound_tol, n_fine, restart: the settings used.
        error: message when the simulation itself failed, else "".
    """

    ok: bool
    converged: bool
    states: tuple[StateCheck, ...]
    bounds: tuple[BoundCheck, ...]
    constraints: tuple[BoundCheck, ...]
    t_fine: np.ndarray
    x_sim: np.ndarray
    x_fine: np.ndarray
    x_sim_nodes: np.ndarray
    rtol: float
    atol: float
    bound_tol: float
    n_fine: int
    restart: bool
    label: str = ""
    error: str = ""

    @property
    def max_deviation(self) -> np.ndarray:
        """(nx,) max absolute deviation per state (nodes and fine grid)."""
        return np.array([s.max_abs for s in self.states])

    @property
    def max_rel_deviation(self) -> np.ndarray:
        """(nx,) max deviation relative to each state's peak magnitude."""
        return np.array([s.max_rel for s in self.states])

    @property
    def worst_violation(self) -> float:
        """Largest violation of any bound or path constraint (0 when all hold)."""
        items = self.bounds + self.constraints
        return max((b.violation for b in items), default=0.0)

    def failures(self) -> list[str]:
        """One line per failed check (empty when ``ok``)."""
        lines = []
        if self.error:
            lines.append(f"simulation failed: {self.error}")
        if not self.converged:
            lines.append("the solver did not converge")
        for s in self.states:
            if not s.ok:
                lines.append(f"state {s.name}: deviation {s.max_abs:.3g} {s.unit} at t = "
                             f"{s.t_worst:.4g} s exceeds {s.allowed:.3g}")
        for b in self.bounds + self.constraints:
            if not b.ok:
                lines.append(f"{b.kind} {b.name}: violated by {b.violation:.3g} at t = "
                             f"{b.t_worst:.4g} s (allowed {b.allowed:.3g})")
        return lines

    def summary(self) -> str:
        """A readable multi-line report."""
        head = f"validation {'PASSED' if self.ok else 'FAILED'}"
        if self.label:
            head += f" ({self.label})"
        mode = "restarted at each node" if self.restart else "from x(0)"
        lines = [head, f"  re-simulated with CVODES {mode}; fine grid {self.t_fine.size} "
                       f"points ({self.n_fine} per interval); rtol {self.rtol:g}, atol "
                       f"{self.atol:g}, bound_tol {self.bound_tol:g}"]
        if self.error:
            lines.append(f"  simulation failed: {self.error}")
        if not self.converged:
            lines.append("  solver did not converge")
        width = max([len(s.name) for s in self.states] + [5])
        lines.append(f"  {'state':<{width}}  {'max |dev|':>10}  {'rel':>9}  {'allowed':>9}  "
                     f"{'at t [s]':>9}")
        for s in self.states:
            flag = "" if s.ok else "  FAIL"
            lines.append(f"  {s.name:<{width}}  {s.max_abs:10.3e}  {s.max_rel:9.2e}  "
                         f"{s.allowed:9.2e}  {s.t_worst:9.4g}{flag}  [{s.unit}]")
        checks = self.bounds + self.constraints
        if checks:
            wb = max([len(b.name) for b in checks] + [18])
            lines.append(f"  {'bound / constraint':<{wb}}  {'violation':>10}  {'allowed':>9}  "
                         f"{'at t [s]':>9}")
            for b in checks:
                flag = "" if b.ok else "  FAIL"
                sim = "" if np.isnan(b.violation_sim) else f"  (simulated: {b.violation_sim:.2e})"
                lines.append(f"  {b.name:<{wb}}  {b.violation:10.3e}  {b.allowed:9.2e}  "
                             f"{b.t_worst:9.4g}{flag}{sim}")
        else:
            lines.append("  no finite bounds or path constraints")
        return "\n".join(lines)

    def raise_if_failed(self) -> ValidationReport:
        """Raise ``ValidationError`` with the summary when not ``ok``; return self otherwise."""
        if not self.ok:
            raise ValidationError(self.summary())
        return self

    def __repr__(self) -> str:
        return (f"ValidationReport(ok={self.ok}, max_rel_deviation="
                f"{np.array2string(self.max_rel_deviation, precision=2)}, worst_violation="
                f"{self.worst_violation:.2e})")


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
    dae = {"x": x, "t": tau, "p": ca.vertcat(c, off, h, p), "ode": h * model.f(x, u, p)}
    grid = [float(v) for v in np.linspace(0.0, 1.0, n_sub + 1)[1:]]
    integ = cvodes(f"{model.name}_validate", dae, grid, rtol=tol, atol=tol,
                   max_num_steps=20000)
    xm, cm_, om, hm, pm = (ca.MX.sym(n, k) for n, k in
                           (("x", nx), ("c", nu * (degree + 1)), ("o", 1), ("h", 1), ("p", n_p)))
    xf = integ(x0=xm, p=ca.vertcat(cm_, om, hm, pm))["xf"]
    return ca.Function("segment", [xm, cm_, om, hm, pm], [xf])


def _resolve_params(model: Any, traj: Trajectory, p: Any) -> np.ndarray:
    if p is None and traj.p is not None:
        p = traj.p
    return np.array(ca.DM(model.params(p)).full()).reshape(-1)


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
) -> ValidationReport:
    """Re-simulate ``traj`` and check its bounds and path constraints on a fine grid.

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
        sim_tol: CVODES relative and absolute tolerance.

    Returns:
        ``ValidationReport`` (``.ok``, ``.summary()``, per-state and per-constraint numbers).
    """
    if rtol is not None and tol is not None and rtol != tol:
        raise InvalidInputError(f"give rtol or its alias tol, not both ({rtol} vs {tol})")
    rtol_v = float(rtol if rtol is not None else (tol if tol is not None else 1e-3))
    if not isinstance(traj, Trajectory):
        raise InvalidInputError(f"traj: expected a Trajectory, got {type(traj).__name__}")
    model = model if model is not None else traj.model
    if model is None:
        raise InvalidInputError("validate: the trajectory has no model; pass model=")
    if model.nx != traj.nx or model.nu != traj.nu:
        raise DimensionError(f"validate: model {model.name!r} has (nx, nu) = ({model.nx}, "
                             f"{model.nu}), the trajectory ({traj.nx}, {traj.nu})")
    for name, val in (("rtol", rtol_v), ("atol", atol), ("bound_tol", bound_tol),
                      ("sim_tol", sim_tol)):
        if not (np.isfinite(val) and val >= 0):
            raise InvalidInputError(f"{name}: expected a finite value >= 0, got {val}")
    if int(n_fine) != n_fine or n_fine < 1:
        raise InvalidInputError(f"n_fine: expected an integer >= 1, got {n_fine}")
    n_fine = int(n_fine)
    pv = _resolve_params(model, traj, p)

    t = traj.t
    upp = traj.u_interp
    # integration segments: the nodes, plus the control breaks that are not (nearly) nodes
    eps = 1e-12 * max(1.0, float(np.max(np.abs(t))))
    inner = upp.breaks[(upp.breaks > t[0] + eps) & (upp.breaks < t[-1] - eps)]
    near = np.abs(inner[:, None] - t[None, :]).min(axis=1) <= eps if inner.size else inner
    seg = np.union1d(t, inner[~near]) if inner.size else t.copy()
    n_seg = seg.size - 1
    node_at = np.searchsorted(seg, t)  # index in seg of each node (exact members)

    integ = _segment_integrator(model, upp.degree, n_fine, float(sim_tol))
    t_fine = np.empty(n_seg * n_fine + 1)
    x_sim = np.full((n_seg * n_fine + 1, model.nx), np.nan)
    t_fine[0] = seg[0]
    x_sim[0] = traj.x[0]
    x_seg_start = np.full((seg.size, model.nx), np.nan)
    x_seg_start[0] = traj.x[0]
    error = ""
    xk = np.array(traj.x[0], dtype=float)
    node_index = {int(j): i for i, j in enumerate(node_at)}
    for s_i in range(n_seg):
        a, b = seg[s_i], seg[s_i + 1]
        if restart and s_i in node_index:
            xk = np.array(traj.x[node_index[s_i]], dtype=float)
        k = int(upp.interval(a + 0.5 * (b - a)))
        coeffs = upp.coeffs[k].reshape(-1)  # value index fastest = (nu, d+1) column-major
        sub = a + (b - a) * np.arange(1, n_fine + 1) / n_fine
        rows = slice(1 + s_i * n_fine, 1 + (s_i + 1) * n_fine)
        t_fine[rows] = sub
        if error:
            continue
        try:
            out = np.array(integ(xk, coeffs, a - upp.breaks[k], b - a, pv).full())
        except RuntimeError as exc:
            error = f"CVODES failed on [{a:.6g}, {b:.6g}] s: {str(exc).splitlines()[-1][:200]}"
            continue
        if not np.all(np.isfinite(out)):
            error = f"the simulated state became non-finite on [{a:.6g}, {b:.6g}] s"
            continue
        x_sim[rows] = out.T
        xk = out[:, -1].copy()
        x_seg_start[s_i + 1] = xk
    t_fine[-1] = seg[-1]
    x_sim_nodes = x_seg_start[node_at]
    x_fine = traj.x_at(t_fine)

    # ------------------------------------------------------------- state deviations
    scale = np.max(np.abs(traj.x), axis=0)
    dev_nodes = np.abs(x_sim_nodes - traj.x)
    dev_fine = np.abs(x_sim - x_fine)
    states = []
    for i in range(model.nx):
        dn = float(np.max(dev_nodes[:, i])) if np.all(np.isfinite(dev_nodes[:, i])) else np.inf
        df = float(np.max(dev_fine[:, i])) if np.all(np.isfinite(dev_fine[:, i])) else np.inf
        if np.isfinite(df):
            t_w = float(t_fine[int(np.argmax(dev_fine[:, i]))])
        else:
            t_w = float(t_fine[int(np.argmax(~np.isfinite(dev_fine[:, i])))])
        if np.isfinite(dn) and dn > df:
            t_w = float(t[int(np.argmax(dev_nodes[:, i]))])
        worst = max(dn, df)
        allowed = atol + rtol_v * float(scale[i])
        states.append(StateCheck(
            name=traj.state_names[i], unit=traj.state_units[i], max_abs_nodes=dn,
            max_abs_fine=df, max_rel=worst / scale[i] if scale[i] > 0 else float("nan"),
            t_worst=t_w, scale=float(scale[i]), allowed=allowed,
            ok=bool(np.isfinite(worst) and worst <= allowed)))

    # ------------------------------------------------------------- bounds
    bnd = traj.bounds()
    u_fine = traj.u_at(t_fine)
    # check the per-interval controls exactly as given, and the interpolated ones on the grid
    t_x = np.concatenate([t, t_fine])
    x_all = np.concatenate([np.asarray(traj.x), x_fine])
    u_nodes_t = t if traj.controls_on_nodes else t[:-1]
    t_u = np.concatenate([u_nodes_t, t_fine])
    u_all = np.concatenate([np.asarray(traj.u), u_fine])
    checks = []
    for kind, names, values, times, lb, ub, sim in (
            ("state bound", traj.state_names, x_all, t_x, bnd["x_lb"], bnd["x_ub"], x_sim),
            ("control bound", traj.control_names, u_all, t_u, bnd["u_lb"], bnd["u_ub"], None)):
        for i, name in enumerate(names):
            for side, bound in (("lb", lb[i]), ("ub", ub[i])):
                if not np.isfinite(bound):
                    continue
                checks.append(_bound_check(
                    f"{name} {'>=' if side == 'lb' else '<='} {bound:g}", kind, float(bound),
                    side, values[:, i], times, bound_tol,
                    None if sim is None else sim[:, i]))

    # ------------------------------------------------------------- path constraints
    ccheck = []
    for con in traj.constraints:
        if not isinstance(con, PathConstraint):
            raise InvalidInputError(f"constraints: expected PathConstraint, got {type(con)}")
        g = con.evaluate(t_fine, x_fine, u_fine, pv)
        for j in range(con.ng):
            label = con.name if con.ng == 1 else f"{con.name}[{j}]"
            for side, bound in (("lb", con.lb[j]), ("ub", con.ub[j])):
                if not np.isfinite(bound):
                    continue
                ccheck.append(_bound_check(
                    f"{label} {'>=' if side == 'lb' else '<='} {bound:g}", "path constraint",
                    float(bound), side, g[:, j], t_fine, bound_tol, None))

    ok = (not error and traj.converged and all(s.ok for s in states)
          and all(c.ok for c in checks) and all(c.ok for c in ccheck))
    return ValidationReport(
        ok=bool(ok), converged=traj.converged, states=tuple(states), bounds=tuple(checks),
        constraints=tuple(ccheck), t_fine=_ro(t_fine), x_sim=_ro(x_sim), x_fine=_ro(x_fine),
        x_sim_nodes=_ro(x_sim_nodes), rtol=rtol_v, atol=float(atol), bound_tol=float(bound_tol),
        n_fine=n_fine, restart=bool(restart), label=traj.label, error=error)


def _ro(arr: np.ndarray) -> np.ndarray:
    out = np.array(arr, dtype=float)
    out.setflags(write=False)
    return out


def _bound_check(name: str, kind: str, bound: float, side: str, values: np.ndarray,
                 times: np.ndarray, bound_tol: float, sim: np.ndarray | None) -> BoundCheck:
    excess = values - bound if side == "ub" else bound - values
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
