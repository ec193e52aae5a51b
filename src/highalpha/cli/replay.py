"""``highalpha replay``: re-fly any flight record with one or more models, judged per channel."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from highalpha.aero import load_model
from highalpha.cli.common import (
    JsonOption,
    ReconstructOption,
    RecordAircraftOption,
    SchedulerOption,
    WorkersOption,
    executor_of,
    fail,
    guarded,
    strict_json,
)
from highalpha.cli.correlation import read_records
from highalpha.flight import FlightRecord
from highalpha.jsonvalue import JsonValue
from highalpha.parallel import progress_lines
from highalpha.validation.batch import ReplayTask, replay_records
from highalpha.validation.records import PILOT_QUANTITIES, RecordReplayError
from highalpha.validation.replay import ReplayResult

__all__ = ["replay"]


def _safe(text: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in text)


def _judgement(result: ReplayResult) -> dict[str, JsonValue]:
    """Per channel: RMS and maximum difference, tolerance, pass/fail (None: not judged)."""
    channels: dict[str, JsonValue] = {}
    table = result.comparison
    for channel in table.index:
        row = table.loc[channel]
        passed = row["passed"]
        channels[str(channel)] = {
            "unit": str(row["unit"]),
            "rms_difference": float(row["rms_difference"]),
            "max_abs_difference": float(row["max_abs_difference"]),
            "time_of_max_s": float(row["time_of_max"]),
            "tolerance": str(row["tolerance"]),
            "passed": None if passed is None or passed != passed else bool(passed),
        }
    return result.row() | {"record": result.test_point, "channels": channels}


@guarded
def replay(
    records: Annotated[list[Path], typer.Argument(help="Flight record files.")],
    out: Annotated[Path, typer.Option(help="New folder for the replays.")],
    db: Annotated[
        list[str], typer.Option("--db", help="Bundled database name or folder (repeat).")
    ] = ["f16"],  # noqa: B006 - typer reads list defaults from the signature
    inputs: Annotated[
        str, typer.Option(help="pilot (through the FCS) or surfaces (open loop).")
    ] = "surfaces",
    segment: Annotated[float, typer.Option(help="Segment length, s (0: the whole record).")] = 5.0,
    channel_map: Annotated[
        Path | None, typer.Option(help="Channel map (default: each record's sidecar).")
    ] = None,
    aircraft: RecordAircraftOption = None,
    as_json: JsonOption = False,
    reconstruct_first: ReconstructOption = False,
    workers: WorkersOption = None,
    scheduler: SchedulerOption = None,
) -> None:
    """Replay records from their recorded states, judged with simulator-qualification tolerances.

    Each record (or each segment of it) starts from its recorded state; surface replays drive
    the airframe with the recorded surfaces open loop, pilot replays fly the recorded pilot
    inputs through the FCS, initialised on the recorded surfaces and rates.
    """
    if inputs not in ("pilot", "surfaces"):
        fail(f"--inputs must be pilot or surfaces, got {inputs!r}")
    if not segment >= 0.0:
        fail(f"--segment must be >= 0 s, got {segment!r}")
    if out.exists():
        fail(f"{out}: exists; replays go to a new folder")
    pool = executor_of(workers, scheduler)  # a bad --scheduler fails before any work
    models = {}
    for name in db:
        model = load_model(name)
        label = name if name not in models else f"{name} ({len(models) + 1})"
        models[label] = model
    loaded: list[tuple[str, FlightRecord]] = []
    for identifier, record in read_records(records, channel_map, reconstruct_first):
        if isinstance(record, Exception):
            fail(f"{identifier}: {str(record).splitlines()[0]}")
        assert isinstance(record, FlightRecord)
        loaded.append((identifier, record))
    length = segment or None
    tasks = []
    for identifier, record in loaded:
        duration = float(record.time[-1] - record.time[0])
        if segment and duration < segment:
            raise RecordReplayError(
                f"record {identifier}: {duration:g} s long, shorter than one {segment:g} s segment"
            )
        if inputs == "pilot" and not any(q in record.channels for q in PILOT_QUANTITIES):
            raise RecordReplayError(
                f"record {identifier}: no pilot-input channel for a pilot replay (one of "
                f"{', '.join(PILOT_QUANTITIES)}); replay its surfaces with --inputs surfaces"
            )
        tasks.append(
            ReplayTask(
                identifier,
                record,
                aircraft=aircraft,
                kinds=(inputs,),
                surface_segment_s=length,
                pilot_segment_s=length,
            )
        )
    with pool:
        batches = replay_records(
            tasks,
            models,
            executor=pool,
            progress=None if as_json else progress_lines("replay", len(tasks)),
        )
    results: list[ReplayResult] = [result for batch in batches for result in batch]
    out.mkdir(parents=True)
    summary = {
        "inputs": inputs,
        "segment_s": length,
        "models": {label: model.name for label, model in models.items()},
        "replays": [_judgement(r) for r in results],
    }
    for result in results:
        name = f"{_safe(result.test_point)}.{_safe(Path(result.model).name)}.{result.kind}.csv"
        result.frame.to_csv(out / name, index=False)
    (out / "replays.json").write_text(strict_json(summary) + "\n")
    if as_json:
        typer.echo(strict_json(summary))
    else:
        for result in results:
            verdict = "inside" if result.passed else f"outside: {', '.join(result.failing)}"
            row = result.row()
            typer.echo(
                f"{result.test_point} {result.model} {result.kind}: {verdict} "
                f"(alpha max {row['alpha_max_deg']:.3g} deg, V max {row['V_max_ft_s']:.3g} ft/s)"
            )
        typer.echo(f"wrote {out}")
