"""How the JSBSim properties an aerodynamic function reads become build-up inputs and variables.

Angles are inputs in degrees (``alpha``, ``beta``, surface positions), as everywhere in highalpha;
a function that reads JSBSim's radians reads ``alpha_rad = alpha*pi/180``, and a table whose
independent variable is in radians gets its breakpoints converted to degrees (multiplied by
180/pi, which changes no interpolation weight beyond rounding). Quantities JSBSim derives from
the state are written in terms of the inputs: ``aero/bi2vel = b/(2 V)``, ``aero/ci2vel =
cbar/(2 V)``, ``velocities/u-aero-fps = V cos(alpha) cos(beta)``, ``aero/mag-beta-rad =
|beta|``. The JSBSim aliases of one control surface (``fcs/elevator-pos-rad``, ``-deg`` and
``fcs/mag-elevator-pos-rad``) are one input ``elevator`` in degrees; ``fcs/elevator-pos-norm`` is
the separate input ``elevator_norm`` (JSBSim relates the two only through its flight control
system). Every other property becomes an input of its own, named after its path, with the unit
its suffix gives (``-rad``, ``-deg``, ``-fps``, ``-psf``, ``-norm``, ...).

Each input says how the JSBSim check finds its value: ``state`` inputs are computed by JSBSim
from the flight state and read back (``readback``), ``set`` inputs are written into JSBSim
(``aliases``: the properties and the factor ``property = factor * input``).
"""

from __future__ import annotations

import keyword
import re
from dataclasses import dataclass

from highalpha.expressions import FUNCTION_NAMES
from highalpha.jsbsim.expr import Expr, call, name, number, product
from highalpha.units import DEG_PER_RAD, RAD_PER_DEG

__all__ = [
    "DEG",
    "RAD_TO_DEG",
    "Alias",
    "InputSpec",
    "Term",
    "identifier",
    "property_path",
    "resolve_property",
]

DEG = RAD_PER_DEG
RAD_TO_DEG = DEG_PER_RAD

#: Functions and words an identifier may not take (they would read as something else).
_RESERVED = FUNCTION_NAMES


@dataclass(frozen=True)
class Alias:
    """A JSBSim property that carries an input: ``property = factor * input`` (or ``|input|``)."""

    property: str
    factor: float = 1.0
    absolute: bool = False


@dataclass(frozen=True)
class InputSpec:
    """One build-up input and how JSBSim holds it.

    Attributes
    ----------
    name, unit, description, default
        As in the build-up's ``inputs``.
    kind
        ``"state"`` (JSBSim computes it from the flight state) or ``"set"`` (written directly).
    nominal
        Range the check samples when no table bounds the input.
    readback
        JSBSim property read for its value, ``input = property * readback_scale``.
    """

    name: str
    unit: str
    description: str
    default: float | None
    kind: str
    nominal: tuple[float, float]
    readback: str
    readback_scale: float = 1.0


@dataclass(frozen=True)
class Term:
    """A JSBSim property as the build-up reads it.

    Attributes
    ----------
    value
        The property's value in JSBSim's unit.
    argument
        The expression a table looks the property up with (unit :attr:`unit`).
    scale
        JSBSim breakpoints times ``scale`` are breakpoints in :attr:`unit`.
    variable
        Name of a table axis over the property.
    unit
        Unit of :attr:`argument`.
    inputs
        The inputs it reads, with the alias this property is of the input (``None`` for the
        inputs it only derives from).
    variables
        Derived variables it needs, in order, as (name, expression).
    """

    value: Expr
    argument: Expr
    scale: float
    variable: str
    unit: str
    inputs: tuple[tuple[InputSpec, Alias | None], ...] = ()
    variables: tuple[tuple[str, Expr], ...] = ()


def identifier(text: str) -> str:
    """``text`` made a valid build-up name (letters, digits and ``_``, not a reserved word)."""
    cleaned = re.sub(r"[^0-9A-Za-z_]+", "_", text).strip("_") or "x"
    if cleaned[0].isdigit():
        cleaned = f"x{cleaned}"
    if keyword.iskeyword(cleaned) or cleaned in _RESERVED:
        cleaned += "_"
    return cleaned


