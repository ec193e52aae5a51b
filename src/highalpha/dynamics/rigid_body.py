"""Rigid-body 6-DOF equations of motion over a flat, non-rotating Earth (compiled with numba).

State vector (13 float64, layout :data:`STATE`, indices ``I_*``):

=====  ============  ======  ======================================================
index  name          unit    meaning
=====  ============  ======  ======================================================
0      north_ft      ft      c.g. position, North axis of the local NED frame
1      east_ft       ft      c.g. position, East
2      down_ft       ft      c.g. position, Down (altitude = -down_ft)
3      u_ft_s        ft/s    c.g. velocity relative to the Earth, body x (forward)
4      v_ft_s        ft/s    body y (right wing)
5      w_ft_s        ft/s    body z (down)
6-9    q0..q3        1       attitude quaternion, body from NED, scalar first
10     p_rad_s       rad/s   body angular velocity (relative to NED = inertial), roll
11     q_rad_s       rad/s   pitch
12     r_rad_s       rad/s   yaw
=====  ============  ======  ======================================================

Equations (Stevens, Lewis and Johnson, "Aircraft Control and Simulation", 3rd ed., eqs. 1.7-18
to 1.7-24 with the engine angular momentum of section 2.5)::

    d(pos_ned)/dt = C_bn^T (u, v, w)
    d(u, v, w)/dt = F_body / m + C_bn g_ned - omega x (u, v, w)
    d(q)/dt       = 1/2 Omega(omega) q + k (1 - |q|^2) q
    J d(omega)/dt = M_body - omega x (J omega + h_eng)

with ``J = [[Ixx, 0, -Ixz], [0, Iyy, 0], [-Ixz, 0, Izz]]`` (``Ixz = integral x z dm``; the F-16's
is +982 slug ft^2) and ``h_eng = (h_x, 0, 0)`` the angular momentum of the spinning engine rotor
about body x (+160 slug ft^2/s for the F-16, positive when the rotor spins in the positive-p
sense).  ``F_body`` is the sum of the non-gravitational forces (aerodynamic + thrust) in lbf and
``M_body`` their moment about the c.g. in ft lbf.  Expanded, the moment equations are Stevens and
Lewis's ``c1..c9`` form with ``N + q h_x`` in place of ``N`` and ``M - r h_x`` in place of ``M``:
a positive pitch rate with positive ``h_x`` yaws the nose right.

The units are whatever consistent set the caller uses (ft, slug, lbf, s for the F-16); only the
state names assume feet.

Every kernel is ``@njit(cache=True)``.  Kernels that take arrays and sit on the hot path of a
simulation step are also ``inline="always"``: numba then inlines them at the IR level into the
caller, which avoids the reference counting of array arguments on every call (for a
seven-array signature it costs more than the equations themselves; ``docs/validation/dynamics.md``).
"""

from __future__ import annotations

import numba
import numpy as np

from highalpha.dynamics.rotations import QUATERNION_NORM_GAIN, dcm_elements

__all__ = [
    "I_DOWN",
    "I_EAST",
    "I_NORTH",
    "I_P",
    "I_Q",
    "I_Q0",
    "I_Q1",
    "I_Q2",
    "I_Q3",
    "I_R",
    "I_U",
    "I_V",
    "I_W",
    "N_STATES",
    "STATE",
    "STATE_UNITS",
    "InvalidMassProperties",
    "angular_acceleration",
    "cg_from_sensor_specific_force",
    "check_mass_properties",
    "rigid_body_derivatives",
    "rigid_body_derivatives_from_scalars",
    "rigid_body_derivatives_into",
    "sensor_specific_force",
    "specific_force_at_point",
]

STATE = (
    "north_ft",
    "east_ft",
    "down_ft",
    "u_ft_s",
    "v_ft_s",
    "w_ft_s",
    "q0",
    "q1",
    "q2",
    "q3",
    "p_rad_s",
    "q_rad_s",
    "r_rad_s",
)
STATE_UNITS = (
    "ft",
    "ft",
    "ft",
    "ft/s",
    "ft/s",
    "ft/s",
    "1",
    "1",
    "1",
    "1",
    "rad/s",
    "rad/s",
    "rad/s",
)
N_STATES = len(STATE)
I_NORTH, I_EAST, I_DOWN = 0, 1, 2
I_U, I_V, I_W = 3, 4, 5
I_Q0, I_Q1, I_Q2, I_Q3 = 6, 7, 8, 9
I_P, I_Q, I_R = 10, 11, 12


class InvalidMassProperties(ValueError):
    """Mass or inertia values that no rigid body can have."""


