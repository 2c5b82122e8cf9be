"""How an NLP is evaluated: expanded to SX or kept as MX, in CasADi's VM or JIT-compiled.

An NLP built from one stage Function mapped over a horizon (``Function.map``) is small as MX:
one call node evaluates all N stages. Expanding it to SX inlines every stage (and CasADi then
differentiates the inlined graph), which costs memory and build time proportional to N times
the stage's size: ~9 MB per interval for a PUMA 560 collocation stage. The rule used by
``solvers.nlp.NLPSolver`` when ``expand`` / ``jit`` are left at ``None``:

* ``expanded_size(nlp)`` estimates the SX instructions of the expanded objective and
  constraints without expanding (a mapped call counts N times its Function).
* expand when the estimate is at most ``EXPAND_LIMIT`` (small problems: the SX VM is the fastest
  interpreter and building is quick), else keep the MX graph with its mapped stages;
* take the derivatives from the NLP's stage terms (``solvers.nlp_stages``: a gradient,
  Jacobian and Lagrangian Hessian Function per kind of stage, mapped, assembled with a constant
  sparsity) when the NLP is not expanded, comes with its terms and the solver is IPOPT; else
  CasADi's MX AD through the map (its Hessian: one forward sweep of the stage's adjoint per
  graph colour, 918,000 SX instructions per PUMA 560 Radau-3 stage against 79,000 for the
  stage Hessian itself). Large NLPs also get MUMPS' AMD ordering (``MUMPS_ORDERING``);
* JIT-compile (``solvers.jit``, cached on disk) when the problem is not expanded, its stages
  repeat at least ``JIT_MIN_REPEAT`` times (estimated instructions over the instructions of
  its distinct Functions, i.e. about the horizon N), ``STAGE_JIT_MIN_REPEAT`` times with
  stage terms (below ``JIT_MIN_REPEAT`` only if their derivative Functions hold at most
  ``STAGE_JIT_MAX_SIZE`` instructions), and a C compiler is found. With stage
  terms only the stage Functions are compiled, at ``STAGE_JIT_FLAGS`` (-O0: 5-8 s of gcc for
  the PUMA's Radau-3 stage, independent of N). Without them the whole NLP is, at
  ``AUTO_JIT_FLAGS`` (-O1): its generated source holds the derivative Functions of the map
  (26 MB for the PUMA stage: about 4 CPU minutes and 3.5 GB of gcc, a 225 MB library; the
  library is specific to N). On the PUMA at N = 2000 the stage-term solve took 25 s in the VM
  and 23 s compiled (12 iterations; the whole NLP compiled, with IPOPT's default MUMPS
  ordering: 107 s, 26 iterations). Shorter horizons and small expanded problems stay in the VM.

The environment variable ``OCP_JIT`` overrides the automatic JIT choice: ``0`` never, ``1``
whenever a compiler is found (explicit ``jit=True`` / ``jit=False`` always win).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import casadi as ca

from solvers.jit import jit_available

EXPAND_LIMIT = 50_000
"""Estimated SX instructions of f and g up to which an NLP is expanded by default. Measured with
``benchmarks/scale.py`` on the PUMA 560 at N = 20 (~75,000 instructions): expanded, build + first
solve 3.9 s (multiple shooting) and 2.0 s (Radau-3), kept as MX 0.64 and 0.78 s; the cart-pole
swing-up P1 (18,250) stays expanded, as before."""

JIT_MIN_REPEAT = 1000
"""Repetition (estimated instructions / distinct instructions) from which JIT of a whole NLP is
automatic."""

STAGE_JIT_MIN_REPEAT = 50
"""Repetition from which JIT is automatic when the derivatives come from the stage terms (an
unexpanded NLP solved by IPOPT). Only the stage Functions are compiled, at
``STAGE_JIT_FLAGS``: seconds of gcc that do not grow with N and are paid once per machine and
grid (the disk cache; h = T/N is a constant of a stage), where the whole NLP's source grows
with N. Measured on Crocoddyl's Kinova reach
(N = 100, repetition 80, 36 iterations, 2026-12-17): the stage Hessian (46,643 SX
instructions) took 805 ms per solve in the VM and 109 ms compiled at -O0, the Jacobian 220 and
33 ms; gcc 3.3 s on a cold cache. Below ~50 repeated stages the VM's time per solve is at most
a few compile-seconds over many solves."""

STAGE_JIT_MAX_SIZE = 100_000
"""Below ``JIT_MIN_REPEAT`` repeated stages, the stage-term JIT compiles the stage derivative
Functions only when they hold at most this many SX instructions together: a cap on the
one-time gcc cost (about 6 s at -O0; measured 2026-12-17: the Kinova's 73,000 took 3.3 s, the
PUMA 560 RK4 stage's 313,000 took 104 s and 1 GB of gcc under load 5 for no faster solve at
N = 100, 3.86 against 3.41 s in the VM). Larger ones stay in the VM (``solvers.nlp_stages``)."""

AUTO_JIT_FLAGS = ("-O1",)
"""Compiler flags of an automatic JIT of a whole NLP: the cheapest compile whose code is close
to -O3's."""

