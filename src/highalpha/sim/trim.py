"""Trim: steady wings-level flight, steady sideslip and steady (coordinated) turns.

The trim solves for the controls and attitude that make every acceleration of the 6-DOF model
zero, evaluating the *same compiled derivative* as the simulation (so a trimmed start holds):

=================  ======================================  ======================================
condition          unknowns                                equations (all zero)
=================  ======================================  ======================================
wings level        alpha, beta, dh, da, dr, throttle       udot, vdot, wdot, pdot, qdot, rdot
steady sideslip    alpha, phi, dh, da, dr, throttle        the same six
                   (beta given)
steady turn        alpha, beta, phi, dh, da, dr, throttle  the same six and, coordinated, ny = 0
                                                           (ball centred); or beta given
=================  ======================================  ======================================

Pitch attitude follows from the flight-path angle gamma (Stevens and Lewis, "Aircraft Control and
Simulation", eq. 3.6-3), the body rates of a turn at rate ``psi_dot`` are
``(p, q, r) = psi_dot (-sin theta, sin phi cos theta, cos phi cos theta)`` and the engine power
level is at its steady value for the throttle. The leading-edge flap is at its FCS schedule
(``dlef = 1.38 alpha - 9.05 qbar/ps + 1.45``, 0..25 deg) unless given, and the differential tail at
``dd_per_da * da``. The asymmetric TP-1538 tables make beta, da and dr slightly non-zero even in
wings-level flight.

**Recorded propulsion** (a vehicle with no engine model: an aircraft file flown with its declared
surfaces, :mod:`highalpha.sim.generic`) has no throttle. Its wings-level trim solves alpha, beta,
the surfaces of roles ``pitch``, ``roll`` and ``yaw`` and a thrust along the aircraft's thrust
axis at its thrust point (or, with the six propulsion channels held, the flight-path angle) for
the same six equations; with a roll or yaw surface missing or held, beta is 0 and only udot, wdot
and qdot are trimmed (the lateral residuals are reported). Other surfaces and model channels are
held at the given or default values. It is a separate function because its unknowns are the
aircraft file's surfaces and a thrust instead of the F-16's actuators and throttle, and its
controls reach the model as channels instead of the compiled FCS's surface vector; it shares the
result type, the equations and their acceptance, the solver loop, the initial guess from the lift
curve and the no-trim message.

A condition without trim (speed too low for 1 g within the alpha range, out of thrust, out of
control power) raises :class:`TrimError` naming the limiting control and the acceleration left.
The residuals come from the vehicle's own Earth model: over the rotating WGS-84 Earth the start
carries the Earth and transport rates of the local-level frame and the trim absorbs the Coriolis
(Eotvos) and centripetal terms, so it holds there as well (attitude relative to the local
geodetic NED axes; the body rates reported are relative to them).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import OptimizeResult, least_squares

from highalpha.aircraft import AircraftDataError
from highalpha.aircraft.engine import commanded_power
from highalpha.aircraft.geometry import STANDARD_GRAVITY_FT_S2
from highalpha.dynamics.atmosphere import AltitudeOutOfRange, us1976
from highalpha.dynamics.earth import ecef_from_geodetic, j2_gravity_ecef
from highalpha.fcs import F16ControlSystem, FcsTrimError
from highalpha.fcs import layout as fcs_layout
from highalpha.fcs.f16_control_laws import lef_schedule_deg
from highalpha.sim import layout as sim_layout
from highalpha.sim.runner import InitialCondition, evaluate_points
from highalpha.sim.vehicle import Vehicle, initial_state_from_flight

__all__ = [
    "TrimError",
    "TrimResult",
    "theta_from_flight_path",
    "trim",
    "trim_level",
    "trim_sideslip",
    "trim_turn",
]

_FT_S_PER_KT = 6076.115485564304 / 3600.0
_SURFACE_NAMES = fcs_layout.ACTUATOR_NAMES
# Residual acceptance: accelerations below these are round-off of the force build-up.
TRANSLATIONAL_TOLERANCE_FT_S2 = 1e-6
ROTATIONAL_TOLERANCE_RAD_S2 = 1e-7


class TrimError(ValueError):
    """No trim exists (or the FCS cannot hold it); the message names the limiting control."""


def theta_from_flight_path(alpha: float, beta: float, phi: float, gamma: float) -> float:
    """Pitch attitude (rad) for flight-path angle ``gamma`` (rad), Stevens and Lewis eq. 3.6-3."""
    a = math.cos(alpha) * math.cos(beta)
    b = math.sin(phi) * math.sin(beta) + math.cos(phi) * math.sin(alpha) * math.cos(beta)
    sg = math.sin(gamma)
    denominator = a * a - sg * sg
    return math.atan((a * b + sg * math.sqrt(max(a * a - sg * sg + b * b, 0.0))) / denominator)


@dataclass(frozen=True)
class TrimResult:
    """A trimmed flight condition, its residual accelerations and how to start from it.

    Angles in deg, rates in rad/s, airspeed in ft/s (``vtas_kt``/``vcas_kt`` in knots).
    ``residuals`` are the accelerations left: ``udot, vdot, wdot`` (ft/s^2), ``pdot, qdot, rdot``
    (rad/s^2), and ``ny`` (g) for a coordinated turn.

    A trim with recorded propulsion (module docstring) has ``surfaces`` keyed by the aircraft
    file's surface names, each in its unit; ``throttle`` and ``power_percent`` are NaN,
    ``thrust_lbf`` is the thrust along the thrust axis, ``propulsion`` the six propulsion channel
    values and ``channels`` the base values of every model channel (kernel order).
    """

    kind: str
    altitude_ft: float
    airspeed_ft_s: float
    gamma_deg: float
    turn_rate_deg_s: float
    heading_deg: float
    alpha_deg: float
    beta_deg: float
    phi_deg: float
    theta_deg: float
    rates_rad_s: tuple[float, float, float]
    surfaces: dict[str, float]
    throttle: float
    power_percent: float
    thrust_lbf: float
    mach: float
    qbar_psf: float
    vtas_kt: float
    vcas_kt: float
    nz_g: float
    ny_g: float
    residuals: dict[str, float]
    state: NDArray[np.float64] = field(repr=False)
    record: dict[str, float] = field(repr=False, compare=False)
    vehicle: Vehicle = field(repr=False, compare=False)
    evaluations: int = 0
    propulsion: dict[str, float] | None = None
    channels: NDArray[np.float64] | None = field(default=None, repr=False, compare=False)

    @property
    def declared(self) -> bool:
        """Trimmed with the aircraft file's declared surfaces and recorded propulsion."""
        return self.channels is not None

    @property
    def max_residual(self) -> float:
        """Largest residual magnitude (mixed units; all should be round-off)."""
        return max(abs(v) for v in self.residuals.values())

    def surface_vector(self) -> NDArray[np.float64]:
        """Trim surfaces in actuator order (deg)."""
        return np.array([self.surfaces[name] for name in _SURFACE_NAMES])

    def pilot_vector(self) -> NDArray[np.float64]:
        """Base pilot inputs: throttle, speed brake, nozzle commands and direct surfaces = trim."""
        pilot = np.zeros(fcs_layout.N_PILOT_INPUTS)
        pilot[fcs_layout.I_THROTTLE] = self.throttle
        pilot[fcs_layout.I_SPEED_BRAKE_DEG] = self.surfaces["dsb"]
        pilot[fcs_layout.I_NOZZLE_PITCH_DEG] = self.surfaces["nozzle_pitch"]
        pilot[fcs_layout.I_NOZZLE_YAW_DEG] = self.surfaces["nozzle_yaw"]
        pilot[fcs_layout.I_DH_DIRECT_DEG] = self.surfaces["dh"]
        pilot[fcs_layout.I_DA_DIRECT_DEG] = self.surfaces["da"]
        pilot[fcs_layout.I_DD_DIRECT_DEG] = self.surfaces["dd"]
        pilot[fcs_layout.I_DR_DIRECT_DEG] = self.surfaces["dr"]
        pilot[fcs_layout.I_DLEF_DIRECT_DEG] = self.surfaces["dlef"]
        return pilot

    def sensor_vector(self) -> NDArray[np.float64]:
        """What the FCS sensors read at trim (the compiled step's sensor definitions)."""
        rec = self.record
        sensors = np.zeros(fcs_layout.N_SENSORS)
        sensors[fcs_layout.SN_ALPHA_DEG] = rec["alpha"]
        sensors[fcs_layout.SN_BETA_DEG] = rec["beta"]
        sensors[fcs_layout.SN_P_RAD_S] = rec["p"]
        sensors[fcs_layout.SN_Q_RAD_S] = rec["q"]
        sensors[fcs_layout.SN_R_RAD_S] = rec["r"]
        sensors[fcs_layout.SN_NZ_G] = rec["nz"]
        sensors[fcs_layout.SN_NY_G] = rec["ny"]
        sensors[fcs_layout.SN_QBAR_PSF] = rec["qbar"]
        sensors[fcs_layout.SN_PS_PSF] = rec["ps"]
        sensors[fcs_layout.SN_MACH] = rec["mach"]
        sensors[fcs_layout.SN_VT_FPS] = rec["V"]
        return sensors

    def initial_condition(self, dt: float, vehicle: Vehicle | None = None) -> InitialCondition:
        """Start for a run at sample time ``dt`` (s): states and an FCS state that holds the trim.

        ``vehicle`` (default: the trimmed one) supplies the FCS parameters, so a trim can start a
        run with another FCS configuration (e.g. the FCS off: the surfaces then follow the direct
        inputs, which are the trim surfaces). Raises :class:`TrimError` if that FCS cannot hold
        the condition without a transient (e.g. alpha beyond the limiter's 1-g equilibrium).
        """
        vehicle = vehicle or self.vehicle
        if vehicle.earth.name != self.vehicle.earth.name:
            raise TrimError("trim with the Earth model of the run (the state layouts differ)")
        if self.channels is not None:
            # no FCS state: the surfaces are model channels, held at trim by their base values
            return InitialCondition(
                state=self.state.copy(),
                pilot=np.zeros(fcs_layout.N_PILOT_INPUTS),
                surfaces=np.zeros(fcs_layout.N_ACTUATORS),
                dt=float(dt),
                description=self.describe(),
                channels=self.channels.copy(),
            )
        surfaces = self.surface_vector()
        try:
            fcs_state = F16ControlSystem(vehicle.fcs, dt).initial_state(
                self.sensor_vector(), surfaces, self.pilot_vector(), strict=True
            )
        except FcsTrimError as error:
            raise TrimError(
                f"at alpha {self.alpha_deg:.2f} deg, {self.vcas_kt:.0f} KCAS: {error}"
            ) from None
        return InitialCondition(
            state=self.state.copy(),
            pilot=self.pilot_vector(),
            surfaces=surfaces,
            fcs_state=fcs_state,
            dt=float(dt),
            description=self.describe(),
        )

    def describe(self) -> str:
        """One line: condition and main trim values."""
        what = {
            "level": "wings-level",
            "sideslip": f"steady sideslip beta {self.beta_deg:.1f} deg",
            "turn": f"turn {self.turn_rate_deg_s:.2f} deg/s",
        }[self.kind]
        if self.declared:
            pitch = self.vehicle.aircraft.surface_for_role("pitch")
            assert pitch is not None
            controls = (
                f"{pitch.name} {self.surfaces[pitch.name]:.3f} {pitch.unit}, "
                f"thrust {self.thrust_lbf:.1f} lbf"
            )
        else:
            controls = f"dh {self.surfaces['dh']:.3f} deg, throttle {self.throttle:.4f}"
        return (
            f"{what} at {self.altitude_ft:.0f} ft, {self.airspeed_ft_s:.1f} ft/s "
            f"({self.vtas_kt:.0f} KTAS, {self.vcas_kt:.0f} KCAS, Mach {self.mach:.3f}), "
            f"gamma {self.gamma_deg:.1f} deg: alpha {self.alpha_deg:.3f} deg, {controls}"
        )

    def summary(self) -> dict[str, Any]:
        """JSON-able summary (for history metadata and reports)."""
        if self.declared:
            return self._declared_summary()
        return {
            "kind": self.kind,
            "altitude_ft": self.altitude_ft,
            "airspeed_ft_s": self.airspeed_ft_s,
            "vtas_kt": self.vtas_kt,
            "vcas_kt": self.vcas_kt,
            "mach": self.mach,
            "qbar_psf": self.qbar_psf,
            "gamma_deg": self.gamma_deg,
            "turn_rate_deg_s": self.turn_rate_deg_s,
            "alpha_deg": self.alpha_deg,
            "beta_deg": self.beta_deg,
            "phi_deg": self.phi_deg,
            "theta_deg": self.theta_deg,
            "rates_rad_s": list(self.rates_rad_s),
            "surfaces_deg": dict(self.surfaces),
            "throttle": self.throttle,
            "power_percent": self.power_percent,
            "thrust_lbf": self.thrust_lbf,
            "nz_g": self.nz_g,
            "ny_g": self.ny_g,
            "residuals": dict(self.residuals),
            "xcg": float(self.vehicle.aircraft.mass.xcg),
            "weight_lbf": float(self.vehicle.aircraft.mass.weight),
        }

    def _declared_summary(self) -> dict[str, Any]:
        aircraft = self.vehicle.aircraft
        return {
            "kind": self.kind,
            "aircraft": aircraft.name,
            "altitude_ft": self.altitude_ft,
            "airspeed_ft_s": self.airspeed_ft_s,
            "vtas_kt": self.vtas_kt,
            "vcas_kt": self.vcas_kt,
            "mach": self.mach,
            "qbar_psf": self.qbar_psf,
            "gamma_deg": self.gamma_deg,
            "alpha_deg": self.alpha_deg,
            "beta_deg": self.beta_deg,
            "theta_deg": self.theta_deg,
            "surfaces": dict(self.surfaces),
            "surface_units": {s.name: s.unit for s in aircraft.surfaces},
            "propulsion": dict(self.propulsion or {}),
            "thrust_lbf": self.thrust_lbf,
            "nz_g": self.nz_g,
            "residuals": dict(self.residuals),
            "weight_lbf": float(aircraft.mass.weight),
        }

    def __str__(self) -> str:
        lines = [self.describe()]
        if self.declared:
            units = {s.name: s.unit for s in self.vehicle.aircraft.surfaces}
            lines += [f"  {k:<16s} {v:12.5f} {units[k]}" for k, v in self.surfaces.items()]
            lines += [f"  {k:<16s} {v:12.3f}" for k, v in (self.propulsion or {}).items()]
            lines.append(f"  beta {self.beta_deg:.4f}, theta {self.theta_deg:.4f} deg")
            lines.append(
                "  residuals " + ", ".join(f"{k} {v:.2e}" for k, v in self.residuals.items())
            )
            return "\n".join(lines)
        lines.append(
            "  "
            + ", ".join(f"{k} {v:.4f}" for k, v in self.surfaces.items())
            + f" deg; thrust {self.thrust_lbf:.0f} lbf, power {self.power_percent:.2f} %"
        )
        lines.append(
            f"  beta {self.beta_deg:.4f}, phi {self.phi_deg:.4f}, theta {self.theta_deg:.4f} deg; "
            f"nz {self.nz_g:.4f} g"
        )
        lines.append("  residuals " + ", ".join(f"{k} {v:.2e}" for k, v in self.residuals.items()))
        return "\n".join(lines)


