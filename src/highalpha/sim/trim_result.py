"""The result of a trim: the trimmed condition, its residuals and the start of a run from it.

:class:`TrimResult` is what :func:`highalpha.sim.trim.trim` returns for every vehicle. Angles are
in deg, rates in rad/s, airspeed in ft/s (``vtas_kt``/``vcas_kt`` in knots); ``residuals`` are the
accelerations the solver left, ``udot, vdot, wdot`` (ft/s^2) and ``pdot, qdot, rdot`` (rad/s^2),
with ``ny`` (g) for a coordinated turn, and ``record`` every channel of the compiled step at trim.

Two kinds of vehicle give two kinds of result:

- the F-16 with its engine and FCS (:mod:`highalpha.sim.trim`): ``surfaces`` are the actuator
  positions (deg, actuator order :data:`highalpha.fcs.layout.ACTUATOR_NAMES`), ``throttle`` and
  ``power_percent`` the engine's. :meth:`TrimResult.initial_condition` starts a run with the
  pilot inputs equal to the trim (throttle, speed brake, nozzles, direct surfaces), the sensors
  as the compiled step defines them and an FCS state that holds them; an FCS that cannot hold the
  condition without a transient raises :class:`TrimError`;
- recorded propulsion (:mod:`highalpha.sim.trim_recorded`): ``surfaces`` are keyed by the aircraft
  file's surface names in their units, ``throttle`` and ``power_percent`` are NaN, ``propulsion``
  holds the six propulsion channel values and ``channels`` the base value of every model channel
  (kernel order); the run starts with those channels held and no FCS state;
- a DAVE-ML vehicle with control laws (:mod:`highalpha.sim.daveml_trim`): ``surfaces`` are the
  control laws' ``elevator``, ``aileron``, ``rudder`` (deg), ``pilot`` the trimmed pilot
  controls (``throttle``, ``long``) the laws are given, ``veas_kt`` the equivalent airspeed,
  ``record`` the DAVE-ML step's auxiliary outputs; ``vcas_kt``, ``nz_g`` and ``ny_g`` are NaN
  (that step does not compute them). :func:`highalpha.sim.simulate` starts from ``state``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from highalpha.fcs import F16ControlSystem, FcsTrimError
from highalpha.fcs import layout as fcs_layout
from highalpha.jsonvalue import JsonValue
from highalpha.sim.daveml_vehicle import DaveMLVehicle
from highalpha.sim.runner import InitialCondition
from highalpha.sim.vehicle import Vehicle

__all__ = ["TrimError", "TrimResult"]

_SURFACE_NAMES = fcs_layout.ACTUATOR_NAMES


class TrimError(ValueError):
    """No trim exists (or the FCS cannot hold it); the message names the limiting control."""


@dataclass(frozen=True)
class TrimResult:
    """A trimmed flight condition, its residual accelerations and how to start from it.

    Angles in deg, rates in rad/s, airspeed in ft/s (``vtas_kt``/``vcas_kt`` in knots).
    ``residuals`` are the accelerations left: ``udot, vdot, wdot`` (ft/s^2), ``pdot, qdot, rdot``
    (rad/s^2), and ``ny`` (g) for a coordinated turn.

    A trim with recorded propulsion (module docstring) has ``surfaces`` keyed by the aircraft
    file's surface names, each in its unit; ``throttle`` and ``power_percent`` are NaN,
    ``thrust_lbf`` is the thrust along the thrust axis, ``propulsion`` the six propulsion channel
    values and ``channels`` the base values of every model channel (kernel order).

    A trim of a DAVE-ML vehicle (module docstring) has ``pilot`` (trimmed pilot controls) and
    ``veas_kt`` set.
    """

    kind: str
    altitude_ft: float
    airspeed_ft_s: float
    gamma_deg: float
    turn_rate_deg_s: float
    heading_deg: float
    alpha_deg: float
    beta_deg: float
    phi_deg: float
    theta_deg: float
    rates_rad_s: tuple[float, float, float]
    surfaces: dict[str, float]
    throttle: float
    power_percent: float
    thrust_lbf: float
    mach: float
    qbar_psf: float
    vtas_kt: float
    vcas_kt: float
    nz_g: float
    ny_g: float
    residuals: dict[str, float]
    state: NDArray[np.float64] = field(repr=False)
    record: dict[str, float] = field(repr=False, compare=False)
    vehicle: Vehicle | DaveMLVehicle = field(repr=False, compare=False)
    evaluations: int = 0
    propulsion: dict[str, float] | None = None
    channels: NDArray[np.float64] | None = field(default=None, repr=False, compare=False)
    pilot: dict[str, float] | None = None
    veas_kt: float = float("nan")

    @property
    def daveml(self) -> bool:
        """Trimmed with a DAVE-ML vehicle's control laws (started by ``simulate`` directly)."""
        return isinstance(self.vehicle, DaveMLVehicle)

    @property
    def declared(self) -> bool:
        """Trimmed with the aircraft file's declared surfaces and recorded propulsion."""
        return self.channels is not None

    @property
    def max_residual(self) -> float:
        """Largest residual magnitude (mixed units; all should be round-off)."""
        return max(abs(v) for v in self.residuals.values())

    def surface_vector(self) -> NDArray[np.float64]:
        """Trim surfaces in actuator order (deg)."""
        return np.array([self.surfaces[name] for name in _SURFACE_NAMES])

    def pilot_vector(self) -> NDArray[np.float64]:
        """Base pilot inputs: throttle, speed brake, nozzle commands and direct surfaces = trim."""
        pilot = np.zeros(fcs_layout.N_PILOT_INPUTS)
        pilot[fcs_layout.I_THROTTLE] = self.throttle
        pilot[fcs_layout.I_SPEED_BRAKE_DEG] = self.surfaces["dsb"]
        pilot[fcs_layout.I_NOZZLE_PITCH_DEG] = self.surfaces["nozzle_pitch"]
        pilot[fcs_layout.I_NOZZLE_YAW_DEG] = self.surfaces["nozzle_yaw"]
        pilot[fcs_layout.I_DH_DIRECT_DEG] = self.surfaces["dh"]
        pilot[fcs_layout.I_DA_DIRECT_DEG] = self.surfaces["da"]
        pilot[fcs_layout.I_DD_DIRECT_DEG] = self.surfaces["dd"]
        pilot[fcs_layout.I_DR_DIRECT_DEG] = self.surfaces["dr"]
        pilot[fcs_layout.I_DLEF_DIRECT_DEG] = self.surfaces["dlef"]
        return pilot

    def sensor_vector(self) -> NDArray[np.float64]:
        """What the FCS sensors read at trim (the compiled step's sensor definitions)."""
        rec = self.record
        sensors = np.zeros(fcs_layout.N_SENSORS)
        sensors[fcs_layout.SN_ALPHA_DEG] = rec["alpha"]
        sensors[fcs_layout.SN_BETA_DEG] = rec["beta"]
        sensors[fcs_layout.SN_P_RAD_S] = rec["p"]
        sensors[fcs_layout.SN_Q_RAD_S] = rec["q"]
        sensors[fcs_layout.SN_R_RAD_S] = rec["r"]
        sensors[fcs_layout.SN_NZ_G] = rec["nz"]
        sensors[fcs_layout.SN_NY_G] = rec["ny"]
        sensors[fcs_layout.SN_QBAR_PSF] = rec["qbar"]
        sensors[fcs_layout.SN_PS_PSF] = rec["ps"]
        sensors[fcs_layout.SN_MACH] = rec["mach"]
        sensors[fcs_layout.SN_VT_FPS] = rec["V"]
        return sensors

    def initial_condition(self, dt: float, vehicle: Vehicle | None = None) -> InitialCondition:
        """Start for a run at sample time ``dt`` (s): states and an FCS state that holds the trim.

        ``vehicle`` (default: the trimmed one) supplies the FCS parameters, so a trim can start a
        run with another FCS configuration (e.g. the FCS off: the surfaces then follow the direct
        inputs, which are the trim surfaces). Raises :class:`TrimError` if that FCS cannot hold
        the condition without a transient (e.g. alpha beyond the limiter's 1-g equilibrium).
        """
        if self.daveml:
            raise TrimError("a DAVE-ML trim starts a run as it is: pass it to simulate()")
        vehicle = vehicle or self.vehicle
        if vehicle.earth.name != self.vehicle.earth.name:
            raise TrimError("trim with the Earth model of the run (the state layouts differ)")
        if self.channels is not None:
            # no FCS state: the surfaces are model channels, held at trim by their base values
            return InitialCondition(
                state=self.state.copy(),
                pilot=np.zeros(fcs_layout.N_PILOT_INPUTS),
                surfaces=np.zeros(fcs_layout.N_ACTUATORS),
                dt=float(dt),
                description=self.describe(),
                channels=self.channels.copy(),
            )
        surfaces = self.surface_vector()
        try:
            fcs_state = F16ControlSystem(vehicle.fcs, dt).initial_state(
                self.sensor_vector(), surfaces, self.pilot_vector(), strict=True
            )
        except FcsTrimError as error:
            raise TrimError(
                f"at alpha {self.alpha_deg:.2f} deg, {self.vcas_kt:.0f} KCAS: {error}"
            ) from None
        return InitialCondition(
            state=self.state.copy(),
            pilot=self.pilot_vector(),
            surfaces=surfaces,
            fcs_state=fcs_state,
            dt=float(dt),
            description=self.describe(),
        )

    def describe(self) -> str:
        """One line: condition and main trim values."""
        what = {
            "level": "wings-level",
            "sideslip": f"steady sideslip beta {self.beta_deg:.1f} deg",
            "turn": f"turn {self.turn_rate_deg_s:.2f} deg/s",
        }[self.kind]
        if self.daveml:
            controls = (
                f"elevator {self.surfaces['elevator']:.4f} deg, throttle {self.throttle:.6f}, "
                f"long stick {self.pilot['long']:.6f}, {self.veas_kt:.4f} KEAS"
            )
        elif self.declared:
            pitch = self.vehicle.aircraft.surface_for_role("pitch")
            assert pitch is not None
            controls = (
                f"{pitch.name} {self.surfaces[pitch.name]:.3f} {pitch.unit}, "
                f"thrust {self.thrust_lbf:.1f} lbf"
            )
        else:
            controls = f"dh {self.surfaces['dh']:.3f} deg, throttle {self.throttle:.4f}"
        # A DAVE-ML trim has no calibrated airspeed (module docstring).
        kcas = "" if self.daveml else f", {self.vcas_kt:.0f} KCAS"
        return (
            f"{what} at {self.altitude_ft:.0f} ft, {self.airspeed_ft_s:.1f} ft/s "
            f"({self.vtas_kt:.0f} KTAS{kcas}, Mach {self.mach:.3f}), "
            f"gamma {self.gamma_deg:.1f} deg: alpha {self.alpha_deg:.3f} deg, {controls}"
        )

    def summary(self) -> dict[str, JsonValue]:
        """JSON-able summary (for history metadata and reports)."""
        if self.declared:
            return self._declared_summary()
        if self.daveml:
            return self._daveml_summary()
        return {
            "kind": self.kind,
            "altitude_ft": self.altitude_ft,
            "airspeed_ft_s": self.airspeed_ft_s,
            "vtas_kt": self.vtas_kt,
            "vcas_kt": self.vcas_kt,
            "mach": self.mach,
            "qbar_psf": self.qbar_psf,
            "gamma_deg": self.gamma_deg,
            "turn_rate_deg_s": self.turn_rate_deg_s,
            "alpha_deg": self.alpha_deg,
            "beta_deg": self.beta_deg,
            "phi_deg": self.phi_deg,
            "theta_deg": self.theta_deg,
            "rates_rad_s": list(self.rates_rad_s),
            "surfaces_deg": dict(self.surfaces),
            "throttle": self.throttle,
            "power_percent": self.power_percent,
            "thrust_lbf": self.thrust_lbf,
            "nz_g": self.nz_g,
            "ny_g": self.ny_g,
            "residuals": dict(self.residuals),
            "xcg": float(self.vehicle.aircraft.mass.xcg),
            "weight_lbf": float(self.vehicle.aircraft.mass.weight),
        }

    def _declared_summary(self) -> dict[str, JsonValue]:
        aircraft = self.vehicle.aircraft
        return {
            "kind": self.kind,
            "aircraft": aircraft.name,
            "altitude_ft": self.altitude_ft,
            "airspeed_ft_s": self.airspeed_ft_s,
            "vtas_kt": self.vtas_kt,
            "vcas_kt": self.vcas_kt,
            "mach": self.mach,
            "qbar_psf": self.qbar_psf,
            "gamma_deg": self.gamma_deg,
            "alpha_deg": self.alpha_deg,
            "beta_deg": self.beta_deg,
            "theta_deg": self.theta_deg,
            "surfaces": dict(self.surfaces),
            "surface_units": {s.name: s.unit for s in aircraft.surfaces},
            "propulsion": dict(self.propulsion or {}),
            "thrust_lbf": self.thrust_lbf,
            "nz_g": self.nz_g,
            "residuals": dict(self.residuals),
            "weight_lbf": float(aircraft.mass.weight),
        }

    def _daveml_summary(self) -> dict[str, JsonValue]:
        return {
            "kind": self.kind,
            "vehicle": self.vehicle.name,
            "altitude_ft": self.altitude_ft,
            "airspeed_ft_s": self.airspeed_ft_s,
            "vtas_kt": self.vtas_kt,
            "veas_kt": self.veas_kt,
            "mach": self.mach,
            "qbar_psf": self.qbar_psf,
            "alpha_deg": self.alpha_deg,
            "theta_deg": self.theta_deg,
            "surfaces_deg": dict(self.surfaces),
            "pilot": dict(self.pilot or {}),
            "power_percent": self.power_percent,
            "residuals": dict(self.residuals),
        }

    def __str__(self) -> str:
        lines = [self.describe()]
        if self.daveml:
            lines.append(
                "  residuals " + ", ".join(f"{k} {v:.2e}" for k, v in self.residuals.items())
            )
            return "\n".join(lines)
        if self.declared:
            units = {s.name: s.unit for s in self.vehicle.aircraft.surfaces}
            lines += [f"  {k:<16s} {v:12.5f} {units[k]}" for k, v in self.surfaces.items()]
            lines += [f"  {k:<16s} {v:12.3f}" for k, v in (self.propulsion or {}).items()]
            lines.append(f"  beta {self.beta_deg:.4f}, theta {self.theta_deg:.4f} deg")
            lines.append(
                "  residuals " + ", ".join(f"{k} {v:.2e}" for k, v in self.residuals.items())
            )
            return "\n".join(lines)
        lines.append(
            "  "
            + ", ".join(f"{k} {v:.4f}" for k, v in self.surfaces.items())
            + f" deg; thrust {self.thrust_lbf:.0f} lbf, power {self.power_percent:.2f} %"
        )
        lines.append(
            f"  beta {self.beta_deg:.4f}, phi {self.phi_deg:.4f}, theta {self.theta_deg:.4f} deg; "
            f"nz {self.nz_g:.4f} g"
        )
        lines.append("  residuals " + ", ".join(f"{k} {v:.2e}" for k, v in self.residuals.items()))
        return "\n".join(lines)
