"""JSBSim functions (``FGFunction``) converted to build-up expressions, tables and inputs.

Supported elements and what they become (JSBSim's ``src/math/FGFunction.cpp`` semantics):

============================  ===================================================================
``property``/``p``            the input, reference constant or variable it maps to (a leading
                              ``-`` negates it, as in JSBSim)
``value``/``v``, ``pi``       a number
``table``/``t``               a highalpha table (1-D to N-D, ``lookup="row|column|table"``,
                              ``axisN``), called with the independent variables
``product``, ``sum``,         ``*``, ``+``, ``-`` over the arguments in order (one argument: the
``difference``                argument itself, as JSBSim)
``quotient``, ``pow``         ``/``, ``**``
``min``, ``max``, ``avg``     nested ``min``/``max``; the sum over the count
``abs``, ``sin``, ``cos``,    the same functions (radians); ``sign`` is ``sgn`` (0 counts as
``tan``, ``sqrt``, ``sign``   positive in both)
``toradians``, ``todegrees``  times pi / 180, times 180 / pi
``interpolate1d``             a 1-D table when its breakpoints and values are constants
============================  ===================================================================

Refused, each with a one-line error naming the element, file and line (the build-up language
has no equivalent): ``ifthen``, ``switch``, the comparisons ``lt le gt ge eq nq``, ``and or not``,
``asin acos atan atan2``, ``exp ln log2 log10``, ``floor ceil integer fraction mod fmod
roundmultiple``, ``random urandom``, the ``rotation_*`` frame functions, ``interpolate1d`` with
non-constant breakpoints, ``internal`` tables, template functions (``apply=``) and ``#``
placeholders. Differences at singular points: JSBSim's ``quotient`` returns HUGE_VAL for a zero
divisor and ``sqrt`` of a negative number -HUGE_VAL, where the build-up gives inf/NaN.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from highalpha.jsbsim.expr import Expr, call, name, number, product
from highalpha.jsbsim.properties import (
    Alias,
    InputSpec,
    Term,
    identifier,
    property_path,
    resolve_property,
)
from highalpha.jsbsim.tables import JSBSimTableError, read_table_data
from highalpha.jsbsim.xmltree import XmlNode
from highalpha.tables import Breakpoints, Table

__all__ = ["REFUSED", "Context", "InputUse", "JSBSimImportError", "short_name"]


class JSBSimImportError(ValueError):
    """An aircraft file uses something the importer cannot convert (names element, file, line)."""


_NO_CONDITIONALS = "the build-up expression language has no conditionals or comparisons"
#: Elements refused, with the reason given in the error.
REFUSED: dict[str, str] = {
    **dict.fromkeys(("ifthen", "switch"), _NO_CONDITIONALS),
    **dict.fromkeys(("lt", "le", "gt", "ge", "eq", "nq"), _NO_CONDITIONALS),
    **dict.fromkeys(("and", "or", "not"), "the build-up expression language has no logic"),
    **dict.fromkeys(
        ("integer", "fraction", "mod", "fmod", "roundmultiple"),
        "the build-up expression language has no truncation or remainder",
    ),
    **dict.fromkeys(("random", "urandom"), "a random value is not a function of the flight state"),
    **dict.fromkeys(
        (
            "rotation_alpha_local",
            "rotation_beta_local",
            "rotation_gamma_local",
            "rotation_bf_to_wf",
            "rotation_wf_to_bf",
        ),
        "the build-up expression language has no frame rotations",
    ),
}
_VARIADIC = {"product", "sum", "difference", "min", "max", "avg"}
_UNARY = {"abs": "abs", "sin": "sin", "cos": "cos", "tan": "tan", "sqrt": "sqrt", "sign": "sgn"}
_UNARY |= {"asin": "asin", "acos": "acos", "atan": "atan", "exp": "exp", "ln": "ln"}
_UNARY |= {"log10": "log10", "floor": "floor", "ceil": "ceil"}
#: Two-argument elements: quotient, pow and JSBSim's atan2(y, x) (FGFunction: the first
#: operand is y).
_BINARY = ("quotient", "pow", "atan2")
_SKIPPED = {"description", "documentation", "limitation"}
_LOOKUP_AXES = {"": 0, "row": 0, "column": 1, "table": 2}


def short_name(function_name: str) -> str:
    """The last part of a function's property name (``aero/coefficient/CLalpha`` -> ``CLalpha``)."""
    return function_name.rstrip("/").rsplit("/", 1)[-1] or function_name


