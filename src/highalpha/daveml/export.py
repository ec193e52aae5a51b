"""Export a highalpha aerodynamic database to one DAVE-ML 2.0 file.

The file holds the whole model, so that any DAVE-ML tool evaluates it as :class:`AeroModel` does:

- ``fileHeader``: name, version and description of the database, references to the reports its
  tables cite, and a file-level ``provenance`` (provID ``highalpha_export``) whose description
  carries a machine-readable export record (:data:`EXPORT_FORMAT`, JSON): the build-up definition,
  the database's identity and history, the original unit strings and out-of-range policies, and
  the map from build-up names to varIDs. :mod:`highalpha.daveml.import_database` recognises that
  record and rebuilds the database exactly; nothing else needs it to evaluate the file.
- every breakpoint set as a ``breakpointDef`` (bpID ``<set>_bp``), every table as a top-level
  ``griddedTableDef`` (gtID ``<table>_table``) with its description and its provenance (the
  table's provenance record as JSON in the provenance description, a ``documentRef`` to the
  report it cites);
- the inputs as ``isInput`` variables with units and their default as ``initialValue``; the
  reference constants; the Kalviste rate decomposition of :mod:`highalpha.aero.rates` written out
  in MathML (``projection``: Omega = p vx + q vy + r vz; ``case_logic``: a ``piecewise`` over the
  two cases; ``body``: Omega = 0); the derived variables; every component as an output variable
  ``<coefficient>_<component>`` (``Cl_aileron``) and each coefficient total (``Cl``);
- one ``function`` per table lookup, with the table's out-of-range policy as ``extrapolate``;
- ``checkData``: static shots at random points of the envelope with the values of the project's
  own model as expected outputs (totals and every component) and the rate decomposition as
  internal values.

Mapping choices (they decide results, so they are stated here):

- **Out of range**: ``clamp`` -> ``extrapolate="neither"`` (DAVE-ML holds the end values),
  ``extrapolate`` -> ``"both"``. ``error`` has no DAVE-ML equivalent; the build-up kernel holds the
  end values for it too (it only flags the slice), so it is written ``"neither"`` and the policy
  is kept in the export record.
- **sgn**: ``sgn(x)`` is ``piecewise(1 if x >= 0; -1 if x < 0; otherwise x)``: +1 at zero (and
  at -0), as the kernel's Fortran-SIGN convention, and NaN stays NaN (the ``otherwise`` branch).
  A ``sgn`` of the same argument is one shared variable (``sgn_da``).
- **Degrees**: ``sind(x)``/``cosd(x)`` and the rate decomposition use ``x * deg_to_rad`` with
  ``deg_to_rad = pi/180``, the same product as ``numpy.deg2rad``; ``sqrt`` is ``<root/>``;
  ``clip(x, lo, hi)`` is ``min(max(x, lo), hi)``; a table called in an expression is a function
  whose output variable (``eta_dh_of_dh``) the expression reads.
- **Evaluation order** is the kernel's: totals sum their components left to right in the
  kernel's order (components whose factor reads another total last), products and quotients keep
  the expression tree's grouping, so evaluations agree to rounding (typically exactly).
- **Input ranges**: DAVE-ML ``minValue``/``maxValue`` are limiters, while the project's model only
  flags a slice outside an input's declared range and evaluates it anyway. By default the range
  is therefore written in the input's description (and kept in the export record) and no limiter
  is added, so the file agrees with the model everywhere; ``limit_inputs=True`` writes them as
  ``minValue``/``maxValue`` (the file then holds inputs at the envelope edge).
- **Units**: the project's unit strings are written in the S-119 encoding (``rad/s`` ->
  ``rad_s``, ``1/rad`` -> ``_rad``, ``ft^2`` -> ``ft2``, ``1`` -> ``nd``, ``cbar`` -> ``frac``);
  the originals are in the export record.
"""

from __future__ import annotations

