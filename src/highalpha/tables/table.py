"""N-dimensional tables: named breakpoint sets, multilinear interpolation, out-of-range policy.

A :class:`Table` maps N named independent variables (each with a :class:`Breakpoints` set, shared by
name between tables) to a value by multilinear interpolation, which is continuous everywhere and
exact for functions that are linear in each variable separately. What happens outside the
breakpoints is a per-axis policy (:class:`OutOfRange`): hold the end value (``clamp``, the default,
as flight simulations expect), extend the end cell linearly (``extrapolate``) or refuse
(``error``).

Evaluation packs the table as a :class:`~highalpha.tables.TableSet` of one
(:mod:`highalpha.tables.packed`) and runs the one compiled lookup
(:mod:`highalpha.tables.lookup`) that every compiled caller shares.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from enum import StrEnum
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from highalpha.jsonvalue import JsonValue
from highalpha.tables.lookup import (
    MAX_DIMENSIONS,
    POLICY_CLAMP,
    POLICY_ERROR,
    POLICY_EXTRAPOLATE,
    STATUS_INSIDE,
    corner_weights_points,
    interpolate_points,
    lookup_point,
    make_lookup_scratch,
)
from highalpha.tables.packed import TableSet, pack_tables

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "MAX_DIMENSIONS",
    "Breakpoints",
    "OutOfRange",
    "Table",
    "TableError",
    "cell_of",
]


class TableError(ValueError):
    """A table, its breakpoints or a lookup is invalid; the message names the table and axis."""


class OutOfRange(StrEnum):
    """What a table does with a point outside its breakpoints, per axis."""

    CLAMP = "clamp"
    EXTRAPOLATE = "extrapolate"
    ERROR = "error"

    @property
    def code(self) -> int:
        """Integer code used by the compiled kernel."""
        return _POLICY_CODES[self]


_POLICY_CODES = {
    OutOfRange.CLAMP: POLICY_CLAMP,
    OutOfRange.EXTRAPOLATE: POLICY_EXTRAPOLATE,
    OutOfRange.ERROR: POLICY_ERROR,
}


def _as_policy(policy: OutOfRange | str, where: str) -> OutOfRange:
    try:
        return OutOfRange(policy)
    except ValueError:
        choices = ", ".join(p.value for p in OutOfRange)
        raise TableError(
            f"{where}: unknown out-of-range policy {policy!r} (use {choices})"
        ) from None


class Breakpoints:
    """A named, strictly increasing set of breakpoints for one independent variable.

    Parameters
    ----------
    name
        Name of the set, shared by every table that uses it (e.g. ``"alpha_tp1538"``).
    values
        Strictly increasing, finite breakpoint values (at least two).
    unit
        Unit of the values (e.g. ``"deg"``).
    variable
        The independent variable the set is for (e.g. ``"alpha"``); defaults to ``name``.
    """

    __slots__ = ("_values", "name", "unit", "variable")

    def __init__(
        self, name: str, values: ArrayLike, unit: str = "", variable: str | None = None
    ) -> None:
        if not name or not isinstance(name, str):
            raise TableError(f"breakpoint set needs a non-empty name, got {name!r}")
        try:
            array = np.array(values, dtype=np.float64)
        except (TypeError, ValueError) as error:
            raise TableError(f"breakpoints {name!r}: values are not numbers ({error})") from None
        if array.ndim != 1:
            raise TableError(
                f"breakpoints {name!r}: must be one-dimensional, got shape {array.shape}"
            )
        if array.size < 2:
            raise TableError(f"breakpoints {name!r}: need at least 2 values, got {array.size}")
        if not np.all(np.isfinite(array)):
            bad = int(np.flatnonzero(~np.isfinite(array))[0])
            raise TableError(f"breakpoints {name!r}: value {bad} is not finite ({array[bad]})")
        steps = np.diff(array)
        if np.any(steps <= 0):
            bad = int(np.flatnonzero(steps <= 0)[0])
            kind = "duplicate" if steps[bad] == 0 else "decreasing"
            raise TableError(
                f"breakpoints {name!r}: {kind} values at positions {bad} and {bad + 1} "
                f"({array[bad]!r}, {array[bad + 1]!r}); they must be strictly increasing"
            )
        array.setflags(write=False)
        self._values = array
        self.name = name
        self.unit = unit
        self.variable = variable or name

    @property
    def values(self) -> NDArray[np.float64]:
        """The breakpoint values (read-only)."""
        return self._values

    def __len__(self) -> int:
        return self._values.size

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Breakpoints):
            return NotImplemented
        return (
            self.name == other.name
            and self.unit == other.unit
            and self.variable == other.variable
            and np.array_equal(self._values, other._values)
        )

    def __hash__(self) -> int:
        return hash((self.name, self.unit, self.variable, self._values.tobytes()))

    def __repr__(self) -> str:
        lo, hi = self._values[0], self._values[-1]
        return f"Breakpoints({self.name!r}, {len(self)} values {lo:g}..{hi:g} {self.unit})"


def _format_point(table: Table, point: Sequence[float]) -> str:
    return ", ".join(f"{b.variable}={x:g}" for b, x in zip(table.axes, point, strict=True))


class Table:
    """An N-dimensional table of one dependent value on named breakpoint sets.

    Parameters
    ----------
    name
        Name of the table (used in every error message).
    axes
        One :class:`Breakpoints` per independent variable, in the order of the value array's axes.
    values
        Array of shape ``tuple(len(axis) for axis in axes)``; finite.
    unit
        Unit of the dependent value (``"1"`` or ``""`` for coefficients).
    out_of_range
        One policy for all axes or one per axis: ``"clamp"`` (default), ``"extrapolate"`` or
        ``"error"``.
    provenance
        Free-form, JSON-serialisable record of where the values come from.

    Examples
    --------
    >>> alpha = Breakpoints("alpha", [0.0, 10.0, 20.0], "deg")
    >>> table = Table("CL", [alpha], [0.0, 1.0, 1.5])
    >>> float(table(15.0))
    1.25
    """

    __slots__ = (
        "_packed",
        "_scratch",
        "_values",
        "axes",
        "name",
        "out_of_range",
        "provenance",
        "unit",
    )

    def __init__(
        self,
        name: str,
        axes: Sequence[Breakpoints],
        values: ArrayLike,
        unit: str = "",
        out_of_range: OutOfRange | str | Sequence[OutOfRange | str] = OutOfRange.CLAMP,
        provenance: Mapping[str, JsonValue] | None = None,
    ) -> None:
        if not name or not isinstance(name, str):
            raise TableError(f"table needs a non-empty name, got {name!r}")
        axes = tuple(axes)
        if not axes:
            raise TableError(f"table {name!r}: needs at least one axis")
        if len(axes) > MAX_DIMENSIONS:
            raise TableError(
                f"table {name!r}: {len(axes)} axes, at most {MAX_DIMENSIONS} supported"
            )
        for axis in axes:
            if not isinstance(axis, Breakpoints):
                raise TableError(
                    f"table {name!r}: axes must be Breakpoints, got {type(axis).__name__}"
                )
        variables = [axis.variable for axis in axes]
        if len(set(variables)) != len(variables):
            raise TableError(f"table {name!r}: repeated independent variable in {variables}")
        try:
            array = np.array(values, dtype=np.float64)
        except (TypeError, ValueError) as error:
            raise TableError(f"table {name!r}: values are not numbers ({error})") from None
        expected = tuple(len(axis) for axis in axes)
        if array.shape != expected:
            detail = ", ".join(f"{a.variable}:{len(a)}" for a in axes)
            raise TableError(
                f"table {name!r}: values have shape {array.shape} but the breakpoints ({detail}) "
                f"need {expected}"
            )
        if not np.all(np.isfinite(array)):
            bad = np.argwhere(~np.isfinite(array))[0]
            where = ", ".join(
                f"{a.variable}={a.values[i]:g}" for a, i in zip(axes, bad, strict=True)
            )
            raise TableError(
                f"table {name!r}: value at {where} is not finite ({array[tuple(bad)]})"
            )
        if not isinstance(unit, str):
            raise TableError(f"table {name!r}: unit must be a string, got {unit!r}")
        if isinstance(out_of_range, str | OutOfRange):
            policies = (out_of_range,) * len(axes)
        else:
            policies = tuple(out_of_range)
            if len(policies) != len(axes):
                raise TableError(
                    f"table {name!r}: {len(policies)} out-of-range policies for {len(axes)} axes"
                )
        array.setflags(write=False)
        self.name = name
        self.axes = axes
        self._values = array
        self.unit = unit
        self.out_of_range = tuple(
            _as_policy(p, f"table {name!r} axis {a.variable!r}")
            for p, a in zip(policies, axes, strict=True)
        )
        self.provenance = dict(provenance or {})
        self._packed: TableSet | None = None
        self._scratch: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    # -- description -------------------------------------------------------------------------
    @property
    def values(self) -> NDArray[np.float64]:
        """The tabulated values (read-only)."""
        return self._values

    @property
    def variables(self) -> tuple[str, ...]:
        """Names of the independent variables, in axis order."""
        return tuple(axis.variable for axis in self.axes)

    @property
    def ndim(self) -> int:
        """Number of independent variables."""
        return len(self.axes)

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of the value array."""
        return self._values.shape

    def __repr__(self) -> str:
        axes = ", ".join(f"{a.variable}[{len(a)}]" for a in self.axes)
        return f"Table({self.name!r}, {axes}, unit={self.unit!r})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Table):
            return NotImplemented
        return (
            self.name == other.name
            and self.axes == other.axes
            and self.unit == other.unit
            and self.out_of_range == other.out_of_range
            and np.array_equal(self._values, other._values)
            and self.provenance == other.provenance
        )

    __hash__ = None  # type: ignore[assignment]  # mutable provenance: not hashable

    def replace(self, **changes: object) -> Table:
        """A copy with some of ``name, axes, values, unit, out_of_range, provenance`` replaced."""
        fields = {
            "name": self.name,
            "axes": self.axes,
            "values": self._values,
            "unit": self.unit,
            "out_of_range": self.out_of_range,
            "provenance": self.provenance,
        }
        unknown = set(changes) - set(fields)
        if unknown:
            raise TableError(f"table {self.name!r}: cannot replace {sorted(unknown)}")
        fields.update(changes)
        return Table(**fields)

    # -- evaluation --------------------------------------------------------------------------
    @property
    def packed(self) -> TableSet:
        """The table as a :class:`~highalpha.tables.TableSet` of one (table 0; built once)."""
        if self._packed is None:
            self._packed = pack_tables([self])
        return self._packed

    def __call__(self, *coordinates: ArrayLike) -> NDArray[np.float64] | float:
        """Interpolate at coordinates given positionally, one per axis, broadcast together.

        Scalars in give a float out; arrays give an array of the broadcast shape. A NaN coordinate
        gives NaN for that point only.
        """
        self._check_arity(coordinates)
        if all(isinstance(c, float | int) for c in coordinates):
            return self._scalar(coordinates)
        arrays = np.broadcast_arrays(*[np.asarray(c, dtype=np.float64) for c in coordinates])
        shape = arrays[0].shape
        points = np.empty((self.ndim, arrays[0].size))
        for axis, array in enumerate(arrays):
            points[axis] = array.ravel()
        values, _ = interpolate_points(self.packed, 0, points)
        if OutOfRange.ERROR in self.out_of_range:
            self._check_error_axes(points)
        return values.reshape(shape)

    def evaluate(self, **coordinates: ArrayLike) -> NDArray[np.float64] | float:
        """Interpolate at coordinates given by variable name (``alpha=..., beta=...``)."""
        unknown = set(coordinates) - set(self.variables)
        if unknown:
            raise TableError(
                f"table {self.name!r}: unknown axis {sorted(unknown)}; "
                f"its axes are {self.variables}"
            )
        missing = [v for v in self.variables if v not in coordinates]
        if missing:
            raise TableError(f"table {self.name!r}: missing coordinate for axis {missing}")
        return self(*(coordinates[v] for v in self.variables))

    def _check_arity(self, coordinates: Sequence[ArrayLike]) -> None:
        if len(coordinates) != self.ndim:
            raise TableError(
                f"table {self.name!r}: takes {self.ndim} coordinates {self.variables}, "
                f"got {len(coordinates)}"
            )

    def _scalar(self, coordinates: Sequence[float]) -> float:
        if self._scratch is None:
            self._scratch = (np.empty(self.ndim), *make_lookup_scratch())
        point, scratch_ints, scratch_floats = self._scratch
        for axis, x in enumerate(coordinates):
            point[axis] = x
        packed = self.packed
        value, status = lookup_point(
            packed.ints, packed.floats, 0, point, scratch_ints, scratch_floats
        )
        if status != STATUS_INSIDE and OutOfRange.ERROR in self.out_of_range:
            self._check_error_axes(point[:, None])
        return value

    def _check_error_axes(self, points: NDArray[np.float64]) -> None:
        """Raise for the first point outside an ``error`` axis (points of shape (ndim, n))."""
        for axis, policy in enumerate(self.out_of_range):
            if policy is not OutOfRange.ERROR:
                continue
            bp = self.axes[axis].values
            outside = (points[axis] < bp[0]) | (points[axis] > bp[-1])
            if outside.any():
                self._raise_out_of_range(axis, points[:, int(np.flatnonzero(outside)[0])])

    def _raise_out_of_range(self, axis: int, point: NDArray[np.float64]) -> None:
        bp = self.axes[axis]
        raise TableError(
            f"table {self.name!r}: {bp.variable}={point[axis]:g} {bp.unit} is outside "
            f"{bp.values[0]:g}..{bp.values[-1]:g} "
            f"(policy 'error'; point {_format_point(self, point)})"
        )

    def corner_weights(self, *coordinates: ArrayLike) -> tuple[NDArray[np.int64], NDArray]:
        """Flat value indices and weights of the 2**ndim cell corners at each point.

        ``table(*coordinates) == (table.values.ravel()[indices] * weights).sum(axis=1)``:
        the interpolated value is linear in the table's values with these weights, which is
        what a fit of table corrections needs. Policies as in evaluation (no error raised).
        """
        self._check_arity(coordinates)
        arrays = np.broadcast_arrays(*[np.asarray(c, dtype=np.float64) for c in coordinates])
        points = np.array([a.ravel() for a in arrays]).reshape(self.ndim, -1)
        n = points.shape[1]
        indices = np.empty((n, 1 << self.ndim), np.int64)
        weights = np.empty((n, 1 << self.ndim))
        packed = self.packed
        corner_weights_points(packed.ints, packed.floats, 0, points, indices, weights)
        return indices, weights

    # -- xarray ------------------------------------------------------------------------------
    def to_xarray(self) -> xr.DataArray:
        """The table as an ``xarray.DataArray`` (dims = variables, coords = breakpoints).

        Units, breakpoint-set names, policies and provenance go in ``attrs`` (provenance as a JSON
        string so the array can be written to netCDF).
        """
        import xarray as xr  # half a second to import, and only the conversions need it

        coords = {
            a.variable: xr.Variable(
                a.variable, a.values, attrs={"units": a.unit, "breakpoints": a.name}
            )
            for a in self.axes
        }
        return xr.DataArray(
            np.array(self._values),
            dims=self.variables,
            coords=coords,
            name=self.name,
            attrs={
                "units": self.unit,
                "out_of_range": [p.value for p in self.out_of_range],
                "provenance": json.dumps(self.provenance, sort_keys=True),
            },
        )

    @classmethod
    def from_xarray(cls, array: xr.DataArray, name: str | None = None) -> Table:
        """Build a table from a ``DataArray`` as written by :meth:`to_xarray` (or any 1-8-D one)."""
        table_name = name or array.name
        if not table_name:
            raise TableError("DataArray has no name; pass name=")
        axes = []
        for dim in array.dims:
            if dim not in array.coords:
                raise TableError(
                    f"table {table_name!r}: dimension {dim!r} has no coordinate values"
                )
            coord = array.coords[dim]
            axes.append(
                Breakpoints(
                    coord.attrs.get("breakpoints", str(dim)),
                    coord.values,
                    coord.attrs.get("units", ""),
                    variable=str(dim),
                )
            )
        provenance = array.attrs.get("provenance", "{}")
        if isinstance(provenance, str):
            provenance = json.loads(provenance)
        policies = array.attrs.get("out_of_range", OutOfRange.CLAMP)
        if isinstance(policies, np.ndarray):
            policies = list(policies)
        return cls(
            str(table_name),
            axes,
            array.values,
            unit=array.attrs.get("units", ""),
            out_of_range=policies,
            provenance=provenance,
        )


def cell_of(table: Table, point: Sequence[float]) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Lower and upper corner indices of the cell enclosing ``point`` (end cells outside)."""
    indices, _ = table.corner_weights(*(np.array([x], dtype=np.float64) for x in point))
    lower = tuple(int(i) for i in np.unravel_index(int(indices[0, 0]), table.shape))
    return lower, tuple(i + 1 for i in lower)
