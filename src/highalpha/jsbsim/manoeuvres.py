"""Pilot inputs for JSBSim: doublets, 3-2-1-1s and sweeps on JSBSim's command properties.

Every transition is a smoothstep of ``ramp_s`` seconds, as a pilot's stick is not a step: a
surface that the aerodynamic tables read before its actuator (JSBSim's F-16 aileron) would
otherwise step the moments within one sample. Inputs add to the trimmed commands.

==================  ==============================================================================
manoeuvre           inputs (normalised stick and pedal: ``fcs/*-cmd-norm``)
==================  ==============================================================================
``doublets``        pitch, roll and yaw doublets, 1 s each half, 3 s apart (from 1 s)
``pitch-doublet``   pitch doublet, 1 s each half
``roll-doublet``    roll doublet, 1 s each half
``yaw-doublet``     yaw doublet, 1 s each half
``pitch-3211``      pitch 3-2-1-1, 0.5 s unit
``pitch-sweep``     pitch log sweep 0.2 .. 2 Hz over 20 s
``roll-sweep``      roll log sweep 0.2 .. 2 Hz over 20 s
==================  ==============================================================================
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "COMMANDS",
    "MANOEUVRES",
    "Doublet",
    "ManoeuvreError",
    "Multistep",
    "Signal",
    "Sweep",
    "manoeuvre",
]

#: JSBSim's pilot commands by axis.
COMMANDS = {
    "pitch": "fcs/elevator-cmd-norm",
    "roll": "fcs/aileron-cmd-norm",
    "yaw": "fcs/rudder-cmd-norm",
}
#: Default amplitudes (normalised command) by axis; ``scale`` multiplies them.
AMPLITUDES = {"pitch": 0.1, "roll": 0.25, "yaw": 0.3}


class ManoeuvreError(ValueError):
    """A manoeuvre or signal is malformed (names the problem)."""


def _smoothstep(x: NDArray[np.float64]) -> NDArray[np.float64]:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


@dataclass(frozen=True)
class Signal:
    """An increment on one JSBSim property, zero before ``start_s``."""

    command: str
    start_s: float

    def __post_init__(self) -> None:
        if not self.command.startswith("fcs/"):
            raise ManoeuvreError(f"command {self.command!r} is not an fcs/ property")
        if not (math.isfinite(self.start_s) and self.start_s >= 0.0):
            raise ManoeuvreError(f"{self.command}: start_s must be >= 0, got {self.start_s!r}")

    def value(self, t: ArrayLike) -> NDArray[np.float64]:
        """The increment at time(s) ``t`` (s)."""
        raise NotImplementedError

    @property
    def end_s(self) -> float:
        """Time after which the signal is zero (s)."""
        return self.start_s


@dataclass(frozen=True)
class Multistep(Signal):
    """Alternating steps of ``pattern`` x ``unit_s`` seconds, smoothstep transitions.

    The first step is ``+amplitude``; (1, 1) is a doublet, (3, 2, 1, 1) the 3-2-1-1.
    """

    unit_s: float = 1.0
    amplitude: float = 0.0
    pattern: tuple[float, ...] = (1.0, 1.0)
    ramp_s: float = 0.2

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.pattern or any(not (p > 0) for p in self.pattern):
            raise ManoeuvreError(f"{self.command}: pattern must be positive widths")
        shortest = min(self.pattern) * self.unit_s
        if not (0.0 < self.ramp_s <= shortest):
            raise ManoeuvreError(
                f"{self.command}: need 0 < ramp_s <= the shortest step ({shortest:g} s), got "
                f"ramp_s {self.ramp_s}"
            )

    def value(self, t: ArrayLike) -> NDArray[np.float64]:
        t = np.asarray(t, dtype=float)
        out = np.zeros_like(t)
        level, edge = 0.0, self.start_s
        sign = 1.0
        for units in (*self.pattern, None):
            target = 0.0 if units is None else sign * self.amplitude
            out = out + (target - level) * _smoothstep((t - edge) / self.ramp_s)
            if units is None:
                break
            level, edge, sign = target, edge + units * self.unit_s, -sign
        return out

    @property
    def end_s(self) -> float:
        return self.start_s + sum(self.pattern) * self.unit_s + self.ramp_s


@dataclass(frozen=True)
class Doublet(Multistep):
    """``+amplitude`` for ``unit_s``, ``-amplitude`` for ``unit_s``, back to zero."""


@dataclass(frozen=True)
class Sweep(Signal):
    """``amplitude sin(phase)`` from ``f_start_hz`` to ``f_end_hz`` (log), faded in and out.

    The envelope rises and falls by smoothsteps of ``ramp_s`` so that the input starts and ends
    without a step.
    """

    duration_s: float = 20.0
    amplitude: float = 0.0
    f_start_hz: float = 0.2
    f_end_hz: float = 2.0
    ramp_s: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (self.f_start_hz > 0 and self.f_end_hz > 0 and self.duration_s > 2 * self.ramp_s):
            raise ManoeuvreError(
                f"{self.command}: sweep needs positive frequencies and duration_s > 2 ramp_s"
            )

    def value(self, t: ArrayLike) -> NDArray[np.float64]:
        t = np.asarray(t, dtype=float)
        tau = np.clip(t - self.start_s, 0.0, self.duration_s)
        rate = math.log(self.f_end_hz / self.f_start_hz) / self.duration_s
        if rate == 0.0:
            phase = 2.0 * np.pi * self.f_start_hz * tau
        else:
            phase = 2.0 * np.pi * self.f_start_hz * (np.exp(rate * tau) - 1.0) / rate
        envelope = _smoothstep(tau / self.ramp_s) * _smoothstep(
            (self.duration_s - tau) / self.ramp_s
        )
        return self.amplitude * envelope * np.sin(phase)

    @property
    def end_s(self) -> float:
        return self.start_s + self.duration_s


def _doublet(axis: str, start: float, scale: float) -> Doublet:
    return Doublet(COMMANDS[axis], start, unit_s=1.0, amplitude=AMPLITUDES[axis] * scale)


def _doublets(scale: float) -> tuple[Signal, ...]:
    return tuple(_doublet(a, 1.0 + 5.0 * k, scale) for k, a in enumerate(("pitch", "roll", "yaw")))


def _sweep(axis: str) -> Callable[[float], tuple[Signal, ...]]:
    return lambda scale: (Sweep(COMMANDS[axis], 1.0, amplitude=AMPLITUDES[axis] * scale),)


#: Manoeuvre name -> builder of its signals for an amplitude ``scale``.
MANOEUVRES: dict[str, Callable[[float], tuple[Signal, ...]]] = {
    "doublets": _doublets,
    "pitch-doublet": lambda scale: (_doublet("pitch", 1.0, scale),),
    "roll-doublet": lambda scale: (_doublet("roll", 1.0, scale),),
    "yaw-doublet": lambda scale: (_doublet("yaw", 1.0, scale),),
    "pitch-3211": lambda scale: (
        Multistep(
            COMMANDS["pitch"],
            1.0,
            unit_s=0.5,
            amplitude=AMPLITUDES["pitch"] * scale,
            pattern=(3.0, 2.0, 1.0, 1.0),
        ),
    ),
    "pitch-sweep": _sweep("pitch"),
    "roll-sweep": _sweep("roll"),
}


def manoeuvre(name: str, scale: float = 1.0) -> tuple[Signal, ...]:
    """The signals of a named manoeuvre (:data:`MANOEUVRES`), amplitudes times ``scale``."""
    if name not in MANOEUVRES:
        raise ManoeuvreError(f"unknown manoeuvre {name!r}; use {', '.join(MANOEUVRES)}")
    if not (math.isfinite(scale) and scale > 0):
        raise ManoeuvreError(f"manoeuvre scale must be positive, got {scale!r}")
    return MANOEUVRES[name](scale)
