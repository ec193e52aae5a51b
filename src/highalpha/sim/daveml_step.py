"""The compiled step of a DAVE-ML vehicle: environment, DAVE-ML models, equations of motion.

One numba function, :func:`vehicle_derivative`, computes the time derivative of the state of a
:class:`~highalpha.sim.daveml_vehicle.DaveMLVehicle` (a sphere, a brick, a cannonball, the NESC
F-16) over a WGS-84 or spherical planet, and :func:`integrate` integrates it at a fixed step
(RK4, or AB2), recording every ``record_every`` steps. :func:`highalpha.sim.simulate` is the entry
point; :mod:`highalpha.sim.daveml_run` packs the parameter vector from the vehicle and the run.
Nothing in the loop calls Python: the aerodynamic, propulsion and control models run through the
compiled DAVE-ML entry point :func:`highalpha.daveml.compiled.evaluate_code` (each model's plan of
variables on the one expression evaluator and table lookup), called with each model's
:class:`~highalpha.daveml.compiled.Code` arrays and
:func:`~highalpha.daveml.compiled.make_workspace` scratch.

State (14 float64): the 13 elements of :data:`highalpha.dynamics.earth.WGS84_STATE` (ECEF
position ft, Earth-relative body velocity ft/s, body-from-ECEF quaternion, inertial body rates
rad/s), then the integrated lateral deviation from the base course (ft; the lateral-offset
command of the NESC F-16 autopilot).

Per derivative evaluation:

1. geodetic position (Bowring), local NED axes, body-from-NED direction cosines;
2. wind in NED (none, constant, or East wind linear in altitude), air-relative body velocity,
   true airspeed, angle of attack ``atan2(w, u)``, sideslip ``asin(v / V)``;
3. US 1976 atmosphere at the ellipsoidal height; Mach, dynamic pressure, equivalent airspeed;
4. body rates relative to inertial space (the state), to the Earth (minus the Earth rate) and to
   the local NED axes (minus the transport rate as well; radii of curvature of the ellipsoid);
5. the control model (F16_control or F16_gnc; memoryless) from the feedback and the commands,
   which are held over the RK4 step at their values at the start of the step;
6. aerodynamic coefficients: body-axis (F-16: CX, CY, CZ, Cl, Cm, Cn about the moment reference
   centre) or wind-axis drag/lift plus body side force (brick, cannonball); dimensional forces
   ``qbar S C``, moments ``qbar S (b, cbar, b) C``, moved to the centre of mass:
   ``M_cg = M_mrc + r_mrc x F`` with ``r_mrc = -(position of the CM relative to the MRC)``;
7. thrust (F16_prop) added at the centre of mass;
8. :func:`highalpha.dynamics.earth.wgs84_derivatives_into` (rotating ellipsoid, J2 gravity) and
   the lateral-deviation rate ``V_ground sin(course - base course)``.

The F-16 has no engine angular momentum in the NESC models (F16_prop.dml gives none).

:func:`evaluate_vehicle` and :func:`~highalpha.daveml.compiled.evaluate_code` allocate nothing and
are compiled without numba's reference counting (``_nrt=False``): called at every RK stage with
the tuple of every model's arrays, they counted those arrays with atomic instructions, which
made the F-16 cases 2.9 times as slow (``docs/validation/nesc.md``).
"""

from __future__ import annotations

import numba
import numpy as np

from highalpha.daveml.compiled import evaluate_code
from highalpha.dynamics.atmosphere import us1976_us_kernel
from highalpha.dynamics.earth import (
    P_A_FT,
    P_FLATTENING,
    P_OMEGA,
    geodetic_from_ecef,
    wgs84_derivatives_into,
)
from highalpha.dynamics.integrators import ab2_step, rk4_step, rk4_workspace
from highalpha.dynamics.rotations import euler_from_elements
from highalpha.units import KT_PER_FT_S

