"""Wind-tunnel runs gridded onto breakpoints: a database of tables from a runs file.

A runs file (CSV) has one row per measured point: the test variables (alpha, beta, surface
deflections, rates) and the six coefficients in the tunnel's axes about the tunnel's moment
reference. A runs map (``docs/formats/runs_map.md``) says which column is what, and a
breakpoints file (``docs/formats/breakpoints.md``) gives the grid.

Each coefficient is first turned into the database's conventions:

1. axes: body (``CX CY CZ Cl Cm Cn``), stability (``CL CD CY`` and stability-axis moments) or
   wind axes (``CL CD CY`` and wind-axis moments) to body axes
   (:func:`highalpha.aero.axes.stability_to_body`, :func:`~highalpha.aero.axes.wind_to_body`),
   at each point's alpha and beta;
2. reference geometry: times ``S_t / S_d`` (and ``b_t / b_d`` for Cl and Cn, ``cbar_t /
   cbar_d`` for Cm) when the tunnel's reference area and lengths differ from the database's;
3. moment reference: ``M_d = M_t + (r_t - r_d) x F``
   (:func:`~highalpha.aero.axes.transfer_moments`).

Then each table is gridded. A *run* is a sweep of one variable (``sweep``, usually alpha) with
the others held; the held values must lie on the table's breakpoints (within ``tolerance``),
and the sweep is interpolated linearly onto the sweep breakpoints inside its measured range,
never beyond it. Repeated runs of one cell are averaged (the spread is recorded). ``where``
selects the runs of a table (``{beta: 0, dsb: 60}``) and ``minus`` makes it an increment over the
same cells of another selection (``{dsb: 0}``). A cell that no run reaches is a gap: the import
stops and names the gaps; nothing is filled in.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from highalpha.aero.axes import stability_to_body, transfer_moments, wind_to_body
from highalpha.database import Database
from highalpha.database.files import read_spec
from highalpha.jsonvalue import JsonValue
from highalpha.tables import Breakpoints, Table, TableError
from highalpha.units import DEG_PER_RAD

__all__ = [
    "BREAKPOINTS_FILE_FORMAT",
    "RUNS_MAP_FORMAT",
    "RunsError",
    "RunsImport",
    "import_runs",
    "load_breakpoints_file",
    "load_runs_map",
]

RUNS_MAP_FORMAT = "highalpha-runs-map/1"
BREAKPOINTS_FILE_FORMAT = "highalpha-breakpoints/1"
COEFFICIENTS = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")
_AXES_COLUMNS = {
    "body": ("CX", "CY", "CZ", "Cl", "Cm", "Cn"),
    "stability": ("CL", "CD", "CY", "Cl", "Cm", "Cn"),
    "wind": ("CL", "CD", "CY", "Cl", "Cm", "Cn"),
}
_ANGLE = {"deg": 1.0, "rad": DEG_PER_RAD}
_DEFAULT_TOLERANCE = 1e-6


class RunsError(ValueError):
    """A runs file, runs map or breakpoints file is malformed, or the runs leave gaps."""


def load_breakpoints_file(path: str | os.PathLike[str]) -> dict[str, Breakpoints]:
    """Breakpoint sets from a YAML (or JSON) file: ``sets: {name: {variable, unit, values}}``.

    A database's ``breakpoints.json`` is such a file too.
    """
    document = read_spec(path, BREAKPOINTS_FILE_FORMAT, ("sets",), RunsError)
    sets = document.get("sets")
    if not isinstance(sets, dict) or not sets:
        raise RunsError(f"{path}: 'sets' must map set names to breakpoints")
    out = {}
    for name, entry in sets.items():
        if not isinstance(entry, dict) or "values" not in entry:
            raise RunsError(f"{path}: breakpoint set {name!r} needs 'values'")
        try:
            out[str(name)] = Breakpoints(
                str(name), entry["values"], str(entry.get("unit", "")), entry.get("variable")
            )
        except TableError as error:
            raise RunsError(f"{path}: {error}") from None
    return out


@dataclass(frozen=True)
class TableSpec:
    """One table of the map: where its values come from and on which breakpoint sets."""

    name: str
    axes: tuple[str, ...]
    coefficient: str | None
    column: str | None
    where: dict[str, float] = field(default_factory=dict)
    minus: dict[str, float] = field(default_factory=dict)
    description: str = ""


@dataclass(frozen=True)
class RunsMap:
    """A parsed runs map (see ``docs/formats/runs_map.md``)."""

    name: str
    version: str
    description: str
    source: str
    run_column: str | None
    variables: dict[str, tuple[str, str]]
    coefficient_columns: dict[str, str]
    axes: str
    sweep: str
    tolerance: dict[str, float]
    tunnel_reference: dict[str, float]
    database_reference: dict[str, float]
    moment_offset_ft: tuple[float, float, float]
    tables: tuple[TableSpec, ...]


def _number_map(entry: JsonValue, where: str) -> dict[str, float]:
    if entry is None:
        return {}
    if not isinstance(entry, dict):
        raise RunsError(f"{where} must map names to numbers")
    try:
        return {str(k): float(v) for k, v in entry.items()}
    except (TypeError, ValueError):
        raise RunsError(f"{where} must map names to numbers") from None


def _offset(document: dict[str, JsonValue], reference: dict[str, float], where: str) -> tuple:
    """``r_tunnel - r_database`` in body axes (ft) from the map's moment_reference."""
    entry = document.get("moment_reference")
    if entry is None:
        return (0.0, 0.0, 0.0)
    unit = entry.get("unit", "cbar")
    try:
        tunnel = np.array(entry["tunnel"], dtype=float)
        database = np.array(entry["database"], dtype=float)
    except (KeyError, TypeError, ValueError):
        raise RunsError(f"{where}: moment_reference needs tunnel and database [x, y, z]") from None
    if tunnel.shape != (3,) or database.shape != (3,):
        raise RunsError(f"{where}: moment_reference points must be [x, y, z]")
    if unit == "cbar":
        # [x aft of the MAC leading edge, y right, z down] in chords; body x points forward
        difference = (tunnel - database) * reference["cbar"]
        return (float(-difference[0]), float(difference[1]), float(difference[2]))
    if unit == "ft":
        return tuple(float(v) for v in tunnel - database)
    raise RunsError(f"{where}: moment_reference unit must be 'cbar' or 'ft', got {unit!r}")


