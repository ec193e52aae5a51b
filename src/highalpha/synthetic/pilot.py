"""A scripted test pilot: closed-loop stick, pedals and throttle through the FCS, nozzle inputs.

Why a pilot model
-----------------
High-alpha flight-test points (a stabilised 35 deg alpha with a sideslip sweep, an alpha sweep to
60 deg and beyond) are flown to *targets*: the pilot holds alpha, sideslip and bank on schedules.
Open-loop stick inputs cannot do that (the lead's iterative open-loop scheme departed at high
alpha): the F-16 is statically unstable in pitch there and its rolling moments are non-linear in
sideslip, so the inputs must react to the aircraft. This module flies the simulation with real
feedback, the way a test pilot does, at a pilot rate of about 20 Hz.

How it runs
-----------
The compiled simulation (:func:`highalpha.sim.runner.run_kernel`) is run in short segments of
one pilot period; between segments the pilot looks at the aircraft and sets the next inputs.
:class:`SegmentRunner` continues each segment *exactly* from where the previous one stopped
(bit-identical to one long run with the same inputs; a test holds this): the kernel's
``final_fcs_state`` is the FCS state entering its step at the segment's last instant, which the
next segment takes again as its first.

The pilot's loops (every pilot period ``T``; angles deg, rates deg/s)
--------------------------------------------------------------------
Pitch (stick force through the g-command CAS). The pilot wants the CAS error to be zero at the
target alpha. His mental model of the aircraft is the *reference* database (the ``f16`` model,
not the truth being flown), reduced to a normal-force curve ``CN_m(alpha)`` at zero sideslip,
stabilator and rates::

    nz_ff  = qbar S (CN_m(alpha_t) + dCN_trim) / W        load factor at the target alpha
    G      = qbar S CN_m'(alpha) / W + s_lim [alpha > a_lim]   g per deg the CAS sees
    g_want = nz_ff - 1 + L(alpha_t) + G (kp e + ki int(e) + kd (alpha_t' - alpha'))
    F_pitch = stick^-1(g_want - g_trim)

with ``e = alpha_t - alpha``, ``L`` the FCS alpha-limiter term and ``dCN_trim`` the pilot's
calibration of his curve on the trimmed start (it leaves out stabilator, flap and thrust effects,
and whatever the truth differs by). With the MATV-like FCS of
:func:`matv_fcs` the limiter is an alpha command above ``a_lim`` (the stick sets alpha where the
normal force no longer grows with alpha), so ``G`` never vanishes. ``G`` is floored at
``min_g_per_deg``.

Roll (stick force through the roll-rate CAS): the bank-rate demand of the bank loop (below) as a
body roll rate, limited to ``max_roll_rate_deg_s``; ``F_roll = roll^-1(p_want - p_trim)``.
Optionally the pilot closes his own roll-rate loop around the CAS (``kp_roll_rate``,
``ki_roll_rate_per_s``)::

    p_trim_want = p_want + kir int(p_want - p)          (he holds what stops the roll)
    F_roll      = roll^-1(p_trim_want + kpr (p_want - p) - p_trim)

The CAS is proportional (``da = -K (p_cmd - p)``, K = 0.2 deg per deg/s at low qbar), so a steady
rolling moment, e.g. a large sideslip's at high alpha, needs a steady rate error of ``da / K``:
the integral holds it (it stops winding while stick or aileron is at its limit), the
proportional part damps a roll-off faster than the CAS alone.

Yaw (pedal force; the pilot rudder of the yaw SAS): ``dr_want = kb e_b + kbi int(e_b) - kbd
beta'`` with ``e_b = beta_t - beta`` (positive rudder yaws the nose left, raising beta);
``F_pedal = pedal^-1(dr_want)``.

High-alpha lateral technique (``beta_with_nozzle``, ``rudder_roll_deg_per_deg_s``): at 35 deg
alpha and beyond the rudder has little yaw power and the F-16 is directionally unstable, so the
sideslip loop asks for a yawing-moment coefficient ``Cn_want = kn e_b + kni int(e_b) - knd beta'``
and flies it with the pilot's nozzle-yaw command, ``dy = asin(Cn_want qbar S b / (T l))``
(``l``: nozzle aft of the c.g.); the pedals then help the roll (the rudder's side force acts
above the c.g.: ``dr = k_rr (p_trim_want - p)``, the feet following the hand's roll trim), with
the FCS's aileron-rudder interconnect off.
Bank: ``phi_t' = k_phi (phi_t - phi) + ki int(...)``, turned into a body roll rate with the Euler
kinematics ``p = phi' - tan(theta) (q sin phi + r cos phi)``.

Throttle: the schedule (or the trim throttle). Nozzle: the MATV-like FCS slaves the nozzle to
the stabilator and rudder commands (the pilot's stick and pedal loops drive it); the pilot's own
nozzle-command channels carry open-loop inputs (e.g. nozzle doublets) from the targets.

Every loop output, and every open-loop test input (doublets, pulses: :mod:`highalpha.sim.inputs`
signals, added to the loop outputs), goes through a "neuromuscular" lag of ``lag_s`` (two
first-order sections of ``lag_s / 2``, critically damped) evaluated at the simulation rate: the
recorded stick, pedal, throttle and nozzle commands are continuous and start to move with zero
rate, as a pilot's do (a pilot-flown doublet is not a perfect step). That matters for the
extraction: a step input makes the angular accelerations kink, and a 5-point derivative is off
by about ``0.45 h`` times the jump in their rate at a kink.
During a *hands-off* window an axis' loop output is frozen (integrator held), as a pilot holds
the stick still while a doublet is flown. Integrators stop winding while their control saturates.

Inverse gradients (``stick^-1``...) are built from the FCS's own compiled gradient functions
with the vehicle's parameters, so a changed gradient is followed automatically.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, replace
from functools import lru_cache
from typing import Any

import numba
import numpy as np
import pandas as pd
from numpy.typing import NDArray

from highalpha.aero import load_model
from highalpha.fcs import F16FcsParameters
from highalpha.fcs import layout as fcs_layout
from highalpha.fcs.f16_control_laws import (
    pedal_force_to_rudder_deg,
    roll_force_to_rate_deg_s,
    roll_gain,
    stick_force_to_g,
)
from highalpha.sim import layout as sim_layout
from highalpha.sim.history import History
from highalpha.sim.inputs import InputTable, Signal
from highalpha.sim.runner import InitialCondition, run_kernel
from highalpha.sim.trim import TrimResult
from highalpha.sim.vehicle import Vehicle

__all__ = [
    "PILOT_CHANNELS",
    "FlownManoeuvre",
    "PilotError",
    "PilotGains",
    "PilotTargets",
    "Schedule",
    "SegmentRunner",
    "TestPilot",
    "fly",
    "matv_fcs",
]

#: Pilot-input channels the test pilot drives (units: :data:`highalpha.sim.layout.INPUT_CHANNELS`).
PILOT_CHANNELS = (
    "pitch_force",
    "roll_force",
    "pedal_force",
    "throttle",
    "nozzle_pitch_command",
    "nozzle_yaw_command",
)
_AXES = ("pitch", "roll", "yaw", "throttle")
_CH = sim_layout.CHANNEL_INDEX
_G0 = 32.174049  # ft/s^2, standard gravity (load factors)


class PilotError(ValueError):
    """A pilot, target or schedule is set up wrongly; the message names the problem."""


# --------------------------------------------------------------------------- schedules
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

    def __call__(self, time: float | NDArray[np.float64]) -> Any:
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

    def shifted(self, offset: float) -> Schedule:
        """The schedule with ``offset`` added to every value."""
        return Schedule(self.times, tuple(v + offset for v in self.values))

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
            if axis not in _AXES:
                raise PilotError(f"hands-off axis {axis!r}: use one of {', '.join(_AXES)}")
            spans = tuple((float(a), float(b)) for a, b in spans)
            if any(b < a for a, b in spans):
                raise PilotError(f"hands-off window of {axis} ends before it starts: {spans}")
            windows[axis] = spans
        object.__setattr__(self, "open_loop", tuple(self.open_loop))
        object.__setattr__(self, "hands_off", windows)

    def is_hands_off(self, axis: str, time: float) -> bool:
        """True inside a hands-off window of ``axis``."""
        return any(a <= time < b for a, b in self.hands_off.get(axis, ()))

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON form (open-loop inputs as their repr)."""
        out: dict[str, Any] = {}
        for name in ("alpha", "beta", "bank", "throttle"):
            schedule = getattr(self, name)
            out[name] = None if schedule is None else schedule.to_dict()
        out["open_loop"] = [repr(s) for s in self.open_loop]
        out["hands_off"] = {k: [list(w) for w in v] for k, v in self.hands_off.items()}
        return out


