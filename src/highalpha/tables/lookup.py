"""The one compiled table lookup: cell search, multilinear interpolation, snapping (numba).

Every compiled caller (a :class:`~highalpha.tables.Table`'s evaluation, the build-up kernel, the
expression evaluator's ``LOOKUP``, DAVE-ML functions, the engine thrust) reads a
:class:`~highalpha.tables.TableSet` (or a structure embedding one) through these functions.

Cell search, on one axis with breakpoints ``x_0 < ... < x_(n-1)``: the cell is
``i = #{j in 1..n-2 : x_j <= x}`` (so ``0 <= i <= n-2``; end cells outside) and the fraction
``t = (x - x_i) / (x_(i+1) - x_i)``, held to ``0..1`` unless the axis extrapolates. Short axes
(``n <= 64``, every aerodynamic table) count without a data-dependent branch (the loop
vectorises); longer ones bisect. :func:`locate_from` finds the same cell by walking from a guess
(the previous cell of a simulated vehicle). A NaN coordinate gives cell 0 and fraction NaN, so the
interpolated value is NaN.

Interpolation in the cell: the sum over its ``2**ndim`` corners of the corner value times its
weight, the product over the axes of ``t`` (upper corner) or ``1 - t`` (lower corner). The
weights are built axis by axis, each one ``w`` splitting into ``w - w t`` and ``w t``, and the
sum runs over the corners in the order of that doubling (corner ``c`` is upper on axis ``k``
when bit ``k`` of ``c`` is set). This gives the corner values exactly at ``t = 0`` and ``t = 1``
(at every breakpoint, and at the end values an axis holds). Written out for 1 to 3 axes
(:func:`weights_1` .. ``_3`` and :func:`corners_1` .. ``_3``, which a caller that reads several
tables at the same cells uses to compute the weights once), and as a loop for more. Value
offsets are unsigned (uint64): the index arithmetic then has no negative-index wraparound.

Status of a lookup: 0 inside, 1 if a coordinate was outside its breakpoints (the value held or
extrapolated by the axis' policy; an ``error`` axis is held and the caller decides to raise),
2 if a coordinate was NaN.

Scratch: lookups of any dimension take caller-owned arrays from :func:`make_lookup_scratch`
(cells and corner offsets; fractions and corner weights), so a lookup allocates nothing.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from highalpha.tables.packed import (
    T_AXIS_POLICY,
    T_AXIS_SET,
    T_AXIS_STRIDE,
    T_SET_LENGTH,
    T_SET_START,
    T_TABLE_AXIS,
    T_TABLE_NDIM,
    T_TABLE_VALUES,
    TableSet,
)

__all__ = [
    "LOOKUP_SCRATCH_SIZE",
    "MAX_DIMENSIONS",
    "POLICY_CLAMP",
    "POLICY_ERROR",
    "POLICY_EXTRAPOLATE",
    "SNAP_CEILING",
    "SNAP_DISCRETE",
    "SNAP_FLOOR",
    "STATUS_INSIDE",
    "STATUS_NAN",
    "STATUS_OUTSIDE",
    "axis_policy",
    "axis_set",
    "axis_stride",
    "corner_set",
    "corner_weights_points",
    "corners_1",
    "corners_2",
    "corners_3",
    "gather",
    "gather_2",
    "interpolate_1",
    "interpolate_2",
    "interpolate_3",
    "interpolate_points",
    "locate",
    "locate_axis",
    "locate_from",
    "lookup",
    "lookup_point",
    "make_lookup_scratch",
    "same_cells",
    "set_length",
    "set_start",
    "snap",
    "table_ndim",
    "table_values",
    "weights_1",
    "weights_2",
    "weights_3",
]

#: Largest number of axes a table may have (the size of the lookup scratch).
MAX_DIMENSIONS = 8
#: Entries of each lookup scratch array: per-axis cells/fractions, then corner offsets/weights.
LOOKUP_SCRATCH_SIZE = MAX_DIMENSIONS + (1 << MAX_DIMENSIONS)
#: Axis policy codes (:attr:`OutOfRange.code`): hold the end values, extend the end cells
#: linearly, hold and report (the caller raises).
POLICY_CLAMP, POLICY_EXTRAPOLATE, POLICY_ERROR = 0, 1, 2
STATUS_INSIDE, STATUS_OUTSIDE, STATUS_NAN = 0, 1, 2
#: Modes of :func:`snap`.
SNAP_FLOOR, SNAP_CEILING, SNAP_DISCRETE = 0, 1, 2
#: Batches at least this large are interpolated on all threads.
PARALLEL_THRESHOLD = 20_000
#: Axes longer than this are searched by bisection.
_COUNTING_LIMIT = 64
_ONE = np.uint64(1)


# --------------------------------------------------------------------------- the packed format
@numba.njit(cache=True, inline="always")
def table_ndim(ints, table):
    """Number of axes of ``table``."""
    return ints[ints[T_TABLE_NDIM] + table]


@numba.njit(cache=True, inline="always")
def table_values(ints, table):
    """Float offset of the first value of ``table``."""
    return ints[ints[T_TABLE_VALUES] + table]


@numba.njit(cache=True, inline="always")
def axis_set(ints, table, axis):
    """Breakpoint set of axis ``axis`` of ``table``."""
    return ints[ints[T_AXIS_SET] + ints[ints[T_TABLE_AXIS] + table] + axis]


@numba.njit(cache=True, inline="always")
def axis_stride(ints, table, axis):
    """Stride (in values) of axis ``axis`` of ``table``."""
    return ints[ints[T_AXIS_STRIDE] + ints[ints[T_TABLE_AXIS] + table] + axis]


@numba.njit(cache=True, inline="always")
def axis_policy(ints, table, axis):
    """Out-of-range policy code of axis ``axis`` of ``table``."""
    return ints[ints[T_AXIS_POLICY] + ints[ints[T_TABLE_AXIS] + table] + axis]


@numba.njit(cache=True, inline="always")
def set_start(ints, bp_set):
    """Float offset of the first breakpoint of set ``bp_set``."""
    return ints[ints[T_SET_START] + bp_set]


@numba.njit(cache=True, inline="always")
def set_length(ints, bp_set):
    """Number of breakpoints of set ``bp_set``."""
    return ints[ints[T_SET_LENGTH] + bp_set]


@numba.njit(cache=True, inline="always")
def same_cells(ints, a, b):
    """True when tables ``a`` and ``b`` have the same sets and policies (one search serves)."""
    ndim = table_ndim(ints, a)
    if table_ndim(ints, b) != ndim:
        return False
    for axis in range(ndim):
        if axis_set(ints, a, axis) != axis_set(ints, b, axis):
            return False
        if axis_policy(ints, a, axis) != axis_policy(ints, b, axis):
            return False
    return True


def make_lookup_scratch() -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Caller-owned scratch of a lookup: (cells and corner offsets, fractions and weights)."""
    return np.zeros(LOOKUP_SCRATCH_SIZE, np.int64), np.zeros(LOOKUP_SCRATCH_SIZE)


