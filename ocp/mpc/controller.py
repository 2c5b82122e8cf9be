"""Model predictive control built once from an ``OCP`` and stepped every control period.

    ocp = OCP(model, N=20, T=1.0)                  # horizon T, N stages of dt = T / N
    x_ref = ocp.parameter("x_ref", model.nx)       # a stage-wise reference
    ocp.running_cost(dot(ocp.x - x_ref, Q @ (ocp.x - x_ref)) + R * ocp.u ** 2)
    mpc = MPC(ocp, reference="x_ref", scheme="rti", qp_solver="daqp")
    u = mpc.step(x_measured, t, reference=x_ref_over_horizon)

The OCP's initial-state condition is replaced by the measured state. Costs mean what they
mean in ``OCPSolver`` with the same transcription: ``running_cost(L)`` is ∫L dt, integrated
by the prediction's own RK quadrature (a reference is held over each period), and
``stage_cost(S)`` is Σ_k S(x_k, u_k, t_k) at the nodes (``stage_cost(ocp.dt * S)`` for the
dt-weighted sums of acados); the terminal cost and final-state / boundary conditions act on
x_N, path constraints on every stage (u-free ones also on x_N), state bounds on x_1..x_N,
control bounds on u_0..u_{N-1}. The prediction is the transcription's (default
``MultipleShooting(integrator, substeps)``: explicit RK with the control held).

Schemes (``scheme``):
  * ``"rti"``: real-time iteration, one Gauss-Newton SQP step per period on the
    multiple-shooting QP, condensed to the controls (``ocp._condensed``; small problems) or
    stage-structured and sparse (``ocp._sparse_qp``; larger states), see ``condensing``,
    solved by ``qp_solver`` (``"daqp"``, ``"qpoases"``, ``"casadi_osqp"``, ``"qrqp"``, ... through
    ``solvers.qp.ConicQP``). ``prepare()`` builds the QP at the predicted state before the
    measurement and ``feedback(x)`` corrects it to the measurement (exact for the sparse QP,
    and for linear-quadratic problems when condensed) and solves it, which is what a
    real-time loop runs; ``step`` does both at the measured state.
  * ``"sqp"``: the same Gauss-Newton QP iterated to convergence (``max_iter``, ``tol``),
    with full steps (no line search): warm-started it converges in a few QPs; from a poor
    guess it may not, and the step is then reported as not converged (fallback).
  * ``"nlp"``: the full multiple-shooting NLP in stage order, solved by ``solver`` (``"ipopt"``
    or ``"fatrop"``) through ``solvers.nlp``.
The Gauss-Newton schemes ("rti", "sqp") take the generalised Gauss-Newton Hessian of the
cost (L's curvature at the linearised quadrature points; constraint curvature neglected):
the cost must be convex in (x, u), as tracking costs are; a step along negative curvature is refused (fallback) and the "nlp" scheme is the one for other costs.
Every scheme warm-starts from the previous plan shifted by one period (primal and, for the
NLP, dual). When a solve fails or runs out of time the step returns the first control of the
shifted previous plan and flags it (``mpc.last.fallback``); it raises only if
``raise_on_failure=True``.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ocp.errors import DimensionError, InvalidInputError, SolverError, UnknownNameError
from ocp.mpc.condensed import CondensedQP, build_condensed
from ocp.mpc.sparse import SparseQP, build_sparse
from ocp.mpc.stages import Stages, build_stages, param_offsets
from ocp.problem import OCP
from ocp.trajectory import Trajectory
from ocp.transcription import MultipleShooting, make_transcription
from solvers.buffers import FastFunction
from solvers.checks import merge_options, numeric_vector
from solvers.jit import compile_function
from solvers.nlp import NLPSolver
from solvers.qp import CASADI_CONIC, ConicQP

SCHEMES = ("rti", "sqp", "nlp")
CONIC_SOLVERS = CASADI_CONIC
"""QP solvers of the Gauss-Newton schemes: the ``casadi.conic`` names of the toolbox's one
table (``solvers.qp.QP_BACKENDS``; CasADi's OSQP is ``"casadi_osqp"``; HPIPM is not
offered, see there)."""

_MPC_QP_OPTIONS: dict[str, dict[str, Any]] = {
    "casadi_osqp": {"osqp": {"verbose": False, "eps_abs": 1e-9, "eps_rel": 1e-9,
                             "max_iter": 10000, "polish": False}},
}
"""Per-solver option overrides of the MPC's QPs (speed over polish for OSQP)."""


@dataclass(frozen=True)
class StepInfo:
    """What one MPC step did.

    Attributes:
        status: the solver's status string (``"fallback: ..."`` when the plan was reused).
        success: the solver converged (the QP of RTI was solved).
        iterations: QP solves (RTI, SQP) or NLP iterations.
        solve_time: wall time of the step in s (preparation + feedback).
        feedback_time: wall time from the measurement to the control in s.
        fallback: the returned control comes from the shifted previous plan.
    """

    status: str
    success: bool
    iterations: int
    solve_time: float
    feedback_time: float
    fallback: bool