def property_path(text: str) -> tuple[str, bool]:
    """A property as JSBSim looks it up: leading ``/`` dropped, ``[0]`` indices removed, and
    whether a leading ``-`` negates it."""
    path = text.strip()
    negated = path.startswith("-")
    if negated:
        path = path[1:].strip()
    path = path.lstrip("/")
    path = re.sub(r"\[0\]", "", path)
    return path, negated


# -- the state inputs -------------------------------------------------------------------------
def _state(
    input_name: str,
    unit: str,
    description: str,
    readback: str,
    default: float | None = None,
    nominal: tuple[float, float] = (-1.0, 1.0),
    scale: float = 1.0,
) -> InputSpec:
    return InputSpec(input_name, unit, description, default, "state", nominal, readback, scale)


ALPHA = _state("alpha", "deg", "angle of attack, atan2(w, u)", "aero/alpha-deg", None, (-10, 20))
BETA = _state("beta", "deg", "sideslip, atan2(v, sqrt(u^2 + w^2))", "aero/beta-deg", 0.0, (-10, 10))
AIRSPEED = _state("V", "ft/s", "true airspeed", "velocities/vt-fps", None, (100.0, 800.0))
RATES = {
    axis: _state(
        axis,
        "rad/s",
        f"body {label} rate (air-relative)",
        f"velocities/{axis}-aero-rad_sec",
        0.0,
        (-0.5, 0.5),
    )
    for axis, label in (("p", "roll"), ("q", "pitch"), ("r", "yaw"))
}

_STATES = {
    "mach": _state("mach", "1", "Mach number", "velocities/mach", None, (0.1, 0.9)),
    "qbar": _state("qbar", "lbf/ft^2", "dynamic pressure", "aero/qbar-psf", None, (5.0, 500.0)),
    "altitude": _state(
        "altitude", "ft", "altitude above sea level", "position/h-sl-ft", None, (0.0, 30000.0)
    ),
    "h_b_mac": _state(
        "h_b_mac",
        "1",
        "height of the mean aerodynamic chord above ground over the span (100: out of "
        "ground effect)",
        "aero/h_b-mac-ft",
        100.0,
        (0.0, 1.5),
    ),
    "h_b_cg": _state(
        "h_b_cg", "1", "height of the c.g. above ground over the span", "aero/h_b-cg-ft", 100.0
    ),
    "alpha_dot": _state(
        "alpha_dot", "rad/s", "rate of change of alpha", "aero/alphadot-rad_sec", 0.0
    ),
    "beta_dot": _state("beta_dot", "rad/s", "rate of change of beta", "aero/betadot-rad_sec", 0.0),
    "rho": _state(
        "rho", "slug/ft^3", "air density", "atmosphere/rho-slugs_ft3", None, (0.0005, 0.0024)
    ),
    "Re": _state("Re", "1", "Reynolds number on the chord", "aero/Re", None, (1e6, 1e8)),
    "stall_hyst": _state(
        "stall_hyst",
        "1",
        "JSBSim's stall hysteresis state: 1 once alpha exceeded the upper hysteresis limit, "
        "0 once below the lower",
        "aero/stall-hyst-norm",
        0.0,
        (0.0, 1.0),
    ),
    "phi": _state("phi", "deg", "bank angle", "attitude/phi-deg", 0.0, (-30.0, 30.0)),
    "theta": _state("theta", "deg", "pitch attitude", "attitude/theta-deg", 0.0, (-10.0, 20.0)),
    "gamma": _state(
        "gamma", "deg", "flight-path angle", "flight-path/gamma-deg", 0.0, (-10.0, 10.0)
    ),
}


def _angle(spec: InputSpec, alias: str, radians: bool, absolute: bool = False) -> Term:
    """An angle input read in radians or degrees, optionally as its magnitude."""
    base = name(spec.name)
    rad_name = f"{spec.name}_rad"
    value = name(rad_name) if radians else base
    argument = base
    variable = spec.name
    if absolute:
        value, argument, variable = call("abs", value), call("abs", base), f"abs_{spec.name}"
    variables = ((rad_name, product([base, number(DEG)])),) if radians else ()
    factor = DEG if radians else 1.0
    return Term(
        value=value,
        argument=argument,
        scale=RAD_TO_DEG if radians else 1.0,
        variable=variable,
        unit="deg",
        inputs=((spec, Alias(alias, factor, absolute)),),
        variables=variables,
    )


