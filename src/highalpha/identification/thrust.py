"""Thrust of each slice of a flight record: recorded, or the engine model from power or throttle."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numba
import numpy as np
from numpy.typing import NDArray

from highalpha.aircraft import AircraftData, F16Engine
from highalpha.aircraft.engine import commanded_power, power_level_step
from highalpha.flight.derivations import Sigma
from highalpha.flight.errors import MissingChannelError
from highalpha.flight.record import FlightRecord
from highalpha.identification.result import FLAG_ENGINE_CLAMPED, FLAG_NO_THRUST

__all__ = ["power_history", "thrust_per_slice"]


@numba.njit(cache=True)
def power_history(time, throttle, out):
    """Stevens & Lewis power level along the record from the throttle, starting steady.

    The command is held over each interval (a NaN throttle holds the previous one); intervals
    longer than 0.02 s are integrated in sub-steps so that RK4 stays accurate across gaps.
    """
    command = np.nan
    for k in range(throttle.shape[0]):
        if math.isfinite(throttle[k]):
            command = commanded_power(throttle[k])
            break
    power = command
    for k in range(throttle.shape[0]):
        out[k] = power
        if math.isfinite(throttle[k]):
            command = commanded_power(throttle[k])
        if k + 1 < throttle.shape[0]:
            dt = time[k + 1] - time[k]
            steps = int(dt / 0.02 - 1e-9) + 1
            for _ in range(steps):
                power = power_level_step(power, command, dt / steps)


def thrust_per_slice(
    record: FlightRecord,
    engine: F16Engine | None,
    aircraft: AircraftData,
    noise: Mapping[str, Sigma],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64], str]:
    """Thrust (lbf), its 1-sigma, flags per slice and where the thrust came from.

    A recorded thrust (channel or constant) is used as it is, with its noise figure; otherwise
    the engine model (``engine``, else the aircraft's) gives it from the recorded power, or from
    the throttle through the power lag (:func:`power_history`), at the recorded altitude and Mach.
    """
    n = len(record)
    flags = np.zeros(n, dtype=np.int64)
    if "thrust" in record.channels or "thrust" in record.constants:
        thrust = record.get("thrust")
        sigma = noise.get("thrust", record.sigma("thrust"))
        return thrust, np.broadcast_to(np.asarray(sigma, float), (n,)), flags, "recorded"
    if not (record.has("power") or record.has("throttle")):
        raise MissingChannelError(
            f"record {record.label}: no thrust channel, and no power or throttle for the engine "
            "model"
        )
    for name in ("altitude", "mach"):
        if not record.has(name):
            raise MissingChannelError(
                f"record {record.label}: the engine model needs {name} (thrust is not recorded)"
            )
    if engine is None:
        engine = aircraft.make_engine()
    if "power" in record.channels or "power" in record.constants:
        power = record.get("power")
        source = f"engine model {engine!r} from recorded power"
    else:
        throttle = np.ascontiguousarray(record.get("throttle"), dtype=float)
        power = np.empty(n)
        power_history(np.ascontiguousarray(record.time), throttle, power)
        power[~np.isfinite(throttle)] = np.nan
        source = (
            f"engine model {engine!r} from throttle through the power lag (steady start at "
            "the first throttle)"
        )
    altitude = record.get("altitude")
    mach = record.get("mach")
    usable = np.isfinite(altitude) & np.isfinite(mach) & (power >= 0.0) & (power <= 100.0)
    thrust = np.full(n, np.nan)
    if usable.any():
        thrust[usable] = engine.thrust(power[usable], altitude[usable], mach[usable])
        clamped = np.zeros(n, bool)
        clamped[usable] = ~engine.in_table_range(altitude[usable], mach[usable])
        flags[clamped] |= FLAG_ENGINE_CLAMPED
    flags[~usable] |= FLAG_NO_THRUST
    sigma = np.broadcast_to(np.asarray(noise.get("thrust", 0.0), float), (n,))
    return thrust, sigma, flags, source