import ast
import datetime
import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from highalpha import __version__
from highalpha.aero.buildup import COEFFICIENTS, CompiledBuildUp
from highalpha.aero.model import AeroModel
from highalpha.aero.rates import RATE_VARIABLES, kalviste
from highalpha.database import Database, load_database
from highalpha.daveml.checkdata import Signal, StaticShot
from highalpha.daveml.functions import (
    BreakpointDef,
    DependentVar,
    Function,
    GriddedTableDef,
    IndependentVar,
)
from highalpha.daveml.mathml import Apply, Constant, Identifier, Node, Number, Piecewise
from highalpha.daveml.metadata import Author, FileHeader, Provenance, Reference
from highalpha.daveml.model import DaveMLModel, VariableDef
from highalpha.daveml.write import daveml_string
from highalpha.tables import OutOfRange

__all__ = [
    "EXPORT_FORMAT",
    "EXPORT_PROVENANCE_ID",
    "DaveMLExportError",
    "database_to_daveml",
    "envelope_points",
    "evaluate_exported",
    "export_database",
    "export_record",
    "unit_to_s119",
]

#: Format label of the machine-readable export record in the file header.
EXPORT_FORMAT = "highalpha-daveml-export/1"
#: provID of the file-level provenance that carries the export record.
EXPORT_PROVENANCE_ID = "highalpha_export"

#: DAVE-ML ``extrapolate`` for each out-of-range policy (``error`` holds in the kernel as well).
EXTRAPOLATE_OF_POLICY = {
    OutOfRange.CLAMP: "neither",
    OutOfRange.EXTRAPOLATE: "both",
    OutOfRange.ERROR: "neither",
}

#: Unit strings with no S-119 symbol of their own.
_SPECIAL_UNITS = {"": "nd", "1": "nd", "-": "nd", "nd": "nd", "cbar": "frac"}
_UNIT_FACTOR = re.compile(r"^([A-Za-z]+)(?:(?:\^|\*\*)(\d+))?$")


class DaveMLExportError(ValueError):
    """The database cannot be exported (or the target exists); one line naming the problem."""


def unit_to_s119(unit: str) -> str:
    """The S-119 units string of a project unit string (``"rad/s"`` -> ``"rad_s"``).

    Products are concatenated, powers are suffixed and the denominator follows the first ``_``
    (``"lbf/ft^2"`` -> ``"lbf_ft2"``, ``"1/rad"`` -> ``"_rad"``). Strings this cannot read are
    returned with spaces replaced, so the unit is at least recorded.
    """
    text = unit.strip()
    if text in _SPECIAL_UNITS:
        return _SPECIAL_UNITS[text]
    numerator, slash, denominator = text.partition("/")
    if "/" in denominator:
        return text.replace(" ", "")

    def side(part: str) -> str | None:
        factors = [f for f in re.split(r"[*\s]+", part.strip()) if f]
        if factors == ["1"]:
            return ""
        encoded = []
        for factor in factors:
            match = _UNIT_FACTOR.match(factor)
            if match is None:
                return None
            encoded.append(match.group(1) + (match.group(2) or ""))
        return "".join(encoded)

    top = side(numerator)
    bottom = side(denominator) if slash else ""
    if top is None or bottom is None or (slash and not bottom):
        return text.replace(" ", "")
    return f"{top}_{bottom}" if bottom else top


# ---------------------------------------------------------------------------------------------
# Identifiers
# ---------------------------------------------------------------------------------------------

_NCNAME_BAD = re.compile(r"[^A-Za-z0-9_.\-]")


class _Identifiers:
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


def _ci(var_id: str) -> Identifier:
    return Identifier(var_id)


def _cn(value: float) -> Number:
    return Number(float(value))


def _apply(operator: str, *arguments: Node) -> Apply:
    return Apply(operator, tuple(arguments))


def _sgn(x: Node) -> Piecewise:
    # +1 at zero as the kernel (Fortran SIGN); a NaN argument falls through to itself.
    return Piecewise(
        ((_cn(1.0), _apply("geq", x, _cn(0.0))), (_cn(-1.0), _apply("lt", x, _cn(0.0)))), x
    )


_BINARY_OPERATORS = {
    ast.Add: "plus",
    ast.Sub: "minus",
    ast.Mult: "times",
    ast.Div: "divide",
    ast.Pow: "power",
}
_UNARY_FUNCTIONS = {"abs": "abs", "sqrt": "root", "sin": "sin", "cos": "cos", "tan": "tan"}


