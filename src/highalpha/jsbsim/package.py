"""The optional ``jsbsim`` Python package: importing it, its aircraft folder, its console output."""

from __future__ import annotations

import contextlib
import io
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

__all__ = [
    "JSBSimUnavailableError",
    "aircraft_root",
    "import_jsbsim",
    "jsbsim_version",
    "quiet_output",
]


class JSBSimUnavailableError(ImportError):
    """The ``jsbsim`` package is not importable (install the ``bench`` extra)."""


def import_jsbsim() -> ModuleType:
    """The ``jsbsim`` module, or :class:`JSBSimUnavailableError` saying how to install it."""
    try:
        import jsbsim
    except ImportError as error:
        raise JSBSimUnavailableError(
            f"jsbsim is not importable ({error}); install it with the bench extra "
            "(pip install 'highalpha[bench]')"
        ) from None
    return jsbsim


def jsbsim_version() -> str:
    """The installed JSBSim version."""
    return str(import_jsbsim().__version__)


def aircraft_root() -> Path:
    """JSBSim's root folder (``aircraft/``, ``engine/``, ``systems/``) from its Python package."""
    return Path(import_jsbsim().get_default_root_dir())


@contextlib.contextmanager
def quiet_output() -> Iterator[None]:
    """Send the process's stdout and stderr (file descriptors 1 and 2, where JSBSim's C++ writes
    its banner and warnings) to /dev/null."""
    sys.stdout.flush()
    sys.stderr.flush()
    # JSBSim's Python module may also pass its log through sys.stdout.
    python_level = contextlib.ExitStack()
    python_level.enter_context(contextlib.redirect_stdout(io.StringIO()))
    python_level.enter_context(contextlib.redirect_stderr(io.StringIO()))
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # no real stdout (embedded interpreter): nothing more to silence
        with python_level:
            yield
        return
    try:
        with python_level, open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
            yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved:
            os.close(fd)
