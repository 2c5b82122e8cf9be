"""Fast numeric calls of CasADi Functions through ``Function.buffer()``, for the whole toolbox.

A plain ``Function.__call__`` from Python spends ~17 µs converting arguments; a buffer bound
to preallocated numpy arrays evaluates in ~0.2 µs plus the computation itself.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from solvers.errors import DimensionError, InvalidInputError
from solvers.vectorized import VectorizedFunction, is_translated, vectorized_or_none


def _bind(buffer: Any, kind: str, i: int, arr: np.ndarray) -> None:
    """Bind a contiguous float64 array as argument (kind "arg") or result ("res") i."""
    setter: Any = buffer.set_arg if kind == "arg" else buffer.set_res
    view: Any = memoryview(arr)  # type: ignore[arg-type]
    setter(i, view)


def _shaped(flat: np.ndarray, rows: int, cols: int) -> np.ndarray:
    """View of a flat column-major buffer as a vector (rows,) or a matrix (rows, cols)."""
    if cols == 1:
        return flat
    if rows == 1:
        return flat
    return flat.reshape((rows, cols), order="F")


class FastFunction:
    """A CasADi Function bound to preallocated numpy buffers for repeated numeric calls.

    ``ff(*args)`` copies each argument (array-like of the input's size) into its buffer,
    evaluates, and returns the output array (a tuple when the Function has several outputs).

    The returned arrays are **views of the internal buffers: the next call overwrites them**.
    Copy them (``.copy()``) to keep a result. Inputs are not checked beyond numpy's own
    broadcasting rules; use the checked methods of ``SerialChain`` when inputs are untrusted.
    Column outputs come back as (k,) vectors, matrix outputs as (rows, cols) arrays.
    One instance holds one set of buffers: do not call it from several threads at once.

    Attributes:
        function: the wrapped ``casadi.Function``.
        inputs: the input buffers (flat float arrays), writable.
        outputs: the output arrays, as returned.
    """

    def __init__(self, function: ca.Function) -> None:
        for i in range(function.n_in()):
            if not function.sparsity_in(i).is_dense():
                raise InvalidInputError(
                    f"FastFunction: input {function.name_in(i)!r} of {function.name()} must be "
                    "dense")
        self.function = function
        self._buffer, self._eval = function.buffer()
        self.inputs = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        flats = []
        for i in range(function.n_out()):
            sp = function.sparsity_out(i)
            if not sp.is_dense():
                raise InvalidInputError(
                    f"FastFunction: output {function.name_out(i)!r} of {function.name()} must "
                    "be dense")
            flats.append(np.zeros(sp.nnz()))
        for i, arr in enumerate(self.inputs):
            _bind(self._buffer, "arg", i, arr)
        for i, arr in enumerate(flats):
            _bind(self._buffer, "res", i, arr)
        self._flats = flats
        self.outputs = [_shaped(f, function.size1_out(i), function.size2_out(i))
                        for i, f in enumerate(flats)]
        self._single = function.n_out() == 1
        self._n_in = function.n_in()

    def __call__(self, *args: Any) -> Any:
        """Evaluate at numeric ``args``; returns views overwritten by the next call."""
        if len(args) != self._n_in:
            raise DimensionError(f"{self.function.name()}: expected {self._n_in} arguments, "
                                 f"got {len(args)}")
        for dst, src in zip(self.inputs, args):
            dst[:] = src
        self._eval()
        return self.outputs[0] if self._single else tuple(self.outputs)

    def __repr__(self) -> str:
        return f"FastFunction({self.function.name()})"


VECTORIZE_MIN_K = 256
"""Smallest batch for which ``BatchFunction`` evaluates an SX Function with the vectorised
evaluator (``solvers.vectorized``) instead of CasADi's VM: measured on the toolbox's robot
Functions (136 to 5,859 instructions, 2-core Xeon), the evaluator took 0.3x-0.6x the VM's
time at K = 256 and up to 10x more at K = 8 (its ~0.3 µs per instruction is shared by the K
points)."""

VECTORIZE_FIRST_CALL_K = 4096
"""Below this many points a ``BatchFunction`` whose Function is not yet translated makes its
first call on the VM and translates for the second: the translation (6-10 µs per VM
instruction, measured: 60 ms against the VM's 38 ms for a first call of the Panda's RNEA
derivatives at K = 1000) is repaid within one call only from about K = 4000 (the evaluator
saves ~2 ns per instruction and point)."""


def _shaped_batch(flat: np.ndarray, k: int, r: int, c: int) -> np.ndarray:
    """K outputs of shape (r, c) from their column-major nonzeros, point after point: (K,)
    for scalars, (K, r*c) for vectors, (K, r, c) for matrices."""
    if r * c == 1:
        return flat.reshape(k)
    if c == 1 or r == 1:
        return flat.reshape(k, r * c)
    return flat.reshape(k, c, r).transpose(0, 2, 1)


class BatchFunction:
    """A Function evaluated at K points: (K, n) arrays in, (K, ...) out.

    Two engines, the same numbers: for an SX Function (not JIT-compiled) with K >=
    ``VECTORIZE_MIN_K`` points and serial evaluation, the vectorised evaluator of
    ``solvers.vectorized`` (each instruction one numpy ufunc over a chunk of points, 3-8x
    faster than the VM on the robot Functions at K = 10,000; below
    ``VECTORIZE_FIRST_CALL_K`` points the first call of a Function not yet translated runs on
    the VM); otherwise ``Function.map`` bound to buffers (CasADi's VM, or the compiled code of
    a JIT Function). ``vectorize`` True or False forces the choice from the first call (True
    still keeps the VM for a Function the evaluator cannot translate, e.g. one calling
    another Function). A (K, n) C-ordered numpy array has exactly
    the memory layout of the n x K column-major CasADi matrix the mapped Function takes, so
    inputs are bound without transposing. Outputs are fresh arrays: (K, k) for column
    outputs, (K, rows, cols) for matrices, (K,) for scalars (the evaluator's are views of
    Fortran-ordered blocks, the VM's C-ordered; the same values).

    Attributes:
        base: the Function; k: the number of points.
        vectorized: the ``VectorizedFunction`` used, or None while the VM map is.
    """

    def __init__(self, function: ca.Function, k: int, parallelization: str = "serial",
                 threads: int = 2, vectorize: bool | None = None) -> None:
        if vectorize not in (None, True, False):
            raise InvalidInputError(f"vectorize: expected None, True or False, got "
                                    f"{vectorize!r}")
        self.k = k
        self.base = function
        self.vectorized: VectorizedFunction | None = None
        self._deferred = False             # VM for the first call, the evaluator after it
        self._vm_calls = 0
        if vectorize is None and parallelization == "serial" and k >= VECTORIZE_MIN_K:
            self._deferred = k < VECTORIZE_FIRST_CALL_K and not is_translated(function)
            vectorize = not self._deferred
        if vectorize:
            self.vectorized = vectorized_or_none(function)
            if self.vectorized is not None:
                return
        if parallelization == "thread":
            self.mapped = function.map(k, "thread", threads)
        else:
            self.mapped = function.map(k, parallelization)
        self._buffer, self._eval = self.mapped.buffer()

    def __call__(self, *arrays: np.ndarray) -> Any:
        """Evaluate at (K, n_i) arrays, one per input of the base Function."""
        f = self.base
        if self._deferred and self._vm_calls:
            self._deferred = False
            self.vectorized = vectorized_or_none(f)
        if self.vectorized is not None:
            flats = self.vectorized(*arrays)
            res = [_shaped_batch(flat, self.k, f.size1_out(i), f.size2_out(i))
                   for i, flat in enumerate(flats)]
            return res[0] if len(res) == 1 else tuple(res)
        keep = []
        for i, arr in enumerate(arrays):
            a = np.ascontiguousarray(arr, dtype=float)
            keep.append(a)
            _bind(self._buffer, "arg", i, a.reshape(-1))
        outs = []
        for i in range(f.n_out()):
            r, c = f.size1_out(i), f.size2_out(i)
            flat = np.empty(self.k * r * c)
            _bind(self._buffer, "res", i, flat)
            outs.append((flat, r, c))
        self._eval()
        self._vm_calls += 1
        res = [_shaped_batch(flat, self.k, r, c) for flat, r, c in outs]
        del keep
        return res[0] if len(res) == 1 else tuple(res)


class BoundBuffers:
    """A CasADi Function's numeric buffer with numpy arrays bound as its arguments and results:
    the one place the toolbox binds memory to a Function (``FastFunction`` and every engine
    that shares arrays between Functions, e.g. QP data written straight into a QP solver's
    inputs, use it).

    Attributes:
        function: the wrapped ``casadi.Function``.
        args, results: the bound flat float64 arrays (nonzeros, column-major), one per input
            and output; writing ``args`` and calling ``evaluate()`` fills ``results``.
    """

    def __init__(self, function: ca.Function, args: Any = None, results: Any = None) -> None:
        self.function = function
        self._buffer, self._eval = function.buffer()
        self.args = self._arrays(args, [function.nnz_in(i) for i in range(function.n_in())],
                                 "argument")
        self.results = self._arrays(results, [function.nnz_out(i)
                                              for i in range(function.n_out())], "result")
        for i, arr in enumerate(self.args):
            _bind(self._buffer, "arg", i, arr)
        for i, arr in enumerate(self.results):
            _bind(self._buffer, "res", i, arr)

    def _arrays(self, given: Any, sizes: list[int], what: str) -> list[np.ndarray]:
        given = list(given) if given is not None else [None] * len(sizes)
        if len(given) > len(sizes):
            raise DimensionError(f"{self.function.name()}: {len(given)} {what} arrays for "
                                 f"{len(sizes)} {what}s")
        given += [None] * (len(sizes) - len(given))
        out = []
        for i, (arr, size) in enumerate(zip(given, sizes)):
            if arr is None:
                arr = np.zeros(size)
            if not (isinstance(arr, np.ndarray) and arr.dtype == np.float64 and arr.ndim == 1
                    and arr.flags.c_contiguous and arr.size == size):
                raise InvalidInputError(
                    f"{self.function.name()}: {what} {i} must be a contiguous float64 array "
                    f"of {size} nonzeros, got {getattr(arr, 'shape', type(arr).__name__)}")
            out.append(arr)
        return out

    def evaluate(self) -> None:
        """Evaluate the Function on the bound arguments into the bound results."""
        self._eval()

    def stats(self) -> dict[str, Any]:
        """The Function's statistics of the last evaluation (costly: ~30 µs)."""
        return dict(self._buffer.stats())
