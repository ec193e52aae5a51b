"""Attitude and flow-angle kinematics, compiled with numba.

Conventions (Stevens, Lewis and Johnson, "Aircraft Control and Simulation", 3rd ed., ch. 1):

- Quaternion ``q = (q0, q1, q2, q3)``, scalar first, describing the attitude of the body axes
  relative to the local North-East-Down (NED) axes: ``v_body = C_bn(q) v_ned``.  It is the
  rotation ``psi`` about z, then ``theta`` about the new y, then ``phi`` about the new x.
- Euler angles (3-2-1 sequence): yaw ``psi``, pitch ``theta``, roll ``phi``, in rad.
  ``theta`` is in [-pi/2, pi/2], ``phi`` and ``psi`` in (-pi, pi].
- Body rates ``(p, q, r)`` in rad/s are the body's angular velocity relative to the NED axes,
  resolved in body axes (on a flat, non-rotating Earth this is the inertial rate).
- Flow angles from the body-axis velocity relative to the air ``(u, v, w)``:
  ``V = |(u, v, w)|``, ``alpha = atan2(w, u)`` (full circle, so inverted and tail-first flight
  work), ``beta = asin(v / V)``; ``u = V cos(alpha) cos(beta)``, ``v = V sin(beta)``,
  ``w = V sin(alpha) cos(beta)``.

All functions are ``@njit(cache=True)``.  Functions whose name ends in ``_into`` write to an
output array instead of allocating one, for use inside simulation steps.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = [
    "GIMBAL_LOCK_COS_THETA",
    "QUATERNION_NORM_GAIN",
    "body_velocity_from_wind",
    "dcm_body_from_ned",
    "dcm_body_from_ned_into",
    "dcm_body_from_wind",
    "euler_from_dcm",
    "euler_from_elements",
    "euler_from_quaternion",
    "euler_rates",
    "quaternion_derivative_into",
    "quaternion_from_dcm",
    "quaternion_from_euler",
    "quaternion_multiply",
    "quaternion_normalize",
    "wind_angles",
]

# Gain k (1/s) of the constraint-restoring term k (1 - |q|^2) q added to the quaternion
# derivative.  The RK4 drift of |q| is ~1e-12 per step, so a gentle 1/s pull is plenty; k dt must
# stay well below 1 for stability of the correction itself.
QUATERNION_NORM_GAIN = 1.0


@numba.njit(cache=True, error_model="numpy")
def quaternion_from_euler(phi: float, theta: float, psi: float) -> np.ndarray:
    """Quaternion (body from NED) of 3-2-1 Euler angles.

    Parameters
    ----------
    phi, theta, psi : float
        Roll, pitch, yaw, rad.

    Returns
    -------
    numpy.ndarray
        ``(q0, q1, q2, q3)``, unit norm.
    """
    cf, sf = np.cos(0.5 * phi), np.sin(0.5 * phi)
    ct, st = np.cos(0.5 * theta), np.sin(0.5 * theta)
    cp, sp = np.cos(0.5 * psi), np.sin(0.5 * psi)
    out = np.empty(4)
    out[0] = cf * ct * cp + sf * st * sp
    out[1] = sf * ct * cp - cf * st * sp
    out[2] = cf * st * cp + sf * ct * sp
    out[3] = cf * ct * sp - sf * st * cp
    return out


@numba.njit(cache=True, inline="always", error_model="numpy")
def dcm_elements(q0, q1, q2, q3):
    """The nine elements ``c11 .. c33`` of ``C_bn`` from a quaternion's components, row by row.

    The quaternion need not be exactly unit: the matrix is built from the normalised one so that
    it stays orthonormal between normalisation corrections (and a drifting norm does not scale
    gravity or the navigation velocity).
    """
    inv_norm2 = 1.0 / (q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    return (
        (q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3) * inv_norm2,
        2.0 * (q1 * q2 + q0 * q3) * inv_norm2,
        2.0 * (q1 * q3 - q0 * q2) * inv_norm2,
        2.0 * (q1 * q2 - q0 * q3) * inv_norm2,
        (q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3) * inv_norm2,
        2.0 * (q2 * q3 + q0 * q1) * inv_norm2,
        2.0 * (q1 * q3 + q0 * q2) * inv_norm2,
        2.0 * (q2 * q3 - q0 * q1) * inv_norm2,
        (q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3) * inv_norm2,
    )


@numba.njit(cache=True, error_model="numpy")
def dcm_body_from_ned_into(quaternion: np.ndarray, out: np.ndarray) -> None:
    """Write the direction cosine matrix ``C_bn`` (``v_body = C_bn @ v_ned``) into ``out[3, 3]``.

    See :func:`dcm_elements` (non-unit quaternions are normalised).
    """
    elements = dcm_elements(quaternion[0], quaternion[1], quaternion[2], quaternion[3])
    for k in range(9):
        out[k // 3, k % 3] = elements[k]


@numba.njit(cache=True, error_model="numpy")
def dcm_body_from_ned(quaternion: np.ndarray) -> np.ndarray:
    """Direction cosine matrix ``C_bn`` (3x3) of a quaternion (see ``dcm_body_from_ned_into``)."""
    out = np.empty((3, 3))
    dcm_body_from_ned_into(quaternion, out)
    return out


# Below this value of cos(theta) the attitude is treated as gimbal-locked: phi and psi then
# cannot be separated, and phi is set to 0 so that psi carries the whole rotation about the
# vertical (cos(theta) = 1e-10 is theta within 6e-9 deg of +-90 deg).
GIMBAL_LOCK_COS_THETA = 1e-10


@numba.njit(cache=True, error_model="numpy")
def euler_from_elements(
    c11: float, c12: float, c13: float, c21: float, c22: float, c23: float, c33: float
) -> tuple[float, float, float]:
    """3-2-1 Euler angles ``(phi, theta, psi)`` in rad from the needed body-from-NED direction
    cosines ``C11, C12, C13, C21, C22, C23, C33`` (gimbal lock as in :func:`euler_from_dcm`)."""
    cos_theta = np.sqrt(c11 * c11 + c12 * c12)
    # atan2 rather than asin(-c13): accurate near +-90 deg and never NaN from round-off.
    theta = np.arctan2(-c13, cos_theta)
    if cos_theta < GIMBAL_LOCK_COS_THETA:
        # C21 = sin(phi -+ psi), C22 = cos(phi -+ psi) for theta = +-90 deg; choose phi = 0.
        return 0.0, theta, np.arctan2(-c21, c22)
    return np.arctan2(c23, c33), theta, np.arctan2(c12, c11)


@numba.njit(cache=True, error_model="numpy")
def euler_from_dcm(dcm: np.ndarray) -> tuple[float, float, float]:
    """3-2-1 Euler angles ``(phi, theta, psi)`` in rad of a body-from-NED DCM.

    At ``|theta| = pi/2`` (gimbal lock, ``cos(theta) < GIMBAL_LOCK_COS_THETA``) only
    ``phi - psi`` (or ``phi + psi``) is defined; ``phi = 0`` is returned with the ``psi`` that
    reproduces the rotation.
    """
    return euler_from_elements(
        dcm[0, 0], dcm[0, 1], dcm[0, 2], dcm[1, 0], dcm[1, 1], dcm[1, 2], dcm[2, 2]
    )


@numba.njit(cache=True, error_model="numpy")
def euler_from_quaternion(quaternion: np.ndarray) -> tuple[float, float, float]:
    """3-2-1 Euler angles ``(phi, theta, psi)`` in rad of a body-from-NED quaternion.

    Gimbal lock is handled as in :func:`euler_from_dcm`.
    """
    q0, q1, q2, q3 = quaternion[0], quaternion[1], quaternion[2], quaternion[3]
    inv_norm2 = 1.0 / (q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    return euler_from_elements(
        (q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3) * inv_norm2,
        2.0 * (q1 * q2 + q0 * q3) * inv_norm2,
        2.0 * (q1 * q3 - q0 * q2) * inv_norm2,
        2.0 * (q1 * q2 - q0 * q3) * inv_norm2,
        (q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3) * inv_norm2,
        2.0 * (q2 * q3 + q0 * q1) * inv_norm2,
        (q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3) * inv_norm2,
    )


@numba.njit(cache=True, error_model="numpy")
def quaternion_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a (x) b`` (scalar first).

    With this module's convention, ``q_bn (x) q_x`` is the attitude reached by first applying
    ``q_bn`` and then a further rotation ``q_x`` about the (new) body axes.
    """
    out = np.empty(4)
    out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3]
    out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2]
    out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1]
    out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]
    return out


