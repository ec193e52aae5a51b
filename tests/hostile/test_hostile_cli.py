"""Hostile command-line arguments and output folders."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[1] / "data"
EVAL = ["model", "eval"]

ARGUMENT_CASES: dict[str, tuple[list[str], str]] = {
    "alpha infinite": ([*EVAL, "alpha=inf", "V=300"], "alpha: 'inf' is not a finite number"),
    "alpha -infinite": ([*EVAL, "alpha=-inf", "V=300"], "not a finite number"),
    "alpha NaN": ([*EVAL, "alpha=nan", "V=300"], "alpha: 'nan' is not a finite number"),
    "alpha overflowing": ([*EVAL, "alpha=1e400", "V=300"], "not a finite number"),
    "alpha true": ([*EVAL, "alpha=true", "V=300"], "alpha: 'true' is not a number"),
    "alpha empty": ([*EVAL, "alpha=", "V=300"], "alpha: '' is not a number"),
    "alpha with unit": ([*EVAL, "alpha=10deg", "V=300"], "'10deg' is not a number"),
    "no name": ([*EVAL, "=5", "V=300"], "expected NAME=VALUE"),
    "no value": ([*EVAL, "alpha", "V=300"], "expected NAME=VALUE"),
    "name twice": ([*EVAL, "alpha=10", "alpha=80", "V=300"], "alpha: given twice"),
    "unknown input": ([*EVAL, "alpha=10", "gamma=1", "V=300"], "unknown model input ['gamma']"),
    "missing airspeed": ([*EVAL, "alpha=10"], "model input 'V'"),
    "missing alpha": ([*EVAL, "V=300"], "model input 'alpha'"),
    "unknown database": ([*EVAL, "alpha=10", "V=300", "--db", "nope"], "no such database"),
    "altitude infinite": ([*EVAL, "alpha=10", "V=300", "--altitude", "inf"], "--altitude"),
    "altitude in space": ([*EVAL, "alpha=10", "V=300", "--altitude", "1e9"], "--altitude"),
    "long garbage echoed briefly": ([*EVAL, "alpha=" + "x" * 10_000, "V=300"], "is not a number"),
    "plot of no coefficient": (["model", "plot", "CQ", "--out", "plots"], "unknown coefficient"),
    "log of no database": (["db", "log", "nope"], "no such database"),
    "diff of no database": (["db", "diff", "f16", "nope"], "no such database"),
    "info of no database": (["model", "info", "--db", "nope"], "no such database"),
    "sim of no manoeuvre": (["sim", "loop-the-loop", "--out", "h.csv"], "neither a manoeuvre"),
    "sim to a text file": (["sim", "pitch-doublet", "--out", "h.txt"], "must end in .csv"),
    "sim pilot inputs without FCS": (
        ["sim", "roll-doublet", "--no-fcs", "--out", "h.csv"],
        "without the FCS move no surface",
    ),
    "sim rate zero": (["sim", "pitch-doublet", "--rate", "0", "--out", "h.csv"], "rate"),
    "sim rate NaN": (["sim", "pitch-doublet", "--rate", "nan", "--out", "h.csv"], "rate"),
    "sim airspeed negative": (
        ["sim", "pitch-doublet", "--airspeed", "-5", "--out", "h.csv"],
        "airspeed",
    ),
    "sim duration negative": (
        ["sim", "pitch-doublet", "--duration", "-1", "--out", "h.csv"],
        "duration",
    ),
    "sim altitude infinite": (
        ["sim", "pitch-doublet", "--altitude", "inf", "--out", "h.csv"],
        "altitude",
    ),
    "trim airspeed NaN": (["trim", "--airspeed", "nan"], "--airspeed"),
    "compare missing files": (["compare", "a.csv", "b.csv"], "a.csv"),
    "extract to a text file": (
        ["extract", str(DATA / "flight" / "si_example.csv"), "--out", "out.txt"],
        "must be .csv or .parquet",
    ),
    "overdrive of unreadable records": (
        ["overdrive", "nope1.csv", "nope2.csv", "--out", "report"],
        "no record could be used",
    ),
    "update fit of no table": (
        ["update", "fit", "nope.csv", "--table", "NO_SUCH", "--out", "v2"],
        "--table 'NO_SUCH'",
    ),
    "nesc of no case": (["nesc", "99", "--data-dir", "."], "99"),
    "import-daveml of no file": (["db", "import-daveml", "nope.dml", "out"], "nope.dml"),
    "export-daveml of no database": (["db", "export-daveml", "nope", "x.dml"], "no such database"),
}


@pytest.mark.parametrize("case", list(ARGUMENT_CASES))
def test_a_bad_argument_is_refused(hostile, case):
    args, fragment = ARGUMENT_CASES[case]
    hostile.refused(args, fragment)


def test_update_fit_of_no_table_is_refused_before_reading_anything(hostile):
    # The record exists but is not a record: the table is checked first.
    record = hostile.write("rec.csv", "garbage")
    hostile.refused(["update", "fit", record, "--table", "NO_SUCH", "--out", "v2"], "NO_SUCH")


def test_update_fit_into_an_existing_folder_is_refused_before_reading_anything(hostile):
    hostile.path("v2").mkdir()
    hostile.refused(
        ["update", "fit", "nope.csv", "--table", "CX_basic", "--out", "v2"], "already exists"
    )


def test_extract_refuses_an_existing_output_before_reading(hostile):
    hostile.write("out.csv", "keep me")
    record = hostile.copy(DATA / "flight" / "si_example.csv", "rec.csv")
    hostile.copy(DATA / "flight" / "si_example.yaml", "rec.yaml")
    hostile.refused(["extract", record, "--out", "out.csv"], "exists")
    assert hostile.path("out.csv").read_text() == "keep me"


def test_overdrive_into_a_non_empty_folder_is_refused(hostile):
    hostile.write("report/keep.txt", "keep me")
    hostile.refused(["overdrive", "nope.csv", "--out", "report"], "not empty")


def test_sim_refuses_an_existing_history(hostile):
    hostile.write("h.csv", "keep me")
    hostile.refused(["sim", "pitch-doublet", "--out", "h.csv"], "already exists")


def test_compare_refuses_an_existing_table(hostile):
    hostile.write("table.csv", "keep me")
    hostile.refused(["compare", "a.csv", "b.csv", "--out", "table.csv"], "already exists")


GOOD_HISTORY = "time,alpha,q\n0,1.0,0.1\n0.1,1.1,0.2\n0.2,1.2,0.3\n"
GOOD_INPUT = "time,dh,da,dr,dlef,throttle\n0,1,0,0,0,0.5\n0.5,1.1,0,0,0,0.5\n1,1.2,0,0,0,0.5\n"
BAD_CELL_CASES: dict[str, tuple[str, str, str, str]] = {
    # name: (file content, the bad cell's line in the file, column, text)
    "history text cell": (GOOD_HISTORY.replace("1.1,", "abc,"), "3", "alpha", "abc"),
    "history time cell": (GOOD_HISTORY.replace("0.2,", "0.2s,"), "4", "time", "0.2s"),
    "history last cell": (GOOD_HISTORY.replace(",0.3", ",--"), "4", "q", "--"),
    "history after comments": (
        "# a comment\n\n" + GOOD_HISTORY.replace("1.1,", "abc,"),
        "5",
        "alpha",
        "abc",
    ),
    "input text cell": (GOOD_INPUT.replace("1.1,", "x1,"), "3", "dh", "x1"),
}


@pytest.mark.parametrize("case", list(BAD_CELL_CASES))
def test_a_bad_cell_is_named_by_file_row_and_column(hostile, case):
    content, line, column, text = BAD_CELL_CASES[case]
    bad = hostile.write("bad.csv", content)
    if case.startswith("history"):
        hostile.write("good.csv", GOOD_HISTORY)
        args = ["compare", "good.csv", bad]
    else:
        args = ["sim", bad, "--no-fcs", "--out", "h.csv"]
    hostile.refused(args, "bad.csv", f"column {column!r}, line {line}: {text!r} is not a number")


def test_export_daveml_refuses_an_existing_file(hostile):
    hostile.write("x.dml", "keep me")
    hostile.refused(["db", "export-daveml", "f16", "x.dml"], "x.dml")


def test_version(hostile):
    from highalpha import __version__

    out = hostile.flagged(["--version"], lambda out: None)
    assert out.strip() == f"highalpha {__version__}"


def test_model_eval_json_is_strict_and_echoes_its_inputs(hostile):
    def check(out: str) -> None:
        document = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-strict {c}"))
        assert document["inputs"]["dlef"]["source"].startswith("scheduled as the FCS would")
        assert not re.search(r"-0\.0[,\n]", out) and "00000000001" not in out

    hostile.flagged([*EVAL, "alpha=35", "V=300", "--json"], check)


BOMB_PLAN = 'a: &a ["x","x","x","x","x","x","x","x","x"]\n' + "".join(
    f"{c}: &{c} [{', '.join([f'*{p}'] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi", strict=True)
)
PLAN_CASES = {
    "plan not YAML": ("plan.yaml", "points: [", "not valid YAML"),
    "plan alias bomb": ("plan.yaml", BOMB_PLAN, "alias bomb"),
    "plan a list": ("plan.yaml", "- 1\n", "a campaign plan is a mapping"),
    "plan not JSON": ("plan.json", "{", "not valid JSON"),
    "plan binary": ("plan.yaml", b"\xff\xfe\x00", "cannot read the campaign plan"),
}


@pytest.mark.parametrize("case", list(PLAN_CASES))
def test_a_bad_campaign_plan_is_refused(hostile, case):
    name, content, fragment = PLAN_CASES[case]
    plan = hostile.write(name, content)
    hostile.refused(["flighttest", "campaign", "--out", "campaign", "--plan", plan], fragment)


def test_aircraft_files_the_simulator_refuses(hostile):
    # a surface feeding an input the build-up lacks, an unknown fcs, a module that does not import
    base = "format: highalpha-aircraft/1\nreferences: {r: ref}\n" + "".join(
        f"{section}:\n"
        + "".join(
            f"  {name}: {{value: {value}, unit: '{unit}', source: r, location: x, "
            "status: source}\n"
            for name, value, unit in fields
        )
        for section, fields in (
            (
                "reference_geometry",
                (
                    ("wing_area", 300.0, "ft^2"),
                    ("span", 30.0, "ft"),
                    ("mean_aerodynamic_chord", 11.32, "ft"),
                    ("moment_reference_xcg", 0.35, "1"),
                ),
            ),
            (
                "mass_properties",
                (
                    ("weight", 20500.0, "lbf"),
                    ("ixx", 9496.0, "slug*ft^2"),
                    ("iyy", 55814.0, "slug*ft^2"),
                    ("izz", 63100.0, "slug*ft^2"),
                    ("ixz", 982.0, "slug*ft^2"),
                    ("xcg", 0.35, "1"),
                    ("ycg", 0.0, "ft"),
                    ("zcg", 0.0, "ft"),
                ),
            ),
        )
    )
    surface = (
        "surfaces:\n  canard: {unit: deg, feeds: [canard], role: pitch,"
        " min: {value: -5.0, unit: deg, source: r, location: x, status: source},"
        " max: {value: 5.0, unit: deg, source: r, location: x, status: source},"
        " rate: {value: 10.0, unit: deg/s, source: r, location: x, status: source}}\n"
    )
    feeds = hostile.write("feeds.yaml", base + "fcs: none\n" + surface)
    hostile.refused(["trim", "--aircraft", feeds], "surface 'canard' feeds 'canard'")
    unknown = hostile.write("unknown.yaml", base + "fcs: tp1538\n")
    hostile.refused(["trim", "--aircraft", unknown], "not f16, none or module:function")
    missing = hostile.write("missing.yaml", base + "fcs: no_such_laws_xyz:law\n")
    hostile.refused(["trim", "--aircraft", missing], "does not import")
    hostile.refused(
        [
            "flighttest",
            "generate",
            "--manoeuvre",
            "pitch-doublet",
            "--out",
            "tp",
            "--aircraft",
            feeds,
        ],
        "needs fcs f16",
    )
