"""Readers for three transcriptions of NASA TP-1538 Table III and a cell-by-cell 2-of-3 vote.

NASA TP-1538 (Nguyen et al., 1979) tabulates the low-speed F-16 aerodynamic data used by most
public high-angle-of-attack F-16 models.  Three independent transcriptions exist:

``umn``
    The University of Minnesota ("hifi", R. S. Russell) ``.dat`` files: whitespace-separated
    numbers without a header, flattened with alpha varying fastest, then beta, then dh.  Its
    lateral statics carry an alpha-wise constant at beta = 0 that the other two do not (see
    :func:`remove_umn_beta0_offsets`), and a few damping entries are known outliers.
``usu``
    The Utah State University AeroLab digitization (workbook sheets exported to CSV): alpha rows
    and beta (or dh) columns with a header row; one CSV per sheet table.
``mscsim``
    MScSim ``f16_fdm.xml``: one XML element per table, a header row of beta (or dh) values then
    one row per alpha that starts with the alpha value; 1-D tables are ``alpha value`` rows.

Every table is returned as a :class:`SourceTable` on canonical axes ``("alpha", "beta", "dh")``
(subsets thereof) in degrees, values in C order over the axes.  :func:`vote` compares the
candidates cell by cell and keeps the value that at least two transcriptions agree on;
:func:`build_voted_tables` does the whole job for the ``data/tp1538`` folder and records every
disagreement as a :class:`Resolution`.

Conventions (all angles in degrees):

* ``*_basic`` tables are the TP-1538 C(alpha, beta, dh) tables; ``*_lef`` tables are the *total*
  coefficient at the other leading-edge-flap setting, as tabulated (the build-up uses
  ``C_lef - C_basic(dh=0)`` with the factor ``1 - dlef/25``).  Their alpha axis is also named
  ``"alpha"`` but spans -20..45 deg only.
* ``*_da20`` / ``*_dr30`` are the total coefficients with 20 deg aileron / 30 deg rudder.
* Damping derivatives are per unit ``q cbar / 2V`` or ``p b / 2V``, ``r b / 2V``; speed-brake
  increments per ``dsb / 60``; ``dCn_beta`` and ``dCl_beta`` per degree of beta (as the UMN
  ``nlplant.c`` uses them).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from defusedxml import ElementTree

__all__ = [
    "ALPHA1",
    "ALPHA2",
    "BETA1",
    "DH1",
    "DH2",
    "DH_DEEP_STALL",
    "SOURCE_PRIORITY",
    "TABLE_NAMES",
    "UMN_UNMAPPED_FILES",
    "Resolution",
    "SourceFormatError",
    "SourceTable",
    "VoteError",
    "VotedTable",
    "build_voted_tables",
    "read_mscsim",
    "read_umn",
    "read_usu",
    "remove_umn_beta0_offsets",
    "vote",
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
_SPECS: dict[str, tuple[tuple[str, np.ndarray], ...]] = {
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

TABLE_NAMES: tuple[str, ...] = tuple(_SPECS)
"""Canonical names of the TP-1538 Table III quantities, in report order of coefficients."""

SOURCE_PRIORITY: tuple[str, ...] = ("usu", "mscsim", "umn")
"""Order in which agreeing sources supply the voted value.  USU first: it carries the report
page of every table; UMN last: its lateral values are debiased by a floating subtraction."""

# Speed-brake tables in the MScSim file come from NASA TN D-8176 (comment in the XML), span
# alpha -10..90 and differ from the TP-1538 values: they are read under their own names so that
# they can never be voted against the TP-1538 ones.
_MSCSIM_TND8176_SUFFIX = "_tnd8176"

UMN_UNMAPPED_FILES: dict[str, str] = {
    "CM1020_ALPHA1_103.dat": (
        "not loaded by the UMN loader hifi_F16_AeroData.c, no counterpart in the USU "
        "digitization or the MScSim file, values only 0/+-0.015 vs alpha: meaning unidentified, "
        "so it is not mapped to any TP-1538 quantity"
    ),
}
"""UMN files deliberately left out, with the reason."""

# --------------------------------------------------------------------------------------------
# Errors and data classes
# --------------------------------------------------------------------------------------------


class SourceFormatError(ValueError):
    """A transcription file is missing or does not have the expected layout or content."""


class VoteError(ValueError):
    """The candidate tables cannot be voted (mismatched grids, or no majority at a cell)."""


def _frozen_array(values: np.ndarray | Sequence[float]) -> np.ndarray:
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
        breakpoints = tuple(_frozen_array(b) for b in self.breakpoints)
        values = _frozen_array(self.values)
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
        breakpoints = tuple(_frozen_array(b) for b in self.breakpoints)
        values = _frozen_array(self.values)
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


def _check_against_spec(table: SourceTable, where: str) -> None:
    """Raise if `table` is not on the canonical grid of its name."""
    spec = _SPECS[table.name]
    axes = tuple(axis for axis, _ in spec)
    if table.axes != axes:
        raise SourceFormatError(f"{where}: axes {table.axes} for {table.name}, expected {axes}")
    for (axis, expected), found in zip(spec, table.breakpoints, strict=True):
        if found.shape != expected.shape or not np.array_equal(found, expected):
            raise SourceFormatError(
                f"{where}: {axis} breakpoints {found.tolist()} for {table.name}, "
                f"expected {expected.tolist()}"
            )


def _parse_float(token: str, where: str) -> float:
    try:
        value = float(token)
    except ValueError:
        raise SourceFormatError(f"{where}: non-numeric entry {token!r}") from None
    if not math.isfinite(value):
        raise SourceFormatError(f"{where}: non-finite entry {token!r}")
    return value


# --------------------------------------------------------------------------------------------
# UMN .dat files
# --------------------------------------------------------------------------------------------

# canonical name -> file stem; the stem names its breakpoint sets (ALPHA1, BETA1, DH2, ...),
# which the reader checks against the canonical grid.
_UMN_FILES: dict[str, str] = {
    "CX_basic": "CX0120_ALPHA1_BETA1_DH1_201",
    "CZ_basic": "CZ0120_ALPHA1_BETA1_DH1_301",
    "Cm_basic": "CM0120_ALPHA1_BETA1_DH1_101",
    "CY_basic": "CY0320_ALPHA1_BETA1_401",
    "Cn_basic": "CN0120_ALPHA1_BETA1_DH2_501",
    "Cl_basic": "CL0120_ALPHA1_BETA1_DH2_601",
    "CX_lef": "CX0820_ALPHA2_BETA1_202",
    "CZ_lef": "CZ0820_ALPHA2_BETA1_302",
    "Cm_lef": "CM0820_ALPHA2_BETA1_102",
    "CY_lef": "CY0820_ALPHA2_BETA1_402",
    "Cn_lef": "CN0820_ALPHA2_BETA1_502",
    "Cl_lef": "CL0820_ALPHA2_BETA1_602",
    "CY_da20": "CY0620_ALPHA1_BETA1_403",
    "Cn_da20": "CN0620_ALPHA1_BETA1_504",
    "Cl_da20": "CL0620_ALPHA1_BETA1_604",
    "CY_da20_lef": "CY0920_ALPHA2_BETA1_404",
    "Cn_da20_lef": "CN0920_ALPHA2_BETA1_505",
    "Cl_da20_lef": "CL0920_ALPHA2_BETA1_605",
    "CY_dr30": "CY0720_ALPHA1_BETA1_405",
    "Cn_dr30": "CN0720_ALPHA1_BETA1_503",
    "Cl_dr30": "CL0720_ALPHA1_BETA1_603",
    "CXq": "CX1120_ALPHA1_204",
    "CZq": "CZ1120_ALPHA1_304",
    "Cmq": "CM1120_ALPHA1_104",
    "CYp": "CY1220_ALPHA1_408",
    "Cnp": "CN1220_ALPHA1_508",
    "Clp": "CL1220_ALPHA1_608",
    "CYr": "CY1320_ALPHA1_406",
    "Cnr": "CN1320_ALPHA1_506",
    "Clr": "CL1320_ALPHA1_606",
    "dCXq_lef": "CX1420_ALPHA2_205",
    "dCZq_lef": "CZ1420_ALPHA2_305",
    "dCmq_lef": "CM1420_ALPHA2_105",
    "dCYp_lef": "CY1520_ALPHA2_409",
    "dCnp_lef": "CN1520_ALPHA2_509",
    "dClp_lef": "CL1520_ALPHA2_609",
    "dCYr_lef": "CY1620_ALPHA2_407",
    "dCnr_lef": "CN1620_ALPHA2_507",
    "dClr_lef": "CL1620_ALPHA2_607",
    "dCm": "CM9999_ALPHA1_brett",
    "dCn_beta": "CN9999_ALPHA1_brett",
    "dCl_beta": "CL9999_ALPHA1_brett",
    "eta_dh": "ETA_DH1_brett",
}

_UMN_BREAKPOINT_FILES = ("ALPHA1", "ALPHA2", "BETA1", "DH1", "DH2")
_UMN_AXIS_OF_SET = {"ALPHA1": "alpha", "ALPHA2": "alpha", "BETA1": "beta", "DH1": "dh", "DH2": "dh"}


def _read_umn_numbers(path: Path) -> np.ndarray:
    if not path.is_file():
        raise SourceFormatError(f"{path}: missing UMN file")
    tokens = path.read_text(encoding="ascii", errors="replace").split()
    if not tokens:
        raise SourceFormatError(f"{path.name}: empty file")
    return np.array([_parse_float(t, f"{path.name} entry {i}") for i, t in enumerate(tokens)])


def read_umn(directory: Path) -> dict[str, SourceTable]:
    """Read the UMN "hifi" ``.dat`` transcription.

    The files are flattened with alpha varying fastest, then beta, then dh (the order of the
    Fortran-style loops in ``hifi_F16_AeroData.c``); the result is reordered to C order over
    ``(alpha, beta, dh)``.  Lateral tables are returned as transcribed, i.e. *with* their
    beta = 0 offsets (see :func:`remove_umn_beta0_offsets`).

    Parameters
    ----------
    directory : pathlib.Path
        The ``umn_dat`` folder.

    Returns
    -------
    dict of str to SourceTable
        Keyed by canonical name; ``CM1020_ALPHA1_103.dat`` is not mapped
        (see :data:`UMN_UNMAPPED_FILES`).

    Raises
    ------
    SourceFormatError
        A file is missing, non-numeric, has the wrong number of entries, or its breakpoint
        file differs from the report's breakpoints.
    """
    directory = Path(directory)
    breakpoint_sets: dict[str, np.ndarray] = {}
    for set_name in _UMN_BREAKPOINT_FILES:
        path = directory / f"{set_name}.dat"
        points = _read_umn_numbers(path)
        expected = {"ALPHA1": ALPHA1, "ALPHA2": ALPHA2, "BETA1": BETA1, "DH1": DH1, "DH2": DH2}
        if not np.array_equal(points, expected[set_name]):
            raise SourceFormatError(
                f"{path.name}: breakpoints {points.tolist()} differ from TP-1538 {set_name}"
            )
        breakpoint_sets[set_name] = points

    tables: dict[str, SourceTable] = {}
    for name, stem in _UMN_FILES.items():
        path = directory / f"{stem}.dat"
        set_names = [token for token in stem.split("_") if token in breakpoint_sets]
        axes = tuple(_UMN_AXIS_OF_SET[s] for s in set_names)
        breakpoints = tuple(breakpoint_sets[s] for s in set_names)
        shape = tuple(len(b) for b in breakpoints)
        flat = _read_umn_numbers(path)
        if flat.size != math.prod(shape):
            raise SourceFormatError(
                f"{path.name}: {flat.size} numbers, expected {math.prod(shape)} for {shape}"
            )
        # alpha fastest: the file is C order over reversed axes (dh, beta, alpha)
        values = flat.reshape(shape[::-1]).transpose()
        table = SourceTable(name, axes, breakpoints, values, "umn", path.name)
        _check_against_spec(table, path.name)
        tables[name] = table
    return tables


_UMN_LATERAL_BASE: dict[str, str] = {
    # table -> table whose beta = 0 value is the offset (a control-deflected table carries the
    # offset of its undeflected counterpart: dh = 0 for basic tables, the LEF table for LEF)
    **{f"{c}_basic": f"{c}_basic" for c in ("CY", "Cn", "Cl")},
    **{f"{c}_lef": f"{c}_lef" for c in ("CY", "Cn", "Cl")},
    **{f"{c}_da20": f"{c}_basic" for c in ("CY", "Cn", "Cl")},
    **{f"{c}_dr30": f"{c}_basic" for c in ("CY", "Cn", "Cl")},
    **{f"{c}_da20_lef": f"{c}_lef" for c in ("CY", "Cn", "Cl")},
}


def remove_umn_beta0_offsets(
    umn: Mapping[str, SourceTable],
) -> tuple[dict[str, SourceTable], dict[str, np.ndarray]]:
    """Subtract the alpha-wise beta = 0 constant from the UMN lateral static tables.

    The UMN lateral statics equal the printed tables plus, at each alpha (and dh), the value
    the UMN table itself has at beta = 0; USU and MScSim have exactly 0 there.  Control-deflected
    tables (``*_da20``, ``*_dr30``, ``*_da20_lef``) carry the offset of their undeflected table
    (``*_basic`` at dh = 0, or ``*_lef``), so the control increments are unaffected.

    Parameters
    ----------
    umn : mapping of str to SourceTable
        As returned by :func:`read_umn`.

    Returns
    -------
    tables : dict of str to SourceTable
        Copy of `umn` with the lateral static tables debiased (other tables unchanged).
    offsets : dict of str to numpy.ndarray
        Table name -> offset removed, shaped like the table without its beta axis
        (``(alpha,)`` or ``(alpha, dh)``).
    """
    tables = dict(umn)
    offsets: dict[str, np.ndarray] = {}
    for name, base_name in _UMN_LATERAL_BASE.items():
        if name not in umn:
            continue
        if base_name not in umn:
            raise VoteError(f"UMN {name}: its offset table {base_name} is missing")
        table, base = umn[name], umn[base_name]
        zero_index = int(np.flatnonzero(base.breakpoints[1] == 0.0)[0])
        offset = base.values[:, zero_index, ...]
        if offset.ndim == 2 and table.values.ndim == 2:  # deflected table vs basic(dh): take dh=0
            offset = offset[:, int(np.flatnonzero(base.breakpoints[2] == 0.0)[0])]
        offsets[name] = _frozen_array(offset)
        tables[name] = SourceTable(
            name,
            table.axes,
            table.breakpoints,
            table.values - np.expand_dims(offset, axis=1),
            table.source,
            f"{table.locator} (minus beta=0 value of {umn[base_name].locator})",
        )
    return tables, offsets


# --------------------------------------------------------------------------------------------
# USU CSV files
# --------------------------------------------------------------------------------------------

_USU_FILES: dict[str, tuple[str, ...]] = {
    "CX_basic": tuple(
        f"{i:02d}_C_X(a,b,d_h={d}).csv" for i, d in zip(range(1, 6), DH1.astype(int), strict=True)
    ),
    "CZ_basic": tuple(
        f"{i:02d}_C_Z(a,b,d_h={d}).csv" for i, d in zip(range(8, 13), DH1.astype(int), strict=True)
    ),
    "Cm_basic": tuple(
        f"{i:02d}_C_m(a,b,d_h={d}).csv" for i, d in zip(range(15, 20), DH1.astype(int), strict=True)
    ),
    "CY_basic": ("24_C_Y(a,b).csv",),
    "Cn_basic": tuple(
        f"{i:02d}_C_n(a,b,d_h={d}).csv" for i, d in zip(range(30, 33), DH2.astype(int), strict=True)
    ),
    "Cl_basic": tuple(
        f"{i:02d}_C_l(a,b,d_h={d}).csv" for i, d in zip(range(39, 42), DH2.astype(int), strict=True)
    ),
    "CX_lef": ("06_C_X,lef(a,b).csv",),
    "CZ_lef": ("13_C_Z,lef(a,b).csv",),
    "Cm_lef": ("20_C_m,lef(a,b).csv",),
    "CY_lef": ("25_C_Y,lef(a,b).csv",),
    "Cn_lef": ("33_C_n,lef(a,b).csv",),
    "Cl_lef": ("42_C_l,lef(a,b).csv",),
    "CY_da20": ("26_C_Y,d_a=20(a,b).csv",),
    "Cn_da20": ("34_C_n,d_a=20(a,b).csv",),
    "Cl_da20": ("43_C_l,d_a=20(a,b).csv",),
    "CY_da20_lef": ("27_C_Y,d_a=20,lef(a,b).csv",),
    "Cn_da20_lef": ("35_C_n,d_a=20,lef(a,b).csv",),
    "Cl_da20_lef": ("44_C_l,d_a=20,lef(a,b).csv",),
    "CY_dr30": ("28_C_Y,d_r=30(a,b).csv",),
    "Cn_dr30": ("36_C_n,d_r=30(a,b).csv",),
    "Cl_dr30": ("45_C_l,d_r=30(a,b).csv",),
    "CXq": ("07_C_X_q(a).csv",),
    "CZq": ("14_C_Z_q(a).csv",),
    "Cmq": ("22_C_m_q(a).csv",),
    "CYp": ("29_C_Y_p(a).csv",),
    "CYr": ("29_C_Y_r(a).csv",),
    "Cnp": ("38_C_n_p(a).csv",),
    "Cnr": ("37_C_n_r(a).csv",),
    "Clp": ("47_C_l_p(a).csv",),
    "Clr": ("46_C_l_r(a).csv",),
    "dCXq_lef": ("07_DC_X_q,lef(a).csv",),
    "dCZq_lef": ("14_DC_Z_q,lef(a).csv",),
    "dCmq_lef": ("22_DC_m_q,lef(a).csv",),
    "dCYp_lef": ("29_DC_Y_p,lef(a).csv",),
    "dCYr_lef": ("29_DC_Y_r,lef(a).csv",),
    "dCnp_lef": ("38_DC_n_p,lef(a).csv",),
    "dCnr_lef": ("38_DC_n_r,lef(a).csv",),
    "dClp_lef": ("47_DC_l_p,lef(a).csv",),
    "dClr_lef": ("46_DC_l_r,lef(a).csv",),
    "dCX_sb": ("07_DC_X,sb(a).csv",),
    "dCZ_sb": ("14_DC_Z,sb(a).csv",),
    "dCm_sb": ("21_DC_m,sb(a).csv",),
    "dCm": ("21_DC_m(a).csv",),
    "dCn_beta": ("37_DC_n_b(a).csv",),
    "dCl_beta": ("46_DC_l_b(a).csv",),
    "dCn_da": ("37_DC_n_d_a(a).csv",),
    "eta_dh": ("21_n_d_h(d_h).csv",),
    "dCm_ds": ("23_DC_m,ds(a,d_h).csv",),
}

_USU_AXIS_LABELS = {"alpha_deg": "alpha", "beta_deg": "beta", "d_h_deg": "dh"}


def _read_usu_csv(path: Path) -> tuple[tuple[str, ...], tuple[np.ndarray, ...], np.ndarray]:
    """Return (axes, breakpoints, values) of one USU CSV (2-D: rows x columns, or 1-D)."""
    if not path.is_file():
        raise SourceFormatError(f"{path}: missing USU file")
    with path.open(newline="", encoding="utf-8") as handle:
        rows = [row for row in csv.reader(handle) if any(cell.strip() for cell in row)]
    if len(rows) < 2:
        raise SourceFormatError(f"{path.name}: fewer than two rows")
    header, body = rows[0], rows[1:]
    labels = header[0].split("\\")
    try:
        axes = tuple(_USU_AXIS_LABELS[label.strip()] for label in labels)
    except KeyError:
        raise SourceFormatError(f"{path.name}: unknown header cell {header[0]!r}") from None
    for number, row in enumerate(body, start=2):
        if len(row) != len(header):
            raise SourceFormatError(
                f"{path.name} line {number}: {len(row)} cells, header has {len(header)}"
            )
    numbers = np.array(
        [
            [_parse_float(cell, f"{path.name} line {number}") for cell in row]
            for number, row in enumerate(body, start=2)
        ]
    )
    row_points = numbers[:, 0]
    if len(axes) == 1:  # "alpha_deg,<quantity>": one value column
        if len(header) != 2:
            raise SourceFormatError(f"{path.name}: 1-D table with {len(header) - 1} columns")
        return axes, (row_points,), numbers[:, 1]
    column_points = np.array([_parse_float(cell, f"{path.name} header") for cell in header[1:]])
    return axes, (row_points, column_points), numbers[:, 1:]


def _usu_sheet_index(directory: Path) -> dict[str, str]:
    """File name -> workbook sheet name (with report page), from INDEX.csv if present."""
    index_path = directory / "INDEX.csv"
    if not index_path.is_file():
        return {}
    with index_path.open(newline="", encoding="utf-8") as handle:
        return {row["file"]: row["xlsx_sheet"] for row in csv.DictReader(handle)}


def read_usu(directory: Path) -> dict[str, SourceTable]:
    """Read the USU AeroLab digitization (one CSV per workbook table).

    Each CSV has a header row ``alpha_deg\\beta_deg,<beta...>`` (or ``alpha_deg\\d_h_deg``) and
    one row per alpha; 1-D tables are ``alpha_deg,<quantity>`` (``d_h_deg`` for eta).  Tables
    at several dh (one CSV each) are stacked on a trailing dh axis.

    Parameters
    ----------
    directory : pathlib.Path
        The ``usu_csv`` folder.

    Returns
    -------
    dict of str to SourceTable
        Keyed by canonical name; locators give CSV name, workbook sheet and report page.

    Raises
    ------
    SourceFormatError
        A file is missing, malformed, or not on the report's breakpoints.
    """
    directory = Path(directory)
    sheets = _usu_sheet_index(directory)
    tables: dict[str, SourceTable] = {}
    for name, files in _USU_FILES.items():
        parts = [_read_usu_csv(directory / file) for file in files]
        axes, breakpoints, values = parts[0]
        for file, (other_axes, other_points, _) in zip(files[1:], parts[1:], strict=True):
            same = other_axes == axes and all(
                np.array_equal(a, b) for a, b in zip(other_points, breakpoints, strict=True)
            )
            if not same:
                raise SourceFormatError(f"{file}: grid differs from {files[0]}")
        if len(files) > 1:
            # one CSV per dh: the dh value is the report's, in file order
            axes = (*axes, "dh")
            breakpoints = (*breakpoints, _SPECS[name][-1][1])
            values = np.stack([part[2] for part in parts], axis=-1)
        locator = "; ".join(
            f"{file} [sheet {sheets[file]!r}]" if file in sheets else file for file in files
        )
        table = SourceTable(name, axes, breakpoints, values, "usu", locator)
        _check_against_spec(table, files[0])
        tables[name] = table
    return tables


# --------------------------------------------------------------------------------------------
# MScSim XML
# --------------------------------------------------------------------------------------------

_MSCSIM_TAGS: dict[str, tuple[str, ...]] = {
    "CX_basic": ("cx_dh_n25", "cx_dh_n10", "cx_dh_0", "cx_dh_p10", "cx_dh_p25"),
    "CZ_basic": ("cz_dh_n25", "cz_dh_n10", "cz_dh_0", "cz_dh_p10", "cz_dh_p25"),
    "Cm_basic": ("cm_dh_n25", "cm_dh_n10", "cm_dh_0", "cm_dh_p10", "cm_dh_p25"),
    "CY_basic": ("cy",),
    "Cn_basic": ("cn_dh_n25", "cn_dh_0", "cn_dh_p25"),
    "Cl_basic": ("cl_dh_n25", "cl_dh_0", "cl_dh_p25"),
    **{f"{c}_lef": (f"{c.lower()}_lef",) for c in ("CX", "CZ", "Cm", "CY", "Cn", "Cl")},
    **{f"{c}_da20": (f"{c.lower()}_da_20",) for c in ("CY", "Cn", "Cl")},
    **{f"{c}_da20_lef": (f"{c.lower()}_da_20_lef",) for c in ("CY", "Cn", "Cl")},
    **{f"{c}_dr30": (f"{c.lower()}_dr_30",) for c in ("CY", "Cn", "Cl")},
    **{
        d: (f"{d[:2].lower()}_{d[2]}",)
        for d in ("CXq", "CZq", "Cmq", "CYp", "CYr", "Cnp", "Cnr", "Clp", "Clr")
    },
    **{
        f"d{d}_lef": (f"delta_{d[:2].lower()}_{d[2]}_lef",)
        for d in ("CXq", "CZq", "Cmq", "CYp", "CYr", "Cnp", "Cnr", "Clp", "Clr")
    },
    "dCm": ("delta_cm",),
    "dCn_beta": ("delta_cn_beta",),
    "dCl_beta": ("delta_cl_beta",),
    "eta_dh": ("eta_delta_h",),
    "dCm_ds": ("delta_cm_ds",),
    # NASA TN D-8176 speed-brake data, kept apart from TP-1538 (see _MSCSIM_TND8176_SUFFIX)
    **{
        f"{d}{_MSCSIM_TND8176_SUFFIX}": (f"delta_{d[1:3].lower()}_sb",)
        for d in ("dCX_sb", "dCZ_sb", "dCm_sb")
    },
}


def _parse_mscsim_element(
    element_text: str, where: str
) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
    """Return (breakpoints, values) of one MScSim table element's text."""
    rows = [line.split() for line in element_text.splitlines() if line.strip()]
    if not rows:
        raise SourceFormatError(f"{where}: empty table")
    numbers = [[_parse_float(t, f"{where} row {i + 1}") for t in row] for i, row in enumerate(rows)]
    if len(numbers) > 1 and len(numbers[0]) == len(numbers[1]) - 1:
        # 2-D: header row of column breakpoints, then "row-breakpoint value..." per row
        columns = np.array(numbers[0])
        body = numbers[1:]
        for i, row in enumerate(body):
            if len(row) != len(columns) + 1:
                raise SourceFormatError(
                    f"{where}: row {i + 2} has {len(row)} numbers, expected {len(columns) + 1}"
                )
        table = np.array(body)
        return (table[:, 0], columns), table[:, 1:]
    for i, row in enumerate(numbers):
        if len(row) != 2:
            raise SourceFormatError(
                f"{where}: row {i + 1} has {len(row)} numbers; a 1-D table needs 2"
            )
    table = np.array(numbers)
    return (table[:, 0],), table[:, 1]


