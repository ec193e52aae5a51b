"""FlightRecord: reading every format, round trips, load checks, derivations, bad files.

The reference record is ``tests/data/flight/si_example.csv`` with its SI channel map (see
``test_extraction_units.py`` for how it was made).
"""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from highalpha.flight import (
    FlightRecord,
    MissingChannelError,
    OutputExistsError,
    RecordFileError,
    TimeAxisError,
    load_channel_map,
    read_record,
    sidecar_path,
)
from highalpha.identification import extract_coefficients

DATA = Path(__file__).parent / "data" / "flight"
CSV = DATA / "si_example.csv"
MAP = DATA / "si_example.yaml"


@pytest.fixture(scope="module")
def record():
    return read_record(CSV, MAP)


def digest(path: Path) -> tuple[str, int]:
    return hashlib.sha256(path.read_bytes()).hexdigest(), path.stat().st_mtime_ns


def assert_same_record(a: FlightRecord, b: FlightRecord) -> None:
    assert set(a.channels) == set(b.channels)
    for name in a.channels:
        np.testing.assert_array_equal(a.channels[name], b.channels[name], err_msg=name)
    assert a.constants.keys() == b.constants.keys()
    for name, value in a.constants.items():
        assert b.constants[name] == pytest.approx(value, rel=1e-15, abs=1e-300), name
    assert a.noise.keys() == b.noise.keys()
    for name in a.noise:
        np.testing.assert_allclose(a.noise[name], b.noise[name], rtol=1e-15, err_msg=name)
    assert a.derived == b.derived and a.defaulted == b.defaulted
    assert set(a.recorded) == set(b.recorded)
    for sensor in ("accelerometer", "alpha_vane", "beta_vane", "airspeed_probe"):
        np.testing.assert_allclose(
            a.sensors.position(sensor), b.sensors.position(sensor), rtol=1e-15
        )
    assert (a.info.aircraft, a.info.flight, a.info.test_point) == (
        b.info.aircraft,
        b.info.flight,
        b.info.test_point,
    )


def test_the_example_loads_with_provenance(record):
    assert len(record) == 41
    assert record.sample_rate == pytest.approx(100.0)
    assert record.info.flight == "FT-0001 (synthetic)"
    assert record.info.source == CSV and record.info.channel_map == MAP
    assert record.origin["q"] == "column 'Q_DPS' [deg/s]"
    assert record.origin["az"] == "column 'NZ_G' [g] x -1 + 0"
    assert record.origin["weight"].startswith("constant 10614.06")
    assert "rho(altitude) V^2 / 2" in record.derived["qbar"]
    assert record.defaulted == {"dlef": 0.0, "dsb": 0.0, "ram_drag": 0.0}
    assert all(mask.all() for mask in record.valid.values())
    assert "derived: qbar" in record.summary() or "qbar" in record.summary()


def test_loading_never_touches_the_files(tmp_path):
    data, mapping = tmp_path / "r.csv", tmp_path / "r.yaml"
    shutil.copy(CSV, data)
    shutil.copy(MAP, mapping)
    data.chmod(0o444)  # read-only files load
    mapping.chmod(0o444)
    before = digest(data), digest(mapping)
    read_record(data, mapping)
    assert (digest(data), digest(mapping)) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "r.yaml"]


@pytest.mark.parametrize("suffix", [".csv", ".parquet", ".h5", ".mat"])
def test_round_trip_through_every_format(record, tmp_path, suffix):
    path = record.write(tmp_path / f"copy{suffix}")
    assert sidecar_path(path).is_file()
    again = read_record(path)  # the sidecar map is found by name
    assert_same_record(record, again)
    # derived channels are derived again, not stored
    assert "qbar" not in again.recorded and "qbar" in again.derived
    if suffix != ".csv":
        sidecar_path(path).unlink()  # the map embedded in the file is enough
        assert_same_record(record, read_record(path))


