"""The base of the transcriptions: plug-in objects that turn an ``OCP`` into a stage-ordered NLP.

Every transcription lays the NLP out in stages, k = 0..N, which is what FATROP needs:

    variables    s_0, v_0, s_1, v_1, ..., s_N            (s_k: stage state, v_k: stage controls)
    constraints  [s_{k+1} - F_k(s_k, v_k); e_k(s_k, v_k); h_k(s_k, v_k)] for k = 0..N-1,
                 then h_N(s_N)

``s_k = [x_k; (u_k when the control is continuous); c]`` where ``c`` carries the free final
time, the free parameters and (when a boundary term needs it) a copy of x_0 from stage to stage
(c_{k+1} = c_k keeps the problem stage-wise, where one global variable would couple all
stages). ``v_k`` holds the control of the interval and the transcription's helper states
(collocation states); ``e_k`` are the collocation equations, ``h_k`` the path constraints and
the boundary constraints of the first and last stage. The interval is built once as a CasADi
Function and mapped over the N intervals, which keeps expansion and JIT compilation small.

    MultipleShooting(integrator="rk4", substeps=1)   u piecewise constant, x by RK (or "cvodes")
    Trapezoidal()                                     u piecewise linear, x piecewise quadratic
    HermiteSimpson()                                  u piecewise linear (default), x cubic Hermite
    Collocation(degree=3, scheme="legendre"|"radau")  u piecewise linear (default), x Lagrange
"""


from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

import ocp.transcription.soft_rate as soft_rate
from ocp.errors import InvalidInputError, UnknownNameError
from ocp.polynomial import PiecewisePolynomial
from ocp.problem import OCP
from ocp.trajectory import PathConstraint, Trajectory
from ocp.transcription.stage_terms import phase_terms
from ocp.transcription.stages import ProblemFunctions, interval, problem_functions, terminal_cost
from solvers.buffers import BatchFunction


# ====================================================================== phase data
@dataclass
class PhaseBlock:
    """The NLP pieces of one phase (one OCP) in stage order. Built by ``Transcription.build``.

    Symbolic: ``w_int`` (interval variables, (ns+nv)*N), ``w_last`` (s_N), ``g_first``,
    ``g_mid``, ``g_last`` (constraints of stage 0, of stages 1..N-1, of stage N), ``cost``;
    numeric: bounds and guesses of the same layout.
    """

    ocp: OCP
    transcription: Transcription
    ns: int
    nv: int
    nc: int
    w_int: ca.MX
    w_last: ca.MX
    P: ca.MX
    P_value: np.ndarray
    cost: ca.MX
    g_first: ca.MX
    g_mid: ca.MX
    g_last: ca.MX
    lbg_first: np.ndarray
    ubg_first: np.ndarray
    lbg_mid: np.ndarray
    ubg_mid: np.ndarray
    lbg_last: np.ndarray
    ubg_last: np.ndarray
    lbw: np.ndarray
    ubw: np.ndarray
    w0: np.ndarray
    w_scale: np.ndarray
    carry: dict[str, slice] = field(default_factory=dict)
    s_lb: Any = None
    s_ub: Any = None
    v_sc: Any = None
    c_guess: Any = None
    c_scale: Any = None
    constraint_cache: dict[Any, Any] = field(default_factory=dict)
    n_eq: int = 0      # equations per interval: stage rows are [gap (ns); eqs; path rows]
    extras: Any = None  # the rate and soft terms (``soft_rate.Extras``)
    pieces: Any = None  # (stage, first, last, P_stage): what ``stage_terms`` describes

    def stage_terms(self) -> list[Any] | None:
        """The phase as ``solvers.nlp_stages.StageTerm``s in its own layout (variables
        [w_int; w_last], constraints [g_first; g_mid; g_last]; ``stage_terms.phase_terms``),
        None when a stage cannot be expanded to SX."""
        stage, first, last, P_stage = self.pieces
        return phase_terms(stage, first, last, self.ns, self.nv, self.ocp.N, P_stage)

    @property
    def n_w(self) -> int:
        """Number of variables of the phase."""
        return int(self.w_int.numel() + self.w_last.numel())

    def x_first(self) -> ca.MX:
        """x(t0) of the phase, physical units."""
        return self._state(self.w_int[:self.ns] if self.ocp.N else self.w_last)

    def x_last(self) -> ca.MX:
        """x(t0 + T) of the phase, physical units."""
        return self._state(self.w_last)

    def s_first(self) -> ca.MX:
        """The scaled stage state s_0 (a slice of the variables)."""
        return self.w_int[:self.ns]

    def _state(self, s: ca.MX) -> ca.MX:
        return s[:self.ocp.nx] * ca.DM(self.ocp.x_scale)

    def duration(self) -> ca.MX:
        """T of the phase (symbolic if free)."""
        if "T" in self.carry:
            return self.w_last[self.carry["T"]] * self.ocp.T_scale
        return ca.MX(self.ocp.T_value)

    def t_start(self) -> ca.MX:
        """Start time of the phase (symbolic when carried)."""
        if "t0" in self.carry:
            return self.w_last[self.carry["t0"]]
        return ca.MX(self.ocp.t0)


