"""Index layout of the flat float64 vectors the compiled F-16 FCS kernels work on.

Every vector the kernels read or write is a 1-D ``float64`` array addressed by the integer
constants below, so that one ``@numba.njit`` simulation step can carry the FCS without Python
objects. Numba freezes module-level integers at compile time, so an index costs nothing.

Vectors
-------
parameters (``P_*``, length :data:`N_PARAMETERS`)
    Gains, limits, switches, the sample time, the continuous definition of every filter and its
    Tustin coefficients and each actuator's decay over one sample (derived; see
    :func:`highalpha.fcs.f16_control_laws.refresh_coefficients`).
state (``S_*``, length :data:`N_STATES`)
    Filter delay states, the pitch forward-loop integrator, actuator positions (deg), trim
    offsets and the spin-prevention flag.
pilot inputs (``I_*``, length :data:`N_PILOT_INPUTS`)
    Forces in lb, throttle 0..1, thrust-vectoring and direct surface commands in deg.
sensors (``SN_*``, length :data:`N_SENSORS`)
    alpha and beta in **deg**; body rates p, q, r in **rad/s** (the dynamics convention; the laws
    convert to deg/s); nz and ny in g; qbar and static pressure in lbf/ft^2; Mach; true airspeed in
    ft/s.
outputs (``O_*``, length :data:`N_OUTPUTS`)
    Surface positions after the actuators, surface commands before them, and diagnostics.

Sign conventions (those of TP-1538 Table III and Stevens & Lewis)
------------------------------------------------------------------
- stabilator ``dh`` > 0 trailing edge down (nose-down moment); ``dd`` differential tail, same
  sense as aileron; aileron/flaperon ``da`` > 0 gives a negative (left) rolling moment; rudder
  ``dr`` > 0 trailing edge left (nose-left moment); LEF > 0 down; speed brake 0..60 deg open.
- thrust-vectoring nozzle pitch > 0 acts like ``dh`` > 0 (nose down), nozzle yaw > 0 like ``dr`` > 0
  (nose left); the propulsion model must use the same sense.
- pitch stick force > 0 aft (pull, nose up); roll stick force > 0 right; pedal force > 0 right
  pedal (nose right).
- nz is the load factor along -z body (about +1 in level flight); ny the lateral specific force
  along +y body (right), both in g, at the c.g. (move them to a sensor location upstream).
"""

from __future__ import annotations

import sys

# --------------------------------------------------------------------------- filters
#: Filters of the control laws (each a first- or second-order continuous section, Tustin).
F_PITCH_CMD = 0  # 4/(s+4) on the g command
F_NZ = 1  # 15/(s+15) on nz - 1
F_Q_WASHOUT = 2  # s/(s+1) on q (deg/s)
F_ALPHA = 3  # 10/(s+10) on the limited alpha (deg)
F_PITCH_LEAD = 4  # (3s+15)/(s+15) in the pitch forward path
F_ROLL_STICK = 5  # 60/(s+60) on lateral stick force
F_ROLL_CMD = 6  # 10/(s+10) on the roll-rate command
F_P_LAG = 7  # 50/(s+50) on p (deg/s)
F_P_FILTER = 8  # (4s^2+64s+6400)/(s^2+80s+6400) on the lagged p
F_RUDDER_CMD = 9  # 4/(s+4) on the pedal rudder command
F_YAW_WASHOUT = 10  # s/(s+1) on r - p*alpha (deg/s)
F_YAW_LEAD = 11  # (3s+15)/(s+15) after the yaw washout
F_LEF_LEAD = 12  # (2s+7.25)/(s+7.25) on alpha in the LEF schedule
N_FILTERS = 13

FILTER_NAMES = (
    "pitch_command",
    "nz",
    "q_washout",
    "alpha",
    "pitch_lead",
    "roll_stick",
    "roll_command",
    "p_lag",
    "p_filter",
    "rudder_command",
    "yaw_washout",
    "yaw_lead",
    "lef_lead",
)

