"""Validity of extracted slices: drop-outs, gaps and edges stay local; flags say why."""

from __future__ import annotations

import numpy as np
import pytest

from highalpha.identification import (
    COEFFICIENTS,
    FLAG_DROPOUT,
    FLAG_EDGE,
    FLAG_GAP,
    FLAG_IMPLAUSIBLE,
    FLAG_LOW_QBAR,
    FLAG_OUT_OF_RANGE,
    Smoothing,
    SmoothingError,
    differentiate,
    extract_coefficients,
)
from support.analytic_flight import make_record, polynomial_rates, synthesise

N = 120


@pytest.fixture(scope="module")
def flight():
    time = 0.01 * np.arange(N)
    omega, omega_dot = polynomial_rates(time)
    return synthesise(time, omega, omega_dot)


def extract(channels, window=5):
    return extract_coefficients(make_record(channels), smoothing=Smoothing(window, 2))


@pytest.mark.parametrize("window", [5, 9])
def test_a_rate_dropout_invalidates_only_its_window(flight, window):
    channels, reference = flight
    k = 57
    q = channels["q"].copy()
    q[k] = np.nan
    extraction = extract({**channels, "q": q}, window)
    h = window // 2
    index = np.arange(N)
    expected_invalid = (np.abs(index - k) <= h) | (index < h) | (index >= N - h)
    np.testing.assert_array_equal(~extraction.valid, expected_invalid)
    assert np.all(extraction.flags[np.abs(index - k) <= h] & FLAG_DROPOUT)
    # everything else is untouched: still the exact answer
    for name in COEFFICIENTS:
        error = np.abs(extraction.coefficients[name] - reference[name])[extraction.valid]
        assert error.max() < 1e-9, name
    assert np.isnan(extraction.coefficients["Cm"][k - h : k + h + 1]).all()


def test_a_point_channel_dropout_invalidates_only_its_slice(flight):
    channels, _ = flight
    for name in ("az", "alpha_vane", "qbar", "thrust", "dh"):
        values = channels[name].copy()
        values[40] = np.nan
        extraction = extract({**channels, name: values})
        invalid = np.flatnonzero(~extraction.valid)
        assert list(invalid) == [0, 1, 40, N - 2, N - 1], name
        assert extraction.flags[40] & FLAG_DROPOUT


def test_edges_are_flagged(flight):
    channels, _ = flight
    extraction = extract(channels, 9)
    assert np.all(extraction.flags[:4] & FLAG_EDGE) and np.all(extraction.flags[-4:] & FLAG_EDGE)
    assert extraction.valid[4:-4].all()
    assert extraction.flag_counts()["differentiation window runs off the record"] == 8


def test_a_time_gap_invalidates_the_windows_that_span_it(flight):
    channels, _ = flight
    keep = np.ones(N, bool)
    keep[60:63] = False  # three samples lost: one interval of 0.04 s between rows 59 and 60
    cut = {name: values[keep] for name, values in channels.items()}
    extraction = extract(cut, 5)
    (gap,) = make_record(cut).report.gaps
    assert gap.row == 59
    index = np.arange(keep.sum())
    # centres whose window [i-2, i+2] contains both rows 59 and 60
    spans = (index - 2 <= 59) & (index + 2 >= 60)
    np.testing.assert_array_equal(extraction.flags & FLAG_GAP != 0, spans)
    assert extraction.valid[~spans][2:-2].all()


def test_low_dynamic_pressure_and_out_of_range_flags(flight):
    channels, _ = flight
    qbar = channels["qbar"].copy()
    qbar[30] = 0.5
    dh = channels["dh"].copy()
    # Up to 31 deg at row 50 (beyond the stabilator's physical range) at 350 deg/s (a rate an
    # actuator can reach, so the samples are plausible): flagged, slice kept.
    dh[40:61] = 31.0 - 3.5 * np.abs(np.arange(40, 61) - 50)
    extraction = extract({**channels, "qbar": qbar, "dh": dh})
    assert extraction.flags[30] & FLAG_LOW_QBAR and not extraction.valid[30]
    assert extraction.flags[50] & FLAG_OUT_OF_RANGE and extraction.valid[50]
    assert "an input outside its physical range (flagged, kept)" in extraction.describe_flags(
        int(extraction.flags[50])
    )


def test_differentiator_weights_and_settings():
    time = 0.01 * np.arange(20)
    fit = differentiate(time**2, time, Smoothing(5, 2))
    np.testing.assert_allclose(fit.derivative[0, 2:-2], 2 * time[2:-2], atol=1e-12)
    # SIDPAC: (-2, -1, 0, 1, 2) / (10 dt): gain sqrt(10) / (10 dt)
    assert fit.derivative_gain == pytest.approx(np.sqrt(10) / (10 * 0.01), rel=1e-12)
    # value weights (-3, 12, 17, 12, -3) / 35
    assert fit.value_gain == pytest.approx(np.sqrt(9 + 144 + 289 + 144 + 9) / 35, rel=1e-12)
    for bad in (
        {"window": 4},
        {"window": 1},
        {"window": 5, "polyorder": 5},
        {"window": 5, "polyorder": 0},
        {"gap_tolerance": 2.0},
        {"window": 5.0},
    ):
        with pytest.raises(SmoothingError):
            Smoothing(**bad)


@pytest.mark.parametrize(
    ("name", "first", "last", "value"),
    [
        ("alpha_vane", 50, 69, 400.0),  # a vane at 400 deg for 0.2 s
        ("ax", 60, 60, 1e300),  # one accelerometer sample at 1e300
        ("q", 30, 30, 3.0),  # a one-sample spike of 3 rad/s (300 rad/s^2 each way)
        ("dh", 80, 80, 25.0),  # a stabilator that jumps 29 deg in 10 ms
    ],
)
@pytest.mark.parametrize("window", [5, 9])
def test_implausible_samples_invalidate_their_window_and_are_counted(
    flight, name, first, last, value, window
):
    channels, reference = flight
    values = channels[name].copy()
    values[first : last + 1] = value
    extraction = extract({**channels, name: values}, window)
    h = window // 2
    index = np.arange(N)
    # The step into and out of the fault is too fast: both of its samples are implausible.
    bad_first, bad_last = first - 1, last + 1
    touched = (index >= bad_first - h) & (index <= bad_last + h)
    np.testing.assert_array_equal((extraction.flags & FLAG_IMPLAUSIBLE) != 0, touched)
    assert not extraction.valid[touched].any()
    report = extraction.settings["implausible"]
    assert report["samples"] == {name: bad_last - bad_first + 1}
    assert report["slices_invalidated"] == touched.sum()
    # every other slice is the exact answer (nothing smeared out of the window)
    for coefficient in COEFFICIENTS:
        error = np.abs(extraction.coefficients[coefficient] - reference[coefficient])
        assert error[extraction.valid].max() < 1e-9, coefficient
    assert extraction.valid.sum() == N - 2 * h - touched.sum()


def test_noise_widens_the_rate_limit(flight):
    """White noise sampled fast is not a fault: the rate limit allows 6 sigma of its rate."""
    channels, _ = flight
    rng = np.random.default_rng(17)
    noisy = {**channels, "az": channels["az"] + rng.normal(0.0, 20.0, N)}  # 20 ft/s^2 at 100 Hz
    quiet = extract_coefficients(make_record(noisy, noise={"az": 20.0}), smoothing=Smoothing(5, 2))
    assert quiet.settings["implausible"]["samples"] == {}