__all__ = [
    "AUX_CHANNELS",
    "N_AUX",
    "N_STATE",
    "STATE_NAMES",
    "derivative_at",
    "evaluate_vehicle",
    "integrate",
    "vehicle_derivative",
]

N_STATE = 14
I_LATERAL_OFFSET = 13
FT_S_TO_KT = KT_PER_FT_S

# --- Vehicle parameters (float64 vector) -------------------------------------------------------
VP_MASS, VP_IXX, VP_IYY, VP_IZZ, VP_IXZ = 0, 1, 2, 3, 4
VP_CM_X, VP_CM_Y, VP_CM_Z = 5, 6, 7  # centre of mass relative to the moment reference, body, ft
VP_AERO_KIND = 8  # AERO_*
VP_HAS_PROP = 9
VP_CONTROL_KIND = 10  # CONTROL_*
VP_AERO_RATES = 11  # RATES_*: which body rates the aerodynamic model sees
VP_CONTROL_RATES = 12  # RATES_*: which body rates the control law sees
VP_RHO0 = 13  # sea-level density for equivalent airspeed, slug/ft^3
VP_SAS, VP_AP, VP_CIRCLE_POLE = 14, 15, 16
VP_THROTTLE_TRIM, VP_LONG_TRIM = 17, 18
VP_AREA, VP_SPAN, VP_CHORD = 19, 20, 21  # reference geometry when the aero model has none
VP_WIND_KIND = 22  # WIND_*
VP_WIND_N, VP_WIND_E, VP_WIND_D = 23, 24, 25  # ft/s (constant wind, or East wind at the ref.)
VP_WIND_E_SLOPE, VP_WIND_REF_ALT = 26, 27  # (ft/s)/ft and ft, for the East shear
VP_KEAS_CMD, VP_KEAS_STEP_T, VP_KEAS_STEP = 28, 29, 30
VP_ALT_CMD, VP_ALT_STEP_T, VP_ALT_STEP = 31, 32, 33
VP_CHI_CMD, VP_CHI_STEP_T, VP_CHI_STEP = 34, 35, 36
VP_OFFSET_ON, VP_OFFSET_STEP_T, VP_OFFSET_STEP = 37, 38, 39
VP_PILOT_THROTTLE, VP_PILOT_LONG, VP_PILOT_LAT, VP_PILOT_PEDAL = 40, 41, 42, 43
VP_ENGAGE_AFTER_START = 44  # 1: the t = 0 row shows the trimmed vehicle, SAS/autopilot off
VP_INTEGRATOR = 45  # INTEGRATOR_*
N_VP = 46

INTEGRATOR_RK4, INTEGRATOR_AB2 = 0, 1

#: Step times are multiples of the integration step; ``k dt`` may round below them by an ulp.
STEP_TIME_TOLERANCE_S = 1e-9

# --- The hold vector (args[7]) ---------------------------------------------------------------
H_T = 0  # time the commands are evaluated at (start of the integration step), s
H_OFFSET_ACTIVE = 1  # 1 once the lateral-offset step has been applied
N_HOLD = 2

AERO_NONE, AERO_WIND_AXES, AERO_BODY_AXES = 0, 1, 2
CONTROL_NONE, CONTROL_F16, CONTROL_GNC = 0, 1, 2
RATES_INERTIAL, RATES_EARTH, RATES_NED = 0, 1, 2
WIND_CONSTANT, WIND_EAST_SHEAR = 1, 2  # VP_WIND_KIND 0: no wind

