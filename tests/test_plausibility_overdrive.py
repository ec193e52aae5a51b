"""A sensor fault never reaches Overdrive: its slices are invalid, the residual is the model's.

An analytic flight (chosen coefficients, rigid-body kinematics) with the alpha vane reading
400 deg for 0.2 s and one accelerometer sample at 1e300: the faulty samples and their
differentiation windows are invalid slices, and Overdrive's residual over the valid slices is
the same as over the clean flight's (the fault changes nothing else).
"""

from __future__ import annotations

import numpy as np
import pytest

from highalpha.aero import load_model
from highalpha.correlation import overdrive
from highalpha.identification import COEFFICIENTS, FLAG_IMPLAUSIBLE
from support.analytic_flight import make_record, polynomial_rates, synthesise


@pytest.fixture(scope="module")
def flights():
    time = 0.01 * np.arange(200)
    omega, omega_dot = polynomial_rates(time)
    channels, _ = synthesise(time, omega, omega_dot)
    faulty = {name: values.copy() for name, values in channels.items()}
    faulty["alpha_vane"][60:80] = 400.0
    faulty["az"][140] = 1e300
    return make_record(channels), make_record(faulty)


def test_faulty_slices_stay_out_of_overdrive(flights):
    clean, faulty = flights
    result = overdrive([("clean", clean), ("faulty", faulty)], load_model("f16"), workers=1)
    good, bad = (r.slices for r in result.records)
    valid_good, valid_bad = good["valid"].to_numpy(bool), bad["valid"].to_numpy(bool)
    # rows 59..80 and 139..141 implausible, each widened by the window's half-width (2)
    touched = np.zeros(len(bad), bool)
    touched[57:83] = touched[137:144] = True
    assert not valid_bad[touched].any()
    np.testing.assert_array_equal(valid_bad, valid_good & ~touched)
    # on the slices both keep, the residuals are the same numbers (to rounding)
    both = valid_bad
    # (the flight coefficients are exact; the model's, evaluated at the same states, too)
    for name in COEFFICIENTS:
        for column in (f"flight.{name}", f"residual.{name}"):
            np.testing.assert_allclose(
                bad[column].to_numpy()[both], good[column].to_numpy()[both], rtol=0, atol=1e-12
            )
            assert np.isfinite(bad[column].to_numpy()[both]).all()
    # ... and no fault value reaches a residual: the faulty flight's largest residual is the
    # clean flight's
    for name in COEFFICIENTS:
        largest = np.nanmax(np.abs(bad[f"residual.{name}"].to_numpy()[both]))
        assert largest <= np.nanmax(np.abs(good[f"residual.{name}"].to_numpy()[valid_good]))


def test_the_flag_says_why(flights):
    from highalpha.identification import extract_coefficients

    _, faulty = flights
    extraction = extract_coefficients(faulty)
    assert extraction.flags[70] & FLAG_IMPLAUSIBLE
    assert "implausible sample" in " ".join(extraction.describe_flags(int(extraction.flags[70])))
