"""The NASA NESC atmospheric 6-DOF check cases 1 to 16, as data.

Each :class:`CaseDefinition` says what the case flies and in which environment, from NASA/TM-2015-
218675 (the case descriptions), the F-16 package's README.html and the first rows of the
reference CSVs (which all tools share). Where the sources disagree, the choice and its reason are
in the case's ``notes``:

- Cases 1-3, 6-10 fly over the rotating WGS-84 ellipsoid with J2 gravity; cases 4 and 5 over a
  sphere of radius 6,371,007.1809 m with point-mass gravity, not rotating in 4, rotating at the
  WGS-84 rate in 5.
- Case 3's brick has ``CD = 0.01`` in ``brick_aero.dml`` but every reference tool records zero
  aerodynamic force (and the altitude of case 2 to 1e-6 ft): the case flies damping moments only,
  so the drag coefficient is overridden to 0. The same tools ignore the file's ``minValue="0.5"``
  on the airspeed (at 0.01 s, V = 0.32 ft/s, their damping moments are the unlimited ones, 1.56x
  what the limit gives), so case 3 drops that limit too.
- Case 7 blows a steady 20 ft/s wind toward the East; case 8 a wind toward the East varying
  linearly with altitude, 70 ft/s at 30,000 ft and -20 ft/s at sea level (the references' t = 0
  rows: 0.0035 lbf of side force, 2.18 lbf/ft^2 of dynamic pressure at 30,000 ft).
- Cases 1-10 start with the inertial body rates of the tables (for 9 and 10 the Earth rate, so the
  body does not rotate relative to the Earth). The F-16 cases start with the body at rest
  relative to the local NED axes (inertial rates = Earth rate + transport rate), as sim_05 does.
- F-16 run lengths are the published ones, which are also sim_04's (sim_05 runs some cases
  longer): 180 s for 11, 12, 15, 16; 20 s for 13.1 and 13.2; 30 s for 13.3; 60 s for 13.4.
- 13.2 reduces the airspeed command by 5 KEAS (sim_04/05 and simupy-flight; README.html says 10).
- 13.4 keeps the 45 deg base course (README.html says 90, but the case flies north-east and the
  references return to 45 deg); its lateral deviation is zero until 20 s (both tools fly 13.4 bit
  for bit as 13.3 until then), then -2000 ft plus the integrated cross-track velocity.
- The autopilot's airspeed command: 287.98 KEAS in 13.x (what sim_05 holds before the steps,
  0.0016 kt under the trimmed 287.9816), 287.0 KEAS in 15 and 16 (their 563.643 ft/s start).
- The control laws hold a design angle of attack and pitch attitude (2.6538 deg). The reference
  tools keep them in 15 and 16 (F16_gnc: a 0.01 deg pitch-down at engagement) but fly the 13.x
  cases (F16_control) about their trim (no transient before the steps, and no 0.3 ft offset):
  ``design_point`` says which.
- 15 starts at 89.95 N, 45 W heading East; 16 at the equator, 179.95 W heading North, both at
  10,000 ft and 563.643 ft/s (the reference CSVs; README.html's narrative gives other starts).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from highalpha.sim import DaveMLInputs

__all__ = [
    "CASES",
    "CaseDefinition",
    "UnknownCase",
    "case_definition",
]

#: Radius of the spherical Earth of cases 4 and 5, m: the mean Earth radius 6,371,007.1809 m
#: (20,902,254.53 ft). The references' t = 0 rows put the sphere at 20,932,254.5305 ft from the
#: centre at 30,000 ft; 20,902,255.199 ft (simupy-flight's script) is the same radius converted
#: with 3.28084 ft/m, 0.67 ft too far out.
SPHERE_RADIUS_M = 6_371_007.1809


#: RK4 step of the F-16 cases, s (see ``CaseDefinition.step_s``).
F16_STEP_S = 0.0025


class UnknownCase(ValueError):
    """The case name is not one of :data:`CASES`."""


@dataclass(frozen=True)
class CaseDefinition:
    """One NESC atmospheric check case.

    Attributes
    ----------
    name : str
        Case number as in the file names: ``"01"`` ... ``"13p4"``, ``"15"``, ``"16"``.
    folder : str
        Folder of the reference CSVs under ``checkcases/``.
    title : str
        Short description.
    duration_s : float
        Simulated time.
    vehicle : {"sphere", "brick", "brick_damped", "cannonball", "f16"}
        Which DAVE-ML models fly: sphere = cannonball inertia without aerodynamics (case 1),
        brick = brick inertia without aerodynamics (2), brick_damped = brick with the damping
        moments of ``brick_aero.dml`` (3), cannonball = cannonball aero + inertia, f16 = the F-16
        package.
    earth : {"wgs84", "sphere", "sphere_rotating"}
        Planet model (see the module docstring).
    latitude_deg, longitude_deg, altitude_ft : float
        Initial geodetic position.
    velocity_ned_ft_s : tuple of float
        Initial velocity relative to the Earth, local NED.
    euler_deg : tuple of float
        Initial (roll, pitch, yaw); the F-16 pitch is replaced by the trim.
    inertial_rates_deg_s : tuple of float or None
        Initial body rates relative to inertial space; ``None``: at rest relative to local NED.
    wind : {"none", "steady_east", "east_shear"}
        Wind model.
    controller : {"none", "control", "gnc"}
        ``F16_control.dml``, ``F16_gnc.dml`` or no control model (cases 1-10).
    commands : highalpha.sim.DaveMLInputs
        Autopilot engagement, commands and their steps (F-16 only). The altitude and course
        commands, the wind and the engagement at the first step are set from the case when it
        flies (:func:`~highalpha.validation.nesc.flight.case_inputs`).
    step_s : float
        RK4 step: 0.01 s for the ballistic cases (converged to 1e-9 ft), 0.0025 s for the F-16,
        whose saturating autopilot needs it (13.3's roll rate changes by 1.7 deg/s from 0.01 s
        to 0.00125 s, by 0.02 deg/s from 0.0025 s).
    design_point : {"file", "trim"}
        The control law's design angle of attack and pitch attitude (``trimmedAlpha``,
        ``trimmedTheta``, 2.6538 deg in the files): as written, or moved to this case's trim.
    aero_unlimited : tuple of str
        Names (AIAA signal names) of aero-model variables whose minValue/maxValue the reference
        tools do not apply, so neither do we (case 3, see the module docstring).
    notes : tuple of str
        Choices made where the sources leave room.
    """

    name: str
    folder: str
    title: str
    duration_s: float
    vehicle: str
    earth: str = "wgs84"
    latitude_deg: float = 0.0
    longitude_deg: float = 0.0
    altitude_ft: float = 30_000.0
    velocity_ned_ft_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    euler_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertial_rates_deg_s: tuple[float, float, float] | None = (0.0, 0.0, 0.0)
    wind: str = "none"
    controller: str = "none"
    commands: DaveMLInputs = field(default_factory=DaveMLInputs)
    aero_unlimited: tuple[str, ...] = ()
    design_point: str = "file"
    step_s: float = 0.01
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.vehicle == "f16" and self.step_s == 0.01:
            object.__setattr__(self, "step_s", F16_STEP_S)

    @property
    def is_f16(self) -> bool:
        """True for the F-16 cases (11-16), which need a trim and are slow to test."""
        return self.vehicle == "f16"


#: Earth rate of WGS-84 in deg/s (7.292115e-5 rad/s).
_EARTH_RATE_DEG_S = 7.292115e-5 * 180.0 / 3.141592653589793

_KFFA = {"latitude_deg": 36.01916667, "longitude_deg": -75.67444444}
_AUTOPILOT = {"sas_on": True, "autopilot_on": True}
# The 13.x airspeed command: sim_05 holds 287.980 KEAS (+-0.0001) from 0.3 s until the steps,
# 0.0016 kt under its trimmed 287.9816 (the trim written to 0.01 kt); with the exact trimmed
# value our speed sits 0.0017 kt above both tools (sim_04 holds 0.065 kt under its trim).
_AUTOPILOT_13 = {**_AUTOPILOT, "keas_command_kt": 287.98}
# 15 and 16 start at 563.643 ft/s at 10,000 ft: 287.000 KEAS, the circle's design speed.
_AUTOPILOT_GNC = {**_AUTOPILOT, "keas_command_kt": 287.0}
# sim_05 (and sim_04) hold the trimmed pitch attitude for the 5 s before the 13.x steps: their
# F16_control design point is the trim. With the file's 2.6538 deg the autopilot pitches the
# aircraft 0.015 deg up at engagement and it settles 0.3 ft high, outside both tools.
_TRIM_DESIGN_POINT = "controller design point moved to the trim (as sim_04/05 fly 13.x)"
# In 15 and 16 both tools pitch 0.01 deg down in the first 0.1 s after engagement, which is what
# F16_gnc's own design point (2.6538 deg against a 2.665..2.687 deg trim) gives.
_FILE_DESIGN_POINT = "F16_gnc's design point as written (the tools' engagement transient)"

CASES: dict[str, CaseDefinition] = {
    case.name: case
    for case in (
        CaseDefinition("01", "Atmos_01_DroppedSphere", "dropped sphere, no drag", 30.0, "sphere"),
        CaseDefinition(
            "02",
            "Atmos_02_TumblingBrickNoDamping",
            "tumbling brick, no damping",
            30.0,
            "brick",
            inertial_rates_deg_s=(10.0, 20.0, 30.0),
        ),
        CaseDefinition(
            "03",
            "Atmos_03_TumblingBrickDamping",
            "tumbling brick, aerodynamic damping, no drag",
            30.0,
            "brick_damped",
            inertial_rates_deg_s=(10.0, 20.0, 30.0),
            aero_unlimited=("trueAirspeed",),
            notes=(
                "brick_aero.dml's CD = 0.01 is overridden to 0: the case has no drag",
                "brick_aero.dml limits trueAirspeed to >= 0.5 ft/s; the reference tools do not "
                "(their damping moment at 0.01 s, V = 0.32 ft/s, is the unlimited one), nor do we",
            ),
        ),
        CaseDefinition(
            "04",
            "Atmos_04_DroppedSphereRoundNonRotation",
            "dropped sphere with drag, spherical non-rotating Earth",
            30.0,
            "cannonball",
            earth="sphere",
            inertial_rates_deg_s=(10.0, 20.0, 30.0),
        ),
        CaseDefinition(
            "05",
            "Atmos_05_DroppedSphereRoundRotation",
            "dropped sphere with drag, spherical rotating Earth",
            30.0,
            "cannonball",
            earth="sphere_rotating",
            inertial_rates_deg_s=(10.0, 20.0, 30.0),
        ),
        CaseDefinition(
            "06",
            "Atmos_06_DroppedSphereEllipsoidalNoWind",
            "dropped sphere with drag, WGS-84, still air",
            30.0,
            "cannonball",
        ),
        CaseDefinition(
            "07",
            "Atmos_07_DroppedSphereSteadyWind",
            "dropped sphere with drag, steady wind toward the East",
            30.0,
            "cannonball",
            wind="steady_east",
        ),
        CaseDefinition(
            "08",
            "Atmos_08_DroppedSphere2DWindShear",
            "dropped sphere with drag, wind toward the East sheared with altitude",
            30.0,
            "cannonball",
            wind="east_shear",
        ),
        CaseDefinition(
            "09",
            "Atmos_09_EastwardCannonball",
            "cannonball fired eastward at 45 deg",
            30.0,
            "cannonball",
            altitude_ft=0.0,
            velocity_ned_ft_s=(0.0, 1000.0, -1000.0),
            euler_deg=(0.0, 0.0, 90.0),
            inertial_rates_deg_s=(0.0, -_EARTH_RATE_DEG_S, 0.0),
        ),
        CaseDefinition(
            "10",
            "Atmos_10_NorthwardCannonball",
            "cannonball fired northward at 45 deg",
            30.0,
            "cannonball",
            altitude_ft=0.0,
            velocity_ned_ft_s=(1000.0, 0.0, -1000.0),
            inertial_rates_deg_s=(_EARTH_RATE_DEG_S, 0.0, 0.0),
        ),
        CaseDefinition(
            "11",
            "Atmos_11_TrimCheckSubsonicF16",
            "F-16 trimmed level flight, unaugmented",
            180.0,
            "f16",
            **_KFFA,
            altitude_ft=10_013.0,
            velocity_ned_ft_s=(400.0, 400.0, 0.0),
            euler_deg=(0.0, 0.0, 45.0),
            inertial_rates_deg_s=None,
            controller="control",
        ),
        CaseDefinition(
            "12",
            "Atmos_12_TrimCheckSupersonicF16",
            "F-16 trimmed supersonic level flight, unaugmented",
            180.0,
            "f16",
            **_KFFA,
            altitude_ft=30_013.0,
            velocity_ned_ft_s=(1414.213562, 1414.213562, 0.0),
            euler_deg=(0.0, 0.0, 45.0),
            inertial_rates_deg_s=None,
            controller="control",
        ),
        CaseDefinition(
            "13p1",
            "Atmos_13p1_SubsonicAltitudeChangeF16",
            "F-16 autopilot: +100 ft altitude command at 5 s",
            20.0,
            "f16",
            **_KFFA,
            altitude_ft=10_013.0,
            velocity_ned_ft_s=(400.0, 400.0, 0.0),
            euler_deg=(0.0, 0.0, 45.0),
            inertial_rates_deg_s=None,
            controller="control",
            commands=DaveMLInputs(
                **_AUTOPILOT_13, altitude_step_time_s=5.0, altitude_step_ft=100.0
            ),
            design_point="trim",
            notes=(_TRIM_DESIGN_POINT,),
        ),
        CaseDefinition(
            "13p2",
            "Atmos_13p2_SubsonicAirspeedChangeF16",
            "F-16 autopilot: -5 KEAS airspeed command at 5 s",
            20.0,
            "f16",
            **_KFFA,
            altitude_ft=10_013.0,
            velocity_ned_ft_s=(400.0, 400.0, 0.0),
            euler_deg=(0.0, 0.0, 45.0),
            inertial_rates_deg_s=None,
            controller="control",
            commands=DaveMLInputs(**_AUTOPILOT_13, keas_step_time_s=5.0, keas_step_kt=-5.0),
            design_point="trim",
            notes=("README.html says 10 KEAS; the reference tools fly 5", _TRIM_DESIGN_POINT),
        ),
        CaseDefinition(
            "13p3",
            "Atmos_13p3_SubsonicHeadingChangeF16",
            "F-16 autopilot: +15 deg heading command at 15 s",
            30.0,
            "f16",
            **_KFFA,
            altitude_ft=10_013.0,
            velocity_ned_ft_s=(400.0, 400.0, 0.0),
            euler_deg=(0.0, 0.0, 45.0),
            inertial_rates_deg_s=None,
            controller="control",
            commands=DaveMLInputs(**_AUTOPILOT_13, course_step_time_s=15.0, course_step_deg=15.0),
            design_point="trim",
            notes=(_TRIM_DESIGN_POINT,),
        ),
        CaseDefinition(
            "13p4",
            "Atmos_13p4_SubsonicLateralSideStepF16",
            "F-16 autopilot: 2000 ft lateral offset (to the right) at 20 s",
            60.0,
            "f16",
            **_KFFA,
            altitude_ft=10_013.0,
            velocity_ned_ft_s=(400.0, 400.0, 0.0),
            euler_deg=(0.0, 0.0, 45.0),
            inertial_rates_deg_s=None,
            controller="control",
            commands=DaveMLInputs(
                **_AUTOPILOT_13,
                integrate_lateral_offset=True,
                offset_step_time_s=20.0,
                offset_step_ft=-2000.0,
            ),
            design_point="trim",
            notes=(
                "base course 45 deg (README.html's 90 deg is not what the references fly)",
                _TRIM_DESIGN_POINT,
            ),
        ),
        CaseDefinition(
            "15",
            "Atmos_15_CircleNorthPole",
            "F-16 GNC: 3 nmi circle around the North Pole",
            180.0,
            "f16",
            latitude_deg=89.95,
            longitude_deg=-45.0,
            altitude_ft=10_000.0,
            velocity_ned_ft_s=(0.0, 563.643, 0.0),
            euler_deg=(0.0, 0.0, 90.0),
            inertial_rates_deg_s=None,
            controller="gnc",
            commands=DaveMLInputs(**_AUTOPILOT_GNC, circle_north_pole=True),
            notes=(_FILE_DESIGN_POINT,),
        ),
        CaseDefinition(
            "16",
            "Atmos_16_CircleEquatorDateLine",
            "F-16 GNC: 3 nmi circle around the equator / date line crossing",
            180.0,
            "f16",
            latitude_deg=0.0,
            longitude_deg=-179.95,
            altitude_ft=10_000.0,
            velocity_ned_ft_s=(563.643, 0.0, 0.0),
            euler_deg=(0.0, 0.0, 0.0),
            inertial_rates_deg_s=None,
            controller="gnc",
            commands=DaveMLInputs(**_AUTOPILOT_GNC, circle_north_pole=False),
            notes=(_FILE_DESIGN_POINT,),
        ),
    )
}

_ALIASES = {"13.1": "13p1", "13.2": "13p2", "13.3": "13p3", "13.4": "13p4"}


def case_definition(name: str | int) -> CaseDefinition:
    """The case called ``name``: ``"1"``, ``"01"``, ``1``, ``"13.1"``, ``"13p1"`` ...

    Raises
    ------
    UnknownCase
        If there is no such case (14 and 17 are not part of the atmospheric set here).
    """
    text = str(name).strip().lower()
    text = _ALIASES.get(text, text)
    if text.isdigit():
        text = f"{int(text):02d}"
    if text not in CASES:
        raise UnknownCase(f"unknown NESC case {name!r}; known: {', '.join(CASES)}")
    return CASES[text]
