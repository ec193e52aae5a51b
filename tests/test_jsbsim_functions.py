"""FGFunction elements, tables and axis systems: converted exactly, or refused in one line.

The aircraft here are small JSBSim files written by the tests. Without JSBSim the converted
tables are checked against values computed by hand from the file (JSBSim's linear lookup with
the ends held); with JSBSim (peer tests) JSBSim itself evaluates the same files and the import
must reproduce its six coefficients to 1e-9 of their scale (rounding is 1e-16).
"""

from __future__ import annotations

import importlib.util
import math
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from highalpha.aero import AeroModel
from highalpha.cli import app
from highalpha.database import load_database
from highalpha.daveml import daveml_string, parse_daveml
from highalpha.daveml.export import database_to_daveml
from highalpha.daveml.export_record import evaluate_exported
from highalpha.jsbsim import REFUSED, JSBSimImportError, convert_aircraft, import_aircraft

HAVE_JSBSIM = importlib.util.find_spec("jsbsim") is not None

HEADER = """<?xml version="1.0"?>
<fdm_config name="{name}" version="2.0" release="BETA">
 <metrics>
  <wingarea unit="FT2"> 200 </wingarea>
  <wingspan unit="FT"> 40 </wingspan>
  <chord unit="FT"> 5 </chord>
  <location name="AERORP" unit="IN"> <x> 100 </x> <y> 0 </y> <z> 10 </z> </location>
  <location name="EYEPOINT" unit="IN"> <x> 50 </x> <y> 0 </y> <z> 30 </z> </location>
 </metrics>
 <mass_balance>
  <ixx unit="SLUG*FT2"> 1000 </ixx> <iyy unit="SLUG*FT2"> 2000 </iyy>
  <izz unit="SLUG*FT2"> 2500 </izz> <ixz unit="SLUG*FT2"> 50 </ixz>
  <emptywt unit="LBS"> 3000 </emptywt>
  <location name="CG" unit="IN"> <x> 105 </x> <y> 0 </y> <z> 5 </z> </location>
 </mass_balance>
 <ground_reactions/>
 <aerodynamics>
{aero}
 </aerodynamics>
</fdm_config>
"""

QS = "<property>aero/qbar-psf</property><property>metrics/Sw-sqft</property>"


def _force(name: str, body: str) -> str:
    return f'<function name="aero/coefficient/{name}"><product>{QS}{body}</product></function>'


def _moment(name: str, length: str, body: str) -> str:
    return (
        f'<function name="aero/coefficient/{name}"><product>{QS}'
        f"<property>metrics/{length}</property>{body}</product></function>"
    )


