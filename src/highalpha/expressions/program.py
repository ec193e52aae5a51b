"""Compiled expressions with the tables they look up, in two flat arrays; the builder API.

A :class:`Program` is a :class:`~highalpha.tables.TableSet` extended with expression sections:
its int array starts with the table header (:data:`~highalpha.tables.packed.TABLE_HEADER_SIZE`
ints), then the program header (``P_*``), so the compiled table lookup reads a program as it
reads a bare table set. Sections (int64 unless noted): the operation and the operand of every
instruction, the first and one-past-last instruction of every expression, and (float64) the
constants. A structure that embeds a program (a DAVE-ML model's plan) reserves
:data:`PROGRAM_HEADER_END` header ints and writes its own header after them.

:class:`ProgramBuilder` is the one way to make programs: a front end (the build-up's text,
:mod:`highalpha.expressions.text`; DAVE-ML's MathML, :mod:`highalpha.daveml.compiled`) emits each
expression as pushes and operations between :meth:`~ProgramBuilder.begin` and
:meth:`~ProgramBuilder.end`, and the builder tracks the stack depth the evaluator needs.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from highalpha.expressions.opcodes import (
    ARITY,
    FIRST_COMPARISON,
    JUMP,
    JUMP_IF_FALSE,
    LAST_COMPARISON,
    LOOKUP,
    NAMES,
    PUSH_CONSTANT,
    PUSH_VARIABLE,
    SNAP_CEILING,
    SNAP_DISCRETE,
    SNAP_FLOOR,
)
from highalpha.tables import FlatArrays, TablePacker
from highalpha.tables.packed import TABLE_HEADER_SIZE

__all__ = [
    "PROGRAM_HEADER_END",
    "Program",
    "ProgramBuilder",
    "stack_size",
]

# Program header, after the table header.
P_N_EXPRESSIONS = TABLE_HEADER_SIZE
P_STACK_SIZE = TABLE_HEADER_SIZE + 1
P_OPERATIONS = TABLE_HEADER_SIZE + 2
P_OPERANDS = TABLE_HEADER_SIZE + 3
P_STARTS = TABLE_HEADER_SIZE + 4
P_STOPS = TABLE_HEADER_SIZE + 5
P_CONSTANTS = TABLE_HEADER_SIZE + 6  # float offset
P_N_CONSTANTS = TABLE_HEADER_SIZE + 7
#: First header int after the table and program headers (for structures that embed a program).
PROGRAM_HEADER_END = TABLE_HEADER_SIZE + 8


def stack_size(ints: NDArray[np.int64]) -> int:
    """Deepest stack the expressions of a program (or a structure embedding one) need."""
    return int(ints[P_STACK_SIZE])


class Program(NamedTuple):
    """Expressions and their tables in flat arrays (see the module docstring)."""

    ints: NDArray[np.int64]
    floats: NDArray[np.float64]

    @property
    def n_expressions(self) -> int:
        """Number of compiled expressions."""
        return int(self.ints[P_N_EXPRESSIONS])

    def code(self) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray]:
        """(operations, operands, starts, stops) as views of the int array."""
        n_code = int(self.ints[P_OPERANDS] - self.ints[P_OPERATIONS])
        n = self.n_expressions

        def section(slot: int, size: int) -> NDArray[np.int64]:
            return self.ints[self.ints[slot] : self.ints[slot] + size]

        return (
            section(P_OPERATIONS, n_code),
            section(P_OPERANDS, n_code),
            section(P_STARTS, n),
            section(P_STOPS, n),
        )

    def constants(self) -> NDArray[np.float64]:
        """The constants, as a view of the float array."""
        start = int(self.ints[P_CONSTANTS])
        return self.floats[start : start + int(self.ints[P_N_CONSTANTS])]


class ProgramBuilder:
    """Emits expressions for the evaluator, tracking the stack depth each needs.

    Parameters
    ----------
    tables
        The tables ``LOOKUP`` refers to (by index) and the breakpoint sets ``SNAP_*`` refer to;
        a new, empty packer when omitted.
    """

    def __init__(self, tables: TablePacker | None = None) -> None:
        self.tables = tables if tables is not None else TablePacker()
        self.operations: list[int] = []
        self.operands: list[int] = []
        self.constants: list[float] = []
        self._constant_index: dict[float, int] = {}
        self.starts: list[int] = []
        self.stops: list[int] = []
        self.max_depth = 0
        self._depth = 0
        self._start: int | None = None

    @property
    def n_expressions(self) -> int:
        """Expressions compiled so far (the index the next one gets)."""
        return len(self.starts)

    # -- expressions -----------------------------------------------------------------------
    def begin(self) -> None:
        """Start an expression."""
        if self._start is not None:
            raise RuntimeError("ProgramBuilder.begin inside an expression")
        self._start = len(self.operations)
        self._depth = 0

    def end(self) -> int:
        """Finish the expression (it must leave one value); returns its index."""
        if self._start is None or self._depth != 1:
            raise RuntimeError(f"an expression must leave one value, it leaves {self._depth}")
        self.starts.append(self._start)
        self.stops.append(len(self.operations))
        self._start = None
        return len(self.starts) - 1

    def abort(self) -> None:
        """Drop the expression begun (after an error in a front end)."""
        if self._start is not None:
            del self.operations[self._start :]
            del self.operands[self._start :]
            self._start = None

    # -- instructions ----------------------------------------------------------------------
    def _emit(self, operation: int, operand: int, pops: int) -> int:
        if self._start is None:
            raise RuntimeError("ProgramBuilder: instruction outside begin/end")
        self.operations.append(operation)
        self.operands.append(operand)
        self._depth -= pops
        if self._depth < 0:
            raise RuntimeError(f"{NAMES[operation]}: not enough values on the stack")
        return len(self.operations) - 1

    def _push(self) -> None:
        self._depth += 1
        self.max_depth = max(self.max_depth, self._depth)

    def variable(self, slot: int) -> None:
        """Push the variable in ``slot`` of the value vector."""
        self._emit(PUSH_VARIABLE, slot, 0)
        self._push()

    def constant(self, value: float) -> None:
        """Push a constant (equal constants share one entry; each NaN has its own)."""
        key = float(value)
        if key == key and key in self._constant_index:
            index = self._constant_index[key]
        else:
            self.constants.append(key)
            index = len(self.constants) - 1
            if key == key:
                self._constant_index[key] = index
        self._emit(PUSH_CONSTANT, index, 0)
        self._push()

    def operation(self, operation: int, count: int | None = None) -> None:
        """Apply an operation to the values on top of the stack.

        ``count`` is the number of arguments of a comparison (the chain ``a0 op a1 op ...``);
        other operations take their fixed arity (:data:`~highalpha.expressions.opcodes.ARITY`).
        """
        if FIRST_COMPARISON <= operation <= LAST_COMPARISON:
            if count is None or count < 2:
                raise ValueError(f"{NAMES[operation]} needs a count of at least 2 arguments")
            self._emit(operation, count, count)
        else:
            if operation not in ARITY or operation in (PUSH_VARIABLE, PUSH_CONSTANT):
                raise ValueError(f"operation {operation} is not an arithmetic operation")
            if operation in (JUMP, JUMP_IF_FALSE, LOOKUP) or operation >= SNAP_FLOOR:
                raise ValueError(f"{NAMES[operation]} has its own builder method")
            self._emit(operation, 0, ARITY[operation])
        self._push()

    def lookup(self, table: int) -> None:
        """Look up table ``table`` of :attr:`tables` at the top ``ndim`` values."""
        self._emit(LOOKUP, table, self.tables.ndim(table))
        self._push()

    def snap(self, mode: int, bp_set: int) -> None:
        """Move the top value onto breakpoint set ``bp_set`` (``SNAP_FLOOR`` / ``_CEILING`` /
        ``_DISCRETE``)."""
        if mode not in (SNAP_FLOOR, SNAP_CEILING, SNAP_DISCRETE):
            raise ValueError(f"snap mode {mode} is not a SNAP_* code")
        self._emit(mode, bp_set, 1)
        self._push()

    def branch_if_false(self) -> int:
        """Pop a truth value; jump to the label's :meth:`land` point if false. Returns the label."""
        return self._emit(JUMP_IF_FALSE, -1, 1)

    def jump(self) -> int:
        """Jump to the label's :meth:`land` point, leaving the value on top for it.

        The value counts as popped: the code that follows (the next piece of a conditional)
        starts at the depth before it, and the last piece (the ``otherwise``, not followed by a
        jump) leaves the one value all pieces leave.
        """
        return self._emit(JUMP, -1, 1)

    def land(self, label: int) -> None:
        """Make the jump ``label`` go to the next instruction."""
        self.operands[label] = len(self.operations)

    # -- packing ---------------------------------------------------------------------------
    def write(self, flat: FlatArrays) -> None:
        """Write the tables, then the program header and sections."""
        if self._start is not None:
            raise RuntimeError("ProgramBuilder.write inside an expression")
        self.tables.write(flat)
        flat.set(P_N_EXPRESSIONS, len(self.starts))
        flat.set(P_STACK_SIZE, max(self.max_depth, 1))
        flat.int_section(P_OPERATIONS, self.operations)
        flat.int_section(P_OPERANDS, self.operands)
        flat.int_section(P_STARTS, self.starts)
        flat.int_section(P_STOPS, self.stops)
        flat.set(P_N_CONSTANTS, len(self.constants))
        flat.float_section(P_CONSTANTS, self.constants)

    def pack(self) -> Program:
        """The expressions and tables as a :class:`Program`."""
        flat = FlatArrays(PROGRAM_HEADER_END)
        self.write(flat)
        return Program(*flat.finish())
