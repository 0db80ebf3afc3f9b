"""Check plain YAML data against a declarative ``runtime.schema`` node.

Every mismatch is reported (not only the first), defaults are filled in, and paths
are resolved against the folder of the file each was written in (the project's, or
a base project's of its ``extends:`` chain).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from io_config.diagnostics import Diagnostics, KeyPath, describe
from runtime.schema import AnyOf, ListOf, MapOf, Node, Record, Scalar

INVALID: Any = object()
"""Returned for a value that failed its check; containers leave it out, so later checks
see only well-typed data (the problem is already reported)."""

_KIND_TEXT = {"int": "an integer", "float": "a number", "bool": "true or false",
              "str": "a string", "path": "a file path", "any": "a value"}


def check(node: Node, value: Any, path: KeyPath, diag: Diagnostics,
          base_dir: Path | None = None) -> Any:
    """Validate ``value`` at ``path`` against ``node``; returns the normalized value.

    Parameters
    ----------
    node
        Schema node.
    value
        Parsed YAML data.
    path
        Key path of ``value`` (for messages).
    diag
        Collector of problems.
    base_dir
        The project's folder: relative ``path`` scalars are resolved against the folder
        of the file they were written in (``Diagnostics.folder_of``), this one for
        ``--set`` values; None leaves them as written.
    """
    if isinstance(node, Scalar):
        return _scalar(node, value, path, diag, base_dir)
    if isinstance(node, Record):
        return _record(node, value, path, diag, base_dir)
    if isinstance(node, MapOf):
        if not isinstance(value, dict):
            diag.add(path, f"expected a mapping of names, found {describe(value)}")
            return INVALID
        if len(value) < node.min_items:
            diag.add(path, f"expected at least {node.min_items} entries, found {len(value)}")
        checked = {k: check(node.value, v, (*path, k), diag, base_dir) for k, v in value.items()}
        return {k: v for k, v in checked.items() if v is not INVALID}
    if isinstance(node, ListOf):
        if not isinstance(value, list):
            diag.add(path, f"expected a list, found {describe(value)}")
            return INVALID
        if len(value) < node.min_items:
            diag.add(path, f"expected at least {node.min_items} items, found {len(value)}")
        if node.max_items is not None and len(value) > node.max_items:
            diag.add(path, f"expected at most {node.max_items} items, found {len(value)}")
        items = [check(node.item, v, (*path, i), diag, base_dir) for i, v in enumerate(value)]
        return [v for v in items if v is not INVALID]
    if isinstance(node, AnyOf):
        for option in node.options:
            trial = Diagnostics(diag.marks, diag.default_file)
            out = check(option, value, path, trial, base_dir)
            if not trial.issues:
                return out
        diag.add(path, f"expected {node.doc or 'one of the allowed forms'}, "
                       f"found {describe(value)}")
        return INVALID
    raise TypeError(f"unknown schema node {node!r}")


def _record(node: Record, value: Any, path: KeyPath, diag: Diagnostics,
            base_dir: Path | None) -> Any:
    if value is None:
        value = {}
    if not isinstance(value, dict):
        diag.add(path, f"expected a mapping, found {describe(value)}")
        return INVALID
    out: dict[str, Any] = {}
    failed: set[str] = set()
    for key, sub in value.items():
        if key not in node.fields:
            known = ", ".join(sorted(node.fields))
            diag.add((*path, key), f"unknown key; expected one of: {known}")
            continue
        checked = check(node.fields[key], sub, (*path, key), diag, base_dir)
        if checked is INVALID:
            failed.add(key)
        else:
            out[key] = checked
    for key in node.required:
        if key not in value:
            diag.add(path, f"missing required key {key!r}")
    for key, sub_node in node.fields.items():
        if key in out or key in node.required or key in failed:
            continue
        if isinstance(sub_node, Scalar):
            if sub_node.default is not None:
                out[key] = sub_node.default
        elif isinstance(sub_node, Record):
            out[key] = check(sub_node, {}, (*path, key), Diagnostics(), base_dir)
    return out


def _scalar(node: Scalar, value: Any, path: KeyPath, diag: Diagnostics,
            base_dir: Path | None) -> Any:
    kind = node.kind
    if kind == "any":
        return value
    shown = value
    ok = True
    if kind == "bool":
        ok = isinstance(value, bool)
    elif kind == "int":
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif kind == "float":
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if ok:
            value = float(value)
            if not math.isfinite(value):
                diag.add(path, f"expected a finite number, found {value}")
                return INVALID
    elif kind in ("str", "path"):
        ok = isinstance(value, str)
    if not ok:
        diag.add(path, f"expected {_KIND_TEXT.get(kind, kind)}, found {describe(value)}")
        return INVALID
    if node.choices is not None and value not in node.choices:
        allowed = ", ".join(repr(c) for c in node.choices)
        diag.add(path, f"expected one of {allowed}, found {describe(value)}")
        return INVALID
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if node.minimum is not None and value < node.minimum:
            diag.add(path, f"expected a value >= {node.minimum:g}, found {shown}")
            return INVALID
        if node.maximum is not None and value > node.maximum:
            diag.add(path, f"expected a value <= {node.maximum:g}, found {shown}")
            return INVALID
    if kind == "path":
        p = Path(value)
        if base_dir is not None and not p.is_absolute():
            p = diag.folder_of(path, base_dir) / p
        if not p.exists():
            diag.add(path, f"expected an existing file, found {value!r} (looked at {p})")
            return INVALID
        return str(p)
    return value
