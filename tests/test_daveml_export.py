"""DAVE-ML export of the bundled F-16 database: the file evaluates as the project's model does.

The reference for every number is the project's own compiled build-up (:class:`AeroModel`, the
numba kernel); the exported file is evaluated by the independent DAVE-ML reader/evaluator
(:mod:`highalpha.daveml`, MathML trees on numpy arrays and its own table functions). Agreement to
1e-12 at random points of the envelope (with rates, negative deflections and exact zeros) for
every component and total, for both rate decompositions, shows the translation of the build-up
into MathML and DAVE-ML functions is faithful; the round trip through the importer must then give
back the very same database (same digest, same bytes).
"""

from __future__ import annotations

import numpy as np
import pytest

from highalpha.aero import COEFFICIENTS, load_model
from highalpha.cli.db import export_command
from highalpha.database import bundled_databases, load_database
from highalpha.daveml import daveml_string, parse_daveml
from highalpha.daveml.errors import DaveMLExportError
from highalpha.daveml.export import database_to_daveml
from highalpha.daveml.export_checks import envelope_points
from highalpha.daveml.export_record import evaluate_exported, export_record
from highalpha.daveml.import_database import import_daveml
from highalpha.daveml.unit_strings import unit_to_s119

TOLERANCE = 1e-12
DATE = "2024-06-01"


@pytest.fixture(scope="module")
def f16():
    return load_model("f16")


@pytest.fixture(scope="module")
def exported(f16):
    """name -> (model, text of the exported file, the file read back)."""
    result = {}
    for method, cases in (("projection", 12), ("case_logic", 3)):
        model = f16 if method == f16.rate_method else f16.with_rate_method(method)
        text = daveml_string(database_to_daveml(model, check_cases=cases, creation_date=DATE))
        result[method] = (model, text, parse_daveml(text, f"f16-{method}.dml"))
    return result


def _worst(reference: np.ndarray, value: np.ndarray) -> float:
    reference, value = np.asarray(reference), np.asarray(value)
    return float(np.max(np.abs(value - reference) / np.maximum(1.0, np.abs(reference))))


@pytest.mark.parametrize("method", ["projection", "case_logic"])
def test_export_evaluates_as_the_model_at_2000_points(exported, method) -> None:
    model, _, daveml = exported[method]
    assert model.rate_method == method
    points = envelope_points(model, 2000, seed=11)
    # The sample covers what the build-up branches on: negative deflections, rates both ways,
    # exact zeros (sgn(0) = +1), and the whole declared alpha/beta range.
    for name in ("da", "dr", "dh", "beta", "p", "q", "r"):
        assert (points[name] < 0).sum() > 500 and (points[name] == 0).sum() > 20, name
    assert points["alpha"].min() < -70 and points["alpha"].max() > 80
    ours = model.evaluate(**points)
    theirs = evaluate_exported(daveml, **points)
    compared = 0
    for coefficient in COEFFICIENTS:
        assert _worst(ours.total[coefficient], theirs["total"][coefficient]) <= TOLERANCE
        for name, value in ours.components[coefficient].items():
            assert _worst(value, theirs["components"][coefficient][name]) <= TOLERANCE, name
            compared += 1
    assert compared == len(model.component_keys) == 60
    # The rate decomposition written in MathML is the kernel's (highalpha.aero.rates).
    from highalpha.aero import kalviste

    rates = kalviste(*(points[k] for k in ("alpha", "beta", "p", "q", "r")), method=method)
    for name in ("Omega", "p_osc", "q_osc", "r_osc"):
        assert _worst(rates[name], theirs["rates"][name]) <= TOLERANCE
    if method == "case_logic":
        # Both branches and the fallback occur in the sample.
        v_x = np.cos(np.deg2rad(points["alpha"])) * np.cos(np.deg2rad(points["beta"]))
        roll_case = np.isclose(rates["Omega"], points["p"] / v_x)
        assert roll_case.sum() > 50 and (rates["Omega"] == 0).sum() > 50


