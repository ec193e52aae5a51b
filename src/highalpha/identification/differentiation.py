"""Smoothed differentiation of sampled signals: local polynomials (Savitzky-Golay).

At every sample ``i`` a polynomial of degree ``polyorder`` is fitted by least squares to the
``window`` samples centred on ``i`` (``h = window // 2`` each side); its value and slope at the
centre are the smoothed signal and its derivative. Both are fixed weighted sums of the window's
samples (:func:`local_polynomial_weights`), so the whole record is two correlations.

- Window 5, degree 2 gives the SIDPAC derivative ``(-2x[i-2] - x[i-1] + x[i+1] + 2x[i+2]) /
  (10 dt)``; a polynomial of degree <= ``polyorder`` is differentiated exactly (and, because the
  derivative weights are antisymmetric, one degree more when ``polyorder`` is even).
- A sample of white noise ``sigma`` gives the smoothed value noise ``sigma * value_gain`` and the
  derivative noise ``sigma * derivative_gain`` (``gain = sqrt(sum(weights^2))``, the derivative's
  in 1/s). Value and derivative weights are orthogonal (symmetric vs antisymmetric), so their
  noises are uncorrelated: first-order propagation may add them in quadrature.
- Choosing the window from the noise (:func:`smoothing_for_noise`): with rate noise the SIDPAC
  derivative (window 5, degree 2: noise gain ``0.32 / dt``) is the default; a record that declares
  its rates noise-free gets window 5, degree 4, the fourth-order central difference
  ``(x[i-2] - 8 x[i-1] + 8 x[i+1] - x[i+2]) / (12 dt)`` (noise gain ``0.95 / dt``, but exact for
  quartics, and where the angular acceleration kinks -- a table breakpoint crossed, a step input
  -- off by at most about ``0.17 dt`` times the jump in its rate instead of ``0.45 dt``).
- Locality: a non-finite sample at ``k`` invalidates exactly the centres ``|i - k| <= h``; a
  sample interval that deviates from the nominal one by more than ``gap_tolerance`` invalidates
  the centres whose window spans it; the first and last ``h`` samples have no centred window
  and are invalid (no one-sided fits: their noise and bias would differ from the rest).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray
from scipy.signal import savgol_coeffs

from highalpha.flight.checks import DEFAULT_GAP_TOLERANCE, irregular_intervals

__all__ = [
    "FLAG_DROPOUT",
    "FLAG_EDGE",
    "FLAG_GAP",
    "NOISE_FREE_SMOOTHING",
    "LocalFit",
    "Smoothing",
    "SmoothingError",
    "differentiate",
    "local_polynomial_weights",
    "smoothing_for_noise",
]

#: The window runs off the start or end of the record.
FLAG_EDGE = 1
#: A non-finite sample lies within the window.
FLAG_DROPOUT = 2
#: A sample interval within the window is irregular (gap or short interval).
FLAG_GAP = 4


class SmoothingError(ValueError):
    """Smoothing settings that cannot work (even window, degree too high, ...)."""


@dataclass(frozen=True)
class Smoothing:
    """Settings of the local-polynomial differentiator.

    Attributes
    ----------
    window
        Samples per fit (odd, >= 3).
    polyorder
        Polynomial degree (1 <= polyorder < window).
    smooth_rates
        Use the fitted value of p, q, r (not only their slope) in the equations: less noise,
        and exact for the same polynomials.
    gap_tolerance
        Relative deviation of a sample interval from the nominal one that counts as a gap.
    """

    window: int = 5
    polyorder: int = 2
    smooth_rates: bool = True
    gap_tolerance: float = DEFAULT_GAP_TOLERANCE

    def __post_init__(self) -> None:
        if isinstance(self.window, bool) or not isinstance(self.window, int | np.integer):
            raise SmoothingError(f"smoothing window must be an integer, got {self.window!r}")
        if self.window < 3 or self.window % 2 == 0:
            raise SmoothingError(f"smoothing window must be odd and >= 3, got {self.window}")
        if not isinstance(self.polyorder, int | np.integer) or not (
            1 <= self.polyorder < self.window
        ):
            raise SmoothingError(
                f"smoothing polyorder must be 1..{self.window - 1} for a window of "
                f"{self.window}, got {self.polyorder!r}"
            )
        if not (isinstance(self.gap_tolerance, int | float) and 0.0 < self.gap_tolerance < 1.0):
            raise SmoothingError(f"gap_tolerance must be in (0, 1), got {self.gap_tolerance!r}")

    @property
    def half_width(self) -> int:
        """Samples each side of the centre."""
        return self.window // 2


#: The differentiator for records whose rates are declared noise-free (module docstring).
NOISE_FREE_SMOOTHING = Smoothing(window=5, polyorder=4)


def smoothing_for_noise(
    rate_noise: Sequence[float | NDArray[np.float64] | None] | None,
) -> tuple[Smoothing, str]:
    """The differentiator for the declared 1-sigma noise of p, q, r, and why it was chosen.

    ``rate_noise`` holds the three figures (floats or arrays; None where a figure is not
    declared). Only a record that declares all three exactly zero is noise-free: an undeclared
    figure means the noise is unknown, not absent, and gets the noise-robust default.
    """
    figures = list(rate_noise) if rate_noise is not None else []
    declared = len(figures) == 3 and all(sigma is not None for sigma in figures)
    if declared and all(np.all(np.asarray(sigma, float) == 0.0) for sigma in figures):
        return NOISE_FREE_SMOOTHING, "rates declared noise-free: window 5, degree 4"
    if declared:
        return Smoothing(), "rate noise declared: window 5, degree 2 (SIDPAC)"
    return Smoothing(), "rate noise not declared: window 5, degree 2 (SIDPAC)"


def local_polynomial_weights(
    window: int, polyorder: int, interval: float
) -> tuple[np.ndarray, np.ndarray]:
    """Weights (window,) of the centred value and derivative, for samples ``x[i-h .. i+h]``.

    ``interval`` is the sample interval (s); the derivative weights are in 1/s. The arrays are
    read-only: they are computed once per window, degree and interval (a chunked record asks
    for the same ones per chunk).
    """
    return _weights(int(window), int(polyorder), float(interval))


@lru_cache(maxsize=64)
def _weights(window: int, polyorder: int, interval: float) -> tuple[np.ndarray, np.ndarray]:
    value = np.array(savgol_coeffs(window, polyorder, deriv=0, use="dot"), float)
    derivative = np.array(
        savgol_coeffs(window, polyorder, deriv=1, delta=interval, use="dot"), float
    )
    value.setflags(write=False)
    derivative.setflags(write=False)
    return value, derivative


@dataclass
class LocalFit:
    """Smoothed signals and derivatives at every sample, with where they are valid.

    Attributes
    ----------
    value, derivative
        Arrays (k, n); NaN where ``flags != 0``.
    flags
        Per-sample bits :data:`FLAG_EDGE`, :data:`FLAG_DROPOUT`, :data:`FLAG_GAP` (n,).
    value_gain, derivative_gain
        Noise gains: output sigma per input sample sigma (derivative: 1/s).
    interval
        Sample interval the weights were made for (s).
    """

    value: np.ndarray
    derivative: np.ndarray
    flags: np.ndarray
    value_gain: float
    derivative_gain: float
    interval: float

    @property
    def valid(self) -> np.ndarray:
        """True where the centred window is complete, finite and regular."""
        return self.flags == 0


def _window_count(mask: np.ndarray, half_width: int, span: int) -> np.ndarray:
    """For each centre ``i`` in ``[h, n - h)``: how many ``mask`` entries fall in its window.

    ``span`` is the window length in mask entries (samples: 2h + 1, intervals: 2h); the window
    of centre ``i`` starts at mask index ``i - h``.
    """
    counts = np.concatenate(([0], np.cumsum(mask, dtype=np.int64)))
    n_centres = mask.size + (2 * half_width + 1 - span) - 2 * half_width
    start = np.arange(n_centres)
    return counts[start + span] - counts[start]


def differentiate(
    signals: np.ndarray,
    time: np.ndarray,
    smoothing: Smoothing,
    interval: float | None = None,
) -> LocalFit:
    """Smoothed values and derivatives of signals sampled at ``time`` (see the module docstring).

    Parameters
    ----------
    signals
        Array (k, n) or (n,): k signals of n samples.
    time
        Sample times (n,), strictly increasing (s).
    smoothing
        Window, degree and gap tolerance.
    interval
        Nominal sample interval (s); the median interval when omitted.
    """
    signals = np.atleast_2d(np.asarray(signals, dtype=float))
    time = np.asarray(time, dtype=float)
    n = time.size
    if signals.shape[1] != n:
        raise SmoothingError(f"signals have {signals.shape[1]} samples, time has {n}")
    if interval is None:
        interval = float(np.median(np.diff(time)))
    h = smoothing.half_width
    value_weights, derivative_weights = local_polynomial_weights(
        smoothing.window, smoothing.polyorder, interval
    )
    value = np.full(signals.shape, np.nan)
    derivative = np.full(signals.shape, np.nan)
    flags = np.full(n, FLAG_EDGE, dtype=np.int64)
    if n >= smoothing.window:
        centre = slice(h, n - h)
        for row in range(signals.shape[0]):
            value[row, centre] = np.correlate(signals[row], value_weights, mode="valid")
            derivative[row, centre] = np.correlate(signals[row], derivative_weights, mode="valid")
        bad = ~np.isfinite(signals).all(axis=0)
        irregular = irregular_intervals(time, interval, smoothing.gap_tolerance)
        inner = np.zeros(n - 2 * h, dtype=np.int64)
        inner[_window_count(bad, h, 2 * h + 1) > 0] |= FLAG_DROPOUT
        inner[_window_count(irregular, h, 2 * h) > 0] |= FLAG_GAP
        flags[centre] = inner
        invalid = flags != 0
        value[:, invalid] = np.nan
        derivative[:, invalid] = np.nan
    return LocalFit(
        value=value,
        derivative=derivative,
        flags=flags,
        value_gain=float(np.sqrt(np.sum(value_weights**2))),
        derivative_gain=float(np.sqrt(np.sum(derivative_weights**2))),
        interval=interval,
    )
