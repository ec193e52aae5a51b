"""Peer check: highalpha's coefficient extraction against JSBSim's F-16.

Each case of :data:`peers.jsbsim_f16.CASES` is flown in JSBSim (trim, pitch, roll and
yaw doublets through its FCS, 120 Hz), recorded as a flight test (gyros, an accelerometer at the
eye point, vanes and probe on a nose boom, surfaces, thrust, mass properties every step),
extracted with :func:`highalpha.identification.extract_coefficients` and compared with JSBSim's own
aerodynamic forces and moments, about the c.g. and about JSBSim's aerodynamic reference point.
Then each diagnostic (a mistake or a peer artefact) is run on the 300 kt case. The last line is
one JSON object of named figures. Needs the ``jsbsim`` package (``bench`` extra).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from highalpha.identification.extraction import COEFFICIENTS

# The peer checks live beside the package (peers/), not in it.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> int:
    from peers import jsbsim_f16 as peer

    try:
        peer.import_jsbsim()
    except ImportError as error:
        print(f"skipped: {error}")
        print(json.dumps({"skipped": str(error)}))
        return 0

    figures: dict[str, float] = {}
    started = time.perf_counter()
    worst = 0.0
    for name, case in peer.CASES.items():
        result = peer.run_case(case)
        trim = result.flight.trim
        print(
            f"\ncase {name}: {case.description}; trim alpha {trim['alpha_deg']:.2f} deg, "
            f"{len(result.flight)} samples at {case.rate_hz:g} Hz, "
            f"{int(result.extraction.valid.sum())} valid, rate integrator "
            f"{case.rotational_integrator}"
        )
        for about, label in (("cg", "about the c.g."), ("aero_rp", "about the AERORP")):
            print(f"  {label:18s} {'RMS error':>11s} {'range':>9s} {'RMS/range':>10s} {'max':>10s}")
            for coefficient in COEFFICIENTS:
                e = result.errors[about][coefficient]
                print(
                    f"  {coefficient:18s} {e.rms:11.3e} {e.range:9.4f} {100 * e.ratio:9.3f}% "
                    f"{e.max_abs:10.2e}"
                )
                figures[f"{name}.{about}.{coefficient}.rms"] = e.rms
                figures[f"{name}.{about}.{coefficient}.range"] = e.range
                figures[f"{name}.{about}.{coefficient}.ratio"] = e.ratio
                worst = max(worst, e.ratio)
        air = result.airdata
        print(
            f"  air data at the c.g. (RMS vs JSBSim): alpha {air['alpha_deg']:.1e} deg, beta "
            f"{air['beta_deg']:.1e} deg, V {air['V_fps']:.1e} ft/s"
        )
        share = peer.corner_share(result)
        print(
            f"  share of the mean-square error within 3 samples of an actuator corner "
            f"({100 * share['slices']:.1f}% of the slices): "
            + ", ".join(f"{c} {100 * share[c]:.0f}%" for c in COEFFICIENTS)
        )
        transfer = peer.x_only_transfer_error(result.flight)
        full = max(transfer[f"full_{c}"] for c in ("Cl", "Cm", "Cn"))
        print(
            "  x-only c.g. transfer on JSBSim's own moments, RMS/range: "
            + ", ".join(f"{c} {100 * transfer[f'x_only_{c}']:.2f}%" for c in ("Cl", "Cm", "Cn"))
            + f" (full vector transfer: {full:.0e})"
        )
        for key, value in transfer.items():
            figures[f"{name}.transfer.{key}"] = value
        for key in ("alpha_deg", "beta_deg", "V_fps"):
            figures[f"{name}.airdata.{key}"] = air[key]
    figures["worst_ratio"] = worst

    base = peer.run_case("h10k_v300")
    print("\ndiagnostics on h10k_v300 (RMS/range about the c.g.; correct set-up first):")
    print(
        f"  {'correct':26s} "
        + " ".join(f"{c} {100 * base.errors['cg'][c].ratio:7.4f}%" for c in COEFFICIENTS)
    )
    for name, diagnostic in peer.DIAGNOSTICS.items():
        errors = peer.run_diagnostic(diagnostic).errors["cg"]
        ratios = " ".join(f"{c} {100 * errors[c].ratio:7.4f}%" for c in COEFFICIENTS)
        print(f"  {name:26s} {ratios}")
        print(f"  {'':26s} ({diagnostic.what})")
        for coefficient in COEFFICIENTS:
            figures[f"diagnostic.{name}.{coefficient}.ratio"] = errors[coefficient].ratio
    figures["seconds"] = time.perf_counter() - started
    print(f"\nworst RMS/range over the cases: {100 * worst:.3f}% (target 1%)")
    print(json.dumps(figures, sort_keys=True))
    return 0 if worst <= 0.01 else 1


if __name__ == "__main__":
    sys.exit(main())
