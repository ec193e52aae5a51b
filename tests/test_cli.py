"""The command line: JSON output against the Python API, one-line errors and exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from highalpha.cli import app
from highalpha.dynamics.atmosphere import us1976
from highalpha.fcs.system import F16ControlSystem

runner = CliRunner()


def test_model_eval_json_matches_the_api(f16_model) -> None:
    result = runner.invoke(
        app, ["model", "eval", "alpha=35", "beta=-5", "da=-8", "V=300", "p=0.2", "--json"]
    )
    assert result.exit_code == 0, result.output
    document = json.loads(result.output)
    inputs = {name: entry["value"] for name, entry in document["inputs"].items()}
    # dlef not given: scheduled as the FCS would, from alpha and qbar/ps at sea level
    air = us1976(0.0, units="US")
    lef = F16ControlSystem().lef_schedule_deg(
        35.0, 0.5 * float(air.density) * 300.0**2, air.pressure
    )
    assert inputs["dlef"] == pytest.approx(lef, rel=1e-14) and lef == 25.0  # the flap's limit
    assert document["inputs"]["dlef"]["source"].startswith("scheduled as the FCS would")
    assert document["inputs"]["alpha"]["source"] == "given"
    assert document["inputs"]["xcg"]["source"].startswith("default")
    expected = f16_model.evaluate(**inputs)
    # the JSON carries 15 significant digits: at most 5e-15 relative
    for coefficient, total in expected.total.items():
        assert document["total"][coefficient] == pytest.approx(total, rel=5e-15, abs=1e-300)
        for name, value in expected.components[coefficient].items():
            got = document["components"][coefficient][name]
            assert got == pytest.approx(value, rel=5e-15, abs=1e-300)


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["model", "eval", "alpha=35", "gamma=1", "V=300"], "unknown model input ['gamma']"),
        (["model", "eval", "alpha=abc", "V=300"], "alpha: 'abc' is not a number"),
        (["model", "eval", "alpha", "V=300"], "expected NAME=VALUE"),
        (["model", "eval", "alpha=inf", "V=300"], "alpha: 'inf' is not a finite number"),
        (["model", "eval", "alpha=10", "alpha=80", "V=300"], "alpha: given twice"),
        (["model", "eval", "alpha=true", "V=300"], "alpha: 'true' is not a number"),
        (["model", "eval", "alpha=1", "--db", "missing"], "no such database"),
        (["model", "plot", "CQ", "--out", "unused"], "unknown coefficient 'CQ'"),
    ],
)
def test_bad_input_is_one_line_and_non_zero(arguments, message) -> None:
    result = runner.invoke(app, arguments)
    assert result.exit_code == 1
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and message in lines[0]


def test_model_info_lists_tables_with_provenance() -> None:
    result = runner.invoke(app, ["model", "info"])
    assert result.exit_code == 0
    assert "Cl_rotary" in result.output and "estimated" in result.output
    assert "60 components" in result.output


def test_model_plot_writes_pngs(tmp_path: Path) -> None:
    result = runner.invoke(app, ["model", "plot", "Cm", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    files = sorted(p.name for p in tmp_path.glob("*.png"))
    assert "Cm_alpha_beta.png" in files and "Cm_alpha_dh.png" in files
    assert all((tmp_path / f).read_bytes()[:4] == b"\x89PNG" for f in files)


def test_db_log_shows_the_history() -> None:
    result = runner.invoke(app, ["db", "log", "f16"])
    assert result.exit_code == 0
    assert "built by highalpha.builders.f16_database" in result.output


def test_update_apply_and_db_diff(tmp_path: Path) -> None:
    edit = tmp_path / "edit.json"
    edit.write_text(
        '[{"kind": "add", "table": "CZ_basic", "region": {"alpha": [25, 45]}, "value": 0.2,'
        ' "reason": "stall normal force", "flights": ["F1"]}]'
    )
    out = tmp_path / "f16-v2"
    result = runner.invoke(app, ["update", "apply", str(edit), "--db", "f16", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "v2 (parent v1)" in result.output
    again = runner.invoke(app, ["update", "apply", str(edit), "--db", "f16", "--out", str(out)])
    assert again.exit_code == 1 and "already exists" in again.output
    diff = runner.invoke(app, ["db", "diff", "f16", str(out)])
    assert diff.exit_code == 0
    assert "CZ_basic: changed 475 cells, max |change| 0.2" in diff.output
    assert "alpha 25..45" in diff.output
    log = runner.invoke(app, ["db", "log", str(out)])
    assert "stall normal force" in log.output or "edits from edit.json" in log.output


def test_daveml_export_and_import_commands(tmp_path: Path) -> None:
    dml = tmp_path / "f16.dml"
    result = runner.invoke(app, ["db", "export-daveml", "f16", str(dml)])
    assert result.exit_code == 0, result.output
    assert "12/12 pass" in result.output
    back = runner.invoke(app, ["db", "import-daveml", str(dml), str(tmp_path / "back")])
    assert back.exit_code == 0 and "same digest" in back.output
    hostile = tmp_path / "hostile.dml"
    hostile.write_text('<?xml version="1.0"?><!DOCTYPE x [<!ENTITY a "aaaa">]><x>&a;</x>')
    refused = runner.invoke(app, ["db", "import-daveml", str(hostile), str(tmp_path / "h")])
    assert refused.exit_code == 1 and not (tmp_path / "h").exists()


def test_sim_trim_and_compare_commands(tmp_path: Path) -> None:
    out = tmp_path / "h.parquet"
    result = runner.invoke(app, ["sim", "pitch-doublet", "--out", str(out), "--duration", "4"])
    assert result.exit_code == 0, result.output
    assert out.is_file() and "x real time" in result.output
    again = runner.invoke(app, ["sim", "pitch-doublet", "--out", str(out), "--duration", "4"])
    assert again.exit_code == 1 and "already exists" in again.output
    same = runner.invoke(app, ["compare", str(out), str(out)])
    assert same.exit_code == 0, same.output
    trimmed = runner.invoke(app, ["trim", "--altitude", "10000", "--airspeed", "400", "--json"])
    summary = json.loads(trimmed.output)
    # Independent check of the trim: lift plus the thrust's vertical part carry the weight,
    # with the lift from the aerodynamic model at the trim state.
    from highalpha.aero import load_model

    s = summary["surfaces_deg"]
    aero = load_model("f16").evaluate(
        alpha=summary["alpha_deg"],
        dh=s["dh"],
        dlef=s["dlef"],
        V=summary["airspeed_ft_s"],
        xcg=summary["xcg"],
    )
    lift = aero.wind_axes()["CL"] * summary["qbar_psf"] * 300.0
    vertical_thrust = summary["thrust_lbf"] * np.sin(np.deg2rad(summary["alpha_deg"]))
    assert lift + vertical_thrust == pytest.approx(summary["weight_lbf"], rel=2e-3)
    assert abs(aero.total["Cm"]) < 1e-6  # pitching moment trimmed
    bad = runner.invoke(app, ["sim", "no-such-manoeuvre", "--out", str(tmp_path / "x.csv")])
    assert bad.exit_code == 1 and len(bad.output.strip().splitlines()) == 1


def test_nesc_dropped_sphere_command(nesc_dir: Path) -> None:
    # The data come from the fixture (a counted skip without ../shared): any non-zero exit,
    # 2 included (a usage error or missing data), is a failure here.
    result = runner.invoke(app, ["nesc", "1", "--json", "--data-dir", str(nesc_dir)])
    assert result.exit_code == 0, result.output[-2000:]
    assert json.loads(result.output)["passed"] is True


def test_top_level_api() -> None:
    import highalpha as ha

    model = ha.load_model("f16")
    assert model.evaluate(alpha=10.0, V=400.0).total["CZ"] < 0
    assert callable(ha.overdrive) and callable(ha.read_record) and callable(ha.simulate)
    import highalpha.correlation.comparison
    from support.synthetic_slices import manoeuvre_states, truth_extraction

    result = ha.overdrive([("TP", truth_extraction(model, manoeuvre_states(n=1500)))], model)
    assert result.records[0].ok
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        _ = ha.nothing


def test_demo_refuses_a_folder_holding_an_earlier_run(tmp_path: Path) -> None:
    (tmp_path / "earlier.txt").write_text("an earlier run\n")
    result = runner.invoke(app, ["demo", "--out", str(tmp_path)])
    assert result.exit_code == 1
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "exists and is not empty" in lines[0]
    assert (tmp_path / "earlier.txt").read_text() == "an earlier run\n"
