"""The README's examples, run as written.

Each ``sh`` block runs as one ``bash -e`` script in a fresh folder that holds the repository's
``docs/`` (the examples read ``docs/formats/examples``), with the installed ``highalpha`` on the
path; the ``python`` block runs as it is. References: the build-up's own identity (a total is the
sum of its components), the library evaluation at the inputs the command echoes, the fitted
database's change (only the table the fit names), and the files each command says it writes.
The flight-test block flies the bundled plan again (5 to 6 minutes: slow job); the JSBSim block
needs the ``jsbsim`` package (peer job).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from highalpha.aero import load_model

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
BLOCKS = re.findall(r"```(\w+)\n(.*?)```", README, flags=re.DOTALL)


def _block(language: str, first_command: str) -> str:
    found = [text for lang, text in BLOCKS if lang == language and first_command in text]
    assert len(found) == 1, f"README: one {language} block with {first_command!r}"
    return found[0]


def _run(script: str, folder: Path, timeout: float) -> subprocess.CompletedProcess[str]:
    (folder / "docs").symlink_to(ROOT / "docs", target_is_directory=True)
    environment = dict(os.environ)
    environment["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{environment['PATH']}"
    result = subprocess.run(
        ["bash", "-e", "-c", script],
        cwd=folder,
        env=environment,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
    assert result.returncode == 0, f"{result.stdout[-2000:]}\n{result.stderr[-2000:]}"
    return result


def test_the_python_example_runs_and_its_total_is_the_sum_of_its_components():
    namespace: dict[str, object] = {}
    exec(_block("python", "load_model"), namespace)  # the README's own text
    result = namespace["result"]
    total = result.total["Cl"]
    parts = result.components["Cl"]
    assert {"basic", "aileron", "rotary"} <= set(parts)
    assert abs(sum(parts.values()) - total) <= 1e-12 * max(1.0, abs(total))
    assert "CL" in result.wind_axes()


def test_the_model_commands_run_and_eval_is_the_library_at_its_echoed_inputs(tmp_path):
    script = _block("sh", "highalpha model eval")
    # the JSON line of `model eval` (the first command) is checked against the library
    result = _run(script, tmp_path, timeout=600)
    document = json.loads(result.stdout[: result.stdout.index("\n}\n") + 2])
    inputs = {name: entry["value"] for name, entry in document["inputs"].items()}
    library = load_model("f16").evaluate(**inputs)
    for coefficient, value in document["total"].items():
        # the JSON rounds to the coefficients' precision: 4 significant digits, 1e-5 at least
        exact = float(library.total[coefficient])
        assert abs(value - exact) <= max(5e-4 * abs(exact), 1e-5), (coefficient, value, exact)
    assert any((tmp_path / "plots").glob("*.png"))


@pytest.mark.slow
def test_the_flight_test_example_runs(tmp_path):
    script = _block("sh", "highalpha flighttest campaign")
    result = _run(script, tmp_path, timeout=1800)
    campaign = tmp_path / "campaign"
    assert len(list(campaign.glob("F0*/TP0*/record.parquet"))) == 24
    for path in ("checked", "coefficients.parquet", "report", "f16-v2", "replays", "f16-v2b"):
        assert (campaign / path).exists(), path
    # the hand-applied edit file reproduces the fitted database; the diff names only CZ_basic
    fitted = load_model(str(campaign / "f16-v2")).database.tables["CZ_basic"].values
    applied = load_model(str(campaign / "f16-v2b")).database.tables["CZ_basic"].values
    np.testing.assert_array_equal(fitted, applied)
    assert "1 table(s) differ" in result.stdout and "CZ_basic: changed" in result.stdout


@pytest.mark.peer
@pytest.mark.slow
def test_the_other_sources_example_runs(tmp_path):
    pytest.importorskip("jsbsim", reason="jsbsim is not installed (bench extra)")
    script = _block("sh", "highalpha aircraft import-jsbsim")
    result = _run(script, tmp_path, timeout=1800)
    assert "PASS: every channel within tolerance" in result.stdout
    for path in (
        "jsbsim-737/database",
        "737-overdrive",
        "737-replays",
        "737-doublet.parquet",
        "sources/f16-vista",
    ):
        assert (tmp_path / path).exists(), path
