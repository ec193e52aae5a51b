"""An aerodynamic build-up as a DAVE-ML variable graph: inputs, rates, derived variables,
table functions, components and totals, in the kernel's evaluation order (the mapping is stated
in :mod:`highalpha.daveml.export`)."""

from __future__ import annotations

import ast
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass

from highalpha.aero.buildup import COEFFICIENTS, CompiledBuildUp
from highalpha.aero.model import AeroModel
from highalpha.aero.rates import RATE_VARIABLES
from highalpha.daveml.errors import DaveMLExportError
from highalpha.daveml.functions import DependentVar, Function, GriddedTableDef, IndependentVar
from highalpha.daveml.mathml import Apply, Constant, Identifier, Node, Number, Piecewise
from highalpha.daveml.model import VariableDef
from highalpha.daveml.unit_strings import unit_to_s119
from highalpha.tables import OutOfRange

__all__ = ["EXTRAPOLATE_OF_POLICY", "Graph", "GraphBuilder", "Identifiers"]

#: DAVE-ML ``extrapolate`` for each out-of-range policy (``error`` holds in the kernel as well).
EXTRAPOLATE_OF_POLICY = {
    OutOfRange.CLAMP: "neither",
    OutOfRange.EXTRAPOLATE: "both",
    OutOfRange.ERROR: "neither",
}

# ---------------------------------------------------------------------------------------------
# Identifiers
# ---------------------------------------------------------------------------------------------

_NCNAME_BAD = re.compile(r"[^A-Za-z0-9_.\-]")


class Identifiers:
    """XML IDs of the file (varID, bpID, gtID, provID, refID share one namespace)."""

    def __init__(self) -> None:
        self.used: set[str] = set()

    def claim(self, wanted: str) -> str:
        """A unique, valid XML ID as close to ``wanted`` as possible."""
        base = _NCNAME_BAD.sub("_", wanted) or "id"
        if not (base[0].isalpha() or base[0] == "_"):
            base = "_" + base
        candidate, k = base, 2
        while candidate in self.used:
            candidate = f"{base}_{k}"
            k += 1
        self.used.add(candidate)
        return candidate


_OPERATOR_WORDS = {ast.Add: "plus", ast.Sub: "minus", ast.Mult: "times", ast.Div: "over"}
_OPERATOR_WORDS[ast.Pow] = "pow"


def _readable_name(node: ast.AST) -> str:
    """A variable name that reads like the expression (``beta*sgn(da)`` -> beta_times_sgn_da)."""
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Constant):
        return repr(node.value).replace(".", "p").replace("-", "m").replace("+", "")
    if isinstance(node, ast.UnaryOp):
        inner = _readable_name(node.operand)
        return f"neg_{inner}" if isinstance(node.op, ast.USub) else inner
    if isinstance(node, ast.BinOp):
        word = _OPERATOR_WORDS.get(type(node.op), "op")
        return f"{_readable_name(node.left)}_{word}_{_readable_name(node.right)}"
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        return "_".join([node.func.id, *(_readable_name(a) for a in node.args)])
    return "expr"


# ---------------------------------------------------------------------------------------------
# MathML helpers
# ---------------------------------------------------------------------------------------------


def _variable(var_id: str) -> Identifier:
    return Identifier(var_id)


def _number(value: float) -> Number:
    return Number(float(value))


def _apply(operator: str, *arguments: Node) -> Apply:
    return Apply(operator, tuple(arguments))


def _sign_of(x: Node) -> Piecewise:
    # +1 at zero as the kernel (Fortran SIGN); a NaN argument falls through to itself.
    return Piecewise(
        (
            (_number(1.0), _apply("geq", x, _number(0.0))),
            (_number(-1.0), _apply("lt", x, _number(0.0))),
        ),
        x,
    )


_BINARY_OPERATORS = {
    ast.Add: "plus",
    ast.Sub: "minus",
    ast.Mult: "times",
    ast.Div: "divide",
    ast.Pow: "power",
}
_UNARY_FUNCTIONS = {"abs": "abs", "sqrt": "root", "sin": "sin", "cos": "cos", "tan": "tan"}
_UNARY_FUNCTIONS |= {"asin": "arcsin", "acos": "arccos", "atan": "arctan", "exp": "exp"}
_UNARY_FUNCTIONS |= {"ln": "ln", "floor": "floor", "ceil": "ceiling"}


