"""``--set key.path=value`` overrides, applied before validation with the same checks."""

from __future__ import annotations

import re
from typing import Any

from io_config.diagnostics import Diagnostics, Location
from io_config.yaml_source import load_yaml_text
from runtime.schema_walk import KeyPath

SET_FILE = "--set"
_INDEX = re.compile(r"^(.*)\[(\d+)\]$")


def parse_key_path(text: str) -> KeyPath:
    """``blocks.lm.params.model`` or ``tasks.main.blocks[2]`` -> key path tuple.

    Raises
    ------
    ValueError
        For an empty path or an empty component.
    """
    parts: list[str | int] = []
    for raw in text.split("."):
        indexes: list[int] = []
        m = _INDEX.match(raw)
        while m:
            indexes.insert(0, int(m.group(2)))
            raw = m.group(1)
            m = _INDEX.match(raw)
        if not raw:
            raise ValueError(f"expected KEY.PATH=VALUE with non-empty keys, found {text!r}")
        parts.append(raw)
        parts.extend(indexes)
    return tuple(parts)


def apply_overrides(data: Any, overrides: list[str], diag: Diagnostics) -> Any:
    """Apply each ``KEY.PATH=VALUE`` to ``data`` (values parsed as YAML scalars).

    Problems are reported as ``--set:N:1: key.path: message`` where N is the
    override's position on the command line.
    """
    if not isinstance(data, dict):
        return data
    for n, text in enumerate(overrides, start=1):
        key, sep, raw = text.partition("=")
        loc = Location(SET_FILE, n, 1, in_file=False)
        if not sep:
            diag.issues.append(f"{SET_FILE}:{n}:1: {text}: expected KEY.PATH=VALUE")
            continue
        try:
            path = parse_key_path(key.strip())
        except ValueError as err:
            diag.issues.append(f"{SET_FILE}:{n}:1: {key}: {err}")
            continue
        value: Any = ""
        if raw.strip():
            # Parsed like the project (node cap, aliases expanded at most that far);
            # what does not parse stays the text given.
            parsed = Diagnostics()
            value = load_yaml_text(raw, SET_FILE, parsed)
            if parsed.issues:
                value = raw
        node: Any = data
        ok = True
        for i, part in enumerate(path[:-1]):
            nxt = path[i + 1]
            if isinstance(part, int):
                if not isinstance(node, list) or part >= len(node):
                    ok = False
                    break
                node = node[part]
            else:
                if not isinstance(node, dict):
                    ok = False
                    break
                if node.get(part) is None:
                    node[part] = [] if isinstance(nxt, int) else {}
                node = node[part]
        last = path[-1]
        if ok and isinstance(last, int) and isinstance(node, list) and last < len(node):  # noqa: SIM114 (each branch narrows types for mypy)
            node[last] = value
        elif ok and isinstance(last, str) and isinstance(node, dict):
            node[last] = value
        else:
            ok = False
        if not ok:
            diag.issues.append(
                f"{SET_FILE}:{n}:1: {key}: cannot set: the path does not lead to a value")
            continue
        # Point every location below the overridden key at the command line.
        for p in [p for p in diag.marks if p[: len(path)] == path]:
            del diag.marks[p]
        diag.marks[path] = loc
    return data
