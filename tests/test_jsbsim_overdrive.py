"""A JSBSim flight through extraction and Overdrive against the imported model of its aircraft.

Reference: JSBSim itself. The record's truth (``<stem>.truth.parquet``) holds JSBSim's own
aerodynamic coefficients along the flight (forces and moments about the c.g. from its force
and moment sums), so the coefficients extracted from the record's accelerometer, gyros and air data
must reproduce them, and the imported database, evaluated at the extracted states with the
recorded surfaces and JSBSim states (``alpha_dot``, stall hysteresis, propeller-induced velocity)
passed through, must leave no significant residual. Tolerance: 1 % RMS of each coefficient's
range over the flight; the record is noise-free, so what remains is the rate differentiation
(degree-4 local polynomials at 120 Hz) and JSBSim's own one-step lags (its alpha_dot), well under
that. Skipped without the ``jsbsim`` package.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

pytest.importorskip("jsbsim", reason="jsbsim is not installed (bench extra)")

from highalpha.aero import AeroModel
from highalpha.aircraft import load_aircraft
from highalpha.cli import app
from highalpha.correlation import overdrive
from highalpha.database import Edit, apply_edits, load_database
from highalpha.flight import FlightRecord, read_record
from highalpha.identification import ExtractionError, extract_coefficients
from highalpha.jsbsim import convert_aircraft
from highalpha.jsbsim.flight import FlightCase, fly
from highalpha.jsbsim.manoeuvres import manoeuvre
from highalpha.jsbsim.record import RecordOptions, SurfaceMap, flight_record, write_flight

pytestmark = pytest.mark.peer
runner = CliRunner()

#: (aircraft, altitude ft, true airspeed kt): a light propeller aircraft, two jet transports and
#: a fighter. (JSBSim's Concorde has principal inertias no mass distribution has: its records
#: are refused.)
FLIGHTS = (
    ("c172p", 4_000.0, 100.0),
    ("737", 20_000.0, 400.0),
    ("A320", 20_000.0, 350.0),
    ("f16", 10_000.0, 300.0),
)
COEFFICIENTS = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")


def _flown(tmp_path_factory, name: str, altitude: float, speed: float):
    """Fly the doublets in JSBSim; write record, truth and the import's aircraft.yaml."""
    converted = convert_aircraft(name)
    inputs = converted.inputs
    surfaces = SurfaceMap.for_inputs(inputs)
    signals = manoeuvre("doublets")
    duration = max(s.end_s for s in signals) + 3.0
    case = FlightCase(name, "doublets", f"{name} doublets", altitude, speed, duration, signals)
    properties = [*surfaces.properties()]
    properties += [a for use in inputs.values() for a in (*use.aliases, use.spec.readback)]
    flight = fly(case, properties)
    folder = tmp_path_factory.mktemp(f"jsbsim-{name}")
    paths = write_flight(flight, folder / "record.parquet", surfaces=surfaces, inputs=inputs)
    aircraft_file = folder / "aircraft.yaml"
    aircraft_file.write_text(yaml.safe_dump(converted.description, sort_keys=False))
    return converted, flight, paths, aircraft_file


@pytest.fixture(scope="module", params=FLIGHTS, ids=[f[0] for f in FLIGHTS])
def flown(request, tmp_path_factory):
    return _flown(tmp_path_factory, *request.param)


def test_imported_aircraft_file_gives_jsbsims_geometry_and_dry_weight(flown):
    _, flight, _, aircraft_file = flown
    aircraft = load_aircraft(aircraft_file)
    layout = flight.layout
    geometry = aircraft.geometry
    assert (geometry.wing_area, geometry.span, geometry.mean_aerodynamic_chord) == (
        layout.wing_area,
        layout.span,
        layout.chord,
    )
    # JSBSim's weight at trim is the empty weight, the point masses and the fuel (1e-9: sums)
    dry = flight.trim["weight_lbs"] - flight.trim["fuel_lbs"]
    assert aircraft.mass.weight == pytest.approx(dry, rel=1e-9)
    assert aircraft.engine is None and aircraft.nozzle is None


def test_extracted_coefficients_match_jsbsims_within_one_percent_of_range(flown):
    _, _, paths, aircraft_file = flown
    record = read_record(paths["record"])
    truth = pd.read_parquet(paths["truth"])
    extraction = extract_coefficients(record, aircraft=aircraft_file)
    valid = extraction.valid
    assert valid.sum() > 0.99 * len(valid)  # only the differentiation window's ends are lost
    assert extraction.settings["thrust"].startswith("recorded propulsive force and moment")
    for c in COEFFICIENTS:
        reference = truth[f"{c}_cg" if c in ("Cl", "Cm", "Cn") else c].to_numpy()[valid]
        error = extraction.coefficients[c][valid] - reference
        rms = float(np.sqrt(np.mean(error**2)))
        assert rms <= 0.01 * np.ptp(reference), (c, rms, np.ptp(reference))


