"""Scripted test inputs (values on the clock) and recorded input files (validation, replay)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd
import pytest

from highalpha.sim import (
    Doublet,
    InputError,
    Multistep,
    Pulse,
    Ramp,
    RecordedInput,
    ScriptedInput,
    Step,
    Sweep,
    f16,
    simulate,
    trim,
)
from highalpha.sim.inputs import sample_times

DT = 1.0 / 120.0
TIME = sample_times(1200, DT)


def test_step_pulse_doublet_and_3211_on_the_clock() -> None:
    assert np.array_equal(
        Step("throttle", 1.0, amplitude=0.2).values(TIME), np.where(TIME >= 1.0 - 1e-9, 0.2, 0.0)
    )
    pulse = Pulse("pedal_force", 2.0, width=0.5, amplitude=-50.0).values(TIME)
    assert pulse[240:300].tolist() == [-50.0] * 60 and pulse[300] == 0.0 and pulse[239] == 0.0
    doublet = Doublet("pitch_force", 1.0, width=1.0, amplitude=20.0).values(TIME)
    assert (doublet[120:240] == 20.0).all() and (doublet[240:360] == -20.0).all()
    assert (doublet[:120] == 0.0).all() and (doublet[360:] == 0.0).all()
    m3211 = Multistep("roll_force", 1.0, width=0.5, amplitude=10.0).values(TIME)
    # 3-2-1-1 with a 0.5 s unit: +10 for 1.5 s, -10 for 1 s, +10, -10 for 0.5 s each
    edges = [120, 300, 420, 480, 540]
    expected = [10.0, -10.0, 10.0, -10.0]
    for (a, b), value in zip(itertools.pairwise(edges), expected, strict=True):
        assert (m3211[a:b] == value).all()
    assert (m3211[540:] == 0.0).all()


def test_ramp_and_sweeps() -> None:
    ramp = Ramp("pitch_force", 1.0, duration=4.0, amplitude=40.0).values(TIME)
    np.testing.assert_allclose(ramp, 40.0 * np.clip((TIME - 1.0) / 4.0, 0.0, 1.0))
    log = Sweep("da", 0.0, duration=10.0, amplitude=2.0, f_start_hz=0.2, f_end_hz=2.0)
    values = log.values(TIME)
    assert values[0] == 0.0 and np.abs(values).max() <= 2.0
    # zero crossings where the log-sweep phase 2 pi f0 (exp(r t) - 1)/r reaches k pi
    rate = math.log(10.0) / 10.0
    crossings = TIME[1 + np.flatnonzero(np.diff(np.signbit(values[1:])))]
    crossings = crossings[crossings < 9.95]  # the sweep ends at 10 s (back to zero)
    k = np.arange(1, crossings.size + 1)
    analytic = np.log(1.0 + k * rate / (2.0 * 0.2)) / rate
    assert crossings.size >= 15
    assert np.abs(crossings - analytic).max() <= DT
    lin = Sweep(
        "dh", 0.0, duration=10.0, amplitude=1.0, f_start_hz=0.5, f_end_hz=1.5, kind="linear"
    ).values(np.array([2.0]))
    assert lin[0] == pytest.approx(math.sin(2 * math.pi * (0.5 * 2.0 + 0.05 * 4.0)))


def test_scripted_inputs_on_one_channel_add() -> None:
    scripted = ScriptedInput(
        Step("pitch_force", 1.0, amplitude=5.0),
        Doublet("pitch_force", 1.0, width=1.0, amplitude=10.0),
    )
    table = scripted.table(TIME)
    assert table.inputs == ("pitch_force",) and table.unit("pitch_force") == "lbf"
    np.testing.assert_array_equal(table.time, TIME)
    assert table["pitch_force"][150] == 15.0 and table["pitch_force"][250] == -5.0


@pytest.mark.parametrize(
    ("signal", "message"),
    [
        (lambda: Step("stick", 1.0, amplitude=1.0), "unknown input channel 'stick'"),
        (lambda: Doublet("pitch_force", -1.0, amplitude=1.0), "start must be >= 0"),
        (lambda: Doublet("pitch_force", 1.0, width=0.0, amplitude=1.0), "width must be positive"),
        (lambda: Sweep("dh", 0.0, f_start_hz=-1.0), "f_start_hz must be positive"),
        (lambda: Ramp("dh", 0.0, duration=1.0, amplitude=float("nan")), "finite"),
    ],
)
def test_bad_scripted_inputs(signal, message) -> None:
    with pytest.raises(InputError, match=message):
        signal()


# --------------------------------------------------------------------------- recorded files
def pilot_frame(n: int = 50) -> pd.DataFrame:
    time = np.arange(n) * 0.05
    return pd.DataFrame({"time": time, "pitch_force": 10.0 * np.sin(time), "throttle": 0.3})


def write(frame: pd.DataFrame, path) -> str:
    frame.to_csv(path, index=False)
    return str(path)


def one_line(error: Exception) -> str:
    text = str(error)
    assert "\n" not in text
    return text


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda f: f.drop(columns="time"), "no 'time' column"),
        (lambda f: f.iloc[:1], "at least two rows"),
        (lambda f: f.assign(time=f["time"].to_numpy()[::-1]), "not strictly increasing at row 1"),
        (
            lambda f: f.assign(
                time=np.r_[f["time"].to_numpy()[:10], 0.3, f["time"].to_numpy()[11:]]
            ),
            r"not strictly increasing at row 10 \(0.3 s after 0.45 s\)",
        ),
        (
            lambda f: f.assign(pitch_force=np.r_[np.zeros(7), np.nan, np.zeros(42)]),
            "channel 'pitch_force' is NaN or infinite at row 7",
        ),
        (lambda f: f.assign(throttle=1.4), "throttle 1.4 at row 0 is outside 0..1"),
        (
            lambda f: f.assign(pitch_force="hard"),
            "column 'pitch_force', line 2: 'hard' is not a number",
        ),
        (
            lambda f: f.drop(columns=["pitch_force", "throttle"]).assign(foo=1.0),
            "no pilot input channel",
        ),
        (
            lambda f: f.assign(
                time=np.r_[f["time"].to_numpy()[:5], np.nan, f["time"].to_numpy()[6:]]
            ),
            "time is not finite at row 5",
        ),
    ],
)
def test_bad_pilot_input_files(tmp_path, mutate, message) -> None:
    path = write(mutate(pilot_frame()), tmp_path / "inputs.csv")
    with pytest.raises(InputError, match=message) as error:
        RecordedInput.from_file(path)
    assert str(path) in one_line(error.value)


def test_bad_surface_files_and_file_types(tmp_path) -> None:
    frame = pd.DataFrame({"time": [0.0, 1.0], "dh": [0.0, 1.0], "da": 0.0, "dr": 0.0})
    with pytest.raises(InputError, match=r"missing \['dlef', 'throttle'\]"):
        RecordedInput.from_file(write(frame, tmp_path / "s.csv"), kind="surfaces")
    with pytest.raises(InputError, match="surface channel 'dh' in a pilot-input replay"):
        RecordedInput.from_frame(
            frame.assign(pitch_force=0.0), kind="pilot", channels=["pitch_force", "dh"]
        )
    # a pilot replay of a table that also has surfaces (a history) uses the pilot columns only
    pilot = RecordedInput.from_frame(frame.assign(pitch_force=0.0), kind="pilot")
    assert pilot.inputs == ("pitch_force",)
    full = frame.assign(dlef=0.0, throttle=0.2, pitch_force=1.0)
    with pytest.raises(InputError, match="pilot channel 'pitch_force' in a surface replay"):
        RecordedInput.from_frame(full, kind="surfaces", channels=["dh", "pitch_force"])
    with pytest.raises(InputError, match="no such input file"):
        RecordedInput.from_file(tmp_path / "missing.csv")
    (tmp_path / "x.xlsx").write_text("nope")
    with pytest.raises(InputError, match="unknown input file type"):
        RecordedInput.from_file(tmp_path / "x.xlsx")
    record = RecordedInput.from_frame(full.drop(columns="pitch_force"))
    assert record.kind == "surfaces"
    with pytest.raises(InputError, match=r"covers 0\.\.1 s but the run needs up to 2 s"):
        record.table(np.array([0.0, 2.0]))


def test_recorded_pilot_input_drives_the_fcs(tmp_path) -> None:
    # A recorded stick time history (absolute values) replayed through the FCS gives the same
    # flight as the equivalent scripted increments (trim stick force is zero).
    vehicle = f16()
    start = trim(vehicle, 10_000.0, 600.0)
    time = np.arange(0, 4.0 + DT / 2, DT)
    doublet = Doublet("pitch_force", 1.0, width=1.0, amplitude=15.0)
    frame = pd.DataFrame(
        {"time": time, "pitch_force": doublet.values(time), "throttle": start.throttle}
    )
    path = tmp_path / "stick.parquet"
    frame.to_parquet(path)
    recorded = simulate(vehicle, start, str(path), duration=4.0, components=False)
    scripted = simulate(vehicle, start, [doublet], duration=4.0, components=False)
    assert recorded.metadata["mode"] == "pilot"
    np.testing.assert_array_equal(recorded.frame.to_numpy(), scripted.frame.to_numpy())
    assert np.ptp(recorded["nz"]) > 0.1
