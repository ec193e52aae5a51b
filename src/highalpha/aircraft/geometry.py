"""Reference geometry and mass properties of an aircraft, with units declared on every field.

Aircraft reference frame
------------------------
Positions on the airframe (c.g., nozzle exit, sensors) are body-fixed vectors in feet in the
*aircraft reference frame*:

- origin at the **moment reference point** (for the F-16 of NASA TP-1538: 0.35 c̄ on the mean
  aerodynamic chord, on the plane of symmetry, on the engine thrust line);
- ``x`` forward along the fuselage reference line, ``y`` to the right wing, ``z`` down
  (the usual body axes, so that a position is a body-axis vector).

The c.g. is given the way TP-1538 and the aerodynamic build-up use it: ``xcg`` as a fraction of c̄
measured **aft** from the leading edge of the mean aerodynamic chord, so a c.g. aft of the
reference (``xcg > xcg_ref``) sits at negative ``x``::

    cg_position_ft = (-(xcg - xcg_ref) * cbar, ycg, zcg)

Products of inertia follow the usual flight-dynamics definition ``Ixz = ∫ x z dm`` in body axes, so
the inertia tensor is ``[[Ixx, 0, -Ixz], [0, Iyy, 0], [-Ixz, 0, Izz]]`` and TP-1538's
``Ixz = 982 slug ft^2`` enters the moment equations as ``Ixx pdot - Ixz (rdot + p q) + ...``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from highalpha.units import FT_PER_M, STANDARD_GRAVITY_FT_S2

__all__ = [
    "FT_PER_M",
    "STANDARD_GRAVITY_FT_S2",
    "AircraftDataError",
    "MassProperties",
    "MassPropertiesPacked",
    "ReferenceGeometry",
    "field_units",
]


class AircraftDataError(ValueError):
    """Aircraft data (geometry, mass, engine, nozzle, data file) is missing or not physical."""


def _unit(unit: str, doc: str) -> Any:  # as dataclasses.field: stands for any field value
    return field(metadata={"unit": unit, "doc": doc})


def field_units(cls_or_instance: object) -> dict[str, str]:
    """The declared unit of every field of a dataclass of this module (``"1"`` = dimensionless)."""
    return {f.name: f.metadata["unit"] for f in dataclasses.fields(cls_or_instance)}


def _check_finite_positive(owner: str, **values: float) -> None:
    for name, value in values.items():
        if not isinstance(value, int | float) or not math.isfinite(value) or value <= 0.0:
            raise AircraftDataError(
                f"{owner}: {name} must be a finite positive number, got {value!r}"
            )


def _check_finite(owner: str, **values: float) -> None:
    for name, value in values.items():
        if not isinstance(value, int | float) or not math.isfinite(value):
            raise AircraftDataError(f"{owner}: {name} must be a finite number, got {value!r}")


@dataclass(frozen=True)
class ReferenceGeometry:
    """Reference areas and lengths that make the aerodynamic coefficients dimensional.

    Attributes
    ----------
    wing_area
        Reference wing area S (ft^2).
    span
        Reference span b (ft).
    mean_aerodynamic_chord
        Mean aerodynamic chord c̄ (ft).
    moment_reference_xcg
        Position of the moment reference point along the MAC, as a fraction of c̄ aft of its
        leading edge (the tables' moments act about this point).
    """

    wing_area: float = _unit("ft^2", "reference wing area S")
    span: float = _unit("ft", "reference span b")
    mean_aerodynamic_chord: float = _unit("ft", "mean aerodynamic chord c̄")
    moment_reference_xcg: float = _unit("1", "moment reference point, fraction of c̄ from MAC LE")

    def __post_init__(self) -> None:
        _check_finite_positive(
            "reference geometry",
            wing_area=self.wing_area,
            span=self.span,
            mean_aerodynamic_chord=self.mean_aerodynamic_chord,
        )
        _check_finite("reference geometry", moment_reference_xcg=self.moment_reference_xcg)

    @property
    def aspect_ratio(self) -> float:
        """b^2 / S (dimensionless)."""
        return self.span**2 / self.wing_area


class MassPropertiesPacked(NamedTuple):
    """Mass properties as plain floats for compiled code (slug, slug ft^2, ft).

    ``cg_x, cg_y, cg_z`` are the c.g. position in the aircraft reference frame (ft).
    """

    mass: float
    ixx: float
    iyy: float
    izz: float
    ixz: float
    cg_x: float
    cg_y: float
    cg_z: float


@dataclass(frozen=True)
class MassProperties:
    """Weight, inertias and c.g. position for one run (vary them with :meth:`with_changes`).

    Attributes
    ----------
    weight
        Gross weight W (lbf) at standard gravity; mass = W / g0.
    ixx, iyy, izz
        Moments of inertia about the body axes through the c.g. (slug ft^2).
    ixz
        Product of inertia ``∫ x z dm`` in body axes (slug ft^2).
    xcg
        C.g. position along the MAC, fraction of c̄ aft of the MAC leading edge.
    ycg, zcg
        Lateral (right positive) and vertical (down positive) c.g. offsets from the moment
        reference point (ft).
    """

    weight: float = _unit("lbf", "gross weight W at standard gravity")
    ixx: float = _unit("slug*ft^2", "roll moment of inertia about the c.g.")
    iyy: float = _unit("slug*ft^2", "pitch moment of inertia about the c.g.")
    izz: float = _unit("slug*ft^2", "yaw moment of inertia about the c.g.")
    ixz: float = _unit("slug*ft^2", "product of inertia, integral of x z dm, body axes")
    xcg: float = _unit("1", "c.g., fraction of c̄ aft of the MAC leading edge")
    ycg: float = _unit("ft", "c.g. lateral offset from the reference point, right positive")
    zcg: float = _unit("ft", "c.g. vertical offset from the reference point, down positive")

    def __post_init__(self) -> None:
        _check_finite_positive(
            "mass properties", weight=self.weight, ixx=self.ixx, iyy=self.iyy, izz=self.izz
        )
        _check_finite("mass properties", ixz=self.ixz, xcg=self.xcg, ycg=self.ycg, zcg=self.zcg)
        # A real body has a positive definite tensor whose principal moments obey the triangle
        # inequality (each is at most the sum of the other two).
        principal = np.linalg.eigvalsh(self.inertia_tensor())
        if principal[0] <= 0.0:
            raise AircraftDataError(
                f"mass properties: inertia tensor is not positive definite (Ixz={self.ixz:g} is "
                f"too large for Ixx={self.ixx:g}, Izz={self.izz:g})"
            )
        largest = principal[2]
        if largest > principal[0] + principal[1] + 1e-9 * largest:
            raise AircraftDataError(
                "mass properties: principal moments "
                f"{principal[0]:.6g}, {principal[1]:.6g}, {principal[2]:.6g} slug ft^2 violate "
                "the triangle inequality (no real mass distribution has them)"
            )

    @property
    def mass(self) -> float:
        """Mass (slug) = weight / standard gravity."""
        return self.weight / STANDARD_GRAVITY_FT_S2

    def inertia_tensor(self) -> NDArray[np.float64]:
        """The 3x3 inertia tensor about the c.g. in body axes (slug ft^2)."""
        return np.array(
            [[self.ixx, 0.0, -self.ixz], [0.0, self.iyy, 0.0], [-self.ixz, 0.0, self.izz]]
        )

    def cg_position_ft(self, geometry: ReferenceGeometry) -> NDArray[np.float64]:
        """C.g. position in the aircraft reference frame (ft): x forward, y right, z down."""
        dx = (geometry.moment_reference_xcg - self.xcg) * geometry.mean_aerodynamic_chord
        return np.array([dx, self.ycg, self.zcg])

    def with_changes(self, **changes: float) -> MassProperties:
        """A copy with some fields replaced (e.g. ``xcg=0.30`` or ``weight=18000.0``), validated."""
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            names = ", ".join(f.name for f in dataclasses.fields(self))
            raise AircraftDataError(
                f"mass properties: unknown field {sorted(unknown)}; use {names}"
            )
        return dataclasses.replace(self, **changes)

    def packed(self, geometry: ReferenceGeometry) -> MassPropertiesPacked:
        """Plain floats for a compiled simulation step."""
        cg = self.cg_position_ft(geometry)
        return MassPropertiesPacked(
            float(self.mass),
            float(self.ixx),
            float(self.iyy),
            float(self.izz),
            float(self.ixz),
            float(cg[0]),
            float(cg[1]),
            float(cg[2]),
        )
