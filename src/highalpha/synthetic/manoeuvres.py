"""The manoeuvre library: flight-test points of the F-16/VISTA high-alpha method, pilot-flown.

Each :class:`Manoeuvre` is a start condition (a trim), target schedules for the
:class:`~highalpha.synthetic.pilot.TestPilot`, open-loop test inputs, the FCS configuration, and
the *checks* a flight of it must pass (achieved alpha and sideslip within stated tolerances of the
targets, the regime actually reached, the aerodynamic model's envelope never left). Times are in
seconds from the start of the test point; ``"trim"`` in a schedule means the trimmed value.

The library comes in families, each a factory with the test condition as parameters (the
figures are those flown with the examples' truth,
:func:`~highalpha.synthetic.truth.vista_truth_database`).

``doublets-5``, ``doublets-10``, ``doublets-15``, ``doublets-20``, ``doublets-25``
    Wings level at about 5, 11, 15, 20 and 25 deg alpha (trims at 20,000 ft, 510, 350 and 310
    ft/s; 15,000 ft, 260 and 242.5 ft/s): pitch stick, roll stick and pedal doublets, the flown
    loop hands-off during each. Excites the short period (CZ, Cm vs alpha, q and dh), roll (Cl vs
    da, p) and the Dutch roll (CY, Cn vs beta, dr, r) at +-3..5 deg sideslip: the classic
    linear-range identification points, a check that an update leaves the moderate-alpha model
    alone. At 25 deg (smaller roll and pedal inputs: the lateral response grows near the stall)
    the point is inside the truth's normal-force deficit.
``doublets-30``, ``doublets-35``, ``doublets-40``
    Stabilised 30, 35 and 40 deg alpha from the truth's level trim there (15,000 ft; 211.5, 196
    and 184.4 ft/s, trim power) with the high-alpha technique: pitch-stick, roll-stick and
    nozzle-yaw doublets, each axis hands-off for only 2.5 s (the F-16 is directionally unstable
    at 35 deg: a 4 s hands-off yaw departs). Short period in the normal-force deficit, roll and
    directional derivatives at small sideslip (within 4.5 deg; the negative side at 35 and 40 deg
    within the asymmetric rolling moment).
``wind-up-turn``, ``wind-up-turn-15k``
    Roll into 60..75 deg of bank at 20,000 ft from 500 ft/s (15,000 ft from 450 ft/s) and wind
    alpha up 1 deg/s from trim into the stall (36 deg) at full power: normal force and pitching
    moment through CN max at up to 4.6 g (4.9 g), with the speed bleeding off (alpha 5..36, qbar
    250 -> 60 psf; 275 -> 50 psf).
``alpha-sweep-tv``, ``alpha-sweep-tv-15k``
    Wings level from 25 deg alpha (20,000 ft, 240 ft/s), alpha swept up to 65 deg and back to 12
    with thrust vectoring for pitch authority: CX, CZ, Cm over the whole post-stall range (the
    report's normal-force deficit between 22.5 and 50 deg, the pitch-up and deep-stall region
    near 55-60 deg). The 15,000 ft sweep (from 240 ft/s) goes to 60 deg, faster through 40..60.
``sideslip-sweep-35-neg``
    Stabilised high alpha (34 deg held, see below) from a level trim at 15,000 ft and 197 ft/s
    with the trim power, sideslip swept 2 deg/s to -14 deg, then 0.75 deg/s to -20 deg, held
    5 s and back, the yaw held with the nozzle and the roll with full cross-controls (aileron
    and rudder both near their limits at -20 deg): the static lateral-directional tables Cl, Cn,
    CY vs beta at negative sideslip (the report's asymmetric rolling moment). The speed rises to
    about 230 ft/s in a shallow descent (the sideslip's drag and lost lift at constant alpha).
``sideslip-sweep-35-pos``
    35 deg alpha at full power (15,000 ft, from 210 ft/s), sideslip swept to +5 deg, held and
    back with the high-alpha technique (the other side of the asymmetry; the rolling moment is
    small there).
``sideslip-sweep-25``, ``sideslip-sweep-30``, ``sideslip-sweep-40``
    Stabilised 25, 30 and 40 deg alpha (15,000 ft, the truth's trim speeds), sideslip swept to
    one side, through zero to the other and back: +-8 deg at 25 deg alpha and +-10 at 30 (2
    deg/s), +-5 at 40 (1 deg/s, negative first: the sideslip there takes up to 17 deg of aileron),
    with the cross-control technique of :data:`SIDESLIP_PILOT`: Cl, Cn, CY vs beta on both sides
    (the 40 deg sweep across the asymmetry, the 25 and 30 deg sweeps where the truth's rolling
    moment is the model's). Sideslip overshoots the targets by up to 1.5 deg.
``rolls-20``, ``rolls-30``, ``rolls-40``, ``rolls-45``
    Alpha held at 20, 30, 40 or 45 deg, sideslip held with the nozzle, open-loop roll-stick
    pulses right, left, left, right (30, 30, 35 and 40 lb, 2.5 s): roll damping and the rotary
    terms at high alpha, roll-yaw coupling (at 30 deg p up to 0.6 rad/s, bank through 130 deg;
    at 20 deg, from 20,000 ft and 300 ft/s, alpha stays at 15..22 deg, below the truth's
    differences; at 45 deg the roll authority left post-stall).
``departure-50``, ``departure-45``
    Alpha pulled to 50 deg (45 deg), a nozzle-yaw kick with hands off roll and yaw for 12 s, then
    recovery to 10 deg alpha with the loops back on: the non-linear post-stall
    lateral-directional aerodynamics at large rates. At 50 deg (20,000 ft) the aircraft slices
    nose right to -8 deg sideslip, rolls off to 100 deg of bank, alpha oscillating 40..58 deg; at
    45 deg (15,000 ft, a 4 deg kick the other way) it slices to +14 deg and rolls through
    inverted at up to 0.8 rad/s. (Harder kicks at 45 deg make breakpoint crossings at 1 rad/s
    that a 50 Hz record cannot differentiate to the noise-free tolerance.)

How -20 deg of sideslip is reached at 34 deg alpha (the static rolling moment there nearly
uses up the roll control), and what the flights achieve: ``docs/validation/synthetic.md``.

All high-alpha points use :func:`~highalpha.synthetic.matv.matv_fcs` (alpha command above
20 deg, nozzle slaved to the stabilator); the lateral high-alpha technique (sideslip held with the
pilot's own nozzle-yaw loop, rudder used for roll, ARI off) is :data:`HIGH_ALPHA_PILOT`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from highalpha.aero import AeroModel
from highalpha.database import Database
from highalpha.sim.inputs import Doublet, Pulse, Ramp
from highalpha.sim.vehicle import Vehicle, f16
from highalpha.synthetic.checks import Check, CheckResult, evaluate_checks
from highalpha.synthetic.errors import ManoeuvreError
from highalpha.synthetic.excitation import excitation_manoeuvres
from highalpha.synthetic.flying import FlownManoeuvre, fly
from highalpha.synthetic.manoeuvre_definition import (
    HIGH_ALPHA_FCS,
    HIGH_ALPHA_PILOT,
    TRIM,
    Manoeuvre,
    Point,
)

__all__ = [
    "HIGH_ALPHA_FCS",
    "HIGH_ALPHA_PILOT",
    "MANOEUVRES",
    "SIDESLIP_PILOT",
    "SIDESLIP_SWEEP_ALPHA",
    "Check",
    "CheckResult",
    "Manoeuvre",
    "ManoeuvreError",
    "check_flight",
    "fly_manoeuvre",
    "manoeuvre",
    "manoeuvre_names",
    "vehicle_for",
]

#: The lateral technique of the negative sideslip sweep: the high-alpha technique, plus the
#: pilot's own roll-rate loop around the roll CAS (proportional and integral: he holds whatever
#: lateral stick stops the roll, and damps a roll-off at once) and the rudder following the
#: stick's roll trim, so that at -20 deg of sideslip aileron and rudder are both near full
#: deflection against the rolling moment (cross-controls).
SIDESLIP_PILOT = replace(
    HIGH_ALPHA_PILOT, kp_roll_rate=8.0, ki_roll_rate_per_s=0.5, rudder_roll_deg_per_deg_s=0.7
)
#: Alpha (deg) held in the negative sideslip sweep: 1 deg under 35, where the truth's static
#: rolling moment at -20 deg sideslip still leaves a roll-control margin (see the module notes).
SIDESLIP_SWEEP_ALPHA = 34.0


def _doublets(
    name: str,
    altitude: float,
    speed: float,
    alpha_label: str,
    pitch_lb: float,
    roll_lb: float = 20.0,
    pedal_lb: float = 150.0,
    regime: str = "in the linear range",
) -> Manoeuvre:
    """Pitch, roll and pedal doublets from a wings-level trim, the alpha held at the trim's.

    The start speed sets the alpha; ``roll_lb`` and ``pedal_lb`` are made smaller near the stall,
    where roll and Dutch roll respond more (the bank and sideslip checks bound the response).
    """
    pitch = Doublet("pitch_force", 3.0, width=1.0, amplitude=pitch_lb)
    roll = Doublet("roll_force", 11.0, width=1.0, amplitude=roll_lb)
    pedal = Doublet("pedal_force", 19.0, width=1.0, amplitude=pedal_lb)
    return Manoeuvre(
        name=name,
        title=f"pitch, roll and pedal doublets at {alpha_label} alpha",
        excites=(
            "short period (CZ, Cm vs alpha, q, dh), roll (Cl vs da, p) and Dutch roll (CY, Cn vs "
            f"beta, dr, r) {regime}"
        ),
        altitude_ft=altitude,
        airspeed_ft_s=speed,
        duration_s=30.0,
        alpha=TRIM,
        beta=0.0,
        bank=0.0,
        open_loop=(pitch, roll, pedal),
        hands_off={"pitch": ((3.0, 8.0),), "roll": ((11.0, 16.0),), "yaw": ((19.0, 25.0),)},
        # the doublets move alpha and beta away from the held values on purpose: the tracking
        # tolerances bound the response, the reach checks that each axis was excited
        checks=(
            Check.track("alpha", 0.0, 30.0, 5.0),
            Check.track("beta", 0.0, 30.0, 7.0),
            Check.track("phi", 0.0, 30.0, 30.0),
            Check.track("alpha", 25.0, 30.0, 2.0),
            Check.reach("beta", 18.0, 25.0, 2.5),
            Check.envelope(30.0),
        ),
        analysis_window=(1.0, 29.0),
    )


def _high_alpha_doublets(
    name: str,
    alpha: float,
    altitude: float,
    speed: float,
    pitch_lb: float = 20.0,
    roll_lb: float = 10.0,
    nozzle_deg: float = 2.0,
    regime: str = "",
) -> Manoeuvre:
    """Pitch-stick, roll-stick and nozzle-yaw doublets at a stabilised high alpha (30..40 deg).

    The start speed is the truth's level trim at ``alpha`` (so the point starts stabilised; the
    alpha target is the nominal one, whatever database flies it) at the trim power. The yaw input
    is the nozzle (the rudder has little yaw power there and is the pilot's roll control, the
    high-alpha technique), and each axis is left hands-off for 2.5 s only: the F-16 is
    directionally unstable at 35 deg and a longer hands-off yaw departs (16 deg of sideslip in 4 s).
    The 20 lb pitch doublet moves alpha about 1 deg (the alpha-command FCS is stiff there: 10 lb
    moved it 0.2 deg at 35 deg).
    """
    starts = (4.0, 11.0, 18.0)  # pitch, roll, yaw doublets
    hold = 2.5
    duration = starts[-1] + 8.0
    return Manoeuvre(
        name=name,
        title=f"pitch, roll and nozzle-yaw doublets at {alpha:g} deg alpha",
        excites=(
            f"short period (CZ, Cm vs alpha, q, dh and nozzle pitch) at {alpha:g} deg alpha, roll "
            "(Cl vs da and dr, p) and directional (Cn, CY vs beta, r) at sideslips of a few deg "
            f"with the high-alpha technique{regime}"
        ),
        altitude_ft=altitude,
        airspeed_ft_s=speed,
        duration_s=duration,
        alpha=((0.0, TRIM), (2.0, TRIM), (6.0, alpha)),
        beta=0.0,
        bank=0.0,
        throttle=TRIM,
        open_loop=(
            Doublet("pitch_force", starts[0], width=1.0, amplitude=pitch_lb),
            Doublet("roll_force", starts[1], width=1.0, amplitude=roll_lb),
            Doublet("nozzle_yaw_command", starts[2], width=1.0, amplitude=nozzle_deg),
        ),
        hands_off={
            axis: ((start, start + hold),)
            for axis, start in zip(("pitch", "roll", "yaw"), starts, strict=True)
        },
        gains=HIGH_ALPHA_PILOT,
        fcs=HIGH_ALPHA_FCS,
        checks=(
            Check.track("alpha", 0.0, duration, 3.0),
            Check.track("beta", 0.0, duration, 7.0),
            Check.track("phi", 0.0, duration, 35.0),
            Check.track("alpha", duration - 4.0, duration, 1.5),
            Check.reach("beta", starts[2], starts[2] + 6.0, 1.0),
            Check.envelope(duration),
        ),
        analysis_window=(1.0, duration - 1.0),
    )


def _wind_up_turn(
    name: str,
    altitude: float,
    speed: float,
    excites: str,
    top_alpha: float = 36.0,
    min_nz: float = 4.0,
) -> Manoeuvre:
    """Roll into 60..75 deg of bank at full power and wind alpha up 1 deg/s into the stall."""
    duration = 40.0
    return Manoeuvre(
        name=name,
        title=f"wind-up turn into the stall from {altitude:,.0f} ft, {speed:g} ft/s",
        excites=excites,
        altitude_ft=altitude,
        airspeed_ft_s=speed,
        duration_s=duration,
        alpha=((0.0, TRIM), (4.0, TRIM), (34.0, top_alpha)),
        beta=0.0,
        bank=((0.0, 0.0), (1.0, 0.0), (4.0, 60.0), (14.0, 75.0)),
        throttle=((0.0, TRIM), (2.0, 1.0)),
        checks=(
            Check.track("alpha", 0.0, duration, 2.0),
            Check.track("beta", 0.0, 34.0, 1.5),
            Check.track("phi", 6.0, 34.0, 8.0),
            Check.reach("alpha", 30.0, duration, top_alpha - 1.0),
            Check.reach("nz", 0.0, duration, min_nz),
            Check.envelope(duration),
        ),
        analysis_window=(1.0, duration - 1.0),
    )


def _alpha_sweep(
    name: str,
    altitude: float,
    speed: float,
    alpha: Sequence[Point],
    duration: float,
    reach: float,
    reach_window: tuple[float, float],
    excites: str,
) -> Manoeuvre:
    """Wings-level alpha sweep at full power with thrust vectoring for pitch authority.

    ``reach``: the alpha (deg) the sweep must reach within ``reach_window`` (s).
    """
    return Manoeuvre(
        name=name,
        title=f"alpha sweep to {max(float(v) for _, v in alpha if v != TRIM):g} deg with thrust "
        f"vectoring ({altitude:,.0f} ft)",
        excites=excites,
        altitude_ft=altitude,
        airspeed_ft_s=speed,
        duration_s=duration,
        alpha=tuple(alpha),
        beta=0.0,
        bank=0.0,
        throttle=((0.0, TRIM), (2.0, 1.0)),
        gains=HIGH_ALPHA_PILOT,
        fcs=HIGH_ALPHA_FCS,
        checks=(
            Check.track("alpha", 0.0, duration, 4.0),
            Check.track("beta", 0.0, duration, 2.0),
            Check.track("phi", 0.0, duration, 15.0),
            Check.reach("alpha", *reach_window, reach),
            Check.envelope(duration),
        ),
        analysis_window=(1.0, duration - 1.0),
    )


def _sideslip_sweep(
    name: str,
    alpha: float,
    altitude: float,
    speed: float,
    amplitude: float,
    rate: float = 2.0,
    first: float = 1.0,
) -> Manoeuvre:
    """Stabilised ``alpha``, sideslip swept to ``first * amplitude``, through zero to the other
    side and back (``rate`` deg/s, 3 s holds), with the sideslip pilot's cross-control technique.

    The start speed is the truth's level trim at ``alpha`` at the trim power.
    """
    hold = 3.0
    ramp = amplitude / rate
    side = math.copysign(amplitude, first)
    times = np.cumsum([10.0, ramp, hold, 2.0 * ramp, hold, ramp])
    beta = ((0.0, 0.0), (times[0], 0.0), (times[1], side), (times[2], side), (times[3], -side),
            (times[4], -side), (times[5], 0.0))  # fmt: skip
    duration = float(times[-1]) + 4.0
    return Manoeuvre(
        name=name,
        title=f"stabilised {alpha:g} deg alpha, sideslip sweep +-{amplitude:g} deg",
        excites=(
            f"static lateral-directional aerodynamics (Cl, Cn, CY vs beta) at {alpha:g} deg alpha "
            f"on both sides, -{amplitude:g}..+{amplitude:g} deg, with aileron and rudder "
            "(cross-controls)"
        ),
        altitude_ft=altitude,
        airspeed_ft_s=speed,
        duration_s=duration,
        alpha=((0.0, TRIM), (2.0, TRIM), (6.0, alpha)),
        beta=tuple((float(t), float(v)) for t, v in beta),
        bank=0.0,
        throttle=TRIM,
        gains=SIDESLIP_PILOT,
        fcs={**HIGH_ALPHA_FCS, "aileron_limit_deg": 20.0},
        checks=(
            Check.track("alpha", 6.0, duration, 2.0),
            Check.track("beta", 0.0, duration, 2.5),
            Check.track("phi", 0.0, duration, 30.0),
            Check.reach("beta", 0.0, duration, 0.95 * amplitude),
            Check.reach("beta", 0.0, duration, -0.95 * amplitude),
            Check.envelope(duration),
        ),
        analysis_window=(1.0, duration - 1.0),
    )


def _rolls(
    name: str,
    alpha: float,
    force: float,
    width: float,
    altitude: float = 15_000.0,
    speed: float = 205.0,
    beta_tolerance: float = 4.5,
) -> Manoeuvre:
    """Alpha held at ``alpha`` (full power, sideslip on the nozzle), roll-stick pulses of
    ``force`` lb and ``width`` s right, left, left, right; ``beta_tolerance`` (deg) bounds the
    sideslip the rolls' coupling leaves."""
    pulses = tuple(
        Pulse("roll_force", start, width=width, amplitude=sign * force)
        for start, sign in ((9.0, 1.0), (13.0, -1.0), (19.0, -1.0), (23.0, 1.0))
    )
    return Manoeuvre(
        name=name,
        title=f"roll-stick pulses at {alpha:g} deg alpha",
        excites=(
            f"roll damping, rotary and roll-yaw coupling terms at {alpha:g} deg alpha "
            "(velocity-vector rolls both ways, sideslip held with the nozzle)"
        ),
        altitude_ft=altitude,
        airspeed_ft_s=speed,
        duration_s=32.0,
        # a gentle entry (alpha crossing table breakpoints slowly keeps the angular
        # accelerations smooth enough for a 50 Hz record's derivatives)
        alpha=((0.0, TRIM), (2.0, TRIM), (8.0, alpha)),
        beta=0.0,
        bank=None,
        throttle=1.0,
        open_loop=pulses,
        gains=HIGH_ALPHA_PILOT,
        fcs=HIGH_ALPHA_FCS,
        checks=(
            Check.track("alpha", 9.0, 32.0, 5.0),
            Check.track("beta", 0.0, 32.0, beta_tolerance),
            Check.envelope(32.0),
        ),
        analysis_window=(1.0, 31.0),
    )