# --------------------------------------------------------------------------- solver
_ALL = ("alpha", "beta", "phi", "dh", "da", "dr", "throttle")
# unknown -> (what it is, unit), for the no-trim message
_MEANINGS = {
    "alpha": ("angle of attack", "deg"),
    "beta": ("sideslip", "deg"),
    "phi": ("bank angle", "deg"),
    "dh": ("stabilator (out of pitch control)", "deg"),
    "da": ("ailerons (out of roll control)", "deg"),
    "dr": ("rudder (out of yaw control)", "deg"),
    "throttle": ("throttle", ""),
    "thrust": ("thrust", "lbf"),
    "gamma": ("flight-path angle", "deg"),
}
_EQUATIONS = ("udot", "vdot", "wdot", "pdot", "qdot", "rdot")
_RECORD = {name: i for i, (name, _) in enumerate(sim_layout.CHANNELS)}


def _local_gravity(vehicle: Vehicle, altitude_ft: float, latitude_deg: float) -> float:
    """Gravity magnitude the trim uses: the flat Earth's, or WGS-84 effective gravity there."""
    if vehicle.earth.name == "flat":
        return float(vehicle.earth.params[0])
    params = vehicle.earth.params
    x, y, z = ecef_from_geodetic(math.radians(latitude_deg), 0.0, altitude_ft, params)
    gx, gy, gz = j2_gravity_ecef(x, y, z, params)
    omega = params[2]
    return float(math.sqrt((gx + omega**2 * x) ** 2 + (gy + omega**2 * y) ** 2 + gz**2))


