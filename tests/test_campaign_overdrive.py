"""Overdrive, fit and demo on the bundled campaign, flown by the simulation with the truth."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from highalpha.aero import AeroModel
from highalpha.correlation.comparison import overdrive
from highalpha.database import apply_edits
from highalpha.synthetic import bundled_campaign, load_campaign
from highalpha.update import fit_corrections


@pytest.fixture(scope="module")
def baseline(f16_model):
    _, points = load_campaign(bundled_campaign())
    records = [(p.label, p.record()) for p in points]
    return records, overdrive(records, f16_model)


def test_overdrive_names_the_two_truth_differences(baseline) -> None:
    _, result = baseline
    assert all(r.ok for r in result.records)
    campaign = result.campaign
    cz, cl = campaign["CZ"], campaign["Cl"]
    # Truth: normal force lowered 0.25 between 22.5 and 50 deg (CZ +0.25, positive down).
    assert cz.significant and cz.top_component == "basic"
    correction = cz.ranking[0].main_correction()
    assert correction["delta"] == pytest.approx(0.25, rel=0.2)
    assert 20.0 <= correction["alpha"][0] <= 30.0 and 45.0 <= correction["alpha"][1] <= 55.0
    # Truth: rolling moment mirrored at negative sideslip between 35 and 45 deg alpha.
    assert cl.significant and cl.top_component == "basic"
    assert cl.worst_region["beta"][1] <= 0.0
    assert cl.worst_region["alpha"][0] >= 25.0 and cl.worst_region["alpha"][1] <= 55.0
    # The mirror changes Cl_basic by -0.005..-0.015 at beta < 0, alpha 35..45 (cells of the
    # truth difference); barely excited breakpoints (alpha 0, beta >= 0) must not be named.
    correction = cl.ranking[0].main_correction()
    assert correction["beta_side"] == "beta<0" and -0.015 <= correction["delta"] <= -0.004
    assert 30.0 <= correction["alpha"][0] and correction["alpha"][1] <= 50.0
    for c in ("CX", "CY", "Cm", "Cn"):
        assert not campaign[c].significant, campaign[c].sentence()


def test_fitted_update_reduces_the_normal_force_residual(f16_model, baseline) -> None:
    records, result = baseline
    fits = fit_corrections(f16_model, [r.slices for r in result.records], ["CZ_basic"])
    updated = AeroModel(apply_edits(f16_model.database, [fits["CZ_basic"].edit()], "fit"))
    again = overdrive(records, updated)
    # Where the correction acts (every CZ_basic corner of the slice changed) the residual is
    # down to the extraction noise (RMS sigma about 0.03); the cells the flights do not
    # determine (large sideslip, the ends of the truth's blend) keep their values.
    acts = (
        np.concatenate([fits["CZ_basic"].acts_on(f16_model, r.slices) for r in result.records])
        > 0.999
    )
    before = result.slices["residual.CZ"].to_numpy()
    after = again.slices["residual.CZ"].to_numpy()
    sigma = np.sqrt(np.nanmean(result.slices["sigma.CZ"].to_numpy()[acts] ** 2))
    assert np.sqrt(np.nanmean(before[acts] ** 2)) > 5 * sigma
    assert np.sqrt(np.nanmean(after[acts] ** 2)) < 1.2 * sigma
    assert np.sqrt(np.nanmean(after**2)) < np.sqrt(np.nanmean(before**2)) / 2


@pytest.mark.slow
def test_demo_runs_end_to_end(f16_model, tmp_path: Path) -> None:
    import json

    from typer.testing import CliRunner

    from highalpha.cli import app
    from highalpha.database import load_database

    out = tmp_path / "demo"
    result = CliRunner().invoke(app, ["demo", "--out", str(out)])
    assert result.exit_code == 0, result.stderr[-2000:]
    text = (out / "index.html").read_text()
    assert "Overdrive of the baseline model" in text and "Replays against the flight" in text
    _, points = load_campaign(bundled_campaign())
    assert len(list((out / "replays").glob("*.png"))) == len(points) == 24
    # the reference: Overdrive of one test point run here with the model the demo wrote
    summary = json.loads((out / "summary.json").read_text())
    updated = AeroModel(load_database(out / "f16-updated"))
    point = next(p for p in points if p.label == "F02/TP01")  # 25 deg: the fitted CZ region
    for key, model in (("baseline", f16_model), ("updated", updated)):
        (record,) = overdrive([(point.label, point.record())], model, progress=False).records
        stated = next(r for r in summary[key]["records"] if r["id"] == point.label)
        for name, finding in record.findings.items():
            # the same slices and model: only the order of a sum differs
            assert stated["coefficients"][name]["rms"] == pytest.approx(finding.rms, rel=1e-12)


def _flown(truth_db, tmp_path: Path, name: str):
    from highalpha.synthetic import generate

    point = generate(truth_db, name, tmp_path / name, seed=5)
    return name, point.record()  # each generated point is F01/TP01: name it by its manoeuvre


def test_flown_with_the_model_as_truth_residuals_stay_within_uncertainty(
    f16_model, tmp_path: Path
) -> None:
    records = [_flown(f16_model.database, tmp_path, n) for n in ("alpha-sweep-tv", "rolls-30")]
    result = overdrive(records, f16_model)
    for c, finding in result.campaign.items():
        assert not finding.significant, finding.sentence()
        sigma = np.sqrt(np.nanmean(result.slices[f"sigma.{c}"] ** 2))
        assert finding.rms <= 1.2 * sigma, (c, finding.rms, sigma)


def test_flown_with_one_table_region_changed(f16_model, tmp_path: Path) -> None:
    from highalpha.database import Edit

    truth = apply_edits(
        f16_model.database,
        [Edit("add", "CZ_basic", region={"alpha": (22.5, 50.0)}, value=0.25)],
        "truth: normal force lowered",
    )
    result = overdrive([_flown(truth, tmp_path, "alpha-sweep-tv")], f16_model)
    cz = result.campaign["CZ"]
    assert cz.significant and cz.top_component == "basic"
    assert cz.ranking[0].main_correction()["delta"] == pytest.approx(0.25, rel=0.2)
    for c in ("CX", "CY", "Cl", "Cm", "Cn"):
        assert not result.campaign[c].significant, result.campaign[c].sentence()


@pytest.fixture(scope="module")
def updated(f16_model, baseline):
    """The campaign's fitted update of the two tables the attribution names."""
    _, result = baseline
    fits = fit_corrections(f16_model, [r.slices for r in result.records], ["CZ_basic", "Cl_basic"])
    edits = [fit.edit() for fit in fits.values()]
    return fits, AeroModel(apply_edits(f16_model.database, edits, "fitted update"))


