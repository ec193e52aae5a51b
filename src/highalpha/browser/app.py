"""The Panel application of the browser (one per browser tab) and its server.

The server serves the application's page and Panel's and Bokeh's own scripts, nothing else:
no route reads the campaign's or the databases' files, which stay on the server side.
"""

from __future__ import annotations

import asyncio
import socket
import threading
import traceback
from collections.abc import Callable

import numpy as np
import pandas as pd
import panel as pn
from bokeh.server.server import Server
from panel.io.server import get_server

from highalpha.aero import COEFFICIENTS
from highalpha.browser.data import (
    EDIT_KINDS,
    REPLAY_PILOT_SEGMENT_S,
    CampaignData,
    Preview,
    Replays,
    leading_coefficient,
)
from highalpha.browser.views import (
    REPLAY_SHOWN,
    TestPointFigures,
    across_flights,
    replay_figures,
    residual_frame,
)
from highalpha.database import describe_edit
from highalpha.validation.replay import ReplayResult

__all__ = ["BrowserApp", "BrowserServer", "port_free"]

#: Indices of the tabs.
TEST_POINT_TAB, ACROSS_TAB, REPLAY_TAB = 1, 2, 4
#: Width (px) of the campaign table's replay column, filled as points are re-flown.
REPLAY_WIDTH = 420
ROUND = 6  # digits of the numbers shown in tables (the data keep full precision)