# ====================================================================== base class
class Transcription:
    """Base of the transcriptions. Subclasses define one interval in physical units."""

    name = "transcription"
    control_on_nodes = False  # u_k defined at the N+1 nodes (continuous u) or per interval
    symbolic: Any = ca.SX
    _N = 0                    # intervals of the problem being built (set by stages.interval)

    # -- to be defined by subclasses --------------------------------------------------------
    def n_helpers(self, nx: int, nu: int) -> int:
        """Size of v_k (the interval's control and helper states)."""
        raise NotImplementedError

    def interval(self, f: Any, L: Any, x: Any, uc: Any, v: Any, t: Any, h: Any, p: Any,
                 P: Any, nx: int, nu: int) -> tuple[Any, Any, Any, Any, Any, list[Any]]:
        """One interval: returns (x_next, uc_next or None, collocation equations, running cost
        over the interval, control at the start node, interior points (x, u, t) where the
        path constraints are also imposed), all in physical units.

        ``f(x, u, p)`` is the model, ``L(x, u, p, t, P)`` the running cost (P: problem
        parameters and T), ``uc`` the node control (continuous-u schemes), ``v`` the helpers.
        """
        raise NotImplementedError

    def helper_bounds(self, ocp: OCP) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Bounds and scale of v (physical)."""
        raise NotImplementedError

    def helper_guess(self, fx: Any, fu: Any, t: float, h: float) -> np.ndarray:
        """Guess of v_k for the interval starting at t with length h."""
        raise NotImplementedError

    def interpolants(self, ocp: OCP, t: np.ndarray, x: np.ndarray, uc: np.ndarray | None,
                     v: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, PiecewisePolynomial,
                                                            PiecewisePolynomial]:
        """(u array, x_interp, u_interp) of a solution, from nodes and helpers."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"

    def check_model(self, model: Any) -> None:
        """Refuse a model this transcription cannot represent: here discrete models and DAEs
        (multiple shooting takes both, orthogonal collocation DAEs)."""
        if getattr(model, "is_discrete", False):
            raise InvalidInputError(
                f"{model.name}: a discrete model (dt = {model.dt} s) has no ẋ to collocate; "
                f"use MultipleShooting() (x_(k+1) = F(x_k, u_k)), got {self!r}")
        if getattr(model, "nz", 0):
            raise InvalidInputError(
                f"{model.name}: a DAE model (nz = {model.nz}) needs Collocation(degree, "
                f"scheme) or MultipleShooting(integrator='radau3'); got {self!r}")

    # -- building ---------------------------------------------------------------------------
    def build(self, ocp: OCP, *, carry_t0: bool = False, prefix: str = "",
              stage_parameters: Sequence[str] = ()) -> PhaseBlock:
        """Transcribe ``ocp`` into a ``PhaseBlock`` (stage-ordered MX pieces).

        ``stage_parameters``: names of problem parameters that take one value per node
        (k = 0..N) instead of one for the horizon (an MPC reference): the block's parameter
        vector P is then [p; problem parameters; vec(R)] with R (n_r, N+1) column-major,
        and stage k (and its interval) reads R[:, k] in place of those parameters.
        """
        if not isinstance(ocp, OCP):
            raise InvalidInputError(f"expected an ocp.OCP, got {type(ocp).__name__}")
        lay = _layout(self, ocp, carry_t0)
        fns = problem_functions(ocp, self.control_on_nodes)
        P, P_value, P_stage = _stage_parameter_matrix(ocp, prefix, stage_parameters)
        stage, n_eq, path_lb, path_ub = self._stage_function(ocp, lay, fns, prefix)
        N, ns, nv = ocp.N, lay.ns, lay.nv
        w_int = ca.MX.sym(f"{prefix}w", (ns + nv) * N)
        w_last = ca.MX.sym(f"{prefix}wN", ns)
        Wm = ca.reshape(w_int, ns + nv, N)
        Sm = Wm[:ns, :]
        Snext_var = ca.horzcat(Sm[:, 1:], w_last) if N > 1 else w_last
        K = ca.DM(np.arange(N, dtype=float)).T
        varying = P_stage.size2() > 1
        out = stage.map(N)(Sm, Wm[ns:, :], K, P_stage[:, :N] if varying else P_stage)
        G = ca.vertcat(Snext_var - out[0], out[1], out[2])
        lastF, lbg_last, ubg_last = _last_stage(ocp, lay, fns, prefix)
        g_last, m_last = lastF(w_last, P_stage[:, N] if varying else P_stage)
        firstFn, lbg_first0, ubg_first0 = _first_stage(ocp, lay, fns, prefix)
        g0x = firstFn(w_int[:ns], P_stage[:, 0] if varying else P_stage)
        lb_k = np.concatenate([np.zeros(ns + n_eq), path_lb])
        ub_k = np.concatenate([np.zeros(ns + n_eq), path_ub])
        lb_k0 = np.concatenate([np.zeros(ns + n_eq), lay.first_bounds[0]])
        ub_k0 = np.concatenate([np.zeros(ns + n_eq), lay.first_bounds[1]])
        lbwv, ubwv, wsc = _variable_bounds(lay, N)
        block = PhaseBlock(
            ocp=ocp, transcription=self, ns=ns, nv=nv, nc=lay.nc, w_int=w_int, w_last=w_last,
            P=P, P_value=P_value, cost=ca.sum2(out[3]) + m_last,
            g_first=ca.vertcat(G[:, 0], g0x), g_mid=ca.vec(G[:, 1:]) if N > 1 else ca.MX(0, 1),
            g_last=g_last, lbg_first=np.concatenate([lb_k0, lbg_first0]),
            ubg_first=np.concatenate([ub_k0, ubg_first0]),
            lbg_mid=np.tile(lb_k, N - 1), ubg_mid=np.tile(ub_k, N - 1),
            lbg_last=lbg_last, ubg_last=ubg_last, lbw=lbwv, ubw=ubwv, w0=np.zeros(lbwv.size),
            w_scale=wsc, carry=lay.carry, n_eq=n_eq, extras=lay.extras,
            pieces=(stage, firstFn, lastF, P_stage))
        block.s_lb, block.s_ub, block.v_sc = lay.s_lb, lay.s_ub, lay.v_sc
        block.c_guess = np.array(lay.c_guess, dtype=float)
        block.c_scale = np.array(lay.c_scale, dtype=float)
        block.w0 = self.guess(block)
        return block

    def _stage_function(self, ocp: OCP, lay: _Layout, fns: ProblemFunctions,
                        prefix: str) -> tuple[ca.Function, int, np.ndarray, np.ndarray]:
        """stage(s, v, k, P) -> (s_next, eqs, path rows, cost) of one interval (scaled s, v),
        with the number of equations and the bounds of the path rows."""
        nx, n_p, N = ocp.nx, ocp.n_p, ocp.N
        S = self.symbolic
        n_user = int(ocp.param_symbols().numel())
        s, v, k = S.sym("s", lay.ns), S.sym("v", lay.nv), S.sym("k")
        Ps = S.sym("P", n_p + n_user)
        carry, nuc = lay.carry, lay.nuc
        Tsym = s[carry["T"]][0] * ocp.T_scale if "T" in carry else S(ocp.T_value)
        pfull = _free_parameters(ocp, s, carry, _take(Ps, 0, n_p))
        tstart = s[carry["t0"]][0] if "t0" in carry else S(ocp.t0)
        Puser = _take(Ps, n_p, n_p + n_user)
        xs = s[:nx] * ca.DM(ocp.x_scale)
        ucs = _take(s, nx, nx + nuc) * ca.DM(ocp.u_scale) if self.control_on_nodes else None
        h = Tsym / N
        tk = tstart + k * h
        n_own = lay.nv - lay.extras.n_helper      # the transcription's own helpers
        x_next, uc_next, eqs, cost_k, u_node, points = interval(
            self, ocp, fns, xs, ucs, (v * ca.DM(lay.v_sc))[:n_own], tk, h, pfull, Puser, Tsym)
        parts = [x_next / ca.DM(ocp.x_scale)]
        if self.control_on_nodes:
            parts.append(uc_next / ca.DM(ocp.u_scale))
        parts.append(soft_rate.next_carried(lay.extras, s, v, u_node, carry, nx + nuc, lay.ns))
        n_pts = 1 + len(points) if ocp.path else 1
        path_k = ca.vertcat(fns.path(xs, u_node, pfull, tk, Tsym, Puser),
                            *[fns.path(xp, up, pfull, tp, Tsym, Puser) for xp, up, tp in points
                              if ocp.path])
        extra = soft_rate.stage(lay.extras, s, carry, k, h, xs, u_node, uc_next, points, pfull,
                                tk, Tsym, Puser)
        stage = ca.Function(f"{prefix}stage", [s, v, k, Ps],
                            [ca.vertcat(*parts), eqs, ca.vertcat(path_k, extra.rows),
                             cost_k + extra.cost])
        lb_hard, ub_hard = np.tile(fns.path_lb, n_pts), np.tile(fns.path_ub, n_pts)
        lay.first_bounds = (np.concatenate([lb_hard, extra.lb_first]),
                            np.concatenate([ub_hard, extra.ub_first]))
        return (stage, int(eqs.numel()), np.concatenate([lb_hard, extra.lb_mid]),
                np.concatenate([ub_hard, extra.ub_mid]))

    def guess(self, block: PhaseBlock, T: float | None = None, p: Any = None,
              traj: Any = None) -> np.ndarray:
        """The scaled initial guess of a phase's variables, from the OCP's guess (or from the
        Trajectory ``traj``), with duration ``T`` and free parameters ``p`` if given."""
        ocp = block.ocp
        nx, N = ocp.nx, ocp.N
        onn = self.control_on_nodes
        nuc = ocp.nu if onn else 0
        T_g = ocp.T_value if T is None else float(T)
        fx: Callable[[np.ndarray], np.ndarray]
        fu: Callable[[np.ndarray], np.ndarray]
        if traj is not None:
            t_old = np.asarray(traj.t)
            span = t_old[-1] - t_old[0]

            def fx_t(tt: np.ndarray) -> np.ndarray:
                s_ = np.clip((np.asarray(tt) - ocp.t0) / T_g, 0.0, 1.0) * span + t_old[0]
                return np.asarray(traj.x_at(s_), dtype=float).reshape(s_.size, -1)

            def fu_t(tt: np.ndarray) -> np.ndarray:
                s_ = np.clip((np.asarray(tt) - ocp.t0) / T_g, 0.0, 1.0) * span + t_old[0]
                return np.asarray(traj.u_at(s_), dtype=float).reshape(s_.size, -1)
            fx, fu = fx_t, fu_t
        else:
            fx, fu = ocp.guess_functions()
        t_nodes = ocp.t0 + T_g * np.arange(N + 1) / N
        xg = fx(t_nodes)
        ug = fu(t_nodes)
        cg = block.c_guess.copy()
        off = nx + nuc
        if "T" in block.carry:
            cg[block.carry["T"].start - off] = T_g
        if "p" in block.carry and p is not None:
            sl = block.carry["p"]
            cg[sl.start - off:sl.stop - off] = np.asarray(p, dtype=float)[ocp.p_free]
        if "x0" in block.carry:
            sl = block.carry["x0"]
            cg[sl.start - off:sl.stop - off] = xg[0]
        cg = cg / block.c_scale if block.nc else np.zeros(0)
        w0 = []
        for kk in range(N + 1):
            w0.append(np.concatenate([xg[kk] / ocp.x_scale,
                                      (ug[kk] / ocp.u_scale) if onn else [], cg]))
            if kk < N:
                w0.append(np.concatenate([self.helper_guess(fx, fu, t_nodes[kk], T_g / N),
                                          np.zeros(block.extras.n_helper)]) / block.v_sc)
        return np.clip(np.concatenate(w0), block.lbw, block.ubw)

    # -- decoding ---------------------------------------------------------------------------
    def decode(self, block: PhaseBlock, w: np.ndarray, P_value: np.ndarray, *, cost: float,
               stats: dict[str, Any], converged: bool, label: str = "") -> Trajectory:
        """The ``Trajectory`` of a solution ``w`` (physical values, this phase's slice)."""
        ocp = block.ocp
        nx, nu, N, ns, nv = ocp.nx, ocp.nu, ocp.N, block.ns, block.nv
        onn = self.control_on_nodes
        nuc = nu if onn else 0
        wp = w * block.w_scale
        inner = wp[:(ns + nv) * N].reshape(N, ns + nv)
        last = wp[(ns + nv) * N:]
        S = np.vstack([inner[:, :ns], last[None, :]])
        V = inner[:, ns:]
        x = S[:, :nx]
        uc = S[:, nx:nx + nuc] if onn else None
        c = last[nx + nuc:]
        T = float(c[block.carry["T"].start - nx - nuc]) if "T" in block.carry else ocp.T_value
        t0 = float(c[block.carry["t0"].start - nx - nuc]) if "t0" in block.carry else ocp.t0
        p = np.array(P_value[:ocp.n_p], dtype=float)
        if "p" in block.carry:
            sl = block.carry["p"]
            p[np.flatnonzero(ocp.p_free)] = c[sl.start - nx - nuc:sl.stop - nx - nuc]
        t = t0 + T * np.arange(N + 1) / N
        u, x_interp, u_interp = self.interpolants(ocp, t, x, uc, V[:, :nv - block.extras.n_helper],
                                                  p)
        Pu = P_value[ocp.n_p:]
        key = tuple(np.concatenate([[T], Pu]).tolist())
        cache = block.constraint_cache
        if key not in cache:
            if len(cache) > 16:
                cache.clear()
            constraints = []
            for con in ocp.path:
                e = ca.substitute(con.expr, ca.vertcat(ocp.T, ocp.param_symbols()),
                                  ca.DM(np.concatenate([[T], Pu])))
                fn = ca.Function(con.name, [ocp.t, ocp.x, ocp.u, ocp.p], [e])
                constraints.append(PathConstraint(con.name, fn, con.true_lb, con.true_ub))
            cache[key] = constraints
        constraints = cache[key]
        return soft_rate.annotate(block.extras, Trajectory(
            t, x, u, model=ocp.model, p=p, cost=cost, stats=stats,
            x_interp=x_interp, u_interp=u_interp, constraints=constraints,
            x_lb=ocp.x_lb - ocp.x_margin, x_ub=ocp.x_ub + ocp.x_margin,  # true, margin undone
            u_lb=ocp.u_lb - ocp.u_margin, u_ub=ocp.u_ub + ocp.u_margin, converged=converged,
            label=label or f"{ocp.name} ({self!r})"), S, c, block.carry, nx + nuc, P_value)


