"""The sparse Gauss-Newton engine: the stage-structured QP in (Δx, Δu, s)
(``ocp.mpc.sparse``), for larger states."""

from __future__ import annotations

from typing import Any

import numpy as np

from ocp.mpc.engine_gn import GaussNewtonEngine, conic
from ocp.mpc.sparse import build_sparse
from ocp.mpc.stages import Stages
from ocp.mpc.structured import STRUCTURED_QP, RiccatiConic, StructuredQP, riccati_qp_options


class SparseEngine(GaussNewtonEngine):
    """RTI / SQP on the sparse QP. The measurement only fixes Δx_0 = x - x̄_0 through its
    bounds, so the QP prepared before the measurement is exact. Arguments as
    ``GaussNewtonEngine`` plus the slack weight and regularisation; ``qp_solver="riccati"``
    solves the QP by ``ocp.mpc.structured`` (``qp_options``: its ``tol``, ``max_iter``);
    ``exact_hessian``: the Lagrangian's Hessian at the multipliers ``lam_in``
    (``build_sparse``; the SQP of ``ocp.sqp_riccati``)."""

    def __init__(self, st: Stages, *, soft_weight: float, regularization: float,
                 exact_hessian: bool = False, **options: Any) -> None:
        self.qp = build_sparse(st, soft_weight, regularization, exact_hessian=exact_hessian)
        self.lam_in = np.zeros(self.qp.m)
        """The multipliers in the exact Hessian (``exact_hessian``; ``build_sparse``)."""
        self.grad_lag = np.zeros(self.qp.nw)
        """The Lagrangian's gradient at ``lam_in`` (``exact_hessian``; ``build_sparse``)."""
        if exact_hessian:
            options = {**options, "extra_inputs": [self.lam_in],
                       "extra_outputs": [self.grad_lag]}
        structured = options["qp_solver"] == STRUCTURED_QP
        riccati_options: dict[str, Any] = {}
        if structured:     # the QP buffers of a qrqp conic, whose solver is never called
            riccati_options = riccati_qp_options(options["qp_options"])
            options = {**options, "qp_solver": "qrqp", "qp_options": {}}
        super().__init__(st, self.qp.prep, self.qp.h_sp, self.qp.a_sp, **options)
        if structured:
            if options["qp_fallback"] == "qrqp":     # not dropped as "the same solver"
                self.conic_fb = conic(self.qp.h_sp, self.qp.a_sp, "qrqp", {})
            self.conic = RiccatiConic(self.conic, StructuredQP(self, jit=options["jit"],
                                                               **riccati_options))
            self.solver_name = STRUCTURED_QP
        a = self.conic.args
        self.x0_lb, self.x0_ub = a["lbx"][:st.nxa], a["ubx"][:st.nxa]   # views: Δx_0 bounds
        self._x0_scale = st.xa_scale

    def apply(self, z: np.ndarray) -> float:
        du = z[self.qp.u_idx]                 # Δu / u_scale
        self.Xf += z[self.qp.x_idx] * self.x_scale
        self.Uf += du * self.u_scale
        return float(np.max(np.abs(du))) if du.size else 0.0

    def stage_tags(self) -> tuple[np.ndarray, np.ndarray]:
        return self.qp.var_stage, self.qp.row_stage

    def prepare(self, Pm: np.ndarray, xa_pred: np.ndarray) -> list[np.ndarray]:
        """Build the QP at the predicted state, straight into the QP solver's buffers."""
        self.P[:] = Pm
        self.x0[:] = xa_pred
        self.eval()
        return []

    def feedback(self, data: list[np.ndarray], dx0: np.ndarray) -> tuple[bool, str, int]:
        """Fix Δx_0 to the measurement and solve."""
        self.x0_lb[:] = dx0 / self._x0_scale
        self.x0_ub[:] = dx0 / self._x0_scale
        return self.solve_qp()
