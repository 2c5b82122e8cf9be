"""Transcriptions by name, and the object a solve call gets from a name or None."""

from __future__ import annotations

from typing import Any

from ocp.errors import UnknownNameError
from ocp.transcription.base import Transcription
from ocp.transcription.collocation import Collocation, HermiteSimpson, Trapezoidal
from ocp.transcription.shooting import MultipleShooting

TRANSCRIPTIONS = {
    "multiple_shooting": MultipleShooting,
    "shooting": MultipleShooting,
    "trapezoidal": Trapezoidal,
    "hermite_simpson": HermiteSimpson,
    "collocation": Collocation,
}
"""Transcriptions by name (``ocp.solve(..., transcription="trapezoidal")``)."""


DAE_DEFAULT_INTEGRATOR = "radau3"
"""The integrator of the default multiple shooting for a continuous-time DAE model (Radau IIA,
3 stages: stiffly accurate, its algebraic states stage variables); rk4 cannot carry them."""


def make_transcription(spec: Transcription | str | None, model: Any = None) -> Transcription:
    """A transcription object from an object, a name of ``TRANSCRIPTIONS`` or None (multiple
    shooting: RK4, or ``DAE_DEFAULT_INTEGRATOR`` when ``model`` is a continuous DAE model)."""
    if spec is None:
        if getattr(model, "nz", 0) and not getattr(model, "is_discrete", False):
            return MultipleShooting(DAE_DEFAULT_INTEGRATOR)
        return MultipleShooting()
    if isinstance(spec, Transcription):
        return spec
    if isinstance(spec, str) and spec in TRANSCRIPTIONS:
        return TRANSCRIPTIONS[spec]()
    raise UnknownNameError(f"transcription: unknown {spec!r}; expected a Transcription object "
                           f"or one of {sorted(TRANSCRIPTIONS)}")
