"""A JSBSim ``<aerodynamics>`` section as a highalpha database: every function a component.

JSBSim sums the functions of each ``<axis>`` into native forces and moments (lbf, lbf ft) and
turns them into body axes (``FGAerodynamics::Run``):

- forces ``DRAG SIDE LIFT`` (or ``X Y Z`` with ``frame="WIND"``): ``F = T_w2b (-D, Y, -L)``;
  ``frame="STABILITY"``: ``F = T_s2b (-D, Y, -L)``; ``AXIAL NORMAL``: ``F = (-A, Y, -N)``;
  ``X Y Z`` (body): as they are. The first axis decides the system for all force axes, as in
  JSBSim; an axis written twice keeps its last definition.
- moments ``ROLL PITCH YAW``: body axes, or ``T_s2b``/``T_w2b`` times them for
  ``frame="STABILITY"``/``"WIND"``, about the aerodynamic reference point (AERORP).

``T_w2b`` has rows ``(ca cb, -ca sb, -sa)``, ``(sb, cb, 0)``, ``(sa cb, -sa sb, ca)``;
``T_s2b`` rows ``(ca, 0, -sa)``, ``(0, 1, 0)``, ``(sa, 0, ca)``.

Each function becomes a component of every body coefficient it reaches, named after the
function: ``C_j += T_ji f_i / (qbar S l_j)`` with ``l_j`` = 1, b or cbar. The dynamic pressure,
the wing area and the span or chord that a function multiplies by (the factors of its
``<product>``, ``aero/qbar-area`` counting as both) are taken out instead of divided by, so
``qbar S C(alpha, mach)`` is the component ``C(alpha, mach)`` with factor ``T_ji``. The first
table left in the product is the component's table; everything else is its factor.

``<aero_ref_pt_shift_x>`` (JSBSim moves the AERORP aft by the function times cbar) becomes the
components ``Cm += shift CZ`` and ``Cn -= shift CY cbar / b`` about the unshifted AERORP.
``aero/cl-squared`` reads ``((sum of the LIFT functions) / (qbar S))^2``, the lift of the same
state (JSBSim takes the lift of its previous step, which is the same in a steady state).
Functions with ``apply_at_cg="true"`` are refused (their moment depends on the c.g.).
"""

from __future__ import annotations

from dataclasses import dataclass

from highalpha.jsbsim.expr import Expr, call, name, number, product, sum_of
from highalpha.jsbsim.functions import Context, InputUse, JSBSimImportError, short_name
from highalpha.jsbsim.properties import Term, state_inputs
from highalpha.jsbsim.xmltree import XmlNode
from highalpha.jsonvalue import JsonValue

__all__ = ["AXES", "AeroImport", "convert_aerodynamics"]

BUILDUP_FORMAT = "highalpha-buildup/1"
FORCE_AXES = {"DRAG": 0, "SIDE": 1, "LIFT": 2, "X": 0, "Y": 1, "Z": 2, "AXIAL": 0, "NORMAL": 2}
MOMENT_AXES = {"ROLL": 0, "PITCH": 1, "YAW": 2}
AXES = (*FORCE_AXES, *MOMENT_AXES)
COEFFICIENTS = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")
_LENGTH = {"CX": None, "CY": None, "CZ": None, "Cl": "b", "Cm": "cbar", "Cn": "b"}
_MOMENT_LENGTH = ("b", "cbar", "b")

