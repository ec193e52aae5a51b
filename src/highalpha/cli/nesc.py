"""``highalpha nesc CASE [--plot] [--json]``: run a check case, compare, report."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from highalpha.cli.common import PREFIX, JsonOption, strict_json
from highalpha.validation.nesc.cases import CASES, UnknownCase
from highalpha.validation.nesc.compare import CaseComparison
from highalpha.validation.nesc.flight import NescDataNotFound, SimulationResult
from highalpha.validation.nesc.plots import plot_case
from highalpha.validation.nesc.run import case_summary, run_case_with_allowance

__all__ = ["nesc", "nesc_command"]

EXIT_PASSED, EXIT_FAILED, EXIT_ERROR = 0, 1, 2


def _print_table(result: SimulationResult, comparison: CaseComparison, console: Console) -> None:
    case = result.case
    verdict = "[green]PASS[/green]" if comparison.passed else "[red]FAIL[/red]"
    speed = case.duration_s / max(result.wall_time_s, 1e-12)
    title = (
        f"NESC case {case.name}: {case.title} -- {verdict} "
        f"({case.duration_s:g} s simulated in {result.wall_time_s:.3f} s, {speed:.0f}x real time)"
    )
    table = Table(title=title, title_justify="left")
    for heading, justify in (
        ("variable", "left"),
        ("pair", "center"),
        ("max error", "right"),
        ("allowed", "right"),
        ("band", "right"),
        ("|dev|", "right"),
        ("t, s", "right"),
        ("", "center"),
    ):
        table.add_column(heading, justify=justify, no_wrap=True)
    for name, v in comparison.variables.items():
        table.add_row(
            name,
            "/".join(v.tools),
            f"{v.max_error:.3g}",
            f"{v.allowed:g}",
            f"{v.max_spread:.3g}",
            f"{v.max_deviation:.3g}",
            f"{v.worst_time_s:.1f}",
            "[green]ok[/green]" if v.passed else "[red]out[/red]",
        )
    console.print(table)
    if result.trim is not None:
        t = result.trim
        console.print(
            f"trim: pitch {t.theta_deg:.6f} deg, throttle {t.throttle:.6f}, long stick "
            f"{(t.pilot or {}).get('long', float('nan')):.6f}, elevator "
            f"{t.surfaces.get('elevator', float('nan')):.4f} deg, {t.veas_kt:.4f} KEAS"
        )
    console.print(
        "max error: largest distance outside the band of the pair of tools (0 inside; F-16: "
        "the band widened by sim_05's identified 100 Hz discretisation and our value over "
        "+-10 ms, see highalpha.validation.nesc.allowance); allowed: the unit's floor "
        "(highalpha.validation.nesc.compare.FLOORS); "
        "band: widest band; |dev|: largest distance from the band's centre; t: worst row"
    )


def nesc_command(
    case: str,
    plot: bool = False,
    as_json: bool = False,
    *,
    data_dir: str | Path | None = None,
    output_dir: str | Path = "nesc_plots",
    console: Console | None = None,
) -> int:
    """Run NESC check case ``case`` (or ``"all"``), print the comparison, return an exit code.

    Parameters
    ----------
    case
        ``"1"`` ... ``"16"``, ``"13.1"`` / ``"13p1"`` ..., or ``"all"``.
    plot
        Also write overplots (PNG) to ``output_dir``.
    as_json
        Print ``{"case", "passed", "variables": {NAME: {"max_error", "allowed", ...}}, ...}``
        (for ``"all"``: ``{"passed", "cases": [...]}``) instead of the rich table.
    data_dir
        NESC data folder (default: :func:`highalpha.validation.nesc.locate_data_dir`).
    output_dir
        Where the plots go.
    console
        A ``rich.console.Console`` (a new one on stdout by default).

    Returns
    -------
    int
        0 if every case passed, 1 if one failed, 2 for an unknown case or missing data (the
        one-line reason on stderr).
    """
    # Wide enough for the table when the output is not a terminal (pipes, logs).
    console = console or Console(width=None if sys.stdout.isatty() else 110)
    every = str(case).strip().lower() == "all"
    names = list(CASES) if every else [case]
    summaries = []
    all_passed = True
    try:
        for name in names:
            result, comparison, runs, allowance = run_case_with_allowance(name, data_dir)
            all_passed &= comparison.passed
            summary = case_summary(result, comparison)
            if plot:
                paths = plot_case(result, runs, comparison, output_dir, allowance)
                summary["plots"] = [str(p) for p in paths]
            summaries.append(summary)
            if not as_json:
                _print_table(result, comparison, console)
                if plot:
                    console.print(f"plots: {', '.join(summary['plots'])}")
    except (UnknownCase, NescDataNotFound, ValueError) as error:
        print(f"{PREFIX}{str(error).splitlines()[0] if str(error) else error!r}", file=sys.stderr)
        return EXIT_ERROR
    if as_json:
        payload = {"passed": all_passed, "cases": summaries} if every else summaries[0]
        # Plain print: one JSON object on stdout, whatever the console does with colour.
        print(strict_json(payload))
    return EXIT_PASSED if all_passed else EXIT_FAILED


def nesc(
    case: Annotated[str, typer.Argument(help="Case 1..16, 13.1..13.4, or 'all'.")],
    plot: Annotated[bool, typer.Option("--plot", help="Write overplots.")] = False,
    as_json: JsonOption = False,
    data_dir: Annotated[Path | None, typer.Option(help="NESC data folder.")] = None,
    out: Annotated[Path, typer.Option(help="Folder for the plots.")] = Path("nesc_plots"),
) -> None:
    """Run a NASA NESC 6-DOF check case and compare with the reference tools."""
    code = nesc_command(case, plot, as_json, data_dir=data_dir, output_dir=out)
    raise typer.Exit(code=code)
