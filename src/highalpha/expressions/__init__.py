"""The one expression language: op-codes, front ends, programs and the compiled evaluator.

- :mod:`~highalpha.expressions.opcodes`: the operations and their semantics.
- :mod:`~highalpha.expressions.program`: :class:`Program` (expressions and the tables they look
  up, in two flat arrays) and :class:`ProgramBuilder`, through which every front end emits code.
- :mod:`~highalpha.expressions.text`: the text front end (build-up expressions, Python syntax)
  and its numpy twin :func:`evaluate_numpy`.
- :mod:`~highalpha.expressions.kernel`: the compiled evaluator, a stack machine for one point
  (:func:`run_stack`, :func:`evaluate_expression`) and block code for many (:func:`run_code`,
  :func:`run_block`); :mod:`~highalpha.expressions.block` compiles the block code.

The DAVE-ML reader lowers MathML into the same programs (:mod:`highalpha.daveml.compiled`).
"""

from highalpha.expressions.block import BlockCode, BlockLayout, compile_block
from highalpha.expressions.kernel import (
    evaluate,
    evaluate_expression,
    make_evaluator_scratch,
    program_scratch,
    run_block,
    run_code,
    run_stack,
)
from highalpha.expressions.program import PROGRAM_HEADER_END, Program, ProgramBuilder
from highalpha.expressions.text import (
    FUNCTION_NAMES,
    MAX_STACK,
    ExpressionError,
    TextCompiler,
    evaluate_numpy,
    names_in,
)

__all__ = [
    "FUNCTION_NAMES",
    "MAX_STACK",
    "PROGRAM_HEADER_END",
    "BlockCode",
    "BlockLayout",
    "ExpressionError",
    "Program",
    "ProgramBuilder",
    "TextCompiler",
    "compile_block",
    "evaluate",
    "evaluate_expression",
    "evaluate_numpy",
    "make_evaluator_scratch",
    "names_in",
    "program_scratch",
    "run_block",
    "run_code",
    "run_stack",
]