_CA, _SA = call("cosd", name("alpha")), call("sind", name("alpha"))
_CB, _SB = call("cosd", name("beta")), call("sind", name("beta"))
_MINUS = number(-1.0)
# Body-from-native matrices as lists of factors (empty list: 1; None: 0), sign flips included.
_WIND = (
    ((_MINUS, _CA, _CB), (_MINUS, _CA, _SB), (_SA,)),
    ((_MINUS, _SB), (_CB,), None),
    ((_MINUS, _SA, _CB), (_MINUS, _SA, _SB), (_MINUS, _CA)),
)
_STABILITY = (((_MINUS, _CA), None, (_SA,)), (None, (), None), ((_MINUS, _SA), None, (_MINUS, _CA)))
_AXIAL_NORMAL = (((_MINUS,), None, None), (None, (), None), (None, None, (_MINUS,)))
_BODY = (((), None, None), (None, (), None), (None, None, ()))
_MOMENT_WIND = (
    ((_CA, _CB), (_MINUS, _CA, _SB), (_MINUS, _SA)),
    ((_SB,), (_CB,), None),
    ((_SA, _CB), (_MINUS, _SA, _SB), (_CA,)),
)
_MOMENT_STABILITY = (((_CA,), None, (_MINUS, _SA)), (None, (), None), ((_SA,), None, (_CA,)))
FORCE_SYSTEMS = {
    "wind": _WIND,
    "stability": _STABILITY,
    "axial_normal": _AXIAL_NORMAL,
    "body": _BODY,
}
MOMENT_SYSTEMS = {"body": _BODY, "stability": _MOMENT_STABILITY, "wind": _MOMENT_WIND}


@dataclass
class AeroImport:
    """What the conversion of ``<aerodynamics>`` gives.

    Attributes
    ----------
    context
        Inputs, variables, tables and breakpoint sets.
    buildup
        The build-up document (``buildup.yaml``).
    force_system, moment_system
        JSBSim's axis systems (``wind``, ``stability``, ``axial_normal``, ``body``).
    notes
        What the conversion did that a reader should know (replaced axes, mixed systems).
    """

    context: Context
    buildup: dict[str, JsonValue]
    force_system: str
    moment_system: str
    notes: list[str]


def _frame_system(axis: XmlNode, default: str) -> str:
    frame = axis.get("frame")
    systems = {"": default, "BODY": "body", "STABILITY": "stability", "WIND": "wind"}
    if frame not in systems:
        raise JSBSimImportError(
            f"{axis.where}: <axis frame={frame!r}> is not BODY, STABILITY or WIND"
        )
    return systems[frame]


def _systems(axes: list[XmlNode], notes: list[str]) -> tuple[str, str]:
    """JSBSim's force and moment axis systems (FGAerodynamics::DetermineAxisSystem)."""
    force: str | None = None
    moment: str | None = None
    for axis in axes:
        label = axis.get("name")
        if label in ("X", "Y", "Z"):
            system = _frame_system(axis, "body")
        elif label in MOMENT_AXES:
            system = _frame_system(axis, "body")
            if moment is None:
                moment = system
            elif moment != system:
                notes.append(f"{axis.where}: mixed moment axis systems; JSBSim uses {moment}")
            continue
        elif label in ("LIFT", "DRAG"):
            system = "wind"
        elif label == "SIDE":
            continue
        elif label in ("AXIAL", "NORMAL"):
            system = "axial_normal"
        else:
            raise JSBSimImportError(f"{axis.where}: unknown <axis name={label!r}>")
        if force is None:
            force = system
        elif force != system:
            notes.append(f"{axis.where}: mixed force axis systems; JSBSim uses {force}")
    return force or "wind", moment or "body"


def _normalise(value: Expr, moment_axis: int | None) -> tuple[list[Expr], list[str]]:
    """The factors of a function left after taking out qbar, S and (moments) b or cbar."""
    factors = list(value.factors())
    removed: list[str] = []
    wanted = ["qbar", "S"]
    if moment_axis is not None:
        wanted.append(_MOMENT_LENGTH[moment_axis])
    for symbol in wanted:
        for k, factor in enumerate(factors):
            if factor.op == "name" and factor.value == symbol:
                removed.append(symbol)
                del factors[k]
                break
    return factors, removed


def _ratio(removed: list[str], coefficient: str) -> Expr | None:
    """``prod(removed) / (qbar S l_j)`` with common symbols cancelled (None when it is 1)."""
    denominator = ["qbar", "S"] + ([_LENGTH[coefficient]] if _LENGTH[coefficient] else [])
    numerator = list(removed)
    for symbol in list(numerator):
        if symbol in denominator:
            numerator.remove(symbol)
            denominator.remove(symbol)
    if not numerator and not denominator:
        return None
    top = product([name(s) for s in numerator])
    if not denominator:
        return top
    return Expr("/", (top, product([name(s) for s in denominator])))


