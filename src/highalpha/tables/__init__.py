"""N-dimensional tables: named breakpoint sets, multilinear interpolation, out-of-range policy."""

from highalpha.tables.table import (
    MAX_DIMENSIONS,
    Breakpoints,
    OutOfRange,
    PackedTable,
    Table,
    TableError,
    cell_of,
    interpolate_packed,
    interpolate_point,
)

__all__ = [
    "MAX_DIMENSIONS",
    "Breakpoints",
    "OutOfRange",
    "PackedTable",
    "Table",
    "TableError",
    "cell_of",
    "interpolate_packed",
    "interpolate_point",
]
