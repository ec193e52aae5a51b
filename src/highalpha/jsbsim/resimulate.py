"""A JSBSim flight flown again in highalpha's simulator, with the imported aerodynamics.

The check that an imported aircraft *flies* as it does in JSBSim, not only that its coefficients
match at given states: highalpha's 6-DOF (:func:`highalpha.sim.simulate`, FCS bypassed) is
started at JSBSim's first recorded state and driven by what JSBSim recorded outside the
aerodynamics; the aerodynamic forces and the motion are highalpha's own.

- **Vehicle** (:func:`imported_vehicle`): the imported database as the aerodynamic model (moments
  about the AERORP, transferred to the c.g. by the step), JSBSim's reference geometry, and its
  mass, inertias and c.g. at the first sample (:func:`~highalpha.jsbsim.record.mass_properties_at`;
  the fuel burnt over a short flight changes them by a few parts in 10^4). Propulsion is
  *recorded*: JSBSim's propulsive force and moment about the c.g. (``forces/fb*-prop-lbs``,
  ``moments/*-prop-lbsft``, which include propeller torque and gyroscopic moments).
- **Model channels**: every build-up input that is not one of highalpha's simulation variables
  (surfaces, flaps, and quantities such as ``alpha_dot``, a stall-hysteresis state or the
  propeller-induced velocity) is fed from JSBSim's values along the flight
  (:func:`~highalpha.jsbsim.record.input_values`). Inputs that are simulation variables (alpha,
  beta, body rates, airspeed, dynamic pressure, density, Mach, altitude) are highalpha's own.
- **Start** (:func:`initial_condition`): JSBSim's first sample: altitude, body velocity relative
  to the air, Euler angles and air-relative body rates, on a flat Earth by default.

What differs between the two runs is therefore the 6-DOF, the integrator, atmosphere and gravity
(JSBSim: rotating WGS-84 Earth, J2 gravity; highalpha's flat Earth: constant standard gravity), and
how surfaces and channels are held between samples (highalpha: linear over a step).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from highalpha.aero import AeroModel
from highalpha.aircraft import AircraftData, ReferenceGeometry
from highalpha.dynamics.earth import flat_earth
from highalpha.fcs import F16FcsParameters
from highalpha.fcs import layout as fcs_layout
from highalpha.jsbsim.flight import FlightCase, FlightError, JSBSimFlight, fly
from highalpha.jsbsim.functions import InputUse
from highalpha.jsbsim.importer import convert_aircraft
from highalpha.jsbsim.manoeuvres import manoeuvre
from highalpha.jsbsim.record import (
    MOMENT_REFERENCE_XCG,
    PROPULSION_CHANNELS,
    input_values,
    mass_properties_at,
)
from highalpha.sim import History, RecordedInput, Vehicle, simulate
from highalpha.sim.runner import InitialCondition
from highalpha.sim.vehicle import channel_inputs, initial_state_from_flight
from highalpha.units import DEG_PER_RAD
from highalpha.validation.compare import QUALIFICATION_TOLERANCES, Tolerance, compare_histories

__all__ = [
    "RESIMULATION_TOLERANCES",
    "TRIM_CONDITIONS",
    "Resimulation",
    "fly_and_resimulate",
    "imported_vehicle",
    "initial_condition",
    "model_channel_inputs",
    "reference_history",
    "resimulate",
]

#: Qualification tolerances plus the same kind of band on the other motion channels.
RESIMULATION_TOLERANCES: dict[str, Tolerance] = QUALIFICATION_TOLERANCES | {
    "beta": Tolerance(absolute=1.5, label="+-1.5 deg"),
    "phi": Tolerance(absolute=1.5, label="+-1.5 deg"),
    "q": Tolerance(absolute=math.radians(2.0), label="+-2 deg/s"),
    "r": Tolerance(absolute=math.radians(2.0), label="+-2 deg/s"),
}
#: (altitude ft, true airspeed kt) tried in turn until JSBSim trims the aircraft.
TRIM_CONDITIONS: tuple[tuple[float, float], ...] = (
    (10_000.0, 300.0),
    (20_000.0, 400.0),
    (30_000.0, 450.0),
    (15_000.0, 250.0),
    (8_000.0, 200.0),
    (5_000.0, 150.0),
    (4_000.0, 100.0),
    (3_000.0, 80.0),
    (2_000.0, 60.0),
    (1_000.0, 45.0),
    (1_000.0, 35.0),
)


def imported_vehicle(model: AeroModel, flight: JSBSimFlight, index: int = 0) -> Vehicle:
    """highalpha's vehicle of a JSBSim aircraft: imported model, JSBSim's mass at ``index``.

    Model channels are every model input that is not a simulation variable; propulsion is
    recorded; the FCS is off (the surfaces are channels).
    """
    layout = flight.layout
    geometry = ReferenceGeometry(
        wing_area=layout.wing_area,
        span=layout.span,
        mean_aerodynamic_chord=layout.chord,
        moment_reference_xcg=MOMENT_REFERENCE_XCG,
    )
    aircraft = AircraftData(
        name=flight.case.aircraft,
        description=f"JSBSim {flight.case.aircraft} at t = {flight.data['time'][index]:g} s",
        geometry=geometry,
        mass=mass_properties_at(flight, index),
        engine=None,
        nozzle=None,
    )
    return Vehicle(
        model=model,
        aircraft=aircraft,
        engine=None,
        fcs=F16FcsParameters(fcs_on=False),
        earth=flat_earth(),
        channels=channel_inputs(model),
        propulsion="recorded",
    )


def model_channel_inputs(
    vehicle: Vehicle, flight: JSBSimFlight, inputs: Mapping[str, InputUse]
) -> RecordedInput:
    """The vehicle's model channels along the flight (JSBSim's propulsion and input values)."""
    values = input_values(flight, inputs)
    columns: dict[str, np.ndarray] = {"time": flight.data["time"]}
    for name in vehicle.model_channels()[:6]:
        columns[name] = flight.data[PROPULSION_CHANNELS[name]]
    for name in vehicle.channels:
        if name not in values:
            raise ValueError(
                f"JSBSim flight {flight.case.name}: no recorded value for model input {name!r} "
                "(fly with the import's input properties recorded)"
            )
        columns[name] = values[name]
    return RecordedInput.from_frame(
        pd.DataFrame(columns),
        kind="surfaces",
        source=f"JSBSim flight {flight.case.name}",
        channels=(),
        model_channels=vehicle.model_channel_units(),
    )


def initial_condition(vehicle: Vehicle, flight: JSBSimFlight, index: int = 0) -> InitialCondition:
    """highalpha's start at JSBSim's sample ``index`` (still air, flat Earth)."""
    d = flight.data

    def at(name: str) -> float:
        return float(d[name][index])

    state = initial_state_from_flight(
        vehicle,
        altitude_ft=at("position/h-sl-ft"),
        velocity_body_ft_s=(
            at("velocities/u-aero-fps"),
            at("velocities/v-aero-fps"),
            at("velocities/w-aero-fps"),
        ),
        euler_rad=(at("attitude/phi-rad"), at("attitude/theta-rad"), at("attitude/psi-rad")),
        body_rates_rad_s=(
            at("velocities/p-aero-rad_sec"),
            at("velocities/q-aero-rad_sec"),
            at("velocities/r-aero-rad_sec"),
        ),
        power_percent=0.0,
    )
    return InitialCondition(
        state=state,
        pilot=np.zeros(fcs_layout.N_PILOT_INPUTS),
        surfaces=np.zeros(fcs_layout.N_ACTUATORS),
        description=f"JSBSim {flight.case.name} at t = {d['time'][index]:g} s",
    )


def reference_history(flight: JSBSimFlight) -> pd.DataFrame:
    """JSBSim's flight in highalpha's record channels and units (for :func:`compare_histories`)."""
    d = flight.data
    deg = DEG_PER_RAD
    return pd.DataFrame(
        {
            "time": d["time"],
            "alpha": d["aero/alpha-rad"] * deg,
            "beta": d["aero/beta-rad"] * deg,
            "phi": d["attitude/phi-rad"] * deg,
            "theta": d["attitude/theta-rad"] * deg,
            "psi": d["attitude/psi-rad"] * deg,
            "V": d["velocities/vt-fps"],
            "altitude": d["position/h-sl-ft"],
            "p": d["velocities/p-aero-rad_sec"],
            "q": d["velocities/q-aero-rad_sec"],
            "r": d["velocities/r-aero-rad_sec"],
        }
    )


def resimulate(
    model: AeroModel, flight: JSBSimFlight, inputs: Mapping[str, InputUse], method: str = "rk4"
) -> History:
    """Fly the JSBSim flight again in highalpha (module docstring), at JSBSim's own rate."""
    vehicle = imported_vehicle(model, flight)
    dt = 1.0 / flight.case.rate_hz
    duration = round(float(flight.data["time"][-1]) / dt) * dt
    return simulate(
        vehicle,
        initial_condition(vehicle, flight),
        model_channel_inputs(vehicle, flight, inputs),
        duration=duration,
        dt=dt,
        method=method,
    )


