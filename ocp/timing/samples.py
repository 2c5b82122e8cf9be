"""Path quantities at sample points of a joint path, and the chain terms the limits need.

``PathSamples(path, s)`` holds q'(s), q''(s) (and, on demand, q(s) and the chain terms
M q', M q'' + C(q, q') q', g(q) and J_v q') at path coordinates s of any shape S, each as an
S + (n,) array. Every limit computes its rows and ratios from one of these.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from ocp.timing.paths import JointPath
from ocp.timing.robot import ChainDynamics

__all__ = ["ChainTerms", "PathSamples", "chain_functions", "friction_torques", "map_eval"]

ChainTerms = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""(a, b, g, jv): M q', M q'' + C(q, q') q', g(q), each S + (n,), and J_v q' S + (3,)."""


@lru_cache(maxsize=32)
def chain_functions(chain: ChainDynamics) -> tuple[ca.Function, ca.Function | None]:
    """(dyn(q, dq, ddq) -> [a, b, g, jv], friction(qd) -> τ_f or None) for a chain; None when
    the chain has no friction."""
    n = chain.n
    q, dq, ddq = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ddq", n)
    m = chain.mass_matrix(q)
    a = ca.mtimes(m, dq)
    b = ca.mtimes(m, ddq) + chain.bias(q, dq)
    g = chain.gravity(q)
    jv = ca.mtimes(chain.jacobian(q)[:3, :], dq)
    dyn = ca.Function("topp_dyn", [q, dq, ddq], [a, b, g, jv])
    qd = ca.SX.sym("qd", n)
    tf = chain.friction_torque(qd)
    fr = ca.Function("topp_friction", [qd], [tf])
    probe = np.linspace(0.3, 1.7, n)
    has = np.any(np.abs(np.array(fr(probe).full())) > 0) or np.any(
        np.abs(np.array(fr(-probe).full())) > 0)
    return dyn, (fr if has else None)


_MAPS: dict[tuple[int, int], tuple[ca.Function, ca.Function]] = {}


def map_eval(fn: ca.Function, args: list[np.ndarray]) -> list[np.ndarray]:
    """Evaluate ``fn`` row-wise on (K, n_i) arrays; returns (K, m_j) arrays."""
    k = args[0].shape[0]
    hit = _MAPS.get((id(fn), k))
    if hit is None or hit[0] is not fn:
        if len(_MAPS) > 64:
            _MAPS.clear()
        hit = (fn, fn.map(k))
        _MAPS[(id(fn), k)] = hit
    out = hit[1](*[a.T for a in args])
    if not isinstance(out, (list, tuple)):
        out = [out]
    return [np.asarray(o.full()).T for o in out]


def friction_torques(chain: ChainDynamics | None, qd: np.ndarray) -> np.ndarray | None:
    """The chain's friction torques (..., n) at joint velocities qd (..., n) in rad/s, or None
    without a chain or friction."""
    if chain is None:
        return None
    _, fr = chain_functions(chain)
    if fr is None:
        return None
    n = qd.shape[-1]
    return map_eval(fr, [qd.reshape(-1, n)])[0].reshape(qd.shape)


class PathSamples:
    """Path quantities at path coordinates ``s`` (any shape S).

    Attributes:
        path: the joint path. s: the coordinates, shape S. shape: S.
        dq, ddq: q'(s), q''(s), S + (n,).
        x_estimate: an estimate of ṡ² (1/s²) at the samples, shape S, or None (the friction
            torques of a torque limit are evaluated at it).
    """

    def __init__(self, path: JointPath, s: np.ndarray, x_estimate: np.ndarray | None = None,
                 ) -> None:
        self.path = path
        self.s = np.asarray(s, dtype=float)
        self.shape = self.s.shape
        flat = self.s.reshape(-1)
        n = path.n
        self.dq = path.dq(flat).reshape(*self.shape, n)
        self.ddq = path.ddq(flat).reshape(*self.shape, n)
        self.x_estimate = x_estimate
        self._q: np.ndarray | None = None
        self._terms: dict[int, tuple[ChainDynamics, ChainTerms]] = {}

    @property
    def q(self) -> np.ndarray:
        """q(s), S + (n,)."""
        if self._q is None:
            self._q = self.path.q(self.s.reshape(-1)).reshape(*self.shape, self.path.n)
        return self._q

    def chain_terms(self, chain: ChainDynamics) -> ChainTerms:
        """(M q', M q'' + C(q, q') q', g(q), J_v q') of ``chain`` at the samples."""
        hit = self._terms.get(id(chain))
        if hit is not None and hit[0] is chain:
            return hit[1]
        dyn, _ = chain_functions(chain)
        n = self.path.n
        a, b, g, jv = map_eval(dyn, [self.q.reshape(-1, n), self.dq.reshape(-1, n),
                                     self.ddq.reshape(-1, n)])
        terms = (a.reshape(*self.shape, n), b.reshape(*self.shape, n),
                 g.reshape(*self.shape, n), jv.reshape(*self.shape, 3))
        self._terms[id(chain)] = (chain, terms)
        return terms

    @classmethod
    def from_derivatives(cls, path: JointPath, s: np.ndarray, dq: np.ndarray,
                         ddq: np.ndarray) -> PathSamples:
        """Samples at s (shape S) with q'(s), q''(s) (S + (n,)) already evaluated."""
        out = cls.__new__(cls)
        out.path = path
        out.s = np.asarray(s, dtype=float)
        out.shape = out.s.shape
        out.dq, out.ddq = dq, ddq
        out.x_estimate = None
        out._q = None
        out._terms = {}
        return out

    @classmethod
    def concatenate(cls, parts: list[PathSamples]) -> PathSamples:
        """One set of samples from 1-D sample sets of the same path (the chain terms of the
        first part computed for every part and kept)."""
        for chain, _ in list(parts[0]._terms.values()):
            for part in parts[1:]:
                part.chain_terms(chain)
        out = cls.__new__(cls)
        out.path = parts[0].path
        out.s = np.concatenate([p.s for p in parts])
        out.shape = out.s.shape
        out.dq = np.concatenate([p.dq for p in parts], axis=0)
        out.ddq = np.concatenate([p.ddq for p in parts], axis=0)
        out.x_estimate = None
        out._q = (np.concatenate([p._q for p in parts], axis=0)
                  if all(p._q is not None for p in parts) else None)
        out._terms = {}
        for key, (chain, _) in parts[0]._terms.items():
            a, b, g, jv = (np.concatenate([p._terms[key][1][j] for p in parts], axis=0)
                           for j in range(4))
            out._terms[key] = (chain, (a, b, g, jv))
        return out
