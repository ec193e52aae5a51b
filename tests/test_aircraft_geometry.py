"""F-16 reference geometry and mass properties: the data file vs TP-1538 Table I as verified in
the shared notes (US and SI values), per-run variation, validation, and data-file errors."""

from __future__ import annotations

import re
import shutil
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from highalpha.aero import load_model
from highalpha.aircraft import (
    STANDARD_GRAVITY_FT_S2,
    AircraftDataError,
    MassProperties,
    ReferenceGeometry,
    bundled_aircraft,
    field_units,
    load_aircraft,
)
from highalpha.database import load_database
from highalpha.fcs import layout as fcs_layout
from highalpha.sim import RecordedInput, Vehicle, simulate
from highalpha.sim.runner import InitialCondition
from highalpha.sim.vehicle import SimulationError, initial_state_from_flight

LB_PER_N = 1.0 / 4.4482216152605
SLUGFT2_PER_KGM2 = 1.0 / 1.3558179483314
FT_PER_M = 1.0 / 0.3048


def _number(text: str) -> float:
    return float(text.replace(",", ""))


@pytest.fixture(scope="module")
def notes_table_i(shared_path) -> dict[str, tuple[float, float]]:
    """(SI, US) pairs read from the Table I and Appendix B lines of the shared notes."""
    text = shared_path("data/tp1538/notes/MANIFEST.md").read_text(encoding="utf-8")
    n = r"([\d,]+(?:\.\d+)?)"
    patterns = {
        "weight": rf"Weight {n} N \({n} lb\)",
        "ixx": rf"Ix {n} kg·m² \({n} slug·ft²\)",
        "iyy": rf"Iy {n} \({n}\)",
        "izz": rf"Iz {n} \({n}\)",
        "ixz": rf"Ixz {n} \({n}\)",
        "span": rf"Span {n} m \({n} ft\)",
        "wing_area": rf"area {n} m² \({n} ft²\)",
        "mean_aerodynamic_chord": rf"MAC {n} m \({n} ft\)",
        "angular_momentum": rf"angular momentum fixed at\s+{n} kg·m²/s \({n} slug·ft²/s\)",
    }
    found = {}
    for key, pattern in patterns.items():
        match = re.search(pattern, text)
        assert match, f"notes: no match for {key}"
        found[key] = (_number(match.group(1)), _number(match.group(2)))
    match = re.search(r"reference CG ([\d.]+) c̄", text)
    assert match
    found["xcg"] = (float(match.group(1)), float(match.group(1)))
    return found


def test_data_file_matches_tp1538_table_i_from_the_notes(notes_table_i) -> None:
    aircraft = load_aircraft("f16")
    values = {
        "weight": aircraft.mass.weight,
        "ixx": aircraft.mass.ixx,
        "iyy": aircraft.mass.iyy,
        "izz": aircraft.mass.izz,
        "ixz": aircraft.mass.ixz,
        "span": aircraft.geometry.span,
        "wing_area": aircraft.geometry.wing_area,
        "mean_aerodynamic_chord": aircraft.geometry.mean_aerodynamic_chord,
        "angular_momentum": aircraft.engine.angular_momentum,
        "xcg": aircraft.mass.xcg,
    }
    si_to_us = {
        "weight": LB_PER_N,
        "ixx": SLUGFT2_PER_KGM2,
        "iyy": SLUGFT2_PER_KGM2,
        "izz": SLUGFT2_PER_KGM2,
        "ixz": SLUGFT2_PER_KGM2,
        "span": FT_PER_M,
        "wing_area": FT_PER_M**2,
        "mean_aerodynamic_chord": FT_PER_M,
        "angular_momentum": SLUGFT2_PER_KGM2,
        "xcg": 1.0,
    }
    for key, value in values.items():
        si, us = notes_table_i[key]
        assert value == us, key
        # The report's SI twin agrees to its printed precision (MAC 3.45 m: 3 digits).
        assert si * si_to_us[key] == pytest.approx(us, rel=2e-3), key
    assert aircraft.geometry.moment_reference_xcg == notes_table_i["xcg"][1]


