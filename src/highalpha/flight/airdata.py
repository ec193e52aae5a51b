"""Air data at the c.g. from vanes and an airspeed probe elsewhere on the airframe.

A sensor at lever arm ``r`` from the c.g. moves through the air with ``v_s = v + omega x r``
(``v`` the c.g. air-relative velocity, body axes; ``omega = (p, q, r)``). The sensors read

- alpha vane at ``r_a``: ``alpha_v = atan2(w_a, u_a)`` of ``v + omega x r_a``;
- beta vane at ``r_b``: ``beta_v = asin(v_b / |v_b|)`` (``sideslip`` kind, the aerodynamic
  sideslip of the local flow) or ``atan2(v_b, u_b)`` (``flank`` kind);
- airspeed probe at ``r_p`` (optional): ``V_m = |v + omega x r_p|``; without a probe position the
  recorded V is the c.g. airspeed.

:func:`flow_at_cg` solves these three equations exactly for the c.g. velocity ``v`` and returns
``V = |v|``, ``alpha = atan2(w, u)``, ``beta = asin(v / V)`` (the definitions of
:mod:`highalpha.dynamics.rotations`). The alpha vane puts ``(u, w) + (c_ax, c_az)`` on the ray of
direction ``(cos alpha_v, sin alpha_v)``; for a given side velocity the probe then fixes the
distance along that ray (a quadratic, closed form); the beta vane fixes the side velocity for the
current ``u, w``. That map of the side velocity onto itself contracts with slope about
``-tan(beta)^2``; Steffensen's acceleration makes it converge quadratically (two or three passes to
machine precision, also at large sideslip), with no trigonometry inside the loop.

Why not the usual linearised corrections (``alpha = alpha_v + (x_a q - y_a p)/V``):
linearising ``atan2`` exactly gives ``alpha_v - alpha = [cos(alpha) (p y_a - q x_a) - sin(alpha)
(q z_a - r y_a)] / (V cos beta)``, so the small-alpha formula over-corrects by ``1/cos(alpha)``
-- a factor 2 at alpha = 60 deg, about 1 deg for a 15 ft boom at q = 0.5 rad/s and 200 ft/s.
This toolkit is about high alpha; the exact inversion costs a few hundred nanoseconds per slice.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["flow_at_cg", "flow_at_sensors"]

_MAX_ITERATIONS = 50
_TOLERANCE = 1e-14


@numba.njit(cache=True, inline="always")
def _side_velocity_map(v, vm, ca, sa, sb, cb, tb, along, e2, cax, caz, cbx, cby, cbz, cpy, flank):
    """One pass of the sensor equations: side velocity v -> (v', u, w), or NaNs if impossible.

    For the side velocity ``v`` the probe and the alpha vane give ``u, w`` (the distance ``rho``
    along the alpha vane's ray from a quadratic); the beta vane then gives the side velocity.
    """
    remaining = vm * vm - (v + cpy) ** 2
    discriminant = along * along - e2 + remaining
    if remaining <= 0.0 or discriminant < 0.0:
        return np.nan, np.nan, np.nan
    rho = -along + math.sqrt(discriminant)
    u = rho * ca - cax
    w = rho * sa - caz
    if flank:
        v_new = tb * (u + cbx) - cby
    else:
        # v + cby = sin(bv) |v_b|  <=>  (v + cby) cos(bv) = sin(bv) sqrt((u + cbx)^2 + (w + cbz)^2)
        v_new = sb * math.sqrt((u + cbx) ** 2 + (w + cbz) ** 2) / cb - cby
    return v_new, u, w


@numba.njit(cache=True)
def _invert(ca, sa, sb, cb, v_m, p, q, r, arm_a, arm_b, arm_p, flank, out):
    """c.g. velocity (u, v, w) and iteration count into ``out`` (4, n).

    ``ca, sa`` = cos, sin of the alpha vane reading, ``sb, cb`` of the beta vane reading
    (computed by numpy, which vectorises trigonometry far better than this loop would). Arms are
    (n, 3), or (1, 3) for fixed lever arms.
    """
    for k in range(ca.shape[0]):
        vm = v_m[k]
        pk = p[k]
        qk = q[k]
        rk = r[k]
        if not (
            math.isfinite(ca[k])
            and math.isfinite(sb[k])
            and math.isfinite(vm)
            and math.isfinite(pk)
            and math.isfinite(qk)
            and math.isfinite(rk)
            and vm > 0.0
            and cb[k] > 0.0
        ):
            out[0, k] = np.nan
            out[1, k] = np.nan
            out[2, k] = np.nan
            out[3, k] = 0.0
            continue
        ia = k if arm_a.shape[0] > 1 else 0
        ib = k if arm_b.shape[0] > 1 else 0
        ip = k if arm_p.shape[0] > 1 else 0
        # Sensor velocities relative to the c.g. velocity: c = omega x arm (fixed in a slice).
        cax = qk * arm_a[ia, 2] - rk * arm_a[ia, 1]
        caz = pk * arm_a[ia, 1] - qk * arm_a[ia, 0]
        cbx = qk * arm_b[ib, 2] - rk * arm_b[ib, 1]
        cby = rk * arm_b[ib, 0] - pk * arm_b[ib, 2]
        cbz = pk * arm_b[ib, 1] - qk * arm_b[ib, 0]
        cpx = qk * arm_p[ip, 2] - rk * arm_p[ip, 1]
        cpy = rk * arm_p[ip, 0] - pk * arm_p[ip, 2]
        cpz = pk * arm_p[ip, 1] - qk * arm_p[ip, 0]
        cak = ca[k]
        sak = sa[k]
        sbk = sb[k]
        cbk = cb[k]
        tbk = sbk / cbk
        ex = cpx - cax
        ez = cpz - caz
        along = cak * ex + sak * ez
        e2 = ex * ex + ez * ez
        # The map v -> v' is a contraction with slope about -tan(beta)^2: Steffensen's
        # acceleration of it converges quadratically (two or three passes), even at large beta.
        v = vm * sbk - cpy
        iterations = -1.0
        for iteration in range(_MAX_ITERATIONS):
            g1, _, _ = _side_velocity_map(
                v, vm, cak, sak, sbk, cbk, tbk, along, e2, cax, caz, cbx, cby, cbz, cpy, flank
            )
            if not math.isfinite(g1):
                break
            if abs(g1 - v) <= _TOLERANCE * vm:
                v = g1
                iterations = iteration + 1.0
                break
            g2, _, _ = _side_velocity_map(
                g1, vm, cak, sak, sbk, cbk, tbk, along, e2, cax, caz, cbx, cby, cbz, cpy, flank
            )
            if not math.isfinite(g2):
                break
            curvature = g2 - 2.0 * g1 + v
            v = v - (g1 - v) ** 2 / curvature if curvature != 0.0 else g2
        u = np.nan
        w = np.nan
        if iterations > 0.0:
            _, u, w = _side_velocity_map(
                v, vm, cak, sak, sbk, cbk, tbk, along, e2, cax, caz, cbx, cby, cbz, cpy, flank
            )
        out[0, k] = u
        out[1, k] = v
        out[2, k] = w
        out[3, k] = iterations if math.isfinite(u) else -1.0


def _arms(arm: np.ndarray | None, n: int) -> np.ndarray:
    if arm is None:
        return np.zeros((1, 3))
    arm = np.asarray(arm, dtype=float)
    if arm.shape == (3,):
        return arm.reshape(1, 3)
    return np.ascontiguousarray(np.broadcast_to(arm, (n, 3)))


def flow_at_cg(
    alpha_vane_deg: np.ndarray,
    beta_vane_deg: np.ndarray,
    airspeed: np.ndarray,
    p: np.ndarray,
    q: np.ndarray,
    r: np.ndarray,
    arm_alpha: np.ndarray | None,
    arm_beta: np.ndarray | None,
    arm_probe: np.ndarray | None = None,
    beta_vane_kind: str = "sideslip",
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Airspeed and flow angles at the c.g. from vane and probe readings (see module docstring).

    Parameters
    ----------
    alpha_vane_deg, beta_vane_deg
        Vane readings (deg), arrays (n,).
    airspeed
        True airspeed at the probe (ft/s), or at the c.g. when ``arm_probe`` is None.
    p, q, r
        Body rates (rad/s).
    arm_alpha, arm_beta, arm_probe
        Lever arms from the c.g. (ft), (3,) or (n, 3); None means at the c.g.
    beta_vane_kind
        ``"sideslip"`` or ``"flank"``.

    Returns
    -------
    V, alpha_deg, beta_deg, iterations
        At the c.g.; ``iterations`` counts the (accelerated) passes, -1 where the equations have
        no solution or did not converge, 0 where an input was NaN (outputs NaN in both cases).
    """
    arrays = [
        np.ascontiguousarray(np.asarray(a, dtype=float).ravel())
        for a in (alpha_vane_deg, beta_vane_deg, airspeed, p, q, r)
    ]
    n = arrays[0].size
    alpha_v = np.radians(arrays[0])
    beta_v = np.radians(arrays[1])
    out = np.empty((4, n))
    _invert(
        np.cos(alpha_v),
        np.sin(alpha_v),
        np.sin(beta_v),
        np.cos(beta_v),
        *arrays[2:],
        _arms(arm_alpha, n),
        _arms(arm_beta, n),
        _arms(arm_probe, n),
        beta_vane_kind == "flank",
        out,
    )
    u, v, w, iterations = out
    speed = np.sqrt(u * u + v * v + w * w)
    with np.errstate(invalid="ignore", divide="ignore"):
        alpha = np.degrees(np.arctan2(w, u))
        beta = np.degrees(np.arcsin(np.clip(v / speed, -1.0, 1.0)))
    return speed, alpha, beta, iterations


def flow_at_sensors(
    V: np.ndarray,
    alpha_deg: np.ndarray,
    beta_deg: np.ndarray,
    p: np.ndarray,
    q: np.ndarray,
    r: np.ndarray,
    arm_alpha: np.ndarray | None,
    arm_beta: np.ndarray | None,
    arm_probe: np.ndarray | None = None,
    beta_vane_kind: str = "sideslip",
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The forward model: what the vanes (deg) and the probe (ft/s) read for a c.g. flow state.

    Vectorised numpy (the synthetic flight-test generator uses it to make vane readings).
    """
    V, alpha, beta, p, q, r = np.broadcast_arrays(
        *(np.asarray(a, dtype=float) for a in (V, alpha_deg, beta_deg, p, q, r))
    )
    a = np.radians(alpha)
    b = np.radians(beta)
    velocity = np.stack([V * np.cos(a) * np.cos(b), V * np.sin(b), V * np.sin(a) * np.cos(b)], -1)
    omega = np.stack([p, q, r], -1)

    def local(arm: np.ndarray | None) -> np.ndarray:
        if arm is None:
            return velocity
        return velocity + np.cross(omega, np.broadcast_to(np.asarray(arm, float), omega.shape))

    va = local(arm_alpha)
    vb = local(arm_beta)
    vp = local(arm_probe)
    alpha_v = np.degrees(np.arctan2(va[..., 2], va[..., 0]))
    if beta_vane_kind == "flank":
        beta_v = np.degrees(np.arctan2(vb[..., 1], vb[..., 0]))
    else:
        beta_v = np.degrees(np.arcsin(vb[..., 1] / np.linalg.norm(vb, axis=-1)))
    return alpha_v, beta_v, np.linalg.norm(vp, axis=-1)
