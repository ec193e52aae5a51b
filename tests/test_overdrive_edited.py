"""Overdrive after a table edit, recomputing only what the edit changes, against a full
Overdrive of the edited model on the same extractions (the independent reference)."""

from __future__ import annotations

import numpy as np
import pytest

from highalpha.aero import COEFFICIENTS, AeroModel
from highalpha.correlation import overdrive, overdrive_edited
from highalpha.database import Edit, apply_edits
from highalpha.identification import extract_coefficients
from highalpha.synthetic import bundled_campaign, load_campaign


@pytest.fixture(scope="module")
def extracted(f16_model):
    _, points = load_campaign(bundled_campaign())
    chosen = [p for p in points if p.label in ("F01/TP01", "F03/TP01", "F04/TP01", "F05/TP01")]
    extractions = {p.label: extract_coefficients(p.record()) for p in chosen}
    return extractions, overdrive(list(extractions.items()), f16_model)


@pytest.mark.parametrize(
    "edit",
    [
        Edit("add", "CZ_basic", {"alpha": (22.5, 50.0)}, 0.25),  # a force: moved to the c.g.
        Edit("scale", "Cm_basic", {"alpha": (10.0, 40.0)}, 1.1),
        Edit("mirror_sideslip", "Cl_basic", {"alpha": (30.0, 50.0), "beta": (-30.0, 0.0)}),
        Edit("add", "CY_basic", {}, 0.01),  # fills the zero beta = 0 row: new free cells
    ],
    ids=lambda e: f"{e.kind}-{e.table}",
)
def test_equal_to_a_full_overdrive(f16_model, extracted, edit: Edit) -> None:
    extractions, before = extracted
    model = AeroModel(apply_edits(f16_model.database, [edit], "edited"))
    fast = overdrive_edited(before, extractions, model, [edit.table])
    full = overdrive(list(extractions.items()), model)
    by_id = {r.id: r for r in full.records}
    for record in fast.records:
        reference = by_id[record.id]
        assert list(record.slices.columns) == list(reference.slices.columns)
        for name in reference.slices.columns:  # the same arithmetic on the same numbers
            assert np.array_equal(
                record.slices[name].to_numpy(), reference.slices[name].to_numpy(), equal_nan=True
            ), (record.id, name)
        for c in COEFFICIENTS:
            assert record.findings[c].rms == reference.findings[c].rms, (record.id, c)
            assert record.findings[c].sentence() == reference.findings[c].sentence()
    for c in COEFFICIENTS:
        # pooled over the records in another order: equal to rounding of the sums
        assert fast.campaign[c].rms == pytest.approx(full.campaign[c].rms, rel=1e-12)
        assert fast.campaign[c].sentence() == full.campaign[c].sentence()
    # what the CZ edit cannot change is reused, not recomputed
    if edit.table == "CZ_basic":
        first = before.records[0]
        assert fast.records[0].findings["CY"] is first.findings["CY"]
