"""One line on stderr while a compiled kernel is being built, with how long it usually takes.

The numerical kernels are compiled by numba on their first use and cached on disk, so the first
run after an install (or after a kernel's source changes) spends seconds to minutes compiling;
later runs load the cache in well under a second. A compilation that is still running after
:data:`NOTICE_AFTER_S` seconds prints one line naming the kernel and its usual duration, so a
first run never waits in silence::

    highalpha: compiling the simulation step (first run after an install; usually about 3 min
    on 2 cores, cached afterwards)

Only the outermost compilation of a command prints (the functions it calls are compiled inside
it). The notice is on by default, for the command line and for Python alike; set the
environment variable ``HIGHALPHA_COMPILE_NOTICE=0`` or call :func:`set_notices` to silence it.
:func:`compilations` counts the kernels compiled in this process, which tells a warmed worker
(zero) from a cold one.

The kernels are plain Python under their decorators, so a process can also run them as Python
(:func:`interpret`, before any kernel is imported): the same code and, in the cases measured
(``docs/validation/cold_start.md``), the same results to the last bit, hundreds of times slower
per step but with nothing to compile. :func:`kernel_cached` tells whether numba's cache already
holds a kernel for its current source, so that the ``highalpha`` command can choose
(:mod:`highalpha.launch`).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import pickle
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import TextIO

import numba
from numba.core import caching, config, event

try:
    import fcntl
except ImportError:  # not POSIX: warm-ups are not kept from running twice
    fcntl = None

__all__ = [
    "NOTICE_AFTER_S",
    "USUAL_SECONDS",
    "WARM_UP_KERNELS",
    "Compilation",
    "compilations",
    "install",
    "interpret",
    "interpreted",
    "kernel_cached",
    "missing_kernels",
    "set_notices",
    "start_warm_up",
    "usual_seconds",
    "wait_for_warm_up",
    "warm_up_lock",
    "warm_up_running",
    "warm_ups_enabled",
]

NOTICE_AFTER_S = 2.0
"""A compilation still running after this many seconds prints its notice."""

USUAL_SECONDS: dict[str, tuple[str, float]] = {
    # kernel (module.qualname) -> (what it is, usual cold compile time in s on 2 cores with
    # little other load; 0 when it is short or not measured). A loaded machine takes longer:
    # docs/validation/cold_start.md, benchmarks/bench_cold_start.py
    # measured by `highalpha compile sim` and `compile model` on an empty cache, idle machine
    "highalpha.sim.step.simulate_kernel": ("the simulation step", 190.0),
    "highalpha.aero.kernel.evaluate_slices": ("the aerodynamic model", 65.0),
    "highalpha.identification.kernel.coefficients_kernel": ("the coefficient extraction", 0.0),
    "highalpha.daveml.compiled.evaluate_points": ("the DAVE-ML evaluator", 0.0),
    "highalpha.sim.daveml_step.integrate": ("the DAVE-ML vehicle step", 0.0),
    "highalpha.fcs.f16_control_laws.refresh_coefficients": ("the F-16 control laws", 0.0),
}


#: ``highalpha compile`` jobs -> the kernels each leaves in the cache (those a command checks).
WARM_UP_KERNELS: dict[str, tuple[str, ...]] = {
    "model": ("highalpha.aero.kernel.evaluate_slices",),
    "sim": ("highalpha.sim.step.simulate_kernel",),
}


@dataclass
class Compilation:
    """One outermost kernel compilation of this process."""

    kernel: str
    seconds: float


@dataclass
class _State:
    enabled: bool = os.environ.get("HIGHALPHA_COMPILE_NOTICE", "1") != "0"
    stream: Callable[[], TextIO] = field(default=lambda: sys.stderr)
    depth: int = 0
    started: float = 0.0
    timer: threading.Timer | None = None
    done: list[Compilation] = field(default_factory=list)
    noticed: set[str] = field(default_factory=set)
    installed: bool = False


_STATE = _State()
_LOCK = threading.Lock()


def _kernel_name(data: dict[str, object]) -> str:
    dispatcher = data["dispatcher"]
    function = getattr(dispatcher, "py_func", None)
    if function is None:
        return str(dispatcher)
    return f"{function.__module__}.{function.__qualname__}"


def _notice(kernel: str) -> None:
    # Threads of one command may each compile a kernel for a type the other did not (the
    # extraction of two records at once): one line per kernel and process is enough.
    if kernel in _STATE.noticed:
        return
    _STATE.noticed.add(kernel)
    what, usual = USUAL_SECONDS.get(kernel, (kernel, 0.0))
    if usual >= 90.0:
        how_long = f"; usually about {usual / 60.0:.0f} min on 2 cores"
    elif usual > 0.0:
        how_long = f"; usually about {usual:.0f} s on 2 cores"
    else:
        how_long = ""
    line = f"highalpha: compiling {what} (first run after an install{how_long}; cached afterwards)"
    try:
        print(line, file=_STATE.stream(), flush=True)
    except (OSError, ValueError):  # a closed stream must not break the compilation
        pass


class _Listener(event.Listener):
    def on_start(self, ev: event.Event) -> None:
        with _LOCK:
            _STATE.depth += 1
            if _STATE.depth != 1:
                return
            _STATE.started = time.perf_counter()
            kernel = _kernel_name(ev.data)
            if not kernel.startswith("highalpha."):
                return
            if _STATE.enabled and NOTICE_AFTER_S <= 0.0:
                _notice(kernel)
            elif _STATE.enabled:
                _STATE.timer = threading.Timer(NOTICE_AFTER_S, _notice, (kernel,))
                _STATE.timer.daemon = True
                _STATE.timer.start()

    def on_end(self, ev: event.Event) -> None:
        with _LOCK:
            _STATE.depth -= 1
            if _STATE.depth != 0:
                return
            if _STATE.timer is not None:
                _STATE.timer.cancel()
                _STATE.timer = None
            kernel = _kernel_name(ev.data)
            if kernel.startswith("highalpha."):
                _STATE.done.append(Compilation(kernel, time.perf_counter() - _STATE.started))


def install() -> None:
    """Listen to numba's compilations (once per process; :mod:`highalpha` calls it on import)."""
    with _LOCK:
        if _STATE.installed:
            return
        _STATE.installed = True
    event.register("numba:compile", _Listener())


