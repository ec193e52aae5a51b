"""The extraction against the truth of synthetic flight tests: noise-free error, noise coverage."""

from __future__ import annotations

import pytest

from highalpha.synthetic import (
    MANOEUVRES,
    SensorSuite,
    bundled_campaign,
    generate,
    load_campaign,
    vehicle_for,
    vista_truth_database,
)
from highalpha.synthetic.accuracy import (
    NOISE_FREE_TOLERANCE,
    extraction_accuracy,
    pooled_accuracy,
    test_point_accuracy,
)

# the departure at 45 deg has the largest noise-free errors of the library (0.7 of the limits)
FAST = ("alpha-sweep-tv", "sideslip-sweep-35-neg", "doublets-10", "departure-50", "departure-45")


@pytest.fixture(scope="module")
def truth():
    return vista_truth_database()


def _ideal_point(truth, name, folder):
    return generate(truth, name, folder, sensors=SensorSuite.ideal())


@pytest.mark.parametrize("name", FAST)
def test_noise_free_extraction_recovers_the_truth(truth, tmp_path, name) -> None:
    report = test_point_accuracy(_ideal_point(truth, name, tmp_path / name))
    assert report.valid_slices > 0.95 * report.slices
    for coefficient, limit in NOISE_FREE_TOLERANCE.items():
        assert report.coefficients[coefficient].max_error <= limit, (coefficient, report.table())


def test_noise_free_extraction_with_a_lateral_and_vertical_cg_offset(truth, tmp_path) -> None:
    """The c.g. 0.3 ft right of and 0.8 ft below the reference point: the simulation moves its
    moments there, the sensors read through arms from there, the record carries it, and the
    extraction's moments about the flight c.g. match the truth's (the y, z transfer itself is
    up to 0.01 in Cl: ignoring it anywhere would fail)."""
    item = MANOEUVRES["doublets-10"]
    vehicle = vehicle_for(item, truth).with_mass(ycg=0.3, zcg=0.8)
    point = generate(truth, item, tmp_path / "offset", sensors=SensorSuite.ideal(), vehicle=vehicle)
    record = point.record()
    assert record.constants["ycg"] == 0.3 and record.constants["zcg"] == 0.8
    transfer = point.truth()["Cl.cg_offset_yz"].abs().max()
    assert transfer > 5e-3
    report = test_point_accuracy(point)
    for coefficient, limit in NOISE_FREE_TOLERANCE.items():
        assert report.coefficients[coefficient].max_error <= limit, (coefficient, report.table())


def test_declared_sensor_lags_are_removed_and_the_coverage_holds(truth, tmp_path) -> None:
    """The default instrumentation lags the airspeed 0.05 s (pitot-static) and the vanes 0.02 s,
    and says so in the record. In the departure the speed changes fast: with the lags removed
    every coefficient's 2-sigma coverage is at least 90 %; ignoring the declaration leaves a
    one-signed qbar error that breaks CZ's."""
    point = generate(truth, "departure-50", tmp_path / "lagged", sensors=SensorSuite(), seed=108)
    record = point.record()
    assert record.lag == {"alpha_vane": 0.02, "beta_vane": 0.02, "V": 0.05, "altitude": 0.1}
    window = tuple(point.description["manoeuvre"]["analysis_window_s"])
    honest = extraction_accuracy(record, point.truth(), window=window)
    for coefficient, item in honest.coefficients.items():
        assert item.coverage >= 0.90, (coefficient, honest.table())
    record.lag = {}
    ignored = extraction_accuracy(record, point.truth(), window=window)
    assert ignored.coefficients["CZ"].coverage < 0.90
    assert abs(ignored.coefficients["CZ"].mean_error) > 5 * abs(
        honest.coefficients["CZ"].mean_error
    )


@pytest.mark.slow
def test_noise_free_accuracy_over_the_whole_library(truth, tmp_path) -> None:
    """Within tolerance on every slice of every manoeuvre's analysis window.

    The records declare their rates noise-free, so the extraction differentiates with the
    fourth-order central difference (window 5, degree 4). Where alpha or sideslip cross a table
    breakpoint the angular acceleration kinks; the SIDPAC 5-point derivative is off there by up to
    0.45 h times the jump in its rate (in the departure, Cm errors of 1e-3 on a few slices), the
    fourth-order one by h / 6 of it (the departure's worst Cm error is 3.2e-4).
    """
    for name in MANOEUVRES:
        report = test_point_accuracy(_ideal_point(truth, name, tmp_path / name))
        assert report.valid_slices > 0.95 * report.slices, name
        for coefficient, limit in NOISE_FREE_TOLERANCE.items():
            assert report.coefficients[coefficient].max_error <= limit, (name, report.table())


@pytest.fixture(scope="module")
def campaign_reports():
    _, points = load_campaign(bundled_campaign("vista_demo"))
    return [test_point_accuracy(point) for point in points]


def test_noise_uncertainty_covers_the_actual_error(campaign_reports) -> None:
    """The default instrumentation noise: the 2-sigma band covers >= 90 % of valid slices."""
    for report in campaign_reports:
        assert report.valid_slices >= 0.97 * report.slices
        for coefficient, item in report.coefficients.items():
            assert item.coverage >= 0.90, (report.label, coefficient, item.coverage)
    pooled = pooled_accuracy(campaign_reports)
    for coefficient, item in pooled.coefficients.items():
        # calibrated: the RMS error is the typical sigma, about 68 % inside 1 sigma
        assert 0.8 <= item.rms_error / item.median_sigma <= 1.35, coefficient
        assert 0.6 <= item.coverage_1sigma <= 0.76, coefficient
        assert abs(item.mean_error) < 0.1 * item.rms_error, coefficient


def test_the_coverage_check_can_fail(campaign_reports) -> None:
    """Understating the accelerometer noise (0.003 g instead of 0.01 g) breaks the coverage."""
    _, points = load_campaign(bundled_campaign("vista_demo"))
    point = next(p for p in points if p.manoeuvre().name == "alpha-sweep-tv")
    record = point.record()
    honest = extraction_accuracy(record, point.truth())
    understated = extraction_accuracy(record, point.truth(), noise={"ax": "0.003 g"})
    assert honest.coefficients["CX"].coverage >= 0.9
    assert understated.coefficients["CX"].coverage < 0.85  # below the 90 % acceptance
    assert understated.coefficients["CZ"].coverage == pytest.approx(
        honest.coefficients["CZ"].coverage
    )
