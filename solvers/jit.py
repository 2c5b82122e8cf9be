"""Options for CasADi's JIT compilation with the system C compiler, in one place.

Sources and shared libraries go to a private temporary folder, never into the working
directory; CasADi removes its own files from it when the compiled Functions are freed.
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Sequence
from typing import Any

import casadi as ca

from solvers.errors import InvalidInputError, ToolboxError

_JIT_DIR: str | None = None


def jit_directory() -> str:
    """The private folder for JIT sources and libraries (with a trailing slash). Not removed
    at exit: compiled Functions still alive then would fail to delete their files."""
    global _JIT_DIR
    if _JIT_DIR is None:
        _JIT_DIR = tempfile.mkdtemp(prefix="ocp_toolbox_jit_")
    return _JIT_DIR + "/"


def c_compiler() -> str:
    """Path of the system C compiler (gcc or cc), or a toolbox error naming what is missing."""
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        raise InvalidInputError("jit: no C compiler (gcc or cc) found on PATH; use jit=False")
    return compiler


def jit_options(flags: Sequence[str] = ("-O2",)) -> dict[str, Any]:
    """CasADi Function options that compile it with the system C compiler at ``flags``."""
    folder = jit_directory()
    return {"jit": True, "compiler": "shell",
            "jit_options": {"flags": [*flags, "-w"], "verbose": False,
                            "compiler": c_compiler(), "directory": folder}}


_COMPILED: dict[tuple[str, tuple[str, ...]], ca.Function] = {}
"""Compiled Functions by (serialized expression, flags), shared within the process."""


def compile_function(fn: ca.Function, flags: Sequence[str] = ("-O2",)) -> ca.Function:
    """A copy of the SX Function ``fn`` compiled with the system C compiler at ``flags``.

    The one JIT wrapper of the toolbox: same inputs, outputs and names as ``fn``; identical
    expressions share one compiled copy per process. Raises ``ToolboxError`` naming the cause
    when no compiler is found or compilation fails.
    """
    key = (fn.serialize(), tuple(flags))
    hit = _COMPILED.get(key)
    if hit is not None:
        return hit
    ins = fn.sx_in()
    try:
        out = ca.Function(fn.name() + "_jit", ins, fn.call(ins), fn.name_in(), fn.name_out(),
                          jit_options(flags))
    except RuntimeError as exc:
        raise ToolboxError(f"JIT compilation of {fn.name()} failed (is a C compiler on the "
                           f"PATH?): {exc}") from exc
    _COMPILED[key] = out
    return out
