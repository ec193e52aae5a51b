"""Flying a DAVE-ML vehicle: what a run gives it (commands, wind, planet, start) and the run.

>>> from highalpha.sim import DaveMLInputs, Wind, simulate                  # doctest: +SKIP
>>> history = simulate(vehicle, start, DaveMLInputs(wind=Wind.constant(east=20.0)),
...                    duration=30.0, dt=0.01, record_every=10, earth=wgs84_earth())

:func:`highalpha.sim.simulate` calls :func:`run_daveml` for a
:class:`~highalpha.sim.daveml_vehicle.DaveMLVehicle`. The vehicle holds its models and
conventions; the run brings

- the planet (:class:`highalpha.dynamics.earth.EarthModel`: WGS-84, or a sphere, rotating or
  not, given by its parameters) in whose ECEF axes the state is expressed;
- the start: a :class:`~highalpha.sim.trim_result.TrimResult` of
  :func:`~highalpha.sim.daveml_trim.trim_daveml` (state, trimmed pilot controls, equivalent
  airspeed) or an :class:`~highalpha.sim.runner.InitialCondition` whose ``state`` is the
  14-element state of :mod:`highalpha.sim.daveml_step` (:func:`daveml_initial_state`);
- :class:`DaveMLInputs`: the control laws' switches and commands with their steps, the pilot
  controls (held) and the :class:`Wind`;
- the fixed step, the integrator (``"rk4"`` or ``"ab2"``), which steps are recorded.

The history (:class:`highalpha.sim.History`) has ``time``, ``step`` (the integration step of the
row), the 14 states (``state.<name>``, :data:`~highalpha.sim.daveml_step.STATE_NAMES`) and the
auxiliary outputs of the step (:data:`~highalpha.sim.daveml_step.AUX_CHANNELS`: air data,
aerodynamic forces and moments about the centre of mass, surfaces, power lever, geodetic
position, Euler angles, NED velocity, body rates relative to NED).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from highalpha.dynamics.earth import P_A_FT, P_FLATTENING, P_OMEGA, EarthModel, wgs84_initial_state
from highalpha.dynamics.rotations import dcm_body_from_ned, quaternion_from_euler
from highalpha.sim import daveml_step as step
from highalpha.sim.daveml_vehicle import DaveMLVehicle
from highalpha.sim.history import History
from highalpha.sim.runner import InitialCondition
from highalpha.sim.trim_result import TrimResult
from highalpha.sim.vehicle import SimulationError

__all__ = [
    "INTEGRATORS",
    "DaveMLInputs",
    "Wind",
    "daveml_history",
    "daveml_initial_state",
    "ned_rotation_rate",
    "run_daveml",
    "run_parameters",
]

#: Integrators of the DAVE-ML step.
INTEGRATORS = {"rk4": step.INTEGRATOR_RK4, "ab2": step.INTEGRATOR_AB2}

_WIND_KINDS = {"none": 0, "constant": step.WIND_CONSTANT, "east_shear": step.WIND_EAST_SHEAR}


@dataclass(frozen=True)
class Wind:
    """Wind in local NED axes, ft/s: none, constant, or an East wind linear in altitude.

    For ``kind="east_shear"`` the East wind is ``east + east_slope_per_ft (h - reference_ft)``.
    """

    kind: str = "none"
    north: float = 0.0
    east: float = 0.0
    down: float = 0.0
    east_slope_per_ft: float = 0.0
    reference_ft: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in _WIND_KINDS:
            raise SimulationError(f"wind kind must be one of {sorted(_WIND_KINDS)}: {self.kind!r}")

    @classmethod
    def constant(cls, north: float = 0.0, east: float = 0.0, down: float = 0.0) -> Wind:
        """A wind constant in NED."""
        return cls("constant", north, east, down)

    @classmethod
    def east_shear(cls, east: float, slope_per_ft: float, reference_ft: float) -> Wind:
        """An East wind of ``east`` ft/s at ``reference_ft``, changing by ``slope_per_ft``."""
        return cls(
            "east_shear", east=east, east_slope_per_ft=slope_per_ft, reference_ft=reference_ft
        )


@dataclass(frozen=True)
class DaveMLInputs:
    """What a run feeds the control laws of a DAVE-ML vehicle, and the wind it flies in.

    The altitude and course commands start at ``altitude_command_ft`` and ``course_command_deg``;
    ``keas_command_kt`` ``None`` is the trim's equivalent airspeed. Each command steps by its
    ``*_step_*`` at its ``*_step_time_s`` (from the integration step that starts then). The
    lateral offset is a step of the lateral-deviation state (zero before), which integrates the
    cross-track velocity relative to the course command once ``integrate_lateral_offset`` is
    set. With ``engage_after_start`` the t = 0 row shows the vehicle with the stability
    augmentation and autopilot off (the laws act from the first step). Pilot controls are held.
    """

    sas_on: bool = False
    autopilot_on: bool = False
    engage_after_start: bool = False
    keas_command_kt: float | None = None
    altitude_command_ft: float = 0.0
    course_command_deg: float = 0.0
    keas_step_time_s: float = float("inf")
    keas_step_kt: float = 0.0
    altitude_step_time_s: float = float("inf")
    altitude_step_ft: float = 0.0
    course_step_time_s: float = float("inf")
    course_step_deg: float = 0.0
    integrate_lateral_offset: bool = False
    offset_step_time_s: float = float("inf")
    offset_step_ft: float = 0.0
    circle_north_pole: bool = False
    pilot_throttle: float = 0.0
    pilot_long: float = 0.0
    pilot_lat: float = 0.0
    pilot_pedal: float = 0.0
    wind: Wind = field(default_factory=Wind)


def run_parameters(
    vehicle: DaveMLVehicle,
    inputs: DaveMLInputs,
    start: TrimResult | InitialCondition | None = None,
    method: str = "rk4",
) -> NDArray[np.float64]:
    """The step's parameter vector: the vehicle's part, then the run's (inputs, start, method).

    Without a start (a trim), the trimmed pilot controls and the airspeed command are zero and
    the laws are not engaged after the start.
    """
    if method not in INTEGRATORS:
        raise SimulationError(f"method must be one of {sorted(INTEGRATORS)}, got {method!r}")
    vp = vehicle.parameters.copy()
    vp[step.VP_INTEGRATOR] = INTEGRATORS[method]
    wind = inputs.wind
    vp[step.VP_WIND_KIND] = _WIND_KINDS[wind.kind]
    vp[step.VP_WIND_N], vp[step.VP_WIND_E], vp[step.VP_WIND_D] = wind.north, wind.east, wind.down
    vp[step.VP_WIND_E_SLOPE], vp[step.VP_WIND_REF_ALT] = wind.east_slope_per_ft, wind.reference_ft
    vp[step.VP_CHI_CMD] = inputs.course_command_deg
    vp[step.VP_ALT_CMD] = inputs.altitude_command_ft
    vp[step.VP_KEAS_STEP_T], vp[step.VP_KEAS_STEP] = inputs.keas_step_time_s, inputs.keas_step_kt
    vp[step.VP_ALT_STEP_T] = inputs.altitude_step_time_s
    vp[step.VP_ALT_STEP] = inputs.altitude_step_ft
    vp[step.VP_CHI_STEP_T] = inputs.course_step_time_s
    vp[step.VP_CHI_STEP] = inputs.course_step_deg
    vp[step.VP_OFFSET_ON] = float(inputs.integrate_lateral_offset)
    vp[step.VP_OFFSET_STEP_T] = inputs.offset_step_time_s
    vp[step.VP_OFFSET_STEP] = inputs.offset_step_ft
    vp[step.VP_CIRCLE_POLE] = float(inputs.circle_north_pole)
    vp[step.VP_PILOT_THROTTLE], vp[step.VP_PILOT_LONG] = inputs.pilot_throttle, inputs.pilot_long
    vp[step.VP_PILOT_LAT], vp[step.VP_PILOT_PEDAL] = inputs.pilot_lat, inputs.pilot_pedal
    if start is None:
        return vp
    trimmed = isinstance(start, TrimResult) and start.pilot is not None
    if trimmed:
        vp[step.VP_THROTTLE_TRIM] = start.pilot["throttle"]
        vp[step.VP_LONG_TRIM] = start.pilot["long"]
    if inputs.keas_command_kt is not None:
        vp[step.VP_KEAS_CMD] = inputs.keas_command_kt
    elif trimmed:
        vp[step.VP_KEAS_CMD] = start.veas_kt
    vp[step.VP_SAS] = float(inputs.sas_on)
    vp[step.VP_AP] = float(inputs.autopilot_on)
    vp[step.VP_ENGAGE_AFTER_START] = float(inputs.engage_after_start)
    return vp


def ned_rotation_rate(
    latitude_rad: float, height_ft: float, velocity_ned: NDArray[np.float64], params: NDArray
) -> NDArray[np.float64]:
    """Angular velocity of the local NED axes relative to inertial space, in NED, rad/s.

    Earth rate plus transport rate over the ellipsoid (radii of curvature in the meridian and the
    prime vertical).
    """
    a, f, omega = params[P_A_FT], params[P_FLATTENING], params[P_OMEGA]
    e2 = f * (2.0 - f)
    s, c = np.sin(latitude_rad), np.cos(latitude_rad)
    den = 1.0 - e2 * s * s
    normal = a / np.sqrt(den)
    meridian = a * (1.0 - e2) / den**1.5
    v_n, v_e = float(velocity_ned[0]), float(velocity_ned[1])
    earth = omega * np.array([c, 0.0, -s])
    transport = np.array(
        [
            v_e / (normal + height_ft),
            -v_n / (meridian + height_ft),
            -v_e * s / c / (normal + height_ft),
        ]
    )
    return earth + transport


def daveml_initial_state(
    earth: EarthModel,
    latitude_deg: float,
    longitude_deg: float,
    altitude_ft: float,
    velocity_ned_ft_s: tuple[float, float, float],
    euler_deg: tuple[float, float, float],
    inertial_rates_deg_s: tuple[float, float, float] | None = None,
) -> NDArray[np.float64]:
    """The 14-element state at a geodetic position, Earth-relative NED velocity and attitude.

    Body rates are ``inertial_rates_deg_s`` relative to inertial space, or (``None``) those of a
    body at rest relative to the local NED axes (Earth rate plus transport rate). The lateral
    deviation starts at zero.
    """
    euler = np.radians(list(euler_deg))
    latitude = np.radians(latitude_deg)
    velocity = np.asarray(velocity_ned_ft_s, dtype=float)
    if inertial_rates_deg_s is None:
        omega_ned = ned_rotation_rate(latitude, altitude_ft, velocity, earth.params)
        c_bn = dcm_body_from_ned(quaternion_from_euler(*euler))
        rates = c_bn @ omega_ned
    else:
        rates = np.radians(inertial_rates_deg_s)
    state = wgs84_initial_state(
        latitude_rad=latitude,
        longitude_rad=np.radians(longitude_deg),
        height_ft=altitude_ft,
        velocity_ned_ft_s=tuple(velocity),
        euler_rad=tuple(euler),
        body_rates_inertial_rad_s=tuple(rates),
        params=earth.params,
    )
    return np.concatenate([state, [0.0]])


def daveml_history(
    steps: NDArray[np.int64],
    dt: float,
    states: NDArray[np.float64],
    aux: NDArray[np.float64],
    metadata: dict,
) -> History:
    """A :class:`History` from the step's recorded states and auxiliary outputs."""
    channels = {"time": steps * dt, "step": steps.astype(float)}
    units = {"time": "s", "step": ""}
    for i, name in enumerate(step.STATE_NAMES):
        channels[f"state.{name}"] = np.ascontiguousarray(states[:, i])
        units[f"state.{name}"] = ""
    for i, (name, unit, scale) in enumerate(step.AUX_CHANNELS):
        values = np.ascontiguousarray(aux[:, i])
        channels[name] = values if scale == 1.0 else values * scale
        units[name] = unit
    return History(channels=channels, units=units, metadata=metadata, state_names=step.STATE_NAMES)


