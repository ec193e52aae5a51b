"""Table lookup cost: highalpha's compiled kernel against scipy's RegularGridInterpolator.

2-D (20x19), 3-D (20x19x5) and 4-D (20x19x5x4) tables with non-uniform breakpoints, 10^6 random
points of which 10% lie outside the grid, both engines on the same points in the same run.
Scalar lookups are timed as a simulation step makes them: from Python, and from compiled code.
The last line printed is one JSON object of the figures.
"""

from __future__ import annotations

import json
import time

import numba
import numpy as np
from scipy.interpolate import RegularGridInterpolator

from highalpha.tables import Breakpoints, Table, make_lookup_scratch
from highalpha.tables.lookup import lookup

N_POINTS = 1_000_000
REPEATS = 5
RNG = np.random.default_rng(2024)

ALPHA = [-20, -15, -10, -5, 0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60, 70, 80, 90]
BETA = [-30, -25, -20, -15, -10, -8, -6, -4, -2, 0, 2, 4, 6, 8, 10, 15, 20, 25, 30]
DH = [-25, -10, 0, 10, 25]
DA = [0, 5, 10, 21.5]


def best_time(function, repeats: int = REPEATS) -> float:
    """Best wall time of several calls (after one warm-up call)."""
    function()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def random_points(axes: list[np.ndarray], n: int) -> np.ndarray:
    """Points uniformly inside the grid, 10% of them pushed outside along one axis."""
    points = np.column_stack([RNG.uniform(a[0], a[-1], n) for a in axes])
    outside = RNG.random(n) < 0.10
    axis = RNG.integers(0, len(axes), n)
    for k, a in enumerate(axes):
        rows = outside & (axis == k)
        span = a[-1] - a[0]
        sign = np.where(RNG.random(rows.sum()) < 0.5, -1.0, 1.0)
        middle = 0.5 * (a[0] + a[-1])
        points[rows, k] = middle + sign * span * RNG.uniform(0.55, 0.8, rows.sum())
    return points


@numba.njit(cache=True, error_model="numpy")
def scalar_loop(ints, floats, scratch_ints, scratch_floats, alphas, betas, dhs):
    """What a compiled simulation step does: one lookup per call, inside compiled code."""
    point = np.empty(3)
    total = 0.0
    for k in range(alphas.shape[0]):
        point[0] = alphas[k]
        point[1] = betas[k]
        point[2] = dhs[k]
        value, _ = lookup(ints, floats, 0, point, 0, scratch_ints, scratch_floats)
        total += value
    return total


@numba.njit(cache=True, parallel=True, error_model="numpy")
def scalar_loop_in_parallel_region(ints, floats, scratch_ints, scratch_floats, alphas, betas, dhs):
    """The same loop inside a parallel region, as the simulation step runs."""
    total = 0.0
    for _region in numba.prange(1):
        point = np.empty(3)
        for k in range(alphas.shape[0]):
            point[0] = alphas[k]
            point[1] = betas[k]
            point[2] = dhs[k]
            value, _ = lookup(ints, floats, 0, point, 0, scratch_ints, scratch_floats)
            total += value
    return total


