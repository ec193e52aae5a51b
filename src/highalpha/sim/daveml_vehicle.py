"""A vehicle defined by DAVE-ML models: aerodynamics, propulsion, control laws, mass properties.

>>> from highalpha.sim import daveml_vehicle                                 # doctest: +SKIP
>>> sphere = daveml_vehicle("models/cannonball_inertia.dml", "models/cannonball_aero.dml",
...                         aero_axes="wind")

:class:`DaveMLVehicle` is the second kind of vehicle :func:`highalpha.sim.simulate` flies (the
first is the native build-up, :class:`highalpha.sim.Vehicle`). It holds what belongs to the
aircraft and its models: the compiled DAVE-ML models (:mod:`highalpha.daveml.compiled`), the
mass properties the inertia model gives, the reference geometry, which variable of each model
carries which quantity (by AIAA standard name), which body rates the models see and any model
variable held at a given value. What belongs to a run (commands, wind, planet, integrator,
initial condition) is given to :func:`highalpha.sim.simulate`
(:mod:`highalpha.sim.daveml_run`). The compiled step is :mod:`highalpha.sim.daveml_step`.

Models and the names they are read by
-------------------------------------
- aerodynamics, body axes (``aero_axes="body"``): inputs ``trueAirspeed``, ``angleOfAttack``,
  ``angleOfSideslip`` (deg), ``bodyAngularRate_Roll/Pitch/Yaw`` (rad/s), ``elevatorDeflection``,
  ``aileronDeflection``, ``rudderDeflection`` (deg); outputs ``aeroBodyForceCoefficient_X/Y/Z``
  and ``aeroBodyMomentCoefficient_Roll/Pitch/Yaw`` about the moment reference centre, with
  ``referenceWingArea``, ``referenceWingSpan``, ``referenceWingChord`` (1 if absent);
  wind axes (``aero_axes="wind"``): ``totalCoefficientOfDrag``, ``totalCoefficientOfLift`` in
  place of the X and Z body forces;
- propulsion: ``powerLeverAngle``, ``altitudeMSL``, ``mach`` to ``thrustBodyForce_X/Y/Z`` and
  ``thrustBodyMoment_Roll/Pitch/Yaw`` about the centre of mass;
- control laws: pilot controls, switches, commands and feedback (the names of
  :data:`CONTROL_NAMES`) to the surface deflections and the power lever;
- inertia: ``totalMass``, ``bodyMomentOfInertia_Roll/Pitch/Yaw``, ``bodyProductOfInertia_ZX``
  and ``bodyPositionOfCmWrtMrc_X/Y/Z`` (the aerodynamic moments are moved to the centre of mass
  with it); ``Ixy`` and ``Iyz`` must be zero.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from highalpha.daveml import DaveMLModel, read_daveml
from highalpha.daveml.compiled import CompiledModel, compile_model, make_workspace
from highalpha.dynamics.atmosphere import us1976
from highalpha.dynamics.rigid_body import check_mass_properties
from highalpha.sim import daveml_step as step
from highalpha.sim.vehicle import SimulationError

__all__ = [
    "AERO_AXES",
    "CONTROL_NAMES",
    "RATE_FRAMES",
    "DaveMLVehicle",
    "KernelArgs",
    "daveml_vehicle",
]

#: Aerodynamic-model conventions: coefficients in body axes or drag/lift in wind axes.
AERO_AXES = {"body": step.AERO_BODY_AXES, "wind": step.AERO_WIND_AXES}

#: Which body rates a model sees: relative to inertial space, to the Earth, to local NED axes.
RATE_FRAMES = {
    "inertial": step.RATES_INERTIAL,
    "earth": step.RATES_EARTH,
    "ned": step.RATES_NED,
}

_AERO_NAMES = {
    step.SA_VT: "trueAirspeed",
    step.SA_ALPHA: "angleOfAttack",
    step.SA_BETA: "angleOfSideslip",
    step.SA_P: "bodyAngularRate_Roll",
    step.SA_Q: "bodyAngularRate_Pitch",
    step.SA_R: "bodyAngularRate_Yaw",
    step.SA_EL: "elevatorDeflection",
    step.SA_AIL: "aileronDeflection",
    step.SA_RDR: "rudderDeflection",
    step.SA_C2: "aeroBodyForceCoefficient_Y",
    step.SA_C4: "aeroBodyMomentCoefficient_Roll",
    step.SA_C5: "aeroBodyMomentCoefficient_Pitch",
    step.SA_C6: "aeroBodyMomentCoefficient_Yaw",
    step.SA_AREA: "referenceWingArea",
    step.SA_SPAN: "referenceWingSpan",
    step.SA_CHORD: "referenceWingChord",
}
_AERO_AXES_NAMES = {
    step.AERO_BODY_AXES: {
        step.SA_C1: "aeroBodyForceCoefficient_X",
        step.SA_C3: "aeroBodyForceCoefficient_Z",
    },
    step.AERO_WIND_AXES: {
        step.SA_C1: "totalCoefficientOfDrag",
        step.SA_C3: "totalCoefficientOfLift",
    },
}
_PROP_NAMES = {
    step.SP_PWR: "powerLeverAngle",
    step.SP_ALT: "altitudeMSL",
    step.SP_MACH: "mach",
    step.SP_FX: "thrustBodyForce_X",
    step.SP_FY: "thrustBodyForce_Y",
    step.SP_FZ: "thrustBodyForce_Z",
    step.SP_L: "thrustBodyMoment_Roll",
    step.SP_M: "thrustBodyMoment_Pitch",
    step.SP_N: "thrustBodyMoment_Yaw",
}
#: Control-law variables by slot: pilot controls, switches, commands, feedback, outputs.
CONTROL_NAMES = {
    step.SC_THROTTLE: "pilotControl_throttle",
    step.SC_LONG: "pilotControl_long",
    step.SC_LAT: "pilotControl_lat",
    step.SC_PEDAL: "pilotControl_yaw",
    step.SC_SAS: "stabilityAugmentationOn_disc",
    step.SC_AP: "autopilotOn_disc",
    step.SC_KEAS_CMD: "equivalentAirspeedCommand",
    step.SC_ALT_CMD: "altitudeMslCommand",
    step.SC_LAT_OFFSET: "lateralDeviationError",
    step.SC_CHI_CMD: "trueBaseCourseCommand",
    step.SC_CIRCLE: "selectCircumnavigator_disc",
    step.SC_LATITUDE: "geLatitude",
    step.SC_LONGITUDE: "geLongitude",
    step.SC_ALT: "altitudeMsl",
    step.SC_VEQ: "equivalentAirspeed",
    step.SC_ALPHA: "angleOfAttack",
    step.SC_BETA: "angleOfSideslip",
    step.SC_PHI: "eulerAngle_Roll",
    step.SC_THETA: "eulerAngle_Pitch",
    step.SC_PSI: "eulerAngle_Yaw",
    step.SC_PB: "bodyAngularRate_Roll",
    step.SC_QB: "bodyAngularRate_Pitch",
    step.SC_RB: "bodyAngularRate_Yaw",
    step.SC_THROTTLE_TRIM: "trimmedPilotControl_throttle",
    step.SC_LONG_TRIM: "trimmedPilotControl_long",
    step.SC_EL: "elevatorDeflection",
    step.SC_AIL: "aileronDeflection",
    step.SC_RDR: "rudderDeflection",
    step.SC_PWR: "powerLeverAngle",
}

#: The tuple the compiled step takes (see :mod:`highalpha.sim.daveml_step`).
KernelArgs = tuple


def _slot_of(model: DaveMLModel, name: str) -> int:
    """Position of the variable named ``name`` in the model's value buffer (-1: none)."""
    matches = [v for v, d in model.variables.items() if d.name == name]
    return -1 if not matches else list(model.variables).index(matches[0])


