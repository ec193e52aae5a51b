"""Checks run when a flight record is loaded.

- **Time** must be finite and strictly increasing: a duplicate or reversed sample is an error
  (:class:`~highalpha.flight.errors.TimeAxisError`) naming the row, because nothing downstream can
  guess which of two samples is right.
- **Gaps**: an interval longer than ``(1 + tolerance)`` nominal sample intervals (the median) is a
  gap; an interval shorter than ``(1 - tolerance)`` is an irregular sample. Both are reported and
  kept local: the extraction invalidates only the slices whose differentiation window spans them.
- **Drop-outs**: runs of NaN per channel are reported and give a per-channel validity mask.
- **Ranges**: values outside a quantity's physical range (:data:`~highalpha.flight.QUANTITIES`)
  are flagged per sample; they are never clipped or removed.

Rows are counted from 0 over the data samples (for a CSV file, data row ``k`` is line ``k + 2``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from highalpha.flight.errors import TimeAxisError

__all__ = [
    "DEFAULT_GAP_TOLERANCE",
    "CheckReport",
    "DropOut",
    "Gap",
    "RangeFlag",
    "bridge_dropouts",
    "check_time",
    "find_dropouts",
    "find_gaps",
    "flag_range",
    "irregular_intervals",
    "nominal_interval",
]

#: Relative deviation of a sample interval from the nominal one that counts as a gap/irregular.
DEFAULT_GAP_TOLERANCE = 0.01


@dataclass(frozen=True)
class Gap:
    """An irregular sample interval between rows ``row`` and ``row + 1``.

    ``duration`` is the actual interval (s), ``expected`` the nominal one; ``kind`` is ``"gap"``
    (longer: samples missing) or ``"irregular"`` (shorter).
    """

    row: int
    time: float
    duration: float
    expected: float
    kind: str

    def __str__(self) -> str:
        missing = self.duration / self.expected - 1.0
        detail = f"about {missing:.3g} samples missing" if self.kind == "gap" else "short interval"
        return (
            f"{self.kind} after row {self.row} (t = {self.time:.6g} s): interval "
            f"{self.duration:.6g} s vs {self.expected:.6g} s ({detail})"
        )


@dataclass(frozen=True)
class DropOut:
    """A run of NaN samples of one channel, rows ``first..last`` inclusive."""

    quantity: str
    first: int
    last: int

    @property
    def count(self) -> int:
        """Number of samples in the run."""
        return self.last - self.first + 1

    def __str__(self) -> str:
        rows = f"row {self.first}" if self.count == 1 else f"rows {self.first}..{self.last}"
        return f"{self.quantity}: drop-out at {rows} ({self.count} samples)"


@dataclass(frozen=True)
class RangeFlag:
    """Samples of one channel outside its physical range (flagged, not changed)."""

    quantity: str
    count: int
    first: int
    minimum: float
    maximum: float
    low: float
    high: float
    unit: str

    def __str__(self) -> str:
        return (
            f"{self.quantity}: {self.count} samples outside {self.low:g}..{self.high:g} "
            f"{self.unit} (first at row {self.first}; min {self.minimum:.6g}, "
            f"max {self.maximum:.6g})"
        )


@dataclass
class CheckReport:
    """What the load-time checks found (nothing here changes the data)."""

    samples: int = 0
    nominal_interval: float = float("nan")
    declared_sample_rate: float | None = None
    gap_tolerance: float = DEFAULT_GAP_TOLERANCE
    gaps: list[Gap] = field(default_factory=list)
    dropouts: list[DropOut] = field(default_factory=list)
    range_flags: list[RangeFlag] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def sample_rate(self) -> float:
        """Nominal sample rate from the median interval (Hz)."""
        return 1.0 / self.nominal_interval

    @property
    def clean(self) -> bool:
        """True when no gap, drop-out, range flag or note was found."""
        return not (self.gaps or self.dropouts or self.range_flags or self.notes)

    def lines(self) -> list[str]:
        """One line per finding."""
        out = [
            f"{self.samples} samples at {self.sample_rate:.6g} Hz "
            f"(nominal interval {self.nominal_interval:.6g} s)"
        ]
        out += [str(g) for g in self.gaps]
        out += [str(d) for d in self.dropouts]
        out += [str(r) for r in self.range_flags]
        out += list(self.notes)
        return out

    def __str__(self) -> str:
        return "\n".join(self.lines())


def check_time(time: np.ndarray, source: str = "record") -> None:
    """Raise :class:`TimeAxisError` unless ``time`` is finite and strictly increasing."""
    if time.size < 2:
        raise TimeAxisError(f"{source}: time has {time.size} sample(s); need at least 2")
    finite = np.isfinite(time)
    if not finite.all():
        row = int(np.flatnonzero(~finite)[0])
        raise TimeAxisError(f"{source}: time is not finite at row {row} ({float(time[row])!r})")
    step = np.diff(time)
    if (step <= 0.0).any():
        row = int(np.flatnonzero(step <= 0.0)[0]) + 1
        what = "duplicates" if step[row - 1] == 0.0 else "goes back from"
        raise TimeAxisError(
            f"{source}: time is not strictly increasing: row {row} (t = {float(time[row])!r} s) "
            f"{what} row {row - 1} (t = {float(time[row - 1])!r} s)"
        )


def nominal_interval(time: np.ndarray) -> float:
    """The median sample interval (s): robust to a few gaps."""
    return float(np.median(np.diff(time)))


def irregular_intervals(
    time: np.ndarray, interval: float, tolerance: float = DEFAULT_GAP_TOLERANCE
) -> np.ndarray:
    """Boolean mask (n - 1) of intervals deviating from ``interval`` by more than ``tolerance``."""
    return np.abs(np.diff(time) - interval) > tolerance * interval


def find_gaps(
    time: np.ndarray, interval: float, tolerance: float = DEFAULT_GAP_TOLERANCE
) -> list[Gap]:
    """Every irregular interval as a :class:`Gap`."""
    step = np.diff(time)
    rows = np.flatnonzero(irregular_intervals(time, interval, tolerance))
    return [
        Gap(
            row=int(k),
            time=float(time[k]),
            duration=float(step[k]),
            expected=interval,
            kind="gap" if step[k] > interval else "irregular",
        )
        for k in rows
    ]


def find_dropouts(quantity: str, values: np.ndarray) -> list[DropOut]:
    """Runs of non-finite samples of one channel."""
    bad = ~np.isfinite(values)
    if not bad.any():
        return []
    edges = np.diff(np.concatenate(([0], bad.astype(np.int8), [0])))
    starts = np.flatnonzero(edges == 1)
    stops = np.flatnonzero(edges == -1) - 1
    return [DropOut(quantity, int(a), int(b)) for a, b in zip(starts, stops, strict=True)]


def flag_range(
    quantity: str, values: np.ndarray, low: float, high: float, unit: str
) -> tuple[np.ndarray, RangeFlag | None]:
    """Mask of finite samples inside ``low..high`` (NaN counts as inside) and the flag, if any."""
    with np.errstate(invalid="ignore"):
        outside = (values < low) | (values > high)
    if not outside.any():
        return np.ones(values.shape, bool), None
    picked = values[outside]
    flag = RangeFlag(
        quantity=quantity,
        count=int(outside.sum()),
        first=int(np.flatnonzero(outside)[0]),
        minimum=float(picked.min()),
        maximum=float(picked.max()),
        low=low,
        high=high,
        unit=unit,
    )
    return ~outside, flag


def bridge_dropouts(
    values: np.ndarray, name: str, label: str, error: type[ValueError] = ValueError
) -> np.ndarray:
    """A copy of ``values`` with NaN samples (drop-outs) bridged linearly between their finite
    neighbours; a channel with no finite sample raises ``error`` naming ``label`` and ``name``."""
    values = np.asarray(values, dtype=float).copy()
    bad = ~np.isfinite(values)
    if bad.all():
        raise error(f"record {label}: {name} has no finite sample")
    if bad.any():
        index = np.arange(values.size)
        values[bad] = np.interp(index[bad], index[~bad], values[~bad])
    return values