def read_mscsim(path: Path) -> dict[str, SourceTable]:
    """Read the TP-1538 tables of the MScSim ``f16_fdm.xml`` (parsed with defusedxml).

    Each table is an element under ``<aerodynamics>``: a header row of beta (or dh) values,
    then one row per alpha starting with the alpha value; 1-D tables are ``alpha value`` rows.
    Tables at several dh (one element each, e.g. ``cx_dh_n25`` ... ``cx_dh_p25``) are stacked on
    a trailing dh axis.  The speed-brake elements come from NASA TN D-8176 (as the file says),
    not TP-1538, and are returned as ``dCX_sb_tnd8176``, ``dCZ_sb_tnd8176`` and
    ``dCm_sb_tnd8176`` on their own alpha breakpoints.  The TEF, gear and wave-drag elements are
    not TP-1538 Table III and are not read.

    Parameters
    ----------
    path : pathlib.Path
        The ``f16_fdm.xml`` file.

    Returns
    -------
    dict of str to SourceTable

    Raises
    ------
    SourceFormatError
        The file is missing or not well-formed XML, or a table element is missing, malformed
        or not on the report's breakpoints.
    """
    path = Path(path)
    if not path.is_file():
        raise SourceFormatError(f"{path}: missing MScSim file")
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as error:
        raise SourceFormatError(f"{path.name}: not well-formed XML ({error})") from None
    aerodynamics = root.find("aerodynamics")
    if aerodynamics is None:
        raise SourceFormatError(f"{path.name}: no <aerodynamics> element")
    tables: dict[str, SourceTable] = {}
    for name, tags in _MSCSIM_TAGS.items():
        parts = []
        for tag in tags:
            where = f"{path.name} <{tag}>"
            element = aerodynamics.find(tag)
            if element is None:
                raise SourceFormatError(f"{where}: element missing")
            if len(element):
                raise SourceFormatError(f"{where}: unexpected child elements")
            parts.append(_parse_mscsim_element("".join(element.itertext()), where))
        breakpoints, values = parts[0]
        for tag, (other_points, _) in zip(tags[1:], parts[1:], strict=True):
            same = len(other_points) == len(breakpoints) and all(
                np.array_equal(a, b) for a, b in zip(other_points, breakpoints, strict=True)
            )
            if not same:
                raise SourceFormatError(f"{path.name} <{tag}>: grid differs from <{tags[0]}>")
        base_name = name.removesuffix(_MSCSIM_TND8176_SUFFIX)
        spec_axes = tuple(axis for axis, _ in _SPECS[base_name])
        if len(tags) > 1:
            breakpoints = (*breakpoints, _SPECS[name][-1][1])
            values = np.stack([part[1] for part in parts], axis=-1)
        if len(breakpoints) != len(spec_axes):
            raise SourceFormatError(
                f"{path.name} <{tags[0]}>: {len(breakpoints)}-D table, {name} is {len(spec_axes)}-D"
            )
        locator = f"{path.name}: " + ", ".join(f"<{tag}>" for tag in tags)
        table = SourceTable(name, spec_axes, breakpoints, values, "mscsim", locator)
        if name == base_name:
            _check_against_spec(table, f"{path.name} <{tags[0]}>")
        tables[name] = table
    return tables


