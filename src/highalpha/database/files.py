"""The on-disk text format of a database: deterministic JSON and YAML writers, and content hashes.

Every file is written by a function here so that ``save(load(x))`` reproduces the same bytes:
floats are written with Python's shortest round-trip representation, keys in a fixed order and
the last axis of a table's values on one line, so that a table reads like the report's printed
page (one row per alpha, one column per beta) and diffs cell by cell.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import yaml

from highalpha.jsonvalue import JsonValue
from highalpha.safeyaml import brief, load_yaml_text
from highalpha.tables import Breakpoints, Table

TABLE_FORMAT = "highalpha-table/1"
BREAKPOINTS_FORMAT = "highalpha-breakpoints/1"


class DatabaseError(ValueError):
    """A database folder or file is malformed, inconsistent or changed outside the tools."""


def sha256(data: bytes) -> str:
    """Hex SHA-256 of ``data``."""
    return hashlib.sha256(data).hexdigest()


def _number(x: float) -> str:
    # json.dumps(float(x)) without the encoder's set-up per number (a digest writes every
    # cell of every table): the shortest round-trip repr, JSON's names for the rest
    x = float(x)
    if math.isfinite(x):
        return repr(x)
    return "NaN" if x != x else ("Infinity" if x > 0 else "-Infinity")


def _nested_rows(values: np.ndarray, indent: int) -> str:
    """Values as nested JSON lists with the last axis on one line."""
    pad = " " * indent
    if values.ndim == 1:
        return "[" + ", ".join(map(_number, values.tolist())) + "]"
    inner = [_nested_rows(sub, indent + 1) for sub in values]
    return "[" + (",\n" + pad + " ").join(inner) + "]"


def dump_json(document: Mapping[str, JsonValue]) -> str:
    """Compact-but-readable JSON for metadata documents (sorted keys, two-space indent)."""
    return json.dumps(document, indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def table_to_text(table: Table, description: str = "") -> str:
    """The text of one table file (breakpoint sets are referenced by name)."""
    header = {
        "format": TABLE_FORMAT,
        "name": table.name,
        "description": description or table.provenance.get("description", ""),
        "unit": table.unit,
        "axes": [{"variable": a.variable, "breakpoints": a.name} for a in table.axes],
        "out_of_range": [p.value for p in table.out_of_range],
        "provenance": {k: v for k, v in table.provenance.items() if k != "description"},
    }
    lines = ["{"]
    for key in ("format", "name", "description", "unit"):
        lines.append(f"  {json.dumps(key)}: {json.dumps(header[key], ensure_ascii=False)},")
    lines.append(f'  "axes": {json.dumps(header["axes"])},')
    lines.append(f'  "out_of_range": {json.dumps(header["out_of_range"])},')
    provenance = json.dumps(header["provenance"], indent=2, sort_keys=True, ensure_ascii=False)
    lines.append('  "provenance": ' + provenance.replace("\n", "\n  ") + ",")
    lines.append('  "values": ' + _nested_rows(table.values, 12))
    lines.append("}")
    return "\n".join(lines) + "\n"


def table_from_text(text: str, breakpoints: Mapping[str, Breakpoints], where: str) -> Table:
    """Parse a table file; ``where`` names the file in errors."""
    try:
        document = json.loads(text)
    except json.JSONDecodeError as error:
        raise DatabaseError(f"{where}: not valid JSON ({error})") from None
    if not isinstance(document, dict) or document.get("format") != TABLE_FORMAT:
        raise DatabaseError(f"{where}: not a {TABLE_FORMAT} file")
    for key in ("name", "unit", "axes", "values"):
        if key not in document:
            raise DatabaseError(f"{where}: missing field {key!r}")
    if not isinstance(document["axes"], list) or not all(
        isinstance(axis, dict) for axis in document["axes"]
    ):
        raise DatabaseError(f"{where}: 'axes' must be a list of {{variable, breakpoints}} entries")
    if not isinstance(document["name"], str) or not isinstance(document["unit"], str):
        raise DatabaseError(f"{where}: 'name' and 'unit' must be strings")
    if not isinstance(document.get("provenance", {}), dict):
        raise DatabaseError(f"{where}: 'provenance' must be a mapping")
    axes = []
    for axis in document["axes"]:
        name = axis.get("breakpoints")
        if not isinstance(name, str) or name not in breakpoints:
            raise DatabaseError(f"{where}: unknown breakpoint set {brief(name)}")
        bp = breakpoints[name]
        if axis.get("variable", bp.variable) != bp.variable:
            raise DatabaseError(
                f"{where}: axis variable {axis.get('variable')!r} does not match breakpoint set "
                f"{name!r} (variable {bp.variable!r})"
            )
        axes.append(bp)
    provenance = dict(document.get("provenance", {}))
    if document.get("description"):
        provenance["description"] = document["description"]
    try:
        return Table(
            document["name"],
            axes,
            document["values"],
            unit=document["unit"],
            out_of_range=document.get("out_of_range", "clamp"),
            provenance=provenance,
        )
    except (ValueError, TypeError) as error:
        raise DatabaseError(f"{where}: {str(error)[:200]}") from None


def breakpoints_to_text(sets: Mapping[str, Breakpoints]) -> str:
    """The text of the shared breakpoint-set file."""
    lines = ["{", f'  "format": "{BREAKPOINTS_FORMAT}",', '  "sets": {']
    entries = []
    for name in sorted(sets):
        bp = sets[name]
        entries.append(
            f'    {json.dumps(name)}: {{"variable": {json.dumps(bp.variable)}, '
            f'"unit": {json.dumps(bp.unit)},\n      "values": {_nested_rows(bp.values, 0)}}}'
        )
    lines.append(",\n".join(entries))
    lines.append("  }")
    lines.append("}")
    return "\n".join(lines) + "\n"


def breakpoints_from_text(text: str, where: str) -> dict[str, Breakpoints]:
    """Parse the shared breakpoint-set file."""
    try:
        document = json.loads(text)
    except json.JSONDecodeError as error:
        raise DatabaseError(f"{where}: not valid JSON ({error})") from None
    if not isinstance(document, dict) or document.get("format") != BREAKPOINTS_FORMAT:
        raise DatabaseError(f"{where}: not a {BREAKPOINTS_FORMAT} file")
    if not isinstance(document.get("sets", {}), dict):
        raise DatabaseError(f"{where}: 'sets' must be a mapping of name -> breakpoint set")
    sets = {}
    for name, entry in document.get("sets", {}).items():
        if not isinstance(entry, dict):
            raise DatabaseError(f"{where}: breakpoint set {brief(name)} must be a mapping")
        try:
            sets[name] = Breakpoints(
                name, entry["values"], entry.get("unit", ""), entry.get("variable")
            )
        except (KeyError, TypeError) as error:
            raise DatabaseError(
                f"{where}: breakpoint set {brief(name)} is malformed ({brief(error)})"
            ) from None
        except ValueError as error:
            raise DatabaseError(f"{where}: {str(error)[:200]}") from None
    return sets


def dump_yaml(document: Mapping[str, JsonValue]) -> str:
    """Deterministic YAML for the human-written parts (build-up definition)."""
    return yaml.safe_dump(
        document, sort_keys=False, default_flow_style=None, width=100, allow_unicode=True
    )


def load_yaml(text: str, where: str) -> JsonValue:
    """Parse YAML safely (no object construction, bounded alias expansion)."""
    return load_yaml_text(text, where, DatabaseError)


def read_spec(
    path: str | os.PathLike[str],
    form: str,
    required: tuple[str, ...] = (),
    error: type[ValueError] = DatabaseError,
) -> dict[str, JsonValue]:
    """A hand-written YAML document of format ``form``, with its ``required`` keys.

    Every problem (unreadable file, bad YAML, wrong format, missing key) is one ``error`` line
    naming the file.
    """
    where = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as failure:
        raise error(f"{where}: cannot read ({failure.strerror or failure})") from None
    except UnicodeDecodeError:
        raise error(f"{where}: not UTF-8 text") from None
    document = load_yaml_text(text, where, error)
    if not isinstance(document, dict) or document.get("format") != form:
        raise error(f"{where}: 'format' must be {form!r}")
    for key in required:
        if key not in document:
            raise error(f"{where}: missing {key!r}")
    return document
