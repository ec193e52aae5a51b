"""The command line's contract: strict JSON, the version, compare's verdict and exit status."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from highalpha import __version__
from highalpha.cli import app
from highalpha.cli.common import PREFIX, strict_json

runner = CliRunner()


def _strict(text: str) -> object:
    """Parse as RFC 8259 JSON: NaN, Infinity and -Infinity are refused."""
    return json.loads(text, parse_constant=lambda c: pytest.fail(f"not strict JSON: {c}"))


def test_strict_json_turns_non_finite_numbers_into_null_with_a_reason() -> None:
    document = {"rms": math.nan, "peak": [1.0, -math.inf], "n": np.int64(3), "x": -0.0}
    parsed = _strict(strict_json(document))
    assert parsed["rms"] is None and parsed["peak"] == [1.0, None] and parsed["n"] == 3
    assert parsed["null_reasons"] == {"/rms": "not a number", "/peak/1": "-inf (infinite)"}
    assert math.copysign(1.0, parsed["x"]) == 1.0  # no negative zero


def test_strict_json_keeps_15_significant_digits() -> None:
    # 0.0706 computed as 0.07060000000000001 prints as 0.0706; 1/3 keeps 15 digits (5e-15 rel.)
    parsed = _strict(strict_json({"a": 0.0353 * 2, "b": 1.0 / 3.0}))
    assert parsed["a"] == 0.0706
    assert parsed["b"] == pytest.approx(1.0 / 3.0, rel=5e-15) and parsed["b"] != 1.0 / 3.0


def test_version() -> None:
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0 and result.stdout.strip() == f"highalpha {__version__}"


def _history(path: Path, alpha_offset: float) -> Path:
    time = np.arange(0.0, 2.0, 0.01)
    alpha = 10.0 + np.sin(time) + alpha_offset
    lines = ["time,alpha"] + [f"{t:.17g},{a:.17g}" for t, a in zip(time, alpha, strict=True)]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_compare_exits_non_zero_outside_tolerance(tmp_path: Path) -> None:
    reference = _history(tmp_path / "a.csv", 0.0)
    close = _history(tmp_path / "b.csv", 1.0)  # within the +-1.5 deg alpha tolerance
    far = _history(tmp_path / "c.csv", 3.0)  # outside it
    same = runner.invoke(app, ["compare", str(reference), str(close)])
    assert same.exit_code == 0, same.output
    assert "PASS" in same.stdout
    apart = runner.invoke(app, ["compare", str(reference), str(far), "--json"])
    assert apart.exit_code == 1
    document = _strict(apart.stdout)
    assert document["passed"] is False and document["outside"] == ["alpha"]


def test_every_error_has_the_one_prefix() -> None:
    for args in (["model", "eval", "alpha=1"], ["nesc", "99", "--data-dir", "."]):
        result = runner.invoke(app, args)
        assert result.exit_code != 0 and result.stderr.startswith(PREFIX), result.stderr
