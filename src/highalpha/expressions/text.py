"""The text front end: readable expressions (Python syntax) compiled into a program.

A build-up file writes table arguments and multipliers as expressions, e.g. ``beta*sgn(da)``,
``abs(da)``, ``(1 - dlef/25) * q_osc_hat`` or ``CZ * (xcg_ref - xcg)``. They are parsed with
Python's :mod:`ast`; only the nodes listed here are accepted, so a database file cannot run
code. Numbers, names, ``+ - * / **``, unary minus and plus, and the functions ``abs``, ``sgn``
(sgn(0) = +1, as Fortran SIGN), ``min``, ``max``, ``sqrt``, ``sin``/``cos``/``tan`` (radians),
``asin``/``acos``/``atan`` (radians; NaN outside the domain), ``atan2(y, x)``, ``exp``, ``ln``,
``log10``, ``floor``, ``ceil``, ``sind``/``cosd`` (degrees), ``clip(x, lo, hi)``, and any table
of the program called with its arguments, e.g. ``eta_dh(dh)``. Semantics as
:mod:`highalpha.expressions.opcodes`.

:func:`evaluate_numpy` evaluates the same language with numpy arrays, for analysis code.
"""

from __future__ import annotations

import ast
from collections.abc import Callable, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from highalpha.expressions.opcodes import (
    ABS,
    ACOS,
    ADD,
    ASIN,
    ATAN,
    ATAN2,
    CEIL,
    CLIP,
    COS,
    COSD,
    DIVIDE,
    EXP,
    FLOOR,
    LN,
    LOG10,
    MAX,
    MIN,
    MULTIPLY,
    NEGATE,
    POWER,
    SGN,
    SIN,
    SIND,
    SQRT,
    SUBTRACT,
    TAN,
)
from highalpha.expressions.program import ProgramBuilder

__all__ = [
    "FUNCTION_NAMES",
    "MAX_STACK",
    "ExpressionError",
    "TextCompiler",
    "evaluate_numpy",
    "names_in",
]

_UNARY = {"abs": ABS, "sgn": SGN, "sqrt": SQRT, "sin": SIN, "cos": COS, "tan": TAN}
_UNARY |= {"asin": ASIN, "acos": ACOS, "atan": ATAN, "exp": EXP, "ln": LN, "log10": LOG10}
_UNARY |= {"floor": FLOOR, "ceil": CEIL, "sind": SIND, "cosd": COSD}
_BINARY_FUNCTIONS = {"min": MIN, "max": MAX, "atan2": ATAN2}
#: Every function name of the language (a variable or table may not take one).
FUNCTION_NAMES = frozenset(_UNARY) | frozenset(_BINARY_FUNCTIONS) | {"clip"}
_OPERATORS = {ast.Add: ADD, ast.Sub: SUBTRACT, ast.Mult: MULTIPLY, ast.Div: DIVIDE, ast.Pow: POWER}

#: Deepest stack a text expression may need.
MAX_STACK = 32


class ExpressionError(ValueError):
    """An expression cannot be compiled; the message names it and the problem."""


#: Characters of an expression an error message quotes (the rest is elided).
SHOWN_CHARS = 60


def _shown(text: str) -> str:
    """The expression as an error message quotes it: at most :data:`SHOWN_CHARS` characters."""
    return text if len(text) <= SHOWN_CHARS else f"{text[: SHOWN_CHARS - 3]}..."


def _parse(source: str | float | int, where: str) -> tuple[str, ast.Expression]:
    text = str(source).strip()
    try:
        return text, ast.parse(text, mode="eval")
    except SyntaxError as error:
        raise ExpressionError(f"{where}: cannot parse {_shown(text)!r} ({error.msg})") from None
    except (RecursionError, MemoryError):
        raise ExpressionError(f"{where}: {_shown(text)!r} is nested too deeply") from None