def trim(
    vehicle: Vehicle,
    altitude_ft: float,
    airspeed_ft_s: float,
    *,
    gamma_deg: float = 0.0,
    turn_rate_deg_s: float = 0.0,
    load_factor: float | None = None,
    beta_deg: float | None = None,
    coordinated: bool = True,
    heading_deg: float = 0.0,
    speed_brake_deg: float = 0.0,
    nozzle_pitch_deg: float = 0.0,
    nozzle_yaw_deg: float = 0.0,
    lef_deg: float | None = None,
    alpha_limits_deg: tuple[float, float] = (-10.0, 45.0),
    latitude_deg: float = 0.0,
    longitude_deg: float = 0.0,
    surfaces: Mapping[str, float] | None = None,
    channels: Mapping[str, float] | None = None,
    propulsion: Sequence[float] | None = None,
) -> TrimResult:
    """Trim the vehicle in steady flight (see the module docstring for the cases).

    Parameters
    ----------
    vehicle
        The vehicle (its FCS LEF schedule sets the flap; its Earth model the gravity).
    altitude_ft, airspeed_ft_s
        Geometric altitude (ft) and true airspeed (ft/s).
    gamma_deg
        Flight-path angle, deg (climb positive).
    turn_rate_deg_s, load_factor
        Steady turn: heading rate (deg/s, + right) or load factor (level-turn relation
        ``psi_dot = g sqrt(n^2 - 1) / V``, right turn); zero for straight flight.
    beta_deg
        Sideslip to hold (deg). Straight flight: None is wings level (beta free), a value is a
        steady-heading sideslip (bank free). Turn: None with ``coordinated`` is ball centred
        (ny = 0), a value holds that sideslip.
    coordinated
        Turn with zero lateral specific force (ball centred) when ``beta_deg`` is None; else
        zero sideslip.
    heading_deg
        Initial heading, deg.
    speed_brake_deg, nozzle_pitch_deg, nozzle_yaw_deg
        Fixed at trim, deg.
    lef_deg
        Fixed leading-edge flap (deg); None: the FCS schedule at the trim alpha (required when
        the FCS LEF law is on).
    alpha_limits_deg
        Search range of alpha, deg.
    latitude_deg, longitude_deg
        Position over a WGS-84 Earth.
    surfaces, channels, propulsion
        Recorded propulsion only (module docstring): positions of the surfaces held (default 0
        inside their limits), values of other model channels held (default: the build-up's),
        and the six propulsion channel values held (then the flight-path angle is solved for).

    Raises
    ------
    TrimError
        Bad condition, or no trim within the control limits (the message says which limit).
    """
    for name, value in (
        ("altitude_ft", altitude_ft),
        ("airspeed_ft_s", airspeed_ft_s),
        ("gamma_deg", gamma_deg),
        ("turn_rate_deg_s", turn_rate_deg_s),
    ):
        if not (isinstance(value, int | float) and math.isfinite(value)):
            raise TrimError(f"trim: {name} must be a finite number, got {value!r}")
    if airspeed_ft_s <= 0.0:
        raise TrimError(f"trim: airspeed must be positive, got {airspeed_ft_s!r} ft/s")
    try:
        atmosphere = us1976(altitude_ft, units="US")
    except AltitudeOutOfRange as error:
        raise TrimError(f"trim: {error}") from None
    gravity = _local_gravity(vehicle, altitude_ft, latitude_deg)
    if vehicle.propulsion == "recorded":
        engine_options = {
            "turn_rate_deg_s": turn_rate_deg_s != 0.0,
            "load_factor": load_factor is not None,
            "beta_deg": beta_deg is not None,
            "speed_brake_deg": speed_brake_deg != 0.0,
            "nozzle_pitch_deg": nozzle_pitch_deg != 0.0,
            "nozzle_yaw_deg": nozzle_yaw_deg != 0.0,
            "lef_deg": lef_deg is not None,
        }
        given = [name for name, used in engine_options.items() if used]
        if given:
            raise TrimError(
                f"trim: {given[0]} is not for a vehicle with recorded propulsion (wings level "
                "only; hold a surface with surfaces=)"
            )
        return _trim_recorded(
            vehicle,
            altitude_ft,
            airspeed_ft_s,
            gravity=gravity,
            gamma_deg=gamma_deg,
            heading_deg=heading_deg,
            surfaces=surfaces,
            channels=channels,
            propulsion=propulsion,
            alpha_limits_deg=alpha_limits_deg,
            latitude_deg=latitude_deg,
            longitude_deg=longitude_deg,
        )
    if surfaces is not None or channels is not None or propulsion is not None:
        raise TrimError("trim: surfaces, channels and propulsion are for recorded propulsion")
    if not 0.0 <= speed_brake_deg <= 60.0:
        raise TrimError(f"trim: speed brake {speed_brake_deg!r} deg is outside 0..60")
    if load_factor is not None:
        if turn_rate_deg_s:
            raise TrimError("trim: give turn_rate_deg_s or load_factor, not both")
        if not load_factor >= 1.0:
            raise TrimError(f"trim: load factor of a level turn must be >= 1, got {load_factor!r}")
        turn_rate_deg_s = math.degrees(gravity * math.sqrt(load_factor**2 - 1.0) / airspeed_ft_s)
    turning = turn_rate_deg_s != 0.0
    if not turning:
        kind = "level" if beta_deg is None else "sideslip"
        unknowns = (
            ("alpha", "beta", "dh", "da", "dr", "throttle")
            if beta_deg is None
            else ("alpha", "phi", "dh", "da", "dr", "throttle")
        )
        ball = False
    else:
        kind = "turn"
        if beta_deg is None and coordinated:
            unknowns = _ALL
            ball = True
        else:
            unknowns = ("alpha", "phi", "dh", "da", "dr", "throttle")
            beta_deg = 0.0 if beta_deg is None else beta_deg
            ball = False
    fixed = {"beta": beta_deg if beta_deg is not None else 0.0, "phi": 0.0}
    fcs_params = vehicle.fcs_vector(1.0 / 120.0)
    lef_law = vehicle.fcs.fcs_on and vehicle.fcs.lef_on
    if lef_deg is not None and lef_law:
        raise TrimError("trim: lef_deg is fixed but the FCS LEF schedule is on (switch it off)")
    qbar = 0.5 * float(atmosphere.density) * airspeed_ft_s**2
    ps = float(atmosphere.pressure)
    psi_dot = math.radians(turn_rate_deg_s)
    gamma = math.radians(gamma_deg)
    psi = math.radians(heading_deg)
    dd_per_da = vehicle.fcs.dd_per_da
    # Residuals from the run's own Earth model: over WGS-84 they include the Coriolis (Eotvos)
    # and transport terms, so the trimmed start holds there too.
    solve_vehicle = vehicle

    def condition(z: NDArray[np.float64]) -> dict[str, float]:
        values = dict(fixed)
        values.update(zip(unknowns, z, strict=True))
        return values

    def build(values: dict[str, float]) -> tuple[NDArray, NDArray, float, tuple]:
        alpha = math.radians(values["alpha"])
        beta = math.radians(values["beta"])
        phi = math.radians(values["phi"])
        theta = theta_from_flight_path(alpha, beta, phi, gamma)
        rates = (
            -psi_dot * math.sin(theta),
            psi_dot * math.sin(phi) * math.cos(theta),
            psi_dot * math.cos(phi) * math.cos(theta),
        )
        velocity = (
            airspeed_ft_s * math.cos(alpha) * math.cos(beta),
            airspeed_ft_s * math.sin(beta),
            airspeed_ft_s * math.sin(alpha) * math.cos(beta),
        )
        throttle = float(values["throttle"])
        state = initial_state_from_flight(
            solve_vehicle,
            altitude_ft=altitude_ft,
            velocity_body_ft_s=velocity,
            euler_rad=(phi, theta, psi),
            body_rates_rad_s=rates,
            power_percent=float(commanded_power(throttle)),
            latitude_deg=latitude_deg,
            longitude_deg=longitude_deg,
        )
        if lef_deg is None:
            lef = float(lef_schedule_deg(fcs_params, values["alpha"], qbar, ps)[1])
        else:
            lef = float(lef_deg)
        surfaces = np.array(
            [
                values["dh"],
                values["da"],
                dd_per_da * values["da"],
                values["dr"],
                lef,
                speed_brake_deg,
                nozzle_pitch_deg,
                nozzle_yaw_deg,
            ]
        )
        return state, surfaces, throttle, (phi, theta, rates)

    counter = {"evaluations": 0}

    equations = _EQUATIONS + (("ny",) if ball else ())

    def evaluate(points: NDArray[np.float64]) -> NDArray[np.float64]:
        built = [build(condition(z)) for z in points]
        records, _ = evaluate_points(
            solve_vehicle,
            np.stack([b[0] for b in built]),
            np.stack([b[1] for b in built]),
            np.array([b[2] for b in built]),
        )
        counter["evaluations"] += len(points)
        return _residual_rows(records, equations, gravity)

    steps = np.array([1e-6 if name != "throttle" else 1e-8 for name in unknowns])

    limits = {
        "alpha": alpha_limits_deg,
        "beta": (-30.0, 30.0),
        "phi": (-89.0, 89.0),
        "throttle": (0.0, 1.0),
    }
    for name in ("dh", "da", "dr"):
        spec = vehicle.fcs.actuators[name]
        limits[name] = (spec.min_deg, spec.max_deg)
    lower = np.array([limits[n][0] for n in unknowns])
    upper = np.array([limits[n][1] for n in unknowns])
    guesses = _initial_guesses(
        vehicle, qbar, gravity, turn_rate_deg_s, airspeed_ft_s, unknowns, alpha_limits_deg
    )
    best = _least_squares(
        evaluate,
        guesses,
        lower,
        upper,
        steps,
        np.where(np.array(unknowns) == "throttle", 0.05, 1.0),
        equations,
    )
    values = condition(best.x)
    if not _converged(best.fun, equations):
        raise TrimError(
            _no_trim_message(
                values,
                best.fun,
                equations,
                unknowns,
                lower,
                upper,
                altitude_ft,
                airspeed_ft_s,
                gravity,
            )
        )
    state, surfaces, throttle, (phi, theta, rates) = build(values)
    records, _ = evaluate_points(
        solve_vehicle, state[None, :], surfaces[None, :], np.array([throttle])
    )
    row = records[0]
    record = {name: float(row[i]) for i, (name, _) in enumerate(sim_layout.CHANNELS)}
    residuals = {
        "udot": record["udot"],
        "vdot": record["vdot"],
        "wdot": record["wdot"],
        "pdot": record["pdot"],
        "qdot": record["qdot"],
        "rdot": record["rdot"],
    }
    if ball:
        residuals["ny"] = record["ny"]
    return TrimResult(
        kind=kind,
        altitude_ft=float(altitude_ft),
        airspeed_ft_s=float(airspeed_ft_s),
        gamma_deg=float(gamma_deg),
        turn_rate_deg_s=float(turn_rate_deg_s),
        heading_deg=float(heading_deg),
        alpha_deg=float(values["alpha"]),
        beta_deg=float(values["beta"]),
        phi_deg=math.degrees(phi),
        theta_deg=math.degrees(theta),
        rates_rad_s=tuple(float(r) for r in rates),
        surfaces={name: float(surfaces[i]) for i, name in enumerate(_SURFACE_NAMES)},
        throttle=throttle,
        power_percent=float(state[sim_layout.X_POWER]),
        thrust_lbf=record["thrust"],
        mach=record["mach"],
        qbar_psf=record["qbar"],
        vtas_kt=record["vtas_kt"],
        vcas_kt=record["vcas_kt"],
        nz_g=record["nz"],
        ny_g=record["ny"],
        residuals=residuals,
        state=state,
        record=record,
        vehicle=vehicle,
        evaluations=counter["evaluations"],
    )


