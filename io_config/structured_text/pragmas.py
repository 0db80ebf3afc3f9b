"""The attribute pragmas of declarations (``{attribute 'strict'}``, ...), as blark
attaches them to a node: in its comments."""

from __future__ import annotations

import re
from typing import Any

PYTHON_PRAGMA = re.compile(r"\{\s*attribute\s+'python'\s*:=\s*'([\w.]+:\w+)'\s*\}", re.I)
PARAM_PRAGMA = re.compile(r"\{\s*attribute\s+'parameter'\s*\}", re.I)
STRICT_PRAGMA = re.compile(r"\{\s*attribute\s+'strict'\s*\}", re.I)
QUALIFIED_PRAGMA = re.compile(r"\{\s*attribute\s+'qualified_only'\s*\}", re.I)
PACK_PRAGMA = re.compile(r"\{\s*attribute\s+'pack_mode'\s*:=\s*'(\d+)'\s*\}", re.I)


def _pragma_match(node: Any, pragma: re.Pattern[str]) -> re.Match[str] | None:
    """The first comment or pragma blark attached to ``node`` that matches ``pragma``."""
    meta = getattr(node, "meta", None)
    for c in getattr(meta, "comments", None) or []:
        m = pragma.search(str(c))
        if m:
            return m
    return None


def pragma_value(node: Any, pragma: re.Pattern[str]) -> str | None:
    """The first group of a pragma attached to ``node`` (None: no such pragma)."""
    m = _pragma_match(node, pragma)
    return m.group(1) if m else None


def has_pragma(node: Any, pragma: re.Pattern[str]) -> bool:
    """Whether a comment or pragma blark attached to ``node`` matches ``pragma``."""
    return _pragma_match(node, pragma) is not None
