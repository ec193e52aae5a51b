"""Every manoeuvre of the library flies: targets followed, regime reached, envelope kept."""

from __future__ import annotations

import json

import numpy as np
import pytest

from highalpha.aero import AeroModel
from highalpha.synthetic import (
    MANOEUVRES,
    ManoeuvreError,
    check_flight,
    fly_manoeuvre,
    manoeuvre,
    vehicle_for,
    vista_truth_database,
)


@pytest.fixture(scope="module")
def truth_model() -> AeroModel:
    return AeroModel(vista_truth_database())


@pytest.fixture(scope="module")
def flights(truth_model):
    """Every manoeuvre flown once with the truth (vehicles shared per FCS configuration)."""
    vehicles = {}
    out = {}
    for name, item in MANOEUVRES.items():
        key = tuple(sorted(item.fcs.items()))
        if key not in vehicles:
            vehicles[key] = vehicle_for(item, truth_model)
        out[name] = fly_manoeuvre(item, vehicle=vehicles[key])
    return out


@pytest.mark.parametrize("name", list(MANOEUVRES))
def test_manoeuvre_flies_and_passes_its_checks(flights, name) -> None:
    flown = flights[name]
    assert flown.completed
    results = check_flight(name, flown)
    assert results, "a manoeuvre without checks proves nothing"
    failed = [r.describe() for r in results if not r.passed]
    assert not failed, failed
    kinds = {r.check.kind for r in results}
    assert "envelope" in kinds and "track" in kinds


# Alpha (deg) of the stabilised points, and the sideslip (deg) each sweep reaches either side.
STABILISED = {
    "doublets-5": (5.0, None),
    "doublets-15": (15.0, None),
    "doublets-25": (25.0, None),
    "doublets-30": (30.0, None),
    "doublets-35": (35.0, None),
    "doublets-40": (40.0, None),
    "sideslip-sweep-25": (25.0, 8.0),
    "sideslip-sweep-30": (30.0, 10.0),
    "sideslip-sweep-40": (40.0, 5.0),
}


@pytest.mark.parametrize("name", list(STABILISED))
def test_stabilised_points_hold_their_alpha_and_excite_each_axis(flights, name) -> None:
    """Once there (6 s), alpha stays within 1.5 deg of the nominal (the trim of the low-alpha
    doublets is within 0.6 deg of their label; the high-alpha points start at the truth's trim
    there). The doublets move alpha, roll rate and sideslip; the sweeps reach their sideslip on
    both sides, alpha within 0.6 deg, wings within 15 deg of level, aileron crossed over."""
    alpha, sideslip = STABILISED[name]
    frame = flights[name].frame
    settled = frame["time"].to_numpy() >= 6.0
    held = frame["alpha"].to_numpy()[settled]
    assert np.max(np.abs(held - alpha)) < 1.5
    assert abs(np.median(held) - alpha) < 0.7
    beta = frame["beta"].to_numpy()
    if sideslip is None:  # doublets
        assert np.ptp(held) > 0.7
        assert np.max(np.abs(frame["p"].to_numpy())) > 0.05  # rad/s
        assert np.ptp(beta) > 1.5
    else:
        assert beta.max() >= 0.95 * sideslip and beta.min() <= -0.95 * sideslip
        assert np.max(np.abs(held - alpha)) < 0.6
        assert np.max(np.abs(frame["phi"].to_numpy())) < 15.0
        # cross-controls: aileron against the sideslip's rolling moment on both sides
        assert frame["da"].max() > 10.0 and frame["da"].min() < -10.0


def _commanded_extremes(item, channel: str) -> list[float]:
    """The largest and smallest value the manoeuvre's schedule commands in ``channel`` (numbers
    only: "trim" points are the start, not a target)."""
    points = getattr(item, {"phi": "bank"}.get(channel, channel))
    if points is None or isinstance(points, str | int | float):
        values = [float(points)] if isinstance(points, int | float) else []
    else:
        values = [float(v) for _, v in points if not isinstance(v, str)]
    return [max(values), min(values)] if values else []


def _scheduled(item, channel: str) -> tuple[float, float, float] | None:
    """Largest and smallest value the schedule commands in ``channel``, and the manoeuvre's own
    track tolerance there; None if the channel is not scheduled to change or not tracked."""
    tolerances = [c.tolerance for c in item.checks if c.kind == "track" and c.channel == channel]
    extremes = _commanded_extremes(item, channel)
    if not tolerances or not extremes or extremes[0] == extremes[1]:
        return None
    return extremes[0], extremes[1], max(tolerances)


SCHEDULED = [
    (name, channel)
    for name, item in MANOEUVRES.items()
    for channel in ("alpha", "beta", "phi")
    if _scheduled(item, channel) is not None
]


