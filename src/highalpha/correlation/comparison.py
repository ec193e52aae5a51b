"""Overdrive: the model at every flight slice, with every component, residuals and attribution.

No integration: each slice is evaluated at its recorded (extracted) state, so every difference
between the flight-extracted coefficients and the model is a local model error, and the
per-component breakdown and the attribution (:mod:`highalpha.correlation.attribution`) point to
the component that causes it.

The model takes every input the state gives by name (:meth:`~highalpha.state.AeroState.
model_inputs`: the state's channels, the record's pass-through channels such as an aircraft's own
surfaces, the density from qbar and V); an input without a default that none of these gives is
an error naming it. The extracted moments are about the flight c.g.; the model's are moved there
from its moment reference point by the c.g.'s lateral and vertical offsets, and by its
longitudinal one too when the model has no ``xcg`` input (its moments are then about the
reference point itself), as the simulator does (component ``reference_to_cg``).
"""

from __future__ import annotations

import os
import threading
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import Executor, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pandas as pd
from numpy.typing import NDArray
from rich.console import Console
from rich.progress import Progress

from highalpha.aero import COEFFICIENTS, AeroModel
from highalpha.aero.axes import transfer_moments
from highalpha.aero.model import ModelInputError
from highalpha.aircraft import AircraftData
from highalpha.correlation.attribution import (
    Attribution,
    AttributionSums,
    Finding,
    sensitivity_model,
    structural_mask,
)
from highalpha.flight import FlightRecord, read_record
from highalpha.identification import extract_coefficients
from highalpha.jsonvalue import JsonValue
from highalpha.parallel import BatchStats, executor_scope, map_batches, progress_lines
from highalpha.state import AeroState

#: Kernels an Overdrive of a record compiles on a cold cache (workers then wait for the first).
OVERDRIVE_KERNELS = (
    "highalpha.identification.kernel.coefficients_kernel",
    "highalpha.aero.kernel.evaluate_slices",
)


class ExtractedSlices(Protocol):
    """What the Overdrive reads of an :class:`~highalpha.identification.Extraction` (or of a
    stand-in holding the same)."""

    @property
    def time(self) -> NDArray[np.float64]: ...

    @property
    def coefficients(self) -> Mapping[str, NDArray[np.float64]]: ...

    @property
    def uncertainty(self) -> Mapping[str, NDArray[np.float64]]: ...

    @property
    def state(self) -> AeroState: ...

    @property
    def valid(self) -> NDArray[np.bool_]: ...


#: What :func:`overdrive` takes per record: a record, its file (read where it is processed,
#: with its sidecar channel map), an extraction, or the error that kept it from being read.
OverdriveItem = FlightRecord | ExtractedSlices | str | os.PathLike[str] | Exception


