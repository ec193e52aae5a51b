"""Export a highalpha aerodynamic database to one DAVE-ML 2.0 file.

The file holds the whole model, so that any DAVE-ML tool evaluates it as :class:`AeroModel` does:

- ``fileHeader``: name, version and description of the database, references to the reports its
  tables cite, and a file-level ``provenance`` (provID ``highalpha_export``) whose description
  carries a machine-readable export record (:data:`EXPORT_FORMAT`, JSON): the build-up definition,
  the database's identity and history, the original unit strings and out-of-range policies, and
  the map from build-up names to varIDs. :mod:`highalpha.daveml.import_database` recognises that
  record and rebuilds the database exactly; nothing else needs it to evaluate the file.
- every breakpoint set as a ``breakpointDef`` (bpID ``<set>_bp``), every table as a top-level
  ``griddedTableDef`` (gtID ``<table>_table``) with its description and its provenance (the
  table's provenance record as JSON in the provenance description, a ``documentRef`` to the
  report it cites);
- the inputs as ``isInput`` variables with units and their default as ``initialValue``; the
  reference constants; the Kalviste rate decomposition of :mod:`highalpha.aero.rates` written out
  in MathML (``projection``: Omega = p vx + q vy + r vz; ``case_logic``: a ``piecewise`` over the
  two cases; ``body``: Omega = 0); the derived variables; every component as an output variable
  ``<coefficient>_<component>`` (``Cl_aileron``) and each coefficient total (``Cl``);
- one ``function`` per table lookup, with the table's out-of-range policy as ``extrapolate``;
- ``checkData``: static shots at random points of the envelope with the values of the project's
  own model as expected outputs (totals and every component) and the rate decomposition as
  internal values.

Mapping choices (they decide results, so they are stated here):

- **Out of range**: ``clamp`` -> ``extrapolate="neither"`` (DAVE-ML holds the end values),
  ``extrapolate`` -> ``"both"``. ``error`` has no DAVE-ML equivalent; the build-up kernel holds the
  end values for it too (it only flags the slice), so it is written ``"neither"`` and the policy
  is kept in the export record.
- **sgn**: ``sgn(x)`` is ``piecewise(1 if x >= 0; -1 if x < 0; otherwise x)``: +1 at zero (and
  at -0), as the kernel's Fortran-SIGN convention, and NaN stays NaN (the ``otherwise`` branch).
  A ``sgn`` of the same argument is one shared variable (``sgn_da``).
- **Degrees**: ``sind(x)``/``cosd(x)`` and the rate decomposition use ``x * deg_to_rad`` with
  ``deg_to_rad = pi/180``, the same product as ``numpy.deg2rad``; ``sqrt`` is ``<root/>``;
  ``clip(x, lo, hi)`` is ``min(max(x, lo), hi)``; a table called in an expression is a function
  whose output variable (``eta_dh_of_dh``) the expression reads.
- **Evaluation order** is the kernel's: totals sum their components left to right in the
  kernel's order (components whose factor reads another total last), products and quotients keep
  the expression tree's grouping, so evaluations agree to rounding (typically exactly).
- **Input ranges**: DAVE-ML ``minValue``/``maxValue`` are limiters, while the project's model only
  flags a slice outside an input's declared range and evaluates it anyway. By default the range
  is therefore written in the input's description (and kept in the export record) and no limiter
  is added, so the file agrees with the model everywhere; ``limit_inputs=True`` writes them as
  ``minValue``/``maxValue`` (the file then holds inputs at the envelope edge).
- **Units**: the project's unit strings are written in the S-119 encoding (``rad/s`` ->
  ``rad_s``, ``1/rad`` -> ``_rad``, ``ft^2`` -> ``ft2``, ``1`` -> ``nd``, ``cbar`` -> ``frac``);
  the originals are in the export record.
"""

from __future__ import annotations

import datetime
import json
import os
import re
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from highalpha import __version__
from highalpha.aero.buildup import COEFFICIENTS
from highalpha.aero.model import AeroModel
from highalpha.database import Database, load_database
from highalpha.daveml.errors import DaveMLExportError
from highalpha.daveml.export_checks import check_cases as envelope_check_cases
from highalpha.daveml.export_graph import GraphBuilder, Identifiers
from highalpha.daveml.export_record import EXPORT_FORMAT, EXPORT_PROVENANCE_ID
from highalpha.daveml.functions import BreakpointDef, GriddedTableDef
from highalpha.daveml.metadata import Author, FileHeader, Provenance, Reference
from highalpha.daveml.model import DaveMLModel
from highalpha.daveml.unit_strings import unit_to_s119
from highalpha.daveml.write import daveml_string
from highalpha.jsonvalue import JsonValue

