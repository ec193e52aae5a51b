"""Several databases merged table by table over regions of alpha, beta (any table variable).

A merge spec (``docs/formats/merge_spec.md``) names a base database and source databases and
lists regions: ``{source, alpha: [low, high], beta: [...], priority, blend: {alpha: width}}``.
For every merged table, on the base table's breakpoints:

- each region's source table is interpolated at the base breakpoints (the same table name and
  variables; cells outside the source's own breakpoints are never taken from it);
- its weight is 1 inside the region and falls to 0 over the blend width outside it with the
  cosine ramp of :func:`highalpha.database.region_weights` (no blend: a hard edge);
- regions are laid over the base in increasing priority, ``v = v (1 - w) + w v_region``, so
  that the highest priority wins where its weight is 1 and every value is a convex mix. Two
  regions that reach a common cell need different priorities (an error otherwise). A region
  that constrains a variable a table does not have is not applied to that table.

Each merged table's provenance holds the sources (name, version, digest), the regions applied
and a per-cell source map: the weight of every source in every cell and the dominant source.

Continuity is checked at every seam, i.e. between neighbouring breakpoints where the weights
change. There the merged step is compared with the step the sources would give at fixed
weights, ``jump = |sum_s (w_s' - w_s) (v_s + v_s') / 2|``: the disagreement of the sources
times the weight change. The largest jump of each table is reported and, with ``max_jump`` in
the spec, a larger one is an error.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from highalpha.database.database import Database, load_database, next_version
from highalpha.database.edits import region_weights
from highalpha.database.files import DatabaseError, read_spec
from highalpha.jsonvalue import JsonValue
from highalpha.tables import Table

__all__ = [
    "MERGE_FORMAT",
    "MergeError",
    "MergeResult",
    "MergeSpec",
    "Region",
    "Seam",
    "load_merge_spec",
    "merge",
    "merge_databases",
]

MERGE_FORMAT = "highalpha-merge/1"
_REGION_KEYS = {"source", "priority", "blend", "label"}


class MergeError(ValueError):
    """A merge spec is malformed, regions overlap without priorities, or a seam jumps too far."""


@dataclass(frozen=True)
class Region:
    """Where one source is taken: bounds per variable, blend widths, priority."""

    source: str
    bounds: dict[str, tuple[float, float]]
    blend: dict[str, float]
    priority: float | None
    label: str


@dataclass(frozen=True)
class MergeSpec:
    """A parsed merge spec (``docs/formats/merge_spec.md``)."""

    name: str
    version: str | None
    description: str
    base: str
    sources: dict[str, str]
    tables: tuple[str, ...] | None
    regions: tuple[Region, ...]
    max_jump: float | None = None


@dataclass(frozen=True)
class Seam:
    """The largest jump of one table: its size, where, and which sources meet there."""

    table: str
    jump: float
    between: tuple[dict[str, float], dict[str, float]]
    sources: tuple[str, ...]

    def to_dict(self) -> dict[str, JsonValue]:
        """Plain-JSON form."""
        return {"jump": self.jump, "between": list(self.between), "sources": list(self.sources)}


@dataclass
class MergeResult:
    """The merged database and what the merge found per table."""

    database: Database
    seams: dict[str, Seam] = field(default_factory=dict)
    cells: dict[str, dict[str, int]] = field(default_factory=dict)

    def summary(self) -> dict[str, JsonValue]:
        """Plain-JSON report: per table, the largest seam jump and the dominant cells per source."""
        return {
            "database": self.database.name,
            "version": self.database.version,
            "tables": {
                name: {
                    "largest_jump": self.seams[name].to_dict(),
                    "dominant_cells": self.cells[name],
                }
                for name in self.seams
            },
        }


def _pair(value: JsonValue, where: str) -> tuple[float, float]:
    try:
        low, high = (float(v) for v in value)
    except (TypeError, ValueError):
        raise MergeError(f"{where} must be [low, high]") from None
    if not low <= high:
        raise MergeError(f"{where}: low {low:g} is above high {high:g}")
    return low, high


def load_merge_spec(path: str | os.PathLike[str]) -> MergeSpec:
    """Read a merge spec; database paths are taken relative to the spec's folder."""
    where = str(path)
    document = read_spec(path, MERGE_FORMAT, ("name", "base", "sources", "regions"), MergeError)
    folder = Path(path).parent
    sources = {}
    for name, entry in (document["sources"] or {}).items():
        location = entry.get("database") if isinstance(entry, dict) else entry
        if not location:
            raise MergeError(f"{where}: source {name!r} needs 'database'")
        candidate = folder / str(location)
        sources[str(name)] = str(candidate) if candidate.exists() else str(location)
    base = str(document["base"])
    if base not in sources:
        raise MergeError(f"{where}: base {base!r} is not one of the sources {sorted(sources)}")
    regions = []
    for index, entry in enumerate(document["regions"] or []):
        label = f"regions[{index}]"
        if not isinstance(entry, dict) or "source" not in entry:
            raise MergeError(f"{where}: {label} needs a 'source'")
        source = str(entry["source"])
        if source not in sources:
            raise MergeError(f"{where}: {label}: unknown source {source!r}")
        bounds = {
            str(k): _pair(v, f"{where}: {label}.{k}")
            for k, v in entry.items()
            if k not in _REGION_KEYS
        }
        blend = {}
        for variable, width in (entry.get("blend") or {}).items():
            if not (isinstance(width, int | float) and width >= 0):
                raise MergeError(f"{where}: {label}.blend.{variable} must be a width >= 0")
            blend[str(variable)] = float(width)
        priority = entry.get("priority")
        if priority is not None and not isinstance(priority, int | float):
            raise MergeError(f"{where}: {label}.priority must be a number")
        regions.append(
            Region(
                source,
                bounds,
                blend,
                None if priority is None else float(priority),
                f"{label} ({entry.get('label', source)})",
            )
        )
    tables = document.get("tables")
    max_jump = document.get("max_jump")
    return MergeSpec(
        name=str(document["name"]),
        version=None if document.get("version") is None else str(document["version"]),
        description=str(document.get("description", "")),
        base=base,
        sources=sources,
        tables=None if tables in (None, "all") else tuple(str(t) for t in tables),
        regions=tuple(regions),
        max_jump=None if max_jump is None else float(max_jump),
    )