@dataclass
class RecordResult:
    """Overdrive of one flight record (one test point)."""

    id: str
    slices: pd.DataFrame | None  # one row per slice: states, flight, model, residual, components
    findings: dict[str, Finding] = field(default_factory=dict)
    error: str | None = None
    metadata: dict[str, JsonValue] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True when the record was processed."""
        return self.error is None

    def summary(self) -> dict[str, JsonValue]:
        """JSON-friendly summary: per coefficient RMS, bias, top component, worst region."""
        if not self.ok:
            return {"id": self.id, "error": self.error}
        assert self.slices is not None
        valid = self.slices["valid"].to_numpy(bool)
        return {
            "id": self.id,
            "slices": len(self.slices),
            "valid_slices": int(valid.sum()),
            "coefficients": {c: f.to_dict() for c, f in self.findings.items()},
        }


@dataclass
class OverdriveResult:
    """Overdrive of many records, with a pooled campaign attribution."""

    model: AeroModel
    records: list[RecordResult]
    campaign: dict[str, Finding] = field(default_factory=dict)

    @property
    def slices(self) -> pd.DataFrame:
        """All processed slices, with a ``record`` column."""
        frames = [r.slices.assign(record=r.id) for r in self.records if r.ok]
        return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()

    def residual_rms(self, coefficient: str) -> dict[str, float]:
        """RMS of the residual over the valid slices, split into noise and model error.

        ``noise`` is the RMS of the extraction's 1-sigma uncertainty; ``model_error`` is
        ``sqrt(max(total^2 - noise^2, 0))``, the part the measurement noise does not explain
        (what a database update can remove).
        """
        slices = self.slices
        if slices.empty:
            return {"total": float("nan"), "noise": float("nan"), "model_error": float("nan")}
        residual = slices[f"residual.{coefficient}"].to_numpy(float)
        sigma = slices[f"sigma.{coefficient}"].to_numpy(float)
        use = np.isfinite(residual) & np.isfinite(sigma)
        total = float(np.sqrt(np.mean(residual[use] ** 2))) if use.any() else float("nan")
        noise = float(np.sqrt(np.mean(sigma[use] ** 2))) if use.any() else float("nan")
        model_error = float(np.sqrt(max(total**2 - noise**2, 0.0)))
        return {"total": total, "noise": noise, "model_error": model_error}

    def summary(self) -> dict[str, JsonValue]:
        """``{"model": ..., "records": [...], "campaign": {...}}``."""
        return {
            "model": self.model.name,
            "records": [r.summary() for r in self.records],
            "campaign": {c: f.to_dict() for c, f in self.campaign.items()},
        }


def compare_extraction(
    extraction: ExtractedSlices,
    model: AeroModel,
    record_id: str = "record",
    campaign: dict[str, Attribution] | None = None,
    lock: threading.Lock | None = None,
) -> RecordResult:
    """Evaluate the model at an extraction's states and attribute the residuals.

    ``extraction`` is an :class:`~highalpha.identification.Extraction` (or anything with
    ``time``, ``coefficients``, ``uncertainty``, ``state`` and ``valid``). With ``campaign``,
    the record's attribution sums are also merged into those pooled attributions (under
    ``lock``).
    """
    result, sums = _compared(extraction, model, record_id)
    if campaign is not None:
        with lock or threading.Lock():
            for c in COEFFICIENTS:
                campaign[c].merge(sums[c])
    return result


def _compared(
    extraction: ExtractedSlices, model: AeroModel, record_id: str
) -> tuple[RecordResult, dict[str, AttributionSums]]:
    """:func:`compare_extraction` without the campaign: the result and, per coefficient, the
    record's attribution sums, which the campaign's attributions merge."""
    inputs, columns = _model_columns(extraction, model)
    matrix = _sensitivities(model, inputs, len(columns["time"]))
    attributed = {c: _attribute(c, model, columns, inputs, matrix) for c in COEFFICIENTS}
    findings = {c: finding for c, (finding, _) in attributed.items()}
    sums = {c: partial for c, (_, partial) in attributed.items()}
    return RecordResult(record_id, pd.DataFrame(columns), findings), sums


def _model_columns(
    extraction: ExtractedSlices, model: AeroModel
) -> tuple[dict[str, NDArray[np.float64]], dict[str, NDArray[np.generic]]]:
    """The model's inputs at the extraction's slices, and the slices' columns (time, inputs,
    validity, flags; flight, sigma, model, residual and components per coefficient)."""
    state = extraction.state
    n = len(extraction.time)
    inputs = {
        name: np.broadcast_to(np.asarray(value, float), (n,))
        for name, value in state.model_inputs(model.inputs).items()
    }
    missing = [
        f"{name} ({item.unit})"
        for name, item in model.inputs.items()
        if name not in inputs and item.default is None
    ]
    if missing:
        raise ModelInputError(
            f"the model's input {', '.join(missing)} has no default and the record has no "
            "channel of that name"
        )
    result = model.evaluate(**inputs)
    moved = _moments_to_cg(extraction, model, result.total)
    valid = np.asarray(extraction.valid, bool) & ~np.asarray(result.invalid, bool)
    columns: dict[str, NDArray[np.generic]] = {"time": np.asarray(extraction.time, float)}
    columns |= {k: np.asarray(v, float) for k, v in inputs.items()}
    columns["valid"] = valid
    columns["model_flags"] = np.asarray(result.flags)
    columns["outside_envelope"] = np.asarray(result.outside_envelope)
    for c in COEFFICIENTS:
        flight = np.asarray(extraction.coefficients[c], float)
        model_total = np.asarray(moved[c], float)
        columns[f"flight.{c}"] = flight
        columns[f"sigma.{c}"] = np.asarray(extraction.uncertainty[c], float)
        columns[f"model.{c}"] = model_total
        columns[f"residual.{c}"] = np.where(valid, flight - model_total, np.nan)
        for name, value in result.components[c].items():
            columns[f"model.{c}.{name}"] = np.asarray(value, float)
        if c in ("Cl", "Cm", "Cn"):
            columns[f"model.{c}.reference_to_cg"] = model_total - np.asarray(result.total[c])
    return inputs, columns


def _sensitivities(
    model: AeroModel, inputs: Mapping[str, NDArray[np.float64]], n: int
) -> NDArray[np.float64]:
    """Every component's sensitivity at the slices (rows in the model's component order)."""
    sensitivity = sensitivity_model(model)
    stacked = sensitivity.stack_inputs(**inputs)
    matrix = np.empty((len(sensitivity.component_keys), n))
    sensitivity.evaluate_into(stacked, matrix, np.empty((6, n)), np.empty(n, np.int64))
    return matrix


def _attribute(
    coefficient: str,
    model: AeroModel,
    columns: Mapping[str, NDArray[np.generic]],
    inputs: Mapping[str, NDArray[np.float64]],
    matrix: NDArray[np.float64],
) -> tuple[Finding, AttributionSums]:
    """One record's finding for one coefficient, and the sums it came from."""
    c = coefficient
    chunk = (columns[f"residual.{c}"], columns[f"sigma.{c}"], inputs["alpha"], inputs["beta"],
             matrix)  # fmt: skip
    accumulator = Attribution(c, model)
    accumulator.add_matrix(*chunk)
    return accumulator.finding(), accumulator.partial()


