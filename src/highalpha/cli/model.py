"""``highalpha model eval | info | plot``: evaluate, inspect and plot an aerodynamic model."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table as RichTable

from highalpha.aero import AeroModel, load_model
from highalpha.aero.plots import carpet_plots
from highalpha.cli.common import (
    DatabaseOption,
    JsonOption,
    echo_json,
    fail,
    guarded,
    parse_assignments,
)
from highalpha.dynamics.atmosphere import us1976
from highalpha.fcs.system import F16ControlSystem

app = typer.Typer(help="Evaluate, inspect and plot an aerodynamic model.", no_args_is_help=True)


#: Where an input's value came from, as ``model eval`` reports it.
GIVEN = "given"


def _inputs_used(
    model: AeroModel, given: dict[str, float], altitude_ft: float
) -> tuple[dict[str, float], dict[str, str]]:
    """Every model input's value and where it came from (given, scheduled, or the default)."""
    unknown = sorted(set(given) - set(model.inputs))
    if unknown:
        fail(f"unknown model input {unknown}; the inputs are {list(model.inputs)}")
    values: dict[str, float] = {}
    sources: dict[str, str] = {}
    for name, item in model.inputs.items():
        if name in given:
            values[name], sources[name] = given[name], GIVEN
        elif name == "dlef" and "alpha" in given and "V" in given:
            # The leading-edge flap is not free in flight: the FCS schedules it from alpha and
            # qbar/ps (steady state: the lead filter's output is alpha).
            air = us1976(altitude_ft, units="US")
            qbar = 0.5 * float(air.density) * given["V"] ** 2
            ps = float(air.pressure)
            values[name] = F16ControlSystem().lef_schedule_deg(given["alpha"], qbar, ps)
            sources[name] = (
                f"scheduled as the FCS would (steady state) at alpha {given['alpha']:g} deg, "
                f"qbar {qbar:.1f} psf, ps {ps:.0f} psf ({altitude_ft:g} ft standard day)"
            )
        elif item.default is not None:
            values[name] = float(item.default)
            sources[name] = "default of the model's build-up"
        else:
            fail(f"model input {name!r} ({item.unit}) is required (give {name}=VALUE)")
    return values, sources


def _plain(value: float, places: int = 6) -> str:
    """Signed fixed-point text without a negative zero."""
    return f"{round(value, places) + 0.0:+.{places}f}"


@app.command("eval")
@guarded
def model_eval(
    assignments: Annotated[
        list[str], typer.Argument(help="Inputs as NAME=VALUE, e.g. alpha=30 beta=5 V=400.")
    ],
    db: DatabaseOption = "f16",
    altitude: Annotated[
        float,
        typer.Option(
            "--altitude",
            help="Altitude (ft) for the leading-edge flap schedule when dlef is not given.",
        ),
    ] = 0.0,
    as_json: JsonOption = False,
) -> None:
    """Evaluate the model at one point: the inputs used, totals and every component.

    An input not given takes its default, except the leading-edge flap, which is scheduled from
    alpha, V and --altitude as the FCS would; the output says where each input came from.
    """
    if not math.isfinite(altitude) or not -2_000.0 <= altitude <= 100_000.0:
        fail(f"--altitude {altitude!r}: must be -2000..100000 ft")
    model = load_model(db)
    values, sources = _inputs_used(model, parse_assignments(assignments), altitude)
    result = model.evaluate(**values)
    numbers = [*result.total.values(), *(v for c in result.components.values() for v in c.values())]
    if not all(math.isfinite(v) for v in numbers):
        bad = [c for c, v in result.total.items() if not math.isfinite(v)]
        parts = [
            f"{c}.{k}"
            for c, terms in result.components.items()
            for k, v in terms.items()
            if not math.isfinite(v)
        ]
        named = f" ({', '.join(parts[:4])})" if parts else ""
        where = ", ".join(f"{k}={v:g}" for k, v in values.items())
        fail(f"the model gives a non-finite {', '.join(bad) or 'component'}{named} at {where}")
    inputs = {
        name: {"value": values[name], "unit": model.inputs[name].unit, "source": sources[name]}
        for name in values
    }
    if as_json:
        document = result.to_dict()
        document["model"] = model.name
        document["inputs"] = inputs
        echo_json(document)
        return
    console = Console()
    table = RichTable(title="inputs", show_header=True)
    for column in ("input", "value", "unit", "from"):
        table.add_column(column)
    for name, entry in inputs.items():
        table.add_row(name, f"{entry['value']:g}", entry["unit"], entry["source"])
    console.print(table)
    for coefficient, total in result.total.items():
        table = RichTable(title=f"{coefficient} = {_plain(total)}", show_header=True)
        table.add_column("component")
        table.add_column("value", justify="right")
        for name, value in result.components[coefficient].items():
            table.add_row(name, _plain(value))
        console.print(table)
    for line in model.describe_flags(int(result.flags)):
        console.print(f"[yellow]flag:[/] {line}")


@app.command("info")
@guarded
def model_info(db: DatabaseOption = "f16", as_json: JsonOption = False) -> None:
    """List the model's tables with their ranges, units and provenance."""
    model = load_model(db)
    if as_json:
        echo_json(
            {
                "name": model.name,
                "description": model.database.description,
                "rate_method": model.rate_method,
                "reference": dict(model.reference),
                "tables": {
                    name: {
                        "unit": item.unit,
                        "axes": [
                            {
                                "variable": a.variable,
                                "unit": a.unit,
                                "low": float(a.values[0]),
                                "high": float(a.values[-1]),
                                "points": len(a.values),
                            }
                            for a in item.axes
                        ],
                        "provenance": item.provenance,
                    }
                    for name, item in model.database.tables.items()
                },
                "components": {
                    c: len(model.components_of(c)) for c in model.compiled.coefficient_order
                },
            }
        )
        return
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
        estimated = "; ".join(_region_text(e) for e in provenance.get("estimated", []))
        table.add_row(
            name,
            axes,
            item.unit,
            provenance.get("method", ""),
            estimated,
            textwrap.shorten(str(provenance.get("source", "")), 60, placeholder=" ..."),
        )
    console.print(table)
    order = model.compiled.coefficient_order
    counts = ", ".join(f"{c}: {len(model.components_of(c))}" for c in order)
    console.print(
        f"{len(model.database.tables)} tables, {len(model.component_keys)} components ({counts})"
    )


def _region_text(entry: object) -> str:
    """``alpha 45..90, beta -30..30`` for an estimated region (not a Python dict)."""
    region = entry.get("region") if isinstance(entry, dict) else entry
    if isinstance(region, dict):
        parts = []
        lows = {k[: -len("_min")]: v for k, v in region.items() if k.endswith("_min")}
        highs = {k[: -len("_max")]: v for k, v in region.items() if k.endswith("_max")}
        for name in [n for n in lows if n in highs]:
            parts.append(f"{name} {lows[name]:g}..{highs[name]:g}")
            region = {k: v for k, v in region.items() if k not in (f"{name}_min", f"{name}_max")}
        for name, bounds in region.items():
            if isinstance(bounds, list | tuple) and len(bounds) == 2:
                parts.append(f"{name} {bounds[0]:g}..{bounds[1]:g}")
            else:
                parts.append(f"{name} {bounds}")
        return ", ".join(parts)
    return str(region)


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
