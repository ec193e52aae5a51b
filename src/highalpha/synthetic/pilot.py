"""A scripted test pilot: closed-loop stick, pedals and throttle through the FCS, nozzle inputs.

Why a pilot model
-----------------
High-alpha flight-test points (a stabilised 35 deg alpha with a sideslip sweep, an alpha sweep to
60 deg and beyond) are flown to *targets*: the pilot holds alpha, sideslip and bank on schedules.
Open-loop stick inputs cannot do that (iterated open-loop inputs depart at high alpha): the F-16
is statically unstable in pitch there and its rolling moments are non-linear in sideslip, so the
inputs must react to the aircraft. The pilot flies the simulation with real feedback, the way a
test pilot does, at a pilot rate of about 20 Hz, between the exact segments of
:class:`~highalpha.synthetic.segments.SegmentRunner`; :func:`~highalpha.synthetic.flying.fly`
flies a whole test point.

The pilot's loops (every pilot period ``T``; angles deg, rates deg/s)
--------------------------------------------------------------------
Pitch (stick force through the g-command CAS). The pilot wants the CAS error to be zero at the
target alpha. His mental model of the aircraft is the *reference* database (the ``f16`` model,
not the truth being flown), reduced to a normal-force curve ``CN_m(alpha)`` at zero sideslip,
stabilator and rates::

    nz_ff  = qbar S (CN_m(alpha_t) + dCN_trim) / W        load factor at the target alpha
    G      = qbar S CN_m'(alpha) / W + s_lim [alpha > a_lim]   g per deg the CAS sees
    g_want = nz_ff - 1 + L(alpha_t) + G (kp e + ki int(e) + kd (alpha_t' - alpha'))
    F_pitch = stick^-1(g_want - g_trim)

with ``e = alpha_t - alpha``, ``L`` the FCS alpha-limiter term and ``dCN_trim`` the pilot's
calibration of his curve on the trimmed start (it leaves out stabilator, flap and thrust effects,
and whatever the truth differs by). With the MATV-like FCS of
:func:`matv_fcs` the limiter is an alpha command above ``a_lim`` (the stick sets alpha where the
normal force no longer grows with alpha), so ``G`` never vanishes. ``G`` is floored at
``min_g_per_deg``.

Roll (stick force through the roll-rate CAS): the bank-rate demand of the bank loop (below) as a
body roll rate, limited to ``max_roll_rate_deg_s``; ``F_roll = roll^-1(p_want - p_trim)``.
Optionally the pilot closes his own roll-rate loop around the CAS (``kp_roll_rate``,
``ki_roll_rate_per_s``)::

    p_trim_want = p_want + kir int(p_want - p)          (he holds what stops the roll)
    F_roll      = roll^-1(p_trim_want + kpr (p_want - p) - p_trim)

The CAS is proportional (``da = -K (p_cmd - p)``, K = 0.2 deg per deg/s at low qbar), so a steady
rolling moment, e.g. a large sideslip's at high alpha, needs a steady rate error of ``da / K``:
the integral holds it (it stops winding while stick or aileron is at its limit), the
proportional part damps a roll-off faster than the CAS alone.

Yaw (pedal force; the pilot rudder of the yaw SAS): ``dr_want = kb e_b + kbi int(e_b) - kbd
beta'`` with ``e_b = beta_t - beta`` (positive rudder yaws the nose left, raising beta);
``F_pedal = pedal^-1(dr_want)``.

High-alpha lateral technique (``beta_with_nozzle``, ``rudder_roll_deg_per_deg_s``): at 35 deg
alpha and beyond the rudder has little yaw power and the F-16 is directionally unstable, so the
sideslip loop asks for a yawing-moment coefficient ``Cn_want = kn e_b + kni int(e_b) - knd beta'``
and flies it with the pilot's nozzle-yaw command, ``dy = asin(Cn_want qbar S b / (T l))``
(``l``: nozzle aft of the c.g.); the pedals then help the roll (the rudder's side force acts
above the c.g.: ``dr = k_rr (p_trim_want - p)``, the feet following the hand's roll trim), with
the FCS's aileron-rudder interconnect off.
Bank: ``phi_t' = k_phi (phi_t - phi) + ki int(...)``, turned into a body roll rate with the Euler
kinematics ``p = phi' - tan(theta) (q sin phi + r cos phi)``.

Throttle: the schedule (or the trim throttle). Nozzle: the MATV-like FCS slaves the nozzle to
the stabilator and rudder commands (the pilot's stick and pedal loops drive it); the pilot's own
nozzle-command channels carry open-loop inputs (e.g. nozzle doublets) from the targets.

Every loop output, and every open-loop test input (doublets, pulses: :mod:`highalpha.sim.inputs`
signals, added to the loop outputs), goes through a "neuromuscular" lag of ``lag_s`` (two
first-order sections of ``lag_s / 2``, critically damped) evaluated at the simulation rate: the
recorded stick, pedal, throttle and nozzle commands are continuous and start to move with zero
rate, as a pilot's do (a pilot-flown doublet is not a perfect step). That matters for the
extraction: a step input makes the angular accelerations kink, and a 5-point derivative is off
by about ``0.45 h`` times the jump in their rate at a kink.
During a *hands-off* window an axis' loop output is frozen (integrator held), as a pilot holds
the stick still while a doublet is flown. Integrators stop winding while their control saturates.

Inverse gradients (``stick^-1``...) are built from the FCS's own compiled gradient functions
with the vehicle's parameters, so a changed gradient is followed automatically.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from highalpha.aero import load_model
from highalpha.fcs import layout as fcs_layout
from highalpha.fcs.f16_control_laws import (
    pedal_force_to_rudder_deg,
    roll_force_to_rate_deg_s,
    roll_gain,
    stick_force_to_g,
)
from highalpha.sim import layout as sim_layout
from highalpha.sim.vehicle import Vehicle
from highalpha.synthetic.errors import PilotError
from highalpha.synthetic.targets import PILOT_AXES, PilotTargets

__all__ = ["PilotGains", "TestPilot"]

_COLUMN = sim_layout.CHANNEL_INDEX


@dataclass(frozen=True)
class PilotGains:
    """Gains and limits of the test pilot (units in the names; see the module docstring).

    The defaults fly every manoeuvre of :mod:`highalpha.synthetic.manoeuvres`; they were tuned on
    the ``f16`` model with the MATV-like FCS and hold with the truth databases of the examples.
    """

    rate_hz: float = 20.0
    lag_s: float = 0.1
    # pitch
    kp_alpha: float = 1.0
    ki_alpha_per_s: float = 0.5
    kd_alpha_s: float = 0.3
    min_g_per_deg: float = 0.02
    integrator_limit_deg: float = 15.0
    # roll
    k_bank_per_s: float = 1.5
    ki_bank_per_s2: float = 0.2
    max_roll_rate_deg_s: float = 150.0
    bank_integrator_limit_deg_s: float = 60.0
    #: integral of the roll-rate error (wanted minus measured body p) added to the roll-rate
    #: demand, per s: the pilot keeps moving the stick until the aircraft rolls as he wants, so
    #: a steady rolling moment (a sideslip's) is trimmed out whatever the roll CAS's gain; 0: off
    ki_roll_rate_per_s: float = 0.0
    roll_rate_integrator_limit_deg_s: float = 150.0
    #: extra roll-rate demand per deg/s of roll-rate error (the pilot's own roll damping on top
    #: of the CAS's, against a fast roll-off); 0: off
    kp_roll_rate: float = 0.0
    #: pilot rudder (deg) per deg/s of roll-rate error, used as a roll control at high alpha
    #: (negative rudder rolls left there, as its side force acts above the c.g.); 0: feet for yaw
    rudder_roll_deg_per_deg_s: float = 0.0
    # yaw
    #: the sideslip loop drives the pilot's nozzle-yaw command instead of the pedals; it then
    #: asks for a yawing-moment coefficient (gains below) and converts it with the thrust and qbar
    beta_with_nozzle: bool = False
    nozzle_cn_per_deg: float = 0.02
    nozzle_cn_per_deg_s: float = 0.01
    nozzle_cn_s_per_deg: float = 0.012
    k_beta_deg_per_deg: float = 2.0
    ki_beta_deg_per_deg_s: float = 1.5
    kd_beta_deg_s_per_deg: float = 0.5
    beta_integrator_limit_deg: float = 30.0
    # stick and pedal travel (lb)
    max_pull_lb: float = 146.0
    max_push_lb: float = 80.0
    max_roll_force_lb: float = 75.0
    max_pedal_lb: float = 450.0

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if isinstance(value, bool):
                continue
            if not (isinstance(value, int | float) and math.isfinite(value)):
                raise PilotError(f"pilot gain {name} must be a finite number, got {value!r}")
        for name in ("rate_hz", "max_pull_lb", "max_push_lb", "max_roll_force_lb", "max_pedal_lb"):
            if getattr(self, name) <= 0:
                raise PilotError(f"pilot gain {name} must be positive")
        if self.lag_s < 0:
            raise PilotError("pilot gain lag_s must be >= 0")

    def to_dict(self) -> dict[str, float]:
        """Plain-JSON form."""
        return asdict(self)


# --------------------------------------------------------------------------- inverse gradients
class _InverseGradient:
    """Force (lb) that gives a wanted output of an FCS gradient function (odd, monotonic).

    Inside the breakout the FCS output is zero whatever the force; the inverse ramps the force
    linearly from zero to just past the breakout over the smallest outputs, so that the pilot's
    force is continuous in what he wants (a small correction moves the stick through the
    breakout instead of jumping across it).
    """

    def __init__(self, function: Callable, params: NDArray, breakout: float, maximum: float):
        forces = np.linspace(breakout, maximum, 801)[1:]
        outputs = np.array([function(params, f) for f in forces])
        negative = np.array([-function(params, -f) for f in forces])
        self.sign = 1.0 if outputs[-1] > 0 else -1.0
        self.forces = np.concatenate([[0.0], forces])
        self.positive = np.concatenate([[0.0], outputs * self.sign])  # increasing
        self.negative = np.concatenate([[0.0], negative * self.sign])

    def __call__(self, wanted: float) -> float:
        wanted *= self.sign
        if wanted >= 0.0:
            return float(np.interp(wanted, self.positive, self.forces))
        return -float(np.interp(-wanted, self.negative, self.forces))


@lru_cache(maxsize=4)
def _normal_force_curve(model_name: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The pilot's mental model: CN(alpha) of a reference database at zero sideslip and dh."""

    model = load_model(model_name)
    alpha = np.arange(-20.0, 90.01, 1.0)
    lef = np.clip(1.38 * alpha + 1.45 - 9.05 * 0.03, 0.0, 25.0)
    inputs = {"alpha": alpha, "beta": 0.0, "dh": 0.0, "dlef": lef, "V": 300.0}
    inputs = {k: v for k, v in inputs.items() if k in model.inputs}
    result = model.evaluate(keep="totals", **inputs)
    return alpha, -np.asarray(result.total["CZ"], float)


