"""Hostile flight records and channel maps through ``highalpha extract``.

The base record is tests/data/flight/si_example (41 samples of an analytic flight in SI units);
each case damages the data file or its channel map.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest
import scipy.io

DATA = Path(__file__).resolve().parents[1] / "data"

BASE_CSV = (DATA / "flight" / "si_example.csv").read_text(encoding="utf-8")
BASE_MAP = (DATA / "flight" / "si_example.yaml").read_text(encoding="utf-8")
HEADER, *ROWS = BASE_CSV.splitlines()
COLUMNS = HEADER.split(",")


def _csv(rows: list[str], header: str = HEADER) -> str:
    return "\n".join([header, *rows]) + "\n"


def _set(column: str, rows: slice | list[int], value: str) -> str:
    """The base CSV with ``column`` set to ``value`` on some rows."""
    index = COLUMNS.index(column)
    out = []
    picked = set(range(len(ROWS))[rows]) if isinstance(rows, slice) else set(rows)
    for k, row in enumerate(ROWS):
        cells = row.split(",")
        if k in picked:
            cells[index] = value
        out.append(",".join(cells))
    return _csv(out)


def _extract(hostile, csv: str | bytes, channel_map: str = BASE_MAP, name: str = "rec.csv"):
    record = hostile.write(name, csv)
    mapping = hostile.write("rec.map.yaml", channel_map)
    return ["extract", record, "--channel-map", mapping, "--out", "out.csv"]


CSV_CASES = {
    "empty file": ("", "empty file"),
    "header only": (HEADER + "\n", "no samples"),
    "CR-only line endings": (BASE_CSV.replace("\n", "\r"), "CR-only line ending"),
    "mixed CR and LF": (BASE_CSV.replace("\n", "\r", 5), "CR-only line ending"),
    "NUL byte": (BASE_CSV[:300] + "\x00" + BASE_CSV[300:], "binary content"),
    "binary noise": (bytes(np.random.default_rng(5).integers(0, 256, 4000, dtype=np.uint8)), ""),
    "non-numeric cell": (_set("AOA_DEG", [7], "abc"), "'abc' is not a number"),
    "short row": (_csv([*ROWS[:5], ROWS[5].rsplit(",", 2)[0], *ROWS[6:]]), "has 15 fields"),
    "long row": (_csv([*ROWS[:5], ROWS[5] + ",1", *ROWS[6:]]), "has 18 fields"),
    "blank line": (_csv([*ROWS[:5], "", *ROWS[5:]]), "blank"),
    "duplicate column": (_csv(ROWS, HEADER.replace("AOS_DEG", "AOA_DEG")), "more than once"),
    "missing column": (_csv(ROWS, HEADER.replace("Q_DPS", "QQ_DPS")), "'Q_DPS' not found"),
    "time repeated": (_set("TIME_S", [10], "0.09"), "not strictly increasing"),
    "time reversed": (_csv(ROWS[::-1]), "not strictly increasing"),
    "time NaN": (_set("TIME_S", [3], "nan"), "time is not finite"),
    "time infinite": (_set("TIME_S", [3], "inf"), "time is not finite"),
    "one sample": (_csv(ROWS[:1]), "need at least 2"),
    "unbalanced quote": (_set("DH_DEG", [4], '"-4.0'), "malformed CSV"),
    "byte-order mark": ("\ufeff" + BASE_CSV, "'TIME_S' not found"),
    "semicolon separated": (BASE_CSV.replace(",", ";"), "not found"),
    "hex float": (_set("DA_DEG", [2], "0x1p3"), "is not a number"),
    "number with unit": (_set("DR_DEG", [2], "3deg"), "'3deg' is not a number"),
    "latin-1 header": (BASE_CSV.replace("TIME_S", "TIME_\xe9", 1).encode("latin-1"), "not found"),
}


@pytest.mark.parametrize("case", list(CSV_CASES))
def test_a_damaged_csv_is_refused(hostile, case):
    content, fragment = CSV_CASES[case]
    hostile.refused(_extract(hostile, content), "rec.csv", fragment)


def _implausible(stdout: str, channel: str) -> None:
    assert "implausible samples" in stdout, stdout
    assert channel in stdout.split("implausible samples")[1], stdout


PLAUSIBILITY_CASES = {
    # alpha vane reading 400 deg for 20 samples
    "alpha vane at 400 deg": ("AOA_DEG", slice(10, 30), "400", "alpha_vane"),
    "alpha vane at -1e6 deg": ("AOA_DEG", [12], "-1e6", "alpha_vane"),
    "accelerometer at 1e300 g": ("NX_G", [20], "1e300", "ax"),
    "accelerometer at -1e300 g": ("NZ_G", [20], "-1e300", "az"),
    "accelerometer infinite": ("NY_G", [15], "inf", "ay"),
    "alpha overflowing to inf": ("AOA_DEG", [15], "1e400", "alpha_vane"),
    "gyro at 1e5 deg/s": ("P_DPS", [18], "1e5", "p"),
    "pitch rate spike of 500 deg/s": ("Q_DPS", [18], "500", "q"),
    "stabilator jump of 40 deg in 10 ms": ("DH_DEG", [22], "36", "dh"),
    "airspeed at 1e9 m/s": ("VTRUE_MS", [25], "1e9", "V"),
    "airspeed negative": ("VTRUE_MS", [25], "-50", "V"),
    "thrust at 1e12 N": ("FN_N", [9], "1e12", "thrust"),
    "nozzle at 90 deg": ("TVP_DEG", [9], "90", "nozzle_pitch"),
    "rudder at -1e3 deg": ("DR_DEG", [9], "-1e3", "dr"),
    "altitude at 1e7 m": ("ALT_M", [30], "1e7", "altitude"),
}


@pytest.mark.parametrize("case", list(PLAUSIBILITY_CASES))
def test_implausible_samples_are_flagged_and_invalidate_their_window(hostile, case):
    column, rows, value, channel = PLAUSIBILITY_CASES[case]
    args = _extract(hostile, _set(column, rows, value))
    hostile.flagged(args, lambda out: _implausible(out, channel), ("out.csv", "out.units.json"))
    frame = pd.read_csv(hostile.path("out.csv"))
    picked = np.arange(len(ROWS))[rows]
    # the damaged samples and their differentiation window (half-width 2) are invalid
    for k in picked:
        assert not frame["valid"].iloc[max(k - 2, 0) : k + 3].any(), k
    # ... and nothing of the fault reaches a coefficient
    for name in ("CX", "CY", "CZ", "Cl", "Cm", "Cn"):
        assert np.nanmax(np.abs(frame[name])) < 5.0, name


def test_the_plausibility_counts_are_in_the_json(hostile):
    args = [*_extract(hostile, _set("AOA_DEG", slice(10, 30), "400")), "--json"]
    out = hostile.flagged(args, lambda out: None, ("out.csv", "out.units.json"))
    document = json.loads(out)
    assert document["implausible"]["samples"] == {"alpha_vane": 22}
    assert document["implausible"]["slices_invalidated"] == 26  # rows 7..32


def _map(old: str, new: str, count: int = 1) -> str:
    assert old in BASE_MAP, old
    return BASE_MAP.replace(old, new, count)


BOMB = "".join(
    f"{c}: &{c} [{', '.join([f'*{p}'] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi", strict=True)
)
MAP_CASES = {
    "not YAML": ("format: [unclosed\n", "not valid YAML"),
    "tab indentation": (BASE_MAP.replace("  time:", "\ttime:"), "not valid YAML"),
    "alias bomb": (
        'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n' + BOMB + "format: *i\n",
        "alias bomb",
    ),
    "alias bomb in a channel": (
        _map("  dh: {column: DH_DEG, unit: deg}", "  dh: {column: *i, unit: deg}").replace(
            "format:",
            'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n' + BOMB + "format:",
        ),
        "alias bomb",
    ),
    "deep nesting": ("format: " + "[" * 5000 + "]" * 5000 + "\n", "nested too deeply"),
    "python object tag": ("format: !!python/object/apply:os.system ['true']\n", "not valid YAML"),
    "empty document": ("", "not a mapping"),
    "a list": ("- 1\n- 2\n", "not a mapping"),
    "wrong format": (_map("highalpha-channel-map/1", "highalpha-channel-map/9"), "format is"),
    "unknown top key": (BASE_MAP + "colour: red\n", "unknown key 'colour'"),
    "channel neither a quantity nor a pass-through name": (
        _map(
            "  dh: {column: DH_DEG, unit: deg}",
            "  dh: {column: DH_DEG, unit: deg}\n  gamma-1: {column: GAMMA, unit: deg}",
        ),
        "gamma-1",
    ),
    "unknown channel key": (
        _map("{column: DH_DEG, unit: deg}", "{column: DH_DEG, unit: deg, gain: 2}"),
        "unknown key 'gain'",
    ),
    "unknown unit": (_map("{column: DH_DEG, unit: deg}", "{column: DH_DEG, unit: furlong}"), "dh"),
    "incompatible unit": (_map("{column: DH_DEG, unit: deg}", "{column: DH_DEG, unit: m}"), "dh"),
    "unit a list": (
        _map("{column: DH_DEG, unit: deg}", "{column: DH_DEG, unit: [deg]}"),
        "unit must be",
    ),
    "negative noise": (_map("noise: 0.1}", "noise: -0.1}"), "must not be negative"),
    "noise text": (_map("noise: 0.1}", "noise: abc}"), "finite number"),
    "noise infinite": (_map("noise: 0.1}", "noise: .inf}"), "finite number"),
    "noise NaN": (_map("noise: 0.1}", "noise: .nan}"), "finite number"),
    "scale boolean": (_map("scale: -1", "scale: true"), "finite number"),
    "scale huge string": (_map("scale: -1", "scale: " + "9" * 5000 + "x"), "finite number"),
    "column mapped twice": (
        _map("{column: DA_DEG, unit: deg}", "{column: DH_DEG, unit: deg}"),
        "already mapped",
    ),
    "missing required channel": (
        _map("  q: {column: Q_DPS, unit: deg/s, noise: 0.1}\n", ""),
        "missing required q",
    ),
    "sensor position of two numbers": (
        BASE_MAP.replace("accelerometer: [", "accelerometer: [1.0, ", 1).replace(
            ", 0.33528000000000003]", "]", 1
        ),
        "accelerometer",
    ),
    "sensor position text": (
        BASE_MAP.replace("accelerometer: [", "accelerometer: [a, ", 1),
        "accelerometer",
    ),
    "constant without value": (_map("xcg: {value:", "xcg: {v:"), "xcg"),
    "file format unknown": (BASE_MAP + "file: {format: xls}\n", "file.format"),
    "mass properties from elsewhere": (
        BASE_MAP + "mass_properties_from: moon\n",
        "mass_properties_from",
    ),
    "negative lag": (
        _map(
            "{column: AOA_DEG, unit: deg, noise: 0.1}",
            "{column: AOA_DEG, unit: deg, noise: 0.1, lag: -0.1}",
        ),
        "lag",
    ),
    "binary map": (bytes(range(256)) * 4, "rec.map.yaml"),
    "huge value echoed briefly": (_map("highalpha-channel-map/1", "k" * 100_000), "format is"),
}


@pytest.mark.parametrize("case", list(MAP_CASES))
def test_a_damaged_channel_map_is_refused(hostile, case):
    content, fragment = MAP_CASES[case]
    record = hostile.write("rec.csv", BASE_CSV)
    mapping = hostile.write("rec.map.yaml", content)
    hostile.refused(
        ["extract", record, "--channel-map", mapping, "--out", "out.csv"], "rec", fragment
    )


def _columns() -> dict[str, np.ndarray]:
    frame = pd.read_csv(DATA / "flight" / "si_example.csv")
    return {name: frame[name].to_numpy() for name in frame.columns}


def test_hdf5_external_storage_is_refused(hostile):
    secret = hostile.write("secret.bin", np.full(41, -4.0).tobytes())
    path = hostile.path("rec.h5")
    with h5py.File(path, "w") as handle:
        for name, values in _columns().items():
            if name == "DH_DEG":
                handle.create_dataset(name, (41,), "f8", external=[(str(secret), 0, 41 * 8)])
            else:
                handle.create_dataset(name, data=values)
    mapping = hostile.write("rec.map.yaml", BASE_MAP)
    hostile.refused(
        ["extract", path, "--channel-map", mapping, "--out", "out.csv"],
        "'DH_DEG' uses external storage",
    )


def test_hdf5_external_link_is_refused(hostile):
    other = hostile.path("other.h5")
    with h5py.File(other, "w") as handle:
        handle.create_dataset("x", data=np.full(41, -4.0))
    path = hostile.path("rec.h5")
    with h5py.File(path, "w") as handle:
        for name, values in _columns().items():
            if name != "DH_DEG":
                handle.create_dataset(name, data=values)
        handle["DH_DEG"] = h5py.ExternalLink(str(other), "/x")
    mapping = hostile.write("rec.map.yaml", BASE_MAP)
    hostile.refused(
        ["extract", path, "--channel-map", mapping, "--out", "out.csv"], "external link"
    )


def test_hdf5_virtual_dataset_is_refused(hostile):
    other = hostile.path("other.h5")
    with h5py.File(other, "w") as handle:
        handle.create_dataset("x", data=np.full(41, -4.0))
    path = hostile.path("rec.h5")
    layout = h5py.VirtualLayout(shape=(41,), dtype="f8")
    layout[:] = h5py.VirtualSource(str(other), "x", shape=(41,))
    with h5py.File(path, "w") as handle:
        for name, values in _columns().items():
            if name != "DH_DEG":
                handle.create_dataset(name, data=values)
        handle.create_virtual_dataset("DH_DEG", layout)
    mapping = hostile.write("rec.map.yaml", BASE_MAP)
    hostile.refused(["extract", path, "--channel-map", mapping, "--out", "out.csv"], "virtual")


def test_hdf5_that_is_not_hdf5_is_refused(hostile):
    mapping = hostile.write("rec.map.yaml", BASE_MAP)
    path = hostile.write("rec.h5", BASE_CSV)
    hostile.refused(
        ["extract", path, "--channel-map", mapping, "--out", "out.csv"], "not a readable HDF5 file"
    )


def _mat_with_a_huge_variable(
    path, columns: dict, name: str, count: int, stored: int | None = None
) -> None:
    """A MAT v5 file of ``columns`` plus a compressed variable of ``count`` zeros.

    Written element by element (a miCOMPRESSED miMATRIX of class double) and compressed in
    chunks, so the test never holds the decompressed variable. With ``stored`` the header claims
    ``count`` values but only ``stored`` follow (a lying header).
    """
    import io
    import struct
    import zlib

    buffer = io.BytesIO()
    scipy.io.savemat(buffer, columns, do_compression=True)
    label = name.encode()
    padded = label + b"\0" * (-len(label) % 8)
    payload = 8 * count
    written = payload if stored is None else 8 * stored
    body = (
        struct.pack("<II", 6, 8)
        + struct.pack("<II", 6, 0)  # array flags: mxDOUBLE_CLASS
        + struct.pack("<II", 5, 8)
        + struct.pack("<ii", 1, count)  # dimensions 1 x count
        + struct.pack("<II", 1, len(label))
        + padded  # name
        + struct.pack("<II", 9, payload)  # miDOUBLE data follows
    )
    compressor = zlib.compressobj(1)
    chunks = [compressor.compress(struct.pack("<II", 14, len(body) + payload) + body)]
    zeros = bytes(1 << 24)
    for _ in range(written // len(zeros)):
        chunks.append(compressor.compress(zeros))
    chunks.append(compressor.compress(bytes(written % len(zeros))))
    chunks.append(compressor.flush())
    compressed = b"".join(chunks)
    with open(path, "wb") as stream:
        stream.write(buffer.getvalue())
        stream.write(struct.pack("<II", 15, len(compressed)) + compressed)


def test_a_mat_file_claiming_a_huge_variable_is_refused(hostile):
    # The header claims 1.2 GB of doubles: refused from the header, before any inflating.
    columns = _columns()
    del columns["DH_DEG"]
    path = hostile.path("rec.mat")
    _mat_with_a_huge_variable(path, columns, "DH_DEG", 150_000_000, stored=1000)
    mapping = hostile.write("rec.map.yaml", BASE_MAP)
    hostile.refused(
        ["extract", path, "--channel-map", mapping, "--out", "out.csv"],
        "'DH_DEG' has shape (1, 150000000)",
    )


def test_an_unused_huge_mat_variable_costs_nothing(hostile):
    import tracemalloc

    path = hostile.path("rec.mat")
    # 160 MB of zeros compressed to ~0.2 MB (a real one, smaller than the limit)
    _mat_with_a_huge_variable(path, _columns(), "junk", 20_000_000)
    mapping = hostile.write("rec.map.yaml", BASE_MAP)
    tracemalloc.start()
    try:
        hostile.flagged(
            ["extract", path, "--channel-map", mapping, "--out", "out.csv"],
            lambda out: None,
            ("out.csv", "out.units.json"),
        )
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 40e6  # the 160 MB variable is skipped unread


@pytest.mark.parametrize(
    ("suffix", "content", "fragment"),
    [
        (".parquet", b"PAR1 not really", "not a readable Parquet file"),
        (".mat", b"MATLAB 5.0 MAT-file" + b"\x00" * 200, "not a readable MAT file"),
        (".xlsx", b"PK\x03\x04", "unknown data file type"),
        (".csv.gz", b"\x1f\x8b", "unknown data file type"),
    ],
)
def test_a_file_that_is_not_its_format_is_refused(hostile, suffix, content, fragment):
    mapping = hostile.write("rec.map.yaml", BASE_MAP)
    path = hostile.write("rec" + suffix, content)
    hostile.refused(["extract", path, "--channel-map", mapping, "--out", "out.csv"], fragment)


def test_a_record_that_does_not_exist_is_refused(hostile):
    mapping = hostile.write("rec.map.yaml", BASE_MAP)
    hostile.refused(
        ["extract", "nope.csv", "--channel-map", mapping, "--out", "out.csv"], "nope.csv"
    )


def test_an_impossible_mass_constant_invalidates_every_slice(hostile):
    mapping = BASE_MAP.replace("weight: {value: ", "weight: {value: -")
    args = _extract(hostile, BASE_CSV, mapping)
    hostile.flagged(args, lambda out: _implausible(out, "weight"), ("out.csv", "out.units.json"))
    assert not pd.read_csv(hostile.path("out.csv"))["valid"].any()
