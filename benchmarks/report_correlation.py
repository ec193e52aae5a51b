"""Trustworthy correlation on campaigns flown with known truth errors (the acceptance report).

1. **Campaigns**: each case is a small campaign (two or three short test points at the
   conditions that matter) flown by the test pilot with the ``f16`` model changed by one truth
   error, recorded with the default instrumentation. Overdrive must name the right table (or an
   ambiguous group holding it, with the manoeuvre that separates it) and region, nothing else
   significant; the fit of the table must recover the truth difference within 15 % (of its
   largest value) in every cell it changes and change no cell where the truth is the model. A
   null campaign (truth = model) must give no finding, and the fit of every case's table on it
   must change no cell.
2. **Detectability**: for every table of the build-up and every 10-deg alpha band from 0 to
   60 deg, the best library manoeuvre's detectability of a 10 % error (coloured noise of the
   default instrumentation, :mod:`highalpha.synthetic.design`, bundled design set); and
   what the best one flown several times (each with its own noise), a set of library points
   flown once each, or the whole library gives where one flight of one point does not.
3. **Coverage**: one campaign flown once, recorded again with 200 noise realisations (the
   sensor model adds noise to the flown truth): how often the 95 % intervals of the fitted
   corrections hold the truth difference, with the colour correction and as if white.

Printed: one line per case, the detectability table and the coverage; the last line is one
JSON object. ``python benchmarks/report_correlation.py [--realisations N] [--part P ...]``
(parts: cases, null, detectability, coverage; default all).
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from highalpha.aero import AeroModel, load_model
from highalpha.correlation.comparison import compare_extraction, overdrive
from highalpha.database import Edit, apply_edits
from highalpha.identification import extract_coefficients
from highalpha.synthetic.design import (
    BANDS,
    annotate_findings,
    band_cells,
    band_information,
    combined_detectability,
    design_data,
    design_table,
    flight_plan,
    repeats_needed,
)
from highalpha.synthetic.manoeuvres import fly_manoeuvre, manoeuvre, vehicle_for
from highalpha.synthetic.sensors import SensorSuite, record_flight
from highalpha.update import FitError, fit_corrections

RECOVERY = 0.15  # of the largest truth difference, in every changed cell


@dataclass(frozen=True)
class Case:
    """One truth error and the campaign that should find it."""

    name: str
    edit: Edit
    points: tuple[str, ...]
    alpha: tuple[float, float]  # where the truth differs (blend included)
    beta_side: str | None = None  # "beta<0" or "beta>=0" when the error is on one side
    designed: bool = False  # the points are `flighttest design`'s first choice (design_points)


def _blend(low: float, high: float, width: float = 5.0) -> dict[str, Any]:
    return {"region": {"alpha": (low, high)}, "blend": {"alpha": width}}


CASES = (
    Case(
        "normal force 30-45",
        Edit("add", "CZ_basic", value=0.15, **_blend(30.0, 45.0)),
        ("multisine-35", "multisine-45"),
        (25.0, 50.0),
    ),
    Case(
        "axial force at negative alpha",
        Edit("add", "CX_basic", value=0.03, **_blend(-20.0, -5.0)),
        ("pushover-8",),
        (-25.0, 0.0),
    ),
    Case(
        "deep-stall pitching moment",
        Edit("add", "Cm_basic", value=-0.04, **_blend(50.0, 60.0)),
        ("multisine-55", "stabilator-sweep-55"),
        (45.0, 65.0),
    ),
    Case(
        "aileron effectiveness 30-45",
        Edit("scale", "dCl_da", value=0.7, **_blend(30.0, 45.0)),
        ("multisine-35", "multisine-45"),
        (25.0, 50.0),
    ),
    Case(
        "rudder effectiveness 0-20",
        Edit("scale", "dCn_dr", value=0.6, **_blend(0.0, 20.0)),
        ("multisine-5", "multisine-15"),
        (-5.0, 25.0),
    ),
    # the next four fly the design's ranking: the manoeuvre `flighttest design` ranks first for
    # the table in each 10-deg band of the edit (design_points; the acceptance test checks it)
    Case(
        "yaw damping 20-40",
        Edit("scale", "Cnr", value=1.6, **_blend(20.0, 40.0)),
        ("spiral-dive-25-lef-up", "wind-up-turn-15k"),
        (15.0, 45.0),
        designed=True,
    ),
    Case(
        "pitch damping 35-50",
        Edit("scale", "Cmq", value=0.6, **_blend(35.0, 50.0)),
        ("spiral-dive-30-lef-up", "rolls-40"),
        (30.0, 55.0),
        designed=True,
    ),
    Case(
        "rotary rolling moment 20-35",
        Edit("scale", "Cl_rotary", value=1.5, **_blend(20.0, 35.0)),
        ("full-rolls-25-lef-up", "sideslip-rolls-30"),
        (15.0, 40.0),
        designed=True,
    ),
    Case(
        "side force 0-20",
        Edit("scale", "CY_basic", value=1.3, **_blend(0.0, 20.0)),
        ("full-rolls-5-lef-up", "sideslip-rolls-10"),
        (-5.0, 25.0),
        designed=True,
    ),
    Case(
        "yawing moment at negative sideslip",
        Edit(
            "add",
            "Cn_basic",
            value=-0.01,
            region={"alpha": (25.0, 40.0), "beta": (-30.0, -4.0)},
            blend={"alpha": 5.0, "beta": 2.0},
        ),
        ("sideslip-sweep-30", "sideslip-sweep-35-neg"),
        (20.0, 45.0),
        "beta<0",
    ),
    Case(
        "rolling moment at positive sideslip",
        Edit(
            "add",
            "Cl_basic",
            value=0.004,
            region={"alpha": (25.0, 35.0), "beta": (4.0, 30.0)},
            blend={"alpha": 5.0, "beta": 2.0},
        ),
        ("sideslip-sweep-25", "sideslip-sweep-30"),
        (20.0, 40.0),
        "beta>=0",
    ),
    Case(
        "flap normal-force increment 25-40",
        Edit("add", "dCZ_lef", value=0.08, **_blend(25.0, 40.0)),
        ("multisine-25-lef-up", "multisine-35-lef-up", "multisine-35"),
        (20.0, 45.0),
    ),
    Case(
        "speed-brake pitching moment 10-30",
        Edit("scale", "dCm_sb", value=1.5, **_blend(10.0, 30.0)),
        ("multisine-15-speed-brake", "multisine-25-speed-brake"),
        (5.0, 35.0),
    ),
)
NULL_POINTS = ("multisine-5", "multisine-25", "multisine-45", "sideslip-sweep-30", "rolls-30")
#: The coverage campaign: two truth errors, two test points, four tables fitted.
COVERAGE_EDITS = (
    Edit("add", "CZ_basic", value=0.1, **_blend(25.0, 40.0)),
    Edit("scale", "dCn_dr", value=1.3, **_blend(25.0, 40.0)),
)
COVERAGE_POINTS = ("multisine-25", "multisine-35")
COVERAGE_TABLES = ("CZ_basic", "dCn_dr", "Cm_basic", "CY_basic")


def design_points(model: AeroModel, records, case: Case) -> tuple[str, ...]:
    """The manoeuvre ``flighttest design`` ranks first for the case's table in each 10-deg
    band the edit's region overlaps (:func:`design_table`), in band order, each once."""
    low, high = case.edit.region["alpha"]
    points: list[str] = []
    for band in BANDS:
        if band[1] <= low or band[0] >= high:
            continue
        best = design_table(model, records, case.edit.table, band)["bands"][0].get("best")
        if best is not None and best not in points:
            points.append(best)
    return tuple(points)


