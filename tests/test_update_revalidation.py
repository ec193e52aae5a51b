"""Re-validation replays: the truth model reproduces its flight; a changed model does not."""

from __future__ import annotations

import numpy as np
import pytest

from highalpha.aero import AeroModel
from highalpha.database import Edit, apply_edits
from highalpha.synthetic import bundled_campaign, load_campaign, vista_truth_database
from highalpha.synthetic.replays import flight_history, replay_source
from highalpha.validation.replay import replay_conditioning, replay_flight


@pytest.fixture(scope="module")
def doublets():
    """The bundled doublets at 11 deg alpha (where the airframe is unstable open loop)."""
    _, points = load_campaign(bundled_campaign())
    point = next(p for p in points if p.manoeuvre().name == "doublets-10")
    truth = AeroModel(vista_truth_database())
    return point, truth, replay_source(point, truth, pilot_segment_s=10.0)


def test_the_truth_model_reproduces_its_flight_in_both_replays(doublets) -> None:
    point, truth, flight = doublets
    # The flight history is the recorded truth at the record's sample times.
    recorded = point.truth()
    history = flight.history.frame
    at = np.searchsorted(history["time"].to_numpy(), recorded["time"].to_numpy() - 1e-9)
    np.testing.assert_allclose(history["alpha"].to_numpy()[at], recorded["alpha"], atol=1e-5)
    for result in replay_flight(flight, {"truth": truth}):
        assert result.passed, (result.kind, result.failing)
        worst = result.comparison["max_abs_difference"]  # tolerances 1.5 deg, 5 ft/s
        assert worst["alpha"] < 1e-4 and worst["V"] < 1e-3, result.kind


def test_pilot_segments_restart_from_the_flights_fcs_state(doublets) -> None:
    _, truth, flight = doublets
    (result,) = replay_flight(flight, {"truth": truth}, pilot_segment_s=10.0, kinds=("pilot",))
    assert result.segment_s == 10.0 and result.passed
    # Restarts at 10 and 20 s from the flight's states and FCS state continue the flight.
    assert result.comparison["max_abs_difference"].max() < 1e-9


def test_an_open_loop_surface_replay_measures_the_instability_not_the_model(doublets) -> None:
    _, truth, flight = doublets
    whole = replay_flight(flight, {"truth": truth}, surface_segment_s=None)
    surfaces = next(r for r in whole if r.kind == "surfaces")
    # Even the exact model departs over 30 s open loop: a 1e-7 deg start difference grows.
    assert not surfaces.passed
    assert surfaces.comparison.loc["alpha", "max_abs_difference"] > 1.5


def test_a_changed_model_is_caught_and_named(doublets) -> None:
    _, truth, flight = doublets
    changed = AeroModel(
        apply_edits(
            truth.database,
            [Edit("add", "Cm_basic", region={"alpha": (0.0, 30.0)}, value=0.02)],
            "pitching moment changed",
        )
    )
    results = {r.kind: r for r in replay_flight(flight, {"changed": changed})}
    # Through the FCS the stabilator takes up the pitching moment and the speed drifts; open
    # loop the moment shows directly in alpha.
    assert not results["pilot"].passed
    assert "alpha" in results["surfaces"].failing
    row = results["surfaces"].row()
    assert row["segment_s"] == 5.0 and row["alpha_max_deg"] > 1.5


def test_bad_arguments(doublets) -> None:
    point, truth, flight = doublets
    with pytest.raises(ValueError, match="surface_segment_s must be > 0"):
        replay_flight(flight, {"truth": truth}, surface_segment_s=0.0)
    with pytest.raises(ValueError, match="pilot_segment_s must be > 0"):
        replay_flight(flight, {"truth": truth}, pilot_segment_s=-1.0)
    with pytest.raises(ValueError, match="unknown replay kind 'stick'"):
        replay_flight(flight, {"truth": truth}, kinds=("stick",))
    other = AeroModel(apply_edits(truth.database, [Edit("scale", "Cm_basic", value=1.01)], "x"))
    with pytest.raises(ValueError, match="not the one the flight was flown with"):
        flight_history(point, other)


def test_the_replays_left_outside_fail_even_for_the_truth_nudged() -> None:
    # What the fitted update leaves outside the tolerances (the -20 deg sideslip sweeps at
    # 34 deg alpha, aileron at 90% of full) cannot be judged at any accuracy a fit reaches: the
    # truth model itself, nudged by CZ +0.001 (1/25 of one slice's CZ noise sigma, 0.4% of the
    # 0.25 it differs by) or Cl +5e-5 (1/20 of one slice's Cl sigma), leaves the tolerances in
    # both the 5 s surface segments and the 10 s pilot segments. A point the pilot does not
    # hold at full lateral control (doublets at 10 deg alpha) takes the same nudges in its stride.
    _, points = load_campaign(bundled_campaign())
    truth = AeroModel(vista_truth_database())
    for name, ill_conditioned in (("sideslip-sweep-35-neg", True), ("doublets-10", False)):
        point = next(p for p in points if p.manoeuvre().name == name)
        flight = replay_source(point, truth, pilot_segment_s=10.0)
        replays = replay_flight(flight, {"truth": truth}, kinds=("surfaces",))
        replays += replay_flight(flight, {"truth": truth}, pilot_segment_s=10.0, kinds=("pilot",))
        assert all(r.passed for r in replays)
        found = replay_conditioning(flight, truth, replays)
        # which of the two nudges flips a chaotic replay is not a property; that one does is
        assert all(bool(nudges) == ill_conditioned for nudges in found), (name, found)
    # The same, compared with the flight directly, by more than the tolerance's edge.
    point = next(p for p in points if p.manoeuvre().name == "sideslip-sweep-35-neg")
    nudged = AeroModel(
        apply_edits(truth.database, [Edit("add", "Cl_basic", value=5e-5)], "Cl nudged")
    )
    (surfaces,) = replay_flight(
        replay_source(point, truth), {"nudged": nudged}, kinds=("surfaces",)
    )
    assert np.degrees(surfaces.row()["p_max_rad_s"]) > 3.0
