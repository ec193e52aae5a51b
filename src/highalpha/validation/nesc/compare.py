"""Comparing a run with the reference tools: the band of the two closest tools plus a floor.

The passing rule, per recorded variable (every NESC column we produce that a tool recorded):

1. **Reference pair.** sim_04 and sim_05 when both recorded the variable (they agree most closely
   in every case where both exist); otherwise the two tools, among those that recorded it, whose
   largest mutual difference is smallest; a variable only one tool recorded is compared with that
   tool alone (a band of zero width).
2. **Band.** At each 0.1 s row both tools of the pair have, the band is ``[min(a, b), max(a, b)]``
   (angles: differences wrapped to +-180 deg, taken from tool a).
3. **Error.** The distance of our value from the band (zero inside it), maximised over the rows:
   ``max_error``. The variable passes when ``max_error <= allowed``, where ``allowed`` is the
   absolute floor of the variable's unit (:data:`FLOORS`).

Why a floor at all: two tools that agree to the last printed digit (sim_04 and sim_05 in the
ballistic cases) leave a band narrower than the round-off of the printed values and than the
truncation error of any fixed-step integrator; without a floor a correct simulation "fails" by 1e-6
ft. The floors (:data:`FLOORS`, tabulated in :mod:`highalpha.validation.nesc`) are set per unit,
well below anything a physical modelling difference produces, with the reason next to each.

The F-16 cases add a :class:`ReferenceAllowance` (built by
:func:`highalpha.validation.nesc.allowance.reference_allowance`): each tool's value widens by what
its identified integration scheme is estimated to err by (sim_05: Adams-Bashforth 2 at 100 Hz), and
our value at a row becomes its range over one reference frame either side. ``max_error`` is then the
distance between the two; ``max_error_without_allowance`` keeps the plain rule's.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from highalpha.validation.nesc.flight import SimulationResult
from highalpha.validation.nesc.references import ReferenceRun

__all__ = [
    "FLOORS",
    "FLOOR_REASONS",
    "PREFERRED_PAIR",
    "REFERENCE_FRAME_S",
    "BandOnRows",
    "CaseComparison",
    "ReferenceAllowance",
    "VariableComparison",
    "band_on_rows",
    "compare",
    "floor_for",
    "unit_of",
    "values_on_rows",
    "wrapped_difference",
]

PREFERRED_PAIR = ("04", "05")

#: One frame of the reference tool sim_05 in the F-16 cases (100 Hz), s.
REFERENCE_FRAME_S = 0.01

#: Absolute floor added to the reference band, by unit (column suffix; latitude and longitude are
#: ``deg_position``, attitude angles ``deg``). A floor is what the references themselves leave
#: unresolved -- the digits their CSVs carry, the rounding of their atmosphere tables, the
#: disagreement of equally valid tools where both implement the same model -- and stays far
#: below any modelling difference that matters: value, then the reason.
FLOOR_REASONS: dict[str, tuple[float, str]] = {
    "ft": (
        0.01,
        "positions are printed to 1e-4..1e-6 ft; 0.01 ft (3 mm) is 1/50 of the 0.5 ft "
        "the F-16 flies in 1 ms",
    ),
    "deg_position": (
        1e-6,
        "1e-6 deg of latitude is 0.36 ft on the ground, the position floor "
        "in angular terms at the scale of the F-16 runs",
    ),
    "deg": (
        2.5e-4,
        "three times the tools' own integration error on an exactly specified attitude problem: "
        "in case 2 (torque-free tumble, identical models) sim_05 ends 8.4e-5 deg of yaw away "
        "from sim_01 and sim_04, which agree to 4e-9 deg",
    ),
    "ft_s": (
        5e-4,
        "a 4e-6 relative density difference (sim_05's 5-digit sea-level density "
        "0.0023769 slug/ft^3 against the standard's 0.00237689) changes the cannonball "
        "velocities of cases 9 and 10 by 2e-4 ft/s in 30 s",
    ),
    "ft_min": (0.03, "the velocity floor times 60 (altitude rate is -60 V_down)"),
    "deg_s": (
        1.5e-4,
        "sim_05's roll rate jitters row to row by up to 1.5e-4 deg/s in the steady circles of "
        "cases 15 and 16 (|x_i - (x_i-1 + x_i+1)/2| from 60 s on; ours, and our model "
        "integrated as sim_05 integrates it, by 7e-5), four times its case-2 error (3.6e-5)",
    ),
    "ft_s2": (1e-7, "gravity changes by 3e-6 ft/s^2 per ft of altitude: the position floor"),
    "slug_ft3": (
        1e-8,
        "sim_05's sea-level density 0.0023769 against the standard's 0.00237689: 9e-9",
    ),
    "lbf_ft2": (
        0.03,
        "sim_04's sea-level pressure 2116.238 lbf/ft^2 against the standard's "
        "2116.217: 0.022; dynamic pressure shares the unit",
    ),
    "dgR": (
        1e-3,
        "temperatures printed to 1e-6 dgR; the altitude floor moves T by 4e-5 dgR, "
        "tabulated atmospheres by 1e-3",
    ),
    "ft_s_sound": (
        2e-3,
        "sim_05's sea-level speed of sound is 1.3e-3 ft/s below the "
        "standard's 1116.45 ft/s (gas-constant rounding)",
    ),
    "mach": (
        4e-6,
        "the speed-of-sound floor at the highest Mach of the set: 2.0 x 2e-3 / 995 ft/s (case 12)",
    ),
    "nmi_h": (3e-4, "the velocity floor in knots"),
    "lbf": (
        0.05,
        "F-16 forces (2e4 lbf) are printed to 7 significant digits, 0.01 lbf; "
        "0.05 lbf is 2.5e-6 of the F-16's lift",
    ),
    "ftlbf": (
        3.0,
        "sim_05's rolling moment jitters row to row by a median 0.38 and up to 3.0 ft lbf in "
        "the steady circle of case 16 (0.2 and 1.0 in case 15) where ours moves smoothly "
        "(median 1e-4); 3 ft lbf is 3e-4 deg of aileron",
    ),
}
FLOORS: dict[str, float] = {unit: value for unit, (value, _) in FLOOR_REASONS.items()}

_ANGLE_COLUMNS = ("eulerAngle_deg_Yaw", "eulerAngle_deg_Pitch", "eulerAngle_deg_Roll")
_WRAPPED = (*_ANGLE_COLUMNS, "longitude_deg")


def unit_of(column: str) -> str:
    """Unit suffix of a NESC column (``altitudeMsl_ft`` -> ``ft``; ``mach`` -> ``mach``)."""
    if column == "mach":
        return "mach"
    if column in ("latitude_deg", "longitude_deg"):
        return "deg_position"
    if column == "speedOfSound_ft_s":
        return "ft_s_sound"
    for suffix in ("ft_s2", "ft_min", "slug_ft3", "lbf_ft2", "nmi_h", "deg_s", "ft_s"):
        if column.endswith("_" + suffix) or f"_{suffix}_" in column:
            return suffix
    for suffix in ("ftlbf", "lbf", "dgR", "deg", "ft"):
        if column.endswith("_" + suffix) or f"_{suffix}_" in column:
            return suffix
    return ""


def floor_for(column: str) -> float:
    """The absolute floor of a column's unit (0 for a unit without one)."""
    return FLOORS.get(unit_of(column), 0.0)