# Axial/normal forces, stability-axis moments, every supported element once.
SYNTHETIC_A = f"""
  <function name="aero/function/k">
   <interpolate1d><property>velocities/mach</property>
    <value>0.2</value><value>1.0</value><value>0.8</value><value>1.2</value></interpolate1d>
  </function>
  <axis name="AXIAL">
   {_force("CA0", "<value>0.03</value><property>aero/function/k</property>")}
   {
    _force(
        "CAa",
        '''<table><independentVar>aero/alpha-rad</independentVar>
     <tableData> -0.2 0.05
                  0.0 0.01
                  0.3 0.09 </tableData></table>''',
    )
}
  </axis>
  <axis name="SIDE">
   {_force("CYb", '''<property>-aero/beta-rad</property><value>0.8</value>''')}
   {
    _force(
        "CYdr",
        '''<sum><property>fcs/rudder-pos-rad</property>
     <quotient><property>fcs/aileron-pos-norm</property><value>4</value></quotient></sum>''',
    )
}
  </axis>
  <axis name="NORMAL">
   {
    _force(
        "CN3",
        '''<table>
     <independentVar lookup="row">aero/alpha-rad</independentVar>
     <independentVar lookup="column">aero/beta-rad</independentVar>
     <independentVar lookup="table">velocities/mach</independentVar>
     <tableData breakPoint="0.3">
           -0.1   0.1
      -0.2 -0.8  -0.7
       0.0  0.1   0.2
       0.4  1.9   2.1
     </tableData>
     <tableData breakPoint="0.9">
           -0.2   0.0   0.2
      -0.1 -0.4  -0.3  -0.2
       0.3  1.4   1.5   1.7
     </tableData></table>''',
    )
}
   {
    _force(
        "CNq",
        '''<property>aero/ci2vel</property><property>velocities/q-aero-rad_sec</property>
     <max><value>3.0</value><pow><property>velocities/mach</property><value>2</value></pow>
     </max>''',
    )
}
  </axis>
  <axis name="ROLL" frame="STABILITY">
   {
    _moment(
        "Clb",
        "bw-ft",
        '''<property>aero/beta-rad</property>
     <avg><value>-0.1</value><sin><property>aero/alpha-rad</property></sin></avg>''',
    )
}
   {
    _moment(
        "Clp",
        "bw-ft",
        '''<property>aero/bi2vel</property>
     <property>velocities/p-aero-rad_sec</property><value>-0.4</value>''',
    )
}
  </axis>
  <axis name="PITCH" frame="STABILITY">
   {
    _moment(
        "Cma",
        "cbarw-ft",
        '''<toradians><property>aero/alpha-deg</property></toradians>
     <value>-0.6</value><abs><property>fcs/elevator-pos-deg</property></abs>''',
    )
}
  </axis>
  <axis name="YAW" frame="STABILITY">
   {
    _moment(
        "Cnr",
        "bw-ft",
        '''<property>aero/bi2vel</property>
     <property>velocities/r-aero-rad_sec</property>
     <min><value>-0.1</value><cos><property>aero/mag-beta-rad</property></cos></min>''',
    )
}
  </axis>
"""

# X/Y/Z in stability axes, wind-axis moments; the inverse trigonometric, exponential,
# logarithm and rounding elements inside their domains.
SYNTHETIC_B = f"""
  <axis name="X" frame="STABILITY">
   {_force("CX0", "<value>-0.04</value>")}
   {
    _force(
        "CXf",
        '''<value>0.01</value>
     <sum><asin><sin><property>aero/alpha-rad</property></sin></asin>
      <acos><cos><property>aero/beta-rad</property></cos></acos>
      <atan><property>velocities/mach</property></atan>
      <atan2><property>aero/beta-rad</property><property>aero/alpha-rad</property></atan2>
      <exp><property>velocities/mach</property></exp>
      <ln><sum><value>2</value><property>velocities/mach</property></sum></ln>
      <log10><sum><value>2</value><property>aero/alpha-rad</property></sum></log10>
      <log2><sum><value>3</value><property>aero/beta-rad</property></sum></log2>
      <floor><product><value>4</value><property>velocities/mach</property></product></floor>
      <ceil><quotient><property>aero/alpha-deg</property><value>10</value></quotient></ceil>
     </sum>''',
    )
}
  </axis>
  <axis name="Z" frame="STABILITY">
   {_force("CZa", "<property>aero/alpha-rad</property><value>-4.5</value>")}
  </axis>
  <axis name="Y" frame="STABILITY">
   {_force("CYb", "<property>aero/beta-rad</property><value>-0.5</value>")}
  </axis>
  <axis name="ROLL" frame="WIND">
   {_moment("Clb", "bw-ft", "<property>aero/beta-rad</property><value>-0.08</value>")}
  </axis>
  <axis name="PITCH" frame="WIND">
   {_moment("Cm0", "cbarw-ft", "<value>0.02</value><sign><p>aero/beta-deg</p></sign>")}
  </axis>
  <axis name="YAW" frame="WIND">
   {_moment("Cnb", "bw-ft", "<property>aero/beta-rad</property><value>0.1</value>")}
  </axis>
"""


def write_aircraft(folder: Path, name: str, aero: str) -> Path:
    """An aircraft folder ``folder/name/name.xml`` with the given aerodynamics."""
    path = folder / name / f"{name}.xml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(HEADER.format(name=name, aero=aero), encoding="utf-8")
    return path.parent


def _function(element: str) -> str:
    return f"""  <axis name="LIFT">
   <function name="aero/coefficient/CL">
    <product>{QS}
     {element}
    </product>
   </function>
  </axis>"""


