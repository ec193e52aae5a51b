"""DAVE-ML import: exact round trip of a hand-made database, foreign models, edited and bad files.

References: the project's compiled build-up (:class:`AeroModel`) for the hand-made database, which
exercises every construct of the expression language (sind/cosd, sqrt, clip, min/max, powers,
table calls in expressions, factors reading another total, an ``error`` policy, an input whose
name the exporter also wants); the NESC F-16 DAVE-ML file evaluated by the DAVE-ML reader for the
imported tables (the table at a grid point must equal the DAVE-ML function there).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from highalpha.aero import COEFFICIENTS, AeroModel
from highalpha.database import Database, load_database
from highalpha.daveml import DaveMLError, daveml_string, parse_daveml, read_daveml
from highalpha.daveml.errors import DaveMLExportError
from highalpha.daveml.export import database_to_daveml, export_database
from highalpha.daveml.export_checks import envelope_points
from highalpha.daveml.export_record import evaluate_exported
from highalpha.daveml.import_database import (
    DaveMLImportError,
    database_from_daveml,
    import_daveml,
)
from highalpha.tables import Breakpoints, Table


@pytest.fixture
def nesc_aero(nesc_models_dir: Path) -> Path:
    """The NESC F-16 aerodynamic model (DAVE-ML)."""
    return nesc_models_dir / "F16_package" / "F16_S119_source" / "F16_aero.dml"


BAD = Path(__file__).resolve().parent / "data" / "daveml" / "bad"
TOLERANCE = 1e-12


def small_database(method: str = "case_logic") -> Database:
    """A hand-made aerodynamic database using every construct the exporter translates."""
    rng = np.random.default_rng(3)
    alpha = Breakpoints("alpha", [-10.0, 0.0, 10.0, 25.0, 40.0], "deg")
    beta = Breakpoints("beta", [-20.0, 0.0, 20.0], "deg")
    omega = Breakpoints("omega_signed", [-0.1, 0.0, 0.1], "1", variable="omega_hat_signed")
    dh = Breakpoints("dh", [-20.0, 0.0, 20.0], "deg")  # narrower than the dh input: clamps
    source = "Wind tunnel test report X-1 (Doe, Roe 1999), figure 3"
    tables = {
        "CX_basic": Table(
            "CX_basic",
            [alpha, beta],
            rng.normal(size=(5, 3)),
            unit="1",
            provenance={"source": source, "description": "basic CX", "cells": [1, 2.5, None]},
        ),
        "CL_rot": Table(
            "CL_rot",
            [alpha, omega],
            rng.normal(size=(5, 3)),
            unit="1",
            out_of_range=["clamp", "extrapolate"],
        ),
        "gain": Table("gain", [dh], [0.8, 1.0, 0.9], unit="1", out_of_range="error"),
        "Cm_basic": Table("Cm_basic", [alpha, dh], rng.normal(size=(5, 3)), unit="1/rad"),
    }
    buildup = {
        "format": "highalpha-buildup/1",
        "description": "hand-made test model",
        "reference": {
            "S": {"value": 300.0, "unit": "ft^2"},
            "b": 30.0,
            "cbar": 11.32,
            "xcg_ref": 0.35,
        },
        "rates": {"method": method, "minimum_airspeed": 5.0},
        "inputs": [
            {"name": "alpha", "unit": "deg", "range": [-10.0, 40.0]},
            {"name": "beta", "unit": "deg", "range": [-20.0, 20.0], "default": 0.0},
            {"name": "dh", "unit": "deg", "range": [-25.0, 25.0], "default": 0.0},
            {"name": "p", "unit": "rad/s", "default": 0.0},
            {"name": "q", "unit": "rad/s", "default": 0.0},
            {"name": "r", "unit": "rad/s", "default": 0.0},
            {"name": "V", "unit": "ft/s", "range": [1.0, 3000.0]},
            {"name": "xcg", "unit": "cbar", "range": [0.2, 0.4], "default": 0.3},
            # "vx" is also the exporter's name for the velocity's x component.
            {"name": "vx", "unit": "1", "range": [0.0, 1.0], "default": 0.5},
        ],
        "variables": [
            {"name": "k1", "expression": "sqrt(abs(beta)) * cosd(alpha) + sind(beta)**2"},
            {
                "name": "k2",
                "expression": "clip(dh/25, -0.5, 0.5) + min(alpha, 10) - max(beta, -5) "
                "+ tan(0.1*vx) + sin(p) * cos(q)",
            },
            {"name": "g", "expression": "gain(dh)"},
        ],
        "coefficients": {
            "CX": [
                {"name": "basic", "table": "CX_basic", "args": ["alpha", "beta"], "factor": "k1"},
                {
                    "name": "rot",
                    "table": "CL_rot",
                    "args": ["alpha", "Omega_hat*sgn(beta)"],
                    "factor": "sgn(beta)*g",
                },
                {"name": "damp", "factor": "q_osc_hat * 0.5 - r_hat + p_hat*2"},
            ],
            "CY": [{"name": "rot", "table": "CL_rot", "args": ["alpha", "p_osc_hat*sgn(beta)"]}],
            "CZ": [
                {"name": "basic", "table": "CX_basic", "args": ["alpha", "-beta"], "factor": -2.0},
                {"name": "gain_term", "factor": "gain(-dh) * k2"},
            ],
            "Cl": [{"name": "x", "factor": "CX * 0.01 + Omega"}],
            "Cm": [
                {"name": "basic", "table": "Cm_basic", "args": ["alpha", "dh"]},
                # Reads another total, placed between two ordinary components.
                {"name": "transfer", "factor": "CZ*(xcg_ref - xcg)"},
                {
                    "name": "rest",
                    "table": "Cm_basic",
                    "args": ["alpha/2", "abs(dh)"],
                    "factor": "1 - dh/25",
                },
            ],
        },
    }
    return Database("small", "3", "hand-made database", tables, buildup=buildup)


def _agree(model: AeroModel, daveml, points) -> None:
    ours = model.evaluate(**points)
    theirs = evaluate_exported(daveml, **points)
    for coefficient in COEFFICIENTS:
        np.testing.assert_allclose(
            theirs["total"][coefficient], ours.total[coefficient], rtol=0, atol=TOLERANCE,
            equal_nan=True,
        )  # fmt: skip
        for name, value in ours.components[coefficient].items():
            np.testing.assert_allclose(
                theirs["components"][coefficient][name], value, rtol=0, atol=TOLERANCE,
                equal_nan=True, err_msg=f"{coefficient}.{name}",
            )  # fmt: skip


@pytest.mark.parametrize("method", ["projection", "case_logic", "body"])
def test_hand_made_database_exports_exactly(method) -> None:
    model = AeroModel(small_database(method))
    daveml = parse_daveml(daveml_string(database_to_daveml(model, check_cases=4)), "small")
    assert all(result.passed for result in daveml.run_check_cases())
    points = envelope_points(model, 1500, seed=2)
    points["V"][:40] = np.linspace(0.5, 8.0, 40)  # below the 5 ft/s rate minimum airspeed
    points["dh"][40:80] = np.linspace(-25.0, 25.0, 40)  # beyond the 'error'-policy table
    _agree(model, daveml, points)
    # NaN inputs give NaN exactly where the kernel gives NaN.
    for name in ("alpha", "beta", "dh", "p", "V", "vx"):
        nan_points = {k: v[:4].copy() for k, v in points.items()}
        nan_points[name][0] = np.nan
        _agree(model, daveml, nan_points)
    # The input called vx keeps its name; the exporter's own vx moved aside.
    assert daveml.variables["vx"].is_input and not daveml.variables["vx_2"].is_input
    # 'error' has no DAVE-ML equivalent: written as neither (the kernel holds there as well).
    gains = [f for f in daveml.functions if f.table.name == "gain"]
    assert len(gains) == 2 and all(f.independents[0].extrapolate == "neither" for f in gains)
    # Cn has no component: its total is the constant 0.
    assert evaluate_exported(daveml, **{k: v[:3] for k, v in points.items()})["total"]["Cn"][0] == (
        0.0
    )


def test_hand_made_database_round_trip(tmp_path) -> None:
    database = small_database()
    path = export_database(database, tmp_path / "small.dml")
    report = import_daveml(path, tmp_path / "small_db")
    assert report.kind == "highalpha" and report.unchanged and not report.notes
    back = load_database(tmp_path / "small_db")
    assert back.digest == database.digest
    assert back.buildup == database.buildup
    for name, table in database.tables.items():
        assert back.tables[name] == table  # values, axes, unit, policies and provenance
    assert back.tables["gain"].out_of_range[0].value == "error"
    points = envelope_points(AeroModel(database), 400, seed=4)
    ours = AeroModel(database).evaluate(**points)
    again = AeroModel(back).evaluate(**points)
    for coefficient in COEFFICIENTS:
        np.testing.assert_array_equal(again.total[coefficient], ours.total[coefficient])
    # The report of the cited source is a DAVE-ML reference the table points to.
    daveml = read_daveml(path)
    reference = next(
        r for r in daveml.header.references if r.title == "Wind tunnel test report X-1"
    )
    assert (reference.author, reference.date) == ("Doe, Roe", "1999")
    assert daveml.gridded_tables["CX_basic_table"].provenance.document_refs == (reference.ref_id,)


def test_limit_inputs_writes_limiters(tmp_path) -> None:
    model = AeroModel(small_database("projection"))
    limited = parse_daveml(daveml_string(database_to_daveml(model, limit_inputs=True)), "lim")
    free = parse_daveml(daveml_string(database_to_daveml(model)), "free")
    assert (limited.variables["alpha"].min_value, limited.variables["alpha"].max_value) == (
        -10.0,
        40.0,
    )
    assert limited.variables["p"].min_value is None  # unbounded: no limiter
    # Outside the declared range the model evaluates (and flags); the limited file holds.
    outside = {"alpha": 55.0, "beta": 3.0, "V": 300.0, "q": 0.4}
    at_edge = {**outside, "alpha": 40.0}
    ours = model.evaluate(**outside)
    assert ours.outside_envelope
    assert evaluate_exported(free, **outside)["total"]["CX"] == pytest.approx(ours.total["CX"])
    edge = model.evaluate(**at_edge).total["CX"]
    assert evaluate_exported(limited, **outside)["total"]["CX"] == pytest.approx(edge)
    assert abs(edge - ours.total["CX"]) > 1e-3  # the two semantics really differ there


def _edit(path: Path, old: str, new: str, target: Path) -> Path:
    text = path.read_text(encoding="utf-8")
    assert old in text
    target.write_text(text.replace(old, new, 1), encoding="utf-8")
    return target


def test_edited_tables_import_as_a_new_version(tmp_path) -> None:
    database = small_database()
    path = export_database(database, tmp_path / "small.dml")
    edited = _edit(
        path, "<dataTable>0.8, 1.0, 0.9</dataTable>", "<dataTable>0.8, 1.0, 0.7</dataTable>",
        tmp_path / "edited.dml",
    )  # fmt: skip
    report = import_daveml(edited, tmp_path / "edited_db")
    back = load_database(tmp_path / "edited_db")
    assert not report.unchanged and back.version == "4"
    assert back.parent == {"version": "3", "digest": database.digest}
    assert back.history[-1]["edits"][0]["changed"] == ["tables/gain.json"]
    assert back.tables["gain"].values.tolist() == [0.8, 1.0, 0.7]
    assert back.tables["CX_basic"] == database.tables["CX_basic"]
    # The new version evaluates as the edited file does.
    _agree(AeroModel(back), read_daveml(edited), envelope_points(AeroModel(back), 200, seed=8))


def test_edited_calculation_is_refused(tmp_path) -> None:
    path = export_database(small_database(), tmp_path / "small.dml")
    # Change the k1 derived variable's sind(beta)**2 into sind(beta)**3.
    edited = _edit(path, "<cn>2.0</cn>", "<cn>3.0</cn>", tmp_path / "edited.dml")
    with pytest.raises(DaveMLImportError, match="no longer match") as error:
        import_daveml(edited, tmp_path / "refused")
    assert "\n" not in str(error.value) and "tables_only=True" in str(error.value)
    assert not (tmp_path / "refused").exists()
    # Taking only its tables is still possible, and says the graph stays in the file.
    report = import_daveml(edited, tmp_path / "tables", tables_only=True)
    assert report.kind == "tables" and report.database.buildup is None
    assert "computational graph stays in the DAVE-ML file" in report.summary()
    # An edited extrapolate flag is caught by name, too.
    flagged = _edit(path, 'extrapolate="both"', 'extrapolate="neither"', tmp_path / "flag.dml")
    with pytest.raises(DaveMLImportError, match="extrapolates"):
        database_from_daveml(flagged)


def test_nesc_f16_tables_equal_the_daveml_functions_at_grid_points(tmp_path, nesc_aero) -> None:
    report = import_daveml(nesc_aero, tmp_path / "nesc")
    assert report.kind == "tables" and not report.skipped
    database = load_database(tmp_path / "nesc")
    assert database.buildup is None and len(database.tables) == 18
    daveml = read_daveml(nesc_aero)
    for name, table in database.tables.items():
        record = table.provenance["daveml"]
        function = next(f for f in daveml.functions if f.name == record["functions"][0])
        grids = np.meshgrid(*(axis.values for axis in table.axes), indexing="ij")
        inputs = {v: 0.0 for v in daveml.inputs} | {"vt": 500.0}
        inputs |= {iv.var_id: g for iv, g in zip(function.independents, grids, strict=True)}
        values = daveml.evaluate(inputs, allow_overrides=True)[function.dependent.var_id]
        np.testing.assert_allclose(table.values, values, rtol=0, atol=1e-12, err_msg=name)
        assert table.variables == tuple(record["independent"])
    # Shared breakpoint sets by bpID: one alpha set for all 18 tables.
    assert set(database.breakpoints) == {"ALPHA1", "BETA1", "BETA2", "DE1"}
    assert all(t.axes[-1] is database.breakpoints["ALPHA1"] or t.axes[-1].name == "ALPHA1"
               for t in database.tables.values())  # fmt: skip
    cx = database.tables["CX_table_def"]
    assert cx.variables == ("el", "alpha") and cx.unit == "1"
    assert database.tables["Cmq_table_def"].unit == "s/rad"  # the file's s_rad
    documents = cx.provenance["documents"]
    assert documents[0]["title"] == "Aircraft Control and Simulation"
    assert cx.provenance["creation_date"] == "2002-03-28"
    assert (
        cx.provenance["daveml"]["sha256"]
        == __import__("hashlib").sha256(nesc_aero.read_bytes()).hexdigest()
    )
    summary = report.summary()
    assert "the computational graph stays in the DAVE-ML file F16_aero.dml" in summary
    assert "16 check cases" in summary


def test_foreign_file_limits_are_reported(tmp_path) -> None:
    good = BAD.parent / "good_all_features.dml"
    report = database_from_daveml(good)
    skipped = dict(report.skipped)
    assert "CD_TABLE" in skipped and "ungridded" in skipped["CD_TABLE"]
    assert any("one value" in reason for reason in skipped.values())
    assert any("interpolate='floor'" in note for note in report.notes)
    cl = report.database.tables["CL_TABLE"]
    assert [p.value for p in cl.out_of_range] == ["clamp", "extrapolate"]
    np.testing.assert_array_equal(cl.values, [[0.0, 1.0, 1.5], [0.0, 0.5, 1.0]])


def test_bad_input_is_refused_in_one_line(tmp_path) -> None:
    path = export_database(small_database(), tmp_path / "small.dml")
    existing = tmp_path / "existing"
    existing.mkdir()
    (existing / "keep.txt").write_text("mine")
    with pytest.raises(DaveMLImportError, match="already exists") as error:
        import_daveml(path, existing)
    assert "\n" not in str(error.value)
    assert [p.name for p in existing.iterdir()] == ["keep.txt"]
    with pytest.raises(DaveMLExportError, match="already exists"):
        export_database(small_database(), path)
    # Malformed and hostile files: the reader's one-line DaveMLError, nothing written.
    for name in ("billion_laughs.dml", "not_well_formed.dml", "cyclic_calculation.dml"):
        with pytest.raises(DaveMLError) as error:
            import_daveml(BAD / name, tmp_path / name)
        assert "\n" not in str(error.value) and name in str(error.value)
        assert not (tmp_path / name).exists()
    with pytest.raises(DaveMLError, match="cannot read file"):
        import_daveml(str(tmp_path / "missing.dml"), str(tmp_path / "out"))
    # A damaged export record names itself.
    damaged = _edit(
        path, '"format": "highalpha-daveml-export/1", ', '"format": "highalpha-daveml-export/1" ',
        tmp_path / "damaged.dml",
    )  # fmt: skip
    with pytest.raises(ValueError, match="not valid JSON") as error:
        database_from_daveml(damaged)
    assert "\n" not in str(error.value)
    # A table-only database has no model to export.
    tables_only = import_daveml(path, tmp_path / "tables", tables_only=True).database
    with pytest.raises(DaveMLExportError, match="no build-up"):
        export_database(tables_only, tmp_path / "again.dml")


def test_import_command_reports(tmp_path) -> None:
    path = export_database(small_database(), tmp_path / "small.dml")
    lines = import_daveml(str(path), str(tmp_path / "db")).summary()
    assert "highalpha export recognised" in lines and "same digest" in lines
    record = json.loads((tmp_path / "db" / "manifest.json").read_text())
    assert record["name"] == "small" and record["version"] == "3"