def _plain(spec: InputSpec, alias: str | None = None, factor: float = 1.0) -> Term:
    """An input read as it is (``property = factor * input``)."""
    value = name(spec.name) if factor == 1.0 else product([name(spec.name), number(factor)])
    return Term(
        value=value,
        argument=name(spec.name),
        scale=1.0 / factor,
        variable=spec.name,
        unit=spec.unit,
        inputs=((spec, Alias(alias or spec.readback, factor)),),
    )


def _derived(
    variable: str, expression: Expr, unit: str, needs: tuple[InputSpec, ...]
) -> tuple[Term, ...]:
    term = Term(
        value=name(variable),
        argument=name(variable),
        scale=1.0,
        variable=variable,
        unit=unit,
        inputs=tuple((spec, None) for spec in needs),
        variables=((variable, expression),),
    )
    return (term,)


def _velocity_components() -> dict[str, Term]:
    v, a, b = name("V"), name("alpha"), name("beta")
    parts = {
        "u": product([v, call("cosd", a), call("cosd", b)]),
        "v": product([v, call("sind", b)]),
        "w": product([v, call("sind", a), call("cosd", b)]),
    }
    terms = {}
    for axis, expression in parts.items():
        (term,) = _derived(f"{axis}_aero", expression, "ft/s", (AIRSPEED, ALPHA, BETA))
        terms[f"velocities/{axis}-aero-fps"] = term
        terms[f"velocities/{axis}-fps"] = term  # no wind: ground-relative = air-relative
    return terms


def _known() -> dict[str, Term]:
    known: dict[str, Term] = {
        "aero/alpha-rad": _angle(ALPHA, "aero/alpha-rad", True),
        "aero/alpha-deg": _angle(ALPHA, "aero/alpha-deg", False),
        "aero/beta-rad": _angle(BETA, "aero/beta-rad", True),
        "aero/beta-deg": _angle(BETA, "aero/beta-deg", False),
        "aero/mag-beta-rad": _angle(BETA, "aero/mag-beta-rad", True, absolute=True),
        "aero/mag-beta-deg": _angle(BETA, "aero/mag-beta-deg", False, absolute=True),
        "velocities/vt-fps": _plain(AIRSPEED),
        "aero/alphadot-rad_sec": _plain(_STATES["alpha_dot"]),
        "aero/alphadot-deg_sec": _plain(_STATES["alpha_dot"], "aero/alphadot-deg_sec", RAD_TO_DEG),
        "aero/betadot-rad_sec": _plain(_STATES["beta_dot"]),
        "aero/betadot-deg_sec": _plain(_STATES["beta_dot"], "aero/betadot-deg_sec", RAD_TO_DEG),
        "aero/qbar-psf": _plain(_STATES["qbar"]),
        "velocities/mach": _plain(_STATES["mach"]),
        "position/h-sl-ft": _plain(_STATES["altitude"]),
        "aero/h_b-mac-ft": _plain(_STATES["h_b_mac"]),
        "aero/h_b-cg-ft": _plain(_STATES["h_b_cg"]),
        "atmosphere/rho-slugs_ft3": _plain(_STATES["rho"]),
        "aero/Re": _plain(_STATES["Re"]),
        "aero/stall-hyst-norm": _plain(_STATES["stall_hyst"]),
        "attitude/phi-rad": _angle(_STATES["phi"], "attitude/phi-rad", True),
        "attitude/roll-rad": _angle(_STATES["phi"], "attitude/roll-rad", True),
        "attitude/phi-deg": _angle(_STATES["phi"], "attitude/phi-deg", False),
        "attitude/theta-rad": _angle(_STATES["theta"], "attitude/theta-rad", True),
        "attitude/pitch-rad": _angle(_STATES["theta"], "attitude/pitch-rad", True),
        "attitude/theta-deg": _angle(_STATES["theta"], "attitude/theta-deg", False),
        "flight-path/gamma-rad": _angle(_STATES["gamma"], "flight-path/gamma-rad", True),
        "flight-path/gamma-deg": _angle(_STATES["gamma"], "flight-path/gamma-deg", False),
    }
    for axis, spec in RATES.items():
        known[f"velocities/{axis}-aero-rad_sec"] = _plain(spec)
        known[f"velocities/{axis}-rad_sec"] = _plain(spec, f"velocities/{axis}-rad_sec")
    (known["aero/bi2vel"],) = _derived(
        "bi2vel", Expr("/", (name("b"), _twice(name("V")))), "s", (AIRSPEED,)
    )
    (known["aero/ci2vel"],) = _derived(
        "ci2vel", Expr("/", (name("cbar"), _twice(name("V")))), "s", (AIRSPEED,)
    )
    known["aero/qbar-area"] = Term(
        value=product([name("qbar"), name("S")]),
        argument=product([name("qbar"), name("S")]),
        scale=1.0,
        variable="qbar_area",
        unit="lbf",
        inputs=((_STATES["qbar"], Alias("aero/qbar-psf")),),
    )
    known |= _velocity_components()
    return known


