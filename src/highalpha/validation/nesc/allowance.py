"""What the reference tools' own discretisation leaves open in the F-16 cases.

The reference tools fly the F-16 in fixed frames, and in the autopilot cases (engagement at
t = 0, command steps, a saturating LQR autopilot that rolls at 150 deg/s with both lateral
surfaces at their stops) their frames show. What they are was found from the reference files
themselves (tests in ``tests/test_nesc_f16.py`` and ``tests/test_nesc_cases.py``):

- **sim_05 propagates at 100 Hz with the scheme of** :mod:`highalpha.validation.nesc.emulation`:
  body rates and ECI velocity by Adams-Bashforth 2, ECI position by the trapezoid of the old and new
  velocity, the body-from-ECI quaternion by Buss' second-order method (case 2 reproduced to 4e-14
  deg/s, 9e-10 deg, 2e-8 ft); 13.4's lateral deviation is a running sum whose -2000 ft step enters
  one frame after 20 s. Our models propagated that way follow sim_05 through the 13.3 and 13.4
  manoeuvres to a few 1e-4 deg/s of roll rate and tenths of a lbf of side force, where a plain AB2
  of our own state vector (the first identification) was 0.5 deg/s, 230 lbf and, in 13.4, 7.5 deg/s
  off: AB2 of body-axis velocity in a 150 deg/s roll is not what the tool does.
- sim_04 is no help for the lateral cases: its lateral-directional responses are those of the
  F-16 with the product of inertia's sign reversed (yaw rate 0.1 s after the 13.3 step:
  -9.2405 deg/s; ours with Ixz reversed -9.2436, with the file's sign -6.547, sim_05's -6.860).

So the band of sim_04 and sim_05 is, right after every discrete event, the band of two
discretisations of which neither is the continuous-time limit our RK4 at 400 Hz approaches.
:func:`reference_allowance` turns what was identified into an allowance for
:func:`highalpha.validation.nesc.compare.compare`:

1. sim_05's value is uncertain by its discretisation error, which we estimate with our own
   models: ``|x_sim05 scheme(t) - x_RK4(t)|`` (zero in steady flight; up to 15 deg/s of roll
   rate and 520 lbf of side force in the bang-bang roll-in after the 13.3 step, 730 lbf in
   13.4's);
2. an event is located in the references to one sim_05 frame, so our value at a row is its
   range over one frame (10 ms) either side. This is still needed where the emulation does not
   reproduce sim_05's event handling: the engagement of the laws at t = 0 in 15 and 16 (0.1 s
   later the emulation is 0.022 and 0.008 deg/s of pitch rate off sim_05) and the 13.1 step
   (0.77 lbf of normal force at 5.3 s); in 13.3 and 13.4 the emulation's own residual is up to
   12x and 9x the roll-rate floor, 3.5x and 5.4x the side-force floor, at the starts of the
   roll-outs.

sim_04's reversed Ixz is *not* allowed for: that would make the rule blind to the sign of Ixz.
The lateral variables of 13.3 and 13.4 pass on sim_05's side of the band.
"""

from __future__ import annotations

import numpy as np

from highalpha.validation.nesc.compare import (
    REFERENCE_FRAME_S,
    ReferenceAllowance,
    wrapped_difference,
)
from highalpha.validation.nesc.emulation import sim05_emulation
from highalpha.validation.nesc.flight import CaseFlight, SimulationResult

__all__ = ["ALLOWANCE_REASONS", "reference_allowance", "sim05_emulation"]

ALLOWANCE_REASONS = (
    "sim_05 propagates at 100 Hz (AB2 body rates and ECI velocity, trapezoid ECI position, "
    "Buss-2 quaternion; 13.4's deviation a running sum stepped one frame late): its value is "
    "widened by |our models propagated that way - our RK4|",
    "events are located in the references to one 100 Hz frame: our value is its range over "
    f"{REFERENCE_FRAME_S * 1e3:g} ms either side of the row",
)


def reference_allowance(flight: CaseFlight, result: SimulationResult) -> ReferenceAllowance | None:
    """The allowance for an F-16 case (``None`` for the others, which keep the plain rule).

    ``result`` is ``flight``'s run, recorded with ``window_s=REFERENCE_FRAME_S``.
    """
    if not flight.case.is_f16:
        return None
    duration = float(result.times[-1])
    emulation = sim05_emulation(flight, duration)
    if emulation.times.size != result.times.size or not np.allclose(
        emulation.times, result.times, atol=1e-9
    ):
        raise ValueError("the sim_05 emulation and the run do not share their rows")
    widening = {
        name: np.abs(wrapped_difference(name, emulation.columns[name], values))
        for name, values in result.columns.items()
        if name != "time"
    }
    return ReferenceAllowance(widening={"05": widening}, reasons=ALLOWANCE_REASONS)