def load_runs_map(path: str | os.PathLike[str], sets: Mapping[str, Breakpoints]) -> RunsMap:
    """Read and check a runs map against the breakpoint sets."""
    where = str(path)
    document = read_spec(path, RUNS_MAP_FORMAT, ("name", "columns", "tables"), RunsError)
    columns = document["columns"]
    axes = str(document.get("axes", "body"))
    if axes not in _AXES_COLUMNS:
        raise RunsError(f"{where}: axes must be body, stability or wind, got {axes!r}")
    variables = {}
    for name, entry in (columns.get("variables") or {}).items():
        if isinstance(entry, str):
            entry = {"column": entry}
        unit = str(entry.get("unit", "deg"))
        variables[str(name)] = (str(entry["column"]), unit)
    coefficient_columns = {str(k): str(v) for k, v in (columns.get("coefficients") or {}).items()}
    reference = document.get("reference") or {}
    tunnel = _number_map(reference.get("tunnel"), f"{where}: reference.tunnel")
    database = _number_map(reference.get("database"), f"{where}: reference.database") or tunnel
    for label, entry in (("tunnel", tunnel), ("database", database)):
        missing = {"S", "b", "cbar"} - set(entry)
        if missing:
            raise RunsError(f"{where}: reference.{label} needs {sorted(missing)}")
    tables = []
    for name, entry in (document["tables"] or {}).items():
        if not isinstance(entry, dict) or "axes" not in entry:
            raise RunsError(f"{where}: table {name!r} needs 'axes' (breakpoint-set names)")
        unknown = [a for a in entry["axes"] if a not in sets]
        if unknown:
            raise RunsError(f"{where}: table {name!r}: unknown breakpoint set {unknown[0]!r}")
        coefficient, column = entry.get("coefficient"), entry.get("column")
        if (coefficient is None) == (column is None):
            raise RunsError(f"{where}: table {name!r} needs either 'coefficient' or 'column'")
        if coefficient is not None and coefficient not in COEFFICIENTS:
            raise RunsError(f"{where}: table {name!r}: coefficient must be one of {COEFFICIENTS}")
        tables.append(
            TableSpec(
                name=str(name),
                axes=tuple(entry["axes"]),
                coefficient=coefficient,
                column=column,
                where=_number_map(entry.get("where"), f"{where}: table {name}.where"),
                minus=_number_map(entry.get("minus"), f"{where}: table {name}.minus"),
                description=str(entry.get("description", "")),
            )
        )
    for spec in tables:
        for axis in spec.axes:
            if sets[axis].variable not in variables:
                raise RunsError(
                    f"{where}: table {spec.name!r} axis {axis!r} is variable "
                    f"{sets[axis].variable!r}, which columns.variables does not give"
                )
        for key in (*spec.where, *spec.minus):
            if key not in variables:
                raise RunsError(f"{where}: table {spec.name!r} selects on unknown {key!r}")
    needs = {"stability": ("alpha",), "wind": ("alpha", "beta"), "body": ()}[axes]
    absent = [v for v in needs if v not in variables]
    if absent and any(t.coefficient for t in tables):
        raise RunsError(
            f"{where}: {axes} axes need the variable {absent[0]!r} in columns.variables"
        )
    sweep = str(document.get("sweep", "alpha"))
    if sweep not in variables:
        raise RunsError(f"{where}: sweep variable {sweep!r} is not in columns.variables")
    return RunsMap(
        name=str(document["name"]),
        version=str(document.get("version", "1")),
        description=str(document.get("description", "")),
        source=str(document.get("source", "")),
        run_column=columns.get("run"),
        variables=variables,
        coefficient_columns=coefficient_columns,
        axes=axes,
        sweep=sweep,
        tolerance=_number_map(document.get("tolerance"), f"{where}: tolerance"),
        tunnel_reference=tunnel,
        database_reference=database,
        moment_offset_ft=_offset(document, database, where),
        tables=tuple(tables),
    )


