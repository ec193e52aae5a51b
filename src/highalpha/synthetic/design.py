"""Flight-test design: which manoeuvre tells most about a table's cells (Fisher information).

For a model linear in a table's cells (``r = A delta + e``, :mod:`highalpha.update.fit`), the
information a test point gives on the cells is ``H = A^T W A`` with ``A`` the model's
sensitivities along the states the point flies and ``W`` the extraction's noise; with coloured
residuals the Cramer-Rao bound of the cells is ``H^-1 M H^-1`` with Morelli and Klein's middle
term ``M`` (:mod:`highalpha.correlation.colour`). Both need the flown states and the noise of
the extraction at the default instrumentation: a :class:`DesignRecord` holds them for one
manoeuvre, flown with the model (the design's prior knowledge), recorded with the default
:class:`~highalpha.synthetic.sensors.SensorSuite` and extracted; the noise's autocorrelation
comes from the extraction minus the flown truth (that flight's model is its truth). The bundled
set for the ``f16`` model (``highalpha/data/design/f16``) holds every library manoeuvre;
:func:`design_data` flies those missing or changed since.

What the design reports:

- the **detectability** of an error of a table in an alpha band: the error ``eps`` (default
  10 %) of every cell of the table with alpha in ``[a0, a1)`` gives the signal ``u_i`` (whitened)
  in the coefficient; its least-squares amplitude has the bound
  ``sigma_a^2 = u^T C u / (u^T u)^2`` and ``z = 1 / sigma_a`` is how many sigma the error
  stands out (3: detectable);
- per cell, its information and Cramer-Rao bound in each manoeuvre;
- for components the flights cannot tell apart (an ambiguous group of the attribution), the
  manoeuvre whose sensitivities separate them best: the largest smallest eigenvalue of the
  group's Fisher matrix, each component's column scaled to a 10 % change of its table (the
  sigma of the worst-determined combination of 10 % errors).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from highalpha.aero import COEFFICIENTS, AeroModel
from highalpha.correlation.attribution import sensitivity_model
from highalpha.correlation.colour import (
    Autocorrelation,
    coloured_middle,
    lag_weights,
    scalar_variance,
)
from highalpha.correlation.findings import Finding
from highalpha.database import Database, load_database
from highalpha.identification import extract_coefficients
from highalpha.jsonvalue import JsonValue
from highalpha.synthetic.manoeuvres import MANOEUVRES, Manoeuvre, fly_manoeuvre, vehicle_for
from highalpha.synthetic.sensors import SensorSuite, record_flight
from highalpha.synthetic.truth import truth_frame

__all__ = [
    "DESIGN_FORMAT",
    "PRACTICAL_REPEATS",
    "DesignError",
    "DesignRecord",
    "annotate_findings",
    "band_cells",
    "band_information",
    "cell_bounds",
    "combined_detectability",
    "design_data",
    "design_table",
    "flight_plan",
    "fly_design_record",
    "repeats_needed",
    "separating_manoeuvre",
    "update_design_data",
    "write_design_data",
]

DESIGN_FORMAT = "highalpha-design/1"
#: 10-degree alpha bands of the design reports.
BANDS = tuple((float(a), float(a) + 10.0) for a in range(0, 60, 10))
#: Lags of the noise autocorrelation kept per record (1 s at 50 Hz).
LAGS = 50
DETECTABLE = 3.0
#: Repeats of one point a proposal offers: a campaign flies a point a few times over (for
#: repeatability and noise); needing more, the point is the wrong one for the band.
PRACTICAL_REPEATS = 10


class DesignError(ValueError):
    """A design cannot be made: unknown table, no design data, bad band."""


_NUMBER = re.compile(r"-?\d+\.\d*(?:[eE][-+]?\d+)?")


def _manoeuvre_hash(item: Manoeuvre) -> str:
    """Digest of what defines a manoeuvre's flight (its description).

    Numbers count to 6 significant digits: optimised multisine phases differ in their last
    digits between numerical libraries' versions, and such a difference changes no flight.
    """
    text = json.dumps(item.describe(), sort_keys=True, default=str)
    text = _NUMBER.sub(lambda m: f"{float(m.group()):.6g}", text)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass
class DesignRecord:
    """One manoeuvre as the design sees it: slices (model inputs, stated sigma per
    coefficient) and the noise autocorrelation per coefficient (whitened lags)."""

    name: str
    slices: pd.DataFrame
    noise: dict[str, np.ndarray]  # coefficient -> autocovariance of sigma-whitened noise
    dt: float
    digest: str = ""

    def autocorrelation(self, coefficient: str) -> Autocorrelation:
        """The noise autocorrelation of a coefficient (windowed as in the fit)."""
        rho = np.asarray(self.noise[coefficient], float)
        samples = len(self.slices)
        return Autocorrelation(rho, lag_weights(rho, samples), samples, self.dt)


def fly_design_record(
    item: Manoeuvre | str, model: AeroModel, seed: int = 7, dt: float = 0.01
) -> DesignRecord | None:
    """Fly a manoeuvre with ``model``, record it with the default sensors and extract it.

    None when the flight does not complete (the manoeuvre departs with this model).
    """
    item = MANOEUVRES[item] if isinstance(item, str) else item
    vehicle = vehicle_for(item, model)
    flown = fly_manoeuvre(item, vehicle=vehicle, dt=dt, keep_components=False)
    if not flown.completed:
        return None
    record = record_flight(flown.history, SensorSuite(seed=seed), aircraft=vehicle.aircraft)
    extraction = extract_coefficients(record)
    time = np.asarray(extraction.time, float)
    window = (time >= item.analysis_window[0]) & (time <= item.analysis_window[1])
    valid = np.asarray(extraction.valid, bool) & window
    truth = truth_frame(flown, time, vehicle.aircraft)
    state = extraction.state
    columns: dict[str, NDArray[np.float64]] = {"time": time}
    for name in model.inputs:
        if hasattr(state, name):
            columns[name] = np.asarray(getattr(state, name), float)
    noise = {}
    for c in COEFFICIENTS:
        sigma = np.asarray(extraction.uncertainty[c], float)
        columns[f"sigma.{c}"] = sigma
        whitened = (np.asarray(extraction.coefficients[c], float) - truth[c].to_numpy()) / sigma
        whitened = np.where(valid & np.isfinite(whitened), whitened, np.nan)
        noise[c] = _autocovariance(whitened, LAGS)
    frame = pd.DataFrame(columns)[valid].reset_index(drop=True)
    steps = np.diff(time)
    return DesignRecord(item.name, frame, noise, float(np.median(steps)), _manoeuvre_hash(item))


def _autocovariance(values: np.ndarray, lags: int) -> np.ndarray:
    ok = np.isfinite(values)
    x = np.where(ok, values, 0.0)
    out = np.zeros(lags + 1)
    for k in range(lags + 1):
        pairs = ok[: x.size - k] & ok[k:]
        if pairs.any():
            out[k] = float(np.sum((x[: x.size - k] * x[k:])[pairs]) / pairs.sum())
    return out


def _bundled_folder(name: str) -> Path:
    return Path(str(resources.files("highalpha") / "data" / "design")) / name


def write_design_data(
    folder: str | os.PathLike[str],
    database: str | Database = "f16",
    names: Sequence[str] | None = None,
) -> list[str]:
    """Fly every library manoeuvre (or ``names``) with ``database`` and write the design set.

    Writes ``slices.parquet`` (every record's slices, a ``manoeuvre`` column) and
    ``design.json`` (format, database identity, per manoeuvre its digest, sample interval and
    noise autocovariances). Returns the manoeuvres that did not complete.
    """
    database = database if isinstance(database, Database) else load_database(database)
    model = AeroModel(database)
    records, failed = [], []
    for name in names or list(MANOEUVRES):
        record = fly_design_record(name, model)
        if record is None:
            failed.append(name)
        else:
            records.append(record)
    _write(Path(folder), database, records)
    return failed


def update_design_data(
    folder: str | os.PathLike[str] | None = None,
    database: str | Database = "f16",
    names: Sequence[str] | None = None,
) -> list[str]:
    """Bring a design set (default: the bundled one of ``database``) up to the library.

    Its records whose database and manoeuvre digests match are kept, the other library
    manoeuvres (or ``names``) are flown, and the set is written again with those
    (:func:`write_design_data`'s files). Returns the manoeuvres that did not complete.
    """
    database = database if isinstance(database, Database) else load_database(database)
    target = Path(folder) if folder else _bundled_folder(database.name)
    try:
        kept = design_data(database, fly_missing=False, folder=target)
    except DesignError:  # no set there yet, or none of its records matches
        kept = {}
    model = AeroModel(database)
    records, failed = [], []
    for name in names or list(MANOEUVRES):
        record = kept.get(name) or fly_design_record(name, model)
        if record is None:
            failed.append(name)
        else:
            records.append(record)
    _write(target, database, records)
    return failed


def _write(folder: Path, database: Database, records: Sequence[DesignRecord]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    frames = [r.slices.assign(manoeuvre=r.name) for r in records]
    table = pd.concat(frames, ignore_index=True)
    numeric = [c for c in table.columns if c not in ("manoeuvre", "time")]
    table[numeric] = table[numeric].astype(np.float32)
    table.to_parquet(folder / "slices.parquet", compression="zstd", index=False)
    document = {
        "format": DESIGN_FORMAT,
        "database": {"name": database.name, "version": database.version, "digest": database.digest},
        "sensors": "default SensorSuite, seed 7",
        "records": {
            r.name: {
                "digest": r.digest,
                "dt": r.dt,
                "noise": {c: [round(float(v), 6) for v in r.noise[c]] for c in COEFFICIENTS},
            }
            for r in records
        },
    }
    (folder / "design.json").write_text(json.dumps(document, indent=1) + "\n", encoding="utf-8")


def _read(folder: Path) -> tuple[dict[str, JsonValue], dict[str, DesignRecord]]:
    document = json.loads((folder / "design.json").read_text(encoding="utf-8"))
    if document.get("format") != DESIGN_FORMAT:
        raise DesignError(f"{folder}: not a {DESIGN_FORMAT} design set")
    table = pd.read_parquet(folder / "slices.parquet")
    records = {}
    for name, group in table.groupby("manoeuvre", sort=False):
        meta = document["records"][name]
        slices = group.drop(columns="manoeuvre").astype(np.float64).reset_index(drop=True)
        noise = {c: np.asarray(v, float) for c, v in meta["noise"].items()}
        records[str(name)] = DesignRecord(str(name), slices, noise, meta["dt"], meta["digest"])
    return document, records


def design_data(
    database: str | Database = "f16",
    names: Iterable[str] | None = None,
    fly_missing: bool = True,
    folder: str | os.PathLike[str] | None = None,
) -> dict[str, DesignRecord]:
    """Design records of the library manoeuvres (or ``names``) for ``database``.

    The bundled set of the ``f16`` model (or ``folder``) is used where its database and
    manoeuvre digests match; the others are flown (``fly_missing``) or left out.
    """
    database = database if isinstance(database, Database) else load_database(database)
    wanted = list(names) if names is not None else list(MANOEUVRES)
    unknown = [n for n in wanted if n not in MANOEUVRES]
    if unknown:
        raise DesignError(f"unknown manoeuvre {unknown[0]!r}")
    source = Path(folder) if folder else _bundled_folder(database.name)
    stored: dict[str, DesignRecord] = {}
    if (source / "design.json").is_file():
        document, records = _read(source)
        if document["database"]["digest"] == database.digest:
            stored = {
                n: r
                for n, r in records.items()
                if n in MANOEUVRES and r.digest == _manoeuvre_hash(MANOEUVRES[n])
            }
    out = {}
    model = AeroModel(database) if fly_missing else None
    for name in wanted:
        if name in stored:
            out[name] = stored[name]
        elif model is not None:
            record = fly_design_record(name, model)
            if record is not None:
                out[name] = record
    if not out:
        raise DesignError(f"no design records for {database.name} v{database.version}")
    return out


# --------------------------------------------------------------------------- information
def _component_rows(model: AeroModel, table: str, slices: pd.DataFrame):
    """Design values ``a`` (n, m), their cell indices and the coefficient, for every
    component using ``table``; for a table used only inside a factor (``eta_dh``), None."""
    specs = [c for c in model.compiled.components if c.table == table]
    if not specs:
        return None
    inputs = {k: slices[k].to_numpy() for k in model.inputs if k in slices}
    variables = model.variables(**inputs)
    values, indices = [], []
    for spec in specs:
        terms = model.component_terms(spec.key, variables)
        index, weights = model.database.tables[table].corner_weights(*terms["args"])
        values.append(weights * np.broadcast_to(terms["factor"], (len(slices),))[:, None])
        indices.append(index)
    return np.concatenate(indices, axis=1), np.concatenate(values, axis=1), specs[0].coefficient


def _users(model: AeroModel, table: str) -> str:
    """The coefficient a table feeds (through a component or a factor)."""
    for spec in model.compiled.components:
        if spec.table == table or (spec.factor and f"{table}(" in spec.factor):
            return spec.coefficient
    raise DesignError(f"table {table!r} feeds no coefficient of {model.name}")


def band_cells(model: AeroModel, table: str, band: tuple[float, float] | None) -> np.ndarray:
    """Cells of ``table`` with alpha in ``[a0, a1)`` (every cell without an alpha axis)."""
    t = model.database.tables[table]
    mask = np.ones(t.shape, dtype=bool)
    if band is not None and "alpha" in t.variables:
        axis = t.variables.index("alpha")
        alpha = t.axes[axis].values
        inside = (alpha >= band[0]) & (alpha < band[1])
        shape = [1] * t.ndim
        shape[axis] = -1
        mask &= inside.reshape(shape)
    return mask


def _factor_model(
    model: AeroModel, table: str, band: tuple[float, float] | None, error: float
) -> AeroModel:
    """The model with a table used inside a factor (``eta_dh``) changed by ``error``."""
    values = model.database.tables[table].values
    cells = band_cells(model, table, band)
    scaled = model.database.tables[table].replace(values=values * (1.0 + error * cells))
    return model.configure({table: scaled}, f"{table} +{error:g}")


def band_signal(
    model: AeroModel,
    record: DesignRecord,
    table: str,
    band: tuple[float, float] | None,
    error: float = 0.1,
    changed: AeroModel | None = None,
) -> tuple[np.ndarray, str]:
    """The whitened signal of an ``error`` (fraction) of the table's cells in ``band``.

    A table used only inside a factor needs ``changed`` (:func:`_factor_model`).
    """
    rows = _component_rows(model, table, record.slices)
    if rows is not None:
        index, value, coefficient = rows
        values = model.database.tables[table].values
        change = (error * values * band_cells(model, table, band)).ravel()
        signal = (value * change[index]).sum(axis=1)
    else:
        coefficient = _users(model, table)
        changed = changed or _factor_model(model, table, band, error)
        inputs = {k: record.slices[k].to_numpy() for k in model.inputs if k in record.slices}
        base = model.evaluate(keep="totals", **inputs).total[coefficient]
        signal = changed.evaluate(keep="totals", **inputs).total[coefficient] - base
        if band is not None and "alpha" not in model.database.tables[table].variables:
            alpha = record.slices["alpha"].to_numpy()
            signal = np.where((alpha >= band[0]) & (alpha < band[1]), signal, 0.0)
    sigma = record.slices[f"sigma.{coefficient}"].to_numpy()
    return np.where(sigma > 0, signal / sigma, 0.0), coefficient


def band_information(
    model: AeroModel,
    records: Mapping[str, DesignRecord],
    table: str,
    band: tuple[float, float] | None,
    error: float = 0.1,
) -> dict[str, tuple[float, float]]:
    """Manoeuvre -> information ``u'u`` and coloured middle ``u'Cu`` of an ``error`` of the
    table in ``band`` (the whitened signal ``u``; :func:`scalar_variance`).

    A manoeuvre's detectability is ``u'u / sqrt(u'Cu)``; records flown with independent noise
    add both terms, so a set of manoeuvres stands out by ``sum u'u / sqrt(sum u'Cu)``.
    """
    if table not in model.database.tables:
        raise DesignError(f"model {model.name} has no table {table!r}")
    users = [c for c in model.compiled.components if c.table == table]
    changed = None if users else _factor_model(model, table, band, error)
    out = {}
    for name, record in records.items():
        u, coefficient = band_signal(model, record, table, band, error, changed)
        out[name] = scalar_variance([u], record.autocorrelation(coefficient))
    return out


def combined_detectability(terms: Sequence[tuple[float, float]]) -> float:
    """Detectability of records flown with independent noise, from their
    :func:`band_information` terms: ``sum u'u / sqrt(sum u'Cu)``."""
    information = sum(term[0] for term in terms)
    middle = sum(term[1] for term in terms)
    return float(information / np.sqrt(middle)) if middle > 0 else 0.0


def repeats_needed(detectability: float, target: float = DETECTABLE) -> int | None:
    """Flights of one manoeuvre, each with its own noise, that reach ``target`` sigma.

    The information and the coloured middle both grow with the number of repeats ``n``, so
    the detectability grows as ``sqrt(n)``: ``n = ceil((target / z)^2)``. None for ``z = 0``.
    """
    if detectability <= 0.0:
        return None
    return max(1, math.ceil((target / detectability) ** 2 - 1e-9))


def flight_plan(
    terms: Mapping[str, tuple[float, float]], target: float = DETECTABLE
) -> tuple[list[str], float]:
    """The fewest library manoeuvres (each flown once) found to reach ``target`` sigma together.

    Greedy: each step adds the manoeuvre that raises the combined detectability most, and the
    plan stops at ``target``; without reaching it, every manoeuvre that adds something. Returns
    the manoeuvres in the order added and their combined detectability.
    """
    left = {name: term for name, term in terms.items() if term[0] > 0.0}
    plan: list[str] = []
    information = middle = 0.0
    z = 0.0
    while left and z < target:
        gains = {n: combined_detectability([(information, middle), left[n]]) for n in sorted(left)}
        name = max(gains, key=gains.__getitem__)
        if gains[name] <= z:
            break
        plan.append(name)
        added = left.pop(name)
        information += added[0]
        middle += added[1]
        z = gains[name]
    return plan, z


def cell_bounds(
    model: AeroModel, record: DesignRecord, table: str
) -> tuple[np.ndarray, np.ndarray]:
    """Per cell of ``table``: information (slices' worth at the median sigma) and the
    coloured Cramer-Rao bound of its correction (inf where untouched): that of the cells
    estimated together, and at least that of the cell estimated alone."""

    rows = _component_rows(model, table, record.slices)
    shape = model.database.tables[table].shape
    if rows is None:
        return np.zeros(shape), np.full(shape, np.inf)
    index, value, coefficient = rows
    sigma = record.slices[f"sigma.{coefficient}"].to_numpy()
    z = np.where(sigma[:, None] > 0, value / sigma[:, None], 0.0)
    size = int(np.prod(shape))
    information = np.zeros(size)
    np.add.at(information, index.ravel(), (z * z).ravel())
    touched = information > 1e-12 * max(float(information.max()), 1e-300)
    bound = np.full(size, np.inf)
    if touched.any():
        unknown = np.full(size, -1)
        unknown[touched] = np.arange(int(touched.sum()))
        compact = np.where(z != 0, unknown[index], -1)
        p = int(touched.sum())
        hessian = np.zeros((p, p))
        for a in range(compact.shape[1]):
            for b in range(compact.shape[1]):
                use = (compact[:, a] >= 0) & (compact[:, b] >= 0)
                np.add.at(hessian, (compact[use, a], compact[use, b]), z[use, a] * z[use, b])
        median = float(np.median(sigma[sigma > 0])) if (sigma > 0).any() else 1.0
        inverse = np.linalg.inv(hessian + 1e-2 / median**2 * np.eye(p))
        middle = coloured_middle([(compact, z)], p, record.autocorrelation(coefficient))
        joint = np.sqrt(np.clip(np.diag(inverse @ middle @ inverse), 0.0, None))
        # Where the regulariser outweighs a cell's information the sandwich shrinks with it
        # (the estimate is held near zero, not determined): no cell is bounded better than it
        # would be alone, without the regulariser, sqrt(M_ii) / H_ii.
        diagonal = np.diag(hessian)
        alone = np.sqrt(np.clip(np.diag(middle), 0.0, None)) / diagonal
        bound[touched] = np.maximum(joint, alone)
        scale = median**2
    else:
        scale = 1.0
    return (information * scale).reshape(shape), bound.reshape(shape)


def design_table(
    model: AeroModel,
    records: Mapping[str, DesignRecord],
    table: str,
    alpha: tuple[float, float] | None = None,
    error: float = 0.1,
) -> dict[str, JsonValue]:
    """Rank manoeuvres by what they tell about ``table`` (in ``alpha``, default each 10-deg band
    from 0 to 60) and propose flight conditions where none does.

    Returns ``{"table", "coefficient", "bands": [{"alpha", "applies", "best",
    "detectability", "detectable", "repeats", "plan": {"manoeuvres", "detectability",
    "detectable"}, "library_detectability", "ranking": [{"manoeuvre", "detectability",
    "cells_seen", "cells_resolved", "information_slices"}, ...]}], "proposals": [...]}``: the
    detectability is for an ``error`` (fraction) of the table's cells in the band (``applies``
    is False where the table is zero there); ``repeats`` is how many flights of the best
    manoeuvre reach 3 sigma (:func:`repeats_needed`), ``plan`` the fewest library manoeuvres
    found to reach it together (:func:`flight_plan`), ``library_detectability`` that of every
    manoeuvre flown once; a cell is resolved when its coloured Cramer-Rao bound is below that
    error of its value.
    """
    if table not in model.database.tables:
        raise DesignError(f"model {model.name} has no table {table!r}")
    bands = [alpha] if alpha is not None else list(BANDS)
    out: dict[str, JsonValue] = {"table": table, "coefficient": _users(model, table), "bands": []}
    proposals = []
    values = model.database.tables[table].values
    bounds: dict[str, tuple[np.ndarray, np.ndarray]] = {}  # per manoeuvre: no band in them
    for band in bands:
        if band[1] <= band[0]:
            raise DesignError(
                f"alpha band {band[0]:g}..{band[1]:g}: the end must be above the start"
            )
        cells = band_cells(model, table, band)
        if not np.any(values[cells]):
            out["bands"].append({"alpha": list(band), "applies": False, "ranking": []})
            continue
        terms = band_information(model, records, table, band, error)
        z = {name: combined_detectability([term]) for name, term in terms.items()}
        ranking = sorted(z.items(), key=lambda item: -item[1])
        best = ranking[0] if ranking else (None, 0.0)
        plan, plan_z = flight_plan(terms)
        entry = {
            "alpha": list(band),
            "applies": True,
            "best": best[0],
            "detectability": best[1],
            "detectable": best[1] >= DETECTABLE,
            # the best manoeuvre flown this many times, each with its own noise, reaches 3 sigma
            "repeats": repeats_needed(best[1]),
            # the fewest manoeuvres found that reach 3 sigma together, each flown once
            "plan": {
                "manoeuvres": plan,
                "detectability": plan_z,
                "detectable": plan_z >= DETECTABLE,
            },
            "library_detectability": combined_detectability(list(terms.values())),
            "ranking": [],
        }
        for name, value in ranking[:5]:
            if name not in bounds:
                bounds[name] = cell_bounds(model, records[name], table)
            information, bound = bounds[name]
            seen = cells & (information > 0)
            resolved = seen & (bound <= error * np.abs(values))
            entry["ranking"].append(
                {
                    "manoeuvre": name,
                    "detectability": value,
                    "cells_seen": int(seen.sum()),
                    # cells whose Cramer-Rao bound is below the error looked for
                    "cells_resolved": int(resolved.sum()),
                    "information_slices": float(information[cells].sum()),
                }
            )
        out["bands"].append(entry)
        if best[1] < DETECTABLE:
            proposals.append(_proposal(table, band, entry))
    out["proposals"] = proposals
    return out


def _proposal(table: str, band: tuple[float, float], entry: dict[str, JsonValue]) -> str:
    """A flight condition for a band no single library point resolves, and what repeats or a
    set of library points would give instead."""
    centre = 0.5 * (band[0] + band[1])
    configuration = ""
    if "lef" in table:
        configuration = " with the leading-edge flap locked up"
    elif table.endswith("_sb"):
        configuration = " with the speed brake open"
    kind = "velocity-vector rolls" if "rotary" in table else "orthogonal multisines"
    text = (
        f"{table}: fly {kind} at alpha {centre:g} deg{configuration} "
        f"(band {band[0]:g}..{band[1]:g} deg)"
    )
    repeats = entry["repeats"]
    if repeats is not None and repeats <= PRACTICAL_REPEATS:
        text += f"; or {entry['best']} flown {repeats} times"
    elif repeats is not None:
        text += f" (repeats would not do: {entry['best']} would need {repeats} flights)"
    plan = entry["plan"]
    if plan["detectable"] and len(plan["manoeuvres"]) > 1:
        text += f"; or {len(plan['manoeuvres'])} library points: " + ", ".join(plan["manoeuvres"])
    return text


def separating_manoeuvre(
    model: AeroModel,
    records: Mapping[str, DesignRecord],
    coefficient: str,
    components: Sequence[str],
    alpha: tuple[float, float],
    beta_side: str | None = None,
    flown: np.ndarray | None = None,
) -> tuple[str | None, float]:
    """The manoeuvre that, added to the flights, best separates ``components`` of
    ``coefficient`` over an alpha range (and side of beta): the largest sigma-count of the
    worst-determined combination of 10 % errors of their tables (the smallest eigenvalue of
    the group's Fisher matrix, the flights' ``flown`` one included, in those units). Returns
    (manoeuvre, that z) or (None, 0)."""
    sensitivity = sensitivity_model(model)
    keys = [f"{coefficient}.{c}" for c in components]
    ranges = []
    for key in keys:
        spec = next(c for c in model.compiled.components if c.key == key)
        ranges.append(
            0.1 * (float(np.max(np.abs(model.database.tables[spec.table].values))) or 1.0)
        )
    scale = np.diag(ranges)
    base = np.zeros((len(keys), len(keys))) if flown is None else scale @ flown @ scale
    best, best_z = None, 0.0
    for name, record in records.items():
        s = record.slices
        inside = (s["alpha"] >= alpha[0]) & (s["alpha"] <= alpha[1])
        if beta_side == "beta<0":
            inside &= s["beta"] < 0
        elif beta_side == "beta>=0":
            inside &= s["beta"] >= 0
        if inside.sum() < 10:
            continue
        part = s[inside]
        inputs = {k: part[k].to_numpy() for k in model.inputs if k in part}
        result = sensitivity.evaluate(keep=keys, **inputs)
        sigma = part[f"sigma.{coefficient}"].to_numpy()
        columns = np.stack(
            [result.components[coefficient][k.split(".", 1)[1]] / sigma for k in keys], axis=1
        )
        factor = max(record.autocorrelation(coefficient).variance_factor, 1.0)
        fisher = base + scale @ (columns.T @ columns / factor) @ scale
        z = float(np.sqrt(max(np.linalg.eigvalsh(fisher).min(), 0.0)))
        if z > best_z:
            best, best_z = name, z
    return best, best_z


def annotate_findings(
    findings: Mapping[str, Finding],
    model: AeroModel,
    records: Mapping[str, DesignRecord] | None = None,
) -> None:
    """Name, for every ambiguous group of the findings, the manoeuvre that would separate it
    (in place: :attr:`~highalpha.correlation.findings.Region.separating`)."""
    ambiguous = [(c, r) for c, f in findings.items() for r in f.regions if r.ambiguous]
    if not ambiguous:
        return
    records = records if records is not None else design_data(model.database, fly_missing=False)
    for coefficient, region in ambiguous:
        side = None
        if region.beta is not None and region.beta[1] <= 0:
            side = "beta<0"
        elif region.beta is not None and region.beta[0] >= 0:
            side = "beta>=0"
        flown = None
        if region.group_gram and region.noise_variance > 0:
            flown = np.asarray(region.group_gram, float) / region.noise_variance
        name, z = separating_manoeuvre(
            model, records, coefficient, region.group, region.alpha, side, flown
        )
        if name is not None and z >= DETECTABLE:
            region.separating = f"{name} (10 % errors of each stand out {z:.1f} sigma)"
        else:
            best = f"best {name}: {z:.1f} sigma" if name else "none flies there"
            region.inseparable = (
                "no library manoeuvre separates them: a constant change of any of them is the "
                f"same change of {coefficient} ({best})"
            )
