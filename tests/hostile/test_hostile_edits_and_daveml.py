"""Hostile edit files (``update apply``) and DAVE-ML files (``db import-daveml``)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[1] / "data"
BAD_DAVEML = sorted((DATA / "daveml" / "bad").glob("*.dml"))
GOOD_DAVEML = DATA / "daveml" / "good_all_features.dml"

ADD = {"kind": "add", "table": "CX_basic", "value": 0.01}
EDIT_CASES: dict[str, tuple[str | bytes, str]] = {
    "not JSON": ("[{", "cannot read edits"),
    "binary": (b"\xff\xfe\x00\x01", "cannot read edits"),
    "a number": ("5", "a JSON list of edits"),
    "a string": ('"add"', "a JSON list of edits"),
    "edits not a list": (json.dumps({"edits": 3}), "a JSON list of edits"),
    "a list of numbers": ("[1, 2]", "each edit is a JSON object"),
    "a list of lists": ("[[1]]", "each edit is a JSON object"),
    "empty list": ("[]", "no edits to apply"),
    "unknown field": (json.dumps([{**ADD, "colour": "red"}]), "unknown field"),
    "missing kind": (json.dumps([{"table": "CX_basic", "value": 1}]), "missing field 'kind'"),
    "missing table": (json.dumps([{"kind": "add", "value": 1}]), "missing field 'table'"),
    "kind a number": (json.dumps([{**ADD, "kind": 3}]), "'kind' must be a string"),
    "table a list": (json.dumps([{**ADD, "table": ["CX_basic"]}]), "'table' must be a string"),
    "kind unknown": (json.dumps([{**ADD, "kind": "multiply"}]), "unknown edit kind"),
    "table unknown": (json.dumps([{**ADD, "table": "CQ_basic"}]), "no table 'CQ_basic'"),
    "value true": (json.dumps([{**ADD, "value": True}]), "value must be a finite number"),
    "value false": (json.dumps([{**ADD, "value": False}]), "value must be a finite number"),
    "value text": (json.dumps([{**ADD, "value": "0.01"}]), "value must be a finite number"),
    "value NaN": ('[{"kind": "add", "table": "CX_basic", "value": NaN}]', "finite number"),
    "value Infinity": ('[{"kind": "scale", "table": "CX_basic", "value": Infinity}]', "finite"),
    "value null": (json.dumps([{**ADD, "value": None}]), "value must be a finite number"),
    "value a list": (json.dumps([{**ADD, "value": [1]}]), "value must be a finite number"),
    "region a list": (json.dumps([{**ADD, "region": [1, 2]}]), "region must map"),
    "region of one number": (json.dumps([{**ADD, "region": {"alpha": [1]}}]), "region must map"),
    "region of text": (json.dumps([{**ADD, "region": {"alpha": ["a", "b"]}}]), "region must map"),
    "region reversed": (json.dumps([{**ADD, "region": {"alpha": [50, 20]}}]), "[low, high]"),
    "region boolean": (json.dumps([{**ADD, "region": {"alpha": [True, 2]}}]), "region must map"),
    "region empty of breakpoints": (
        json.dumps([{**ADD, "region": {"alpha": [1000, 2000]}}]),
        "contains no breakpoint",
    ),
    "region unknown variable": (
        json.dumps([{**ADD, "region": {"gamma": [0, 1]}}]),
        "gamma",
    ),
    "blend a list": (json.dumps([{**ADD, "blend": [1]}]), "blend must map"),
    "blend text": (json.dumps([{**ADD, "blend": {"alpha": "wide"}}]), "blend must map"),
    "flights a string": (json.dumps([{**ADD, "flights": "F01"}]), "flights must be a list"),
    "parity unknown": (
        json.dumps([{"kind": "mirror_sideslip", "table": "CY_basic", "parity": "both"}]),
        "parity must be",
    ),
    "reason a number": (json.dumps([{**ADD, "reason": 5}]), "reason must be a string"),
    "replace_table wrong shape": (
        json.dumps([{"kind": "replace_table", "table": "CX_basic", "value": [[1.0, 2.0]]}]),
        "values have shape",
    ),
    "replace_table with true": (
        json.dumps([{"kind": "replace_table", "table": "CX_basic", "value": [[True, 1.0]]}]),
        "nested list of finite numbers",
    ),
    "replace_table with text": (
        json.dumps([{"kind": "replace_table", "table": "CX_basic", "value": [["a"]]}]),
        "nested list of finite numbers",
    ),
    "add_table ragged": (
        json.dumps([{"kind": "add_table", "table": "CX_basic", "value": [[1.0], [1.0, 2.0]]}]),
        "CX_basic",
    ),
    "add_table empty": (
        json.dumps([{"kind": "add_table", "table": "CX_basic", "value": []}]),
        "nested list of finite numbers",
    ),
}


@pytest.mark.parametrize("case", list(EDIT_CASES))
def test_a_bad_edit_file_is_refused(hostile, case):
    content, fragment = EDIT_CASES[case]
    edit = hostile.write("edit.json", content)
    hostile.refused(["update", "apply", edit, "--out", "v2"], fragment)


def test_an_edit_file_that_does_not_exist_is_refused(hostile):
    hostile.refused(["update", "apply", "nope.json", "--out", "v2"], "nope.json")


@pytest.mark.parametrize("path", BAD_DAVEML, ids=[p.stem for p in BAD_DAVEML])
def test_a_bad_daveml_file_is_refused(hostile, path):
    hostile.refused(["db", "import-daveml", path, "out"], path.name)


def test_a_daveml_file_failing_its_own_check_data_is_refused(hostile):
    text = GOOD_DAVEML.read_text(encoding="utf-8")
    # Move every expected output of the check data far off its tolerance.
    damaged, count = re.subn(
        r"(<checkOutputs>.*?<signalValue>)\s*([-+0-9.eE]+)",
        lambda m: f"{m.group(1)}{float(m.group(2)) + 1e3!r}",
        text,
        flags=re.S,
    )
    assert count > 0
    path = hostile.write("damaged.dml", damaged)
    hostile.refused(["db", "import-daveml", path, "out"], "check cases", "not imported")


@pytest.mark.parametrize(
    ("name", "content", "fragment"),
    [
        ("empty.dml", "", "empty.dml"),
        ("binary.dml", bytes(range(256)), "binary.dml"),
        ("text.dml", "this is not XML", "text.dml"),
        ("json.dml", '{"DAVEfunc": 1}', "json.dml"),
    ],
)
def test_a_file_that_is_not_daveml_is_refused(hostile, name, content, fragment):
    path = hostile.write(name, content)
    hostile.refused(["db", "import-daveml", path, "out"], fragment)


def test_import_into_an_existing_folder_is_refused(hostile):
    hostile.path("out").mkdir()
    hostile.refused(["db", "import-daveml", GOOD_DAVEML, "out"], "already exists")
