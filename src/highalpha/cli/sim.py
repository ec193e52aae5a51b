"""``highalpha sim | trim | compare``: fly, trim, and compare time histories.

The functions behind the commands return a JSON-able summary dict and raise a ``ValueError``
subclass with a one-line message on bad input, which the command reports as one line.

- :func:`sim_command` -- trim, fly a named manoeuvre or an input file, write the history
  (CSV/Parquet), optionally a strip-chart PNG.
- :func:`trim_command` -- trim only, print the trim (wings level, sideslip or turn).
- :func:`compare_command` -- compare two written histories with qualification tolerances.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Annotated

import typer

from highalpha.aero import load_model
from highalpha.aircraft import load_aircraft
from highalpha.cli.common import (
    AircraftOption,
    DatabaseOption,
    JsonOption,
    echo_json,
    fail,
    guarded,
)
from highalpha.jsonvalue import JsonValue
from highalpha.sim.generic import (
    aircraft_vehicle,
    simulate_aircraft,
    surface_doublet,
)
from highalpha.sim.history import History, read_history
from highalpha.sim.inputs import InputError, RecordedInput, ScriptedInput
from highalpha.sim.manoeuvres import MANOEUVRES, default_duration, manoeuvre
from highalpha.sim.plots import strip_chart
from highalpha.sim.simulation import simulate
from highalpha.sim.trim import TrimResult, trim
from highalpha.sim.vehicle import SimulationError, Vehicle, f16
from highalpha.units import FT_S_PER_KT
from highalpha.validation.compare import compare_histories

__all__ = ["compare_command", "sim_command", "trim_command"]


def _vehicle(
    fcs: bool, xcg: float | None, weight: float | None, db: str = "f16", aircraft: str = "f16"
) -> Vehicle:
    changes = {}
    if xcg is not None:
        changes["xcg"] = float(xcg)
    if weight is not None:
        changes["weight"] = float(weight)
    vehicle = f16(aero=db, aircraft=aircraft, **changes)
    return vehicle if fcs else vehicle.with_fcs(fcs_on=False)


#: Manoeuvres an aircraft flown with its declared surfaces takes: a doublet of the surface of that
#: role, 2 deg (times ``scale``) for 1 s each way from t = 1 s.
SURFACE_MANOEUVRES = {
    "trim": None,
    "pitch-doublet": "pitch",
    "roll-doublet": "roll",
    "rudder-doublet": "yaw",
}
SURFACE_DOUBLET_DEG = 2.0


def _declared(aircraft: str) -> bool:
    """The aircraft file declares an FCS other than the F-16's (flown by highalpha.sim.generic)."""
    return load_aircraft(aircraft).fcs.kind != "f16"


def _sim_declared(
    manoeuvre_name: str,
    out: Path,
    altitude: float,
    airspeed: float,
    duration: float | None,
    rate: float,
    scale: float,
    db: str,
    aircraft: str,
) -> dict[str, JsonValue]:
    data = load_aircraft(aircraft)
    if manoeuvre_name not in SURFACE_MANOEUVRES:
        raise InputError(
            f"aircraft {data.name} (fcs {data.fcs.text}) flies the surface manoeuvres "
            f"{', '.join(SURFACE_MANOEUVRES)}, not {manoeuvre_name!r}"
        )
    vehicle = aircraft_vehicle(load_model(db), data)
    start = trim(vehicle, float(altitude), float(airspeed) * FT_S_PER_KT)
    role = SURFACE_MANOEUVRES[manoeuvre_name]
    inputs = []
    if role is not None:
        surface = data.surface_for_role(role)
        amplitude = SURFACE_DOUBLET_DEG * scale
        if surface is not None and surface.unit == "rad":
            amplitude = math.radians(amplitude)
        inputs.append(surface_doublet(data, role, amplitude))
    dt = 1.0 / float(rate)
    length = 10.0 if duration is None else float(duration)
    steps = int(length / dt + 1e-9)
    history = simulate_aircraft(vehicle, start, inputs, duration=steps * dt, dt=dt)
    history.metadata["source"] = manoeuvre_name
    history.metadata["trim"] = start.summary()
    path = history.write(out, overwrite=True)
    return _run_summary(history, path, None, start, steps * dt, rate)


