"""The NESC DAVE-ML models: embedded check data, and independent references where there is none.

Every model under ../shared/data/nesc/models is read and its embedded check data run at the
file's own tolerances (one test per model). Only F16_aero (16 cases) and F16_prop (9 cases) carry
check data; the other models are checked against references that do not come from the model's
own numbers: body geometry (brick, cannonball), the F-16 reference data of the project notes,
the NESC case descriptions (navigator start states), a peer simulation's aerodynamic moments
(brick, NESC case 3) and the control laws as the files' descriptions state them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from highalpha.daveml import DaveMLModel, read_daveml

F16 = "F16_package/F16_S119_source"

#: Every model file, with the number of embedded static check cases it carries.
MODEL_CHECK_CASES = {
    f"{F16}/F16_aero.dml": 16,
    f"{F16}/F16_prop.dml": 9,
    f"{F16}/F16_inertia.dml": 0,
    f"{F16}/F16_control.dml": 0,
    f"{F16}/F16_gnc.dml": 0,
    "brick_aero.dml": 0,
    "brick_inertia.dml": 0,
    "cannonball_aero.dml": 0,
    "cannonball_inertia.dml": 0,
    "orbital_cylinder_inertia.dml": 0,
    "orbital_sphere_inertia.dml": 0,
    "orbital_station_inertia.dml": 0,
    "two-stage_package/twostage_aero.dml": 0,
    "two-stage_package/twostage_inertia.dml": 0,
    "two-stage_package/twostage_prop.dml": 0,
}

FT_PER_NMI = 6076.12  # the value the F-16 GNC file uses
G0_FT_S2 = 32.174


@pytest.fixture(scope="module")
def model(nesc_models_dir: Path) -> Callable[[str], DaveMLModel]:
    """Read a NESC model by its path under the models folder."""
    return lambda relative: read_daveml(nesc_models_dir / relative)


def test_every_model_file_is_listed(nesc_models_dir):
    found = {p.relative_to(nesc_models_dir).as_posix() for p in nesc_models_dir.rglob("*.dml")}
    assert found == set(MODEL_CHECK_CASES)


@pytest.mark.parametrize("relative", sorted(MODEL_CHECK_CASES))
def test_embedded_check_data_pass(relative, model):
    results = model(relative).run_check_cases()
    assert len(results) == MODEL_CHECK_CASES[relative]
    for result in results:
        assert result.passed, str(result)
        # Internal values carry no tolerance in the standard; the files' values are printed to
        # full precision, so hold them to 1e-9 relative.
        for internal in result.internals:
            assert internal.error <= 1e-9 * max(1.0, abs(internal.expected)), (
                result.name,
                internal,
            )


def test_f16_aero_check_margins(model):
    """Worst case of the 16 aero shots is far inside the 1e-6 tolerance (values to 1e-11)."""
    results = model(f"{F16}/F16_aero.dml").run_check_cases()
    assert max(r.max_error for r in results) < 1e-10
    assert {r.tolerance for r in results} == {1e-6}


def test_f16_prop_check_outputs_are_rounded_elsewhere(model):
    """Quirk: two prop check outputs differ from the file's own internal value by up to 95 % of
    the tolerance (9298.8926 vs 9298.892031035, tol 6e-4); the internal values match us to 1e-12."""
    results = {r.name: r for r in model(f"{F16}/F16_prop.dml").run_check_cases()}
    above = results["middle of envelope, greater than mil power"]
    fex = next(s for s in above.outputs if s.var_id == "FEX")
    internal = next(s for s in above.internals if s.var_id == "FEX")
    assert internal.error < 1e-9
    assert fex.error == pytest.approx(9298.8926 - 9298.892031035, abs=1e-9)
    assert 0.9 < above.worst_ratio <= 1.0


def test_f16_aero_vectorised_equals_pointwise(model):
    aero = model(f"{F16}/F16_aero.dml")
    rng = np.random.default_rng(7)
    n = 64
    inputs = {
        "vt": rng.uniform(150.0, 900.0, n),
        "alpha": rng.uniform(-15.0, 50.0, n),  # beyond the tables on both sides
        "beta": rng.uniform(-35.0, 35.0, n),
        "p": rng.uniform(-3.0, 3.0, n),
        "q": rng.uniform(-1.0, 1.0, n),
        "r": rng.uniform(-1.0, 1.0, n),
        "el": rng.uniform(-30.0, 30.0, n),
        "ail": rng.uniform(-25.0, 25.0, n),
        "rdr": rng.uniform(-30.0, 30.0, n),
    }
    vectorised = aero.evaluate(inputs)
    for k in range(n):
        point = aero.evaluate({name: float(values[k]) for name, values in inputs.items()})
        for var_id, value in point.items():
            assert value.shape == ()
            assert value == vectorised[var_id][k], (var_id, k)


def test_f16_aero_against_morelli_build_up(model):
    """cz = czt (1 - (beta/rtd)^2) - 0.19 el/25 + cq2v czq, from the f16_aero.m script in the file,
    with czt and czq read off the Stevens & Lewis tables at alpha = 10 deg (-0.731, -31.2)."""
    out = model(f"{F16}/F16_aero.dml").evaluate(
        {
            "vt": 500.0,
            "alpha": 10.0,
            "beta": 4.0,
            "p": 0,
            "q": 0.2,
            "r": 0,
            "el": 5.0,
            "ail": 0,
            "rdr": 0,
        }
    )
    rtd = 180 / 3.14159265  # the file's own constant, not 180/pi
    expected = -0.731 * (1 - (4.0 / rtd) ** 2) - 0.19 * 5.0 / 25 + 11.32 * 0.2 / 1000 * -31.2
    assert float(out["cz"]) == pytest.approx(expected, abs=1e-12)
    assert float(out["rtd"]) == pytest.approx(57.29577957855229, abs=1e-12)


def test_f16_aero_holds_end_values_outside_tables(model):
    """extrapolate="neither": alpha 60 gives the alpha 45 value (CZq table ends at -35.3)."""
    out = model(f"{F16}/F16_aero.dml").evaluate(
        {
            "vt": 500.0,
            "alpha": np.array([45.0, 60.0]),
            "beta": 0,
            "p": 0,
            "q": 0,
            "r": 0,
            "el": 0,
            "ail": 0,
            "rdr": 0,
        }
    )
    assert out["czq"].tolist() == [-35.3, -35.3]


def test_f16_aero_airspeed_floor(model):
    """vt has minValue 0.1 ft/s (modification L: "to avoid divide-by-zero"): a zero airspeed is
    limited, so the rate terms stay finite: b2v = 30 / (2 * 0.1)."""
    out = model(f"{F16}/F16_aero.dml").evaluate(
        {"vt": 0.0, "alpha": 5.0, "beta": 0, "p": 0.1, "q": 0, "r": 0, "el": 0, "ail": 0, "rdr": 0}
    )
    assert float(out["vt"]) == 0.1
    assert float(out["b2v"]) == pytest.approx(150.0)
    assert np.isfinite(float(out["cl"]))


def test_f16_inertia_against_reference_data(model):
    """TP-1538 / Stevens & Lewis F-16: Ixx 9496, Iyy 55814, Izz 63100, Ixz 982 slug ft^2,
    W = 20,500 lb; the NESC cases put the c.g. at 25 % MAC, the moment reference at 35 %."""
    out = model(f"{F16}/F16_inertia.dml").evaluate({"CG_PCT_MAC": 25.0})
    assert float(out["XIXX"]) == 9496.0
    assert float(out["XIYY"]) == 55814.0
    assert float(out["XIZZ"]) == 63100.0
    assert float(out["XIZX"]) == 982.0
    assert float(out["XMASS"]) * G0_FT_S2 == pytest.approx(20500.0, rel=1e-4)
    assert float(out["DXCG"]) == pytest.approx(0.10 * 11.32, abs=1e-12)  # c.g. 0.1 cbar forward


def test_f16_inertia_default_cg_is_the_reference(model):
    """CG_PCT_MAC is an input with initialValue 35: not giving it puts the c.g. on the MRC."""
    assert float(model(f"{F16}/F16_inertia.dml").evaluate()["DXCG"]) == 0.0


def _f16_control_reference(x: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The F16_control.dml mixer and LQR, transcribed from the variables' descriptions."""
    ap = x["apOn"] > 0.5
    sas = (x["sasOn"] + x["apOn"]) > 0.5
    trim_alpha = trim_theta = 2.653813535191715
    trim_keas = 287.8088596053291
    d_v = x["Vequiv"] - np.where(ap, x["keasCmd"], trim_keas)
    d_alpha = x["alpha"] - trim_alpha
    theta_cmd = np.clip(-0.05 * (x["altMsl"] - x["altCmd"]), -5, 5) + trim_theta
    d_theta = x["theta"] - np.where(ap, theta_cmd, trim_theta)
    chi_cmd = np.clip(-0.01 * x["latOffset"], -30, 30) + x["baseChiCmd"]
    chi_err = (x["beta"] + x["psi"] - chi_cmd + 180.0) % 360.0 - 180.0
    d_phi = x["phi"] - np.where(ap, np.clip(-10 * chi_err, -30, 30), 0.0)
    long_gain = [-0.063009074230494, 0.113230403179271, 10.113432224566077, 3.154983341632913]
    thr_gain = [0.997260602961658, -0.025467711176391, 1.213308488207827, 0.208744369535208]
    lat_gain = [3.078043941515770, 0.032365863044163, 4.557858908828332, 0.589443156647647]
    dir_gain = [-0.705817452754520, -0.256362860634868, -1.073666149713151, 0.822114635953878]
    lon_state = [d_v, d_alpha, x["qb"], d_theta]
    lat_state = [d_phi, x["beta"], x["pb"], x["rb"]]

    def lqr(gain, state):
        return np.where(sas, -sum(k * s for k, s in zip(gain, state, strict=True)), 0.0)

    pilot = ~ap
    long_cmd = np.clip(
        0.1296382327486013 + np.where(pilot, x["longStk"], 0) + lqr(long_gain, lon_state), -1, 1
    )
    lat_cmd = np.clip(np.where(pilot, x["latStk"], 0) + lqr(lat_gain, lat_state), -1, 1)
    ped_cmd = np.clip(np.where(pilot, x["pedal"], 0) + lqr(dir_gain, lat_state), -1, 1)
    thr_cmd = np.clip(
        0.1390191130965607 + np.where(pilot, x["throttle"], 0) + lqr(thr_gain, lon_state), 0, 1
    )
    ail = -21.5 * lat_cmd
    return {
        "el": -25 * long_cmd,
        "ail": ail,
        "rdr": -30 * ped_cmd + 0.008 * ail,
        "PWR": 100 * thr_cmd,
    }