STAGE_JIT_FLAGS = ("-O0",)
"""Compiler flags of an automatic JIT of the stage derivative Functions (``solvers.nlp_stages``).
On the PUMA 560 Radau-3 stage (Hessian 78,872 SX instructions) gcc took 4.3 s at -O0 and
37.5 s at -O1 for the Hessian alone; at N = 500 the solve's Hessian evaluations took 2.4 s in
the VM, 0.44 s at -O0 and 0.15 s at -O1 (CPU time, 12 iterations): -O0 keeps a cold cache
cheap."""

MUMPS_ORDERING = 0
"""MUMPS' fill-reducing ordering of the large NLPs (``mumps_pivot_order``): 0, approximate
minimum degree. IPOPT's default (7, MUMPS' automatic choice) spent 2.75 s in the linear
solver against 0.22 s with AMD on the PUMA 560 Radau-3 problem at N = 100 (15 and 11
iterations), 17.6 s against 3.0 s at N = 500 (``benchmarks/scale.py``, 2026-12-16)."""

JIT_ENV = "OCP_JIT"
"""Environment variable: ``0`` turns automatic JIT off, ``1`` on (when a compiler is found)."""


@dataclass(frozen=True)
class Strategy:
    """The evaluation chosen for one NLP.

    Attributes:
        expand: expand the MX graph to SX before building the solver.
        jit: compile the solver's functions with the C compiler (cached on disk).
        size: estimated SX instructions of the expanded f and g (None: not expandable).
        distinct: instructions of its distinct Functions (a mapped one counted once).
        reason: one line saying why.
        stage_derivatives: derive the NLP from its stage terms (``solvers.nlp_stages``)
            instead of CasADi's MX AD through the map.
        jit_limit: compile the stage derivative Functions only if they hold at most this
            many SX instructions (``STAGE_JIT_MAX_SIZE``; None: no cap).
    """

    expand: bool
    jit: bool
    size: int | None
    distinct: int | None
    reason: str
    stage_derivatives: bool = False
    jit_limit: int | None = None

    @property
    def ipopt_options(self) -> dict[str, Any]:
        """IPOPT options of this strategy: MUMPS with the approximate minimum degree ordering
        for the large (unexpanded) NLPs, see ``MUMPS_ORDERING``; none for small ones."""
        return {} if self.expand else {"mumps_pivot_order": MUMPS_ORDERING}


def expanded_size(fn: ca.Function) -> int | None:
    """Estimated number of SX instructions of ``fn`` once expanded, without expanding it:
    SX Functions count their instructions, a ``Map`` N times its Function, an MX Function the
    sum over its calls plus its own operations. None when ``fn`` calls something that cannot be
    expanded (an integrator, an external library, a callback)."""
    return _size(fn, {})


