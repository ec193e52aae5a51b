"""Test points designed for information: multisines, held-alpha stabilator sweeps, configurations.

The classic points of the library (doublets, sweeps, rolls) move one control at a time and
leave some surfaces barely moving at high alpha; these families excite every table of the
build-up where it matters (:mod:`highalpha.synthetic.design` ranks them by the information they
give on a table's cells):

``multisine-<alpha>`` (5, 15, 25, 35, 45, 55)
    Alpha and sideslip held (the pilot's loops on: at high alpha the F-16 departs without them;
    the aircraft free in roll), then 20 s of mutually orthogonal, phase-optimised multisines
    (:mod:`highalpha.synthetic.multisine`, 0.2..1.5 Hz) on the pitch stick, roll stick and
    pedals at once, and above 20 deg on the pilot's nozzle-pitch and nozzle-yaw commands too:
    the stabilator, ailerons, rudder and nozzle all move together, with roll and yaw rates, and
    their effects stay separable (the inputs are orthogonal over the excitation).
``pushover-8``
    From a 25-deg climb (15,000 ft, 450 ft/s) pushed over to -8 deg alpha for 8 s (about
    -1 g, the flight path arcing over), with multisines on the pitch stick, roll stick and
    pedals: the tables at negative alpha.
``stabilator-sweep-<alpha>`` (35, 45, 55)
    Alpha held with the alpha-command FCS while the pilot's nozzle-pitch command sweeps slowly
    to +12 deg, through zero to -12 deg and back: to hold alpha the FCS moves the stabilator
    against the nozzle's pitching moment, so the stabilator sweeps at constant alpha (the
    nozzle holds alpha while the surface sweeps): CX, CZ, Cm against the stabilator at high
    alpha, where pitch doublets move it a few degrees.
``sideslip-rolls-<alpha>`` (10, 30, 50)
    Velocity-vector rolls (roll-stick pulses right, left, left, right) with the sideslip held
    at 5..6 deg: rotation and sideslip together, where the rotary tables of CX, CZ and Cm act
    (they are zero at zero sideslip).
``multisine-<alpha>-lef-up`` (25, 35, 45, 55)
    The multisine with the leading-edge flap locked retracted (0 deg; the FCS schedules it
    fully down, 25 deg, above about 17 deg alpha, where every ``*_lef`` increment is multiplied
    by ``1 - dlef / 25 = 0`` and cannot be seen).
``multisine-<alpha>-speed-brake`` (5, 15, 25, 35, 45, 55)
    The multisine with the speed brake open 60 deg (it stays closed in every other point: the
    speed-brake increments are multiplied by ``dsb / 60``).
``full-rolls-<alpha>-lef-up`` (5, 15, 25, 35, 45, 55)
    Bank-to-bank velocity-vector rolls (lateral stick pulses of 2 s right, left, left, right,
    40..46 lb below 20 deg alpha, 40..45 lb above) with the sideslip held at 5..8 deg (-5 at
    55 deg) and the leading-edge flap locked up: the largest rotation rate at a held alpha,
    with sideslip, where every rotary table acts, and the flap increments of the rotary, roll
    and aileron tables (weighted by ``1 - dlef / 25``) in full.
``yaw-rate-train-<alpha>-lef-up`` (5, 15, 25, 35, 45, 55)
    Alpha held, the sideslip target stepped +-4 deg in 1 s (1.5 s at 45 deg) and held 1 s,
    ten times, the flap locked up: stability-axis yaw rates (the oscillatory roll and yaw
    rates of the damping tables) and sideslip both ways, for the flap increments of the
    damping and static lateral tables.

``spiral-dive-<alpha>-lef-up`` (15, 25, 30)
    From a level trim at 500 ft/s (10,000 ft at 15 deg alpha, 12,000 ft above) a 1.5-s
    roll-stick pulse banks past 90 deg (the bank loop then off: free in roll), alpha is pulled
    to the target in 6.5 s and held at full power with the sideslip held at zero and the flap
    locked up: the lift vector below the horizon, the aircraft spirals down, trading altitude
    for speed, so that qbar stays 2.6..3.5 times that of the held-alpha points (75..330 psf)
    with the pitch rate of a 2..6 g turn; 15 s of orthogonal multisines on the pitch stick,
    roll stick and pedals ride on it. The pitch-damping tables and their flap increments at
    high alpha and high qbar.

Configuration points are :class:`ConfiguredManoeuvre`: the trim and the FCS carry the locked
flap and the open speed brake (as test-point configuration, not a pilot input).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from highalpha.fcs import F16FcsParameters
from highalpha.jsonvalue import JsonValue
from highalpha.sim.inputs import Pulse, Ramp, Signal
from highalpha.sim.trim import TrimResult, trim
from highalpha.sim.vehicle import Vehicle
from highalpha.synthetic.checks import Check
from highalpha.synthetic.manoeuvre_definition import (
    HIGH_ALPHA_FCS,
    HIGH_ALPHA_PILOT,
    TRIM,
    Manoeuvre,
)
from highalpha.synthetic.matv import matv_fcs
from highalpha.synthetic.multisine import orthogonal_multisines
from highalpha.synthetic.pilot import PilotGains

__all__ = [
    "LEF_LOCKED",
    "MULTISINE_ALPHAS",
    "ConfiguredManoeuvre",
    "excitation_manoeuvres",
]

#: Alphas of the multisine points, their starts (altitude ft, airspeed ft/s: a level trim near
#: that alpha, or below it for the post-stall ones, which pull up to it) and peak inputs
#: (pitch, roll stick lb, pedal lb, nozzle-pitch and nozzle-yaw deg).
MULTISINE_ALPHAS: dict[float, tuple[float, float, tuple[float, ...]]] = {
    5.0: (20_000.0, 510.0, (30.0, 25.0, 150.0)),
    15.0: (20_000.0, 310.0, (30.0, 25.0, 150.0)),
    25.0: (15_000.0, 242.5, (30.0, 35.0, 200.0, 5.0, 3.0)),
    35.0: (15_000.0, 196.0, (30.0, 35.0, 200.0, 5.0, 3.0)),
    45.0: (15_000.0, 205.0, (30.0, 35.0, 200.0, 5.0, 3.0)),
    55.0: (20_000.0, 240.0, (30.0, 35.0, 200.0, 5.0, 3.0)),
}
#: Full-stick rolls: alpha, start (altitude ft, airspeed ft/s: the multisines' starts), held
#: sideslip (deg: the larger, the more the rotary tables act; 10 deg at 25 deg alpha departed
#: to 94 deg alpha, -8 at 55 deg to 88) and lateral stick (lb; 40..46 lb below 20 deg alpha,
#: 60..70 deg/s commanded: at 60 lb, 190 deg/s, the inertia coupling took alpha to -30 deg).
FULL_ROLLS: tuple[tuple[float, float, float, float, float], ...] = (
    (5.0, 20_000.0, 510.0, 8.0, 46.0),
    (15.0, 20_000.0, 310.0, 6.0, 40.0),
    (25.0, 15_000.0, 242.5, 5.0, 40.0),
    (35.0, 15_000.0, 196.0, 8.0, 45.0),
    (45.0, 15_000.0, 205.0, 8.0, 45.0),
    (55.0, 20_000.0, 240.0, -5.0, 45.0),
)
#: Sideslip-step ramps (s) of the yaw-rate trains other than 1 s: at 45 deg alpha 1-s steps
#: swing alpha across table breakpoints so fast that a 50 Hz record's noise-free Cm misses its
#: tolerance (1.06 of it; 0.64 with 1.5-s steps).
YAW_TRAIN_RAMP_S: dict[float, float] = {45.0: 1.5}
#: Spiral dives: alpha (deg) -> start (altitude ft, airspeed ft/s: a level trim; at 15 deg
#: alpha from 10,000 ft, where the denser air gives the turn more pitch rate per g).
SPIRAL_DIVES: dict[float, tuple[float, float]] = {
    15.0: (10_000.0, 500.0),
    25.0: (12_000.0, 500.0),
    30.0: (12_000.0, 500.0),
}
#: FCS key of a configuration point's locked leading-edge flap (deg).
LEF_LOCKED = "lef_locked_deg"
#: Seconds of multisine excitation, its band (Hz).
EXCITATION_S = 20.0
BAND_HZ = (0.2, 1.5)


@dataclass(frozen=True)
class ConfiguredManoeuvre(Manoeuvre):
    """A manoeuvre flown in a configuration: speed brake open, leading-edge flap locked.

    ``fcs`` may hold :data:`LEF_LOCKED` (the flap's locked position, deg: the FCS's flap
    schedule is off and the flap stays there); ``speed_brake_deg`` opens the speed brake at
    the trim (and it stays open).
    """

    speed_brake_deg: float = 0.0

    def start(self, vehicle: Vehicle) -> TrimResult:
        lef = dict(self.fcs).get(LEF_LOCKED)
        return trim(
            vehicle,
            self.altitude_ft,
            self.airspeed_ft_s,
            gamma_deg=self.gamma_deg,
            speed_brake_deg=self.speed_brake_deg,
            lef_deg=None if lef is None else float(lef),
        )

    def flight_control(self) -> F16FcsParameters:
        options = dict(self.fcs)
        lef = options.pop(LEF_LOCKED, None)
        fcs = matv_fcs(**options)
        if lef is not None:
            fcs = replace(fcs, lef_on=False)
        return fcs

    def describe(self) -> dict[str, JsonValue]:
        out = super().describe()
        out["configuration"] = {
            "speed_brake_deg": self.speed_brake_deg,
            "lef_locked_deg": dict(self.fcs).get(LEF_LOCKED),
        }
        return out


def _checks(
    duration: float, alpha_tolerance: float, beta_tolerance: float, bank: float | None = 45.0
) -> tuple[Check, ...]:
    checks = [
        Check("track", "alpha", (0.0, duration), alpha_tolerance),
        Check("track", "beta", (0.0, duration), beta_tolerance),
        Check("envelope", "aero_flags", (0.0, duration), 0.0),
    ]
    if bank is not None:
        checks.append(Check("track", "phi", (0.0, duration), bank))
    return tuple(checks)


def _multisine(
    alpha: float,
    suffix: str = "",
    fcs: dict[str, JsonValue] | None = None,
    speed_brake_deg: float = 0.0,
    title: str = "",
) -> Manoeuvre:
    altitude, speed, amplitudes = MULTISINE_ALPHAS[alpha]
    high = alpha > 20.0
    channels = ["pitch_force", "roll_force", "pedal_force"] + (
        ["nozzle_pitch_command", "nozzle_yaw_command"] if high else []
    )
    settle = 12.0 if high else 4.0
    signals: tuple[Signal, ...] = orthogonal_multisines(
        channels, settle, EXCITATION_S, amplitudes[: len(channels)], BAND_HZ
    )
    duration = settle + EXCITATION_S + 2.0
    # the aileron kept within the 20 deg of its data (the model holds the 20-deg value beyond)
    options = {**(HIGH_ALPHA_FCS if high else {}), "aileron_limit_deg": 20.0, **(fcs or {})}
    item = dict(
        name=f"multisine-{alpha:g}{suffix}",
        title=f"orthogonal multisines on every control at {alpha:g} deg alpha{title}",
        excites=(
            f"every control surface at once at {alpha:g} deg alpha (stabilator, ailerons, rudder"
            + (", nozzle" if high else "")
            + "), mutually orthogonal over 0.2..1.5 Hz: control, damping and static tables "
            "together, separable" + title
        ),
        altitude_ft=altitude,
        airspeed_ft_s=speed,
        duration_s=duration,
        alpha=((0.0, TRIM), (2.0, TRIM), (8.0, alpha)) if high else TRIM,
        beta=0.0,
        bank=None,  # free in roll: the roll multisine makes roll rates, not bank errors
        throttle=1.0 if alpha >= 40.0 else TRIM,
        open_loop=signals,
        gains=HIGH_ALPHA_PILOT if high else PilotGains(),
        fcs=options,
        checks=_checks(duration, 6.0, 8.0, bank=None),
        analysis_window=(1.0, duration - 1.0),
    )
    if fcs or speed_brake_deg:
        return ConfiguredManoeuvre(**item, speed_brake_deg=speed_brake_deg)
    return Manoeuvre(**item)


def _stabilator_sweep(alpha: float, altitude: float, speed: float, nozzle_deg: float) -> Manoeuvre:
    """Alpha held; the pilot's nozzle-pitch command swept +-``nozzle_deg``: the stabilator
    sweeps against it at constant alpha."""
    hold = 12.0  # alpha reached and settled
    ramps = (
        Ramp("nozzle_pitch_command", hold, duration=6.0, amplitude=nozzle_deg),
        Ramp("nozzle_pitch_command", hold + 9.0, duration=12.0, amplitude=-2.0 * nozzle_deg),
        Ramp("nozzle_pitch_command", hold + 24.0, duration=6.0, amplitude=nozzle_deg),
    )
    duration = hold + 32.0
    return Manoeuvre(
        name=f"stabilator-sweep-{alpha:g}",
        title=f"stabilator sweep at a held {alpha:g} deg alpha (the nozzle holds alpha)",
        excites=(
            f"CX, CZ and Cm against the stabilator at {alpha:g} deg alpha: the pilot's nozzle-"
            f"pitch command sweeps +-{nozzle_deg:g} deg and the alpha-command FCS moves the "
            "stabilator against its pitching moment, at constant alpha"
        ),
        altitude_ft=altitude,
        airspeed_ft_s=speed,
        duration_s=duration,
        alpha=((0.0, TRIM), (2.0, TRIM), (8.0, alpha)),
        beta=0.0,
        bank=0.0,
        throttle=1.0,
        open_loop=ramps,
        gains=HIGH_ALPHA_PILOT,
        fcs=HIGH_ALPHA_FCS,
        checks=_checks(duration, 5.0, 5.0),
        analysis_window=(1.0, duration - 1.0),
    )


def _roll_flight(
    alpha: float,
    altitude: float,
    speed: float,
    beta: float,
    pulses: tuple[Pulse, ...],
    duration: float,
) -> dict:
    """The fields of velocity-vector rolls at a held alpha and sideslip (roll-stick ``pulses``)
    shared by the sideslip rolls and the full-stick rolls."""
    high = alpha > 20.0
    return dict(
        altitude_ft=altitude,
        airspeed_ft_s=speed,
        duration_s=duration,
        alpha=((0.0, TRIM), (2.0, TRIM), (8.0, alpha)) if high else TRIM,
        beta=((0.0, 0.0), (3.0, 0.0), (8.0, beta)),
        bank=None,
        throttle=1.0 if high else TRIM,
        open_loop=pulses,
        gains=HIGH_ALPHA_PILOT if high else PilotGains(),
        fcs={**(HIGH_ALPHA_FCS if high else {}), "aileron_limit_deg": 20.0},
        # the rolls couple alpha and sideslip (alpha' ~ -p tan(beta)): wide tolerances
        checks=_checks(duration, 10.0, 8.0, bank=None),
        analysis_window=(1.0, duration - 1.0),
    )


def _sideslip_rolls(
    alpha: float, altitude: float, speed: float, beta: float, force: float
) -> Manoeuvre:
    """Velocity-vector rolls (roll-stick pulses both ways) with the sideslip held at ``beta``:
    rotation with sideslip, where the rotary tables of the longitudinal coefficients (zero at
    zero sideslip) act."""
    pulses = tuple(
        Pulse("roll_force", start, width=2.5, amplitude=sign * force)
        for start, sign in ((10.0, 1.0), (14.0, -1.0), (20.0, -1.0), (24.0, 1.0))
    )
    duration = 32.0
    return Manoeuvre(
        name=f"sideslip-rolls-{alpha:g}",
        title=f"velocity-vector rolls at {alpha:g} deg alpha and {beta:g} deg sideslip",
        excites=(
            f"rotary terms at {alpha:g} deg alpha with sideslip (rotation rate and sideslip "
            "together: the longitudinal rotary tables, zero without sideslip), roll damping"
        ),
        **_roll_flight(alpha, altitude, speed, beta, pulses, duration),
    )


def _configured(item: dict, lef: float | None) -> Manoeuvre:
    """A :class:`ConfiguredManoeuvre` with the flap locked at ``lef`` (deg), else a plain one."""
    if lef is None:
        return Manoeuvre(**item)
    item["fcs"] = {**item["fcs"], LEF_LOCKED: lef}
    return ConfiguredManoeuvre(**item)


def _lef_words(lef: float | None) -> tuple[str, str]:
    """Name suffix and title words of a flap position (None: the FCS schedule)."""
    if lef is None:
        return "", ""
    if lef == 0.0:
        return "-lef-up", ", leading-edge flap locked up"
    return f"-lef-{lef:g}", f", leading-edge flap locked at {lef:g} deg"


def _full_rolls(
    alpha: float,
    altitude: float,
    speed: float,
    beta: float,
    force: float,
    lef: float | None = 0.0,
) -> Manoeuvre:
    """Bank-to-bank velocity-vector rolls at full lateral stick (``force`` lb) with the
    sideslip held at ``beta`` and the flap locked (``lef``, deg): the largest rotation rate
    at a held alpha, with sideslip, where every rotary table acts; with the flap locked up
    the flap increments of the rotary tables (weighted by ``1 - dlef / 25``) act in full."""
    # right, left, left, right: 2 s pulses, 2 s apart (bank changes of 100..300 deg)
    pulses = tuple(
        Pulse("roll_force", start, width=2.0, amplitude=sign * force)
        for start, sign in ((10.0, 1.0), (14.0, -1.0), (18.0, -1.0), (22.0, 1.0))
    )
    duration = 30.0
    suffix, words = _lef_words(lef)
    item = dict(
        name=f"full-rolls-{alpha:g}{suffix}",
        title=f"full-stick velocity-vector rolls at {alpha:g} deg alpha and {beta:g} deg "
        f"sideslip{words}",
        excites=(
            f"the rotary tables at {alpha:g} deg alpha with sideslip (the largest wind-axis "
            f"rotation rate at a held alpha, both ways){words}; the oscillatory rates of the "
            "roll entries and exits (damping tables)"
        ),
        **_roll_flight(alpha, altitude, speed, beta, pulses, duration),
    )
    return _configured(item, lef)


def _yaw_rate_train(
    alpha: float,
    altitude: float,
    speed: float,
    amplitude: float,
    lef: float | None = 0.0,
    ramp: float = 1.0,
) -> Manoeuvre:
    """Alpha held, then the sideslip target stepped ``+-amplitude`` (deg) in ``ramp`` s and
    held 1 s, five times each way, with the flap locked (``lef``): each step is a
    stability-axis yaw rate of about ``2 amplitude / ramp`` (the oscillatory rates ``p_osc``,
    ``r_osc`` of the projection are that rate times ``-sin alpha`` and ``cos alpha``), with
    sideslip both ways."""
    high = alpha > 20.0
    settle = 12.0 if high else 4.0
    beta: list[tuple[float, float]] = [(0.0, 0.0), (settle, 0.0)]
    t = settle
    for _ in range(5):
        for level in (amplitude, -amplitude):
            beta += [(t + ramp, level), (t + ramp + 1.0, level)]
            t += ramp + 1.0
    beta.append((t + ramp, 0.0))
    duration = t + ramp + 4.0
    suffix, words = _lef_words(lef)
    item = dict(
        name=f"yaw-rate-train-{alpha:g}{suffix}",
        title=f"sideslip steps of +-{amplitude:g} deg at {alpha:g} deg alpha{words}",
        excites=(
            f"the stability-axis yaw rate at {alpha:g} deg alpha (sideslip stepped "
            f"+-{amplitude:g} deg in {ramp:g} s, ten times): the damping tables of the "
            f"oscillatory roll and yaw rates, and the static tables at sideslip both ways{words}"
        ),
        altitude_ft=altitude,
        airspeed_ft_s=speed,
        duration_s=duration,
        alpha=((0.0, TRIM), (2.0, TRIM), (8.0, alpha)) if high else TRIM,
        beta=tuple(beta),
        bank=None,
        throttle=1.0 if high else TRIM,
        gains=HIGH_ALPHA_PILOT if high else PilotGains(),
        fcs={**(HIGH_ALPHA_FCS if high else {}), "aileron_limit_deg": 20.0},
        # the steps overshoot (the loops are tuned to hold, not to step): twice the step
        checks=_checks(duration, 8.0, 2.0 * amplitude + 4.0, bank=None),
        analysis_window=(1.0, duration - 1.0),
    )
    return _configured(item, lef)


def _pushover(alpha: float, altitude: float, speed: float) -> Manoeuvre:
    """From a 25-deg climb, pushed over to a negative ``alpha`` for 8 s (the flight path
    arcs over, about -1 g) with multisines on every control, then back to the trim alpha."""
    hold, excitation = 5.0, 8.0
    signals = orthogonal_multisines(
        ["pitch_force", "roll_force", "pedal_force"], hold, excitation, (10.0, 4.0, 40.0), BAND_HZ
    )
    duration = hold + excitation + 6.0
    return Manoeuvre(
        name=f"pushover{alpha:g}",
        title=f"pushover to {alpha:g} deg alpha from a climb, with multisines",
        excites=(
            f"negative alpha ({alpha:g} deg, about -1 g): CX, CZ, Cm and the lateral tables "
            "there, every control moved at once"
        ),
        altitude_ft=altitude,
        airspeed_ft_s=speed,
        gamma_deg=25.0,
        duration_s=duration,
        alpha=(
            (0.0, TRIM),
            (1.0, TRIM),
            (4.0, alpha),
            (hold + excitation, alpha),
            (duration - 2.0, TRIM),
        ),
        beta=0.0,
        bank=0.0,
        throttle=TRIM,
        open_loop=signals,
        fcs={"aileron_limit_deg": 20.0},
        # the pilot's bank loop is loose at negative load factor: the bank wanders 60 deg
        checks=_checks(duration, 5.0, 6.0, bank=70.0),
        analysis_window=(1.0, duration - 1.0),
    )


def _spiral_dive(alpha: float, altitude: float, speed: float) -> Manoeuvre:
    """A descending spiral at a held ``alpha`` (deg), flap locked up, from a level trim at
    ``altitude`` (ft) and ``speed`` (ft/s): rolled past 90 deg of bank by a roll-stick pulse
    and left free in roll, alpha pulled and held at full power, so the lift vector points below
    the horizon and the flight path spirals down, trading altitude for speed (qbar stays high
    while the turn's pitch rate lasts); multisines on the pitch stick, roll stick and pedals."""
    pull, reached = 2.5, 9.0  # s: alpha ramped from the trim during the roll-in
    duration = 30.0
    excitation = reached + 4.0  # s: the spiral established
    # 50 lb for 1.5 s: bank about 110 deg at 4 s, as alpha comes up (25 lb for 2 s left the
    # bank at 35 deg then: the pull climbed and bled the speed off to 225 ft/s)
    signals: tuple[Signal, ...] = (Pulse("roll_force", 1.0, width=1.5, amplitude=50.0),)
    signals += tuple(
        orthogonal_multisines(
            ["pitch_force", "roll_force", "pedal_force"],
            excitation,
            duration - excitation - 2.0,
            (20.0, 25.0, 200.0),
            BAND_HZ,
        )
    )
    item = dict(
        name=f"spiral-dive-{alpha:g}-lef-up",
        title=f"descending spiral at {alpha:g} deg alpha from {altitude:,.0f} ft and "
        f"{speed:g} ft/s, leading-edge flap locked up",
        excites=(
            f"the pitch-damping tables and their flap increments at {alpha:g} deg alpha and "
            "high qbar (a spiral dive trading altitude for speed: the pitch rate of a loaded "
            "turn with multisines on every stick axis), leading-edge flap locked up"
        ),
        altitude_ft=altitude,
        airspeed_ft_s=speed,
        duration_s=duration,
        alpha=((0.0, TRIM), (pull, TRIM), (reached, alpha)),
        beta=0.0,
        bank=None,
        throttle=1.0,
        open_loop=signals,
        gains=HIGH_ALPHA_PILOT,
        fcs={**HIGH_ALPHA_FCS, "aileron_limit_deg": 20.0},
        checks=_checks(duration, 6.0, 8.0, bank=None),
        analysis_window=(1.0, duration - 1.0),
    )
    return _configured(item, 0.0)


def excitation_manoeuvres() -> list[Manoeuvre]:
    """The families of this module (see its docstring), in flying order."""
    items = [_pushover(-8.0, 15_000.0, 450.0)]
    items += [_multisine(alpha) for alpha in MULTISINE_ALPHAS]
    items += [
        _stabilator_sweep(35.0, 15_000.0, 196.0, 12.0),
        _stabilator_sweep(45.0, 15_000.0, 205.0, 12.0),
        _stabilator_sweep(55.0, 20_000.0, 240.0, 12.0),
    ]
    items += [
        _sideslip_rolls(10.0, 20_000.0, 350.0, 6.0, 35.0),
        _sideslip_rolls(30.0, 15_000.0, 211.5, 5.0, 25.0),
        _sideslip_rolls(50.0, 20_000.0, 240.0, -5.0, 25.0),
    ]
    items += [
        _multisine(alpha, "-lef-up", {LEF_LOCKED: 0.0}, title=", leading-edge flap locked up")
        for alpha in (25.0, 35.0, 45.0, 55.0)
    ]
    items += [
        _multisine(alpha, "-speed-brake", speed_brake_deg=60.0, title=", speed brake open 60 deg")
        for alpha in MULTISINE_ALPHAS
    ]
    items += [_full_rolls(*condition) for condition in FULL_ROLLS]
    items += [
        _yaw_rate_train(alpha, altitude, speed, 4.0, ramp=YAW_TRAIN_RAMP_S.get(alpha, 1.0))
        for alpha, (altitude, speed, _) in MULTISINE_ALPHAS.items()
    ]
    items += [_spiral_dive(alpha, *start) for alpha, start in SPIRAL_DIVES.items()]
    return items
