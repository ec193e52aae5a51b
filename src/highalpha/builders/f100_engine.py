"""Build the ``f100_engine`` thrust database from the public source files in ``shared/data``.

Inputs (read-only, never copied into the package):

- ``tp1538/table_vi_thrust/table_vi_raw_source.csv``: NASA TP-1538 Table VI (idle, military and
  maximum thrust vs Mach 0.2..1.0 and altitude 0..50,000 ft) in US customary and SI rows. The
  US rows become the tables; every cell is checked against its SI twin (lbf x 4.448 must round
  to the printed newtons) so a slip in either transcription stops the build.
- ``nesc/models/F16_package/F16_S119_source/F16_prop.dml``: the Stevens & Lewis thrust tables in
  DAVE-ML (NASA, B. Jackson 2012). Source of the Mach 0 row (flagged estimated) and of the
  ``stevens_lewis`` variant.

The output is deterministic (no dates, no absolute paths), so rebuilding gives the committed
folder byte for byte; ``tests/test_aircraft_builders.py`` checks that.

Run ``python -m highalpha.builders.f100_engine [--shared PATH] [--output PATH] [--replace]`` to
rebuild ``src/highalpha/data/databases/f100_engine``.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from defusedxml import ElementTree

from highalpha.aircraft.engine import DATABASE_NAME, THRUST_LEVELS
from highalpha.database import Database
from highalpha.jsonvalue import JsonValue
from highalpha.tables import Breakpoints, Table
from highalpha.units import M_PER_FT

__all__ = [
    "ENGINE_DATABASE_VERSION",
    "PROP_DML",
    "TABLE_VI_CSV",
    "BuildError",
    "build_f100_engine_database",
    "default_shared_root",
    "main",
    "read_stevens_lewis_thrust",
    "read_table_vi",
    "write_f100_engine_database",
]

ENGINE_DATABASE_VERSION = "1"
TABLE_VI_CSV = "data/tp1538/table_vi_thrust/table_vi_raw_source.csv"
TABLE_VI_SHA256 = "9e0d9906daec75797560e37c6ae490ec10630495658ad9a93216ddacdc940972"
PROP_DML = "data/nesc/models/F16_package/F16_S119_source/F16_prop.dml"
PROP_DML_SHA256 = "e5fd7772e5c05cdac666c94febbe4cb50139418b26045affd92dbd198f2215c6"
#: Newtons per pound-force as TP-1538 converted its SI column (the report uses 4.448).
REPORT_N_PER_LBF = 4.448

_LEVEL_COLUMNS = {
    "thrust_idle": "idleThrustSource",
    "thrust_military": "militaryThrustSource",
    "thrust_maximum": "maximumThrustSource",
}
_DML_TABLES = {
    "thrust_idle": "T_IDLE_table",
    "thrust_military": "T_MIL_table",
    "thrust_maximum": "T_MAX_table",
}
_LEVEL_WORDS = {
    "thrust_idle": "Idle",
    "thrust_military": "Military (maximum dry)",
    "thrust_maximum": "Maximum (full afterburner)",
}
_DAVEML_NS = {"d": "http://daveml.org/2010/DAVEML"}


class BuildError(ValueError):
    """A source file is missing, changed or inconsistent; the message names the file and cell."""


def default_shared_root() -> Path:
    """``$HIGHALPHA_SHARED`` if set, else the ``shared`` folder beside the repository."""
    if os.environ.get("HIGHALPHA_SHARED"):
        return Path(os.environ["HIGHALPHA_SHARED"])
    return Path(__file__).resolve().parents[3].parent / "shared"


def _read_checked(path: Path, expected_sha256: str | None) -> bytes:
    if not path.is_file():
        raise BuildError(f"{path}: source file not found")
    data = path.read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    if expected_sha256 is not None and digest != expected_sha256:
        raise BuildError(
            f"{path}: SHA-256 {digest} differs from the recorded {expected_sha256} (file changed)"
        )
    return data


def read_table_vi(
    path: Path, expected_sha256: str | None = TABLE_VI_SHA256
) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """TP-1538 Table VI from the raw transcription: (Mach, altitude ft, {level: lbf (mach, alt)}).

    The file must have the recorded SHA-256 (``None`` skips that check), and every US-customary
    cell is checked against the SI row of the same Mach and altitude.
    """
    text = _read_checked(path, expected_sha256).decode("utf-8")
    rows = list(csv.DictReader(text.splitlines()))
    us = [r for r in rows if r["sourceSection"] == "US_CUSTOMARY"]
    si = {(r["mach"], r["sourceAltitude"]): r for r in rows if r["sourceSection"] == "SI"}
    if not us:
        raise BuildError(f"{path}: no US_CUSTOMARY rows")
    mach = np.array(sorted({float(r["mach"]) for r in us}))
    altitude = np.array(sorted({float(r["sourceAltitude"]) for r in us}))
    values = {level: np.full((mach.size, altitude.size), np.nan) for level in THRUST_LEVELS}
    for row in us:
        if row["sourceAltitudeUnit"] != "ft" or row["sourceForceUnit"] != "lb":
            raise BuildError(f"{path}: US row at Mach {row['mach']} is not in ft and lb")
        i = int(np.searchsorted(mach, float(row["mach"])))
        j = int(np.searchsorted(altitude, float(row["sourceAltitude"])))
        metres = f"{round(float(row['sourceAltitude']) * M_PER_FT)}"
        twin = si.get((row["mach"], metres))
        if twin is None:
            raise BuildError(
                f"{path}: no SI row for Mach {row['mach']}, {row['sourceAltitude']} ft ({metres} m)"
            )
        for level, column in _LEVEL_COLUMNS.items():
            pounds = float(row[column])
            newtons = float(twin[column])
            if round(pounds * REPORT_N_PER_LBF) != newtons:
                raise BuildError(
                    f"{path}: {column} at Mach {row['mach']}, {row['sourceAltitude']} ft: "
                    f"{pounds:g} lbf x {REPORT_N_PER_LBF} does not give the printed {newtons:g} N"
                )
            values[level][i, j] = pounds
    for level, array in values.items():
        if np.isnan(array).any():
            i, j = np.argwhere(np.isnan(array))[0]
            raise BuildError(f"{path}: {level} missing at Mach {mach[i]:g}, {altitude[j]:g} ft")
    return mach, altitude, values


def _numbers(text: str | None, where: str) -> np.ndarray:
    try:
        return np.array([float(v) for v in (text or "").replace(",", " ").split()])
    except ValueError as error:
        raise BuildError(f"{where}: not a list of numbers ({error})") from None


def read_stevens_lewis_thrust(
    path: Path, expected_sha256: str | None = PROP_DML_SHA256
) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Stevens & Lewis thrust tables from NASA's F16_prop.dml: (Mach, altitude ft, {level: lbf})."""
    root = ElementTree.fromstring(_read_checked(path, expected_sha256))
    breakpoints = {}
    for definition in root.findall("d:breakpointDef", _DAVEML_NS):
        values = definition.find("d:bpVals", _DAVEML_NS)
        text = values.text if values is not None else ""
        breakpoints[definition.get("bpID")] = _numbers(text, f"{path} {definition.get('bpID')}")
    try:
        mach, altitude = breakpoints["MACH_PTS"], breakpoints["ALT_PTS"]
    except KeyError as error:
        raise BuildError(f"{path}: breakpoint set {error} not found") from None
    tables: dict[str, np.ndarray] = {}
    for level, table_id in _DML_TABLES.items():
        definition = root.find(f"d:griddedTableDef[@gtID='{table_id}']", _DAVEML_NS)
        if definition is None:
            raise BuildError(f"{path}: table {table_id} not found")
        order = [ref.get("bpID") for ref in definition.find("d:breakpointRefs", _DAVEML_NS)]
        if order != ["MACH_PTS", "ALT_PTS"]:
            raise BuildError(f"{path}: {table_id} has breakpoints {order}, expected Mach, altitude")
        data = definition.find("d:dataTable", _DAVEML_NS)
        values = _numbers(data.text if data is not None else "", f"{path} {table_id}")
        if values.size != mach.size * altitude.size:
            raise BuildError(
                f"{path}: {table_id} has {values.size} values, expected {mach.size * altitude.size}"
            )
        tables[level] = values.reshape(mach.size, altitude.size)  # last breakpoint fastest
    return mach, altitude, tables


