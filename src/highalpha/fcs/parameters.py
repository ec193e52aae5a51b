"""F-16 FCS parameters: named values with their sources, packed into the compiled kernels' vector.

Sources
-------
[TP1538]
    Nguyen, Ogburn, Gilbert, Kibler, Brown, Deal, *Simulator Study of Stall/Post-Stall
    Characteristics of a Fighter Airplane With Relaxed Longitudinal Static Stability*, NASA TP-1538,
    1979 (NTRS 19800005879), Appendix A pp. 34-35 (text verified, see
    ``shared/data/tp1538/notes/MANIFEST.md``); block diagrams figs. 62-65 are not available as
    text, so every number that only appears in those figures comes from [DEMO] or [ADA055].
[DEMO]
    The open "F-16 Demo" external flight model for DCS World (CptSmiley, 2012; public repository
    ``RagnarDa/F-16Demo``, ``FlightModel/F_16Demo/FlightControls/F16FlightControls.h``), which cites
    TP-1538 and is the transcription used here for the stick-force gradients,
    prefilters, feedback filters, forward-path gains, gain schedules, pedal gradient.
[ADA055]
    The F-16 production control-law description AD-A055-417 as transcribed in mscsim
    (``marek-cel/mscsim``, ``src/fdm_f16/f16_FLCS.cpp``). Used to corroborate structure (alpha
    limiter breakpoints 15 / 20.4 deg with q lead in both terms, the roll-rate filter
    (4s^2+64s+6400)/(s^2+80s+6400), yaw SAS gain 0.5 and alpha-feedback gain 0.5 that mscsim
    attributes to TP-1538 pp. 210 and 216, the 19.32 deg/g lateral-acceleration gain).
[CHOICE]
    Not given by any public source found; chosen here, stated at the field.

Where [DEMO] and [TP1538] disagree the report wins: the alpha-limiter slope above 20.4 deg is
1.322 g/deg (TP-1538) rather than [DEMO]'s 0.69 g/deg above 22.5 deg (which would put the 1-g
alpha limit at 28 deg instead of the report's "approximately 25 deg"), and the ARI slope is the
report's 0.075 /deg rather than [DEMO]'s 0.05 /deg.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from highalpha.fcs import layout as fcs_layout
from highalpha.fcs.f16_control_laws import refresh_coefficients

__all__ = [
    "ActuatorSpec",
    "F16FcsParameters",
    "FcsParameterError",
    "FilterSpec",
    "default_actuators",
    "default_filters",
]


class FcsParameterError(ValueError):
    """An FCS parameter is invalid; the message names it."""


@dataclass(frozen=True)
class FilterSpec:
    """A continuous first- or second-order filter ``num(s)/den(s)`` and its prewarp frequency.

    Parameters
    ----------
    numerator, denominator
        Coefficients, highest power first, at most second order (``(1.0, 0.0)`` is ``s``).
    prewarp_rad_s
        Frequency (rad/s) at which the Tustin discretisation matches the continuous response
        exactly; 0 for the plain bilinear transform.
    """

    numerator: tuple[float, ...]
    denominator: tuple[float, ...]
    prewarp_rad_s: float = 0.0

    def padded(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """``(n2, n1, n0), (d2, d1, d0)`` with leading zeros."""
        if not 1 <= len(self.numerator) <= 3 or not 1 <= len(self.denominator) <= 3:
            raise FcsParameterError(
                f"filter {self}: numerator and denominator need 1 to 3 coefficients"
            )
        num = (0.0,) * (3 - len(self.numerator)) + tuple(float(v) for v in self.numerator)
        den = (0.0,) * (3 - len(self.denominator)) + tuple(float(v) for v in self.denominator)
        return num, den  # type: ignore[return-value]


@dataclass(frozen=True)
class ActuatorSpec:
    """First-order lag with rate and position limits (deg, deg/s, s)."""

    tau_s: float
    rate_deg_s: float
    min_deg: float
    max_deg: float


def _lag(pole: float) -> FilterSpec:
    return FilterSpec((pole,), (1.0, pole), prewarp_rad_s=pole)


def default_filters() -> dict[str, FilterSpec]:
    """The continuous filters of the control laws, keyed by ``layout.FILTER_NAMES``.

    Values from [DEMO] (the LEF lead from [TP1538]); all are prewarped at their pole or natural
    frequency. At 120 Hz that moves the low-frequency filters by less than 0.1 % and keeps the
    50, 60 and 80 rad/s sections from being warped by up to 3.5 %.
    """
    return {
        "pitch_command": _lag(4.0),  # 4/(s+4) [DEMO]
        "nz": _lag(15.0),  # 15/(s+15) on nz - 1 [DEMO]
        "q_washout": FilterSpec((1.0, 0.0), (1.0, 1.0), 1.0),  # s/(s+1) [DEMO]
        "alpha": _lag(10.0),  # 10/(s+10) [DEMO], [ADA055]
        "pitch_lead": FilterSpec((3.0, 15.0), (1.0, 15.0), 15.0),  # (3s+15)/(s+15) [DEMO]
        "roll_stick": _lag(60.0),  # 60/(s+60) on lateral force [DEMO], [ADA055]
        "roll_command": _lag(10.0),  # 10/(s+10) [DEMO], [ADA055]
        "p_lag": _lag(50.0),  # 50/(s+50) [DEMO], [ADA055]
        # (4s^2 + 64s + 6400)/(s^2 + 80s + 6400) [DEMO], [ADA055]; natural frequency 80 rad/s
        "p_filter": FilterSpec((4.0, 64.0, 6400.0), (1.0, 80.0, 6400.0), 80.0),
        "rudder_command": _lag(4.0),  # 4/(s+4) [DEMO]
        "yaw_washout": FilterSpec((1.0, 0.0), (1.0, 1.0), 1.0),  # s/(s+1) [DEMO]
        "yaw_lead": FilterSpec((3.0, 15.0), (1.0, 15.0), 15.0),  # (3s+15)/(s+15) [DEMO], [ADA055]
        "lef_lead": FilterSpec((2.0, 7.25), (1.0, 7.25), 7.25),  # (2s+7.25)/(s+7.25) [TP1538]
    }


def default_actuators() -> dict[str, ActuatorSpec]:
    """Actuator models keyed by ``layout.ACTUATOR_NAMES``.

    Stabilator, ailerons, differential tail, rudder, LEF: [TP1538] Appendix A and Table I. The
    differential-tail limit 5.375 deg is Table I (Appendix A rounds it to 5.38; it is exactly
    21.5/4, the aileron limit over the 4:1 ratio). Speed brake: only its 0..60 deg travel is in
    [TP1538]; the 30 deg/s pure rate limit (2 s to full travel) is [CHOICE]. Thrust-vectoring
    nozzle: 17 deg (the MATV AVEN deflection usually quoted) and 60 deg/s with the surfaces'
    0.0495 s lag are [CHOICE] placeholders until public MATV actuator figures are found.
    """
    return {
        "dh": ActuatorSpec(0.0495, 60.0, -25.0, 25.0),
        "da": ActuatorSpec(0.0495, 80.0, -21.5, 21.5),
        "dd": ActuatorSpec(0.0495, 60.0, -5.375, 5.375),
        "dr": ActuatorSpec(0.0495, 120.0, -30.0, 30.0),
        "dlef": ActuatorSpec(0.136, 25.0, 0.0, 25.0),
        "dsb": ActuatorSpec(0.0, 30.0, 0.0, 60.0),
        "nozzle_pitch": ActuatorSpec(0.0495, 60.0, -17.0, 17.0),
        "nozzle_yaw": ActuatorSpec(0.0495, 60.0, -17.0, 17.0),
    }


# qbar schedule of the pitch forward-path gain [DEMO]: 1 up to 9.576 kN/m^2 (200 psf), then
# -0.018 per kN/m^2 to 43 kN/m^2, then -0.003 per kN/m^2, floored at 0.05. [DEMO]'s code converts
# psf with 1.4881639e-3 (a lb/ft -> kg/m factor), which keeps its gain at 1 everywhere; the
# schedule below uses the intended 0.0478803 kN/m^2 per psf.
_KN_M2_PER_PSF = 0.047880259
_PITCH_Q_KNM2 = (9.576, 43.0, (0.5277 - 0.05) / 0.003)
_PITCH_SCHEDULE_Q = (
    0.0,
    _PITCH_Q_KNM2[0] / _KN_M2_PER_PSF,
    _PITCH_Q_KNM2[1] / _KN_M2_PER_PSF,
    _PITCH_Q_KNM2[2] / _KN_M2_PER_PSF,
)
# [DEMO]'s formula steps from 1 to 0.99954 at 200 psf; the table starts the slope at 1.0 there.
_PITCH_SCHEDULE_K = (1.0, 1.0, -0.018 * 43.0 + 1.1719, 0.05)


@dataclass(frozen=True)
class F16FcsParameters:
    """Every tunable of the F-16 FCS, in the units of its name; defaults after TP-1538 App. A.

    Fields are grouped by channel; the source tag of each default is in the comment after it
    (see the module docstring for [TP1538], [DEMO], [ADA055], [CHOICE]). Build a variant with
    :func:`dataclasses.replace` or :meth:`with_opened_limits`, then pack it with
    :meth:`to_vector` for the compiled kernels.
    """

    # --- switches: off -> that channel's surfaces follow the direct inputs through the actuators
    fcs_on: bool = True
    pitch_on: bool = True
    roll_on: bool = True
    yaw_on: bool = True
    lef_on: bool = True

    # --- pitch: stick force (lb, + aft) to incremental g command [DEMO]. Breakout 8 lb, knee 33 lb.
    # [DEMO]'s forward side reaches exactly -4 g at its 80 lb maximum push with 0.032/0.0681 g/lb,
    # which identifies the other pair (0.016/0.067 g/lb, +8 g at 146 lb) as the aft side.
    stick_breakout_lb: float = 8.0
    stick_knee_lb: float = 33.0
    stick_pull_slope1_g_per_lb: float = 0.016
    stick_pull_slope2_g_per_lb: float = 0.067
    stick_push_slope1_g_per_lb: float = 0.032
    stick_push_slope2_g_per_lb: float = 0.0681
    # incremental g about nz = 1 (feedback is nz - 1): -3 g .. +9 g total [DEMO]
    g_command_min: float = -4.0
    g_command_max: float = 8.0
    # alpha feedback: limited, then 10/(s+10) [DEMO], [ADA055]
    alpha_feedback_min_deg: float = -5.0
    alpha_feedback_max_deg: float = 30.0
    # alpha limiter, g subtracted from the command [TP1538]: 0.322 g/deg from 15 deg, 1.322 g/deg
    # above 20.4 deg; with the +8 g command limit the 1-g limit is 25.14 deg ("approximately 25").
    limiter_alpha1_deg: float = 15.0
    limiter_slope1_g_per_deg: float = 0.322
    limiter_alpha2_deg: float = 20.4
    limiter_slope2_g_per_deg: float = 1.322
    # pitch-rate lead in the limiter, deg alpha per deg/s of washed-out q (x K(qbar)) [DEMO];
    # applied to both breakpoints as in [ADA055]
    limiter_q_lead_deg_per_deg_s: float = 0.7
    # washed-out q in the g error [DEMO] (a C*-like blend, crossover speed about 370 ft/s)
    q_feedback_g_per_deg_s: float = 0.2
    pitch_kp_deg_per_g: float = 2.5  # [DEMO]
    pitch_ki_per_s: float = 2.5  # integrator 2.5/s on the proportional path [DEMO]
    pitch_integrator_limit_deg: float = 25.0  # [DEMO]
    alpha_feedback_deg_per_deg: float = 0.5  # [DEMO]; [ADA055] cites TP-1538 p. 210 for 0.5
    pitch_schedule_qbar_psf: tuple[float, ...] = _PITCH_SCHEDULE_Q  # K(qbar) [DEMO]
    pitch_schedule_gain: tuple[float, ...] = _PITCH_SCHEDULE_K
    dh_command_max_deg: float = 25.0  # [TP1538]

    # --- roll: lateral force (lb, + right) to roll-rate command (deg/s) [DEMO]: breakout 3 lb, then
    # 0.9091, 2.857, 7.586 (deg/s)/lb, i.e. the points below (300 deg/s at [DEMO]'s 75 lb maximum)
    roll_gradient_force_lb: tuple[float, ...] = (3.0, 25.0, 46.0, 75.0)
    roll_gradient_rate_deg_s: tuple[float, ...] = (0.0, 20.0, 80.0, 300.0)
    roll_rate_command_max_deg_s: float = 308.0  # [TP1538] "up to a maximum 308 deg/sec"
    # roll-rate error gain (deg aileron per deg/s) vs qbar [DEMO]: 0.2 below 400 psf, 0.1 above 500
    roll_schedule_qbar_psf: tuple[float, ...] = (400.0, 500.0)
    roll_schedule_gain: tuple[float, ...] = (0.2, 0.1)
    da_command_max_deg: float = 21.5  # [TP1538]
    dd_per_da: float = 0.25  # [TP1538] 4 deg aileron per 1 deg differential tail
    dd_command_max_deg: float = 5.375  # [TP1538] Table I
    # spin prevention above filtered alpha 29 deg [TP1538]; roll CAS disengaged, yaw-rate
    # feedback to the roll surfaces (gain [CHOICE]: TP-1538 gives none in the text; 0.75 like the
    # rudder; sign from TP-1538 Table III where da > 0 yaws the nose right above alpha 20 deg, so
    # da = -k r opposes r)
    spin_alpha_deg: float = 29.0
    spin_roll_gain_deg_per_deg_s: float = 0.75
    spin_rudder_gain_deg_per_deg_s: float = 0.75  # [TP1538] 0.75 deg/deg/sec

    # --- yaw: pedal force (lb, + right) [DEMO]: 44 lb breakout, 0.0739 deg/lb (30 deg at 450 lb)
    pedal_breakout_lb: float = 44.0
    pedal_gradient_deg_per_lb: float = 0.0739
    dr_pilot_max_deg: float = 30.0  # [TP1538]
    rudder_fade_alpha0_deg: float = 20.0  # [TP1538] pilot rudder reduced to zero from 20 ...
    rudder_fade_alpha1_deg: float = 30.0  # ... to 30 deg alpha
    yaw_sas_gain: float = 0.5  # deg/(deg/s) [ADA055] citing TP-1538 p. 216
    ay_gain_deg_s_per_g: float = 19.32  # ny inside the SAS gain [ADA055] (9.66 deg/g in all)
    ari_slope_per_deg: float = 0.075  # [TP1538] ARI gain slope at low speed
    ari_max: float = 1.5  # [DEMO]
    dr_command_max_deg: float = 30.0  # [TP1538]

    # --- LEF: 1.38 (2s+7.25)/(s+7.25) alpha - 9.05 qbar/ps + 1.45, 0..25 deg [TP1538]
    lef_alpha_gain: float = 1.38
    lef_qbar_ps_gain_deg: float = 9.05
    lef_bias_deg: float = 1.45
    lef_command_min_deg: float = 0.0
    lef_command_max_deg: float = 25.0

    # --- thrust vectoring [CHOICE]: pilot/direct nozzle commands, optionally plus a share of the
    # stabilator and rudder commands (0 = off, the TP-1538 aircraft has no vectoring)
    tv_pitch_per_dh: float = 0.0
    tv_yaw_per_dr: float = 0.0
    nozzle_radial_max_deg: float = 17.0

    filters: MappingProxyType = field(default_factory=lambda: MappingProxyType(default_filters()))
    actuators: MappingProxyType = field(
        default_factory=lambda: MappingProxyType(default_actuators())
    )

    def __post_init__(self) -> None:
        # accept plain dicts for filters/actuators and freeze them
        for name in ("filters", "actuators"):
            value = getattr(self, name)
            if not isinstance(value, MappingProxyType):
                object.__setattr__(self, name, MappingProxyType(dict(value)))
        self.validate()

    def __reduce__(
        self,
    ) -> tuple[Callable[[dict[str, object]], F16FcsParameters], tuple[dict[str, object]]]:
        # a mapping proxy does not pickle: the fields travel as plain dicts and are frozen
        # again on arrival (what a process pool or a cluster sends with a vehicle)
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values["filters"] = dict(self.filters)
        values["actuators"] = dict(self.actuators)
        return (_parameters_from, (values,))

    # ------------------------------------------------------------------ validation
    def validate(self) -> None:
        """Raise :class:`FcsParameterError` naming the first inconsistent parameter."""
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise FcsParameterError(f"{f.name} must be finite, got {value}")
        if set(self.filters) != set(fcs_layout.FILTER_NAMES):
            missing = sorted(set(fcs_layout.FILTER_NAMES) - set(self.filters))
            extra = sorted(set(self.filters) - set(fcs_layout.FILTER_NAMES))
            raise FcsParameterError(f"filters: missing {missing}, unknown {extra}")
        if set(self.actuators) != set(fcs_layout.ACTUATOR_NAMES):
            missing = sorted(set(fcs_layout.ACTUATOR_NAMES) - set(self.actuators))
            extra = sorted(set(self.actuators) - set(fcs_layout.ACTUATOR_NAMES))
            raise FcsParameterError(f"actuators: missing {missing}, unknown {extra}")
        for name, spec in self.filters.items():
            num, den = spec.padded()
            if den == (0.0, 0.0, 0.0) or (den[0] == 0.0 and den[1] == 0.0):
                raise FcsParameterError(f"filter {name}: denominator must be of order 1 or 2")
            if den[0] == 0.0 and num[0] != 0.0:
                raise FcsParameterError(f"filter {name}: improper (numerator order > denominator)")
            roots = np.roots(np.trim_zeros(np.asarray(den), "f"))
            if np.any(roots.real >= 0.0):
                raise FcsParameterError(f"filter {name}: poles {roots} not all stable")
            if spec.prewarp_rad_s < 0.0:
                raise FcsParameterError(f"filter {name}: prewarp_rad_s must be >= 0")
        for name, act in self.actuators.items():
            if act.tau_s < 0.0:
                raise FcsParameterError(f"actuator {name}: tau_s must be >= 0, got {act.tau_s}")
            if not act.rate_deg_s > 0.0:
                raise FcsParameterError(f"actuator {name}: rate_deg_s must be > 0")
            if not act.min_deg <= act.max_deg:
                raise FcsParameterError(f"actuator {name}: min_deg > max_deg")
        pairs = (
            ("stick_breakout_lb", "stick_knee_lb"),
            ("g_command_min", "g_command_max"),
            ("alpha_feedback_min_deg", "alpha_feedback_max_deg"),
            ("limiter_alpha1_deg", "limiter_alpha2_deg"),
            ("lef_command_min_deg", "lef_command_max_deg"),
        )
        for low, high in pairs:
            if getattr(self, low) > getattr(self, high):
                raise FcsParameterError(f"{low} must not exceed {high}")
        if not self.rudder_fade_alpha0_deg < self.rudder_fade_alpha1_deg:
            raise FcsParameterError("rudder_fade_alpha0_deg must be below rudder_fade_alpha1_deg")
        for name, size in (
            ("pitch_schedule_qbar_psf", fcs_layout.PITCH_SCHEDULE_POINTS),
            ("pitch_schedule_gain", fcs_layout.PITCH_SCHEDULE_POINTS),
            ("roll_gradient_force_lb", fcs_layout.ROLL_GRADIENT_POINTS),
            ("roll_gradient_rate_deg_s", fcs_layout.ROLL_GRADIENT_POINTS),
            ("roll_schedule_qbar_psf", fcs_layout.ROLL_SCHEDULE_POINTS),
            ("roll_schedule_gain", fcs_layout.ROLL_SCHEDULE_POINTS),
        ):
            value = getattr(self, name)
            if len(value) != size:
                raise FcsParameterError(f"{name} needs {size} values, got {len(value)}")
        for name in ("pitch_schedule_qbar_psf", "roll_gradient_force_lb", "roll_schedule_qbar_psf"):
            if np.any(np.diff(getattr(self, name)) < 0.0):
                raise FcsParameterError(f"{name} must be non-decreasing")
        if self.roll_gradient_force_lb[0] < 0.0 or self.roll_gradient_rate_deg_s[0] != 0.0:
            raise FcsParameterError(
                "roll_gradient_force_lb must start at the breakout (>= 0) with rate 0"
            )
        for name in (
            "roll_rate_command_max_deg_s",
            "da_command_max_deg",
            "dd_command_max_deg",
            "dr_command_max_deg",
            "dh_command_max_deg",
            "dr_pilot_max_deg",
            "nozzle_radial_max_deg",
            "pitch_integrator_limit_deg",
        ):
            if getattr(self, name) < 0.0:
                raise FcsParameterError(f"{name} must be >= 0")

    # ------------------------------------------------------------------ variants
    def with_opened_limits(
        self,
        alpha_limit_deg: float = 90.0,
        g_command_max: float | None = None,
        roll_rate_command_max_deg_s: float | None = None,
        spin_prevention: bool = False,
        rudder_fade: bool = False,
    ) -> F16FcsParameters:
        """A VISTA/MATV-like variant with the high-alpha protections opened.

        This is *not* the VISTA or MATV control law (not public in detail); it moves the
        TP-1538 limits out of the way so post-stall flight can be commanded: the alpha limiter
        breakpoints and the alpha-feedback saturation go to ``alpha_limit_deg``, the spin-prevention
        mode and the pilot-rudder fade can be kept or removed, and the g and roll-rate command
        limits can be changed.
        """
        changes: dict[str, float] = {
            "alpha_feedback_max_deg": alpha_limit_deg,
            "limiter_alpha1_deg": alpha_limit_deg,
            "limiter_alpha2_deg": alpha_limit_deg,
        }
        if g_command_max is not None:
            changes["g_command_max"] = g_command_max
        if roll_rate_command_max_deg_s is not None:
            changes["roll_rate_command_max_deg_s"] = roll_rate_command_max_deg_s
        if not spin_prevention:
            changes["spin_alpha_deg"] = 1.0e6
        if not rudder_fade:
            changes["rudder_fade_alpha0_deg"] = 1.0e6
            changes["rudder_fade_alpha1_deg"] = 1.0e6 + 1.0
        return replace(self, **changes)

    # ------------------------------------------------------------------ packing
    def to_vector(self, dt: float) -> NDArray[np.float64]:
        """Pack into the kernels' parameter vector (``layout.P_*``) for sample time ``dt`` (s).

        The Tustin coefficients of every filter are computed here for ``dt``; if the vector's
        continuous filter entries or ``dt`` are edited afterwards, call
        :func:`highalpha.fcs.f16_control_laws.refresh_coefficients`.
        """
        if not (math.isfinite(dt) and dt > 0.0):
            raise FcsParameterError(f"dt must be a positive number of seconds, got {dt}")
        v = np.zeros(fcs_layout.N_PARAMETERS)
        v[fcs_layout.P_DT] = dt
        v[fcs_layout.P_FCS_ON] = float(self.fcs_on)
        v[fcs_layout.P_PITCH_ON] = float(self.pitch_on)
        v[fcs_layout.P_ROLL_ON] = float(self.roll_on)
        v[fcs_layout.P_YAW_ON] = float(self.yaw_on)
        v[fcs_layout.P_LEF_ON] = float(self.lef_on)
        v[fcs_layout.P_STICK_BREAKOUT_LB] = self.stick_breakout_lb
        v[fcs_layout.P_STICK_KNEE_LB] = self.stick_knee_lb
        v[fcs_layout.P_STICK_PULL_SLOPE1] = self.stick_pull_slope1_g_per_lb
        v[fcs_layout.P_STICK_PULL_SLOPE2] = self.stick_pull_slope2_g_per_lb
        v[fcs_layout.P_STICK_PUSH_SLOPE1] = self.stick_push_slope1_g_per_lb
        v[fcs_layout.P_STICK_PUSH_SLOPE2] = self.stick_push_slope2_g_per_lb
        v[fcs_layout.P_G_CMD_MIN] = self.g_command_min
        v[fcs_layout.P_G_CMD_MAX] = self.g_command_max
        v[fcs_layout.P_ALPHA_FEEDBACK_MIN] = self.alpha_feedback_min_deg
        v[fcs_layout.P_ALPHA_FEEDBACK_MAX] = self.alpha_feedback_max_deg
        v[fcs_layout.P_LIMITER_ALPHA1] = self.limiter_alpha1_deg
        v[fcs_layout.P_LIMITER_SLOPE1] = self.limiter_slope1_g_per_deg
        v[fcs_layout.P_LIMITER_ALPHA2] = self.limiter_alpha2_deg
        v[fcs_layout.P_LIMITER_SLOPE2] = self.limiter_slope2_g_per_deg
        v[fcs_layout.P_LIMITER_Q_LEAD] = self.limiter_q_lead_deg_per_deg_s
        v[fcs_layout.P_Q_FEEDBACK] = self.q_feedback_g_per_deg_s
        v[fcs_layout.P_PITCH_KP] = self.pitch_kp_deg_per_g
        v[fcs_layout.P_PITCH_KI] = self.pitch_ki_per_s
        v[fcs_layout.P_PITCH_INTEGRATOR_LIMIT] = self.pitch_integrator_limit_deg
        v[fcs_layout.P_ALPHA_FEEDBACK] = self.alpha_feedback_deg_per_deg
        n = fcs_layout.PITCH_SCHEDULE_POINTS
        v[fcs_layout.P_PITCH_SCHEDULE_Q0 : fcs_layout.P_PITCH_SCHEDULE_Q0 + n] = (
            self.pitch_schedule_qbar_psf
        )
        v[fcs_layout.P_PITCH_SCHEDULE_K0 : fcs_layout.P_PITCH_SCHEDULE_K0 + n] = (
            self.pitch_schedule_gain
        )
        v[fcs_layout.P_DH_CMD_MAX] = self.dh_command_max_deg
        n = fcs_layout.ROLL_GRADIENT_POINTS
        v[fcs_layout.P_ROLL_FORCE0_LB : fcs_layout.P_ROLL_FORCE0_LB + n] = (
            self.roll_gradient_force_lb
        )
        v[fcs_layout.P_ROLL_RATE0 : fcs_layout.P_ROLL_RATE0 + n] = self.roll_gradient_rate_deg_s
        v[fcs_layout.P_ROLL_RATE_CMD_MAX] = self.roll_rate_command_max_deg_s
        n = fcs_layout.ROLL_SCHEDULE_POINTS
        v[fcs_layout.P_ROLL_SCHEDULE_Q0 : fcs_layout.P_ROLL_SCHEDULE_Q0 + n] = (
            self.roll_schedule_qbar_psf
        )
        v[fcs_layout.P_ROLL_SCHEDULE_K0 : fcs_layout.P_ROLL_SCHEDULE_K0 + n] = (
            self.roll_schedule_gain
        )
        v[fcs_layout.P_DA_CMD_MAX] = self.da_command_max_deg
        v[fcs_layout.P_DD_PER_DA] = self.dd_per_da
        v[fcs_layout.P_DD_CMD_MAX] = self.dd_command_max_deg
        v[fcs_layout.P_SPIN_ALPHA] = self.spin_alpha_deg
        v[fcs_layout.P_SPIN_ROLL_GAIN] = self.spin_roll_gain_deg_per_deg_s
        v[fcs_layout.P_SPIN_RUDDER_GAIN] = self.spin_rudder_gain_deg_per_deg_s
        v[fcs_layout.P_PEDAL_BREAKOUT_LB] = self.pedal_breakout_lb
        v[fcs_layout.P_PEDAL_GRADIENT] = self.pedal_gradient_deg_per_lb
        v[fcs_layout.P_DR_PILOT_MAX] = self.dr_pilot_max_deg
        v[fcs_layout.P_RUDDER_FADE_ALPHA0] = self.rudder_fade_alpha0_deg
        v[fcs_layout.P_RUDDER_FADE_ALPHA1] = self.rudder_fade_alpha1_deg
        v[fcs_layout.P_YAW_SAS_GAIN] = self.yaw_sas_gain
        v[fcs_layout.P_AY_GAIN] = self.ay_gain_deg_s_per_g
        v[fcs_layout.P_ARI_SLOPE] = self.ari_slope_per_deg
        v[fcs_layout.P_ARI_MAX] = self.ari_max
        v[fcs_layout.P_DR_CMD_MAX] = self.dr_command_max_deg
        v[fcs_layout.P_LEF_ALPHA_GAIN] = self.lef_alpha_gain
        v[fcs_layout.P_LEF_QBAR_PS_GAIN] = self.lef_qbar_ps_gain_deg
        v[fcs_layout.P_LEF_BIAS] = self.lef_bias_deg
        v[fcs_layout.P_LEF_CMD_MIN] = self.lef_command_min_deg
        v[fcs_layout.P_LEF_CMD_MAX] = self.lef_command_max_deg
        v[fcs_layout.P_TV_PITCH_PER_DH] = self.tv_pitch_per_dh
        v[fcs_layout.P_TV_YAW_PER_DR] = self.tv_yaw_per_dr
        v[fcs_layout.P_NOZZLE_RADIAL_MAX] = self.nozzle_radial_max_deg
        for index, name in enumerate(fcs_layout.FILTER_NAMES):
            spec = self.filters[name]
            (n2, n1, n0), (d2, d1, d0) = spec.padded()
            base = fcs_layout.P_FILTER_BASE + index * fcs_layout.FILTER_PARAMETER_STRIDE
            v[base + fcs_layout.FP_N2] = n2
            v[base + fcs_layout.FP_N1] = n1
            v[base + fcs_layout.FP_N0] = n0
            v[base + fcs_layout.FP_D2] = d2
            v[base + fcs_layout.FP_D1] = d1
            v[base + fcs_layout.FP_D0] = d0
            v[base + fcs_layout.FP_PREWARP] = spec.prewarp_rad_s
        for index, name in enumerate(fcs_layout.ACTUATOR_NAMES):
            act = self.actuators[name]
            base = fcs_layout.P_ACTUATOR_BASE + index * fcs_layout.ACTUATOR_PARAMETER_STRIDE
            v[base + fcs_layout.AP_TAU] = act.tau_s
            v[base + fcs_layout.AP_RATE] = act.rate_deg_s
            v[base + fcs_layout.AP_MIN] = act.min_deg
            v[base + fcs_layout.AP_MAX] = act.max_deg

        refresh_coefficients(v)
        return v


def _parameters_from(values: dict[str, object]) -> F16FcsParameters:
    """:class:`F16FcsParameters` from its fields (unpickling)."""
    return F16FcsParameters(**values)
