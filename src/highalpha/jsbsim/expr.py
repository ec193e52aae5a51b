"""A small expression tree for converted JSBSim functions, written out in the build-up language.

JSBSim functions become :class:`Expr` trees that keep JSBSim's order of operations (a product
``<product>a b c</product>`` is ``(a*b)*c``, as JSBSim multiplies left to right from 1.0), so
the build-up expression written by :meth:`Expr.text` rounds the same way. Products are kept flat
so that the importer can take the dynamic pressure and reference area out of a force function.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

__all__ = ["Expr", "call", "name", "number", "product", "sum_of"]

# Precedence of each operation when written out (higher binds tighter).
_PRECEDENCE = {"+": 1, "-": 1, "*": 2, "/": 2, "neg": 3, "**": 4, "call": 5, "name": 5, "num": 5}


@dataclass(frozen=True)
class Expr:
    """One node: ``op`` is ``num``, ``name``, ``call``, ``+``, ``-``, ``*``, ``/``, ``**``, ``neg``.

    ``value`` is the number (``num``), the name (``name``) or the function or table called
    (``call``); ``args`` are the operands in order.
    """

    op: str
    args: tuple[Expr, ...] = ()
    value: float | str | None = None

    @property
    def precedence(self) -> int:
        if self.op == "num" and isinstance(self.value, float) and self.value < 0:
            return _PRECEDENCE["neg"]
        return _PRECEDENCE[self.op]

    def factors(self) -> tuple[Expr, ...]:
        """The factors of a product (the expression itself if it is not one)."""
        return self.args if self.op == "*" else (self,)

    def names(self) -> set[str]:
        """Every name the expression reads (called functions and tables excluded)."""
        found = {str(self.value)} if self.op == "name" else set()
        for arg in self.args:
            found |= arg.names()
        return found

    def calls(self) -> set[str]:
        """Every function or table called."""
        found = {str(self.value)} if self.op == "call" else set()
        for arg in self.args:
            found |= arg.calls()
        return found

    def text(self) -> str:
        """The expression in the build-up language (parentheses only where needed)."""
        if self.op == "num":
            return repr(float(self.value))  # type: ignore[arg-type]
        if self.op == "name":
            return str(self.value)
        if self.op == "call":
            return f"{self.value}({', '.join(a.text() for a in self.args)})"
        if self.op == "neg":
            inner = self.args[0]
            if inner.op in ("*", "/") and inner.args[0].precedence > _PRECEDENCE["neg"]:
                return "-" + inner.text()  # -(a*b) and (-a)*b are the same number
            return "-" + _wrap(inner, _PRECEDENCE["neg"])
        if self.op == "**":
            base, exponent = self.args
            return f"{_wrap(base, 5)}**{_wrap(exponent, 5)}"
        level = _PRECEDENCE[self.op]
        first, *rest = self.args
        # Left-associative: the first operand may be at the same level, the others must bind
        # tighter for - and / (a - (b + c) keeps its parentheses).
        right_level = level if self.op in ("+", "*") else level + 1
        parts = [_wrap(first, level)] + [_wrap(a, right_level) for a in rest]
        joiner = {"+": " + ", "-": " - ", "*": "*", "/": "/"}[self.op]
        return joiner.join(parts)


def _wrap(expr: Expr, level: int) -> str:
    text = expr.text()
    return f"({text})" if expr.precedence < level else text


def number(value: float) -> Expr:
    """A constant."""
    return Expr("num", value=float(value))


def name(identifier: str) -> Expr:
    """A name of the build-up (input, reference constant, derived variable or total)."""
    return Expr("name", value=identifier)


def call(function: str, *args: Expr) -> Expr:
    """A function (``abs``, ``sgn``, ``min``, ...) or a table called with arguments."""
    return Expr("call", tuple(args), function)


def product(factors: Iterable[Expr]) -> Expr:
    """The product of ``factors`` in order, nested products flattened, 1.0 factors dropped."""
    flat: list[Expr] = []
    for factor in factors:
        for item in factor.factors():
            if not (item.op == "num" and item.value == 1.0):
                flat.append(item)
    if not flat:
        return number(1.0)
    return flat[0] if len(flat) == 1 else Expr("*", tuple(flat))


def sum_of(terms: Iterable[Expr]) -> Expr:
    """The sum of ``terms`` in order (0.0 for none)."""
    items = list(terms)
    if not items:
        return number(0.0)
    return items[0] if len(items) == 1 else Expr("+", tuple(items))