def test_writing_refuses_to_overwrite(record, tmp_path):
    path = record.write(tmp_path / "once.parquet")
    before = digest(path)
    with pytest.raises(OutputExistsError, match=r"once\.parquet: exists; not overwriting"):
        record.write(path)
    assert digest(path) == before
    record.write(path, overwrite=True)
    assert_same_record(record, read_record(path))


def test_hdf5_group_compound_and_mat_struct_layouts(record, tmp_path):
    import h5py
    import scipy.io

    mapping = load_channel_map(MAP)
    columns = {
        spec.column: np.loadtxt(
            CSV, delimiter=",", skiprows=1, usecols=list(mapping.channels).index(name)
        )
        for name, spec in mapping.channels.items()
    }
    document = yaml.safe_load(MAP.read_text(encoding="utf-8"))

    grouped = tmp_path / "grouped.h5"
    with h5py.File(grouped, "w") as handle:
        group = handle.create_group("flight/daq")
        for name, values in columns.items():
            group.create_dataset(name, data=values.astype(np.float32).astype(np.float64))
    grouped_map = tmp_path / "grouped.yaml"
    grouped_map.write_text(yaml.safe_dump({**document, "file": {"group": "flight/daq"}}))
    assert len(read_record(grouped, grouped_map)) == 41

    compound = tmp_path / "compound.hdf5"
    table = np.zeros(41, dtype=[(name, "f8") for name in columns])
    for name, values in columns.items():
        table[name] = values
    with h5py.File(compound, "w") as handle:
        handle.create_dataset("samples", data=table)
    compound_map = tmp_path / "compound.yaml"
    compound_map.write_text(yaml.safe_dump({**document, "file": {"dataset": "samples"}}))
    assert_same_record(record, read_record(compound, compound_map))

    struct = tmp_path / "struct.mat"
    scipy.io.savemat(struct, {"daq": columns})
    struct_map = tmp_path / "struct.yaml"
    struct_map.write_text(yaml.safe_dump({**document, "file": {"variable": "daq"}}))
    assert_same_record(record, read_record(struct, struct_map))


def test_matlab_v73_files_are_read_as_hdf5(record, tmp_path):
    import h5py

    mapping = load_channel_map(MAP)
    frame = np.genfromtxt(CSV, delimiter=",", names=True)
    path = tmp_path / "v73.mat"
    with h5py.File(path, "w", userblock_size=512) as handle:
        for spec in mapping.channels.values():
            handle.create_dataset(spec.column, data=frame[spec.column])
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: test HDF5 schema 1.00 ."
    with open(path, "r+b") as stream:  # the v7.3 header: text, subsystem offset, version, 'IM'
        stream.write(header.ljust(116, b" ") + b"\0" * 8 + b"\x00\x02" + b"IM")
    assert_same_record(record, read_record(path, MAP))


def replace_line(tmp_path: Path, line_number: int, new_line: str | None) -> Path:
    lines = CSV.read_text(encoding="utf-8").splitlines()
    if new_line is None:
        del lines[line_number - 1]
    else:
        lines[line_number - 1] = new_line
    path = tmp_path / "edited.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def line(number: int) -> list[str]:
    return CSV.read_text(encoding="utf-8").splitlines()[number - 1].split(",")


def test_malformed_csv_names_file_and_line(tmp_path):
    path = replace_line(tmp_path, 7, ",".join(line(7) + ["9.0"]))
    with pytest.raises(RecordFileError, match=r"edited\.csv: malformed CSV \(line 7 has 18 "):
        read_record(path, MAP)
    path = replace_line(tmp_path, 9, ",".join(line(9)[:-2]))
    with pytest.raises(RecordFileError, match=r"line 9 has 15 fields, the header has 17"):
        read_record(path, MAP)
    path = replace_line(tmp_path, 12, "")
    with pytest.raises(RecordFileError, match=r"line 12 is blank"):
        read_record(path, MAP)


