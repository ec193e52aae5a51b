"""Speed: the extraction of 10^6 slices (the Overdrive budget is 500,000 slices/s end to end)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from highalpha.identification import extract_coefficients
from test_extraction_analytic import AIRCRAFT, make_record, sinusoidal_rates, synthesise


@pytest.mark.slow
def test_a_million_slices_extract_faster_than_the_budget():
    n = 1_000_000
    t = np.arange(n) / 200.0
    omega, omega_dot, _ = sinusoidal_rates(t, 0.3)
    channels, _ = synthesise(t, omega, omega_dot)
    noise = {"ax": 0.3, "ay": 0.3, "az": 0.3, "p": 2e-3, "q": 2e-3, "r": 2e-3, "qbar": 1.5}
    record = make_record(channels, noise=noise)
    extract_coefficients(record, aircraft=AIRCRAFT)  # compile / warm the caches
    best = np.inf
    for _ in range(3):
        start = time.perf_counter()
        extraction = extract_coefficients(record, aircraft=AIRCRAFT)
        best = min(best, time.perf_counter() - start)
    assert extraction.valid.sum() == n - 4
    rate = n / best
    print(f"extraction: {rate:,.0f} slices/s ({best:.3f} s for {n:,})")
    assert rate > 1_000_000  # twice the end-to-end budget, for the extraction alone
