"""Shared fixtures: where the public source data are, the voted TP-1538 tables, the f16 model.

The public source data (TP-1538 transcriptions, NESC check cases and DAVE-ML models) live in
``../shared`` beside the repository; this module is the one place that knows it. A test that
needs them asks for a fixture (:func:`shared_path`, :func:`tp1538_dir`, :func:`nesc_dir`...) or
is parametrised over their files with the ``shared_files`` marker; without ``../shared`` such
tests are skipped, and the end of the run says how many.
"""

from __future__ import annotations

import os
import zlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from highalpha import compilation
from highalpha.aero import AeroModel, load_model
from highalpha.builders.tp1538 import VotedTable, build_voted_tables

# Commands' outputs are checked line by line, and a cold cache (a fresh clone) compiles: the
# compile notice is off in the suite and in the commands it starts (it has its own tests).
os.environ["HIGHALPHA_COMPILE_NOTICE"] = "0"
compilation.set_notices(False)

#: The public source data, beside the repository.
SHARED = Path(__file__).resolve().parents[2] / "shared"
#: Every skip for want of ../shared says this (the terminal summary counts them by it).
SHARED_ABSENT = "public source data absent"


def _shared(relative: str) -> Path:
    path = SHARED / relative
    if not path.exists():
        pytest.skip(f"{SHARED_ABSENT}: {relative or '.'} not found under ../shared")
    return path


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers",
        "shared_files(argname, folder, pattern): parametrise argname over the files of "
        "../shared/<folder> matching the glob pattern (recursively; one skipped case without "
        "them)",
    )


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    for marker in metafunc.definition.iter_markers("shared_files"):
        argname, folder, pattern = marker.args
        root = SHARED / folder
        files = sorted(root.rglob(pattern)) if root.is_dir() else []
        if files:
            ids = [p.relative_to(root).as_posix() for p in files]
            metafunc.parametrize(argname, files, ids=ids)
        else:
            reason = f"{SHARED_ABSENT}: no {pattern} under ../shared/{folder}"
            metafunc.parametrize(argname, [pytest.param(None, marks=pytest.mark.skip(reason))])


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    skipped = 0
    for report in terminalreporter.stats.get("skipped", []):
        longrepr = report.longrepr
        if isinstance(longrepr, tuple) and SHARED_ABSENT in str(longrepr[-1]):
            skipped += 1
    terminalreporter.write_line(f"skipped for want of ../shared (public source data): {skipped}")


@pytest.fixture
def rng(request: pytest.FixtureRequest) -> np.random.Generator:
    """The test's own generator, seeded from its name: the same draws whatever else runs."""
    return np.random.default_rng(zlib.crc32(request.node.name.encode()))


@pytest.fixture(scope="session")
def shared_path() -> Callable[[str], Path]:
    """``shared_path("data/nesc")``: that path under ../shared; skips the test when it is absent."""
    return _shared


@pytest.fixture(scope="session")
def tp1538_dir() -> Path:
    """The TP-1538 transcriptions (skips the test when they are absent)."""
    return _shared("data/tp1538")


@pytest.fixture(scope="session")
def nesc_dir() -> Path:
    """The NESC check-case data: check cases, case descriptions, DAVE-ML models (or a skip)."""
    return _shared("data/nesc")


@pytest.fixture(scope="session")
def nesc_models_dir() -> Path:
    """The NESC DAVE-ML models (skips the test when they are absent)."""
    return _shared("data/nesc/models")


@pytest.fixture(scope="session")
def voted_tables(tp1538_dir: Path) -> dict[str, VotedTable]:
    """TP-1538 tables voted from the three transcriptions, on their own grids."""
    return build_voted_tables(tp1538_dir)


@pytest.fixture(scope="session")
def f16_model() -> AeroModel:
    """The bundled default model."""
    return load_model("f16")
