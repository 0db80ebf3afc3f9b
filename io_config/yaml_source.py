"""Read YAML into plain data plus the file position of every key path.

PyYAML's composer gives the node tree with marks; we turn it into dicts, lists and
scalars ourselves so that duplicate keys are errors (PyYAML silently keeps the last),
recursive or exploding aliases are refused instead of hanging, and every problem is
reported with its line and column.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from yaml.composer import Composer
from yaml.constructor import SafeConstructor
from yaml.resolver import Resolver

from io_config.diagnostics import Diagnostics, Location
from runtime.bounded_read import FileRefused, read_bounded
from runtime.schema_walk import KeyPath

MAX_NODES = 200_000
"""Refuse documents that have, or expand (through aliases) to, more nodes than this.
Checked while PyYAML composes the document, so a huge one stops early."""

MAX_FILE_BYTES = 1 << 20
"""Largest YAML file read (1 MiB; the biggest shipped project is 13 KB). Checked
before reading, so a huge file costs neither time nor memory."""

REPLACE_TAG = "!replace"
"""Tag of a mapping that replaces, instead of merging into, the same key of the
project it ``extends``."""


class _Builder:
    def __init__(self, file: str, diag: Diagnostics, loader: _CountingLoader,
                 replaced: set[KeyPath] | None = None) -> None:
        self.file = file
        self.diag = diag
        self.loader = loader
        self.count = 0
        self.active: set[int] = set()
        self.replaced = replaced if replaced is not None else set()

    def mark(self, path: KeyPath, node: yaml.Node) -> None:
        m = node.start_mark
        self.diag.marks.setdefault(path, Location(self.file, m.line + 1, m.column + 1))

    def build(self, node: yaml.Node, path: KeyPath) -> Any:
        self.count += 1
        if self.count > MAX_NODES:
            raise _TooLarge
        self.mark(path, node)
        if id(node) in self.active:
            self.diag.add(path, "expected a value, found a recursive alias")
            return None
        if isinstance(node, yaml.MappingNode):
            if node.tag == REPLACE_TAG:
                self.replaced.add(path)
            self.active.add(id(node))
            try:
                return self._mapping(node, path)
            finally:
                self.active.discard(id(node))
        if isinstance(node, yaml.SequenceNode):
            self.active.add(id(node))
            try:
                return [self.build(item, (*path, i)) for i, item in enumerate(node.value)]
            finally:
                self.active.discard(id(node))
        try:
            return self.loader.construct_object(node, deep=True)
        except yaml.YAMLError as err:
            self.diag.add(path, f"expected a scalar value, found an invalid one "
                                f"({yaml_problem(err)})")
            return None

    def _mapping(self, node: yaml.MappingNode, path: KeyPath) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                self.diag.marks.setdefault(path, Location(self.file, 1, 1))
                self.diag.add(path, "expected plain keys, found a YAML merge key '<<'")
                continue
            if not isinstance(key_node, yaml.ScalarNode):
                m = key_node.start_mark
                self.diag.marks.setdefault((*path, "<key>"),
                                           Location(self.file, m.line + 1, m.column + 1))
                self.diag.add((*path, "<key>"), "expected a text key, found a complex key")
                continue
            key = str(key_node.value)
            kpath = (*path, key)
            if key in out:
                m = key_node.start_mark
                loc = Location(self.file, m.line + 1, m.column + 1)
                self.diag.issues.append(
                    f"{loc.file}:{loc.line}:{loc.column}: "
                    f"{'.'.join(str(p) for p in kpath)}: duplicate key {key!r}"
                )
                continue
            m = key_node.start_mark
            self.diag.marks[kpath] = Location(self.file, m.line + 1, m.column + 1)
            out[key] = self.build(value_node, kpath)
        return out


class _TooLarge(Exception):
    pass


class _CountingComposer(Composer):
    """PyYAML's composer, stopping after :data:`MAX_NODES` nodes.

    PyYAML composes the whole node tree before anything can look at it; counting in
    ``compose_node`` refuses a huge document after ``MAX_NODES`` nodes instead of after
    all of them (time and memory bounded by the cap, not by the file).
    """

    composed = 0

    def compose_node(self, parent: yaml.Node | None, index: int) -> yaml.Node | None:
        self.composed += 1
        if self.composed > MAX_NODES:
            raise _TooLarge
        return super().compose_node(parent, index)


if yaml.__with_libyaml__:
    from yaml._yaml import CParser

    class _CountingLoader(_CountingComposer, CParser, SafeConstructor, Resolver):
        """libyaml's scanner and parser (5x faster), the counting Python composer."""

        def __init__(self, stream: str) -> None:
            CParser.__init__(self, stream)
            SafeConstructor.__init__(self)
            Resolver.__init__(self)
            _CountingComposer.__init__(self)

