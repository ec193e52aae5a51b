"""Running one NESC case: DAVE-ML models, planet, initial condition, F-16 trim, compiled loop.

>>> from highalpha.validation.nesc import Simulation, case_definition          # doctest: +SKIP
>>> result = Simulation(case_definition("11")).run()                  # doctest: +SKIP
>>> result.columns["altitudeMsl_ft"][-1]                             # doctest: +SKIP

:class:`Simulation` reads the models a case names from the NESC data folder
(:func:`locate_data_dir`), compiles them (:mod:`highalpha.daveml.compiled`), trims the F-16,
integrates with the compiled kernel (:mod:`highalpha.validation.nesc.kernel`, RK4 at ``dt``) and
returns the 0.1 s rows in the NESC column vocabulary (:class:`SimulationResult`).

Conventions chosen where the case documents leave room (each checked against the reference
tools; the package documentation of :mod:`highalpha.validation.nesc` gives the evidence):

- the aerodynamic model and the control laws see body rates relative to the Earth (the air mass
  turns with it; gyros would add only the Earth rate). simupy-flight feeds both the rates
  relative to the local NED axes instead; over the pole (case 15) those differ by the 1.76 deg/s
  transport rate, and the tools' trajectories show the Earth-relative ones: with NED-relative
  rates in the control laws case 15 leaves the band by 2 deg of roll, with them in the aero
  model case 11 by 0.08 deg of heading;
- equivalent airspeed is ``V sqrt(rho / rho0)`` with the US 1976 sea-level density;
- the F-16 trim holds wings level, zero sideslip, ailerons and rudder at zero and solves pitch
  attitude, ``trimmedPilotControl_throttle`` and ``trimmedPilotControl_long`` (SAS and autopilot
  off, as README.html recommends) for zero along-track and vertical acceleration relative to the
  local NED axes and zero pitch acceleration, with the body at rest relative to those axes.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import optimize

from highalpha.daveml import DaveMLModel, read_daveml
from highalpha.daveml.compiled import CompiledModel, compile_model, make_workspace
from highalpha.dynamics.atmosphere import us1976
from highalpha.dynamics.earth import (
    P_A_FT,
    P_FLATTENING,
    P_OMEGA,
    WGS84_OMEGA_RAD_S,
    dcm_ned_from_ecef,
    wgs84_initial_state,
    wgs84_outputs,
    wgs84_parameters,
)
from highalpha.dynamics.rotations import dcm_body_from_ned, quaternion_from_euler
from highalpha.validation.nesc import kernel as nesc_kernel
from highalpha.validation.nesc.cases import SPHERE_RADIUS_M, CaseDefinition

__all__ = [
    "NescDataNotFound",
    "Simulation",
    "SimulationResult",
    "TrimResult",
    "locate_data_dir",
    "ned_rotation_rate",
    "planet_parameters",
]

FT_S_TO_KT = nesc_kernel.FT_S_TO_KT


class NescDataNotFound(ValueError):
    """The NESC data folder (models/ and checkcases/) cannot be found."""


def locate_data_dir(data_dir: str | os.PathLike[str] | None = None) -> Path:
    """The NESC data folder: ``data_dir``, else ``$HIGHALPHA_NESC_DATA``, else ``shared/data/nesc``
    found next to the source tree or the working directory.

    Raises
    ------
    NescDataNotFound
        If none of them holds ``models/`` and ``checkcases/``.
    """
    candidates: list[Path] = []
    if data_dir is not None:
        candidates.append(Path(data_dir))
    elif os.environ.get("HIGHALPHA_NESC_DATA"):
        candidates.append(Path(os.environ["HIGHALPHA_NESC_DATA"]))
    else:
        for base in (Path(__file__).resolve(), Path.cwd().resolve()):
            for parent in (base, *base.parents):
                candidates.append(parent / "shared" / "data" / "nesc")
    for candidate in candidates:
        if (candidate / "models").is_dir() and (candidate / "checkcases").is_dir():
            return candidate
    where = candidates[0] if data_dir is not None else "shared/data/nesc or $HIGHALPHA_NESC_DATA"
    raise NescDataNotFound(f"NESC data (models/ and checkcases/) not found at {where}")


@dataclass(frozen=True)
class TrimResult:
    """F-16 trim: pitch attitude, trimmed pilot controls, surfaces and the residual.

    ``residual`` is (along-track acceleration ft/s^2, down acceleration ft/s^2, pitch
    acceleration rad/s^2) at the solution.
    """

    pitch_deg: float
    alpha_deg: float
    throttle: float
    long_stick: float
    elevator_deg: float
    power_lever_pct: float
    keas: float
    residual: tuple[float, float, float]


@dataclass
class SimulationResult:
    """Time histories of one case at the recorded rows.

    Attributes
    ----------
    case : CaseDefinition
    times : numpy.ndarray
        s.
    states : numpy.ndarray
        ``(n, 14)`` (see :mod:`highalpha.validation.nesc.kernel`).
    aux : numpy.ndarray
        ``(n, N_AUX)`` auxiliary outputs (air data, forces, surfaces).
    columns : dict of str to numpy.ndarray
        The NESC columns (``altitudeMsl_ft``, ``eulerAngle_deg_Yaw`` ...) plus ``time``.
    controls : dict of str to numpy.ndarray
        Surfaces (deg) and power lever (pct) of the F-16, empty otherwise.
    trim : TrimResult or None
    wall_time_s : float
        Time spent integrating (compiled loop and conversion of the rows; not model compilation,
        nor the neighbourhood).
    neighbourhood : dict of str to numpy.ndarray
        With ``Simulation.run(window_s=...)``: per column, ``(n, 2 w + 1)`` values at the ``w``
        integration steps on either side of each row (NaN before the start or after the end);
        empty otherwise.
    window_s : float
        ``w`` times the step, s (0 without a neighbourhood).
    """

    case: CaseDefinition
    times: np.ndarray
    states: np.ndarray
    aux: np.ndarray
    columns: dict[str, np.ndarray]
    controls: dict[str, np.ndarray] = field(default_factory=dict)
    trim: TrimResult | None = None
    wall_time_s: float = 0.0
    neighbourhood: dict[str, np.ndarray] = field(default_factory=dict)
    window_s: float = 0.0


def _by_name(model: DaveMLModel, name: str) -> int:
    matches = [v for v, d in model.variables.items() if d.name == name]
    return -1 if not matches else list(model.variables).index(matches[0])


def _without_limits(compiled: CompiledModel, name: str) -> CompiledModel:
    """The compiled model with the minValue/maxValue of variable ``name`` not applied."""
    slot = _by_name(compiled.model, name)
    if slot < 0:
        raise ValueError(f"{compiled.model.source}: no variable named {name!r}")
    compiled.without_limits(compiled.var_ids[slot])
    return compiled


def planet_parameters(earth: str) -> np.ndarray:
    """Kernel parameters of a case planet: ``"wgs84"``, ``"sphere"``, ``"sphere_rotating"``."""
    if earth == "wgs84":
        return wgs84_parameters()
    rotation = WGS84_OMEGA_RAD_S if earth == "sphere_rotating" else 0.0
    if earth not in ("sphere", "sphere_rotating"):
        raise ValueError(f"unknown planet {earth!r} (use wgs84, sphere, sphere_rotating)")
    return wgs84_parameters(
        semi_major_axis_m=SPHERE_RADIUS_M, flattening=0.0, rotation_rate_rad_s=rotation, j2=0.0
    )


def ned_rotation_rate(
    latitude_rad: float, height_ft: float, velocity_ned: np.ndarray, params: np.ndarray
) -> np.ndarray:
    """Angular velocity of the local NED axes relative to inertial space, in NED, rad/s.

    Earth rate plus transport rate over the ellipsoid (radii of curvature in the meridian and the
    prime vertical).
    """
    a, f, omega = params[P_A_FT], params[P_FLATTENING], params[P_OMEGA]
    e2 = f * (2.0 - f)
    s, c = np.sin(latitude_rad), np.cos(latitude_rad)
    den = 1.0 - e2 * s * s
    normal = a / np.sqrt(den)
    meridian = a * (1.0 - e2) / den**1.5
    v_n, v_e = float(velocity_ned[0]), float(velocity_ned[1])
    earth = omega * np.array([c, 0.0, -s])
    transport = np.array(
        [
            v_e / (normal + height_ft),
            -v_n / (meridian + height_ft),
            -v_e * s / c / (normal + height_ft),
        ]
    )
    return earth + transport


def control_columns(case: CaseDefinition, aux: np.ndarray) -> dict[str, np.ndarray]:
    """The F-16 control positions of a run's auxiliary outputs (none for other cases)."""
    if not case.is_f16:
        return {}
    return {
        "elevator_deg": aux[:, nesc_kernel.AX_EL].copy(),
        "aileron_deg": aux[:, nesc_kernel.AX_AIL].copy(),
        "rudder_deg": aux[:, nesc_kernel.AX_RDR].copy(),
        "power_lever_pct": aux[:, nesc_kernel.AX_PWR].copy(),
    }


