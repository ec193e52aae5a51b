"""N-dimensional tables: named breakpoint sets, multilinear interpolation, out-of-range policy.

- :mod:`~highalpha.tables.table`: :class:`Table`, :class:`Breakpoints`, :class:`OutOfRange`.
- :mod:`~highalpha.tables.packed`: :class:`TableSet`, the one packed format (a set of tables in
  two flat arrays) and its builders.
- :mod:`~highalpha.tables.lookup`: the one compiled lookup (cell search, interpolation, snapping)
  that every compiled caller uses.
"""

from highalpha.tables.lookup import MAX_DIMENSIONS, interpolate_points, make_lookup_scratch
from highalpha.tables.packed import FlatArrays, TablePacker, TableSet, pack_tables
from highalpha.tables.table import Breakpoints, OutOfRange, Table, TableError, cell_of

__all__ = [
    "MAX_DIMENSIONS",
    "Breakpoints",
    "FlatArrays",
    "OutOfRange",
    "Table",
    "TableError",
    "TablePacker",
    "TableSet",
    "cell_of",
    "interpolate_points",
    "make_lookup_scratch",
    "pack_tables",
]
