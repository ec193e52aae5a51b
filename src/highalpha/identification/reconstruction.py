"""Data compatibility: sensor biases, scale factors and time shifts from the kinematics.

A record's inertial and air-data channels must agree with rigid-body kinematics. With the rate
gyros and accelerometers as inputs and no wind (the air-relative velocity is the inertial one),
the body velocity, Euler angles and altitude follow::

    u' = r v - q w - g sin(theta) + ax          phi'   = p + tan(theta) (q sin(phi) + r cos(phi))
    v' = p w - r u + g cos(theta) sin(phi) + ay theta' = q cos(phi) - r sin(phi)
    w' = q u - p v + g cos(theta) cos(phi) + az psi'   = (q sin(phi) + r cos(phi)) / cos(theta)
    h' = u sin(theta) - v sin(phi) cos(theta) - w cos(phi) cos(theta)

with ``p, q, r`` the gyro readings less their biases and ``ax, ay, az`` the accelerometer
readings less their biases, moved to the c.g. (``- omega' x r - omega x (omega x r)``, ``r`` the
package's lever arm). The outputs are what the other sensors read of that state: each vane
(``atan2`` of the local flow at its lever arm, then its declared first-order lag, then
``scale * reading + bias``), the airspeed probe (``|v + omega x r|``, lag, ``scale * V``), the
altitude (lag) and the attitude.

**Estimator.** The initial state (``u, v, w, phi, theta, psi, h``), the six input biases, the
vane biases and scale factors, the airspeed scale factor and the time shifts of the vanes and
the airspeed (below) are fitted by Gauss-Newton (finite-difference sensitivities of the
integrated kinematics, Heun's method at the record's own interval; a step halved until the cost
falls) in two stages:

1. Output error, each output weighted by its residual variance, taken again at each iteration
   (Maine-Iliff relaxation).
2. From there, generalised least squares: the cost is ``r' (D + C)^-1 r`` over all outputs and
   samples at once. ``D`` is each output's white variance: its residual variance less the part
   the input noise explains (below), and at least the larger of its declared noise and the
   floor of the first iteration (a channel declaring none is not trusted without limit). ``C``
   is the covariance of the residuals' input-noise part, the sample covariance of the output
   changes of ``K`` = 400 replicas of the inputs carrying fresh draws of the declared gyro and
   accelerometer noise. It has rank ``K`` and is inverted with ``D`` by the Woodbury identity.

The gyro and accelerometer noise, integrated, makes errors in the kinematic state that are
coloured (the attitude error is a random walk) and shared between outputs (the pitch-gyro noise
is in the kinematic alpha, theta and altitude at once). Output error weights them as if they
were white measurement noise. Generalised least squares gives them their own weight: the slow
wander that a bias or a time shift resembles counts for what it is. On three manoeuvres
(docs/validation/reconstruction.md) the bounds of the vane biases and scale factors and of the
airspeed scale factor fall by factors of 1.1 to 6, those of the vane and airspeed shifts by up
to 4, those of the accelerometer biases by 3 to 4 in a wind-up turn; those of the gyro biases,
for which output error is already efficient, stay within 8 %.

The airspeed bias is not estimated: at the nearly constant airspeed of a manoeuvre it is
collinear with the scale factor.

**Uncertainty.** The covariance is that of the estimator linearised at the estimate,
``L = (J' S J)^-1 J' S``, with ``S = (D + C)^-1`` the weighting. It is ``L D L'`` for the white
part, plus ``L Delta' Delta L' / K`` for ``K`` fresh replicas ``Delta`` of the input noise's
output changes. They are drawn independently of those in ``S``, so their spread is not measured
on the draws that the weighting was fitted to. The Cramer-Rao bound ``(J' S J)^-1`` would miss
the Monte Carlo error of ``C``. With ``K`` finite, ``S`` is only near the optimal weighting,
and the sandwich states what the estimator actually achieves. The replicas' random stream is
seeded from the record's own inputs. The same record gives the same figures, and the Monte Carlo
error of the bounds differs from one record to the next instead of repeating. Without input
noise (ideal gyros and accelerometers) ``C`` is zero and the second stage is output error with
the white weights.

**Input-noise bias.** The fit takes the gyros and accelerometers as exact, but their
noise, integrated, is in the kinematic state the outputs are compared with: the kinematic
alpha carries the integrated pitch-gyro noise, a random walk the vane does not have. The
regressor has errors, and the estimates are biased by an amount of the order of the noise
variance (errors in variables; regression dilution: the vane's scale factor shrinks, its bias
moves by the shrinkage times the mean alpha, most where alpha varies least). The bias is
estimated by simulation-extrapolation (SIMEX: Cook & Stefanski, JASA 89, 1994; Carroll et al.,
*Measurement Error in Nonlinear Models*, 2nd ed., 2006, ch. 5): the fit is repeated on
replicas of the inputs carrying their declared noise once more (two Gauss-Newton steps from
the estimate, each replica with its own sensitivities), and the mean change of the estimates,
the bias one more noise variance adds, is subtracted (the linear extrapolation from noise
levels 1 and 2 back to 0; with this noise model it is the bootstrap bias correction of Efron &
Tibshirani, *An Introduction to the Bootstrap*, 1993, ch. 10). The replicas come in antithetic
pairs (``+d``, ``-d``), in whose mean the change of first order in the noise cancels; what is
left is the second-order change. Its mean is the correction; its spread over the pairs is that
of the second-order error of the estimate about the mean (a part of the error the linearised
bounds above lack; for Gaussian noise it is uncorrelated with the first-order part), and it
joins the covariance with the Monte Carlo uncertainty of the mean.
Assumed: the declared gyro and accelerometer noise is white, Gaussian and of the declared
size; the bias is proportional to the noise variance (the change doubles when the added noise
variance does); the smaller bias from the output noise (that of any non-linear least squares)
is left.

Why not a filter: the unknowns are constants (biases, scale factors, one time shift per
channel), which output error estimates directly. The filter-error method (Morelli & Klein,
*Aircraft System Identification*, ch. 10) would keep them as parameters and filter the seven
kinematic states with the declared input noise as process noise. That removes the errors in the
regressor at their cause and needs no tuning. But the outputs' first-order lags and the
continuous time shifts of the vanes and the airspeed act on the history of the model reading (a
fraction of a sample of delay). A filter would have to carry them as augmented states (a delay
line per shifted channel, a lag state per lagged one) with their own sensitivities. The
generalised least squares above weights the same process noise through its replicas and keeps
the lags and shifts exact.

**Time shifts.** The inertial channels (gyros, accelerometers, attitude) define the time base;
each vane and the airspeed may be recorded late by ``tau``: the model reading is the kinematic
one at ``t - tau`` (a Catmull-Rom cubic between samples), and ``tau`` is a parameter of the
same fit, estimated jointly with the channel's bias and scale and bounded like them. Its
sensitivity is minus the derivative of the model reading, taken from a cubic Savitzky-Golay
derivative over 11 samples: the model reading carries the gyro noise (through ``omega x r`` at
the sensor and through the integrated rates), and the derivative of that white noise would
otherwise pass for motion and give the shift an information the record does not hold. The
smoothing leaves the slow part of that noise. Where the channel hardly moves, that slow part is
most of the sensitivity, so each shift's bound is widened by the noise's expected share of its
information (``_shift_reliability``). A positive ``time_shift_s`` means the channel reads what
happened ``time_shift_s`` earlier.

A shift is *determined* where its 1-sigma bound is at most one sample interval (and the
estimate lies within the +-3 samples the model allows). One sample is the threshold because a
data system's delays come in samples, and a shift known to worse than a sample cannot tell the
neighbouring sample delays apart (its 2-sigma interval spans four or more of them); where the
channel hardly moves (the airspeed in doublets, alpha held in a sideslip sweep) the bound is
many samples. An undetermined shift is reported as zero with ``time_shift_determined`` False
and is not applied to the corrected record, but it stays free in the fit: the channel's bias
and scale are those of the joint fit, so a delay the record cannot place does not bias them,
and their bounds carry its uncertainty (through the correlation of the joint fit). Refitting
with the shift held at zero instead moves the bias and scale by their regression on the shift
times the true delay, which the bounds then lack (docs/validation/reconstruction.md gives the
measured difference).
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field

import numba
import numpy as np
from numpy.typing import NDArray
from scipy.linalg import cho_factor, cho_solve
from scipy.signal import lfilter, lfilter_zi, savgol_filter

from highalpha.aircraft import AircraftData
from highalpha.flight import FlightRecord, MissingChannelError
from highalpha.flight.checks import bridge_dropouts
from highalpha.units import DEG_PER_RAD, STANDARD_GRAVITY_FT_S2

__all__ = [
    "CORRECTED_CHANNELS",
    "ChannelEstimate",
    "Reconstruction",
    "ReconstructionError",
    "corrected_record",
    "reconstruct",
]

#: Channels whose errors are estimated, with the parameters estimated for each.
CORRECTED_CHANNELS: dict[str, tuple[str, ...]] = {
    "p": ("bias",),
    "q": ("bias",),
    "r": ("bias",),
    "ax": ("bias",),
    "ay": ("bias",),
    "az": ("bias",),
    "alpha_vane": ("bias", "scale"),
    "beta_vane": ("bias", "scale"),
    "V": ("scale",),
}
_SHIFTED = ("alpha_vane", "beta_vane", "V")
_GYROS = ("p", "q", "r")
_ACCELEROMETERS = ("ax", "ay", "az")
_REQUIRED = ("p", "q", "r", "ax", "ay", "az", "alpha_vane", "beta_vane", "V", "altitude",
             "phi", "theta")  # fmt: skip
# Noise floors of the weighting's first iteration (a channel may declare zero noise).
_FLOOR = {"alpha_vane": 0.05, "beta_vane": 0.05, "V": 0.5, "altitude": 2.0,
          "phi": 0.05, "theta": 0.05, "psi": 0.05}  # fmt: skip
_MAX_SHIFT = 3
_BIAS_PAIRS = 16  # antithetic pairs of input-noise replicas refitted for the bias correction
_CHUNK = 100  # input-noise replicas flown at once
_SMOOTHING = 11  # samples of the cubic Savitzky-Golay derivative of a shift's sensitivity
_ROWS = 65536  # rows of the replica basis taken at once
_REFITS = 4  # replicas of the bias correction refitted at once (bounded working memory)


class ReconstructionError(ValueError):
    """A record the kinematic check cannot use (a missing channel, too short, no convergence)."""


@dataclass(frozen=True)
class ChannelEstimate:
    """Estimated errors of one channel, project units (``None``: not estimated).

    The channel reads ``scale * true(t - time_shift_s) + bias``. ``time_shift_sigma_s`` is the
    shift's 1-sigma bound (module docstring, *Uncertainty* and *Time shifts*: widened where the
    channel hardly moves); ``time_shift_determined`` is False where that bound exceeds one
    sample interval (or the estimate lies outside the +-3 samples searched): the shift is then
    reported and applied as zero. Both are None for the channels whose shift is not estimated.
    """

    bias: float = 0.0
    bias_sigma: float | None = None
    scale: float = 1.0
    scale_sigma: float | None = None
    time_shift_s: float = 0.0
    time_shift_sigma_s: float | None = None
    time_shift_determined: bool | None = None

    def to_dict(self) -> dict[str, float | bool | None]:
        """JSON form."""
        return {
            "bias": self.bias,
            "bias_sigma": self.bias_sigma,
            "scale": self.scale,
            "scale_sigma": self.scale_sigma,
            "time_shift_s": self.time_shift_s,
            "time_shift_sigma_s": self.time_shift_sigma_s,
            "time_shift_determined": self.time_shift_determined,
        }


@dataclass
class Reconstruction:
    """Result of :func:`reconstruct`.

    Attributes
    ----------
    estimates
        Channel -> its estimated errors.
    consistency_rms_before, consistency_rms_after
        Output channel -> RMS of (record - kinematics), with the initial state fitted only and
        with the sensor errors estimated too.
    units
        Channel -> unit of its bias (scale factors are ratios, shifts in s).
    initial_state
        ``u, v, w`` (ft/s), ``phi, theta, psi`` (rad), ``h`` (ft) at the first sample.
    residuals
        Output channel -> residual time history after the fit (NaN where not recorded).
    iterations
        Gauss-Newton iterations of the final fit.
    """

    estimates: dict[str, ChannelEstimate]
    consistency_rms_before: dict[str, float]
    consistency_rms_after: dict[str, float]
    units: dict[str, str]
    initial_state: dict[str, float]
    residuals: dict[str, NDArray[np.float64]] = field(repr=False, default_factory=dict)
    iterations: int = 0

    def to_dict(self, record_id: str) -> dict[str, object]:
        """The ``highalpha check --json`` document."""
        return {
            "record": record_id,
            "estimates": {name: e.to_dict() for name, e in self.estimates.items()},
            "consistency_rms_before": dict(self.consistency_rms_before),
            "consistency_rms_after": dict(self.consistency_rms_after),
            "units": dict(self.units),
        }


def _bridged(values: NDArray[np.float64], name: str, label: str) -> NDArray[np.float64]:
    return bridge_dropouts(values, name, label, ReconstructionError)


def _lagged(values: NDArray[np.float64], tau: float, dt: float) -> NDArray[np.float64]:
    """First-order lag of a signal linear between samples, started steady (along the last axis).

    Exact over an interval: ``y[k] = a y[k-1] + c x[k] + (1 - a - c) x[k-1]``, ``a = exp(-dt/tau)``,
    ``c = 1 - tau (1 - a) / dt`` (the lag a continuous sensor applies).
    """
    if tau <= 0.0:
        return values
    a = math.exp(-dt / tau)
    c = 1.0 - tau * (1.0 - a) / dt
    b_coef, a_coef = np.array([c, 1.0 - a - c]), np.array([1.0, -a])
    zi = lfilter_zi(b_coef, a_coef) * values[..., :1]
    out, _ = lfilter(b_coef, a_coef, values, axis=-1, zi=zi)
    return np.asarray(out)


def _delayed(values: NDArray[np.float64], delay: NDArray[np.float64], dt: float) -> NDArray:
    """Rows of ``values`` (P, n) read ``delay`` (P,) seconds late: ``y(t - delay)``.

    Catmull-Rom cubic between samples (continuous in the delay with its first derivative, which
    the Gauss-Newton sensitivities need; a linear interpolation has a kink at every whole
    sample, where an injected or real delay most often sits); the ends repeat the first and
    last samples.
    """
    n = values.shape[-1]
    position = np.arange(n)[None, :] - np.asarray(delay, float)[:, None] / dt
    index = np.floor(position)
    f = position - index
    index = index.astype(np.int64)
    f2, f3 = f * f, f * f * f
    weights = (
        0.5 * (-f3 + 2.0 * f2 - f),
        0.5 * (3.0 * f3 - 5.0 * f2 + 2.0),
        0.5 * (-3.0 * f3 + 4.0 * f2 + f),
        0.5 * (f3 - f2),
    )
    rows = np.arange(values.shape[0])[:, None]
    out = np.zeros(values.shape)
    for offset, weight in zip((-1, 0, 1, 2), weights, strict=True):
        # a zero weight takes nothing, not even a drop-out's NaN
        term = weight * values[rows, np.clip(index + offset, 0, n - 1)]
        out += np.where(weight == 0.0, 0.0, term)
    return out


def _arm(record: FlightRecord, sensor: str, aircraft: AircraftData, n: int) -> NDArray:
    arm = record.lever_arm(sensor, aircraft.geometry)
    if arm is None:
        return np.zeros((n, 3))
    return np.broadcast_to(np.asarray(arm, float), (n, 3))


@numba.njit(cache=True)
def _derivative(x: NDArray, w: NDArray, f: NDArray, g: float, out: NDArray) -> None:
    u, v, ww, phi, th = x[0], x[1], x[2], x[3], x[4]
    p, q, r = w[0], w[1], w[2]
    sphi, cphi, sth, cth = math.sin(phi), math.cos(phi), math.sin(th), math.cos(th)
    turn = q * sphi + r * cphi
    out[0] = r * v - q * ww - g * sth + f[0]
    out[1] = p * ww - r * u + g * cth * sphi + f[1]
    out[2] = q * u - p * v + g * cth * cphi + f[2]
    out[3] = p + sth / cth * turn
    out[4] = q * cphi - r * sphi
    out[5] = turn / cth
    out[6] = u * sth - v * sphi * cth - ww * cphi * cth


@numba.njit(cache=True)
def _integrate(
    start: NDArray, omega: NDArray, specific: NDArray, dt: float, g: float
) -> NDArray:  # pragma: no cover - compiled
    """States (P, n, 7) of the kinematics by Heun's method (inputs at both interval ends)."""
    batch, n = omega.shape[0], omega.shape[1]
    states = np.empty((batch, n, 7))
    d0 = np.empty(7)
    d1 = np.empty(7)
    guess = np.empty(7)
    for b in range(batch):
        x = start[b].copy()
        states[b, 0] = x
        for k in range(n - 1):
            _derivative(x, omega[b, k], specific[b, k], g, d0)
            for i in range(7):
                guess[i] = x[i] + dt * d0[i]
            _derivative(guess, omega[b, k + 1], specific[b, k + 1], g, d1)
            for i in range(7):
                x[i] += 0.5 * dt * (d0[i] + d1[i])
            states[b, k + 1] = x
    return states