# --------------------------------------------------------------------------- cell search
@numba.njit(cache=True, inline="always", error_model="numpy")
def _fraction(breakpoints, start, cell, policy, x):
    left = breakpoints[start + cell]
    fraction = (x - left) / (breakpoints[start + cell + 1] - left)
    if policy != POLICY_EXTRAPOLATE:  # clamp (and error, whose value is not used): hold
        fraction = min(max(fraction, 0.0), 1.0)
    return fraction


@numba.njit(cache=True, inline="always", error_model="numpy")
def locate(breakpoints, start, length, policy, x):
    """Cell, fraction and status of ``x`` on the set ``breakpoints[start:start + length]``."""
    if x != x:
        return 0, np.nan, STATUS_NAN
    status = STATUS_INSIDE
    if x < breakpoints[start] or x > breakpoints[start + length - 1]:
        status = STATUS_OUTSIDE
    cell = 0
    if length <= _COUNTING_LIMIT:
        # Count the interior breakpoints <= x: no data-dependent branch, and it vectorises,
        # where a bisection's branches mispredict on scattered points.
        for j in range(start + 1, start + length - 1):
            cell += breakpoints[j] <= x
    else:
        n = length - 1
        while n > 1:
            half = n >> 1
            if breakpoints[start + cell + half] <= x:
                cell += half
            n -= half
    return cell, _fraction(breakpoints, start, cell, policy, x), status


