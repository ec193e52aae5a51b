"""Synthetic flight tests and campaigns: fly a truth aircraft, record it, keep the truth apart.

A *test point* is one manoeuvre flown by the test pilot with a *truth* aerodynamic database (one
that differs from the model under test), recorded by a sensor suite. Its folder holds::

    record.parquet          the FlightRecord (what the instrumentation recorded), and
    record.parquet.yaml     its channel map (units, sensor positions, noise figures)
    truth.parquet           the truth at the record's sample times: states, surfaces, thrust,
                            the six coefficients and every aerodynamic component (never read by
                            the extraction; for checking it). Read it with
                            :meth:`TestPoint.truth`: the file leaves out the surface positions
                            (the inputs file has them at the same instants) and the components
                            identically zero, and its metadata (``highalpha.layout``) says which
    inputs.parquet          the pilot's inputs (stick, pedal forces, throttle, nozzle commands) and
                            the surface positions at every simulation step (float32), for
                            replays through the FCS (``RecordedInput.from_frame(frame,
                            kind="pilot")``) or bypassing it (``kind="surfaces"``)
    test_point.json         what was flown: manoeuvre and targets, pilot gains, FCS, start (trim
                            and the initial 14-state vector), truth database name/version/digest,
                            sensor suite, simulation step, achieved ranges, the manoeuvre's checks

A *campaign* is several flights of several test points (:class:`CampaignPlan`), written as
``<campaign>/<flight>/<test point>/`` folders with a ``campaign.json`` index and the truth
database itself (``<campaign>/truth_database/``, a :class:`~highalpha.database.Database`
folder), so a demonstration can show the truth the update should find.

The bundled example, :data:`VISTA_DEMO_PLAN` (24 test points in six flights, built up from the
linear range to the departures) generated into ``highalpha/data/campaigns/vista_demo`` by
:func:`write_demo_campaign`, is flown with :func:`vista_truth_database`: the ``f16`` model
changed the two ways the 1997 F-16/VISTA low-speed flight tests found: normal force lowered
(``CZ_basic`` + 0.25, i.e. -CZ smaller) between 22.5 and 50 deg alpha, and the static rolling
moment made asymmetric (``Cl_basic`` at negative sideslip the mirror image of positive
sideslip) between 35 and 45 deg alpha.

Timing: the simulation step is 0.01 s (100 Hz), so record rates of 50, 25, 20 and 100 Hz sample
the simulation exactly (other rates are interpolated by the sensor model); the pilot acts at
20 Hz. A 40 s test point flies in well under a second once the kernels are compiled.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from collections.abc import Mapping
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import yaml

from highalpha.aero import AeroModel
from highalpha.database import Database, load_database
from highalpha.database.edits import Edit, apply_edits
from highalpha.flight.record import FlightRecord, read_record
from highalpha.sim import RecordedInput
from highalpha.synthetic.manoeuvres import (
    Manoeuvre,
    check_flight,
    fly_manoeuvre,
    manoeuvre,
    vehicle_for,
)
from highalpha.synthetic.pilot import FlownManoeuvre, PilotError
from highalpha.synthetic.sensors import SensorSuite, describe, record_flight

__all__ = [
    "CAMPAIGN_FORMAT",
    "TEST_POINT_FORMAT",
    "VISTA_DEMO_PLAN",
    "CampaignPlan",
    "GenerationError",
    "PlannedPoint",
    "TestPoint",
    "bundled_campaign",
    "generate",
    "generate_campaign",
    "load_campaign",
    "load_test_point",
    "truth_database",
    "truth_frame",
    "vista_truth_database",
    "vista_truth_edits",
    "write_demo_campaign",
]

TEST_POINT_FORMAT = "highalpha-synthetic-test-point/1"
CAMPAIGN_FORMAT = "highalpha-synthetic-campaign/1"
DEFAULT_DT = 0.01
RECORD_FILE = "record.parquet"
TRUTH_FILE = "truth.parquet"
INPUTS_FILE = "inputs.parquet"
DESCRIPTION_FILE = "test_point.json"
TRUTH_DATABASE_FOLDER = "truth_database"

#: Truth channels kept besides the components (units of the simulation history). Attitudes,
#: load factors, stability-axis CL/CD and the throttle are left out: the record or the inputs
#: file has them, and the truth file is the largest part of a campaign.
TRUTH_STATE_CHANNELS = (
    "time", "altitude", "V", "mach", "qbar", "alpha", "beta", "p", "q", "r",
    "pdot", "qdot", "rdot", "ax", "ay", "az", "dh", "da", "dr", "dlef", "dsb",
    "nozzle_pitch", "nozzle_yaw", "thrust", "xcg", "weight", "aero_flags",
    "CX", "CY", "CZ", "Cl", "Cm", "Cn",
)  # fmt: skip


#: Truth channels the inputs file holds at every simulation step (same float32 values): not
#: stored twice (:func:`_compact_truth`).
TRUTH_FROM_INPUTS = ("dh", "da", "dr", "dlef", "dsb", "nozzle_pitch", "nozzle_yaw")
#: zstd level of the Parquet files (19 of 22: 5 % smaller than 9, still fast on 1-MB files).
_ZSTD_LEVEL = 19


class GenerationError(PilotError):
    """A test point or campaign cannot be generated or read; the message names the problem."""


# --------------------------------------------------------------------------- truth database
def vista_truth_edits(normal_force_loss: float = 0.25) -> list[Edit]:
    """The two differences between flight and the F-16 low-speed model found on VISTA (1997).

    ``CZ_basic`` + ``normal_force_loss`` (CZ is positive down, so the normal force -CZ drops) for
    alpha 22.5..50 deg, blended over 5 deg outside; ``Cl_basic`` mirrored from positive to
    negative sideslip (odd parity) for alpha 35..45 deg, blended over 5 deg.
    """
    if not 0.0 <= normal_force_loss <= 1.0:
        raise GenerationError(f"normal_force_loss must be within 0..1, got {normal_force_loss!r}")
    return [
        Edit(
            "add",
            "CZ_basic",
            region={"alpha": (22.5, 50.0)},
            value=float(normal_force_loss),
            blend={"alpha": 5.0},
            reason="synthetic truth: normal force lower than the model between 22.5 and 50 deg "
            "alpha, as found in the 1997 F-16/VISTA low-speed flight tests",
        ),
        Edit(
            "mirror_sideslip",
            "Cl_basic",
            region={"alpha": (35.0, 45.0), "beta": (-30.0, 0.0)},
            blend={"alpha": 5.0},
            parity="odd",
            reason="synthetic truth: static rolling moment asymmetric, negative sideslip the "
            "mirror of positive sideslip between 35 and 45 deg alpha (1997 F-16/VISTA finding)",
        ),
    ]


def vista_truth_database(base: str | os.PathLike[str] | Database = "f16") -> Database:
    """The truth of the examples: ``base`` with :func:`vista_truth_edits` applied."""
    database = base if isinstance(base, Database) else load_database(base)
    return apply_edits(
        database,
        vista_truth_edits(),
        "synthetic VISTA truth: F-16 low-speed model with the 1997 flight-test differences",
        version=f"{database.version}-vista-truth",
    )


def _truth_model(truth: Any) -> tuple[AeroModel, dict[str, str]]:
    """An aerodynamic model of ``truth`` and its identity (name, version, digest)."""
    if isinstance(truth, AeroModel):
        database = truth.database
        model = truth
    elif isinstance(truth, Database):
        database = truth
        model = AeroModel(truth)
    elif isinstance(truth, str | os.PathLike):
        database = load_database(truth)
        model = AeroModel(database)
    else:
        raise GenerationError(
            f"truth must be a database name or folder, a Database or an AeroModel, not "
            f"{type(truth).__name__}"
        )
    identity = {
        "name": database.name,
        "version": database.version,
        "digest": database.digest,
        "description": database.description,
    }
    return model, identity


# --------------------------------------------------------------------------- one test point
def truth_frame(flown: FlownManoeuvre, times: np.ndarray, aircraft: Any = None) -> pd.DataFrame:
    """Truth states, coefficients and components at ``times`` (s) of a flight.

    Rows of the simulation are taken as they are where the times are simulation steps
    (record rates that divide the simulation rate); elsewhere channels are interpolated linearly.

    With ``aircraft`` (the flown vehicle's) whose c.g. is off the reference point laterally or
    vertically (``ycg``, ``zcg``), the moment coefficients are made those about the flight c.g.,
    ``L_aero / (qbar S b)``, ``M_aero / (qbar S cbar)``, ``N_aero / (qbar S b)`` (what an
    extraction measures): the model's build-up moves its moments along x only and the simulation
    adds ``(r_ref - r_cg) x F`` of the y, z offsets outside it, kept as the component
    ``<coefficient>.cg_offset_yz`` so that the components still sum to the total.
    """
    frame = flown.frame
    columns = [c for c in TRUTH_STATE_CHANNELS if c in frame.columns]
    columns += list(flown.history.components)
    sim_time = frame["time"].to_numpy()
    index = np.rint(times / flown.dt).astype(np.int64)
    exact = (
        np.all(np.abs(index * flown.dt - times) < 1e-9)
        and index.min() >= 0
        and index.max() < sim_time.size
    )
    offset = aircraft is not None and (aircraft.mass.ycg != 0.0 or aircraft.mass.zcg != 0.0)
    if offset:
        columns += ["L_aero", "M_aero", "N_aero"]
    if exact:
        out = frame[columns].iloc[index].reset_index(drop=True)
        out["time"] = times
    else:
        data = {"time": times}
        for name in columns[1:]:
            data[name] = np.interp(times, sim_time, frame[name].to_numpy())
        out = pd.DataFrame(data)
    if offset:
        geometry = aircraft.geometry
        force_scale = out["qbar"].to_numpy() * geometry.wing_area
        lengths = {"Cl": geometry.span, "Cm": geometry.mean_aerodynamic_chord, "Cn": geometry.span}
        for name, moment in (("Cl", "L_aero"), ("Cm", "M_aero"), ("Cn", "N_aero")):
            about_cg = out.pop(moment).to_numpy() / (force_scale * lengths[name])
            out[f"{name}.cg_offset_yz"] = about_cg - out[name].to_numpy()
            out[name] = about_cg
    return out


def _write_parquet(frame: pd.DataFrame, path: Path, metadata: Mapping[str, Any]) -> None:
    """Parquet with float32 values (time kept float64), byte-stream-split and zstd.

    Why float32: the truth and input files are most of a campaign's size, and float32's relative
    precision (6e-8: 1e-7 in a coefficient, 1e-6 lb in a stick force) is far below anything
    compared with them (extraction errors of 1e-4, sensor noise); the byte-stream-split encoding
    lets zstd compress smooth floats about twice as well. No column statistics (min/max per
    column: nothing reads them, and they are 5 % of a file).
    """

    data = {}
    for name in frame.columns:
        column = frame[name]
        if name == "aero_flags":  # bit flags: integers, exactly
            data[name] = column.to_numpy(np.float64).astype(np.int64)
        elif name == "time" or column.dtype.kind != "f":
            data[name] = column.to_numpy()
        else:
            data[name] = column.to_numpy(np.float32)
    table = pa.Table.from_pydict(data)
    meta = {**(table.schema.metadata or {}), b"highalpha": json.dumps(metadata).encode()}
    pq.write_table(
        table.replace_schema_metadata(meta),
        path,
        compression="zstd",
        compression_level=_ZSTD_LEVEL,
        use_dictionary=False,
        use_byte_stream_split=True,
        write_statistics=False,
    )


def _recompress_record(path: Path, quantised: Any) -> None:
    """Rewrite a record's Parquet file losslessly, smaller (same values, same channel map).

    :meth:`FlightRecord.write` writes Parquet with the library defaults (snappy, dictionary
    pages). The records are float64 noise: zstd of the plain values packs the quantised channels
    (a few thousand distinct steps) best, byte-stream-split the unquantised ones (noise in every
    mantissa bit, but smooth sign/exponent bytes), 35 % smaller than the defaults.
    """

    table = pq.read_table(path)
    split = [
        name
        for name, kind in zip(table.column_names, table.schema.types, strict=True)
        if str(kind) in ("double", "float") and not quantised.get(name)
    ]
    temporary = path.with_name(f".{path.name}.tmp")
    pq.write_table(
        table,
        temporary,
        compression="zstd",
        compression_level=_ZSTD_LEVEL,
        use_dictionary=False,
        use_byte_stream_split=split,
        write_statistics=False,
    )
    os.replace(temporary, path)


def _compact_truth(
    truth: pd.DataFrame, inputs: pd.DataFrame, dt: float
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """The truth frame as stored: without the channels the inputs file holds at the same
    instants (the surface positions, the same float32 values, at every simulation step) and
    without components identically zero (e.g. the speed brake's when it stays in); the layout
    says which, and :meth:`TestPoint.truth` puts them back exactly."""
    time = truth["time"].to_numpy()
    index = np.rint(time / dt).astype(np.int64)
    steps = (
        np.all(np.abs(index * dt - time) < 1e-9)
        and index.min() >= 0
        and index.max() < len(inputs)
        and np.allclose(inputs["time"].to_numpy()[index], time, atol=1e-9, rtol=0.0)
    )
    from_inputs = [
        name
        for name in TRUTH_FROM_INPUTS
        if steps
        and name in truth.columns
        and name in inputs.columns
        and np.array_equal(
            truth[name].to_numpy(np.float32), inputs[name].to_numpy(np.float32)[index]
        )
    ]
    zero = [
        name
        for name in truth.columns
        if "." in name and truth[name].dtype.kind == "f" and not np.any(truth[name].to_numpy())
    ]
    layout = {
        "columns": list(truth.columns),
        "from_inputs": from_inputs,
        "zero": zero,
        "dt_s": dt,
    }
    return truth.drop(columns=from_inputs + zero), layout


def _ranges(frame: pd.DataFrame) -> dict[str, list[float]]:
    out = {}
    for name in ("alpha", "beta", "phi", "V", "qbar", "mach", "altitude", "nz", "p", "q", "r"):
        values = frame[name].to_numpy()
        out[name] = [round(float(np.min(values)), 4), round(float(np.max(values)), 4)]
    return out


@dataclass(frozen=True)
class TestPoint:
    """A generated test point on disk (see the module docstring for its files)."""

    __test__ = False  # not a pytest class

    folder: Path
    description: dict[str, Any]

    @property
    def label(self) -> str:
        """``<flight>/<test point>``."""
        return f"{self.description['flight']}/{self.description['test_point']}"

    @property
    def record_path(self) -> Path:
        """The flight record's data file."""
        return self.folder / RECORD_FILE

    def record(self) -> FlightRecord:
        """Read the flight record (data file plus channel map)."""
        return read_record(self.record_path)

    def truth(self) -> pd.DataFrame:
        """The truth at the record's sample times (every channel of :func:`truth_frame`).

        The file leaves out what the inputs file holds and the components identically zero
        (its ``highalpha.layout`` metadata says which); they are put back here.
        """

        table = pq.read_table(self.folder / TRUTH_FILE)
        frame = table.to_pandas()
        metadata = json.loads((table.schema.metadata or {}).get(b"highalpha", b"{}"))
        layout = metadata.get("layout")
        if not layout:  # written whole
            return frame
        if layout["from_inputs"]:
            inputs = self.inputs()
            index = np.rint(frame["time"].to_numpy() / layout["dt_s"]).astype(np.int64)
            for name in layout["from_inputs"]:
                frame[name] = inputs[name].to_numpy()[index]
        for name in layout["zero"]:
            frame[name] = np.zeros(len(frame), dtype=np.float32)
        return frame[layout["columns"]]

    def inputs(self) -> pd.DataFrame:
        """Pilot inputs and surface positions at every simulation step."""
        return pd.read_parquet(self.folder / INPUTS_FILE)

    def recorded_input(self, kind: str = "pilot") -> Any:
        """The inputs as a :class:`~highalpha.sim.RecordedInput` (``"pilot"`` or ``"surfaces"``)."""

        return RecordedInput.from_frame(self.inputs(), kind=kind, source=str(self.folder))

    def manoeuvre(self) -> Manoeuvre:
        """The library manoeuvre that was flown."""
        return manoeuvre(self.description["manoeuvre"]["name"])

    def initial_state(self) -> np.ndarray:
        """The 14 simulation states at the start (for a surface replay's start)."""
        return np.asarray(self.description["start"]["state"], dtype=float)

    def __repr__(self) -> str:
        return f"TestPoint({self.label}, {self.description['manoeuvre']['name']})"


def load_test_point(folder: str | os.PathLike[str]) -> TestPoint:
    """A test point written by :func:`generate`."""
    folder = Path(folder)
    path = folder / DESCRIPTION_FILE
    if not path.is_file():
        raise GenerationError(f"{folder}: not a synthetic test point (no {DESCRIPTION_FILE})")
    description = json.loads(path.read_text(encoding="utf-8"))
    if description.get("format") != TEST_POINT_FORMAT:
        raise GenerationError(f"{path}: not a {TEST_POINT_FORMAT} description")
    return TestPoint(folder, description)


def generate(
    truth: Any,
    item: Manoeuvre | str,
    out_dir: str | os.PathLike[str],
    *,
    sensors: SensorSuite | None = None,
    rate_hz: float = 50.0,
    seed: int = 0,
    flight: str = "F01",
    test_point: str = "TP01",
    dt: float = DEFAULT_DT,
    overwrite: bool = False,
    vehicle: Any = None,
) -> TestPoint:
    """Fly one manoeuvre with the truth aircraft and write the test point's files.

    Parameters
    ----------
    truth
        Truth aerodynamics: a database name or folder, a :class:`Database` or an
        :class:`AeroModel`.
    item
        A library manoeuvre name or a :class:`Manoeuvre`.
    out_dir
        Folder of the test point (created; an existing test point is replaced only with
        ``overwrite``).
    sensors
        The instrumentation (default :class:`SensorSuite` with its noise); ``rate_hz`` and
        ``seed`` replace the suite's own.
    rate_hz, seed
        Record rate (Hz) and the noise seed.
    flight, test_point
        Labels written into the record.
    dt
        Simulation step, s.
    vehicle
        A vehicle already built for this truth and manoeuvre (campaigns reuse the compiled model).

    Returns
    -------
    TestPoint
    """
    item = manoeuvre(item)
    folder = Path(out_dir)
    if not (isinstance(rate_hz, int | float) and math.isfinite(rate_hz) and rate_hz > 0):
        raise GenerationError(f"rate_hz must be a positive number, got {rate_hz!r}")
    if folder.exists() and any(folder.iterdir()):
        if not overwrite:
            raise GenerationError(f"{folder}: exists and is not empty (pass overwrite)")
        if not (folder / DESCRIPTION_FILE).is_file():
            raise GenerationError(
                f"{folder}: not a synthetic test point; refusing to replace its contents"
            )
        shutil.rmtree(folder)
    model, identity = _truth_model(truth)
    if vehicle is None:
        vehicle = vehicle_for(item, model)
    flown = fly_manoeuvre(item, vehicle=vehicle, dt=dt)
    if not flown.completed:
        raise GenerationError(
            f"{item.name}: the flight became non-finite at t = {flown.failed_at:g} s"
        )
    checks = check_flight(item, flown)
    suite = replace(sensors or SensorSuite(), rate_hz=float(rate_hz), seed=int(seed))
    record = record_flight(
        flown.history,
        suite,
        aircraft=vehicle.aircraft,
        flight=flight,
        test_point=test_point,
        description=f"synthetic {item.name}: {item.title} (truth {identity['name']} "
        f"v{identity['version']})",
    )
    folder.mkdir(parents=True, exist_ok=True)
    record.write(folder / RECORD_FILE, overwrite=True)
    _recompress_record(folder / RECORD_FILE, suite.quantisation)
    truth_data = truth_frame(flown, np.asarray(record.time, dtype=float), vehicle.aircraft)
    inputs = flown.inputs()
    stored, layout = _compact_truth(truth_data, inputs, dt)
    _write_parquet(
        stored,
        folder / TRUTH_FILE,
        {
            "units": {c: flown.history.units.get(c, "") for c in truth_data.columns},
            "layout": layout,
        },
    )
    _write_parquet(
        inputs,
        folder / INPUTS_FILE,
        {"units": {c: flown.history.units.get(c, "deg") for c in inputs.columns}},
    )
    start = flown.history.metadata["start"]
    description = {
        "format": TEST_POINT_FORMAT,
        "flight": flight,
        "test_point": test_point,
        "manoeuvre": item.describe(),
        "truth_database": identity,
        "sensors": describe(suite),
        "simulation": {
            "dt_s": dt,
            "pilot_rate_hz": flown.history.metadata["pilot"]["gains"]["rate_hz"],
            "duration_s": item.duration_s,
            "aircraft": vehicle.aircraft.name,
            "fcs": _fcs_summary(vehicle),
            "reference_model_of_the_pilot": flown.history.metadata["pilot"]["reference_model"],
        },
        "start": {**start, "state": [float(v) for v in flown.history.states()[0]]},
        "achieved": _ranges(flown.frame),
        "checks": [
            {"check": r.check.describe(), "value": r.value, "passed": bool(r.passed)}
            for r in checks
        ],
        "files": {
            "record": RECORD_FILE,
            "channel_map": RECORD_FILE + ".yaml",
            "truth": TRUTH_FILE,
            "inputs": INPUTS_FILE,
        },
        "samples": {"record": len(record), "inputs": len(inputs)},
    }
    (folder / DESCRIPTION_FILE).write_text(
        json.dumps(description, indent=1, default=_plain) + "\n", encoding="utf-8"
    )
    return TestPoint(folder, description)


def _fcs_summary(vehicle: Any) -> dict[str, Any]:
    fcs = vehicle.fcs
    return {
        "alpha_command_above_deg": fcs.limiter_alpha2_deg,
        "alpha_limiter_slope_g_per_deg": fcs.limiter_slope2_g_per_deg,
        "spin_prevention_alpha_deg": fcs.spin_alpha_deg,
        "tv_pitch_per_dh": fcs.tv_pitch_per_dh,
        "tv_yaw_per_dr": fcs.tv_yaw_per_dr,
        "ari_max": fcs.ari_max,
        "pitch_integrator_limit_deg": fcs.pitch_integrator_limit_deg,
    }


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    return str(value)


# --------------------------------------------------------------------------- campaigns
@dataclass(frozen=True)
class PlannedPoint:
    """One test point of a campaign plan: flight and test-point labels, manoeuvre, noise seed."""

    flight: str
    test_point: str
    manoeuvre: str
    seed: int | None = None

    @property
    def folder(self) -> str:
        """Relative folder ``<flight>/<test point>``."""
        return f"{self.flight}/{self.test_point}"


@dataclass(frozen=True)
class CampaignPlan:
    """Several flights of several test points.

    Attributes
    ----------
    name, description
        Identity of the campaign.
    points
        The test points, in flying order.
    rate_hz
        Record rate of every point.
    noise
        Default sensor noise (True) or ideal sensors (False).
    seed
        Base noise seed; a point without its own seed gets ``seed + its index``.
    """

    name: str
    description: str
    points: tuple[PlannedPoint, ...]
    rate_hz: float = 50.0
    noise: bool = True
    seed: int = 0

    def __post_init__(self) -> None:
        points = tuple(p if isinstance(p, PlannedPoint) else PlannedPoint(**p) for p in self.points)
        if not points:
            raise GenerationError(f"campaign {self.name!r} has no test points")
        folders = [p.folder for p in points]
        if len(set(folders)) != len(folders):
            raise GenerationError(f"campaign {self.name!r}: repeated flight/test point labels")
        for point in points:
            manoeuvre(point.manoeuvre)  # unknown names fail here, before anything is flown
            for label in (point.flight, point.test_point):
                if not label or "/" in label or label.startswith("."):
                    raise GenerationError(f"campaign {self.name!r}: bad label {label!r}")
        object.__setattr__(self, "points", points)

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON form."""
        return {
            "name": self.name,
            "description": self.description,
            "rate_hz": self.rate_hz,
            "noise": self.noise,
            "seed": self.seed,
            "points": [
                {
                    "flight": p.flight,
                    "test_point": p.test_point,
                    "manoeuvre": p.manoeuvre,
                    **({} if p.seed is None else {"seed": p.seed}),
                }
                for p in self.points
            ],
        }

    @classmethod
    def from_dict(cls, document: Mapping[str, Any]) -> CampaignPlan:
        """From :meth:`to_dict` (or a JSON/YAML plan file's content)."""
        try:
            return cls(
                name=str(document["name"]),
                description=str(document.get("description", "")),
                points=tuple(PlannedPoint(**dict(p)) for p in document["points"]),
                rate_hz=float(document.get("rate_hz", 50.0)),
                noise=bool(document.get("noise", True)),
                seed=int(document.get("seed", 0)),
            )
        except (KeyError, TypeError) as error:
            raise GenerationError(f"campaign plan: missing or bad field ({error})") from None

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> CampaignPlan:
        """Read a plan from a ``.json`` or ``.yaml`` file."""

        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as error:
            raise GenerationError(f"{path}: cannot read the campaign plan ({error})") from None
        document = json.loads(text) if path.suffix.lower() == ".json" else yaml.safe_load(text)
        if not isinstance(document, Mapping):
            raise GenerationError(f"{path}: a campaign plan is a mapping")
        return cls.from_dict(document)


def _demo_plan() -> CampaignPlan:
    # The build-up of a high-alpha clearance: the linear range first, then towards the stall,
    # stabilised 30..40 deg with small sideslip and roll inputs before the large sideslips, the
    # post-stall points and the departures last; key points repeated (another noise seed).
    flights = {
        "F01": ("doublets-5", "doublets-10", "doublets-15", "doublets-20"),
        "F02": ("doublets-25", "wind-up-turn", "rolls-20", "sideslip-sweep-25"),
        "F03": ("doublets-30", "sideslip-sweep-30", "rolls-30", "doublets-35"),
        "F04": ("sideslip-sweep-35-pos", "sideslip-sweep-35-neg", "sideslip-sweep-35-neg",
                "rolls-40"),
        "F05": ("alpha-sweep-tv", "doublets-40", "sideslip-sweep-40", "rolls-45"),
        "F06": ("wind-up-turn-15k", "alpha-sweep-tv-15k", "departure-50", "departure-45"),
    }  # fmt: skip
    return CampaignPlan(
        name="vista_demo",
        description=(
            "Example F-16/VISTA high-alpha campaign, six flights built up as a clearance: "
            "F01 linear-range doublets at 5..20 deg alpha; F02 towards the stall (doublets at "
            "25 deg, a wind-up turn, rolls at 20 deg, a +-8 deg sideslip sweep at 25 deg); F03 "
            "stabilised 30..35 deg (doublets, a +-10 deg sideslip sweep, rolls at 30 deg); F04 "
            "the sideslip sweeps at 35 deg alpha to +5 and to -20 deg (flown twice) and rolls at "
            "40 deg; F05 post-stall (alpha sweep to 65 deg, doublets and a +-5 deg sideslip "
            "sweep at 40 deg, rolls at 45 deg); F06 another altitude (wind-up turn and alpha "
            "sweep to 60 deg at 15,000 ft) and two departures (50 and 45 deg alpha, either "
            "side); flown with the synthetic VISTA truth (normal force lowered 22.5-50 deg "
            "alpha, rolling moment mirrored at negative sideslip 35-45 deg alpha) and recorded "
            "at 50 Hz with the default instrumentation noise"
        ),
        points=tuple(
            PlannedPoint(flight, f"TP{number:02d}", name)
            for flight, names in flights.items()
            for number, name in enumerate(names, start=1)
        ),
        rate_hz=50.0,
        noise=True,
        seed=1997,
    )


#: The bundled example campaign's plan.
VISTA_DEMO_PLAN = _demo_plan()


def _campaign_folder_ok(folder: Path, overwrite: bool) -> None:
    if folder.exists() and any(folder.iterdir()):
        if not overwrite:
            raise GenerationError(f"{folder}: exists and is not empty (pass overwrite)")
        if not (folder / "campaign.json").is_file():
            raise GenerationError(
                f"{folder}: not a synthetic campaign; refusing to replace its contents"
            )
        shutil.rmtree(folder)


def generate_campaign(
    truth: Any,
    plan: CampaignPlan | str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    sensors: SensorSuite | None = None,
    overwrite: bool = False,
    dt: float = DEFAULT_DT,
) -> list[TestPoint]:
    """Fly and record every test point of a plan; write the index and the truth database.

    ``plan`` is a :class:`CampaignPlan`, a plan file, or ``"vista-demo"``. ``sensors`` (default:
    the standard suite, or ideal sensors when the plan says ``noise: false``) gets the plan's
    rate and each point's seed.
    """
    if isinstance(plan, str) and plan in ("vista-demo", "vista_demo"):
        plan = VISTA_DEMO_PLAN
    elif not isinstance(plan, CampaignPlan):
        plan = CampaignPlan.load(plan)
    folder = Path(out_dir)
    _campaign_folder_ok(folder, overwrite)
    model, identity = _truth_model(truth)
    if sensors is None:
        sensors = SensorSuite() if plan.noise else SensorSuite.ideal()
    folder.mkdir(parents=True, exist_ok=True)
    vehicles: dict[tuple, Any] = {}
    points = []
    for index, point in enumerate(plan.points):
        item = manoeuvre(point.manoeuvre)
        key = tuple(sorted(dict(item.fcs).items()))
        if key not in vehicles:
            vehicles[key] = vehicle_for(item, model)
        seed = point.seed if point.seed is not None else plan.seed + index
        points.append(
            generate(
                model,
                item,
                folder / point.flight / point.test_point,
                sensors=sensors,
                rate_hz=plan.rate_hz,
                seed=seed,
                flight=point.flight,
                test_point=point.test_point,
                dt=dt,
                vehicle=vehicles[key],
            )
        )
    database = model.database
    database.save(folder / TRUTH_DATABASE_FOLDER)
    index_document = {
        "format": CAMPAIGN_FORMAT,
        "plan": plan.to_dict(),
        "truth_database": {**identity, "folder": TRUTH_DATABASE_FOLDER},
        "sensors": describe(replace(sensors, rate_hz=plan.rate_hz)),
        "test_points": [
            {
                "flight": p.description["flight"],
                "test_point": p.description["test_point"],
                "folder": f"{p.description['flight']}/{p.description['test_point']}",
                "manoeuvre": p.description["manoeuvre"]["name"],
                "title": p.description["manoeuvre"]["title"],
                "duration_s": p.description["manoeuvre"]["duration_s"],
                "alpha_deg": p.description["achieved"]["alpha"],
                "beta_deg": p.description["achieved"]["beta"],
                "checks_passed": all(c["passed"] for c in p.description["checks"]),
            }
            for p in points
        ],
    }
    (folder / "campaign.json").write_text(
        json.dumps(index_document, indent=1, default=_plain) + "\n", encoding="utf-8"
    )
    return points


def load_campaign(folder: str | os.PathLike[str]) -> tuple[dict[str, Any], list[TestPoint]]:
    """The index document and the test points of a campaign folder."""
    folder = Path(folder)
    path = folder / "campaign.json"
    if not path.is_file():
        raise GenerationError(f"{folder}: not a synthetic campaign (no campaign.json)")
    document = json.loads(path.read_text(encoding="utf-8"))
    if document.get("format") != CAMPAIGN_FORMAT:
        raise GenerationError(f"{path}: not a {CAMPAIGN_FORMAT} index")
    points = [load_test_point(folder / entry["folder"]) for entry in document["test_points"]]
    return document, points


def bundled_campaign(name: str = "vista_demo") -> Path:
    """Folder of a campaign shipped with the package."""
    root = Path(str(resources.files("highalpha") / "data" / "campaigns"))
    folder = root / name
    if not (folder / "campaign.json").is_file():
        known = sorted(p.name for p in root.iterdir()) if root.is_dir() else []
        listed = ", ".join(known) or "none"
        raise GenerationError(f"no bundled campaign {name!r} (bundled: {listed})")
    return folder


def write_demo_campaign(out_dir: str | os.PathLike[str] | None = None, overwrite: bool = False):
    """Generate the bundled example (default: into the package's ``data/campaigns/vista_demo``)."""
    if out_dir is None:
        out_dir = Path(str(resources.files("highalpha") / "data" / "campaigns")) / "vista_demo"
    return generate_campaign(vista_truth_database(), VISTA_DEMO_PLAN, out_dir, overwrite=overwrite)


# --------------------------------------------------------------------------- commands
def truth_database(truth_db: str | os.PathLike[str]) -> Database:
    """A truth given by name: ``vista-truth`` (the example truth), a bundled name or a folder."""
    if str(truth_db) in ("vista-truth", "vista_truth"):
        return vista_truth_database()
    return load_database(truth_db)