def _table_vi_provenance(level: str) -> dict[str, JsonValue]:
    return {
        "description": (
            f"{_LEVEL_WORDS[level]} net thrust of the F100 engine (lbf) vs Mach and altitude, "
            "as used in the TP-1538 simulation."
            + (
                " Negative in 12 cells as printed: only a net thrust (gross minus ram drag) can "
                "be, although the report calls it just 'total instantaneous engine thrust'."
                if level == "thrust_idle"
                else ""
            )
        ),
        "source": (
            "Nguyen et al., NASA TP-1538 (December 1979), Table VI 'Engine thrust' "
            "(idle, military and maximum thrust)"
        ),
        "page": "report p. 93 (PDF page 99 of 233), NTRS 19800005879",
        "transcription": (
            "manual transcription github:stickleetoto/Maverick "
            "Docs/Reference/Data/F16/TP1538/table_vi_raw_source.csv at commit "
            "7f6d58e0b231b963bca53fc6e9952c96bd651592 (two visual passes of the page, 400 dpi "
            f"PDFium and 500 dpi Poppler); file SHA-256 {TABLE_VI_SHA256}; read from "
            f"shared/{TABLE_VI_CSV}"
        ),
        "method": (
            "US customary rows (lbf vs Mach and ft) copied unchanged; every cell checked against "
            f"the printed SI row (lbf x {REPORT_N_PER_LBF} rounds to the printed N)"
        ),
        "status": "source",
        "out_of_range": (
            "clamp: below Mach 0.2 the Mach 0.2 row is used (Table VI has no lower Mach); above "
            "Mach 1.0 and outside 0..50,000 ft the edge values are held"
        ),
    }


