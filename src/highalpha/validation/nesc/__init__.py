"""NASA NESC atmospheric 6-DOF check cases (NASA/TM-2015-218675) flown with the DAVE-ML models.

>>> from highalpha.validation.nesc import nesc_command, run_case                # doctest: +SKIP
>>> nesc_command("11", plot=True)     # rich table, PNG overplots; 0 passed, 1 failed, 2 error
>>> result, comparison, runs = run_case("13.1")
>>> comparison.as_dict()["variables"]["altitudeMsl_ft"]  # {"max_error": ..., "allowed": ...}

Modules
-------
cases        the 18 cases (1-13.4, 15, 16) as data, with every choice the sources leave open
flight       each case's DAVE-ML vehicle, planet, inputs and start, flown by
             :func:`highalpha.sim.simulate` (:func:`case_flight`); the NESC columns of its
             history (:class:`SimulationResult`)
references   reading the reference CSVs (sim_01 .. sim_06) and deriving exact columns
compare      the passing rule and its floors
allowance    what the reference tools' identified discretisation leaves open (F-16 cases)
emulation    our models propagated as the reference tool sim_05 propagates them (for allowance)
plots        overplots against the tools (matplotlib PNG)
command      :func:`nesc_command` for the CLI

What flies
----------
The simulator, :func:`highalpha.sim.simulate`, with a :class:`highalpha.sim.DaveMLVehicle`
(:mod:`highalpha.sim.daveml_vehicle`, compiled step :mod:`highalpha.sim.daveml_step`). The
DAVE-ML files of ``data/nesc/models`` are read (:func:`highalpha.daveml.read_daveml`) and
compiled (:mod:`highalpha.daveml.compiled`) into flat arrays that one numba kernel evaluates
inside the RK4 step: F16_aero, F16_control, F16_gnc, F16_prop, F16_inertia (once), brick and
cannonball aero and inertia. The equations of motion are
:func:`highalpha.dynamics.earth.wgs84_derivatives_into` (ECEF position, Earth-relative body
velocity, body-from-ECEF quaternion, inertial rates; rotating ellipsoid with J2, or the spheres of
cases 4 and 5); US 1976 atmosphere at the ellipsoidal height; winds in NED. Aero moments about the
moment reference are moved to the centre of mass with ``bodyPositionOfCmWrtMrc``. RK4 at 0.01 s
(ballistic) or 0.0025 s (F-16); outputs every 0.1 s. Every choice the sources leave open is made
in :mod:`~highalpha.validation.nesc.cases` and :mod:`~highalpha.validation.nesc.flight`; the
evidence for each, and the results, are in ``docs/validation/nesc.md``.

The passing rule and its floors
-------------------------------
Per recorded variable (36 NESC columns): the band of sim_04 and sim_05 at each 0.1 s row (the
closest pair of tools that recorded it otherwise; columns exactly derivable from recorded ones are
derived: altitude rate from V_down, true airspeed from Mach and speed of sound, dynamic pressure,
ECEF from ECI position). ``max_error`` is our largest distance outside the band; a variable passes
when it is at most the floor of its unit
(:data:`highalpha.validation.nesc.compare.FLOOR_REASONS` gives each reason):

==============  ==============  ==========================================================
unit            floor           why
==============  ==============  ==========================================================
ft              0.01            positions printed to 1e-4..1e-6 ft; 1/50 of 1 ms of F-16 flight
deg (lat/lon)   1e-6            0.36 ft of latitude
deg (attitude)  2.5e-4          3x sim_05's own error on case 2's torque-free tumble (8.4e-5)
deg/s           1.5e-4          sim_05's roll-rate jitter in the circles of 15 and 16
ft/s            5e-4            sim_05's 5-digit sea-level density makes 2e-4 ft/s in case 9
ft/min          0.03            the velocity floor x 60
ft/s^2          1e-7            gravity over the position floor
slug/ft^3       1e-8            sim_05's 0.0023769 against the standard's 0.00237689
lbf/ft^2        0.03            sim_04's sea-level pressure is 0.022 above the standard's
dgR             1e-3            tabulated atmospheres
ft/s (sound)    2e-3            sim_05's sea-level speed of sound is 1.3e-3 low
Mach            4e-6            the sound floor at Mach 2
kt              3e-4            the velocity floor in knots
lbf             0.05            F-16 forces printed to 7 digits (0.01 lbf)
ft lbf          3.0             sim_05's rolling-moment jitter in the circle of 16 (median 0.38)
==============  ==============  ==========================================================

The F-16 cases add an allowance for what the reference tools' integration is shown to be
(:mod:`highalpha.validation.nesc.allowance`, :mod:`highalpha.validation.nesc.emulation`): sim_05
propagates at 100 Hz body rates and ECI velocity by Adams-Bashforth 2, ECI position by the
trapezoid of old and new velocity and the body-from-ECI quaternion by Buss' second-order step. So
sim_05's value is widened by ``|our models propagated as sim_05 - our RK4|``, and an event is
located to one 10 ms frame, so our value at a row is its range over 10 ms either side. sim_04's
reversed sign of Ixz in its lateral-directional responses is not allowed for.
``max_error_without_allowance`` reports the plain rule. The overplots shade the band that is
judged (allowance included) with the plain band hatched over it.
"""

from highalpha.validation.nesc.cases import (
    CASES,
    CaseDefinition,
    UnknownCase,
    case_definition,
)
from highalpha.validation.nesc.compare import FLOORS, CaseComparison, VariableComparison, compare
from highalpha.validation.nesc.flight import (
    CaseFlight,
    NescDataNotFound,
    SimulationResult,
    case_flight,
    flight_variant,
    locate_data_dir,
)
from highalpha.validation.nesc.references import ReferenceRun, load_references
from highalpha.validation.nesc.run import run_case

__all__ = [
    "CASES",
    "FLOORS",
    "CaseComparison",
    "CaseDefinition",
    "CaseFlight",
    "NescDataNotFound",
    "ReferenceRun",
    "SimulationResult",
    "UnknownCase",
    "VariableComparison",
    "case_definition",
    "case_flight",
    "compare",
    "flight_variant",
    "load_references",
    "locate_data_dir",
    "run_case",
]
