"""Transcriptions by name, and the object a solve call gets from a name or None."""

from __future__ import annotations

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


def make_transcription(spec: Transcription | str | None) -> Transcription:
    """A transcription object from an object, a name of ``TRANSCRIPTIONS`` or None (shooting)."""
    if spec is None:
        return MultipleShooting()
    if isinstance(spec, Transcription):
        return spec
    if isinstance(spec, str) and spec in TRANSCRIPTIONS:
        return TRANSCRIPTIONS[spec]()
    raise UnknownNameError(f"transcription: unknown {spec!r}; expected a Transcription object "
                           f"or one of {sorted(TRANSCRIPTIONS)}")
