"""The commands that do the work, run through the CLI on bundled data, against a reference
computed here: the library function called directly on the same input, the simulation the
record was made from, or the source tables a database is rebuilt from."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from highalpha.aero import COEFFICIENTS, load_model
from highalpha.cli import app
from highalpha.correlation import overdrive
from highalpha.database import Database, apply_edits, load_database, load_edits
from highalpha.flight import FlightRecord, read_record
from highalpha.identification import Extraction, extract_coefficients
from highalpha.synthetic import (
    MANOEUVRES,
    bundled_campaign,
    load_test_point,
    manoeuvre,
    vista_truth_database,
)
from highalpha.synthetic.checks import evaluate_checks
from highalpha.synthetic.manoeuvres import fly_manoeuvre, vehicle_for
from highalpha.synthetic.truth import truth_model

RUNNER = CliRunner()
#: JSON output carries 15 significant digits (cli/common.py strict_json): a relative 1e-14.
JSON_RTOL = 1e-14
#: Channels an ideal sensor suite records as simulated (the vanes, pitot and accelerometers
#: sit away from the c.g. and read something else).
AT_THE_CG = ("p", "q", "r", "phi", "theta", "psi", "altitude", "dh", "da", "dr", "dlef", "thrust")


def _record(name: str) -> Path:
    return bundled_campaign() / name / "record.parquet"


def _ok(args: list[str]) -> str:
    result = RUNNER.invoke(app, args)
    assert result.exit_code == 0, (result.stdout[-1000:], result.stderr[-1000:])
    return result.stdout


def test_extract_writes_the_library_extraction(tmp_path: Path) -> None:
    source = _record("F01/TP02")
    out = tmp_path / "coefficients.csv"
    summary = json.loads(_ok(["extract", str(source), "--out", str(out), "--json"]))
    written = Extraction.read(out)
    direct = extract_coefficients(read_record(source))
    assert summary["slices"] == len(direct) == len(written)
    assert summary["valid"] == int(direct.valid.sum())
    np.testing.assert_array_equal(written.valid, direct.valid)
    for name in (*COEFFICIENTS, "alpha", "beta", "V"):
        # the CSV holds the shortest text that reads back to the same double: exact
        np.testing.assert_array_equal(written.channels[name], direct.channels[name], name)


def test_overdrive_rms_is_the_rms_of_flight_minus_model(tmp_path: Path) -> None:
    source = _record("F01/TP01")
    out = tmp_path / "report"
    summary = json.loads(_ok(["overdrive", str(source), "--out", str(out), "--json", "--no-png"]))
    assert (out / "index.html").is_file()
    (record,) = summary["records"]
    # the reference: the extraction and the model evaluated here, on the valid slices
    extraction = extract_coefficients(read_record(source))
    state = extraction.state
    inputs = ("alpha", "beta", "V", "p", "q", "r", "dh", "da", "dr", "dlef", "dsb", "xcg")
    model = load_model("f16").evaluate(**{n: getattr(state, n) for n in inputs})
    valid = extraction.valid
    assert record["valid_slices"] == int(valid.sum())
    for name in COEFFICIENTS:
        residual = extraction.channels[name][valid] - np.asarray(model.total[name])[valid]
        rms = float(np.sqrt(np.mean(residual**2)))
        bias = float(np.mean(residual))
        coefficient = record["coefficients"][name]
        # sums of 1,500 squares in another order: 1e-12 relative covers the rounding
        assert coefficient["rms"] == pytest.approx(rms, rel=1e-12), name
        assert coefficient["bias"] == pytest.approx(bias, rel=1e-9, abs=1e-15 * rms), name


def test_update_fit_writes_the_fitted_correction_and_finds_the_truth(tmp_path: Path) -> None:
    from highalpha.update import fit_corrections

    sources = [_record("F02/TP01"), _record("F03/TP01")]
    out = tmp_path / "v2"
    args = ["update", "fit", *map(str, sources), "--table", "CZ_basic", "--out", str(out)]
    report = json.loads(_ok([*args, "--json"]))
    base = load_database("f16")
    written = load_database(out)
    assert written.parent == {"version": base.version, "digest": base.digest}
    # reference 1: the library's fit of the library's Overdrive of the same records
    model = load_model("f16")
    result = overdrive([(str(p), read_record(p)) for p in sources], model, progress=False)
    fit = fit_corrections(model, [r.slices for r in result.records], ["CZ_basic"])["CZ_basic"]
    old, new = base.tables["CZ_basic"].values, written.tables["CZ_basic"].values
    # the database file holds the full double: the change is the fit's delta to rounding
    np.testing.assert_allclose(new - old, fit.delta, rtol=0, atol=4 * np.finfo(float).eps)
    assert report["tables"]["CZ_basic"]["changed_cells"] == int(fit.changed.sum()) > 0
    for table in set(base.tables) - {"CZ_basic"}:
        assert written.tables[table] == base.tables[table], table
    # the edit written beside it makes the same database from the base
    edits = load_edits(report["edit"])
    again = apply_edits(base, edits, "again").tables["CZ_basic"].values
    np.testing.assert_array_equal(again, new)
    # reference 2: the truth the records were flown with; each changed cell holds the truth's
    # change to within 4 of its sigmas (the fit's own 1-sigma: 4 is rare for 7 cells)
    truth = vista_truth_database().tables["CZ_basic"].values - old
    for cell in report["tables"]["CZ_basic"]["changed"]:
        index = tuple(
            int(np.flatnonzero(values == cell["at"][name])[0]) for name, values in fit.axes
        )
        assert abs(cell["correction"] - truth[index]) < 4 * cell["sigma"], cell


def test_flighttest_list_is_the_manoeuvre_library() -> None:
    listed = json.loads(_ok(["flighttest", "list", "--json"]))
    assert listed == {name: item.title for name, item in MANOEUVRES.items()}
    lines = _ok(["flighttest", "list"]).splitlines()
    assert [line.split()[0] for line in lines] == list(MANOEUVRES)


def test_flighttest_generate_records_the_simulated_flight(tmp_path: Path) -> None:
    name = "pushover-8"  # the shortest manoeuvre of the library (19 s)
    out = tmp_path / "point"
    args = ["flighttest", "generate", "--manoeuvre", name, "--out", str(out), "--no-noise"]
    summary = json.loads(_ok([*args, "--json"]))
    # the reference: the same manoeuvre flown here with the same truth
    model, _ = truth_model(vista_truth_database())
    item = manoeuvre(name)
    flown = fly_manoeuvre(item, vehicle=vehicle_for(item, model))
    checks = evaluate_checks(item.checks, flown)
    assert [c["check"] for c in summary["checks"]] == [c.check.describe() for c in checks]
    for written, direct in zip(summary["checks"], checks, strict=True):
        assert written["value"] == pytest.approx(direct.value, rel=JSON_RTOL, abs=1e-12)
    _same_channels(load_test_point(out).record(), flown.frame)


def _same_channels(record: FlightRecord, frame: pd.DataFrame) -> None:
    time = frame["time"].to_numpy()
    for name in AT_THE_CG:
        simulated = np.interp(record.time, time, frame[name].to_numpy())
        recorded = np.asarray(record.channels[name], float)
        scale = max(float(np.max(np.abs(simulated))), 1.0)
        # record samples fall on simulation steps (50 Hz of 100 Hz): only float rounding
        np.testing.assert_allclose(recorded, simulated, rtol=0, atol=1e-12 * scale, err_msg=name)


def test_flighttest_campaign_flies_its_plan(tmp_path: Path) -> None:
    plan = {
        "name": "two-points",
        "rate_hz": 50.0,
        "noise": False,
        "seed": 3,
        "points": [
            {"flight": "F01", "test_point": "TP01", "manoeuvre": "pushover-8"},
            {"flight": "F02", "test_point": "TP01", "manoeuvre": "doublets-30"},
        ],
    }
    plan_file = tmp_path / "plan.yaml"
    plan_file.write_text(yaml.safe_dump(plan))
    out = tmp_path / "campaign"
    summary = json.loads(
        _ok(["flighttest", "campaign", "--out", str(out), "--plan", str(plan_file), "--json"])
    )
    assert [p["label"] for p in summary["points"]] == ["F01/TP01", "F02/TP01"]
    # the truth database stored with the campaign is the one it was flown with
    stored = load_database(out / "truth_database")
    truth = vista_truth_database()
    assert sorted(stored.tables) == sorted(truth.tables)
    for table in truth.tables:
        assert stored.tables[table] == truth.tables[table], table
    model, _ = truth_model(truth)
    for point in plan["points"]:
        item = manoeuvre(point["manoeuvre"])
        flown = fly_manoeuvre(item, vehicle=vehicle_for(item, model))
        folder = out / point["flight"] / point["test_point"]
        _same_channels(load_test_point(folder).record(), flown.frame)


def _same_tables(rebuilt: Database, bundled: Database) -> None:
    assert sorted(rebuilt.tables) == sorted(bundled.tables)
    assert rebuilt.buildup == bundled.buildup
    for name, table in bundled.tables.items():
        other = rebuilt.tables[name]
        assert [(a.name, a.unit) for a in other.axes] == [(a.name, a.unit) for a in table.axes]
        for a, b in zip(other.axes, table.axes, strict=True):
            np.testing.assert_array_equal(a.values, b.values, name)
        # cos/sin of the rotary tables may differ in the last bit between maths libraries
        scale = max(float(np.max(np.abs(table.values))), 1.0)
        np.testing.assert_allclose(
            other.values, table.values, rtol=0, atol=16 * np.finfo(float).eps * scale
        )


def test_db_build_f16_rebuilds_the_bundled_tables(
    shared_path: Callable[[str], Path], tmp_path: Path
) -> None:
    shared = shared_path("data/tp1538").parents[1]
    out = tmp_path / "f16"
    assert f"wrote {out}" in _ok(["db", "build-f16", "--shared", str(shared), "--out", str(out)])
    _same_tables(load_database(out), load_database("f16"))


def test_db_build_engine_rebuilds_the_bundled_tables(
    shared_path: Callable[[str], Path], tmp_path: Path
) -> None:
    from highalpha.builders.f100_engine import PROP_DML, TABLE_VI_CSV

    shared_path(PROP_DML)  # both source files, or a counted skip
    shared = shared_path(TABLE_VI_CSV).parents[3]
    out = tmp_path / "engine"
    _ok(["db", "build-engine", "--shared", str(shared), "--out", str(out)])
    _same_tables(load_database(out), load_database("f100_engine"))