def _mach0_provenance(level: str, row: np.ndarray) -> dict[str, JsonValue]:
    provenance = _table_vi_provenance(level)
    provenance["description"] = (
        provenance["description"] + " Mach 0 row added from Stevens & Lewis (estimated)."
    )
    provenance["method"] += (
        "; a Mach 0 row appended from Stevens & Lewis (F16_prop.dml), all other cells Table VI"
    )
    provenance["status"] = "source except the Mach 0 row (estimated)"
    provenance["out_of_range"] = (
        "clamp: above Mach 1.0 and outside 0..50,000 ft the edge values are held"
    )
    provenance["estimated"] = {
        "points": "mach = 0 (every altitude)",
        "values_lbf": [float(v) for v in row],
        "source": (
            "Stevens, Lewis & Johnson, 'Aircraft Control and Simulation' (F-16 engine model), "
            "as transcribed in NASA F16_prop.dml (B. Jackson, NASA Langley, 2012; "
            f"shared/{PROP_DML}, SHA-256 {PROP_DML_SHA256})"
        ),
        "note": (
            "TP-1538 Table VI starts at Mach 0.2; Stevens & Lewis do not say where their Mach 0 "
            "row comes from, so it is an estimate of static thrust. It is linearly blended into "
            "Table VI between Mach 0 and 0.2."
        ),
    }
    return provenance


def _stevens_lewis_provenance(level: str) -> dict[str, JsonValue]:
    return {
        "description": (
            f"{_LEVEL_WORDS[level]} net thrust (lbf) vs Mach and altitude, Stevens & Lewis "
            "F-16 engine model, as used by the NASA NESC 6-DOF check cases."
        ),
        "source": (
            "Stevens, Lewis & Johnson, 'Aircraft Control and Simulation', F-16 engine model "
            "(subprogram THRUST), as transcribed in NASA F16_prop.dml"
        ),
        "page": "F16_prop.dml griddedTableDef " + _DML_TABLES[level],
        "transcription": (
            "DAVE-ML by B. Jackson (NASA Langley, 2012), NESC check-case data "
            "(NASA/TM-2015-218675) "
            "as kept in github:nasa/simupy-flight at 70754e6916afc206e8c0abb386d1a9c98bf8f561; "
            f"file SHA-256 {PROP_DML_SHA256}; read from shared/{PROP_DML}"
        ),
        "method": "values copied unchanged (Mach rows, altitude columns)",
        "status": "source (a second transcription of TP-1538 Table VI plus a Mach 0 row)",
        "differences_from_table_vi": (
            "thrust_maximum at Mach 0.8, 0 ft: 28070 (Table VI 26070, confirmed by its SI value "
            "115959 N); at Mach 1.0, 0 ft: 28885 (Table VI 28886); at Mach 0.6, 50000 ft: "
            "3215.3 (Table VI 3215); the Mach 0 row is not in Table VI"
        ),
        "out_of_range": "clamp, as the DAVE-ML functions (extrapolate='neither')",
    }