def main() -> None:
    threads = numba.get_num_threads()
    figures: dict[str, float | int | str] = {"bench": "tables", "points": N_POINTS}
    cases = {"2d": [ALPHA, BETA], "3d": [ALPHA, BETA, DH], "4d": [ALPHA, BETA, DH, DA]}
    print(f"numba threads: {threads} (of {numba.config.NUMBA_NUM_THREADS} available)")
    for label, grid in cases.items():
        axes_values = [np.asarray(g, dtype=float) for g in grid]
        axes = [Breakpoints(f"x{k}", a) for k, a in enumerate(axes_values)]
        values = RNG.normal(size=tuple(len(a) for a in axes_values))
        table = Table(label, axes, values)
        reference = RegularGridInterpolator(
            axes_values, values, method="linear", bounds_error=False, fill_value=None
        )
        points = random_points(axes_values, N_POINTS)
        columns = [np.ascontiguousarray(points[:, k]) for k in range(len(axes))]

        ours = best_time(lambda table=table, columns=columns: table(*columns))
        numba.set_num_threads(1)
        ours_1 = best_time(lambda table=table, columns=columns: table(*columns))
        numba.set_num_threads(threads)
        theirs = best_time(lambda reference=reference, points=points: reference(points), 3)

        inside = np.all(
            [(points[:, k] >= a[0]) & (points[:, k] <= a[-1]) for k, a in enumerate(axes_values)],
            axis=0,
        )
        difference = np.max(np.abs(table(*columns)[inside] - reference(points[inside])))
        figures[f"ns_per_point_{label}"] = round(ours / N_POINTS * 1e9, 2)
        figures[f"ns_per_point_{label}_1thread"] = round(ours_1 / N_POINTS * 1e9, 2)
        figures[f"scipy_ns_per_point_{label}"] = round(theirs / N_POINTS * 1e9, 2)
        figures[f"speedup_vs_scipy_{label}"] = round(theirs / ours, 1)
        figures[f"speedup_vs_scipy_{label}_1thread"] = round(theirs / ours_1, 1)
        figures[f"max_abs_difference_inside_{label}"] = float(difference)
        print(
            f"{label}: highalpha {ours / N_POINTS * 1e9:7.1f} ns/point ({threads} threads), "
            f"{ours_1 / N_POINTS * 1e9:7.1f} ns/point (1 thread); scipy "
            f"{theirs / N_POINTS * 1e9:7.1f} ns/point; speedup {theirs / ours:5.1f}x "
            f"({theirs / ours_1:5.1f}x single-thread); max |diff| inside {difference:.1e}"
        )

    # Scalar lookups on the 3-D table, as a simulation loop makes them.
    grid = [np.asarray(g, dtype=float) for g in cases["3d"]]
    table = Table(
        "scalar",
        [Breakpoints(f"x{k}", a) for k, a in enumerate(grid)],
        RNG.normal(size=(20, 19, 5)),
    )
    n_scalar = 200_000
    pts = random_points(grid, n_scalar)
    a, b, d = (np.ascontiguousarray(pts[:, k]) for k in range(3))
    packed = (*table.packed, *make_lookup_scratch())
    compiled = best_time(lambda: scalar_loop(*packed, a, b, d)) / n_scalar
    in_region = best_time(lambda: scalar_loop_in_parallel_region(*packed, a, b, d))
    in_region /= n_scalar
    python_calls = [(float(x), float(y), float(z)) for x, y, z in pts[:20000]]
    from_python = best_time(lambda: [table(*p) for p in python_calls], 3) / len(python_calls)
    reference = RegularGridInterpolator(grid, table.values, bounds_error=False, fill_value=None)
    scipy_scalar = best_time(lambda: [reference(p) for p in python_calls[:2000]], 3) / 2000
    figures["ns_per_scalar_call_compiled"] = round(compiled * 1e9, 1)
    figures["ns_per_scalar_call_compiled_parallel_region"] = round(in_region * 1e9, 1)
    figures["ns_per_scalar_call_python"] = round(from_python * 1e9, 1)
    figures["scipy_ns_per_scalar_call"] = round(scipy_scalar * 1e9, 1)
    figures["speedup_vs_scipy_scalar_python"] = round(scipy_scalar / from_python, 1)
    figures["threads"] = threads
    print(
        f"scalar 3-D: compiled caller {compiled * 1e9:.1f} ns/call in a plain loop, "
        f"{in_region * 1e9:.1f} ns/call in a parallel region (as the simulation step), "
        "Python caller "
        f"{from_python * 1e9:.0f} ns/call, scipy from Python {scipy_scalar * 1e9:.0f} ns/call"
    )
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