@dataclass
class RunsImport:
    """What an import of runs made and found.

    Attributes
    ----------
    database
        The tables (no build-up).
    rows, dropped
        Rows read, and rows left out because a value was missing (row number -> column).
    runs
        Table -> runs used (run id -> held values and sweep range).
    off_grid
        Table -> runs whose held values are not on the breakpoints (not used).
    repeats
        Table -> (cells measured more than once, largest spread between repeats).
    """

    database: Database
    rows: int
    dropped: dict[int, str]
    runs: dict[str, dict[str, JsonValue]]
    off_grid: dict[str, list[str]]
    repeats: dict[str, tuple[int, float]]

    def summary(self) -> dict[str, JsonValue]:
        """Plain-JSON report."""
        return {
            "database": self.database.name,
            "tables": {n: list(t.shape) for n, t in self.database.tables.items()},
            "rows": self.rows,
            "dropped_rows": {str(k): v for k, v in self.dropped.items()},
            "runs": {n: len(r) for n, r in self.runs.items()},
            "off_grid_runs": self.off_grid,
            "repeats": {n: {"cells": c, "max_spread": s} for n, (c, s) in self.repeats.items()},
        }


def _body_coefficients(frame: pd.DataFrame, runs: RunsMap) -> dict[str, np.ndarray]:
    """The six body-axis coefficients about the database's reference, per row."""
    wanted = _AXES_COLUMNS[runs.axes]
    raw = {k: frame[runs.coefficient_columns[k]].to_numpy(float) for k in wanted}
    alpha = frame["__alpha"].to_numpy(float) if "__alpha" in frame else np.zeros(len(frame))
    beta = frame["__beta"].to_numpy(float) if "__beta" in frame else np.zeros(len(frame))
    tunnel = runs.tunnel_reference
    if runs.axes == "body":
        body = raw
    elif runs.axes == "stability":
        stability = {
            "CL": raw["CL"],
            "CD": raw["CD"],
            "CY": raw["CY"],
            "Cl_s": raw["Cl"],
            "Cm_s": raw["Cm"],
            "Cn_s": raw["Cn"],
        }
        body = stability_to_body(stability, alpha)
    else:
        wind = {
            "CL": raw["CL"],
            "CD": raw["CD"],
            "CY_wind": raw["CY"],
            "Cl_w": raw["Cl"],
            "Cm_w": raw["Cm"],
            "Cn_w": raw["Cn"],
        }
        body = wind_to_body(wind, alpha, beta, tunnel["cbar"] / tunnel["b"])
    database = runs.database_reference
    area = tunnel["S"] / database["S"]
    scale = {
        "CX": area,
        "CY": area,
        "CZ": area,
        "Cl": area * tunnel["b"] / database["b"],
        "Cm": area * tunnel["cbar"] / database["cbar"],
        "Cn": area * tunnel["b"] / database["b"],
    }
    body = {k: np.asarray(body[k]) * scale[k] for k in COEFFICIENTS}
    return transfer_moments(body, runs.moment_offset_ft, database["b"], database["cbar"])


