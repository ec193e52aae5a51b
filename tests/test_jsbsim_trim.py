"""The trim of an imported JSBSim aircraft against JSBSim's own trim at the same condition.

Reference: JSBSim's full trim (``simulation/do_simple_trim = 1``: throttle, alpha and elevator
for udot = wdot = qdot = 0, ailerons and rudder for the lateral axes) of the c172p and the 737 of
its Python package. highalpha trims the imported aerodynamics with the declared pitch surface at
JSBSim's mass, with JSBSim's roll and yaw surfaces and the other model channels (propeller wash,
flaps, gear) held at JSBSim's trim values, over the WGS-84 Earth JSBSim flies (a flat Earth with
standard gravity lacks the 0.35 % centrifugal relief of the equator: 0.014 deg of the c172p's
alpha). Thrust solved for, along the thrust axis at the thrust point of the aircraft file.

Tolerances: JSBSim's trim stops with |udot|, |wdot| < 2e-4 ft/s^2 and |qdot| < 1e-7 rad/s^2
(asserted below), worth < 1e-4 deg of alpha; the larger difference is that JSBSim's trimmed
start flies straight in inertial space while highalpha's follows the Earth's curvature, so its
lift is m V^2 / R less: 0.07 % of the 737's weight at 675 ft/s, 0.002 deg of alpha, 0.004 deg
of elevator, 0.05 % of thrust. The bounds below are twice the 737's figures (measured in
docs/validation/jsbsim_import.md) and ten times the c172p's.
Skipped without the ``jsbsim`` package.
"""

from __future__ import annotations

import dataclasses
import math

import pytest

pytest.importorskip("jsbsim", reason="jsbsim is not installed (bench extra)")

from highalpha.aero import load_model
from highalpha.aircraft import load_aircraft
from highalpha.dynamics.earth import wgs84_earth
from highalpha.jsbsim import import_aircraft
from highalpha.jsbsim.flight import FlightCase, fly
from highalpha.jsbsim.importer import convert_aircraft
from highalpha.jsbsim.record import PROPULSION_CHANNELS, input_values, mass_properties_at
from highalpha.sim.generic import aircraft_vehicle
from highalpha.sim.trim import trim

pytestmark = pytest.mark.peer

RESIDUALS = (
    "accelerations/udot-ft_sec2",
    "accelerations/wdot-ft_sec2",
    "accelerations/qdot-rad_sec2",
)
# (aircraft, altitude ft, KTAS, alpha deg, elevator deg, relative thrust): bounds from the module
# docstring.
CASES = [
    ("c172p", 4000.0, 100.0, 0.002, 0.004, 1e-4),
    ("737", 20000.0, 400.0, 0.006, 0.008, 1e-3),
]


@pytest.mark.parametrize(("name", "altitude", "speed", "d_alpha", "d_pitch", "d_thrust"), CASES)
def test_trim_matches_jsbsim_trim(tmp_path, name, altitude, speed, d_alpha, d_pitch, d_thrust):
    converted = convert_aircraft(name)
    properties = [
        *(alias for use in converted.inputs.values() for alias in use.aliases),
        *(use.spec.readback for use in converted.inputs.values()),
        *RESIDUALS,
    ]
    flight = fly(FlightCase(name, "trim", "JSBSim trim", altitude, speed, 1.0 / 120.0), properties)
    at_trim = {key: float(values[0]) for key, values in flight.data.items()}
    assert abs(at_trim[RESIDUALS[0]]) < 2e-4 and abs(at_trim[RESIDUALS[1]]) < 2e-4
    assert abs(at_trim[RESIDUALS[2]]) < 1e-7

    import_aircraft(name, tmp_path / name, states=0)
    aircraft = load_aircraft(tmp_path / name / "aircraft.yaml")
    aircraft = dataclasses.replace(aircraft, mass=mass_properties_at(flight, 0))
    vehicle = dataclasses.replace(
        aircraft_vehicle(load_model(tmp_path / name / "database"), aircraft), earth=wgs84_earth()
    )
    values = {key: float(v[0]) for key, v in input_values(flight, converted.inputs).items()}
    pitch = aircraft.surface_for_role("pitch")
    surfaces = {s.name: values[s.name] for s in aircraft.surfaces if s is not pitch}
    channels = {
        key: value
        for key, value in values.items()
        if key in vehicle.channels and key not in surfaces and key != pitch.name
    }
    result = trim(
        vehicle,
        at_trim["position/h-sl-ft"],
        at_trim["velocities/vt-fps"],
        surfaces=surfaces,
        channels=channels,
    )
    jsbsim_thrust = math.hypot(
        at_trim[PROPULSION_CHANNELS["thrust_fx"]], at_trim[PROPULSION_CHANNELS["thrust_fz"]]
    )
    assert result.alpha_deg == pytest.approx(math.degrees(at_trim["aero/alpha-rad"]), abs=d_alpha)
    assert result.surfaces[pitch.name] == pytest.approx(values[pitch.name], abs=d_pitch)
    assert result.thrust_lbf == pytest.approx(jsbsim_thrust, rel=d_thrust)
    # the check discriminates: the elevator moves the pitch moment by far more than the bound
    assert abs(values[pitch.name]) > 10.0 * d_pitch
