"""Block code: a program's expressions as three-address code on the rows of a work array.

A caller that evaluates many points at once keeps them as the columns of one work array whose
rows hold the variables, the constants, the expression values and a few temporaries. Each
instruction of :func:`compile_block` then names its rows, ``work[to] = op(work[a], work[b])``,
and :func:`highalpha.expressions.kernel.run_block` runs it as a loop over the columns: a variable
or constant operand costs nothing, and the operations, their operands and their order are those
of the stack machine, each stack entry a row, so a column gets the same value to the bit as the
stack machine gives its point.

Rows of a code line (``code[i]``): ``op, to, a, b, c``; a ``LOOKUP`` has its argument rows at
``lookup_args[a:]`` and its table in ``b``, a ``SNAP_*`` its breakpoint set in ``b``, and
``BLOCK_COPY`` copies row ``a``. Conditionals (jumps) and comparisons of more than two arguments
have no block form.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from highalpha.expressions.kernel import (
    BLOCK_COPY,
    CODE_A,
    CODE_B,
    CODE_C,
    CODE_TO,
)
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
    SNAP_FLOOR,
)
from highalpha.expressions.program import Program
from highalpha.tables.packed import T_TABLE_NDIM

__all__ = ["BlockCode", "BlockLayout", "compile_block"]

_WIDTH = 5


class BlockLayout(NamedTuple):
    """Where things are in the work array: variable ``v`` in row ``v``, then these bases."""

    constant_base: int  # constant c in row constant_base + c
    temporary_base: int  # stack entry p (temporaries) in row temporary_base + p
    expression_base: int  # the value of expression e, unless it has a target, in base + e


class BlockCode(NamedTuple):
    """Three-address code of some expressions, in the order given to :func:`compile_block`.

    ``first[j]``, ``stop[j]``: the code rows of the ``j``-th expression given (empty for a
    repeat, or a bare variable or constant without a target); ``result_row[j]``: the row its
    value is in afterwards; ``depth``: temporaries used.
    """

    code: NDArray[np.int64]
    lookup_args: NDArray[np.int64]
    first: NDArray[np.int64]
    stop: NDArray[np.int64]
    result_row: NDArray[np.int64]
    depth: int


def compile_block(
    program: Program,
    expressions: Sequence[int],
    layout: BlockLayout,
    targets: Mapping[int, int] | None = None,
) -> BlockCode:
    """Block code of ``expressions`` (evaluated in that order; repeats evaluated once).

    ``targets`` maps an expression to the row its value must end in (e.g. a derived variable's
    own row); the others end in their expression row, or, for a bare variable or constant, are
    read where they are.
    """
    operations, operands, starts, stops = program.code()
    table_ndim = program.ints[program.ints[T_TABLE_NDIM] :]
    targets = dict(targets or {})
    code: list[list[int]] = []
    lookup_args: list[int] = []
    first, stop, result_row = [], [], []
    done: dict[int, int] = {}
    depth = 0
    for e in expressions:
        first.append(len(code))
        if e in done:
            stop.append(len(code))
            result_row.append(done[e])
            continue
        rows: list[int] = []
        for pc in range(int(starts[e]), int(stops[e])):
            op = int(operations[pc])
            operand = int(operands[pc])
            if op == PUSH_VARIABLE:
                rows.append(operand)
            elif op == PUSH_CONSTANT:
                rows.append(layout.constant_base + operand)
            else:
                line = [op, 0, 0, 0, 0]
                if op == LOOKUP:
                    n = int(table_ndim[operand])
                    line[CODE_A] = len(lookup_args)
                    line[CODE_B] = operand
                    lookup_args.extend(rows[len(rows) - n :])
                elif op in (JUMP, JUMP_IF_FALSE) or (
                    FIRST_COMPARISON <= op <= LAST_COMPARISON and operand != 2
                ):
                    raise ValueError(f"expression {e}: {NAMES[op]} has no block form")
                else:
                    n = 2 if FIRST_COMPARISON <= op <= LAST_COMPARISON else ARITY[op]
                    arguments = rows[len(rows) - n :]
                    for column, row in zip((CODE_A, CODE_B, CODE_C), arguments, strict=False):
                        line[column] = row
                    if op >= SNAP_FLOOR:
                        line[CODE_B] = operand
                del rows[len(rows) - n :]
                line[CODE_TO] = layout.temporary_base + len(rows)
                rows.append(line[CODE_TO])
                code.append(line)
            depth = max(depth, len(rows))
        target = targets.get(e)
        if code[first[-1] :]:
            code[-1][CODE_TO] = layout.expression_base + e if target is None else target
            row = code[-1][CODE_TO]
        elif target is not None:
            code.append([BLOCK_COPY, target, rows[0], 0, 0])
            row = target
        else:
            row = rows[0]  # a bare variable or constant: read it where it is
        stop.append(len(code))
        result_row.append(row)
        done[e] = row

    def ints(items: list[int] | list[list[int]], shape: tuple[int, ...]) -> NDArray[np.int64]:
        array = np.array(items, dtype=np.int64).reshape(shape)
        return array if array.size else np.zeros((1,) + shape[1:], np.int64)

    return BlockCode(
        code=ints(code, (-1, _WIDTH)),
        lookup_args=ints(lookup_args, (-1,)),
        first=np.array(first, dtype=np.int64),
        stop=np.array(stop, dtype=np.int64),
        result_row=np.array(result_row, dtype=np.int64),
        depth=depth,
    )