def _on_grid(value: float, grid: np.ndarray, tolerance: float) -> int | None:
    k = int(np.argmin(np.abs(grid - value)))
    return k if abs(grid[k] - value) <= tolerance else None


def _grid(
    frame: pd.DataFrame,
    values: np.ndarray,
    spec: TableSpec,
    axes: Sequence[Breakpoints],
    runs: RunsMap,
    selection: Mapping[str, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, JsonValue], list[str]]:
    """Sum, count and spread of the gridded values of one selection of rows."""
    shape = tuple(len(a) for a in axes)
    total, count = np.zeros(shape), np.zeros(shape, int)
    low, high = np.full(shape, np.inf), np.full(shape, -np.inf)
    mask = np.ones(len(frame), bool)
    for name, wanted in selection.items():
        tolerance = runs.tolerance.get(name, _DEFAULT_TOLERANCE)
        mask &= np.abs(frame[f"__{name}"].to_numpy(float) - wanted) <= tolerance
    chosen = frame[mask]
    sweep_axis = next((k for k, a in enumerate(axes) if a.variable == runs.sweep), None)
    held = [k for k in range(len(axes)) if k != sweep_axis]
    if runs.run_column is not None:
        groups = chosen.groupby(runs.run_column, sort=True)
    else:
        keys = [f"__{axes[k].variable}" for k in held] or ["__row"]
        groups = chosen.groupby(keys, sort=True)
    used: dict[str, JsonValue] = {}
    off_grid: list[str] = []
    for key, rows in groups:
        label = str(key)
        index: list[int | None] = [None] * len(axes)
        held_values = {}
        for k in held:
            variable = axes[k].variable
            column = rows[f"__{variable}"].to_numpy(float)
            tolerance = runs.tolerance.get(variable, _DEFAULT_TOLERANCE)
            index[k] = _on_grid(float(np.mean(column)), axes[k].values, tolerance)
            spread = float(np.ptp(column))
            if index[k] is None or spread > 2 * tolerance:
                break
            held_values[variable] = float(axes[k].values[index[k]])
        else:
            cells = _sweep_cells(rows, values[rows.index.to_numpy()], axes, sweep_axis, runs)
            if not cells:
                off_grid.append(f"{label} (its sweep reaches no breakpoint)")
                continue
            for position, value in cells:
                if position is not None:
                    index[position[0]] = position[1]
                cell = tuple(index)  # type: ignore[arg-type]
                total[cell] += value
                count[cell] += 1
                low[cell] = min(low[cell], value)
                high[cell] = max(high[cell], value)
            used[label] = held_values | _sweep_range(rows, axes, sweep_axis)
            continue
        off_grid.append(f"{label} (held {_held_text(rows, axes, held)} not on the breakpoints)")
    return total, count, np.where(count > 1, high - low, 0.0), used, off_grid


