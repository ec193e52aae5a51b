"""Physical plausibility of recorded samples: a range and a rate of change per channel.

The ranges of :data:`~highalpha.flight.QUANTITIES` say what a quantity can physically be and only
flag a sample; plausibility says what a working sensor on an aircraft in flight can read, and a
sample outside it is a sensor or recording fault (an alpha vane at 400 deg, an accelerometer at
1e300): the extraction invalidates the slices it touches instead of turning it into coefficients.

A sample is implausible when it is outside its channel's :class:`Plausible` range, or when the
change from the previous or to the next sample is faster than the channel's largest rate of
change plus six times the rate that white noise of the declared 1-sigma gives
(``sqrt(2) sigma / dt``), so a noisy channel sampled fast is not mistaken for a faulty one. Both
samples of a too-fast step are implausible (which of the two is wrong cannot be told).

The limits are for a fighter-class aircraft in flight up to the post-stall regime, with margin:
an alpha vane turns at most ~1,000 deg/s (vane dynamics, not the aircraft, limit it), an
accelerometer reads at most ~20 g, a gyro at most 10 rad/s, a surface moves at most a few hundred
deg/s (actuator rate limits are 60..120 deg/s).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from highalpha import units

__all__ = ["NOISE_RATE_SIGMAS", "PLAUSIBLE", "PlausibilityReport", "Plausible", "implausible"]

#: Multiples of the noise-induced rate added to a channel's largest rate of change.
NOISE_RATE_SIGMAS = 6.0

_G = units.STANDARD_GRAVITY_FT_S2


@dataclass(frozen=True)
class Plausible:
    """What a working sensor can read: ``low..high`` and at most ``rate`` per second."""

    low: float
    high: float
    rate: float


#: Plausible range and rate of change per channel, in project units (per second for the rate).
PLAUSIBLE: dict[str, Plausible] = {
    "alpha_vane": Plausible(-180.0, 180.0, 1_000.0),
    "beta_vane": Plausible(-180.0, 180.0, 1_000.0),
    "V": Plausible(0.0, 3_000.0, 30.0 * _G),
    "qbar": Plausible(0.0, 5_000.0, 5_000.0),
    "mach": Plausible(0.0, 3.0, 3.0),
    "altitude": Plausible(-2_000.0, 100_000.0, 2_000.0),
    "p": Plausible(-10.0, 10.0, 100.0),
    "q": Plausible(-10.0, 10.0, 100.0),
    "r": Plausible(-10.0, 10.0, 100.0),
    "ax": Plausible(-20.0 * _G, 20.0 * _G, 1_000.0 * _G),
    "ay": Plausible(-20.0 * _G, 20.0 * _G, 1_000.0 * _G),
    "az": Plausible(-20.0 * _G, 20.0 * _G, 1_000.0 * _G),
    "dh": Plausible(-45.0, 45.0, 500.0),
    "da": Plausible(-45.0, 45.0, 500.0),
    "dr": Plausible(-45.0, 45.0, 500.0),
    "dlef": Plausible(-10.0, 40.0, 500.0),
    "dsb": Plausible(-10.0, 90.0, 500.0),
    "nozzle_pitch": Plausible(-45.0, 45.0, 500.0),
    "nozzle_yaw": Plausible(-45.0, 45.0, 500.0),
    "thrust": Plausible(-10_000.0, 60_000.0, 100_000.0),
    # Mass properties come from a mass model, not a sensor: a range, no rate.
    "weight": Plausible(1_000.0, 200_000.0, math.inf),
    "xcg": Plausible(-1.0, 2.0, math.inf),
}


@dataclass(frozen=True)
class PlausibilityReport:
    """Implausible samples: the mask (any channel) and the count per channel."""

    mask: NDArray[np.bool_]
    counts: dict[str, int]

    @property
    def samples(self) -> int:
        """Samples implausible in at least one channel."""
        return int(np.count_nonzero(self.mask))

    def lines(self) -> list[str]:
        """One line per channel with implausible samples."""
        out = []
        for name, count in self.counts.items():
            limit = PLAUSIBLE[name]
            unit = units.UNITS.get(name, "")
            out.append(
                f"{name}: {count} implausible samples (outside {limit.low:g}..{limit.high:g} "
                f"{unit} or faster than {limit.rate:g} {unit}/s)"
            )
        return out


def implausible(
    channels: Mapping[str, ArrayLike],
    time: ArrayLike,
    noise: Mapping[str, float | ArrayLike | None] | None = None,
) -> PlausibilityReport:
    """The samples of ``channels`` outside their :data:`PLAUSIBLE` range or rate of change.

    Parameters
    ----------
    channels
        Channel arrays by quantity name (project units); names without a plausibility entry are
        not checked. NaN samples are drop-outs, not implausible.
    time
        Sample times (s), strictly increasing.
    noise
        1-sigma noise per channel (project units), widening the rate limit (module docstring).
    """
    t = np.asarray(time, dtype=float)
    n = t.size
    mask = np.zeros(n, bool)
    counts: dict[str, int] = {}
    dt = np.diff(t)
    for name, values in channels.items():
        limit = PLAUSIBLE.get(name)
        if limit is None:
            continue
        x = np.broadcast_to(np.asarray(values, dtype=float), (n,))
        with np.errstate(invalid="ignore", over="ignore"):
            bad = (x < limit.low) | (x > limit.high) | np.isinf(x)
            if n > 1:
                sigma = (noise or {}).get(name)
                sigma_max = 0.0 if sigma is None else float(np.nanmax(np.abs(sigma)))
                sigma_max = sigma_max if math.isfinite(sigma_max) else 0.0
                allowed = limit.rate + NOISE_RATE_SIGMAS * math.sqrt(2.0) * sigma_max / dt
                fast = np.abs(np.diff(x)) > allowed * dt
                bad[:-1] |= fast
                bad[1:] |= fast
        count = int(np.count_nonzero(bad))
        if count:
            counts[name] = count
            mask |= bad
    return PlausibilityReport(mask, counts)
