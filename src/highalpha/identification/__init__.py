"""Identification: aerodynamic coefficients from flight-test time histories, slice by slice.

- :mod:`~highalpha.identification.differentiation`: local-polynomial (Savitzky-Golay) smoothing
  and differentiation with drop-out and gap locality, noise gains.
- :mod:`~highalpha.identification.extraction`: :func:`extract_coefficients` ->
  :class:`Extraction` (CX, CY, CZ, Cl, Cm, Cn per slice, the AeroState used, 1-sigma
  uncertainties, validity).
"""

from highalpha.identification.differentiation import (
    LocalFit,
    Smoothing,
    SmoothingError,
    differentiate,
    local_polynomial_weights,
)
from highalpha.identification.extraction import (
    COEFFICIENTS,
    EXTRACTION_UNITS,
    FLAG_AIRDATA,
    FLAG_DROPOUT,
    FLAG_EDGE,
    FLAG_ENGINE_CLAMPED,
    FLAG_GAP,
    FLAG_INVALIDATING,
    FLAG_LOW_QBAR,
    FLAG_NO_THRUST,
    FLAG_OUT_OF_RANGE,
    Extraction,
    ExtractionError,
    extract_coefficients,
)

__all__ = [
    "COEFFICIENTS",
    "EXTRACTION_UNITS",
    "FLAG_AIRDATA",
    "FLAG_DROPOUT",
    "FLAG_EDGE",
    "FLAG_ENGINE_CLAMPED",
    "FLAG_GAP",
    "FLAG_INVALIDATING",
    "FLAG_LOW_QBAR",
    "FLAG_NO_THRUST",
    "FLAG_OUT_OF_RANGE",
    "Extraction",
    "ExtractionError",
    "LocalFit",
    "Smoothing",
    "SmoothingError",
    "differentiate",
    "extract_coefficients",
    "local_polynomial_weights",
]
