"""The sparse MPC QP (``ocp.mpc.sparse``, in the buffers of a ``SparseEngine``) in the stage form
of ``solvers.riccati.RiccatiQP``, solved by its Riccati-recursion interior point method, with
the answer returned in the sparse QP's own variables and CasADi's multiplier conventions.

Stage k of the sparse QP has the variables (Δx_k, Δu_k) (scaled), the gap rows
D Δx_{k+1} + Ā Δx_k + B̄ Δu_k = b (D diagonal) and then its linear rows; Δx_0 is fixed by its
bounds. The gap rows become Δx_{k+1} = A_k Δx_k + B_k Δu_k + c_k with A_k = -D⁻¹Ā,
B_k = -D⁻¹B̄, c_k = D⁻¹b. Soft constraints (slack variables) are not supported here.

Selected by ``MPC(problem, qp_solver="riccati")`` (``SparseEngine`` puts ``RiccatiConic`` in
place of its ``casadi.conic`` QP).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ocp.errors import InvalidInputError, UnknownNameError
from solvers.buffers import BoundBuffers
from solvers.checks import boolean
from solvers.riccati import RiccatiQP, RiccatiSolution
from solvers.riccati_c import STATS, WARM_STEPS, conic_function, conic_source

STRUCTURED_QP = "riccati"
"""The ``qp_solver`` name of the MPC that selects this path (``MPC(qp_solver="riccati")``)."""
RICCATI_OPTIONS = ("tol", "max_iter", "warm_steps", "implementation")
"""The ``qp_options`` that the Riccati path takes (of ``RiccatiQP``; ``implementation``:
``"c"``, the default when a C compiler is found, or ``"casadi"``; ``warm_steps``: the warm
start from the engine's shifted multipliers, 0 to start every QP cold)."""


def structured_condensing(condensing: bool | None) -> bool:
    """``condensing`` for ``qp_solver="riccati"``: False (the sparse QP), refusing True."""
    if condensing is None or boolean(condensing, "condensing") is False:
        return False
    raise InvalidInputError("qp_solver='riccati' solves the stage-structured sparse QP: "
                            "expected condensing=False or None, got condensing=True")


def riccati_qp_options(options: Mapping[str, Any]) -> dict[str, Any]:
    """``qp_options`` of ``qp_solver="riccati"`` checked against ``RICCATI_OPTIONS``."""
    unknown = sorted(set(options) - set(RICCATI_OPTIONS))
    if unknown:
        raise UnknownNameError(f"qp_options of qp_solver='riccati': unknown {unknown}; "
                               f"expected some of {list(RICCATI_OPTIONS)}")
    return dict(options)


class StructuredQP:
    """The Riccati solver bound to the sparse QP of ``engine`` (a ``SparseEngine``).

    Args:
        engine: the MPC's sparse engine (``mpc.engine`` with ``condensing=False``).
        tol, max_iter, warm_steps, jit, implementation: of ``RiccatiQP``. The warm start's
            active set is guessed from the conic buffers' ``lam_x0``, ``lam_a0`` (the
            engine's multipliers of the previous QP, shifted one stage). With ``implementation="c"``
            the QP is also solved straight from the conic buffers by the C solver's conic
            front-end (``conic_function``; ``RiccatiConic`` uses it).
    """

    def __init__(self, engine: Any, *, tol: float = 1e-9, max_iter: int = 60,
                 warm_steps: int = WARM_STEPS, jit: bool = False,
                 implementation: str | None = None) -> None:
        qp, st = engine.qp, engine.st
        if not hasattr(qp, "x_idx") or not hasattr(qp, "u_idx"):
            raise InvalidInputError("StructuredQP: expected the sparse engine of an MPC "
                                    "(condensing=False)")
        N, nx, nu = st.N, st.nxa, st.nu
        n_z = int(engine.conic.args["g"].size)
        if n_z != nx * (N + 1) + nu * N:
            raise InvalidInputError(f"StructuredQP: the QP has {n_z} variables, expected "
                                    f"{nx * (N + 1) + nu * N} (states and controls only: soft "
                                    "constraints are not supported)")
        self.engine, self.N, self.nx, self.nu = engine, N, nx, nu
        self.xi = np.asarray(qp.x_idx).reshape(N + 1, nx)
        self.ui = np.asarray(qp.u_idx).reshape(N, nu)
        rows = np.asarray(qp.row_stage)
        stage_rows = [np.flatnonzero(rows == k) for k in range(N + 1)]
        self.gap = [r[:nx] for r in stage_rows[:N]]
        self.lin = [r[nx:] for r in stage_rows[:N]] + [stage_rows[N]]
        self.ng = max((len(r) for r in self.lin[:N]), default=0)
        self.solver = RiccatiQP(N, nx, nu, self.ng, len(self.lin[N]), tol=tol,
                                max_iter=max_iter, warm_steps=warm_steps, jit=jit,
                                implementation=implementation)
        self.implementation = self.solver.implementation
        fn = engine.conic.fn
        self._h_map = _nonzero_map(fn.sparsity_in("h"))
        self._a_map = _nonzero_map(fn.sparsity_in("a"))
        self._build_maps()
        self.c_function = self.conic_function("riccati_conic") \
            if self.implementation == "c" else None
        """The C solver on the conic buffers (``CONIC_INPUTS`` -> ``CONIC_OUTPUTS`` of
        ``solvers.riccati_c``), or None for the CasADi implementation."""

    def conic_maps(self) -> dict[str, np.ndarray]:
        """The index maps of ``solvers.riccati_c.CONIC_MAPS`` for this QP (column-major
        stage blocks, -1: a structural zero)."""
        N, nx = self.N, self.nx
        lin = np.full((N + 1, max(self.ng, len(self.lin[N]), 1)), -1)
        for k, rows in enumerate(self.lin):
            lin[k, :len(rows)] = rows

        def blocks(m: np.ndarray) -> np.ndarray:           # (N, r, c) -> column-major blocks
            return np.asarray(m).transpose(0, 2, 1).ravel()
        return {"XI": self.xi.ravel(), "UI": self.ui.ravel(), "HMAP": blocks(self._H),
                "HNMAP": self._HN.T.ravel(), "DMAP": self._D.ravel(), "AMAP": blocks(self._Ab),
                "BMAP": blocks(self._Bb), "GAP": np.array(self.gap).reshape(N, nx).ravel(),
                "LIN": lin.ravel(), "CMAP": blocks(self._C), "CNMAP": self._CN.T.ravel()}

    def conic_source(self, name: str) -> str:
        """The C source of the solver's conic front-end for this QP, named ``name``."""
        a, s = self.engine.conic.args, self.solver
        return conic_source(name, self.N, self.nx, self.nu, self.ng, len(self.lin[self.N]),
                            s.tol, s.max_iter, self.conic_maps(), int(a["h"].size),
                            int(a["g"].size), int(a["a"].size), int(a["lba"].size),
                            s.warm_steps)

    def conic_function(self, name: str) -> Any:
        """The compiled conic front-end named ``name`` (``casadi.external``)."""
        return conic_function(name, self.conic_source(name))

    def _build_maps(self) -> None:
        """Index arrays from the nonzeros of H and A to the stage arrays (-1: a zero)."""
        N, nx, ng = self.N, self.nx, self.ng
        hm, am = self._h_map, self._a_map
        w = [np.concatenate([self.xi[k], self.ui[k]]) for k in range(N)]
        self._w = w
        self._H = np.array([hm[np.ix_(wk, wk)] for wk in w])
        self._HN = hm[np.ix_(self.xi[N], self.xi[N])]
        self._D = np.array([np.diag(am[np.ix_(self.gap[k], self.xi[k + 1])]) for k in range(N)])
        if (self._D < 0).any():
            raise InvalidInputError("StructuredQP: a gap row without its next-state entry")
        self._Ab = np.array([am[np.ix_(self.gap[k], self.xi[k])] for k in range(N)])
        self._Bb = np.array([am[np.ix_(self.gap[k], self.ui[k])] for k in range(N)])
        C = np.full((N, ng, nx + self.nu), -1)
        for k in range(N):
            C[k, :len(self.lin[k])] = am[np.ix_(self.lin[k], w[k])]
        self._C = C
        self._CN = am[np.ix_(self.lin[N], self.xi[N])]

    def stage_data(self) -> dict[str, np.ndarray]:
        """The stage form of the QP now in the engine's QP buffers (``RiccatiQP.solve``'s
        keyword arguments)."""
        a = self.engine.conic.args
        h, av = np.append(a["h"], 0.0), np.append(a["a"], 0.0)     # index -1: a zero
        N, nx, ng = self.N, self.nx, self.ng
        w = self._w
        lb = np.array([a["lbx"][wk] for wk in w])
        ub = np.array([a["ubx"][wk] for wk in w])
        lb[0, :nx], ub[0, :nx] = -np.inf, np.inf            # x_0 is fixed through x0
        D = av[self._D][:, :, None]
        lg, ug = np.full((N, ng), -np.inf), np.full((N, ng), np.inf)
        for k in range(N):
            n = len(self.lin[k])
            lg[k, :n], ug[k, :n] = a["lba"][self.lin[k]], a["uba"][self.lin[k]]
        rN = self.lin[N]
        return {"lam0": self.guess(), "H": h[self._H],
                "g": np.array([a["g"][wk] for wk in w]), "lb": lb, "ub": ub,
                "HN": h[self._HN], "gN": a["g"][self.xi[N]], "lbN": a["lbx"][self.xi[N]],
                "ubN": a["ubx"][self.xi[N]], "x0": a["lbx"][self.xi[0]].copy(),
                "A": -av[self._Ab] / D, "B": -av[self._Bb] / D,
                "c": np.array([a["lba"][self.gap[k]] for k in range(N)]) / D[:, :, 0],
                "C": av[self._C], "lg": lg, "ug": ug, "CN": av[self._CN], "lgN": a["lba"][rN],
                "ugN": a["uba"][rN]}

    def guess(self) -> np.ndarray:
        """The warm start's multiplier guess in the stage rows ([ub; lb; ug; lg] per stage,
        ``RiccatiSolution.lam``'s layout) from CasADi's signed ``lam_x0``, ``lam_a0`` in the
        buffers: +v on a variable's or row's upper row, -v on its lower row (the C conic
        front-end does the same)."""
        a = self.engine.conic.args
        lx, la = np.asarray(a["lam_x0"]), np.append(a["lam_a0"], 0.0)     # index -1: none
        parts = []
        for k in range(self.N + 1):
            v = lx[self._w[k]] if k < self.N else lx[self.xi[self.N]]
            if k == 0:
                v = np.concatenate([np.zeros(self.nx), v[self.nx:]])     # x_0 fixed
            n_rows = self.ng if k < self.N else len(self.lin[self.N])
            rows = np.full(n_rows, -1)
            rows[:len(self.lin[k])] = self.lin[k]
            r = la[rows]
            parts += [v, -v, r, -r]
        return np.concatenate(parts)

    def solve(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, RiccatiSolution]:
        """Solve the QP in the engine's buffers: (z, lam_x, lam_a) in the sparse QP's order and
        CasADi's conventions (H z + g + Aᵀ lam_a + lam_x = 0), and the stage solution."""
        sol = self.solver.solve(**self.stage_data())
        a = self.engine.conic.args
        N, nx = self.N, self.nx
        z, lam_x = np.zeros(a["g"].size), np.zeros(a["g"].size)
        lam_a = np.zeros(a["lba"].size)
        z[self.xi.ravel()] = sol.x.ravel()
        z[self.ui.ravel()] = sol.u.ravel()
        dual = sol.lam_upper - sol.lam_lower                  # (N+1, nx+nu)
        lam_x[self.ui.ravel()] = dual[:N, nx:].ravel()
        lam_x[self.xi[1:N].ravel()] = dual[1:N, :nx].ravel()
        lam_x[self.xi[N]] = dual[N, :nx]
        lam_x[self.xi[0]] = -sol.pi[0]                        # the fixed x_0
        D = np.append(a["a"], 0.0)[self._D]
        rows = sol.lam_rows_upper - sol.lam_rows_lower
        for k in range(N):
            lam_a[self.gap[k]] = -sol.pi[k + 1] / D[k]
            lam_a[self.lin[k]] = rows[k, :len(self.lin[k])]
        lam_a[self.lin[N]] = rows[N, :len(self.lin[N])]
        return z, lam_x, lam_a, sol


class RiccatiConic:
    """A stand-in for the sparse engine's ``solvers.qp.ConicQP`` that solves the QP in the
    same buffers (``args``) by ``StructuredQP`` and writes ``res`` as CasADi's conic does.
    The engine's multipliers (``lam_x0``, ``lam_a0``) are the warm start's active-set guess
    (``RiccatiQP``'s ``warm_steps``); ``warm_accepted`` / ``solves`` count the QPs whose
    answer was the warm start's / all QPs since construction or ``reset``."""

    def __init__(self, conic: Any, structured: StructuredQP) -> None:
        self.args, self.H, self.A, self.fn = conic.args, conic.H, conic.A, conic.fn
        self.tol, self.primal_tol = conic.tol, conic.primal_tol
        self.solver = STRUCTURED_QP
        self.structured = structured
        self.res = {key: np.zeros_like(value) for key, value in conic.res.items()}
        self._solved = False
        self.stats = np.zeros(STATS)
        self.warm_accepted = 0
        self.solves = 0
        fn = structured.c_function
        self._c = None if fn is None else BoundBuffers(
            fn, [self.args[key] for key in fn.name_in()],
            [self.stats if key == "stats" else self.res[key] for key in fn.name_out()])

    def solve(self) -> tuple[bool, str, int]:
        """Solve the QP in ``args``; (success, status, iterations), ``res`` filled, and
        ``residuals`` (computed when read) = (primal, stationarity) relative as
        ``solvers.qp.ConicQP``'s. The answer is accepted on the interior point's own test
        (KKT residuals and duality measure below its ``tol``); ``res["cost"]`` is not
        filled (the engine does not read it)."""
        if self._c is not None:           # C: straight from and into the buffers
            self._c.evaluate()
            success, iterations, residual = bool(self.stats[1]), int(self.stats[0]), \
                float(self.stats[2])
            warm = bool(self.stats[3])
        else:
            z, lam_x, lam_a, sol = self.structured.solve()
            self.res["x"][:], self.res["lam_x"][:], self.res["lam_a"][:] = z, lam_x, lam_a
            success, iterations, residual = sol.success, sol.iterations, sol.residual
            warm = sol.warm
        self._solved = True
        self.solves += 1
        self.warm_accepted += warm
        if success:
            return True, "ok", iterations
        return False, f"riccati: KKT residual {residual:.2e} after {iterations} " \
            "iterations", iterations

    @property
    def residuals(self) -> tuple[float, float]:
        """(primal, stationarity) of the last solve, relative as ``solvers.qp.ConicQP``'s:
        bounds and rows to 1 + max(|z|, |Az|), H z + g + Aᵀλ_a + λ_x to 1 + max|g| (NaN
        before the first solve)."""
        if not self._solved:
            return float("nan"), float("nan")
        a, z = self.args, self.res["x"]
        Hz, Az = self.H @ z, self.A @ z
        primal = max((a["lbx"] - z).max(initial=0.0), (z - a["ubx"]).max(initial=0.0),
                     (a["lba"] - Az).max(initial=0.0), (Az - a["uba"]).max(initial=0.0))
        dual = np.abs(Hz + a["g"] + self.A.T @ self.res["lam_a"] + self.res["lam_x"]).max(
            initial=0.0)
        size = 1.0 + max(np.abs(z).max(initial=0.0), np.abs(Az).max(initial=0.0))
        return float(primal / size), float(dual / (1.0 + np.abs(a["g"]).max(initial=0.0)))

    def reset(self) -> None:
        """Forget the warm start's guess (``lam_x0``, ``lam_a0`` zeroed: the next QP's guess
        is the empty active set, as the exported C step's after its init) and the counts."""
        self.args["lam_x0"][:] = 0.0
        self.args["lam_a0"][:] = 0.0
        self.warm_accepted = self.solves = 0


def _nonzero_map(pattern: Any) -> np.ndarray:
    """(rows, cols) -> index of the entry among the nonzeros of ``pattern`` (column-major), -1
    where the pattern has no entry."""
    out = np.full((pattern.size1(), pattern.size2()), -1)
    rows, colind = np.array(pattern.row()), np.array(pattern.colind())
    for j in range(pattern.size2()):
        out[rows[colind[j]:colind[j + 1]], j] = np.arange(colind[j], colind[j + 1])
    return out
