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
import panel as pn
from bokeh.core.property.vectorization import value
from bokeh.events import MouseMove
from bokeh.layouts import column, row
from bokeh.models import (
    BoxSelectTool,
    ColumnDataSource,
    CrosshairTool,
    CustomJS,
    GlyphRenderer,
    Legend,
    LegendItem,
    Range1d,
    Span,
    WheelZoomTool,
)
from bokeh.models.layouts import LayoutDOM
from bokeh.palettes import Category10_10, Category20_20
from bokeh.plotting import figure
from numpy.typing import NDArray
from panel.models.markup import HTML

from highalpha.aero import COEFFICIENTS, AeroModel
from highalpha.browser.data import SURFACES, CampaignData, Preview, Replays, decimate
from highalpha.units import DEG_PER_RAD, KT_PER_FT_S
from highalpha.validation.compare import QUALIFICATION_TOLERANCES

__all__ = [
    "ANGLE_COLOURS",
    "MODEL_STYLES",
    "REPLAY_SHOWN",
    "TestPointFigures",
    "across_flights",
    "colours",
    "replay_figures",
]

#: Line colour and dash of the models overlaid on the flight: baseline, second, edit preview.
MODEL_STYLES = (("#d62728", "solid"), ("#1f77b4", "dashed"), ("#2ca02c", "dotdash"))
ANGLE_COLOURS = {"alpha": "#1f77b4", "beta": "#ff7f0e"}
FRAME_WIDTH = 760
PANEL_HEIGHT = 190
COMPONENTS_SHOWN = 6

