"""Synthetic test points as flights to replay: the truth flown again at every simulation step.

A synthetic test point is its truth database flown with its recorded pilot inputs, so re-flying
them with the truth model gives the flight's states exactly (the stored truth file keeps only
the aerodynamic states at the record rate), and its FCS states wherever a pilot segment starts.
"""

from __future__ import annotations

from highalpha.aero import AeroModel
from highalpha.sim import History, simulate
from highalpha.synthetic.flight_test_point import TestPoint
from highalpha.synthetic.manoeuvres import vehicle_for
from highalpha.synthetic.truth import vista_truth_database
from highalpha.validation.replay import Flight, continue_flight

__all__ = ["flight_history", "replay_source"]


def _checked_truth(point: TestPoint, truth: AeroModel | None) -> AeroModel:
    truth = AeroModel(vista_truth_database()) if truth is None else truth
    if truth.database.digest != point.description["truth_database"]["digest"]:
        raise ValueError(
            f"{point.label}: the truth model given is not the one the flight was flown with "
            f"(digest {truth.database.digest[:12]} vs "
            f"{point.description['truth_database']['digest'][:12]})"
        )
    return truth


def flight_history(point: TestPoint, truth: AeroModel | None = None) -> History:
    """The synthetic flight's full time history at every simulation step (truth re-flown)."""
    truth = _checked_truth(point, truth)
    item = point.manoeuvre()
    vehicle = vehicle_for(item, truth)
    dt = float(point.description["simulation"]["dt_s"])
    return simulate(
        vehicle,
        item.start(vehicle),
        point.recorded_input("pilot"),
        duration=item.duration_s,
        dt=dt,
        components=False,
    )


def replay_source(
    point: TestPoint,
    truth: AeroModel | None = None,
    history: History | None = None,
    pilot_segment_s: float | None = None,
) -> Flight:
    """The test point as a :class:`~highalpha.validation.replay.Flight` to replay.

    ``history`` is the flight at every step (default :func:`flight_history`); with
    ``pilot_segment_s`` the flight's states and FCS states at every pilot-segment start are
    those of the truth flown to that time (as a flight computer would record them).
    """
    truth = _checked_truth(point, truth)
    item = point.manoeuvre()
    dt = float(point.description["simulation"]["dt_s"])
    history = flight_history(point, truth) if history is None else history
    n_steps = round(item.duration_s / dt)
    restarts = {}
    if pilot_segment_s:
        vehicle = vehicle_for(item, truth)
        restarts = continue_flight(
            vehicle,
            item.start(vehicle),
            point.inputs(),
            max(1, round(pilot_segment_s / dt)),
            n_steps,
            dt,
            str(point.folder),
        )
    return Flight(
        label=point.label,
        history=history,
        inputs=point.inputs(),
        dt=dt,
        vehicle=lambda model: vehicle_for(item, model),
        start=item.start,
        restarts=restarts,
        source=str(point.folder),
    )
