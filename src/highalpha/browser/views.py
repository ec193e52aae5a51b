"""The Bokeh figures of the browser: the four panels of a test point and the across-flights view.

Every trace has its own data source holding at most :data:`~highalpha.browser.data.MAX_POINTS`
samples; :class:`TestPointFigures` keeps the full arrays on the server and re-decimates the
visible window when the view's time range changes (full resolution once few enough samples
are visible). The crosshair's vertical line is one span shared by the four panels, and a
readout beside them gives every trace's value at the cursor (nearest drawn sample), computed
in the browser.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from bokeh.events import MouseMove
from bokeh.layouts import column, row
from bokeh.models import (
    BoxSelectTool,
    ColumnDataSource,
    CrosshairTool,
    CustomJS,
    Div,
    Legend,
    Range1d,
    Span,
    WheelZoomTool,
)
from bokeh.models.layouts import LayoutDOM
from bokeh.palettes import Category10_10, Category20_20
from bokeh.plotting import figure
from numpy.typing import NDArray

from highalpha.aero import COEFFICIENTS, AeroModel
from highalpha.browser.data import SURFACES, CampaignData, Preview, decimate

__all__ = ["ANGLE_COLOURS", "MODEL_STYLES", "TestPointFigures", "across_flights", "colours"]

#: Line colour and dash of the models overlaid on the flight: baseline, second, edit preview.
MODEL_STYLES = (("#d62728", "solid"), ("#1f77b4", "dashed"), ("#2ca02c", "dotdash"))
ANGLE_COLOURS = {"alpha": "#1f77b4", "beta": "#ff7f0e"}
FRAME_WIDTH = 760
PANEL_HEIGHT = 190
COMPONENTS_SHOWN = 6

_READOUT_JS = """
const x = cb_obj.x;
const lines = [];
for (let k = 0; k < sources.length; k++) {
  const xs = sources[k].data.x, ys = sources[k].data.y;
  if (!xs || xs.length == 0) continue;
  let lo = 0, hi = xs.length - 1;
  while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (xs[mid] < x) lo = mid; else hi = mid; }
  const i = Math.abs(xs[lo] - x) <= Math.abs(xs[hi] - x) ? lo : hi;
  const v = ys[i];
  const text = Number.isFinite(v) ? v.toPrecision(6) : "n/a";
  lines.push(names[k] + " = " + text + " " + units[k] + " @ " + xs[i].toFixed(3) + " s");
}
div.text = "<pre style='font-size:11px'>cursor at " + x.toFixed(3) + " s\\n" + lines.join("\\n")
  + "</pre>";
