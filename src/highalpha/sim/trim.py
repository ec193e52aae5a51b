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

**Recorded propulsion** (a vehicle with no engine model) is trimmed wings level by
:mod:`highalpha.sim.trim_recorded`, with the aircraft file's surfaces and a thrust as unknowns. The
equations, their acceptance and the solver loop are in :mod:`highalpha.sim.trim_solver`, the
result type in :mod:`highalpha.sim.trim_result`.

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

import numpy as np
from numpy.typing import NDArray

from highalpha.aircraft.engine import commanded_power
from highalpha.dynamics.atmosphere import AltitudeOutOfRange, us1976
from highalpha.fcs.f16_control_laws import lef_schedule_deg
from highalpha.sim import layout as sim_layout
from highalpha.sim.runner import evaluate_points
from highalpha.sim.trim_recorded import _trim_recorded
from highalpha.sim.trim_result import _SURFACE_NAMES, TrimError, TrimResult
from highalpha.sim.trim_solver import (
    _EQUATIONS,
    ROTATIONAL_TOLERANCE_RAD_S2,
    TRANSLATIONAL_TOLERANCE_FT_S2,
    _alpha_for_lift,
    _converged,
    _least_squares,
    _local_gravity,
    _no_trim_message,
    _residual_rows,
    theta_from_flight_path,
)
from highalpha.sim.vehicle import Vehicle, initial_state_from_flight
from highalpha.units import STANDARD_GRAVITY_FT_S2

__all__ = [
    "ROTATIONAL_TOLERANCE_RAD_S2",
    "TRANSLATIONAL_TOLERANCE_FT_S2",
    "TrimError",
    "TrimResult",
    "theta_from_flight_path",
    "trim",
    "trim_level",
    "trim_sideslip",
    "trim_turn",
]

_ALL = ("alpha", "beta", "phi", "dh", "da", "dr", "throttle")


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

    def state_at(
        alpha: float,
        beta: float,
        euler: tuple[float, ...],
        rates: tuple[float, ...],
        throttle: float,
    ) -> NDArray:
        """The vehicle state at the trim's flight condition (angles in rad)."""
        velocity = (
            airspeed_ft_s * math.cos(alpha) * math.cos(beta),
            airspeed_ft_s * math.sin(beta),
            airspeed_ft_s * math.sin(alpha) * math.cos(beta),
        )
        return initial_state_from_flight(
            solve_vehicle,
            altitude_ft=altitude_ft,
            velocity_body_ft_s=velocity,
            euler_rad=euler,
            body_rates_rad_s=rates,
            power_percent=float(commanded_power(throttle)),
            latitude_deg=latitude_deg,
            longitude_deg=longitude_deg,
        )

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
        throttle = float(values["throttle"])
        state = state_at(alpha, beta, (phi, theta, psi), rates, throttle)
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

    def lift_curve(grid: NDArray[np.float64]) -> NDArray[np.float64]:
        # CL at zero sideslip, rates and surfaces through the same compiled derivative as the
        # solution, so that the trim compiles no other kernel
        states = np.stack(
            [
                state_at(
                    math.radians(a), 0.0, (0.0, math.radians(a) + gamma, psi), (0.0, 0.0, 0.0), 0.0
                )
                for a in grid
            ]
        )
        surfaces = np.zeros((grid.size, len(_SURFACE_NAMES)))
        records, _ = evaluate_points(solve_vehicle, states, surfaces, np.zeros(grid.size))
        return records[:, sim_layout.R_CL]

    guesses = _initial_guesses(
        vehicle,
        lift_curve,
        qbar,
        gravity,
        turn_rate_deg_s,
        airspeed_ft_s,
        unknowns,
        alpha_limits_deg,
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


def _initial_guesses(
    vehicle: Vehicle,
    lift_curve: Callable[[NDArray[np.float64]], NDArray[np.float64]],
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
    alpha_guess = _alpha_for_lift(grid, lift_curve(grid), cl_needed)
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
