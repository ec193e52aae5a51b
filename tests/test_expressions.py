"""The expression language: text front end, stack machine and block code against numpy."""

from __future__ import annotations

import numpy as np
import pytest

from highalpha.expressions import (
    BlockLayout,
    ExpressionError,
    ProgramBuilder,
    TextCompiler,
    compile_block,
    evaluate_expression,
    evaluate_numpy,
    make_evaluator_scratch,
    run_block,
)
from highalpha.expressions import opcodes as op
from highalpha.tables import Breakpoints, Table, TablePacker

ETA = Table("eta", [Breakpoints("x", [-10.0, 0.0, 5.0, 20.0])], [0.5, 1.0, 0.8, 0.1])
EXPRESSIONS = [
    "beta*sgn(da)",
    "abs(da) - -beta",
    "(1 - dlef/25) * q",
    "min(da, beta) + max(beta, q) ** 2",
    "clip(da, -2, 3) / (1 + abs(q))",
    "sqrt(abs(beta)) * sind(da) + cosd(beta) - sin(q) * cos(da) + tan(q / 4)",
    "eta(da * 3) * eta(beta)",
    # q / 2 leaves [-1, 1] in some draws: NaN there, in numpy as in the kernel
    "asin(q / 2) + acos(clip(da / 9, -1, 1)) * atan(beta) - atan2(beta, da)",
    "exp(q) / (1 + ln(1 + abs(beta))) + log10(1 + dlef) + floor(da) - ceil(beta)",
    "2.5",
    "q",
]
VARIABLES = ("beta", "da", "dlef", "q")


