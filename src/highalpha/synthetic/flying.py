"""Piloted flights: :func:`fly` a vehicle from a trim with the :class:`TestPilot`."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from highalpha.fcs import layout as fcs_layout
from highalpha.sim import layout as sim_layout
from highalpha.sim.history import History
from highalpha.sim.runner import InitialCondition
from highalpha.sim.trim import TrimResult
from highalpha.sim.vehicle import Vehicle
from highalpha.synthetic.errors import PilotError
from highalpha.synthetic.pilot import PilotGains, TestPilot
from highalpha.synthetic.segments import SegmentRunner, single_thread
from highalpha.synthetic.targets import PILOT_CHANNELS, PilotTargets, Schedule

__all__ = ["FlownManoeuvre", "fly"]

_COLUMN = sim_layout.CHANNEL_INDEX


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
    cn_trim = row[_COLUMN["nz"]] * pilot.weight / (row[_COLUMN["qbar"]] * pilot.area)
    trim = {
        "g": float(fcs_state[fcs_layout.S_TRIM_PITCH_G]),
        "roll_rate": float(fcs_state[fcs_layout.S_TRIM_ROLL_RATE]),
        "throttle": float(start.throttle),
        "cn_offset": float(
            cn_trim - np.interp(row[_COLUMN["alpha"]], pilot.curve_alpha, pilot.curve_cn)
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
