"""The condensed Gauss-Newton engine: the QP in the control steps alone (``ocp.mpc.condensed``),
dense, for small states and short horizons."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ocp.mpc.condensed import build_condensed
from ocp.mpc.engine_gn import GaussNewtonEngine
from ocp.mpc.stages import Stages
from solvers.buffers import FastFunction


class CondensedEngine(GaussNewtonEngine):
    """RTI / SQP on the condensed QP; the step updates the states through ΔX = G ΔU + c.

    The RTI feedback corrects the prepared QP to the measured Δx_0 to first order (exact for
    linear dynamics, quadratic costs and linear constraints); Hessian and rows stay as
    prepared. Arguments as ``GaussNewtonEngine`` plus the slack weight and regularisation.
    """

    def __init__(self, st: Stages, *, soft_weight: float, regularization: float,
                 **options: Any) -> None:
        self.qp = build_condensed(st, soft_weight, regularization)
        nrow = st.nxa * (st.N + 1)
        self.G = np.zeros(nrow * self.qp.n_du)
        self.c = np.zeros(nrow)
        super().__init__(st, self.qp.prep, ca.Sparsity.dense(self.qp.nz, self.qp.nz),
                         ca.Sparsity.dense(self.qp.m, self.qp.nz), extra_outputs=[self.G, self.c],
                         **options)
        self.Gm = self.G.reshape((nrow, self.qp.n_du), order="F")
        self._sensitivity: FastFunction | None = None

    def apply(self, z: np.ndarray) -> float:
        du = z[:self.qp.n_du]                 # Δu / u_scale
        self.Xf += self.Gm @ du
        self.Xf += self.c
        self.Uf += du * self.u_scale
        return float(np.max(np.abs(du))) if du.size else 0.0

    def stage_tags(self) -> tuple[np.ndarray, np.ndarray]:
        return self.qp.var_stage, self.qp.row_stage

    def prepare(self, Pm: np.ndarray, xa_pred: np.ndarray) -> list[np.ndarray]:
        """The QP data and their sensitivities to x0 at the predicted state."""
        if self._sensitivity is None:
            self._sensitivity = FastFunction(self.qp.prep_sensitivity)
        data = self._sensitivity(self.Xf, self.Uf, Pm.ravel(order="F"), xa_pred)
        return [np.array(d, copy=True) for d in data]

    def feedback(self, data: list[np.ndarray], dx0: np.ndarray) -> tuple[bool, str, int]:
        """Solve the prepared QP corrected to Δx_0 = x_measured - x_predicted."""
        H, g, A, lba, uba, lbz, ubz, G, c, dg, dl, du, dc = data
        a = self.conic.args
        a["h"][:] = H.ravel(order="F")
        a["g"][:] = g + dg @ dx0
        a["a"][:] = A.ravel(order="F")
        a["lba"][:] = lba + dl @ dx0
        a["uba"][:] = uba + du @ dx0
        a["lbx"][:] = lbz
        a["ubx"][:] = ubz
        self.G[:] = G.ravel(order="F")
        self.c[:] = c + dc @ dx0
        return self.solve_qp()

