"""Flying one NESC case with the simulator: the case's DAVE-ML vehicle, planet, inputs and start.

>>> from highalpha.validation.nesc import case_definition, case_flight       # doctest: +SKIP
>>> result = case_flight(case_definition("11")).run()                       # doctest: +SKIP
>>> result.columns["altitudeMsl_ft"][-1]                                     # doctest: +SKIP

:func:`case_flight` builds, for a case, a :class:`highalpha.sim.DaveMLVehicle` from the models of
the NESC data folder (:func:`locate_data_dir`), the planet (:func:`planet_parameters`), the
:class:`highalpha.sim.DaveMLInputs` (autopilot commands and their steps, wind) and the start
(:func:`highalpha.sim.trim_daveml` for the F-16, the case's state otherwise). :meth:`CaseFlight.run`
flies it with :func:`highalpha.sim.simulate` (RK4 at the case's step) and derives the NESC
columns at the 0.1 s rows from the :class:`highalpha.sim.History` it returns
(:class:`SimulationResult`, the comparison record).

Conventions chosen where the case documents leave room (each checked against the reference
tools; the package documentation of :mod:`highalpha.validation.nesc` gives the evidence):

- the aerodynamic model and the control laws see body rates relative to the Earth (the air mass
  turns with it; gyros would add only the Earth rate). simupy-flight feeds both the rates
  relative to the local NED axes instead; over the pole (case 15) those differ by the 1.76 deg/s
  transport rate, and the tools' trajectories show the Earth-relative ones: with NED-relative
  rates in the control laws case 15 leaves the band by 2 deg of roll, with them in the aero
  model case 11 by 0.08 deg of heading;
- equivalent airspeed is ``V sqrt(rho / rho0)`` with the US 1976 sea-level density;
- the F-16 is trimmed as :mod:`highalpha.sim.daveml_trim` says (wings level, zero sideslip,
  ailerons and rudder at zero, SAS and autopilot off as README.html recommends), at rest
  relative to the local NED axes.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from highalpha.dynamics.earth import (
    WGS84_OMEGA_RAD_S,
    EarthModel,
    wgs84_earth,
    wgs84_outputs,
    wgs84_parameters,
)
from highalpha.sim import (
    DaveMLInputs,
    DaveMLVehicle,
    History,
    InitialCondition,
    TrimResult,
    Wind,
    daveml_initial_state,
    daveml_vehicle,
    simulate,
    trim_daveml,
)
from highalpha.sim.daveml_run import INTEGRATORS, run_parameters
from highalpha.sim.daveml_step import FT_S_TO_KT
from highalpha.sim.daveml_vehicle import KernelArgs
from highalpha.validation.nesc.cases import SPHERE_RADIUS_M, CaseDefinition
from highalpha.validation.nesc.references import column_unit

__all__ = [
    "CaseFlight",
    "NescDataNotFound",
    "SimulationResult",
    "case_flight",
    "case_inputs",
    "case_vehicle",
    "flight_variant",
    "locate_data_dir",
    "nesc_columns",
    "planet_parameters",
]

_F16 = "F16_package/F16_S119_source/"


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


def planet_parameters(earth: str) -> NDArray[np.float64]:
    """Parameters of a case planet: ``"wgs84"``, ``"sphere"``, ``"sphere_rotating"``."""
    if earth == "wgs84":
        return wgs84_parameters()
    rotation = WGS84_OMEGA_RAD_S if earth == "sphere_rotating" else 0.0
    if earth not in ("sphere", "sphere_rotating"):
        raise ValueError(f"unknown planet {earth!r} (use wgs84, sphere, sphere_rotating)")
    return wgs84_parameters(
        semi_major_axis_m=SPHERE_RADIUS_M, flattening=0.0, rotation_rate_rad_s=rotation, j2=0.0
    )


def case_vehicle(
    case: CaseDefinition,
    data_dir: str | os.PathLike[str] | None = None,
    *,
    aero_rates: str = "earth",
    control_rates: str = "earth",
) -> DaveMLVehicle:
    """The DAVE-ML vehicle a case flies (``CaseDefinition.vehicle``), from the data folder."""
    models = locate_data_dir(data_dir) / "models"
    options = {"aero_rates": aero_rates, "control_rates": control_rates, "name": case.vehicle}
    if case.vehicle in ("sphere", "cannonball"):
        aero = models / "cannonball_aero.dml" if case.vehicle == "cannonball" else None
        return daveml_vehicle(
            models / "cannonball_inertia.dml",
            aero,
            aero_axes="wind",
            aero_unlimited=case.aero_unlimited,
            **options,
        )
    if case.vehicle in ("brick", "brick_damped"):
        damped = case.vehicle == "brick_damped"
        return daveml_vehicle(
            models / "brick_inertia.dml",
            models / "brick_aero.dml" if damped else None,
            aero_axes="wind",
            aero_unlimited=case.aero_unlimited,
            # The brick's damping moments only: its drag is not part of case 3.
            aero_values={"totalCoefficientOfDrag": 0.0} if damped else None,
            **options,
        )
    if case.vehicle == "f16":
        controller = {"control": "F16_control.dml", "gnc": "F16_gnc.dml"}[case.controller]
        return daveml_vehicle(
            models / (_F16 + "F16_inertia.dml"),
            models / (_F16 + "F16_aero.dml"),
            models / (_F16 + "F16_prop.dml"),
            models / (_F16 + controller),
            aero_axes="body",
            aero_unlimited=case.aero_unlimited,
            # README.html: the c.g. input is 25 % MAC for every F-16 case.
            inertia_inputs={"vrsPositionOfCM": 25.0},
            **options,
        )
    raise ValueError(f"unknown vehicle {case.vehicle!r}")


def case_inputs(case: CaseDefinition) -> DaveMLInputs:
    """The case's autopilot switches, commands and their steps, and its wind."""
    if case.wind == "none":
        wind = Wind()
    elif case.wind == "steady_east":
        wind = Wind.constant(east=20.0)
    elif case.wind == "east_shear":
        # 70 ft/s at 30,000 ft, -20 ft/s at sea level, linear in altitude.
        wind = Wind.east_shear(70.0, (70.0 - (-20.0)) / 30_000.0, 30_000.0)
    else:
        raise ValueError(f"unknown wind model {case.wind!r}")
    return dataclasses.replace(
        case.commands,
        # The t = 0 row is the trimmed F-16 with the laws off, as sim_05 records it.
        engage_after_start=case.is_f16,
        altitude_command_ft=case.altitude_ft,
        course_command_deg=case.euler_deg[2],
        wind=wind,
    )