# --------------------------------------------------------------------------- the pilot
@dataclass
class _LoopState:
    integral: float = 0.0
    frozen: float | None = None


class TestPilot:
    """The scripted test pilot of the module docstring, for one vehicle and one flight.

    Parameters
    ----------
    vehicle
        The vehicle flown (its FCS gradients and limiter are read).
    gains
        :class:`PilotGains`.
    reference_model
        Database name or folder of the pilot's mental model (default the ``f16`` model).
    """

    __test__ = False  # not a pytest class

    def __init__(
        self,
        vehicle: Vehicle,
        gains: PilotGains | None = None,
        reference_model: str = "f16",
    ) -> None:
        self.vehicle = vehicle
        self.gains = gains or PilotGains()
        params = vehicle.fcs_vector(1.0 / 100.0)
        self.params = params
        g = self.gains
        self.stick = _InverseGradient(
            stick_force_to_g, params, params[fcs_layout.P_STICK_BREAKOUT_LB], 400.0
        )
        self.roll_stick = _InverseGradient(
            roll_force_to_rate_deg_s, params, params[fcs_layout.P_ROLL_FORCE0_LB], 200.0
        )
        self.pedals = _InverseGradient(
            pedal_force_to_rudder_deg,
            params,
            params[fcs_layout.P_PEDAL_BREAKOUT_LB],
            g.max_pedal_lb,
        )
        self.curve_alpha, self.curve_cn = _normal_force_curve(reference_model)
        self.curve_slope = np.gradient(self.curve_cn, self.curve_alpha)
        aircraft = vehicle.aircraft
        self.area = aircraft.geometry.wing_area
        self.span = aircraft.geometry.span
        self.nozzle_arm = float(
            vehicle.cg_position_ft()[0] - aircraft.nozzle.position_ft[0]
        )  # ft, nozzle aft of the c.g.
        self.weight = aircraft.mass.weight
        self.limiter_alpha = float(params[fcs_layout.P_LIMITER_ALPHA1])
        self.limiter_slope = float(params[fcs_layout.P_LIMITER_SLOPE2])
        self.loops = {axis: _LoopState() for axis in (*PILOT_AXES, "roll_rate")}

    def nozzle_yaw_for(self, moment: float, row: NDArray[np.float64]) -> float:
        """Nozzle yaw (deg) that gives a nose-left yawing-moment coefficient ``moment``.

        ``N = -T sin(dy) l / (qbar S b)`` with ``l`` the nozzle's distance aft of the c.g.
        """
        thrust = max(row[_COLUMN["thrust"]], 1.0)
        qbar = row[_COLUMN["qbar"]]
        ratio = moment * qbar * self.area * self.span / (thrust * self.nozzle_arm)
        return math.degrees(math.asin(min(max(ratio, -1.0), 1.0)))

    def limiter_g(self, alpha: float) -> float:
        """The FCS alpha-limiter term at ``alpha`` (g), as the pilot anticipates it."""
        p = self.params
        a1, a2 = p[fcs_layout.P_LIMITER_ALPHA1], p[fcs_layout.P_LIMITER_ALPHA2]
        s1, s2 = p[fcs_layout.P_LIMITER_SLOPE1], p[fcs_layout.P_LIMITER_SLOPE2]
        return s1 * max(0.0, alpha - a1) + (s2 - s1) * max(0.0, alpha - a2)

    def commands(
        self,
        time: float,
        row: NDArray[np.float64],
        targets: PilotTargets,
        trim: Mapping[str, float],
        previous: Mapping[str, float],
    ) -> dict[str, float]:
        """The loop outputs (forces lb, throttle) for the next pilot period.

        ``row`` is the simulation record at ``time``; ``trim`` holds the FCS trim offsets
        (``g``, ``roll_rate``), the trim throttle and ``cn_offset``, the normal-force calibration
        of the mental model at the trim; ``previous`` the last outputs.
        """
        g = self.gains
        period = 1.0 / g.rate_hz
        out = dict(previous)
        alpha = row[_COLUMN["alpha"]]
        qbar = row[_COLUMN["qbar"]]
        # ---- pitch
        if targets.alpha is not None:
            loop = self.loops["pitch"]
            if targets.is_hands_off("pitch", time):
                loop.frozen = previous["pitch_force"] if loop.frozen is None else loop.frozen
                out["pitch_force"] = loop.frozen
            else:
                loop.frozen = None
                target = float(targets.alpha(time))
                error = target - alpha
                cn = float(np.interp(target, self.curve_alpha, self.curve_cn)) + trim["cn_offset"]
                slope = max(float(np.interp(alpha, self.curve_alpha, self.curve_slope)), 0.0)
                nz_ff = qbar * self.area * cn / self.weight
                sensitivity = qbar * self.area * slope / self.weight
                if alpha > self.limiter_alpha:
                    sensitivity += self.limiter_slope
                sensitivity = max(sensitivity, g.min_g_per_deg)
                rate_error = targets.alpha.slope(time) - row[_COLUMN["alpha_dot"]]
                correction = (
                    g.kp_alpha * error + g.ki_alpha_per_s * loop.integral
                    + g.kd_alpha_s * rate_error
                )  # fmt: skip
                wanted = nz_ff - 1.0 + self.limiter_g(target) + sensitivity * correction
                force = self.stick(wanted - trim["g"])
                clipped = min(max(force, -g.max_push_lb), g.max_pull_lb)
                # integrate unless the stick is against its stop in the direction of the error
                if clipped == force or (force > clipped) != (error > 0):
                    loop.integral += error * period
                    limit = g.integrator_limit_deg / max(g.ki_alpha_per_s, 1e-9)
                    loop.integral = min(max(loop.integral, -limit), limit)
                out["pitch_force"] = clipped
        # ---- roll
        roll_rudder = 0.0
        if targets.bank is not None:
            loop = self.loops["roll"]
            if targets.is_hands_off("roll", time):
                loop.frozen = previous["roll_force"] if loop.frozen is None else loop.frozen
                out["roll_force"] = loop.frozen
            else:
                loop.frozen = None
                error = float(targets.bank(time)) - row[_COLUMN["phi"]]
                error = (error + 180.0) % 360.0 - 180.0
                bank_rate = g.k_bank_per_s * error + targets.bank.slope(time)
                if g.ki_bank_per_s2 > 0:
                    loop.integral += error * period
                    limit = g.bank_integrator_limit_deg_s / g.ki_bank_per_s2
                    loop.integral = min(max(loop.integral, -limit), limit)
                    bank_rate += g.ki_bank_per_s2 * loop.integral
                # body roll rate for that bank rate: phi' = p + tan(theta) (q sin phi + r cos phi)
                phi = math.radians(row[_COLUMN["phi"]])
                theta = math.radians(min(max(row[_COLUMN["theta"]], -70.0), 70.0))
                coupling = math.tan(theta) * (
                    row[_COLUMN["q"]] * math.sin(phi) + row[_COLUMN["r"]] * math.cos(phi)
                )
                rate = bank_rate - math.degrees(coupling)
                rate = min(max(rate, -g.max_roll_rate_deg_s), g.max_roll_rate_deg_s)
                rate_error = rate - math.degrees(row[_COLUMN["p"]])
                # roll trim: the integral of the rate error (the stick held against a steady
                # rolling moment), then the pilot's own roll damping on top
                trim_demand = rate
                if g.ki_roll_rate_per_s > 0:
                    trim_demand += g.ki_roll_rate_per_s * self.loops["roll_rate"].integral
                demand = trim_demand + g.kp_roll_rate * rate_error
                force = self.roll_stick(demand - trim["roll_rate"])
                # the aileron the roll CAS makes of that demand (deg, + left roll)
                aileron = -float(roll_gain(self.params, qbar)) * (
                    demand - math.degrees(row[_COLUMN["p"]])
                )
                saturated = (
                    abs(force) >= g.max_roll_force_lb
                    or abs(aileron) >= self.params[fcs_layout.P_DA_CMD_MAX]
                )
                if g.ki_roll_rate_per_s > 0 and (
                    not saturated or (aileron > 0) == (rate_error > 0)
                ):  # wind only while stick and aileron have travel left, or unwinding
                    rate_loop = self.loops["roll_rate"]
                    rate_loop.integral += rate_error * period
                    limit = g.roll_rate_integrator_limit_deg_s / g.ki_roll_rate_per_s
                    rate_loop.integral = min(max(rate_loop.integral, -limit), limit)
                out["roll_force"] = min(max(force, -g.max_roll_force_lb), g.max_roll_force_lb)
                if g.rudder_roll_deg_per_deg_s:
                    # the feet follow the hand's roll trim (not its quick damping inputs, which
                    # through the rudder's yaw would excite the Dutch roll)
                    roll_rudder += g.rudder_roll_deg_per_deg_s * (
                        trim_demand - math.degrees(row[_COLUMN["p"]])
                    )
        # ---- yaw
        rudder = roll_rudder
        if targets.beta is not None:
            loop = self.loops["yaw"]
            channel = "nozzle_yaw_command" if g.beta_with_nozzle else "pedal_force"
            limit_deg = (
                self.params[fcs_layout.P_NOZZLE_RADIAL_MAX]
                if g.beta_with_nozzle
                else self.params[fcs_layout.P_DR_PILOT_MAX]
            )
            if targets.is_hands_off("yaw", time):
                if g.beta_with_nozzle:
                    loop.frozen = previous[channel] if loop.frozen is None else loop.frozen
                    out[channel] = loop.frozen
            else:
                loop.frozen = None
                error = float(targets.beta(time)) - row[_COLUMN["beta"]]
                beta_rate = row[_COLUMN["beta_dot"]]
                # positive rudder and positive nozzle yaw both yaw the nose left (beta up)
                if g.beta_with_nozzle:
                    moment = (
                        g.nozzle_cn_per_deg * error
                        + g.nozzle_cn_per_deg_s * loop.integral
                        - g.nozzle_cn_s_per_deg * beta_rate
                    )
                    demand = self.nozzle_yaw_for(moment, row)
                    integral_gain = g.nozzle_cn_per_deg_s
                else:
                    demand = (
                        g.k_beta_deg_per_deg * error
                        + g.ki_beta_deg_per_deg_s * loop.integral
                        - g.kd_beta_deg_s_per_deg * beta_rate
                    )
                    integral_gain = g.ki_beta_deg_per_deg_s
                if abs(demand) < limit_deg or (demand > 0) != (error > 0):
                    loop.integral += error * period
                    limit = g.beta_integrator_limit_deg / max(integral_gain, 1e-9)
                    if g.beta_with_nozzle:
                        limit = 0.1 / max(integral_gain, 1e-9)  # Cn
                    loop.integral = min(max(loop.integral, -limit), limit)
                if g.beta_with_nozzle:
                    out[channel] = min(max(demand, -limit_deg), limit_deg)
                else:
                    rudder += demand
        # the pedals serve the sideslip loop, the rudder-roll technique, or both; they are held
        # still while any loop they serve is hands-off
        pedal_loops = []
        if targets.beta is not None and not g.beta_with_nozzle:
            pedal_loops.append("yaw")
        if targets.bank is not None and g.rudder_roll_deg_per_deg_s:
            pedal_loops.append("roll")
        if pedal_loops:
            if any(targets.is_hands_off(axis, time) for axis in pedal_loops):
                out["pedal_force"] = previous["pedal_force"]
            else:
                force = self.pedals(rudder)
                out["pedal_force"] = min(max(force, -g.max_pedal_lb), g.max_pedal_lb)
        # ---- throttle
        if targets.throttle is not None and not targets.is_hands_off("throttle", time):
            out["throttle"] = min(max(float(targets.throttle(time)), 0.0), 1.0)
        return out
