"""JIT compilation with the system C compiler, and the on-disk cache of what it compiles.

Every compiled Function of the toolbox goes through here: ``compile_function`` (one Function,
e.g. a chain's dynamics or an MPC step) and ``compile_library`` (a generated C source, e.g. an
NLP solver's functions, see ``solvers.nlp``). A shared library is cached on disk under a key
that hashes the generated C source (which is the serialized expression), the CasADi version,
the compiler and its flags: a second process that builds the same expression loads the library
instead of compiling it.

Cache location: ``OCP_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/ocp-toolbox`` (default
``~/.cache/ocp-toolbox``) on Linux, ``~/Library/Caches/ocp-toolbox`` on macOS,
``%LOCALAPPDATA%\\ocp-toolbox\\Cache`` on Windows. ``clear_cache()`` (or ``ocp cache clear``)
empties it. Entries are written to a temporary file and moved into place with ``os.replace``,
so concurrent processes never read a half-written library; each library is stored with its
SHA-256, and an entry that does not match it is compiled again (with a ``JITCacheWarning``).

The C compiler is ``$CC`` if set, else ``gcc``, ``cc`` or ``clang`` on the PATH. When none is
found, ``jit_available()`` is False and says so once per process (a ``JITUnavailableWarning``).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import casadi as ca

from solvers.errors import InvalidInputError, ToolboxError

CACHE_ENV = "OCP_CACHE_DIR"
"""Environment variable that overrides the cache folder."""

_KEY_VERSION = "ocp-toolbox-jit-1"
_LIB_SUFFIX = {"win32": ".dll", "darwin": ".dylib"}.get(sys.platform, ".so")


class JITUnavailableWarning(UserWarning):
    """No C compiler was found: Functions are evaluated by CasADi's VM."""


class JITCacheWarning(UserWarning):
    """A cache entry was unreadable or corrupt and has been compiled again."""


STATS = {"compiled": 0, "loaded": 0}
"""Counts of this process: libraries compiled (cache misses) and loaded from the cache."""

_JIT_DIR: str | None = None
_COMPILER: list[str | None] = []
_NOTICE_GIVEN = [False]


# ---------------------------------------------------------------------- compiler
def find_compiler() -> str | None:
    """Path of the C compiler (``$CC``, else gcc, cc or clang on the PATH), or None."""
    if not _COMPILER:
        cc = os.environ.get("CC", "").strip()
        found = shutil.which(cc) if cc else None
        for name in ("gcc", "cc", "clang"):
            found = found or shutil.which(name)
        _COMPILER.append(found)
    return _COMPILER[0]


def c_compiler() -> str:
    """Path of the C compiler, or a toolbox error naming what is missing."""
    compiler = find_compiler()
    if compiler is None:
        raise InvalidInputError("jit: no C compiler (gcc, cc or clang, or $CC) found on PATH; "
                                "use jit=False")
    return compiler


def jit_available() -> bool:
    """True when a C compiler is found; otherwise False, with a one-line notice the first time
    (``JITUnavailableWarning``)."""
    if find_compiler() is not None:
        return True
    if not _NOTICE_GIVEN[0]:
        _NOTICE_GIVEN[0] = True
        warnings.warn("ocp-toolbox: no C compiler found (gcc, cc, clang or $CC): JIT is off, "
                      "Functions run in CasADi's virtual machine", JITUnavailableWarning,
                      stacklevel=2)
    return False


def jit_directory() -> str:
    """A private temporary folder for generated sources (with a trailing slash)."""
    global _JIT_DIR
    if _JIT_DIR is None:
        _JIT_DIR = tempfile.mkdtemp(prefix="ocp_toolbox_jit_")
    return _JIT_DIR + "/"


def jit_options(flags: Sequence[str] = ("-O2",)) -> dict[str, Any]:
    """CasADi's own JIT options (system compiler at ``flags``; not cached on disk). The toolbox
    compiles through ``compile_function`` / ``compile_library``, which cache."""
    if isinstance(flags, str) or not isinstance(flags, (list, tuple)) \
            or not all(isinstance(f, str) for f in flags):
        raise InvalidInputError(f"flags: expected a list of compiler flags (str), got "
                                f"{flags!r}")
    return {"jit": True, "compiler": "shell",
            "jit_options": {"flags": [*flags, "-w"], "verbose": False,
                            "compiler": c_compiler(), "directory": jit_directory()}}


# ---------------------------------------------------------------------- cache
def cache_dir() -> Path:
    """The cache folder (see the module docstring); not created here."""
    given = os.environ.get(CACHE_ENV, "").strip()
    if given:
        return Path(given).expanduser()
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches" / "ocp-toolbox"
    if sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA") or str(Path.home() / "AppData" / "Local")
        return Path(base) / "ocp-toolbox" / "Cache"
    base = os.environ.get("XDG_CACHE_HOME", "").strip() or str(Path.home() / ".cache")
    return Path(base) / "ocp-toolbox"


