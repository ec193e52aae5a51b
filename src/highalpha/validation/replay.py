"""Re-validation by simulation: re-fly each flight's recorded inputs with several models.

Two replays per flight, as in the 1997 report's final figure:

``pilot``
    The recorded pilot inputs (stick, pedal, throttle, nozzle commands) through the FCS.
``surfaces``
    The recorded surface and nozzle positions, the FCS bypassed.

The F-16 is statically unstable at low alpha without its FCS: on the bundled doublets at 11 deg
alpha an open-loop surface replay with the *truth* model itself grows a 1e-7 deg start
difference to 0.09 deg in 20 s and to 19 deg in 30 s (time to double about 0.75 s). A long
open-loop replay therefore measures the instability, not the model. As simulator qualification
allows for unstable aircraft, surface replays are flown in segments (default 5 s), each started
from the flight's state at its start; with the truth model they reproduce the flight exactly.
Pilot replays, stabilised by the FCS, are flown whole from the trim the flight started from,
as the report does. A pilot-stabilised point (a steady sideslip at 35 deg alpha held by the
pilot's own roll loop) departs in such a replay for any remaining model difference, so pilot
replays can also be flown in segments (``pilot_segment_s``), each started from the flight's
states and FCS state at its start, as the flight computer records them; restarting the FCS
steady instead gives transients of up to 8 deg alpha even with the truth model. With the
truth model, these segments reproduce the flight exactly (to the last digit on every bundled
point).

Each replay is compared with the flight with the simulator-qualification tolerances of
:mod:`highalpha.validation.compare`; a replay that diverges to NaN fails with the time it did.

Some replays cannot judge a model at all. :func:`replay_conditioning` flies a replay again with
the model nudged by far less than any fit resolves (:data:`CONDITIONING_NUDGES`) and reports the
nudges that alone move it outside the tolerances. On the bundled campaign the -20 deg sideslip
sweeps at 34 deg alpha (aileron at 90% of full) are such replays: the truth model itself, nudged
by CZ +0.001 or Cl +5e-5, leaves the tolerances there by more than 3 deg/s of roll rate.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from highalpha.aero import AeroModel
from highalpha.database import Edit, apply_edits
from highalpha.fcs import layout as fcs_layout
from highalpha.jsonvalue import JsonValue
from highalpha.sim import (
    History,
    InitialCondition,
    RecordedInput,
    TrimResult,
    Vehicle,
    simulate,
    simulate_batch,
)
from highalpha.sim.simulation import initial_condition_from_history
from highalpha.validation.compare import ComparisonError, compare_histories

__all__ = [
    "CONDITIONING_NUDGES",
    "REPLAY_CHANNELS",
    "Flight",
    "ReplayResult",
    "continue_flight",
    "fit_initial_condition",
    "replay_conditioning",
    "replay_flight",
]

#: Channels compared (those with tolerances are judged: alpha, theta, V, p).
REPLAY_CHANNELS = ("alpha", "beta", "theta", "phi", "V", "p", "q", "r")

#: Default length of a surface-replay segment, s.
SURFACE_SEGMENT_S = 5.0

#: Table -> constant added everywhere by :func:`replay_conditioning`: 1/25 of one slice's CZ
#: noise sigma and 1/20 of one slice's Cl sigma in the bundled campaign (0.023, 0.0011), well
#: below what a fit of a campaign resolves in a cell.
CONDITIONING_NUDGES = {"CZ_basic": 1e-3, "Cl_basic": 5e-5}


@dataclass
class ReplayResult:
    """One replay of one flight with one model, compared with the flight.

    Attributes
    ----------
    test_point, model, kind
        What was replayed, with which model, and how (``"pilot"`` or ``"surfaces"``).
    segment_s
        Length of the surface-replay segments (s), None for one run over the whole flight.
    frame
        The replayed time history (segments joined), history channels.
    comparison
        :func:`~highalpha.validation.compare.compare_histories` table (one row per channel); empty
        if the replay diverged to NaN.
    diverged_at
        Time (s) of the first NaN, or None.
    """

    test_point: str
    model: str
    kind: str
    segment_s: float | None
    frame: pd.DataFrame
    comparison: pd.DataFrame = field(default_factory=pd.DataFrame)
    diverged_at: float | None = None

    @property
    def passed(self) -> bool:
        """Within every judged tolerance over the whole flight (False if it diverged)."""
        if self.diverged_at is not None or self.comparison.empty:
            return False
        judged = self.comparison["passed"].dropna()
        return bool(judged.all()) if len(judged) else False

    @property
    def failing(self) -> list[str]:
        """Judged channels outside their tolerance."""
        if self.diverged_at is not None or self.comparison.empty:
            return ["diverged"]
        judged = self.comparison["passed"].dropna()
        return [c for c, ok in judged.items() if not ok]

    def row(self) -> dict[str, JsonValue]:
        """Plain summary (for tables and JSON)."""
        table = self.comparison

        def value(channel: str, column: str) -> float:
            if table.empty or channel not in table.index:
                return float("nan")
            return float(table.loc[channel, column])

        return {
            "test_point": self.test_point,
            "model": self.model,
            "replay": self.kind,
            "segment_s": self.segment_s,
            "passed": self.passed,
            "failing": self.failing,
            "alpha_rms_deg": value("alpha", "rms_difference"),
            "alpha_max_deg": value("alpha", "max_abs_difference"),
            "theta_max_deg": value("theta", "max_abs_difference"),
            "V_max_ft_s": value("V", "max_abs_difference"),
            "p_max_rad_s": value("p", "max_abs_difference"),
            "diverged_at_s": self.diverged_at,
        }


@dataclass(frozen=True)
class Flight:
    """A flight as a replay needs it.

    Attributes
    ----------
    label
        The flight's name in results (e.g. ``F02/TP03``).
    history
        The flight at every simulation step: states (``state.*`` channels), surfaces and pilot
        inputs; the replays are judged against it.
    inputs
        The recorded pilot inputs and surface positions on the flight's clock (``time`` first).
    dt
        Simulation step of the replays, s.
    vehicle
        The aircraft as it was flown, with a given aerodynamic model (FCS settings, mass).
    start
        The trim the flight started from, for a given vehicle (the first pilot segment).
    restarts
        Step -> flight state and FCS state at that step, for pilot segments after the first
        (as a flight computer records them); empty when pilot replays are flown whole.
    source
        Where the inputs come from (for the replays' metadata).
    fit_start
        Adjust each segment's initial state to the flight (:func:`fit_initial_condition`): for a
        flight whose recorded states carry sensor noise; False when the states are exact.
    """

    label: str
    history: History
    inputs: pd.DataFrame
    dt: float
    vehicle: Callable[[AeroModel], Vehicle]
    start: Callable[[Vehicle], TrimResult | InitialCondition]
    restarts: Mapping[int, InitialCondition] = field(default_factory=dict)
    source: str = ""
    fit_start: bool = False

    @property
    def n_steps(self) -> int:
        """Steps of the whole flight."""
        time = self.history.time
        return round((time[-1] - time[0]) / self.dt)


def replay_flight(
    flight: Flight,
    models: Mapping[str, AeroModel],
    surface_segment_s: float | None = SURFACE_SEGMENT_S,
    pilot_segment_s: float | None = None,
    channels: Sequence[str] = REPLAY_CHANNELS,
    kinds: Sequence[str] = ("pilot", "surfaces"),
) -> list[ReplayResult]:
    """Replay one flight's pilot inputs and surfaces with each model; compare with the flight.

    Parameters
    ----------
    flight
        The flight (:class:`Flight`).
    models
        Label -> model (e.g. ``{"original": ..., "updated": ...}``).
    surface_segment_s
        Length of a surface-replay segment, s (None: one open-loop run over the whole flight).
    pilot_segment_s
        Length of a pilot-replay segment, s (None, the default: the whole flight from its
        trim). A segment after the first starts from ``flight.restarts`` at its start.
    channels
        Channels compared.
    kinds
        The replays to fly: ``"pilot"``, ``"surfaces"`` or both.
    """
    unknown = [k for k in kinds if k not in ("pilot", "surfaces")]
    if unknown:
        raise ValueError(f"unknown replay kind {unknown[0]!r} (pilot or surfaces)")
    for name, value in (
        ("surface_segment_s", surface_segment_s),
        ("pilot_segment_s", pilot_segment_s),
    ):
        if value is not None and not value > 0.0:
            raise ValueError(f"{name} must be > 0 s, got {value!r}")
    dt = flight.dt
    time = flight.history.time
    n_steps = flight.n_steps
    lengths = {"pilot": pilot_segment_s, "surfaces": surface_segment_s}
    results = []
    for label, model in models.items():
        vehicle = flight.vehicle(model)
        trimmed = flight.start(vehicle)
        for kind in kinds:
            length = lengths[kind]
            per = n_steps if length is None else max(1, round(length / dt))
            pieces = []
            for first in range(0, n_steps, per):
                steps = min(per, n_steps - first)
                if first == 0 and kind == "pilot":
                    start = trimmed  # the flight started from this trim (FCS initialised)
                elif kind == "pilot":
                    if first not in flight.restarts:
                        raise ValueError(
                            f"{flight.label}: no flight state and FCS state at t = "
                            f"{first * dt:g} s for a pilot segment"
                        )
                    start = flight.restarts[first]
                else:
                    start = initial_condition_from_history(flight.history, first)
                record = _inputs_from(flight.inputs, time[first], kind, flight.source, vehicle)
                if flight.fit_start and not isinstance(start, TrimResult):
                    start = fit_initial_condition(
                        vehicle, start, record, flight.history, first, steps, dt
                    )
                history = simulate(
                    vehicle, start, record, duration=steps * dt, dt=dt, components=False
                )
                last = first + steps == n_steps  # else the next segment starts at this end
                piece = history.frame.iloc[: steps + 1 if last else steps].copy()
                piece["time"] = piece["time"] + time[first]
                pieces.append(piece)
            frame = pd.concat(pieces, ignore_index=True)
            results.append(
                _judged(flight.label, label, kind, length, flight.history, frame, channels)
            )
    return results


def replay_conditioning(
    flight: Flight,
    model: AeroModel,
    replays: Sequence[ReplayResult],
    nudges: Mapping[str, float] = CONDITIONING_NUDGES,
    channels: Sequence[str] = REPLAY_CHANNELS,
) -> list[list[str]]:
    """The nudges of ``model`` that alone move each replay outside the tolerances.

    Each replay of ``replays`` (flown with ``model`` by :func:`replay_flight`) is flown again,
    the same way, with ``model`` plus a constant in one table (``nudges``: table -> value) and
    compared with the un-nudged replay under the same tolerances. A replay that a nudge far
    below the fit's resolution moves outside cannot tell a good model from a slightly wrong one.

    Returns
    -------
    list
        Per replay, the names of the nudges (``"Cl_basic +5e-05"``) that move it outside; empty
        when it is well conditioned for every nudge, or when it diverged itself.
    """
    nudged = {
        f"{table} {value:+g}": AeroModel(
            apply_edits(
                model.database,
                [Edit("add", table, value=float(value), reason="replay conditioning nudge")],
                f"{model.name} nudged: {table} {value:+g}",
            )
        )
        for table, value in nudges.items()
    }
    found = []
    for replay in replays:
        if replay.diverged_at is not None:
            found.append([])
            continue
        again = replay_flight(
            flight,
            nudged,
            surface_segment_s=replay.segment_s,
            pilot_segment_s=replay.segment_s,
            channels=channels,
            kinds=(replay.kind,),
        )
        found.append(
            [
                r.model
                for r in again
                if not _judged(
                    flight.label, r.model, r.kind, r.segment_s, replay.frame, r.frame, channels
                ).passed
            ]
        )
    return found


def continue_flight(
    vehicle: Vehicle,
    start: TrimResult | InitialCondition,
    inputs: pd.DataFrame,
    per: int,
    n_steps: int,
    dt: float,
    source: str = "",
) -> dict[int, InitialCondition]:
    """States and FCS states every ``per`` steps of a flight flown from ``start`` with ``inputs``.

    The flight is flown on from restart to restart: each run continues the last exactly (its
    final FCS state is the one entering the step at its last row). Step -> initial condition,
    for every multiple of ``per`` after 0 and before ``n_steps``.
    """
    base = start.initial_condition(dt, vehicle) if isinstance(start, TrimResult) else start
    restarts: dict[int, InitialCondition] = {}
    for first in range(per, n_steps, per):
        run = simulate(
            vehicle,
            start,
            _inputs_from(inputs, (first - per) * dt, "pilot", source, vehicle),
            duration=per * dt,
            dt=dt,
            components=False,
        )
        start = restarts[first] = InitialCondition(
            np.asarray(run.metadata["final_state"]),
            base.pilot,
            run.frame[list(fcs_layout.ACTUATOR_NAMES)].iloc[-1].to_numpy(float),  # surfaces at t0
            np.asarray(run.metadata["final_fcs_state"]),
            dt,
            f"flight state and FCS state at t = {first * dt:g} s",
        )
    return restarts


#: Channels the initial-state fit matches, with the scale each residual is divided by (half the
#: qualification tolerance of the channel, or of its kind: deg, ft/s, rad/s).
FIT_SCALES = {
    "alpha": 0.75, "beta": 0.75, "theta": 0.75, "phi": 0.75, "V": 2.5,
    "p": 0.0175, "q": 0.0175, "r": 0.0175,
}  # fmt: skip

#: State perturbations of the fit (name, finite-difference step): body velocities (ft/s), body
#: rates (rad/s) and rotations about body x and y (rad, the bank and pitch attitude).
_FIT_PARAMETERS = (
    ("u", 0.1), ("v", 0.1), ("w", 0.1), ("p", 1e-4), ("q", 1e-4), ("r", 1e-4),
    ("roll", 1e-4), ("pitch", 1e-4),
)  # fmt: skip


def _perturbed(names: Sequence[str], state: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """``state`` with body velocities, rates and attitude changed by ``delta`` (_FIT_PARAMETERS)."""
    out = state.copy()
    index = {name: i for i, name in enumerate(names)}
    for k, name in enumerate(("u_ft_s", "v_ft_s", "w_ft_s")):
        out[index[name]] += delta[k]
    rates = [n for n in names if n.startswith(("p_", "q_", "r_")) and n.endswith("rad_s")]
    for k, name in enumerate(rates):
        out[index[name]] += delta[3 + k]
    quaternion = [i for i, n in enumerate(names) if n in ("q0", "q1", "q2", "q3")]
    if len(quaternion) == 4:
        a0, a1, a2, a3 = out[quaternion]
        # q <- q * dq, dq a small body-axes rotation (roll about x, pitch about y)
        half_x, half_y = 0.5 * delta[6], 0.5 * delta[7]
        for axis, half in ((0, half_x), (1, half_y)):
            c, s_ = np.cos(half), np.sin(half)
            b = (c, s_, 0.0, 0.0) if axis == 0 else (c, 0.0, s_, 0.0)
            a0, a1, a2, a3 = (
                a0 * b[0] - a1 * b[1] - a2 * b[2] - a3 * b[3],
                a0 * b[1] + a1 * b[0] + a2 * b[3] - a3 * b[2],
                a0 * b[2] - a1 * b[3] + a2 * b[0] + a3 * b[1],
                a0 * b[3] + a1 * b[2] - a2 * b[1] + a3 * b[0],
            )
        out[quaternion] = (a0, a1, a2, a3)
    return out


def fit_initial_condition(
    vehicle: Vehicle,
    start: InitialCondition,
    inputs: RecordedInput,
    history: History,
    first: int,
    steps: int,
    dt: float,
    iterations: int = 3,
) -> InitialCondition:
    """The initial state of a segment adjusted so that its replay matches the flight best.

    A recorded state carries sensor noise (0.1 deg on a vane, 0.1 deg/s on a gyro); an unstable
    airframe doubles such a start error every 0.75 s, so over a 5 s segment the noise alone
    leaves the tolerances. As in a simulator's proof of match, the start is the one the data
    fit: Gauss-Newton on the body velocities, rates, bank and pitch attitude (finite differences
    of replays of the whole segment), residuals of :data:`FIT_SCALES` channels divided by their
    scale. Eight numbers fitted to a segment's 8 x n samples cannot absorb a model difference
    that persists over the segment; they do absorb the part of one that looks like a start error.
    """
    names = list(history.state_names)
    needed = {"u_ft_s", "v_ft_s", "w_ft_s", "q0", "q1", "q2", "q3"}
    if not needed <= set(names):
        return start  # fitted in the flat Earth's states only
    channels = [c for c in FIT_SCALES if c in history.channels]
    scale = np.array([FIT_SCALES[c] for c in channels])
    target = np.column_stack([history.channels[c][first : first + steps + 1] for c in channels])

    def residuals(runs: list[History]) -> list[np.ndarray]:
        out = []
        for run in runs:
            values = np.column_stack([run.channels[c][: steps + 1] for c in channels])
            out.append(((values - target) / scale).ravel())
        return out

    steps_fd = np.array([h for _, h in _FIT_PARAMETERS])
    delta = np.zeros(len(_FIT_PARAMETERS))
    best = start
    best_cost = math.inf
    for _ in range(iterations):
        trials = [delta] + [delta + np.eye(delta.size)[k] * steps_fd[k] for k in range(delta.size)]
        starts = [
            InitialCondition(
                _perturbed(names, start.state, d),
                start.pilot,
                start.surfaces,
                start.fcs_state,
                start.dt,
                start.description,
            )
            for d in trials
        ]
        runs = simulate_batch(vehicle, starts, inputs, duration=steps * dt, dt=dt)
        r = residuals(runs)
        if not np.all(np.isfinite(r[0])):
            break
        cost = float(r[0] @ r[0])
        if cost < best_cost:
            best, best_cost = starts[0], cost
        elif cost >= best_cost:
            break
        jacobian = np.column_stack([(r[k + 1] - r[0]) / steps_fd[k] for k in range(delta.size)])
        finite = np.all(np.isfinite(jacobian), axis=0)
        if not finite.any():
            break
        step = np.zeros(delta.size)
        step[finite] = np.linalg.lstsq(jacobian[:, finite], -r[0], rcond=None)[0]
        delta = delta + step
    return InitialCondition(
        best.state,
        best.pilot,
        best.surfaces,
        best.fcs_state,
        best.dt,
        f"{start.description}, state fitted to the flight over {steps * dt:g} s",
    )


def _inputs_from(
    inputs: pd.DataFrame, t0: float, kind: str, source: str, vehicle: Vehicle | None = None
) -> RecordedInput:
    """The recorded inputs from ``t0`` (s) on, on a clock starting there; the vehicle's model
    channels (its own surfaces, recorded propulsion) among them."""
    window = inputs[inputs["time"] >= t0 - 1e-9].copy()
    window["time"] -= t0
    own = vehicle.model_channel_units() if vehicle is not None else None
    return RecordedInput.from_frame(window, kind=kind, source=source, model_channels=own or None)


def _judged(
    test_point: str,
    model: str,
    kind: str,
    length: float | None,
    flight: History | pd.DataFrame,
    frame: pd.DataFrame,
    channels: Sequence[str],
) -> ReplayResult:
    result = ReplayResult(test_point, model, kind, length, frame)
    bad = ~np.isfinite(frame[list(channels)].to_numpy()).all(axis=1)
    if bad.any():
        result.diverged_at = float(frame["time"].iloc[int(np.flatnonzero(bad)[0])])
        return result
    try:
        result.comparison = compare_histories(flight, frame, channels=list(channels))
    except ComparisonError:  # no overlap or NaN: judged as diverged
        result.diverged_at = float(frame["time"].iloc[0])
    return result