@numba.njit(cache=True, inline="always", error_model="numpy")
def locate_from(breakpoints, start, length, policy, x, guess):
    """:func:`locate` by walking from the cell ``guess``: the same cell, fraction and status.

    The cell is the number of interior breakpoints ``<= x``, so walking up while the next
    breakpoint is ``<= x`` and down while this one is ``> x`` ends on it from any start; a
    guess from the previous call is usually right or one off.
    """
    if x != x:
        return 0, np.nan, STATUS_NAN
    status = STATUS_INSIDE
    if x < breakpoints[start] or x > breakpoints[start + length - 1]:
        status = STATUS_OUTSIDE
    top = max(length - 2, 0)
    cell = min(max(guess, 0), top)
    while cell < top and breakpoints[start + cell + 1] <= x:
        cell += 1
    while cell > 0 and breakpoints[start + cell] > x:
        cell -= 1
    return cell, _fraction(breakpoints, start, cell, policy, x), status


@numba.njit(cache=True, inline="always", error_model="numpy")
def snap(breakpoints, start, length, mode, x):
    """``x`` moved onto a breakpoint of the set: floor, ceiling or discrete (nearest).

    Floor: the last breakpoint ``<= x`` (the first below them all); ceiling: the first
    ``>= x`` (the last above them all); discrete: the nearest, an exact midpoint going to the
    higher one. NaN stays NaN.
    """
    if x != x:
        return x
    last = start + length - 1
    if mode == SNAP_FLOOR:
        index = start
        for j in range(start + 1, last + 1):
            index += breakpoints[j] <= x
        return breakpoints[index]
    if mode == SNAP_CEILING:
        index = start
        for j in range(start, last):
            index += breakpoints[j] < x
        return breakpoints[index]
    if x <= breakpoints[start]:
        return breakpoints[start]
    if x >= breakpoints[last]:
        return breakpoints[last]
    lower = start
    for j in range(start + 1, last):
        lower += breakpoints[j] <= x
    below = breakpoints[lower]
    above = breakpoints[lower + 1]
    return above if x - below >= above - x else below


# --------------------------------------------------------------------------- interpolation
@numba.njit(cache=True, inline="always", error_model="numpy")
def weights_1(t0):
    """Corner weights of a 1-D cell (corner order of :func:`gather`)."""
    return 1.0 - t0, t0


@numba.njit(cache=True, inline="always", error_model="numpy")
def weights_2(t0, t1):
    """Corner weights of a 2-D cell: corner ``c`` is upper on axis ``k`` if bit ``k`` is set."""
    a0, a1 = weights_1(t0)
    return a0 - a0 * t1, a1 - a1 * t1, a0 * t1, a1 * t1


@numba.njit(cache=True, inline="always", error_model="numpy")
def weights_3(t0, t1, t2):
    """Corner weights of a 3-D cell (corner order of :func:`weights_2`)."""
    c0, c1, c2, c3 = weights_2(t0, t1)
    return (
        c0 - c0 * t2,
        c1 - c1 * t2,
        c2 - c2 * t2,
        c3 - c3 * t2,
        c0 * t2,
        c1 * t2,
        c2 * t2,
        c3 * t2,
    )


@numba.njit(cache=True, inline="always", error_model="numpy")
def corners_1(values, i, w0, w1):
    """Weighted sum over the corners of the 1-D cell at unsigned offset ``i``."""
    total = 0.0
    total += w0 * values[i]
    total += w1 * values[i + _ONE]
    return total


@numba.njit(cache=True, inline="always", error_model="numpy")
def corners_2(values, i, s0, w0, w1, w2, w3):
    """Weighted sum over the corners of the 2-D cell at ``i``; ``s0`` the first axis' stride."""
    i1 = i + s0
    total = 0.0
    total += w0 * values[i]
    total += w1 * values[i1]
    total += w2 * values[i + _ONE]
    total += w3 * values[i1 + _ONE]
    return total


@numba.njit(cache=True, inline="always", error_model="numpy")
def corners_3(values, i, s0, s1, w0, w1, w2, w3, w4, w5, w6, w7):
    """Weighted sum over the corners of the 3-D cell at ``i``; strides ``s0``, ``s1`` (and 1)."""
    i1 = i + s0
    i2 = i + s1
    i3 = i1 + s1
    total = 0.0
    total += w0 * values[i]
    total += w1 * values[i1]
    total += w2 * values[i2]
    total += w3 * values[i3]
    total += w4 * values[i + _ONE]
    total += w5 * values[i1 + _ONE]
    total += w6 * values[i2 + _ONE]
    total += w7 * values[i3 + _ONE]
    return total