def build_f100_engine_database(shared_root: Path | None = None) -> Database:
    """The ``f100_engine`` database built from the shared source files."""
    root = Path(shared_root) if shared_root is not None else default_shared_root()
    mach, altitude, table_vi = read_table_vi(root / TABLE_VI_CSV)
    sl_mach, sl_altitude, stevens_lewis = read_stevens_lewis_thrust(root / PROP_DML)
    if not np.array_equal(sl_altitude, altitude):
        raise BuildError(f"{root / PROP_DML}: altitude breakpoints differ from Table VI")
    if sl_mach[0] != 0.0 or not np.array_equal(sl_mach[1:], mach):
        raise BuildError(f"{root / PROP_DML}: Mach breakpoints are not 0 followed by Table VI's")

    altitude_bp = Breakpoints("altitude_table_vi", altitude, "ft", variable="altitude")
    mach_bp = Breakpoints("mach_table_vi", mach, "1", variable="mach")
    mach0_bp = Breakpoints("mach_with_static", sl_mach, "1", variable="mach")
    tables: dict[str, Table] = {}
    for level in THRUST_LEVELS:
        name = f"tp1538.{level}"
        tables[name] = Table(
            name,
            [mach_bp, altitude_bp],
            table_vi[level],
            "lbf",
            "clamp",
            _table_vi_provenance(level),
        )
        static_row = stevens_lewis[level][0]
        name = f"tp1538_mach0.{level}"
        tables[name] = Table(
            name,
            [mach0_bp, altitude_bp],
            np.vstack([static_row, table_vi[level]]),
            "lbf",
            "clamp",
            _mach0_provenance(level, static_row),
        )
        name = f"stevens_lewis.{level}"
        tables[name] = Table(
            name,
            [mach0_bp, altitude_bp],
            stevens_lewis[level],
            "lbf",
            "clamp",
            _stevens_lewis_provenance(level),
        )
    description = (
        "F-16 F100 engine net thrust (idle, military, maximum) vs Mach and altitude: NASA TP-1538 "
        "Table VI ('tp1538', Mach below 0.2 clamped), Table VI with the Stevens & Lewis Mach 0 "
        "row flagged estimated ('tp1538_mach0'), and the Stevens & Lewis tables of the NESC "
        "check cases ('stevens_lewis'). Built by highalpha.builders.f100_engine."
    )
    history = [
        {
            "version": ENGINE_DATABASE_VERSION,
            "parent": None,
            "description": "first build from TP-1538 Table VI and NASA F16_prop.dml",
            "edits": [],
        }
    ]
    return Database(DATABASE_NAME, ENGINE_DATABASE_VERSION, description, tables, history=history)


def committed_database_path() -> Path:
    """Where the package keeps the built database."""
    return Path(__file__).resolve().parents[1] / "data" / "databases" / DATABASE_NAME


def write_f100_engine_database(
    target: Path | None = None, shared_root: Path | None = None, replace: bool = False
) -> Path:
    """Build and save the database to ``target`` (the package folder by default).

    An existing folder is only replaced with ``replace=True``: the new one is written beside it
    first, so a failed build leaves the old one in place.
    """
    target = Path(target) if target is not None else committed_database_path()
    database = build_f100_engine_database(shared_root)
    if not target.exists():
        return database.save(target)
    if not replace:
        raise BuildError(f"{target}: already exists (pass replace=True / --replace to rebuild)")
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.new-", dir=target.parent))
    staging.rmdir()
    database.save(staging)
    old = target.with_name(f".{target.name}.old")
    shutil.rmtree(old, ignore_errors=True)
    os.rename(target, old)
    os.rename(staging, target)
    shutil.rmtree(old, ignore_errors=True)
    return target


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: rebuild the committed ``f100_engine`` database."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", type=Path, default=None, help="shared folder (data/ inside)")
    parser.add_argument("--output", type=Path, default=None, help="database folder to write")
    parser.add_argument("--replace", action="store_true", help="replace an existing folder")
    args = parser.parse_args(argv)
    path = write_f100_engine_database(args.output, args.shared, replace=args.replace)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
