"""Carpet plots of a model's coefficients, with the estimated regions marked."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from highalpha.aero.buildup import COEFFICIENTS
from highalpha.aero.model import AeroModel

CONTROLS = {"dh": "stabilator dh", "da": "aileron da", "dr": "rudder dr", "dlef": "LEF dlef"}


def estimated_alpha_bands(model: AeroModel, coefficient: str) -> list[tuple[float, float]]:
    """Alpha bands where the coefficient's basic table is an estimate (from provenance)."""
    table = model.database.tables.get(f"{coefficient}_basic")
    bands = []
    for entry in table.provenance.get("estimated", []) if table else []:
        region = entry.get("region", {})
        if isinstance(region, dict) and "alpha_min" in region:
            bands.append((float(region["alpha_min"]), float(region.get("alpha_max", 90.0))))
    return bands


def carpet_plots(
    model: AeroModel,
    coefficient: str,
    folder: str | Path,
    betas: tuple[float, ...] = (-20.0, -10.0, -5.0, 0.0, 5.0, 10.0, 20.0),
    airspeed: float = 500.0,
) -> list[Path]:
    """Write PNGs: the coefficient against alpha for several beta, and against each control.

    Returns the files written. Shaded bands are alpha regions filled by estimates rather than
    test data; a dashed line marks where the data end.
    """

    if coefficient not in COEFFICIENTS:
        raise ValueError(f"unknown coefficient {coefficient!r} (use {', '.join(COEFFICIENTS)})")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    low, high = model.inputs["alpha"].low, model.inputs["alpha"].high
    alpha = np.linspace(low, high, 681)
    bands = estimated_alpha_bands(model, coefficient)
    written = []

    def mark(axis) -> None:
        for start, stop in bands:
            axis.axvspan(start, stop, color="0.85", zorder=0)
        if bands:
            axis.text(
                0.01,
                0.98,
                "shaded: estimated (no test data)",
                transform=axis.transAxes,
                va="top",
                fontsize=8,
                color="0.4",
            )
        axis.grid(True, alpha=0.3)
        axis.set_xlabel("angle of attack alpha, deg")
        axis.set_ylabel(coefficient)

    figure = Figure(figsize=(8, 5))
    axis = figure.subplots()
    for beta in betas:
        result = model.evaluate(keep="totals", alpha=alpha, beta=beta, V=airspeed)
        axis.plot(alpha, result.total[coefficient], label=f"beta {beta:g} deg")
    mark(axis)
    axis.set_title(f"{model.name}: {coefficient} against alpha (controls neutral)")
    axis.legend(fontsize=8, ncol=2)
    path = folder / f"{coefficient}_alpha_beta.png"
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    written.append(path)

    for control, label in CONTROLS.items():
        if control not in model.inputs:
            continue
        item = model.inputs[control]
        settings = np.linspace(item.low, item.high, 5)
        figure = Figure(figsize=(8, 5))
        axis = figure.subplots()
        for setting in settings:
            result = model.evaluate(keep="totals", alpha=alpha, V=airspeed, **{control: setting})
            axis.plot(alpha, result.total[coefficient], label=f"{control} {setting:g} {item.unit}")
        mark(axis)
        axis.set_title(f"{model.name}: {coefficient} against alpha for {label} (beta 0)")
        axis.legend(fontsize=8)
        path = folder / f"{coefficient}_alpha_{control}.png"
        figure.tight_layout()
        figure.savefig(path, dpi=110)
        written.append(path)
    return written
