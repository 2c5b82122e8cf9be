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
    HermiteSimpson()                                  u piecewise quadratic, x cubic Hermite
    Collocation(degree=3, scheme="legendre"|"radau")  u piecewise constant, x Lagrange polynomial
"""


from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ocp.errors import InvalidInputError
from ocp.polynomial import PiecewisePolynomial
from ocp.problem import OCP
from ocp.trajectory import PathConstraint, Trajectory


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

    # -- building ---------------------------------------------------------------------------
    def build(self, ocp: OCP, *, carry_t0: bool = False,
              prefix: str = "") -> PhaseBlock:
        """Transcribe ``ocp`` into a ``PhaseBlock`` (stage-ordered MX pieces)."""
        if not isinstance(ocp, OCP):
            raise InvalidInputError(f"expected an ocp.OCP, got {type(ocp).__name__}")
        nx, nu, n_p, N = ocp.nx, ocp.nu, ocp.n_p, ocp.N
        S = self.symbolic
        model = ocp.model
        onn = self.control_on_nodes
        nuc = nu if onn else 0
        # ---- which boundary terms need a copy of x0 carried to the last stage
        need_x0 = any(ca.depends_on(b.expr, ocp.x0) and ca.depends_on(b.expr, ocp.xf)
                      for b in ocp.boundary)
        need_x0 = need_x0 or any(ca.depends_on(m, ocp.x0) for m in ocp.mayer)
        carry: dict[str, slice] = {}
        off = nx + nuc
        c_lb: list[float] = []
        c_ub: list[float] = []
        c_scale: list[float] = []
        c_guess: list[float] = []
        if ocp.free_time is not None:
            carry["T"] = slice(off, off + 1)
            off += 1
            c_lb.append(ocp.free_time.lb / ocp.T_scale)
            c_ub.append(ocp.free_time.ub / ocp.T_scale)
            c_scale.append(ocp.T_scale)
            c_guess.append(ocp.T_value)
        pf = np.flatnonzero(ocp.p_free)
        if pf.size:
            carry["p"] = slice(off, off + pf.size)
            off += pf.size
            c_lb += list(ocp.p_lb[pf] / ocp.p_scale[pf])
            c_ub += list(ocp.p_ub[pf] / ocp.p_scale[pf])
            c_scale += list(ocp.p_scale[pf])
            c_guess += list(ocp.p_value[pf])
        if carry_t0:
            carry["t0"] = slice(off, off + 1)
            off += 1
            c_lb.append(-np.inf)
            c_ub.append(np.inf)
            c_scale.append(1.0)
            c_guess.append(ocp.t0)
        if need_x0:
            carry["x0"] = slice(off, off + nx)
            off += nx
            c_lb += [-np.inf] * nx
            c_ub += [np.inf] * nx
            c_scale += list(ocp.x_scale)
            c_guess += [0.0] * nx  # filled below
        ns = off
        nc = ns - nx - nuc
        nv = self.n_helpers(nx, nu)
        v_lb, v_ub, v_sc = self.helper_bounds(ocp)
        s_scale = np.concatenate([ocp.x_scale, ocp.u_scale if onn else [], c_scale])
        s_lb = np.concatenate([ocp.x_lb, ocp.u_lb if onn else [], np.array(c_lb) * 1.0])
        s_ub = np.concatenate([ocp.x_ub, ocp.u_ub if onn else [], np.array(c_ub) * 1.0])
        s_lb[:nx + nuc] = s_lb[:nx + nuc] / s_scale[:nx + nuc]
        s_ub[:nx + nuc] = s_ub[:nx + nuc] / s_scale[:nx + nuc]

        # ---- NLP parameters of the phase: model parameters (fixed ones used) and problem ones
        Psym_user = ocp.param_symbols()
        n_user = int(Psym_user.numel())
        P = ca.MX.sym(f"{prefix}P", n_p + n_user)
        P_value = np.concatenate([ocp.p_value, ocp.param_values()])

        # ---- symbolic helpers in the transcription's symbol type
        s = S.sym("s", ns)
        v = S.sym("v", nv)
        k = S.sym("k")
        Ps = S.sym("P", n_p + n_user)
        Tsym = s[carry["T"]][0] * ocp.T_scale if "T" in carry else S(ocp.T_value)
        pfull = _take(Ps, 0, n_p)
        if pf.size:
            sel = np.zeros((n_p, pf.size))
            sel[pf, np.arange(pf.size)] = 1.0
            keep = np.diag((~ocp.p_free).astype(float))
            pfull = ca.mtimes(ca.DM(keep), _take(Ps, 0, n_p)) + ca.mtimes(
                ca.DM(sel), s[carry["p"]] * ca.DM(ocp.p_scale[pf]))
        tstart = s[carry["t0"]][0] if "t0" in carry else S(ocp.t0)
        Puser = _take(Ps, n_p, n_p + n_user)
        xs = s[:nx] * ca.DM(ocp.x_scale)
        ucs = _take(s, nx, nx + nuc) * ca.DM(ocp.u_scale) if onn else None
        vs = v * ca.DM(v_sc)
        h = Tsym / N
        tk = tstart + k * h

        # ---- problem expressions as Functions of (x, u, p, t, T, Puser)
        args_sym = [ocp.x, ocp.u, ocp.p, ocp.t, ocp.T, Psym_user]
        L_expr = sum(ocp.lagrange) if ocp.lagrange else ca.SX(0)
        Lf = ca.Function("L", args_sym, [L_expr])

        def L(xx: Any, uu: Any, pp: Any, tt: Any, PP: Any, TT: Any = None) -> Any:
            return Lf(xx, uu, pp, tt, Tsym if TT is None else TT, PP)

        self._N = N

        path_all = [c for c in ocp.path]
        path_expr = ca.vertcat(*[c.expr for c in path_all]) if path_all else ca.SX(0, 1)
        path_lb = np.concatenate([c.lb for c in path_all]) if path_all else np.zeros(0)
        path_ub = np.concatenate([c.ub for c in path_all]) if path_all else np.zeros(0)
        hf = ca.Function("h", args_sym, [path_expr])
        if onn:
            final_path = path_all
        else:
            final_path = [c for c in path_all if not ca.depends_on(c.expr, ocp.u)]
        fpath_expr = ca.vertcat(*[c.expr for c in final_path]) if final_path else ca.SX(0, 1)
        hNf = ca.Function("hN", args_sym, [fpath_expr])

        # ---- the interval Function and its map over the N intervals
        x_next, uc_next, eqs, cost_k, u_node, points = self.interval(
            model.f, L, xs, ucs, vs, tk, h, pfull, Puser, nx, nu)
        c_part = _take(s, nx + nuc, ns)
        parts = [x_next / ca.DM(ocp.x_scale)]
        if onn:
            parts.append(uc_next / ca.DM(ocp.u_scale))
        parts.append(c_part)
        s_next = ca.vertcat(*parts)
        n_pts = 1 + len(points) if path_all else 1
        path_k = ca.vertcat(hf(xs, u_node, pfull, tk, Tsym, Puser),
                            *[hf(xp, up, pfull, tp, Tsym, Puser) for xp, up, tp in points
                              if path_all])
        path_lb = np.tile(path_lb, n_pts)
        path_ub = np.tile(path_ub, n_pts)
        stage = ca.Function(f"{prefix}stage", [s, v, k, Ps],
                            [s_next, eqs, path_k, cost_k])
        n_eq = int(eqs.numel())

        w_int = ca.MX.sym(f"{prefix}w", (ns + nv) * N)
        w_last = ca.MX.sym(f"{prefix}wN", ns)
        Wm = ca.reshape(w_int, ns + nv, N)
        Sm = Wm[:ns, :]
        Vm = Wm[ns:, :]
        Snext_var = ca.horzcat(Sm[:, 1:], w_last) if N > 1 else w_last
        K = ca.DM(np.arange(N, dtype=float)).T
        out = stage.map(N)(Sm, Vm, K, P)
        G = ca.vertcat(Snext_var - out[0], out[1], out[2])
        cost = ca.sum2(out[3])

        # ---- the last stage: final path constraints, boundary terms, Mayer cost
        sN = ca.MX.sym("sN", ns)
        PN = ca.MX.sym("PN", n_p + n_user)
        last_vals = self._phys(sN, ocp, carry, pf, PN, nx, nuc)
        xN, ucN, TN, pN, tN0, PuN = last_vals
        uN = ucN if onn else ca.MX.zeros(nu)
        tN = tN0 + TN
        hN = hNf(xN, uN, pN, tN, TN, PuN)
        x0N = (sN[carry["x0"]] * ca.DM(ocp.x_scale)) if "x0" in carry else ca.MX.zeros(nx)
        b_args = [ocp.x0, ocp.xf, ocp.p, ocp.T, Psym_user]
        fin = [b for b in ocp.boundary if not ca.depends_on(b.expr, ocp.x0)]
        mixed = [b for b in ocp.boundary if ca.depends_on(b.expr, ocp.x0)
                 and ca.depends_on(b.expr, ocp.xf)]
        first = [b for b in ocp.boundary if ca.depends_on(b.expr, ocp.x0)
                 and not ca.depends_on(b.expr, ocp.xf)]
        fin_expr = ca.vertcat(*[b.expr for b in fin + mixed]) if fin + mixed else ca.SX(0, 1)
        finF = ca.Function("bN", b_args, [fin_expr])
        gN = ca.vertcat(hN, finF(x0N, xN, pN, TN, PuN))
        mayer = sum(ocp.mayer) if ocp.mayer else ca.SX(0)
        mayer_val = ca.Function("M", b_args, [mayer])(x0N, xN, pN, TN, PuN)
        lastF = ca.Function(f"{prefix}last", [sN, PN], [gN, mayer_val])
        g_last, m_last = lastF(w_last, P)
        cost = cost + m_last
        fpath_lb = np.concatenate([c.lb for c in final_path]) if final_path else np.zeros(0)
        fpath_ub = np.concatenate([c.ub for c in final_path]) if final_path else np.zeros(0)
        lbg_last = np.concatenate([fpath_lb] + [b.lb for b in fin + mixed])
        ubg_last = np.concatenate([fpath_ub] + [b.ub for b in fin + mixed])

        # ---- the first stage: boundary terms in x0 alone (and the x0 copy)
        s0 = ca.MX.sym("s0", ns)
        x00, _, T0, p0, _, Pu0 = self._phys(s0, ocp, carry, pf, PN, nx, nuc)
        first_expr = ca.vertcat(*[b.expr for b in first]) if first else ca.SX(0, 1)
        firstF = ca.Function("b0", b_args, [first_expr])
        g0_extra = firstF(x00, ca.MX.zeros(nx), p0, T0, Pu0)
        lb0 = [b.lb for b in first]
        ub0 = [b.ub for b in first]
        if "x0" in carry:
            g0_extra = ca.vertcat(g0_extra, s0[carry["x0"]] - s0[:nx])
            lb0.append(np.zeros(nx))
            ub0.append(np.zeros(nx))
        firstFn = ca.Function(f"{prefix}first", [s0, PN], [g0_extra])
        g0x = firstFn(w_int[:ns], P)
        lbg_first0 = np.concatenate(lb0) if lb0 else np.zeros(0)
        ubg_first0 = np.concatenate(ub0) if ub0 else np.zeros(0)

        lb_k = np.concatenate([np.zeros(ns + n_eq), path_lb])
        ub_k = np.concatenate([np.zeros(ns + n_eq), path_ub])
        g_first = ca.vertcat(G[:, 0], g0x)
        g_mid = ca.vec(G[:, 1:]) if N > 1 else ca.MX(0, 1)

        # ---- bounds and scale of the variables
        lbw, ubw, wsc = [], [], []
        for kk in range(N + 1):
            lbw.append(s_lb)
            ubw.append(s_ub)
            wsc.append(s_scale)
            if kk < N:
                lbw.append(v_lb / v_sc)
                ubw.append(v_ub / v_sc)
                wsc.append(v_sc)
        lbwv = np.concatenate(lbw)
        ubwv = np.concatenate(ubw)
        w0v = np.zeros(lbwv.size)

        block = PhaseBlock(
            ocp=ocp, transcription=self, ns=ns, nv=nv, nc=nc, w_int=w_int, w_last=w_last,
            P=P, P_value=P_value, cost=cost, g_first=g_first, g_mid=g_mid, g_last=g_last,
            lbg_first=np.concatenate([lb_k, lbg_first0]),
            ubg_first=np.concatenate([ub_k, ubg_first0]),
            lbg_mid=np.tile(lb_k, N - 1), ubg_mid=np.tile(ub_k, N - 1),
            lbg_last=lbg_last, ubg_last=ubg_last, lbw=lbwv, ubw=ubwv, w0=w0v,
            w_scale=np.concatenate(wsc), carry=carry)
        block.s_lb, block.s_ub, block.v_sc = s_lb, s_ub, v_sc
        block.c_guess = np.array(c_guess, dtype=float)
        block.c_scale = np.array(c_scale, dtype=float)
        block.w0 = self.guess(block)
        return block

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
                w0.append(self.helper_guess(fx, fu, t_nodes[kk], T_g / N) / block.v_sc)
        return np.clip(np.concatenate(w0), block.lbw, block.ubw)

    @staticmethod
    def _phys(s: ca.MX, ocp: OCP, carry: dict[str, slice], pf: np.ndarray, P: ca.MX, nx: int,
              nuc: int) -> tuple[Any, Any, Any, Any, Any, Any]:
        n_p = ocp.n_p
        x = s[:nx] * ca.DM(ocp.x_scale)
        uc = s[nx:nx + nuc] * ca.DM(ocp.u_scale) if nuc else None
        T = s[carry["T"]][0] * ocp.T_scale if "T" in carry else ca.MX(ocp.T_value)
        p = _take(P, 0, n_p)
        if pf.size:
            sel = np.zeros((n_p, pf.size))
            sel[pf, np.arange(pf.size)] = 1.0
            keep = np.diag((~ocp.p_free).astype(float))
            p = ca.mtimes(ca.DM(keep), _take(P, 0, n_p)) + ca.mtimes(
                ca.DM(sel), s[carry["p"]] * ca.DM(ocp.p_scale[pf]))
        t0 = s[carry["t0"]][0] if "t0" in carry else ca.MX(ocp.t0)
        return x, uc, T, p, t0, _take(P, n_p, int(P.numel()))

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
        u, x_interp, u_interp = self.interpolants(ocp, t, x, uc, V, p)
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
        return Trajectory(
            t, x, u, model=ocp.model, p=p, cost=cost, stats=stats,
            x_interp=x_interp, u_interp=u_interp, constraints=constraints,
            x_lb=ocp.x_lb - ocp.x_margin, x_ub=ocp.x_ub + ocp.x_margin,  # true, margin undone
            u_lb=ocp.u_lb - ocp.u_margin, u_ub=ocp.u_ub + ocp.u_margin, converged=converged,
            label=label or f"{ocp.name} ({self!r})")


def _take(v: Any, start: int, stop: int) -> Any:
    """v[start:stop] as a column, empty (0, 1) when stop <= start (CasADi gives 1x0 there)."""
    if stop <= start:
        return type(v)(0, 1)
    return v[start:stop]


_MAPS: dict[tuple[int, int], Any] = {}


def _f_rows(f: Any, x: np.ndarray, u: np.ndarray, p: np.ndarray) -> np.ndarray:
    """f evaluated row-wise: x (M, nx), u (M, nu) -> (M, nx)."""
    m = x.shape[0]
    key = (id(f), m)
    entry = _MAPS.get(key)
    if entry is None or entry[0] is not f:
        if len(_MAPS) > 64:
            _MAPS.clear()
        entry = (f, f.map(m))
        _MAPS[key] = entry
    out = entry[1](x.T, u.T, p.reshape(-1, 1))
    return np.array(ca.DM(out).full()).T.reshape(m, -1)