class BrowserApp:
    """One session of the browser: the campaign table, a test point, across flights, edits."""

    def __init__(self, data: CampaignData) -> None:
        self.data = data
        self.preview: Preview | None = None
        self.current = data.ids[0]
        table = data.campaign_table()
        self.baseline = table
        widths = _column_widths(table, {"replay": REPLAY_WIDTH})
        self.campaign = pn.widgets.Tabulator(
            table,
            label="campaign",
            css_classes=["campaign-table"],
            show_index=False,
            disabled=True,
            header_filters=True,
            selectable="checkbox",
            pagination=None,
            # every row drawn up to 30 of them; beyond, the table scrolls (rows drawn as seen)
            height=min(70 + 30 * len(table), 970),
            sizing_mode="stretch_width",
            formatters=_number_formatters(table),
            widths=widths,
            layout="fit_columns",  # the widths as given: no cell measured to fit the data
        )
        self.campaign.on_click(self._on_row)
        # test point view
        self.coefficient = pn.widgets.Select(label="coefficient", options=list(COEFFICIENTS))
        self.coefficient.param.watch(lambda _: self._draw(), "value")
        self.previous = pn.widgets.Button(label="< previous", color="default")
        self.next = pn.widgets.Button(label="next >", color="default")
        self.previous.on_click(lambda _: self._step(-1))
        self.next.on_click(lambda _: self._step(+1))
        self.back = pn.widgets.Button(label="campaign", color="light")
        self.back.on_click(lambda _: setattr(self.tabs, "active", 0))
        self.heading = pn.pane.Markdown("", sizing_mode="stretch_width")
        self.figures = TestPointFigures.build(data)
        self.plots = pn.pane.Bokeh(self.figures.layout)
        # across flights
        self.across_coefficient = pn.widgets.Select(label="coefficient", options=list(COEFFICIENTS))
        self.against = pn.widgets.RadioButtonGroup(label="against", options=["alpha", "beta"])
        self.what = pn.widgets.RadioButtonGroup(label="show", options=["flight", "residual"])
        for widget in (self.across_coefficient, self.against, self.what):
            widget.param.watch(lambda _: self._draw_across(), "value")
        self.across = pn.pane.Bokeh(None)
        self.across_note = pn.pane.Markdown("")
        # edit preview
        tables = sorted(data.models[0].database.tables)
        self.edit_table = pn.widgets.Select(label="table", options=tables, value=tables[0])
        self.edit_kind = pn.widgets.Select(label="edit", options=list(EDIT_KINDS))
        self.edit_alpha = pn.widgets.RangeSlider(
            label="alpha, deg", start=-20.0, end=90.0, value=(-20.0, 90.0), step=0.5
        )
        self.edit_beta = pn.widgets.RangeSlider(
            label="beta, deg", start=-30.0, end=30.0, value=(-30.0, 30.0), step=0.5
        )
        self.edit_value = pn.widgets.FloatInput(label="value (offset, -; scale factor)", value=0.0)
        self.edit_button = pn.widgets.Button(label="Preview", color="primary")
        self.edit_button.on_click(lambda _: self._preview())
        self.edit_status = pn.pane.Markdown("", name="edit_status")
        results = residual_frame(self.baseline)
        self.edit_results = pn.widgets.Tabulator(
            results, show_index=False, disabled=True, pagination=None, height=480,
            sizing_mode="stretch_width", header_filters=True,
            formatters=_number_formatters(results),
            widths=_column_widths(results, {"record": widths["record"]}),
            layout="fit_columns",
        )  # fmt: skip
        self.save_name = pn.widgets.TextInput(label="new database folder", placeholder="f16-v2")
        self.save_button = pn.widgets.Button(label="Save as new version", color="success")
        self.save_button.on_click(lambda _: self._save())
        self.save_status = pn.pane.Markdown("")
        # replays
        self.replay_status = pn.pane.Markdown("Open a test point, then this tab re-flies it.")
        self.replay_plots = pn.pane.Bokeh(None)
        self.tabs = pn.Tabs(
            ("Campaign", pn.Column(self._campaign_header(), self.campaign)),
            (
                "Test point",
                pn.Column(
                    pn.Row(self.back, self.previous, self.next, self.coefficient),
                    self.heading,
                    self.plots,
                ),
            ),
            (
                "Across flights",
                pn.Column(
                    pn.Row(self.across_coefficient, self.against, self.what),
                    self.across_note,
                    self.across,
                ),
            ),
            (
                "Edit preview",
                pn.Column(
                    pn.Row(self.edit_table, self.edit_kind, self.edit_value),
                    pn.Row(self.edit_alpha, self.edit_beta),
                    self.edit_button,
                    self.edit_status,
                    self.edit_results,
                    pn.Row(self.save_name, self.save_button),
                    self.save_status,
                ),
            ),
            ("Replays", pn.Column(self.replay_status, self.replay_plots)),
            dynamic=False,
        )
        self.tabs.param.watch(lambda _: self._on_tab(), "active")
        self.campaign.param.watch(lambda _: self._draw_across(), "selection")
        # The hidden tabs are drawn when first shown: the page opens on the campaign table
        # without the browser laying out a test point's traces or every slice across flights.
        self.point_drawn = self.across_drawn = False

    def view(self) -> pn.viewable.Viewable:
        """The page."""
        models = ", ".join(m.name for m in self.data.models)
        return pn.Column(
            pn.pane.Markdown(f"## Campaign browser: {len(self.data.ids)} test points, {models}"),
            self.tabs,
            sizing_mode="stretch_width",
        )

    def _campaign_header(self) -> pn.pane.Markdown:
        failed = "".join(f"\n- {k}: not used ({v})" for k, v in self.data.failed.items())
        return pn.pane.Markdown(
            "Residual RMS (flight minus model) per coefficient and whether its finding is "
            "significant; filter under each header, sort by clicking one, click a row to open "
            "its test point, tick rows to draw them across flights." + failed
        )

    def _on_tab(self) -> None:
        active = self.tabs.active
        if active == TEST_POINT_TAB and not self.point_drawn:
            self.open(self.current)
        elif active == ACROSS_TAB and not self.across_drawn:
            self._draw_across()
        elif active == REPLAY_TAB:
            self._show_replay()

    # -- test point ----------------------------------------------------------------------------
    def _on_row(self, event: object) -> None:
        row = getattr(event, "row", None)
        if row is None:
            return
        self.open(str(self.campaign.value.iloc[int(row)]["record"]))
        self.tabs.active = TEST_POINT_TAB

    def open(self, identifier: str, coefficient: str | None = None) -> None:
        """Show one test point, on the coefficient its finding names unless one is given."""
        self.current = identifier
        chosen = coefficient or leading_coefficient(self.data.result(identifier))
        if self.coefficient.value != chosen:
            self.coefficient.value = chosen  # draws through the watcher
        else:
            self._draw()

    def _step(self, step: int) -> None:
        order = list(self.campaign.current_view["record"])  # as filtered and sorted
        if self.current not in order:
            order = self.data.ids
        k = (order.index(self.current) + step) % len(order) if self.current in order else 0
        self.open(order[k])

    def _draw(self) -> None:
        identifier, c, preview = self.current, self.coefficient.value, self.preview
        self.point_drawn = True
        self._heading()  # first: the browser shows it while the traces arrive
        # The figures are Bokeh models changed directly: under the document's lock (next tick)
        # when called from a widget's callback.
        pn.state.execute(lambda: _held(self.figures.show, self.data, identifier, c, preview))

    def _heading(self) -> None:
        identifier, c = self.current, self.coefficient.value
        record = self.data.result(identifier)
        finding = record.findings.get(c)
        lines = [f"### {identifier}: {c}", finding.sentence() if finding else ""]
        for k, model in enumerate(self.data.models[1:], start=1):
            other = self.data.result(identifier, k).findings.get(c)
            if other is not None:
                lines.append(f"{model.name}: {other.sentence()}")
        if self.preview is not None:
            edited = next(r for r in self.preview.result.records if r.id == identifier)
            if c in edited.findings:
                lines.append(f"edited: {edited.findings[c].sentence()}")
        self.heading.object = "\n\n".join(lines)
        if self.tabs.active == REPLAY_TAB:
            self._show_replay()

    # -- replays -------------------------------------------------------------------------------
    def _show_replay(self) -> None:
        """The current test point's replays when their tab is open: computed once, on a thread
        (a replay takes seconds), then drawn."""
        if self.tabs.active != REPLAY_TAB:
            return
        identifier = self.current
        if identifier in self.data.replays:
            self._draw_replay(identifier, self.data.replays[identifier])
            return
        models = ", ".join(m.name for m in self.data.models)
        self.replay_status.object = (
            f"### {identifier}: replays\n\nRe-flying the recorded pilot inputs through the FCS "
            f"with {models} ({REPLAY_PILOT_SEGMENT_S:g} s segments)..."
        )
        self.replay_plots.object = None
        document = pn.state.curdoc

        def work() -> None:
            replays = self.data.replay(identifier)
            if document is None or document.session_context is None:
                self._draw_replay(identifier, replays)
            else:
                document.add_next_tick_callback(lambda: self._draw_replay(identifier, replays))

        if document is None or document.session_context is None:
            work()
        else:
            threading.Thread(target=work, name=f"replay {identifier}", daemon=True).start()

    def _draw_replay(self, identifier: str, replays: Replays) -> None:
        records = list(self.campaign.value["record"])
        if identifier in records and "replay" in self.campaign.value:
            self.campaign.patch({"replay": [(records.index(identifier), replays.verdict())]})
        if identifier != self.current:
            return  # another point was opened meanwhile; this one stays computed
        if replays.error is not None:
            self.replay_status.object = f"### {identifier}: no replay\n\n{replays.error}"
            return
        lines = [f"### {identifier}: replays (recorded pilot inputs through the FCS)"]
        for result in replays.results:
            lines.append(f"- {result.model} {result.kind}: {replays_line(result)}")
        self.replay_status.object = "\n".join(lines)
        self.replay_plots.object = replay_figures(replays)

    # -- across flights ------------------------------------------------------------------------
    def _draw_across(self) -> None:
        if self.tabs.active != ACROSS_TAB and not self.across_drawn:
            return  # drawn when its tab is first shown
        self.across_drawn = True
        selection = self.campaign.selection
        ids = [str(self.campaign.value.iloc[k]["record"]) for k in selection] or self.data.ids
        self.across.object = across_flights(
            self.data, self.across_coefficient.value, self.against.value, ids, self.what.value,
            on_select=self._brushed,
        )  # fmt: skip
        self.across_note.object = (
            f"{len(ids)} test point(s) ({'ticked' if selection else 'all'}); box-select "
            "slices to pick their test points in the campaign table."
        )

    def _brushed(self, ids: list[str]) -> None:
        records = list(self.campaign.value["record"])
        self.campaign.param.update(selection=[records.index(i) for i in ids if i in records])

    # -- edits -----------------------------------------------------------------------------------
    def _preview(self) -> None:
        try:
            edit = self.data.edit(
                self.edit_table.value,
                self.edit_kind.value,
                float(self.edit_value.value or 0.0),
                {"alpha": self.edit_alpha.value, "beta": self.edit_beta.value},
            )
            self.preview = self.data.preview([edit])
        except ValueError as error:
            self.edit_status.object = f"**Not applied:** {str(error).splitlines()[0]}"
            return
        # The same columns every time: the browser's table takes the new rows without being
        # rebuilt; the campaign table keeps the baseline's figures.
        self.edit_results.value = residual_frame(self.baseline, self.preview)
        entry = self.preview.database.history[-1]["edits"][0]
        self.edit_status.object = (
            f"Preview of {self.preview.database.name} v{self.preview.database.version}: "
            f"{describe_edit(entry)}"
        )
        identifier, c, preview = self.current, self.coefficient.value, self.preview
        pn.state.execute(lambda: _held(self.figures.show_edited, identifier, c, preview))
        self._heading()

    def _save(self) -> None:
        if self.preview is None:
            self.save_status.object = "**Nothing to save:** preview an edit first."
            return
        try:
            path = self.data.save(self.preview, str(self.save_name.value or "").strip())
        except ValueError as error:
            self.save_status.object = f"**Not saved:** {str(error).splitlines()[0]}"
            return
        database = self.preview.database
        self.save_status.object = (
            f"Saved {database.name} v{database.version} (parent v{database.parent['version']})"
            f" to {path.name}"
        )


