"""Wind-tunnel runs gridded onto breakpoints, against values computed by hand from the runs.

The example of ``docs/formats`` (runs.csv, runs_map.yaml, breakpoints.yaml) has six alpha sweeps
(beta -5, 0, 5 deg x dh -10, 0 deg) in stability axes about 0.25 cbar; half of them measure
alpha slightly off the breakpoints. The reference for each cell is the formula applied to the
measured points (stability to body axes, moments moved to 0.35 cbar) and interpolated linearly
along the run's alpha, as the format documents; the tolerance is rounding.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from highalpha.aero.axes import (
    body_to_stability,
    body_to_wind,
    stability_to_body,
    transfer_moments,
    wind_to_body,
)
from highalpha.builders.windtunnel import RunsError, import_runs, load_breakpoints_file
from highalpha.cli import app
from highalpha.database import load_database

EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "formats" / "examples"
RUNS, MAP, BREAKPOINTS = (EXAMPLES / n for n in ("runs.csv", "runs_map.yaml", "breakpoints.yaml"))
CBAR = 11.32


def _expected(frame: pd.DataFrame, beta: float, dh: float, alpha: float, what: str) -> float:
    run = frame[(frame.BETA == beta) & (frame.DE == dh)].sort_values("AOA")
    a = np.radians(run.AOA.to_numpy())
    cx = run.CL * np.sin(a) - run.CD * np.cos(a)
    cz = -run.CL * np.cos(a) - run.CD * np.sin(a)
    # tunnel reference 0.1 cbar ahead of the database's: Cm_0.35 = Cm_0.25 - 0.1 CZ
    cm = run.CPM - 0.1 * cz
    values = {"CX": cx, "CZ": cz, "Cm": cm}[what].to_numpy()
    return float(np.interp(alpha, run.AOA.to_numpy(), values))


@pytest.fixture(scope="module")
def tunnel():
    return import_runs(RUNS, MAP, BREAKPOINTS)


def test_cells_are_the_runs_converted_and_interpolated(tunnel):
    frame = pd.read_csv(RUNS)
    tables = tunnel.database.tables
    for name in ("CX_basic", "CZ_basic", "Cm_basic"):
        table = tables[name]
        coefficient = name.split("_")[0]
        for i, alpha in enumerate(table.axes[0].values):
            for j, beta in enumerate(table.axes[1].values):
                for k, dh in enumerate(table.axes[2].values):
                    expected = _expected(frame, beta, dh, alpha, coefficient)
                    assert table.values[i, j, k] == pytest.approx(expected, abs=1e-14), (
                        name,
                        alpha,
                        beta,
                        dh,
                    )


def test_off_breakpoint_sweep_is_interpolated_not_snapped(tunnel):
    """Run 2 (beta 0, dh -10) measures alpha 4.9 and 7.4: the 5 deg cell interpolates them."""
    frame = pd.read_csv(RUNS)
    run = frame[frame.RUN == 2].set_index("AOA")
    fraction = (5.0 - 4.9) / (7.4 - 4.9)
    lift = run.CL[4.9] + fraction * (run.CL[7.4] - run.CL[4.9])
    drag = run.CD[4.9] + fraction * (run.CD[7.4] - run.CD[4.9])
    at_49 = -run.CL[4.9] * math.cos(math.radians(4.9)) - run.CD[4.9] * math.sin(math.radians(4.9))
    at_74 = -run.CL[7.4] * math.cos(math.radians(7.4)) - run.CD[7.4] * math.sin(math.radians(7.4))
    value = tunnel.database.tables["CZ_basic"].evaluate(alpha=5.0, beta=0.0, dh=-10.0)
    assert value == pytest.approx(at_49 + fraction * (at_74 - at_49), abs=1e-14)
    # the converted values are interpolated, not the raw ones converted at 5 deg
    raw = -lift * math.cos(math.radians(5.0)) - drag * math.sin(math.radians(5.0))
    assert abs(value - raw) > 1e-6


def test_increment_table_is_the_difference_of_two_selections(tunnel):
    frame = pd.read_csv(RUNS)
    table = tunnel.database.tables["dCm_dh_increment"]
    for alpha, value in zip(table.axes[0].values, table.values, strict=True):
        expected = _expected(frame, 0.0, -10.0, alpha, "Cm") - _expected(
            frame, 0.0, 0.0, alpha, "Cm"
        )
        assert value == pytest.approx(expected, abs=1e-14)


def test_provenance_names_the_runs_and_the_conversion(tunnel):
    provenance = tunnel.database.tables["Cm_basic"].provenance
    assert provenance["runs_file"] == "runs.csv"
    assert set(provenance["runs"]) == {"1", "2", "3", "4", "5", "6"}
    assert provenance["runs"]["2"] == {"beta": 0.0, "dh": -10.0, "sweep": [0.0, 20.0]}
    assert "stability axes to body axes" in provenance["conversion"]
    assert "[1.132, 0, 0] ft" in provenance["conversion"]


def test_axis_conversions_invert_the_body_to_tunnel_axes():
    """stability_to_body and wind_to_body undo body_to_stability and body_to_wind."""
    rng = np.random.default_rng(3)
    body = {c: rng.normal(size=50) for c in ("CX", "CY", "CZ", "Cl", "Cm", "Cn")}
    alpha, beta = rng.uniform(-40, 80, 50), rng.uniform(-30, 30, 50)
    back = stability_to_body(body_to_stability(body, alpha), alpha)
    for name in body:
        np.testing.assert_allclose(back[name], body[name], rtol=0, atol=1e-14)
    ratio = CBAR / 30.0
    back = wind_to_body(body_to_wind(body, alpha, beta, ratio), alpha, beta, ratio)
    for name in body:
        np.testing.assert_allclose(back[name], body[name], rtol=0, atol=1e-13)


def test_moment_transfer_matches_the_cross_product():
    """M_B = M_A + (r_A - r_B) x F, dimensional, for an arbitrary offset."""
    force = np.array([0.1, -0.3, -1.2])
    moment = np.array([0.02, -0.05, 0.01])
    offset = np.array([1.5, -0.4, 0.7])
    span, chord, qs = 30.0, CBAR, 1.0
    moved = transfer_moments(
        {"CX": force[0], "CY": force[1], "CZ": force[2], "Cl": moment[0], "Cm": moment[1],
         "Cn": moment[2]},
        offset, span, chord,
    )  # fmt: skip
    dimensional = moment * qs * np.array([span, chord, span]) + np.cross(offset, force * qs)
    expected = dimensional / np.array([span, chord, span])
    np.testing.assert_allclose([moved["Cl"], moved["Cm"], moved["Cn"]], expected, atol=1e-15)


def test_a_missing_cell_stops_the_import_and_names_it(tmp_path):
    frame = pd.read_csv(RUNS)
    # run 6 (beta 5, dh 0) stops at alpha 12.6: the 15 and 20 deg cells have no run
    frame = frame[~((frame.RUN == 6) & (frame.AOA > 13))]
    runs = tmp_path / "runs.csv"
    frame.to_csv(runs, index=False)
    with pytest.raises(RunsError) as error:
        import_runs(runs, MAP, BREAKPOINTS)
    message = str(error.value)
    assert "table 'CX_basic': 2 of 30 cells have no run (first: alpha=15, beta=5, dh=0)" in message
    assert "not filled" in message
    out = tmp_path / "db"
    result = CliRunner().invoke(
        app, ["db", "import-runs", str(runs), "--map", str(MAP), "--breakpoints",
              str(BREAKPOINTS), "--out", str(out)],
    )  # fmt: skip
    assert result.exit_code == 1
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "cells have no run" in lines[0]
    assert not out.exists()


def test_rows_with_missing_values_and_off_grid_runs_are_reported(tmp_path):
    frame = pd.read_csv(RUNS)
    extra = frame[frame.RUN == 1].copy()
    extra["RUN"], extra["BETA"] = 7, 2.5  # a run at a sideslip that is not a breakpoint
    frame = pd.concat([frame, extra], ignore_index=True)
    frame.loc[3, "CL"] = np.nan
    runs = tmp_path / "runs.csv"
    frame.to_csv(runs, index=False)
    result = import_runs(runs, MAP, BREAKPOINTS)
    assert result.dropped == {5: "CL"}  # file line 5: the fourth data row
    assert result.off_grid["CZ_basic"] == ["7 (held beta=2.5, dh=-10 not on the breakpoints)"]
    assert result.database.tables["CZ_basic"].provenance["runs_not_used"]


def test_command_line_writes_the_database(tmp_path):
    out = tmp_path / "tunnel"
    result = CliRunner().invoke(
        app, ["db", "import-runs", str(RUNS), "--map", str(MAP), "--breakpoints",
              str(BREAKPOINTS), "--out", str(out), "--json"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    database = load_database(out)
    assert sorted(database.tables) == ["CX_basic", "CZ_basic", "Cm_basic", "dCm_dh_increment"]
    assert (
        database.breakpoints["alpha_tunnel"] == load_breakpoints_file(BREAKPOINTS)["alpha_tunnel"]
    )


def test_bad_breakpoints_file_is_one_line(tmp_path):
    bad = tmp_path / "bp.yaml"
    bad.write_text("format: highalpha-breakpoints/1\nsets:\n  a: {values: [0, 2, 1]}\n")
    with pytest.raises(RunsError, match="decreasing values at positions 1 and 2"):
        load_breakpoints_file(bad)