else:  # pragma: no cover - PyYAML built without libyaml

    class _CountingLoader(_CountingComposer, yaml.SafeLoader):  # type: ignore[no-redef]
        """The pure-Python safe loader with the counting composer."""


def yaml_problem(err: yaml.YAMLError) -> str:
    """The parser's own words for a YAML error, without the quoted source snippet.

    ``str(err)`` of a marked error repeats the offending line of the file; messages
    about files that are not the project's must not quote their contents.
    """
    if isinstance(err, yaml.MarkedYAMLError):
        return err.problem or err.context or "invalid YAML"
    return type(err).__name__


def load_yaml_text(text: str, file: str, diag: Diagnostics,
                   replaced: set[KeyPath] | None = None) -> Any:
    """Parse YAML text; problems go to ``diag``; returns the data or None.

    Parameters
    ----------
    text
        The document.
    file
        File name used in messages.
    diag
        Collector that also receives the position of every key path.
    """
    diag.marks.setdefault((), Location(file, 1, 1))
    if len(text) > MAX_FILE_BYTES:
        diag.add((), f"expected a document of at most {MAX_FILE_BYTES} characters, "
                     f"found {len(text)}")
        return None
    try:
        loader = _CountingLoader(text)
        try:
            node = loader.get_single_node()
            if node is None:
                diag.add((), "expected a YAML mapping, found an empty document")
                return None
            return _Builder(file, diag, loader, replaced).build(node, ())
        finally:
            loader.dispose()
    except _TooLarge:
        diag.add((), f"expected a document of at most {MAX_NODES} nodes (aliases expand)")
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        diag.issues.append(f"{file}:{line}:{col}: <syntax>: {yaml_problem(err)}")
    except yaml.YAMLError as err:
        diag.issues.append(f"{file}:1:1: <syntax>: {yaml_problem(err)}")
    except RecursionError:
        diag.add((), "expected a document nested less deeply")
    except UnicodeError:  # libyaml encodes the text to UTF-8 first
        diag.issues.append(f"{file}:1:1: <syntax>: expected Unicode text, found an unpaired "
                           "surrogate (undecodable bytes)")
    return None


def load_yaml_file(path: Path, diag: Diagnostics, replaced: set[KeyPath] | None = None) -> Any:
    """Read and parse a YAML file; a missing or unreadable file is a diagnostic.

    ``replaced`` receives the key paths of mappings tagged ``!replace``. Files larger
    than :data:`MAX_FILE_BYTES` and anything but a regular file are refused unread.
    """
    try:
        raw = read_bounded(path, MAX_FILE_BYTES, "a YAML file")
    except FileRefused as err:
        diag.issues.append(f"{path}:1:1: <file>: {err}")
        return None
    except OSError as err:
        diag.issues.append(f"{path}:1:1: <file>: cannot read: {err.strerror or err}")
        return None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        diag.issues.append(f"{path}:1:1: <file>: expected UTF-8 text, found byte "
                           f"0x{raw[err.start]:02x} at offset {err.start}")
        return None
    return load_yaml_text(text, str(path), diag, replaced)
