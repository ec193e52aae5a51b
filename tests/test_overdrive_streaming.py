"""Overdrive of a record in chunks (``overdrive_streaming``) against the one-pass Overdrive.

Reference: the per-slice table of the one-pass Overdrive: each coefficient's RMS residual is
recomputed here from its ``residual.*`` column over the valid slices. The chunks overlap by more
than any differentiation half-window, so the chunked extraction sees the same neighbours at the
chunk edges and the residuals are the same numbers (tolerance: summation order, 1e-12).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from highalpha.aero import COEFFICIENTS, load_model
from highalpha.correlation import overdrive, overdrive_streaming, stream
from highalpha.flight import read_record
from highalpha.synthetic import bundled_campaign


@pytest.fixture(scope="module")
def record_and_model():
    # F05/TP01: the alpha sweep through the truth's lowered normal force (22.5..50 deg)
    record = read_record(bundled_campaign() / "F05" / "TP01" / "record.parquet")
    return record, load_model("f16")


@pytest.mark.parametrize("chunk", [400, 1000, 65_536])
def test_chunked_overdrive_gives_the_one_pass_residuals(record_and_model, chunk):
    record, model = record_and_model
    batch = overdrive([record], model).records[0]
    slices = batch.slices
    valid = slices["valid"].to_numpy(bool)
    streamed = overdrive_streaming(record, model, chunk=chunk)
    assert streamed.slices == len(record) and streamed.valid_slices == int(valid.sum())
    assert streamed.chunks == -(-len(record) // chunk)
    for coefficient in COEFFICIENTS:
        residual = slices[f"residual.{coefficient}"].to_numpy()[valid]
        reference = float(np.sqrt(np.mean(residual**2)))
        assert abs(streamed.findings[coefficient].rms - reference) <= 1e-12 * reference
        assert streamed.findings[coefficient].significant == batch.findings[coefficient].significant
    # the truth's normal-force error is what both find
    assert streamed.findings["CZ"].significant and streamed.findings["CZ"].rms > 0.1


def test_shared_lagged_products_are_each_attributions_own(record_and_model, monkeypatch):
    """Components of CX, CZ and Cm (and of CY, Cl, Cn) with equal sensitivities take their
    lagged products from one another: the findings must be those of every attribution summing
    its own, bit for bit (the same terms in the same order), also when links break part-way.

    Reference: the same chunks with no link at all. Drop-outs in alpha and in a rate exercise
    the slices left out.
    """
    record, model = record_and_model
    rng = np.random.default_rng(19)
    record = record.select(slice(0, len(record)))
    for name in ("alpha_vane", "q"):
        values = np.array(record.channels[name], float)
        values[rng.choice(values.size, 25, replace=False)] = np.nan
        record.channels[name] = values

    def findings() -> str:
        result = overdrive_streaming(record, model, chunk=400)
        return json.dumps({c: f.to_dict() for c, f in result.findings.items()}, sort_keys=True)

    shared = findings()
    plan = stream._SharedLags.plan
    calls = {"n": 0}

    def breaking(self, matrix, residuals):
        calls["n"] += 1
        if calls["n"] == 3 and self.links:
            self.links = self.links[::2]  # half the links break at the third chunk
        return plan(self, matrix, residuals)

    monkeypatch.setattr(stream._SharedLags, "plan", breaking)
    broken = findings()

    def alone(self, matrix, residuals):
        self.links = []
        return [], [np.ones(len(a.keys), np.bool_) for a in self.attributions]

    monkeypatch.setattr(stream._SharedLags, "plan", alone)
    reference = findings()
    assert calls["n"] > 3
    assert shared == reference
    assert broken == reference