"""


def colours(names: Sequence[str]) -> dict[str, str]:
    """One colour per name, the same wherever the name appears (names sorted, then cycled)."""
    ordered = sorted(set(names))
    return {n: Category20_20[k % len(Category20_20)] for k, n in enumerate(ordered)}


def component_colours(model: AeroModel) -> dict[str, str]:
    """Each component name of the model (``basic``, ``rotary``, ...) its colour, for every
    coefficient and test point alike."""
    names = [n for c in COEFFICIENTS for n in model.components_of(c)] + ["reference_to_cg"]
    return colours(names)


@dataclass
class _Trace:
    name: str
    unit: str
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    source: ColumnDataSource
    band: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None

    def data(self, window: tuple[float, float] | None) -> dict[str, NDArray[np.float64]]:
        keep = decimate(self.x, self.y, window)
        out = {"x": self.x[keep], "y": self.y[keep]}
        if self.band is not None:
            out |= {"lower": self.band[0][keep], "upper": self.band[1][keep]}
        return out


@dataclass
class TestPointFigures:
    """The four linked panels of one test point and one coefficient, with the readout."""

    identifier: str
    coefficient: str
    layout: LayoutDOM
    traces: list[_Trace]
    zoom_status: Div
    readout: Div
    x_range: Range1d
    redraws: int = 0
    pending: bool = False
    figures: dict[str, figure] = field(default_factory=dict)

    @classmethod
    def build(
        cls,
        data: CampaignData,
        identifier: str,
        coefficient: str,
        preview: Preview | None = None,
    ) -> TestPointFigures:
        """The panels: total against flight with its +-2 sigma band (every model overlaid),
        the baseline's largest components, alpha and beta, the surfaces that moved."""
        c = coefficient
        slices = data.slices(identifier)
        t = slices["time"].to_numpy(float)
        x_range = Range1d(float(t[0]), float(t[-1]), bounds=(float(t[0]), float(t[-1])))
        x_range.name = "x_range"
        vspan = Span(dimension="height", line_dash="dashed", line_color="#555555")
        traces: list[_Trace] = []

        def panel(name: str, y_label: str, x_label: bool = False) -> figure:
            fig = figure(
                name=name,
                x_range=x_range,
                frame_width=FRAME_WIDTH,
                frame_height=PANEL_HEIGHT,
                tools="xpan,xbox_zoom,reset,save",
                toolbar_location="right",
                y_axis_label=y_label,
                x_axis_label="time, s" if x_label else None,
            )
            wheel = WheelZoomTool(dimensions="width")
            fig.add_tools(wheel, CrosshairTool(overlay=vspan, dimensions="height"))
            fig.toolbar.active_scroll = wheel
            fig.add_layout(Legend(label_text_font_size="8pt", click_policy="hide"), "right")
            return fig

        def line(fig: figure, name: str, unit: str, y: NDArray, colour: str, dash: str = "solid",
                 width: float = 1.2) -> _Trace:  # fmt: skip
            trace = _Trace(name, unit, t, np.asarray(y, float), ColumnDataSource())
            trace.source.data = trace.data(None)
            fig.line("x", "y", source=trace.source, color=colour, line_dash=dash,
                     line_width=width, legend_label=name, name=name)  # fmt: skip
            traces.append(trace)
            return trace

        total = panel("tp_total", f"{c}, -")
        valid = slices["valid"].to_numpy(bool)
        flight = np.where(valid, slices[f"flight.{c}"].to_numpy(float), np.nan)
        sigma = slices[f"sigma.{c}"].to_numpy(float)
        band = _Trace(f"flight {c} +-2 sigma", "-", t, flight, ColumnDataSource(),
                      band=(flight - 2 * sigma, flight + 2 * sigma))  # fmt: skip
        band.source.data = band.data(None)
        total.varea("x", "lower", "upper", source=band.source, fill_color="#bbbbbb",
                    fill_alpha=0.5, legend_label="flight +-2 sigma",
                    name="flight band")  # fmt: skip
        line(total, f"flight {c}", "-", flight, "black", width=1.0)
        models = [m.name for m in data.models]  # "f16 v1"
        for k, name in enumerate(models):
            colour, dash = MODEL_STYLES[k]
            line(total, f"model {c} {name}", "-", data.slices(identifier, k)[f"model.{c}"],
                 colour, dash)  # fmt: skip
        if preview is not None:
            edited = next(r for r in preview.result.records if r.id == identifier)
            assert edited.slices is not None
            colour, dash = MODEL_STYLES[2]
            line(total, f"model {c} edited", "-", edited.slices[f"model.{c}"], colour, dash)

        parts = panel("tp_components", f"{c} components, -")
        palette = component_colours(data.models[0])
        prefix = f"model.{c}."
        names = [n for n in slices.columns if n.startswith(prefix)]
        size = {n: float(np.sqrt(np.nanmean(slices[n].to_numpy(float) ** 2))) for n in names}
        for n in sorted((n for n in names if size[n] > 0), key=size.get, reverse=True)[
            :COMPONENTS_SHOWN
        ]:
            component = n[len(prefix) :]
            line(parts, f"{c}.{component}", "-", slices[n], palette.get(component, "#777777"))

        angles = panel("tp_angles", "angle, deg")
        for name, colour in ANGLE_COLOURS.items():
            line(angles, name, "deg", slices[name], colour)

        surfaces = panel("tp_surfaces", "deflection, deg", x_label=True)
        for k, name in enumerate(SURFACES):
            if name in slices and np.nanmax(np.abs(slices[name].to_numpy(float))) > 0:
                line(surfaces, name, "deg", slices[name], Category10_10[k])

        readout = Div(
            name="readout", width=330, text="<pre>readout: move the mouse over a panel</pre>"
        )
        readout_js = CustomJS(
            args={
                "sources": [tr.source for tr in traces],
                "names": [tr.name for tr in traces],
                "units": [tr.unit for tr in traces],
                "div": readout,
            },
            code=_READOUT_JS,
        )
        zoom_status = Div(name="zoom_status", text=_status(traces, None, 0))
        figures = {"tp_total": total, "tp_components": parts, "tp_angles": angles,
                   "tp_surfaces": surfaces}  # fmt: skip
        for fig in figures.values():
            fig.js_on_event(MouseMove, readout_js)
        layout = row(column(*figures.values(), zoom_status), readout)
        self = cls(identifier, c, layout, [band, *traces], zoom_status, readout, x_range,
                   figures=figures)  # fmt: skip
        # the range's own changes (a zoom or pan sets start and end): one redraw per change
        x_range.on_change("start", self._on_range)
        x_range.on_change("end", self._on_range)
        return self

    def retire(self) -> None:
        """Drop the names of the models replaced by a newer view (the browser's document may
        keep them a while; a name finds the current one only)."""
        for model in [*self.figures.values(), self.zoom_status, self.readout, self.x_range]:
            model.name = None

    def _on_range(self, attr: str, old: object, new: object) -> None:
        document = self.x_range.document
        if self.pending or document is None:
            return
        self.pending = True  # start and end arrive together: redraw once, after both

        def later() -> None:
            self.pending = False
            self.redraw((float(self.x_range.start), float(self.x_range.end)))

        document.add_next_tick_callback(later)

    def redraw(self, window: tuple[float, float] | None) -> None:
        """Re-decimate every trace for the visible ``window`` (None: the whole record)."""
        for trace in self.traces:
            trace.source.data = trace.data(window)
        self.redraws += 1
        self.zoom_status.text = _status(self.traces, window, self.redraws)


