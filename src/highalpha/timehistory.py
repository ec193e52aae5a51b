"""TimeHistory: samples of named channels on one time axis, with their units and a description.

A time history holds

- **channels**: name -> 1-D array, every one of the same length; ``time`` (s) is one of them and
  comes first;
- **units**: channel -> unit string of the project's vocabulary (:mod:`highalpha.units`);
- **metadata**: a JSON-able mapping saying what the history is and how it was made.

Each kind of history in the flow is a :class:`TimeHistory` adding what is its own: a flight record
(:class:`highalpha.flight.FlightRecord`: constants, sensors, noise, lags, provenance, checks), a
simulation history (:class:`highalpha.sim.History`: the integrated states), an extraction
(:class:`highalpha.identification.Extraction`: coefficients, uncertainty, validity), simulation
inputs (:class:`highalpha.sim.InputTable`, :class:`highalpha.sim.RecordedInput`) and the NESC
reference trajectories.

Files
-----
- **Parquet** (``.parquet``, ``.pq``): one column per channel; the schema's key-value metadata
  ``highalpha`` holds the JSON document ``{"format": "highalpha-time-history/1", "units": {...},
  "metadata": {...}}`` (plus what a kind adds, e.g. a simulation history's ``state_names``).
- **CSV** (``.csv``; ``#`` lines are comments when read): a header of channel names, one row per
  sample, floats in their shortest exact form (reading gives the same floats), NaN as ``nan``;
  the same JSON document in ``<stem>.units.json`` next to the file.

Reading also accepts simulation histories written by earlier versions (units and metadata as
pandas attributes ``highalpha.units``, ``highalpha.metadata``, ``highalpha.state_names``). Writing
never replaces a file unless asked, and goes through a temporary file in the same folder, so a
failed write leaves nothing half-written.
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar, Self, TypeAlias

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq
from matplotlib.figure import Figure
from numpy.typing import NDArray

from highalpha import units as vocabulary

__all__ = [
    "FORMAT",
    "TIME",
    "ChannelNotFoundError",
    "JsonValue",
    "Rows",
    "TimeHistory",
    "TimeHistoryError",
    "numeric_values",
    "read_table",
    "read_time_history",
    "to_json",
    "units_sidecar",
]

#: Name of the time channel (s).
TIME = "time"
#: Format tag of the JSON document of a time-history file.
FORMAT = "highalpha-time-history/1"
#: Parquet key-value metadata key of the JSON document.
_DOCUMENT_KEY = b"highalpha"
# Earlier simulation histories kept units and metadata as pandas attributes.
_LEGACY_ATTRS = ("highalpha.units", "highalpha.metadata", "highalpha.state_names")

#: A JSON value (what metadata holds).
JsonValue: TypeAlias = "bool | int | float | str | list[JsonValue] | dict[str, JsonValue] | None"
#: A row selection: a slice, a boolean mask (n,) or row indices.
Rows: TypeAlias = "slice | NDArray[np.bool_] | NDArray[np.integer] | Sequence[int]"


class TimeHistoryError(ValueError):
    """A time history is malformed (lengths, time channel, units) or cannot be read or written."""


class ChannelNotFoundError(TimeHistoryError, KeyError):
    """A channel that the time history does not have was asked for."""

    def __str__(self) -> str:  # a KeyError would print the message quoted
        return str(self.args[0]) if self.args else ""


def to_json(value: object) -> JsonValue:
    """``value`` as plain JSON values: numpy scalars and arrays to numbers and lists, paths to
    strings, mappings to objects with string keys, anything else to its ``str``."""
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, Mapping):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_json(value.tolist())
    if isinstance(value, np.generic):
        return to_json(value.item())
    return str(value)


def units_sidecar(path: str | os.PathLike[str]) -> Path:
    """The units-and-metadata file next to a CSV time history: ``run.csv`` -> ``run.units.json``."""
    return Path(path).with_suffix(".units.json")


@dataclass(eq=False)
class TimeHistory:
    """Samples of named channels on one time axis (see the module docstring).

    Attributes
    ----------
    channels
        Channel name -> array (n,), ``time`` first (s).
    units
        Channel -> unit (vocabulary of :mod:`highalpha.units`; a channel without one is a pure
        number).
    metadata
        JSON-able description (numpy values and paths are written as numbers, lists, strings).
    """

    channels: dict[str, NDArray[np.generic]]
    units: dict[str, str] = field(default_factory=dict)
    metadata: dict[str, object] = field(default_factory=dict)

    #: The error the kind raises (a subclass of :class:`TimeHistoryError`).
    Error: ClassVar[type[TimeHistoryError]] = TimeHistoryError

    def __post_init__(self) -> None:
        if TIME not in self.channels:
            raise self.Error(f"{type(self).__name__}: no {TIME!r} channel")
        checked: dict[str, NDArray[np.generic]] = {TIME: np.asarray(self.channels[TIME])}
        checked |= {name: np.asarray(v) for name, v in self.channels.items() if name != TIME}
        n = checked[TIME].size
        for name, values in checked.items():
            if values.ndim != 1:
                raise self.Error(f"channel {name!r} is not 1-D (shape {values.shape})")
            if values.size != n:
                raise self.Error(f"channel {name!r} has {values.size} samples, {TIME!r} has {n}")
        self.channels = checked
        for name, unit in self.units.items():
            try:
                vocabulary.parse(unit)
            except vocabulary.UnitError as error:
                raise self.Error(f"channel {name!r}: {error}") from None

    # -- access ----------------------------------------------------------------------------
    @property
    def time(self) -> NDArray[np.float64]:
        """Sample times (s)."""
        return self.channels[TIME]

    @property
    def names(self) -> tuple[str, ...]:
        """Channel names, ``time`` first."""
        return tuple(self.channels)

    def __len__(self) -> int:
        return int(self.channels[TIME].size)

    def __iter__(self) -> Iterator[str]:
        return iter(self.channels)

    def __contains__(self, name: object) -> bool:
        return name in self.channels

    def __getitem__(self, name: str) -> NDArray[np.generic]:
        try:
            return self.channels[name]
        except KeyError:
            raise ChannelNotFoundError(
                f"no channel {name!r} in the {type(self).__name__} (it has {len(self.channels)}: "
                f"{', '.join(list(self.channels)[:8])}{' ...' if len(self.channels) > 8 else ''})"
            ) from None

    def unit(self, name: str) -> str:
        """The unit of a channel (``"1"`` when none is given)."""
        self[name]
        return self.units.get(name) or "1"

    def __repr__(self) -> str:
        span = f"{self.time[0]:.6g}..{self.time[-1]:.6g} s" if len(self) else "empty"
        return f"{type(self).__name__}({len(self)} samples, {span}, {len(self.channels)} channels)"

    # -- selection -------------------------------------------------------------------------
    def select(self, rows: Rows) -> Self:
        """The samples ``rows`` (a slice, a boolean mask or row indices), as the same kind."""
        if not isinstance(rows, slice):
            rows = np.asarray(rows)
            if rows.size == 0 and rows.dtype != bool:
                rows = rows.astype(np.intp)
            if rows.dtype != bool and rows.dtype.kind not in "iu":
                raise self.Error(
                    f"rows must be a slice, a boolean mask or indices, not {rows.dtype}"
                )
            if rows.dtype == bool and rows.shape != (len(self),):
                raise self.Error(f"a row mask needs {len(self)} values, has {rows.shape}")
        channels = {name: values[rows] for name, values in self.channels.items()}
        return dataclasses.replace(self, channels=channels, **self._selected(rows))

    def _selected(self, rows: slice | NDArray[np.generic]) -> dict[str, object]:
        """The fields besides ``channels`` that :meth:`select` replaces (per-sample data)."""
        return {}

    def window(self, start: float | None = None, stop: float | None = None) -> Self:
        """The samples with ``start <= time <= stop`` (an open end when None)."""
        inside = np.ones(len(self), bool)
        if start is not None:
            inside &= self.time >= start
        if stop is not None:
            inside &= self.time <= stop
        index = np.flatnonzero(inside)
        if index.size and index[-1] - index[0] + 1 == index.size:  # one run: views, no copies
            return self.select(slice(int(index[0]), int(index[-1]) + 1))
        return self.select(index)

    # -- conversions -----------------------------------------------------------------------
    def to_pandas(self) -> pd.DataFrame:
        """The channels as a DataFrame, one column per channel (``time`` first)."""
        return pd.DataFrame(dict(self.channels))

    def to_xarray(self):  # -> xarray.Dataset (imported only here)
        """The channels as an :class:`xarray.Dataset` on the ``time`` coordinate.

        Each variable has its ``units`` attribute; the metadata is the JSON text of the dataset's
        ``metadata`` attribute.
        """
        import xarray

        variables = {
            name: (TIME, values, {"units": self.unit(name)})
            for name, values in self.channels.items()
            if name != TIME
        }
        return xarray.Dataset(
            variables,
            coords={TIME: (TIME, self.time, {"units": self.unit(TIME)})},
            attrs={"metadata": json.dumps(to_json(self.metadata))},
        )

    def plot(
        self,
        names: str | Sequence[str],
        *,
        figure: Figure | None = None,
        title: str | None = None,
    ) -> Figure:
        """Strip chart of some channels against time, one axes each, on a matplotlib Figure.

        Parameters
        ----------
        names
            The channels to plot (a name or a list).
        figure
            Figure to draw on (default: a new one sized for the channels).
        title
            Title above the axes.
        """
        chosen = [names] if isinstance(names, str) else list(names)
        if not chosen:
            raise self.Error("plot: name at least one channel")
        values = [self[name] for name in chosen]
        if figure is None:
            figure = Figure(figsize=(8.0, 0.8 + 1.7 * len(chosen)), layout="constrained")
        axes = figure.subplots(len(chosen), 1, sharex=True, squeeze=False)[:, 0]
        for ax, name, y in zip(axes, chosen, values, strict=True):
            ax.plot(self.time, y, linewidth=1.0)
            ax.set_ylabel(f"{name} [{self.unit(name)}]")
            ax.grid(True, alpha=0.3)
        axes[-1].set_xlabel(f"{TIME} [{self.unit(TIME)}]")
        if title:
            figure.suptitle(title)
        return figure

    # -- files -----------------------------------------------------------------------------
    def _document(self) -> dict[str, JsonValue]:
        """The JSON document written with the values (kinds add their own keys)."""
        return {
            "format": FORMAT,
            "units": {name: self.unit(name) for name in self.channels},
            "metadata": to_json(self.metadata),
        }

    def write(self, path: str | os.PathLike[str], overwrite: bool = False) -> Path:
        """Write as CSV (``.csv``) or Parquet (``.parquet``) with the units and metadata.

        Raises
        ------
        TimeHistoryError
            (of the kind) Another suffix, or the file (or its CSV sidecar) exists and
            ``overwrite`` is False.
        """
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix not in (".csv", ".parquet", ".pq"):
            raise self.Error(f"{path}: write .csv or .parquet, not {suffix!r}")
        sidecar = units_sidecar(path) if suffix == ".csv" else None
        for target in (path, sidecar):
            if target is not None and target.exists() and not overwrite:
                raise self.Error(f"{target}: exists; not overwriting (pass overwrite=True)")
        text = json.dumps(self._document(), indent=1)
        table = pa.table({name: np.asarray(values) for name, values in self.channels.items()})
        path.parent.mkdir(parents=True, exist_ok=True)
        temporary = path.with_name(f".{path.name}.tmp")
        try:
            if sidecar is None:
                table = table.replace_schema_metadata({_DOCUMENT_KEY: text.encode("utf-8")})
                pq.write_table(table, temporary)
            else:
                pa_csv.write_csv(table, temporary)
            os.chmod(temporary, 0o644)
            os.replace(temporary, path)
        finally:
            if temporary.exists():
                temporary.unlink()
        if sidecar is not None:
            staged = sidecar.with_name(f".{sidecar.name}.tmp")
            staged.write_text(text + "\n", encoding="utf-8")
            os.replace(staged, sidecar)
        return path

    @classmethod
    def read(cls, path: str | os.PathLike[str], time_column: str = TIME) -> Self:
        """Read a history written by :meth:`write` (or any CSV/Parquet table with a time column).

        ``time_column`` names the time column when it is not ``time`` (it becomes ``time``).
        Channels without a unit in the file get none (pure numbers).
        """
        frame = read_table(path, cls.Error)
        if time_column not in frame.columns:
            raise cls.Error(f"{path}: no {time_column!r} column")
        if time_column != TIME and TIME in frame.columns:
            raise cls.Error(f"{path}: has both {time_column!r} and {TIME!r} columns")
        channels = {
            TIME if name == time_column else str(name): frame[name].to_numpy(copy=True)
            for name in frame.columns
        }
        return cls._from_file(channels, _read_document(Path(path), frame, cls.Error))

    @classmethod
    def _from_file(
        cls, channels: dict[str, NDArray[np.generic]], document: Mapping[str, JsonValue]
    ) -> Self:
        """A history of this kind from the columns and the JSON document of a file."""
        return cls(channels=channels, **_units_and_metadata(channels, document))


def _units_and_metadata(
    channels: Mapping[str, NDArray[np.generic]], document: Mapping[str, JsonValue]
) -> dict[str, dict]:
    units = document.get("units") or {}
    metadata = document.get("metadata") or {}
    if not isinstance(units, dict) or not isinstance(metadata, dict):
        raise TimeHistoryError("the units and metadata of a time-history file must be mappings")
    return {
        "units": {name: str(units[name]) for name in channels if name in units},
        "metadata": dict(metadata),
    }


def read_table(
    path: str | os.PathLike[str],
    error: type[TimeHistoryError] = TimeHistoryError,
    what: str = "file",
) -> pd.DataFrame:
    """The values of a CSV (``#`` lines are comments) or Parquet table, floats read exactly.

    Raises
    ------
    TimeHistoryError
        (or ``error``) No such file, an unknown suffix, or an unreadable file (the message calls
        the file ``what``).
    """
    path = Path(path)
    if not path.is_file():
        raise error(f"{path}: no such {what}")
    suffix = path.suffix.lower()
    try:
        if suffix in (".parquet", ".pq"):
            return pd.read_parquet(path)
        if suffix in (".csv", ".txt"):
            # pandas 3 parses floats exactly by default; older versions need round_trip.
            exact = (
                {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
            )
            return pd.read_csv(path, comment="#", **exact)
    except (ValueError, OSError, pd.errors.ParserError) as problem:
        first = str(problem).splitlines()[0] if str(problem) else type(problem).__name__
        raise error(f"{path}: cannot read ({first})") from None
    raise error(f"{path}: unknown {what} type {suffix!r} (use .csv or .parquet)")


def numeric_values(
    values: NDArray[np.generic] | pd.Series,
    name: str,
    source: str | os.PathLike[str],
    error: type[TimeHistoryError],
) -> NDArray[np.float64]:
    """A column of a table file as float64; ``error`` names the file, column and place of the
    first cell that is not a number (an empty cell reads as NaN)."""
    values = np.asarray(values)
    if values.dtype.kind in "biuf":
        return values.astype(np.float64, copy=False)
    bad = _first_bad_cell(values)
    if bad is not None:
        row, text = bad
        raise error(
            f"{source}: column {name!r}, {_cell_location(source, row)}: {text[:40]!r} "
            "is not a number"
        )
    return np.asarray(pd.to_numeric(pd.Series(values, dtype=object)), dtype=np.float64)


def _first_bad_cell(values: NDArray[np.generic]) -> tuple[int, str] | None:
    """The first cell of a column that is not a number: its 0-based row and its text.

    ``None`` when every cell is a number or empty.
    """
    column = pd.Series(np.asarray(values, dtype=object))
    numbers = pd.to_numeric(column, errors="coerce")
    bad = np.flatnonzero(numbers.isna().to_numpy() & column.notna().to_numpy())
    if bad.size == 0:
        return None
    row = int(bad[0])
    return row, str(column.iloc[row])


def _cell_location(path: str | os.PathLike[str], row: int) -> str:
    """Where data row ``row`` (0-based) of a table file is, for an error message.

    ``line N`` (the file's line, counted from 1) for a CSV file, where comment and blank lines
    are skipped as :func:`read_table` skips them; ``row N`` (0-based) for anything else.
    """
    path = Path(path)
    if path.suffix.lower() in (".csv", ".txt") and path.is_file():
        seen = -1  # the header is the first line with content
        with path.open(encoding="utf-8", errors="replace", newline="") as lines:
            for number, line in enumerate(lines, start=1):
                if line.split("#", 1)[0].strip():
                    if seen == row:
                        return f"line {number}"
                    seen += 1
    return f"row {row}"


def _read_document(
    path: Path, frame: pd.DataFrame, error: type[TimeHistoryError]
) -> dict[str, JsonValue]:
    """The units-and-metadata document of a file (empty when it has none)."""
    try:
        if path.suffix.lower() in (".parquet", ".pq"):
            text = (pq.read_schema(path).metadata or {}).get(_DOCUMENT_KEY)
            if text is not None:
                return json.loads(text)
            attrs = frame.attrs
            if any(key in attrs for key in _LEGACY_ATTRS):
                return {
                    "units": attrs.get("highalpha.units", {}),
                    "metadata": attrs.get("highalpha.metadata", {}),
                    "state_names": attrs.get("highalpha.state_names", []),
                }
            return {}
        sidecar = units_sidecar(path)
        return json.loads(sidecar.read_text(encoding="utf-8")) if sidecar.is_file() else {}
    except (ValueError, OSError) as problem:
        raise error(f"{path}: unreadable units and metadata ({problem})") from None


def read_time_history(path: str | os.PathLike[str], time_column: str = TIME) -> TimeHistory:
    """Read a time history file (see :meth:`TimeHistory.read`)."""
    return TimeHistory.read(path, time_column)
