"""Assembling a flight record: units converted, load checks run, quantities derived or defaulted.

Shared by :func:`~highalpha.flight.record.read_record` (a data file and its channel map) and
:meth:`~highalpha.flight.record.FlightRecord.from_arrays` (arrays in memory).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from highalpha.aircraft import load_aircraft
from highalpha.flight import checks
from highalpha.flight.channels import (
    DERIVABLE,
    MASS_PROPERTY_QUANTITIES,
    QUANTITIES,
    REQUIRED,
    ChannelMap,
    channel_conversion,
    conversion,
)
from highalpha.flight.derivations import DERIVATIONS, Sigma
from highalpha.flight.errors import FlightRecordError, MissingChannelError, RecordFileError

__all__ = ["assemble"]


def assemble(
    mapping: ChannelMap,
    raw_columns: Mapping[str, NDArray[np.float64]],
    label: str,
    gap_tolerance: float,
    array_noise: Mapping[str, NDArray[np.float64]],
    source: Path | None = None,
) -> dict[str, object]:
    """The fields of a :class:`~highalpha.flight.record.FlightRecord` from a channel map and the
    raw columns it describes (by quantity): converted, checked and completed.

    Parameters
    ----------
    mapping
        The channel map (units, scale and offset, noise, lags, constants, sensors, identity).
    raw_columns
        Quantity -> column values as recorded.
    label
        Names the record in error messages.
    gap_tolerance
        Relative deviation of a sample interval that counts as a gap.
    array_noise
        Per-sample 1-sigma noise (in the channel's unit), where given as arrays.
    source
        The data file read, if any.

    Raises
    ------
    FlightRecordError
        A one-line error: lengths differ, time not strictly increasing, required quantities
        neither recorded nor derivable, inertias not positive definite.
    """
    if "time" not in raw_columns:
        raise MissingChannelError(f"{label}: no time channel (quantity 'time')")
    lengths = {name: values.size for name, values in raw_columns.items()}
    if len(set(lengths.values())) > 1:
        raise RecordFileError(f"{label}: channels differ in length: {lengths}")

    channels: dict[str, NDArray[np.float64]] = {}
    noise: dict[str, Sigma] = {}
    lag: dict[str, float] = {}
    origin: dict[str, str] = {}
    for name, spec in mapping.channels.items():
        if spec.lag is not None:
            lag[name] = float(spec.lag)
        convert = channel_conversion(spec.unit, name)
        scaled = (
            raw_columns[name] * spec.scale + spec.offset
            if (spec.scale != 1.0 or spec.offset != 0.0)
            else raw_columns[name]
        )
        channels[name] = np.asarray(convert(scaled), dtype=float)
        if name in array_noise:
            noise[name] = np.abs(convert.factor) * np.broadcast_to(
                array_noise[name], channels[name].shape
            ).astype(float)
        elif spec.noise is not None:
            noise[name] = abs(convert.factor) * spec.noise
        where = f"column {spec.column!r} [{spec.unit}]"
        if spec.scale != 1.0 or spec.offset != 0.0:
            where += f" x {spec.scale:g} + {spec.offset:g}"
        origin[name] = where
    recorded = tuple(channels)

    time = channels["time"]
    checks.check_time(time, label)
    interval = checks.nominal_interval(time)
    report = checks.CheckReport(
        samples=int(time.size),
        nominal_interval=interval,
        declared_sample_rate=mapping.sample_rate,
        gap_tolerance=gap_tolerance,
    )
    report.gaps = checks.find_gaps(time, interval, gap_tolerance)
    if mapping.sample_rate is not None:
        measured = 1.0 / interval
        if abs(measured / mapping.sample_rate - 1.0) > gap_tolerance:
            report.notes.append(
                f"declared sample rate {mapping.sample_rate:g} Hz but the time channel gives "
                f"{measured:.6g} Hz (the measured rate is used)"
            )

    constants: dict[str, float] = {}
    for name, spec in mapping.constants.items():
        convert = conversion(spec.unit, name)
        constants[name] = float(convert(spec.value))
        if spec.noise is not None:
            noise[name] = abs(convert.factor) * spec.noise
        origin[name] = f"constant {spec.value:.10g} {spec.unit}"

    derived: dict[str, str] = {}
    if mapping.mass_properties_from == "aircraft":
        aircraft = load_aircraft(mapping.aircraft or "f16")
        values = {
            "weight": aircraft.mass.weight,
            "xcg": aircraft.mass.xcg,
            "ycg": aircraft.mass.ycg,
            "zcg": aircraft.mass.zcg,
            "Ixx": aircraft.mass.ixx,
            "Iyy": aircraft.mass.iyy,
            "Izz": aircraft.mass.izz,
            "Ixz": aircraft.mass.ixz,
        }
        for name in MASS_PROPERTY_QUANTITIES:
            if name not in channels and name not in constants:
                constants[name] = float(values[name])
                unit = QUANTITIES[name].unit
                how = f"aircraft data {aircraft.name} (nominal {values[name]:g} {unit})"
                origin[name] = how
                derived[name] = how

    # Derive what physics allows, until nothing changes.
    changed = True
    while changed:
        changed = False
        for rule in DERIVATIONS:
            if rule.target in channels or rule.target in constants:
                continue
            if not all(name in channels or name in constants for name in rule.inputs):
                continue
            inputs = [
                channels[name] if name in channels else np.full(time.size, constants[name])
                for name in rule.inputs
            ]
            with np.errstate(invalid="ignore", divide="ignore"):
                channels[rule.target] = rule.function(*inputs)
                sigma = rule.propagate_noise(inputs, [noise.get(n) for n in rule.inputs])
            if sigma is not None:
                noise[rule.target] = sigma
            derived[rule.target] = rule.how
            origin[rule.target] = f"derived: {rule.how}"
            changed = True

    missing_required = [
        name
        for name, q in QUANTITIES.items()
        if q.requirement == REQUIRED and name not in channels and name not in constants
    ]
    missing_derivable = [
        name
        for name, q in QUANTITIES.items()
        if q.requirement == DERIVABLE and name not in channels and name not in constants
    ]
    if missing_required or missing_derivable:
        parts = []
        if missing_required:
            parts.append("missing required " + ", ".join(missing_required))
        for name in missing_derivable:
            ways = " or ".join("+".join(rule.inputs) for rule in DERIVATIONS if rule.target == name)
            parts.append(f"{name} not recorded and not derivable (needs {ways})")
        hint = ""
        if any(n in MASS_PROPERTY_QUANTITIES for n in missing_required):
            hint = " (mass properties may be constants, or mass_properties_from: aircraft)"
        raise MissingChannelError(f"{label}: " + "; ".join(parts) + hint)

    defaulted: dict[str, float] = {}
    for name, q in QUANTITIES.items():
        if q.default is not None and name not in channels and name not in constants:
            defaulted[name] = q.default
            origin[name] = f"default {q.default:g} {q.unit} (not recorded)"

    valid: dict[str, NDArray[np.bool_]] = {}
    in_range: dict[str, NDArray[np.bool_]] = {}
    for name, values in channels.items():
        valid[name] = np.isfinite(values)
        report.dropouts += checks.find_dropouts(name, values)
        if name not in QUANTITIES:  # a pass-through channel: no range known
            continue
        q = QUANTITIES[name]
        inside, flag = checks.flag_range(name, values, q.low, q.high, q.unit)
        in_range[name] = inside
        if flag is not None:
            report.range_flags.append(flag)
    for name, value in constants.items():
        q = QUANTITIES[name]
        if not q.low <= value <= q.high:
            report.notes.append(
                f"{name}: constant {value:g} {q.unit} is outside {q.low:g}..{q.high:g}"
            )

    metadata: dict[str, object] = {
        "aircraft": mapping.aircraft,
        "flight": mapping.flight,
        "test_point": mapping.test_point,
        "description": mapping.description,
        "source": None if source is None else str(source),
        "channel_map": None if mapping.source is None else str(mapping.source),
    }
    if mapping.corrections:  # sensor errors already removed (data-compatibility check)
        metadata["corrections"] = dict(mapping.corrections)
    # Mass properties must describe a real body: check where they are constants.
    _check_inertia_constants(constants, label)
    return dict(
        channels=channels,
        units={
            name: QUANTITIES[name].unit if name in QUANTITIES else mapping.channels[name].unit
            for name in channels
        },
        metadata=metadata,
        constants=constants,
        sensors=mapping.sensors,
        noise=noise,
        lag=lag,
        origin=origin,
        recorded=recorded,
        derived=derived,
        defaulted=defaulted,
        valid=valid,
        in_range=in_range,
        report=report,
        mass_properties_from=mapping.mass_properties_from,
    )


def _check_inertia_constants(constants: Mapping[str, float], label: str) -> None:
    names = ("Ixx", "Iyy", "Izz", "Ixz")
    if not all(n in constants for n in names):
        return
    ixx, iyy, izz, ixz = (constants[n] for n in names)
    tensor = np.array([[ixx, 0.0, -ixz], [0.0, iyy, 0.0], [-ixz, 0.0, izz]])
    principal = np.linalg.eigvalsh(tensor)
    if not (principal[0] > 0.0 and math.isfinite(principal[2])):
        raise FlightRecordError(
            f"{label}: inertias Ixx={ixx:g}, Iyy={iyy:g}, Izz={izz:g}, Ixz={ixz:g} slug ft^2 "
            "are not positive definite"
        )
