"""The one compiled expression evaluator: a stack machine for one point, three-address code for a
block of points (numba).

Both forms apply the operations of :mod:`highalpha.expressions.opcodes` with the same formulas
(the scalar functions :func:`unary`, :func:`binary`, :func:`compare`; the frequent arithmetic
written out as the same IEEE operation) and table lookups through
:func:`highalpha.tables.lookup.lookup`, so a point gives the same value to the bit whichever form
evaluates it.

- :func:`run_stack` evaluates one expression of a :class:`~highalpha.expressions.Program` on a
  value vector. It is inlined into its callers; :func:`evaluate_expression` is the same as a
  plain call (one compiled copy for every caller that does not need it inline), and
  :func:`evaluate` answers a bare variable or constant without the call.
- :func:`run_block` runs block code (:mod:`highalpha.expressions.block`) over the columns of a
  work array: for many columns each instruction is one loop over them; for a few, one pass over
  the instructions per column.

Scratch (:func:`make_evaluator_scratch`): a float array holding the lookup scratch
(:data:`~highalpha.tables.lookup.LOOKUP_SCRATCH_SIZE` entries) and then the stack, and the int
lookup scratch; the evaluator allocates nothing.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from highalpha.expressions.opcodes import (
    ABS,
    ACOS,
    ACOSH,
    ADD,
    AND,
    ASIN,
    ASINH,
    ATAN,
    ATAN2,
    CEIL,
    CLIP,
    COS,
    COSD,
    COSH,
    COT,
    CSC,
    DIVIDE,
    EQ,
    EXP,
    FLOOR,
    GEQ,
    GT,
    JUMP,
    JUMP_IF_FALSE,
    LAST_BINARY,
    LAST_COMPARISON,
    LAST_UNARY,
    LEQ,
    LN,
    LOG10,
    LOG_BASE,
    LOOKUP,
    LT,
    MAX,
    MIN,
    MULTIPLY,
    NEGATE,
    NOT,
    OR,
    POWER,
    PUSH_CONSTANT,
    PUSH_VARIABLE,
    QUOTIENT,
    REM,
    ROOT,
    SEC,
    SGN,
    SIN,
    SIND,
    SINH,
    SNAP_FLOOR,
    SQRT,
    SUBTRACT,
    TAN,
    TANH,
    TRUTH,
)
from highalpha.expressions.program import (
    P_CONSTANTS,
    P_OPERANDS,
    P_OPERATIONS,
    P_STARTS,
    P_STOPS,
    stack_size,
)
from highalpha.tables.lookup import (
    LOOKUP_SCRATCH_SIZE,
    STATUS_OUTSIDE,
    lookup,
    set_length,
    set_start,
    snap,
    table_ndim,
)

__all__ = [
    "BLOCK_COPY",
    "STACK_BASE",
    "binary",
    "compare",
    "evaluate",
    "evaluate_expression",
    "make_evaluator_scratch",
    "program_scratch",
    "run_block",
    "run_code",
    "run_stack",
    "truth",
    "unary",
]

#: Where the stack starts in the float scratch (after the lookup scratch).
STACK_BASE = LOOKUP_SCRATCH_SIZE
#: Block-code operation copying a row (a bare variable whose value must land in another row).
BLOCK_COPY = -1
# Columns of a block-code row.
CODE_OP, CODE_TO, CODE_A, CODE_B, CODE_C = 0, 1, 2, 3, 4
#: Below this many columns block code runs column by column.
FEW_COLUMNS = 4


@numba.njit(cache=True)
def make_evaluator_scratch(stack_size):
    """(floats: lookup scratch then a stack of ``stack_size``; ints: lookup scratch)."""
    return np.zeros(STACK_BASE + stack_size), np.zeros(LOOKUP_SCRATCH_SIZE, np.int64)


def program_scratch(ints: NDArray[np.int64]) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """:func:`make_evaluator_scratch` for the stack a program (or a structure embedding one)
    needs, from Python."""
    return (
        np.zeros(STACK_BASE + stack_size(ints)),
        np.zeros(LOOKUP_SCRATCH_SIZE, np.int64),
    )


# --------------------------------------------------------------------------- scalar semantics
@numba.njit(cache=True, inline="always", error_model="numpy")
def truth(x):
    """Non-zero and not NaN."""
    return x != 0.0 and x == x


@numba.njit(cache=True, inline="always", error_model="numpy")
def unary(op, x):
    """A one-argument operation (``ABS .. ATANH`` and ``NEGATE``)."""
    if op == ABS:
        return abs(x)
    if op == SGN:
        return (1.0 if x >= 0.0 else -1.0) if x == x else x
    if op == NEGATE:
        return -x
    if op == SQRT:
        # numpy takes x ** 0.5 as sqrt (NaN for -inf, where C's pow gives +inf).
        return np.sqrt(x)
    if op == SIN:
        return np.sin(x)
    if op == COS:
        return np.cos(x)
    if op == TAN:
        return np.tan(x)
    if op == SIND:
        return np.sin(np.deg2rad(x))
    if op == COSD:
        return np.cos(np.deg2rad(x))
    if op == ASIN:
        return np.arcsin(x)
    if op == ACOS:
        return np.arccos(x)
    if op == ATAN:
        return np.arctan(x)
    if op == EXP:
        return np.exp(x)
    if op == LN:
        return np.log(x)
    if op == LOG10:
        return np.log10(x)
    if op == FLOOR:
        return np.floor(x)
    if op == CEIL:
        return np.ceil(x)
    if op == NOT:
        return 0.0 if truth(x) else 1.0
    if op == TRUTH:
        return 1.0 if truth(x) else 0.0
    if op == SEC:
        return 1.0 / np.cos(x)
    if op == CSC:
        return 1.0 / np.sin(x)
    if op == COT:
        return 1.0 / np.tan(x)
    if op == SINH:
        return np.sinh(x)
    if op == COSH:
        return np.cosh(x)
    if op == TANH:
        return np.tanh(x)
    if op == ASINH:
        return np.arcsinh(x)
    if op == ACOSH:
        return np.arccosh(x)
    return np.arctanh(x)  # ATANH


@numba.njit(cache=True, inline="always", error_model="numpy")
def binary(op, a, b):
    """A two-argument operation (arithmetic, ``POWER .. XOR``)."""
    if op == ADD:
        return a + b
    if op == MULTIPLY:
        return a * b
    if op == SUBTRACT:
        return a - b
    if op == DIVIDE:
        return a / b
    if op == POWER:
        return a**b
    if op == MIN:
        if a != a or b != b:
            return np.nan
        return a if a <= b else b
    if op == MAX:
        if a != a or b != b:
            return np.nan
        return a if a >= b else b
    if op == ATAN2:
        return np.arctan2(a, b)
    if op == ROOT:
        # Odd integer degree (numpy.mod, the floor remainder): the real root of a negative x.
        if b - 2.0 * np.floor(0.5 * b) == 1.0 and np.trunc(b) == b:
            return np.sign(a) * abs(a) ** (1.0 / b)
        if b == 2.0:
            return np.sqrt(a)
        return a ** (1.0 / b)
    if op == LOG_BASE:
        return np.log(a) / np.log(b)
    if op == QUOTIENT:
        return np.trunc(a / b)
    if op == REM:
        return np.fmod(a, b)
    if op == AND:
        return 1.0 if truth(a) and truth(b) else 0.0
    if op == OR:
        return 1.0 if truth(a) or truth(b) else 0.0
    return 1.0 if truth(a) != truth(b) else 0.0  # XOR


@numba.njit(cache=True, inline="always", error_model="numpy")
def compare(op, a, b):
    """``a op b`` for a comparison ``LT .. NEQ``."""
    if op == LT:
        return a < b
    if op == GT:
        return a > b
    if op == LEQ:
        return a <= b
    if op == GEQ:
        return a >= b
    if op == EQ:
        return a == b
    return a != b


@numba.njit(cache=True, inline="always", error_model="numpy")
def _snap_to(ints, floats, op, bp_set, x):
    return snap(floats, set_start(ints, bp_set), set_length(ints, bp_set), op - SNAP_FLOOR, x)


# --------------------------------------------------------------------------- one point
@numba.njit(cache=True, inline="always", error_model="numpy")
def run_stack(ints, floats, expression, values, scratch_floats, scratch_ints):
    """Value of ``expression`` at the variables ``values``, and whether a lookup clamped.

    ``ints, floats`` are a :class:`~highalpha.expressions.Program` (or a structure embedding
    one); the scratch arrays come from :func:`make_evaluator_scratch` with at least the
    program's stack size.
    """
    o_ops = ints[P_OPERATIONS]
    o_operands = ints[P_OPERANDS]
    o_constants = ints[P_CONSTANTS]
    pc = ints[ints[P_STARTS] + expression]
    stop = ints[ints[P_STOPS] + expression]
    stack = scratch_floats
    top = STACK_BASE
    clamped = False
    while pc < stop:
        op = ints[o_ops + pc]
        operand = ints[o_operands + pc]
        pc += 1
        if op == PUSH_VARIABLE:
            stack[top] = values[operand]
            top += 1
        elif op == PUSH_CONSTANT:
            stack[top] = floats[o_constants + operand]
            top += 1
        elif op <= DIVIDE:
            top -= 1
            stack[top - 1] = binary(op, stack[top - 1], stack[top])
        elif op == NEGATE:
            stack[top - 1] = -stack[top - 1]
        elif op == LOOKUP:
            top -= table_ndim(ints, operand)
            value, status = lookup(ints, floats, operand, stack, top, scratch_ints, stack)
            clamped = clamped or status == STATUS_OUTSIDE
            stack[top] = value
            top += 1
        elif op == JUMP_IF_FALSE:
            top -= 1
            if not truth(stack[top]):
                pc = operand
        elif op == JUMP:
            pc = operand
        elif op <= LAST_COMPARISON:
            # The chain a0 op a1 and a1 op a2 ... of ``operand`` arguments.
            top -= operand
            result = True
            for k in range(operand - 1):
                result = result and compare(op, stack[top + k], stack[top + k + 1])
            stack[top] = 1.0 if result else 0.0
            top += 1
        elif op <= LAST_UNARY:
            stack[top - 1] = unary(op, stack[top - 1])
        elif op <= LAST_BINARY:
            top -= 1
            stack[top - 1] = binary(op, stack[top - 1], stack[top])
        elif op == CLIP:
            top -= 2
            low = binary(MAX, stack[top - 1], stack[top])
            stack[top - 1] = binary(MIN, low, stack[top + 1])
        else:  # SNAP_*
            stack[top - 1] = _snap_to(ints, floats, op, operand, stack[top - 1])
    return stack[STACK_BASE], clamped


@numba.njit(cache=True, error_model="numpy")
def evaluate_expression(ints, floats, expression, values, scratch_floats, scratch_ints):
    """:func:`run_stack` as a call."""
    return run_stack(ints, floats, expression, values, scratch_floats, scratch_ints)


@numba.njit(cache=True, inline="always", error_model="numpy")
def evaluate(ints, floats, expression, values, scratch_floats, scratch_ints):
    """:func:`evaluate_expression`, with a bare variable or constant read in place."""
    start = ints[ints[P_STARTS] + expression]
    if ints[ints[P_STOPS] + expression] - start == 1:
        op = ints[ints[P_OPERATIONS] + start]
        operand = ints[ints[P_OPERANDS] + start]
        if op == PUSH_VARIABLE:
            return values[operand], False
        if op == PUSH_CONSTANT:
            return floats[ints[P_CONSTANTS] + operand], False
    return evaluate_expression(ints, floats, expression, values, scratch_floats, scratch_ints)


# --------------------------------------------------------------------------- a block of points
@numba.njit(cache=True, inline="always", error_model="numpy")
def _apply(ints, floats, code, i, lookup_args, work, start, stop, clamped, sf, si):
    """Instruction ``i`` of block code for columns ``start..stop-1``."""
    op = code[i, CODE_OP]
    to = code[i, CODE_TO]
    a = code[i, CODE_A]
    b = code[i, CODE_B]
    # The frequent operations as loops of their own (they vectorise); the others through the
    # scalar functions, one call per column.
    if op == MULTIPLY:
        for k in range(start, stop):
            work[to, k] = work[a, k] * work[b, k]
    elif op == SGN:
        for k in range(start, stop):
            work[to, k] = unary(SGN, work[a, k])
    elif op == ABS:
        for k in range(start, stop):
            work[to, k] = abs(work[a, k])
    elif op == ADD:
        for k in range(start, stop):
            work[to, k] = work[a, k] + work[b, k]
    elif op == SUBTRACT:
        for k in range(start, stop):
            work[to, k] = work[a, k] - work[b, k]
    elif op == DIVIDE:
        for k in range(start, stop):
            work[to, k] = work[a, k] / work[b, k]
    elif op == NEGATE:
        for k in range(start, stop):
            work[to, k] = -work[a, k]
    elif op == BLOCK_COPY:
        for k in range(start, stop):
            work[to, k] = work[a, k]
    elif op == LOOKUP:
        ndim = table_ndim(ints, b)
        for k in range(start, stop):
            # The coordinates into the float scratch past the lookup's own entries.
            for axis in range(ndim):
                sf[STACK_BASE + axis] = work[lookup_args[a + axis], k]
            value, status = lookup(ints, floats, b, sf, STACK_BASE, si, sf)
            if status == STATUS_OUTSIDE:
                clamped[k] = True
            work[to, k] = value
    elif op <= LAST_COMPARISON:
        for k in range(start, stop):
            work[to, k] = 1.0 if compare(op, work[a, k], work[b, k]) else 0.0
    elif op <= LAST_UNARY:
        for k in range(start, stop):
            work[to, k] = unary(op, work[a, k])
    elif op <= LAST_BINARY:
        for k in range(start, stop):
            work[to, k] = binary(op, work[a, k], work[b, k])
    elif op == CLIP:
        c = code[i, CODE_C]
        for k in range(start, stop):
            work[to, k] = binary(MIN, binary(MAX, work[a, k], work[b, k]), work[c, k])
    else:  # SNAP_*
        for k in range(start, stop):
            work[to, k] = _snap_to(ints, floats, op, b, work[a, k])


@numba.njit(cache=True, inline="always", error_model="numpy")
def run_code(ints, floats, code, lookup_args, work, first, stop, m, clamped, sf, si):
    """Run block-code rows ``first..stop-1`` on columns ``0..m-1`` of ``work``.

    ``ints, floats`` the program whose tables ``LOOKUP`` reads; ``clamped`` (bool per column) is
    set where a lookup argument was outside its breakpoints; ``sf, si`` from
    :func:`make_evaluator_scratch` (a stack of at least the largest table's axes).

    Inlined into its caller: a call costs a reference count on each of its eight arrays, on
    entry and on exit, which for a block of one column is much of the work.
    """
    few = m < FEW_COLUMNS
    # One pass over the code per column for a few columns (cheaper than short loops per
    # instruction), else one pass with each instruction looping over all columns.
    for column in range(m if few else 1):
        start = column if few else 0
        end = column + 1 if few else m
        for i in range(first, stop):
            _apply(ints, floats, code, i, lookup_args, work, start, end, clamped, sf, si)


@numba.njit(cache=True, error_model="numpy")
def run_block(ints, floats, code, lookup_args, work, first, stop, m, clamped, sf, si):
    """:func:`run_code` as a call."""
    run_code(ints, floats, code, lookup_args, work, first, stop, m, clamped, sf, si)
