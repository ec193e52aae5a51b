"""Extraction accuracy on synthetic flight tests of every manoeuvre of the library.

Each manoeuvre is flown by the test pilot with the VISTA truth database and recorded at 50 Hz
three ways: ideal sensors (the method's own error; the records declare their rates noise-free, so
the extraction differentiates with the fourth-order stencil), the default instrumentation (noise,
bias-free, lag, quantisation, drop-outs: RMS error per coefficient and the coverage of the
extraction's 1-sigma estimate; the records declare the sensor lags, which the extraction
removes), and the default instrumentation without its lags. A fourth case extracts the default
records with their lag declarations dropped: what the pitot-static and vane lags cost when they
are not accounted for. The extraction runs with its defaults. Printed: one table per case, then
the pooled figures; the last line is one JSON object.
"""

from __future__ import annotations

import json
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from highalpha.aero import AeroModel
from highalpha.synthetic import (
    MANOEUVRES,
    SensorSuite,
    generate,
    vehicle_for,
    vista_truth_database,
)
from highalpha.synthetic.accuracy import (
    NOISE_FREE_TOLERANCE,
    extraction_accuracy,
    pooled_accuracy,
    test_point_accuracy,
)

CASES = {
    "ideal": SensorSuite.ideal(),
    "default": SensorSuite(),
    "default_without_lag": replace(SensorSuite(), lag={}),
}
#: Extracted again from the default records, the declared lags dropped.
LAG_IGNORED = "default_lag_ignored"


def main() -> None:
    truth = AeroModel(vista_truth_database())
    vehicles: dict = {}
    results: dict = {}
    ignored: list = []
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as scratch:
        for case, sensors in CASES.items():
            reports = []
            for index, (name, item) in enumerate(MANOEUVRES.items()):
                key = tuple(sorted(item.fcs.items()))
                vehicles.setdefault(key, vehicle_for(item, truth))
                point = generate(
                    truth,
                    item,
                    Path(scratch) / case / name,
                    sensors=sensors,
                    seed=100 + index,
                    flight="BENCH",
                    test_point=f"TP{index + 1:02d}",
                    vehicle=vehicles[key],
                )
                reports.append(test_point_accuracy(point))
                if case == "default":
                    record = point.record()
                    record.lag = {}
                    window = point.description["manoeuvre"]["analysis_window_s"]
                    ignored.append(
                        extraction_accuracy(
                            record,
                            point.truth(),
                            window=(float(window[0]), float(window[1])),
                            label=f"{point.label} {name} (lags ignored)",
                        )
                    )
            results[case] = reports
        results[LAG_IGNORED] = ignored
    elapsed = time.perf_counter() - started

    summary: dict = {"record_rate_hz": 50.0, "k_sigma": 2.0, "wall_time_s": round(elapsed, 1)}
    for case, reports in results.items():
        print(f"\n=== {case} sensors ===")
        for report in reports:
            print(report.table())
        pooled = pooled_accuracy(reports, label=f"{case}: all manoeuvres")
        print(pooled.table())
        entry: dict = {}
        for name, item in pooled.coefficients.items():
            entry[name] = {
                "max_error": float(f"{item.max_error:.3g}"),
                "rms_error": float(f"{item.rms_error:.3g}"),
                "median_sigma": float(f"{item.median_sigma:.3g}"),
                "coverage_2sigma": round(item.coverage, 4),
                "coverage_1sigma": round(item.coverage_1sigma, 4),
                "worst_test_point_coverage_2sigma": round(
                    min(r.coefficients[name].coverage for r in reports), 4
                ),
            }
        if case == "ideal":
            for name in entry:
                worst = {r.label: r.coefficients[name].max_error for r in reports}
                within = [label for label, v in worst.items() if v <= NOISE_FREE_TOLERANCE[name]]
                entry[name]["tolerance"] = NOISE_FREE_TOLERANCE[name]
                entry[name]["test_points_within_tolerance"] = f"{len(within)}/{len(worst)}"
        summary[case] = entry
    print(
        "\nnoise-free max |error| (all slices in the analysis windows): "
        + ", ".join(f"{k} {v['max_error']:.2g}" for k, v in summary["ideal"].items())
    )
    for case in ("default", LAG_IGNORED):
        print(
            f"{case}: RMS error "
            + ", ".join(f"{k} {v['rms_error']:.2g}" for k, v in summary[case].items())
            + "; 2-sigma coverage "
            + ", ".join(f"{k} {v['coverage_2sigma']:.3f}" for k, v in summary[case].items())
            + "; worst test point "
            + ", ".join(
                f"{k} {v['worst_test_point_coverage_2sigma']:.3f}" for k, v in summary[case].items()
            )
        )
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