__all__ = ["database_to_daveml", "export_database"]


# ---------------------------------------------------------------------------------------------
# References and provenance
# ---------------------------------------------------------------------------------------------

_CITATION = re.compile(
    r"^(?P<title>[^()]+?)\s*\((?P<authors>[^()]+?)\s+(?P<year>\d{4})\)(?P<rest>.*)$"
)


def _references(database: Database, ids: Identifiers) -> dict[str, Reference]:
    """A reference for every cited report among the tables' ``source`` (by source text)."""
    found: dict[str, Reference] = {}
    for name in sorted(database.tables):
        source = database.tables[name].provenance.get("source")
        if not isinstance(source, str) or source in found:
            continue
        match = _CITATION.match(source.strip())
        if match is None:
            continue
        found[source] = Reference(
            ref_id=ids.claim(f"REF{len(found) + 1:02d}"),
            author=match.group("authors").strip(),
            title=match.group("title").strip(),
            date=match.group("year"),
            description=source,
        )
    return found


def _table_provenance(
    provenance: Mapping[str, JsonValue], references: Mapping[str, Reference]
) -> Provenance:
    source = provenance.get("source")
    refs = (references[source].ref_id,) if isinstance(source, str) and source in references else ()
    try:
        text = json.dumps(dict(provenance), sort_keys=True, ensure_ascii=False, allow_nan=True)
    except TypeError as error:
        raise DaveMLExportError(f"table provenance cannot be written as JSON ({error})") from None
    return Provenance(document_refs=refs, description=text)


# ---------------------------------------------------------------------------------------------


def _as_model(source: Database | AeroModel | str | os.PathLike[str]) -> AeroModel:
    if isinstance(source, AeroModel):
        return source
    database = source if isinstance(source, Database) else load_database(source)
    if database.buildup is None:
        raise DaveMLExportError(
            f"database {database.name!r} has no build-up: only aerodynamic databases export to "
            "DAVE-ML"
        )
    return AeroModel(database)