def _on_grid(source: Table, target: Table, where: str) -> tuple[np.ndarray, np.ndarray]:
    """The source table at the target's breakpoints, and where the source has data."""
    if set(source.variables) != set(target.variables):
        raise MergeError(
            f"{where}: table {target.name!r} has variables {target.variables} in the base but "
            f"{source.variables} in the source"
        )
    by_variable = {a.variable: a for a in source.axes}
    for axis in target.axes:
        if by_variable[axis.variable].unit != axis.unit:
            raise MergeError(
                f"{where}: table {target.name!r} axis {axis.variable!r} is in "
                f"{by_variable[axis.variable].unit!r} in the source, {axis.unit!r} in the base"
            )
    if source.axes == target.axes:
        return np.array(source.values), np.ones(target.shape, bool)
    mesh = np.meshgrid(*[a.values for a in target.axes], indexing="ij")
    coordinates = {a.variable: m for a, m in zip(target.axes, mesh, strict=True)}
    inside = np.ones(target.shape, bool)
    for variable, values in coordinates.items():
        own = by_variable[variable].values
        inside &= (values >= own[0]) & (values <= own[-1])
    return np.asarray(source.evaluate(**coordinates)), inside


def _cell(table: Table, index: tuple[int, ...]) -> dict[str, float]:
    return {a.variable: float(a.values[i]) for a, i in zip(table.axes, index, strict=True)}


def _check_overlaps(table: Table, applied: list[tuple[Region, np.ndarray]]) -> None:
    for k, (first, w1) in enumerate(applied):
        for second, w2 in applied[k + 1 :]:
            both = (w1 > 0) & (w2 > 0)
            if not both.any():
                continue
            if (
                first.priority is None
                or second.priority is None
                or (first.priority == second.priority)
            ):
                where = _cell(table, tuple(int(i) for i in np.argwhere(both)[0]))
                raise MergeError(
                    f"{first.label} and {second.label} overlap on table {table.name!r} (at "
                    f"{where}) without distinct priorities"
                )


def _largest_seam(table: Table, values: dict[str, np.ndarray], weights: dict[str, np.ndarray]):
    best = Seam(table.name, 0.0, ({}, {}), ())
    for axis in range(table.ndim):
        lower = [slice(None)] * table.ndim
        upper = [slice(None)] * table.ndim
        lower[axis], upper[axis] = slice(None, -1), slice(1, None)
        jump = np.zeros(tuple(n - (1 if k == axis else 0) for k, n in enumerate(table.shape)))
        for source in weights:
            change = weights[source][tuple(upper)] - weights[source][tuple(lower)]
            mean = 0.5 * (values[source][tuple(upper)] + values[source][tuple(lower)])
            jump = jump + change * mean
        jump = np.abs(jump)
        if jump.size and jump.max() > best.jump:
            index = tuple(int(i) for i in np.unravel_index(int(np.argmax(jump)), jump.shape))
            after = tuple(i + (1 if k == axis else 0) for k, i in enumerate(index))
            meeting = tuple(s for s in weights if weights[s][index] > 0 or weights[s][after] > 0)
            best = Seam(
                table.name, float(jump.max()), (_cell(table, index), _cell(table, after)), meeting
            )
    return best


