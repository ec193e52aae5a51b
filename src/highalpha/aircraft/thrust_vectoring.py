"""Thrust vectoring with an axisymmetric pitch/yaw nozzle (F-16 MATV / VISTA-like).

Sign convention (body axes x forward, y right, z down; angles in degrees)
------------------------------------------------------------------------
The thrust on the aircraft acts along the unit vector::

    u = (cos dy cos dp,  sin dy,  -cos dy sin dp)          F_T = T u  (- ram drag along x)

i.e. ``u = R_y(dp) R_z(dy) e_x`` (right-hand rotations about the body axes): ``dp`` is the angle
of the thrust vector's projection on the x-z plane (``tan dp = -u_z / u_x``) and ``dy`` its angle
out of that plane (``sin dy = u_y``). The total deflection ``delta`` obeys
``cos delta = cos dp cos dy``.

- **Positive dp: nozzle exit (jet) deflected down**, "trailing edge down" like a positive
  stabilator. The reaction force on the aircraft gains an upward (-z) component ``-T sin dp``, and
  with the nozzle aft of the c.g. the pitching moment is **nose-down** (``M < 0``), the same sense
  as positive stabilator ``dh``. A nose-up command needs negative ``dp`` (as it needs negative dh).
- **Positive dy: jet deflected to the left**, "trailing edge left" like a positive rudder. The
  side force is to the right (``+y``) and, with the nozzle aft, the yawing moment is **nose-left**
  (``N < 0``), the same sense as positive rudder.

These are the senses of the TP-1538 symbol list ("horizontal stabilator deflection, positive for
airplane nose-down control"; "rudder deflection, positive for left yaw"), so a control law can mix
``dp`` with ``dh`` and ``dy`` with ``dr`` without sign changes.

Moments are about the c.g.: ``M_T = (r_nozzle - r_cg) x F_T`` with both positions in the aircraft
reference frame of :mod:`highalpha.aircraft.geometry`. A nozzle (thrust line) below the c.g.
(``z > 0``) gives a nose-up moment ``z T`` at zero deflection: that is the thrust-line offset,
set by the nozzle and c.g. positions.

Gross thrust and ram drag: TP-1538 Table VI gives net thrust only. By default the whole net thrust
is turned by the nozzle (ram drag zero). With a gross-thrust model, pass the gross thrust as
``thrust`` and the ram drag separately: it acts along ``-x`` through the c.g. (no moment) and is not
turned.

Nozzle limits are parameters (:class:`NozzleLimits`); the actuator dynamics that respect them
belong to the flight-control system (``highalpha.fcs``). :func:`limit_deflection` applies the
axisymmetric nozzle's cone limit on the total deflection, keeping the vectoring direction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from highalpha.aircraft.geometry import AircraftDataError, _unit

__all__ = [
    "NozzleLimits",
    "ThrustVectoringNozzle",
    "limit_deflection",
    "limit_deflection_array",
    "thrust_direction",
    "thrust_forces_moments",
    "thrust_forces_moments_array",
]


@dataclass(frozen=True)
class NozzleLimits:
    """Position and rate limits of the vectoring nozzle (for the FCS actuator models).

    Attributes
    ----------
    max_deflection
        Largest total deflection ``delta`` (cone half-angle) of the axisymmetric nozzle (deg).
    max_pitch, max_yaw
        Largest ``|dp|`` and ``|dy|`` on their own (deg).
    max_rate
        Largest deflection rate of each axis (deg/s).
    """

    max_deflection: float = _unit("deg", "largest total deflection (cone half-angle)")
    max_pitch: float = _unit("deg", "largest |dp|")
    max_yaw: float = _unit("deg", "largest |dy|")
    max_rate: float = _unit("deg/s", "largest deflection rate per axis")

    def __post_init__(self) -> None:
        for name in ("max_deflection", "max_pitch", "max_yaw"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and 0.0 <= value < 90.0):
                raise AircraftDataError(
                    f"nozzle limits: {name} must be in 0..90 deg, got {value!r}"
                )
        if not (isinstance(self.max_rate, int | float) and self.max_rate > 0.0):
            raise AircraftDataError(
                f"nozzle limits: max_rate must be positive, got {self.max_rate!r}"
            )


@dataclass(frozen=True)
class ThrustVectoringNozzle:
    """Where the vectored thrust acts and how far the nozzle can move.

    Attributes
    ----------
    position
        Nozzle exit centre (where the thrust acts) in the aircraft reference frame (ft),
        ``(x, y, z)``.
    limits
        Position and rate limits.
    """

    position: tuple[float, float, float] = _unit("ft", "nozzle exit, aircraft reference frame")
    limits: NozzleLimits = field(metadata={"unit": "", "doc": "position and rate limits"})

    def __post_init__(self) -> None:
        position = tuple(float(v) for v in self.position)
        if len(position) != 3 or not all(math.isfinite(v) for v in position):
            raise AircraftDataError(
                f"nozzle: position must be 3 finite numbers (ft), got {self.position!r}"
            )
        object.__setattr__(self, "position", position)

    @property
    def position_ft(self) -> NDArray[np.float64]:
        """The position as an array (ft)."""
        return np.array(self.position)


# -- compiled kernels ----------------------------------------------------------------------------
@numba.njit(cache=True)
def thrust_direction(dp_deg, dy_deg):
    """Unit vector of the thrust on the aircraft, body axes, for deflections dp, dy (deg)."""
    dp = math.radians(dp_deg)
    dy = math.radians(dy_deg)
    direction = np.empty(3)
    direction[0] = math.cos(dy) * math.cos(dp)
    direction[1] = math.sin(dy)
    direction[2] = -math.cos(dy) * math.sin(dp)
    return direction


@numba.njit(cache=True)
def thrust_forces_moments(thrust, dp_deg, dy_deg, nozzle_position_ft, cg_position_ft, ram_drag=0.0):
    """Body-axis force (lbf) and moment about the c.g. (ft lbf) of the vectored thrust.

    Parameters
    ----------
    thrust
        Thrust turned by the nozzle (lbf): net thrust, or gross thrust when ``ram_drag`` is given.
    dp_deg, dy_deg
        Pitch and yaw deflections (deg), signs as in the module docstring.
    nozzle_position_ft, cg_position_ft
        Positions (3,) in the aircraft reference frame (ft).
    ram_drag
        Ram drag (lbf, positive), applied along -x through the c.g.

    Returns
    -------
    (force, moment)
        Arrays (3,): ``F_T = T u - (ram_drag, 0, 0)``, ``M_T = (r_nozzle - r_cg) x T u``.
    """
    u = thrust_direction(dp_deg, dy_deg)
    fx = thrust * u[0]
    fy = thrust * u[1]
    fz = thrust * u[2]
    rx = nozzle_position_ft[0] - cg_position_ft[0]
    ry = nozzle_position_ft[1] - cg_position_ft[1]
    rz = nozzle_position_ft[2] - cg_position_ft[2]
    force = np.empty(3)
    force[0] = fx - ram_drag
    force[1] = fy
    force[2] = fz
    moment = np.empty(3)
    moment[0] = ry * fz - rz * fy
    moment[1] = rz * fx - rx * fz
    moment[2] = rx * fy - ry * fx
    return force, moment


@numba.njit(cache=True)
def limit_deflection(dp_deg, dy_deg, max_deflection_deg):
    """Deflections (dp, dy) moved onto the cone ``delta <= max_deflection`` along their direction.

    Inside the cone the command is returned unchanged; outside, the total deflection is reduced to
    the limit and the vectoring direction (azimuth about the x axis) is kept.
    """
    u = thrust_direction(dp_deg, dy_deg)
    cos_total = min(max(u[0], -1.0), 1.0)
    total = math.acos(cos_total)
    limit = math.radians(max_deflection_deg)
    if total <= limit:
        return dp_deg, dy_deg
    transverse = math.sqrt(u[1] * u[1] + u[2] * u[2])
    s = math.sin(limit) / transverse
    ux = math.cos(limit)
    uy = u[1] * s
    uz = u[2] * s
    return math.degrees(math.atan2(-uz, ux)), math.degrees(math.asin(min(max(uy, -1.0), 1.0)))


# -- vectorised numpy versions (flight-test extraction, many slices) -----------------------------
def _positions(name: str, value: ArrayLike, n: int) -> NDArray[np.float64]:
    array = np.asarray(value, dtype=float)
    if array.shape == (3,):
        return np.broadcast_to(array, (n, 3))
    if array.shape == (n, 3):
        return array
    raise AircraftDataError(f"{name} must have shape (3,) or ({n}, 3), got {array.shape}")


def thrust_forces_moments_array(
    thrust: ArrayLike,
    dp_deg: ArrayLike,
    dy_deg: ArrayLike,
    nozzle_position_ft: ArrayLike,
    cg_position_ft: ArrayLike,
    ram_drag: ArrayLike = 0.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`thrust_forces_moments` for ``n`` slices at once.

    ``thrust, dp_deg, dy_deg, ram_drag`` broadcast to shape (n,); positions are (3,) or (n, 3).
    Returns ``(force, moment)`` of shape (n, 3).
    """
    t, dp, dy, drag = np.broadcast_arrays(
        np.atleast_1d(np.asarray(thrust, float)),
        np.atleast_1d(np.asarray(dp_deg, float)),
        np.atleast_1d(np.asarray(dy_deg, float)),
        np.atleast_1d(np.asarray(ram_drag, float)),
    )
    if t.ndim != 1:
        raise AircraftDataError(f"thrust and deflections must be 1-D (n slices), got {t.shape}")
    n = t.shape[0]
    r = _positions("nozzle_position_ft", nozzle_position_ft, n) - _positions(
        "cg_position_ft", cg_position_ft, n
    )
    dp_rad = np.radians(dp)
    dy_rad = np.radians(dy)
    thrust_vector = t[:, None] * np.stack(
        [np.cos(dy_rad) * np.cos(dp_rad), np.sin(dy_rad), -np.cos(dy_rad) * np.sin(dp_rad)],
        axis=1,
    )
    moment = np.cross(r, thrust_vector)
    force = thrust_vector.copy()
    force[:, 0] -= drag
    return force, moment


