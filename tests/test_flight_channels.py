"""Quantity vocabulary, unit conversion and channel-map parsing.

Reference values are the exact definitions: 1 ft = 0.3048 m, 1 lb = 0.45359237 kg,
g0 = 9.80665 m/s^2, 1 kn = 1852 m/h; 1 slug = 1 lbf s^2/ft.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from highalpha.aircraft import bundled_aircraft, load_aircraft
from highalpha.flight import (
    QUANTITIES,
    REQUIRED,
    ChannelMapError,
    FlightRecord,
    UnitError,
    convert,
    load_channel_map,
    parse_channel_map,
    quantity_table,
    read_record,
)
from highalpha.state import UNITS

FT = 0.3048
LB = 0.45359237
G0 = 9.80665
LBF = LB * G0
SLUG = LBF / FT


def test_shared_quantities_use_the_aerostate_units():
    for name, unit in UNITS.items():
        if name in QUANTITIES:
            assert QUANTITIES[name].unit == unit, name
    for name in ("time", "V", "qbar", "p", "q", "r", "dh", "da", "dr", "thrust", "xcg"):
        assert name in QUANTITIES


def test_vocabulary_is_complete_and_consistent():
    required = {name for name, q in QUANTITIES.items() if q.requirement == REQUIRED}
    assert {
        "time",
        "alpha_vane",
        "beta_vane",
        "p",
        "q",
        "r",
        "ax",
        "ay",
        "az",
        "dh",
        "da",
        "dr",
        "weight",
        "xcg",
        "Ixx",
        "Iyy",
        "Izz",
        "Ixz",
    } == required
    for q in QUANTITIES.values():
        assert q.low < q.high, q.name
        if q.default is not None:
            assert q.low <= q.default <= q.high, q.name
        # every project unit converts to itself
        assert convert(1.5, q.unit, q.name) == pytest.approx(1.5)
    table = quantity_table()
    assert all(name in table for name in QUANTITIES)


@pytest.mark.parametrize(
    ("value", "unit", "quantity", "expected"),
    [
        (57.0, "deg/s", "p", math.radians(57.0)),
        (1.0, "rad/s", "q", 1.0),
        (2.0, "g", "az", 2 * G0 / FT),
        (-1.0, "G", "ax", -G0 / FT),
        (9.80665, "m/s^2", "ay", G0 / FT),
        (100.0, "m/s", "V", 100.0 / FT),
        (300.0, "knot", "V", 300.0 * 1852.0 / 3600.0 / FT),
        (300.0, "kts", "V", 300.0 * 1852.0 / 3600.0 / FT),
        (1000.0, "Pa", "qbar", 1000.0 * FT**2 / LBF),
        (350.0, "psf", "qbar", 350.0),
        (3000.0, "m", "altitude", 3000.0 / FT),
        (30.0, "%MAC", "xcg", 0.30),
        (0.31, "cbar", "xcg", 0.31),
        (10_000.0, "kg", "weight", 10_000.0 / LB),  # a mass for the weight: W = m g0
        (50_000.0, "N", "thrust", 50_000.0 / LBF),
        (10_000.0, "kg*m^2", "Ixx", 10_000.0 / (SLUG * FT**2)),
        (216.93, "kg*m^2/s", "engine_momentum", 216.93 / (SLUG * FT**2)),
        (0.2, "rad", "alpha_vane", math.degrees(0.2)),
        (75.0, "percent", "power", 75.0),
        (0.8, "1", "throttle", 0.8),
        (0.9, "", "mach", 0.9),
    ],
)
def test_conversion_to_project_units(value, unit, quantity, expected):
    assert convert(np.array([value]), unit, quantity)[0] == pytest.approx(expected, rel=1e-13)


@pytest.mark.parametrize(
    ("unit", "quantity", "message"),
    [
        ("ft", "alpha_vane", "unit 'ft' is a length, but alpha_vane needs an angle"),
        ("m", "V", "unit 'm' is a length, but V needs a speed"),
        ("1/s", "q", "unit '1/s' is a frequency, but q needs an angular rate"),
        ("deg", "mach", "unit 'deg' is an angle, but mach needs a pure number"),
        ("deg/s", "ax", "but ax needs an acceleration"),
        ("lbf", "qbar", "unit 'lbf' is a force, but qbar needs a pressure"),
        ("blorp", "V", "unknown unit 'blorp'"),
        ("m/", "V", "unknown unit 'm/'"),
    ],
)
def test_wrong_or_unknown_units_are_one_line_errors(unit, quantity, message):
    with pytest.raises(UnitError) as error:
        convert(1.0, unit, quantity)
    assert message in str(error.value)
    assert "\n" not in str(error.value)
    assert isinstance(error.value, ValueError)


def minimal_map(**changes):
    document = {
        "format": "highalpha-channel-map/1",
        "channels": {
            "time": {"column": "t", "unit": "s"},
            "alpha_vane": {"column": "aoa", "unit": "deg", "noise": 0.1},
        },
        "sensors": {"accelerometer": [0, 0, 0], "alpha_vane": [1, 0, 0], "beta_vane": [1, 0, 0]},
    }
    for key, value in changes.items():
        if value is None:
            document.pop(key, None)
        else:
            document[key] = value
    return document


def test_a_channel_map_parses_and_writes_back():
    document = minimal_map(
        constants={"weight": {"value": 9000, "unit": "kg", "noise": 10}},
        sensors={
            "unit": "in",
            "reference": "cg",
            "accelerometer": [12, 0, -6],
            "alpha_vane": [240, 0, 0],
            "beta_vane": [236, 0, 0],
            "beta_vane_kind": "flank",
        },
        sample_rate={"value": 64, "unit": "Hz"},
        flight="F-7",
    )
    mapping = parse_channel_map(document, "map.yaml")
    assert mapping.channels["alpha_vane"].noise == 0.1
    np.testing.assert_allclose(mapping.sensors.position("accelerometer"), [1.0, 0.0, -0.5])
    assert mapping.sensors.reference == "cg" and mapping.sensors.beta_vane_kind == "flank"
    assert mapping.sensors.position("airspeed_probe") is None
    assert mapping.sample_rate == 64.0 and mapping.flight == "F-7"
    again = parse_channel_map(yaml.safe_load(mapping.to_yaml()), "again")
    assert again.channels == mapping.channels and again.constants == mapping.constants
    np.testing.assert_allclose(again.sensors.position("alpha_vane"), [20.0, 0.0, 0.0])


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"format": "something/2"}, "format is 'something/2'"),
        ({"colour": "red"}, "unknown key 'colour'"),
        ({"channels": None}, "needs a 'channels' mapping"),
        (
            {"channels": {"angle of attack": {"column": "a", "unit": "deg"}}},
            "channels.angle of attack: not a quantity of the vocabulary",
        ),
        ({"channels": {"canard": {"column": "c", "unit": "zorkmid"}}}, "unknown unit 'zorkmid'"),
        ({"channels": {"time": {"column": "t"}}}, "channels.time: needs a 'unit'"),
        ({"channels": {"time": {"unit": "s"}}}, "channels.time: needs a 'column'"),
        ({"channels": {"time": {"column": "t", "unit": "s", "gain": 2}}}, "unknown key 'gain'"),
        (
            {
                "channels": {
                    "time": {"column": "t", "unit": "s"},
                    "p": {"column": "t", "unit": "rad/s"},
                }
            },
            "column 't' is already mapped to time",
        ),
        (
            {"channels": {"alpha_vane": {"column": "a", "unit": "ft"}}},
            "channels.alpha_vane: unit 'ft' is a length, but alpha_vane needs an angle",
        ),
        (
            {"channels": {"q": {"column": "q", "unit": "deg/s", "noise": -1}}},
            "channels.q.noise must not be negative",
        ),
        (
            {"channels": {"V": {"column": "v", "unit": "kts", "lag": -0.05}}},
            "channels.V.lag must not be negative",
        ),
        (
            {"channels": {"V": {"column": "v", "unit": "kts", "lag": "slow"}}},
            "channels.V.lag must be a finite number",
        ),
        ({"constants": {"p": {"value": 1, "unit": "rad/s"}}}, "not a quantity that can be held"),
        ({"constants": {"alpha_vane": {"value": 1, "unit": "deg"}}}, "can be held constant"),
        ({"constants": {"weight": {"value": "heavy", "unit": "lbf"}}}, "must be a finite number"),
        ({"sensors": None}, "needs a 'sensors' mapping"),
        (
            {"sensors": {"accelerometer": [0, 0, 0], "alpha_vane": [1, 0, 0]}},
            "sensors.beta_vane position is missing",
        ),
        (
            {"sensors": {"accelerometer": [0, 0], "alpha_vane": [1, 0, 0], "beta_vane": [1, 0, 0]}},
            "sensors.accelerometer must be [x, y, z]",
        ),
        (
            {
                "sensors": {
                    "unit": "deg",
                    "accelerometer": [0, 0, 0],
                    "alpha_vane": [1, 0, 0],
                    "beta_vane": [1, 0, 0],
                }
            },
            "sensors.unit",
        ),
        ({"mass_properties_from": "spreadsheet"}, "mass_properties_from must be 'aircraft'"),
        ({"file": {"format": "xlsx"}}, "file.format 'xlsx'"),
    ],
)
def test_bad_channel_maps_are_named(changes, message):
    with pytest.raises(ChannelMapError) as error:
        parse_channel_map(minimal_map(**changes), "flight.yaml")
    text = str(error.value)
    assert message in text
    assert text.startswith("flight.yaml")
    assert "\n" not in text


def test_a_channel_outside_the_vocabulary_passes_through_in_its_unit(tmp_path):
    # a canard the F-16 vocabulary does not know: kept as recorded (no conversion, no range)
    time = np.arange(50) * 0.02
    canard = np.linspace(-40.0, 40.0, 50)  # beyond any vocabulary surface range: not flagged
    channels = {
        "time": time, "alpha_vane": np.full(50, 5.0), "beta_vane": np.zeros(50),
        "V": np.full(50, 500.0), "p": np.zeros(50), "q": np.zeros(50), "r": np.zeros(50),
        "ax": np.zeros(50), "ay": np.zeros(50), "az": np.full(50, -32.174), "dh": np.zeros(50),
        "da": np.zeros(50), "dr": np.zeros(50), "altitude": np.full(50, 10_000.0),
        "canard": canard,
    }  # fmt: skip
    sensors = {"accelerometer": [0, 0, 0], "alpha_vane": [0, 0, 0], "beta_vane": [0, 0, 0]}
    constants = {"weight": 20_000.0, "xcg": 0.35, "Ixx": 1e4, "Iyy": 5e4, "Izz": 6e4, "Ixz": 0.0}
    with pytest.raises(ChannelMapError, match=r"canard.*give its unit"):
        FlightRecord.from_arrays(channels, sensors, constants)
    record = FlightRecord.from_arrays(channels, sensors, constants, units={"canard": "deg"})
    assert record.passthrough == {"canard": "deg"}
    np.testing.assert_array_equal(record.get("canard"), canard)
    assert not record.report.range_flags
    path = record.write(tmp_path / "canard.parquet")
    again = read_record(path)
    assert again.passthrough == {"canard": "deg"}
    np.testing.assert_array_equal(again.get("canard"), canard)


def test_channel_map_file_errors(tmp_path):
    broken = tmp_path / "broken.yaml"
    broken.write_text("channels: [unclosed\n", encoding="utf-8")
    with pytest.raises(ChannelMapError, match=r"broken\.yaml: not valid YAML"):
        load_channel_map(broken)
    with pytest.raises(ChannelMapError, match="cannot read"):
        load_channel_map(tmp_path / "absent.yaml")
    listing = tmp_path / "list.yaml"
    listing.write_text("- 1\n- 2\n", encoding="utf-8")
    with pytest.raises(ChannelMapError, match="not a mapping"):
        load_channel_map(listing)


def test_a_declared_sensor_lag_is_read_and_written_back():
    document = minimal_map()
    document["channels"]["V"] = {"column": "VT", "unit": "kts", "noise": 1.0, "lag": 0.05}
    mapping = parse_channel_map(document, "map.yaml")
    assert mapping.channels["V"].lag == 0.05 and mapping.channels["alpha_vane"].lag is None
    again = parse_channel_map(yaml.safe_load(mapping.to_yaml()), "again")
    assert again.channels["V"].lag == 0.05 and again.channels == mapping.channels


def test_a_relative_aircraft_file_is_read_from_the_maps_folder(tmp_path, monkeypatch):
    """``aircraft: data/heavy.yaml`` names the file beside the map whatever the working folder;
    a bundled name stays a name. Reference: the file's own weight."""
    text = bundled_aircraft()["f16"].read_text(encoding="utf-8")
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "heavy.yaml").write_text(
        text.replace("weight: {value: 20500.0,", "weight: {value: 24600.0,"), encoding="utf-8"
    )
    path = tmp_path / "map.yaml"
    path.write_text(yaml.safe_dump(minimal_map(aircraft="data/heavy.yaml")), encoding="utf-8")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    mapping = load_channel_map(path)
    assert mapping.aircraft == str(tmp_path / "data" / "heavy.yaml")
    assert load_aircraft(mapping.aircraft).mass.weight == 24600.0
    assert parse_channel_map(minimal_map(aircraft="f16"), path).aircraft == "f16"