@dataclass
class InputUse:
    """A build-up input with the JSBSim aliases that carry it and the range its tables cover."""

    spec: InputSpec
    aliases: dict[str, Alias] = field(default_factory=dict)
    low: float = math.inf
    high: float = -math.inf

    def cover(self, low: float, high: float) -> None:
        """Widen the covered range to include ``low..high``."""
        self.low = min(self.low, low)
        self.high = max(self.high, high)


class Context:
    """The state of one import: inputs, variables, tables and breakpoint sets found so far.

    Parameters
    ----------
    aircraft
        Aircraft name (for provenance).
    references
        JSBSim metrics property -> (build-up reference name, value, unit).
    functions
        Function property name -> its ``<function>`` element (the aerodynamics' own functions;
        a property naming one reads the function's value).
    declared
        Property -> default value declared by ``<property value=...>``.
    """

    def __init__(
        self,
        aircraft: str,
        references: dict[str, tuple[str, float, str]],
        functions: dict[str, XmlNode],
        declared: dict[str, float],
    ) -> None:
        self.aircraft = aircraft
        self.references = references
        self.functions = functions
        self.declared = declared
        self.inputs: dict[str, InputUse] = {}
        self.variables: dict[str, Expr] = {}
        self.tables: dict[str, Table] = {}
        self.used_references: set[str] = set()
        self.special: dict[str, Callable[[XmlNode, str], Term]] = {}
        self._sets: dict[tuple[str, str, bytes], Breakpoints] = {}
        self._function_variables: dict[str, str] = {}
        self._converting: list[str] = []
        self._values: dict[int, Expr] = {}

    # -- names -------------------------------------------------------------------------------
    def taken(self, candidate: str) -> bool:
        """Whether ``candidate`` already names an input, reference or variable."""
        references = {ref for ref, _, _ in self.references.values()}
        return candidate in self.inputs or candidate in self.variables or candidate in references

    def unique(self, base: str, taken: Callable[[str], bool]) -> str:
        """``base`` or ``base_2``, ``base_3``, ... whichever is free."""
        candidate, k = base, 1
        while taken(candidate):
            k += 1
            candidate = f"{base}_{k}"
        return candidate

    def define(self, variable: str, expression: Expr, where: XmlNode) -> None:
        """Add a derived variable (the same name twice must mean the same expression)."""
        known = self.variables.get(variable)
        if known is not None and known != expression:
            raise JSBSimImportError(
                f"{where.where}: variable {variable!r} would mean both {known.text()!r} and "
                f"{expression.text()!r}"
            )
        if variable in self.inputs:
            raise JSBSimImportError(f"{where.where}: {variable!r} is both an input and a variable")
        self.variables.setdefault(variable, expression)

    # -- properties --------------------------------------------------------------------------
    def term(self, text: str, node: XmlNode, owner: str) -> Term:
        """The build-up reading of the property ``text`` written at ``node``."""
        if "#" in text:
            raise JSBSimImportError(
                f"{node.where}: <{node.tag}> {text.strip()!r} uses a '#' placeholder, which only "
                f"engine and tank templates fill (function {owner})"
            )
        if node.get("apply"):
            raise JSBSimImportError(
                f"{node.where}: <{node.tag} apply={node.get('apply')!r}>: template functions "
                f"are not supported (function {owner})"
            )
        path, negated = property_path(text)
        if not path:
            raise JSBSimImportError(f"{node.where}: <{node.tag}> names no property")
        term = self._resolve(path, node, owner)
        for spec, alias in term.inputs:
            self._register(spec, alias, node)
        for variable, expression in term.variables:
            self.define(variable, expression, node)
        if not negated:
            return term
        return Term(
            value=Expr("neg", (term.value,)),
            argument=Expr("neg", (term.argument,)),
            scale=term.scale,
            variable=f"neg_{term.variable}",
            unit=term.unit,
            inputs=term.inputs,
        )

    def _resolve(self, path: str, node: XmlNode, owner: str) -> Term:
        if path in self.references:
            reference, _, unit = self.references[path]
            self.used_references.add(reference)
            return Term(name(reference), name(reference), 1.0, reference, unit)
        if path in self.special:
            return self.special[path](node, owner)
        if path in self.functions:
            variable = self.function_variable(path)
            return Term(name(variable), name(variable), 1.0, variable, "")
        term = resolve_property(path)
        if path in self.declared:
            # A property the aircraft declares with a value: an input with that default.
            (spec, alias), *_ = term.inputs
            spec = InputSpec(
                spec.name,
                spec.unit,
                f"JSBSim property {path} (declared with value {self.declared[path]:g})",
                self.declared[path],
                "set",
                spec.nominal,
                path,
            )
            term = Term(
                term.value,
                term.argument,
                term.scale,
                term.variable,
                term.unit,
                ((spec, alias),),
                term.variables,
            )
        return term

    def _register(self, spec: InputSpec, alias: Alias | None, node: XmlNode) -> None:
        use = self.inputs.get(spec.name)
        if use is None:
            if spec.name in self.variables:
                raise JSBSimImportError(
                    f"{node.where}: input {spec.name!r} has the name of a variable"
                )
            use = self.inputs[spec.name] = InputUse(spec)
        elif use.spec.readback != spec.readback:
            raise JSBSimImportError(
                f"{node.where}: JSBSim properties {use.spec.readback} and {spec.readback} would "
                f"both be the input {spec.name!r}"
            )
        if alias is not None:
            use.aliases.setdefault(alias.property, alias)

    def function_variable(self, path: str) -> str:
        """The derived variable holding the value of the aircraft's function ``path``."""
        if path in self._function_variables:
            return self._function_variables[path]
        node = self.functions[path]
        if path in self._converting:
            cycle = " -> ".join([*self._converting, path])
            raise JSBSimImportError(f"{node.where}: functions depend on themselves: {cycle}")
        self._converting.append(path)
        try:
            expression = self.function(node)
        finally:
            self._converting.pop()
        variable = self.unique(identifier(short_name(path)), self.taken)
        self.define(variable, expression, node)
        self._function_variables[path] = variable
        return variable

    # -- functions ---------------------------------------------------------------------------
    def function(self, node: XmlNode) -> Expr:
        """The value of a ``<function>`` element (its one operation), converted once."""
        if id(node) in self._values:
            return self._values[id(node)]
        owner = node.get("name") or f"<function> at {node.where}"
        operations = [c for c in node.children if c.tag not in _SKIPPED]
        if len(operations) != 1:
            raise JSBSimImportError(
                f"{node.where}: <function {owner}> must hold exactly one operation, "
                f"found {len(operations)}"
            )
        value = self._values[id(node)] = self.expression(operations[0], owner)
        return value

    def expression(self, node: XmlNode, owner: str) -> Expr:
        """One FGFunction element as an expression."""
        tag = node.tag
        if tag in ("property", "p"):
            return self.term(node.data, node, owner).value
        if tag in ("value", "v"):
            try:
                return number(float(node.data))
            except ValueError:
                raise JSBSimImportError(
                    f"{node.where}: <{tag}> {node.data!r} is not a number (function {owner})"
                ) from None
        if tag == "pi":
            return number(math.pi)
        if tag in ("table", "t"):
            return self.table(node, owner)
        if tag in REFUSED:
            raise JSBSimImportError(
                f"{node.where}: <{tag}> is not supported: {REFUSED[tag]} (function {owner})"
            )
        if tag == "interpolate1d":
            return self._interpolate1d(node, owner)
        if (
            tag not in _VARIADIC
            and tag not in _UNARY
            and tag not in (*_BINARY, "log2", "toradians", "todegrees")
        ):
            raise JSBSimImportError(
                f"{node.where}: <{tag}> is not an FGFunction element JSBSim knows "
                f"(function {owner})"
            )
        args = [self.expression(c, owner) for c in node.children if c.tag not in _SKIPPED]
        return self._operation(tag, args, node, owner)

    def _operation(self, tag: str, args: list[Expr], node: XmlNode, owner: str) -> Expr:
        wanted = 2 if tag in _BINARY else (1 if tag not in _VARIADIC else None)
        if (wanted is None and not args) or (wanted is not None and len(args) != wanted):
            count = "at least 1" if wanted is None else str(wanted)
            raise JSBSimImportError(
                f"{node.where}: <{tag}> needs {count} argument(s), has {len(args)} "
                f"(function {owner})"
            )
        if tag in _VARIADIC and len(args) == 1:
            return args[0]  # JSBSim: a one-argument variadic function is its argument
        if tag == "product":
            return product(args)
        if tag == "sum":
            return Expr("+", tuple(args))
        if tag == "difference":
            return Expr("-", tuple(args))
        if tag in ("min", "max"):
            folded = args[0]
            for arg in args[1:]:
                folded = call(tag, folded, arg)
            return folded
        if tag == "avg":
            return Expr("/", (Expr("+", tuple(args)), number(len(args))))
        if tag == "quotient":
            return Expr("/", (args[0], args[1]))
        if tag == "pow":
            return Expr("**", (args[0], args[1]))
        if tag == "atan2":
            return call("atan2", args[0], args[1])
        if tag == "log2":  # log2(x) = ln(x) / ln(2)
            return Expr("/", (call("ln", args[0]), number(math.log(2.0))))
        if tag == "toradians":
            return Expr("/", (Expr("*", (args[0], number(math.pi))), number(180.0)))
        if tag == "todegrees":
            return Expr("/", (Expr("*", (args[0], number(180.0))), number(math.pi)))
        return call(_UNARY[tag], args[0])

    def _interpolate1d(self, node: XmlNode, owner: str) -> Expr:
        operands = [c for c in node.children if c.tag not in _SKIPPED]
        if len(operands) < 5 or len(operands) % 2 == 0:
            raise JSBSimImportError(
                f"{node.where}: <interpolate1d> needs x and pairs of breakpoint, value "
                f"(an odd count of at least 5) (function {owner})"
            )
        constants = []
        for operand in operands[1:]:
            if operand.tag not in ("value", "v"):
                raise JSBSimImportError(
                    f"{node.where}: <interpolate1d> with non-constant breakpoints or values is "
                    f"not supported: a table needs fixed breakpoints (function {owner})"
                )
            constants.append(float(operand.data))
        keys = np.array(constants[0::2])
        values = np.array(constants[1::2])
        if np.any(np.diff(keys) <= 0):
            raise JSBSimImportError(
                f"{node.where}: <interpolate1d> breakpoints are not strictly increasing"
            )
        x = operands[0]
        if x.tag not in ("property", "p"):
            argument = self.expression(x, owner)
            term = Term(argument, argument, 1.0, f"{identifier(short_name(owner))}_x", "")
        else:
            term = self.term(x.data, x, owner)
        return self._make_table(node, owner, [term], [keys], values, [x.data], False)

    # -- tables ------------------------------------------------------------------------------
    def table(self, node: XmlNode, owner: str) -> Expr:
        """A ``<table>`` element: a new highalpha table, called with its arguments."""
        if node.get("type") == "internal":
            raise JSBSimImportError(
                f"{node.where}: <table type='internal'> is not supported: only engine models "
                f"fill internal tables (function {owner})"
            )
        variables = node.findall("independentVar")
        if not variables:
            raise JSBSimImportError(f"{node.where}: <table> has no <independentVar>")
        by_axis: dict[int, XmlNode] = {}
        for variable in variables:
            lookup = variable.get("lookup")
            axis = _LOOKUP_AXES.get(lookup)
            if axis is None and lookup.startswith("axis") and lookup[4:].isdigit():
                axis = int(lookup[4:]) - 1
            if axis is None or axis < 0:
                raise JSBSimImportError(
                    f"{variable.where}: <independentVar lookup={lookup!r}> is not row, column, "
                    f"table or axisN"
                )
            if axis in by_axis:
                raise JSBSimImportError(f"{variable.where}: second independentVar for one axis")
            by_axis[axis] = variable
        if sorted(by_axis) != list(range(len(by_axis))):
            raise JSBSimImportError(f"{node.where}: <table> independentVars leave an axis out")
        try:
            data = read_table_data(node)
        except JSBSimTableError as error:
            raise JSBSimImportError(str(error)) from None
        if len(data.axes) != len(by_axis):
            raise JSBSimImportError(
                f"{node.where}: <table> declares {len(by_axis)} independentVar(s) but its "
                f"<tableData> is {len(data.axes)}-D"
            )
        ordered = [by_axis[k] for k in range(len(by_axis))]
        terms = [self.term(v.data, v, owner) for v in ordered]
        return self._make_table(
            node, owner, terms, data.axes, data.values, [v.data for v in ordered], data.resampled
        )

    def _make_table(
        self,
        node: XmlNode,
        owner: str,
        terms: list[Term],
        axes: list[np.ndarray],
        values: np.ndarray,
        properties: list[str],
        resampled: bool,
    ) -> Expr:
        keep = [k for k, axis in enumerate(axes) if axis.size > 1]
        if not keep:
            return number(float(np.ravel(values)[0]))
        dropped = tuple(k for k in range(len(axes)) if k not in keep)
        kept_values = values[tuple(0 if k in dropped else slice(None) for k in range(len(axes)))]
        base = identifier(short_name(node.get("name") or owner))
        table_name = self.unique(base, lambda n: n in self.tables)
        breakpoints, converted = [], []
        for k in keep:
            term = terms[k]
            scaled = axes[k] * term.scale
            if term.scale != 1.0:
                converted.append(
                    f"{properties[k].strip()}: breakpoints times {term.scale:.17g} (to {term.unit})"
                )
            breakpoints.append(self._breakpoints(term.variable, term.unit, scaled))
            self._cover(term, scaled)
        provenance: dict[str, object] = {
            "source": f"JSBSim aircraft {self.aircraft}, {node.label}",
            "file": node.label,
            "line": node.line,
            "element": node.path,
            "function": owner,
            "independent_variables": [properties[k].strip() for k in keep],
            "method": "imported from JSBSim: values as in the file, ends held (clamp) as "
            "JSBSim's FGTable does",
        }
        if converted:
            provenance["conversion"] = converted
        if dropped:
            provenance["dropped_axes"] = [
                f"{properties[k].strip()} (one breakpoint: the value does not depend on it)"
                for k in dropped
            ]
        if resampled:
            provenance["resampled"] = (
                "sub-tables on different breakpoints, resampled on the union of their "
                "breakpoints (exact for piecewise-linear data)"
            )
        self.tables[table_name] = Table(
            table_name, breakpoints, kept_values, unit="", provenance=provenance
        )
        return call(table_name, *[terms[k].argument for k in keep])

    def _breakpoints(self, variable: str, unit: str, values: np.ndarray) -> Breakpoints:
        key = (variable, unit, np.asarray(values, dtype=float).tobytes())
        if key not in self._sets:
            names = {b.name for b in self._sets.values()}
            set_name = self.unique(identifier(variable), lambda n: n in names)
            self._sets[key] = Breakpoints(set_name, values, unit, variable)
        return self._sets[key]

    def _cover(self, term: Term, breakpoints: np.ndarray) -> None:
        """Record the range a table covers for the input its argument is."""
        low, high = float(breakpoints[0]), float(breakpoints[-1])
        argument = term.argument
        negated = argument.op == "neg"
        if negated:
            argument, low, high = argument.args[0], -high, -low
        if argument.op == "call" and argument.value == "abs":
            reach = max(abs(low), abs(high))
            argument, low, high = argument.args[0], -reach, reach
        if argument.op == "name" and argument.value in self.inputs:
            self.inputs[str(argument.value)].cover(low, high)
