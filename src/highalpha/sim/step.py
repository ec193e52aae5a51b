"""The compiled simulation: one step kernel for the FCS, engine, thrust, aerodynamics and 6-DOF.

One module, although long (a compiled kernel): its pieces are the small functions of one time
step, read in the order the step runs them; split, one step would be spread over files. Those of
every RK4 stage are inlined into the kernel by numba (``inline="always"``); those run once per
step (the FCS step and its inputs, the record, the failure record) are compiled once and called,
which cuts the first compilation by a quarter at no measured cost per step
(``docs/validation/cold_start.md``).

One time step of ``dt`` (the simulation and FCS rate) for one vehicle:

1. **Inputs** of step ``k`` are read from the input table (row ``k``, zero-order hold): pilot
   inputs (stick, pedal, throttle, nozzle and speed-brake commands) and surface inputs.
2. **Stage 1 derivative** at ``(t_k, x_k)`` with the surfaces at ``t_k``: it gives the RK4 slope
   ``k1`` *and* the sensors (air data, rates, load factors) the FCS samples, and the record of
   ``t_k`` (so every channel of a record row is consistent with that row's state).
3. **FCS** (``fcs_step``, discrete at the simulation rate): surface commands held over the step
   (zero-order hold), actuator positions at ``t_(k+1)`` from the FCS's exact rate- and
   position-limited lag. Surface inputs, with the FCS on, are added to the commands (a programmed
   test input at the actuator, as flight-test excitation is injected) and the actuators re-run.
4. **RK4 stages 2-4**: the surfaces at ``t_k + dt/2`` are by default the mean of the exact
   positions at ``t_k`` and ``t_(k+1)`` (``STAGE_LINEAR``: a recorded surface history then
   replays the flight to round-off), or the exact actuator solution (``STAGE_EXACT``; it differs
   by at most ``(dt/tau)^2/8`` of the actuator error, 0.3 % at 120 Hz). The engine power level is
   the 14th RK4 state; throttle is held over the step.

With the FCS bypassed (``MODE_SURFACES``) the surface positions come from the input table at
``t_k`` and ``t_(k+1)`` (linear in between) and the FCS does not run. Model channels (a
vehicle's own surfaces and other model inputs, :data:`~highalpha.sim.layout.IN_CHANNEL_BASE`) are
read the same way in either mode: their rows ``k`` and ``k+1``, linear in between. With recorded
propulsion the first six channels are the propulsive force and its moment about the c.g., which
replace the engine tables, power lag and nozzle.

The derivative: air-relative motion and altitude from the Earth model, US 1976 atmosphere, flow
angles (:func:`_air_data`), every aerodynamic component through
:func:`highalpha.aero.kernel.evaluate_block` (moments about the flight c.g.; the model transfers
x, this step adds the moment of a lateral/vertical c.g. offset), net thrust from the engine
tables and power level, the vectored-thrust force and moment (signs of
:mod:`highalpha.aircraft.thrust_vectoring`), then the Earth model's rigid-body equations
(:func:`_finish_derivative`).

Earth models are selected at run time by an integer (:data:`~highalpha.sim.layout.EARTH_FLAT`,
:data:`~highalpha.sim.layout.EARTH_WGS84`) so one cached compilation serves both; another model
plugs in as one more branch in :func:`_air_motion` and :func:`_rigid_body`.

One kernel, vehicles in lockstep groups
---------------------------------------
:func:`simulate_kernel` takes the vehicles of a run in groups (one group per ``prange``
iteration; a single run is one group of one) and steps each group in lockstep: at every RK stage
the air data of all its vehicles are computed, their aerodynamics are one column-wise
:func:`~highalpha.aero.kernel.evaluate_block` (each expression, table search and component one
tight loop over the group), then forces, equations of motion and, after the first stage, the
FCS and the records, vehicle by vehicle. Every vehicle's arithmetic is the same whatever the
group, so results do not depend on the grouping (tests hold batches equal to single runs).

What the measurements behind this layout showed (``benchmarks/bench_sim.py``; cycle counts of
the kernel's sections, one thread, F-16 batch of 50 in one group, per vehicle and RK4 step of
about 1.7 us: aerodynamics 0.85 us (210 ns per evaluation), air data and atmosphere 0.29 us,
forces, engine and equations of motion 0.29 us, FCS 0.21 us, records 0.03 us):

- The time loop counts references only for the row views of a recorded step. Each count is an
  atomic instruction (2-8 ns here, and on the shared aerodynamic tables the two cores' counts
  contend), and numba counted the arrays of the tables' named tuples at every call and in the block
  kernel's loops, and every row view of a vehicle. So the functions the loop calls allocate nothing
  and are compiled without reference counting (``_nrt=False``), and the loop indexes the group's
  two-dimensional arrays, copies a vehicle's parameters into a work vector and passes arrays one by
  one, not in tuples: a batch 1.3-1.4 times and a single run 2.0-2.6 times as fast
  (``docs/validation/scale.md``). The time loop runs inside ``numba.prange``: it allocates its
  group's arrays, so it keeps reference counting, and in a parallel region numba counts the
  arguments' arrays less (the slice kernel of ``bench_sim``: 2.0 us a slice in a ``prange`` body,
  4.8 us in a plain loop).
- The block kernel is called, not inlined: inlined it made most of the step's first
  compilation (the step compiles in about a third of the time). A call costs about 1 us, which
  a single run (a group of one) pays at every stage and a batch spreads over its group; its
  cost per slice falls with the group size (1 slice 1.0 us, 10 about 0.35 us, 50 0.25 us): one
  group per thread by default.
- The aerodynamic components are evaluated at every stage (the totals need them) but stored only
  at the first stage of a recorded step.
- A table search starts from the cell the same vehicle had at the previous stage (it is almost
  always the same cell or the next): 25 % off the table searches.
- Per-vehicle vectors of the group are rows of two-dimensional arrays; the two passes of a stage
  copy a vehicle's state and air data into small one-dimensional work vectors, which the Earth
  model's functions take.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from highalpha.aero.kernel import evaluate_block, make_block_scratch
from highalpha.aircraft.engine import commanded_power, power_rate, thrust_from_tables
from highalpha.dynamics.atmosphere import us1976_us_kernel
from highalpha.dynamics.earth import (
    flat_earth_air_relative_motion,
    flat_earth_derivatives_into,
    wgs84_air_relative_motion,
    wgs84_derivatives_into,
    wgs84_euler_angles,
)
from highalpha.dynamics.rotations import euler_from_quaternion
from highalpha.fcs import layout as fcs_layout
from highalpha.fcs.actuators import actuator_step
from highalpha.fcs.f16_control_laws import fcs_step
from highalpha.sim import layout as sim_layout

_DEG = 180.0 / math.pi
_FT_S_PER_KT = 6076.115485564304 / 3600.0
# Sea level of the US 1976 standard in US units (for calibrated and equivalent airspeed).
_P0_PSF = 2116.2166236739372
_RHO0_SLUG_FT3 = 0.0023768924
_A0_FT_S = 1116.4499224539
# Air data (of :func:`_air_data`) that a stage keeps per vehicle between its two passes.
_N_AIR = sim_layout.AX_TEMPERATURE + 1  # AX_ALTITUDE .. AX_TEMPERATURE
_N_AIR_RATES = 3  # AX_P_AIR .. AX_R_AIR

__all__ = ["calibrated_airspeed_ft_s", "simulate_kernel"]


# --------------------------------------------------------------------------- small pieces
@numba.njit(cache=True, inline="always", error_model="numpy")
def _air_motion(earth_kind, x, earth_params):
    """``(altitude_ft, u, v, w, p, q, r)`` relative to the air mass (still air)."""
    if earth_kind == sim_layout.EARTH_WGS84:
        return wgs84_air_relative_motion(x, earth_params)
    return flat_earth_air_relative_motion(x, earth_params)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _rigid_body(earth_kind, x, force, moment, mass, inertia, engine_momentum, earth_params, out):
    if earth_kind == sim_layout.EARTH_WGS84:
        wgs84_derivatives_into(x, force, moment, mass, inertia, engine_momentum, earth_params, out)
    else:
        flat_earth_derivatives_into(
            x, force, moment, mass, inertia, engine_momentum, earth_params, out
        )


@numba.njit(cache=True, error_model="numpy")
def calibrated_airspeed_ft_s(pressure_psf, mach):
    """Calibrated airspeed (ft/s) from static pressure and Mach (subsonic and Rayleigh pitot).

    Impact pressure ``qc = p ((1 + 0.2 M^2)^3.5 - 1)`` below Mach 1, Rayleigh's pitot formula
    above; then the sea-level-standard inversion, iterated on the supersonic branch.
    """
    if mach <= 1.0:
        qc = pressure_psf * ((1.0 + 0.2 * mach * mach) ** 3.5 - 1.0)
    else:
        m2 = mach * mach
        qc = pressure_psf * (166.92158 * m2**3.5 / (7.0 * m2 - 1.0) ** 2.5 - 1.0)
    ratio = qc / _P0_PSF
    if ratio <= 0.8929291:  # calibrated airspeed below the sea-level speed of sound
        return _A0_FT_S * math.sqrt(5.0 * ((ratio + 1.0) ** (2.0 / 7.0) - 1.0))
    mc = 1.0
    for _ in range(30):
        mc = 0.8812848 * math.sqrt((ratio + 1.0) * (1.0 - 1.0 / (7.0 * mc * mc)) ** 2.5)
    return _A0_FT_S * mc


# --------------------------------------------------------------------------- the derivative
@numba.njit(cache=True, inline="always", error_model="numpy")
def _air_data(x, earth_kind, earth_params, aux):
    """Altitude, air-relative motion, US 1976 atmosphere, airspeed, flow angles into ``aux``."""
    altitude, u, v, w, p_air, q_air, r_air = _air_motion(earth_kind, x, earth_params)
    temperature, pressure, density, sound, _ = us1976_us_kernel(altitude)
    airspeed = math.sqrt(u * u + v * v + w * w)
    aux[sim_layout.AX_ALTITUDE] = altitude
    aux[sim_layout.AX_V] = airspeed
    aux[sim_layout.AX_ALPHA] = math.atan2(w, u)
    aux[sim_layout.AX_BETA] = (
        math.asin(min(1.0, max(-1.0, v / airspeed))) if airspeed > 0.0 else 0.0
    )
    aux[sim_layout.AX_QBAR] = 0.5 * density * airspeed * airspeed
    aux[sim_layout.AX_MACH] = airspeed / sound
    aux[sim_layout.AX_PS] = pressure
    aux[sim_layout.AX_RHO] = density
    aux[sim_layout.AX_SOUND] = sound
    aux[sim_layout.AX_TEMPERATURE] = temperature
    aux[sim_layout.AX_P_AIR] = p_air
    aux[sim_layout.AX_Q_AIR] = q_air
    aux[sim_layout.AX_R_AIR] = r_air


@numba.njit(cache=True, inline="always", error_model="numpy")
def _simulation_variables(sim_vars, aux, surfaces, chan, xcg):
    """The quantities an aerodynamic-model input can read (``SV_*``, then the model channels)."""
    sim_vars[sim_layout.SV_ALPHA] = aux[sim_layout.AX_ALPHA] * _DEG
    sim_vars[sim_layout.SV_BETA] = aux[sim_layout.AX_BETA] * _DEG
    for i in range(fcs_layout.N_ACTUATORS):
        sim_vars[sim_layout.SV_SURFACE_BASE + i] = surfaces[i]
    sim_vars[sim_layout.SV_P] = aux[sim_layout.AX_P_AIR]
    sim_vars[sim_layout.SV_Q] = aux[sim_layout.AX_Q_AIR]
    sim_vars[sim_layout.SV_R] = aux[sim_layout.AX_R_AIR]
    sim_vars[sim_layout.SV_V] = aux[sim_layout.AX_V]
    sim_vars[sim_layout.SV_XCG] = xcg
    sim_vars[sim_layout.SV_MACH] = aux[sim_layout.AX_MACH]
    sim_vars[sim_layout.SV_QBAR] = aux[sim_layout.AX_QBAR]
    sim_vars[sim_layout.SV_ALTITUDE] = aux[sim_layout.AX_ALTITUDE]
    sim_vars[sim_layout.SV_RHO] = aux[sim_layout.AX_RHO]
    for i in range(chan.shape[0]):
        sim_vars[sim_layout.N_SIM_VARIABLES + i] = chan[i]


@numba.njit(cache=True, inline="always", error_model="numpy")
def _finish_derivative(
    x,
    surfaces,
    chan,
    throttle,
    vp,
    earth_kind,
    earth_params,
    totals,
    flags,
    engine_ints,
    engine_floats,
    force,
    moment,
    inertia,
    out,
    aux,
    by_products,
):
    """Forces and moments from the aerodynamic totals and the thrust, then the Earth model's EOM.

    ``aux`` holds the air data of :func:`_air_data` on entry and, with ``by_products``, every
    by-product on exit (the sensors and records need those of the first RK stage only).
    ``engine_ints`` and ``engine_floats`` are the packed thrust tables, ``force``, ``moment`` and
    ``inertia`` the vehicle's work vectors (``inertia`` filled by the caller), ``chan`` the model
    channels (with recorded propulsion, its six forces and moments first). Arrays come one by
    one, not in tuples: taking an array out of a tuple counts a reference (module docstring).
    """
    altitude = aux[sim_layout.AX_ALTITUDE]
    mach = aux[sim_layout.AX_MACH]
    fx_aero = 0.0
    fy_aero = 0.0
    fz_aero = 0.0
    l_aero = 0.0
    m_aero = 0.0
    n_aero = 0.0
    if vp[sim_layout.VP_AERO_ON] > 0.5:
        qs = aux[sim_layout.AX_QBAR] * vp[sim_layout.VP_S]
        fx_aero = qs * totals[0]
        fy_aero = qs * totals[1]
        fz_aero = qs * totals[2]
        # The build-up transfers the moments along x (xcg); a lateral or vertical c.g. offset from
        # the reference point adds (r_ref - r_cg) x F with only its y, z parts.
        cg_y = vp[sim_layout.VP_CG_Y]
        cg_z = vp[sim_layout.VP_CG_Z]
        l_aero = qs * vp[sim_layout.VP_B] * totals[3] - cg_y * fz_aero + cg_z * fy_aero
        m_aero = qs * vp[sim_layout.VP_CBAR] * totals[4] - cg_z * fx_aero
        n_aero = qs * vp[sim_layout.VP_B] * totals[5] + cg_y * fx_aero
        if vp[sim_layout.VP_TRANSFER_X] > 0.5:
            # a model without an xcg input gives moments about the reference point: the x part
            # of (r_ref - r_cg) x F as well
            cg_x = vp[sim_layout.VP_CG_X]
            m_aero += cg_x * fz_aero
            n_aero -= cg_x * fy_aero

    # propulsion: net thrust turned by the nozzle, moment about the c.g. (or recorded)
    power = x[sim_layout.X_POWER]
    thrust = 0.0
    if vp[sim_layout.VP_PROPULSION_RECORDED] > 0.5:
        on = 1.0 if vp[sim_layout.VP_THRUST_ON] > 0.5 else 0.0
        fx_t, fy_t, fz_t = on * chan[0], on * chan[1], on * chan[2]
        l_t, m_t, n_t = on * chan[3], on * chan[4], on * chan[5]
        thrust = fx_t
    else:
        if vp[sim_layout.VP_THRUST_ON] > 0.5:
            thrust = thrust_from_tables(power, altitude, mach, engine_ints, engine_floats)
        dp = surfaces[fcs_layout.A_NOZZLE_PITCH]
        dy = surfaces[fcs_layout.A_NOZZLE_YAW]
        if dp == 0.0 and dy == 0.0:
            ux, uy, uz = 1.0, 0.0, 0.0
        else:
            cdy = math.cos(dy / _DEG)
            ux = cdy * math.cos(dp / _DEG)
            uy = math.sin(dy / _DEG)
            uz = -cdy * math.sin(dp / _DEG)
        fx_t = thrust * ux
        fy_t = thrust * uy
        fz_t = thrust * uz
        rx = vp[sim_layout.VP_NOZZLE_X] - vp[sim_layout.VP_CG_X]
        ry = vp[sim_layout.VP_NOZZLE_Y] - vp[sim_layout.VP_CG_Y]
        rz = vp[sim_layout.VP_NOZZLE_Z] - vp[sim_layout.VP_CG_Z]
        l_t = ry * fz_t - rz * fy_t
        m_t = rz * fx_t - rx * fz_t
        n_t = rx * fy_t - ry * fx_t

    force[0] = fx_aero + fx_t
    force[1] = fy_aero + fy_t
    force[2] = fz_aero + fz_t
    moment[0] = l_aero + l_t
    moment[1] = m_aero + m_t
    moment[2] = n_aero + n_t
    _rigid_body(
        earth_kind,
        x,
        force,
        moment,
        vp[sim_layout.VP_MASS],
        inertia,
        vp[sim_layout.VP_ENGINE_MOMENTUM],
        earth_params,
        out,
    )
    power_command = commanded_power(throttle)
    out[sim_layout.X_POWER] = power_rate(power, power_command)
    if not by_products:
        return
    aux[sim_layout.AX_THRUST] = thrust
    aux[sim_layout.AX_FX] = force[0]
    aux[sim_layout.AX_FY] = force[1]
    aux[sim_layout.AX_FZ] = force[2]
    aux[sim_layout.AX_AERO_X] = fx_aero
    aux[sim_layout.AX_AERO_Y] = fy_aero
    aux[sim_layout.AX_AERO_Z] = fz_aero
    aux[sim_layout.AX_AERO_L] = l_aero
    aux[sim_layout.AX_AERO_M] = m_aero
    aux[sim_layout.AX_AERO_N] = n_aero
    aux[sim_layout.AX_THRUST_X] = fx_t
    aux[sim_layout.AX_THRUST_Y] = fy_t
    aux[sim_layout.AX_THRUST_Z] = fz_t
    aux[sim_layout.AX_THRUST_L] = l_t
    aux[sim_layout.AX_THRUST_M] = m_t
    aux[sim_layout.AX_THRUST_N] = n_t
    for k in range(6):
        aux[sim_layout.AX_CX + k] = totals[k]
    aux[sim_layout.AX_FLAGS] = flags
    aux[sim_layout.AX_POWER_COMMAND] = power_command


# --------------------------------------------------------------------------- sensors, records
@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _fill_sensors(sensors, x, aux, vp):
    """FCS sensors at the c.g.: flow angles (deg), gyro rates (rad/s), load factors (g), air."""
    weight = vp[sim_layout.VP_MASS] * vp[sim_layout.VP_G0]
    sensors[fcs_layout.SN_ALPHA_DEG] = aux[sim_layout.AX_ALPHA] * _DEG
    sensors[fcs_layout.SN_BETA_DEG] = aux[sim_layout.AX_BETA] * _DEG
    sensors[fcs_layout.SN_P_RAD_S] = x[10]
    sensors[fcs_layout.SN_Q_RAD_S] = x[11]
    sensors[fcs_layout.SN_R_RAD_S] = x[12]
    sensors[fcs_layout.SN_NZ_G] = -aux[sim_layout.AX_FZ] / weight
    sensors[fcs_layout.SN_NY_G] = aux[sim_layout.AX_FY] / weight
    sensors[fcs_layout.SN_QBAR_PSF] = aux[sim_layout.AX_QBAR]
    sensors[fcs_layout.SN_PS_PSF] = aux[sim_layout.AX_PS]
    sensors[fcs_layout.SN_MACH] = aux[sim_layout.AX_MACH]
    sensors[fcs_layout.SN_VT_FPS] = aux[sim_layout.AX_V]


@numba.njit(cache=True, error_model="numpy")
def _write_record(row, t, x, dx, aux, surfaces, chan, commands, pilot, fcs_out, fcs_ran, vp, earth):
    """Fill one record row (layout ``R_*``) from the stage-1 evaluation of a step."""
    earth_kind, earth_params = earth
    mass = vp[sim_layout.VP_MASS]
    g0 = vp[sim_layout.VP_G0]
    airspeed = aux[sim_layout.AX_V]
    alpha = aux[sim_layout.AX_ALPHA]
    beta = aux[sim_layout.AX_BETA]
    row[sim_layout.R_TIME] = t
    row[sim_layout.R_ALTITUDE] = aux[sim_layout.AX_ALTITUDE]
    row[sim_layout.R_V] = airspeed
    row[sim_layout.R_VTAS_KT] = airspeed / _FT_S_PER_KT
    row[sim_layout.R_VCAS_KT] = (
        calibrated_airspeed_ft_s(aux[sim_layout.AX_PS], aux[sim_layout.AX_MACH]) / _FT_S_PER_KT
    )
    row[sim_layout.R_VEAS_KT] = (
        airspeed * math.sqrt(aux[sim_layout.AX_RHO] / _RHO0_SLUG_FT3) / _FT_S_PER_KT
    )
    row[sim_layout.R_MACH] = aux[sim_layout.AX_MACH]
    row[sim_layout.R_QBAR] = aux[sim_layout.AX_QBAR]
    row[sim_layout.R_PS] = aux[sim_layout.AX_PS]
    row[sim_layout.R_RHO] = aux[sim_layout.AX_RHO]
    row[sim_layout.R_ALPHA] = alpha * _DEG
    row[sim_layout.R_BETA] = beta * _DEG
    u, v, w = x[3], x[4], x[5]
    ud, vd, wd = dx[3], dx[4], dx[5]
    uw2 = u * u + w * w
    row[sim_layout.R_ALPHA_DOT] = (u * wd - w * ud) / uw2 * _DEG
    vdot_total = (u * ud + v * vd + w * wd) / airspeed
    row[sim_layout.R_BETA_DOT] = (
        (airspeed * vd - v * vdot_total) / (airspeed * math.sqrt(uw2)) * _DEG
    )
    if earth_kind == sim_layout.EARTH_WGS84:
        phi, theta, psi = wgs84_euler_angles(x, earth_params)
    else:
        phi, theta, psi = euler_from_quaternion(x[6:10])
    row[sim_layout.R_PHI] = phi * _DEG
    row[sim_layout.R_THETA] = theta * _DEG
    row[sim_layout.R_PSI] = psi * _DEG
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(phi), math.cos(phi)
    hdot = u * st - v * sp * ct - w * cp * ct
    row[sim_layout.R_HDOT] = hdot
    row[sim_layout.R_GAMMA] = math.asin(min(1.0, max(-1.0, hdot / airspeed))) * _DEG
    for i in range(3):
        row[sim_layout.R_U + i] = x[3 + i]
        row[sim_layout.R_UDOT + i] = dx[3 + i]
        row[sim_layout.R_P + i] = x[10 + i]
        row[sim_layout.R_PDOT + i] = dx[10 + i]
    ax = aux[sim_layout.AX_FX] / mass
    ay = aux[sim_layout.AX_FY] / mass
    az = aux[sim_layout.AX_FZ] / mass
    row[sim_layout.R_AX] = ax
    row[sim_layout.R_AX + 1] = ay
    row[sim_layout.R_AX + 2] = az
    row[sim_layout.R_NX] = ax / g0
    row[sim_layout.R_NX + 1] = ay / g0
    row[sim_layout.R_NX + 2] = -az / g0
    # accelerometer at the sensor: f_cg + omega_dot x r + omega x (omega x r)
    rx = vp[sim_layout.VP_SENSOR_X] - vp[sim_layout.VP_CG_X]
    ry = vp[sim_layout.VP_SENSOR_Y] - vp[sim_layout.VP_CG_Y]
    rz = vp[sim_layout.VP_SENSOR_Z] - vp[sim_layout.VP_CG_Z]
    p, q, r = x[10], x[11], x[12]
    pd, qd, rd = dx[10], dx[11], dx[12]
    dot = p * rx + q * ry + r * rz
    omega2 = p * p + q * q + r * r
    axs = ax + (qd * rz - rd * ry) + (p * dot - rx * omega2)
    ays = ay + (rd * rx - pd * rz) + (q * dot - ry * omega2)
    azs = az + (pd * ry - qd * rx) + (r * dot - rz * omega2)
    row[sim_layout.R_AX_SENSOR] = axs
    row[sim_layout.R_AX_SENSOR + 1] = ays
    row[sim_layout.R_AX_SENSOR + 2] = azs
    row[sim_layout.R_NX_SENSOR] = axs / g0
    row[sim_layout.R_NX_SENSOR + 1] = ays / g0
    row[sim_layout.R_NX_SENSOR + 2] = -azs / g0
    for i in range(fcs_layout.N_ACTUATORS):
        row[sim_layout.R_SURFACE_BASE + i] = surfaces[i]
        row[sim_layout.R_COMMAND_BASE + i] = commands[i]
    row[sim_layout.R_PITCH_FORCE] = pilot[fcs_layout.I_PITCH_FORCE_LB]
    row[sim_layout.R_ROLL_FORCE] = pilot[fcs_layout.I_ROLL_FORCE_LB]
    row[sim_layout.R_PEDAL_FORCE] = pilot[fcs_layout.I_PEDAL_FORCE_LB]
    row[sim_layout.R_THROTTLE] = min(max(pilot[fcs_layout.I_THROTTLE], 0.0), 1.0)
    row[sim_layout.R_SPEED_BRAKE] = pilot[fcs_layout.I_SPEED_BRAKE_DEG]
    row[sim_layout.R_NOZZLE_PITCH_COMMAND] = pilot[fcs_layout.I_NOZZLE_PITCH_DEG]
    row[sim_layout.R_NOZZLE_YAW_COMMAND] = pilot[fcs_layout.I_NOZZLE_YAW_DEG]
    row[sim_layout.R_POWER] = x[sim_layout.X_POWER]
    row[sim_layout.R_POWER_COMMAND] = aux[sim_layout.AX_POWER_COMMAND]
    row[sim_layout.R_THRUST] = aux[sim_layout.AX_THRUST]
    for i in range(12):
        row[sim_layout.R_X_AERO + i] = aux[sim_layout.AX_AERO_X + i]
    for i in range(6):
        row[sim_layout.R_CX + i] = aux[sim_layout.AX_CX + i]
    cx = aux[sim_layout.AX_CX]
    cz = aux[sim_layout.AX_CX + 2]
    sa, ca = math.sin(alpha), math.cos(alpha)
    row[sim_layout.R_CL] = cx * sa - cz * ca
    row[sim_layout.R_CD] = -(cx * ca + cz * sa)
    row[sim_layout.R_AERO_FLAGS] = aux[sim_layout.AX_FLAGS]
    row[sim_layout.R_XCG] = vp[sim_layout.VP_XCG]
    row[sim_layout.R_WEIGHT] = vp[sim_layout.VP_WEIGHT]
    if fcs_ran:
        row[sim_layout.R_FCS_G_COMMAND] = fcs_out[fcs_layout.O_G_COMMAND]
        row[sim_layout.R_FCS_ALPHA_FILTERED] = fcs_out[fcs_layout.O_ALPHA_FILTERED_DEG]
        row[sim_layout.R_FCS_ALPHA_LIMITER] = fcs_out[fcs_layout.O_ALPHA_LIMITER_G]
        row[sim_layout.R_FCS_PITCH_ERROR] = fcs_out[fcs_layout.O_PITCH_ERROR_G]
        row[sim_layout.R_FCS_PITCH_INTEGRATOR] = fcs_out[fcs_layout.O_PITCH_INTEGRATOR_DEG]
        row[sim_layout.R_FCS_ROLL_RATE_COMMAND] = fcs_out[fcs_layout.O_ROLL_RATE_CMD_DEG_S]
        row[sim_layout.R_FCS_SPIN_MODE] = fcs_out[fcs_layout.O_SPIN_MODE]
        row[sim_layout.R_FCS_LEF_SCHEDULE] = fcs_out[fcs_layout.O_LEF_SCHEDULE_DEG]
    else:
        for i in range(sim_layout.R_FCS_G_COMMAND, sim_layout.R_FCS_LEF_SCHEDULE + 1):
            row[i] = np.nan
    for i in range(sim_layout.N_SIM_STATES):
        row[sim_layout.R_STATE_BASE + i] = x[i]
    for i in range(chan.shape[0]):
        row[sim_layout.N_RECORD_CHANNELS + i] = chan[i]


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _input_row(v, row, table, pilot, surface_in):
    """Pilot vector and surface inputs of one input-table row (set or add to the base values).

    ``table`` is ``(inputs, codes, modes, base_pilot, base_surfaces, mode)`` (kernel arguments).
    """
    inputs, codes, modes, base_pilot, base_surfaces, mode = table
    for i in range(fcs_layout.N_PILOT_INPUTS):
        pilot[i] = base_pilot[v, i]
    for i in range(fcs_layout.N_ACTUATORS):
        surface_in[i] = base_surfaces[v, i] if mode == sim_layout.MODE_SURFACES else 0.0
    for c in range(codes.shape[0]):
        code = codes[c]
        value = inputs[v, row, c]
        if code < sim_layout.IN_SURFACE_BASE:
            if modes[c] == sim_layout.INPUT_MODE_SET:
                pilot[code] = value
            else:
                pilot[code] += value
        elif code < sim_layout.IN_CHANNEL_BASE:
            j = code - sim_layout.IN_SURFACE_BASE
            if modes[c] == sim_layout.INPUT_MODE_SET:
                surface_in[j] = value
            else:
                surface_in[j] += value


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _channel_row(v, row, table, base_channels, chan):
    """Model channels of one input-table row (set or add to the vehicle's base values)."""
    inputs, codes, modes = table[0], table[1], table[2]
    for i in range(chan.shape[0]):
        chan[i] = base_channels[v, i]
    for c in range(codes.shape[0]):
        code = codes[c]
        if code >= sim_layout.IN_CHANNEL_BASE:
            j = code - sim_layout.IN_CHANNEL_BASE
            if modes[c] == sim_layout.INPUT_MODE_SET:
                chan[j] = inputs[v, row, c]
            else:
                chan[j] += inputs[v, row, c]


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _input_row_of(v, row, table, pilot, surface_in, j):
    """:func:`_input_row` into row ``j`` of the group's pilot and surface-input arrays."""
    _input_row(v, row, table, pilot[j], surface_in[j])


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _channel_row_of(v, row, table, base_channels, channels, which, j):
    """:func:`_channel_row` into ``channels[which, j]``."""
    _channel_row(v, row, table, base_channels, channels[which, j])


# --------------------------------------------------------------------------- one control step
@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _control_step(vehicle, j, k, settings, table, x, aux, vp, fcs_params, group, surfaces, work):
    """After the stage-1 derivative of step ``k``: FCS, test inputs, surfaces over the step.

    ``settings`` is ``(n_steps, run_fcs, stage_rule, dt, has_surface_inputs)``, ``table`` the
    input table of :func:`_input_row`; ``group`` is the group's ``(fcs states, pilot inputs,
    surface inputs, commands, FCS outputs)``, of which row ``j`` is the vehicle's;
    ``surfaces[0..2, j]`` the vehicle's surfaces at ``t_k`` (read), mid-step and ``t_(k+1)``
    (written).
    """
    n_steps, run_fcs, stage_rule, dt, has_surface_inputs = settings
    fp = fcs_params[vehicle]
    fs = group[0][j]
    pilot = group[1][j]
    surface_in = group[2][j]
    commands = group[3][j]
    fcs_out = group[4][j]
    sensors, pilot_next, surface_next = work[3], work[4], work[5]
    surf0 = surfaces[0, j]
    surf_mid = surfaces[1, j]
    surf1 = surfaces[2, j]
    half = 0.5 * dt
    if run_fcs:
        _fill_sensors(sensors, x, aux, vp)
        fcs_step(fs, fp, pilot, sensors, fcs_out)
        for i in range(fcs_layout.N_ACTUATORS):
            commands[i] = fcs_out[fcs_layout.O_COMMAND_BASE + i]
        if has_surface_inputs:
            # programmed test input added at the actuator: re-run those actuators exactly
            for i in range(fcs_layout.N_ACTUATORS):
                if surface_in[i] != 0.0:
                    commands[i] += surface_in[i]
                    base = fcs_layout.P_ACTUATOR_BASE + i * fcs_layout.ACTUATOR_PARAMETER_STRIDE
                    fs[fcs_layout.S_ACTUATOR_BASE + i] = actuator_step(
                        surf0[i],
                        commands[i],
                        fp[base + fcs_layout.AP_TAU],
                        fp[base + fcs_layout.AP_RATE],
                        fp[base + fcs_layout.AP_MIN],
                        fp[base + fcs_layout.AP_MAX],
                        dt,
                    )
        for i in range(fcs_layout.N_ACTUATORS):
            surf1[i] = fs[fcs_layout.S_ACTUATOR_BASE + i]
        if stage_rule == sim_layout.STAGE_EXACT:
            for i in range(fcs_layout.N_ACTUATORS):
                base = fcs_layout.P_ACTUATOR_BASE + i * fcs_layout.ACTUATOR_PARAMETER_STRIDE
                surf_mid[i] = actuator_step(
                    surf0[i],
                    commands[i],
                    fp[base + fcs_layout.AP_TAU],
                    fp[base + fcs_layout.AP_RATE],
                    fp[base + fcs_layout.AP_MIN],
                    fp[base + fcs_layout.AP_MAX],
                    half,
                )
        else:
            for i in range(fcs_layout.N_ACTUATORS):
                surf_mid[i] = 0.5 * (surf0[i] + surf1[i])
    else:
        for i in range(fcs_layout.N_ACTUATORS):
            commands[i] = surf0[i]
        if k < n_steps:
            _input_row(vehicle, k + 1, table, pilot_next, surface_next)
            for i in range(fcs_layout.N_ACTUATORS):
                surf1[i] = surface_next[i]
                surf_mid[i] = 0.5 * (surf0[i] + surf1[i])
        else:
            for i in range(fcs_layout.N_ACTUATORS):
                surf1[i] = surf0[i]
                surf_mid[i] = surf0[i]


@numba.njit(cache=True, inline="always", error_model="numpy")
def _all_finite(x, slope):
    for i in range(sim_layout.N_SIM_STATES):
        if not (np.isfinite(x[i]) and np.isfinite(slope[i])):
            return False
    return True


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _fail_records(records, components_out, vehicle, record, keep_components):
    for rec in range(record, records.shape[1]):
        for c in range(records.shape[2]):
            records[vehicle, rec, c] = np.nan
        if keep_components:
            for c in range(components_out.shape[2]):
                components_out[vehicle, rec, c] = np.nan


@numba.njit(cache=True, inline="always", error_model="numpy")
def _stage_state(stage, dt, x, slopes, j, xs):
    """RK4 stage state of vehicle ``j``: x, x + dt/2 k1, x + dt/2 k2, x + dt k3 (into ``xs``)."""
    if stage == 0:
        for i in range(sim_layout.N_SIM_STATES):
            xs[i] = x[j, i]
    elif stage == 1:
        for i in range(sim_layout.N_SIM_STATES):
            xs[i] = x[j, i] + 0.5 * dt * slopes[0, j, i]
    elif stage == 2:
        for i in range(sim_layout.N_SIM_STATES):
            xs[i] = x[j, i] + 0.5 * dt * slopes[1, j, i]
    else:
        for i in range(sim_layout.N_SIM_STATES):
            xs[i] = x[j, i] + dt * slopes[2, j, i]


@numba.njit(cache=True, inline="always", error_model="numpy")
def _advance(method, dt, x, slopes, previous, j, have_previous):
    """RK4 update of vehicle ``j``, or AB2 (forward Euler on the first step) from ``k1`` only."""
    if method == sim_layout.METHOD_RK4:
        sixth = dt / 6.0
        for i in range(sim_layout.N_SIM_STATES):
            x[j, i] += sixth * (
                slopes[0, j, i] + 2.0 * (slopes[1, j, i] + slopes[2, j, i]) + slopes[3, j, i]
            )
    else:
        if have_previous:
            for i in range(sim_layout.N_SIM_STATES):
                x[j, i] += dt * (1.5 * slopes[0, j, i] - 0.5 * previous[j, i])
        else:
            for i in range(sim_layout.N_SIM_STATES):
                x[j, i] += dt * slopes[0, j, i]
        for i in range(sim_layout.N_SIM_STATES):
            previous[j, i] = slopes[0, j, i]


# --------------------------------------------------------------------------- the time loop
@numba.njit(cache=True, parallel=True, error_model="numpy")
def simulate_kernel(
    aero_program,
    aero_build,
    aero_codes,
    aero_defaults,
    engine_tables,
    earth_kind,
    earth_params,
    vehicle_params,
    fcs_params,
    x0,
    fcs_state0,
    base_pilot,
    base_surfaces,
    base_channels,
    input_codes,
    input_modes,
    inputs,
    mode,
    stage_rule,
    method,
    dt,
    n_steps,
    record_every,
    records,
    components_out,
    final_x,
    final_fcs,
    status,
    group_size,
):
    """Simulate ``n_vehicles`` independent vehicles for ``n_steps`` steps of ``dt`` (parallel).

    Groups of ``group_size`` vehicles, one group per ``prange`` iteration, each stepped in
    lockstep with one block aerodynamic evaluation per RK stage (module docstring). The results
    of a vehicle do not depend on ``group_size``.

    Parameters
    ----------
    aero_program, aero_build
        ``model.compiled.program`` and ``.build`` (shared, read-only).
    aero_codes, aero_defaults
        Per aerodynamic-model input: the simulation variable (``SV_*``) that feeds it, or -1 for
        the constant default.
    engine_tables
        :attr:`highalpha.aircraft.engine.F16Engine.tables`: the idle, military and maximum
        thrust tables as one :class:`~highalpha.tables.TableSet`.
    earth_kind, earth_params
        ``EARTH_*`` and the Earth model's parameter vector.
    vehicle_params, fcs_params, x0, fcs_state0, base_pilot, base_surfaces
        One row per vehicle: ``VP_*`` vector, FCS parameter vector (sample time ``dt``), initial
        14 states, initial FCS state, base pilot inputs (trim; direct surface entries = trim),
        base surface positions (bypass mode).
    base_channels
        ``(n_vehicles, n_model_channels)``: model-channel values where the input table has none.
    input_codes, input_modes, inputs
        Input table columns: code (``IN_*``), ``INPUT_MODE_*``, values ``(n_vehicles,
        n_steps + 1, n_columns)`` on the simulation clock.
    mode, stage_rule, method
        ``MODE_FCS`` or ``MODE_SURFACES``; ``STAGE_LINEAR`` or ``STAGE_EXACT``; ``METHOD_RK4`` or
        ``METHOD_AB2``.
    dt, n_steps, record_every
        Step (s), number of steps, record every this many steps (from step 0).
    records, components_out
        ``(n_vehicles, n_records, N_RECORD_CHANNELS)`` and ``(n_vehicles, n_records or 0,
        n_components)``, filled.
    final_x, final_fcs, status
        End states (for continuing a run: the state at the last row and the FCS state entering
        that row's FCS step) and per-vehicle status: -1 completed, else the first
        step whose state or derivative was not finite (records from there on are NaN).
    group_size
        Vehicles per lockstep group (>= 1).
    """
    n_vehicles = x0.shape[0]
    n_columns = input_codes.shape[0]
    n_records = records.shape[1]
    keep_components = components_out.shape[1] > 0
    n_components = max(aero_build.component_table.shape[0], 1)
    n_aero_inputs = aero_codes.shape[0]
    n_fcs_states = fcs_state0.shape[1]
    n_stages = 4 if method == sim_layout.METHOD_RK4 else 1
    run_fcs = mode == sim_layout.MODE_FCS
    n_groups = (n_vehicles + group_size - 1) // group_size
    has_surface_inputs = False
    for c in range(n_columns):
        if sim_layout.IN_SURFACE_BASE <= input_codes[c] < sim_layout.IN_CHANNEL_BASE:
            has_surface_inputs = True
    n_chan = base_channels.shape[1]
    for group in numba.prange(n_groups):
        first = group * group_size
        m = min(n_vehicles, first + group_size) - first
        # The group: one row per vehicle.
        x = np.empty((m, sim_layout.N_SIM_STATES))
        fs = np.empty((m, n_fcs_states))
        for j in range(m):
            for i in range(sim_layout.N_SIM_STATES):
                x[j, i] = x0[first + j, i]
            for i in range(n_fcs_states):
                fs[j, i] = fcs_state0[first + j, i]
        slopes = np.empty((4, m, sim_layout.N_SIM_STATES))  # k1 .. k4
        previous = np.zeros((m, sim_layout.N_SIM_STATES))  # AB2: k1 of the step before
        stage_x = np.empty((m, sim_layout.N_SIM_STATES))
        stage_air = np.empty((m, _N_AIR + _N_AIR_RATES))
        pilot = np.empty((m, fcs_layout.N_PILOT_INPUTS))
        surface_in = np.empty((m, fcs_layout.N_ACTUATORS))
        surfaces = np.empty((3, m, fcs_layout.N_ACTUATORS))  # at t_k, mid-step, t_(k+1)
        channels = np.empty((3, m, n_chan))  # likewise, linear over the step
        commands = np.empty((m, fcs_layout.N_ACTUATORS))
        fcs_out = np.zeros((m, fcs_layout.N_OUTPUTS))
        throttle = np.empty(m)
        failed = np.zeros(m, np.bool_)
        aero_in = np.zeros((max(n_aero_inputs, 1), m))
        block_components = np.zeros((n_components, m))
        block_totals = np.zeros((6, m))
        block_flags = np.zeros(m, np.int64)
        scratch = make_block_scratch(aero_program, aero_build, m)
        # One vehicle's work vectors.
        xs = np.empty(sim_layout.N_SIM_STATES)
        slope = np.empty(sim_layout.N_SIM_STATES)
        aux = np.empty(sim_layout.N_AUX)
        surf = np.empty(fcs_layout.N_ACTUATORS)
        chan = np.empty(n_chan)
        totals = np.zeros(6)
        sim_vars = np.zeros(sim_layout.N_SIM_VARIABLES + n_chan)
        sensors = np.zeros(fcs_layout.N_SENSORS)
        surface_next = np.empty(fcs_layout.N_ACTUATORS)
        pilot_next = np.empty(fcs_layout.N_PILOT_INPUTS)
        inertia = np.empty(4)
        force = np.empty(3)
        moment = np.empty(3)
        vp = np.empty(vehicle_params.shape[1])  # the vehicle's parameters, copied (no view)
        work = (force, moment, inertia, sensors, pilot_next, surface_next)
        group_fcs = (fs, pilot, surface_in, commands, fcs_out)
        engine_ints = engine_tables.ints
        engine_floats = engine_tables.floats
        settings = (n_steps, run_fcs, stage_rule, dt, has_surface_inputs)
        # (built inside the parallel region: it cannot take tuples of arrays from outside)
        earth = (earth_kind, earth_params)
        table = (inputs, input_codes, input_modes, base_pilot, base_surfaces, mode)
        record = 0
        for j in range(m):
            status[first + j] = -1
            if n_chan > 0:
                _channel_row_of(first + j, 0, table, base_channels, channels, 2, j)
        for k in range(n_steps + 1):
            recording = k % record_every == 0 and record < n_records
            for j in range(m):
                if failed[j]:
                    continue
                _input_row_of(first + j, k, table, pilot, surface_in, j)
                throttle[j] = min(max(pilot[j, fcs_layout.I_THROTTLE], 0.0), 1.0)
                for i in range(fcs_layout.N_ACTUATORS):
                    surfaces[0, j, i] = (
                        fs[j, fcs_layout.S_ACTUATOR_BASE + i] if run_fcs else surface_in[j, i]
                    )
                if n_chan > 0:
                    # row k is the end of the step before (row 0 read before the loop)
                    for i in range(n_chan):
                        channels[0, j, i] = channels[2, j, i]
                    if k < n_steps:
                        _channel_row_of(first + j, k + 1, table, base_channels, channels, 2, j)
                    for i in range(n_chan):
                        channels[1, j, i] = 0.5 * (channels[0, j, i] + channels[2, j, i])
            for stage in range(n_stages):
                # surfaces of the stage: at t_k, mid-step (stages 2 and 3), at t_(k+1)
                which = 0 if stage == 0 else (1 if stage < 3 else 2)
                first_stage = stage == 0
                # pass 1: stage state, air data and aerodynamic inputs of every vehicle
                for j in range(m):
                    if failed[j]:
                        continue
                    _stage_state(stage, dt, x, slopes, j, xs)
                    _air_data(xs, earth_kind, earth_params, aux)
                    for i in range(sim_layout.N_SIM_STATES):
                        stage_x[j, i] = xs[i]
                    for i in range(_N_AIR):
                        stage_air[j, i] = aux[i]
                    for i in range(_N_AIR_RATES):
                        stage_air[j, _N_AIR + i] = aux[sim_layout.AX_P_AIR + i]
                    for i in range(fcs_layout.N_ACTUATORS):
                        surf[i] = surfaces[which, j, i]
                    for i in range(n_chan):
                        chan[i] = channels[which, j, i]
                    _simulation_variables(
                        sim_vars, aux, surf, chan, vehicle_params[first + j, sim_layout.VP_XCG]
                    )
                    for c in range(n_aero_inputs):
                        code = aero_codes[c]
                        aero_in[c, j] = sim_vars[code] if code >= 0 else aero_defaults[c]
                # the group's aerodynamics; components kept at the first stage of a record
                evaluate_block(
                    aero_program,
                    aero_build,
                    aero_in,
                    m,
                    block_components,
                    keep_components and first_stage and recording,
                    block_totals,
                    block_flags,
                    scratch,
                    True,
                )
                # pass 2: forces, equations of motion; after stage 1 the FCS and the records
                for j in range(m):
                    if failed[j]:
                        continue
                    v = first + j
                    for i in range(vp.shape[0]):
                        vp[i] = vehicle_params[v, i]
                    for i in range(sim_layout.N_SIM_STATES):
                        xs[i] = stage_x[j, i]
                    for i in range(_N_AIR):
                        aux[i] = stage_air[j, i]
                    for i in range(_N_AIR_RATES):
                        aux[sim_layout.AX_P_AIR + i] = stage_air[j, _N_AIR + i]
                    for i in range(fcs_layout.N_ACTUATORS):
                        surf[i] = surfaces[which, j, i]
                    for i in range(n_chan):
                        chan[i] = channels[which, j, i]
                    aero_on = vp[sim_layout.VP_AERO_ON] > 0.5
                    for c in range(6):
                        totals[c] = block_totals[c, j] if aero_on else 0.0
                    flags = float(block_flags[j]) if aero_on else 0.0
                    inertia[0] = vp[sim_layout.VP_IXX]
                    inertia[1] = vp[sim_layout.VP_IYY]
                    inertia[2] = vp[sim_layout.VP_IZZ]
                    inertia[3] = vp[sim_layout.VP_IXZ]
                    _finish_derivative(
                        xs,
                        surf,
                        chan,
                        throttle[j],
                        vp,
                        earth_kind,
                        earth_params,
                        totals,
                        flags,
                        engine_ints,
                        engine_floats,
                        force,
                        moment,
                        inertia,
                        slope,
                        aux,
                        first_stage,
                    )
                    for i in range(sim_layout.N_SIM_STATES):
                        slopes[stage, j, i] = slope[i]
                    if not first_stage:
                        continue
                    if not _all_finite(xs, slope):
                        failed[j] = True
                        status[v] = k
                        _fail_records(records, components_out, v, record, keep_components)
                        continue
                    if k == n_steps:
                        # The FCS state entering the last row's FCS step (its actuators at the
                        # last row's surfaces): a run continued from the final state and this
                        # FCS state repeats that step and is exactly the longer run.
                        for i in range(n_fcs_states):
                            final_fcs[v, i] = fs[j, i]
                    _control_step(
                        v, j, k, settings, table, xs, aux, vp, fcs_params, group_fcs, surfaces, work
                    )
                    if recording:
                        _write_record(
                            records[v, record],
                            k * dt,
                            xs,
                            slope,
                            aux,
                            surf,
                            chan,
                            commands[j],
                            pilot[j],
                            fcs_out[j],
                            run_fcs,
                            vp,
                            earth,
                        )
                        if keep_components:
                            for c in range(components_out.shape[2]):
                                components_out[v, record, c] = (
                                    block_components[c, j] if aero_on else 0.0
                                )
                if k == n_steps:
                    break
            if recording:
                record += 1
            if k == n_steps:
                break
            for j in range(m):
                if not failed[j]:
                    _advance(method, dt, x, slopes, previous, j, k > 0)
        for j in range(m):
            for i in range(sim_layout.N_SIM_STATES):
                final_x[first + j, i] = x[j, i]
            if failed[j]:  # where it stopped (the others are set at the last row)
                for i in range(n_fcs_states):
                    final_fcs[first + j, i] = fs[j, i]
