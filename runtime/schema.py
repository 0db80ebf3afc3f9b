"""A small declarative schema for settings, shared by drivers, blocks and the project.

Drivers declare the shape of their YAML settings with these nodes; ``io_config``
checks a YAML document against them and reports every mismatch with file, line and
key path. The runtime only declares; it never parses YAML.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Scalar:
    """A scalar value.

    Parameters
    ----------
    kind
        ``"int"``, ``"float"``, ``"bool"``, ``"str"``, ``"path"`` (a file path, resolved
        against the project file's folder and checked to exist) or ``"any"``.
    default
        Value used when the key is absent (list the key in the parent ``Record``'s
        ``required`` to make it mandatory).
    minimum, maximum
        Inclusive numeric range.
    choices
        Allowed values (strings or numbers).
    doc
        One line for the reference documentation.
    """

    kind: str
    default: Any = None
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[Any, ...] | None = None
    doc: str = ""


@dataclass(frozen=True)
class Record:
    """A mapping with known keys; unknown keys are errors."""

    fields: dict[str, Node]
    required: tuple[str, ...] = ()
    doc: str = ""


@dataclass(frozen=True)
class MapOf:
    """A mapping from free names to values of one schema."""

    value: Node
    min_items: int = 0
    doc: str = ""


@dataclass(frozen=True)
class ListOf:
    """A sequence of values of one schema."""

    item: Node
    min_items: int = 0
    max_items: int | None = None
    doc: str = ""


@dataclass(frozen=True)
class AnyOf:
    """The first alternative that matches (e.g. a number or a list of numbers)."""

    options: tuple[Node, ...] = field(default_factory=tuple)
    doc: str = ""


Node = Scalar | Record | MapOf | ListOf | AnyOf
