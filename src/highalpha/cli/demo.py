"""The main job on the bundled data: the whole flight-test correlation story of the 1997 report.

``highalpha demo`` (``make demo``) runs, on the bundled synthetic VISTA campaign (flown with a
truth database that differs from the ``f16`` model the way the report found the real aircraft
did):

1. Overdrive of the baseline model against every test point, with the attribution of each
   coefficient's residual to a component and an alpha/beta region;
2. the fitted update of the tables the attribution names, as a new database version;
3. Overdrive again with the updated model (residual RMS before and after);
4. the replays: each flight's recorded pilot inputs through the FCS, and its recorded surface
   positions, flown with the original and the updated model and compared with the flight
   (simulator-qualification tolerances);
5. one HTML report with every figure, in the folder it names.
"""

from __future__ import annotations

import html
import json
import subprocess
import time
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from matplotlib.figure import Figure
from rich.console import Console
from rich.table import Table as RichTable

from highalpha import compilation
from highalpha.aero import COEFFICIENTS, AeroModel, load_model
from highalpha.cli.common import guarded
from highalpha.correlation.comparison import overdrive
from highalpha.correlation.reports import write_report
from highalpha.database import apply_edits
from highalpha.jsonvalue import JsonValue
from highalpha.synthetic import bundled_campaign, load_campaign, vista_truth_database
from highalpha.synthetic.design import annotate_findings
from highalpha.synthetic.replays import replay_source
from highalpha.units import FT_S_PER_KT
from highalpha.update import fit_corrections
from highalpha.update.plots import plot_before_after, plot_before_after_beta, plot_fitted_table
from highalpha.validation.replay import replay_conditioning, replay_flight


def _tables_to_fit(campaign: dict, model: AeroModel) -> list[str]:
    """The tables of the components the campaign attribution names: each region's best
    explanation (of an ambiguous group too: the fit then shows what the flights determine)."""
    tables = []
    for coefficient, finding in campaign.items():
        for region in finding.regions:
            if region.top is None:
                continue
            key = f"{coefficient}.{region.top.component}"
            spec = next(c for c in model.compiled.components if c.key == key)
            if spec.table and spec.table not in tables:
                tables.append(spec.table)
    return tables


def _replays(
    points: list, models: dict[str, AeroModel], console: Console, out: Path
) -> list[dict[str, JsonValue]]:
    """Replay every test point with each model, pilot inputs and surfaces; compare with flight."""

    truth = AeroModel(vista_truth_database())
    rows = []
    for point in points:
        flight = replay_source(point, truth, pilot_segment_s=10.0)
        results = replay_flight(flight, models)
        segmented = replay_flight(flight, models, pilot_segment_s=10.0, kinds=("pilot",))
        replays = [*results, *segmented]
        # Where the update stays outside: would a nudge far below the fit's resolution alone
        # move the replay outside too? Then the replay cannot judge the model.
        failing = [r for r in replays if r.model == "updated" and not r.passed]
        nudged = replay_conditioning(flight, models["updated"], failing) if failing else []
        conditioning = {id(r): found for r, found in zip(failing, nudged, strict=True)}
        rows += [r.row() | {"moved_outside_by": conditioning.get(id(r), [])} for r in replays]
        shown = ("alpha", "beta", "theta", "V")
        figure = Figure(figsize=(12, 9))
        axes = figure.subplots(len(shown), 2, sharex=True)
        for column, kind in enumerate(("pilot", "surfaces")):
            for axis, channel in zip(axes[:, column], shown, strict=True):
                axis.plot(
                    flight.history.frame["time"],
                    flight.history.frame[channel],
                    "k",
                    lw=1.5,
                    label="flight",
                )
                for result in results:
                    if result.kind != kind:
                        continue
                    axis.plot(
                        result.frame["time"],
                        result.frame[channel],
                        "--" if result.model == "original" else "-",
                        lw=1,
                        label=f"{result.model} model",
                    )
                axis.set_ylabel(f"{channel}, {'ft/s' if channel == 'V' else 'deg'}")
                axis.grid(True, alpha=0.3)
            segment = next(r.segment_s for r in results if r.kind == kind)
            axes[0, column].set_title(
                "recorded pilot inputs through the FCS"
                if kind == "pilot"
                else f"recorded surfaces, {segment:g} s segments from the flight state",
                fontsize=9,
            )
            axes[-1, column].set_xlabel("time, s")
        axes[0, 0].legend(fontsize=7)
        figure.suptitle(f"{point.label} {point.manoeuvre().name}: replays", fontsize=10)
        figure.tight_layout()
        path = out / "replays" / f"{point.label.replace('/', '_')}.png"
        path.parent.mkdir(parents=True, exist_ok=True)
        figure.savefig(path, dpi=90)
        console.print(f"  replayed {point.label} ({point.manoeuvre().name})")
    return rows


