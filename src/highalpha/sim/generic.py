"""Any aircraft file flown with its declared surfaces: FCS ``none`` or a Python callable, trim.

An aircraft whose build-up is not the F-16's (an imported JSBSim aircraft, say) is flown with
recorded propulsion and its surfaces as model channels (:class:`~highalpha.sim.vehicle.Vehicle`
``channels``): each declared surface (:class:`~highalpha.aircraft.surfaces.Surface`) feeds its
build-up inputs with ``sign * position``.

- **FCS none**: the surface commands (trim plus scripted increments) go through the declared
  actuators (position limit on command and surface, rate limit, first-order lag), integrated
  exactly per step with the command held (:func:`highalpha.fcs.actuators.actuator_step`, the
  F-16 actuators' kernel). With no feedback the actuator motion does not depend on the flight,
  so it is computed before the run and the positions are fed to the compiled step, linear over a
  step, as a recorded surface history is.
- **FCS module:function**: the callable (contract in :mod:`highalpha.aircraft.surfaces`) is called
  from Python at every step with the measurements of the step's start, then its commands go
  through the actuators and one compiled step is taken. The Python call and the per-step entry
  into the compiled step make this some hundred times slower than a compiled law.
- **Trim** (:func:`trim_aircraft`): wings-level flight at a given speed and altitude, solving for
  alpha, the pitch-role surface and the thrust (along the aircraft's thrust axis at its thrust
  point), or, with the propulsion held at given values, for alpha, the pitch surface and the
  flight-path angle. Roll and yaw surfaces and the sideslip are held at zero.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray
from scipy.optimize import least_squares

from highalpha.aero import AeroModel
from highalpha.aircraft import AircraftData
from highalpha.aircraft.surfaces import Surface
from highalpha.dynamics.atmosphere import AltitudeOutOfRange, us1976
from highalpha.dynamics.earth import flat_earth
from highalpha.fcs import F16FcsParameters
from highalpha.fcs import layout as fcs_layout
from highalpha.fcs.actuators import actuator_step
from highalpha.sim import layout as sim_layout
from highalpha.sim.history import History
from highalpha.sim.inputs import RecordedInput, sample_times
from highalpha.sim.runner import InitialCondition, evaluate_points, run_kernel
from highalpha.sim.simulation import simulate
from highalpha.sim.trim import TrimError, theta_from_flight_path
from highalpha.sim.vehicle import (
    SimulationError,
    Vehicle,
    channel_inputs,
    initial_state_from_flight,
)

__all__ = [
    "AircraftTrim",
    "SurfaceInput",
    "actuate",
    "aircraft_vehicle",
    "measurements",
    "simulate_aircraft",
    "surface_doublet",
    "trim_aircraft",
]

_PROPULSION = tuple(name for name, _ in sim_layout.PROPULSION_CHANNELS)
_MEASURED = (
    "alpha",
    "beta",
    "p",
    "q",
    "r",
    "V",
    "nz",
    "ny",
    "qbar",
    "phi",
    "theta",
    "psi",
    "altitude",
    "mach",
)


def aircraft_vehicle(model: AeroModel, aircraft: AircraftData) -> Vehicle:
    """The vehicle of an aircraft file flown with its declared surfaces (FCS none or callable).

    Propulsion recorded; every build-up input that is not a simulation variable is a model
    channel.

    Raises
    ------
    SimulationError
        A surface feeds an input the build-up does not declare (or a simulation variable), or the
        aircraft declares the ``f16`` FCS.
    """
    if aircraft.fcs.kind == "f16":
        raise SimulationError(
            f"aircraft {aircraft.name}: fcs f16 needs the F-16 build-up and engine; declare "
            "fcs none or module:function for this model"
        )
    channels = channel_inputs(model)
    for surface in aircraft.surfaces:
        for name in surface.feeds:
            if name not in channels:
                raise SimulationError(
                    f"aircraft {aircraft.name}: surface {surface.name!r} feeds {name!r}, which is "
                    f"not a model-channel input of build-up {model.name!r} "
                    f"({', '.join(channels) or 'none'})"
                )
    return Vehicle(
        model=model,
        aircraft=aircraft,
        engine=None,
        fcs=F16FcsParameters(fcs_on=False),
        earth=flat_earth(),
        channels=channels,
        propulsion="recorded",
    )


def actuate(
    surface: Surface, commands: NDArray[np.float64], dt: float, start: float | None = None
) -> NDArray[np.float64]:
    """Positions at the sample times of a surface commanded ``commands[k]`` over step ``k``.

    ``positions[0]`` is ``start`` (default: the first command inside the limits); the command of
    each step is held over it (the last command is not used).
    """
    commands = np.asarray(commands, dtype=np.float64)
    positions = np.empty_like(commands)
    positions[0] = surface.clip(commands[0] if start is None else start)
    for k in range(1, commands.size):
        positions[k] = actuator_step(
            positions[k - 1],
            commands[k - 1],
            surface.tau_s,
            surface.rate,
            surface.min,
            surface.max,
            dt,
        )
    return positions


@dataclass(frozen=True)
class AircraftTrim:
    """A trimmed start of an aircraft flown with its declared surfaces.

    Attributes
    ----------
    altitude_ft, airspeed_ft_s, alpha_deg, theta_deg, gamma_deg
        The condition.
    surfaces
        Trim position of every declared surface (its unit).
    propulsion
        The six propulsion channel values (force lbf, body axes; moment about the c.g. ft lbf).
    thrust_lbf
        Thrust magnitude along the thrust axis (NaN when the propulsion was held).
    channels
        Base values of every model channel (kernel order).
    state
        The 14 simulation states.
    residuals
        udot, vdot, wdot (ft/s^2), pdot, qdot, rdot (rad/s^2) at the trim.
    """

    altitude_ft: float
    airspeed_ft_s: float
    alpha_deg: float
    theta_deg: float
    gamma_deg: float
    surfaces: dict[str, float]
    propulsion: dict[str, float]
    thrust_lbf: float
    channels: NDArray[np.float64]
    state: NDArray[np.float64]
    residuals: dict[str, float]
    vehicle: Vehicle = field(repr=False, compare=False)

    def initial_condition(self) -> InitialCondition:
        """Where a run from this trim starts."""
        return InitialCondition(
            self.state.copy(),
            np.zeros(fcs_layout.N_PILOT_INPUTS),
            np.zeros(fcs_layout.N_ACTUATORS),
            description=self.describe(),
            channels=self.channels.copy(),
        )

    def describe(self) -> str:
        """One line."""
        pitch = self.vehicle.aircraft.surface_for_role("pitch")
        surface = f", {pitch.name} {self.surfaces[pitch.name]:.3f} {pitch.unit}" if pitch else ""
        return (
            f"{self.vehicle.aircraft.name} trimmed at {self.altitude_ft:g} ft, "
            f"{self.airspeed_ft_s:.1f} ft/s: alpha {self.alpha_deg:.3f} deg{surface}, "
            f"thrust_fx {self.propulsion['thrust_fx']:.1f} lbf, gamma {self.gamma_deg:.3f} deg"
        )

    def summary(self) -> dict[str, Any]:
        """JSON-able summary."""
        return {
            "aircraft": self.vehicle.aircraft.name,
            "altitude_ft": self.altitude_ft,
            "airspeed_ft_s": self.airspeed_ft_s,
            "alpha_deg": self.alpha_deg,
            "theta_deg": self.theta_deg,
            "gamma_deg": self.gamma_deg,
            "surfaces": dict(self.surfaces),
            "propulsion": dict(self.propulsion),
            "thrust_lbf": self.thrust_lbf,
            "residuals": dict(self.residuals),
        }

    def __str__(self) -> str:
        lines = [self.describe()]
        lines += [f"  {name:<16s} {value:12.5f}" for name, value in self.surfaces.items()]
        lines += [f"  {name:<16s} {value:12.3f}" for name, value in self.propulsion.items()]
        lines += [f"  residual {name:<7s} {value:12.3e}" for name, value in self.residuals.items()]
        return "\n".join(lines)


def _channel_vector(
    vehicle: Vehicle,
    surfaces: Mapping[str, float],
    propulsion: NDArray[np.float64],
    fixed: Mapping[str, float],
) -> NDArray[np.float64]:
    values = vehicle.base_channels()
    names = vehicle.model_channels()
    values[:6] = propulsion
    for name, value in fixed.items():
        values[names.index(name)] = value
    for surface in vehicle.aircraft.surfaces:
        for name in surface.feeds:
            values[names.index(name)] = surface.sign * surfaces[surface.name]
    return values


def _thrust_propulsion(vehicle: Vehicle, thrust: float) -> NDArray[np.float64]:
    """Force and moment about the c.g. of ``thrust`` along the aircraft's thrust axis."""
    aircraft = vehicle.aircraft
    axis = np.asarray(aircraft.thrust_axis, dtype=np.float64)
    point = (
        np.asarray(aircraft.thrust_point_ft, dtype=np.float64)
        if aircraft.thrust_point_ft is not None
        else vehicle.cg_position_ft()
    )
    force = thrust * axis
    moment = np.cross(point - vehicle.cg_position_ft(), force)
    return np.concatenate([force, moment])


