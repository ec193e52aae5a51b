"""The one packed format of tables: a set of tables in two flat arrays, for compiled code.

A :class:`TableSet` holds any number of tables (a single :class:`~highalpha.tables.Table` packs as
a set of one) in an int64 and a float64 array. The int array starts with a fixed header
(``T_*``: counts and the offsets of the sections); the float array holds every table's values in
C order and every breakpoint set once (tables that share a set, by name and values, share its
entry, so a compiled caller can locate a coordinate on it once for all of them). Offsets in the
header and the sections are absolute (indices into the whole arrays), so a larger structure can
embed a table set: it writes the table header at the start of its own header and the sections
anywhere after (:class:`FlatArrays`), and the compiled lookup (:mod:`highalpha.tables.lookup`)
reads it as it reads a bare set. The expression programs of :mod:`highalpha.expressions` are
built that way.

Sections (int64 unless noted), indexed by set ``s``, table ``t`` or table axis ``a``
(``a = first_axis(t) + k`` for the table's axis ``k``):

- per set: ``set_start[s]`` (float offset of its first breakpoint), ``set_length[s]``;
- per table: ``table_values[t]`` (float offset of its first value), ``table_ndim[t]``,
  ``table_axis[t]`` (its first axis);
- per table axis: ``axis_set[a]``, ``axis_stride[a]`` (elements; the last axis has stride 1),
  ``axis_policy[a]`` (:attr:`~highalpha.tables.OutOfRange.code`);
- floats: values, then breakpoints.

Breakpoint sets of one value are allowed here (an axis needs two, :class:`Breakpoints` checks
that): a caller may store the breakpoints it snaps to (DAVE-ML's floor/ceiling/discrete modes).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from highalpha.tables.table import Table

__all__ = [
    "TABLE_HEADER_SIZE",
    "FlatArrays",
    "PackedTableLayout",
    "TablePacker",
    "TableSet",
    "pack_tables",
    "table_layout",
]

# Header of the int array: counts, then section offsets (into the int array).
T_N_TABLES, T_N_SETS = 0, 1
T_SET_START, T_SET_LENGTH = 2, 3
T_TABLE_VALUES, T_TABLE_NDIM, T_TABLE_AXIS = 4, 5, 6
T_AXIS_SET, T_AXIS_STRIDE, T_AXIS_POLICY = 7, 8, 9
#: Ints the table header takes at the start of any structure that embeds a table set.
TABLE_HEADER_SIZE = 10


class TableSet(NamedTuple):
    """Tables in flat arrays (see the module docstring); what the compiled lookup reads."""

    ints: NDArray[np.int64]
    floats: NDArray[np.float64]


class PackedTableLayout(NamedTuple):
    """Where one packed table is (:func:`table_layout`)."""

    values_start: int  # float offset of its first value
    sets: tuple[int, ...]  # breakpoint set of each axis
    strides: tuple[int, ...]
    policies: tuple[int, ...]

    @property
    def ndim(self) -> int:
        """Number of axes."""
        return len(self.sets)


def table_layout(ints: NDArray[np.int64], table: int) -> PackedTableLayout:
    """The layout of table ``table`` in the int array of a packed set (for planning code)."""
    first = int(ints[ints[T_TABLE_AXIS] + table])
    ndim = int(ints[ints[T_TABLE_NDIM] + table])

    def axes(slot: int) -> tuple[int, ...]:
        start = int(ints[slot]) + first
        return tuple(int(v) for v in ints[start : start + ndim])

    return PackedTableLayout(
        int(ints[ints[T_TABLE_VALUES] + table]),
        axes(T_AXIS_SET),
        axes(T_AXIS_STRIDE),
        axes(T_AXIS_POLICY),
    )


class FlatArrays:
    """Builds the two flat arrays of a packed structure: a fixed int header, then sections.

    Parameters
    ----------
    header_size
        Ints reserved at the start for counts and section offsets; each layer of the structure
        owns a fixed range of them (the table set the first :data:`TABLE_HEADER_SIZE`).
    """

    def __init__(self, header_size: int) -> None:
        self.header = np.zeros(header_size, dtype=np.int64)
        self._ints: list[NDArray[np.int64]] = [self.header]
        self._floats: list[NDArray[np.float64]] = []
        self._n_ints = header_size
        self._n_floats = 0

    def set(self, slot: int, value: int) -> None:
        """Store a count in the header."""
        self.header[slot] = value

    def int_section(self, slot: int, values: ArrayLike) -> int:
        """Append an int section; its offset goes to header ``slot`` and is returned."""
        array = np.asarray(values, dtype=np.int64).ravel()
        self.header[slot] = self._n_ints
        self._ints.append(array)
        self._n_ints += array.size
        return self._n_ints - array.size

    def float_section(self, slot: int | None, values: ArrayLike) -> int:
        """Append a float section (offset to header ``slot`` unless None); returns its offset."""
        array = np.asarray(values, dtype=np.float64).ravel()
        offset = self._n_floats
        if slot is not None:
            self.header[slot] = offset
        self._floats.append(array)
        self._n_floats += array.size
        return offset

    @property
    def n_floats(self) -> int:
        """Floats appended so far (the offset the next float section gets)."""
        return self._n_floats

    def finish(self) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """The int and float arrays (the float one never empty: numba wants a typed array)."""
        floats = np.concatenate(self._floats) if self._n_floats else np.zeros(1)
        return np.concatenate(self._ints), floats


class TablePacker:
    """Collects tables (and extra breakpoint sets) into one :class:`TableSet`.

    Breakpoint sets are shared between tables whose axes have the same set name and values.
    """

    def __init__(self) -> None:
        self._sets: list[NDArray[np.float64]] = []
        self._set_keys: dict[tuple[str | None, bytes], int] = {}
        self._values: list[NDArray[np.float64]] = []
        self._table_ndim: list[int] = []
        self._table_axis: list[int] = []
        self._axis_set: list[int] = []
        self._axis_stride: list[int] = []
        self._axis_policy: list[int] = []

    @property
    def n_tables(self) -> int:
        """Tables added so far (the index the next one gets)."""
        return len(self._table_ndim)

    def ndim(self, table: int) -> int:
        """Number of axes of table ``table``."""
        return self._table_ndim[table]

    def add_breakpoints(self, values: ArrayLike, name: str | None = None) -> int:
        """Index of the breakpoint set with these values (and name), added if new."""
        array = np.ascontiguousarray(values, dtype=np.float64).ravel()
        if array.size == 0:
            raise ValueError("a breakpoint set needs at least one value")
        key = (name, array.tobytes())
        if key not in self._set_keys:
            self._set_keys[key] = len(self._sets)
            self._sets.append(array)
        return self._set_keys[key]

    def add(self, table: Table) -> int:
        """Add a table; returns its index in the set."""
        values = np.ascontiguousarray(table.values, dtype=np.float64)
        strides = np.array(values.strides, dtype=np.int64) // values.itemsize
        self._table_ndim.append(table.ndim)
        self._table_axis.append(len(self._axis_set))
        for axis, stride, policy in zip(table.axes, strides, table.out_of_range, strict=True):
            self._axis_set.append(self.add_breakpoints(axis.values, axis.name))
            self._axis_stride.append(int(stride))
            self._axis_policy.append(policy.code)
        self._values.append(values.ravel())
        return len(self._table_ndim) - 1

    def write(self, flat: FlatArrays) -> None:
        """Write the table header (slots ``0 .. TABLE_HEADER_SIZE - 1``) and sections."""
        value_start = flat.n_floats
        starts = []
        for values in self._values:
            starts.append(value_start)
            value_start += values.size
        for values in self._values:
            flat.float_section(None, values)
        set_start = []
        for points in self._sets:
            set_start.append(flat.float_section(None, points))
        flat.set(T_N_TABLES, len(self._table_ndim))
        flat.set(T_N_SETS, len(self._sets))
        flat.int_section(T_SET_START, set_start)
        flat.int_section(T_SET_LENGTH, [points.size for points in self._sets])
        flat.int_section(T_TABLE_VALUES, starts)
        flat.int_section(T_TABLE_NDIM, self._table_ndim)
        flat.int_section(T_TABLE_AXIS, self._table_axis)
        flat.int_section(T_AXIS_SET, self._axis_set)
        flat.int_section(T_AXIS_STRIDE, self._axis_stride)
        flat.int_section(T_AXIS_POLICY, self._axis_policy)

    def pack(self) -> TableSet:
        """The tables as a bare :class:`TableSet`."""
        flat = FlatArrays(TABLE_HEADER_SIZE)
        self.write(flat)
        return TableSet(*flat.finish())


def pack_tables(tables: Iterable[Table]) -> TableSet:
    """Pack tables (indexed in the order given) into one :class:`TableSet`."""
    packer = TablePacker()
    for table in tables:
        packer.add(table)
    return packer.pack()
