"""``highalpha db import-runs | merge | configure``: databases from other sources, combined."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from highalpha.builders.windtunnel import import_runs
from highalpha.cli.common import JsonOption, echo_json, guarded
from highalpha.database.configure import configure
from highalpha.database.merge import merge

__all__ = ["register"]

OutOption = Annotated[Path, typer.Option("--out", help="New folder for the database.")]


@guarded
def import_runs_command(
    runs: Annotated[Path, typer.Argument(help="Wind-tunnel runs (CSV).")],
    map_file: Annotated[Path, typer.Option("--map", help="Runs map (YAML).")],
    breakpoints: Annotated[Path, typer.Option("--breakpoints", help="Breakpoints file (YAML).")],
    out: OutOption,
    as_json: JsonOption = False,
) -> None:
    """Grid wind-tunnel runs onto breakpoints (axes and moment reference converted)."""
    result = import_runs(runs, map_file, breakpoints)
    path = result.database.save(out)
    report = result.summary() | {"out": str(path)}
    if as_json:
        echo_json(report)
        return
    typer.echo(f"wrote {path}: {len(result.database.tables)} tables from {result.rows} rows")
    for row, column in result.dropped.items():
        typer.echo(f"  row {row} left out: no value in column {column!r}")
    for table, runs_left in result.off_grid.items():
        for run in runs_left:
            typer.echo(f"  {table}: run {run} not used")


@guarded
def merge_command(
    spec: Annotated[Path, typer.Argument(help="Merge spec (YAML).")],
    out: OutOption,
    as_json: JsonOption = False,
) -> None:
    """Merge databases table by table over alpha/beta regions; report the seams."""
    result = merge(spec)
    path = result.database.save(out)
    report = result.summary() | {"out": str(path)}
    if as_json:
        echo_json(report)
        return
    typer.echo(f"wrote {path}: {result.database.name} v{result.database.version}")
    for name, seam in result.seams.items():
        typer.echo(
            f"  {name}: largest jump {seam.jump:.4g} between {seam.between[0]} and "
            f"{seam.between[1]} ({', '.join(seam.sources)})"
        )


@guarded
def configure_command(
    spec: Annotated[Path, typer.Argument(help="Configuration spec (YAML).")],
    out: OutOption,
    as_json: JsonOption = False,
) -> None:
    """Apply a configuration's increments: a new version of its base database."""
    database = configure(spec)
    path = database.save(out)
    changed = database.history[-1]["edits"]
    if as_json:
        report = {
            "out": str(path),
            "name": database.name,
            "version": database.version,
            "changed": changed,
        }
        echo_json(report)
        return
    typer.echo(f"wrote {path}: {database.name} v{database.version}")
    for edit in changed:
        typer.echo(f"  {edit['table']}: max |increment| {edit['max_abs_increment']:.4g}")


def register(app: typer.Typer) -> None:
    """Add the commands to ``highalpha db``."""
    app.command("import-runs")(import_runs_command)
    app.command("merge")(merge_command)
    app.command("configure")(configure_command)
