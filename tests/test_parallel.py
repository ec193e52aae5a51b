"""Executors: the same results, bit for bit, serially, on a local pool and on a dask cluster.

Every batch operation computes each item with the same deterministic code in whichever process
runs it, and gathers the items in order, so the reference for a pool or a cluster is the serial
run itself and the tolerance is zero (the bytes of every float array). The cluster is a
``distributed.LocalCluster`` started and stopped here.
"""

from __future__ import annotations

import contextlib
import mmap
import multiprocessing
import os
import pickle
import platform
import shutil
import time
import types
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from highalpha.cli import app
from highalpha.correlation.comparison import OverdriveResult, overdrive
from highalpha.parallel import (
    SPOOL_RESERVE_BYTES,
    BatchError,
    BatchStats,
    ExecutorError,
    LocalPool,
    SerialExecutor,
    cluster_allocator_note,
    map_batches,
    resolve_executor,
)
from highalpha.sim import Doublet, f16, simulate_batch, trim
from highalpha.synthetic import bundled_campaign, load_campaign
from highalpha.validation.batch import ReplayTask, replay_records

distributed = pytest.importorskip("distributed")
dask = pytest.importorskip("dask")

#: Records of different manoeuvres and flights (a doublet, a sweep, a roll, a departure).
POINTS = ("F01/TP01", "F03/TP02", "F05/TP01", "F06/TP03")


def same_bits(a: object, b: object) -> bool:
    """Equal arrays, byte for byte (not allclose: -0.0 and 0.0, or NaN payloads, differ)."""
    x, y = np.ascontiguousarray(a), np.ascontiguousarray(b)
    if x.dtype != y.dtype or x.shape != y.shape:
        return False
    if x.dtype == object:
        return bool(np.array_equal(x, y))
    return bool(np.array_equal(x.view(np.uint8), y.view(np.uint8)))


def same_frames(a: pd.DataFrame, b: pd.DataFrame) -> bool:
    return list(a.columns) == list(b.columns) and all(
        same_bits(a[c].to_numpy(), b[c].to_numpy()) for c in a.columns
    )


@pytest.fixture(scope="module")
def records() -> list[tuple[str, object]]:
    _, points = load_campaign(bundled_campaign())
    chosen = {p.label: p for p in points if p.label in POINTS}
    return [(label, chosen[label].record()) for label in POINTS]


@pytest.fixture(scope="module")
def pool() -> Iterator[Executor]:
    with resolve_executor(2) as executor:
        yield executor


@contextlib.contextmanager
def _local_cluster(workers: int) -> Iterator[Executor]:
    """A LocalCluster of ``workers`` single-threaded processes on 127.0.0.1, its executor."""
    with (
        distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            host="127.0.0.1",
        ) as local,
        distributed.Client(local) as client,
    ):
        yield client.get_executor()


@pytest.fixture(scope="module")
def cluster() -> Iterator[Executor]:
    with _local_cluster(2) as executor:
        yield executor


def assert_same_overdrive(a: OverdriveResult, b: OverdriveResult) -> None:
    assert [r.id for r in a.records] == [r.id for r in b.records]
    for x, y in zip(a.records, b.records, strict=True):
        assert x.ok and y.ok, (x.error, y.error)
        assert same_frames(x.slices, y.slices), x.id
        # repr of a float is its exact value: equal text is equal bits
        assert repr({c: f.to_dict() for c, f in x.findings.items()}) == repr(
            {c: f.to_dict() for c, f in y.findings.items()}
        )
    assert repr({c: f.to_dict() for c, f in a.campaign.items()}) == repr(
        {c: f.to_dict() for c, f in b.campaign.items()}
    )


@pytest.fixture(scope="module")
def serial_overdrive(records, f16_model) -> OverdriveResult:
    return overdrive(records, f16_model, executor=SerialExecutor())


