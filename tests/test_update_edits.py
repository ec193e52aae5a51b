"""Database edits: mirror, regional add/scale/replace with blends, provenance, versions, diff."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from highalpha.aero import AeroModel
from highalpha.database import (
    Database,
    Edit,
    EditError,
    apply_edits,
    diff_databases,
    load_edits,
    save_edits,
)
from highalpha.update.plots import plot_before_after


def _alpha_index(table, value):
    return int(np.flatnonzero(table.axes[0].values == value)[0])


def test_mirror_sideslip_about_the_zero_sideslip_value(f16_model) -> None:
    database = f16_model.database
    edit = Edit(
        "mirror_sideslip",
        "Cl_basic",
        region={"alpha": (35.0, 37.5), "beta": (-30, 0)},
        reason="flight shows Cl symmetric",
        flights=("F12-TP3",),
    )
    new = apply_edits(database, [edit], "mirror Cl at 35 deg")
    old_table, new_table = database.tables["Cl_basic"], new.tables["Cl_basic"]
    beta = old_table.axes[1].values
    k = _alpha_index(old_table, 35.0)
    zero = old_table.values[k, beta == 0.0, :]
    for j, b in enumerate(beta):
        expected = (
            (2 * zero[0] - old_table.values[k, beta == -b, :][0])
            if b < 0
            else old_table.values[k, j, :]
        )
        np.testing.assert_allclose(new_table.values[k, j, :], expected, atol=1e-15)
    # Only the alpha = 35 breakpoint lies in the band (no blend): all else unchanged.
    others = np.ones(old_table.shape[0], bool)
    others[k] = False
    np.testing.assert_array_equal(new_table.values[others], old_table.values[others])
    # The odd mirror makes Cl(beta) - Cl(0) antisymmetric at 35 deg.
    mirrored = new_table.values[k, :, 1] - new_table.values[k, beta == 0, 1]
    np.testing.assert_allclose(mirrored, -mirrored[::-1], atol=1e-15)


def test_add_with_blend_ramps_in_smoothly(f16_model) -> None:
    database = f16_model.database
    edit = Edit(
        "add",
        "CZ_basic",
        region={"alpha": (25.0, 45.0)},
        value=0.25,
        blend={"alpha": 10.0},
        reason="normal force too large in the stall",
    )
    new = apply_edits(database, [edit], "lower the normal force")
    old, changed = database.tables["CZ_basic"], new.tables["CZ_basic"]
    alpha = old.axes[0].values
    delta = (changed.values - old.values)[:, 0, 0]
    inside = (alpha >= 25) & (alpha <= 45)
    np.testing.assert_allclose(delta[inside], 0.25, atol=1e-15)
    assert np.all(delta[(alpha <= 15) | (alpha >= 55)] == 0.0)
    assert 0.0 < delta[alpha == 20.0][0] < 0.25 and 0.0 < delta[alpha == 50.0][0] < 0.25
    # The model through the edited table is continuous: no step larger than the data's own.
    before, after = AeroModel(database), AeroModel(new)
    scan = np.linspace(10, 60, 1001)
    step = np.abs(np.diff(after.evaluate(alpha=scan, V=400.0).total["CZ"])).max()
    original_step = np.abs(np.diff(before.evaluate(alpha=scan, V=400.0).total["CZ"])).max()
    assert step < original_step + 0.25 * (scan[1] - scan[0]) / 5.0 * 2


def test_scale_and_replace_in_a_two_variable_region(f16_model) -> None:
    database = f16_model.database
    scale = Edit("scale", "Cn_basic", region={"alpha": (30, 40), "beta": (-10, 10)}, value=1.5)
    replace = Edit("replace", "dCm", region={"alpha": (60, 90)}, value=0.0)
    new = apply_edits(database, [scale, replace], "two edits")
    old_cn, new_cn = database.tables["Cn_basic"], new.tables["Cn_basic"]
    alpha, beta = old_cn.axes[0].values, old_cn.axes[1].values
    a, b = np.meshgrid(alpha, beta, indexing="ij")
    inside = (a >= 30) & (a <= 40) & (b >= -10) & (b <= 10)
    np.testing.assert_allclose(new_cn.values[inside], 1.5 * old_cn.values[inside], atol=1e-15)
    np.testing.assert_array_equal(new_cn.values[~inside], old_cn.values[~inside])
    dcm = new.tables["dCm"]
    assert np.all(dcm.values[dcm.axes[0].values >= 60] == 0.0)


def test_edits_are_recorded_and_the_original_is_untouched(f16_model, tmp_path: Path) -> None:
    database = f16_model.database
    before = database.tables["CZ_basic"].values.copy()
    edit = Edit("add", "CZ_basic", region={"alpha": (25, 45)}, value=0.2, flights=("F1", "F2"))
    new = apply_edits(database, [edit], "stall normal force")
    np.testing.assert_array_equal(database.tables["CZ_basic"].values, before)
    assert new.version == "2" and new.parent["version"] == "1"
    assert new.parent["digest"] == database.digest
    record = new.tables["CZ_basic"].provenance["edits"][-1]
    assert record["flights"] == ["F1", "F2"] and record["version"] == "2"
    assert record["cells_changed"] == 5 * 19 * 5 and record["max_change"] == pytest.approx(0.2)
    assert "flight-updated" in new.tables["CZ_basic"].provenance["method"]
    assert new.history[-1]["edits"][0]["table"] == "CZ_basic"
    saved = Database.load(new.save(tmp_path / "f16-v2"))
    assert saved.history == new.history


def test_diff_lists_changed_tables_and_cell_ranges(f16_model) -> None:
    database = f16_model.database
    edits = [
        Edit("add", "CZ_basic", region={"alpha": (25, 45)}, value=-0.2),
        Edit("mirror_sideslip", "Cl_basic", region={"alpha": (35, 40), "beta": (-30, 0)}),
    ]
    new = apply_edits(database, edits, "two")
    changes = {c.table: c for c in diff_databases(database, new)}
    assert set(changes) == {"CZ_basic", "Cl_basic"}
    assert changes["CZ_basic"].ranges["alpha"] == (25.0, 45.0)
    assert changes["CZ_basic"].max_abs_change == pytest.approx(0.2)
    assert changes["Cl_basic"].ranges["beta"][1] < 0.0
    assert diff_databases(database, database) == []


def test_edit_files_round_trip_and_bad_edits(tmp_path: Path, f16_model) -> None:
    edits = [
        Edit(
            "add",
            "CZ_basic",
            region={"alpha": (25.0, 45.0)},
            value=0.2,
            blend={"alpha": 5.0},
            reason="r",
            flights=("F1",),
        )
    ]
    path = save_edits(edits, tmp_path / "edit.json")
    assert load_edits(path) == edits
    with pytest.raises(EditError, match="already exists"):
        save_edits(edits, path)
    with pytest.raises(EditError, match="unknown edit kind"):
        Edit("smooth", "CZ_basic")
    with pytest.raises(EditError, match="no table 'CQ'"):
        apply_edits(f16_model.database, [Edit("add", "CQ", value=1.0)], "x")
    with pytest.raises(EditError, match="no variable 'mach'"):
        apply_edits(
            f16_model.database, [Edit("add", "CZ_basic", region={"mach": (0, 1)}, value=1.0)], "x"
        )
    with pytest.raises(EditError, match="contains no breakpoint"):
        apply_edits(
            f16_model.database, [Edit("add", "CZ_basic", region={"alpha": (1, 2)}, value=1.0)], "x"
        )
    with pytest.raises(EditError, match="unknown field"):
        load_edits(_write(tmp_path / "bad.json", '[{"kind": "add", "table": "x", "colour": 1}]'))


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_before_after_figure(f16_model, tmp_path: Path) -> None:
    new = AeroModel(
        apply_edits(
            f16_model.database,
            [
                Edit(
                    "mirror_sideslip",
                    "Cl_basic",
                    region={"alpha": (35, 45), "beta": (-30, 0)},
                    blend={"alpha": 5},
                )
            ],
            "mirror",
        )
    )
    path = plot_before_after(f16_model, new, "Cl", tmp_path / "fig9.png")
    assert path.read_bytes()[:4] == b"\x89PNG"