def _control_inputs(rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
    return {
        "throttle": rng.uniform(0, 1, n),
        "longStk": rng.uniform(-0.5, 0.5, n),
        "latStk": rng.uniform(-0.5, 0.5, n),
        "pedal": rng.uniform(-0.5, 0.5, n),
        "sasOn": rng.integers(0, 2, n).astype(float),
        "apOn": rng.integers(0, 2, n).astype(float),
        "keasCmd": rng.uniform(250, 320, n),
        "altCmd": rng.uniform(9000, 11000, n),
        "latOffset": rng.uniform(-5000, 5000, n),
        "baseChiCmd": rng.uniform(0, 360, n),
        "altMsl": rng.uniform(9000, 11000, n),
        "Vequiv": rng.uniform(250, 320, n),
        "alpha": rng.uniform(0, 6, n),
        "beta": rng.uniform(-2, 2, n),
        "phi": rng.uniform(-10, 10, n),
        "theta": rng.uniform(0, 6, n),
        "psi": rng.uniform(0, 360, n),
        "pb": rng.uniform(-0.1, 0.1, n),
        "qb": rng.uniform(-0.05, 0.05, n),
        "rb": rng.uniform(-0.05, 0.05, n),
    }


def test_f16_control_against_described_law(model):
    control = model(f"{F16}/F16_control.dml")
    inputs = _control_inputs(np.random.default_rng(3), 400)
    out = control.evaluate(inputs)
    reference = _f16_control_reference(inputs)
    for var_id, expected in reference.items():
        np.testing.assert_allclose(out[var_id], expected, rtol=0, atol=1e-9, err_msg=var_id)
    # The random draw exercises the limiters and both switch positions.
    assert (
        np.any(np.abs(out["el"]) == 25.0) or np.any(out["PWR"] == 0.0) or np.any(out["PWR"] == 100)
    )
    assert set(np.unique(inputs["apOn"])) == {0.0, 1.0}


@pytest.mark.parametrize(
    ("case", "latitude", "longitude", "pole", "course"),
    [
        # NESC case 15: 89.95 N, -45, flying east on a 3 nm circle around the pole.
        ("15", 89.95, -45.0, 1.0, 90.0),
        # NESC case 16: 0 N, -179.95, flying north on a 3 nm circle around equator/date line.
        ("16", 0.0, -179.95, 0.0, 0.0),
    ],
)
def test_f16_gnc_navigator_on_course_at_case_start(case, latitude, longitude, pole, course, model):
    gnc = model(f"{F16}/F16_gnc.dml")
    inputs = {
        k: v for k, v in _control_inputs(np.random.default_rng(5), 1).items() if k in gnc.inputs
    }
    inputs.update(ownshipN_deg=latitude, ownshipE_deg=longitude, circlePoleSW=pole)
    out = gnc.evaluate(inputs)
    # 0.05 deg of latitude/longitude (at the equator) is 3 nm in the file's 60 nm/deg scaling.
    assert out["latOffset"].item() == pytest.approx(0.0, abs=0.05)
    assert out["baseChiCmd"].item() == pytest.approx(course, abs=1e-4)
    assert out["circleRadius_ft"].item() == pytest.approx(3 * FT_PER_NMI)


def test_f16_gnc_equator_course_is_counter_clockwise(model):
    """atan2 takes (y, x) = (north, east): quirk, the file's comment says atan2(E, N). East of the
    target on the circle the counter-clockwise course is north (0), north of it west (-90)."""
    gnc = model(f"{F16}/F16_gnc.dml")
    inputs = {
        k: v for k, v in _control_inputs(np.random.default_rng(5), 1).items() if k in gnc.inputs
    }
    inputs.update(ownshipN_deg=0.05, ownshipE_deg=180.0 - 1e-12, circlePoleSW=0.0)
    north_of_target = gnc.evaluate(inputs)
    assert north_of_target["baseChiCmd"].item() == pytest.approx(-90.0, abs=1e-3)


def test_gnc_and_control_share_the_mixer(model):
    """With the autopilot off the two F-16 control files give the same surface commands."""
    control, gnc = model(f"{F16}/F16_control.dml"), model(f"{F16}/F16_gnc.dml")
    inputs = _control_inputs(np.random.default_rng(11), 200)
    inputs["apOn"] = np.zeros(200)
    shared = {k: v for k, v in inputs.items() if k in gnc.inputs}
    shared.update(ownshipN_deg=45.0, ownshipE_deg=10.0, circlePoleSW=1.0)
    a, b = control.evaluate(inputs), gnc.evaluate(shared)
    for var_id in ("el", "ail", "rdr", "PWR"):
        np.testing.assert_array_equal(a[var_id], b[var_id])


def test_brick_inertia_is_a_uniform_box(model):
    """8 x 4 x 2.25 in brick (file description): I = m (a^2 + b^2) / 12 about each axis."""
    out = model("brick_inertia.dml").evaluate()
    m = float(out["XMASS"])
    x, y, z = 8 / 12, 4 / 12, 2.25 / 12
    assert m * G0_FT_S2 == pytest.approx(5.0, rel=1e-4)  # a 5 lb brick
    assert float(out["XIXX"]) == pytest.approx(m * (y**2 + z**2) / 12, rel=1e-5)
    assert float(out["XIYY"]) == pytest.approx(m * (x**2 + z**2) / 12, rel=1e-5)
    assert float(out["XIZZ"]) == pytest.approx(m * (x**2 + y**2) / 12, rel=1e-5)


def test_brick_aero_against_nesc_case_3_peer_moments(model, nesc_dir):
    """Rate damping L = qbar S b Clp p b/(2V) etc. against a peer tool's moments in NESC case 3
    (tumbling brick with damping, sim_05). The peer's rates are inertial; the model's are relative
    to the air, which differ by the Earth's rate, so agreement is to a fraction of a percent."""
    import pandas as pd

    csv = nesc_dir / "checkcases/Atmos_03_TumblingBrickDamping/Atmos_03_sim_05.csv"
    data = pd.read_csv(csv).iloc[1:301]  # first 30 s, skipping the t = 0 row
    aero = model("brick_aero.dml")
    out = aero.evaluate(
        {
            "VRW": data["trueAirspeed_nmi_h"].to_numpy() * FT_PER_NMI / 3600.0,
            "PB": np.radians(data["bodyAngularRateWrtEi_deg_s_Roll"].to_numpy()),
            "QB": np.radians(data["bodyAngularRateWrtEi_deg_s_Pitch"].to_numpy()),
            "RB": np.radians(data["bodyAngularRateWrtEi_deg_s_Yaw"].to_numpy()),
        }
    )
    qs = data["dynamicPressure_lbf_ft2"].to_numpy() * out["SWING"]
    moments = {
        "L": qs * out["BSPAN"] * out["Cl"],
        "M": qs * out["CBAR"] * out["Cm"],
        "N": qs * out["BSPAN"] * out["Cn"],
    }
    for axis, ours in moments.items():
        peer = data[f"aero_bodyMoment_ftlbf_{axis}"].to_numpy()
        assert np.max(np.abs(ours - peer)) <= 5e-3 * np.max(np.abs(peer)), axis


def test_cannonball_is_a_six_inch_sphere(model):
    out = model("cannonball_aero.dml").evaluate()
    assert float(out["SWING"]) == pytest.approx(math.pi * 0.25**2, rel=1e-6)
    assert float(out["CD"]) == 0.1


def test_cannonball_inertia_units_quirk(model):
    """Quirk: the 1 slug, 6 in diameter solid sphere has I = 2/5 m r^2 = 0.025 slug ft^2; the file's
    3.6 labelled slugft2 is that value in slug in^2 (r = 3 in), 144 times too large in ft^2."""
    inertia = model("cannonball_inertia.dml")
    out = inertia.evaluate()
    assert float(out["XMASS"]) == 1.0
    for axis in ("XIXX", "XIYY", "XIZZ"):
        assert inertia.variables[axis].units == "slugft2"
        assert float(out[axis]) == pytest.approx(0.4 * 1.0 * 3.0**2)  # slug in^2
        assert float(out[axis]) / 144 == pytest.approx(0.4 * 1.0 * 0.25**2)  # slug ft^2


def test_orbital_cylinder_is_a_solid_cylinder(model):
    """1000 kg, radius 1 m, length 12 m: Ixx = m r^2/2, Iyy = Izz = m (3 r^2 + h^2)/12."""
    out = model("orbital_cylinder_inertia.dml").evaluate()
    m, r, h = 1000.0, 1.0, 12.0
    assert float(out["XMASS"]) == m
    assert float(out["XIXX"]) == m * r**2 / 2
    assert float(out["XIYY"]) == float(out["XIZZ"]) == m * (3 * r**2 + h**2) / 12
    assert float(out["DXCG"]) == h / 2


def test_orbital_station_inertia_is_physical(model):
    """Inertia tensor (with products of inertia) positive definite and obeying the triangle rule."""
    out = model("orbital_station_inertia.dml").evaluate()
    ixx, iyy, izz = (float(out[k]) for k in ("XIXX", "XIYY", "XIZZ"))
    ixy, iyz, izx = (float(out[k]) for k in ("XIXY", "XIYZ", "XIZX"))
    tensor = np.array([[ixx, -ixy, -izx], [-ixy, iyy, -iyz], [-izx, -iyz, izz]])
    principal = np.linalg.eigvalsh(tensor)
    assert np.all(principal > 0)
    assert 2 * principal.max() <= principal.sum()


def test_orbital_sphere_initial_value_quirk(model):
    """Quirk: initialValue="(2/5)&#960;" is not a number; it is read as the arithmetic it spells,
    0.4 pi = 1.2566 (and recorded in notes). For the described 1 kg sphere of 1/pi m diameter
    2/5 m r^2 would be 0.0101, so the intended value is unclear."""
    sphere = model("orbital_sphere_inertia.dml")
    out = sphere.evaluate()
    for axis in ("XIXX", "XIYY", "XIZZ"):
        assert float(out[axis]) == pytest.approx(0.4 * math.pi, rel=1e-15)
        assert any(axis in note and "(2/5)" in note for note in sphere.notes)
    assert 0.4 * 1.0 * (1 / (2 * math.pi)) ** 2 == pytest.approx(0.0101, abs=1e-4)


def test_twostage_aero_tables(model):
    """Values read off the tables in twostage_aero.dml by hand; drag uses total alpha."""
    out = model("two-stage_package/twostage_aero.dml").evaluate(
        {"alpha": np.array([3.0, 12.0, 3.0]), "beta": np.array([4.0, 0.0, -30.0])}
    )
    np.testing.assert_allclose(out["totalCoefficientOfLift"], [0.365, 1.6, 0.365])
    # total alpha 5 -> between 4 (0.25) and 6 (0.31): 0.28; 12 and 30.1 -> held at 10 (0.48)
    np.testing.assert_allclose(out["totalCoefficientOfDrag"], [0.28, 0.48, 0.48])
    np.testing.assert_allclose(out["aeroBodyForceCoefficient_Y"], [-0.49, 0.0, 1.6])
    np.testing.assert_allclose(out["aeroBodyMomentCoefficient_Pitch"], [-0.09, -0.36, -0.09])
    np.testing.assert_allclose(out["aeroBodyMomentCoefficient_Yaw"], [0.12, 0.0, -0.6])


def test_twostage_inertia_interpolates_between_fuel_states(model):
    """Mass properties interpolate linearly in fuel used between the described end states."""
    inertia = model("two-stage_package/twostage_inertia.dml")
    assert set(inertia.inputs) == {
        "stagedFlag",
        "stg1fuelUsed",
        "stg2fuelUsed",
    }  # quirk: no isInput
    stage1_fuel = 314000.0 - 134000.0
    stage2_fuel = 99000.0 - 19000.0
    out = inertia.evaluate(
        {
            "stagedFlag": np.array([0.0, 0.0, 0.0, 1.0, 1.0]),
            "stg1fuelUsed": np.array([0.0, stage1_fuel / 2, stage1_fuel, stage1_fuel, stage1_fuel]),
            "stg2fuelUsed": np.array([0.0, 0.0, 0.0, 0.0, stage2_fuel]),
        }
    )
    np.testing.assert_allclose(out["XMASS"], [314000, 224000, 134000, 99000, 19000])
    np.testing.assert_allclose(out["XIXX"], [353250, 252000, 150750, 111375, 21375])
    np.testing.assert_allclose(
        out["vrsPositionOfCM_X"], [16.91879, (16.91879 + 9.421642) / 2, 9.421642, 4.79798, 3.947368]
    )


def test_twostage_prop_thrust_and_flow(model):
    out = model("two-stage_package/twostage_prop.dml").evaluate(
        {"stg1firing": np.array([1.0, 0.0, 0.0]), "stg2firing": np.array([0.0, 1.0, 0.0])}
    )
    np.testing.assert_allclose(out["thrust"], [17e6, 5e6, 0.0])
    np.testing.assert_allclose(out["mdot"], [17e6 / (360 * 9.8066), 5e6 / (390 * 9.8066), 0.0])
