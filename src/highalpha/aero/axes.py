"""Body-axis coefficients in stability and wind axes.

Body axes: x forward, y right, z down (TP-1538: CZ positive down). The wind x axis points along
the velocity, (cos a cos b, sin b, sin a cos b) in body axes; stability axes are wind axes at zero
sideslip. Lift and drag are positive up and aft of the velocity; the wind side force ``CY_wind``
is positive to the right of the velocity.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike


def body_to_stability(coefficients: Mapping[str, ArrayLike], alpha_deg: ArrayLike) -> dict:
    """CL, CD, CY and stability-axis moments Cl_s, Cm_s, Cn_s from body-axis coefficients."""
    a = np.deg2rad(np.asarray(alpha_deg, dtype=float))
    ca, sa = np.cos(a), np.sin(a)
    cx, cy, cz = (np.asarray(coefficients[k], dtype=float) for k in ("CX", "CY", "CZ"))
    cl, cm, cn = (np.asarray(coefficients[k], dtype=float) for k in ("Cl", "Cm", "Cn"))
    return {
        "CL": cx * sa - cz * ca,
        "CD": -(cx * ca + cz * sa),
        "CY": cy,
        "Cl_s": cl * ca + cn * sa,
        "Cm_s": cm,
        "Cn_s": cn * ca - cl * sa,
    }


def body_to_wind(
    coefficients: Mapping[str, ArrayLike],
    alpha_deg: ArrayLike,
    beta_deg: ArrayLike,
    chord_over_span: float,
) -> dict:
    """CL, CD, CY_wind and wind-axis moments Cl_w, Cm_w, Cn_w from body-axis coefficients.

    Rolling and yawing moments are normalised by the span b, pitching moments by the chord cbar,
    so the pitching moment enters the rotated roll and yaw moments times cbar/b and vice versa.
    """
    a = np.deg2rad(np.asarray(alpha_deg, dtype=float))
    b = np.deg2rad(np.asarray(beta_deg, dtype=float))
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    cx, cy, cz = (np.asarray(coefficients[k], dtype=float) for k in ("CX", "CY", "CZ"))
    cl, cm, cn = (np.asarray(coefficients[k], dtype=float) for k in ("Cl", "Cm", "Cn"))
    # Rows of the wind-from-body rotation: x_w, y_w, z_w expressed in body axes.
    return {
        "CL": cx * sa - cz * ca,
        "CD": -(cx * ca * cb + cy * sb + cz * sa * cb),
        "CY_wind": -cx * ca * sb + cy * cb - cz * sa * sb,
        "Cl_w": cl * ca * cb + cm * chord_over_span * sb + cn * sa * cb,
        "Cm_w": (-cl * ca * sb - cn * sa * sb) / chord_over_span + cm * cb,
        "Cn_w": -cl * sa + cn * ca,
    }


def stability_to_body(coefficients: Mapping[str, ArrayLike], alpha_deg: ArrayLike) -> dict:
    """Body-axis CX CY CZ Cl Cm Cn from stability-axis CL, CD, CY, Cl_s, Cm_s, Cn_s.

    The inverse of :func:`body_to_stability`: ``CX = CL sin a - CD cos a``, ``CZ = -CL cos a -
    CD sin a``, ``Cl = Cl_s cos a - Cn_s sin a``, ``Cn = Cl_s sin a + Cn_s cos a``.
    """
    a = np.deg2rad(np.asarray(alpha_deg, dtype=float))
    ca, sa = np.cos(a), np.sin(a)
    lift, drag = (np.asarray(coefficients[k], dtype=float) for k in ("CL", "CD"))
    roll, yaw = (np.asarray(coefficients[k], dtype=float) for k in ("Cl_s", "Cn_s"))
    return {
        "CX": lift * sa - drag * ca,
        "CY": np.asarray(coefficients["CY"], dtype=float),
        "CZ": -lift * ca - drag * sa,
        "Cl": roll * ca - yaw * sa,
        "Cm": np.asarray(coefficients["Cm_s"], dtype=float),
        "Cn": roll * sa + yaw * ca,
    }


def wind_to_body(
    coefficients: Mapping[str, ArrayLike],
    alpha_deg: ArrayLike,
    beta_deg: ArrayLike,
    chord_over_span: float,
) -> dict:
    """Body-axis coefficients from wind-axis CL, CD, CY_wind, Cl_w, Cm_w, Cn_w.

    The inverse of :func:`body_to_wind`: the force ``(-CD, CY_wind, -CL)`` and the moments turned
    by the body-from-wind rotation (rows ``(ca cb, -ca sb, -sa)``, ``(sb, cb, 0)``, ``(sa cb,
    -sa sb, ca)``), the pitching moment scaled by cbar/b into the roll and yaw moments and the
    rolling moment by b/cbar into the pitching moment.
    """
    a = np.deg2rad(np.asarray(alpha_deg, dtype=float))
    b = np.deg2rad(np.asarray(beta_deg, dtype=float))
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    lift, drag, side = (np.asarray(coefficients[k], dtype=float) for k in ("CL", "CD", "CY_wind"))
    roll, pitch, yaw = (np.asarray(coefficients[k], dtype=float) for k in ("Cl_w", "Cm_w", "Cn_w"))
    r = chord_over_span
    return {
        "CX": -ca * cb * drag - ca * sb * side + sa * lift,
        "CY": -sb * drag + cb * side,
        "CZ": -sa * cb * drag - sa * sb * side - ca * lift,
        "Cl": ca * cb * roll - ca * sb * pitch * r - sa * yaw,
        "Cm": sb * roll / r + cb * pitch,
        "Cn": sa * cb * roll - sa * sb * pitch * r + ca * yaw,
    }


def transfer_moments(
    coefficients: Mapping[str, ArrayLike], offset_ft: ArrayLike, span: float, chord: float
) -> dict:
    """Body-axis coefficients with the moments moved from point A to point B.

    ``M_B = M_A + (r_A - r_B) x F`` with ``offset_ft = r_A - r_B`` in body axes (ft, (3,) or
    (n, 3)): ``Cl_B = Cl_A + (dy CZ - dz CY) / b``, ``Cm_B = Cm_A + (dz CX - dx CZ) / cbar``,
    ``Cn_B = Cn_A + (dx CY - dy CX) / b``. Forces are unchanged.
    """
    d = np.asarray(offset_ft, dtype=float)
    dx, dy, dz = d[..., 0], d[..., 1], d[..., 2]
    cx, cy, cz = (np.asarray(coefficients[c], dtype=float) for c in ("CX", "CY", "CZ"))
    return {
        "CX": cx,
        "CY": cy,
        "CZ": cz,
        "Cl": np.asarray(coefficients["Cl"], dtype=float) + (dy * cz - dz * cy) / span,
        "Cm": np.asarray(coefficients["Cm"], dtype=float) + (dz * cx - dx * cz) / chord,
        "Cn": np.asarray(coefficients["Cn"], dtype=float) + (dx * cy - dy * cx) / span,
    }