@dataclass
class _Layout:
    """The stage state s = [x; u (continuous u); c] of a phase: what ``c`` carries (free T,
    free parameters, t0, a copy of x0), with bounds, scales and guesses."""

    carry: dict[str, slice]
    ns: int
    nc: int
    nv: int
    nuc: int
    s_lb: np.ndarray
    s_ub: np.ndarray
    s_scale: np.ndarray
    v_lb: np.ndarray
    v_ub: np.ndarray
    v_sc: np.ndarray
    c_guess: list[float]
    c_scale: list[float]
    extras: Any = None         # soft_rate.Extras
    first_bounds: Any = None   # (lb, ub) of stage 0's path rows, set with the stage Function


def _layout(tr: Transcription, ocp: OCP, carry_t0: bool) -> _Layout:
    """What the stage state of ``ocp`` carries under the transcription ``tr``."""
    nx, nu = ocp.nx, ocp.nu
    onn = tr.control_on_nodes
    nuc = nu if onn else 0
    need_x0 = any(ca.depends_on(b.expr, ocp.x0) and ca.depends_on(b.expr, ocp.xf)
                  for b in ocp.boundary)
    need_x0 = need_x0 or any(ca.depends_on(m, ocp.x0) for m in ocp.mayer)
    carry: dict[str, slice] = {}
    off = nx + nuc
    c_lb: list[float] = []
    c_ub: list[float] = []
    c_scale: list[float] = []
    c_guess: list[float] = []

    def add(key: str, n: int, lb: Any, ub: Any, scale: Any, guess: Any) -> None:
        nonlocal off
        carry[key] = slice(off, off + n)
        off += n
        c_lb.extend(np.broadcast_to(lb, (n,)).tolist())
        c_ub.extend(np.broadcast_to(ub, (n,)).tolist())
        c_scale.extend(np.broadcast_to(scale, (n,)).tolist())
        c_guess.extend(np.broadcast_to(guess, (n,)).tolist())

    if ocp.free_time is not None:
        add("T", 1, ocp.free_time.lb / ocp.T_scale, ocp.free_time.ub / ocp.T_scale,
            ocp.T_scale, ocp.T_value)
    pf = np.flatnonzero(ocp.p_free)
    if pf.size:
        add("p", pf.size, ocp.p_lb[pf] / ocp.p_scale[pf], ocp.p_ub[pf] / ocp.p_scale[pf],
            ocp.p_scale[pf], ocp.p_value[pf])
    if carry_t0:
        add("t0", 1, -np.inf, np.inf, 1.0, ocp.t0)
    if need_x0:
        add("x0", nx, -np.inf, np.inf, ocp.x_scale, 0.0)   # guess filled by ``guess``
    ext = soft_rate.extras(tr, ocp)
    for entry in soft_rate.carries(ext):    # u_{k-1}, path and boundary slacks
        add(*entry)
    v_lb, v_ub, v_sc = soft_rate.helpers(ext, *tr.helper_bounds(ocp))
    s_scale = np.concatenate([ocp.x_scale, ocp.u_scale if onn else [], c_scale])
    s_lb = np.concatenate([ocp.x_lb, ocp.u_lb if onn else [], np.array(c_lb) * 1.0])
    s_ub = np.concatenate([ocp.x_ub, ocp.u_ub if onn else [], np.array(c_ub) * 1.0])
    s_lb[:nx + nuc] = s_lb[:nx + nuc] / s_scale[:nx + nuc]
    s_ub[:nx + nuc] = s_ub[:nx + nuc] / s_scale[:nx + nuc]
    return _Layout(carry, off, off - nx - nuc, tr.n_helpers(nx, nu) + ext.n_helper, nuc, s_lb,
                   s_ub, s_scale, v_lb, v_ub, v_sc, c_guess, c_scale, ext)


