"""Strip charts of simulation histories (matplotlib, Agg backend: no display needed)."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from highalpha.sim.history import History

__all__ = ["DEFAULT_STRIPS", "strip_chart"]

#: Default strips: (title, [(channel, scale, label)]); rates shown in deg/s.
DEFAULT_STRIPS: tuple[tuple[str, tuple[tuple[str, float, str], ...]], ...] = (
    ("alpha, beta [deg]", (("alpha", 1.0, "alpha"), ("beta", 1.0, "beta"))),
    ("airspeed [KTAS], Mach x 100", (("vtas_kt", 1.0, "KTAS"), ("mach", 100.0, "Mach x100"))),
    ("altitude [ft]", (("altitude", 1.0, "altitude"),)),
    ("load factor [g]", (("nz", 1.0, "nz"), ("ny", 1.0, "ny"))),
    (
        "body rates [deg/s]",
        (
            ("p", math.degrees(1.0), "p"),
            ("q", math.degrees(1.0), "q"),
            ("r", math.degrees(1.0), "r"),
        ),
    ),
    ("attitude [deg]", (("phi", 1.0, "phi"), ("theta", 1.0, "theta"))),
    (
        "surfaces [deg]",
        (("dh", 1.0, "dh"), ("da", 1.0, "da"), ("dr", 1.0, "dr"), ("dlef", 1.0, "dlef")),
    ),
    (
        "pilot [lbf], throttle x 100",
        (
            ("pitch_force", 1.0, "pitch"),
            ("roll_force", 1.0, "roll"),
            ("pedal_force", 1.0, "pedal"),
            ("throttle", 100.0, "thr x100"),
        ),
    ),
    ("thrust [klbf]", (("thrust", 1e-3, "thrust"),)),
)


def strip_chart(
    histories: History | Sequence[History],
    path: str | os.PathLike[str],
    labels: Sequence[str] | None = None,
    title: str = "",
    strips: Sequence[tuple[str, Sequence[tuple[str, float, str]]]] = DEFAULT_STRIPS,
) -> Path:
    """Write a strip chart PNG of one or more histories (overlaid) and return its path."""

    runs = [histories] if isinstance(histories, History) else list(histories)
    labels = list(labels) if labels is not None else [f"run {i + 1}" for i in range(len(runs))]
    present = [s for s in strips if any(c in runs[0].frame.columns for c, _, _ in s[1])]
    figure = Figure(figsize=(10, 1.9 * len(present) + 0.8))
    axes = figure.subplots(len(present), 1, sharex=True, squeeze=False)
    styles = ("-", "--", ":", "-.")
    for axis, (strip_title, channels) in zip(axes[:, 0], present, strict=True):
        for run_index, (run, label) in enumerate(zip(runs, labels, strict=True)):
            frame = run.frame
            for channel, scale, name in channels:
                if channel not in frame.columns:
                    continue
                values = frame[channel].to_numpy(dtype=float) * scale
                if not np.isfinite(values).any():
                    continue
                text = name if len(runs) == 1 else f"{name} ({label})"
                axis.plot(
                    frame["time"], values, styles[run_index % len(styles)], lw=1.0, label=text
                )
        axis.set_ylabel(strip_title, fontsize=8)
        axis.grid(True, lw=0.3)
        axis.legend(fontsize=7, loc="upper right", ncol=4)
        axis.tick_params(labelsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        figure.suptitle(title, fontsize=10)
    figure.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    return path
