"""The build-up definition: how each body-axis coefficient is summed from named components.

A build-up is data (``buildup.yaml`` in an aerodynamic database). Each component of a coefficient
names a table, the expressions that form the table's arguments from the inputs, and a factor::

    coefficients:
      Cl:
        - {name: basic, table: Cl_basic, args: [alpha, beta, dh]}
        - {name: aileron, table: dCl_da, args: [alpha, beta*sgn(da), abs(da)], factor: sgn(da)}
        - {name: rotary, table: Cl_rotary, args: [alpha, Omega_hat*sgn(beta), abs(beta)],
           factor: sgn(beta)}
        - {name: roll_damping, table: Clp, args: [alpha], factor: p_osc_hat}
      Cm:
        - {name: cg_transfer, factor: CZ * (xcg_ref - xcg)}   # no table: the factor alone

Names an expression can read: the inputs, the reference constants, the rate variables of
:mod:`highalpha.aero.rates`, the derived ``variables`` (in their order) and the total of another
coefficient (``CZ`` above), which is then evaluated first. :func:`compile_buildup` checks all of it
and turns it into the arrays the compiled kernel takes.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from highalpha.aero.kernel import MAX_INPUTS, PackedBuildUp, plan_blocks
from highalpha.aero.rates import RATE_METHODS, RATE_VARIABLES
from highalpha.expressions import ExpressionError, Program, ProgramBuilder, TextCompiler, names_in
from highalpha.jsonvalue import JsonValue
from highalpha.tables import Table, TablePacker

BUILDUP_FORMAT = "highalpha-buildup/1"
COEFFICIENTS = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")
RATE_INPUTS = ("alpha", "beta", "p", "q", "r", "V")


class BuildUpError(ValueError):
    """The build-up definition is inconsistent; the message names the coefficient/component."""


@dataclass(frozen=True)
class Input:
    """One model input: unit, declared range (outside it a slice is flagged) and default."""

    name: str
    unit: str
    low: float
    high: float
    default: float | None
    description: str


@dataclass(frozen=True)
class Component:
    """One named term of a coefficient: ``table(args) * factor`` (or the factor alone)."""

    coefficient: str
    name: str
    table: str | None
    args: tuple[str, ...]
    factor: str | None
    description: str

    @property
    def key(self) -> str:
        """``coefficient.name``, unique in the build-up."""
        return f"{self.coefficient}.{self.name}"


@dataclass(frozen=True)
class CompiledBuildUp:
    """A build-up checked against its tables, with the arrays for the kernel.

    ``program`` holds every table of the database (in ``table_names`` order) and the compiled
    expressions; ``build`` the rest of the build-up (:class:`~highalpha.aero.kernel.PackedBuildUp`).
    """

    inputs: tuple[Input, ...]
    components: tuple[Component, ...]  # in evaluation order
    coefficient_order: tuple[str, ...]
    reference: dict[str, float]
    rate_method: str
    program: Program
    build: PackedBuildUp
    table_names: tuple[str, ...]
    variable_names: tuple[str, ...]


def _where(coefficient: str, index: int, component: Mapping[str, JsonValue]) -> str:
    name = component.get("name", f"#{index}") if isinstance(component, Mapping) else f"#{index}"
    return f"build-up {coefficient}.{name}"


def parse_inputs(definition: Mapping[str, JsonValue]) -> tuple[Input, ...]:
    """The declared inputs of a build-up definition."""
    entries = definition.get("inputs")
    if not isinstance(entries, list) or not entries:
        raise BuildUpError("build-up: 'inputs' must be a non-empty list")
    inputs = []
    for entry in entries:
        try:
            low, high = (float(x) for x in entry.get("range", (-np.inf, np.inf)))
            default = entry.get("default")
            inputs.append(
                Input(
                    name=str(entry["name"]),
                    unit=str(entry.get("unit", "")),
                    low=low,
                    high=high,
                    default=None if default is None else float(default),
                    description=str(entry.get("description", "")),
                )
            )
        except (KeyError, TypeError, ValueError) as error:
            raise BuildUpError(f"build-up: malformed input {entry!r} ({error})") from None
    names = [i.name for i in inputs]
    missing = [n for n in RATE_INPUTS if n not in names]
    if missing:
        raise BuildUpError(f"build-up: inputs must include {missing}")
    if len(set(names)) != len(names):
        raise BuildUpError(f"build-up: repeated input in {names}")
    if len(inputs) > MAX_INPUTS:
        raise BuildUpError(f"build-up: at most {MAX_INPUTS} inputs")
    return tuple(inputs)


def parse_components(definition: Mapping[str, JsonValue]) -> dict[str, list[Component]]:
    """Components of each coefficient, in the order written."""
    coefficients = definition.get("coefficients")
    if not isinstance(coefficients, Mapping):
        raise BuildUpError("build-up: 'coefficients' must map coefficient names to components")
    unknown = set(coefficients) - set(COEFFICIENTS)
    if unknown:
        raise BuildUpError(f"build-up: unknown coefficient {sorted(unknown)} (use {COEFFICIENTS})")
    parsed: dict[str, list[Component]] = {}
    for coefficient in COEFFICIENTS:
        entries = coefficients.get(coefficient) or []
        seen: set[str] = set()
        parsed[coefficient] = []
        for index, entry in enumerate(entries):
            where = _where(coefficient, index, entry)
            if not isinstance(entry, Mapping) or "name" not in entry:
                raise BuildUpError(f"{where}: a component needs a name")
            name = str(entry["name"])
            if name in seen:
                raise BuildUpError(f"{where}: repeated component name")
            seen.add(name)
            table = entry.get("table")
            args = tuple(str(a) for a in entry.get("args", []))
            factor = entry.get("factor")
            if table is None and factor is None:
                raise BuildUpError(f"{where}: needs a table, a factor or both")
            if table is None and args:
                raise BuildUpError(f"{where}: args given without a table")
            parsed[coefficient].append(
                Component(
                    coefficient=coefficient,
                    name=name,
                    table=None if table is None else str(table),
                    args=args,
                    factor=None if factor is None else str(factor),
                    description=str(entry.get("description", "")),
                )
            )
    return parsed


def _names(text: str, where: str) -> set[str]:
    try:
        return names_in(text, where)
    except ExpressionError as error:
        raise BuildUpError(str(error)) from None


def _coefficient_order(components: Mapping[str, list[Component]]) -> tuple[str, ...]:
    """Coefficients ordered so that one whose factors read another's total comes after it."""
    needs = {
        c: {
            n
            for comp in comps
            for text in (comp.factor, *comp.args)
            if text is not None
            for n in _names(text, f"build-up {comp.key}")
            if n in COEFFICIENTS
        }
        for c, comps in components.items()
    }
    order: list[str] = []
    visiting: set[str] = set()

    def visit(coefficient: str) -> None:
        if coefficient in order:
            return
        if coefficient in visiting:
            raise BuildUpError(f"build-up: coefficient {coefficient} depends on its own total")
        visiting.add(coefficient)
        for other in sorted(needs[coefficient], key=COEFFICIENTS.index):
            visit(other)
        visiting.discard(coefficient)
        order.append(coefficient)

    for coefficient in COEFFICIENTS:
        visit(coefficient)
    return tuple(order)


