"""The campaign browser: a local web application to assess many flight test points quickly.

``highalpha serve CAMPAIGN_DIR... --db DB [--db DB2]`` serves, on 127.0.0.1 by default:

- the **campaign view**: one row per test point (flight, test point, manoeuvre, alpha, beta
  and Mach ranges, residual RMS and significance of the finding per coefficient), filtered
  and sorted by any column; a row opens its test point;
- the **test-point view**: the four panels of the 1997 overplots (total against flight with
  its +-2 sigma band; components; alpha and beta; surfaces) on one time axis with a linked
  crosshair and a readout of every trace at the cursor, opening on the coefficient the
  finding names, with the baseline, the second model and an edit preview overlaid;
- **across flights**: one coefficient (or its residual) against alpha or beta at every slice
  of the chosen test points, coloured by test point, over the model at the flown conditions;
  box-selecting slices selects their test points in the campaign view;
- the **edit preview**: a table, an alpha/beta region and an offset, a scale or a sideslip
  mirror; every test point's residuals and findings recomputed; saved as a new database
  version (never in place) naming the flights; only what the edit changes is recomputed;
- **replays**: a test point's recorded pilot inputs re-flown through the FCS with every model
  (computed when its tab is first opened), alpha, theta, V and p against the recorded ones
  with the qualification tolerances as bands in their own units (deg, kt, deg/s); the
  verdicts fill the campaign table's replay column.

Why Panel with Bokeh: Bokeh links ranges and crosshairs across figures in the browser (no
server round trip to move a cursor), its server runs Python callbacks on range changes (the
server-side decimation of :func:`~highalpha.browser.data.decimate`), Panel's Tabulator widget
filters and sorts a table by any column, and both have a documented path for testing pages
in a headless browser with Playwright (the document model is readable from the page as
``window.Bokeh.documents``).

- :mod:`~highalpha.browser.data`: what is shown, computed on the server (records extracted
  once; Overdrive of every model and edit on those extractions; decimation).
- :mod:`~highalpha.browser.views`: the Bokeh figures.
- :mod:`~highalpha.browser.app`: the Panel application and its server.
"""

from highalpha.browser.app import BrowserApp, BrowserServer, port_free
from highalpha.browser.data import MAX_POINTS, CampaignData, Preview, decimate

__all__ = [
    "MAX_POINTS",
    "BrowserApp",
    "BrowserServer",
    "CampaignData",
    "Preview",
    "decimate",
    "port_free",
]
