"""Databases merged by region, and configurations, against hand-computed blends and increments.

The second source of the merges is the bundled f16 with CZ_basic lowered by 0.1 everywhere, so
the merged table must be ``CZ_f16 - 0.1 w(alpha)`` with ``w`` the cosine ramp: 1 inside the
band, ``0.5 - 0.5 cos(pi (1 - d / width))`` at a distance ``d`` outside it, 0 beyond (computed
here by hand for the f16's alpha breakpoints). Tolerances are rounding.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from highalpha.builders.windtunnel import import_runs
from highalpha.cli import app
from highalpha.database import load_database
from highalpha.database.configure import ConfigurationError, configure, load_configuration
from highalpha.database.merge import MergeError, load_merge_spec, merge, merge_databases

EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "formats" / "examples"
runner = CliRunner()


@pytest.fixture(scope="module")
def f16():
    return load_database("f16")


@pytest.fixture(scope="module")
def lowered(f16, tmp_path_factory):
    """f16 with CZ_basic - 0.1, saved as a folder (the second source)."""
    table = f16.tables["CZ_basic"]
    database = f16.derive("CZ lowered", version="lowered", tables={"CZ_basic": table.replace(
        values=table.values - 0.1)}, name="lowered")  # fmt: skip
    return database.save(tmp_path_factory.mktemp("sources") / "lowered")


def _spec(tmp_path: Path, lowered: Path, regions: list, **extra) -> Path:
    document = {
        "format": "highalpha-merge/1",
        "name": "merged",
        "base": "f16",
        "sources": {"f16": {"database": "f16"}, "low": {"database": str(lowered)}},
        "tables": ["CZ_basic"],
        "regions": regions,
    } | extra
    path = tmp_path / "merge.yaml"
    path.write_text(yaml.safe_dump(document))
    return path


def _weight(alpha: float, low: float, high: float, width: float) -> float:
    distance = max(low - alpha, 0.0, alpha - high)
    if distance == 0.0:
        return 1.0
    ramp = max(0.0, 1.0 - distance / width)
    return 0.5 - 0.5 * math.cos(math.pi * ramp)


def test_alpha_band_blend_is_the_hand_computed_ramp(f16, lowered, tmp_path):
    region = {"source": "low", "alpha": [25, 45], "blend": {"alpha": 10}, "priority": 1}
    result = merge(_spec(tmp_path, lowered, [region]))
    table = result.database.tables["CZ_basic"]
    base = f16.tables["CZ_basic"]
    alpha = base.axes[0].values
    weights = np.array([_weight(a, 25, 45, 10) for a in alpha])
    # alpha 15, 20, ..., 55 deg
    np.testing.assert_allclose(weights[13:22], [0, 0.5, 1, 1, 1, 1, 1, 0.5, 0], atol=1e-15)
    expected = base.values - 0.1 * weights[:, None, None]
    np.testing.assert_allclose(table.values, expected, rtol=0, atol=1e-15)
    # the breakpoints are the base's, the other tables untouched
    assert table.axes == base.axes
    assert result.database.tables["CX_basic"] == f16.tables["CX_basic"]
    # continuous across the seams: the largest jump is the 0.1 step times the largest weight
    # change between neighbouring breakpoints (0.5, from 15 to 20 deg and 50 to 55 deg)
    seam = result.seams["CZ_basic"]
    assert seam.jump == pytest.approx(0.1 * 0.5, abs=1e-15)
    assert seam.between[0]["alpha"] in (15.0, 20.0, 45.0, 50.0)


def test_every_cell_names_its_sources_and_weights(lowered, tmp_path):
    region = {"source": "low", "alpha": [25, 45], "blend": {"alpha": 10}, "priority": 1}
    path = merge(_spec(tmp_path, lowered, [region])).database.save(tmp_path / "out")
    provenance = load_database(path).tables["CZ_basic"].provenance["merge"]
    source_map = provenance["source_map"]
    assert source_map["sources"] == ["f16", "low"]
    low = np.array(source_map["weights"]["low"])
    base = np.array(source_map["weights"]["f16"])
    np.testing.assert_allclose(low + base, 1.0, atol=1e-15)
    alpha_index = {a: k for k, a in enumerate([-80, -70, -60, -50, -40, -30, -20, -15, -10, -5,
                   0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60, 70, 80, 90])}  # fmt: skip
    assert low[alpha_index[20], 3, 2] == pytest.approx(0.5)
    assert np.array(source_map["dominant"])[alpha_index[30]].tolist() == [[1] * 5] * 19
    assert provenance["sources"]["low"]["version"] == "lowered"
    assert provenance["regions"][0]["bounds"] == {"alpha": [25.0, 45.0]}


def test_higher_priority_wins_where_regions_overlap(f16, lowered, tmp_path):
    regions = [
        {"source": "low", "alpha": [20, 60], "priority": 1},
        {"source": "f16", "alpha": [30, 40], "priority": 2},
    ]
    table = merge(_spec(tmp_path, lowered, regions)).database.tables["CZ_basic"]
    base = f16.tables["CZ_basic"].values
    alpha = f16.tables["CZ_basic"].axes[0].values
    shift = np.where((alpha >= 20) & (alpha <= 60) & ~((alpha >= 30) & (alpha <= 40)), -0.1, 0)
    np.testing.assert_allclose(table.values, base + shift[:, None, None], atol=1e-15)


def test_overlapping_regions_without_priorities_are_refused(lowered, tmp_path):
    regions = [
        {"source": "low", "alpha": [20, 40]},
        {"source": "f16", "alpha": [35, 60], "priority": 3},
    ]
    path = _spec(tmp_path, lowered, regions)
    with pytest.raises(MergeError, match=r"regions\[0\] \(low\) and regions\[1\] \(f16\) overlap"):
        merge(path)
    out = tmp_path / "out"
    result = runner.invoke(app, ["db", "merge", str(path), "--out", str(out)])
    assert result.exit_code == 1
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "without distinct priorities" in lines[0]
    assert not out.exists()


def test_a_jump_above_max_jump_is_an_error(lowered, tmp_path):
    region = {"source": "low", "alpha": [25, 45], "priority": 1}  # hard edges: jumps of 0.1
    with pytest.raises(MergeError, match=r"jumps by 0\.1 .* more than max_jump 0\.05"):
        merge(_spec(tmp_path, lowered, [region], max_jump=0.05))


def test_the_merge_example_lays_the_tunnel_over_the_f16(f16, tmp_path):
    """docs/formats/examples/merge.yaml with the tunnel of the runs example."""
    spec = load_merge_spec(EXAMPLES / "merge.yaml")
    tunnel = import_runs(*(EXAMPLES / n for n in ("runs.csv", "runs_map.yaml", "breakpoints.yaml")))
    result = merge_databases(spec, {"f16": f16, "tunnel": tunnel.database})
    merged = result.database.tables["CZ_basic"]
    source = tunnel.database.tables["CZ_basic"]
    # inside the band and the tunnel's range: the tunnel's value (interpolated in beta)
    assert merged.evaluate(alpha=10.0, beta=2.0, dh=0.0) == pytest.approx(
        source.evaluate(alpha=10.0, beta=2.0, dh=0.0), abs=1e-14
    )
    # at 0 deg (5 deg outside the band, blend 10): half and half
    half = 0.5 * f16.tables["CZ_basic"].evaluate(alpha=0.0, beta=0.0, dh=-10.0) + 0.5 * (
        source.evaluate(alpha=0.0, beta=0.0, dh=-10.0)
    )
    assert merged.evaluate(alpha=0.0, beta=0.0, dh=-10.0) == pytest.approx(half, abs=1e-14)
    # outside the tunnel's dh range nothing is taken from it
    assert merged.evaluate(alpha=10.0, beta=0.0, dh=10.0) == f16.tables["CZ_basic"].evaluate(
        alpha=10.0, beta=0.0, dh=10.0
    )
    assert result.cells["CZ_basic"]["tunnel"] == 3 * 5 * 2
    assert result.database.version == "1-tunnel"


def test_the_configuration_example_keeps_the_breakpoints(f16):
    configured = configure(EXAMPLES / "configuration.yaml")
    assert configured.version == "1-vista"
    assert configured.parent == {"version": "1", "digest": f16.digest}
    for name in ("CZ_basic", "dCm"):
        assert configured.tables[name].axes == f16.tables[name].axes
    alpha = f16.tables["CZ_basic"].axes[0].values
    weights = np.array([_weight(a, 25, 45, 10) for a in alpha])
    expected = f16.tables["CZ_basic"].values + 0.05 * weights[:, None, None]
    np.testing.assert_allclose(configured.tables["CZ_basic"].values, expected, atol=1e-15)
    np.testing.assert_allclose(configured.tables["dCm"].values, f16.tables["dCm"].values - 0.01)
    record = configured.tables["CZ_basic"].provenance["configurations"][0]
    assert record["target"] == "CZ.basic" and record["constant"] == 0.05
    unchanged = set(f16.tables) - {"CZ_basic", "dCm"}
    assert all(configured.tables[n] == f16.tables[n] for n in unchanged)


def test_configuration_from_a_table_on_other_breakpoints_is_refused(tmp_path):
    tunnel = import_runs(*(EXAMPLES / n for n in ("runs.csv", "runs_map.yaml", "breakpoints.yaml")))
    folder = tunnel.database.save(tmp_path / "tunnel")
    spec = tmp_path / "config.yaml"
    spec.write_text(yaml.safe_dump({
        "format": "highalpha-configuration/1", "name": "bad", "base": "f16",
        "increments": {"CZ.basic": {"from": {"database": str(folder), "table": "CZ_basic"}}},
    }))  # fmt: skip
    with pytest.raises(ConfigurationError, match="not on the breakpoints of 'CZ_basic'"):
        configure(spec)
    out = tmp_path / "out"
    result = runner.invoke(app, ["db", "configure", str(spec), "--out", str(out)])
    assert result.exit_code == 1 and not out.exists()


def test_configure_command_writes_a_new_version(tmp_path):
    out = tmp_path / "vista"
    result = runner.invoke(
        app, ["db", "configure", str(EXAMPLES / "configuration.yaml"), "--out", str(out), "--json"]
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.output)
    assert report["version"] == "1-vista"
    assert [e["table"] for e in report["changed"]] == ["CZ_basic", "dCm"]
    assert load_database(out).history[-1]["parent"] == "1"
    assert load_configuration(EXAMPLES / "configuration.yaml").increments[0].target == "CZ.basic"