@dataclass(frozen=True)
class DaveMLVehicle:
    """An aircraft (or a ballistic body) defined by DAVE-ML models, packed for the compiled step.

    Attributes
    ----------
    name
        For the history metadata.
    models
        Compiled models by role: ``"inertia"`` always; ``"aero"``, ``"prop"``, ``"control"``
        when the vehicle has them.
    parameters
        The vehicle's part of the step's parameter vector (``VP_*`` of
        :mod:`highalpha.sim.daveml_step`): mass, inertia, centre of mass, reference geometry,
        model kinds, rate conventions, sea-level density for equivalent airspeed.
    slots
        Position of each quantity in its model's value buffer (``S*_*``; -1: not in the model).
    aero_values, control_values
        Model variables held at a given value, by AIAA name (e.g. a drag coefficient switched
        off, a control law's design point).
    """

    name: str
    models: Mapping[str, CompiledModel] = field(repr=False)
    parameters: NDArray[np.float64] = field(repr=False)
    slots: NDArray[np.int64] = field(repr=False)
    aero_values: Mapping[str, float] = field(default_factory=dict)
    control_values: Mapping[str, float] = field(default_factory=dict)

    @property
    def has_control(self) -> bool:
        """True when a control-law model flies the vehicle (it can then be trimmed)."""
        return "control" in self.models

    @property
    def mass_slug(self) -> float:
        """Total mass, slug."""
        return float(self.parameters[step.VP_MASS])

    @property
    def inertia(self) -> tuple[float, float, float, float]:
        """``(Ixx, Iyy, Izz, Ixz)``, slug ft^2."""
        vp = self.parameters
        return (
            float(vp[step.VP_IXX]),
            float(vp[step.VP_IYY]),
            float(vp[step.VP_IZZ]),
            float(vp[step.VP_IXZ]),
        )

    def with_control_values(self, values: Mapping[str, float]) -> DaveMLVehicle:
        """The vehicle with control-law variables held at ``values`` (added to the present)."""
        self._check_names("control", values)
        return dataclasses.replace(self, control_values={**self.control_values, **values})

    def with_inertia(
        self,
        ixx: float | None = None,
        iyy: float | None = None,
        izz: float | None = None,
        ixz: float | None = None,
    ) -> DaveMLVehicle:
        """The vehicle with other moments or product of inertia (slug ft^2)."""
        vp = self.parameters.copy()
        for index, value in ((step.VP_IXX, ixx), (step.VP_IYY, iyy), (step.VP_IZZ, izz)):
            if value is not None:
                vp[index] = value
        if ixz is not None:
            vp[step.VP_IXZ] = ixz
        inertia = vp[[step.VP_IXX, step.VP_IYY, step.VP_IZZ, step.VP_IXZ]]
        check_mass_properties(float(vp[step.VP_MASS]), inertia)
        return dataclasses.replace(self, parameters=vp)

    def _check_names(self, role: str, values: Mapping[str, float]) -> None:
        model = self.models.get(role)
        if model is None:
            raise SimulationError(f"vehicle {self.name!r} has no {role} model")
        for name in values:
            if _slot_of(model.model, name) < 0:
                raise SimulationError(f"{model.model.source}: no variable named {name!r}")

    def kernel_args(self, vp: NDArray[np.float64], planet: NDArray[np.float64]) -> KernelArgs:
        """The compiled step's argument tuple for the parameter vector ``vp`` of a run.

        ``vp`` is :attr:`parameters` with the run's part filled in and ``planet`` the planet's
        parameters (:mod:`highalpha.sim.daveml_run`); each call gives fresh value buffers and
        workspaces.
        """
        # Every slot of the tuple needs a compiled program; unused ones repeat the inertia model.
        filler = self.models["inertia"]
        overrides = {"aero": self.aero_values, "control": self.control_values}
        programs, values, given, workspaces = [], [], [], []
        for key in ("aero", "prop", "control"):
            model = self.models.get(key, filler)
            programs.append(tuple(model.code))
            buffer = model.initial_values()
            mask = np.zeros(buffer.size, dtype=np.bool_)
            if key in self.models:
                for name, number in overrides.get(key, {}).items():
                    slot = _slot_of(model.model, name)
                    buffer[slot] = number
                    mask[slot] = True
            values.append(np.nan_to_num(buffer))
            given.append(mask)
            workspaces.append(make_workspace(model.code))
        inertia = np.array([vp[step.VP_IXX], vp[step.VP_IYY], vp[step.VP_IZZ], vp[step.VP_IXZ]])
        return (
            planet,
            vp,
            self.slots,
            tuple(programs),
            tuple(values),
            tuple(given),
            tuple(workspaces),
            np.zeros(step.N_HOLD),
            np.zeros(step.N_AUX),
            np.zeros(3),
            np.zeros(3),
            inertia,
        )


