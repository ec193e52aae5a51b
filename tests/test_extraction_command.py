"""``extract_command`` (``highalpha extract RECORD --out FILE``): output files and refusals."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from highalpha.cli.correlation import extract_command
from highalpha.flight import OutputExistsError
from highalpha.identification import COEFFICIENTS, Extraction, ExtractionError

DATA = Path(__file__).parent / "data" / "flight"


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_writes_coefficients_states_and_units(tmp_path, suffix):
    out = tmp_path / f"coefficients{suffix}"
    extraction = extract_command(DATA / "si_example.csv", DATA / "si_example.yaml", out)
    frame = pd.read_csv(out) if suffix == ".csv" else pd.read_parquet(out)
    assert len(frame) == 41
    for column in (
        "time",
        *COEFFICIENTS,
        *(f"sigma_{c}" for c in COEFFICIENTS),
        "alpha",
        "beta",
        "V",
        "qbar",
        "mach",
        "p",
        "q",
        "r",
        "dh",
        "thrust",
        "xcg",
        "valid",
        "flags",
    ):
        assert column in frame.columns, column
    np.testing.assert_allclose(frame["CZ"].to_numpy(), extraction.coefficients["CZ"], rtol=1e-15)
    assert frame["CZ"].iloc[2:-2].to_numpy() == pytest.approx(-1.23, abs=1e-9)
    assert frame["valid"].sum() == 37
    if suffix == ".csv":
        description = json.loads((tmp_path / "coefficients.units.json").read_text())
    else:
        description = json.loads(pq.read_schema(out).metadata[b"highalpha"])
    assert description["units"]["alpha"] == "deg" and description["units"]["q"] == "rad/s"
    settings = description["metadata"]
    assert settings["smoothing"]["window"] == 5
    assert settings["thrust"] == "recorded"
    assert settings["derived"]["qbar"].startswith("qbar = rho(altitude)")
    # read back: the same extraction, valid and flags with their types
    back = Extraction.read(out)
    assert back.settings["thrust"] == "recorded" and back.unit("qdot") == "rad/s^2"
    np.testing.assert_array_equal(back.valid, extraction.valid)
    np.testing.assert_array_equal(back.flags, extraction.flags)
    for name in extraction.names:
        np.testing.assert_array_equal(back[name], extraction[name], err_msg=name)


def test_never_overwrites_unless_told(tmp_path):
    out = tmp_path / "out.parquet"
    extract_command(DATA / "si_example.csv", DATA / "si_example.yaml", out)
    before = hashlib.sha256(out.read_bytes()).hexdigest()
    with pytest.raises(OutputExistsError, match=r"out\.parquet: exists"):
        extract_command(DATA / "si_example.csv", DATA / "si_example.yaml", out)
    assert hashlib.sha256(out.read_bytes()).hexdigest() == before
    extract_command(DATA / "si_example.csv", DATA / "si_example.yaml", out, overwrite=True)
    with pytest.raises(ExtractionError, match=r"must be \.csv or \.parquet"):
        extract_command(DATA / "si_example.csv", DATA / "si_example.yaml", tmp_path / "x.json")


def test_finds_the_channel_map_next_to_the_record(tmp_path):
    shutil.copy(DATA / "si_example.csv", tmp_path / "run.csv")
    shutil.copy(DATA / "si_example.yaml", tmp_path / "run.csv.yaml")
    extraction = extract_command(tmp_path / "run.csv", None, tmp_path / "run_out.csv")
    assert extraction.valid.sum() == 37