def trim_aircraft(
    vehicle: Vehicle,
    altitude_ft: float,
    airspeed_ft_s: float,
    *,
    gamma_deg: float = 0.0,
    propulsion: Sequence[float] | None = None,
    surfaces: Mapping[str, float] | None = None,
    channels: Mapping[str, float] | None = None,
    alpha_limits_deg: tuple[float, float] = (-10.0, 30.0),
) -> AircraftTrim:
    """Wings-level trim with the declared pitch surface (module docstring).

    Parameters
    ----------
    vehicle
        From :func:`aircraft_vehicle`.
    altitude_ft, airspeed_ft_s
        Condition (geometric altitude, true airspeed).
    gamma_deg
        Flight-path angle when the thrust is solved for.
    propulsion
        The six propulsion channel values held (then the flight-path angle is solved for).
    surfaces
        Positions of the other surfaces (default 0, inside their limits).
    channels
        Values of other model channels held at trim (default: the build-up's defaults).

    Raises
    ------
    TrimError
        No pitch surface declared, a bad condition, or no equilibrium within the limits.
    """
    aircraft = vehicle.aircraft
    pitch = aircraft.surface_for_role("pitch")
    if pitch is None:
        raise TrimError(f"aircraft {aircraft.name}: no surface has role pitch; declare one to trim")
    if not (math.isfinite(airspeed_ft_s) and airspeed_ft_s > 0.0):
        raise TrimError(f"trim: airspeed must be positive, got {airspeed_ft_s!r} ft/s")
    try:
        us1976(altitude_ft, units="US")
    except AltitudeOutOfRange as error:
        raise TrimError(f"trim: {error}") from None
    fixed_channels = dict(channels or {})
    unknown = sorted(set(fixed_channels) - set(vehicle.model_channels()))
    if unknown:
        raise TrimError(f"trim: {unknown[0]!r} is not a model channel of this vehicle")
    held = {s.name: s.clip(0.0) for s in aircraft.surfaces}
    for name, value in (surfaces or {}).items():
        held[aircraft.surface(name).name] = aircraft.surface(name).clip(value)
    held_propulsion = None if propulsion is None else np.asarray(propulsion, dtype=np.float64)
    if held_propulsion is not None and held_propulsion.shape != (6,):
        raise TrimError("trim: propulsion must give the six propulsion channels")

    def build(z: NDArray[np.float64]) -> tuple[NDArray, NDArray, float, float]:
        alpha = math.radians(z[0])
        if held_propulsion is None:
            gamma, values = math.radians(gamma_deg), _thrust_propulsion(vehicle, z[2])
        else:
            gamma, values = math.radians(z[2]), held_propulsion
        theta = theta_from_flight_path(alpha, 0.0, 0.0, gamma)
        state = initial_state_from_flight(
            vehicle,
            altitude_ft=altitude_ft,
            velocity_body_ft_s=(
                airspeed_ft_s * math.cos(alpha),
                0.0,
                airspeed_ft_s * math.sin(alpha),
            ),
            euler_rad=(0.0, theta, 0.0),
            body_rates_rad_s=(0.0, 0.0, 0.0),
            power_percent=0.0,
        )
        positions = dict(held)
        positions[pitch.name] = float(z[1])
        return state, _channel_vector(vehicle, positions, values, fixed_channels), theta, gamma

    def records(points: NDArray[np.float64]) -> NDArray[np.float64]:
        built = [build(z) for z in points]
        rows, _ = evaluate_points(
            vehicle,
            np.stack([b[0] for b in built]),
            np.zeros((len(built), fcs_layout.N_ACTUATORS)),
            np.zeros(len(built)),
            channels=np.stack([b[1] for b in built]),
        )
        return rows

    def residual(rows: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.stack(
            [
                rows[:, sim_layout.R_UDOT],
                rows[:, sim_layout.R_UDOT + 2],
                rows[:, sim_layout.R_PDOT + 1] * 100.0,
            ],
            axis=1,
        )

    weight = aircraft.mass.weight
    lower = np.array([alpha_limits_deg[0], pitch.min, 0.0 if propulsion is None else -30.0])
    upper = np.array([alpha_limits_deg[1], pitch.max, 2.0 * weight if propulsion is None else 30.0])
    steps = np.array([1e-6, 1e-6 * max(1.0, pitch.max - pitch.min), 1e-6 * weight])

    def fun(z: NDArray[np.float64]) -> NDArray[np.float64]:
        return residual(records(z[None, :]))[0]

    def jac(z: NDArray[np.float64]) -> NDArray[np.float64]:
        points = np.repeat(z[None, :], 4, axis=0)
        for j in range(3):
            points[j + 1, j] += steps[j] if z[j] + steps[j] <= upper[j] else -steps[j]
        values = residual(records(points))
        return ((values[1:] - values[0]) / (points[1:] - z).sum(axis=1)[:, None]).T

    best = None
    for alpha0, surface0 in ((3.0, 0.0), (6.0, -0.3 * pitch.max), (0.0, 0.3 * pitch.max)):
        third = 0.1 * weight if propulsion is None else 0.0
        z0 = np.clip(np.array([alpha0, pitch.clip(surface0), third]), lower + 1e-9, upper - 1e-9)
        solution = least_squares(
            fun,
            z0,
            jac=jac,
            bounds=(lower, upper),
            method="trf",
            xtol=1e-15,
            ftol=1e-15,
            gtol=1e-15,
            max_nfev=100,
            x_scale=np.array([1.0, 1.0, max(1.0, 0.01 * weight)]),
        )
        if best is None or solution.cost < best.cost:
            best = solution
        if np.max(np.abs(solution.fun)) < 1e-6:
            break
    assert best is not None
    row = records(best.x[None, :])[0]
    left = {
        "udot": float(row[sim_layout.R_UDOT]),
        "vdot": float(row[sim_layout.R_UDOT + 1]),
        "wdot": float(row[sim_layout.R_UDOT + 2]),
        "pdot": float(row[sim_layout.R_PDOT]),
        "qdot": float(row[sim_layout.R_PDOT + 1]),
        "rdot": float(row[sim_layout.R_PDOT + 2]),
    }
    if max(abs(left["udot"]), abs(left["wdot"])) > 1e-6 or abs(left["qdot"]) > 1e-7:
        at = [f"{n} {v:.4g}" for n, v in zip(("alpha", pitch.name, "third"), best.x, strict=True)]
        raise TrimError(
            f"no trim of {aircraft.name} at {altitude_ft:g} ft, {airspeed_ft_s:g} ft/s: "
            f"udot {left['udot']:.3g} ft/s^2, wdot {left['wdot']:.3g} ft/s^2, qdot "
            f"{left['qdot']:.3g} rad/s^2 left at {', '.join(at)} (limits of alpha, the pitch "
            "surface or the thrust)"
        )
    state, values, theta, gamma = build(best.x)
    positions = dict(held)
    positions[pitch.name] = float(best.x[1])
    return AircraftTrim(
        altitude_ft=float(altitude_ft),
        airspeed_ft_s=float(airspeed_ft_s),
        alpha_deg=float(best.x[0]),
        theta_deg=math.degrees(theta),
        gamma_deg=math.degrees(gamma),
        surfaces=positions,
        propulsion=dict(zip(_PROPULSION, values[:6].tolist(), strict=True)),
        thrust_lbf=float(best.x[2]) if propulsion is None else math.nan,
        channels=values,
        state=state,
        residuals=left,
        vehicle=vehicle,
    )


def measurements(vehicle: Vehicle, record: NDArray[np.float64]) -> dict[str, float]:
    """What a ``module:function`` FCS is given: named channels of one record row."""
    names = vehicle.channel_names()
    return {name: float(record[names.index(name)]) for name in _MEASURED}


@dataclass(frozen=True)
class SurfaceInput:
    """A scripted increment of one surface's command: ``step``, ``doublet`` or ``ramp``.

    ``step``: ``amplitude`` from ``start_s`` on; ``doublet``: ``+amplitude`` for ``width_s``,
    then ``-amplitude`` for ``width_s``; ``ramp``: from 0 at ``start_s`` to ``amplitude`` at
    ``start_s + width_s``, then held. In the surface's unit.
    """

    surface: str
    kind: str
    start_s: float
    amplitude: float
    width_s: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in ("step", "doublet", "ramp"):
            raise SimulationError(f"surface input kind {self.kind!r}: use step, doublet or ramp")
        if not (
            math.isfinite(self.start_s)
            and self.start_s >= 0.0
            and self.width_s > 0.0
            and math.isfinite(self.amplitude)
        ):
            raise SimulationError(f"surface input {self!r}: need start >= 0, width > 0, finite")

    def values(self, time: NDArray[np.float64]) -> NDArray[np.float64]:
        """The increment at each time (s)."""
        t = np.asarray(time, dtype=np.float64) - self.start_s
        if self.kind == "step":
            return np.where(t >= 0.0, self.amplitude, 0.0)
        if self.kind == "ramp":
            return self.amplitude * np.clip(t / self.width_s, 0.0, 1.0)
        first = (t >= 0.0) & (t < self.width_s)
        second = (t >= self.width_s) & (t < 2.0 * self.width_s)
        return self.amplitude * (first.astype(float) - second.astype(float))


def _commands(
    vehicle: Vehicle,
    start: AircraftTrim,
    inputs: Sequence[SurfaceInput],
    times: NDArray[np.float64],
) -> dict[str, NDArray[np.float64]]:
    """Pilot command of every surface at ``times``: trim plus the scripted increments."""
    names = {s.name for s in vehicle.aircraft.surfaces}
    commands = {name: np.full(times.size, start.surfaces[name]) for name in names}
    for signal in inputs:
        if signal.surface not in names:
            raise SimulationError(
                f"input on {signal.surface!r}, which is not a declared surface of "
                f"{vehicle.aircraft.name} ({', '.join(sorted(names))})"
            )
        commands[signal.surface] = commands[signal.surface] + signal.values(times)
    return commands


def _surface_frame(
    vehicle: Vehicle,
    start: AircraftTrim,
    times: NDArray[np.float64],
    positions: Mapping[str, NDArray[np.float64]],
) -> pd.DataFrame:
    names = vehicle.model_channels()
    columns: dict[str, NDArray[np.float64]] = {"time": times}
    for i, name in enumerate(names):
        columns[name] = np.full(times.size, start.channels[i])
    for surface in vehicle.aircraft.surfaces:
        for name in surface.feeds:
            columns[name] = surface.sign * positions[surface.name]
    return pd.DataFrame(columns)


def simulate_aircraft(
    vehicle: Vehicle,
    start: AircraftTrim,
    inputs: Sequence[SurfaceInput] = (),
    *,
    duration: float = 10.0,
    dt: float = 1.0 / 120.0,
) -> History:
    """Fly an aircraft with its declared FCS (``none`` or a callable) from a trim.

    ``inputs`` are scripted increments of surface commands (:class:`SurfaceInput`), added to the
    trim positions. Propulsion is held at its trim values. The history carries each
    surface's position as ``input.<build-up input>`` (``sign *`` position).
    """
    n_steps = round(duration / dt)
    if n_steps < 1 or abs(n_steps * dt - duration) > 1e-9 * max(1.0, duration):
        raise SimulationError(f"duration {duration:g} s is not a whole number of {dt:g} s steps")
    times = sample_times(n_steps, dt)
    commands = _commands(vehicle, start, inputs, times)
    surfaces = {s.name: s for s in vehicle.aircraft.surfaces}
    fcs = vehicle.aircraft.fcs
    if fcs.kind == "none":
        positions = {
            name: actuate(surfaces[name], commands[name], dt, start.surfaces[name])
            for name in surfaces
        }
        frame = _surface_frame(vehicle, start, times, positions)
        recorded = RecordedInput.from_frame(
            frame,
            kind="surfaces",
            source=f"{vehicle.aircraft.name} surfaces through actuators",
            channels=(),
            model_channels=vehicle.model_channel_units(),
        )
        history = simulate(
            vehicle, start.initial_condition(), recorded, duration=n_steps * dt, dt=dt
        )
        history.metadata["fcs"] = "none"
        return history
    if fcs.kind != "callable" or fcs.function is None:
        raise SimulationError(
            f"aircraft {vehicle.aircraft.name}: fcs {fcs.text!r} is not flown here"
        )
    return _simulate_callable(vehicle, start, commands, times, dt)


def _simulate_callable(
    vehicle: Vehicle,
    start: AircraftTrim,
    commands: Mapping[str, NDArray[np.float64]],
    times: NDArray[np.float64],
    dt: float,
) -> History:
    """One compiled step per Python call of the FCS callable (module docstring)."""
    function = vehicle.aircraft.fcs.function
    assert function is not None
    surfaces = {s.name: s for s in vehicle.aircraft.surfaces}
    positions = {name: np.empty(times.size) for name in surfaces}
    for name in surfaces:
        positions[name][0] = start.surfaces[name]
    condition = start.initial_condition()
    for k in range(times.size - 1):
        pilot = {name: float(commands[name][k]) for name in surfaces}
        now = {name: positions[name][k] for name in surfaces}
        probe = _one_step(vehicle, condition, start, now, now, dt)
        row = probe.records[0, 0]
        wanted = function(float(times[k]), measurements(vehicle, row), pilot)
        unknown = sorted(set(wanted) - set(surfaces))
        if unknown:
            raise SimulationError(
                f"fcs {vehicle.aircraft.fcs.text}: returned {unknown[0]!r}, not a declared surface"
            )
        after = {}
        for name, surface in surfaces.items():
            command = float(wanted.get(name, pilot[name]))
            after[name] = actuator_step(
                now[name], command, surface.tau_s, surface.rate, surface.min, surface.max, dt
            )
            positions[name][k + 1] = after[name]
        step = _one_step(vehicle, condition, start, now, after, dt, n_steps=1)
        condition = InitialCondition(
            step.final_state[0].copy(),
            condition.pilot,
            condition.surfaces,
            channels=condition.channels,
        )
    frame = _surface_frame(vehicle, start, times, positions)
    recorded = RecordedInput.from_frame(
        frame,
        kind="surfaces",
        source=f"{vehicle.aircraft.name} fcs {vehicle.aircraft.fcs.text}",
        channels=(),
        model_channels=vehicle.model_channel_units(),
    )
    # The same flight in one compiled run from the positions the callable produced: the history
    # with every channel (and a check that the stepped run is the one recorded).
    result = simulate(
        vehicle, start.initial_condition(), recorded, duration=(times.size - 1) * dt, dt=dt
    )
    result.metadata["fcs"] = vehicle.aircraft.fcs.text
    result.metadata["fcs_stepped_final_state"] = condition.state.tolist()
    return result


def _one_step(
    vehicle: Vehicle,
    condition: InitialCondition,
    start: AircraftTrim,
    before: Mapping[str, float],
    after: Mapping[str, float],
    dt: float,
    n_steps: int = 0,
) -> Any:
    times = np.array([0.0, dt]) if n_steps else np.array([0.0])
    pair = {name: np.array([before[name], after[name]][: times.size]) for name in before}
    frame = _surface_frame(vehicle, start, times, pair)
    if times.size == 1:
        frame = pd.concat([frame, frame.assign(time=1.0)], ignore_index=True)
    table = RecordedInput.from_frame(
        frame,
        kind="surfaces",
        source="fcs step",
        channels=(),
        model_channels=vehicle.model_channel_units(),
    ).table(times)
    return run_kernel(
        [vehicle],
        [condition],
        [table],
        dt=dt,
        n_steps=n_steps,
        mode="surfaces",
        keep_components=False,
    )


def surface_doublet(
    aircraft: AircraftData, role: str, amplitude: float, start_s: float = 1.0, width_s: float = 1.0
) -> SurfaceInput:
    """A doublet on the surface with ``role`` (``amplitude`` in the surface's unit)."""
    surface = aircraft.surface_for_role(role)
    if surface is None:
        raise SimulationError(f"aircraft {aircraft.name}: no surface has role {role!r}")
    return SurfaceInput(surface.name, "doublet", start_s, amplitude, width_s)