def test_reference_values_and_derived_quantities() -> None:
    aircraft = load_aircraft()
    geometry, mass = aircraft.geometry, aircraft.mass
    assert (geometry.wing_area, geometry.span, geometry.mean_aerodynamic_chord) == (300, 30, 11.32)
    assert geometry.aspect_ratio == pytest.approx(3.0)
    # m = W / g0 with g0 = 9.80665 m/s^2 = 32.174049 ft/s^2.
    assert STANDARD_GRAVITY_FT_S2 == pytest.approx(32.174049, abs=1e-6)
    assert mass.mass == pytest.approx(637.1595, abs=1e-4)
    np.testing.assert_array_equal(
        mass.inertia_tensor(),
        [[9496.0, 0.0, -982.0], [0.0, 55814.0, 0.0], [-982.0, 0.0, 63100.0]],
    )
    np.testing.assert_array_equal(aircraft.cg_position_ft(), [0.0, 0.0, 0.0])
    assert aircraft.engine.thrust_database == "f100_engine"
    assert field_units(MassProperties)["ixz"] == "slug*ft^2"
    assert field_units(ReferenceGeometry)["mean_aerodynamic_chord"] == "ft"


def test_mass_properties_vary_per_run() -> None:
    aircraft = load_aircraft()
    # c.g. 5 % c̄ forward of the reference: 0.05 * 11.32 = 0.566 ft forward (+x).
    forward = aircraft.with_mass(xcg=0.30)
    np.testing.assert_allclose(forward.cg_position_ft(), [0.566, 0.0, 0.0], rtol=1e-12)
    aft = aircraft.with_mass(xcg=0.40, zcg=0.25, weight=18000.0)
    np.testing.assert_allclose(aft.cg_position_ft(), [-0.566, 0.0, 0.25], rtol=1e-12)
    assert aft.mass.mass == pytest.approx(18000.0 / 32.174049)
    np.testing.assert_allclose(aft.nozzle_arm_ft(), [-18.0 + 0.566, 0.0, -0.25], rtol=1e-12)
    assert aircraft.mass.xcg == 0.35  # the original is unchanged (frozen)
    packed = aft.mass.packed(aft.geometry)
    assert packed.mass == pytest.approx(aft.mass.mass)
    assert (packed.ixx, packed.iyy, packed.izz, packed.ixz) == (9496.0, 55814.0, 63100.0, 982.0)
    assert (packed.cg_x, packed.cg_y, packed.cg_z) == pytest.approx((-0.566, 0.0, 0.25))


def test_unphysical_mass_properties_are_refused() -> None:
    mass = load_aircraft().mass
    with pytest.raises(AircraftDataError, match="weight must be a finite positive number"):
        mass.with_changes(weight=-1.0)
    with pytest.raises(AircraftDataError, match="not positive definite"):
        mass.with_changes(ixz=30000.0)
    with pytest.raises(AircraftDataError, match="triangle inequality"):
        mass.with_changes(izz=70000.0)
    with pytest.raises(AircraftDataError, match=r"unknown field \['cg'\]"):
        mass.with_changes(cg=0.3)
    with pytest.raises(AircraftDataError, match="span must be a finite positive number"):
        ReferenceGeometry(300.0, 0.0, 11.32, 0.35)


def test_every_value_has_provenance_and_non_source_values_are_listed() -> None:
    aircraft = load_aircraft()
    for section, entries in aircraft.provenance.items():
        for name, entry in entries.items():
            assert entry["source"] in aircraft.references, (section, name)
            assert entry["status"] in {"source", "assumed", "estimated", "public"}
            assert entry.get("location"), (section, name)
    assert aircraft.provenance["nozzle"]["position"]["status"] == "estimated"
    assert "nozzle.position" in aircraft.estimated_values()
    assert "mass_properties.ixx" not in aircraft.estimated_values()
    assert "f16" in bundled_aircraft()


def _write_variant(tmp_path: Path, edit) -> Path:
    document = yaml.safe_load(bundled_aircraft()["f16"].read_text(encoding="utf-8"))
    edit(document)
    path = tmp_path / "variant.yaml"
    path.write_text(yaml.safe_dump(document, sort_keys=False), encoding="utf-8")
    return path


