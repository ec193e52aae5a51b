"""An imported JSBSim aircraft trimmed and flown from the command line with its declared surfaces.

References: the analytic response of a first-order lag with a rate limit to a piecewise-constant
command (ramp at the rate limit while the error exceeds ``rate * tau``, then the exponential),
the equilibrium of a trim (no motion before the input), and a pitch damper's purpose (it takes
pitch-rate energy out: the rate decays faster than with FCS none). The c172p comes from JSBSim's
package through ``highalpha aircraft import-jsbsim``; its elevator is given a 0.05 s lag and a
20 deg/s rate limit (JSBSim's c172p has neither) so both show in a 2 deg doublet.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

pytest.importorskip("jsbsim", reason="jsbsim is not installed (bench extra)")

from highalpha.cli import app
from highalpha.sim.history import History, read_history

pytestmark = pytest.mark.peer

RUNNER = CliRunner()
TAU_S, RATE_DEG_S = 0.05, 20.0
# the CLI's pitch doublet: 2 deg for 1 s each way from t = 1 s
START_S, WIDTH_S, AMPLITUDE_DEG = 1.0, 1.0, 2.0
DAMPER = """
import math


def pitch_damper(time_s, measurements, pilot):
    # nose-up rate -> trailing edge down (positive elevator pitches the nose down)
    return {"elevator": pilot["elevator"] + 0.5 * math.degrees(measurements["q"])}
"""


def _invoke(*args: str) -> str:
    result = RUNNER.invoke(app, list(args))
    assert result.exit_code == 0, result.output
    return result.output


@pytest.fixture(scope="module")
def imported(tmp_path_factory) -> Path:
    """The imported c172p with an elevator actuator (and one copy flown by a pitch damper)."""
    root = tmp_path_factory.mktemp("declared")
    _invoke("aircraft", "import-jsbsim", "c172p", "--out", str(root / "c172p"), "--states", "0")
    document = yaml.safe_load((root / "c172p" / "aircraft.yaml").read_text())
    elevator = document["surfaces"]["elevator"]
    elevator["actuator"] = {"value": TAU_S, "unit": "s", "source": "test"}
    elevator["rate"] = {"value": RATE_DEG_S, "unit": "deg/s", "source": "test"}
    for name, fcs in (("none", "none"), ("damper", "c172_pitch_damper:pitch_damper")):
        folder = root / name
        folder.mkdir()
        (folder / "aircraft.yaml").write_text(yaml.safe_dump(document | {"fcs": fcs}))
    (root / "damper" / "c172_pitch_damper.py").write_text(DAMPER)
    return root


def _fly(root: Path, name: str) -> History:
    out = root / f"{name}.parquet"
    args = ["--aircraft", str(root / name), "--db", str(root / "c172p" / "database")]
    condition = ["--altitude", "4000", "--airspeed", "100"]
    if not out.exists():  # each flight once per module
        _invoke("sim", "pitch-doublet", *args, *condition, "--out", str(out))
    return read_history(out)


def _lagged(x0: float, command: float, t: np.ndarray) -> np.ndarray:
    """Rate-limited first-order lag from ``x0`` towards a held ``command`` (analytic)."""
    error = command - x0
    direction = math.copysign(1.0, error)
    t1 = max(abs(error) - RATE_DEG_S * TAU_S, 0.0) / RATE_DEG_S
    left = min(abs(error), RATE_DEG_S * TAU_S)
    ramp = x0 + direction * RATE_DEG_S * t
    lag = command - direction * left * np.exp(-(t - t1) / TAU_S)
    return np.where(t < t1, ramp, lag)


def test_trim_and_doublet_from_the_command_line(imported):
    text = _invoke(
        "trim",
        "--aircraft",
        str(imported / "none"),
        "--db",
        str(imported / "c172p" / "database"),
        "--altitude",
        "4000",
        "--airspeed",
        "100",
    )
    assert "wings-level at 4000 ft" in text and "elevator" in text

    history = _fly(imported, "none")
    trim = history.metadata["trim"]
    time = history["time"]
    elevator = history["input.elevator"]
    # the analytic actuator through the doublet's three held commands
    base = trim["surfaces"]["elevator"]
    expected = np.full(time.size, base)
    x = base
    for begin, command in (
        (START_S, base + AMPLITUDE_DEG),
        (START_S + WIDTH_S, base - AMPLITUDE_DEG),
        (START_S + 2 * WIDTH_S, base),
    ):
        inside = time >= begin - 1e-9
        expected[inside] = _lagged(x, command, time[inside] - begin)
        x_end = _lagged(x, command, np.array([WIDTH_S]))[0]
        x = x_end
    # same arithmetic: round-off of the exponentials only
    np.testing.assert_allclose(elevator, expected, rtol=0, atol=1e-9)
    assert np.ptp(elevator) > 3.0 * AMPLITUDE_DEG / 2.0  # the rate limit and lag are in play

    # in trim before the doublet: the trim leaves < 1e-7 rad/s^2 and < 1e-6 ft/s^2, so over 1 s
    # q stays below 1e-7 rad/s and alpha within 1e-6 deg (V = 169 ft/s)
    before = time < START_S
    assert np.max(np.abs(history["q"][before])) < 1e-7
    alpha = history["alpha"]
    assert np.max(np.abs(alpha[before] - trim["alpha_deg"])) < 1e-6
    # and the doublet moves it well beyond that
    assert np.ptp(history["q"]) > 0.05


@pytest.mark.slow  # one Python call and two compiled entries per step: ~30 s
def test_a_pitch_damper_callable_damps_the_pitch_rate(imported):
    free = _fly(imported, "none")
    damped = _fly(imported, "damper")
    assert damped.metadata["fcs"] == "c172_pitch_damper:pitch_damper"
    after = free["time"] >= START_S + 2 * WIDTH_S + 0.5
    q_free = np.abs(free["q"][after]).max()
    q_damped = np.abs(damped["q"][after]).max()
    assert q_damped < 0.5 * q_free, (q_damped, q_free)
    # the damper's elevator differs from the pilot's command only where q is not zero
    before = free["time"] < START_S
    np.testing.assert_allclose(
        damped["input.elevator"][before],
        free["input.elevator"][before],
        rtol=0,
        atol=1e-9,
    )
    # the Python-stepped flight ends where the one compiled run of its surfaces ends
    np.testing.assert_allclose(
        damped.metadata["fcs_stepped_final_state"], damped.metadata["final_state"], rtol=1e-9
    )
