"""A DAVE-ML model compiled to flat arrays and evaluated by the one expression evaluator.

:class:`~highalpha.daveml.model.DaveMLModel` evaluates with numpy, which is right for many points
at once but costs tens of microseconds per call in Python overhead: far too slow inside a
simulation step that evaluates the F-16 aero, propulsion and control models four times per RK4
step. :func:`compile_model` lowers the model into a program of the one expression language
(:mod:`highalpha.expressions`) and a plan:

- every variable gets a **slot** in a float64 vector (file order, ``CompiledModel.slot``);
- every ``<calculation>`` becomes an expression: MathML operators map onto the language's
  operations, and ``piecewise`` onto conditional jumps, so it evaluates only the branch it
  selects;
- every table ``<function>`` becomes an expression too: the independent variables, each limited
  by its ``independentVarRef`` ``min``/``max`` (``MAX``/``MIN`` with constants), then held on the
  side it does not extrapolate or snapped onto its breakpoints (``SNAP_FLOOR``, ``_CEILING``,
  ``_DISCRETE``), then one ``LOOKUP`` of the table, which the program's table set holds
  (:mod:`highalpha.tables`);
- the plan is a list of **steps** (slot, expression or none for an input, minValue, maxValue) in
  dependency order.

:func:`evaluate_code` runs the steps on a value vector in place with the stack machine
:func:`highalpha.expressions.run_stack` inlined: it allocates nothing, so a compiled simulation
step can call it. It takes plain arrays and is not inlined into its callers: the call is cheap,
while inlining it into the NESC vehicle step (three models) would compile the evaluator three
more times. :class:`Code` is the program with the plan after it, in two flat arrays. The caller
writes the inputs into their slots first (:meth:`CompiledModel.initial_values` gives a vector
holding every ``initialValue``), and a ``given`` mask marks slots whose supplied value replaces
their definition (overrides, as ``DaveMLModel.evaluate(..., allow_overrides=True)``; all false in
a simulation).

Semantics are those of :mod:`highalpha.daveml.model`, :mod:`~highalpha.daveml.mathml` and
:mod:`~highalpha.daveml.functions` (same operators, NaN propagation through ``min``/``max`` and
limits, truth = non-zero and not NaN, ``quotient`` truncating toward zero, first true piece of a
``piecewise``, ``independentVarRef`` min/max before one-sided extrapolation holds); the values
agree with the numpy evaluator to round-off (the tests require 1e-12, relative to the value's
magnitude when it exceeds 1), not bit for bit, because transcendental functions and one-
dimensional ungridded interpolation (``numpy.interp``) differ in the last bits.

Not compiled: ungridded tables of two or more dimensions (scipy Delaunay interpolation in the
numpy evaluator); :func:`compile_model` refuses them with a :class:`CompileError`. One-dimensional
ungridded tables are compiled (as a clamped 1-D table, like ``numpy.interp``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from highalpha.daveml.checkdata import CheckCaseResult
from highalpha.daveml.errors import DaveMLError
from highalpha.daveml.functions import Function, GriddedTableDef, UngriddedTableDef
from highalpha.daveml.mathml import CONSTANTS, Apply, Constant, Identifier, Node, Number, Piecewise
from highalpha.daveml.model import DaveMLModel
from highalpha.expressions import (
    PROGRAM_HEADER_END,
    ProgramBuilder,
    program_scratch,
    run_stack,
)
from highalpha.expressions import opcodes as op
from highalpha.tables import MAX_DIMENSIONS, Breakpoints, FlatArrays, Table

__all__ = [
    "Code",
    "CompileError",
    "CompiledModel",
    "compile_model",
    "evaluate_code",
    "evaluate_points",
    "make_workspace",
]

Array = NDArray[np.float64]

_UNARY = {
    "abs": op.ABS,
    "floor": op.FLOOR,
    "ceiling": op.CEIL,
    "exp": op.EXP,
    "ln": op.LN,
    "sin": op.SIN,
    "cos": op.COS,
    "tan": op.TAN,
    "sec": op.SEC,
    "csc": op.CSC,
    "cot": op.COT,
    "sinh": op.SINH,
    "cosh": op.COSH,
    "tanh": op.TANH,
    "arcsin": op.ASIN,
    "arccos": op.ACOS,
    "arcsinh": op.ASINH,
    "arccosh": op.ACOSH,
    "arctanh": op.ATANH,
    "not": op.NOT,
}
_BINARY = {"divide": op.DIVIDE, "power": op.POWER, "quotient": op.QUOTIENT, "rem": op.REM}
_BINARY |= {"atan2": op.ATAN2}
# n-ary operators folded left, as functools.reduce does in the numpy evaluator.
_FOLDED = {"plus": op.ADD, "times": op.MULTIPLY, "min": op.MIN, "max": op.MAX}
_FOLDED |= {"and": op.AND, "or": op.OR, "xor": op.XOR}
_RELATIONAL = {"lt": op.LT, "gt": op.GT, "leq": op.LEQ, "geq": op.GEQ, "eq": op.EQ}
_RELATIONAL |= {"neq": op.NEQ}
_SNAP = {"floor": op.SNAP_FLOOR, "ceiling": op.SNAP_CEILING, "discrete": op.SNAP_DISCRETE}

# The plan's header, after the program's: counts, then section offsets (ints, then floats).
D_N_STEPS = PROGRAM_HEADER_END
D_N_VARIABLES = PROGRAM_HEADER_END + 1
D_STEP_SLOT = PROGRAM_HEADER_END + 2
D_STEP_EXPRESSION = PROGRAM_HEADER_END + 3  # -1: an input (its value is given)
D_STEP_LOW = PROGRAM_HEADER_END + 4  # float offsets: minValue (-inf if none) ...
D_STEP_HIGH = PROGRAM_HEADER_END + 5  # ... and maxValue (+inf if none)
_HEADER_SIZE = PROGRAM_HEADER_END + 6


class CompileError(DaveMLError):
    """The model uses a feature the compiled kernel does not implement."""


class Code(NamedTuple):
    """A compiled model as two flat arrays: the program (tables, expressions) and the plan.

    What :func:`evaluate_code` reads. Two plain arrays rather than a tuple of many: numba
    reference-counts the arrays of a tuple it unpacks, which in a loop over the steps costs more
    than the evaluation.
    """

    ints: np.ndarray
    floats: np.ndarray


# --- The kernel ------------------------------------------------------------------------------


def make_workspace(code: Code) -> tuple[np.ndarray, np.ndarray]:
    """Scratch arrays for :func:`evaluate_code`: (floats: lookup scratch and stack; ints)."""
    return program_scratch(code.ints)


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def evaluate_code(ints, floats, values, given, scratch, index_scratch):
    """Evaluate every variable of a compiled model in place (allocation-free, and compiled
    without reference counting: a simulation calls it at every RK stage).

    Parameters
    ----------
    ints, floats : numpy.ndarray
        :attr:`CompiledModel.code` (a :class:`Code`).
    values : numpy.ndarray
        One float64 per slot. Inputs (and overridden variables) hold their values on entry;
        every other slot is overwritten. Limits (minValue/maxValue) are applied to every slot,
        inputs included, as the numpy evaluator does.
    given : numpy.ndarray
        One boolean per slot: True where the value on entry replaces the variable's definition
        (an override). Inputs are always taken from ``values``.
    scratch, index_scratch : numpy.ndarray
        From :func:`make_workspace`.
    """
    o_slot = ints[D_STEP_SLOT]
    o_expression = ints[D_STEP_EXPRESSION]
    o_low = ints[D_STEP_LOW]
    o_high = ints[D_STEP_HIGH]
    for step in range(ints[D_N_STEPS]):
        slot = ints[o_slot + step]
        expression = ints[o_expression + step]
        if expression >= 0 and not given[slot]:
            values[slot], _ = run_stack(ints, floats, expression, values, scratch, index_scratch)
        x = values[slot]
        if x < floats[o_low + step]:
            values[slot] = floats[o_low + step]
        elif x > floats[o_high + step]:
            values[slot] = floats[o_high + step]


@numba.njit(cache=True, error_model="numpy")
def evaluate_points(ints, floats, points, given, scratch, index_scratch):
    """Evaluate the model at many points: ``points`` is ``(n_points, n_variables)``, in place."""
    for k in range(points.shape[0]):
        evaluate_code(ints, floats, points[k], given, scratch, index_scratch)


# --- Compilation -------------------------------------------------------------------------------


class _Lowering:
    """Emits the MathML of the model's calculations into a program."""

    def __init__(
        self, builder: ProgramBuilder, slots: Mapping[str, int], fail: Callable[[str], Exception]
    ) -> None:
        self.builder = builder
        self.slots = slots
        self.fail = fail

    def compile(self, node: Node, where: str) -> int:
        """Compile one expression; returns its index."""
        self.builder.begin()
        self._node(node, where)
        return self.builder.end()

    def _node(self, node: Node, where: str) -> None:
        builder = self.builder
        if isinstance(node, Number):
            builder.constant(node.value)
        elif isinstance(node, Constant):
            builder.constant(CONSTANTS[node.name])
        elif isinstance(node, Identifier):
            if node.name not in self.slots:
                raise self.fail(f"{where}: unknown variable {node.name!r}")
            builder.variable(self.slots[node.name])
        elif isinstance(node, Piecewise):
            self._piecewise(node, where)
        elif isinstance(node, Apply):
            self._apply(node, where)
        else:
            raise self.fail(f"{where}: cannot compile {type(node).__name__}")

    def _apply(self, node: Apply, where: str) -> None:
        builder = self.builder
        name = node.operator
        arguments = node.arguments
        qualifiers = dict(node.qualifiers)
        count = len(arguments)
        if name == "minus":
            for argument in arguments:
                self._node(argument, where)
            builder.operation(op.NEGATE if count == 1 else op.SUBTRACT)
        elif name in _FOLDED:
            self._node(arguments[0], where)
            if count == 1 and name in ("and", "or", "xor"):
                builder.operation(op.TRUTH)  # a one-argument logical operator returns a flag
            for argument in arguments[1:]:
                self._node(argument, where)
                builder.operation(_FOLDED[name])
        elif name in _RELATIONAL:
            for argument in arguments:
                self._node(argument, where)
            builder.operation(_RELATIONAL[name], count)
        elif name in _UNARY:
            self._node(arguments[0], where)
            builder.operation(_UNARY[name])
        elif name in _BINARY:
            for argument in arguments:
                self._node(argument, where)
            builder.operation(_BINARY[name])
        elif name == "arctan":
            for argument in arguments:
                self._node(argument, where)
            builder.operation(op.ATAN if count == 1 else op.ATAN2)
        elif name == "root":
            self._node(arguments[0], where)
            if "degree" in qualifiers:
                self._node(qualifiers["degree"], where)
                builder.operation(op.ROOT)
            else:
                builder.operation(op.SQRT)
        elif name == "log":
            self._node(arguments[0], where)
            if "logbase" in qualifiers:
                self._node(qualifiers["logbase"], where)
                builder.operation(op.LOG_BASE)
            else:
                builder.operation(op.LOG10)
        else:
            raise self.fail(f"{where}: operator {name!r} is not supported by the compiled kernel")

    def _piecewise(self, node: Piecewise, where: str) -> None:
        # cond_1; JUMP_IF_FALSE next_1; value_1; JUMP end; next_1: cond_2 ... otherwise; end:
        builder = self.builder
        to_end = []
        for value, condition in node.pieces:
            self._node(condition, where)
            skip = builder.branch_if_false()
            self._node(value, where)
            to_end.append(builder.jump())
            builder.land(skip)
        if node.otherwise is not None:
            self._node(node.otherwise, where)
        else:
            builder.constant(np.nan)  # MathML: undefined
        for jump in to_end:
            builder.land(jump)


