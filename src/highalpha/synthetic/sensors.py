"""Synthetic flight tests: what a flight-test instrumentation system would record of a flight.

No real F-16/VISTA flight data is public, so the project flies its simulation with a "truth"
database and records it the way an instrumented aircraft would: vanes and an airspeed probe on
a nose boom, an accelerometer package away from the c.g., rate gyros, surface position
transducers, an engine thrust estimate, all sampled at the data system's rate with noise,
bias, first-order lag, quantisation and occasional drop-outs. The result is a
:class:`~highalpha.flight.FlightRecord` (data file plus channel map) that the extraction and
Overdrive read like any flight record; the truth coefficients and components are kept apart.

Sensor positions are in the aircraft reference frame (ft, origin at the 0.35 cbar moment
reference point, x forward, y right, z down); the defaults are typical of an F-16 flight-test
installation (nose boom about 20 ft ahead of the reference, accelerometer package in the
avionics bay near the c.g.).

Lever arms are from the c.g. in all three axes, ``r = sensor - (xcg, ycg, zcg)``, the c.g. at
``((xref - xcg) cbar, ycg, zcg)``: ``xcg`` from the truth history, ``ycg``, ``zcg`` from it when it
has them, else from the aircraft's mass properties (which a vehicle built with a lateral or
vertical c.g. offset carries). The accelerometer reads ``f_cg + omegadot x r + omega x (omega x
r)``, the vanes and the probe the flow of ``v_cg + omega x r``
(:func:`~highalpha.flight.airdata.flow_at_sensors`). The truth's ``ax, ay, az`` are the specific
force at the c.g.: the simulation's own ``*_sensor`` channels (already moved to *its* sensor
position) are not used, so the transfer is made once. The record carries the c.g. (``xcg``
channel, ``ycg``, ``zcg`` channels or constants) and the inertias the truth was flown with, so
that the extraction moves the readings back with the same lever arms.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from highalpha.aircraft import AircraftData, load_aircraft
from highalpha.flight.airdata import flow_at_sensors
from highalpha.flight.record import FlightRecord
from highalpha.jsonvalue import JsonValue
from highalpha.sim.history import History
from highalpha.units import STANDARD_GRAVITY_FT_S2

G0 = STANDARD_GRAVITY_FT_S2

#: 1-sigma noise of a typical flight-test instrumentation system (project units).
DEFAULT_NOISE = {
    "alpha_vane": 0.1,  # deg
    "beta_vane": 0.1,  # deg
    "V": 0.5,  # ft/s
    "altitude": 3.0,  # ft
    "p": 0.002,  # rad/s (about 0.1 deg/s)
    "q": 0.002,
    "r": 0.002,
    "ax": 0.01 * G0,  # ft/s^2 (0.01 g)
    "ay": 0.01 * G0,
    "az": 0.01 * G0,
    "dh": 0.05,  # deg
    "da": 0.05,
    "dr": 0.05,
    "thrust": 150.0,  # lbf (engine model estimate)
}
#: Quantisation steps of the data system (project units).
DEFAULT_QUANTISATION = {
    "alpha_vane": 0.01,
    "beta_vane": 0.01,
    "p": 1e-4,
    "q": 1e-4,
    "r": 1e-4,
    "ax": 0.001 * G0,
    "ay": 0.001 * G0,
    "az": 0.001 * G0,
    "dh": 0.01,
    "da": 0.01,
    "dr": 0.01,
}
#: First-order lags (s): vanes and pressure lines are the slow ones.
DEFAULT_LAG = {"alpha_vane": 0.02, "beta_vane": 0.02, "V": 0.05, "altitude": 0.1}
DEFAULT_POSITIONS = {
    "accelerometer": (1.5, 0.3, 0.8),
    "alpha_vane": (20.5, -0.6, 0.3),
    "beta_vane": (20.0, 0.6, -0.3),
    "airspeed_probe": (22.0, 0.0, 0.0),
}
SURFACES = ("dh", "da", "dr", "dlef", "dsb", "nozzle_pitch", "nozzle_yaw")


class SyntheticFlightError(ValueError):
    """A synthetic record cannot be made (missing truth channels, bad sensor settings)."""


@dataclass(frozen=True)
class SensorSuite:
    """The instrumentation of a synthetic flight test.

    Attributes
    ----------
    rate_hz
        Sampling rate of the data system.
    positions
        Sensor -> (x, y, z) in ft, aircraft reference frame.
    noise, bias, lag, quantisation
        Per recorded quantity (project units; lag in s). Missing entries mean none.
    dropout_rate
        Expected drop-outs per minute of record (runs of NaN in one channel).
    dropout_samples
        Length of a drop-out (samples).
    seed
        Random seed: the same seed gives the same record.
    """

    rate_hz: float = 50.0
    positions: Mapping[str, tuple[float, float, float]] = field(
        default_factory=lambda: dict(DEFAULT_POSITIONS)
    )
    noise: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_NOISE))
    bias: Mapping[str, float] = field(default_factory=dict)
    lag: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_LAG))
    quantisation: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_QUANTISATION))
    dropout_rate: float = 0.5
    dropout_samples: int = 3
    seed: int = 0

    @classmethod
    def ideal(cls, rate_hz: float = 50.0) -> SensorSuite:
        """Perfect sensors (no noise, bias, lag, quantisation or drop-out), same positions."""
        return cls(rate_hz=rate_hz, noise={}, bias={}, lag={}, quantisation={}, dropout_rate=0.0)


def first_order_lag(values: np.ndarray, tau: float, dt: float) -> np.ndarray:
    """First-order lag ``tau y' = x - y`` of a signal linear between its samples, started steady.

    The exact solution over one interval with ``x`` going linearly from ``x[k-1]`` to ``x[k]``
    (``a = exp(-dt / tau)``)::

        y[k] = a y[k-1] + (1 - a) x[k-1] + (x[k] - x[k-1]) (1 - tau (1 - a) / dt)

    so that the record is what a continuous sensor of time constant ``tau`` reads, and
    ``x = y + tau y'`` (the extraction's compensation) holds for it. (The zero-order-hold form
    ``a y[k-1] + (1 - a) x[k]`` would lead the continuous lag by about ``dt / 2``.)
    """
    if tau <= 0:
        return values
    a = math.exp(-dt / tau)
    ramp = 1.0 - tau * (1.0 - a) / dt
    out = np.empty_like(values)
    state = values[0]
    previous = values[0]
    for k, x in enumerate(values):
        state = a * state + (1.0 - a) * previous + (x - previous) * ramp
        out[k] = state
        previous = x
    return out


def record_flight(
    truth: History | pd.DataFrame,
    sensors: SensorSuite | None = None,
    *,
    aircraft: AircraftData | None = None,
    flight: str = "",
    test_point: str = "",
    description: str = "",
) -> FlightRecord:
    """Sample a simulated time history with a sensor suite into a :class:`FlightRecord`.

    Parameters
    ----------
    truth
        A simulation history (``highalpha.sim.History`` or a DataFrame-like with its channels:
        time, alpha, beta, V, altitude, p, q, r, pdot, qdot, rdot, ax, ay, az (specific force at
        the c.g., ft/s^2), surfaces, thrust, weight, xcg; optionally ycg, zcg in ft).
    sensors
        The instrumentation (default :class:`SensorSuite`).
    aircraft
        Aircraft data (geometry for the c.g. position; mass properties for the inertias and,
        unless the history has them, ycg and zcg); the F-16 when omitted.
    """

    sensors = sensors or SensorSuite()
    aircraft = aircraft or load_aircraft("f16")
    frame = getattr(truth, "frame", truth)
    needed = (
        "time",
        "alpha",
        "beta",
        "V",
        "altitude",
        "p",
        "q",
        "r",
        "pdot",
        "qdot",
        "rdot",
        "ax",
        "ay",
        "az",
        "dh",
        "da",
        "dr",
        "thrust",
        "xcg",
        "weight",
    )
    missing = [c for c in needed if c not in frame]
    if missing:
        raise SyntheticFlightError(f"truth history lacks channels {missing}")
    rng = np.random.default_rng(sensors.seed)
    t_sim = np.asarray(frame["time"], float)
    if t_sim.size < 2:
        raise SyntheticFlightError("truth history has fewer than two samples")
    dt = 1.0 / sensors.rate_hz
    time = np.arange(t_sim[0], t_sim[-1] + 1e-9, dt)

    def at(name: str) -> np.ndarray:
        return np.interp(time, t_sim, np.asarray(frame[name], float))

    geometry = aircraft.geometry
    xcg = at("xcg")
    # lateral and vertical c.g. offsets: the truth's channels, else the aircraft's (ft)
    offsets = {
        name: at(name) if name in frame else np.full_like(xcg, getattr(aircraft.mass, name))
        for name in ("ycg", "zcg")
    }
    cg = np.stack(
        [
            (geometry.moment_reference_xcg - xcg) * geometry.mean_aerodynamic_chord,
            offsets["ycg"],
            offsets["zcg"],
        ],
        axis=1,
    )

    def arm(sensor: str) -> np.ndarray:
        return np.asarray(sensors.positions[sensor], float)[None, :] - cg

    alpha, beta, V = at("alpha"), at("beta"), at("V")
    p, q, r = at("p"), at("q"), at("r")
    omega = np.stack([p, q, r], axis=1)
    omega_dot = np.stack([at("pdot"), at("qdot"), at("rdot")], axis=1)
    specific = np.stack([at("ax"), at("ay"), at("az")], axis=1)
    # What an accelerometer away from the c.g. reads: f + omega_dot x r + omega x (omega x r).
    lever = np.broadcast_to(arm("accelerometer"), specific.shape)
    accelerometer = specific + np.cross(omega_dot, lever) + np.cross(omega, np.cross(omega, lever))
    alpha_vane, beta_vane, v_probe = flow_at_sensors(
        V,
        alpha,
        beta,
        p,
        q,
        r,
        arm("alpha_vane"),
        arm("beta_vane"),
        arm("airspeed_probe") if "airspeed_probe" in sensors.positions else None,
    )
    channels = {
        "time": time,
        "alpha_vane": alpha_vane,
        "beta_vane": beta_vane,
        "V": v_probe if v_probe is not None else V,
        "altitude": at("altitude"),
        "p": p,
        "q": q,
        "r": r,
        "ax": accelerometer[:, 0],
        "ay": accelerometer[:, 1],
        "az": accelerometer[:, 2],
        "thrust": at("thrust"),
        "weight": at("weight"),
        "xcg": xcg,
    }
    constants = {}
    for name in ("ycg", "zcg"):
        if name in frame:
            channels[name] = offsets[name]
        else:
            constants[name] = float(getattr(aircraft.mass, name))
    # the inertias the truth was flown with (the record must not fall back on another aircraft's)
    for name, attribute in (("Ixx", "ixx"), ("Iyy", "iyy"), ("Izz", "izz"), ("Ixz", "ixz")):
        constants[name] = float(getattr(aircraft.mass, attribute))
    for name in SURFACES:
        if name in frame:
            channels[name] = at(name)
    for name in ("phi", "theta", "psi"):
        if name in frame:
            channels[name] = at(name)
    # Sensor errors, in the order a real chain applies them: lag, bias, noise, quantisation.
    for name, values in list(channels.items()):
        if name == "time":
            continue
        values = first_order_lag(values, float(sensors.lag.get(name, 0.0)), dt)
        values = values + float(sensors.bias.get(name, 0.0))
        sigma = float(sensors.noise.get(name, 0.0))
        if sigma > 0:
            values = values + rng.normal(0.0, sigma, values.size)
        step = float(sensors.quantisation.get(name, 0.0))
        if step > 0:
            values = np.round(values / step) * step
        channels[name] = values
    _dropouts(channels, sensors, rng, time.size)  # the record's load checks report them
    positions = {k: list(v) for k, v in sensors.positions.items()}
    # Every channel declares its white noise, zero included (a declared zero is a noise-free
    # channel; an absent figure would mean unknown); quantisation counts as uniform noise of
    # step / sqrt(12).
    noise = {
        name: float(
            np.hypot(
                sensors.noise.get(name, 0.0), sensors.quantisation.get(name, 0.0) / np.sqrt(12.0)
            )
        )
        for name in channels
        if name != "time"
    }
    noise |= dict.fromkeys(constants, 0.0)
    # the lags are declared too (a data system documents its sensors' time constants)
    lags = {name: float(tau) for name, tau in sensors.lag.items() if name in channels and tau > 0}
    return FlightRecord.from_arrays(
        channels,
        sensors={"unit": "ft", "reference": "aircraft", **positions},
        constants=constants,
        noise=noise,
        lag=lags,
        aircraft="f16",
        flight=flight,
        test_point=test_point,
        description=description or "synthetic flight test (simulation with a truth database)",
        mass_properties_from="aircraft",
    )


def _dropouts(
    channels: dict[str, np.ndarray], sensors: SensorSuite, rng: np.random.Generator, n: int
) -> list[tuple[str, int]]:
    """Blank short runs of samples in random channels; returns (channel, first sample)."""
    minutes = n / sensors.rate_hz / 60.0
    count = rng.poisson(sensors.dropout_rate * minutes) if sensors.dropout_rate > 0 else 0
    candidates = [
        c for c in ("alpha_vane", "beta_vane", "p", "q", "r", "ax", "ay", "az") if c in channels
    ]
    events = []
    for _ in range(count):
        name = candidates[rng.integers(len(candidates))]
        start = int(rng.integers(0, max(n - sensors.dropout_samples, 1)))
        channels[name][start : start + sensors.dropout_samples] = np.nan
        events.append((name, start))
    return events


def describe(sensors: SensorSuite) -> dict[str, JsonValue]:
    """The sensor suite as plain data (for a record's description and provenance)."""
    return {
        "rate_hz": sensors.rate_hz,
        "positions_ft": {k: list(v) for k, v in sensors.positions.items()},
        "noise": dict(sensors.noise),
        "bias": dict(sensors.bias),
        "lag_s": dict(sensors.lag),
        "quantisation": dict(sensors.quantisation),
        "dropouts_per_minute": sensors.dropout_rate,
        "dropout_samples": sensors.dropout_samples,
        "seed": sensors.seed,
    }
