"""Running a NESC check case and comparing it with the reference tools.

Each case builds its DAVE-ML vehicle, planet and inputs (:func:`~.flight.case_flight`) and flies
:func:`highalpha.sim.simulate`; the comparison takes the NESC columns derived from its history.
"""

from __future__ import annotations

from pathlib import Path

from highalpha.jsonvalue import JsonValue
from highalpha.validation.nesc.allowance import reference_allowance
from highalpha.validation.nesc.cases import case_definition
from highalpha.validation.nesc.compare import (
    REFERENCE_FRAME_S,
    CaseComparison,
    ReferenceAllowance,
    compare,
)
from highalpha.validation.nesc.flight import SimulationResult, case_flight
from highalpha.validation.nesc.references import ReferenceRun, load_references

__all__ = ["case_summary", "run_case", "run_case_with_allowance"]


def run_case(
    name: str, data_dir: str | Path | None = None
) -> tuple[SimulationResult, CaseComparison, dict[str, ReferenceRun]]:
    """Run one case and compare it: (result, comparison, reference runs)."""
    result, comparison, runs, _ = run_case_with_allowance(name, data_dir)
    return result, comparison, runs


def run_case_with_allowance(
    name: str, data_dir: str | Path | None = None
) -> tuple[SimulationResult, CaseComparison, dict[str, ReferenceRun], ReferenceAllowance | None]:
    """:func:`run_case` plus the allowance the comparison used (for the plots)."""
    case = case_definition(name)
    flight = case_flight(case, data_dir)
    if case.is_f16:
        # F-16: with the reference tools' identified discretisation (see .allowance).
        result = flight.run(window_s=REFERENCE_FRAME_S)
        allowance = reference_allowance(flight, result)
    else:
        result, allowance = flight.run(), None
    runs = load_references(case, flight.data_dir, float(flight.params[2]))
    return result, compare(result, runs, allowance), runs, allowance


def case_summary(result: SimulationResult, comparison: CaseComparison) -> dict[str, JsonValue]:
    """The comparison as a JSON-able dict, with the case's title, timing and trim."""
    summary = comparison.as_dict()
    summary["title"] = result.case.title
    summary["duration_s"] = result.case.duration_s
    summary["wall_time_s"] = result.wall_time_s
    summary["real_time_factor"] = result.case.duration_s / max(result.wall_time_s, 1e-12)
    if result.trim is not None:
        trim = result.trim
        summary["trim"] = {
            "pitch_deg": trim.theta_deg,
            "throttle": trim.throttle,
            "long_stick": (trim.pilot or {}).get("long"),
            "elevator_deg": trim.surfaces.get("elevator"),
            "keas": trim.veas_kt,
        }
    return summary
