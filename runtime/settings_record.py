"""Typed settings declared once: a frozen dataclass whose fields carry their schema nodes.

A driver's settings are a YAML mapping checked against a :class:`runtime.schema.Record`
and then used as typed values. Declaring each setting once, as a dataclass field made
by :func:`setting`, gives both: :func:`record_schema` builds the ``Record`` from the
fields (in declaration order), and :func:`bind` makes the dataclass from the resolved
mapping (defaults already filled in by :func:`runtime.drivers.settings_resolver.resolve_settings`),
converting each value to its field's annotated type.

Example::

    @dataclass(frozen=True)
    class BusSettings:
        channel: str = setting(Scalar("str", default="can0", doc="python-can channel"))
        bitrate: int = setting(Scalar("int", default=500_000, minimum=10_000))

    BUS_SCHEMA = record_schema(BusSettings, doc="the bus")
    bus = bind(BusSettings, resolve_settings(BUS_SCHEMA, {"bitrate": 250_000}))
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from enum import Enum
from pathlib import Path
from typing import Any, TypeVar

from runtime.schema import Node, Record, Scalar

_SCHEMA = "settings_record.schema"
_BOUND = "settings_record.bound"
_KEY = "settings_record.key"
_REQUIRED = "settings_record.required"

T = TypeVar("T")


def setting(node: Node, *, key: str | None = None, bound: bool = True,
            default: Any = None) -> Any:
    """A dataclass field declared by its schema ``node``.

    Parameters
    ----------
    node
        The schema of the YAML value. A :class:`~runtime.schema.Scalar` with a default
        gives the field that default; any other optional node gives None.
    key
        The YAML key, when it differs from the field's name.
    bound
        False when the caller computes the field's value from the resolved mapping
        (a list of nested records, two keys merged into one field): :func:`bind`
        then takes it from its keyword arguments.
    default
        The field's default where the node's is not it (an empty tuple).
    """
    metadata = {_SCHEMA: node, _BOUND: bound, _KEY: key}
    if default is None and isinstance(node, Scalar):
        default = node.default
    return dataclasses.field(default=default, metadata=metadata)


def required_setting(node: Node, *, key: str | None = None, bound: bool = True) -> Any:
    """A field as :func:`setting` makes it, listed in the record's ``required`` and
    without a default (declare it before the fields that have one)."""
    return dataclasses.field(metadata={_SCHEMA: node, _BOUND: bound, _KEY: key,
                                       _REQUIRED: True})


def record_schema(cls: type, *, extra: Mapping[str, Node] | None = None,
                  doc: str = "") -> Record:
    """The ``Record`` of the dataclass ``cls``: one key per :func:`setting` field, in
    declaration order, then the schema-only keys of ``extra`` (short forms the caller
    folds into a field)."""
    fields: dict[str, Node] = {}
    required: list[str] = []
    for f in dataclasses.fields(cls):
        if _SCHEMA in f.metadata:
            name = f.metadata[_KEY] or f.name
            fields[name] = f.metadata[_SCHEMA]
            if f.metadata.get(_REQUIRED):
                required.append(name)
    fields.update(extra or {})
    return Record(fields, required=tuple(required), doc=doc)


def bind(cls: type[T], resolved: Mapping[str, Any], **computed: Any) -> T:
    """An instance of the dataclass ``cls`` from a resolved settings mapping.

    Each bound :func:`setting` field takes its key's value converted to the field's
    annotated type (``int``, ``float``, ``str``, ``bool``, ``Path``, an ``Enum`` by
    value or by upper-case name, ``tuple[X, ...]`` of those, ``X | None``; a value of
    ``X | Y`` is kept as the schema's alternatives read it); the other fields come
    from ``computed``.

    Raises
    ------
    TypeError
        A field that is neither bound nor given in ``computed``.
    """
    hints = typing.get_type_hints(cls)
    values: dict[str, Any] = {}
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]  # any dataclass
        if f.name in computed:
            values[f.name] = computed[f.name]
        elif _SCHEMA in f.metadata and f.metadata[_BOUND]:
            raw = resolved.get(f.metadata[_KEY] or f.name)
            values[f.name] = _convert(hints[f.name], raw)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise TypeError(f"{cls.__name__}.{f.name}: not bound and not given")
    return cls(**values)


def _convert(annotation: Any, raw: Any) -> Any:
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin in (types.UnionType, typing.Union):
        options = [a for a in args if a is not type(None)]
        if raw is None or len(options) > 1:
            return raw  # X | Y: the schema's alternatives already chose
        return _convert(options[0], raw)
    if origin is tuple:
        return tuple(_convert(args[0], item) for item in raw or ())
    if raw is None:
        return None
    if isinstance(annotation, type) and issubclass(annotation, Enum):
        try:
            return annotation(raw)
        except ValueError:
            return annotation[str(raw).upper()]
    if annotation is Path:
        return Path(str(raw))
    if annotation in (int, float, str, bool):
        return annotation(raw)
    return raw
