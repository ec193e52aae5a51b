"""The ``highalpha`` command line: one module per command group, assembled here.

Every command reports bad input as one line on stderr that starts with ``highalpha: error:``,
names the problem and exits non-zero; nothing it reads is modified, and a database is only ever
written to a new folder. Commands that report take ``--json``: one strictly valid JSON object on
stdout (a number that is not finite is ``null``, and ``null_reasons`` names it and says why).
"""

from __future__ import annotations

from typing import Annotated

import typer

from highalpha import __version__
from highalpha.cli import (
    aircraft,
    check,
    correlation,
    db,
    demo,
    flighttest,
    jsbsim,
    kernels,
    model,
    montecarlo,
    nesc,
    replay,
    serve,
    sim,
    sources,
    update,
)

__all__ = ["app", "main"]

app = typer.Typer(
    name="highalpha",
    help="Non-linear high-angle-of-attack aerodynamic models against flight test.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"highalpha {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    """Non-linear high-angle-of-attack aerodynamic models against flight test."""


app.add_typer(model.app, name="model")
app.add_typer(db.app, name="db")
app.add_typer(update.app, name="update")
app.add_typer(flighttest.app, name="flighttest")
app.add_typer(aircraft.app, name="aircraft")
app.add_typer(jsbsim.app, name="jsbsim")
sources.register(db.app)
app.command("extract")(correlation.extract)
app.command("overdrive")(correlation.overdrive_command)
app.command("sim")(sim.sim)
app.command("trim")(sim.trim_cli)
app.command("compare")(sim.compare)
app.command("nesc")(nesc.nesc)
app.command("demo")(demo.demo)
app.command("replay")(replay.replay)
app.command("montecarlo")(montecarlo.montecarlo)
app.command("check")(check.check)
app.command("serve")(serve.serve)
app.command("compile")(kernels.compile_command)


def main() -> None:  # pragma: no cover - console entry
    """Console entry point."""
    app()