def _held(change: Callable[..., None], *args: object) -> None:
    # Every change of the figures in one message: the browser applies them together and lays
    # the panels out once (Bokeh sends each property change as a message of its own).
    with pn.io.hold():
        change(*args)


def replays_line(result: ReplayResult) -> str:
    """Inside or outside, and the largest difference of each judged channel in its
    tolerance's units."""
    if result.diverged_at is not None:
        return f"diverged at {result.diverged_at:.2f} s"
    parts = []
    for channel, (label, unit, factor) in REPLAY_SHOWN.items():
        if channel in result.comparison.index:
            row = result.comparison.loc[channel]
            mark = "" if row["passed"] else " (outside)"
            parts.append(
                f"{label} max {row['max_abs_difference'] * factor:.3g} {unit}, tolerance "
                f"{row['tolerance']}{mark}"
            )
    verdict = "inside the tolerances" if result.passed else "outside the tolerances"
    return f"{verdict}: " + "; ".join(parts)


def _number_formatters(table: pd.DataFrame) -> dict[str, dict[str, object]]:
    def digits(name: str) -> int:
        if name.startswith(("alpha", "beta")):
            return 2
        return 3 if name.startswith("Mach") else ROUND

    return {
        name: {"type": "money", "precision": digits(name), "symbol": "", "thousand": ""}
        for name in table.columns
        if table[name].dtype.kind == "f"
    }


