"""Index layout of the flat float64 vectors the compiled simulation step works on.

Like :mod:`highalpha.fcs.layout`, every vector the compiled step reads or writes is a 1-D
``float64`` array addressed by module-level integers (numba freezes them at compile time).

Vectors
-------
simulation state (length :data:`N_SIM_STATES`)
    The 13 states of the Earth model (:attr:`highalpha.dynamics.EarthModel.state_names`; for the
    flat Earth :data:`highalpha.dynamics.STATE`) followed by the engine power level ``power``
    (percent, 0..100, Stevens and Lewis power lag). All 14 are integrated by RK4.
vehicle parameters (``VP_*``, length :data:`N_VEHICLE_PARAMETERS`)
    Mass, inertias, c.g. and sensor positions, reference geometry, engine angular momentum, the
    nozzle position and switches. One row per vehicle in a batch.
input codes (``IN_*``)
    What each column of an input table drives: ``0 .. N_PILOT_INPUTS-1`` are the FCS pilot-input
    vector entries (:mod:`highalpha.fcs.layout` ``I_*``), ``IN_SURFACE_BASE + A_*`` a surface in
    actuator order (a command increment with the FCS, a position with the FCS bypassed).
simulation variables (``SV_*``)
    The quantities an aerodynamic model input can be fed from (by name, see :data:`SIM_VARIABLES`).
aux (``AX_*``)
    Per-evaluation by-products of the derivative (air data, forces, totals) used for the sensors
    and the records.
model channels (``IN_CHANNEL_BASE + i``, ``SV`` index ``N_SIM_VARIABLES + i``)
    Aerodynamic-model inputs that are not simulation variables (an aircraft's own surfaces such
    as ``elevator`` or ``canard``, a flap, a recorded quantity) and, with recorded propulsion,
    the six :data:`PROPULSION_CHANNELS` first: set or added per input-table row, linear over a
    step, recorded as ``input.<name>`` after the states.
record channels (:data:`CHANNELS`, ``R_*``)
    Every column of the output time history except the model channels and the aerodynamic
    components, which follow in the vehicle's ``model_channels`` and ``component_keys`` order.
"""

from __future__ import annotations

from highalpha.aircraft import engine
from highalpha.fcs import layout as fcs_layout

# --------------------------------------------------------------------------- state
X_POWER = 13  # engine power level, percent
N_SIM_STATES = 14

# --------------------------------------------------------------------------- vehicle parameters
VP_MASS = 0  # slug
VP_IXX = 1  # slug ft^2, about the c.g.
VP_IYY = 2
VP_IZZ = 3
VP_IXZ = 4  # integral of x z dm
VP_CG_X = 5  # c.g. in the aircraft reference frame (origin at the moment reference point), ft
VP_CG_Y = 6
VP_CG_Z = 7
VP_XCG = 8  # c.g. as a fraction of cbar aft of the MAC leading edge (the aero model's input)
VP_S = 9  # ft^2
VP_B = 10  # ft
VP_CBAR = 11  # ft
VP_ENGINE_MOMENTUM = 12  # slug ft^2/s along +x body
VP_NOZZLE_X = 13  # nozzle exit, aircraft reference frame, ft
VP_NOZZLE_Y = 14
VP_NOZZLE_Z = 15
VP_SENSOR_X = 16  # accelerometer position, aircraft reference frame, ft
VP_SENSOR_Y = 17
VP_SENSOR_Z = 18
VP_AERO_ON = 19  # > 0.5: aerodynamic forces on
VP_THRUST_ON = 20  # > 0.5: thrust on
VP_G0 = 21  # standard gravity for "g" units, ft/s^2
VP_WEIGHT = 22  # lbf (reported)
VP_TRANSFER_X = 23  # > 0.5: the model's moments are about the reference point (no xcg input)
VP_PROPULSION_RECORDED = 24  # > 0.5: propulsion from the six PROPULSION_CHANNELS, not tables
N_VEHICLE_PARAMETERS = 25

