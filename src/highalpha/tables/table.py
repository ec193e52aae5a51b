"""N-dimensional tables: named breakpoint sets, multilinear interpolation, out-of-range policy.

A :class:`Table` maps N named independent variables (each with a :class:`Breakpoints` set, shared by
name between tables) to a value by multilinear interpolation, which is continuous everywhere and
exact for functions that are linear in each variable separately. What happens outside the
breakpoints is a per-axis policy (:class:`OutOfRange`): hold the end value (``clamp``, the default,
as flight simulations expect), extend the end cell linearly (``extrapolate``) or refuse
(``error``).

The hot path is one numba kernel over flat arrays (:func:`interpolate_packed`), shared by the
vectorised evaluation here and by compiled callers (the aerodynamic build-up, the simulation step)
that hold a :class:`PackedTable`.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from enum import StrEnum
from typing import TYPE_CHECKING, Any, NamedTuple

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    import xarray as xr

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

#: Largest number of independent variables a table may have (the kernel's fixed scratch size).
MAX_DIMENSIONS = 8
#: Batches at least this large are interpolated on all threads.
PARALLEL_THRESHOLD = 20_000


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


_POLICY_CODES = {OutOfRange.CLAMP: 0, OutOfRange.EXTRAPOLATE: 1, OutOfRange.ERROR: 2}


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


class PackedTable(NamedTuple):
    """A table flattened into contiguous arrays for compiled callers.

    Fields are what :func:`interpolate_packed` takes: values in C order, the breakpoints of all axes
    concatenated, each axis' start and length in that array, the element strides of the values
    and each axis' out-of-range policy code.
    """

    values: NDArray[np.float64]
    breakpoints: NDArray[np.float64]
    starts: NDArray[np.int64]
    lengths: NDArray[np.int64]
    strides: NDArray[np.int64]
    policies: NDArray[np.int64]


@numba.njit(cache=True, inline="always", error_model="numpy")
def _locate(breakpoints, start, length, policy, x):
    """Cell index and fraction of x on one axis; status 1 if outside, 2 if NaN."""
    if x != x:
        return 0, 0.0, 2
    status = 0
    if x < breakpoints[start] or x > breakpoints[start + length - 1]:
        status = 1
    lo = 0
    if length <= 64:
        # Short axes (all aerodynamic tables): count the interior breakpoints <= x. The loop has
        # no data-dependent branch and vectorises; a binary search costs 5x more on random points.
        for j in range(start + 1, start + length - 1):
            lo += breakpoints[j] <= x
    else:
        n = length - 1
        while n > 1:
            half = n >> 1
            if breakpoints[start + lo + half] <= x:
                lo += half
            n -= half
    left = breakpoints[start + lo]
    fraction = (x - left) / (breakpoints[start + lo + 1] - left)
    if policy != 1:  # clamp (and error, whose value is not used): hold the end values
        fraction = min(max(fraction, 0.0), 1.0)
    return lo, fraction, status


@numba.njit(cache=True, inline="always", error_model="numpy")
def interpolate_point(
    values, breakpoints, starts, lengths, strides, policies, point, weights, offsets
):
    """Multilinear value and status at ``point``, for compiled callers in a loop.

    ``weights`` (float64) and ``offsets`` (int64) are caller-owned scratch arrays of at least
    ``2**ndim`` entries, so the call allocates nothing. Status 0 inside, ``1 + axis`` for the
    first axis outside its breakpoints, ``-1 - axis`` for a NaN coordinate (value NaN);
    error-policy axes are clamped and the caller decides to raise.

    Call it from inside a parallel region (a ``prange`` body, even of one iteration): in a plain
    ``njit`` loop numba reference-counts the table arrays at every call, three times the cost
    of the lookup itself (benchmarks/bench_tables.py).
    """
    ndim = starts.shape[0]
    status = 0
    weights[0] = 1.0
    offsets[0] = 0
    corners = 1
    for axis in range(ndim):
        i, t, s = _locate(breakpoints, starts[axis], lengths[axis], policies[axis], point[axis])
        if s == 2:
            return np.nan, -1 - axis
        if s == 1 and status == 0:
            status = 1 + axis
        # Double the corner set: the upper half takes weight t and one more stride.
        step = strides[axis]
        base = i * step
        for c in range(corners):
            w = weights[c]
            o = offsets[c] + base
            weights[c + corners] = w * t
            offsets[c + corners] = o + step
            weights[c] = w - w * t
            offsets[c] = o
        corners *= 2
    total = 0.0
    for c in range(corners):
        total += weights[c] * values[offsets[c]]
    return total, status


@numba.njit(cache=True, parallel=True)
def _interpolate_many(values, breakpoints, starts, lengths, strides, policies, points, out, status):
    n = points.shape[1]
    ndim = points.shape[0]
    # Chunks so that each thread allocates its scratch arrays once.
    chunk = 4096
    n_chunks = (n + chunk - 1) // chunk
    for c in numba.prange(n_chunks):
        point = np.empty(ndim, np.float64)
        weights = np.empty(1 << ndim, np.float64)
        offsets = np.empty(1 << ndim, np.int64)
        for k in range(c * chunk, min(n, (c + 1) * chunk)):
            for axis in range(ndim):
                point[axis] = points[axis, k]
            out[k], status[k] = interpolate_point(
                values, breakpoints, starts, lengths, strides, policies, point, weights, offsets
            )


@numba.njit(cache=True)
def _interpolate_many_serial(
    values, breakpoints, starts, lengths, strides, policies, points, out, status
):
    n = points.shape[1]
    ndim = points.shape[0]
    # Chunks so that each thread allocates its scratch arrays once.
    chunk = 4096
    n_chunks = (n + chunk - 1) // chunk
    for c in range(n_chunks):
        point = np.empty(ndim, np.float64)
        weights = np.empty(1 << ndim, np.float64)
        offsets = np.empty(1 << ndim, np.int64)
        for k in range(c * chunk, min(n, (c + 1) * chunk)):
            for axis in range(ndim):
                point[axis] = points[axis, k]
            out[k], status[k] = interpolate_point(
                values, breakpoints, starts, lengths, strides, policies, point, weights, offsets
            )


def interpolate_packed(packed: PackedTable, points: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """Evaluate a packed table at ``points`` of shape (ndim, n); returns (values, status)."""
    n = points.shape[1]
    out = np.empty(n)
    status = np.empty(n, np.int64)
    # Waking the thread pool costs more than a few thousand lookups (and is erratic on a busy
    # machine), so small batches run on the calling thread.
    kernel = _interpolate_many if n >= PARALLEL_THRESHOLD else _interpolate_many_serial
    kernel(*packed, points, out, status)
    return out, status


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
        provenance: Mapping[str, Any] | None = None,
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
        self._packed: PackedTable | None = None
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

    def replace(self, **changes: Any) -> Table:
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
    def packed(self) -> PackedTable:
        """The flat arrays the compiled kernel takes (built once)."""
        if self._packed is None:
            lengths = np.array([len(a) for a in self.axes], dtype=np.int64)
            starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64)
            strides = np.array(self._values.strides, dtype=np.int64) // self._values.itemsize
            self._packed = PackedTable(
                np.ascontiguousarray(self._values).ravel(),
                np.concatenate([a.values for a in self.axes]),
                starts,
                lengths,
                strides,
                np.array([p.code for p in self.out_of_range], dtype=np.int64),
            )
        return self._packed

    def __call__(self, *coordinates: ArrayLike) -> NDArray[np.float64] | float:
        """Interpolate at coordinates given positionally, one per axis, broadcast together.

        Scalars in give a float out; arrays give an array of the broadcast shape. A NaN coordinate
        gives NaN for that point only.
        """
        if len(coordinates) != self.ndim:
            raise TableError(
                f"table {self.name!r}: takes {self.ndim} coordinates {self.variables}, "
                f"got {len(coordinates)}"
            )
        if all(isinstance(c, float | int) for c in coordinates):
            return self._scalar(coordinates)
        arrays = np.broadcast_arrays(*[np.asarray(c, dtype=np.float64) for c in coordinates])
        shape = arrays[0].shape
        points = np.empty((self.ndim, arrays[0].size))
        for axis, array in enumerate(arrays):
            points[axis] = array.ravel()
        values, status = interpolate_packed(self.packed, points)
        self._check_status(status, points)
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

    def _scalar(self, coordinates: Sequence[float]) -> float:
        if self._scratch is None:
            size = 1 << self.ndim
            self._scratch = (np.empty(self.ndim), np.empty(size), np.empty(size, np.int64))
        point, weights, offsets = self._scratch
        for axis, x in enumerate(coordinates):
            point[axis] = x
        value, status = interpolate_point(*self.packed, point, weights, offsets)
        if status > 0 and self.out_of_range[status - 1] is OutOfRange.ERROR:
            self._raise_out_of_range(status - 1, point)
        return value

    def _check_status(self, status: NDArray[np.int64], points: NDArray[np.float64]) -> None:
        if OutOfRange.ERROR not in self.out_of_range:
            return
        # The kernel reports the first axis outside; check every error-policy axis explicitly.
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
        arrays = np.broadcast_arrays(*[np.asarray(c, dtype=np.float64) for c in coordinates])
        points = [a.ravel() for a in arrays]
        n = points[0].size
        indices = np.zeros((n, 1), np.int64)
        weights = np.ones((n, 1))
        strides = np.array(self._values.strides) // self._values.itemsize
        for axis, (bp, x, policy) in enumerate(
            zip(self.axes, points, self.out_of_range, strict=True)
        ):
            values = bp.values
            cell = np.clip(np.searchsorted(values, x, side="right") - 1, 0, len(values) - 2)
            t = (x - values[cell]) / (values[cell + 1] - values[cell])
            if policy is not OutOfRange.EXTRAPOLATE:
                t = np.clip(t, 0.0, 1.0)
            base = (cell * strides[axis])[:, None]
            indices = np.concatenate([indices + base, indices + base + strides[axis]], axis=1)
            weights = np.concatenate([weights * (1 - t)[:, None], weights * t[:, None]], axis=1)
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
    lower = []
    for axis, x in zip(table.axes, point, strict=True):
        bp = axis.values
        lower.append(int(np.clip(np.searchsorted(bp, x, side="right") - 1, 0, len(bp) - 2)))
    return tuple(lower), tuple(i + 1 for i in lower)