def test_non_numeric_cell_is_named(tmp_path):
    cells = line(11)
    cells[6] = "12.5deg"
    path = replace_line(tmp_path, 11, ",".join(cells))
    with pytest.raises(RecordFileError) as error:
        read_record(path, MAP)
    assert str(error.value).endswith("column 'Q_DPS', line 11: '12.5deg' is not a number")


def test_missing_column_and_bad_files(tmp_path):
    header = line(1)
    header[3] = "TAS_KT"
    path = replace_line(tmp_path, 1, ",".join(header))
    with pytest.raises(RecordFileError, match=r"column 'VTRUE_MS' not found; the file has"):
        read_record(path, MAP)
    duplicate = line(1)
    duplicate[4] = "AOA_DEG"
    path = replace_line(tmp_path, 1, ",".join(duplicate))
    with pytest.raises(RecordFileError, match="'AOA_DEG' appears more than once"):
        read_record(path, MAP)
    empty = tmp_path / "empty.csv"
    empty.write_text("", encoding="utf-8")
    with pytest.raises(RecordFileError, match="empty file"):
        read_record(empty, MAP)
    for suffix in (".parquet", ".h5", ".mat"):
        junk = tmp_path / f"junk{suffix}"
        junk.write_bytes(b"this is not a data file\n" * 20)
        with pytest.raises(RecordFileError, match=f"junk\\{suffix}: not a readable"):
            read_record(junk, MAP)
    with pytest.raises(RecordFileError, match=r"unknown data file type '\.xls'"):
        odd = tmp_path / "data.xls"
        odd.write_text("x", encoding="utf-8")
        read_record(odd, MAP)
    with pytest.raises(RecordFileError, match="no such data file"):
        read_record(tmp_path / "absent.csv", MAP)


def test_bad_units_in_the_map_name_the_channel(tmp_path):
    text = MAP.read_text(encoding="utf-8")
    for old, new, message in (
        (
            "alpha_vane: {column: AOA_DEG, unit: deg",
            "alpha_vane: {column: AOA_DEG, unit: m",
            "channels.alpha_vane: unit 'm' is a length, but alpha_vane needs an angle",
        ),
        (
            "q: {column: Q_DPS, unit: deg/s",
            "q: {column: Q_DPS, unit: dps",
            "channels.q: unknown unit 'dps'",
        ),
        (
            "thrust: {column: FN_N, unit: N",
            "thrust: {column: FN_N, unit: N*m",
            "channels.thrust: unit 'N*m' is a moment (or energy), but thrust needs a force",
        ),
    ):
        bad = tmp_path / "bad.yaml"
        bad.write_text(text.replace(old, new), encoding="utf-8")
        with pytest.raises(ValueError) as error:
            read_record(CSV, bad)
        assert message in str(error.value) and str(error.value).startswith(str(bad))
        assert "\n" not in str(error.value)


def test_duplicate_and_reversed_time_name_the_row(tmp_path):
    cells = line(8)
    cells[0] = line(7)[0]
    path = replace_line(tmp_path, 8, ",".join(cells))
    with pytest.raises(TimeAxisError) as error:
        read_record(path, MAP)
    assert "row 6 (t = 0.05 s) duplicates row 5 (t = 0.05 s)" in str(error.value)
    cells[0] = "0.02"
    path = replace_line(tmp_path, 8, ",".join(cells))
    with pytest.raises(TimeAxisError, match=r"row 6 \(t = 0.02 s\) goes back from row 5"):
        read_record(path, MAP)
    cells[0] = ""
    path = replace_line(tmp_path, 8, ",".join(cells))
    with pytest.raises(TimeAxisError, match="time is not finite at row 6"):
        read_record(path, MAP)


