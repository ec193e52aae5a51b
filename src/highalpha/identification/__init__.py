"""Identification: aerodynamic coefficients from flight-test time histories, slice by slice.

- :mod:`~highalpha.identification.differentiation`: local-polynomial (Savitzky-Golay) smoothing
  and differentiation with drop-out and gap locality, noise gains.
- :mod:`~highalpha.identification.extraction`: :func:`extract_coefficients` ->
  :class:`Extraction` (:mod:`~highalpha.identification.result`, a time history: CX, CY, CZ, Cl,
  Cm, Cn per slice, the AeroState used, 1-sigma uncertainties, validity), with the thrust
  (:mod:`~highalpha.identification.thrust`), noise figures and sensor lags
  (:mod:`~highalpha.identification.noise`) and the compiled per-slice loop
  (:mod:`~highalpha.identification.kernel`).
- :mod:`~highalpha.identification.reconstruction`: data compatibility, the sensor biases, scale
  factors and time shifts a record's kinematics reveal, and the corrected record.
"""

from highalpha.identification.differentiation import (
    LocalFit,
    Smoothing,
    SmoothingError,
    differentiate,
    local_polynomial_weights,
)
from highalpha.identification.extraction import extract_coefficients
from highalpha.identification.result import (
    COEFFICIENTS,
    EXTRACTION_UNITS,
    FLAG_AIRDATA,
    FLAG_DROPOUT,
    FLAG_EDGE,
    FLAG_ENGINE_CLAMPED,
    FLAG_GAP,
    FLAG_IMPLAUSIBLE,
    FLAG_INVALIDATING,
    FLAG_LOW_QBAR,
    FLAG_NO_THRUST,
    FLAG_OUT_OF_RANGE,
    TERMS,
    Extraction,
    ExtractionError,
)

__all__ = [
    "COEFFICIENTS",
    "EXTRACTION_UNITS",
    "FLAG_AIRDATA",
    "FLAG_DROPOUT",
    "FLAG_EDGE",
    "FLAG_ENGINE_CLAMPED",
    "FLAG_GAP",
    "FLAG_IMPLAUSIBLE",
    "FLAG_INVALIDATING",
    "FLAG_LOW_QBAR",
    "FLAG_NO_THRUST",
    "FLAG_OUT_OF_RANGE",
    "TERMS",
    "Extraction",
    "ExtractionError",
    "LocalFit",
    "Smoothing",
    "SmoothingError",
    "differentiate",
    "extract_coefficients",
    "local_polynomial_weights",
]
