"""Orthogonal phase-optimised multisine inputs (Morelli 2003; SIDPAC ``mkmsswp``).

Every input channel is a sum of sines at harmonics of the base frequency ``f0 = 1 / T`` of the
excitation time ``T``::

    u_j(t) = A_j sum_{k in K_j} a_k sin(2 pi k f0 t + phi_k)

The harmonic sets ``K_j`` of the channels are disjoint and interleaved over the band (channel
``j`` of ``m`` takes harmonics ``k_min + j, k_min + j + m, ...``), so over ``0..T`` the inputs
are mutually orthogonal (their inner product is zero: each pair of distinct harmonics is) and
each one covers the whole band; all channels can then be moved at once and their effects still
told apart. The phases start from Schroeder's ``phi_k = -pi k (k - 1) / K`` (flat amplitude
spectrum, low peaks) and are then optimised for a low *relative peak factor*

    RPF = (max u - min u) / (2 sqrt(2) rms(u))

(1 for a single sine) by alternating clipping of the time signal with re-imposing the
amplitude spectrum (the clipping algorithm of van der Ouderaa et al.; Morelli used a simplex
search with the same objective). Finally each signal is shifted in time so that it starts at
zero (a shift changes each harmonic's phase by ``2 pi k f0 tau`` and keeps orthogonality), and
it is zero outside ``start .. start + T``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from highalpha.sim.inputs import InputError, Signal

__all__ = [
    "Multisine",
    "orthogonal_multisines",
    "relative_peak_factor",
]

#: Samples per period of the highest harmonic used in the phase optimisation.
_SAMPLES_PER_PERIOD = 16


def _waveform(
    harmonics: NDArray[np.int64], phases: NDArray[np.float64], x: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``sum sin(2 pi k x + phi_k)`` at fractions ``x`` of the period (unit amplitudes)."""
    return np.sin(2.0 * np.pi * np.outer(x, harmonics) + phases[None, :]).sum(axis=1)


def relative_peak_factor(values: NDArray[np.float64]) -> float:
    """``(max - min) / (2 sqrt(2) rms)``: 1 for a sine."""
    values = np.asarray(values, dtype=float)
    rms = float(np.sqrt(np.mean(values**2)))
    return float((values.max() - values.min()) / (2.0 * math.sqrt(2.0) * rms)) if rms else 0.0


@dataclass(frozen=True)
class Multisine(Signal):
    """A multisine increment on one channel from ``start`` for ``duration`` seconds.

    ``harmonics`` are multiples of ``1 / duration`` Hz; ``phases`` (rad) their phases at
    ``start``; ``amplitude`` is the peak of the sum (the signal is scaled to it).
    """

    duration: float = 10.0
    amplitude: float = 0.0
    harmonics: tuple[int, ...] = (1,)
    phases: tuple[float, ...] = (0.0,)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise InputError(f"Multisine: duration must be positive, got {self.duration!r}")
        if not math.isfinite(self.amplitude):
            raise InputError(f"Multisine: amplitude must be finite, got {self.amplitude!r}")
        if not self.harmonics or len(self.harmonics) != len(self.phases):
            raise InputError("Multisine: give one phase per harmonic (at least one)")
        if any(int(k) < 1 for k in self.harmonics):
            raise InputError("Multisine: harmonics must be positive integers")

    @property
    def _peak(self) -> float:
        x = np.linspace(0.0, 1.0, _SAMPLES_PER_PERIOD * max(self.harmonics) * 4, endpoint=False)
        wave = _waveform(np.asarray(self.harmonics), np.asarray(self.phases, float), x)
        return float(np.max(np.abs(wave)))

    def values(self, time: NDArray[np.float64]) -> NDArray[np.float64]:
        x = (np.asarray(time, float) - self.start) / self.duration
        on = (x >= 0.0) & (x < 1.0)
        out = np.zeros_like(x)
        if on.any():
            wave = _waveform(np.asarray(self.harmonics), np.asarray(self.phases, float), x[on])
            out[on] = self.amplitude * wave / self._peak
        return out

    @property
    def end(self) -> float:
        return self.start + self.duration

    @property
    def frequencies_hz(self) -> tuple[float, ...]:
        """The frequencies of its harmonics."""
        return tuple(k / self.duration for k in self.harmonics)