class _Components:
    """Builds the components of each body coefficient."""

    def __init__(self, context: Context) -> None:
        self.context = context
        self.coefficients: dict[str, list[dict[str, JsonValue]]] = {c: [] for c in COEFFICIENTS}
        self.normalised: set[str] = set()

    def add(self, coefficient: str, component: str, factors: list[Expr], description: str) -> None:
        """One component: the first table called among ``factors`` is its table."""
        entry: dict[str, JsonValue] = {"name": component}
        rest = list(factors)
        for k, factor in enumerate(rest):
            if factor.op == "call" and factor.value in self.context.tables:
                entry["table"] = str(factor.value)
                entry["args"] = [a.text() for a in factor.args]
                self.normalised.add(str(factor.value))
                del rest[k]
                break
        factor = product(rest)
        if factor.op == "num" and factor.value == 0.0:
            return
        if "table" not in entry or not (factor.op == "num" and factor.value == 1.0):
            entry["factor"] = _signed(factor).text()
        if description:
            entry["description"] = description
        self.coefficients[coefficient].append(entry)


def _signed(factor: Expr) -> Expr:
    """A leading factor -1.0 written as a negation (the same value: negation is exact)."""
    items = list(factor.factors())
    if items and items[0].op == "num" and items[0].value == -1.0:
        rest = product(items[1:])
        return Expr("neg", (rest,))
    return factor


def _description(function: XmlNode, axis: XmlNode) -> str:
    text = " ".join(d.data for d in function.findall("description")).replace("_", " ").strip()
    origin = f"JSBSim {function.get('name')} ({axis.get('name')} axis, {function.where})"
    return f"{text}: {origin}" if text else origin


def convert_aerodynamics(aero: XmlNode, context: Context, title: str) -> AeroImport:
    """Convert an ``<aerodynamics>`` element (its functions already listed in ``context``)."""
    notes: list[str] = []
    axes = aero.findall("axis")
    force_system, moment_system = _systems(axes, notes)
    by_index: dict[tuple[str, int], XmlNode] = {}
    for axis in axes:
        label = axis.get("name")
        if label in FORCE_AXES:
            key = ("force", FORCE_AXES[label])
        else:
            key = ("moment", MOMENT_AXES[label])
        if key in by_index:
            notes.append(
                f"{axis.where}: <axis name={label!r}> replaces {by_index[key].get('name')} at "
                f"{by_index[key].where} (JSBSim keeps the last one)"
            )
        by_index[key] = axis
    lift_axis = by_index.get(("force", 2))
    context.special["aero/cl-squared"] = _cl_squared(context, force_system, lift_axis)
    for spec in state_inputs():
        context.inputs.setdefault(spec.name, InputUse(spec))
    components = _Components(context)
    for (kind, index), axis in sorted(by_index.items()):
        matrix = FORCE_SYSTEMS[force_system] if kind == "force" else MOMENT_SYSTEMS[moment_system]
        for function in axis.findall("function"):
            if function.get("apply_at_cg") == "true":
                raise JSBSimImportError(
                    f"{function.where}: <function apply_at_cg='true'> is not supported: its "
                    f"moment about the AERORP depends on the c.g."
                )
            label = short_name(function.get("name") or f"{axis.get('name')}_{function.line}")
            value = context.function(function)
            factors, removed = _normalise(value, index if kind == "moment" else None)
            description = _description(function, axis)
            for row in range(3):
                entry = matrix[row][index]
                if entry is None:
                    continue
                coefficient = COEFFICIENTS[row + (3 if kind == "moment" else 0)]
                ratio = _ratio(removed, coefficient)
                if ratio is not None and "qbar" in ratio.names():
                    context.term("aero/qbar-psf", function, label)  # divides by qbar
                parts = [*entry, *factors] + ([ratio] if ratio is not None else [])
                components.add(
                    coefficient,
                    _unique_component(components, coefficient, label),
                    parts,
                    description,
                )
    shift = aero.find("aero_ref_pt_shift_x")
    if shift is not None:
        _shift_components(shift, context, components)
    buildup = _buildup(context, components, title, force_system, moment_system)
    for table_name in components.normalised:
        context.tables[table_name] = context.tables[table_name].replace(unit="1")
    return AeroImport(context, buildup, force_system, moment_system, notes)


