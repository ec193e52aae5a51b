"""Our models integrated the way the reference tool sim_05 integrates them (for the allowance).

What sim_05's propagation is was identified from its own files (tests in
``tests/test_nesc_cases.py`` and ``tests/test_nesc_f16.py``). It does not integrate our state
vector (ECEF position, Earth-relative body velocity, body-from-ECEF quaternion); it integrates,
once per frame, with derivatives taken at the start of the frame:

===========================================  ===================================================
state                                        scheme
===========================================  ===================================================
body rates relative to inertial space        Adams-Bashforth 2 (history started with the first
                                             derivative, so the first step is Euler)
ECI velocity                                 Adams-Bashforth 2 (started the same way)
ECI position                                 trapezoid of the old and the *new* ECI velocity
body-from-ECI quaternion                     Buss' augmented second-order method:
                                             ``q <- q exp(dt/2 (w + dt/2 w' + dt^2/12 w' x w))``
===========================================  ===================================================

(the set-up of JSBSim's ``FGPropagate`` with rotational rate AB2, translational rate AB2,
rotational position ``eBuss2``). Evidence, case 2 (torque-free tumble, identical models) at
500 Hz: body rates to 4e-14 deg/s, Euler angles to 9e-10 deg (AB2 on our own state: 1.2e-4),
ECI velocity to 2e-9 ft/s, altitude to 2e-8 ft (AB3 on position: 1e-5). The F-16 cases run at
100 Hz; in the 13.3 roll-in (150 deg/s, both lateral surfaces saturated) this emulation follows
sim_05 to 6e-4 deg/s of roll rate and 0.2 lbf of side force where AB2 on our state was 0.5 deg/s
and 230 lbf away.

Case 13.4's lateral deviation is, in sim_05, a running sum: at frame ``n`` the autopilot sees
``-2000 ft + sum_{k <= n} dt V_ground sin(course_k - 45 deg)`` (the current frame's
cross-track rate included), and the -2000 ft step enters at the first frame *after* 20 s
(20.01 s). With the step at 20.00 s the emulation is 7.5 deg/s of roll rate off sim_05 0.1 s
later; with the deviation integrated exactly (as we do) the roll-out at 26.7 s starts 2 ms late
(0.08 deg/s of roll rate, 0.04 deg of bank), by the 0.65 ft that ``dt/2`` of cross-track rate
makes.

None of this is used for our results: :func:`sim05_emulation` exists so that
:mod:`highalpha.validation.nesc.allowance` can estimate by how much sim_05's discretisation moves it
away from the continuous-time solution that our RK4 at 400 Hz converges to.
"""

from __future__ import annotations

import numba
import numpy as np

from highalpha.dynamics.earth import P_OMEGA, j2_gravity_ecef
from highalpha.dynamics.rigid_body import angular_acceleration
from highalpha.dynamics.rotations import dcm_elements, quaternion_from_dcm
from highalpha.sim import daveml_step
from highalpha.sim.daveml_run import daveml_history
from highalpha.validation.nesc.flight import (
    CaseFlight,
    SimulationResult,
    flight_variant,
    nesc_columns,
    result_history,
)

__all__ = ["SIM05_FRAME_S", "sim05_emulation", "simulate_sim05"]

#: sim_05's frame in the F-16 cases (100 Hz), s.
SIM05_FRAME_S = 0.01

# The emulated state (14): ECI position ft, ECI velocity ft/s, body-from-ECI quaternion,
# inertial body rates rad/s, lateral deviation of 13.4 ft (a running sum, see the docstring).
_N = 14


@numba.njit(cache=True, error_model="numpy")
def _kernel_state(t, y, params, x):
    """Our kernel's state (ECEF, Earth-relative body velocity, body-from-ECEF) from ``y``."""
    omega = params[P_OMEGA]
    c, s = np.cos(omega * t), np.sin(omega * t)
    x[0] = c * y[0] + s * y[1]
    x[1] = -s * y[0] + c * y[1]
    x[2] = y[2]
    b = dcm_elements(y[6], y[7], y[8], y[9])  # C_bi, row-major
    # Velocity relative to the Earth, in ECI: v_i - W x r_i.
    r0, r1, r2 = y[3] + omega * y[1], y[4] - omega * y[0], y[5]
    x[3] = b[0] * r0 + b[1] * r1 + b[2] * r2
    x[4] = b[3] * r0 + b[4] * r1 + b[5] * r2
    x[5] = b[6] * r0 + b[7] * r1 + b[8] * r2
    # C_be = C_bi C_ie with C_ie = [[c, -s, 0], [s, c, 0], [0, 0, 1]].
    c_be = np.empty((3, 3))
    for i in range(3):
        c_be[i, 0] = b[3 * i] * c + b[3 * i + 1] * s
        c_be[i, 1] = -b[3 * i] * s + b[3 * i + 1] * c
        c_be[i, 2] = b[3 * i + 2]
    q = quaternion_from_dcm(c_be)
    x[6], x[7], x[8], x[9] = q[0], q[1], q[2], q[3]
    x[10], x[11], x[12], x[13] = y[10], y[11], y[12], y[13]