# ---------------------------------------------------------------------------------------------
# The model graph
# ---------------------------------------------------------------------------------------------


@dataclass
class _Graph:
    """Variables and functions of the exported model, in dependency order."""

    variables: list[VariableDef]
    functions: list[Function]


class _GraphBuilder:
    """Turns a compiled build-up into DAVE-ML variables and functions."""

    def __init__(
        self,
        model: AeroModel,
        ids: _Identifiers,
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
    def add(self, wanted: str, units: str = "nd", **fields: Any) -> str:
        var_id = self.ids.claim(wanted)
        self.variables.append(VariableDef(var_id=var_id, name=var_id, units=units, **fields))
        return var_id

    def translate(self, node: ast.AST, where: str) -> Node:
        """MathML of one expression of the build-up (mirrors the kernel's stack program)."""
        if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
            return _cn(node.value)
        if isinstance(node, ast.Name):
            return _ci(self.names[node.id])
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
                return _ci(
                    self.hoist(
                        node,
                        f"sgn({text}): +1 where {text} >= 0, -1 where below, NaN stays NaN",
                        lambda: _sgn(self.translate(args[0], where)),
                    )
                )
            if name in _UNARY_FUNCTIONS:
                return _apply(_UNARY_FUNCTIONS[name], self.translate(args[0], where))
            if name in ("sind", "cosd"):
                radians = _apply("times", self.translate(args[0], where), _ci(self.deg_to_rad))
                return _apply(name[:3], radians)
            if name in ("min", "max"):
                return _apply(name, *(self.translate(a, where) for a in args))
            if name == "clip":
                x, low, high = (self.translate(a, where) for a in args)
                return _apply("min", _apply("max", x, low), high)
            if name in self.tables:
                return _ci(self.table_call(node, where))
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
    def build(self) -> _Graph:
        self.add_inputs()
        self.add_reference()
        self.add_rates()
        self.add_derived()
        self.add_coefficients()
        return _Graph(self.variables, self.functions)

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
            calculation=_apply("divide", Constant("pi"), _cn(180.0)),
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
            calculation=_apply("times", _ci(alpha), _ci(self.deg_to_rad)),
            description="angle of attack in radians (rate decomposition)",
        )
        b = self.add(
            "beta_rad",
            units="rad",
            calculation=_apply("times", _ci(beta), _ci(self.deg_to_rad)),
            description="sideslip in radians (rate decomposition)",
        )
        cos_b = _apply("cos", _ci(b))
        vx = self.add(
            "vx",
            calculation=_apply("times", _apply("cos", _ci(a)), cos_b),
            description="unit velocity vector, body x: cos(alpha) cos(beta)",
        )
        vy = self.add(
            "vy", calculation=_apply("sin", _ci(b)), description="unit velocity vector, body y"
        )
        vz = self.add(
            "vz",
            calculation=_apply("times", _apply("sin", _ci(a)), _apply("cos", _ci(b))),
            description="unit velocity vector, body z: sin(alpha) cos(beta)",
        )
        if method == "projection":
            omega_calc: Node = _apply(
                "plus",
                _apply("times", _ci(p), _ci(vx)),
                _apply("times", _ci(q), _ci(vy)),
                _apply("times", _ci(r), _ci(vz)),
            )
            omega_text = "projection of the body rates on the velocity: p vx + q vy + r vz"
        elif method == "case_logic":
            omega_calc = self.case_logic(p, r, vx, vz)
            omega_text = (
                "case logic (Murch): Omega = r/vz if that leaves p_osc no larger than p and of "
                "the same sign, else p/vx if that leaves r_osc so, else 0"
            )
        else:
            omega_calc = _cn(0.0)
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
                calculation=_apply("minus", _ci(rate), _apply("times", _ci(omega), _ci(axis))),
                description=f"oscillatory body rate: {rate} - Omega {axis}",
            )
        v_rates = self.add(
            "V_rates",
            units=speed_units,
            calculation=_apply("max", _ci(airspeed), _cn(minimum)),
            description=f"airspeed for the rate non-dimensionalisation, at least {minimum:g}",
        )
        span, chord = n["b"], n["cbar"]
        lateral = self.add(
            "lateral_rate_scale",
            units="s",
            calculation=_apply("divide", _ci(span), _apply("times", _cn(2.0), _ci(v_rates))),
            description="b / (2 V)",
        )
        longitudinal = self.add(
            "longitudinal_rate_scale",
            units="s",
            calculation=_apply("divide", _ci(chord), _apply("times", _cn(2.0), _ci(v_rates))),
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
                calculation=_apply("times", _ci(rate), _ci(scale)),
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
            candidate = _apply("divide", _ci(rate), _ci(divisor))
            remaining = _apply("minus", _ci(other), _apply("times", candidate, _ci(other_axis)))
            condition = _apply(
                "and",
                _apply("neq", _ci(divisor), _cn(0.0)),
                _apply("neq", _ci(rate), _cn(0.0)),
                _apply("leq", _apply("abs", remaining), _apply("abs", _ci(other))),
                _apply("geq", _apply("times", remaining, _ci(other)), _cn(0.0)),
            )
            return candidate, condition

        # The r/vz case wins when both are admissible, as in the kernel: it is the first piece.
        yaw_case = admissible(vz, r, p, vx)
        roll_case = admissible(vx, p, r, vz)
        return Piecewise((yaw_case, roll_case), _cn(0.0))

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
            terms = [_ci(v) for v in (*early_ids, *late_ids)]
            self.variables.append(
                VariableDef(
                    var_id=totals[coefficient],
                    name=totals[coefficient],
                    units="nd",
                    calculation=_apply("plus", *terms) if terms else _cn(0.0),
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
                    calculation=_apply("times", _ci(lookup), factor),
                    is_output=True,
                )
        else:
            factor = self.translate(ast.parse(str(component.factor), mode="eval").body, where)
            var_id = self.add(wanted, description=description, calculation=factor, is_output=True)
        self.record["components"][component.key] = var_id
        return var_id


# ---------------------------------------------------------------------------------------------
# References and provenance
# ---------------------------------------------------------------------------------------------

_CITATION = re.compile(
    r"^(?P<title>[^()]+?)\s*\((?P<authors>[^()]+?)\s+(?P<year>\d{4})\)(?P<rest>.*)$"
)


def _references(database: Database, ids: _Identifiers) -> dict[str, Reference]:
    """A reference for every cited report among the tables' ``source`` (by source text)."""
    found: dict[str, Reference] = {}
    for name in sorted(database.tables):
        source = database.tables[name].provenance.get("source")
        if not isinstance(source, str) or source in found:
            continue
        match = _CITATION.match(source.strip())
        if match is None:
            continue
        found[source] = Reference(
            ref_id=ids.claim(f"REF{len(found) + 1:02d}"),
            author=match.group("authors").strip(),
            title=match.group("title").strip(),
            date=match.group("year"),
            description=source,
        )
    return found


def _table_provenance(provenance: Mapping[str, Any], references: Mapping[str, Reference]):
    source = provenance.get("source")
    refs = (references[source].ref_id,) if isinstance(source, str) and source in references else ()
    try:
        text = json.dumps(dict(provenance), sort_keys=True, ensure_ascii=False, allow_nan=True)
    except TypeError as error:
        raise DaveMLExportError(f"table provenance cannot be written as JSON ({error})") from None
    return Provenance(document_refs=refs, description=text)


# ---------------------------------------------------------------------------------------------
# Check data
# ---------------------------------------------------------------------------------------------


def envelope_points(
    model: AeroModel,
    count: int,
    *,
    seed: int = 0,
    rate_limit: float = 2.0,
    zero_fraction: float = 0.05,
) -> dict[str, np.ndarray]:
    """Random points across the model's declared envelope, by input name.

    Each input is uniform over its declared range; an unbounded side (the body rates) is taken
    as ``rate_limit`` from zero. A fraction ``zero_fraction`` of the values of each input whose
    range contains zero are exactly zero, so the sgn(0) = +1 branches are met.
    """
    rng = np.random.default_rng(seed)
    points = {}
    for name, item in model.inputs.items():
        low = item.low if math.isfinite(item.low) else -rate_limit
        high = item.high if math.isfinite(item.high) else rate_limit
        values = rng.uniform(low, high, count)
        if low <= 0.0 <= high and zero_fraction > 0:
            values[rng.random(count) < zero_fraction] = 0.0
        points[name] = values
    return points


def _check_cases(
    model: AeroModel,
    record: Mapping[str, Mapping[str, str]],
    variables: Mapping[str, VariableDef],
    count: int,
    seed: int,
    tolerance: float,
    rate_limit: float,
) -> list[StaticShot]:
    if count <= 0:
        return []
    points = envelope_points(model, count, seed=seed, rate_limit=rate_limit)
    # The first case has every input that has a default at it (for the F-16: controls and rates
    # zero), which meets the sgn(0) and Omega = 0 branches.
    for name, item in model.inputs.items():
        if item.default is not None:
            points[name][0] = item.default
    result = model.evaluate(**points)
    rates = kalviste(
        points["alpha"], points["beta"], points["p"], points["q"], points["r"], model.rate_method
    )
    shots = []
    for k in range(count):
        inputs = tuple(
            Signal(
                float(points[name][k]),
                name=var_id,
                units=variables[var_id].units,
            )
            for name, var_id in record["inputs"].items()
        )
        outputs = []
        for coefficient in COEFFICIENTS:
            value = float(np.ravel(result.total[coefficient])[k])
            var_id = record["totals"][coefficient]
            outputs.append(_output(var_id, value, tolerance))
        for key, var_id in record["components"].items():
            coefficient, name = key.split(".", 1)
            value = float(np.ravel(result.components[coefficient][name])[k])
            outputs.append(_output(var_id, value, tolerance))
        internals = tuple(
            Signal(float(np.ravel(rates[name])[k]), var_id=record["rates"][name])
            for name in ("Omega", "p_osc", "q_osc", "r_osc")
        )
        shots.append(
            StaticShot(
                name=f"envelope_{k + 1:02d}",
                inputs=inputs,
                outputs=tuple(outputs),
                internals=internals,
                description=(
                    "highalpha model evaluation at a random point of the declared envelope "
                    f"(seed {seed}); tolerance {tolerance:g} x max(1, |value|)"
                    + ("; inputs with a default at it" if k == 0 else "")
                ),
            )
        )
    return shots


def _output(var_id: str, value: float, tolerance: float) -> Signal:
    return Signal(value, name=var_id, units="nd", tol=tolerance * max(1.0, abs(value)))


# ---------------------------------------------------------------------------------------------
# Export
# ---------------------------------------------------------------------------------------------


def _as_model(source: Database | AeroModel | str | os.PathLike[str]) -> AeroModel:
    if isinstance(source, AeroModel):
        return source
    database = source if isinstance(source, Database) else load_database(source)
    if database.buildup is None:
        raise DaveMLExportError(
            f"database {database.name!r} has no build-up: only aerodynamic databases export to "
            "DAVE-ML"
        )
    return AeroModel(database)


def database_to_daveml(
    source: Database | AeroModel | str | os.PathLike[str],
    *,
    check_cases: int = 12,
    seed: int = 20240601,
    tolerance: float = 1e-9,
    rate_limit: float = 2.0,
    limit_inputs: bool = False,
    creation_date: str | None = None,
    author: str = "highalpha DAVE-ML exporter",
) -> DaveMLModel:
    """The DAVE-ML model of an aerodynamic database (see the module notes for the mapping).

    Parameters
    ----------
    source
        A :class:`~highalpha.database.Database` with a build-up, an :class:`AeroModel`, or a
        bundled database name / database folder.
    check_cases
        Number of static check cases (random points of the envelope) to embed.
    seed, rate_limit
        Random generator seed and the body-rate bound (rad/s) of the check points.
    tolerance
        Check output tolerance, relative to max(1, |value|).
    limit_inputs
        Write the inputs' declared ranges as ``minValue``/``maxValue`` (DAVE-ML limiters).
    creation_date
        ISO date of the file (default: today).
    author
        Author name written in the file header.
    """
    model = _as_model(source)
    database = model.database
    date = creation_date or datetime.date.today().isoformat()
    manifest = database.manifest()  # hashes every file: compute once
    digest = manifest["digest"]
    ids = _Identifiers()
    ids.claim(EXPORT_PROVENANCE_ID)
    references = _references(database, ids)
    database_ref = Reference(
        ref_id=ids.claim("highalpha_database"),
        author="highalpha",
        title=f"highalpha aerodynamic database {database.name} version {database.version}",
        date=date,
        accession=f"sha256:{digest}",
        description=database.description or None,
    )

    breakpoint_record = {}
    breakpoints = []
    bp_ids = {}
    for set_name, bp in database.breakpoints.items():
        bp_id = ids.claim(f"{set_name}_bp")
        bp_ids[set_name] = bp_id
        breakpoints.append(
            BreakpointDef(
                bp_id,
                bp.values,
                name=set_name,
                units=unit_to_s119(bp.unit),
                description=f"breakpoints of {bp.variable} ({bp.unit})",
            )
        )
        breakpoint_record[set_name] = {"bpID": bp_id, "variable": bp.variable, "unit": bp.unit}

    tables: dict[str, GriddedTableDef] = {}
    table_record = {}
    for table_name in sorted(database.tables):
        table = database.tables[table_name]
        gt_id = ids.claim(f"{table_name}_table")
        tables[table_name] = GriddedTableDef(
            gt_id=gt_id,
            breakpoint_ids=tuple(bp_ids[a.name] for a in table.axes),
            data=np.ascontiguousarray(table.values).ravel(),
            name=table_name,
            units=unit_to_s119(table.unit),
            description=str(table.provenance.get("description", "")) or None,
            provenance=_table_provenance(table.provenance, references),
        )
        table_record[table_name] = {
            "gtID": gt_id,
            "unit": table.unit,
            "out_of_range": [p.value for p in table.out_of_range],
        }

    builder = _GraphBuilder(model, ids, tables, limit_inputs)
    graph = builder.build()
    record = {
        "format": EXPORT_FORMAT,
        "exporter": _exporter_version(),
        "database": {
            "name": database.name,
            "version": database.version,
            "description": database.description,
            "parent": database.parent,
            "history": database.history,
            "digest": digest,
            "files": manifest["files"],
        },
        "buildup": database.buildup,
        "rate_method": model.rate_method,
        "limit_inputs": limit_inputs,
        "breakpoints": breakpoint_record,
        "tables": table_record,
        "variables": builder.record,
    }
    try:
        text = json.dumps(record, sort_keys=False, ensure_ascii=False, allow_nan=True)
    except TypeError as error:
        raise DaveMLExportError(
            f"database {database.name!r}: the build-up or history cannot be written as JSON "
            f"({error})"
        ) from None
    export_provenance = Provenance(
        authors=(Author(author, "highalpha"),),
        creation_date=date,
        document_refs=(database_ref.ref_id, *(r.ref_id for r in references.values())),
        description=(
            f"Exported by highalpha {_exporter_version()} from aerodynamic database "
            f"{database.name} version {database.version} (sha256 {digest}). "
            f"Machine-readable export record ({EXPORT_FORMAT}, JSON): {text}"
        ),
        prov_id=EXPORT_PROVENANCE_ID,
    )
    buildup = database.buildup or {}
    described = [database.description.strip()] if database.description.strip() else []
    for label, key in (("Build-up", "description"), ("Conventions", "conventions")):
        if buildup.get(key):
            described.append(f"{label}: {str(buildup[key]).strip()}")
    described.append(
        f"Kalviste rate decomposition: {model.rate_method}. Outputs: the body-axis totals "
        f"{', '.join(COEFFICIENTS)} and every component as <coefficient>_<component>."
    )
    header = FileHeader(
        name=f"highalpha {database.name} aerodynamic model",
        authors=(Author(author, "highalpha"),),
        creation_date=date,
        version=f"{database.name} version {database.version}",
        description=" ".join(d if d.endswith(".") else d + "." for d in described),
        references=(database_ref, *references.values()),
        provenances=(export_provenance,),
    )
    # Definitions first, then the model is built once to order the variables by dependency and
    # to resolve the check cases' signals.
    draft = DaveMLModel(
        graph.variables,
        header=header,
        breakpoints=breakpoints,
        gridded_tables=tables.values(),
        functions=graph.functions,
        source=f"export of {database.name}",
    )
    ordered = [draft.variables[v] for v in draft.evaluation_order]
    shots = _check_cases(
        model, builder.record, draft.variables, check_cases, seed, tolerance, rate_limit
    )
    return DaveMLModel(
        ordered,
        header=header,
        breakpoints=breakpoints,
        gridded_tables=tables.values(),
        functions=graph.functions,
        check_cases=shots,
        source=f"export of {database.name}",
    )


def _exporter_version() -> str:

    return __version__


def export_database(
    source: Database | AeroModel | str | os.PathLike[str],
    path: str | os.PathLike[str],
    *,
    overwrite: bool = False,
    **options: Any,
) -> Path:
    """Write an aerodynamic database as one DAVE-ML file; returns the path.

    ``options`` are those of :func:`database_to_daveml`. An existing file is refused unless
    ``overwrite``; the file is written to a temporary name and renamed into place.
    """

    target = Path(path)
    if target.exists() and not overwrite:
        raise DaveMLExportError(f"{target}: already exists; refusing to overwrite it")
    if target.is_dir():
        raise DaveMLExportError(f"{target}: is a folder, not a file name")
    model = database_to_daveml(source, **options)
    text = daveml_string(model)
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = target.with_name(f".{target.name}.partial-{os.getpid()}")
    try:
        with open(staging, "w", encoding="utf-8", newline="\n") as handle:
            handle.write(text)
        os.replace(staging, target)
    except BaseException:
        staging.unlink(missing_ok=True)
        raise
    return target


# ---------------------------------------------------------------------------------------------
# Reading an export back
# ---------------------------------------------------------------------------------------------


def export_record(model: DaveMLModel) -> dict[str, Any] | None:
    """The export record of a file written by :func:`export_database`, or None for others.

    Raises
    ------
    DaveMLExportError
        If the file carries the highalpha export provenance but its record is unreadable.
    """
    for provenance in model.header.provenances:
        if provenance.prov_id != EXPORT_PROVENANCE_ID:
            continue
        text = provenance.description or ""
        marker = text.find(EXPORT_FORMAT)
        start = text.find("{", marker) if marker >= 0 else -1
        if start < 0:
            raise DaveMLExportError(
                f"{model.source}: provenance {EXPORT_PROVENANCE_ID!r} has no {EXPORT_FORMAT} record"
            )
        try:
            record = json.loads(text[start:])
        except json.JSONDecodeError as error:
            raise DaveMLExportError(
                f"{model.source}: the {EXPORT_FORMAT} record is not valid JSON ({error.msg} at "
                f"character {error.pos})"
            ) from None
        if not isinstance(record, dict) or record.get("format") != EXPORT_FORMAT:
            raise DaveMLExportError(f"{model.source}: the export record is not {EXPORT_FORMAT}")
        return record
    return None


def evaluate_exported(model: DaveMLModel, **inputs: Any) -> dict[str, dict[str, Any]]:
    """Evaluate an exported file like :meth:`AeroModel.evaluate`: totals and components.

    Inputs are given by build-up name; returns ``{"total": {CX: ...}, "components": {CX: {name:
    ...}}, "rates": {Omega: ...}}``.
    """
    record = export_record(model)
    if record is None:
        raise DaveMLExportError(f"{model.source}: not a highalpha export (no export record)")
    names = record["variables"]
    unknown = sorted(set(inputs) - set(names["inputs"]))
    if unknown:
        raise DaveMLExportError(f"{model.source}: unknown inputs {unknown}")
    values = model.evaluate({names["inputs"][k]: v for k, v in inputs.items()})
    components: dict[str, dict[str, Any]] = {c: {} for c in COEFFICIENTS}
    for key, var_id in names["components"].items():
        coefficient, name = key.split(".", 1)
        components[coefficient][name] = values[var_id]
    return {
        "total": {c: values[v] for c, v in names["totals"].items()},
        "components": components,
        "rates": {k: values[v] for k, v in names["rates"].items()},
    }
