"""Multi-phase problems: OCPs in sequence, linked by continuity or event constraints.

    pick = OCP(arm, N=30, T=FreeTime(1.0, 0.1, 5.0)); ...
    place = OCP(arm_with_load, N=30, T=FreeTime(1.0, 0.1, 5.0)); ...
    mp = MultiPhaseOCP([pick, place])                 # x continuous, time continuous
    mp = MultiPhaseOCP([a, b], links=[Link(event=lambda xf, x0: x0 - jump(xf))])

Phase i+1 starts when phase i ends (t0_{i+1} = t0_i + T_i). A link is imposed between the last
node of phase i and the first node of phase i+1; in the stage-ordered NLP it belongs to the
last stage of phase i, so FATROP accepts multi-phase problems too. The total cost is the sum
of the phases' costs. ``ocp.solve(mp, ...)`` returns a ``MultiPhaseSolution``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ocp.errors import DimensionError, InvalidInputError
from ocp.problem import OCP


@dataclass(frozen=True)
class Link:
    """How phase i+1 starts from phase i.

    Attributes:
        event: ``None`` for continuity x0_{i+1} = xf_i (same state size), or a callable
            ``(xf_i, x0_next) -> g`` of CasADi symbols, constrained to lb <= g <= ub.
        lb, ub: bounds of the event constraint (default: equality g = 0).
        continuous_time: the next phase starts when this one ends.
    """

    event: Callable[[Any, Any], Any] | None = None
    lb: Any = 0.0
    ub: Any = 0.0
    continuous_time: bool = True


class MultiPhaseOCP:
    """A sequence of OCP phases (each with its own model, N and duration) and their links."""

    def __init__(self, phases: Sequence[OCP], links: Sequence[Link] | None = None,
                 name: str = "multiphase") -> None:
        if isinstance(phases, (str, bytes)) or not hasattr(phases, "__iter__"):
            raise InvalidInputError(f"phases: expected a non-empty list of ocp.OCP, got "
                                    f"{type(phases).__name__}")
        phases = list(phases)
        if len(phases) < 1 or not all(isinstance(p, OCP) for p in phases):
            raise InvalidInputError("phases: expected a non-empty list of ocp.OCP")
        if links is None:
            links = [Link() for _ in phases[1:]]
        links = list(links)
        if len(links) != len(phases) - 1:
            raise DimensionError(f"links: expected {len(phases) - 1} links for {len(phases)} "
                                 f"phases, got {len(links)}")
        for i, (lk, a, b) in enumerate(zip(links, phases[:-1], phases[1:])):
            if lk.event is None and a.nx != b.nx:
                raise DimensionError(f"link {i}: continuity needs equal state sizes, got "
                                     f"{a.nx} and {b.nx}; give Link(event=...)")
            chained = a.t0 + a.T_value      # what a solver sets (a phase may be reused)
            if lk.continuous_time and b.t0 not in (0.0, chained):
                raise InvalidInputError(f"phase {i + 1}: t0 is set by the link; leave it at 0 "
                                        f"(got {b.t0})")
        self.phases = phases
        self.links = links
        self.name = name

    def __repr__(self) -> str:
        return f"MultiPhaseOCP({self.name!r}, {len(self.phases)} phases)"


@dataclass(frozen=True)
class MultiPhaseSolution:
    """The solution of a ``MultiPhaseOCP``: one ``Trajectory`` per phase and the total cost."""

    phases: tuple[Any, ...]
    cost: float
    stats: dict[str, Any]
    converged: bool

    @property
    def final_time(self) -> float:
        """End time of the last phase, s."""
        return float(self.phases[-1].t[-1])

    @property
    def durations(self) -> np.ndarray:
        """Duration of each phase, s."""
        return np.array([float(p.t[-1] - p.t[0]) for p in self.phases])

    def __getitem__(self, i: int) -> Any:
        return self.phases[i]

    def __len__(self) -> int:
        return len(self.phases)
