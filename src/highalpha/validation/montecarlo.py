"""Monte Carlo replays: a record flown again N times with the model, mass and sensors dispersed.

Each run draws, from its own generator, a dispersion of

- **tables**: a fitted table's changed cells by the sigmas its fit recorded in the database
  history (each cell independently, normal), or, for a table named in a declared dispersion, one
  offset of the whole table (normal with a ``sigma``, or uniform in ``+-band``);
- **mass and c.g.**: ``weight`` (lb), ``xcg`` (fraction of the chord), ... added to the
  record's (normal);
- **sensors**: a bias added to recorded channels (normal, in the channel's units): the replay
  starts from, is driven by and is judged against what such sensors would have recorded;

then replays the record (:func:`~highalpha.validation.replay.replay_flight`) and keeps every
compared channel. :func:`run_montecarlo` gives the envelopes (percentiles 5, 50, 95 at every
time), and the probability of leaving the simulator-qualification tolerances
(:mod:`highalpha.validation.compare`), overall and per channel.

Run ``k`` draws from ``SeedSequence(seed).spawn(N)[k]`` (built directly from the seed and
``k``), and the parent gathers the runs in order, so a run is reproducible bit for bit whatever
the executor and the batch size.

A declared dispersion is a small YAML document::

    tables:
      CZ_basic: 0.02          # sigma of an offset of the whole table (table units)
      Cl_basic: {band: 0.002} # uniform in +-band
    mass:
      weight: 300.0           # lb, 1 sigma
      xcg: 0.005              # fraction of the mean aerodynamic chord, 1 sigma
    sensors:
      alpha_vane: 0.1         # deg, bias, 1 sigma
      dh: 0.1                 # deg
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from numpy.typing import NDArray

from highalpha import compilation
from highalpha.aero import AeroModel
from highalpha.database import Database
from highalpha.flight import FlightRecord
from highalpha.identification.reconstruction import (
    ChannelEstimate,
    Reconstruction,
    corrected_record,
)
from highalpha.jsonvalue import JsonValue
from highalpha.parallel import executor_scope, map_batches
from highalpha.safeyaml import load_yaml_text
from highalpha.sim import Vehicle
from highalpha.validation.records import flight_from_record
from highalpha.validation.replay import (
    REPLAY_CHANNELS,
    SURFACE_SEGMENT_S,
    Flight,
    replay_flight,
)

__all__ = [
    "PERCENTILES",
    "Dispersion",
    "DispersionError",
    "Draw",
    "MonteCarloResult",
    "TableSpread",
    "dispersion_from",
    "draw",
    "load_dispersion",
    "plot_envelopes",
    "run_montecarlo",
    "run_seed",
]

#: The envelope's percentiles.
PERCENTILES = (5.0, 50.0, 95.0)

#: Mass properties a dispersion may name (AircraftData.with_mass fields).
MASS_FIELDS = ("weight", "xcg", "ycg", "zcg", "ixx", "iyy", "izz", "ixz")


class DispersionError(ValueError):
    """A dispersion that cannot be used (unknown table or channel, a negative sigma...)."""


@dataclass(frozen=True)
class TableSpread:
    """How one table is dispersed.

    ``kind`` is ``"sigma"`` (one normal offset of the whole table, ``value`` its sigma),
    ``"band"`` (one uniform offset in ``+-value``) or ``"cells"`` (each of ``cells``, flat
    indices into the values, offset independently by its ``sigmas``: a fit's).
    """

    kind: str
    value: float = 0.0
    cells: tuple[int, ...] = ()
    sigmas: tuple[float, ...] = ()


@dataclass(frozen=True)
class Dispersion:
    """Tables, mass properties and sensor biases to disperse (sigmas in their own units)."""

    tables: Mapping[str, TableSpread] = field(default_factory=dict)
    mass: Mapping[str, float] = field(default_factory=dict)
    sensors: Mapping[str, float] = field(default_factory=dict)

    @property
    def empty(self) -> bool:
        """True when nothing is dispersed."""
        return not (self.tables or self.mass or self.sensors)

    def to_dict(self) -> dict[str, JsonValue]:
        """Plain summary (JSON)."""
        tables = {
            name: (
                {"fitted_cells": len(s.cells), "largest_sigma": max(s.sigmas)}
                if s.kind == "cells"
                else {s.kind: s.value}
            )
            for name, s in self.tables.items()
        }
        return {"tables": tables, "mass": dict(self.mass), "sensors": dict(self.sensors)}


@dataclass(frozen=True)
class Draw:
    """One run's dispersion: table offsets (a scalar or one per fitted cell), mass and
    sensor deltas."""

    tables: dict[str, NDArray[np.float64]]
    mass: dict[str, float]
    sensors: dict[str, float]


def _sigma(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise DispersionError(f"{where}: expected a number, got {str(value)[:40]!r}")
    if not (math.isfinite(value) and value >= 0.0):
        raise DispersionError(f"{where}: must be a finite number >= 0, got {value!r}")
    return float(value)


def load_dispersion(path: str | os.PathLike[str]) -> Dispersion:
    """A declared dispersion from its YAML file (module docstring)."""
    where = str(path)
    document = load_yaml_text(Path(path).read_text(), where, DispersionError)
    if document is None:
        document = {}
    if not isinstance(document, dict):
        raise DispersionError(f"{where}: expected a mapping of tables, mass and sensors")
    unknown = sorted(set(document) - {"tables", "mass", "sensors"})
    if unknown:
        raise DispersionError(f"{where}: unknown section {unknown[0]!r} (tables, mass, sensors)")
    parts: dict[str, dict[str, JsonValue]] = {}
    for section in ("tables", "mass", "sensors"):
        value = document.get(section) or {}
        if not isinstance(value, dict):
            raise DispersionError(f"{where}: {section} must map names to sigmas")
        parts[section] = {str(k): v for k, v in value.items()}
    tables = {}
    for name, spec in parts["tables"].items():
        if isinstance(spec, dict):
            if set(spec) == {"sigma"}:
                tables[name] = TableSpread("sigma", _sigma(spec["sigma"], f"{where}: {name}"))
            elif set(spec) == {"band"}:
                tables[name] = TableSpread("band", _sigma(spec["band"], f"{where}: {name}"))
            else:
                raise DispersionError(f"{where}: {name}: give a sigma or {{band: half-width}}")
        else:
            tables[name] = TableSpread("sigma", _sigma(spec, f"{where}: {name}"))
    mass = {name: _sigma(v, f"{where}: mass {name}") for name, v in parts["mass"].items()}
    bad = sorted(set(mass) - set(MASS_FIELDS))
    if bad:
        raise DispersionError(
            f"{where}: mass {bad[0]!r} is not a mass property ({', '.join(MASS_FIELDS)})"
        )
    sensors = {name: _sigma(v, f"{where}: sensor {name}") for name, v in parts["sensors"].items()}
    return Dispersion(tables, mass, sensors)


def _fitted_cells(database: Database, name: str) -> TableSpread | None:
    """The latest fit of table ``name`` in the history, as per-cell sigmas (None: no fit)."""
    table = database.tables[name]
    for entry in reversed(database.history):
        for edit in entry.get("edits", []):
            if edit.get("table") != name or not edit.get("cells"):
                continue
            cells, sigmas = [], []
            for cell in edit["cells"]:
                sigma = cell.get("sigma")
                if sigma is None or not math.isfinite(float(sigma)) or float(sigma) <= 0.0:
                    continue
                index = []
                for axis in table.axes:
                    at = float(cell["at"][axis.variable])
                    matches = np.flatnonzero(np.isclose(axis.values, at, rtol=0.0, atol=1e-9))
                    if not matches.size:
                        raise DispersionError(
                            f"table {name}: a fitted cell at {axis.variable} {at:g} is not on "
                            "its breakpoints"
                        )
                    index.append(int(matches[0]))
                cells.append(int(np.ravel_multi_index(tuple(index), table.values.shape)))
                sigmas.append(float(sigma))
            if cells:
                return TableSpread("cells", cells=tuple(cells), sigmas=tuple(sigmas))
    return None


def dispersion_from(model: AeroModel, declared: Dispersion | None = None) -> Dispersion:
    """The model's fitted tables dispersed by their fit's sigmas, the rest as declared.

    Raises
    ------
    DispersionError
        A declared table the model does not have, or nothing to disperse.
    """
    declared = declared or Dispersion()
    database = model.database
    unknown = sorted(set(declared.tables) - set(database.tables))
    if unknown:
        raise DispersionError(f"the model {model.name} has no table {unknown[0]!r} to disperse")
    tables: dict[str, TableSpread] = {}
    for name in sorted(database.tables):
        fitted = _fitted_cells(database, name)
        if fitted is not None:
            tables[name] = fitted
        elif name in declared.tables:
            tables[name] = declared.tables[name]
    dispersion = Dispersion(tables, dict(declared.mass), dict(declared.sensors))
    if dispersion.empty:
        raise DispersionError(
            f"nothing to disperse: the model {model.name} has no fitted sigmas in its history; "
            "declare tables, mass or sensors in a dispersion file"
        )
    return dispersion


def run_seed(seed: int, run: int) -> np.random.SeedSequence:
    """Run ``run``'s seed: ``SeedSequence(seed).spawn(n)[run]`` without spawning the others."""
    return np.random.SeedSequence(seed, spawn_key=(run,))


def draw(dispersion: Dispersion, seed: np.random.SeedSequence) -> Draw:
    """One run's dispersion from its seed (tables, then mass, then sensors, each by name)."""
    rng = np.random.default_rng(seed)
    tables = {}
    for name in sorted(dispersion.tables):
        spread = dispersion.tables[name]
        if spread.kind == "cells":
            tables[name] = rng.standard_normal(len(spread.cells)) * np.asarray(spread.sigmas)
        elif spread.kind == "band":
            tables[name] = np.array(rng.uniform(-spread.value, spread.value))
        else:
            tables[name] = np.array(rng.standard_normal() * spread.value)
    mass = {
        name: float(rng.standard_normal() * dispersion.mass[name])
        for name in sorted(dispersion.mass)
    }
    sensors = {
        name: float(rng.standard_normal() * dispersion.sensors[name])
        for name in sorted(dispersion.sensors)
    }
    return Draw(tables, mass, sensors)


def dispersed_model(
    model: AeroModel, dispersion: Dispersion, sample: Draw, parent_digest: str | None = None
) -> AeroModel:
    """The model with one run's table offsets (the base model when no table is dispersed).

    The variant is a new database version of the model's (``monte carlo``), not saved;
    ``parent_digest`` is the model database's digest when known (hashing every file of a
    database takes seconds: a Monte Carlo hashes it once, not in every run).
    """
    if not sample.tables:
        return model
    tables = {}
    for name, offset in sample.tables.items():
        table = model.database.tables[name]
        values = np.array(table.values, dtype=float)
        spread = dispersion.tables[name]
        if spread.kind == "cells":
            flat = values.reshape(-1)
            flat[list(spread.cells)] += offset
        else:
            values = values + float(offset)
        tables[name] = table.replace(values=values)
    base = model.database
    digest = parent_digest or base.digest
    description = "Monte Carlo dispersion"
    entry = {"version": "monte carlo", "parent": base.version, "description": description}
    variant = Database(
        name=base.name,
        version="monte carlo",
        description=description,
        tables={**base.tables, **tables},
        buildup=base.buildup,
        parent={"version": base.version, "digest": digest},
        history=[*base.history, {**entry, "edits": []}],
    )
    return AeroModel(variant)


def dispersed_record(record: FlightRecord, sample: Draw) -> FlightRecord:
    """The record as sensors with the run's biases would have recorded it."""
    if not sample.sensors:
        return record
    unknown = sorted(set(sample.sensors) - set(record.recorded))
    if unknown:
        raise DispersionError(f"record {record.label}: no recorded channel {unknown[0]!r} to bias")
    # a correction removes a bias; removing -b adds b, the run's sensor error
    biases = Reconstruction(
        estimates={name: ChannelEstimate(bias=-b) for name, b in sample.sensors.items()},
        consistency_rms_before={},
        consistency_rms_after={},
        units={},
        initial_state={},
    )
    return corrected_record(record, biases)


@dataclass(frozen=True)
class _Setup:
    """What every run shares (sent once per worker)."""

    model: AeroModel
    record: FlightRecord
    label: str
    aircraft: str | None
    dispersion: Dispersion
    seed: int
    kind: str
    segment_s: float | None
    channels: tuple[str, ...]
    digest: str


@dataclass(frozen=True)
class _Run:
    """One run's replay: the compared channels, and the judgement."""

    channels: NDArray[np.float64]  # len(channels) x samples
    passed: bool
    failing: tuple[str, ...]
    diverged_at: float | None


def _with_mass(flight: Flight, mass: Mapping[str, float]) -> Flight:
    if not mass:
        return flight
    base = flight.vehicle

    def vehicle(model: AeroModel) -> Vehicle:
        made = base(model)
        nominal = made.aircraft.mass
        values = {name: float(getattr(nominal, name)) + delta for name, delta in mass.items()}
        return made.with_mass(**values)

    return dataclasses.replace(flight, vehicle=vehicle)


#: The last setup a worker made the nominal flight of, and that flight (the setup is held, so
#: an identity test cannot match a new setup at a reused address).
_NOMINAL: list[tuple[_Setup, Flight]] = []


def _nominal_flight(setup: _Setup) -> Flight:
    if not _NOMINAL or _NOMINAL[0][0] is not setup:
        flight = flight_from_record(
            setup.record, label=setup.label, aircraft=setup.aircraft, models={"model": setup.model}
        )
        _NOMINAL[:] = [(setup, flight)]
    return _NOMINAL[0][1]


def montecarlo_run(setup: _Setup, run: int) -> _Run:
    """Run ``run`` (what a worker does): draw, disperse, replay, keep the channels."""
    sample = draw(setup.dispersion, run_seed(setup.seed, run))
    model = dispersed_model(setup.model, setup.dispersion, sample, setup.digest)
    models = {"model": model}
    if sample.sensors:
        record = dispersed_record(setup.record, sample)
        flight = flight_from_record(
            record, label=setup.label, aircraft=setup.aircraft, models=models
        )
    else:  # the record is the same in every run: its flight is made once per worker
        flight = _nominal_flight(setup)
    flight = _with_mass(flight, sample.mass)
    (result,) = replay_flight(
        flight,
        models,
        surface_segment_s=setup.segment_s,
        pilot_segment_s=setup.segment_s,
        channels=setup.channels,
        kinds=(setup.kind,),
    )
    values = result.frame[list(setup.channels)].to_numpy(float).T.copy()
    return _Run(values, result.passed, tuple(result.failing), result.diverged_at)


@dataclass
class MonteCarloResult:
    """N replays of one record: envelopes and the probability of leaving the tolerances.

    Attributes
    ----------
    time
        Replay time, s (from the record's start).
    channels
        The compared channels.
    runs
        Channel -> runs x samples (NaN after a run diverged).
    flight
        Channel -> the record's (undispersed) values, as the replays are judged against.
    passed, failing
        Per run: inside every judged tolerance; the channels outside (``diverged``).
    """

    label: str
    model: str
    kind: str
    segment_s: float | None
    seed: int
    dispersion: Dispersion
    time: NDArray[np.float64]
    channels: tuple[str, ...]
    runs: dict[str, NDArray[np.float64]]
    flight: dict[str, NDArray[np.float64]]
    passed: NDArray[np.bool_]
    failing: list[tuple[str, ...]]
    units: dict[str, str] = field(default_factory=dict)

    @property
    def n(self) -> int:
        """Runs."""
        return int(self.passed.size)

    def percentiles(self) -> dict[str, NDArray[np.float64]]:
        """Channel -> 3 x samples: percentiles 5, 50, 95 over the runs that did not diverge
        at that time."""
        return {
            c: np.nanpercentile(self.runs[c], PERCENTILES, axis=0) if self.n else self.runs[c]
            for c in self.channels
        }

    def probability_outside(self) -> dict[str, float]:
        """Probability of leaving the tolerances: ``"any"`` and per judged channel (or
        ``diverged``), with the binomial standard error of ``"any"`` as ``"any_sigma"``."""
        n = max(self.n, 1)
        outside = 1.0 - float(np.mean(self.passed)) if self.n else float("nan")
        by_channel: dict[str, float] = {}
        for failing in self.failing:
            for name in failing:
                by_channel[name] = by_channel.get(name, 0.0) + 1.0 / n
        return {
            "any": outside,
            "any_sigma": math.sqrt(max(outside * (1.0 - outside), 0.0) / n),
            **dict(sorted(by_channel.items())),
        }

    def frame(self) -> pd.DataFrame:
        """Envelopes as a table: time, then per channel flight, p5, p50, p95."""
        columns: dict[str, NDArray[np.float64]] = {"time": self.time}
        for channel, bands in self.percentiles().items():
            columns[f"{channel}.flight"] = self.flight[channel]
            for p, row in zip(PERCENTILES, bands, strict=True):
                columns[f"{channel}.p{p:g}"] = row
        return pd.DataFrame(columns)

    def summary(self) -> dict[str, JsonValue]:
        """JSON-friendly summary."""
        diverged = sum(1 for f in self.failing if "diverged" in f)
        return {
            "record": self.label,
            "model": self.model,
            "replay": self.kind,
            "segment_s": self.segment_s,
            "runs": self.n,
            "seed": self.seed,
            "dispersion": self.dispersion.to_dict(),
            "probability_outside": self.probability_outside(),
            "diverged_runs": diverged,
            "percentiles": list(PERCENTILES),
        }


def run_montecarlo(
    record: FlightRecord,
    model: AeroModel,
    dispersion: Dispersion,
    runs: int,
    *,
    seed: int = 0,
    label: str | None = None,
    aircraft: str | None = None,
    kind: str = "surfaces",
    segment_s: float | None = SURFACE_SEGMENT_S,
    channels: Sequence[str] = REPLAY_CHANNELS,
    executor: Executor | None = None,
    workers: int | None = None,
    batch_size: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> MonteCarloResult:
    """Replay ``record`` ``runs`` times with the model, mass and sensors dispersed.

    Parameters
    ----------
    record
        The flight record (its mass properties are the nominal ones).
    model
        The nominal model.
    dispersion
        What to disperse (:func:`dispersion_from`, :func:`load_dispersion`).
    runs
        How many replays.
    seed
        The root of every run's seed (module docstring).
    label, aircraft
        The record's name (default its own); aircraft data (default the record's).
    kind, segment_s
        ``"surfaces"`` or ``"pilot"``; segment length, s (None: the whole record).
    channels
        The channels kept and judged.
    executor, workers, batch_size
        Where the runs go (:func:`highalpha.parallel.map_batches`); the result does not
        depend on them.
    progress
        Called with the number of runs done as batches finish.
    """
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise DispersionError(f"runs must be a whole number >= 1, got {runs!r}")
    if kind not in ("surfaces", "pilot"):
        raise DispersionError(f"replay kind must be surfaces or pilot, got {kind!r}")
    label = label or record.label
    unknown = sorted(set(dispersion.sensors) - set(record.recorded))
    if unknown:
        raise DispersionError(f"record {label}: no recorded channel {unknown[0]!r} to bias")
    setup = _Setup(
        model,
        record,
        label,
        aircraft,
        dispersion,
        int(seed),
        kind,
        segment_s,
        tuple(channels),
        model.database.digest,
    )
    nominal = flight_from_record(record, label=label, aircraft=aircraft, models={"model": model})
    with executor_scope(executor, workers) as pool:
        results = map_batches(
            montecarlo_run,
            range(runs),
            pool,
            batch_size,
            shared=setup,
            names=[f"run {k}" for k in range(runs)],
            progress=progress,
            kernels=compilation.WARM_UP_KERNELS["sim"],
        )
    samples = min(r.channels.shape[1] for r in results)
    time = np.asarray(nominal.history.time[:samples], float)
    stacked = {
        c: np.stack([r.channels[i, :samples] for r in results]) for i, c in enumerate(channels)
    }
    flight = {c: np.asarray(nominal.history.channels[c][:samples], float) for c in channels}
    return MonteCarloResult(
        label=label,
        model=model.name,
        kind=kind,
        segment_s=segment_s,
        seed=int(seed),
        dispersion=dispersion,
        time=time,
        channels=tuple(channels),
        runs=stacked,
        flight=flight,
        passed=np.array([r.passed for r in results], bool),
        failing=[r.failing for r in results],
        units={c: nominal.history.units.get(c, "") for c in channels},
    )


def plot_envelopes(result: MonteCarloResult, path: str | os.PathLike[str]) -> Path:
    """One panel per channel: the 5-95 % band, the median and the flight; a PNG."""
    bands = result.percentiles()
    n = len(result.channels)
    figure = Figure(figsize=(9, 1.8 * n + 1))
    axes = figure.subplots(n, 1, sharex=True, squeeze=False)
    for axis, channel in zip(axes[:, 0], result.channels, strict=True):
        low, median, high = bands[channel]
        axis.fill_between(result.time, low, high, color="tab:blue", alpha=0.3, label="5-95 %")
        axis.plot(result.time, median, color="tab:blue", lw=1.0, label="median")
        axis.plot(result.time, result.flight[channel], color="k", lw=0.8, label="flight")
        unit = result.units.get(channel, "")
        axis.set_ylabel(f"{channel} ({unit})" if unit else channel)
        axis.grid(alpha=0.3)
    axes[0, 0].legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1, 0].set_xlabel("time (s)")
    outside = result.probability_outside()["any"]
    figure.suptitle(
        f"{result.label}: {result.n} {result.kind} replays of {result.model}, "
        f"P(outside tolerances) = {outside:.3f}",
        fontsize=9,
    )
    figure.tight_layout()
    target = Path(path)
    figure.savefig(target, dpi=110)
    return target
