"""Reader of the Utah State University AeroLab digitization of TP-1538 (CSV per sheet table)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from highalpha.builders.tp1538.tables import (
    DH1,
    DH2,
    SPECS,
    SourceFormatError,
    SourceTable,
    check_against_spec,
    parse_float,
)

__all__ = ["read_usu"]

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
            [parse_float(cell, f"{path.name} line {number}") for cell in row]
            for number, row in enumerate(body, start=2)
        ]
    )
    row_points = numbers[:, 0]
    if len(axes) == 1:  # "alpha_deg,<quantity>": one value column
        if len(header) != 2:
            raise SourceFormatError(f"{path.name}: 1-D table with {len(header) - 1} columns")
        return axes, (row_points,), numbers[:, 1]
    column_points = np.array([parse_float(cell, f"{path.name} header") for cell in header[1:]])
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
            breakpoints = (*breakpoints, SPECS[name][-1][1])
            values = np.stack([part[2] for part in parts], axis=-1)
        locator = "; ".join(
            f"{file} [sheet {sheets[file]!r}]" if file in sheets else file for file in files
        )
        table = SourceTable(name, axes, breakpoints, values, "usu", locator)
        check_against_spec(table, files[0])
        tables[name] = table
    return tables
