"""Surfaces and FCS declared in the aircraft file; surfaces through their actuators (FCS none).

References: TP-1538 Appendix A actuator values as the F-16 FCS code holds them
(``highalpha.fcs.parameters.default_actuators``), the JSBSim XML of the imported aircraft (the
elevator range times its gain), and the analytic response of a first-order lag and of a rate
limiter to a held command.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from highalpha.aircraft import AircraftDataError, load_aircraft
from highalpha.aircraft.surfaces import Surface, parse_fcs, parse_surfaces
from highalpha.fcs.parameters import default_actuators
from highalpha.sim.generic import actuate

F16_SURFACES = ("dh", "da", "dd", "dr", "dlef", "dsb")


def test_f16_file_surfaces_are_the_fcs_actuators():
    # one source: the aircraft file must hold the actuators the F-16 FCS code flies
    aircraft = load_aircraft("f16")
    assert aircraft.fcs.kind == "f16"
    actuators = default_actuators()
    assert {s.name for s in aircraft.surfaces} == set(F16_SURFACES)
    for name in F16_SURFACES:
        surface, spec = aircraft.surface(name), actuators[name]
        assert (surface.tau_s, surface.rate, surface.min, surface.max) == (
            spec.tau_s,
            spec.rate_deg_s,
            spec.min_deg,
            spec.max_deg,
        )
        assert surface.feeds == (name,) and surface.sign == 1.0
    assert [aircraft.surface_for_role(r).name for r in ("pitch", "roll", "yaw")] == [
        "dh",
        "da",
        "dr",
    ]


def _surface(tau: float, rate: float, low: float = -20.0, high: float = 20.0) -> Surface:
    return Surface("s", "deg", low, high, rate, tau, 1.0, ("s",))


def test_small_step_is_the_exact_first_order_lag():
    # |command| below rate * tau: never rate-limited, x = u (1 - exp(-t/tau)) at every sample
    dt, tau, u = 1.0 / 120.0, 0.0495, 2.0
    t = np.arange(0.0, 1.0 + dt / 2, dt)
    x = actuate(_surface(tau, 60.0), np.full(t.size, u), dt, start=0.0)
    np.testing.assert_allclose(x, u * (1.0 - np.exp(-t / tau)), rtol=0, atol=1e-12)


def test_large_step_ramps_at_the_rate_limit_then_lags():
    # |e| > R tau: ramp at R until |e| = R tau (t1 = (u - R tau)/R), then the exponential
    dt, tau, rate, u = 1.0 / 120.0, 0.0495, 60.0, 15.0
    t = np.arange(0.0, 1.0 + dt / 2, dt)
    x = actuate(_surface(tau, rate), np.full(t.size, u), dt, start=0.0)
    t1 = (u - rate * tau) / rate
    expected = np.where(t <= t1, rate * t, u - rate * tau * np.exp(-(t - t1) / tau))
    np.testing.assert_allclose(x, expected, rtol=0, atol=1e-12)


def test_rate_limiter_and_position_limit():
    # no lag: a ramp at the rate limit to the clipped command, then held there
    dt, rate = 0.01, 30.0
    t = np.arange(0.0, 2.0 + dt / 2, dt)
    x = actuate(_surface(0.0, rate, low=-5.0, high=12.0), np.full(t.size, 40.0), dt, start=0.0)
    np.testing.assert_allclose(x, np.minimum(rate * t, 12.0), rtol=0, atol=1e-12)


def test_surface_and_fcs_errors_are_one_line(tmp_path: Path):
    good = {
        "unit": "deg",
        "min": {"value": -1.0, "unit": "deg"},
        "max": {"value": 1.0, "unit": "deg"},
        "rate": {"value": 10.0, "unit": "deg/s"},
    }
    assert parse_surfaces({"e": good}, "f")[0].tau_s == 0.0
    cases = [
        ({"e": {**good, "unit": "furlong"}}, "unit 'furlong'"),
        ({"e": {**good, "sign": 2}}, "sign must be +1 or -1"),
        ({"e": {**good, "role": "throttle"}}, "role 'throttle'"),
        ({"e": {**good, "rate": {"value": 10.0, "unit": "deg"}}}, "'deg/s'"),
        ({"e": good, "f": {**good, "feeds": ["e"]}}, "fed by surface 'e' already"),
    ]
    for section, fragment in cases:
        with pytest.raises(AircraftDataError, match=fragment.replace("+", r"\+")) as error:
            parse_surfaces(section, "f")
        assert "\n" not in str(error.value)
    with pytest.raises(AircraftDataError, match="not f16, none or module:function"):
        parse_fcs("tp1538", "f", tmp_path, "none")
    with pytest.raises(AircraftDataError, match="does not import"):
        parse_fcs("no_such_module_xyz:law", "f", tmp_path, "none")
    (tmp_path / "laws.py").write_text("def law(t, m, p):\n    return p\nvalue = 3\n")
    assert parse_fcs("laws:law", "f", tmp_path, "none").function(0.0, {}, {"e": 1.0}) == {"e": 1.0}
    with pytest.raises(AircraftDataError, match="no callable 'value'"):
        parse_fcs("laws:value", "f", tmp_path, "none")


def test_imported_surfaces_come_from_the_jsbsim_fcs(tmp_path: Path):
    pytest.importorskip("jsbsim", reason="jsbsim is not installed (bench extra)")
    from highalpha.jsbsim.importer import import_aircraft

    import_aircraft("c172p", tmp_path / "c172p", states=0)
    aircraft = load_aircraft(tmp_path / "c172p")
    # c172p.xml "Elevator Control": <range> -28 .. 23 with <gain> 0.01745 (rad), read in deg
    elevator = aircraft.surface("elevator")
    assert elevator.role == "pitch" and elevator.feeds == ("elevator",)
    assert elevator.min == pytest.approx(-28.0 * 0.01745 * 180.0 / math.pi, rel=1e-12)
    assert elevator.max == pytest.approx(23.0 * 0.01745 * 180.0 / math.pi, rel=1e-12)
    assert (elevator.rate, elevator.tau_s) == (math.inf, 0.0)  # aerosurface_scale: no actuator
    # "Flaps Control" is a kinematic component with settings 0, 10, 20, 30 deg
    assert (aircraft.surface("flap").min, aircraft.surface("flap").max) == (0.0, 30.0)
    assert aircraft.surface_for_role("yaw").name == "rudder"
    assert aircraft.fcs.kind == "none"