def clear_cache() -> int:
    """Delete every cached library; returns how many entries were removed."""
    shutil.rmtree(cache_dir() / "compilers", ignore_errors=True)
    folder = cache_dir() / "jit"
    if not folder.is_dir():
        return 0
    count = sum(1 for p in folder.rglob(f"*{_LIB_SUFFIX}"))
    shutil.rmtree(folder, ignore_errors=True)
    return count


_IDENTITY: dict[str, str] = {}


def _compiler_identity(compiler: str) -> str:
    """The compiler's path and first ``--version`` line (part of the cache key).

    Running ``--version`` costs 8-18 ms, paid by the first compiled call of every process, so
    the line is remembered on disk (``cache_dir()/compilers``) under the resolved binary's
    path, size and modification time: an upgraded compiler is a new binary and asks again."""
    if compiler not in _IDENTITY:
        _IDENTITY[compiler] = compiler + "|" + _version_line(compiler)
    return _IDENTITY[compiler]


def _version_line(compiler: str) -> str:
    """First line of ``compiler --version``, from the on-disk memo when the binary is unchanged."""
    try:
        real = os.path.realpath(compiler)
        st = os.stat(real)
        stamp = hashlib.sha256(f"{real}|{st.st_size}|{st.st_mtime_ns}".encode()).hexdigest()
    except OSError:
        stamp = ""
    memo = cache_dir() / "compilers" / f"{stamp}.txt" if stamp else None
    if memo is not None and memo.is_file():
        try:
            return memo.read_text().strip()
        except OSError:
            pass
    try:
        out = subprocess.run([compiler, "--version"], capture_output=True, text=True,
                             timeout=30, check=False).stdout
    except (OSError, subprocess.SubprocessError):
        out = ""
    line = (out.splitlines() or [""])[0].strip()
    if memo is not None and line:
        try:
            memo.parent.mkdir(parents=True, exist_ok=True)
            _write_atomic(memo, line.encode())
        except OSError:
            pass
    return line


def cache_key(source: str, flags: Sequence[str], compiler: str | None = None) -> str:
    """SHA-256 key of a C source compiled by ``compiler`` with ``flags`` under this CasADi.
    ``-march=native`` code runs only where it was compiled: the machine enters the key."""
    compiler = compiler or c_compiler()
    h = hashlib.sha256()
    parts = [_KEY_VERSION, str(getattr(ca, "__version__", "")), _compiler_identity(compiler),
             " ".join(flags), sys.platform]
    if any("native" in f for f in flags):
        parts += [platform.node(), platform.machine(), platform.processor()]
    for part in parts:
        h.update(part.encode() + b"\0")
    h.update(source.encode())
    return h.hexdigest()


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _write_atomic(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp_", suffix=path.suffix)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def library_path(source: str, flags: Sequence[str], compiler: str | None = None
                 ) -> tuple[Path, Path]:
    """(the cached library, its SHA-256 file) of ``source`` compiled with ``flags``."""
    key = cache_key(source, flags, compiler or c_compiler())
    folder = cache_dir() / "jit" / key[:2]
    return folder / f"{key}{_LIB_SUFFIX}", folder / f"{key}.sha256"


def _intact(lib: Path, check: Path) -> bool:
    """True when the library ``lib`` matches the SHA-256 stored in ``check``."""
    try:
        return lib.is_file() and check.is_file() and check.read_text().strip() == _digest(lib)
    except OSError:
        return False


def cached_library(source: str, flags: Sequence[str], compiler: str | None = None
                   ) -> str | None:
    """Path of the library of ``source`` with ``flags`` when it is in the disk cache, intact;
    else None (nothing is compiled)."""
    lib, check = library_path(source, flags, compiler)
    return str(lib) if _intact(lib, check) else None


def compile_library(source: str, name: str, flags: Sequence[str] = ("-O1",)) -> str:
    """Path of the shared library compiled from the C ``source`` (cached on disk).

    ``name`` only labels messages. A cached entry whose SHA-256 does not match is compiled again
    with a ``JITCacheWarning``. Raises ``ToolboxError`` when compilation fails."""
    compiler = c_compiler()
    lib, check = library_path(source, flags, compiler)
    folder = lib.parent
    if lib.is_file() and check.is_file():
        if _intact(lib, check):
            STATS["loaded"] += 1
            return str(lib)
        warnings.warn(f"ocp-toolbox: cached library of {name} ({lib}) is corrupt: compiling "
                      "it again", JITCacheWarning, stacklevel=2)
    folder.mkdir(parents=True, exist_ok=True)
    _compile(source, name, flags, compiler, lib)
    _write_atomic(check, _digest(lib).encode())
    STATS["compiled"] += 1
    return str(lib)


