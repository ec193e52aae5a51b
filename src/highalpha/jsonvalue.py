"""The one type of a JSON-like document: what the project reads from and writes to JSON and YAML.

``JsonValue`` is a JSON value (RFC 8259): a string, a number, a boolean, null, a list of values
or an object mapping strings to values. Manifests, build-up definitions, provenance, edit records,
aircraft files, campaign descriptions and every ``summary()``/``to_dict()`` report are such
documents. The alias lives on the ground floor, next to :mod:`highalpha.units`, because every room
reads or writes these documents and a room may import only rooms below it.

The containers are the read-only protocols ``Sequence`` and ``Mapping`` because they are
covariant: a ``dict[str, float]`` or a ``list[str]`` is a ``JsonValue`` (``dict`` and ``list``
are invariant and would refuse them). Annotate a document built in place as
``dict[str, JsonValue]`` and one that is only read as ``Mapping[str, JsonValue]``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TypeAlias

__all__ = ["JsonValue"]

#: A JSON value: scalars, lists of values and objects of values (recursive).
JsonValue: TypeAlias = (
    "str | int | float | bool | Sequence[JsonValue] | Mapping[str, JsonValue] | None"
)
