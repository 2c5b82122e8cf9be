"""The result of ``ocp.validate.validate``: per-state, per-control and per-constraint checks
and the verdict, with a readable summary.

``ValidationReport.ok`` is True only when the solver converged, the re-simulated states stay
within their tolerances, the node controls are the simulated ones, and every bound and path
constraint holds on the fine grid. ``failures()`` lists what failed, ``summary()`` prints all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ocp.errors import ValidationError

__all__ = ["BoundCheck", "ControlCheck", "StateCheck", "ValidationReport"]


@dataclass(frozen=True)
class StateCheck:
    """Deviation of one state between the re-simulation and the trajectory.

    Attributes:
        name, unit: the state's name and unit.
        max_abs_nodes: max |x_sim - x| at the nodes (state unit).
        max_abs_fine: max |x_sim - x_interp| on the fine grid (state unit).
        max_abs: the larger of the two.
        max_rel: max_abs / scale, with scale the state's peak magnitude (when the scale is
            zero: 0 for no deviation, inf otherwise).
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
class ControlCheck:
    """Agreement of one node control ``traj.u[:, j]`` with the simulated ``traj.u_interp``.

    Attributes:
        name, unit: the control's name and unit.
        max_abs: max |u_j - u_interp,j| over the control nodes (control unit).
        t_worst: time of the largest mismatch, s.
        allowed: control_tol * max(1, max |u_j|) (control unit).
        ok: max_abs <= allowed.
    """

    name: str
    unit: str
    max_abs: float
    t_worst: float
    allowed: float
    ok: bool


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
        target: what is bounded: the state's / control's name, or the path constraint's.
        component: the constrained component (0 for a bound or a scalar constraint).
    """

    name: str
    kind: str
    bound: float
    violation: float
    t_worst: float
    allowed: float
    violation_sim: float
    ok: bool
    target: str = ""
    component: int = 0


@dataclass(frozen=True, eq=False)
class ValidationReport:
    """Result of ``validate``: the verdict ``ok`` and the numbers behind it.

    Attributes:
        ok: True only when the solver converged, every state deviation is within its
            tolerance, the node controls are the simulated ones, and every bound and path
            constraint holds on the fine grid.
        converged: the trajectory's ``converged`` flag.
        states: one ``StateCheck`` per state.
        bounds: one ``BoundCheck`` per finite state / control bound.
        constraints: one ``BoundCheck`` per finite side of each path-constraint component.
        max_deviation: (nx,) max absolute deviation per state.
        max_rel_deviation: (nx,) max deviation relative to each state's scale.
        t_fine: (M,) fine grid, s; x_sim: (M, nx) simulated states on it; x_fine: (M, nx)
            the trajectory's interpolation on it; x_sim_nodes: (K, nx) simulated at the nodes
            (rows after a failed simulation are NaN, and ``error`` says why).
        rtol, atol, bound_tol, n_fine, restart, control_tol: the settings used.
        error: message when the simulation itself failed, else "".
        controls: one ``ControlCheck`` per control (node controls against ``u_interp``).
        simulator: what re-simulated it: "CVODES" (ODE), "IDAS" (DAE) or "the discrete map".
        local_ok: None unless the re-simulation from x(0) missed a state tolerance; then
            whether it is open-loop growth: True when, restarted at every node, the states
            pass and the deviation exceeds ``ocp.validate.OPEN_LOOP_GROWTH`` (10) times the
            summed one-interval errors (unstable dynamics amplify them: the plan needs feedback
            to be followed; ``ok`` stays False).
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
    controls: tuple[ControlCheck, ...] = ()
    control_tol: float = 1e-6
    local_ok: bool | None = None
    simulator: str = "CVODES"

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
        if self.local_ok is not None:
            lines.append(self._open_loop_line())
        for c in self.controls:
            if not c.ok:
                lines.append(f"control {c.name}: the node values u differ from the simulated "
                             f"u_interp by {c.max_abs:.3g} {c.unit} at t = {c.t_worst:.4g} s "
                             f"(allowed {c.allowed:.3g})")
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
        lines = [head, f"  re-simulated with {self.simulator} {mode}; fine grid "
                       f"{self.t_fine.size} points ({self.n_fine} per interval); rtol "
                       f"{self.rtol:g}, atol "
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
        if self.local_ok is not None:
            lines.append(f"  {self._open_loop_line()}")
        bad_u = [c for c in self.controls if not c.ok]
        for c in bad_u:
            lines.append(f"  control {c.name}: node values differ from the simulated u_interp by "
                         f"{c.max_abs:.3e} [{c.unit}] at t = {c.t_worst:.4g} s  FAIL")
        if self.controls and not bad_u:
            worst = max(c.max_abs for c in self.controls)
            lines.append(f"  node controls u agree with the simulated u_interp (max |diff| "
                         f"{worst:.2e})")
        checks = self.bounds + self.constraints
        if checks:
            wb = max([len(b.name) for b in checks] + [18])
            lines.append(f"  {'bound / constraint':<{wb}}  {'violation':>10}  {'allowed':>9}  "
                         f"{'at t [s]':>9}")
            for b in checks:
                flag = "" if b.ok else "  FAIL"
                if b.kind == "soft constraint" and b.violation > b.allowed:
                    flag = f"  soft, violated by {b.violation:.3g}"
                sim = "" if np.isnan(b.violation_sim) else f"  (simulated: {b.violation_sim:.2e})"
                lines.append(f"  {b.name:<{wb}}  {b.violation:10.3e}  {b.allowed:9.2e}  "
                             f"{b.t_worst:9.4g}{flag}{sim}")
        else:
            lines.append("  no finite bounds or path constraints")
        return "\n".join(lines)

    def _open_loop_line(self) -> str:
        if self.local_ok:
            return ("open loop unstable: restarted at every node the re-simulation passes, so "
                    "each interval is accurate and the deviation is small errors growing along "
                    "the horizon; follow the plan with feedback (MPC, ocp.timing.tracking)")
        return ("not open-loop growth: the one-interval errors themselves add up to the "
                "deviation (a finer grid or a higher order helps)")

    def raise_if_failed(self) -> ValidationReport:
        """Raise ``ValidationError`` with the summary when not ``ok``; return self otherwise."""
        if not self.ok:
            raise ValidationError(self.summary())
        return self

    def __repr__(self) -> str:
        return (f"ValidationReport(ok={self.ok}, max_rel_deviation="
                f"{np.array2string(self.max_rel_deviation, precision=2)}, worst_violation="
                f"{self.worst_violation:.2e})")