@dataclass(frozen=True)
class PilotGains:
    """Gains and limits of the test pilot (units in the names; see the module docstring).

    The defaults fly every manoeuvre of :mod:`highalpha.synthetic.manoeuvres`; they were tuned on
    the ``f16`` model with the MATV-like FCS and hold with the truth databases of the examples.
    """

    rate_hz: float = 20.0
    lag_s: float = 0.1
    # pitch
    kp_alpha: float = 1.0
    ki_alpha_per_s: float = 0.5
    kd_alpha_s: float = 0.3
    min_g_per_deg: float = 0.02
    integrator_limit_deg: float = 15.0
    # roll
    k_bank_per_s: float = 1.5
    ki_bank_per_s2: float = 0.2
    max_roll_rate_deg_s: float = 150.0
    bank_integrator_limit_deg_s: float = 60.0
    #: integral of the roll-rate error (wanted minus measured body p) added to the roll-rate
    #: demand, per s: the pilot keeps moving the stick until the aircraft rolls as he wants, so
    #: a steady rolling moment (a sideslip's) is trimmed out whatever the roll CAS's gain; 0: off
    ki_roll_rate_per_s: float = 0.0
    roll_rate_integrator_limit_deg_s: float = 150.0
    #: extra roll-rate demand per deg/s of roll-rate error (the pilot's own roll damping on top
    #: of the CAS's, against a fast roll-off); 0: off
    kp_roll_rate: float = 0.0
    #: pilot rudder (deg) per deg/s of roll-rate error, used as a roll control at high alpha
    #: (negative rudder rolls left there, as its side force acts above the c.g.); 0: feet for yaw
    rudder_roll_deg_per_deg_s: float = 0.0
    # yaw
    #: the sideslip loop drives the pilot's nozzle-yaw command instead of the pedals; it then
    #: asks for a yawing-moment coefficient (gains below) and converts it with the thrust and qbar
    beta_with_nozzle: bool = False
    nozzle_cn_per_deg: float = 0.02
    nozzle_cn_per_deg_s: float = 0.01
    nozzle_cn_s_per_deg: float = 0.012
    k_beta_deg_per_deg: float = 2.0
    ki_beta_deg_per_deg_s: float = 1.5
    kd_beta_deg_s_per_deg: float = 0.5
    beta_integrator_limit_deg: float = 30.0
    # stick and pedal travel (lb)
    max_pull_lb: float = 146.0
    max_push_lb: float = 80.0
    max_roll_force_lb: float = 75.0
    max_pedal_lb: float = 450.0

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if isinstance(value, bool):
                continue
            if not (isinstance(value, int | float) and math.isfinite(value)):
                raise PilotError(f"pilot gain {name} must be a finite number, got {value!r}")
        for name in ("rate_hz", "max_pull_lb", "max_push_lb", "max_roll_force_lb", "max_pedal_lb"):
            if getattr(self, name) <= 0:
                raise PilotError(f"pilot gain {name} must be positive")
        if self.lag_s < 0:
            raise PilotError("pilot gain lag_s must be >= 0")

    def to_dict(self) -> dict[str, float]:
        """Plain-JSON form."""
        return asdict(self)