def test_one_d_table_holds_its_ends_and_interpolates_linearly(tmp_path):
    """CAa: alpha-rad breakpoints become degrees; lookup linear inside, ends held outside."""
    model = AeroModel(convert_aircraft(write_aircraft(tmp_path, "a", SYNTHETIC_A)).database)
    table = model.database.tables["CAa"]
    np.testing.assert_allclose(table.axes[0].values, np.degrees([-0.2, 0.0, 0.3]), rtol=1e-15)
    for alpha_rad, expected in ((-0.5, 0.05), (-0.1, 0.03), (0.15, 0.05), (0.3, 0.09), (1.0, 0.09)):
        assert table(math.degrees(alpha_rad)) == pytest.approx(expected, abs=1e-15)


def test_three_d_table_on_different_sub_grids_is_resampled_exactly(tmp_path):
    """CN3's two sub-tables have different rows and columns; the union grid gives JSBSim's
    bilinear value in each and the linear blend between them (hand-computed here)."""
    database = convert_aircraft(write_aircraft(tmp_path, "a", SYNTHETIC_A)).database
    table = database.tables["CN3"]
    assert table.variables == ("alpha", "beta", "mach")
    assert "resampled" in table.provenance
    alpha, beta, mach = 0.1, 0.05, 0.5  # rad, rad, Mach
    # sub-table 1 (Mach 0.3): rows -0.2, 0, 0.4; columns -0.1, 0.1
    row = (alpha - 0.0) / 0.4
    low = np.array([0.1, 0.2]) * (1 - row) + np.array([1.9, 2.1]) * row
    first = low[0] + (beta + 0.1) / 0.2 * (low[1] - low[0])
    # sub-table 2 (Mach 0.9): rows -0.1, 0.3; columns -0.2, 0, 0.2
    row = (alpha + 0.1) / 0.4
    low = np.array([-0.4, -0.3, -0.2]) * (1 - row) + np.array([1.4, 1.5, 1.7]) * row
    second = low[1] + beta / 0.2 * (low[2] - low[1])
    expected = first + (mach - 0.3) / 0.6 * (second - first)
    value = table(math.degrees(alpha), math.degrees(beta), mach)
    assert value == pytest.approx(expected, abs=1e-14)


def test_axial_normal_forces_and_stability_moments_are_turned_to_body_axes(tmp_path):
    """AXIAL/NORMAL are -CX/-CZ; stability-axis moments turn with alpha (hand-computed)."""
    model = AeroModel(convert_aircraft(write_aircraft(tmp_path, "a", SYNTHETIC_A)).database)
    state = {"alpha": 8.0, "beta": 3.0, "V": 400.0, "qbar": 150.0, "mach": 0.5, "p": 0.2,
             "r": -0.1, "elevator": 4.0}  # fmt: skip
    result = model.evaluate(**state)
    a, b = math.radians(8.0), math.radians(3.0)
    k = 1.0 + (0.5 - 0.2) / (0.8 - 0.2) * (1.2 - 1.0)
    axial = 0.03 * k + model.database.tables["CAa"](8.0)
    assert result.total["CX"] == pytest.approx(-axial, abs=1e-15)
    roll_s = b * (-0.1 + math.sin(a)) / 2 + 40 / 800 * 0.2 * -0.4
    yaw_s = 40 / 800 * -0.1 * min(-0.1, math.cos(abs(b)))
    assert result.total["Cl"] == pytest.approx(roll_s * math.cos(a) - yaw_s * math.sin(a), 1e-13)
    assert result.total["Cn"] == pytest.approx(roll_s * math.sin(a) + yaw_s * math.cos(a), 1e-13)
    assert result.total["CY"] == pytest.approx(-b * 0.8, 1e-14)


@pytest.mark.parametrize(
    "element",
    ["ifthen", "lt", "and", "random", "switch", "integer", "fraction", "mod", "roundmultiple"],
)
def test_unsupported_elements_are_refused_in_one_line_with_file_and_line(tmp_path, element):
    operands = "<value>1</value><value>2</value><value>3</value>"
    aero = _function(f"<{element}>{operands}</{element}>")
    folder = write_aircraft(tmp_path, "refused", aero)
    with pytest.raises(JSBSimImportError) as error:
        convert_aircraft(folder)
    message = str(error.value)
    assert "\n" not in message
    line = next(
        k + 1
        for k, text in enumerate((folder / "refused.xml").read_text().splitlines())
        if f"<{element}>" in text
    )
    assert message.startswith(f"refused/refused.xml:{line}: <{element}> is not supported")
    assert REFUSED[element] in message and "aero/coefficient/CL" in message


