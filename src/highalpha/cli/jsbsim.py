"""``highalpha jsbsim fly | resimulate``: JSBSim flights as records, flown again in highalpha."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from highalpha.cli.common import JsonOption, echo_json, fail, guarded
from highalpha.jsbsim import JSBSimImportError, JSBSimUnavailableError, convert_aircraft
from highalpha.jsbsim.flight import FlightCase, fly, read_aero_functions
from highalpha.jsbsim.functions import InputUse
from highalpha.jsbsim.manoeuvres import MANOEUVRES, manoeuvre
from highalpha.jsbsim.record import RecordOptions, SurfaceMap, output_paths, write_flight
from highalpha.jsbsim.resimulate import TRIM_CONDITIONS, fly_and_resimulate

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
        inputs: dict[str, InputUse] = dict(convert_aircraft(aircraft).inputs)
        note = ""
    except JSBSimImportError as error:  # the aerodynamics do not import: record without them
        inputs, note = {}, f"no build-up inputs in the truth ({error})"
    surfaces = SurfaceMap.for_inputs(inputs)
    properties = [*surfaces.properties()]
    properties += [a for use in inputs.values() for a in (*use.aliases, use.spec.readback)]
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


@app.command("resimulate")
@guarded
def resimulate_command(
    aircraft: Annotated[str, typer.Argument(help="JSBSim aircraft name or folder.")],
    manoeuvre_name: Annotated[
        str, typer.Option("--manoeuvre", help=f"One of {', '.join(MANOEUVRES)}.")
    ] = "doublets",
    altitude: Annotated[
        float | None, typer.Option(help="Trim altitude (ft); default: the first that trims.")
    ] = None,
    speed: Annotated[float | None, typer.Option(help="Trim true airspeed (kt).")] = None,
    duration: Annotated[float, typer.Option(help="Length of both flights (s).")] = 10.0,
    out: Annotated[Path | None, typer.Option(help="Also write highalpha's history.")] = None,
    as_json: JsonOption = False,
) -> None:
    """Fly JSBSim, then fly the same aircraft in highalpha (imported aerodynamics, FCS none,
    JSBSim's surfaces and propulsion) from JSBSim's first state, and compare the motion.

    Exit status: 0 when every channel is within the qualification tolerances, 1 otherwise.
    """
    if (altitude is None) != (speed is None):
        fail("give both --altitude and --speed, or neither")
    if out is not None and out.exists():
        fail(f"{out}: already exists; not overwritten")
    conditions = TRIM_CONDITIONS if altitude is None else ((altitude, speed),)
    result = fly_and_resimulate(
        aircraft, conditions=conditions, manoeuvre_name=manoeuvre_name, duration_s=duration
    )
    if out is not None:
        result.history.write(out)
    table = result.comparison
    case = result.flight.case
    outside = [str(c) for c, ok in table["passed"].items() if ok is False]
    if as_json:
        echo_json(
            {
                "aircraft": aircraft,
                "altitude_ft": case.altitude_ft,
                "true_airspeed_kt": case.true_airspeed_kts,
                "manoeuvre": manoeuvre_name,
                "passed": result.passed,
                "outside": outside,
                "channels": {
                    str(c): {
                        "unit": row["unit"],
                        "max_abs_difference": float(row["max_abs_difference"]),
                        "rms_difference": float(row["rms_difference"]),
                        "tolerance": row["tolerance"],
                        "passed": row["passed"],
                    }
                    for c, row in table.iterrows()
                },
            }
        )
    else:
        typer.echo(f"{case.description}; highalpha from JSBSim's first state, FCS none")
        shown = table[["unit", "rms_difference", "max_abs_difference", "tolerance", "passed"]]
        typer.echo(shown.to_string(float_format=lambda v: f"{v:.4g}"))
        typer.echo(
            "PASS: every channel within tolerance"
            if result.passed
            else f"FAIL: outside tolerance: {', '.join(outside)}"
        )
    if not result.passed:
        raise typer.Exit(code=1)
