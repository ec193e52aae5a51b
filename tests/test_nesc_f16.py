"""NESC F-16 check cases 11-16 against the reference tools (slow: 20-180 s of flight each).

Every F-16 case (11, 12, 13.1-13.4, 15, 16) passes the band rule with the allowance for the
reference tools' identified discretisation (:mod:`highalpha.validation.nesc.allowance`); the tests
here also pin the evidence for that allowance (sim_05's propagation at 100 Hz, reproduced by
:mod:`highalpha.validation.nesc.emulation` through the 13.3 and 13.4 roll manoeuvres; sim_04's
reversed product of inertia) and the case definitions taken from the tools (13.4's lateral
deviation, the 13.x airspeed command).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from highalpha.validation.nesc import (
    case_definition,
    case_flight,
    compare,
    flight_variant,
    load_references,
    run_case,
)
from highalpha.validation.nesc.compare import values_on_rows, wrapped_difference
from highalpha.validation.nesc.emulation import sim05_emulation

pytestmark = pytest.mark.slow

STATES = (
    "altitudeMsl_ft",
    "latitude_deg",
    "eulerAngle_deg_Roll",
    "eulerAngle_deg_Pitch",
    "eulerAngle_deg_Yaw",
    "feVelocity_ft_s_X",
    "feVelocity_ft_s_Y",
    "trueAirspeed_nmi_h",
    "bodyAngularRateWrtEi_deg_s_Roll",
    "bodyAngularRateWrtEi_deg_s_Pitch",
)


def _distances(nesc_dir: Path, name: str, start_s: float = 0.0) -> dict[str, tuple[float, float]]:
    """Per state column: (max |ours - sim_05|, max |sim_04 - sim_05|) from ``start_s`` on."""
    result, _, runs = run_case(name, nesc_dir)
    rows = np.rint(result.times / 0.1).astype(np.int64)
    keep = result.times >= start_s - 1e-9
    out = {}
    for column in STATES:
        sim05 = values_on_rows(runs["05"], column, rows)
        sim04 = values_on_rows(runs["04"], column, rows)
        ours = np.abs(wrapped_difference(column, result.columns[column], sim05))[keep]
        theirs = np.abs(wrapped_difference(column, sim04, sim05))[keep]
        out[column] = (float(np.nanmax(ours)), float(np.nanmax(theirs)))
    return out


def _row(result, runs, tool: str, column: str, time_s: float) -> tuple[float, float]:
    """(ours, the tool's) at one row."""
    i = int(np.argmin(np.abs(result.times - time_s)))
    rows = np.rint(result.times / 0.1).astype(np.int64)
    return float(result.columns[column][i]), float(values_on_rows(runs[tool], column, rows)[i])


def test_trim_at_the_case_11_condition(nesc_dir):
    trim = case_flight(case_definition("11"), nesc_dir).trim()
    assert trim.max_residual < 1e-10
    # sim_05 and sim_04 start case 11 at 2.638926 and 2.638726 deg of pitch.
    assert trim.theta_deg == pytest.approx(2.638926, abs=5e-5)
    assert trim.alpha_deg == pytest.approx(trim.theta_deg, abs=1e-9)  # level flight, no wind
    # README.html's trim (flat-earth 32.174 ft/s^2 gravity): 13.90 % throttle, 12.96 % stick,
    # -3.24 deg elevator. Over the rotating ellipsoid the F-16 needs a little less of each.
    long_stick = trim.pilot["long"]
    assert trim.pilot["throttle"] == trim.throttle
    assert 0.13 < trim.throttle < 0.139019 and 0.125 < long_stick < 0.1296
    assert trim.surfaces["elevator"] == pytest.approx(-25.0 * long_stick, rel=1e-12)
    assert trim.veas_kt == pytest.approx(287.9816, abs=1e-4)


@pytest.mark.parametrize("name", ["11", "12", "13p1", "13p2", "13p3", "13p4", "15", "16"])
def test_case_passes_the_band_rule(name, nesc_dir):
    _, comparison, _ = run_case(name, nesc_dir)
    assert comparison.passed, {n: comparison.variables[n].max_error for n in comparison.failures}
    if name in ("11", "12"):
        # Trimmed flight needs no allowance: the plain band holds everywhere.
        verdicts = comparison.variables.values()
        assert all(v.max_error_without_allowance <= v.allowed for v in verdicts)


@pytest.mark.parametrize("name", ["13p1", "13p2", "13p3", "13p4"])
def test_before_the_steps_the_autopilot_holds_the_plain_band(name, nesc_dir):
    # The airspeed command of 287.98 KEAS is sim_05's: with our trimmed 287.9816 the speed
    # holds 0.0017 kt above both tools (5.7x the floor) for the whole run-up.
    case = case_definition(name)
    step = min(
        case.commands.altitude_step_time_s,
        case.commands.keas_step_time_s,
        case.commands.course_step_time_s,
        case.commands.offset_step_time_s,
    )
    flight = case_flight(case, nesc_dir)
    result = flight.run(step - 0.1)
    comparison = compare(result, load_references(case, nesc_dir, float(flight.params[2])))
    assert comparison.passed, {n: comparison.variables[n].max_error for n in comparison.failures}


def test_13p4_flies_13p3_until_its_offset_and_logs_20_s_before_it(nesc_dir):
    # Both tools fly 13.4 bit for bit as 13.3 until the offset: the lateral deviation is zero
    # until then (integrated from the start it would bank us 0.006 deg by 20 s).
    side_step, heading = run_case("13p4", nesc_dir), run_case("13p3", nesc_dir)
    before = heading[0].times < 15.0 - 1e-9
    for column in STATES:
        ours = side_step[0].columns[column][: before.sum()]
        np.testing.assert_allclose(ours, heading[0].columns[column][before], rtol=0, atol=1e-9)
    # At 20.0 s both tools still show the aircraft before the offset (sim_05 exactly, sim_04
    # not the full command), as we do; 0.1 s later the roll is on.
    result, _, runs = side_step
    for tool in ("04", "05"):
        ours, theirs = _row(result, runs, tool, "aero_bodyMoment_ftlbf_L", 20.0)
        assert abs(ours) < 1.0 and theirs < 1.0
    assert _row(result, runs, "05", "bodyAngularRateWrtEi_deg_s_Roll", 20.1)[0] > 80.0


def test_sim_05_integrates_the_13p1_step_at_100_hz(nesc_dir):
    case = case_definition("13p1")
    flight = case_flight(case, nesc_dir)
    result = flight.run(6.0)
    emulation = sim05_emulation(flight, 6.0)
    runs = load_references(case, nesc_dir, float(flight.params[2]))
    column = "bodyAngularRateWrtEi_deg_s_Pitch"
    ours, sim05 = _row(result, runs, "05", column, 5.1)
    as_sim05, _ = _row(emulation, runs, "05", column, 5.1)
    # 0.1 s after the step: RK4 0.78 deg/s under sim_05 (sim_04 is where we are), AB2 at 100 Hz
    # 0.002 off. The step acts half a frame (5 ms) early in AB2: sim_05 leads us by 5.1 ms.
    assert sim05 - ours == pytest.approx(0.78, abs=0.01)
    assert abs(as_sim05 - sim05) < 0.005
    assert _row(result, runs, "04", column, 5.1)[1] == pytest.approx(ours, abs=0.01)
    # And after the transient (5.6-6.0 s) the emulation stays within 1e-3 deg/s of sim_05.
    late = (result.times > 5.55) & (result.times < 6.05)
    rows = np.rint(result.times / 0.1).astype(np.int64)
    gap = np.abs(emulation.columns[column] - values_on_rows(runs["05"], column, rows))[late]
    assert gap.max() < 1e-3


def test_sim_05_scheme_follows_sim_05_through_the_13p3_roll_in(nesc_dir):
    # The bang-bang roll-in (150 deg/s, aileron and rudder at their stops, then reversed): our
    # models propagated as sim_05 propagates them (ECI velocity, Buss quaternion) follow it to
    # 6e-4 deg/s and 0.18 lbf, where AB2 of our own state at the same 100 Hz is 0.54 deg/s and
    # 231 lbf off and our RK4 (the continuous-time solution) 15 deg/s and 523 lbf.
    case = case_definition("13p3")
    flight = case_flight(case, nesc_dir)
    runs = load_references(case, nesc_dir, float(flight.params[2]))
    emulation = sim05_emulation(flight, 17.0)
    own_ab2 = case_flight(case, nesc_dir, dt=0.01, integrator="ab2").run(17.0)
    ours = flight.run(17.0)
    rows = np.rint(emulation.times / 0.1).astype(np.int64)
    window = (emulation.times > 14.95) & (emulation.times < 17.05)
    for column, emulated_within, own_ab2_beyond, ours_beyond in (
        ("bodyAngularRateWrtEi_deg_s_Roll", 1e-3, 0.5, 10.0),
        ("bodyAngularRateWrtEi_deg_s_Yaw", 2e-4, 0.25, 0.5),
        ("aero_bodyForce_lbf_Y", 0.2, 230.0, 500.0),
        ("eulerAngle_deg_Roll", 1e-4, 0.04, 0.5),
    ):
        sim05 = values_on_rows(runs["05"], column, rows)[window]

        def gap(result, column=column, sim05=sim05):
            return float(np.max(np.abs(result.columns[column][window] - sim05)))

        assert gap(emulation) < emulated_within, (column, gap(emulation))
        assert gap(own_ab2) > own_ab2_beyond, (column, gap(own_ab2))
        assert gap(ours) > ours_beyond, (column, gap(ours))


def test_sim_05_steps_the_13p4_offset_one_frame_after_20_s(nesc_dir):
    # sim_05's lateral deviation: -2000 ft from the first frame after 20 s (20.01 s), then a
    # running sum of the cross-track rate. Stepped at 20.00 s the emulated roll rate is 7.5 deg/s
    # off sim_05 at 20.1 s; stepped at 20.01 s, 3e-4. The roll-out 6.7 s later starts when
    # sim_05's does (bank angle within 1e-4 deg at 26.7 s).
    case = case_definition("13p4")
    flight = case_flight(case, nesc_dir)
    runs = load_references(case, nesc_dir, float(flight.params[2]))
    emulation = sim05_emulation(flight, 27.0)
    # The emulation steps at the first frame after the offset time: 10 ms earlier, at 20.00 s.
    inputs = dataclasses.replace(
        flight.inputs, offset_step_time_s=flight.inputs.offset_step_time_s - 0.01
    )
    early = sim05_emulation(flight_variant(flight, inputs=inputs), 20.5)
    roll_rate = "bodyAngularRateWrtEi_deg_s_Roll"
    mine, sim05 = _row(emulation, runs, "05", roll_rate, 20.1)
    assert abs(mine - sim05) < 1e-3
    assert abs(_row(early, runs, "05", roll_rate, 20.1)[0] - sim05) > 7.0
    for time_s in (26.7, 27.0):
        mine, sim05 = _row(emulation, runs, "05", "eulerAngle_deg_Roll", time_s)
        assert abs(mine - sim05) < 2e-4, (time_s, mine, sim05)


def test_sim_04_flies_the_13p3_roll_in_with_the_product_of_inertia_reversed(nesc_dir):
    case = case_definition("13p3")
    nominal = case_flight(case, nesc_dir)
    ixz = nominal.vehicle.inertia[3]
    reversed_ixz = flight_variant(nominal, vehicle=nominal.vehicle.with_inertia(ixz=-ixz))
    runs = load_references(case, nesc_dir, float(nominal.params[2]))
    ours, flipped = nominal.run(15.3), reversed_ixz.run(15.3)
    column = "bodyAngularRateWrtEi_deg_s_Yaw"
    for time_s in (15.1, 15.2):
        mine, sim04 = _row(ours, runs, "04", column, time_s)
        assert _row(flipped, runs, "04", column, time_s)[0] == pytest.approx(sim04, rel=1e-3)
        assert abs(mine - sim04) > 0.25 * abs(sim04)  # -6.55 against -9.24 deg/s at 15.1 s
        # sim_05 has the file's sign: within 5 % of ours (its 5 ms lead).
        assert _row(ours, runs, "05", column, time_s)[1] == pytest.approx(mine, rel=0.05)


@pytest.mark.parametrize("name", ["11", "12", "15", "16"])
def test_we_track_sim_05_ten_times_closer_than_sim_04_does(name, nesc_dir):
    # 15 and 16 from 1 s on: the first second is the autopilot's engagement, where sim_04 starts
    # from rest relative to the Earth and sim_05 (and we) from rest relative to the local axes.
    for column, (ours, sim04) in _distances(
        nesc_dir, name, 1.0 if name in ("15", "16") else 0.0
    ).items():
        assert ours <= 0.1 * sim04, (column, ours, sim04)


@pytest.mark.parametrize("name", ["13p1", "13p2", "13p3", "13p4"])
def test_autopilot_steps_stay_as_close_to_sim_05_as_sim_04_does(name, nesc_dir):
    for column, (ours, sim04) in _distances(nesc_dir, name).items():
        # Within 1.2x the tools' own disagreement (the closest calls: 13.1's pitch attitude at
        # 1.01x during the saturated pull-up, 13.4's roll at 1.17x in the bang-bang roll-in,
        # where sim_05 leads us by its half frame).
        assert ours <= 1.2 * sim04, (column, ours, sim04)


def test_north_pole_circle_holds_altitude_and_airspeed_like_sim_05(nesc_dir):
    result, comparison, runs = run_case("15", nesc_dir)
    verdicts = comparison.variables
    for column in ("altitudeMsl_ft", "latitude_deg", "airDensity_slug_ft3", "mach"):
        assert verdicts[column].passed, (column, verdicts[column].max_error)
        # These need no allowance.
        assert verdicts[column].max_error_without_allowance <= verdicts[column].allowed
    final_latitude = result.columns["latitude_deg"][-1]
    circle = 90.0 - 3 * 6076.12 / (60 * 6076.12)  # 3 nmi from the pole, the GNC's circle
    assert final_latitude == pytest.approx(circle, abs=2e-3)
    assert final_latitude == pytest.approx(runs["05"].columns["latitude_deg"][-1], abs=1e-7)