# Per-filter parameter block: continuous definition then derived discrete coefficients.
FP_N2 = 0  # numerator s^2 coefficient
FP_N1 = 1  # numerator s coefficient
FP_N0 = 2  # numerator constant
FP_D2 = 3  # denominator s^2 coefficient (0 for a first-order section)
FP_D1 = 4
FP_D0 = 5
FP_PREWARP = 6  # rad/s; 0 = plain bilinear (c = 2/dt)
FP_B0 = 7  # derived: y[k] = b0 u[k] + b1 u[k-1] + b2 u[k-2] - a1 y[k-1] - a2 y[k-2]
FP_B1 = 8
FP_B2 = 9
FP_A1 = 10
FP_A2 = 11
FILTER_PARAMETER_STRIDE = 12

# --------------------------------------------------------------------------- actuators
A_DH = 0  # symmetric stabilator
A_DA = 1  # aileron (flaperon, differential)
A_DD = 2  # differential tail
A_DR = 3  # rudder
A_DLEF = 4  # leading-edge flap
A_DSB = 5  # speed brake
A_NOZZLE_PITCH = 6  # thrust-vectoring nozzle, pitch
A_NOZZLE_YAW = 7  # thrust-vectoring nozzle, yaw
N_ACTUATORS = 8

ACTUATOR_NAMES = ("dh", "da", "dd", "dr", "dlef", "dsb", "nozzle_pitch", "nozzle_yaw")

AP_TAU = 0  # first-order lag time constant, s (0 = pure rate limiter)
AP_RATE = 1  # rate limit, deg/s (inf allowed)
AP_MIN = 2  # position limits, deg
AP_MAX = 3
AP_DECAY = 4  # derived: exp(-P_DT / tau), the lag's decay over one sample (0 for tau = 0)
ACTUATOR_PARAMETER_STRIDE = 5

