"""Transcriptions: plug-in objects that turn an ``OCP`` into a stage-ordered NLP.

Every transcription lays the NLP out in stages, k = 0..N (what FATROP needs; the layout is
described in ``ocp.transcription.base``). The modules: ``base`` (the phase block and the stage
layout), ``stages`` (the one stage extractor, also used by the MPC), ``shooting``,
``collocation``, ``registry`` (names). The transcriptions and their default controls:

    MultipleShooting(integrator="rk4", substeps=1)   u piecewise constant, x by RK (or "cvodes")
    Trapezoidal()                                     u piecewise linear, x piecewise quadratic
    HermiteSimpson(control="linear")                  u piecewise linear, x cubic Hermite
    Collocation(3, "legendre"|"radau")               u piecewise linear, x Lagrange polynomial

Every default control keeps its bounds between the nodes (polynomial controls are options).
"""

from ocp.transcription.base import PhaseBlock, Transcription
from ocp.transcription.collocation import Collocation, HermiteSimpson, Trapezoidal
from ocp.transcription.registry import TRANSCRIPTIONS, make_transcription
from ocp.transcription.shooting import MultipleShooting

__all__ = ["PhaseBlock", "Transcription", "MultipleShooting", "Trapezoidal", "HermiteSimpson",
           "Collocation", "TRANSCRIPTIONS", "make_transcription"]
