"""F-16 flight control laws after NASA TP-1538 Appendix A, as compiled discrete-time kernels.

One call of :func:`fcs_step` advances the whole FCS by the parameter vector's sample time: the
pitch g-command CAS with its alpha/g limiter, the roll-rate CAS, the yaw SAS with the
aileron-rudder interconnect, the spin-prevention mode above alpha 29 deg, the leading-edge-flap
schedule, the thrust-vectoring nozzle commands, and every surface actuator. Vector layouts, units
and sign conventions are in :mod:`highalpha.fcs.layout`; gains and their sources in
:mod:`highalpha.fcs.parameters` (tags [TP1538], [DEMO], [ADA055], [CHOICE] below refer to it).

Block structure (all angles deg, rates deg/s inside the laws)
-------------------------------------------------------------
Leading-edge flap [TP1538]::

    dlef_cmd = clip(1.38 * (2s+7.25)/(s+7.25) alpha - 9.05 qbar/ps + 1.45, 0, 25)

Pitch, incremental-g command [TP1538 structure, DEMO numbers]::

    n_cmd   = 4/(s+4) clip(g(F_pitch) + trim, -4, +8)
    alpha_f = 10/(s+10) clip(alpha, -5, 30)
    q_w     = s/(s+1) q
    a_lead  = alpha_f + 0.7 K(qbar) q_w
    limiter = 0.322 max(0, a_lead - 15) + (1.322 - 0.322) max(0, a_lead - 20.4)
    e       = n_cmd - 15/(s+15)(nz - 1) - 0.2 q_w - limiter                [g]
    P       = K(qbar) 2.5 e ;  I = clip(int 2.5 P dt, +-25)
    dh_cmd  = 0.5 alpha_f - (3s+15)/(s+15) (I + P)                          [deg, + nose down]

With the stick at its +8 g limit and nz = 1 the integrator settles where the limiter term equals
8 g, i.e. at alpha = 25.14 deg: TP-1538's "angle-of-attack limit in 1g flight of approximately 25
deg". The washed-out q term vanishes in steady state, so the integrator makes nz - 1 follow the
command outside the limiter.

Roll, roll-rate command [TP1538 structure, DEMO numbers]::

    p_cmd  = 10/(s+10) clip(grad(60/(s+60) F_roll) + trim, +-308)
    p_f    = (4s^2+64s+6400)/(s^2+80s+6400) 50/(s+50) p
    da_cmd = clip(-K_p(qbar) (p_cmd - p_f), +-21.5) ;  dd_cmd = clip(da_cmd / 4, +-5.375)

Yaw [TP1538 structure; DEMO, ADA055 numbers]::

    dr_pilot = fade(alpha_f) 4/(s+4) clip(-0.0739 (|F_ped| - 44) sign(F_ped), +-30)
    fade     = 1 below alpha_f 20 deg, 0 above 30 deg, linear between
    r_s      = r - p alpha_f/57.3                          (stability-axis yaw rate)
    dr_cmd   = clip(dr_pilot + 0.5 ((3s+15)/(s+15) s/(s+1) r_s + 19.32 ny)
                    + clip(0.075 alpha_f, 0, 1.5) da_cmd + trim, +-30)

Spin prevention, filtered alpha above 29 deg [TP1538]: the roll CAS is disengaged and the roll
surfaces and the rudder are driven against yaw rate: ``da_cmd = -0.75 r`` ([CHOICE] gain),
``dr_cmd = dr_pilot + 0.75 r``.

Switches: with ``fcs_on``, ``pitch_on``, ``roll_on``, ``yaw_on`` or ``lef_on`` at 0 the surfaces of
that channel follow the direct inputs (``I_*_DIRECT_DEG``), still through their actuators; the
filters keep running and the pitch integrator tracks the direct stabilator so that switching back
on starts near where the surface is.

Entry points (all ``@numba.njit(cache=True)``): :func:`fcs_step`, :func:`fcs_initialise_trim`,
:func:`refresh_coefficients`, and the static pieces used by tests and by trim routines.
:func:`fcs_step` allocates nothing and is compiled without reference counting (``_nrt=False``):
the simulation calls it at every step, and each count is an atomic instruction.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from highalpha.fcs import layout as fcs_layout
from highalpha.fcs.actuators import actuator_decay, actuator_step_indexed
from highalpha.fcs.filters import (
    biquad_set_steady_state,
    biquad_step,
    filter_coefficients,
    interpolate_clamped,
)
from highalpha.units import DEG_PER_RAD, RAD_PER_DEG

__all__ = [
    "TRIM_DD_NOT_RATIO",
    "TRIM_LEF_NOT_SCHEDULED",
    "TRIM_OK",
    "TRIM_PITCH_COMMAND_OUT_OF_RANGE",
    "TRIM_PITCH_INTEGRATOR_OUT_OF_RANGE",
    "TRIM_ROLL_COMMAND_OUT_OF_RANGE",
    "TRIM_RUDDER_OUT_OF_RANGE",
    "alpha_limiter_g",
    "ari_gain",
    "fcs_initialise_trim",
    "fcs_step",
    "lef_schedule_deg",
    "pedal_force_to_rudder_deg",
    "pitch_gain",
    "refresh_coefficients",
    "roll_force_to_rate_deg_s",
    "roll_gain",
    "rudder_fade",
    "stick_force_to_g",
]

# Status codes of fcs_initialise_trim (bit flags, several can be set).
TRIM_OK = 0
TRIM_PITCH_COMMAND_OUT_OF_RANGE = 1  # the g command needed for zero error is beyond its limits
TRIM_PITCH_INTEGRATOR_OUT_OF_RANGE = 2  # the integrator would have to exceed its limit
TRIM_ROLL_COMMAND_OUT_OF_RANGE = 4  # the roll-rate command needed is beyond its limit
TRIM_RUDDER_OUT_OF_RANGE = 8  # the trim rudder is beyond the rudder command limit
TRIM_LEF_NOT_SCHEDULED = 16  # LEF law on but the trim LEF differs from its schedule
TRIM_DD_NOT_RATIO = 32  # roll CAS on but the trim differential tail is not dd_per_da * da


@numba.njit(cache=True)
def refresh_coefficients(params: np.ndarray) -> None:
    """Recompute the derived entries from the continuous ones and ``P_DT``.

    Every filter's Tustin coefficients, and every actuator's decay over one sample
    (:func:`highalpha.fcs.actuators.actuator_decay`).
    """
    for k in range(fcs_layout.N_FILTERS):
        filter_coefficients(params, k)
    for i in range(fcs_layout.N_ACTUATORS):
        base = fcs_layout.P_ACTUATOR_BASE + i * fcs_layout.ACTUATOR_PARAMETER_STRIDE
        params[base + fcs_layout.AP_DECAY] = actuator_decay(
            params[base + fcs_layout.AP_TAU], params[fcs_layout.P_DT]
        )


@numba.njit(cache=True)
def _clip(x: float, low: float, high: float) -> float:
    return min(max(x, low), high)


@numba.njit(cache=True)
def _is_on(params: np.ndarray, index: int) -> bool:
    return params[index] > 0.5


# --------------------------------------------------------------------------- static pieces
@numba.njit(cache=True)
def stick_force_to_g(params: np.ndarray, force_lb: float) -> float:
    """Incremental g command of the pitch stick force (lb, + aft): breakout, two gradients."""
    breakout = params[fcs_layout.P_STICK_BREAKOUT_LB]
    knee = params[fcs_layout.P_STICK_KNEE_LB]
    magnitude = abs(force_lb)
    if magnitude <= breakout:
        return 0.0
    if force_lb > 0.0:
        s1 = params[fcs_layout.P_STICK_PULL_SLOPE1]
        s2 = params[fcs_layout.P_STICK_PULL_SLOPE2]
        sign = 1.0
    else:
        s1 = params[fcs_layout.P_STICK_PUSH_SLOPE1]
        s2 = params[fcs_layout.P_STICK_PUSH_SLOPE2]
        sign = -1.0
    if magnitude <= knee:
        return sign * s1 * (magnitude - breakout)
    return sign * (s1 * (knee - breakout) + s2 * (magnitude - knee))


@numba.njit(cache=True)
def roll_force_to_rate_deg_s(params: np.ndarray, force_lb: float) -> float:
    """Roll-rate command (deg/s, + right) of the lateral stick force (lb, + right), before limits.

    Piecewise linear through the gradient points, odd in the force, extended beyond the last point
    with the last slope.
    """
    n = fcs_layout.ROLL_GRADIENT_POINTS
    f0 = fcs_layout.P_ROLL_FORCE0_LB
    r0 = fcs_layout.P_ROLL_RATE0
    magnitude = abs(force_lb)
    sign = 1.0 if force_lb >= 0.0 else -1.0
    if magnitude <= params[f0]:
        return 0.0
    for i in range(1, n):
        if magnitude <= params[f0 + i] or i == n - 1:
            x0 = params[f0 + i - 1]
            x1 = params[f0 + i]
            y0 = params[r0 + i - 1]
            y1 = params[r0 + i]
            if x1 == x0:
                return sign * y1
            return sign * (y0 + (y1 - y0) * (magnitude - x0) / (x1 - x0))
    return 0.0


@numba.njit(cache=True)
def pedal_force_to_rudder_deg(params: np.ndarray, force_lb: float) -> float:
    """Pilot rudder command (deg, + trailing edge left) of the pedal force (lb, + right pedal).

    Right pedal yaws the nose right, which is a negative rudder deflection.
    """
    magnitude = abs(force_lb)
    breakout = params[fcs_layout.P_PEDAL_BREAKOUT_LB]
    if magnitude <= breakout:
        return 0.0
    sign = 1.0 if force_lb > 0.0 else -1.0
    limit = params[fcs_layout.P_DR_PILOT_MAX]
    return _clip(
        -sign * params[fcs_layout.P_PEDAL_GRADIENT] * (magnitude - breakout), -limit, limit
    )


@numba.njit(cache=True)
def alpha_limiter_g(params: np.ndarray, alpha_filtered_deg: float, q_lead_deg: float) -> float:
    """g removed from the pitch command by the alpha limiter.

    Parameters
    ----------
    params
        Parameter vector.
    alpha_filtered_deg
        Filtered alpha, deg.
    q_lead_deg
        Pitch-rate lead already scaled to deg of alpha (``0.7 K(qbar) q_washout``).

    Returns
    -------
    float
        ``s1 max(0, a - a1) + (s2 - s1) max(0, a - a2)`` with ``a = alpha_f + q_lead``: a gradient
        of ``s1`` g/deg between the breakpoints and ``s2`` g/deg above the second.
    """
    a = alpha_filtered_deg + q_lead_deg
    s1 = params[fcs_layout.P_LIMITER_SLOPE1]
    s2 = params[fcs_layout.P_LIMITER_SLOPE2]
    return s1 * max(0.0, a - params[fcs_layout.P_LIMITER_ALPHA1]) + (s2 - s1) * max(
        0.0, a - params[fcs_layout.P_LIMITER_ALPHA2]
    )


@numba.njit(cache=True)
def pitch_gain(params: np.ndarray, qbar_psf: float) -> float:
    """Pitch forward-path gain K(qbar), dimensionless."""
    return interpolate_clamped(
        params,
        fcs_layout.P_PITCH_SCHEDULE_Q0,
        fcs_layout.P_PITCH_SCHEDULE_K0,
        fcs_layout.PITCH_SCHEDULE_POINTS,
        qbar_psf,
    )


@numba.njit(cache=True)
def roll_gain(params: np.ndarray, qbar_psf: float) -> float:
    """Roll-rate error gain, deg aileron per deg/s."""
    return interpolate_clamped(
        params,
        fcs_layout.P_ROLL_SCHEDULE_Q0,
        fcs_layout.P_ROLL_SCHEDULE_K0,
        fcs_layout.ROLL_SCHEDULE_POINTS,
        qbar_psf,
    )


@numba.njit(cache=True)
def rudder_fade(params: np.ndarray, alpha_filtered_deg: float) -> float:
    """Factor (0..1) on the pilot rudder command: 1 below the first alpha, 0 above the second."""
    a0 = params[fcs_layout.P_RUDDER_FADE_ALPHA0]
    a1 = params[fcs_layout.P_RUDDER_FADE_ALPHA1]
    return _clip((a1 - alpha_filtered_deg) / (a1 - a0), 0.0, 1.0)


@numba.njit(cache=True)
def ari_gain(params: np.ndarray, alpha_filtered_deg: float) -> float:
    """Aileron-rudder interconnect gain, deg rudder per deg aileron command."""
    return _clip(
        params[fcs_layout.P_ARI_SLOPE] * alpha_filtered_deg, 0.0, params[fcs_layout.P_ARI_MAX]
    )


@numba.njit(cache=True)
def _qbar_over_ps(qbar_psf: float, ps_psf: float) -> float:
    # A non-positive static pressure only comes from a broken caller; use 0 rather than dividing.
    return qbar_psf / ps_psf if ps_psf > 0.0 else 0.0


@numba.njit(cache=True)
def lef_schedule_deg(params: np.ndarray, alpha_lead_deg: float, qbar_psf: float, ps_psf: float):
    """LEF schedule from the lead-filtered alpha: ``(unlimited, limited)`` in deg.

    In steady state the lead filter's output equals alpha, so
    ``lef_schedule_deg(params, alpha, qbar, ps)[1]`` is the trimmed LEF position.
    """
    raw = (
        params[fcs_layout.P_LEF_ALPHA_GAIN] * alpha_lead_deg
        - params[fcs_layout.P_LEF_QBAR_PS_GAIN] * _qbar_over_ps(qbar_psf, ps_psf)
        + params[fcs_layout.P_LEF_BIAS]
    )
    return raw, _clip(raw, params[fcs_layout.P_LEF_CMD_MIN], params[fcs_layout.P_LEF_CMD_MAX])


@numba.njit(cache=True)
def _nozzle_commands(params: np.ndarray, pitch_deg: float, yaw_deg: float):
    limit = params[fcs_layout.P_NOZZLE_RADIAL_MAX]
    magnitude = math.hypot(pitch_deg, yaw_deg)
    if magnitude > limit and magnitude > 0.0:
        scale = limit / magnitude
        return pitch_deg * scale, yaw_deg * scale
    return pitch_deg, yaw_deg


# --------------------------------------------------------------------------- the step
@numba.njit(cache=True, _nrt=False)
def fcs_step(
    state: np.ndarray,
    params: np.ndarray,
    pilot: np.ndarray,
    sensors: np.ndarray,
    out: np.ndarray,
) -> None:
    """Advance the FCS by one sample ``params[P_DT]``; write surfaces and diagnostics to ``out``.

    Parameters
    ----------
    state
        FCS state (``S_*``), updated in place.
    params
        Parameter vector (``P_*``) with current Tustin coefficients.
    pilot
        Pilot inputs (``I_*``): forces lb, throttle 0..1, nozzle and direct commands deg.
    sensors
        Sensors (``SN_*``): alpha, beta deg; p, q, r rad/s; nz, ny g; qbar, ps psf; Mach; V ft/s.
        Mach, V and beta are not used by the TP-1538 laws (they schedule on qbar and qbar/ps).
    out
        Output vector (``O_*``), overwritten.
    """
    fcs_on = _is_on(params, fcs_layout.P_FCS_ON)
    pitch_active = fcs_on and _is_on(params, fcs_layout.P_PITCH_ON)
    roll_active = fcs_on and _is_on(params, fcs_layout.P_ROLL_ON)
    yaw_active = fcs_on and _is_on(params, fcs_layout.P_YAW_ON)
    lef_active = fcs_on and _is_on(params, fcs_layout.P_LEF_ON)
    dt = params[fcs_layout.P_DT]

    alpha = sensors[fcs_layout.SN_ALPHA_DEG]
    p_deg = sensors[fcs_layout.SN_P_RAD_S] * DEG_PER_RAD
    q_deg = sensors[fcs_layout.SN_Q_RAD_S] * DEG_PER_RAD
    r_deg = sensors[fcs_layout.SN_R_RAD_S] * DEG_PER_RAD
    qbar = sensors[fcs_layout.SN_QBAR_PSF]

    # shared filtered alpha (pitch feedback, limiter, ARI, fade, spin-mode switch)
    alpha_limited = _clip(
        alpha, params[fcs_layout.P_ALPHA_FEEDBACK_MIN], params[fcs_layout.P_ALPHA_FEEDBACK_MAX]
    )
    alpha_f = biquad_step(params, state, fcs_layout.F_ALPHA, alpha_limited)
    spin_mode = alpha_f > params[fcs_layout.P_SPIN_ALPHA]
    state[fcs_layout.S_SPIN_MODE] = 1.0 if spin_mode else 0.0

    # ---- leading-edge flap
    alpha_lead = biquad_step(params, state, fcs_layout.F_LEF_LEAD, alpha)
    lef_raw, lef_law = lef_schedule_deg(params, alpha_lead, qbar, sensors[fcs_layout.SN_PS_PSF])
    lef_cmd = lef_law if lef_active else pilot[fcs_layout.I_DLEF_DIRECT_DEG]

    # ---- pitch
    g_stick = stick_force_to_g(params, pilot[fcs_layout.I_PITCH_FORCE_LB])
    g_raw = _clip(
        g_stick + state[fcs_layout.S_TRIM_PITCH_G],
        params[fcs_layout.P_G_CMD_MIN],
        params[fcs_layout.P_G_CMD_MAX],
    )
    g_cmd = biquad_step(params, state, fcs_layout.F_PITCH_CMD, g_raw)
    nz_f = biquad_step(params, state, fcs_layout.F_NZ, sensors[fcs_layout.SN_NZ_G] - 1.0)
    q_w = biquad_step(params, state, fcs_layout.F_Q_WASHOUT, q_deg)
    k_pitch = pitch_gain(params, qbar)
    limiter = alpha_limiter_g(params, alpha_f, params[fcs_layout.P_LIMITER_Q_LEAD] * k_pitch * q_w)
    error = g_cmd - nz_f - params[fcs_layout.P_Q_FEEDBACK] * q_w - limiter
    proportional = k_pitch * params[fcs_layout.P_PITCH_KP] * error
    limit = params[fcs_layout.P_PITCH_INTEGRATOR_LIMIT]
    dh_direct = pilot[fcs_layout.I_DH_DIRECT_DEG]
    alpha_term = params[fcs_layout.P_ALPHA_FEEDBACK] * alpha_f
    if pitch_active:
        integral = state[fcs_layout.S_PITCH_INTEGRATOR] + 0.5 * params[
            fcs_layout.P_PITCH_KI
        ] * dt * (proportional + state[fcs_layout.S_PITCH_INTEGRATOR_INPUT])
    else:
        # bumpless transfer: hold the integrator where it would give the direct stabilator
        integral = alpha_term - dh_direct - proportional
    integral = _clip(integral, -limit, limit)
    state[fcs_layout.S_PITCH_INTEGRATOR] = integral
    state[fcs_layout.S_PITCH_INTEGRATOR_INPUT] = proportional
    forward = biquad_step(params, state, fcs_layout.F_PITCH_LEAD, integral + proportional)
    dh_max = params[fcs_layout.P_DH_CMD_MAX]
    dh_law = _clip(alpha_term - forward, -dh_max, dh_max)
    dh_cmd = dh_law if pitch_active else dh_direct

    # ---- roll
    roll_force_f = biquad_step(
        params, state, fcs_layout.F_ROLL_STICK, pilot[fcs_layout.I_ROLL_FORCE_LB]
    )
    p_max = params[fcs_layout.P_ROLL_RATE_CMD_MAX]
    p_cmd_raw = _clip(
        roll_force_to_rate_deg_s(params, roll_force_f) + state[fcs_layout.S_TRIM_ROLL_RATE],
        -p_max,
        p_max,
    )
    p_cmd = biquad_step(params, state, fcs_layout.F_ROLL_CMD, p_cmd_raw)
    p_f = biquad_step(
        params, state, fcs_layout.F_P_FILTER, biquad_step(params, state, fcs_layout.F_P_LAG, p_deg)
    )
    k_roll = roll_gain(params, qbar)
    da_max = params[fcs_layout.P_DA_CMD_MAX]
    if spin_mode:
        da_law = -params[fcs_layout.P_SPIN_ROLL_GAIN] * r_deg
    else:
        da_law = -k_roll * (p_cmd - p_f)
    da_law = _clip(da_law, -da_max, da_max)
    dd_max = params[fcs_layout.P_DD_CMD_MAX]
    if roll_active:
        da_cmd = da_law
        dd_cmd = _clip(params[fcs_layout.P_DD_PER_DA] * da_law, -dd_max, dd_max)
    else:
        da_cmd = pilot[fcs_layout.I_DA_DIRECT_DEG]
        dd_cmd = pilot[fcs_layout.I_DD_DIRECT_DEG]

    # ---- yaw
    dr_pedal = biquad_step(
        params,
        state,
        fcs_layout.F_RUDDER_CMD,
        pedal_force_to_rudder_deg(params, pilot[fcs_layout.I_PEDAL_FORCE_LB]),
    )
    fade = rudder_fade(params, alpha_f)
    r_stability = r_deg - p_deg * alpha_f * RAD_PER_DEG
    r_sas = biquad_step(
        params,
        state,
        fcs_layout.F_YAW_LEAD,
        biquad_step(params, state, fcs_layout.F_YAW_WASHOUT, r_stability),
    )
    ari = ari_gain(params, alpha_f)
    if spin_mode:
        dr_auto = params[fcs_layout.P_SPIN_RUDDER_GAIN] * r_deg
    else:
        dr_auto = (
            params[fcs_layout.P_YAW_SAS_GAIN]
            * (r_sas + params[fcs_layout.P_AY_GAIN] * sensors[fcs_layout.SN_NY_G])
            + ari * da_cmd
        )
    dr_max = params[fcs_layout.P_DR_CMD_MAX]
    dr_law = _clip(fade * dr_pedal + dr_auto + state[fcs_layout.S_TRIM_RUDDER], -dr_max, dr_max)
    dr_cmd = dr_law if yaw_active else pilot[fcs_layout.I_DR_DIRECT_DEG]

    # ---- thrust vectoring and speed brake
    nozzle_pitch_cmd, nozzle_yaw_cmd = _nozzle_commands(
        params,
        pilot[fcs_layout.I_NOZZLE_PITCH_DEG] + params[fcs_layout.P_TV_PITCH_PER_DH] * dh_cmd,
        pilot[fcs_layout.I_NOZZLE_YAW_DEG] + params[fcs_layout.P_TV_YAW_PER_DR] * dr_cmd,
    )
    dsb_cmd = pilot[fcs_layout.I_SPEED_BRAKE_DEG]

    # ---- actuators
    out[fcs_layout.O_DH_CMD_DEG] = dh_cmd
    out[fcs_layout.O_DA_CMD_DEG] = da_cmd
    out[fcs_layout.O_DD_CMD_DEG] = dd_cmd
    out[fcs_layout.O_DR_CMD_DEG] = dr_cmd
    out[fcs_layout.O_DLEF_CMD_DEG] = lef_cmd
    out[fcs_layout.O_DSB_CMD_DEG] = dsb_cmd
    out[fcs_layout.O_NOZZLE_PITCH_CMD_DEG] = nozzle_pitch_cmd
    out[fcs_layout.O_NOZZLE_YAW_CMD_DEG] = nozzle_yaw_cmd
    for i in range(fcs_layout.N_ACTUATORS):
        out[i] = actuator_step_indexed(params, state, i, out[fcs_layout.O_COMMAND_BASE + i])
    out[fcs_layout.O_THROTTLE] = _clip(pilot[fcs_layout.I_THROTTLE], 0.0, 1.0)

    # ---- diagnostics
    out[fcs_layout.O_G_COMMAND] = g_cmd
    out[fcs_layout.O_ALPHA_FILTERED_DEG] = alpha_f
    out[fcs_layout.O_ALPHA_LIMITER_G] = limiter
    out[fcs_layout.O_PITCH_ERROR_G] = error
    out[fcs_layout.O_PITCH_INTEGRATOR_DEG] = integral
    out[fcs_layout.O_PITCH_GAIN] = k_pitch
    out[fcs_layout.O_ROLL_RATE_CMD_DEG_S] = 0.0 if spin_mode else p_cmd
    out[fcs_layout.O_ROLL_GAIN] = k_roll
    out[fcs_layout.O_SPIN_MODE] = state[fcs_layout.S_SPIN_MODE]
    out[fcs_layout.O_ARI_GAIN] = ari
    out[fcs_layout.O_RUDDER_FADE] = fade
    out[fcs_layout.O_LEF_SCHEDULE_DEG] = lef_raw


# --------------------------------------------------------------------------- trimmed start
@numba.njit(cache=True)
def fcs_initialise_trim(
    state: np.ndarray,
    params: np.ndarray,
    pilot: np.ndarray,
    sensors: np.ndarray,
    surfaces_deg: np.ndarray,
) -> int:
    """Set the FCS state so that a trimmed condition is held without a transient.

    Every filter is put at its steady state for the trim inputs, the actuators at the trim
    surface positions, and the trim offsets and the pitch integrator where they make the laws
    output exactly those positions: the g-command trim cancels the steady pitch error (the limiter
    term, or nz - 1 in a steady turn), the integrator holds the trim stabilator, and roll-rate and
    rudder trims hold the trim aileron and rudder. Stepping with the same ``pilot`` and ``sensors``
    then returns the same surfaces (to rounding).

    Parameters
    ----------
    state
        State vector (``S_*``), overwritten.
    params
        Parameter vector.
    pilot
        Pilot inputs at trim (stick forces normally 0; direct commands for switched-off channels).
    sensors
        Sensors at trim (q, r, p rad/s are steady values, e.g. 0 in wings-level flight).
    surfaces_deg
        Trim surface positions in actuator order (``A_*``), deg. With the LEF law on, the LEF entry
        should be the schedule, ``lef_schedule_deg(params, alpha, qbar, ps)[1]``; with the roll
        CAS on, the differential tail should be ``dd_per_da * da``.

    Returns
    -------
    int
        ``TRIM_OK`` or a sum of ``TRIM_*`` flags for what could not be matched (the state is then
        clipped to the limits and a transient will follow).
    """
    status = TRIM_OK
    state[:] = 0.0
    fcs_on = _is_on(params, fcs_layout.P_FCS_ON)
    pitch_active = fcs_on and _is_on(params, fcs_layout.P_PITCH_ON)
    roll_active = fcs_on and _is_on(params, fcs_layout.P_ROLL_ON)
    lef_active = fcs_on and _is_on(params, fcs_layout.P_LEF_ON)

    alpha = sensors[fcs_layout.SN_ALPHA_DEG]
    p_deg = sensors[fcs_layout.SN_P_RAD_S] * DEG_PER_RAD
    q_deg = sensors[fcs_layout.SN_Q_RAD_S] * DEG_PER_RAD
    r_deg = sensors[fcs_layout.SN_R_RAD_S] * DEG_PER_RAD
    qbar = sensors[fcs_layout.SN_QBAR_PSF]

    alpha_limited = _clip(
        alpha, params[fcs_layout.P_ALPHA_FEEDBACK_MIN], params[fcs_layout.P_ALPHA_FEEDBACK_MAX]
    )
    alpha_f = biquad_set_steady_state(params, state, fcs_layout.F_ALPHA, alpha_limited)
    spin_mode = alpha_f > params[fcs_layout.P_SPIN_ALPHA]
    state[fcs_layout.S_SPIN_MODE] = 1.0 if spin_mode else 0.0

    alpha_lead = biquad_set_steady_state(params, state, fcs_layout.F_LEF_LEAD, alpha)
    lef_law = lef_schedule_deg(params, alpha_lead, qbar, sensors[fcs_layout.SN_PS_PSF])[1]
    if lef_active and abs(lef_law - surfaces_deg[fcs_layout.A_DLEF]) > 1e-6:
        status |= TRIM_LEF_NOT_SCHEDULED

    # ---- pitch: g trim for zero error, integrator for the trim stabilator
    g_stick = stick_force_to_g(params, pilot[fcs_layout.I_PITCH_FORCE_LB])
    nz_f = biquad_set_steady_state(
        params, state, fcs_layout.F_NZ, sensors[fcs_layout.SN_NZ_G] - 1.0
    )
    q_w = biquad_set_steady_state(params, state, fcs_layout.F_Q_WASHOUT, q_deg)
    k_pitch = pitch_gain(params, qbar)
    limiter = alpha_limiter_g(params, alpha_f, params[fcs_layout.P_LIMITER_Q_LEAD] * k_pitch * q_w)
    g_needed = nz_f + params[fcs_layout.P_Q_FEEDBACK] * q_w + limiter
    g_raw = _clip(g_needed, params[fcs_layout.P_G_CMD_MIN], params[fcs_layout.P_G_CMD_MAX])
    if pitch_active and g_raw != g_needed:
        status |= TRIM_PITCH_COMMAND_OUT_OF_RANGE
    state[fcs_layout.S_TRIM_PITCH_G] = g_raw - g_stick
    g_cmd = biquad_set_steady_state(params, state, fcs_layout.F_PITCH_CMD, g_raw)
    error = g_cmd - nz_f - params[fcs_layout.P_Q_FEEDBACK] * q_w - limiter
    proportional = k_pitch * params[fcs_layout.P_PITCH_KP] * error
    alpha_term = params[fcs_layout.P_ALPHA_FEEDBACK] * alpha_f
    dh_target = surfaces_deg[fcs_layout.A_DH] if pitch_active else pilot[fcs_layout.I_DH_DIRECT_DEG]
    integral = alpha_term - dh_target - proportional
    limit = params[fcs_layout.P_PITCH_INTEGRATOR_LIMIT]
    if pitch_active and abs(integral) > limit:
        status |= TRIM_PITCH_INTEGRATOR_OUT_OF_RANGE
    integral = _clip(integral, -limit, limit)
    state[fcs_layout.S_PITCH_INTEGRATOR] = integral
    state[fcs_layout.S_PITCH_INTEGRATOR_INPUT] = proportional
    biquad_set_steady_state(params, state, fcs_layout.F_PITCH_LEAD, integral + proportional)

    # ---- roll: roll-rate trim that holds the trim aileron
    roll_force_f = biquad_set_steady_state(
        params, state, fcs_layout.F_ROLL_STICK, pilot[fcs_layout.I_ROLL_FORCE_LB]
    )
    p_stick = roll_force_to_rate_deg_s(params, roll_force_f)
    p_f = biquad_set_steady_state(
        params,
        state,
        fcs_layout.F_P_FILTER,
        biquad_set_steady_state(params, state, fcs_layout.F_P_LAG, p_deg),
    )
    k_roll = roll_gain(params, qbar)
    da_trim = surfaces_deg[fcs_layout.A_DA]
    p_needed = p_stick
    # da = -k (p_cmd - p_f)  =>  p_cmd = p_f - da / k
    if roll_active and not spin_mode and k_roll > 0.0:
        p_needed = p_f - da_trim / k_roll
    p_max = params[fcs_layout.P_ROLL_RATE_CMD_MAX]
    p_raw = _clip(p_needed, -p_max, p_max)
    if roll_active and p_raw != p_needed:
        status |= TRIM_ROLL_COMMAND_OUT_OF_RANGE
    state[fcs_layout.S_TRIM_ROLL_RATE] = p_raw - p_stick
    p_cmd = biquad_set_steady_state(params, state, fcs_layout.F_ROLL_CMD, p_raw)
    if spin_mode:
        da_law = -params[fcs_layout.P_SPIN_ROLL_GAIN] * r_deg
    else:
        da_law = -k_roll * (p_cmd - p_f)
    da_max = params[fcs_layout.P_DA_CMD_MAX]
    da_cmd = _clip(da_law, -da_max, da_max) if roll_active else pilot[fcs_layout.I_DA_DIRECT_DEG]
    dd_max = params[fcs_layout.P_DD_CMD_MAX]
    dd_law = _clip(params[fcs_layout.P_DD_PER_DA] * da_cmd, -dd_max, dd_max)
    if roll_active and abs(dd_law - surfaces_deg[fcs_layout.A_DD]) > 1e-6:
        status |= TRIM_DD_NOT_RATIO

    # ---- yaw: rudder trim that holds the trim rudder
    dr_pedal = biquad_set_steady_state(
        params,
        state,
        fcs_layout.F_RUDDER_CMD,
        pedal_force_to_rudder_deg(params, pilot[fcs_layout.I_PEDAL_FORCE_LB]),
    )
    fade = rudder_fade(params, alpha_f)
    r_stability = r_deg - p_deg * alpha_f * RAD_PER_DEG
    r_sas = biquad_set_steady_state(
        params,
        state,
        fcs_layout.F_YAW_LEAD,
        biquad_set_steady_state(params, state, fcs_layout.F_YAW_WASHOUT, r_stability),
    )
    if spin_mode:
        dr_auto = params[fcs_layout.P_SPIN_RUDDER_GAIN] * r_deg
    else:
        dr_auto = (
            params[fcs_layout.P_YAW_SAS_GAIN]
            * (r_sas + params[fcs_layout.P_AY_GAIN] * sensors[fcs_layout.SN_NY_G])
            + ari_gain(params, alpha_f) * da_cmd
        )
    dr_trim = surfaces_deg[fcs_layout.A_DR]
    if abs(dr_trim) > params[fcs_layout.P_DR_CMD_MAX]:
        status |= TRIM_RUDDER_OUT_OF_RANGE
    state[fcs_layout.S_TRIM_RUDDER] = dr_trim - fade * dr_pedal - dr_auto

    for i in range(fcs_layout.N_ACTUATORS):
        state[fcs_layout.S_ACTUATOR_BASE + i] = surfaces_deg[i]
    return status
