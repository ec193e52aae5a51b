"""The compiled evaluator of a build-up: every component of the six coefficients, per slice.

The tables of a database and the build-up's expressions are one
:class:`~highalpha.expressions.Program` (two flat arrays, read by the one table lookup and the one
expression evaluator); what is specific to the build-up is a :class:`PackedBuildUp`. For each
slice:

1. copy the inputs into the variable vector and flag those outside their declared range;
2. decompose the body rates into wind-axis rotation and oscillatory parts (Kalviste);
3. evaluate the derived variables and every distinct table argument and total-free factor;
4. locate each distinct (argument, breakpoint set) pair once ("slots": alpha is located once per
   slice, not once per table);
5. evaluate every component, table value times its factor, in dependency order, summing totals.

:func:`evaluate_slice` serves one slice (the stack machine of
:func:`highalpha.expressions.evaluate`); :func:`evaluate_block` a block of slices as columns (block
code of :func:`highalpha.expressions.run_code`; each search and component group one loop over the
block) with caller-owned scratch from :func:`make_block_scratch` (the simulation steps a group of
vehicles with one block per RK stage); :func:`evaluate_slices` runs blocks in parallel
(Overdrive). All give the same numbers to the bit (the same operations in the same order).

The block plan (computed once, by :func:`plan_blocks`):

- one work array holds, one column per slice, the variables, the value of every expression, the
  constants, a row of ones and the temporaries of the block code;
- components whose tables are read at the same cells (same number of axes, same slots, same
  strides: the 24 alpha-only tables of the F-16, its 12 rotary tables, ...) form a cell group;
  the group's cell offset is computed once per slice, and each member is one tight, branch-free
  loop over the slices that stores its value;
- each coefficient's total is then summed over its components in build-up order (the order of
  :func:`evaluate_slice`'s running sums, so the same total to the bit), after which the
  components whose factor reads a total are evaluated in order, as in the slice kernel.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from highalpha.aero.rates import decompose_rates
from highalpha.expressions import (
    MAX_STACK,
    BlockLayout,
    Program,
    compile_block,
    evaluate,
    make_evaluator_scratch,
    run_code,
)
from highalpha.tables.lookup import (
    MAX_DIMENSIONS,
    STATUS_OUTSIDE,
    corners_1,
    corners_2,
    corners_3,
    gather,
    locate,
    locate_from,
    set_length,
    set_start,
    table_ndim,
    weights_1,
    weights_2,
    weights_3,
)
from highalpha.tables.packed import table_layout

#: Flag bits of a slice (bits 0..39 are "input k outside its declared range").
FLAG_NAN_INPUT = np.int64(1) << np.int64(62)
FLAG_TABLE_CLAMPED = np.int64(1) << np.int64(61)
FLAG_LOW_AIRSPEED = np.int64(1) << np.int64(60)
MAX_INPUTS = 40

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
_MEMBER_BASE = 1  # float offset of the table's first value
_MEMBER_FACTOR_ROW = 2  # work row of its factor (the row of ones without a factor)
_MEMBER_TABLE = 3  # -1: no table
_MEMBER_NDIM = 4
_MEMBER_FIRST_SLOT = 5  # into component_slots
_MEMBER_COEFFICIENT = 6
_MEMBER_CODE_FIRST = 7  # block code of a factor that reads a total
_MEMBER_CODE_STOP = 8
_MEMBER_WIDTH = 9
# Below this many slices the totals are summed slice by slice.
_FEW_SLICES = 4


class PackedBuildUp(NamedTuple):
    """The build-up as arrays: variables, slots, components and the block plan."""

    n_variables: int
    n_expressions: int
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
    # The block plan (:func:`plan_blocks`).
    block_code: np.ndarray  # three-address code: derived and early expressions, then late factors
    block_lookup_args: np.ndarray
    block_early_stop: int  # block_code[:block_early_stop] are the derived and early expressions
    block_rows: int  # rows of the work array
    block_constants: np.ndarray  # the program's constants ...
    block_constant_row: int  # ... in the work rows from here
    block_ones_row: int
    slot_argument_row: np.ndarray  # per slot: the work row of its argument
    groups: np.ndarray  # (n_groups, _GROUP_WIDTH)
    members: np.ndarray  # (n_members, _MEMBER_WIDTH): grouped, other early, late
    member_counts: np.ndarray  # groups, grouped members, early members, members
    order: np.ndarray  # each coefficient's total-free components in build-up order ...
    order_start: np.ndarray  # ... from order_start[c] to order_start[c + 1]


def plan_blocks(program: Program, fields: dict) -> dict:
    """The block-plan fields of a :class:`PackedBuildUp` whose other fields are ``fields``."""
    ints = program.ints
    n_variables = fields["n_variables"]
    n_expressions = max(fields["n_expressions"], 1)
    constants = program.constants()
    constant_row = n_variables + n_expressions
    ones_row = constant_row + max(constants.size, 1)
    rows = BlockLayout(
        constant_base=constant_row, temporary_base=ones_row + 1, expression_base=n_variables
    )
    table_of = fields["component_table"]
    factor_of = fields["component_factor"]
    late = fields["component_factor_late"]
    slot_start = fields["component_slot_start"]
    slots = fields["component_slots"]
    owner = fields["component_coefficient"]
    derived = [int(e) for e in fields["derived_expressions"]]
    early = derived + [int(e) for e in fields["early_expressions"]]
    late_members = [c for c in range(table_of.size) if late[c]]
    order = early + [int(factor_of[c]) for c in late_members]
    targets = {int(e): int(s) for e, s in zip(derived, fields["derived_slots"], strict=True)}
    block = compile_block(program, order, rows, targets)
    row_of = dict(zip(order, (int(r) for r in block.result_row), strict=True))
    code_of = {
        c: (block.first[len(early) + j], block.stop[len(early) + j])
        for j, c in enumerate(late_members)
    }

    def member(c: int) -> list[int]:
        table = int(table_of[c])
        factor = int(factor_of[c])
        first, stop = code_of.get(c, (0, 0))
        row = [0] * _MEMBER_WIDTH
        row[_MEMBER_COMPONENT] = c
        row[_MEMBER_TABLE] = table
        row[_MEMBER_FACTOR_ROW] = ones_row if factor < 0 else row_of[factor]
        row[_MEMBER_FIRST_SLOT] = int(slot_start[c])
        row[_MEMBER_COEFFICIENT] = int(owner[c])
        row[_MEMBER_CODE_FIRST], row[_MEMBER_CODE_STOP] = int(first), int(stop)
        if table >= 0:
            layout = table_layout(ints, table)
            row[_MEMBER_NDIM] = layout.ndim
            row[_MEMBER_BASE] = layout.values_start
        return row

    # Cell groups of the total-free components with tables of 1 to 3 axes.
    groups: dict[tuple[int, ...], list[int]] = {}
    for c in range(table_of.size):
        table = int(table_of[c])
        if late[c] or table < 0 or table_layout(ints, table).ndim > 3:
            continue
        layout = table_layout(ints, table)
        key = [0] * _GROUP_FIRST
        key[_GROUP_NDIM] = layout.ndim
        for axis in range(layout.ndim):
            key[_GROUP_SLOT0 + axis] = int(slots[slot_start[c] + axis])
        for axis in range(min(layout.ndim, 2)):
            key[_GROUP_STRIDE0 + axis] = layout.strides[axis]
        groups.setdefault(tuple(key), []).append(c)
    group_rows, member_rows = [], []
    for key, components in groups.items():
        group_rows.append([*key, len(member_rows), len(components)])
        member_rows += [member(c) for c in components]
    grouped = {c for components in groups.values() for c in components}
    n_grouped = len(member_rows)
    member_rows += [member(c) for c in range(table_of.size) if c not in grouped and not late[c]]
    n_early = len(member_rows)
    member_rows += [member(c) for c in late_members]
    total_free = [
        [c for c in range(table_of.size) if owner[c] == coefficient and not late[c]]
        for coefficient in range(6)
    ]

    def table(rows: list, width: int) -> np.ndarray:
        return np.array(rows or [[0] * width], dtype=np.int64).reshape(-1, width)

    return {
        "block_code": block.code,
        "block_lookup_args": block.lookup_args,
        "block_early_stop": int(block.stop[len(early) - 1]) if early else 0,
        "block_rows": rows.temporary_base + block.depth,
        "block_constants": np.array(constants if constants.size else [0.0]),
        "block_constant_row": constant_row,
        "block_ones_row": ones_row,
        "slot_argument_row": np.array(
            [row_of[int(e)] for e in fields["slot_argument"]] or [0], dtype=np.int64
        ),
        "groups": table(group_rows, _GROUP_WIDTH),
        "members": table(member_rows, _MEMBER_WIDTH),
        "member_counts": np.array(
            [len(group_rows), n_grouped, n_early, len(member_rows)], dtype=np.int64
        ),
        "order": np.array([c for part in total_free for c in part] or [0], dtype=np.int64),
        "order_start": np.cumsum([0] + [len(part) for part in total_free]).astype(np.int64),
    }


# --------------------------------------------------------------------------- one slice
@numba.njit(cache=True, inline="always", error_model="numpy")
def _inputs_and_rates(build, inputs, variables):
    """Inputs and reference constants into ``variables``, rate variables too; returns flags."""
    flags = np.int64(0)
    for k in range(inputs.shape[0]):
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
    return flags


@numba.njit(cache=True, inline="always", error_model="numpy")
def evaluate_slice(program, build, inputs, components, totals, scratch):
    """Evaluate one slice; ``inputs`` 1-D, ``components`` and ``totals`` filled. Returns flags.

    ``scratch`` is a :func:`make_scratch` tuple owned by the caller, so nothing is allocated.
    """
    variables, expressions, slot_index, slot_fraction, sf, si = scratch
    ints = program.ints
    floats = program.floats
    flags = _inputs_and_rates(build, inputs, variables)
    # Derived variables (into the variable vector), then every distinct table argument and
    # total-free factor once per slice (the lateral coefficients share theirs).
    n_derived = build.derived_slots.shape[0]
    for k in range(n_derived + build.early_expressions.shape[0]):
        e = (
            build.derived_expressions[k]
            if k < n_derived
            else build.early_expressions[k - n_derived]
        )
        value, clamped = evaluate(ints, floats, e, variables, sf, si)
        if k < n_derived:
            variables[build.derived_slots[k]] = value
        else:
            expressions[e] = value
        if clamped:
            flags |= FLAG_TABLE_CLAMPED
    for s in range(build.slot_argument.shape[0]):
        bp_set = build.slot_set[s]
        i, t, status = locate(
            floats,
            set_start(ints, bp_set),
            set_length(ints, bp_set),
            build.slot_policy[s],
            expressions[build.slot_argument[s]],
        )
        if status == STATUS_OUTSIDE:
            flags |= FLAG_TABLE_CLAMPED
        slot_index[s] = i
        slot_fraction[s] = t
    for c in range(6):
        totals[c] = 0.0
        variables[build.total_slots[c]] = 0.0
    # Components in two passes: those whose factor reads no total, then, in evaluation order,
    # those that read another coefficient's total (the order puts that coefficient first).
    for late_pass in range(2):
        for c in range(build.component_table.shape[0]):
            late = build.component_factor_late[c]
            if late != late_pass:
                continue
            table = build.component_table[c]
            value = 1.0
            if table >= 0:
                first = build.component_slot_start[c]
                for axis in range(table_ndim(ints, table)):
                    slot = build.component_slots[first + axis]
                    si[axis] = slot_index[slot]
                    sf[axis] = slot_fraction[slot]
                value = gather(ints, floats, table, si, sf)
            factor_expression = build.component_factor[c]
            if factor_expression >= 0:
                if late:
                    factor, clamped = evaluate(ints, floats, factor_expression, variables, sf, si)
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
    sf, si = make_evaluator_scratch(MAX_STACK)
    return (
        np.zeros(build.n_variables),
        np.zeros(max(build.n_expressions, 1)),
        np.zeros(n_slots, np.int64),
        np.zeros(n_slots),
        sf,
        si,
    )


# --------------------------------------------------------------------------- blocks of slices
@numba.njit(cache=True, error_model="numpy")
def make_block_scratch(program, build, capacity):
    """Caller-owned work arrays for :func:`evaluate_block` of up to ``capacity`` slices.

    Allocate it once (per thread) and pass it to every call: the block kernel then allocates
    nothing, and it keeps each slice column's table cells from one call to the next as the
    starting guess of the next search (a simulation's vehicles move little between calls).
    """
    n_slots = max(build.slot_argument.shape[0], 1)
    work = np.zeros((build.block_rows, capacity))
    for c in range(build.block_constants.shape[0]):
        work[build.block_constant_row + c, :] = build.block_constants[c]
    work[build.block_ones_row, :] = 1.0
    sf, si = make_evaluator_scratch(MAX_DIMENSIONS)
    return (
        work,
        np.zeros((n_slots, capacity), np.int64),
        np.zeros((n_slots, capacity)),
        np.zeros((max(build.component_table.shape[0], 1), capacity)),  # component values
        np.zeros(capacity, np.uint64),  # the cell offset of a group ...
        np.zeros((8, capacity)),  # ... and its corner weights
        np.zeros(capacity, np.bool_),
        np.zeros(8),  # rate variables of one slice
        sf,
        si,
    )


@numba.njit(cache=True, inline="always", error_model="numpy")
def _member_values(program, build, row, m, work, slot_index, slot_fraction, out, sf, si):
    """Values of member ``row`` (a table of any number of axes, or none) into its ``out`` row."""
    members = build.members
    c = members[row, _MEMBER_COMPONENT]
    factor_row = members[row, _MEMBER_FACTOR_ROW]
    table = members[row, _MEMBER_TABLE]
    if table < 0:
        for k in range(m):
            out[c, k] = work[factor_row, k]
        return
    ndim = members[row, _MEMBER_NDIM]
    first = members[row, _MEMBER_FIRST_SLOT]
    for k in range(m):
        for axis in range(ndim):
            slot = build.component_slots[first + axis]
            si[axis] = slot_index[slot, k]
            sf[axis] = slot_fraction[slot, k]
        out[c, k] = gather(program.ints, program.floats, table, si, sf) * work[factor_row, k]


@numba.njit(cache=True, inline="always", error_model="numpy")
def _group_values(
    values, groups, g, members, m, slot_index, slot_fraction, cell_offset, weights, work, out
):
    """Values of the members of cell group ``g``: the cell offset and corner weights once per
    slice, then one loop per member over the slices."""
    ndim = groups[g, _GROUP_NDIM]
    a0 = groups[g, _GROUP_SLOT0]
    a1 = groups[g, _GROUP_SLOT1]
    a2 = groups[g, _GROUP_SLOT2]
    s0 = np.uint64(groups[g, _GROUP_STRIDE0])
    s1 = np.uint64(groups[g, _GROUP_STRIDE1])
    for k in range(m):
        offset = np.uint64(slot_index[a0, k]) * s0
        if ndim == 1:
            weights[0, k], weights[1, k] = weights_1(slot_fraction[a0, k])
        elif ndim == 2:
            offset += np.uint64(slot_index[a1, k])
            weights[0, k], weights[1, k], weights[2, k], weights[3, k] = weights_2(
                slot_fraction[a0, k], slot_fraction[a1, k]
            )
        else:
            offset += np.uint64(slot_index[a1, k]) * s1 + np.uint64(slot_index[a2, k])
            w = weights_3(slot_fraction[a0, k], slot_fraction[a1, k], slot_fraction[a2, k])
            for c in range(8):
                weights[c, k] = w[c]
        cell_offset[k] = offset
    first = groups[g, _GROUP_FIRST]
    for row in range(first, first + groups[g, _GROUP_COUNT]):
        c = members[row, _MEMBER_COMPONENT]
        base = np.uint64(members[row, _MEMBER_BASE])
        f = members[row, _MEMBER_FACTOR_ROW]
        if ndim == 1:
            for k in range(m):
                value = corners_1(values, base + cell_offset[k], weights[0, k], weights[1, k])
                out[c, k] = value * work[f, k]
        elif ndim == 2:
            for k in range(m):
                value = corners_2(
                    values,
                    base + cell_offset[k],
                    s0,
                    weights[0, k],
                    weights[1, k],
                    weights[2, k],
                    weights[3, k],
                )
                out[c, k] = value * work[f, k]
        else:
            for k in range(m):
                value = corners_3(
                    values,
                    base + cell_offset[k],
                    s0,
                    s1,
                    weights[0, k],
                    weights[1, k],
                    weights[2, k],
                    weights[3, k],
                    weights[4, k],
                    weights[5, k],
                    weights[6, k],
                    weights[7, k],
                )
                out[c, k] = value * work[f, k]


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def evaluate_block(
    program, build, inputs, m, components, keep_components, totals, flags, scratch, guessed
):
    """Evaluate slices ``0..m-1`` (columns) at once: the block kernel of simulations and Overdrive.

    Same arithmetic in the same order as :func:`evaluate_slice` (tests hold them equal),
    organised so that each operation, table search and group of components is one tight loop
    over the block's slices (plan in :func:`plan_blocks`).

    Compiled on its own and called, not inlined: inlined, numba's passes over each caller (the
    parallel ones in particular) took most of the first compilation of the simulation step and
    of :func:`evaluate_slices` (534 s against 188 s for ``highalpha compile sim`` on one core;
    ``docs/validation/cold_start.md``). It allocates nothing and is compiled without numba's
    reference counting (``_nrt=False``): counted, the arrays of the program's and the build's
    named tuples cost atomic instructions at every call and in its loops (2.9 us a call and 283
    ns a slice in blocks of 50, against about 1.0 us and 250 ns without). A block of a few
    slices pays the call; a block of many does not notice it.

    Parameters
    ----------
    program, build
        ``model.compiled.program`` and ``.build``.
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
        :func:`make_block_scratch` of the same program and build, owned by the caller.
    guessed
        True: start each table search from the cell the same column had in the previous call
        (a simulation's lockstep vehicles); False: the counting search of
        :func:`~highalpha.tables.lookup.locate` (unrelated slices). The results are the same
        either way.
    """
    (
        work,
        slot_index,
        slot_fraction,
        values_of,
        cell_offset,
        corner_weights,
        clamped,
        rate_values,
        sf,
        si,
    ) = scratch
    ints = program.ints
    floats = program.floats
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
    code = build.block_code
    lookup_args = build.block_lookup_args
    members = build.members
    n_grouped = build.member_counts[1]
    n_early = build.member_counts[2]
    n_members = build.member_counts[3]
    # One loop over the block code, so that it is inlined once (compile time): part 0 runs the
    # derived variables and every distinct table argument and total-free factor, then the table
    # searches, the total-free components and the totals; each later part the factor of one
    # component that reads a total, in evaluation order (the order puts the coefficients they
    # read first), the component then added to its total.
    for part in range(1 + n_members - n_early):
        row = n_early + part - 1
        code_first = 0 if part == 0 else members[row, _MEMBER_CODE_FIRST]
        code_stop = build.block_early_stop if part == 0 else members[row, _MEMBER_CODE_STOP]
        run_code(ints, floats, code, lookup_args, work, code_first, code_stop, m, clamped, sf, si)
        if part > 0:
            _member_values(
                program, build, row, m, work, slot_index, slot_fraction, values_of, sf, si
            )
            c = members[row, _MEMBER_COMPONENT]
            coefficient = members[row, _MEMBER_COEFFICIENT]
            target = build.total_slots[coefficient]
            for k in range(m):
                totals[coefficient, k] += values_of[c, k]
                work[target, k] = totals[coefficient, k]
            continue
        for slot in range(build.slot_argument.shape[0]):
            bp_set = build.slot_set[slot]
            first = set_start(ints, bp_set)
            length = set_length(ints, bp_set)
            policy = build.slot_policy[slot]
            argument = build.slot_argument_row[slot]
            for k in range(m):
                x = work[argument, k]
                if guessed:
                    i, t, status = locate_from(
                        floats, first, length, policy, x, slot_index[slot, k]
                    )
                else:
                    i, t, status = locate(floats, first, length, policy, x)
                if status == STATUS_OUTSIDE:
                    clamped[k] = True
                slot_index[slot, k] = i
                slot_fraction[slot, k] = t
        # Total-free components: by cell group, then the others one by one.
        for g in range(build.member_counts[0]):
            _group_values(
                floats,
                build.groups,
                g,
                members,
                m,
                slot_index,
                slot_fraction,
                cell_offset,
                corner_weights,
                work,
                values_of,
            )
        for row in range(n_grouped, n_early):
            _member_values(
                program, build, row, m, work, slot_index, slot_fraction, values_of, sf, si
            )
        # Totals: each coefficient's running sum in build-up order.
        for coefficient in range(6):
            if m < _FEW_SLICES:
                for k in range(m):
                    total = 0.0
                    for r in range(
                        build.order_start[coefficient], build.order_start[coefficient + 1]
                    ):
                        total += values_of[build.order[r], k]
                    totals[coefficient, k] = total
            else:
                for k in range(m):
                    totals[coefficient, k] = 0.0
                for r in range(build.order_start[coefficient], build.order_start[coefficient + 1]):
                    c = build.order[r]
                    for k in range(m):
                        totals[coefficient, k] += values_of[c, k]
            target = build.total_slots[coefficient]  # read by the factors that follow
            for k in range(m):
                work[target, k] = totals[coefficient, k]
    if keep_components:
        for c in range(build.component_table.shape[0]):
            for k in range(m):
                components[c, k] = values_of[c, k]
    for k in range(m):
        if clamped[k]:
            flags[k] |= FLAG_TABLE_CLAMPED


@numba.njit(cache=True, parallel=True, error_model="numpy")
def evaluate_slices(program, build, inputs, components, totals, flags):
    """Evaluate many slices in parallel: ``inputs`` (n_inputs, n) -> components (n_comp, n)."""
    n = inputs.shape[1]
    chunk = 256
    n_chunks = (n + chunk - 1) // chunk
    for block in numba.prange(n_chunks):
        start = block * chunk
        stop = min(n, start + chunk)
        scratch = make_block_scratch(program, build, stop - start)
        evaluate_block(
            program,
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