def test_gaps_dropouts_and_range_flags_are_reported_not_fixed(tmp_path):
    path = replace_line(tmp_path, 20, None)  # a sample missing after row 17
    lines = path.read_text(encoding="utf-8").splitlines()
    cells = lines[30 - 1].split(",")
    cells[6] = ""  # Q_DPS drop-out at data row 28 (line 30)
    cells[1] = "120.0"  # alpha vane outside -90..90: flagged, kept
    lines[30 - 1] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    record = read_record(path, MAP)
    assert len(record) == 40
    (gap,) = record.report.gaps
    assert (gap.row, gap.kind) == (17, "gap") and gap.duration == pytest.approx(0.02)
    (dropout,) = record.report.dropouts
    assert (dropout.quantity, dropout.first, dropout.last) == ("q", 28, 28)
    assert not record.valid["q"][28] and record.valid["q"].sum() == 39
    (flag,) = record.report.range_flags
    assert (flag.quantity, flag.first, flag.count, flag.maximum) == ("alpha_vane", 28, 1, 120.0)
    assert record["alpha_vane"][28] == 120.0 and not record.in_range["alpha_vane"][28]
    assert "gap after row 17" in str(record.report)
    assert "q: drop-out at row 28 (1 samples)" in str(record.report)


def us_record_channels(n=50):
    time = 0.02 * np.arange(n)
    zeros = np.zeros(n)
    return {
        "time": time,
        "alpha_vane": zeros + 5.0,
        "beta_vane": zeros,
        "p": zeros,
        "q": zeros,
        "r": zeros,
        "ax": zeros,
        "ay": zeros,
        "az": zeros - 32.174,
        "dh": zeros,
        "da": zeros,
        "dr": zeros,
        "thrust": zeros + 5000.0,
    }


SENSORS = {"accelerometer": [0, 0, 0], "alpha_vane": [15, 0, 0], "beta_vane": [15, 0, 0]}
MASS = {"weight": 20500.0, "xcg": 0.35, "Ixx": 9496.0, "Iyy": 55814.0, "Izz": 63100.0, "Ixz": 982.0}


def test_missing_required_channels_are_named_together():
    channels = us_record_channels()
    del channels["dh"], channels["az"]
    with pytest.raises(MissingChannelError) as error:
        FlightRecord.from_arrays(channels, SENSORS, constants={"xcg": 0.35}, flight="F1")
    text = str(error.value)
    assert "missing required az, dh, weight, Ixx, Iyy, Izz, Ixz" in text
    assert "V not recorded and not derivable (needs mach+altitude or qbar+altitude)" in text
    assert "qbar not recorded and not derivable (needs V+altitude)" in text
    assert "mass_properties_from: aircraft" in text
    assert "\n" not in text


def test_derived_channels_against_the_1976_standard_table():
    """US 1976 Table I at 10,000 m geometric: a = 299.53 m/s, rho = 0.41351 kg/m^3."""
    channels = us_record_channels()
    altitude_ft = 10_000.0 / 0.3048
    channels |= {"mach": np.full(50, 0.8), "altitude": np.full(50, altitude_ft)}
    record = FlightRecord.from_arrays(channels, SENSORS, constants=MASS, noise={"mach": 0.002})
    a = 299.53 / 0.3048
    rho = 0.41351 * 0.3048**3 / (0.45359237 / 0.3048 * 9.80665)  # slug/ft^3
    assert record["V"][0] == pytest.approx(0.8 * a, rel=2e-5)
    assert record["qbar"][0] == pytest.approx(0.5 * rho * (0.8 * a) ** 2, rel=5e-5)
    assert record.derived["V"].startswith("V = mach * a(altitude)")
    assert record.derived["qbar"].startswith("qbar = rho(altitude) V^2 / 2")
    # first-order noise: sigma_V = a sigma_M, sigma_qbar = rho V sigma_V
    assert record.noise["V"][0] == pytest.approx(a * 0.002, rel=2e-5)
    assert record.noise["qbar"][0] == pytest.approx(rho * 0.8 * a * a * 0.002, rel=5e-5)


