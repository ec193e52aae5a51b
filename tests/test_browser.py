"""The campaign browser in a real browser (Playwright driving Debian's chromium).

The server runs in-process on 127.0.0.1 on a free port on a thread, on the bundled campaign
with the ``f16`` model and the campaign's truth database as the second one; the numbers read
from the page are compared with Overdrive run from Python.
"""

from __future__ import annotations

import hashlib
import http.client
import inspect
import re
import shutil
import socket
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import highalpha
from highalpha.aero import AeroModel, load_model
from highalpha.cli import app
from highalpha.cli.common import PREFIX
from highalpha.cli.correlation import read_records
from highalpha.cli.serve import find_records, serve
from highalpha.correlation import overdrive
from highalpha.database import Database, Edit, apply_edits, resolve_database
from highalpha.synthetic import load_test_point
from highalpha.synthetic.replays import replay_source
from highalpha.validation.replay import ReplayResult, replay_flight

CHROMIUM = Path("/usr/bin/chromium")
try:
    from playwright.sync_api import Page, expect, sync_playwright
except ImportError:  # pragma: no cover - the dev extra installs it
    sync_playwright = None
browser_missing = pytest.mark.skipif(
    sync_playwright is None or not CHROMIUM.exists(),
    reason="needs playwright (dev extra) and Debian's chromium at /usr/bin/chromium",
)
pn = pytest.importorskip("panel", reason="the browser needs panel (serve extra)")

from highalpha.browser import MAX_POINTS, BrowserServer, CampaignData, decimate  # noqa: E402
from highalpha.browser.views import TestPointFigures  # noqa: E402

CAMPAIGN = Path(highalpha.__file__).parent / "data" / "campaigns" / "vista_demo"
TRUTH = CAMPAIGN / "truth_database"
LAUNCH = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
#: The edit tried in the page: the truth's normal force is 0.25 lower between 22.5 and 50 deg
#: alpha (CZ positive down), so this offset removes most of the CZ residual there.
#: The campaign table (the edit preview's results are another table).
TABLE = ".campaign-table"
EDIT = {"table": "CZ_basic", "kind": "add", "alpha": (22.5, 50.0), "value": 0.25}


def folder_hash(folder: Path) -> str:
    digest = hashlib.sha256()
    for path in sorted(folder.rglob("*")):
        if path.is_file():
            digest.update(str(path.relative_to(folder)).encode() + path.read_bytes())
    return digest.hexdigest()


@pytest.fixture(scope="module")
def save_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("saved")


@pytest.fixture(scope="module")
def data(save_dir: Path) -> CampaignData:
    loaded = read_records(find_records([CAMPAIGN]), None)
    return CampaignData.load(loaded, [load_model("f16"), load_model(TRUTH)], save_dir)


@pytest.fixture(scope="module")
def f16() -> AeroModel:
    """The baseline loaded for the tests' own Overdrive runs (not the browser's copy)."""
    return load_model("f16")


@pytest.fixture(scope="module")
def server(data: CampaignData) -> Iterator[BrowserServer]:
    with BrowserServer(data) as running:  # stops (and joins its thread) at the module's end
        yield running


@pytest.fixture(scope="module")
def page(server: BrowserServer) -> Iterator[Page]:
    if sync_playwright is None or not CHROMIUM.exists():
        pytest.skip("needs playwright (dev extra) and Debian's chromium at /usr/bin/chromium")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=LAUNCH)
        page = browser.new_page(viewport={"width": 1700, "height": 1400})
        page.goto(server.url)
        page.wait_for_selector(".tabulator-row", timeout=60_000)
        yield page
        browser.close()


def rows(page: Page, field: str) -> list[str]:
    """The cells of one column of the campaign table, in the order shown."""
    cells = page.locator(f"{TABLE} .tabulator-row .tabulator-cell[tabulator-field='{field}']")
    return [t.strip() for t in cells.all_inner_texts()]


def model_by(page: Page, test: str) -> object:
    return page.evaluate(
        f"() => {{ for (const m of Bokeh.documents[0]._all_models.values()) if ({test}) "
        "return true; return false; }"
    )


