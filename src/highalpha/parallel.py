"""Executors for every batch operation: serial, a local process pool, or a dask cluster.

:func:`resolve_executor` turns the command line's ``--workers N`` / ``--scheduler ADDRESS`` into
a :class:`concurrent.futures.Executor`; :func:`map_batches` submits a function over many items
in batches (one task per batch, not per item), keeps the items' order and names the item whose
work failed.

Items and the ``shared`` object travel by pickle, so they are plain data (paths, arrays,
records, models), never open files or closures. ``shared`` (a model, settings) is pickled once
per call and travels with only the first batch each worker can take (megabytes through a pipe
cost milliseconds each time); each worker unpickles it once and keeps it, keyed by its digest,
for every batch of that call and of later calls with the same object (which send it to no
worker known to hold it). A worker that gets a batch without it and does not hold it answers
so, and the batch is sent again with it.

Workers run compiled kernels from numba's file cache (``cache=True``, beside the sources): a
worker loads them on its first batch and never compiles again unless the cache misses. Every
batch counts the compilations that happened while it ran (numba's ``numba:compile`` event,
which fires only when a kernel is compiled, not when it is loaded from the cache), so a warmed
worker can be shown to compile nothing (:class:`BatchStats`).

Local pools start their workers with ``spawn``: ``fork`` would copy a parent whose numba
threading layer (workqueue or OpenMP) may already run threads, and a forked child inherits
their locks held, which can deadlock it; ``forkserver`` children inherit the environment of
whenever its server first started, and a worker needs its own (below). Inside a worker numba
runs one thread, and OpenBLAS, MKL and OpenMP are started with one (their thread counts are
read from the environment when they load): the workers already occupy the cores, and two
workers' BLAS threads spinning against each other made the replays' least squares 2.5 times
slower (docs/validation/scale.md).
"""

from __future__ import annotations

import atexit
import collections
import contextlib
import hashlib
import itertools
import mmap
import multiprocessing
import os
import pickle
import shutil
import sys
import tempfile
import threading
import time
import traceback
import weakref
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Generic, ParamSpec, TextIO, TypeVar

import numba

try:
    import resource  # Unix only
except ImportError:  # pragma: no cover - Windows
    resource = None

from highalpha import compilation

if TYPE_CHECKING:  # dask's distributed is optional
    from distributed import Client

__all__ = [
    "BatchError",
    "BatchStats",
    "ExecutorError",
    "LocalPool",
    "SerialExecutor",
    "default_executor",
    "default_workers",
    "executor_scope",
    "executor_workers",
    "map_batches",
    "progress_lines",
    "resolve_executor",
]

T = TypeVar("T")
R = TypeVar("R")
P = ParamSpec("P")
S = TypeVar("S")

#: Seconds to wait for a dask scheduler to answer before giving up.
CONNECT_TIMEOUT_S = 10.0


class ExecutorError(ValueError):
    """An executor that cannot be made (bad worker count, missing package, no scheduler)."""


class BatchError(ValueError):
    """An item whose work failed in a worker; the message names the item, ``detail`` has the
    worker's traceback."""

    def __init__(self, message: str, detail: str = "") -> None:
        super().__init__(message)
        self.detail = detail


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # not every platform has affinity
        return os.cpu_count() or 1


class SerialExecutor(Executor):
    """Runs every task at once in the calling process (``--workers 1``): no pickling, no pool."""

    workers = 1

    def submit(self, fn: Callable[P, R], /, *args: P.args, **kwargs: P.kwargs) -> Future[R]:
        """Run ``fn(*args, **kwargs)`` now; the future holds its result or its exception."""
        future: Future[R] = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as error:  # the future carries it, as a pool's would
            future.set_exception(error)
        return future


#: The environment a local pool's worker starts with (None: unset). The numerical libraries'
#: thread counts are read when they load, so they are set here (as dask's workers do). glibc's
#: static allocator thresholds are unset: any of them turns off its dynamic mmap threshold, so
#: that every array above 128 kB is a fresh mapping, its pages faulted in and zeroed at each
#: use (about 23 times the page faults of an Overdrive record; ``docs/validation/scale.md``). A
#: process that started a ``distributed.LocalCluster`` has ``MALLOC_TRIM_THRESHOLD_`` in its
#: environment afterwards (its nannies set it for their workers and leave it).
WORKER_ENVIRONMENT: dict[str, str | None] = {
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
}
#: glibc's static allocator thresholds (each turns its dynamic mmap threshold off).
ALLOCATOR_VARIABLES = (
    "MALLOC_TRIM_THRESHOLD_",
    "MALLOC_MMAP_THRESHOLD_",
    "MALLOC_TOP_PAD_",
    "MALLOC_MMAP_MAX_",
)
WORKER_ENVIRONMENT.update(dict.fromkeys(ALLOCATOR_VARIABLES))


