"""The export record of a file written by :func:`~highalpha.daveml.export.export_database`,
and evaluating such a file like the model it came from."""

from __future__ import annotations

import json
from typing import TypedDict

from numpy.typing import ArrayLike

from highalpha.aero.buildup import COEFFICIENTS
from highalpha.daveml.errors import DaveMLExportError
from highalpha.daveml.model import Array, DaveMLModel
from highalpha.jsonvalue import JsonValue

__all__ = [
    "EXPORT_FORMAT",
    "EXPORT_PROVENANCE_ID",
    "ExportedValues",
    "evaluate_exported",
    "export_record",
]

#: Format label of the machine-readable export record in the file header.
EXPORT_FORMAT = "highalpha-daveml-export/1"
#: provID of the file-level provenance that carries the export record.
EXPORT_PROVENANCE_ID = "highalpha_export"


def export_record(model: DaveMLModel) -> dict[str, JsonValue] | None:
    """The export record of a file written by :func:`export_database`, or None for others.

    Raises
    ------
    DaveMLExportError
        If the file carries the highalpha export provenance but its record is unreadable.
    """
    for provenance in model.header.provenances:
        if provenance.prov_id != EXPORT_PROVENANCE_ID:
            continue
        text = provenance.description or ""
        marker = text.find(EXPORT_FORMAT)
        start = text.find("{", marker) if marker >= 0 else -1
        if start < 0:
            raise DaveMLExportError(
                f"{model.source}: provenance {EXPORT_PROVENANCE_ID!r} has no {EXPORT_FORMAT} record"
            )
        try:
            record = json.loads(text[start:])
        except json.JSONDecodeError as error:
            raise DaveMLExportError(
                f"{model.source}: the {EXPORT_FORMAT} record is not valid JSON ({error.msg} at "
                f"character {error.pos})"
            ) from None
        if not isinstance(record, dict) or record.get("format") != EXPORT_FORMAT:
            raise DaveMLExportError(f"{model.source}: the export record is not {EXPORT_FORMAT}")
        return record
    return None


class ExportedValues(TypedDict):
    """What :func:`evaluate_exported` returns: arrays by coefficient, component and rate."""

    total: dict[str, Array]
    components: dict[str, dict[str, Array]]
    rates: dict[str, Array]


def evaluate_exported(model: DaveMLModel, **inputs: ArrayLike) -> ExportedValues:
    """Evaluate an exported file like :meth:`AeroModel.evaluate`: totals and components.

    Inputs are given by build-up name; returns ``{"total": {CX: ...}, "components": {CX: {name:
    ...}}, "rates": {Omega: ...}}``.
    """
    record = export_record(model)
    if record is None:
        raise DaveMLExportError(f"{model.source}: not a highalpha export (no export record)")
    names = record["variables"]
    unknown = sorted(set(inputs) - set(names["inputs"]))
    if unknown:
        raise DaveMLExportError(f"{model.source}: unknown inputs {unknown}")
    values = model.evaluate({names["inputs"][k]: v for k, v in inputs.items()})
    components: dict[str, dict[str, Array]] = {c: {} for c in COEFFICIENTS}
    for key, var_id in names["components"].items():
        coefficient, name = key.split(".", 1)
        components[coefficient][name] = values[var_id]
    return {
        "total": {c: values[v] for c, v in names["totals"].items()},
        "components": components,
        "rates": {k: values[v] for k, v in names["rates"].items()},
    }
