"""The Gauss-Newton engines' common part: a QP-building Function bound to the buffers of a
``solvers.qp.ConicQP``, the RTI / SQP iteration, the QP fallback solver and the dual shift.

An engine is a strategy object of ``MPC`` with one small interface:

    engine.X, engine.U          the plan (nxa, N+1), (nu, N), updated in place
    engine.solve(Pm, xa, n)     one step at the measured (augmented) state: (ok, status, iters)
    engine.shift()              move the warm start (duals) one period on
    engine.reset()              forget the warm start
    engine.objective            the optimal value of the last solve (NaN: none known)
    engine.note                 why a usable solve is not converged (SQP at max_iter) or None

Before a QP solver is called its data are checked (``ocp.mpc.health.QPDataCheck``): NaN or
inf in the Hessian, gradient or rows, or bounds with lb > ub, fail the step by name (block
and stage) instead of reaching the solver.

The condensed (``engine_condensed``) and sparse (``engine_sparse``) engines add how a QP step
updates the plan and the RTI preparation / feedback split.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import casadi as ca
import numpy as np

from ocp.mpc.health import QPDataCheck
from ocp.mpc.stages import Stages
from solvers.buffers import BoundBuffers
from solvers.checks import mapping, merge_options
from solvers.jit import compile_function
from solvers.qp import ConicQP

MPC_QP_OPTIONS: dict[str, dict[str, Any]] = {
    "casadi_osqp": {"osqp": {"verbose": False, "eps_abs": 1e-9, "eps_rel": 1e-9,
                             "max_iter": 10000, "polish": False}},
}
"""Per-solver option overrides of the MPC's QPs (speed over polish for OSQP)."""


def conic(h_sp: ca.Sparsity, a_sp: ca.Sparsity, solver: str,
          options: Mapping[str, Any]) -> ConicQP:
    """The buffered, KKT-checked QP of ``solvers.qp`` with the MPC's option overrides."""
    return ConicQP(h_sp, a_sp, solver, merge_options(MPC_QP_OPTIONS.get(solver, {}), options))