class _Problem:
    """The record's data and the kinematic model, for batches of parameter vectors."""

    def __init__(self, record: FlightRecord, aircraft: AircraftData) -> None:
        label = record.label
        missing = [name for name in _REQUIRED if name not in record.channels]
        if missing:
            raise ReconstructionError(
                f"record {label}: the kinematic check needs recorded {', '.join(missing)}"
            )
        if record.report.gaps:
            raise ReconstructionError(f"record {label}: the time axis has gaps")
        self.n = n = len(record)
        if n < 10 * (2 * _MAX_SHIFT + 1):
            raise ReconstructionError(f"record {label}: {n} samples are too few")
        self.dt = float(record.report.nominal_interval)
        self.gyro = np.stack([_bridged(record.get(c), c, label) for c in _GYROS], axis=1)
        self.accel = np.stack([_bridged(record.get(c), c, label) for c in _ACCELEROMETERS], 1)
        self.omega_dot = self.angular_acceleration(self.gyro)  # a constant bias has none
        self.input_noise = np.array(
            [float(np.max(record.sigma(c))) for c in _GYROS + _ACCELEROMETERS]
        )
        # the replicas' random stream: the same record, the same figures
        self.seed = zlib.crc32(np.ascontiguousarray(np.r_[self.gyro, self.accel]).tobytes())
        self.arm_accel = _arm(record, "accelerometer", aircraft, n)
        self.arm_alpha = _arm(record, "alpha_vane", aircraft, n)
        self.arm_beta = _arm(record, "beta_vane", aircraft, n)
        self.arm_probe = _arm(record, "airspeed_probe", aircraft, n)
        self.flank = record.sensors.beta_vane_kind == "flank"
        self.outputs = [c for c in ("alpha_vane", "beta_vane", "V", "altitude", "phi", "theta",
                                    "psi") if c in record.channels]  # fmt: skip
        self.has_psi = "psi" in self.outputs
        self.measured = {c: np.asarray(record.get(c), float) for c in self.outputs}
        self.lag = {c: float(record.lag.get(c, 0.0)) for c in self.outputs}
        self.declared_noise = {c: float(np.max(record.sigma(c))) for c in self.outputs}
        self.declared = {
            c: max(float(np.max(record.sigma(c))), _FLOOR.get(c, 0.0)) for c in self.outputs
        }
        # parameters: initial state, then sensor errors
        self.names: list[tuple[str, str]] = [
            ("state", "u0"), ("state", "v0"), ("state", "w0"), ("state", "phi0"),
            ("state", "theta0"), ("state", "psi0"), ("state", "h0"),
        ]  # fmt: skip
        self.names += [(c, kind) for c, kinds in CORRECTED_CHANNELS.items() for kind in kinds]
        self.names += [(c, "shift") for c in _SHIFTED]
        self.index = {name: i for i, name in enumerate(self.names)}
        step = {"u0": 1e-3, "v0": 1e-3, "w0": 1e-3, "phi0": 1e-6, "theta0": 1e-6, "psi0": 1e-6,
                "h0": 1e-3}  # fmt: skip
        self.step = np.array(
            [
                step[kind] if channel == "state"
                else 1e-3 * self.dt if kind == "shift"
                else 1e-6 if kind == "scale" or channel in _GYROS
                else 1e-4
                for channel, kind in self.names
            ]
        )  # fmt: skip

    # -- the model -----------------------------------------------------------------------
    def initial_guess(self) -> NDArray[np.float64]:
        """Initial state from the first samples' readings, no sensor errors."""
        first = slice(0, 5)
        alpha = math.radians(float(np.nanmean(self.measured["alpha_vane"][first])))
        beta = math.radians(float(np.nanmean(self.measured["beta_vane"][first])))
        speed = float(np.nanmean(self.measured["V"][first]))
        theta = np.zeros(len(self.names))
        theta[:3] = (
            speed * math.cos(alpha) * math.cos(beta),
            speed * math.sin(beta),
            speed * math.sin(alpha) * math.cos(beta),
        )
        for i, channel in ((3, "phi"), (4, "theta"), (5, "psi")):
            if channel in self.measured:
                theta[i] = math.radians(float(np.nanmean(self.measured[channel][first])))
        theta[6] = float(np.nanmean(self.measured["altitude"][first]))
        return theta

    def reading_rate(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """Rate of model readings (..., n): the cubic Savitzky-Golay derivative over
        ``_SMOOTHING`` samples from which a time shift's sensitivity is taken."""
        return np.asarray(savgol_filter(values, _SMOOTHING, 3, deriv=1, delta=self.dt))

    def _value(self, params: NDArray, channel: str, kind: str) -> NDArray:
        return params[:, self.index[(channel, kind)]]

    def angular_acceleration(self, gyro: NDArray[np.float64]) -> NDArray[np.float64]:
        """Angular acceleration of gyro readings (..., n, 3), smoothed over 5 samples."""
        kernel = np.ones(5) / 5.0
        padded = np.concatenate(
            [np.repeat(gyro[..., :1, :], 2, -2), gyro, np.repeat(gyro[..., -1:, :], 2, -2)], -2
        )
        smooth = sum(padded[..., i : i + gyro.shape[-2], :] for i in range(5)) * kernel[0]
        return np.asarray(np.gradient(smooth, self.dt, axis=-2))

    def simulate(
        self,
        params: NDArray[np.float64],
        gyro: NDArray[np.float64] | None = None,
        accel: NDArray[np.float64] | None = None,
    ) -> dict[str, NDArray[np.float64]]:
        """Output channel -> (P, n) model readings for a batch of parameter vectors (P, n_par),
        from the recorded inputs or from (P, n, 3) replicas of them."""
        g = STANDARD_GRAVITY_FT_S2
        dt = self.dt
        gyro_bias = np.stack([self._value(params, c, "bias") for c in _GYROS], axis=1)
        accel_bias = np.stack([self._value(params, c, "bias") for c in _ACCELEROMETERS], axis=1)
        gyro = self.gyro[None, :, :] if gyro is None else gyro
        accel = self.accel[None, :, :] if accel is None else accel
        omega_dot = self.omega_dot[None] if gyro.shape[0] == 1 else self.angular_acceleration(gyro)
        omega = gyro - gyro_bias[:, None, :]
        arm = self.arm_accel[None, :, :]
        specific = (
            accel
            - accel_bias[:, None, :]
            - np.cross(omega_dot, arm)
            - np.cross(omega, np.cross(omega, arm))
        )

        states = _integrate(np.ascontiguousarray(params[:, :7]), omega, specific, dt, g)
        velocity = states[:, :, :3]

        def local(arm_sensor: NDArray) -> NDArray:
            return velocity + np.cross(omega, arm_sensor[None, :, :])

        va, vb, vp = local(self.arm_alpha), local(self.arm_beta), local(self.arm_probe)
        alpha = np.degrees(np.arctan2(va[..., 2], va[..., 0]))
        if self.flank:
            beta = np.degrees(np.arctan2(vb[..., 1], vb[..., 0]))
        else:
            beta = np.degrees(np.arcsin(vb[..., 1] / np.linalg.norm(vb, axis=-1)))
        speed = np.linalg.norm(vp, axis=-1)

        def sensor(values: NDArray, channel: str) -> NDArray:
            # a channel the record lacks (psi) has no declared lag; its output is not compared
            lagged = _lagged(values, self.lag.get(channel, 0.0), dt)
            if channel not in _SHIFTED:
                return lagged
            delay = self._value(params, channel, "shift")
            return lagged if not np.any(delay) else _delayed(lagged, delay, dt)

        out = {
            "alpha_vane": (1.0 + self._value(params, "alpha_vane", "scale"))[:, None]
            * sensor(alpha, "alpha_vane")
            + self._value(params, "alpha_vane", "bias")[:, None],
            "beta_vane": (1.0 + self._value(params, "beta_vane", "scale"))[:, None]
            * sensor(beta, "beta_vane")
            + self._value(params, "beta_vane", "bias")[:, None],
            "V": (1.0 + self._value(params, "V", "scale"))[:, None] * sensor(speed, "V"),
            "altitude": sensor(states[:, :, 6], "altitude"),
            "phi": sensor(states[:, :, 3] * DEG_PER_RAD, "phi"),
            "theta": sensor(states[:, :, 4] * DEG_PER_RAD, "theta"),
            "psi": sensor(states[:, :, 5] * DEG_PER_RAD, "psi"),
        }
        return {c: out[c] for c in self.outputs}

    def observed(self) -> dict[str, NDArray[np.float64]]:
        """Measured outputs, NaN where not recorded; for the shifted channels also the first and
        last samples a delay of up to the largest shift (and the interpolation) reaches."""
        out = {}
        edge = _MAX_SHIFT + 2
        for channel in self.outputs:
            values = self.measured[channel].copy()
            if channel in _SHIFTED:  # the same samples whatever the shift
                values[:edge] = np.nan
                values[self.n - edge :] = np.nan
            out[channel] = values
        return out

    def residuals(
        self, model: Mapping[str, NDArray], measured: Mapping[str, NDArray]
    ) -> NDArray[np.float64]:
        """(P, m, n) residuals, 0 where not recorded; the heading difference wrapped."""
        rows = []
        for channel in self.outputs:
            e = measured[channel][None, :] - model[channel]
            if channel == "psi":
                e = (e + 180.0) % 360.0 - 180.0
            rows.append(np.where(np.isfinite(e), e, 0.0))
        return np.stack(rows, axis=1)

    def valid(self, measured: Mapping[str, NDArray]) -> NDArray[np.bool_]:
        return np.stack([np.isfinite(measured[c]) for c in self.outputs], axis=0)


def _sensitivities(
    problem: _Problem,
    at: NDArray[np.float64],
    columns: NDArray[np.intp],
    measured: Mapping[str, NDArray],
    gyro: NDArray[np.float64] | None = None,
    accel: NDArray[np.float64] | None = None,
) -> tuple[NDArray, NDArray]:
    """Residuals (B, m, n) and sensitivities of the model (B, p, m, n) at ``at`` (B, n_par),
    each parameter vector with its own inputs (``gyro``, ``accel`` (B, n, 3)) or the recorded
    ones; 0 where not recorded."""
    valid = problem.valid(measured)
    size, width = at.shape[0], columns.size + 1
    shift_rows = {
        j: problem.outputs.index(problem.names[i][0])
        for j, i in enumerate(columns)
        if problem.names[i][1] == "shift"
    }
    batch = np.repeat(at[:, None, :], width, axis=1)
    for j, i in enumerate(columns):
        if j not in shift_rows:
            batch[:, j + 1, i] += problem.step[i]
    inputs = {
        name: None if values is None else np.repeat(values, width, axis=0)
        for name, values in (("gyro", gyro), ("accel", accel))
    }
    model = problem.simulate(batch.reshape(size * width, -1), **inputs)
    res = problem.residuals(model, measured).reshape(size, width, len(problem.outputs), -1)
    # residual = measured - model: its sensitivity is minus the model's
    jac = -(res[:, 1:] - res[:, :1]) / problem.step[columns][None, :, None, None]
    for j, row in shift_rows.items():
        # d y(t - tau) / d tau = -y'(t - tau), from the smoothed model reading: the reading
        # itself carries the gyro noise (white, through omega x r at the vane and through the
        # integrated rates), whose derivative would pass for motion and give the shift an
        # information the record does not hold
        reading = model[problem.outputs[row]].reshape(size, width, -1)[:, 0]
        jac[:, j] = 0.0
        jac[:, j, row] = -problem.reading_rate(reading)
    return res[:, 0], np.where(valid[None, None], jac, 0.0)


class _Weighting:
    """The inverse of a residual covariance ``D + U U'``, applied to rows over (output, time).

    ``D`` is diagonal: each output's white variance at its recorded samples (infinite, a zero
    weight, where not recorded). ``U`` (``m n`` x ``K``) holds ``K`` replicas of the residuals'
    input-noise part scaled by ``1 / sqrt(K)``, so that ``U U'`` is their sample covariance. The
    inverse is applied by the Woodbury identity, ``D^-1 - D^-1 U (I + U' D^-1 U)^-1 U' D^-1``: a
    ``K`` x ``K`` factorisation instead of one of order ``m n``.
    """

    def __init__(self, white: NDArray[np.float64], replicas: NDArray | None = None) -> None:
        """``white`` (m n,): variances, infinite where not recorded. ``replicas`` (K, m, n):
        scaled in place and kept as ``U`` (no copy: a long record's replicas are large)."""
        self.inverse_white = np.where(np.isfinite(white), 1.0 / white, 0.0)
        self.basis: NDArray[np.float64] | None = None
        if replicas is not None and np.any(replicas):
            count = replicas.shape[0]
            replicas *= 1.0 / math.sqrt(count)
            basis = replicas.reshape(count, -1).T  # a view, (m n, K)
            capacitance = np.eye(count)
            for start in range(0, basis.shape[0], _ROWS):  # bounded working memory
                block = basis[start : start + _ROWS]
                capacitance += block.T @ (self.inverse_white[start : start + _ROWS, None] * block)
            self.factor = cho_factor(capacitance)
            self.basis = basis

    @classmethod
    def diagonal(cls, variance: NDArray[np.float64], valid: NDArray[np.bool_]) -> _Weighting:
        """Each output's variance (m,) at its valid samples (m, n): output error's weighting."""
        return cls(np.where(valid, variance[:, None], np.inf).reshape(-1))

    def apply(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(D + U U')^-1 x`` for rows ``x`` (..., m, n) or (..., m n)."""
        flat = x.reshape(-1, self.inverse_white.size)
        y = flat * self.inverse_white
        if self.basis is not None:
            z = cho_solve(self.factor, (y @ self.basis).T).T  # (I + U' D^-1 U)^-1 U' D^-1 x
            y = y - (z @ self.basis.T) * self.inverse_white
        return y.reshape(x.shape)

    def cost(self, residual: NDArray[np.float64]) -> float:
        """``r' (D + U U')^-1 r`` of residuals (m, n)."""
        return float(np.sum(residual * self.apply(residual)))


def _gauss_newton_step(res: NDArray, jac: NDArray, weighting: _Weighting) -> NDArray[np.float64]:
    """Gauss-Newton steps (B, p) from residuals (B, m, n) and sensitivities (B, p, m, n)."""
    size, p = jac.shape[:2]
    flat = jac.reshape(size, p, -1)
    weighted = weighting.apply(flat)
    # one matrix product per batch row (BLAS; a stacked product of a transposed view is not)
    information = np.stack([w @ f.T for w, f in zip(weighted, flat, strict=True)])
    gradient = np.stack([w @ r for w, r in zip(weighted, res.reshape(size, -1), strict=True)])
    scale = np.sqrt(np.maximum(np.einsum("bii->bi", information), 1e-300))
    normed = information / (scale[:, :, None] * scale[:, None, :])
    return np.einsum("bij,bj->bi", np.linalg.pinv(normed, rcond=1e-12), gradient / scale) / scale


def _input_noise_outputs(
    problem: _Problem,
    theta: NDArray[np.float64],
    valid: NDArray[np.bool_],
    rng: np.random.Generator,
    size: int,
) -> Iterator[NDArray[np.float64]]:
    """Output changes of the kinematics flown with ``size`` replicas of the inputs carrying
    fresh draws of their declared noise (0 where not recorded), in chunks (count, m, n) of at
    most ``_CHUNK`` (bounded working memory; the draws are the same however they are taken)."""
    base = problem.simulate(theta[None])
    for count in np.diff(np.r_[0:size:_CHUNK, size]):
        draws = rng.normal(size=(count, problem.n, 6)) * problem.input_noise
        moved = problem.simulate(
            np.repeat(theta[None], count, axis=0),
            gyro=problem.gyro[None] + draws[..., :3],
            accel=problem.accel[None] + draws[..., 3:],
        )
        delta = np.stack(
            [
                np.where(valid[c], moved[name] - base[name], 0.0)
                for c, name in enumerate(problem.outputs)
            ],
            axis=1,
        )
        if "psi" in problem.outputs:
            k = problem.outputs.index("psi")
            delta[:, k] = (delta[:, k] + 180.0) % 360.0 - 180.0
        yield delta


def _fit(
    problem: _Problem,
    theta: NDArray[np.float64],
    free: NDArray[np.bool_],
    measured: Mapping[str, NDArray],
    max_iterations: int = 20,
    replicas: int = 400,
    seed: int = 0,
) -> tuple[NDArray, NDArray, NDArray, _Weighting, int]:
    """Fit the free parameters: (theta, covariance, residuals (m, n), weighting, iterations).

    Output error first (Gauss-Newton, each output weighted by its residual variance,
    Maine-Iliff); with ``replicas`` then generalised least squares from there, weighted by the
    residual covariance (white part and input-noise part) that ``replicas`` replicas of the input
    noise give, and the bounds from as many fresh ones (module docstring, *Estimator*,
    *Uncertainty*). Without ``replicas`` no bounds (NaN).
    """
    valid = problem.valid(measured)
    counts = np.maximum(valid.sum(axis=1), 1)
    columns = np.flatnonzero(free)

    def evaluate(batch: NDArray) -> NDArray:
        return problem.residuals(problem.simulate(batch), measured)

    def jacobian(at: NDArray) -> tuple[NDArray, NDArray]:
        """(residuals (m, n), sensitivities of the model (p, m, n)) at ``at``."""
        res, jac = _sensitivities(problem, at[None], columns, measured)
        return res[0], jac[0]

    def output_variance(residual: NDArray) -> NDArray:
        return np.maximum(np.sum(residual**2, axis=1) / counts, 1e-12)

    def descend(
        theta: NDArray, variance: NDArray | None, weighting: _Weighting
    ) -> tuple[NDArray, NDArray, _Weighting, int]:
        """Gauss-Newton with step halving from ``theta``. With ``variance`` (m,), Maine-Iliff:
        each output reweighted by its residual variance after each step; else ``weighting``."""
        residual = evaluate(theta[None])[0]
        cost = weighting.cost(residual)
        iterations = 0
        for iterations in range(1, max_iterations + 1):  # noqa: B007 - reported
            base, jac = jacobian(theta)
            step = _gauss_newton_step(base[None], jac[None], weighting)[0]
            accepted = False
            for _ in range(12):
                trial = theta.copy()
                trial[columns] += step
                trial_residual = evaluate(trial[None])[0]
                trial_cost = weighting.cost(trial_residual)
                if np.isfinite(trial_cost) and trial_cost <= cost:
                    accepted = True
                    break
                step = step / 2.0
            if not accepted:
                break
            theta, residual = trial, trial_residual
            converged = abs(cost - trial_cost) <= 1e-8 * max(cost, 1e-300)
            cost = trial_cost
            if variance is not None:
                new_variance = output_variance(residual)
                converged = converged and np.allclose(new_variance, variance, rtol=1e-3)
                variance = new_variance
                weighting = _Weighting.diagonal(variance, valid)
                cost = weighting.cost(residual)
            if converged:
                break
        return theta, residual, weighting, iterations

    declared = np.array([problem.declared[c] ** 2 for c in problem.outputs])
    theta, residual, weighting, iterations = descend(
        theta, declared, _Weighting.diagonal(declared, valid)
    )
    if replicas == 0:  # no bounds asked for
        return theta, np.full((theta.size, theta.size), np.nan), residual, weighting, iterations
    # The input noise, integrated, is no output noise: its part of the residuals is found by
    # flying the kinematics with replicas of the inputs carrying fresh draws of the declared gyro
    # and accelerometer noise. The remaining, white, part of each output's residual variance is
    # what the replicas do not explain, at least the floor (``problem.declared``): a channel
    # declaring no noise would otherwise be trusted without limit outside the replicas' span.
    # The same white part goes into the weighting and into the bounds.
    rng = np.random.default_rng((problem.seed, seed))
    delta = np.concatenate(list(_input_noise_outputs(problem, theta, valid, rng, replicas)))
    explained = np.mean(np.sum(delta**2, axis=2), axis=0) / counts
    white = np.maximum(output_variance(residual) - explained, declared)
    if np.any(problem.input_noise > 0.0):
        weighting = _Weighting(np.where(valid, white[:, None], np.inf).reshape(-1), delta)
        theta, residual, weighting, more = descend(theta, None, weighting)
        iterations += more
    del delta
    # The bounds: the estimator, linearised at the estimate, ``L = (J' S J)^-1 J' S`` with ``S``
    # the weighting, applied to the white part (``L W L'``) and to fresh replicas of the input
    # noise (independent of those in ``S``, so that their spread is not the one fitted to)
    base, jac = jacobian(theta)
    flat = jac.reshape(columns.size, -1)
    weighted = weighting.apply(flat)
    estimator = np.linalg.pinv(weighted @ flat.T) @ weighted  # (p, m n)
    white_rows = np.where(valid, white[:, None], 0.0).reshape(-1)
    covariance_free = (estimator * white_rows) @ estimator.T
    inflation = np.ones(columns.size)
    for k, fresh in enumerate(_input_noise_outputs(problem, theta, valid, rng, replicas)):
        changes = estimator @ fresh.reshape(fresh.shape[0], -1).T  # (p, chunk)
        covariance_free += changes @ changes.T / replicas
        if k == 0:  # the noise's share of each shift's information, from the first chunk
            inflation = _shift_reliability(problem, columns, flat, weighting, fresh, valid)
    covariance_free *= np.outer(inflation, inflation)
    covariance = np.full((theta.size, theta.size), np.nan)
    covariance[np.ix_(columns, columns)] = covariance_free
    return theta, covariance, base, weighting, iterations


def _shift_reliability(
    problem: _Problem,
    columns: NDArray[np.intp],
    flat: NDArray[np.float64],
    weighting: _Weighting,
    delta: NDArray[np.float64],
    valid: NDArray[np.bool_],
) -> NDArray[np.float64]:
    """Factors (p,) on the bounds: ``1 / sqrt(1 - share)`` for each time shift, 1 elsewhere.

    A shift's sensitivity is the smoothed rate of the model reading, which carries the input
    noise as well as the channel's motion. Where the channel hardly moves (alpha held in a
    sideslip sweep, the airspeed in doublets), the rate of that noise is most of the
    sensitivity: it passes for motion and gives the shift an information the record does not
    hold. The linearised bounds miss this (it is of second order in the noise, a product of
    noise in the sensitivity and in the residual). ``share`` is the expected part of the
    shift's information ``J' S J`` that the noise makes, ``mean (D d)' S (D d)`` over replicas
    ``d`` of the input noise's output changes (``D`` the smoothed derivative). ``1 - share`` is
    the reliability ratio of a regressor with errors (Fuller, *Measurement Error Models*, 1987,
    ch. 1). Where the noise makes all of the information, the factor is 1000 (not determined).
    """
    factors = np.ones(columns.size)
    m = len(problem.outputs)
    for j, i in enumerate(columns):
        channel, kind = problem.names[i]
        if kind != "shift":
            continue
        row = problem.outputs.index(channel)
        information = float(flat[j] @ weighting.apply(flat[j]))
        rates = np.zeros((delta.shape[0], m, problem.n))
        rates[:, row] = problem.reading_rate(delta[:, row])
        rates = np.where(valid[None], rates, 0.0).reshape(delta.shape[0], -1)
        noise = float(np.mean(np.sum(rates * weighting.apply(rates), axis=1)))
        share = noise / information if information > 0.0 else 1.0
        factors[j] = 1.0 / math.sqrt(max(1.0 - share, 1e-6))
    return factors


def _input_noise_bias(
    problem: _Problem,
    theta: NDArray[np.float64],
    free: NDArray[np.bool_],
    measured: Mapping[str, NDArray],
    weighting: _Weighting,
    pairs: int = 8,
    iterations: int = 2,
    seed: int = 1,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mean change of the free parameters (p,) when the inputs carry their declared noise once
    more, and the covariance (p, p) of the second-order change about that mean, one pair's
    (module docstring, *Input-noise bias*)."""
    columns = np.flatnonzero(free)
    rng = np.random.default_rng((problem.seed, seed))
    draws = rng.normal(size=(pairs, problem.n, 6)) * problem.input_noise
    draws = np.concatenate([draws, -draws])  # antithetic: the first-order change cancels
    gyro = problem.gyro[None] + draws[..., :3]
    accel = problem.accel[None] + draws[..., 3:]
    at = np.repeat(theta[None], 2 * pairs, axis=0)
    for _ in range(iterations):
        for start in range(0, 2 * pairs, _REFITS):  # each replica's step is its own
            rows = slice(start, start + _REFITS)
            res, jac = _sensitivities(problem, at[rows], columns, measured, gyro[rows], accel[rows])
            at[rows, columns] += _gauss_newton_step(res, jac, weighting)
    moved = at[:, columns] - theta[columns]
    pair_means = 0.5 * (moved[:pairs] + moved[pairs:])
    return pair_means.mean(axis=0), np.atleast_2d(np.cov(pair_means, rowvar=False))


def reconstruct(
    record: FlightRecord,
    aircraft: AircraftData | str | None = None,
    *,
    time_shifts: bool = True,
    bias_correction: bool = True,
) -> Reconstruction:
    """Estimate the record's sensor errors from its kinematic consistency (module docstring).

    Parameters
    ----------
    record
        A record with rate gyros, accelerometers, vanes, airspeed, altitude and attitude
        (``phi``, ``theta``; ``psi`` where recorded).
    aircraft
        Aircraft data for the lever arms (default: the record's own).
    time_shifts
        Estimate the vane and airspeed time shifts (+-3 samples).
    bias_correction
        Remove the mean effect of the gyro and accelerometer noise on the estimates (module
        docstring, *Input-noise bias*).

    Raises
    ------
    ReconstructionError
        A required channel is missing, the record is too short or has gaps.
    """
    try:
        data = record.aircraft_data(aircraft)
    except MissingChannelError as error:
        raise ReconstructionError(str(error)) from None
    problem = _Problem(record, data)
    start = problem.initial_guess()
    state_free = np.zeros(len(problem.names), bool)
    state_free[:7] = True
    if not problem.has_psi:
        state_free[5] = False
    all_free = state_free.copy()
    all_free[7:] = True

    measured = problem.observed()
    shift_index = {c: problem.index[(c, "shift")] for c in _SHIFTED}
    if not time_shifts:
        all_free[list(shift_index.values())] = False
    before_theta, _, before_res, _, _ = _fit(problem, start, state_free, measured, replicas=0)
    theta, covariance, residual, weighting, iterations = _fit(
        problem, before_theta, all_free, measured
    )
    if bias_correction:
        # the input noise's mean effect on the estimates (errors in the regressors) removed;
        # its spread about that mean (the linearised bounds have only the first-order part)
        # and the Monte Carlo uncertainty of the mean join the bounds
        columns = np.flatnonzero(all_free)
        shift, second_order = _input_noise_bias(
            problem, theta, all_free, measured, weighting, pairs=_BIAS_PAIRS
        )
        theta = theta.copy()
        theta[columns] -= shift
        covariance[np.ix_(columns, columns)] += second_order * (1.0 + 1.0 / _BIAS_PAIRS)
        residual = problem.residuals(problem.simulate(theta[None]), measured)[0]
    determined = dict.fromkeys(_SHIFTED, False)
    shift_sigma: dict[str, float | None] = dict.fromkeys(_SHIFTED, None)
    if time_shifts:
        limit = _MAX_SHIFT * problem.dt
        for channel, i in shift_index.items():
            sigma_i = float(np.sqrt(covariance[i, i]))
            shift_sigma[channel] = sigma_i
            determined[channel] = bool(sigma_i <= problem.dt and abs(theta[i]) <= limit + sigma_i)
    valid = problem.valid(measured)

    def rms(res: NDArray, mask: NDArray) -> dict[str, float]:
        return {
            c: float(np.sqrt(np.sum(res[i] ** 2) / max(int(mask[i].sum()), 1)))
            for i, c in enumerate(problem.outputs)
        }

    sigma = np.sqrt(np.diag(covariance))
    estimates: dict[str, ChannelEstimate] = {}
    for channel, kinds in CORRECTED_CHANNELS.items():
        values: dict[str, float | None] = {}
        for kind in kinds:
            i = problem.index[(channel, kind)]
            values[kind] = float(theta[i]) + (1.0 if kind == "scale" else 0.0)
            values[f"{kind}_sigma"] = float(sigma[i])
        shifted = channel in _SHIFTED
        estimates[channel] = ChannelEstimate(
            bias=float(values.get("bias") or 0.0),
            bias_sigma=values.get("bias_sigma"),
            scale=float(values.get("scale") or 1.0),
            scale_sigma=values.get("scale_sigma"),
            time_shift_s=float(theta[shift_index[channel]]) if determined.get(channel) else 0.0,
            time_shift_sigma_s=shift_sigma[channel] if shifted else None,
            time_shift_determined=determined[channel] if shifted and time_shifts else None,
        )
    units = {c: record.unit(c) for c in CORRECTED_CHANNELS}
    units |= {"scale": "1", "time_shift_s": "s"}
    units |= {f"consistency.{c}": record.unit(c) for c in problem.outputs}
    names = ("u", "v", "w", "phi", "theta", "psi", "h")
    return Reconstruction(
        estimates=estimates,
        consistency_rms_before=rms(before_res, valid),
        consistency_rms_after=rms(residual, valid),
        units=units,
        initial_state={name: float(theta[i]) for i, name in enumerate(names)},
        residuals={
            c: np.where(valid[i], residual[i], np.nan) for i, c in enumerate(problem.outputs)
        },
        iterations=iterations,
    )


def corrected_record(record: FlightRecord, reconstruction: Reconstruction) -> FlightRecord:
    """The record with its estimated sensor errors removed (a new record; the input untouched).

    Each corrected channel is ``(reading(t + time_shift_s) - bias) / scale`` (between samples by
    the cubic interpolation of the fit, a drop-out's NaN reaching its neighbours; the samples
    shifted past the end repeat the last one); its declared noise is divided by the scale. The
    corrections are in the new record's metadata (``corrections``).
    """
    channels = {name: np.asarray(record.channels[name], float).copy() for name in record.recorded}
    noise = {
        name: float(np.max(record.noise[name])) for name in record.recorded if name in record.noise
    }
    dt = float(record.report.nominal_interval)
    for name, estimate in reconstruction.estimates.items():
        if name not in channels:
            continue
        values = channels[name]
        if estimate.time_shift_s:
            values = _delayed(values[None], np.array([-estimate.time_shift_s]), dt)[0]
        channels[name] = (values - estimate.bias) / estimate.scale
        if name in noise:
            noise[name] = noise[name] / estimate.scale
    constants = {
        name: value
        for name, value in record.constants.items()
        if not record.origin.get(name, "").startswith("aircraft data")
    }
    corrected = FlightRecord.from_arrays(
        channels,
        record.sensors,
        constants=constants,
        units=record.passthrough,
        noise=noise,
        lag=record.lag,
        aircraft=record.info.aircraft,
        flight=record.info.flight,
        test_point=record.info.test_point,
        description=record.info.description,
        mass_properties_from=record.mass_properties_from,
    )
    corrected.metadata["corrections"] = {
        name: estimate.to_dict() for name, estimate in reconstruction.estimates.items()
    }
    return corrected
