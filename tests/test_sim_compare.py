"""Time-history comparison: statistics, qualification tolerances (less restrictive band), errors."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from highalpha.validation.compare import (
    QUALIFICATION_TOLERANCES,
    ComparisonError,
    Tolerance,
    compare_histories,
)

KT = 6076.115485564304 / 3600.0


def histories():
    t = np.linspace(0.0, 10.0, 1001)
    reference = pd.DataFrame(
        {
            "time": t,
            "alpha": 2.0 + np.sin(t),
            "theta": 3.0 + 0.5 * t,
            "V": 600.0 + 0.0 * t,
            "p": np.radians(100.0) * np.sin(t),  # roll rate up to 100 deg/s
            "nz": 1.0 + 0.1 * t,
        }
    )
    test = reference.copy()
    test["alpha"] += 1.0  # inside +-1.5 deg
    test["theta"] += np.where(t > 5.0, 2.0, 0.0)  # outside after 5 s
    test["V"] += 2.9 * KT  # inside +-3 kt
    # p off by 8 % (inside the 10 % band at high rates) plus 1.5 deg/s (inside the 2 deg/s band
    # near zero rate): passes only because the less restrictive band applies at each sample
    test["p"] = reference["p"] * 1.08 + np.where(
        np.abs(reference["p"]) < np.radians(5.0), np.radians(1.5), 0.0
    )
    return reference, test


def test_statistics_and_qualification_tolerances() -> None:
    reference, test = histories()
    table = compare_histories(reference, test)
    assert table.loc["alpha", "rms_difference"] == pytest.approx(1.0)
    assert table.loc["alpha", "max_abs_difference"] == pytest.approx(1.0)
    assert table.loc["alpha", "passed"]
    assert not table.loc["theta", "passed"]
    assert table.loc["theta", "fraction_within"] == pytest.approx(0.5, abs=0.002)
    assert table.loc["theta", "time_of_max"] > 5.0
    assert table.loc["theta", "worst_margin"] == pytest.approx(-0.5)
    assert table.loc["V", "passed"]
    assert table.loc["p", "passed"]
    assert table.loc["nz", "passed"] is None  # reported, no tolerance
    assert table.loc["theta", "rms_difference"] == pytest.approx(math.sqrt(0.5 * 4.0), rel=2e-3)


def test_relative_and_absolute_bands_alone_fail() -> None:
    reference, test = histories()
    only_relative = {"p": Tolerance(relative=0.10)}
    only_absolute = {"p": Tolerance(absolute=math.radians(2.0))}
    assert not compare_histories(reference, test, ["p"], only_relative).loc["p", "passed"]
    assert not compare_histories(reference, test, ["p"], only_absolute).loc["p", "passed"]
    assert QUALIFICATION_TOLERANCES["V"].absolute == pytest.approx(5.0634, abs=1e-4)


def test_test_history_is_interpolated_onto_the_reference_times() -> None:
    reference, _ = histories()
    coarse = reference.iloc[::10].copy()  # 10 Hz, same linear signals
    coarse["alpha"] = 2.0 + np.sin(coarse["time"])
    table = compare_histories(reference, coarse, ["theta", "nz"], {})
    assert table.loc["theta", "max_abs_difference"] < 1e-12  # linear channel: exact
    shifted = reference.assign(time=reference["time"] + 5.0)
    span = compare_histories(reference, shifted, ["nz"], {}).attrs["time_span_s"]
    assert span == (5.0, 10.0)


def test_comparison_errors() -> None:
    reference, test = histories()
    with pytest.raises(ComparisonError, match="'beta' is not in both histories"):
        compare_histories(reference, test, ["beta"])
    with pytest.raises(ComparisonError, match="no common time span"):
        compare_histories(reference, test.assign(time=test["time"] + 20.0))
    with pytest.raises(ComparisonError, match="NaN at t = 0"):
        compare_histories(reference, test.assign(alpha=np.nan), ["alpha"])
    with pytest.raises(ComparisonError, match="needs a 'time' column"):
        compare_histories(reference.drop(columns="time"), test)
    with pytest.raises(ComparisonError, match="absolute or a relative band"):
        Tolerance()