def nesc_columns(
    times: NDArray[np.float64], states: NDArray[np.float64], run: History, earth: EarthModel
) -> dict[str, NDArray[np.float64]]:
    """NESC columns from a run's states and channels at some of its rows (``run`` sliced)."""
    ch = run.channels
    columns = {"time": times}
    columns.update(wgs84_outputs(times, np.ascontiguousarray(states[:, :13]), earth.params))
    columns["speedOfSound_ft_s"] = ch["sound_speed"].copy()
    columns["airDensity_slug_ft3"] = ch["rho"].copy()
    columns["ambientPressure_lbf_ft2"] = ch["ps"].copy()
    columns["ambientTemperature_dgR"] = ch["temperature"].copy()
    columns["aero_bodyForce_lbf_X"] = ch["X_aero"].copy()
    columns["aero_bodyForce_lbf_Y"] = ch["Y_aero"].copy()
    columns["aero_bodyForce_lbf_Z"] = ch["Z_aero"].copy()
    columns["aero_bodyMoment_ftlbf_L"] = ch["L_aero"].copy()
    columns["aero_bodyMoment_ftlbf_M"] = ch["M_aero"].copy()
    columns["aero_bodyMoment_ftlbf_N"] = ch["N_aero"].copy()
    columns["mach"] = ch["mach"].copy()
    columns["dynamicPressure_lbf_ft2"] = ch["qbar"].copy()
    columns["trueAirspeed_nmi_h"] = ch["V"] * FT_S_TO_KT
    return columns


def _rows(history: History, every: int) -> NDArray[np.bool_]:
    return np.rint(history.channels["step"]).astype(np.int64) % every == 0


