"""The compiled DAVE-ML kernel against the numpy evaluator, the embedded check data, and the
DAVE-ML semantics the numpy evaluator implements (operators, tables, limits, overrides)."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from highalpha.daveml import (
    BreakpointDef,
    DaveMLError,
    DaveMLModel,
    DependentVar,
    Function,
    GriddedTableDef,
    IndependentVar,
    UngriddedTableDef,
    VariableDef,
    read_daveml,
)
from highalpha.daveml.compiled import (
    CompileError,
    compile_model,
    evaluate_code,
    make_workspace,
)
from highalpha.daveml.mathml import OPERATORS, Apply, Constant, Identifier, Number, Piecewise


def assert_same(numpy_out: dict, compiled_out: dict, rtol: float = 1e-12) -> None:
    """Equal to 1e-12, relative to the magnitude where it exceeds 1; NaN exactly where NaN."""
    assert numpy_out.keys() == compiled_out.keys()
    for name, expected in numpy_out.items():
        got = compiled_out[name]
        assert got.shape == expected.shape, name
        np.testing.assert_array_equal(np.isnan(got), np.isnan(expected), err_msg=name)
        finite = np.isfinite(expected)
        np.testing.assert_array_equal(
            got[~finite & ~np.isnan(expected)], expected[~finite & ~np.isnan(expected)]
        )
        scale = np.maximum(1.0, np.abs(expected[finite]))
        error = np.abs(got[finite] - expected[finite]) / scale
        assert error.size == 0 or error.max() <= rtol, (name, float(error.max()))


def random_inputs(model: DaveMLModel, n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Inputs spread well beyond every table's breakpoints (so clamping is exercised)."""
    inputs = {}
    for var_id in model.inputs:
        default = model.variables[var_id].initial_value
        if default is None:
            inputs[var_id] = rng.uniform(-60.0, 60.0, n)
        else:
            inputs[var_id] = default + rng.uniform(-2.0, 2.0, n) * (abs(default) + 1.0)
    return inputs


@pytest.mark.shared_files("path", "data/nesc/models", "*.dml")
def test_nesc_model_equals_numpy_evaluator(path):
    model = read_daveml(path)
    compiled = compile_model(model)
    rng = np.random.default_rng(abs(hash(path.name)) % 2**32)
    inputs = random_inputs(model, 3000, rng)
    assert_same(model.evaluate(inputs), compiled.evaluate(inputs))


@pytest.mark.shared_files("path", "data/nesc/models", "*.dml")
def test_nesc_model_passes_its_check_cases(path):
    model = read_daveml(path)
    expected = model.run_check_cases()
    got = compile_model(model).run_check_cases()
    assert len(got) == len(expected) == len(model.check_cases)
    for ours, theirs in zip(got, expected, strict=True):
        assert ours.passed, str(ours)
        for a, b in zip(
            ours.outputs + ours.internals, theirs.outputs + theirs.internals, strict=True
        ):
            assert a.var_id == b.var_id
            assert a.computed == pytest.approx(b.computed, rel=1e-12, abs=1e-12)


def test_f16_check_data_are_actually_exercised(nesc_models_dir):
    # The F-16 aero and prop files are the ones with check data (16 and 9 cases).
    aero = compile_model(read_daveml(nesc_models_dir / "F16_package/F16_S119_source/F16_aero.dml"))
    prop = compile_model(read_daveml(nesc_models_dir / "F16_package/F16_S119_source/F16_prop.dml"))
    results = aero.run_check_cases() + prop.run_check_cases()
    assert len(results) == 25
    assert all(r.passed for r in results)
    # Tolerances 1e-6 (aero) and 1e-5..6e-4 (prop) are met with large margins except the one
    # prop output rounded elsewhere (test_daveml_nesc_models documents it).
    assert max(r.worst_ratio for r in results[:16]) < 1e-5


def test_kernel_runs_inside_other_compiled_code(nesc_models_dir):
    """evaluate_code from an njit loop (how a simulation step uses it) gives the same values."""
    model = read_daveml(nesc_models_dir / "F16_package/F16_S119_source/F16_aero.dml")
    compiled = compile_model(model)
    rng = np.random.default_rng(7)
    inputs = random_inputs(model, 200, rng)
    expected = model.evaluate(inputs)

    @numba.njit
    def loop(ints, floats, points, given, scratch, index_scratch):
        for k in range(points.shape[0]):
            evaluate_code(ints, floats, points[k], given, scratch, index_scratch)

    points = np.tile(compiled.initial_values(), (200, 1))
    for var_id, values in inputs.items():
        points[:, compiled.slot(var_id)] = values
    loop(
        *compiled.code, points, np.zeros(points.shape[1], np.bool_), *make_workspace(compiled.code)
    )
    for var_id in ("cx", "cz", "cm", "cl", "cn"):
        np.testing.assert_allclose(
            points[:, compiled.slot(var_id)], expected[var_id], rtol=1e-12, atol=1e-14
        )


# --- semantics on in-memory models ---------------------------------------------------------------