@pytest.mark.parametrize(("name", "channel"), SCHEDULED)
def test_the_flight_reaches_the_extremes_its_schedule_commands(flights, name, channel) -> None:
    """Alpha, sideslip and bank reach the extreme values the manoeuvre's targets command, within
    the tracking tolerance the manoeuvre itself declares for that channel (the accuracy the
    pilot is asked to fly to; the reference is the schedule, not a flight). Open-loop inputs
    have no target: their excitation is judged by the design's information."""
    top, bottom, tolerance = _scheduled(MANOEUVRES[name], channel)
    values = flights[name].frame[channel].to_numpy()
    assert values.max() >= top - tolerance, (top, values.max(), tolerance)
    assert values.min() <= bottom + tolerance, (bottom, values.min(), tolerance)


def test_sideslip_sweep_holds_35_deg_alpha_while_sideslip_is_large(flights) -> None:
    frame = flights["sideslip-sweep-35-neg"].frame
    held = (frame["beta"] < -10.0).to_numpy()
    assert held.sum() * 0.01 > 10.0  # more than 10 s beyond -10 deg
    assert np.all(np.abs(frame["alpha"].to_numpy()[held] - 35.0) < 2.5)
    # the pilot yawed with the nozzle and rolled with stick and rudder
    assert np.max(np.abs(frame["nozzle_yaw"])) > 2.0
    assert frame["dr"].to_numpy()[held].mean() < -2.0  # negative rudder rolls left


def test_negative_sweep_is_stabilised_at_minus_20_deg_sideslip(flights) -> None:
    """Held at -20 deg for 4 s: sideslip at most -19.5, alpha steady, rates small, the roll held
    with cross-controls near full (the rolling moment of -20 deg sideslip needs them)."""
    frame = flights["sideslip-sweep-35-neg"].frame
    time = frame["time"].to_numpy()
    hold = (time >= 28.0) & (time <= 32.0)
    beta = frame["beta"].to_numpy()[hold]
    alpha = frame["alpha"].to_numpy()[hold]
    assert beta.max() <= -19.5 and beta.min() >= -20.7
    assert np.all(np.abs(alpha - 34.0) <= 1.0)
    for rate in ("p", "q", "r"):
        assert np.max(np.abs(frame[rate].to_numpy()[hold])) < 0.06  # rad/s
    assert frame["da"].to_numpy()[hold].max() > 18.0  # of the 20 deg the data cover
    assert frame["dr"].to_numpy()[hold].min() < -20.0
    assert frame["nozzle_yaw"].to_numpy()[hold].min() > 3.0  # yawing the nose left
    # and the flight comes back: sideslip near zero, alpha held, at the end
    end = time > 44.0
    assert np.all(np.abs(frame["beta"].to_numpy()[end]) < 2.0)


def test_roll_control_margin_at_minus_20_deg_sideslip_sets_the_alpha(truth_model) -> None:
    """Why the negative sweep holds 34 deg: the truth's static rolling moment at -20 deg
    sideslip against full aileron (the data's 20 deg) plus full rudder, from the model itself."""

    def rolling(alpha: float, **controls: float) -> float:
        inputs = {"alpha": alpha, "beta": -20.0, "dlef": 25.0, "V": 200.0, **controls}
        arrays = {k: np.array([v]) for k, v in inputs.items()}
        result = truth_model.evaluate(keep="totals", **arrays)
        return float(np.asarray(result.total["Cl"])[0])

    def share(alpha: float) -> float:
        """The share of full roll control the static rolling moment takes."""
        static = rolling(alpha)
        return static / (static - rolling(alpha, da=20.0, dr=-30.0))

    assert share(35.0) > 1.0  # cannot be held at all
    assert 0.85 < share(34.0) < 0.92  # held, with about 10 % to regulate with
    # the static moment rises with alpha beyond 35 deg (a roll-off that raises alpha diverges)
    assert rolling(36.0) > rolling(35.0) + 1e-3


def test_alpha_sweep_uses_thrust_vectoring_at_post_stall_alpha(flights) -> None:
    frame = flights["alpha-sweep-tv"].frame
    high = (frame["alpha"] > 50.0).to_numpy()
    assert high.sum() * 0.01 > 8.0
    assert np.max(np.abs(frame["nozzle_pitch"].to_numpy()[high])) > 1.0
    # the deep-stall trap near 58 deg is crossed and left again
    assert frame["alpha"].iloc[-1] < 20.0


def test_a_check_can_fail(flights) -> None:
    # The negative sweep flown but checked against the positive sweep's targets fails.
    flown = flights["sideslip-sweep-35-neg"]
    results = check_flight("sideslip-sweep-35-neg", flown)
    assert all(r.passed for r in results)
    other = flights["sideslip-sweep-35-pos"]
    wrong = check_flight("sideslip-sweep-35-neg", other)
    assert not all(r.passed for r in wrong)


def test_descriptions_are_plain_json() -> None:
    for item in MANOEUVRES.values():
        document = json.loads(json.dumps(item.describe()))
        assert document["name"] == item.name and document["checks"]
        assert document["excites"]
    with pytest.raises(ManoeuvreError, match="unknown manoeuvre"):
        manoeuvre("cobra")