@numba.njit(cache=True, error_model="numpy")
def quaternion_from_dcm(dcm: np.ndarray) -> np.ndarray:
    """Unit quaternion (``q0 >= 0``) of a rotation matrix ``C`` with ``v_to = C v_from``.

    Shepperd's method: the largest of ``q0^2 .. q3^2`` is computed from the trace and the
    diagonal, the others from off-diagonal sums, so no division by a small number occurs.  Inverse
    of :func:`dcm_body_from_ned` (for any pair of frames, e.g. body from ECEF).
    """
    c = dcm
    trace = c[0, 0] + c[1, 1] + c[2, 2]
    out = np.empty(4)
    candidates = (trace, c[0, 0], c[1, 1], c[2, 2])
    largest = 0
    for i in range(1, 4):
        if candidates[i] > candidates[largest]:
            largest = i
    if largest == 0:
        out[0] = 0.5 * np.sqrt(1.0 + trace)
        f = 0.25 / out[0]
        out[1] = (c[1, 2] - c[2, 1]) * f
        out[2] = (c[2, 0] - c[0, 2]) * f
        out[3] = (c[0, 1] - c[1, 0]) * f
    elif largest == 1:
        out[1] = 0.5 * np.sqrt(1.0 + 2.0 * c[0, 0] - trace)
        f = 0.25 / out[1]
        out[0] = (c[1, 2] - c[2, 1]) * f
        out[2] = (c[0, 1] + c[1, 0]) * f
        out[3] = (c[2, 0] + c[0, 2]) * f
    elif largest == 2:
        out[2] = 0.5 * np.sqrt(1.0 + 2.0 * c[1, 1] - trace)
        f = 0.25 / out[2]
        out[0] = (c[2, 0] - c[0, 2]) * f
        out[1] = (c[0, 1] + c[1, 0]) * f
        out[3] = (c[1, 2] + c[2, 1]) * f
    else:
        out[3] = 0.5 * np.sqrt(1.0 + 2.0 * c[2, 2] - trace)
        f = 0.25 / out[3]
        out[0] = (c[0, 1] - c[1, 0]) * f
        out[1] = (c[2, 0] + c[0, 2]) * f
        out[2] = (c[1, 2] + c[2, 1]) * f
    if out[0] < 0.0:
        for i in range(4):
            out[i] = -out[i]
    return out


