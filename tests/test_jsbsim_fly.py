"""Flying JSBSim into a flight record: time alignment, mass properties, truth channels.

References: JSBSim's own outputs and identities. Its ``accelerations/a-pilot-*`` are the eye-point
specific force formed with the previous step's force and angular acceleration, so the record's
accelerometer (the same formula at the sample instant) must equal JSBSim's a-pilot one step
later to round-off (1e-9 ft/s^2); the truth's coefficients are JSBSim's forces and moments, which
the imported database evaluated at the truth's inputs reproduces to rounding (1e-9 of scale).
Skipped without the ``jsbsim`` package.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

pytest.importorskip("jsbsim", reason="jsbsim is not installed (bench extra)")

from highalpha.aero import AeroModel
from highalpha.cli import app
from highalpha.flight import read_record
from highalpha.jsbsim import convert_aircraft
from highalpha.jsbsim.flight import FlightCase, fly, read_aero_functions
from highalpha.jsbsim.manoeuvres import manoeuvre
from highalpha.jsbsim.record import (
    RecordOptions,
    SurfaceMap,
    eyepoint_specific_force,
    flight_record,
    write_flight,
)

pytestmark = pytest.mark.peer
runner = CliRunner()


@pytest.fixture(scope="module")
def f16_flight():
    inputs = convert_aircraft("f16").inputs
    surfaces = SurfaceMap.for_inputs(inputs)
    case = FlightCase("f16", "doublets", "test", 10_000.0, 300.0, 16.0, manoeuvre("doublets"))
    properties = [*surfaces.properties(), *(a for u in inputs.values() for a in u.aliases)]
    return fly(case, [*properties, *read_aero_functions("f16")]), inputs, surfaces


def _vectors(flight, pattern: str, axes: str) -> np.ndarray:
    return np.stack([flight.data[pattern.format(a)] for a in axes], axis=1)


def test_accelerometer_is_jsbsims_a_pilot_one_step_earlier(f16_flight):
    flight, _, surfaces = f16_flight
    record = flight_record(flight, RecordOptions(), surfaces)
    instant = np.stack([record.get(a) for a in ("ax", "ay", "az")], axis=1)
    np.testing.assert_allclose(instant, eyepoint_specific_force(flight), rtol=0, atol=1e-12)
    a_pilot = _vectors(flight, "accelerations/a-pilot-{}-ft_sec2", "xyz")
    force = (
        _vectors(flight, "forces/fb{}-total-lbs", "xyz")
        / flight.data["inertia/mass-slugs"][:, None]
    )
    omega = _vectors(flight, "velocities/{}i-rad_sec", "pqr")
    omega_dot = _vectors(flight, "accelerations/{}idot-rad_sec2", "pqr")
    arm = flight.layout.body_from_rp(flight.layout.eyepoint_in)[None, :] - flight.cg_ft
    lagged = (
        force[:-1]
        + np.cross(omega_dot[:-1], arm[1:])
        + np.cross(omega[1:], np.cross(omega[1:], arm[1:]))
    )
    np.testing.assert_allclose(a_pilot[1:], lagged, rtol=0, atol=1e-9)
    assert np.abs(instant - a_pilot).max() > 0.1  # the doublets make the lag visible


def test_record_has_states_surfaces_thrust_and_mass_per_slice(f16_flight):
    flight, _, surfaces = f16_flight
    record = flight_record(flight, RecordOptions(), surfaces)
    d = flight.data
    np.testing.assert_allclose(record.get("dh"), np.degrees(d["fcs/elevator-pos-rad"]))
    np.testing.assert_allclose(record.get("da"), -np.degrees(d["fcs/aileron-pos-rad"]))
    np.testing.assert_allclose(record.get("thrust"), d["forces/fbx-prop-lbs"])
    np.testing.assert_allclose(record.get("Ixz"), -d["inertia/ixz-slugs_ft2"])
    weight = record.get("weight")
    assert weight[0] - weight[-1] > 1.0  # fuel burns, the record follows it
    assert np.ptp(record.get("p")) > 0.3 and np.ptp(record.get("dr")) > 1.0


def test_truth_coefficients_are_the_imported_database_along_the_flight(f16_flight, tmp_path):
    flight, inputs, surfaces = f16_flight
    paths = write_flight(flight, tmp_path / "f16.parquet", surfaces=surfaces, inputs=inputs)
    truth = pd.read_parquet(paths["truth"])
    model = AeroModel(convert_aircraft("f16").database)
    values = {n: truth[f"input:{n}"].to_numpy() for n in model.inputs}
    result = model.evaluate(keep="totals", **values)
    for coefficient, ours in result.total.items():
        jsbsim = truth[coefficient].to_numpy()
        error = np.abs(ours - jsbsim).max() / np.abs(jsbsim).max()
        assert error < 1e-9, (coefficient, error)
    record = read_record(paths["record"])
    np.testing.assert_allclose(record.get("time"), truth["time"], rtol=0, atol=1e-12)
    inputs_file = pd.read_parquet(paths["inputs"])
    assert {"fcs/elevator-cmd-norm", "fcs/aileron-cmd-norm"} <= set(inputs_file.columns)


def test_fly_command_writes_record_truth_and_inputs(tmp_path):
    out = tmp_path / "c172p.parquet"
    result = runner.invoke(
        app,
        ["jsbsim", "fly", "c172p", "--manoeuvre", "pitch-3211", "--speed", "100", "--altitude",
         "3000", "--duration", "6", "--out", str(out), "--json"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    report = json.loads(result.output)
    assert report["samples"] == 721
    record = read_record(out)
    assert len(record) == 721 and record.has("dh") and record.has("weight")
    assert (tmp_path / "c172p.truth.parquet").is_file()
    again = runner.invoke(app, ["jsbsim", "fly", "c172p", "--out", str(out)])
    assert again.exit_code == 1 and "exists" in again.output


def test_fly_refuses_an_unknown_manoeuvre_in_one_line(tmp_path):
    out = tmp_path / "x.parquet"
    result = runner.invoke(app, ["jsbsim", "fly", "f16", "--manoeuvre", "loop", "--out", str(out)])
    assert result.exit_code == 1
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "unknown manoeuvre 'loop'" in lines[0]
    assert list(tmp_path.iterdir()) == []
