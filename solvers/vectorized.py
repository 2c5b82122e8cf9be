"""Vectorised evaluation of an SX Function over a batch of K points, without a C compiler.

CasADi's SX virtual machine runs a Function's algorithm one instruction at a time, one point
at a time: about 2-4 ns per instruction and point on the toolbox's benchmark machine, which is
what ``Function.map`` costs over a batch when no JIT compiler is used. ``VectorizedFunction``
reads the same algorithm (``Function.instruction_id``/``_input``/``_output``/``_constant``)
once and turns it into a list of numpy ufunc calls bound to rows holding a chunk of C points
(in-place, the result row passed as ``out``), so one instruction costs one ufunc call
(~0.3-0.4 µs) shared by the C points plus ~0.3-1 ns per point. (A generated Python function
with one line per instruction ran no faster than this list and took Python's compiler
0.15 s for the Panda's RNEA derivatives.)

The translation keeps CasADi's arithmetic: every instruction becomes the numpy ufunc of the
same IEEE operation (add, multiply, sqrt, sin, ... are correctly rounded or the same libm
routine), in the VM's order, so results agree with the VM to rounding (bit for bit for the
toolbox's robot models: their algorithms use only + - * / sqrt sin cos). An algorithm with an
instruction not in the table (a call to another Function, an interpolant, ...) is refused by
``vectorizable``; ``solvers.buffers.BatchFunction`` then keeps the VM.

Layout per chunk: inputs, constants, registers and outputs are rows of four (rows, C) float
arrays; registers are allocated from the values' lifetimes (freed after their last use, the
most recently freed first, as CasADi reuses its work vector), an output value is computed
straight into its output row.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from solvers.errors import DimensionError, InvalidInputError

__all__ = ["SUPPORTED_OPCODES", "VectorizedFunction", "default_chunk", "is_translated",
           "vectorizable", "vectorized_or_none"]

# opcode -> (number of operands, numpy ufunc name); the ufunc computes the same IEEE
# operation as CasADi's casadi_math for float64 (comparisons and logic write 1.0 / 0.0).
_UFUNCS: dict[int, tuple[int, str]] = {}
for _name, _arity, _ufunc in (
        ("ADD", 2, "add"), ("SUB", 2, "subtract"), ("MUL", 2, "multiply"),
        ("DIV", 2, "divide"), ("POW", 2, "power"), ("CONSTPOW", 2, "power"),
        ("FMIN", 2, "fmin"), ("FMAX", 2, "fmax"), ("ATAN2", 2, "arctan2"),
        ("HYPOT", 2, "hypot"), ("COPYSIGN", 2, "copysign"), ("FMOD", 2, "fmod"),
        ("LT", 2, "less"), ("LE", 2, "less_equal"), ("EQ", 2, "equal"),
        ("NE", 2, "not_equal"), ("AND", 2, "logical_and"), ("OR", 2, "logical_or"),
        ("NEG", 1, "negative"), ("EXP", 1, "exp"), ("LOG", 1, "log"), ("SQRT", 1, "sqrt"),
        ("SIN", 1, "sin"), ("COS", 1, "cos"), ("TAN", 1, "tan"), ("ASIN", 1, "arcsin"),
        ("ACOS", 1, "arccos"), ("ATAN", 1, "arctan"), ("FLOOR", 1, "floor"),
        ("CEIL", 1, "ceil"), ("FABS", 1, "fabs"), ("SIGN", 1, "sign"), ("SINH", 1, "sinh"),
        ("COSH", 1, "cosh"), ("TANH", 1, "tanh"), ("ASINH", 1, "arcsinh"),
        ("ACOSH", 1, "arccosh"), ("ATANH", 1, "arctanh"), ("EXPM1", 1, "expm1"),
        ("LOG1P", 1, "log1p"), ("NOT", 1, "logical_not")):
    if hasattr(ca, f"OP_{_name}"):
        _UFUNCS[getattr(ca, f"OP_{_name}")] = (_arity, _ufunc)

# opcodes written with another ufunc call: x*x, x+x (= 2x exactly), 1/x, "x ? y : 0"
_SPECIAL = {ca.OP_SQ: 1, ca.OP_TWICE: 1, ca.OP_INV: 1, ca.OP_IF_ELSE_ZERO: 2}
_STRUCTURAL = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST}

SUPPORTED_OPCODES: frozenset[int] = frozenset(_UFUNCS) | frozenset(_SPECIAL) | frozenset(
    _STRUCTURAL)
"""The CasADi opcodes (``casadi.OP_*``) the evaluator translates."""


def _if_else_zero(cond: np.ndarray, value: np.ndarray, out: np.ndarray) -> None:
    """out = value where cond != 0, else 0 (CasADi's OP_IF_ELSE_ZERO); out may alias."""
    mask = cond != 0
    np.copyto(out, value, where=mask)
    np.copyto(out, 0.0, where=~mask)


def vectorizable(function: ca.Function) -> bool:
    """True when ``function`` is an SX Function with dense inputs and outputs whose every
    instruction the evaluator translates (anything else keeps CasADi's VM)."""
    if not function.is_a("SXFunction"):
        return False
    if function.n_in() == 0 or function.n_out() == 0:
        return False
    for i in range(function.n_in()):
        if not function.sparsity_in(i).is_dense():
            return False
    for i in range(function.n_out()):
        if not function.sparsity_out(i).is_dense():
            return False
    try:
        ids = [function.instruction_id(i) for i in range(function.n_instructions())]
    except RuntimeError:                      # no algorithm to read
        return False
    return all(op in SUPPORTED_OPCODES for op in ids)


_Ref = tuple[str, int]
"""A row of a chunk's buffers: ("x", input nonzero), ("k", constant), ("w", register) or
("y", output nonzero)."""


@dataclass
class _Program:
    """The translated algorithm: the calls in order, each (callable, rows it reads and the
    row it writes, last), and the sizes of the four row tables."""
    calls: list[tuple[Callable[..., Any], tuple[_Ref, ...]]]
    n_inputs: int                    # input rows (all nonzeros of all inputs)
    constants: list[float]           # one row per distinct constant
    n_registers: int
    n_outputs: int                   # output rows (all nonzeros of all outputs)
    constant_outputs: list[tuple[int, int]]   # (output row, constant row) filled once


class _Translator:
    """One pass over the algorithm: values (SSA), lifetimes, registers, calls."""

    def __init__(self, function: ca.Function) -> None:
        self.fn = function
        self.in_offsets = np.cumsum([0] + [function.nnz_in(i)
                                           for i in range(function.n_in())])
        self.out_offsets = np.cumsum([0] + [function.nnz_out(i)
                                            for i in range(function.n_out())])
        self.instructions = self._read()
        self.constants: list[float] = []
        self._const_rows: dict[str, int] = {}

    def _read(self) -> list[tuple[int, list[int], list[int], float]]:
        fn = self.fn
        out = []
        for i in range(fn.n_instructions()):
            op = fn.instruction_id(i)
            const = fn.instruction_constant(i) if op == ca.OP_CONST else 0.0
            out.append((op, list(fn.instruction_input(i)), list(fn.instruction_output(i)),
                        float(const)))
        return out

    def constant(self, value: float) -> _Ref:
        """The row of constant ``value`` (one per distinct bit pattern)."""
        key = float(value).hex()
        if key not in self._const_rows:
            self._const_rows[key] = len(self.constants)
            self.constants.append(float(value))
        return ("k", self._const_rows[key])

    def values(self) -> tuple[list[tuple], list[int], dict[int, list[int]]]:
        """SSA form: per instruction (op, operand value ids, result value id); the last use of
        each value (instruction index, -1 if unused) and each value's output rows."""
        slot: dict[int, int] = {}
        steps: list[tuple] = []
        last: list[int] = []
        outputs: dict[int, list[int]] = {}
        self.homes: list[_Ref | None] = []        # inputs and constants have theirs already
        for i, (op, ins, outs, const) in enumerate(self.instructions):
            if op == ca.OP_OUTPUT:
                v = slot[ins[0]]
                outputs.setdefault(v, []).append(int(self.out_offsets[outs[0]]) + outs[1])
                last[v] = max(last[v], i)
                steps.append((op, [v], -1))
                continue
            operands: list[int] = []
            home: _Ref | None = None
            if op == ca.OP_INPUT:
                home = ("x", int(self.in_offsets[ins[0]]) + ins[1])
            elif op == ca.OP_CONST:
                home = self.constant(const)
            else:
                operands = [slot[s] for s in ins]
            for v in operands:
                last[v] = i
            slot[outs[0]] = len(self.homes)
            steps.append((op, operands, len(self.homes)))
            self.homes.append(home)
            last.append(-1)
        return steps, last, outputs

    def translate(self) -> _Program:
        """The calls with their rows: registers taken from a free list (the most recently
        freed first) after the operands' last use, output values written in place."""
        steps, last, outputs = self.values()
        home = self.homes
        free: list[int] = []
        n_registers = 0
        calls: list[tuple[Callable[..., Any], tuple[_Ref, ...]]] = []
        written: set[int] = set()
        constant_outputs: list[tuple[int, int]] = []
        for i, (op, operands, result) in enumerate(steps):
            if op == ca.OP_OUTPUT:
                for row in outputs[operands[0]]:
                    if row in written:
                        continue
                    written.add(row)
                    src = home[operands[0]]
                    assert src is not None
                    if src[0] == "k":                   # filled once with the buffers
                        constant_outputs.append((row, src[1]))
                    else:                               # an input, or a second output row
                        calls.append((np.copyto, (("y", row), src)))
                continue
            if op in (ca.OP_INPUT, ca.OP_CONST):
                continue
            for v in set(operands):
                ref = home[v]
                if last[v] == i and ref is not None and ref[0] == "w":
                    free.append(ref[1])
            if last[result] < 0 and result not in outputs:
                continue                                  # dead value
            if result in outputs:
                home[result] = ("y", outputs[result][0])
                written.add(outputs[result][0])
            else:
                if not free:
                    free.append(n_registers)
                    n_registers += 1
                home[result] = ("w", free.pop())
            args = [home[v] for v in operands]
            calls.append(self._call(op, args, home[result]))      # type: ignore[arg-type]
        return _Program(calls, int(self.in_offsets[-1]), self.constants, n_registers,
                        int(self.out_offsets[-1]), constant_outputs)

    def _call(self, op: int, args: list[_Ref], out: Any) -> tuple[Callable[..., Any],
                                                              tuple[_Ref, ...]]:
        if op in _UFUNCS:
            return getattr(np, _UFUNCS[op][1]), (*args, out)
        a = args[0]
        if op == ca.OP_SQ:
            return np.multiply, (a, a, out)
        if op == ca.OP_TWICE:
            return np.add, (a, a, out)
        if op == ca.OP_INV:
            return np.divide, (self.constant(1.0), a, out)
        if op == ca.OP_IF_ELSE_ZERO:
            return _if_else_zero, (a, args[1], out)
        raise InvalidInputError(f"vectorized: opcode {op} is not supported")


class VectorizedFunction:
    """An SX Function evaluated over K points by numpy ufuncs, chunk by chunk.

    ``vf(*arrays)``: one (K, nnz_in_i) float array per input (time-major: row k is point k),
    returns a list of (K, nnz_out_j) arrays, each row the output's nonzeros in CasADi's
    column-major order. The results are transposed views of one fresh (nnz_out, K) block
    (Fortran-ordered): a chunk's output rows are copied into it block-wise, 0.19 µs per
    point for the floating Solo12's 324-entry M against 0.45-0.53 µs for a transposing copy
    into C order. Raises ``InvalidInputError`` for a Function ``vectorizable`` refuses.

    Attributes:
        function: the wrapped SX Function.
        chunk: points per chunk C (rows of length C stay in the cache).
        n_registers: work rows the translated algorithm needs.
        n_calls: ufunc calls per chunk (the Python-level instruction count).
    """

    def __init__(self, function: ca.Function, chunk: int | None = None) -> None:
        entry = _translated(function)
        if entry is None:
            raise InvalidInputError(
                f"vectorized: {function.name()} is not an SX Function with dense inputs and "
                "outputs made of supported instructions")
        self.function = function
        program = self._program = entry
        self.n_registers = program.n_registers
        self.n_calls = len(program.calls)
        rows = program.n_inputs + len(program.constants) + program.n_registers
        self.chunk = int(chunk) if chunk is not None else default_chunk(rows)
        if self.chunk < 1:
            raise InvalidInputError(f"vectorized: chunk must be >= 1, got {chunk}")
        self._in_sizes = [function.nnz_in(i) for i in range(function.n_in())]
        self._out_sizes = [function.nnz_out(i) for i in range(function.n_out())]
        self._kernels: dict[int, tuple[list[tuple[Callable[..., Any], tuple[np.ndarray, ...]]],
                                       np.ndarray, np.ndarray]] = {}

    def _kernel(self, c: int) -> tuple[list[tuple[Callable[..., Any], tuple[np.ndarray, ...]]],
                                       np.ndarray, np.ndarray]:
        """The calls bound to the rows of chunks of c points, with the input and output
        buffers (cached for the last few chunk lengths)."""
        hit = self._kernels.get(c)
        if hit is not None:
            return hit
        p = self._program
        x = np.zeros((max(p.n_inputs, 1), c))
        k = np.empty((max(len(p.constants), 1), c))
        for j, value in enumerate(p.constants):
            k[j].fill(value)
        w = np.zeros((max(p.n_registers, 1), c))
        y = np.zeros((max(p.n_outputs, 1), c))
        for row, const in p.constant_outputs:
            y[row] = k[const]
        rows = {"x": list(x), "k": list(k), "w": list(w), "y": list(y)}
        bound = [(f, tuple(rows[letter][i] for letter, i in refs)) for f, refs in p.calls]
        entry = (bound, x, y)
        if len(self._kernels) >= 4:
            self._kernels.clear()
        self._kernels[c] = entry
        return entry

    def __call__(self, *arrays: np.ndarray) -> list[np.ndarray]:
        """Evaluate at (K, nnz_in_i) arrays, one per input; (K, nnz_out_j) arrays out."""
        if len(arrays) != len(self._in_sizes):
            raise DimensionError(f"vectorized {self.function.name()}: expected "
                                 f"{len(self._in_sizes)} arrays, got {len(arrays)}")
        given = [np.asarray(a, dtype=float) for a in arrays]
        k = given[0].shape[0] if given and given[0].ndim else 1
        ins = []
        for a, size in zip(given, self._in_sizes):
            if a.ndim not in (1, 2) or a.shape[0] != k or a.size != k * size:
                raise DimensionError(f"vectorized {self.function.name()}: expected ({k}, "
                                     f"{size}) arrays, got {a.shape}")
            ins.append(a.reshape(k, size))
        block = np.empty((sum(self._out_sizes), k))    # output nonzeros x points
        step = self.chunk
        n_chunks = -(-k // step) if k else 0
        if n_chunks:
            step = -(-k // n_chunks)                   # equal chunks
        for start in range(0, k, step):
            stop = min(k, start + step)
            kernel, x, y = self._kernel(stop - start)
            row = 0
            for a, size in zip(ins, self._in_sizes):
                x[row:row + size] = a[start:stop].T
                row += size
            with np.errstate(all="ignore"):        # inf and NaN, silently, as the VM
                for f, rows in kernel:
                    f(*rows)
            block[:, start:stop] = y[:block.shape[0]]
        offsets = np.cumsum([0] + self._out_sizes)
        return [block[a:b].T for a, b in zip(offsets[:-1], offsets[1:])]

    def __repr__(self) -> str:
        return (f"VectorizedFunction({self.function.name()}, chunk={self.chunk}, "
                f"calls={self.n_calls}, registers={self.n_registers})")


def default_chunk(rows: int, budget_bytes: int = 8 << 20) -> int:
    """Points per chunk C so that the ``rows`` float64 rows of a chunk take about
    ``budget_bytes``, a multiple of 64 between 512 and 2048. Measured on the Panda's
    Functions (2-core Xeon, 2 MiB L2 per core): 2-5x faster per point from C = 256 to
    C = 1024-3072, the ufunc call (~0.3 µs) being shared by more points, flat beyond."""
    c = budget_bytes // (8 * max(rows, 1))
    return int(min(2048, max(512, c // 64 * 64)))


_CACHE: dict[int, tuple[ca.Function, _Program | None]] = {}
_CACHE_SIZE = 64


def _translated(function: ca.Function) -> _Program | None:
    """The translated program of ``function``, or None when ``vectorizable`` refuses it;
    cached per Function (translating the Panda's RNEA derivatives takes ~0.07 s). The cache
    holds the Function itself, so its key (the address of CasADi's shared node,
    ``hash(function)``) cannot be taken by another Function while the entry lives."""
    key = hash(function)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit[1]
    program = _Translator(function).translate() if vectorizable(function) else None
    if len(_CACHE) >= _CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = (function, program)
    return program


def is_translated(function: ca.Function) -> bool:
    """True when ``function``'s translation (or refusal) is cached: a ``VectorizedFunction``
    of it costs no translation."""
    return hash(function) in _CACHE


def vectorized_or_none(function: ca.Function,
                       chunk: int | None = None) -> VectorizedFunction | None:
    """A ``VectorizedFunction`` of ``function``, or None when ``vectorizable`` refuses it
    (the caller keeps CasADi's VM); the translation is cached per Function."""
    if _translated(function) is None:
        return None
    return VectorizedFunction(function, chunk)
