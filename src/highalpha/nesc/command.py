"""``highalpha nesc CASE [--plot] [--json]``: run a check case, compare, report (for the CLI).

The CLI (owned by the lead) wires :func:`nesc_command`; everything it needs is here.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from highalpha.nesc.allowance import reference_allowance
from highalpha.nesc.cases import CASES, UnknownCase, case_definition
from highalpha.nesc.compare import (
    REFERENCE_FRAME_S,
    CaseComparison,
    ReferenceAllowance,
    compare,
)
from highalpha.nesc.references import load_references
from highalpha.nesc.simulation import NescDataNotFound, Simulation, SimulationResult

__all__ = ["nesc_command", "run_case"]

EXIT_PASSED, EXIT_FAILED, EXIT_ERROR = 0, 1, 2


def run_case(
    name: str, data_dir: str | Path | None = None
) -> tuple[SimulationResult, CaseComparison, dict]:
    """Run one case and compare it: (result, comparison, reference runs)."""
    result, comparison, runs, _ = _run_case(name, data_dir)
    return result, comparison, runs


def _run_case(
    name: str, data_dir: str | Path | None = None
) -> tuple[SimulationResult, CaseComparison, dict, ReferenceAllowance | None]:
    """:func:`run_case` plus the allowance the comparison used (for the plots)."""
    case = case_definition(name)
    simulation = Simulation(case, data_dir)
    if case.is_f16:
        # F-16: with the reference tools' identified discretisation (highalpha.nesc.allowance).
        result = simulation.run(window_s=REFERENCE_FRAME_S)
        allowance = reference_allowance(simulation, result)
    else:
        result, allowance = simulation.run(), None
    runs = load_references(case, simulation.data_dir, float(simulation.params[2]))
    return result, compare(result, runs, allowance), runs, allowance


def _summary(result: SimulationResult, comparison: CaseComparison) -> dict:
    summary = comparison.as_dict()
    summary["title"] = result.case.title
    summary["duration_s"] = result.case.duration_s
    summary["wall_time_s"] = result.wall_time_s
    summary["real_time_factor"] = result.case.duration_s / max(result.wall_time_s, 1e-12)
    if result.trim is not None:
        summary["trim"] = {
            "pitch_deg": result.trim.pitch_deg,
            "throttle": result.trim.throttle,
            "long_stick": result.trim.long_stick,
            "elevator_deg": result.trim.elevator_deg,
            "keas": result.trim.keas,
        }
    return summary


def _print_table(result: SimulationResult, comparison: CaseComparison, console) -> None:
    from rich.table import Table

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
            f"trim: pitch {t.pitch_deg:.6f} deg, throttle {t.throttle:.6f}, long stick "
            f"{t.long_stick:.6f}, elevator {t.elevator_deg:.4f} deg, {t.keas:.4f} KEAS"
        )
    console.print(
        "max error: largest distance outside the band of the pair of tools (0 inside; F-16: "
        "the band widened by sim_05's identified 100 Hz discretisation and our value over "
        "+-10 ms, see "
        "highalpha.nesc.allowance); allowed: the unit's floor (highalpha.nesc.compare.FLOORS); "
        "band: widest band; |dev|: largest distance from the band's centre; t: worst row"
    )


def nesc_command(
    case: str,
    plot: bool = False,
    as_json: bool = False,
    *,
    data_dir: str | Path | None = None,
    output_dir: str | Path = "nesc_plots",
    console=None,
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
        NESC data folder (default: :func:`highalpha.nesc.locate_data_dir`).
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
    from rich.console import Console

    # Wide enough for the table when the output is not a terminal (pipes, logs).
    console = console or Console(width=None if sys.stdout.isatty() else 110)
    every = str(case).strip().lower() == "all"
    names = list(CASES) if every else [case]
    summaries = []
    all_passed = True
    try:
        for name in names:
            result, comparison, runs, allowance = _run_case(name, data_dir)
            all_passed &= comparison.passed
            summary = _summary(result, comparison)
            if plot:
                from highalpha.nesc.plots import plot_case

                paths = plot_case(result, runs, comparison, output_dir, allowance)
                summary["plots"] = [str(p) for p in paths]
            summaries.append(summary)
            if not as_json:
                _print_table(result, comparison, console)
                if plot:
                    console.print(f"plots: {', '.join(summary['plots'])}")
    except (UnknownCase, NescDataNotFound, ValueError) as error:
        print(f"highalpha nesc: {error}", file=sys.stderr)
        return EXIT_ERROR
    if as_json:
        payload = {"passed": all_passed, "cases": summaries} if every else summaries[0]
        # Plain print: one JSON object on stdout, whatever the console does with colour.
        print(json.dumps(payload))
    return EXIT_PASSED if all_passed else EXIT_FAILED