def check_mass_properties(mass: float, inertia: np.ndarray) -> None:
    """Raise :class:`InvalidMassProperties` unless ``mass > 0`` and ``J`` is positive definite.

    Parameters
    ----------
    mass : float
        Mass, slug.
    inertia : array_like
        ``(Ixx, Iyy, Izz, Ixz)``, slug ft^2.

    Notes
    -----
    The compiled kernels do not check (one branch per step per vehicle is wasted work); call this
    once when a vehicle is built.  It also checks the triangle inequalities of the principal
    moments, which any real mass distribution satisfies.
    """
    inertia = np.asarray(inertia, dtype=float)
    if inertia.shape != (4,):
        raise InvalidMassProperties(
            f"inertia must be (Ixx, Iyy, Izz, Ixz), got shape {inertia.shape}"
        )
    if not (np.isfinite(mass) and mass > 0.0):
        raise InvalidMassProperties(f"mass must be positive and finite, got {mass!r}")
    ixx, iyy, izz, ixz = inertia
    matrix = np.array([[ixx, 0.0, -ixz], [0.0, iyy, 0.0], [-ixz, 0.0, izz]])
    if not np.all(np.isfinite(matrix)):
        raise InvalidMassProperties(f"inertia must be finite, got {inertia.tolist()}")
    principal = np.linalg.eigvalsh(matrix)
    if principal[0] <= 0.0:
        raise InvalidMassProperties(f"inertia {inertia.tolist()} is not positive definite")
    a, b, c = principal
    if a + b < c * (1.0 - 1e-12):
        raise InvalidMassProperties(
            f"principal inertias {principal.tolist()} violate the triangle inequality"
        )


@numba.njit(cache=True, error_model="numpy", inline="always")
def angular_acceleration(
    p: float,
    q: float,
    r: float,
    moment_l: float,
    moment_m: float,
    moment_n: float,
    ixx: float,
    iyy: float,
    izz: float,
    ixz: float,
    engine_momentum_x: float,
) -> tuple[float, float, float]:
    """Euler's equations with ``Ixz`` and a spinning rotor: ``J w_dot = M - w x (J w + h_eng)``.

    Parameters
    ----------
    p, q, r : float
        Body angular velocity relative to inertial space, rad/s.
    moment_l, moment_m, moment_n : float
        External moment about the c.g., body axes, ft lbf.
    ixx, iyy, izz, ixz : float
        Inertia about the c.g., slug ft^2 (``J = [[Ixx, 0, -Ixz], [0, Iyy, 0], [-Ixz, 0, Izz]]``).
    engine_momentum_x : float
        Rotor angular momentum along body x, slug ft^2/s.

    Returns
    -------
    p_dot, q_dot, r_dot : float
        rad/s^2.
    """
    hx = ixx * p - ixz * r + engine_momentum_x
    hy = iyy * q
    hz = izz * r - ixz * p
    rhs_l = moment_l - (q * hz - r * hy)
    rhs_m = moment_m - (r * hx - p * hz)
    rhs_n = moment_n - (p * hy - q * hx)
    inv_gamma = 1.0 / (ixx * izz - ixz * ixz)
    return (
        (izz * rhs_l + ixz * rhs_n) * inv_gamma,
        rhs_m / iyy,
        (ixz * rhs_l + ixx * rhs_n) * inv_gamma,
    )


@numba.njit(cache=True, error_model="numpy", inline="always")
def rigid_body_derivatives_from_scalars(
    state: np.ndarray,
    fx: float,
    fy: float,
    fz: float,
    moment_l: float,
    moment_m: float,
    moment_n: float,
    mass: float,
    ixx: float,
    iyy: float,
    izz: float,
    ixz: float,
    engine_momentum_x: float,
    gravity_north: float,
    gravity_east: float,
    gravity_down: float,
    quaternion_norm_gain: float,
    out: np.ndarray,
) -> None:
    """Flat-Earth 13-state derivative from scalar inputs, written into ``out``.

    The form to call from a simulation step whose force model produces scalars (no force or
    moment arrays to fill).  Arguments as :func:`rigid_body_derivatives_into`, unpacked:
    ``fx, fy, fz`` (lbf), ``moment_l, moment_m, moment_n`` (ft lbf), ``ixx, iyy, izz, ixz``
    (slug ft^2), gravity components in NED (ft/s^2), quaternion norm gain (1/s).
    """
    u = state[3]
    v = state[4]
    w = state[5]
    q0 = state[6]
    q1 = state[7]
    q2 = state[8]
    q3 = state[9]
    p = state[10]
    q = state[11]
    r = state[12]

    # Direction cosines C_bn from the (possibly slightly non-unit) quaternion, normalised so
    # that a drifting norm does not scale gravity or the navigation velocity.
    norm2 = q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3
    c11, c12, c13, c21, c22, c23, c31, c32, c33 = dcm_elements(q0, q1, q2, q3)

    # Navigation: NED velocity = C_bn^T (u, v, w).
    out[0] = c11 * u + c21 * v + c31 * w
    out[1] = c12 * u + c22 * v + c32 * w
    out[2] = c13 * u + c23 * v + c33 * w

    # Translation in body axes (velocity relative to a non-rotating Earth).
    inv_mass = 1.0 / mass
    gx = c11 * gravity_north + c12 * gravity_east + c13 * gravity_down
    gy = c21 * gravity_north + c22 * gravity_east + c23 * gravity_down
    gz = c31 * gravity_north + c32 * gravity_east + c33 * gravity_down
    out[3] = r * v - q * w + fx * inv_mass + gx
    out[4] = p * w - r * u + fy * inv_mass + gy
    out[5] = q * u - p * v + fz * inv_mass + gz

    # Attitude: quaternion kinematics with the constraint-restoring term.
    correction = quaternion_norm_gain * (1.0 - norm2)
    out[6] = 0.5 * (-p * q1 - q * q2 - r * q3) + correction * q0
    out[7] = 0.5 * (p * q0 + r * q2 - q * q3) + correction * q1
    out[8] = 0.5 * (q * q0 - r * q1 + p * q3) + correction * q2
    out[9] = 0.5 * (r * q0 + q * q1 - p * q2) + correction * q3

    out[10], out[11], out[12] = angular_acceleration(
        p, q, r, moment_l, moment_m, moment_n, ixx, iyy, izz, ixz, engine_momentum_x
    )