@dataclass
class SimulationResult:
    """One case's run as the comparison sees it: the NESC columns at the 0.1 s rows.

    Attributes
    ----------
    case : CaseDefinition
    history : highalpha.sim.History
        The NESC columns (``altitudeMsl_ft``, ``eulerAngle_deg_Yaw`` ...) at the rows, ``time``
        first, derived from ``run``.
    run : highalpha.sim.History or None
        What :func:`highalpha.sim.simulate` returned (states and the step's outputs at every
        recorded step, the neighbourhood's included).
    trim : highalpha.sim.TrimResult or None
    neighbourhood : dict of str to numpy.ndarray
        With ``CaseFlight.run(window_s=...)``: per column, ``(n, 2 w + 1)`` values at the ``w``
        integration steps on either side of each row (NaN before the start or after the end);
        empty otherwise.
    window_s : float
        ``w`` times the step, s (0 without a neighbourhood).
    """

    case: CaseDefinition
    history: History
    run: History | None = None
    trim: TrimResult | None = None
    neighbourhood: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    window_s: float = 0.0

    @property
    def times(self) -> NDArray[np.float64]:
        """Row times, s."""
        return self.history.channels["time"]

    @property
    def columns(self) -> dict[str, NDArray[np.float64]]:
        """The NESC columns by name (``time`` included)."""
        return self.history.channels

    @property
    def controls(self) -> dict[str, NDArray[np.float64]]:
        """Surfaces (deg) and power lever (pct) of the F-16 at the rows; empty otherwise."""
        if not self.case.is_f16 or self.run is None:
            return {}
        rows = _rows(self.run, int(self.run.metadata["record_every"]))
        ch = self.run.channels
        return {
            "elevator_deg": ch["elevator"][rows],
            "aileron_deg": ch["aileron"][rows],
            "rudder_deg": ch["rudder"][rows],
            "power_lever_pct": ch["power_lever"][rows],
        }

    @property
    def wall_time_s(self) -> float:
        """Time the run took in the simulator (its compiled loop and its history), s."""
        return float(self.run.metadata.get("wall_time_s", 0.0)) if self.run else 0.0


def result_history(columns: dict[str, NDArray[np.float64]], case: CaseDefinition) -> History:
    """The NESC columns as a :class:`highalpha.sim.History` (units from the column names)."""
    return History(
        channels=columns,
        units={name: column_unit(name) for name in columns},
        metadata={"case": case.name, "title": case.title},
    )