def test_export_evaluates_single_points(exported) -> None:
    model, _, daveml = exported["projection"]
    points = envelope_points(model, 25, seed=3)
    for k in range(25):
        point = {name: float(values[k]) for name, values in points.items()}
        ours = model.evaluate(**point)
        theirs = evaluate_exported(daveml, **point)
        assert theirs["total"]["Cn"].shape == ()
        for coefficient in COEFFICIENTS:
            assert abs(theirs["total"][coefficient] - ours.total[coefficient]) <= TOLERANCE
            for name, value in ours.components[coefficient].items():
                assert abs(theirs["components"][coefficient][name] - value) <= TOLERANCE


def test_embedded_check_data_pass(exported) -> None:
    model, _, daveml = exported["projection"]
    results = daveml.run_check_cases()
    assert len(results) == 12
    for result in results:
        assert result.passed, str(result)
        # Every total and every component is checked, each far inside its tolerance.
        assert len(result.outputs) == 6 + len(model.component_keys)
        assert result.max_error <= TOLERANCE
        assert len(result.internals) == 4 and result.internal_max_error <= TOLERANCE
    # The first case is at rest with the controls at zero: Omega and its hat rate vanish.
    first = daveml.check_cases[0]
    assert {s.name: s.value for s in first.inputs}["da"] == 0.0
    assert all(s.value == 0.0 for s in first.internals)
    # A wrong file fails its own check data: the tolerance is meaningful.
    broken = exported["projection"][1].replace('initialValue="30.0"', 'initialValue="30.5"', 1)
    assert 'varID="b"' in exported["projection"][1]
    failed = [r for r in parse_daveml(broken, "broken").run_check_cases() if not r.passed]
    assert failed


def test_exported_structure(exported) -> None:
    model, text, daveml = exported["projection"]
    database = model.database
    record = export_record(daveml)
    assert record is not None and record["database"]["digest"] == database.digest
    # Every breakpoint set and table, values unchanged (C order, last axis fastest).
    assert {bp.name for bp in daveml.breakpoints.values()} == set(database.breakpoints)
    for name, table in database.tables.items():
        written = daveml.gridded_tables[record["tables"][name]["gtID"]]
        assert written.name == name
        np.testing.assert_array_equal(written.data.reshape(table.shape), table.values)
        assert written.units == unit_to_s119(table.unit)
        assert written.provenance is not None and written.provenance.description
    # Out-of-range policy -> extrapolate, per function and axis.
    mapping = {"clamp": "neither", "extrapolate": "both"}
    by_gt = {entry["gtID"]: name for name, entry in record["tables"].items()}
    assert len(daveml.functions) == 59  # one lookup per table component, plus eta_dh(dh)
    for function in daveml.functions:
        table = database.tables[by_gt[function.table.gt_id]]
        expected = [mapping[p.value] for p in table.out_of_range]
        assert [iv.extrapolate for iv in function.independents] == expected, function.name
    assert any(iv.extrapolate == "both" for f in daveml.functions for iv in f.independents)
    # Inputs with S-119 units; defaults as initialValue; no limiter by default.
    units = {v: daveml.variables[v].units for v in daveml.inputs}
    assert units == {
        "alpha": "deg", "beta": "deg", "dh": "deg", "da": "deg", "dr": "deg", "dlef": "deg",
        "dsb": "deg", "p": "rad_s", "q": "rad_s", "r": "rad_s", "V": "ft_s", "xcg": "frac",
    }  # fmt: skip
    assert daveml.variables["xcg"].initial_value == 0.35
    assert daveml.variables["alpha"].initial_value is None
    assert all(daveml.variables[v].min_value is None for v in daveml.inputs)
    assert "-80 to 90 deg" in (daveml.variables["alpha"].description or "")
    # Reference constants, outputs: the six totals and every component.
    assert daveml.variables["cbar"].initial_value == 11.32
    outputs = set(daveml.outputs)
    assert set(COEFFICIENTS) <= outputs and {"Cl_aileron", "Cm_cg_transfer"} <= outputs
    assert len(outputs) == 66
    # The cited report is a reference, and the tables from it cite it.
    tp1538 = [r for r in daveml.header.references if r.title == "NASA TP-1538"]
    assert len(tp1538) == 1 and tp1538[0].date == "1979"
    cited = daveml.gridded_tables["CX_basic_table"].provenance.document_refs
    assert cited == (tp1538[0].ref_id,)
    assert daveml.header.version == "f16 version 1"
    # Size of the whole model in one file (the tables are 120 411 numbers).
    assert 1.5e6 < len(text.encode()) < 3.5e6


