"""Aircraft data for the 6-DOF simulation: geometry, mass properties, engine, thrust vectoring.

- :mod:`~highalpha.aircraft.geometry`: :class:`ReferenceGeometry`, :class:`MassProperties` and
  the aircraft reference frame (origin at the moment reference point, x forward, y right, z down).
- :mod:`~highalpha.aircraft.engine`: TP-1538 Table VI thrust and the Stevens & Lewis power lag
  (compiled kernels plus :class:`F16Engine`).
- :mod:`~highalpha.aircraft.thrust_vectoring`: nozzle forces and moments about the c.g. and the
  sign convention of the pitch/yaw deflections.
- :mod:`~highalpha.aircraft.aircraft_data`: the F-16 data file with provenance,
  :func:`load_aircraft`.
- :mod:`~highalpha.builders.f100_engine`: builds the ``f100_engine`` database from ``shared/data``.
"""

from highalpha.aircraft.aircraft_data import (
    AircraftData,
    EngineInstallation,
    bundled_aircraft,
    load_aircraft,
)
from highalpha.aircraft.engine import (
    MILITARY_POWER,
    PROPULSION_CHANNELS,
    VARIANTS,
    EngineError,
    F16Engine,
    commanded_power,
    power_level_step,
    power_rate,
    power_rates,
    reciprocal_time_constant,
    throttle_for_power,
    thrust_lbf,
)
from highalpha.aircraft.geometry import (
    STANDARD_GRAVITY_FT_S2,
    AircraftDataError,
    MassProperties,
    MassPropertiesPacked,
    ReferenceGeometry,
    field_units,
)
from highalpha.aircraft.thrust_vectoring import (
    NozzleLimits,
    ThrustVectoringNozzle,
    limit_deflection,
    limit_deflection_array,
    thrust_direction,
    thrust_forces_moments,
    thrust_forces_moments_array,
)

__all__ = [
    "MILITARY_POWER",
    "PROPULSION_CHANNELS",
    "STANDARD_GRAVITY_FT_S2",
    "VARIANTS",
    "AircraftData",
    "AircraftDataError",
    "EngineError",
    "EngineInstallation",
    "F16Engine",
    "MassProperties",
    "MassPropertiesPacked",
    "NozzleLimits",
    "ReferenceGeometry",
    "ThrustVectoringNozzle",
    "bundled_aircraft",
    "commanded_power",
    "field_units",
    "limit_deflection",
    "limit_deflection_array",
    "load_aircraft",
    "power_level_step",
    "power_rate",
    "power_rates",
    "reciprocal_time_constant",
    "throttle_for_power",
    "thrust_direction",
    "thrust_forces_moments",
    "thrust_forces_moments_array",
    "thrust_lbf",
]