class _GNEngine:
    """A QP-building Function bound to numpy buffers that it shares with the QP solver.

    The QP data are written by the preparation Function straight into the QP solver's input
    arrays, and the plan (X, U) lives in flat column-major arrays that both read: a step
    copies nothing but the measured state.
    """

    def __init__(self, qp: CondensedQP | SparseQP, conic: ConicQP, prep: ca.Function,
                 nxa: int, nu: int, N: int, nP: int) -> None:
        self.buf, self.eval = prep.buffer()
        self.Xf = np.zeros(nxa * (N + 1))
        self.Uf = np.zeros(nu * N)
        self.Pf = np.zeros(nP * (N + 1))
        self.x0 = np.zeros(nxa)
        for i, arr in enumerate((self.Xf, self.Uf, self.Pf, self.x0)):
            self.buf.set_arg(i, memoryview(arr))
        a = conic.args
        outs = [a["h"], a["g"], a["a"], a["lba"], a["uba"], a["lbx"], a["ubx"]]
        self.condensed = isinstance(qp, CondensedQP)
        if self.condensed:
            self.G = np.zeros((nxa * (N + 1)) * qp.n_du)
            self.c = np.zeros(nxa * (N + 1))
            outs += [self.G, self.c]
            self.Gm = self.G.reshape((nxa * (N + 1), qp.n_du), order="F")
            self.n_du = qp.n_du
        else:
            self.x_idx, self.u_idx = qp.x_idx, qp.u_idx
            self.x0_lb, self.x0_ub = a["lbx"][:nxa], a["ubx"][:nxa]   # views: Δx_0 bounds
        for i, arr in enumerate(outs):
            self.buf.set_res(i, memoryview(arr))
        self.X = self.Xf.reshape((nxa, N + 1), order="F")
        self.U = self.Uf.reshape((nu, N), order="F")
        self.P = self.Pf.reshape((nP, N + 1), order="F")

    def apply(self, z: np.ndarray) -> float:
        """Add the QP step ``z`` to the plan; returns max |Δu|."""
        if self.condensed:
            du = z[:self.n_du]
            self.Xf += self.Gm @ du
            self.Xf += self.c
        else:
            du = z[self.u_idx]
            self.Xf += z[self.x_idx]
        self.Uf += du
        return float(np.max(np.abs(du))) if du.size else 0.0


def _compiled(fn: ca.Function, jit: bool, flags: Sequence[str] = ("-O1",)) -> ca.Function:
    """``fn`` itself, or a copy compiled with the system C compiler."""
    return compile_function(fn, flags) if jit else fn