def test_mass_properties_from_the_aircraft_are_noted():
    channels = us_record_channels()
    channels["qbar"] = np.full(50, 300.0)
    channels["V"] = np.full(50, 500.0)
    record = FlightRecord.from_arrays(
        channels, SENSORS, constants={"weight": 21_000.0}, mass_properties_from="aircraft"
    )
    assert record.constants["weight"] == 21_000.0  # given values win
    assert record.constants["Iyy"] == 55_814.0 and record.constants["Ixz"] == 982.0
    assert record.derived["Iyy"].startswith("aircraft data f16")
    assert "mach" not in record.channels  # no altitude: Mach is simply not available
    with pytest.raises(MissingChannelError, match="mach"):
        record.get("mach")


def test_aero_state_moves_the_vanes_to_the_cg():
    channels = us_record_channels()
    channels |= {"V": np.full(50, 400.0), "qbar": np.full(50, 150.0), "q": np.full(50, 0.2)}
    record = FlightRecord.from_arrays(channels, SENSORS, constants=MASS)
    state = record.aero_state()
    # nose-up rate with the vane 15 ft ahead: the vane sees the flow from below (alpha_v < alpha)
    expected = 5.0 + np.degrees(15.0 * 0.2 * np.cos(np.radians(5.0)) / 400.0)
    assert state.alpha[0] == pytest.approx(expected, abs=2e-3)
    assert state.beta[0] == pytest.approx(0.0, abs=1e-12)
    assert len(state) == 50 and np.all(state.valid)


def test_selected_rows_are_the_record_of_those_rows(tmp_path):
    # The reference: the same rows written as their own file and read again.
    path = replace_line(tmp_path, 20, None)  # a gap after row 17
    lines = path.read_text(encoding="utf-8").splitlines()
    cells = lines[30 - 1].split(",")
    cells[6] = ""  # q drop-out at row 28
    cells[1] = "120.0"  # alpha vane out of range at row 28
    lines[30 - 1] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    whole = read_record(path, MAP)
    part = whole.select(slice(10, 35))
    (tmp_path / "part.csv").write_text("\n".join([lines[0], *lines[11:36]]) + "\n")
    alone = read_record(tmp_path / "part.csv", MAP)
    assert_same_record(part, alone)
    for name in alone.channels:
        np.testing.assert_array_equal(part.valid[name], alone.valid[name], err_msg=name)
        np.testing.assert_array_equal(part.in_range[name], alone.in_range[name], err_msg=name)
    assert [(g.row, g.kind) for g in part.report.gaps] == [(7, "gap")]
    assert [(d.quantity, d.first) for d in part.report.dropouts] == [("q", 18)]
    assert [(f.quantity, f.first) for f in part.report.range_flags] == [("alpha_vane", 18)]
    # the nominal interval is the recording's, not re-estimated from the rows
    assert part.report.nominal_interval == whole.report.nominal_interval
    assert part.report.samples == 25 and len(part) == 25 and "q" in part and "Ixx" in part
    assert isinstance(part, FlightRecord) and part.label == whole.label


def test_extraction_in_chunks_equals_one_pass():
    # The streamed Overdrive extracts rows with a margin: inside it the slices are the same.
    n = 400
    t = 0.01 * np.arange(n)
    channels = us_record_channels(n) | {
        "time": t,
        "V": 400.0 + 5.0 * np.sin(t),
        "altitude": np.full(n, 10_000.0),
        "q": 0.1 * np.sin(3.0 * t),
        "p": 0.2 * np.cos(2.0 * t),
        "alpha_vane": 5.0 + 2.0 * np.sin(3.0 * t),
    }
    record = FlightRecord.from_arrays(channels, SENSORS, constants=MASS, noise={"q": 0.002})
    once = extract_coefficients(record)
    part = extract_coefficients(record.select(slice(100 - 32, 200 + 32)))
    inner = part.select(slice(32, 132))
    np.testing.assert_array_equal(inner.time, once.time[100:200])
    for name in once.names:
        np.testing.assert_array_equal(inner[name], once[name][100:200], err_msg=name)
