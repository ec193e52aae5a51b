"""Coloured residuals: their autocorrelation and the parameter covariance it implies.

Equation-error residuals of flight data are coloured: the extraction differentiates noisy rates
over a window, the sensors lag, and whatever the model leaves out varies smoothly in time. The
usual least-squares covariance ``(Z^T Z)^-1`` (whitened regressors ``z_i = a_i / sigma_i``)
assumes independent residuals and is then optimistic. Morelli and Klein ("Accounting for biases
in aircraft parameter estimation with coloured residuals", AIAA-95-3499; SIDPAC ``r_colores``)
replace its middle term with the residual autocorrelation::

    Cov(theta) = S^-1 M S^-1,     M = sum_i sum_j z_i rho(i - j) z_j^T

where ``S`` is the (regularised) normal matrix the estimate was solved with and ``rho(k)`` the
autocovariance of the whitened residual ``e_i / sigma_i`` at lag ``k`` samples, estimated from
the residuals after the fit, pooled over records (never across them: records are independent).

The sums are truncated at a lag ``L`` and tapered with the Bartlett window ``1 - k / (L + 1)``
(which keeps ``M`` positive semi-definite, the Newey-West form). ``L`` is twice the first lag at
which the estimated autocorrelation falls inside its noise band ``2.5 / sqrt(N)`` (so the window
spans the correlated part of the residual and the taper takes little of it), at most
``max_lag_s`` seconds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Autocorrelation",
    "coloured_middle",
    "lag_weights",
    "parzen",
    "projection_lags",
    "residual_autocorrelation",
    "scalar_variance",
]

#: Longest lag the residual autocorrelation is estimated at (s).
MAX_LAG_S = 3.0
#: The autocorrelation is taken as ended when it falls inside +- this many standard errors.
NOISE_BAND = 2.5
#: The lag window spans this many times the lag where the autocorrelation ended.
WINDOW_SPAN = 16


@dataclass(frozen=True)
class Autocorrelation:
    """Pooled autocovariance of whitened residuals and the taper applied to it.

    Attributes
    ----------
    rho
        ``rho[k]``, the autocovariance at lag ``k`` samples (``rho[0]`` is the variance of the
        whitened residual: 1 when the stated sigmas are right).
    weights
        The tapered lag weights ``rho[k] (1 - k / (L + 1))`` used in the covariance, ``L + 1``
        of them.
    samples
        Residuals the estimate pooled.
    dt
        Sample interval (s).
    """

    rho: NDArray[np.float64]
    weights: NDArray[np.float64]
    samples: int
    dt: float

    @property
    def lag_s(self) -> float:
        """The truncation lag ``L`` in seconds."""
        return float((self.weights.size - 1) * self.dt)

    @property
    def variance_factor(self) -> float:
        """``sum_k w_k / rho_0`` over both signs of ``k``: how much more a constant's variance
        is than white noise gives (for slowly varying regressors)."""
        if self.rho[0] <= 0:
            return 1.0
        return float((self.weights[0] + 2.0 * self.weights[1:].sum()) / self.rho[0])

    def to_dict(self) -> dict[str, float]:
        """Plain summary."""
        return {
            "whitened_variance": float(self.rho[0]),
            "lag_s": self.lag_s,
            "variance_factor": self.variance_factor,
            "samples": int(self.samples),
        }

    @classmethod
    def white(cls, variance: float = 1.0, dt: float = 0.02) -> Autocorrelation:
        """Uncorrelated residuals of the given whitened variance."""
        rho = np.array([float(variance)])
        return cls(rho, rho.copy(), 0, dt)


@numba.njit(cache=True, nogil=True)
def _lagged_products(residual, valid, max_lag, sums, counts):
    """Add sum e_i e_(i+k) and the pair counts for k = 0..max_lag (valid pairs only)."""
    n = residual.shape[0]
    for i in range(n):
        if not valid[i]:
            continue
        top = min(n - i - 1, max_lag)
        for k in range(top + 1):
            j = i + k
            if valid[j]:
                sums[k] += residual[i] * residual[j]
                counts[k] += 1.0


def residual_autocorrelation(
    residuals: Sequence[NDArray[np.float64]],
    dt: float,
    max_lag_s: float = MAX_LAG_S,
    projection: NDArray[np.float64] | None = None,
) -> Autocorrelation:
    """The pooled autocovariance of whitened residual sequences (one per record).

    Parameters
    ----------
    residuals
        Whitened residuals ``e_i / sigma_i`` of each record in time order; NaN marks a slice
        left out (its lags are skipped, the time axis is kept).
    dt
        Sample interval (s).
    max_lag_s
        Longest lag estimated (s).
    projection
        ``P(k)``, the mean of the fit's hat matrix ``P_(i, i+k)`` over the pairs
        (:func:`projection_lags`). A fit takes out of its residuals what its parameters can
        explain, ``e = (I - P) n``, so that white noise of variance ``s^2`` leaves residuals
        of autocovariance ``s^2 (delta_k - P(k))``: negative at the lags over which a cell's
        slices follow each other. The noise's autocovariance is then estimated as
        ``c(k) + s^2 P(k)`` with ``s^2 = c(0) / (1 - P(0))``.
    """
    max_lag = max(1, round(max_lag_s / dt))
    sums = np.zeros(max_lag + 1)
    counts = np.zeros(max_lag + 1)
    for values in residuals:
        values = np.ascontiguousarray(values, dtype=np.float64)
        valid = np.isfinite(values)
        _lagged_products(np.where(valid, values, 0.0), valid, max_lag, sums, counts)
    samples = int(counts[0])
    if samples == 0:
        return Autocorrelation.white(1.0, dt)
    rho = np.where(counts > 0, sums / np.maximum(counts, 1.0), 0.0)
    if projection is not None:
        rho = _unproject(rho, projection, samples)
    return Autocorrelation(rho, lag_weights(rho, samples), samples, dt)


def _unproject(
    residual: NDArray[np.float64], projection: NDArray[np.float64], samples: int
) -> NDArray[np.float64]:
    """The noise autocovariance from a fit's residual one (see :func:`residual_autocorrelation`).

    With noise of covariance ``C`` the residual's is ``(I - P) C (I - P)``; for the slowly
    varying regressors of table cells ``P C ~ F s^2 P`` with ``F`` the noise's variance factor
    (:attr:`Autocorrelation.variance_factor`), so the residual lacks ``F s^2 P(k)`` at lag
    ``k``: white noise ``F = 1``, a differentiated noise (``F`` near 0) hardly any. ``F`` and
    ``s^2`` are found together by fixed-point iteration.
    """
    lags = min(residual.size, projection.size)
    rho = residual.copy()
    factor = 1.0
    for _ in range(20):
        variance = residual[0] / max(1.0 - factor * projection[0], 1e-6)
        rho = residual.copy()
        rho[:lags] += factor * variance * projection[:lags]
        weights = lag_weights(rho, samples)
        updated = float(np.clip((weights[0] + 2.0 * weights[1:].sum()) / rho[0], 0.0, 1.0))
        if abs(updated - factor) < 1e-4:
            break
        factor = updated
    return rho


@numba.njit(cache=True, nogil=True)
def _projection(index, value, inverse, max_lag, sums, counts):
    """Add ``sum_i z_i S^-1 z_(i+k)^T`` and the pair counts for k = 0..max_lag."""
    n, m = index.shape
    for i in range(n):
        empty = True
        for a in range(m):
            if index[i, a] >= 0 and value[i, a] != 0.0:
                empty = False
        if empty:
            continue
        for k in range(min(max_lag, n - 1 - i) + 1):
            j = i + k
            total = 0.0
            used = False
            for a in range(m):
                ia = index[i, a]
                if ia < 0:
                    continue
                va = value[i, a]
                for b in range(m):
                    jb = index[j, b]
                    if jb < 0:
                        continue
                    used = True
                    total += va * inverse[ia, jb] * value[j, b]
            if used or k == 0:
                sums[k] += total
                counts[k] += 1.0


def projection_lags(
    rows: Sequence[tuple[NDArray[np.int64], NDArray[np.float64]]],
    inverse: NDArray[np.float64],
    dt: float,
    max_lag_s: float = MAX_LAG_S,
) -> NDArray[np.float64]:
    """``P(k)``: the mean over slice pairs ``(i, i + k)`` of the hat matrix ``z_i S^-1 z_j^T``
    of a fit (``rows`` as for :func:`coloured_middle`; pairs with a slice left out count as 0
    unless both are in)."""
    max_lag = max(1, round(max_lag_s / dt))
    sums = np.zeros(max_lag + 1)
    counts = np.zeros(max_lag + 1)
    matrix = np.ascontiguousarray(inverse, dtype=np.float64)
    for index, value in rows:
        _projection(
            np.ascontiguousarray(index, dtype=np.int64),
            np.ascontiguousarray(value, dtype=np.float64),
            matrix,
            max_lag,
            sums,
            counts,
        )
    return np.where(counts > 0, sums / np.maximum(counts, 1.0), 0.0)


def lag_weights(rho: NDArray[np.float64], samples: int) -> NDArray[np.float64]:
    """The windowed autocovariance ``rho[k] w(k / (L + 1))`` used in a covariance.

    ``L`` is :data:`WINDOW_SPAN` times the first lag at which ``rho`` falls inside its noise
    band (``NOISE_BAND / sqrt(samples)``), at most the lags estimated; ``w`` is :func:`parzen`.
    """
    if rho[0] <= 0.0 or samples <= 0:
        return np.asarray(rho[:1], dtype=float).copy()
    max_lag = rho.size - 1
    band = NOISE_BAND / np.sqrt(samples)
    inside = np.flatnonzero(np.abs(rho[1:] / rho[0]) < band)
    first = int(inside[0]) + 1 if inside.size else max_lag
    lags = min(max_lag, WINDOW_SPAN * first)
    return rho[: lags + 1] * parzen(np.arange(lags + 1) / (lags + 1.0))


def parzen(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Parzen's lag window: ``1 - 6 x^2 + 6 |x|^3`` to ``|x| = 1/2``, ``2 (1 - |x|)^3`` to 1.

    Its spectral window is non-negative, so a covariance built with it is positive
    semi-definite; it stays within 3 % of 1 over the first tenth of its span, so the cancelling
    lags of a differentiated noise (positive at lag 1, negative at 2..4) keep their sum.
    """
    x = np.abs(np.asarray(x, dtype=float))
    inner = 1.0 - 6.0 * x**2 + 6.0 * x**3
    outer = 2.0 * (1.0 - x) ** 3
    return np.where(x <= 0.5, inner, np.where(x <= 1.0, outer, 0.0))


