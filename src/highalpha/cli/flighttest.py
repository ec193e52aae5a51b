"""``highalpha flighttest generate | campaign | design | list``: synthetic flight tests."""

from __future__ import annotations

import math
import os
from concurrent.futures import Executor
from dataclasses import replace
from pathlib import Path
from typing import Annotated

import typer

from highalpha.aero import load_model
from highalpha.aircraft import load_aircraft
from highalpha.cli.common import (
    AircraftOption,
    DatabaseOption,
    JsonOption,
    SchedulerOption,
    WorkersOption,
    echo_json,
    executor_of,
    fail,
    guarded,
)
from highalpha.parallel import progress_lines
from highalpha.synthetic import (
    MANOEUVRES,
    VISTA_DEMO_PLAN,
    CampaignPlan,
    SensorSuite,
    TestPoint,
    generate,
    generate_campaign,
    truth_database,
)
from highalpha.synthetic.design import PRACTICAL_REPEATS, design_data, design_table

__all__ = ["app", "campaign_command", "generate_command"]

app = typer.Typer(help="Synthetic flight tests flown with a truth database.", no_args_is_help=True)


def check_generator_aircraft(aircraft: str) -> None:
    """Refuse, in one line, an aircraft the campaign generator cannot fly.

    The generator's test pilot flies stick and pedal forces through the TP-1538 F-16 laws, with
    the F100 thrust and the vectoring nozzle, on the bundled F-16 airframe of the truth aircraft:
    only the bundled ``f16`` data fits that structure.
    """
    data = load_aircraft(aircraft)
    if data.fcs.kind != "f16":
        raise ValueError(
            f"aircraft {data.name} declares fcs {data.fcs.text}: the campaign generator's test "
            "pilot flies through the F-16 FCS (TP-1538 laws), so it needs fcs f16"
        )
    if data.engine is None or data.nozzle is None:
        raise ValueError(
            f"aircraft {data.name} has no engine tables or nozzle: the test pilot's manoeuvres "
            "use the F100 thrust and thrust vectoring"
        )
    if data != load_aircraft("f16"):
        raise ValueError(
            f"aircraft {data.name}: the campaign generator flies the truth aircraft's bundled "
            "F-16 airframe; other F-16 airframe data are not carried into the truth vehicle"
        )


def generate_command(
    truth_db: str | os.PathLike[str],
    manoeuvre_name: str,
    out_dir: str | os.PathLike[str],
    rate_hz: float = 50.0,
    seed: int = 0,
    noise: bool = True,
    overwrite: bool = False,
) -> TestPoint:
    """One synthetic test point (``highalpha flighttest generate``).

    ``truth_db`` is ``vista-truth`` (the example truth), a bundled database name or a database
    folder; ``noise=False`` records with ideal sensors. Returns the :class:`TestPoint` (the CLI
    prints its ``description['checks']`` and ``description['achieved']``).
    """
    sensors = SensorSuite() if noise else SensorSuite.ideal()
    return generate(
        truth_database(truth_db),
        manoeuvre_name,
        out_dir,
        sensors=sensors,
        rate_hz=rate_hz,
        seed=seed,
        overwrite=overwrite,
    )


def campaign_command(
    truth_db: str | os.PathLike[str],
    plan: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    rate_hz: float | None = None,
    seed: int | None = None,
    noise: bool | None = None,
    overwrite: bool = False,
    executor: Executor | None = None,
    progress: bool = True,
) -> list[TestPoint]:
    """Every test point of a campaign plan (``highalpha flighttest campaign``).

    ``plan`` is ``vista-demo`` or a JSON/YAML plan file (:meth:`CampaignPlan.to_dict` layout);
    ``rate_hz``, ``seed`` and ``noise`` override the plan's; the points are flown on
    ``executor`` (default: a local pool, one process per core).
    """
    if str(plan) in ("vista-demo", "vista_demo"):
        loaded = VISTA_DEMO_PLAN
    else:
        loaded = CampaignPlan.load(plan)
    changes: dict[str, float | int | bool] = {}
    if rate_hz is not None:
        changes["rate_hz"] = float(rate_hz)
    if seed is not None:
        changes["seed"] = int(seed)
    if noise is not None:
        changes["noise"] = bool(noise)
    if changes:
        loaded = replace(loaded, **changes)
    return generate_campaign(
        truth_database(truth_db),
        loaded,
        out_dir,
        overwrite=overwrite,
        executor=executor,
        progress=progress_lines("flighttest campaign", len(loaded.points)) if progress else None,
    )