def _free_parameters(ocp: OCP, s: Any, carry: dict[str, slice], p: Any) -> Any:
    """The model parameters: the fixed ones from ``p``, the free ones from the stage state."""
    pf = np.flatnonzero(ocp.p_free)
    if not pf.size:
        return p
    sel = np.zeros((ocp.n_p, pf.size))
    sel[pf, np.arange(pf.size)] = 1.0
    keep = np.diag((~ocp.p_free).astype(float))
    return ca.mtimes(ca.DM(keep), p) + ca.mtimes(ca.DM(sel),
                                                 s[carry["p"]] * ca.DM(ocp.p_scale[pf]))


def _stage_parameter_matrix(ocp: OCP, prefix: str, names: Sequence[str]
                            ) -> tuple[ca.MX, np.ndarray, ca.MX]:
    """The phase's NLP parameters P, their values, and the (n_P, N+1) matrix of the
    parameters each stage reads: P's global part, with the ``names`` rows per node."""
    n_p, N = ocp.n_p, ocp.N
    n_user = int(ocp.param_symbols().numel())
    rows: list[int] = []
    for name in names:
        if name not in ocp.params:
            raise UnknownNameError(f"stage_parameters: unknown {name!r}; expected one of "
                                   f"{list(ocp.params)}")
        start = n_p + sum(int(ocp.params[n][0].numel()) for n in list(ocp.params)[
            :list(ocp.params).index(name)])
        rows += list(range(start, start + int(ocp.params[name][0].numel())))
    n_r = len(rows)
    P = ca.MX.sym(f"{prefix}P", n_p + n_user + n_r * (N + 1))
    values = np.concatenate([ocp.p_value, ocp.param_values()])
    P_value = np.concatenate([values, np.tile(values[rows], N + 1)])
    base = P[:n_p + n_user]
    if not n_r:
        return P, P_value, base               # one column, broadcast to every stage
    keep = np.ones(n_p + n_user)
    keep[rows] = 0.0
    sel = np.zeros((n_p + n_user, n_r))
    sel[rows, np.arange(n_r)] = 1.0
    R = ca.reshape(P[n_p + n_user:], n_r, N + 1)
    return P, P_value, ca.DM(keep) * ca.repmat(base, 1, N + 1) + ca.mtimes(ca.DM(sel), R)


