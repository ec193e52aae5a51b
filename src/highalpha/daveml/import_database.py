"""Import a DAVE-ML file as a highalpha database folder.

Two cases:

- **A file exported by highalpha** (:mod:`highalpha.daveml.export`; recognised by its header
  provenance ``highalpha_export`` carrying a ``highalpha-daveml-export/1`` record): the tables and
  breakpoints are read from the file's ``griddedTableDef``/``breakpointDef`` elements (the numbers
  in the file are authoritative), their names, original units, out-of-range policies and
  provenance from the record and the tables' provenance, and the build-up definition from the
  record. If the content is that of the exported database its digest is reproduced exactly (same
  name, version, history); if the file's tables were changed after export the import is a new
  version whose parent is the exported one. Before anything is written the rebuilt model is
  evaluated against the file's own DAVE-ML calculations at random points of the envelope; if they
  disagree (the calculations were edited after export) the import is refused, since the embedded
  build-up would no longer describe the file (``tables_only=True`` takes the tables alone).
- **Any other DAVE-ML model**: its gridded tables are imported as a table database (no build-up):
  one table per ``griddedTableDef`` (or ``independentVarPts`` function), named by gtID, on
  breakpoint sets named by bpID (shared between tables, as in the file), axis variables named by
  the function's independent varIDs, units converted from the S-119 encoding, and provenance from
  the file (authors, dates, cited references, the file's hash). The computational graph
  (calculations, limits, the way functions combine) stays in the DAVE-ML file: evaluate it with
  :func:`highalpha.daveml.read_daveml`. What the table format cannot hold is reported and kept in
  the tables' provenance: one-sided extrapolation (imported as ``clamp``), floor/ceiling/discrete
  interpolation (imported as linear), ``independentVarRef`` limits inside the breakpoint range,
  breakpoint sets of a single value and ungridded tables (not imported).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from highalpha.aero.buildup import COEFFICIENTS
from highalpha.aero.model import AeroModel
from highalpha.database import Database
from highalpha.daveml.errors import DaveMLError
from highalpha.daveml.export_checks import envelope_points
from highalpha.daveml.export_graph import EXTRAPOLATE_OF_POLICY
from highalpha.daveml.export_record import evaluate_exported, export_record
from highalpha.daveml.functions import Function, GriddedTableDef, UngriddedTableDef
from highalpha.daveml.metadata import Provenance
from highalpha.daveml.model import DaveMLModel
from highalpha.daveml.parse import parse_daveml
from highalpha.daveml.units import _PATTERN as _S119_SYMBOL
from highalpha.jsonvalue import JsonValue
from highalpha.tables import Breakpoints, OutOfRange, Table, TableError

__all__ = [
    "DaveMLImportError",
    "ImportReport",
    "database_from_daveml",
    "import_daveml",
    "unit_from_s119",
]

_SAFE = re.compile(r"[^A-Za-z0-9_.\-]")
#: Largest disagreement accepted between the rebuilt model and the file, relative to max(1, |v|).
VERIFY_TOLERANCE = 1e-9


class DaveMLImportError(ValueError):
    """A DAVE-ML file cannot be imported as asked; one line naming the problem."""


@dataclass
class ImportReport:
    """What an import did.

    Attributes
    ----------
    database
        The database built from the file.
    kind
        ``"highalpha"`` (an export of this project, build-up rebuilt) or ``"tables"``.
    source
        The file imported.
    skipped
        ``(identifier, reason)`` of every table not imported.
    notes
        Everything the database holds differently from the file, one line each.
    path
        The database folder written (None until saved).
    """

    database: Database
    kind: Literal["highalpha", "tables"]
    source: str
    skipped: list[tuple[str, str]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    path: Path | None = None
    unchanged: bool | None = None  # highalpha: content identical to the exported database
    graph: str = ""
    checks: str = ""  # the outcome of the file's own check cases

    def summary(self) -> str:
        """Readable report, one fact per line."""
        db = self.database
        where = f" to {self.path}" if self.path else ""
        lines = [
            f"imported {self.source}{where}: database {db.name!r} version {db.version}, "
            f"{len(db.tables)} tables on {len(db.breakpoints)} breakpoint sets"
        ]
        if self.kind == "highalpha":
            state = (
                "identical to the exported database (same digest)"
                if self.unchanged
                else "tables changed since export: a new version of the exported one"
            )
            lines.append(f"highalpha export recognised: build-up rebuilt, {state}")
        else:
            lines.append(self.graph)
        if self.checks:
            lines.append(f"check data: {self.checks}")
        lines += [f"skipped {ident}: {reason}" for ident, reason in self.skipped]
        lines += [f"note: {note}" for note in self.notes]
        return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# Units
# ---------------------------------------------------------------------------------------------


def unit_from_s119(units: str | None) -> str:
    """A project unit string from an S-119 one (``"ft_s2"`` -> ``"ft/s^2"``, ``"nd"`` -> ``"1"``).

    Strings that do not read as S-119 are returned unchanged.
    """
    text = (units or "").strip()
    if text in ("", "nd", "ND", "frac"):
        return "1"
    numerator, _, denominator = text.partition("_")

    def side(part: str) -> list[str] | None:
        factors, position = [], 0
        while position < len(part):
            match = _S119_SYMBOL.match(part, position)
            if match is None:
                return None
            position = match.end()
            power = re.match(r"\d+", part[position:])
            if power:
                position += power.end()
                factors.append(f"{match.group()}^{power.group()}")
            else:
                factors.append(match.group())
        return factors

    top = side(numerator)
    bottom = side(denominator.replace("_", ""))
    if top is None or bottom is None:
        return text
    result = "*".join(top) or "1"
    if bottom:
        below = bottom[0] if len(bottom) == 1 else "(" + "*".join(bottom) + ")"
        result = f"{result}/{below}"
    return result


# ---------------------------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------------------------


def _read(source: str | os.PathLike[str] | DaveMLModel) -> tuple[DaveMLModel, str, str | None]:
    """The model, its display name and the SHA-256 of its bytes (None for an in-memory model)."""
    if isinstance(source, DaveMLModel):
        return source, source.source, None
    path = Path(source)
    try:
        data = path.read_bytes()
    except OSError as error:
        raise DaveMLError(f"cannot read file ({error.strerror or error})", str(path)) from None
    return parse_daveml(data, str(path)), str(path), hashlib.sha256(data).hexdigest()


def database_from_daveml(
    source: str | os.PathLike[str] | DaveMLModel,
    *,
    tables_only: bool = False,
    name: str | None = None,
    verify_points: int = 256,
) -> ImportReport:
    """Build (but do not save) the database of a DAVE-ML file; see the module notes.

    Parameters
    ----------
    source
        The DAVE-ML file, or a model already read.
    tables_only
        Take only the tables, even from a highalpha export.
    name
        Database name (default: the exported database's name, else the file's stem).
    verify_points
        Random envelope points at which a rebuilt highalpha model is compared with the file.

    Raises
    ------
    DaveMLError
        The file is malformed or hostile (raised by the reader).
    DaveMLImportError
        The file fails its own check cases, its export record is unusable or no longer matches
        its calculations, or nothing in the file can be imported.
    """
    model, where, file_hash = _read(source)
    # The file's own check data: a model that fails them is not imported, but for a highalpha
    # export whose tables were edited since (a new version, its calculations verified against
    # the rebuilt build-up), where the check data still hold the exported values, and when only
    # the tables are asked for (said in the report).
    checks = model.run_check_cases()
    failed = [result for result in checks if not result.passed]
    record = None if tables_only else export_record(model)
    if record is not None:
        report = _rebuild_export(model, record, where, name, verify_points)
    else:
        report = _tables_of(model, where, file_hash, name)
    edited_export = report.kind == "highalpha" and report.unchanged is False
    if failed and not edited_export and not tables_only:
        raise _fail(
            where,
            f"fails {len(failed)} of its {len(checks)} check cases (first: {failed[0]}); "
            "not imported",
        )
    if not checks:
        report.checks = "the file has no check cases"
    elif failed and tables_only:
        report.checks = (
            f"{len(failed)} of {len(checks)} check cases FAIL (tables taken as asked; the "
            "file's graph, which they check, is not imported)"
        )
    elif failed:
        report.checks = (
            f"{len(failed)} of {len(checks)} check cases fail, as expected: they hold the "
            "exported tables' values"
        )
    else:
        report.checks = f"the file's {len(checks)} check cases pass"
    return report


def import_daveml(
    source: str | os.PathLike[str] | DaveMLModel,
    out: str | os.PathLike[str],
    **options: bool | str | int | None,
) -> ImportReport:
    """Import a DAVE-ML file into a new database folder ``out`` (refused if it exists).

    ``options`` are those of :func:`database_from_daveml`. Returns the report, with ``path`` set.
    """
    target = Path(out)
    if target.exists():
        raise DaveMLImportError(
            f"{target}: already exists; an import writes a new database folder and never "
            "overwrites one"
        )
    report = database_from_daveml(source, **options)
    report.path = report.database.save(target)
    return report


# ---------------------------------------------------------------------------------------------
# highalpha exports
# ---------------------------------------------------------------------------------------------


def _fail(where: str, message: str) -> DaveMLImportError:
    return DaveMLImportError(f"{where}: {message}")


def _json_provenance(table: GriddedTableDef) -> dict[str, JsonValue] | None:
    text = table.provenance.description if table.provenance else None
    if not text:
        return None
    try:
        value = json.loads(text)
    except json.JSONDecodeError:
        return None
    return value if isinstance(value, dict) else None


def _rebuild_export(
    model: DaveMLModel,
    record: Mapping[str, JsonValue],
    where: str,
    name: str | None,
    verify_points: int,
) -> ImportReport:
    try:
        identity = record["database"]
        breakpoint_entries = record["breakpoints"]
        table_entries = record["tables"]
        buildup = record["buildup"]
        if not isinstance(record["variables"]["components"], dict):
            raise TypeError("variables.components")
    except (KeyError, TypeError) as error:
        raise _fail(where, f"the highalpha export record lacks {error}") from None
    notes: list[str] = []
    sets: dict[str, Breakpoints] = {}
    set_of_bp: dict[str, str] = {}
    for set_name, entry in breakpoint_entries.items():
        bp = model.breakpoints.get(entry["bpID"])
        if bp is None:
            raise _fail(where, f"the export record's breakpoint set {entry['bpID']!r} is missing")
        try:
            sets[set_name] = Breakpoints(set_name, bp.values, entry["unit"], entry["variable"])
        except TableError as error:
            raise _fail(where, str(error)) from None
        set_of_bp[entry["bpID"]] = set_name
    tables: dict[str, Table] = {}
    for table_name, entry in table_entries.items():
        table = model.gridded_tables.get(entry["gtID"])
        if table is None:
            raise _fail(where, f"the export record's table {entry['gtID']!r} is missing")
        unknown = [b for b in table.breakpoint_ids if b not in set_of_bp]
        if unknown:
            raise _fail(
                where,
                f"table {entry['gtID']!r} uses breakpoints {unknown[0]!r}, not in "
                "the export record",
            )
        axes = [sets[set_of_bp[b]] for b in table.breakpoint_ids]
        provenance = _json_provenance(table)
        if provenance is None:
            provenance = {"description": table.description or ""}
            notes.append(
                f"table {table_name}: provenance was not the exported JSON record; "
                "kept its description only"
            )
        try:
            tables[table_name] = Table(
                table_name,
                axes,
                np.asarray(table.data).reshape(tuple(len(a) for a in axes)),
                unit=entry["unit"],
                out_of_range=entry["out_of_range"],
                provenance=provenance,
            )
        except (TableError, ValueError) as error:
            raise _fail(where, str(error)) from None
    _check_policies(model, record, tables, where)
    database = Database(
        name=name or identity["name"],
        version=str(identity["version"]),
        description=identity.get("description", ""),
        tables=tables,
        buildup=buildup,
        parent=identity.get("parent"),
        history=list(identity.get("history", [])),
    )
    manifest = database.manifest()
    unchanged = manifest["digest"] == identity.get("digest") and name in (None, identity["name"])
    if not unchanged:
        exported = identity.get("files", {})
        changed = sorted(
            path
            for path in set(manifest["files"]) | set(exported)
            if manifest["files"].get(path) != exported.get(path)
        )
        what = ", ".join(changed) if changed else "the name"
        database = database.derive(
            f"imported from DAVE-ML {Path(where).name}: differs from the exported version "
            f"{identity['version']} in {what}",
            name=name,
            edits=[{"changed": changed, "source": Path(where).name}],
        )
        # The parent is the version that was exported, identified by its own digest.
        database.parent = {"version": str(identity["version"]), "digest": identity.get("digest")}
        notes.append(f"content differs from the exported database in {what}")
    _verify(model, database, where, verify_points)
    return ImportReport(database, "highalpha", where, notes=notes, unchanged=unchanged)


def _check_policies(
    model: DaveMLModel, record: Mapping[str, JsonValue], tables: Mapping[str, Table], where: str
) -> None:
    """Every function's extrapolate flags must be those of its table's recorded policies."""
    by_gt = {entry["gtID"]: name for name, entry in record["tables"].items()}
    for function in model.functions:
        table = function.table
        if not isinstance(table, GriddedTableDef) or table.gt_id not in by_gt:
            continue
        expected = [EXTRAPOLATE_OF_POLICY[p] for p in tables[by_gt[table.gt_id]].out_of_range]
        found = [iv.extrapolate for iv in function.independents]
        if found != expected:
            raise _fail(
                where,
                f"function {function.name!r} extrapolates {found} but the export record says "
                f"{expected}; the file was edited after export (import with tables_only=True)",
            )


def _verify(model: DaveMLModel, database: Database, where: str, count: int) -> None:
    """Compare the rebuilt model with the file's calculations; refuse if they disagree."""
    aero = AeroModel(database)
    if count <= 0:
        return
    points = envelope_points(aero, count, seed=7)
    ours = aero.evaluate(**points)
    theirs = evaluate_exported(model, **points)
    # Components first: the first disagreement named is then the most specific one.
    pairs = []
    for coefficient in COEFFICIENTS:
        for part, value in ours.components[coefficient].items():
            other = theirs["components"][coefficient].get(part)
            if other is None:
                raise _fail(where, f"component {coefficient}.{part} is not in the file")
            pairs.append((f"{coefficient}.{part}", value, other))
    pairs += [(c, ours.total[c], theirs["total"][c]) for c in COEFFICIENTS]
    for label, value, other in pairs:
        error = np.abs(np.asarray(value) - np.asarray(other))
        bound = VERIFY_TOLERANCE * np.maximum(1.0, np.abs(np.asarray(value)))
        bad = ~(error <= bound)
        if np.any(bad):
            k = int(np.flatnonzero(bad)[0])
            at = ", ".join(f"{n}={v[k]:.6g}" for n, v in points.items())
            raise _fail(
                where,
                f"the file's calculations no longer match its embedded highalpha build-up "
                f"({label}: {np.ravel(other)[k]:.10g} in the file, {np.ravel(value)[k]:.10g} "
                f"rebuilt, at {at}); it was edited after export (import with tables_only=True)",
            )