class MPC:
    """An MPC controller built once from ``problem`` (see the module docstring).

    Args:
        problem: the ``OCP`` with a fixed horizon T and N stages (dt = T / N is the period).
        scheme: ``"rti"`` (default), ``"sqp"`` or ``"nlp"``.
        solver: NLP solver of the ``"nlp"`` scheme: ``"ipopt"`` or ``"fatrop"``.
        qp_solver: QP solver of ``"rti"`` / ``"sqp"`` (one of ``CONIC_SOLVERS``); default
            ``"daqp"`` for the condensed QP and ``"qrqp"`` for the sparse one (the fastest
            measured on the cart-pole and on a 10-state quadrotor).
        reference: name of a problem parameter (``ocp.parameter``) that varies along the
            horizon: ``step(reference=...)`` takes its value per stage.
        transcription: the transcription of the prediction (default
            ``MultipleShooting(integrator, substeps)``): ``"rti"`` / ``"sqp"`` take a
            ``MultipleShooting`` with an explicit RK, ``"nlp"`` any transcription.
        integrator, substeps: explicit RK of the default ``MultipleShooting`` (ignored when
            ``transcription`` is given).
        input_rate: limits on |du/dt| per control (units/s), or None.
        soft_states: state names whose bounds become soft (exact L1 penalty).
        soft_constraints: names of path / boundary constraints that become soft.
        soft_weight: L1 penalty weight of the slacks (must exceed the multipliers).
        max_iter, tol: SQP iterations and step tolerance (``"sqp"``) or NLP limits.
        time_limit: NLP wall-time limit per step in s (IPOPT ``max_wall_time``).
        regularization: added to the QP Hessian diagonal.
        raise_on_failure: raise ``SolverError`` instead of falling back to the previous plan.
        condensing: ``"rti"``/``"sqp"``: eliminate the states and solve a dense QP in the
            controls (O(N²) to build; best for small states and short horizons), or solve the
            stage-structured sparse QP (O(N) to build; sparse ``"casadi_osqp"`` or ``"qrqp"``).
            ``None``: condense when nx <= 6 and N·nu <= 60.
        first_step_iterations: Gauss-Newton iterations (at most) of the first RTI step, whose
            plan is a cold guess; later RTI steps take one.
        qp_fallback: QP solver tried when ``qp_solver`` fails on a step's QP (default
            ``"daqp"``, dense active set: slower on large sparse QPs, but robust), or None.
        warm_start: start each step from the previous plan shifted by one period (primal and
            dual); False restarts every step from the initial guess (for comparisons).
        jit: compile the QP-building Function (``"rti"``, ``"sqp"``) or the NLP (``"nlp"``)
            with the system C compiler: seconds at build, several times faster steps.
        qp_options, nlp_options: extra options for the QP / NLP plugin.
    """

    def __init__(self, problem: OCP, *, scheme: str = "rti", solver: str = "ipopt",
                 qp_solver: str | None = None, reference: str | None = None,
                 transcription: Any = None, integrator: str = "rk4", substeps: int = 1,
                 input_rate: Sequence[float] | float | None = None,
                 soft_states: Sequence[str] = (), soft_constraints: Sequence[str] = (),
                 soft_weight: float = 1e4, max_iter: int | None = None, tol: float = 1e-8,
                 time_limit: float | None = None, regularization: float = 1e-10,
                 raise_on_failure: bool = False, jit: bool = False, warm_start: bool = True,
                 condensing: bool | None = None, qp_fallback: str | None = "daqp",
                 first_step_iterations: int = 10,
                 qp_options: Mapping[str, Any] | None = None,
                 nlp_options: Mapping[str, Any] | None = None) -> None:
        if not isinstance(problem, OCP):
            raise InvalidInputError(f"problem: expected an ocp.OCP, got {type(problem).__name__}")
        if scheme not in SCHEMES:
            raise UnknownNameError(f"scheme: unknown {scheme!r}; expected one of {list(SCHEMES)}")
        if scheme != "nlp" and qp_solver is not None and qp_solver not in CONIC_SOLVERS:
            raise UnknownNameError(f"qp_solver: unknown {qp_solver!r}; expected one of "
                                   f"{list(CONIC_SOLVERS)}")
        if scheme != "nlp" and qp_fallback is not None and qp_fallback not in CONIC_SOLVERS:
            raise UnknownNameError(f"qp_fallback: unknown {qp_fallback!r}; expected one of "
                                   f"{list(CONIC_SOLVERS)} or None")
        if not soft_weight > 0:
            raise InvalidInputError(f"soft_weight: expected > 0, got {soft_weight}")
        rate = None if input_rate is None else np.atleast_1d(np.asarray(input_rate, float))
        self.problem = problem
        self.model = problem.model
        self.scheme = scheme
        self.solver_name = solver if scheme == "nlp" else qp_solver
        self.raise_on_failure = raise_on_failure
        self.warm_start = bool(warm_start)
        self.first_step_iterations = max(1, int(first_step_iterations))
        self.tol = float(tol)
        self.max_iter = int(max_iter if max_iter is not None else (20 if scheme == "sqp" else 1))
        self.transcription = _prediction(transcription, integrator, substeps)
        self.st: Stages = build_stages(problem, reference=reference,
                                       transcription=self.transcription, input_rate=rate,
                                       soft_states=soft_states,
                                       soft_constraints=soft_constraints)
        st = self.st
        self.N, self.dt = st.N, st.dt
        self.nx, self.nu = st.nx, st.nu
        self._p = np.array(problem.p_value, dtype=float)
        self._theta = st.user_default.copy()
        self._offsets = param_offsets(problem)
        self._F = FastFunction(st.F)
        self._build_time = time.perf_counter()
        if scheme == "nlp":
            self._build_nlp(solver, soft_weight, time_limit, jit, dict(nlp_options or {}),
                            max_iter)
        else:
            if condensing is None:      # dense condensing pays off for small states only
                condensing = st.nxa <= 6 and st.N * st.nu <= 60
            if qp_solver is None:       # measured fastest: dense active set / sparse qrqp
                qp_solver = "daqp" if condensing else "qrqp"
                self.solver_name = qp_solver
            self.condensing = bool(condensing)
            qopts = dict(qp_options or {})
            if self.condensing:
                self.qp: CondensedQP | SparseQP = build_condensed(st, soft_weight,
                                                                  regularization)
                h_sp = ca.Sparsity.dense(self.qp.nz, self.qp.nz)
                a_sp = ca.Sparsity.dense(self.qp.m, self.qp.nz)
            else:
                self.qp = build_sparse(st, soft_weight, regularization)
                h_sp, a_sp = self.qp.h_sp, self.qp.a_sp
            self._conic = _conic(h_sp, a_sp, qp_solver, qopts)
            # a second, robust QP solver for the rare QP the first one does not solve
            fallback = qp_fallback if qp_fallback != qp_solver else None
            self._conic_fb = _conic(h_sp, a_sp, fallback, {}) if fallback else None
            self._gn = _GNEngine(self.qp, self._conic, _compiled(self.qp.prep, jit), st.nxa,
                                 st.nu, st.N, st.nP)
        self._prep_sens: FastFunction | None = None
        self._qp_shift: tuple[np.ndarray, np.ndarray] | None = None
        self._last_step_norm = np.inf
        self._build_time = time.perf_counter() - self._build_time
        self.reset()

    # ------------------------------------------------------------------ state of the plan
    def reset(self, x_guess: Any = None, u_guess: Any = None) -> None:
        """Forget the plan; the next step starts from ``x_guess`` (default: the measured
        state at every stage) and ``u_guess`` (default 0, clipped to the bounds)."""
        st = self.st
        u0 = np.zeros(st.nu) if u_guess is None else _vector(u_guess, st.nu, "u_guess")
        u0 = np.clip(u0, st.ua_lb, st.ua_ub)
        if self.scheme == "nlp":
            self._X = np.zeros((st.nxa, st.N + 1), order="F")
            self._U = np.zeros((st.nu, st.N), order="F")
        else:
            self._X, self._U = self._gn.X, self._gn.U      # views of the bound buffers
        self._U[:] = u0[:, None]
        self._u_guess0 = u0.copy()
        self._has_plan = False
        if self.scheme != "nlp":
            self._conic.reset()
        self._x_guess = None if x_guess is None else _vector(x_guess, st.nx, "x_guess")
        self._u_prev = u0.copy()
        self._lam_g: np.ndarray | None = None
        self._lam_x: np.ndarray | None = None
        self._lam_qp: tuple[np.ndarray, np.ndarray] | None = None
        self._prepared: tuple[Any, ...] | None = None
        self._t_last = 0.0
        self.last: StepInfo | None = None

    def _cold_start(self) -> None:
        self._has_plan = False
        if self.scheme != "nlp":
            self._conic.reset()
        self._U[:] = self._u_guess0[:, None]
        self._lam_g = self._lam_x = None
        self._lam_qp = None

    @property
    def build_time(self) -> float:
        """Seconds spent building (transcribing, compiling) the controller."""
        return self._build_time

    @property
    def plan(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The last step's plan: states (N+1, nx) and controls (N, nu), or None."""
        if self.last is None:
            return None
        return self._X_plan[:self.nx].T.copy(), self._U_plan.T.copy()

    def prediction(self) -> Trajectory | None:
        """The last step's plan as a ``Trajectory`` (times from the step's t), or None."""
        if self.last is None:
            return None
        t = self._t_last + self.dt * np.arange(self.N + 1)
        return Trajectory(t, self._X_plan[:self.nx].T, self._U_plan.T, model=self.model,
                          label=f"MPC prediction at t = {self._t_last:.3f} s",
                          converged=bool(self.last.success) if self.last else True)

    def stage_cost(self, x: Any, u: Any, t: float = 0.0, reference: Any = None,
                   parameters: Mapping[str, Any] | None = None) -> float:
        """The controller's stage cost dt · L(x, u) at time ``t`` (for closed-loop costs)."""
        xa = self._augment(x)
        Pm = self._stage_parameters(xa, float(t), reference, parameters)
        return float(self.st.L(xa, _vector(u, self.nu, "u"), Pm[:, 0]))

    # ------------------------------------------------------------------ parameters
    def _stage_parameters(self, xa: np.ndarray, t: float, reference: Any,
                          parameters: Mapping[str, Any] | Any | None) -> np.ndarray:
        st = self.st
        p, theta = self._p, self._theta
        if parameters is not None:
            p, theta = p.copy(), theta.copy()
            if not isinstance(parameters, Mapping):
                raise InvalidInputError("parameters: expected a mapping {name: value} of model "
                                        "or problem parameters")
            names = [n for n in self._offsets if n != st.reference]
            for name, value in parameters.items():
                if name in names:
                    sl = self._offsets[name]
                    theta[sl] = _vector(value, sl.stop - sl.start, f"parameter {name!r}")
                elif name in self.model.param_names:
                    p[self.model.param_index(name)] = _vector(value, 1, f"parameter {name!r}")[0]
                else:
                    raise UnknownNameError(
                        f"parameters: unknown {name!r}; expected problem parameters "
                        f"{names} or model parameters {list(self.model.param_names)}")
        R = self._reference(reference, t)
        K = st.N + 1
        Pm = np.empty((st.nP, K))
        Pm[:st.n_p] = p[:, None]
        o = st.n_p
        Pm[o:o + st.n_user] = theta[:, None]
        Pm[o + st.ref_rows.start:o + st.ref_rows.stop] = R.T
        o += st.n_user
        Pm[o] = t + self.dt * np.arange(K)
        Pm[o + 1:] = xa[:, None]
        return Pm

    def _reference(self, reference: Any, t: float) -> np.ndarray:
        st = self.st
        K = st.N + 1
        if st.n_r == 0:
            if reference is not None:
                raise InvalidInputError("reference: this MPC has no reference parameter; build it"
                                        " with MPC(ocp, reference='<parameter name>')")
            return np.zeros((K, 0))
        if reference is None:
            return np.tile(st.r_default, (K, 1))
        if callable(reference):
            times = t + self.dt * np.arange(K)
            try:                       # one vectorised call over the stage times
                arr = np.asarray(reference(times), dtype=float)
            except (TypeError, ValueError):
                arr = np.zeros(0)
            if arr.shape == (K, st.n_r) and np.all(np.isfinite(arr)):
                return arr
            if arr.shape == (st.n_r, K) and np.all(np.isfinite(arr)):
                return arr.T
            # a reference written for scalar t only: one call per stage
            return np.array([_vector(reference(tk), st.n_r, "reference(t)") for tk in times])
        arr = np.asarray(reference, dtype=float)
        if arr.ndim == 1:
            return np.tile(_vector(arr, st.n_r, "reference"), (K, 1))
        if arr.ndim == 2 and arr.shape[1] == st.n_r and arr.shape[0] >= K:
            return arr[:K]
        if arr.ndim == 2 and arr.shape[1] == st.n_r and arr.shape[0] >= 1:
            return np.vstack([arr, np.tile(arr[-1], (K - arr.shape[0], 1))])
        raise DimensionError(f"reference: expected ({st.n_r},), (K, {st.n_r}) per stage or a "
                             f"callable r(t); got shape {arr.shape}")

    def _augment(self, x: Any) -> np.ndarray:
        xv = _vector(x, self.nx, "x (measured state)")
        if self.st.nxa > self.nx:
            return np.concatenate([xv, self._u_prev])
        return xv

    def _initial_plan(self, xa: np.ndarray) -> None:
        st = self.st
        if not self._has_plan:
            start = xa.copy()
            if self._x_guess is not None:
                start[:st.nx] = self._x_guess
            self._X[:] = start[:, None]
            self._X[:, 0] = xa
            self._has_plan = True

    # ------------------------------------------------------------------ stepping
    def step(self, x: Any, t: float = 0.0, reference: Any = None,
             parameters: Mapping[str, Any] | None = None) -> np.ndarray:
        """The control (nu,) to apply now, for the measured state ``x`` (nx,) at time ``t``.

        ``reference``: the reference parameter per stage ((N+1, n_r), fewer rows repeat the
        last), constant (n_r,), or a callable r(t) (called once with the (N+1,) stage times
        when it returns (N+1, n_r) or (n_r, N+1), else once per stage with a scalar t).
        ``parameters``: {name: value} of problem or model parameters for this step.
        """
        start = time.perf_counter()
        xa = self._augment(x)
        Pm = self._stage_parameters(xa, float(t), reference, parameters)
        if not self.warm_start:
            self._cold_start()
        first = not self._has_plan
        self._initial_plan(xa)
        self._X_before, self._U_before = self._X.copy(), self._U.copy()
        if self.scheme == "nlp":
            ok, status, iters = self._solve_nlp(Pm, xa)
        else:
            # RTI: a cold first plan (constant state, u = guess) is a poor linearisation
            # point, so the first step iterates to convergence like SQP
            iterations = self.first_step_iterations if first else None
            ok, status, iters = self._solve_gn(Pm, xa, iterations)
        elapsed = time.perf_counter() - start
        return self._finish(ok, status, iters, elapsed, elapsed, float(t))

    def prepare(self, t: float, reference: Any = None,
                parameters: Mapping[str, Any] | None = None) -> None:
        """RTI preparation phase: build the QP around the shifted plan before the state is
        measured (at the predicted first state). ``feedback(x)`` completes the step."""
        if self.scheme != "rti":
            raise InvalidInputError("prepare/feedback: only the 'rti' scheme has the split")
        if not self._has_plan:
            raise InvalidInputError("prepare: call step() once first (there is no plan yet)")
        start = time.perf_counter()
        gn = self._gn
        xa_pred = self._X[:, 0].copy()
        Pm = self._stage_parameters(xa_pred, float(t), reference, parameters)
        if self.condensing:
            if self._prep_sens is None:
                self._prep_sens = FastFunction(self.qp.prep_sensitivity)
            data = self._prep_sens(gn.Xf, gn.Uf, Pm.ravel(order="F"), xa_pred)
            data = [np.array(d, copy=True) for d in data]
        else:
            gn.P[:] = Pm
            gn.x0[:] = xa_pred
            gn.eval()                         # straight into the QP solver's buffers
            data = []
        self._prepared = (data, xa_pred, float(t), time.perf_counter() - start)

    def feedback(self, x: Any) -> np.ndarray:
        """RTI feedback phase: the control for the measured ``x`` from the prepared QP.

        Sparse QP: the measurement only fixes Δx_0 = x - x̄_0 through its bounds, so the
        prepared QP is exact. Condensed QP: Δx_0 enters the gradient, the row bounds and the
        state offsets, which are corrected to first order in Δx_0 (exact for linear dynamics,
        quadratic costs and linear constraints); Hessian and rows stay as prepared."""
        if self._prepared is None:
            raise InvalidInputError("feedback: call prepare() first")
        start = time.perf_counter()
        data, xa_pred, t, t_prep = self._prepared
        self._prepared = None
        self._X_before, self._U_before = self._X.copy(), self._U.copy()
        dx0 = self._augment(x) - xa_pred
        gn = self._gn
        if self.condensing:
            H, g, A, lba, uba, lbz, ubz, G, c, dg, dl, du, dc = data
            a = self._conic.args
            a["h"][:] = H.ravel(order="F")
            a["g"][:] = g + dg @ dx0
            a["a"][:] = A.ravel(order="F")
            a["lba"][:] = lba + dl @ dx0
            a["uba"][:] = uba + du @ dx0
            a["lbx"][:] = lbz
            a["ubx"][:] = ubz
            gn.G[:] = G.ravel(order="F")
            gn.c[:] = c + dc @ dx0
        else:
            gn.x0_lb[:] = dx0
            gn.x0_ub[:] = dx0
        ok, status, iters = self._qp_solve_update()
        fb = time.perf_counter() - start
        return self._finish(ok, status, iters, t_prep + fb, fb, t)

    # ------------------------------------------------------------------ Gauss-Newton
    def _solve_gn(self, Pm: np.ndarray, xa: np.ndarray,
                  iterations: int | None = None) -> tuple[bool, str, int]:
        gn = self._gn
        gn.P[:] = Pm
        gn.x0[:] = xa
        total = 0
        ok, status = False, "not run"
        one_step = self.scheme == "rti" and iterations is None
        for _ in range(iterations or self.max_iter):
            gn.eval()
            ok, status, _ = self._qp_solve_update()
            total += 1
            if not ok or one_step or self._last_step_norm < self.tol:
                break
        if ok and self.scheme == "sqp" and self._last_step_norm >= self.tol:
            status = f"sqp: step norm {self._last_step_norm:.2e} >= tol after {total} QPs"
            ok = False
        return ok, status, total

    def _qp_solve_update(self) -> tuple[bool, str, int]:
        """Solve the QP whose data are in the conic buffers; apply the step to the plan."""
        qp = self._conic
        a = qp.args
        if self._lam_qp is not None:
            a["lam_x0"][:], a["lam_a0"][:] = self._lam_qp
        ok, status, iters = qp.solve()
        if not ok and self._conic_fb is not None:
            fb = self._conic_fb
            for key, arr in qp.args.items():
                fb.args[key][:] = arr
            ok, status2, iters = fb.solve()
            if ok:
                for key, arr in fb.res.items():
                    qp.res[key][:] = arr
                status = f"{qp.solver} failed ({status}); solved by {fb.solver}"
        z = qp.res["x"]
        if not ok:
            self._last_step_norm = np.inf
            if "curvature" in status:
                status += "; the cost is not convex in (x, u): use scheme='nlp'"
            return False, f"qp {self.solver_name}: {status}", iters
        self._lam_qp = (qp.res["lam_x"].copy(), qp.res["lam_a"].copy())
        self._last_step_norm = self._gn.apply(z)
        return True, status, iters

    # ------------------------------------------------------------------ full NLP
    def _build_nlp(self, solver: str, soft_weight: float, time_limit: float | None, jit: bool,
                   options: dict[str, Any], max_iter: int | None) -> None:
        st = self.st
        N, nxa, nu, nP = st.N, st.nxa, st.nu, st.nP
        Pm = ca.MX.sym("Pm", nP, N + 1)
        w, g, lbg, ubg, lbw, ubw = [], [], [], [], [], []
        cost = ca.MX(0)
        X = [ca.MX.sym(f"x{k}", nxa) for k in range(N + 1)]
        U = [ca.MX.sym(f"u{k}", nu) for k in range(N)]
        S: list[ca.MX] = []
        self._w_layout: list[tuple[str, int, slice]] = []
        self._g_blocks: list[slice] = []
        off = 0
        goff = 0

        def add_var(kind: str, k: int, v: ca.MX, lb: np.ndarray, ub: np.ndarray) -> None:
            nonlocal off
            w.append(v)
            lbw.append(lb)
            ubw.append(ub)
            self._w_layout.append((kind, k, slice(off, off + v.numel())))
            off += v.numel()

        def rows_of(k: int) -> Any:
            return st.first if k == 0 else (st.mid if k < N else st.last)

        for k in range(N + 1):
            xlb = np.full(nxa, -np.inf) if k == 0 else st.xa_lb
            xub = np.full(nxa, np.inf) if k == 0 else st.xa_ub
            add_var("x", k, X[k], xlb, xub)
            if k < N:
                add_var("u", k, U[k], st.ua_lb, st.ua_ub)
            rows = rows_of(k)
            ns = int(np.count_nonzero(rows.soft))
            sk = ca.MX.sym(f"s{k}", ns)
            S.append(sk)
            if ns:
                add_var("s", k, sk, np.zeros(ns), np.full(ns, np.inf))
                cost += soft_weight * ca.sum1(sk)
            gstart = goff
            if k < N:
                cost += st.L(X[k], U[k], Pm[:, k])
                g.append(X[k + 1] - st.F(X[k], U[k], Pm[:, k]))   # FATROP: x_{k+1} - F
                lbg.append(np.zeros(nxa))
                ubg.append(np.zeros(nxa))
                goff += nxa
            else:
                cost += st.M(X[k], Pm[:, k])
            if k == 0:
                g.append(X[0] - Pm[nP - nxa:, 0])
                lbg.append(np.zeros(nxa))
                ubg.append(np.zeros(nxa))
                goff += nxa
            if rows.n:
                e = rows.fn(X[k], U[k], Pm[:, k]) if k < N else rows.fn(X[k], Pm[:, k])
                hard = np.flatnonzero(~rows.soft)
                soft = np.flatnonzero(rows.soft)
                if hard.size:
                    g.append(e[hard.tolist()])
                    lbg.append(rows.lb[hard])
                    ubg.append(rows.ub[hard])
                    goff += hard.size
                if soft.size:
                    es = e[soft.tolist()]
                    g.append(es + sk)
                    lbg.append(rows.lb[soft])
                    ubg.append(np.full(soft.size, np.inf))
                    g.append(es - sk)
                    lbg.append(np.full(soft.size, -np.inf))
                    ubg.append(rows.ub[soft])
                    goff += 2 * soft.size
            self._g_blocks.append(slice(gstart, goff))
        nlp = {"x": ca.vertcat(*w), "f": cost, "g": ca.vertcat(*g), "p": ca.vec(Pm)}
        self._lbw, self._ubw = np.concatenate(lbw), np.concatenate(ubw)
        extra: dict[str, Any] = {}
        if time_limit is not None and solver != "ipopt":
            raise InvalidInputError(f"time_limit: only the 'ipopt' NLP solver takes a wall-time "
                                    f"limit, got solver {solver!r}; bound max_iter instead")
        if solver == "ipopt":
            ip: dict[str, Any] = {"warm_start_init_point": "yes", "warm_start_bound_push": 1e-9,
                                  "warm_start_mult_bound_push": 1e-9, "mu_init": 1e-3}
            if time_limit is not None:
                ip["max_wall_time"] = float(time_limit)
            extra["ipopt"] = ip
        for key, val in options.items():
            if isinstance(val, Mapping) and isinstance(extra.get(key), dict):
                extra[key].update(val)
            else:
                extra[key] = val
        self._nlp = NLPSolver(nlp, solver, lbg=np.concatenate(lbg), ubg=np.concatenate(ubg),
                              jit=jit, max_iter=max_iter, options=extra,
                              name=f"mpc_{self.model.name}")
        self._nlp_fn = self._nlp.function
        self._lbg, self._ubg = self._nlp.lbg, self._nlp.ubg
        self._nw = off
        self._index_maps()

    def _index_maps(self) -> None:
        """Index arrays between the NLP vector and the plan, and the one-period shifts of the
        primal and dual vectors (so no step loops over the horizon in Python)."""
        x_idx = np.concatenate([np.arange(sl.start, sl.stop) for kind, _, sl in self._w_layout
                                if kind == "x"])
        u_idx = np.concatenate([np.arange(sl.start, sl.stop) for kind, _, sl in self._w_layout
                                if kind == "u"]) if self.nu else np.zeros(0, dtype=int)
        self._wx_idx, self._wu_idx = x_idx, u_idx
        # dual shifts: block k takes block k+1 where widths agree, else keeps its own values
        self._g_shift = self._shift_permutation(self._g_blocks, self._lbg.size)
        by_key = {(kind, k): sl for kind, k, sl in self._w_layout}
        w_shift = np.arange(self._nw)
        for kind, k, sl in self._w_layout:
            nxt = by_key.get((kind, k + 1))
            if nxt is not None and k >= 1 and nxt.stop - nxt.start == sl.stop - sl.start:
                w_shift[sl] = np.arange(nxt.start, nxt.stop)
        self._w_shift = w_shift

    @staticmethod
    def _shift_permutation(blocks: list[slice], n: int) -> np.ndarray:
        perm = np.arange(n)
        for k in range(1, len(blocks) - 2):
            a, b = blocks[k], blocks[k + 1]
            if a.stop - a.start == b.stop - b.start:
                perm[a] = np.arange(b.start, b.stop)
        return perm

    def _w_from_plan(self) -> np.ndarray:
        wv = np.zeros(self._nw)
        wv[self._wx_idx] = self._X.ravel(order="F")
        wv[self._wu_idx] = self._U.ravel(order="F")
        return wv

    def _plan_from_w(self, wv: np.ndarray) -> None:
        self._X[:] = wv[self._wx_idx].reshape(self._X.shape, order="F")
        self._U[:] = wv[self._wu_idx].reshape(self._U.shape, order="F")

    def _solve_nlp(self, Pm: np.ndarray, xa: np.ndarray) -> tuple[bool, str, int]:
        args: dict[str, Any] = {"x0": self._w_from_plan(), "p": Pm.ravel(order="F"),
                                "lbx": self._lbw, "ubx": self._ubw, "lbg": self._lbg,
                                "ubg": self._ubg}
        if self._lam_g is not None:
            args["lam_g0"] = self._lam_g
            args["lam_x0"] = self._lam_x
        try:
            sol = self._nlp_fn(**args)
        except RuntimeError as exc:
            return False, f"nlp {self.solver_name}: {exc}".splitlines()[0], 0
        stats = self._nlp_fn.stats()
        ok = bool(stats.get("success", False))
        status = str(stats.get("return_status", ""))
        iters = int(stats.get("iter_count", 0))
        wv = np.array(sol["x"]).reshape(-1)
        if not np.all(np.isfinite(wv)):
            return False, f"nlp {self.solver_name}: non-finite iterate", iters
        if ok:
            self._plan_from_w(wv)
            self._lam_g = np.array(sol["lam_g"]).reshape(-1)
            self._lam_x = np.array(sol["lam_x"]).reshape(-1)
        return ok, status, iters

    # ------------------------------------------------------------------ bookkeeping
    def _finish(self, ok: bool, status: str, iters: int, elapsed: float, feedback: float,
                t: float) -> np.ndarray:
        st = self.st
        self._t_last = t
        if ok:
            u = self._U[:, 0].copy()
            fallback = False
        else:
            if self.raise_on_failure:
                raise SolverError(f"MPC step at t = {t:.4g} s failed", status=status,
                                  stats={"iter_count": iters})
            # the previous plan, shifted by one period (undo any partial SQP steps)
            self._X[:] = self._X_before
            self._U[:] = self._U_before
            u = self._U[:, 0].copy()
            fallback = True
            status = f"fallback: {status}"
        u = np.clip(u, st.ua_lb, st.ua_ub)
        self.last = StepInfo(status, ok, iters, elapsed, feedback, fallback)
        self._u_prev = u.copy()
        self._shift()
        return u

    def _shift(self) -> None:
        """Shift the plan by one period for the next step (warm start)."""
        X, U = self._X, self._U
        self._X_plan, self._U_plan = X.copy(), U.copy()   # the plan of this step
        xn = np.array(self._F(X[:, -1], U[:, -1], self._P_model()), copy=True)
        X[:, :-1] = X[:, 1:].copy()
        if np.all(np.isfinite(xn)):
            X[:, -1] = xn
        U[:, :-1] = U[:, 1:].copy()
        if self.scheme == "nlp" and self._lam_g is not None:
            self._lam_g = self._lam_g[self._g_shift]
            self._lam_x = self._lam_x[self._w_shift]
        if self._lam_qp is not None and self.scheme != "nlp":
            self._lam_qp = self._shift_qp_duals(*self._lam_qp)

    def _P_model(self) -> np.ndarray:
        """A stage parameter vector with the model parameters (all F depends on)."""
        P = np.zeros(self.st.nP)
        P[:self.st.n_p] = self._p
        return P

    def _shift_qp_duals(self, lam_x: np.ndarray, lam_a: np.ndarray) -> tuple[np.ndarray,
                                                                            np.ndarray]:
        """QP duals moved one stage earlier (entries with no counterpart start at 0)."""
        if self._qp_shift is None:
            self._qp_shift = (_stage_shift(self.qp.var_stage, self.st.N),
                              _stage_shift(self.qp.row_stage, self.st.N))
        xs, as_ = self._qp_shift
        return (np.where(xs >= 0, lam_x[np.maximum(xs, 0)], 0.0),
                np.where(as_ >= 0, lam_a[np.maximum(as_, 0)], 0.0))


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


def _prediction(transcription: Any, integrator: str, substeps: int) -> Any:
    """The transcription of the prediction: the given one, or multiple shooting."""
    if transcription is None:
        return MultipleShooting(integrator, substeps)
    return make_transcription(transcription)


def _conic(h_sp: ca.Sparsity, a_sp: ca.Sparsity, solver: str,
           options: Mapping[str, Any]) -> ConicQP:
    """The buffered, KKT-checked QP of ``solvers.qp`` with the MPC's option overrides."""
    opts = merge_options(_MPC_QP_OPTIONS.get(solver, {}), options)
    return ConicQP(h_sp, a_sp, solver, opts)


def _vector(value: Any, n: int, name: str) -> np.ndarray:
    """A finite vector (n,), through the toolbox's one check."""
    return numeric_vector(value, n, name)