def sim_command(
    manoeuvre_or_input_file: str,
    out: str | os.PathLike[str],
    altitude: float = 10_000.0,
    airspeed: float = 400.0,
    duration: float | None = None,
    rate: float = 120.0,
    plot: bool = False,
    *,
    fcs: bool = True,
    xcg: float | None = None,
    weight: float | None = None,
    scale: float = 1.0,
    input_kind: str | None = None,
    components: bool = True,
    db: str = "f16",
    aircraft: str = "f16",
) -> dict[str, JsonValue]:
    """Fly a named manoeuvre or an input file from a trimmed start and write the history.

    Parameters
    ----------
    manoeuvre_or_input_file
        A name of :data:`highalpha.sim.manoeuvres.MANOEUVRES` (``pitch-doublet``,
        ``roll-doublet``, ``rudder-doublet``, ``throttle-step``, ``wind-up-turn``, ...) or a
        CSV/Parquet input file (``time`` column in s plus pilot channels, or surface positions
        ``dh, da, dr, dlef, throttle`` to bypass the FCS).
    out
        History file to write: ``.csv`` (plus a ``.units.json`` sidecar) or ``.parquet``.
    altitude
        Trim altitude, ft (geometric, US 1976 atmosphere).
    airspeed
        Trim true airspeed, **knots** (KTAS).
    duration
        Run length, s (default: the manoeuvre's, or the input file's length).
    rate
        Simulation and FCS rate, Hz.
    plot
        Also write a strip chart next to ``out`` (``<out stem>.png``).
    fcs
        FCS on (False: the surfaces hold their trim positions plus any surface inputs).
    xcg, weight
        Mass-property overrides (fraction of cbar; lbf).
    scale
        Amplitude factor of a named manoeuvre.
    input_kind
        ``"pilot"`` or ``"surfaces"`` for an input file (default: detected from its columns).
    components
        Keep every aerodynamic component in the history.

    Returns
    -------
    dict
        ``history`` (path), ``plot`` (path or None), ``trim`` (summary), ``rows``, ``duration_s``,
        ``rate_hz``, ``wall_time_s``, ``real_time_factor``, ``completed``.
    """
    for name, value in (("altitude", altitude), ("airspeed", airspeed), ("rate", rate)):
        if not math.isfinite(float(value)):
            raise SimulationError(f"{name} must be a finite number, got {value!r}")
    if duration is not None and not (math.isfinite(duration) and duration > 0.0):
        raise SimulationError(f"duration must be a positive number of seconds, got {duration!r}")
    if not (isinstance(rate, int | float) and rate > 0.0):
        raise SimulationError(f"rate must be positive (Hz), got {rate!r}")
    if not (isinstance(airspeed, int | float) and airspeed > 0.0):
        raise SimulationError(f"airspeed must be positive (KTAS), got {airspeed!r}")
    out = Path(out)
    if out.suffix.lower() not in (".csv", ".parquet", ".pq"):
        raise SimulationError(f"{out}: the history file must end in .csv or .parquet")
    if _declared(aircraft):
        if xcg is not None or weight is not None or plot or not fcs:
            raise SimulationError(
                "--xcg, --weight, --plot and --no-fcs are for the F-16 structure; the aircraft "
                "file declares its own FCS"
            )
        return _sim_declared(
            str(manoeuvre_or_input_file),
            out,
            altitude,
            airspeed,
            duration,
            rate,
            scale,
            db,
            aircraft,
        )
    dt = 1.0 / float(rate)
    vehicle = _vehicle(fcs, xcg, weight, db, aircraft)
    source_name = str(manoeuvre_or_input_file)
    if source_name in MANOEUVRES:
        inputs: ScriptedInput | RecordedInput = manoeuvre(source_name, scale)
        forces = sorted({s.channel for s in inputs.signals} - {"throttle"})
        if not fcs and forces:
            # Without the FCS nothing turns pilot forces into surface motion.
            raise InputError(
                f"{source_name!r} is pilot inputs ({', '.join(forces)}), which without the FCS "
                "move no surface; fly it with the FCS, or give an input file of surface "
                "positions (dh, da, dr, ...)"
            )
        length = default_duration(source_name) if duration is None else float(duration)
    elif Path(source_name).suffix.lower() in (".csv", ".parquet", ".pq", ".txt"):
        inputs = RecordedInput.from_file(source_name, kind=input_kind)
        length = inputs.duration if duration is None else float(duration)
    else:
        raise InputError(
            f"{source_name!r} is neither a manoeuvre ({', '.join(MANOEUVRES)}) nor a .csv/.parquet "
            "input file"
        )
    steps = int(length / dt + 1e-9)
    start = trim(vehicle, float(altitude), float(airspeed) * FT_S_PER_KT)
    history = simulate(vehicle, start, inputs, duration=steps * dt, dt=dt, components=components)
    history.metadata["source"] = source_name
    history.metadata["trim"] = start.summary()
    path = history.write(out, overwrite=True)
    picture = None
    if plot:
        picture = strip_chart(
            history,
            out.with_suffix(".png"),
            title=f"{source_name}: {start.describe()}",
        )
    return _run_summary(history, path, picture, start, steps * dt, rate)