def _phys(s: ca.MX, ocp: OCP, lay: _Layout, P: ca.MX) -> tuple[Any, Any, Any, Any, Any, Any]:
    """(x, u on the node or None, T, p, t0, problem parameters) of a stage state s."""
    nx, nuc, carry = ocp.nx, lay.nuc, lay.carry
    x = s[:nx] * ca.DM(ocp.x_scale)
    uc = s[nx:nx + nuc] * ca.DM(ocp.u_scale) if nuc else None
    T = s[carry["T"]][0] * ocp.T_scale if "T" in carry else ca.MX(ocp.T_value)
    p = _free_parameters(ocp, s, carry, _take(P, 0, ocp.n_p))
    t0 = s[carry["t0"]][0] if "t0" in carry else ca.MX(ocp.t0)
    return x, uc, T, p, t0, _take(P, ocp.n_p, int(P.numel()))


def _last_stage(ocp: OCP, lay: _Layout, fns: ProblemFunctions,
                prefix: str) -> tuple[ca.Function, np.ndarray, np.ndarray]:
    """last(s_N, P) -> (final path rows and boundary rows, terminal cost), with bounds."""
    sN = ca.MX.sym("sN", lay.ns)
    PN = ca.MX.sym("PN", ocp.n_p + int(ocp.param_symbols().numel()))
    xN, ucN, TN, pN, tN0, PuN = _phys(sN, ocp, lay, PN)
    uN = ucN if lay.nuc else ca.MX.zeros(ocp.nu)
    tN = tN0 + TN
    hN = fns.path_last(xN, uN, pN, tN, TN, PuN)
    x0N = (sN[lay.carry["x0"]] * ca.DM(ocp.x_scale)) if "x0" in lay.carry else \
        ca.MX.zeros(ocp.nx)
    soft_g, soft_cost, soft_lb, soft_ub = soft_rate.last(lay.extras, sN, lay.carry, xN, uN, x0N,
                                                         pN, tN, TN, PuN)
    gN = ca.vertcat(hN, fns.boundary_last(x0N, xN, pN, TN, PuN), soft_g)
    cost = terminal_cost(ocp, fns, x0N, xN, pN, tN, TN, PuN) + soft_cost
    lastF = ca.Function(f"{prefix}last", [sN, PN], [gN, cost])
    return (lastF, np.concatenate([fns.path_last_lb, fns.last_lb, soft_lb]),
            np.concatenate([fns.path_last_ub, fns.last_ub, soft_ub]))