def _twice(expr: Expr) -> Expr:
    return product([number(2.0), expr])


_KNOWN = _known()

_SURFACE = re.compile(r"^fcs/(?P<mag>mag-)?(?P<stem>.+)-pos-(?P<unit>rad|deg|norm)$")
_SUFFIX_UNITS = (
    ("-rad_sec", "rad/s"),
    ("-deg_sec", "deg/s"),
    ("-rad", "rad"),
    ("-deg", "deg"),
    ("-norm", "1"),
    ("-fps", "ft/s"),
    ("_fps", "ft/s"),
    ("-kts", "kt"),
    ("-psf", "lbf/ft^2"),
    ("_psf", "lbf/ft^2"),
    ("-sqft", "ft^2"),
    ("-ft2", "ft^2"),
    ("-ft3", "ft^3"),
    ("-ft", "ft"),
    ("-in", "in"),
    ("-lbsft", "lbf*ft"),
    ("-lbs", "lbf"),
    ("-slugs_ft3", "slug/ft^3"),
)
#: Top-level property folders JSBSim computes from the state (read back, never written).
_COMPUTED = {
    "velocities",
    "position",
    "atmosphere",
    "attitude",
    "flight-path",
    "accelerations",
    "forces",
    "moments",
    "inertia",
    "metrics",
    "simulation",
}


def _surface(match: re.Match[str], path: str) -> Term:
    stem = identifier(match["stem"].replace("-", "_"))
    if match["unit"] == "norm":
        spec = InputSpec(
            f"{stem}_norm",
            "1",
            f"normalised position ({path})",
            0.0,
            "set",
            (-1.0, 1.0),
            f"fcs/{match['stem']}-pos-norm",
        )
        if match["mag"]:
            return Term(
                call("abs", name(spec.name)),
                call("abs", name(spec.name)),
                1.0,
                f"abs_{spec.name}",
                "1",
                ((spec, Alias(path, 1.0, True)),),
            )
        return _plain(spec, path)
    readback = f"fcs/{match['stem']}-pos-deg"
    spec = InputSpec(
        stem,
        "deg",
        f"{match['stem']} position (fcs/{match['stem']}-pos-rad|deg)",
        0.0,
        "set",
        (-20.0, 20.0),
        readback,
    )
    return _angle(spec, path, match["unit"] == "rad", absolute=bool(match["mag"]))


def _generic(path: str) -> Term:
    top, _, rest = path.partition("/")
    unit = next((u for suffix, u in _SUFFIX_UNITS if path.endswith(suffix)), "")
    label = rest if top in ("fcs", "systems", "aero", "propulsion") and rest else path
    spec = InputSpec(
        identifier(label.replace("-", "_")),
        unit,
        f"JSBSim property {path}",
        None if top in _COMPUTED else 0.0,
        "state" if top in _COMPUTED else "set",
        (0.0, 1.0),
        path,
    )
    return _plain(spec, path)


def resolve_property(path: str) -> Term:
    """How the build-up reads JSBSim property ``path`` (see the module docstring).

    Properties of the aircraft itself (metrics, functions of the aerodynamics) are resolved by
    the importer before this is asked.
    """
    if path in _KNOWN:
        return _KNOWN[path]
    if path == "gear/gear-pos-norm":
        spec = InputSpec(
            "gear", "1", "landing gear position (0 up, 1 down)", 0.0, "set", (0.0, 1.0), path
        )
        return _plain(spec, path)
    match = _SURFACE.match(path)
    if match:
        return _surface(match, path)
    return _generic(path)


def state_inputs() -> tuple[InputSpec, ...]:
    """The inputs every imported build-up declares (the build-up needs them for its rates)."""
    return (ALPHA, BETA, RATES["p"], RATES["q"], RATES["r"], AIRSPEED)