@numba.njit(cache=True, error_model="numpy", inline="always")
def rigid_body_derivatives_into(
    state: np.ndarray,
    force_body: np.ndarray,
    moment_body: np.ndarray,
    mass: float,
    inertia: np.ndarray,
    engine_momentum_x: float,
    gravity_ned: np.ndarray,
    out: np.ndarray,
    quaternion_norm_gain: float = QUATERNION_NORM_GAIN,
) -> None:
    """Time derivative of the 13-element flat-Earth state, written into ``out`` (no allocation).

    Parameters
    ----------
    state : numpy.ndarray
        13 elements, layout :data:`STATE`.
    force_body : numpy.ndarray
        ``(X, Y, Z)`` non-gravitational force (aerodynamic + thrust) in body axes, lbf.
    moment_body : numpy.ndarray
        ``(L, M, N)`` moment of those forces about the c.g., body axes, ft lbf.
    mass : float
        Mass, slug.
    inertia : numpy.ndarray
        ``(Ixx, Iyy, Izz, Ixz)`` about the c.g., slug ft^2, ``Ixz = integral x z dm``.
    engine_momentum_x : float
        Engine rotor angular momentum along body x, slug ft^2/s.
    gravity_ned : numpy.ndarray
        Gravitational acceleration in NED axes, ft/s^2 (``(0, 0, 32.174)`` at sea level).
    out : numpy.ndarray
        13 elements, overwritten with ``d(state)/dt``.
    quaternion_norm_gain : float, optional
        Gain of the quaternion norm correction, 1/s.
    """
    rigid_body_derivatives_from_scalars(
        state,
        force_body[0],
        force_body[1],
        force_body[2],
        moment_body[0],
        moment_body[1],
        moment_body[2],
        mass,
        inertia[0],
        inertia[1],
        inertia[2],
        inertia[3],
        engine_momentum_x,
        gravity_ned[0],
        gravity_ned[1],
        gravity_ned[2],
        quaternion_norm_gain,
        out,
    )


@numba.njit(cache=True, error_model="numpy")
def rigid_body_derivatives(
    state: np.ndarray,
    force_body: np.ndarray,
    moment_body: np.ndarray,
    mass: float,
    inertia: np.ndarray,
    engine_momentum_x: float,
    gravity_ned: np.ndarray,
) -> np.ndarray:
    """Allocating form of :func:`rigid_body_derivatives_into`; returns ``d(state)/dt``."""
    out = np.empty(N_STATES)
    rigid_body_derivatives_into(
        state, force_body, moment_body, mass, inertia, engine_momentum_x, gravity_ned, out
    )
    return out


