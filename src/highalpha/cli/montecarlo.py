"""``highalpha montecarlo``: a record replayed N times, model, mass and sensors dispersed."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from highalpha.aero import load_model
from highalpha.cli.common import (
    DatabaseOption,
    JsonOption,
    SchedulerOption,
    WorkersOption,
    echo_json,
    executor_of,
    fail,
    guarded,
    strict_json,
)
from highalpha.flight import read_record
from highalpha.parallel import progress_lines
from highalpha.validation.montecarlo import (
    dispersion_from,
    load_dispersion,
    plot_envelopes,
    run_montecarlo,
)

__all__ = ["montecarlo"]


@guarded
def montecarlo(
    record: Annotated[Path, typer.Argument(help="Flight record file (with its channel map).")],
    out: Annotated[Path, typer.Option(help="New folder for the envelopes and the summary.")],
    runs: Annotated[int, typer.Option("--runs", help="Number of replays.")] = 100,
    db: DatabaseOption = "f16",
    dispersion: Annotated[
        Path | None,
        typer.Option(
            help="YAML of declared dispersions: tables (sigma or {band: b}), mass, sensors "
            "(a fitted table uses its fit's sigmas from the database history)."
        ),
    ] = None,
    seed: Annotated[int, typer.Option(help="Root seed: the same seed, the same runs.")] = 0,
    inputs: Annotated[
        str, typer.Option(help="pilot (through the FCS) or surfaces (open loop).")
    ] = "surfaces",
    segment: Annotated[float, typer.Option(help="Segment length, s (0: the whole record).")] = 5.0,
    channel_map: Annotated[
        Path | None, typer.Option(help="Channel map (default: the record's sidecar).")
    ] = None,
    aircraft: Annotated[
        str | None, typer.Option(help="Aircraft data (default: the record's own).")
    ] = None,
    png: Annotated[bool, typer.Option(help="Also write the envelope figure.")] = True,
    as_json: JsonOption = False,
    workers: WorkersOption = None,
    scheduler: SchedulerOption = None,
) -> None:
    """Replay a record N times with tables, mass, c.g. and sensors dispersed.

    Writes the envelopes of every compared channel (percentiles 5, 50, 95 at every time, with
    the flight) and the probability of leaving the simulator-qualification tolerances.
    """
    if runs < 1:
        fail(f"--runs must be >= 1, got {runs}")
    if inputs not in ("pilot", "surfaces"):
        fail(f"--inputs must be pilot or surfaces, got {inputs!r}")
    if not segment >= 0.0:
        fail(f"--segment must be >= 0 s, got {segment!r}")
    if out.exists():
        fail(f"{out}: exists; the Monte Carlo goes to a new folder")
    declared = load_dispersion(dispersion) if dispersion is not None else None
    model = load_model(db)
    spread = dispersion_from(model, declared)
    flight_record = read_record(record, channel_map)
    with executor_of(workers, scheduler) as pool:
        result = run_montecarlo(
            flight_record,
            model,
            spread,
            runs,
            seed=seed,
            aircraft=aircraft,
            kind=inputs,
            segment_s=segment or None,
            executor=pool,
            progress=None if as_json else progress_lines("montecarlo", runs),
        )
    out.mkdir(parents=True)
    result.frame().to_csv(out / "envelopes.csv", index=False)
    summary = result.summary()
    if png:
        summary["figure"] = str(plot_envelopes(result, out / "envelopes.png"))
    (out / "montecarlo.json").write_text(strict_json(summary) + "\n")
    if as_json:
        echo_json(summary)
        return
    outside = summary["probability_outside"]
    channels = ", ".join(
        f"{name} {value:.3f}" for name, value in outside.items() if name not in ("any", "any_sigma")
    )
    typer.echo(
        f"{result.label}: {result.n} {inputs} replays of {result.model}; outside the "
        f"tolerances in {outside['any']:.3f} +- {outside['any_sigma']:.3f} of them"
        + (f" ({channels})" if channels else "")
    )
    typer.echo(f"wrote {out}")
