"""``highalpha compile``: fill numba's cache with the kernels of the everyday commands.

Each job runs a small case of the command it warms (in a temporary folder, its output
discarded), so that the kernels are compiled for the argument types that command uses:

- ``model``: ``highalpha model eval`` at one point (the aerodynamic model, the flap schedule);
- ``sim``: a 1 s ``highalpha sim pitch-doublet`` (the simulation step, the trim, the FCS);
- ``all``: both.

``highalpha`` starts ``highalpha compile --background JOB`` itself when it runs a command
interpreted because its kernels were not cached (:mod:`highalpha.launch`); with
``--background`` the job runs at low priority and only one runs at a time (a second one exits
at once).
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Annotated

import typer

from highalpha import compilation
from highalpha.cli.common import fail, guarded
from highalpha.cli.model import model_eval
from highalpha.cli.sim import sim_command

__all__ = ["JOBS", "compile_command"]

JOBS = ("model", "sim")


def _run(job: str, folder: Path) -> None:
    with contextlib.redirect_stdout(io.StringIO()):
        if job == "model":
            model_eval(["alpha=10", "beta=2", "V=400"], as_json=True)
        else:
            sim_command("pitch-doublet", folder / "warm.parquet", duration=1.0)


@guarded
def compile_command(
    jobs: Annotated[
        list[str] | None, typer.Argument(help="What to compile: model, sim or all (default).")
    ] = None,
    background: Annotated[
        bool, typer.Option(help="Low priority; skip a job another process is compiling.")
    ] = False,
) -> None:
    """Compile the kernels of the everyday commands into numba's cache (minutes on 2 cores)."""
    if compilation.interpreted():
        fail("the kernels are set to run as Python (HIGHALPHA_JIT=0): nothing to compile")
    wanted = list(JOBS) if not jobs or "all" in jobs else list(dict.fromkeys(jobs))
    unknown = [j for j in wanted if j not in JOBS]
    if unknown:
        fail(f"unknown job {unknown[0]!r}: choose from {', '.join(JOBS)} or all")
    if background and hasattr(os, "nice"):  # POSIX
        os.nice(10)
    for job in wanted:
        with compilation.warm_up_lock(job) as mine:
            if not mine:
                continue
            start = time.perf_counter()
            with tempfile.TemporaryDirectory() as folder:
                _run(job, Path(folder))
            if not background:
                print(f"compiled {job} in {time.perf_counter() - start:.0f} s", file=sys.stderr)