def _constant(node: ast.AST, text: str, where: str) -> float | None:
    """The value of a subtree made of numbers only (None if it reads a name or a table).

    A constant part that is not a finite number (``9**9**9**9``, ``1/0``, ``sqrt(-1)``) is
    refused: it would make every value of the expression infinite or NaN.
    """
    if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
        return float(node.value)
    parts: list[ast.AST]
    if isinstance(node, ast.UnaryOp):
        parts = [node.operand]
    elif isinstance(node, ast.BinOp):
        parts = [node.left, node.right]
    elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        parts = list(node.args)
    else:
        return None
    values = [_constant(part, text, where) for part in parts]
    if any(v is None for v in values) or (
        isinstance(node, ast.Call) and node.func.id not in _NUMPY_FUNCTIONS  # a table
    ):
        return None
    with np.errstate(all="ignore"):
        if isinstance(node, ast.UnaryOp):
            value = -values[0] if isinstance(node.op, ast.USub) else values[0]
        elif isinstance(node, ast.BinOp):
            value = float(_NUMPY_OPERATORS[type(node.op)](np.float64(values[0]), values[1]))
        else:
            value = float(_NUMPY_FUNCTIONS[node.func.id](*map(np.float64, values)))
    if not np.isfinite(value):
        part = _shown(ast.unparse(node))
        raise ExpressionError(
            f"{where}: {part!r} in {_shown(text)!r} is not a finite number ({value})"
        )
    return value


def names_in(source: str | float | int, where: str = "expression") -> set[str]:
    """Variable names an expression reads (functions and tables called in it are not).

    ``where`` names the expression in the error if it cannot be parsed.
    """
    _, tree = _parse(source, where)
    called = {
        n.func.id
        for n in ast.walk(tree)
        if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)
    }
    return {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)} - called


class TextCompiler:
    """Compiles text expressions against variable names and callable tables.

    Parameters
    ----------
    builder
        The program the expressions go into (its table packer holds the tables).
    variables
        Variable name -> slot in the value vector (may be replaced between compilations).
    tables
        Table name -> table index in ``builder.tables``, for tables callable in expressions.
    """

    def __init__(
        self, builder: ProgramBuilder, variables: Mapping[str, int], tables: Mapping[str, int]
    ) -> None:
        self.builder = builder
        self.variables = dict(variables)
        self.tables = dict(tables)
        self._index: dict[str, int] = {}
        self.sources: list[str] = []

    def compile(self, source: str | float | int, where: str) -> int:
        """Compile one expression; returns its index (identical texts share one index)."""
        text, tree = _parse(source, where)
        shown = _shown(text)  # messages quote a long expression's start only
        try:
            key = ast.dump(tree)
        except RecursionError:
            raise ExpressionError(f"{where}: {shown!r} is nested too deeply") from None
        if key in self._index:
            return self._index[key]
        self.builder.begin()
        try:
            depth = self._emit(tree.body, shown, where, 0)
            if depth > MAX_STACK:
                raise ExpressionError(f"{where}: {shown!r} is nested too deeply")
            _constant(tree.body, text, where)
        except RecursionError:
            self.builder.abort()
            raise ExpressionError(f"{where}: {shown!r} is nested too deeply") from None
        except ExpressionError:
            self.builder.abort()
            raise
        index = self.builder.end()
        self._index[key] = index
        self.sources.append(text)
        return index

    def _emit(self, node: ast.AST, text: str, where: str, depth: int) -> int:
        """Emit ``node`` above ``depth`` values; returns the peak depth."""
        builder = self.builder
        if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
            builder.constant(float(node.value))
            return depth + 1
        if isinstance(node, ast.Name):
            if node.id not in self.variables:
                known = ", ".join(sorted(self.variables))
                raise ExpressionError(
                    f"{where}: unknown name {node.id!r} in {text!r} (known: {known})"
                )
            builder.variable(self.variables[node.id])
            return depth + 1
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
            peak = self._emit(node.operand, text, where, depth)
            if isinstance(node.op, ast.USub):
                builder.operation(NEGATE)
            return peak
        if isinstance(node, ast.BinOp) and type(node.op) in _OPERATORS:
            peak = self._emit(node.left, text, where, depth)
            peak = max(peak, self._emit(node.right, text, where, depth + 1))
            builder.operation(_OPERATORS[type(node.op)])
            return peak
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
            return self._emit_call(node, text, where, depth)
        raise ExpressionError(
            f"{where}: {_shown(ast.unparse(node))!r} in {text!r} is not allowed (use numbers, "
            f"names, + - * / **, and the functions abs sgn min max sqrt sin cos tan sind cosd clip "
            f"or a table)"
        )

    def _emit_call(self, node: ast.Call, text: str, where: str, depth: int) -> int:
        name = node.func.id  # type: ignore[attr-defined]
        args = node.args
        if name in _UNARY or name in _BINARY_FUNCTIONS or name == "clip":
            wanted = 1 if name in _UNARY else (2 if name in _BINARY_FUNCTIONS else 3)
            if len(args) != wanted:
                raise ExpressionError(f"{where}: {name}() takes {wanted} argument(s) in {text!r}")
        elif name in self.tables:
            n_args = self.builder.tables.ndim(self.tables[name])
            if len(args) != n_args:
                raise ExpressionError(
                    f"{where}: table {name!r} takes {n_args} argument(s), got {len(args)} in "
                    f"{text!r}"
                )
        else:
            raise ExpressionError(f"{where}: unknown function or table {name!r} in {text!r}")
        peak = depth
        for position, arg in enumerate(args):
            peak = max(peak, self._emit(arg, text, where, depth + position))
        if name in _UNARY:
            self.builder.operation(_UNARY[name])
        elif name in _BINARY_FUNCTIONS:
            self.builder.operation(_BINARY_FUNCTIONS[name])
        elif name == "clip":
            self.builder.operation(CLIP)
        else:
            self.builder.lookup(self.tables[name])
        return peak


