"""Transcriptions: plug-in objects that turn an ``OCP`` into a stage-ordered NLP.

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
    HermiteSimpson(control="linear")                  u piecewise linear, x cubic Hermite
    Collocation(3, "legendre"|"radau")               u piecewise linear, x Lagrange polynomial

``stages`` is the one stage extractor every transcription and the MPC's QP builders use: the
OCP's pieces as Functions and one interval (dynamics, ∫L by the interval's quadrature, the
node stage cost).
"""

from ocp.transcription.base import PhaseBlock, Transcription
from ocp.transcription.collocation import Collocation, HermiteSimpson, Trapezoidal
from ocp.transcription.registry import TRANSCRIPTIONS, make_transcription
from ocp.transcription.shooting import MultipleShooting

__all__ = ["PhaseBlock", "Transcription", "MultipleShooting", "Trapezoidal", "HermiteSimpson",
           "Collocation", "TRANSCRIPTIONS", "make_transcription"]