#: Column widths (px): per character of a cell and of a (bold) header, the cell's padding and
#: the header's (with its sort arrow).
CELL_PX, HEADER_PX, CELL_PAD_PX, HEADER_PAD_PX = 8, 9, 16, 40


def _column_widths(table: pd.DataFrame, given: dict[str, int] | None = None) -> dict[str, int]:
    """Each column's width from its header and cells as shown.

    With every width given, the browser's table does not measure each cell to fit its columns
    (that measuring was most of the time to the campaign view's first rows).
    """
    formats = _number_formatters(table)
    widths = {}
    for name in table.columns:
        if given and name in given:
            widths[name] = given[name]
            continue
        column = table[name]
        if name in formats:
            digits = int(str(formats[name]["precision"]))
            cells = [f"{v:.{digits}f}" for v in column if np.isfinite(v)]
        elif column.dtype.kind == "b":
            cells = []  # a tick or a cross
        else:
            cells = [str(v) for v in column]
        header = HEADER_PX * len(str(name)) + HEADER_PAD_PX
        widths[name] = max(header, CELL_PX * max(map(len, cells), default=0) + CELL_PAD_PX)
    return widths


def port_free(address: str, port: int) -> bool:
    """True when ``port`` can be bound on ``address`` now."""
    with socket.socket(socket.AF_INET6 if ":" in address else socket.AF_INET) as probe:
        try:
            probe.bind((address, port))
        except OSError:
            return False
    return True