def set_notices(enabled: bool, stream: TextIO | None = None) -> None:
    """Turn the compile notice on or off; it goes to ``stream`` (default: stderr at the time)."""
    _STATE.enabled = enabled
    _STATE.stream = (lambda: stream) if stream is not None else (lambda: sys.stderr)


def compilations() -> list[Compilation]:
    """The outermost kernel compilations of this process so far (a loaded cache is none)."""
    with _LOCK:
        return list(_STATE.done)


def _kernel_source(kernel: str) -> tuple[Path, str]:
    """``highalpha.sim.step.simulate_kernel`` -> (the module's file, ``simulate_kernel``)."""
    module, _, qualname = kernel.rpartition(".")
    parts = module.split(".")
    if parts[0] != "highalpha" or len(parts) < 2:
        raise ValueError(f"not a highalpha kernel: {kernel!r}")
    return Path(__file__).parent.joinpath(*parts[1:]).with_suffix(".py"), qualname


def _cache_folder(source: Path) -> Path | None:
    """The folder numba caches a function of ``source`` in: the first of its locators that
    applies (``NUMBA_CACHE_DIR``, else ``__pycache__`` beside the source when writable, else the
    user-wide cache), as numba chooses it."""
    # The locators read only the function's first line number, which the folder ignores.
    stand_in = SimpleNamespace(__code__=SimpleNamespace(co_firstlineno=0))
    for locator_class in (
        caching.UserProvidedCacheLocator,
        caching.InTreeCacheLocator,
        caching.UserWideCacheLocator,
    ):
        locator = locator_class.from_function(stand_in, str(source))
        if locator is not None:
            return Path(locator.get_cache_path())
    return None


def kernel_cached(kernel: str) -> bool:
    """Whether numba's on-disk cache holds a compiled ``kernel`` (``module.qualname``) for the
    kernel's current source.

    Reads the cache index the way numba does (its version, then the sha-256 of the source file
    and the compiled signatures). A cached kernel may still compile for argument types it has
    not seen; a kernel whose callees changed but not its own file counts as cached, as it does
    for numba.
    """
    source, qualname = _kernel_source(kernel)
    if not source.is_file():
        return False
    stamp = hashlib.sha256(source.read_bytes()).digest()
    abi = getattr(sys, "abiflags", "")
    pattern = f"{source.stem}.{qualname}-*.py{sys.version_info[0]}{sys.version_info[1]}{abi}.nbi"
    folder = _cache_folder(source)
    if folder is not None:
        for index in folder.glob(pattern):
            try:
                with open(index, "rb") as f:
                    if pickle.load(f) != numba.__version__:
                        continue
                    saved, overloads = pickle.loads(f.read())
            except (OSError, EOFError, ValueError, pickle.UnpicklingError, TypeError):
                continue  # unreadable or half-written: numba would recompile too
            if saved == stamp and overloads:
                return True
    return False


