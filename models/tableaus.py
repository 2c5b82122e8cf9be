"""Butcher tableaus of the Runge-Kutta methods the toolbox steps with.

A Runge-Kutta step of length h for ẋ = f(x):
    k_i = f(x + h · Σ_j A[i][j] · k_j),    x⁺ = x + h · Σ_i b[i] · k_i,
with stage times t + c[i] · h. Explicit tableaus have A strictly lower triangular.
The implicit collocation methods (Gauss-Legendre, Radau IIA) are built from
``casadi.collocation_points`` by integrating the Lagrange basis polynomials.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from solvers.errors import UnknownNameError


@dataclass(frozen=True)
class ButcherTableau:
    """One Runge-Kutta method.

    Attributes:
        name: the method's name (a key of ``TABLEAUS``).
        A: stage matrix, s rows of s entries.
        b: weights, s entries (sum 1).
        c: stage times as fractions of the step, s entries.
        order: classical order of accuracy of the step (global error O(h^order)).
        explicit: True when A is strictly lower triangular (no equation to solve).
    """

    name: str
    A: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]
    c: tuple[float, ...]
    order: int
    explicit: bool

    @property
    def stages(self) -> int:
        """Number of stages s."""
        return len(self.b)


def _explicit(name: str, rows: list[list[float]], b: list[float], order: int) -> ButcherTableau:
    s = len(b)
    a = tuple(tuple(float(v) for v in row) + (0.0,) * (s - len(row)) for row in rows)
    return ButcherTableau(name, a, tuple(float(v) for v in b),
                          tuple(float(sum(row)) for row in rows), order, True)


def collocation_tableau(stages: int, scheme: str) -> ButcherTableau:
    """The collocation method of ``stages`` points: ``scheme`` "legendre" (Gauss-Legendre,
    order 2s) or "radau" (Radau IIA, order 2s - 1)."""
    if scheme not in ("legendre", "radau"):
        raise UnknownNameError(f"scheme: expected 'legendre' or 'radau', got {scheme!r}")
    c = np.array(ca.collocation_points(int(stages), scheme), dtype=float)
    s = c.size
    a = np.zeros((s, s))
    b = np.zeros(s)
    for j in range(s):
        basis = np.poly1d([1.0])
        for m in range(s):
            if m != j:
                basis *= np.poly1d([1.0, -c[m]]) / (c[j] - c[m])
        integral = basis.integ()
        b[j] = integral(1.0) - integral(0.0)
        for i in range(s):
            a[i, j] = integral(c[i]) - integral(0.0)
    kind = "gauss" if scheme == "legendre" else "radau"
    order = 2 * s if scheme == "legendre" else 2 * s - 1
    return ButcherTableau(f"{kind}{s}", tuple(tuple(float(v) for v in row) for row in a),
                          tuple(float(v) for v in b), tuple(float(v) for v in c), order, False)


EXPLICIT_TABLEAUS: dict[str, ButcherTableau] = {
    t.name: t for t in (
        _explicit("euler", [[]], [1.0], 1),
        _explicit("midpoint", [[], [0.5]], [0.0, 1.0], 2),
        _explicit("heun", [[], [1.0]], [0.5, 0.5], 2),
        _explicit("rk3", [[], [0.5], [-1.0, 2.0]], [1 / 6, 2 / 3, 1 / 6], 3),
        _explicit("rk4", [[], [0.5], [0.0, 0.5], [0.0, 0.0, 1.0]],
                  [1 / 6, 1 / 3, 1 / 3, 1 / 6], 4),
        _explicit("rk38", [[], [1 / 3], [-1 / 3, 1.0], [1.0, -1.0, 1.0]],
                  [1 / 8, 3 / 8, 3 / 8, 1 / 8], 4),
    )
}
"""The explicit methods by name: euler, midpoint, heun, rk3, rk4, rk38."""

IMPLICIT_TABLEAUS: dict[str, ButcherTableau] = {
    t.name: t for t in (
        [collocation_tableau(s, "legendre") for s in (1, 2, 3, 4)]
        + [collocation_tableau(s, "radau") for s in (1, 2, 3)])
}
"""The implicit methods by name: gauss1..gauss4 (Gauss-Legendre; gauss4, order 8, is acados'
default IRK), radau1..radau3 (Radau IIA)."""

TABLEAUS: dict[str, ButcherTableau] = {**EXPLICIT_TABLEAUS, **IMPLICIT_TABLEAUS}
"""Every tableau by name."""


def tableau(name: str | ButcherTableau) -> ButcherTableau:
    """The tableau called ``name`` (a ``ButcherTableau`` is returned as it is)."""
    if isinstance(name, ButcherTableau):
        return name
    if name not in TABLEAUS:
        raise UnknownNameError(f"tableau: unknown {name!r}; expected one of {sorted(TABLEAUS)}")
    return TABLEAUS[name]
