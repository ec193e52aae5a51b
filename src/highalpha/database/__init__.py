"""Databases: versioned folders of readable tables with provenance, their format, and edits."""

from highalpha.database.database import (
    Database,
    bundled_databases,
    load_database,
    resolve_database,
)
from highalpha.database.edits import (
    Edit,
    EditError,
    TableChange,
    apply_edits,
    describe_edit,
    diff_databases,
    edited_values,
    load_edits,
    region_weights,
    save_edits,
)
from highalpha.database.files import DatabaseError

__all__ = [
    "Database",
    "DatabaseError",
    "Edit",
    "EditError",
    "TableChange",
    "apply_edits",
    "bundled_databases",
    "describe_edit",
    "diff_databases",
    "edited_values",
    "load_database",
    "load_edits",
    "region_weights",
    "resolve_database",
    "save_edits",
]
