"""Exceptions of the DAVE-ML reader and exporter, and how the reader's messages name where."""

from __future__ import annotations

__all__ = ["DaveMLError", "DaveMLExportError", "where"]


class DaveMLError(ValueError):
    """A DAVE-ML file or in-memory model is malformed, hostile, or cannot be evaluated.

    The message is one line: ``<file>: <element id="...">: what is wrong``.

    Attributes
    ----------
    source
        The file (or other source name) the problem is in.
    element
        The DAVE-ML element concerned, e.g. ``variableDef``; empty if not known.
    ident
        The element's identifier (varID, gtID, bpID, utID or name), or ``None``.
    """

    def __init__(
        self,
        message: str,
        source: str = "",
        element: str = "",
        ident: str | None = None,
        attribute: str | None = None,
    ) -> None:
        self.source = source
        self.element = element
        self.ident = ident
        self.detail = message
        parts = [p for p in (source, where(element, ident, attribute)) if p]
        # One line, always: embedded newlines (e.g. from an XML parser) are folded.
        text = ": ".join([*parts, message])
        super().__init__(" ".join(text.split()))


class DaveMLExportError(ValueError):
    """The database cannot be exported (or the target exists); one line naming the problem."""


#: The attribute that identifies each kind of element in messages.
_ID_ATTRIBUTE = {
    "variableDef": "varID",
    "breakpointDef": "bpID",
    "griddedTableDef": "gtID",
    "griddedTableRef": "gtID",
    "ungriddedTableDef": "utID",
    "ungriddedTableRef": "utID",
    "bpRef": "bpID",
    "independentVarRef": "varID",
    "independentVarPts": "varID",
    "dependentVarRef": "varID",
    "dependentVarPts": "varID",
    "reference": "refID",
    "modificationRecord": "modID",
    "provenance": "provID",
    "provenanceRef": "provID",
}


def where(element: str, ident: str | None = None, attribute: str | None = None) -> str:
    """Render an element and its identifier the way messages show them.

    ``where("griddedTableDef", "CX")`` gives ``<griddedTableDef gtID="CX">``; the attribute is
    the element's identifying one unless given; ``where("!ENTITY", "lol")`` gives
    ``<!ENTITY lol>`` (DTD declarations have no attributes).
    """
    if not element:
        return ""
    if ident is None:
        return f"<{element}>"
    if element.startswith("!"):
        return f"<{element} {ident}>"
    attribute = attribute or _ID_ATTRIBUTE.get(element, "name")
    return f'<{element} {attribute}="{ident}">'
