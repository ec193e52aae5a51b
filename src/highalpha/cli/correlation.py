"""``highalpha extract`` and ``highalpha overdrive``: coefficients from flight; model vs flight."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated

import typer

from highalpha.aero import load_model
from highalpha.aircraft import AircraftData, load_aircraft
from highalpha.cli.common import (
    PREFIX,
    DatabaseOption,
    JsonOption,
    ReconstructOption,
    RecordAircraftOption,
    SchedulerOption,
    WorkersOption,
    echo_json,
    executor_of,
    fail,
    guarded,
)
from highalpha.correlation import overdrive
from highalpha.correlation.reports import write_report
from highalpha.flight import FlightRecord, batch_ids, read_record
from highalpha.flight.errors import OutputExistsError
from highalpha.identification import Extraction, ExtractionError, Smoothing, extract_coefficients
from highalpha.identification.reconstruction import corrected_record, reconstruct

__all__ = ["extract_command", "read_records"]


def extract_command(
    record_path: str | os.PathLike[str],
    channel_map_path: str | os.PathLike[str] | None,
    out_path: str | os.PathLike[str],
    overwrite: bool = False,
    aircraft: str | None = None,
    smoothing: Smoothing | int | Mapping[str, object] | None = None,
    noise: Mapping[str, object] | None = None,
    reconstruct_first: bool = False,
) -> Extraction:
    """Read a record, extract its coefficients and write them (CSV or Parquet by suffix).

    Parameters
    ----------
    record_path
        Data file of the record.
    channel_map_path
        Its channel map (None: ``<record>.yaml`` next to it, or the embedded map).
    out_path
        Output file, ``.csv`` (units and settings in ``<out stem>.units.json``) or ``.parquet``.
    overwrite
        Replace an existing output (default: refuse, before any work is done).
    aircraft, smoothing, noise
        As :func:`~highalpha.identification.extract_coefficients`.
    reconstruct_first
        Extract from the record with its sensor errors removed
        (:func:`~highalpha.identification.reconstruction.reconstruct`).
    """
    out = Path(out_path)
    if out.suffix.lower() not in (".csv", ".parquet", ".pq"):
        raise ExtractionError(f"{out}: output must be .csv or .parquet")
    if out.exists() and not overwrite:
        raise OutputExistsError(f"{out}: exists; not overwriting (pass --overwrite)")
    record = read_record(record_path, channel_map_path)
    if reconstruct_first:
        record = corrected_record(record, reconstruct(record, aircraft))
    extraction = extract_coefficients(record, aircraft=aircraft, smoothing=smoothing, noise=noise)
    extraction.write(out, overwrite=overwrite)
    return extraction


def read_records(
    paths: list[Path],
    channel_map: Path | None,
    reconstruct_first: bool = False,
    aircraft: AircraftData | str | None = None,
) -> list[tuple[str, FlightRecord | Exception]]:
    """Records as (id, record) pairs; an unreadable one is kept as its error (reported later).

    Ids come from each record's flight and test point, else its path relative to the batch's
    common folder (:func:`~highalpha.flight.batch_ids`); a duplicate id is refused before any
    work is done. With ``reconstruct_first`` each record comes with its sensor errors removed
    (:func:`~highalpha.identification.reconstruction.reconstruct`).
    """
    loaded: list[FlightRecord | Exception] = []
    for path in paths:
        try:
            record = read_record(path, channel_map)
            if reconstruct_first:
                record = corrected_record(record, reconstruct(record, aircraft))
            loaded.append(record)
        except (ValueError, OSError) as error:
            loaded.append(error)
    ids = batch_ids([r if isinstance(r, FlightRecord) else None for r in loaded], paths)
    return list(zip(ids, loaded, strict=True))


@guarded
def extract(
    record: Annotated[Path, typer.Argument(help="Flight record file.")],
    out: Annotated[Path, typer.Option(help="Output file (.csv or .parquet).")],
    channel_map: Annotated[
        Path | None, typer.Option(help="Channel map (default: the record's sidecar).")
    ] = None,
    reconstruct_first: ReconstructOption = False,
    aircraft: RecordAircraftOption = None,
    as_json: JsonOption = False,
) -> None:
    """Extract the six aerodynamic coefficients per slice from a flight record."""
    result = extract_command(
        record, channel_map, out, aircraft=aircraft, reconstruct_first=reconstruct_first
    )
    valid = int(result.valid.sum())
    implausible = result.settings.get("implausible", {})
    if as_json:
        echo_json(
            {
                "out": str(out),
                "slices": len(result),
                "valid": valid,
                "flags": result.flag_counts(),
                "implausible": implausible,
            }
        )
        return
    typer.echo(f"wrote {out}: {len(result)} slices, {valid} valid")
    if isinstance(implausible, dict) and implausible.get("samples"):
        counts = ", ".join(f"{k} {v}" for k, v in implausible["samples"].items())
        typer.echo(
            f"implausible samples (sensor faults): {counts}; "
            f"{implausible['slices_invalidated']} slices invalidated"
        )


@guarded
def overdrive_command(
    records: Annotated[list[Path], typer.Argument(help="Flight record files.")],
    db: DatabaseOption = "f16",
    out: Annotated[Path, typer.Option(help="New folder for the report.")] = Path("overdrive"),
    channel_map: Annotated[
        Path | None, typer.Option(help="Channel map (default: each record's sidecar).")
    ] = None,
    as_json: JsonOption = False,
    png: Annotated[bool, typer.Option(help="Also write four-panel PNGs.")] = True,
    reconstruct_first: ReconstructOption = False,
    aircraft: RecordAircraftOption = None,
    workers: WorkersOption = None,
    scheduler: SchedulerOption = None,
) -> None:
    """Model against flight-extracted coefficients at every slice, with attribution."""
    if out.exists() and any(out.iterdir()):
        fail(f"{out}: exists and is not empty; not overwritten")
    with executor_of(workers, scheduler) as pool:  # a bad --scheduler fails before any work
        model = load_model(db)
        data = None if aircraft is None else load_aircraft(aircraft)
        loaded = read_records(records, channel_map, reconstruct_first, data)
        result = overdrive(loaded, model, aircraft=data, executor=pool, progress=not as_json)
    failed = [r for r in result.records if not r.ok]
    if len(failed) == len(result.records):
        # No report of residuals computed from nothing.
        first = failed[0] if failed else None
        reason = f" ({first.id}: {str(first.error).splitlines()[0][:200]})" if first else ""
        fail(f"no record could be used; no report written{reason}")
    page = write_report(result, out, png=png)
    if as_json:
        echo_json(result.summary())
    else:
        for record in result.records:
            if record.ok:
                typer.echo(f"{record.id}:")
                for finding in record.findings.values():
                    typer.echo(f"  {finding.sentence()}")
        typer.echo("campaign:")
        for finding in result.campaign.values():
            typer.echo(f"  {finding.sentence()}")
        typer.echo(f"report: {page}")
    for record in failed:
        typer.echo(f"{PREFIX}{record.id}: {str(record.error).splitlines()[0][:300]}", err=True)
    if failed:
        raise typer.Exit(code=1)