# ---------------------------------------------------------------------------------------------
# Any DAVE-ML model: its tables
# ---------------------------------------------------------------------------------------------


def _safe(name: str, used: set[str]) -> str:
    base = _SAFE.sub("_", name.strip()) or "table"
    candidate, k = base, 2
    while candidate in used:
        candidate = f"{base}_{k}"
        k += 1
    used.add(candidate)
    return candidate


def _provenance_dict(provenance: Provenance | None, model: DaveMLModel) -> dict[str, JsonValue]:
    if provenance is None:
        return {}
    result: dict[str, JsonValue] = {}
    if provenance.authors:
        result["authors"] = [
            {k: v for k, v in (("name", a.name), ("org", a.org), ("email", a.email)) if v}
            for a in provenance.authors
        ]
    if provenance.creation_date:
        result["creation_date"] = provenance.creation_date
    documents = []
    for ref_id in provenance.document_refs:
        ref = model.header.reference(ref_id)
        if ref is None:
            documents.append({"refID": ref_id})
            continue
        documents.append(
            {
                k: v
                for k, v in (
                    ("refID", ref.ref_id),
                    ("author", ref.author),
                    ("title", ref.title),
                    ("date", ref.date),
                    ("accession", ref.accession),
                    ("href", ref.href),
                )
                if v
            }
        )
    if documents:
        result["documents"] = documents
    if provenance.modification_refs:
        result["modifications"] = list(provenance.modification_refs)
    if provenance.description:
        result["note"] = provenance.description
    return result