@pytest.mark.parametrize(
    ("element", "message"),
    [
        ("<magic><value>1</value></magic>", "<magic> is not an FGFunction element"),
        ("<quotient><value>1</value></quotient>", "<quotient> needs 2 argument(s)"),
        ("<table type='internal'/>", "internal"),
        ("<property>fcs/#/pos</property>", "'#' placeholder"),
        ("<value>one</value>", "is not a number"),
    ],
)
def test_malformed_functions_are_one_line_errors(tmp_path, element, message):
    folder = write_aircraft(tmp_path, "bad", _function(element))
    with pytest.raises(JSBSimImportError, match=re.escape(message)):
        convert_aircraft(folder)


def test_refusal_on_the_command_line_writes_nothing(tmp_path):
    folder = write_aircraft(tmp_path, "refused", _function("<integer><value>1</value></integer>"))
    out = tmp_path / "out"
    result = CliRunner().invoke(
        app, ["aircraft", "import-jsbsim", str(folder), "--out", str(out), "--states", "0"]
    )
    assert result.exit_code == 1
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "<integer> is not supported" in lines[0]
    assert not out.exists() and list(tmp_path.iterdir()) == [tmp_path / "refused"]


def test_import_without_check_states_needs_no_jsbsim(tmp_path):
    folder = write_aircraft(tmp_path, "b", SYNTHETIC_B)
    report = import_aircraft(folder, tmp_path / "out", states=0)
    assert report.check is None
    assert (tmp_path / "out" / "database" / "manifest.json").is_file()
    assert not (tmp_path / "out" / "check_data.csv").exists()


@pytest.mark.peer
@pytest.mark.skipif(not HAVE_JSBSIM, reason="jsbsim is not installed (bench extra)")
@pytest.mark.parametrize(("name", "aero"), [("a", SYNTHETIC_A), ("b", SYNTHETIC_B)])
def test_jsbsim_evaluates_the_synthetic_aircraft_the_same(tmp_path, name, aero):
    """JSBSim reads the same files: its coefficients at 500 states equal the import's."""
    report = import_aircraft(write_aircraft(tmp_path, name, aero), tmp_path / "out", states=500)
    assert report.check is not None
    for coefficient, error in report.check.errors.items():
        assert report.check.scale[coefficient] > 1e-4, coefficient
        assert error < 1e-9, (coefficient, error)


def test_new_functions_export_to_daveml_and_evaluate_the_same(tmp_path):
    """asin .. ceil written as MathML (arcsin, arccos, arctan, the atan2 csymbol, exp, ln,
    log, floor, ceiling) evaluate, in the independent DAVE-ML evaluator, as the compiled
    build-up does (1e-12: the same operations in another order of evaluation)."""
    import_aircraft(write_aircraft(tmp_path, "b", SYNTHETIC_B), tmp_path / "out", states=0)
    model = AeroModel(load_database(tmp_path / "out" / "database"))
    daveml = parse_daveml(daveml_string(database_to_daveml(model, check_cases=0)), "b.dml")
    rng = np.random.default_rng(7)
    n = 300
    points = {name: rng.uniform(-0.3, 0.3, n) for name in model.inputs}
    points["alpha"] = rng.uniform(-10.0, 20.0, n)
    points["beta"] = rng.uniform(-10.0, 10.0, n)
    points["mach"] = rng.uniform(0.1, 0.9, n)
    points = {k: v for k, v in points.items() if k in model.inputs}
    ours = model.evaluate(**points)
    theirs = evaluate_exported(daveml, **points)
    assert "CXf" in ours.components["CX"]
    for coefficient, total in ours.total.items():
        np.testing.assert_allclose(theirs["total"][coefficient], total, rtol=1e-12, atol=1e-14)