# --------------------------------------------------------------------------- the FCS
def matv_fcs(
    alpha_command_above_deg: float = 20.0,
    full_stick_alpha_deg: float = 75.0,
    thrust_vectoring: bool = True,
    nozzle_per_stabilator: float = 1.0,
    nozzle_per_rudder: float = 0.6,
    aileron_rudder_interconnect: bool = True,
    aileron_limit_deg: float | None = None,
    base: F16FcsParameters | None = None,
) -> F16FcsParameters:
    """MATV-like F-16 FCS: the TP-1538 laws with the high-alpha limits opened and vectoring on.

    Not the MATV control law (not public in detail). Starting from
    :meth:`F16FcsParameters.with_opened_limits` (spin prevention and rudder fade off, alpha
    feedback unsaturated), the alpha limiter is made an *alpha command* above
    ``alpha_command_above_deg``: one slope ``8 g / (full_stick_alpha - alpha_command_above)``, so
    that full aft stick (+8 g) holds ``full_stick_alpha_deg`` in 1-g flight. That is what lets a
    pilot hold alpha where the normal force no longer grows with alpha (35..60 deg), where a pure
    g command has no handle on alpha. With ``thrust_vectoring`` the nozzle follows the stabilator
    and rudder commands (``tv_pitch_per_dh``, ``tv_yaw_per_dr``; deg per deg, 17 deg radial limit),
    the pitch and yaw authority of the post-stall regime. Without
    ``aileron_rudder_interconnect`` the ARI is off (for a pilot who uses the rudder as a roll
    control at high alpha and yaws with the nozzle). ``aileron_limit_deg`` replaces the aileron
    command limit (TP-1538: 21.5 deg); the TP-1538 aileron data stop at 20 deg (the model holds
    the 20-deg value beyond), so a manoeuvre that flies at full aileron uses 20 to stay where the
    data are.
    """
    if not full_stick_alpha_deg > alpha_command_above_deg:
        raise PilotError("full_stick_alpha_deg must be above alpha_command_above_deg")
    if aileron_limit_deg is not None and not 0.0 < aileron_limit_deg <= 21.5:
        raise PilotError(f"aileron_limit_deg must be in (0, 21.5], got {aileron_limit_deg!r}")
    base = base or F16FcsParameters()
    opened = base.with_opened_limits(alpha_limit_deg=90.0, spin_prevention=False, rudder_fade=False)
    slope = opened.g_command_max / (full_stick_alpha_deg - alpha_command_above_deg)
    return replace(
        opened,
        limiter_alpha1_deg=alpha_command_above_deg,
        limiter_alpha2_deg=alpha_command_above_deg,
        limiter_slope1_g_per_deg=slope,
        limiter_slope2_g_per_deg=slope,
        # The forward-path integrator must be able to cancel the alpha feedback (0.5 deg of
        # stabilator per deg alpha) at post-stall alpha: its TP-1538 limit of 25 deg would stop
        # the alpha command near 60 deg.
        pitch_integrator_limit_deg=max(opened.pitch_integrator_limit_deg, 60.0),
        tv_pitch_per_dh=nozzle_per_stabilator if thrust_vectoring else 0.0,
        tv_yaw_per_dr=nozzle_per_rudder if thrust_vectoring else 0.0,
        ari_max=opened.ari_max if aileron_rudder_interconnect else 0.0,
        da_command_max_deg=(
            opened.da_command_max_deg if aileron_limit_deg is None else float(aileron_limit_deg)
        ),
    )


# --------------------------------------------------------------------------- exact segments
@contextmanager
def single_thread() -> Iterator[None]:
    """Run numba's parallel kernels on the calling thread only (restored on exit).

    A piloted run makes thousands of one-vehicle kernel calls of a few steps; with the parallel
    thread pool each call waits for worker threads, which on a loaded machine costs milliseconds
    (measured: 3 ms instead of 0.15 ms per call on two shared cores).
    """

    previous = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(previous)