def compile_buildup(
    definition: Mapping[str, JsonValue], tables: Mapping[str, Table]
) -> CompiledBuildUp:
    """Check a build-up definition against its tables and compile it for the kernel."""
    if definition.get("format") != BUILDUP_FORMAT:
        raise BuildUpError(f"build-up: 'format' must be {BUILDUP_FORMAT!r}")
    inputs = parse_inputs(definition)
    reference_entries = definition.get("reference", {})
    try:
        reference = {
            str(k): float(v["value"] if isinstance(v, Mapping) else v)
            for k, v in reference_entries.items()
        }
    except (TypeError, ValueError, KeyError) as error:
        raise BuildUpError(f"build-up: malformed reference values ({error})") from None
    for needed in ("b", "cbar"):
        if needed not in reference:
            raise BuildUpError(f"build-up: reference needs {needed!r}")
    rates = definition.get("rates", {}) or {}
    method = str(rates.get("method", "projection"))
    if method not in RATE_METHODS:
        raise BuildUpError(f"build-up: unknown rates.method {method!r} (use {list(RATE_METHODS)})")
    minimum_airspeed = float(rates.get("minimum_airspeed", 1.0))
    components = parse_components(definition)

    # Variable vector: inputs, reference constants, rate variables, derived variables, totals.
    names: list[str] = [i.name for i in inputs]
    reference_slot = len(names)
    names += list(reference)
    rate_slot = len(names)
    names += list(RATE_VARIABLES)
    derived = definition.get("variables", []) or []
    derived_names = [str(d.get("name")) for d in derived]
    names += derived_names
    total_slot = len(names)
    names += list(COEFFICIENTS)
    if len(set(names)) != len(names):
        repeated = sorted({n for n in names if names.count(n) > 1})
        raise BuildUpError(f"build-up: names used twice: {repeated}")

    packer = TablePacker()
    table_names = tuple(sorted(tables))
    table_index = {name: packer.add(tables[name]) for name in table_names}
    builder = ProgramBuilder(packer)
    # Derived variables may read only what comes before them; totals are for component factors.
    compiler = TextCompiler(builder, {n: k for k, n in enumerate(names[:total_slot])}, table_index)
    derived_expressions = []
    for k, entry in enumerate(derived):
        visible = {n: i for i, n in enumerate(names[: rate_slot + len(RATE_VARIABLES) + k])}
        compiler.variables = visible
        try:
            derived_expressions.append(
                compiler.compile(entry["expression"], f"build-up variable {derived_names[k]!r}")
            )
        except KeyError:
            raise BuildUpError(f"build-up variable {derived_names[k]!r}: no expression") from None
    compiler.variables = {n: k for k, n in enumerate(names)}
    order = _coefficient_order(components)

    ordered: list[Component] = []
    early_expressions: list[int] = []  # evaluated once per slice, before the components
    slot_keys: dict[tuple[int, int, int], int] = {}
    component_table, slot_start, component_slots, factors, owners = [], [], [], [], []
    late: list[int] = []
    for coefficient in order:
        for component in components[coefficient]:
            where = f"build-up {component.key}"
            ordered.append(component)
            owners.append(COEFFICIENTS.index(coefficient))
            slot_start.append(len(component_slots))
            if component.table is not None:
                if component.table not in tables:
                    raise BuildUpError(f"{where}: unknown table {component.table!r}")
                table = tables[component.table]
                if len(component.args) != table.ndim:
                    raise BuildUpError(
                        f"{where}: table {component.table!r} has {table.ndim} axes "
                        f"{table.variables}, got {len(component.args)} args"
                    )
                component_table.append(table_index[component.table])
                for arg, axis, policy in zip(
                    component.args, table.axes, table.out_of_range, strict=True
                ):
                    try:
                        expression = compiler.compile(arg, where)
                    except ExpressionError as error:
                        raise BuildUpError(str(error)) from None
                    if names_in(arg) & set(COEFFICIENTS):
                        raise BuildUpError(f"{where}: a table argument cannot read a total")
                    if expression not in early_expressions:
                        early_expressions.append(expression)
                    key = (expression, packer.add_breakpoints(axis.values, axis.name), policy.code)
                    slot_keys.setdefault(key, len(slot_keys))
                    component_slots.append(slot_keys[key])
            else:
                component_table.append(-1)
            if component.factor is None:
                factors.append(-1)
                late.append(0)
            else:
                try:
                    factor = compiler.compile(component.factor, where)
                except ExpressionError as error:
                    raise BuildUpError(str(error)) from None
                reads = names_in(component.factor) & set(COEFFICIENTS)
                if coefficient in reads:
                    raise BuildUpError(f"{where}: a factor cannot read its own coefficient total")
                factors.append(factor)
                # Factors that read another total wait for it; the rest are shared per slice.
                late.append(1 if reads else 0)
                if not reads and factor not in early_expressions:
                    early_expressions.append(factor)

    program = builder.pack()
    slots = sorted(slot_keys, key=slot_keys.get)
    name_index = {n: k for k, n in enumerate(names)}
    fields = {
        "n_variables": len(names),
        "n_expressions": builder.n_expressions,
        "input_low": np.array([i.low for i in inputs]),
        "input_high": np.array([i.high for i in inputs]),
        "reference_values": np.array(list(reference.values()) or [0.0]),
        "reference_slot": reference_slot,
        "rate_method": RATE_METHODS[method],
        "rate_input_slots": np.array([name_index[n] for n in RATE_INPUTS], dtype=np.int64),
        "rate_output_slot": rate_slot,
        "span": reference["b"],
        "chord": reference["cbar"],
        "minimum_airspeed": minimum_airspeed,
        "derived_slots": np.array([name_index[n] for n in derived_names], dtype=np.int64),
        "derived_expressions": np.array(derived_expressions, dtype=np.int64),
        "early_expressions": np.array(early_expressions, dtype=np.int64),
        "slot_argument": np.array([k[0] for k in slots], dtype=np.int64),
        "slot_set": np.array([k[1] for k in slots], dtype=np.int64),
        "slot_policy": np.array([k[2] for k in slots], dtype=np.int64),
        "component_table": np.array(component_table, dtype=np.int64),
        "component_slot_start": np.array(slot_start, dtype=np.int64),
        "component_slots": np.array(component_slots or [0], dtype=np.int64),
        "component_factor": np.array(factors, dtype=np.int64),
        "component_factor_late": np.array(late, dtype=np.int64),
        "component_coefficient": np.array(owners, dtype=np.int64),
        "total_slots": np.arange(total_slot, total_slot + 6, dtype=np.int64),
    }
    build = PackedBuildUp(**fields, **plan_blocks(program, fields))
    return CompiledBuildUp(
        inputs=inputs,
        components=tuple(ordered),
        coefficient_order=order,
        reference=reference,
        rate_method=method,
        program=program,
        build=build,
        table_names=table_names,
        variable_names=tuple(names),
    )