def _residual_rows(
    records: NDArray[np.float64], equations: Sequence[str], gravity: float
) -> NDArray[np.float64]:
    """The trim equations of each record row: accelerations in g, angular ones in rad/s^2."""
    rows = []
    for name in equations:
        column = records[:, _RECORD[name]]
        rows.append(column / gravity if name in ("udot", "vdot", "wdot") else column)
    return np.stack(rows, axis=1)


def _converged(residual: NDArray[np.float64], equations: Sequence[str]) -> bool:
    """Every equation within its acceptance (translational ones are in g)."""
    for value, name in zip(residual, equations, strict=True):
        if name in ("pdot", "qdot", "rdot"):
            limit = ROTATIONAL_TOLERANCE_RAD_S2
        else:
            limit = TRANSLATIONAL_TOLERANCE_FT_S2 / STANDARD_GRAVITY_FT_S2
        if not abs(value) < limit:
            return False
    return True


def _least_squares(
    evaluate: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    guesses: Sequence[NDArray[np.float64]],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    steps: NDArray[np.float64],
    x_scale: NDArray[np.float64],
    equations: Sequence[str],
) -> OptimizeResult:
    """Bounded least squares from each guess in turn until one converges; the best solution.

    ``evaluate`` maps points ``(m, n)`` to their equations ``(m, k)`` in one batch (the
    Jacobian's forward differences are one call of ``n + 1`` points).
    """

    def fun(z: NDArray[np.float64]) -> NDArray[np.float64]:
        return evaluate(z[None, :])[0]

    def jac(z: NDArray[np.float64]) -> NDArray[np.float64]:
        points = np.repeat(z[None, :], len(z) + 1, axis=0)
        for j in range(len(z)):
            points[j + 1, j] += steps[j] if z[j] + steps[j] <= upper[j] else -steps[j]
        values = evaluate(points)
        return ((values[1:] - values[0]) / (points[1:] - z).sum(axis=1)[:, None]).T

    best = None
    for guess in guesses:
        z0 = np.clip(guess, lower + 1e-9, upper - 1e-9)
        solution = least_squares(
            fun,
            z0,
            jac=jac,
            bounds=(lower, upper),
            method="trf",
            xtol=1e-15,
            ftol=1e-15,
            gtol=1e-15,
            max_nfev=200,
            x_scale=x_scale,
        )
        if best is None or solution.cost < best.cost:
            best = solution
        if _converged(solution.fun, equations):
            break
    assert best is not None
    return best