@dataclass
class _Use:
    """A gridded table and the functions that look it up."""

    ident: str
    table: GriddedTableDef | None
    functions: list[Function]


def _uses(model: DaveMLModel) -> list[_Use]:
    uses: dict[int, _Use] = {}
    for table in model.gridded_tables.values():
        uses[id(table)] = _Use(str(table.gt_id), table, [])
    simple = []
    for function in model.functions:
        table = function.table
        if isinstance(table, GriddedTableDef):
            use = uses.setdefault(id(table), _Use(table.gt_id or function.name, table, []))
            use.functions.append(function)
        elif table is None:
            simple.append(_Use(function.name, None, [function]))
    return [*uses.values(), *simple]


def _tables_of(
    model: DaveMLModel, where: str, file_hash: str | None, name: str | None
) -> ImportReport:
    file_name = Path(where).name
    header = model.header
    skipped: list[tuple[str, str]] = []
    notes: list[str] = []
    for function in model.functions:
        if isinstance(function.table, UngriddedTableDef):
            skipped.append(
                (
                    function.table.ut_id or function.name,
                    "ungridded (scattered-point) table: the database holds gridded tables only; "
                    "it stays in the DAVE-ML file",
                )
            )
    sets: dict[str, Breakpoints] = {}
    tables: dict[str, Table] = {}
    used_names: set[str] = set()
    origin = {
        "file": file_name,
        **({"sha256": file_hash} if file_hash else {}),
        **({"model": header.name} if header.name else {}),
        **({"file_version": header.version} if header.version else {}),
    }
    for use in _uses(model):
        table = _one_table(model, use, sets, used_names, origin, notes, skipped)
        if table is not None:
            tables[table.name] = table
    if not tables:
        raise _fail(where, "has no gridded table to import")
    calculations = sum(1 for v in model.variables.values() if v.calculation is not None)
    graph = (
        f"the computational graph stays in the DAVE-ML file {file_name} ({calculations} "
        f"calculations, {len(model.functions)} functions, {len(model.inputs)} inputs, "
        f"{len(model.check_cases)} check cases; evaluate it with highalpha.daveml.read_daveml): "
        "the database holds its tables only"
    )
    described = f"Tables of the DAVE-ML model {header.name or file_name!r} ({file_name}"
    described += f", {header.version})" if header.version else ")"
    database = Database(
        name=name or _safe(Path(where).stem or "daveml", set()),
        version="1",
        description=f"{described}; {graph}",
        tables=tables,
        buildup=None,
        history=[
            {
                "version": "1",
                "parent": None,
                "description": f"imported from DAVE-ML {file_name}"
                + (f" (sha256 {file_hash})" if file_hash else "")
                + f": {len(tables)} gridded tables; {graph}",
                "edits": [],
            }
        ],
    )
    return ImportReport(database, "tables", where, skipped, notes, graph=graph)


