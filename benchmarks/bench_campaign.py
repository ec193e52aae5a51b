"""The bundled campaign's Overdrive and replays on 1 and 2 workers: local pool and LocalCluster.

For each operation and executor: wall time of a run on warmed workers (an untimed pass first
loads every kernel and the shared model in each worker; the best of three timed passes);
parallel efficiency from 1 to 2 workers of the same kind (``T1 / (2 * T2)``; a worker runs numba
on one thread); scheduling overhead as a fraction of task time (``(workers * T - sum of task
times) / sum of task times``: dispatch, pickling, gathering and the idle tail), split into the
workers' writing of large results to the spool, the calling process's own work before and after
the map (the campaign's findings, while the workers idle) and the workers' idle time inside the
map (before their first batch, between batches, after their last; from the batches' start and
end times, on the machine's clock: on a cluster of other machines these would not compare);
how much longer the same tasks took on two workers than on one (on shared cores two workers get
less than a core each); the round trip of an empty task against the mean task; the
compilations counted in the workers (numba's compile event) while warming and in the timed
passes; the workers' minor page faults per item (memory their allocator took from the system:
distributed's nannies start their workers with ``MALLOC_TRIM_THRESHOLD_`` set, which makes
every large array a fresh mapping; the cluster here keeps distributed's defaults, as a user's
would). The peer is the same work on one worker; the run in this process (numba's threads on
every core) is printed too. Last line: JSON.

    python benchmarks/bench_campaign.py [--points N] [--no-cluster]
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import statistics
import time
from collections.abc import Callable
from concurrent.futures import Executor
from typing import Any

from highalpha.aero import load_model
from highalpha.correlation.comparison import overdrive
from highalpha.parallel import BatchStats, LocalPool, SerialExecutor, map_batches
from highalpha.synthetic import bundled_campaign, load_campaign
from highalpha.validation.batch import ReplayTask, replay_records


def _timed(run: Callable[[BatchStats], Any]) -> tuple[float, BatchStats]:
    stats = BatchStats()
    started = time.perf_counter()
    result = run(stats)
    seconds = time.perf_counter() - started
    del result  # freed after the clock stops: a caller keeps what it asked for
    return seconds, stats


def _idle(stats: BatchStats) -> dict[str, float]:
    """The workers' time in the map outside their batches, summed over the workers: before
    their first batch, between batches (a batch's results returned, the next one taken) and
    after their last (idle while another finishes, and the caller's work on the last results).
    Workers that ran no batch are not seen."""
    by_worker: dict[str, list[tuple[float, float]]] = {}
    for worker, start, end in stats.spans:
        by_worker.setdefault(worker, []).append((start, end))
    before = between = after = 0.0
    for spans in by_worker.values():
        spans.sort()
        before += spans[0][0]
        between += sum(max(b[0] - a[1], 0.0) for a, b in itertools.pairwise(spans))
        after += max(stats.wall_s - spans[-1][1], 0.0)
    return {"before": before, "between": between, "after": after}


def _round_trip(executor: Executor, n: int = 20) -> float:
    """Median seconds of one empty batch submitted and returned."""
    times = []
    for _ in range(n):
        stats = BatchStats()
        map_batches(abs, [1.0], executor, 1, stats=stats)
        times.append(stats.wall_s)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=24, help="test points of the campaign")
    parser.add_argument("--no-cluster", action="store_true", help="skip the LocalCluster")
    args = parser.parse_args()
    _, points = load_campaign(bundled_campaign())
    chosen = points[: args.points]
    records = [(p.label, p.record()) for p in chosen]
    files = [(p.label, str(p.record_path)) for p in chosen]  # Overdrive reads where it runs
    model = load_model("f16")
    models = {"f16": model}
    tasks = [ReplayTask(label, record, surface_segment_s=5.0) for label, record in records]
    operations: dict[str, Callable[[Executor, BatchStats], Any]] = {
        "overdrive": lambda ex, st: overdrive(files, model, executor=ex, stats=st),
        "replays": lambda ex, st: replay_records(tasks, models, executor=ex, stats=st),
    }
    load_before = os.getloadavg()
    serial = SerialExecutor()
    for run in operations.values():  # this process's kernels: compiled once, if ever, here
        run(serial, BatchStats())
    report: dict[str, Any] = {}
    for op, run in operations.items():
        t, st = _timed(lambda st, run=run: run(serial, st))
        report[op] = {"in_process_s": t, "items": st.items}
        print(
            f"{op}: in this process (numba's threads on every core) {t:.2f} s, {st.items} records"
        )
    kinds = ["pool"] + ([] if args.no_cluster else ["cluster"])
    for kind in kinds:
        for workers in (1, 2):
            executor = _executor(kind, workers)
            try:
                trip = _round_trip(executor)
                for op, run in operations.items():
                    _, warm = _timed(lambda st, run=run, ex=executor: run(ex, st))
                    # best of three timed passes: the machine is shared
                    passes = [
                        _timed(lambda st, run=run, ex=executor: run(ex, st)) for _ in range(3)
                    ]
                    tn, sn = min(passes, key=lambda pass_: pass_[0])
                    sn.compilations = sum(st.compilations for _, st in passes)
                    mean_task = sn.task_s / max(sn.batches, 1)
                    idle = _idle(sn)
                    report[op][f"{kind}{workers}"] = {
                        "wall_s": tn,
                        "task_s": sn.task_s,
                        "overhead_fraction": (workers * tn - sn.task_s) / sn.task_s,
                        "spool_fraction": sn.spool_s / sn.task_s,
                        "outside_map_fraction": workers * (tn - sn.wall_s) / sn.task_s,
                        "before_first_fraction": idle["before"] / sn.task_s,
                        "between_batches_fraction": idle["between"] / sn.task_s,
                        "after_last_fraction": idle["after"] / sn.task_s,
                        "batches": sn.batches,
                        "round_trip_s": trip,
                        "round_trip_fraction": trip / mean_task,
                        "page_faults_per_item": sn.page_faults / max(sn.items, 1),
                        "compilations_warm_up": warm.compilations,
                        "compilations_timed": sn.compilations,
                    }
                    entry = report[op][f"{kind}{workers}"]
                    print(
                        f"{op} on {kind} of {workers}: {tn:.2f} s ({sn.task_s:.2f} s in "
                        f"{sn.batches} tasks), overhead {entry['overhead_fraction']:.1%} of task "
                        f"time (spool {entry['spool_fraction']:.1%}, outside the map "
                        f"{entry['outside_map_fraction']:.1%}; idle workers in the map: before "
                        f"their first batch {entry['before_first_fraction']:.1%}, between "
                        f"batches {entry['between_batches_fraction']:.1%}, after their last "
                        f"{entry['after_last_fraction']:.1%}), empty-task round trip "
                        f"{trip * 1e3:.1f} ms "
                        f"({entry['round_trip_fraction']:.2%} of a mean task), "
                        f"{entry['page_faults_per_item']:.0f} page faults per item, compilations "
                        f"{warm.compilations} while warming, {sn.compilations} warmed"
                    )
            finally:
                _close(executor)
    load_after = os.getloadavg()
    print(f"load average (1 min) {load_before[0]:.2f} before, {load_after[0]:.2f} after")
    summary: dict[str, Any] = {
        "bench": "campaign",
        "peer": "the same work on 1 worker of the same kind",
        "points": len(records),
        "cores": os.cpu_count(),
        "load_average_1min": [round(load_before[0], 2), round(load_after[0], 2)],
    }
    for op, entry in report.items():
        for kind in kinds:
            one, two = entry[f"{kind}1"], entry[f"{kind}2"]
            efficiency = one["wall_s"] / (2 * two["wall_s"])
            # the same tasks on shared cores: > 1 when the two workers got less than a core each
            inflation = two["task_s"] / one["task_s"]
            print(
                f"{op} on {kind}: 1 -> 2 workers {one['wall_s']:.2f} -> {two['wall_s']:.2f} s, "
                f"parallel efficiency {efficiency:.1%} (task time x{inflation:.2f} with two)"
            )
            summary[f"{op}_{kind}_efficiency"] = round(efficiency, 4)
            summary[f"{op}_{kind}_task_inflation"] = round(inflation, 4)
            summary[f"{op}_{kind}_overhead_fraction"] = round(two["overhead_fraction"], 4)
            summary[f"{op}_{kind}_spool_fraction"] = round(two["spool_fraction"], 4)
            summary[f"{op}_{kind}_outside_map_fraction"] = round(two["outside_map_fraction"], 4)
            for part in ("before_first", "between_batches", "after_last"):
                summary[f"{op}_{kind}_{part}_fraction"] = round(two[f"{part}_fraction"], 4)
            summary[f"{op}_{kind}_round_trip_fraction"] = round(two["round_trip_fraction"], 5)
            summary[f"{op}_{kind}_page_faults_per_item"] = round(two["page_faults_per_item"])
            summary[f"{op}_{kind}_compilations_warmed"] = (
                one["compilations_timed"] + two["compilations_timed"]
            )
            summary[f"{op}_{kind}_compilations_warm_up"] = (
                one["compilations_warm_up"] + two["compilations_warm_up"]
            )
    print(json.dumps(summary))


def _executor(kind: str, workers: int) -> Executor:
    if kind == "pool":
        return LocalPool(workers)  # a pool even of one: the same process boundary as of two
    import distributed  # optional: only this part of the benchmark needs it

    local = distributed.LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        host="127.0.0.1",
    )
    client = distributed.Client(local)
    executor = client.get_executor()
    executor.closing = (client, local)  # type: ignore[attr-defined]
    return executor


def _close(executor: Executor) -> None:
    executor.shutdown(wait=True)
    for item in getattr(executor, "closing", ()):
        item.close()


if __name__ == "__main__":
    main()