def trim_command(
    altitude: float = 10_000.0,
    airspeed: float = 400.0,
    *,
    gamma: float = 0.0,
    turn_rate: float = 0.0,
    load_factor: float | None = None,
    beta: float | None = None,
    fcs: bool = True,
    xcg: float | None = None,
    weight: float | None = None,
    db: str = "f16",
    aircraft: str = "f16",
) -> dict[str, JsonValue]:
    """Trim the aircraft (altitude ft, airspeed KTAS, gamma deg, turn rate deg/s, beta deg).

    Returns the trim summary with a ``text`` entry (the printable table). An aircraft file whose
    FCS is not ``f16`` is trimmed with its declared pitch surface and a thrust along its thrust
    axis (recorded propulsion in :func:`highalpha.sim.trim.trim`; wings level only).
    """
    if _declared(aircraft):
        if turn_rate or load_factor is not None or beta is not None:
            raise SimulationError(
                "this aircraft is trimmed wings level only (no --turn-rate, --load-factor, --beta)"
            )
        data = load_aircraft(aircraft)
        if xcg is not None or weight is not None:
            data = data.with_mass(
                **{k: float(v) for k, v in (("xcg", xcg), ("weight", weight)) if v is not None}
            )
        start = trim(
            aircraft_vehicle(load_model(db), data),
            float(altitude),
            float(airspeed) * FT_S_PER_KT,
            gamma_deg=float(gamma),
        )
        summary = start.summary()
        summary["text"] = str(start)
        return summary
    vehicle = _vehicle(fcs, xcg, weight, db, aircraft)
    result = trim(
        vehicle,
        float(altitude),
        float(airspeed) * FT_S_PER_KT,
        gamma_deg=float(gamma),
        turn_rate_deg_s=float(turn_rate),
        load_factor=load_factor,
        beta_deg=beta,
    )
    summary = result.summary()
    summary["text"] = str(result)
    return summary


def compare_command(
    reference: str | os.PathLike[str],
    test: str | os.PathLike[str],
    channels: list[str] | None = None,
    out: str | os.PathLike[str] | None = None,
) -> dict[str, JsonValue]:
    """Compare two history files channel by channel (qualification tolerances).

    Returns ``{"passed": bool, "table": [...rows...], "text": str}``; with ``out`` the table is
    also written as CSV.
    """
    table = compare_histories(read_history(reference), read_history(test), channels=channels)
    if out is not None:
        table.to_csv(out)
    judged = table["passed"].dropna()
    return {
        "passed": bool(judged.all()) if len(judged) else None,
        "table": table.reset_index().to_dict(orient="records"),
        "text": table.to_string(float_format=lambda v: f"{v:.4g}"),
        "time_span_s": table.attrs.get("time_span_s"),
    }


