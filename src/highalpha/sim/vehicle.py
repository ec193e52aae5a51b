"""A simulated vehicle: aerodynamic model, airframe data, engine, FCS and Earth model, packed.

:class:`Vehicle` gathers the pieces the compiled step (:mod:`highalpha.sim.step`) needs and packs
them into plain arrays once: the aerodynamic tables and build-up, the engine tables, a vehicle
parameter vector (``VP_*``), the FCS parameter vector for a sample time, and the Earth model's
kernels and parameters. It is immutable; variants (another c.g., FCS off, no aerodynamics for an
analytic check, a WGS-84 Earth) are made with :meth:`Vehicle.replace` or the ``with_*`` helpers.

Plugging in another Earth model
-------------------------------
The step selects the Earth model's kernels by :attr:`Vehicle.earth_kind` (flat or WGS-84, both
compiled in). A new model needs its ``derivatives`` and ``air_relative_motion`` kernels (the
:class:`highalpha.dynamics.EarthModel` interface) added as a branch of ``_rigid_body`` and
``_air_motion`` in :mod:`highalpha.sim.step`, an ``EARTH_*`` code in :mod:`highalpha.sim.layout`,
and an entry in :data:`EARTH_KINDS` and :func:`initial_state_from_flight` here.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from highalpha.aero import AeroModel, load_model
from highalpha.aircraft import AircraftData, F16Engine, load_aircraft
from highalpha.aircraft.geometry import STANDARD_GRAVITY_FT_S2
from highalpha.dynamics.earth import (
    EarthModel,
    flat_earth,
    flat_earth_initial_state,
    wgs84_initial_state,
)
from highalpha.dynamics.rigid_body import check_mass_properties
from highalpha.dynamics.rotations import dcm_body_from_ned, quaternion_from_euler
from highalpha.fcs import F16FcsParameters
from highalpha.sim import layout as sim_layout

__all__ = [
    "EARTH_KINDS",
    "SimulationError",
    "Vehicle",
    "channel_inputs",
    "f16",
    "initial_state_from_flight",
]

#: Earth-model names the compiled step knows, and their codes.
EARTH_KINDS = {"flat": sim_layout.EARTH_FLAT, "wgs84": sim_layout.EARTH_WGS84}


class SimulationError(ValueError):
    """A simulation is set up wrongly (vehicle, inputs, options); the message names the problem."""


@dataclass(frozen=True)
class Vehicle:
    """Everything a 6-DOF run of one aircraft needs, validated and packed for compiled code.

    Attributes
    ----------
    model
        Aerodynamic model. Its inputs are fed by name from the simulation variables
        :data:`highalpha.sim.layout.SIM_VARIABLES`, then from the model channels; any other
        input takes its declared default. A model without an ``xcg`` input gives its moments
        about the moment reference point and the step transfers them to the c.g.; one with it
        transfers along x itself (as the F-16 build-up's ``cg_transfer`` components do).
    aircraft
        Geometry, mass properties, engine installation and nozzle (:func:`load_aircraft`).
    engine
        Thrust tables and power lag (None: recorded propulsion or none).
    fcs
        Control-law parameters (switches, gains, limits, actuators).
    earth
        Earth model (flat non-rotating with constant gravity by default).
    sensor_position_ft
        Accelerometer position in the aircraft reference frame (origin at the moment reference
        point, x forward, y right, z down), ft; the ``*_sensor`` channels are read there.
    aerodynamics, thrust
        Switch the aerodynamic and propulsive forces off (analytic checks).
    engine_momentum
        Engine angular momentum along +x body, slug ft^2/s (default: the aircraft data's).
    channels
        Model channels: aerodynamic-model inputs that are not simulation variables and that a
        run feeds from its input table (an aircraft's own surfaces, a flap, a recorded
        quantity), by name; linear over a step; recorded as ``input.<name>``.
    propulsion
        ``"tables"``: the engine's thrust tables and power lag, turned by the nozzle;
        ``"recorded"``: the propulsive forces and moments are the six
        :data:`~highalpha.sim.layout.PROPULSION_CHANNELS` of the inputs (which come first in
        :meth:`model_channels`); no engine tables or nozzle are needed.
    """

    model: AeroModel
    aircraft: AircraftData
    engine: F16Engine | None
    fcs: F16FcsParameters = field(default_factory=F16FcsParameters)
    earth: EarthModel = field(default_factory=flat_earth)
    sensor_position_ft: tuple[float, float, float] = (0.0, 0.0, 0.0)
    aerodynamics: bool = True
    thrust: bool = True
    engine_momentum: float | None = None
    channels: tuple[str, ...] = ()
    propulsion: str = "tables"

    def __post_init__(self) -> None:
        if self.earth.name not in EARTH_KINDS:
            raise SimulationError(
                f"Earth model {self.earth.name!r} is not compiled into the step; "
                f"known: {sorted(EARTH_KINDS)}"
            )
        position = tuple(float(v) for v in self.sensor_position_ft)
        if len(position) != 3 or not np.all(np.isfinite(position)):
            raise SimulationError(f"sensor_position_ft must be 3 finite numbers, got {position}")
        object.__setattr__(self, "sensor_position_ft", position)
        mass = self.aircraft.mass
        check_mass_properties(mass.mass, np.array([mass.ixx, mass.iyy, mass.izz, mass.ixz]))
        if self.propulsion not in ("tables", "recorded"):
            raise SimulationError(
                f"propulsion must be 'tables' or 'recorded', got {self.propulsion!r}"
            )
        if self.propulsion == "tables" and self.engine is None:
            raise SimulationError("propulsion 'tables' needs an engine (or use 'recorded')")
        if self.propulsion == "tables" and self.aircraft.nozzle is None:
            raise SimulationError(
                f"aircraft {self.aircraft.name}: propulsion 'tables' needs a nozzle position"
            )
        channels = tuple(str(c) for c in self.channels)
        object.__setattr__(self, "channels", channels)
        inputs = {item.name for item in self.model.compiled.inputs}
        reserved = {name for name, _ in sim_layout.PROPULSION_CHANNELS}
        for name in channels:
            if name in sim_layout.SIM_VARIABLES or name in sim_layout.INPUT_CHANNELS:
                raise SimulationError(
                    f"model channel {name!r} is a simulation variable or input channel already"
                )
            if name in reserved or name not in inputs:
                raise SimulationError(
                    f"model channel {name!r} is not an input of aerodynamic model "
                    f"{self.model.name!r}"
                )
        if len(set(channels)) != len(channels):
            raise SimulationError(f"model channels repeat a name: {', '.join(channels)}")
        unknown = [
            item.name
            for item in self.model.compiled.inputs
            if item.name not in sim_layout.SIM_VARIABLES
            and item.name not in channels
            and item.default is None
        ]
        if unknown:
            raise SimulationError(
                f"aerodynamic model input {unknown[0]!r} has no default and is neither a "
                f"simulation variable ({', '.join(sim_layout.SIM_VARIABLES)}) nor a model channel"
            )

    # ------------------------------------------------------------------ variants
    def replace(self, **changes: object) -> Vehicle:
        """A copy with fields replaced (``fcs=...``, ``earth=...``, ``aerodynamics=False``...)."""
        return dataclasses.replace(self, **changes)

    def with_mass(self, **changes: float) -> Vehicle:
        """A copy with mass properties changed (``xcg=0.30``, ``weight=18000.0``, ``ixz=0.0``)."""
        return self.replace(aircraft=self.aircraft.with_mass(**changes))

    def model_channels(self) -> tuple[str, ...]:
        """Channels the run feeds from its inputs, in kernel order (propulsion first)."""
        propulsion = (
            tuple(name for name, _ in sim_layout.PROPULSION_CHANNELS)
            if self.propulsion == "recorded"
            else ()
        )
        return (*propulsion, *self.channels)

    def model_channel_units(self) -> dict[str, str]:
        """Unit of every model channel (the model input's declared unit)."""
        units = {item.name: item.unit for item in self.model.compiled.inputs}
        units |= dict(sim_layout.PROPULSION_CHANNELS)
        return {name: units.get(name, "") for name in self.model_channels()}

    def base_channels(self) -> NDArray[np.float64]:
        """Model-channel values where the inputs have none (model defaults; propulsion 0)."""
        defaults = {
            item.name: (float(item.default) if item.default is not None else np.nan)
            for item in self.model.compiled.inputs
        }
        return np.array([defaults.get(name, 0.0) for name in self.model_channels()])

    def with_fcs(self, **changes: object) -> Vehicle:
        """A copy with FCS parameters changed (``fcs_on=False``, ``g_command_max=9.0``...)."""
        return self.replace(fcs=dataclasses.replace(self.fcs, **changes))

    # ------------------------------------------------------------------ packing
    @property
    def earth_kind(self) -> int:
        """Code of the Earth model in the compiled step."""
        return EARTH_KINDS[self.earth.name]

    @property
    def component_keys(self) -> tuple[str, ...]:
        """Aerodynamic components in record order (``CX.basic``, ...)."""
        return self.model.component_keys

    @property
    def mass_slug(self) -> float:
        """Mass, slug."""
        return float(self.aircraft.mass.mass)

    def cg_position_ft(self) -> NDArray[np.float64]:
        """C.g. in the aircraft reference frame, ft."""
        return self.aircraft.cg_position_ft()

    def parameter_vector(self) -> NDArray[np.float64]:
        """The ``VP_*`` vector of the compiled step."""
        mass = self.aircraft.mass
        geometry = self.aircraft.geometry
        cg = self.cg_position_ft()
        vector = np.zeros(sim_layout.N_VEHICLE_PARAMETERS)
        vector[sim_layout.VP_MASS] = mass.mass
        vector[sim_layout.VP_IXX] = mass.ixx
        vector[sim_layout.VP_IYY] = mass.iyy
        vector[sim_layout.VP_IZZ] = mass.izz
        vector[sim_layout.VP_IXZ] = mass.ixz
        vector[sim_layout.VP_CG_X : sim_layout.VP_CG_Z + 1] = cg
        vector[sim_layout.VP_XCG] = mass.xcg
        vector[sim_layout.VP_S] = geometry.wing_area
        vector[sim_layout.VP_B] = geometry.span
        vector[sim_layout.VP_CBAR] = geometry.mean_aerodynamic_chord
        if self.engine_momentum is not None:
            vector[sim_layout.VP_ENGINE_MOMENTUM] = self.engine_momentum
        elif self.engine is not None:
            vector[sim_layout.VP_ENGINE_MOMENTUM] = self.engine.angular_momentum
        if self.aircraft.nozzle is not None:
            vector[sim_layout.VP_NOZZLE_X : sim_layout.VP_NOZZLE_Z + 1] = (
                self.aircraft.nozzle.position_ft
            )
        vector[sim_layout.VP_SENSOR_X : sim_layout.VP_SENSOR_Z + 1] = self.sensor_position_ft
        vector[sim_layout.VP_AERO_ON] = float(self.aerodynamics)
        vector[sim_layout.VP_THRUST_ON] = float(self.thrust)
        vector[sim_layout.VP_G0] = STANDARD_GRAVITY_FT_S2
        vector[sim_layout.VP_WEIGHT] = mass.weight
        names = {item.name for item in self.model.compiled.inputs}
        vector[sim_layout.VP_TRANSFER_X] = float("xcg" not in names)
        vector[sim_layout.VP_PROPULSION_RECORDED] = float(self.propulsion == "recorded")
        return vector

    def aero_input_map(self) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Per model input: the simulation variable feeding it (or -1) and its default."""
        codes = np.full(len(self.model.compiled.inputs), -1, dtype=np.int64)
        defaults = np.zeros(len(self.model.compiled.inputs))
        channels = self.model_channels()
        for k, item in enumerate(self.model.compiled.inputs):
            if item.name in sim_layout.SIM_VARIABLES:
                codes[k] = sim_layout.SIM_VARIABLES.index(item.name)
            elif item.name in channels:
                codes[k] = sim_layout.N_SIM_VARIABLES + channels.index(item.name)
            else:
                defaults[k] = float(item.default)  # checked in __post_init__
        return codes, defaults

    def fcs_vector(self, dt: float) -> NDArray[np.float64]:
        """FCS parameter vector for sample time ``dt`` (s)."""
        return self.fcs.to_vector(dt)

    def state_names(self) -> tuple[str, ...]:
        """Names of the 14 simulation states (the Earth model's 13, then ``power_percent``)."""
        return (*self.earth.state_names, "power_percent")

    def state_units(self) -> tuple[str, ...]:
        """Units of the 14 simulation states."""
        return (*self.earth.state_units, "%")

    def channel_names(self) -> list[str]:
        """Record channels: fixed channels, ``state.<name>``, ``input.<model channel>``, then
        ``<coefficient>.<component>``."""
        return [
            *(name for name, _ in sim_layout.CHANNELS),
            *(f"state.{name}" for name in self.state_names()),
            *(f"input.{name}" for name in self.model_channels()),
            *self.component_keys,
        ]

    def channel_units(self) -> dict[str, str]:
        """Unit of every record channel."""
        units = dict(sim_layout.CHANNELS)
        units |= {
            f"state.{n}": u for n, u in zip(self.state_names(), self.state_units(), strict=True)
        }
        units |= {f"input.{n}": u for n, u in self.model_channel_units().items()}
        units |= {key: "1" for key in self.component_keys}
        return units


def channel_inputs(model: AeroModel) -> tuple[str, ...]:
    """The model's inputs the simulation does not compute: what its model channels may feed."""
    reserved = {*sim_layout.SIM_VARIABLES, *sim_layout.INPUT_CHANNELS}
    reserved |= {name for name, _ in sim_layout.PROPULSION_CHANNELS}
    return tuple(item.name for item in model.compiled.inputs if item.name not in reserved)


def f16(
    *,
    fcs: F16FcsParameters | None = None,
    earth: EarthModel | None = None,
    aero: AeroModel | str = "f16",
    aircraft: AircraftData | str = "f16",
    sensor_position_ft: tuple[float, float, float] = (0.0, 0.0, 0.0),
    **mass_changes: float,
) -> Vehicle:
    """The F-16 of TP-1538: default database, aircraft data, F100 thrust, FCS, flat Earth.

    Parameters
    ----------
    fcs
        FCS parameters (default :class:`F16FcsParameters()`, all channels on).
    earth
        Earth model (default :func:`flat_earth`).
    aero, aircraft
        Model or database name / aircraft data or file name.
    sensor_position_ft
        Accelerometer position, aircraft reference frame, ft.
    **mass_changes
        Mass-property overrides, e.g. ``xcg=0.30``.
    """
    model = load_model(aero) if isinstance(aero, str) else aero
    data = load_aircraft(aircraft) if isinstance(aircraft, str) else aircraft
    if mass_changes:
        data = data.with_mass(**mass_changes)
    return Vehicle(
        model=model,
        aircraft=data,
        engine=data.make_engine(),
        fcs=fcs if fcs is not None else F16FcsParameters(),
        earth=earth if earth is not None else flat_earth(),
        sensor_position_ft=sensor_position_ft,
    )


def initial_state_from_flight(
    vehicle: Vehicle | EarthModel,
    *,
    altitude_ft: float,
    velocity_body_ft_s: tuple[float, float, float],
    euler_rad: tuple[float, float, float],
    body_rates_rad_s: tuple[float, float, float],
    power_percent: float,
    latitude_deg: float = 0.0,
    longitude_deg: float = 0.0,
) -> NDArray[np.float64]:
    """The 14-element simulation state of a flight condition, in the vehicle's Earth model.

    Body rates are relative to the local NED axes (the flat Earth's inertial rates); for the
    rotating WGS-84 Earth the Earth rate and the transport rate of the local-level frame are
    added, so the state holds inertial rates, and the velocity is Earth-relative.
    ``latitude_deg``/``longitude_deg`` are used by WGS-84 only. Only the vehicle's Earth model
    is used (it may be given alone).
    """
    earth = vehicle if isinstance(vehicle, EarthModel) else vehicle.earth
    state = np.empty(sim_layout.N_SIM_STATES)
    if earth.name == "flat":
        state[:13] = flat_earth_initial_state(
            altitude_ft=altitude_ft,
            velocity_body_ft_s=velocity_body_ft_s,
            euler_rad=euler_rad,
            body_rates_rad_s=body_rates_rad_s,
        )
    elif earth.name == "wgs84":
        params = earth.params
        c_bn = dcm_body_from_ned(quaternion_from_euler(*map(float, euler_rad)))
        velocity_ned = c_bn.T @ np.asarray(velocity_body_ft_s, dtype=float)
        latitude = np.radians(latitude_deg)
        omega_earth = params[2]
        # The state carries inertial body rates: add the Earth rate and the transport rate of the
        # local-level frame over the ellipsoid (meridian and prime-vertical radii), both in NED,
        # so that a condition that is steady relative to the local level stays so.
        a, flattening = params[0], params[1]
        e2 = flattening * (2.0 - flattening)
        sin_lat = np.sin(latitude)
        prime = a / np.sqrt(1.0 - e2 * sin_lat**2)
        meridian = prime * (1.0 - e2) / (1.0 - e2 * sin_lat**2)
        v_north, v_east = velocity_ned[0], velocity_ned[1]
        transport = np.array(
            [
                v_east / (prime + altitude_ft),
                -v_north / (meridian + altitude_ft),
                -v_east * np.tan(latitude) / (prime + altitude_ft),
            ]
        )
        earth = np.array([omega_earth * np.cos(latitude), 0.0, -omega_earth * sin_lat])
        earth_rate_body = c_bn @ (earth + transport)
        state[:13] = wgs84_initial_state(
            latitude_rad=latitude,
            longitude_rad=np.radians(longitude_deg),
            height_ft=altitude_ft,
            velocity_ned_ft_s=tuple(velocity_ned),
            euler_rad=euler_rad,
            body_rates_inertial_rad_s=tuple(np.asarray(body_rates_rad_s) + earth_rate_body),
            params=params,
        )
    else:  # pragma: no cover - guarded by Vehicle.__post_init__
        raise SimulationError(f"no initial-state conversion for Earth model {earth.name!r}")
    state[sim_layout.X_POWER] = power_percent
    return state
