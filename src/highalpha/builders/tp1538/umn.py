"""Reader of the University of Minnesota transcription of TP-1538 (``.dat`` files)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from highalpha.builders.tp1538.tables import (
    ALPHA1,
    ALPHA2,
    BETA1,
    DH1,
    DH2,
    SourceFormatError,
    SourceTable,
    VoteError,
    check_against_spec,
    frozen_array,
    parse_float,
)

__all__ = ["UMN_UNMAPPED_FILES", "read_umn", "remove_umn_beta0_offsets"]

UMN_UNMAPPED_FILES: dict[str, str] = {
    "CM1020_ALPHA1_103.dat": (
        "not loaded by the UMN loader hifi_F16_AeroData.c, no counterpart in the USU "
        "digitization or the MScSim file, values only 0/+-0.015 vs alpha: meaning unidentified, "
        "so it is not mapped to any TP-1538 quantity"
    ),
}
"""UMN files deliberately left out, with the reason."""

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
    return np.array([parse_float(t, f"{path.name} entry {i}") for i, t in enumerate(tokens)])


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
        check_against_spec(table, path.name)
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
        offsets[name] = frozen_array(offset)
        tables[name] = SourceTable(
            name,
            table.axes,
            table.breakpoints,
            table.values - np.expand_dims(offset, axis=1),
            table.source,
            f"{table.locator} (minus beta=0 value of {umn[base_name].locator})",
        )
    return tables, offsets