def _inputs(n: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(2024)  # each caller its own draws, whatever ran before
    values = {
        "beta": rng.uniform(-8.0, 8.0, n),
        "da": rng.uniform(-9.0, 9.0, n),
        "dlef": rng.uniform(0.0, 25.0, n),
        "q": rng.normal(0.0, 1.0, n),
    }
    # sgn(0) = +1 and sgn(-0) = +1; NaN propagates through min, max and clip.
    values["da"][:4] = [0.0, -0.0, np.nan, 2.0]
    values["beta"][3] = np.nan
    return values


def _compile() -> tuple[ProgramBuilder, list[int]]:
    packer = TablePacker()
    builder = ProgramBuilder(packer)
    compiler = TextCompiler(builder, {v: k for k, v in enumerate(VARIABLES)}, {"eta": 0})
    packer.add(ETA)
    indices = [compiler.compile(text, "test") for text in EXPRESSIONS]
    assert compiler.compile(" beta * sgn( da ) ", "test") == indices[0]  # same tree, same index
    return builder, indices


def test_stack_machine_and_block_code_agree_exactly_and_match_numpy() -> None:
    builder, indices = _compile()
    program = builder.pack()
    n = 400
    inputs = _inputs(n)
    values = np.array([inputs[v] for v in VARIABLES])
    sf, si = make_evaluator_scratch(builder.max_depth)
    stack_values = np.empty((len(indices), n))
    for j, e in enumerate(indices):
        for k in range(n):
            stack_values[j, k], _ = evaluate_expression(
                program.ints, program.floats, e, values[:, k].copy(), sf, si
            )
    n_variables = len(VARIABLES)
    n_expressions = builder.n_expressions
    constants = program.constants()
    layout = BlockLayout(
        constant_base=n_variables + n_expressions,
        temporary_base=n_variables + n_expressions + constants.size,
        expression_base=n_variables,
    )
    block = compile_block(program, indices, layout)
    for m in (n, 3):  # instruction by instruction, and column by column
        work = np.zeros((layout.temporary_base + block.depth, m))
        work[:n_variables] = values[:, :m]
        work[layout.constant_base : layout.temporary_base] = constants[:, None]
        clamped = np.zeros(m, np.bool_)
        bf, bi = make_evaluator_scratch(8)
        code = block.code
        run_block(
            program.ints,
            program.floats,
            code,
            block.lookup_args,
            work,
            0,
            len(code),
            m,
            clamped,
            bf,
            bi,
        )
        np.testing.assert_array_equal(work[block.result_row], stack_values[:, :m])
    with np.errstate(invalid="ignore"):
        for text, row in zip(EXPRESSIONS, stack_values, strict=True):
            expected = np.broadcast_to(evaluate_numpy(text, inputs, {"eta": ETA}), (n,))
            # libm and numpy's vectorised sin, cos, sqrt may differ in the last bit.
            np.testing.assert_allclose(row, expected, rtol=1e-15, atol=1e-15, err_msg=text)
    sgn_row = stack_values[0]
    assert sgn_row[0] == inputs["beta"][0] and sgn_row[1] == inputs["beta"][1]
    assert np.isnan(stack_values[3][2:4]).all() and np.isnan(stack_values[4][2])


def test_conditionals_run_only_the_selected_piece_and_have_no_block_form() -> None:
    builder = ProgramBuilder()
    # x < 0 ? -x : (x > 2 ? 2 : x), with a NaN condition counting as false.
    builder.begin()
    builder.variable(0)
    builder.constant(0.0)
    builder.operation(op.LT, 2)
    first = builder.branch_if_false()
    builder.variable(0)
    builder.operation(op.NEGATE)
    to_end = [builder.jump()]
    builder.land(first)
    builder.variable(0)
    builder.constant(2.0)
    builder.operation(op.GT, 2)
    second = builder.branch_if_false()
    builder.constant(2.0)
    to_end.append(builder.jump())
    builder.land(second)
    builder.variable(0)
    for label in to_end:
        builder.land(label)
    expression = builder.end()
    program = builder.pack()
    sf, si = make_evaluator_scratch(builder.max_depth)
    for x, expected in ((-3.0, 3.0), (1.5, 1.5), (7.0, 2.0)):
        value, _ = evaluate_expression(
            program.ints, program.floats, expression, np.array([x]), sf, si
        )
        assert value == expected
    value, _ = evaluate_expression(
        program.ints, program.floats, expression, np.array([np.nan]), sf, si
    )
    assert np.isnan(value)
    with pytest.raises(ValueError, match="no block form"):
        compile_block(program, [expression], BlockLayout(1, 3, 1))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("alpha + 1", "unknown name 'alpha'"),
        ("beta.real", "is not allowed"),
        ("__import__('os')", "unknown function or table"),
        ("min(beta)", r"min\(\) takes 2"),
        ("eta(beta, q)", "table 'eta' takes 1 argument"),
        ("beta +", "cannot parse"),
        ("beta * 9**9**9**9", r"'9 \*\* 9 \*\* 9' in .* is not a finite number \(inf\)"),
        ("q / (1/0)", "'1 / 0' in 'q / \\(1/0\\)' is not a finite number"),
        ("q + sqrt(-1)", r"'sqrt\(-1\)' .* is not a finite number \(nan\)"),
        ("(" * 300 + "q" + ")" * 300, r"cannot parse '\(\(\(.*\.\.\.' \(too many nested"),
        ("-" * 2000 + "q", "nested too deeply"),
        ("+".join(["q"] * 20_000), r"'q\+q\+q.*\.\.\.' is nested too deeply"),
    ],
)
def test_text_errors_name_the_problem(text: str, message: str) -> None:
    packer = TablePacker()
    packer.add(ETA)
    builder = ProgramBuilder(packer)
    compiler = TextCompiler(builder, {v: k for k, v in enumerate(VARIABLES)}, {"eta": 0})
    with pytest.raises(ExpressionError, match=f"where: .*{message}"):
        compiler.compile(text, "where")
    # The builder is left clean: the next expression compiles.
    assert compiler.compile("q", "where") == builder.n_expressions - 1


def test_finite_constant_parts_compile_to_their_value() -> None:
    # the check of constant parts evaluates them but does not change what is compiled
    builder = ProgramBuilder()
    compiler = TextCompiler(builder, {"x": 0}, {})
    text = "x * 2**10 - cosd(180) + 1e300 * x"
    expression = compiler.compile(text, "where")
    program = builder.pack()
    sf, si = make_evaluator_scratch(builder.max_depth)
    value, _ = evaluate_expression(
        program.ints, program.floats, expression, np.array([0.5]), sf, si
    )
    # the same operations in the same order in float64: equal to rounding
    assert value == pytest.approx(0.5 * 1024 + 1 + 1e300 * 0.5, rel=1e-15)
    assert value == pytest.approx(evaluate_numpy(text, {"x": np.array([0.5])}, {})[0], rel=1e-15)


def test_too_deep_a_text_expression_is_refused() -> None:
    builder = ProgramBuilder()
    compiler = TextCompiler(builder, {"x": 0}, {})
    deep = "x" + "".join(f" + (x * {k}" for k in range(40)) + ")" * 40
    with pytest.raises(ExpressionError, match="nested too deeply"):
        compiler.compile(deep, "where")
