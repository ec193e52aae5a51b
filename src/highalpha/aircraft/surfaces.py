"""Control surfaces and the flight control system an aircraft file declares.

A surface (``surfaces:`` of an aircraft file) has a unit, position limits, a rate limit, an
actuator (a first-order lag time constant, or ``none``: a pure rate and position limiter), a sign
(+1 or -1: the build-up input is ``sign * position``), the build-up inputs it feeds and, for the
trim, a role (``pitch``, ``roll``, ``yaw`` or none). The FCS (``fcs:``) is ``f16`` (the TP-1538
laws), ``none`` (surface commands straight through their actuators) or ``module:function``, a
Python callable (:data:`FcsCallable`) called once per step.

The ``module:function`` contract: ``function(time_s, measurements, pilot) -> commands`` where
``measurements`` maps record channel names (``alpha``, ``beta`` deg; ``p``, ``q``, ``r`` rad/s;
``V`` ft/s; ``nz``, ``ny`` g; ``qbar`` lbf/ft^2; ``phi``, ``theta``, ``psi`` deg; ``altitude`` ft,
``mach``) to their values at the start of the step, ``pilot`` maps each surface name to the pilot's
command (trim plus the scripted input, in the surface's unit), and the returned mapping gives a
command per surface name (a surface left out keeps the pilot's command). The commands then go
through the declared actuators. The module is imported with the aircraft file's folder first on
the module path.
"""

from __future__ import annotations

import importlib
import math
import re
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from highalpha.aircraft.geometry import AircraftDataError
from highalpha.jsonvalue import JsonValue

__all__ = [
    "FCS_KINDS",
    "ROLES",
    "SURFACE_UNITS",
    "FcsCallable",
    "FcsDeclaration",
    "Surface",
    "parse_fcs",
    "parse_surfaces",
]

#: Units a surface position may have.
SURFACE_UNITS = ("deg", "rad", "1")
#: Roles the trim uses (``None``: a surface the trim holds at its given position).
ROLES = ("pitch", "roll", "yaw")
#: The named FCS kinds (besides ``module:function``).
FCS_KINDS = ("f16", "none")
_SURFACE_KEYS = {"unit", "min", "max", "rate", "actuator", "sign", "feeds", "role", "note"}
_ENTRY_KEYS = {"value", "unit", "source", "location", "status", "note"}
_STATUSES = {"source", "assumed", "estimated", "public"}
_CALLABLE = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")

#: ``function(time_s, measurements, pilot) -> {surface: command}`` (module docstring).
FcsCallable = Callable[[float, Mapping[str, float], Mapping[str, float]], Mapping[str, float]]


@dataclass(frozen=True)
class Surface:
    """One control surface: limits, actuator, sign and the build-up inputs it feeds.

    Attributes
    ----------
    name, unit
        Surface name and the unit of its position (:data:`SURFACE_UNITS`).
    min, max
        Position limits (the command is clipped to them too).
    rate
        Rate limit, unit/s (``inf``: none).
    tau_s
        First-order lag time constant, s (0: no lag, a pure rate and position limiter).
    sign
        +1 or -1: each fed build-up input is ``sign * position``.
    feeds
        Build-up inputs the position feeds.
    role
        ``pitch``, ``roll``, ``yaw`` (the trim solves for it) or None.
    """

    name: str
    unit: str
    min: float
    max: float
    rate: float
    tau_s: float
    sign: float
    feeds: tuple[str, ...]
    role: str | None = None
    provenance: dict[str, dict[str, JsonValue]] = field(default_factory=dict, compare=False)

    def clip(self, value: float) -> float:
        """``value`` inside the position limits."""
        return min(max(float(value), self.min), self.max)


@dataclass(frozen=True)
class FcsDeclaration:
    """The ``fcs:`` of an aircraft file: ``f16``, ``none`` or ``module:function``.

    Attributes
    ----------
    kind
        ``"f16"``, ``"none"`` or ``"callable"``.
    text
        As written in the file.
    function
        The imported callable (``kind == "callable"`` only).
    """

    kind: str
    text: str
    function: FcsCallable | None = field(default=None, compare=False)


def _number_entry(
    surface: dict[str, JsonValue],
    key: str,
    unit: str,
    where: str,
    references: Mapping[str, str] | None,
) -> tuple[float, dict[str, JsonValue]]:
    entry = surface.get(key)
    label = f"{where}.{key}"
    if not isinstance(entry, dict) or "value" not in entry:
        raise AircraftDataError(f"{label} is missing (need a mapping with 'value')")
    extra = sorted(set(entry) - _ENTRY_KEYS)
    if extra:
        raise AircraftDataError(f"{label}: unknown key {extra[0]!r}")
    if str(entry.get("unit", "")) != unit:
        raise AircraftDataError(f"{label}: unit {entry.get('unit')!r} but the field is in {unit!r}")
    if references is not None:
        if entry.get("source") not in references:
            raise AircraftDataError(f"{label}: source {entry.get('source')!r} is not in references")
        if entry.get("status") not in _STATUSES:
            raise AircraftDataError(
                f"{label}: status {entry.get('status')!r} (use {', '.join(sorted(_STATUSES))})"
            )
    value = entry["value"]
    if isinstance(value, str) and value.strip().lower() in ("inf", ".inf", "none"):
        value = math.inf
    if isinstance(value, bool) or not isinstance(value, int | float) or math.isnan(value):
        raise AircraftDataError(f"{label}: value must be a number, got {value!r}")
    return float(value), {k: v for k, v in entry.items() if k != "value"}