# --------------------------------------------------------------------------------------------
# Vote
# --------------------------------------------------------------------------------------------


def _priority(source: str) -> tuple[int, str]:
    rank = SOURCE_PRIORITY.index(source) if source in SOURCE_PRIORITY else len(SOURCE_PRIORITY)
    return rank, source


def vote(candidates: Mapping[str, SourceTable], tolerance: float = 5e-5) -> VotedTable:
    """Vote cell by cell between transcriptions of one table.

    A cell is accepted when all candidates agree within `tolerance`.  Otherwise the value is
    the one of the unique majority: more than half of the candidates that agree pairwise within
    `tolerance`; the cell is recorded as a :class:`Resolution`.  The voted value is taken from
    the first agreeing source in :data:`SOURCE_PRIORITY` (never averaged, so printed values
    survive exactly).

    Parameters
    ----------
    candidates : mapping of str to SourceTable
        Source name -> its table; all on the same name, axes and breakpoints.
    tolerance : float, default 5e-5
        Largest absolute difference counted as agreement (half a unit of the 4th decimal).

    Returns
    -------
    VotedTable

    Raises
    ------
    VoteError
        No candidates, mismatched grids, or a cell without a unique majority (always the
        case when two candidates disagree).
    """
    if not candidates:
        raise VoteError("vote: no candidate tables")
    if not (tolerance >= 0.0 and math.isfinite(tolerance)):
        raise VoteError(f"vote: tolerance must be finite and >= 0, got {tolerance}")
    sources = sorted(candidates, key=_priority)
    first = candidates[sources[0]]
    for source in sources[1:]:
        other = candidates[source]
        same = (
            other.name == first.name
            and other.axes == first.axes
            and len(other.breakpoints) == len(first.breakpoints)
            and all(
                np.array_equal(a, b)
                for a, b in zip(other.breakpoints, first.breakpoints, strict=True)
            )
        )
        if not same:
            raise VoteError(
                f"vote {first.name}: {source} table ({other.name}, axes {other.axes}) is not on "
                f"the grid of {sources[0]} ({first.name}, axes {first.axes})"
            )
    name, n_sources = first.name, len(sources)
    stacked = np.stack([candidates[s].values for s in sources])
    # agree[i, j, cell]: sources i and j within tolerance at the cell
    agree = np.abs(stacked[:, None] - stacked[None, :]) <= tolerance
    unanimous = agree.all(axis=(0, 1))
    values = stacked[0].copy()  # highest-priority source where unanimous
    resolutions: list[Resolution] = []
    outvoted: dict[str, int] = {}
    for cell in map(tuple, np.argwhere(~unanimous)):
        cell_agree = agree[(slice(None), slice(None), *cell)]
        majorities = set()
        for i in range(n_sources):
            members = np.flatnonzero(cell_agree[i])
            is_clique = cell_agree[np.ix_(members, members)].all()
            if is_clique and 2 * members.size > n_sources:
                majorities.add(tuple(members.tolist()))
        point = {
            axis: float(points[index])
            for axis, points, index in zip(first.axes, first.breakpoints, cell, strict=True)
        }
        cell_values = {s: float(stacked[(k, *cell)]) for k, s in enumerate(sources)}
        if len(majorities) != 1:
            reason = "no majority" if not majorities else "ambiguous majority"
            raise VoteError(
                f"vote {name}: {reason} at {point}: {cell_values} (tolerance {tolerance:g})"
            )
        members = majorities.pop()
        agreeing = tuple(sources[k] for k in members)
        dissenting = tuple(s for s in sources if s not in agreeing)
        chosen = cell_values[agreeing[0]]
        values[cell] = chosen
        for s in dissenting:
            outvoted[s] = outvoted.get(s, 0) + 1
        note = (
            f"{'='.join(agreeing)} agree on {chosen:.6g}; "
            + ", ".join(f"{s} {cell_values[s]:.6g}" for s in dissenting)
            + " outvoted"
        )
        resolutions.append(Resolution(point, cell_values, chosen, agreeing, note))

    notes: list[str] = []
    if n_sources == 1:
        notes.append(f"single source ({sources[0]}): taken as transcribed, not cross-checked")
    elif not resolutions:
        notes.append(f"{'/'.join(sources)} agree at every cell within {tolerance:g}")
    else:
        notes.append(
            f"{len(resolutions)} of {values.size} cells resolved by majority of "
            f"{'/'.join(sources)} (tolerance {tolerance:g}); outvoted: "
            + ", ".join(
                f"{s} {k}" for s, k in sorted(outvoted.items(), key=lambda x: _priority(x[0]))
            )
        )
    return VotedTable(
        name=name,
        axes=first.axes,
        breakpoints=first.breakpoints,
        values=values,
        sources={s: candidates[s].locator for s in sources},
        resolutions=tuple(resolutions),
        notes=tuple(notes),
    )