def test_the_fit_recovers_both_truth_differences_in_the_excited_cells(f16_model, baseline, updated):
    from highalpha.synthetic import vista_truth_database

    _, result = baseline
    fits, _ = updated
    truth = vista_truth_database()
    for name in ("CZ_basic", "Cl_basic"):
        fit = fits[name]
        difference = truth.tables[name].values - f16_model.database.tables[name].values
        sigma2 = np.nanmedian(result.slices[f"sigma.{fit.coefficient}"]) ** 2
        excited = fit.information * sigma2 >= 50  # 50 slices' worth of information
        assert excited.sum() >= 15, name
        error = np.abs(fit.delta - difference)[excited]
        assert error.max() <= 0.15 * np.abs(difference).max(), (name, error.max())


def test_the_update_removes_at_least_80_percent_of_the_model_error(baseline, updated) -> None:
    records, result = baseline
    _, model = updated
    again = overdrive(records, model)
    for c in ("CZ", "Cl"):
        before, after = result.residual_rms(c), again.residual_rms(c)
        # Noise (sigma RMS) is 0.023 in CZ and 0.0011 in Cl: the total RMS cannot drop 5x in
        # Cl (0.0025 -> 0.0011 with the truth model itself); the model error can.
        assert after["model_error"] <= before["model_error"] / 5, (c, before, after)
        assert after["total"] < before["total"]
    for c in ("CX", "CY", "Cm", "Cn"):  # untouched coefficients stay as they were
        assert again.residual_rms(c)["total"] == pytest.approx(result.residual_rms(c)["total"])