_READOUT_JS = """
const x = cb_obj.x;
const lines = [];
for (let k = 0; k < renderers.length; k++) {
  const r = renderers[k];
  if (!r.visible) continue;
  const xs = r.data_source.data.x, ys = r.data_source.data.y;
  if (!xs || xs.length == 0) continue;
  let lo = 0, hi = xs.length - 1;
  while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (xs[mid] < x) lo = mid; else hi = mid; }
  const i = Math.abs(xs[lo] - x) <= Math.abs(xs[hi] - x) ? lo : hi;
  const v = ys[i];
  const text = Number.isFinite(v) ? v.toPrecision(6) : "n/a";
  lines.push(r.name + " = " + text + " " + units[k] + " @ " + xs[i].toFixed(3) + " s");
}
div.text = "cursor at " + x.toFixed(3) + " s\\n" + lines.join("\\n");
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
    """One line of a panel (a slot filled by each test point shown, hidden when unused)."""

    unit: str
    source: ColumnDataSource
    renderer: GlyphRenderer
    item: LegendItem
    x: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    y: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    band: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
    #: The span (s) every sample of which the source holds; None when it holds a decimation.
    held: tuple[float, float] | None = None

    def fill(self, name: str, x: NDArray, y: NDArray | None, colour: str | None = None) -> None:
        """Show ``y(x)`` under ``name`` (None: hide the slot); the data are sent by
        :meth:`send`."""
        shown = y is not None
        self.x = np.asarray(x, float) if shown else np.zeros(0)
        self.y = np.asarray(y, float) if shown else np.zeros(0)
        self.held = None
        self.renderer.name = name if shown else None
        self.renderer.visible = shown
        self.item.label = value(name if shown else "")
        self.item.visible = shown
        if colour is not None and hasattr(self.renderer.glyph, "line_color"):
            self.renderer.glyph.line_color = colour

    def send(self, window: tuple[float, float] | None) -> bool:
        """Re-decimate for ``window`` (None: the whole record); False when the source already
        holds every sample of the window (nothing sent)."""
        if not len(self.x):
            if len(self.source.data.get("x", ())):
                self.source.data = {k: np.zeros(0) for k in self.source.data}
            return False
        span = window or (float(self.x[0]), float(self.x[-1]))
        if self.held is not None and self.held[0] <= span[0] and span[1] <= self.held[1]:
            return False
        keep = decimate(self.x, self.y, window)
        out = {"x": self.x[keep], "y": self.y[keep]}
        if self.band is not None:
            out |= {"lower": self.band[0][keep], "upper": self.band[1][keep]}
        full = len(keep) > 0 and int(keep[-1]) - int(keep[0]) + 1 == len(keep)
        self.held = (float(self.x[keep[0]]), float(self.x[keep[-1]])) if full else None
        self.source.data = out
        return True


@dataclass
class TestPointFigures:
    """The four linked panels of a test point and one coefficient, with the readout.

    Built once per page (:meth:`build`); :meth:`show` puts a test point in the same figures by
    replacing the data of their sources, names and labels, so the browser keeps its views.
    """

    __test__ = False  # not a pytest class

    layout: LayoutDOM
    traces: dict[str, list[_Trace]]
    figures: dict[str, figure]
    zoom_status: HTML
    readout: HTML
    x_range: Range1d
    models: list[str]
    identifier: str = ""
    coefficient: str = ""
    redraws: int = 0
    pending: bool = False
    quiet: bool = False

    @classmethod
    def build(cls, data: CampaignData) -> TestPointFigures:
        """The panels with a slot per trace: total against flight with its +-2 sigma band and
        every model (and an edit preview); the largest components; alpha and beta; the
        surfaces."""
        x_range = Range1d(0.0, 1.0, name="x_range")
        vspan = Span(dimension="height", line_dash="dashed", line_color="#555555")
        traces: dict[str, list[_Trace]] = {}
        legends: dict[str, Legend] = {}

        def panel(name: str, x_label: bool = False) -> figure:
            fig = figure(
                name=name,
                x_range=x_range,
                frame_width=FRAME_WIDTH,
                frame_height=PANEL_HEIGHT,
                tools="xpan,xbox_zoom,reset,save",
                toolbar_location="right",
                x_axis_label="time, s" if x_label else None,
            )
            wheel = WheelZoomTool(dimensions="width")
            fig.add_tools(wheel, CrosshairTool(overlay=vspan, dimensions="height"))
            fig.toolbar.active_scroll = wheel
            legends[name] = Legend(label_text_font_size="8pt", click_policy="hide")
            fig.add_layout(legends[name], "right")
            traces[name] = []
            return fig

        def slot(fig: figure, unit: str, colour: str = "#777777", dash: str = "solid",
                 width: float = 1.2) -> _Trace:  # fmt: skip
            source = ColumnDataSource({"x": np.zeros(0), "y": np.zeros(0)})
            renderer = fig.line("x", "y", source=source, color=colour, line_dash=dash,
                                line_width=width, visible=False)  # fmt: skip
            item = LegendItem(label="", renderers=[renderer], visible=False)
            legends[str(fig.name)].items.append(item)
            trace = _Trace(unit, source, renderer, item)
            traces[str(fig.name)].append(trace)
            return trace

        total = panel("tp_total")
        source = ColumnDataSource({k: np.zeros(0) for k in ("x", "y", "lower", "upper")})
        area = total.varea("x", "lower", "upper", source=source, fill_color="#bbbbbb",
                           fill_alpha=0.5, name="flight band")  # fmt: skip
        band_item = LegendItem(label="flight +-2 sigma", renderers=[area])
        legends["tp_total"].items.append(band_item)
        band = _Trace("-", source, area, band_item)
        slot(total, "-", "black", width=1.0)
        models = [m.name for m in data.models]  # "f16 v1"
        for k in range(len(models)):
            slot(total, "-", *MODEL_STYLES[k])
        slot(total, "-", *MODEL_STYLES[2])  # the edit preview
        parts = panel("tp_components")
        for _ in range(COMPONENTS_SHOWN):
            slot(parts, "-")
        angles = panel("tp_angles")
        for name in ANGLE_COLOURS:
            slot(angles, "deg", ANGLE_COLOURS[name])
        angles.yaxis.axis_label = "angle, deg"
        surfaces = panel("tp_surfaces", x_label=True)
        for k in range(len(SURFACES)):
            slot(surfaces, "deg", Category10_10[k])
        surfaces.yaxis.axis_label = "deflection, deg"

        lines = [t for name in traces for t in traces[name]]
        # Panel's HTML model, not Bokeh's Div: a new text replaces the element's content only,
        # where a Div lays out the whole page again (every panel repainted at each mouse move
        # and each zoom's status).
        readout = HTML(
            name="readout",
            width=330,
            height=4 * PANEL_HEIGHT,
            text="readout: move the mouse over a panel",
            # plain text kept as written (the model's text is not escaped HTML, so no tags)
            styles={"white-space": "pre", "font-family": "monospace", "font-size": "11px"},
        )
        readout_js = CustomJS(
            args={"renderers": [t.renderer for t in lines], "units": [t.unit for t in lines],
                  "div": readout},
            code=_READOUT_JS,
        )  # fmt: skip
        zoom_status = HTML(name="zoom_status", text="", width=FRAME_WIDTH, height=22)
        figures = {"tp_total": total, "tp_components": parts, "tp_angles": angles,
                   "tp_surfaces": surfaces}  # fmt: skip
        for fig in figures.values():
            fig.js_on_event(MouseMove, readout_js)
        layout = row(column(*figures.values(), zoom_status), readout)
        traces["band"] = [band]
        self = cls(layout, traces, figures, zoom_status, readout, x_range, models)
        # the range's own changes (a zoom or pan sets start and end): one redraw per change
        x_range.on_change("start", self._on_range)
        x_range.on_change("end", self._on_range)
        for trace in lines:  # a trace shown again from the legend gets the current window
            trace.renderer.on_change("visible", self._on_range)
        return self

    def show(
        self,
        data: CampaignData,
        identifier: str,
        coefficient: str,
        preview: Preview | None = None,
    ) -> None:
        """Put one test point and coefficient in the panels, the whole record in view."""
        c = coefficient
        slices = data.slices(identifier)
        t = slices["time"].to_numpy(float)
        valid = slices["valid"].to_numpy(bool)
        flight = np.where(valid, slices[f"flight.{c}"].to_numpy(float), np.nan)
        sigma = slices[f"sigma.{c}"].to_numpy(float)
        self.quiet = True  # the range set here is no zoom
        try:
            self.x_range.bounds = None
            self.x_range.update(start=float(t[0]), end=float(t[-1]), reset_start=float(t[0]),
                                reset_end=float(t[-1]))  # fmt: skip
            self.x_range.bounds = (float(t[0]), float(t[-1]))
            band = self.traces["band"][0]
            band.x, band.y, band.held = t, flight, None
            band.band = (flight - 2 * sigma, flight + 2 * sigma)
            total = self.traces["tp_total"]
            total[0].fill(f"flight {c}", t, flight)
            for k, name in enumerate(self.models):
                total[1 + k].fill(f"model {c} {name}", t, data.slices(identifier, k)[f"model.{c}"])
            edited = None
            if preview is not None:
                record = next(r for r in preview.result.records if r.id == identifier)
                assert record.slices is not None
                edited = record.slices[f"model.{c}"]
            total[-1].fill(f"model {c} edited", t, edited)

            palette = component_colours(data.models[0])
            prefix = f"model.{c}."
            names = [n for n in slices.columns if n.startswith(prefix)]
            size = {n: float(np.sqrt(np.nanmean(slices[n].to_numpy(float) ** 2))) for n in names}
            shown = sorted((n for n in names if size[n] > 0), key=size.get, reverse=True)
            for k, trace in enumerate(self.traces["tp_components"]):
                if k < len(shown):
                    component = shown[k][len(prefix) :]
                    trace.fill(f"{c}.{component}", t, slices[shown[k]],
                               palette.get(component, "#777777"))  # fmt: skip
                else:
                    trace.fill("", t, None)
            for trace, name in zip(self.traces["tp_angles"], ANGLE_COLOURS, strict=True):
                trace.fill(name, t, slices[name])
            for trace, name in zip(self.traces["tp_surfaces"], SURFACES, strict=True):
                moved = name in slices and np.nanmax(np.abs(slices[name].to_numpy(float))) > 0
                trace.fill(name, t, slices[name] if moved else None)
            self.figures["tp_total"].yaxis.axis_label = f"{c}, -"
            self.figures["tp_components"].yaxis.axis_label = f"{c} components, -"
            self.identifier, self.coefficient = identifier, c
            self.redraws = 0
            self.redraw(None)
        finally:
            self.quiet = False

    def show_edited(self, identifier: str, coefficient: str, preview: Preview | None) -> None:
        """Replace only the edit preview's line of the test point shown."""
        if (identifier, coefficient) != (self.identifier, self.coefficient):
            return
        slot = self.traces["tp_total"][-1]
        edited = None
        if preview is not None:
            record = next(r for r in preview.result.records if r.id == identifier)
            assert record.slices is not None
            edited = record.slices[f"model.{coefficient}"]
        t = self.traces["band"][0].x
        slot.fill(f"model {coefficient} edited", t, edited)
        start, end = float(self.x_range.start), float(self.x_range.end)
        slot.send(None if (start, end) == (float(t[0]), float(t[-1])) else (start, end))

    def _on_range(self, attr: str, old: object, new: object) -> None:
        document = self.x_range.document
        if self.quiet or self.pending or document is None:
            return
        self.pending = True  # start and end arrive together: redraw once, after both

        def later() -> None:
            self.pending = False
            with pn.io.hold(document):  # the traces sent and the status in one message
                self.redraw((float(self.x_range.start), float(self.x_range.end)))

        document.add_next_tick_callback(later)

    def redraw(self, window: tuple[float, float] | None) -> None:
        """Send each visible trace re-decimated for ``window`` (None: the whole record),
        unless its source holds every sample of the window already."""
        sent = 0
        for trace in (t for name in self.traces for t in self.traces[name]):
            if trace.renderer.visible or not len(trace.x):
                sent += trace.send(window)
        self.redraws += 1
        drawn = max(len(t.source.data.get("x", ())) for ts in self.traces.values() for t in ts)
        where = "whole record" if window is None else f"{window[0]:.3f}..{window[1]:.3f} s"
        self.zoom_status.text = (
            f"{self.identifier}, redraw {self.redraws}: at most {drawn} points per trace, {where} "
            f"({sent} trace(s) sent)"
        )


