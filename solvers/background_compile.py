"""Compiling a Function into the disk cache in a detached process (``solvers.jit``), for
callers that can run the Function in CasADi's VM meanwhile.

``compiled_or_later(fn, flags)`` returns the compiled copy of ``fn`` when its library is
already in the disk cache (loaded, as ``solvers.jit.compile_function`` would), else None
after starting ``python -m solvers.background_compile FLAGS SOURCE NAME ...`` in its own session:
the compiler runs beside the caller's solve and outlives the calling process, and the library
lands in the cache (``compile_library``: written to a temporary file, moved into place), so
the next build of the same expression, in this process or another, loads it. One compile per
library at a time: a marker file beside the library (``.pending``, ignored after
``PENDING_TIMEOUT`` s) keeps a second caller from starting another.
"""

from __future__ import annotations

import atexit
import os
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import casadi as ca

from solvers.errors import ToolboxError
from solvers.jit import (
    cached_library,
    compile_library,
    function_source,
    jit_available,
    library_path,
    load_function,
)

PENDING_TIMEOUT = 600.0
"""Seconds after which a compile marker is taken as abandoned."""
STARTED: list[subprocess.Popen[bytes]] = []
"""The compile processes this process started (``wait`` joins them)."""


def compiled_or_later(fns: Sequence[ca.Function], flags: Sequence[str]
                      ) -> list[ca.Function | None]:
    """For each Function of ``fns``, its compiled copy if its library is cached, else None;
    with a C compiler, the missing ones are compiled one after the other by one detached
    process (one core for the compiler, the others for the caller's solve; see the module
    docstring)."""
    return sources_compiled_or_later([function_source(fn) for fn in fns], flags)


def sources_compiled_or_later(sources: Sequence[tuple[str, str]], flags: Sequence[str]
                              ) -> list[ca.Function | None]:
    """``compiled_or_later`` for the generated (source, name) pairs of
    ``solvers.jit.function_source``."""
    out: list[ca.Function | None] = [None] * len(sources)
    if not jit_available():
        return out
    missing: list[str] = []
    for i, (source, name) in enumerate(sources):
        path = cached_library(source, flags)
        if path is not None:
            out[i] = load_function(name, path)
            continue
        code = _pending(source, flags)
        if code is not None:
            missing += [str(code), name]
    if missing:
        command = [sys.executable, "-m", "solvers.background_compile", ",".join(flags), *missing]
        env = dict(os.environ)
        root = str(Path(__file__).resolve().parents[1])
        env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH", "")) if p)
        STARTED.append(subprocess.Popen(command, stdin=subprocess.DEVNULL,
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                        start_new_session=True, env=env))
    return out


def cached(sources: Sequence[tuple[str, str]], flags: Sequence[str]
           ) -> list[ca.Function] | None:
    """The compiled Functions of all (source, name) ``sources`` when every library is in the
    disk cache (loaded), else None; never starts a compile."""
    if not jit_available():
        return None
    paths = [cached_library(source, flags) for source, _ in sources]
    if any(path is None for path in paths):
        return None
    return [load_function(name, str(path)) for (_, name), path in zip(sources, paths)]


def _pending(source: str, flags: Sequence[str]) -> Path | None:
    """The source written beside its future library with a marker, or None when another
    compile of it is under way (or the cache folder cannot be written)."""
    lib, _ = library_path(source, flags)
    pending = lib.with_suffix(".pending")
    try:
        if pending.is_file() and time.time() - pending.stat().st_mtime < PENDING_TIMEOUT:
            return None
        lib.parent.mkdir(parents=True, exist_ok=True)
        code = lib.with_suffix(".pending.c")
        code.write_text(source)
        pending.write_text(str(os.getpid()))
        return code
    except OSError:
        return None


def wait(timeout: float | None = None) -> None:
    """Wait for the compile processes this process started (tests, scripts that want the
    cache filled before they exit)."""
    for process in STARTED:
        process.wait(timeout)
    STARTED.clear()


@atexit.register
def _release() -> None:
    """The compiles still running outlive this process on purpose (they finish the cache
    entries): forget them without ``Popen``'s "still running" ResourceWarning."""
    for process in STARTED:
        if process.poll() is None:
            process.returncode = 0


def _main(arguments: Sequence[str]) -> int:
    """``python -m solvers.background_compile FLAGS SOURCE NAME [SOURCE NAME ...]`` (FLAGS
    comma-separated): compile each SOURCE (a file) into the cache, then remove it and its
    marker; 0 when all compiled."""
    flags = tuple(f for f in arguments[0].split(",") if f)
    failed = 0
    for code_name, name in zip(arguments[1::2], arguments[2::2]):
        code = Path(code_name)
        try:
            compile_library(code.read_text(), name, flags)
        except (OSError, ToolboxError):
            failed += 1
        finally:
            for path in (code, code.with_suffix("")):       # x.pending.c, x.pending
                path.unlink(missing_ok=True)
    return int(failed > 0)


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
