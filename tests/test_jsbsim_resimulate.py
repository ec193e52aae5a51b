"""JSBSim aircraft flown again in highalpha's simulator (FCS none, recorded propulsion).

Reference: JSBSim's own flight of the same aircraft (trimmed, doublets through its FCS). highalpha
flies the imported aerodynamics from JSBSim's first state with JSBSim's surface positions and
propulsive forces, and must stay within the simulator-qualification tolerances
(``QUALIFICATION_TOLERANCES``: alpha and theta 1.5 deg, V 3 kt, p 10 % or 2 deg/s) over 10 s,
and within the same kind of band on beta, phi (1.5 deg), q and r (2 deg/s). The remaining
differences come from the Earth models (JSBSim's rotating WGS-84 with J2 gravity against a flat
Earth: some feet of altitude over 10 s), so the bands are not tight; the control run (propulsion
left out) shows they discriminate. Skipped without the ``jsbsim`` package.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("jsbsim", reason="jsbsim is not installed (bench extra)")

from highalpha.aero import AeroModel
from highalpha.jsbsim import convert_aircraft
from highalpha.jsbsim.flight import FlightCase, fly
from highalpha.jsbsim.manoeuvres import manoeuvre
from highalpha.jsbsim.resimulate import (
    imported_vehicle,
    initial_condition,
    model_channel_inputs,
    reference_history,
    resimulate,
)
from highalpha.sim import SimulationError, simulate
from highalpha.validation.compare import QUALIFICATION_TOLERANCES, Tolerance, compare_histories

pytestmark = pytest.mark.peer

TOLERANCES = QUALIFICATION_TOLERANCES | {
    "beta": Tolerance(absolute=1.5),
    "phi": Tolerance(absolute=1.5),
    "q": Tolerance(absolute=math.radians(2.0)),
    "r": Tolerance(absolute=math.radians(2.0)),
}
# (aircraft, altitude ft, true airspeed kt): conditions where each trims in JSBSim.
CASES = [("c172p", 4000.0, 100.0), ("737", 20000.0, 400.0), ("A320", 20000.0, 350.0)]


def _flight(name: str, altitude: float, speed: float):
    converted = convert_aircraft(name)
    properties = [
        *(alias for use in converted.inputs.values() for alias in use.aliases),
        *(use.spec.readback for use in converted.inputs.values()),
    ]
    case = FlightCase(name, "doublets", "test", altitude, speed, 10.0, manoeuvre("doublets"))
    return converted, fly(case, properties)


@pytest.mark.parametrize(("name", "altitude", "speed"), CASES)
def test_imported_aircraft_flies_as_in_jsbsim(name, altitude, speed):
    converted, flight = _flight(name, altitude, speed)
    history = resimulate(AeroModel(converted.database), flight, converted.inputs)
    reference = reference_history(flight)
    table = compare_histories(reference, history, channels=list(TOLERANCES), tolerances=TOLERANCES)
    assert table["passed"].all(), table[["max_abs_difference", "tolerance", "passed"]]
    # the doublets move the aircraft well beyond the differences
    assert np.ptp(reference["alpha"]) > 2.0 and np.ptp(reference["p"]) > 0.3
    assert history.metadata["completed"]
    # the surfaces the model read are JSBSim's, to interpolation round-off
    elevator = history["input.elevator"]
    np.testing.assert_allclose(
        elevator, np.degrees(flight.data["fcs/elevator-pos-rad"]), rtol=0, atol=1e-9
    )


def test_the_comparison_fails_without_the_propulsion():
    converted, flight = _flight(*CASES[0])
    model = AeroModel(converted.database)
    vehicle = imported_vehicle(model, flight).replace(thrust=False)
    dt = 1.0 / flight.case.rate_hz
    history = simulate(
        vehicle,
        initial_condition(vehicle, flight),
        model_channel_inputs(vehicle, flight, converted.inputs),
        duration=round(10.0 / dt) * dt,
        dt=dt,
    )
    table = compare_histories(reference_history(flight), history, tolerances=TOLERANCES)
    passed = table.loc["V", "passed"]
    assert passed is not None and not passed, table.loc["V"]


def test_a_model_channel_must_be_a_model_input():
    converted, flight = _flight(*CASES[0])
    vehicle = imported_vehicle(AeroModel(converted.database), flight)
    with pytest.raises(SimulationError, match="canard"):
        vehicle.replace(channels=(*vehicle.channels, "canard"))
    with pytest.raises(SimulationError, match="'alpha' is a simulation variable"):
        vehicle.replace(channels=(*vehicle.channels, "alpha"))