# ---------------------------------------------------------------------------------------------
# The model graph
# ---------------------------------------------------------------------------------------------


@dataclass
class Graph:
    """Variables and functions of the exported model, in dependency order."""

    variables: list[VariableDef]
    functions: list[Function]


class GraphBuilder:
    """Turns a compiled build-up into DAVE-ML variables and functions."""

    def __init__(
        self,
        model: AeroModel,
        ids: Identifiers,
        tables: Mapping[str, GriddedTableDef],
        limit_inputs: bool,
    ) -> None:
        self.model = model
        self.compiled: CompiledBuildUp = model.compiled
        self.definition = model.database.buildup or {}
        self.ids = ids
        self.tables = tables
        self.limit_inputs = limit_inputs
        self.variables: list[VariableDef] = []
        self.functions: list[Function] = []
        self.names: dict[str, str] = {}  # build-up name -> varID
        self.shared: dict[str, str] = {}  # expression key -> varID of the variable holding it
        self.record: dict[str, dict[str, str]] = {
            "inputs": {},
            "reference": {},
            "rates": {},
            "derived": {},
            "components": {},
            "totals": {},
        }

    # -- plumbing ----------------------------------------------------------------------------
    def add(
        self, wanted: str, units: str = "nd", **fields: Node | float | str | bool | None
    ) -> str:
        var_id = self.ids.claim(wanted)
        self.variables.append(VariableDef(var_id=var_id, name=var_id, units=units, **fields))
        return var_id

    def translate(self, node: ast.AST, where: str) -> Node:
        """MathML of one expression of the build-up (mirrors the kernel's stack program)."""
        if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
            return _number(node.value)
        if isinstance(node, ast.Name):
            return _variable(self.names[node.id])
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return _apply("minus", self.translate(node.operand, where))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.UAdd):
            return self.translate(node.operand, where)
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY_OPERATORS:
            return _apply(
                _BINARY_OPERATORS[type(node.op)],
                self.translate(node.left, where),
                self.translate(node.right, where),
            )
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            name = node.func.id
            args = node.args
            if name == "sgn":
                text = ast.unparse(args[0])
                return _variable(
                    self.hoist(
                        node,
                        f"sgn({text}): +1 where {text} >= 0, -1 where below, NaN stays NaN",
                        lambda: _sign_of(self.translate(args[0], where)),
                    )
                )
            if name in _UNARY_FUNCTIONS:
                return _apply(_UNARY_FUNCTIONS[name], self.translate(args[0], where))
            if name in ("sind", "cosd"):
                radians = _apply(
                    "times", self.translate(args[0], where), _variable(self.deg_to_rad)
                )
                return _apply(name[:3], radians)
            if name in ("min", "max", "atan2"):  # atan2(y, x): DAVE-ML's csymbol, same order
                return _apply(name, *(self.translate(a, where) for a in args))
            if name == "log10":  # MathML log: base 10 unless a logbase qualifier says otherwise
                return _apply("log", self.translate(args[0], where))
            if name == "clip":
                x, low, high = (self.translate(a, where) for a in args)
                return _apply("min", _apply("max", x, low), high)
            if name in self.tables:
                return _variable(self.table_call(node, where))
        # compile_buildup accepted the expression, so this is a construct added to the language
        # without an export rule: say so rather than write something wrong.
        raise DaveMLExportError(f"{where}: cannot export {ast.unparse(node)!r} to MathML")

    def hoist(self, node: ast.AST, description: str, calculation, units: str = "nd") -> str:
        """The shared variable holding an expression (created on first use)."""
        key = ast.dump(node)
        if key not in self.shared:
            name = _readable_name(node)
            if len(name) > 48:
                name = f"expr_{len(self.shared) + 1}"
            self.shared[key] = self.add(
                name, units=units, description=description, calculation=calculation()
            )
        return self.shared[key]

    def argument(self, text: str, units: str, where: str) -> str:
        """varID of a table argument: the variable itself, or a variable computing it."""
        node = ast.parse(str(text).strip(), mode="eval").body
        if isinstance(node, ast.Name):
            return self.names[node.id]
        key = ast.dump(node)
        if key in self.shared:
            return self.shared[key]
        calculation = self.translate(node, where)
        if isinstance(calculation, Identifier):  # sgn(...) or a table call: already a variable
            return calculation.name
        return self.hoist(node, f"table argument {ast.unparse(node)}", lambda: calculation, units)

    def arguments(self, table_name: str, texts, where: str) -> list[str]:
        """varIDs of the arguments of a table lookup (units from the table's breakpoints)."""
        axes = self.model.database.tables[table_name].axes
        return [
            self.argument(str(t), unit_to_s119(axis.unit), where)
            for t, axis in zip(texts, axes, strict=True)
        ]

    def lookup(self, table_name: str, arguments: list[str], output: str, where: str) -> None:
        """A function evaluating ``table_name`` at ``arguments`` into variable ``output``."""
        table = self.model.database.tables[table_name]
        independents = tuple(
            IndependentVar(var_id=arg, extrapolate=EXTRAPOLATE_OF_POLICY[policy])
            for arg, policy in zip(arguments, table.out_of_range, strict=True)
        )
        self.functions.append(
            Function(
                name=where,
                independents=independents,
                dependent=DependentVar(output),
                table=self.tables[table_name],
                description=f"{table_name}({', '.join(arguments)})",
            )
        )

    def table_call(self, node: ast.Call, where: str) -> str:
        key = ast.dump(node)
        if key not in self.shared:
            table_name = node.func.id  # type: ignore[attr-defined]
            arguments = self.arguments(table_name, [ast.unparse(a) for a in node.args], where)
            name = f"{table_name}_of_{'_'.join(_readable_name(a) for a in node.args)}"
            if len(name) > 48:
                name = f"{table_name}_lookup"
            output = self.add(
                name,
                units=unit_to_s119(self.model.database.tables[table_name].unit),
                description=f"{ast.unparse(node)} ({where})",
            )
            self.lookup(table_name, arguments, output, f"{ast.unparse(node)}")
            self.shared[key] = output
        return self.shared[key]

    # -- the model ---------------------------------------------------------------------------
    def build(self) -> Graph:
        self.add_inputs()
        self.add_reference()
        self.add_rates()
        self.add_derived()
        self.add_coefficients()
        return Graph(self.variables, self.functions)

    def add_inputs(self) -> None:
        for item in self.compiled.inputs:
            finite = math.isfinite(item.low) or math.isfinite(item.high)
            described = [item.description] if item.description else []
            if finite:
                described.append(
                    f"declared range {item.low:g} to {item.high:g} {item.unit}"
                    + (
                        " (limited to it)"
                        if self.limit_inputs
                        else " (highalpha flags a point outside it but does not limit the value)"
                    )
                )
            limits = {}
            if self.limit_inputs:
                limits = {
                    "min_value": item.low if math.isfinite(item.low) else None,
                    "max_value": item.high if math.isfinite(item.high) else None,
                }
            var_id = self.add(
                item.name,
                units=unit_to_s119(item.unit),
                initial_value=item.default,
                is_input=True,
                description="; ".join(described) or None,
                **limits,
            )
            self.names[item.name] = var_id
            self.record["inputs"][item.name] = var_id

    def add_reference(self) -> None:
        entries = self.definition.get("reference", {}) or {}
        for name, value in self.compiled.reference.items():
            entry = entries.get(name)
            unit = str(entry.get("unit", "")) if isinstance(entry, Mapping) else ""
            var_id = self.add(
                name,
                units=unit_to_s119(unit),
                initial_value=value,
                description=f"reference constant {name} = {value!r} {unit}".rstrip(),
            )
            self.names[name] = var_id
            self.record["reference"][name] = var_id
        self.deg_to_rad = self.add(
            "deg_to_rad",
            units="rad_deg",
            calculation=_apply("divide", Constant("pi"), _number(180.0)),
            description="pi/180: degrees to radians, as numpy.deg2rad",
        )

    def add_rates(self) -> None:
        """The Kalviste decomposition as :func:`highalpha.aero.rates.split_rates` computes it."""
        method = self.compiled.rate_method
        rates = self.definition.get("rates", {}) or {}
        minimum = float(rates.get("minimum_airspeed", 1.0))
        n = self.names
        alpha, beta, p, q, r, airspeed = (n[k] for k in ("alpha", "beta", "p", "q", "r", "V"))
        speed_units = next(unit_to_s119(i.unit) for i in self.compiled.inputs if i.name == "V")
        a = self.add(
            "alpha_rad",
            units="rad",
            calculation=_apply("times", _variable(alpha), _variable(self.deg_to_rad)),
            description="angle of attack in radians (rate decomposition)",
        )
        b = self.add(
            "beta_rad",
            units="rad",
            calculation=_apply("times", _variable(beta), _variable(self.deg_to_rad)),
            description="sideslip in radians (rate decomposition)",
        )
        cos_b = _apply("cos", _variable(b))
        vx = self.add(
            "vx",
            calculation=_apply("times", _apply("cos", _variable(a)), cos_b),
            description="unit velocity vector, body x: cos(alpha) cos(beta)",
        )
        vy = self.add(
            "vy",
            calculation=_apply("sin", _variable(b)),
            description="unit velocity vector, body y",
        )
        vz = self.add(
            "vz",
            calculation=_apply("times", _apply("sin", _variable(a)), _apply("cos", _variable(b))),
            description="unit velocity vector, body z: sin(alpha) cos(beta)",
        )
        if method == "projection":
            omega_calc: Node = _apply(
                "plus",
                _apply("times", _variable(p), _variable(vx)),
                _apply("times", _variable(q), _variable(vy)),
                _apply("times", _variable(r), _variable(vz)),
            )
            omega_text = "projection of the body rates on the velocity: p vx + q vy + r vz"
        elif method == "case_logic":
            omega_calc = self.case_logic(p, r, vx, vz)
            omega_text = (
                "case logic (Murch): Omega = r/vz if that leaves p_osc no larger than p and of "
                "the same sign, else p/vx if that leaves r_osc so, else 0"
            )
        else:
            omega_calc = _number(0.0)
            omega_text = "body method: no decomposition, Omega = 0"
        omega = self.add(
            "Omega",
            units="rad_s",
            calculation=omega_calc,
            description=f"wind-axis rotation rate, Kalviste decomposition ({omega_text})",
        )
        oscillatory = {}
        for rate, axis, name in ((p, vx, "p_osc"), (q, vy, "q_osc"), (r, vz, "r_osc")):
            oscillatory[name] = self.add(
                name,
                units="rad_s",
                calculation=_apply(
                    "minus", _variable(rate), _apply("times", _variable(omega), _variable(axis))
                ),
                description=f"oscillatory body rate: {rate} - Omega {axis}",
            )
        v_rates = self.add(
            "V_rates",
            units=speed_units,
            calculation=_apply("max", _variable(airspeed), _number(minimum)),
            description=f"airspeed for the rate non-dimensionalisation, at least {minimum:g}",
        )
        span, chord = n["b"], n["cbar"]
        lateral = self.add(
            "lateral_rate_scale",
            units="s",
            calculation=_apply(
                "divide", _variable(span), _apply("times", _number(2.0), _variable(v_rates))
            ),
            description="b / (2 V)",
        )
        longitudinal = self.add(
            "longitudinal_rate_scale",
            units="s",
            calculation=_apply(
                "divide", _variable(chord), _apply("times", _number(2.0), _variable(v_rates))
            ),
            description="cbar / (2 V)",
        )
        sources = {
            "p_hat": (p, lateral),
            "q_hat": (q, longitudinal),
            "r_hat": (r, lateral),
            "Omega_hat": (omega, lateral),
            "p_osc_hat": (oscillatory["p_osc"], lateral),
            "q_osc_hat": (oscillatory["q_osc"], longitudinal),
            "r_osc_hat": (oscillatory["r_osc"], lateral),
        }
        self.record["rates"]["Omega"] = omega
        for name in RATE_VARIABLES:
            if name == "Omega":
                self.names[name] = omega
                continue
            rate, scale = sources[name]
            var_id = self.add(
                name,
                calculation=_apply("times", _variable(rate), _variable(scale)),
                description=f"non-dimensional rate {rate} * {scale}",
            )
            self.names[name] = var_id
            self.record["rates"][name] = var_id
        for name in ("p_osc", "q_osc", "r_osc"):
            self.record["rates"][name] = oscillatory[name]

    @staticmethod
    def case_logic(p: str, r: str, vx: str, vz: str) -> Node:
        def admissible(divisor: str, rate: str, other: str, other_axis: str) -> tuple[Node, Node]:
            # candidate = rate/divisor; it is valid if the remaining oscillatory part of the
            # other rate does not grow or reverse (split_rates, case_logic).
            candidate = _apply("divide", _variable(rate), _variable(divisor))
            remaining = _apply(
                "minus", _variable(other), _apply("times", candidate, _variable(other_axis))
            )
            condition = _apply(
                "and",
                _apply("neq", _variable(divisor), _number(0.0)),
                _apply("neq", _variable(rate), _number(0.0)),
                _apply("leq", _apply("abs", remaining), _apply("abs", _variable(other))),
                _apply("geq", _apply("times", remaining, _variable(other)), _number(0.0)),
            )
            return candidate, condition

        # The r/vz case wins when both are admissible, as in the kernel: it is the first piece.
        yaw_case = admissible(vz, r, p, vx)
        roll_case = admissible(vx, p, r, vz)
        return Piecewise((yaw_case, roll_case), _number(0.0))

    def add_derived(self) -> None:
        for entry in self.definition.get("variables", []) or []:
            name = str(entry["name"])
            text = str(entry["expression"]).strip()
            where = f"build-up variable {name}"
            calculation = self.translate(ast.parse(text, mode="eval").body, where)
            var_id = self.add(
                name,
                units="nd",
                calculation=calculation,
                description=f"derived variable {name} = {text}",
            )
            self.names[name] = var_id
            self.record["derived"][name] = var_id

    def add_coefficients(self) -> None:
        late_flags = self.compiled.build.component_factor_late
        components = list(zip(self.compiled.components, late_flags, strict=True))
        # Totals are known by their coefficient names before they are defined: a factor may read
        # another coefficient's total (the build-up orders coefficients so that it exists).
        totals = {c: self.ids.claim(c) for c in COEFFICIENTS}
        self.names.update(totals)
        for coefficient in self.compiled.coefficient_order:
            own = [(c, late) for c, late in components if c.coefficient == coefficient]
            early_ids, late_ids = [], []
            for component, late in own:
                var_id = self.add_component(component)
                (late_ids if late else early_ids).append(var_id)
            terms = [_variable(v) for v in (*early_ids, *late_ids)]
            self.variables.append(
                VariableDef(
                    var_id=totals[coefficient],
                    name=totals[coefficient],
                    units="nd",
                    calculation=_apply("plus", *terms) if terms else _number(0.0),
                    description=f"{coefficient} total (body axes): sum of its components",
                    is_output=True,
                )
            )
            self.record["totals"][coefficient] = totals[coefficient]

    def add_component(self, component) -> str:
        where = component.key
        text = []
        if component.table is not None:
            text.append(f"{component.table}({', '.join(component.args)})")
        if component.factor is not None:
            text.append(str(component.factor))
        description = f"{component.coefficient} component {component.name!r}: " + " * ".join(text)
        if component.description:
            description += f" ({component.description})"
        wanted = f"{component.coefficient}_{component.name}"
        if component.table is not None:
            arguments = self.arguments(component.table, component.args, where)
            if component.factor is None:
                var_id = self.add(wanted, description=description, is_output=True)
                self.lookup(component.table, arguments, var_id, where)
            else:
                lookup = self.add(
                    f"{wanted}_lookup",
                    units=unit_to_s119(self.model.database.tables[component.table].unit),
                    description=f"{component.table}({', '.join(component.args)})",
                )
                self.lookup(component.table, arguments, lookup, where)
                factor = self.translate(ast.parse(str(component.factor), mode="eval").body, where)
                var_id = self.add(
                    wanted,
                    description=description,
                    calculation=_apply("times", _variable(lookup), factor),
                    is_output=True,
                )
        else:
            factor = self.translate(ast.parse(str(component.factor), mode="eval").body, where)
            var_id = self.add(wanted, description=description, calculation=factor, is_output=True)
        self.record["components"][component.key] = var_id
        return var_id