# Context that the vote itself cannot know, attached to the table notes.
_TABLE_CONTEXT: dict[str, str] = {
    "Cmq": "UMN damping outliers (alpha >= 25 deg, e.g. Cmq(70) = +6.82) outvoted by USU/mscsim",
    "Cnr": "UMN damping outliers (9 alpha points) outvoted by USU/mscsim",
    "Cnp": "UMN damping outliers (13 alpha points) outvoted by USU/mscsim",
    "Clp": "UMN damping outliers (alpha >= 30 deg, e.g. Clp(45) = +0.594) outvoted by USU/mscsim",
    "dCn_da": "USU only: no UMN or mscsim counterpart",
    "dCm_ds": "UMN has no deep-stall table: voted between USU and mscsim only",
    "dCm": ("UMN CM1020_ALPHA1_103.dat not mapped: " + UMN_UNMAPPED_FILES["CM1020_ALPHA1_103.dat"]),
}


def build_voted_tables(data_dir: Path, tolerance: float = 5e-5) -> dict[str, VotedTable]:
    """Read the three transcriptions under `data_dir` and vote every TP-1538 table.

    UMN lateral statics are debiased first (:func:`remove_umn_beta0_offsets`); the MScSim
    speed-brake tables (NASA TN D-8176, alpha -10..90) are excluded.  Tables present in one
    source are taken as is, with a note.

    Parameters
    ----------
    data_dir : pathlib.Path
        The ``data/tp1538`` folder holding ``umn_dat/``, ``usu_csv/`` and
        ``mscsim_xml/f16_fdm.xml``.
    tolerance : float, default 5e-5
        Agreement tolerance passed to :func:`vote`.

    Returns
    -------
    dict of str to VotedTable
        Keyed by canonical name, in :data:`TABLE_NAMES` order.
    """
    data_dir = Path(data_dir)
    umn_raw = read_umn(data_dir / "umn_dat")
    umn, offsets = remove_umn_beta0_offsets(umn_raw)
    usu = read_usu(data_dir / "usu_csv")
    mscsim = read_mscsim(data_dir / "mscsim_xml" / "f16_fdm.xml")
    by_source = {"umn": umn, "usu": usu, "mscsim": mscsim}

    voted: dict[str, VotedTable] = {}
    for name in TABLE_NAMES:
        candidates = {s: tables[name] for s, tables in by_source.items() if name in tables}
        if not candidates:
            raise VoteError(f"{name}: no transcription provides it")
        table = vote(candidates, tolerance)
        notes = list(table.notes)
        if name in offsets:
            offset = offsets[name]
            notes.append(
                f"UMN beta=0 offset removed before the vote (alpha-wise constant, "
                f"max |offset| {np.abs(offset).max():.4g}; USU/mscsim are 0 at beta=0)"
            )
        tnd_name = f"{name}{_MSCSIM_TND8176_SUFFIX}"
        if tnd_name in mscsim:
            tnd_alpha = mscsim[tnd_name].breakpoints[0]
            notes.append(
                f"mscsim {mscsim[tnd_name].locator} excluded from the vote: NASA TN D-8176 data "
                f"({tnd_alpha.size} alpha points, {tnd_alpha.min():g}..{tnd_alpha.max():g} deg), "
                "not TP-1538"
            )
        if name in _TABLE_CONTEXT:
            notes.append(_TABLE_CONTEXT[name])
        voted[name] = VotedTable(
            name=table.name,
            axes=table.axes,
            breakpoints=table.breakpoints,
            values=table.values,
            sources=table.sources,
            resolutions=table.resolutions,
            notes=tuple(notes),
        )
    return voted
