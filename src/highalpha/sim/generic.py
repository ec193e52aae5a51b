"""Any aircraft file flown with its declared surfaces: FCS ``none`` or a Python callable.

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
  into the compiled step make this some hundreds of times slower than a compiled law.
- **Trim**: :func:`highalpha.sim.trim.trim` of the vehicle (recorded propulsion: alpha, beta, the
  pitch, roll and yaw surfaces and the thrust along the thrust axis), a
  :class:`~highalpha.sim.trim.TrimResult` the runs here start from; the runs go through
  :func:`highalpha.sim.simulation.simulate` and return its :class:`~highalpha.sim.history.History`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from highalpha.aero import AeroModel
from highalpha.aircraft import AircraftData
from highalpha.aircraft.surfaces import Surface
from highalpha.dynamics.earth import flat_earth
from highalpha.fcs import F16FcsParameters
from highalpha.fcs.actuators import actuator_step
from highalpha.sim.history import History
from highalpha.sim.inputs import RecordedInput, sample_times
from highalpha.sim.runner import InitialCondition, KernelResult, run_kernel
from highalpha.sim.simulation import simulate
from highalpha.sim.trim import TrimResult
from highalpha.sim.vehicle import (
    SimulationError,
    Vehicle,
    channel_inputs,
)

__all__ = [
    "SurfaceInput",
    "actuate",
    "aircraft_vehicle",
    "measurements",
    "simulate_aircraft",
    "surface_doublet",
]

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
    start: TrimResult,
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
    start: TrimResult,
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
    start: TrimResult,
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
            vehicle, start.initial_condition(dt), recorded, duration=n_steps * dt, dt=dt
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
    start: TrimResult,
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
    condition = start.initial_condition(dt)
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
        vehicle, start.initial_condition(dt), recorded, duration=(times.size - 1) * dt, dt=dt
    )
    result.metadata["fcs"] = vehicle.aircraft.fcs.text
    result.metadata["fcs_stepped_final_state"] = condition.state.tolist()
    return result


def _one_step(
    vehicle: Vehicle,
    condition: InitialCondition,
    start: TrimResult,
    before: Mapping[str, float],
    after: Mapping[str, float],
    dt: float,
    n_steps: int = 0,
) -> KernelResult:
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