def _departure(
    name: str,
    alpha: float,
    kick_deg: float,
    excites: str,
    reach_beta: float,
    altitude: float = 20_000.0,
    speed: float = 240.0,
) -> Manoeuvre:
    """Alpha pulled to ``alpha``, a nozzle-yaw kick (``kick_deg``, + nose left: positive
    sideslip), hands off roll and yaw for 12 s, then recovery to 10 deg alpha, loops back on.

    ``reach_beta``: the sideslip the departure must reach (deg; negative: at most).
    """
    return Manoeuvre(
        name=name,
        title=f"post-stall departure at {alpha:g} deg alpha and recovery",
        excites=excites,
        altitude_ft=altitude,
        airspeed_ft_s=speed,
        duration_s=36.0,
        alpha=((0.0, TRIM), (3.0, TRIM), (8.0, alpha), (20.0, alpha), (28.0, 10.0)),
        beta=0.0,
        bank=0.0,
        throttle=1.0,
        # the yaw kick: in and out over 0.5 s (at 17 psf a nozzle degree is 0.02 of Cn: a faster
        # kick makes the yaw acceleration vary faster than a 50 Hz record resolves)
        open_loop=(
            Ramp("nozzle_yaw_command", 10.0, duration=0.5, amplitude=kick_deg),
            Ramp("nozzle_yaw_command", 11.5, duration=0.5, amplitude=-kick_deg),
        ),
        hands_off={"roll": ((10.0, 22.0),), "yaw": ((10.0, 22.0),)},
        gains=HIGH_ALPHA_PILOT,
        fcs=HIGH_ALPHA_FCS,
        checks=(
            Check.track("alpha", 0.0, 10.0, 5.0),
            Check.track("alpha", 30.0, 36.0, 4.0),
            Check.track("beta", 28.0, 36.0, 2.0),
            Check.reach("beta", 10.0, 22.0, reach_beta),
            Check.envelope(36.0),
        ),
        analysis_window=(1.0, 35.0),
    )


