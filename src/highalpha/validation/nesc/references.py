"""Reading the NESC reference trajectories (``checkcases/Atmos_NN_*/Atmos_NN_sim_KK.csv``).

Quirks handled here:

- sim_05 records some cases every 0.01 s (times written in single precision, 0.0099999998):
  only rows within 1e-4 s of a multiple of 0.1 s are kept, indexed by their row number
  ``round(t / 0.1)``;
- some sim_05 files repeat a column (``feVelocity_ft_s_Z`` twice, equal): the first is kept;
- tools do not all record every column, nor for the same duration (sim_05 runs 13.1 for 60 s,
  sim_04 for 20 s): a reference is a mapping of column to values on its own rows.

Columns a tool did not record but which are exact functions of columns it did record are derived
for it (:func:`derive_columns`, listed in ``ReferenceRun.derived``), so that the preferred pair
sim_04/sim_05 can be used for them too: ``altitudeRateWrtMsl_ft_min = -60 feVelocity_ft_s_Z``,
``trueAirspeed_nmi_h = mach speedOfSound_ft_s`` (in knots), ``dynamicPressure_lbf_ft2 =
airDensity_slug_ft3 (mach speedOfSound_ft_s)^2 / 2``, and ``gePosition`` from ``eiPosition``
(or back) by the Earth's rotation angle since t = 0.

A reference is a :class:`~highalpha.timehistory.TimeHistory`: its channels are the NESC columns,
each with the unit its name states (``altitudeMsl_ft`` in ft, ``trueAirspeed_nmi_h`` in nmi/h:
the S-119 units string after the quantity's name, before an axis suffix).
"""

from __future__ import annotations

import csv
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from highalpha import units
from highalpha.timehistory import TIME, JsonValue, TimeHistory
from highalpha.validation.nesc.cases import CaseDefinition

__all__ = ["ReferenceRun", "column_unit", "derive_columns", "load_references"]

ROW_PERIOD_S = 0.1
# Axis suffixes of NESC column names (``feVelocity_ft_s_X``, ``eulerAngle_deg_Roll``).
_AXES = {"X", "Y", "Z", "Roll", "Pitch", "Yaw", "L", "M", "N"}


def column_unit(column: str) -> str:
    """The unit of a NESC column from its name (``"1"`` when the name states none, e.g. mach)."""
    if column == TIME:
        return "s"
    parts = column.split("_")
    if len(parts) > 1 and parts[-1] in _AXES:
        parts = parts[:-1]
    # The longest tail of the name that reads as S-119 units (the name itself does not).
    for start in range(1, len(parts)):
        try:
            return units.from_s119("_".join(parts[start:]))
        except units.UnitError:
            continue
    return "1"


def _units(columns: Iterable[str]) -> dict[str, str]:
    return {name: column_unit(name) for name in columns}


@dataclass(eq=False, kw_only=True, repr=False)
class ReferenceRun(TimeHistory):
    """One tool's trajectory on the 0.1 s rows.

    Attributes
    ----------
    channels
        Values by NESC column name (``time`` first), one per row.
    tool
        ``"01"`` ... ``"06"`` (the ``sim_KK`` of the file name).
    rows
        Row numbers (``time / 0.1``), int, one per sample.
    path
        The file read.
    derived
        Columns computed from others (:func:`derive_columns`).
    """

    tool: str
    rows: NDArray[np.int64]
    path: Path
    derived: tuple[str, ...] = ()

    @classmethod
    def of(
        cls,
        tool: str,
        rows: NDArray[np.int64],
        columns: dict[str, NDArray[np.float64]],
        path: Path,
        derived: tuple[str, ...] = (),
    ) -> ReferenceRun:
        """A run from its columns (NESC names), their units from the names."""
        return cls(
            channels=columns,
            units=_units(columns),
            tool=tool,
            rows=rows,
            path=path,
            derived=derived,
        )

    @property
    def columns(self) -> dict[str, NDArray[np.float64]]:
        """The channels by NESC column name (the same mapping as :attr:`channels`)."""
        return self.channels

    def _selected(self, rows: slice | NDArray[np.generic]) -> dict[str, object]:
        return {"rows": self.rows[rows]}

    @classmethod
    def _from_file(
        cls, channels: dict[str, NDArray[np.generic]], document: Mapping[str, JsonValue]
    ) -> ReferenceRun:
        raise cls.Error("NESC reference runs are read with load_references")

    def has(self, column: str) -> bool:
        """True if the tool recorded ``column`` with at least one finite value."""
        values = self.columns.get(column)
        return values is not None and bool(np.any(np.isfinite(values)))