def _alpha_for_lift(grid: NDArray[np.float64], lift: NDArray[np.float64], needed: float) -> float:
    """First alpha of ``grid`` whose lift reaches ``needed`` (the last one if none does)."""
    above = np.flatnonzero(lift >= needed)
    return float(grid[above[0]]) if above.size else float(grid[-1])


def _initial_guesses(
    vehicle: Vehicle,
    qbar: float,
    gravity: float,
    turn_rate_deg_s: float,
    airspeed: float,
    unknowns: tuple[str, ...],
    alpha_limits: tuple[float, float],
) -> list[NDArray[np.float64]]:
    """Starting points: alpha from the lift curve at dh = 0 for the load factor, then others."""
    mass = vehicle.aircraft.mass
    load = math.hypot(1.0, math.radians(turn_rate_deg_s) * airspeed / gravity)
    cl_needed = (
        load
        * mass.weight
        * gravity
        / STANDARD_GRAVITY_FT_S2
        / (qbar * vehicle.aircraft.geometry.wing_area)
    )
    grid = np.linspace(max(alpha_limits[0], -5.0), min(alpha_limits[1], 40.0), 91)
    result = vehicle.model.evaluate(keep="totals", alpha=grid, V=airspeed, xcg=mass.xcg)
    alpha_guess = _alpha_for_lift(grid, result.stability_axes()["CL"], cl_needed)
    phi_guess = math.degrees(math.atan(math.radians(turn_rate_deg_s) * airspeed / gravity))
    guesses = []
    for alpha, dh, throttle in (
        (alpha_guess, -2.0, 0.4),
        (alpha_guess + 3.0, -5.0, 0.8),
        (max(alpha_guess - 2.0, alpha_limits[0]), 0.0, 0.2),
        (20.0, -8.0, 0.9),
    ):
        start = {
            "alpha": alpha,
            "beta": 0.0,
            "phi": phi_guess,
            "dh": dh,
            "da": 0.0,
            "dr": 0.0,
            "throttle": throttle,
        }
        guesses.append(np.array([start[n] for n in unknowns]))
    return guesses


