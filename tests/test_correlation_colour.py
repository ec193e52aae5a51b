"""Coloured residuals: autocorrelation, the Morelli-Klein middle term, scalar variances."""

from __future__ import annotations

import numpy as np

from highalpha.correlation.colour import (
    Autocorrelation,
    coloured_middle,
    parzen,
    residual_autocorrelation,
    scalar_variance,
)


def _ma1(n: int, theta: float, seed: int) -> np.ndarray:
    """e_i = w_i + theta w_(i-1): autocovariance 1 + theta^2 at lag 0, theta at lag 1."""
    w = np.random.default_rng(seed).normal(size=n + 1)
    return w[1:] + theta * w[:-1]


def test_autocorrelation_of_a_moving_average_matches_its_theory() -> None:
    theta = 0.6
    estimate = residual_autocorrelation([_ma1(200_000, theta, 1)], dt=0.02, max_lag_s=0.2)
    # standard error of an autocovariance estimate ~ sqrt(2 / n)
    np.testing.assert_allclose(estimate.rho[:3], [1 + theta**2, theta, 0.0], atol=0.01)
    # the variance of a slow regressor's amplitude: sum of the autocovariance (1 + theta)^2;
    # the windowed sum adds up about 30 lags of standard error 0.003 each (about 0.035)
    assert abs(estimate.variance_factor * estimate.rho[0] - (1 + theta) ** 2) < 0.1


def test_scalar_variance_predicts_the_spread_of_a_mean_over_realisations() -> None:
    theta, n = -0.5, 2000  # a differenced-like noise: its mean has a far smaller variance
    means = [np.mean(_ma1(n, theta, seed)) for seed in range(400)]
    autocorrelation = residual_autocorrelation([_ma1(200_000, theta, 9)], 0.02, 0.2)
    information, middle = scalar_variance([np.ones(n)], autocorrelation)
    predicted = middle / information**2
    # 400 realisations: the sample variance is within about 3 * sqrt(2 / 400) = 21 %
    assert abs(np.var(means) / predicted - 1.0) < 0.25
    white = autocorrelation.rho[0] / information
    assert white > 4 * predicted  # (1 + 0.25) / 0.25 = 5: white-noise bounds are far off


def test_the_sparse_middle_term_equals_the_dense_sum() -> None:
    rng = np.random.default_rng(3)
    n, m, p = 300, 3, 7
    index = rng.integers(-1, p, size=(n, m))
    value = rng.normal(size=(n, m))
    weights = np.array([1.0, 0.5, -0.2, 0.05])
    autocorrelation = Autocorrelation(weights.copy(), weights, n, 0.02)
    dense = np.zeros((n, p))
    for i in range(n):
        for a in range(m):
            if index[i, a] >= 0:
                dense[i, index[i, a]] += value[i, a]
    covariance = np.zeros((n, n))
    for k, w in enumerate(weights):
        covariance += w * (np.eye(n, k=k) + (np.eye(n, k=-k) if k else 0.0))
    expected = dense.T @ covariance @ dense
    np.testing.assert_allclose(coloured_middle([(index, value)], p, autocorrelation), expected)


def test_parzen_window() -> None:
    np.testing.assert_allclose(parzen(np.array([0.0, 0.5, 1.0, 1.5])), [1.0, 0.25, 0.0, 0.0])