def _allocator_settings() -> dict[str, str]:
    """The glibc allocator thresholds this process's environment sets."""
    return {name: os.environ[name] for name in ALLOCATOR_VARIABLES if name in os.environ}


def cluster_allocator_note(executor: Executor) -> str | None:
    """One line when a dask cluster's workers run with static glibc allocator thresholds
    (distributed's nannies set ``MALLOC_TRIM_THRESHOLD_=65536`` by default), which makes every
    large array of highalpha's work a fresh mapping; None for any other executor, or when no
    worker has them (or the workers cannot be asked)."""
    client = _client_of(executor)
    if client is None or not hasattr(client, "run"):
        return None
    try:
        answers = client.run(_allocator_settings)
    except Exception:  # a worker gone or a cluster that refuses: no note
        return None
    settings = sorted({f"{k}={v}" for answer in answers.values() for k, v in answer.items()})
    if not settings:
        return None
    with_them = sum(1 for answer in answers.values() if answer)
    return (
        f"{with_them} of the cluster's {len(answers)} workers run with {', '.join(settings)} "
        "(distributed sets MALLOC_TRIM_THRESHOLD_=65536 by default): every large array is a "
        "fresh mapping and tasks take up to 1.7 times as long; the README says how to unset it"
    )


def _set_environment(values: dict[str, str | None]) -> None:
    for name, value in values.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value


@contextlib.contextmanager
def _environment(values: dict[str, str | None]) -> Iterator[None]:
    saved = {name: os.environ.get(name) for name in values}
    _set_environment(values)
    try:
        yield
    finally:
        _set_environment(saved)


#: Where a local pool's workers leave large results: memory-backed files, when the system has
#: them (Linux's ``/dev/shm``); elsewhere results go through the pool's pipe.
SPOOL_ROOT = Path("/dev/shm")