def _status(traces: Sequence[_Trace], window: tuple[float, float] | None, count: int) -> str:
    drawn = max(len(tr.source.data.get("x", ())) for tr in traces) if traces else 0
    where = "whole record" if window is None else f"{window[0]:.3f}..{window[1]:.3f} s"
    return f"redraw {count}: at most {drawn} points per trace, {where}"


def across_flights(
    data: CampaignData,
    coefficient: str,
    against: str,
    identifiers: Sequence[str],
    what: str = "flight",
    on_select: Callable[[list[str]], None] | None = None,
) -> LayoutDOM:
    """One coefficient against ``alpha`` or ``beta`` at every valid slice of the test points
    named, coloured by test point, over the baseline model's value at the same flown
    conditions (grey); ``what`` ``"residual"`` draws flight minus model instead. Brushing
    (box select) calls ``on_select`` with the test points whose slices are selected."""
    c = coefficient
    fig = figure(
        name="across_flights",
        frame_width=FRAME_WIDTH,
        frame_height=420,
        tools="pan,box_zoom,wheel_zoom,reset,save",
        x_axis_label=f"{against}, deg",
        y_axis_label=f"{c}, -" if what == "flight" else f"flight - model {c}, -",
    )
    select = BoxSelectTool()
    fig.add_tools(select)
    fig.add_layout(Legend(label_text_font_size="8pt", click_policy="hide"), "right")
    palette = colours(data.ids)
    sources: dict[str, ColumnDataSource] = {}
    for identifier in identifiers:
        slices = data.slices(identifier)
        valid = slices["valid"].to_numpy(bool)
        x = slices[against].to_numpy(float)[valid]
        if what == "residual":
            y = slices[f"residual.{c}"].to_numpy(float)[valid]
        else:
            y = slices[f"flight.{c}"].to_numpy(float)[valid]
            model = slices[f"model.{c}"].to_numpy(float)[valid]
            keep = _thin(len(x))
            fig.scatter(x[keep], model[keep], size=2, color="#888888", alpha=0.5,
                        legend_label="model (baseline)", name=f"model {identifier}")  # fmt: skip
        keep = _thin(len(x))
        source = ColumnDataSource({"x": x[keep], "y": y[keep]})
        fig.scatter("x", "y", source=source, size=3, color=palette[identifier],
                    legend_label=identifier, name=identifier)  # fmt: skip
        sources[identifier] = source
    if on_select is not None:

        def selected(attr: str, old: object, new: object) -> None:
            on_select([i for i, s in sources.items() if s.selected.indices])

        for source in sources.values():
            source.selected.on_change("indices", selected)
    return fig


def _thin(n: int, limit: int = 2000) -> slice:
    # A scatter has no order to decimate along; every k-th slice keeps its spread.
    return slice(None, None, max(1, math.ceil(n / limit)))


def residual_frame(preview: Preview, before: pd.DataFrame) -> pd.DataFrame:
    """Residual RMS before and with the edit, per test point and coefficient."""
    after = preview.residuals()
    table = before[["record", *[f"{c} rms" for c in COEFFICIENTS]]].merge(
        after, on="record", suffixes=("", " (edit)")
    )
    return table
