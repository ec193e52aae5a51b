"""Coverage of the data-compatibility check (``highalpha check``) over noise realisations.

Three bundled test points (pitch/roll/pedal doublets at 5 deg alpha, the wind-up turn into the
stall, the sideslip sweep at 25 deg alpha) are recorded again with fresh sensor noise
(:func:`~highalpha.synthetic.rerecording.rerecord`, one seed per realisation) and injected errors
of realistic size: rate-gyro biases 0.5 deg/s, accelerometer biases 0.05 g, vane biases 1 deg and
scale factors 5 %, airspeed scale factor 2 %, time shifts of 2 (alpha vane) and 1 (beta vane,
airspeed) samples. For every estimated figure: the fraction of realisations whose estimate is
within 2 and 3 of its own 1-sigma of the injected truth, and the spread of the normalised errors
(1 for a correct sigma), also per test point (a bias of the estimates shows as a mean away from 0,
a bound too small as a spread above 1); for the shifts, how often the record determines them and,
where it does, the fraction within one sample of the injected delay. The last line is one JSON
object. ``--realisations N`` per test point (default 20: 60 in all), from seed ``--first-seed``
(default 0; the record's noise seed is 1000 plus it); ``--point`` (repeated) runs only those
test points; ``--no-bias-correction`` leaves the estimates' input-noise bias in (for the
comparison). With exact Gaussian bounds the fraction within 2 sigma is 0.9545 on average, with a
binomial 1-sigma of ``sqrt(0.9545 * 0.0455 / n)`` over ``n`` realisations (0.027 for 60), which
is printed with it.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from highalpha.identification.reconstruction import reconstruct
from highalpha.synthetic import bundled_campaign
from highalpha.synthetic.rerecording import TYPICAL_BIAS, TYPICAL_SCALE, rerecord

POINTS = {"F01/TP01": "doublets at 5 deg", "F02/TP02": "wind-up turn", "F02/TP04": "sideslip sweep"}
BIAS = TYPICAL_BIAS
SCALE = TYPICAL_SCALE
SHIFT = {"alpha_vane": 2, "beta_vane": 1, "V": 1}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--realisations", type=int, default=20, help="per test point")
    parser.add_argument(
        "--no-bias-correction", action="store_true", help="keep the input-noise bias"
    )
    parser.add_argument(
        "--first-seed", type=int, default=0, help="realisation seeds start here (default 0)"
    )
    parser.add_argument(
        "--point", action="append", choices=sorted(POINTS), help="only these test points"
    )
    args = parser.parse_args()
    points = {p: POINTS[p] for p in args.point} if args.point else POINTS
    z: dict[str, list[float]] = {}
    z_point: dict[str, dict[str, list[float]]] = {}
    shift_ok: dict[str, list[bool]] = {}
    shift_determined: dict[str, list[bool]] = {}
    started = time.perf_counter()
    for point, what in points.items():
        for seed in range(args.first_seed, args.first_seed + args.realisations):
            record = rerecord(
                bundled_campaign() / point, 1000 + seed, bias=BIAS, scale=SCALE, shift=SHIFT
            )
            result = reconstruct(record, bias_correction=not args.no_bias_correction)
            dt = 1.0 / record.sample_rate
            here = z_point.setdefault(what, {})
            for name, estimate in result.estimates.items():
                errors = {}
                if estimate.bias_sigma is not None:
                    error = estimate.bias - BIAS.get(name, 0.0)
                    errors[f"{name}.bias"] = error / estimate.bias_sigma
                if estimate.scale_sigma is not None:
                    error = estimate.scale - SCALE.get(name, 1.0)
                    errors[f"{name}.scale"] = error / estimate.scale_sigma
                for key, value in errors.items():
                    z.setdefault(key, []).append(value)
                    here.setdefault(key, []).append(value)
                if name in SHIFT:
                    key = f"{name}.shift ({what})"
                    seen = bool(estimate.time_shift_determined)
                    shift_determined.setdefault(key, []).append(seen)
                    if seen:
                        miss = abs(estimate.time_shift_s / dt - SHIFT[name])
                        shift_ok.setdefault(key, []).append(miss <= 1.0 + 1e-9)
        print(f"{point} ({what}): {args.realisations} realisations done", flush=True)
    elapsed = time.perf_counter() - started
    n = len(next(iter(z.values())))
    print(f"\n{n} realisations, injected errors as in the docstring")
    print(
        f"{'figure':18s} {'within 2 sigma':>14s} {'within 3 sigma':>14s} "
        f"{'mean z':>8s} {'std z':>7s}"
    )
    summary: dict[str, dict[str, float]] = {}
    for name, values in z.items():
        v = np.asarray(values)
        row = {
            "within_2_sigma": float(np.mean(np.abs(v) <= 2.0)),
            "within_3_sigma": float(np.mean(np.abs(v) <= 3.0)),
            "mean_z": float(v.mean()),
            "std_z": float(v.std(ddof=1)),
        }
        summary[name] = row
        print(
            f"{name:18s} {row['within_2_sigma']:14.2f} {row['within_3_sigma']:14.2f} "
            f"{row['mean_z']:8.2f} {row['std_z']:7.2f}"
        )
    nominal = math.erf(2.0 / math.sqrt(2.0))  # within 2 sigma for exact Gaussian bounds
    spread = math.sqrt(nominal * (1.0 - nominal) / n)
    print(f"exact bounds: within 2 sigma {nominal:.4f}, binomial 1-sigma over {n}: {spread:.3f}")
    print(f"\nper test point, mean z / std z: {', '.join(z_point)}")
    per_point: dict[str, dict[str, list[float]]] = {}
    for name in z:
        cells = []
        for what, values in z_point.items():
            v = np.asarray(values[name])
            stats = [float(v.mean()), float(v.std(ddof=1))]
            per_point.setdefault(what, {})[name] = stats
            cells.append(f"{stats[0]:+6.2f} / {stats[1]:4.2f}")
        print(f"{name:18s} " + "   ".join(cells))
    print()
    determined = {name: float(np.mean(ok)) for name, ok in shift_determined.items()}
    shifts = {name: float(np.mean(ok)) for name, ok in shift_ok.items()}
    for name, fraction in determined.items():
        within = f"{shifts[name]:.2f}" if name in shifts else "-"
        print(f"{name:40s} determined {fraction:.2f}, then within one sample {within}")
    worst = min(row["within_2_sigma"] for row in summary.values())
    print(
        json.dumps(
            {
                "realisations": n,
                "worst_within_2_sigma": worst,
                "within_2_sigma_exact_bounds": nominal,
                "within_2_sigma_binomial_sigma": spread,
                "figures": summary,
                "per_test_point_mean_std_z": per_point,
                "shifts_determined": determined,
                "shifts_within_one_sample_where_determined": shifts,
                "seconds_per_record": elapsed / n,
            }
        )
    )


if __name__ == "__main__":
    main()