def _verdict(row: dict[str, JsonValue], nudges: bool = True) -> str:
    """``yes``, or ``no: <channels>``, marked when a nudge alone would move the replay outside."""
    if row["passed"]:
        return "yes"
    text = f"no: {', '.join(row['failing'])}"
    if row.get("moved_outside_by"):
        text += (
            f" (ill-conditioned: {' or '.join(row['moved_outside_by'])} alone moves it out)"
            if nudges
            else " (ill-conditioned)"
        )
    return text


def _replay_label(row: dict[str, JsonValue]) -> str:
    """``pilot``, ``pilot 10 s`` or ``surfaces 5 s``: the replay and its segment length."""
    return row["replay"] + (f" {row['segment_s']:g} s" if row["segment_s"] else "")


def run_demo(
    out: str | Path, console: Console | None = None, campaign_folder: str | Path | None = None
) -> Path:
    """Run the whole demo into folder ``out`` (created; must not hold a previous demo)."""

    console = console or Console()
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        raise FileExistsError(f"{out}: exists and is not empty (choose another --out)")
    out.mkdir(parents=True, exist_ok=True)
    start_time = time.perf_counter()
    warming = _compile_replays_ahead(console)
    model = load_model("f16")
    folder = Path(campaign_folder) if campaign_folder else bundled_campaign()
    index, points = load_campaign(folder)
    console.print(
        f"[bold]highalpha demo[/]: {model.name} against the campaign "
        f"'{index.get('name', folder.name)}' ({len(points)} test points)"
    )

    console.rule("1. Overdrive of the baseline model")
    records = [(p.label, p.record()) for p in points]
    before = overdrive(records, model, progress=True)
    annotate_findings(before.campaign, model)  # the manoeuvre that separates an ambiguous group
    # PNGs of the coefficients the campaign finds wrong (the interactive pages have all six).
    shown = [c for c, finding in before.campaign.items() if finding.significant]
    write_report(before, out / "overdrive-baseline", png=shown)
    for finding in before.campaign.values():
        console.print(f"  {finding.sentence()}")

    console.rule("2. Fitted update")
    tables = _tables_to_fit(before.campaign, model)
    chunks = [r.slices for r in before.records if r.ok]
    fits = fit_corrections(model, chunks, tables) if tables else {}
    flights = [r.id for r in before.records if r.ok]
    edits = [fit.edit("fitted from the demo campaign", flights) for fit in fits.values()]
    for fit in fits.values():
        report = fit.report()
        largest = report["largest"] or {}
        where = ", ".join(f"{k} {v:g}" for k, v in largest.get("at", {}).items())
        console.print(
            f"  {report['table']}: {report['changed_cells']} of {report['determined_cells']} "
            f"determined cells changed ({report['cells']} in the table), largest "
            f"{largest.get('correction', 0.0):+.3g} (sigma {largest.get('sigma', 0.0):.2g}) at "
            f"{where or '-'}"
        )
    updated_database = (
        apply_edits(model.database, edits, "fitted from the demo campaign")
        if edits
        else model.database
    )
    if edits:
        updated_database.save(out / "f16-updated")
    updated = AeroModel(updated_database)
    figures = []
    for fit in fits.values():
        # the fitted table with its 95 % band against alpha and beta, then the coefficient
        # before and after against alpha and beta (the 1997 report's Figures 5 and 9)
        for against in ("alpha", "beta"):
            if against in model.database.tables[fit.table].variables:
                figures.append(
                    plot_fitted_table(
                        fit, model, out / "figures" / f"{fit.table}_fit_{against}.png", against
                    )
                )
        figures.append(
            plot_before_after(
                model,
                updated,
                fit.coefficient,
                out / "figures" / f"{fit.table}_before_after.png",
                alpha_range=(0.0, 70.0),
                dlef=25.0,
            )
        )
        figures.append(
            plot_before_after_beta(
                model,
                updated,
                fit.coefficient,
                out / "figures" / f"{fit.table}_before_after_beta.png",
                dlef=25.0,
            )
        )

    console.rule("3. Overdrive of the updated model")
    after = overdrive(records, updated, progress=True)
    write_report(after, out / "overdrive-updated", png=shown)
    improvement = RichTable(
        "",
        "RMS before",
        "RMS after",
        "noise",
        "model error before",
        "model error after",
        "ratio",
        title="Overdrive residual RMS; noise: RMS of the extraction's sigma; "
        "model error: sqrt(RMS^2 - noise^2)",
    )
    rms = {}
    for c in COEFFICIENTS:
        b, a = before.residual_rms(c), after.residual_rms(c)
        rms[c] = {"baseline": b, "updated": a}
        ratio = b["model_error"] / a["model_error"] if a["model_error"] > 0 else float("inf")
        improvement.add_row(
            c,
            f"{b['total']:.4f}",
            f"{a['total']:.4f}",
            f"{b['noise']:.4f}",
            f"{b['model_error']:.4f}",
            f"{a['model_error']:.4f}",
            f"{ratio:.1f}x" if b["model_error"] > 0 else "-",
        )
    console.print(improvement)

    console.rule("4. Replays (pilot inputs through the FCS, and surfaces)")
    _wait_for_replay_kernels(warming, console)
    models = {"original": model, "updated": updated}
    replays = _replays(points, models, console, out)
    summary = RichTable(
        "test point", "replay", *models,
        title="Replays inside the tolerances? (ill-conditioned: a nudge far below the fit's "
        "resolution alone moves the replay outside; details in the report)",
    )  # fmt: skip
    verdicts: dict[tuple[str, str], dict[str, str]] = {}
    for row in replays:
        text = _verdict(row, nudges=False)
        kind = _replay_label(row)
        verdicts.setdefault((row["test_point"], kind), {})[row["model"]] = text
    for (point, kind), by_model in verdicts.items():
        summary.add_row(point, kind, *(by_model.get(m, "-") for m in models))
    console.print(summary)

    report = _write_index(out, model, updated, before, after, rms, replays, figures, index)
    (out / "summary.json").write_text(
        json.dumps(
            {
                "baseline": before.summary(),
                "updated": after.summary(),
                "rms": rms,
                "replays": replays,
            },
            indent=1,
            default=float,
        )
        + "\n"
    )
    console.print(f"[bold]report: {report}[/] ({time.perf_counter() - start_time:.0f} s)")
    return report


