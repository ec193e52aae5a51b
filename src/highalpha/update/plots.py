"""Figures of a database change: the fitted table with its 95 % band, and the coefficient before
and after against alpha and against beta (the 1997 report's Figures 5 and 9 style)."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from highalpha.aero.model import AeroModel
from highalpha.update.fit import Z95, TableFit


def _save(figure: Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    return path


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
    return _save(figure, path)


def plot_before_after_beta(
    before: AeroModel,
    after: AeroModel,
    coefficient: str,
    path: str | Path,
    alphas: tuple[float, ...] = (20.0, 30.0, 35.0, 40.0, 45.0),
    beta_range: tuple[float, float] = (-30.0, 30.0),
    **inputs: float,
) -> Path:
    """Original (dashed) and modified (solid) coefficient against beta for several alpha."""
    beta = np.linspace(*beta_range, 241)
    figure = Figure(figsize=(8, 5))
    axis = figure.subplots()
    colors = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    inputs.setdefault("V", 500.0)
    for k, alpha in enumerate(alphas):
        color = colors[k % len(colors)]
        for model, style, label in ((before, "--", "original"), (after, "-", "modified")):
            values = model.evaluate(alpha=alpha, beta=beta, **inputs).total[coefficient]
            axis.plot(beta, values, style, color=color, label=f"{label}, alpha {alpha:g} deg")
    axis.set_xlabel("sideslip beta, deg")
    axis.set_ylabel(coefficient)
    axis.set_title(f"{coefficient}: {before.name} (dashed) and {after.name} (solid)")
    axis.grid(True, alpha=0.3)
    axis.legend(fontsize=7, ncol=2)
    return _save(figure, path)


def _slice(fit: TableFit, keep: str) -> tuple[int, dict[str, int]]:
    """The axis ``keep`` and, for the other axes, the breakpoint with the most changed cells
    (most determined ones when nothing changed)."""
    names = [name for name, _ in fit.axes]
    axis = names.index(keep)
    mask = fit.changed if fit.changed.any() else fit.determined
    chosen = {}
    for other, name in enumerate(names):
        if other == axis:
            continue
        counts = np.moveaxis(mask, other, 0).reshape(mask.shape[other], -1).sum(axis=1)
        chosen[name] = int(np.argmax(counts))
    return axis, chosen


def plot_fitted_table(
    fit: TableFit, model: AeroModel, path: str | Path, against: str = "alpha"
) -> Path:
    """The fitted table against ``alpha`` (or ``beta``) on one line of the others' breakpoints:
    original values (dashed), fitted (solid, the changed cells marked), and the 95 % band of the
    estimate (coloured residuals) at every determined cell."""
    table = model.database.tables[fit.table]
    if against not in table.variables:
        raise ValueError(f"table {fit.table!r} has no {against!r} axis")
    axis, chosen = _slice(fit, against)
    index: list[int | slice] = [slice(None)] * table.ndim
    names = [name for name, _ in fit.axes]
    for name, i in chosen.items():
        index[names.index(name)] = i
    where = tuple(index)
    x = fit.axes[axis][1]
    original = table.values[where]
    estimate = original + fit.estimate[where]
    sigma = fit.sigma[where]
    determined = fit.determined[where]
    changed = fit.changed[where]
    figure = Figure(figsize=(8, 5))
    plot = figure.subplots()
    plot.plot(x, original, "--", color="0.4", label="original")
    plot.plot(x, original + fit.delta[where], "-", color="tab:red", label="fitted (applied)")
    band = np.where(determined, sigma, np.nan)
    plot.fill_between(
        x,
        estimate - Z95 * band,
        estimate + Z95 * band,
        color="tab:red",
        alpha=0.2,
        label="95 % interval of the estimate (determined cells)",
    )
    plot.plot(x[changed], (original + fit.delta[where])[changed], "o", color="tab:red", ms=4)
    others = ", ".join(
        f"{name} {fit.axes[names.index(name)][1][i]:g}" for name, i in chosen.items()
    )
    plot.set_xlabel(f"{against}, deg")
    plot.set_ylabel(fit.table)
    plot.set_title(f"{fit.table} at {others}: {int(fit.changed.sum())} cells changed", fontsize=9)
    plot.grid(True, alpha=0.3)
    plot.legend(fontsize=7)
    return _save(figure, path)