def _library() -> dict[str, Manoeuvre]:
    # start speeds of the stabilised high-alpha points: the truth's wings-level trim at that
    # alpha (15,000 ft: 242.5 ft/s at 25 deg, 211.5 at 30, 196 at 35, 184.4 at 40 (94 % power))
    items = [
        _doublets("doublets-5", 20_000.0, 510.0, "5 deg", 30.0),
        _doublets("doublets-10", 20_000.0, 350.0, "11 deg", 25.0),
        _doublets("doublets-15", 20_000.0, 310.0, "15 deg", 20.0),
        _doublets("doublets-20", 15_000.0, 260.0, "20 deg", 15.0),
        _doublets(
            "doublets-25",
            15_000.0,
            242.5,
            "25 deg",
            12.0,
            roll_lb=12.0,
            pedal_lb=90.0,
            regime="near the lift break, inside the normal-force deficit (22.5..50 deg) of the "
            "truth",
        ),
        _high_alpha_doublets("doublets-30", 30.0, 15_000.0, 211.5, roll_lb=8.0),
        _high_alpha_doublets(
            "doublets-35",
            35.0,
            15_000.0,
            196.0,
            regime="; the negative-sideslip half reaches the asymmetric rolling moment",
        ),
        _high_alpha_doublets(
            "doublets-40",
            40.0,
            15_000.0,
            184.4,
            nozzle_deg=3.0,
            regime="; the negative-sideslip half reaches the asymmetric rolling moment",
        ),
        _wind_up_turn(
            "wind-up-turn",
            20_000.0,
            500.0,
            excites=(
                "normal force and pitching moment through CN max (alpha 5..36 deg at 2..4.6 g), "
                "with the lateral tables at small sideslip"
            ),
        ),
        _wind_up_turn(
            "wind-up-turn-15k",
            15_000.0,
            450.0,
            excites=(
                "normal force and pitching moment through CN max at 15,000 ft (alpha 5..36 deg "
                "at up to 4.9 g, qbar 275 -> 50 psf: other Mach, rates and thrust than the "
                "20,000 ft turn), with the lateral tables at small sideslip"
            ),
        ),
        _alpha_sweep(
            "alpha-sweep-tv",
            20_000.0,
            240.0,
            (
                (0.0, TRIM),
                (2.0, TRIM),
                (12.0, 35.0),
                (20.0, 35.0),
                (35.0, 65.0),
                (40.0, 65.0),
                (55.0, 12.0),
            ),
            duration=56.0,
            reach=62.0,
            reach_window=(30.0, 42.0),
            excites=(
                "CX, CZ and Cm over the post-stall range (alpha 25..65..12 deg): the normal-force "
                "deficit between 22.5 and 50 deg, the pitch-up and deep-stall region near 55-60 deg"
            ),
        ),
        _alpha_sweep(
            "alpha-sweep-tv-15k",
            15_000.0,
            240.0,
            (
                (0.0, TRIM),
                (2.0, TRIM),
                (10.0, 40.0),
                (16.0, 40.0),
                (28.0, 60.0),
                (32.0, 60.0),
                (46.0, 12.0),
            ),
            duration=48.0,
            reach=58.0,
            reach_window=(24.0, 34.0),
            excites=(
                "CX, CZ and Cm over 25..60..12 deg alpha at 15,000 ft, faster through 40..60 deg "
                "than the 20,000 ft sweep (other qbar, thrust and pitch rates; the deep-stall "
                "region from below)"
            ),
        ),
        Manoeuvre(
            name="sideslip-sweep-35-neg",
            title="stabilised 35 deg alpha (34 deg held), sideslip sweep to -20 deg",
            excites=(
                "static lateral-directional aerodynamics (Cl, Cn, CY vs beta) at 34-35 deg alpha "
                "and negative sideslip 0..-20 deg, where the rolling moment is asymmetric"
            ),
            altitude_ft=15_000.0,
            airspeed_ft_s=197.0,
            duration_s=46.0,
            alpha=((0.0, TRIM), (3.0, TRIM), (8.0, SIDESLIP_SWEEP_ALPHA)),
            # 2 deg/s to -14, where the rolling moment starts to grow steeply, then 0.75 deg/s
            beta=(
                (0.0, 0.0),
                (12.0, 0.0),
                (19.0, -14.0),
                (27.0, -20.0),
                (32.0, -20.0),
                (40.0, 0.0),
            ),
            bank=0.0,
            throttle=TRIM,
            gains=SIDESLIP_PILOT,
            # full aileron is flown: kept within the 20 deg of the aileron data
            fcs={**HIGH_ALPHA_FCS, "aileron_limit_deg": 20.0},
            checks=(
                Check.track("alpha", 10.0, 46.0, 2.5),
                Check.track("beta", 0.0, 46.0, 3.5),
                Check.track("phi", 0.0, 46.0, 45.0),
                Check.reach("beta", 26.0, 33.0, -19.5),
                # stabilised at -20 deg: sideslip within 0.6 deg of it, alpha within 1 deg
                Check.track("beta", 28.0, 32.0, 0.6),
                Check.track("alpha", 28.0, 32.0, 1.0),
                Check.envelope(46.0),
            ),
            analysis_window=(1.0, 45.0),
        ),
        Manoeuvre(
            name="sideslip-sweep-35-pos",
            title="stabilised 35 deg alpha, sideslip sweep to +5 deg",
            excites=(
                "static lateral-directional aerodynamics at 35 deg alpha and positive sideslip "
                "0..+5 deg (the other side of the rolling-moment asymmetry)"
            ),
            altitude_ft=15_000.0,
            airspeed_ft_s=210.0,
            duration_s=34.0,
            alpha=((0.0, TRIM), (3.0, TRIM), (8.0, 35.0)),
            beta=((0.0, 0.0), (12.0, 0.0), (18.0, 5.0), (24.0, 5.0), (30.0, 0.0)),
            bank=0.0,
            throttle=1.0,
            gains=HIGH_ALPHA_PILOT,
            fcs=HIGH_ALPHA_FCS,
            checks=(
                Check.track("alpha", 10.0, 34.0, 2.5),
                Check.track("beta", 0.0, 34.0, 2.5),
                Check.track("phi", 0.0, 34.0, 30.0),
                Check.reach("beta", 16.0, 26.0, 4.5),
                Check.envelope(34.0),
            ),
            analysis_window=(1.0, 33.0),
        ),
        _sideslip_sweep("sideslip-sweep-25", 25.0, 15_000.0, 242.5, 8.0),
        _sideslip_sweep("sideslip-sweep-30", 30.0, 15_000.0, 211.5, 10.0),
        _sideslip_sweep("sideslip-sweep-40", 40.0, 15_000.0, 184.4, 5.0, rate=1.0, first=-1.0),
        _rolls("rolls-20", 20.0, 30.0, 2.5, altitude=20_000.0, speed=300.0),
        _rolls("rolls-30", 30.0, 30.0, 2.5),
        _rolls("rolls-40", 40.0, 35.0, 2.5, speed=190.0, beta_tolerance=5.0),
        _rolls("rolls-45", 45.0, 40.0, 2.5),
        _departure(
            "departure-50",
            50.0,
            -6.0,
            excites=(
                "non-linear post-stall lateral-directional aerodynamics at large rates (nose slice "
                "to -8 deg sideslip, roll-off to 100 deg of bank, yaw rate to 0.5 rad/s, alpha "
                "oscillating 40..58 deg), rotary terms"
            ),
            reach_beta=-6.0,
        ),
        _departure(
            "departure-45",
            45.0,
            4.0,
            excites=(
                "a post-stall departure to the other side, from 15,000 ft: nose slice to +14 deg "
                "sideslip at 45..54 deg alpha, roll-off through inverted (roll and yaw rates to "
                "0.8 rad/s), then the recovery dive to 10 deg alpha: the lateral-directional "
                "tables at large positive sideslip (where the truth is the model) and the rotary "
                "terms"
            ),
            reach_beta=6.0,
            altitude=15_000.0,
            speed=220.0,
        ),
    ]
    return {m.name: m for m in items}