def missing_kernels(job: str) -> tuple[str, ...]:
    """The kernels of the warm-up ``job`` (:data:`WARM_UP_KERNELS`) not in numba's cache."""
    return tuple(k for k in WARM_UP_KERNELS[job] if not kernel_cached(k))


def usual_seconds(kernels: tuple[str, ...]) -> float:
    """Their usual cold compile time on 2 cores (:data:`USUAL_SECONDS`; 0 if not known)."""
    return sum(USUAL_SECONDS.get(k, ("", 0.0))[1] for k in kernels)


def warm_ups_enabled(environ: Mapping[str, str] = os.environ) -> bool:
    """False when ``HIGHALPHA_COMPILE_BACKGROUND=0`` asks that no command start a compilation
    in a process of its own."""
    return environ.get("HIGHALPHA_COMPILE_BACKGROUND", "1").strip() != "0"


def start_warm_up(job: str, *, background: bool = True) -> subprocess.Popen[bytes] | None:
    """Start ``highalpha compile JOB`` as a process of its own; None if it cannot start.

    With ``background`` it runs at low priority (``--background``), for later runs; without,
    at normal priority, for a command that will wait for it (:func:`wait_for_warm_up`). Either
    way it compiles (whatever this process does), takes the job's lock (:func:`warm_up_lock`),
    writes nothing but numba's cache, and is not stopped by this process's Ctrl-C.
    """
    environ = {k: v for k, v in os.environ.items() if k != "NUMBA_DISABLE_JIT"}
    environ["HIGHALPHA_JIT"] = "1"
    argv = [sys.executable, "-m", "highalpha", "compile", *(["--background"] * background), job]
    try:
        return subprocess.Popen(
            argv,
            env=environ,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
    except OSError:
        return None


def wait_for_warm_up(job: str, process: subprocess.Popen[bytes] | None = None) -> float:
    """Wait until the warm-up ``job`` is done (``process`` if given, else whichever process
    holds the job's lock); the seconds waited."""
    started = time.perf_counter()
    if process is not None:
        process.wait()
    elif fcntl is not None:
        with open(_lock_path(job), "a") as handle:
            fcntl.flock(handle, fcntl.LOCK_EX)  # blocks while the warm-up holds it
            fcntl.flock(handle, fcntl.LOCK_UN)
    return time.perf_counter() - started


def interpret() -> None:
    """Run every highalpha kernel imported from now on as Python, in this process and in the
    processes it starts (numba's ``DISABLE_JIT``).

    Must be called before any module holding a kernel is imported: a kernel already decorated
    stays compiled. Raises RuntimeError if one is.
    """
    loaded = sorted(
        name for name in sys.modules if name.startswith("highalpha.") and name not in _LIGHT_MODULES
    )
    if loaded:
        raise RuntimeError(f"kernels may already be compiled: {loaded[0]} is imported")
    config.DISABLE_JIT = True
    os.environ["NUMBA_DISABLE_JIT"] = "1"  # worker processes interpret too


def interpreted() -> bool:
    """True when this process runs the kernels as Python (see :func:`interpret`)."""
    return bool(config.DISABLE_JIT)


def _lock_path(job: str) -> Path:
    """One lock file per install, numba cache folder and warm-up job."""
    key = f"{Path(__file__).resolve().parent}|{config.CACHE_DIR or ''}|{job}"
    digest = hashlib.sha1(key.encode()).hexdigest()[:12]
    return Path(tempfile.gettempdir()) / f"highalpha-compile-{digest}.lock"


@contextlib.contextmanager
def warm_up_lock(job: str) -> Iterator[bool]:
    """Hold the lock of this install's warm-up ``job`` (``highalpha compile``) while inside;
    yields False, holding nothing, when another process holds it."""
    if fcntl is None:
        yield True
        return
    with open(_lock_path(job), "a") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            yield False
            return
        try:
            yield True
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def warm_up_running(job: str) -> bool:
    """True while a process holds the lock of the warm-up ``job``."""
    with warm_up_lock(job) as free:
        return not free


#: Modules that hold no kernel and may be imported before :func:`interpret`.
_LIGHT_MODULES = frozenset({"highalpha.compilation", "highalpha.launch"})