def _held_text(rows: pd.DataFrame, axes: Sequence[Breakpoints], held: Sequence[int]) -> str:
    return ", ".join(f"{axes[k].variable}={rows[f'__{axes[k].variable}'].mean():g}" for k in held)


def _sweep_range(
    rows: pd.DataFrame, axes: Sequence[Breakpoints], sweep_axis: int | None
) -> dict[str, JsonValue]:
    if sweep_axis is None:
        return {}
    column = rows[f"__{axes[sweep_axis].variable}"]
    return {"sweep": [float(column.min()), float(column.max())]}


def _sweep_cells(
    rows: pd.DataFrame,
    values: np.ndarray,
    axes: Sequence[Breakpoints],
    sweep_axis: int | None,
    runs: RunsMap,
) -> list[tuple[tuple[int, int] | None, float]]:
    """((axis, breakpoint index), value) of one run, interpolated inside its measured range.

    A table without the sweep variable takes the run's (selected) rows as repeats of one cell.
    """
    if sweep_axis is None:
        return [(None, float(np.mean(values)))]
    variable = axes[sweep_axis].variable
    x = rows[f"__{variable}"].to_numpy(float)
    order = np.argsort(x, kind="stable")
    x, y = x[order], values[order]
    unique, inverse = np.unique(x, return_inverse=True)
    mean = np.bincount(inverse, weights=y) / np.bincount(inverse)
    tolerance = runs.tolerance.get(variable, _DEFAULT_TOLERANCE)
    grid = axes[sweep_axis].values
    cells = []
    for k, target in enumerate(grid):
        near = np.flatnonzero(np.abs(unique - target) <= tolerance)
        if near.size:
            cells.append(((sweep_axis, k), float(mean[near[0]])))
        elif unique.size >= 2 and unique[0] < target < unique[-1]:
            cells.append(((sweep_axis, k), float(np.interp(target, unique, mean))))
    return cells


def _gap_message(spec: TableSpec, axes: Sequence[Breakpoints], missing: np.ndarray) -> str:
    cells = np.argwhere(missing)
    first = ", ".join(f"{a.variable}={a.values[i]:g}" for a, i in zip(axes, cells[0], strict=True))
    return (
        f"table {spec.name!r}: {len(cells)} of {missing.size} cells have no run (first: "
        f"{first}); gaps are not filled: add runs or narrow the breakpoints"
    )