# --------------------------------------------------------------------------- parameters
P_DT = 0  # sample time, s
P_FCS_ON = 1  # switches: > 0.5 on; off -> that channel's surfaces follow the direct inputs
P_PITCH_ON = 2
P_ROLL_ON = 3
P_YAW_ON = 4
P_LEF_ON = 5
# pitch: stick force (lb) -> incremental g command
P_STICK_BREAKOUT_LB = 6
P_STICK_KNEE_LB = 7
P_STICK_PULL_SLOPE1 = 8  # g/lb between breakout and knee, aft force
P_STICK_PULL_SLOPE2 = 9  # g/lb beyond the knee, aft force
P_STICK_PUSH_SLOPE1 = 10  # g/lb, forward force (magnitudes; sign applied by the law)
P_STICK_PUSH_SLOPE2 = 11
P_G_CMD_MIN = 12  # incremental g (about nz = 1)
P_G_CMD_MAX = 13
P_ALPHA_FEEDBACK_MIN = 14  # deg, alpha limited before the 10/(s+10) filter
P_ALPHA_FEEDBACK_MAX = 15
P_LIMITER_ALPHA1 = 16  # deg, first limiter breakpoint
P_LIMITER_SLOPE1 = 17  # g/deg between ALPHA1 and ALPHA2
P_LIMITER_ALPHA2 = 18  # deg, second breakpoint
P_LIMITER_SLOPE2 = 19  # g/deg above ALPHA2 (total slope)
P_LIMITER_Q_LEAD = 20  # deg of alpha per deg/s of washed-out q (times the qbar gain)
P_Q_FEEDBACK = 21  # g per deg/s of washed-out q
P_PITCH_KP = 22  # deg stabilator per g of error
P_PITCH_KI = 23  # 1/s, forward-loop integrator on the proportional signal
P_PITCH_INTEGRATOR_LIMIT = 24  # deg
P_ALPHA_FEEDBACK = 25  # deg stabilator per deg alpha
P_PITCH_SCHEDULE_Q0 = 26  # qbar breakpoints (psf) of the pitch gain K(qbar), 4 points
P_PITCH_SCHEDULE_K0 = 30  # gain values at those breakpoints, 4 points
P_DH_CMD_MAX = 34  # deg, symmetric stabilator command limit
# roll
P_ROLL_FORCE0_LB = 35  # roll stick gradient breakpoints (lb), 4 points
P_ROLL_RATE0 = 39  # roll-rate command (deg/s) at those forces, 4 points; linear beyond the last
P_ROLL_RATE_CMD_MAX = 43  # deg/s
P_ROLL_SCHEDULE_Q0 = 44  # qbar breakpoints (psf) of the roll gain, 2 points
P_ROLL_SCHEDULE_K0 = 46  # deg aileron per deg/s roll-rate error at those points, 2 points
P_DA_CMD_MAX = 48  # deg
P_DD_PER_DA = 49  # differential tail per aileron (TP-1538: 1 deg per 4 deg)
P_DD_CMD_MAX = 50  # deg
P_SPIN_ALPHA = 51  # deg, filtered alpha above which the spin-prevention mode is active
P_SPIN_ROLL_GAIN = 52  # deg aileron per deg/s yaw rate (opposing)
P_SPIN_RUDDER_GAIN = 53  # deg rudder per deg/s yaw rate (opposing)
# yaw
P_PEDAL_BREAKOUT_LB = 54
P_PEDAL_GRADIENT = 55  # deg rudder per lb beyond breakout
P_DR_PILOT_MAX = 56  # deg
P_RUDDER_FADE_ALPHA0 = 57  # deg, pilot rudder full below
P_RUDDER_FADE_ALPHA1 = 58  # deg, pilot rudder zero above
P_YAW_SAS_GAIN = 59  # deg rudder per deg/s of filtered stability-axis yaw rate
P_AY_GAIN = 60  # deg/s-equivalent per g of ny, inside the SAS gain
P_ARI_SLOPE = 61  # ARI gain per deg alpha (deg rudder per deg aileron per deg)
P_ARI_MAX = 62
P_DR_CMD_MAX = 63  # deg
# leading-edge flap schedule: K_a * lead(alpha) - K_q * qbar/ps + bias
P_LEF_ALPHA_GAIN = 64
P_LEF_QBAR_PS_GAIN = 65
P_LEF_BIAS = 66
P_LEF_CMD_MIN = 67
P_LEF_CMD_MAX = 68
# thrust vectoring
P_TV_PITCH_PER_DH = 69  # deg nozzle pitch per deg stabilator command (0 = pilot-only)
P_TV_YAW_PER_DR = 70  # deg nozzle yaw per deg rudder command
P_NOZZLE_RADIAL_MAX = 71  # deg, limit on sqrt(pitch^2 + yaw^2) of the nozzle command
P_FILTER_BASE = 72
P_ACTUATOR_BASE = P_FILTER_BASE + N_FILTERS * FILTER_PARAMETER_STRIDE
N_PARAMETERS = P_ACTUATOR_BASE + N_ACTUATORS * ACTUATOR_PARAMETER_STRIDE

PITCH_SCHEDULE_POINTS = 4
ROLL_GRADIENT_POINTS = 4
ROLL_SCHEDULE_POINTS = 2

# --------------------------------------------------------------------------- state
S_FILTER_BASE = 0  # 2 delay states per filter
S_PITCH_INTEGRATOR = 2 * N_FILTERS  # deg
S_PITCH_INTEGRATOR_INPUT = S_PITCH_INTEGRATOR + 1  # previous integrand (trapezoidal rule)
S_ACTUATOR_BASE = S_PITCH_INTEGRATOR + 2  # one position (deg) per actuator
S_TRIM_PITCH_G = S_ACTUATOR_BASE + N_ACTUATORS  # incremental g added to the stick command
S_TRIM_ROLL_RATE = S_TRIM_PITCH_G + 1  # deg/s added to the roll-rate command
S_TRIM_RUDDER = S_TRIM_ROLL_RATE + 1  # deg added to the rudder command
S_SPIN_MODE = S_TRIM_RUDDER + 1  # 1 while the spin-prevention mode was active last step
N_STATES = S_SPIN_MODE + 1

