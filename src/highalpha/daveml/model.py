"""An in-memory DAVE-ML model: variables, tables, functions, check data; vectorised evaluation.

A :class:`DaveMLModel` is built from plain definitions (as :func:`highalpha.daveml.read_daveml`
does from a file, or as an exporter does from the project's own database), checked once at
construction (undefined references, table sizes, cyclic definitions) and compiled into an
evaluation plan in dependency order. :meth:`DaveMLModel.evaluate` then runs the plan on numpy
arrays, so one call evaluates the model at any number of points.

How each variable gets its value (DAVE-ML 2.0):

- **input**: flagged ``<isInput/>``, or defined by nothing at all (no calculation, no function,
  no ``initialValue``; some NESC files rely on this, e.g. ``twostage_inertia.dml``). The caller
  supplies it; if not supplied, its ``initialValue`` is used, else evaluation fails.
- **constant**: an ``initialValue`` and no calculation or function.
- **calculation**: MathML content markup (``<calculation>``); it takes precedence over any
  ``initialValue`` (which DAVE-ML then means as an initial condition only).
- **function**: the ``dependentVarRef`` of a table ``<function>``.

Then ``minValue``/``maxValue``, if given, limit the value (the DTD: "a one- or two-sided limiter
downstream of any specified calculation, input signal, or initial value").
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from highalpha.daveml.checkdata import CheckCaseResult, Signal, SignalResult, StaticShot
from highalpha.daveml.errors import DaveMLError
from highalpha.daveml.functions import (
    BreakpointDef,
    Function,
    FunctionEvaluator,
    GriddedTableDef,
    UngriddedTableDef,
    build_evaluator,
)
from highalpha.daveml.mathml import Node, format_expression
from highalpha.daveml.metadata import FileHeader, Provenance, Uncertainty
from highalpha.daveml.units import conversion

if TYPE_CHECKING:
    from highalpha.tables import Table

__all__ = ["DaveMLModel", "VariableDef"]

Array = NDArray[np.float64]
Kind = Literal["input", "constant", "calculation", "function"]


class Evaluator(Protocol):
    """What :meth:`DaveMLModel.run_check_cases` evaluates with (:meth:`DaveMLModel.evaluate`)."""

    def __call__(
        self, inputs: Mapping[str, ArrayLike] | None = None, *, allow_overrides: bool = False
    ) -> dict[str, Array]: ...


@dataclass(frozen=True, eq=False)
class VariableDef:
    """A ``<variableDef>``: one signal of the model.

    Parameters
    ----------
    var_id
        Unique identifier, used by calculations (``<ci>``) and functions.
    name
        Name (the ``signalName`` of check data; often an AIAA standard name).
    units
        S-119 units string (``deg``, ``ft_s``, ``nd``...).
    calculation
        MathML expression defining the variable, if any.
    initial_value
        ``initialValue``: the value of a constant, or the default of an input.
    initial_value_text
        The ``initialValue`` text as written when it was not a plain number (see the parser).
    min_value, max_value
        Limits applied after the value is computed or supplied.
    """

    var_id: str
    name: str
    units: str = ""
    calculation: Node | None = None
    initial_value: float | None = None
    initial_value_text: str | None = None
    min_value: float | None = None
    max_value: float | None = None
    description: str | None = None
    is_input: bool = False
    is_control: bool = False
    is_disturbance: bool = False
    is_state: bool = False
    is_state_deriv: bool = False
    is_output: bool = False
    is_std_aiaa: bool = False
    axis_system: str | None = None
    sign: str | None = None
    alias: str | None = None
    symbol: str | None = None
    provenance: Provenance | None = None
    uncertainty: Uncertainty | None = None

    def __repr__(self) -> str:
        body = format_expression(self.calculation) if self.calculation is not None else None
        value = (
            f" = {body}"
            if body
            else (f" = {self.initial_value:g}" if self.initial_value is not None else "")
        )
        return f"VariableDef({self.var_id!r} [{self.units}]{value})"


@dataclass(frozen=True)
class _Step:
    var_id: str
    kind: Kind
    payload: object  # Node, FunctionEvaluator, float or None
    low: float | None
    high: float | None


class DaveMLModel:
    """A DAVE-ML model: definitions plus a compiled, vectorised evaluation plan.

    Parameters
    ----------
    variables
        The variable definitions, in file order (the order outputs are reported in).
    header
        File header (name, version, authors, references, history).
    breakpoints
        Breakpoint sets (``breakpointDef``).
    gridded_tables, ungridded_tables
        Tables defined at the top level (tables defined inside a function belong to it).
    functions
        Table lookup functions.
    check_cases
        Static check cases (``checkData``).
    check_provenance
        Provenance of the ``checkData`` element as a whole (deprecated by the standard).
    source
        Name of the file (or other origin) used in error messages.
    notes
        Remarks about the source that were accepted but are worth knowing (the reader fills this
        with the quirks it met); more are added while the model is checked.

    Raises
    ------
    DaveMLError
        If a reference is undefined, a variable is defined twice, a table's size does not match
        its breakpoints, or the definitions are cyclic.
    """

    def __init__(
        self,
        variables: Sequence[VariableDef],
        *,
        header: FileHeader | None = None,
        breakpoints: Iterable[BreakpointDef] = (),
        gridded_tables: Iterable[GriddedTableDef] = (),
        ungridded_tables: Iterable[UngriddedTableDef] = (),
        functions: Iterable[Function] = (),
        check_cases: Iterable[StaticShot] = (),
        check_provenance: Provenance | None = None,
        source: str = "<model>",
        notes: Iterable[str] = (),
    ) -> None:
        self.source = source
        self.header = header or FileHeader()
        self.notes: list[str] = list(notes)
        self.variables: dict[str, VariableDef] = self._unique(
            variables, "variableDef", lambda v: v.var_id
        )
        self.breakpoints: dict[str, BreakpointDef] = self._unique(
            breakpoints, "breakpointDef", lambda b: b.bp_id
        )
        self.gridded_tables: dict[str, GriddedTableDef] = self._unique(
            gridded_tables, "griddedTableDef", lambda t: t.gt_id
        )
        self.ungridded_tables: dict[str, UngriddedTableDef] = self._unique(
            ungridded_tables, "ungriddedTableDef", lambda t: t.ut_id
        )
        self.functions: tuple[Function, ...] = tuple(functions)
        self.check_cases: tuple[StaticShot, ...] = tuple(check_cases)
        self.check_provenance = check_provenance
        self._compile()

    # -- construction ------------------------------------------------------------------------
    def _fail(self, message: str, element: str = "", ident: str | None = None) -> DaveMLError:
        return DaveMLError(message, self.source, element, ident)

    def _unique(self, items, element, key) -> dict:
        result: dict = {}
        for item in items:
            ident = key(item)
            if not ident:
                raise self._fail("missing identifier", element)
            if ident in result:
                raise self._fail("defined more than once", element, ident)
            result[ident] = item
        return result

    def _compile(self) -> None:
        variables = self.variables
        for variable in variables.values():
            if variable.calculation is not None:
                for name in sorted(variable.calculation.variables()):
                    if name not in variables:
                        raise self._fail(
                            f"calculation refers to undefined variable {name!r}",
                            "variableDef",
                            variable.var_id,
                        )
            for limit in (variable.min_value, variable.max_value):
                if limit is not None and math.isnan(limit):
                    raise self._fail(
                        "minValue/maxValue is not a number", "variableDef", variable.var_id
                    )
            if (
                variable.min_value is not None
                and variable.max_value is not None
                and variable.min_value > variable.max_value
            ):
                raise self._fail(
                    f"minValue {variable.min_value:g} is above maxValue {variable.max_value:g}",
                    "variableDef",
                    variable.var_id,
                )

        # Functions: references, tables, one definition per variable.
        evaluators: dict[str, FunctionEvaluator] = {}
        for function in self.functions:
            for iv in function.independents:
                if iv.var_id not in variables:
                    raise self._fail(
                        f"independent variable {iv.var_id!r} is not defined",
                        "function",
                        function.name,
                    )
            output = function.dependent.var_id
            if output not in variables:
                raise self._fail(
                    f"dependent variable {output!r} is not defined", "function", function.name
                )
            if output in evaluators:
                other = evaluators[output].function.name
                raise self._fail(
                    f"variable {output!r} is already the output of function {other!r}",
                    "function",
                    function.name,
                )
            if variables[output].calculation is not None:
                raise self._fail(
                    f"variable {output!r} has a calculation and is also a function output",
                    "function",
                    function.name,
                )
            table = function.table
            if table is not None and not function.table_inline:
                # A referenced (not inline) table must be one of the model's own, so that
                # writing the model out gives a griddedTableRef/ungriddedTableRef that resolves.
                registry = (
                    self.gridded_tables
                    if isinstance(table, GriddedTableDef)
                    else self.ungridded_tables
                )
                ident = table.gt_id if isinstance(table, GriddedTableDef) else table.ut_id
                if registry.get(ident) is not table:  # type: ignore[arg-type]
                    raise self._fail(
                        f"refers to table {ident!r}, which is not among the model's tables "
                        "(pass it in gridded_tables/ungridded_tables or set table_inline)",
                        "function",
                        function.name,
                    )
            evaluators[output] = build_evaluator(function, self.breakpoints, self._fail)

        # How each variable is defined, and what it depends on.
        steps: dict[str, _Step] = {}
        depends: dict[str, frozenset[str]] = {}
        for var_id, variable in variables.items():
            kind: Kind
            payload: object
            if var_id in evaluators:
                kind, payload = "function", evaluators[var_id]
                depends[var_id] = frozenset(evaluators[var_id].inputs)
                if variable.initial_value is not None:
                    self._note(
                        f"variable {var_id!r}: initialValue ignored, function "
                        f"{evaluators[var_id].function.name!r} defines it"
                    )
            elif variable.calculation is not None:
                kind, payload = "calculation", variable.calculation
                depends[var_id] = variable.calculation.variables()
                if variable.initial_value is not None:
                    self._note(
                        f"variable {var_id!r}: initialValue ignored, the calculation defines it"
                    )
            elif variable.initial_value is not None and not variable.is_input:
                kind, payload = "constant", variable.initial_value
                depends[var_id] = frozenset()
            else:
                kind, payload = "input", variable.initial_value
                depends[var_id] = frozenset()
                if not variable.is_input:
                    self._note(
                        f"variable {var_id!r}: treated as an input (defined by nothing, no isInput)"
                    )
            if kind != "input" and variable.is_input:
                self._note(
                    f"variable {var_id!r}: isInput, but also defined by a {kind}; "
                    "a supplied value overrides it"
                )
            steps[var_id] = _Step(var_id, kind, payload, variable.min_value, variable.max_value)
        self._inputs = tuple(
            v for v, s in steps.items() if s.kind == "input" or variables[v].is_input
        )
        self._plan = tuple(steps[v] for v in self._topological_order(depends))
        self._evaluators = evaluators
        self._resolve_check_cases()

    def _note(self, text: str) -> None:
        if text not in self.notes:
            self.notes.append(text)

    def _topological_order(self, depends: Mapping[str, frozenset[str]]) -> list[str]:
        """Kahn's algorithm, ties broken by file order so plans are reproducible."""
        order_index = {v: i for i, v in enumerate(self.variables)}
        users: dict[str, list[str]] = {v: [] for v in depends}
        waiting = {v: len(d) for v, d in depends.items()}
        for var_id, needs in depends.items():
            for need in needs:
                users[need].append(var_id)
        order: list[str] = []
        heap = [(order_index[v], v) for v, n in waiting.items() if n == 0]
        heapq.heapify(heap)
        while heap:
            _, var_id = heapq.heappop(heap)
            order.append(var_id)
            for user in users[var_id]:
                waiting[user] -= 1
                if waiting[user] == 0:
                    heapq.heappush(heap, (order_index[user], user))
        if len(order) != len(depends):
            cycle = self._find_cycle(depends, set(depends) - set(order))
            raise self._fail("cyclic definition " + " -> ".join(cycle), "variableDef", cycle[0])
        return order

    @staticmethod
    def _find_cycle(depends: Mapping[str, frozenset[str]], remaining: set[str]) -> list[str]:
        # Every remaining variable depends on another remaining one; walk until one repeats.
        start = min(remaining)
        path = [start]
        seen = {start: 0}
        current = start
        while True:
            current = min(d for d in depends[current] if d in remaining)
            if current in seen:
                return [*path[seen[current] :], current]
            seen[current] = len(path)
            path.append(current)

    def _resolve_check_cases(self) -> None:
        by_name: dict[str, str] = {}
        for var_id, variable in self.variables.items():
            by_name.setdefault(variable.name, var_id)
        names = [v.name for v in self.variables.values()]
        duplicates = {n for n in names if names.count(n) > 1}
        self._check_ids: list[tuple[list[str], list[str], list[str]]] = []
        for shot in self.check_cases:
            resolved = []
            for group, label in (
                (shot.inputs, "checkInputs"),
                (shot.internals, "internalValues"),
                (shot.outputs, "checkOutputs"),
            ):
                ids = []
                for signal in group:
                    var_id = self._signal_var_id(shot, signal, label, by_name, duplicates)
                    # Checked now so incompatible units fail when the model is read.
                    self._units_pair(shot, signal, var_id)
                    ids.append(var_id)
                    if label == "checkOutputs" and signal.tol is None:
                        raise self._fail(
                            f"check output {signal.label!r} has no <tol>", "staticShot", shot.name
                        )
                resolved.append(ids)
            self._check_ids.append((resolved[0], resolved[1], resolved[2]))

    def _signal_var_id(
        self,
        shot: StaticShot,
        signal: Signal,
        group: str,
        by_name: Mapping[str, str],
        duplicates: set[str],
    ) -> str:
        if signal.name is not None:
            if signal.name in duplicates:
                raise self._fail(
                    f"{group} signal {signal.name!r} matches several variables by name",
                    "staticShot",
                    shot.name,
                )
            if signal.name in by_name:
                return by_name[signal.name]
            if signal.name in self.variables:
                self._note(
                    f"check case {shot.name!r}: signal {signal.name!r} matched by varID, not name"
                )
                return signal.name
        elif signal.var_id is not None and signal.var_id in self.variables:
            return signal.var_id
        raise self._fail(
            f"{group} signal {signal.label!r} is not a variable of the model",
            "staticShot",
            shot.name,
        )

    # -- description -------------------------------------------------------------------------
    @property
    def name(self) -> str:
        """The file header's name (or the source if it has none)."""
        return self.header.name or self.source

    @property
    def inputs(self) -> tuple[str, ...]:
        """varIDs the caller may (and, without an initialValue, must) supply, in file order."""
        return self._inputs

    @property
    def outputs(self) -> tuple[str, ...]:
        """varIDs flagged ``<isOutput/>``, in file order."""
        return tuple(v for v, d in self.variables.items() if d.is_output)

    @property
    def evaluation_order(self) -> tuple[str, ...]:
        """varIDs in the order they are computed (dependencies first)."""
        return tuple(step.var_id for step in self._plan)

    def kind(self, var_id: str) -> Kind:
        """How a variable is defined: input, constant, calculation or function."""
        for step in self._plan:
            if step.var_id == var_id:
                return step.kind
        raise self._fail(f"no variable {var_id!r}")

    def table_of(self, var_id: str) -> Table:
        """The :class:`highalpha.tables.Table` behind the gridded function defining ``var_id``.

        Its axes are the function's breakpoint sets (named by bpID, variables named by varID)
        and its values the data table. Evaluating the DAVE-ML function also applies the
        independentVarRef ``min``/``max``, one-sided extrapolation and the floor/ceiling/discrete
        modes, which a bare table lookup does not.
        """
        evaluator = self._evaluators.get(var_id)
        if evaluator is None or evaluator.table is None:
            raise self._fail(f"{var_id!r} is not the output of a gridded function")
        return evaluator.table

    def var_id_of(self, name: str) -> str:
        """varID of the variable with this name (the ``signalName`` of check data)."""
        matches = [v for v, d in self.variables.items() if d.name == name]
        if len(matches) != 1:
            found = "no" if not matches else "several"
            raise self._fail(f"{found} variables named {name!r}")
        return matches[0]

    def __repr__(self) -> str:
        return (
            f"DaveMLModel({self.name!r}: {len(self.variables)} variables, "
            f"{len(self.inputs)} inputs, {len(self.outputs)} outputs, {len(self.functions)} "
            f"functions, {len(self.check_cases)} check cases)"
        )

    # -- evaluation --------------------------------------------------------------------------
    def evaluate(
        self, inputs: Mapping[str, ArrayLike] | None = None, *, allow_overrides: bool = False
    ) -> dict[str, Array]:
        """Evaluate every variable at the points given by ``inputs`` (vectorised).

        Parameters
        ----------
        inputs
            Input values by varID: scalars or arrays that broadcast together. Inputs not given
            take their ``initialValue``.
        allow_overrides
            Also accept values for variables that are not inputs; a value given replaces the
            variable's calculation, constant or table (its limits still apply).

        Returns
        -------
        dict
            Every variable (inputs, intermediates, outputs) by varID, as float64 arrays of the
            broadcast shape of the inputs, in file order.

        Raises
        ------
        DaveMLError
            For an unknown varID, a value for a non-input (unless ``allow_overrides``), a
            missing input without ``initialValue``, or inputs that do not broadcast.
        """
        given: dict[str, Array] = {}
        for key, value in (inputs or {}).items():
            if key not in self.variables:
                raise self._fail(f"evaluate: {key!r} is not a variable of the model")
            if key not in self._inputs and not allow_overrides:
                raise self._fail(
                    f"evaluate: {key!r} is not an input (it is a {self.kind(key)}); "
                    "use allow_overrides=True to replace it"
                )
            given[key] = np.asarray(value, dtype=np.float64)
        try:
            shape = np.broadcast_shapes(*(a.shape for a in given.values()))
        except ValueError:
            shapes = ", ".join(f"{k}{a.shape}" for k, a in given.items())
            raise self._fail(f"evaluate: input shapes do not broadcast ({shapes})") from None
        env: dict[str, Array] = {}
        # Vectorised piecewise evaluates every branch everywhere; a branch that divides by zero
        # where it is not selected must not warn. Genuine results still carry inf/NaN.
        with np.errstate(all="ignore"):
            for step in self._plan:
                value = given.get(step.var_id)
                if value is None:
                    value = self._step_value(step, env)
                if step.low is not None:
                    value = np.maximum(value, step.low)
                if step.high is not None:
                    value = np.minimum(value, step.high)
                env[step.var_id] = np.asarray(value, dtype=np.float64)
        return {v: np.array(np.broadcast_to(env[v], shape)) for v in self.variables}

    def _step_value(self, step: _Step, env: Mapping[str, Array]) -> Array:
        if step.kind == "calculation":
            return step.payload.evaluate(env)  # type: ignore[union-attr]
        if step.kind == "function":
            return step.payload(env)  # type: ignore[operator]
        if step.payload is None:
            raise self._fail(f"evaluate: missing input {step.var_id!r} (it has no initialValue)")
        return np.asarray(step.payload, dtype=np.float64)

    # -- check data --------------------------------------------------------------------------
    def run_check_cases(self, evaluate: Evaluator | None = None) -> list[CheckCaseResult]:
        """Run every embedded static check case; one result per case, in file order.

        Inputs are converted from the signal's units to the variable's, and computed outputs to
        the signal's units, when the two differ (see :mod:`highalpha.daveml.units`). A check input
        that is not an input of the model overrides that variable. ``evaluate`` is the evaluator
        (signature of :meth:`evaluate`; this model's by default, or a compiled twin's).
        """
        evaluate = self.evaluate if evaluate is None else evaluate
        results = []
        for shot, (input_ids, internal_ids, output_ids) in zip(
            self.check_cases, self._check_ids, strict=True
        ):
            values = {}
            for signal, var_id in zip(shot.inputs, input_ids, strict=True):
                values[var_id] = self._to_model_units(shot, signal, var_id, signal.value)
            computed = evaluate(values, allow_overrides=True)
            outputs = tuple(
                SignalResult(
                    var_id,
                    signal.label,
                    signal.value,
                    self._from_model_units(shot, signal, var_id, float(computed[var_id])),
                    signal.tol,
                )
                for signal, var_id in zip(shot.outputs, output_ids, strict=True)
            )
            internals = tuple(
                SignalResult(var_id, signal.label, signal.value, float(computed[var_id]), None)
                for signal, var_id in zip(shot.internals, internal_ids, strict=True)
            )
            results.append(CheckCaseResult(shot.name, outputs, internals))
        return results

    def _units_pair(self, shot: StaticShot, signal: Signal, var_id: str) -> tuple[float, float]:
        model_units = self.variables[var_id].units
        if signal.units is None or signal.units.strip() == model_units.strip():
            return 1.0, 0.0
        try:
            return conversion(signal.units, model_units)
        except DaveMLError as error:
            raise self._fail(
                f"signal {signal.label!r}: {error.detail}", "staticShot", shot.name
            ) from None

    def _to_model_units(self, shot: StaticShot, signal: Signal, var_id: str, value: float) -> float:
        scale, offset = self._units_pair(shot, signal, var_id)
        return scale * value + offset

    def _from_model_units(
        self, shot: StaticShot, signal: Signal, var_id: str, value: float
    ) -> float:
        scale, offset = self._units_pair(shot, signal, var_id)
        return (value - offset) / scale
