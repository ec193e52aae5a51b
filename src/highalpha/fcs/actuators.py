"""Surface actuators: first-order lag with rate and position limits, integrated exactly per step.

Model (TP-1538 Appendix A: "modeled as a first-order lag of 0.0495 sec, with a rate limit of
60 deg/sec"; the position limit acts on the command and on the surface):

.. math:: \\dot x = \\operatorname{sat}_R\\!\\left(
          \\frac{\\operatorname{sat}_{[x_{min},x_{max}]}(u) - x}{\\tau}\\right)

The command ``u`` is held over the sample (it comes from a discrete controller), so the motion
inside one step has a closed form, used here instead of a numerical integration:

- error ``e = u_c - x`` with ``|e| <= R tau``: the lag is not rate-limited and never becomes so
  (the error only shrinks): ``x(dt) = u_c - e exp(-dt/tau)``;
- ``|e| > R tau``: the surface moves at the rate limit until ``|e| = R tau``, after
  ``t1 = (|e| - R tau)/R``; if ``t1 >= dt`` the whole step is a ramp, else the rest of the step is
  the exponential from ``u_c - sign(e) R tau``;
- ``tau = 0``: a pure rate limiter that reaches ``u_c`` and stops.

So a step, ramp or rate-limited transient is exact at the sample times whatever ``dt`` is, and
the actuator adds no integration error to the simulation. The default time constants, rates and
limits and their sources are in :mod:`highalpha.fcs.parameters`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from highalpha.fcs import layout as fcs_layout

__all__ = ["actuator_decay", "actuator_step", "actuator_step_indexed"]


@numba.njit(cache=True)
def actuator_decay(tau_s: float, dt: float) -> float:
    """``exp(-dt / tau)``: how much of an error the lag leaves after ``dt`` (0 for ``tau <= 0``)."""
    if tau_s <= 0.0:
        return 0.0
    return math.exp(-dt / tau_s)


@numba.njit(cache=True, inline="always")
def _lag_step(position, command, tau_s, rate_limit, position_min, position_max, dt, decay):
    """:func:`actuator_step` with ``decay = actuator_decay(tau_s, dt)`` given (one sample)."""
    target = min(max(command, position_min), position_max)
    error = target - position
    magnitude = abs(error)
    direction = 1.0 if error >= 0.0 else -1.0
    if tau_s <= 0.0:
        travel = rate_limit * dt
        new = target if magnitude <= travel else position + direction * travel
    else:
        band = rate_limit * tau_s  # error below which the lag is no longer rate-limited
        if magnitude <= band:
            new = target - error * decay
        else:
            t_saturated = (magnitude - band) / rate_limit
            if t_saturated >= dt:
                new = position + direction * rate_limit * dt
            else:
                new = target - direction * band * math.exp(-(dt - t_saturated) / tau_s)
    return min(max(new, position_min), position_max)


@numba.njit(cache=True)
def actuator_step(
    position: float,
    command: float,
    tau_s: float,
    rate_limit: float,
    position_min: float,
    position_max: float,
    dt: float,
) -> float:
    """Exact position of a rate- and position-limited first-order lag after one held-command step.

    Parameters
    ----------
    position
        Position at the start of the step (same unit as the command, e.g. deg).
    command
        Command held over the step.
    tau_s
        Lag time constant, s; ``<= 0`` makes a pure rate limiter.
    rate_limit
        Rate limit, unit/s (> 0; ``inf`` for none).
    position_min, position_max
        Position limits (the command is clipped to them).
    dt
        Step, s.

    Returns
    -------
    float
        Position at the end of the step, inside the position limits.
    """
    return _lag_step(
        position,
        command,
        tau_s,
        rate_limit,
        position_min,
        position_max,
        dt,
        actuator_decay(tau_s, dt),
    )


@numba.njit(cache=True)
def actuator_step_indexed(
    params: np.ndarray, state: np.ndarray, actuator_index: int, command: float
) -> float:
    """Advance actuator ``actuator_index`` (``A_*``) of an FCS state vector; return its position.

    One sample ``params[P_DT]``, with the decay the parameter vector holds for it (``AP_DECAY``,
    set by :func:`highalpha.fcs.f16_control_laws.refresh_coefficients`): no exponential on the
    common unsaturated path.
    """
    base = fcs_layout.P_ACTUATOR_BASE + actuator_index * fcs_layout.ACTUATOR_PARAMETER_STRIDE
    s = fcs_layout.S_ACTUATOR_BASE + actuator_index
    state[s] = _lag_step(
        state[s],
        command,
        params[base + fcs_layout.AP_TAU],
        params[base + fcs_layout.AP_RATE],
        params[base + fcs_layout.AP_MIN],
        params[base + fcs_layout.AP_MAX],
        params[fcs_layout.P_DT],
        params[base + fcs_layout.AP_DECAY],
    )
    return state[s]
