"""Declared sensor lags are removed from the air data, with their noise; the synthetic lag."""

from __future__ import annotations

import math

import numpy as np
import pytest

from highalpha.dynamics.atmosphere import us1976
from highalpha.flight.channels import SENSORS
from highalpha.flight.record import FlightRecord
from highalpha.identification.extraction import FLAG_DROPOUT, extract_coefficients
from highalpha.synthetic.sensors import first_order_lag

DT = 0.02
TAU = 0.05
OMEGA = 1.2  # rad/s
AMPLITUDE = 20.0  # ft/s


def airspeed(t):
    """The true airspeed and what a first-order sensor of time constant TAU reads of it (the
    steady-state response of ``tau y' = x - y`` to a sine: gain 1/sqrt(1 + (w tau)^2), phase
    -atan(w tau))."""
    true = 300.0 + AMPLITUDE * np.sin(OMEGA * t)
    wt = OMEGA * TAU
    read = 300.0 + AMPLITUDE / math.hypot(1.0, wt) * np.sin(OMEGA * t - math.atan(wt))
    return true, read


def record(lag=None, noise=None, v_read=None):
    t = np.arange(0.0, 10.0, DT)
    true, read = airspeed(t)
    n = t.size
    channels = {
        "time": t, "alpha_vane": np.full(n, 8.0), "beta_vane": np.zeros(n),
        "V": read if v_read is None else v_read, "altitude": np.full(n, 10_000.0),
        "p": np.zeros(n), "q": np.zeros(n), "r": np.zeros(n),
        "ax": np.zeros(n), "ay": np.zeros(n), "az": np.full(n, -32.0),
        "dh": np.zeros(n), "da": np.zeros(n), "dr": np.zeros(n), "thrust": np.full(n, 3000.0),
    }  # fmt: skip
    made = FlightRecord.from_arrays(
        channels,
        sensors={"unit": "ft", "reference": "cg", **{s: [0.0, 0.0, 0.0] for s in SENSORS}},
        noise=noise,
        lag=lag,
        mass_properties_from="aircraft",
    )
    return made, true


def test_the_lag_is_removed_from_airspeed_and_qbar() -> None:
    lagged, true = record(lag={"V": TAU})
    extraction = extract_coefficients(lagged)
    valid = extraction.valid
    assert valid.sum() == len(lagged) - 4  # only the window ends
    np.testing.assert_allclose(extraction.state.V[valid], true[valid], rtol=0, atol=2e-3)
    density = us1976(np.array([10_000.0]), units="US").density[0]
    np.testing.assert_allclose(
        extraction.state.qbar[valid], 0.5 * density * true[valid] ** 2, rtol=2e-5
    )
    assert "sensor lag 0.05 s removed" in extraction.settings["sensor_lags"]["V"]
    assert "derived again" in extraction.settings["sensor_lags"]["qbar"]
    # undeclared, the same readings lag: off by up to w tau A / sqrt(1 + (w tau)^2)
    ignored = extract_coefficients(record()[0])
    error = np.max(np.abs(ignored.state.V[valid] - true[valid]))
    assert error == pytest.approx(AMPLITUDE * OMEGA * TAU / math.hypot(1, OMEGA * TAU), rel=0.02)
    # which is 0.8 % of qbar, and one-signed where the speed changes: a bias, not noise
    assert np.max(np.abs(ignored.state.qbar / extraction.state.qbar - 1)[valid]) > 5e-3


def test_the_removed_lag_scales_the_noise_by_the_window_gains() -> None:
    noise = {"V": 0.5, "altitude": 3.0, "alpha_vane": 0.1, "beta_vane": 0.1}
    plain = extract_coefficients(record(noise=noise)[0])
    lagged = extract_coefficients(record(lag={"V": TAU, "alpha_vane": 0.02}, noise=noise)[0])
    gains = lagged.settings["smoothing"]
    value_gain, slope_gain = gains["value_noise_gain"], gains["derivative_noise_gain_per_s"]
    # the SIDPAC window: value gain sqrt(0.486), slope gain sqrt(10) / (10 dt)
    assert slope_gain == pytest.approx(math.sqrt(10.0) / (10 * DT))
    figures = [np.asarray(e.settings["noise"]["qbar"]) for e in (lagged, plain)]
    ratio = figures[0] / figures[1]
    # qbar's noise is V's (the altitude's share through the density is 1e-4 of it)
    np.testing.assert_allclose(ratio, math.hypot(value_gain, TAU * slope_gain), rtol=1e-3)
    assert lagged.uncertainty["alpha"][0] == pytest.approx(
        0.1 * math.hypot(value_gain, 0.02 * slope_gain)
    )
    assert plain.uncertainty["alpha"][0] == pytest.approx(0.1)


def test_a_dropout_in_a_lagged_channel_invalidates_its_window_only() -> None:
    t = np.arange(0.0, 10.0, DT)
    read = airspeed(t)[1].copy()
    read[200] = np.nan
    extraction = extract_coefficients(record(lag={"V": TAU}, v_read=read)[0])
    bad = np.flatnonzero((extraction.flags & FLAG_DROPOUT) != 0)
    np.testing.assert_array_equal(bad, np.arange(198, 203))
    plain = extract_coefficients(record(v_read=read)[0])
    np.testing.assert_array_equal(np.flatnonzero((plain.flags & FLAG_DROPOUT) != 0), [200])


def test_the_synthetic_lag_is_the_continuous_first_order_lag() -> None:
    """Sampled at 50 Hz, the sensor model reads what the continuous lag of the (smooth) signal
    reads: the steady-state response to a sine, after the start transient."""
    t = np.arange(0.0, 10.0, DT)
    true, read = airspeed(t)
    lagged = first_order_lag(true, TAU, DT)
    settled = t > 10 * TAU
    # the model treats the signal as linear between samples: error of order w^2 dt^2 A / 8
    np.testing.assert_allclose(lagged[settled], read[settled], rtol=0, atol=2e-3)