def test_overdrive_identical_on_a_local_pool(records, f16_model, serial_overdrive, pool) -> None:
    assert_same_overdrive(serial_overdrive, overdrive(records, f16_model, executor=pool))


def test_overdrive_identical_on_a_cluster(records, f16_model, serial_overdrive, cluster) -> None:
    assert_same_overdrive(serial_overdrive, overdrive(records, f16_model, executor=cluster))


@pytest.fixture(scope="module")
def tasks(records) -> list[ReplayTask]:
    # the first 10 s of each record: two segments, enough to test the gathering of results
    return [
        ReplayTask(label, record.window(None, record.time[0] + 10.0), surface_segment_s=5.0)
        for label, record in records[:3]
    ]


@pytest.fixture(scope="module")
def serial_replays(tasks, f16_model) -> list:
    return replay_records(tasks, {"f16": f16_model}, executor=SerialExecutor())


def assert_same_replays(a: list, b: list) -> None:
    assert len(a) == len(b)
    for xs, ys in zip(a, b, strict=True):
        for x, y in zip(xs, ys, strict=True):
            assert (x.test_point, x.kind, x.diverged_at) == (y.test_point, y.kind, y.diverged_at)
            assert same_frames(x.frame, y.frame), x.test_point
            assert same_frames(x.comparison, y.comparison), x.test_point


@pytest.mark.parametrize("batch_size", [1, 2])
def test_replays_identical_on_a_local_pool(
    tasks, f16_model, serial_replays, pool, batch_size
) -> None:
    replays = replay_records(tasks, {"f16": f16_model}, executor=pool, batch_size=batch_size)
    assert_same_replays(serial_replays, replays)


def test_replays_identical_on_a_cluster(tasks, f16_model, serial_replays, cluster) -> None:
    assert_same_replays(serial_replays, replay_records(tasks, {"f16": f16_model}, executor=cluster))


def test_a_failing_replay_is_one_line_naming_its_record(tasks, f16_model, pool, cluster) -> None:
    bad = [tasks[0], ReplayTask("F03/TP02", tasks[1].record, kinds=("stick",)), tasks[2]]
    for executor in (SerialExecutor(), pool, cluster):
        with pytest.raises(BatchError) as caught:
            replay_records(bad, {"f16": f16_model}, executor=executor)
        message = str(caught.value)
        assert "\n" not in message
        assert message.startswith("F03/TP02: ValueError: unknown replay kind 'stick'")


def _spread(seed: int) -> np.ndarray:
    """A work item: a seeded draw, the same wherever it runs."""
    return np.random.default_rng(seed).standard_normal(17).cumsum()


