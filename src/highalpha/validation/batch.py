"""Replays of many records on any executor: one task per batch of records, plain data in.

A :class:`ReplayTask` holds a record (its arrays, not a file handle) and how to replay it; the
worker makes the :class:`~highalpha.validation.replay.Flight` (whose vehicle and start are
closures, so they are made where they run) and flies :func:`replay_flight`. The models travel
once per worker (:func:`highalpha.parallel.map_batches`' ``shared``). The results are the same,
bit for bit, on every executor: each replay is one deterministic simulation.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass

from highalpha import compilation
from highalpha.aero import AeroModel
from highalpha.flight import FlightRecord
from highalpha.parallel import BatchStats, executor_scope, map_batches
from highalpha.validation.records import flight_from_record
from highalpha.validation.replay import SURFACE_SEGMENT_S, ReplayResult, replay_flight

__all__ = ["ReplayTask", "replay_records"]


@dataclass(frozen=True)
class ReplayTask:
    """One record to replay.

    Attributes
    ----------
    label
        Its name in the results (``F01/TP01``).
    record
        The flight record (reconstructed first, if its sensors need it).
    aircraft
        Aircraft data name or file (None: the record's own).
    kinds
        ``"pilot"``, ``"surfaces"`` or both.
    surface_segment_s, pilot_segment_s
        Segment lengths, s (None: the whole record).
    """

    label: str
    record: FlightRecord
    aircraft: str | None = None
    kinds: tuple[str, ...] = ("surfaces",)
    surface_segment_s: float | None = SURFACE_SEGMENT_S
    pilot_segment_s: float | None = None


def replay_task(models: Mapping[str, AeroModel], task: ReplayTask) -> list[ReplayResult]:
    """Replay one task's record with every model (what a worker runs)."""
    flight = flight_from_record(
        task.record, label=task.label, aircraft=task.aircraft, models=models
    )
    return replay_flight(
        flight,
        models,
        surface_segment_s=task.surface_segment_s,
        pilot_segment_s=task.pilot_segment_s,
        kinds=task.kinds,
    )


def replay_records(
    tasks: Sequence[ReplayTask],
    models: Mapping[str, AeroModel],
    *,
    executor: Executor | None = None,
    workers: int | None = None,
    batch_size: int | None = None,
    progress: Callable[[int], None] | None = None,
    stats: BatchStats | None = None,
) -> list[list[ReplayResult]]:
    """Replay every task's record with every model, in the tasks' order.

    Parameters
    ----------
    tasks
        The records and how to replay them.
    models
        Label -> model.
    executor
        Where the replays run (:func:`highalpha.parallel.resolve_executor`).
    workers
        Without ``executor``: 1 in this process, N a local pool, None one process per core.
    batch_size
        Records per task (default: guided, large batches first and single records last;
        the longest records run first).
    progress
        Called with the number of records done as batches finish.
    stats
        Filled with the batches' measurements (:class:`highalpha.parallel.BatchStats`).

    Raises
    ------
    highalpha.parallel.BatchError
        A record that cannot be replayed, named (``F01/TP01: RecordReplayError: ...``).
    """
    names = [task.label for task in tasks]
    if len(set(names)) != len(names):
        raise ValueError("replay tasks need distinct labels")
    with executor_scope(executor, workers) as pool:
        return map_batches(
            replay_task,
            tasks,
            pool,
            batch_size,
            shared=dict(models),
            names=names,
            progress=progress,
            stats=stats,
            kernels=compilation.WARM_UP_KERNELS["sim"],
            costs=[len(task.record) * len(task.kinds) for task in tasks],  # longest first
        )
