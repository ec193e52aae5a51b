"""Fitting table corrections from Overdrive residuals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from highalpha.aero import AeroModel
from highalpha.correlation.comparison import overdrive
from highalpha.database import Edit, apply_edits, load_edits, save_edits
from highalpha.update import FitError, fit_corrections
from support.synthetic_slices import manoeuvre_states, truth_extraction

TRUTH_EDIT = Edit("add", "CZ_basic", region={"alpha": (22.5, 50.0)}, value=0.25)


@pytest.fixture(scope="module")
def campaign(f16_model):
    truth = AeroModel(apply_edits(f16_model.database, [TRUTH_EDIT], "truth"))
    records = [
        (f"TP{k}", truth_extraction(truth, manoeuvre_states(seed=k), seed=20 + k)) for k in range(3)
    ]
    return truth, overdrive(records, f16_model)


def test_fit_recovers_the_truth_in_well_excited_cells(f16_model, campaign) -> None:
    truth, result = campaign
    fits = fit_corrections(f16_model, [r.slices for r in result.records], ["CZ_basic"])
    fit = fits["CZ_basic"]
    difference = (
        truth.database.tables["CZ_basic"].values - f16_model.database.tables["CZ_basic"].values
    )
    sigma2 = np.median(result.slices["sigma.CZ"]) ** 2
    well = (fit.information * sigma2 >= 50) & (difference != 0)
    assert well.sum() >= 15
    assert np.all(fit.changed[well])  # every well-excited cell with an error changes ...
    assert np.max(np.abs(fit.delta - difference)[well | fit.changed]) <= 0.15 * 0.25  # ... right
    assert not np.any(fit.changed & (difference == 0))  # and none where the truth is the model
    assert np.all(fit.delta[~fit.observed] == 0.0)  # undetermined cells keep their values
    assert np.all(np.isfinite(fit.sigma[fit.observed]))
    report = fit.report()
    assert report["observed_cells"] == int(fit.observed.sum()) < report["cells"]
    assert report["changed_cells"] == int(fit.changed.sum())
    assert report["weighted_rms_after"] < report["weighted_rms_before"]


def test_the_fitted_edit_removes_the_residual(f16_model, campaign, tmp_path: Path) -> None:
    _, result = campaign
    fits = fit_corrections(f16_model, [r.slices for r in result.records], ["CZ_basic"])
    path = save_edits(
        [fits["CZ_basic"].edit("stall normal force", ["TP0", "TP1", "TP2"])], tmp_path / "fit.json"
    )
    edits = load_edits(path)
    updated = AeroModel(apply_edits(f16_model.database, edits, "fitted update"))
    assert updated.database.tables["CZ_basic"].provenance["edits"][-1]["kind"] == "add_table"
    extractions = [(r.id, _as_extraction(r)) for r in result.records]
    again = overdrive(extractions, updated)
    # where the correction acts (at least 80 % of a slice's interpolation weight on changed
    # cells) at most the rest of the error remains; cells the flights do not determine (the
    # stabilator axis, seen only along one line dh(alpha) in these states) keep their values
    share = np.concatenate([fits["CZ_basic"].acts_on(f16_model, r.slices) for r in result.records])
    acts = share >= 0.8
    before = result.slices["residual.CZ"].to_numpy()
    after = again.slices["residual.CZ"].to_numpy()
    assert acts.sum() > 1000
    assert np.sqrt(np.nanmean(after[acts] ** 2)) < 0.25 * np.sqrt(np.nanmean(before[acts] ** 2))
    np.testing.assert_allclose(
        after[(share == 0) & (np.abs(before) < 0.01)],
        before[(share == 0) & (np.abs(before) < 0.01)],
        atol=1e-12,
    )
    assert np.sqrt(np.nanmean(after**2)) < np.sqrt(np.nanmean(before**2))


def _as_extraction(record):
    from highalpha.state import AeroState
    from support.synthetic_slices import FakeExtraction

    s = record.slices
    state = AeroState(
        **{
            k: s[k].to_numpy()
            for k in ("alpha", "beta", "V", "p", "q", "r", "dh", "da", "dr", "dlef", "dsb", "xcg")
        },
        time=s["time"].to_numpy(),
    )
    coefficients = {c: s[f"flight.{c}"].to_numpy() for c in ("CX", "CY", "CZ", "Cl", "Cm", "Cn")}
    sigma = {c: s[f"sigma.{c}"].to_numpy() for c in coefficients}
    return FakeExtraction(
        s["time"].to_numpy(), coefficients, sigma, state, s["valid"].to_numpy(bool)
    )


def test_fit_errors(f16_model, campaign) -> None:
    _, result = campaign
    chunks = [r.slices for r in result.records]
    with pytest.raises(FitError, match="no table 'CQ'"):
        fit_corrections(f16_model, chunks, ["CQ"])
    with pytest.raises(FitError, match="no valid slices"):
        fit_corrections(f16_model, [c[c["alpha"] > 200] for c in chunks], ["CZ_basic"])
