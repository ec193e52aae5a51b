"""JSBSim evaluating its own aerodynamics at given states: the check data of an import.

To make JSBSim evaluate its aerodynamics at a chosen state without integrating, the check loads
a copy of the aircraft that keeps the ``<metrics>`` and ``<aerodynamics>`` elements as they are
(includes inlined) with the mass balance's weight and inertias, and leaves out the flight
control system, the systems, the engines and the landing gear. Nothing then writes the
properties the aerodynamic functions read, so the check writes them itself. For each state it

1. sets the initial conditions (altitude, Euler angles, body velocity from Mach, alpha and beta,
   body rates) and the other inputs (surface positions, gear, ...) directly,
2. runs ``run_ic()`` and then ``run()`` with the integration suspended (time step 0): JSBSim
   computes the air data (alpha, beta, qbar, Mach, ``aero/bi2vel``, ...) and the aerodynamics at
   that state. ``aero/cl-squared`` (the previous pass's lift) and ``aero/alphadot-rad_sec`` (the
   previous pass's accelerations) lag one pass, so passes are repeated until they settle (a
   state where they do not within 60 passes is drawn again; when most states do not, the
   airframe is light enough for the alpha-dot feedback to diverge, and the check is made again
   with weight and inertias times 1000),
3. reads back every input the way JSBSim holds it and JSBSim's aerodynamic forces
   ``forces/fb{x,y,z}-aero-lbs`` and moments ``moments/{l,m,n}-aero-lbsft``, moves the moments
   from the c.g. to the AERORP (``M_rp = M_cg - r x F`` with ``r`` the AERORP from the c.g., body
   axes) and divides by ``qbar S`` (times b, cbar, b for the moments).

States are drawn uniformly inside the ranges the aircraft's tables cover (alpha within -85..85
deg, beta within -45..45 deg), other inputs in their nominal ranges; a state whose dynamic
pressure is below 1 psf is drawn again.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from defusedxml import ElementTree

from highalpha.aero import AeroModel
from highalpha.database import Database
from highalpha.dynamics.atmosphere import us1976
from highalpha.jsbsim.functions import InputUse
from highalpha.jsbsim.package import import_jsbsim, quiet_output
from highalpha.jsbsim.properties import property_path
from highalpha.units import FT_PER_IN

if TYPE_CHECKING:
    from xml.etree.ElementTree import Element

    from jsbsim import FGFDMExec

__all__ = [
    "COEFFICIENTS",
    "CheckError",
    "CheckResult",
    "compare_with_jsbsim",
    "jsbsim_check_data",
    "stripped_model",
]

COEFFICIENTS = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")
_ALPHA_LIMITS = (-85.0, 85.0)
_BETA_LIMITS = (-45.0, 45.0)
_MACH_LIMITS = (0.05, 5.0)
_ALTITUDE_LIMITS = (0.0, 250_000.0)
_MINIMUM_QBAR = 1.0  # psf; JSBSim updates aero/cl-squared only above 1 psf
_MAX_PASSES = 60
#: Weight and inertia factor of the second try for airframes whose passes do not settle.
HEAVY = 1000.0


class CheckError(ValueError):
    """The JSBSim check cannot run (the aircraft does not load, a state cannot be set)."""


@dataclass(frozen=True)
class CheckResult:
    """Imported database against JSBSim at the check states.

    Attributes
    ----------
    errors
        Coefficient -> worst ``|highalpha - JSBSim|`` over the states divided by the largest
        ``|JSBSim|`` over the states (the coefficient's scale).
    scale
        Coefficient -> largest ``|JSBSim|`` over the states.
    states
        Number of states compared.
    """

    errors: dict[str, float]
    scale: dict[str, float]
    states: int

    @property
    def worst(self) -> float:
        """The largest relative error over the six coefficients."""
        return max(self.errors.values())


def _element(path: Path, tag: str, root: Element, folder: Path) -> Element | None:
    element = root.find(tag)
    if element is None:
        return None
    name = element.get("file")
    if not name:
        return element
    for candidate in (folder / name, folder / f"{name}.xml"):
        if candidate.is_file():
            return ElementTree.parse(candidate).getroot()
    raise CheckError(f"{path.name}: <{tag} file={name!r}>: no such file")


def stripped_model(aircraft_file: str | Path, name: str, mass_scale: float = 1.0) -> str:
    """The aircraft reduced to metrics, mass balance and aerodynamics (see the module text);
    weight and inertias times ``mass_scale``."""
    path = Path(aircraft_file)
    root = ElementTree.parse(path).getroot()
    folder = path.parent
    metrics = _element(path, "metrics", root, folder)
    aero = _element(path, "aerodynamics", root, folder)
    mass = _element(path, "mass_balance", root, folder)
    if metrics is None or aero is None or mass is None:
        raise CheckError(f"{path.name}: needs <metrics>, <mass_balance> and <aerodynamics>")
    balance = ElementTree.fromstring("<mass_balance/>")
    if mass.get("negated_crossproduct_inertia"):
        balance.set("negated_crossproduct_inertia", mass.get("negated_crossproduct_inertia"))
    for tag in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz", "emptywt"):
        child = mass.find(tag)
        if child is not None:
            balance.append(child)
    for tag, default in (("ixx", "1000"), ("iyy", "1000"), ("izz", "1000"), ("emptywt", "1000")):
        child = balance.find(tag)
        if child is None or float(child.text or 0.0) == 0.0:
            # A massless or inertia-free airframe would make the accelerations (and so
            # aero/alphadot-rad_sec) undefined; the aerodynamics do not depend on the value.
            if child is None:
                child = ElementTree.fromstring(f"<{tag}/>")
                balance.append(child)
            child.text = default
            child.attrib.pop("unit", None)
    for tag in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz", "emptywt"):
        child = balance.find(tag)
        if child is not None and mass_scale != 1.0:
            child.text = repr(float(child.text or 0.0) * mass_scale)
    location = None
    for candidate in metrics.findall("location"):
        if candidate.get("name") == "AERORP":
            location = candidate
    if location is not None:
        cg = ElementTree.fromstring(ElementTree.tostring(location))
        cg.set("name", "CG")
        balance.append(cg)
    parts = [
        ElementTree.tostring(metrics, encoding="unicode"),
        ElementTree.tostring(balance, encoding="unicode"),
        "<ground_reactions/>",
        ElementTree.tostring(aero, encoding="unicode"),
    ]
    head = f'<?xml version="1.0"?>\n<fdm_config name="{name}" version="2.0" release="BETA">'
    return "\n".join([head, *parts, "</fdm_config>", ""])


def _ranges(inputs: Mapping[str, InputUse]) -> dict[str, tuple[float, float]]:
    """Sampling range of every input: what its tables cover, else its nominal range."""
    limits = {"alpha": _ALPHA_LIMITS, "beta": _BETA_LIMITS, "mach": _MACH_LIMITS,
              "altitude": _ALTITUDE_LIMITS}  # fmt: skip
    out = {}
    for input_name, use in inputs.items():
        low, high = (use.low, use.high) if use.low < use.high else use.spec.nominal
        if input_name in limits:
            low, high = max(low, limits[input_name][0]), min(high, limits[input_name][1])
            if low >= high:
                low, high = use.spec.nominal
        out[input_name] = (float(low), float(high))
    return out


def _set_inputs(fdm: FGFDMExec, uses: Mapping[str, InputUse], values: Mapping[str, float]) -> None:
    for input_name, use in uses.items():
        if use.spec.kind != "set":
            continue
        value = values[input_name]
        fdm[use.spec.readback] = value / use.spec.readback_scale
        for alias in use.aliases.values():
            if alias.property != use.spec.readback:
                fdm[alias.property] = alias.factor * (abs(value) if alias.absolute else value)


def _create_missing(fdm: FGFDMExec, text: str) -> None:
    """Create (at 0) every property the aerodynamics reads that nothing defines.

    JSBSim evaluates every function of ``<aerodynamics>`` each pass, also those no axis uses,
    and stops at a property that does not exist.
    """
    manager = fdm.get_property_manager()
    for element in ElementTree.fromstring(text).iter():
        if element.tag in ("property", "p", "independentVar") and element.text:
            path, _ = property_path(element.text)
            if path and "#" not in path and not manager.hasNode(path):
                fdm[path] = 0.0


def _as_checked(fdm: FGFDMExec, uses: Mapping[str, InputUse]) -> dict[str, InputUse]:
    """The inputs, those JSBSim would compute in a model it no longer has (an engine's
    moments, say) turned into inputs the check writes, so that every property exists."""
    manager = fdm.get_property_manager()
    out = {}
    for input_name, use in uses.items():
        if use.spec.kind == "state" and not manager.hasNode(use.spec.readback):
            use = InputUse(replace(use.spec, kind="set"), use.aliases, use.low, use.high)
        out[input_name] = use
    return out


def _read_inputs(fdm: FGFDMExec, uses: Mapping[str, InputUse]) -> dict[str, float]:
    return {n: float(fdm[u.spec.readback]) * u.spec.readback_scale for n, u in uses.items()}


def _coefficients(fdm: FGFDMExec, area: float, span: float, chord: float) -> dict[str, float]:
    force = np.array([fdm[f"forces/fb{a}-aero-lbs"] for a in "xyz"])
    moment = np.array([fdm[f"moments/{a}-aero-lbsft"] for a in "lmn"])
    rp = np.array([fdm[f"metrics/aero-rp-{a}-in"] for a in "xyz"])
    cg = np.array([fdm[f"inertia/cg-{a}-in"] for a in "xyz"])
    arm = (rp - cg) * np.array([-1.0, 1.0, -1.0]) * FT_PER_IN  # AERORP from the c.g., body axes
    moment = moment - np.cross(arm, force)
    qbar = float(fdm["aero/qbar-psf"])
    scale = qbar * area
    return {
        "CX": force[0] / scale,
        "CY": force[1] / scale,
        "CZ": force[2] / scale,
        "Cl": moment[0] / (scale * span),
        "Cm": moment[1] / (scale * chord),
        "Cn": moment[2] / (scale * span),
    }


def _state_request(
    rng: np.random.Generator, ranges: Mapping[str, tuple[float, float]], span: float
) -> dict[str, float]:
    """Initial conditions of one random state: attitude and body velocity given directly.

    JSBSim's ``ic/alpha-deg``, ``ic/gamma-deg`` and ``ic/mach`` are solved from the other
    initial conditions, which can fail to NaN at extreme angles and leave the NaN in the next
    state's solution; Euler angles and body velocity components are set one by one.
    """

    def draw(key: str, default: tuple[float, float]) -> float:
        low, high = ranges.get(key, default)
        return float(rng.uniform(low, high))

    if "altitude" in ranges:
        altitude = draw("altitude", (1000.0, 30000.0))
    elif "h_b_mac" in ranges and rng.uniform() < 0.5:
        low, high = ranges["h_b_mac"]
        altitude = float(rng.uniform(max(low, 0.02), 1.2 * high)) * span
    else:
        altitude = float(rng.uniform(1000.0, 30000.0))
    altitude = min(altitude, _ALTITUDE_LIMITS[1])
    sound = float(us1976(altitude, units="US").speed_of_sound)
    speed = draw("mach", (0.1, 0.9)) * sound
    alpha = math.radians(draw("alpha", (-10.0, 20.0)))
    beta = math.radians(draw("beta", (-10.0, 10.0)))
    return {
        "ic/h-sl-ft": altitude,
        "ic/phi-deg": draw("phi", (-30.0, 30.0)),
        "ic/theta-deg": draw("theta", (-10.0, 20.0)),
        "ic/psi-deg": 0.0,
        "ic/u-fps": speed * math.cos(alpha) * math.cos(beta),
        "ic/v-fps": speed * math.sin(beta),
        "ic/w-fps": speed * math.sin(alpha) * math.cos(beta),
        "ic/p-rad_sec": draw("p", (-0.5, 0.5)),
        "ic/q-rad_sec": draw("q", (-0.5, 0.5)),
        "ic/r-rad_sec": draw("r", (-0.5, 0.5)),
    }


def _settle(
    fdm: FGFDMExec, inputs: Mapping[str, InputUse], area: float, span: float, chord: float
) -> dict[str, float] | None:
    """Passes at the state until JSBSim's one-pass-lagged quantities settle.

    ``aero/cl-squared`` takes the previous pass's lift and ``aero/alphadot-rad_sec`` the previous
    pass's accelerations; a pass is repeated until the inputs and coefficients change by less
    than 1e-14 of their size (a fixed point: lift, alpha-dot and cl-squared of one state).
    ``None`` when that does not happen within :data:`_MAX_PASSES` or a value is not finite.
    """
    previous: dict[str, float] | None = None
    for _ in range(_MAX_PASSES):
        fdm.run()
        row = _read_inputs(fdm, inputs)
        row |= {f"jsbsim_{k}": v for k, v in _coefficients(fdm, area, span, chord).items()}
        if not all(math.isfinite(v) for v in row.values()):
            return None
        if previous is not None and all(
            abs(row[k] - previous[k]) <= 1e-14 * max(abs(row[k]), 1e-300) for k in row
        ):
            return row
        previous = row
    return None


class _Unsettled(Exception):
    """Most states do not settle: the airframe's alpha-dot feedback diverges."""


def _sample(
    fdm: FGFDMExec, name: str, inputs: Mapping[str, InputUse], states: int, rng: np.random.Generator
) -> list[dict[str, float]]:
    ranges = _ranges(inputs)
    area, span = float(fdm["metrics/Sw-sqft"]), float(fdm["metrics/bw-ft"])
    chord = float(fdm["metrics/cbarw-ft"])
    rows: list[dict[str, float]] = []
    attempts = unsettled = 0
    while len(rows) < states:
        attempts += 1
        if attempts > 20 * states + 100:
            raise CheckError(f"{name}: could not find states with qbar above 1 psf")
        request = _state_request(rng, ranges, span)
        values = {n: float(rng.uniform(*ranges[n])) for n in inputs}
        with quiet_output():
            for key, value in request.items():
                fdm[key] = value
            _set_inputs(fdm, inputs, values)
            fdm.run_ic()
            row = _settle(fdm, inputs, area, span, chord)
        if row is None:
            unsettled += 1
            if attempts >= 20 and unsettled > attempts / 2:
                raise _Unsettled
        elif float(fdm["aero/qbar-psf"]) >= _MINIMUM_QBAR:
            rows.append(row)
    return rows


def jsbsim_check_data(
    aircraft_file: str | Path,
    name: str,
    inputs: Mapping[str, InputUse],
    states: int = 1000,
    seed: int = 0,
) -> pd.DataFrame:
    """JSBSim's six aerodynamic coefficients at ``states`` random states, with the inputs.

    Columns: every input (build-up names and units), then ``jsbsim_CX`` ... ``jsbsim_Cn``.
    When most states do not settle (a light airframe whose alpha-dot feedback through the
    accelerations diverges from pass to pass) the check is made again with the weight and
    inertias times :data:`HEAVY`, which the aerodynamics do not depend on.
    """
    jsbsim = import_jsbsim()
    for mass_scale in (1.0, HEAVY):
        rng = np.random.default_rng(seed)
        with tempfile.TemporaryDirectory(prefix="highalpha-jsbsim-") as folder:
            model = Path(folder) / "aircraft" / name
            model.mkdir(parents=True)
            text = stripped_model(aircraft_file, name, mass_scale)
            (model / f"{name}.xml").write_text(text, encoding="utf-8")
            with quiet_output():
                fdm = jsbsim.FGFDMExec(folder)
                fdm.set_debug_level(0)
                loaded = fdm.load_model(name)
            if not loaded:
                raise CheckError(f"JSBSim could not load the aerodynamics of {name}")
            _create_missing(fdm, text)
            checked = _as_checked(fdm, inputs)
            fdm.set_dt(1.0 / 120.0)
            fdm.suspend_integration()  # time step 0: run() evaluates, never integrates
            try:
                return pd.DataFrame(_sample(fdm, name, checked, states, rng))
            except _Unsettled:
                continue
    raise CheckError(f"{name}: JSBSim's lagged alpha-dot and cl-squared do not settle")


def compare_with_jsbsim(database: Database, check: pd.DataFrame) -> CheckResult:
    """The imported database evaluated at the check states against JSBSim's coefficients."""
    model = AeroModel(database)
    inputs = {n: check[n].to_numpy() for n in model.inputs if n in check}
    result = model.evaluate(keep="totals", **inputs)
    errors, scale = {}, {}
    for coefficient in COEFFICIENTS:
        truth = check[f"jsbsim_{coefficient}"].to_numpy()
        ours = np.asarray(result.total[coefficient])
        size = float(np.max(np.abs(truth))) if truth.size else 0.0
        scale[coefficient] = size
        difference = float(np.max(np.abs(ours - truth))) if truth.size else 0.0
        errors[coefficient] = difference / size if size > 0 else difference
    return CheckResult(errors, scale, len(check))
