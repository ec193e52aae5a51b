"""``highalpha db ...``: build, inspect, compare, export and import databases."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from highalpha.builders.f16_database import build_f16_database
from highalpha.builders.f100_engine import build_f100_engine_database
from highalpha.cli.common import JsonOption, echo_json, fail, guarded
from highalpha.database import describe_edit, diff_databases, load_database
from highalpha.daveml import read_daveml
from highalpha.daveml.errors import DaveMLExportError
from highalpha.daveml.export import export_database
from highalpha.daveml.import_database import import_daveml

app = typer.Typer(help="Databases: build, inspect, version history.", no_args_is_help=True)

SharedOption = Annotated[
    Path,
    typer.Option(help="The shared/ folder holding data/tp1538 (the public source data)."),
]


@app.command("build-f16")
@guarded
def db_build_f16(
    shared: SharedOption = Path("../shared"),
    out: Annotated[Path, typer.Option(help="New folder for the database.")] = Path("f16"),
) -> None:
    """Rebuild the default f16 database from the TP-1538 transcriptions."""
    source = shared / "data" / "tp1538"
    if not source.is_dir():
        fail(f"{source}: not found (pass --shared)")
    path = build_f16_database(source).save(out)
    typer.echo(f"wrote {path}")


@app.command("build-engine")
@guarded
def db_build_engine(
    shared: SharedOption = Path("../shared"),
    out: Annotated[Path, typer.Option(help="New folder for the database.")] = Path("f100_engine"),
) -> None:
    """Rebuild the f100_engine thrust database from TP-1538 Table VI."""
    path = build_f100_engine_database(shared).save(out)
    typer.echo(f"wrote {path}")


@app.command("log")
@guarded
def db_log(
    db: Annotated[str, typer.Argument(help="Database name or folder.")] = "f16",
    as_json: JsonOption = False,
) -> None:
    """The version history of a database (one line per edit; --json for everything)."""
    database = load_database(db)
    if as_json:
        echo_json(
            {
                "name": database.name,
                "version": database.version,
                "digest": database.digest,
                "history": database.history,
            }
        )
        return
    for entry in database.history:
        parent = entry.get("parent") or "-"
        typer.echo(f"{entry['version']:>8}  parent {parent:>6}  {entry.get('description', '')}")
        for edit in entry.get("edits", []):
            typer.echo(f"{'':>10}edit: {describe_edit(edit)}")
    typer.echo(f"digest {database.digest}")


@app.command("diff")
@guarded
def db_diff(
    a: Annotated[str, typer.Argument(help="First database (name or folder).")],
    b: Annotated[str, typer.Argument(help="Second database (name or folder).")],
    as_json: JsonOption = False,
) -> None:
    """Every changed table and cell range between two databases, with the size of the change."""
    first, second = load_database(a), load_database(b)
    changes = diff_databases(first, second)
    if as_json:
        echo_json(
            {
                "from": {"name": first.name, "version": first.version, "digest": first.digest},
                "to": {"name": second.name, "version": second.version, "digest": second.digest},
                "changes": [
                    {
                        "table": c.table,
                        "status": c.status,
                        "cells": c.cells,
                        "max_abs_change": c.max_abs_change,
                        "mean_change": c.mean_change,
                        "ranges": {k: list(v) for k, v in c.ranges.items()},
                        "largest_change": c.largest_change,
                        "largest_at": c.largest_at,
                        "flights": list(c.flights),
                    }
                    for c in changes
                ],
            }
        )
        return
    typer.echo(
        f"{first.name} v{first.version} -> {second.name} v{second.version}: "
        f"{len(changes)} table(s) differ"
    )
    for change in changes:
        extent = ", ".join(f"{k} {lo:g}..{hi:g}" for k, (lo, hi) in change.ranges.items())
        detail = ""
        if change.status == "changed":
            where = ", ".join(f"{k} {v:g}" for k, v in change.largest_at.items())
            detail = (
                f"{change.cells} cells, max |change| {change.max_abs_change:.4g} "
                f"({change.largest_change:+.4g} at {where}), mean change "
                f"{change.mean_change:+.4g}; {extent}"
            )
            if change.flights:
                shown = ", ".join(change.flights[:4])
                more = len(change.flights) - 4
                detail += f"; flights {shown}" + (f" and {more} more" if more > 0 else "")
        typer.echo(f"  {change.table}: {change.status} {detail}".rstrip())


def export_command(db: str, out: str | Path) -> str:
    """Export a database, read the file back and run its check cases; the lines to print.

    Raises a ValueError subclass (one line) on bad input or if the written file does not pass
    its own check cases.
    """
    path = export_database(db, out)
    written = read_daveml(path)
    results = written.run_check_cases()
    failed = [r for r in results if not r.passed]
    if failed:
        raise DaveMLExportError(f"{path}: exported file fails its own check case {failed[0]}")
    worst = max((r.worst_ratio for r in results), default=0.0)
    size = path.stat().st_size
    return "\n".join(
        [
            f"wrote {path} ({size / 1e6:.2f} MB): {len(written.gridded_tables)} tables, "
            f"{len(written.breakpoints)} breakpoint sets, {len(written.functions)} functions, "
            f"{len(written.variables)} variables ({len(written.outputs)} outputs)",
            f"check cases: {len(results) - len(failed)}/{len(results)} pass when read back "
            f"(worst error/tolerance {worst:.3g})",
        ]
    )


@app.command("export-daveml")
@guarded
def db_export_daveml(
    db: Annotated[str, typer.Argument(help="Database name or folder.")],
    out: Annotated[Path, typer.Argument(help="New DAVE-ML file.")],
) -> None:
    """Export a database to DAVE-ML 2.0 (tables, build-up as MathML, provenance, check data)."""
    typer.echo(export_command(db, out))


@app.command("import-daveml")
@guarded
def db_import_daveml(
    file: Annotated[Path, typer.Argument(help="DAVE-ML file.")],
    out: Annotated[Path, typer.Argument(help="New database folder.")],
) -> None:
    """Import a DAVE-ML file into a database (the full model if highalpha exported it)."""
    typer.echo(import_daveml(file, out).summary())
