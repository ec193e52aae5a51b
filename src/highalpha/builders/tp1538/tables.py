"""TP-1538 Table III: breakpoints, the table specifications, and the table types of the readers
and of the vote (:class:`SourceTable`, :class:`Resolution`, :class:`VotedTable`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "ALPHA1",
    "ALPHA2",
    "BETA1",
    "DH1",
    "DH2",
    "DH_DEEP_STALL",
    "SOURCE_PRIORITY",
    "SPECS",
    "TABLE_NAMES",
    "TND8176_SUFFIX",
    "Resolution",
    "SourceFormatError",
    "SourceTable",
    "VoteError",
    "VotedTable",
    "check_against_spec",
    "frozen_array",
    "parse_float",
]

# --------------------------------------------------------------------------------------------
# Breakpoints (deg), from the report and identical in all three transcriptions
# --------------------------------------------------------------------------------------------

ALPHA1 = np.array([*range(-20, 65, 5), 70, 80, 90], dtype=float)
"""Angle of attack for the full-range tables, deg (20 points)."""
ALPHA2 = np.arange(-20.0, 50.0, 5.0)
"""Angle of attack for the leading-edge-flap tables, deg (14 points)."""
BETA1 = np.array(
    [-30, -25, -20, -15, -10, -8, -6, -4, -2, 0, 2, 4, 6, 8, 10, 15, 20, 25, 30], dtype=float
)
"""Sideslip, deg (19 points)."""
DH1 = np.array([-25.0, -10.0, 0.0, 10.0, 25.0])
"""Stabilator deflections of CX, CZ, Cm and eta, deg."""
DH2 = np.array([-25.0, 0.0, 25.0])
"""Stabilator deflections of Cn and Cl, deg."""
DH_DEEP_STALL = np.array([-25.0, -10.0, 0.0, 10.0, 15.0, 20.0, 25.0])
"""Stabilator deflections of the deep-stall increment dCm_ds, deg."""

for _array in (ALPHA1, ALPHA2, BETA1, DH1, DH2, DH_DEEP_STALL):
    _array.setflags(write=False)

_A1, _A2, _B, _DH1, _DH2, _DHDS = (
    ("alpha", ALPHA1),
    ("alpha", ALPHA2),
    ("beta", BETA1),
    (
        "dh",
        DH1,
    ),
    ("dh", DH2),
    ("dh", DH_DEEP_STALL),
)

# canonical name -> ((axis name, breakpoints), ...)
SPECS: dict[str, tuple[tuple[str, np.ndarray], ...]] = {
    "CX_basic": (_A1, _B, _DH1),
    "CZ_basic": (_A1, _B, _DH1),
    "Cm_basic": (_A1, _B, _DH1),
    "CY_basic": (_A1, _B),
    "Cn_basic": (_A1, _B, _DH2),
    "Cl_basic": (_A1, _B, _DH2),
    **{f"{c}_lef": (_A2, _B) for c in ("CX", "CZ", "Cm", "CY", "Cn", "Cl")},
    **{f"{c}_da20": (_A1, _B) for c in ("CY", "Cn", "Cl")},
    **{f"{c}_da20_lef": (_A2, _B) for c in ("CY", "Cn", "Cl")},
    **{f"{c}_dr30": (_A1, _B) for c in ("CY", "Cn", "Cl")},
    **{d: (_A1,) for d in ("CXq", "CZq", "Cmq", "CYp", "CYr", "Cnp", "Cnr", "Clp", "Clr")},
    **{
        f"d{d}_lef": (_A2,) for d in ("CXq", "CZq", "Cmq", "CYp", "CYr", "Cnp", "Cnr", "Clp", "Clr")
    },
    **{d: (_A1,) for d in ("dCX_sb", "dCZ_sb", "dCm_sb", "dCm", "dCn_beta", "dCl_beta", "dCn_da")},
    "eta_dh": (_DH1,),
    "dCm_ds": (_A1, _DHDS),
}

TABLE_NAMES: tuple[str, ...] = tuple(SPECS)
"""Canonical names of the TP-1538 Table III quantities, in report order of coefficients."""

SOURCE_PRIORITY: tuple[str, ...] = ("usu", "mscsim", "umn")
"""Order in which agreeing sources supply the voted value.  USU first: it carries the report
page of every table; UMN last: its lateral values are debiased by a floating subtraction."""

# Speed-brake tables in the MScSim file come from NASA TN D-8176 (comment in the XML), span
# alpha -10..90 and differ from the TP-1538 values: they are read under their own names so that
# they can never be voted against the TP-1538 ones.
TND8176_SUFFIX = "_tnd8176"


# --------------------------------------------------------------------------------------------
# Errors and data classes
# --------------------------------------------------------------------------------------------


class SourceFormatError(ValueError):
    """A transcription file is missing or does not have the expected layout or content."""


class VoteError(ValueError):
    """The candidate tables cannot be voted (mismatched grids, or no majority at a cell)."""


def frozen_array(values: np.ndarray | Sequence[float]) -> np.ndarray:
    array = np.array(values, dtype=float)  # always a private copy
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class SourceTable:
    """One TP-1538 table as given by one transcription.

    Parameters
    ----------
    name : str
        Canonical table name (see :data:`TABLE_NAMES`).
    axes : tuple of str
        Axis names, subset of ``("alpha", "beta", "dh")``; breakpoints in degrees.
    breakpoints : tuple of numpy.ndarray
        One strictly increasing array per axis.
    values : numpy.ndarray
        Shape ``tuple(len(b) for b in breakpoints)``, C order over `axes`.
    source : str
        ``"umn"``, ``"usu"`` or ``"mscsim"``.
    locator : str
        Where the numbers were read: file name(s), workbook sheet and report page, XML tags.
    """

    name: str
    axes: tuple[str, ...]
    breakpoints: tuple[np.ndarray, ...]
    values: np.ndarray
    source: str
    locator: str

    def __post_init__(self) -> None:
        breakpoints = tuple(frozen_array(b) for b in self.breakpoints)
        values = frozen_array(self.values)
        object.__setattr__(self, "axes", tuple(self.axes))
        object.__setattr__(self, "breakpoints", breakpoints)
        object.__setattr__(self, "values", values)
        _check_grid(self.name, self.axes, breakpoints, values)


@dataclass(frozen=True)
class Resolution:
    """One cell where the transcriptions disagree by more than the tolerance.

    Parameters
    ----------
    point : dict
        Axis name -> breakpoint value (deg).
    values : dict
        Source -> value it gives at `point` (UMN lateral values after beta = 0 debiasing).
    chosen : float
        The voted value (taken from the first agreeing source in :data:`SOURCE_PRIORITY`).
    agreeing : tuple of str
        Sources forming the majority, in :data:`SOURCE_PRIORITY` order.
    note : str
        Human-readable account of the resolution.
    """

    point: dict[str, float]
    values: dict[str, float]
    chosen: float
    agreeing: tuple[str, ...]
    note: str


@dataclass(frozen=True, eq=False)
class VotedTable:
    """A TP-1538 table after the cell-by-cell vote between transcriptions.

    Parameters
    ----------
    name, axes, breakpoints, values
        As in :class:`SourceTable`.
    sources : dict
        Source -> locator of every transcription that took part in the vote.
    resolutions : tuple of Resolution
        Every cell where the sources disagreed, in C order of the cells.
    notes : tuple of str
        Table-level notes (debiasing, single source, excluded sources, known outliers).
    """

    name: str
    axes: tuple[str, ...]
    breakpoints: tuple[np.ndarray, ...]
    values: np.ndarray
    sources: dict[str, str]
    resolutions: tuple[Resolution, ...] = ()
    notes: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        breakpoints = tuple(frozen_array(b) for b in self.breakpoints)
        values = frozen_array(self.values)
        object.__setattr__(self, "axes", tuple(self.axes))
        object.__setattr__(self, "breakpoints", breakpoints)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "resolutions", tuple(self.resolutions))
        object.__setattr__(self, "notes", tuple(self.notes))
        _check_grid(self.name, self.axes, breakpoints, values)


def _check_grid(
    name: str, axes: tuple[str, ...], breakpoints: tuple[np.ndarray, ...], values: np.ndarray
) -> None:
    if len(axes) != len(breakpoints):
        raise ValueError(f"{name}: {len(axes)} axes but {len(breakpoints)} breakpoint arrays")
    expected_shape = tuple(len(b) for b in breakpoints)
    if values.shape != expected_shape:
        raise ValueError(f"{name}: values shape {values.shape} != breakpoints {expected_shape}")
    for axis, points in zip(axes, breakpoints, strict=True):
        if points.ndim != 1 or (points.size > 1 and not np.all(np.diff(points) > 0)):
            raise ValueError(f"{name}: breakpoints of {axis!r} are not strictly increasing 1-D")


def check_against_spec(table: SourceTable, where: str) -> None:
    """Raise if `table` is not on the canonical grid of its name."""
    spec = SPECS[table.name]
    axes = tuple(axis for axis, _ in spec)
    if table.axes != axes:
        raise SourceFormatError(f"{where}: axes {table.axes} for {table.name}, expected {axes}")
    for (axis, expected), found in zip(spec, table.breakpoints, strict=True):
        if found.shape != expected.shape or not np.array_equal(found, expected):
            raise SourceFormatError(
                f"{where}: {axis} breakpoints {found.tolist()} for {table.name}, "
                f"expected {expected.tolist()}"
            )


def parse_float(token: str, where: str) -> float:
    try:
        value = float(token)
    except ValueError:
        raise SourceFormatError(f"{where}: non-numeric entry {token!r}") from None
    if not math.isfinite(value):
        raise SourceFormatError(f"{where}: non-finite entry {token!r}")
    return value


# --------------------------------------------------------------------------------------------
# UMN .dat files
