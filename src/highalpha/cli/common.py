"""What every command shares: the one-line error, the guard around a command, common options."""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Callable, Mapping
from concurrent.futures import Executor
from typing import Annotated, ParamSpec, TypeVar

import numpy as np
import typer

from highalpha.parallel import cluster_allocator_note, resolve_executor

__all__ = [
    "PREFIX",
    "AircraftOption",
    "DatabaseOption",
    "JsonOption",
    "ReconstructOption",
    "RecordAircraftOption",
    "SchedulerOption",
    "WorkersOption",
    "echo_json",
    "executor_of",
    "fail",
    "guarded",
    "parse_assignments",
    "strict_json",
]

#: Every error line starts with this.
PREFIX = "highalpha: error: "

P = ParamSpec("P")
R = TypeVar("R")

DatabaseOption = Annotated[
    str, typer.Option("--db", help="Bundled database name or a database folder.")
]
AircraftOption = Annotated[
    str,
    typer.Option(
        "--aircraft",
        help="Bundled aircraft data name or an aircraft data file (highalpha-aircraft/1).",
    ),
]
#: ``--aircraft`` of the commands that read records: default each record's own aircraft.
RecordAircraftOption = Annotated[
    str | None,
    typer.Option(
        "--aircraft",
        help="Aircraft data: bundled name, a highalpha-aircraft/1 file or an imported JSBSim "
        "aircraft's aircraft.yaml (default: each record's own).",
    ),
]
JsonOption = Annotated[
    bool,
    typer.Option(
        "--json",
        help="Print one JSON object (strict: a number that is not finite is null, and "
        "'null_reasons' says why).",
    ),
]

#: ``--workers N``: the local processes of a batch command (1: in the command's own process).
ReconstructOption = Annotated[
    bool,
    typer.Option("--reconstruct", help="Remove the sensor errors `highalpha check` finds first."),
]

WorkersOption = Annotated[
    int | None,
    typer.Option(
        "--workers",
        help="Worker processes on this computer (1: no pool; default: one per core).",
    ),
]
#: ``--scheduler ADDRESS``: a running dask distributed scheduler does the batch instead.
SchedulerOption = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        help="Address of a running dask distributed scheduler (tcp://host:8786) whose workers "
        "do the work (needs highalpha[distributed]).",
    ),
]


def executor_of(workers: int | None, scheduler: str | None) -> Executor:
    """The executor of ``--workers`` / ``--scheduler`` (a bad one is a one-line error; a
    cluster whose workers' allocator settings slow the work, a one-line note on stderr)."""
    executor = resolve_executor(workers, scheduler)
    note = cluster_allocator_note(executor) if scheduler is not None else None
    if note is not None:
        typer.echo(f"highalpha: note: {note}", err=True)
    return executor


#: The errors a command reports as one line: the project's ValueError subclasses name the
#: problem; file-system errors name the path.
REPORTED = (
    ValueError,
    FileNotFoundError,
    FileExistsError,
    PermissionError,
    IsADirectoryError,
    NotADirectoryError,
)


def fail(message: str) -> None:
    """Print one line naming the problem and exit with status 1."""
    typer.echo(PREFIX + message, err=True)
    raise typer.Exit(code=1)


def guarded(function: Callable[P, R]) -> Callable[P, R]:
    """Turn the project's ValueError-based errors (and missing files) into one-line failures."""

    @functools.wraps(function)  # typer reads the signature through __wrapped__
    def run(*args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return function(*args, **kwargs)
        except REPORTED as error:
            fail(str(error).splitlines()[0] if str(error) else type(error).__name__)
            raise  # not reached: fail() exits

    return run


def parse_assignments(assignments: list[str]) -> dict[str, float]:
    """``NAME=VALUE`` arguments as a dict of finite floats (a name given twice is refused)."""
    values: dict[str, float] = {}
    for item in assignments:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            fail(f"expected NAME=VALUE, got {item[:60]!r}")
        if name in values:
            fail(f"{name[:40]}: given twice")
        try:
            value = float(text)
        except ValueError:
            fail(f"{name[:40]}: {text[:60]!r} is not a number")
        if not math.isfinite(value):
            fail(f"{name[:40]}: {text[:60]!r} is not a finite number")
        values[name] = value
    return values


JsonScalar = str | int | float | bool | None
JsonTree = JsonScalar | list["JsonTree"] | dict[str, "JsonTree"]


def _clean(node: object, path: str, reasons: dict[str, str], digits: int) -> JsonTree:
    if isinstance(node, bool) or node is None or isinstance(node, str):
        return node
    if isinstance(node, int | np.integer):
        return int(node)
    if isinstance(node, float | np.floating):
        value = float(node)
        if not math.isfinite(value):
            reasons[path or "."] = "not a number" if math.isnan(value) else f"{value} (infinite)"
            return None
        # 15 significant digits: no 0.07060000000000001, no -0.0
        return float(f"{value:.{digits}g}") + 0.0
    if isinstance(node, Mapping):
        return {str(k): _clean(v, f"{path}/{k}", reasons, digits) for k, v in node.items()}
    if isinstance(node, list | tuple | np.ndarray):
        return [_clean(v, f"{path}/{i}", reasons, digits) for i, v in enumerate(node)]
    return str(node)


def strict_json(document: Mapping[str, object], digits: int = 15) -> str:
    """``document`` as strictly valid JSON (RFC 8259: no NaN or Infinity).

    A number that is not finite becomes ``null`` and ``null_reasons`` (JSON-pointer-like path
    -> reason) says which and why; floats carry ``digits`` significant digits.
    """
    reasons: dict[str, str] = {}
    cleaned = {str(k): _clean(v, f"/{k}", reasons, digits) for k, v in document.items()}
    if reasons:
        cleaned["null_reasons"] = reasons
    return json.dumps(cleaned, indent=2, allow_nan=False)


def echo_json(document: Mapping[str, object]) -> None:
    """Print ``document`` as strict JSON on stdout."""
    typer.echo(strict_json(document))