def fly(truth: AeroModel, names: Sequence[str]) -> list[tuple[str, Any, Any]]:
    """Each point flown once with the truth: (name, history, aircraft)."""
    flights = []
    for name in names:
        item = manoeuvre(name)
        vehicle = vehicle_for(item, truth)
        flown = fly_manoeuvre(item, vehicle=vehicle, keep_components=False)
        if not flown.completed:
            raise RuntimeError(f"{name}: the flight did not complete")
        flights.append((name, flown.history, vehicle.aircraft))
    return flights


def extractions(flights, seed: int) -> list[tuple[str, Any]]:
    """One noise realisation of the default instrumentation for every flight."""
    out = []
    for k, (name, history, aircraft) in enumerate(flights):
        record = record_flight(history, SensorSuite(seed=seed * 100 + k), aircraft=aircraft)
        out.append((name, extract_coefficients(record)))
    return out


def _component(model: AeroModel, table: str) -> tuple[str, str]:
    spec = next(c for c in model.compiled.components if c.table == table)
    return spec.coefficient, spec.name


def _overlaps(region, case: Case) -> bool:
    low, high = region.alpha
    if high <= case.alpha[0] or low >= case.alpha[1]:
        return False
    if case.beta_side == "beta<0" and region.beta is not None and region.beta[0] >= 0:
        return False
    return not (case.beta_side == "beta>=0" and region.beta is not None and region.beta[1] <= 0)