def parse_surfaces(
    section: JsonValue, where: str, references: Mapping[str, str] | None = None
) -> tuple[Surface, ...]:
    """The ``surfaces:`` section of an aircraft file, validated (one-line errors).

    ``references`` None: the entries' ``source`` and ``status`` are not checked (an imported
    JSBSim aircraft gives the XML file and line as source).
    """
    if section is None:
        return ()
    if not isinstance(section, dict):
        raise AircraftDataError(f"{where}: surfaces must be a mapping of surface name to surface")
    out = []
    fed: dict[str, str] = {}
    roles: dict[str, str] = {}
    for name, surface in section.items():
        label = f"{where}: surfaces.{name}"
        if not isinstance(surface, dict):
            raise AircraftDataError(f"{label} must be a mapping")
        unknown = sorted(set(surface) - _SURFACE_KEYS)
        if unknown:
            raise AircraftDataError(f"{label}: {unknown[0]!r} is not a surface key")
        unit = str(surface.get("unit", ""))
        if unit not in SURFACE_UNITS:
            raise AircraftDataError(f"{label}: unit {unit!r} (use {', '.join(SURFACE_UNITS)})")
        provenance: dict[str, dict[str, JsonValue]] = {}
        low, provenance["min"] = _number_entry(surface, "min", unit, label, references)
        high, provenance["max"] = _number_entry(surface, "max", unit, label, references)
        rate, provenance["rate"] = _number_entry(surface, "rate", f"{unit}/s", label, references)
        if not (math.isfinite(low) and math.isfinite(high) and low <= high):
            raise AircraftDataError(
                f"{label}: need finite limits with min <= max, got {low}, {high}"
            )
        if not rate > 0.0:
            raise AircraftDataError(f"{label}: rate must be > 0 (inf for none), got {rate}")
        actuator = surface.get("actuator", "none")
        if actuator is None or (isinstance(actuator, str) and actuator.lower() == "none"):
            tau = 0.0
        else:
            tau, provenance["actuator"] = _number_entry(surface, "actuator", "s", label, references)
            if not (math.isfinite(tau) and tau > 0.0):
                raise AircraftDataError(
                    f"{label}: actuator time constant must be > 0 s (or none), got {tau}"
                )
        sign = surface.get("sign", 1)
        if isinstance(sign, bool) or sign not in (1, -1):
            raise AircraftDataError(f"{label}: sign must be +1 or -1, got {sign!r}")
        feeds = surface.get("feeds", [name])
        if isinstance(feeds, str):
            feeds = [feeds]
        if not isinstance(feeds, list) or not feeds or not all(isinstance(f, str) for f in feeds):
            raise AircraftDataError(f"{label}: feeds must be a list of build-up input names")
        for item in feeds:
            if item in fed:
                raise AircraftDataError(
                    f"{label}: build-up input {item!r} is fed by surface {fed[item]!r} already"
                )
            fed[item] = str(name)
        role = surface.get("role")
        if role is not None and role not in ROLES:
            raise AircraftDataError(f"{label}: role {role!r} (use {', '.join(ROLES)} or leave out)")
        if role is not None:
            if role in roles:
                raise AircraftDataError(
                    f"{label}: role {role!r} is surface {roles[role]!r}'s already"
                )
            roles[role] = str(name)
        out.append(
            Surface(
                name=str(name),
                unit=unit,
                min=low,
                max=high,
                rate=rate,
                tau_s=tau,
                sign=float(sign),
                feeds=tuple(feeds),
                role=role,
                provenance=provenance,
            )
        )
    return tuple(out)


def parse_fcs(value: JsonValue, where: str, folder: Path, default: str) -> FcsDeclaration:
    """The ``fcs:`` of an aircraft file; a ``module:function`` is imported now.

    Raises
    ------
    AircraftDataError
        An unknown name, or a callable that does not import or is not callable.
    """
    text = default if value is None else str(value).strip()
    if text in FCS_KINDS:
        return FcsDeclaration(kind=text, text=text)
    if not _CALLABLE.match(text):
        raise AircraftDataError(f"{where}: fcs {text!r} is not f16, none or module:function")
    module_name, function_name = text.split(":")
    added = str(folder) not in sys.path
    if added:
        sys.path.insert(0, str(folder))
    try:
        module = importlib.import_module(module_name)
    except Exception as error:
        raise AircraftDataError(
            f"{where}: fcs {text!r}: module {module_name!r} does not import "
            f"({type(error).__name__}: {str(error)[:120]})"
        ) from None
    finally:
        if added:
            sys.path.remove(str(folder))
    function = getattr(module, function_name, None)
    if not callable(function):
        raise AircraftDataError(
            f"{where}: fcs {text!r}: module {module_name!r} has no callable {function_name!r}"
        )
    return FcsDeclaration(kind="callable", text=text, function=function)
