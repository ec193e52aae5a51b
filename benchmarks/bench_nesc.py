"""NESC check cases: wall time of each case against its simulated duration (x real time).

For every case the set-up (reading and compiling the DAVE-ML models, the F-16 trim) and the run (the
compiled RK4 loop and the conversion to the NESC columns at the 0.1 s rows) are timed separately,
after one warm-up run so that numba's compilation (cached on disk) is not counted. "x real time" is
simulated seconds per wall second of the run; ``with_setup`` adds the set-up. The comparison with
the reference tools is run too (for the F-16 with the allowance of
:mod:`highalpha.validation.nesc.allowance`, whose extra runs are not timed), so the numbers belong
to a checked result.

NASA's simupy-flight (pure Python, scipy's adaptive integrators) runs these cases at about 0.2x
to 2x real time on this kind of machine; the target here is at least 50x. The last line is one
JSON object.
"""

from __future__ import annotations

import json
import time

from highalpha.validation.nesc import CASES, case_flight, compare, load_references
from highalpha.validation.nesc.allowance import reference_allowance
from highalpha.validation.nesc.compare import REFERENCE_FRAME_S

TARGET_X_REAL_TIME = 50.0


def bench_case(name: str) -> dict:
    """Time one case (best of three runs for the short ones)."""
    case = CASES[name]
    start = time.perf_counter()
    simulation = case_flight(case)
    if case.is_f16:
        simulation.trim()
    setup = time.perf_counter() - start
    simulation.run(min(case.duration_s, 1.0))  # warm-up (compiled code already cached)
    repeats = 3 if case.duration_s <= 60.0 else 1
    runs = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = simulation.run()
        runs.append(time.perf_counter() - start)
    wall = min(runs)
    references = load_references(case, simulation.data_dir, float(simulation.params[2]))
    allowance = None
    if case.is_f16:
        result = simulation.run(window_s=REFERENCE_FRAME_S)
        allowance = reference_allowance(simulation, result)
    comparison = compare(result, references, allowance)
    steps = round(case.duration_s / simulation.dt)
    return {
        "duration_s": case.duration_s,
        "step_s": simulation.dt,
        "setup_s": round(setup, 4),
        "wall_s": round(wall, 4),
        "x_real_time": round(case.duration_s / wall, 1),
        "with_setup_x_real_time": round(case.duration_s / (wall + setup), 1),
        "us_per_rk4_step": round(1e6 * wall / steps, 2),
        "passed": comparison.passed,
        "failing_columns": len(comparison.failures),
    }


def main() -> None:
    results = {}
    for name in CASES:
        results[name] = bench_case(name)
        r = results[name]
        print(
            f"case {name:5s} {r['duration_s']:6.1f} s in {r['wall_s']:7.4f} s: "
            f"{r['x_real_time']:8.1f}x real time ({r['with_setup_x_real_time']:7.1f}x with set-up "
            f"{r['setup_s']:.3f} s), {r['us_per_rk4_step']:6.2f} us/step at dt {r['step_s']} s, "
            f"{'pass' if r['passed'] else 'FAIL'} ({r['failing_columns']} columns out)"
        )
    slowest = min(results, key=lambda n: results[n]["x_real_time"])
    summary = {
        "benchmark": "nesc",
        "target_x_real_time": TARGET_X_REAL_TIME,
        "min_x_real_time": results[slowest]["x_real_time"],
        "slowest_case": slowest,
        "meets_target": all(r["x_real_time"] >= TARGET_X_REAL_TIME for r in results.values()),
        "cases": results,
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