def _model(path: str | os.PathLike[str]) -> CompiledModel:
    return compile_model(read_daveml(path))


def _mass_properties(
    inertia: CompiledModel, inputs: Mapping[str, float], vp: NDArray[np.float64]
) -> None:
    m = inertia.model
    names = {d.name for d in m.variables.values()}
    for name in inputs:
        if name not in names:
            raise SimulationError(f"{m.source}: no variable named {name!r}")
    out = inertia.evaluate({m.var_id_of(name): value for name, value in inputs.items()})

    def value(name: str) -> float:
        return float(out[m.var_id_of(name)])

    if value("bodyProductOfInertia_XY") != 0.0 or value("bodyProductOfInertia_YZ") != 0.0:
        raise SimulationError(f"{m.source}: products of inertia Ixy, Iyz are not supported")
    vp[step.VP_MASS] = value("totalMass")
    vp[step.VP_IXX] = value("bodyMomentOfInertia_Roll")
    vp[step.VP_IYY] = value("bodyMomentOfInertia_Pitch")
    vp[step.VP_IZZ] = value("bodyMomentOfInertia_Yaw")
    vp[step.VP_IXZ] = value("bodyProductOfInertia_ZX")
    vp[step.VP_CM_X] = value("bodyPositionOfCmWrtMrc_X")
    vp[step.VP_CM_Y] = value("bodyPositionOfCmWrtMrc_Y")
    vp[step.VP_CM_Z] = value("bodyPositionOfCmWrtMrc_Z")