class SegmentRunner:
    """Run the compiled simulation in segments, continued exactly, keeping every record row.

    Parameters
    ----------
    vehicle
        The vehicle (FCS on).
    start
        Initial condition with an FCS state for sample time ``dt``.
    dt
        Simulation step, s.
    channels
        Input channels of every segment's table (absolute values, replacing the base inputs).
    keep_components
        Keep the aerodynamic components of every row.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        start: InitialCondition,
        dt: float,
        channels: Sequence[str] = PILOT_CHANNELS,
        keep_components: bool = True,
    ) -> None:
        if start.fcs_state is None:
            raise PilotError("a piloted run needs a start with an FCS state (a trim)")
        self.vehicle = vehicle
        self.dt = float(dt)
        self.channels = tuple(channels)
        self.keep_components = keep_components
        self.base = start
        self.state = start.state.copy()
        self.fcs_state = np.asarray(start.fcs_state, dtype=float).copy()
        self.step = 0
        self.failed_at: float | None = None
        self._records: list[NDArray[np.float64]] = []
        self._components: list[NDArray[np.float64]] = []
        first = run_kernel(
            [vehicle], [self._start()], [InputTable.empty(np.zeros(1))], dt=self.dt, n_steps=0,
            keep_components=False,
        )  # fmt: skip
        #: The record row at the current instant (states and derived channels; the pilot inputs
        #: and commands in it are not yet those of the next segment).
        self.current = first.records[0, 0].copy()

    def _start(self) -> InitialCondition:
        return InitialCondition(
            self.state, self.base.pilot, self.base.surfaces, self.fcs_state, self.dt
        )

    @property
    def time(self) -> float:
        """Simulation time reached, s."""
        return self.step * self.dt

    def advance(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """Fly ``m = len(values)`` steps; row ``j`` of ``values`` is held over step ``j``.

        Returns the ``m`` record rows of the segment (times ``step..step+m-1``).
        """
        values = np.ascontiguousarray(values, dtype=float)
        m = values.shape[0]
        if m < 1 or values.shape[1] != len(self.channels):
            raise PilotError(f"segment needs (m >= 1, {len(self.channels)}) input values")
        start = self._start()
        # Row m only feeds the FCS step at the segment's end; the next segment repeats that step
        # with its own inputs (the final FCS state is the one entering it).
        rows = np.vstack([values, values[-1:]])
        table = InputTable.of(
            (self.step + np.arange(m + 1)) * self.dt,
            dict(zip(self.channels, rows.T, strict=True)),
            sim_layout.INPUT_MODE_SET,
        )
        run = run_kernel(
            [self.vehicle], [start], [table], dt=self.dt, n_steps=m,
            keep_components=self.keep_components,
        )  # fmt: skip
        rows = run.records[0, :m].copy()
        rows[:, sim_layout.R_TIME] = (self.step + np.arange(m)) * self.dt
        self._records.append(rows)
        if self.keep_components:
            self._components.append(run.components[0, :m].copy())
        if run.status[0] >= 0 and self.failed_at is None:
            self.failed_at = (self.step + int(run.status[0])) * self.dt
        self.state = run.final_state[0].copy()
        self.fcs_state = run.final_fcs_state[0].copy()
        self.step += m
        self.current = run.records[0, m].copy()
        self.current[sim_layout.R_TIME] = self.step * self.dt
        return rows

    def history(self, metadata: Mapping[str, Any] | None = None) -> History:
        """Every row flown so far plus the current instant, as a :class:`History`."""
        last = self.current[None, :].copy()
        records = np.vstack([*self._records, last]) if self._records else last
        names = self.vehicle.channel_names()
        frame = pd.DataFrame(records, columns=names[: records.shape[1]])
        if self.keep_components and self._components:
            components = np.vstack([*self._components, self._components[-1][-1:] * np.nan])
            # The current instant's components: evaluate them with a zero-step run.
            end = run_kernel(
                [self.vehicle], [self._start()], [InputTable.empty(np.zeros(1))], dt=self.dt,
                n_steps=0, keep_components=True,
            )  # fmt: skip
            components[-1] = end.components[0, 0]
            frame = pd.concat(
                [frame, pd.DataFrame(components, columns=list(self.vehicle.component_keys))],
                axis=1,
            )
        units = self.vehicle.channel_units()
        return History.from_frame(
            frame,
            {c: units.get(c, "") for c in frame.columns},
            dict(metadata or {}),
            self.vehicle.state_names(),
        )


# --------------------------------------------------------------------------- inverse gradients
class _InverseGradient:
    """Force (lb) that gives a wanted output of an FCS gradient function (odd, monotonic).

    Inside the breakout the FCS output is zero whatever the force; the inverse ramps the force
    linearly from zero to just past the breakout over the smallest outputs, so that the pilot's
    force is continuous in what he wants (a small correction moves the stick through the
    breakout instead of jumping across it).
    """

    def __init__(self, function: Callable, params: NDArray, breakout: float, maximum: float):
        forces = np.linspace(breakout, maximum, 801)[1:]
        outputs = np.array([function(params, f) for f in forces])
        negative = np.array([-function(params, -f) for f in forces])
        self.sign = 1.0 if outputs[-1] > 0 else -1.0
        self.forces = np.concatenate([[0.0], forces])
        self.positive = np.concatenate([[0.0], outputs * self.sign])  # increasing
        self.negative = np.concatenate([[0.0], negative * self.sign])

    def __call__(self, wanted: float) -> float:
        wanted *= self.sign
        if wanted >= 0.0:
            return float(np.interp(wanted, self.positive, self.forces))
        return -float(np.interp(-wanted, self.negative, self.forces))


@lru_cache(maxsize=4)
def _normal_force_curve(model_name: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The pilot's mental model: CN(alpha) of a reference database at zero sideslip and dh."""

    model = load_model(model_name)
    alpha = np.arange(-20.0, 90.01, 1.0)
    lef = np.clip(1.38 * alpha + 1.45 - 9.05 * 0.03, 0.0, 25.0)
    inputs = {"alpha": alpha, "beta": 0.0, "dh": 0.0, "dlef": lef, "V": 300.0}
    inputs = {k: v for k, v in inputs.items() if k in model.inputs}
    result = model.evaluate(keep="totals", **inputs)
    return alpha, -np.asarray(result.total["CZ"], float)


