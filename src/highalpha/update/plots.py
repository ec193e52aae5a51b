"""Before/after figures of a database change (the 1997 report's Figure 9 style)."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from highalpha.aero.model import AeroModel


def plot_before_after(
    before: AeroModel,
    after: AeroModel,
    coefficient: str,
    path: str | Path,
    betas: tuple[float, ...] = (-10.0, -5.0, 0.0, 5.0, 10.0),
    alpha_range: tuple[float, float] = (-20.0, 90.0),
    component: str | None = None,
    **inputs: float,
) -> Path:
    """Original (dashed) and modified (solid) coefficient against alpha for several beta."""

    alpha = np.linspace(*alpha_range, 441)
    figure = Figure(figsize=(8, 5))
    axis = figure.subplots()
    colors = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    inputs.setdefault("V", 500.0)
    for k, beta in enumerate(betas):
        color = colors[k % len(colors)]
        for model, style, label in ((before, "--", "original"), (after, "-", "modified")):
            result = model.evaluate(alpha=alpha, beta=beta, **inputs)
            values = (
                result.components[coefficient][component]
                if component
                else result.total[coefficient]
            )
            axis.plot(alpha, values, style, color=color, label=f"{label}, beta {beta:g} deg")
    axis.set_xlabel("angle of attack alpha, deg")
    name = f"{coefficient}.{component}" if component else coefficient
    axis.set_ylabel(name)
    axis.set_title(f"{name}: {before.name} (dashed) and {after.name} (solid)")
    axis.grid(True, alpha=0.3)
    axis.legend(fontsize=7, ncol=2)
    figure.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    return path