# --------------------------------------------------------------------------- pilot inputs
I_PITCH_FORCE_LB = 0
I_ROLL_FORCE_LB = 1
I_PEDAL_FORCE_LB = 2
I_THROTTLE = 3  # 0..1
I_SPEED_BRAKE_DEG = 4
I_NOZZLE_PITCH_DEG = 5
I_NOZZLE_YAW_DEG = 6
I_DH_DIRECT_DEG = 7  # direct surface commands, used where a channel is switched off
I_DA_DIRECT_DEG = 8
I_DD_DIRECT_DEG = 9
I_DR_DIRECT_DEG = 10
I_DLEF_DIRECT_DEG = 11
N_PILOT_INPUTS = 12

# --------------------------------------------------------------------------- sensors
SN_ALPHA_DEG = 0
SN_BETA_DEG = 1
SN_P_RAD_S = 2
SN_Q_RAD_S = 3
SN_R_RAD_S = 4
SN_NZ_G = 5
SN_NY_G = 6
SN_QBAR_PSF = 7
SN_PS_PSF = 8
SN_MACH = 9
SN_VT_FPS = 10
N_SENSORS = 11

# --------------------------------------------------------------------------- outputs
O_DH_DEG = 0  # surface positions (after the actuators), same order as the actuators
O_DA_DEG = 1
O_DD_DEG = 2
O_DR_DEG = 3
O_DLEF_DEG = 4
O_DSB_DEG = 5
O_NOZZLE_PITCH_DEG = 6
O_NOZZLE_YAW_DEG = 7
O_THROTTLE = 8
O_COMMAND_BASE = 9  # surface commands (before the actuators), actuator order
O_DH_CMD_DEG = O_COMMAND_BASE + A_DH
O_DA_CMD_DEG = O_COMMAND_BASE + A_DA
O_DD_CMD_DEG = O_COMMAND_BASE + A_DD
O_DR_CMD_DEG = O_COMMAND_BASE + A_DR
O_DLEF_CMD_DEG = O_COMMAND_BASE + A_DLEF
O_DSB_CMD_DEG = O_COMMAND_BASE + A_DSB
O_NOZZLE_PITCH_CMD_DEG = O_COMMAND_BASE + A_NOZZLE_PITCH
O_NOZZLE_YAW_CMD_DEG = O_COMMAND_BASE + A_NOZZLE_YAW
O_G_COMMAND = O_COMMAND_BASE + N_ACTUATORS  # incremental g after limits and prefilter
O_ALPHA_FILTERED_DEG = O_G_COMMAND + 1
O_ALPHA_LIMITER_G = O_ALPHA_FILTERED_DEG + 1  # g subtracted by the alpha limiter
O_PITCH_ERROR_G = O_ALPHA_LIMITER_G + 1
O_PITCH_INTEGRATOR_DEG = O_PITCH_ERROR_G + 1
O_PITCH_GAIN = O_PITCH_INTEGRATOR_DEG + 1  # K(qbar)
O_ROLL_RATE_CMD_DEG_S = O_PITCH_GAIN + 1  # after the limit and the 10/(s+10) filter
O_ROLL_GAIN = O_ROLL_RATE_CMD_DEG_S + 1
O_SPIN_MODE = O_ROLL_GAIN + 1
O_ARI_GAIN = O_SPIN_MODE + 1
O_RUDDER_FADE = O_ARI_GAIN + 1
O_LEF_SCHEDULE_DEG = O_RUDDER_FADE + 1  # unrestricted schedule value before the 0..25 limit
N_OUTPUTS = O_LEF_SCHEDULE_DEG + 1


def _indices(prefix: str) -> dict[str, int]:
    module = sys.modules[__name__]
    return {
        name[len(prefix) :].lower(): value
        for name, value in vars(module).items()
        if name.startswith(prefix) and isinstance(value, int) and not name.startswith("N_")
    }


def pilot_input_indices() -> dict[str, int]:
    """Names (``pitch_force_lb``, ...) of the pilot-input vector and their indices."""
    return _indices("I_")


def sensor_indices() -> dict[str, int]:
    """Names (``alpha_deg``, ``q_rad_s``, ...) of the sensor vector and their indices."""
    return _indices("SN_")


def output_indices() -> dict[str, int]:
    """Names (``dh_deg``, ``dh_cmd_deg``, ...) of the output vector and their indices."""
    return {k: v for k, v in _indices("O_").items() if k != "command_base"}