@numba.njit(cache=True, error_model="numpy")
def quaternion_normalize(quaternion: np.ndarray) -> np.ndarray:
    """Unit quaternion in the same direction, sign chosen so that ``q0 >= 0``."""
    norm = np.sqrt(np.sum(quaternion * quaternion))
    sign = 1.0 if quaternion[0] >= 0.0 else -1.0
    return quaternion * (sign / norm)


@numba.njit(cache=True, error_model="numpy")
def quaternion_derivative_into(
    quaternion: np.ndarray,
    p: float,
    q: float,
    r: float,
    norm_gain: float,
    out: np.ndarray,
) -> None:
    """Time derivative of the body-from-NED quaternion, with a normalisation correction.

    ``dq/dt = 1/2 Omega(p, q, r) q + k (1 - |q|^2) q`` (Stevens and Lewis eq. 1.8-15 with their
    constraint term): the second term is zero on the unit sphere and pulls a drifted norm back
    with time constant ``1 / (2 k)``.

    Parameters
    ----------
    quaternion : numpy.ndarray
        ``(q0, q1, q2, q3)``.
    p, q, r : float
        Body rates relative to NED, rad/s.
    norm_gain : float
        ``k`` in 1/s (use :data:`QUATERNION_NORM_GAIN`); 0 disables the correction.
    out : numpy.ndarray
        Four elements, overwritten with ``dq/dt`` in 1/s.
    """
    q0, q1, q2, q3 = quaternion[0], quaternion[1], quaternion[2], quaternion[3]
    correction = norm_gain * (1.0 - (q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3))
    out[0] = 0.5 * (-p * q1 - q * q2 - r * q3) + correction * q0
    out[1] = 0.5 * (p * q0 + r * q2 - q * q3) + correction * q1
    out[2] = 0.5 * (q * q0 - r * q1 + p * q3) + correction * q2
    out[3] = 0.5 * (r * q0 + q * q1 - p * q2) + correction * q3


