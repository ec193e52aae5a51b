"""F-16 control laws (TP-1538 App. A) against the report's figures and the source formulas."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy import signal

from highalpha.fcs import F16ControlSystem, F16FcsParameters
from highalpha.fcs import layout as fcs_layout
from highalpha.fcs.f16_control_laws import (
    alpha_limiter_g,
    ari_gain,
    pedal_force_to_rudder_deg,
    pitch_gain,
    roll_force_to_rate_deg_s,
    roll_gain,
    rudder_fade,
    stick_force_to_g,
)

DT = 1.0 / 120.0
FCS = F16ControlSystem(dt=DT)
P = FCS.vector
PS_SEA_LEVEL = 2116.22  # psf


def sensors(
    alpha=5.0, p_deg=0.0, q_deg=0.0, r_deg=0.0, nz=1.0, ny=0.0, qbar=250.0, ps=PS_SEA_LEVEL
):
    v = np.zeros(fcs_layout.N_SENSORS)
    v[fcs_layout.SN_ALPHA_DEG] = alpha
    v[fcs_layout.SN_P_RAD_S] = math.radians(p_deg)
    v[fcs_layout.SN_Q_RAD_S] = math.radians(q_deg)
    v[fcs_layout.SN_R_RAD_S] = math.radians(r_deg)
    v[fcs_layout.SN_NZ_G] = nz
    v[fcs_layout.SN_NY_G] = ny
    v[fcs_layout.SN_QBAR_PSF] = qbar
    v[fcs_layout.SN_PS_PSF] = ps
    return v


def pilot(**values):
    v = np.zeros(fcs_layout.N_PILOT_INPUTS)
    for name, value in values.items():
        v[fcs_layout.pilot_input_indices()[name]] = value
    return v


def settle(sensor_row, pilot_row=None, seconds=8.0, fcs=FCS):
    """Outputs after holding constant inputs (open loop) from a zero state."""
    pilot_row = pilot() if pilot_row is None else pilot_row
    n = round(seconds / fcs.dt)
    _, out = fcs.run(np.zeros(fcs_layout.N_STATES), pilot_row, np.tile(sensor_row, (n, 1)))
    return out[-1], out


# --------------------------------------------------------------------------- LEF
@pytest.mark.parametrize(
    ("alpha", "qbar", "ps"),
    [
        (0.0, 0.0, PS_SEA_LEVEL),
        (8.0, 300.0, PS_SEA_LEVEL),
        (15.0, 150.0, 1000.0),
        (4.0, 900.0, 2116.2),
    ],
)
def test_lef_steady_state_is_the_tp1538_formula(alpha, qbar, ps):
    out, _ = settle(sensors(alpha=alpha, qbar=qbar, ps=ps), seconds=5.0)
    formula = 1.38 * alpha - 9.05 * qbar / ps + 1.45
    assert out[fcs_layout.O_LEF_SCHEDULE_DEG] == pytest.approx(formula, abs=1e-9)
    assert out[fcs_layout.O_DLEF_CMD_DEG] == pytest.approx(min(max(formula, 0.0), 25.0), abs=1e-9)
    assert out[fcs_layout.O_DLEF_DEG] == pytest.approx(min(max(formula, 0.0), 25.0), abs=1e-6)


def test_lef_limits_at_high_alpha_and_high_qbar_over_ps():
    high, _ = settle(sensors(alpha=30.0, qbar=100.0), seconds=5.0)
    assert high[fcs_layout.O_DLEF_DEG] == pytest.approx(
        25.0, abs=1e-6
    )  # 1.38*30 + ... = 42.4 -> 25
    low, _ = settle(sensors(alpha=0.0, qbar=1500.0, ps=1000.0), seconds=5.0)
    assert low[fcs_layout.O_LEF_SCHEDULE_DEG] < 0.0 and low[fcs_layout.O_DLEF_DEG] == 0.0


def test_lef_dynamic_schedule_equals_scipy_lead_filter():
    """The schedule's alpha path is 1.38 (2s+7.25)/(s+7.25): compare with scipy's lfilter."""
    n = 300
    alpha = np.where(np.arange(n) * DT < 0.5, 2.0, 12.0) + np.sin(np.arange(n) * DT * 3.0)
    rows = np.tile(sensors(qbar=200.0), (n, 1))
    rows[:, fcs_layout.SN_ALPHA_DEG] = alpha
    _, out = FCS.run(np.zeros(fcs_layout.N_STATES), pilot(), rows)
    w0 = 7.25
    fs = w0 / (2.0 * math.tan(0.5 * w0 * DT))
    b, a = signal.bilinear([2.0, 7.25], [1.0, 7.25], fs=fs)
    expected = 1.38 * signal.lfilter(b, a, alpha) - 9.05 * 200.0 / PS_SEA_LEVEL + 1.45
    np.testing.assert_allclose(out[:, fcs_layout.O_LEF_SCHEDULE_DEG], expected, atol=1e-10)
    # a fast alpha rise leads the flap by up to twice the static gain (lead filter HF gain 2)
    assert (
        out[61, fcs_layout.O_LEF_SCHEDULE_DEG] - out[59, fcs_layout.O_LEF_SCHEDULE_DEG]
        > 1.38 * 10.0 * 1.5
    )


# --------------------------------------------------------------------------- pitch
@pytest.mark.parametrize(
    ("force", "g"),
    [
        (0.0, 0.0),
        (8.0, 0.0),
        (-8.0, 0.0),
        (20.5, 0.016 * 12.5),
        (33.0, 0.4),
        (60.0, 0.4 + 0.067 * 27.0),
        (-33.0, -0.8),
        (-80.0, -0.8 - 0.0681 * 47.0),  # = -4.0007: the push side reaches -4 g at 80 lb
    ],
)
def test_stick_force_breakpoints(force, g):
    assert stick_force_to_g(P, force) == pytest.approx(g, abs=1e-12)


def test_g_command_limits_and_prefilter():
    out, hist = settle(sensors(), pilot(pitch_force_lb=180.0), seconds=7.0)
    assert out[fcs_layout.O_G_COMMAND] == pytest.approx(
        8.0, abs=1e-9
    )  # 0.4 + 0.067*147 = 10.25 -> +8
    out, _ = settle(sensors(), pilot(pitch_force_lb=-120.0), seconds=7.0)
    assert out[fcs_layout.O_G_COMMAND] == pytest.approx(-4.0, abs=1e-9)
    # 4/(s+4) prefilter: 63 % of the step after 0.25 s (half a sample of Tustin lead)
    g = hist[:, fcs_layout.O_G_COMMAND] / 8.0
    assert g[29] == pytest.approx(1.0 - math.exp(-4.0 * 29.5 * DT), abs=1e-3)


def test_pitch_gain_schedule_follows_the_kn_per_m2_formula():
    for qbar_psf in (50.0, 150.0, 200.0, 400.0, 898.0, 1200.0, 2500.0, 4000.0):
        q = qbar_psf * 0.047880259  # kN/m^2
        if q < 9.576:
            k = 1.0
        elif q <= 43.0:
            k = -0.018 * q + 1.1719
        else:
            k = -0.003 * q + 0.5277
        k = min(max(k, 0.05), 1.0)
        # the table is a continuous version of [DEMO]'s formula, whose pieces step by 5e-4 at
        # 200 psf and 8e-4 at 898 psf; the two agree to 1e-3
        assert pitch_gain(P, qbar_psf) == pytest.approx(k, abs=1e-3)


@pytest.mark.parametrize(
    ("alpha_low", "alpha_high", "slope"),
    [(5.0, 14.0, 0.0), (15.5, 20.0, 0.322), (21.0, 28.0, 1.322)],
)
def test_alpha_limiter_gradient_in_each_band(alpha_low, alpha_high, slope):
    """TP-1538: the commanded-g limit falls 0.322 g/deg from 15 to 20.4 deg, 1.322 g/deg above."""
    cut = alpha_limiter_g(P, alpha_high, 0.0) - alpha_limiter_g(P, alpha_low, 0.0)
    assert cut / (alpha_high - alpha_low) == pytest.approx(slope, abs=1e-12)
    # the same through the whole FCS at steady alpha (alpha_f = alpha, q_w = 0)
    g_low = settle(sensors(alpha=alpha_low), seconds=3.0)[0][fcs_layout.O_ALPHA_LIMITER_G]
    g_high = settle(sensors(alpha=alpha_high), seconds=3.0)[0][fcs_layout.O_ALPHA_LIMITER_G]
    assert (g_high - g_low) / (alpha_high - alpha_low) == pytest.approx(slope, abs=1e-6)


def test_one_g_alpha_limit_is_about_25_deg():
    """Full aft stick (+8 g) at nz = 1: the pitch error changes sign at the limiter equilibrium."""
    alpha_star = (8.0 + 0.322 * 15.0 + (1.322 - 0.322) * 20.4) / 1.322
    assert alpha_star == pytest.approx(25.136, abs=1e-3)
    full_aft = pilot(pitch_force_lb=180.0)
    below = settle(sensors(alpha=alpha_star - 0.05), full_aft, seconds=4.0)[0]
    above = settle(sensors(alpha=alpha_star + 0.05), full_aft, seconds=4.0)[0]
    assert below[fcs_layout.O_PITCH_ERROR_G] == pytest.approx(1.322 * 0.05, abs=1e-6)
    assert above[fcs_layout.O_PITCH_ERROR_G] == pytest.approx(-1.322 * 0.05, abs=1e-6)


def test_limiter_pitch_rate_lead_and_washout():
    """A steady q washes out (no limiter lead in steady state); a q step leads alpha by 0.7 K q."""
    steady = settle(sensors(alpha=18.0, q_deg=10.0), seconds=12.0)[0]
    assert steady[fcs_layout.O_ALPHA_LIMITER_G] == pytest.approx(0.322 * 3.0, abs=1e-4)
    state = FCS.initial_state(sensors(alpha=18.0), np.zeros(fcs_layout.N_ACTUATORS), strict=False)
    _, out = FCS.step(state, None, sensors(alpha=18.0, q_deg=10.0))
    k = pitch_gain(P, 250.0)
    base = fcs_layout.P_FILTER_BASE + fcs_layout.F_Q_WASHOUT * fcs_layout.FILTER_PARAMETER_STRIDE
    q_w = P[base + fcs_layout.FP_B0] * 10.0  # first washout sample
    lead = 0.7 * k * q_w  # 6.7 deg: both limiter breakpoints are passed
    assert 18.0 + lead > 20.4
    expected = 0.322 * (18.0 + lead - 15.0) + (1.322 - 0.322) * (18.0 + lead - 20.4)
    assert out["alpha_limiter_g"] == pytest.approx(expected, abs=1e-9)


def test_alpha_feedback_saturates_at_30_deg():
    out = settle(sensors(alpha=45.0), seconds=3.0)[0]
    assert out[fcs_layout.O_ALPHA_FILTERED_DEG] == pytest.approx(30.0, abs=1e-9)


# --------------------------------------------------------------------------- roll
@pytest.mark.parametrize(
    ("force", "rate"),
    [
        (2.9, 0.0),
        (3.0, 0.0),
        (14.0, 10.0),
        (25.0, 20.0),
        (46.0, 80.0),
        (75.0, 300.0),
        (-25.0, -20.0),
    ],
)
def test_roll_gradient_breakpoints(force, rate):
    # [DEMO]'s slopes 0.9091, 2.857, 7.586 (deg/s)/lb
    assert roll_force_to_rate_deg_s(P, force) == pytest.approx(rate, abs=1e-9)


def test_roll_gradient_slopes_match_the_transcription():
    for f0, f1, slope in ((5.0, 20.0, 0.9091), (30.0, 40.0, 2.8571), (50.0, 70.0, 7.5862)):
        got = (roll_force_to_rate_deg_s(P, f1) - roll_force_to_rate_deg_s(P, f0)) / (f1 - f0)
        assert got == pytest.approx(slope, abs=1e-4)


def test_roll_rate_command_limited_to_308_deg_s():
    out = settle(sensors(), pilot(roll_force_lb=90.0), seconds=3.0)[0]
    assert out[fcs_layout.O_ROLL_RATE_CMD_DEG_S] == pytest.approx(308.0, abs=1e-6)
    out = settle(sensors(), pilot(roll_force_lb=60.0), seconds=3.0)[0]
    assert out[fcs_layout.O_ROLL_RATE_CMD_DEG_S] == pytest.approx(80.0 + 7.5862069 * 14.0, abs=1e-5)


def test_roll_cas_aileron_and_differential_tail_ratio():
    """da = -K (p_cmd - p) with K = 0.2 below 400 psf; dd = da/4 (TP-1538 4:1)."""
    out = settle(sensors(qbar=250.0, p_deg=10.0), pilot(roll_force_lb=14.0), seconds=3.0)[0]
    assert out[fcs_layout.O_DA_CMD_DEG] == pytest.approx(-0.2 * (10.0 - 10.0), abs=1e-6)
    out = settle(sensors(qbar=250.0, p_deg=0.0), pilot(roll_force_lb=25.0), seconds=3.0)[0]
    assert out[fcs_layout.O_DA_CMD_DEG] == pytest.approx(-0.2 * 20.0, abs=1e-6)
    assert out[fcs_layout.O_DD_CMD_DEG] == pytest.approx(-0.2 * 20.0 / 4.0, abs=1e-6)
    big = settle(sensors(), pilot(roll_force_lb=75.0), seconds=3.0)[0]
    assert big[fcs_layout.O_DA_CMD_DEG] == pytest.approx(-21.5, abs=1e-9)
    assert big[fcs_layout.O_DD_CMD_DEG] == pytest.approx(-5.375, abs=1e-9)


def test_roll_gain_schedule():
    assert roll_gain(P, 100.0) == 0.2 and roll_gain(P, 400.0) == 0.2
    assert roll_gain(P, 450.0) == pytest.approx(0.15)
    assert roll_gain(P, 500.0) == 0.1 and roll_gain(P, 2000.0) == 0.1


# --------------------------------------------------------------------------- yaw
def test_pedal_gradient_and_limits():
    assert pedal_force_to_rudder_deg(P, 44.0) == 0.0
    assert pedal_force_to_rudder_deg(P, 100.0) == pytest.approx(-0.0739 * 56.0)
    assert pedal_force_to_rudder_deg(P, 450.0) == pytest.approx(-30.0, abs=0.01)
    assert pedal_force_to_rudder_deg(P, -600.0) == 30.0


@pytest.mark.parametrize(
    ("alpha", "gain"),
    [(-3.0, 0.0), (0.0, 0.0), (5.0, 0.375), (10.0, 0.75), (19.0, 1.425), (25.0, 1.5)],
)
def test_ari_gain_versus_alpha(alpha, gain):
    """ARI slope 0.075/deg (TP-1538), limited 0..1.5; measured as dr_cmd/da_cmd at steady state."""
    assert ari_gain(P, alpha) == pytest.approx(gain, abs=1e-12)
    out = settle(sensors(alpha=alpha), pilot(roll_force_lb=25.0), seconds=4.0)[0]
    assert out[fcs_layout.O_DA_CMD_DEG] == pytest.approx(-4.0, abs=1e-6)
    assert out[fcs_layout.O_DR_CMD_DEG] / out[fcs_layout.O_DA_CMD_DEG] == pytest.approx(
        gain, abs=1e-6
    )


@pytest.mark.parametrize(
    ("alpha", "fade"),
    [(10.0, 1.0), (20.0, 1.0), (22.5, 0.75), (25.0, 0.5), (27.5, 0.25), (28.9, 0.11)],
)
def test_pilot_rudder_faded_between_alpha_20_and_30(alpha, fade):
    assert rudder_fade(P, alpha) == pytest.approx(fade, abs=1e-12)
    out = settle(sensors(alpha=alpha), pilot(pedal_force_lb=200.0), seconds=6.0)[0]
    assert out[fcs_layout.O_DR_CMD_DEG] == pytest.approx(fade * -0.0739 * 156.0, abs=1e-6)


def test_yaw_sas_washes_out_steady_yaw_rate_and_damps_changes():
    steady = settle(sensors(alpha=2.0, r_deg=5.0), seconds=15.0)[0]
    assert steady[fcs_layout.O_DR_CMD_DEG] == pytest.approx(0.0, abs=1e-4)
    state = FCS.initial_state(sensors(alpha=2.0), np.zeros(fcs_layout.N_ACTUATORS), strict=False)
    _, out = FCS.step(state, None, sensors(alpha=2.0, r_deg=5.0))
    assert out["dr_cmd_deg"] > 0.0  # nose-right rate -> trailing edge left: damping


def test_stability_axis_yaw_rate_cancels_rolling_about_velocity_vector():
    """Rolling about the velocity vector (r = p tan(alpha) ~ p alpha) gives no yaw SAS signal."""
    alpha = 10.0
    p = 30.0
    r = p * math.radians(alpha)
    state = FCS.initial_state(sensors(alpha=alpha), np.zeros(fcs_layout.N_ACTUATORS), strict=False)
    _, out = FCS.step(state, None, sensors(alpha=alpha, p_deg=p, r_deg=r))
    ari = ari_gain(P, alpha) * out["da_cmd_deg"]
    assert out["dr_cmd_deg"] - ari == pytest.approx(0.0, abs=1e-9)


def test_lateral_acceleration_feedback_sign_reduces_sideslip():
    """beta > 0 gives ny < 0; the SAS then commands dr < 0 (nose right), towards less beta."""
    out = settle(sensors(alpha=2.0, ny=-0.1), seconds=3.0)[0]
    assert out[fcs_layout.O_DR_CMD_DEG] == pytest.approx(0.5 * 19.32 * -0.1, abs=1e-9)


# --------------------------------------------------------------------------- spin prevention
def test_spin_prevention_switches_at_alpha_29():
    r = 10.0
    below = settle(sensors(alpha=28.9, r_deg=r, p_deg=5.0), pilot(roll_force_lb=25.0), 4.0)[0]
    above = settle(sensors(alpha=29.1, r_deg=r, p_deg=5.0), pilot(roll_force_lb=25.0), 4.0)[0]
    assert below[fcs_layout.O_SPIN_MODE] == 0.0 and above[fcs_layout.O_SPIN_MODE] == 1.0
    # below: roll CAS tracks the stick (p_cmd 20 deg/s, p 5 deg/s)
    assert below[fcs_layout.O_DA_CMD_DEG] == pytest.approx(-0.2 * (20.0 - 5.0), abs=1e-6)
    # above: roll CAS disengaged, roll surfaces and rudder against the yaw rate
    assert above[fcs_layout.O_ROLL_RATE_CMD_DEG_S] == 0.0
    assert above[fcs_layout.O_DA_CMD_DEG] == pytest.approx(-0.75 * r, abs=1e-9)
    assert above[fcs_layout.O_DD_CMD_DEG] == pytest.approx(-0.75 * r / 4.0, abs=1e-9)
    assert above[fcs_layout.O_DR_CMD_DEG] == pytest.approx(
        0.75 * r, abs=1e-9
    )  # TP-1538: 0.75 deg/(deg/s)


def test_spin_mode_uses_filtered_alpha():
    n = 3
    rows = np.tile(sensors(alpha=40.0, r_deg=10.0), (n, 1))
    state = FCS.initial_state(sensors(alpha=20.0), np.zeros(fcs_layout.N_ACTUATORS), strict=False)
    _, out = FCS.run(state, pilot(), rows)
    assert (
        out[0, fcs_layout.O_SPIN_MODE] == 0.0
    )  # 10/(s+10) has not reached 29 deg after one sample


def test_opened_limits_remove_limiter_and_spin_mode():
    opened = F16ControlSystem(F16FcsParameters().with_opened_limits(), dt=DT)
    out = settle(sensors(alpha=45.0, r_deg=10.0), pilot(pitch_force_lb=180.0), 4.0, opened)[0]
    assert out[fcs_layout.O_ALPHA_LIMITER_G] == 0.0 and out[fcs_layout.O_SPIN_MODE] == 0.0
    assert out[fcs_layout.O_ALPHA_FILTERED_DEG] == pytest.approx(45.0, abs=1e-9)
    assert out[fcs_layout.O_RUDDER_FADE] == 1.0


# --------------------------------------------------------------------------- switches
DIRECT = dict(
    dh_direct_deg=-3.0,
    da_direct_deg=4.0,
    dd_direct_deg=1.0,
    dr_direct_deg=-5.0,
    dlef_direct_deg=7.0,
    speed_brake_deg=30.0,
    nozzle_pitch_deg=2.0,
    nozzle_yaw_deg=-1.0,
    throttle=0.7,
)
DIRECT_BY_OUTPUT = {
    fcs_layout.O_DH_CMD_DEG: -3.0,
    fcs_layout.O_DA_CMD_DEG: 4.0,
    fcs_layout.O_DD_CMD_DEG: 1.0,
    fcs_layout.O_DR_CMD_DEG: -5.0,
    fcs_layout.O_DLEF_CMD_DEG: 7.0,
}


def _with(**switches):
    return F16ControlSystem(replace(F16FcsParameters(), **switches), dt=DT)


@pytest.mark.parametrize(
    ("switch", "channel_outputs"),
    [
        ("fcs_on", list(DIRECT_BY_OUTPUT)),
        ("pitch_on", [fcs_layout.O_DH_CMD_DEG]),
        ("roll_on", [fcs_layout.O_DA_CMD_DEG, fcs_layout.O_DD_CMD_DEG]),
        ("yaw_on", [fcs_layout.O_DR_CMD_DEG]),
        ("lef_on", [fcs_layout.O_DLEF_CMD_DEG]),
    ],
)
def test_switched_off_channels_pass_direct_commands_to_the_actuators(switch, channel_outputs):
    fcs = _with(**{switch: False})
    # the laws would command something else here: stick inputs, rates, high alpha
    row = sensors(alpha=12.0, p_deg=20.0, q_deg=5.0, r_deg=-8.0, nz=2.0, ny=0.05)
    pilot_row = pilot(pitch_force_lb=40.0, roll_force_lb=-30.0, pedal_force_lb=150.0, **DIRECT)
    out, hist = settle(row, pilot_row, 3.0, fcs)
    reference, _ = settle(row, pilot_row, 3.0)
    for index in DIRECT_BY_OUTPUT:
        if index in channel_outputs:
            np.testing.assert_allclose(hist[:, index], DIRECT_BY_OUTPUT[index], atol=0.0)
            # the actuator follows the direct command: position equals it after settling
            position = out[index - fcs_layout.O_COMMAND_BASE]
            assert position == pytest.approx(DIRECT_BY_OUTPUT[index], abs=1e-6)
        else:
            assert out[index] != pytest.approx(DIRECT_BY_OUTPUT[index], abs=1e-3)
            if (
                switch != "roll_on" or index != fcs_layout.O_DR_CMD_DEG
            ):  # the ARI sees the direct aileron
                assert out[index] == pytest.approx(reference[index], abs=1e-9)
    assert out[fcs_layout.O_DSB_DEG] == pytest.approx(30.0) and out[fcs_layout.O_THROTTLE] == 0.7
    assert out[fcs_layout.O_NOZZLE_PITCH_DEG] == pytest.approx(2.0, abs=1e-9)
    assert out[fcs_layout.O_NOZZLE_YAW_DEG] == pytest.approx(-1.0, abs=1e-9)


def test_pitch_channel_switch_back_on_is_bumpless():
    """Off, the integrator tracks the direct stabilator; on again, the command starts there."""
    off = _with(pitch_on=False)
    row = sensors(alpha=6.0)
    state = off.initial_state(row, {"dh": -3.0}, pilot={"dh_direct_deg": -3.0})
    for _ in range(240):
        state, out = off.step(state, {"dh_direct_deg": -3.0}, row)
    state, out = FCS.step(state, None, row)
    assert out["dh_cmd_deg"] == pytest.approx(-3.0, abs=1e-6)


def test_thrust_vectoring_blend_and_radial_limit():
    fcs = F16ControlSystem(replace(F16FcsParameters(), tv_pitch_per_dh=1.0), dt=DT)
    pilot_row = pilot(nozzle_pitch_deg=15.0, nozzle_yaw_deg=15.0)
    out = settle(sensors(), pilot_row, 2.0, _with(fcs_on=False))[0]
    magnitude = math.hypot(
        out[fcs_layout.O_NOZZLE_PITCH_CMD_DEG], out[fcs_layout.O_NOZZLE_YAW_CMD_DEG]
    )
    assert magnitude == pytest.approx(17.0, abs=1e-12)  # AVEN-like 17 deg in any direction
    assert out[fcs_layout.O_NOZZLE_PITCH_CMD_DEG] == pytest.approx(17.0 / math.sqrt(2.0), abs=1e-12)
    assert out[fcs_layout.O_NOZZLE_PITCH_DEG] == pytest.approx(17.0 / math.sqrt(2.0), abs=1e-9)
    # blend: nozzle pitch follows the stabilator command one to one
    state = fcs.initial_state(sensors(), {"dh": -2.0})
    _, step = fcs.step(state, None, sensors())
    assert step["nozzle_pitch_cmd_deg"] == pytest.approx(step["dh_cmd_deg"], abs=1e-12)
