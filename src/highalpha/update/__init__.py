"""Database updates from flight: corrections to table values fitted from residuals, and figures.

The edits themselves (reviewable, recorded changes that make a new database version) are
:mod:`highalpha.database.edits`.
"""

from highalpha.update.fit import FitError, TableFit, fit_corrections, fit_edits

__all__ = ["FitError", "TableFit", "fit_corrections", "fit_edits"]
