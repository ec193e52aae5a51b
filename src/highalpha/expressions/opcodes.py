"""Operation codes of the one expression language, with their stack effects and semantics.

A compiled expression is a sequence of (operation, operand) pairs run on a value stack. The
codes are grouped so that the evaluator dispatches on ranges, and ordered within the groups by
how often the models use them. Semantics (of :mod:`highalpha.expressions.kernel`; the DAVE-ML and
build-up reference evaluators in numpy agree with them):

- arithmetic is IEEE float64; ``x / 0`` gives +-inf or NaN;
- ``MIN``, ``MAX`` (and ``CLIP``) give NaN if an argument is NaN (as ``numpy.minimum``);
- ``SGN``: +1 for ``x >= 0`` (so sgn(0) = +1, as Fortran SIGN), -1 below, NaN for NaN;
- truth is "non-zero and not NaN"; comparisons, logic and ``TRUTH`` give 1.0 or 0.0; a
  comparison of ``n`` arguments (operand ``n``) is the chain ``a0 op a1 and a1 op a2 ...``;
- ``QUOTIENT`` truncates ``a / b`` toward zero, ``REM`` is ``fmod``;
- ``ROOT`` (x, n): the real root ``sign(x) |x|^(1/n)`` for an odd integer degree, ``sqrt`` for 2,
  ``x^(1/n)`` otherwise;
- ``LOOKUP`` (operand: a table of the program's table set) pops one coordinate per axis and
  pushes the interpolated value (:mod:`highalpha.tables.lookup`);
- ``SNAP_*`` (operand: a breakpoint set) move the top of the stack onto a breakpoint;
- ``JUMP_IF_FALSE`` pops a truth value and jumps (operand: the target) if false; ``JUMP``
  jumps. Targets are instruction indices of the program; a conditional is compiled as
  ``cond; JUMP_IF_FALSE next; value; JUMP end; next: ...``.
"""

from __future__ import annotations

__all__ = [
    "ARITY",
    "BINARY",
    "NAMES",
    "UNARY",
]

PUSH_VARIABLE, PUSH_CONSTANT = 0, 1  # operand: variable slot, constant index
ADD, MULTIPLY, SUBTRACT, DIVIDE = 2, 3, 4, 5
NEGATE = 6
LOOKUP = 7  # operand: table
JUMP_IF_FALSE, JUMP = 8, 9  # operand: target instruction
LT, GT, LEQ, GEQ, EQ, NEQ = 10, 11, 12, 13, 14, 15  # operand: number of arguments
# One argument.
ABS, SGN, SQRT, SIN, COS, TAN, SIND, COSD = 16, 17, 18, 19, 20, 21, 22, 23
ASIN, ACOS, ATAN, EXP, LN, LOG10, FLOOR, CEIL = 24, 25, 26, 27, 28, 29, 30, 31
NOT, TRUTH, SEC, CSC, COT, SINH, COSH, TANH = 32, 33, 34, 35, 36, 37, 38, 39
ASINH, ACOSH, ATANH = 40, 41, 42
# Two arguments.
POWER, MIN, MAX, ATAN2, ROOT, LOG_BASE, QUOTIENT, REM = 43, 44, 45, 46, 47, 48, 49, 50
AND, OR, XOR = 51, 52, 53
# Three arguments.
CLIP = 54  # clip(x, low, high)
# Snapping onto a breakpoint set (operand: the set).
SNAP_FLOOR, SNAP_CEILING, SNAP_DISCRETE = 55, 56, 57

FIRST_UNARY, LAST_UNARY = ABS, ATANH
FIRST_BINARY, LAST_BINARY = POWER, XOR
FIRST_COMPARISON, LAST_COMPARISON = LT, NEQ

#: Names of the codes (for messages and listings).
NAMES = {
    PUSH_VARIABLE: "push_variable",
    PUSH_CONSTANT: "push_constant",
    ADD: "add",
    MULTIPLY: "multiply",
    SUBTRACT: "subtract",
    DIVIDE: "divide",
    NEGATE: "negate",
    LOOKUP: "lookup",
    JUMP_IF_FALSE: "jump_if_false",
    JUMP: "jump",
    LT: "lt",
    GT: "gt",
    LEQ: "leq",
    GEQ: "geq",
    EQ: "eq",
    NEQ: "neq",
    ABS: "abs",
    SGN: "sgn",
    SQRT: "sqrt",
    SIN: "sin",
    COS: "cos",
    TAN: "tan",
    SIND: "sind",
    COSD: "cosd",
    ASIN: "asin",
    ACOS: "acos",
    ATAN: "atan",
    EXP: "exp",
    LN: "ln",
    LOG10: "log10",
    FLOOR: "floor",
    CEIL: "ceil",
    NOT: "not",
    TRUTH: "truth",
    SEC: "sec",
    CSC: "csc",
    COT: "cot",
    SINH: "sinh",
    COSH: "cosh",
    TANH: "tanh",
    ASINH: "asinh",
    ACOSH: "acosh",
    ATANH: "atanh",
    POWER: "power",
    MIN: "min",
    MAX: "max",
    ATAN2: "atan2",
    ROOT: "root",
    LOG_BASE: "log_base",
    QUOTIENT: "quotient",
    REM: "rem",
    AND: "and",
    OR: "or",
    XOR: "xor",
    CLIP: "clip",
    SNAP_FLOOR: "snap_floor",
    SNAP_CEILING: "snap_ceiling",
    SNAP_DISCRETE: "snap_discrete",
}
#: One-argument operations.
UNARY = frozenset({NEGATE, SNAP_FLOOR, SNAP_CEILING, SNAP_DISCRETE}) | frozenset(
    range(FIRST_UNARY, LAST_UNARY + 1)
)
#: Two-argument operations (comparisons take their operand's count instead).
BINARY = frozenset({ADD, MULTIPLY, SUBTRACT, DIVIDE}) | frozenset(
    range(FIRST_BINARY, LAST_BINARY + 1)
)
#: Values each operation pops (LOOKUP: the table's axes; comparisons: the operand).
ARITY = (
    {op: 1 for op in UNARY}
    | {op: 2 for op in BINARY}
    | {PUSH_VARIABLE: 0, PUSH_CONSTANT: 0, CLIP: 3, JUMP: 0, JUMP_IF_FALSE: 1}
)
