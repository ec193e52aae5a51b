"""Hostile and malformed DAVE-ML: each file in tests/data/daveml/bad raises a one-line DaveMLError
that names the file and the element (with its identifier)."""

from __future__ import annotations

import socket
import tracemalloc
from pathlib import Path

import pytest

from highalpha.daveml import DaveMLError, parse_daveml, read_daveml

BAD = Path(__file__).resolve().parent / "data" / "daveml" / "bad"
GOOD = Path(__file__).resolve().parent / "data" / "daveml" / "good_all_features.dml"

#: file -> (element as the message shows it, fragment of the message)
EXPECTED = {
    "billion_laughs": ("<!ENTITY lol>", "entity declarations are refused"),
    "external_entity": ("<!ENTITY xxe>", "entity declarations are refused"),
    "external_parameter_entity": ("<!ENTITY remote>", "entity declarations are refused"),
    "undeclared_named_entity": ("", "undefined entity: line 4"),
    "not_well_formed": ("", "mismatched tag: line 4"),
    "wrong_root": ("<DAVEfunc>", "root element is <DAVEmodel>"),
    "no_file_header": ("<DAVEfunc>", "missing required <fileHeader>"),
    "unknown_top_level_element": ("<DAVEfunc>", "unexpected <script> in <DAVEfunc>"),
    "unknown_element_in_functionDefn": (
        '<function name="f">',
        "unexpected <griddedTableBogus> in <functionDefn>",
    ),
    "unknown_element_in_variableDef": ('<variableDef varID="x">', "unexpected <isInputt>"),
    "unknown_mathml_operator": ('<variableDef varID="y">', "unsupported MathML operator <sqrt>"),
    "bad_cn": ('<variableDef varID="y">', "<cn> holds 'one'"),
    "wrong_arity": ('<variableDef varID="y">', "<divide/> takes 2 arguments, got 3"),
    "undefined_variable": ('<variableDef varID="y">', "undefined variable 'nosuch'"),
    "cyclic_calculation": ('<variableDef varID="a">', "cyclic definition a -> b -> a"),
    "cyclic_through_function": ('<variableDef varID="a">', "cyclic definition a -> b -> a"),
    "duplicate_varid": ('<variableDef varID="x">', "defined more than once"),
    "missing_varid": ('<variableDef name="nameOnly">', "missing required attribute 'varID'"),
    "non_numeric_initial_value": ('<variableDef varID="x">', "initialValue 'import os'"),
    "table_size_mismatch": (
        '<griddedTableDef gtID="T">',
        "5 values but its breakpoints (B:3 x C:2) need 6",
    ),
    "inline_table_size_mismatch": ('<griddedTableDef gtID="INLINE">', "4 values"),
    "table_dimension_mismatch": ('<function name="f">', "2 breakpoint sets but the function has 1"),
    "non_numeric_data_table": ('<griddedTableDef gtID="T">', "value 3 ('abc') is not a number"),
    "decreasing_breakpoints": ('<breakpointDef bpID="B">', "must increase strictly"),
    "undefined_breakpoint": ('<griddedTableDef gtID="T">', "undefined breakpointDef 'NOPE'"),
    "undefined_table_ref": ('<function name="f">', "undefined griddedTableDef 'NOPE'"),
    "undefined_function_input": ('<function name="f">', "independent variable 'ghost'"),
    "defined_twice": ('<function name="f">', "has a calculation and is also a function output"),
    "bad_extrapolate": ('<function name="f">', "extrapolate='sideways'"),
    "ungridded_row_length": ('<ungriddedTableDef utID="U">', "dataPoint 3 has 2 numbers"),
    "check_output_without_tol": ('<staticShot name="no tolerance">', "has no <tol>"),
    "check_unknown_signal": ('<staticShot name="ghost signal">', "'ghost' is not a variable"),
    "check_incompatible_units": (
        '<staticShot name="feet are not seconds">',
        "cannot convert 's' to 'ft'",
    ),
}


def test_every_bad_file_has_an_expectation():
    assert {p.stem for p in BAD.glob("*.dml")} == set(EXPECTED)