class Simulation:
    """One NESC case, ready to trim and run.

    Parameters
    ----------
    case : CaseDefinition
        From :func:`highalpha.validation.nesc.case_definition`.
    data_dir : path, optional
        NESC data folder (see :func:`locate_data_dir`).
    dt : float, optional
        RK4 step, s (0.1 s must be a whole number of steps); the case's ``step_s`` by default.
    aero_rates, control_rates : {"earth", "ned", "inertial"}
        Which body rates the aerodynamic model and the control laws see.
    integrator : {"rk4", "ab2"}
        ``"rk4"`` for our results; ``"ab2"`` (second-order Adams-Bashforth, Euler start) only to
        reproduce how the reference tool sim_05 integrates
        (:mod:`highalpha.validation.nesc.compare`).

    Raises
    ------
    NescDataNotFound
        Without the data folder.
    ValueError
        For a step that does not divide 0.1 s, unknown rate conventions or integrator.
    """

    def __init__(
        self,
        case: CaseDefinition,
        data_dir: str | os.PathLike[str] | None = None,
        *,
        dt: float | None = None,
        aero_rates: str = "earth",
        control_rates: str = "earth",
        integrator: str = "rk4",
    ) -> None:
        dt = case.step_s if dt is None else dt
        record = 0.1 / dt
        if dt <= 0.0 or abs(record - round(record)) > 1e-9:
            raise ValueError(f"dt must divide 0.1 s into whole steps, got {dt!r}")
        rate_codes = {
            "inertial": nesc_kernel.RATES_INERTIAL,
            "earth": nesc_kernel.RATES_EARTH,
            "ned": nesc_kernel.RATES_NED,
        }
        for label, value in (("aero_rates", aero_rates), ("control_rates", control_rates)):
            if value not in rate_codes:
                raise ValueError(f"{label} must be one of {sorted(rate_codes)}, got {value!r}")
        integrators = {"rk4": nesc_kernel.INTEGRATOR_RK4, "ab2": nesc_kernel.INTEGRATOR_AB2}
        if integrator not in integrators:
            raise ValueError(f"integrator must be 'rk4' or 'ab2', got {integrator!r}")
        if case.design_point not in ("trim", "file"):
            raise ValueError(f"design_point must be 'trim' or 'file', got {case.design_point!r}")
        self.case = case
        self.dt = float(dt)
        self.record_every = round(record)
        self.data_dir = locate_data_dir(data_dir)
        self.params = planet_parameters(case.earth)
        self.vp = np.zeros(nesc_kernel.N_VP)
        self.slots = np.full(nesc_kernel.N_SLOTS, -1, dtype=np.int64)
        self.vp[nesc_kernel.VP_AERO_RATES] = rate_codes[aero_rates]
        self.vp[nesc_kernel.VP_CONTROL_RATES] = rate_codes[control_rates]
        self.vp[nesc_kernel.VP_INTEGRATOR] = integrators[integrator]
        self.integrator = integrator
        self.vp[nesc_kernel.VP_RHO0] = float(us1976(0.0, "US").density)
        for step_time in (
            nesc_kernel.VP_KEAS_STEP_T,
            nesc_kernel.VP_ALT_STEP_T,
            nesc_kernel.VP_CHI_STEP_T,
            nesc_kernel.VP_OFFSET_STEP_T,
        ):
            self.vp[step_time] = np.inf
        self.models: dict[str, CompiledModel] = {}
        self._aero_overrides: dict[str, float] = {}
        self._control_overrides: dict[str, float] = {}
        self._build_vehicle()
        self._build_environment()
        self.trim_result: TrimResult | None = None

    # -- set-up --------------------------------------------------------------------------------
    def _model(self, relative: str) -> CompiledModel:
        return compile_model(read_daveml(self.data_dir / "models" / relative))

    def _build_vehicle(self) -> None:
        case, vp, sl = self.case, self.vp, self.slots
        f16 = "F16_package/F16_S119_source/"
        if case.vehicle in ("sphere", "cannonball"):
            inertia = self._model("cannonball_inertia.dml")
            if case.vehicle == "cannonball":
                self.models["aero"] = self._model("cannonball_aero.dml")
                vp[nesc_kernel.VP_AERO_KIND] = nesc_kernel.AERO_WIND_AXES
        elif case.vehicle in ("brick", "brick_damped"):
            inertia = self._model("brick_inertia.dml")
            if case.vehicle == "brick_damped":
                self.models["aero"] = self._model("brick_aero.dml")
                vp[nesc_kernel.VP_AERO_KIND] = nesc_kernel.AERO_WIND_AXES
                self._aero_overrides["totalCoefficientOfDrag"] = 0.0
        elif case.vehicle == "f16":
            inertia = self._model(f16 + "F16_inertia.dml")
            self.models["aero"] = self._model(f16 + "F16_aero.dml")
            self.models["prop"] = self._model(f16 + "F16_prop.dml")
            controller = {"control": "F16_control.dml", "gnc": "F16_gnc.dml"}[case.controller]
            self.models["control"] = self._model(f16 + controller)
            vp[nesc_kernel.VP_AERO_KIND] = nesc_kernel.AERO_BODY_AXES
            vp[nesc_kernel.VP_HAS_PROP] = 1.0
            vp[nesc_kernel.VP_CONTROL_KIND] = (
                nesc_kernel.CONTROL_F16 if case.controller == "control" else nesc_kernel.CONTROL_GNC
            )
        else:
            raise ValueError(f"unknown vehicle {case.vehicle!r}")
        for name in case.aero_unlimited:
            self.models["aero"] = _without_limits(self.models["aero"], name)
        self.models["inertia"] = inertia
        self._mass_properties(inertia)
        # Reference geometry for aero models that give none (the cannonball gives only the area).
        vp[nesc_kernel.VP_AREA], vp[nesc_kernel.VP_SPAN], vp[nesc_kernel.VP_CHORD] = 1.0, 1.0, 1.0
        aero = self.models.get("aero")
        if aero is not None:
            m = aero.model
            names = {
                nesc_kernel.SA_VT: "trueAirspeed",
                nesc_kernel.SA_ALPHA: "angleOfAttack",
                nesc_kernel.SA_BETA: "angleOfSideslip",
                nesc_kernel.SA_P: "bodyAngularRate_Roll",
                nesc_kernel.SA_Q: "bodyAngularRate_Pitch",
                nesc_kernel.SA_R: "bodyAngularRate_Yaw",
                nesc_kernel.SA_EL: "elevatorDeflection",
                nesc_kernel.SA_AIL: "aileronDeflection",
                nesc_kernel.SA_RDR: "rudderDeflection",
                nesc_kernel.SA_C2: "aeroBodyForceCoefficient_Y",
                nesc_kernel.SA_C4: "aeroBodyMomentCoefficient_Roll",
                nesc_kernel.SA_C5: "aeroBodyMomentCoefficient_Pitch",
                nesc_kernel.SA_C6: "aeroBodyMomentCoefficient_Yaw",
                nesc_kernel.SA_AREA: "referenceWingArea",
                nesc_kernel.SA_SPAN: "referenceWingSpan",
                nesc_kernel.SA_CHORD: "referenceWingChord",
            }
            if vp[nesc_kernel.VP_AERO_KIND] == nesc_kernel.AERO_BODY_AXES:
                names[nesc_kernel.SA_C1] = "aeroBodyForceCoefficient_X"
                names[nesc_kernel.SA_C3] = "aeroBodyForceCoefficient_Z"
            else:
                names[nesc_kernel.SA_C1] = "totalCoefficientOfDrag"
                names[nesc_kernel.SA_C3] = "totalCoefficientOfLift"
            for index, name in names.items():
                sl[index] = _by_name(m, name)
        prop = self.models.get("prop")
        if prop is not None:
            for index, name in {
                nesc_kernel.SP_PWR: "powerLeverAngle",
                nesc_kernel.SP_ALT: "altitudeMSL",
                nesc_kernel.SP_MACH: "mach",
                nesc_kernel.SP_FX: "thrustBodyForce_X",
                nesc_kernel.SP_FY: "thrustBodyForce_Y",
                nesc_kernel.SP_FZ: "thrustBodyForce_Z",
                nesc_kernel.SP_L: "thrustBodyMoment_Roll",
                nesc_kernel.SP_M: "thrustBodyMoment_Pitch",
                nesc_kernel.SP_N: "thrustBodyMoment_Yaw",
            }.items():
                sl[index] = _by_name(prop.model, name)
        control = self.models.get("control")
        if control is not None:
            for index, name in {
                nesc_kernel.SC_THROTTLE: "pilotControl_throttle",
                nesc_kernel.SC_LONG: "pilotControl_long",
                nesc_kernel.SC_LAT: "pilotControl_lat",
                nesc_kernel.SC_PEDAL: "pilotControl_yaw",
                nesc_kernel.SC_SAS: "stabilityAugmentationOn_disc",
                nesc_kernel.SC_AP: "autopilotOn_disc",
                nesc_kernel.SC_KEAS_CMD: "equivalentAirspeedCommand",
                nesc_kernel.SC_ALT_CMD: "altitudeMslCommand",
                nesc_kernel.SC_LAT_OFFSET: "lateralDeviationError",
                nesc_kernel.SC_CHI_CMD: "trueBaseCourseCommand",
                nesc_kernel.SC_CIRCLE: "selectCircumnavigator_disc",
                nesc_kernel.SC_LATITUDE: "geLatitude",
                nesc_kernel.SC_LONGITUDE: "geLongitude",
                nesc_kernel.SC_ALT: "altitudeMsl",
                nesc_kernel.SC_VEQ: "equivalentAirspeed",
                nesc_kernel.SC_ALPHA: "angleOfAttack",
                nesc_kernel.SC_BETA: "angleOfSideslip",
                nesc_kernel.SC_PHI: "eulerAngle_Roll",
                nesc_kernel.SC_THETA: "eulerAngle_Pitch",
                nesc_kernel.SC_PSI: "eulerAngle_Yaw",
                nesc_kernel.SC_PB: "bodyAngularRate_Roll",
                nesc_kernel.SC_QB: "bodyAngularRate_Pitch",
                nesc_kernel.SC_RB: "bodyAngularRate_Yaw",
                nesc_kernel.SC_THROTTLE_TRIM: "trimmedPilotControl_throttle",
                nesc_kernel.SC_LONG_TRIM: "trimmedPilotControl_long",
                nesc_kernel.SC_EL: "elevatorDeflection",
                nesc_kernel.SC_AIL: "aileronDeflection",
                nesc_kernel.SC_RDR: "rudderDeflection",
                nesc_kernel.SC_PWR: "powerLeverAngle",
            }.items():
                sl[index] = _by_name(control.model, name)

    def _mass_properties(self, inertia: CompiledModel) -> None:
        inputs = {}
        if "vrsPositionOfCM" in {d.name for d in inertia.model.variables.values()}:
            # README.html: the c.g. input is 25 % MAC for every F-16 case.
            inputs[inertia.model.var_id_of("vrsPositionOfCM")] = 25.0
        out = inertia.evaluate(inputs)
        m = inertia.model

        def value(name: str) -> float:
            return float(out[m.var_id_of(name)])

        if value("bodyProductOfInertia_XY") != 0.0 or value("bodyProductOfInertia_YZ") != 0.0:
            raise ValueError(f"{m.source}: products of inertia Ixy, Iyz are not supported")
        vp = self.vp
        vp[nesc_kernel.VP_MASS] = value("totalMass")
        vp[nesc_kernel.VP_IXX] = value("bodyMomentOfInertia_Roll")
        vp[nesc_kernel.VP_IYY] = value("bodyMomentOfInertia_Pitch")
        vp[nesc_kernel.VP_IZZ] = value("bodyMomentOfInertia_Yaw")
        vp[nesc_kernel.VP_IXZ] = value("bodyProductOfInertia_ZX")
        vp[nesc_kernel.VP_CM_X] = value("bodyPositionOfCmWrtMrc_X")
        vp[nesc_kernel.VP_CM_Y] = value("bodyPositionOfCmWrtMrc_Y")
        vp[nesc_kernel.VP_CM_Z] = value("bodyPositionOfCmWrtMrc_Z")

    def _build_environment(self) -> None:
        case, vp = self.case, self.vp
        if case.wind == "steady_east":
            vp[nesc_kernel.VP_WIND_KIND] = nesc_kernel.WIND_CONSTANT
            vp[nesc_kernel.VP_WIND_E] = 20.0
        elif case.wind == "east_shear":
            # 70 ft/s at 30,000 ft, -20 ft/s at sea level, linear in altitude.
            vp[nesc_kernel.VP_WIND_KIND] = nesc_kernel.WIND_EAST_SHEAR
            vp[nesc_kernel.VP_WIND_E] = 70.0
            vp[nesc_kernel.VP_WIND_REF_ALT] = 30_000.0
            vp[nesc_kernel.VP_WIND_E_SLOPE] = (70.0 - (-20.0)) / 30_000.0
        elif case.wind != "none":
            raise ValueError(f"unknown wind model {case.wind!r}")
        commands = case.commands
        vp[nesc_kernel.VP_CHI_CMD] = case.euler_deg[2]
        vp[nesc_kernel.VP_ALT_CMD] = case.altitude_ft
        vp[nesc_kernel.VP_KEAS_STEP_T], vp[nesc_kernel.VP_KEAS_STEP] = (
            commands.keas_step_time_s,
            commands.keas_step_kt,
        )
        vp[nesc_kernel.VP_ALT_STEP_T], vp[nesc_kernel.VP_ALT_STEP] = (
            commands.altitude_step_time_s,
            commands.altitude_step_ft,
        )
        vp[nesc_kernel.VP_CHI_STEP_T], vp[nesc_kernel.VP_CHI_STEP] = (
            commands.course_step_time_s,
            commands.course_step_deg,
        )
        vp[nesc_kernel.VP_OFFSET_ON] = float(commands.integrate_lateral_offset)
        vp[nesc_kernel.VP_OFFSET_STEP_T], vp[nesc_kernel.VP_OFFSET_STEP] = (
            commands.offset_step_time_s,
            commands.offset_step_ft,
        )
        vp[nesc_kernel.VP_CIRCLE_POLE] = float(commands.circle_north_pole)

    def _args(self, vp: np.ndarray) -> tuple:
        # Every slot of the tuple needs a compiled program; unused ones repeat the inertia model.
        filler = self.models["inertia"]
        programs = []
        values = []
        given = []
        workspaces = []
        for key in ("aero", "prop", "control"):
            model = self.models.get(key, filler)
            programs.append(tuple(model.code))
            buffer = model.initial_values()
            mask = np.zeros(buffer.size, dtype=np.bool_)
            overrides = {"aero": self._aero_overrides, "control": self._control_overrides}
            if key in self.models:
                for name, number in overrides.get(key, {}).items():
                    slot = _by_name(model.model, name)
                    if slot < 0:
                        raise ValueError(f"{model.model.source}: no variable named {name!r}")
                    buffer[slot] = number
                    mask[slot] = True
            values.append(np.nan_to_num(buffer))
            given.append(mask)
            workspaces.append(make_workspace(model.code))
        inertia = np.array(
            [
                vp[nesc_kernel.VP_IXX],
                vp[nesc_kernel.VP_IYY],
                vp[nesc_kernel.VP_IZZ],
                vp[nesc_kernel.VP_IXZ],
            ]
        )
        return (
            self.params,
            vp,
            self.slots,
            tuple(programs),
            tuple(values),
            tuple(given),
            tuple(workspaces),
            np.zeros(nesc_kernel.N_HOLD),
            np.zeros(nesc_kernel.N_AUX),
            np.zeros(3),
            np.zeros(3),
            inertia,
        )

    # -- initial condition and trim ---------------------------------------------------------------
    def initial_state(self, pitch_deg: float | None = None) -> np.ndarray:
        """State vector at t = 0 (F-16: ``pitch_deg`` replaces the case's pitch)."""
        case = self.case
        roll, pitch, yaw = case.euler_deg
        if pitch_deg is not None:
            pitch = pitch_deg
        euler = np.radians([roll, pitch, yaw])
        latitude = np.radians(case.latitude_deg)
        velocity = np.asarray(case.velocity_ned_ft_s, dtype=float)
        if case.inertial_rates_deg_s is None:
            omega_ned = ned_rotation_rate(latitude, case.altitude_ft, velocity, self.params)
            c_bn = dcm_body_from_ned(quaternion_from_euler(*euler))
            rates = c_bn @ omega_ned
        else:
            rates = np.radians(case.inertial_rates_deg_s)
        state = wgs84_initial_state(
            latitude_rad=latitude,
            longitude_rad=np.radians(case.longitude_deg),
            height_ft=case.altitude_ft,
            velocity_ned_ft_s=tuple(velocity),
            euler_rad=tuple(euler),
            body_rates_inertial_rad_s=tuple(rates),
            params=self.params,
        )
        return np.concatenate([state, [0.0]])

    def _trim_residual(self, unknowns: np.ndarray, vp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pitch, throttle, stick = unknowns
        vp[nesc_kernel.VP_THROTTLE_TRIM], vp[nesc_kernel.VP_LONG_TRIM] = throttle, stick
        state = self.initial_state(np.degrees(pitch))
        derivative, aux = nesc_kernel.derivative_at(0.0, state, self._args(vp))
        latitude, longitude = (
            np.radians(self.case.latitude_deg),
            np.radians(self.case.longitude_deg),
        )
        c_ne = dcm_ned_from_ecef(latitude, longitude)
        c_be = dcm_body_from_ned(np.ascontiguousarray(state[6:10]))
        c_nb = c_ne @ c_be.T
        # Body at rest relative to NED: d(v_ned)/dt = C_nb d(v_body)/dt.
        acceleration = c_nb @ derivative[3:6]
        velocity = np.asarray(self.case.velocity_ned_ft_s, dtype=float)
        track = velocity[:2] / np.hypot(*velocity[:2])
        along = acceleration[0] * track[0] + acceleration[1] * track[1]
        return np.array([along, acceleration[2], derivative[11]]), aux

    def trim(self) -> TrimResult:
        """Trim the F-16 at the case's condition (see the module docstring); stores the result."""
        if not self.case.is_f16:
            raise ValueError(f"case {self.case.name} has no F-16 to trim")
        vp = self.vp.copy()
        vp[nesc_kernel.VP_SAS] = vp[nesc_kernel.VP_AP] = 0.0
        # Scaled unknowns (pitch in rad, fractions) and a start near the published trim.
        start = np.array([np.radians(2.65), 0.14, 0.13])
        solution = optimize.root(
            lambda z: self._trim_residual(z, vp)[0] * np.array([1.0, 1.0, 100.0]),
            start,
            method="hybr",
            options={"xtol": 1e-14},
        )
        residual, aux = self._trim_residual(solution.x, vp)
        if not solution.success and np.max(np.abs(residual)) > 1e-8:
            raise ValueError(f"case {self.case.name}: F-16 trim failed ({solution.message})")
        pitch, throttle, stick = solution.x
        self.trim_result = TrimResult(
            pitch_deg=float(np.degrees(pitch)),
            alpha_deg=float(np.degrees(aux[nesc_kernel.AX_ALPHA])),
            throttle=float(throttle),
            long_stick=float(stick),
            elevator_deg=float(aux[nesc_kernel.AX_EL]),
            power_lever_pct=float(aux[nesc_kernel.AX_PWR]),
            keas=float(aux[nesc_kernel.AX_VEQ_KT]),
            residual=tuple(float(r) for r in residual),
        )
        return self.trim_result

    # -- running --------------------------------------------------------------------------------
    def prepared(self) -> tuple[np.ndarray, tuple]:
        """Initial state and kernel arguments (trimming the F-16 first if not yet done)."""
        vp = self.vp.copy()
        pitch = None
        if self.case.is_f16:
            trim = self.trim_result or self.trim()
            pitch = trim.pitch_deg
            vp[nesc_kernel.VP_THROTTLE_TRIM] = trim.throttle
            vp[nesc_kernel.VP_LONG_TRIM] = trim.long_stick
            commanded = self.case.commands.keas_command_kt
            vp[nesc_kernel.VP_KEAS_CMD] = trim.keas if commanded is None else commanded
            vp[nesc_kernel.VP_SAS] = float(self.case.commands.sas_on)
            vp[nesc_kernel.VP_AP] = float(self.case.commands.autopilot_on)
            vp[nesc_kernel.VP_ENGAGE_AFTER_START] = 1.0
            if self.case.design_point == "trim":
                # The control laws' design point (designAngleOfAttack, designEulerAngle_Pitch,
                # 2.6538 deg in the files) moved to this trim, so that engaging the autopilot
                # does not pitch the aircraft by the 0.015 deg the two differ (module docstring).
                self._control_overrides["designAngleOfAttack"] = trim.alpha_deg
                self._control_overrides["designEulerAngle_Pitch"] = trim.pitch_deg
        return self.initial_state(pitch), self._args(vp)

    def run(self, duration_s: float | None = None, window_s: float = 0.0) -> SimulationResult:
        """Integrate the case (``duration_s`` defaults to the case's) and convert the outputs.

        ``window_s > 0`` also records the integration steps within ``window_s`` of every row
        (``SimulationResult.neighbourhood``), for the timing allowance of
        :mod:`highalpha.validation.nesc.compare`.
        """

        duration = self.case.duration_s if duration_s is None else float(duration_s)
        n_steps = round(duration / self.dt)
        every = self.record_every
        window = min(int(np.floor(window_s / self.dt + 1e-9)), (every - 1) // 2)
        state0, args = self.prepared()
        start = time.perf_counter()
        states, aux = nesc_kernel.simulate(state0, self.dt, n_steps, every, window, args)
        steps = np.arange(n_steps + 1)
        phase = steps % every
        steps = steps[(phase <= window) | (phase >= every - window)]
        rows = steps % every == 0
        times = steps[rows] * self.dt
        columns = self.columns(times, states[rows], aux[rows])
        # The run's time: the compiled loop and the rows (the neighbourhood is for comparing).
        wall = time.perf_counter() - start
        neighbourhood = {}
        if window > 0:
            all_columns = self.columns(steps * self.dt, states, aux)
            # Position of step r every + j in the recorded steps, for each row r and |j| <= w.
            wanted = steps[rows][:, None] + np.arange(-window, window + 1)[None, :]
            index = np.clip(np.searchsorted(steps, wanted), 0, steps.size - 1)
            present = steps[index] == wanted
            for name, values in all_columns.items():
                if name != "time":
                    neighbourhood[name] = np.where(present, values[index], np.nan)
        states, aux = states[rows], aux[rows]
        return SimulationResult(
            case=self.case,
            times=times,
            states=states,
            aux=aux,
            columns=columns,
            controls=control_columns(self.case, aux),
            trim=self.trim_result,
            wall_time_s=wall,
            neighbourhood=neighbourhood,
            window_s=window * self.dt,
        )

    def columns(self, times: np.ndarray, states: np.ndarray, aux: np.ndarray) -> dict:
        """NESC columns from recorded states and auxiliary outputs."""
        columns = {"time": times}
        columns.update(wgs84_outputs(times, np.ascontiguousarray(states[:, :13]), self.params))
        columns["speedOfSound_ft_s"] = aux[:, nesc_kernel.AX_SOUND].copy()
        columns["airDensity_slug_ft3"] = aux[:, nesc_kernel.AX_DENSITY].copy()
        columns["ambientPressure_lbf_ft2"] = aux[:, nesc_kernel.AX_PRESSURE].copy()
        columns["ambientTemperature_dgR"] = aux[:, nesc_kernel.AX_TEMPERATURE].copy()
        columns["aero_bodyForce_lbf_X"] = aux[:, nesc_kernel.AX_FX].copy()
        columns["aero_bodyForce_lbf_Y"] = aux[:, nesc_kernel.AX_FY].copy()
        columns["aero_bodyForce_lbf_Z"] = aux[:, nesc_kernel.AX_FZ].copy()
        columns["aero_bodyMoment_ftlbf_L"] = aux[:, nesc_kernel.AX_L].copy()
        columns["aero_bodyMoment_ftlbf_M"] = aux[:, nesc_kernel.AX_M].copy()
        columns["aero_bodyMoment_ftlbf_N"] = aux[:, nesc_kernel.AX_N].copy()
        columns["mach"] = aux[:, nesc_kernel.AX_MACH].copy()
        columns["dynamicPressure_lbf_ft2"] = aux[:, nesc_kernel.AX_QBAR].copy()
        columns["trueAirspeed_nmi_h"] = aux[:, nesc_kernel.AX_AIRSPEED] * FT_S_TO_KT
        return columns
