"""What the campaign browser shows, computed on the server: the campaign table, the traces of a
test point, edit previews and their saving as a new database version.

Every record is extracted once (:func:`~highalpha.identification.extract_coefficients`) when
the browser starts; the baseline model, the second one and every edit preview are then
Overdrive runs (:func:`~highalpha.correlation.overdrive`) on those extractions, and a preview
recomputes every test point's residuals and findings without extracting again, only what the
edit changes (:func:`~highalpha.correlation.overdrive_edited`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray
from tsdownsample import MinMaxLTTBDownsampler, NaNMinMaxLTTBDownsampler

from highalpha.aero import COEFFICIENTS, AeroModel
from highalpha.correlation import OverdriveResult, RecordResult, overdrive, overdrive_edited
from highalpha.correlation.attribution import ACCURACY_FLOOR
from highalpha.correlation.comparison import ExtractedSlices
from highalpha.database import Database, Edit, EditError, apply_edits
from highalpha.flight import FlightRecord
from highalpha.identification import extract_coefficients
from highalpha.synthetic import GenerationError, load_test_point, vista_truth_database
from highalpha.synthetic.replays import replay_source
from highalpha.validation.replay import ReplayResult, replay_flight

__all__ = [
    "EDIT_KINDS",
    "MAX_POINTS",
    "REPLAY_PILOT_SEGMENT_S",
    "SURFACES",
    "CampaignData",
    "Preview",
    "Replays",
    "decimate",
    "leading_coefficient",
]

#: At most this many points of one trace reach the browser, at any zoom.
MAX_POINTS = 2000
SURFACES = ("dh", "da", "dr", "dlef", "dsb", "nozzle_pitch", "nozzle_yaw")
#: The edits the preview offers: label -> :class:`~highalpha.database.Edit` kind.
EDIT_KINDS = {"offset": "add", "scale": "scale", "mirror sideslip": "mirror_sideslip"}


def decimate(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    window: tuple[float, float] | None = None,
    n_out: int = MAX_POINTS,
) -> NDArray[np.int64]:
    """Indices of the samples of ``y(x)`` drawn: every one inside ``window`` when they are at
    most ``n_out``, else ``n_out`` chosen by min-max preselection and LTTB (the extremes stay).

    ``x`` is increasing; one sample either side of the window is kept so that lines reach the
    edges of the view.
    """
    n = len(x)
    low, high = 0, n
    if window is not None:
        low = max(int(np.searchsorted(x, window[0], side="left")) - 1, 0)
        high = min(int(np.searchsorted(x, window[1], side="right")) + 1, n)
    if high - low <= n_out:
        return np.arange(low, high)
    part = np.ascontiguousarray(y[low:high], dtype=np.float64)
    xs = np.ascontiguousarray(x[low:high], dtype=np.float64)
    sampler = NaNMinMaxLTTBDownsampler() if np.isnan(part).any() else MinMaxLTTBDownsampler()
    return np.asarray(sampler.downsample(xs, part, n_out=n_out), dtype=np.int64) + low


def leading_coefficient(record: RecordResult) -> str:
    """The coefficient a test point opens on: the one whose finding is largest against the
    accuracy of flight-extracted coefficients (significant findings first)."""
    if not record.findings:
        return COEFFICIENTS[0]

    def size(c: str) -> tuple[bool, float]:
        finding = record.findings[c]
        rms = finding.rms if math.isfinite(finding.rms) else 0.0
        return (finding.significant, rms / ACCURACY_FLOOR[c])

    return max(COEFFICIENTS, key=size)


def _manoeuvre(record: FlightRecord) -> str:
    """The manoeuvre flown: the test point's description beside the record, else the
    record's description up to its first colon."""
    source = record.metadata.get("source")
    if source:
        sheet = Path(str(source)).parent / "test_point.json"
        if sheet.is_file():
            try:
                document = json.loads(sheet.read_text(encoding="utf-8"))
                name = document.get("manoeuvre", {}).get("name")
                if isinstance(name, str):
                    return name
            except (OSError, ValueError, AttributeError):
                pass
    description = str(record.metadata.get("description") or "")
    return description.split(":", 1)[0].removeprefix("synthetic ").strip()


def _range(values: NDArray[np.float64] | None) -> tuple[float, float]:
    if values is None or not np.isfinite(values).any():
        return (math.nan, math.nan)
    return (float(np.nanmin(values)), float(np.nanmax(values)))


#: Pilot replays are flown in segments of this length (s), each from the flight's state and
#: FCS state at its start, as the campaign's demonstration does: a pilot-stabilised point flown
#: whole departs for any remaining model difference.
REPLAY_PILOT_SEGMENT_S = 10.0


@dataclass
class Replays:
    """A test point re-flown with every model: the flight at every simulation step and the
    replays (:func:`~highalpha.validation.replay.replay_flight`), or why there are none."""

    flight: pd.DataFrame | None
    results: list[ReplayResult]
    error: str | None = None

    def verdict(self) -> str:
        """One line: inside or outside the tolerances, per model and replay."""
        if self.error is not None:
            return "no replay"
        parts = []
        for r in self.results:
            outcome = "inside" if r.passed else "outside (" + ", ".join(r.failing) + ")"
            parts.append(f"{r.model} {r.kind}: {outcome}")
        return "; ".join(parts)