def _merge_table(
    table: Table, spec: MergeSpec, databases: Mapping[str, Database]
) -> tuple[Table | None, Seam | None, dict[str, int]]:
    applied: list[tuple[Region, np.ndarray, np.ndarray]] = []
    for region in spec.regions:
        source = databases[region.source]
        if table.name not in source.tables or not set(region.bounds) <= set(table.variables):
            continue
        if not set(region.blend) <= set(table.variables):
            continue
        values, inside = _on_grid(source.tables[table.name], table, region.label)
        weight = region_weights(table, region.bounds, region.blend) * inside
        if weight.any():
            applied.append((region, weight, values))
    if not applied:
        return None, None, {}
    _check_overlaps(table, [(r, w) for r, w, _ in applied])
    applied.sort(key=lambda item: item[0].priority or 0.0)
    merged = np.array(table.values)
    weights = {spec.base: np.ones(table.shape)}
    values = {spec.base: np.array(table.values)}
    for region, weight, source_values in applied:
        merged = merged * (1.0 - weight) + weight * source_values
        for name in weights:
            weights[name] = weights[name] * (1.0 - weight)
        weights[region.source] = weights.get(region.source, np.zeros(table.shape)) + weight
        values[region.source] = source_values  # one region per source and table
    seam = _largest_seam(table, values, weights)
    names = [n for n in weights if weights[n].any()]
    dominant = np.argmax(np.stack([weights[n] for n in names]), axis=0)
    cells = {n: int(np.count_nonzero(dominant == k)) for k, n in enumerate(names)}
    provenance = dict(table.provenance)
    provenance["merge"] = {
        "spec": spec.name,
        "base": spec.base,
        "sources": {
            n: {
                "database": databases[n].name,
                "version": databases[n].version,
                "digest": databases[n].digest,
            }
            for n in names
        },
        "regions": [
            {
                "label": r.label,
                "bounds": {k: list(v) for k, v in r.bounds.items()},
                "blend": r.blend,
                "priority": r.priority,
            }
            for r, _, _ in applied
        ],
        "source_map": {
            "sources": names,
            "dominant": dominant.tolist(),
            "weights": {n: weights[n].tolist() for n in names},
        },
        "largest_jump": seam.to_dict(),
    }
    return table.replace(values=merged, provenance=provenance), seam, cells


def merge_databases(spec: MergeSpec, databases: Mapping[str, Database]) -> MergeResult:
    """Merge loaded databases (``databases`` by source name) as ``spec`` says."""
    base = databases[spec.base]
    names = spec.tables if spec.tables is not None else tuple(base.tables)
    unknown = [n for n in names if n not in base.tables]
    if unknown:
        raise MergeError(f"merge {spec.name}: the base has no table {unknown[0]!r}")
    merged: dict[str, Table] = {}
    result = MergeResult(base)
    for name in names:
        table, seam, cells = _merge_table(base.tables[name], spec, databases)
        if table is None or seam is None:
            continue
        if spec.max_jump is not None and seam.jump > spec.max_jump:
            raise MergeError(
                f"merge {spec.name}: table {name!r} jumps by {seam.jump:.4g} between "
                f"{seam.between[0]} and {seam.between[1]} (sources {', '.join(seam.sources)}), "
                f"more than max_jump {spec.max_jump:g}"
            )
        merged[name] = table
        result.seams[name] = seam
        result.cells[name] = cells
    if not merged:
        raise MergeError(f"merge {spec.name}: no region reaches any table")
    edit = {
        "kind": "merge",
        "spec": spec.name,
        "sources": {n: f"{d.name} v{d.version}" for n, d in databases.items()},
        "tables": sorted(merged),
        "largest_jump": max(s.jump for s in result.seams.values()),
    }
    try:
        result.database = base.derive(
            spec.description or f"merge {spec.name} of {', '.join(spec.sources)}",
            version=spec.version or next_version(base.version),
            tables=merged,
            edits=[edit],
            name=spec.name,
        )
    except DatabaseError as error:
        raise MergeError(str(error)) from None
    return result


def merge(spec_path: str | os.PathLike[str]) -> MergeResult:
    """Load a merge spec and its databases and merge them (nothing is written)."""
    spec = load_merge_spec(spec_path)
    databases = {name: load_database(location) for name, location in spec.sources.items()}
    return merge_databases(spec, databases)
