"""The differentiator chosen from the declared rate noise: weights, kinks, the choice itself."""

from __future__ import annotations

import numpy as np
import pytest

from highalpha.flight.channels import SENSORS
from highalpha.flight.record import FlightRecord
from highalpha.identification.differentiation import (
    NOISE_FREE_SMOOTHING,
    Smoothing,
    differentiate,
    local_polynomial_weights,
    smoothing_for_noise,
)
from highalpha.identification.extraction import extract_coefficients

DT = 0.02


def test_noise_free_weights_are_the_fourth_order_central_difference() -> None:
    # (x[i-2] - 8 x[i-1] + 8 x[i+1] - x[i+2]) / (12 dt), textbook
    _, derivative = local_polynomial_weights(5, 4, DT)
    np.testing.assert_allclose(derivative, np.array([1, -8, 0, 8, -1]) / (12 * DT), atol=1e-10)
    # and the SIDPAC default (-2, -1, 0, 1, 2) / (10 dt)
    _, sidpac = local_polynomial_weights(5, 2, DT)
    np.testing.assert_allclose(sidpac, np.array([-2, -1, 0, 1, 2]) / (10 * DT), atol=1e-10)


def test_a_quartic_is_differentiated_exactly() -> None:
    t = np.arange(0.0, 1.0, DT)
    x = 3.0 - 2.0 * t + 0.5 * t**2 - 4.0 * t**3 + 2.5 * t**4
    fit = differentiate(x, t, NOISE_FREE_SMOOTHING)
    exact = -2.0 + t - 12.0 * t**2 + 10.0 * t**3
    np.testing.assert_allclose(fit.derivative[0][2:-2], exact[2:-2], rtol=0, atol=1e-10)


@pytest.mark.parametrize(
    ("smoothing", "bound"), [(Smoothing(5, 2), 0.45), (Smoothing(5, 4), 1 / 6)]
)
def test_error_at_a_kink_in_the_acceleration(smoothing, bound) -> None:
    """x = c max(t - t0, 0)^2 / 2: the derivative's worst error over kink positions between two
    samples is ``bound c dt``. By hand, for a kink on a sample (x = c dt^2 / 2 and 2 c dt^2 on the
    next two): the SIDPAC weights give (2 * 2 + 1/2) c dt / 10 = 0.45 c dt, the fourth-order ones
    (8 / 2 - 2) c dt / 12 = c dt / 6."""
    c = 3.0
    t = np.arange(-0.2, 0.2 + 1e-9, DT)
    worst = 0.0
    for t0 in np.linspace(0.0, DT, 21):
        fit = differentiate(c * np.maximum(t - t0, 0.0) ** 2 / 2, t, smoothing)
        worst = max(worst, np.nanmax(np.abs(fit.derivative[0] - c * np.maximum(t - t0, 0.0))))
    assert worst == pytest.approx(bound * c * DT, rel=1e-6)


def test_the_choice_follows_the_declared_rate_noise() -> None:
    assert smoothing_for_noise([0.0, 0.0, 0.0])[0] == NOISE_FREE_SMOOTHING
    assert smoothing_for_noise([0.0, np.zeros(4), 0.0])[0] == NOISE_FREE_SMOOTHING
    # noise on one rate, or a figure not declared (unknown is not zero): the SIDPAC default
    assert smoothing_for_noise([0.0, 0.002, 0.0])[0] == Smoothing()
    assert smoothing_for_noise([0.0, None, 0.0])[0] == Smoothing()
    assert smoothing_for_noise(None)[0] == Smoothing()


def _record(noise):
    t = np.arange(0.0, 2.0, DT)
    channels = {
        "time": t, "alpha_vane": np.full(t.size, 5.0), "beta_vane": np.zeros(t.size),
        "V": np.full(t.size, 500.0), "altitude": np.full(t.size, 10_000.0),
        "p": 0.1 * np.sin(t), "q": np.zeros(t.size), "r": np.zeros(t.size),
        "ax": np.zeros(t.size), "ay": np.zeros(t.size), "az": np.full(t.size, -32.0),
        "dh": np.zeros(t.size), "da": np.zeros(t.size), "dr": np.zeros(t.size),
        "thrust": np.full(t.size, 3000.0),
    }  # fmt: skip
    return FlightRecord.from_arrays(
        channels,
        sensors={"unit": "ft", "reference": "cg", **{key: [0.0, 0.0, 0.0] for key in SENSORS}},
        noise=noise,
        mass_properties_from="aircraft",
    )  # fmt: skip


def test_extraction_chooses_from_the_record_and_an_override_wins() -> None:
    noise_free = extract_coefficients(_record({"p": 0.0, "q": 0.0, "r": 0.0}))
    assert noise_free.settings["smoothing"]["polyorder"] == 4
    assert "noise-free" in noise_free.settings["smoothing"]["chosen"]
    noisy = extract_coefficients(_record({"p": 0.002, "q": 0.002, "r": 0.002}))
    assert noisy.settings["smoothing"]["polyorder"] == 2
    unknown = extract_coefficients(_record({}))
    assert unknown.settings["smoothing"]["polyorder"] == 2
    assert "not declared" in unknown.settings["smoothing"]["chosen"]
    # a noise override of the rates counts, and an explicit smoothing is kept as given
    overridden = extract_coefficients(_record({}), noise={"p": 0.0, "q": 0.0, "r": 0.0})
    assert overridden.settings["smoothing"]["polyorder"] == 4
    given = extract_coefficients(_record({"p": 0.0, "q": 0.0, "r": 0.0}), smoothing=7)
    assert given.settings["smoothing"]["window"] == 7
    assert given.settings["smoothing"]["chosen"] == "given"
