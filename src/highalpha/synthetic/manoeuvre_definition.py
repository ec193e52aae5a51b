"""The type of a library manoeuvre: start condition, targets, inputs, FCS, checks.

Times are in seconds from the start of the test point; ``"trim"`` (:data:`TRIM`) in a target
means the trimmed value.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from highalpha.fcs import F16FcsParameters
from highalpha.jsonvalue import JsonValue
from highalpha.sim.inputs import Signal
from highalpha.sim.trim import TrimResult, trim
from highalpha.sim.vehicle import Vehicle
from highalpha.synthetic.checks import Check
from highalpha.synthetic.matv import matv_fcs
from highalpha.synthetic.pilot import PilotGains
from highalpha.synthetic.targets import PilotTargets, Schedule

__all__ = ["HIGH_ALPHA_FCS", "HIGH_ALPHA_PILOT", "TRIM", "Manoeuvre", "Point", "TargetPoints"]

#: FCS options (:func:`matv_fcs` keywords) of the high-alpha lateral technique.
HIGH_ALPHA_FCS: dict[str, float | bool] = {
    "nozzle_per_rudder": 0.0,
    "aileron_rudder_interconnect": False,
}
#: Pilot gains of the high-alpha lateral technique (sideslip on the nozzle, rudder for roll).
HIGH_ALPHA_PILOT = PilotGains(
    beta_with_nozzle=True, rudder_roll_deg_per_deg_s=0.2, k_bank_per_s=0.7, ki_bank_per_s2=0.1
)

#: Stands for the trimmed value in a target.
TRIM = "trim"

#: One target breakpoint: ``(time, value or "trim")``.
Point = tuple[float, float | str]
#: A target: breakpoints, a constant, ``"trim"``, or None (that loop off).
TargetPoints = Sequence[Point] | float | str | None


def _schedule(points: TargetPoints, trimmed: float) -> Schedule | None:
    if points is None:
        return None
    if points == TRIM:
        return Schedule.constant(trimmed)
    if isinstance(points, int | float):
        return Schedule.constant(float(points))
    return Schedule(
        tuple(float(t) for t, _ in points),
        tuple(trimmed if v == TRIM else float(v) for _, v in points),
    )


@dataclass(frozen=True)
class Manoeuvre:
    """A flight-test point (see the module docstring for the library).

    Attributes
    ----------
    name, title, excites
        Identifier, one-line title, and what the point excites (for the description file).
    altitude_ft, airspeed_ft_s, gamma_deg
        Start: wings-level trim there (ft, ft/s true airspeed, deg).
    duration_s
        Length of the test point.
    alpha, beta, bank, throttle
        Target points ``(time, value or "trim")`` (deg; throttle 0..1), or a constant, or None
        (that loop off).
    open_loop
        Open-loop test inputs on the pilot channels.
    hands_off
        Axis -> windows in which the pilot holds that control still.
    gains
        :class:`PilotGains` of the point.
    fcs
        Keywords of :func:`matv_fcs`.
    checks
        What a flight of the point must achieve.
    analysis_window
        ``(start, end)`` s of the data worth analysing (after the entry, before the exit).
    """

    name: str
    title: str
    excites: str
    altitude_ft: float
    airspeed_ft_s: float
    duration_s: float
    alpha: TargetPoints = None
    beta: TargetPoints = 0.0
    bank: TargetPoints = 0.0
    throttle: TargetPoints = None
    gamma_deg: float = 0.0
    open_loop: tuple[Signal, ...] = ()
    hands_off: Mapping[str, tuple[tuple[float, float], ...]] = field(default_factory=dict)
    gains: PilotGains = field(default_factory=PilotGains)
    fcs: Mapping[str, float | bool] = field(default_factory=dict)
    checks: tuple[Check, ...] = ()
    analysis_window: tuple[float, float] = (0.0, math.inf)

    def start(self, vehicle: Vehicle) -> TrimResult:
        """The trimmed start of this point for ``vehicle``."""
        return trim(vehicle, self.altitude_ft, self.airspeed_ft_s, gamma_deg=self.gamma_deg)

    def flight_control(self) -> F16FcsParameters:
        """The FCS parameters this point is flown with (:func:`matv_fcs` of :attr:`fcs`)."""
        return matv_fcs(**dict(self.fcs))

    def targets(self, start: TrimResult) -> PilotTargets:
        """Target schedules with ``"trim"`` replaced by the start's values."""
        return PilotTargets(
            alpha=_schedule(self.alpha, start.alpha_deg),
            beta=_schedule(self.beta, start.beta_deg),
            bank=_schedule(self.bank, start.phi_deg),
            throttle=_schedule(self.throttle, start.throttle),
            open_loop=self.open_loop,
            hands_off=self.hands_off,
        )

    def describe(self) -> dict[str, JsonValue]:
        """Plain-JSON description (for a test point's description file)."""

        def points(value: TargetPoints) -> float | str | list[list[float | str]] | None:
            if value is None or isinstance(value, int | float | str):
                return value
            return [[t, v] for t, v in value]

        return {
            "name": self.name,
            "title": self.title,
            "excites": self.excites,
            "start": {
                "altitude_ft": self.altitude_ft,
                "airspeed_ft_s": self.airspeed_ft_s,
                "gamma_deg": self.gamma_deg,
                "trim": "wings level",
            },
            "duration_s": self.duration_s,
            "targets": {
                "alpha_deg": points(self.alpha),
                "beta_deg": points(self.beta),
                "bank_deg": points(self.bank),
                "throttle": points(self.throttle),
            },
            "open_loop": [repr(s) for s in self.open_loop],
            "hands_off": {k: [list(w) for w in v] for k, v in self.hands_off.items()},
            "pilot_gains": self.gains.to_dict(),
            "fcs": {"kind": "matv_fcs", **dict(self.fcs)},
            "checks": [c.describe() for c in self.checks],
            "analysis_window_s": list(self.analysis_window),
        }
