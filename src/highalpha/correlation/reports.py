"""Overdrive reports: four-panel overplots (PNG), interactive pages (plotly), campaign summary.

Per coefficient, the campaign's residual by alpha and sideslip bin with the 95 % intervals of
the bin means (:func:`regional_mismatch_figure`). Per test point and coefficient, one figure of
four panels, as the 1997 report's overplots:
model total against the flight-extracted total; the largest model components; alpha and beta;
control surfaces and nozzle. The HTML report has a campaign page (one row per test point, RMS
residual per coefficient and the top attributed component, sortable, linking to each point) and
one interactive page per test point (pick the coefficient, toggle components, zoom in time; the
total with its +-2 sigma band, units on every axis, links to the neighbouring points and back).
"""

from __future__ import annotations

import html
import json
import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from matplotlib.figure import Figure
from plotly.offline import get_plotlyjs
from plotly.subplots import make_subplots

from highalpha.aero import COEFFICIENTS
from highalpha.correlation.comparison import OverdriveResult, RecordResult
from highalpha.correlation.findings import Finding

SURFACES = ("dh", "da", "dr", "dlef", "dsb", "nozzle_pitch", "nozzle_yaw")
MAX_POINTS = 3000  # per trace in the interactive pages


def _largest_components(slices: pd.DataFrame, coefficient: str, count: int = 5) -> list[str]:
    prefix = f"model.{coefficient}."
    names = [c for c in slices.columns if c.startswith(prefix)]
    size = {n: float(np.sqrt(np.nanmean(slices[n].to_numpy() ** 2))) for n in names}
    return sorted(names, key=size.get, reverse=True)[:count]


def four_panel_figure(record: RecordResult, coefficient: str, path: str | Path) -> Path:
    """Write the four-panel overplot of one coefficient of one test point."""

    slices = record.slices
    assert slices is not None
    t = slices["time"].to_numpy()
    figure = Figure(figsize=(10, 11))
    axes = figure.subplots(4, 1, sharex=True)
    flight = slices[f"flight.{coefficient}"].where(slices["valid"])
    sigma = slices[f"sigma.{coefficient}"]
    axes[0].fill_between(
        t, flight - 2 * sigma, flight + 2 * sigma, color="0.85", label="flight +-2 sigma"
    )
    axes[0].plot(t, flight, color="k", lw=1.0, label="flight (extracted)")
    axes[0].plot(t, slices[f"model.{coefficient}"], color="tab:red", lw=1.2, label="model")
    finding = record.findings.get(coefficient)
    title = f"{record.id}: {coefficient}" + (f" - {finding.sentence()}" if finding else "")
    axes[0].set_title(textwrap.fill(title, 130), fontsize=8, loc="left")
    axes[0].set_ylabel(coefficient)
    axes[0].legend(fontsize=7, loc="best")
    for name in _largest_components(slices, coefficient):
        axes[1].plot(t, slices[name], lw=1.0, label=name.split(".", 2)[2])
    axes[1].set_ylabel("components")
    axes[1].legend(fontsize=7, ncol=3, loc="best")
    axes[2].plot(t, slices["alpha"], label="alpha")
    axes[2].plot(t, slices["beta"], label="beta")
    axes[2].set_ylabel("deg")
    axes[2].legend(fontsize=7)
    for name in SURFACES:
        if name in slices and np.nanmax(np.abs(slices[name].to_numpy())) > 0:
            axes[3].plot(t, slices[name], lw=1.0, label=name)
    axes[3].set_ylabel("surfaces, deg")
    axes[3].set_xlabel("time, s")
    axes[3].legend(fontsize=7, ncol=4)
    for axis in axes:
        axis.grid(True, alpha=0.3)
    # Fixed margins: tight_layout took a third of the drawing time of a campaign's report.
    figure.subplots_adjust(left=0.08, right=0.98, bottom=0.05, top=0.95, hspace=0.12)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=100)
    return path