def wrapped_difference(column: str, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a - b`` of a column; angles that wrap (heading, roll...) taken into -180..180 deg."""
    difference = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    if column in _WRAPPED:
        difference = (difference + 180.0) % 360.0 - 180.0
    return difference


@dataclass(frozen=True)
class VariableComparison:
    """One column: how far we are outside the reference band, and what is allowed."""

    column: str
    unit: str
    tools: tuple[str, ...]
    rows: int
    max_error: float
    allowed: float
    max_spread: float
    max_deviation: float
    worst_time_s: float
    max_error_without_allowance: float | None = None
    max_widening: float = 0.0

    @property
    def passed(self) -> bool:
        """Inside the band plus the floor at every compared row."""
        return bool(self.max_error <= self.allowed)

    def as_dict(self) -> dict:
        """JSON-ready summary."""
        return {
            "max_error": self.max_error,
            "allowed": self.allowed,
            "passed": self.passed,
            "tools": list(self.tools),
            "max_spread": self.max_spread,
            "max_deviation": self.max_deviation,
            "worst_time_s": self.worst_time_s,
            "rows": self.rows,
            "max_error_without_allowance": self.max_error_without_allowance,
            "max_widening": self.max_widening,
        }


@dataclass
class CaseComparison:
    """All columns of one case."""

    case: str
    variables: dict[str, VariableComparison] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """Every column passes."""
        return all(v.passed for v in self.variables.values())

    @property
    def failures(self) -> list[str]:
        """Columns outside the band plus floor."""
        return [name for name, v in self.variables.items() if not v.passed]

    def as_dict(self) -> dict:
        """``{"case", "passed", "variables": {name: {"max_error", "allowed", ...}}}``."""
        return {
            "case": self.case,
            "passed": self.passed,
            "variables": {name: v.as_dict() for name, v in self.variables.items()},
        }


def values_on_rows(run: ReferenceRun, column: str, rows: np.ndarray) -> np.ndarray:
    """The tool's values at ``rows`` (NaN where it has no such row)."""
    out = np.full(rows.size, np.nan)
    position = {int(r): i for i, r in enumerate(run.rows)}
    values = run.columns[column]
    for i, row in enumerate(rows):
        j = position.get(int(row))
        if j is not None:
            out[i] = values[j]
    return out


def _pair(column: str, runs: dict[str, ReferenceRun], rows: np.ndarray) -> tuple[str, ...]:
    having = [tool for tool, run in runs.items() if run.has(column)]
    if all(tool in having for tool in PREFERRED_PAIR):
        return PREFERRED_PAIR
    if len(having) < 2:
        return tuple(having)
    best: tuple[float, tuple[str, ...]] = (np.inf, tuple(having[:2]))
    for i, first in enumerate(having):
        a = values_on_rows(runs[first], column, rows)
        for second in having[i + 1 :]:
            b = values_on_rows(runs[second], column, rows)
            difference = np.abs(wrapped_difference(column, a, b))
            if np.any(np.isfinite(difference)):
                worst = float(np.nanmax(difference))
                if worst < best[0]:
                    best = (worst, (first, second))
    return best[1]


@dataclass(frozen=True)
class ReferenceAllowance:
    """What the reference tools' identified discretisation leaves open (the F-16 cases).

    Attributes
    ----------
    widening : dict of str to dict of str to numpy.ndarray
        Tool -> column -> half-width (>= 0) on our rows by which that tool's value is uncertain:
        for sim_05 the difference between our model integrated as sim_05 integrates it (AB2 at
        100 Hz) and our own integration.
    use_neighbourhood : bool
        Compare the band with our values over the result's neighbourhood of each row (one
        reference frame either side, :attr:`SimulationResult.neighbourhood`) rather than with
        the row alone.
    reasons : tuple of str
    """

    widening: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    use_neighbourhood: bool = True
    reasons: tuple[str, ...] = ()


def _excess(low_ours, high_ours, band_low, band_high):
    return np.maximum(0.0, np.maximum(low_ours - band_high, band_low - high_ours))


@dataclass(frozen=True)
class BandOnRows:
    """One column's band on our rows, relative to the pair's first tool ``a`` (angles wrapped).

    Attributes
    ----------
    tools : tuple of str
    a : numpy.ndarray
        The first tool's values (NaN where it has no row).
    plain_low, plain_high : numpy.ndarray
        The plain band ``[min(0, b - a), max(0, b - a)]``.
    low, high : numpy.ndarray
        The band that is judged: the plain one, or with an allowance each tool's value widened
        by its half-width.
    ours : numpy.ndarray
        Our value minus ``a``.
    ours_below, ours_above : numpy.ndarray
        How far our value reaches below and above ``ours`` over the row's neighbourhood (zero
        without an allowance that uses it).
    usable, broken : numpy.ndarray of bool
        Rows both tools and we have; rows the tools have and we do not.
    """

    tools: tuple[str, ...]
    a: np.ndarray
    plain_low: np.ndarray
    plain_high: np.ndarray
    low: np.ndarray
    high: np.ndarray
    ours: np.ndarray
    ours_below: np.ndarray
    ours_above: np.ndarray
    usable: np.ndarray
    broken: np.ndarray
    widest: float


def band_on_rows(
    column: str,
    result: SimulationResult,
    runs: dict[str, ReferenceRun],
    allowance: ReferenceAllowance | None = None,
    tools: tuple[str, ...] | None = None,
) -> BandOnRows | None:
    """The plain and the judged band of ``column`` on ``result``'s rows (``None``: no tool).

    ``tools`` defaults to the pair the passing rule picks (module docstring).
    """
    rows = np.rint(result.times / 0.1).astype(np.int64)
    ours_values = result.columns[column]
    tools = _pair(column, runs, rows) if tools is None else tools
    if not tools:
        return None
    a = values_on_rows(runs[tools[0]], column, rows)
    b = values_on_rows(runs[tools[1]], column, rows) if len(tools) > 1 else a
    usable = np.isfinite(a) & np.isfinite(b) & np.isfinite(ours_values)
    # NaN in ours where the tools have values is a failure, not a skipped row.
    broken = np.isfinite(a) & np.isfinite(b) & ~np.isfinite(ours_values)
    d_b = wrapped_difference(column, b, a)
    d_ours = wrapped_difference(column, ours_values, a)
    plain_low = np.minimum(0.0, d_b)
    plain_high = np.maximum(0.0, d_b)
    low, high = plain_low, plain_high
    zero = np.zeros_like(d_ours)
    below = above = zero
    widest = 0.0
    if allowance is not None:
        widen_a = allowance.widening.get(tools[0], {}).get(column, zero)
        widen_b = allowance.widening.get(tools[-1], {}).get(column, zero)
        low = np.minimum(-widen_a, d_b - widen_b)
        high = np.maximum(widen_a, d_b + widen_b)
        near = result.neighbourhood.get(column) if allowance.use_neighbourhood else None
        if near is not None:
            offsets = wrapped_difference(column, near, ours_values[:, None])
            below = np.maximum(0.0, -np.nanmin(offsets, axis=1))
            above = np.maximum(0.0, np.nanmax(offsets, axis=1))
        widest = float(np.nanmax(np.where(usable, np.maximum(widen_a, widen_b), 0.0)))
    return BandOnRows(
        tools, a, plain_low, plain_high, low, high, d_ours, below, above, usable, broken, widest
    )


def compare(
    result: SimulationResult,
    runs: dict[str, ReferenceRun],
    allowance: ReferenceAllowance | None = None,
) -> CaseComparison:
    """Compare every column of ``result`` a tool recorded with the reference band (see above).

    With ``allowance`` (the F-16 cases,
    :func:`highalpha.validation.nesc.allowance.reference_allowance`) each tool's value widens to
    ``value +- widening`` and our value to its range over the neighbourhood of the row;
    ``max_error`` is then the distance between the two, and ``max_error_without_allowance`` the
    plain rule's.
    """
    comparison = CaseComparison(result.case.name)
    for column in result.columns:
        if column == "time":
            continue
        band = band_on_rows(column, result, runs, allowance)
        if band is None:
            continue
        usable, broken = band.usable, band.broken
        if not usable.any() and not broken.any():
            continue
        d_ours = band.ours
        plain = np.where(usable, _excess(d_ours, d_ours, band.plain_low, band.plain_high), 0.0)
        plain = np.where(broken, np.inf, plain)
        excess = np.where(
            usable,
            _excess(d_ours - band.ours_below, d_ours + band.ours_above, band.low, band.high),
            0.0,
        )
        excess = np.where(broken, np.inf, excess)
        centre = 0.5 * (band.plain_low + band.plain_high)
        deviation = np.where(usable, np.abs(d_ours - centre), 0.0)
        worst = int(np.argmax(excess)) if np.any(excess > 0) else int(np.argmax(deviation))
        comparison.variables[column] = VariableComparison(
            column=column,
            unit=unit_of(column),
            tools=band.tools,
            rows=int(usable.sum() + broken.sum()),
            max_error=float(np.max(excess)),
            allowed=floor_for(column),
            max_spread=float(np.max(np.where(usable, band.plain_high - band.plain_low, 0.0))),
            max_deviation=float(np.max(deviation)),
            worst_time_s=float(result.times[worst]),
            max_error_without_allowance=None if allowance is None else float(np.max(plain)),
            max_widening=band.widest,
        )
    return comparison
