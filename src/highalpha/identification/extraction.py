"""Aerodynamic coefficients from flight-test time histories, one per time slice.

Equations (body axes x forward, y right, z down; rates in rad/s; Morelli &
Klein, "Aircraft System Identification", ch. 3; NASA SIDPAC):

1. **Rates and their derivatives**: local polynomials (Savitzky-Golay) over a centred window,
   :mod:`highalpha.identification.differentiation`; by default the fitted values of p, q, r are used
   too, and the window and degree follow the declared rate noise (the SIDPAC 5-point, degree-2
   derivative; degree 4 for a record that declares its rates noise-free). A drop-out or a time
   gap invalidates only the slices whose window contains it.
2. **Accelerometer to the c.g.** (``(x, y, z)`` = accelerometer minus c.g., ft)::

       ax_cg = ax + (q^2 + r^2) x - (p q - rdot) y - (p r + qdot) z
       ay_cg = ay - (p q + rdot) x + (p^2 + r^2) y - (q r - pdot) z
       az_cg = az - (p r - qdot) x - (q r + pdot) y + (p^2 + q^2) z

   (the rigid-body ``a_s = a_cg + omegadot x r + omega x (omega x r)`` solved for ``a_cg``).
3. **Vanes and airspeed probe to the c.g.**: first the sensor lags the record declares (a
   first-order sensor of time constant ``tau`` reads ``y`` with ``tau y' = x - y``) are removed
   from the air data, ``x = y + tau y'`` with the local-polynomial value and slope of the same
   window, and derived air data (qbar and Mach from V and altitude) derived again; then the exact
   inversion of the sensor kinematics, :mod:`highalpha.flight.airdata` (not the small-alpha
   linearisation, which is off by ``1/cos(alpha)``); with an airspeed probe position, qbar and
   Mach scale with ``V_cg / V_probe``. (A pitot-static lag of 0.05 s at a speed change of
   10 ft/s^2 is 0.5 ft/s, 0.5 % of qbar at 200 ft/s: more than the noise, and one-signed.)
4. **Thrust** (recorded, or the engine model from power or throttle at the recorded altitude and
   Mach) and **thrust vectoring**; or, when the record has them, the **recorded propulsive force
   and moment** about the c.g. (``thrust_fx, thrust_fy, thrust_fz, thrust_l, thrust_m,
   thrust_n``, body axes: a propeller's torque, p-factor and gyroscopic moments included),
   subtracted as they are instead of the thrust-line model below. The thrust line follows the
   convention of
   :func:`highalpha.aircraft.thrust_forces_moments_array` (computed in the compiled loop; a test
   holds the two equal)::

       F_T = T (cos dy cos dp, sin dy, -cos dy sin dp) - (ram drag, 0, 0)
       M_T = (r_nozzle - r_cg) x F_T

   ``dp`` (``nozzle_pitch``) positive = jet deflected down = nose-down moment with the nozzle aft;
   ``dy`` (``nozzle_yaw``) positive = jet to the left = side force to the right, nose-left moment
   (the TP-1538 senses of dh and dr; see :mod:`highalpha.aircraft.thrust_vectoring`).
5. **Forces and moments** (``m = W / g0``; engine angular momentum ``he`` along +x; inertia tensor
   ``[[Ixx, 0, -Ixz], [0, Iyy, 0], [-Ixz, 0, Izz]]``, i.e. ``J omegadot + omega x (J omega + h)
   = M_aero + M_T``)::

       CX = (m ax_cg - FTx) / (qbar S)     CY = (m ay_cg - FTy) / (qbar S)
       CZ = (m az_cg - FTz) / (qbar S)
       Cl = [Ixx pdot - Ixz (rdot + p q) + (Izz - Iyy) q r - LT] / (qbar S b)
       Cm = [Iyy qdot + (Ixx - Izz) p r + Ixz (p^2 - r^2) + he r - MT] / (qbar S cbar)
       Cn = [Izz rdot - Ixz (pdot - q r) + (Iyy - Ixx) p q - he q - NT] / (qbar S b)

   The moments are about the **flight c.g.** (the F-16 model's moments are too, after its
   ``cg_transfer`` components), with ``qbar`` recorded or derived.

The state of each slice (an :class:`~highalpha.state.AeroState`) holds the c.g. flow angles and
airspeed, the rates used (smoothed; the recorded ones where no centred window exists, so that the
ends of a record still have states), surfaces, thrust, c.g. and qbar, and, as its ``extra``
channels, the record's pass-through channels (an aircraft's own surfaces and recorded model
inputs, in their recorded units) for the model.

Uncertainty: first-order propagation of white sensor noise (1-sigma figures from the channel map,
the record, or the ``noise`` argument) through these formulas, per slice and coefficient. Sources:
accelerometer (ax, ay, az), gyros (p, q, r: through the smoothed value with the smoother's noise
gain and through the derivative with the differentiator's gain, uncorrelated for centred windows),
qbar (recorded, or propagated from V / Mach / altitude when derived; a removed lag scales the
noise of its channel by ``sqrt(g0^2 + (tau g1)^2)``, the value and slope gains of the window) and
thrust (a recorded channel's noise, or a figure given for the engine model). The inputs' noises
are independent, so the variances add. Biases (mass properties, sensor positions, engine model
error) are not noise and are not in the estimate. Flow angles carry the vane noise.

The result is an :class:`~highalpha.identification.result.Extraction` (a time history). The parts
live beside this module: the thrust (:mod:`~highalpha.identification.thrust`), noise figures and
sensor lags (:mod:`~highalpha.identification.noise`) and the compiled per-slice loop
(:mod:`~highalpha.identification.kernel`). Whole arrays go through numpy (differentiation, thrust
vectoring) and two compiled loops (the air-data inversion, the coefficients with their
uncertainty); there is no per-slice Python.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike

from highalpha.aircraft import PROPULSION_CHANNELS, AircraftData, F16Engine
from highalpha.flight.airdata import flow_at_cg
from highalpha.flight.plausibility import implausible
from highalpha.flight.record import FlightRecord
from highalpha.identification.differentiation import (
    FLAG_DROPOUT,
    Smoothing,
    differentiate,
    smoothing_for_noise,
)
from highalpha.identification.kernel import coefficients_kernel
from highalpha.identification.noise import lag_compensated, noise_figures
from highalpha.identification.result import (
    COEFFICIENTS,
    FLAG_AIRDATA,
    FLAG_IMPLAUSIBLE,
    FLAG_INVALIDATING,
    FLAG_LOW_QBAR,
    FLAG_NO_THRUST,
    FLAG_OUT_OF_RANGE,
    Extraction,
    ExtractionError,
)
from highalpha.identification.thrust import thrust_per_slice
from highalpha.state import AeroState

__all__ = ["extract_coefficients"]

#: The recorded propulsive force (lbf) and moment about the c.g. (ft lbf), body axes.
PROPULSION = tuple(name for name, _ in PROPULSION_CHANNELS)
# Channels an extraction reads at its own slice (a NaN there invalidates that slice only).
_POINT_INPUTS = (
    "alpha_vane",
    "beta_vane",
    "V",
    "qbar",
    "ax",
    "ay",
    "az",
    "dh",
    "da",
    "dr",
    "dlef",
    "dsb",
    "nozzle_pitch",
    "nozzle_yaw",
    "weight",
    "xcg",
    "ycg",
    "zcg",
    "Ixx",
    "Iyy",
    "Izz",
    "Ixz",
    "ram_drag",
    "engine_momentum",
    *PROPULSION,
)


def _recorded_propulsion(record: FlightRecord) -> bool:
    """True when the record has the six propulsion channels (an error when it has only some)."""
    present = [name for name in PROPULSION if record.has(name)]
    if present and len(present) < len(PROPULSION):
        missing = ", ".join(name for name in PROPULSION if name not in present)
        raise ExtractionError(
            f"record {record.label}: has {', '.join(present)} but not {missing}: the recorded "
            "propulsion needs all six force and moment channels"
        )
    return bool(present)


def _dilate(mask: np.ndarray, half: int) -> np.ndarray:
    """``mask`` widened by ``half`` samples on each side."""
    if not mask.any() or half <= 0:
        return mask.copy()
    counts = np.convolve(mask.astype(np.int64), np.ones(2 * half + 1, np.int64), mode="same")
    return counts > 0


def _smoothing(
    smoothing: Smoothing | int | Mapping[str, int | bool | float] | None,
    figures: Mapping[str, float | ArrayLike],
) -> tuple[Smoothing, str]:
    """The differentiator and how it was chosen (None: from the declared rate noise)."""
    if smoothing is None:
        smoothing, reason = smoothing_for_noise([figures.get(name) for name in ("p", "q", "r")])
        return smoothing, f"from the noise figures ({reason})"
    if isinstance(smoothing, Smoothing):
        return smoothing, "given"
    if isinstance(smoothing, int) and not isinstance(smoothing, bool):
        return Smoothing(window=smoothing), "given"
    if isinstance(smoothing, Mapping):
        return Smoothing(**smoothing), "given"
    raise ExtractionError(
        f"smoothing must be a Smoothing, a window length or a mapping: {smoothing!r}"
    )


def extract_coefficients(
    record: FlightRecord,
    aircraft: AircraftData | str | os.PathLike[str] | None = None,
    engine: F16Engine | None = None,
    smoothing: Smoothing | int | Mapping[str, int | bool | float] | None = None,
    noise: Mapping[str, float | str | ArrayLike] | None = None,
    min_qbar: float = 1.0,
) -> Extraction:
    """Six body-axis coefficients per time slice of a flight record (see the module docstring).

    Parameters
    ----------
    record
        The flight record.
    aircraft
        :class:`~highalpha.aircraft.AircraftData` or its name/path; the record's aircraft
        (``record.info.aircraft``) when omitted. Gives S, b, cbar, the moment reference point,
        the nozzle position and (unless recorded) the engine angular momentum.
    engine
        Engine model (:class:`~highalpha.aircraft.F16Engine`) used when thrust is not recorded;
        the aircraft's when omitted.
    smoothing
        :class:`~highalpha.identification.differentiation.Smoothing`, a window length, or a mapping
        of its fields. Default: chosen from the rates' noise figures
        (:func:`~highalpha.identification.differentiation.smoothing_for_noise`): window 5, degree 2
        (the SIDPAC derivative), smoothed rates; window 5, degree 4 when the record declares its
        rates noise-free.
    noise
        1-sigma figures replacing the record's, by quantity (``ax, ay, az, p, q, r, qbar, thrust,
        alpha_vane, beta_vane``): floats in project units or strings with a unit
        (``"0.05 deg/s"``).
    min_qbar
        Slices with a lower dynamic pressure (lbf/ft^2) are flagged invalid.

    Returns
    -------
    Extraction
    """

    if not isinstance(record, FlightRecord):
        raise ExtractionError(f"expected a FlightRecord, got {type(record).__name__}")
    aircraft = record.aircraft_data(aircraft)
    geometry = aircraft.geometry
    S = geometry.wing_area
    b = geometry.span
    cbar = geometry.mean_aerodynamic_chord
    n = len(record)
    time = record.time
    figures = noise_figures(record, noise)
    smoothing, smoothing_choice = _smoothing(smoothing, figures)

    # 1. rates: smoothed values and derivatives.
    raw_rates = np.vstack([record.get("p"), record.get("q"), record.get("r")])
    fit = differentiate(raw_rates, time, smoothing, record.report.nominal_interval)
    rates = fit.value if smoothing.smooth_rates else raw_rates
    p, q, r = rates
    # The states (and the vane corrections) use the recorded rates where no centred fit exists
    # (record ends, drop-out windows), so that every slice with data has a state; those slices
    # are flagged and their coefficients are NaN.
    state_rates = np.where(np.isfinite(rates), rates, raw_rates)
    p_dot, q_dot, r_dot = fit.derivative
    rate_gain = fit.value_gain if smoothing.smooth_rates else 1.0

    # Air data with the declared sensor lags removed; their noise figures follow (unless given).
    air, air_sigma, lag_flags, lag_notes = lag_compensated(record, smoothing, fit.interval)
    for name in ("alpha_vane", "beta_vane", "qbar"):
        if name in lag_notes and name not in (noise or {}) and air_sigma.get(name) is not None:
            figures[name] = air_sigma[name]

    # 2. mass properties and positions, compact: (n,) for channels, (1,) for constants.
    weight, ixx, iyy, izz, ixz, xcg, ycg, zcg = (
        record.compact(name) for name in ("weight", "Ixx", "Iyy", "Izz", "Ixz", "xcg", "ycg", "zcg")
    )
    propulsion_recorded = _recorded_propulsion(record)
    if record.has("engine_momentum"):
        he = record.compact("engine_momentum")
        he_source = "recorded"
    elif propulsion_recorded:
        he = np.zeros(1)
        he_source = "0 (gyroscopic moments are in the recorded propulsive moments)"
    elif engine is None and aircraft.engine is None:
        raise ExtractionError(
            f"record {record.label}: aircraft {aircraft.name} has no engine data; record "
            "engine_momentum or the propulsive force and moment (thrust_fx ... thrust_n)"
        )
    else:
        he_value = (
            engine.angular_momentum if engine is not None else aircraft.engine.angular_momentum
        )
        he = np.array([float(he_value)])
        he_source = f"{he_value:g} slug ft^2/s ({'engine' if engine is not None else 'aircraft'})"

    # 3. thrust and vectoring (the thrust line is not used when the propulsion is recorded).
    if propulsion_recorded:
        thrust = record.get("thrust") if record.has("thrust") else record.get("thrust_fx")
        thrust_sigma = np.zeros(n)
        flags = np.zeros(n, dtype=np.int64)
        thrust_source = "recorded propulsive force and moment (thrust_fx ... thrust_n)"
        nozzle_position = np.zeros(3)
    else:
        if aircraft.nozzle is None:
            raise ExtractionError(
                f"record {record.label}: aircraft {aircraft.name} has no thrust line (nozzle "
                "position); record the propulsive force and moment (thrust_fx ... thrust_n)"
            )
        thrust, thrust_sigma, flags, thrust_source = thrust_per_slice(
            record, engine, aircraft, figures
        )
        nozzle_position = aircraft.nozzle.position_ft
    # Unit thrust direction u = (cos dy cos dp, sin dy, -cos dy sin dp): once when the nozzle
    # angles are constants, per slice when they are channels.
    dp = np.radians(record.compact("nozzle_pitch"))
    dy = np.radians(record.compact("nozzle_yaw"))
    dp, dy = np.broadcast_arrays(dp, dy)
    direction = np.ascontiguousarray(
        np.stack([np.cos(dy) * np.cos(dp), np.sin(dy), -np.cos(dy) * np.sin(dp)], axis=1)
    )

    # 4. air data at the c.g. (with the rates the equations use).
    V_cg, alpha, beta, iterations = flow_at_cg(
        air["alpha_vane"],
        air["beta_vane"],
        air["V"],
        *state_rates,
        record.lever_arm("alpha_vane", geometry),
        record.lever_arm("beta_vane", geometry),
        record.lever_arm("airspeed_probe", geometry),
        record.sensors.beta_vane_kind,
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        speed_ratio = V_cg / air["V"]
    qbar = air["qbar"] * speed_ratio**2
    mach = air["mach"] * speed_ratio if "mach" in air else np.full(n, np.nan)

    # 5. coefficients and their uncertainty (compiled loop over the slices).
    def sigma(name: str, gain: float = 1.0) -> np.ndarray:
        return np.atleast_1d(np.asarray(figures.get(name, 0.0), dtype=float)) * gain

    results = np.empty((12, n))
    acceleration_cg = np.empty((3, n))
    thrust_terms = np.empty((6, n))
    coefficients_kernel(
        p, q, r, np.ascontiguousarray(p_dot), np.ascontiguousarray(q_dot),
        np.ascontiguousarray(r_dot), record.get("ax"), record.get("ay"), record.get("az"),
        weight, ixx, iyy, izz, ixz, he, xcg, ycg, zcg,
        record.sensors.position("accelerometer"), record.sensors.reference == "cg",
        float(geometry.moment_reference_xcg), S, b, cbar,
        np.zeros(n) if propulsion_recorded else np.ascontiguousarray(thrust, dtype=float),
        record.compact("ram_drag"), direction, nozzle_position, qbar,
        sigma("ax"), sigma("ay"), sigma("az"),
        sigma("p", rate_gain), sigma("q", rate_gain), sigma("r", rate_gain),
        sigma("p", fit.derivative_gain), sigma("q", fit.derivative_gain),
        sigma("r", fit.derivative_gain),
        sigma("qbar") * speed_ratio**2 if sigma("qbar").any() else sigma("qbar"),
        np.ascontiguousarray(thrust_sigma, dtype=float),
        results, acceleration_cg, thrust_terms,
    )  # fmt: skip
    if propulsion_recorded:
        # C -= F_P / (qbar S) (moments also / b or cbar); the channels' noise adds in quadrature.
        for k, name in enumerate(PROPULSION):
            scale = qbar * S * (1.0 if k < 3 else cbar if k == 4 else b)
            values = record.get(name)
            thrust_terms[k] = values
            results[k] -= values / scale
            spread = np.asarray(figures.get(name, record.sigma(name)), dtype=float) / scale
            results[6 + k] = np.hypot(results[6 + k], spread)
    coefficients = {c: results[k] for k, c in enumerate(COEFFICIENTS)}
    sigmas = {c: results[6 + k] for k, c in enumerate(COEFFICIENTS)}
    terms = {name: acceleration_cg[k] for k, name in enumerate(("ax_cg", "ay_cg", "az_cg"))}

    # 6. validity.
    flags |= fit.flags | lag_flags
    point_valid = record.channel_valid(*(c for c in _POINT_INPUTS if c in record.channels))
    point_valid &= np.isfinite(thrust) | ((flags & FLAG_NO_THRUST) != 0)
    flags[~point_valid] |= FLAG_DROPOUT
    with np.errstate(invalid="ignore"):
        flags[~(qbar >= min_qbar) & point_valid] |= FLAG_LOW_QBAR
    flags[(iterations < 0)] |= FLAG_AIRDATA
    out_of_range = np.zeros(n, bool)
    for name in (*_POINT_INPUTS, "p", "q", "r"):
        if name in record.in_range:
            out_of_range |= ~record.in_range[name]
    flags[out_of_range] |= FLAG_OUT_OF_RANGE
    # Sensor faults: an implausible sample invalidates every slice whose window holds it (the
    # rates' fit and the lag compensation spread a sample over the window).
    plausibility = implausible(
        {
            **record.constants,
            **{name: record.channels[name] for name in record.recorded if name in record.channels},
        },
        time,
        {name: record.noise.get(name) for name in record.recorded},
    )
    touched = _dilate(plausibility.mask, smoothing.window // 2)
    flags[touched] |= FLAG_IMPLAUSIBLE
    finite = np.all([np.isfinite(coefficients[c]) for c in COEFFICIENTS], axis=0)
    valid = ((flags & FLAG_INVALIDATING) == 0) & finite
    for c in COEFFICIENTS:
        coefficients[c][~valid] = np.nan
        sigmas[c][~valid] = np.nan

    sigma_alpha = np.broadcast_to(np.asarray(figures.get("alpha_vane", 0.0), float), (n,)).copy()
    sigma_beta = np.broadcast_to(np.asarray(figures.get("beta_vane", 0.0), float), (n,)).copy()
    state = AeroState(
        alpha=alpha,
        beta=beta,
        V=V_cg,
        p=state_rates[0],
        q=state_rates[1],
        r=state_rates[2],
        dh=record.get("dh"),
        da=record.get("da"),
        dr=record.get("dr"),
        dlef=record.get("dlef"),
        dsb=record.get("dsb"),
        nozzle_pitch=record.get("nozzle_pitch"),
        nozzle_yaw=record.get("nozzle_yaw"),
        thrust=thrust,
        xcg=record.get("xcg"),
        qbar=qbar,
        mach=mach,
        time=time,
        valid=valid,
        extra={name: record.get(name) for name in record.passthrough},
        extra_units=record.passthrough,
    )
    terms |= {"pdot": p_dot, "qdot": q_dot, "rdot": r_dot}
    terms |= {"ycg": record.get("ycg"), "zcg": record.get("zcg")}
    terms |= {
        name: thrust_terms[i] for i, name in enumerate(("FTx", "FTy", "FTz", "LT", "MT", "NT"))
    }
    settings = {
        "record": record.label,
        "aircraft": aircraft.name,
        "reference": {
            "S_ft2": S,
            "b_ft": b,
            "cbar_ft": cbar,
            "xcg_ref": geometry.moment_reference_xcg,
        },
        "moments_about": "flight c.g.",
        "smoothing": {
            "chosen": smoothing_choice,
            "window": smoothing.window,
            "polyorder": smoothing.polyorder,
            "smooth_rates": smoothing.smooth_rates,
            "gap_tolerance": smoothing.gap_tolerance,
            "value_noise_gain": fit.value_gain,
            "derivative_noise_gain_per_s": fit.derivative_gain,
            "interval_s": fit.interval,
        },
        "thrust": thrust_source,
        "sensor_lags": lag_notes,
        "engine_momentum": he_source,
        "nozzle_position_ft": None
        if propulsion_recorded
        else [float(v) for v in aircraft.nozzle.position_ft],
        # per-slice figures (propagated to derived channels) by their largest value
        "noise": {name: float(np.max(value)) for name, value in figures.items()},
        "min_qbar_psf": min_qbar,
        "implausible": {
            "samples": plausibility.counts,
            "slices_invalidated": int(np.count_nonzero(touched)),
        },
        "derived": dict(record.derived),
        "defaulted": dict(record.defaulted),
    }
    return Extraction.from_parts(
        time,
        coefficients,
        {**sigmas, "alpha": sigma_alpha, "beta": sigma_beta},
        state,
        valid,
        flags,
        terms,
        settings,
    )