def regional_mismatch_figure(finding: Finding, path: str | Path) -> Path:
    """The campaign's residual of one coefficient by alpha bin, one line per sideslip bin, with
    the 95 % intervals of the bin means (coloured residuals); significant regions shaded."""
    figure = Figure(figsize=(9, 5))
    axis = figure.subplots()
    by_beta: dict[tuple[float, float], list[dict]] = {}
    for entry in finding.bins:
        by_beta.setdefault(tuple(entry["beta"]), []).append(entry)
    for beta, entries in sorted(by_beta.items()):
        entries.sort(key=lambda e: e["alpha"][0])
        centre = np.array([0.5 * (e["alpha"][0] + e["alpha"][1]) for e in entries])
        mean = np.array([e["mean_residual"] for e in entries])
        error = 1.96 * np.array([e["standard_error"] for e in entries])
        axis.errorbar(
            centre + 0.3 * (beta[0] / 10.0), mean, yerr=error, fmt="o-", ms=3, lw=0.8,
            capsize=2, label=f"beta {beta[0]:g}..{beta[1]:g} deg",
        )  # fmt: skip
    for region in finding.regions:
        axis.axvspan(*region.alpha, color="tab:red", alpha=0.08)
    axis.axhline(0.0, color="k", lw=0.8)
    axis.set_xlabel("alpha, deg (bins of 5 deg)")
    axis.set_ylabel(f"flight - model {finding.coefficient}")
    axis.set_title(textwrap.fill(finding.sentence(), 120), fontsize=7, loc="left")
    axis.grid(True, alpha=0.3)
    axis.legend(fontsize=7, ncol=3)
    figure.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=100)
    return path


