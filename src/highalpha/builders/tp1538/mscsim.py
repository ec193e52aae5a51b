"""Reader of the MScSim transcription of TP-1538 (``f16_fdm.xml``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from defusedxml import ElementTree

from highalpha.builders.tp1538.tables import (
    SPECS,
    TND8176_SUFFIX,
    SourceFormatError,
    SourceTable,
    check_against_spec,
    parse_float,
)

__all__ = ["read_mscsim"]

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
    # NASA TN D-8176 speed-brake data, kept apart from TP-1538 (see TND8176_SUFFIX)
    **{
        f"{d}{TND8176_SUFFIX}": (f"delta_{d[1:3].lower()}_sb",)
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
    numbers = [[parse_float(t, f"{where} row {i + 1}") for t in row] for i, row in enumerate(rows)]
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
        base_name = name.removesuffix(TND8176_SUFFIX)
        spec_axes = tuple(axis for axis, _ in SPECS[base_name])
        if len(tags) > 1:
            breakpoints = (*breakpoints, SPECS[name][-1][1])
            values = np.stack([part[1] for part in parts], axis=-1)
        if len(breakpoints) != len(spec_axes):
            raise SourceFormatError(
                f"{path.name} <{tags[0]}>: {len(breakpoints)}-D table, {name} is {len(spec_axes)}-D"
            )
        locator = f"{path.name}: " + ", ".join(f"<{tag}>" for tag in tags)
        table = SourceTable(name, spec_axes, breakpoints, values, "mscsim", locator)
        if name == base_name:
            check_against_spec(table, f"{path.name} <{tags[0]}>")
        tables[name] = table
    return tables


# --------------------------------------------------------------------------------------------
