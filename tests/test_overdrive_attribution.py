"""Overdrive on extractions from a truth model: the summary names coefficient, component, region."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest

from highalpha.aero import COEFFICIENTS, AeroModel
from highalpha.correlation.attribution import Attribution, sensitivity_model
from highalpha.correlation.comparison import compare_extraction, overdrive
from highalpha.correlation.reports import write_report
from highalpha.database import Edit, apply_edits
from support.synthetic_slices import manoeuvre_states, truth_extraction

NORMAL_FORCE = Edit("add", "CZ_basic", region={"alpha": (22.5, 50.0)}, value=0.25)
ROLL_MIRROR = Edit(
    "mirror_sideslip", "Cl_basic", region={"alpha": (35.0, 40.0), "beta": (-30.0, 0.0)}
)


def _truth(model, *edits):
    return AeroModel(apply_edits(model.database, list(edits), "truth"))


def test_normal_force_error_is_found_in_the_basic_table(f16_model) -> None:
    truth = _truth(f16_model, NORMAL_FORCE)
    result = compare_extraction(truth_extraction(truth, manoeuvre_states()), f16_model, "TP1")
    finding = result.findings["CZ"]
    assert finding.significant and finding.top_component == "basic"
    low, high = finding.worst_region["alpha"]
    assert 15.0 <= low <= 25.0 and 45.0 <= high <= 55.0
    correction = finding.ranking[0].main_correction()
    assert correction["delta"] == pytest.approx(0.25, rel=0.15)
    assert correction["alpha"] == (25.0, 50.0)
    for c in ("CX", "CY", "Cl", "Cm", "Cn"):
        assert not result.findings[c].significant, result.findings[c].sentence()


def test_rolling_moment_asymmetry_is_found_at_negative_sideslip(f16_model) -> None:
    truth = _truth(f16_model, ROLL_MIRROR)
    result = compare_extraction(truth_extraction(truth, manoeuvre_states()), f16_model, "TP2")
    finding = result.findings["Cl"]
    assert finding.significant and finding.top_component == "basic"
    assert finding.worst_region["beta"][1] <= 0.0
    low, high = finding.worst_region["alpha"]
    assert low >= 30.0 and high <= 45.0
    assert finding.ranking[0].main_correction()["beta_side"] == "beta<0"
    for c in ("CX", "CY", "CZ", "Cm", "Cn"):
        assert not result.findings[c].significant, result.findings[c].sentence()


def test_two_errors_at_once_over_a_campaign(f16_model, tmp_path) -> None:
    truth = _truth(f16_model, NORMAL_FORCE, ROLL_MIRROR)
    records = [
        (f"TP{k}", truth_extraction(truth, manoeuvre_states(seed=k), seed=10 + k)) for k in range(3)
    ]
    result = overdrive(records, f16_model)
    summary = result.summary()
    assert [r["id"] for r in summary["records"]] == ["TP0", "TP1", "TP2"]
    campaign = result.campaign
    assert campaign["CZ"].top_component == "basic" and campaign["Cl"].top_component == "basic"
    for c in ("CX", "CY", "Cm", "Cn"):
        assert not campaign[c].significant
    page = write_report(result, tmp_path / "report")
    assert "TP1" in page.read_text() and (tmp_path / "report" / "records" / "TP1.html").is_file()
    assert (tmp_path / "report" / "png" / "TP0_CZ.png").read_bytes()[:4] == b"\x89PNG"
    pages = {k: (tmp_path / "report" / "records" / f"TP{k}.html").read_text() for k in range(3)}
    assert 'href="TP0.html" rel="prev"' in pages[1] and 'href="TP2.html" rel="next"' in pages[1]
    assert 'rel="prev"' not in pages[0] and 'rel="next"' not in pages[2]
    assert all('href="../index.html" rel="index"' in page for page in pages.values())
    assert "<title>TP1: Overdrive</title>" in pages[1]
    for text in ("CX, -", "CX components, -", "angle, deg", "deflection, deg", "time, s",
                 "flight CX +-2 sigma"):  # fmt: skip
        assert f'"{text}"' in pages[1], text
    json.loads((tmp_path / "report" / "summary.json").read_text())
    named = write_report(result, tmp_path / "named", png=["CZ", "Cl"])
    assert sorted(p.name for p in (named.parent / "png").glob("TP0_*.png")) == [
        "TP0_CZ.png",
        "TP0_Cl.png",
    ]
    with pytest.raises(ValueError, match="unknown coefficient 'CQ'"):
        write_report(result, tmp_path / "bad", png=["CQ"])


def test_campaign_merges_the_records_sums_to_the_pooled_slices(f16_model) -> None:
    """The campaign attribution merges each record's sums; the reference is one attribution
    fed every record's slices in turn (the same sums, added in another order)."""
    truth = _truth(f16_model, NORMAL_FORCE, ROLL_MIRROR)
    records = [
        (f"TP{k}", truth_extraction(truth, manoeuvre_states(seed=k), seed=30 + k)) for k in range(3)
    ]
    result = overdrive(records, f16_model, workers=1)
    sensitivity = sensitivity_model(f16_model)
    for c in COEFFICIENTS:
        pooled = Attribution(c, f16_model)
        for record in result.records:
            slices = record.slices
            n = len(slices)
            inputs = {name: slices[name].to_numpy(float) for name in f16_model.inputs}
            matrix = np.empty((len(sensitivity.component_keys), n))
            stacked = sensitivity.stack_inputs(**inputs)
            sensitivity.evaluate_into(stacked, matrix, np.empty((6, n)), np.empty(n, np.int64))
            columns = (f"residual.{c}", f"sigma.{c}", "alpha", "beta")
            pooled.add_matrix(*(slices[k].to_numpy(float) for k in columns), matrix)
        merged = result.campaign[c]
        reference = pooled.finding()
        assert merged.rms == pytest.approx(reference.rms, rel=1e-12)
        assert merged.bias == pytest.approx(reference.bias, rel=1e-9, abs=1e-15)
        assert merged.sentence() == reference.sentence()
        assert [f.component for f in merged.ranking] == [f.component for f in reference.ranking]
        for a, b in zip(merged.ranking, reference.ranking, strict=True):
            assert a.explained == pytest.approx(b.explained, rel=1e-9, abs=1e-12)
        assert len(merged.regions) == len(reference.regions)
    # the sums travel sparse: their non-zero entries only, which rebuild them exactly
    rebuilt = Attribution(c, f16_model)
    rebuilt.merge(pooled.partial())
    for name in ("stats", "lagged", "grams", "cross", "sensitivity_lags"):
        assert np.array_equal(getattr(rebuilt, name), getattr(pooled, name))
    assert np.count_nonzero(pooled.grams) < pooled.grams.size / 10