def run_daveml(
    vehicle: DaveMLVehicle,
    start: TrimResult | InitialCondition,
    inputs: DaveMLInputs | None,
    *,
    earth: EarthModel,
    dt: float,
    n_steps: int,
    record_every: int = 1,
    record_window: int = 0,
    method: str = "rk4",
) -> History:
    """Integrate ``vehicle`` from ``start`` for ``n_steps`` steps of ``dt`` (module docstring).

    Rows are t = 0 and every ``record_every``-th step; with ``record_window`` ``w > 0`` also the
    ``w`` steps on either side of each of those (``w <= (record_every - 1) // 2``), in time
    order: the ``step`` channel says which step a row is.

    Raises
    ------
    SimulationError
        For a start that is not a 14-element state, a window too wide, an unknown integrator.
    """
    if not isinstance(earth, EarthModel):
        raise SimulationError("a DAVE-ML vehicle flies over a planet: give earth= (an EarthModel)")
    if not isinstance(start, TrimResult | InitialCondition):
        raise SimulationError(f"start must be a TrimResult or an InitialCondition, not {start!r}")
    state0 = np.asarray(start.state, dtype=float)
    if state0.shape != (step.N_STATE,):
        raise SimulationError(f"a DAVE-ML start has {step.N_STATE} states, got {state0.shape}")
    every = int(record_every)
    window = int(record_window)
    if every < 1 or not 0 <= window <= (every - 1) // 2:
        raise SimulationError(
            f"record_every must be >= 1 and record_window within (record_every - 1) // 2, got "
            f"{record_every!r} and {record_window!r}"
        )
    inputs = inputs or DaveMLInputs()
    args = vehicle.kernel_args(run_parameters(vehicle, inputs, start, method), earth.params)
    started = time.perf_counter()
    states, aux = step.integrate(state0, dt, n_steps, every, window, args)
    steps = np.arange(n_steps + 1)
    phase = steps % every
    steps = steps[(phase <= window) | (phase >= every - window)]
    description = start.describe() if isinstance(start, TrimResult) else start.description
    metadata = {
        "vehicle": {"daveml": vehicle.name, "models": sorted(vehicle.models)},
        "earth": {"name": earth.name, "params": [float(p) for p in earth.params]},
        "start": description,
        "duration_s": float(n_steps * dt),
        "dt_s": float(dt),
        "record_every": every,
        "record_window": window,
        "integrator": method,
        "completed": True,
        "status": "completed",
    }
    history = daveml_history(steps, dt, states, aux, metadata)
    history.metadata["wall_time_s"] = time.perf_counter() - started
    return history
