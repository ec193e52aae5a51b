"""Experiment design beyond one flight of one point: repeats and sets of library points.

The combined detectability of records flown with independent noise is checked against a Monte
Carlo of coloured (AR(1)) noise, and the design's figures on the bundled design set against
their definitions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from highalpha.aero import load_model
from highalpha.correlation.colour import Autocorrelation, scalar_variance
from highalpha.synthetic.design import (
    DETECTABLE,
    band_information,
    design_data,
    design_table,
    flight_plan,
    repeats_needed,
)

PHI = 0.8  # AR(1) coefficient of the noise
LAGS = 80  # PHI**80 = 2e-8: the truncated autocovariance is exact to that


def _ar1(rng: np.random.Generator, n: int, draws: int) -> np.ndarray:
    """Unit-variance AR(1) noise, ``draws`` rows of ``n`` samples (stationary from the start)."""
    e = rng.standard_normal((draws, n)) * math.sqrt(1.0 - PHI**2)
    out = np.empty((draws, n))
    out[:, 0] = rng.standard_normal(draws)
    for k in range(1, n):
        out[:, k] = PHI * out[:, k - 1] + e[:, k]
    return out


def test_combined_detectability_matches_a_monte_carlo_of_coloured_noise() -> None:
    k = np.arange(LAGS + 1)
    autocorrelation = Autocorrelation(rho=PHI**k, weights=PHI**k, samples=10**6, dt=0.02)
    t = np.arange(600) * 0.02
    u1 = 0.05 * np.sin(2 * np.pi * 0.4 * t)  # a slow excitation (the colour matters)
    u2 = 0.03 * np.where(t > 6.0, 1.0, -1.0)
    terms = {
        "a": scalar_variance([u1], autocorrelation),
        "b": scalar_variance([u2], autocorrelation),
    }
    information = terms["a"][0] + terms["b"][0]
    z = information / math.sqrt(terms["a"][1] + terms["b"][1])
    # The pooled least-squares amplitude of the error signature, over 4,000 noise draws
    rng = np.random.default_rng(3)
    draws = 4000
    estimate = (_ar1(rng, t.size, draws) @ u1 + _ar1(rng, t.size, draws) @ u2) / information
    measured = 1.0 / estimate.std()
    assert measured == pytest.approx(z, rel=0.04)  # standard error of the spread: 1.1 %
    white = information / math.sqrt(information)  # white noise would claim this
    assert white > 2.0 * measured
    plan, plan_z = flight_plan(terms, target=1e9)
    assert sorted(plan) == ["a", "b"]
    assert plan_z == pytest.approx(z, rel=1e-12)
    # Four repeats of one point with independent noise: twice its detectability
    one = terms["a"][0] / math.sqrt(terms["a"][1])
    repeated = sum(_ar1(rng, t.size, draws) @ u1 for _ in range(4)) / (4 * terms["a"][0])
    assert 1.0 / repeated.std() == pytest.approx(2.0 * one, rel=0.04)


def test_repeats_needed_follows_the_square_root_law() -> None:
    assert repeats_needed(3.0) == 1
    assert repeats_needed(4.2) == 1
    assert repeats_needed(1.5) == 4
    assert repeats_needed(1.0) == 9
    assert repeats_needed(0.99) == 10
    assert repeats_needed(0.0) is None


def test_flight_plan_adds_points_until_the_target() -> None:
    terms = {"a": (4.0, 4.0), "b": (4.0, 4.0), "c": (1.0, 1.0), "d": (0.0, 0.0)}
    # a: 2 sigma; a + b: 8 / sqrt(8) = 2.83; a + b + c: 9 / 3 = 3
    plan, z = flight_plan(terms)
    assert plan == ["a", "b", "c"]
    assert z == pytest.approx(3.0, abs=1e-12)
    assert flight_plan({"a": (16.0, 4.0), "b": (4.0, 4.0)}) == (["a"], 8.0)
    # a point whose noise outweighs its signal is left out
    plan, z = flight_plan({"a": (4.0, 1.0), "b": (0.1, 30.0)}, target=100.0)
    assert plan == ["a"] and z == pytest.approx(4.0)


@pytest.mark.parametrize(("table", "band"), [("Cnr", (20.0, 30.0)), ("CX_rotary", (0.0, 10.0))])
def test_design_reports_repeats_and_plan_by_their_definitions(table, band) -> None:
    model = load_model("f16")
    records = design_data(model.database, fly_missing=False)
    entry = design_table(model, records, table, band)["bands"][0]
    terms = band_information(model, records, table, band)
    z = entry["detectability"]
    assert z == pytest.approx(max(i / math.sqrt(m) for i, m in terms.values() if m > 0))
    assert entry["repeats"] == math.ceil((DETECTABLE / z) ** 2 - 1e-9) or (
        z >= DETECTABLE and entry["repeats"] == 1
    )
    plan = entry["plan"]
    chosen = [terms[name] for name in plan["manoeuvres"]]
    combined = sum(c[0] for c in chosen) / math.sqrt(sum(c[1] for c in chosen))
    assert plan["detectability"] == pytest.approx(combined, rel=1e-12)
    assert plan["manoeuvres"][0] == entry["best"]
    assert plan["detectability"] >= z
    library = sum(t[0] for t in terms.values()) / math.sqrt(sum(t[1] for t in terms.values()))
    assert entry["library_detectability"] == pytest.approx(library, rel=1e-12)
    assert plan["detectable"] == (plan["detectability"] >= DETECTABLE)


def test_a_cell_the_flights_barely_see_is_not_resolved() -> None:
    # dCYp_lef at 0..10 deg: its rate factor is near zero in every manoeuvre (detectability
    # below 0.1 sigma), so no manoeuvre may count its cells as resolved, however strongly the
    # regulariser holds their estimate near zero
    model = load_model("f16")
    records = design_data(model.database, fly_missing=False)
    entry = design_table(model, records, "dCYp_lef", (0.0, 10.0))["bands"][0]
    assert entry["detectability"] < 0.1
    assert entry["ranking"] and all(r["cells_seen"] > 0 for r in entry["ranking"])
    assert all(r["cells_resolved"] == 0 for r in entry["ranking"])
    # where a point determines the table (CZ_basic at 20..30 deg, hundreds of sigma) most of
    # its cells are resolved
    entry = design_table(model, records, "CZ_basic", (20.0, 30.0))["bands"][0]
    best = entry["ranking"][0]
    assert best["cells_resolved"] >= 0.8 * best["cells_seen"]