def distinct_size(fn: ca.Function) -> int | None:
    """Like ``expanded_size`` but each distinct Function counted once (a ``Map`` as its
    Function): about the size of the code a compiler sees. None when not expandable."""
    memo: dict[str, int | None] = {}
    if _size(fn, memo) is None:
        return None
    return sum(n for key, n in memo.items() if key.endswith("/SXFunction") and n is not None)


def _size(fn: ca.Function, memo: dict[str, int | None]) -> int | None:
    key = fn.name() + "/" + fn.class_name()
    if key in memo:
        return memo[key]
    kind = fn.class_name()
    total: int | None
    if kind == "SXFunction":
        total = int(fn.n_instructions())
    elif kind == "Map" or kind.endswith("Map"):
        info = fn.info()
        inner = _size(info["f"], memo)
        total = None if inner is None else int(info["n"]) * inner
    elif kind == "MXFunction":
        total = 0
        for k in range(fn.n_instructions()):
            node = fn.instruction_MX(k)
            if node.is_call():
                inner = _size(node.which_function(), memo)
                if inner is None:
                    total = None
                    break
                total += inner
            else:
                total += 1
    else:
        total = None
    memo[key] = total
    return total


def choose(nlp: dict[str, Any], expand: bool | None, jit: bool | None,
           stages: bool = False) -> Strategy:
    """The ``Strategy`` of the NLP ``{"x", "f", "g", "p"}`` for the requested ``expand`` and
    ``jit`` (``None``: by the rule of the module docstring); ``stages``: the NLP comes with
    its stage terms and the solver takes derivative Functions."""
    w = nlp["x"]
    fg = ca.Function("nlp_size", [w, nlp["p"]], [nlp["f"], nlp["g"]])
    size = expanded_size(fg)
    distinct = distinct_size(fg) if size is not None else None
    small = size is not None and size <= EXPAND_LIMIT
    repeat = size / max(distinct or 0, 1) if size is not None else 0.0
    if jit is None:
        env = os.environ.get(JIT_ENV, "").strip()
        if env == "0":
            want_jit, why = False, f"{JIT_ENV}=0"
        elif env == "1":
            want_jit, why = True, f"{JIT_ENV}=1"
        else:
            # stage derivatives (not expanded, terms given) compile only the stage Functions
            threshold = (STAGE_JIT_MIN_REPEAT if stages and expand is not True
                         else JIT_MIN_REPEAT)
            want_jit = not small and size is not None and repeat >= threshold
            why = (f"estimated {size} SX instructions > {EXPAND_LIMIT}, stages repeated "
                   f"{repeat:.0f} >= {threshold} times" if want_jit else
                   "small problem: the VM is faster than a compile" if small else
                   f"stages repeated {repeat:.0f} < {threshold} times: VM"
                   if size is not None else "not expandable")
        jit_on = want_jit and jit_available()
        if want_jit and not jit_on:
            why += ", no C compiler: VM"
    else:
        jit_on, why = bool(jit), "jit given"
    if expand is None:
        # a JIT-compiled MX graph keeps its mapped stages as loops: expand only small
        # problems left to the VM
        want_expand = small and not jit_on
        why += "; expanded" if want_expand else "; kept as MX"
    else:
        want_expand = bool(expand)
    use_stages = stages and not want_expand
    if use_stages:
        why += "; derivatives from the stage terms"
    # a JIT chosen by the stage rule below the whole-NLP threshold is capped by compile cost
    capped = (jit is None and jit_on and use_stages and repeat < JIT_MIN_REPEAT
              and os.environ.get(JIT_ENV, "").strip() != "1")
    return Strategy(want_expand, jit_on, size, distinct, why, use_stages,
                    STAGE_JIT_MAX_SIZE if capped else None)
