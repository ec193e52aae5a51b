"""What every command shares: the one-line error, the guard around a command, common options."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Annotated, ParamSpec, TypeVar

import typer

__all__ = ["DatabaseOption", "fail", "guarded", "parse_assignments"]

P = ParamSpec("P")
R = TypeVar("R")

DatabaseOption = Annotated[
    str, typer.Option("--db", help="Bundled database name or a database folder.")
]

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
    typer.echo(f"highalpha: error: {message}", err=True)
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
    """``NAME=VALUE`` arguments as a dict of floats."""
    values = {}
    for item in assignments:
        name, sep, text = item.partition("=")
        if not sep or not name:
            fail(f"expected NAME=VALUE, got {item!r}")
        try:
            values[name.strip()] = float(text)
        except ValueError:
            fail(f"{name}: {text!r} is not a number")
    return values
