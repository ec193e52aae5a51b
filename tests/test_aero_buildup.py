"""Build-up mechanics: Kalviste identities, configurations, expressions, bad input, rebuild."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from highalpha.aero import AeroModel, BuildUpError, ModelInputError, kalviste
from highalpha.database import Database, DatabaseError
from highalpha.tables import Breakpoints, Table


def _unit_velocity(alpha, beta):
    a, b = np.deg2rad(alpha), np.deg2rad(beta)
    return np.stack([np.cos(a) * np.cos(b), np.sin(b), np.sin(a) * np.cos(b)])


@pytest.mark.parametrize("method", ["projection", "case_logic"])
def test_pure_coning_gives_zero_oscillatory_rates(rng: np.random.Generator, method) -> None:
    alpha = rng.uniform(5, 85, 2000)
    beta = rng.uniform(-25, 25, 2000)
    omega = rng.uniform(-2, 2, 2000)
    p, q, r = omega * _unit_velocity(alpha, beta)
    parts = kalviste(alpha, beta, p, q, r, method=method)
    np.testing.assert_allclose(parts["Omega"], omega, atol=1e-12)
    for name in ("p_osc", "q_osc", "r_osc"):
        np.testing.assert_allclose(parts[name], 0.0, atol=1e-12)


def test_projection_output_is_perpendicular_to_velocity(rng: np.random.Generator) -> None:
    alpha, beta = rng.uniform(-80, 90, 5000), rng.uniform(-30, 30, 5000)
    p, q, r = rng.normal(size=(3, 5000))
    parts = kalviste(alpha, beta, p, q, r)
    v = _unit_velocity(alpha, beta)
    oscillation = np.stack([parts["p_osc"], parts["q_osc"], parts["r_osc"]])
    np.testing.assert_allclose(np.sum(oscillation * v, axis=0), 0.0, atol=1e-12)
    recombined = parts["Omega"] * v + oscillation
    np.testing.assert_allclose(recombined, np.stack([p, q, r]), atol=1e-12)


def test_case_logic_rules() -> None:
    # p_osc = 0 admissible (r_osc keeps the sign of r and shrinks), r_osc = 0 not: Omega = p/vx.
    alpha, beta = 30.0, 0.0
    vx, vz = np.cos(np.deg2rad(30)), np.sin(np.deg2rad(30))
    p, r = 1.0, 1.0  # r/vz = 2 would give p_osc = 1 - 2 vx < 0: reversed, so not admissible
    parts = kalviste(alpha, beta, p, 0.0, r, method="case_logic")
    assert parts["Omega"] == pytest.approx(p / vx)
    assert parts["p_osc"] == pytest.approx(0.0, abs=1e-12)
    assert parts["r_osc"] == pytest.approx(r - p / vx * vz)
    # Opposite signs of p and r: neither case admissible, no rotation.
    parts = kalviste(alpha, beta, 1.0, 0.3, -1.0, method="case_logic")
    assert parts["Omega"] == 0.0 and parts["q_osc"] == pytest.approx(0.3)
    # Body method: never a rotation.
    parts = kalviste(alpha, beta, 1.0, 0.3, 1.0, method="body")
    assert parts["Omega"] == 0.0


def _small_database(rng: np.random.Generator, **changes) -> Database:
    alpha = Breakpoints("alpha", [-10.0, 0.0, 10.0, 40.0], "deg")
    beta = Breakpoints("beta", [-20.0, 0.0, 20.0], "deg")
    tables = {
        "CZ_basic": Table("CZ_basic", [alpha, beta], -np.outer([0.1, 0.2, 1.0, 2.0], [1, 1, 1])),
        "eta": Table("eta", [Breakpoints("dh", [-25.0, 25.0], "deg")], [1.0, 0.9]),
        "Cm_basic": Table("Cm_basic", [alpha, beta], rng.normal(size=(4, 3))),
    }
    buildup = {
        "format": "highalpha-buildup/1",
        "reference": {"S": 300.0, "b": 30.0, "cbar": 11.32, "xcg_ref": 0.35},
        "inputs": [
            {"name": "alpha", "unit": "deg", "range": [-10.0, 40.0]},
            {"name": "beta", "unit": "deg", "range": [-20.0, 20.0], "default": 0.0},
            {"name": "dh", "unit": "deg", "default": 0.0},
            {"name": "p", "unit": "rad/s", "default": 0.0},
            {"name": "q", "unit": "rad/s", "default": 0.0},
            {"name": "r", "unit": "rad/s", "default": 0.0},
            {"name": "V", "unit": "ft/s", "range": [1.0, 3000.0]},
            {"name": "xcg", "unit": "cbar", "default": 0.35},
        ],
        "variables": [{"name": "double_eta", "expression": "2*eta(dh)"}],
        "coefficients": {
            "CZ": [{"name": "basic", "table": "CZ_basic", "args": ["alpha", "beta"]}],
            "Cm": [
                {
                    "name": "basic",
                    "table": "Cm_basic",
                    "args": ["alpha", "beta"],
                    "factor": "double_eta/2",
                },
                {"name": "cg_transfer", "factor": "CZ*(xcg_ref - xcg)"},
            ],
        },
    }
    buildup.update(changes)
    return Database("small", "1", "test", tables, buildup)


def test_factor_reads_other_totals_and_table_calls(rng: np.random.Generator) -> None:
    model = AeroModel(_small_database(rng))
    result = model.evaluate(alpha=10.0, beta=5.0, dh=25.0, xcg=0.25, V=400.0)
    cz = -1.0
    cm_table = model.database.tables["Cm_basic"](10.0, 5.0)
    assert result.total["CZ"] == pytest.approx(cz)
    assert result.components["Cm"]["basic"] == pytest.approx(cm_table * 0.9)
    assert result.components["Cm"]["cg_transfer"] == pytest.approx(cz * 0.10)
    assert result.total["Cm"] == pytest.approx(cm_table * 0.9 + cz * 0.10)


def test_configuration_replaces_tables_on_the_same_breakpoints(rng: np.random.Generator) -> None:
    base = AeroModel(_small_database(rng))
    table = base.database.tables["CZ_basic"]
    vista = base.configure({"CZ_basic": table.replace(values=table.values + 0.25)}, "VISTA-like")
    a = base.evaluate(alpha=np.linspace(-10, 40, 11), V=400.0)
    b = vista.evaluate(alpha=np.linspace(-10, 40, 11), V=400.0)
    np.testing.assert_allclose(b.total["CZ"] - a.total["CZ"], 0.25, atol=1e-12)
    np.testing.assert_allclose(
        b.components["Cm"]["cg_transfer"] - a.components["Cm"]["cg_transfer"], 0.0, atol=1e-12
    )  # xcg = xcg_ref: the transfer does not see CZ
    np.testing.assert_allclose(b.components["Cm"]["basic"], a.components["Cm"]["basic"])
    assert vista.database.parent["version"] == "1"
    other = Breakpoints("alpha2", [0.0, 1.0, 2.0, 3.0], "deg", variable="alpha")
    with pytest.raises(DatabaseError, match="keep the independent variables and breakpoints"):
        base.configure({"CZ_basic": Table("CZ_basic", [other, table.axes[1]], table.values)})
    with pytest.raises(DatabaseError, match="does not have"):
        base.configure({"CL_new": table.replace(name="CL_new")})


def test_bad_model_inputs_are_named(rng: np.random.Generator) -> None:
    model = AeroModel(_small_database(rng))
    with pytest.raises(ModelInputError, match=r"unknown model input \['mach'\]"):
        model.evaluate(alpha=1.0, V=300.0, mach=0.5)
    with pytest.raises(ModelInputError, match=r"'V' \(ft/s\) is required"):
        model.evaluate(alpha=1.0)
    with pytest.raises(ModelInputError, match="do not broadcast"):
        model.evaluate(alpha=np.zeros(3), beta=np.zeros(4), V=300.0)
    with pytest.raises(ModelInputError, match="unknown component"):
        model.evaluate(keep=["CZ.nothing"], alpha=1.0, V=300.0)


def test_nan_input_gives_nan_only_for_that_slice(rng: np.random.Generator) -> None:
    model = AeroModel(_small_database(rng))
    result = model.evaluate(alpha=np.array([1.0, np.nan, 5.0]), V=300.0)
    assert np.isnan(result.total["CZ"][1])
    assert np.all(np.isfinite(result.total["CZ"][[0, 2]]))
    assert list(result.invalid) == [False, True, False]
    assert "an input was NaN" in model.describe_flags(int(result.flags[1]))


def test_pint_quantities_are_converted_at_the_edge(rng: np.random.Generator) -> None:
    import pint

    units = pint.UnitRegistry()
    model = AeroModel(_small_database(rng))
    degrees = model.evaluate(alpha=10.0, V=400.0)
    radians = model.evaluate(
        alpha=units.Quantity(np.deg2rad(10.0), "rad"), V=units.Quantity(400 * 0.3048, "m/s")
    )
    assert radians.total["CZ"] == pytest.approx(degrees.total["CZ"])


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"coefficients": {"CQ": []}}, "unknown coefficient"),
        (
            {"coefficients": {"CZ": [{"name": "x", "table": "nope", "args": ["alpha"]}]}},
            "unknown table 'nope'",
        ),
        (
            {"coefficients": {"CZ": [{"name": "x", "table": "CZ_basic", "args": ["alpha"]}]}},
            "has 2 axes",
        ),
        (
            {"coefficients": {"CZ": [{"name": "x", "factor": "__import__('os')"}]}},
            "unknown function",
        ),
        ({"coefficients": {"CZ": [{"name": "x", "factor": "alpha.real"}]}}, "not allowed"),
        ({"coefficients": {"CZ": [{"name": "x", "factor": "gamma*2"}]}}, "unknown name 'gamma'"),
        (
            {
                "coefficients": {
                    "CZ": [{"name": "x", "factor": "Cm"}],
                    "Cm": [{"name": "y", "factor": "CZ"}],
                }
            },
            "depends on its own total",
        ),
        ({"rates": {"method": "spin"}}, "unknown rates.method"),
        ({"format": "other"}, "'format' must be"),
    ],
)
def test_bad_buildup_definitions_are_refused(rng: np.random.Generator, change, message) -> None:
    with pytest.raises(DatabaseError, match=message):
        AeroModel(_small_database(rng, **change))
    assert issubclass(BuildUpError, ValueError)


def _numbers(node: object) -> list[float]:
    if isinstance(node, bool):
        return []
    if isinstance(node, (int, float)):
        return [float(node)]
    if isinstance(node, dict):
        return [x for value in node.values() for x in _numbers(value)]
    if isinstance(node, list):
        return [x for value in node for x in _numbers(value)]
    return []


def _same_within(committed: object, rebuilt: object, atol: float, where: str) -> None:
    """Same structure and text; numbers equal to within ``atol`` (the file's ulp scale)."""
    if isinstance(committed, dict):
        assert isinstance(rebuilt, dict) and sorted(committed) == sorted(rebuilt), where
        for key in committed:
            _same_within(committed[key], rebuilt[key], atol, f"{where}/{key}")
    elif isinstance(committed, list):
        assert isinstance(rebuilt, list) and len(committed) == len(rebuilt), where
        for i, (a, b) in enumerate(zip(committed, rebuilt, strict=True)):
            _same_within(a, b, atol, f"{where}[{i}]")
    elif isinstance(committed, (int, float)) and not isinstance(committed, bool):
        assert isinstance(rebuilt, (int, float)) and abs(committed - rebuilt) <= atol, where
    else:
        assert committed == rebuilt, where


def test_committed_f16_database_is_the_builder_output(tp1538_dir: Path, tmp_path: Path) -> None:
    """The builder remakes the committed database: same files, same text, same numbers.

    The rotary tables go through ``np.cos``/``np.sin``, whose last bit differs between maths
    libraries (each call is within 1 ulp, and a value passes through a few of them), so numbers
    are compared to 16 ulp of the file's largest magnitude, and the manifest's hashes (which
    follow every bit) are not compared; the text files and the list of files must match exactly.
    """
    import json

    from highalpha.builders.f16_database import build_f16_database
    from highalpha.database import resolve_database

    rebuilt = build_f16_database(tp1538_dir).save(tmp_path / "f16")
    committed = resolve_database("f16")
    files = sorted(p.relative_to(committed) for p in committed.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(rebuilt) for p in rebuilt.rglob("*") if p.is_file())
    for relative in files:
        old, new = (committed / relative).read_text(), (rebuilt / relative).read_text()
        if relative.suffix != ".json":
            assert old == new, relative
            continue
        old_json, new_json = json.loads(old), json.loads(new)
        if relative.name == "manifest.json":
            assert sorted(old_json.pop("files")) == sorted(new_json.pop("files")), relative
            old_json.pop("digest"), new_json.pop("digest")
        scale = max((abs(x) for x in _numbers(old_json)), default=0.0)
        _same_within(old_json, new_json, 16 * np.finfo(float).eps * scale, str(relative))