@numba.njit(cache=True, error_model="numpy")
def _derivative(t, y, args, x, out):
    """d/dt of ``y`` (the lateral-deviation slot holds the cross-track rate); fills ``x``."""
    params, vp = args[0], args[1]
    hold, aux, force, moment, inertia = args[7], args[8], args[9], args[10], args[11]
    _kernel_state(t, y, params, x)
    daveml_step.evaluate_vehicle(hold[daveml_step.H_T], x, args, force, moment, aux)
    omega = params[P_OMEGA]
    c, s = np.cos(omega * t), np.sin(omega * t)
    g0, g1, g2 = j2_gravity_ecef(x[0], x[1], x[2], params)
    b = dcm_elements(y[6], y[7], y[8], y[9])
    inv_mass = 1.0 / vp[daveml_step.VP_MASS]
    fx, fy, fz = force[0] * inv_mass, force[1] * inv_mass, force[2] * inv_mass
    out[0], out[1], out[2] = y[3], y[4], y[5]
    out[3] = b[0] * fx + b[3] * fy + b[6] * fz + c * g0 - s * g1
    out[4] = b[1] * fx + b[4] * fy + b[7] * fz + s * g0 + c * g1
    out[5] = b[2] * fx + b[5] * fy + b[8] * fz + g2
    p, q, r = y[10], y[11], y[12]
    q0, q1, q2, q3 = y[6], y[7], y[8], y[9]
    out[6] = 0.5 * (-p * q1 - q * q2 - r * q3)
    out[7] = 0.5 * (p * q0 + r * q2 - q * q3)
    out[8] = 0.5 * (q * q0 - r * q1 + p * q3)
    out[9] = 0.5 * (r * q0 + q * q1 - p * q2)
    ixx, iyy, izz, ixz = inertia[0], inertia[1], inertia[2], inertia[3]
    out[10], out[11], out[12] = angular_acceleration(
        p, q, r, moment[0], moment[1], moment[2], ixx, iyy, izz, ixz, 0.0
    )
    out[13] = 0.0
    if vp[daveml_step.VP_OFFSET_ON] != 0.0 and hold[daveml_step.H_OFFSET_ACTIVE] != 0.0:
        v_n, v_e = aux[daveml_step.AX_VN], aux[daveml_step.AX_VE]
        course = np.arctan2(v_e, v_n)
        out[13] = np.sqrt(v_n * v_n + v_e * v_e) * np.sin(
            course - np.radians(vp[daveml_step.VP_CHI_CMD])
        )


@numba.njit(cache=True, error_model="numpy")
def _buss2(y, rate_derivative, dt):
    """Buss' augmented second-order quaternion step (exact for a constant rate)."""
    p, q, r = y[10], y[11], y[12]
    pd, qd, rd = rate_derivative[0], rate_derivative[1], rate_derivative[2]
    h = dt * dt / 12.0
    wx = p + 0.5 * dt * pd + h * (qd * r - rd * q)
    wy = q + 0.5 * dt * qd + h * (rd * p - pd * r)
    wz = r + 0.5 * dt * rd + h * (pd * q - qd * p)
    hx, hy, hz = 0.5 * dt * wx, 0.5 * dt * wy, 0.5 * dt * wz
    angle = np.sqrt(hx * hx + hy * hy + hz * hz)
    scale = np.sin(angle) / angle if angle > 1e-300 else 1.0
    e0, e1, e2, e3 = np.cos(angle), scale * hx, scale * hy, scale * hz
    a0, a1, a2, a3 = y[6], y[7], y[8], y[9]
    y[6] = a0 * e0 - a1 * e1 - a2 * e2 - a3 * e3
    y[7] = a0 * e1 + a1 * e0 + a2 * e3 - a3 * e2
    y[8] = a0 * e2 - a1 * e3 + a2 * e0 + a3 * e1
    y[9] = a0 * e3 + a1 * e2 - a2 * e1 + a3 * e0


@numba.njit(cache=True, error_model="numpy")
def _seen_deviation(t, y, args, x, f, dt):
    """Evaluate at ``y`` with the 13.4 deviation the autopilot sees: the running sum so far
    plus this frame's cross-track rate times ``dt`` (the first pass gives that rate)."""
    vp = args[1]
    if vp[daveml_step.VP_OFFSET_ON] == 0.0:
        _derivative(t, y, args, x, f)
        return
    kept = y[13]
    _derivative(t, y, args, x, f)
    y[13] = kept + dt * f[13]
    _derivative(t, y, args, x, f)
    y[13] = kept


