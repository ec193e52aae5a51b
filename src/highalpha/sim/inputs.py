"""Simulation inputs: scripted test inputs and recorded time histories, sampled on the sim clock.

Channels (:data:`highalpha.sim.layout.INPUT_CHANNELS`, units fixed):

========================  =====  ==================================================================
channel                   unit   meaning
========================  =====  ==================================================================
``pitch_force``           lbf    pitch stick force, + aft (pull)
``roll_force``            lbf    roll stick force, + right
``pedal_force``           lbf    pedal force, + right pedal (nose right)
``throttle``              1      throttle 0..1 (0.77 = military power)
``speed_brake``           deg    speed-brake command through the FCS actuator
``nozzle_pitch_command``  deg    pilot thrust-vectoring commands through the FCS
``nozzle_yaw_command``    deg
``dh da dd dr dlef dsb``  deg    surfaces: with the FCS on, added to the FCS commands at the
``nozzle_pitch``,         deg    actuators (programmed test input); with the FCS bypassed, the
``nozzle_yaw``                   surface positions themselves
========================  =====  ==================================================================

Scripted inputs (:class:`Step`, :class:`Pulse`, :class:`Doublet`, :class:`Multistep`,
:class:`Ramp`, :class:`Sweep`) are *increments* added to the trim values. Recorded inputs
(:class:`RecordedInput`, from a CSV/Parquet file or a DataFrame) are *absolute* values that replace
the trim values, interpolated linearly on the simulation clock; ``kind="pilot"`` drives the FCS,
``kind="surfaces"`` gives surface positions and bypasses the FCS and its actuators. Inputs are
sampled at the step times ``t_k = k dt`` and held over the step (zero-order hold; surface
positions in bypass mode are linear over the step).

Both :class:`RecordedInput` and the sampled :class:`InputTable` are
:class:`~highalpha.timehistory.TimeHistory` kinds (their channels carry the units above). Bad input
gives :class:`InputError` (a ``ValueError``) with a one-line message naming the problem.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from highalpha.sim import layout as sim_layout
from highalpha.timehistory import (
    TIME,
    JsonValue,
    TimeHistory,
    TimeHistoryError,
    numeric_values,
    read_table,
)

__all__ = [
    "REQUIRED_SURFACE_CHANNELS",
    "Doublet",
    "InputError",
    "InputTable",
    "Multistep",
    "Pulse",
    "Ramp",
    "RecordedInput",
    "ScriptedInput",
    "Signal",
    "Step",
    "Sweep",
]

#: Channels a surface-position replay must have (the rest default to the trim values).
REQUIRED_SURFACE_CHANNELS = ("dh", "da", "dr", "dlef", "throttle")
# Time comparisons of scripted inputs allow for the rounding of k * dt.
_TIME_SLACK = 1e-9


class InputError(TimeHistoryError):
    """Simulation inputs are malformed; the message names the channel, row or file."""


def _check_channel(channel: str) -> str:
    if channel not in sim_layout.INPUT_CHANNELS:
        raise InputError(
            f"unknown input channel {channel!r}; use one of {', '.join(sim_layout.INPUT_CHANNELS)}"
        )
    return channel


def _check_number(owner: str, name: str, value: float, positive: bool = False) -> float:
    if not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError(f"{owner}: {name} must be a finite number, got {value!r}")
    if positive and value <= 0.0:
        raise InputError(f"{owner}: {name} must be positive, got {value!r}")
    return float(value)


def _input_units(names: Iterable[str]) -> dict[str, str]:
    return {TIME: "s"} | {name: sim_layout.INPUT_CHANNELS[name][1] for name in names}


@dataclass(eq=False, kw_only=True, repr=False)
class InputTable(TimeHistory):
    """Input columns on the simulation clock, as the compiled step reads them.

    Attributes
    ----------
    channels
        ``time`` (``t_k = k dt``, s) and one column per input channel (:attr:`inputs`).
    codes, modes
        Input code (``IN_*``) and ``INPUT_MODE_*`` of each input channel.
    kind
        ``"pilot"`` (through the FCS) or ``"surfaces"`` (FCS bypassed).
    """

    codes: NDArray[np.int64]
    modes: NDArray[np.int64]
    kind: str = "pilot"

    Error = InputError

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (len(self.codes) == len(self.modes) == len(self.inputs)):
            raise InputError(
                f"input table: {len(self.inputs)} input channels but {len(self.codes)} codes "
                f"and {len(self.modes)} modes"
            )

    @classmethod
    def of(
        cls,
        time: NDArray[np.float64],
        columns: Mapping[str, NDArray[np.float64]],
        mode: int,
        kind: str = "pilot",
        model_channels: Mapping[str, str] | None = None,
    ) -> InputTable:
        """A table of input channels sampled at ``time``, all in one mode (``INPUT_MODE_*``).

        ``model_channels`` (name -> unit, in :meth:`Vehicle.model_channels` order) are the
        vehicle's own model channels: columns of those names drive them.
        """
        order = list(model_channels or {})
        units = _input_units(n for n in columns if n not in order)
        codes = []
        for name in columns:
            if name in order:
                codes.append(sim_layout.IN_CHANNEL_BASE + order.index(name))
                units[name] = (model_channels or {})[name]
            else:
                codes.append(sim_layout.INPUT_CHANNELS[_check_channel(name)][0])
        return cls(
            channels={TIME: np.asarray(time, dtype=float)} | dict(columns),
            units=units,
            codes=np.array(codes, dtype=np.int64),
            modes=np.full(len(codes), mode, dtype=np.int64),
            kind=kind,
        )

    @classmethod
    def empty(cls, time: NDArray[np.float64]) -> InputTable:
        """No input at all (a trimmed run) at the sample times ``time``."""
        return cls.of(time, {}, sim_layout.INPUT_MODE_SET)

    @property
    def inputs(self) -> tuple[str, ...]:
        """The input channels (every channel but ``time``), in the order of codes and modes."""
        return tuple(name for name in self.channels if name != TIME)

    @classmethod
    def _from_file(
        cls, channels: dict[str, NDArray[np.generic]], document: Mapping[str, JsonValue]
    ) -> InputTable:
        raise cls.Error("input tables are sampled from inputs (their table method), not read")


# --------------------------------------------------------------------------- scripted signals
@dataclass(frozen=True)
class Signal:
    """Base of the scripted signals: an increment on one channel, zero before ``start`` (s)."""

    channel: str
    start: float

    def __post_init__(self) -> None:
        _check_channel(self.channel)
        _check_number(type(self).__name__, "start", self.start)
        if self.start < 0.0:
            raise InputError(f"{type(self).__name__}: start must be >= 0 s, got {self.start!r}")

    def values(self, time: NDArray[np.float64]) -> NDArray[np.float64]:
        """The increment at each time (s)."""
        raise NotImplementedError

    @property
    def end(self) -> float:
        """Time after which the signal no longer changes (s)."""
        return self.start


@dataclass(frozen=True)
class Step(Signal):
    """``amplitude`` from ``start`` on (held)."""

    amplitude: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_number("Step", "amplitude", self.amplitude)

    def values(self, time: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.where(time >= self.start - _TIME_SLACK, self.amplitude, 0.0)


@dataclass(frozen=True)
class Pulse(Signal):
    """``amplitude`` for ``width`` seconds from ``start``, zero otherwise."""

    width: float = 1.0
    amplitude: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_number("Pulse", "width", self.width, positive=True)
        _check_number("Pulse", "amplitude", self.amplitude)

    def values(self, time: NDArray[np.float64]) -> NDArray[np.float64]:
        on = (time >= self.start - _TIME_SLACK) & (time < self.start + self.width - _TIME_SLACK)
        return np.where(on, self.amplitude, 0.0)

    @property
    def end(self) -> float:
        return self.start + self.width


@dataclass(frozen=True)
class Multistep(Signal):
    """Alternating steps of ``pattern`` x ``width`` seconds: (3, 2, 1, 1) is the 3-2-1-1 input.

    The first step is ``+amplitude``, the next ``-amplitude``, and so on; (1, 1) is a doublet.
    """

    width: float = 1.0
    amplitude: float = 0.0
    pattern: tuple[float, ...] = (3.0, 2.0, 1.0, 1.0)

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_number(type(self).__name__, "width", self.width, positive=True)
        _check_number(type(self).__name__, "amplitude", self.amplitude)
        if not self.pattern or any(not (float(p) > 0.0) for p in self.pattern):
            raise InputError(f"{type(self).__name__}: pattern must be positive widths")

    def values(self, time: NDArray[np.float64]) -> NDArray[np.float64]:
        out = np.zeros_like(time, dtype=float)
        edge = self.start
        sign = 1.0
        for units in self.pattern:
            stop = edge + float(units) * self.width
            on = (time >= edge - _TIME_SLACK) & (time < stop - _TIME_SLACK)
            out[on] = sign * self.amplitude
            edge = stop
            sign = -sign
        return out

    @property
    def end(self) -> float:
        return self.start + sum(float(p) for p in self.pattern) * self.width


@dataclass(frozen=True)
class Doublet(Multistep):
    """``+amplitude`` for ``width`` seconds, then ``-amplitude`` for ``width``, then zero."""

    pattern: tuple[float, ...] = (1.0, 1.0)


@dataclass(frozen=True)
class Ramp(Signal):
    """Linear from 0 at ``start`` to ``amplitude`` at ``start + duration``, then held."""

    duration: float = 1.0
    amplitude: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_number("Ramp", "duration", self.duration, positive=True)
        _check_number("Ramp", "amplitude", self.amplitude)

    def values(self, time: NDArray[np.float64]) -> NDArray[np.float64]:
        fraction = np.clip((time - self.start) / self.duration, 0.0, 1.0)
        return self.amplitude * fraction

    @property
    def end(self) -> float:
        return self.start + self.duration


@dataclass(frozen=True)
class Sweep(Signal):
    """Frequency sweep ``amplitude sin(phase(t))`` from ``f_start`` to ``f_end`` Hz.

    ``kind="log"`` (default: equal time per octave, the usual flight-test sweep) or ``"linear"``;
    the phase starts at zero so the input starts without a step, and the input stops after
    ``duration`` seconds.
    """

    duration: float = 10.0
    amplitude: float = 0.0
    f_start_hz: float = 0.1
    f_end_hz: float = 2.0
    kind: str = "log"

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_number("Sweep", "duration", self.duration, positive=True)
        _check_number("Sweep", "amplitude", self.amplitude)
        _check_number("Sweep", "f_start_hz", self.f_start_hz, positive=True)
        _check_number("Sweep", "f_end_hz", self.f_end_hz, positive=True)
        if self.kind not in ("log", "linear"):
            raise InputError(f"Sweep: kind must be 'log' or 'linear', got {self.kind!r}")

    def values(self, time: NDArray[np.float64]) -> NDArray[np.float64]:
        tau = np.clip(time - self.start, 0.0, self.duration)
        f0, f1, duration = self.f_start_hz, self.f_end_hz, self.duration
        if self.kind == "linear" or f1 == f0:
            phase = 2.0 * np.pi * (f0 * tau + 0.5 * (f1 - f0) / duration * tau**2)
        else:
            rate = math.log(f1 / f0) / duration
            phase = 2.0 * np.pi * f0 * (np.exp(rate * tau) - 1.0) / rate
        on = (time >= self.start - _TIME_SLACK) & (time < self.start + duration - _TIME_SLACK)
        return np.where(on, self.amplitude * np.sin(phase), 0.0)

    @property
    def end(self) -> float:
        return self.start + self.duration


@dataclass(frozen=True)
class ScriptedInput:
    """A set of scripted signals (increments about trim); several on one channel add up."""

    signals: tuple[Signal, ...] = ()
    description: str = ""

    def __init__(self, *signals: Signal | Iterable[Signal], description: str = "") -> None:
        flat: list[Signal] = []
        for item in signals:
            if isinstance(item, Signal):
                flat.append(item)
            else:
                flat.extend(item)
        for item in flat:
            if not isinstance(item, Signal):
                raise InputError(f"scripted input: {item!r} is not a signal (Step, Doublet, ...)")
        object.__setattr__(self, "signals", tuple(flat))
        object.__setattr__(self, "description", description)

    @property
    def kind(self) -> str:
        """Scripted inputs always go through the FCS (surface channels are command increments)."""
        return "pilot"

    @property
    def end(self) -> float:
        """Time of the last change (s)."""
        return max((s.end for s in self.signals), default=0.0)

    def table(self, time: NDArray[np.float64], kind: str = "pilot") -> InputTable:
        """The signals sampled at ``time`` (s), one column per channel, mode add."""
        columns: dict[str, NDArray[np.float64]] = {}
        for signal in self.signals:
            columns[signal.channel] = columns.get(signal.channel, 0.0) + signal.values(time)
        return InputTable.of(time, columns, sim_layout.INPUT_MODE_ADD, kind)


# --------------------------------------------------------------------------- recorded inputs
@dataclass(eq=False, kw_only=True, repr=False)
class RecordedInput(TimeHistory):
    """A recorded time history of inputs, replayed on the simulation clock.

    Attributes
    ----------
    channels
        ``time`` relative to the first sample (s, strictly increasing) and the input channels
        (:attr:`inputs`: absolute values in the units of :data:`INPUT_CHANNELS`).
    kind
        ``"pilot"``: pilot inputs through the FCS; ``"surfaces"``: surface positions (and
        throttle), FCS and actuators bypassed.
    source
        Where it came from (for messages).
    """

    kind: str = "pilot"
    source: str = "recorded input"
    model_channels: Mapping[str, str] | None = None

    Error = InputError

    @property
    def inputs(self) -> tuple[str, ...]:
        """The input channels (every channel but ``time``)."""
        return tuple(name for name in self.channels if name != TIME)

    @property
    def duration(self) -> float:
        """Length of the record (s)."""
        return float(self.time[-1])

    @classmethod
    def from_frame(
        cls,
        frame: pd.DataFrame,
        kind: str | None = None,
        source: str = "input table",
        time_column: str = "time",
        channels: Sequence[str] | None = None,
        model_channels: Mapping[str, str] | None = None,
    ) -> RecordedInput:
        """Validate a table of inputs: a time column plus input channels (others are ignored).

        Parameters
        ----------
        frame
            The table.
        kind
            ``"pilot"`` or ``"surfaces"``; None: ``"surfaces"`` if every channel of
            :data:`REQUIRED_SURFACE_CHANNELS` is there, else ``"pilot"``.
        source
            Name used in error messages (a file name).
        time_column
            Name of the time column (s).
        channels
            The channels to use (default: every known input channel present for that kind).
        model_channels
            A vehicle's model channels (name -> unit, :meth:`Vehicle.model_channels` order):
            every one must be a column and is kept. With them, a surface replay needs only
            ``throttle`` of :data:`REQUIRED_SURFACE_CHANNELS` if the vehicle has no F-16
            surfaces among its model's inputs (the caller passes ``channels``).

        Raises
        ------
        InputError
            No or bad time column (missing, not numeric, NaN, not strictly increasing, fewer than
            two rows), missing channels, non-numeric or NaN values.
        """
        if time_column not in frame.columns:
            raise InputError(f"{source}: no {time_column!r} column (s)")
        if len(frame) < 2:
            raise InputError(f"{source}: needs at least two rows, has {len(frame)}")
        time = _numeric_column(frame, time_column, source)
        bad = np.flatnonzero(~np.isfinite(time))
        if bad.size:
            raise InputError(f"{source}: {time_column} is not finite at row {int(bad[0])}")
        steps = np.diff(time)
        bad = np.flatnonzero(steps <= 0.0)
        if bad.size:
            i = int(bad[0]) + 1
            raise InputError(
                f"{source}: {time_column} is not strictly increasing at row {i} "
                f"({time[i]:g} s after {time[i - 1]:g} s)"
            )
        present = [c for c in frame.columns if c in sim_layout.INPUT_CHANNELS]
        if kind is None:
            kind = "surfaces" if all(c in present for c in REQUIRED_SURFACE_CHANNELS) else "pilot"
        if kind not in ("pilot", "surfaces"):
            raise InputError(f"{source}: kind must be 'pilot' or 'surfaces', got {kind!r}")
        if channels is None:
            if kind == "surfaces":
                wanted = [c for c in present if c in sim_layout.SURFACE_CHANNELS or c == "throttle"]
            else:
                wanted = [c for c in present if c in sim_layout.PILOT_CHANNELS]
        else:
            wanted = [_check_channel(c) for c in channels]
        own = list(model_channels or {})
        if kind == "surfaces":
            required = REQUIRED_SURFACE_CHANNELS if not own else ()
            missing = [c for c in required if c not in frame.columns]
            if missing:
                raise InputError(
                    f"{source}: a surface replay needs channels {list(REQUIRED_SURFACE_CHANNELS)}; "
                    f"missing {missing}"
                )
            pilot_like = [c for c in wanted if c in sim_layout.PILOT_CHANNELS and c != "throttle"]
            if pilot_like:
                raise InputError(
                    f"{source}: pilot channel {pilot_like[0]!r} in a surface replay (the FCS is "
                    "bypassed); drop it or use kind='pilot'"
                )
        else:
            if not wanted and not own:
                raise InputError(
                    f"{source}: no pilot input channel; expected one of "
                    f"{', '.join(sim_layout.PILOT_CHANNELS)} (or kind='surfaces' with "
                    f"{', '.join(REQUIRED_SURFACE_CHANNELS)})"
                )
            surface_like = [c for c in wanted if c in sim_layout.SURFACE_CHANNELS]
            if surface_like:
                raise InputError(
                    f"{source}: surface channel {surface_like[0]!r} in a pilot-input replay; "
                    "recorded surfaces replay with kind='surfaces'"
                )
        missing = [c for c in [*wanted, *own] if c not in frame.columns]
        if missing:
            raise InputError(f"{source}: missing channels {missing}")
        values: dict[str, NDArray[np.float64]] = {}
        for name in [*wanted, *(c for c in own if c not in wanted)]:
            column = _numeric_column(frame, name, source)
            bad = np.flatnonzero(~np.isfinite(column))
            if bad.size:
                i = int(bad[0])
                raise InputError(
                    f"{source}: channel {name!r} is NaN or infinite at row {i} (t = {time[i]:g} s)"
                )
            values[name] = column
        if "throttle" in values:
            outside = np.flatnonzero((values["throttle"] < 0.0) | (values["throttle"] > 1.0))
            if outside.size:
                i = int(outside[0])
                raise InputError(
                    f"{source}: throttle {values['throttle'][i]:g} at row {i} is outside 0..1"
                )
        units = _input_units(v for v in values if v not in own)
        units |= {name: (model_channels or {})[name] for name in own}
        return cls(
            channels={TIME: time - time[0]} | values,
            units=units,
            kind=kind,
            source=source,
            model_channels=dict(model_channels) if model_channels else None,
        )

    @classmethod
    def from_file(
        cls,
        path: str | os.PathLike[str],
        kind: str | None = None,
        time_column: str = TIME,
        channels: Sequence[str] | None = None,
    ) -> RecordedInput:
        """Read a CSV (``#`` lines are comments) or Parquet file (see :meth:`from_frame`)."""
        frame = read_table(path, InputError, "input file")
        return cls.from_frame(
            frame, kind=kind, source=str(path), time_column=time_column, channels=channels
        )

    def table(self, time: NDArray[np.float64], kind: str | None = None) -> InputTable:
        """Values at ``time`` (s, from 0) by linear interpolation; mode set (absolute values)."""
        if time[-1] > self.duration * (1.0 + 1e-12) + 1e-12:
            raise InputError(
                f"{self.source}: covers 0..{self.duration:g} s but the run needs up to "
                f"{time[-1]:g} s (shorten the run)"
            )
        columns = {name: np.interp(time, self.time, self.channels[name]) for name in self.inputs}
        return InputTable.of(
            time, columns, sim_layout.INPUT_MODE_SET, self.kind, self.model_channels
        )


def _numeric_column(frame: pd.DataFrame, name: str, source: str) -> NDArray[np.float64]:
    column = frame[name]
    if isinstance(column, pd.DataFrame):
        raise InputError(f"{source}: column {name!r} appears more than once")
    return numeric_values(column.to_numpy(), name, source, InputError)


InputSource = (
    ScriptedInput | RecordedInput | Signal | Iterable[Signal] | pd.DataFrame | str | os.PathLike
)


def as_input_source(inputs: InputSource | None) -> ScriptedInput | RecordedInput | None:
    """Normalise what a caller passes as inputs (None, signals, a record, a DataFrame, a path)."""
    if inputs is None or isinstance(inputs, ScriptedInput | RecordedInput):
        return inputs
    if isinstance(inputs, Signal):
        return ScriptedInput(inputs)
    if isinstance(inputs, pd.DataFrame):
        return RecordedInput.from_frame(inputs)
    if isinstance(inputs, str | os.PathLike):
        return RecordedInput.from_file(inputs)
    if isinstance(inputs, Iterable):
        return ScriptedInput(*inputs)
    raise InputError(f"cannot use {type(inputs).__name__} as simulation inputs")


def sample_times(n_steps: int, dt: float) -> NDArray[np.float64]:
    """The simulation clock ``k dt``, k = 0..n_steps (multiplied, as the compiled step does)."""
    return np.arange(n_steps + 1, dtype=np.float64) * dt
