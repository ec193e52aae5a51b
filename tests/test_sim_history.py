"""Histories: exact replay of recorded surfaces, files, AeroState, and every channel's meaning.

The channels of a simulated history are checked against independent evaluations: the
aerodynamic model evaluated on the history's AeroState, the engine's thrust tables, the
accelerometer formula of :mod:`highalpha.dynamics.rigid_body`, the US 1976 atmosphere.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from highalpha.dynamics.atmosphere import us1976
from highalpha.dynamics.rigid_body import specific_force_at_point
from highalpha.sim import (
    Doublet,
    History,
    HistoryError,
    SimulationError,
    SimulationWarning,
    f16,
    read_history,
    replay,
    simulate,
    simulate_batch,
    trim,
)

KT = 6076.115485564304 / 3600.0
SENSOR = (12.0, 0.5, -1.5)  # an accelerometer ahead of, right of and above the reference point


@pytest.fixture(scope="module")
def vehicle():
    return f16(sensor_position_ft=SENSOR)


@pytest.fixture(scope="module")
def start(vehicle):
    return trim(vehicle, 10_000.0, 400.0 * KT)


@pytest.fixture(scope="module")
def flight(vehicle, start) -> History:
    inputs = [
        Doublet("pitch_force", 0.5, width=0.7, amplitude=30.0),
        Doublet("roll_force", 2.5, width=0.6, amplitude=30.0),
        Doublet("pedal_force", 4.0, width=0.5, amplitude=120.0),
        Doublet("throttle", 1.0, width=2.0, amplitude=0.1),
    ]
    return simulate(vehicle, start, inputs, duration=6.0)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_replay_of_recorded_surfaces_is_exact(tmp_path, vehicle, flight, suffix) -> None:
    path = flight.write(tmp_path / f"flight{suffix}")
    recorded = read_history(path)
    assert recorded.units["alpha"] == "deg" and recorded.units["p"] == "rad/s"
    assert recorded.metadata["dt_s"] == pytest.approx(1.0 / 120.0)
    np.testing.assert_array_equal(recorded.frame.to_numpy(), flight.frame.to_numpy())
    again = replay(vehicle, recorded)
    assert again.metadata["mode"] == "surfaces"
    columns = [
        c
        for c in flight.channels
        if not (c.startswith("fcs.") or c.endswith("_force")) and not c.endswith("_cmd")
    ]
    np.testing.assert_array_equal(again.frame[columns].to_numpy(), flight.frame[columns].to_numpy())


def test_replay_of_recorded_pilot_inputs_through_the_fcs(vehicle, start, flight) -> None:
    again = replay(vehicle, flight, kind="pilot", start=start)
    assert again.metadata["mode"] == "pilot"
    np.testing.assert_array_equal(again.frame.to_numpy(), flight.frame.to_numpy())


@pytest.mark.parametrize("method", ["rk4", "ab2"])
def test_batch_runs_equal_single_runs(vehicle, start, method) -> None:
    # Every vehicle of a lockstep group, whatever the grouping (even, uneven, one group, one by
    # one, the default), gives exactly its single run: every channel and component, every step.
    inputs = [
        Doublet("pitch_force", 0.5, width=0.5, amplitude=20.0),
        Doublet("roll_force", 1.0, width=0.4, amplitude=25.0),
    ]
    heavy = vehicle.with_mass(weight=24_000.0)
    no_roll_cas = vehicle.with_fcs(roll_on=False)
    vehicles = [vehicle, heavy, no_roll_cas] * 3 + [vehicle]
    singles = {
        id(v): simulate(v, start, inputs, duration=2.0, method=method).frame.to_numpy()
        for v in (vehicle, heavy, no_roll_cas)
    }
    for group_size in (None, 1, 3, 4, 10):
        batch = simulate_batch(
            vehicles,
            start,
            inputs,
            duration=2.0,
            components=True,
            method=method,
            group_size=group_size,
        )
        for v, history in zip(vehicles, batch, strict=True):
            np.testing.assert_array_equal(history.frame.to_numpy(), singles[id(v)])
    # the heavier aircraft started from the light one's trim: it sinks
    assert batch[1]["altitude"][-1] < batch[0]["altitude"][-1] - 1.0
    with pytest.raises(SimulationError, match="share one aerodynamic model"):
        simulate_batch([vehicle, f16()], start, inputs, duration=1.0)


def test_a_run_that_fails_leaves_its_lockstep_group_alone(vehicle, start) -> None:
    good = start.initial_condition(1.0 / 120.0, vehicle)
    state = good.state.copy()
    state[2] = 16_380.0  # 24 ft above the bottom of the US 1976 atmosphere (-16,404 ft) ...
    state[5] = 320.0  # ... and sinking at about 300 ft/s: no air data after 0.1 s
    bad = dataclasses.replace(good, state=state, description="sinking out of the atmosphere")
    inputs = [Doublet("pitch_force", 0.2, width=0.3, amplitude=20.0)]
    with pytest.warns(SimulationWarning, match="stopped"):
        batch = simulate_batch(
            vehicle, [good, bad, good], inputs, duration=1.0, components=True, group_size=3
        )
    with pytest.warns(SimulationWarning, match="stopped"):
        bad_alone = simulate(vehicle, bad, inputs, duration=1.0)
    good_alone = simulate(vehicle, good, inputs, duration=1.0)
    assert batch[0].completed and batch[2].completed and not batch[1].completed
    frame = batch[1].frame
    stopped = int(np.flatnonzero(frame["alpha"].isna().to_numpy())[0])
    assert 0 < stopped < 20 and frame.iloc[stopped:].isna().all().all()
    assert batch[1].metadata["status"] == bad_alone.metadata["status"]
    np.testing.assert_array_equal(frame.to_numpy(), bad_alone.frame.to_numpy())
    for k in (0, 2):
        np.testing.assert_array_equal(batch[k].frame.to_numpy(), good_alone.frame.to_numpy())


def test_batch_with_different_inputs_per_vehicle(vehicle, start) -> None:
    # Columns are merged over the batch: a vehicle without a channel gets a neutral column
    # (zero increment, or its own trim value for absolute recorded channels).
    time = np.arange(0.0, 2.0 + 1e-9, 0.01)
    recorded = pd.DataFrame({"time": time, "throttle": np.where(time > 0.5, 0.9, start.throttle)})
    inputs = [
        [Doublet("pitch_force", 0.5, width=0.5, amplitude=20.0)],
        [Doublet("roll_force", 0.5, width=0.5, amplitude=20.0)],
        recorded,
        None,
    ] * 2
    batch = simulate_batch(vehicle, start, inputs, duration=2.0, components=False, group_size=4)
    for k in range(4):
        alone = simulate(vehicle, start, inputs[k], duration=2.0, components=False)
        np.testing.assert_array_equal(batch[k].frame.to_numpy(), alone.frame.to_numpy())
        np.testing.assert_array_equal(batch[k + 4].frame.to_numpy(), alone.frame.to_numpy())
    assert batch[2]["throttle"][-1] == 0.9 and batch[3]["throttle"][-1] == start.throttle


def test_components_and_totals_match_the_model(vehicle, flight) -> None:
    state = flight.to_aero_state()
    result = vehicle.model.evaluate(**state.model_inputs(vehicle.model.inputs))
    for key in vehicle.component_keys:
        coefficient, name = key.split(".", 1)
        np.testing.assert_allclose(
            flight[key], result.components[coefficient][name], rtol=0, atol=1e-12, err_msg=key
        )
    for coefficient in ("CX", "CY", "CZ", "Cl", "Cm", "Cn"):
        np.testing.assert_allclose(
            flight[coefficient], result.total[coefficient], rtol=0, atol=1e-12
        )
    stability = result.stability_axes()
    np.testing.assert_allclose(flight["CL"], stability["CL"], atol=1e-12)
    np.testing.assert_allclose(flight["CD"], stability["CD"], atol=1e-12)


def test_forces_air_data_and_thrust(vehicle, flight) -> None:
    f = flight.frame
    atmosphere = us1976(f["altitude"].to_numpy(), units="US")
    np.testing.assert_allclose(f["rho"], atmosphere.density, rtol=1e-12)
    np.testing.assert_allclose(f["mach"], f["V"] / atmosphere.speed_of_sound, rtol=1e-12)
    np.testing.assert_allclose(f["qbar"], 0.5 * atmosphere.density * f["V"] ** 2, rtol=1e-12)
    qs = f["qbar"] * 300.0
    np.testing.assert_allclose(f["X_aero"], qs * f["CX"], rtol=1e-12)
    np.testing.assert_allclose(f["Z_aero"], qs * f["CZ"], rtol=1e-12)
    np.testing.assert_allclose(f["L_aero"], qs * 30.0 * f["Cl"], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(f["M_aero"], qs * 11.32 * f["Cm"], rtol=1e-12, atol=1e-9)
    engine = vehicle.engine
    np.testing.assert_allclose(
        f["thrust"], engine.thrust(f["power"], f["altitude"], f["mach"]), rtol=1e-12
    )
    # nz = -(Z_aero + Z_thrust) / W at the c.g.
    np.testing.assert_allclose(f["nz"], -(f["Z_aero"] + f["Z_thrust"]) / 20_500.0, rtol=1e-12)
    # the throttle doublet moved the power level with the Stevens and Lewis lag
    assert np.ptp(f["power"]) > 3.0 and np.ptp(f["thrust"]) > 500.0
    assert f["vtas_kt"].iloc[0] == pytest.approx(400.0)
    # calibrated airspeed below true at altitude; equivalent from the density ratio
    np.testing.assert_allclose(
        f["veas_kt"], f["vtas_kt"] * np.sqrt(f["rho"] / 0.0023768924), rtol=1e-7
    )
    assert (f["vcas_kt"] < f["vtas_kt"]).all() and (f["vcas_kt"] > f["veas_kt"]).all()


def test_accelerations_at_the_sensor(vehicle, flight) -> None:
    f = flight.frame
    arm = np.asarray(SENSOR) - vehicle.cg_position_ft()
    for k in range(0, len(f), 37):
        row = f.iloc[k]
        expected = specific_force_at_point(
            row[["ax", "ay", "az"]].to_numpy(float),
            row[["p", "q", "r"]].to_numpy(float),
            row[["pdot", "qdot", "rdot"]].to_numpy(float),
            arm,
        )
        np.testing.assert_allclose(
            row[["ax_sensor", "ay_sensor", "az_sensor"]].to_numpy(float),
            expected,
            rtol=1e-12,
            atol=1e-12,
        )
    assert np.abs(f["nz_sensor"] - f["nz"]).max() > 0.01  # the sensor is not at the c.g.


def test_kinematic_channels(flight) -> None:
    f = flight.frame
    u, v, w = (f[c].to_numpy() for c in ("u", "v", "w"))
    np.testing.assert_allclose(f["V"], np.sqrt(u * u + v * v + w * w), rtol=1e-13)
    np.testing.assert_allclose(np.radians(f["alpha"]), np.arctan2(w, u), rtol=1e-13)
    # alpha_dot from the derivative agrees with a finite difference of alpha
    dt = 1.0 / 120.0
    central = (f["alpha"].to_numpy()[2:] - f["alpha"].to_numpy()[:-2]) / (2 * dt)
    assert np.abs(central - f["alpha_dot"].to_numpy()[1:-1]).max() < 0.2
    climb = -np.gradient(f["state.down_ft"].to_numpy(), dt)
    assert np.abs(climb[1:-1] - f["hdot"].to_numpy()[1:-1]).max() < 0.05
    assert math.isclose(f["weight"].iloc[0], 20_500.0)


def test_integrator_options_agree(vehicle, start) -> None:
    inputs = [Doublet("pitch_force", 0.5, width=0.5, amplitude=20.0)]
    reference = simulate(vehicle, start, inputs, duration=3.0, components=False)
    exact_stages = simulate(
        vehicle, start, inputs, duration=3.0, components=False, stage_rule="exact"
    )
    multistep = simulate(vehicle, start, inputs, duration=3.0, components=False, method="ab2")
    fine = simulate(
        vehicle, start, inputs, duration=3.0, components=False, dt=1.0 / 480.0, record_every=4
    )
    # (the 480 Hz run also samples the FCS at 480 Hz: a slightly different discrete controller)
    for other, tolerance in ((exact_stages, 2e-3), (multistep, 0.05), (fine, 0.01)):
        assert np.abs(other["alpha"] - reference["alpha"]).max() < tolerance
    # RK4 at 120 Hz is closer to the 480 Hz run than AB2 is
    rk4_error = np.abs(fine["q"] - reference["q"]).max()
    ab2_error = np.abs(fine["q"] - multistep["q"]).max()
    assert rk4_error < ab2_error


def test_history_errors(tmp_path, flight) -> None:
    with pytest.raises(ValueError, match="no channel 'gamma_dot'"):
        flight["gamma_dot"]
    with pytest.raises(ValueError, match=r"write \.csv or \.parquet"):
        flight.write(tmp_path / "x.json")
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="no 'time' column"):
        read_history(tmp_path / "bad.csv")


def test_a_bad_cell_is_named_by_file_column_and_place(tmp_path) -> None:
    frame = pd.DataFrame({"time": [0.0, 0.1, 0.2], "alpha": ["1.0", "1.1", "high"]})
    parquet = tmp_path / "h.parquet"
    frame.to_parquet(parquet)
    with pytest.raises(HistoryError, match=r"h\.parquet: column 'alpha', row 2: 'high' is not"):
        read_history(parquet)
    # an empty cell is a missing value (NaN), not an error
    csv = tmp_path / "h.csv"
    csv.write_text("time,alpha,q\n0,1.0,\n0.1,1.1,0.2\n")
    history = read_history(csv)
    assert history.channels["q"].dtype == np.float64 and np.isnan(history.channels["q"][0])
