"""A bundled test point recorded again: a new noise realisation, with chosen sensor errors.

The test point's truth (``truth.parquet``, at the record's sample times) goes through
:func:`~highalpha.synthetic.sensors.record_flight` with a sensor suite of the given seed; the
attitude and surface positions, which the truth file does not hold, are taken from the bundled
record. Sensor errors are then applied the way a miscalibrated channel reads, ``scale * reading
+ bias`` recorded ``shift`` samples late (the first samples repeat), so that the injected truth
of a data-compatibility check is known exactly.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from highalpha.flight import FlightRecord, read_record
from highalpha.synthetic.flight_test_point import TRUTH_FILE
from highalpha.synthetic.sensors import SensorSuite, record_flight
from highalpha.units import STANDARD_GRAVITY_FT_S2

__all__ = ["TYPICAL_BIAS", "TYPICAL_SCALE", "rerecord"]

#: Sensor biases of realistic size (project units): rate gyros 0.5 deg/s, accelerometers
#: 0.05 g, vanes 1 deg.
TYPICAL_BIAS: dict[str, float] = {
    "p": math.radians(0.5),
    "q": -math.radians(0.5),
    "r": math.radians(0.5),
    "ax": 0.05 * STANDARD_GRAVITY_FT_S2,
    "ay": -0.05 * STANDARD_GRAVITY_FT_S2,
    "az": 0.05 * STANDARD_GRAVITY_FT_S2,
    "alpha_vane": 1.0,
    "beta_vane": -1.0,
}
#: Scale factors of realistic size: vanes 5 %, airspeed 2 %.
TYPICAL_SCALE: dict[str, float] = {"alpha_vane": 1.05, "beta_vane": 0.95, "V": 1.02}


def rerecord(
    folder: str | os.PathLike[str],
    seed: int,
    *,
    bias: Mapping[str, float] | None = None,
    scale: Mapping[str, float] | None = None,
    shift: Mapping[str, int] | None = None,
) -> FlightRecord:
    """The test point in ``folder`` recorded with sensor-noise seed ``seed`` and sensor errors.

    Parameters
    ----------
    folder
        A test-point folder of a campaign (``record.parquet`` and ``truth.parquet``).
    seed
        Seed of the sensor noise and drop-outs.
    bias, scale, shift
        Channel -> bias (project units), scale factor (1.02 for +2 %), delay (samples).
    """
    folder = Path(folder)
    original = read_record(folder / "record.parquet")
    truth = pd.read_parquet(folder / TRUTH_FILE)
    frame = truth.copy()
    for name in ("phi", "theta", "psi", "dh", "da", "dr", "dlef", "dsb", "nozzle_pitch",
                 "nozzle_yaw"):  # fmt: skip
        if name in original.channels:
            frame[name] = np.interp(frame["time"], original.time, original.channels[name])
    record = record_flight(
        frame,
        SensorSuite(rate_hz=original.sample_rate, seed=seed),
        flight=original.info.flight,
        test_point=original.info.test_point,
        description=original.info.description,
    )
    if not (bias or scale or shift):
        return record
    channels = {name: np.asarray(record.channels[name], float) for name in record.recorded}
    for name in set(bias or {}) | set(scale or {}) | set(shift or {}):
        values = channels[name] * (scale or {}).get(name, 1.0) + (bias or {}).get(name, 0.0)
        delay = (shift or {}).get(name, 0)
        if delay > 0:
            values = np.concatenate([np.repeat(values[:1], delay), values[:-delay]])
        channels[name] = values
    return FlightRecord.from_arrays(
        channels,
        record.sensors,
        constants={
            n: v
            for n, v in record.constants.items()
            if not record.origin.get(n, "").startswith("aircraft data")
        },
        noise={n: float(np.max(record.noise[n])) for n in record.recorded if n in record.noise},
        lag=record.lag,
        flight=record.info.flight,
        test_point=record.info.test_point,
        description=record.info.description,
        mass_properties_from=record.mass_properties_from,
    )