def _read(path: Path) -> ReferenceRun:
    with path.open(newline="") as handle:
        reader = csv.reader(handle)
        header = [name.strip() for name in next(reader)]
        rows = [row for row in reader if row]
    table = np.array(
        [[float(cell) if cell.strip() else np.nan for cell in row] for row in rows], dtype=float
    )
    columns: dict[str, np.ndarray] = {}
    for index, name in enumerate(header):
        if name not in columns:
            columns[name] = table[:, index]
    times = columns["time"]
    row_numbers = np.rint(times / ROW_PERIOD_S)
    keep = np.abs(times - row_numbers * ROW_PERIOD_S) < 1e-4
    row_numbers = row_numbers[keep].astype(np.int64)
    kept = {name: values[keep] for name, values in columns.items()}
    return ReferenceRun.of(path.stem.rsplit("_", 1)[-1], row_numbers, kept, path)


def derive_columns(run: ReferenceRun, earth_rate_rad_s: float) -> ReferenceRun:
    """``run`` with the columns it lacks but can be computed exactly (see the module docstring)."""
    columns = dict(run.columns)
    derived = []

    def missing(name: str) -> bool:
        values = columns.get(name)
        return values is None or not np.any(np.isfinite(values))

    def present(*names: str) -> bool:
        return all(not missing(name) for name in names)

    if missing("altitudeRateWrtMsl_ft_min") and present("feVelocity_ft_s_Z"):
        columns["altitudeRateWrtMsl_ft_min"] = -60.0 * columns["feVelocity_ft_s_Z"]
        derived.append("altitudeRateWrtMsl_ft_min")
    if present("mach", "speedOfSound_ft_s"):
        airspeed = columns["mach"] * columns["speedOfSound_ft_s"]
        if missing("trueAirspeed_nmi_h"):
            columns["trueAirspeed_nmi_h"] = airspeed * units.KT_PER_FT_S
            derived.append("trueAirspeed_nmi_h")
        if missing("dynamicPressure_lbf_ft2") and present("airDensity_slug_ft3"):
            columns["dynamicPressure_lbf_ft2"] = 0.5 * columns["airDensity_slug_ft3"] * airspeed**2
            derived.append("dynamicPressure_lbf_ft2")
    angle = earth_rate_rad_s * run.rows * ROW_PERIOD_S
    cos_a, sin_a = np.cos(angle), np.sin(angle)
    for source, target, sign in (
        ("eiPosition", "gePosition", 1.0),
        ("gePosition", "eiPosition", -1.0),
    ):
        names = [f"{source}_ft_{axis}" for axis in "XYZ"]
        targets = [f"{target}_ft_{axis}" for axis in "XYZ"]
        if all(missing(t) for t in targets) and present(*names):
            x, y, z = (columns[n] for n in names)
            columns[targets[0]] = cos_a * x + sign * sin_a * y
            columns[targets[1]] = -sign * sin_a * x + cos_a * y
            columns[targets[2]] = z.copy()
            derived.extend(targets)
    return ReferenceRun.of(run.tool, run.rows, columns, run.path, tuple(derived))


def load_references(
    case: CaseDefinition, data_dir: Path, earth_rate_rad_s: float | None = None
) -> dict[str, ReferenceRun]:
    """Every tool's trajectory for ``case`` (by tool id), from ``data_dir/checkcases``.

    With ``earth_rate_rad_s`` (the case planet's rotation rate) the derivable columns are added
    (:func:`derive_columns`).
    """
    folder = Path(data_dir) / "checkcases" / case.folder
    runs = {}
    for path in sorted(folder.glob(f"Atmos_{case.name}_sim_*.csv")):
        run = _read(path)
        if earth_rate_rad_s is not None:
            run = derive_columns(run, earth_rate_rad_s)
        runs[run.tool] = run
    return runs
