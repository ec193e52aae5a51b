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


def test_records_from_ideal_sensors_fit(f16_model) -> None:
    # stated sigma 0 (ideal sensors): the slices weigh alike and the residuals set the scale
    truth = AeroModel(apply_edits(f16_model.database, [TRUTH_EDIT], "truth"))
    records = []
    for k in range(2):
        extraction = truth_extraction(truth, manoeuvre_states(n=4000, seed=k), noise=False)
        extraction.uncertainty = {c: np.zeros_like(v) for c, v in extraction.uncertainty.items()}
        records.append((f"TP{k}", extraction))
    result = overdrive(records, f16_model)
    fit = fit_corrections(f16_model, [r.slices for r in result.records], ["CZ_basic"])["CZ_basic"]
    difference = (
        truth.database.tables["CZ_basic"].values - f16_model.database.tables["CZ_basic"].values
    )
    assert fit.changed.sum() >= 10
    # noise-free: the correction is the truth difference, but for what the pull towards zero
    # of the cells the slices barely touch leaves to their neighbours (within 2 %)
    np.testing.assert_allclose(fit.delta[fit.changed], difference[fit.changed], atol=0.02 * 0.25)


def test_flights_without_model_error_change_no_cell(f16_model) -> None:
    records = [
        (f"TP{k}", truth_extraction(f16_model, manoeuvre_states(n=6000, seed=k), seed=40 + k))
        for k in range(3)
    ]
    result = overdrive(records, f16_model)
    chunks = [r.slices for r in result.records]
    fits = fit_corrections(f16_model, chunks, ["CZ_basic", "Cl_basic", "dCl_da", "Cn_basic"])
    assert sum(int(fit.determined.sum()) for fit in fits.values()) > 100
    for name, fit in fits.items():
        assert not fit.changed.any(), (name, fit.largest())


def test_intervals_cover_the_truth_with_white_noise(f16_model) -> None:
    # white noise of the stated sigma: the 95 % intervals hold the truth in 95 % of the
    # determined cells (25 realisations of about 40 cells: +-2.5 % at 2 sigma of a binomial)
    edit = Edit("add", "CZ_basic", region={"alpha": (20.0, 40.0)}, value=0.1, blend={"alpha": 5.0})
    truth = AeroModel(apply_edits(f16_model.database, [edit], "truth"))
    difference = (
        truth.database.tables["CZ_basic"].values - f16_model.database.tables["CZ_basic"].values
    )
    states = manoeuvre_states(n=6000, seed=3)
    inside, count = 0, 0
    for seed in range(25):
        result = overdrive([("TP", truth_extraction(truth, states, seed=seed))], f16_model)
        fit = fit_corrections(f16_model, [result.records[0].slices], ["CZ_basic"])["CZ_basic"]
        low, high = fit.interval(0.95)
        d = fit.determined
        inside += int(np.sum((difference[d] >= low[d]) & (difference[d] <= high[d])))
        count += int(d.sum())
    assert count > 800
    assert abs(inside / count - 0.95) < 0.025


def test_a_rate_derivative_is_fitted_like_a_table_without_a_factor(f16_model) -> None:
    # Cmq multiplies q c / (2 V), about 0.01 here: its cells are observed and pulled towards
    # zero in slices at that factor, so a 40 % error of it is recovered where the pitch rate
    # shows it, and no cell changes where the truth is the model
    edit = Edit("scale", "Cmq", region={"alpha": (20.0, 40.0)}, value=0.6, blend={"alpha": 5.0})
    truth = AeroModel(apply_edits(f16_model.database, [edit], "truth"))
    difference = truth.database.tables["Cmq"].values - f16_model.database.tables["Cmq"].values
    records = []
    for k in range(2):
        states = manoeuvre_states(n=6000, seed=50 + k)
        states.q = 0.6 * np.sin(1.3 * states.time + k)  # rad/s: q c / (2 V) up to 0.011
        records.append((f"TP{k}", truth_extraction(truth, states, seed=60 + k)))
    result = overdrive(records, f16_model)
    fit = fit_corrections(f16_model, [r.slices for r in result.records], ["Cmq"])["Cmq"]
    assert fit.changed.sum() >= 3
    assert np.all(fit.changed[(difference != 0) & fit.determined])
    # 15 %: the claim of the acceptance report (a 6-sigma correction's interval and the
    # first-order fit of a scaled table); the truth difference is the reference
    errors = np.abs(fit.delta - difference)[fit.changed]
    assert errors.max() <= 0.15 * np.abs(difference).max()
    assert not np.any(fit.changed & (difference == 0))