class GaussNewtonEngine:
    """RTI / SQP on a Gauss-Newton QP whose data a compiled Function writes straight into the
    QP solver's input arrays; the plan (X, U) lives in flat column-major arrays that both
    read, so a step copies nothing but the measured state.

    Args:
        st: the stages. prep: the QP-building Function (Xb, Ub, Pm, x0) -> QP data (+ extra
            outputs of the subclass). h_sp, a_sp: patterns of the QP. qp_solver,
            qp_fallback: ``solvers.qp.CASADI_CONIC`` names (the fallback, if any, is tried on
            a QP the first one does not solve). scheme: ``"rti"`` or ``"sqp"``. max_iter,
            tol: SQP iterations and step tolerance (max |Δu| / u_scale, ``OCP.scale``).
            jit: compile ``prep``. extra_inputs: arrays bound to ``prep``'s inputs after
            x0 (the sparse QP's multipliers with ``exact_hessian``).
    """

    def __init__(self, st: Stages, prep: ca.Function, h_sp: ca.Sparsity, a_sp: ca.Sparsity, *,
                 qp_solver: str, qp_fallback: str | None, qp_options: Mapping[str, Any],
                 scheme: str, max_iter: int, tol: float, jit: bool,
                 extra_outputs: list[np.ndarray] | None = None,
                 extra_inputs: list[np.ndarray] | None = None) -> None:
        self.st = st
        self.scheme = scheme
        self.max_iter, self.tol = max_iter, tol
        self.solver_name = qp_solver
        self.conic = conic(h_sp, a_sp, qp_solver, qp_options)
        fallback = qp_fallback if qp_fallback != qp_solver else None
        self.conic_fb = conic(h_sp, a_sp, fallback, {}) if fallback else None
        fn = compile_function(prep, ("-O1",)) if jit else prep
        N, nxa, nu, nP = st.N, st.nxa, st.nu, st.nP
        self.Xf = np.zeros(nxa * (N + 1))
        self.Uf = np.zeros(nu * N)
        self.Pf = np.zeros(nP * (N + 1))
        self.x0 = np.zeros(nxa)
        a = self.conic.args
        outs = [a["h"], a["g"], a["a"], a["lba"], a["uba"], a["lbx"], a["ubx"]]
        self.buf = BoundBuffers(fn, [self.Xf, self.Uf, self.Pf, self.x0] + list(extra_inputs or []),
                                outs + list(extra_outputs or []))
        self.eval = self.buf.evaluate
        self.X = self.Xf.reshape((nxa, N + 1), order="F")
        self.U = self.Uf.reshape((nu, N), order="F")
        self.P = self.Pf.reshape((nP, N + 1), order="F")
        # the QP variables are in the OCP's scale (OCP.scale), and so is the SQP step
        self.u_scale = np.tile(st.u_scale, N)
        self.x_scale = np.tile(st.xa_scale, N + 1)
        var_stage, row_stage = self.stage_tags()
        self.data_check = QPDataCheck(self.conic.args, h_sp, a_sp, var_stage, row_stage)
        self.note: str | None = None          # why a usable result is not fully converged
        self.lam: tuple[np.ndarray, np.ndarray] | None = None
        self.step_norm = np.inf
        self.objective = float("nan")        # a QP is a local model: no NLP objective
        self._shift_idx: tuple[np.ndarray, np.ndarray] | None = None

    # ------------------------------------------------------------------ to be defined
    def apply(self, z: np.ndarray) -> float:
        """Add the QP step ``z`` (scaled) to the plan; returns max |Δu| / u_scale."""
        raise NotImplementedError

    def stage_tags(self) -> tuple[np.ndarray, np.ndarray]:
        """The stage of every QP variable and of every QP row."""
        raise NotImplementedError

    # ------------------------------------------------------------------ stepping
    def solve(self, Pm: np.ndarray, xa: np.ndarray,
              iterations: int | None = None) -> tuple[bool, str, int]:
        """RTI: one QP (or up to ``iterations``); SQP: QPs until the step is below tol."""
        self.P[:] = Pm
        self.x0[:] = xa
        self.note = None
        total = 0
        ok, status = False, "not run"
        one_step = self.scheme == "rti" and iterations is None
        for _ in range(iterations or self.max_iter):
            self.eval()
            ok, status, _ = self.solve_qp()
            total += 1
            if not ok or one_step or self.step_norm < self.tol:
                break
        if ok and self.scheme == "sqp" and self.step_norm >= self.tol:
            # the last QP step is applied and checked: usable, but not converged
            self.note = (f"sqp not converged: step {self.step_norm:.2e} u_scale >= tol "
                         f"{self.tol:g} after {total} QPs (max_iter)")
        return ok, status, total

    def solve_qp(self) -> tuple[bool, str, int]:
        """Solve the QP whose data are in the conic buffers; apply the step to the plan."""
        qp = self.conic
        problem = self.data_check()
        if problem is not None:            # never hand NaN / inf to a QP solver
            self.step_norm = np.inf
            return False, problem, 0
        if self.lam is not None:
            qp.args["lam_x0"][:], qp.args["lam_a0"][:] = self.lam
        ok, status, iters = qp.solve()
        if not ok and self.conic_fb is not None:
            fb = self.conic_fb
            for key, arr in qp.args.items():
                fb.args[key][:] = arr
            ok, status2, iters = fb.solve()
            if ok:
                for key, arr in fb.res.items():
                    qp.res[key][:] = arr
                status = f"{qp.solver} failed ({status}); solved by {fb.solver}"
        if not ok:
            self.step_norm = np.inf
            if "curvature" in status:
                status += "; the cost is not convex in (x, u): use scheme='nlp'"
            return False, f"qp {self.solver_name}: {status}", iters
        self.lam = (qp.res["lam_x"].copy(), qp.res["lam_a"].copy())
        self.step_norm = self.apply(qp.res["x"])
        if not (np.isfinite(self.Xf).all() and np.isfinite(self.Uf).all()):
            self.step_norm = np.inf
            self.lam = None
            return False, "the QP step made the plan non-finite", iters
        return True, status, iters

    # ------------------------------------------------------------------ warm start
    def shift(self) -> None:
        """QP duals moved one stage earlier (entries with no counterpart start at 0)."""
        if self.lam is None:
            return
        if self._shift_idx is None:
            var_stage, row_stage = self.stage_tags()
            self._shift_idx = (_stage_shift(var_stage, self.st.N),
                               _stage_shift(row_stage, self.st.N))
        xs, as_ = self._shift_idx
        lam_x, lam_a = self.lam
        self.lam = (np.where(xs >= 0, lam_x[np.maximum(xs, 0)], 0.0),
                    np.where(as_ >= 0, lam_a[np.maximum(as_, 0)], 0.0))

    def reset(self) -> None:
        """Forget the warm start (initial primal point and multipliers)."""
        self.conic.reset()
        self.lam = None
        self.step_norm = np.inf


def _stage_shift(stage: np.ndarray, N: int) -> np.ndarray:
    """For entries tagged with their stage: the index of the same entry one stage later
    (k <- k+1 where the two stages have as many entries), -1 where there is none."""
    src = np.full(stage.size, -1)
    for k in range(0, N):                      # once per controller, at the first shift
        dst = np.flatnonzero(stage == k)
        nxt = np.flatnonzero(stage == k + 1)
        if dst.size == nxt.size and dst.size:
            src[dst] = nxt
    return src


def engine_options(qp_solver: str, qp_fallback: str | None,
                   qp_options: Mapping[str, Any] | None, scheme: str, max_iter: int, tol: float,
                   jit: bool) -> dict[str, Any]:
    """The keyword arguments shared by the Gauss-Newton engines."""
    return {"qp_solver": qp_solver, "qp_fallback": qp_fallback,
            "qp_options": mapping(qp_options, "qp_options"), "scheme": scheme, "max_iter": max_iter,
            "tol": tol, "jit": jit}