def _coefficient_columns(columns: Iterable[str], coefficient: str) -> list[str]:
    c = coefficient
    own = (f"flight.{c}", f"sigma.{c}", f"model.{c}", f"residual.{c}")
    return [k for k in columns if k in own or k.startswith(f"model.{c}.")]


def _moments_to_cg(
    extraction: ExtractedSlices, model: AeroModel, total: Mapping[str, NDArray[np.float64]]
) -> dict[str, NDArray[np.float64]]:
    """The model's totals with the moments about the extraction's flight c.g. (module docstring).

    The c.g. offsets come from the extraction (terms ``ycg``, ``zcg``; settings ``reference``);
    without them (a stand-in holding only the slices) a model with an ``xcg`` input is taken as
    it is.
    """
    n = len(extraction.time)
    terms = getattr(extraction, "terms", None) or {}
    settings = getattr(extraction, "settings", None) or {}
    reference = settings.get("reference") if isinstance(settings, Mapping) else None
    offset = np.zeros((n, 3))
    for k, name in ((1, "ycg"), (2, "zcg")):
        if name in terms:
            offset[:, k] = -np.asarray(terms[name], float)
    if "xcg" not in model.inputs:
        if not isinstance(reference, Mapping):
            raise ValueError(
                "the model has no xcg input (moments about its reference point) and the "
                "extraction does not say where its c.g. is"
            )
        xcg = np.asarray(extraction.state.xcg, float)
        offset[:, 0] = (xcg - float(reference["xcg_ref"])) * float(reference["cbar_ft"])
    if not offset.any():
        return {c: np.asarray(total[c], float) for c in COEFFICIENTS}
    if not isinstance(reference, Mapping):
        raise ValueError("the extraction gives c.g. offsets but not its reference geometry")
    return transfer_moments(total, offset, float(reference["b_ft"]), float(reference["cbar_ft"]))


def extract_default(aircraft: AircraftData | str | None, item: OverdriveItem) -> ExtractedSlices:
    """The default extraction of :func:`overdrive`: extractions pass through, records are
    extracted with :func:`extract_coefficients`'s defaults, a read error is raised."""
    if isinstance(item, Exception):  # a record that could not be read: report it
        raise item
    if hasattr(item, "coefficients"):
        return item
    if isinstance(item, str | os.PathLike):  # a file: a few numbers travel instead of arrays
        item = read_record(item)
    return extract_coefficients(item, aircraft=aircraft)


def _overdrive_one(
    shared: tuple[
        AeroModel, Callable[[OverdriveItem], ExtractedSlices] | None, AircraftData | str | None
    ],
    entry: tuple[str, OverdriveItem],
) -> tuple[RecordResult, dict[str, AttributionSums] | None]:
    """One record in a worker: its result, and its attribution sums per coefficient (the
    caller merges them into the campaign's in record order)."""
    model, extract, aircraft = shared
    identifier, item = entry
    try:
        extraction = extract(item) if extract is not None else extract_default(aircraft, item)
        return _compared(extraction, model, identifier)
    except Exception as error:
        line = str(error).splitlines()[0] if str(error) else type(error).__name__
        return (
            RecordResult(
                identifier,
                None,
                error=f"{type(error).__name__}: {line}",
                metadata={"traceback": traceback.format_exc(limit=3)},
            ),
            None,
        )


