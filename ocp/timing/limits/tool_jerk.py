"""Tool-space jerk limit: the third time derivative of the tool position p(q) (m/s³).

Along the path, p(s) = p(q(s)) has p' = J q', p'' and p''' (chain rule, Faà di Bruno); they
are computed exactly by CasADi automatic differentiation of the Taylor curve
φ(ε) = p(q + ε q' + ε²/2 q'' + ε³/6 q''') at ε = 0 (φ^(k)(0) = p^(k)(s), k = 1, 2, 3), one
CasADi Function per limit, evaluated over all samples at once. Then
p⃛ = p' s⃛ + 3 p'' ṡ s̈ + p''' ṡ³ like any third-order quantity (``ocp.timing.limits.jerk``).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ocp.timing.limits.jerk import JerkTerms, ThirdOrderLimit
from ocp.timing.samples import PathSamples, map_eval
from solvers.checks import boolean, numeric_vector
from solvers.errors import InvalidInputError

__all__ = ["ToolJerkLimit"]


def _position_function(tool: Any) -> tuple[ca.Function, int]:
    """(p(q) -> (3,) CasADi Function, n) from a chain (its ``fk`` translation) or a Function."""
    if isinstance(tool, ca.Function):
        if tool.n_in() != 1 or tool.size1_out(0) * tool.size2_out(0) != 3:
            raise InvalidInputError("ToolJerkLimit: expected a Function q (n,) -> p (3,), got "
                                    f"{tool.n_in()} inputs and output {tool.size_out(0)}")
        n = tool.size1_in(0) * tool.size2_in(0)
        return tool, n
    if not hasattr(tool, "fk") or not hasattr(tool, "n"):
        raise InvalidInputError(f"ToolJerkLimit: expected a chain with fk(q) or a CasADi "
                                f"Function p(q), got {type(tool)!r}")
    n = int(tool.n)
    q = ca.SX.sym("q", n)
    return ca.Function("tool_position", [q], [ca.reshape(tool.fk(q)[:3, 3], 3, 1)]), n


def _taylor_function(p: ca.Function, n: int) -> ca.Function:
    """(q, q', q'', q''') -> (p', p'', p''') by AD of the Taylor curve (module doc)."""
    q, d1, d2, d3 = (ca.SX.sym(name, n) for name in ("q", "d1", "d2", "d3"))
    eps = ca.SX.sym("eps")
    phi = p(q + eps * d1 + eps ** 2 / 2 * d2 + eps ** 3 / 6 * d3)
    p1 = ca.jacobian(phi, eps)
    p2 = ca.jacobian(p1, eps)
    p3 = ca.jacobian(p2, eps)
    out = [ca.substitute(e, eps, 0) for e in (p1, p2, p3)]
    return ca.Function("tool_path_derivatives", [q, d1, d2, d3], out)


class ToolJerkLimit(ThirdOrderLimit):
    """A limit on the jerk of the tool position: ‖p⃛‖ <= jerk_max (``norm=True``) or
    |p⃛_x|, |p⃛_y|, |p⃛_z| <= jerk_max (per axis), m/s³.

    Args:
        tool: a chain (its ``fk(q)`` translation is p) or a CasADi Function q (n,) -> p (3,).
        jerk_max: the limit, m/s³ (> 0); per axis also a (3,) vector.
        norm: bound the Euclidean norm (default) or each axis.
    """

    name = "tool_jerk"
    unit = "m/s^3"

    def __init__(self, tool: Any, jerk_max: Any, norm: bool = True) -> None:
        fn, self.n = _position_function(tool)
        arr = numeric_vector(jerk_max, 1 if norm or np.size(jerk_max) == 1 else 3, "jerk_max")
        if not np.all(arr > 0):
            raise InvalidInputError(f"jerk_max: expected values > 0, got {arr}")
        self.norm = boolean(norm, "norm")
        self.bound = arr if norm else np.broadcast_to(arr, (3,)).copy()
        self._scale = np.broadcast_to(arr, (3,)).copy()
        self._derivatives = _taylor_function(fn, self.n)

    def terms(self, samples: PathSamples, dddq: np.ndarray) -> JerkTerms:
        """(p', p'', p''') divided by the limit, each (M, 3)."""
        n = self.n
        args = [samples.q.reshape(-1, n), samples.dq.reshape(-1, n),
                samples.ddq.reshape(-1, n), dddq.reshape(-1, n)]
        p1, p2, p3 = map_eval(self._derivatives, args)
        return p1 / self._scale, p2 / self._scale, p3 / self._scale
