"""Tustin (bilinear) discretisation of the FCS filters, and their compiled step functions.

Every continuous filter of the TP-1538 control laws is a first- or second-order section

.. math:: H(s) = \\frac{n_2 s^2 + n_1 s + n_0}{d_2 s^2 + d_1 s + d_0},

replaced at the fixed simulation sample time ``dt`` by the bilinear map
:math:`s \\to c\\,(z-1)/(z+1)` and run as a direct-form-II-transposed biquad (two delay states).

Why Tustin
----------
- It maps the left half s-plane onto the unit disc, so every stable filter stays stable at any
  ``dt``; forward Euler would not (a 60 rad/s lag is at the edge of stability at 30 Hz).
- It keeps the DC gain exactly (:math:`s = 0 \\Leftrightarrow z = 1`), which matters here: the
  LEF schedule, the alpha feedback and the trim integrator all act through steady-state gains, and
  the trimmed-start initialisation relies on them.
- It has no aliasing; its only error is the frequency warping
  :math:`\\omega_d = (2/dt)\\arctan(\\omega_a dt/2)`. At 120 Hz that is 0.1 % at 10 rad/s but 3.5 %
  at 80 rad/s, the centre of the roll-rate filter. *Prewarping* with
  :math:`c = \\omega_0/\\tan(\\omega_0 dt/2)` instead of :math:`2/dt` makes the discrete response
  equal the continuous one exactly at :math:`\\omega_0`; the FCS prewarps each filter at its
  characteristic frequency (pole or natural frequency), see :mod:`highalpha.fcs.parameters`.
- Unlike zero-order-hold (step-invariant) discretisation it keeps the direct feed-through of the
  lead and washout filters, so a washout still passes a step at once, as its continuous form does.

Fed with samples ``u(k dt)``, a Tustin filter reproduces the continuous response at
``(k + 1/2) dt`` to second order in ``w dt`` (the trapezoidal rule centres each interval), so
against a continuous simulation sampled at ``k dt`` it *leads* by half a sample; the closed loop
still has its one-sample computational delay (sensors at step ``k`` move the surfaces during step
``k``), which dominates. ``tests/test_fcs_filters.py`` checks both statements against scipy.

The forward-loop integrator of the pitch channel is the Tustin integrator (trapezoidal rule) with an
output clamp; it lives in :mod:`highalpha.fcs.f16_control_laws`.

All functions are ``@numba.njit(cache=True)``; coefficient functions are also called from Python.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from highalpha.fcs import layout as fcs_layout

__all__ = [
    "bilinear_constant",
    "biquad_set_steady_state",
    "biquad_step",
    "filter_coefficients",
    "filter_dc_gain",
    "interpolate_clamped",
    "tustin_section",
]


@numba.njit(cache=True)
def bilinear_constant(dt: float, prewarp_rad_s: float) -> float:
    """The constant ``c`` of the map ``s = c (z - 1)/(z + 1)``.

    Parameters
    ----------
    dt
        Sample time, s (> 0).
    prewarp_rad_s
        Frequency at which the discrete and continuous responses are made equal, rad/s; 0 (or a
        value at or beyond the Nyquist frequency) gives the plain bilinear constant ``2/dt``.

    Returns
    -------
    float
        ``2/dt`` or ``w0 / tan(w0 dt / 2)``.
    """
    half_angle = 0.5 * prewarp_rad_s * dt
    if prewarp_rad_s <= 0.0 or half_angle >= 0.5 * math.pi * 0.999:
        return 2.0 / dt
    return prewarp_rad_s / math.tan(half_angle)


@numba.njit(cache=True)
def tustin_section(
    n2: float,
    n1: float,
    n0: float,
    d2: float,
    d1: float,
    d0: float,
    dt: float,
    prewarp_rad_s: float,
) -> tuple[float, float, float, float, float]:
    """Tustin coefficients of one continuous first- or second-order section.

    Parameters
    ----------
    n2, n1, n0, d2, d1, d0
        Continuous numerator and denominator coefficients (``d2 = n2 = 0`` for first order).
    dt
        Sample time, s.
    prewarp_rad_s
        Prewarping frequency, rad/s (0 = none).

    Returns
    -------
    tuple
        ``(b0, b1, b2, a1, a2)`` of
        ``y[k] = b0 u[k] + b1 u[k-1] + b2 u[k-2] - a1 y[k-1] - a2 y[k-2]`` (``b2 = a2 = 0`` for a
        first-order section, so no pole-zero pair is left at z = -1).
    """
    c = bilinear_constant(dt, prewarp_rad_s)
    if d2 == 0.0 and n2 == 0.0:
        # (n1 s + n0)/(d1 s + d0) -> ((n1 c + n0) z + (n0 - n1 c)) / ((d1 c + d0) z + (d0 - d1 c))
        a0 = d1 * c + d0
        return (n1 * c + n0) / a0, (n0 - n1 * c) / a0, 0.0, (d0 - d1 * c) / a0, 0.0
    cc = c * c
    a0 = d2 * cc + d1 * c + d0
    b0 = (n2 * cc + n1 * c + n0) / a0
    b1 = (2.0 * n0 - 2.0 * n2 * cc) / a0
    b2 = (n2 * cc - n1 * c + n0) / a0
    a1 = (2.0 * d0 - 2.0 * d2 * cc) / a0
    a2 = (d2 * cc - d1 * c + d0) / a0
    return b0, b1, b2, a1, a2


@numba.njit(cache=True)
def filter_coefficients(params: np.ndarray, filter_index: int) -> None:
    """Recompute the Tustin coefficients of one filter from its continuous definition.

    Parameters
    ----------
    params
        FCS parameter vector (see :mod:`highalpha.fcs.layout`); modified in place.
    filter_index
        One of the ``F_*`` constants.
    """
    base = fcs_layout.P_FILTER_BASE + filter_index * fcs_layout.FILTER_PARAMETER_STRIDE
    b0, b1, b2, a1, a2 = tustin_section(
        params[base + fcs_layout.FP_N2],
        params[base + fcs_layout.FP_N1],
        params[base + fcs_layout.FP_N0],
        params[base + fcs_layout.FP_D2],
        params[base + fcs_layout.FP_D1],
        params[base + fcs_layout.FP_D0],
        params[fcs_layout.P_DT],
        params[base + fcs_layout.FP_PREWARP],
    )
    params[base + fcs_layout.FP_B0] = b0
    params[base + fcs_layout.FP_B1] = b1
    params[base + fcs_layout.FP_B2] = b2
    params[base + fcs_layout.FP_A1] = a1
    params[base + fcs_layout.FP_A2] = a2


@numba.njit(cache=True)
def biquad_step(params: np.ndarray, state: np.ndarray, filter_index: int, u: float) -> float:
    """Advance one filter by one sample (direct form II transposed) and return its output.

    Parameters
    ----------
    params
        FCS parameter vector holding the filter's discrete coefficients.
    state
        FCS state vector; the filter's two delay states are updated in place.
    filter_index
        One of the ``F_*`` constants.
    u
        Input sample.

    Returns
    -------
    float
        Output sample ``y[k]``.
    """
    base = fcs_layout.P_FILTER_BASE + filter_index * fcs_layout.FILTER_PARAMETER_STRIDE
    s = fcs_layout.S_FILTER_BASE + 2 * filter_index
    y = params[base + fcs_layout.FP_B0] * u + state[s]
    state[s] = (
        params[base + fcs_layout.FP_B1] * u - params[base + fcs_layout.FP_A1] * y + state[s + 1]
    )
    state[s + 1] = params[base + fcs_layout.FP_B2] * u - params[base + fcs_layout.FP_A2] * y
    return y


@numba.njit(cache=True)
def filter_dc_gain(params: np.ndarray, filter_index: int) -> float:
    """Steady-state gain of one discrete filter, ``H(z = 1)`` (equals the continuous ``H(0)``)."""
    base = fcs_layout.P_FILTER_BASE + filter_index * fcs_layout.FILTER_PARAMETER_STRIDE
    num = (
        params[base + fcs_layout.FP_B0]
        + params[base + fcs_layout.FP_B1]
        + params[base + fcs_layout.FP_B2]
    )
    den = 1.0 + params[base + fcs_layout.FP_A1] + params[base + fcs_layout.FP_A2]
    return num / den


@numba.njit(cache=True)
def biquad_set_steady_state(
    params: np.ndarray, state: np.ndarray, filter_index: int, u: float
) -> float:
    """Set one filter's delay states to the steady state for a constant input ``u``.

    After this, :func:`biquad_step` with the same ``u`` returns the same output forever, which is
    what a trimmed start needs.

    Returns
    -------
    float
        The steady output ``H(1) u``.
    """
    base = fcs_layout.P_FILTER_BASE + filter_index * fcs_layout.FILTER_PARAMETER_STRIDE
    s = fcs_layout.S_FILTER_BASE + 2 * filter_index
    y = filter_dc_gain(params, filter_index) * u
    state[s + 1] = params[base + fcs_layout.FP_B2] * u - params[base + fcs_layout.FP_A2] * y
    state[s] = (
        params[base + fcs_layout.FP_B1] * u - params[base + fcs_layout.FP_A1] * y + state[s + 1]
    )
    return y


@numba.njit(cache=True)
def interpolate_clamped(params: np.ndarray, x_base: int, y_base: int, n: int, x: float) -> float:
    """Piecewise-linear schedule held at its end values (breakpoints stored in ``params``).

    Parameters
    ----------
    params
        Parameter vector.
    x_base, y_base
        Index of the first breakpoint and of the first value; ``n`` consecutive entries each.
    n
        Number of points (>= 1); breakpoints non-decreasing.
    x
        Where to evaluate.
    """
    if x <= params[x_base]:
        return params[y_base]
    for i in range(1, n):
        x1 = params[x_base + i]
        if x <= x1:
            x0 = params[x_base + i - 1]
            y0 = params[y_base + i - 1]
            if x1 == x0:
                return params[y_base + i]
            return y0 + (params[y_base + i] - y0) * (x - x0) / (x1 - x0)
    return params[y_base + n - 1]
