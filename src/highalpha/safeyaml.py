"""Hand-written YAML read safely: no object construction, bounded alias expansion, short echoes.

``yaml.safe_load`` constructs no objects, but an alias bomb (anchors referring to anchors, a few
hundred bytes) stands for billions of nodes: harmless while shared, but anything that walks or
prints the document (a validation message echoing a value) expands it. :func:`load_yaml_text`
counts the nodes the document stands for, with each alias expanded, and refuses more than
:data:`MAX_NODES`; :func:`brief` is the repr that error messages use for a value read from a
file, cut to a few dozen characters.
"""

from __future__ import annotations

import reprlib

import yaml

__all__ = ["MAX_NODES", "brief", "load_yaml_text"]

#: Largest number of nodes a document may stand for with its aliases expanded.
MAX_NODES = 1_000_000

_BRIEF = reprlib.Repr()
_BRIEF.maxstring = 60
_BRIEF.maxother = 60
_BRIEF.maxlist = _BRIEF.maxtuple = _BRIEF.maxdict = _BRIEF.maxset = 6
_BRIEF.maxlevel = 3


def brief(value: object) -> str:
    """A short repr of ``value`` for an error message (nested and long values cut with ...)."""
    return _BRIEF.repr(value)


def _expanded_size(root: yaml.Node) -> int:
    """Nodes of the document with every alias expanded (memoised: linear in the node graph)."""
    sizes: dict[int, int] = {}
    order: list[yaml.Node] = []
    stack = [root]
    seen: set[int] = set()
    while stack:  # iterative post-order (deep nesting must not exhaust the Python stack)
        node = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        order.append(node)
        if isinstance(node, yaml.SequenceNode):
            stack.extend(node.value)
        elif isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                stack.extend((key, value))
    for node in reversed(order):
        if isinstance(node, yaml.SequenceNode):
            size = 1 + sum(sizes.get(id(child), 1) for child in node.value)
        elif isinstance(node, yaml.MappingNode):
            size = 1 + sum(sizes.get(id(k), 1) + sizes.get(id(v), 1) for k, v in node.value)
        else:
            size = 1
        sizes[id(node)] = min(size, MAX_NODES + 1)
    return sizes[id(root)]


def load_yaml_text(text: str, where: str, error: type[ValueError] = ValueError) -> object:
    """Parse YAML text safely; every problem is one ``error`` line naming ``where``.

    Raises
    ------
    error
        Not valid YAML, or a document standing for more than :data:`MAX_NODES` nodes.
    """
    try:
        loader = yaml.SafeLoader(text)
        try:
            node = loader.get_single_node()
            if node is None:
                return None
            if _expanded_size(node) > MAX_NODES:
                raise error(
                    f"{where}: refused: the YAML's aliases expand to more than {MAX_NODES:,} "
                    "nodes (an alias bomb?)"
                )
            return loader.construct_document(node)
        finally:
            loader.dispose()
    except yaml.YAMLError as failure:
        first = str(failure).splitlines()[0] if str(failure) else type(failure).__name__
        raise error(f"{where}: not valid YAML ({first[:200]})") from None
    except RecursionError:
        raise error(f"{where}: refused: the YAML is nested too deeply") from None
