"""Overdrive of long records in fixed-size chunks: memory does not grow with the record.

Each chunk is extracted with a margin of samples on both sides (so the smoothed derivatives at
the chunk's edges see the same neighbours as in one pass), the model and its sensitivities are
evaluated into buffers allocated once, and the residuals feed the streaming
:class:`~highalpha.correlation.attribution.Attribution`; no per-slice table is kept. A chunk's
attribution runs on worker threads while the next chunk is extracted; the model (itself
parallel) waits for it, so that the two never share the cores, and each coefficient takes
the chunks in record order.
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


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal rows, NaN where NaN (compared without NaNs first: the usual case)."""
    return a is b or bool(np.array_equal(a, b)) or bool(np.array_equal(a, b, equal_nan=True))


Link = tuple[int, int, int, int]  # (coefficient, component) takes from (coefficient, component)


class _SharedLags:
    """Components whose lagged sensitivity products another coefficient's attribution
    accumulates too (CX, CZ and Cm share most of their tables' masks and factors, as do CY, Cl
    and Cn): accumulated once and copied after each chunk.

    Components are linked on the first chunk when their sensitivities are equal, and a link
    holds while every chunk gives both the same sensitivities and the same valid slices (the
    sums then take the same terms in the same order); once broken it is not made again.
    """

    def __init__(self, attributions: list[Attribution]) -> None:
        self.attributions = attributions
        self.links: list[Link] | None = None

    def plan(
        self, matrix: np.ndarray, residuals: list[np.ndarray]
    ) -> tuple[list[Link], list[np.ndarray]]:
        """This chunk's links and, per attribution, the components it accumulates itself."""
        rows = [a.model_rows for a in self.attributions]
        if self.links is None:  # candidates by a sample of each row, checked in full below
            first: dict[bytes, tuple[int, int]] = {}
            self.links = []
            sample = np.ascontiguousarray(matrix[:, :: max(1, matrix.shape[1] // 256)])
            for c, model_rows in enumerate(rows):
                for j, row in enumerate(model_rows):
                    source = first.setdefault(sample[row].tobytes(), (c, j))
                    if source != (c, j):
                        self.links.append((c, j, *source))
        valid = [np.isfinite(r) for r in residuals]
        self.links = [
            (c, j, sc, sj)
            for c, j, sc, sj in self.links
            if np.array_equal(valid[c], valid[sc])
            and _same(matrix[rows[c][j]], matrix[rows[sc][sj]])
        ]
        own = [np.ones(len(a.keys), np.bool_) for a in self.attributions]
        for c, j, _, _ in self.links:
            own[c][j] = False
        return list(self.links), own

    def copy(self, links: list[Link]) -> None:
        """After a chunk: the linked components' sums from their sources."""
        for c, j, sc, sj in links:
            self.attributions[c].copy_lags(j, self.attributions[sc], sj)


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
    # Buffers allocated once at the chunk size; a shorter last chunk uses their leading part
    # (flat storage, so the reshaped views stay C-contiguous for the compiled kernel).
    flat = [np.empty(n_components * chunk) for _ in range(2)]
    flat_totals = [np.empty(6 * chunk) for _ in range(2)]
    flat_flags = [np.empty(chunk, np.int64) for _ in range(2)]
    attributions = {c: Attribution(c, model) for c in COEFFICIENTS}
    shared = _SharedLags(list(attributions.values()))
    pool = ThreadPoolExecutor(os.cpu_count() or 1)
    pending: list[Future[None]] = []
    links: list[Link] = []
    valid_total = 0
    chunks = 0
    for start in range(0, n, chunk):
        stop = min(n, start + chunk)
        m = stop - start
        low, high = max(0, start - MARGIN), min(n, stop + MARGIN)
        extraction = extract(record.select(slice(low, high)))
        inner = slice(start - low, start - low + m)
        state = extraction.state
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
        for future in pending:  # the previous chunk's attribution: its buffers are free after
            future.result()
        shared.copy(links)
        model.evaluate_into(stacked, components, totals, flags)
        sensitivity.evaluate_into(stacked, s_components, s_totals, s_flags)
        valid = np.asarray(extraction.valid, bool)[inner]
        valid_total += int(valid.sum())

        residuals = [
            np.where(
                valid, np.asarray(extraction.coefficients[c], float)[inner] - totals[k], np.nan
            )
            for k, c in enumerate(COEFFICIENTS)
        ]
        chunk_links, own = shared.plan(s_components, residuals)
        # The accumulation kernel releases the interpreter lock: coefficients run side by side.
        jobs = [
            (
                attributions[c],
                residuals[k],
                np.asarray(extraction.uncertainty[c], float)[inner],
                inputs["alpha"],
                inputs["beta"],
                s_components,
                own[k],
            )
            for k, c in enumerate(COEFFICIENTS)
        ]
        pending = [pool.submit(_accumulate, job) for job in jobs]
        links = chunk_links
        chunks += 1
    for future in pending:
        future.result()
    shared.copy(links)
    pool.shutdown()
    return StreamedOverdrive(
        {c: a.finding() for c, a in attributions.items()}, n, valid_total, chunks
    )
