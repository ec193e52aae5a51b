"""Checked access to DAVE-ML elements: the content model of DAVEfunc.dtd, required attributes,
single children, numbers; every failure a :class:`~highalpha.daveml.errors.DaveMLError` naming
the file and the element."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np

from highalpha.daveml.errors import DaveMLError

__all__ = ["CHILDREN", "ElementReader", "element_children", "local_name"]

#: Elements each DAVE-ML element may contain (DAVEfunc.dtd 2.0, plus deprecated 1.x names).
CHILDREN: dict[str, frozenset[str]] = {
    "DAVEfunc": frozenset(
        (
            "fileHeader",
            "variableDef",
            "breakpointDef",
            "griddedTableDef",
            "ungriddedTableDef",
            "function",
            "checkData",
        )
    ),
    "fileHeader": frozenset(
        (
            "author",
            "creationDate",
            "fileCreationDate",
            "fileVersion",
            "description",
            "reference",
            "modificationRecord",
            "provenance",
        )
    ),
    "author": frozenset(("address", "contactInfo")),
    "reference": frozenset(("description",)),
    "modificationRecord": frozenset(("author", "description", "extraDocRef")),
    "provenance": frozenset(
        (
            "author",
            "creationDate",
            "functionCreationDate",
            "documentRef",
            "modificationRef",
            "description",
        )
    ),
    "variableDef": frozenset(
        (
            "description",
            "provenance",
            "provenanceRef",
            "calculation",
            "isInput",
            "isControl",
            "isDisturbance",
            "isState",
            "isStateDeriv",
            "isOutput",
            "isStdAIAA",
            "uncertainty",
        )
    ),
    "breakpointDef": frozenset(("description", "bpVals")),
    "griddedTableDef": frozenset(
        (
            "description",
            "provenance",
            "provenanceRef",
            "breakpointRefs",
            "uncertainty",
            "dataTable",
            "confidenceBound",
        )
    ),
    "ungriddedTableDef": frozenset(
        (
            "description",
            "provenance",
            "provenanceRef",
            "uncertainty",
            "dataPoint",
            "confidenceBound",
        )
    ),
    "breakpointRefs": frozenset(("bpRef",)),
    "function": frozenset(
        (
            "description",
            "provenance",
            "provenanceRef",
            "independentVarPts",
            "dependentVarPts",
            "independentVarRef",
            "dependentVarRef",
            "functionDefn",
        )
    ),
    "functionDefn": frozenset(
        (
            "griddedTableRef",
            "griddedTableDef",
            "griddedTable",
            "ungriddedTableRef",
            "ungriddedTableDef",
            "ungriddedTable",
        )
    ),
    "checkData": frozenset(("provenance", "provenanceRef", "staticShot")),
    "staticShot": frozenset(
        (
            "description",
            "provenance",
            "provenanceRef",
            "checkInputs",
            "internalValues",
            "checkOutputs",
        )
    ),
    "checkInputs": frozenset(("signal",)),
    "internalValues": frozenset(("signal",)),
    "checkOutputs": frozenset(("signal",)),
    "signal": frozenset(("signalName", "signalUnits", "varID", "signalID", "signalValue", "tol")),
    "uncertainty": frozenset(("normalPDF", "uniformPDF")),
    "normalPDF": frozenset(("bounds", "correlatesWith", "correlation")),
    "uniformPDF": frozenset(("bounds",)),
    "bounds": frozenset(("dataTable", "variableRef")),
}
CHILDREN["griddedTable"] = CHILDREN["griddedTableDef"]
CHILDREN["ungriddedTable"] = CHILDREN["ungriddedTableDef"]

_NUMBER_SEPARATORS = re.compile(r"[\s,]+")


def local_name(tag: object) -> str:
    """An element tag without its namespace (``""`` for comments and processing instructions)."""
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else ""


def element_children(element: ET.Element) -> list[ET.Element]:
    """The child elements (not comments or processing instructions)."""
    return [child for child in element if isinstance(child.tag, str)]


class ElementReader:
    """Checked element access for one file: its name in every error message, its notes."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.notes: list[str] = []

    def fail(
        self, message: str, element: str, ident: str | None = None, attribute: str | None = None
    ) -> DaveMLError:
        return DaveMLError(message, self.source, element, ident, attribute)

    def identifier(self, element: ET.Element, attribute: str, fallback: str | None = None) -> str:
        """The element's required ID attribute; a message naming it by name if it is missing."""
        value = element.get(attribute)
        if value is None or not value.strip():
            owner = local_name(element.tag)
            name = element.get("name") or None
            if name is None and fallback:
                message = f"<{owner}> is missing required attribute {attribute!r}"
                raise self.fail(message, "function", fallback)
            message = f"missing required attribute {attribute!r}"
            raise self.fail(message, owner, name, "name" if name else None)
        return value.strip()

    def check_children(
        self, element: ET.Element, owner: str, ident: str | None
    ) -> list[ET.Element]:
        tag = local_name(element.tag)
        allowed = CHILDREN.get(tag, frozenset())
        children = element_children(element)
        for child in children:
            name = local_name(child.tag)
            if name not in allowed:
                expected = ", ".join(sorted(allowed)) or "nothing"
                raise self.fail(
                    f"unexpected <{name}> in <{tag}> (allowed: {expected})", owner, ident
                )
        return children

    def require(self, element: ET.Element, attribute: str, owner: str, ident: str | None) -> str:
        value = element.get(attribute)
        if value is None or not value.strip():
            raise self.fail(
                f"<{local_name(element.tag)}> is missing required attribute {attribute!r}",
                owner,
                ident,
            )
        return value.strip()

    def single(
        self, children: list[ET.Element], name: str, owner: str, ident: str | None, required: bool
    ) -> ET.Element | None:
        found = [c for c in children if local_name(c.tag) == name]
        if len(found) > 1:
            raise self.fail(f"more than one <{name}>", owner, ident)
        if required and not found:
            raise self.fail(f"missing required <{name}>", owner, ident)
        return found[0] if found else None

    def number(self, text: str | None, what: str, owner: str, ident: str | None) -> float:
        try:
            return float((text or "").strip())
        except ValueError:
            raise self.fail(f"{what} {text!r} is not a number", owner, ident) from None

    def optional_number(
        self, text: str | None, what: str, owner: str, ident: str | None
    ) -> float | None:
        if text is None or not text.strip():
            return None
        return self.number(text, what, owner, ident)

    def numbers(self, element: ET.Element, owner: str, ident: str | None) -> np.ndarray:
        """Comma- or whitespace-separated numbers; comments inside are skipped by the parser."""
        if element_children(element):
            name = local_name(element_children(element)[0].tag)
            raise self.fail(f"unexpected <{name}> in <{local_name(element.tag)}>", owner, ident)
        tokens = [t for t in _NUMBER_SEPARATORS.split("".join(element.itertext())) if t]
        values = np.empty(len(tokens))
        for i, token in enumerate(tokens):
            try:
                values[i] = float(token)
            except ValueError:
                raise self.fail(
                    f"<{local_name(element.tag)}> value {i + 1} ({token!r}) is not a number",
                    owner,
                    ident,
                ) from None
        return values

    @staticmethod
    def text(element: ET.Element | None) -> str | None:
        if element is None:
            return None
        return "".join(element.itertext()).strip()

    def note(self, text: str) -> None:
        if text not in self.notes:
            self.notes.append(text)