@numba.njit(cache=True, inline="always", error_model="numpy")
def interpolate_1(values, i, t0):
    """Linear value in the 1-D cell at unsigned offset ``i``."""
    w0, w1 = weights_1(t0)
    return corners_1(values, i, w0, w1)


@numba.njit(cache=True, inline="always", error_model="numpy")
def interpolate_2(values, i, s0, t0, t1):
    """Bilinear value in the 2-D cell at unsigned offset ``i``."""
    w0, w1, w2, w3 = weights_2(t0, t1)
    return corners_2(values, i, s0, w0, w1, w2, w3)


@numba.njit(cache=True, inline="always", error_model="numpy")
def interpolate_3(values, i, s0, s1, t0, t1, t2):
    """Trilinear value in the 3-D cell at unsigned offset ``i``."""
    w0, w1, w2, w3, w4, w5, w6, w7 = weights_3(t0, t1, t2)
    return corners_3(values, i, s0, s1, w0, w1, w2, w3, w4, w5, w6, w7)


@numba.njit(cache=True, inline="always", error_model="numpy")
def locate_axis(ints, floats, table, axis, x):
    """:func:`locate` of ``x`` on axis ``axis`` of ``table`` (its set and policy)."""
    bp_set = axis_set(ints, table, axis)
    return locate(
        floats, set_start(ints, bp_set), set_length(ints, bp_set), axis_policy(ints, table, axis), x
    )


@numba.njit(cache=True, inline="always", error_model="numpy")
def gather_2(ints, floats, table, i0, t0, i1, t1):
    """Value of the two-axis ``table`` in the cell ``(i0, i1)`` at fractions ``(t0, t1)``."""
    s0 = np.uint64(axis_stride(ints, table, 0))
    i = np.uint64(table_values(ints, table)) + np.uint64(i0) * s0 + np.uint64(i1)
    return interpolate_2(floats, i, s0, t0, t1)


@numba.njit(cache=True, inline="always", error_model="numpy")
def gather(ints, floats, table, scratch_ints, scratch_floats):
    """Value of ``table`` in the cell whose per-axis cells and fractions are in the scratch."""
    ndim = table_ndim(ints, table)
    first_axis = ints[ints[T_TABLE_AXIS] + table]
    o_stride = ints[T_AXIS_STRIDE] + first_axis
    base = np.uint64(table_values(ints, table))
    if ndim == 1:
        return interpolate_1(floats, base + np.uint64(scratch_ints[0]), scratch_floats[0])
    if ndim == 2:
        return gather_2(
            ints,
            floats,
            table,
            scratch_ints[0],
            scratch_floats[0],
            scratch_ints[1],
            scratch_floats[1],
        )
    if ndim == 3:
        s0 = np.uint64(ints[o_stride])
        s1 = np.uint64(ints[o_stride + 1])
        i = (
            base
            + np.uint64(scratch_ints[0]) * s0
            + np.uint64(scratch_ints[1]) * s1
            + np.uint64(scratch_ints[2])
        )
        return interpolate_3(
            floats, i, s0, s1, scratch_floats[0], scratch_floats[1], scratch_floats[2]
        )
    corners = corner_set(ints, table, scratch_ints, scratch_floats)
    total = 0.0
    for c in range(MAX_DIMENSIONS, MAX_DIMENSIONS + corners):
        total += scratch_floats[c] * floats[base + np.uint64(scratch_ints[c])]
    return total


@numba.njit(cache=True, inline="always", error_model="numpy")
def corner_set(ints, table, scratch_ints, scratch_floats):
    """Offsets (from the table's first value) and weights of the cell's ``2**ndim`` corners.

    Reads the per-axis cells and fractions from the scratch and writes the corners after them
    (from entry :data:`MAX_DIMENSIONS` on), doubling the set axis by axis (weight ``w`` ->
    ``w - w t``, ``w t``); returns the number of corners.
    """
    ndim = table_ndim(ints, table)
    o_stride = ints[T_AXIS_STRIDE] + ints[ints[T_TABLE_AXIS] + table]
    first = MAX_DIMENSIONS
    scratch_floats[first] = 1.0
    scratch_ints[first] = 0
    corners = 1
    for axis in range(ndim):
        step = ints[o_stride + axis]
        t = scratch_floats[axis]
        shift = scratch_ints[axis] * step
        for c in range(first, first + corners):
            w = scratch_floats[c]
            scratch_floats[c + corners] = w * t
            scratch_ints[c + corners] = scratch_ints[c] + shift + step
            scratch_floats[c] = w - w * t
            scratch_ints[c] = scratch_ints[c] + shift
        corners *= 2
    return corners


