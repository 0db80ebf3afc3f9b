"""JSON encoding of PLC data for the browser.

Browsers' ``JSON.parse`` rejects ``NaN`` and ``Infinity``, which a diverging estimator
or an unconnected input can produce, so non-finite floats become ``null``. NumPy
scalars and arrays and enums are accepted too, so that a PLC may hand over its values
without converting them first.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from enum import Enum
from typing import Any


def _default(value: Any) -> Any:
    """Convert what ``json`` does not know; called only for such values."""
    if isinstance(value, Enum):
        return value.name
    tolist = getattr(value, "tolist", None)
    if callable(tolist):
        # NumPy arrays and scalars both have tolist(); scalars give a Python number.
        return tolist()
    if isinstance(value, set | frozenset):
        return sorted(value, key=repr)
    raise TypeError(f"cannot encode {type(value).__name__} as JSON")


def json_safe(value: Any) -> Any:
    """A copy of ``value`` made of JSON types only, with non-finite floats as ``None``."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, int):
        # IntEnum (e.g. Quality) is sent as its number, like a plain int.
        return int(value)
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    return json_safe(_default(value))


def to_json(value: Any) -> str:
    """Encode ``value`` as compact JSON text that any browser parses.

    The fast path is a plain ``json.dumps``; only data holding NaN, infinities or
    foreign types pays for the recursive clean-up.

    Raises
    ------
    TypeError
        ``value`` holds an object with no JSON form.
    """
    try:
        return json.dumps(value, separators=(",", ":"), allow_nan=False)
    except (ValueError, TypeError):
        return json.dumps(json_safe(value), separators=(",", ":"), allow_nan=False)
