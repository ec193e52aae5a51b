"""Database edits: reviewable, recorded changes to tables that keep the model continuous.

An edit is data (it reads and writes as JSON, so it can be reviewed before it is applied) and
applying it never changes the database it is given: :func:`apply_edits` returns a new version
whose parent is the old one, with the edit recorded in the version history and in the
provenance of every table it touched (what, why, which flights).

Edits act on table values at breakpoints. Because every table is interpolated multilinearly,
the edited model stays continuous; regional edits ramp in with a smooth (cosine) blend over a
stated width beyond the region's edges, so no step is introduced at the edge either.

Kinds:

``mirror_sideslip``
    Make a table's sideslip dependence the mirror image of the other side over an alpha band.
    Parity ``odd`` (lateral: CY, Cl, Cn) mirrors about the zero-sideslip value,
    ``C(b) = 2 C(0) - C(-b)`` (the offset at zero sideslip is kept); ``odd_zero`` mirrors about
    zero together with that offset, ``C(b) = -C(-b)`` and ``C(0) = 0`` (a table whose
    zero-sideslip value is an asymmetry of its own); ``even`` (longitudinal) ``C(b) = C(-b)``.
``add`` / ``scale`` / ``replace``
    Add ``value``, multiply by ``value``, or set to ``value`` inside a region of any of the
    table's variables (``{"alpha": [22.5, 50]}``), blended at the edges.
``replace_table``
    New values for the whole table on the same breakpoints.
``add_table``
    Add an array of the table's shape (a fitted correction, zero where flights did not
    determine the cell); ``cells`` lists every changed cell with its correction, its sigma and
    its information, and goes into the table's provenance.

:func:`describe_edit` turns a recorded edit into one line (a fitted edit as its number of cells
changed, largest change and where, and flights, not cell by cell).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from highalpha.database.database import Database, next_version
from highalpha.database.files import DatabaseError
from highalpha.jsonvalue import JsonValue
from highalpha.safeyaml import brief
from highalpha.tables import Table

KINDS = ("mirror_sideslip", "add", "scale", "replace", "replace_table", "add_table")
PARITIES = ("odd", "odd_zero", "even")


class EditError(ValueError):
    """An edit cannot be applied: unknown table or variable, empty region, bad parameters."""


@dataclass(frozen=True)
class Edit:
    """One change to one table.

    Attributes
    ----------
    kind
        One of :data:`KINDS`.
    table
        Name of the table edited.
    region
        Variable -> (low, high) range; for ``mirror_sideslip`` the alpha band and the side
        (``{"alpha": [35, 37.5], "beta": [-30, 0]}`` mirrors the negative side from the positive).
    value
        Amount added, factor, or value set (``add``, ``scale``, ``replace``); for
        ``replace_table`` the nested list of new values.
    blend
        Variable -> width of the cosine ramp outside the region (same units as the variable).
    parity
        ``"odd"``, ``"odd_zero"`` or ``"even"`` for ``mirror_sideslip``.
    reason, flights
        Why, and the flights (test points) that showed it.
    cells
        For a fitted ``add_table``: every changed cell, ``{"at": {variable: breakpoint},
        "correction": ..., "sigma": ..., "information_slices": ...}``.
    """

    kind: str
    table: str
    region: dict[str, tuple[float, float]] = field(default_factory=dict)
    value: ArrayLike | None = None
    blend: dict[str, float] = field(default_factory=dict)
    parity: str = "odd"
    reason: str = ""
    flights: tuple[str, ...] = ()
    cells: tuple[dict[str, JsonValue], ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise EditError(f"unknown edit kind {self.kind!r} (use {', '.join(KINDS)})")
        if self.kind in ("add", "scale", "replace") and not _finite_number(self.value):
            raise EditError(
                f"edit {self.kind} of {brief(self.table)}: value must be a finite number, "
                f"got {brief(self.value)}"
            )
        if self.kind in ("replace_table", "add_table") and not _finite_array(self.value):
            raise EditError(
                f"edit {self.kind} of {brief(self.table)}: value must be a nested list of "
                "finite numbers"
            )
        if self.kind == "mirror_sideslip" and self.parity not in PARITIES:
            raise EditError(f"edit of {self.table!r}: parity must be one of {', '.join(PARITIES)}")
        for variable, bounds in self.region.items():
            if len(bounds) != 2 or not all(map(math.isfinite, bounds)) or bounds[0] > bounds[1]:
                raise EditError(f"edit of {self.table!r}: region {variable} must be [low, high]")

    def to_dict(self) -> dict[str, JsonValue]:
        """Plain-JSON form."""
        document = asdict(self)
        document["region"] = {k: list(v) for k, v in self.region.items()}
        document["flights"] = list(self.flights)
        document["cells"] = [dict(c) for c in self.cells]
        return {k: v for k, v in document.items() if v not in (None, {}, [], "")}

    @classmethod
    def from_dict(cls, document: Mapping[str, JsonValue]) -> Edit:
        """From the JSON form; a clear error for unknown or missing fields."""
        if not isinstance(document, Mapping):
            raise EditError(f"edit: each edit is a JSON object, got {brief(document)}")
        known = set(cls.__dataclass_fields__)
        unknown = set(map(str, document)) - known
        if unknown:
            raise EditError(f"edit: unknown field {brief(sorted(unknown))}")
        for needed in ("kind", "table"):
            if needed not in document:
                raise EditError(f"edit: missing field {needed!r}")
            if not isinstance(document[needed], str):
                raise EditError(f"edit: {needed!r} must be a string, got {brief(document[needed])}")
        values = dict(document)
        where = f"edit {brief(values['kind'])} of {brief(values['table'])}"
        region = values.get("region", {})
        if not isinstance(region, Mapping) or not all(
            isinstance(v, list | tuple) and len(v) == 2 and all(map(_finite_number, v))
            for v in region.values()
        ):
            raise EditError(f"{where}: region must map variables to [low, high] numbers")
        values["region"] = {str(k): (float(v[0]), float(v[1])) for k, v in region.items()}
        blend = values.get("blend", {})
        if not isinstance(blend, Mapping) or not all(map(_finite_number, blend.values())):
            raise EditError(f"{where}: blend must map variables to finite widths")
        values["blend"] = {str(k): float(v) for k, v in blend.items()}
        flights = values.get("flights", ())
        if not isinstance(flights, list | tuple) or not all(isinstance(f, str) for f in flights):
            raise EditError(f"{where}: flights must be a list of strings")
        values["flights"] = tuple(flights)
        for text in ("parity", "reason"):
            if text in values and not isinstance(values[text], str):
                raise EditError(f"{where}: {text} must be a string")
        cells = values.get("cells", ())
        if not isinstance(cells, list | tuple) or not all(isinstance(c, Mapping) for c in cells):
            raise EditError(f"{where}: cells must be a list of {{at, correction, ...}} entries")
        values["cells"] = tuple(dict(c) for c in cells)
        return cls(**values)


def save_edits(edits: Sequence[Edit], path: str | Path) -> Path:
    """Write edits to a JSON file (refuses to overwrite)."""
    target = Path(path)
    if target.exists():
        raise EditError(f"{target}: already exists")
    target.write_text(json.dumps([e.to_dict() for e in edits], indent=2) + "\n", encoding="utf-8")
    return target


def load_edits(path: str | Path) -> list[Edit]:
    """Read edits written by :func:`save_edits` (or by a fit)."""
    try:
        document = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as error:
        raise EditError(f"{path}: cannot read edits ({str(error)[:200]})") from None
    if isinstance(document, dict):
        document = document.get("edits", [document])
    if not isinstance(document, list):
        raise EditError(f"{path}: an edit file is a JSON list of edits (or {{'edits': [...]}})")
    return [Edit.from_dict(entry) for entry in document]


def _finite_number(value: object) -> bool:
    """A real, finite number (``true``/``false`` are not numbers)."""
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _finite_array(value: object) -> bool:
    """A nested list (or array) of finite numbers, no booleans."""
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "iuf" and bool(np.isfinite(value).all())
    if isinstance(value, list | tuple):
        return len(value) > 0 and all(_finite_array(v) for v in value)
    return _finite_number(value)


def _ramp(x: np.ndarray, low: float, high: float, width: float) -> np.ndarray:
    """1 inside [low, high], cosine down to 0 at ``width`` outside, 0 beyond."""
    distance = np.maximum(low - x, 0.0) + np.maximum(x - high, 0.0)
    if width <= 0:
        return (distance == 0).astype(float)
    ramp = np.clip(1.0 - distance / width, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * ramp)


def region_weights(table: Table, region: Mapping, blend: Mapping) -> np.ndarray:
    """Weight (0..1) of every cell of ``table`` for a region with blended edges."""
    weights = np.ones(table.shape)
    for variable in set(region) | set(blend):
        if variable not in table.variables:
            raise EditError(
                f"table {table.name!r} has no variable {variable!r} "
                f"(its axes are {table.variables})"
            )
    for axis, bp in enumerate(table.axes):
        if bp.variable not in region:
            continue
        low, high = region[bp.variable]
        w = _ramp(bp.values, low, high, float(blend.get(bp.variable, 0.0)))
        shape = [1] * table.ndim
        shape[axis] = -1
        weights = weights * w.reshape(shape)
    return weights


def _mirror(table: Table, edit: Edit) -> np.ndarray:
    if "beta" not in table.variables:
        raise EditError(f"table {table.name!r} has no beta axis to mirror")
    axis = table.variables.index("beta")
    beta = table.axes[axis].values
    if not np.allclose(beta, -beta[::-1]):
        raise EditError(f"table {table.name!r}: beta breakpoints are not symmetric about 0")
    side = edit.region.get("beta")
    if side is None:
        raise EditError("mirror_sideslip needs region beta: [-30, 0] or [0, 30] (side to replace)")
    values = np.moveaxis(table.values, axis, -1)
    flipped = values[..., ::-1]
    centre = np.flatnonzero(beta == 0.0)[0]
    zero = values[..., centre][..., None]
    if edit.parity == "odd":
        mirrored = 2.0 * zero - flipped
    elif edit.parity == "odd_zero":
        mirrored = -flipped
    else:
        mirrored = flipped
    region = {k: v for k, v in edit.region.items() if k != "beta"}
    weights = np.moveaxis(region_weights(table, region, edit.blend), axis, -1)
    on_side = ((beta >= side[0]) & (beta <= side[1])).astype(float)
    if edit.parity == "odd_zero":
        on_side[centre] = 1.0  # the zero-sideslip offset goes too: -C(-0) = -C(0) means C(0) = 0
        mirrored[..., centre] = 0.0
    weights = weights * on_side
    new = values + weights * (mirrored - values)
    return np.moveaxis(new, -1, axis)


def edited_values(table: Table, edit: Edit) -> np.ndarray:
    """The new values of ``table`` under ``edit`` (the table itself is unchanged)."""
    if edit.kind in ("replace_table", "add_table"):
        try:
            values = np.asarray(edit.value, dtype=float)
        except (ValueError, TypeError):
            raise EditError(
                f"{edit.kind} {table.name!r}: values are not a rectangular array of numbers"
            ) from None
        if values.shape != table.shape:
            raise EditError(
                f"{edit.kind} {table.name!r}: values have shape {values.shape}, the table "
                f"{table.shape}"
            )
        return values if edit.kind == "replace_table" else table.values + values
    if edit.kind == "mirror_sideslip":
        return _mirror(table, edit)
    weights = region_weights(table, edit.region, edit.blend)
    if not np.any(weights > 0):
        raise EditError(f"edit {edit.kind} of {table.name!r}: the region contains no breakpoint")
    old = table.values
    if edit.kind == "add":
        return old + weights * float(edit.value)
    if edit.kind == "scale":
        return old * (1.0 + weights * (float(edit.value) - 1.0))
    return old + weights * (float(edit.value) - old)


def apply_edits(
    database: Database,
    edits: Iterable[Edit],
    description: str,
    version: str | None = None,
) -> Database:
    """A new version of ``database`` with ``edits`` applied in order and recorded."""
    edits = list(edits)
    if not edits:
        raise EditError("no edits to apply")
    tables = dict(database.tables)
    new_version = version or next_version(database.version)
    for edit in edits:
        if edit.table not in tables:
            raise EditError(f"database {database.name!r} has no table {edit.table!r}")
        table = tables[edit.table]
        values = edited_values(table, edit)
        record = _record(edit)
        changed = np.abs(values - table.values)
        record |= {
            "version": new_version,
            "max_change": float(changed.max()),
            "cells_changed": int(np.count_nonzero(changed)),
        }
        provenance = dict(table.provenance)
        provenance["edits"] = [*provenance.get("edits", []), record]
        method = provenance.get("method", "")
        if "flight-updated" not in method:
            provenance["method"] = f"{method}, flight-updated" if method else "flight-updated"
        tables[edit.table] = table.replace(values=values, provenance=provenance)
    # the history keeps each edit as its provenance record (values of a whole table are in
    # the table file, not repeated in the manifest)
    history_edits = [_record(edit) for edit in edits]
    try:
        return database.derive(description, version=new_version, tables=tables, edits=history_edits)
    except DatabaseError as error:
        raise EditError(str(error)) from None


def _record(edit: Edit) -> dict[str, JsonValue]:
    """The edit as recorded in provenance and history (a replaced table's values omitted; a
    fitted correction's values summarised, its changed cells kept)."""
    entry = edit.to_dict()
    if edit.kind in ("replace_table", "add_table"):
        values = np.asarray(edit.value, dtype=float)  # checked by edited_values before
        entry["value"] = (
            "new values on the same breakpoints"
            if edit.kind == "replace_table"
            else f"cell corrections, max |change| {np.max(np.abs(values)):.4g}"
        )
    return entry


def _where(at: Mapping[str, float]) -> str:
    return ", ".join(f"{k} {v:g}" for k, v in at.items())


def describe_edit(entry: Mapping[str, JsonValue]) -> str:
    """One line for a recorded edit (history or provenance entry, or :meth:`Edit.to_dict`).

    A fitted correction reads as its cells changed, the largest change and where, and the
    flights, never cell by cell.
    """
    kind, table = entry.get("kind", "?"), entry.get("table", "?")
    flights = list(entry.get("flights", []))
    if flights:
        shown = ", ".join(flights[:4]) + (
            f" and {len(flights) - 4} more" if len(flights) > 4 else ""
        )
        flight_text = f"; flights {shown}"
    else:
        flight_text = ""
    reason = f" ({entry['reason']})" if entry.get("reason") else ""
    region = ", ".join(f"{k} {lo:g}..{hi:g}" for k, (lo, hi) in entry.get("region", {}).items())
    if kind == "add_table":
        cells = list(entry.get("cells", []))
        if cells:
            largest = max(cells, key=lambda c: abs(c["correction"]))
            sigma = largest.get("sigma")
            size = f"{largest['correction']:+.4g}" + (f" (sigma {sigma:.2g})" if sigma else "")
            text = (
                f"fitted correction of {table}: {len(cells)} cells changed, largest {size} at "
                f"{_where(largest['at'])}"
            )
        else:
            text = f"correction added to {table}: {entry.get('value', '')}"
    elif kind == "replace_table":
        text = f"{table} replaced on the same breakpoints"
    elif kind == "mirror_sideslip":
        about = {
            "odd": "about its zero-sideslip value",
            "odd_zero": "about zero, with its zero-sideslip offset",
            "even": "(even)",
        }.get(entry.get("parity", "odd"), "")
        text = f"{table} mirrored in sideslip {about} over {region}"
    else:
        text = f"{kind} {entry.get('value')} to {table} over {region or 'the whole table'}"
    return text + reason + flight_text


@dataclass(frozen=True)
class TableChange:
    """How one table differs between two databases.

    ``largest_at`` is the breakpoint of the largest change; ``flights`` the flights of the
    edits recorded in the newer table's provenance since the older version.
    """

    table: str
    status: str  # "changed", "added", "removed", "breakpoints changed"
    cells: int = 0
    ranges: dict[str, tuple[float, float]] = field(default_factory=dict)
    max_abs_change: float = 0.0
    mean_change: float = 0.0
    largest_at: dict[str, float] = field(default_factory=dict)
    largest_change: float = 0.0
    flights: tuple[str, ...] = ()


def diff_databases(a: Database, b: Database) -> list[TableChange]:
    """Every table that differs between ``a`` and ``b``, with the changed cells' extent."""
    changes = []
    for name in sorted(set(a.tables) | set(b.tables)):
        if name not in b.tables:
            changes.append(TableChange(name, "removed"))
            continue
        if name not in a.tables:
            changes.append(TableChange(name, "added"))
            continue
        old, new = a.tables[name], b.tables[name]
        if old.axes != new.axes:
            changes.append(TableChange(name, "breakpoints changed"))
            continue
        delta = new.values - old.values
        changed = delta != 0
        if not changed.any():
            continue
        where = np.nonzero(changed)
        ranges = {
            axis.variable: (float(axis.values[idx].min()), float(axis.values[idx].max()))
            for axis, idx in zip(new.axes, where, strict=True)
        }
        largest = np.unravel_index(int(np.argmax(np.abs(delta))), delta.shape)
        known = len(old.provenance.get("edits", []))
        flights = []
        for record in new.provenance.get("edits", [])[known:]:
            flights += [f for f in record.get("flights", []) if f not in flights]
        changes.append(
            TableChange(
                name,
                "changed",
                cells=int(changed.sum()),
                ranges=ranges,
                max_abs_change=float(np.abs(delta).max()),
                mean_change=float(delta[changed].mean()),
                largest_at={
                    axis.variable: float(axis.values[i])
                    for axis, i in zip(new.axes, largest, strict=True)
                },
                largest_change=float(delta[largest]),
                flights=tuple(flights),
            )
        )
    return changes