def test_map_batches_keeps_order_whatever_the_batch_size(pool) -> None:
    reference = [_spread(k) for k in range(11)]
    stats = BatchStats()
    for size in (1, 3, 11):
        got = map_batches(_spread, range(11), pool, size, stats=stats)
        assert all(same_bits(x, y) for x, y in zip(reference, got, strict=True))
        assert stats.batches == -(-11 // size) and stats.items == 11


def _finished_at(seconds: float) -> float:
    """A work item that takes ``seconds`` and says when it finished (the wall clock)."""
    time.sleep(seconds)
    return time.time()


def test_results_are_consumed_in_order_while_later_batches_run(pool) -> None:
    # the last item takes 0.6 s: the first ones are consumed long before it is done
    durations = [0.01] * 7 + [0.6]
    seen: list[tuple[int, float, float]] = []
    got = map_batches(
        _finished_at,
        durations,
        pool,
        1,
        consume=lambda index, result: seen.append((index, result, time.time())),
    )
    assert [index for index, _, _ in seen] == list(range(8))
    assert [result for _, result, _ in seen] == got
    assert seen[0][2] < got[-1] - 0.3
    # nothing after a failure, and the failure is raised
    seen.clear()
    with pytest.raises(BatchError, match="item 2"):
        map_batches(
            _fails_on_two, range(5), SerialExecutor(), 1, consume=lambda i, r: seen.append(i)
        )
    assert seen == [0, 1]


def test_stats_place_each_batch_in_the_call(pool) -> None:
    """Four batches of one 0.2 s sleep on two workers: each batch's span starts after the call
    did and ends before it returned, lasts its sleep, and both workers took some."""
    stats = BatchStats()
    called = time.perf_counter()
    map_batches(_finished_at, [0.2] * 4, pool, 1, stats=stats)
    returned = time.perf_counter() - called
    assert len(stats.spans) == 4
    for _, start, end in stats.spans:
        assert 0.0 <= start and end <= stats.wall_s <= returned
        assert 0.2 <= end - start < 1.0  # a sleep, and its spool of a few bytes
    assert len({worker for worker, _, _ in stats.spans}) == 2
    lengths = sum(end - start for _, start, end in stats.spans)
    assert lengths == pytest.approx(stats.task_s + stats.spool_s, abs=1e-9)


#: Arrays of 4 MiB, written 20 times: far above glibc's initial 128 kB mmap threshold.
_TOUCH_BYTES = 4 << 20
_TOUCHES = 20


def _touch(nbytes: int) -> float:
    """Allocate and write ``nbytes`` of float64, freed each time, ``_TOUCHES`` times."""
    total = 0.0
    for k in range(_TOUCHES):
        a = np.full(nbytes // 8, float(k))
        total += float(a[-1])
        del a
    return total


def _environ(name: str) -> str | None:
    return os.environ.get(name)


def _faults_of_touch(nbytes: int) -> int:
    """The minor page faults of :func:`_touch`, by the operating system's own count."""
    import resource

    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    _touch(nbytes)
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before


@pytest.mark.skipif(
    os.name != "posix" or "glibc" not in platform.libc_ver()[0],
    reason="glibc's allocator thresholds",
)
def test_pool_workers_reuse_memory_whatever_malloc_variables_were_inherited(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A process that started a LocalCluster has ``MALLOC_TRIM_THRESHOLD_`` in its environment
    (distributed's nannies set it). A worker that inherits it faults in every page of every
    large array it allocates; a pool's workers start without it, reuse the memory they freed,
    and ``BatchStats.page_faults`` counts what they took."""
    pages = _TOUCH_BYTES // mmap.PAGESIZE  # of one array
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "65536")
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(1, mp_context=context) as inherited:  # the reference
        assert inherited.submit(_environ, "MALLOC_TRIM_THRESHOLD_").result() == "65536"
        fresh = inherited.submit(_faults_of_touch, _TOUCH_BYTES).result()
    # every array a fresh mapping (a part of each may come as huge pages: at least a quarter
    # of its small pages are faulted in)
    assert fresh >= _TOUCHES * pages / 4
    own = LocalPool(1)
    try:
        assert own.submit(_environ, "MALLOC_TRIM_THRESHOLD_").result() is None
        stats = BatchStats()
        map_batches(_touch, [_TOUCH_BYTES], own, stats=stats)
    finally:
        own.shutdown()
    # the first array's pages and the heap's it is then taken from, then the same memory
    assert 0 < stats.page_faults <= 3 * pages and stats.page_faults < fresh / 4
    assert os.environ["MALLOC_TRIM_THRESHOLD_"] == "65536"  # this process's is left alone


def _fails_on_two(k: int) -> int:
    if k == 2:
        raise ValueError("two")
    return k


def test_default_batches_are_guided(pool) -> None:
    """Each default batch takes 1 / (2 workers) of the items left, rounded up: on two workers
    24 items go as 6, 5, 4, 3, 2, 1, 1, 1, 1; in this process (one worker) as 12, 6, 3, 2, 1."""
    reference = [_spread(k) for k in range(24)]
    stats = BatchStats()
    got = map_batches(_spread, range(24), pool, stats=stats)
    assert all(same_bits(x, y) for x, y in zip(reference, got, strict=True))
    assert stats.batches == 9 and stats.items == 24
    done: list[int] = []
    map_batches(_spread, range(24), SerialExecutor(), progress=done.append)
    sizes = np.diff([0, *done])  # the batches as they were reported done, in any order
    assert sorted(sizes.tolist(), reverse=True) == [12, 6, 3, 2, 1] and done[-1] == 24


_RAN: list[int] = []


def _noted(k: int) -> int:
    """A work item that notes, in the process that runs it, that it ran; fails from 5 on."""
    _RAN.append(k)
    if k >= 5:
        raise ValueError(f"item {k} fails")
    return 10 * k


def test_costly_items_run_first_and_come_back_in_order(pool) -> None:
    """With costs, the items run costliest first (equal costs in their order), each batch
    taking 1 / (2 workers) of the cost left; the results, ``consume`` and the error named keep
    the items' order."""
    costs = [1.0, 2.0, 6.0, 1.0, 2.0]
    seen: list[tuple[int, int]] = []
    _RAN.clear()
    got = map_batches(
        _noted, range(5), SerialExecutor(), 1, costs=costs, consume=lambda i, r: seen.append((i, r))
    )
    assert _RAN == [2, 1, 4, 0, 3]
    assert got == [0, 10, 20, 30, 40] and seen == list(enumerate(got))
    # two workers, costs 6, 2, 2, 1, 1 in the order they run (12 in all): shares 3, 1.5, 1,
    # 0.5, 0.25 of what is left take [6], [2], [2], [1], [1]; with one more of cost 2 and one
    # of 1 (15 in all): 3.75 -> [6], 2.25 -> [2, 2], 1.25 -> [2], then the 1s one by one
    stats = BatchStats()
    assert map_batches(_noted, range(5), pool, costs=costs, stats=stats) == got
    assert stats.batches == 5
    more = [*costs, 2.0, 1.0]
    assert map_batches(_noted, [0, 1, 2, 3, 4, 0, 1], pool, costs=more, stats=stats) == [
        *got,
        0,
        10,
    ]
    assert stats.batches == 6
    # item 6 (cost 9) runs first and fails, item 5 after it: the error names item 5
    seen.clear()
    with pytest.raises(BatchError, match="item 5: ValueError: item 5 fails"):
        map_batches(
            _noted,
            range(7),
            SerialExecutor(),
            1,
            costs=[1, 1, 1, 1, 1, 1, 9],
            consume=lambda i, r: seen.append((i, r)),
        )
    assert seen == [(k, 10 * k) for k in range(5)]
    with pytest.raises(ValueError, match="2 costs for 3 items"):
        map_batches(_noted, range(3), SerialExecutor(), costs=[1.0, 2.0])


def _shifted(shared: np.ndarray, k: int) -> float:
    import time

    time.sleep(0.02)  # long enough for every worker of the pool to take some items
    return float(shared[k] + k)


class _Counting(Executor):
    """Passes every task to ``inner`` and keeps the size of what it sends; claims ``workers``
    workers, whatever ``inner`` has."""

    def __init__(self, inner: Executor, workers: int) -> None:
        self.inner, self.workers, self.sent = inner, workers, []

    def submit(self, fn, /, *args, **kwargs):
        self.sent.append(len(pickle.dumps((fn, args, kwargs), protocol=pickle.HIGHEST_PROTOCOL)))
        return self.inner.submit(fn, *args, **kwargs)


@pytest.mark.parametrize(("processes", "claimed"), [(2, 2), (3, 1)])
def test_the_shared_object_travels_once_per_worker(processes: int, claimed: int) -> None:
    """A shared object of 400 kB goes with the first batch each worker can take, not with all
    24. A pool of three claiming one worker gets it with one batch: the two processes that got
    no copy answer so, and each batch they answered is sent again with it. A second call with
    the same object sends it with no batch but those sent again. The results are the same."""
    shared = np.random.default_rng(7).standard_normal(50_000)
    expected = [float(shared[k] + k) for k in range(24)]
    calls = []
    with resolve_executor(processes) as inner:
        counting = _Counting(inner, claimed)
        for _ in range(2):
            assert map_batches(_shifted, range(24), counting, 1, shared=shared) == expected
            calls.append(counting.sent)
            counting.sent = []
    for sent in calls:
        assert all(n < 1_000 for n in sent if n <= shared.nbytes)  # a digest instead
    first, second = ([n > shared.nbytes for n in sent] for sent in calls)
    resent = len(first) - 24
    if processes == claimed:
        # one worker may take batches before the other takes its first; then a few go again
        assert resent <= 8 and first.count(False) >= 16
    else:
        assert resent >= 1 and first.count(True) >= 1 + resent
    assert second.count(True) == len(second) - 24  # only with the batches sent again


def test_an_executor_that_does_not_say_its_workers_gets_it_with_every_batch() -> None:
    """An executor without a worker count (a thread pool of 6 here, on any machine) gets each
    batch with the shared object (no worker can be known to hold it), and no batch again."""
    shared = np.random.default_rng(7).standard_normal(50_000)
    with ThreadPoolExecutor(6) as threads:
        counting = _Counting(threads, 0)
        del counting.workers
        got = map_batches(_shifted, range(12), counting, 1, shared=shared)
    assert got == [float(shared[k] + k) for k in range(12)]
    assert len(counting.sent) == 12 and all(n > shared.nbytes for n in counting.sent)


def _frame_of(k: int) -> pd.DataFrame:
    """A result of 1.2 MB: a frame of seeded columns, a flag and a small array beside it."""
    rng = np.random.default_rng(k)
    frame = pd.DataFrame(rng.standard_normal((1_500, 100)), columns=[f"c{j}" for j in range(100)])
    return frame.assign(flag=rng.random(1_500) > 0.5, small=np.arange(1_500) % 7)


def _mapped(array: np.ndarray) -> bool:
    """Whether ``array``'s memory is a mapped file."""
    base: object = array
    while base is not None:
        if isinstance(base, mmap.mmap):
            return True
        base = base.obj if isinstance(base, memoryview) else getattr(base, "base", None)
    return False


def test_large_results_come_back_through_memory_files_bit_for_bit() -> None:
    """A local pool's large results come back through its folder of memory-backed files (when
    the system has one) instead of its pipe: the same bytes, writeable, aligned, and nothing
    left in the folder after the call or on disk after the pool."""
    reference = [_frame_of(k) for k in range(6)]
    with resolve_executor(2) as executor:
        spool = executor.spool
        if spool is not None:
            stats = os.statvfs(spool)
            room = stats.f_bavail * stats.f_frsize > SPOOL_RESERVE_BYTES + 10_000_000
        got = map_batches(_frame_of, range(6), executor, 2)
        left = sorted(os.listdir(spool)) if spool is not None else []
    assert all(same_frames(a, b) for a, b in zip(reference, got, strict=True))
    column = got[3]["c7"].to_numpy(copy=False)
    assert column.flags.aligned
    if spool is not None and room:
        assert _mapped(column) and not _mapped(reference[3]["c7"].to_numpy(copy=False))
    got[3].iloc[0, 7] = 5.0  # the user's to change: a private mapping of the file
    assert got[3]["c7"].iloc[0] == 5.0 and reference[3]["c7"].iloc[0] != 5.0
    if spool is not None:
        assert left == [] and not os.path.exists(spool)


def _frame_or_number(k: int) -> pd.DataFrame | int:
    """Large results (frames) and small ones (numbers) in one batch."""
    return _frame_of(k) if k % 3 else k


def test_a_batch_of_large_and_small_results_comes_back_in_order() -> None:
    """One batch, its large results in one memory file and its small ones in the pipe: every
    result in its place, the same bytes, the file gone after."""
    reference = [_frame_or_number(k) for k in range(7)]
    with resolve_executor(2) as executor:
        room = False  # a small /dev/shm (a container's) sends them all through the pipe
        if executor.spool is not None:
            stats = os.statvfs(executor.spool)
            room = stats.f_bavail * stats.f_frsize > SPOOL_RESERVE_BYTES + 10_000_000
        got = map_batches(_frame_or_number, range(7), executor, 7)
        left = sorted(os.listdir(executor.spool)) if executor.spool is not None else []
    assert left == []
    for k, (a, b) in enumerate(zip(reference, got, strict=True)):
        if k % 3:
            assert same_frames(a, b), k
        else:
            assert a == b, k
    if room:
        columns = [got[k]["c0"].to_numpy(copy=False) for k in (1, 2, 4, 5)]
        assert all(_mapped(c) and c.flags.aligned for c in columns)


def test_results_go_through_the_pipe_when_the_memory_files_cannot_be_written() -> None:
    """The folder gone (a full or cleaned ``/dev/shm``): the same results, through the pipe."""
    reference = [_frame_of(k) for k in range(3)]
    with resolve_executor(2) as executor:
        if executor.spool is None:
            pytest.skip("no memory-backed folder on this system")
        shutil.rmtree(executor.spool)
        got = map_batches(_frame_of, range(3), executor, 1)
    assert all(same_frames(a, b) for a, b in zip(reference, got, strict=True))


def test_results_are_read_when_they_cannot_be_mapped(monkeypatch) -> None:
    """Out of mappings (``mmap`` failing in this process): the same results, read instead."""

    def no_more(*args: object, **kwargs: object) -> mmap.mmap:
        raise OSError(12, "Cannot allocate memory")

    reference = [_frame_of(k) for k in range(3)]
    with resolve_executor(2) as executor:
        if executor.spool is None:
            pytest.skip("no memory-backed folder on this system")
        monkeypatch.setattr(mmap, "mmap", no_more)
        got = map_batches(_frame_of, range(3), executor, 1)
        monkeypatch.undo()
        left = os.listdir(executor.spool)
    assert all(same_frames(a, b) for a, b in zip(reference, got, strict=True))
    assert left == [] and not _mapped(got[1]["c7"].to_numpy(copy=False))


def test_executor_choices_are_checked() -> None:
    assert isinstance(resolve_executor(1), SerialExecutor)
    for bad in (0, -2):
        with pytest.raises(ExecutorError, match="--workers must be a whole number >= 1"):
            resolve_executor(bad)
    with pytest.raises(ExecutorError, match="not both"):
        resolve_executor(2, "tcp://127.0.0.1:1")


def test_an_unreachable_scheduler_is_one_line(monkeypatch, tmp_path) -> None:
    monkeypatch.setattr("highalpha.parallel.CONNECT_TIMEOUT_S", 2.0)
    record = bundled_campaign() / "F01" / "TP01" / "record.parquet"
    out = tmp_path / "report"
    result = CliRunner().invoke(
        app, ["overdrive", str(record), "--out", str(out), "--scheduler", "tcp://127.0.0.1:1"]
    )
    assert result.exit_code == 1
    lines = result.output.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("highalpha: error: cannot reach the dask scheduler at tcp://")
    assert not out.exists()


def test_a_cluster_whose_workers_set_malloc_thresholds_gets_a_note(
    cluster, pool, tmp_path, monkeypatch
) -> None:
    """distributed's nannies start their workers with ``MALLOC_TRIM_THRESHOLD_`` (its
    configuration says the value); a command run on such a cluster says so in one line on
    stderr and does its work; a cluster started without it, a pool and this process get none."""
    default = dask.config.get("distributed.nanny.pre-spawn-environ")["MALLOC_TRIM_THRESHOLD_"]
    note = cluster_allocator_note(cluster)
    assert note is not None
    setting = f"MALLOC_TRIM_THRESHOLD_={default}"
    assert note.startswith(f"2 of the cluster's 2 workers run with {setting} ")
    assert cluster_allocator_note(pool) is None
    assert cluster_allocator_note(SerialExecutor()) is None
    record = bundled_campaign() / "F01" / "TP01" / "record.parquet"
    address = cluster._client.scheduler.address
    out = tmp_path / "report"
    result = CliRunner().invoke(
        app, ["overdrive", str(record), "--out", str(out), "--no-png", "--scheduler", address]
    )
    assert result.exit_code == 0, result.output
    notes = [line for line in result.output.splitlines() if line.startswith("highalpha: note:")]
    assert notes == [f"highalpha: note: {note}"]
    assert any(out.iterdir())  # the report
    # without it: nothing to say (this process's own copy, left by the nannies, removed too)
    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    with (
        dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}),
        _local_cluster(1) as without,
    ):
        assert cluster_allocator_note(without) is None


def test_batch_simulation_identical_on_a_pool_and_a_cluster(f16_model, pool, cluster) -> None:
    vehicle = f16(aero=f16_model)
    start = trim(vehicle, 10_000.0, 650.0)
    vehicles = [vehicle, vehicle.with_mass(weight=24_000.0), vehicle.with_fcs(roll_on=False)]
    vehicles = vehicles * 2 + [vehicle]
    inputs = [
        Doublet("pitch_force", 0.5, width=0.5, amplitude=20.0),
        Doublet("roll_force", 1.0, width=0.4, amplitude=25.0),
    ]
    reference = simulate_batch(vehicles, start, inputs, duration=2.0, components=True)
    for executor in (pool, cluster):
        batch = simulate_batch(
            vehicles, start, inputs, duration=2.0, components=True, executor=executor
        )
        assert len(batch) == len(reference)
        for k, (a, b) in enumerate(zip(reference, batch, strict=True)):
            assert same_frames(a.frame, b.frame), k
            assert b.metadata["batch_index"] == k and b.metadata["batch_size"] == len(vehicles)


_KERNELS = """
import numba

@numba.njit
def inner(x):
    return 2.0 * x

@numba.njit
def outer(x):
    return inner(x) + 1.0
"""


def _compile_a_kernel(k: int) -> float:
    """A kernel the worker has never seen (a new module per item): one outermost compilation."""
    module = types.ModuleType(f"highalpha._worker_case_{k}")
    exec(compile(_KERNELS, f"<case {k}>", "exec"), module.__dict__)
    return module.outer(float(k))


@pytest.mark.parametrize("where", ["serial", "pool"])
def test_compilations_in_the_workers_are_counted(where: str, pool: Executor) -> None:
    """BatchStats counts what the workers compile (two new kernels: two), so the zero of a
    warmed worker is a measurement."""
    stats = BatchStats()
    executor = SerialExecutor() if where == "serial" else pool
    assert map_batches(_compile_a_kernel, [3, 4], executor, 1, stats=stats) == [7.0, 9.0]
    assert stats.compilations == 2


def _stamped(k: int) -> tuple[float, float]:
    import time

    started = time.time()
    time.sleep(0.2)
    return started, time.time()


def test_on_a_cold_cache_one_item_goes_first_alone(pool: Executor) -> None:
    """A kernel not in the cache (any worker would compile it) holds the other items back
    until the first is done: two workers do not compile the same kernels side by side."""
    missing = ("highalpha.no_such_module.kernel",)
    stamps = map_batches(_stamped, range(5), pool, 1, kernels=missing)
    first_done = stamps[0][1]
    assert all(started >= first_done for started, _ in stamps[1:])
    stats = BatchStats()
    assert len(map_batches(_stamped, range(5), pool, 2, kernels=missing, stats=stats)) == 5
    assert stats.batches == 3  # the first item alone, then batches of 2 from the second
