"""``highalpha jsbsim fly``: fly JSBSim (trimmed, its FCS on) into a highalpha flight record."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from highalpha.cli.common import JsonOption, echo_json, fail, guarded
from highalpha.jsbsim import JSBSimImportError, JSBSimUnavailableError, convert_aircraft
from highalpha.jsbsim.flight import FlightCase, fly, read_aero_functions
from highalpha.jsbsim.manoeuvres import MANOEUVRES, manoeuvre
from highalpha.jsbsim.record import RecordOptions, SurfaceMap, output_paths, write_flight

app = typer.Typer(help="Fly JSBSim and record it.", no_args_is_help=True)


@app.command("fly")
@guarded
def fly_command(
    aircraft: Annotated[str, typer.Argument(help="JSBSim aircraft name or folder.")],
    out: Annotated[Path, typer.Option("--out", help="New record file (.parquet, .csv, ...).")],
    manoeuvre_name: Annotated[
        str, typer.Option("--manoeuvre", help=f"One of {', '.join(MANOEUVRES)}.")
    ] = "doublets",
    altitude: Annotated[float, typer.Option(help="Trim altitude (ft).")] = 10_000.0,
    speed: Annotated[float, typer.Option(help="Trim true airspeed (kt).")] = 300.0,
    duration: Annotated[
        float | None, typer.Option(help="Record length (s); default: the inputs plus 3 s.")
    ] = None,
    scale: Annotated[float, typer.Option(help="Input amplitudes times this.")] = 1.0,
    rate: Annotated[float, typer.Option(help="JSBSim step and sample rate (Hz).")] = 120.0,
    gear_down: Annotated[bool, typer.Option("--gear-down", help="Fly with the gear down.")] = False,
    moment_reference_xcg: Annotated[
        float, typer.Option(help="Where the AERORP is on the chord (fraction of cbar).")
    ] = 0.25,
    as_json: JsonOption = False,
) -> None:
    """Trim, fly a manoeuvre through JSBSim's FCS, write record, truth and pilot inputs."""
    output_paths(out)  # refuse an existing output before flying
    signals = manoeuvre(manoeuvre_name, scale)
    length = duration if duration is not None else max(s.end_s for s in signals) + 3.0
    case = FlightCase(
        aircraft=aircraft,
        name=manoeuvre_name,
        description=f"JSBSim {aircraft}: {manoeuvre_name} at {altitude:g} ft, {speed:g} kt true",
        altitude_ft=altitude,
        true_airspeed_kts=speed,
        duration_s=length,
        signals=signals,
        rate_hz=rate,
        gear_down=gear_down,
    )
    try:
        inputs: dict[str, Any] = dict(convert_aircraft(aircraft).inputs)
        note = ""
    except JSBSimImportError as error:  # the aerodynamics do not import: record without them
        inputs, note = {}, f"no build-up inputs in the truth ({error})"
    surfaces = SurfaceMap.for_inputs(inputs)
    properties = [*surfaces.properties()]
    properties += [a for use in inputs.values() for a in use.aliases]
    try:
        properties += read_aero_functions(aircraft)
        flight = fly(case, properties)
    except JSBSimUnavailableError as error:
        fail(str(error))
        return
    paths = write_flight(
        flight, out, RecordOptions(moment_reference_xcg=moment_reference_xcg), surfaces, inputs
    )
    summary = {
        "files": {k: str(v) for k, v in paths.items()},
        "samples": len(flight),
        "trim": flight.trim,
        "alpha_deg": [float(np.degrees(f(flight.data["aero/alpha-rad"]))) for f in (min, max)],
        "note": note,
    }
    if as_json:
        echo_json(summary)
        return
    typer.echo(
        f"wrote {paths['record']} ({len(flight)} samples), {paths['truth'].name}, "
        f"{paths['inputs'].name}; trim alpha {flight.trim['alpha_deg']:.2f} deg"
    )
    if note:
        typer.echo(note)
