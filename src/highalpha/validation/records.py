"""Any flight record as a :class:`~highalpha.validation.replay.Flight` to replay.

A replay of a record needs three things the record holds or implies:

**The flight at every simulation step.** The simulation steps at the record's own sample
interval (a record with a gap or a different interval is refused: it cannot be stepped on one
clock). Its states are those of the extraction (:func:`~highalpha.identification.
extract_coefficients`): flow angles and airspeed moved from the sensors to the c.g. with the
sensor lags removed, the body rates smoothed by the same local polynomials; the attitude is the
recorded one; the position starts at the origin at the recorded altitude; the engine power level
is the one whose thrust (engine model at the recorded altitude and Mach) is the recorded thrust,
or the recorded power / throttle. A drop-out (NaN samples) is bridged linearly. The states at a
segment's first sample are its initial condition.

**The inputs.** Recorded surface positions drive the airframe open loop in a surface replay (the
FCS and actuators bypassed); the differential tail, which a record rarely holds, is the FCS's
``dd_per_da * da``; the throttle is the one of the power level above. Recorded pilot inputs
(stick and pedal forces, throttle, nozzle and speed-brake commands) go through the FCS in a
pilot replay.

**Any aircraft.** A record that carries the propulsive force and moment
(``thrust_fx`` .. ``thrust_n``, as a JSBSim flight's does) is flown with *recorded propulsion*:
no engine model, power level or throttle. Its channels outside the quantity vocabulary (an
aircraft's own surfaces such as ``elevator``, a flap, a recorded ``alpha_dot``) are inputs too:
every one a model reads is one of the vehicle's model channels
(:class:`~highalpha.sim.Vehicle`), so the replay flies whatever aerodynamic model the record's
aircraft has, on its declared inputs.

**The FCS state at a pilot segment's start.** A record holds no FCS state, so it is initialised
consistently with what is recorded there: every filter at its steady state for the recorded
sensors (alpha, rates, load factors, dynamic and static pressure), the actuators at the recorded
surface positions, and the integrators and trim offsets where the laws then command exactly
those positions for the recorded pilot inputs (:meth:`~highalpha.fcs.F16ControlSystem.
initial_state`, the trim initialisation applied to a non-steady instant). The FCS therefore starts
without a jump in the surfaces; its filters' history (a quasi-steady assumption) is what is lost.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from highalpha.aero import AeroModel
from highalpha.aircraft import AircraftData, F16Engine, power_rates, throttle_for_power
from highalpha.aircraft.engine import MAXIMUM_POWER
from highalpha.dynamics.atmosphere import us1976
from highalpha.dynamics.earth import flat_earth
from highalpha.fcs import F16ControlSystem, F16FcsParameters
from highalpha.fcs import layout as fcs_layout
from highalpha.flight import FlightRecord
from highalpha.flight.channels import QUANTITIES
from highalpha.flight.checks import bridge_dropouts
from highalpha.identification import extract_coefficients
from highalpha.sim import History, InitialCondition, Vehicle, f16
from highalpha.sim import layout as sim_layout
from highalpha.sim.vehicle import channel_inputs, initial_state_from_flight
from highalpha.units import STANDARD_GRAVITY_FT_S2
from highalpha.validation.replay import Flight

__all__ = ["PILOT_QUANTITIES", "RecordReplayError", "flight_from_record"]

#: Record quantities that are pilot inputs through the FCS (their simulation input names).
PILOT_QUANTITIES = {
    "pitch_force": "pitch_force",
    "roll_force": "roll_force",
    "pedal_force": "pedal_force",
    "nozzle_pitch_command": "nozzle_pitch_command",
    "nozzle_yaw_command": "nozzle_yaw_command",
    "speed_brake_command": "speed_brake",
}

_SURFACES = ("dh", "da", "dr", "dlef", "dsb", "nozzle_pitch", "nozzle_yaw")
_PROPULSION = tuple(name for name, _ in sim_layout.PROPULSION_CHANNELS)


class RecordReplayError(ValueError):
    """A record that cannot be replayed: no pilot inputs, too short, outside the envelope."""


def _bridged(values: NDArray[np.float64], name: str, label: str) -> NDArray[np.float64]:
    return bridge_dropouts(values, name, label, RecordReplayError)


def _power(record: FlightRecord, engine: F16Engine, mach: NDArray[np.float64]) -> NDArray:
    """Engine power level (percent) per sample: recorded, from the throttle, or from thrust."""
    label = record.label
    if "power" in record.channels or "power" in record.constants:
        return _bridged(record.get("power"), "power", label)
    if "throttle" in record.channels or "throttle" in record.constants:
        throttle = _bridged(record.get("throttle"), "throttle", label)
        return np.asarray(engine.commanded_power(throttle), dtype=float)
    if not record.has("thrust"):
        raise RecordReplayError(f"record {label}: no thrust, power or throttle to fly with")
    thrust = _bridged(record.get("thrust"), "thrust", label)
    altitude = _bridged(record.get("altitude"), "altitude", label)
    # Thrust rises monotonically with power level: invert it on a grid per sample.
    levels = np.linspace(0.0, 100.0, 201)
    table = np.asarray(engine.thrust(levels[None, :], altitude[:, None], mach[:, None]))
    power = np.empty(thrust.size)
    for k in range(thrust.size):
        power[k] = np.interp(thrust[k], table[k], levels)
    # The thrust noise (150 lbf is about 1 % power) is smoothed over 1 s: the engine lag alone
    # is seconds long.
    width = max(1, round(1.0 / record.report.nominal_interval))
    kernel = np.ones(width) / width
    padded = np.pad(power, (width // 2, width - 1 - width // 2), mode="edge")
    return np.convolve(padded, kernel, mode="valid")


def _throttle(power: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
    """Throttle per sample whose engine lag gives the power level's recorded rate of change.

    The engine model's power rate (percent/s) is evaluated on a throttle grid; the throttle
    whose rate is nearest the recorded one (central differences) is taken, the steady throttle
    where the power is steady.
    """
    grid = np.linspace(0.0, 1.0, 201)
    # the gearing of the grid once (elementwise, the same numbers as throttle by throttle)
    commanded = np.asarray(F16Engine.commanded_power(grid), dtype=float)
    rate = np.gradient(power, dt)
    throttle = np.empty(power.size)
    rates = np.empty(grid.size)
    outside = ~((power >= 0.0) & (power <= MAXIMUM_POWER))  # NaN too: what the engine refuses
    for k, level in enumerate(power):
        if abs(rate[k]) < 0.05:  # percent/s: steady within the thrust noise
            throttle[k] = throttle_for_power(float(level))
            continue
        if outside[k]:
            F16Engine.power_rate(float(level), 0.0)  # raises its one-line error
        power_rates(float(level), commanded, rates)
        throttle[k] = grid[int(np.argmin(np.abs(rates - rate[k])))]
    return throttle


class _Restarts(Mapping[int, InitialCondition]):
    """Step -> initial condition with the FCS initialised at that step (built when asked)."""

    def __init__(self, build: object, n: int) -> None:
        self._build = build
        self._n = n

    def __getitem__(self, step: int) -> InitialCondition:
        if not 0 <= step < self._n:
            raise KeyError(step)
        return self._build(step)  # type: ignore[operator]

    def __iter__(self) -> Iterator[int]:
        return iter(range(self._n))

    def __len__(self) -> int:
        return self._n


def flight_from_record(
    record: FlightRecord,
    *,
    label: str | None = None,
    aircraft: AircraftData | str | None = None,
    fcs: F16FcsParameters | None = None,
    models: Mapping[str, AeroModel] | None = None,
) -> Flight:
    """The record as a flight to replay (see the module docstring).

    Parameters
    ----------
    record
        The flight record (reconstructed, if its sensors need it).
    label
        Its name in results (default: the record's label).
    aircraft
        Aircraft data (default: the record's own); the record's mass properties replace its.
    fcs
        FCS parameters of pilot replays (default: the aircraft's standard FCS).
    models
        Models the record will be replayed with: a record whose states leave any model's
        envelope (an input outside the range the model declares for it) is refused.

    Raises
    ------
    RecordReplayError
        A record with gaps in its time axis, a channel with no finite sample, states outside
        a model's envelope.
    """
    label = label or record.label
    if record.report.gaps:
        raise RecordReplayError(
            f"record {label}: the time axis has gaps; a replay steps on one clock"
        )
    data = record.aircraft_data(aircraft)
    mass = {
        field: float(np.nanmean(record.get(quantity)))
        for field, quantity in (
            ("weight", "weight"), ("ixx", "Ixx"), ("iyy", "Iyy"), ("izz", "Izz"),
            ("ixz", "Ixz"), ("xcg", "xcg"), ("ycg", "ycg"), ("zcg", "zcg"),
        )
        if record.has(quantity)
    }  # fmt: skip
    data = data.with_mass(**mass)
    fcs = fcs or F16FcsParameters()
    accelerometer = record.sensors.position("accelerometer")
    sensor = (0.0, 0.0, 0.0) if accelerometer is None else tuple(float(v) for v in accelerometer)
    dt = float(record.report.nominal_interval)
    time = record.time - record.time[0]
    n = time.size

    extraction = extract_coefficients(record, aircraft=data)
    state = extraction.state
    for name, model in (models or {}).items():
        for key, declared in model.inputs.items():
            if not hasattr(state, key):
                continue
            values = np.broadcast_to(np.asarray(getattr(state, key), float), (n,))
            # a surface held at its stop reads beyond it by its noise: 3 sigma of slack
            measured = {"alpha": "alpha_vane", "beta": "beta_vane"}.get(key, key)
            slack = 3.0 * float(np.max(record.sigma(measured))) if measured in record.noise else 0.0
            outside = np.flatnonzero(
                (values < declared.low - slack) | (values > declared.high + slack)
            )
            if outside.size:
                k = int(outside[0])
                raise RecordReplayError(
                    f"record {label}: {key} {values[k]:.4g} {declared.unit} at t = {time[k]:g} s "
                    f"is outside the envelope of model {name!r} ({declared.low:g} .. "
                    f"{declared.high:g}; {outside.size} of {n} samples)"
                )
    alpha = _bridged(state.alpha, "alpha", label)
    beta = _bridged(state.beta, "beta", label)
    speed = _bridged(state.V, "V", label)
    rates = [_bridged(getattr(state, name), name, label) for name in ("p", "q", "r")]
    altitude = _bridged(record.get("altitude"), "altitude", label)
    attitude = [
        _bridged(record.get(name), name, label) if record.has(name) else np.zeros(n)
        for name in ("phi", "theta", "psi")
    ]
    air = us1976(altitude, units="US")
    mach = speed / np.asarray(air.speed_of_sound)
    recorded_propulsion = all(record.has(name) for name in _PROPULSION)
    if recorded_propulsion:
        power = np.zeros(n)
        throttle = np.zeros(n)
    else:
        engine = data.make_engine()
        power = np.clip(_power(record, engine, mach), 0.0, 100.0)
        throttle = _throttle(power, dt)
    surfaces = {name: _bridged(record.get(name), name, label) for name in _SURFACES}
    surfaces["dd"] = fcs.dd_per_da * surfaces["da"]
    # propulsion and the channels outside the vocabulary: model channels of any aircraft
    own = [c for c in record.channels if c != "time" and c not in QUANTITIES]
    own = [*(_PROPULSION if recorded_propulsion else ()), *own]
    model_inputs = {name: _bridged(record.get(name), name, label) for name in own}

    earth = flat_earth()
    a, b = np.radians(alpha), np.radians(beta)
    u, v, w = speed * np.cos(a) * np.cos(b), speed * np.sin(b), speed * np.sin(a) * np.cos(b)
    states = np.empty((n, sim_layout.N_SIM_STATES))
    for k in range(n):
        states[k] = initial_state_from_flight(
            earth,
            altitude_ft=float(altitude[k]),
            velocity_body_ft_s=(float(u[k]), float(v[k]), float(w[k])),
            euler_rad=tuple(math.radians(float(x[k])) for x in attitude),
            body_rates_rad_s=(float(rates[0][k]), float(rates[1][k]), float(rates[2][k])),
            power_percent=float(power[k]),
        )
    channels: dict[str, NDArray[np.float64]] = {"time": time}
    names = (*earth.state_names, "power_percent")
    channels |= {f"state.{name}": states[:, i] for i, name in enumerate(names)}
    channels |= {
        "alpha": alpha, "beta": beta, "V": speed, "p": rates[0], "q": rates[1], "r": rates[2],
        "phi": attitude[0], "theta": attitude[1], "psi": attitude[2], "altitude": altitude,
        "throttle": throttle,
    }  # fmt: skip
    channels |= {name: surfaces[name] for name in fcs_layout.ACTUATOR_NAMES}
    units = {"time": "s", "throttle": "1", **{f"state.{n}": "" for n in names}}
    units |= {name: record.unit(name) for name in channels if name in record.channels}
    units |= {"alpha": "deg", "beta": "deg", "V": "ft/s", "dd": "deg"}
    history = History(
        channels=channels,
        units={c: units.get(c, "") for c in channels},
        metadata={"source": f"record {label}", "dt_s": dt},
        state_names=names,
    )
    inputs = pd.DataFrame({"time": time, "throttle": throttle})
    for name in fcs_layout.ACTUATOR_NAMES:
        inputs[name] = surfaces[name]
    for name, values in model_inputs.items():
        inputs[name] = values
    pilot_names = [q for q in PILOT_QUANTITIES if q in record.channels]
    for quantity in pilot_names:
        inputs[PILOT_QUANTITIES[quantity]] = _bridged(record.get(quantity), quantity, label)

    nz = -_bridged(record.get("az"), "az", label) / STANDARD_GRAVITY_FT_S2
    ny = _bridged(record.get("ay"), "ay", label) / STANDARD_GRAVITY_FT_S2
    qbar = 0.5 * np.asarray(air.density) * speed**2
    static = np.asarray(air.pressure)

    def restart(step: int) -> InitialCondition:
        pilot = np.zeros(fcs_layout.N_PILOT_INPUTS)
        pilot[fcs_layout.I_THROTTLE] = throttle[step]
        values = {name: float(inputs[PILOT_QUANTITIES[name]].iloc[step]) for name in pilot_names}
        pilot_inputs = {PILOT_QUANTITIES[name]: value for name, value in values.items()}
        for name, index in (
            ("pitch_force", fcs_layout.I_PITCH_FORCE_LB),
            ("roll_force", fcs_layout.I_ROLL_FORCE_LB),
            ("pedal_force", fcs_layout.I_PEDAL_FORCE_LB),
            ("speed_brake", fcs_layout.I_SPEED_BRAKE_DEG),
            ("nozzle_pitch_command", fcs_layout.I_NOZZLE_PITCH_DEG),
            ("nozzle_yaw_command", fcs_layout.I_NOZZLE_YAW_DEG),
        ):
            pilot[index] = pilot_inputs.get(name, 0.0)
        surface_vector = np.array([surfaces[name][step] for name in fcs_layout.ACTUATOR_NAMES])
        pilot[fcs_layout.I_DH_DIRECT_DEG] = surface_vector[fcs_layout.A_DH]
        pilot[fcs_layout.I_DA_DIRECT_DEG] = surface_vector[fcs_layout.A_DA]
        pilot[fcs_layout.I_DD_DIRECT_DEG] = surface_vector[fcs_layout.A_DD]
        pilot[fcs_layout.I_DR_DIRECT_DEG] = surface_vector[fcs_layout.A_DR]
        pilot[fcs_layout.I_DLEF_DIRECT_DEG] = surface_vector[fcs_layout.A_DLEF]
        sensors = {
            "alpha_deg": float(alpha[step]),
            "beta_deg": float(beta[step]),
            "p_rad_s": float(rates[0][step]),
            "q_rad_s": float(rates[1][step]),
            "r_rad_s": float(rates[2][step]),
            "nz_g": float(nz[step]),
            "ny_g": float(ny[step]),
            "qbar_psf": float(qbar[step]),
            "ps_psf": float(static[step]),
            "mach": float(mach[step]),
            "vt_fps": float(speed[step]),
        }
        fcs_state = F16ControlSystem(fcs, dt).initial_state(
            sensors, surface_vector, pilot, strict=False
        )
        return InitialCondition(
            states[step].copy(),
            pilot,
            surface_vector,
            fcs_state,
            dt,
            f"record {label} at t = {time[step]:g} s (FCS initialised on the recorded surfaces)",
        )

    def vehicle(model: AeroModel) -> Vehicle:
        wanted = channel_inputs(model)
        channels = tuple(c for c in own if c in wanted)
        if not recorded_propulsion and not channels:
            return f16(aero=model, aircraft=data, fcs=fcs, sensor_position_ft=sensor)
        return Vehicle(
            model=model,
            aircraft=data,
            engine=None if recorded_propulsion else data.make_engine(),
            fcs=fcs,
            sensor_position_ft=sensor,
            channels=channels,
            propulsion="recorded" if recorded_propulsion else "tables",
        )

    return Flight(
        label=label,
        history=history,
        inputs=inputs,
        dt=dt,
        vehicle=vehicle,
        start=lambda _vehicle: restart(0),
        restarts=_Restarts(restart, n),
        source=str(record.info.source or label),
        fit_start=True,
    )