def test_sgn_convention_at_zero_and_nan(exported, f16) -> None:
    _, _, daveml = exported["projection"]
    da = np.array([3.0, -3.0, 0.0, -0.0, np.nan])
    values = daveml.evaluate({"alpha": 20.0, "V": 400.0, "beta": 5.0, "da": da})
    np.testing.assert_array_equal(values["sgn_da"], [1.0, -1.0, 1.0, 1.0, np.nan])
    # At da = 0 the aileron term is the table at |da| = 0 (zero by construction), not -0 * x.
    ours = f16.evaluate(alpha=20.0, V=400.0, beta=5.0, da=da[:4])
    np.testing.assert_array_equal(values["Cl_aileron"][:4], ours.components["Cl"]["aileron"])
    assert values["Cl_aileron"][2] == 0.0 and np.isnan(values["Cl_aileron"][4])


def test_round_trip_gives_the_same_database(exported, tmp_path) -> None:
    model, text, _ = exported["projection"]
    path = tmp_path / "f16.dml"
    path.write_text(text, encoding="utf-8")
    report = import_daveml(path, tmp_path / "f16_back")
    assert report.kind == "highalpha" and report.unchanged
    back = load_database(tmp_path / "f16_back")
    assert back.digest == model.database.digest
    bundled = bundled_databases()["f16"]
    for relative in sorted(p.relative_to(bundled) for p in bundled.rglob("*") if p.is_file()):
        assert (tmp_path / "f16_back" / relative).read_bytes() == (bundled / relative).read_bytes()
    points = envelope_points(model, 500, seed=5)
    ours = model.evaluate(**points)
    again = load_model(tmp_path / "f16_back").evaluate(**points)
    for coefficient in COEFFICIENTS:
        np.testing.assert_array_equal(again.total[coefficient], ours.total[coefficient])


def test_round_trip_keeps_the_rate_method(exported, tmp_path) -> None:
    model, text, _ = exported["case_logic"]
    path = tmp_path / "variant.dml"
    path.write_text(text, encoding="utf-8")
    import_daveml(path, tmp_path / "variant")
    back = load_model(tmp_path / "variant")
    assert back.rate_method == "case_logic"
    assert back.database.digest == model.database.digest
    points = envelope_points(model, 300, seed=9)
    np.testing.assert_array_equal(
        back.evaluate(**points).total["Cl"], model.evaluate(**points).total["Cl"]
    )


def test_export_command(tmp_path) -> None:
    out = tmp_path / "f16.dml"
    lines = export_command("f16", str(out))
    assert "59 tables" in lines and "12/12 pass" in lines
    assert out.stat().st_size > 1e6
    with pytest.raises(DaveMLExportError, match="already exists") as error:
        export_command("f16", str(out))
    assert "\n" not in str(error.value)
    with pytest.raises(ValueError, match="no such database"):
        export_command(str(tmp_path / "nowhere"), str(tmp_path / "x.dml"))
    assert not (tmp_path / "x.dml").exists()


def test_unit_strings() -> None:
    from highalpha.daveml.import_database import unit_from_s119
    from highalpha.daveml.units import conversion

    pairs = {
        "deg": "deg",
        "rad/s": "rad_s",
        "ft/s": "ft_s",
        "1/rad": "_rad",
        "1/deg": "_deg",
        "ft^2": "ft2",
        "lbf/ft^2": "lbf_ft2",
        "slug*ft^2": "slugft2",
        "1": "nd",
    }
    for ours, s119 in pairs.items():
        assert unit_to_s119(ours) == s119
        assert unit_from_s119(s119) == ours
    # The S-119 strings mean what the project's strings mean (pint through the reader's units).
    assert conversion("ft_s", "kts")[0] == pytest.approx(0.592483801)
    assert conversion("_deg", "_rad")[0] == pytest.approx(180 / np.pi)
    assert unit_to_s119("cbar") == "frac" and unit_from_s119("frac") == "1"
    assert unit_from_s119("furlong_fortnight") == "furlong_fortnight"  # unknown: kept