@numba.njit(cache=True, nogil=True)
def _middle(index, value, weights, out):
    """``out += sum_i sum_k w_k (z_i z_(i+k)^T + z_(i+k) z_i^T [k > 0])`` for sparse rows.

    ``index`` (n, m) holds the parameter of each non-zero (-1: none), ``value`` (n, m) the
    whitened regressor values.
    """
    n, m = index.shape
    lags = weights.shape[0]
    for i in range(n):
        for k in range(lags):
            j = i + k
            if j >= n:
                break
            w = weights[k]
            if w == 0.0:
                continue
            for a in range(m):
                ia = index[i, a]
                if ia < 0:
                    continue
                va = value[i, a] * w
                if va == 0.0:
                    continue
                for b in range(m):
                    jb = index[j, b]
                    if jb < 0:
                        continue
                    product = va * value[j, b]
                    out[ia, jb] += product
                    if k > 0:
                        out[jb, ia] += product


def coloured_middle(
    rows: Sequence[tuple[NDArray[np.int64], NDArray[np.float64]]],
    size: int,
    autocorrelation: Autocorrelation,
) -> NDArray[np.float64]:
    """The middle term ``M`` of the coloured covariance for sparse whitened regressors.

    ``rows`` holds, per record in time order, ``(index, value)`` arrays of shape (n, m): the
    parameters each slice's regressor touches (-1 for none) and the whitened values (0 for a
    slice left out).
    """
    out = np.zeros((size, size))
    weights = np.ascontiguousarray(autocorrelation.weights, dtype=np.float64)
    for index, value in rows:
        _middle(
            np.ascontiguousarray(index, dtype=np.int64),
            np.ascontiguousarray(value, dtype=np.float64),
            weights,
            out,
        )
    return out


def scalar_variance(
    regressors: Sequence[NDArray[np.float64]], autocorrelation: Autocorrelation
) -> tuple[float, float]:
    """Information ``u^T u`` and coloured middle ``u^T C u`` of whitened scalar regressors.

    The least-squares amplitude of ``u`` in the residual has variance
    ``u^T C u / (u^T u)^2`` (white noise: ``rho_0 / u^T u``). NaN entries are left out.
    """
    information = 0.0
    middle = 0.0
    weights = autocorrelation.weights
    for values in regressors:
        u = np.where(np.isfinite(values), values, 0.0)
        information += float(u @ u)
        middle += float(weights[0] * (u @ u))
        for k in range(1, min(weights.size, u.size)):
            middle += 2.0 * float(weights[k] * (u[:-k] @ u[k:]))
    return information, middle
