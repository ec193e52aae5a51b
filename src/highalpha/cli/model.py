"""``highalpha model eval | info | plot``: evaluate, inspect and plot an aerodynamic model."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table as RichTable

from highalpha.aero import load_model
from highalpha.aero.plots import carpet_plots
from highalpha.cli.common import DatabaseOption, guarded, parse_assignments

app = typer.Typer(help="Evaluate, inspect and plot an aerodynamic model.", no_args_is_help=True)


@app.command("eval")
@guarded
def model_eval(
    assignments: Annotated[
        list[str], typer.Argument(help="Inputs as NAME=VALUE, e.g. alpha=30 beta=5 V=400.")
    ],
    db: DatabaseOption = "f16",
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
) -> None:
    """Evaluate the model at one point: totals and every component."""
    model = load_model(db)
    result = model.evaluate(**parse_assignments(assignments))
    if as_json:
        document = result.to_dict()
        document["model"] = model.name
        typer.echo(json.dumps(document, indent=2))
        return
    console = Console()
    for coefficient, total in result.total.items():
        table = RichTable(title=f"{coefficient} = {total:+.6f}", show_header=True)
        table.add_column("component")
        table.add_column("value", justify="right")
        for name, value in result.components[coefficient].items():
            table.add_row(name, f"{value:+.6f}")
        console.print(table)
    for line in model.describe_flags(int(result.flags)):
        console.print(f"[yellow]flag:[/] {line}")


@app.command("info")
@guarded
def model_info(db: DatabaseOption = "f16") -> None:
    """List the model's tables with their ranges, units and provenance."""
    model = load_model(db)
    console = Console(width=160)
    console.print(f"[bold]{model.name}[/]: {model.database.description}")
    console.print(
        f"rate decomposition: {model.rate_method}; reference "
        + ", ".join(f"{k}={v:g}" for k, v in model.reference.items())
    )
    table = RichTable(show_lines=False)
    for column in ("table", "axes (range)", "unit", "method", "estimated", "source"):
        table.add_column(column, overflow="fold")
    for name, item in model.database.tables.items():
        axes = ", ".join(
            f"{a.variable} {a.values[0]:g}..{a.values[-1]:g} {a.unit}".strip() for a in item.axes
        )
        provenance = item.provenance
        estimated = "; ".join(
            str(e.get("region")) if isinstance(e, dict) else str(e)
            for e in provenance.get("estimated", [])
        )
        table.add_row(
            name,
            axes,
            item.unit,
            provenance.get("method", ""),
            estimated,
            str(provenance.get("source", ""))[:60],
        )
    console.print(table)
    order = model.compiled.coefficient_order
    counts = ", ".join(f"{c}: {len(model.components_of(c))}" for c in order)
    console.print(
        f"{len(model.database.tables)} tables, {len(model.component_keys)} components ({counts})"
    )


@app.command("plot")
@guarded
def model_plot(
    coefficient: Annotated[str, typer.Argument(help="CX, CY, CZ, Cl, Cm or Cn.")],
    db: DatabaseOption = "f16",
    out: Annotated[Path, typer.Option(help="Folder for the PNG files.")] = Path("plots"),
) -> None:
    """Carpet plots of one coefficient (against alpha, for several beta and each control)."""
    for path in carpet_plots(load_model(db), coefficient, out):
        typer.echo(str(path))
