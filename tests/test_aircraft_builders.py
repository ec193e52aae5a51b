"""The f100_engine database: rebuilt from shared/ it equals the committed folder byte for byte,
it loads without shared/, its tables are Table VI, and the builder refuses bad inputs."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import numpy as np
import pytest

from highalpha.builders import f100_engine as builders
from highalpha.builders.f100_engine import (
    BuildError,
    build_f100_engine_database,
    committed_database_path,
    read_table_vi,
    write_f100_engine_database,
)
from highalpha.database import load_database


@pytest.fixture
def shared(shared_path) -> Path:
    """../shared with the builder's two source files (skips without them)."""
    shared_path(builders.TABLE_VI_CSV)
    shared_path(builders.PROP_DML)
    return shared_path("")


def _files(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


def test_rebuilt_database_is_byte_identical_to_the_committed_one(
    tmp_path: Path, shared: Path
) -> None:
    rebuilt = write_f100_engine_database(tmp_path / "f100_engine", shared)
    committed = _files(committed_database_path())
    fresh = _files(rebuilt)
    assert sorted(fresh) == sorted(committed)
    for name in committed:
        assert fresh[name] == committed[name], f"{name} differs: rebuild with --replace"


def test_committed_database_loads_without_shared_data() -> None:
    database = load_database("f100_engine")
    assert database.name == "f100_engine" and database.version == "1"
    assert sorted(database.tables) == sorted(
        f"{variant}.{level}"
        for variant in ("tp1538", "tp1538_mach0", "stevens_lewis")
        for level in ("thrust_idle", "thrust_military", "thrust_maximum")
    )
    for table in database.tables.values():
        assert table.unit == "lbf" and table.variables == ("mach", "altitude")
        assert {"source", "page", "transcription", "method", "status"} <= set(table.provenance)
    mach0 = database.tables["tp1538_mach0.thrust_maximum"]
    assert "estimated" in mach0.provenance["status"]
    assert mach0.provenance["estimated"]["values_lbf"] == [20000, 15000, 10800, 7000, 4000, 2500]


def test_tp1538_tables_are_table_vi_and_stevens_lewis_differs_where_documented(
    shared: Path,
) -> None:
    database = load_database("f100_engine")
    with open(shared / builders.TABLE_VI_CSV, newline="", encoding="utf-8") as handle:
        rows = [r for r in csv.DictReader(handle) if r["sourceSection"] == "US_CUSTOMARY"]
    columns = {
        "thrust_idle": "idleThrustSource",
        "thrust_military": "militaryThrustSource",
        "thrust_maximum": "maximumThrustSource",
    }
    for level, column in columns.items():
        table = database.tables[f"tp1538.{level}"]
        np.testing.assert_array_equal(table.axes[0].values, [0.2, 0.4, 0.6, 0.8, 1.0])
        np.testing.assert_array_equal(table.axes[1].values, np.arange(0, 50001, 10000))
        for row in rows:
            i = [0.2, 0.4, 0.6, 0.8, 1.0].index(float(row["mach"]))
            j = int(float(row["sourceAltitude"]) // 10000)
            assert table.values[i, j] == float(row[column])
        # The Mach 0 variant is Table VI from Mach 0.2 on.
        np.testing.assert_array_equal(
            database.tables[f"tp1538_mach0.{level}"].values[1:], table.values
        )
    # Stevens & Lewis vs Table VI: exactly the three documented cells differ above Mach 0.
    differences = {}
    for level in columns:
        sl = database.tables[f"stevens_lewis.{level}"].values[1:]
        vi = database.tables[f"tp1538.{level}"].values
        for i, j in np.argwhere(sl != vi):
            differences[(level, float([0.2, 0.4, 0.6, 0.8, 1.0][i]), int(j) * 10000)] = (
                float(sl[i, j]),
                float(vi[i, j]),
            )
    assert differences == {
        ("thrust_maximum", 0.8, 0): (28070.0, 26070.0),
        ("thrust_maximum", 1.0, 0): (28885.0, 28886.0),
        ("thrust_maximum", 0.6, 50000): (3215.3, 3215.0),
    }


def test_builder_refuses_changed_or_inconsistent_sources(tmp_path: Path, shared: Path) -> None:
    copy = tmp_path / "shared"
    for relative in (builders.TABLE_VI_CSV, builders.PROP_DML):
        (copy / relative).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(shared / relative, copy / relative)
    csv_path = copy / builders.TABLE_VI_CSV
    # One US cell changed (military thrust, Mach 0.4, 10,000 ft: 9312 -> 9321).
    text = csv_path.read_text(encoding="utf-8").replace(
        "US_CUSTOMARY,0.4,10000,ft,25,9312,", "US_CUSTOMARY,0.4,10000,ft,25,9321,"
    )
    csv_path.write_text(text, encoding="utf-8")
    with pytest.raises(BuildError, match=r"SHA-256 .* differs from the recorded"):
        build_f100_engine_database(copy)
    # Without the hash check, the SI twin still catches it.
    with pytest.raises(
        BuildError, match=r"militaryThrustSource at Mach 0.4, 10000 ft: 9321 lbf x 4.448"
    ):
        read_table_vi(csv_path, expected_sha256=None)
    with pytest.raises(BuildError, match="source file not found"):
        build_f100_engine_database(tmp_path / "nowhere")


def test_writer_refuses_to_overwrite_unless_asked(tmp_path: Path, shared: Path) -> None:
    target = write_f100_engine_database(tmp_path / "db", shared)
    with pytest.raises(BuildError, match="already exists"):
        write_f100_engine_database(target, shared)
    (target / "tables" / "tp1538.thrust_idle.json").write_text("spoiled", encoding="utf-8")
    write_f100_engine_database(target, shared, replace=True)
    assert _files(target) == _files(committed_database_path())