@dataclass(frozen=True)
class Resimulation:
    """A JSBSim flight, highalpha's flight of it, and their comparison.

    Attributes
    ----------
    flight
        JSBSim's flight.
    history
        highalpha's.
    comparison
        :func:`~highalpha.validation.compare.compare_histories` table (JSBSim the reference)
        with :data:`RESIMULATION_TOLERANCES`.
    """

    flight: JSBSimFlight
    history: History
    comparison: pd.DataFrame

    @property
    def passed(self) -> bool:
        """Every judged channel within its tolerance."""
        return bool(self.comparison["passed"].dropna().astype(bool).all())


def fly_and_resimulate(
    aircraft: str,
    *,
    conditions: Sequence[tuple[float, float]] = TRIM_CONDITIONS,
    manoeuvre_name: str = "doublets",
    duration_s: float = 10.0,
    scale: float = 1.0,
) -> Resimulation:
    """Fly ``manoeuvre_name`` in JSBSim at the first condition it trims at, then in highalpha.

    Raises
    ------
    FlightError
        JSBSim trims at none of ``conditions``.
    JSBSimImportError
        The aircraft's aerodynamics do not import.
    """
    converted = convert_aircraft(aircraft)
    properties = [
        *(alias for use in converted.inputs.values() for alias in use.aliases),
        *(use.spec.readback for use in converted.inputs.values()),
    ]
    signals = manoeuvre(manoeuvre_name, scale)
    failures = []
    for altitude, speed in conditions:
        case = FlightCase(
            aircraft,
            manoeuvre_name,
            f"JSBSim {aircraft}: {manoeuvre_name} at {altitude:g} ft, {speed:g} kt true",
            altitude,
            speed,
            duration_s,
            signals,
        )
        try:
            flight = fly(case, properties)
        except FlightError as error:
            failures.append(f"{altitude:g} ft {speed:g} kt: {error}")
            continue
        history = resimulate(AeroModel(converted.database), flight, converted.inputs)
        table = compare_histories(
            reference_history(flight),
            history,
            channels=list(RESIMULATION_TOLERANCES),
            tolerances=RESIMULATION_TOLERANCES,
        )
        return Resimulation(flight, history, table)
    raise FlightError(f"JSBSim {aircraft}: trims at none of the conditions ({'; '.join(failures)})")
