"""What the test pilot flies: target schedules, open-loop test inputs, hands-off windows."""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from highalpha.jsonvalue import JsonValue
from highalpha.sim.inputs import Signal
from highalpha.synthetic.errors import PilotError

__all__ = ["PILOT_AXES", "PILOT_CHANNELS", "PilotTargets", "Schedule"]

#: Pilot-input channels the test pilot drives (units: :data:`highalpha.sim.layout.INPUT_CHANNELS`).
PILOT_CHANNELS = (
    "pitch_force",
    "roll_force",
    "pedal_force",
    "throttle",
    "nozzle_pitch_command",
    "nozzle_yaw_command",
)
#: The pilot's loops: the axes a hands-off window can freeze.
PILOT_AXES = ("pitch", "roll", "yaw", "throttle")


@dataclass(frozen=True)
class Schedule:
    """A target as a function of time: piecewise linear through ``(times, values)``, held outside.

    Attributes
    ----------
    times
        Breakpoint times (s), non-decreasing (a repeated time makes a step).
    values
        Target values at those times (deg for angles, 0..1 for the throttle).
    """

    times: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        times = tuple(float(t) for t in self.times)
        values = tuple(float(v) for v in self.values)
        if not times or len(times) != len(values):
            raise PilotError(
                f"schedule needs as many values as times (>= 1), got {len(times)} and {len(values)}"
            )
        if not all(math.isfinite(x) for x in (*times, *values)):
            raise PilotError("schedule times and values must be finite")
        if any(b < a for a, b in itertools.pairwise(times)):
            raise PilotError(f"schedule times must be non-decreasing: {times}")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "values", values)

    @classmethod
    def constant(cls, value: float) -> Schedule:
        """The same value at all times."""
        return cls((0.0,), (value,))

    @classmethod
    def points(cls, *pairs: tuple[float, float]) -> Schedule:
        """From ``(time, value)`` pairs."""
        return cls(tuple(p[0] for p in pairs), tuple(p[1] for p in pairs))

    def __call__(self, time: float | NDArray[np.float64]) -> float | NDArray[np.float64]:
        """Value at ``time`` (s)."""
        if len(self.times) == 1:
            return np.full_like(np.asarray(time, float), self.values[0])[()]
        return np.interp(time, self.times, self.values)

    def slope(self, time: float) -> float:
        """Rate of change at ``time`` (units/s; 0 outside, right-sided at a breakpoint)."""
        times = self.times
        for i in range(len(times) - 1):
            if times[i] <= time < times[i + 1]:
                return (self.values[i + 1] - self.values[i]) / (times[i + 1] - times[i])
        return 0.0

    @property
    def span(self) -> tuple[float, float]:
        """Smallest and largest value."""
        return min(self.values), max(self.values)

    def to_dict(self) -> dict[str, list[float]]:
        """Plain-JSON form."""
        return {"times": list(self.times), "values": list(self.values)}

    @classmethod
    def from_dict(cls, document: Mapping[str, Sequence[float]]) -> Schedule:
        """From :meth:`to_dict`."""
        try:
            return cls(tuple(document["times"]), tuple(document["values"]))
        except (KeyError, TypeError) as error:
            raise PilotError(f"schedule needs 'times' and 'values' lists ({error})") from None


@dataclass(frozen=True)
class PilotTargets:
    """What the pilot flies: target schedules, open-loop test inputs, hands-off windows.

    Attributes
    ----------
    alpha, beta, bank
        Target angle of attack, sideslip and bank (deg); None switches that loop off (stick or
        pedals at their trim value, plus any open-loop input).
    throttle
        Throttle schedule (0..1; 0.77 military, 1 maximum afterburner); None holds the trim
        throttle.
    open_loop
        Scripted increments (:class:`highalpha.sim.inputs.Signal`: Doublet, Pulse, Step...) on the
        pilot channels of :data:`PILOT_CHANNELS`, added at the simulation rate.
    hands_off
        Axis (``pitch``, ``roll``, ``yaw``, ``throttle``) -> ``(start, end)`` windows (s) in which
        that loop's output is frozen.
    """

    alpha: Schedule | None = None
    beta: Schedule | None = None
    bank: Schedule | None = None
    throttle: Schedule | None = None
    open_loop: tuple[Signal, ...] = ()
    hands_off: Mapping[str, tuple[tuple[float, float], ...]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for signal in self.open_loop:
            if not isinstance(signal, Signal):
                raise PilotError(f"open-loop input {signal!r} is not a Signal (Doublet, Pulse...)")
            if signal.channel not in PILOT_CHANNELS:
                raise PilotError(
                    f"open-loop input on {signal.channel!r}: the pilot drives "
                    f"{', '.join(PILOT_CHANNELS)}"
                )
        windows = {}
        for axis, spans in dict(self.hands_off).items():
            if axis not in PILOT_AXES:
                raise PilotError(f"hands-off axis {axis!r}: use one of {', '.join(PILOT_AXES)}")
            spans = tuple((float(a), float(b)) for a, b in spans)
            if any(b < a for a, b in spans):
                raise PilotError(f"hands-off window of {axis} ends before it starts: {spans}")
            windows[axis] = spans
        object.__setattr__(self, "open_loop", tuple(self.open_loop))
        object.__setattr__(self, "hands_off", windows)

    def is_hands_off(self, axis: str, time: float) -> bool:
        """True inside a hands-off window of ``axis``."""
        return any(a <= time < b for a, b in self.hands_off.get(axis, ()))

    def to_dict(self) -> dict[str, JsonValue]:
        """Plain-JSON form (open-loop inputs as their repr)."""
        out: dict[str, JsonValue] = {}
        for name in ("alpha", "beta", "bank", "throttle"):
            schedule = getattr(self, name)
            out[name] = None if schedule is None else schedule.to_dict()
        out["open_loop"] = [repr(s) for s in self.open_loop]
        out["hands_off"] = {k: [list(w) for w in v] for k, v in self.hands_off.items()}
        return out
