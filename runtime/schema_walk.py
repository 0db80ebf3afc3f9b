"""The one walk of plain data against a :mod:`runtime.schema` declaration.

The project loader (with file, line and column for each problem) and a driver given a
mapping by a test or a script (with the key path only) check settings by the same
rules, here: every mismatch reported (not only the first), non-finite numbers refused,
defaults filled in, and ``path`` values resolved against the folder of the file each
was written in and checked to exist. Where the problems go is the caller's
:class:`Reporter`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol

from runtime.schema import AnyOf, ListOf, MapOf, Node, Record, Scalar
from runtime.value_check import finite_problem, range_problem

KeyPath = tuple[str | int, ...]
"""Where a value is: ``("devices", "can0", "drives", 0)``."""

INVALID: Any = object()
"""Returned for a value that failed its check; containers leave it out, so later checks
see only well-typed data (the problem is already reported)."""

SCHEMA_MESSAGE_STARTS = ("expected", "missing required key", "unknown key")
"""How every message of the walk starts: a caller that checks settings again after the
walk (a driver's own checks across its entries) tells the walk's messages, already
reported with their location, from its own."""

_KIND_TEXT = {"int": "an integer", "float": "a number", "bool": "true or false",
              "str": "a string", "path": "a file path", "any": "a value"}
_KINDS = {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
          list: "a list", dict: "a mapping", type(None): "nothing"}


class Reporter(Protocol):
    """Where the walk reports problems, and where relative paths start."""

    @property
    def issues(self) -> Sequence[str]:
        """The problems reported so far."""
        ...

    def add(self, path: KeyPath, message: str) -> None:
        """Record one problem at ``path``."""
        ...

    def folder_of(self, path: KeyPath, default: Path) -> Path:
        """The folder a relative path written at ``path`` is relative to."""
        ...

    def trial(self) -> Reporter:
        """An empty reporter of the same kind (to try one form of several)."""
        ...


def format_path(path: Sequence[str | int]) -> str:
    """``("devices", "can0", "drives", 0)`` -> ``devices.can0.drives[0]``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "<root>"


def kind_of(value: object) -> str:
    """What a found value is, without quoting it (``a string``): for values read from
    files that are not the project's, whose contents messages must not repeat."""
    return _KINDS.get(type(value), type(value).__name__)


def describe(value: object) -> str:
    """Short description of a found value for messages: ``'abc' (a string)``."""
    kind = kind_of(value)
    text = repr(value)
    if len(text) > 40:
        text = text[:37] + "..."
    return kind if value is None or isinstance(value, (list, dict)) else f"{text} ({kind})"


def walk(node: Node, value: Any, path: KeyPath, report: Reporter,
         base_dir: Path | None = None) -> Any:
    """Check ``value`` at ``path`` against ``node``; the normalized value.

    Parameters
    ----------
    node
        Schema node.
    value
        Plain data (parsed YAML, or a mapping given to a driver).
    path
        Key path of ``value`` (for messages).
    report
        Collector of problems.
    base_dir
        The folder relative ``path`` scalars start from when ``report`` knows no
        better (``Reporter.folder_of``); None leaves them as written.

    Returns
    -------
    Any
        The value with its defaults filled in and numbers of ``float`` nodes as
        floats; :data:`INVALID` where it failed (reported).
    """
    if isinstance(node, Scalar):
        return _scalar(node, value, path, report, base_dir)
    if isinstance(node, Record):
        return _record(node, value, path, report, base_dir)
    if isinstance(node, MapOf):
        if not isinstance(value, dict):
            report.add(path, f"expected a mapping of names, found {describe(value)}")
            return INVALID
        if len(value) < node.min_items:
            report.add(path, f"expected at least {node.min_items} entries, found {len(value)}")
        checked = {k: walk(node.value, v, (*path, k), report, base_dir)
                   for k, v in value.items()}
        return {k: v for k, v in checked.items() if v is not INVALID}
    if isinstance(node, ListOf):
        if not isinstance(value, (list, tuple)):
            report.add(path, f"expected a list, found {describe(value)}")
            return INVALID
        if len(value) < node.min_items:
            report.add(path, f"expected at least {node.min_items} items, found {len(value)}")
        if node.max_items is not None and len(value) > node.max_items:
            report.add(path, f"expected at most {node.max_items} items, found {len(value)}")
        items = [walk(node.item, v, (*path, i), report, base_dir) for i, v in enumerate(value)]
        return [v for v in items if v is not INVALID]
    if isinstance(node, AnyOf):
        for option in node.options:
            trial = report.trial()
            out = walk(option, value, path, trial, base_dir)
            if not trial.issues:
                return out
        report.add(path, f"expected {node.doc or 'one of the allowed forms'}, "
                         f"found {describe(value)}")
        return INVALID
    raise TypeError(f"unknown schema node {node!r}")


def _record(node: Record, value: Any, path: KeyPath, report: Reporter,
            base_dir: Path | None) -> Any:
    if value is None:
        value = {}
    if not isinstance(value, dict):
        report.add(path, f"expected a mapping, found {describe(value)}")
        return INVALID
    out: dict[str, Any] = {}
    failed: set[str] = set()
    for key, sub in value.items():
        if key not in node.fields:
            known = ", ".join(sorted(node.fields))
            report.add((*path, key), f"unknown key; expected one of: {known}")
            continue
        checked = walk(node.fields[key], sub, (*path, key), report, base_dir)
        if checked is INVALID:
            failed.add(key)
        else:
            out[key] = checked
    for key in node.required:
        if key not in value:
            report.add(path, f"missing required key {key!r}")
    for key, sub_node in node.fields.items():
        if key in out or key in node.required or key in failed:
            continue
        # Keys without a default stay absent, so that "not given" differs from a value.
        if isinstance(sub_node, Scalar):
            if sub_node.default is not None:
                out[key] = sub_node.default
        elif isinstance(sub_node, Record) and not sub_node.required:
            # A record not given takes its defaults; one with required keys has no
            # default (it stays absent: an HMI without a tracking view).
            out[key] = walk(sub_node, {}, (*path, key), report.trial(), base_dir)
    return out


def _scalar(node: Scalar, value: Any, path: KeyPath, report: Reporter,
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
            problem = finite_problem(value)
            if problem is not None:
                report.add(path, problem)
                return INVALID
    elif kind in ("str", "path"):
        ok = isinstance(value, str)
    if not ok:
        report.add(path, f"expected {_KIND_TEXT.get(kind, kind)}, found {describe(value)}")
        return INVALID
    if node.choices is not None and value not in node.choices:
        allowed = ", ".join(repr(c) for c in node.choices)
        report.add(path, f"expected one of {allowed}, found {describe(value)}")
        return INVALID
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        problem = range_problem(shown, node.minimum, node.maximum)
        if problem is not None:
            report.add(path, problem)
            return INVALID
    if kind == "path":
        p = Path(value)
        if base_dir is not None and not p.is_absolute():
            p = report.folder_of(path, base_dir) / p
        if not p.exists():
            report.add(path, f"expected an existing file, found {value!r} (looked at {p})")
            return INVALID
        return str(p)
    return value