def set_widget(page: Page, title: str, value: object) -> None:
    """Set a widget's value through Bokeh's document model (synchronised to the server)."""
    found = page.evaluate(
        """([title, value]) => {
          for (const m of Bokeh.documents[0]._all_models.values())
            if (m.title === title && 'value' in m) { m.value = value; return true; }
          return false; }""",
        [title, value],
    )
    assert found, title


def html_text(page: Page, start: str) -> str:
    page.wait_for_function(
        """(start) => { for (const m of Bokeh.documents[0]._all_models.values())
             if (typeof m.text === 'string' && m.text.includes(start)) return true;
           return false; }""",
        arg=start,
        timeout=30_000,
    )
    return page.evaluate(
        """(start) => { for (const m of Bokeh.documents[0]._all_models.values())
             if (typeof m.text === 'string' && m.text.includes(start)) return m.text; }""",
        start,
    )


@browser_missing
def test_campaign_filter_sort_open_and_readout(
    page: Page, data: CampaignData, f16: AeroModel
) -> None:
    table = data.campaign_table()
    assert sorted(rows(page, "record")) == sorted(data.ids) and len(data.ids) == 24
    # filter: the flight column, in its header filter
    field = page.locator(
        f"{TABLE} .tabulator-col[tabulator-field='flight'] .tabulator-header-filter input"
    )
    field.press_sequentially("F04")  # the header filter acts on key presses
    f04 = table[table["flight"] == "F04"]
    expect(page.locator(f"{TABLE} .tabulator-row")).to_have_count(len(f04), timeout=10_000)
    assert sorted(rows(page, "record")) == sorted(f04["record"])
    # sort by the CZ residual RMS, ascending then descending
    header = page.locator(f"{TABLE} .tabulator-col[tabulator-field='CZ rms'] .tabulator-col-title")
    header.click()
    page.wait_for_timeout(300)
    ascending = list(f04.sort_values("CZ rms")["record"])
    if rows(page, "record") != ascending:  # the first click may sort descending
        header.click()
        page.wait_for_timeout(300)
    assert rows(page, "record") == ascending
    # a row opens its test point, on the coefficient its finding names
    chosen = ascending[-1]
    page.locator(f"{TABLE} .tabulator-row .tabulator-cell[tabulator-field='record']").last.click()
    coefficient = str(table.set_index("record").loc[chosen, "finding"])
    html_text(page, f"{chosen}: {coefficient}")  # the heading, then the traces with the status
    html_text(page, f"{chosen}, redraw 1:")
    names = page.evaluate(
        """() => { const out = {}; const d = Bokeh.documents[0];
           for (const n of ['tp_total', 'tp_components', 'tp_angles', 'tp_surfaces']) {
             const f = d.get_model_by_name(n);
             out[n] = {renderers: f.renderers.filter(r => r.visible).map(r => r.name),
                       y: f.left[0].axis_label, x: f.below[0].axis_label}; }
           return out; }"""
    )
    assert names["tp_total"]["renderers"] == [
        "flight band",
        f"flight {coefficient}",
        f"model {coefficient} f16 v1",
        f"model {coefficient} f16 v1-vista-truth",
    ]
    assert names["tp_total"]["y"] == f"{coefficient}, -"
    assert names["tp_angles"]["renderers"] == ["alpha", "beta"]
    assert names["tp_angles"]["y"] == "angle, deg"
    assert names["tp_surfaces"]["y"] == "deflection, deg"
    assert names["tp_surfaces"]["x"] == "time, s"
    assert names["tp_components"]["y"] == f"{coefficient} components, -"
    assert all(r.startswith(f"{coefficient}.") for r in names["tp_components"]["renderers"])
    # the crosshair at the middle of the record: the readout against Overdrive from Python
    path = next(p for p in find_records([CAMPAIGN]) if p.parts[-3:-1] == tuple(chosen.split("/")))
    reference = overdrive(read_records([path], None), f16, workers=1).records[0].slices
    t = reference["time"].to_numpy()
    target = float(t[len(t) // 2])
    x, y = page.evaluate(
        """(t) => { const v = Bokeh.index.query_one(v => v.model.name === 'tp_total');
           const box = v.canvas_view.el.getBoundingClientRect();
           return [box.left + v.frame.x_scale.compute(t), box.top + v.frame.bbox.vcenter]; }""",
        target,
    )
    page.mouse.move(x - 20, y)
    page.mouse.move(x, y)
    text = html_text(page, "cursor at ")
    lines = dict(re.findall(r"^(.+?) = (\S+ \S+ @ \S+) s$", text, flags=re.M))
    for name, column in (
        (f"flight {coefficient}", f"flight.{coefficient}"),
        (f"model {coefficient} f16 v1", f"model.{coefficient}"),
        ("alpha", "alpha"),
        ("beta", "beta"),
    ):
        value, _unit, _at, when = lines[name].split()
        k = int(np.argmin(np.abs(t - float(when))))
        assert abs(t[k] - float(when)) < 5e-4  # the readout prints the time to 1 ms
        assert abs(float(when) - target) < 0.1  # within a few pixels of the cursor (0.04 s/px)
        expected = reference[column].to_numpy()[k]
        # six significant digits printed: half a unit of the sixth digit
        assert abs(float(value) - expected) <= 5e-6 * abs(expected) + 1e-12, (name, value)


@browser_missing
def test_edit_preview_and_save(
    page: Page, data: CampaignData, save_dir: Path, f16: AeroModel
) -> None:
    page.locator(".bk-tab", has_text="Edit preview").click()
    set_widget(page, "table", EDIT["table"])
    set_widget(page, "edit", "offset")
    set_widget(page, "value (offset, -; scale factor)", EDIT["value"])
    set_widget(page, "alpha, deg", list(EDIT["alpha"]))
    page.get_by_role("button", name="Preview").click()
    html_text(page, "Preview of f16 v2")
    shown = page.evaluate(
        """() => { for (const m of Bokeh.documents[0]._all_models.values())
             if (m.type === 'ColumnDataSource') {
               const d = m.data instanceof Map ? Object.fromEntries(m.data) : m.data;
               if ('CZ rms (edit)' in d && !('manoeuvre' in d))
                 return {record: Array.from(d['record']), after: Array.from(d['CZ rms (edit)']),
                         before: Array.from(d['CZ rms'])}; } }"""
    )
    # Overdrive from Python on the database edited the same way, for points inside and
    # outside the region (each point's residuals depend on that point alone)
    chosen = ["F01/TP01", "F03/TP01", "F04/TP01", "F05/TP01"]
    paths = [p for p in find_records([CAMPAIGN]) if "/".join(p.parts[-3:-1]) in chosen]
    edit = Edit("add", EDIT["table"], {"alpha": EDIT["alpha"]}, EDIT["value"])
    expected_database = apply_edits(f16.database, [edit], "x")
    edited = overdrive(read_records(paths, None), AeroModel(expected_database), workers=1)
    after = dict(zip(shown["record"], shown["after"], strict=True))
    before = dict(zip(shown["record"], shown["before"], strict=True))
    for record in edited.records:
        expected = record.findings["CZ"].rms
        # the same arithmetic on the same extraction: equal to rounding
        assert after[record.id] == pytest.approx(expected, rel=1e-9), record.id
    assert after["F04/TP01"] < 0.5 * before["F04/TP01"]  # the edit removes most of the error
    assert after["F01/TP01"] == pytest.approx(before["F01/TP01"], rel=1e-9)  # alpha < 10 deg
    # save: a new version beside, the original untouched
    original = resolve_database("f16")
    hash_before = folder_hash(original)
    set_widget(page, "new database folder", "f16-edited")
    page.get_by_role("button", name="Save as new version").click()
    html_text(page, "Saved f16 v2")
    saved = Database.load(save_dir / "f16-edited")
    assert saved.version == "2" and saved.parent["version"] == "1"
    assert saved.parent["digest"] == f16.database.digest
    assert sorted(saved.history[-1]["edits"][0]["flights"]) == sorted(data.ids)
    assert np.array_equal(
        saved.tables["CZ_basic"].values, expected_database.tables["CZ_basic"].values
    )
    assert folder_hash(original) == hash_before
    # the same name again is refused, nothing overwritten
    page.get_by_role("button", name="Save as new version").click()
    html_text(page, "Not saved")


@browser_missing
def test_replays_tab_draws_the_tolerances_as_bands(page: Page, data: CampaignData) -> None:
    page.locator(".bk-tab", has_text="Replays").click()
    # the point being re-flown in the page (the status names it at once)
    identifier = re.search(r"([A-Z0-9]+/[A-Z0-9]+): replays", html_text(page, ": replays"))[1]

    def fly_from_python() -> list[ReplayResult]:
        point = load_test_point(CAMPAIGN / identifier)
        # the truth as shipped beside the campaign (replay_source checks its digest against
        # the one the point was flown with); the browser builds its own
        flight = replay_source(point, load_model(TRUTH), pilot_segment_s=10.0)
        return replay_flight(flight, {m.name: m for m in data.models}, pilot_segment_s=10.0,
                             kinds=("pilot",))  # fmt: skip

    # flown from Python while the page's replay runs (the wait is the page's own)
    with ThreadPoolExecutor(1) as pool:
        reference = pool.submit(fly_from_python)
        html_text(page, f"{identifier}: replays (recorded")
        flown = reference.result()
    page.wait_for_function(
        "() => Bokeh.documents[0].get_model_by_name('tolerance p') != null", timeout=60_000
    )
    drawn = page.evaluate(
        """() => { const d = Bokeh.documents[0]; const out = {};
           for (const c of ['alpha', 'theta', 'V', 'p']) {
             const get = (r) => { const m = d.get_model_by_name(r).data_source.data;
               return m instanceof Map ? Object.fromEntries(m) : m; };
             const band = get('tolerance ' + c), line = get('recorded ' + c);
             out[c] = {lower: Array.from(band.lower), upper: Array.from(band.upper),
                       recorded: Array.from(line.y),
                       label: d.get_model_by_name('replay_' + c).left[0].axis_label}; }
           return out; }"""
    )
    # the qualification table (validation.compare): alpha and theta +-1.5 deg, V +-3 kt,
    # p +-10 % or +-2 deg/s (the larger), drawn in those units around the recorded channel
    for channel, unit, half in (("alpha", "deg", 1.5), ("theta", "deg", 1.5), ("V", "kt", 3.0)):
        lower, upper = np.array(drawn[channel]["lower"]), np.array(drawn[channel]["upper"])
        assert drawn[channel]["label"] == f"{channel}, {unit}"
        # (x + h) - (x - h) in floating point: rounding of values up to 600 kt
        assert np.allclose((upper - lower) / 2, half, rtol=0, atol=1e-9)
        assert np.allclose((upper + lower) / 2, drawn[channel]["recorded"], rtol=0, atol=1e-9)
    p = np.array(drawn["p"]["recorded"])
    lower, upper = np.array(drawn["p"]["lower"]), np.array(drawn["p"]["upper"])
    assert drawn["p"]["label"] == "p, deg/s"
    assert np.allclose((upper - lower) / 2, np.maximum(2.0, 0.10 * np.abs(p)), rtol=0, atol=1e-9)
    # the verdicts, in the campaign table too, against the replays flown from Python
    for result in flown:
        outcome = "inside" if result.passed else "outside (" + ", ".join(result.failing) + ")"
        assert f"{result.model} pilot: {outcome}" in data.replays[identifier].verdict()
    page.locator(".bk-tab", has_text="Campaign").click()
    field = page.locator(
        f"{TABLE} .tabulator-col[tabulator-field='flight'] .tabulator-header-filter input"
    )
    field.fill("")
    field.press_sequentially(identifier.split("/")[0])
    cell = page.locator(f"{TABLE} .tabulator-row", has_text=identifier).locator(
        ".tabulator-cell[tabulator-field='replay']"
    )
    expect(cell).to_have_text(data.replays[identifier].verdict(), timeout=10_000)


def raw_get(port: int, target: str) -> tuple[int, bytes]:
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    connection.putrequest("GET", target, skip_accept_encoding=True)
    connection.endheaders()
    response = connection.getresponse()
    return response.status, response.read()


def test_server_serves_no_file_outside_its_own(server: BrowserServer) -> None:
    status, _ = raw_get(server.port, "/static/js/bokeh.min.js")
    assert status == 200  # the server's own scripts are served: the refusals below mean it
    for target in (
        "/..%2f..%2fetc/passwd",
        "/../../etc/passwd",
        "/static/..%2f..%2f..%2f..%2f..%2fetc/passwd",
        "/static/../../../../../../etc/passwd",
        "/static/extensions/panel/..%2f..%2f..%2f..%2f..%2f..%2fetc/passwd",
        "/static/extensions/panel/../../../../../../../etc/passwd",
        "/F01/TP01/record.parquet",
        "/F01/TP01/record.parquet.yaml",
        "/f16/manifest.json",
        "/favicon.ico/..%2f..%2fetc/passwd",
    ):
        status, body = raw_get(server.port, target)
        assert status in (403, 404), (target, status)
        assert b"root:" not in body and b"channels:" not in body


def test_binds_localhost_only_by_default(server: BrowserServer) -> None:
    assert inspect.signature(serve).parameters["address"].default == "127.0.0.1"
    assert inspect.signature(BrowserServer).parameters["address"].default == "127.0.0.1"
    listening = set()
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        local, state = line.split()[1], line.split()[3]
        address, port = local.split(":")
        if state == "0A" and int(port, 16) == server.port:  # 0A: LISTEN
            listening.add(socket.inet_ntoa(bytes.fromhex(address)[::-1]))
    assert listening == {"127.0.0.1"}


def test_decimation_keeps_extremes_and_full_resolution_zoomed_in() -> None:
    rng = np.random.default_rng(18)
    x = np.linspace(0.0, 2000.0, 400_001)
    y = np.sin(x / 7.0) + 0.1 * rng.standard_normal(len(x))
    y[123_457] = 9.0  # a spike LTTB alone could step over: the min-max preselection keeps it
    keep = decimate(x, y)
    assert len(keep) <= 2000 and np.all(np.diff(keep) > 0)
    assert 123_457 in keep and int(np.argmin(y)) in keep
    window = decimate(x, y, (100.0, 105.0))  # 1,001 samples inside: every one, and the edges
    assert np.array_equal(window, np.arange(19_999, 21_002))


def test_zoom_sends_nothing_the_sources_already_hold(data: CampaignData) -> None:
    figures = TestPointFigures.build(data)
    identifier = "F04/TP01"
    figures.show(data, identifier, "CZ")
    slices = data.slices(identifier)
    t = slices["time"].to_numpy()
    assert len(t) <= MAX_POINTS  # a bundled record fits whole: held at full resolution
    shown = [tr for ts in figures.traces.values() for tr in ts if tr.renderer.visible]
    assert f"({len(shown)} trace(s) sent)" in figures.zoom_status.text
    flight = figures.traces["tp_total"][0]  # the flight's line
    assert np.array_equal(flight.source.data["x"], t)
    figures.redraw((float(t[300]), float(t[400])))
    assert "(0 trace(s) sent)" in figures.zoom_status.text
    # what the browser holds is still every sample of the window
    assert np.array_equal(flight.source.data["y"], np.where(slices["valid"], slices["flight.CZ"],
                                                           np.nan), equal_nan=True)  # fmt: skip


def run_serve(arguments: list[str]) -> tuple[int, str]:
    result = CliRunner().invoke(app, ["serve", *arguments])
    return result.exit_code, result.stderr


def test_cli_errors_are_one_line(tmp_path: Path) -> None:
    record = tmp_path / "campaign" / "TP01"
    record.mkdir(parents=True)
    for name in ("record.parquet", "record.parquet.yaml"):
        shutil.copy(CAMPAIGN / "F01" / "TP01" / name, record / name)
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        code, err = run_serve([str(tmp_path / "campaign"), "--port", str(busy.getsockname()[1])])
    assert code == 1 and err.startswith(PREFIX) and "in use" in err and err.count("\n") == 1
    (tmp_path / "empty").mkdir()
    code, err = run_serve([str(tmp_path / "empty"), "--port", "0"])
    assert code == 1 and "no flight records" in err and err.count("\n") == 1
    broken = tmp_path / "broken"
    shutil.copytree(TRUTH, broken)
    table = next((broken / "tables").glob("*.json"))
    table.write_text(table.read_text().replace("0", "1", 1))
    code, err = run_serve([str(tmp_path / "campaign"), "--db", str(broken), "--port", "0"])
    assert code == 1 and err.startswith(PREFIX) and "hash" in err.lower(), err
    assert err.count("\n") == 1