@dataclass
class CaseFlight:
    """One NESC case, ready to trim and fly (built by :func:`case_flight`).

    ``vehicle``, ``earth``, ``inputs`` and ``dt`` may be replaced
    (:func:`dataclasses.replace`) to fly a variant.
    """

    case: CaseDefinition
    data_dir: Path
    vehicle: DaveMLVehicle
    earth: EarthModel
    inputs: DaveMLInputs
    dt: float
    integrator: str = "rk4"
    trim_result: TrimResult | None = None

    @property
    def params(self) -> NDArray[np.float64]:
        """The planet's parameters (``params[2]`` is its rotation rate, rad/s)."""
        return self.earth.params

    @property
    def record_every(self) -> int:
        """Integration steps per 0.1 s row."""
        return round(0.1 / self.dt)

    def trim(self) -> TrimResult:
        """Trim the F-16 at the case's condition; stores the result."""
        case = self.case
        if not case.is_f16:
            raise ValueError(f"case {case.name} has no F-16 to trim")
        self.trim_result = trim_daveml(
            self.vehicle,
            self.earth,
            latitude_deg=case.latitude_deg,
            longitude_deg=case.longitude_deg,
            altitude_ft=case.altitude_ft,
            velocity_ned_ft_s=case.velocity_ned_ft_s,
            roll_deg=case.euler_deg[0],
            heading_deg=case.euler_deg[2],
            inputs=self.inputs,
        )
        return self.trim_result

    def start(self) -> TrimResult | InitialCondition:
        """The F-16's trim (trimming first if not yet done), or the case's initial state."""
        if self.case.is_f16:
            return self.trim_result or self.trim()
        case = self.case
        state = daveml_initial_state(
            self.earth,
            case.latitude_deg,
            case.longitude_deg,
            case.altitude_ft,
            case.velocity_ned_ft_s,
            case.euler_deg,
            case.inertial_rates_deg_s,
        )
        return InitialCondition(state, np.zeros(0), np.zeros(0), description=f"case {case.name}")

    def flown_vehicle(self, start: TrimResult | InitialCondition) -> DaveMLVehicle:
        """The vehicle as it flies from ``start``: the design point moved to the trim if asked."""
        if self.case.design_point != "trim" or not isinstance(start, TrimResult):
            return self.vehicle
        # The control laws' design point (designAngleOfAttack, designEulerAngle_Pitch, 2.6538 deg
        # in the files) moved to this trim, so that engaging the autopilot does not pitch the
        # aircraft by the 0.015 deg the two differ (package docstring).
        return self.vehicle.with_control_values(
            {"designAngleOfAttack": start.alpha_deg, "designEulerAngle_Pitch": start.theta_deg}
        )

    def kernel_inputs(self) -> tuple[NDArray[np.float64], KernelArgs]:
        """Initial state and the compiled step's arguments (for other propagations of it)."""
        start = self.start()
        vehicle = self.flown_vehicle(start)
        vp = run_parameters(vehicle, self.inputs, start, self.integrator)
        return np.asarray(start.state, dtype=float).copy(), vehicle.kernel_args(vp, self.params)

    def run(self, duration_s: float | None = None, window_s: float = 0.0) -> SimulationResult:
        """Fly the case (``duration_s`` defaults to the case's) and derive the NESC columns.

        ``window_s > 0`` also records the integration steps within ``window_s`` of every row
        (``SimulationResult.neighbourhood``), for the timing allowance of
        :mod:`highalpha.validation.nesc.compare`.
        """
        duration = self.case.duration_s if duration_s is None else float(duration_s)
        every = self.record_every
        window = min(int(np.floor(window_s / self.dt + 1e-9)), (every - 1) // 2)
        start = self.start()
        run = simulate(
            self.flown_vehicle(start),
            start,
            self.inputs,
            duration=duration,
            dt=self.dt,
            record_every=every,
            record_window=window,
            method=self.integrator,
            earth=self.earth,
        )
        rows = _rows(run, every)
        steps = np.rint(run.channels["step"]).astype(np.int64)
        states = run.states()
        neighbourhood = {}
        if window > 0:
            # Every recorded step's columns once; the rows' are a selection of them.
            all_columns = nesc_columns(run.channels["time"], states, run, self.earth)
            columns = {name: values[rows] for name, values in all_columns.items()}
            # Position of step r every + j in the recorded steps, for each row r and |j| <= w.
            wanted = steps[rows][:, None] + np.arange(-window, window + 1)[None, :]
            index = np.clip(np.searchsorted(steps, wanted), 0, steps.size - 1)
            present = steps[index] == wanted
            for name, values in all_columns.items():
                if name != "time":
                    neighbourhood[name] = np.where(present, values[index], np.nan)
        else:
            times = run.channels["time"][rows]
            columns = nesc_columns(times, states[rows], run.select(rows), self.earth)
        return SimulationResult(
            case=self.case,
            history=result_history(columns, self.case),
            run=run,
            trim=self.trim_result,
            neighbourhood=neighbourhood,
            window_s=window * self.dt,
        )


def case_flight(
    case: CaseDefinition,
    data_dir: str | os.PathLike[str] | None = None,
    *,
    dt: float | None = None,
    aero_rates: str = "earth",
    control_rates: str = "earth",
    integrator: str = "rk4",
) -> CaseFlight:
    """A case's vehicle, planet, inputs and step, ready to fly.

    Parameters
    ----------
    case : CaseDefinition
        From :func:`highalpha.validation.nesc.case_definition`.
    data_dir : path, optional
        NESC data folder (see :func:`locate_data_dir`).
    dt : float, optional
        Integration step, s (0.1 s must be a whole number of steps); the case's ``step_s`` by
        default.
    aero_rates, control_rates : {"earth", "ned", "inertial"}
        Which body rates the aerodynamic model and the control laws see.
    integrator : {"rk4", "ab2"}
        ``"rk4"`` for our results; ``"ab2"`` (second-order Adams-Bashforth, Euler start) only to
        compare with how the reference tool sim_05 integrates.

    Raises
    ------
    NescDataNotFound
        Without the data folder.
    ValueError
        For a step that does not divide 0.1 s, unknown rate conventions or integrator.
    """
    dt = case.step_s if dt is None else dt
    record = 0.1 / dt
    if dt <= 0.0 or abs(record - round(record)) > 1e-9:
        raise ValueError(f"dt must divide 0.1 s into whole steps, got {dt!r}")
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be 'rk4' or 'ab2', got {integrator!r}")
    if case.design_point not in ("trim", "file"):
        raise ValueError(f"design_point must be 'trim' or 'file', got {case.design_point!r}")
    folder = locate_data_dir(data_dir)
    return CaseFlight(
        case=case,
        data_dir=folder,
        vehicle=case_vehicle(case, folder, aero_rates=aero_rates, control_rates=control_rates),
        earth=wgs84_earth(planet_parameters(case.earth)),
        inputs=case_inputs(case),
        dt=float(dt),
        integrator=integrator,
    )


def flight_variant(flight: CaseFlight, **changes: object) -> CaseFlight:
    """``flight`` with fields replaced (a new trim is solved for a new vehicle or inputs)."""
    keep_trim = not ({"vehicle", "inputs", "earth"} & set(changes))
    variant = dataclasses.replace(flight, **changes)
    if not keep_trim:
        variant.trim_result = None
    return variant