def _no_trim_message(
    values: Mapping[str, float],
    residual: NDArray[np.float64],
    equations: Sequence[str],
    unknowns: Sequence[str],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    altitude_ft: float,
    airspeed_ft_s: float,
    gravity: float,
    meanings: Mapping[str, tuple[str, str]] = _MEANINGS,
) -> str:
    names = list(equations)
    translational = np.array([name in ("udot", "vdot", "wdot") for name in names])
    scaled = np.where(translational, residual * gravity, residual)
    worst = int(np.argmax(np.abs(residual)))
    unit = "ft/s^2" if translational[worst] else ("g" if names[worst] == "ny" else "rad/s^2")
    limited = []
    for j, name in enumerate(unknowns):
        span = upper[j] - lower[j]
        value = values[name]
        if value >= upper[j] - 1e-6 * span:
            limited.append((name, "upper", upper[j]))
        elif value <= lower[j] + 1e-6 * span:
            limited.append((name, "lower", lower[j]))
    reasons = []
    for name, side, bound in limited:
        if name == "throttle" and side == "upper":
            reasons.append("throttle at full afterburner (out of thrust)")
        elif name == "throttle":
            reasons.append(
                "throttle at idle with thrust to spare (descend or open the speed brake)"
            )
        elif name == "thrust" and side == "upper":
            reasons.append(f"thrust at its {bound:g} lbf search limit (out of thrust)")
        elif name == "thrust":
            reasons.append("thrust at zero with drag to spare (descend)")
        elif name == "alpha" and side == "upper":
            reasons.append(
                f"alpha at its {bound:g} deg search limit (airspeed too low for this load factor)"
            )
        else:
            meaning, unit_text = meanings[name]
            reasons.append(f"{meaning} at its {side} limit {bound:g} {unit_text}".rstrip())
    if not reasons and names[worst] == "wdot" and residual[worst] > 0.0:
        reasons.append(
            "not enough lift at any alpha in the search range (airspeed below the stall speed "
            "for this load factor)"
        )
    if not reasons:
        reasons.append("the solver found no equilibrium within the control limits")
    kt = airspeed_ft_s / _FT_S_PER_KT
    return (
        f"no trim at {altitude_ft:g} ft, {airspeed_ft_s:g} ft/s ({kt:.0f} KTAS): "
        f"{'; '.join(reasons)}; {names[worst]} = {scaled[worst]:.3g} {unit} left"
    )


