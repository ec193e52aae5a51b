"""JSBSim aircraft imported as databases, checked against JSBSim evaluating its own aerodynamics.

The reference is JSBSim itself, run in the same test: at 1,000 random states inside each
aircraft's table ranges it computes its six body-axis aerodynamic coefficients about the AERORP
(highalpha.jsbsim.check), and the imported database evaluated by highalpha's compiled build-up
must give the same numbers. Both sides do the same arithmetic in a different order (JSBSim sums
a force axis and then turns it into body axes; the build-up turns each function and sums), so
they agree to rounding: the tolerance 1e-9 of each coefficient's scale leaves six orders of
magnitude of room above the measured 1e-15. Skipped without the ``jsbsim`` package.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

pytest.importorskip("jsbsim", reason="jsbsim is not installed (bench extra)")

from highalpha.aero import AeroModel
from highalpha.cli import app
from highalpha.database import load_database
from highalpha.jsbsim import convert_aircraft, import_aircraft, verify_import

pytestmark = pytest.mark.peer

#: f16, c172p and 737, and Concorde for JSBSim's moving aerodynamic reference point.
AIRCRAFT = ("f16", "c172p", "737", "Concorde")
TOLERANCE = 1e-9


@pytest.fixture(scope="module")
def imports(tmp_path_factory) -> dict[str, Path]:
    """Each aircraft imported once with 1,000 JSBSim check states."""
    root = tmp_path_factory.mktemp("jsbsim-imports")
    out = {}
    for name in AIRCRAFT:
        report = import_aircraft(name, root / name, states=1000, seed=1)
        assert report.check is not None and report.check.states == 1000
        out[name] = report.out
    return out


@pytest.mark.parametrize("name", AIRCRAFT)
def test_imported_coefficients_reproduce_jsbsim(imports, name):
    """All six coefficients at 1,000 states within 1e-9 of their scale, read back from disk."""
    result = verify_import(imports[name])
    assert result.states == 1000
    for coefficient, error in result.errors.items():
        assert result.scale[coefficient] > 1e-3, f"{name} {coefficient} barely varies"
        assert error < TOLERANCE, f"{name} {coefficient}: {error:.3g}"


def test_check_states_cover_the_table_ranges(imports):
    """The states span the ranges the tables cover, not one corner of them."""
    database = load_database(imports["f16"] / "database")
    check = np.genfromtxt(imports["f16"] / "check_data.csv", delimiter=",", names=True)
    inputs = {i["name"]: i for i in database.buildup["inputs"]}
    for variable in ("alpha", "beta", "elevator", "mach"):
        low, high = inputs[variable]["range"]
        values = check[variable]
        assert values.min() >= low - 1e-9 and values.max() <= high + 1e-9
        assert np.ptp(values) > 0.8 * (high - low), variable


def test_f16_tables_keep_jsbsims_values_with_provenance(imports):
    """A table reads like f16.xml: breakpoints in degrees (rad x 180/pi), values as printed,
    provenance naming the file, element and line."""
    database = load_database(imports["f16"] / "database")
    table = database.tables["CDdHT"]
    assert table.variables == ("alpha", "elevator")
    assert table.unit == "1"
    provenance = table.provenance
    assert provenance["file"] == "f16/f16.xml"
    lines = Path(convert_aircraft("f16").source.file).read_text().splitlines()
    assert '<table name="CDdHT">' in lines[provenance["line"] - 1]
    assert provenance["element"].endswith("function[aero/coefficient/CDDh]/product/table[CDdHT]")
    # f16.xml CDdHT: first row alpha -0.1750 rad, first column elevator -0.4360 rad, value 0.2170
    assert table.axes[0].values[0] == pytest.approx(-0.1750 * 180 / np.pi, rel=1e-15)
    assert table.values[0, 0] == 0.2170
    assert table.axes[1].values[0] == pytest.approx(-0.4360 * 180 / np.pi, rel=1e-15)


def test_f16_components_are_the_functions(imports):
    """Each DRAG function is a component of CX, CY and CZ with the wind-to-body factors."""
    database = load_database(imports["f16"] / "database")
    model = AeroModel(database)
    for coefficient in ("CX", "CY", "CZ"):
        assert "CDDh" in model.components_of(coefficient)
    assert "CDDh" not in model.components_of("Cm")
    state = {"alpha": 12.0, "beta": 4.0, "elevator": -5.0, "mach": 0.5, "V": 500.0, "qbar": 300.0}
    result = model.evaluate(**state)
    drag = database.tables["CDdHT"](12.0, -5.0)
    a, b = np.radians(12.0), np.radians(4.0)
    assert result.components["CX"]["CDDh"] == pytest.approx(-np.cos(a) * np.cos(b) * drag, 1e-14)
    assert result.components["CY"]["CDDh"] == pytest.approx(-np.sin(b) * drag, 1e-14)
    assert result.components["CZ"]["CDDh"] == pytest.approx(-np.sin(a) * np.cos(b) * drag, 1e-14)


def test_aircraft_file_has_metrics_mass_and_the_ixz_sign(imports):
    """f16.xml's ixz -982 (negated cross products) is TP-1538's Ixz = +982 slug ft^2."""
    document = yaml.safe_load((imports["f16"] / "aircraft.yaml").read_text())
    assert document["format"] == "highalpha-jsbsim-aircraft/1"
    assert document["metrics"]["wing_area"]["value"] == 300.0
    assert document["metrics"]["span"]["value"] == 30.0
    assert document["metrics"]["chord"]["value"] == 11.32
    assert document["metrics"]["aero_rp"]["value"] == [-189.5, 0.0, 3.9]
    assert document["mass_balance"]["ixz"]["value"] == 982.0
    assert document["mass_balance"]["ixx"]["value"] == 9496.0
    engines = document["engines"]
    assert engines[0]["type"] == "turbine_engine"
    assert {"IdleThrust", "MilThrust", "AugThrust"} <= set(engines[0]["thrust_tables"])
    surfaces = {s["property"] for s in document["control_surfaces"]}
    assert {"fcs/elevator-pos-rad", "fcs/aileron-pos-rad", "fcs/rudder-pos-rad"} <= surfaces
    assert document["check_data"]["states"] == 1000
    assert document["inputs"]["alpha"]["jsbsim"] == ["aero/alpha-rad"]


def test_concorde_moving_reference_point_reads_the_totals(imports):
    """JSBSim moves Concorde's AERORP with Mach; about the fixed AERORP that is shift x CZ."""
    database = load_database(imports["Concorde"] / "database")
    pitch = {c["name"]: c for c in database.buildup["coefficients"]["Cm"]}
    assert pitch["aero_rp_shift"]["factor"].endswith("*CZ")
    model = AeroModel(database)
    result = model.evaluate(alpha=5.0, mach=0.9, V=900.0, qbar=500.0)
    shift = database.tables["kC0"](0.9)
    assert result.components["Cm"]["aero_rp_shift"] == pytest.approx(shift * result.total["CZ"])