@pytest.mark.slow
def test_replays_move_towards_the_flights(f16_model, updated) -> None:
    """The update brings every replay that can judge a model closer to the flight.

    Properties, not counts: (1) the truth model is inside the tolerances in every replay (the
    tolerances are attainable); (2) a replay of a flight that stays where the truth is the model
    (alpha below 17.5 deg, where the blended CZ change starts) is the truth's replay, so the
    original model is inside there, and it is outside in every replay of a flight that reaches
    alpha 25 deg (a CZ error of 0.25, ten per-slice noise sigmas, sustained); (3) the update puts
    no replay outside that was inside; (4) in every well-conditioned replay (nudges far below the
    fit's resolution leave it where it is, :func:`replay_conditioning`) every judged channel is
    closer to the flight with the update, and (5) the median alpha deviation of those replays
    drops at least five-fold, as the fit removes at least 80 % of the model error (asserted by
    the Overdrive test above; in a well-conditioned replay the deviation is about linear in it).
    The counts of replays brought inside are measured in docs/validation/replay.md.
    """
    from highalpha.synthetic import vista_truth_database
    from highalpha.synthetic.replays import replay_source
    from highalpha.validation.replay import replay_conditioning, replay_flight

    _, model = updated
    truth = AeroModel(vista_truth_database())
    _, points = load_campaign(bundled_campaign())
    models = {"original": f16_model, "updated": model, "truth": truth}
    truth_outside, inside_expected, outside_expected, worse, closer, alpha_ratio = (
        [],
        [],
        [],
        [],
        [],
        [],
    )
    for point in points:
        flight = replay_source(point, truth, pilot_segment_s=10.0)
        results = replay_flight(flight, models)
        results += replay_flight(flight, models, pilot_segment_s=10.0, kinds=("pilot",))
        reached = float(np.max(flight.history["alpha"]))
        by_kind: dict[tuple[str, float | None], dict[str, object]] = {}
        for r in results:
            by_kind.setdefault((r.kind, r.segment_s), {})[r.model] = r
        judged = [group["updated"] for group in by_kind.values() if not group["original"].passed]
        nudges = dict(zip(map(id, judged), replay_conditioning(flight, model, judged), strict=True))
        for (kind, segment), group in by_kind.items():
            label = (point.label, kind, segment)
            original, new = group["original"], group["updated"]
            if not group["truth"].passed:
                truth_outside.append(label)
            if reached < 17.5 and not original.passed:
                inside_expected.append(label)
            if reached > 25.0 and original.passed:
                outside_expected.append(label)
            if original.passed:
                if not new.passed:
                    worse.append(label)
                continue
            if nudges[id(new)]:
                continue  # ill-conditioned: a nudge of 1/20 of a slice's sigma moves it outside
            before, after = original.comparison, new.comparison
            channels = before["passed"].dropna().index
            farther = [
                c
                for c in channels
                if after.loc[c, "rms_difference"] >= before.loc[c, "rms_difference"]
            ]
            if farther:
                closer.append((label, farther))
            alpha_ratio.append(
                after.loc["alpha", "rms_difference"] / before.loc["alpha", "rms_difference"]
            )
    assert not truth_outside, truth_outside
    assert not inside_expected, inside_expected
    assert not outside_expected, outside_expected
    assert not worse, worse
    assert not closer, closer
    assert len(alpha_ratio) >= 10, "too few well-conditioned replays to judge the update"
    assert np.median(alpha_ratio) <= 0.2, sorted(alpha_ratio)