# --------------------------------------------------------------------------- the pilot
@dataclass
class _LoopState:
    integral: float = 0.0
    frozen: float | None = None


class TestPilot:
    """The scripted test pilot of the module docstring, for one vehicle and one flight.

    Parameters
    ----------
    vehicle
        The vehicle flown (its FCS gradients and limiter are read).
    gains
        :class:`PilotGains`.
    reference_model
        Database name or folder of the pilot's mental model (default the ``f16`` model).
    """

    __test__ = False  # not a pytest class

    def __init__(
        self,
        vehicle: Vehicle,
        gains: PilotGains | None = None,
        reference_model: str = "f16",
    ) -> None:
        self.vehicle = vehicle
        self.gains = gains or PilotGains()
        params = vehicle.fcs_vector(1.0 / 100.0)
        self.params = params
        g = self.gains
        self.stick = _InverseGradient(
            stick_force_to_g, params, params[fcs_layout.P_STICK_BREAKOUT_LB], 400.0
        )
        self.roll_stick = _InverseGradient(
            roll_force_to_rate_deg_s, params, params[fcs_layout.P_ROLL_FORCE0_LB], 200.0
        )
        self.pedals = _InverseGradient(
            pedal_force_to_rudder_deg,
            params,
            params[fcs_layout.P_PEDAL_BREAKOUT_LB],
            g.max_pedal_lb,
        )
        self.curve_alpha, self.curve_cn = _normal_force_curve(reference_model)
        self.curve_slope = np.gradient(self.curve_cn, self.curve_alpha)
        aircraft = vehicle.aircraft
        self.area = aircraft.geometry.wing_area
        self.span = aircraft.geometry.span
        self.nozzle_arm = float(
            vehicle.cg_position_ft()[0] - aircraft.nozzle.position_ft[0]
        )  # ft, nozzle aft of the c.g.
        self.weight = aircraft.mass.weight
        self.limiter_alpha = float(params[fcs_layout.P_LIMITER_ALPHA1])
        self.limiter_slope = float(params[fcs_layout.P_LIMITER_SLOPE2])
        self.loops = {axis: _LoopState() for axis in (*_AXES, "roll_rate")}

    def nozzle_yaw_for(self, moment: float, row: NDArray[np.float64]) -> float:
        """Nozzle yaw (deg) that gives a nose-left yawing-moment coefficient ``moment``.

        ``N = -T sin(dy) l / (qbar S b)`` with ``l`` the nozzle's distance aft of the c.g.
        """
        thrust = max(row[_CH["thrust"]], 1.0)
        qbar = row[_CH["qbar"]]
        ratio = moment * qbar * self.area * self.span / (thrust * self.nozzle_arm)
        return math.degrees(math.asin(min(max(ratio, -1.0), 1.0)))

    def limiter_g(self, alpha: float) -> float:
        """The FCS alpha-limiter term at ``alpha`` (g), as the pilot anticipates it."""
        p = self.params
        a1, a2 = p[fcs_layout.P_LIMITER_ALPHA1], p[fcs_layout.P_LIMITER_ALPHA2]
        s1, s2 = p[fcs_layout.P_LIMITER_SLOPE1], p[fcs_layout.P_LIMITER_SLOPE2]
        return s1 * max(0.0, alpha - a1) + (s2 - s1) * max(0.0, alpha - a2)

    def commands(
        self,
        time: float,
        row: NDArray[np.float64],
        targets: PilotTargets,
        trim: Mapping[str, float],
        previous: Mapping[str, float],
    ) -> dict[str, float]:
        """The loop outputs (forces lb, throttle) for the next pilot period.

        ``row`` is the simulation record at ``time``; ``trim`` holds the FCS trim offsets
        (``g``, ``roll_rate``), the trim throttle and ``cn_offset``, the normal-force calibration
        of the mental model at the trim; ``previous`` the last outputs.
        """
        g = self.gains
        period = 1.0 / g.rate_hz
        out = dict(previous)
        alpha = row[_CH["alpha"]]
        qbar = row[_CH["qbar"]]
        # ---- pitch
        if targets.alpha is not None:
            loop = self.loops["pitch"]
            if targets.is_hands_off("pitch", time):
                loop.frozen = previous["pitch_force"] if loop.frozen is None else loop.frozen
                out["pitch_force"] = loop.frozen
            else:
                loop.frozen = None
                target = float(targets.alpha(time))
                error = target - alpha
                cn = float(np.interp(target, self.curve_alpha, self.curve_cn)) + trim["cn_offset"]
                slope = max(float(np.interp(alpha, self.curve_alpha, self.curve_slope)), 0.0)
                nz_ff = qbar * self.area * cn / self.weight
                sensitivity = qbar * self.area * slope / self.weight
                if alpha > self.limiter_alpha:
                    sensitivity += self.limiter_slope
                sensitivity = max(sensitivity, g.min_g_per_deg)
                rate_error = targets.alpha.slope(time) - row[_CH["alpha_dot"]]
                correction = (
                    g.kp_alpha * error + g.ki_alpha_per_s * loop.integral
                    + g.kd_alpha_s * rate_error
                )  # fmt: skip
                wanted = nz_ff - 1.0 + self.limiter_g(target) + sensitivity * correction
                force = self.stick(wanted - trim["g"])
                clipped = min(max(force, -g.max_push_lb), g.max_pull_lb)
                # integrate unless the stick is against its stop in the direction of the error
                if clipped == force or (force > clipped) != (error > 0):
                    loop.integral += error * period
                    limit = g.integrator_limit_deg / max(g.ki_alpha_per_s, 1e-9)
                    loop.integral = min(max(loop.integral, -limit), limit)
                out["pitch_force"] = clipped
        # ---- roll
        roll_rudder = 0.0
        if targets.bank is not None:
            loop = self.loops["roll"]
            if targets.is_hands_off("roll", time):
                loop.frozen = previous["roll_force"] if loop.frozen is None else loop.frozen
                out["roll_force"] = loop.frozen
            else:
                loop.frozen = None
                error = float(targets.bank(time)) - row[_CH["phi"]]
                error = (error + 180.0) % 360.0 - 180.0
                bank_rate = g.k_bank_per_s * error + targets.bank.slope(time)
                if g.ki_bank_per_s2 > 0:
                    loop.integral += error * period
                    limit = g.bank_integrator_limit_deg_s / g.ki_bank_per_s2
                    loop.integral = min(max(loop.integral, -limit), limit)
                    bank_rate += g.ki_bank_per_s2 * loop.integral
                # body roll rate for that bank rate: phi' = p + tan(theta) (q sin phi + r cos phi)
                phi = math.radians(row[_CH["phi"]])
                theta = math.radians(min(max(row[_CH["theta"]], -70.0), 70.0))
                coupling = math.tan(theta) * (
                    row[_CH["q"]] * math.sin(phi) + row[_CH["r"]] * math.cos(phi)
                )
                rate = bank_rate - math.degrees(coupling)
                rate = min(max(rate, -g.max_roll_rate_deg_s), g.max_roll_rate_deg_s)
                rate_error = rate - math.degrees(row[_CH["p"]])
                # roll trim: the integral of the rate error (the stick held against a steady
                # rolling moment), then the pilot's own roll damping on top
                trim_demand = rate
                if g.ki_roll_rate_per_s > 0:
                    trim_demand += g.ki_roll_rate_per_s * self.loops["roll_rate"].integral
                demand = trim_demand + g.kp_roll_rate * rate_error
                force = self.roll_stick(demand - trim["roll_rate"])
                # the aileron the roll CAS makes of that demand (deg, + left roll)
                aileron = -float(roll_gain(self.params, qbar)) * (
                    demand - math.degrees(row[_CH["p"]])
                )
                saturated = (
                    abs(force) >= g.max_roll_force_lb
                    or abs(aileron) >= self.params[fcs_layout.P_DA_CMD_MAX]
                )
                if g.ki_roll_rate_per_s > 0 and (
                    not saturated or (aileron > 0) == (rate_error > 0)
                ):  # wind only while stick and aileron have travel left, or unwinding
                    rate_loop = self.loops["roll_rate"]
                    rate_loop.integral += rate_error * period
                    limit = g.roll_rate_integrator_limit_deg_s / g.ki_roll_rate_per_s
                    rate_loop.integral = min(max(rate_loop.integral, -limit), limit)
                out["roll_force"] = min(max(force, -g.max_roll_force_lb), g.max_roll_force_lb)
                if g.rudder_roll_deg_per_deg_s:
                    # the feet follow the hand's roll trim (not its quick damping inputs, which
                    # through the rudder's yaw would excite the Dutch roll)
                    roll_rudder += g.rudder_roll_deg_per_deg_s * (
                        trim_demand - math.degrees(row[_CH["p"]])
                    )
        # ---- yaw
        rudder = roll_rudder
        if targets.beta is not None:
            loop = self.loops["yaw"]
            channel = "nozzle_yaw_command" if g.beta_with_nozzle else "pedal_force"
            limit_deg = (
                self.params[fcs_layout.P_NOZZLE_RADIAL_MAX]
                if g.beta_with_nozzle
                else self.params[fcs_layout.P_DR_PILOT_MAX]
            )
            if targets.is_hands_off("yaw", time):
                if g.beta_with_nozzle:
                    loop.frozen = previous[channel] if loop.frozen is None else loop.frozen
                    out[channel] = loop.frozen
            else:
                loop.frozen = None
                error = float(targets.beta(time)) - row[_CH["beta"]]
                beta_rate = row[_CH["beta_dot"]]
                # positive rudder and positive nozzle yaw both yaw the nose left (beta up)
                if g.beta_with_nozzle:
                    moment = (
                        g.nozzle_cn_per_deg * error
                        + g.nozzle_cn_per_deg_s * loop.integral
                        - g.nozzle_cn_s_per_deg * beta_rate
                    )
                    demand = self.nozzle_yaw_for(moment, row)
                    integral_gain = g.nozzle_cn_per_deg_s
                else:
                    demand = (
                        g.k_beta_deg_per_deg * error
                        + g.ki_beta_deg_per_deg_s * loop.integral
                        - g.kd_beta_deg_s_per_deg * beta_rate
                    )
                    integral_gain = g.ki_beta_deg_per_deg_s
                if abs(demand) < limit_deg or (demand > 0) != (error > 0):
                    loop.integral += error * period
                    limit = g.beta_integrator_limit_deg / max(integral_gain, 1e-9)
                    if g.beta_with_nozzle:
                        limit = 0.1 / max(integral_gain, 1e-9)  # Cn
                    loop.integral = min(max(loop.integral, -limit), limit)
                if g.beta_with_nozzle:
                    out[channel] = min(max(demand, -limit_deg), limit_deg)
                else:
                    rudder += demand
        # the pedals serve the sideslip loop, the rudder-roll technique, or both; they are held
        # still while any loop they serve is hands-off
        pedal_loops = []
        if targets.beta is not None and not g.beta_with_nozzle:
            pedal_loops.append("yaw")
        if targets.bank is not None and g.rudder_roll_deg_per_deg_s:
            pedal_loops.append("roll")
        if pedal_loops:
            if any(targets.is_hands_off(axis, time) for axis in pedal_loops):
                out["pedal_force"] = previous["pedal_force"]
            else:
                force = self.pedals(rudder)
                out["pedal_force"] = min(max(force, -g.max_pedal_lb), g.max_pedal_lb)
        # ---- throttle
        if targets.throttle is not None and not targets.is_hands_off("throttle", time):
            out["throttle"] = min(max(float(targets.throttle(time)), 0.0), 1.0)
        return out