def _compile_replays_ahead(console: Console) -> subprocess.Popen[bytes] | None:
    """On a cold cache, compile the simulation step for step 4 in a second process while
    steps 1-3 compile and run the model's kernels here: the two compilations then share the
    time on two cores instead of following each other (docs/validation/cold_start.md)."""
    # HIGHALPHA_COMPILE_BACKGROUND=0: nothing in a second process (step 4 then compiles)
    if not compilation.warm_ups_enabled() or compilation.interpreted():
        return None
    if compilation.warm_up_running("sim"):  # another command's warm-up: step 4 waits for it
        return None
    missing = compilation.missing_kernels("sim")
    if not missing:
        return None
    process = compilation.start_warm_up("sim", background=False)
    if process is not None:
        minutes = max(1, round(compilation.usual_seconds(missing) / 60.0))
        console.print(
            f"highalpha: compiling the simulation step for the replays (step 4) in a second "
            f"process while steps 1-3 run (pid {process.pid}; usually about {minutes} min on 2 "
            "cores, once per install)"
        )
    return process


def _wait_for_replay_kernels(warming: subprocess.Popen[bytes] | None, console: Console) -> None:
    """Let the simulation step's compilation finish (started by :func:`_compile_replays_ahead`
    or by another command), so that step 4 loads it instead of compiling it a second time."""
    if warming is None and not compilation.warm_up_running("sim"):
        return
    if warming is not None and warming.poll() is not None:
        return
    console.print("highalpha: waiting for the simulation step's compilation to finish")
    waited = compilation.wait_for_warm_up("sim", warming)
    console.print(f"highalpha: compiled ({waited:.0f} s waited)")