@pytest.mark.parametrize("stem", sorted(EXPECTED))
def test_bad_file_raises_one_line_error_naming_file_and_element(stem):
    path = BAD / f"{stem}.dml"
    element, fragment = EXPECTED[stem]
    with pytest.raises(DaveMLError) as raised:
        read_daveml(path)
    error = raised.value
    message = str(error)
    assert isinstance(error, ValueError)
    assert "\n" not in message
    assert message.startswith(f"{path}: {element}: " if element else f"{path}: ")
    assert fragment in message
    assert error.source == str(path)


def test_billion_laughs_is_refused_before_any_expansion():
    # Expanded, the file is 10^9 copies of "lol" (3 GB): refused before expansion, the read
    # allocates a few times the file's size (tracemalloc's peak, not a clock).
    tracemalloc.start()
    try:
        with pytest.raises(DaveMLError) as raised:
            read_daveml(BAD / "billion_laughs.dml")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 5_000_000
    assert len(str(raised.value)) < 500


def test_external_entity_content_never_reaches_the_model(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOP-SECRET-TOKEN")
    text = f"""<?xml version="1.0"?>
<!DOCTYPE DAVEfunc [ <!ENTITY leak SYSTEM "{secret.as_uri()}"> ]>
<DAVEfunc><fileHeader name="&leak;"><author name="a" org="b"/><creationDate date="2024-01-01"/>
</fileHeader><variableDef name="x" varID="x" units="nd"/></DAVEfunc>"""
    with pytest.raises(DaveMLError) as raised:
        parse_daveml(text, "leak.dml")
    assert "TOP-SECRET-TOKEN" not in str(raised.value)
    assert "<!ENTITY leak>" in str(raised.value)


def test_external_dtd_is_not_retrieved(monkeypatch):
    """Real files name the DAVEfunc DTD by URL; reading them must not touch the network."""

    def no_network(*args, **kwargs):
        raise AssertionError("network access attempted")

    monkeypatch.setattr(socket, "socket", no_network)
    monkeypatch.setattr(socket, "create_connection", no_network)
    model = read_daveml(GOOD)  # its DOCTYPE points at http://daveml.org/DTDs/2p0/DAVEfunc.dtd
    assert model.name == "highalpha DAVE-ML feature test"


def test_missing_file_and_empty_text():
    with pytest.raises(DaveMLError, match="cannot read file"):
        read_daveml(BAD / "does_not_exist.dml")
    with pytest.raises(DaveMLError, match="not well-formed XML"):
        parse_daveml("", "empty.dml")


def test_deeply_nested_math_is_refused():
    body = "<ci>x</ci>"
    for _ in range(500):
        body = f"<apply><minus/>{body}</apply>"
    text = f"""<DAVEfunc><fileHeader><author name="a" org="b"/><creationDate date="2024-01-01"/>
</fileHeader><variableDef name="x" varID="x" units="nd"><isInput/></variableDef>
<variableDef name="y" varID="y" units="nd"><calculation><math>{body}</math></calculation>
</variableDef></DAVEfunc>"""
    with pytest.raises(
        DaveMLError, match=r'deep.dml: <variableDef varID="y">: MathML nested deeper'
    ):
        parse_daveml(text, "deep.dml")


def test_unsupported_spline_interpolation_is_named():
    text = GOOD.read_text().replace('interpolate="floor"', 'interpolate="cubicSpline"')
    with pytest.raises(DaveMLError, match=r'<function name="CL step lookup">: .*cubicSpline'):
        parse_daveml(text, "spline.dml")


def test_evaluation_errors_name_the_problem():
    model = read_daveml(GOOD)
    with pytest.raises(DaveMLError, match="'nosuch' is not a variable"):
        model.evaluate({"alpha": 1.0, "mach": 0.5, "nosuch": 1.0})
    with pytest.raises(DaveMLError, match="'cl' is not an input"):
        model.evaluate({"alpha": 1.0, "mach": 0.5, "cl": 1.0})
    with pytest.raises(DaveMLError, match="missing input 'mach'"):
        model.evaluate({"alpha": 1.0})
    with pytest.raises(DaveMLError, match="do not broadcast"):
        model.evaluate({"alpha": [1.0, 2.0], "mach": [0.1, 0.2, 0.3]})
