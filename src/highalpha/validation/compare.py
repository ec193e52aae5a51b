"""Compare two time histories channel by channel: RMS and maximum difference, and tolerances.

The test history is interpolated (linearly) onto the reference's times over their common span.
A channel passes when every sample's difference is within its tolerance; a tolerance can be
absolute, relative to the reference value, or both — then, as in simulator qualification (FAA
14 CFR Part 60 / ICAO 9625 practice), **the less restrictive of the two applies** at each sample.

Default tolerances (:data:`QUALIFICATION_TOLERANCES`), simulator-qualification style:

==============  ====================  ====================================================
channel         tolerance             history unit
==============  ====================  ====================================================
``alpha``       +-1.5 deg             deg
``theta``       +-1.5 deg             deg
``V``           +-3 kt                ft/s (3 kt = 5.063 ft/s)
``p``           +-10 % or +-2 deg/s   rad/s
==============  ====================  ====================================================

Other channels are reported (RMS, max) without a pass/fail unless a tolerance is given.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from highalpha.sim.history import History
from highalpha.units import FT_S_PER_KT

__all__ = ["QUALIFICATION_TOLERANCES", "ComparisonError", "Tolerance", "compare_histories"]


class ComparisonError(ValueError):
    """Histories that cannot be compared (no time overlap, missing or unknown channels)."""


@dataclass(frozen=True)
class Tolerance:
    """Allowed difference of one channel, in the channel's own unit.

    Attributes
    ----------
    absolute
        Allowed absolute difference (None: no absolute band).
    relative
        Allowed difference as a fraction of ``|reference|`` at each sample (None: none).
    label
        How the tolerance reads in reports, e.g. ``"+-3 kt"``.
    """

    absolute: float | None = None
    relative: float | None = None
    label: str = ""

    def __post_init__(self) -> None:
        if self.absolute is None and self.relative is None:
            raise ComparisonError("a tolerance needs an absolute or a relative band")
        for name in ("absolute", "relative"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value >= 0.0):
                raise ComparisonError(f"tolerance {name} must be >= 0, got {value!r}")

    def allowed(self, reference: np.ndarray) -> np.ndarray:
        """Allowed |difference| at each sample (the less restrictive band)."""
        bands = []
        if self.absolute is not None:
            bands.append(np.full(reference.shape, self.absolute))
        if self.relative is not None:
            bands.append(self.relative * np.abs(reference))
        return np.maximum.reduce(bands)

    def describe(self) -> str:
        """Label, or one built from the numbers."""
        if self.label:
            return self.label
        parts = []
        if self.relative is not None:
            parts.append(f"+-{100 * self.relative:g} %")
        if self.absolute is not None:
            parts.append(f"+-{self.absolute:g}")
        return " or ".join(parts)


#: Simulator-qualification style tolerances in the history's units (see the module docstring).
QUALIFICATION_TOLERANCES: dict[str, Tolerance] = {
    "alpha": Tolerance(absolute=1.5, label="+-1.5 deg"),
    "theta": Tolerance(absolute=1.5, label="+-1.5 deg"),
    "V": Tolerance(absolute=3.0 * FT_S_PER_KT, label="+-3 kt"),
    "p": Tolerance(absolute=math.radians(2.0), relative=0.10, label="+-10 % or +-2 deg/s"),
}

#: Channels compared by default (when present in both histories).
DEFAULT_CHANNELS = (
    "alpha",
    "beta",
    "theta",
    "phi",
    "psi",
    "V",
    "altitude",
    "p",
    "q",
    "r",
    "nz",
    "ny",
    "dh",
    "da",
    "dr",
    "thrust",
)


def _frame(history: History | pd.DataFrame) -> pd.DataFrame:
    frame = history.frame if isinstance(history, History) else history
    if "time" not in frame.columns:
        raise ComparisonError("a history to compare needs a 'time' column")
    return frame


def compare_histories(
    reference: History | pd.DataFrame,
    test: History | pd.DataFrame,
    channels: Sequence[str] | None = None,
    tolerances: Mapping[str, Tolerance] | None = None,
) -> pd.DataFrame:
    """Channel-by-channel differences ``test - reference`` on the reference's time base.

    Parameters
    ----------
    reference, test
        Histories (or DataFrames with a ``time`` column, s).
    channels
        Channels to compare; default: :data:`DEFAULT_CHANNELS` present in both, plus every
        channel with a tolerance.
    tolerances
        Per-channel tolerances; default :data:`QUALIFICATION_TOLERANCES`. Pass ``{}`` to report
        only.

    Returns
    -------
    pandas.DataFrame
        One row per channel (index: channel): ``unit``, ``rms_difference``,
        ``max_abs_difference``, ``time_of_max`` (s), ``mean_difference``, ``tolerance`` (text),
        ``worst_margin`` (smallest ``allowed - |difference|``, negative when failing),
        ``fraction_within`` and ``passed`` (True/False, None without a tolerance).

    Raises
    ------
    ComparisonError
        No common time span, an unknown channel, or NaN where the comparison needs values.
    """
    ref = _frame(reference)
    tst = _frame(test)
    tolerances = QUALIFICATION_TOLERANCES if tolerances is None else dict(tolerances)
    if channels is None:
        wanted = [c for c in DEFAULT_CHANNELS if c in ref.columns and c in tst.columns]
        wanted += [
            c for c in tolerances if c in ref.columns and c in tst.columns and c not in wanted
        ]
    else:
        wanted = list(channels)
        missing = [c for c in wanted if c not in ref.columns or c not in tst.columns]
        if missing:
            raise ComparisonError(f"channel {missing[0]!r} is not in both histories")
    t_ref = ref["time"].to_numpy(dtype=float)
    t_test = tst["time"].to_numpy(dtype=float)
    if np.any(np.diff(t_test) <= 0.0) or np.any(np.diff(t_ref) <= 0.0):
        raise ComparisonError("history times must be strictly increasing")
    start = max(t_ref[0], t_test[0])
    stop = min(t_ref[-1], t_test[-1])
    if stop < start:
        raise ComparisonError(
            f"no common time span (reference {t_ref[0]:g}..{t_ref[-1]:g} s, "
            f"test {t_test[0]:g}..{t_test[-1]:g} s)"
        )
    inside = (t_ref >= start - 1e-12) & (t_ref <= stop + 1e-12)
    times = t_ref[inside]
    units = {}
    for history in (test, reference):
        if isinstance(history, History):
            units.update(history.units)
    rows = []
    for channel in wanted:
        a = ref[channel].to_numpy(dtype=float)[inside]
        b = np.interp(times, t_test, tst[channel].to_numpy(dtype=float))
        difference = b - a
        if np.isnan(difference).any():
            first = float(times[np.flatnonzero(np.isnan(difference))[0]])
            raise ComparisonError(f"channel {channel!r} is NaN at t = {first:g} s")
        worst = int(np.argmax(np.abs(difference))) if difference.size else 0
        row = {
            "channel": channel,
            "unit": units.get(channel, ""),
            "rms_difference": float(np.sqrt(np.mean(difference**2))),
            "max_abs_difference": float(np.abs(difference[worst])),
            "time_of_max": float(times[worst]),
            "mean_difference": float(np.mean(difference)),
            "tolerance": "",
            "worst_margin": np.nan,
            "fraction_within": np.nan,
            "passed": None,
        }
        tolerance = tolerances.get(channel)
        if tolerance is not None:
            allowed = tolerance.allowed(a)
            margin = allowed - np.abs(difference)
            row["tolerance"] = tolerance.describe()
            row["worst_margin"] = float(margin.min())
            row["fraction_within"] = float(np.mean(margin >= 0.0))
            row["passed"] = bool(np.all(margin >= 0.0))
        rows.append(row)
    table = pd.DataFrame(rows).set_index("channel")
    table.attrs["time_span_s"] = (float(times[0]), float(times[-1]))
    table.attrs["n_samples"] = int(times.size)
    return table