@app.command("generate")
@guarded
def flighttest_generate(
    manoeuvre: Annotated[str, typer.Option(help="Library manoeuvre (see 'flighttest list').")],
    out: Annotated[Path, typer.Option(help="New folder for the test point.")],
    truth: Annotated[
        str, typer.Option(help="Truth database: vista-truth, a name or a folder.")
    ] = "vista-truth",
    rate: Annotated[float, typer.Option(help="Record rate, Hz.")] = 50.0,
    seed: Annotated[int, typer.Option(help="Noise seed.")] = 0,
    noise: Annotated[bool, typer.Option(help="Instrumentation noise on.")] = True,
    aircraft: AircraftOption = "f16",
    as_json: JsonOption = False,
) -> None:
    """Fly one manoeuvre with the truth aircraft and record it like an instrumented aircraft."""
    check_generator_aircraft(aircraft)
    if not (math.isfinite(rate) and rate > 0.0):
        fail(f"--rate must be a positive number of Hz, got {rate!r}")
    point = generate_command(truth, manoeuvre, out, rate_hz=rate, seed=seed, noise=noise)
    if as_json:
        echo_json(
            {
                "folder": str(point.folder),
                "label": point.label,
                "manoeuvre": manoeuvre,
                "checks": point.description.get("checks", []),
            }
        )
        return
    typer.echo(f"wrote {point.folder}: {point.label} {manoeuvre}")
    for check in point.description.get("checks", []):
        mark = "ok" if check["passed"] else "FAILED"
        typer.echo(f"  {mark}: {check['check']} ({check['value']:.3g})")


@app.command("campaign")
@guarded
def flighttest_campaign(
    out: Annotated[Path, typer.Option(help="New folder for the campaign.")],
    plan: Annotated[str, typer.Option(help="vista-demo or a plan file.")] = "vista-demo",
    truth: Annotated[str, typer.Option(help="Truth database.")] = "vista-truth",
    aircraft: AircraftOption = "f16",
    as_json: JsonOption = False,
    workers: WorkersOption = None,
    scheduler: SchedulerOption = None,
) -> None:
    """Fly and record every test point of a campaign plan."""
    check_generator_aircraft(aircraft)
    with executor_of(workers, scheduler) as pool:
        points = campaign_command(truth, plan, out, executor=pool, progress=not as_json)
    if as_json:
        echo_json(
            {
                "out": str(out),
                "points": [{"label": p.label, "folder": str(p.folder)} for p in points],
            }
        )
        return
    typer.echo(f"wrote {len(points)} test points to {out}")


@app.command("design")
@guarded
def flighttest_design(
    table: Annotated[str, typer.Option(help="Table whose cells the flights should determine.")],
    db: DatabaseOption = "f16",
    alpha: Annotated[
        tuple[float, float] | None,
        typer.Option(help="Alpha band A0 A1, deg (default: each 10 deg from 0 to 60)."),
    ] = None,
    error: Annotated[float, typer.Option(help="Error looked for, fraction of the values.")] = 0.1,
    fly: Annotated[
        bool, typer.Option(help="Fly the manoeuvres the design set lacks (slow).")
    ] = False,
    as_json: JsonOption = False,
) -> None:
    """Rank the library manoeuvres by the information they give on a table's cells."""
    model = load_model(db)
    records = design_data(model.database, fly_missing=fly)
    band = None if alpha is None or alpha[0] is None else (float(alpha[0]), float(alpha[1]))
    result = design_table(model, records, table, band, error)
    if as_json:
        echo_json(result)
        return
    typer.echo(
        f"{table} ({result['coefficient']}): a {error:.0%} error per alpha band, how many sigma "
        f"it stands out with the default instrumentation ({len(records)} manoeuvres)"
    )
    for entry in result["bands"]:
        low, high = entry["alpha"]
        if not entry["applies"]:
            typer.echo(f"  alpha {low:g}..{high:g}: the table is zero there")
            continue
        ranked = ", ".join(
            f"{r['manoeuvre']} {r['detectability']:.1f} ({r['cells_resolved']} of "
            f"{r['cells_seen']} cells resolved)"
            for r in entry["ranking"][:3]
        )
        mark = ""
        if not entry["detectable"]:
            mark = "  NOT DETECTABLE in one flight"
            if entry["repeats"] is not None and entry["repeats"] <= PRACTICAL_REPEATS:
                mark += f" (3 sigma: {entry['best']} flown {entry['repeats']} times)"
            elif entry["repeats"] is not None:
                mark += f" ({entry['best']} would need {entry['repeats']} flights)"
        typer.echo(f"  alpha {low:g}..{high:g}: {ranked}{mark}")
    for proposal in result["proposals"]:
        typer.echo(f"  proposed: {proposal}")


@app.command("list")
def flighttest_list(as_json: JsonOption = False) -> None:
    """The manoeuvre library."""
    if as_json:
        echo_json({name: item.title for name, item in MANOEUVRES.items()})
        return
    for name, item in MANOEUVRES.items():
        typer.echo(f"{name:24s} {item.title}")