def run_case(model: AeroModel, case: Case, records, seed: int = 1) -> dict[str, Any]:
    """Fly, Overdrive, attribute and fit one case; the checks' outcomes."""
    truth = AeroModel(apply_edits(model.database, [case.edit], f"truth: {case.name}"))
    coefficient, component = _component(model, case.edit.table)
    result = overdrive(extractions(fly(truth, case.points), seed), model)
    annotate_findings(result.campaign, model, records)
    finding = result.campaign[coefficient]
    matching = [r for r in finding.regions if _overlaps(r, case) and component in r.group]
    region = matching[0] if matching else None
    # an ambiguous group counts when it holds the truth's component and the report says which
    # manoeuvre separates it, or that none of the library does (the components then make the
    # same change of the coefficient in any flight: the model has them twice)
    named = region is not None and (
        not region.ambiguous or region.separating is not None or region.inseparable is not None
    )
    extra = [r.sentence(coefficient) for r in finding.regions if not _overlaps(r, case)]
    others = [f.sentence() for c, f in result.campaign.items() if c != coefficient and f.regions]
    fit = fit_corrections(model, [r.slices for r in result.records], [case.edit.table])
    fitted = fit[case.edit.table]
    difference = truth.database.tables[case.edit.table].values
    difference = difference - model.database.tables[case.edit.table].values
    scale = float(np.abs(difference).max())
    errors = np.abs(fitted.delta - difference)[fitted.changed]
    worst = float(errors.max() / scale) if errors.size else 0.0
    spurious = int(np.sum(fitted.changed & (difference == 0)))
    return {
        "case": case.name,
        "table": case.edit.table,
        "component": f"{coefficient}.{component}",
        "named": bool(named),
        "ambiguous": bool(region.ambiguous) if region else None,
        "group": region.group if region else [],
        "separating": region.separating if region else None,
        "region": [region.alpha, region.beta] if region else None,
        "other_regions": extra,
        "other_coefficients": others,
        "cells_changed": int(fitted.changed.sum()),
        "worst_recovery_error": worst,
        "changed_where_truth_is_model": spurious,
        "finding": finding.sentence(),
        "passed": bool(
            named
            and not extra
            and not others
            and fitted.changed.sum() > 0
            and worst <= RECOVERY
            and spurious == 0
        ),
    }


def run_null(model: AeroModel, seed: int = 2) -> dict[str, Any]:
    """The null campaign: no finding; the fit of every case's table changes nothing."""
    result = overdrive(extractions(fly(model, NULL_POINTS), seed), model)
    findings = [f.sentence() for f in result.campaign.values() if f.regions]
    chunks = [r.slices for r in result.records]
    changed = {}
    for table in dict.fromkeys(case.edit.table for case in CASES):
        try:
            fits = fit_corrections(model, chunks, [table])
        except FitError:  # these flights do not reach the table (a configuration's): no change
            changed[table] = 0
            continue
        changed[table] = int(fits[table].changed.sum())
    return {
        "findings": findings,
        "cells_changed": changed,
        "passed": not findings and not any(changed.values()),
    }


def detectability(model: AeroModel, records) -> dict[str, Any]:
    """Best manoeuvre and its detectability of a 10 % error, every table and band (the best
    of ``flighttest design``'s ranking, without its per-cell bounds), with the repeats of it
    and the set of library points (each flown once) that reach 3 sigma, and the whole
    library flown once."""
    rows = {}
    for table in sorted(model.database.tables):
        values = model.database.tables[table].values
        rows[table] = []
        for band in BANDS:
            if not np.any(values[band_cells(model, table, band)]):
                rows[table].append({"alpha": band, "applies": False, "best": None, "z": 0.0})
                continue
            terms = band_information(model, records, table, band)
            z = {name: combined_detectability([term]) for name, term in terms.items()}
            best = max(z, key=z.__getitem__)
            plan, plan_z = flight_plan(terms)
            library = combined_detectability(list(terms.values()))
            rows[table].append(
                {
                    "alpha": band,
                    "applies": True,
                    "best": best,
                    "z": float(z[best]),
                    "repeats": repeats_needed(float(z[best])),
                    "plan": plan,
                    "plan_z": plan_z,
                    "library_z": float(library),
                }
            )
    applicable = [(t, b) for t, bands in rows.items() for b in bands if b["applies"]]
    missed = [
        (t, b["alpha"][0], round(b["z"], 1), b["repeats"], len(b["plan"]), round(b["plan_z"], 1))
        for t, b in applicable
        if b["z"] < 3.0
    ]

    def count(rule) -> int:
        return sum(1 for _, b in applicable if rule(b))

    return {
        "tables": rows,
        "applicable": len(applicable),
        "detectable": len(applicable) - len(missed),
        "detectable_repeats_4": count(lambda b: b["repeats"] is not None and b["repeats"] <= 4),
        "detectable_repeats_10": count(lambda b: b["repeats"] is not None and b["repeats"] <= 10),
        "detectable_plan_5": count(lambda b: b["plan_z"] >= 3.0 and len(b["plan"]) <= 5),
        "detectable_library": count(lambda b: b["library_z"] >= 3.0),
        "missed": missed,
    }