# --- Slots of the models' variables (int64 vector, -1: the model has no such variable) --------
# Aero inputs, then outputs (coefficients in the order X/D, Y, Z/L, roll, pitch, yaw), geometry.
SA_VT, SA_ALPHA, SA_BETA, SA_P, SA_Q, SA_R, SA_EL, SA_AIL, SA_RDR = range(9)
SA_C1, SA_C2, SA_C3, SA_C4, SA_C5, SA_C6, SA_AREA, SA_SPAN, SA_CHORD = range(9, 18)
SP_PWR, SP_ALT, SP_MACH, SP_FX, SP_FY, SP_FZ, SP_L, SP_M, SP_N = range(18, 27)
(
    SC_THROTTLE,
    SC_LONG,
    SC_LAT,
    SC_PEDAL,
    SC_SAS,
    SC_AP,
    SC_KEAS_CMD,
    SC_ALT_CMD,
    SC_LAT_OFFSET,
    SC_CHI_CMD,
    SC_CIRCLE,
    SC_LATITUDE,
    SC_LONGITUDE,
    SC_ALT,
    SC_VEQ,
    SC_ALPHA,
    SC_BETA,
    SC_PHI,
    SC_THETA,
    SC_PSI,
    SC_PB,
    SC_QB,
    SC_RB,
    SC_THROTTLE_TRIM,
    SC_LONG_TRIM,
    SC_EL,
    SC_AIL,
    SC_RDR,
    SC_PWR,
) = range(27, 56)
N_SLOTS = 56

# --- Auxiliary outputs (recorded with the state) ----------------------------------------------
(
    AX_TEMPERATURE,
    AX_PRESSURE,
    AX_DENSITY,
    AX_SOUND,
    AX_AIRSPEED,
    AX_ALPHA,
    AX_BETA,
    AX_MACH,
    AX_QBAR,
    AX_FX,
    AX_FY,
    AX_FZ,
    AX_L,
    AX_M,
    AX_N,
    AX_EL,
    AX_AIL,
    AX_RDR,
    AX_PWR,
    AX_THRUST_X,
    AX_VEQ_KT,
    AX_LAT_OFFSET,
    AX_LATITUDE,
    AX_LONGITUDE,
    AX_HEIGHT,
    AX_PHI,
    AX_THETA,
    AX_PSI,
    AX_VN,
    AX_VE,
    AX_VD,
    AX_PB_NED,
    AX_QB_NED,
    AX_RB_NED,
) = range(34)
N_AUX = 34

#: The state as :class:`highalpha.sim.History` names it (``state.<name>`` channels).
STATE_NAMES = (
    "x_ecef",
    "y_ecef",
    "z_ecef",
    "u",
    "v",
    "w",
    "q0",
    "q1",
    "q2",
    "q3",
    "p",
    "q",
    "r",
    "lateral_offset",
)

#: The auxiliary outputs as history channels: (name, unit, scale to that unit), AX_* order.
AUX_CHANNELS = (
    ("temperature", "degR", 1.0),
    ("ps", "lbf/ft^2", 1.0),
    ("rho", "slug/ft^3", 1.0),
    ("sound_speed", "ft/s", 1.0),
    ("V", "ft/s", 1.0),
    ("alpha", "deg", 180.0 / np.pi),
    ("beta", "deg", 180.0 / np.pi),
    ("mach", "1", 1.0),
    ("qbar", "lbf/ft^2", 1.0),
    ("X_aero", "lbf", 1.0),
    ("Y_aero", "lbf", 1.0),
    ("Z_aero", "lbf", 1.0),
    ("L_aero", "ft*lbf", 1.0),
    ("M_aero", "ft*lbf", 1.0),
    ("N_aero", "ft*lbf", 1.0),
    ("elevator", "deg", 1.0),
    ("aileron", "deg", 1.0),
    ("rudder", "deg", 1.0),
    ("power_lever", "%", 1.0),
    ("X_thrust", "lbf", 1.0),
    ("veas_kt", "kt", 1.0),
    ("lateral_deviation", "ft", 1.0),
    ("latitude", "deg", 180.0 / np.pi),
    ("longitude", "deg", 180.0 / np.pi),
    ("altitude", "ft", 1.0),
    ("phi", "deg", 180.0 / np.pi),
    ("theta", "deg", 180.0 / np.pi),
    ("psi", "deg", 180.0 / np.pi),
    ("v_north", "ft/s", 1.0),
    ("v_east", "ft/s", 1.0),
    ("v_down", "ft/s", 1.0),
    ("p_ned", "rad/s", 1.0),
    ("q_ned", "rad/s", 1.0),
    ("r_ned", "rad/s", 1.0),
)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _put(values, slot, x):
    if slot >= 0:
        values[slot] = x


