"""F-16 engine: thrust vs TP-1538 Table VI read directly from the raw CSV, power model vs the
Stevens & Lewis formulas (closed-form step responses), variants and input errors."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numba
import numpy as np
import pytest
from defusedxml import ElementTree

from highalpha.aircraft import (
    EngineError,
    F16Engine,
    commanded_power,
    power_level_step,
    power_rate,
    power_rates,
    reciprocal_time_constant,
    throttle_for_power,
    thrust_lbf,
)


@pytest.fixture(scope="module")
def engine() -> F16Engine:
    return F16Engine()


@pytest.fixture(scope="module")
def table_vi_rows(shared_path) -> list[dict[str, str]]:
    """The US-customary rows of TP-1538 Table VI (thrust), as transcribed."""
    path = shared_path("data/tp1538/table_vi_thrust/table_vi_raw_source.csv")
    with open(path, newline="", encoding="utf-8") as handle:
        return [r for r in csv.DictReader(handle) if r["sourceSection"] == "US_CUSTOMARY"]


def _table_vi_value(rows, column: str, mach: float, altitude: float) -> float:
    for r in rows:
        if float(r["mach"]) == mach and float(r["sourceAltitude"]) == altitude:
            return float(r[column])
    raise KeyError((mach, altitude))


# -- thrust tables -------------------------------------------------------------------------------
def test_thrust_at_every_grid_point_equals_table_vi(engine: F16Engine, table_vi_rows) -> None:
    rows = table_vi_rows
    assert len(rows) == 30
    for row in rows:
        mach, altitude = float(row["mach"]), float(row["sourceAltitude"])
        assert engine.thrust(0.0, altitude, mach) == float(row["idleThrustSource"])
        assert engine.thrust(50.0, altitude, mach) == float(row["militaryThrustSource"])
        assert engine.thrust(100.0, altitude, mach) == float(row["maximumThrustSource"])


def test_bilinear_interpolation_between_grid_points_matches_hand_calculation(
    engine: F16Engine,
    table_vi_rows,
) -> None:
    rows = table_vi_rows
    # Military thrust at Mach 0.5, 15,000 ft: the centre of the cell, mean of the four corners.
    corners = [
        _table_vi_value(rows, "militaryThrustSource", m, h)
        for m in (0.4, 0.6)
        for h in (10000.0, 20000.0)
    ]
    assert engine.thrust(50.0, 15000.0, 0.5) == pytest.approx(sum(corners) / 4, rel=1e-12)
    # Maximum thrust at Mach 0.65, 32,500 ft: weights 0.75/0.25 in Mach and 0.75/0.25 in altitude.
    m0, m1, h0, h1 = 0.6, 0.8, 30000.0, 40000.0
    t = {
        (m, h): _table_vi_value(rows, "maximumThrustSource", m, h)
        for m in (m0, m1)
        for h in (h0, h1)
    }
    by_hand = (
        0.75 * 0.75 * t[(m0, h0)]
        + 0.75 * 0.25 * t[(m0, h1)]
        + 0.25 * 0.75 * t[(m1, h0)]
        + 0.25 * 0.25 * t[(m1, h1)]
    )
    assert engine.thrust(100.0, 32500.0, 0.65) == pytest.approx(by_hand, rel=1e-12)
    # Idle at Mach 0.3, sea level, on the altitude grid line: halfway between 635 and 60 lbf.
    assert engine.thrust(0.0, 0.0, 0.3) == pytest.approx((635.0 + 60.0) / 2, rel=1e-12)


def test_power_interpolates_linearly_between_idle_military_and_maximum(
    engine: F16Engine, table_vi_rows
) -> None:
    rows = table_vi_rows
    idle = _table_vi_value(rows, "idleThrustSource", 0.4, 20000.0)
    mil = _table_vi_value(rows, "militaryThrustSource", 0.4, 20000.0)
    maximum = _table_vi_value(rows, "maximumThrustSource", 0.4, 20000.0)
    # Stevens & Lewis THRUST: T_idle + (T_mil - T_idle) P/50 below P = 50,
    # T_mil + (T_max - T_mil) (P - 50)/50 above.
    assert engine.thrust(25.0, 20000.0, 0.4) == pytest.approx(idle + 0.5 * (mil - idle))
    assert engine.thrust(10.0, 20000.0, 0.4) == pytest.approx(idle + 0.2 * (mil - idle))
    assert engine.thrust(75.0, 20000.0, 0.4) == pytest.approx(mil + 0.5 * (maximum - mil))
    assert engine.thrust(90.0, 20000.0, 0.4) == pytest.approx(mil + 0.8 * (maximum - mil))


def test_mach_below_table_vi_is_clamped_and_flagged(engine: F16Engine, table_vi_rows) -> None:
    rows = table_vi_rows
    at_02 = _table_vi_value(rows, "maximumThrustSource", 0.2, 10000.0)
    for mach in (0.0, 0.05, 0.19999):
        assert engine.thrust(100.0, 10000.0, mach) == at_02
    assert engine.thrust(100.0, 0.0, 1.4) == _table_vi_value(rows, "maximumThrustSource", 1.0, 0.0)
    assert engine.thrust(50.0, 60000.0, 0.6) == _table_vi_value(
        rows, "militaryThrustSource", 0.6, 50000.0
    )
    np.testing.assert_array_equal(
        engine.in_table_range([0.0, 0.0, 60000.0, 25000.0], [0.1, 0.2, 0.5, 1.0]),
        [False, True, False, True],
    )
    assert engine.mach_range == (0.2, 1.0)
    assert engine.altitude_range_ft == (0.0, 50000.0)


def test_mach0_variant_uses_the_stevens_lewis_static_row() -> None:
    engine = F16Engine(variant="tp1538_mach0")
    # Stevens & Lewis Mach 0 row at sea level: idle 1060, military 12680, maximum 20000 lbf.
    assert engine.thrust(0.0, 0.0, 0.0) == 1060.0
    assert engine.thrust(50.0, 0.0, 0.0) == 12680.0
    assert engine.thrust(100.0, 0.0, 0.0) == 20000.0
    # Mach 0.1 is halfway to Table VI's Mach 0.2 row (21,420 lbf maximum).
    assert engine.thrust(100.0, 0.0, 0.1) == pytest.approx((20000.0 + 21420.0) / 2)
    # From Mach 0.2 on it is Table VI (26,070 at Mach 0.8, sea level, not S&L's 28,070).
    assert engine.thrust(100.0, 0.0, 0.8) == 26070.0
    assert engine.mach_range == (0.0, 1.0)


def _static_shots(path: Path) -> list[tuple[str, dict[str, float], float]]:
    ns = {"d": "http://daveml.org/2010/DAVEML"}
    root = ElementTree.parse(path).getroot()
    shots = []
    for shot in root.iter("{http://daveml.org/2010/DAVEML}staticShot"):
        inputs = {
            s.findtext("d:signalName", namespaces=ns): float(
                s.findtext("d:signalValue", namespaces=ns)
            )
            for s in shot.find("d:checkInputs", ns)
        }
        outputs = {
            s.findtext("d:signalName", namespaces=ns): float(
                s.findtext("d:signalValue", namespaces=ns)
            )
            for s in shot.find("d:checkOutputs", ns)
        }
        shots.append((shot.get("name"), inputs, outputs["thrustBodyForce_X"]))
    return shots


def test_stevens_lewis_variant_reproduces_the_daveml_check_data(shared_path) -> None:
    engine = F16Engine(variant="stevens_lewis")
    shots = _static_shots(shared_path("data/nesc/models/F16_package/F16_S119_source/F16_prop.dml"))
    assert len(shots) == 9
    for name, inputs, expected in shots:
        value = engine.thrust(inputs["powerLeverAngle"], inputs["altitudeMSL"], inputs["mach"])
        assert value == pytest.approx(expected, abs=1e-3 * max(1.0, abs(expected))), name


def test_compiled_kernel_matches_the_wrapper_and_is_callable_from_compiled_code(
    engine: F16Engine,
) -> None:
    @numba.njit
    def one_step(power, throttle, altitude, mach, tables, dt):
        # What a compiled simulation step does: thrust from the state, then advance the state.
        thrust = thrust_lbf(power, altitude, mach, tables)
        return thrust, power + dt * power_rate(power, commanded_power(throttle))

    thrust, next_power = one_step(30.0, 0.4, 15000.0, 0.55, engine.tables, 0.01)
    assert thrust == pytest.approx(engine.thrust(30.0, 15000.0, 0.55), rel=1e-14)
    assert next_power == pytest.approx(30.0 + 0.01 * 1.0 * (64.94 * 0.4 - 30.0))
    assert math.isnan(thrust_lbf(30.0, math.nan, 0.5, engine.tables))


# -- power model ---------------------------------------------------------------------------------
def test_throttle_gearing() -> None:
    for throttle in (0.0, 0.3, 0.5, 0.77):
        assert commanded_power(throttle) == pytest.approx(64.94 * throttle)
    for throttle in (0.78, 0.9, 1.0):
        assert commanded_power(throttle) == pytest.approx(217.38 * throttle - 117.38)
    assert commanded_power(1.0) == pytest.approx(100.0)
    assert commanded_power(0.77) == pytest.approx(50.0038)
    # The published gearing steps down by 0.0012 percent at 0.77 (kept as published).
    step = commanded_power(0.77 + 1e-12) - commanded_power(0.77)
    assert step == pytest.approx(-0.0012, abs=1e-6)
    np.testing.assert_allclose(
        F16Engine.commanded_power([0.0, 0.5, 1.0]), [0.0, 32.47, 100.0], rtol=1e-12
    )
    for power in (0.0, 20.0, 50.0, 75.0, 100.0):
        assert commanded_power(throttle_for_power(power)) == pytest.approx(power, abs=1e-12)


def test_reciprocal_time_constant() -> None:
    assert reciprocal_time_constant(-40.0) == 1.0
    assert reciprocal_time_constant(25.0) == 1.0
    assert reciprocal_time_constant(37.5) == pytest.approx(1.9 - 0.036 * 37.5)
    assert reciprocal_time_constant(50.0) == pytest.approx(0.1)
    assert reciprocal_time_constant(70.0) == 0.1


def test_power_rate_branches() -> None:
    # Both below military: RTAU of the error towards the command.
    assert power_rate(10.0, 30.0) == pytest.approx(1.0 * 20.0)
    assert power_rate(0.0, 40.0) == pytest.approx((1.9 - 0.036 * 40.0) * 40.0)
    # Command at/above military, state below: aim at 60 with RTAU(60 - P).
    assert power_rate(0.0, 100.0) == pytest.approx(0.1 * 60.0)
    assert power_rate(40.0, 80.0) == pytest.approx(1.0 * 20.0)
    # State at/above military: time constant 0.2 s, aiming at the command or at 40.
    assert power_rate(60.0, 100.0) == pytest.approx(5.0 * 40.0)
    assert power_rate(80.0, 10.0) == pytest.approx(5.0 * (40.0 - 80.0))
    assert power_rate(50.0, 50.0) == 0.0


def test_power_rates_fill_a_grid_of_commands_by_the_same_branches() -> None:
    out = np.full(3, np.nan)
    power_rates(0.0, np.array([40.0, 100.0, 0.0]), out)
    # below military: RTAU(40) of the error; at full command: aim at 60 with RTAU = 0.1; idle
    assert out == pytest.approx([(1.9 - 0.036 * 40.0) * 40.0, 0.1 * 60.0, 0.0])
    power_rates(80.0, np.array([10.0, 100.0, 60.0]), out)
    # above military: 0.2 s towards 40 (command below military) or towards the command
    assert out == pytest.approx([5.0 * (40.0 - 80.0), 5.0 * 20.0, 5.0 * (60.0 - 80.0)])


def _idle_to_max(t: float) -> float:
    """Closed-form Stevens & Lewis response from P = 0 with a full-afterburner command."""
    a, b = 1.9, 0.036
    t1 = 10.0 * math.log(60.0 / 50.0)  # 1/tau = 0.1 while 60 - P >= 50, until P = 10
    t2 = math.log(20.0) / a  # Bernoulli phase 60 - P from 50 to 25: 1/e = b/a + (1/e0 - b/a)e^at
    t3 = math.log(25.0 / 10.0)  # 1/tau = 1 while 60 - P <= 25, until P = 50
    if t <= t1:
        return 60.0 - 60.0 * math.exp(-0.1 * t)
    if t <= t1 + t2:
        error = 1.0 / (b / a + (1.0 / 50.0 - b / a) * math.exp(a * (t - t1)))
        return 60.0 - error
    if t <= t1 + t2 + t3:
        return 60.0 - 25.0 * math.exp(-(t - t1 - t2))
    return 100.0 - 50.0 * math.exp(-5.0 * (t - t1 - t2 - t3))


def test_idle_to_maximum_step_follows_the_closed_form() -> None:
    dt = 1e-3
    history = F16Engine.power_history(0.0, np.ones(8000), dt)
    times = np.arange(history.size) * dt
    expected = np.array([_idle_to_max(t) for t in times])
    # The rate jumps from 10 to 250 percent/s as P crosses 50; one step there costs ~0.01 %.
    np.testing.assert_allclose(history, expected, atol=0.02)
    # Time to reach military power from idle: 10 ln 1.2 + ln 20 / 1.9 + ln 2.5 = 4.316 s.
    crossing = times[np.argmax(history >= 50.0)]
    assert crossing == pytest.approx(4.3162, abs=2e-3)
    assert history[-1] == pytest.approx(100.0, abs=1e-6)


def test_small_step_and_deceleration_follow_the_closed_form() -> None:
    dt = 1e-3
    # 10 -> 30 percent (below military, error <= 25): first order, tau = 1 s.
    throttle = throttle_for_power(30.0)
    history = F16Engine.power_history(10.0, np.full(5000, throttle), dt)
    times = np.arange(history.size) * dt
    np.testing.assert_allclose(history, 30.0 - 20.0 * np.exp(-times), atol=1e-9)
    # Maximum -> idle: tau = 0.2 s towards 40 until P = 50, then tau = 1 s towards 0.
    history = F16Engine.power_history(100.0, np.zeros(5000), dt)
    t1 = math.log(6.0) / 5.0
    expected = np.where(
        times <= t1, 40.0 + 60.0 * np.exp(-5.0 * times), 50.0 * np.exp(-(times - t1))
    )
    np.testing.assert_allclose(history, expected, atol=0.02)


def test_power_level_step_is_fourth_order() -> None:
    # On the linear branch (tau = 1 s) one RK4 step equals the Taylor series of e^-dt to dt^4.
    dt = 0.1
    step = power_level_step(10.0, 30.0, dt)
    assert step == pytest.approx(30.0 - 20.0 * (1 - dt + dt**2 / 2 - dt**3 / 6 + dt**4 / 24))


# -- input errors --------------------------------------------------------------------------------
def test_bad_inputs_get_one_line_errors(engine: F16Engine) -> None:
    with pytest.raises(EngineError, match=r"throttle 1\.2 is outside 0\.\.1"):
        F16Engine.commanded_power(1.2)
    with pytest.raises(EngineError, match=r"power level 120\.0 is outside"):
        engine.thrust(120.0, 0.0, 0.5)
    with pytest.raises(EngineError, match="altitude must be finite"):
        engine.thrust(50.0, np.nan, 0.5)
    with pytest.raises(EngineError, match="unknown thrust variant 'afterburner'"):
        F16Engine(variant="afterburner")
    with pytest.raises(EngineError, match="time step must be positive"):
        F16Engine.power_history(0.0, [0.5], 0.0)
    with pytest.raises(EngineError, match=r"outside 0\.\.100"):
        throttle_for_power(-1.0)
