"""NASA NESC atmospheric 6-DOF check cases (NASA/TM-2015-218675) flown with the DAVE-ML models.

>>> from highalpha.validation.nesc import nesc_command, run_case                # doctest: +SKIP
>>> nesc_command("11", plot=True)     # rich table, PNG overplots; 0 passed, 1 failed, 2 error
>>> result, comparison, runs = run_case("13.1")
>>> comparison.as_dict()["variables"]["altitudeMsl_ft"]  # {"max_error": ..., "allowed": ...}

Modules
-------
cases        the 18 cases (1-13.4, 15, 16) as data, with every choice the sources leave open
simulation   models, planet, initial condition, F-16 trim, the run (:class:`Simulation`)
kernel       the compiled vehicle step and RK4 loop (numba; no Python inside the loop)
references   reading the reference CSVs (sim_01 .. sim_06) and deriving exact columns
compare      the passing rule and its floors
allowance    what the reference tools' identified discretisation leaves open (F-16 cases)
emulation    our models propagated as the reference tool sim_05 propagates them (for allowance)
plots        overplots against the tools (matplotlib PNG)
command      :func:`nesc_command` for the CLI

What flies
----------
The DAVE-ML files of ``data/nesc/models`` are read (:func:`highalpha.daveml.read_daveml`) and
compiled (:mod:`highalpha.daveml.compiled`) into flat arrays that one numba kernel evaluates
inside the RK4 step: F16_aero (2.4 us), F16_control (2.2 us), F16_gnc, F16_prop (0.4 us),
F16_inertia (once), brick and cannonball aero and inertia. The equations of motion are
:func:`highalpha.dynamics.earth.wgs84_derivatives_into` (ECEF position, Earth-relative body
velocity, body-from-ECEF quaternion, inertial rates; rotating ellipsoid with J2, or the spheres of
cases 4 and 5); US 1976 atmosphere at the ellipsoidal height; winds in NED. Aero moments about the
moment reference are moved to the centre of mass with ``bodyPositionOfCmWrtMrc`` (F-16: 1.132 ft
forward at 25 % MAC). RK4 at 0.01 s (ballistic) or 0.0025 s (F-16); outputs every 0.1 s.

Choices, with the evidence from the reference tools
---------------------------------------------------
- Case 3: ``brick_aero.dml``'s drag (CD = 0.01) is off (every tool records zero force) and its
  ``minValue="0.5"`` on the airspeed is not applied (at 0.01 s, V = 0.32 ft/s, sim_05's damping
  moment is the unlimited one, -3.0521e-7 ft lbf; the limited one is -1.95e-7).
- Cases 4-5: sphere radius 6,371,007.1809 m (the tools' t = 0 positions), point-mass gravity.
- Case 7: 20 ft/s toward the East; case 8: East wind 70 ft/s at 30,000 ft to -20 ft/s at sea
  level, linear in altitude.
- Aero models and control laws see body rates relative to the Earth. With NED-relative rates (what
  simupy-flight feeds) the aero model puts case 11 0.08 deg of heading outside the band, and the
  control laws put case 15 (over the pole, where the transport rate is 1.76 deg/s) 2 deg of roll
  outside it; with Earth-relative rates both sit inside or next to sim_05.
- F-16 start: body at rest relative to the local NED axes (sim_05; sim_04 starts at rest relative
  to the Earth), trimmed wings level with zero sideslip, aileron and rudder: pitch attitude,
  ``trimmedPilotControl_throttle`` and ``trimmedPilotControl_long`` solve zero along-track and
  vertical acceleration relative to NED and zero pitch acceleration (case 11: 2.638938 deg pitch;
  sim_05 2.638926, sim_04 2.638726; throttle 13.87 %, stick 12.93 %, elevator -3.233 deg,
  287.9816 KEAS).
- Control-law design point (``trimmedAlpha``/``trimmedTheta``, 2.6538 deg in the files): moved to
  the trim in 13.x (F16_control), as written in 15 and 16 (F16_gnc). sim_05 holds the trimmed
  pitch for the 5 s before the 13.x steps (the file's value would pitch up 0.015 deg at
  engagement and settle 0.3 ft high), while in 15/16 both tools pitch 0.01 deg down in the first
  0.1 s, which is what the file's value does.
- The t = 0 row is the trimmed vehicle with the laws not yet engaged (as sim_05 records it).
- Step commands (13.1 +100 ft at 5 s, 13.2 -5 KEAS at 5 s, 13.3 +15 deg at 15 s) change at the
  RK4 step that starts at that time and are held over each step; the row at the step time shows
  the new command (both tools' rows do).
- 13.4's lateral deviation is a state: zero until 20 s (both tools fly 13.4 bit for bit as 13.3
  until then; integrated from the start it banks us 0.006 deg by 20 s), then -2000 ft plus the
  integral of ``V_ground sin(course - 45 deg)``, stepped after the 20 s row (both tools' 20 s
  rows show the aircraft before the offset acts). sim_05 steps it one 10 ms frame later and sums
  the cross-track rate frame by frame (:mod:`highalpha.validation.nesc.emulation`); that is its
  discretisation, not the case, and it is allowed for as such.
- The autopilot's airspeed command is 287.98 KEAS in 13.x (sim_05 holds 287.980 +- 0.0001 before
  the steps, 0.0016 kt under its trimmed 287.9816; with the exact trim our speed sits 0.0017 kt
  above both tools) and 287.0 KEAS in 15 and 16 (563.643 ft/s at 10,000 ft).

The passing rule and its floors ------------------------------- Per recorded variable (36 NESC
columns): the band of sim_04 and sim_05 at each 0.1 s row (the closest pair of tools that recorded
it otherwise; columns exactly derivable from recorded ones are derived: altitude rate from V_down,
true airspeed from Mach and speed of sound, dynamic pressure, ECEF from ECI position). ``max_error``
is our largest distance outside the band; a variable passes when it is at most the floor of its unit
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
(:mod:`highalpha.validation.nesc.allowance`, :mod:`highalpha.validation.nesc.emulation`, evidence in
the tests): sim_05 propagates at 100 Hz body rates and ECI velocity by Adams-Bashforth 2, ECI
position by the trapezoid of old and new velocity and the body-from-ECI quaternion by Buss'
second-order step (case 2 reproduced to 4e-14 deg/s, 9e-10 deg and 2e-8 ft at its 500 Hz; through
the 13.3 roll-in our models propagated that way follow sim_05 to 6e-4 deg/s and 0.18 lbf, where AB2
of our own state -- the first identification -- was 0.54 deg/s and 231 lbf off). So sim_05's value
is widened by ``|our models propagated as sim_05 - our RK4|``, and an event is located to one 10 ms
frame, so our value at a row is its range over 10 ms either side (still needed for the engagement at
t = 0 of 15 and 16 and for the 13.1 step, which the emulation does not reproduce to the floors).
sim_04 has the sign of Ixz reversed in its lateral-directional responses (13.3 roll-in reproduced to
0.1 % with it reversed); that is not allowed for, and the lateral columns of 13.3 and 13.4 pass on
sim_05's side of the band. ``max_error_without_allowance`` reports the plain rule. The overplots
shade the band that is judged (allowance included) with the plain band hatched over it.

Results (``benchmarks/bench_nesc.py``; this machine, 2 shared cores)
--------------------------------------------------------------------
Every case passes every variable: 1-12 without the allowance, 13.1-13.4, 15 and 16 with it (the
largest ratio of max_error to the floor in any F-16 case is 0.76, case 16's roll rate). With the
plain rule the autopilot cases are far outside (13.3: roll rate 1.0e4 times the floor in the
roll-in; 13.4: 2.2e4), as the tools are from each other. Without the frame neighbourhood 13.3
and 13.4 would fail by 3.5x and 1.6x the side-force floor at the starts of their roll-outs,
where the emulation itself is that far from sim_05. Our RK4 at 400 Hz differs from RK4 at 800 Hz
by 0.018 deg/s of roll rate and 7 lbf of side force in the saturated roll manoeuvres (the
surface limits are kinks RK4 steps across); the rule does not resolve that, since the widening
is taken from our own run. Speed: 1,800-2,200x real time for cases 1-10, 80-160x for the F-16
(17-27 us per RK4 step with three DAVE-ML models evaluated four times), against
simupy-flight's 0.2x-2x.
"""

from highalpha.validation.nesc.cases import (
    CASES,
    CaseDefinition,
    Commands,
    UnknownCase,
    case_definition,
)
from highalpha.validation.nesc.compare import FLOORS, CaseComparison, VariableComparison, compare
from highalpha.validation.nesc.references import ReferenceRun, load_references
from highalpha.validation.nesc.run import run_case
from highalpha.validation.nesc.simulation import (
    NescDataNotFound,
    Simulation,
    SimulationResult,
    TrimResult,
    locate_data_dir,
)

__all__ = [
    "CASES",
    "FLOORS",
    "CaseComparison",
    "CaseDefinition",
    "Commands",
    "NescDataNotFound",
    "ReferenceRun",
    "Simulation",
    "SimulationResult",
    "TrimResult",
    "UnknownCase",
    "VariableComparison",
    "case_definition",
    "compare",
    "load_references",
    "locate_data_dir",
    "run_case",
]