def _sgn(x: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.where(np.isnan(x), np.nan, np.where(x >= 0, 1.0, -1.0))


_NUMPY_FUNCTIONS: dict[str, Callable[..., NDArray[np.float64]]] = {
    "abs": np.abs,
    "sgn": _sgn,
    "min": np.minimum,
    "max": np.maximum,
    "sqrt": np.sqrt,
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "asin": np.arcsin,
    "acos": np.arccos,
    "atan": np.arctan,
    "atan2": np.arctan2,
    "exp": np.exp,
    "ln": np.log,
    "log10": np.log10,
    "floor": np.floor,
    "ceil": np.ceil,
    "sind": lambda x: np.sin(np.deg2rad(x)),
    "cosd": lambda x: np.cos(np.deg2rad(x)),
    "clip": lambda x, low, high: np.minimum(np.maximum(x, low), high),
}
_NUMPY_OPERATORS = {
    ast.Add: np.add,
    ast.Sub: np.subtract,
    ast.Mult: np.multiply,
    ast.Div: np.divide,
    ast.Pow: np.power,
}


def evaluate_numpy(
    source: str | float,
    variables: Mapping[str, ArrayLike],
    tables: Mapping[str, Callable[..., ArrayLike]],
) -> NDArray[np.float64]:
    """Evaluate an expression with numpy arrays (for analysis code, not the hot path).

    Accepts exactly the language :class:`TextCompiler` does; ``tables`` maps table names to
    callables (e.g. :class:`~highalpha.tables.Table`).
    """
    _, tree = _parse(source, "expression")

    def walk(node: ast.AST) -> NDArray[np.float64] | float:
        if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
            return float(node.value)
        if isinstance(node, ast.Name):
            if node.id not in variables:
                raise ExpressionError(f"unknown name {node.id!r} in {source!r}")
            return np.asarray(variables[node.id], dtype=float)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
            value = walk(node.operand)
            return -value if isinstance(node.op, ast.USub) else value
        if isinstance(node, ast.BinOp) and type(node.op) in _NUMPY_OPERATORS:
            return _NUMPY_OPERATORS[type(node.op)](walk(node.left), walk(node.right))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
            args = [walk(a) for a in node.args]
            if node.func.id in _NUMPY_FUNCTIONS:
                return _NUMPY_FUNCTIONS[node.func.id](*args)
            if node.func.id in tables:
                return np.asarray(tables[node.func.id](*args), dtype=float)
        raise ExpressionError(f"{ast.unparse(node)!r} in {source!r} is not allowed")

    return np.asarray(walk(tree.body), dtype=float)
