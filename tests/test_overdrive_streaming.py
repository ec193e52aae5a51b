"""Overdrive of a record in chunks (``overdrive_streaming``) against the one-pass Overdrive.

Reference: the per-slice table of the one-pass Overdrive: each coefficient's RMS residual is
recomputed here from its ``residual.*`` column over the valid slices. The chunks overlap by more
than any differentiation half-window, so the chunked extraction sees the same neighbours at the
chunk edges and the residuals are the same numbers (tolerance: summation order, 1e-12).
"""

from __future__ import annotations

import numpy as np
import pytest

from highalpha.aero import COEFFICIENTS, load_model
from highalpha.correlation import overdrive, overdrive_streaming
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
