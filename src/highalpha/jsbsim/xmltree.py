"""JSBSim XML read into a small element tree that remembers the file and line of every element.

The aircraft importer names the file and line of every element it converts or refuses, which
:mod:`xml.etree.ElementTree` does not keep. This reader builds the tree with expat directly and is
as strict as ``defusedxml``: an entity declaration or an external entity reference is refused, so
a file cannot expand into gigabytes or read other files; nothing is fetched over the network.

``file="..."`` includes (``<aerodynamics file="Aero.xml"/>``, ``<system file=...>``) are resolved
by :func:`resolve_include` the way JSBSim does: relative to the aircraft folder, with ``.xml``
appended when the name has no suffix.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from xml.parsers import expat

__all__ = ["JSBSimXMLError", "XmlNode", "read_xml", "resolve_include"]


class JSBSimXMLError(ValueError):
    """A JSBSim XML file cannot be read or is malformed; the message names the file and line."""


@dataclass(eq=False)
class XmlNode:
    """One XML element: tag, attributes, its own text, children, and where it was read.

    Attributes
    ----------
    tag, attrib
        Element name and attributes.
    text
        The character data directly inside the element (children's text excluded).
    children
        Child elements in document order.
    line
        Line of the start tag in :attr:`file`.
    file
        The file the element was read from.
    label
        How errors and provenance name the file (a path relative to the aircraft folder's
        parent, e.g. ``f16/f16.xml``).
    """

    tag: str
    attrib: dict[str, str]
    line: int
    file: Path
    label: str
    text: str = ""
    children: list[XmlNode] = field(default_factory=list)
    parent: XmlNode | None = None

    def find(self, tag: str) -> XmlNode | None:
        """The first child named ``tag``."""
        return next((c for c in self.children if c.tag == tag), None)

    def findall(self, tag: str) -> list[XmlNode]:
        """Every child named ``tag``."""
        return [c for c in self.children if c.tag == tag]

    def iter(self) -> Iterator[XmlNode]:
        """This element and all its descendants, depth first."""
        yield self
        for child in self.children:
            yield from child.iter()

    def get(self, name: str, default: str = "") -> str:
        """An attribute's value (``default`` when absent)."""
        return self.attrib.get(name, default)

    @property
    def data(self) -> str:
        """The element's own text, stripped."""
        return self.text.strip()

    @property
    def where(self) -> str:
        """``file:line`` of the element, for one-line errors."""
        return f"{self.label}:{self.line}"

    @property
    def path(self) -> str:
        """The element's path from the document root, with names where they identify it.

        ``aerodynamics/axis[DRAG]/function[aero/coefficient/CD0]/product/table``.
        """
        parts = []
        node: XmlNode | None = self
        while node is not None and node.parent is not None:
            name = node.get("name")
            parts.append(f"{node.tag}[{name}]" if name else node.tag)
            node = node.parent
        return "/".join(reversed(parts))


def _refuse_entities(where: str):
    def handler(*_args: object) -> None:
        raise JSBSimXMLError(f"{where}: entity declarations are not allowed in aircraft files")

    return handler


def read_xml(path: str | os.PathLike[str], label: str | None = None) -> XmlNode:
    """Parse a JSBSim XML file into :class:`XmlNode` (line numbers kept, entities refused)."""
    file = Path(path)
    name = label or file.name
    try:
        data = file.read_bytes()
    except OSError as error:
        raise JSBSimXMLError(f"{name}: cannot read ({error.strerror or error})") from None
    parser = expat.ParserCreate()
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    parser.EntityDeclHandler = _refuse_entities(name)
    parser.UnparsedEntityDeclHandler = _refuse_entities(name)
    parser.ExternalEntityRefHandler = _refuse_entities(name)
    stack: list[XmlNode] = []
    roots: list[XmlNode] = []
    texts: list[list[str]] = []

    def start(tag: str, attrib: dict[str, str]) -> None:
        node = XmlNode(
            tag=tag,
            attrib=dict(attrib),
            line=parser.CurrentLineNumber,
            file=file,
            label=name,
            parent=stack[-1] if stack else None,
        )
        if stack:
            stack[-1].children.append(node)
        else:
            roots.append(node)
        stack.append(node)
        texts.append([])

    def end(_tag: str) -> None:
        node = stack.pop()
        node.text = "".join(texts.pop())

    def characters(text: str) -> None:
        if texts:
            texts[-1].append(text)

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = characters
    try:
        parser.Parse(data, True)
    except expat.ExpatError as error:
        raise JSBSimXMLError(
            f"{name}:{error.lineno}: not well-formed XML ({expat.ErrorString(error.code)})"
        ) from None
    if not roots:
        raise JSBSimXMLError(f"{name}: no root element")
    return roots[0]


def resolve_include(
    node: XmlNode, folder: Path, search: Sequence[Path] = (), label_root: Path | None = None
) -> XmlNode:
    """The element itself, or the root of the file its ``file=`` attribute names.

    JSBSim looks the file up relative to the aircraft folder (then the folders in ``search``),
    appending ``.xml`` when the name has no suffix.
    """
    name = node.get("file")
    if not name:
        return node
    candidates = []
    for base in (folder, *search):
        candidates += [base / name, base / f"{name}.xml"]
    for candidate in candidates:
        if candidate.is_file():
            root = label_root or folder.parent
            try:
                label = str(candidate.relative_to(root))
            except ValueError:
                label = candidate.name
            return read_xml(candidate, label)
    raise JSBSimXMLError(f"{node.where}: <{node.tag} file={name!r}>: no such file")