# --------------------------------------------------------------------------- flying
@dataclass
class FlownManoeuvre:
    """A piloted flight: the full-rate history, the pilot's log and how it went.

    Attributes
    ----------
    history
        Every simulation step (:class:`highalpha.sim.History`, all channels and components).
    pilot_log
        One row per pilot period: time, targets and the loop outputs chosen then.
    targets
        What was flown.
    dt
        Simulation step, s.
    completed
        False if the run became non-finite (``failed_at`` says when).
    """

    history: History
    pilot_log: pd.DataFrame
    targets: PilotTargets
    dt: float
    completed: bool = True
    failed_at: float | None = None

    @property
    def frame(self) -> pd.DataFrame:
        """The history's frame."""
        return self.history.frame

    def inputs(self) -> pd.DataFrame:
        """Pilot inputs and surface positions at every step (for replays: through the FCS with
        ``RecordedInput.from_frame(..., kind="pilot")``, bypassing it with ``kind="surfaces"``).
        """
        frame = self.history.frame
        out = {"time": frame["time"].to_numpy()}
        out |= {name: frame[name].to_numpy() for name in PILOT_CHANNELS}
        out["speed_brake"] = frame["dsb_cmd"].to_numpy()
        out |= {name: frame[name].to_numpy() for name in fcs_layout.ACTUATOR_NAMES}
        return pd.DataFrame(out)