class BrowserServer:
    """The browser served on ``address``:``port`` (0: a free port), in a thread of its own.

    Use as a context manager, or :meth:`start` and :meth:`stop`; :meth:`run` serves in the
    calling thread until interrupted.
    """

    def __init__(self, data: CampaignData, address: str = "127.0.0.1", port: int = 0) -> None:
        self.data = data
        self.address = address
        if port == 0:  # chosen now, so that the address is known before serving
            with socket.socket(socket.AF_INET6 if ":" in address else socket.AF_INET) as probe:
                probe.bind((address, 0))
                port = int(probe.getsockname()[1])
        self.port = port
        self._server: Server | None = None
        self._thread: threading.Thread | None = None
        self._ready = threading.Event()
        self._error: BaseException | None = None

    @property
    def url(self) -> str:
        """The application's address."""
        host = f"[{self.address}]" if ":" in self.address else self.address
        return f"http://{host}:{self.port}/"

    def _make(self) -> Server:
        def page() -> pn.viewable.Viewable:
            return BrowserApp(self.data).view()

        host = f"[{self.address}]" if ":" in self.address else self.address
        origins = [f"{host}:{self.port}"]
        if self.address in ("127.0.0.1", "::1"):
            origins.append(f"localhost:{self.port}")
        return get_server(
            {"/": page},
            port=self.port,
            address=self.address,
            websocket_origin=origins,
            show=False,
            start=False,
            title="highalpha campaign browser",
        )

    def run(self) -> None:
        """Serve in this thread until interrupted."""
        server = self._make()
        self._server = server
        server.start()
        try:
            server.io_loop.start()
        finally:
            server.stop()

    def start(self) -> BrowserServer:
        """Serve in a new thread; returns once the server listens (or raises its error)."""

        def serve() -> None:
            asyncio.set_event_loop(asyncio.new_event_loop())
            try:
                server = self._make()
                self._server = server
                server.start()
            except BaseException as error:
                self._error = error
                self._error_text = traceback.format_exc()
                self._ready.set()
                return
            self._ready.set()
            server.io_loop.start()
            server.stop()
            server.io_loop.close(all_fds=True)

        self._thread = threading.Thread(target=serve, name="highalpha-browser", daemon=True)
        self._thread.start()
        self._ready.wait()
        if self._error is not None:
            raise self._error
        return self

    def stop(self) -> None:
        """Stop the server and its thread."""
        server, thread = self._server, self._thread
        if server is not None and thread is not None and thread.is_alive():
            server.io_loop.add_callback(server.io_loop.stop)
            thread.join(timeout=10)

    def __enter__(self) -> BrowserServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
