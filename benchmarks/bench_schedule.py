"""Scheduling a campaign of unequal records: guided batches with and without the items' costs.

Work items of unequal cost, like the records of a real campaign (24 items, lognormal with a
median of 60 ms and a spread of a factor 2.5, the largest 10 times the smallest; seed 3), each a
deterministic numerical loop whose length is its cost, run with ``map_batches`` on a local pool
of 2, in three orders of the items (ascending cost, the longest last; random; descending).
The peer is the same call without ``costs`` (guided batches in the items' order). For each: the
wall time (best of five), the sum of the task times and the idle share
``(2 wall - task time) / task time``. Last line: JSON.

    python benchmarks/bench_schedule.py
"""

from __future__ import annotations

import json
import time

import numpy as np

from highalpha.parallel import BatchStats, LocalPool, map_batches

ITEMS = 24
PASSES = 5


def _work(milliseconds: float) -> float:
    """About ``milliseconds`` of one core's numerical work (a fixed number of small products)."""
    a = np.full((64, 64), 0.01)
    total = 0.0
    for _ in range(int(milliseconds * 70)):  # about 14 us a product on one core here
        total += float((a @ a)[0, 0])
    return total


def main() -> None:
    rng = np.random.default_rng(3)
    costs = np.exp(rng.normal(np.log(60.0), np.log(2.5), ITEMS))
    costs = np.clip(costs, costs.max() / 10.0, None)
    orders = {
        "ascending": np.sort(costs),
        "random": costs,
        "descending": np.sort(costs)[::-1],
    }
    summary: dict[str, object] = {"bench": "schedule", "peer": "guided batches without costs"}
    with LocalPool(2) as pool:
        map_batches(_work, [5.0] * 4, pool, 1)  # the workers started and warm
        t0 = time.perf_counter()
        _work(100.0)
        print(f"100 ms of work took {1e3 * (time.perf_counter() - t0):.0f} ms here")
        for name, items in orders.items():
            for label, given in (("without costs", None), ("with costs", items.tolist())):
                best: tuple[float, BatchStats] | None = None
                for _ in range(PASSES):
                    stats = BatchStats()
                    started = time.perf_counter()
                    map_batches(_work, items.tolist(), pool, costs=given, stats=stats)
                    wall = time.perf_counter() - started
                    if best is None or wall < best[0]:
                        best = (wall, stats)
                assert best is not None
                wall, stats = best
                idle = (2 * wall - stats.task_s) / stats.task_s
                print(
                    f"{name:10s} {label:13s}: {wall:.3f} s, tasks {stats.task_s:.3f} s in "
                    f"{stats.batches} batches, idle {idle:.1%}"
                )
                key = f"{name}_{label.replace(' ', '_')}"
                summary[f"{key}_wall_s"] = round(wall, 4)
                summary[f"{key}_idle_fraction"] = round(idle, 4)
            ratio = summary[f"{name}_without_costs_wall_s"] / summary[f"{name}_with_costs_wall_s"]
            summary[f"{name}_speedup"] = round(float(ratio), 3)
            print(f"{name:10s} with costs {ratio:.2f} times as fast")
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