def test_the_sensitivity_model_stays_out_of_the_models_pickle(f16_model) -> None:
    """A worker gets the model alone (the pickle is the same bytes before and after the
    sensitivity model is derived) and derives its own: the same table masks."""
    model = AeroModel(f16_model.database)
    before = pickle.dumps(model, protocol=pickle.HIGHEST_PROTOCOL)
    here = sensitivity_model(model)
    assert sensitivity_model(model) is here  # derived once per process
    after = pickle.dumps(model, protocol=pickle.HIGHEST_PROTOCOL)
    assert after == before
    received = pickle.loads(after)
    assert received.derived == {}
    theirs = sensitivity_model(received)
    assert theirs is not here and theirs.database.tables.keys() == here.database.tables.keys()
    for name, table in here.database.tables.items():
        assert np.array_equal(theirs.database.tables[name].values, table.values), name


def test_model_equal_to_truth_gives_residuals_within_uncertainty(f16_model) -> None:
    result = compare_extraction(truth_extraction(f16_model, manoeuvre_states()), f16_model)
    for c, finding in result.findings.items():
        sigma = result.slices[f"sigma.{c}"].to_numpy()
        assert not finding.significant
        assert finding.rms <= 1.1 * np.sqrt(np.mean(sigma**2)), c


def test_a_failing_record_does_not_stop_the_others(f16_model) -> None:
    good = truth_extraction(f16_model, manoeuvre_states(n=2000))
    result = overdrive([("good", good), ("bad", object())], f16_model)
    assert result.records[0].ok and not result.records[1].ok
    assert result.records[1].error


def test_dropouts_affect_only_their_slices(f16_model) -> None:
    extraction = truth_extraction(f16_model, manoeuvre_states(n=4000), noise=False)
    extraction.valid[1000:1010] = False
    extraction.coefficients["Cl"][1000:1010] = np.nan
    result = compare_extraction(extraction, f16_model)
    residual = result.slices["residual.Cl"].to_numpy()
    assert np.isnan(residual[1000:1010]).all()
    assert np.isfinite(residual[:1000]).all() and np.isfinite(residual[1010:]).all()
    assert np.nanmax(np.abs(residual)) < 1e-12
