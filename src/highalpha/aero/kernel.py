"""The compiled evaluator of a build-up: every component of the six coefficients, per slice.

All tables of a database are packed into flat arrays (:class:`PackedTableSet`) and the build-up
into a :class:`PackedBuildUp`. For each slice one compiled function:

1. copies the inputs into the variable vector and flags those outside their declared range;
2. decomposes the body rates into wind-axis rotation and oscillatory parts (Kalviste);
3. evaluates the derived variables and every distinct table argument;
4. locates each distinct (argument, breakpoint set) pair once ("slots": alpha is located once per
   slice, not once per table);
5. evaluates every component, table value times its factor, in dependency order, summing totals.

:func:`evaluate_slice` serves one slice; :func:`evaluate_block` a block of slices as columns, each
expression, search and component one loop over the block, with caller-owned scratch from
:func:`make_block_scratch` (the simulation steps a group of vehicles with one block per RK
stage); :func:`evaluate_slices` runs blocks in parallel (Overdrive). All give the same numbers
to the bit (the same operations in the same order).
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from highalpha.aero.expressions import (
    ABS,
    ADD,
    CLIP,
    COS,
    COSD,
    DIVIDE,
    LOOKUP,
    MAX,
    MIN,
    MULTIPLY,
    NEGATE,
    POWER,
    PUSH_CONSTANT,
    PUSH_VARIABLE,
    SGN,
    SIN,
    SIND,
    SQRT,
    SUBTRACT,
    TAN,
)
from highalpha.aero.rates import decompose_rates

#: Flag bits of a slice (bits 0..39 are "input k outside its declared range").
FLAG_NAN_INPUT = np.int64(1) << np.int64(62)
FLAG_TABLE_CLAMPED = np.int64(1) << np.int64(61)
FLAG_LOW_AIRSPEED = np.int64(1) << np.int64(60)
MAX_INPUTS = 40
MAX_CORNERS = 256


class PackedTableSet(NamedTuple):
    """Every table of a database in flat arrays."""

    values: np.ndarray  # all tables' values, C order, concatenated
    breakpoints: np.ndarray  # all breakpoint sets concatenated
    set_start: np.ndarray  # per breakpoint set
    set_length: np.ndarray
    table_value_start: np.ndarray  # per table
    table_ndim: np.ndarray
    table_axis_start: np.ndarray  # into the per-table-axis arrays below
    axis_set: np.ndarray  # per table axis: its breakpoint set
    axis_stride: np.ndarray
    axis_policy: np.ndarray


class PackedBuildUp(NamedTuple):
    """The build-up as arrays: expressions, variables, slots and components."""

    operations: np.ndarray
    operands: np.ndarray
    constants: np.ndarray
    ranges: np.ndarray  # (n_expressions, 2)
    n_variables: int
    input_low: np.ndarray  # declared range of each input
    input_high: np.ndarray
    reference_values: np.ndarray  # constant variables (S, b, cbar, xcg_ref, ...)
    reference_slot: int  # first variable index of the constants
    rate_method: int
    rate_input_slots: np.ndarray  # alpha, beta, p, q, r, V variable indices
    rate_output_slot: int  # first of the rate variables
    span: float
    chord: float
    minimum_airspeed: float
    derived_slots: np.ndarray  # variable index of each derived variable ...
    derived_expressions: np.ndarray  # ... and its expression
    n_expressions: int
    early_expressions: np.ndarray  # table arguments and total-free factors, once per slice
    slot_argument: np.ndarray  # per slot: the expression giving its coordinate
    slot_set: np.ndarray  # per slot: breakpoint set
    slot_policy: np.ndarray
    component_table: np.ndarray  # -1: no table (value 1)
    component_slot_start: np.ndarray  # into component_slots
    component_slots: np.ndarray
    component_factor: np.ndarray  # expression index, -1: factor 1
    component_factor_late: np.ndarray  # 1: the factor reads a total, evaluate in order
    component_coefficient: np.ndarray  # 0..5
    total_slots: np.ndarray  # variable index of each coefficient's running total


@numba.njit(cache=True, inline="always", error_model="numpy")
def _locate(breakpoints, start, length, policy, x):
    """Cell index, fraction and status (0 inside, 1 outside, 2 NaN) of x on one axis."""
    if x != x:
        return 0, 0.0, 2
    status = 0
    if x < breakpoints[start] or x > breakpoints[start + length - 1]:
        status = 1
    lo = 0
    for j in range(start + 1, start + length - 1):
        lo += breakpoints[j] <= x
    left = breakpoints[start + lo]
    fraction = (x - left) / (breakpoints[start + lo + 1] - left)
    if policy != 1:
        fraction = min(max(fraction, 0.0), 1.0)
    return lo, fraction, status


@numba.njit(cache=True, inline="always", error_model="numpy")
def _gather(tables, table, indices, fractions, weights, offsets):
    """Multilinear value of ``table`` from per-axis cell indices and fractions."""
    ndim = tables.table_ndim[table]
    first_axis = tables.table_axis_start[table]
    values = tables.values
    base = tables.table_value_start[table]
    # The build-up's tables have 1 to 3 axes: written out, they skip the general corner loop.
    if ndim == 1:
        i = base + indices[0] * tables.axis_stride[first_axis]
        t = fractions[0]
        return values[i] + t * (values[i + 1] - values[i])
    if ndim == 2:
        s0 = tables.axis_stride[first_axis]
        i = base + indices[0] * s0 + indices[1]
        t0, t1 = fractions[0], fractions[1]
        low = values[i] + t1 * (values[i + 1] - values[i])
        high = values[i + s0] + t1 * (values[i + s0 + 1] - values[i + s0])
        return low + t0 * (high - low)
    if ndim == 3:
        s0 = tables.axis_stride[first_axis]
        s1 = tables.axis_stride[first_axis + 1]
        i = base + indices[0] * s0 + indices[1] * s1 + indices[2]
        t0, t1, t2 = fractions[0], fractions[1], fractions[2]
        a = values[i] + t2 * (values[i + 1] - values[i])
        b = values[i + s1] + t2 * (values[i + s1 + 1] - values[i + s1])
        c = values[i + s0] + t2 * (values[i + s0 + 1] - values[i + s0])
        d = values[i + s0 + s1] + t2 * (values[i + s0 + s1 + 1] - values[i + s0 + s1])
        low = a + t1 * (b - a)
        high = c + t1 * (d - c)
        return low + t0 * (high - low)
    weights[0] = 1.0
    offsets[0] = base
    corners = 1
    for axis in range(ndim):
        step = tables.axis_stride[first_axis + axis]
        t = fractions[axis]
        shift = indices[axis] * step
        for c in range(corners):
            w = weights[c]
            weights[c + corners] = w * t
            offsets[c + corners] = offsets[c] + shift + step
            weights[c] = w - w * t
            offsets[c] = offsets[c] + shift
        corners *= 2
    total = 0.0
    for c in range(corners):
        total += weights[c] * values[offsets[c]]
    return total


@numba.njit(cache=True, error_model="numpy")
def _run_general(code, expression, variables, stack, tables, indices, fractions, weights, offsets):
    """Evaluate any compiled expression; returns (value, clamped)."""
    operations, operands, constants, ranges = code
    start = ranges[expression, 0]
    stop = ranges[expression, 1]
    top = 0
    clamped = False
    for pc in range(start, stop):
        op = operations[pc]
        if op == PUSH_VARIABLE:
            stack[top] = variables[operands[pc]]
            top += 1
        elif op == PUSH_CONSTANT:
            stack[top] = constants[operands[pc]]
            top += 1
        elif op == NEGATE:
            stack[top - 1] = -stack[top - 1]
        elif op <= POWER:
            top -= 1
            b = stack[top]
            a = stack[top - 1]
            if op == ADD:
                stack[top - 1] = a + b
            elif op == SUBTRACT:
                stack[top - 1] = a - b
            elif op == MULTIPLY:
                stack[top - 1] = a * b
            elif op == DIVIDE:
                stack[top - 1] = a / b
            else:
                stack[top - 1] = a**b
        elif op == ABS:
            stack[top - 1] = abs(stack[top - 1])
        elif op == SGN:
            x = stack[top - 1]
            if x == x:
                stack[top - 1] = 1.0 if x >= 0.0 else -1.0
        elif op == MIN:
            top -= 1
            stack[top - 1] = min(stack[top - 1], stack[top])
        elif op == MAX:
            top -= 1
            stack[top - 1] = max(stack[top - 1], stack[top])
        elif op == SQRT:
            stack[top - 1] = np.sqrt(stack[top - 1])
        elif op == SIN:
            stack[top - 1] = np.sin(stack[top - 1])
        elif op == COS:
            stack[top - 1] = np.cos(stack[top - 1])
        elif op == TAN:
            stack[top - 1] = np.tan(stack[top - 1])
        elif op == SIND:
            stack[top - 1] = np.sin(np.deg2rad(stack[top - 1]))
        elif op == COSD:
            stack[top - 1] = np.cos(np.deg2rad(stack[top - 1]))
        elif op == CLIP:
            top -= 2
            stack[top - 1] = min(max(stack[top - 1], stack[top]), stack[top + 1])
        else:  # LOOKUP of a table called inside an expression
            table = operands[pc]
            ndim = tables.table_ndim[table]
            first_axis = tables.table_axis_start[table]
            top -= ndim
            for axis in range(ndim):
                s = tables.axis_set[first_axis + axis]
                i, t, status = _locate(
                    tables.breakpoints,
                    tables.set_start[s],
                    tables.set_length[s],
                    tables.axis_policy[first_axis + axis],
                    stack[top + axis],
                )
                if status == 1:
                    clamped = True
                indices[axis] = i
                fractions[axis] = t if status != 2 else np.nan
            stack[top] = _gather(tables, table, indices, fractions, weights, offsets)
            top += 1
    return stack[0], clamped


@numba.njit(cache=True, inline="always", error_model="numpy")
def _run(code, expression, variables, stack, tables, indices, fractions, weights, offsets):
    """Evaluate one expression: arithmetic, abs and sgn here, anything else in the general one.

    Nearly every expression of a build-up is a variable, a product or a signed argument; this
    small interpreter is inlined into the slice loop, so those cost no call. Expressions with
    other operations (tables, trigonometry, ...) go to :func:`_run_general`.
    """
    operations, operands, constants, ranges = code
    start = ranges[expression, 0]
    stop = ranges[expression, 1]
    if stop - start == 1 and operations[start] == PUSH_VARIABLE:
        return variables[operands[start]], False
    top = 0
    for pc in range(start, stop):
        op = operations[pc]
        if op == PUSH_VARIABLE:
            stack[top] = variables[operands[pc]]
            top += 1
        elif op == PUSH_CONSTANT:
            stack[top] = constants[operands[pc]]
            top += 1
        elif op == NEGATE:
            stack[top - 1] = -stack[top - 1]
        elif op == ABS:
            stack[top - 1] = abs(stack[top - 1])
        elif op == SGN:
            x = stack[top - 1]
            if x == x:
                stack[top - 1] = 1.0 if x >= 0.0 else -1.0
        elif op == ADD or op == SUBTRACT or op == MULTIPLY or op == DIVIDE:
            top -= 1
            b = stack[top]
            a = stack[top - 1]
            if op == ADD:
                stack[top - 1] = a + b
            elif op == SUBTRACT:
                stack[top - 1] = a - b
            elif op == MULTIPLY:
                stack[top - 1] = a * b
            else:
                stack[top - 1] = a / b
        else:
            return _run_general(
                code, expression, variables, stack, tables, indices, fractions, weights, offsets
            )
    return stack[0], False


@numba.njit(cache=True, inline="always", error_model="numpy")
def evaluate_slice(tables, build, inputs, components, totals, scratch):
    """Evaluate one slice; ``inputs`` 1-D, ``components`` and ``totals`` filled. Returns flags.

    ``scratch`` is a :func:`make_scratch` tuple owned by the caller, so nothing is allocated.
    """
    (
        variables,
        stack,
        expressions,
        slot_index,
        slot_fraction,
        indices,
        fractions,
        weights,
        offsets,
    ) = scratch
    code = (build.operations, build.operands, build.constants, build.ranges)
    flags = np.int64(0)
    n_inputs = inputs.shape[0]
    for k in range(n_inputs):
        x = inputs[k]
        variables[k] = x
        if x != x:
            flags |= FLAG_NAN_INPUT
        elif x < build.input_low[k] or x > build.input_high[k]:
            flags |= np.int64(1) << np.int64(k)
    for k in range(build.reference_values.shape[0]):
        variables[build.reference_slot + k] = build.reference_values[k]
    rs = build.rate_input_slots
    airspeed = variables[rs[5]]
    if airspeed < build.minimum_airspeed:
        flags |= FLAG_LOW_AIRSPEED
        airspeed = build.minimum_airspeed
    decompose_rates(
        build.rate_method,
        variables[rs[0]],
        variables[rs[1]],
        variables[rs[2]],
        variables[rs[3]],
        variables[rs[4]],
        airspeed,
        build.span,
        build.chord,
        variables,
        build.rate_output_slot,
    )
    # Derived variables (into the variable vector), then every distinct table argument and
    # total-free factor once per slice (the lateral coefficients share theirs): one loop, so the
    # inlined interpreter appears once here.
    n_derived = build.derived_slots.shape[0]
    for k in range(n_derived + build.early_expressions.shape[0]):
        e = (
            build.derived_expressions[k]
            if k < n_derived
            else build.early_expressions[k - n_derived]
        )
        value, clamped = _run(
            code, e, variables, stack, tables, indices, fractions, weights, offsets
        )
        if k < n_derived:
            variables[build.derived_slots[k]] = value
        else:
            expressions[e] = value
        if clamped:
            flags |= FLAG_TABLE_CLAMPED
    for s in range(build.slot_argument.shape[0]):
        bp_set = build.slot_set[s]
        i, t, status = _locate(
            tables.breakpoints,
            tables.set_start[bp_set],
            tables.set_length[bp_set],
            build.slot_policy[s],
            expressions[build.slot_argument[s]],
        )
        if status == 1:
            flags |= FLAG_TABLE_CLAMPED
        slot_index[s] = i
        slot_fraction[s] = t if status != 2 else np.nan
    for c in range(6):
        totals[c] = 0.0
        variables[build.total_slots[c]] = 0.0
    # Components in two passes: those whose factor reads no total, then, in evaluation order,
    # those that read another coefficient's total (the order puts that coefficient first).
    n_components = build.component_table.shape[0]
    for late_pass in range(2):
        for c in range(n_components):
            late = build.component_factor_late[c]
            if late != late_pass:
                continue
            table = build.component_table[c]
            value = 1.0
            if table >= 0:
                first = build.component_slot_start[c]
                for axis in range(tables.table_ndim[table]):
                    slot = build.component_slots[first + axis]
                    indices[axis] = slot_index[slot]
                    fractions[axis] = slot_fraction[slot]
                value = _gather(tables, table, indices, fractions, weights, offsets)
            factor_expression = build.component_factor[c]
            if factor_expression >= 0:
                if late:
                    factor, clamped = _run(
                        code,
                        factor_expression,
                        variables,
                        stack,
                        tables,
                        indices,
                        fractions,
                        weights,
                        offsets,
                    )
                    if clamped:
                        flags |= FLAG_TABLE_CLAMPED
                else:
                    factor = expressions[factor_expression]
                value *= factor
            components[c] = value
            coefficient = build.component_coefficient[c]
            totals[coefficient] += value
            variables[build.total_slots[coefficient]] = totals[coefficient]
    return flags


@numba.njit(cache=True)
def make_scratch(build):
    """Caller-owned work arrays for :func:`evaluate_slice`."""
    n_slots = max(build.slot_argument.shape[0], 1)
    return (
        np.zeros(build.n_variables),
        np.zeros(64),
        np.zeros(max(build.n_expressions, 1)),
        np.zeros(n_slots, np.int64),
        np.zeros(n_slots),
        np.zeros(8, np.int64),
        np.zeros(8),
        np.zeros(MAX_CORNERS),
        np.zeros(MAX_CORNERS, np.int64),
    )


# --------------------------------------------------------------------------- blocks of slices
# The block plan (:func:`make_block_scratch`) reorganises a build-up for column-wise evaluation:
#
# - One work array holds, one column per slice, the variables, the value of every expression,
#   the constants and a few temporaries. Expressions are compiled into three-address code on its
#   rows, so each operation is one loop over the slices (for a few slices, one pass over the code
#   per slice) and a variable or constant operand costs nothing.
# - Components whose tables are read at the same cells (same number of axes, same slots, same
#   strides: the 24 alpha-only tables of the F-16, its 12 rotary tables, ...) form a cell group;
#   the group's cell offset is computed once per slice, and each member is one tight, branch-free
#   loop over the slices that stores its value.
# - Each coefficient's total is then summed over its components in build-up order (the order of
#   :func:`evaluate_slice`'s running sums, so the same total to the bit), after which the
#   components whose factor reads a total are evaluated in order, as in the slice kernel.
#
# Rows of a cell group:
_GROUP_NDIM = 0
_GROUP_SLOT0 = 1  # slots of its axes
_GROUP_SLOT1 = 2
_GROUP_SLOT2 = 3
_GROUP_STRIDE0 = 4
_GROUP_STRIDE1 = 5
_GROUP_FIRST = 6  # first member
_GROUP_COUNT = 7
_GROUP_WIDTH = 8
# Rows of a member (one component of a group, or of the others evaluated one by one):
_MEMBER_COMPONENT = 0
_MEMBER_BASE = 1  # first value of the table
_MEMBER_FACTOR_ROW = 2  # work row of its factor (the row of ones without a factor)
_MEMBER_TABLE = 3  # -1: no table
_MEMBER_NDIM = 4
_MEMBER_FIRST_SLOT = 5  # into component_slots
_MEMBER_COEFFICIENT = 6
_MEMBER_FACTOR = 7  # factor expression, -1: none
_MEMBER_WIDTH = 8
# Three-address code of the expressions: one row per operation, on work rows.
_CODE_OP = 0  # an expression operation (``highalpha.aero.expressions``), or _COPY
_CODE_TO = 1  # destination row
_CODE_A = 2  # operand rows; a LOOKUP has its argument rows at lookup_args[a:] and table b
_CODE_B = 3
_CODE_C = 4
_CODE_WIDTH = 5
_COPY = -1
# Below this many slices the code runs slice by slice (one pass over it per slice) rather than
# operation by operation (one loop over the slices per operation).
_FEW_SLICES = 4
_ONE = np.uint64(1)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _member_row(plan, row, c, tables, build, result_row, ones_row):
    table = build.component_table[c]
    factor = build.component_factor[c]
    plan[row, _MEMBER_COMPONENT] = c
    plan[row, _MEMBER_TABLE] = table
    plan[row, _MEMBER_FACTOR] = factor
    plan[row, _MEMBER_FACTOR_ROW] = ones_row if factor < 0 else result_row[factor]
    plan[row, _MEMBER_FIRST_SLOT] = build.component_slot_start[c]
    plan[row, _MEMBER_COEFFICIENT] = build.component_coefficient[c]
    if table >= 0:
        plan[row, _MEMBER_NDIM] = tables.table_ndim[table]
        plan[row, _MEMBER_BASE] = tables.table_value_start[table]


@numba.njit(cache=True, error_model="numpy")
def _compile_expressions(tables, build, constant_base, temp_base):
    """Three-address code of the expressions and the work row each expression's value is in.

    Returns ``(first, stop, result_row, code, lookup_args, depth)``: expression ``e`` runs
    ``code[first[e]:stop[e]]`` (nothing for a bare variable or constant) and its value is then in
    row ``result_row[e]``; ``depth`` temporaries are used. A derived variable's expression ends in
    the variable's own row. The operations, their operands and their order are those of the stack
    interpreter (:func:`_run`), with each stack entry a row.
    """
    n_expressions = max(build.n_expressions, 1)
    operations = build.operations
    operands = build.operands
    first = np.zeros(n_expressions, np.int64)
    stop = np.zeros(n_expressions, np.int64)
    result_row = np.zeros(n_expressions, np.int64)
    code = np.zeros((operations.shape[0] + build.derived_slots.shape[0] + 1, _CODE_WIDTH), np.int64)
    lookup_args = np.zeros(max(operations.shape[0], 1), np.int64)
    rows = np.zeros(64, np.int64)
    n_code = 0
    n_args = 0
    depth = 0
    for e in range(build.n_expressions):
        result_row[e] = build.n_variables + e
        first[e] = n_code
        top = 0
        for pc in range(build.ranges[e, 0], build.ranges[e, 1]):
            op = operations[pc]
            if op == PUSH_VARIABLE:
                rows[top] = operands[pc]
                top += 1
                depth = max(depth, top)
                continue
            if op == PUSH_CONSTANT:
                rows[top] = constant_base + operands[pc]
                top += 1
                depth = max(depth, top)
                continue
            code[n_code, _CODE_OP] = op
            if op == LOOKUP:
                table = operands[pc]
                ndim = tables.table_ndim[table]
                top -= ndim
                code[n_code, _CODE_A] = n_args
                code[n_code, _CODE_B] = table
                for axis in range(ndim):
                    lookup_args[n_args] = rows[top + axis]
                    n_args += 1
                top += 1
            elif op == CLIP:
                top -= 2
                code[n_code, _CODE_A] = rows[top - 1]
                code[n_code, _CODE_B] = rows[top]
                code[n_code, _CODE_C] = rows[top + 1]
            elif (op <= POWER and op != NEGATE) or op == MIN or op == MAX:
                top -= 1
                code[n_code, _CODE_A] = rows[top - 1]
                code[n_code, _CODE_B] = rows[top]
            else:  # one operand: negate, abs, sgn, sqrt and the trigonometric functions
                code[n_code, _CODE_A] = rows[top - 1]
            code[n_code, _CODE_TO] = temp_base + top - 1
            rows[top - 1] = temp_base + top - 1
            n_code += 1
        stop[e] = n_code
        if n_code > first[e]:
            code[n_code - 1, _CODE_TO] = build.n_variables + e
        else:
            result_row[e] = rows[0]  # a bare variable or constant: read it where it is
    # derived variables: the value goes to the variable's row
    for j in range(build.derived_slots.shape[0]):
        e = build.derived_expressions[j]
        target = build.derived_slots[j]
        if stop[e] > first[e]:
            code[stop[e] - 1, _CODE_TO] = target
        else:
            code[n_code, _CODE_OP] = _COPY
            code[n_code, _CODE_TO] = target
            code[n_code, _CODE_A] = result_row[e]
            first[e] = n_code
            n_code += 1
            stop[e] = n_code
        result_row[e] = target
    return first, stop, result_row, code[: max(n_code, 1)], lookup_args[: max(n_args, 1)], depth


@numba.njit(cache=True, error_model="numpy")
def make_block_scratch(tables, build, capacity):
    """Caller-owned work arrays and plan for :func:`evaluate_block` of up to ``capacity`` slices.

    Allocate it once (per thread) and pass it to every call: the block kernel then allocates
    nothing, and it keeps each slice column's table cells from one call to the next as the
    starting guess of the next search (a simulation's vehicles move little between calls).
    """
    n_slots = max(build.slot_argument.shape[0], 1)
    n_components = build.component_table.shape[0]
    n_constants = max(build.constants.shape[0], 1)
    constant_base = build.n_variables + max(build.n_expressions, 1)
    ones_row = constant_base + n_constants
    temp_base = ones_row + 1
    first, stop, result_row, code, lookup_args, depth = _compile_expressions(
        tables, build, constant_base, temp_base
    )
    work = np.zeros((temp_base + depth, capacity))
    for c in range(build.constants.shape[0]):
        work[constant_base + c, :] = build.constants[c]
    work[ones_row, :] = 1.0
    # cell groups of the components whose factor reads no total (tables of 1 to 3 axes)
    groups = np.zeros((max(n_components, 1), _GROUP_WIDTH), np.int64)
    group_of = np.full(max(n_components, 1), -1, np.int64)
    n_groups = 0
    for c in range(n_components):
        table = build.component_table[c]
        if build.component_factor_late[c] or table < 0 or tables.table_ndim[table] > 3:
            continue
        ndim = tables.table_ndim[table]
        first_axis = tables.table_axis_start[table]
        first_slot = build.component_slot_start[c]
        key = np.zeros(_GROUP_FIRST, np.int64)
        key[_GROUP_NDIM] = ndim
        for axis in range(ndim):
            key[_GROUP_SLOT0 + axis] = build.component_slots[first_slot + axis]
        for axis in range(min(ndim, 2)):
            key[_GROUP_STRIDE0 + axis] = tables.axis_stride[first_axis + axis]
        found = -1
        for g in range(n_groups):
            same = True
            for f in range(_GROUP_FIRST):
                if groups[g, f] != key[f]:
                    same = False
            if same:
                found = g
        if found < 0:
            found = n_groups
            groups[found, :_GROUP_FIRST] = key
            n_groups += 1
        group_of[c] = found
        groups[found, _GROUP_COUNT] += 1
    members = np.zeros((max(n_components, 1), _MEMBER_WIDTH), np.int64)
    row = 0
    for g in range(n_groups):
        groups[g, _GROUP_FIRST] = row
        for c in range(n_components):
            if group_of[c] == g:
                _member_row(members, row, c, tables, build, result_row, ones_row)
                row += 1
    # the other total-free components (no table, or more than three axes), then the late ones
    n_grouped = row
    for c in range(n_components):
        if group_of[c] < 0 and not build.component_factor_late[c]:
            _member_row(members, row, c, tables, build, result_row, ones_row)
            row += 1
    n_early = row
    for c in range(n_components):
        if build.component_factor_late[c]:
            _member_row(members, row, c, tables, build, result_row, ones_row)
            row += 1
    counts = np.array([n_groups, n_grouped, n_early, row], np.int64)
    # each coefficient's total-free components in build-up order, for the sums
    order = np.zeros(max(n_components, 1), np.int64)
    order_start = np.zeros(7, np.int64)
    row = 0
    for coefficient in range(6):
        order_start[coefficient] = row
        for c in range(n_components):
            if build.component_coefficient[c] == coefficient and not build.component_factor_late[c]:
                order[row] = c
                row += 1
    order_start[6] = row
    return (
        work,
        np.zeros((n_slots, capacity), np.int64),
        np.zeros((n_slots, capacity)),
        np.zeros((max(n_components, 1), capacity)),  # component values
        np.zeros(capacity, np.uint64),  # the cell offset of a group
        np.zeros(capacity, np.bool_),
        np.zeros(8),  # rate variables of one slice
        (
            np.zeros(8, np.int64),
            np.zeros(8),
            np.zeros(MAX_CORNERS),
            np.zeros(MAX_CORNERS, np.int64),
        ),
        first,
        stop,
        result_row,
        code,
        lookup_args,
        groups,
        members,
        counts,
        order,
        order_start,
    )


@numba.njit(cache=True, inline="always", error_model="numpy")
def _locate_from(breakpoints, start, length, policy, x, guess):
    """:func:`_locate` by walking from a guessed cell: the same cell, fraction and status.

    The cell is the number of interior breakpoints ``<= x`` (breakpoints strictly increase), so
    walking up while the next breakpoint is ``<= x`` and down while this one is ``> x`` ends on
    it from any start; a guess from the previous call is usually right or one off.
    """
    if x != x:
        return 0, 0.0, 2
    status = 0
    if x < breakpoints[start] or x > breakpoints[start + length - 1]:
        status = 1
    top = max(length - 2, 0)
    lo = min(max(guess, 0), top)
    while lo < top and breakpoints[start + lo + 1] <= x:
        lo += 1
    while lo > 0 and breakpoints[start + lo] > x:
        lo -= 1
    left = breakpoints[start + lo]
    fraction = (x - left) / (breakpoints[start + lo + 1] - left)
    if policy != 1:
        fraction = min(max(fraction, 0.0), 1.0)
    return lo, fraction, status


@numba.njit(cache=True, inline="always", error_model="numpy")
def _apply(code, i, lookup_args, tables, work, start, stop, lookup, clamped):
    """Operation ``i`` of the expression code for slices ``start..stop-1`` (as :func:`_run`)."""
    op = code[i, _CODE_OP]
    to = code[i, _CODE_TO]
    a = code[i, _CODE_A]
    b = code[i, _CODE_B]
    if op == MULTIPLY:
        for k in range(start, stop):
            work[to, k] = work[a, k] * work[b, k]
    elif op == SGN:
        for k in range(start, stop):
            x = work[a, k]
            work[to, k] = (1.0 if x >= 0.0 else -1.0) if x == x else x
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
    elif op == _COPY:
        for k in range(start, stop):
            work[to, k] = work[a, k]
    elif op == LOOKUP:
        indices, fractions, weights, offsets = lookup
        ndim = tables.table_ndim[b]
        first_axis = tables.table_axis_start[b]
        for k in range(start, stop):
            for axis in range(ndim):
                bp_set = tables.axis_set[first_axis + axis]
                cell, t, status = _locate(
                    tables.breakpoints,
                    tables.set_start[bp_set],
                    tables.set_length[bp_set],
                    tables.axis_policy[first_axis + axis],
                    work[lookup_args[a + axis], k],
                )
                if status == 1:
                    clamped[k] = True
                indices[axis] = cell
                fractions[axis] = t if status != 2 else np.nan
            work[to, k] = _gather(tables, b, indices, fractions, weights, offsets)
    elif op == POWER:
        for k in range(start, stop):
            work[to, k] = work[a, k] ** work[b, k]
    elif op == MIN:
        for k in range(start, stop):
            work[to, k] = min(work[a, k], work[b, k])
    elif op == MAX:
        for k in range(start, stop):
            work[to, k] = max(work[a, k], work[b, k])
    elif op == CLIP:
        c = code[i, _CODE_C]
        for k in range(start, stop):
            work[to, k] = min(max(work[a, k], work[b, k]), work[c, k])
    elif op == SQRT:
        for k in range(start, stop):
            work[to, k] = np.sqrt(work[a, k])
    elif op == SIN:
        for k in range(start, stop):
            work[to, k] = np.sin(work[a, k])
    elif op == COS:
        for k in range(start, stop):
            work[to, k] = np.cos(work[a, k])
    elif op == TAN:
        for k in range(start, stop):
            work[to, k] = np.tan(work[a, k])
    elif op == SIND:
        for k in range(start, stop):
            work[to, k] = np.sin(np.deg2rad(work[a, k]))
    else:  # COSD
        for k in range(start, stop):
            work[to, k] = np.cos(np.deg2rad(work[a, k]))


@numba.njit(cache=True, inline="always", error_model="numpy")
def _run_code(first, stop, code, lookup_args, tables, work, m, lookup, clamped):
    """Operations ``first..stop-1`` for slices ``0..m-1``: by operation, or for a few slices by
    slice (one pass over the code per slice costs less than a short loop per operation)."""
    if m < _FEW_SLICES:
        for k in range(m):
            for i in range(first, stop):
                _apply(code, i, lookup_args, tables, work, k, k + 1, lookup, clamped)
    else:
        for i in range(first, stop):
            _apply(code, i, lookup_args, tables, work, 0, m, lookup, clamped)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _component_one_by_one(
    tables, build, members, row, m, work, slot_index, slot_fraction, out, lookup
):
    """Values of member ``row`` (a table of any number of axes, or none) into its ``out`` row."""
    c = members[row, _MEMBER_COMPONENT]
    factor_row = members[row, _MEMBER_FACTOR_ROW]
    table = members[row, _MEMBER_TABLE]
    if table < 0:
        for k in range(m):
            out[c, k] = work[factor_row, k]
        return
    indices, fractions, weights, offsets = lookup
    ndim = members[row, _MEMBER_NDIM]
    first = members[row, _MEMBER_FIRST_SLOT]
    for k in range(m):
        for axis in range(ndim):
            slot = build.component_slots[first + axis]
            indices[axis] = slot_index[slot, k]
            fractions[axis] = slot_fraction[slot, k]
        out[c, k] = (
            _gather(tables, table, indices, fractions, weights, offsets) * work[factor_row, k]
        )


@numba.njit(cache=True, inline="always", error_model="numpy")
def evaluate_block(
    tables, build, inputs, m, components, keep_components, totals, flags, scratch, guessed
):
    """Evaluate slices ``0..m-1`` (columns) at once: the block kernel of simulations and Overdrive.

    Same arithmetic in the same order as :func:`evaluate_slice` (tests hold them equal),
    organised so that each operation, table search and group of components is one tight loop
    over the block's slices (plan in :func:`make_block_scratch`). Inlined into its caller (call it
    from a ``prange`` body): a call boundary would reference-count every table array.

    Parameters
    ----------
    tables, build
        ``model.compiled.tables`` and ``.build``.
    inputs
        ``(n_inputs, >= m)``: one column per slice.
    m
        Number of slices (at most the scratch's capacity).
    components
        ``(n_components, >= m)``, written only when ``keep_components`` (a simulation's
        intermediate RK stages keep none).
    totals, flags
        ``(6, >= m)`` and ``(>= m,)``, written.
    scratch
        :func:`make_block_scratch` of the same tables and build, owned by the caller.
    guessed
        True: start each table search from the cell the same column had in the previous call
        (a simulation's lockstep vehicles); False: the counting search of :func:`_locate`
        (unrelated slices). The results are the same either way.
    """
    (
        work,
        slot_index,
        slot_fraction,
        values_of,
        cell_offset,
        clamped,
        rate_values,
        lookup,
        first_code,
        stop_code,
        result_row,
        code,
        lookup_args,
        groups,
        members,
        counts,
        order,
        order_start,
    ) = scratch
    for k in range(m):
        flags[k] = 0
        clamped[k] = False
    for row in range(inputs.shape[0]):
        low = build.input_low[row]
        high = build.input_high[row]
        bit = np.int64(1) << np.int64(row)
        for k in range(m):
            x = inputs[row, k]
            work[row, k] = x
            if x != x:
                flags[k] |= FLAG_NAN_INPUT
            elif x < low or x > high:
                flags[k] |= bit
    for row in range(build.reference_values.shape[0]):
        value = build.reference_values[row]
        target = build.reference_slot + row
        for k in range(m):
            work[target, k] = value
    for j in range(6):
        target = build.total_slots[j]
        for k in range(m):
            work[target, k] = 0.0
    rs = build.rate_input_slots
    first_rate = build.rate_output_slot
    for k in range(m):
        airspeed = work[rs[5], k]
        if airspeed < build.minimum_airspeed:
            flags[k] |= FLAG_LOW_AIRSPEED
            airspeed = build.minimum_airspeed
        decompose_rates(
            build.rate_method,
            work[rs[0], k],
            work[rs[1], k],
            work[rs[2], k],
            work[rs[3], k],
            work[rs[4], k],
            airspeed,
            build.span,
            build.chord,
            rate_values,
            0,
        )
        for j in range(8):
            work[first_rate + j, k] = rate_values[j]
    # One loop over the expression code, so that the code is inlined once (compile time): the
    # derived variables and every distinct table argument and total-free factor; then (at
    # j == n_first) the table searches, the total-free components and the totals; then the
    # factors that read a total, each with its component, in evaluation order (the order puts
    # the coefficients they read first), each added to its total as it comes.
    n_derived = build.derived_slots.shape[0]
    n_first = n_derived + build.early_expressions.shape[0]
    values = tables.values
    n_groups = counts[0]
    n_grouped = counts[1]
    n_early = counts[2]
    n_members = counts[3]
    for j in range(n_first + 1 + n_members - n_early):
        if j == n_first:
            breakpoints = tables.breakpoints
            for slot in range(build.slot_argument.shape[0]):
                bp_set = build.slot_set[slot]
                first = tables.set_start[bp_set]
                length = tables.set_length[bp_set]
                policy = build.slot_policy[slot]
                argument = result_row[build.slot_argument[slot]]
                for k in range(m):
                    x = work[argument, k]
                    if guessed:
                        guess = slot_index[slot, k]
                        i, t, status = _locate_from(breakpoints, first, length, policy, x, guess)
                    else:
                        i, t, status = _locate(breakpoints, first, length, policy, x)
                    if status == 1:
                        clamped[k] = True
                    slot_index[slot, k] = i
                    slot_fraction[slot, k] = t if status != 2 else np.nan
            # Total-free components by cell group: the group's cell offset once, then one loop
            # per member (table values in unsigned arithmetic: no negative-index wraparound).
            for g in range(n_groups):
                ndim = groups[g, _GROUP_NDIM]
                a0 = groups[g, _GROUP_SLOT0]
                a1 = groups[g, _GROUP_SLOT1]
                a2 = groups[g, _GROUP_SLOT2]
                s0 = np.uint64(groups[g, _GROUP_STRIDE0])
                s1 = np.uint64(groups[g, _GROUP_STRIDE1])
                for k in range(m):
                    offset = np.uint64(slot_index[a0, k]) * s0
                    if ndim == 2:
                        offset += np.uint64(slot_index[a1, k])
                    elif ndim == 3:
                        offset += np.uint64(slot_index[a1, k]) * s1 + np.uint64(slot_index[a2, k])
                    cell_offset[k] = offset
                first_member = groups[g, _GROUP_FIRST]
                for row in range(first_member, first_member + groups[g, _GROUP_COUNT]):
                    c = members[row, _MEMBER_COMPONENT]
                    base = np.uint64(members[row, _MEMBER_BASE])
                    f = members[row, _MEMBER_FACTOR_ROW]
                    if ndim == 1:
                        for k in range(m):
                            i = base + cell_offset[k]
                            t = slot_fraction[a0, k]
                            value = values[i] + t * (values[i + _ONE] - values[i])
                            values_of[c, k] = value * work[f, k]
                    elif ndim == 2:
                        for k in range(m):
                            i = base + cell_offset[k]
                            upper = i + s0
                            u = slot_fraction[a1, k]
                            low = values[i] + u * (values[i + _ONE] - values[i])
                            high = values[upper] + u * (values[upper + _ONE] - values[upper])
                            t = slot_fraction[a0, k]
                            values_of[c, k] = (low + t * (high - low)) * work[f, k]
                    else:
                        for k in range(m):
                            i = base + cell_offset[k]
                            i01 = i + s1
                            i10 = i + s0
                            i11 = i10 + s1
                            w = slot_fraction[a2, k]
                            a = values[i] + w * (values[i + _ONE] - values[i])
                            b = values[i01] + w * (values[i01 + _ONE] - values[i01])
                            cc = values[i10] + w * (values[i10 + _ONE] - values[i10])
                            d = values[i11] + w * (values[i11 + _ONE] - values[i11])
                            u = slot_fraction[a1, k]
                            low = a + u * (b - a)
                            high = cc + u * (d - cc)
                            t = slot_fraction[a0, k]
                            values_of[c, k] = (low + t * (high - low)) * work[f, k]
            for row in range(n_grouped, n_early):
                _component_one_by_one(
                    tables,
                    build,
                    members,
                    row,
                    m,
                    work,
                    slot_index,
                    slot_fraction,
                    values_of,
                    lookup,
                )
            # Totals: each coefficient's running sum in build-up order.
            for coefficient in range(6):
                if m < _FEW_SLICES:
                    for k in range(m):
                        total = 0.0
                        for r in range(order_start[coefficient], order_start[coefficient + 1]):
                            total += values_of[order[r], k]
                        totals[coefficient, k] = total
                else:
                    for k in range(m):
                        totals[coefficient, k] = 0.0
                    for r in range(order_start[coefficient], order_start[coefficient + 1]):
                        c = order[r]
                        for k in range(m):
                            totals[coefficient, k] += values_of[c, k]
                target = build.total_slots[coefficient]  # read by the factors that follow
                for k in range(m):
                    work[target, k] = totals[coefficient, k]
            continue
        row = n_early + j - n_first - 1
        if j < n_derived:
            e = build.derived_expressions[j]
        elif j < n_first:
            e = build.early_expressions[j - n_derived]
        else:
            e = members[row, _MEMBER_FACTOR]
        _run_code(first_code[e], stop_code[e], code, lookup_args, tables, work, m, lookup, clamped)
        if j < n_first:
            continue
        _component_one_by_one(
            tables, build, members, row, m, work, slot_index, slot_fraction, values_of, lookup
        )
        c = members[row, _MEMBER_COMPONENT]
        coefficient = members[row, _MEMBER_COEFFICIENT]
        target = build.total_slots[coefficient]
        for k in range(m):
            totals[coefficient, k] += values_of[c, k]
            work[target, k] = totals[coefficient, k]
    if keep_components:
        for c in range(build.component_table.shape[0]):
            for k in range(m):
                components[c, k] = values_of[c, k]
    for k in range(m):
        if clamped[k]:
            flags[k] |= FLAG_TABLE_CLAMPED


@numba.njit(cache=True, parallel=True, error_model="numpy")
def evaluate_slices(tables, build, inputs, components, totals, flags):
    """Evaluate many slices in parallel: ``inputs`` (n_inputs, n) -> components (n_comp, n)."""
    n = inputs.shape[1]
    chunk = 256
    n_chunks = (n + chunk - 1) // chunk
    for block in numba.prange(n_chunks):
        start = block * chunk
        stop = min(n, start + chunk)
        scratch = make_block_scratch(tables, build, stop - start)
        evaluate_block(
            tables,
            build,
            inputs[:, start:stop],
            stop - start,
            components[:, start:stop],
            True,
            totals[:, start:stop],
            flags[start:stop],
            scratch,
            False,
        )
