"""Tustin filters of the FCS against scipy.signal (bilinear transform, lfilter, freqs, step)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from highalpha.fcs import layout as fcs_layout
from highalpha.fcs.f16_control_laws import refresh_coefficients
from highalpha.fcs.filters import (
    bilinear_constant,
    biquad_set_steady_state,
    biquad_step,
    filter_dc_gain,
    tustin_section,
)
from highalpha.fcs.parameters import F16FcsParameters, default_filters

DT = 1.0 / 120.0
FILTERS = default_filters()
PARAMS = F16FcsParameters().to_vector(DT)


def _scipy_coefficients(name: str, dt: float = DT, prewarp: bool = True):
    """Discrete (b, a) from scipy.signal.bilinear, prewarped by choosing the equivalent fs."""
    spec = FILTERS[name]
    w0 = spec.prewarp_rad_s if prewarp else 0.0
    fs = 1.0 / dt if w0 == 0.0 else w0 / (2.0 * math.tan(0.5 * w0 * dt))
    return signal.bilinear(spec.numerator, spec.denominator, fs=fs)


def _our_coefficients(name: str, params: np.ndarray = PARAMS):
    base = (
        fcs_layout.P_FILTER_BASE
        + fcs_layout.FILTER_NAMES.index(name) * fcs_layout.FILTER_PARAMETER_STRIDE
    )
    b = params[base + fcs_layout.FP_B0 : base + fcs_layout.FP_B2 + 1]
    a = np.array([1.0, params[base + fcs_layout.FP_A1], params[base + fcs_layout.FP_A2]])
    return b, a


def _run_filter(name: str, u: np.ndarray, params: np.ndarray = PARAMS) -> np.ndarray:
    state = np.zeros(fcs_layout.N_STATES)
    index = fcs_layout.FILTER_NAMES.index(name)
    return np.array([biquad_step(params, state, index, float(x)) for x in u])


@pytest.mark.parametrize("name", fcs_layout.FILTER_NAMES)
def test_coefficients_equal_scipy_bilinear(name):
    b_ref, a_ref = _scipy_coefficients(name)
    b, a = _our_coefficients(name)
    order = len(a_ref) - 1
    np.testing.assert_allclose(b[: order + 1], b_ref, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(a[: order + 1], a_ref, rtol=1e-12, atol=1e-13)
    assert np.all(b[order + 1 :] == 0.0) and np.all(a[order + 1 :] == 0.0)


@pytest.mark.parametrize("name", fcs_layout.FILTER_NAMES)
def test_step_response_equals_scipy_lfilter(name):
    rng = np.random.default_rng(7)
    u = np.concatenate([np.ones(200), rng.normal(size=400)])
    b_ref, a_ref = _scipy_coefficients(name)
    np.testing.assert_allclose(_run_filter(name, u), signal.lfilter(b_ref, a_ref, u), atol=1e-11)


@pytest.mark.parametrize("name", fcs_layout.FILTER_NAMES)
def test_prewarped_frequency_response_is_exact_at_prewarp_frequency(name):
    spec = FILTERS[name]
    w0 = spec.prewarp_rad_s
    assert w0 > 0.0
    b, a = _our_coefficients(name)
    _, h_discrete = signal.freqz(b, a, worN=[w0 * DT])
    _, h_continuous = signal.freqs(spec.numerator, spec.denominator, worN=[w0])
    np.testing.assert_allclose(h_discrete, h_continuous, rtol=1e-10)


def test_unwarped_bilinear_matches_cont2discrete_and_warps_the_roll_filter_by_formula():
    spec = FILTERS["p_filter"]
    b, a, _ = signal.cont2discrete((spec.numerator, spec.denominator), DT, method="bilinear")
    num, den = spec.padded()
    coeffs = tustin_section(*num, *den, DT, 0.0)
    np.testing.assert_allclose(coeffs[:3], np.ravel(b), rtol=1e-12)
    np.testing.assert_allclose(coeffs[3:], np.ravel(a)[1:], rtol=1e-12)
    # plain Tustin places the continuous response at w_a at the digital frequency
    # w_d = (2/dt) atan(w_a dt/2): 77.2 rad/s for the 80 rad/s section at 120 Hz
    w_a = 80.0
    w_d = 2.0 / DT * math.atan(w_a * DT / 2.0)
    _, h_d = signal.freqz(coeffs[:3], [1.0, *coeffs[3:]], worN=[w_d * DT])
    _, h_c = signal.freqs(spec.numerator, spec.denominator, worN=[w_a])
    np.testing.assert_allclose(h_d, h_c, rtol=1e-10)
    assert w_d == pytest.approx(77.22, abs=0.01)


@pytest.mark.parametrize("name", fcs_layout.FILTER_NAMES)
def test_step_response_matches_continuous_half_a_sample_later(name):
    """Discrete step response against the exact continuous one (scipy.signal.step, fine grid).

    A Tustin filter fed samples u[k] = u(k dt) reproduces the continuous response at
    t = (k + 1/2) dt (the trapezoidal rule centres each step), with an error of order (w dt)^2:
    below 0.15 (w dt)^2 of the response scale for every section at 120 Hz. Compared at k dt
    instead, the error is the first-order half-sample lead, as large as 25 % for 80 rad/s.
    """
    spec = FILTERS[name]
    n = 600
    fine = np.arange(0, 2 * n + 1) * (DT / 2.0)
    _, y_fine = signal.step((spec.numerator, spec.denominator), T=fine)
    y_half_later = y_fine[1::2]
    y = _run_filter(name, np.ones(n))
    scale = max(abs(y_fine[0]), abs(y_fine[-1]), 1.0)
    w_dt = spec.prewarp_rad_s * DT
    assert np.max(np.abs(y - y_half_later)) <= 0.15 * w_dt**2 * scale
    lead_error = np.max(np.abs(y - y_fine[0 : 2 * n : 2]))
    assert lead_error > 0.2 * w_dt * scale  # the half-sample lead is real, first order in w dt


@pytest.mark.parametrize("name", fcs_layout.FILTER_NAMES)
def test_dc_gain_equals_continuous(name):
    spec = FILTERS[name]
    (_, _, n0), (_, _, d0) = spec.padded()
    assert filter_dc_gain(PARAMS, fcs_layout.FILTER_NAMES.index(name)) == pytest.approx(
        n0 / d0, abs=1e-14
    )


@pytest.mark.parametrize("name", fcs_layout.FILTER_NAMES)
def test_steady_state_initialisation_holds(name):
    state = np.zeros(fcs_layout.N_STATES)
    index = fcs_layout.FILTER_NAMES.index(name)
    y0 = biquad_set_steady_state(PARAMS, state, index, 3.7)
    ys = [biquad_step(PARAMS, state, index, 3.7) for _ in range(50)]
    np.testing.assert_allclose(ys, y0, atol=1e-12)


def test_bilinear_constant_plain_and_prewarped():
    assert bilinear_constant(0.01, 0.0) == pytest.approx(200.0)
    w0 = 80.0
    assert bilinear_constant(0.01, w0) == pytest.approx(w0 / math.tan(0.4))
    # at or beyond Nyquist prewarping is meaningless: fall back to 2/dt
    assert bilinear_constant(0.01, 400.0) == pytest.approx(200.0)


def test_refresh_coefficients_after_dt_change_equals_fresh_pack():
    params = PARAMS.copy()
    params[fcs_layout.P_DT] = 1.0 / 60.0
    refresh_coefficients(params)
    np.testing.assert_allclose(params, F16FcsParameters().to_vector(1.0 / 60.0), rtol=1e-15)
