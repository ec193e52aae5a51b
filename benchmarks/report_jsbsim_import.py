"""Every aircraft of the jsbsim package imported and checked against JSBSim itself.

For each aircraft folder of ``jsbsim.get_default_root_dir()/aircraft``: convert its aerodynamics
(highalpha.jsbsim.convert_aircraft; a refusal names the element, file and line), then let
JSBSim evaluate its own aerodynamics at random states inside the aircraft's table ranges
(highalpha.jsbsim.check) and evaluate the imported database at the same inputs. The error of a
coefficient is the largest |highalpha - JSBSim| over the states divided by the largest
|JSBSim|; the table gives the worst of the six. "Flies": JSBSim trimmed at the first condition
of highalpha.jsbsim.resimulate.TRIM_CONDITIONS it accepts and flew 10 s of doublets through its
FCS; highalpha flew the imported aircraft from JSBSim's first state with JSBSim's surfaces and
propulsion (FCS none); "yes" when every motion channel stays within RESIMULATION_TOLERANCES
(worst channel's largest difference as a fraction of its tolerance given).

Usage: ``python benchmarks/report_jsbsim_import.py [NAME ...] [--states N] [--seed S]`` (no
names: every aircraft). Prints a markdown table (the one in docs/validation/jsbsim_import.md);
the last line is JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from highalpha.jsbsim import (
    JSBSimImportError,
    aircraft_root,
    compare_with_jsbsim,
    convert_aircraft,
    import_jsbsim,
    jsbsim_check_data,
)
from highalpha.jsbsim.package import jsbsim_version
from highalpha.jsbsim.resimulate import RESIMULATION_TOLERANCES, fly_and_resimulate


def _row(name: str, states: int, seed: int) -> dict:
    started = time.perf_counter()
    try:
        converted = convert_aircraft(name)
    except (JSBSimImportError, ValueError) as error:
        return {"aircraft": name, "imports": False, "refused": str(error)}
    check = jsbsim_check_data(converted.source.file, name, converted.inputs, states, seed)
    result = compare_with_jsbsim(converted.database, check)
    buildup = converted.database.buildup or {}
    scale = max(result.scale.values())
    flies = _flies(name)
    return {
        "flies": flies,
        "aircraft": name,
        "imports": True,
        "tables": len(converted.database.tables),
        "components": sum(len(c) for c in buildup["coefficients"].values()),
        "inputs": len(converted.inputs),
        "states": result.states,
        "worst_error": result.worst,
        "worst_coefficient": max(result.errors, key=result.errors.get),
        "all_zero": scale == 0.0,
        "seconds": time.perf_counter() - started,
    }


def _flies(name: str) -> dict:
    """Fly JSBSim and highalpha (module docstring); the verdict and the worst channel."""
    try:
        result = fly_and_resimulate(name)
    except Exception as error:  # a report row, whatever JSBSim or highalpha says
        why = " ".join(str(error).split()).split(" (")[0]
        if "FGPropertyValue" in why:
            why = "JSBSim cannot run it outside FlightGear: " + why.split(") ", 1)[-1]
        return {"flies": False, "why": why[:160]}
    table = result.comparison
    worst, ratio = "", 0.0
    for channel, row in table.iterrows():
        tolerance = RESIMULATION_TOLERANCES.get(str(channel))
        if tolerance is None or row["passed"] is None:
            continue
        # worst_margin = allowed - |difference| at the worst sample
        difference = float(row["max_abs_difference"])
        allowed = difference + float(row["worst_margin"])
        share = difference / allowed if allowed > 0 else float("inf")
        if share > ratio:
            worst, ratio = str(channel), share
    case = result.flight.case
    return {
        "flies": result.passed,
        "condition": f"{case.altitude_ft:g} ft, {case.true_airspeed_kts:g} kt",
        "worst": worst,
        "share": ratio,
    }


def _flies_cell(flies: dict) -> str:
    if "why" in flies:
        return f"no: {flies['why']}"
    verdict = "yes" if flies["flies"] else "outside"
    return f"{verdict} ({flies['condition']}; {flies['worst']} {flies['share']:.2f} of tolerance)"


def _refusal(message: str) -> str:
    """``file:line: reason (function ...)`` as ``reason (file:line)``, shortened."""
    where, _, rest = message.partition(": ")
    reason = rest.split(" (function")[0]
    reason = reason.replace(" is not supported: the build-up expression language has", ":")
    return f"{reason} ({where})"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="aircraft folders (default: all)")
    parser.add_argument("--states", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    arguments = parser.parse_args()
    import_jsbsim()
    folder = aircraft_root() / "aircraft"
    names = arguments.names or sorted(p.name for p in folder.iterdir() if p.is_dir())
    templates = (
        []
        if arguments.names
        else sorted(p.name for p in folder.iterdir() if p.is_file() and p.suffix == ".xml")
    )
    rows = [_row(name, arguments.states, arguments.seed) for name in names]
    version = jsbsim_version()
    print(f"JSBSim {version}: {len(names)} aircraft folders, {arguments.states} states each")
    print()
    print("| aircraft | imports | coefficients match (worst relative error) | flies |")
    print("|---|---|---|---|")
    for row in rows:
        if not row["imports"]:
            print(f"| {row['aircraft']} | refused: {_refusal(row['refused'])} | - | |")
            continue
        note = " (all six are zero in JSBSim too)" if row["all_zero"] else ""
        print(
            f"| {row['aircraft']} | yes ({row['tables']} tables, {row['components']} "
            f"components, {row['inputs']} inputs) | {row['worst_error']:.1e} "
            f"({row['worst_coefficient']}){note} | {_flies_cell(row['flies'])} |"
        )
    for template in templates:
        print(f"| {template} | not an aircraft (a template with no aerodynamics) | - | |")
    imported = [r for r in rows if r["imports"]]
    summary = {
        "jsbsim": version,
        "aircraft": len(names),
        "imported": len(imported),
        "refused": {r["aircraft"]: r["refused"] for r in rows if not r["imports"]},
        "states": arguments.states,
        "worst_error": max(r["worst_error"] for r in imported),
        "below_1e-9": sum(r["worst_error"] < 1e-9 for r in imported),
        "seconds": sum(r["seconds"] for r in imported),
        "flies": sum(bool(r["flies"]["flies"]) for r in imported),
        "flown": sum("why" not in r["flies"] for r in imported),
    }
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
