"""How well the extraction recovers the truth of a synthetic flight test.

For each valid slice of an extraction
(:func:`highalpha.identification.extraction.extract_coefficients`) inside the analysis window (the
manoeuvre's, which leaves out the entry and exit seconds), the error is ``extracted - truth`` per
coefficient; reported are its maximum, RMS and mean, the extraction's own 1-sigma estimate (median),
and the *coverage*: the fraction of slices whose actual error lies within ``k`` sigma (k = 2 by
default: a calibrated Gaussian estimate covers 95 %; the project's acceptance is at least 90 %).
With ideal sensors the error is the method's own (differentiation of the rates, air-data inversion,
interpolation), to be compared with absolute tolerances instead.

The truth is the simulation's: coefficients about the flight c.g. (the model's moment components
include the c.g. transfer along x; a lateral or vertical c.g. offset is in the truth file's
``<coefficient>.cg_offset_yz`` component, :func:`~highalpha.synthetic.truth.truth_frame`),
body axes, at the record's sample times.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field
from typing import TypedDict, Unpack

import numpy as np
import pandas as pd

from highalpha.aircraft import AircraftData, F16Engine
from highalpha.flight.record import FlightRecord
from highalpha.identification.differentiation import Smoothing
from highalpha.identification.extraction import COEFFICIENTS, Extraction, extract_coefficients
from highalpha.jsonvalue import JsonValue
from highalpha.synthetic.flight_test_point import TestPoint

__all__ = [
    "AccuracyError",
    "AccuracyReport",
    "CoefficientAccuracy",
    "extraction_accuracy",
    "pooled_accuracy",
    "test_point_accuracy",
]

#: Noise-free acceptance (absolute coefficient error) of the project.
NOISE_FREE_TOLERANCE = {"CX": 2e-3, "CY": 2e-3, "CZ": 2e-3, "Cl": 5e-4, "Cm": 5e-4, "Cn": 5e-4}


class ExtractOptions(TypedDict, total=False):
    """Options passed on to :func:`~highalpha.identification.extraction.extract_coefficients`."""

    aircraft: AircraftData | str | None
    engine: F16Engine | None
    smoothing: Smoothing | int | Mapping[str, float] | None
    noise: Mapping[str, float] | None
    min_qbar: float


class AccuracyError(ValueError):
    """The extraction and the truth cannot be compared (no common slices, missing channels)."""


@dataclass(frozen=True)
class CoefficientAccuracy:
    """Error statistics of one coefficient over the compared slices.

    Attributes
    ----------
    coefficient
        ``CX`` ... ``Cn``.
    slices
        Number of valid slices compared.
    max_error, rms_error, mean_error
        Of ``extracted - truth``.
    median_sigma
        Median of the extraction's 1-sigma estimate.
    coverage
        Fraction of slices with ``|error| <= k sigma`` (``k`` of the report).
    coverage_1sigma
        Fraction with ``|error| <= sigma`` (68 % for a calibrated Gaussian estimate).
    """

    coefficient: str
    slices: int
    max_error: float
    rms_error: float
    mean_error: float
    median_sigma: float
    coverage: float
    coverage_1sigma: float


@dataclass
class AccuracyReport:
    """Accuracy of one extraction (or a pool of them) against the truth."""

    label: str
    k_sigma: float
    window: tuple[float, float]
    slices: int
    valid_slices: int
    coefficients: dict[str, CoefficientAccuracy] = field(default_factory=dict)
    errors: pd.DataFrame | None = field(default=None, repr=False)

    def to_dict(self) -> dict[str, JsonValue]:
        """Plain-JSON form (without the per-slice errors)."""
        return {
            "label": self.label,
            "k_sigma": self.k_sigma,
            "window_s": list(self.window),
            "slices": self.slices,
            "valid_slices": self.valid_slices,
            "coefficients": {k: asdict(v) for k, v in self.coefficients.items()},
        }

    def table(self) -> str:
        """A readable table of the figures."""
        lines = [
            f"{self.label}: {self.valid_slices} valid of {self.slices} slices, "
            f"window {self.window[0]:g}..{self.window[1]:g} s",
            f"  {'coef':4s} {'max |err|':>10s} {'rms err':>10s} {'mean err':>10s} "
            f"{'median sig':>10s} {'cover k':>8s} {'cover 1':>8s}",
        ]
        for name, item in self.coefficients.items():
            lines.append(
                f"  {name:4s} {item.max_error:10.3e} {item.rms_error:10.3e} "
                f"{item.mean_error:10.2e} {item.median_sigma:10.3e} {item.coverage:8.3f} "
                f"{item.coverage_1sigma:8.3f}"
            )
        return "\n".join(lines)


def _statistics(
    name: str, error: np.ndarray, sigma: np.ndarray, k_sigma: float
) -> CoefficientAccuracy:
    n = int(error.size)
    if n == 0:
        nan = math.nan
        return CoefficientAccuracy(name, 0, nan, nan, nan, nan, nan, nan)
    magnitude = np.abs(error)
    return CoefficientAccuracy(
        coefficient=name,
        slices=n,
        max_error=float(magnitude.max()),
        rms_error=float(np.sqrt(np.mean(error**2))),
        mean_error=float(error.mean()),
        median_sigma=float(np.median(sigma)),
        coverage=float(np.mean(magnitude <= k_sigma * sigma)),
        coverage_1sigma=float(np.mean(magnitude <= sigma)),
    )


def extraction_accuracy(
    record: FlightRecord,
    truth: pd.DataFrame,
    *,
    window: tuple[float, float] | None = None,
    k_sigma: float = 2.0,
    extraction: Extraction | None = None,
    label: str = "",
    **extract_options: Unpack[ExtractOptions],
) -> AccuracyReport:
    """Compare an extraction of ``record`` with the truth frame (time + ``CX`` ... ``Cn``).

    Parameters
    ----------
    record
        The synthetic flight record.
    truth
        Truth at the record's times (a test point's ``truth.parquet``); matched by time.
    window
        ``(start, end)`` s of the slices compared (default: all).
    k_sigma
        Coverage multiple of the extraction's 1-sigma.
    extraction
        An extraction already made (else :func:`extract_coefficients` with ``extract_options``).
    label
        Name of the report.
    """
    if extraction is None:
        extraction = extract_coefficients(record, **extract_options)
    time = np.asarray(extraction.time, dtype=float)
    truth_time = truth["time"].to_numpy(dtype=float)
    index = np.searchsorted(truth_time, time)
    index = np.clip(index, 0, truth_time.size - 1)
    matched = np.abs(truth_time[index] - time) < 1e-6
    if not matched.any():
        raise AccuracyError(f"{label or 'record'}: no slice time matches the truth's times")
    low, high = window if window is not None else (-math.inf, math.inf)
    inside = matched & (time >= low) & (time <= high)
    valid = inside & np.asarray(extraction.valid, bool)
    errors = {"time": time[valid]}
    report = AccuracyReport(
        label=label or record.label,
        k_sigma=float(k_sigma),
        window=(float(max(low, time.min())), float(min(high, time.max()))),
        slices=int(np.count_nonzero(inside)),
        valid_slices=int(np.count_nonzero(valid)),
    )
    for name in COEFFICIENTS:
        if name not in truth.columns:
            raise AccuracyError(f"truth has no {name} column")
        reference = truth[name].to_numpy(dtype=float)[index[valid]]
        extracted = np.asarray(extraction.coefficients[name], float)[valid]
        sigma = np.asarray(extraction.uncertainty[name], float)[valid]
        error = extracted - reference
        errors[name] = error
        errors[f"sigma_{name}"] = sigma
        report.coefficients[name] = _statistics(name, error, sigma, k_sigma)
    report.errors = pd.DataFrame(errors)
    return report


def test_point_accuracy(
    point: TestPoint, *, k_sigma: float = 2.0, **extract_options: Unpack[ExtractOptions]
) -> AccuracyReport:
    """Accuracy of the extraction of a generated test point over its manoeuvre's window."""
    window = tuple(point.description["manoeuvre"]["analysis_window_s"])
    return extraction_accuracy(
        point.record(),
        point.truth(),
        window=(float(window[0]), float(window[1])),
        k_sigma=k_sigma,
        label=f"{point.label} {point.description['manoeuvre']['name']}",
        **extract_options,
    )


test_point_accuracy.__test__ = False  # type: ignore[attr-defined]  # not a pytest test


def pooled_accuracy(reports: Iterable[AccuracyReport], label: str = "pooled") -> AccuracyReport:
    """One report over the slices of several (their per-slice errors pooled)."""
    reports = list(reports)
    frames = [r.errors for r in reports if r.errors is not None and len(r.errors)]
    if not frames:
        raise AccuracyError("nothing to pool")
    k_sigma = reports[0].k_sigma
    errors = pd.concat(frames, ignore_index=True)
    pooled = AccuracyReport(
        label=label,
        k_sigma=k_sigma,
        window=(math.nan, math.nan),
        slices=sum(r.slices for r in reports),
        valid_slices=sum(r.valid_slices for r in reports),
    )
    for name in COEFFICIENTS:
        pooled.coefficients[name] = _statistics(
            name, errors[name].to_numpy(), errors[f"sigma_{name}"].to_numpy(), k_sigma
        )
    pooled.errors = errors
    return pooled
