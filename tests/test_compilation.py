"""The compile notice: one line per outermost compilation, none for a cached kernel."""

from __future__ import annotations

import io
import sys
import types
from collections.abc import Iterator

import pytest

from highalpha import compilation

_SOURCE = """
import numba

@numba.njit
def inner(x):
    return 2.0 * x

@numba.njit
def outer(x):
    return inner(x) + 1.0
"""


def _module(name: str) -> types.ModuleType:
    """A fresh module of the package's namespace (its kernels are compiled on first call)."""
    module = types.ModuleType(name)
    module.__dict__["__name__"] = name
    sys.modules[name] = module
    exec(compile(_SOURCE, f"<{name}>", "exec"), module.__dict__)
    return module


@pytest.fixture
def notices(monkeypatch: pytest.MonkeyPatch) -> Iterator[io.StringIO]:
    stream = io.StringIO()
    monkeypatch.setattr(compilation, "NOTICE_AFTER_S", 0.0)  # print at once, no timer thread
    compilation.set_notices(True, stream)
    yield stream
    compilation.set_notices(True)


def test_one_line_for_a_kernel_and_the_functions_it_compiles(notices: io.StringIO) -> None:
    module = _module("highalpha._notice_case_a")
    before = len(compilation.compilations())
    assert module.outer(3.0) == 7.0
    lines = notices.getvalue().splitlines()
    # inner is compiled inside outer's compilation: one line, naming the outermost kernel
    assert lines == [
        "highalpha: compiling highalpha._notice_case_a.outer "
        "(first run after an install; cached afterwards)"
    ]
    done = compilation.compilations()[before:]
    assert [c.kernel for c in done] == ["highalpha._notice_case_a.outer"]
    assert done[0].seconds > 0.0


def test_a_compiled_kernel_called_again_is_silent(notices: io.StringIO) -> None:
    module = _module("highalpha._notice_case_b")
    module.outer(1.0)
    count, text = len(compilation.compilations()), notices.getvalue()
    assert module.outer(2.0) == 5.0  # same types: no compilation
    assert len(compilation.compilations()) == count
    assert notices.getvalue() == text


def test_known_kernels_say_how_long_they_usually_take(
    notices: io.StringIO, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(
        compilation.USUAL_SECONDS, "highalpha._notice_case_c.outer", ("the case kernel", 240.0)
    )
    _module("highalpha._notice_case_c").outer(1.0)
    assert notices.getvalue().splitlines() == [
        "highalpha: compiling the case kernel (first run after an install; usually about 4 min "
        "on 2 cores; cached afterwards)"
    ]


def test_silenced(notices: io.StringIO) -> None:
    compilation.set_notices(False, notices)
    _module("highalpha._notice_case_d").outer(1.0)
    assert notices.getvalue() == ""
