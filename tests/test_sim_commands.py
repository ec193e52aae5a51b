"""The command-line functions: named manoeuvres and input files to history files and plots."""

from __future__ import annotations

import json
import shutil
from importlib import resources

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from highalpha.cli import app
from highalpha.cli.sim import compare_command, sim_command, trim_command
from highalpha.sim import InputError, SimulationError, f16, read_history, trim
from highalpha.sim.manoeuvres import MANOEUVRES, manoeuvre


def test_every_named_manoeuvre_builds() -> None:
    for name in MANOEUVRES:
        scripted = manoeuvre(name)
        assert scripted.description
    channels = {s.channel for s in manoeuvre("pitch-roll-doublets").signals}
    assert channels == {"pitch_force", "roll_force"}
    with pytest.raises(InputError, match="unknown manoeuvre 'loop'"):
        manoeuvre("loop")


def test_sim_command_writes_history_and_strip_chart(tmp_path) -> None:
    out = tmp_path / "doublet.csv"
    summary = sim_command(
        "pitch-doublet", out, altitude=10_000.0, airspeed=400.0, duration=4.0, rate=120.0, plot=True
    )
    assert summary["completed"] and summary["rows"] == 481
    assert summary["trim"]["vtas_kt"] == pytest.approx(400.0)
    history = read_history(out)
    assert history.frame["time"].iloc[-1] == pytest.approx(4.0)
    assert "Cm.basic" in history.channels and history.units["nz"] == "g"
    assert np.ptp(history["nz"]) > 0.2  # the doublet did something
    png = tmp_path / "doublet.png"
    assert summary["plot"] == str(png) and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_sim_command_with_an_input_file_and_compare(tmp_path) -> None:
    time = np.arange(0.0, 3.0 + 1e-9, 0.01)
    frame = pd.DataFrame({"time": time, "roll_force": np.where((time > 1) & (time < 2), 20.0, 0.0)})
    inputs = tmp_path / "stick.csv"
    frame.to_csv(inputs, index=False)
    first = sim_command(
        str(inputs), tmp_path / "a.parquet", airspeed=350.0, rate=100.0, components=False
    )
    assert first["duration_s"] == pytest.approx(3.0) and first["rate_hz"] == 100.0
    history = read_history(tmp_path / "a.parquet")
    assert np.abs(history["phi"]).max() > 5.0
    second = sim_command(
        str(inputs), tmp_path / "b.parquet", airspeed=350.0, rate=100.0, components=False
    )
    same = compare_command(first["history"], second["history"])
    assert same["passed"] is True
    assert all(row["max_abs_difference"] == 0.0 for row in same["table"])
    off = sim_command(
        str(inputs), tmp_path / "c.parquet", airspeed=350.0, rate=100.0, fcs=False, components=False
    )
    differs = compare_command(first["history"], off["history"], out=tmp_path / "cmp.csv")
    assert differs["passed"] is False  # without the roll CAS the stick does nothing
    assert (tmp_path / "cmp.csv").is_file()


def test_trim_command() -> None:
    summary = trim_command(10_000.0, 400.0, turn_rate=3.0)
    assert summary["kind"] == "turn" and "residuals" in summary["text"]
    assert abs(summary["turn_rate_deg_s"] - 3.0) < 1e-12


def test_command_errors(tmp_path) -> None:
    with pytest.raises(InputError, match="neither a manoeuvre"):
        sim_command("barrel-roll", tmp_path / "x.csv")
    with pytest.raises(SimulationError, match=r"must end in \.csv or \.parquet"):
        sim_command("pitch-doublet", tmp_path / "x.txt")
    with pytest.raises(SimulationError, match="rate must be positive"):
        sim_command("pitch-doublet", tmp_path / "x.csv", rate=0.0)
    with pytest.raises(InputError, match="no such input file"):
        sim_command(str(tmp_path / "missing.csv"), tmp_path / "x.csv")


def test_trim_takes_another_aircraft_file_and_database_folder(tmp_path) -> None:
    """--aircraft FILE and --db FOLDER reach the vehicle.

    References: the same F-16 data through the library (a heavier aircraft's weight set with
    ``with_mass``; the bundled database by name) and level-flight physics (at the same speed and
    height a heavier aircraft trims at higher alpha; level flight has ``nz = cos(theta)``).
    """
    source = resources.files("highalpha") / "data"
    text = (source / "aircraft" / "f16.yaml").read_text()
    assert "weight: {value: 20500.0," in text
    heavy = tmp_path / "heavy.yaml"
    heavy.write_text(text.replace("weight: {value: 20500.0,", "weight: {value: 24600.0,"))
    folder = tmp_path / "f16_copy"
    shutil.copytree(str(source / "databases" / "f16"), folder)
    runner = CliRunner()
    result = runner.invoke(
        app, ["trim", "--aircraft", str(heavy), "--db", str(folder), "--airspeed", "350", "--json"]
    )
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    assert summary["weight_lbf"] == 24600.0
    library = trim(f16(weight=24600.0), 10_000.0, 350.0 * 6076.115485564304 / 3600.0)
    assert abs(summary["alpha_deg"] - library.alpha_deg) < 1e-6
    # level, wings level: the body-axis load factor is cos(theta) (gravity's body z part)
    assert abs(summary["nz_g"] - np.cos(np.radians(summary["theta_deg"]))) < 1e-6
    light = trim(f16(), 10_000.0, 350.0 * 6076.115485564304 / 3600.0)
    assert summary["alpha_deg"] > light.alpha_deg + 0.3
    missing = runner.invoke(app, ["trim", "--aircraft", str(tmp_path / "none.yaml")])
    assert missing.exit_code == 1 and "none.yaml" in missing.output
    assert len(missing.output.strip().splitlines()) == 1