def daveml_vehicle(
    inertia: str | os.PathLike[str],
    aero: str | os.PathLike[str] | None = None,
    prop: str | os.PathLike[str] | None = None,
    control: str | os.PathLike[str] | None = None,
    *,
    aero_axes: str = "body",
    aero_unlimited: tuple[str, ...] = (),
    aero_values: Mapping[str, float] | None = None,
    inertia_inputs: Mapping[str, float] | None = None,
    aero_rates: str = "earth",
    control_rates: str = "earth",
    name: str = "",
) -> DaveMLVehicle:
    """Read, compile and pack the DAVE-ML models of one vehicle.

    Parameters
    ----------
    inertia, aero, prop, control
        DAVE-ML files (``.dml``); only the inertia model is required.
    aero_axes
        ``"body"`` (body-axis force and moment coefficients) or ``"wind"`` (drag and lift).
    aero_unlimited
        Aero-model variables (AIAA names) whose minValue/maxValue are not applied.
    aero_values
        Aero-model variables held at a value (e.g. ``{"totalCoefficientOfDrag": 0.0}``).
    inertia_inputs
        Inputs of the inertia model (e.g. the centre-of-mass position it is evaluated at).
    aero_rates, control_rates
        Which body rates the aerodynamic model and the control laws see: ``"earth"``,
        ``"ned"`` or ``"inertial"``.
    name
        For the history metadata (default: the inertia file's stem).

    Raises
    ------
    SimulationError
        For an unknown convention, a variable name a model does not have, or mass properties
        the step does not support.
    """
    for label, value in (("aero_rates", aero_rates), ("control_rates", control_rates)):
        if value not in RATE_FRAMES:
            raise SimulationError(f"{label} must be one of {sorted(RATE_FRAMES)}, got {value!r}")
    if aero_axes not in AERO_AXES:
        raise SimulationError(f"aero_axes must be one of {sorted(AERO_AXES)}, got {aero_axes!r}")
    vp = np.zeros(step.N_VP)
    slots = np.full(step.N_SLOTS, -1, dtype=np.int64)
    models: dict[str, CompiledModel] = {}
    if aero is not None:
        models["aero"] = _model(aero)
        vp[step.VP_AERO_KIND] = AERO_AXES[aero_axes]
        for variable in aero_unlimited:
            slot = _slot_of(models["aero"].model, variable)
            if slot < 0:
                raise SimulationError(f"{models['aero'].model.source}: no variable {variable!r}")
            models["aero"].without_limits(models["aero"].var_ids[slot])
    elif aero_unlimited or aero_values:
        raise SimulationError("aero_unlimited and aero_values need an aero model")
    if prop is not None:
        models["prop"] = _model(prop)
        vp[step.VP_HAS_PROP] = 1.0
    if control is not None:
        models["control"] = _model(control)
        vp[step.VP_CONTROL_KIND] = step.CONTROL_F16
    models["inertia"] = _model(inertia)
    _mass_properties(models["inertia"], inertia_inputs or {}, vp)
    # Reference geometry for aero models that give none (the cannonball gives only the area).
    vp[step.VP_AREA], vp[step.VP_SPAN], vp[step.VP_CHORD] = 1.0, 1.0, 1.0
    vp[step.VP_AERO_RATES] = RATE_FRAMES[aero_rates]
    vp[step.VP_CONTROL_RATES] = RATE_FRAMES[control_rates]
    vp[step.VP_RHO0] = float(us1976(0.0, "US").density)
    if "aero" in models:
        names = _AERO_NAMES | _AERO_AXES_NAMES[int(vp[step.VP_AERO_KIND])]
        for index, variable in names.items():
            slots[index] = _slot_of(models["aero"].model, variable)
    if "prop" in models:
        for index, variable in _PROP_NAMES.items():
            slots[index] = _slot_of(models["prop"].model, variable)
    if "control" in models:
        for index, variable in CONTROL_NAMES.items():
            slots[index] = _slot_of(models["control"].model, variable)
    vehicle = DaveMLVehicle(
        name=name or os.path.splitext(os.path.basename(os.fspath(inertia)))[0],
        models=models,
        parameters=vp,
        slots=slots,
    )
    if aero_values:
        vehicle._check_names("aero", aero_values)
        vehicle = dataclasses.replace(vehicle, aero_values=dict(aero_values))
    return vehicle
