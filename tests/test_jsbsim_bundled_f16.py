"""A JSBSim F-16 flight, logged as a CSV with a channel map, through ``check``, ``extract``,
Overdrive and a surface replay with the bundled TP-1538 ``f16`` model.

Reference: JSBSim itself. The flight's truth file holds JSBSim's own aerodynamic coefficients
(moments about the c.g.) along the flight. Overdrive's residual (the extracted coefficient less
the bundled model) must therefore be JSBSim's coefficient less the bundled model, to 1 % of each
coefficient's range over the flight (the extraction's accuracy against JSBSim,
tests/test_jsbsim_overdrive.py). The two F-16 models differ by more than that in Cm, and the
report must say so. The record is exact (no sensor noise): what ``check`` finds is the rotating
Earth under JSBSim's flight, seen through flat-Earth kinematics, bounded by the Earth's rate
(7.3e-5 rad/s) and its centripetal and Coriolis accelerations (0.11 and 2 x 7.3e-5 x V ft/s^2).
Skipped without the ``jsbsim`` package.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

pytest.importorskip("jsbsim", reason="jsbsim is not installed (bench extra)")

from highalpha.aero import AeroModel
from highalpha.cli import app
from highalpha.correlation import overdrive
from highalpha.database import load_database
from highalpha.flight import read_record

pytestmark = pytest.mark.peer
runner = CliRunner()
COEFFICIENTS = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")
EARTH_RATE = 7.292115e-5  # rad/s


@pytest.fixture(scope="module")
def flight(tmp_path_factory) -> dict[str, Path]:
    """JSBSim's F-16 flown through doublets at 10,000 ft and 300 kt, and its aircraft data."""
    folder = tmp_path_factory.mktemp("jsbsim-f16-csv")
    record = folder / "f16.csv"
    flown = runner.invoke(app, ["jsbsim", "fly", "f16", "--out", str(record)])
    assert flown.exit_code == 0, flown.output
    imported = runner.invoke(
        app, ["aircraft", "import-jsbsim", "f16", "--out", str(folder / "jsbsim-f16")]
    )
    assert imported.exit_code == 0, imported.output
    assert (folder / "f16.csv.yaml").is_file()  # the channel map beside the CSV
    return {
        "record": record,
        "truth": folder / "f16.truth.parquet",
        "aircraft": folder / "jsbsim-f16" / "aircraft.yaml",
        "database": folder / "jsbsim-f16" / "database",
    }


def test_check_finds_only_the_rotating_earth(flight, tmp_path):
    out = tmp_path / "checked"
    result = runner.invoke(
        app,
        ["check", str(flight["record"]), "--aircraft", str(flight["aircraft"]),
         "--out", str(out), "--json"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    document = json.loads(result.stdout)
    assert document["record"] == "JSBSim f16/doublets"
    assert (out / "record.parquet").is_file()
    estimates = document["estimates"]
    speed = float(read_record(flight["record"]).get("V").mean())
    for gyro in ("p", "q", "r"):
        assert abs(estimates[gyro]["bias"]) < 2.0 * EARTH_RATE, (gyro, estimates[gyro])
    for accelerometer in ("ax", "ay", "az"):
        bound = 0.11 + 2.0 * EARTH_RATE * speed
        assert abs(estimates[accelerometer]["bias"]) < bound, (accelerometer, bound)
    for vane in ("alpha_vane", "beta_vane"):
        assert abs(estimates[vane]["scale"] - 1.0) < 0.01, estimates[vane]


@pytest.mark.parametrize("reconstruct", [False, True], ids=["as recorded", "reconstructed"])
def test_extract_gives_jsbsims_coefficients(flight, tmp_path, reconstruct):
    out = tmp_path / "coefficients.csv"
    arguments = ["extract", str(flight["record"]), "--aircraft", str(flight["aircraft"])]
    arguments += ["--out", str(out)] + (["--reconstruct"] if reconstruct else [])
    result = runner.invoke(app, arguments)
    assert result.exit_code == 0, result.output
    extracted = pd.read_csv(out)
    truth = pd.read_parquet(flight["truth"])
    valid = extracted["valid"].to_numpy(bool)
    assert valid.mean() > 0.99
    for c in COEFFICIENTS:
        jsbsim = truth[f"{c}_cg" if c in ("Cl", "Cm", "Cn") else c].to_numpy()
        error = extracted[c].to_numpy()[valid] - jsbsim[valid]
        assert np.sqrt(np.mean(error**2)) <= 0.01 * np.ptp(jsbsim), c


def test_overdrive_reports_the_difference_of_the_two_f16_models(flight, tmp_path):
    record = read_record(flight["record"])
    truth = pd.read_parquet(flight["truth"])
    model = AeroModel(load_database("f16"))
    result = overdrive([("JSBSim f16", record)], model, aircraft=flight["aircraft"])
    (one,) = result.records
    assert one.ok, one.error
    slices = one.slices
    valid = slices["valid"].to_numpy()
    assert valid.mean() > 0.99
    for c in COEFFICIENTS:
        jsbsim = truth[f"{c}_cg" if c in ("Cl", "Cm", "Cn") else c].to_numpy()
        ours = slices[f"model.{c}"].to_numpy()
        residual = slices[f"residual.{c}"].to_numpy()
        miss = residual[valid] - (jsbsim - ours)[valid]
        assert np.sqrt(np.mean(miss**2)) <= 0.01 * np.ptp(jsbsim), c
    # JSBSim's F-16 pitches up more than TP-1538's at these states, and Overdrive says where
    finding = one.findings["Cm"]
    assert finding.significant, finding.sentence()
    region = finding.worst_region
    jsbsim_cm = truth["Cm_cg"].to_numpy()
    inside = (
        valid & (slices["alpha"] >= region["alpha"][0]) & (slices["alpha"] <= region["alpha"][1])
    )
    difference = float(np.mean((jsbsim_cm - slices["model.Cm"].to_numpy())[inside]))
    assert abs(region["mean_residual"] - difference) <= 0.01 * np.ptp(jsbsim_cm)
    assert difference > 10.0 * region["standard_error"]
    assert "too nose-down" in finding.sentence()
    out = tmp_path / "od"
    cli = runner.invoke(
        app,
        ["overdrive", str(flight["record"]), "--db", "f16", "--aircraft", str(flight["aircraft"]),
         "--out", str(out), "--no-png"],
    )  # fmt: skip
    assert cli.exit_code == 0, cli.output
    assert "too nose-down" in cli.output and (out / "index.html").is_file()


def test_surface_replay_tells_the_two_models_apart(flight, tmp_path):
    verdict = {}
    for name, database in (("f16", "f16"), ("jsbsim", str(flight["database"]))):
        result = runner.invoke(
            app,
            ["replay", str(flight["record"]), "--db", database, "--aircraft",
             str(flight["aircraft"]), "--inputs", "surfaces", "--segment", "5",
             "--out", str(tmp_path / name), "--json"],
        )  # fmt: skip
        assert result.exit_code == 0, result.output
        (replay,) = json.loads(result.stdout)["replays"]
        verdict[name] = replay
    # JSBSim's own aerodynamics fly its record inside the tolerances; TP-1538's do not
    assert verdict["jsbsim"]["passed"], verdict["jsbsim"]["failing"]
    assert not verdict["f16"]["passed"] and "alpha" in verdict["f16"]["failing"]
    assert verdict["f16"]["alpha_max_deg"] > 10.0 * verdict["jsbsim"]["alpha_max_deg"]