def test_737_induced_drag_reads_the_lift_of_the_same_state(imports):
    """aero/cl-squared is the square of the LIFT functions' sum over qbar S."""
    database = load_database(imports["737"] / "database")
    variables = {v["name"]: v["expression"] for v in database.buildup["variables"]}
    assert variables["cl_squared"].endswith("/(qbar*S))**2.0")
    model = AeroModel(database)
    values = model.variables(alpha=6.0, beta=0.0, V=600.0, qbar=250.0, mach=0.55)
    lift = model.evaluate(alpha=6.0, beta=0.0, V=600.0, qbar=250.0, mach=0.55).wind_axes()["CL"]
    assert float(values["cl_squared"]) == pytest.approx(float(lift) ** 2, rel=1e-12)


def test_c172p_inputs_include_hysteresis_flaps_and_ground_effect(imports):
    database = load_database(imports["c172p"] / "database")
    inputs = {i["name"]: i for i in database.buildup["inputs"]}
    assert {"stall_hyst", "flap", "h_b_mac"} <= set(inputs)
    assert inputs["flap"]["unit"] == "deg" and inputs["flap"]["range"] == [0.0, 30.0]


def test_command_line_import_and_check(tmp_path):
    runner = CliRunner()
    out = tmp_path / "c172p"
    result = runner.invoke(
        app, ["aircraft", "import-jsbsim", "c172p", "--out", str(out), "--states", "50", "--json"]
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.output)
    assert report["check"]["states"] == 50
    assert max(report["check"]["worst_relative_error"].values()) < TOLERANCE
    check = runner.invoke(app, ["aircraft", "check", str(out), "--json"])
    assert check.exit_code == 0, check.output
    assert json.loads(check.output)["errors"] == report["check"]["worst_relative_error"]
    again = runner.invoke(app, ["aircraft", "import-jsbsim", "c172p", "--out", str(out)])
    assert again.exit_code == 1 and "already exists" in again.output
