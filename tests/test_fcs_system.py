"""F16ControlSystem: trimmed start without transient, layouts, validation, run vs step."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from highalpha.fcs import (
    F16ControlSystem,
    F16FcsParameters,
    FcsInputError,
    FcsParameterError,
    FcsTrimError,
    FilterSpec,
)
from highalpha.fcs import layout as fcs_layout

DT = 1.0 / 120.0
FCS = F16ControlSystem(dt=DT)


def trim_sensors(**overrides):
    values = {
        "alpha_deg": 4.0,
        "beta_deg": 0.0,
        "p_rad_s": 0.0,
        "q_rad_s": 0.0,
        "r_rad_s": 0.0,
        "nz_g": 1.0,
        "ny_g": 0.0,
        "qbar_psf": 300.0,
        "ps_psf": 1455.6,
        "mach": 0.45,
        "vt_fps": 480.0,
    }
    values.update(overrides)
    return values


def sensor_row(sensors):
    row = np.zeros(fcs_layout.N_SENSORS)
    for name, value in sensors.items():
        row[fcs_layout.sensor_indices()[name]] = value
    return row


CASES = {
    "level": (trim_sensors(), {"dh": -2.1}),
    "in the limiter band": (trim_sensors(alpha_deg=18.5, qbar_psf=90.0), {"dh": -6.0}),
    "steady turn": (
        trim_sensors(alpha_deg=9.0, nz_g=2.5, q_rad_s=0.08, r_rad_s=0.05, p_rad_s=0.01),
        {"dh": -7.5, "da": 0.6, "dd": 0.15, "dr": -1.2},
    ),
    "sideslip": (
        trim_sensors(alpha_deg=6.0, ny_g=-0.04),
        {"dh": -3.0, "da": -1.0, "dr": 4.0},
    ),  # dd from da
    "spin mode": (trim_sensors(alpha_deg=31.0, qbar_psf=40.0, nz_g=1.0), {"dh": -8.0}),
}


@pytest.mark.parametrize("case", list(CASES))
def test_trimmed_start_holds_without_transient(case):
    sensors, surfaces = CASES[case]
    params = F16FcsParameters()
    if case == "spin mode":  # the 1-g limiter equilibrium is 25 deg: open it to trim at 31 deg
        params = replace(params, limiter_alpha1_deg=40.0, limiter_alpha2_deg=40.0)
    fcs = F16ControlSystem(params, dt=DT)
    state = fcs.initial_state(sensors, surfaces)
    _, out = fcs.run(
        state, np.zeros(fcs_layout.N_PILOT_INPUTS), np.tile(sensor_row(sensors), (600, 1))
    )
    expected = np.zeros(fcs_layout.N_ACTUATORS)
    for name, value in surfaces.items():
        expected[fcs_layout.ACTUATOR_NAMES.index(name)] = value
    expected[fcs_layout.A_DLEF] = fcs.lef_schedule_deg(
        sensors["alpha_deg"], sensors["qbar_psf"], sensors["ps_psf"]
    )
    if "dd" not in surfaces:
        expected[fcs_layout.A_DD] = 0.25 * expected[fcs_layout.A_DA]
    if case != "spin mode":
        np.testing.assert_allclose(out[:, : fcs_layout.N_ACTUATORS] - expected, 0.0, atol=1e-9)
    else:  # da is driven by the yaw rate above 29 deg: only pitch, rudder and LEF are trimmable
        for index in (fcs_layout.A_DH, fcs_layout.A_DR, fcs_layout.A_DLEF):
            np.testing.assert_allclose(out[:, index], expected[index], atol=1e-9)
        assert out[0, fcs_layout.O_SPIN_MODE] == 1.0
    assert np.max(np.abs(np.diff(out[:, fcs_layout.O_PITCH_INTEGRATOR_DEG]))) < 1e-12
    np.testing.assert_allclose(out[:, fcs_layout.O_PITCH_ERROR_G], 0.0, atol=1e-12)


def test_trim_in_limiter_band_uses_a_g_trim():
    sensors, surfaces = CASES["in the limiter band"]
    state = FCS.initial_state(sensors, surfaces)
    assert state[fcs_layout.S_TRIM_PITCH_G] == pytest.approx(0.322 * 3.5, abs=1e-12)
    sensors, surfaces = CASES["level"]
    state = FCS.initial_state(sensors, surfaces)
    assert state[fcs_layout.S_TRIM_PITCH_G] == 0.0
    # the integrator holds the stabilator against the alpha feedback: I = 0.5 alpha - dh
    assert state[fcs_layout.S_PITCH_INTEGRATOR] == pytest.approx(0.5 * 4.0 + 2.1, abs=1e-12)


def test_trim_beyond_the_alpha_limit_is_refused():
    with pytest.raises(FcsTrimError, match="g-command limits"):
        FCS.initial_state(trim_sensors(alpha_deg=28.0), {"dh": -10.0})
    with pytest.raises(FcsTrimError, match="integrator"):
        FCS.initial_state(trim_sensors(), {"dh": -24.0})  # needs I = 0.5*4 + 24 = 26 > 25
    state = FCS.initial_state(trim_sensors(alpha_deg=28.0), {"dh": -10.0}, strict=False)
    assert state[fcs_layout.S_TRIM_PITCH_G] == pytest.approx(8.0)


def test_lef_and_differential_tail_trims_must_match_the_laws():
    with pytest.raises(FcsTrimError, match="LEF schedule"):
        FCS.initial_state(trim_sensors(), {"dh": -2.0, "dlef": 0.0})
    with pytest.raises(FcsTrimError, match="differential tail"):
        FCS.initial_state(trim_sensors(), {"dh": -2.0, "da": 2.0, "dd": 0.0})
    state = FCS.initial_state(trim_sensors(), {"dh": -2.0, "da": 2.0})  # dd defaults to da/4
    assert state[fcs_layout.S_ACTUATOR_BASE + fcs_layout.A_DD] == pytest.approx(0.5)


def test_run_equals_repeated_steps():
    sensors = trim_sensors(alpha_deg=7.0, q_rad_s=0.05)
    state = FCS.initial_state(trim_sensors(alpha_deg=7.0), {"dh": -3.0})
    rng = np.random.default_rng(11)
    pilot_rows = np.zeros((50, fcs_layout.N_PILOT_INPUTS))
    pilot_rows[:, fcs_layout.I_PITCH_FORCE_LB] = rng.uniform(-40, 60, 50)
    pilot_rows[:, fcs_layout.I_ROLL_FORCE_LB] = rng.uniform(-50, 50, 50)
    final, out = FCS.run(state, pilot_rows, sensor_row(sensors))
    stepped = state.copy()
    for k in range(50):
        stepped, named = FCS.step(stepped, pilot_rows[k], sensors)
        assert named["dh_deg"] == out[k, fcs_layout.O_DH_DEG]
        assert named["da_cmd_deg"] == out[k, fcs_layout.O_DA_CMD_DEG]
    np.testing.assert_array_equal(stepped, final)


def test_step_does_not_modify_its_state_argument():
    state = FCS.initial_state(trim_sensors(), {"dh": -2.1})
    before = state.copy()
    FCS.step(state, {"pitch_force_lb": 30.0}, trim_sensors())
    np.testing.assert_array_equal(state, before)


def test_layout_indices_are_unique_and_contiguous():
    for indices, size in (
        (fcs_layout.pilot_input_indices(), fcs_layout.N_PILOT_INPUTS),
        (fcs_layout.sensor_indices(), fcs_layout.N_SENSORS),
        (fcs_layout.output_indices(), fcs_layout.N_OUTPUTS),
    ):
        assert sorted(indices.values()) == list(range(size))
    parameter_names = [n for n in vars(fcs_layout) if n.startswith("P_") and "BASE" not in n]
    scalar = sorted(getattr(fcs_layout, n) for n in parameter_names)
    assert len(set(scalar)) == len(scalar)
    assert max(scalar) < fcs_layout.P_FILTER_BASE
    assert (
        fcs_layout.N_PARAMETERS
        == fcs_layout.P_ACTUATOR_BASE
        + fcs_layout.ACTUATOR_PARAMETER_STRIDE * fcs_layout.N_ACTUATORS
    )
    assert (
        len(fcs_layout.FILTER_NAMES) == fcs_layout.N_FILTERS
        and len(fcs_layout.ACTUATOR_NAMES) == fcs_layout.N_ACTUATORS
    )
    state_names = [
        getattr(fcs_layout, n) for n in vars(fcs_layout) if n.startswith("S_") and "BASE" not in n
    ]
    assert max(state_names) == fcs_layout.N_STATES - 1


def test_every_parameter_slot_is_written():
    v = F16FcsParameters().to_vector(DT)
    used = np.zeros(fcs_layout.N_PARAMETERS, dtype=bool)
    for n in vars(fcs_layout):
        if n.startswith("P_") and "BASE" not in n:
            used[getattr(fcs_layout, n)] = True
    for first, count in (
        (fcs_layout.P_PITCH_SCHEDULE_Q0, 4),
        (fcs_layout.P_PITCH_SCHEDULE_K0, 4),
        (fcs_layout.P_ROLL_FORCE0_LB, 4),
        (fcs_layout.P_ROLL_RATE0, 4),
        (fcs_layout.P_ROLL_SCHEDULE_Q0, 2),
        (fcs_layout.P_ROLL_SCHEDULE_K0, 2),
    ):
        used[first : first + count] = True
    used[fcs_layout.P_FILTER_BASE :] = True
    assert used.all()
    assert np.all(np.isfinite(v))


def test_input_errors_name_the_problem():
    with pytest.raises(FcsInputError, match="missing"):
        FCS.step(np.zeros(fcs_layout.N_STATES), None, {"alpha_deg": 3.0})
    with pytest.raises(FcsInputError, match="unknown pilot input 'stick'"):
        FCS.step(np.zeros(fcs_layout.N_STATES), {"stick": 1.0}, trim_sensors())
    with pytest.raises(FcsInputError, match="unknown surface"):
        FCS.initial_state(trim_sensors(), {"elevator": 1.0})
    with pytest.raises(FcsInputError, match="finite"):
        FCS.step(np.zeros(fcs_layout.N_STATES), None, trim_sensors(alpha_deg=math.nan))
    with pytest.raises(FcsInputError, match="state must have shape"):
        FCS.step(np.zeros(3), None, trim_sensors())


def test_parameter_errors_name_the_parameter():
    with pytest.raises(FcsParameterError, match="dt"):
        F16FcsParameters().to_vector(0.0)
    with pytest.raises(FcsParameterError, match="limiter_alpha1_deg"):
        F16FcsParameters(limiter_alpha1_deg=25.0, limiter_alpha2_deg=20.0)
    with pytest.raises(FcsParameterError, match="rudder_fade"):
        F16FcsParameters(rudder_fade_alpha0_deg=30.0, rudder_fade_alpha1_deg=20.0)
    filters = dict(F16FcsParameters().filters)
    filters["nz"] = FilterSpec((15.0,), (1.0, -15.0))
    with pytest.raises(FcsParameterError, match="filter nz"):
        F16FcsParameters(filters=filters)
    with pytest.raises(FcsParameterError, match="pitch_schedule_gain"):
        F16FcsParameters(pitch_schedule_gain=(1.0, 0.5))


def test_tp1538_limits_and_gains_are_the_defaults():
    p = F16FcsParameters()
    assert (p.limiter_alpha1_deg, p.limiter_slope1_g_per_deg) == (15.0, 0.322)
    assert (p.limiter_alpha2_deg, p.limiter_slope2_g_per_deg) == (20.4, 1.322)
    assert p.roll_rate_command_max_deg_s == 308.0
    assert (p.rudder_fade_alpha0_deg, p.rudder_fade_alpha1_deg) == (20.0, 30.0)
    assert p.ari_slope_per_deg == 0.075
    assert (p.spin_alpha_deg, p.spin_rudder_gain_deg_per_deg_s) == (29.0, 0.75)
    assert p.dd_per_da == 0.25
    assert (p.lef_alpha_gain, p.lef_qbar_ps_gain_deg, p.lef_bias_deg) == (1.38, 9.05, 1.45)