def _decimate(n: int) -> slice:
    return slice(None, None, max(1, n // MAX_POINTS))


def record_page(
    record: RecordResult,
    path: str | Path,
    previous: str | None = None,
    following: str | None = None,
    index: str | None = None,
) -> Path:
    """Interactive page of one test point: coefficient dropdown, components, time zoom.

    The total is drawn against the flight with its +-2 sigma band, every axis has its unit,
    and ``previous``, ``following`` and ``index`` (links relative to the page, None: none)
    lead to the neighbouring test points and back to the campaign page.
    """

    slices = record.slices
    assert slices is not None
    step = _decimate(len(slices))
    t = slices["time"].to_numpy()[step]
    figure = make_subplots(
        rows=4,
        cols=1,
        shared_xaxes=True,
        vertical_spacing=0.03,
        subplot_titles=("total", "components", "alpha, beta", "surfaces"),
    )
    groups: list[list[int]] = []
    for coefficient in COEFFICIENTS:
        start = len(figure.data)
        flight = slices[f"flight.{coefficient}"].where(slices["valid"]).to_numpy()[step]
        sigma = slices[f"sigma.{coefficient}"].to_numpy()[step]
        figure.add_trace(
            go.Scattergl(x=t, y=flight - 2 * sigma, name="flight -2 sigma", showlegend=False,
                         line={"width": 0}, hoverinfo="skip"),
            row=1,
            col=1,
        )  # fmt: skip
        figure.add_trace(
            go.Scattergl(x=t, y=flight + 2 * sigma, name=f"flight {coefficient} +-2 sigma",
                         fill="tonexty", fillcolor="rgba(150,150,150,0.4)", line={"width": 0},
                         hoverinfo="skip"),
            row=1,
            col=1,
        )  # fmt: skip
        figure.add_trace(
            go.Scattergl(
                x=t, y=flight, name=f"flight {coefficient}", line={"color": "black", "width": 1}
            ),
            row=1,
            col=1,
        )
        figure.add_trace(
            go.Scattergl(
                x=t,
                y=slices[f"model.{coefficient}"].to_numpy()[step],
                name=f"model {coefficient}",
                line={"color": "red"},
            ),
            row=1,
            col=1,
        )
        prefix = f"model.{coefficient}."
        for name in [c for c in slices.columns if c.startswith(prefix)]:
            values = slices[name].to_numpy()
            if np.nanmax(np.abs(values)) == 0:
                continue
            figure.add_trace(
                go.Scattergl(x=t, y=values[step], name=name[len("model.") :], line={"width": 1}),
                row=2,
                col=1,
            )
        groups.append(list(range(start, len(figure.data))))
    shared = len(figure.data)
    for name in ("alpha", "beta"):
        figure.add_trace(
            go.Scattergl(x=t, y=slices[name].to_numpy()[step], name=name), row=3, col=1
        )
    for name in SURFACES:
        if name in slices and np.nanmax(np.abs(slices[name].to_numpy())) > 0:
            figure.add_trace(
                go.Scattergl(x=t, y=slices[name].to_numpy()[step], name=name), row=4, col=1
            )
    n_traces = len(figure.data)
    buttons = []
    for coefficient, members in zip(COEFFICIENTS, groups, strict=True):
        visible = [k in members or k >= shared for k in range(n_traces)]
        finding = record.findings.get(coefficient)
        title = f"{record.id}: {finding.sentence() if finding else coefficient}"
        buttons.append(
            {
                "label": coefficient,
                "method": "update",
                "args": [
                    {"visible": visible},
                    {
                        "title.text": title,
                        "yaxis.title.text": f"{coefficient}, -",
                        "yaxis2.title.text": f"{coefficient} components, -",
                    },
                ],
            }
        )
    for k in range(n_traces):
        figure.data[k].visible = k in groups[0] or k >= shared
    figure.update_layout(
        height=950,
        title={"text": buttons[0]["args"][1]["title.text"], "font": {"size": 12}},
        updatemenus=[{"buttons": buttons, "x": 1.0, "y": 1.08, "xanchor": "right"}],
        legend={"font": {"size": 9}},
    )
    figure.update_xaxes(title_text="time, s", row=4, col=1)
    first = COEFFICIENTS[0]
    figure.update_yaxes(title_text=f"{first}, -", row=1, col=1)
    figure.update_yaxes(title_text=f"{first} components, -", row=2, col=1)
    figure.update_yaxes(title_text="angle, deg", row=3, col=1)
    figure.update_yaxes(title_text="deflection, deg", row=4, col=1)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # plotly.min.js is written once beside the pages, so the report opens offline.
    script = path.parent / "plotly.min.js"
    if not script.exists():
        script.write_text(get_plotlyjs(), encoding="utf-8")
    links = [
        f'<a href="{html.escape(href)}" rel="{rel}">{label}</a>'
        for href, rel, label in (
            (index, "index", "campaign"),
            (previous, "prev", "&lt; previous"),
            (following, "next", "next &gt;"),
        )
        if href is not None
    ]
    path.write_text(
        f"<!doctype html><html><head><meta charset=utf-8><title>{html.escape(record.id)}: "
        'Overdrive</title><script src="plotly.min.js"></script></head><body '
        'style="font-family:sans-serif">'
        f'<nav>{" | ".join(links)}</nav><h1 style="font-size:16px">{html.escape(record.id)}'
        f"</h1>{figure.to_html(include_plotlyjs=False, full_html=False)}</body></html>",
        encoding="utf-8",
    )
    return path


_SORT_SCRIPT = """
<script>
document.querySelectorAll('th').forEach((th, column) => th.addEventListener('click', () => {
  const body = th.closest('table').querySelector('tbody');
  const rows = Array.from(body.rows);
  const ascending = th.dataset.order !== 'asc';
  th.dataset.order = ascending ? 'asc' : 'desc';
  rows.sort((a, b) => {
    const x = a.cells[column].dataset.value ?? a.cells[column].textContent;
    const y = b.cells[column].dataset.value ?? b.cells[column].textContent;
    const nx = parseFloat(x), ny = parseFloat(y);
    const order = (!isNaN(nx) && !isNaN(ny)) ? nx - ny : x.localeCompare(y);
    return ascending ? order : -order;
  });
  rows.forEach(row => body.appendChild(row));
}));
</script>
"""


def write_report(
    result: OverdriveResult, folder: str | Path, png: bool | Sequence[str] = True
) -> Path:
    """Write the whole report into a new folder; returns the campaign page.

    ``png``: four-panel PNGs of every coefficient (True), of the coefficients named, or none
    (False). The interactive page of each test point always has all six.
    """
    drawn = COEFFICIENTS if png is True else tuple(png or ())
    unknown = [c for c in drawn if c not in COEFFICIENTS]
    if unknown:
        raise ValueError(f"unknown coefficient {unknown[0]!r} for the report figures")
    folder = Path(folder)
    if folder.exists() and any(folder.iterdir()):
        raise FileExistsError(f"{folder}: exists and is not empty")
    folder.mkdir(parents=True, exist_ok=True)
    rows = []

    def safe_name(identifier: str) -> str:
        return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in identifier)

    pages = [f"{safe_name(r.id)}.html" for r in result.records if r.ok]
    for record in result.records:
        safe = safe_name(record.id)
        if not record.ok:
            rows.append(
                f"<tr><td>{html.escape(record.id)}</td><td colspan=13>failed: "
                f"{html.escape(record.error or '')}</td></tr>"
            )
            continue
        k = pages.index(f"{safe}.html")
        record_page(
            record,
            folder / "records" / f"{safe}.html",
            previous=pages[k - 1] if k > 0 else None,
            following=pages[k + 1] if k + 1 < len(pages) else None,
            index="../index.html",
        )
        for coefficient in drawn:
            four_panel_figure(record, coefficient, folder / "png" / f"{safe}_{coefficient}.png")
        cells = [f'<td><a href="records/{safe}.html">{html.escape(record.id)}</a></td>']
        for coefficient in COEFFICIENTS:
            finding = record.findings[coefficient]
            mark = " *" if finding.significant else ""
            cells.append(f'<td data-value="{finding.rms:.6g}">{finding.rms:.4f}{mark}</td>')
            cells.append(f"<td>{html.escape(finding.top_component or '')}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    header = "<th>test point</th>" + "".join(
        f"<th>{c} RMS</th><th>{c} top component</th>" for c in COEFFICIENTS
    )
    campaign = "".join(f"<li>{html.escape(f.sentence())}</li>" for f in result.campaign.values())
    regions = ""
    for coefficient in drawn:
        finding = result.campaign.get(coefficient)
        if finding is not None and finding.bins:
            figure = regional_mismatch_figure(
                finding, folder / "png" / f"campaign_{coefficient}_regions.png"
            )
            regions += f'<p><img src="png/{figure.name}" width="760"></p>'

    page = folder / "index.html"
    page.write_text(
        "<!doctype html><meta charset=utf-8><title>Overdrive</title>"
        "<style>body{font-family:sans-serif} td,th{padding:3px 8px;border:1px solid #ccc}"
        "th{cursor:pointer;background:#eee} table{border-collapse:collapse}</style>"
        f"<h1>Overdrive: {html.escape(result.model.name)}</h1>"
        f"<h2>Campaign findings</h2><ul>{campaign}</ul>{regions}"
        "<h2>Test points</h2><p>RMS of flight minus model per coefficient (* significant "
        "finding); click a header to sort, a test point to open it.</p>"
        f"<table><thead><tr>{header}</tr></thead><tbody>{''.join(rows)}</tbody></table>"
        f"{_SORT_SCRIPT}",
        encoding="utf-8",
    )
    (folder / "summary.json").write_text(
        json.dumps(result.summary(), indent=2, default=float) + "\n", encoding="utf-8"
    )
    return page