def _function_axes(model: DaveMLModel, function: Function) -> list[np.ndarray]:
    """The breakpoint values of each independent variable (as written, before any padding)."""
    table = function.table
    if isinstance(table, GriddedTableDef):
        return [model.breakpoints[bp].values for bp in table.breakpoint_ids]
    return [np.asarray(iv.points, dtype=np.float64) for iv in function.independents]


class CompiledModel:
    """A :class:`DaveMLModel` compiled for :func:`evaluate_code` (see the module docstring).

    Parameters
    ----------
    model
        The model to compile.

    Raises
    ------
    CompileError
        If the model uses an ungridded table of two or more dimensions, a function of more than
        :data:`~highalpha.tables.MAX_DIMENSIONS` variables, or an operator the kernel lacks.
    """

    def __init__(self, model: DaveMLModel) -> None:
        self.model = model
        self.var_ids: tuple[str, ...] = tuple(model.variables)
        self.slots: dict[str, int] = {v: i for i, v in enumerate(self.var_ids)}
        self._builder = ProgramBuilder()
        self._lowering = _Lowering(self._builder, self.slots, self._fail)
        self._functions = {f.dependent.var_id: f for f in model.functions}
        self._steps = [self._step(var_id) for var_id in model.evaluation_order]
        self.code = self._pack()
        defaults = np.zeros(len(self.var_ids))
        self._missing_inputs: list[str] = []
        for var_id in model.inputs:
            value = model.variables[var_id].initial_value
            if value is None:
                self._missing_inputs.append(var_id)
                defaults[self.slots[var_id]] = np.nan
            else:
                defaults[self.slots[var_id]] = value
        defaults.setflags(write=False)
        self._defaults = defaults

    def _fail(self, message: str) -> CompileError:
        return CompileError(message, self.model.source)

    def _step(self, var_id: str) -> tuple[int, int, float, float]:
        """(slot, expression or -1, minValue, maxValue) of one variable."""
        model = self.model
        variable = model.variables[var_id]
        low = -np.inf if variable.min_value is None else float(variable.min_value)
        high = np.inf if variable.max_value is None else float(variable.max_value)
        slot = self.slots[var_id]
        kind = model.kind(var_id)
        if kind == "input":
            return slot, -1, low, high
        builder = self._builder
        if kind == "constant":
            builder.begin()
            builder.constant(float(variable.initial_value))
            return slot, builder.end(), low, high
        if kind == "calculation":
            return (
                slot,
                self._lowering.compile(variable.calculation, f"variable {var_id!r}"),
                low,
                high,
            )
        return slot, self._function(self._functions[var_id]), low, high

    def _function(self, function: Function) -> int:
        """The expression of a table function: limited and snapped coordinates, one lookup."""
        ndim = len(function.independents)
        if ndim > MAX_DIMENSIONS:
            raise self._fail(
                f"function {function.name!r} has {ndim} independent variables; the "
                f"compiled kernel takes at most {MAX_DIMENSIONS}"
            )
        builder = self._builder
        tables = builder.tables
        table = function.table
        if isinstance(table, UngriddedTableDef):
            if ndim != 1:
                raise self._fail(
                    f"function {function.name!r}: ungridded tables of {ndim} dimensions are not "
                    "supported by the compiled kernel (only one-dimensional ones)"
                )
            points = np.asarray(table.points, dtype=np.float64)
            order = np.argsort(points[:, 0], kind="stable")
            name = table.ut_id or function.name
            # numpy.interp holds the end values: a clamped 1-D table.
            index = tables.add(
                Table(name, [Breakpoints(f"{name}:x", points[order, 0])], points[order, 1])
            )
            axes = [None]
        else:
            index = tables.add(self.model.table_of(function.dependent.var_id))
            axes = _function_axes(self.model, function)
        builder.begin()
        for iv, points in zip(function.independents, axes, strict=True):
            builder.variable(self.slots[iv.var_id])
            if iv.min is not None:
                builder.constant(float(iv.min))
                builder.operation(op.MAX)
            if iv.max is not None:
                builder.constant(float(iv.max))
                builder.operation(op.MIN)
            if points is None:
                continue
            if iv.interpolate != "linear":
                builder.snap(_SNAP[iv.interpolate], tables.add_breakpoints(points))
                continue
            # The table extrapolates both sides of an extrapolating axis: hold the side DAVE-ML
            # does not extrapolate. A holding axis needs nothing unless it was padded from one
            # breakpoint (the table then interpolates between equal values: hold it exactly).
            if iv.extrapolate == "max" or (iv.extrapolate == "neither" and points.size == 1):
                builder.constant(float(points[0]))
                builder.operation(op.MAX)
            if iv.extrapolate == "min" or (iv.extrapolate == "neither" and points.size == 1):
                builder.constant(float(points[-1]))
                builder.operation(op.MIN)
        builder.lookup(index)
        return builder.end()

    def _pack(self) -> Code:
        flat = FlatArrays(_HEADER_SIZE)
        self._builder.write(flat)
        steps = self._steps
        flat.set(D_N_STEPS, len(steps))
        flat.set(D_N_VARIABLES, len(self.var_ids))
        flat.int_section(D_STEP_SLOT, [s[0] for s in steps])
        flat.int_section(D_STEP_EXPRESSION, [s[1] for s in steps])
        flat.float_section(D_STEP_LOW, [s[2] for s in steps])
        flat.float_section(D_STEP_HIGH, [s[3] for s in steps])
        return Code(*flat.finish())

    # -- evaluation ------------------------------------------------------------------------
    def slot(self, var_id: str) -> int:
        """Slot (index in the value vector) of a variable."""
        try:
            return self.slots[var_id]
        except KeyError:
            raise DaveMLError(f"no variable {var_id!r}", self.model.source) from None

    def without_limits(self, var_id: str) -> None:
        """Stop applying the minValue/maxValue of ``var_id`` (a case that ignores a limiter)."""
        slot = self.slot(var_id)
        self._steps = [
            (s, e, -np.inf, np.inf) if s == slot else (s, e, low, high)
            for s, e, low, high in self._steps
        ]
        self.code = self._pack()

    def initial_values(self) -> Array:
        """A fresh value vector holding every input's ``initialValue`` (NaN where it has none)."""
        return self._defaults.copy()

    def evaluate(
        self, inputs: Mapping[str, ArrayLike] | None = None, *, allow_overrides: bool = False
    ) -> dict[str, Array]:
        """Evaluate every variable at the points given (compiled twin of ``DaveMLModel.evaluate``).

        Parameters and return value as :meth:`highalpha.daveml.DaveMLModel.evaluate`.
        """
        model = self.model
        given_values: dict[str, Array] = {}
        for key, value in (inputs or {}).items():
            if key not in self.slots:
                raise DaveMLError(f"evaluate: {key!r} is not a variable of the model", model.source)
            if key not in model.inputs and not allow_overrides:
                raise DaveMLError(
                    f"evaluate: {key!r} is not an input (it is a {model.kind(key)}); "
                    "use allow_overrides=True to replace it",
                    model.source,
                )
            given_values[key] = np.asarray(value, dtype=np.float64)
        for var_id in self._missing_inputs:
            if var_id not in given_values:
                raise DaveMLError(
                    f"evaluate: missing input {var_id!r} (it has no initialValue)", model.source
                )
        try:
            shape = np.broadcast_shapes(*(a.shape for a in given_values.values()))
        except ValueError:
            shapes = ", ".join(f"{k}{a.shape}" for k, a in given_values.items())
            raise DaveMLError(
                f"evaluate: input shapes do not broadcast ({shapes})", model.source
            ) from None
        n_points = int(np.prod(shape))
        points = np.tile(self._defaults, (n_points, 1))
        given = np.zeros(len(self.var_ids), dtype=np.bool_)
        for key, value in given_values.items():
            points[:, self.slots[key]] = np.broadcast_to(value, shape).ravel()
            if key not in model.inputs:
                given[self.slots[key]] = True
        evaluate_points(*self.code, points, given, *make_workspace(self.code))
        return {v: points[:, i].reshape(shape) for i, v in enumerate(self.var_ids)}

    def run_check_cases(self) -> list[CheckCaseResult]:
        """Run the model's embedded check cases with the compiled kernel (as the numpy model)."""
        return self.model.run_check_cases(self.evaluate)

    def __repr__(self) -> str:
        builder = self._builder
        return (
            f"CompiledModel({self.model.name!r}: {len(self.var_ids)} slots, "
            f"{len(self._steps)} steps, {len(builder.operations)} instructions, "
            f"{builder.tables.n_tables} tables)"
        )


def compile_model(model: DaveMLModel) -> CompiledModel:
    """Compile a DAVE-ML model for :func:`evaluate_code` (see :class:`CompiledModel`)."""
    return CompiledModel(model)
