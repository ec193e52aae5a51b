"""Overplots of a NESC run against the reference tools (matplotlib, PNG).

One figure per group of variables (geodetic position, attitude, body rates, velocity, air data,
aerodynamic forces, aerodynamic moments): for each variable, the top panel shows every tool's
trajectory and ours, the bottom panel every tool and ours relative to the middle of the reference
pair's plain band. The bottom panel shades what is judged: the band plus the floor, widened by the
allowance for the tools' identified discretisation where the case has one (F-16,
:mod:`highalpha.validation.nesc.allowance`); the plain band plus floor is drawn over it as a hatched
strip between thin lines, and our value's range over the neighbourhood of each row (what the
allowance compares with the band) as a grey ribbon around our dashed line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from highalpha.validation.nesc.compare import (
    CaseComparison,
    ReferenceAllowance,
    band_on_rows,
    floor_for,
    values_on_rows,
    wrapped_difference,
)
from highalpha.validation.nesc.flight import SimulationResult
from highalpha.validation.nesc.references import ReferenceRun

__all__ = ["GROUPS", "plot_case"]

GROUPS: dict[str, tuple[str, ...]] = {
    "position": ("latitude_deg", "longitude_deg", "altitudeMsl_ft"),
    "attitude": ("eulerAngle_deg_Roll", "eulerAngle_deg_Pitch", "eulerAngle_deg_Yaw"),
    "rates": (
        "bodyAngularRateWrtEi_deg_s_Roll",
        "bodyAngularRateWrtEi_deg_s_Pitch",
        "bodyAngularRateWrtEi_deg_s_Yaw",
    ),
    "velocity": ("feVelocity_ft_s_X", "feVelocity_ft_s_Y", "feVelocity_ft_s_Z"),
    "air_data": ("trueAirspeed_nmi_h", "mach", "dynamicPressure_lbf_ft2", "airDensity_slug_ft3"),
    "aero_forces": ("aero_bodyForce_lbf_X", "aero_bodyForce_lbf_Y", "aero_bodyForce_lbf_Z"),
    "aero_moments": (
        "aero_bodyMoment_ftlbf_L",
        "aero_bodyMoment_ftlbf_M",
        "aero_bodyMoment_ftlbf_N",
    ),
}

_TOOL_COLOURS = {f"{i:02d}": f"C{i}" for i in range(1, 10)}


def plot_case(
    result: SimulationResult,
    runs: dict[str, ReferenceRun],
    comparison: CaseComparison,
    output_dir: str | Path,
    allowance: ReferenceAllowance | None = None,
) -> list[Path]:
    """Write the overplots of one case; returns the PNG paths.

    Parameters
    ----------
    result
        Our run.
    runs
        The reference tools (:func:`highalpha.validation.nesc.references.load_references`).
    comparison
        Its comparison (gives the reference pair of each variable).
    output_dir
        Folder for ``nesc_<case>_<group>.png`` (created if needed).
    allowance
        The allowance the comparison was made with (``None``: the plain rule); its widened band
        is the one shaded.
    """

    folder = Path(output_dir)
    folder.mkdir(parents=True, exist_ok=True)
    rows = np.rint(result.times / 0.1).astype(np.int64)
    paths = []
    for group, columns in GROUPS.items():
        present = [c for c in columns if c in comparison.variables]
        if not present:
            continue
        figure = Figure(figsize=(4.2 * len(present), 6.5))
        axes = figure.subplots(2, len(present), sharex=True, squeeze=False)
        for k, column in enumerate(present):
            top, bottom = axes[0, k], axes[1, k]
            verdict = comparison.variables[column]
            pair = verdict.tools
            band = band_on_rows(column, result, runs, allowance, pair)
            a = band.a
            floor = floor_for(column)
            # Everything relative to the middle of the plain band (tool a + half the spread).
            middle = 0.5 * (band.plain_low + band.plain_high)
            centre = a + middle
            plain_low = band.plain_low - middle - floor
            plain_high = band.plain_high - middle + floor
            judged_low, judged_high = band.low - middle - floor, band.high - middle + floor
            for tool, run in runs.items():
                if not run.has(column):
                    continue
                values = values_on_rows(run, column, rows)
                colour = _TOOL_COLOURS.get(tool, "grey")
                width = 1.4 if tool in pair else 0.8
                top.plot(result.times, values, color=colour, lw=width, alpha=0.7, label=tool)
                bottom.plot(
                    result.times,
                    wrapped_difference(column, values, centre),
                    color=colour,
                    lw=width,
                    alpha=0.7,
                )
            ours = result.columns[column]
            top.plot(result.times, ours, "k--", lw=1.2, label="highalpha")
            judged = "band + floor" if allowance is None else "band + allowance + floor (judged)"
            bottom.fill_between(
                result.times, judged_low, judged_high, color="#f3d9a6", lw=0, label=judged
            )
            if allowance is not None:
                bottom.fill_between(
                    result.times,
                    plain_low,
                    plain_high,
                    facecolor="none",
                    edgecolor="0.35",
                    hatch="////",
                    lw=0.0,
                    label="plain band + floor",
                )
                bottom.plot(result.times, plain_low, color="0.35", lw=0.5)
                bottom.plot(result.times, plain_high, color="0.35", lw=0.5)
            ours_off = wrapped_difference(column, ours, centre)
            if np.any(band.ours_below > 0) or np.any(band.ours_above > 0):
                bottom.fill_between(
                    result.times,
                    ours_off - band.ours_below,
                    ours_off + band.ours_above,
                    color="0.6",
                    alpha=0.5,
                    lw=0,
                    label="ours over +-1 frame",
                )
            bottom.plot(result.times, ours_off, "k--", lw=1.2)
            # Scale to the judged band and us: an outlier tool must not flatten what is compared.
            extent = np.nanmax(
                np.concatenate([np.abs(judged_low), np.abs(judged_high), np.abs(ours_off)])
            )
            if np.isfinite(extent) and extent > 0:
                bottom.set_ylim(-1.3 * extent, 1.3 * extent)
            status = "pass" if verdict.passed else "FAIL"
            top.set_title(
                f"{column}\n{status}: {verdict.max_error:.3g} (floor {verdict.allowed:g})"
            )
            bottom.set_ylabel(f"minus centre of the sim_{pair[0]}/sim_{pair[-1]} band")
            bottom.set_xlabel("time, s")
            top.grid(True, alpha=0.3)
            bottom.grid(True, alpha=0.3)
        axes[0, 0].legend(fontsize=7, ncol=2)
        axes[1, 0].legend(fontsize=7)
        figure.suptitle(f"NESC case {result.case.name}: {result.case.title}")
        figure.tight_layout()
        path = folder / f"nesc_{result.case.name}_{group}.png"
        figure.savefig(path, dpi=110)
        paths.append(path)
    return paths
