"""Uncertainty estimates: first-order propagation of sensor noise checked by Monte Carlo.

White Gaussian noise with the stated 1-sigma figures is added to every noisy channel of an
analytic flight; the estimated sigma must cover the actual error (|error| <= 2 sigma) for at
least 90 % of the slices, and must not be inflated either (about 68 % within 1 sigma, the
normalised error's spread close to 1).
"""

from __future__ import annotations

import numpy as np
import pytest

from highalpha.identification import COEFFICIENTS, ExtractionError, Smoothing, extract_coefficients
from support.analytic_flight import AIRCRAFT, G0, make_record, synthesise
from support.analytic_flight import sinusoidal_rates as rates

NOISE = {
    "ax": 0.01 * G0,
    "ay": 0.01 * G0,
    "az": 0.01 * G0,
    "p": np.radians(0.1),
    "q": np.radians(0.1),
    "r": np.radians(0.1),
    "qbar": 1.5,
    "thrust": 150.0,
    "alpha_vane": 0.1,
    "beta_vane": 0.1,
}


def monte_carlo(smoothing, noise, realisations=60, seed=7):
    time = np.arange(0.0, 3.0, 0.01)
    omega, omega_dot, _ = rates(time, frequency=0.3)
    channels, reference = synthesise(time, omega, omega_dot)
    reference = {**reference, "alpha": np.full(time.size, 38.0), "beta": np.full(time.size, -6.0)}
    rng = np.random.default_rng(seed)
    errors = {name: [] for name in reference}
    sigmas = {name: [] for name in reference}
    for _ in range(realisations):
        noisy = {
            name: values + rng.normal(0.0, noise[name], values.shape) if name in noise else values
            for name, values in channels.items()
        }
        extraction = extract_coefficients(
            make_record(noisy, noise=noise), aircraft=AIRCRAFT, smoothing=smoothing
        )
        valid = extraction.valid
        for name in reference:
            value = (
                extraction.coefficients[name]
                if name in COEFFICIENTS
                else getattr(extraction.state, name)
            )
            errors[name].append((value - reference[name])[valid])
            sigmas[name].append(extraction.uncertainty[name][valid])
    return {name: np.concatenate(errors[name]) / np.concatenate(sigmas[name]) for name in reference}


@pytest.mark.parametrize(
    "smoothing", [Smoothing(9, 2), Smoothing(7, 3, smooth_rates=False)], ids=["smoothed", "raw"]
)
def test_uncertainty_covers_the_actual_error(smoothing):
    normalised = monte_carlo(smoothing, NOISE)
    for name, z in normalised.items():
        within_two = np.mean(np.abs(z) <= 2.0)
        within_one = np.mean(np.abs(z) <= 1.0)
        assert within_two >= 0.90, (name, within_two)
        assert 0.62 <= within_one <= 0.74, (name, within_one)
        assert 0.9 <= np.std(z) <= 1.1, (name, np.std(z))


def test_noise_figures_can_be_given_with_units():
    time = np.arange(0.0, 1.0, 0.01)
    omega, omega_dot, _ = rates(time)
    channels, _ = synthesise(time, omega, omega_dot)
    record = make_record(channels)
    silent = extract_coefficients(record)
    assert np.nanmax(silent.uncertainty["CZ"]) == 0.0  # no figures: no noise assumed
    loud = extract_coefficients(record, noise={"az": "0.01 g", "q": "0.1 deg/s"})
    figures = loud.settings["noise"]
    assert figures["az"] == pytest.approx(0.01 * G0)
    assert figures["q"] == pytest.approx(np.radians(0.1))
    # CZ's sigma is dominated by m sigma_az / (qbar S)
    mass = 23_400.0 / G0
    assert np.nanmin(loud.uncertainty["CZ"]) >= mass * 0.01 * G0 / (420.0 * 300.0) * 0.999
    with pytest.raises(ExtractionError, match="noise figure for 'weight'"):
        extract_coefficients(record, noise={"weight": 10.0})
    with pytest.raises(ExtractionError, match="noise figure az="):
        extract_coefficients(record, noise={"az": "lots"})
    with pytest.raises(ExtractionError, match="must be finite and >= 0"):
        extract_coefficients(record, noise={"az": -1.0})