def _schedule_values(
    targets: PilotTargets, times: NDArray[np.float64]
) -> dict[str, NDArray[np.float64]]:
    out = {name: np.zeros_like(times) for name in PILOT_CHANNELS}
    for signal in targets.open_loop:
        out[signal.channel] += signal.values(times)
    return out


def fly(
    vehicle: Vehicle,
    start: TrimResult,
    targets: PilotTargets,
    duration: float,
    *,
    dt: float = 0.01,
    gains: PilotGains | None = None,
    reference_model: str = "f16",
    keep_components: bool = True,
    description: str = "",
) -> FlownManoeuvre:
    """Fly ``targets`` for ``duration`` seconds from a trim with the :class:`TestPilot`.

    Parameters
    ----------
    vehicle
        The aircraft flown (e.g. ``f16(fcs=matv_fcs(), aero=truth)``).
    start
        A trim of that vehicle (the FCS is initialised to hold it).
    targets
        Target schedules, open-loop inputs and hands-off windows (times from the start, s).
    duration
        Length of the flight, s.
    dt
        Simulation step, s; the pilot period is the whole number of steps nearest to
        ``1 / gains.rate_hz``.
    gains
        :class:`PilotGains`.
    reference_model
        The pilot's mental model (normal-force curve), a database name or folder.
    keep_components
        Keep every aerodynamic component in the history.

    Returns
    -------
    FlownManoeuvre
    """
    if not (isinstance(duration, int | float) and math.isfinite(duration) and duration > 0):
        raise PilotError(f"duration must be a positive number of seconds, got {duration!r}")
    if not (math.isfinite(dt) and dt > 0):
        raise PilotError(f"dt must be positive, got {dt!r}")
    gains = gains or PilotGains()
    pilot = TestPilot(vehicle, gains, reference_model)
    initial = start.initial_condition(dt, vehicle)
    with single_thread():
        return _fly(
            vehicle, start, targets, duration, dt, gains, pilot, initial, keep_components,
            reference_model, description,
        )  # fmt: skip


