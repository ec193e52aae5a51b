"""A JSBSim flight record replayed by ``highalpha replay`` with the imported aircraft.

Reference: JSBSim's own flight (its record). The record carries JSBSim's propulsive force and
moment and the build-up's surfaces under their own names, so the replay flies the imported
database with recorded propulsion and those surfaces as model channels, from the record's states
every 5 s. It must stay within the simulator-qualification tolerances (alpha and theta 1.5 deg,
V 3 kt, p 10 % or 2 deg/s); the record's states are exact (no sensor noise), so the replay is
also far inside them (a tenth). Skipped without the ``jsbsim`` package.
"""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

pytest.importorskip("jsbsim", reason="jsbsim is not installed (bench extra)")

from highalpha.cli import app

pytestmark = pytest.mark.peer
runner = CliRunner()


@pytest.mark.parametrize(
    ("name", "altitude", "speed"), [("c172p", "4000", "100"), ("737", "15000", "280")]
)
def test_a_jsbsim_record_replays_with_its_imported_model(tmp_path, name, altitude, speed):
    folder = tmp_path / f"jsbsim-{name}"
    record = tmp_path / f"{name}.parquet"
    steps = [
        ["aircraft", "import-jsbsim", name, "--out", str(folder), "--states", "20"],
        ["jsbsim", "fly", name, "--altitude", altitude, "--speed", speed, "--out", str(record)],
    ]
    for arguments in steps:
        result = runner.invoke(app, arguments)
        assert result.exit_code == 0, result.output
    result = runner.invoke(
        app,
        [
            "replay", str(record), "--db", str(folder / "database"),
            "--aircraft", str(folder / "aircraft.yaml"), "--inputs", "surfaces",
            "--segment", "5", "--out", str(tmp_path / "replays"), "--json",
        ],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    (replay,) = json.loads(result.output)["replays"]
    assert replay["passed"] and replay["diverged_at_s"] is None, replay["failing"]
    assert replay["alpha_max_deg"] < 0.15 and replay["theta_max_deg"] < 0.15
    assert replay["V_max_ft_s"] < 0.5


def test_another_aircrafts_model_does_not_fly_the_record(tmp_path):
    """The control: the 737's flight replayed with the c172p's database leaves the tolerances."""
    folder = tmp_path / "jsbsim-c172p"
    record = tmp_path / "737.parquet"
    for arguments in (
        ["aircraft", "import-jsbsim", "c172p", "--out", str(folder), "--states", "20"],
        ["jsbsim", "fly", "737", "--altitude", "15000", "--speed", "280", "--out", str(record)],
    ):
        assert runner.invoke(app, arguments).exit_code == 0
    result = runner.invoke(
        app,
        [
            "replay", str(record), "--db", str(folder / "database"),
            "--aircraft", str(folder / "aircraft.yaml"), "--inputs", "surfaces",
            "--out", str(tmp_path / "replays"), "--json",
        ],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    (replay,) = json.loads(result.output)["replays"]
    assert not replay["passed"] and {"alpha", "V"} <= set(replay["failing"])
