"""Orthogonal phase-optimised multisines (Morelli 2003)."""

from __future__ import annotations

import numpy as np
import pytest

from highalpha.sim.inputs import InputError
from highalpha.synthetic.multisine import orthogonal_multisines, relative_peak_factor


def test_multisines_are_orthogonal_low_peak_and_start_at_zero() -> None:
    channels = ["pitch_force", "roll_force", "pedal_force", "nozzle_yaw_command"]
    signals = orthogonal_multisines(channels, 4.0, 20.0, [30.0, 30.0, 200.0, 3.0])
    t = np.arange(0.0, 30.0, 0.01)
    on = (t >= 4.0) & (t < 24.0)
    values = np.array([s.values(t) for s in signals])
    # zero outside the excitation; the peak is the amplitude asked for
    assert np.all(values[:, ~on] == 0.0)
    np.testing.assert_allclose(np.abs(values).max(axis=1), [30.0, 30.0, 200.0, 3.0], rtol=2e-3)
    # distinct harmonics of 1/T are orthogonal over T (sampled at 100 Hz: to 1e-12)
    gram = values[:, on] @ values[:, on].T
    norms = np.sqrt(np.diag(gram))
    assert np.max(np.abs(gram / np.outer(norms, norms) - np.eye(4))) < 1e-9
    # each channel spans the band; harmonic sets are disjoint and interleaved
    harmonics = [set(s.harmonics) for s in signals]
    assert sum(len(h) for h in harmonics) == len(set().union(*harmonics)) == 30 - 4 + 1
    assert min(min(h) for h in harmonics) == 4 and max(max(h) for h in harmonics) == 30
    # phase optimisation: lower than Schroeder's phases for the same harmonics, and below 1.35
    # (a sine is 1; Morelli reports 1.1..1.3 for such sets)
    x = np.arange(2000) / 2000
    for signal, row in zip(signals, values[:, on], strict=True):
        k = np.asarray(signal.harmonics)
        schroeder = -np.pi * np.arange(1, k.size + 1) * np.arange(k.size) / k.size
        reference = np.sin(2 * np.pi * np.outer(x, k) + schroeder).sum(axis=1)
        assert 1.0 <= relative_peak_factor(row) < min(1.35, relative_peak_factor(reference))
    # starts at zero (no step at the start of the excitation)
    assert np.all(np.abs(values[:, on][:, 0]) < 1e-3 * np.abs(values).max(axis=1))


def test_multisine_errors() -> None:
    with pytest.raises(InputError, match="harmonics"):
        orthogonal_multisines(["pitch_force"] * 5, 0.0, 2.0, [1.0] * 5, (0.2, 1.0))
    with pytest.raises(InputError, match="one amplitude per channel"):
        orthogonal_multisines(["pitch_force"], 0.0, 10.0, [1.0, 2.0])
