"""The compiled loop over the slices of an extraction: coefficients and their 1-sigma.

The formulas are those of :mod:`highalpha.identification.extraction` (accelerometer to the c.g.,
thrust force and moment, forces and moments to coefficients); the uncertainty is the first-order
propagation of independent white noise through the same scalar formulas.
"""

from __future__ import annotations

import math

import numba

from highalpha.units import STANDARD_GRAVITY_FT_S2

__all__ = ["coefficients_kernel"]


@numba.njit(cache=True)
def coefficients_kernel(
    p, q, r, p_dot, q_dot, r_dot, ax, ay, az,
    weight, ixx, iyy, izz, ixz, he, xcg, ycg, zcg,
    sensor, sensor_from_cg, xcg_ref, S, b, cbar,
    thrust, ram_drag, direction, nozzle, qbar,
    s_ax, s_ay, s_az, s_p, s_q, s_r, s_pd, s_qd, s_rd, s_qbar, s_thrust,
    out, acceleration_cg, thrust_terms,
):  # fmt: skip
    """Coefficients (rows 0-5) and their 1-sigma (rows 6-11) per slice into ``out`` (12, n).

    Arrays of length 1 are constants (broadcast); ``direction`` (m, 3) is the unit thrust vector
    of :func:`~highalpha.aircraft.thrust_direction` (m = 1 or n). The thrust force and moment
    (``F_T = T u - ram drag x``, ``M_T = (r_nozzle - r_cg) x F_T``, as
    :func:`~highalpha.aircraft.thrust_forces_moments_array`; a test holds them equal) go to
    ``thrust_terms`` (6, n). The formulas are those of the module docstring; the partial
    derivatives below are of those same scalar formulas.
    """
    n = p.shape[0]

    def at(array, k):
        return array[k] if array.shape[0] > 1 else array[0]

    for k in range(n):
        pk = p[k]
        qk = q[k]
        rk = r[k]
        pd = p_dot[k]
        qd = q_dot[k]
        rd = r_dot[k]
        mass = at(weight, k) / STANDARD_GRAVITY_FT_S2
        jxx = at(ixx, k)
        jyy = at(iyy, k)
        jzz = at(izz, k)
        jxz = at(ixz, k)
        hx_engine = at(he, k)
        cg_x = (xcg_ref - at(xcg, k)) * cbar
        cg_y = at(ycg, k)
        cg_z = at(zcg, k)
        if sensor_from_cg:
            x, y, z = sensor[0], sensor[1], sensor[2]
        else:
            x, y, z = sensor[0] - cg_x, sensor[1] - cg_y, sensor[2] - cg_z

        # accelerometer to the c.g.
        ax_cg = ax[k] + (qk * qk + rk * rk) * x - (pk * qk - rd) * y - (pk * rk + qd) * z
        ay_cg = ay[k] - (pk * qk + rd) * x + (pk * pk + rk * rk) * y - (qk * rk - pd) * z
        az_cg = az[k] - (pk * rk - qd) * x - (qk * rk + pd) * y + (pk * pk + qk * qk) * z
        acceleration_cg[0, k] = ax_cg
        acceleration_cg[1, k] = ay_cg
        acceleration_cg[2, k] = az_cg

        # thrust and vectoring: force, and moment about the c.g.
        iu = k if direction.shape[0] > 1 else 0
        ux = direction[iu, 0]
        uy = direction[iu, 1]
        uz = direction[iu, 2]
        tk = thrust[k]
        fx = tk * ux
        fy = tk * uy
        fz = tk * uz
        nx = nozzle[0] - cg_x
        ny = nozzle[1] - cg_y
        nz = nozzle[2] - cg_z
        lt = ny * fz - nz * fy
        mt = nz * fx - nx * fz
        nt = nx * fy - ny * fx
        fx -= at(ram_drag, k)
        thrust_terms[0, k] = fx
        thrust_terms[1, k] = fy
        thrust_terms[2, k] = fz
        thrust_terms[3, k] = lt
        thrust_terms[4, k] = mt
        thrust_terms[5, k] = nt

        # forces and moments
        force_scale = qbar[k] * S
        roll = (jxx * pd - jxz * (rd + pk * qk) + (jzz - jyy) * qk * rk) - lt
        pitch = jyy * qd + (jxx - jzz) * pk * rk + jxz * (pk * pk - rk * rk) + hx_engine * rk - mt
        yaw = (jzz * rd - jxz * (pd - qk * rk) + (jyy - jxx) * pk * qk - hx_engine * qk) - nt
        cx = (mass * ax_cg - fx) / force_scale
        cy = (mass * ay_cg - fy) / force_scale
        cz = (mass * az_cg - fz) / force_scale
        cl = roll / (force_scale * b)
        cm = pitch / (force_scale * cbar)
        cn = yaw / (force_scale * b)
        out[0, k] = cx
        out[1, k] = cy
        out[2, k] = cz
        out[3, k] = cl
        out[4, k] = cm
        out[5, k] = cn

        # First-order uncertainty: sum of (partial derivative x input sigma)^2.
        sax = at(s_ax, k)
        say = at(s_ay, k)
        saz = at(s_az, k)
        sp = at(s_p, k)
        sq = at(s_q, k)
        sr = at(s_r, k)
        spd = at(s_pd, k)
        sqd = at(s_qd, k)
        srd = at(s_rd, k)
        relative_qbar = at(s_qbar, k) / qbar[k]
        st = at(s_thrust, k)
        # d F_T / d T = u and d M_T / d T = (r_nozzle - r_cg) x u
        mx = ny * uz - nz * uy
        my = nz * ux - nx * uz
        mz = nx * uy - ny * ux
        # d a_cg / d (p, q, r) and d a_cg / d (pdot, qdot, rdot), from the formulas above
        var_ax = (
            sax**2 + ((-qk * y - rk * z) * sp) ** 2 + ((2 * qk * x - pk * y) * sq) ** 2
            + ((2 * rk * x - pk * z) * sr) ** 2 + (z * sqd) ** 2 + (y * srd) ** 2
        )  # fmt: skip
        var_ay = (
            say**2 + ((-qk * x + 2 * pk * y) * sp) ** 2 + ((-pk * x - rk * z) * sq) ** 2
            + ((2 * rk * y - qk * z) * sr) ** 2 + (z * spd) ** 2 + (x * srd) ** 2
        )  # fmt: skip
        var_az = (
            saz**2 + ((-rk * x + 2 * pk * z) * sp) ** 2 + ((-rk * y + 2 * qk * z) * sq) ** 2
            + ((-pk * x - qk * y) * sr) ** 2 + (y * spd) ** 2 + (x * sqd) ** 2
        )  # fmt: skip
        m2 = (mass / force_scale) ** 2
        out[6, k] = math.sqrt(
            m2 * var_ax + (cx * relative_qbar) ** 2 + (ux * st / force_scale) ** 2
        )
        out[7, k] = math.sqrt(
            m2 * var_ay + (cy * relative_qbar) ** 2 + (uy * st / force_scale) ** 2
        )
        out[8, k] = math.sqrt(
            m2 * var_az + (cz * relative_qbar) ** 2 + (uz * st / force_scale) ** 2
        )
        # d (L, M, N) / d (p, q, r) of the moment formulas (= [omega]x J - [J omega + h]x)
        var_l = (
            (-jxz * qk * sp) ** 2 + ((-jxz * pk + (jzz - jyy) * rk) * sq) ** 2
            + ((jzz - jyy) * qk * sr) ** 2 + (jxx * spd) ** 2 + (jxz * srd) ** 2
        )  # fmt: skip
        var_m = (
            (((jxx - jzz) * rk + 2 * jxz * pk) * sp) ** 2
            + (((jxx - jzz) * pk - 2 * jxz * rk + hx_engine) * sr) ** 2 + (jyy * sqd) ** 2
        )  # fmt: skip
        var_n = (
            ((jyy - jxx) * qk * sp) ** 2 + ((jxz * rk + (jyy - jxx) * pk - hx_engine) * sq) ** 2
            + (jxz * qk * sr) ** 2 + (jxz * spd) ** 2 + (jzz * srd) ** 2
        )  # fmt: skip
        scale_b = force_scale * b
        scale_c = force_scale * cbar
        out[9, k] = math.sqrt(
            var_l / scale_b**2 + (cl * relative_qbar) ** 2 + (mx * st / scale_b) ** 2
        )
        out[10, k] = math.sqrt(
            var_m / scale_c**2 + (cm * relative_qbar) ** 2 + (my * st / scale_c) ** 2
        )
        out[11, k] = math.sqrt(
            var_n / scale_b**2 + (cn * relative_qbar) ** 2 + (mz * st / scale_b) ** 2
        )
