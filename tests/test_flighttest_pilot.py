"""The scripted test pilot: exact segmented runs, schedules, inverse gradients, the loops."""

from __future__ import annotations

import math

import numpy as np
import pytest

from highalpha.fcs import layout as fcs_layout
from highalpha.fcs.f16_control_laws import (
    alpha_limiter_g,
    pedal_force_to_rudder_deg,
    roll_force_to_rate_deg_s,
    stick_force_to_g,
)
from highalpha.sim import f16, trim_level
from highalpha.sim import layout as sim_layout
from highalpha.sim.inputs import Doublet, InputTable, Pulse
from highalpha.sim.runner import run_kernel
from highalpha.synthetic import (
    PILOT_CHANNELS,
    PilotError,
    PilotGains,
    PilotTargets,
    Schedule,
    SegmentRunner,
    TestPilot,
    fly,
    matv_fcs,
)

DT = 0.01


@pytest.fixture(scope="module")
def vehicle():
    return f16(fcs=matv_fcs())


@pytest.fixture(scope="module")
def cruise(vehicle):
    return trim_level(vehicle, 20_000.0, 400.0)


def test_segments_continue_exactly_like_one_run(vehicle, cruise) -> None:
    # Reference: one uninterrupted kernel run with the same input rows.
    start = cruise.initial_condition(DT, vehicle)
    n = 300
    t = np.arange(n) * DT
    values = np.zeros((n, len(PILOT_CHANNELS)))
    values[:, 0] = 15.0 * np.sin(2.0 * t) + np.where(t > 1.0, 20.0, 0.0)  # pitch force
    values[:, 1] = 8.0 * np.sin(3.0 * t)  # roll force
    values[:, 3] = cruise.throttle + 0.1 * (t > 2.0)  # throttle
    rows = np.vstack([values, values[-1:]])
    table = InputTable.of(
        np.arange(n + 1) * DT,
        dict(zip(PILOT_CHANNELS, rows.T, strict=True)),
        sim_layout.INPUT_MODE_SET,
    )
    whole = run_kernel([vehicle], [start], [table], dt=DT, n_steps=n)
    runner = SegmentRunner(vehicle, start, DT)
    for first in range(0, n, 7):  # uneven segments, the last one shorter
        runner.advance(values[first : first + 7])
    history = runner.history()
    assert len(history) == n + 1
    np.testing.assert_array_equal(
        history.frame.iloc[:, : sim_layout.N_RECORD_CHANNELS].to_numpy()[:, 1:],
        whole.records[0][:, 1:],
    )
    np.testing.assert_allclose(history.time, np.arange(n + 1) * DT, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(runner.state, whole.final_state[0])
    components = history.frame[list(vehicle.component_keys)].to_numpy()
    np.testing.assert_array_equal(components, whole.components[0])


def test_schedule_interpolates_holds_and_reports_slope() -> None:
    schedule = Schedule.points((0.0, 10.0), (2.0, 20.0), (4.0, 20.0), (5.0, 15.0))
    assert schedule(1.0) == pytest.approx(15.0)
    assert schedule(-3.0) == 10.0 and schedule(9.0) == 15.0
    assert schedule.slope(1.0) == pytest.approx(5.0)
    assert schedule.slope(4.5) == pytest.approx(-5.0)
    assert schedule.slope(7.0) == 0.0
    assert Schedule.from_dict(schedule.to_dict()) == schedule
    assert Schedule.constant(3.0)(np.array([0.0, 100.0])).tolist() == [3.0, 3.0]
    with pytest.raises(PilotError, match="non-decreasing"):
        Schedule((0.0, 2.0, 1.0), (0.0, 0.0, 0.0))
    with pytest.raises(PilotError, match="as many values"):
        Schedule((0.0, 1.0), (0.0,))


def test_inverse_gradients_round_trip_through_the_fcs_functions(vehicle) -> None:
    pilot = TestPilot(vehicle)
    params = pilot.params
    for g in (-3.5, -0.4, 0.3, 1.0, 4.0, 7.5):
        assert stick_force_to_g(params, pilot.stick(g)) == pytest.approx(g, abs=1e-3)
    for rate in (-150.0, -20.0, 5.0, 60.0, 250.0):
        force = pilot.roll_stick(rate)
        assert roll_force_to_rate_deg_s(params, force) == pytest.approx(rate, abs=0.05)
    for rudder in (-25.0, -3.0, 2.0, 20.0):
        force = pilot.pedals(rudder)
        assert pedal_force_to_rudder_deg(params, force) == pytest.approx(rudder, abs=0.02)
    # inside the breakout the force ramps continuously to it (no jump across)
    small = [pilot.pedals(x) for x in np.linspace(-0.05, 0.05, 11)]
    assert np.all(np.diff(small) < 0) and abs(pilot.pedals(0.0)) == 0.0


def test_matv_fcs_makes_full_aft_stick_an_alpha_command() -> None:
    fcs = matv_fcs(alpha_command_above_deg=20.0, full_stick_alpha_deg=75.0)
    params = fcs.to_vector(DT)
    # At full aft stick (+8 g) the CAS balances when the limiter takes 8 g away: alpha = 75 deg
    # (at 1 g, no pitch rate).
    assert alpha_limiter_g(params, 75.0, 0.0) == pytest.approx(fcs.g_command_max)
    assert alpha_limiter_g(params, 20.0, 0.0) == 0.0
    assert params[fcs_layout.P_SPIN_ALPHA] > 90.0  # spin prevention off
    assert params[fcs_layout.P_TV_PITCH_PER_DH] == 1.0
    assert fcs.pitch_integrator_limit_deg >= 0.5 * 90.0 + 10.0  # can cancel the alpha feedback
    assert matv_fcs(aileron_rudder_interconnect=False).ari_max == 0.0
    with pytest.raises(PilotError):
        matv_fcs(alpha_command_above_deg=30.0, full_stick_alpha_deg=25.0)


def test_nozzle_yaw_gives_the_yawing_moment_asked_for(vehicle, cruise) -> None:
    pilot = TestPilot(vehicle)
    row = np.zeros(sim_layout.N_RECORD_CHANNELS)
    row[sim_layout.CHANNEL_INDEX["thrust"]] = 12_000.0
    row[sim_layout.CHANNEL_INDEX["qbar"]] = 30.0
    geometry = vehicle.aircraft.geometry
    arm = vehicle.cg_position_ft()[0] - vehicle.aircraft.nozzle.position_ft[0]
    for moment in (-0.05, 0.01, 0.08):
        angle = math.radians(pilot.nozzle_yaw_for(moment, row))
        # N = -T sin(dy) (x_nozzle - x_cg) ... written as a nose-left coefficient
        achieved = 12_000.0 * math.sin(angle) * arm / (30.0 * geometry.wing_area * geometry.span)
        assert achieved == pytest.approx(moment, rel=1e-12)


def test_holding_the_trim_keeps_the_aircraft_trimmed(vehicle, cruise) -> None:
    targets = PilotTargets(
        alpha=Schedule.constant(cruise.alpha_deg),
        beta=Schedule.constant(0.0),
        bank=Schedule.constant(0.0),
    )
    flown = fly(vehicle, cruise, targets, 5.0, dt=DT)
    frame = flown.frame
    assert flown.completed and len(frame) == 501
    assert np.max(np.abs(frame["alpha"] - cruise.alpha_deg)) < 0.05
    assert np.max(np.abs(frame["beta"])) < 0.05
    assert np.max(np.abs(frame["altitude"] - cruise.altitude_ft)) < 5.0
    # the corrections stay inside the stick's breakout (8 lb): no g is commanded
    assert np.max(np.abs(frame["pitch_force"])) < vehicle.fcs.stick_breakout_lb


def test_alpha_ramp_is_followed_and_test_inputs_are_smooth(vehicle, cruise) -> None:
    alpha0 = cruise.alpha_deg
    targets = PilotTargets(
        alpha=Schedule.points((0.0, alpha0), (1.0, alpha0), (6.0, alpha0 + 6.0)),
        beta=Schedule.constant(0.0),
        bank=Schedule.constant(0.0),
        open_loop=(Pulse("roll_force", 7.0, width=1.0, amplitude=20.0),),
        hands_off={"roll": ((7.0, 9.0),)},
    )
    flown = fly(vehicle, cruise, targets, 10.0, dt=DT)
    frame = flown.frame
    time = frame["time"].to_numpy()
    late = (time > 4.0) & (time < 7.0)
    ramp = alpha0 + 6.0 * np.clip((time[late] - 1.0) / 5.0, 0.0, 1.0)
    assert np.max(np.abs(frame["alpha"][late] - ramp)) < 1.0
    assert np.max(np.abs(frame["alpha"][(time > 6.5) & (time < 7.0)] - (alpha0 + 6.0))) < 1.0
    # the roll pulse went through the pilot's second-order lag: continuous, zero initial rate
    force = frame["roll_force"].to_numpy()
    onset = np.searchsorted(time, 7.0)
    steps = np.abs(np.diff(force))
    # a 20 lb step shows as at most 1.5 lb per 0.01 s step (a second-order lag of 0.1 s
    # peaks at 20 / 0.05 * exp(-1) * 0.01 = 1.47 lb), and starts slower than it peaks
    assert np.max(steps) < 1.5
    assert steps[onset] < steps[onset + 3]
    assert force[np.searchsorted(time, 7.9)] > 15.0
    assert frame["p"].max() > 0.1  # it rolled
    log = flown.pilot_log
    assert len(log) == 200 and log["time"].iloc[1] == pytest.approx(0.05)
    inputs = flown.inputs()
    assert list(inputs.columns[:7]) == ["time", *PILOT_CHANNELS]
    assert {"dh", "da", "dr", "nozzle_pitch", "nozzle_yaw", "speed_brake"} <= set(inputs.columns)


def test_bad_targets_and_gains_are_named() -> None:
    with pytest.raises(PilotError, match="open-loop input on 'dh'"):
        PilotTargets(open_loop=(Doublet("dh", 1.0, width=1.0, amplitude=1.0),))
    with pytest.raises(PilotError, match="hands-off axis 'nose'"):
        PilotTargets(hands_off={"nose": ((0.0, 1.0),)})
    with pytest.raises(PilotError, match="rate_hz"):
        PilotGains(rate_hz=0.0)
    with pytest.raises(PilotError, match="finite"):
        PilotGains(kp_alpha=math.nan)


def test_roll_rate_loop_trims_a_steady_roll_and_stops_winding_at_full_aileron(
    vehicle, cruise
) -> None:
    """With the pilot's own roll-rate loop a steady roll rate p (wings-level target, no other
    motion) asks for a rate demand ``-kp p - ki int(p)``, which grows until the aileron
    the CAS makes of it (``-K (demand - p)``, K = 0.2 deg per deg/s below 400 psf) is full."""
    kp, ki = 2.0, 0.5
    gains = PilotGains(kp_roll_rate=kp, ki_roll_rate_per_s=ki, max_roll_force_lb=500.0)
    pilot = TestPilot(vehicle, gains)
    row = SegmentRunner(vehicle, cruise.initial_condition(DT, vehicle), DT).current.copy()
    p_deg = 10.0
    row[sim_layout.CHANNEL_INDEX["p"]] = math.radians(p_deg)
    row[sim_layout.CHANNEL_INDEX["q"]] = row[sim_layout.CHANNEL_INDEX["r"]] = 0.0
    row[sim_layout.CHANNEL_INDEX["phi"]] = 0.0
    targets = PilotTargets(bank=Schedule.constant(0.0))
    trim = {"g": 0.0, "roll_rate": 0.0, "throttle": cruise.throttle, "cn_offset": 0.0}
    previous = {name: 0.0 for name in PILOT_CHANNELS}
    params = vehicle.fcs_vector(1.0 / 100.0)
    assert row[sim_layout.CHANNEL_INDEX["qbar"]] < 400.0
    period = 1.0 / gains.rate_hz
    demands = []
    for _ in range(400):
        previous = pilot.commands(0.0, row, targets, trim, previous)
        demands.append(roll_force_to_rate_deg_s(params, previous["roll_force"]))
    demands = np.array(demands)
    # first call: the integral is still zero
    # (the inverse stick gradient is tabulated: within 0.1 deg/s)
    assert demands[0] == pytest.approx(-kp * p_deg, abs=0.1)
    # then it winds by -p per period
    assert demands[10] == pytest.approx(-kp * p_deg - ki * 10 * period * p_deg, abs=0.1)
    # until the aileron is at its limit, where it stops
    aileron = -0.2 * (demands - p_deg)
    limit = params[fcs_layout.P_DA_CMD_MAX]
    step = ki * period * p_deg * 0.2 + 0.02  # one winding step, plus the inverse's error
    assert aileron.max() == pytest.approx(limit, abs=step)
    assert np.all(aileron <= limit + step)
    assert demands[-1] == demands[-50]
