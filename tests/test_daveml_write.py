"""Writing DAVE-ML: read -> write -> read gives the same definitions and identical evaluations."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from highalpha.daveml import (
    Author,
    BreakpointDef,
    DaveMLModel,
    DependentVar,
    FileHeader,
    Function,
    GriddedTableDef,
    IndependentVar,
    Provenance,
    Signal,
    StaticShot,
    VariableDef,
    daveml_string,
    read_daveml,
    write_daveml,
)
from highalpha.daveml.mathml import Apply, Identifier, Number

HERE = Path(__file__).resolve().parent
GOOD = HERE / "data" / "daveml" / "good_all_features.dml"


def same(a: object, b: object) -> bool:
    """Field-by-field equality that understands numpy arrays and nested dataclasses."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return a is not None and b is not None and np.array_equal(a, b)
    if dataclasses.is_dataclass(a) and dataclasses.is_dataclass(b):
        return type(a) is type(b) and all(
            same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a)
        )
    if isinstance(a, tuple | list) and isinstance(b, tuple | list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    return a == b


def random_inputs(model: DaveMLModel, n: int = 40) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    inputs = {v: rng.uniform(-40.0, 40.0, n) for v in model.inputs}
    if "vt" in inputs:
        inputs["vt"] = rng.uniform(100.0, 900.0, n)
    return inputs


def assert_round_trip(original: DaveMLModel, tmp_path: Path) -> DaveMLModel:
    path = write_daveml(original, tmp_path / "model.dml")
    again = read_daveml(path)
    assert same(original.header, again.header)
    assert list(original.variables) == list(again.variables)
    for var_id, variable in original.variables.items():
        copy = again.variables[var_id]
        for field in dataclasses.fields(variable):
            if field.name == "initial_value_text":
                continue  # a non-numeric initialValue is written as the number it was read as
            assert same(getattr(variable, field.name), getattr(copy, field.name)), (
                var_id,
                field.name,
            )
    for mapping in ("breakpoints", "gridded_tables", "ungridded_tables"):
        assert list(getattr(original, mapping)) == list(getattr(again, mapping))
        for key, item in getattr(original, mapping).items():
            assert same(item, getattr(again, mapping)[key]), (mapping, key)
    assert len(original.functions) == len(again.functions)
    for f, g in zip(original.functions, again.functions, strict=True):
        assert same(f, g), f.name
    assert same(original.check_cases, again.check_cases)
    inputs = random_inputs(original)
    a, b = original.evaluate(inputs), again.evaluate(inputs)
    assert list(a) == list(b)
    for var_id in a:
        np.testing.assert_array_equal(a[var_id], b[var_id], err_msg=var_id)
    assert [str(r) for r in original.run_check_cases()] == [str(r) for r in again.run_check_cases()]
    # Writing is deterministic: the re-read model writes the same text.
    assert daveml_string(again) == daveml_string(original)
    return again


def test_feature_file_round_trip(tmp_path):
    assert_round_trip(read_daveml(GOOD), tmp_path)


@pytest.mark.shared_files("path", "data/nesc/models", "*.dml")
def test_nesc_model_round_trip(path, tmp_path):
    assert_round_trip(read_daveml(path), tmp_path)


def test_in_memory_model_writes_and_reads_back(tmp_path):
    """What an exporter of the project's database would build: tables, a calculation, check data."""
    provenance = Provenance(
        authors=(Author("highalpha", "highalpha"),), creation_date="2024-05-01", prov_id="P1"
    )
    table = GriddedTableDef("CL_T", ("ALPHA", "DE"), np.arange(6.0) / 10, provenance=provenance)
    model = DaveMLModel(
        [
            VariableDef("alpha", "angleOfAttack", "deg", is_input=True, is_std_aiaa=True),
            VariableDef("de", "elevatorDeflection", "deg", is_input=True),
            VariableDef("cl_t", "liftTable", "nd", provenance=provenance),
            VariableDef(
                "cl",
                "liftCoefficient",
                "nd",
                calculation=Apply("times", (Identifier("cl_t"), Number(2.0))),
                is_output=True,
            ),
        ],
        header=FileHeader(name="exported", authors=(Author("highalpha", "highalpha"),)),
        breakpoints=[
            BreakpointDef("ALPHA", [0.0, 10.0, 20.0], units="deg"),
            BreakpointDef("DE", [-25.0, 25.0]),
        ],
        gridded_tables=[table],
        functions=[
            Function(
                "CL",
                (IndependentVar("alpha", extrapolate="both"), IndependentVar("de")),
                DependentVar("cl_t"),
                table,
            )
        ],
        check_cases=[
            StaticShot(
                "mid",
                inputs=(
                    Signal(5.0, name="angleOfAttack", units="deg"),
                    Signal(0.0, name="elevatorDeflection", units="deg"),
                ),
                outputs=(Signal(2 * (0.05 + 0.1), name="liftCoefficient", units="nd", tol=1e-12),),
            )
        ],
    )
    assert model.run_check_cases()[0].passed
    again = assert_round_trip(model, tmp_path)
    text = (tmp_path / "model.dml").read_text()
    assert text.count('<provenance provID="P1">') == 1 and '<provenanceRef provID="P1"' in text
    assert again.gridded_tables["CL_T"].provenance == provenance