def database_to_daveml(
    source: Database | AeroModel | str | os.PathLike[str],
    *,
    check_cases: int = 12,
    seed: int = 20240601,
    tolerance: float = 1e-9,
    rate_limit: float = 2.0,
    limit_inputs: bool = False,
    creation_date: str | None = None,
    author: str = "highalpha DAVE-ML exporter",
) -> DaveMLModel:
    """The DAVE-ML model of an aerodynamic database (see the module notes for the mapping).

    Parameters
    ----------
    source
        A :class:`~highalpha.database.Database` with a build-up, an :class:`AeroModel`, or a
        bundled database name / database folder.
    check_cases
        Number of static check cases (random points of the envelope) to embed.
    seed, rate_limit
        Random generator seed and the body-rate bound (rad/s) of the check points.
    tolerance
        Check output tolerance, relative to max(1, |value|).
    limit_inputs
        Write the inputs' declared ranges as ``minValue``/``maxValue`` (DAVE-ML limiters).
    creation_date
        ISO date of the file (default: today).
    author
        Author name written in the file header.
    """
    model = _as_model(source)
    database = model.database
    date = creation_date or datetime.date.today().isoformat()
    manifest = database.manifest()  # hashes every file: compute once
    digest = manifest["digest"]
    ids = Identifiers()
    ids.claim(EXPORT_PROVENANCE_ID)
    references = _references(database, ids)
    database_ref = Reference(
        ref_id=ids.claim("highalpha_database"),
        author="highalpha",
        title=f"highalpha aerodynamic database {database.name} version {database.version}",
        date=date,
        accession=f"sha256:{digest}",
        description=database.description or None,
    )

    breakpoint_record = {}
    breakpoints = []
    bp_ids = {}
    for set_name, bp in database.breakpoints.items():
        bp_id = ids.claim(f"{set_name}_bp")
        bp_ids[set_name] = bp_id
        breakpoints.append(
            BreakpointDef(
                bp_id,
                bp.values,
                name=set_name,
                units=unit_to_s119(bp.unit),
                description=f"breakpoints of {bp.variable} ({bp.unit})",
            )
        )
        breakpoint_record[set_name] = {"bpID": bp_id, "variable": bp.variable, "unit": bp.unit}

    tables: dict[str, GriddedTableDef] = {}
    table_record = {}
    for table_name in sorted(database.tables):
        table = database.tables[table_name]
        gt_id = ids.claim(f"{table_name}_table")
        tables[table_name] = GriddedTableDef(
            gt_id=gt_id,
            breakpoint_ids=tuple(bp_ids[a.name] for a in table.axes),
            data=np.ascontiguousarray(table.values).ravel(),
            name=table_name,
            units=unit_to_s119(table.unit),
            description=str(table.provenance.get("description", "")) or None,
            provenance=_table_provenance(table.provenance, references),
        )
        table_record[table_name] = {
            "gtID": gt_id,
            "unit": table.unit,
            "out_of_range": [p.value for p in table.out_of_range],
        }

    builder = GraphBuilder(model, ids, tables, limit_inputs)
    graph = builder.build()
    record = {
        "format": EXPORT_FORMAT,
        "exporter": _exporter_version(),
        "database": {
            "name": database.name,
            "version": database.version,
            "description": database.description,
            "parent": database.parent,
            "history": database.history,
            "digest": digest,
            "files": manifest["files"],
        },
        "buildup": database.buildup,
        "rate_method": model.rate_method,
        "limit_inputs": limit_inputs,
        "breakpoints": breakpoint_record,
        "tables": table_record,
        "variables": builder.record,
    }
    try:
        text = json.dumps(record, sort_keys=False, ensure_ascii=False, allow_nan=True)
    except TypeError as error:
        raise DaveMLExportError(
            f"database {database.name!r}: the build-up or history cannot be written as JSON "
            f"({error})"
        ) from None
    export_provenance = Provenance(
        authors=(Author(author, "highalpha"),),
        creation_date=date,
        document_refs=(database_ref.ref_id, *(r.ref_id for r in references.values())),
        description=(
            f"Exported by highalpha {_exporter_version()} from aerodynamic database "
            f"{database.name} version {database.version} (sha256 {digest}). "
            f"Machine-readable export record ({EXPORT_FORMAT}, JSON): {text}"
        ),
        prov_id=EXPORT_PROVENANCE_ID,
    )
    buildup = database.buildup or {}
    described = [database.description.strip()] if database.description.strip() else []
    for label, key in (("Build-up", "description"), ("Conventions", "conventions")):
        if buildup.get(key):
            described.append(f"{label}: {str(buildup[key]).strip()}")
    described.append(
        f"Kalviste rate decomposition: {model.rate_method}. Outputs: the body-axis totals "
        f"{', '.join(COEFFICIENTS)} and every component as <coefficient>_<component>."
    )
    header = FileHeader(
        name=f"highalpha {database.name} aerodynamic model",
        authors=(Author(author, "highalpha"),),
        creation_date=date,
        version=f"{database.name} version {database.version}",
        description=" ".join(d if d.endswith(".") else d + "." for d in described),
        references=(database_ref, *references.values()),
        provenances=(export_provenance,),
    )
    # Definitions first, then the model is built once to order the variables by dependency and
    # to resolve the check cases' signals.
    draft = DaveMLModel(
        graph.variables,
        header=header,
        breakpoints=breakpoints,
        gridded_tables=tables.values(),
        functions=graph.functions,
        source=f"export of {database.name}",
    )
    ordered = [draft.variables[v] for v in draft.evaluation_order]
    shots = envelope_check_cases(
        model, builder.record, draft.variables, check_cases, seed, tolerance, rate_limit
    )
    return DaveMLModel(
        ordered,
        header=header,
        breakpoints=breakpoints,
        gridded_tables=tables.values(),
        functions=graph.functions,
        check_cases=shots,
        source=f"export of {database.name}",
    )


def _exporter_version() -> str:

    return __version__


def export_database(
    source: Database | AeroModel | str | os.PathLike[str],
    path: str | os.PathLike[str],
    *,
    overwrite: bool = False,
    **options: float | bool | str | None,
) -> Path:
    """Write an aerodynamic database as one DAVE-ML file; returns the path.

    ``options`` are those of :func:`database_to_daveml`. An existing file is refused unless
    ``overwrite``; the file is written to a temporary name and renamed into place.
    """

    target = Path(path)
    if target.exists() and not overwrite:
        raise DaveMLExportError(f"{target}: already exists; refusing to overwrite it")
    if target.is_dir():
        raise DaveMLExportError(f"{target}: is a folder, not a file name")
    model = database_to_daveml(source, **options)
    text = daveml_string(model)
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = target.with_name(f".{target.name}.partial-{os.getpid()}")
    try:
        with open(staging, "w", encoding="utf-8", newline="\n") as handle:
            handle.write(text)
        os.replace(staging, target)
    except BaseException:
        staging.unlink(missing_ok=True)
        raise
    return target