def _first_stage(ocp: OCP, lay: _Layout, fns: ProblemFunctions,
                 prefix: str) -> tuple[ca.Function, np.ndarray, np.ndarray]:
    """first(s_0, P) -> the boundary rows in x0 alone (and the x0 copy), with bounds."""
    nx = ocp.nx
    s0 = ca.MX.sym("s0", lay.ns)
    P0 = ca.MX.sym("P0", ocp.n_p + int(ocp.param_symbols().numel()))
    x00, _, T0, p0, _, Pu0 = _phys(s0, ocp, lay, P0)
    g0 = fns.boundary_first(x00, ca.MX.zeros(nx), p0, T0, Pu0)
    lb0, ub0 = [fns.first_lb], [fns.first_ub]
    if "x0" in lay.carry:
        g0 = ca.vertcat(g0, s0[lay.carry["x0"]] - s0[:nx])
        lb0.append(np.zeros(nx))
        ub0.append(np.zeros(nx))
    soft_g, soft_lb, soft_ub = soft_rate.first(lay.extras, s0, lay.carry, x00, p0, T0, Pu0)
    g0 = ca.vertcat(g0, soft_g)
    lb0.append(soft_lb)
    ub0.append(soft_ub)
    return ca.Function(f"{prefix}first", [s0, P0], [g0]), np.concatenate(lb0), \
        np.concatenate(ub0)


