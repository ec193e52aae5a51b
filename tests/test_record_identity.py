"""Record identity: the bundled F0x/TP0y/record.parquet layout names each record by its flight and
test point (all files are called ``record``); a batch refuses two records with one id."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from highalpha.cli import app
from highalpha.flight import DuplicateRecordError, FlightRecord, batch_ids, read_record
from highalpha.synthetic import bundled_campaign

RUNNER = CliRunner()


def _records(*names: str) -> list[Path]:
    root = bundled_campaign()
    return [root / name / "record.parquet" for name in names]


def _bare(path: Path, out: Path) -> Path:
    """The record written again without its flight and test point (identity from the path)."""
    record = read_record(path)
    bare = FlightRecord.from_arrays(
        {n: record.channels[n] for n in record.recorded},
        record.sensors,
        constants=record.constants,
        noise={n: float(np.max(record.noise[n])) for n in record.recorded if n in record.noise},
        mass_properties_from=record.mass_properties_from,
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    return bare.write(out)


def test_ids_come_from_the_flight_and_test_point() -> None:
    paths = _records("F04/TP01", "F04/TP02", "F04/TP03", "F04/TP04")
    assert [p.name for p in paths] == ["record.parquet"] * 4  # the file names say nothing
    ids = batch_ids([read_record(p) for p in paths], paths)
    assert ids == ["F04/TP01", "F04/TP02", "F04/TP03", "F04/TP04"]


def test_ids_fall_back_to_the_path_under_the_common_folder(tmp_path: Path) -> None:
    source = _records("F01/TP01")[0]
    paths = [_bare(source, tmp_path / day / "run.parquet") for day in ("day1", "day2")]
    records = [read_record(p) for p in paths]
    assert batch_ids(records, paths) == ["day1/run", "day2/run"]
    # an unreadable record is named by its path too
    assert batch_ids([None], [tmp_path / "day1" / "run.parquet"]) == ["run"]


def test_a_duplicate_id_is_refused(tmp_path: Path) -> None:
    source = _records("F01/TP01")[0]
    copy = tmp_path / "again" / "record.parquet"
    copy.parent.mkdir()
    shutil.copy(source, copy)
    shutil.copy(source.with_name("record.parquet.yaml"), copy.with_name("record.parquet.yaml"))
    with pytest.raises(DuplicateRecordError, match="'F01/TP01' is given twice"):
        batch_ids([read_record(source), read_record(copy)], [source, copy])
    out = tmp_path / "report"
    result = RUNNER.invoke(app, ["overdrive", str(source), str(copy), "--out", str(out)])
    assert result.exit_code == 1
    assert result.stderr.strip().count("\n") == 0 and "given twice" in result.stderr
    assert not out.exists()
    fitted = tmp_path / "fitted"
    result = RUNNER.invoke(
        app, ["update", "fit", str(source), str(copy), "--table", "CZ_basic", "--out", str(fitted)]
    )
    assert result.exit_code == 1 and "given twice" in result.stderr and not fitted.exists()


@pytest.mark.slow
def test_overdrive_writes_one_page_and_one_figure_set_per_record(tmp_path: Path) -> None:
    paths = _records("F01/TP01", "F01/TP02")
    out = tmp_path / "report"
    result = RUNNER.invoke(app, ["overdrive", *map(str, paths), "--out", str(out), "--json"])
    assert result.exit_code == 0, result.stderr
    summary = json.loads(result.stdout)
    assert [r["id"] for r in summary["records"]] == ["F01/TP01", "F01/TP02"]
    pages = sorted(p.name for p in (out / "records").glob("*.html"))
    assert pages == ["F01_TP01.html", "F01_TP02.html"]
    # campaign-level figures (campaign_*.png) beside the per-record ones
    figures = {p.name.split("_C")[0] for p in (out / "png").iterdir()} - {"campaign"}
    assert figures == {"F01_TP01", "F01_TP02"}
