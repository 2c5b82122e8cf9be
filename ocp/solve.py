"""Solving an ``OCP`` (or ``MultiPhaseOCP``): transcription -> ``solvers.nlp`` -> ``Trajectory``.

    traj = ocp.solve(problem, transcription=Collocation(3), solver="ipopt")

    s = OCPSolver(problem, MultipleShooting(), solver="fatrop", jit=True)   # build once
    traj = s.solve()                                   # solve many: new guess / parameters
    traj = s.solve(params={"x_meas": x}, warm_start=True)

Every trajectory ``solve`` returns is validated (``ocp.validate``: CVODES re-simulation of the
controls exactly as the transcription interpolates them, bounds and path constraints on a fine
grid) unless ``validate=False``: the report is ``traj.validation`` and ``traj.ok`` says whether
the solver converged and the trajectory validated. It costs one CVODES run per interval:
measured on the cart-pole swing-up (4 states, IPOPT), 25 to 60 ms at N = 20 and about 0.19 s at
N = 100, i.e. 20 to 70 % of the solve (on a shared 2-core machine; 8 to 60 ms for the double
integrator at N = 20).
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from ocp.errors import (
    ConflictingBoundsError,
    DimensionError,
    InfeasibleError,
    InvalidInputError,
    SolverError,
    UnknownNameError,
)
from ocp.phases import Link, MultiPhaseOCP, MultiPhaseSolution
from ocp.precheck import precheck
from ocp.problem import OCP
from ocp.refine import attach_unrefined
from ocp.refine import refine as refine_solution
from ocp.terms import node_sums
from ocp.transcription import PhaseBlock, Transcription, make_transcription
from ocp.validate import validate as validate_trajectory
from solvers.checks import boolean, float_array, integer
from solvers.nlp import NLPResult, NLPSolver

if TYPE_CHECKING:
    from ocp.fddp import AutoSolver, FDDPSolver
    from ocp.sqp_riccati import RiccatiSQP


class OCPSolver:
    """An OCP transcribed and its NLP solver built once; ``solve`` may be called many times.

    Args:
        problem: an ``OCP`` or a ``MultiPhaseOCP``.
        transcription: a ``Transcription`` object or name (default ``MultipleShooting()``,
            with ``integrator="radau3"`` for a DAE model: rk4 cannot carry algebraic states);
            for multi-phase problems also a list with one per phase.
        solver: ``"auto"`` (default): ``"fddp"`` for a problem on a discrete model
            (``Model.discrete``) without inequality constraints and with only FDDP's options
            (``ocp.fddp``; where FDDP does not converge IPOPT solves from the same start and
            ``traj.stats["solver"]`` says "ipopt"), ``"ipopt"`` for every other problem;
            or one of ``"ipopt"``, ``"fatrop"``, ``"sqpmethod"``/``"sqp"``,
            ``"riccati-sqp"`` (``ocp.sqp_riccati``: exact-Hessian SQP on the C Riccati QP),
            ``"fddp"`` (``ocp.fddp``: Crocoddyl's feasibility-driven DDP, no inequality
            constraints).
        **nlp_options: passed to ``solvers.nlp.NLPSolver`` (``jit``, ``expand``, ``tol``,
            ``max_iter``, ``verbose``, ``progress``, ``qp_solver``, ``options``, ``hessian``:
            ``"exact"`` or ``"gauss-newton"``, IPOPT on one phase only).
    """

    def __init__(self, problem: OCP | MultiPhaseOCP, transcription: Any = None,
                 solver: str = "auto", **nlp_options: Any) -> None:
        if not isinstance(solver, str):
            raise UnknownNameError(f"solver: expected a solver name (str), got {solver!r}")
        if isinstance(problem, OCP):
            phases, links, self.multiphase = [problem], [], False
        elif isinstance(problem, MultiPhaseOCP):
            phases, links, self.multiphase = problem.phases, problem.links, True
        else:
            raise InvalidInputError(f"problem: expected an ocp.OCP or MultiPhaseOCP, got "
                                    f"{type(problem).__name__}")
        if isinstance(transcription, (list, tuple)):
            if len(transcription) != len(phases):
                raise DimensionError(f"transcription: expected {len(phases)} (one per phase), "
                                     f"got {len(transcription)}")
            trs = [make_transcription(t, ph.model) for t, ph in zip(transcription, phases)]
        else:
            # one copy per phase: a transcription may resolve options from its phase
            trs = [copy.copy(make_transcription(transcription, ph.model)) for ph in phases]
        for ph in phases:
            _check_boundary_values(ph)
        self.problem = problem
        self.transcriptions: list[Transcription] = trs
        self.blocks: list[PhaseBlock] = []
        for i, (ph, tr) in enumerate(zip(phases, trs)):
            carry_t0 = i > 0 and links[i - 1].continuous_time and any(
                p.free_time is not None for p in phases[:i])
            if i > 0 and links[i - 1].continuous_time and not carry_t0:
                prev = phases[i - 1]          # its t0 is already chained
                ph.t0 = prev.t0 + prev.T_value
            self.blocks.append(tr.build(ph, carry_t0=carry_t0, prefix=f"ph{i}_"))
        self._assemble(links)
        if solver in ("fatrop",) and any(getattr(t, "integrator", "") == "cvodes" for t in trs):
            raise InvalidInputError("solver 'fatrop' needs an SX-expandable transcription; "
                                    "MultipleShooting(integrator='cvodes') works with 'ipopt'")
        auto = solver == "auto"
        if auto:
            from ocp.fddp import choose_solver
            solver = choose_solver(problem, trs[0], self.multiphase, nlp_options)
        self.solver_name = solver
        stages = self.blocks[0].stage_terms if len(self.blocks) == 1 else None

        def nlp_solver(name: str, options: Mapping[str, Any] = nlp_options) -> NLPSolver:
            return NLPSolver(self._nlp, name, lbg=self.lbg, ubg=self.ubg,
                             name=f"ocp_{getattr(problem, 'name', 'ocp')}", stages=stages,
                             **options)
        self.nlp: NLPSolver | RiccatiSQP | FDDPSolver | AutoSolver
        if solver == "riccati-sqp":
            self.nlp = _riccati_sqp(self, nlp_options)
        elif solver == "fddp":
            from ocp.fddp import FDDP_ONLY, AutoSolver, FDDPSolver
            fddp = FDDPSolver(self, **nlp_options)
            ipopt_options = {k: v for k, v in nlp_options.items() if k not in FDDP_ONLY}
            self.nlp = AutoSolver(fddp, lambda: nlp_solver("ipopt", ipopt_options)) \
                if auto else fddp
        else:
            self.nlp = nlp_solver(solver)
        self.last: NLPResult | None = None
        self._prechecked: set[tuple[Any, ...]] = set()

    # ------------------------------------------------------------------ assembly
    def _assemble(self, links: list[Link]) -> None:
        w_parts: list[ca.MX] = []
        g_parts: list[ca.MX] = []
        lbg: list[np.ndarray] = []
        ubg: list[np.ndarray] = []
        lbw: list[np.ndarray] = []
        ubw: list[np.ndarray] = []
        self._w_slices: list[slice] = []
        self._link_slices: list[slice] = []
        cost: Any = 0
        off = 0
        for i, b in enumerate(self.blocks):
            w_parts += [b.w_int, b.w_last]
            n = b.n_w
            self._w_slices.append(slice(off, off + n))
            off += n
            lbw.append(b.lbw)
            ubw.append(b.ubw)
            g_parts += [b.g_first, b.g_mid]
            lbg += [b.lbg_first, b.lbg_mid]
            ubg += [b.ubg_first, b.ubg_mid]
            cost = cost + b.cost
            if i + 1 < len(self.blocks):
                nb = self.blocks[i + 1]
                vlink = ca.MX.sym(f"link{i}", nb.ns)
                w_parts.append(vlink)
                self._link_slices.append(slice(off, off + nb.ns))
                off += nb.ns
                lbw.append(nb.s_lb)
                ubw.append(nb.s_ub)
                # gap of the link stage first, then the last stage's own constraints
                g_parts.append(nb.s_first() - vlink)
                lbg.append(np.zeros(nb.ns))
                ubg.append(np.zeros(nb.ns))
                g_parts.append(b.g_last)
                lbg.append(b.lbg_last)
                ubg.append(b.ubg_last)
                lk = links[i]
                x_next = vlink[:nb.ocp.nx] * ca.DM(nb.ocp.x_scale)
                xf = b.x_last()
                if lk.event is None:
                    ev = x_next - xf
                    elb = np.zeros(b.ocp.nx)
                    eub = np.zeros(b.ocp.nx)
                else:
                    ev = ca.vec(lk.event(xf, x_next))
                    ne = int(ev.numel())
                    elb = np.broadcast_to(np.asarray(lk.lb, dtype=float), (ne,)).copy()
                    eub = np.broadcast_to(np.asarray(lk.ub, dtype=float), (ne,)).copy()
                g_parts.append(ev)
                lbg.append(elb)
                ubg.append(eub)
                if "t0" in nb.carry:
                    g_parts.append(vlink[nb.carry["t0"]] - (b.t_start() + b.duration()))
                    lbg.append(np.zeros(1))
                    ubg.append(np.zeros(1))
            else:
                g_parts.append(b.g_last)
                lbg.append(b.lbg_last)
                ubg.append(b.ubg_last)
        P = ca.vertcat(*[b.P for b in self.blocks])
        self._nlp = {"x": ca.vertcat(*w_parts), "f": cost, "g": ca.vertcat(*g_parts), "p": P}
        self.lbg = np.concatenate(lbg)
        self.ubg = np.concatenate(ubg)
        self.lbw = np.concatenate(lbw)
        self.ubw = np.concatenate(ubw)
        self.n_w = off

    def _w0(self, guess: Any = None) -> np.ndarray:
        parts = []
        trajs = self._per_phase(guess)
        for i, b in enumerate(self.blocks):
            tr = b.transcription
            g = trajs[i]
            if g is None:
                parts.append(b.w0)
            else:
                T = float(g.t[-1] - g.t[0]) if b.ocp.free_time is not None else None
                parts.append(tr.guess(b, T=T, p=getattr(g, "p", None), traj=g))
            if i + 1 < len(self.blocks):
                nb = self.blocks[i + 1]
                nxt = nb.w0 if trajs[i + 1] is None else None
                if nxt is None:
                    nxt = nb.transcription.guess(nb, traj=trajs[i + 1])
                parts.append(nxt[:nb.ns])
        return np.concatenate(parts)

    def _per_phase(self, guess: Any) -> list[Any]:
        n = len(self.blocks)
        if guess is None:
            return [None] * n
        if isinstance(guess, MultiPhaseSolution):
            trajs = list(guess.phases)
        elif isinstance(guess, (list, tuple)):
            if len(guess) != n:
                raise DimensionError(f"guess: expected {n} trajectories, got {len(guess)}")
            trajs = list(guess)
        elif n != 1:
            raise InvalidInputError("guess: a multi-phase problem needs one Trajectory per phase")
        else:
            trajs = [guess]
        for b, g in zip(self.blocks, trajs):
            _check_guess(g, b.ocp)
        return trajs

    # ------------------------------------------------------------------ parameters
    def parameter_vector(self, params: Mapping[str, Any] | None = None,
                         p: Any = None) -> np.ndarray:
        """The NLP parameter vector: fixed model parameters ``p`` (np,) and problem parameters
        ``params`` ({name: value}; for multi-phase, names may be prefixed ``"i:name"``)."""
        parts = []
        if params is not None and not isinstance(params, Mapping):
            raise InvalidInputError(f"params: expected a mapping {{name: value}} or None, got "
                                    f"{type(params).__name__}")
        params = dict(params or {})
        for i, b in enumerate(self.blocks):
            ocp = b.ocp
            mine = {}
            for key in list(params):
                if key.startswith(f"{i}:"):
                    mine[key.split(":", 1)[1]] = params.pop(key)
                elif key in ocp.params:
                    mine[key] = params[key]
            pv = float_array(ocp.p_value if p is None else p, "p",
                             f"{ocp.n_p} model parameters").reshape(-1)
            if pv.shape != (ocp.n_p,):
                raise DimensionError(f"p: expected {ocp.n_p} model parameters, got {pv.shape}")
            parts += [pv, ocp.param_values(mine)]
        for key in params:
            if not any(key in b.ocp.params for b in self.blocks):
                raise UnknownNameError(f"params: unknown {key!r}")
        return np.concatenate(parts)

    # ------------------------------------------------------------------ solving
    def solve(self, *, guess: Any = None, params: Mapping[str, Any] | None = None,
              p: Any = None, warm_start: bool = False, best_iterate: bool = False,
              check: bool = True, validate: bool | Mapping[str, Any] = True) -> Any:
        """Solve; returns a ``Trajectory`` (a ``MultiPhaseSolution`` for several phases).

        Args:
            guess: a ``Trajectory`` (one per phase for multi-phase) to start from; default:
                the OCP's guess.
            params: values of problem parameters by name (``OCP.parameter``).
            p: values of the fixed model parameters (default: the OCP's).
            warm_start: start from the previous solution (primal and dual).
            best_iterate: on failure return the last iterate marked ``converged=False``
                instead of raising ``SolverError``.
            check: test bounds and the initial point for NaN before solving.
            validate: validate the result (``traj.validation``, ``traj.ok``); a mapping
                passes options to ``ocp.validate.validate`` (``rtol``, ``bound_tol``, ...);
                False skips it (``traj.ok`` is then False: nothing was checked).
        """
        res, P = self.solve_nlp(guess=guess, params=params, p=p, warm_start=warm_start,
                                best_iterate=best_iterate, check=check)
        out = self.decode(res, P)
        if validate is False:
            return out
        return attach_validation(out, {} if validate is True else validate)

    def solve_nlp(self, *, guess: Any = None, params: Mapping[str, Any] | None = None,
                  p: Any = None, warm_start: bool = False, best_iterate: bool = False,
                  check: bool = True) -> tuple[NLPResult, np.ndarray]:
        """Like ``solve`` without building the trajectory: (``NLPResult``, NLP parameters)."""
        for name, value in (("warm_start", warm_start), ("best_iterate", best_iterate),
                            ("check", check)):
            boolean(value, name)
        P = self.parameter_vector(params, p)
        if check:
            self._precheck(guess, params, p)
        lam_x = lam_g = None
        if warm_start and self.last is not None and guess is None:
            w0 = self.last.x
            lam_x, lam_g = self.last.lam_x, self.last.lam_g
        else:
            w0 = self._w0(guess)
        try:
            res = self.nlp.solve(w0, lbx=self.lbw, ubx=self.ubw, p=P, lam_x0=lam_x,
                                 lam_g0=lam_g, best_iterate=best_iterate, check=check)
        except InfeasibleError:
            raise
        except SolverError as exc:
            if self.nlp.solver != "fatrop":
                raise
            raise self._fatrop_failure(exc, w0, P) from exc
        self.last = res
        return res, P

    def _fatrop_failure(self, exc: SolverError, w0: np.ndarray, P: np.ndarray) -> SolverError:
        """FATROP reports a plain status code: IPOPT, from the same start, tells an infeasible
        problem (its restoration phase fails: ``InfeasibleError``) from a local failure."""
        status = getattr(exc, "status", "")
        try:
            check = NLPSolver(self._nlp, "ipopt", lbg=self.lbg, ubg=self.ubg,
                              name="ocp_feasibility_check", max_iter=500, jit=False)
            res = check.solve(w0, lbx=self.lbw, ubx=self.ubw, p=P, best_iterate=True)
        except SolverError:
            return exc
        if "Infeasible" in res.status:
            return InfeasibleError(
                f"fatrop did not converge (status {status}): the problem is infeasible from "
                f"this start (IPOPT's restoration phase, run as a check, ends at {res.status})",
                status="infeasible", stats=getattr(exc, "stats", None),
                hint="check the boundary values against the bounds and the reachable set, or "
                     "loosen constraints")
        verdict = ("IPOPT solves it from the same start: a local FATROP failure, use "
                   "solver='ipopt'" if res.success else
                   f"IPOPT, run as a check, also fails ({res.status}) but finds no infeasibility:"
                   " a local failure, not infeasibility")
        return SolverError(f"fatrop did not converge (status {status}): {verdict}",
                           status=str(status), stats=getattr(exc, "stats", None),
                           hint="give a better initial guess or use solver='ipopt'")

    def _precheck(self, guess: Any, params: Mapping[str, Any] | None, p: Any) -> None:
        """NaN / Inf in bounds, parameters, guess or the functions at the guess, named.

        From the OCP's own guess (``guess=None``) the check depends on the parameter values
        only: it runs once per distinct (params, p) and is remembered (it evaluates the
        dynamics, path constraints and cost at every node: 0.3-1 ms per solve on the small
        problems, as much as IPOPT's own time on some)."""
        key = _values_key(params, p) if guess is None else None
        if key is not None and key in self._prechecked:
            return
        trajs = self._per_phase(guess)
        for i, b in enumerate(self.blocks):
            mine = {k: v for k, v in (params or {}).items() if k in b.ocp.params}
            mine.update({k.split(":", 1)[1]: v for k, v in (params or {}).items()
                         if k.startswith(f"{i}:")})
            precheck(b.ocp, guess=trajs[i], p=p, params=mine,
                     phase=f"phase {i}: " if self.multiphase else "")
        if key is not None:
            if len(self._prechecked) >= 64:
                self._prechecked.clear()
            self._prechecked.add(key)

    def indices(self, phase: int = 0) -> dict[str, np.ndarray]:
        """Where the node states and controls of ``phase`` sit in the NLP vector.

        Returns ``{"x": (N+1, nx), "u": (N, nu) or (N+1, nu), "x_scale": (nx,),
        "u_scale": (nu,)}``: physical x_k = w[x[k]] * x_scale. For collocated controls "u"
        points at the control of the first collocation point of each interval.
        """
        phase = integer(phase, "phase", 0)
        if phase >= len(self.blocks):
            raise InvalidInputError(f"phase: expected 0 to {len(self.blocks) - 1}, got {phase}")
        b = self.blocks[phase]
        ocp, N, ns, nv = b.ocp, b.ocp.N, b.ns, b.nv
        start = self._w_slices[phase].start
        base = start + (ns + nv) * np.arange(N + 1)
        xi = base[:, None] + np.arange(ocp.nx)[None, :]
        if b.transcription.control_on_nodes:
            ui = base[:, None] + ocp.nx + np.arange(ocp.nu)[None, :]
        else:
            ui = base[:N, None] + ns + np.arange(ocp.nu)[None, :]
        return {"x": xi, "u": ui, "x_scale": ocp.x_scale.copy(), "u_scale": ocp.u_scale.copy()}

    def decode(self, res: NLPResult, P: np.ndarray) -> Any:
        """The trajectory (or multi-phase solution) of an NLP result."""
        stats = {"solver": getattr(self.nlp, "last_solver", self.solver_name),
                 "status": res.status, "success": res.success,
                 "iterations": res.iterations, "solve_time": res.solve_time,
                 "raw": res.stats}
        trajs = []
        poff = 0
        for b, sl in zip(self.blocks, self._w_slices):
            npb = int(b.P.numel())
            Pb = P[poff:poff + npb]
            poff += npb
            cost_b = float(res.f) if len(self.blocks) == 1 else float(
                ca.Function("c", [b.w_int, b.w_last, b.P], [b.cost])(
                    res.x[sl][:b.w_int.numel()], res.x[sl][b.w_int.numel():], Pb))
            trajs.append(b.transcription.decode(b, res.x[sl], Pb, cost=cost_b, stats=stats,
                                                converged=res.converged))
        if not self.multiphase:
            return trajs[0]
        return MultiPhaseSolution(tuple(trajs), float(res.f), stats, res.converged)


def attach_validation(solution: Any, options: Mapping[str, Any]) -> Any:
    """``solution`` (a ``Trajectory`` or ``MultiPhaseSolution``) with the validation report of
    each trajectory attached (``traj.validation``)."""
    if isinstance(solution, MultiPhaseSolution):
        phases = tuple(attach_validation(ph, options) for ph in solution.phases)
        return dataclasses.replace(solution, phases=phases)
    if not isinstance(options, Mapping):
        raise InvalidInputError(f"validate: expected True, False or a mapping of options, got "
                                f"{type(options).__name__}")
    return solution.with_reports(validation=validate_trajectory(solution, **options))


def _values_key(params: Mapping[str, Any] | None, p: Any) -> tuple[Any, ...] | None:
    """A hashable key of the parameter values of a solve (None when a value is not numeric:
    then nothing is remembered)."""
    try:
        items = tuple((str(k), np.asarray(v, dtype=float).tobytes())
                      for k, v in sorted((params or {}).items()))
        return items, None if p is None else np.asarray(p, dtype=float).tobytes()
    except (TypeError, ValueError):
        return None


def _check_guess(guess: Any, ocp: OCP) -> None:
    """A guess ``Trajectory`` of the phase's sizes: (K, nx) states and (K-1, nu) controls."""
    if not hasattr(guess, "x_at") or not hasattr(guess, "u_at"):
        raise InvalidInputError(f"guess: expected a Trajectory, got {type(guess).__name__}")
    nx, nu = np.shape(guess.x)[-1], np.shape(guess.u)[-1]
    if (nx, nu) != (ocp.nx, ocp.nu):
        raise DimensionError(f"guess: expected a Trajectory of {ocp.nx} states and {ocp.nu} "
                             f"controls, got {nx} states and {nu} controls")


def _check_boundary_values(ocp: OCP) -> None:
    """Initial / final state values outside the state bounds make the NLP infeasible."""
    for which, vals in (("initial", ocp.x_initial), ("final", ocp.x_final)):
        bad = np.flatnonzero(~np.isnan(vals) & ((vals < ocp.x_lb) | (vals > ocp.x_ub)))
        if bad.size:
            i = int(bad[0])
            name = ocp.model.state_names[i]
            raise ConflictingBoundsError(
                f"{ocp.name}: {which} state {name} = {vals[i]} is outside its bounds "
                f"[{ocp.x_lb[i]}, {ocp.x_ub[i]}]", status="conflicting_bounds",
                hint=f"conflicting bounds: widen the bounds of {name} or change the {which} "
                     "state")


def solve(problem: OCP | MultiPhaseOCP, transcription: Any = None, solver: str = "auto", *,
          guess: Any = None, params: Mapping[str, Any] | None = None,
          best_iterate: bool = False, validate: bool | Mapping[str, Any] = True,
          refine: bool | Mapping[str, Any] = True, **nlp_options: Any) -> Any:
    """Transcribe, build and solve once; returns a ``Trajectory`` (or ``MultiPhaseSolution``),
    validated unless ``validate=False`` (``traj.validation``, ``traj.ok``).

    ``refine`` (on by default; single-phase problems with validation on): when the solution
    converged but does not validate, re-solve with N doubled, warm-started from it, until it
    validates or the budget is spent (``ocp.refine``: 3 rounds, N <= max(320, 8 N)). Once it
    validates,
    one solve on the grid twice as fine measures how much the cost still changes (cost_rtol
    1e-3): the validated trajectory on the grid asked for is returned with that measurement
    (``traj.refinement.cost_resolved``, advice when not), so a problem stated on its grid keeps
    its discrete optimum. ``refine={"cost_rtol": 1e-3}`` (any mapping with ``cost_rtol``)
    refines until the cost is resolved (the continuous optimum; the returned N may grow); a
    mapping also sets ``max_rounds``, ``max_N``, ``factor``; ``cost_rtol=None`` skips the
    check (no extra solve). Problems with ``stage_cost`` or ``rate_cost`` terms or soft path
    constraints are never refined nor checked (a sum over the nodes changes meaning with N);
    their report says so.
    ``traj.refinement`` lists the rounds and says what a failing result needs.
    See ``OCPSolver`` for the other arguments; build an ``OCPSolver`` to solve repeatedly
    (``OCPSolver.solve`` validates but never changes N).
    """
    traj = OCPSolver(problem, transcription, solver, **nlp_options).solve(
        guess=guess, params=params, best_iterate=best_iterate, validate=validate)
    if refine is False or validate is False or not isinstance(problem, OCP):
        return traj
    if refine is True:
        budget: dict[str, Any] = {}
    elif isinstance(refine, Mapping):
        unknown = set(refine) - {"max_rounds", "max_N", "factor", "cost_rtol"}
        if unknown:
            raise UnknownNameError(f"refine: unknown option(s) {sorted(unknown)}; expected "
                                   "max_rounds, max_N, factor, cost_rtol")
        budget = {**refine, "refine_for_cost": refine.get("cost_rtol") is not None}
    else:
        raise InvalidInputError(f"refine: expected True, False or a mapping, got {refine!r}")

    # refinement rounds run in CasADi's VM unless jit= was given: each new N would be a new
    # compiled library (minutes of gcc for long horizons), paid for one solve only
    round_options = {"jit": False, **nlp_options}

    def solve_once(refined: OCP, previous: Any) -> Any:
        return OCPSolver(refined, transcription, solver, **round_options).solve(
            guess=previous, params=params, best_iterate=best_iterate, validate=validate)

    if getattr(problem.model, "is_discrete", False):
        return attach_unrefined(traj, "not refined: a discrete model fixes the grid (T = N dt)")
    if node_sums(problem):
        return attach_unrefined(traj, f"not refined: {node_sums(problem)} are sums over the "
                                      "grid nodes, whose meaning changes with N")
    return refine_solution(problem, solve_once, traj, **budget)


def _riccati_sqp(solver: OCPSolver, options: Mapping[str, Any]) -> RiccatiSQP:
    """``ocp.sqp_riccati.RiccatiSQP`` (its ``RICCATI_SQP``), imported on use: it loads the
    MPC's QP engines and ``solvers.qp`` (scipy.sparse), which ``import ocp`` need not."""
    from ocp.sqp_riccati import RiccatiSQP
    return RiccatiSQP(solver, **options)
