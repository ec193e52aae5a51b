"""A configuration: increments to components applied as replacement tables, a new version.

The F-16/VISTA model was the F-16 database plus configuration increments (the VISTA's changed
components), each on the same breakpoints as the table it changes. A configuration spec
(``docs/formats/configuration.md``) names the base database and, per component
(``Cm.basic``, the build-up's coefficient and component name) or per table (``Cm_basic``), one
increment:

- ``values``: the increment at every cell (nested lists of the table's shape);
- ``constant`` with an optional ``region`` and ``blend``: a uniform increment inside the region,
  ramped to zero over the blend widths (:func:`highalpha.database.region_weights`);
- ``from: {database: DIR, table: NAME}``: a table of another database on the same breakpoints.

Each changed table becomes ``base + increment`` on the base's breakpoints, with the increment
recorded in its provenance, in a new version of the base database whose parent is the base.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from highalpha.database.database import Database, load_database
from highalpha.database.edits import EditError, region_weights
from highalpha.database.files import DatabaseError, read_spec
from highalpha.jsonvalue import JsonValue

__all__ = [
    "CONFIGURATION_FORMAT",
    "ConfigurationError",
    "ConfigurationSpec",
    "Increment",
    "apply_configuration",
    "configure",
    "load_configuration",
]

CONFIGURATION_FORMAT = "highalpha-configuration/1"


class ConfigurationError(ValueError):
    """A configuration spec is malformed or does not fit its base database."""


@dataclass(frozen=True)
class Increment:
    """One increment: to which component or table, how given, and why."""

    target: str
    values: JsonValue = None  # nested lists of the table's shape
    constant: float | None = None
    region: dict[str, tuple[float, float]] = field(default_factory=dict)
    blend: dict[str, float] = field(default_factory=dict)
    source: tuple[str, str] | None = None
    reason: str = ""


@dataclass(frozen=True)
class ConfigurationSpec:
    """A parsed configuration spec."""

    name: str
    base: str
    version: str | None
    description: str
    increments: tuple[Increment, ...]


def load_configuration(path: str | os.PathLike[str]) -> ConfigurationSpec:
    """Read a configuration spec (paths relative to its folder)."""
    where = str(path)
    document = read_spec(
        path, CONFIGURATION_FORMAT, ("name", "base", "increments"), ConfigurationError
    )
    folder = Path(path).parent
    base = str(document["base"])
    if (folder / base).exists():
        base = str(folder / base)
    increments = []
    for target, entry in (document["increments"] or {}).items():
        label = f"{where}: increment {target!r}"
        if not isinstance(entry, dict):
            raise ConfigurationError(f"{label} must be a mapping")
        given = [k for k in ("values", "constant", "from") if k in entry]
        if len(given) != 1:
            raise ConfigurationError(f"{label} needs exactly one of values, constant or from")
        source = None
        if "from" in entry:
            origin = entry["from"] or {}
            if "database" not in origin or "table" not in origin:
                raise ConfigurationError(f"{label}: 'from' needs database and table")
            location = folder / str(origin["database"])
            source = (
                str(location) if location.exists() else str(origin["database"]),
                str(origin["table"]),
            )
        constant = entry.get("constant")
        if constant is not None and not isinstance(constant, int | float):
            raise ConfigurationError(f"{label}: constant must be a number")
        try:
            region = {k: tuple(float(x) for x in v) for k, v in (entry.get("region") or {}).items()}
            blend = {k: float(v) for k, v in (entry.get("blend") or {}).items()}
        except (TypeError, ValueError):
            raise ConfigurationError(f"{label}: region must be [low, high], blend widths") from None
        increments.append(
            Increment(
                target=str(target),
                values=entry.get("values"),
                constant=None if constant is None else float(constant),
                region=region,  # type: ignore[arg-type]
                blend=blend,
                source=source,
                reason=str(entry.get("reason", "")),
            )
        )
    if not increments:
        raise ConfigurationError(f"{where}: no increments")
    return ConfigurationSpec(
        name=str(document["name"]),
        base=base,
        version=None if document.get("version") is None else str(document["version"]),
        description=str(document.get("description", "")),
        increments=tuple(increments),
    )


def _table_name(base: Database, target: str) -> str:
    """The table a component key (``Cm.basic``) or table name stands for."""
    if target in base.tables:
        return target
    coefficient, _, component = target.partition(".")
    for entry in ((base.buildup or {}).get("coefficients") or {}).get(coefficient, []) or []:
        if entry.get("name") == component and entry.get("table"):
            return str(entry["table"])
    raise ConfigurationError(
        f"increment {target!r}: the base has no such table or component with a table"
    )


def _increment(base: Database, name: str, increment: Increment, sources: Mapping) -> np.ndarray:
    table = base.tables[name]
    if increment.values is not None:
        try:
            values = np.array(increment.values, dtype=float)
        except (TypeError, ValueError):
            raise ConfigurationError(
                f"increment {increment.target!r}: values are not numbers"
            ) from None
        if values.shape != table.shape:
            raise ConfigurationError(
                f"increment {increment.target!r}: values have shape {values.shape}, table "
                f"{name!r} has {table.shape} on its breakpoints"
            )
        return values
    if increment.constant is not None:
        try:
            weights = region_weights(table, increment.region, increment.blend)
        except EditError as error:
            raise ConfigurationError(f"increment {increment.target!r}: {error}") from None
        if not weights.any():
            raise ConfigurationError(
                f"increment {increment.target!r}: the region contains no breakpoint of {name!r}"
            )
        return increment.constant * weights
    location, source_name = increment.source  # type: ignore[misc]
    other = sources[location]
    if source_name not in other.tables:
        raise ConfigurationError(
            f"increment {increment.target!r}: database {other.name!r} has no table {source_name!r}"
        )
    source = other.tables[source_name]
    if source.axes != table.axes:
        raise ConfigurationError(
            f"increment {increment.target!r}: table {source_name!r} of {other.name!r} is not on "
            f"the breakpoints of {name!r} (a configuration keeps the breakpoints)"
        )
    return np.array(source.values)


def apply_configuration(
    base: Database, spec: ConfigurationSpec, sources: Mapping[str, Database] | None = None
) -> Database:
    """The configured database: the base with each increment added, a new version."""
    sources = dict(sources or {})
    tables = {}
    records = []
    for increment in spec.increments:
        name = _table_name(base, increment.target)
        if name in tables:
            raise ConfigurationError(f"increment {increment.target!r}: table {name!r} twice")
        delta = _increment(base, name, increment, sources)
        table = base.tables[name]
        record = {
            "configuration": spec.name,
            "target": increment.target,
            "reason": increment.reason,
            "max_abs_increment": float(np.max(np.abs(delta))),
            "cells_changed": int(np.count_nonzero(delta)),
        }
        if increment.constant is not None:
            record |= {
                "constant": increment.constant,
                "region": {k: list(v) for k, v in increment.region.items()},
                "blend": increment.blend,
            }
        if increment.source is not None:
            origin = sources[increment.source[0]]
            record["from"] = {
                "database": origin.name,
                "version": origin.version,
                "digest": origin.digest,
                "table": increment.source[1],
            }
        provenance = dict(table.provenance)
        provenance["configurations"] = [*provenance.get("configurations", []), record]
        tables[name] = table.replace(values=table.values + delta, provenance=provenance)
        records.append({"kind": "configuration", "table": name, **record})
    try:
        return base.derive(
            spec.description or f"configuration {spec.name} of {base.name} v{base.version}",
            version=spec.version or f"{base.version}-{spec.name}",
            tables=tables,
            edits=records,
        )
    except DatabaseError as error:
        raise ConfigurationError(str(error)) from None


def configure(spec_path: str | os.PathLike[str]) -> Database:
    """Load a configuration spec, its base and increment databases; apply it (nothing written)."""
    spec = load_configuration(spec_path)
    base = load_database(spec.base)
    sources = {
        i.source[0]: load_database(i.source[0]) for i in spec.increments if i.source is not None
    }
    return apply_configuration(base, spec, sources)