def import_runs(
    runs_file: str | os.PathLike[str],
    map_file: str | os.PathLike[str],
    breakpoints_file: str | os.PathLike[str],
) -> RunsImport:
    """Grid wind-tunnel runs onto breakpoints (module docstring); nothing is written."""
    sets = load_breakpoints_file(breakpoints_file)
    runs = load_runs_map(map_file, sets)
    try:
        frame = pd.read_csv(runs_file)
    except (OSError, pd.errors.ParserError, UnicodeDecodeError) as error:
        raise RunsError(f"{runs_file}: cannot read the runs file ({error})") from None
    wanted = [c for c, _ in runs.variables.values()]
    wanted += [t.column for t in runs.tables if t.column]
    if any(t.coefficient for t in runs.tables):
        wanted += [runs.coefficient_columns.get(k, k) for k in _AXES_COLUMNS[runs.axes]]
        missing_map = [k for k in _AXES_COLUMNS[runs.axes] if k not in runs.coefficient_columns]
        if missing_map:
            raise RunsError(
                f"{map_file}: columns.coefficients needs {list(_AXES_COLUMNS[runs.axes])} for "
                f"{runs.axes} axes; missing {missing_map}"
            )
    if runs.run_column:
        wanted.append(runs.run_column)
    absent = [c for c in dict.fromkeys(wanted) if c not in frame.columns]
    if absent:
        raise RunsError(f"{runs_file}: no column {absent[0]!r} (the runs map names it)")
    dropped = {}
    for row, values in frame[list(dict.fromkeys(wanted))].iterrows():
        bad = [c for c, v in values.items() if not (_finite(v) or c == runs.run_column)]
        if runs.run_column and pd.isna(values[runs.run_column]):
            bad.append(runs.run_column)
        if bad:
            dropped[int(row) + 2] = bad[0]  # file line: header is line 1
    frame = frame.drop(index=[k - 2 for k in dropped]).reset_index(drop=True)
    frame["__row"] = np.arange(len(frame))
    for variable, (column, unit) in runs.variables.items():
        target = next((s.unit for s in sets.values() if s.variable == variable), unit)
        frame[f"__{variable}"] = frame[column].astype(float) * _unit_factor(unit, target, column)
    body = _body_coefficients(frame, runs) if any(t.coefficient for t in runs.tables) else {}
    tables, used, off, repeats = {}, {}, {}, {}
    for spec in runs.tables:
        axes = [sets[a] for a in spec.axes]
        values = body[spec.coefficient] if spec.coefficient else frame[spec.column].to_numpy(float)
        total, count, spread, used[spec.name], off[spec.name] = _grid(
            frame, np.asarray(values, float), spec, axes, runs, spec.where
        )
        if np.any(count == 0):
            raise RunsError(f"{runs_file}: " + _gap_message(spec, axes, count == 0))
        gridded = total / count
        method = "gridded from wind-tunnel runs"
        if spec.minus:
            base_total, base_count, _, used[f"{spec.name} (minus)"], _ = _grid(
                frame, np.asarray(values, float), spec, axes, runs, spec.where | spec.minus
            )
            if np.any(base_count == 0):
                raise RunsError(
                    f"{runs_file}: " + _gap_message(spec, axes, base_count == 0) + " (minus)"
                )
            gridded = gridded - base_total / base_count
            method += f", increment over {spec.minus}"
        repeats[spec.name] = (int(np.count_nonzero(count > 1)), float(spread.max()))
        provenance = {
            "description": spec.description,
            "source": runs.source,
            "method": method,
            "runs_file": Path(runs_file).name,
            "runs_map": Path(map_file).name,
            "gridding": (
                f"each run sweeps {runs.sweep}; held variables on the breakpoints within "
                f"{dict(runs.tolerance) or _DEFAULT_TOLERANCE}; the sweep interpolated linearly "
                f"onto the breakpoints inside its measured range; repeats averaged"
            ),
            "conversion": _conversion_text(runs, spec),
            "selection": spec.where,
            "runs": used[spec.name],
            "repeats": {"cells": repeats[spec.name][0], "max_spread": repeats[spec.name][1]},
        }
        if off[spec.name]:
            provenance["runs_not_used"] = off[spec.name]
        tables[spec.name] = Table(spec.name, axes, gridded, unit="1", provenance=provenance)
    database = Database(
        name=runs.name,
        version=runs.version,
        description=runs.description or f"wind-tunnel runs {Path(runs_file).name}",
        tables=tables,
        history=[
            {
                "version": runs.version,
                "parent": None,
                "description": f"gridded from {Path(runs_file).name} with {Path(map_file).name}",
                "edits": [],
            }
        ],
    )
    return RunsImport(database, len(frame) + len(dropped), dropped, used, off, repeats)


def _finite(value: object) -> bool:
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


def _unit_factor(unit: str, target: str, column: str) -> float:
    if unit == target:
        return 1.0
    if unit in _ANGLE and target in _ANGLE:
        return _ANGLE[unit] / _ANGLE[target]
    raise RunsError(f"column {column!r}: unit {unit!r} cannot be converted to {target!r}")


def _conversion_text(runs: RunsMap, spec: TableSpec) -> str:
    if spec.column:
        return f"column {spec.column} as it is"
    parts = [f"{runs.axes} axes to body axes"]
    if runs.tunnel_reference != runs.database_reference:
        parts.append(f"reference {runs.tunnel_reference} to {runs.database_reference}")
    if any(runs.moment_offset_ft):
        offset = ", ".join(f"{v:.6g}" for v in runs.moment_offset_ft)
        parts.append(f"moments moved by r_tunnel - r_database = [{offset}] ft (body axes)")
    return "; ".join(parts)
