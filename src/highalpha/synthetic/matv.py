"""A MATV-like F-16 FCS: the TP-1538 control laws with the high-alpha limits opened."""

from __future__ import annotations

from dataclasses import replace

from highalpha.fcs import F16FcsParameters
from highalpha.synthetic.errors import PilotError

__all__ = ["matv_fcs"]


def matv_fcs(
    alpha_command_above_deg: float = 20.0,
    full_stick_alpha_deg: float = 75.0,
    thrust_vectoring: bool = True,
    nozzle_per_stabilator: float = 1.0,
    nozzle_per_rudder: float = 0.6,
    aileron_rudder_interconnect: bool = True,
    aileron_limit_deg: float | None = None,
    base: F16FcsParameters | None = None,
) -> F16FcsParameters:
    """MATV-like F-16 FCS: the TP-1538 laws with the high-alpha limits opened and vectoring on.

    Not the MATV control law (not public in detail). Starting from
    :meth:`F16FcsParameters.with_opened_limits` (spin prevention and rudder fade off, alpha
    feedback unsaturated), the alpha limiter is made an *alpha command* above
    ``alpha_command_above_deg``: one slope ``8 g / (full_stick_alpha - alpha_command_above)``, so
    that full aft stick (+8 g) holds ``full_stick_alpha_deg`` in 1-g flight. That is what lets a
    pilot hold alpha where the normal force no longer grows with alpha (35..60 deg), where a pure
    g command has no handle on alpha. With ``thrust_vectoring`` the nozzle follows the stabilator
    and rudder commands (``tv_pitch_per_dh``, ``tv_yaw_per_dr``; deg per deg, 17 deg radial limit),
    the pitch and yaw authority of the post-stall regime. Without
    ``aileron_rudder_interconnect`` the ARI is off (for a pilot who uses the rudder as a roll
    control at high alpha and yaws with the nozzle). ``aileron_limit_deg`` replaces the aileron
    command limit (TP-1538: 21.5 deg); the TP-1538 aileron data stop at 20 deg (the model holds
    the 20-deg value beyond), so a manoeuvre that flies at full aileron uses 20 to stay where the
    data are.
    """
    if not full_stick_alpha_deg > alpha_command_above_deg:
        raise PilotError("full_stick_alpha_deg must be above alpha_command_above_deg")
    if aileron_limit_deg is not None and not 0.0 < aileron_limit_deg <= 21.5:
        raise PilotError(f"aileron_limit_deg must be in (0, 21.5], got {aileron_limit_deg!r}")
    base = base or F16FcsParameters()
    opened = base.with_opened_limits(alpha_limit_deg=90.0, spin_prevention=False, rudder_fade=False)
    slope = opened.g_command_max / (full_stick_alpha_deg - alpha_command_above_deg)
    return replace(
        opened,
        limiter_alpha1_deg=alpha_command_above_deg,
        limiter_alpha2_deg=alpha_command_above_deg,
        limiter_slope1_g_per_deg=slope,
        limiter_slope2_g_per_deg=slope,
        # The forward-path integrator must be able to cancel the alpha feedback (0.5 deg of
        # stabilator per deg alpha) at post-stall alpha: its TP-1538 limit of 25 deg would stop
        # the alpha command near 60 deg.
        pitch_integrator_limit_deg=max(opened.pitch_integrator_limit_deg, 60.0),
        tv_pitch_per_dh=nozzle_per_stabilator if thrust_vectoring else 0.0,
        tv_yaw_per_dr=nozzle_per_rudder if thrust_vectoring else 0.0,
        ari_max=opened.ari_max if aileron_rudder_interconnect else 0.0,
        da_command_max_deg=(
            opened.da_command_max_deg if aileron_limit_deg is None else float(aileron_limit_deg)
        ),
    )