def _operator_model() -> DaveMLModel:
    """Every MathML operator the reader knows, applied to inputs x, y, z (as many as it takes)."""
    x, y, z = Identifier("x"), Identifier("y"), Identifier("z")
    variables = [
        VariableDef("x", "x", "nd", is_input=True),
        VariableDef("y", "y", "nd", is_input=True),
        VariableDef("z", "z", "nd", is_input=True),
    ]
    for name, operator in OPERATORS.items():
        counts = {operator.min_args, min(operator.max_args or 3, 3)}
        for count in sorted(counts):
            arguments = (x, y, z)[:count]
            variables.append(
                VariableDef(
                    f"{name}_{count}", f"{name}_{count}", "nd", calculation=Apply(name, arguments)
                )
            )
    variables += [
        VariableDef(
            "root3", "root3", "nd", calculation=Apply("root", (x,), (("degree", Number(3.0)),))
        ),
        VariableDef("rooty", "rooty", "nd", calculation=Apply("root", (x,), (("degree", y),))),
        VariableDef(
            "logb", "logb", "nd", calculation=Apply("log", (x,), (("logbase", Number(2.0)),))
        ),
        VariableDef(
            "pw",
            "pw",
            "nd",
            calculation=Piecewise(
                (
                    (Apply("times", (x, Number(2.0))), Apply("lt", (x, y))),
                    (Constant("pi"), Apply("gt", (x, z))),
                ),
                Apply("minus", (z,)),
            ),
        ),
        VariableDef(
            "pw_undefined",
            "pw_undefined",
            "nd",
            calculation=Piecewise(((y, Apply("geq", (x, Number(0.0)))),)),
        ),
        VariableDef(
            "constants",
            "constants",
            "nd",
            calculation=Apply(
                "plus",
                (
                    Constant("exponentiale"),
                    Constant("eulergamma"),
                    Constant("true"),
                    Constant("false"),
                ),
            ),
        ),
        # A chain of uses: an expression of expressions, and a limited intermediate.
        VariableDef(
            "limited",
            "limited",
            "nd",
            calculation=Apply("times", (x, y)),
            min_value=-2.0,
            max_value=3.0,
        ),
        VariableDef(
            "uses",
            "uses",
            "nd",
            calculation=Apply("plus", (Identifier("limited"), Identifier("pw"))),
        ),
    ]
    return DaveMLModel(variables, source="operators")


def test_every_operator_matches_the_numpy_evaluator():
    model = _operator_model()
    compiled = compile_model(model)
    rng = np.random.default_rng(3)
    specials = np.array([0.0, -0.0, 1.0, -1.0, 2.0, -8.0, 0.5, np.nan, np.inf, -np.inf, 3.0, -2.5])
    grid = np.array(np.meshgrid(specials, specials, specials[:6])).reshape(3, -1)
    x = np.concatenate([grid[0], rng.uniform(-5, 5, 2000)])
    y = np.concatenate([grid[1], rng.uniform(-5, 5, 2000)])
    z = np.concatenate([grid[2], rng.uniform(-5, 5, 2000)])
    with np.errstate(all="ignore"):
        expected = model.evaluate({"x": x, "y": y, "z": z})
    got = compiled.evaluate({"x": x, "y": y, "z": z})
    # numpy's own root of -inf depends on its representation (a scalar exponent 0.5 is taken as
    # sqrt, NaN; an array of them goes through pow, +inf): the kernel follows sqrt, so the
    # variable-degree root is compared at finite x only.
    finite_x = np.isfinite(x)
    expected["rooty"], got["rooty"] = expected["rooty"][finite_x], got["rooty"][finite_x]
    assert_same(expected, got)
    # The comparison is not vacuous: NaN, inf and every piece of the piecewise occur.
    assert np.isnan(expected["divide_2"]).any() and np.isinf(expected["divide_2"]).any()
    first = x < y
    second = ~first & (x > z)
    rest = ~first & ~second
    assert np.any(first & (expected["pw"] == 2.0 * x))
    assert np.any(second & (expected["pw"] == np.pi))
    assert np.any(rest & (expected["pw"] == -z))
    assert np.isnan(expected["pw_undefined"]).any()


def one_dimensional(**independent) -> DaveMLModel:
    """y(x) on breakpoints 0, 10, 20 with values 0, 1, 4."""
    variables = [VariableDef("x", "x", "deg", is_input=True), VariableDef("y", "y", "nd")]
    table = GriddedTableDef("T", ("X",), [0.0, 1.0, 4.0])
    function = Function("f", (IndependentVar("x", **independent),), DependentVar("y"), table)
    return DaveMLModel(
        variables,
        breakpoints=[BreakpointDef("X", [0.0, 10.0, 20.0])],
        gridded_tables=[table],
        functions=[function],
        source="memory",
    )


XS = np.array([np.nan, -10.0, -5.0, 0.0, 4.9, 5.0, 9.999, 10.0, 10.5, 14.9, 15.0, 20.0, 25.0, 30.0])