# --------------------------------------------------------------------------- input codes
N_PILOT_INPUTS = fcs_layout.N_PILOT_INPUTS
IN_SURFACE_BASE = N_PILOT_INPUTS  # + actuator index
N_INPUT_CODES = IN_SURFACE_BASE + fcs_layout.N_ACTUATORS
IN_CHANNEL_BASE = N_INPUT_CODES  # + index of a model channel (Vehicle.model_channels)
INPUT_MODE_ADD = 0  # the column is added to the base value (scripted increments)
INPUT_MODE_SET = 1  # the column replaces the base value (recorded absolute values)

# --------------------------------------------------------------------------- simulation modes
MODE_FCS = 0  # pilot inputs through the FCS and its actuators
MODE_SURFACES = 1  # surface positions given directly (FCS and actuators bypassed)
STAGE_LINEAR = 0  # surfaces at intermediate RK stages: linear between the exact step-end values
STAGE_EXACT = 1  # surfaces at intermediate stages: exact actuator solution (FCS mode only)
METHOD_RK4 = 0  # classical fourth-order Runge-Kutta, four derivatives per step (default)
METHOD_AB2 = 1  # second-order Adams-Bashforth, one derivative per step (JSBSim's kind)
EARTH_FLAT = 0
EARTH_WGS84 = 1

# --------------------------------------------------------------------------- simulation variables
SIM_VARIABLES = (
    "alpha",  # deg
    "beta",  # deg
    "dh",  # deg
    "da",
    "dd",
    "dr",
    "dlef",
    "dsb",
    "nozzle_pitch",
    "nozzle_yaw",
    "p",  # rad/s, relative to the air mass
    "q",
    "r",
    "V",  # ft/s true airspeed
    "xcg",  # cbar
    "mach",
    "qbar",  # lbf/ft^2
    "altitude",  # ft
    "rho",  # slug/ft^3
)
SV_ALPHA, SV_BETA = 0, 1
SV_SURFACE_BASE = 2  # + actuator index (dh, da, dd, dr, dlef, dsb, nozzle_pitch, nozzle_yaw)
SV_P, SV_Q, SV_R = 10, 11, 12
SV_V, SV_XCG, SV_MACH, SV_QBAR, SV_ALTITUDE, SV_RHO = 13, 14, 15, 16, 17, 18
N_SIM_VARIABLES = len(SIM_VARIABLES)  # model channels follow (SV index N_SIM_VARIABLES + i)

#: With recorded propulsion, the first six model channels (name, unit): the propulsive force in
#: body axes and its moment about the c.g.
PROPULSION_CHANNELS = engine.PROPULSION_CHANNELS

# --------------------------------------------------------------------------- aux
AX_ALTITUDE = 0  # ft
AX_V = 1  # ft/s
AX_ALPHA = 2  # rad
AX_BETA = 3  # rad
AX_QBAR = 4  # lbf/ft^2
AX_MACH = 5
AX_PS = 6  # lbf/ft^2
AX_RHO = 7  # slug/ft^3
AX_SOUND = 8  # ft/s
AX_TEMPERATURE = 9  # degR
AX_THRUST = 10  # lbf
AX_FX = 11  # total non-gravitational force, body axes, lbf
AX_FY = 12
AX_FZ = 13
AX_AERO_X = 14  # aerodynamic force, lbf
AX_AERO_Y = 15
AX_AERO_Z = 16
AX_AERO_L = 17  # aerodynamic moment about the c.g., ft lbf
AX_AERO_M = 18
AX_AERO_N = 19
AX_THRUST_X = 20
AX_THRUST_Y = 21
AX_THRUST_Z = 22
AX_THRUST_L = 23
AX_THRUST_M = 24
AX_THRUST_N = 25
AX_CX = 26  # totals CX, CY, CZ, Cl, Cm, Cn
AX_FLAGS = 32  # aero flags (as float)
AX_P_AIR = 33  # body rates relative to the air mass, rad/s
AX_Q_AIR = 34
AX_R_AIR = 35
AX_POWER_COMMAND = 36  # percent
N_AUX = 37

