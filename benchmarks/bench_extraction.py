"""Extraction speed: 10^6 slices of an analytic flight (the Overdrive budget is 500,000 slices/s).

The flight is the analytic one of the extraction tests (sinusoidal rates, sensors away from the
c.g., noise figures on the channels). The extraction is run once to compile and warm the caches,
then timed three times (best). The last line printed is one JSON object: slices per second and
the ratio to the end-to-end Overdrive budget.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from highalpha.identification import extract_coefficients

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.support.analytic_flight import (
    AIRCRAFT,
    make_record,
    sinusoidal_rates,
    synthesise,
)

N_SLICES = 1_000_000
BUDGET_SLICES_PER_S = 500_000.0


def main() -> None:
    t = np.arange(N_SLICES) / 200.0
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
    rate = N_SLICES / best
    print(f"extraction: {rate:,.0f} slices/s ({best:.3f} s for {N_SLICES:,})")
    figures = {
        "slices": N_SLICES,
        "valid_slices": int(extraction.valid.sum()),
        "best_s": round(best, 4),
        "slices_per_s": round(rate),
        "ratio_vs_overdrive_budget": round(rate / BUDGET_SLICES_PER_S, 2),
    }
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