def _one_table(
    model: DaveMLModel,
    use: _Use,
    sets: dict[str, Breakpoints],
    used_names: set[str],
    origin: Mapping[str, JsonValue],
    notes: list[str],
    skipped: list[tuple[str, str]],
) -> Table | None:
    first = use.functions[0] if use.functions else None
    if use.table is not None:
        bp_ids = list(use.table.breakpoint_ids)
        axis_values = [model.breakpoints[b].values for b in bp_ids]
        axis_units = [model.breakpoints[b].units for b in bp_ids]
        data = np.asarray(use.table.data)
    else:  # independentVarPts / dependentVarPts: breakpoints inline in the function
        assert first is not None
        bp_ids = [f"{first.name}_{iv.var_id}" for iv in first.independents]
        axis_values = [np.asarray(iv.points) for iv in first.independents]
        axis_units = [iv.units or "" for iv in first.independents]
        data = np.asarray(first.dependent.points)
    if first is not None:
        variables = [iv.var_id for iv in first.independents]
    else:
        variables = [model.breakpoints[b].name or b for b in bp_ids]
    if len(set(variables)) != len(variables):
        skipped.append((use.ident, f"looks up the same variable twice ({variables})"))
        return None
    single = [b for b, v in zip(bp_ids, axis_values, strict=True) if v.size < 2]
    if single:
        skipped.append(
            (use.ident, f"breakpoint set {single[0]!r} has one value (the format needs two)")
        )
        return None
    axes = []
    for bp_id, values, units, variable in zip(
        bp_ids, axis_values, axis_units, variables, strict=True
    ):
        set_name = _SAFE.sub("_", bp_id)
        candidate = Breakpoints(set_name, values, unit_from_s119(units), variable)
        known = sets.get(set_name)
        if known is not None and known != candidate:
            # A bpID shared by functions with different independent variables: one set each.
            set_name = _SAFE.sub("_", f"{bp_id}_{variable}")
            candidate = Breakpoints(set_name, values, unit_from_s119(units), variable)
            if set_name not in sets:
                notes.append(
                    f"breakpoint set {bp_id!r} is used for {known.variable!r} and {variable!r}; "
                    f"the second is set {set_name!r}"
                )
        sets.setdefault(set_name, candidate)
        axes.append(sets[set_name])

    policies, daveml = _axis_semantics(model, use, axes, notes)
    dependent_units = None
    if first is not None:
        output = model.variables.get(first.dependent.var_id)
        dependent_units = output.units if output is not None else None
    raw_units = (use.table.units if use.table is not None else "") or dependent_units or ""
    description = (
        (use.table.description if use.table is not None else None)
        or (first.description if first is not None else None)
        or (f"{first.dependent.var_id} = {first.name}" if first is not None else use.ident)
    )
    provenance: dict[str, JsonValue] = {
        "description": " ".join(description.split()),
        "method": "imported from DAVE-ML",
        "source": f"DAVE-ML file {origin['file']}"
        + (f": {origin['model']}" if origin.get("model") else ""),
        "daveml": {**origin, **daveml, "units": raw_units},
    }
    table_provenance = use.table.provenance if use.table is not None else None
    function_provenance = first.provenance if first is not None else None
    provenance.update(_provenance_dict(table_provenance or function_provenance, model))
    if use.table is not None and use.table.uncertainty is not None:
        notes.append(f"table {use.ident}: its uncertainty description is not imported")
    table_name = _safe(use.ident, used_names)
    try:
        return Table(
            table_name,
            axes,
            data.reshape(tuple(len(a) for a in axes)),
            unit=unit_from_s119(raw_units),
            out_of_range=policies,
            provenance=provenance,
        )
    except (TableError, ValueError) as error:
        used_names.discard(table_name)
        skipped.append((use.ident, str(error)))
        return None


