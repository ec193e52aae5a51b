"""The hostile-input suite: every case runs a ``highalpha`` command on bad input.

A case passes when the command either refuses with one line on stderr that starts with the one
error prefix and names the problem, exits non-zero and leaves nothing written (the folder it ran
in holds the same files as before, no ``.partial-`` staging folder), or succeeds with a
documented flag that the case checks (implausible samples counted, slices invalidated).

A failing case says why, as one of: a traceback (an exception escaped the command), a silent
wrong answer (exit 0 without the flag, or a message that does not name the problem) or a bad
write (something was left behind). The end of the run prints one line counting the cases and
each outcome.
"""

from __future__ import annotations

import re
import shutil
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import pytest
from typer.testing import CliRunner

from highalpha.cli import app
from highalpha.cli.common import PREFIX

_INFORMATION = re.compile(r"^(highalpha: compiling .*|[\w ]+: \d+ of \d+ done)$")

DATA = Path(__file__).resolve().parents[1] / "data"
_OUTCOMES: Counter[str] = Counter()
_KEY = "hostile_outcome"


class Traceback(AssertionError):
    """An exception other than a clean exit escaped the command."""


class SilentWrong(AssertionError):
    """The command accepted bad input without saying so, or said something else."""


class BadWrite(AssertionError):
    """The command left a file or folder behind."""


def _snapshot(folder: Path) -> dict[str, int]:
    return {
        str(p.relative_to(folder)): (p.stat().st_size if p.is_file() else -1)
        for p in folder.rglob("*")
    }


@dataclass
class Hostile:
    """Runs commands in the test's own folder and judges the outcome."""

    folder: Path
    node: pytest.Item

    def path(self, name: str) -> Path:
        """A path in the case's folder."""
        return self.folder / name

    def write(self, name: str, content: str | bytes) -> Path:
        """Write an input file of the case."""
        path = self.folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
        return path

    def copy(self, source: Path, name: str) -> Path:
        """Copy a file or folder into the case's folder."""
        target = self.folder / name
        if source.is_dir():
            shutil.copytree(source, target)
        else:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, target)
        return target

    def _run(self, args: Sequence[str | Path]):
        runner = CliRunner()
        return runner.invoke(app, [str(a) for a in args], catch_exceptions=True)

    def refused(self, args: Sequence[str | Path], *fragments: str, max_chars: int = 600) -> str:
        """The command must refuse in one line naming the problem, writing nothing."""
        before = _snapshot(self.folder)
        result = self._run(args)
        if result.exception is not None and not isinstance(result.exception, SystemExit):
            raise Traceback(
                f"{type(result.exception).__name__}: {str(result.exception)[:300]}"
            ) from result.exception
        after = _snapshot(self.folder)
        if after != before:
            new = sorted(set(after) - set(before)) or sorted(
                k for k in after if after[k] != before.get(k)
            )
            raise BadWrite(f"left behind or changed: {new[:5]}")
        stderr = result.stderr.strip()
        if result.exit_code == 0:
            raise SilentWrong(f"exit 0: {result.stdout[-300:]!r}")
        # a compile notice (first run after an install) and progress lines are not errors
        lines = [line for line in stderr.splitlines() if not _INFORMATION.match(line)]
        if len(lines) != 1 or not lines[0].startswith(PREFIX):
            raise SilentWrong(f"not one error line: {stderr[:400]!r}")
        if len(lines[0]) > max_chars:
            raise SilentWrong(f"error line of {len(lines[0])} characters")
        for fragment in fragments:
            if fragment not in lines[0]:
                raise SilentWrong(f"{fragment!r} not in {lines[0][:400]!r}")
        self.node.user_properties.append((_KEY, "clean error"))
        return lines[0]

    def flagged(
        self, args: Sequence[str | Path], check: Callable[[str], None], writes: Iterable[str] = ()
    ) -> str:
        """The command may succeed, but ``check(stdout)`` must find the documented flag."""
        before = set(_snapshot(self.folder))
        result = self._run(args)
        if result.exception is not None and not isinstance(result.exception, SystemExit):
            raise Traceback(
                f"{type(result.exception).__name__}: {str(result.exception)[:300]}"
            ) from result.exception
        if result.exit_code != 0:
            raise SilentWrong(f"exit {result.exit_code}: {result.stderr[-300:]!r}")
        made = set(_snapshot(self.folder)) - before
        allowed = set(writes)
        stray = sorted(m for m in made if m.split("/")[0] not in allowed)
        if stray or any(".partial-" in m for m in made):
            raise BadWrite(f"left behind: {stray[:5]}")
        try:
            check(result.stdout)
        except AssertionError as error:
            raise SilentWrong(f"flag missing: {error}") from None
        self.node.user_properties.append((_KEY, "flag"))
        return result.stdout


@pytest.fixture
def hostile(tmp_path: Path, request: pytest.FixtureRequest, monkeypatch) -> Hostile:
    """The case's runner, working in its own empty folder."""
    folder = tmp_path / "case"
    folder.mkdir()
    monkeypatch.chdir(folder)
    return Hostile(folder, request.node)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    outcome = yield
    report = outcome.get_result()
    if report.when != "call" or "hostile" not in getattr(item, "fixturenames", ()):
        return
    if report.passed:
        kinds = [value for key, value in item.user_properties if key == _KEY]
        _OUTCOMES[kinds[-1] if kinds else "unjudged"] += 1
    elif report.failed and call.excinfo is not None:
        kind = {
            Traceback: "traceback",
            SilentWrong: "silent wrong answer",
            BadWrite: "bad write",
        }.get(call.excinfo.type, "traceback")
        _OUTCOMES[kind] += 1


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    if not _OUTCOMES:
        return
    total = sum(_OUTCOMES.values())
    terminalreporter.write_line(
        f"hostile inputs: {total} cases, {_OUTCOMES['clean error']} clean errors, "
        f"{_OUTCOMES['flag']} flags, {_OUTCOMES['traceback']} tracebacks, "
        f"{_OUTCOMES['silent wrong answer']} silent wrong answers, "
        f"{_OUTCOMES['bad write']} bad writes"
        + (f", {_OUTCOMES['unjudged']} unjudged" if _OUTCOMES["unjudged"] else "")
    )