def _unique_component(components: _Components, coefficient: str, label: str) -> str:
    names = {c["name"] for c in components.coefficients[coefficient]}
    return components.context.unique(label, lambda n: n in names)


def _shift_components(shift: XmlNode, context: Context, components: _Components) -> None:
    function = shift.find("function")
    if function is None:
        raise JSBSimImportError(f"{shift.where}: <aero_ref_pt_shift_x> holds no <function>")
    value = context.function(function)
    origin = f"JSBSim aero_ref_pt_shift_x ({shift.where}): AERORP moved aft by the value x cbar"
    components.coefficients["Cm"].append(
        {
            "name": "aero_rp_shift",
            "factor": product([value, name("CZ")]).text(),
            "description": origin,
        }
    )
    lever = Expr("/", (product([value, name("CY"), name("cbar")]), name("b")))
    components.coefficients["Cn"].append(
        {"name": "aero_rp_shift", "factor": Expr("neg", (lever,)).text(), "description": origin}
    )


def _cl_squared(context: Context, force_system: str, lift_axis: XmlNode | None):
    def resolve(node: XmlNode, owner: str) -> Term:
        if force_system not in ("wind", "stability"):
            raise JSBSimImportError(
                f"{node.where}: aero/cl-squared with {force_system} force axes is not supported "
                f"(function {owner})"
            )
        if "cl_squared" not in context.variables:
            functions = [] if lift_axis is None else lift_axis.findall("function")
            lift = []
            for function in functions:
                path = function.get("name")
                if path not in context.functions:
                    raise JSBSimImportError(f"{function.where}: a LIFT function needs a name")
                lift.append(name(context.function_variable(path)))
            coefficient = Expr("/", (sum_of(lift), product([name("qbar"), name("S")])))
            context.define("cl_squared", Expr("**", (coefficient, number(2.0))), node)
            context.used_references.add("S")
            context.term("aero/qbar-psf", node, owner)
        return Term(name("cl_squared"), name("cl_squared"), 1.0, "cl_squared", "1")

    return resolve


def _buildup(
    context: Context,
    components: _Components,
    title: str,
    force_system: str,
    moment_system: str,
) -> dict[str, JsonValue]:
    references = {ref: (value, unit) for ref, value, unit in context.references.values()}
    used = {"S", "b", "cbar"} | context.used_references
    inputs = []
    order = [s.name for s in state_inputs()]
    names = order + [n for n in context.inputs if n not in order]
    for input_name in names:
        use = context.inputs[input_name]
        spec = use.spec
        entry: dict[str, JsonValue] = {"name": spec.name, "unit": spec.unit}
        if use.low <= use.high:
            entry["range"] = [use.low, use.high]
        if spec.default is not None:
            entry["default"] = spec.default
        aliases = ", ".join(sorted(use.aliases)) or spec.readback
        entry["description"] = f"{spec.description}; JSBSim {aliases}"
        inputs.append(entry)
    return {
        "format": BUILDUP_FORMAT,
        "description": title,
        "conventions": (
            "body axes x forward, y right, z down; CX CY CZ = body-axis aerodynamic force / "
            "(qbar S), Cl Cn = moment / (qbar S b), Cm = moment / (qbar S cbar), moments about "
            f"JSBSim's AERORP; JSBSim force axes {force_system}, moment axes {moment_system}; "
            "surface deflections in degrees with JSBSim's signs"
        ),
        "reference": {
            ref: {"value": references[ref][0], "unit": references[ref][1]}
            for ref in references
            if ref in used
        },
        "rates": {"method": "body", "minimum_airspeed": 1.0},
        "inputs": inputs,
        "variables": [{"name": k, "expression": v.text()} for k, v in context.variables.items()],
        "coefficients": components.coefficients,
    }