#: The library, by name.
MANOEUVRES: dict[str, Manoeuvre] = _library()
# with the input-design families (multisines, held-alpha surface sweeps, configurations)
MANOEUVRES |= {m.name: m for m in excitation_manoeuvres()}


def manoeuvre_names() -> list[str]:
    """Names of the library's manoeuvres."""
    return list(MANOEUVRES)


def manoeuvre(name: str | Manoeuvre) -> Manoeuvre:
    """A manoeuvre of the library by name (a :class:`Manoeuvre` is returned as is)."""
    if isinstance(name, Manoeuvre):
        return name
    if name not in MANOEUVRES:
        raise ManoeuvreError(f"unknown manoeuvre {name!r}; known: {', '.join(MANOEUVRES)}")
    return MANOEUVRES[name]


def vehicle_for(item: Manoeuvre, aero: AeroModel | Database | str = "f16") -> Vehicle:
    """The F-16 with the manoeuvre's FCS and the given aerodynamic model or database."""
    if isinstance(aero, Database):
        aero = AeroModel(aero)
    return f16(fcs=item.flight_control(), aero=aero)


def fly_manoeuvre(
    item: Manoeuvre | str,
    aero: AeroModel | Database | str = "f16",
    *,
    dt: float = 0.01,
    vehicle: Vehicle | None = None,
    keep_components: bool = True,
) -> FlownManoeuvre:
    """Fly a manoeuvre with an aerodynamic model (name, folder, model or database).

    ``vehicle`` (already built with :func:`vehicle_for`) avoids recompiling the model per point.
    """
    item = manoeuvre(item)
    vehicle = vehicle or vehicle_for(item, aero)
    start = item.start(vehicle)
    return fly(
        vehicle,
        start,
        item.targets(start),
        item.duration_s,
        dt=dt,
        gains=item.gains,
        keep_components=keep_components,
        description=f"{item.name}: {item.title}",
    )


def check_flight(item: Manoeuvre | str, flown: FlownManoeuvre) -> list[CheckResult]:
    """Evaluate every :class:`Check` of the manoeuvre on a flight of it."""
    return evaluate_checks(manoeuvre(item).checks, flown)