def limit_deflection_array(
    dp_deg: ArrayLike, dy_deg: ArrayLike, max_deflection_deg: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`limit_deflection` for arrays of commands (same shapes in and out)."""
    dp, dy = np.broadcast_arrays(np.asarray(dp_deg, float), np.asarray(dy_deg, float))
    dp_rad, dy_rad = np.radians(dp), np.radians(dy)
    ux = np.cos(dy_rad) * np.cos(dp_rad)
    uy = np.sin(dy_rad)
    uz = -np.cos(dy_rad) * np.sin(dp_rad)
    limit = math.radians(max_deflection_deg)
    outside = np.arccos(np.clip(ux, -1.0, 1.0)) > limit
    transverse = np.hypot(uy, uz)
    scale = np.divide(math.sin(limit), transverse, out=np.ones_like(transverse), where=outside)
    new_ux = np.where(outside, math.cos(limit), ux)
    new_uy = np.where(outside, uy * scale, uy)
    new_uz = np.where(outside, uz * scale, uz)
    limited_dp = np.where(outside, np.degrees(np.arctan2(-new_uz, new_ux)), dp)
    limited_dy = np.where(outside, np.degrees(np.arcsin(np.clip(new_uy, -1.0, 1.0))), dy)
    return limited_dp, limited_dy
