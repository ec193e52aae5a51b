"""TimeHistory: construction checks, access, selection, conversions, plots and files.

References are the arrays the histories are built from (what comes back must be them, to the bit)
and the files' own bytes read with pyarrow and pandas directly.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from matplotlib.figure import Figure

import highalpha
from highalpha.flight import FlightRecord, read_record
from highalpha.sim import History, read_history
from highalpha.timehistory import (
    ChannelNotFoundError,
    TimeHistory,
    TimeHistoryError,
    read_time_history,
)

BUNDLED_POINT = (
    Path(highalpha.__file__).parent / "data" / "campaigns" / "vista_demo" / "F01" / "TP01"
)
N = 50


def history(rng: np.random.Generator) -> TimeHistory:
    time = np.arange(N) * 0.02
    awkward = rng.normal(size=N) * 10.0 ** rng.integers(-300, 300, N)  # every exponent
    awkward[[3, 4, 5, 6]] = [np.nan, np.inf, -0.0, 5e-324]  # NaN, inf, signed zero, subnormal
    return TimeHistory(
        channels={
            "time": time,
            "alpha": np.degrees(np.sin(time)),
            "odd": awkward,
            "valid": time < 0.5,
            "flags": np.arange(N, dtype=np.int64) * 3,
        },
        units={"time": "s", "alpha": "deg", "odd": "ft/s^2", "flags": "bits"},
        metadata={"run": "unit test", "dt_s": 0.02, "nested": {"a": [1, 2.5, None]}},
    )


def test_access_and_the_time_channel_first() -> None:
    h = TimeHistory(channels={"b": [1.0, 2.0], "time": [0.0, 1.0]}, units={"b": "lbf"})
    assert h.names == ("time", "b") and list(h) == ["time", "b"]
    assert len(h) == 2 and "b" in h and "c" not in h
    np.testing.assert_array_equal(h["b"], [1.0, 2.0])
    assert h.unit("b") == "lbf" and h.unit("time") == "1"  # no unit given: a pure number
    with pytest.raises(ChannelNotFoundError, match="no channel 'c' in the TimeHistory") as error:
        h["c"]
    assert isinstance(error.value, KeyError) and isinstance(error.value, ValueError)
    assert "\n" not in str(error.value)


@pytest.mark.parametrize(
    ("channels", "units", "message"),
    [
        ({"x": [1.0, 2.0]}, {}, "no 'time' channel"),
        ({"time": [0.0, 1.0], "x": [1.0]}, {}, "channel 'x' has 1 samples, 'time' has 2"),
        ({"time": [0.0, 1.0], "x": [[1.0], [2.0]]}, {}, r"channel 'x' is not 1-D \(shape"),
        ({"time": [0.0, 1.0]}, {"time": "fortnight^"}, "channel 'time': unknown unit"),
    ],
)
def test_malformed_histories_are_one_line_errors(channels, units, message) -> None:
    with pytest.raises(TimeHistoryError, match=message) as error:
        TimeHistory(channels=channels, units=units)
    assert "\n" not in str(error.value)


def test_selection_by_slice_mask_indices_and_time_window(rng: np.random.Generator) -> None:
    h = history(rng)
    part = h.select(slice(10, 20))
    assert len(part) == 10 and part.units == h.units and part.metadata == h.metadata
    np.testing.assert_array_equal(part["odd"], h["odd"][10:20])
    assert np.shares_memory(part["odd"], h["odd"])  # a slice is a view, not a copy
    mask = h["valid"]
    np.testing.assert_array_equal(h.select(mask)["time"], h["time"][mask])
    np.testing.assert_array_equal(h.select([0, 2, 49])["flags"], [0, 6, 147])
    window = h.window(0.1, 0.3)  # both ends included
    np.testing.assert_array_equal(window["time"], h["time"][5:16])
    np.testing.assert_array_equal(h.window(stop=0.04)["time"], h["time"][:3])
    with pytest.raises(TimeHistoryError, match="a row mask needs 50 values"):
        h.select(np.ones(3, bool))


def test_a_window_keeps_the_kind() -> None:
    flown = History(
        channels={"time": np.arange(5.0), "state.u_ft_s": np.arange(5.0) + 400.0},
        units={"state.u_ft_s": "ft/s"},
        metadata={"dt_s": 1.0},
        state_names=("u_ft_s",),
    )
    part = flown.window(1.0, 3.0)
    assert isinstance(part, History) and part.state_names == ("u_ft_s",)
    np.testing.assert_array_equal(part.states()[:, 0], [401.0, 402.0, 403.0])
    assert "frame" not in part.__dict__  # the DataFrame view is built when asked for, anew
    np.testing.assert_array_equal(part.frame["time"].to_numpy(), [1.0, 2.0, 3.0])


def test_pandas_and_xarray(rng: np.random.Generator) -> None:
    h = history(rng)
    frame = h.to_pandas()
    assert list(frame.columns) == list(h.names)
    for name in h.names:
        np.testing.assert_array_equal(frame[name].to_numpy(), h[name])
    dataset = h.to_xarray()
    np.testing.assert_array_equal(dataset["time"].to_numpy(), h.time)
    np.testing.assert_array_equal(dataset["odd"].to_numpy(), h["odd"])
    assert dataset["alpha"].attrs["units"] == "deg" and dataset["time"].attrs["units"] == "s"
    assert json.loads(dataset.attrs["metadata"]) == h.metadata


def test_plot_draws_the_chosen_channels_with_their_units(rng: np.random.Generator) -> None:
    h = history(rng)
    figure = h.plot(["alpha", "flags"], title="two channels")
    assert isinstance(figure, Figure)
    axes = figure.get_axes()
    assert [ax.get_ylabel() for ax in axes] == ["alpha [deg]", "flags [bits]"]
    np.testing.assert_array_equal(axes[0].lines[0].get_ydata(), h["alpha"])
    assert len(h.plot("alpha", figure=Figure()).get_axes()) == 1
    with pytest.raises(ChannelNotFoundError):
        h.plot(["nope"])


def test_plot_and_to_xarray_need_no_pyplot_and_import_xarray_lazily() -> None:
    code = (
        "import sys, numpy as np\n"
        "from highalpha.timehistory import TimeHistory\n"
        "assert 'xarray' not in sys.modules\n"
        "h = TimeHistory(channels={'time': np.arange(3.0), 'x': np.ones(3)})\n"
        "h.plot('x'); h.to_xarray()\n"
        "assert 'matplotlib.pyplot' not in sys.modules and 'xarray' in sys.modules\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_files_round_trip_exactly(rng: np.random.Generator, tmp_path, suffix) -> None:
    h = history(rng)
    path = h.write(tmp_path / f"h{suffix}")
    back = read_time_history(path)
    assert back.names == h.names and back.units == {n: h.unit(n) for n in h.names}
    assert back.metadata == h.metadata
    for name in h.names:
        np.testing.assert_array_equal(back[name], h[name], err_msg=name)
        assert back[name].dtype == h[name].dtype, name
    assert np.signbit(back["odd"][5]) and back["odd"][6] == 5e-324
    # the document is where the module docstring says, readable without this package
    if suffix == ".csv":
        document = json.loads((tmp_path / "h.units.json").read_text())
        np.testing.assert_array_equal(pd.read_csv(path)["alpha"].to_numpy(), h["alpha"])
    else:
        document = json.loads(pq.read_schema(path).metadata[b"highalpha"])
    assert document["format"] == "highalpha-time-history/1"
    assert document["units"]["odd"] == "ft/s^2" and document["metadata"]["dt_s"] == 0.02


def test_writing_refuses_to_replace_and_reading_names_the_problem(
    rng: np.random.Generator, tmp_path
) -> None:
    h = history(rng)
    h.write(tmp_path / "h.csv")
    (tmp_path / "other.csv").write_text("x\n1\n")
    before = (tmp_path / "h.csv").read_bytes()
    with pytest.raises(TimeHistoryError, match=r"h\.csv: exists; not overwriting"):
        h.select(slice(0, 3)).write(tmp_path / "h.csv")
    assert (tmp_path / "h.csv").read_bytes() == before
    h.select(slice(0, 3)).write(tmp_path / "h.csv", overwrite=True)
    assert len(read_time_history(tmp_path / "h.csv")) == 3
    with pytest.raises(TimeHistoryError, match=r"write \.csv or \.parquet, not '\.h5'"):
        h.write(tmp_path / "h.h5")
    with pytest.raises(TimeHistoryError, match="no 'time' column"):
        read_time_history(tmp_path / "other.csv")
    with pytest.raises(TimeHistoryError, match="no such file"):
        read_time_history(tmp_path / "missing.parquet")
    # another time column is read as time
    (tmp_path / "t.csv").write_text("# a comment line\nt,x\n0,1\n0.5,2\n")
    renamed = read_time_history(tmp_path / "t.csv", time_column="t")
    assert renamed.names == ("time", "x") and renamed.time[1] == 0.5


def test_histories_written_by_earlier_versions_still_read(tmp_path) -> None:
    # Earlier simulation histories kept units and metadata as pandas attributes.
    frame = pd.DataFrame({"time": [0.0, 0.5], "alpha": [2.0, 3.0], "state.u_ft_s": [400.0, 401]})
    frame.attrs = {
        "highalpha.units": {"time": "s", "alpha": "deg", "state.u_ft_s": "ft/s"},
        "highalpha.metadata": {"dt_s": 0.5},
        "highalpha.state_names": ["u_ft_s"],
    }
    frame.to_parquet(tmp_path / "old.parquet", index=False)
    old = read_history(tmp_path / "old.parquet")
    assert old.units["alpha"] == "deg" and old.metadata == {"dt_s": 0.5}
    assert old.state_names == ("u_ft_s",)
    np.testing.assert_array_equal(old["alpha"], [2.0, 3.0])


def test_bundled_campaign_files_read_as_time_histories() -> None:
    inputs = read_time_history(BUNDLED_POINT / "inputs.parquet")
    assert inputs.unit("pitch_force") == "lbf" and inputs.unit("dh") == "deg"
    stored = pd.read_parquet(BUNDLED_POINT / "inputs.parquet")
    np.testing.assert_array_equal(inputs["pitch_force"], stored["pitch_force"].to_numpy())
    truth = read_time_history(BUNDLED_POINT / "truth.parquet")
    assert truth.unit("qbar") == "lbf/ft^2" and truth.unit("alpha") == "deg"
    record = read_record(BUNDLED_POINT / "record.parquet")  # its channel-map convention
    assert isinstance(record, FlightRecord) and record.unit("q") == "rad/s"
    assert Path(record.info.source).name == "record.parquet" and record.info.flight == "F01"
    np.testing.assert_array_equal(record["q"], pd.read_parquet(record.info.source)["q"])
