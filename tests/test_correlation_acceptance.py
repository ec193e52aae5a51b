"""Acceptance of the correlation loop on flown campaigns with one known truth error each.

Every case flies a small campaign with the ``f16`` model changed by one edit (the reference is
that edit: the truth difference of the table) and recorded with the default instrumentation;
Overdrive must attribute the residual to the edited table (or an ambiguous group holding it,
with the separating manoeuvre or the reason none exists named) in the edited region and find
nothing else at 3 sigma, and the fit of the table must recover the truth difference within
15 % of its largest value in every cell it changes and change no cell where the truth is the
model. The null campaign (truth = model) gives no finding and changes no cell. The cases and
their checks are those of ``benchmarks/report_correlation.py``, which prints the figures.
"""

from __future__ import annotations

import pytest
from benchmarks.report_correlation import CASES, design_points, run_case, run_null

from highalpha.aero import load_model
from highalpha.synthetic.design import design_data

pytestmark = pytest.mark.slow

#: Cases that do not meet the claim today, with what was measured
#: (docs/validation/correlation.md); strict, so that a fix shows.
SHORTFALLS: dict[str, str] = {}


@pytest.fixture(scope="module")
def model_and_records():
    model = load_model("f16")
    return model, design_data(model.database, fly_missing=False)


@pytest.mark.parametrize(
    "case",
    [
        pytest.param(c, marks=pytest.mark.xfail(reason=SHORTFALLS[c.name], strict=True))
        if c.name in SHORTFALLS
        else c
        for c in CASES
    ],
    ids=[c.name for c in CASES],
)
def test_campaign_with_one_truth_error(model_and_records, case) -> None:
    model, records = model_and_records
    # seeded sensor noise (seed 1 of the report); the truth edit is the reference
    outcome = run_case(model, case, records, seed=1)
    assert outcome["named"], outcome["finding"]
    assert not outcome["other_regions"], outcome["other_regions"]
    assert not outcome["other_coefficients"], outcome["other_coefficients"]
    assert outcome["cells_changed"] > 0, outcome["finding"]
    # 15 %: the claim (the fit's 95 % interval is within a third of a 6-sigma correction)
    assert outcome["worst_recovery_error"] <= 0.15
    assert outcome["changed_where_truth_is_model"] == 0


@pytest.mark.parametrize("case", [c for c in CASES if c.designed], ids=lambda c: c.name)
def test_designed_cases_fly_the_design_choice(model_and_records, case) -> None:
    # the points these cases fly are the tool's choice, not the report's: the manoeuvre
    # `flighttest design` ranks first for the table in each band of the edit
    model, records = model_and_records
    assert case.points == design_points(model, records, case)


def test_null_campaign_finds_nothing_and_changes_nothing(model_and_records) -> None:
    model, _ = model_and_records
    outcome = run_null(model, seed=2)
    assert not outcome["findings"], outcome["findings"]
    assert not any(outcome["cells_changed"].values()), outcome["cells_changed"]
