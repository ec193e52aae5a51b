"""``highalpha update apply | fit``: reviewed edits, and corrections fitted from flight."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from highalpha.aero import load_model
from highalpha.cli.common import PREFIX, DatabaseOption, JsonOption, echo_json, fail, guarded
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
    edit_out: Annotated[
        Path | None, typer.Option(help="Where to write the fitted edit (default OUT.edit.json).")
    ] = None,
    as_json: JsonOption = False,
) -> None:
    """Fit corrections of tables to the flights' residuals; write the edit and the new version."""
    model = load_model(db)
    # Everything that can be checked is checked before the long work.
    unknown = [name for name in table if name not in model.database.tables]
    if unknown:
        fail(f"--table {unknown[0]!r}: database {model.database.name!r} has no such table")
    edit_target = edit_out or out.with_name(out.name + ".edit.json")
    for target in (out, edit_target):
        if target.exists():
            fail(f"{target}: already exists; not overwritten")
    result = overdrive(read_records(records, channel_map), model, progress=not as_json)
    failed = [r for r in result.records if not r.ok]
    for record in failed:
        typer.echo(f"{PREFIX}{record.id}: {record.error}", err=True)
    chunks = [r.slices for r in result.records if r.ok]
    if not chunks:
        fail("no record could be used")
    fits = fit_corrections(model, chunks, table)
    flights = [r.id for r in result.records if r.ok]
    edits = [
        fit.edit(f"fitted from flights {', '.join(flights)}", flights) for fit in fits.values()
    ]
    for fit in fits.values():
        report = fit.report()
        if as_json:
            continue
        typer.echo(
            f"{report['table']}: {report['observed_cells']} of {report['cells']} cells observed "
            f"({report['well_observed_cells']} well), max |correction| "
            f"{report['max_abs_delta']:.4g}, weighted RMS {report['weighted_rms_before']:.3g} -> "
            f"{report['weighted_rms_after']:.3g}"
        )
    database = apply_edits(model.database, edits, f"fitted from {len(flights)} flight(s)")
    path = database.save(out)
    edit_path = save_edits(edits, edit_target)
    if as_json:
        echo_json(
            {
                "out": str(path),
                "edit": str(edit_path),
                "version": database.version,
                "parent": model.database.version,
                "flights": flights,
                "failed": {r.id: str(r.error)[:300] for r in failed},
                "fits": [fit.report() for fit in fits.values()],
            }
        )
        if failed:
            raise typer.Exit(code=1)
        return
    typer.echo(f"edit: {edit_path}")
    typer.echo(
        f"wrote {database.name} v{database.version} (parent v{model.database.version}) to {path}"
    )
    if failed:
        raise typer.Exit(code=1)