def coverage(model: AeroModel, realisations: int = 200) -> dict[str, Any]:
    """Interval coverage of the fitted corrections over noise realisations of one campaign."""
    truth = AeroModel(apply_edits(model.database, list(COVERAGE_EDITS), "coverage truth"))
    flights = fly(truth, COVERAGE_POINTS)
    differences = {
        t: truth.database.tables[t].values - model.database.tables[t].values
        for t in COVERAGE_TABLES
    }
    counts = {t: np.zeros(3) for t in COVERAGE_TABLES}  # cells, coloured inside, white inside
    for seed in range(realisations):
        chunks = [compare_extraction(e, model, n).slices for n, e in extractions(flights, seed)]
        for table in COVERAGE_TABLES:
            fit = fit_corrections(model, chunks, [table])[table]
            d = fit.determined
            error = np.abs(fit.estimate - differences[table])[d]
            counts[table] += [
                d.sum(),
                np.sum(error <= 1.96 * fit.sigma[d]),
                np.sum(error <= 1.96 * fit.sigma_white[d]),
            ]
    total = sum(counts.values())
    return {
        "realisations": realisations,
        "tables": {
            t: {
                "cells": int(c[0] / realisations),
                "coloured": float(c[1] / c[0]),
                "white": float(c[2] / c[0]),
            }
            for t, c in counts.items()
        },
        "coloured": float(total[1] / total[0]),
        "white": float(total[2] / total[0]),
    }


PARTS = ("cases", "null", "detectability", "coverage")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--realisations", type=int, default=200)
    parser.add_argument(
        "--part", choices=PARTS, action="append", help="run only this part (repeatable)"
    )
    args = parser.parse_args()
    parts = args.part or list(PARTS)
    start = time.perf_counter()
    model = load_model("f16")
    records = design_data(model.database, fly_missing=False)
    summary: dict[str, Any] = {}
    if "cases" in parts:
        cases = []
        for case in CASES:
            outcome = run_case(model, case, records)
            cases.append(outcome)
            mark = "pass" if outcome["passed"] else "FAIL"
            print(
                f"{mark}: {case.name}: named {outcome['named']} (group {outcome['group']}), "
                f"{outcome['cells_changed']} cells changed, worst error "
                f"{outcome['worst_recovery_error']:.1%}; {outcome['finding']}"
            )
            for text in outcome["other_regions"] + outcome["other_coefficients"]:
                print(f"      also: {text}")
            if case.designed and (chosen := design_points(model, records, case)) != case.points:
                print(f"      the design now ranks {', '.join(chosen)} first for {case.edit.table}")
        summary["cases"] = len(cases)
        summary["cases_passed"] = sum(c["passed"] for c in cases)
    if "null" in parts:
        null = run_null(model)
        print(f"null campaign: findings {null['findings']}, cells changed {null['cells_changed']}")
        summary["null_passed"] = null["passed"]
    if "detectability" in parts:
        detect = detectability(model, records)
        print(
            f"detectability of a 10 % error: {detect['detectable']} of {detect['applicable']} "
            f"table-bands at 3 sigma or more ({len(BANDS)} bands of 10 deg from 0 to 60)"
        )
        print(
            f"  with the best point flown up to 4 times: {detect['detectable_repeats_4']}, up "
            f"to 10 times: {detect['detectable_repeats_10']}; with up to 5 library points: "
            f"{detect['detectable_plan_5']}; the whole library flown once: "
            f"{detect['detectable_library']}"
        )
        for table, band, z, repeats, points, plan_z in detect["missed"]:
            print(
                f"      below 3 sigma: {table} alpha {band:g}..{band + 10:g}: {z} (repeats "
                f"needed {repeats}; {points} library points give {plan_z})"
            )
        for key in (
            "detectable",
            "applicable",
            "detectable_repeats_4",
            "detectable_repeats_10",
            "detectable_plan_5",
            "detectable_library",
        ):
            summary[key] = detect[key]
    if "coverage" in parts:
        cover = coverage(model, args.realisations)
        for table, row in cover["tables"].items():
            print(
                f"coverage {table}: {row['cells']} cells, coloured {row['coloured']:.3f}, white "
                f"{row['white']:.3f}"
            )
        print(f"coverage, all cells: coloured {cover['coloured']:.3f}, white {cover['white']:.3f}")
        summary["coverage_coloured"] = cover["coloured"]
        summary["coverage_white"] = cover["white"]
    summary["seconds"] = round(time.perf_counter() - start, 1)
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
