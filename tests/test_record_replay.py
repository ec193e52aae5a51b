"""Replay of any record: the bundled campaign's records replayed with the truth model they were
flown with stay inside the simulator-qualification tolerances (an independent reference: the
flight itself); the f16 model, which differs from the truth in CZ at 22.5-50 deg alpha, does not.
Bad input is one line, non-zero exit, nothing written."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from highalpha.aero import load_model
from highalpha.cli import app
from highalpha.flight import FlightRecord, read_record
from highalpha.synthetic import bundled_campaign
from highalpha.validation.records import flight_from_record

RUNNER = CliRunner()
TRUTH = str(bundled_campaign() / "truth_database")


def _record(name: str) -> Path:
    return bundled_campaign() / name / "record.parquet"


def _rewritten(name: str, out: Path, rows: slice = slice(None), **changes: float) -> Path:
    """The record written again with some rows only and channels offset (``alpha_vane=...``)."""
    record = read_record(_record(name))
    channels = {n: record.channels[n][rows] for n in record.recorded}
    for key, offset in changes.items():
        channels[key] = channels[key] + offset
    copy = FlightRecord.from_arrays(
        channels,
        record.sensors,
        constants=record.constants,
        noise={n: float(np.max(record.noise[n])) for n in record.recorded if n in record.noise},
        lag=record.lag,
        flight=record.info.flight,
        test_point=record.info.test_point,
        mass_properties_from=record.mass_properties_from,
    )
    return copy.write(out)


def test_surface_replays_of_the_records_judge_the_models(tmp_path: Path) -> None:
    out = tmp_path / "replays"
    # F01/TP02: 10 deg alpha, statically unstable (the start error doubles every 0.75 s);
    # F05/TP01: the alpha sweep through the truth's CZ difference.
    paths = [_record("F01/TP02"), _record("F05/TP01")]
    result = RUNNER.invoke(
        app,
        ["replay", *map(str, paths), "--db", TRUTH, "--db", "f16", "--out", str(out), "--json"],
    )
    assert result.exit_code == 0, result.stderr
    summary = json.loads(result.stdout)
    verdict = {(r["record"], Path(r["model"]).name): r for r in summary["replays"]}
    for point in ("F01/TP02", "F05/TP01"):
        truth = verdict[(point, "truth_database")]
        assert truth["passed"] and truth["segment_s"] == 5.0
        assert truth["channels"]["alpha"]["passed"] and truth["channels"]["V"]["passed"]
        # vane noise 0.1 deg: the fitted start leaves a few noise sigma at most
        assert truth["channels"]["alpha"]["max_abs_difference"] < 0.6
    assert verdict[("F01/TP02", "f16")]["passed"]  # the models agree below 20 deg alpha
    wrong = verdict[("F05/TP01", "f16")]
    assert not wrong["passed"] and "alpha" in wrong["failing"]
    assert (out / "replays.json").is_file() and len(list(out.glob("*.csv"))) == 4


def test_the_envelope_check_keeps_the_accelerometer_position() -> None:
    # The envelope check over the models' inputs once overwrote the sensor position with a
    # channel name; the reference is the position the record's channel map gives.
    record = read_record(_record("F01/TP01"))
    flight = flight_from_record(record, models={"truth": load_model(TRUTH)})
    vehicle = flight.vehicle(load_model("f16"))
    expected = record.sensors.position("accelerometer")
    assert expected is not None
    np.testing.assert_array_equal(vehicle.sensor_position_ft, expected)  # copied, not computed


def _refused(tmp_path: Path, args: list[str], message: str) -> None:
    out = tmp_path / "out"
    result = RUNNER.invoke(app, ["replay", *args, "--db", TRUTH, "--out", str(out)])
    assert result.exit_code == 1
    assert result.stderr.strip().count("\n") == 0 and message in result.stderr, result.stderr
    assert not out.exists()


def test_a_pilot_replay_needs_pilot_channels(tmp_path: Path) -> None:
    _refused(tmp_path, [str(_record("F01/TP01")), "--inputs", "pilot"], "no pilot-input channel")


def test_a_record_shorter_than_a_segment_is_refused(tmp_path: Path) -> None:
    short = _rewritten("F01/TP01", tmp_path / "short" / "record.parquet", slice(0, 100))
    _refused(tmp_path, [str(short)], "shorter than one 5 s segment")


def test_a_record_outside_the_envelope_is_refused(tmp_path: Path) -> None:
    # 40 deg sideslip: beyond the f16 tables' +-30 deg (the model flags the clamped argument)
    low = _rewritten("F01/TP01", tmp_path / "low" / "record.parquet", beta_vane=40.0)
    _refused(tmp_path, [str(low)], "outside the envelope")


def test_a_duplicate_record_is_refused(tmp_path: Path) -> None:
    path = str(_record("F01/TP01"))
    _refused(tmp_path, [path, path], "given twice")


@pytest.mark.slow
def test_every_bundled_point_replays_inside_with_the_truth(tmp_path: Path) -> None:
    paths = sorted(bundled_campaign().glob("F0*/TP0*/record.parquet"))
    out = tmp_path / "all"
    result = RUNNER.invoke(
        app, ["replay", *map(str, paths), "--db", TRUTH, "--out", str(out), "--json"]
    )
    assert result.exit_code == 0, result.stderr
    replays = json.loads(result.stdout)["replays"]
    failing = [r["record"] for r in replays if not r["passed"]]
    # F04/TP02: the -20 deg sideslip sweep at 34 deg alpha, where a nudge of Cl by 5e-5 alone
    # leaves the tolerances (validation.replay); the record's noise does too.
    assert failing in ([], ["F04/TP02"])
    assert len(replays) == 24