@pytest.mark.parametrize("extrapolate", ["neither", "min", "max", "both"])
@pytest.mark.parametrize("interpolate", ["linear", "floor", "ceiling", "discrete"])
@pytest.mark.parametrize("limits", [{}, {"min": -5.0, "max": 25.0}, {"min": 2.0}])
def test_table_modes_match(extrapolate, interpolate, limits):
    model = one_dimensional(extrapolate=extrapolate, interpolate=interpolate, **limits)
    assert_same(model.evaluate({"x": XS}), compile_model(model).evaluate({"x": XS}))


def test_tables_of_one_to_five_dimensions_and_single_value_axes():
    rng = np.random.default_rng(5)
    for ndim in range(1, 6):
        sizes = [int(s) for s in rng.integers(1, 5, ndim)]
        sizes[0] = max(sizes[0], 2)
        breakpoints = [
            BreakpointDef(f"B{k}", np.cumsum(rng.uniform(0.5, 2.0, n)) - 2.0)
            for k, n in enumerate(sizes)
        ]
        table = GriddedTableDef(
            "T", tuple(b.bp_id for b in breakpoints), rng.normal(size=int(np.prod(sizes)))
        )
        names = [f"v{k}" for k in range(ndim)]
        model = DaveMLModel(
            [VariableDef(n, n, "nd", is_input=True) for n in names]
            + [VariableDef("out", "out", "nd")],
            breakpoints=breakpoints,
            gridded_tables=[table],
            functions=[
                Function(
                    "f",
                    tuple(
                        IndependentVar(n, extrapolate=("both", "neither")[k % 2])
                        for k, n in enumerate(names)
                    ),
                    DependentVar("out"),
                    table,
                )
            ],
        )
        inputs = {n: rng.uniform(-4.0, 6.0, 500) for n in names}
        assert_same(model.evaluate(inputs), compile_model(model).evaluate(inputs))


def test_one_dimensional_ungridded_and_refusal_of_higher_ones():
    table = UngriddedTableDef("U1", [[10.0, 1.0], [0.0, 0.0], [20.0, 4.0]])
    model = DaveMLModel(
        [VariableDef("x", "x", "nd", is_input=True), VariableDef("y", "y", "nd")],
        functions=[
            Function(
                "g", (IndependentVar("x", min=-3.0),), DependentVar("y"), table, table_inline=True
            )
        ],
    )
    assert_same(model.evaluate({"x": XS}), compile_model(model).evaluate({"x": XS}))
    plane = UngriddedTableDef(
        "U2", [[0.0, 0.0, 0.0], [1.0, 0.0, 1.0], [0.0, 1.0, 2.0], [1.0, 1.0, 3.0]]
    )
    flat = DaveMLModel(
        [
            VariableDef("a", "a", "nd", is_input=True),
            VariableDef("b", "b", "nd", is_input=True),
            VariableDef("c", "c", "nd"),
        ],
        functions=[
            Function(
                "h",
                (IndependentVar("a"), IndependentVar("b")),
                DependentVar("c"),
                plane,
                table_inline=True,
            )
        ],
        source="memory",
    )
    with pytest.raises(
        CompileError, match=r"memory: .*ungridded tables of 2 dimensions are not supported"
    ):
        compile_model(flat)
    assert issubclass(CompileError, ValueError)


def test_limits_overrides_and_missing_inputs_as_the_numpy_evaluator():
    doubled = Apply("times", (Identifier("x"), Number(2.0)))
    model = DaveMLModel(
        [
            VariableDef("x", "x", "nd", is_input=True, min_value=0.0),
            VariableDef("k", "k", "nd", initial_value=5.0, max_value=4.0),
            VariableDef(
                "y", "y", "nd", calculation=Apply("plus", (doubled, Identifier("k"))), max_value=9.0
            ),
            VariableDef("w", "w", "nd", is_input=True, initial_value=1.5),
        ],
        source="memory",
    )
    compiled = compile_model(model)
    inputs = {"x": np.array([-1.0, 1.0, 2.0, 3.0])}
    assert_same(model.evaluate(inputs), compiled.evaluate(inputs))
    np.testing.assert_array_equal(compiled.evaluate(inputs)["y"], [4.0, 6.0, 8.0, 9.0])
    overrides = {"x": np.array([1.0, 2.0]), "k": 0.5, "w": 2.0}
    assert_same(
        model.evaluate(overrides, allow_overrides=True),
        compiled.evaluate(overrides, allow_overrides=True),
    )
    with pytest.raises(DaveMLError, match="'k' is not an input"):
        compiled.evaluate({"k": 1.0})
    with pytest.raises(DaveMLError, match="missing input 'x'"):
        compiled.evaluate({})
    with pytest.raises(DaveMLError, match="not a variable of the model"):
        compiled.evaluate({"nope": 1.0})
    # A limit can be switched off (what NESC case 3 needs for brick_aero's airspeed floor).
    compiled.without_limits("x")
    assert compiled.evaluate({"x": np.array([-1.0])})["y"][0] == pytest.approx(2.0)
