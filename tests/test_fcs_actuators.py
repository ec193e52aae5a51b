"""Actuators against analytic first-order-lag and rate-limit formulas and a fine ODE integration."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from highalpha.fcs import layout as fcs_layout
from highalpha.fcs.actuators import actuator_step
from highalpha.fcs.parameters import default_actuators

DT = 1.0 / 120.0
SPECS = default_actuators()


def _run(spec, commands, x0=0.0, dt=DT):
    x = x0
    positions = []
    for u in commands:
        x = actuator_step(x, float(u), spec.tau_s, spec.rate_deg_s, spec.min_deg, spec.max_deg, dt)
        positions.append(x)
    return np.array(positions)


def test_tp1538_actuator_figures():
    assert (SPECS["dh"].tau_s, SPECS["dh"].rate_deg_s, SPECS["dh"].max_deg) == (0.0495, 60, 25)
    assert (SPECS["da"].tau_s, SPECS["da"].rate_deg_s, SPECS["da"].max_deg) == (0.0495, 80, 21.5)
    assert (SPECS["dd"].rate_deg_s, SPECS["dd"].max_deg) == (60.0, 5.375)
    assert (SPECS["dr"].tau_s, SPECS["dr"].rate_deg_s, SPECS["dr"].max_deg) == (0.0495, 120, 30)
    lef = SPECS["dlef"]
    assert (lef.tau_s, lef.rate_deg_s, lef.min_deg, lef.max_deg) == (0.136, 25.0, 0.0, 25.0)
    assert (SPECS["dsb"].min_deg, SPECS["dsb"].max_deg) == (0.0, 60.0)


@pytest.mark.parametrize("name", ["dh", "da", "dd", "dr", "dlef", "nozzle_pitch"])
def test_small_step_is_the_exact_exponential(name):
    spec = SPECS[name]
    step = 0.9 * spec.rate_deg_s * spec.tau_s  # below R*tau: never rate-limited
    step = min(step, spec.max_deg)
    n = 200
    x = _run(spec, np.full(n, step))
    t = np.arange(1, n + 1) * DT
    np.testing.assert_allclose(x, step * (1.0 - np.exp(-t / spec.tau_s)), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", ["dh", "da", "dr", "dlef"])
def test_large_step_is_ramp_then_exponential(name):
    """|u| > R tau: x = R t until the error is R tau (t1 = (u - R tau)/R), then the exponential."""
    spec = SPECS[name]
    rate, tau = spec.rate_deg_s, spec.tau_s
    u = spec.max_deg
    assert u > rate * tau
    t1 = (u - rate * tau) / rate
    t = np.arange(1, 240 + 1) * DT
    expected = np.where(t < t1, rate * t, u - rate * tau * np.exp(-(t - t1) / tau))
    np.testing.assert_allclose(_run(spec, np.full(t.size, u)), expected, rtol=1e-12, atol=1e-11)


def test_stabilator_full_throw_timing():
    """0 -> 25 deg: 0.3672 s at 60 deg/s, then 2.97 deg of exponential tail."""
    spec = SPECS["dh"]
    x = _run(spec, np.full(120, 25.0))
    t1 = (25.0 - 60.0 * 0.0495) / 60.0
    assert t1 == pytest.approx(0.367167, abs=1e-6)
    k = int(t1 / DT)  # last full ramp sample
    assert x[k - 1] == pytest.approx(60.0 * k * DT, abs=1e-12)
    assert np.all(np.diff(x) <= 60.0 * DT + 1e-12)


@pytest.mark.parametrize("name", list(SPECS))
def test_position_limits_hold(name):
    spec = SPECS[name]
    high = _run(spec, np.full(600, spec.max_deg + 40.0))
    low = _run(spec, np.full(600, spec.min_deg - 40.0), x0=high[-1])
    assert high.max() <= spec.max_deg and low.min() >= spec.min_deg
    assert high[-1] == pytest.approx(spec.max_deg, abs=1e-9)
    assert low[-1] == pytest.approx(spec.min_deg, abs=1e-9)


def test_pure_rate_limiter_speed_brake():
    spec = SPECS["dsb"]
    assert spec.tau_s == 0.0
    x = _run(spec, np.full(300, 60.0))
    t = np.arange(1, 301) * DT
    np.testing.assert_allclose(x, np.minimum(spec.rate_deg_s * t, 60.0), atol=1e-11)


def test_slow_ramp_lies_between_the_continuous_ramp_responses():
    """A sampled, held ramp of slope a: x(t_k) between the continuous responses at t_k - dt, t_k.

    The continuous lag response to u = a t is a (t - tau (1 - exp(-t/tau))); the staircase lags
    the ramp by 0..a dt, so the exact held-command response is bracketed by the ramp responses
    delayed by dt and not delayed.
    """
    spec = SPECS["dr"]
    a = 20.0  # deg/s, well below the 120 deg/s limit
    n = 120
    t = np.arange(n) * DT
    x = _run(spec, a * t)  # command at the start of each step

    def ramp(tt):
        tt = np.maximum(tt, 0.0)
        return a * (tt - spec.tau_s * (1.0 - np.exp(-tt / spec.tau_s)))

    t_end = t + DT
    assert np.all(x <= ramp(t_end) + 1e-12)
    assert np.all(x >= ramp(t_end - DT) - 1e-12)
    # steady following error of the held ramp: a dt / (1 - exp(-dt/tau)) = a (tau + dt/2 + ...)
    steady_lag = a * DT / (1.0 - math.exp(-DT / spec.tau_s))
    assert a * t_end[-1] - x[-1] == pytest.approx(steady_lag, rel=1e-3)


def test_fast_ramp_moves_at_exactly_the_rate_limit():
    spec = SPECS["dh"]
    a = 2.0 * spec.rate_deg_s
    t = np.arange(24) * DT  # command stays below the 25 deg limit
    x = _run(spec, a * t)
    steps = np.diff(x)
    saturated = steps > spec.rate_deg_s * DT - 1e-12
    assert not saturated[0]  # the first error (a dt) is below R tau
    first = int(np.argmax(saturated))
    assert saturated[first:].all()  # once the error exceeds R tau it stays rate-limited
    assert first < 10
    np.testing.assert_allclose(steps[first:], spec.rate_deg_s * DT, rtol=1e-12)


@pytest.mark.parametrize("name", ["dh", "da", "dr", "dlef"])
def test_random_held_commands_against_fine_ode_integration(name):
    """Independent reference: solve_ivp of dx/dt = sat_R((sat(u) - x)/tau), u held per sample."""
    spec = SPECS[name]
    rng = np.random.default_rng(3)
    commands = rng.uniform(spec.min_deg - 5.0, spec.max_deg + 5.0, size=40)
    x_ours = _run(spec, commands)
    x = 0.0
    for k, u in enumerate(commands):
        target = min(max(u, spec.min_deg), spec.max_deg)

        def rhs(_t, y, target=target):
            return [np.clip((target - y[0]) / spec.tau_s, -spec.rate_deg_s, spec.rate_deg_s)]

        sol = solve_ivp(
            rhs, (0.0, DT), [x], method="LSODA", rtol=1e-11, atol=1e-11, max_step=DT / 50
        )
        x = sol.y[0, -1]
        assert x_ours[k] == pytest.approx(x, abs=2e-7), k


def test_exact_at_any_step_size():
    """One big step equals many small ones with the same held command (exactness in dt)."""
    spec = SPECS["dr"]
    big = actuator_step(0.0, 25.0, spec.tau_s, spec.rate_deg_s, -30.0, 30.0, 0.2)
    small = _run(spec, np.full(200, 25.0), dt=0.001)[-1]
    assert big == pytest.approx(small, abs=1e-12)
    assert math.isfinite(big)


def test_layout_knows_every_actuator():
    assert fcs_layout.ACTUATOR_NAMES == tuple(SPECS)
