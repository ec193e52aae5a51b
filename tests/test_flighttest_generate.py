"""Synthetic test points and campaigns: files, truth, replays, the bundled example campaign."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from highalpha.aero import AeroModel
from highalpha.cli.flighttest import campaign_command, generate_command
from highalpha.database import Database, load_database
from highalpha.sim import InitialCondition, simulate
from highalpha.synthetic import (
    VISTA_DEMO_PLAN,
    CampaignPlan,
    GenerationError,
    PlannedPoint,
    Schedule,
    SensorSuite,
    bundled_campaign,
    generate,
    generate_campaign,
    load_campaign,
    vehicle_for,
    vista_truth_database,
)


@pytest.fixture(scope="module")
def truth() -> Database:
    return vista_truth_database()


@pytest.fixture(scope="module")
def doublets(truth, tmp_path_factory):
    folder = tmp_path_factory.mktemp("tp") / "doublets"
    return generate(truth, "doublets-10", folder, sensors=SensorSuite.ideal(), seed=3)


def test_truth_database_differs_from_the_model_as_the_1997_tests_found(truth) -> None:
    model = load_database("f16")
    alpha = model.tables["CZ_basic"].axes[0].values
    dz = truth.tables["CZ_basic"].values - model.tables["CZ_basic"].values
    inside = (alpha >= 22.5) & (alpha <= 50.0)
    np.testing.assert_allclose(dz[inside], 0.25)  # -CZ, the normal force, 0.25 lower
    assert np.all(dz[alpha <= 17.5] == 0.0) and np.all(dz[alpha >= 55.0] == 0.0)
    cl = truth.tables["Cl_basic"]
    beta = cl.axes[1].values
    zero = int(np.flatnonzero(beta == 0.0)[0])
    for a in (35.0, 40.0, 45.0):
        i = int(np.flatnonzero(alpha == a)[0])
        values = cl.values[i]
        # negative sideslip is the mirror image of positive: C(-b) = 2 C(0) - C(b)
        np.testing.assert_allclose(values[:zero], 2 * values[zero] - values[::-1][:zero])
        assert not np.allclose(values, model.tables["Cl_basic"].values[i])
    i = int(np.flatnonzero(alpha == 25.0)[0])
    np.testing.assert_array_equal(cl.values[i], model.tables["Cl_basic"].values[i])
    assert len(truth.history) == len(model.history) + 1
    assert truth.digest == vista_truth_database().digest  # reproducible


def test_a_test_point_writes_record_truth_inputs_and_description(doublets, truth) -> None:
    folder = doublets.folder
    names = {p.name for p in folder.iterdir()}
    assert names == {
        "record.parquet",
        "record.parquet.yaml",
        "truth.parquet",
        "inputs.parquet",
        "test_point.json",
    }
    description = json.loads((folder / "test_point.json").read_text())
    assert description["truth_database"]["digest"] == truth.digest
    assert description["manoeuvre"]["name"] == "doublets-10"
    assert description["sensors"]["rate_hz"] == 50.0 and description["sensors"]["seed"] == 3
    assert all(c["passed"] for c in description["checks"])
    assert len(description["start"]["state"]) == 14
    record = doublets.record()
    assert record.info.flight == "F01" and record.info.test_point == "TP01"
    assert record.sample_rate == pytest.approx(50.0)
    truth_frame = doublets.truth()
    np.testing.assert_allclose(truth_frame["time"], record.time)
    assert {"CX", "Cn", "CZ.basic", "Cl.basic", "Cm.pitch_damping"} <= set(truth_frame.columns)
    # the coefficients are the sums of their components (float32 files: to 1e-6)
    for c in ("CX", "CY", "CZ", "Cl", "Cm", "Cn"):
        parts = [k for k in truth_frame.columns if k.startswith(c + ".")]
        np.testing.assert_allclose(truth_frame[parts].sum(axis=1), truth_frame[c], atol=2e-6)
    # ideal sensors: the record's rates are the truth's (float32 in the truth file)
    np.testing.assert_allclose(record.get("q"), truth_frame["q"], rtol=1e-6, atol=1e-9)
    inputs = doublets.inputs()
    assert inputs["time"].iloc[1] == pytest.approx(0.01)  # every simulation step
    assert len(inputs) == 3001


def test_replays_of_the_inputs_reproduce_the_flight(doublets, truth) -> None:
    """Surface positions with the FCS bypassed, and pilot inputs through the FCS."""
    item = doublets.manoeuvre()
    vehicle = vehicle_for(item, AeroModel(truth))
    frame = doublets.inputs()
    reference = doublets.truth()
    ten = reference["time"] <= 10.0
    # bypassing the FCS: the surfaces from the file drive the same start
    start = vehicle.replace()  # same vehicle
    state = doublets.initial_state()
    surfaces = frame.iloc[0][["dh", "da", "dd", "dr", "dlef", "dsb", "nozzle_pitch", "nozzle_yaw"]]
    pilot = np.zeros(12)
    pilot[3] = frame["throttle"].iloc[0]
    initial = InitialCondition(state, pilot, surfaces.to_numpy(float))
    replay = simulate(
        start, initial, doublets.recorded_input("surfaces"), duration=10.0, dt=0.01
    ).frame
    alpha = np.interp(reference["time"][ten], replay["time"], replay["alpha"])
    np.testing.assert_allclose(alpha, reference["alpha"][ten], atol=2e-3)
    # through the FCS from the same trim: the pilot's inputs fly the same flight
    trimmed = item.start(vehicle)
    replay = simulate(
        vehicle, trimmed, doublets.recorded_input("pilot"), duration=10.0, dt=0.01
    ).frame
    alpha = np.interp(reference["time"][ten], replay["time"], replay["alpha"])
    np.testing.assert_allclose(alpha, reference["alpha"][ten], atol=2e-3)
    beta = np.interp(reference["time"][ten], replay["time"], replay["beta"])
    np.testing.assert_allclose(beta, reference["beta"][ten], atol=2e-3)


def test_existing_folders_are_not_replaced_by_accident(doublets, truth, tmp_path) -> None:
    with pytest.raises(GenerationError, match="not empty"):
        generate(truth, "doublets-10", doublets.folder)
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep")
    with pytest.raises(GenerationError, match="refusing"):
        generate(truth, "doublets-10", foreign, overwrite=True)
    assert (foreign / "notes.txt").read_text() == "keep"
    with pytest.raises(GenerationError, match="rate_hz"):
        generate(truth, "doublets-10", tmp_path / "x", rate_hz=0)


def test_a_small_campaign_and_the_commands(truth, tmp_path) -> None:
    plan = CampaignPlan(
        "two",
        "two points",
        (PlannedPoint("F07", "TP01", "doublets-10"), PlannedPoint("F07", "TP02", "rolls-30")),
        rate_hz=25.0,
        noise=False,
    )
    points = generate_campaign(truth, plan, tmp_path / "c")
    document, loaded = load_campaign(tmp_path / "c")
    assert [p.label for p in loaded] == ["F07/TP01", "F07/TP02"] == [p.label for p in points]
    assert document["truth_database"]["digest"] == truth.digest
    assert Database.load(tmp_path / "c" / "truth_database").digest == truth.digest
    assert loaded[1].record().sample_rate == pytest.approx(25.0)
    plan_file = tmp_path / "plan.json"
    plan_file.write_text(json.dumps(plan.to_dict()))
    assert CampaignPlan.load(plan_file) == plan
    again = campaign_command("vista-truth", plan_file, tmp_path / "c", overwrite=True, noise=True)
    assert again[0].description["sensors"]["noise"]["ax"] > 0
    point = generate_command("f16", "rolls-45", tmp_path / "one", rate_hz=20.0, noise=False)
    assert point.description["truth_database"]["name"] == "f16"
    assert point.record().sample_rate == pytest.approx(20.0)
    with pytest.raises(GenerationError, match="repeated"):
        CampaignPlan("x", "", (PlannedPoint("F", "T", "rolls-30"),) * 2)
    with pytest.raises(ValueError, match="unknown manoeuvre"):
        CampaignPlan("x", "", (PlannedPoint("F", "T", "cobra"),))


def test_the_stored_files_hold_the_flight_exactly(doublets, truth) -> None:
    """The truth file leaves out the surfaces (the inputs file has them) and the components
    identically zero; the record file is recompressed. Read back, both are what was flown and
    recorded, to the last bit (the truth as float32)."""
    import pyarrow.parquet as pq

    from highalpha.synthetic.manoeuvres import fly_manoeuvre
    from highalpha.synthetic.sensors import record_flight
    from highalpha.synthetic.storage import TRUTH_FROM_INPUTS
    from highalpha.synthetic.truth import truth_frame

    item = doublets.manoeuvre()
    vehicle = vehicle_for(item, AeroModel(truth))
    flown = fly_manoeuvre(item, vehicle=vehicle)
    stored = pq.read_table(doublets.folder / "truth.parquet").column_names
    assert not set(TRUTH_FROM_INPUTS) & set(stored)
    assert "CX.speed_brake" not in stored  # the speed brake stays in: zero throughout
    expected = truth_frame(flown, np.asarray(doublets.record().time), vehicle.aircraft)
    read = doublets.truth()
    assert list(read.columns) == list(expected.columns)
    for name in expected.columns:
        want = expected[name].to_numpy()
        if want.dtype.kind == "f" and name != "time":
            want = want.astype(np.float32)
        np.testing.assert_array_equal(read[name].to_numpy(), want, err_msg=name)
    assert np.all(read["CX.speed_brake"] == 0.0) and np.any(read["dh"] != 0.0)
    suite = replace(SensorSuite.ideal(), rate_hz=50.0, seed=3)  # as generated
    recorded = record_flight(flown.history, suite, aircraft=vehicle.aircraft)
    record = doublets.record()
    for name in recorded.recorded:
        np.testing.assert_array_equal(record.get(name), recorded.get(name), err_msg=name)


def test_the_bundled_campaign_is_the_documented_one() -> None:
    folder = bundled_campaign("vista_demo")
    document, points = load_campaign(folder)
    assert document["plan"] == VISTA_DEMO_PLAN.to_dict()
    assert len(points) == 24
    assert {p.description["flight"] for p in points} == {f"F0{i}" for i in range(1, 7)}
    truth = Database.load(folder / "truth_database")
    assert truth.digest == vista_truth_database().digest == document["truth_database"]["digest"]
    manoeuvres = [p.description["manoeuvre"]["name"] for p in points]
    assert {"alpha-sweep-tv", "sideslip-sweep-35-neg", "departure-50", "departure-45"} <= set(
        manoeuvres
    )
    assert manoeuvres.count("sideslip-sweep-35-neg") == 2  # a repeat, another noise seed
    seeds = [p.description["sensors"]["seed"] for p in points]
    assert len(set(seeds)) == len(seeds)
    files = [f for f in folder.rglob("*") if f.is_file()]
    total = sum(f.stat().st_size for f in files)
    per_point = sum(f.stat().st_size for f in files if f.suffix == ".parquet") / len(points)
    assert total < 16e6  # small enough to ship (15.5 MB, the truth database 2.2 MB of it)
    assert per_point < 0.65e6  # 0.54 MB a point: was 0.92 before the files were compacted
    for point in points:
        assert all(c["passed"] for c in point.description["checks"]), point.label
        record = point.record()
        assert record.sample_rate == pytest.approx(50.0)
        assert len(record) == len(point.truth())
        assert record.noise["ax"] > 0.0  # recorded with the default instrumentation noise
    sweep = next(p for p in points if p.description["manoeuvre"]["name"] == "alpha-sweep-tv")
    assert sweep.truth()["alpha"].max() > 60.0
    inputs = pd.read_parquet(sweep.folder / "inputs.parquet")
    assert {"pitch_force", "nozzle_yaw_command", "dh", "nozzle_pitch"} <= set(inputs.columns)
    with pytest.raises(GenerationError, match="no bundled campaign"):
        bundled_campaign("nope")


def _target(points, start: float) -> Schedule | None:
    """A manoeuvre's target as a schedule, "trim" standing for the flight's start value."""
    if points is None:
        return None
    if isinstance(points, str | int | float):
        return Schedule.constant(start if isinstance(points, str) else float(points))
    return Schedule(
        tuple(float(t) for t, _ in points),
        tuple(start if isinstance(v, str) else float(v) for _, v in points),
    )


def _tracked_within(item, channel: str, time: np.ndarray) -> np.ndarray:
    """The tolerance the manoeuvre's passed track checks bound ``channel`` by at each time
    (inf where no check covers it)."""
    bound = np.full(time.shape, np.inf)
    for check in item.checks:
        if check.kind == "track" and check.channel == channel:
            inside = (time >= check.window[0]) & (time <= check.window[1])
            bound[inside] = np.minimum(bound[inside], check.tolerance)
    return bound


#: Regions of the truth (alpha range, sideslip condition): where it differs from the model
#: (normal force 22.5..50 deg; rolling moment at negative sideslip 35..45, blended from 30 and
#: to 50) and where it is the model.
REGIONS = {
    "normal_force": ((22.5, 50.0), None),
    "rolling_moment": ((30.0, 50.0), ("<", -1.0)),
    "rolling_moment_large": ((33.0, 45.0), ("<", -5.0)),
    "low_alpha": ((-90.0, 17.5), None),
    "deep_stall": ((55.0, 90.0), None),
    "positive_sideslip": ((30.0, 50.0), (">", 1.0)),
}


def _in_region(alpha, beta, region, alpha_margin, beta_margin) -> np.ndarray:
    (low, high), side = region
    inside = (alpha >= low + alpha_margin) & (alpha <= high - alpha_margin)
    if side is not None:
        sign, edge = side
        inside &= beta < edge - beta_margin if sign == "<" else beta > edge + beta_margin
    return inside


def test_the_bundled_campaign_flies_every_region_its_plan_commands() -> None:
    """Seconds of flight (50 Hz truth samples) in each region of the truth, against the seconds
    the plan guarantees: the instants where the targets lie inside the region by more than the
    tolerance the passed track checks hold alpha and sideslip to. The plan must command every
    region (the campaign's purpose), and the flights must be there at least that long."""
    _, points = load_campaign(bundled_campaign("vista_demo"))
    flown = dict.fromkeys(REGIONS, 0.0)
    guaranteed = dict.fromkeys(REGIONS, 0.0)
    for point in points:
        item = point.manoeuvre()
        truth = point.truth()
        time = truth["time"].to_numpy()
        alpha, beta = truth["alpha"].to_numpy(), truth["beta"].to_numpy()
        alpha_target = _target(item.alpha, float(alpha[0]))
        beta_target = _target(item.beta, float(beta[0]))
        alpha_bound = _tracked_within(item, "alpha", time)
        beta_bound = _tracked_within(item, "beta", time)
        for name, region in REGIONS.items():
            flown[name] += np.count_nonzero(_in_region(alpha, beta, region, 0.0, 0.0)) / 50.0
            if alpha_target is None or beta_target is None:
                continue
            sure = _in_region(
                alpha_target(time), beta_target(time), region, alpha_bound, beta_bound
            )
            guaranteed[name] += np.count_nonzero(sure & np.isfinite(alpha_bound)) / 50.0
    for name in REGIONS:
        assert guaranteed[name] > 0.0, (name, "the plan commands no flight there")
        assert flown[name] >= guaranteed[name], (name, flown[name], guaranteed[name])