@numba.njit(cache=True, error_model="numpy")
def simulate_sim05(x0, dt, n_steps, record_every, args):
    """sim_05's propagation (module docstring) from our kernel state ``x0`` (14 elements).

    Returns (states, aux) at t = 0 and every ``record_every`` frames, states in our kernel's
    layout (:mod:`highalpha.sim.daveml_step`) so that the outputs convert as ours do.
    """
    params, vp = args[0], args[1]
    hold, aux, force, moment = args[7], args[8], args[9], args[10]
    omega = params[P_OMEGA]
    y = np.empty(_N)
    b = dcm_elements(x0[6], x0[7], x0[8], x0[9])  # C_be = C_bi at t = 0 (ECI = ECEF then)
    y[0], y[1], y[2] = x0[0], x0[1], x0[2]
    u, v, w = x0[3], x0[4], x0[5]
    y[3] = b[0] * u + b[3] * v + b[6] * w - omega * x0[1]
    y[4] = b[1] * u + b[4] * v + b[7] * w + omega * x0[0]
    y[5] = b[2] * u + b[5] * v + b[8] * w
    for i in range(6, 14):
        y[i] = x0[i]
    n_records = n_steps // record_every + 1
    states = np.empty((n_records, _N))
    auxes = np.empty((n_records, daveml_step.N_AUX))
    x = np.empty(_N)
    f = np.empty(_N)
    previous = np.empty(_N)
    hold[daveml_step.H_T] = 0.0
    hold[daveml_step.H_OFFSET_ACTIVE] = 0.0
    sas, autopilot = vp[daveml_step.VP_SAS], vp[daveml_step.VP_AP]
    if vp[daveml_step.VP_ENGAGE_AFTER_START] != 0.0:
        vp[daveml_step.VP_SAS] = 0.0
        vp[daveml_step.VP_AP] = 0.0
    _kernel_state(0.0, y, params, x)
    daveml_step.evaluate_vehicle(0.0, x, args, force, moment, aux)
    vp[daveml_step.VP_SAS], vp[daveml_step.VP_AP] = sas, autopilot
    states[0] = x
    auxes[0] = aux
    record = 1
    for step in range(n_steps):
        t = step * dt
        hold[daveml_step.H_T] = t
        # sim_05 applies the 13.4 offset at the first frame after its time (module docstring).
        if (
            vp[daveml_step.VP_OFFSET_ON] != 0.0
            and hold[daveml_step.H_OFFSET_ACTIVE] == 0.0
            and t > vp[daveml_step.VP_OFFSET_STEP_T] + daveml_step.STEP_TIME_TOLERANCE_S
        ):
            y[13] += vp[daveml_step.VP_OFFSET_STEP]
            hold[daveml_step.H_OFFSET_ACTIVE] = 1.0
        _seen_deviation(t, y, args, x, f, dt)
        if step == 0:
            previous[:] = f
        _buss2(y, f[10:13], dt)
        for i in range(10, 13):
            y[i] += dt * (1.5 * f[i] - 0.5 * previous[i])
        for i in range(3):
            old = y[3 + i]
            y[3 + i] += dt * (1.5 * f[3 + i] - 0.5 * previous[3 + i])
            y[i] += 0.5 * dt * (old + y[3 + i])
        y[13] += dt * f[13]  # the running sum
        previous[:] = f
        if (step + 1) % record_every == 0:
            t_next = (step + 1) * dt
            hold[daveml_step.H_T] = t_next
            _seen_deviation(t_next, y, args, x, f, dt)
            states[record] = x
            auxes[record] = aux
            record += 1
    return states, auxes


def sim05_emulation(
    flight: CaseFlight, duration_s: float | None = None, frame_s: float = SIM05_FRAME_S
) -> SimulationResult:
    """``flight``'s models propagated as sim_05 propagates them (same trim), 0.1 s rows.

    ``frame_s`` is sim_05's frame: 0.01 s in the F-16 cases, 0.002 s in cases 1-10.

    Raises
    ------
    ValueError
        For a run that is not a whole number of 0.1 s rows, or a frame that does not divide
        0.1 s.
    """
    record = 0.1 / frame_s
    if frame_s <= 0.0 or abs(record - round(record)) > 1e-9:
        raise ValueError(f"dt must divide 0.1 s into whole steps, got {frame_s!r}")
    emulation = flight_variant(flight, dt=float(frame_s))
    if flight.case.is_f16:
        # The trim does not depend on the integrator; one solution serves both runs.
        emulation.trim_result = flight.trim_result or flight.trim()
    duration = flight.case.duration_s if duration_s is None else float(duration_s)
    rows = duration / 0.1
    if abs(rows - round(rows)) > 1e-9:
        raise ValueError(f"duration must be a whole number of 0.1 s rows, got {duration!r}")
    state0, args = emulation.kernel_inputs()
    every = emulation.record_every
    n_frames = round(duration / frame_s)
    states, aux = simulate_sim05(state0, frame_s, n_frames, every, args)
    times = np.arange(states.shape[0]) * 0.1
    run = daveml_history(
        np.arange(states.shape[0]) * every,
        frame_s,
        states,
        aux,
        {"propagation": "sim_05", "record_every": every, "dt_s": float(frame_s)},
    )
    columns = nesc_columns(times, run.states(), run, flight.earth)
    return SimulationResult(
        case=flight.case,
        history=result_history(columns, flight.case),
        run=run,
        trim=emulation.trim_result,
    )