def _optimise(harmonics: NDArray[np.int64], phases: NDArray[np.float64], iterations: int):
    """Clipping iterations on one channel's phases (its harmonics fixed, flat amplitudes)."""
    n = _SAMPLES_PER_PERIOD * int(harmonics.max()) * 2
    x = np.arange(n) / n
    best, best_factor = phases.copy(), relative_peak_factor(_waveform(harmonics, phases, x))
    for step in range(iterations):
        wave = _waveform(harmonics, phases, x)
        level = (0.9 - 0.3 * step / max(iterations - 1, 1)) * np.max(np.abs(wave))
        clipped = np.clip(wave, -level, level)
        spectrum = np.fft.rfft(clipped)
        # sin(2 pi k x + phi) has the rfft coefficient -i n/2 exp(i phi): phi = angle + pi/2
        phases = np.angle(spectrum[harmonics]) + np.pi / 2.0
        factor = relative_peak_factor(_waveform(harmonics, phases, x))
        if factor < best_factor:
            best, best_factor = phases.copy(), factor
    return best, best_factor


def _start_at_zero(harmonics: NDArray[np.int64], phases: NDArray[np.float64]):
    """Shift the signal in time to the zero crossing nearest its start (rising or falling)."""
    n = _SAMPLES_PER_PERIOD * int(harmonics.max()) * 8
    x = np.arange(n) / n
    wave = _waveform(harmonics, phases, x)
    crossings = np.flatnonzero(np.sign(wave[:-1]) != np.sign(wave[1:]))
    if crossings.size == 0:
        return phases
    i = int(crossings[0])
    # linear interpolation of the crossing between samples i and i + 1
    shift = x[i] + (x[1] - x[0]) * wave[i] / (wave[i] - wave[i + 1])
    return np.mod(phases + 2.0 * np.pi * harmonics * shift, 2.0 * np.pi)


@functools.lru_cache(maxsize=64)
def _phases(harmonics: tuple[int, ...], iterations: int) -> tuple[float, ...]:
    """The optimised phases of one channel's harmonics, started at zero (see the module)."""
    # They depend on the harmonics alone: the library's multisines share a few sets, each
    # optimised once (the optimisation is most of the library's construction at import).
    k = np.asarray(harmonics, dtype=np.int64)
    count = k.size
    schroeder = -np.pi * np.arange(1, count + 1) * np.arange(count) / count
    phases, _ = _optimise(k, schroeder, iterations)
    return tuple(float(p) for p in _start_at_zero(k, phases))


def orthogonal_multisines(
    channels: Sequence[str],
    start: float,
    duration: float,
    amplitudes: Sequence[float],
    band_hz: tuple[float, float] = (0.2, 1.5),
    iterations: int = 200,
) -> tuple[Multisine, ...]:
    """Mutually orthogonal multisines, one per channel, over ``band_hz`` (see the module).

    Parameters
    ----------
    channels
        Input channels (``pitch_force``, ``roll_force``, ...), one signal each.
    start, duration
        When the excitation starts and how long it lasts (s); the base frequency is
        ``1 / duration``.
    amplitudes
        Peak of each channel's signal (its units).
    band_hz
        Lowest and highest frequency used.
    iterations
        Clipping iterations of the phase optimisation.
    """
    if len(amplitudes) != len(channels) or not channels:
        raise InputError("orthogonal_multisines: give one amplitude per channel")
    low = max(1, math.ceil(band_hz[0] * duration))
    high = math.floor(band_hz[1] * duration)
    m = len(channels)
    if high - low + 1 < m:
        raise InputError(
            f"orthogonal_multisines: {band_hz[0]:g}..{band_hz[1]:g} Hz over {duration:g} s has "
            f"{max(high - low + 1, 0)} harmonics for {m} channels"
        )
    signals = []
    for j, (channel, amplitude) in enumerate(zip(channels, amplitudes, strict=True)):
        harmonics = np.arange(low + j, high + 1, m, dtype=np.int64)
        phases = np.asarray(_phases(tuple(int(k) for k in harmonics), iterations))
        signals.append(
            Multisine(
                channel,
                float(start),
                duration=float(duration),
                amplitude=float(amplitude),
                harmonics=tuple(int(k) for k in harmonics),
                phases=tuple(float(p) for p in phases),
            )
        )
    return tuple(signals)
