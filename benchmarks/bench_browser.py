"""Campaign browser in headless chromium on the bundled campaign: first campaign view, opening
a test point, a zoom redraw, an edit preview of every test point.

Goals: test point open <= 1 s, zoom redraw <= 300 ms, edit preview of every point <= 2 s.
Each figure is the median of a few rounds, measured from the browser's action to the page
showing its result; the last line is JSON with the figures and their ratios to the goals.

Needs the serve and dev extras (panel, tsdownsample, playwright) and /usr/bin/chromium.
"""

from __future__ import annotations

import json
import statistics
import tempfile
import time
from pathlib import Path

from playwright.sync_api import Page, sync_playwright

import highalpha
from highalpha.aero import load_model
from highalpha.browser import BrowserServer, CampaignData
from highalpha.cli.correlation import read_records
from highalpha.cli.serve import find_records

CAMPAIGN = Path(highalpha.__file__).parent / "data" / "campaigns" / "vista_demo"
GOALS = {"test_point_open_s": 1.0, "zoom_redraw_s": 0.3, "edit_preview_s": 2.0}
LAUNCH = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
ROUNDS = 5

TEXT_OF = """(start) => { for (const m of Bokeh.documents[0]._all_models.values())
  if (typeof m.text === 'string' && m.text.includes(start)) return m.text; return null; }"""


def wait_text(page: Page, start: str, timeout: float = 60_000) -> None:
    page.wait_for_function(f"({TEXT_OF})({json.dumps(start)}) !== null", timeout=timeout)


def set_widget(page: Page, title: str, value: object) -> None:
    page.evaluate(
        """([title, value]) => { for (const m of Bokeh.documents[0]._all_models.values())
             if (m.title === title && 'value' in m) m.value = value; }""",
        [title, value],
    )


def main() -> None:
    t0 = time.perf_counter()
    loaded = read_records(find_records([CAMPAIGN]), None)
    with tempfile.TemporaryDirectory() as save_dir:
        data = CampaignData.load(loaded, [load_model("f16")], save_dir)
        start_s = time.perf_counter() - t0
        print(f"records read, extracted and run through Overdrive: {start_s:.2f} s")
        with BrowserServer(data) as server, sync_playwright() as p:
            browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=LAUNCH)
            page = browser.new_page(viewport={"width": 1700, "height": 1400})
            t = time.perf_counter()
            page.goto(server.url)
            page.wait_for_selector(".tabulator-row", timeout=120_000)
            first_view = time.perf_counter() - t
            print(f"first campaign view: {first_view:.3f} s")
            opens = []
            cells = page.locator(
                ".campaign-table .tabulator-row .tabulator-cell[tabulator-field='record']"
            )
            for k in range(ROUNDS):
                page.locator(".bk-tab", has_text="Campaign").click()
                cell = cells.nth(2 * k + 1)
                identifier = cell.inner_text().strip()
                t = time.perf_counter()
                cell.click()
                wait_text(page, f"{identifier}: ")  # the heading
                wait_text(page, f"{identifier}, redraw 1:")  # its traces, sent with the status
                page.wait_for_function(
                    "() => { const v = Bokeh.index.query_one(v => v.model.name === "
                    "'tp_surfaces'); return v != null && v.model.renderers.length > 0; }"
                )
                opens.append(time.perf_counter() - t)
            print(f"test point open: {[round(x, 3) for x in opens]} s")
            zooms = []
            box = page.evaluate(
                """() => { const v = Bokeh.index.query_one(v => v.model.name === 'tp_total');
                   const b = v.canvas_view.el.getBoundingClientRect();
                   return [b.left + v.frame.bbox.hcenter, b.top + v.frame.bbox.vcenter]; }"""
            )
            page.mouse.move(*box)
            for k in range(ROUNDS):
                t = time.perf_counter()
                page.mouse.wheel(0, -120)
                wait_text(page, f"redraw {k + 1}:")
                zooms.append(time.perf_counter() - t)
            print(f"zoom redraw: {[round(x, 3) for x in zooms]} s")
            page.locator(".bk-tab", has_text="Edit preview").click()
            set_widget(page, "table", "CZ_basic")
            set_widget(page, "edit", "offset")
            set_widget(page, "alpha, deg", [22.5, 50.0])
            previews = []
            for k in range(ROUNDS):
                # A new offset each round: a status text equal to the last one would not be
                # sent again, so each round waits for its own edit's description.
                value = round(0.25 + 0.01 * k, 2)
                set_widget(page, "value (offset, -; scale factor)", value)
                t = time.perf_counter()
                page.get_by_role("button", name="Preview", exact=True).click()
                wait_text(page, f"add {value:g} to CZ_basic")
                previews.append(time.perf_counter() - t)
            print(f"edit preview of {len(data.ids)} points: {[round(x, 3) for x in previews]} s")
            browser.close()
    figures = {
        "points": len(data.ids),
        "startup_s": start_s,
        "first_campaign_view_s": first_view,
        "test_point_open_s": statistics.median(opens),
        "zoom_redraw_s": statistics.median(zooms),
        "edit_preview_s": statistics.median(previews),
    }
    ratios = {f"{k}_vs_goal": figures[k] / goal for k, goal in GOALS.items()}
    print(json.dumps({"benchmark": "browser", **figures, **ratios, "goals": GOALS}))


if __name__ == "__main__":
    main()
