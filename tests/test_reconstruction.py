"""Data compatibility (highalpha check): sensor errors injected into a new noise realisation of a
bundled test point are recovered (the independent reference is the injected truth); a record
without errors gives estimates consistent with none. The 3-sigma bounds follow from the
estimator's own 1-sigma figures (a miss beyond 3 sigma has a 0.3 % chance per figure)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from highalpha.cli import app
from highalpha.flight import FlightRecord, read_record
from highalpha.identification import Extraction
from highalpha.identification.reconstruction import Reconstruction, reconstruct
from highalpha.synthetic import bundled_campaign
from highalpha.synthetic.accuracy import NOISE_FREE_TOLERANCE, extraction_accuracy
from highalpha.synthetic.rerecording import TYPICAL_BIAS, TYPICAL_SCALE, rerecord
from highalpha.units import STANDARD_GRAVITY_FT_S2

RUNNER = CliRunner()
POINT = "F01/TP01"  # pitch, roll and pedal doublets at 5 deg alpha
TURN = "F02/TP02"  # wind-up turn into the stall: alpha and airspeed vary (their scales show)
SWEEP = "F02/TP04"  # sideslip sweep holding alpha at 25 deg
BIAS = TYPICAL_BIAS
SCALE = TYPICAL_SCALE
SHIFT = {"alpha_vane": 2}


def _within(result: Reconstruction, bias: dict[str, float], scale: dict[str, float]) -> None:
    for name, estimate in result.estimates.items():
        if estimate.bias_sigma is not None:
            miss = abs(estimate.bias - bias.get(name, 0.0))
            assert miss < 3.0 * estimate.bias_sigma, (name, estimate)
        if estimate.scale_sigma is not None:
            miss = abs(estimate.scale - scale.get(name, 1.0))
            assert miss < 3.0 * estimate.scale_sigma, (name, estimate)


def test_injected_sensor_errors_are_recovered() -> None:
    record = rerecord(bundled_campaign() / TURN, seed=11, bias=BIAS, scale=SCALE, shift=SHIFT)
    result = reconstruct(record)
    _within(result, BIAS, SCALE)
    # the injected errors are many sigma: the check sees them, not only bounds them
    assert result.estimates["p"].bias_sigma < 0.1 * BIAS["p"]
    assert result.estimates["alpha_vane"].scale_sigma < 0.01
    dt = 1.0 / record.sample_rate
    for name, injected in (("alpha_vane", 2 * dt), ("beta_vane", 0.0), ("V", 0.0)):
        estimate = result.estimates[name]
        # a determined shift has a bound below one sample (else it is held at zero)
        if estimate.time_shift_determined:
            assert estimate.time_shift_sigma_s <= dt
            assert abs(estimate.time_shift_s - injected) < 3.0 * estimate.time_shift_sigma_s
        else:
            assert estimate.time_shift_s == 0.0
    assert result.estimates["beta_vane"].time_shift_determined  # the turn moves beta
    # 1 deg of vane bias and 5 % of scale dominate the vane residual before the correction
    assert (
        result.consistency_rms_before["alpha_vane"] > 5 * result.consistency_rms_after["alpha_vane"]
    )


def test_a_record_without_errors_gives_estimates_consistent_with_none() -> None:
    record = rerecord(bundled_campaign() / POINT, seed=23)
    result = reconstruct(record)
    _within(result, {}, {})
    dt = 1.0 / record.sample_rate
    for vane in ("alpha_vane", "beta_vane"):
        assert abs(result.estimates[vane].time_shift_s) <= dt + 1e-9


def test_a_shift_the_record_determines_is_found_within_one_sample() -> None:
    # the pitch doublets move alpha: the vane's two-sample delay is seen, to a fraction of one
    record = rerecord(bundled_campaign() / POINT, seed=31, bias=BIAS, scale=SCALE, shift=SHIFT)
    estimate = reconstruct(record).estimates["alpha_vane"]
    dt = 1.0 / record.sample_rate
    assert estimate.time_shift_determined
    assert estimate.time_shift_sigma_s <= dt
    miss = abs(estimate.time_shift_s - 2 * dt)
    assert miss <= dt and miss < 3.0 * estimate.time_shift_sigma_s, estimate


def test_a_shift_the_record_does_not_determine_is_held_and_does_not_bias() -> None:
    # the doublets hold the airspeed nearly constant: its one-sample delay is not in the record;
    # it is held at zero, and the scale factor (the acceptance's 2 sigma: a 5 % chance of a
    # miss for the seed chosen) is still consistent with the injected one
    record = rerecord(bundled_campaign() / POINT, seed=37, bias=BIAS, scale=SCALE, shift={"V": 1})
    result = reconstruct(record)
    estimate = result.estimates["V"]
    dt = 1.0 / record.sample_rate
    assert estimate.time_shift_determined is False
    assert estimate.time_shift_sigma_s > dt and estimate.time_shift_s == 0.0
    assert abs(estimate.scale - SCALE["V"]) < 2.0 * estimate.scale_sigma, estimate
    # the inertial channels define the time base: no shift estimated for them
    assert result.estimates["q"].time_shift_determined is None


def test_in_a_sideslip_sweep_the_beta_shift_is_found_and_the_held_alpha_shift_is_not() -> None:
    # beta sweeps slowly: its one-sample delay is seen to a fraction of a sample (the integrated
    # gyro noise weighted as such); alpha is held at 25 deg, so the rate of its model reading is
    # mostly the integrated pitch-gyro noise, which must not pass for information on its delay
    shift = {"alpha_vane": 2, "beta_vane": 1}
    record = rerecord(bundled_campaign() / SWEEP, seed=41, bias=BIAS, scale=SCALE, shift=shift)
    result = reconstruct(record)
    dt = 1.0 / record.sample_rate
    beta = result.estimates["beta_vane"]
    assert beta.time_shift_determined and beta.time_shift_sigma_s < 0.5 * dt, beta
    assert abs(beta.time_shift_s - dt) < min(dt, 3.0 * beta.time_shift_sigma_s), beta
    alpha = result.estimates["alpha_vane"]
    assert alpha.time_shift_determined is False and alpha.time_shift_sigma_s > 2.0 * dt, alpha
    _within(result, BIAS, SCALE)


@pytest.mark.slow
def test_the_input_noise_bias_of_the_alpha_vane_is_removed() -> None:
    # alpha held at 25 deg: the integrated pitch-gyro noise in the kinematic alpha shrinks the
    # vane's scale factor and moves its bias (errors in the regressor). The generalised least
    # squares leaves a mean of +0.88 sigma over 100 records, +0.21 after the correction
    # (docs/validation/reconstruction.md); +0.30 and -0.40 over these 8
    z: dict[bool, list[float]] = {False: [], True: []}
    for seed in range(8):
        record = rerecord(bundled_campaign() / SWEEP, seed=200 + seed, bias=BIAS, scale=SCALE)
        for corrected in (False, True):
            estimate = reconstruct(record, bias_correction=corrected).estimates["alpha_vane"]
            z[corrected].append((estimate.bias - BIAS["alpha_vane"]) / estimate.bias_sigma)
    # the mean of 8 normalised errors of an unbiased estimate: 1-sigma 1 / sqrt(8) = 0.35
    assert abs(np.mean(z[True])) < 3.0 / np.sqrt(8), z
    # the correction moves every estimate against the dilution: the bias down (the scale up)
    assert all(a > b for a, b in zip(z[False], z[True], strict=True)), z


def test_check_writes_a_corrected_record_and_strict_json(tmp_path: Path) -> None:
    source = tmp_path / "in" / "record.parquet"
    rerecord(bundled_campaign() / POINT, seed=5, bias={"q": BIAS["q"]}).write(source)
    digest = hashlib.sha256(source.read_bytes()).hexdigest()
    out = tmp_path / "check"
    result = RUNNER.invoke(app, ["check", str(source), "--out", str(out), "--json"])
    assert result.exit_code == 0, result.stderr
    document = json.loads(result.stdout, parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
    assert document["record"] == POINT
    # the doublets at nearly constant airspeed do not determine the airspeed's shift
    airspeed = document["estimates"]["V"]
    assert airspeed["time_shift_determined"] is False and airspeed["time_shift_s"] == 0.0
    assert airspeed["time_shift_sigma_s"] > 1.0 / read_record(source).sample_rate
    q = document["estimates"]["q"]
    assert abs(q["bias"] - BIAS["q"]) < 3.0 * q["bias_sigma"]
    assert document["units"]["q"] == "rad/s" and set(document["consistency_rms_after"]) >= {
        "alpha_vane", "V", "theta"
    }  # fmt: skip
    assert hashlib.sha256(source.read_bytes()).hexdigest() == digest  # the original untouched
    corrected = read_record(out / "record.parquet")
    original = read_record(source)
    applied = corrected.metadata["corrections"]["q"]["bias"]
    assert applied == pytest.approx(q["bias"], rel=1e-12)
    # the correction is the estimate removed, sample by sample (float32 storage: 1e-6 rad/s)
    assert abs(float((original["q"] - corrected["q"]).mean()) - q["bias"]) < 1e-6


def test_check_refuses_a_record_without_attitude(tmp_path: Path) -> None:
    record = rerecord(bundled_campaign() / POINT, seed=1)
    channels = {n: record.channels[n] for n in record.recorded if n not in ("phi", "theta")}
    bare = FlightRecord.from_arrays(
        channels,
        record.sensors,
        constants={n: v for n, v in record.constants.items() if n in ("ycg", "zcg")},
        flight="F01",
        test_point="TP01",
        mass_properties_from="aircraft",
    ).write(tmp_path / "bare.parquet")
    out = tmp_path / "check"
    result = RUNNER.invoke(app, ["check", str(bare), "--out", str(out)])
    assert result.exit_code == 1
    assert result.stderr.strip().count("\n") == 0 and "phi, theta" in result.stderr
    assert not out.exists()


def test_extract_reconstruct_removes_the_sensor_errors_from_the_coefficients(
    tmp_path: Path,
) -> None:
    source = tmp_path / "in" / "record.parquet"
    rerecord(bundled_campaign() / TURN, seed=3, bias=BIAS, scale=SCALE, shift=SHIFT).write(source)
    truth = pd.read_parquet(bundled_campaign() / TURN / "truth.parquet")
    record = read_record(source)
    bias = {}
    for flag in ([], ["--reconstruct"]):
        out = tmp_path / f"coefficients{len(flag)}.parquet"
        result = RUNNER.invoke(app, ["extract", str(source), "--out", str(out), *flag])
        assert result.exit_code == 0, result.stderr
        extraction = Extraction.read(out)
        report = extraction_accuracy(record, truth, extraction=extraction)
        bias[bool(flag)] = {c: abs(a.mean_error) for c, a in report.coefficients.items()}
    # reconstructed: the mean error inside the extraction's noise-free accuracy
    for name, tolerance in NOISE_FREE_TOLERANCE.items():
        assert bias[True][name] < tolerance, (name, bias)
    # not reconstructed: the vane and accelerometer errors bias the forces well outside it
    for name in ("CX", "CY", "CZ"):
        assert bias[False][name] > 3 * NOISE_FREE_TOLERANCE[name], (name, bias)


def test_replay_reconstruct_removes_the_sensor_errors_from_the_judgement(tmp_path: Path) -> None:
    # the truth model flies the record's own flight: only the sensor errors can put it outside
    source = tmp_path / "in" / "record.parquet"
    errors = {"bias": {"alpha_vane": 1.0, "q": BIAS["q"]}, "scale": {"alpha_vane": 1.05}}
    rerecord(bundled_campaign() / "F01/TP02", seed=8, **errors).write(source)
    truth = str(bundled_campaign() / "truth_database")
    verdict = {}
    for flag in ([], ["--reconstruct"]):
        out = tmp_path / f"replay{len(flag)}"
        args = ["replay", str(source), "--db", truth, "--out", str(out), "--json", *flag]
        result = RUNNER.invoke(app, args)
        assert result.exit_code == 0, result.stderr
        (replay,) = json.loads(result.stdout)["replays"]
        verdict[bool(flag)] = replay
    assert verdict[True]["passed"], verdict[True]["failing"]
    # 1 deg + 5 % of 10 deg on the vane: the recorded alpha is 1.5 deg off the flight
    assert not verdict[False]["passed"] and "alpha" in verdict[False]["failing"]


def test_overdrive_reconstruct_finds_no_false_table_error(tmp_path: Path) -> None:
    # the truth model against its own flight: a significant force residual is a false finding
    source = tmp_path / "in" / "record.parquet"
    errors = {"bias": {"alpha_vane": 1.0, "az": 0.05 * STANDARD_GRAVITY_FT_S2}}
    rerecord(bundled_campaign() / TURN, seed=4, scale={"alpha_vane": 1.05}, **errors).write(source)
    truth = str(bundled_campaign() / "truth_database")
    significant = {}
    for flag in ([], ["--reconstruct"]):
        out = tmp_path / f"overdrive{len(flag)}"
        args = ["overdrive", str(source), "--db", truth, "--out", str(out), "--json", "--no-png"]
        result = RUNNER.invoke(app, [*args, *flag])
        assert result.exit_code == 0, result.stderr
        (record,) = json.loads(result.stdout)["records"]
        significant[bool(flag)] = {
            name: record["coefficients"][name]["significant"] for name in ("CX", "CY", "CZ")
        }
    assert significant[False]["CX"], significant  # the vane errors rotate the forces
    assert not any(significant[True].values()), significant
