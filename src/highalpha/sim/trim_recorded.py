"""Wings-level trim with recorded propulsion: the declared surfaces and a thrust along an axis.

A vehicle with no engine model (an aircraft file flown with its declared surfaces,
:mod:`highalpha.sim.generic`) has no throttle and no compiled FCS. Its trim is still the root of
the equations of :mod:`highalpha.sim.trim_solver`, with other unknowns:

- roll and yaw surfaces declared and not held: unknowns alpha, beta, the surfaces of roles
  ``pitch``, ``roll`` and ``yaw`` and the thrust T; equations udot, vdot, wdot, pdot, qdot, rdot;
- otherwise: unknowns alpha, the ``pitch`` surface and T (beta = 0); equations udot, wdot, qdot.

The thrust acts along the aircraft's unit thrust axis ``e`` at its thrust point ``r_T`` (the c.g.
if none): force ``F = T e``, moment about the c.g. ``M = (r_T - r_cg) x F``, which fill the six
propulsion channels. With those six channels held (``propulsion=``), the flight-path angle is
solved for in place of T. The lateral residuals of the reduced case are reported, not trimmed.
Other surfaces are held at the given positions (default 0, clipped to their limits) and other
model channels at the given or the build-up's values; each surface reaches the model through its
channels (``feeds``) as ``sign * position``. The initial alpha is the first of a grid whose
aerodynamic lift (from the body forces, ``L = -Z cos alpha + X sin alpha``) reaches
``W cos gamma``, the thrust the drag there.

It is a function of its own because its unknowns are the aircraft file's surfaces and a thrust
instead of the F-16's actuators and throttle, and its controls reach the model as channels
instead of the compiled FCS's surface vector; the result type (:class:`TrimResult`), the
equations, their acceptance, the solver loop, the lift-curve guess and the no-trim message are
the F-16 trim's.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from highalpha.aircraft import AircraftDataError
from highalpha.fcs import layout as fcs_layout
from highalpha.sim import layout as sim_layout
from highalpha.sim.runner import evaluate_points
from highalpha.sim.trim_result import TrimError, TrimResult
from highalpha.sim.trim_solver import (
    _EQUATIONS,
    _MEANINGS,
    _RECORD,
    _alpha_for_lift,
    _converged,
    _least_squares,
    _no_trim_message,
    _residual_rows,
    theta_from_flight_path,
)
from highalpha.sim.vehicle import Vehicle, initial_state_from_flight
from highalpha.units import STANDARD_GRAVITY_FT_S2

__all__: list[str] = []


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