@guarded
def sim(
    manoeuvre: Annotated[
        str,
        typer.Argument(help="Named manoeuvre (pitch-doublet, roll-doublet, ...) or input file."),
    ],
    out: Annotated[Path, typer.Option(help="History file (.csv or .parquet).")] = Path(
        "history.parquet"
    ),
    altitude: Annotated[float, typer.Option(help="Trim altitude, ft.")] = 10_000.0,
    airspeed: Annotated[float, typer.Option(help="Trim true airspeed, kt.")] = 400.0,
    duration: Annotated[float | None, typer.Option(help="Run length, s.")] = None,
    rate: Annotated[float, typer.Option(help="Simulation rate, Hz.")] = 120.0,
    plot: Annotated[bool, typer.Option("--plot", help="Also write a strip chart PNG.")] = False,
    fcs: Annotated[bool, typer.Option(help="Flight control system on.")] = True,
    db: DatabaseOption = "f16",
    aircraft: AircraftOption = "f16",
) -> None:
    """Fly a scripted manoeuvre or an input file from a trimmed start; write the history."""
    if out.exists():
        fail(f"{out}: already exists")
    result = sim_command(
        manoeuvre, out, altitude, airspeed, duration, rate, plot, fcs=fcs, db=db, aircraft=aircraft
    )
    typer.echo(
        f"wrote {result['history']} ({result['rows']} rows, {result['duration_s']:g} s"
        + (f", {result['real_time_factor']:.0f}x real time" if result["real_time_factor"] else "")
        + ")"
        + (f"; plot {result['plot']}" if result.get("plot") else "")
    )
    if not result.get("completed", True):
        fail("the run stopped before its end (see the history metadata)")


@guarded
def trim_cli(
    altitude: Annotated[float, typer.Option(help="Altitude, ft.")] = 10_000.0,
    airspeed: Annotated[float, typer.Option(help="True airspeed, kt.")] = 400.0,
    gamma: Annotated[float, typer.Option(help="Flight-path angle, deg.")] = 0.0,
    turn_rate: Annotated[float, typer.Option(help="Turn rate, deg/s.")] = 0.0,
    beta: Annotated[float | None, typer.Option(help="Steady sideslip, deg.")] = None,
    db: DatabaseOption = "f16",
    aircraft: AircraftOption = "f16",
    as_json: JsonOption = False,
) -> None:
    """Trim the aircraft (F-16 by default) and print the trim state and residual accelerations."""
    for name, value in (("altitude", altitude), ("airspeed", airspeed), ("gamma", gamma)):
        if not math.isfinite(value):
            fail(f"--{name} must be a finite number, got {value!r}")
    summary = trim_command(
        altitude, airspeed, gamma=gamma, turn_rate=turn_rate, beta=beta, db=db, aircraft=aircraft
    )
    text = summary.pop("text")
    if as_json:
        echo_json(summary)
    else:
        typer.echo(text)


@guarded
def compare(
    reference: Annotated[Path, typer.Argument(help="Reference history (e.g. the flight).")],
    test: Annotated[Path, typer.Argument(help="History to judge (e.g. a replay).")],
    out: Annotated[Path | None, typer.Option(help="Also write the table as CSV.")] = None,
    as_json: JsonOption = False,
) -> None:
    """Compare two time histories with simulator-qualification tolerances.

    Exit status: 0 when every judged channel is within its tolerance, 1 when one is outside
    (or nothing could be judged).
    """
    if out is not None and out.exists():
        fail(f"{out}: already exists; not overwritten")
    result = compare_command(reference, test, out=out)
    failed = [
        row.get("channel", row.get("index", "?"))
        for row in result["table"]
        if row.get("passed") is False
    ]
    if as_json:
        echo_json({k: v for k, v in result.items() if k != "text"} | {"outside": failed})
    else:
        typer.echo(result["text"])
        verdict = {True: "PASS: every channel within tolerance", None: "nothing judged"}
        typer.echo(
            verdict.get(result["passed"], f"FAIL: outside tolerance: {', '.join(map(str, failed))}")
        )
    if result["passed"] is not True:
        raise typer.Exit(code=1)


def _run_summary(
    history: History,
    path: Path,
    picture: Path | None,
    start: TrimResult,
    duration_s: float,
    rate: float,
) -> dict[str, object]:
    """What ``sim`` reports of a run: files, trim, length and speed."""
    wall = float(history.metadata.get("wall_time_s", float("nan")))
    return {
        "history": str(path),
        "plot": str(picture) if picture else None,
        "trim": start.summary(),
        "rows": len(history),
        "duration_s": duration_s,
        "rate_hz": float(rate),
        "wall_time_s": wall,
        "real_time_factor": duration_s / wall if wall > 0 else None,
        "completed": history.completed,
        "status": history.metadata.get("status"),
    }