def _axis_semantics(
    model: DaveMLModel, use: _Use, axes: list[Breakpoints], notes: list[str]
) -> tuple[list[str], dict[str, JsonValue]]:
    """Out-of-range policy per axis and the DAVE-ML settings the table format cannot hold."""
    functions = use.functions
    if not functions:
        return ["clamp"] * len(axes), {"functions": []}
    first = functions[0]
    settings = [(iv.extrapolate, iv.interpolate, iv.min, iv.max) for iv in first.independents]
    for other in functions[1:]:
        if [(iv.extrapolate, iv.interpolate, iv.min, iv.max) for iv in other.independents] != (
            settings
        ):
            notes.append(
                f"table {use.ident}: functions {first.name!r} and {other.name!r} look it up "
                f"differently; the table takes {first.name!r}'s settings"
            )
            break
    policies = []
    for axis, iv in zip(axes, first.independents, strict=True):
        where = f"table {use.ident} axis {iv.var_id}"
        if iv.extrapolate == "both":
            policies.append(OutOfRange.EXTRAPOLATE.value)
        else:
            policies.append(OutOfRange.CLAMP.value)
            if iv.extrapolate in ("min", "max"):
                notes.append(
                    f"{where}: one-sided extrapolate={iv.extrapolate!r} has no equivalent; "
                    "imported as clamp"
                )
        if iv.interpolate != "linear":
            notes.append(
                f"{where}: interpolate={iv.interpolate!r} imported as linear (values at the "
                "breakpoints are the file's)"
            )
        low, high = axis.values[0], axis.values[-1]
        inside = (iv.min is not None and iv.min > low) or (iv.max is not None and iv.max < high)
        # Limits on an extrapolated axis stop the extrapolation there: not a table policy.
        outside_extrapolated = iv.extrapolate != "neither" and (
            iv.min is not None or iv.max is not None
        )
        if inside or outside_extrapolated:
            notes.append(
                f"{where}: the function limits it to {iv.min}..{iv.max}, which the table "
                "cannot express (kept in its provenance)"
            )
    daveml = {
        "functions": [f.name for f in functions],
        "dependent": [f.dependent.var_id for f in functions],
        "independent": [iv.var_id for iv in first.independents],
        "extrapolate": [iv.extrapolate for iv in first.independents],
        "interpolate": [iv.interpolate for iv in first.independents],
        "limits": [[iv.min, iv.max] for iv in first.independents],
    }
    if use.table is not None:
        daveml["gtID"] = use.table.gt_id
    return policies, daveml
