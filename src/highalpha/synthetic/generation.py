"""Generate one synthetic test point: fly a manoeuvre with the truth, record it, write it.

Timing: the simulation step is 0.01 s (100 Hz), so record rates of 50, 25, 20 and 100 Hz sample
the simulation exactly (other rates are interpolated by the sensor model); the pilot acts at
20 Hz.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from highalpha.jsonvalue import JsonValue
from highalpha.sim.vehicle import Vehicle
from highalpha.synthetic.checks import evaluate_checks
from highalpha.synthetic.errors import GenerationError
from highalpha.synthetic.flight_test_point import (
    DESCRIPTION_FILE,
    INPUTS_FILE,
    RECORD_FILE,
    TEST_POINT_FORMAT,
    TRUTH_FILE,
    TestPoint,
)
from highalpha.synthetic.manoeuvre_definition import Manoeuvre
from highalpha.synthetic.manoeuvres import fly_manoeuvre, manoeuvre, vehicle_for
from highalpha.synthetic.sensors import SensorSuite, describe, record_flight
from highalpha.synthetic.storage import compact_truth, recompress_record, write_float32_parquet
from highalpha.synthetic.truth import Truth, truth_frame, truth_model

__all__ = ["DEFAULT_DT", "generate", "json_fallback"]

DEFAULT_DT = 0.01


def _achieved_ranges(frame: pd.DataFrame) -> dict[str, list[float]]:
    out = {}
    for name in ("alpha", "beta", "phi", "V", "qbar", "mach", "altitude", "nz", "p", "q", "r"):
        values = frame[name].to_numpy()
        out[name] = [round(float(np.min(values)), 4), round(float(np.max(values)), 4)]
    return out


def generate(
    truth: Truth,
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
    vehicle: Vehicle | None = None,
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
    model, identity = truth_model(truth)
    if vehicle is None:
        vehicle = vehicle_for(item, model)
    flown = fly_manoeuvre(item, vehicle=vehicle, dt=dt)
    if not flown.completed:
        raise GenerationError(
            f"{item.name}: the flight became non-finite at t = {flown.failed_at:g} s"
        )
    checks = evaluate_checks(item.checks, flown)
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
    recompress_record(folder / RECORD_FILE, suite.quantisation)
    truth_data = truth_frame(flown, np.asarray(record.time, dtype=float), vehicle.aircraft)
    inputs = flown.inputs()
    stored, layout = compact_truth(truth_data, inputs, dt)
    write_float32_parquet(
        stored,
        folder / TRUTH_FILE,
        {
            "units": {c: flown.history.units.get(c, "") for c in truth_data.columns},
            "layout": layout,
        },
    )
    write_float32_parquet(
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
        "achieved": _achieved_ranges(flown.frame),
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
        json.dumps(description, indent=1, default=json_fallback) + "\n", encoding="utf-8"
    )
    return TestPoint(folder, description)


def _fcs_summary(vehicle: Vehicle) -> dict[str, JsonValue]:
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


def json_fallback(value: object) -> JsonValue:
    """JSON value of what :func:`json.dumps` cannot write: numpy scalars and arrays as numbers
    and lists, anything else (paths...) as its string."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)
