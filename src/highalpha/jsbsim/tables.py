"""JSBSim ``<table>`` elements as highalpha tables, with JSBSim's lookup semantics kept exactly.

JSBSim interpolates linearly in each independent variable and holds the end values outside the
breakpoints (``FGTable::GetValue``), which is a highalpha table with the ``clamp`` policy. The
data layouts:

- 1-D: ``<tableData>`` lines ``key value``;
- 2-D: a first line of column keys, then lines ``row_key v1 v2 ...``; a table of one column is
  looked up by row only, one of one row by column only;
- 3-D and up: several ``<tableData breakPoint="k">`` sub-tables, interpolated linearly in the
  outer key (``lookup="table"``, ``axis3``, ...) between the sub-tables, end values held.

Sub-tables of a 3-D table may have different row and column breakpoints. The sub-tables are then
resampled on the union of their breakpoints, which is exact: a piecewise-multilinear function
with its ends held is multilinear inside every cell of a finer grid that contains all its
breakpoints, so interpolating the resampled values reproduces it. An axis with a single
breakpoint is dropped (the value does not depend on it).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from highalpha.jsbsim.xmltree import XmlNode

__all__ = ["JSBSimTableError", "TableData", "read_table_data", "resample"]


class JSBSimTableError(ValueError):
    """A ``<table>`` cannot be read; the message names the file, line and problem."""


class TableData:
    """A JSBSim table on a regular grid: one breakpoint array per axis and the values.

    Axis 0 is JSBSim's row, 1 its column, 2 its table breakpoint (and so on).
    """

    def __init__(self, axes: list[NDArray[np.float64]], values: NDArray[np.float64]) -> None:
        self.axes = axes
        self.values = values
        self.resampled = False


def _lines(node: XmlNode) -> list[list[float]]:
    rows = []
    for offset, line in enumerate(node.text.splitlines()):
        tokens = line.split()
        if not tokens:
            continue
        try:
            rows.append([float(t) for t in tokens])
        except ValueError:
            bad = next(t for t in tokens if not _is_number(t))
            # The text starts on the line of the start tag when it follows it directly.
            raise JSBSimTableError(
                f"{node.label}:{node.line + offset}: <tableData>: {bad!r} is not a number"
            ) from None
    if not rows:
        raise JSBSimTableError(f"{node.where}: <tableData> is empty")
    return rows


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _increasing(values: NDArray[np.float64], node: XmlNode, what: str) -> None:
    if np.any(np.diff(values) <= 0):
        raise JSBSimTableError(f"{node.where}: <tableData> {what} are not strictly increasing")


def _leaf(node: XmlNode) -> TableData:
    rows = _lines(node)
    first = len(rows[0])
    if len(rows) == 1 or len(rows[1]) != first + 1:
        # 1-D: every line "key value" (JSBSim's InferLeafDimension)
        if any(len(r) != 2 for r in rows):
            raise JSBSimTableError(
                f"{node.where}: <tableData> lines must all be 'key value' (1-D) or a line of "
                f"column keys followed by 'row_key values' lines (2-D)"
            )
        keys = np.array([r[0] for r in rows])
        _increasing(keys, node, "keys")
        return TableData([keys], np.array([r[1] for r in rows]))
    if any(len(r) != first + 1 for r in rows[1:]):
        raise JSBSimTableError(
            f"{node.where}: <tableData> 2-D rows must have {first + 1} numbers (row key and "
            f"{first} values)"
        )
    columns = np.array(rows[0])
    keys = np.array([r[0] for r in rows[1:]])
    _increasing(columns, node, "column keys")
    _increasing(keys, node, "row keys")
    return TableData([keys, columns], np.array([r[1:] for r in rows[1:]]))


def read_table_data(table: XmlNode) -> TableData:
    """The data of a ``<table>`` (or of a nested ``<tableData>``), regular grid, ends held."""
    children = table.findall("tableData")
    if table.tag == "tableData" and not children:
        return _leaf(table)
    if len(children) == 1 and table.tag != "tableData":
        return _leaf(children[0])
    if len(children) < 2:
        raise JSBSimTableError(f"{table.where}: <{table.tag}> has no <tableData>")
    keys, subtables = [], []
    for child in children:
        text = child.get("breakPoint")
        if not text:
            raise JSBSimTableError(f"{child.where}: <tableData> without breakPoint in a 3-D table")
        try:
            keys.append(float(text))
        except ValueError:
            raise JSBSimTableError(f"{child.where}: breakPoint {text!r} is not a number") from None
        subtables.append(read_table_data(child))
    outer = np.array(keys)
    _increasing(outer, table, "breakPoint values")
    dimensions = {len(s.axes) for s in subtables}
    if len(dimensions) != 1 or min(dimensions) < 2:
        raise JSBSimTableError(
            f"{table.where}: the sub-tables of a table with breakPoints must all be 2-D (or all "
            f"the same higher dimension)"
        )
    ndim = dimensions.pop()
    grids = [np.unique(np.concatenate([s.axes[k] for s in subtables])) for k in range(ndim)]
    resampled = any(not np.array_equal(s.axes[k], grids[k]) for s in subtables for k in range(ndim))
    stacked = np.stack([resample(s.axes, s.values, grids) for s in subtables], axis=-1)
    data = TableData([*grids, outer], stacked)
    data.resampled = resampled or any(s.resampled for s in subtables)
    return data


def _weights(own: NDArray[np.float64], targets: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """Lower index and fraction of each target in ``own`` (ends held; exact at breakpoints)."""
    if own.size == 1:
        return np.zeros(targets.size, np.int64), np.zeros(targets.size)
    cell = np.clip(np.searchsorted(own, targets, side="right") - 1, 0, own.size - 2)
    fraction = np.clip((targets - own[cell]) / (own[cell + 1] - own[cell]), 0.0, 1.0)
    return cell, fraction


def resample(
    axes: list[NDArray[np.float64]],
    values: NDArray[np.float64],
    targets: list[NDArray[np.float64]],
) -> NDArray[np.float64]:
    """Values of a clamped multilinear table at every point of the grid ``targets``.

    At a target that is one of the table's own breakpoints (or beyond its ends) the stored
    value is copied, so a table resampled on its own breakpoints comes back bit for bit.
    """
    out = np.asarray(values, dtype=float)
    for axis, (own, target) in enumerate(zip(axes, targets, strict=True)):
        cell, fraction = _weights(own, target)
        low = np.take(out, cell, axis=axis)
        if own.size == 1:
            out = low
            continue
        high = np.take(out, cell + 1, axis=axis)
        shape = [1] * out.ndim
        shape[axis] = -1
        t = fraction.reshape(shape)
        blended = low + t * (high - low)
        # Held ends and own breakpoints are copied, not recomputed: v + 1 * (w - v) need not
        # round to w.
        out = np.where(t == 1.0, high, np.where(t == 0.0, low, blended))
    return out