# --------------------------------------------------------------------------- record channels
#: (name, unit) of every record channel before the aerodynamic components.
_CHANNEL_LIST: list[tuple[str, str]] = [
    ("time", "s"),
    # air data and flow angles
    ("altitude", "ft"),
    ("V", "ft/s"),
    ("vtas_kt", "kt"),
    ("vcas_kt", "kt"),
    ("veas_kt", "kt"),
    ("mach", "1"),
    ("qbar", "lbf/ft^2"),
    ("ps", "lbf/ft^2"),
    ("rho", "slug/ft^3"),
    ("alpha", "deg"),
    ("beta", "deg"),
    ("alpha_dot", "deg/s"),
    ("beta_dot", "deg/s"),
    # attitude and path
    ("phi", "deg"),
    ("theta", "deg"),
    ("psi", "deg"),
    ("gamma", "deg"),
    ("hdot", "ft/s"),
    # body velocity, rates and accelerations
    ("u", "ft/s"),
    ("v", "ft/s"),
    ("w", "ft/s"),
    ("udot", "ft/s^2"),
    ("vdot", "ft/s^2"),
    ("wdot", "ft/s^2"),
    ("p", "rad/s"),
    ("q", "rad/s"),
    ("r", "rad/s"),
    ("pdot", "rad/s^2"),
    ("qdot", "rad/s^2"),
    ("rdot", "rad/s^2"),
    # specific force (accelerometer reading) at the c.g. and at the sensor position
    ("ax", "ft/s^2"),
    ("ay", "ft/s^2"),
    ("az", "ft/s^2"),
    ("nx", "g"),
    ("ny", "g"),
    ("nz", "g"),
    ("ax_sensor", "ft/s^2"),
    ("ay_sensor", "ft/s^2"),
    ("az_sensor", "ft/s^2"),
    ("nx_sensor", "g"),
    ("ny_sensor", "g"),
    ("nz_sensor", "g"),
    # surfaces (positions) and their commands
    ("dh", "deg"),
    ("da", "deg"),
    ("dd", "deg"),
    ("dr", "deg"),
    ("dlef", "deg"),
    ("dsb", "deg"),
    ("nozzle_pitch", "deg"),
    ("nozzle_yaw", "deg"),
    ("dh_cmd", "deg"),
    ("da_cmd", "deg"),
    ("dd_cmd", "deg"),
    ("dr_cmd", "deg"),
    ("dlef_cmd", "deg"),
    ("dsb_cmd", "deg"),
    ("nozzle_pitch_cmd", "deg"),
    ("nozzle_yaw_cmd", "deg"),
    # pilot inputs (as held over the step)
    ("pitch_force", "lbf"),
    ("roll_force", "lbf"),
    ("pedal_force", "lbf"),
    ("throttle", "1"),
    ("speed_brake", "deg"),
    ("nozzle_pitch_command", "deg"),
    ("nozzle_yaw_command", "deg"),
    # propulsion
    ("power", "%"),
    ("power_command", "%"),
    ("thrust", "lbf"),
    # forces and moments (body axes; moments about the c.g.)
    ("X_aero", "lbf"),
    ("Y_aero", "lbf"),
    ("Z_aero", "lbf"),
    ("L_aero", "ft*lbf"),
    ("M_aero", "ft*lbf"),
    ("N_aero", "ft*lbf"),
    ("X_thrust", "lbf"),
    ("Y_thrust", "lbf"),
    ("Z_thrust", "lbf"),
    ("L_thrust", "ft*lbf"),
    ("M_thrust", "ft*lbf"),
    ("N_thrust", "ft*lbf"),
    # aerodynamic totals (body axes, CZ down, moments about the c.g.) and stability-axis lift/drag
    ("CX", "1"),
    ("CY", "1"),
    ("CZ", "1"),
    ("Cl", "1"),
    ("Cm", "1"),
    ("Cn", "1"),
    ("CL", "1"),
    ("CD", "1"),
    ("aero_flags", "bits"),
    # mass properties of the run
    ("xcg", "cbar"),
    ("weight", "lbf"),
    # FCS diagnostics
    ("fcs.g_command", "g"),
    ("fcs.alpha_filtered", "deg"),
    ("fcs.alpha_limiter", "g"),
    ("fcs.pitch_error", "g"),
    ("fcs.pitch_integrator", "deg"),
    ("fcs.roll_rate_command", "deg/s"),
    ("fcs.spin_mode", "1"),
    ("fcs.lef_schedule", "deg"),
]
#: Record channels (name, unit): the fixed channels, then ``state.<name>`` for the 14 simulation
#: states (exact restart and replay), then the aerodynamic components (added per model).
CHANNELS: tuple[tuple[str, str], ...] = tuple(_CHANNEL_LIST)
N_FIXED_CHANNELS = len(CHANNELS)
R_STATE_BASE = N_FIXED_CHANNELS
N_RECORD_CHANNELS = N_FIXED_CHANNELS + N_SIM_STATES
CHANNEL_INDEX = {name: i for i, (name, _) in enumerate(CHANNELS)}

