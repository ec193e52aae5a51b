"""Overdrive of long records in fixed-size chunks: memory does not grow with the record.

Each chunk is extracted with a margin of samples on both sides (so the smoothed derivatives at
the chunk's edges see the same neighbours as in one pass), the model and its sensitivities are
evaluated into buffers allocated once, and the residuals feed the streaming
:class:`~highalpha.correlation.attribution.Attribution`; no per-slice table is kept. A chunk's
attribution runs on worker threads while the next chunk is extracted and evaluated (two sets
of buffers); each coefficient still takes the chunks in record order.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from highalpha.aero import COEFFICIENTS, AeroModel
from highalpha.correlation.attribution import Attribution, Finding, sensitivity_model
from highalpha.flight import FlightRecord
from highalpha.identification import Extraction, extract_coefficients

DEFAULT_CHUNK = 65_536
MARGIN = 32  # samples each side: more than any differentiation half-window we use


def _accumulate(job: tuple) -> None:
    attribution, *arrays = job
    attribution.add_matrix(*arrays)


@dataclass
class StreamedOverdrive:
    """Findings and counts of a chunked Overdrive of one record."""

    findings: dict[str, Finding]
    slices: int
    valid_slices: int
    chunks: int


def overdrive_streaming(
    record: FlightRecord,
    model: AeroModel,
    chunk: int = DEFAULT_CHUNK,
    extract: Callable[[FlightRecord], Extraction] | None = None,
) -> StreamedOverdrive:
    """Extract, evaluate, compare and attribute a record chunk by chunk.

    Each chunk is the record's rows ``start - MARGIN .. stop + MARGIN``
    (:meth:`~highalpha.timehistory.TimeHistory.select`).
    """
    if extract is None:
        aircraft = record.aircraft_data()  # read once, not per chunk
        engine = aircraft.make_engine()

        def extract(part: FlightRecord) -> Extraction:
            return extract_coefficients(part, aircraft=aircraft, engine=engine)

    sensitivity = sensitivity_model(model)
    n = len(record)
    n_components = len(model.component_keys)
    # Buffers allocated once at the chunk size, one set per chunk in flight; a shorter last
    # chunk uses their leading part (flat storage, so the reshaped views stay C-contiguous for
    # the compiled kernel).
    sets = [
        (
            [np.empty(n_components * chunk) for _ in range(2)],
            [np.empty(6 * chunk) for _ in range(2)],
            [np.empty(chunk, np.int64) for _ in range(2)],
        )
        for _ in range(2)
    ]
    attributions = {c: Attribution(c, model) for c in COEFFICIENTS}
    pool = ThreadPoolExecutor(os.cpu_count() or 1)
    pending: list[Future[None]] = []
    valid_total = 0
    chunks = 0
    for start in range(0, n, chunk):
        stop = min(n, start + chunk)
        m = stop - start
        low, high = max(0, start - MARGIN), min(n, stop + MARGIN)
        extraction = extract(record.select(slice(low, high)))
        inner = slice(start - low, start - low + m)
        state = extraction.state
        flat, flat_totals, flat_flags = sets[chunks % 2]
        components, s_components = (f[: n_components * m].reshape(n_components, m) for f in flat)
        totals, s_totals = (f[: 6 * m].reshape(6, m) for f in flat_totals)
        flags, s_flags = (f[:m] for f in flat_flags)
        inputs = {
            name: np.ascontiguousarray(
                np.broadcast_to(np.asarray(getattr(state, name), float), (high - low,))[inner]
            )
            for name in model.inputs
            if hasattr(state, name)
        }
        stacked = model.stack_inputs(**inputs)
        model.evaluate_into(stacked, components, totals, flags)
        sensitivity.evaluate_into(stacked, s_components, s_totals, s_flags)
        valid = np.asarray(extraction.valid, bool)[inner]
        valid_total += int(valid.sum())

        # The accumulation kernel releases the interpreter lock: coefficients run side by side.
        jobs = [
            (
                attributions[c],
                np.where(
                    valid, np.asarray(extraction.coefficients[c], float)[inner] - totals[k], np.nan
                ),
                np.asarray(extraction.uncertainty[c], float)[inner],
                inputs["alpha"],
                inputs["beta"],
                s_components,
            )
            for k, c in enumerate(COEFFICIENTS)
        ]
        for future in pending:  # the previous chunk first; its buffers are free afterwards
            future.result()
        pending = [pool.submit(_accumulate, job) for job in jobs]
        chunks += 1
    for future in pending:
        future.result()
    pool.shutdown()
    return StreamedOverdrive(
        {c: a.finding() for c, a in attributions.items()}, n, valid_total, chunks
    )
