"""Wings-level trim of a DAVE-ML vehicle with control laws (the NESC F-16).

:func:`trim_daveml` holds the wings level, the sideslip at zero and the ailerons and rudder at
zero (SAS and autopilot off, as the NESC F-16 package's README recommends) and solves the pitch
attitude, ``trimmedPilotControl_throttle`` and ``trimmedPilotControl_long`` for zero
along-track and vertical acceleration relative to the local NED axes and zero pitch
acceleration, with the body at rest relative to those axes. It returns the one
:class:`highalpha.sim.TrimResult`, with ``pilot`` (the two trimmed pilot controls) and
``veas_kt`` set; :func:`highalpha.sim.simulate` starts a run from it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy import optimize

from highalpha.dynamics.earth import EarthModel, dcm_ned_from_ecef
from highalpha.dynamics.rotations import dcm_body_from_ned
from highalpha.sim import daveml_step as step
from highalpha.sim.daveml_run import DaveMLInputs, daveml_initial_state, run_parameters
from highalpha.sim.daveml_vehicle import DaveMLVehicle
from highalpha.sim.trim_result import TrimError, TrimResult
from highalpha.units import KT_PER_FT_S

__all__ = ["trim_daveml"]

#: Start near the NESC F-16's published trim: pitch (rad), throttle and stick fractions.
_START = (np.radians(2.65), 0.14, 0.13)


def trim_daveml(
    vehicle: DaveMLVehicle,
    earth: EarthModel,
    *,
    latitude_deg: float,
    longitude_deg: float,
    altitude_ft: float,
    velocity_ned_ft_s: tuple[float, float, float],
    roll_deg: float = 0.0,
    heading_deg: float = 0.0,
    inputs: DaveMLInputs | None = None,
) -> TrimResult:
    """Trim ``vehicle`` at a geodetic position and NED velocity (module docstring).

    ``inputs`` gives the commands and wind the laws see at trim (switches off whatever they say).

    Raises
    ------
    TrimError
        Without control laws, or when the solver does not converge.
    """
    if not vehicle.has_control:
        raise TrimError(f"vehicle {vehicle.name!r} has no control laws to trim")
    inputs = inputs or DaveMLInputs()
    vp = run_parameters(vehicle, inputs)
    vp[step.VP_SAS] = vp[step.VP_AP] = 0.0
    velocity = np.asarray(velocity_ned_ft_s, dtype=float)
    track = velocity[:2] / np.hypot(*velocity[:2])
    c_ne = dcm_ned_from_ecef(np.radians(latitude_deg), np.radians(longitude_deg))

    def state_at(pitch_rad: float) -> NDArray[np.float64]:
        return daveml_initial_state(
            earth,
            latitude_deg,
            longitude_deg,
            altitude_ft,
            velocity_ned_ft_s,
            (roll_deg, np.degrees(pitch_rad), heading_deg),
        )

    def residual(unknowns: NDArray[np.float64]) -> tuple[NDArray, NDArray, NDArray]:
        pitch, throttle, stick = unknowns
        vp[step.VP_THROTTLE_TRIM], vp[step.VP_LONG_TRIM] = throttle, stick
        state = state_at(pitch)
        derivative, aux = step.derivative_at(0.0, state, vehicle.kernel_args(vp, earth.params))
        c_be = dcm_body_from_ned(np.ascontiguousarray(state[6:10]))
        # Body at rest relative to NED: d(v_ned)/dt = C_nb d(v_body)/dt.
        acceleration = (c_ne @ c_be.T) @ derivative[3:6]
        along = acceleration[0] * track[0] + acceleration[1] * track[1]
        return np.array([along, acceleration[2], derivative[11]]), aux, state

    # Scaled unknowns (pitch in rad, fractions); the pitch acceleration weighted to match.
    solution = optimize.root(
        lambda z: residual(z)[0] * np.array([1.0, 1.0, 100.0]),
        np.array(_START),
        method="hybr",
        options={"xtol": 1e-14},
    )
    left, aux, state = residual(solution.x)
    if not solution.success and np.max(np.abs(left)) > 1e-8:
        raise TrimError(f"{vehicle.name}: trim failed ({solution.message})")
    pitch, throttle, stick = solution.x
    record = {name: float(aux[i] * scale) for i, (name, _, scale) in enumerate(step.AUX_CHANNELS)}
    ground = math.hypot(aux[step.AX_VN], aux[step.AX_VE])
    return TrimResult(
        kind="level",
        altitude_ft=float(altitude_ft),
        airspeed_ft_s=float(aux[step.AX_AIRSPEED]),
        gamma_deg=float(np.degrees(math.atan2(-aux[step.AX_VD], ground))),
        turn_rate_deg_s=0.0,
        heading_deg=float(heading_deg),
        alpha_deg=float(np.degrees(aux[step.AX_ALPHA])),
        beta_deg=float(np.degrees(aux[step.AX_BETA])),
        phi_deg=float(roll_deg),
        theta_deg=float(np.degrees(pitch)),
        rates_rad_s=(float(state[10]), float(state[11]), float(state[12])),
        surfaces={
            "elevator": float(aux[step.AX_EL]),
            "aileron": float(aux[step.AX_AIL]),
            "rudder": float(aux[step.AX_RDR]),
        },
        throttle=float(throttle),
        power_percent=float(aux[step.AX_PWR]),
        thrust_lbf=float(aux[step.AX_THRUST_X]),
        mach=float(aux[step.AX_MACH]),
        qbar_psf=float(aux[step.AX_QBAR]),
        vtas_kt=float(aux[step.AX_AIRSPEED] * KT_PER_FT_S),
        vcas_kt=math.nan,
        nz_g=math.nan,
        ny_g=math.nan,
        residuals={
            "along_track_ft_s2": float(left[0]),
            "down_ft_s2": float(left[1]),
            "qdot": float(left[2]),
        },
        state=state,
        record=record,
        vehicle=vehicle,
        evaluations=int(solution.nfev),
        pilot={"throttle": float(throttle), "long": float(stick)},
        veas_kt=float(aux[step.AX_VEQ_KT]),
    )