def _variable_bounds(lay: _Layout, N: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Scaled bounds and the scale of the phase's variables [s_0, v_0, ..., s_N]."""
    lbw, ubw, wsc = [], [], []
    for kk in range(N + 1):
        lbw.append(lay.s_lb)
        ubw.append(lay.s_ub)
        wsc.append(lay.s_scale)
        if kk < N:
            lbw.append(lay.v_lb / lay.v_sc)
            ubw.append(lay.v_ub / lay.v_sc)
            wsc.append(lay.v_sc)
    return np.concatenate(lbw), np.concatenate(ubw), np.concatenate(wsc)


def _take(v: Any, start: int, stop: int) -> Any:
    """v[start:stop] as a column, empty (0, 1) when stop <= start (CasADi gives 1x0 there)."""
    if stop <= start:
        return type(v)(0, 1)
    return v[start:stop]


_MAPS: dict[tuple[int, int], Any] = {}


def _f_rows(f: Any, x: np.ndarray, u: np.ndarray, p: np.ndarray) -> np.ndarray:
    """f evaluated row-wise: x (M, nx), u (M, nu) -> (M, nx), through a buffered map of f
    (``solvers.buffers.BatchFunction``, outputs densified) kept per (f, M): a decode calls it
    at every solve."""
    m = x.shape[0]
    key = (id(f), m)
    entry = _MAPS.get(key)
    if entry is None or entry[0] is not f:
        if len(_MAPS) > 64:
            _MAPS.clear()
        ins = f.sx_in() if f.is_a("SXFunction") else f.mx_in()
        dense = ca.Function(f"{f.name()}_dense", ins, [ca.densify(f.call(ins)[0])])
        entry = (f, BatchFunction(dense, m))
        _MAPS[key] = entry
    pv = np.asarray(p, dtype=float).reshape(-1)
    out = entry[1](x, u, np.broadcast_to(pv, (m, pv.size)))
    return np.asarray(out, dtype=float).reshape(m, -1)