@numba.njit(cache=True, inline="always", error_model="numpy")
def _get(values, slot, default):
    return values[slot] if slot >= 0 else default


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def evaluate_vehicle(t_hold, x, args, force, moment, aux):
    """Forces (lbf) and moments about the CM (ft lbf), body axes, and the auxiliary outputs.

    ``t_hold`` is the time the commands are evaluated at (start of the RK4 step). ``args`` is the
    tuple built by :meth:`highalpha.sim.daveml_vehicle.DaveMLVehicle.kernel_args`; see the module
    docstring.
    """
    params, vp, sl, codes, values, given, workspaces = args[:7]
    aero_code, prop_code, control_code = codes
    aero_values, prop_values, control_values = values
    aero_given, prop_given, control_given = given
    aero_work, prop_work, control_work = workspaces

    # 1. Position and attitude.
    latitude, longitude, height = geodetic_from_ecef(x[0], x[1], x[2], params)
    sl_, cl_ = np.sin(latitude), np.cos(latitude)
    so, co = np.sin(longitude), np.cos(longitude)
    # C_ne rows (NED from ECEF).
    n11, n12, n13 = -sl_ * co, -sl_ * so, cl_
    n21, n22, n23 = -so, co, 0.0
    n31, n32, n33 = -cl_ * co, -cl_ * so, -sl_
    q0, q1, q2, q3 = x[6], x[7], x[8], x[9]
    inv = 1.0 / (q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    e11 = (q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3) * inv
    e12 = 2.0 * (q1 * q2 + q0 * q3) * inv
    e13 = 2.0 * (q1 * q3 - q0 * q2) * inv
    e21 = 2.0 * (q1 * q2 - q0 * q3) * inv
    e22 = (q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3) * inv
    e23 = 2.0 * (q2 * q3 + q0 * q1) * inv
    e31 = 2.0 * (q1 * q3 + q0 * q2) * inv
    e32 = 2.0 * (q2 * q3 - q0 * q1) * inv
    e33 = (q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3) * inv
    # C_bn = C_be C_ne^T.
    b11 = e11 * n11 + e12 * n12 + e13 * n13
    b12 = e11 * n21 + e12 * n22 + e13 * n23
    b13 = e11 * n31 + e12 * n32 + e13 * n33
    b21 = e21 * n11 + e22 * n12 + e23 * n13
    b22 = e21 * n21 + e22 * n22 + e23 * n23
    b23 = e21 * n31 + e22 * n32 + e23 * n33
    b31 = e31 * n11 + e32 * n12 + e33 * n13
    b32 = e31 * n21 + e32 * n22 + e33 * n23
    b33 = e31 * n31 + e32 * n32 + e33 * n33
    phi, theta, psi = euler_from_elements(b11, b12, b13, b21, b22, b23, b33)
    u, v, w = x[3], x[4], x[5]
    v_n = b11 * u + b21 * v + b31 * w
    v_e = b12 * u + b22 * v + b32 * w
    v_d = b13 * u + b23 * v + b33 * w

    # 2. Wind and air-relative motion.
    wind_kind = vp[VP_WIND_KIND]
    wn, we, wd = 0.0, 0.0, 0.0
    if wind_kind == WIND_CONSTANT:
        wn, we, wd = vp[VP_WIND_N], vp[VP_WIND_E], vp[VP_WIND_D]
    elif wind_kind == WIND_EAST_SHEAR:
        we = vp[VP_WIND_E] + vp[VP_WIND_E_SLOPE] * (height - vp[VP_WIND_REF_ALT])
    ua = u - (b11 * wn + b12 * we + b13 * wd)
    va = v - (b21 * wn + b22 * we + b23 * wd)
    wa = w - (b31 * wn + b32 * we + b33 * wd)
    airspeed = np.sqrt(ua * ua + va * va + wa * wa)
    alpha = np.arctan2(wa, ua)
    beta = np.arcsin(min(1.0, max(-1.0, va / airspeed))) if airspeed > 0.0 else 0.0

    # 3. Atmosphere and air data.
    temperature, pressure, density, sound, _mu = us1976_us_kernel(height)
    mach = airspeed / sound
    qbar = 0.5 * density * airspeed * airspeed
    veq_kt = airspeed * np.sqrt(density / vp[VP_RHO0]) * FT_S_TO_KT

    # 4. Body rates: inertial (state), relative to the Earth, relative to local NED.
    p_i, q_i, r_i = x[10], x[11], x[12]
    omega = params[P_OMEGA]
    p_e = p_i - e13 * omega
    q_e = q_i - e23 * omega
    r_e = r_i - e33 * omega
    a = params[P_A_FT]
    f = params[P_FLATTENING]
    e2 = f * (2.0 - f)
    den = 1.0 - e2 * sl_ * sl_
    normal_radius = a / np.sqrt(den)
    meridian_radius = a * (1.0 - e2) / (den * np.sqrt(den))
    rho_n = v_e / (normal_radius + height)
    rho_e = -v_n / (meridian_radius + height)
    rho_d = -v_e * (sl_ / cl_) / (normal_radius + height)
    p_n = p_e - (b11 * rho_n + b12 * rho_e + b13 * rho_d)
    q_n = q_e - (b21 * rho_n + b22 * rho_e + b23 * rho_d)
    r_n = r_e - (b31 * rho_n + b32 * rho_e + b33 * rho_d)

    # 5. Commands (held over the RK4 step) and the control model.
    t_cmd = t_hold + STEP_TIME_TOLERANCE_S
    keas_cmd = vp[VP_KEAS_CMD] + (vp[VP_KEAS_STEP] if t_cmd >= vp[VP_KEAS_STEP_T] else 0.0)
    alt_cmd = vp[VP_ALT_CMD] + (vp[VP_ALT_STEP] if t_cmd >= vp[VP_ALT_STEP_T] else 0.0)
    chi_cmd = vp[VP_CHI_CMD] + (vp[VP_CHI_STEP] if t_cmd >= vp[VP_CHI_STEP_T] else 0.0)
    # The lateral deviation is a state: zero until the offset step, then the step plus the
    # integrated cross-track velocity (see :func:`integrate`).
    lateral_offset = x[I_LATERAL_OFFSET]
    el, ail, rdr, pwr = 0.0, 0.0, 0.0, 0.0
    control_kind = vp[VP_CONTROL_KIND]
    if control_kind != CONTROL_NONE:
        rates = vp[VP_CONTROL_RATES]
        if rates == RATES_NED:
            pb, qb, rb = p_n, q_n, r_n
        elif rates == RATES_EARTH:
            pb, qb, rb = p_e, q_e, r_e
        else:
            pb, qb, rb = p_i, q_i, r_i
        cv = control_values
        _put(cv, sl[SC_THROTTLE], vp[VP_PILOT_THROTTLE])
        _put(cv, sl[SC_LONG], vp[VP_PILOT_LONG])
        _put(cv, sl[SC_LAT], vp[VP_PILOT_LAT])
        _put(cv, sl[SC_PEDAL], vp[VP_PILOT_PEDAL])
        _put(cv, sl[SC_SAS], vp[VP_SAS])
        _put(cv, sl[SC_AP], vp[VP_AP])
        _put(cv, sl[SC_KEAS_CMD], keas_cmd)
        _put(cv, sl[SC_ALT_CMD], alt_cmd)
        _put(cv, sl[SC_LAT_OFFSET], lateral_offset)
        _put(cv, sl[SC_CHI_CMD], chi_cmd)
        _put(cv, sl[SC_CIRCLE], vp[VP_CIRCLE_POLE])
        _put(cv, sl[SC_LATITUDE], np.degrees(latitude))
        _put(cv, sl[SC_LONGITUDE], np.degrees(longitude))
        _put(cv, sl[SC_ALT], height)
        _put(cv, sl[SC_VEQ], veq_kt)
        _put(cv, sl[SC_ALPHA], np.degrees(alpha))
        _put(cv, sl[SC_BETA], np.degrees(beta))
        _put(cv, sl[SC_PHI], np.degrees(phi))
        _put(cv, sl[SC_THETA], np.degrees(theta))
        _put(cv, sl[SC_PSI], np.degrees(psi))
        _put(cv, sl[SC_PB], pb)
        _put(cv, sl[SC_QB], qb)
        _put(cv, sl[SC_RB], rb)
        _put(cv, sl[SC_THROTTLE_TRIM], vp[VP_THROTTLE_TRIM])
        _put(cv, sl[SC_LONG_TRIM], vp[VP_LONG_TRIM])
        evaluate_code(
            control_code[0], control_code[1], cv, control_given, control_work[0], control_work[1]
        )
        el = _get(cv, sl[SC_EL], 0.0)
        ail = _get(cv, sl[SC_AIL], 0.0)
        rdr = _get(cv, sl[SC_RDR], 0.0)
        pwr = _get(cv, sl[SC_PWR], 0.0)

    # 6. Aerodynamics.
    fx, fy, fz, ml, mm, mn = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    aero_kind = vp[VP_AERO_KIND]
    if aero_kind != AERO_NONE and qbar > 0.0:
        rates = vp[VP_AERO_RATES]
        if rates == RATES_NED:
            pa, qa, ra = p_n, q_n, r_n
        elif rates == RATES_EARTH:
            pa, qa, ra = p_e, q_e, r_e
        else:
            pa, qa, ra = p_i, q_i, r_i
        av = aero_values
        _put(av, sl[SA_VT], airspeed)
        _put(av, sl[SA_ALPHA], np.degrees(alpha))
        _put(av, sl[SA_BETA], np.degrees(beta))
        _put(av, sl[SA_P], pa)
        _put(av, sl[SA_Q], qa)
        _put(av, sl[SA_R], ra)
        _put(av, sl[SA_EL], el)
        _put(av, sl[SA_AIL], ail)
        _put(av, sl[SA_RDR], rdr)
        evaluate_code(aero_code[0], aero_code[1], av, aero_given, aero_work[0], aero_work[1])
        area = _get(av, sl[SA_AREA], vp[VP_AREA])
        span = _get(av, sl[SA_SPAN], vp[VP_SPAN])
        chord = _get(av, sl[SA_CHORD], vp[VP_CHORD])
        c1 = _get(av, sl[SA_C1], 0.0)
        c2 = _get(av, sl[SA_C2], 0.0)
        c3 = _get(av, sl[SA_C3], 0.0)
        qs = qbar * area
        if aero_kind == AERO_BODY_AXES:
            fx, fy, fz = qs * c1, qs * c2, qs * c3
        else:
            # Drag along -V, lift perpendicular to V in the body x-z plane, side force along y.
            drag, side, lift = c1, c2, c3
            ca, sa = np.cos(alpha), np.sin(alpha)
            fx = qs * (-drag * ua / airspeed + lift * sa)
            fy = qs * (-drag * va / airspeed + side)
            fz = qs * (-drag * wa / airspeed - lift * ca)
        ml = qs * span * _get(av, sl[SA_C4], 0.0)
        mm = qs * chord * _get(av, sl[SA_C5], 0.0)
        mn = qs * span * _get(av, sl[SA_C6], 0.0)
        # About the centre of mass: r = MRC - CM = -(CM relative to MRC).
        rx, ry, rz = -vp[VP_CM_X], -vp[VP_CM_Y], -vp[VP_CM_Z]
        ml += ry * fz - rz * fy
        mm += rz * fx - rx * fz
        mn += rx * fy - ry * fx

    # 7. Propulsion.
    tx, ty, tz, tl, tm, tn = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if vp[VP_HAS_PROP] != 0.0:
        pv = prop_values
        _put(pv, sl[SP_PWR], pwr)
        _put(pv, sl[SP_ALT], height)
        _put(pv, sl[SP_MACH], mach)
        evaluate_code(prop_code[0], prop_code[1], pv, prop_given, prop_work[0], prop_work[1])
        tx = _get(pv, sl[SP_FX], 0.0)
        ty = _get(pv, sl[SP_FY], 0.0)
        tz = _get(pv, sl[SP_FZ], 0.0)
        tl = _get(pv, sl[SP_L], 0.0)
        tm = _get(pv, sl[SP_M], 0.0)
        tn = _get(pv, sl[SP_N], 0.0)

    force[0], force[1], force[2] = fx + tx, fy + ty, fz + tz
    moment[0], moment[1], moment[2] = ml + tl, mm + tm, mn + tn

    aux[AX_TEMPERATURE] = temperature
    aux[AX_PRESSURE] = pressure
    aux[AX_DENSITY] = density
    aux[AX_SOUND] = sound
    aux[AX_AIRSPEED] = airspeed
    aux[AX_ALPHA] = alpha
    aux[AX_BETA] = beta
    aux[AX_MACH] = mach
    aux[AX_QBAR] = qbar
    aux[AX_FX], aux[AX_FY], aux[AX_FZ] = fx, fy, fz
    aux[AX_L], aux[AX_M], aux[AX_N] = ml, mm, mn
    aux[AX_EL], aux[AX_AIL], aux[AX_RDR], aux[AX_PWR] = el, ail, rdr, pwr
    aux[AX_THRUST_X] = tx
    aux[AX_VEQ_KT] = veq_kt
    aux[AX_LAT_OFFSET] = lateral_offset
    aux[AX_LATITUDE], aux[AX_LONGITUDE], aux[AX_HEIGHT] = latitude, longitude, height
    aux[AX_PHI], aux[AX_THETA], aux[AX_PSI] = phi, theta, psi
    aux[AX_VN], aux[AX_VE], aux[AX_VD] = v_n, v_e, v_d
    aux[AX_PB_NED], aux[AX_QB_NED], aux[AX_RB_NED] = p_n, q_n, r_n


@numba.njit(cache=True, inline="always", error_model="numpy")
def vehicle_derivative(t, x, args, out):
    """RK4 derivative: ``args`` as :func:`evaluate_vehicle` plus (hold, aux, force, moment)."""
    params, vp = args[0], args[1]
    hold, aux, force, moment, inertia = args[7], args[8], args[9], args[10], args[11]
    evaluate_vehicle(hold[H_T], x, args, force, moment, aux)
    wgs84_derivatives_into(x, force, moment, vp[VP_MASS], inertia, 0.0, params, out)
    if vp[VP_OFFSET_ON] != 0.0 and hold[H_OFFSET_ACTIVE] != 0.0:
        v_n, v_e = aux[AX_VN], aux[AX_VE]
        course = np.arctan2(v_e, v_n)
        out[I_LATERAL_OFFSET] = np.sqrt(v_n * v_n + v_e * v_e) * np.sin(
            course - np.radians(vp[VP_CHI_CMD])
        )
    else:
        out[I_LATERAL_OFFSET] = 0.0


@numba.njit(cache=True, error_model="numpy")
def derivative_at(t_hold, x, args):
    """State derivative and auxiliary outputs at one state (for trimming and tests)."""
    out = np.empty(x.size)
    args[7][H_T] = t_hold
    vehicle_derivative(t_hold, x, args, out)
    return out, args[8].copy()


@numba.njit(cache=True, inline="always")
def _recorded(step, record_every, window):
    phase = step % record_every
    return phase <= window or phase >= record_every - window


@numba.njit(cache=True, error_model="numpy")
def integrate(x0, dt, n_steps, record_every, window, args):
    """Integrate at a fixed step; returns (states, aux) at t = 0 and every ``record_every`` steps.

    With ``window > 0`` the ``window`` steps on either side of each recorded step are recorded
    too (the rows are then the steps ``k record_every + j``, ``|j| <= window``, in time order,
    within the run): the trajectory within a frame of each row (to compare with tools that
    locate events to one frame).

    The integrator is ``VP_INTEGRATOR``: classical RK4, or the second-order Adams-Bashforth
    method started with one Euler step.

    With ``VP_ENGAGE_AFTER_START`` set, the t = 0 row is evaluated with the stability
    augmentation and autopilot off: the trimmed initial condition, as sim_05 records it (the
    laws act from the first step on). Commands are held over each step at their value at its
    start (``args[7][H_T]``), so a step command at a multiple of ``dt`` acts exactly from that
    time on, and the row recorded at that time shows the outputs under the new command (as the
    NESC reference tools record case 13.1 at 5.0 s). The lateral offset is different: it is a
    step of the lateral-deviation *state* (zero until then), applied at the start of the first
    step at or after its time, after the row of that time has been recorded (the tools' 20 s
    rows of case 13.4 show the aircraft before the offset acts).
    """
    n = x0.size
    n_records = 1
    for step in range(1, n_steps + 1):
        if _recorded(step, record_every, window):
            n_records += 1
    states = np.empty((n_records, n))
    auxes = np.empty((n_records, N_AUX))
    x = x0.copy()
    workspace = rk4_workspace(n)
    previous = np.zeros(n)
    hold, aux, force, moment = args[7], args[8], args[9], args[10]
    hold[H_T] = 0.0
    hold[H_OFFSET_ACTIVE] = 0.0
    vp = args[1]
    adams = vp[VP_INTEGRATOR] == INTEGRATOR_AB2
    sas, autopilot = vp[VP_SAS], vp[VP_AP]
    if vp[VP_ENGAGE_AFTER_START] != 0.0:
        # The t = 0 row is the trimmed initial condition; the laws act from t = 0+.
        vp[VP_SAS] = 0.0
        vp[VP_AP] = 0.0
    evaluate_vehicle(0.0, x, args, force, moment, aux)
    vp[VP_SAS], vp[VP_AP] = sas, autopilot
    states[0] = x
    auxes[0] = aux
    record = 1
    for step in range(n_steps):
        t = step * dt
        hold[H_T] = t
        if (
            vp[VP_OFFSET_ON] != 0.0
            and hold[H_OFFSET_ACTIVE] == 0.0
            and t >= vp[VP_OFFSET_STEP_T] - STEP_TIME_TOLERANCE_S
        ):
            x[I_LATERAL_OFFSET] += vp[VP_OFFSET_STEP]
            hold[H_OFFSET_ACTIVE] = 1.0
        if adams:
            ab2_step(vehicle_derivative, t, x, dt, args, previous, step > 0, workspace, x)
        else:
            rk4_step(vehicle_derivative, t, x, dt, args, workspace, x)
        if _recorded(step + 1, record_every, window):
            t_next = (step + 1) * dt
            hold[H_T] = t_next
            evaluate_vehicle(t_next, x, args, force, moment, aux)
            for i in range(n):
                states[record, i] = x[i]
            for i in range(N_AUX):
                auxes[record, i] = aux[i]
            record += 1
    return states, auxes