@dataclass
class Preview:
    """An edit tried on every test point: the edits, the edited database and its Overdrive."""

    edits: list[Edit]
    database: Database
    result: OverdriveResult

    def residuals(self) -> pd.DataFrame:
        """One row per test point: residual RMS and significance per coefficient."""
        return _residual_table(self.result)


def _residual_table(result: OverdriveResult, suffix: str = "") -> pd.DataFrame:
    rows = []
    for record in result.records:
        row: dict[str, object] = {"record": record.id}
        for c in COEFFICIENTS:
            finding = record.findings.get(c)
            row[f"{c} rms{suffix}"] = finding.rms if finding else math.nan
            row[f"{c} sig{suffix}"] = bool(finding.significant) if finding else False
        rows.append(row)
    return pd.DataFrame(rows)


@dataclass
class CampaignData:
    """The records of a campaign, their extractions and the Overdrive of each model.

    Build it with :meth:`load`. ``models`` are the baseline first and, optionally, a second
    model overlaid on it; ``save_dir`` is the only folder a saved version is written to.
    """

    ids: list[str]
    records: dict[str, FlightRecord]
    extractions: dict[str, ExtractedSlices]
    models: list[AeroModel]
    results: list[OverdriveResult]
    save_dir: Path
    failed: dict[str, str] = field(default_factory=dict)
    _baseline: Database | None = field(default=None, repr=False)
    replays: dict[str, Replays] = field(default_factory=dict)
    _truth: AeroModel | None = field(default=None, repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)
    _replay_lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    @classmethod
    def load(
        cls,
        records: Sequence[tuple[str, FlightRecord | Exception]],
        models: Sequence[AeroModel],
        save_dir: str | Path,
    ) -> CampaignData:
        """Extract every record once and run Overdrive of every model on the extractions.

        ``records`` are ``(id, record)`` pairs (a record that could not be read is its error);
        at least one must extract, else ValueError naming the first failure.
        """
        if not models:
            raise ValueError("no model to compare with")
        # Each record is extracted once, here; every model's Overdrive then runs on the
        # extractions in this process (an interactive server: no pool to start, nothing to copy).
        extractions: dict[str, ExtractedSlices] = {}
        failed: dict[str, str] = {}
        for identifier, item in records:
            try:
                if isinstance(item, Exception):
                    raise item
                extractions[identifier] = extract_coefficients(item)
            except Exception as error:
                line = str(error).splitlines()[0] if str(error) else type(error).__name__
                failed[identifier] = f"{type(error).__name__}: {line}"
        first = overdrive(list(extractions.items()), models[0], workers=1)
        ok = [r.id for r in first.records if r.ok]
        failed |= {r.id: r.error or "" for r in first.records if not r.ok}
        if not ok:
            name, error = next(iter(failed.items()))
            raise ValueError(f"no record could be used ({name}: {error})")
        results = [_only(first, ok)]
        for model in models[1:]:
            results.append(overdrive([(i, extractions[i]) for i in ok], model, workers=1))
        extractions = {i: extractions[i] for i in ok}
        read = {i: r for i, r in records if isinstance(r, FlightRecord) and i in ok}
        baseline = _KnownDigest.of(models[0].database)
        return cls(ok, read, extractions, list(models), results, Path(save_dir), failed,
                   baseline)  # fmt: skip

    # -- the campaign view -------------------------------------------------------------------
    def campaign_table(self, preview: Preview | None = None) -> pd.DataFrame:
        """One row per test point: ids, manoeuvre, alpha/beta/Mach ranges, residual RMS and
        significance per coefficient (of the baseline; of the second model and of a preview
        with the suffixes `` (2)`` and `` (edit)``)."""
        rows = []
        for identifier in self.ids:
            record = self.records[identifier]
            slices = self.slices(identifier)
            alpha, beta = _range(slices["alpha"].to_numpy()), _range(slices["beta"].to_numpy())
            mach = _range(record.channels.get("mach"))
            rows.append(
                {
                    "record": identifier,
                    "flight": str(record.metadata.get("flight") or ""),
                    "test point": str(record.metadata.get("test_point") or ""),
                    "manoeuvre": _manoeuvre(record),
                    "alpha min": alpha[0],
                    "alpha max": alpha[1],
                    "beta min": beta[0],
                    "beta max": beta[1],
                    "Mach min": mach[0],
                    "Mach max": mach[1],
                    "finding": leading_coefficient(self.result(identifier)),
                    "replay": self.replays[identifier].verdict()
                    if identifier in self.replays
                    else "",
                }
            )
        table = pd.DataFrame(rows)
        table = table.merge(_residual_table(self.results[0]), on="record")
        if len(self.results) > 1:
            table = table.merge(_residual_table(self.results[1], " (2)"), on="record")
        if preview is not None:
            table = table.merge(_residual_table(preview.result, " (edit)"), on="record")
        return table

    def result(self, identifier: str, model: int = 0) -> RecordResult:
        """The Overdrive of one test point by model ``model`` (0 the baseline)."""
        for record in self.results[model].records:
            if record.id == identifier:
                return record
        raise KeyError(identifier)

    def slices(self, identifier: str, model: int = 0) -> pd.DataFrame:
        """The slices of one test point (:attr:`~highalpha.correlation.RecordResult.slices`)."""
        slices = self.result(identifier, model).slices
        assert slices is not None  # only processed records are kept
        return slices

    # -- replays -----------------------------------------------------------------------------
    def replay(self, identifier: str) -> Replays:
        """The test point re-flown with every model, computed once (seconds per model).

        Pilot inputs through the FCS, in :data:`REPLAY_PILOT_SEGMENT_S` segments. Only a
        synthetic test point (``test_point.json`` beside its record) can be re-flown: it says
        how it was flown and with which truth.
        """
        with self._replay_lock:  # one replay at a time: a second request waits for the first
            if identifier not in self.replays:
                self.replays[identifier] = self._replay(identifier)
            return self.replays[identifier]

    def _replay(self, identifier: str) -> Replays:
        source = self.records[identifier].metadata.get("source")
        folder = Path(str(source)).parent if source else None
        if folder is None or not (folder / "test_point.json").is_file():
            return Replays(None, [], "no test point description beside the record to re-fly")
        try:
            point = load_test_point(folder)
            if self._truth is None:  # built once (seconds): every synthetic point's truth
                self._truth = AeroModel(vista_truth_database())
            flight = replay_source(point, self._truth, pilot_segment_s=REPLAY_PILOT_SEGMENT_S)
        except (GenerationError, ValueError, OSError) as error:
            return Replays(None, [], str(error).splitlines()[0])
        models = {m.name: m for m in self.models}
        results = replay_flight(flight, models, pilot_segment_s=REPLAY_PILOT_SEGMENT_S,
                                kinds=("pilot",))  # fmt: skip
        return Replays(flight.history.frame, results)

    # -- edit preview ------------------------------------------------------------------------
    def edit(
        self,
        table: str,
        kind: str,
        value: float,
        region: dict[str, tuple[float, float]],
        parity: str = "odd",
    ) -> Edit:
        """The edit of the preview form, naming every test point as its flights.

        ``kind`` is a label of :data:`EDIT_KINDS`; ``region`` keeps only the table's own
        variables (alpha and beta of a table of alpha alone is its alpha band).
        """
        if kind not in EDIT_KINDS:
            raise EditError(f"unknown edit {kind!r} (use {', '.join(EDIT_KINDS)})")
        database = self.models[0].database
        if table not in database.tables:
            raise EditError(f"database {database.name!r} has no table {table!r}")
        variables = database.tables[table].variables
        kept = {k: (float(v[0]), float(v[1])) for k, v in region.items() if k in variables}
        return Edit(
            kind=EDIT_KINDS[kind],
            table=table,
            region=kept,
            value=None if kind == "mirror sideslip" else float(value),
            parity=parity,
            reason="tried in the campaign browser against every test point",
            flights=tuple(self.ids),
        )

    def preview(self, edits: Sequence[Edit]) -> Preview:
        """Every test point's residuals and findings with ``edits`` applied to the baseline."""
        if self._baseline is None:
            self._baseline = _KnownDigest.of(self.models[0].database)
        database = apply_edits(self._baseline, edits, _description(edits, self.ids))
        model = AeroModel(database)
        tables = {e.table for e in edits}
        result = overdrive_edited(self.results[0], self.extractions, model, tables)
        return Preview(list(edits), database, result)

    def save(self, preview: Preview, name: str) -> Path:
        """Write the preview's database as a new version in ``save_dir``/``name`` (a plain
        folder name; an existing folder is refused, nothing is overwritten)."""
        if not name or name in (".", "..") or Path(name).name != name or "\\" in name:
            raise ValueError(f"{name!r}: give a folder name without a path")
        with self._lock:  # two sessions saving the same name: one wins, the other is refused
            return preview.database.save(self.save_dir / name)


class _KnownDigest(Database):
    """The baseline database with its digest computed once: a preview derives from it every
    time (the parent's digest is recorded), and the baseline is never modified."""

    known: str = ""

    @classmethod
    def of(cls, database: Database) -> _KnownDigest:
        fields = {f.name: getattr(database, f.name) for f in dataclasses.fields(Database)}
        pinned = cls(**fields)
        pinned.known = database.digest
        return pinned

    @property
    def digest(self) -> str:
        return self.known


def _only(result: OverdriveResult, ids: list[str]) -> OverdriveResult:
    records = [r for r in result.records if r.id in ids]
    return OverdriveResult(result.model, records, result.campaign)


def _description(edits: Sequence[Edit], flights: Sequence[str]) -> str:
    tables = ", ".join(sorted({e.table for e in edits}))
    return f"edit of {tables} tried against {len(flights)} flight record(s)"