def _thrust_propulsion(vehicle: Vehicle, thrust: float) -> NDArray[np.float64]:
    """Force and moment about the c.g. of ``thrust`` along the aircraft's thrust axis."""
    aircraft = vehicle.aircraft
    axis = np.asarray(aircraft.thrust_axis, dtype=np.float64)
    cg = vehicle.cg_position_ft()
    point = cg if aircraft.thrust_point_ft is None else np.asarray(aircraft.thrust_point_ft)
    force = thrust * axis
    return np.concatenate([force, np.cross(point - cg, force)])


def _trim_recorded(
    vehicle: Vehicle,
    altitude_ft: float,
    airspeed_ft_s: float,
    *,
    gravity: float,
    gamma_deg: float,
    heading_deg: float,
    surfaces: Mapping[str, float] | None,
    channels: Mapping[str, float] | None,
    propulsion: Sequence[float] | None,
    alpha_limits_deg: tuple[float, float],
    latitude_deg: float,
    longitude_deg: float,
) -> TrimResult:
    """Wings-level trim with the declared pitch surface and recorded propulsion (module doc)."""
    aircraft = vehicle.aircraft
    pitch = aircraft.surface_for_role("pitch")
    if pitch is None:
        raise TrimError(f"aircraft {aircraft.name}: no surface has role pitch; declare one to trim")
    names = vehicle.model_channels()
    fixed = dict(channels or {})
    unknown = sorted(set(fixed) - set(names))
    if unknown:
        raise TrimError(f"trim: {unknown[0]!r} is not a model channel of this vehicle")
    held = {s.name: s.clip(0.0) for s in aircraft.surfaces}
    for name, value in (surfaces or {}).items():
        try:
            surface = aircraft.surface(name)
        except AircraftDataError as error:
            raise TrimError(f"trim: {error}") from None
        held[surface.name] = surface.clip(value)
    fed = {item for surface in aircraft.surfaces for item in surface.feeds}
    if sorted(fed & set(fixed)):
        raise TrimError(f"trim: {sorted(fed & set(fixed))[0]!r} is a surface's; give surfaces=")
    held_propulsion = None if propulsion is None else np.asarray(propulsion, dtype=np.float64)
    if held_propulsion is not None and held_propulsion.shape != (6,):
        raise TrimError("trim: propulsion must give the six propulsion channels")
    third = "thrust" if held_propulsion is None else "gamma"
    # lateral axes trimmed as the F-16's wings level (beta, roll and yaw surfaces) when both
    # surfaces are declared and not held; else beta = 0 and only udot, wdot, qdot are trimmed
    lateral = [aircraft.surface_for_role(role) for role in ("roll", "yaw")]
    free = [s for s in lateral if s is not None and s.name not in (surfaces or {})]
    lateral_free = len(free) == 2
    unknowns = ("alpha", pitch.name, third) + (
        ("beta", free[0].name, free[1].name) if lateral_free else ()
    )
    equations = _EQUATIONS if lateral_free else ("udot", "wdot", "qdot")
    weight = float(aircraft.mass.weight)
    psi = math.radians(heading_deg)

    def build(z: NDArray[np.float64]) -> tuple[NDArray, NDArray, dict[str, float], float, float]:
        point = dict(zip(unknowns, z, strict=True))
        alpha = math.radians(point["alpha"])
        beta = math.radians(point.get("beta", 0.0))
        if held_propulsion is None:
            gamma, thrust = math.radians(gamma_deg), _thrust_propulsion(vehicle, point["thrust"])
        else:
            gamma, thrust = math.radians(point["gamma"]), held_propulsion
        theta = theta_from_flight_path(alpha, beta, 0.0, gamma)
        state = initial_state_from_flight(
            vehicle,
            altitude_ft=altitude_ft,
            velocity_body_ft_s=(
                airspeed_ft_s * math.cos(alpha) * math.cos(beta),
                airspeed_ft_s * math.sin(beta),
                airspeed_ft_s * math.sin(alpha) * math.cos(beta),
            ),
            euler_rad=(0.0, theta, psi),
            body_rates_rad_s=(0.0, 0.0, 0.0),
            power_percent=0.0,
            latitude_deg=latitude_deg,
            longitude_deg=longitude_deg,
        )
        positions = {name: float(point.get(name, value)) for name, value in held.items()}
        values = vehicle.base_channels()
        values[: len(sim_layout.PROPULSION_CHANNELS)] = thrust
        for name, value in fixed.items():
            values[names.index(name)] = value
        for surface in aircraft.surfaces:
            for name in surface.feeds:
                values[names.index(name)] = surface.sign * positions[surface.name]
        return state, values, positions, theta, gamma

    counter = {"evaluations": 0}

    def records(points: NDArray[np.float64]) -> NDArray[np.float64]:
        built = [build(z) for z in points]
        rows, _ = evaluate_points(
            vehicle,
            np.stack([b[0] for b in built]),
            np.zeros((len(built), fcs_layout.N_ACTUATORS)),
            np.zeros(len(built)),
            channels=np.stack([b[1] for b in built]),
        )
        counter["evaluations"] += len(points)
        return rows

    limits = {
        "alpha": alpha_limits_deg,
        "beta": (-30.0, 30.0),
        "thrust": (0.0, 2.0 * weight),
        "gamma": (-30.0, 30.0),
    } | {s.name: (s.min, s.max) for s in (pitch, *free)}
    lower = np.array([limits[n][0] for n in unknowns])
    upper = np.array([limits[n][1] for n in unknowns])
    span = np.maximum(upper - lower, 1e-3)
    # the thrust by weight, surfaces by their travel, angles in deg
    scale = {"thrust": 0.01 * weight} | {
        s.name: span[unknowns.index(s.name)] / 40.0 for s in (pitch, *free)
    }
    steps = np.array([1e-6 * (weight if n == "thrust" else 1.0) for n in unknowns])
    steps[1:2] = 1e-6 * span[1]
    x_scale = np.array([scale.get(n, 1.0) for n in unknowns])

    # initial guess: alpha from the lift curve at the pitch surface's zero, thrust = drag there
    grid = np.linspace(max(alpha_limits_deg[0], -5.0), min(alpha_limits_deg[1], 40.0), 91)
    base = np.array([pitch.clip(0.0) if n == pitch.name else 0.0 for n in unknowns])
    sweep = np.repeat(base[None, :], grid.size, axis=0)
    sweep[:, 0] = grid
    curve = records(sweep)
    a = np.radians(grid)
    x_aero, z_aero = curve[:, _RECORD["X_aero"]], curve[:, _RECORD["Z_aero"]]
    lift = -z_aero * np.cos(a) + x_aero * np.sin(a)
    needed = weight * gravity / STANDARD_GRAVITY_FT_S2 * math.cos(math.radians(gamma_deg))
    alpha_guess = _alpha_for_lift(grid, lift, needed)
    drag = float(np.interp(alpha_guess, grid, -x_aero * np.cos(a) - z_aero * np.sin(a)))
    guesses = []
    for alpha, surface in (
        (alpha_guess, 0.0),
        (alpha_guess + 3.0, -0.3 * pitch.max),
        (max(alpha_guess - 2.0, lower[0]), 0.3 * pitch.max),
    ):
        guess = base.copy()
        guess[0], guess[1] = alpha, pitch.clip(surface)
        guess[2] = min(max(drag, 0.0), upper[2]) if third == "thrust" else 0.0
        guesses.append(guess)
    best = _least_squares(
        lambda points: _residual_rows(records(points), equations, gravity),
        guesses,
        lower,
        upper,
        steps,
        x_scale,
        equations,
    )
    if not _converged(best.fun, equations):
        meanings = _MEANINGS | {
            s.name: (f"{s.name} (out of {s.role} control)", s.unit) for s in (pitch, *free)
        }
        raise TrimError(
            f"aircraft {aircraft.name}: "
            + _no_trim_message(
                dict(zip(unknowns, best.x, strict=True)),
                best.fun,
                equations,
                unknowns,
                lower,
                upper,
                altitude_ft,
                airspeed_ft_s,
                gravity,
                meanings,
            )
        )
    state, values, positions, theta, gamma = build(best.x)
    row = records(best.x[None, :])[0]
    record = {name: float(row[i]) for i, (name, _) in enumerate(sim_layout.CHANNELS)}
    thrust = values[: len(sim_layout.PROPULSION_CHANNELS)]
    axis = np.asarray(aircraft.thrust_axis, dtype=np.float64)
    return TrimResult(
        kind="level",
        altitude_ft=float(altitude_ft),
        airspeed_ft_s=float(airspeed_ft_s),
        gamma_deg=math.degrees(gamma),
        turn_rate_deg_s=0.0,
        heading_deg=float(heading_deg),
        alpha_deg=float(best.x[0]),
        beta_deg=float(dict(zip(unknowns, best.x, strict=True)).get("beta", 0.0)),
        phi_deg=0.0,
        theta_deg=math.degrees(theta),
        rates_rad_s=(0.0, 0.0, 0.0),
        surfaces=positions,
        throttle=math.nan,
        power_percent=math.nan,
        thrust_lbf=float(best.x[2]) if third == "thrust" else float(thrust[:3] @ axis),
        mach=record["mach"],
        qbar_psf=record["qbar"],
        vtas_kt=record["vtas_kt"],
        vcas_kt=record["vcas_kt"],
        nz_g=record["nz"],
        ny_g=record["ny"],
        residuals={name: record[name] for name in _EQUATIONS},
        state=state,
        record=record,
        vehicle=vehicle,
        evaluations=counter["evaluations"],
        propulsion={
            name: float(value)
            for (name, _), value in zip(sim_layout.PROPULSION_CHANNELS, thrust, strict=True)
        },
        channels=values,
    )


