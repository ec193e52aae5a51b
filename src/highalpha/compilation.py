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
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TextIO

from numba.core import event

__all__ = [
    "NOTICE_AFTER_S",
    "USUAL_SECONDS",
    "Compilation",
    "compilations",
    "install",
    "set_notices",
]

NOTICE_AFTER_S = 2.0
"""A compilation still running after this many seconds prints its notice."""

USUAL_SECONDS: dict[str, tuple[str, float]] = {
    # kernel (module.qualname) -> (what it is, usual cold compile time in s on 2 cores with
    # little other load; 0 when it is short or not measured). A loaded machine takes longer:
    # docs/validation/cold_start.md, benchmarks/bench_cold_start.py
    # the step: 250 s measured, scaled by the first sim's CPU time since (615 -> 469 s)
    "highalpha.sim.step.simulate_kernel": ("the simulation step", 190.0),
    "highalpha.aero.kernel.evaluate_slices": ("the aerodynamic model", 70.0),
    "highalpha.identification.kernel.coefficients_kernel": ("the coefficient extraction", 0.0),
    "highalpha.daveml.compiled.evaluate_points": ("the DAVE-ML evaluator", 0.0),
    "highalpha.sim.daveml_step.integrate": ("the DAVE-ML vehicle step", 0.0),
    "highalpha.fcs.f16_control_laws.refresh_coefficients": ("the F-16 control laws", 0.0),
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
