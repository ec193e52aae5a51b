"""The trim equations, their acceptance and the solver loop shared by every trim.

A trim is a root of the six body-axis accelerations of the compiled derivative (and, for a
coordinated turn, of the lateral specific force): the *equations* ``udot, vdot, wdot`` (scaled by
the local gravity, so in g), ``pdot, qdot, rdot`` (rad/s^2) and ``ny`` (g) are read from the
records of :func:`highalpha.sim.runner.evaluate_points`. A trim is accepted when every
translational acceleration is below :data:`TRANSLATIONAL_TOLERANCE_FT_S2` and every angular one
below :data:`ROTATIONAL_TOLERANCE_RAD_S2` (the round-off of the force build-up).

The solver is a bounded least squares (trust-region reflective) from each initial guess in turn
until one is accepted; its Jacobian is one batch of forward differences (``n + 1`` points in one
call of the compiled kernel). The initial alpha is the first of a grid whose lift reaches the
weight times the load factor. The gravity of the equations is the flat Earth's, or over WGS-84 the
effective gravity at the latitude (J2 attraction plus the centripetal term of the Earth's
rotation).

Pitch attitude follows from the flight-path angle (Stevens and Lewis, "Aircraft Control and
Simulation", eq. 3.6-3): with ``a = cos alpha cos beta`` and
``b = sin phi sin beta + cos phi sin alpha cos beta``,
``tan theta = (a b + sin gamma sqrt(a^2 - sin^2 gamma + b^2)) / (a^2 - sin^2 gamma)``.

A failed trim is reported by :func:`_no_trim_message`: the unknowns at a bound (a control out of
authority, the throttle or thrust out of range, alpha at its search limit) and the largest
acceleration left.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import OptimizeResult, least_squares

from highalpha.dynamics.earth import ecef_from_geodetic, j2_gravity_ecef
from highalpha.sim import layout as sim_layout
from highalpha.sim.vehicle import Vehicle
from highalpha.units import FT_S_PER_KT, STANDARD_GRAVITY_FT_S2

__all__ = [
    "ROTATIONAL_TOLERANCE_RAD_S2",
    "TRANSLATIONAL_TOLERANCE_FT_S2",
    "theta_from_flight_path",
]

# Residual acceptance: accelerations below these are round-off of the force build-up.
TRANSLATIONAL_TOLERANCE_FT_S2 = 1e-6
ROTATIONAL_TOLERANCE_RAD_S2 = 1e-7


def theta_from_flight_path(alpha: float, beta: float, phi: float, gamma: float) -> float:
    """Pitch attitude (rad) for flight-path angle ``gamma`` (rad), Stevens and Lewis eq. 3.6-3."""
    a = math.cos(alpha) * math.cos(beta)
    b = math.sin(phi) * math.sin(beta) + math.cos(phi) * math.sin(alpha) * math.cos(beta)
    sg = math.sin(gamma)
    denominator = a * a - sg * sg
    return math.atan((a * b + sg * math.sqrt(max(a * a - sg * sg + b * b, 0.0))) / denominator)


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
    kt = airspeed_ft_s / FT_S_PER_KT
    return (
        f"no trim at {altitude_ft:g} ft, {airspeed_ft_s:g} ft/s ({kt:.0f} KTAS): "
        f"{'; '.join(reasons)}; {names[worst]} = {scaled[worst]:.3g} {unit} left"
    )