def _write_index(out: Path, model, updated, before, after, rms, replays, figures, index) -> Path:
    def findings(result) -> str:
        return "".join(f"<li>{html.escape(f.sentence())}</li>" for f in result.campaign.values())

    def ratio(b: dict, a: dict) -> str:
        if not b["model_error"] > 0:
            return "-"
        return f"{b['model_error'] / a['model_error']:.1f}x" if a["model_error"] > 0 else "inf"

    rms_rows = "".join(
        f"<tr><td>{c}</td><td>{v['baseline']['total']:.4f}</td><td>{v['updated']['total']:.4f}"
        f"</td><td>{v['baseline']['noise']:.4f}</td><td>{v['baseline']['model_error']:.4f}</td>"
        f"<td>{v['updated']['model_error']:.4f}</td><td>{ratio(v['baseline'], v['updated'])}"
        "</td></tr>"
        for c, v in rms.items()
    )
    replay_rows = "".join(
        f"<tr><td>{html.escape(r['test_point'])}</td><td>{r['model']}</td>"
        f"<td>{_replay_label(r)}</td>"
        f"<td>{r['alpha_max_deg']:.2f}</td><td>{r['theta_max_deg']:.2f}</td>"
        f"<td>{r['V_max_ft_s'] / FT_S_PER_KT:.1f}</td><td>{np.degrees(r['p_max_rad_s']):.1f}</td>"
        f"<td>{html.escape(_verdict(r))}</td></tr>"
        for r in replays
    )
    images = "".join(
        f'<p><img src="{p.relative_to(out)}" width="760"></p>'
        for p in [*figures, *sorted((out / "replays").glob("*.png"))]
    )
    page = out / "index.html"
    page.write_text(
        "<!doctype html><meta charset=utf-8><title>highalpha demo</title>"
        "<style>body{font-family:sans-serif;max-width:1000px} td,th{padding:3px 8px;"
        "border:1px solid #ccc} table{border-collapse:collapse}</style>"
        f"<h1>highalpha demo: {html.escape(model.name)} against "
        f"{html.escape(index.get('name', 'campaign'))}</h1>"
        f"<p>{html.escape(index.get('description', ''))}</p>"
        "<h2>1. Overdrive of the baseline model</h2>"
        f"<ul>{findings(before)}</ul><p><a href='overdrive-baseline/index.html'>"
        "test points, overplots and components</a></p>"
        f"<h2>2. Update: {html.escape(updated.name)}</h2>"
        "<p>Fitted corrections of the tables the attribution named, only in the cells the flights "
        "determine and where the correction is significant (95 % bands from coloured "
        "residuals in the figures); the new database version is in <code>f16-updated/</code> "
        "(its history records the parent, the cells changed and the flights).</p>"
        "<h2>3. Overdrive of the updated model</h2>"
        f"<ul>{findings(after)}</ul><table><tr><th>coefficient</th><th>RMS baseline</th>"
        "<th>RMS updated</th><th>noise (RMS sigma)</th><th>model error baseline</th>"
        "<th>model error updated</th><th>model error ratio</th></tr>"
        f"{rms_rows}</table><p>Model error is sqrt(RMS^2 - noise^2): the part of the "
        "residual the measurement noise does not explain.</p>"
        "<p><a href='overdrive-updated/index.html'>updated overplots</a></p>"
        "<h2>4. Replays against the flight</h2><p>Pilot inputs through the FCS over the whole "
        "test point, and in 10 s segments from the flight's states and FCS state (a point the "
        "pilot stabilised departs in a long open-loop pilot replay); surfaces (FCS bypassed) in "
        "5 s segments from the flight state, because the airframe is unstable open loop. "
        "Tolerances: alpha and theta +-1.5 deg, airspeed +-3 kt, "
        "roll rate +-10% or +-2 deg/s. Where the updated model stays outside, the replay is "
        "flown again with the model nudged by far less than the fit resolves (CZ +0.001, "
        "Cl +5e-5); a replay such a nudge alone moves outside is marked ill-conditioned: it "
        "cannot tell a good model from a slightly wrong one.</p>"
        "<table><tr><th>test point</th><th>model</th>"
        "<th>replay</th><th>alpha max, deg</th><th>theta max, deg</th><th>V max, kt</th>"
        "<th>p max, deg/s</th><th>within tolerances</th></tr>"
        f"{replay_rows}</table>{images}",
        encoding="utf-8",
    )
    return page


@guarded
def demo(
    out: Annotated[
        Path | None, typer.Option(help="Folder for the report (default: a new highalpha-demo*).")
    ] = None,
) -> None:
    """The whole flight-test correlation story on the bundled synthetic campaign."""
    if out is None:  # never write over an earlier run: take the next free name
        out = Path("highalpha-demo")
        k = 1
        while out.exists() and any(out.iterdir()):
            k += 1
            out = Path(f"highalpha-demo-{k}")
    run_demo(out)
