"""DAVE-ML breakpoint sets, gridded and ungridded tables, and the functions that look them up.

Semantics implemented (DAVE-ML 2.0 / AIAA S-119, DAVEfunc.dtd comments):

- Gridded data are stored with the **last** breakpoint set varying fastest (C order), one
  breakpoint set per ``independentVarRef`` of the function, in the same order.
- ``independentVarRef min= max=`` limit the independent variable before the lookup, in addition
  to any ``minValue``/``maxValue`` of the variable itself.
- ``extrapolate`` (per independent variable): ``neither`` (default) holds the end values;
  ``min`` extends the first cell linearly below the first breakpoint; ``max`` extends the last cell
  above the last breakpoint; ``both`` does both. The project's :class:`highalpha.tables.Table`
  does the interpolation; a one-sided policy is obtained by clamping the other side here first.
- ``interpolate``: ``linear`` (default, multilinear); ``floor`` holds the value of the breakpoint
  at or below the input; ``ceiling`` takes the value of the breakpoint at or above it as soon as
  the input exceeds a breakpoint; ``discrete`` takes the nearest breakpoint, an exact midpoint
  going to the higher one. (The DTD's comment on ``independentVarRef`` swaps the words floor and
  ceiling relative to ``independentVarPts``; the mathematical meaning of the words is used.) The
  spline options are rejected as unsupported.
- A breakpoint set with a single value makes the table constant along that axis.
- Ungridded tables: linear interpolation over a Delaunay triangulation of the data points (scipy),
  with each independent variable first scaled to 0..1 over the data's range so the triangulation
  does not depend on the variables' units. Outside the convex hull of the points the value of the
  nearest data point (in the same scaled coordinates) is returned. ``extrapolate`` does not apply
  to ungridded tables; ``min``/``max`` do. A one-dimensional ungridded table is sorted and
  interpolated linearly, holding the end values outside.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import LinearNDInterpolator, NearestNDInterpolator
from scipy.spatial import Delaunay, QhullError

from highalpha.daveml.metadata import Provenance, Uncertainty
from highalpha.tables import Breakpoints, Table, TableError

if TYPE_CHECKING:
    from highalpha.tables import Table

__all__ = [
    "EXTRAPOLATE_OPTIONS",
    "INTERPOLATE_OPTIONS",
    "BreakpointDef",
    "DependentVar",
    "Function",
    "FunctionEvaluator",
    "GriddedTableDef",
    "IndependentVar",
    "UngriddedTableDef",
    "build_evaluator",
]

Array = NDArray[np.float64]
Fail = Callable[..., Exception]

EXTRAPOLATE_OPTIONS = ("neither", "min", "max", "both")
INTERPOLATE_OPTIONS = ("linear", "floor", "ceiling", "discrete")
#: Allowed by the DTD but not implemented here.
UNSUPPORTED_INTERPOLATE = ("quadraticSpline", "cubicSpline")


def _readonly(values: object) -> Array:
    array = np.array(values, dtype=np.float64)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class BreakpointDef:
    """A ``<breakpointDef>``: a named, increasing set of values for one table dimension."""

    bp_id: str
    values: Array
    name: str | None = None
    units: str = ""
    description: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "values", _readonly(self.values).ravel())


@dataclass(frozen=True, eq=False)
class GriddedTableDef:
    """A ``<griddedTableDef>`` (or inline ``<griddedTable>``): values on breakpoint sets.

    ``data`` is the flat sequence as written in ``<dataTable>`` (last dimension fastest);
    ``breakpoint_ids`` are the ``bpRef`` bpIDs in order.
    """

    gt_id: str | None
    breakpoint_ids: tuple[str, ...]
    data: Array
    name: str | None = None
    units: str = ""
    description: str | None = None
    provenance: Provenance | None = None
    uncertainty: Uncertainty | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "data", _readonly(self.data).ravel())


@dataclass(frozen=True, eq=False)
class UngriddedTableDef:
    """An ``<ungriddedTableDef>``: scattered points, each row = independent values then value."""

    ut_id: str | None
    points: Array
    name: str | None = None
    units: str = ""
    description: str | None = None
    provenance: Provenance | None = None
    uncertainty: Uncertainty | None = None
    mod_ids: tuple[str | None, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", _readonly(self.points))


@dataclass(frozen=True)
class IndependentVar:
    """One input of a function: an ``independentVarRef`` (or ``independentVarPts``).

    ``points`` is set only for the simple ``independentVarPts`` form (breakpoints inline).
    """

    var_id: str
    min: float | None = None
    max: float | None = None
    extrapolate: str = "neither"
    interpolate: str = "linear"
    points: Array | None = None
    name: str | None = None
    units: str | None = None
    sign: str | None = None


@dataclass(frozen=True)
class DependentVar:
    """The output of a function (``dependentVarRef``, or ``dependentVarPts`` with its values)."""

    var_id: str
    points: Array | None = None
    name: str | None = None
    units: str | None = None
    sign: str | None = None


@dataclass(frozen=True, eq=False)
class Function:
    """A ``<function>``: a table lookup that defines one variable from others.

    Parameters
    ----------
    name
        The function's name (required by the DTD; used in messages).
    independents, dependent
        Inputs, in the order of the table's dimensions, and the output variable.
    table
        The gridded or ungridded table looked up, or ``None`` for the simple
        ``independentVarPts``/``dependentVarPts`` form (then the points are on the variables).
    table_inline
        True if the table is defined inside this function's ``<functionDefn>`` (written back
        there), False if the function refers to a table defined at the top level.
    """

    name: str
    independents: tuple[IndependentVar, ...]
    dependent: DependentVar
    table: GriddedTableDef | UngriddedTableDef | None = None
    table_inline: bool = False
    defn_name: str | None = None
    description: str | None = None
    provenance: Provenance | None = None

    @property
    def is_simple(self) -> bool:
        """True for the ``independentVarPts``/``dependentVarPts`` form."""
        return self.table is None


class FunctionEvaluator:
    """A function compiled for vectorised evaluation: ``evaluator(env) -> values``."""

    def __init__(
        self,
        function: Function,
        lookup: Callable[[list[Array]], Array],
        bounds: list[Array],
        table: Table | None = None,
    ) -> None:
        self.function = function
        self._lookup = lookup
        self._bounds = bounds  # breakpoint values per axis (gridded) for clamping and snapping
        #: The project table doing the interpolation (gridded functions only). The evaluator adds
        #: what the table does not know: independentVarRef min/max, one-sided extrapolation and
        #: the floor/ceiling/discrete modes.
        self.table = table

    @property
    def inputs(self) -> tuple[str, ...]:
        """varIDs the function reads."""
        return tuple(iv.var_id for iv in self.function.independents)

    @property
    def output(self) -> str:
        """varID the function defines."""
        return self.function.dependent.var_id

    def __call__(self, env: Mapping[str, Array]) -> Array:
        coordinates = []
        for axis, iv in enumerate(self.function.independents):
            x = np.asarray(env[iv.var_id], dtype=np.float64)
            # np.maximum/np.minimum keep NaN, so a NaN input gives a NaN output.
            if iv.min is not None:
                x = np.maximum(x, iv.min)
            if iv.max is not None:
                x = np.minimum(x, iv.max)
            if self._bounds:
                x = _prepare_gridded_axis(x, self._bounds[axis], iv)
            coordinates.append(x)
        return self._lookup(coordinates)


def _prepare_gridded_axis(x: Array, breakpoints: Array, iv: IndependentVar) -> Array:
    if iv.interpolate != "linear":
        return _snap(x, breakpoints, iv.interpolate)
    # The table extrapolates linearly on both sides of an extrapolating axis; hold the side
    # that DAVE-ML says not to extrapolate.
    if iv.extrapolate in ("neither", "max"):
        x = np.maximum(x, breakpoints[0])
    if iv.extrapolate in ("neither", "min"):
        x = np.minimum(x, breakpoints[-1])
    return x


def _snap(x: Array, breakpoints: Array, mode: str) -> Array:
    """Move x onto a breakpoint for the floor, ceiling and discrete interpolation modes."""
    last = breakpoints.size - 1
    safe = np.where(np.isnan(x), breakpoints[0], x)
    if mode == "floor":
        index = np.clip(np.searchsorted(breakpoints, safe, side="right") - 1, 0, last)
    elif mode == "ceiling":
        index = np.clip(np.searchsorted(breakpoints, safe, side="left"), 0, last)
    else:  # discrete: nearest, exact midpoint to the higher breakpoint
        if last == 0:
            index = np.zeros(np.shape(safe), dtype=np.intp)
        else:
            lower = np.clip(np.searchsorted(breakpoints, safe, side="right") - 1, 0, last - 1)
            below, above = breakpoints[lower], breakpoints[lower + 1]
            index = np.where(safe - below >= above - safe, lower + 1, lower)
            index = np.where(
                safe <= breakpoints[0], 0, np.where(safe >= breakpoints[-1], last, index)
            )
    return np.where(np.isnan(x), np.nan, breakpoints[index])


def build_evaluator(
    function: Function, breakpoints: Mapping[str, BreakpointDef], fail: Fail
) -> FunctionEvaluator:
    """Check a function against its table and compile it for evaluation.

    Parameters
    ----------
    function
        The function.
    breakpoints
        Every breakpoint set of the model, by bpID.
    fail
        ``fail(message, element, ident)`` builds the exception to raise (it adds the file name).
    """
    for iv in function.independents:
        if iv.extrapolate not in EXTRAPOLATE_OPTIONS:
            raise fail(
                f"independentVarRef {iv.var_id!r}: extrapolate={iv.extrapolate!r} "
                f"(use one of {', '.join(EXTRAPOLATE_OPTIONS)})",
                "function",
                function.name,
            )
        if iv.interpolate in UNSUPPORTED_INTERPOLATE:
            raise fail(
                f"independentVarRef {iv.var_id!r}: interpolate={iv.interpolate!r} is not supported",
                "function",
                function.name,
            )
        if iv.interpolate not in INTERPOLATE_OPTIONS:
            raise fail(
                f"independentVarRef {iv.var_id!r}: unknown interpolate={iv.interpolate!r}",
                "function",
                function.name,
            )
        if iv.min is not None and iv.max is not None and iv.min > iv.max:
            raise fail(
                f"independentVarRef {iv.var_id!r}: min={iv.min:g} is above max={iv.max:g}",
                "function",
                function.name,
            )
    table = function.table
    if isinstance(table, UngriddedTableDef):
        return _ungridded_evaluator(function, table, fail)
    if table is None:
        axes = []
        for iv in function.independents:
            if iv.points is None:
                raise fail(
                    f"independentVarPts {iv.var_id!r} has no values", "function", function.name
                )
            axes.append(
                BreakpointDef(f"{function.name}:{iv.var_id}", iv.points, units=iv.units or "")
            )
        if function.dependent.points is None:
            raise fail("dependentVarPts has no values", "function", function.name)
        return _gridded_evaluator(
            function, axes, function.dependent.points, fail, "function", function.name
        )
    missing = [bp for bp in table.breakpoint_ids if bp not in breakpoints]
    if missing:
        raise fail(
            f"bpRef to undefined breakpointDef {missing[0]!r}",
            "griddedTableDef",
            table.gt_id or function.name,
        )
    axes = [breakpoints[bp] for bp in table.breakpoint_ids]
    return _gridded_evaluator(
        function, axes, table.data, fail, "griddedTableDef", table.gt_id or function.name
    )


def _gridded_evaluator(
    function: Function,
    axes: list[BreakpointDef],
    data: Array,
    fail: Fail,
    element: str,
    ident: str,
) -> FunctionEvaluator:

    if len(axes) != len(function.independents):
        raise fail(
            f"table has {len(axes)} breakpoint sets but the function has "
            f"{len(function.independents)} independent variables",
            "function",
            function.name,
        )
    shape = tuple(axis.values.size for axis in axes)
    expected = int(np.prod(shape))
    if data.size != expected:
        detail = " x ".join(f"{a.bp_id}:{a.values.size}" for a in axes)
        raise fail(
            f"table has {data.size} values but its breakpoints ({detail}) need {expected}",
            element,
            ident,
        )
    values = np.array(data, dtype=np.float64).reshape(shape)
    table_axes = []
    bounds = []
    for axis_index, (axis, iv) in enumerate(zip(axes, function.independents, strict=True)):
        points = axis.values
        if points.size == 0:
            raise fail("breakpoint set is empty", "breakpointDef", axis.bp_id)
        bounds.append(points)
        if points.size == 1:
            # Constant along this axis: a dummy second breakpoint with the same values.
            points = np.array([points[0], points[0] + 1.0])
            values = np.repeat(values, 2, axis=axis_index)
        repeated = [v.var_id for v in function.independents].count(iv.var_id) > 1
        variable = f"{axis_index}:{iv.var_id}" if repeated else iv.var_id
        try:
            table_axes.append(Breakpoints(axis.bp_id, points, axis.units, variable=variable))
        except TableError as error:
            raise fail(str(error), "breakpointDef", axis.bp_id) from None
    policies = [
        "extrapolate" if iv.extrapolate != "neither" and iv.interpolate == "linear" else "clamp"
        for iv in function.independents
    ]
    try:
        table = Table(ident, table_axes, values, out_of_range=policies)
    except TableError as error:
        raise fail(str(error), element, ident) from None

    def lookup(coordinates: list[Array]) -> Array:
        if all(c.size == 1 for c in coordinates):
            # One point (a simulation step): the table's scalar path avoids the start-up cost of
            # its parallel array kernel, which dominates at small sizes.
            shape = np.broadcast_shapes(*(c.shape for c in coordinates))
            return np.full(shape, table(*(float(c.item()) for c in coordinates)))
        return np.asarray(table(*coordinates), dtype=np.float64)

    return FunctionEvaluator(function, lookup, bounds, table)


def _ungridded_evaluator(
    function: Function, table: UngriddedTableDef, fail: Fail
) -> FunctionEvaluator:
    ident = table.ut_id or function.name
    dims = len(function.independents)
    points = table.points
    if points.ndim != 2 or points.shape[1] != dims + 1:
        width = points.shape[1] if points.ndim == 2 else points.size
        raise fail(
            f"each dataPoint needs {dims + 1} numbers ({dims} independent values and the "
            f"dependent value) for function {function.name!r}, found {width}",
            "ungriddedTableDef",
            ident,
        )
    if points.shape[0] < dims + 1:
        raise fail(
            f"{points.shape[0]} dataPoints cannot span {dims} dimensions",
            "ungriddedTableDef",
            ident,
        )
    if not np.all(np.isfinite(points)):
        raise fail("dataPoint values must be finite", "ungriddedTableDef", ident)
    coordinates, values = points[:, :dims], points[:, dims]
    if dims == 1:
        order = np.argsort(coordinates[:, 0], kind="stable")
        xs, ys = coordinates[order, 0], values[order]
        if np.any(np.diff(xs) == 0):
            raise fail("two dataPoints at the same coordinate", "ungriddedTableDef", ident)

        def lookup_1d(arrays: list[Array]) -> Array:
            return np.asarray(np.interp(arrays[0], xs, ys), dtype=np.float64)

        return FunctionEvaluator(function, lookup_1d, [])

    low = coordinates.min(axis=0)
    span = coordinates.max(axis=0) - low
    if np.any(span == 0):
        flat = function.independents[int(np.flatnonzero(span == 0)[0])].var_id
        raise fail(f"all dataPoints have the same {flat!r}", "ungriddedTableDef", ident)
    scaled = (coordinates - low) / span
    try:
        triangulation = Delaunay(scaled)
    except QhullError as error:
        first_line = str(error).strip().splitlines()[0] if str(error).strip() else "Qhull error"
        raise fail(
            f"cannot triangulate the dataPoints ({first_line})", "ungriddedTableDef", ident
        ) from None
    linear = LinearNDInterpolator(triangulation, values, fill_value=np.nan)
    nearest = NearestNDInterpolator(scaled, values)

    def lookup_nd(arrays: list[Array]) -> Array:
        broadcast = np.broadcast_arrays(*arrays)
        shape = broadcast[0].shape
        query = np.stack([(b.ravel() - low[i]) / span[i] for i, b in enumerate(broadcast)], axis=1)
        result = linear(query)
        outside = np.isnan(result) & ~np.isnan(query).any(axis=1)
        if outside.any():
            result[outside] = nearest(query[outside])
        return np.asarray(result, dtype=np.float64).reshape(shape)

    return FunctionEvaluator(function, lookup_nd, [])