R_TIME = CHANNEL_INDEX["time"]
R_ALTITUDE = CHANNEL_INDEX["altitude"]
R_V = CHANNEL_INDEX["V"]
R_VTAS_KT = CHANNEL_INDEX["vtas_kt"]
R_VCAS_KT = CHANNEL_INDEX["vcas_kt"]
R_VEAS_KT = CHANNEL_INDEX["veas_kt"]
R_MACH = CHANNEL_INDEX["mach"]
R_QBAR = CHANNEL_INDEX["qbar"]
R_PS = CHANNEL_INDEX["ps"]
R_RHO = CHANNEL_INDEX["rho"]
R_ALPHA = CHANNEL_INDEX["alpha"]
R_BETA = CHANNEL_INDEX["beta"]
R_ALPHA_DOT = CHANNEL_INDEX["alpha_dot"]
R_BETA_DOT = CHANNEL_INDEX["beta_dot"]
R_PHI = CHANNEL_INDEX["phi"]
R_THETA = CHANNEL_INDEX["theta"]
R_PSI = CHANNEL_INDEX["psi"]
R_GAMMA = CHANNEL_INDEX["gamma"]
R_HDOT = CHANNEL_INDEX["hdot"]
R_U = CHANNEL_INDEX["u"]
R_UDOT = CHANNEL_INDEX["udot"]
R_P = CHANNEL_INDEX["p"]
R_PDOT = CHANNEL_INDEX["pdot"]
R_AX = CHANNEL_INDEX["ax"]
R_NX = CHANNEL_INDEX["nx"]
R_AX_SENSOR = CHANNEL_INDEX["ax_sensor"]
R_NX_SENSOR = CHANNEL_INDEX["nx_sensor"]
R_SURFACE_BASE = CHANNEL_INDEX["dh"]  # + actuator index
R_COMMAND_BASE = CHANNEL_INDEX["dh_cmd"]  # + actuator index
R_PITCH_FORCE = CHANNEL_INDEX["pitch_force"]
R_ROLL_FORCE = CHANNEL_INDEX["roll_force"]
R_PEDAL_FORCE = CHANNEL_INDEX["pedal_force"]
R_THROTTLE = CHANNEL_INDEX["throttle"]
R_SPEED_BRAKE = CHANNEL_INDEX["speed_brake"]
R_NOZZLE_PITCH_COMMAND = CHANNEL_INDEX["nozzle_pitch_command"]
R_NOZZLE_YAW_COMMAND = CHANNEL_INDEX["nozzle_yaw_command"]
R_POWER = CHANNEL_INDEX["power"]
R_POWER_COMMAND = CHANNEL_INDEX["power_command"]
R_THRUST = CHANNEL_INDEX["thrust"]
R_X_AERO = CHANNEL_INDEX["X_aero"]  # then Y, Z, L, M, N aero, X, Y, Z, L, M, N thrust
R_CX = CHANNEL_INDEX["CX"]  # then CY, CZ, Cl, Cm, Cn
R_CL = CHANNEL_INDEX["CL"]
R_CD = CHANNEL_INDEX["CD"]
R_AERO_FLAGS = CHANNEL_INDEX["aero_flags"]
R_XCG = CHANNEL_INDEX["xcg"]
R_WEIGHT = CHANNEL_INDEX["weight"]
R_FCS_G_COMMAND = CHANNEL_INDEX["fcs.g_command"]
R_FCS_ALPHA_FILTERED = CHANNEL_INDEX["fcs.alpha_filtered"]
R_FCS_ALPHA_LIMITER = CHANNEL_INDEX["fcs.alpha_limiter"]
R_FCS_PITCH_ERROR = CHANNEL_INDEX["fcs.pitch_error"]
R_FCS_PITCH_INTEGRATOR = CHANNEL_INDEX["fcs.pitch_integrator"]
R_FCS_ROLL_RATE_COMMAND = CHANNEL_INDEX["fcs.roll_rate_command"]
R_FCS_SPIN_MODE = CHANNEL_INDEX["fcs.spin_mode"]
R_FCS_LEF_SCHEDULE = CHANNEL_INDEX["fcs.lef_schedule"]