def overdrive(
    records: Iterable[OverdriveItem | tuple[str, OverdriveItem]],
    model: AeroModel,
    *,
    extract: Callable[[OverdriveItem], ExtractedSlices] | None = None,
    aircraft: AircraftData | str | os.PathLike[str] | None = None,
    executor: Executor | None = None,
    workers: int | None = None,
    progress: bool = False,
    stats: BatchStats | None = None,
) -> OverdriveResult:
    """Overdrive many records: extract, evaluate, compare, attribute; failures stay local.

    Parameters
    ----------
    records
        Flight records (:class:`~highalpha.flight.FlightRecord`), record files, ready
        extractions, or ``(id, record)`` pairs. Files are read where they are processed (on a
        pool or a cluster they need not travel as arrays).
    model
        The aerodynamic model under test.
    extract
        Turns a record into an extraction (default: :func:`extract_coefficients` with its
        defaults and ``aircraft``; extractions pass through). A process pool or a cluster
        needs a module-level function (it is sent by name).
    aircraft
        Aircraft data for the default extraction (None: each record's own aircraft).
    executor
        Where the records are processed (:func:`highalpha.parallel.resolve_executor`); the
        results are the same, bit for bit, on any executor.
    workers
        Without ``executor``: 1 runs in this process, N a local pool of N processes, None one
        process per core.
    progress
        Show a progress bar (rich).
    stats
        Filled with the batches' measurements (:class:`highalpha.parallel.BatchStats`).
    """
    items = []
    for k, item in enumerate(records):
        if isinstance(item, tuple) and len(item) == 2:
            items.append((str(item[0]), item[1]))
        else:
            identifier = getattr(item, "id", None) or getattr(item, "name", None) or f"record-{k}"
            items.append((str(identifier), item))
    seen: set[str] = set()
    for identifier, _ in items:
        if identifier in seen:  # reports, figures and fits would name two flights as one
            raise ValueError(f"record id {identifier!r} is given twice; ids must be unique")
        seen.add(identifier)
    if isinstance(aircraft, os.PathLike):
        aircraft = os.fspath(aircraft)
    sensitivity_model(model)  # built once here; a worker builds its own from the pickle
    shared = (model, extract, aircraft)
    names = [identifier for identifier, _ in items]
    costs = [_size(item) for _, item in items]  # the largest records run first
    campaign = _Campaign(model, COEFFICIENTS)  # merged as the records come in, in order

    def consume(_: int, output: tuple[RecordResult, dict[str, AttributionSums] | None]) -> None:
        campaign.add(output[1])

    with executor_scope(executor, workers) as pool:
        console = Console(stderr=True)
        if progress and console.is_terminal:
            with Progress(transient=True, console=console) as bar:
                task = bar.add_task("overdrive", total=len(items))
                outputs = map_batches(
                    _overdrive_one,
                    items,
                    pool,
                    shared=shared,
                    names=names,
                    progress=lambda done: bar.update(task, completed=done),
                    stats=stats,
                    kernels=OVERDRIVE_KERNELS,
                    consume=consume,
                    costs=costs,
                )
        else:
            # not a terminal (a log, CI): one plain line per finished batch instead of a bar
            outputs = map_batches(
                _overdrive_one,
                items,
                pool,
                shared=shared,
                names=names,
                progress=progress_lines("overdrive", len(items)) if progress else None,
                stats=stats,
                kernels=OVERDRIVE_KERNELS,
                consume=consume,
                costs=costs,
            )
    results = [result for result, _ in outputs]
    return OverdriveResult(model, results, campaign.findings())


def _size(item: OverdriveItem) -> float:
    """How large a record is, to run the largest first: a file's bytes, else its slices (a
    campaign's records are usually all files or all in memory)."""
    if isinstance(item, str | os.PathLike):
        try:
            return float(os.path.getsize(item))
        except OSError:  # its error is reported where it is read
            return 0.0
    samples = getattr(item, "time", None)  # anything else is reported where it is read
    return float(np.size(samples)) if samples is not None else 0.0


class _Campaign:
    """The campaign's attributions of ``coefficients``, fed each record's sums (computed
    where the record was) in record order, whatever finished first: the findings are the
    same bit for bit on every executor."""

    def __init__(self, model: AeroModel, coefficients: Sequence[str]) -> None:
        self.attributions = {c: Attribution(c, model) for c in coefficients}

    def add(self, sums: dict[str, AttributionSums] | None) -> None:
        """One record's sums (None: the record failed)."""
        if sums is not None:
            for c, attribution in self.attributions.items():
                attribution.merge(sums[c])

    def findings(self) -> dict[str, Finding]:
        return {c: attribution.finding() for c, attribution in self.attributions.items()}