def _fly(
    vehicle: Vehicle,
    start: TrimResult,
    targets: PilotTargets,
    duration: float,
    dt: float,
    gains: PilotGains,
    pilot: TestPilot,
    initial: InitialCondition,
    keep_components: bool,
    reference_model: str,
    description: str,
) -> FlownManoeuvre:
    fcs_state = np.asarray(initial.fcs_state, float)
    runner = SegmentRunner(vehicle, initial, dt, PILOT_CHANNELS, keep_components)
    row = runner.current
    # The pilot calibrates his mental normal-force curve on the trim (where it is off by the
    # stabilator, flap and thrust effects it leaves out, and by whatever the truth differs by).
    cn_trim = row[_CH["nz"]] * pilot.weight / (row[_CH["qbar"]] * pilot.area)
    trim = {
        "g": float(fcs_state[fcs_layout.S_TRIM_PITCH_G]),
        "roll_rate": float(fcs_state[fcs_layout.S_TRIM_ROLL_RATE]),
        "throttle": float(start.throttle),
        "cn_offset": float(
            cn_trim - np.interp(row[_CH["alpha"]], pilot.curve_alpha, pilot.curve_cn)
        ),
    }
    n_total = round(duration / dt)
    per_period = max(1, round(1.0 / (gains.rate_hz * dt)))
    lag = math.exp(-2.0 * dt / gains.lag_s) if gains.lag_s > 0 else 0.0
    # lagged loop outputs (what the pilot's hands and feet do), started at trim
    hands = {name: 0.0 for name in PILOT_CHANNELS} | {"throttle": trim["throttle"]}
    muscle = dict(hands)
    wanted = dict(hands)
    log_rows = []
    nozzle_applied = {"nozzle_pitch_command": [], "nozzle_yaw_command": []}
    while runner.step < n_total and runner.failed_at is None:
        time = runner.time
        row = runner.current
        wanted = pilot.commands(time, row, targets, trim, wanted)
        m = min(per_period, n_total - runner.step)
        times = (runner.step + np.arange(m)) * dt
        extra = _schedule_values(targets, times)
        values = np.empty((m, len(PILOT_CHANNELS)))
        for j in range(m):
            # everything the hands and feet do, loop outputs and test inputs, goes through the
            # lag: two first-order sections of lag_s / 2 (critically damped second order), so
            # that a force starts to move with zero rate, as a limb does
            for c, name in enumerate(PILOT_CHANNELS):
                goal = wanted.get(name, 0.0) + extra[name][j]
                muscle[name] = goal + (muscle[name] - goal) * lag
                hands[name] = muscle[name] + (hands[name] - muscle[name]) * lag
                values[j, c] = hands[name]
        values[:, PILOT_CHANNELS.index("throttle")] = np.clip(
            values[:, PILOT_CHANNELS.index("throttle")], 0.0, 1.0
        )
        for name in nozzle_applied:
            nozzle_applied[name].append(values[:, PILOT_CHANNELS.index(name)])
        log_rows.append(
            {
                "time": time,
                "alpha_target": _value(targets.alpha, time),
                "beta_target": _value(targets.beta, time),
                "bank_target": _value(targets.bank, time),
                "throttle_target": _value(targets.throttle, time),
                **{f"{k}_wanted": v for k, v in wanted.items()},
                "pitch_integral": pilot.loops["pitch"].integral,
                "yaw_integral": pilot.loops["yaw"].integral,
            }
        )
        runner.advance(values)
    metadata = {
        "pilot": {"gains": gains.to_dict(), "reference_model": reference_model},
        "targets": targets.to_dict(),
        "start": start.summary(),
        "dt_s": dt,
        "duration_s": float(duration),
        "description": description,
        "completed": runner.failed_at is None,
        "status": "completed"
        if runner.failed_at is None
        else f"non-finite state at t = {runner.failed_at:g} s",
    }
    history = runner.history(metadata)
    applied_columns = {}
    for name, chunks in nozzle_applied.items():
        applied = np.concatenate(chunks) if chunks else np.zeros(0)
        column = np.zeros(len(history))
        column[: applied.size] = applied
        if applied.size:
            column[applied.size :] = applied[-1]
        applied_columns[name] = column
    history = history.with_channels(applied_columns, dict.fromkeys(applied_columns, "deg"))
    return FlownManoeuvre(
        history=history,
        pilot_log=pd.DataFrame(log_rows),
        targets=targets,
        dt=dt,
        completed=runner.failed_at is None,
        failed_at=runner.failed_at,
    )


def _value(schedule: Schedule | None, time: float) -> float:
    return float("nan") if schedule is None else float(schedule(time))