#: Input channel names of input tables and scripted inputs -> (input code, unit).
INPUT_CHANNELS: dict[str, tuple[int, str]] = {
    "pitch_force": (fcs_layout.I_PITCH_FORCE_LB, "lbf"),  # + aft (pull)
    "roll_force": (fcs_layout.I_ROLL_FORCE_LB, "lbf"),  # + right
    "pedal_force": (fcs_layout.I_PEDAL_FORCE_LB, "lbf"),  # + right pedal (nose right)
    "throttle": (fcs_layout.I_THROTTLE, "1"),  # 0..1
    "speed_brake": (fcs_layout.I_SPEED_BRAKE_DEG, "deg"),  # speed brake command through the FCS
    "nozzle_pitch_command": (
        fcs_layout.I_NOZZLE_PITCH_DEG,
        "deg",
    ),  # pilot nozzle commands via the FCS
    "nozzle_yaw_command": (fcs_layout.I_NOZZLE_YAW_DEG, "deg"),
    "dh": (IN_SURFACE_BASE + fcs_layout.A_DH, "deg"),
    "da": (IN_SURFACE_BASE + fcs_layout.A_DA, "deg"),
    "dd": (IN_SURFACE_BASE + fcs_layout.A_DD, "deg"),
    "dr": (IN_SURFACE_BASE + fcs_layout.A_DR, "deg"),
    "dlef": (IN_SURFACE_BASE + fcs_layout.A_DLEF, "deg"),
    "dsb": (IN_SURFACE_BASE + fcs_layout.A_DSB, "deg"),
    "nozzle_pitch": (IN_SURFACE_BASE + fcs_layout.A_NOZZLE_PITCH, "deg"),
    "nozzle_yaw": (IN_SURFACE_BASE + fcs_layout.A_NOZZLE_YAW, "deg"),
}
PILOT_CHANNELS = tuple(k for k, (code, _) in INPUT_CHANNELS.items() if code < IN_SURFACE_BASE)
SURFACE_CHANNELS = tuple(k for k, (code, _) in INPUT_CHANNELS.items() if code >= IN_SURFACE_BASE)
