"""Pass/fail criteria of a piloted flight: tracking, reaching a value, staying in the envelope."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from highalpha.synthetic.errors import ManoeuvreError
from highalpha.synthetic.flying import FlownManoeuvre

__all__ = ["ENVELOPE_FLAGS", "Check", "CheckResult", "evaluate_checks"]

#: Aerodynamic-flag bits that mean the model's envelope was left (inputs outside their declared
#: ranges or table arguments clamped); bit 60 (airspeed too low for the rate terms) and 62 (NaN)
#: are reported apart.
ENVELOPE_FLAGS = (1 << 61) | ((1 << 32) - 1)


@dataclass(frozen=True)
class Check:
    """One pass/fail criterion of a flight.

    Attributes
    ----------
    kind
        ``"track"``: ``|channel - target| <= tolerance`` over ``window``; ``"reach"``: the channel's
        maximum (``tolerance > 0``: at least ``tolerance``) or minimum (``tolerance < 0``: at most
        ``tolerance``) within ``window``; ``"envelope"``: no aerodynamic envelope flag in
        ``window``.
    channel
        ``alpha``, ``beta``, ``phi`` (deg) or ``nz`` (g).
    window
        ``(start, end)`` seconds.
    tolerance
        deg (or g).
    """

    kind: str
    channel: str = "alpha"
    window: tuple[float, float] = (0.0, math.inf)
    tolerance: float = 0.0

    def describe(self) -> str:
        """One line."""
        a, b = self.window
        span = f"{a:g}..{b:g} s"
        if self.kind == "track":
            return f"{self.channel} within {self.tolerance:g} of its target over {span}"
        if self.kind == "reach":
            word = "reaches at least" if self.tolerance > 0 else "goes down to at most"
            return f"{self.channel} {word} {self.tolerance:g} within {span}"
        return f"stays inside the aerodynamic model's envelope over {span}"

    @classmethod
    def track(cls, channel: str, start: float, end: float, tolerance: float) -> Check:
        """``|channel - target| <= tolerance`` over ``start..end`` s."""
        return cls("track", channel, (start, end), tolerance)

    @classmethod
    def reach(cls, channel: str, start: float, end: float, value: float) -> Check:
        """The channel reaches ``value`` (at least if positive, at most if negative) in time."""
        return cls("reach", channel, (start, end), value)

    @classmethod
    def envelope(cls, end: float) -> Check:
        """No aerodynamic envelope flag from the start to ``end`` s."""
        return cls("envelope", "aero_flags", (0.0, end), 0.0)


@dataclass(frozen=True)
class CheckResult:
    """Outcome of a :class:`Check` on a flight: the measured value and whether it passed."""

    check: Check
    value: float
    passed: bool

    def describe(self) -> str:
        """One line."""
        verdict = "pass" if self.passed else "FAIL"
        return f"{verdict}: {self.check.describe()} (measured {self.value:.3g})"


def evaluate_checks(checks: Sequence[Check], flown: FlownManoeuvre) -> list[CheckResult]:
    """Evaluate every check on a flight (tracking checks against the flight's own targets)."""
    frame = flown.frame
    time = frame["time"].to_numpy()
    targets = flown.targets
    results = []
    for check in checks:
        inside = (time >= check.window[0] - 1e-9) & (time <= check.window[1] + 1e-9)
        if check.kind == "envelope":
            flags = frame["aero_flags"].to_numpy()[inside].astype(np.int64)
            bad = int(np.count_nonzero(flags & ENVELOPE_FLAGS))
            results.append(CheckResult(check, float(bad), bad == 0 and flown.completed))
            continue
        values = frame[check.channel].to_numpy()[inside]
        if check.kind == "track":
            schedule = {"alpha": targets.alpha, "beta": targets.beta, "phi": targets.bank}.get(
                check.channel
            )
            if schedule is None:
                raise ManoeuvreError(f"check on {check.channel}: the manoeuvre has no such target")
            error = values - schedule(time[inside])
            if check.channel == "phi":
                error = (error + 180.0) % 360.0 - 180.0
            worst = float(np.max(np.abs(error))) if error.size else math.inf
            results.append(CheckResult(check, worst, worst <= check.tolerance))
        elif check.kind == "reach":
            if check.tolerance > 0:
                value = float(np.max(values))
                results.append(CheckResult(check, value, value >= check.tolerance))
            else:
                value = float(np.min(values))
                results.append(CheckResult(check, value, value <= check.tolerance))
        else:
            raise ManoeuvreError(f"unknown check kind {check.kind!r}")
    return results