class CKernel:
    """A hand-written C ``source`` loaded with ctypes on first use: compiled once by
    ``compile_library`` (cached on disk), its functions typed by ``bind``. ``library()`` is
    None without a C compiler (``find_compiler``) or after a failed compilation, which warns
    once (``warning``: "ocp-toolbox: <what> did not compile (...); using <fallback>"), so
    the caller runs its own fallback."""

    def __init__(self, source: str, name: str, flags: Sequence[str],
                 bind: Callable[[ctypes.CDLL], ctypes.CDLL], warning: type[Warning],
                 what: str, fallback: str) -> None:
        self.source, self.name, self.flags, self.bind = source, name, tuple(flags), bind
        self.warning, self.what, self.fallback = warning, what, fallback
        self.failed = False
        self._lib: ctypes.CDLL | None = None

    def library(self) -> ctypes.CDLL | None:
        """The loaded library, or None (see the class docstring)."""
        if find_compiler() is None or self.failed:
            return None
        if self._lib is None:
            try:
                self._lib = self.bind(ctypes.CDLL(compile_library(self.source, self.name,
                                                                  self.flags)))
            except (ToolboxError, OSError) as exc:
                self.failed = True
                warnings.warn(f"ocp-toolbox: {self.what} did not compile ({exc}); using "
                              f"{self.fallback}", self.warning, stacklevel=4)
                return None
        return self._lib


def address(arr: Any) -> int:
    """Address of a C-contiguous numpy array's data, to pass as a ``ctypes.c_void_p``."""
    return int(arr.__array_interface__["data"][0])


def _compile(source: str, name: str, flags: Sequence[str], compiler: str, lib: Path) -> None:
    """Compile ``source`` into ``lib`` through a temporary file in the same folder."""
    with tempfile.TemporaryDirectory(prefix="ocp_cc_") as work:
        src = Path(work) / "source.c"
        src.write_text(source)
        out = Path(work) / f"out{_LIB_SUFFIX}"
        cmd = [compiler, *flags, "-w", "-fPIC", "-shared", str(src), "-o", str(out)]
        if sys.platform != "win32":
            cmd.append("-lm")
        try:
            done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        except OSError as exc:
            raise ToolboxError(f"JIT compilation of {name} failed: {exc}") from exc
        if done.returncode != 0:
            raise ToolboxError(f"JIT compilation of {name} failed ({' '.join(cmd[:3])} ...): "
                               f"{done.stderr.strip()[-400:]}")
        _write_atomic(lib, out.read_bytes())


# ---------------------------------------------------------------------- Functions
_COMPILED: dict[tuple[str, tuple[str, ...]], ca.Function] = {}
"""Compiled Functions by (serialized expression, flags), shared within the process."""


def compile_function(fn: ca.Function, flags: Sequence[str] = ("-O2",)) -> ca.Function:
    """A compiled copy of the Function ``fn`` (SX or MX), for numeric calls.

    The one JIT wrapper of the toolbox for single Functions: same inputs, outputs and names as
    ``fn`` (its name gains ``_jit``); the library is cached on disk (module docstring) and
    identical expressions share one copy per process. The copy evaluates numbers only (no
    derivatives). Raises ``ToolboxError`` naming the cause when no compiler is found or
    compilation fails."""
    if not isinstance(fn, ca.Function):
        raise InvalidInputError(f"fn: expected a casadi.Function, got {type(fn).__name__}")
    key = (fn.serialize(), tuple(flags))
    hit = _COMPILED.get(key)
    if hit is not None:
        return hit
    source, name = function_source(fn)
    try:
        out = external_function(source, name, flags)
    except InvalidInputError as exc:
        raise ToolboxError(f"JIT compilation of {fn.name()} failed: {exc}") from exc
    _COMPILED[key] = out
    return out


def function_source(fn: ca.Function) -> tuple[str, str]:
    """(the generated C source, the compiled Function's name: ``fn``'s + ``_jit``) of the
    Function ``fn``, as ``compile_function`` compiles it."""
    name = fn.name() + "_jit"
    ins: Any = fn.sx_in() if fn.is_a("SXFunction") else fn.mx_in()
    renamed = ca.Function(name, ins, fn.call(ins), fn.name_in(), fn.name_out())
    cg = ca.CodeGenerator(name, {"with_header": False})
    cg.add(renamed)
    return cg.dump(), name


def external_function(source: str, name: str, flags: Sequence[str] = ("-O1",)) -> ca.Function:
    """The Function ``name`` of the C ``source`` (CasADi's external-function interface),
    compiled by ``compile_library`` (cached on disk) and loaded with ``casadi.external``.
    Raises ``ToolboxError`` when compilation or loading fails."""
    return load_function(name, compile_library(source, name, flags))


def load_function(name: str, path: str) -> ca.Function:
    """The Function ``name`` of the shared library ``path``."""
    try:
        return ca.external(name, path)
    except RuntimeError as exc:
        raise ToolboxError(f"could not load the compiled {name} from {path}: {exc}") from exc
