"""``highalpha aircraft import-jsbsim | check``: JSBSim aircraft as highalpha databases."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from highalpha.cli.common import JsonOption, echo_json, fail, guarded
from highalpha.jsbsim import (
    CheckResult,
    JSBSimUnavailableError,
    import_aircraft,
    verify_import,
)

app = typer.Typer(help="Aircraft from other tools: import and verify.", no_args_is_help=True)


def _errors_line(check: CheckResult) -> str:
    worst = ", ".join(f"{k} {v:.2e}" for k, v in check.errors.items())
    return f"JSBSim check at {check.states} states, worst relative error: {worst}"


@app.command("import-jsbsim")
@guarded
def import_jsbsim_command(
    aircraft: Annotated[
        str, typer.Argument(help="JSBSim aircraft name (from the jsbsim package) or folder/file.")
    ],
    out: Annotated[Path, typer.Option("--out", help="New folder for the import.")],
    states: Annotated[
        int, typer.Option(help="Random states JSBSim evaluates for the check data (0: none).")
    ] = 1000,
    seed: Annotated[int, typer.Option(help="Seed of the random states.")] = 0,
    as_json: JsonOption = False,
) -> None:
    """Import a JSBSim aircraft: database, aircraft.yaml and JSBSim's own check data."""
    if states < 0:
        fail(f"--states must be >= 0, got {states}")
    try:
        report = import_aircraft(aircraft, out, states=states, seed=seed)
    except JSBSimUnavailableError as error:
        fail(str(error))
        return
    if as_json:
        echo_json(report.to_dict())
        return
    typer.echo(
        f"wrote {report.out}: {report.tables} tables, {report.components} components, "
        f"{report.inputs} inputs"
    )
    if report.check is not None:
        typer.echo(_errors_line(report.check))


@app.command("check")
@guarded
def check_command(
    folder: Annotated[Path, typer.Argument(help="A folder written by import-jsbsim.")],
    as_json: JsonOption = False,
) -> None:
    """Evaluate an imported database at its stored JSBSim check states and compare."""
    result = verify_import(folder)
    if as_json:
        document = {"states": result.states, "errors": result.errors, "scale": result.scale}
        echo_json(document)
        return
    typer.echo(_errors_line(result))