#: The judged replay channels as drawn: label, unit, factor from the history's unit to it
#: (the tolerances' own units: 3 kt, 2 deg/s).
REPLAY_SHOWN = {
    "alpha": ("alpha", "deg", 1.0),
    "theta": ("theta", "deg", 1.0),
    "V": ("V", "kt", KT_PER_FT_S),
    "p": ("p", "deg/s", DEG_PER_RAD),
}


def replay_figures(replays: Replays) -> LayoutDOM:
    """The judged channels of a test point's replays: recorded (black) with the qualification
    tolerance as a band around it, and each model's flown replay, in the tolerance's units."""
    assert replays.flight is not None
    recorded = replays.flight
    t = recorded["time"].to_numpy(float)
    x_range = Range1d(float(t[0]), float(t[-1]), bounds=(float(t[0]), float(t[-1])))
    figures = []
    for k, (channel, (label, unit, factor)) in enumerate(REPLAY_SHOWN.items()):
        tolerance = QUALIFICATION_TOLERANCES[channel]
        reference = recorded[channel].to_numpy(float)
        allowed = tolerance.allowed(reference)
        fig = figure(
            name=f"replay_{channel}", x_range=x_range, frame_width=FRAME_WIDTH,
            frame_height=PANEL_HEIGHT, tools="xpan,xwheel_zoom,xbox_zoom,reset,save",
            y_axis_label=f"{label}, {unit}",
            x_axis_label="time, s" if k == len(REPLAY_SHOWN) - 1 else None,
            title=f"{label}: tolerance {tolerance.describe()}",
        )  # fmt: skip
        fig.add_layout(Legend(label_text_font_size="8pt", click_policy="hide"), "right")
        keep = decimate(t, reference)
        band = ColumnDataSource({
            "x": t[keep], "lower": (reference - allowed)[keep] * factor,
            "upper": (reference + allowed)[keep] * factor,
        })  # fmt: skip
        fig.varea("x", "lower", "upper", source=band, fill_color="#bbbbbb", fill_alpha=0.5,
                  legend_label=f"recorded {tolerance.describe()}",
                  name=f"tolerance {channel}")  # fmt: skip
        fig.line(t[keep], reference[keep] * factor, color="black", line_width=1.0,
                 legend_label="recorded", name=f"recorded {channel}")  # fmt: skip
        for m, result in enumerate(replays.results):
            flown_t = result.frame["time"].to_numpy(float)
            flown = result.frame[channel].to_numpy(float)
            keep = decimate(flown_t, flown)
            colour, dash = MODEL_STYLES[m % len(MODEL_STYLES)]
            fig.line(flown_t[keep], flown[keep] * factor, color=colour, line_dash=dash,
                     legend_label=f"{result.model} {result.kind}",
                     name=f"flown {channel} {result.model}")  # fmt: skip
        figures.append(fig)
    return column(*figures, name="replays")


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


def residual_frame(before: pd.DataFrame, preview: Preview | None = None) -> pd.DataFrame:
    """Per test point and coefficient: residual RMS before (``before`` is the campaign
    table) and with the edit, and the edit's significance; the same columns, no rows, without
    a preview."""
    rms = [f"{c} rms" for c in COEFFICIENTS]
    if preview is None:
        columns = {"record": pd.Series(dtype=object)} | {k: pd.Series(dtype=float) for k in rms}
        for c in COEFFICIENTS:
            columns[f"{c} rms (edit)"] = pd.Series(dtype=float)
            columns[f"{c} sig (edit)"] = pd.Series(dtype=bool)
        return pd.DataFrame(columns)
    after = preview.residuals().rename(columns=lambda k: k if k == "record" else f"{k} (edit)")
    return before[["record", *rms]].merge(after, on="record")
