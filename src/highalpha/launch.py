"""The ``highalpha`` command's entry point: compiled or interpreted kernels, then the command line.

The first run of a command after an install would compile its numba kernels for minutes (the
simulation step alone about 3 min on a core) before doing seconds of work. For the commands
whose work is small, a single flight or one model point (:data:`QUICK_COMMANDS`), this entry
point checks numba's cache first (:func:`highalpha.compilation.kernel_cached`); when a kernel
the command needs is missing it runs the command with the kernels as Python (the same code; the
10 s pitch doublet gives the same history to the last bit, ``docs/validation/cold_start.md``)
and starts ``highalpha compile`` in the background, at low priority, to fill the cache for the
runs after it. It says so in one line on stderr. Every other command compiles what it uses (with
the compile notice of :mod:`highalpha.compilation`).

``HIGHALPHA_JIT=1`` always compiles and ``HIGHALPHA_JIT=0`` always interprets; with
``HIGHALPHA_COMPILE_BACKGROUND=0`` nothing is started in the background.

This module imports the command line only after the choice, because numba decides at a
kernel's definition whether it is compiled.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from highalpha import compilation

__all__ = ["INTERPRETED_FLIGHT_MAX_S", "QUICK_COMMANDS", "Choice", "choose", "main"]

#: Commands whose work is small enough to run interpreted on a cold cache -> the
#: ``highalpha compile`` job that warms their kernels (numba's cache is checked for the job's
#: :data:`~highalpha.compilation.WARM_UP_KERNELS`). An interpreted flight runs at about real
#: time on 2 cores (10 s of doublets: 11-15 s), so a flight longer than
#: :data:`INTERPRETED_FLIGHT_MAX_S` compiles.
QUICK_COMMANDS: dict[tuple[str, ...], str] = {
    ("sim",): "sim",
    ("trim",): "sim",
    ("model", "eval"): "model",
}


#: A flight longer than this (``--duration``, s) compiles: interpreted it would take longer.
INTERPRETED_FLIGHT_MAX_S = 120.0


def _duration(argv: Sequence[str]) -> float | None:
    for i, word in enumerate(argv):
        value = word.partition("=")[2] if word.startswith("--duration=") else None
        if word == "--duration" and i + 1 < len(argv):
            value = argv[i + 1]
        if value is not None:
            try:
                return float(value)
            except ValueError:
                return None  # the command itself reports it
    return None


@dataclass(frozen=True)
class Choice:
    """How a command runs: ``interpret`` its kernels, and which ``compile`` job (if any) to
    start in the background."""

    interpret: bool
    warm_up: str | None = None
    #: The kernels missing from the cache.
    missing: tuple[str, ...] = ()


def _command(argv: Sequence[str]) -> tuple[str, ...]:
    words = []
    for word in argv:
        if word.startswith("-"):
            break
        words.append(word)
    return tuple(words)


def choose(argv: Sequence[str], environ: Mapping[str, str]) -> Choice:
    """The choice for the command line ``argv`` (without the program name) in ``environ``."""
    wanted = environ.get("HIGHALPHA_JIT", "").strip()
    if wanted == "0":
        return Choice(interpret=True)
    if wanted == "1" or "--help" in argv:
        return Choice(interpret=False)
    words = _command(argv)
    for prefix, job in QUICK_COMMANDS.items():
        if words[: len(prefix)] == prefix:
            duration = _duration(argv)
            if duration is not None and duration > INTERPRETED_FLIGHT_MAX_S:
                return Choice(interpret=False)
            missing = compilation.missing_kernels(job)
            if not missing:
                return Choice(interpret=False)
            background = compilation.warm_ups_enabled(environ)
            return Choice(interpret=True, warm_up=job if background else None, missing=missing)
    return Choice(interpret=False)


def main() -> None:  # pragma: no cover - console entry, run as a process by the tests
    """Console entry point: choose, say so, then run the command line."""
    choice = choose(sys.argv[1:], os.environ)
    if choice.interpret:
        compilation.interpret()
    if choice.missing:  # chosen here, not asked for: say so
        usual = compilation.usual_seconds(choice.missing)
        job = choice.warm_up
        if job is not None and compilation.warm_up_running(job):
            started = "; another process is compiling them in the background"
        else:
            process = compilation.start_warm_up(job) if job is not None else None
            pid = process.pid if process is not None else None
            started = (
                f"; compiling them in the background for the next runs (pid {pid}, usually "
                f"about {max(1, round(usual / 60.0))} min on 2 cores)"
                if pid is not None
                else ""
            )
        print(
            "highalpha: the compiled kernels are not in the cache yet: running this command with "
            f"them as Python (same results, slower per step){started}",
            file=sys.stderr,
            flush=True,
        )
    # imported only now: numba decides at a kernel's definition whether it is compiled
    from highalpha.cli import app

    app()
