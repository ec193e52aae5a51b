"""``highalpha update apply | fit``: reviewed edits, and corrections fitted from flight."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from highalpha.aero import load_model
from highalpha.aircraft import load_aircraft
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
from highalpha.cli.correlation import read_records
from highalpha.correlation import overdrive
from highalpha.database import apply_edits, load_database, load_edits, save_edits
from highalpha.update import fit_corrections

app = typer.Typer(
    help="Update a database: apply reviewed edits, fit from flight.", no_args_is_help=True
)


@app.command("apply")
@guarded
def update_apply(
    edit: Annotated[Path, typer.Argument(help="Edit file (JSON) to apply.")],
    db: DatabaseOption = "f16",
    out: Annotated[Path, typer.Option(help="New folder for the updated database.")] = Path(
        "updated"
    ),
    description: Annotated[str, typer.Option(help="What this version is.")] = "",
) -> None:
    """Apply reviewed edits to a database, writing a new version to a new folder."""
    database = load_database(db)
    edits = load_edits(edit)
    new = apply_edits(database, edits, description or f"edits from {edit.name}")
    path = new.save(out)
    typer.echo(f"wrote {new.name} v{new.version} (parent v{database.version}) to {path}")


@app.command("fit")
@guarded
def update_fit(
    records: Annotated[list[Path], typer.Argument(help="Flight record files.")],
    table: Annotated[list[str], typer.Option("--table", help="Table to correct (repeat).")],
    db: DatabaseOption = "f16",
    out: Annotated[Path, typer.Option(help="New folder for the updated database.")] = Path(
        "updated"
    ),
    channel_map: Annotated[Path | None, typer.Option(help="Channel map for all records.")] = None,
    aircraft: RecordAircraftOption = None,
    edit_out: Annotated[
        Path | None, typer.Option(help="Where to write the fitted edit (default OUT.edit.json).")
    ] = None,
    z_threshold: Annotated[
        float | None,
        typer.Option(help="Keep corrections this many sigma from zero (default: Bonferroni 5 %)."),
    ] = None,
    as_json: JsonOption = False,
    reconstruct_first: ReconstructOption = False,
    workers: WorkersOption = None,
    scheduler: SchedulerOption = None,
) -> None:
    """Fit corrections of tables to the flights' residuals; write the edit and the new version.

    Only cells the flights determine change, and only where the correction is significant; a
    fit that changes nothing writes neither the edit nor a new version.
    """
    model = load_model(db)
    # Everything that can be checked is checked before the long work.
    unknown = [name for name in table if name not in model.database.tables]
    if unknown:
        fail(f"--table {unknown[0]!r}: database {model.database.name!r} has no such table")
    edit_target = edit_out or out.with_name(out.name + ".edit.json")
    for target in (out, edit_target):
        if target.exists():
            fail(f"{target}: already exists; not overwritten")
    data = None if aircraft is None else load_aircraft(aircraft)
    loaded = read_records(records, channel_map, reconstruct_first, data)
    with executor_of(workers, scheduler) as pool:  # the records' Overdrive: the long work
        result = overdrive(loaded, model, aircraft=data, executor=pool, progress=not as_json)
    failed = [r for r in result.records if not r.ok]
    for record in failed:
        typer.echo(f"{PREFIX}{record.id}: {record.error}", err=True)
    chunks = [r.slices for r in result.records if r.ok]
    if not chunks:
        fail("no record could be used")
    fits = fit_corrections(model, chunks, table, z_threshold=z_threshold)
    flights = [r.id for r in result.records if r.ok]
    changed = [fit for fit in fits.values() if fit.changed.any()]
    edits = [fit.edit(f"fitted from {len(flights)} flight record(s)", flights) for fit in changed]
    written: dict[str, str] = {}
    if edits:
        database = apply_edits(model.database, edits, f"fitted from {len(flights)} flight(s)")
        path = database.save(out)
        edit_path = save_edits(edits, edit_target)
        written = {"edit": str(edit_path), "database": str(path), "version": database.version}
    if as_json:
        document = {
            "tables": {name: fit.report() | {"changed": fit.cells()} for name, fit in fits.items()},
            "flights": flights,
            "failed": {r.id: str(r.error).splitlines()[0][:300] for r in failed},
            **written,
        }
        echo_json(document)
    else:
        for fit in fits.values():
            report = fit.report()
            largest = report["largest"]
            where = (
                f"largest {largest['correction']:+.4g} (sigma {largest['sigma']:.2g}) at "
                + ", ".join(f"{k} {v:g}" for k, v in largest["at"].items())
                if largest
                else "nothing significant"
            )
            typer.echo(
                f"{report['table']}: {report['changed_cells']} of {report['determined_cells']} "
                f"determined cells changed ({report['cells']} in the table), {where}; "
                f"weighted RMS {report['weighted_rms_before']:.3g} -> "
                f"{report['weighted_rms_after']:.3g}; residual colour x"
                f"{report['colour']['variance_factor']:.2f} over {report['colour']['lag_s']:.2g} s"
            )
        if written:
            typer.echo(f"edit: {written['edit']}")
            typer.echo(
                f"wrote {model.database.name} v{written['version']} (parent "
                f"v{model.database.version}) to {written['database']}"
            )
        else:
            typer.echo("no cell changed: no edit and no new version written")
    if failed:
        raise typer.Exit(code=1)