def trim_level(
    vehicle: Vehicle, altitude_ft: float, airspeed_ft_s: float, gamma_deg: float = 0.0, **options
) -> TrimResult:
    """Wings-level steady flight (climb or descent at ``gamma_deg``)."""
    return trim(vehicle, altitude_ft, airspeed_ft_s, gamma_deg=gamma_deg, **options)


def trim_sideslip(
    vehicle: Vehicle, altitude_ft: float, airspeed_ft_s: float, beta_deg: float, **options
) -> TrimResult:
    """Steady-heading sideslip at ``beta_deg`` (bank, aileron and rudder trimmed)."""
    return trim(vehicle, altitude_ft, airspeed_ft_s, beta_deg=beta_deg, **options)


def trim_turn(
    vehicle: Vehicle,
    altitude_ft: float,
    airspeed_ft_s: float,
    *,
    turn_rate_deg_s: float = 0.0,
    load_factor: float | None = None,
    **options,
) -> TrimResult:
    """Steady (coordinated by default) turn at a heading rate or a load factor."""
    if not turn_rate_deg_s and load_factor is None:
        raise TrimError("trim_turn: give turn_rate_deg_s or load_factor")
    return trim(
        vehicle,
        altitude_ft,
        airspeed_ft_s,
        turn_rate_deg_s=turn_rate_deg_s,
        load_factor=load_factor,
        **options,
    )