def _pooled(
    model: AeroModel,
    outputs: list[tuple[RecordResult, dict[str, AttributionSums] | None]],
    coefficients: Sequence[str],
) -> dict[str, Finding]:
    """The campaign findings of ``coefficients`` from every record's sums, in record order."""
    campaign = _Campaign(model, coefficients)
    for _, sums in outputs:
        campaign.add(sums)
    return campaign.findings()


def overdrive_edited(
    previous: OverdriveResult,
    extractions: Mapping[str, ExtractedSlices],
    model: AeroModel,
    tables: Iterable[str],
    *,
    workers: int | None = None,
) -> OverdriveResult:
    """Overdrive of ``model``, ``previous.model`` with only ``tables`` edited, on the
    extractions (by record id) ``previous`` was run on, recomputing only what the edit changes.

    The model is evaluated again at every slice (one kernel pass); a coefficient is attributed
    again when one of its components reads an edited table (its attribution depends on the
    table's values) or when one of its columns changed at any slice (a force moved to the c.g.
    changes a moment). The other coefficients keep ``previous``'s columns and findings, which
    are the ones :func:`overdrive` would give again: same residuals, sensitivities and tables.
    The sensitivities are those of ``previous.model`` as long as the edited tables keep their
    free cells (:func:`~highalpha.correlation.attribution.structural_mask`); when they do not,
    when the build-up or a slice's validity changes, or a record of ``previous`` failed, this
    is :func:`overdrive` itself. Campaign findings of the recomputed coefficients are pooled
    again over every record.
    """
    tables = set(tables)
    base = previous.model
    before, after = base.database.tables, model.database.tables
    records = [r for r in previous.records if r.ok and r.id in extractions]
    pairs = [(r.id, extractions[r.id]) for r in previous.records if r.id in extractions]
    full = (
        len(records) != len(previous.records)
        or model.database.buildup != base.database.buildup
        or model.component_keys != base.component_keys
        or set(before) != set(after)
        or any(
            not np.array_equal(structural_mask(before[t]), structural_mask(after[t]))
            for t in tables
            if t in before
        )
        or any(after[t] is not before[t] for t in set(before) - tables)
    )
    if full:
        return overdrive(pairs, model, workers=workers)
    reading = {spec.coefficient for spec in model.compiled.components if spec.table in tables}
    workers = workers or os.cpu_count() or 1

    def evaluated(record: RecordResult) -> tuple[dict, dict] | None:
        inputs, columns = _model_columns(extractions[record.id], model)
        old = record.slices
        assert old is not None
        if not np.array_equal(columns["valid"], old["valid"].to_numpy(bool)):
            return None
        return inputs, columns

    with ThreadPoolExecutor(workers) as pool:
        evaluations = list(pool.map(evaluated, records))
    if any(e is None for e in evaluations):
        return overdrive(pairs, model, workers=workers)
    changed = set(reading)
    for record, (_, columns) in zip(records, evaluations, strict=True):
        old = record.slices
        assert old is not None
        for c in set(COEFFICIENTS) - changed:
            names = _coefficient_columns(columns, c)
            if names != _coefficient_columns(old.columns, c) or any(
                not np.array_equal(columns[k], old[k].to_numpy(float), equal_nan=True)
                for k in names
            ):
                changed.add(c)
    ordered = [c for c in COEFFICIENTS if c in changed]
    sensitivity_model(base)  # built once before the threads share it

    def one(
        item: tuple[RecordResult, tuple[dict, dict]],
    ) -> tuple[RecordResult, dict[str, AttributionSums]]:
        record, (inputs, columns) = item
        old = record.slices
        assert old is not None
        matrix = _sensitivities(base, inputs, len(old))
        findings = dict(record.findings)
        sums = {}
        replaced: dict[str, NDArray[np.generic]] = {
            k: columns[k] for k in ("model_flags", "outside_envelope")
        }
        for c in ordered:
            findings[c], sums[c] = _attribute(c, model, columns, inputs, matrix)
            replaced |= {k: columns[k] for k in _coefficient_columns(columns, c)}
        slices = old.assign(**replaced)
        return RecordResult(record.id, slices, findings, metadata=dict(record.metadata)), sums

    with ThreadPoolExecutor(workers) as pool:
        outputs = list(pool.map(one, zip(records, evaluations, strict=True)))
    # pooled in record order, as overdrive() does: the same campaign findings, bit for bit
    results = [result for result, _ in outputs]
    pooled = dict(previous.campaign) | _pooled(model, outputs, ordered)
    return OverdriveResult(model, results, pooled)