def test_data_file_errors_name_the_field(tmp_path: Path) -> None:
    def wrong_unit(d):
        d["mass_properties"]["ixx"]["unit"] = "kg*m^2"

    with pytest.raises(
        AircraftDataError, match=r"mass_properties.ixx: unit 'kg\*m\^2' but the field"
    ):
        load_aircraft(_write_variant(tmp_path, wrong_unit))

    def unknown_source(d):
        d["reference_geometry"]["span"]["source"] = "wikipedia"

    with pytest.raises(AircraftDataError, match="source 'wikipedia' is not in references"):
        load_aircraft(_write_variant(tmp_path, unknown_source))

    def missing(d):
        del d["nozzle"]["max_rate"]

    with pytest.raises(AircraftDataError, match=r"nozzle\.max_rate is missing"):
        load_aircraft(_write_variant(tmp_path, missing))

    def aft_nozzle_moved(d):
        d["nozzle"]["position"]["value"] = [-17.0, 0.0, 0.0]
        d["mass_properties"]["xcg"]["value"] = 0.32

    changed = load_aircraft(_write_variant(tmp_path, aft_nozzle_moved))
    assert changed.nozzle.position == (-17.0, 0.0, 0.0)
    assert changed.mass.xcg == 0.32
    with pytest.raises(AircraftDataError, match="no such aircraft data file or bundled name"):
        load_aircraft("f15")


def test_an_aircraft_without_engine_tables_flies_with_recorded_propulsion(tmp_path: Path) -> None:
    """No engine or nozzle section: the data loads, thrust tables are refused by name, and a
    vehicle with recorded propulsion takes the thrust from its inputs.

    Reference: Newton's second law. Aerodynamics off, a constant recorded body-x force F along a
    level flight path gives du/dt = F / m (plus gravity's body-x part, zero at theta = 0).
    """

    def glider(d):
        del d["engine"], d["nozzle"]

    data = load_aircraft(_write_variant(tmp_path, glider))
    assert data.engine is None and data.nozzle is None
    with pytest.raises(AircraftDataError, match="has no engine thrust tables"):
        data.make_engine()
    model = load_model("f16")
    with pytest.raises(SimulationError, match="needs an engine"):
        Vehicle(model=model, aircraft=data, engine=None)
    vehicle = Vehicle(
        model=model, aircraft=data, engine=None, propulsion="recorded", aerodynamics=False
    )
    assert vehicle.model_channels()[:6] == (
        "thrust_fx", "thrust_fy", "thrust_fz", "thrust_l", "thrust_m", "thrust_n",
    )  # fmt: skip
    force = 2000.0  # lbf
    state = initial_state_from_flight(
        vehicle,
        altitude_ft=10_000.0,
        velocity_body_ft_s=(500.0, 0.0, 0.0),
        euler_rad=(0.0, 0.0, 0.0),
        body_rates_rad_s=(0.0, 0.0, 0.0),
        power_percent=0.0,
    )
    frame = pd.DataFrame({"time": [0.0, 2.0]} | {n: [0.0, 0.0] for n in vehicle.model_channels()})
    frame["thrust_fx"] = force
    frame["dh"] = frame["da"] = frame["dr"] = frame["dlef"] = 0.0
    inputs = RecordedInput.from_frame(
        frame, kind="surfaces", channels=(), model_channels=vehicle.model_channel_units()
    )
    start = InitialCondition(
        state, np.zeros(fcs_layout.N_PILOT_INPUTS), np.zeros(fcs_layout.N_ACTUATORS)
    )
    history = simulate(vehicle, start, inputs, duration=2.0, dt=0.01)
    expected = 500.0 + force / data.mass.mass * 2.0
    assert abs(history["u"][-1] - expected) < 1e-6 * expected
    assert np.allclose(history["X_thrust"], force)
    assert np.allclose(history["input.thrust_fx"], force)


def test_a_relative_thrust_database_is_found_beside_the_aircraft_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The folder named in engine.thrust_database is read relative to the aircraft file; the
    tables are the bundled engine's (reference: the bundled database loaded by name)."""
    bundled = resources.files("highalpha") / "data" / "databases" / "f100_engine"
    shutil.copytree(str(bundled), tmp_path / "engines" / "mine")

    def relative(d):
        d["engine"]["thrust_database"]["value"] = "engines/mine"

    path = _write_variant(tmp_path, relative)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    data = load_aircraft(path)
    assert Path(data.engine.thrust_database) == tmp_path / "engines" / "mine"
    engine = data.make_engine()
    reference = load_database("f100_engine")
    for name, table in reference.tables.items():
        np.testing.assert_array_equal(engine.database.tables[name].values, table.values)
