"""Constant arithmetic in DAVE-ML attribute values, evaluated safely (never with ``eval``)."""

from __future__ import annotations

import ast
import math
import operator
import re
from collections.abc import Callable

__all__ = ["constant_expression"]

_BINARY: dict[type, Callable[[float, float], float]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_NAMES = {"pi": math.pi, "e": math.e}


def constant_expression(text: str) -> float | None:
    """Value of a short constant arithmetic expression, or None if it is not one.

    Accepts numbers, ``+ - * / ^`` (and ``**``), parentheses, ``pi`` or ``π`` and ``e``, with
    implicit multiplication (``(2/5)π``, ``2pi``). Parsed with :mod:`ast` and evaluated by walking
    the tree, never with ``eval``; at most 100 characters and exponents of at most 100.
    """
    if len(text) > 100:
        return None
    expression = text.replace("π", " pi ").replace("^", "**")
    # Implicit multiplication: "2 pi", ")(" , ") pi", "2(".
    expression = re.sub(r"(?<=[\d.)])\s*(?=(pi\b|e\b|\())", "*", expression)
    expression = re.sub(r"(?<=\bpi)\s*(?=[\d(])", "*", expression)
    try:
        tree = ast.parse(expression.strip(), mode="eval")
    except SyntaxError:
        return None

    def walk(node: ast.AST) -> float:
        if isinstance(node, ast.Expression):
            return walk(node.body)
        if isinstance(node, ast.Constant) and type(node.value) in (int, float):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id in _NAMES:
            return _NAMES[node.id]
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
            value = walk(node.operand)
            return -value if isinstance(node.op, ast.USub) else value
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            left, right = walk(node.left), walk(node.right)
            if isinstance(node.op, ast.Pow) and abs(right) > 100:
                raise ValueError("exponent too large")
            return _BINARY[type(node.op)](left, right)
        raise ValueError("not constant arithmetic")

    try:
        value = walk(tree)
    except (ValueError, ZeroDivisionError, OverflowError):
        return None
    return value if math.isfinite(value) else None