def test_overdrive_finds_no_significant_residual(flown):
    converted, _, paths, aircraft_file = flown
    record = read_record(paths["record"])
    # the imported surfaces and JSBSim states reach the model under the build-up's names
    assert {"elevator", "rudder"} <= set(record.passthrough)
    result = overdrive([("flight", record)], AeroModel(converted.database), aircraft=aircraft_file)
    (one,) = result.records
    assert one.ok, one.error
    assert one.slices["valid"].mean() > 0.99
    for c in COEFFICIENTS:
        finding = one.findings[c]
        assert not finding.significant, finding.sentence()
    # the model did see the recorded elevator (its channel, not a default of zero)
    elevator = one.slices["elevator"].to_numpy()
    np.testing.assert_allclose(elevator, record.get("elevator"), rtol=0, atol=1e-12)
    assert np.ptp(elevator) > 1.0


def test_overdrive_cli_runs_on_the_imported_aircraft(flown, tmp_path):
    converted, _, paths, aircraft_file = flown
    database = tmp_path / "database"
    converted.database.save(database)
    out = tmp_path / "od"
    result = runner.invoke(
        app,
        [
            "overdrive", str(paths["record"]), "--db", str(database),
            "--aircraft", str(aircraft_file), "--out", str(out), "--no-png",
        ],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert result.output.count("no significant residual") == 12  # record and campaign
    assert (out / "index.html").is_file()


def test_a_model_input_the_record_lacks_is_one_error_and_nothing_written(flown, tmp_path):
    converted, flight, _, aircraft_file = flown
    # a model whose elevator has no default, and a record without the build-up's channels
    buildup = dict(converted.database.buildup or {})
    buildup["inputs"] = [
        {k: v for k, v in item.items() if not (item["name"] == "elevator" and k == "default")}
        for item in buildup["inputs"]
    ]
    database = tmp_path / "database"
    converted.database.derive("elevator required", buildup=buildup).save(database)
    surfaces = SurfaceMap.for_inputs(converted.inputs)
    record_file = flight_record(flight, surfaces=surfaces).write(tmp_path / "bare.parquet")
    out = tmp_path / "od"
    result = runner.invoke(
        app,
        [
            "overdrive", str(record_file), "--db", str(database),
            "--aircraft", str(aircraft_file), "--out", str(out), "--no-png",
        ],
    )  # fmt: skip
    assert result.exit_code == 1
    errors = [line for line in result.output.splitlines() if line.startswith("highalpha: error")]
    assert len(errors) == 1 and "elevator (deg)" in errors[0], result.output
    assert not out.exists() or not any(out.iterdir())


def test_extract_without_aircraft_data_names_the_option(flown, tmp_path):
    _, _, paths, aircraft_file = flown
    out = tmp_path / "x.parquet"
    result = runner.invoke(app, ["extract", str(paths["record"]), "--out", str(out)])
    assert result.exit_code == 1 and "no such aircraft data file" in result.output
    assert not out.exists()
    done = runner.invoke(
        app, ["extract", str(paths["record"]), "--out", str(out), "--aircraft", str(aircraft_file)]
    )
    assert done.exit_code == 0, done.output
    assert out.is_file()


def test_propulsion_needs_all_six_channels_or_a_thrust_line(flown):
    converted, flight, _, aircraft_file = flown
    surfaces = SurfaceMap.for_inputs(converted.inputs)
    # the body-x force alone: the imported aircraft has no thrust line to put it on
    x_only = flight_record(flight, RecordOptions(thrust="x_force"), surfaces)
    with pytest.raises(ExtractionError, match="no thrust line"):
        extract_coefficients(x_only, aircraft=aircraft_file)
    full = flight_record(flight, RecordOptions(), surfaces)
    channels = {n: v for n, v in full.channels.items() if n in full.recorded and n != "thrust_l"}
    partial = FlightRecord.from_arrays(channels, full.sensors, full.constants)
    with pytest.raises(ExtractionError, match="but not thrust_l"):
        extract_coefficients(partial, aircraft=aircraft_file)


def test_update_fit_recovers_jsbsims_table_from_a_wrong_model(tmp_path_factory, tmp_path):
    """The dihedral effect of the c172p's import made 20 % too large (``Clb`` times 1.2) is
    fitted back from JSBSim's flight through ``update fit --aircraft``: the correction at the
    cells the flight determines recovers JSBSim's own values to 5 % of the error (noise-free
    record; the acceptance campaigns of the correlation hold 15 % with sensor noise)."""
    converted, _, paths, aircraft_file = _flown(tmp_path_factory, "c172p", 4_000.0, 100.0)
    wrong = apply_edits(
        converted.database,
        [Edit("scale", "Clb", value=1.2, reason="test: dihedral effect 20 % too large")],
        "wrong by 20 % in Clb",
    )
    wrong.save(tmp_path / "wrong")
    result = runner.invoke(
        app,
        [
            "update", "fit", str(paths["record"]), "--db", str(tmp_path / "wrong"),
            "--aircraft", str(aircraft_file), "--table", "Clb", "--out", str(tmp_path / "fit"),
            "--json",
        ],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    report = json.loads(result.output)["tables"]["Clb"]
    assert report["changed_cells"] == report["determined_cells"] >= 2
    truth = converted.database.tables["Clb"].values
    before = wrong.tables["Clb"].values
    after = load_database(tmp_path / "fit").tables["Clb"].values
    changed = before != truth
    assert changed.sum() == report["changed_cells"]
    np.testing.assert_array_less(
        np.abs(after - truth)[changed], 0.05 * np.abs(before - truth)[changed]
    )