class LocalPool(ProcessPoolExecutor):
    """A pool of ``workers`` processes, spawned with single-threaded numerical libraries and
    glibc's dynamic allocator thresholds.

    The workers start at once (one empty task each), so that they take
    :data:`WORKER_ENVIRONMENT`; this process's environment is restored after.

    Results of more than :data:`SPOOL_MIN_BYTES` of arrays come back through a folder of
    memory-backed files (:data:`SPOOL_ROOT`) instead of the pool's pipe: the worker writes the
    arrays' bytes once and takes its next batch, and this process maps the file, instead of the
    bytes being copied into a pickle, through the pipe in small pieces and out again while the
    worker waits. The folder is removed when the pool shuts down. Results that would leave less
    than :data:`SPOOL_RESERVE_BYTES` free there go through the pipe.
    """

    def __init__(self, workers: int) -> None:
        super().__init__(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
        self.workers = workers
        self.start_method = "spawn"
        self.spool: str | None = None
        if SPOOL_ROOT.is_dir() and os.access(SPOOL_ROOT, os.W_OK):
            with contextlib.suppress(OSError):  # no folder: the pipe
                self.spool = tempfile.mkdtemp(prefix="highalpha-pool-", dir=SPOOL_ROOT)
                self._remove_spool = weakref.finalize(self, shutil.rmtree, self.spool, True)
        # a spawn pool starts a worker per task submitted while none is idle: one empty task
        # per worker starts them all now, inside the environment
        with _environment(WORKER_ENVIRONMENT):
            started = [self.submit(int) for _ in range(workers)]
        for future in started:
            future.result()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Stop the workers and remove the folder of their results."""
        super().shutdown(wait=wait, cancel_futures=cancel_futures)
        if self.spool is not None:
            self._remove_spool()


class _ClientExecutor(Executor):
    """A dask ``distributed`` client's executor that closes the client when shut down."""

    def __init__(self, client: Client) -> None:
        self.client = client
        self._executor = client.get_executor()
        self.workers = max(sum(client.nthreads().values()), 1)

    def submit(self, fn: Callable[P, R], /, *args: P.args, **kwargs: P.kwargs) -> Future[R]:
        """Submit to the cluster."""
        return self._executor.submit(fn, *args, **kwargs)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Stop using the cluster and close the connection (the cluster keeps running)."""
        self._executor.shutdown(wait=wait)
        self.client.close()


def resolve_executor(workers: int | None = None, scheduler: str | None = None) -> Executor:
    """The executor of ``--workers N`` / ``--scheduler ADDRESS``.

    Parameters
    ----------
    workers
        None: a local process pool with one worker per core; 1: run in this process, item by
        item; N > 1: a local process pool of N workers.
    scheduler
        Address of a running dask ``distributed`` scheduler (``tcp://host:8786``); its workers
        do the work. Needs the optional ``distributed`` package.

    Raises
    ------
    ExecutorError
        Both given, a worker count below 1, ``distributed`` not installed, or a scheduler that
        does not answer.
    """
    if scheduler is not None:
        if workers is not None:
            raise ExecutorError("give --workers or --scheduler, not both")
        try:
            import distributed  # optional: only a cluster run needs it
        except ImportError:
            raise ExecutorError(
                "--scheduler needs the dask distributed package "
                "(pip install 'highalpha[distributed]')"
            ) from None
        try:
            client = distributed.Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as error:
            line = str(error).splitlines()[0] if str(error) else type(error).__name__
            raise ExecutorError(f"cannot reach the dask scheduler at {scheduler}: {line}") from None
        return _ClientExecutor(client)
    if workers is None:
        workers = default_workers()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ExecutorError(f"--workers must be a whole number >= 1, got {workers!r}")
    return SerialExecutor() if workers == 1 else LocalPool(workers)


_DEFAULT_POOL: LocalPool | None = None
_IN_WORKER = False  # set in a pool's worker: work it starts runs in that worker, never nested
_POOL_LOCK = threading.Lock()


def default_executor() -> Executor:
    """The process-wide default: one local pool of a worker per core, started on first use and
    kept (its workers stay warm: compiled kernels and shared models loaded once) until exit; in
    a worker, or on a one-core machine, the calling process itself."""
    global _DEFAULT_POOL
    if _IN_WORKER or default_workers() == 1:
        return SerialExecutor()
    with _POOL_LOCK:
        if _DEFAULT_POOL is None or getattr(_DEFAULT_POOL, "_broken", False):
            _DEFAULT_POOL = LocalPool(default_workers())
            atexit.register(_DEFAULT_POOL.shutdown, wait=False, cancel_futures=True)
        return _DEFAULT_POOL


@contextlib.contextmanager
def executor_scope(executor: Executor | None, workers: int | None = None) -> Iterator[Executor]:
    """``with executor_scope(executor, workers) as pool``: the given executor (left running),
    the process-wide :func:`default_executor` when neither is given, or one made by
    :func:`resolve_executor` for the block and shut down after it."""
    if executor is not None:
        yield executor
        return
    if workers is None:
        yield default_executor()
        return
    made = resolve_executor(workers)
    try:
        yield made
    finally:
        made.shutdown(wait=True)


def executor_workers(executor: Executor) -> int:
    """How many tasks ``executor`` runs at once (the machine's cores when it does not say)."""
    return _stated_workers(executor) or default_workers()


def _stated_workers(executor: Executor) -> int | None:
    """How many tasks ``executor`` says it runs at once (None: it does not say)."""
    workers = getattr(executor, "workers", None)
    if isinstance(workers, int) and workers >= 1:
        return workers
    client = _client_of(executor)
    if client is not None:
        return max(sum(client.nthreads().values()), 1)
    return None


def _client_of(executor: Executor) -> Client | None:
    """The dask client behind ``executor``: this module's (``client``) or distributed's own
    ClientExecutor (``_client``); None for any other executor."""
    return getattr(executor, "client", None) or getattr(executor, "_client", None)


def progress_lines(
    label: str, total: int, stream: TextIO | None = None, after_s: float = 2.0
) -> Callable[[int], None]:
    """A ``progress`` callback for :func:`map_batches` that prints ``label: k of total done``
    (one line per finished batch, on stderr unless told), for logs and CI as for terminals.

    Lines start once the work has run ``after_s`` seconds: a quick run (or one refused at
    once) prints nothing but its result."""
    started = time.perf_counter()

    def line(done: int) -> None:
        if time.perf_counter() - started >= after_s:
            print(f"{label}: {done} of {total} done", file=stream or sys.stderr, flush=True)

    return line


@dataclass
class BatchStats:
    """What a :func:`map_batches` call measured (filled in place when passed)."""

    items: int = 0
    batches: int = 0
    wall_s: float = 0.0
    #: Seconds the workers spent in the function, summed over batches.
    task_s: float = 0.0
    #: Kernel compilations in the workers while the batches ran (0 on warmed workers).
    compilations: int = 0
    #: Seconds each batch spent in its worker, in batch order.
    batch_s: list[float] = field(default_factory=list)
    #: Seconds the workers spent writing large results to the spool (after ``task_s``).
    spool_s: float = 0.0
    #: Minor page faults in the workers while their batches ran (Unix; 0 elsewhere): memory
    #: the allocator took from the system, each page zeroed (by the worker's process, all its
    #: threads). Hundreds per bundled Overdrive record once the allocator reuses its memory;
    #: thousands when it returns every large array to the system.
    page_faults: int = 0
    #: Per batch, in batch order: the worker that ran it, and when its work started and when
    #: its results were written (after the spool), in seconds from the start of the call on
    #: ``time.perf_counter``'s clock (system-wide on Linux: comparable for workers on this
    #: machine, not for a cluster's on others).
    spans: list[tuple[str, float, float]] = field(default_factory=list)


_SHARED: dict[str, object] = {}
#: This process, as a worker: told apart from every other process of a pool or a cluster.
_WORKER = f"{os.getpid()}-{os.urandom(8).hex()}"


def _page_faults() -> int:
    """Minor page faults of this process so far (0 where the system does not count them)."""
    if resource is None:
        return 0
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt


def _compilations() -> int:
    """Kernels compiled in this process so far (a kernel loaded from the cache is none)."""
    return len(compilation.compilations())


def _shared_object(key: str, payload: bytes | None) -> object:
    if not key:
        return None
    if key not in _SHARED:
        _SHARED.clear()  # one call's shared object at a time: a model is megabytes
        _SHARED[key] = pickle.loads(payload)
    return _SHARED[key]


#: Results with fewer bytes of arrays than this travel inside the pickle.
SPOOL_MIN_BYTES = 1 << 18
#: Smaller arrays stay inside the pickle (a mapped array costs more than copying a small one).
SPOOL_MIN_ARRAY_BYTES = 1 << 14
#: Memory the spool leaves free in its folder's file system: a result that would leave less
#: goes through the pipe (a container's 64 MB ``/dev/shm`` is never used; the mapped results
#: hold their pages for as long as they live).
SPOOL_RESERVE_BYTES = 1 << 30
_SPOOLED = itertools.count()


@dataclass
class _Spooled:
    """A result its worker left in a file, with the batch's other large results: where in the
    file its pickle (without the arrays' bytes) and each of its arrays' bytes are, as
    ``(offset, size)``; every piece starts at a multiple of 64 bytes (the arrays are aligned)."""

    path: str
    head: tuple[int, int]
    buffers: list[tuple[int, int]]


def _spooled(results: list[object], folder: str) -> list[object]:
    """``results``, each that holds enough array bytes replaced by a :class:`_Spooled` of it in
    one file of ``folder`` (one file per batch; a failed write sends them all through the
    pipe)."""
    pieces: list[tuple[int, list[bytes | memoryview]]] = []  # result, its head and arrays
    raws: list[memoryview] = []  # the arrays of the result being pickled

    def large(buffer: pickle.PickleBuffer) -> bool:  # False: out of the pickle, in the file
        raw = buffer.raw()
        if raw.nbytes < SPOOL_MIN_ARRAY_BYTES:
            return True
        raws.append(raw)
        return False

    for k, result in enumerate(results):
        raws.clear()
        try:
            head = pickle.dumps(result, protocol=5, buffer_callback=large)
        except Exception:  # what only the pool's own pickler can take goes through the pipe
            continue
        if sum(raw.nbytes for raw in raws) >= SPOOL_MIN_BYTES:
            pieces.append((k, [head, *raws]))
    if not pieces:
        return results
    size = sum(memoryview(p).nbytes + 64 for _, parts in pieces for p in parts)
    try:
        folder_stats = os.statvfs(folder)
    except OSError:
        return results
    if folder_stats.f_bavail * folder_stats.f_frsize - size < SPOOL_RESERVE_BYTES:
        return results  # others need that memory too (a browser's shared memory, say)
    path = os.path.join(folder, f"{_WORKER}-{next(_SPOOLED)}")
    spooled = list(results)
    offset = 0
    try:
        with open(path, "wb") as file:
            for k, parts in pieces:
                places = []
                for part in parts:
                    nbytes = memoryview(part).nbytes
                    file.write(part)
                    file.write(bytes(-nbytes % 64))
                    places.append((offset, nbytes))
                    offset += nbytes + (-nbytes % 64)
                spooled[k] = _Spooled(path, places[0], places[1:])
    except OSError:  # the folder is full or gone: the pipe still works
        with contextlib.suppress(OSError):
            os.unlink(path)
        return results
    return spooled


def _mapped(path: str) -> memoryview:
    """A batch's spool file on a private (writeable) mapping, the file then removed: the
    memory goes when the last array of the batch's results does."""
    with open(path, "rb") as file:
        try:
            data: mmap.mmap | bytearray = mmap.mmap(file.fileno(), 0, access=mmap.ACCESS_COPY)
        except OSError:  # out of mappings (tens of thousands of results alive): read it
            data = bytearray(os.fstat(file.fileno()).st_size)
            file.readinto(data)
    os.unlink(path)
    return memoryview(data)


def _unspooled(results: list[object]) -> list[object]:
    """A batch's results as its worker returned them, the spooled ones read from their file
    (mapped once)."""
    files: dict[str, memoryview] = {}
    out = []
    for result in results:
        if isinstance(result, _Spooled):
            if result.path not in files:
                files[result.path] = _mapped(result.path)
            whole = files[result.path]
            views = [whole[offset : offset + size] for offset, size in result.buffers]
            offset, size = result.head
            result = pickle.loads(whole[offset : offset + size], buffers=views)
        out.append(result)
    return out


@dataclass
class _Outcome(Generic[R]):
    results: list[R]
    failed: tuple[int, str, str] | None  # position in the batch, one line, traceback
    seconds: float
    compilations: int
    #: The batch came without the shared object, which this worker does not hold: send it.
    missing: bool = False
    #: The process that ran the batch (one per process, whatever the executor calls it).
    worker: str = ""
    #: Seconds spent writing the results to the spool.
    spool_s: float = 0.0
    #: When the batch's work started, on the worker's ``time.perf_counter`` clock.
    started_at: float = 0.0
    #: Minor page faults of the worker's process while the batch ran.
    page_faults: int = 0


def _run_batch(
    fn: Callable[..., R],
    items: Sequence[object],
    key: str,
    payload: bytes | None,
    in_process: bool,
    spool: str | None = None,
) -> _Outcome[R]:
    """One batch in a worker: ``fn`` over its items until one fails (``key`` non-empty: with
    the shared object of that digest, ``payload`` its pickle or None if not sent; ``spool``:
    the folder for large results)."""
    global _IN_WORKER
    if key and payload is None and not in_process and key not in _SHARED:
        return _Outcome([], None, 0.0, 0, missing=True, worker=_WORKER)
    compiled_before = _compilations()
    if not in_process:
        _IN_WORKER = True
        numba.set_num_threads(1)  # per thread in numba; the pool's workers fill the cores
    faults_before = _page_faults()
    started = time.perf_counter()
    shared = payload if in_process else _shared_object(key, payload)
    results: list[R] = []
    failed = None
    for k, item in enumerate(items):
        try:
            results.append(fn(item) if shared is None else fn(shared, item))
        except Exception as error:
            line = str(error).splitlines()[0] if str(error) else ""
            failed = (k, f"{type(error).__name__}: {line}".rstrip(": "), traceback.format_exc())
            break
    ended = time.perf_counter()
    faults = _page_faults() - faults_before
    if spool is not None:
        results = _spooled(results, spool)
    spooled = time.perf_counter() - ended
    compiled = _compilations() - compiled_before
    return _Outcome(
        results,
        failed,
        ended - started,
        compiled,
        worker=_WORKER,
        spool_s=spooled,
        started_at=started,
        page_faults=faults,
    )


#: Per executor, the digest of the last shared object it was sent and the workers that hold it.
_HOLDERS: weakref.WeakKeyDictionary[Executor, tuple[str, frozenset[str]]] = (
    weakref.WeakKeyDictionary()
)


def _known_holders(executor: Executor, key: str) -> set[str]:
    """The workers of ``executor`` known to hold the shared object of digest ``key`` (from an
    earlier call: a later call with the same model sends it to none of them again)."""
    try:
        known_key, known = _HOLDERS.get(executor, ("", frozenset()))
    except TypeError:  # an executor without weak references: nothing is known
        return set()
    return set(known) if key and known_key == key else set()


def _remember_holders(executor: Executor, key: str, holders: set[str]) -> None:
    if key:
        with contextlib.suppress(TypeError):
            _HOLDERS[executor] = (key, frozenset(holders))


def _batch_starts(
    n: int, workers: int, batch_size: int | None, alone: int, costs: Sequence[float] | None = None
) -> list[int]:
    """Where each batch of ``n`` items starts: ``alone`` items first, one per batch, then
    batches of ``batch_size``, or (None) guided: each batch takes ``1 / (2 workers)`` of the
    work left (of the items, or with ``costs``, one per item in the order they run, of their
    cost), at least one item, so the first batches are large (few round trips) and the last
    ones single items (the workers finish together instead of one waiting for another's last
    batch)."""
    starts = list(range(min(alone, n)))
    start = len(starts)
    left = [0.0, *itertools.accumulate(reversed(costs or []))][::-1]  # the cost from each on
    while start < n:
        starts.append(start)
        if batch_size is not None:
            size = batch_size
        elif costs is None or not left[start] > 0:
            size = -(-(n - start) // (2 * workers))
        else:  # the fewest items whose cost reaches the share (equal costs: the rule above)
            share = left[start] / (2 * workers) * (1.0 - 1e-12)
            size = 1
            while start + size < n and left[start] - left[start + size] < share:
                size += 1
        start += size
    return starts


def map_batches(
    fn: Callable[..., R],
    items: Iterable[T],
    executor: Executor,
    batch_size: int | None = None,
    *,
    shared: object = None,
    names: Sequence[str] | None = None,
    progress: Callable[[int], None] | None = None,
    stats: BatchStats | None = None,
    kernels: Sequence[str] = (),
    consume: Callable[[int, R], None] | None = None,
    costs: Sequence[float] | None = None,
) -> list[R]:
    """``[fn(item) for item in items]`` (``fn(shared, item)`` with ``shared``) on ``executor``.

    Parameters
    ----------
    fn
        A module-level function (workers import it by name).
    items
        Picklable work items (paths, plain data).
    executor
        Where the batches run (:func:`resolve_executor`).
    batch_size
        Items per task (default: guided, from ``1 / (2 workers)`` of the items down to single
        items at the end, so that no worker waits for another's last batch).
    shared
        One picklable object every call gets first (a model): sent with each batch, unpickled
        once per worker.
    names
        Names of the items for error messages (default: ``item K``).
    progress
        Called with the number of items done each time a batch finishes.
    stats
        Filled with the call's measurements.
    kernels
        Kernels ``fn`` compiles (``module.qualname``): when one is not in numba's cache, the
        first item runs alone before the others are sent, so that the workers do not all
        compile them at the same time.
    consume
        Called as ``consume(index, result)`` for each result in the items' order, as soon as
        every result before it is in, while later batches still run (a campaign's sums are
        merged as the records come in); none after an item that raised.
    costs
        Each item's expected work (a record's size, say): the items run costliest first, so
        that the last batches hold the cheapest and the workers finish close together (longest
        processing time first). The results and ``consume`` keep the items' order.

    Returns
    -------
    list
        The results in the items' order.

    Raises
    ------
    BatchError
        The first item (in order) whose work raised: ``"NAME: ErrorType: first line"``.
    """
    given = list(items)
    if names is not None and len(names) != len(given):
        raise ValueError(f"{len(names)} names for {len(given)} items")
    if costs is not None and len(costs) != len(given):
        raise ValueError(f"{len(costs)} costs for {len(given)} items")
    label = list(names) if names is not None else [f"item {k}" for k in range(len(given))]
    # the order the items run in: work[i] is given[order[i]]
    order = list(range(len(given)))
    if costs is not None:
        order.sort(key=lambda k: -float(costs[k]))  # stable: equal costs keep their order
    work = [given[k] for k in order]
    started = time.perf_counter()
    if batch_size is not None and batch_size < 1:
        raise ValueError(f"batch_size must be >= 1, got {batch_size}")
    in_process = isinstance(executor, SerialExecutor)
    if shared is None or in_process:
        key, payload = "", shared
    else:
        payload = pickle.dumps(shared, protocol=pickle.HIGHEST_PROTOCOL)
        key = hashlib.sha256(payload).hexdigest()
    stated = _stated_workers(executor)  # asks a cluster's scheduler: once
    workers = stated or default_workers()
    cold = not in_process and len(work) > 1 and bool(kernels) and workers > 1
    cold = cold and not all(compilation.kernel_cached(k) for k in kernels)
    # On a cold cache every worker would compile the same kernels at once: one item goes
    # first, alone, and the others load what it left in the cache.
    ordered = None if costs is None else [float(costs[k]) for k in order]
    starts = _batch_starts(len(work), workers, batch_size, 1 if cold else 0, ordered)
    stops = [*starts[1:], len(work)]

    # The shared object goes with a batch until every worker is known to hold it (or one is
    # on its way to each). Until then at most two batches per worker are in flight: a worker
    # without it answers a batch without it at once and would otherwise run through the whole
    # queue; after, every batch may be queued (a pause of this process does not idle the
    # workers). An executor that does not say how many workers it has gets every batch at once,
    # each with the shared object.
    holders = _known_holders(executor, key)
    spool = executor.spool if isinstance(executor, LocalPool) else None  # one machine
    pending: dict[Future[_Outcome[R]], tuple[int, bool]] = {}

    def room() -> bool:
        if not key or stated is None or len(holders) >= workers:
            return True
        return len(pending) < 2 * workers

    def submit(k: int, heavy: bool | None = None) -> None:
        if heavy is None:
            carried = sum(with_payload for _, with_payload in pending.values())
            heavy = bool(key) and (stated is None or len(holders) + carried < workers)
        sent = payload if heavy or in_process else None
        batch = work[starts[k] : stops[k]]
        future = executor.submit(_run_batch, fn, batch, key, sent, in_process, spool)
        pending[future] = (k, heavy)

    upcoming = collections.deque(range(len(starts)))  # batches not yet submitted

    def refill() -> None:
        while upcoming and room():
            submit(upcoming.popleft())

    if cold:
        submit(upcoming.popleft(), True)
        wait(list(pending))
    refill()
    outcomes: dict[int, _Outcome[R]] = {}
    ready: dict[int, R] = {}  # results by item, as they come in
    done = 0
    failed = False
    consumed = 0  # items whose results went to ``consume``, in order

    def consume_ready() -> None:
        nonlocal consumed
        while consume is not None and consumed in ready:  # up to the first missing or failed
            consume(consumed, ready[consumed])
            consumed += 1

    try:
        while pending and not failed:
            finished, _ = wait(list(pending), return_when=FIRST_COMPLETED)
            for future in finished:
                k, _ = pending.pop(future)
                outcome = future.result()
                if outcome.missing:
                    submit(k, True)
                    continue
                holders.add(outcome.worker)
                outcome.results = _unspooled(outcome.results)
                outcomes[starts[k]] = outcome
                for j, result in enumerate(outcome.results):
                    ready[order[starts[k] + j]] = result
                done += len(outcome.results)
                failed = failed or outcome.failed is not None
                if outcome.failed is None and progress is not None:
                    progress(done)
            if not failed:
                refill()  # the workers first, then this process's share
            consume_ready()  # up to an item that raised, if one did
    except BaseException:
        for future in pending:
            future.cancel()
        raise
    _remember_holders(executor, key, holders)
    failures = [
        (order[s + o.failed[0]], o.failed[1], o.failed[2])
        for s, o in outcomes.items()
        if o.failed is not None
    ]
    if failures:
        for future in pending:
            future.cancel()
        item, line, detail = min(failures)  # the first in the items' order
        raise BatchError(f"{label[item]}: {line}", detail)
    results = [ready[k] for k in range(len(given))]
    if stats is not None:
        stats.items = len(work)
        stats.batches = len(starts)
        stats.wall_s = time.perf_counter() - started
        stats.batch_s = [outcomes[s].seconds for s in starts]
        stats.task_s = sum(stats.batch_s)
        stats.compilations = sum(outcomes[s].compilations for s in starts)
        stats.spool_s = sum(outcomes[s].spool_s for s in starts)
        stats.page_faults = sum(outcomes[s].page_faults for s in starts)
        stats.spans = [
            (
                outcomes[s].worker,
                outcomes[s].started_at - started,
                outcomes[s].started_at + outcomes[s].seconds + outcomes[s].spool_s - started,
            )
            for s in starts
        ]
    return results