@numba.njit(cache=True, error_model="numpy")
def euler_rates(
    phi: float, theta: float, p: float, q: float, r: float
) -> tuple[float, float, float]:
    """Euler angle rates ``(phi_dot, theta_dot, psi_dot)`` in rad/s from body rates.

    Singular at ``cos(theta) = 0``; use quaternions for the state, this is an output helper.
    """
    sphi, cphi = np.sin(phi), np.cos(phi)
    ttheta, ctheta = np.tan(theta), np.cos(theta)
    phi_dot = p + (q * sphi + r * cphi) * ttheta
    theta_dot = q * cphi - r * sphi
    psi_dot = (q * sphi + r * cphi) / ctheta
    return phi_dot, theta_dot, psi_dot


@numba.njit(cache=True, error_model="numpy")
def wind_angles(u: float, v: float, w: float) -> tuple[float, float, float]:
    """Airspeed and flow angles ``(V, alpha, beta)`` from body-axis air-relative velocity.

    Parameters
    ----------
    u, v, w : float
        Body-axis components of the velocity relative to the air mass (ft/s or any unit).

    Returns
    -------
    V : float
        True airspeed, same unit as the input.
    alpha : float
        Angle of attack ``atan2(w, u)``, rad, in (-pi, pi].
    beta : float
        Sideslip ``asin(v / V)``, rad, in [-pi/2, pi/2]; 0 when ``V = 0``.
    """
    airspeed = np.sqrt(u * u + v * v + w * w)
    alpha = np.arctan2(w, u)
    if airspeed > 0.0:
        ratio = min(1.0, max(-1.0, v / airspeed))
        beta = np.arcsin(ratio)
    else:
        beta = 0.0
    return airspeed, alpha, beta


@numba.njit(cache=True, error_model="numpy")
def body_velocity_from_wind(
    airspeed: float, alpha: float, beta: float
) -> tuple[float, float, float]:
    """Body-axis velocity ``(u, v, w)`` of airspeed ``V`` and flow angles ``alpha, beta`` (rad)."""
    cb = np.cos(beta)
    return (
        airspeed * np.cos(alpha) * cb,
        airspeed * np.sin(beta),
        airspeed * np.sin(alpha) * cb,
    )


@numba.njit(cache=True, error_model="numpy")
def dcm_body_from_wind(alpha: float, beta: float) -> np.ndarray:
    """DCM ``C_bw`` with ``v_body = C_bw @ v_wind`` (wind x axis along the air-relative velocity).

    Wind axes are reached from body axes by ``-alpha`` about body y then ``beta`` about the new z
    (Stevens and Lewis eq. 2.3-2); a wind-axis force ``(-D, Y, -L)`` maps to body axes with this
    matrix.
    """
    ca, sa = np.cos(alpha), np.sin(alpha)
    cb, sb = np.cos(beta), np.sin(beta)
    out = np.empty((3, 3))
    out[0, 0] = ca * cb
    out[0, 1] = -ca * sb
    out[0, 2] = -sa
    out[1, 0] = sb
    out[1, 1] = cb
    out[1, 2] = 0.0
    out[2, 0] = sa * cb
    out[2, 1] = -sa * sb
    out[2, 2] = ca
    return out
