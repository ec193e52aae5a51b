"""Synthetic flight tests: a consistent truth history, recorded with sensors, extracted back."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from highalpha.aircraft import load_aircraft
from highalpha.dynamics.atmosphere import us1976
from highalpha.identification.extraction import extract_coefficients
from highalpha.synthetic.sensors import SensorSuite, SyntheticFlightError, record_flight

COEFFICIENTS = {"CX": 0.08, "CY": -0.03, "CZ": -1.6, "Cl": -0.004, "Cm": 0.012, "Cn": 0.006}


def truth_history(duration: float = 20.0, rate: float = 200.0) -> pd.DataFrame:
    """A history whose accelerations and angular accelerations follow chosen coefficients.

    Rates are smooth sinusoids; the moments that the coefficients give fix pdot, qdot, rdot
    only through the Euler equations, so the history is built the other way round: rates
    are given, the moment coefficients follow from the rigid-body equations, and the test
    compares the extraction with those.
    """
    aircraft = load_aircraft("f16")
    g, m = aircraft.geometry, aircraft.mass
    t = np.arange(0.0, duration, 1.0 / rate)
    alpha = 35 + 5 * np.sin(0.5 * t)
    beta = 4 * np.sin(0.7 * t)
    V = np.full_like(t, 280.0)
    altitude = np.full_like(t, 20000.0)
    p, q, r = 0.3 * np.sin(0.9 * t), 0.1 * np.sin(0.6 * t), 0.15 * np.sin(0.4 * t)
    pdot, qdot, rdot = 0.27 * np.cos(0.9 * t), 0.06 * np.cos(0.6 * t), 0.06 * np.cos(0.4 * t)
    rho = us1976(altitude, units="US").density
    qbar = 0.5 * rho * V**2
    mass = m.mass
    thrust = np.full_like(t, 9000.0)
    frame = {
        "time": t,
        "alpha": alpha,
        "beta": beta,
        "V": V,
        "altitude": altitude,
        "p": p,
        "q": q,
        "r": r,
        "pdot": pdot,
        "qdot": qdot,
        "rdot": rdot,
        "ax": (qbar * g.wing_area * COEFFICIENTS["CX"] + thrust) / mass,
        "ay": qbar * g.wing_area * COEFFICIENTS["CY"] / mass,
        "az": qbar * g.wing_area * COEFFICIENTS["CZ"] / mass,
        "dh": np.full_like(t, -10.0),
        "da": np.zeros_like(t),
        "dr": np.zeros_like(t),
        "thrust": thrust,
        "xcg": np.full_like(t, 0.35),
        "weight": np.full_like(t, m.weight),
    }
    return pd.DataFrame(frame)


def test_ideal_sensors_give_back_the_forces(tmp_path) -> None:
    truth = truth_history()
    record = record_flight(truth, SensorSuite.ideal(rate_hz=100.0))
    assert record.channels["time"][1] - record.channels["time"][0] == pytest.approx(0.01)
    # The vanes read the local flow at the nose boom, not the c.g. flow...
    alpha_vane = record.channels["alpha_vane"]
    alpha_cg = np.interp(record.channels["time"], truth["time"], truth["alpha"])
    assert np.max(np.abs(alpha_vane - alpha_cg)) > 0.2  # q of 0.1 rad/s on a 20 ft boom
    # ...and the extraction moves them back, and the accelerometer to the c.g.
    extraction = extract_coefficients(record)
    valid = extraction.valid
    np.testing.assert_allclose(extraction.state.alpha[valid], alpha_cg[valid], atol=1e-6)
    for c in ("CX", "CY", "CZ"):
        np.testing.assert_allclose(
            extraction.coefficients[c][valid], COEFFICIENTS[c], atol=2e-4, err_msg=c
        )


def test_noise_bias_lag_quantisation_and_dropouts() -> None:
    truth = truth_history(duration=120.0, rate=100.0)
    suite = SensorSuite(rate_hz=50.0, bias={"alpha_vane": 0.5}, dropout_rate=5.0, seed=3)
    record = record_flight(truth, suite)
    ideal = record_flight(truth, SensorSuite.ideal(rate_hz=50.0))
    error = record.channels["alpha_vane"] - ideal.channels["alpha_vane"]
    finite = np.isfinite(error)
    assert np.mean(error[finite]) == pytest.approx(0.5, abs=0.03)  # bias (lag adds a little)
    assert 0.07 < np.std(error[finite]) < 0.2  # 0.1 deg noise, plus lag of a moving signal
    steps = record.channels["q"][np.isfinite(record.channels["q"])] / 1e-4
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)  # quantised
    assert sum(len(d.indices) if hasattr(d, "indices") else 1 for d in record.report.dropouts) >= 1
    same = record_flight(truth, suite)
    np.testing.assert_array_equal(
        np.nan_to_num(same.channels["p"]), np.nan_to_num(record.channels["p"])
    )


def test_missing_truth_channels_are_named() -> None:
    with pytest.raises(SyntheticFlightError, match=r"lacks channels \['pdot'"):
        record_flight(truth_history().drop(columns=["pdot"]))


def test_records_declare_their_noise_zero_included() -> None:
    truth = truth_history(duration=4.0)
    ideal = record_flight(truth, SensorSuite.ideal())
    assert ideal.noise["p"] == 0.0 and ideal.noise["ax"] == 0.0  # declared noise-free
    suite = SensorSuite()
    record = record_flight(truth, suite)
    # quantisation counts as uniform noise of step / sqrt(12), in quadrature with the noise
    expected = np.hypot(suite.noise["q"], suite.quantisation["q"] / np.sqrt(12.0))
    assert record.noise["q"] == pytest.approx(expected, rel=1e-12)
    assert record.noise["weight"] == 0.0  # the mass properties are the truth's


def _lever_arm_terms(frame: pd.DataFrame, k: int, arm: np.ndarray) -> np.ndarray:
    """omegadot x r + omega x (omega x r), written out by components."""
    p, q, r = (frame[c].iloc[k] for c in ("p", "q", "r"))
    pd_, qd, rd = (frame[c].iloc[k] for c in ("pdot", "qdot", "rdot"))
    x, y, z = arm
    dot = p * x + q * y + r * z
    w2 = p * p + q * q + r * r
    return np.array(
        [
            qd * z - rd * y + p * dot - x * w2,
            rd * x - pd_ * z + q * dot - y * w2,
            pd_ * y - qd * x + r * dot - z * w2,
        ]
    )


def test_lateral_and_vertical_cg_offsets_move_the_lever_arms() -> None:
    """A c.g. at (xcg, ycg, zcg) = (0.35 cbar, 0.4 ft, -0.6 ft): the accelerometer and vanes read
    through arms from that c.g. in all three axes; the extraction moves them back."""
    truth = truth_history(duration=6.0, rate=100.0)
    offset = truth.assign(ycg=0.4, zcg=-0.6)
    suite = SensorSuite.ideal(rate_hz=50.0)
    record = record_flight(offset, suite)
    assert record.channels["ycg"][0] == 0.4 and record.channels["zcg"][0] == -0.6
    aircraft = load_aircraft("f16")
    cg = np.array([0.0, 0.4, -0.6])  # xcg = 0.35 cbar: on the reference point in x
    k_record = 100
    k_truth = 200  # same instant (2 s)
    arm = np.asarray(suite.positions["accelerometer"]) - cg
    expected = np.array([offset[c].iloc[k_truth] for c in ("ax", "ay", "az")])
    expected += _lever_arm_terms(offset, k_truth, arm)
    measured = np.array([record.channels[c][k_record] for c in ("ax", "ay", "az")])
    np.testing.assert_allclose(measured, expected, rtol=0, atol=1e-9)
    # alpha vane: atan2 of w + (p y - q x), u + (q z - r y), arm from the offset c.g.
    row = offset.iloc[k_truth]
    a, b = np.radians(row["alpha"]), np.radians(row["beta"])
    u, w = row["V"] * np.cos(a) * np.cos(b), row["V"] * np.sin(a) * np.cos(b)
    x, y, z = np.asarray(suite.positions["alpha_vane"]) - cg
    alpha_vane = np.degrees(
        np.arctan2(w + row["p"] * y - row["q"] * x, u + row["q"] * z - row["r"] * y)
    )
    assert record.channels["alpha_vane"][k_record] == pytest.approx(alpha_vane, abs=1e-9)
    # the offsets matter: the same flight with the c.g. on the x axis reads differently, by the
    # lever-arm terms of the offset alone
    centred = record_flight(truth, suite)
    difference = np.array(
        [record.channels[c][k_record] - centred.channels[c][k_record] for c in ("ax", "ay", "az")]
    )
    np.testing.assert_allclose(difference, _lever_arm_terms(truth, k_truth, -cg), rtol=0, atol=1e-9)
    assert np.max(np.abs(difference)) > 0.01  # ft/s^2
    # and the extraction, with the record's c.g., gives back the c.g. flow and specific force
    extraction = extract_coefficients(record, aircraft=aircraft)
    valid = extraction.valid
    times = record.channels["time"]
    for name, truth_name in (("alpha", "alpha"), ("beta", "beta")):
        reference = np.interp(times, offset["time"], offset[truth_name])
        np.testing.assert_allclose(
            getattr(extraction.state, name)[valid], reference[valid], atol=1e-6, err_msg=name
        )
    for name in ("ax", "ay", "az"):
        reference = np.interp(times, offset["time"], offset[name])
        # the rates' derivative of a 50 Hz record (window 5, degree 4) enters through the arm
        np.testing.assert_allclose(
            extraction.terms[f"{name}_cg"][valid], reference[valid], atol=2e-5, err_msg=name
        )


def test_the_record_carries_the_mass_properties_it_was_flown_with() -> None:
    aircraft = load_aircraft("f16").with_mass(ycg=0.25, zcg=0.5, ixx=10_000.0)
    record = record_flight(truth_history(duration=2.0), SensorSuite.ideal(), aircraft=aircraft)
    assert record.constants["ycg"] == 0.25 and record.constants["zcg"] == 0.5
    assert record.constants["Ixx"] == 10_000.0
    arm = record.lever_arm("accelerometer", aircraft.geometry)  # (n, 3): xcg is a channel
    np.testing.assert_allclose(arm[:, 1:], [[0.3 - 0.25, 0.8 - 0.5]] * len(record))