@numba.njit(cache=True, error_model="numpy")
def specific_force_at_point(
    specific_force_cg: np.ndarray,
    omega: np.ndarray,
    omega_dot: np.ndarray,
    position_from_cg: np.ndarray,
) -> np.ndarray:
    """Specific force (what an ideal accelerometer reads) at a point of the rigid body.

    ``f_point = f_cg + omega_dot x r + omega x (omega x r)``, body axes.

    Parameters
    ----------
    specific_force_cg : numpy.ndarray
        Specific force at the c.g., ft/s^2 (non-gravitational force / mass).
    omega, omega_dot : numpy.ndarray
        Body angular velocity (rad/s) and acceleration (rad/s^2) relative to inertial space.
    position_from_cg : numpy.ndarray
        Sensor position minus c.g. position, body axes, ft.

    Returns
    -------
    numpy.ndarray
        Specific force at the point, body axes, ft/s^2.
    """
    p, q, r = omega[0], omega[1], omega[2]
    pd, qd, rd = omega_dot[0], omega_dot[1], omega_dot[2]
    x, y, z = position_from_cg[0], position_from_cg[1], position_from_cg[2]
    # omega x (omega x r) = omega (omega . r) - r |omega|^2
    dot = p * x + q * y + r * z
    omega2 = p * p + q * q + r * r
    out = np.empty(3)
    out[0] = specific_force_cg[0] + (qd * z - rd * y) + (p * dot - x * omega2)
    out[1] = specific_force_cg[1] + (rd * x - pd * z) + (q * dot - y * omega2)
    out[2] = specific_force_cg[2] + (pd * y - qd * x) + (r * dot - z * omega2)
    return out


@numba.njit(cache=True, error_model="numpy")
def cg_from_sensor_specific_force(
    specific_force_sensor: np.ndarray,
    omega: np.ndarray,
    omega_dot: np.ndarray,
    position_from_cg: np.ndarray,
) -> np.ndarray:
    """Inverse of :func:`specific_force_at_point`: move an accelerometer reading to the c.g.

    This is the flight-test correction (Morelli and Klein, "Aircraft System Identification",
    eq. 10.12), e.g. ``ax_cg = ax + (q^2 + r^2) x - (p q - r_dot) y - (p r + q_dot) z``.
    """
    at_sensor_of_zero = specific_force_at_point(np.zeros(3), omega, omega_dot, position_from_cg)
    return specific_force_sensor - at_sensor_of_zero


@numba.njit(cache=True, error_model="numpy")
def sensor_specific_force(
    state: np.ndarray,
    state_derivative: np.ndarray,
    gravity_ned: np.ndarray,
    position_from_cg: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Body-axis accelerations of the c.g. and the accelerometer reading at a sensor position.

    Works from the state and its derivative alone, so it is independent of how the forces were
    computed (and checks them: the c.g. specific force equals ``F_body / m``).

    Parameters
    ----------
    state, state_derivative : numpy.ndarray
        Flat-Earth 13-state and its time derivative (:func:`rigid_body_derivatives`).
    gravity_ned : numpy.ndarray
        Gravity used for the derivative, NED, ft/s^2.
    position_from_cg : numpy.ndarray
        Sensor position minus c.g. position, body axes, ft.

    Returns
    -------
    acceleration_cg : numpy.ndarray
        Inertial acceleration of the c.g. in body axes, ``d(u,v,w)/dt + omega x (u,v,w)``, ft/s^2.
    specific_force_cg : numpy.ndarray
        ``acceleration_cg - C_bn g``: what an accelerometer at the c.g. reads, ft/s^2
        (load factor ``n_z = -specific_force_cg[2] / g0``).
    specific_force_sensor : numpy.ndarray
        What an accelerometer at ``position_from_cg`` reads, ft/s^2.
    """
    u, v, w = state[3], state[4], state[5]
    p, q, r = state[10], state[11], state[12]
    acceleration = np.empty(3)
    acceleration[0] = state_derivative[3] + q * w - r * v
    acceleration[1] = state_derivative[4] + r * u - p * w
    acceleration[2] = state_derivative[5] + p * v - q * u
    dcm = np.empty((3, 3))
    q0, q1, q2, q3 = state[6], state[7], state[8], state[9]
    inv_norm2 = 1.0 / (q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    dcm[0, 0] = (q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3) * inv_norm2
    dcm[0, 1] = 2.0 * (q1 * q2 + q0 * q3) * inv_norm2
    dcm[0, 2] = 2.0 * (q1 * q3 - q0 * q2) * inv_norm2
    dcm[1, 0] = 2.0 * (q1 * q2 - q0 * q3) * inv_norm2
    dcm[1, 1] = (q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3) * inv_norm2
    dcm[1, 2] = 2.0 * (q2 * q3 + q0 * q1) * inv_norm2
    dcm[2, 0] = 2.0 * (q1 * q3 + q0 * q2) * inv_norm2
    dcm[2, 1] = 2.0 * (q2 * q3 - q0 * q1) * inv_norm2
    dcm[2, 2] = (q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3) * inv_norm2
    specific_force_cg = np.empty(3)
    for i in range(3):
        gravity_body = (
            dcm[i, 0] * gravity_ned[0] + dcm[i, 1] * gravity_ned[1] + dcm[i, 2] * gravity_ned[2]
        )
        specific_force_cg[i] = acceleration[i] - gravity_body
    omega = state[10:13].copy()
    omega_dot = state_derivative[10:13].copy()
    specific_force = specific_force_at_point(specific_force_cg, omega, omega_dot, position_from_cg)
    return acceleration, specific_force_cg, specific_force
