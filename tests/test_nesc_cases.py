"""NESC check cases 1-10 (spheres, bricks, cannonball) against the reference tools, the comparison
rule itself, the reference-file quirks and the command the CLI wires."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from highalpha.cli.nesc import nesc_command
from highalpha.sim import DaveMLInputs, History, SimulationError, simulate
from highalpha.validation.nesc import (
    CASES,
    FLOORS,
    NescDataNotFound,
    ReferenceRun,
    SimulationResult,
    UnknownCase,
    case_definition,
    case_flight,
    compare,
    load_references,
    locate_data_dir,
)
from highalpha.validation.nesc.compare import (
    ReferenceAllowance,
    band_on_rows,
    floor_for,
    unit_of,
    values_on_rows,
    wrapped_difference,
)
from highalpha.validation.nesc.emulation import sim05_emulation
from highalpha.validation.nesc.references import derive_columns

EARTH_RATE = 7.292115e-5

BALLISTIC = [name for name, case in CASES.items() if not case.is_f16]


def test_case_names_and_aliases():
    assert list(CASES) == [f"{i:02d}" for i in range(1, 13)] + [
        "13p1",
        "13p2",
        "13p3",
        "13p4",
        "15",
        "16",
    ]
    assert case_definition(1).name == "01"
    assert case_definition("13.4").name == "13p4"
    assert case_definition(" 16 ").is_f16
    with pytest.raises(UnknownCase, match="unknown NESC case '14'"):
        case_definition("14")
    assert issubclass(UnknownCase, ValueError)
    # The F-16 cases integrate at 0.0025 s, the others at 0.01 s; durations as published.
    assert {c.step_s for c in CASES.values() if c.is_f16} == {0.0025}
    assert {c.step_s for c in CASES.values() if not c.is_f16} == {0.01}
    assert [CASES[n].duration_s for n in ("11", "13p1", "13p3", "13p4", "15")] == [
        180.0,
        20.0,
        30.0,
        60.0,
        180.0,
    ]


def test_missing_data_is_a_one_line_error(tmp_path):
    with pytest.raises(NescDataNotFound, match="not found at"):
        locate_data_dir(tmp_path)


def test_bad_options_are_one_line_errors(nesc_dir):
    with pytest.raises(ValueError, match=r"dt must divide 0\.1 s"):
        case_flight(case_definition("1"), nesc_dir, dt=0.03)
    with pytest.raises(ValueError, match="aero_rates must be one of"):
        case_flight(case_definition("1"), nesc_dir, aero_rates="body")


def test_units_and_floors():
    assert unit_of("altitudeMsl_ft") == "ft"
    assert unit_of("latitude_deg") == unit_of("longitude_deg") == "deg_position"
    assert unit_of("eulerAngle_deg_Yaw") == "deg"
    assert unit_of("bodyAngularRateWrtEi_deg_s_Roll") == "deg_s"
    assert unit_of("feVelocity_ft_s_X") == "ft_s"
    assert unit_of("localGravity_ft_s2") == "ft_s2"
    assert unit_of("altitudeRateWrtMsl_ft_min") == "ft_min"
    assert unit_of("airDensity_slug_ft3") == "slug_ft3"
    assert unit_of("dynamicPressure_lbf_ft2") == unit_of("ambientPressure_lbf_ft2") == "lbf_ft2"
    assert unit_of("aero_bodyForce_lbf_X") == "lbf"
    assert unit_of("aero_bodyMoment_ftlbf_N") == "ftlbf"
    assert unit_of("trueAirspeed_nmi_h") == "nmi_h"
    assert unit_of("speedOfSound_ft_s") == "ft_s_sound"
    assert unit_of("mach") == "mach"
    assert floor_for("altitudeMsl_ft") == FLOORS["ft"] == 0.01
    # The altitude-rate floor is the velocity floor in ft/min.
    assert FLOORS["ft_min"] == pytest.approx(60 * FLOORS["ft_s"])


def _result(columns: dict[str, np.ndarray], name: str = "01") -> SimulationResult:
    times = 0.1 * np.arange(next(iter(columns.values())).size)
    return SimulationResult(case_definition(name), History(channels={"time": times} | columns))


def _run(tool: str, columns: dict[str, np.ndarray]) -> ReferenceRun:
    rows = np.arange(next(iter(columns.values())).size)
    return ReferenceRun.of(tool, rows, {"time": 0.1 * rows} | columns, Path(f"sim_{tool}.csv"))


def test_band_rule_on_synthetic_tools():
    a = np.array([0.0, 1.0, 2.0, 3.0])
    b = np.array([0.0, 1.5, 1.0, 3.0])
    runs = {"04": _run("04", {"altitudeMsl_ft": a}), "05": _run("05", {"altitudeMsl_ft": b})}
    inside = compare(_result({"altitudeMsl_ft": np.array([0.0, 1.2, 1.5, 3.0])}), runs)
    verdict = inside.variables["altitudeMsl_ft"]
    assert verdict.max_error == 0.0 and verdict.passed and verdict.tools == ("04", "05")
    assert verdict.max_spread == 1.0
    # 0.005 ft outside at t = 0.3 s: within the 0.01 ft floor; 0.02 ft outside is not.
    edge = compare(_result({"altitudeMsl_ft": np.array([0.0, 1.2, 1.5, 3.005])}), runs)
    assert edge.variables["altitudeMsl_ft"].max_error == pytest.approx(0.005)
    assert edge.passed
    out = compare(_result({"altitudeMsl_ft": np.array([0.0, 1.52, 1.5, 3.0])}), runs)
    assert out.variables["altitudeMsl_ft"].max_error == pytest.approx(0.02)
    assert out.variables["altitudeMsl_ft"].worst_time_s == pytest.approx(0.1)
    assert not out.passed and out.failures == ["altitudeMsl_ft"]
    payload = out.as_dict()
    assert payload["case"] == "01" and payload["passed"] is False
    assert payload["variables"]["altitudeMsl_ft"]["allowed"] == 0.01
    # A NaN of ours where the tools have values is a failure, not a skipped row.
    broken = compare(_result({"altitudeMsl_ft": np.array([0.0, np.nan, 1.5, 3.0])}), runs)
    assert broken.variables["altitudeMsl_ft"].max_error == np.inf


def test_plots_shade_the_band_that_is_judged(tmp_path, monkeypatch):
    import matplotlib.axes

    a = np.array([0.0, 1.0, 2.0, 3.0])  # sim_04
    b = np.array([0.0, 1.1, 2.0, 3.0])  # sim_05
    runs = {"04": _run("04", {"altitudeMsl_ft": a}), "05": _run("05", {"altitudeMsl_ft": b})}
    result = _result({"altitudeMsl_ft": np.array([0.0, 1.3, 2.5, 3.0])})
    widening = {"05": {"altitudeMsl_ft": np.array([0.0, 0.25, 0.0, 0.0])}}
    allowance = ReferenceAllowance(widening=widening, use_neighbourhood=False)
    band = band_on_rows("altitudeMsl_ft", result, runs, allowance)
    np.testing.assert_allclose(band.plain_high, [0.0, 0.1, 0.0, 0.0])
    np.testing.assert_allclose(band.high, [0.0, 0.35, 0.0, 0.0])  # sim_05 + 0.25 at 0.1 s
    np.testing.assert_allclose(band.low, [0.0, -0.15, 0.0, 0.0])  # sim_05 - 0.25
    comparison = compare(result, runs, allowance)
    assert comparison.variables["altitudeMsl_ft"].max_error == pytest.approx(0.5)  # at 0.2 s
    shaded = {}
    original = matplotlib.axes.Axes.fill_between

    def record(self, x, low, high=0, **kwargs):
        shaded[kwargs.get("label")] = (np.asarray(low), np.asarray(high))
        return original(self, x, low, high, **kwargs)

    monkeypatch.setattr(matplotlib.axes.Axes, "fill_between", record)
    from highalpha.validation.nesc.plots import plot_case

    paths = plot_case(result, runs, comparison, tmp_path, allowance)
    assert [p.name for p in paths] == ["nesc_01_position.png"] and paths[0].stat().st_size > 0
    # Relative to the middle of the plain band (0.05 ft at 0.1 s), plus the 0.01 ft floor.
    low, high = shaded["band + allowance + floor (judged)"]
    np.testing.assert_allclose(high, [0.01, 0.31, 0.01, 0.01])
    np.testing.assert_allclose(low, [-0.01, -0.21, -0.01, -0.01])
    low, high = shaded["plain band + floor"]
    np.testing.assert_allclose(high, [0.01, 0.06, 0.01, 0.01])
    # Without an allowance the plain band is the judged one, drawn once.
    shaded.clear()
    plot_case(result, runs, compare(result, runs), tmp_path)
    assert list(shaded) == ["band + floor"]
    np.testing.assert_allclose(shaded["band + floor"][1], [0.01, 0.06, 0.01, 0.01])


def test_band_wraps_angles_and_picks_the_closest_pair_without_sim_04():
    yaw = {
        "01": np.array([179.9, 179.95]),
        "02": np.array([-179.9, -179.98]),  # across +-180 from tool 01: 0.2 and 0.07 deg apart
        "03": np.array([170.0, 175.0]),
    }
    runs = {tool: _run(tool, {"eulerAngle_deg_Yaw": values}) for tool, values in yaw.items()}
    verdict = compare(_result({"eulerAngle_deg_Yaw": np.array([-179.95, 179.99])}), runs)
    yaw_verdict = verdict.variables["eulerAngle_deg_Yaw"]
    assert yaw_verdict.tools == ("01", "02")
    assert yaw_verdict.max_error == 0.0
    assert yaw_verdict.max_spread == pytest.approx(0.2)


def test_allowance_widens_sim_05_and_takes_our_range_over_the_frame():
    a = np.array([0.0, 1.0, 2.0, 3.0])  # sim_04
    b = np.array([0.0, 1.1, 2.0, 3.0])  # sim_05
    runs = {"04": _run("04", {"altitudeMsl_ft": a}), "05": _run("05", {"altitudeMsl_ft": b})}
    ours = np.array([0.0, 1.3, 2.5, 3.0])
    result = _result({"altitudeMsl_ft": ours})
    plain = compare(result, runs).variables["altitudeMsl_ft"]
    assert plain.max_error == pytest.approx(0.5) and plain.max_error_without_allowance is None
    # sim_05 uncertain by 0.15 at t = 0.1 s: its edge moves to 1.25, 0.05 ft short of ours.
    widening = {"05": {"altitudeMsl_ft": np.array([0.0, 0.15, 0.0, 0.0])}}
    widened = compare(result, runs, ReferenceAllowance(widening=widening))
    verdict = widened.variables["altitudeMsl_ft"]
    assert verdict.max_error == pytest.approx(0.5)  # t = 0.2 s is not widened
    assert verdict.max_error_without_allowance == pytest.approx(0.5)
    assert verdict.max_widening == pytest.approx(0.15)
    assert widened.as_dict()["variables"]["altitudeMsl_ft"]["max_widening"] == 0.15
    # Our range over one frame either side of each row: at 0.2 s down to 2.004 (0.004 out).
    result.neighbourhood = {
        "altitudeMsl_ft": np.array(
            [[np.nan, 0.0, 0.0], [1.29, 1.3, 1.32], [2.004, 2.5, 2.9], [3.0, 3.0, np.nan]]
        )
    }
    framed = compare(result, runs, ReferenceAllowance(widening=widening))
    assert framed.variables["altitudeMsl_ft"].max_error == pytest.approx(0.04)  # at 0.1 s
    assert framed.variables["altitudeMsl_ft"].worst_time_s == pytest.approx(0.1)
    assert not framed.passed
    widening["05"]["altitudeMsl_ft"][1] = 0.2
    assert compare(result, runs, ReferenceAllowance(widening=widening)).passed
    # Without the neighbourhood only the widening counts.
    rows_only = ReferenceAllowance(widening=widening, use_neighbourhood=False)
    assert compare(result, runs, rows_only).variables["altitudeMsl_ft"].max_error == 0.5


def test_sim_05_integrates_the_body_rates_with_adams_bashforth(nesc_dir):
    # Case 2 (torque-free tumble, identical models): sim_05's body rates are AB2's, started with
    # one Euler step, at 500 Hz, to the last digit; RK4 (converged) is up to 5e-5 deg/s away.
    case = case_definition("02")
    runs = load_references(case, nesc_dir)
    for integrator, dt, low, high in (("ab2", 0.002, 0.0, 1e-12), ("rk4", 0.01, 3e-5, 6e-5)):
        result = case_flight(case, nesc_dir, dt=dt, integrator=integrator).run()
        rows = np.rint(result.times / 0.1).astype(np.int64)
        worst = max(
            np.nanmax(np.abs(result.columns[c] - values_on_rows(runs["05"], c, rows)))
            for c in (f"bodyAngularRateWrtEi_deg_s_{axis}" for axis in ("Roll", "Pitch", "Yaw"))
        )
        assert low <= worst <= high, (integrator, worst)
    with pytest.raises(ValueError, match="integrator must be"):
        case_flight(case, nesc_dir, integrator="euler")


def test_sim_05_propagates_eci_velocity_and_a_buss_quaternion(nesc_dir):
    # Case 2 at sim_05's 500 Hz: AB2 of our own state (ECEF, body-axis velocity, body-from-ECEF
    # quaternion) has sim_05's body rates but not its attitude, velocity or altitude; AB2 of
    # ECI velocity, the trapezoid of old and new ECI velocity for position and Buss' second-order
    # quaternion step (highalpha.validation.nesc.emulation) have all of them.
    case = case_definition("02")
    runs = load_references(case, nesc_dir, EARTH_RATE)
    columns = {
        "eulerAngle_deg_Roll": (1e-8, 1e-4),
        "eulerAngle_deg_Yaw": (1e-8, 2e-4),
        "altitudeMsl_ft": (1e-7, 5e-3),
        "eiVelocity_ft_s_Z": (1e-10, 1e-3),
        "bodyAngularRateWrtEi_deg_s_Yaw": (1e-12, 0.0),
    }
    emulation = sim05_emulation(case_flight(case, nesc_dir), frame_s=0.002)
    own_ab2 = case_flight(case, nesc_dir, dt=0.002, integrator="ab2").run()
    rows = np.rint(emulation.times / 0.1).astype(np.int64)
    for column, (emulated_within, own_ab2_beyond) in columns.items():
        sim05 = values_on_rows(runs["05"], column, rows)
        gap = np.nanmax(np.abs(wrapped_difference(column, emulation.columns[column], sim05)))
        assert gap < emulated_within, (column, gap)
        own = np.nanmax(np.abs(wrapped_difference(column, own_ab2.columns[column], sim05)))
        assert own >= own_ab2_beyond, (column, own)
    with pytest.raises(ValueError, match="whole number"):
        sim05_emulation(case_flight(case, nesc_dir), duration_s=1.05)


def test_floors_for_rates_and_moments_are_sim_05s_jitter_in_the_circles(nesc_dir):
    def jitter(name: str, column: str) -> np.ndarray:
        run = load_references(case_definition(name), nesc_dir)["05"]
        keep = (run.columns["time"] > 60.0) & (run.columns["time"] < 179.95)
        x = run.columns[column][keep]
        return np.abs(x[1:-1] - 0.5 * (x[:-2] + x[2:]))

    rolling = jitter("16", "aero_bodyMoment_ftlbf_L")
    assert np.median(rolling) == pytest.approx(0.38, abs=0.01)
    assert rolling.max() == pytest.approx(FLOORS["ftlbf"], rel=0.02)
    assert jitter("15", "aero_bodyMoment_ftlbf_L").max() == pytest.approx(1.03, abs=0.01)
    assert jitter("16", "bodyAngularRateWrtEi_deg_s_Roll").max() == pytest.approx(
        FLOORS["deg_s"], rel=0.02
    )
    # The pitching and yawing moments are smooth (what makes L noisy is sim_05's own).
    assert jitter("16", "aero_bodyMoment_ftlbf_M").max() < 0.01


def test_reference_quirks_and_derived_columns(nesc_dir):
    case = case_definition("11")
    runs = load_references(case, nesc_dir)
    assert set(runs) == {"02", "04", "05"}
    # sim_05 repeats feVelocity_ft_s_Z; the first copy is kept and rows are the 0.1 s ones.
    assert runs["05"].rows[:3].tolist() == [0, 1, 2]
    # sim_04 has no altitude rate, true airspeed, dynamic pressure or ECEF position: they are
    # derived, and the derivation reproduces sim_05's own recorded columns.
    derived = derive_columns(runs["05"], EARTH_RATE)
    assert derived.derived == ()
    sim05 = runs["05"].columns
    stripped = {
        k: v
        for k, v in sim05.items()
        if k not in ("altitudeRateWrtMsl_ft_min", "trueAirspeed_nmi_h", "dynamicPressure_lbf_ft2")
        and not k.startswith("gePosition")
    }
    rebuilt = derive_columns(
        ReferenceRun.of("05", runs["05"].rows, stripped, Path("x")), EARTH_RATE
    )
    assert set(rebuilt.derived) == {
        "altitudeRateWrtMsl_ft_min",
        "trueAirspeed_nmi_h",
        "dynamicPressure_lbf_ft2",
        "gePosition_ft_X",
        "gePosition_ft_Y",
        "gePosition_ft_Z",
    }
    for name in ("altitudeRateWrtMsl_ft_min", "trueAirspeed_nmi_h", "dynamicPressure_lbf_ft2"):
        np.testing.assert_allclose(rebuilt.columns[name], sim05[name], rtol=1e-5, atol=1e-3)
    for axis in "XYZ":
        np.testing.assert_allclose(
            rebuilt.columns[f"gePosition_ft_{axis}"], sim05[f"gePosition_ft_{axis}"], atol=0.01
        )
    with_derived = load_references(case, nesc_dir, EARTH_RATE)
    assert "trueAirspeed_nmi_h" in with_derived["04"].derived


@pytest.mark.parametrize("name", BALLISTIC)
def test_ballistic_case_passes(name, nesc_dir):
    case = case_definition(name)
    flight = case_flight(case, nesc_dir)
    result = flight.run()
    assert result.times[-1] == pytest.approx(case.duration_s)
    comparison = compare(result, load_references(case, nesc_dir, float(flight.params[2])))
    assert len(comparison.variables) == 36
    failures = {n: comparison.variables[n].max_error for n in comparison.failures}
    assert comparison.passed, failures
    # The preferred pair is used for every column (derived ones included).
    assert {v.tools for v in comparison.variables.values()} == {("04", "05")}


def test_dropped_sphere_matches_sim_04_and_sim_05_to_their_digits(nesc_dir):
    case = case_definition("01")
    result = case_flight(case, nesc_dir).run()
    runs = load_references(case, nesc_dir)
    for tool in ("04", "05"):
        run = runs[tool]
        rows = run.rows[run.rows <= 300]
        values = run.columns["altitudeMsl_ft"][: rows.size]
        np.testing.assert_allclose(result.columns["altitudeMsl_ft"][rows], values, atol=1e-5)
    assert result.columns["altitudeMsl_ft"][-1] == pytest.approx(15_598.904352, abs=1e-5)
    # No aerodynamics: the attitude does not move relative to inertial space.
    np.testing.assert_array_equal(result.columns["bodyAngularRateWrtEi_deg_s_Roll"], 0.0)


def test_cannonball_drag_against_closed_form_at_launch(nesc_dir):
    # Case 9 at t = 0: drag = qbar S CD along -V, qbar = rho V^2 / 2 with the US 1976 sea level.
    from highalpha.dynamics.atmosphere import us1976

    result = case_flight(case_definition("09"), nesc_dir).run(0.1)
    speed = np.hypot(1000.0, 1000.0)
    density = float(us1976(0.0, "US").density)
    assert density == pytest.approx(0.0023769, rel=1e-5)  # the standard's 1.225 kg/m^3
    drag = 0.5 * density * speed**2 * 0.1963495 * 0.1
    assert result.columns["dynamicPressure_lbf_ft2"][0] == pytest.approx(
        0.5 * density * speed**2, rel=1e-12
    )
    force = np.hypot(
        result.columns["aero_bodyForce_lbf_X"][0], result.columns["aero_bodyForce_lbf_Z"][0]
    )
    assert force == pytest.approx(drag, rel=1e-9)


def test_case_3_damping_sees_the_unlimited_airspeed(nesc_dir):
    # At 0.01 s (V = 0.32 ft/s) sim_05's roll damping moment is -3.0521e-7 ft lbf, what
    # brick_aero.dml's damping gives without its 0.5 ft/s airspeed floor (with it: -1.95e-7).
    # One step of the simulator itself, with the case's DAVE-ML vehicle.
    flight = case_flight(case_definition("03"), nesc_dir)
    start, earth = flight.start(), flight.earth
    history = simulate(flight.vehicle, start, flight.inputs, duration=0.01, dt=0.01, earth=earth)
    assert history.channels["L_aero"][1] == pytest.approx(-3.052134e-7, rel=1e-5)
    assert history.units["L_aero"] == "ft*lbf" and history.states().shape == (2, 14)
    # What belongs to a run is checked: a planet, DAVE-ML inputs, a window within the rows.
    with pytest.raises(SimulationError, match="planet"):
        simulate(flight.vehicle, start, flight.inputs, duration=0.01, dt=0.01)
    with pytest.raises(SimulationError, match="DaveMLInputs"):
        simulate(flight.vehicle, start, [], duration=0.01, dt=0.01, earth=earth)
    with pytest.raises(SimulationError, match="record_window"):
        simulate(flight.vehicle, start, DaveMLInputs(), dt=0.01, record_window=1, earth=earth)


def test_command_json_plot_and_exit_codes(capsys, tmp_path, nesc_dir):
    assert nesc_command("1", as_json=True, data_dir=nesc_dir) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["case"] == "01" and payload["passed"] is True
    assert payload["variables"]["altitudeMsl_ft"]["allowed"] == 0.01
    assert payload["variables"]["altitudeMsl_ft"]["max_error"] <= 1e-5
    assert payload["real_time_factor"] > 0.0  # speed: benchmarks/bench_nesc.py
    assert nesc_command("7", plot=True, data_dir=nesc_dir, output_dir=tmp_path) == 0
    out = capsys.readouterr().out
    assert "NESC case 07" in out and "PASS" in out
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert "nesc_07_position.png" in pngs and len(pngs) == 7
    assert all((tmp_path / p).stat().st_size > 10_000 for p in pngs)
    assert nesc_command("14", data_dir=nesc_dir) == 2
    assert "unknown NESC case" in capsys.readouterr().err
    assert nesc_command("1", data_dir=tmp_path) == 2
    assert "not found" in capsys.readouterr().err