@numba.njit(cache=True, error_model="numpy")
def corner_weights_points(ints, floats, table, points, indices, weights):
    """Corner offsets and weights of ``table`` at ``points`` (ndim, n) into (n, 2**ndim) arrays.

    The value at a point is ``sum(weights[k] * values[indices[k]])`` over its corners, with the
    table's values flat from its first one (what :meth:`Table.corner_weights` returns).
    """
    ndim = points.shape[0]
    scratch_ints = np.empty(LOOKUP_SCRATCH_SIZE, np.int64)
    scratch_floats = np.empty(LOOKUP_SCRATCH_SIZE)
    for k in range(points.shape[1]):
        for axis in range(ndim):
            cell, fraction, _ = locate_axis(ints, floats, table, axis, points[axis, k])
            scratch_ints[axis] = cell
            scratch_floats[axis] = fraction
        corners = corner_set(ints, table, scratch_ints, scratch_floats)
        for c in range(corners):
            indices[k, c] = scratch_ints[MAX_DIMENSIONS + c]
            weights[k, c] = scratch_floats[MAX_DIMENSIONS + c]


@numba.njit(cache=True, inline="always", error_model="numpy")
def lookup(ints, floats, table, coordinates, first, scratch_ints, scratch_floats):
    """Value and status of ``table`` at ``coordinates[first:first + ndim]``.

    ``coordinates`` may be one of the scratch arrays if ``first`` is past the scratch entries
    the lookup uses (the expression evaluator keeps its stack there).
    """
    ndim = table_ndim(ints, table)
    first_axis = ints[ints[T_TABLE_AXIS] + table]
    status = STATUS_INSIDE
    for axis in range(ndim):
        a = first_axis + axis
        bp_set = ints[ints[T_AXIS_SET] + a]
        cell, fraction, s = locate(
            floats,
            set_start(ints, bp_set),
            set_length(ints, bp_set),
            ints[ints[T_AXIS_POLICY] + a],
            coordinates[first + axis],
        )
        status = max(status, s)
        scratch_ints[axis] = cell
        scratch_floats[axis] = fraction
    return gather(ints, floats, table, scratch_ints, scratch_floats), status


@numba.njit(cache=True, error_model="numpy")
def lookup_point(ints, floats, table, point, scratch_ints, scratch_floats):
    """:func:`lookup` at ``point`` (one coordinate per axis), as a call (for Python callers)."""
    return lookup(ints, floats, table, point, 0, scratch_ints, scratch_floats)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _interpolate_chunk(ints, floats, table, points, out, status, start, stop):
    ndim = points.shape[0]
    point = np.empty(ndim)
    scratch_ints = np.empty(LOOKUP_SCRATCH_SIZE, np.int64)
    scratch_floats = np.empty(LOOKUP_SCRATCH_SIZE)
    for k in range(start, stop):
        for axis in range(ndim):
            point[axis] = points[axis, k]
        out[k], status[k] = lookup(ints, floats, table, point, 0, scratch_ints, scratch_floats)


_CHUNK = 4096  # points per chunk: each chunk allocates its scratch once


@numba.njit(cache=True, parallel=True, error_model="numpy")
def _interpolate_parallel(ints, floats, table, points, out, status):
    n = points.shape[1]
    for c in numba.prange((n + _CHUNK - 1) // _CHUNK):
        _interpolate_chunk(
            ints, floats, table, points, out, status, c * _CHUNK, min(n, (c + 1) * _CHUNK)
        )


@numba.njit(cache=True, error_model="numpy")
def _interpolate_serial(ints, floats, table, points, out, status):
    _interpolate_chunk(ints, floats, table, points, out, status, 0, points.shape[1])


def interpolate_points(
    tables: TableSet, table: int, points: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Values and statuses of ``table`` at ``points`` of shape ``(ndim, n)``."""
    n = points.shape[1]
    out = np.empty(n)
    status = np.empty(n, np.int64)
    # Waking the thread pool costs more than a few thousand lookups (and is erratic on a busy
    # machine), so small batches run on the calling thread.
    kernel = _interpolate_parallel if n >= PARALLEL_THRESHOLD else _interpolate_serial
    kernel(tables.ints, tables.floats, table, points, out, status)
    return out, status
