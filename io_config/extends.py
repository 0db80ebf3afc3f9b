"""``extends: OTHER.yaml``: a project written as changes to another one.

The variants of a machine (simulated, hardware, drives on another bus) share their
logic; each variant names the base project and gives only what differs. Mappings
merge key by key, a key set to ``null`` is removed, any other value (lists included)
replaces the base's, and a mapping tagged ``!replace`` replaces the base's mapping
whole (a device on another driver). Every value keeps the file and line it came from,
and a relative path is relative to the file it is written in (see
``Diagnostics.folder_of``), so an overlay kept elsewhere (``/etc/...``) still finds
its base's EDS files.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from io_config.diagnostics import Diagnostics
from io_config.yaml_source import load_yaml_file
from runtime.schema_walk import KeyPath, kind_of

MAX_DEPTH = 8


def load_with_extends(path: Path, diag: Diagnostics, _seen: tuple[Path, ...] = ()) -> Any:
    """Read ``path``, following its ``extends:`` chain; marks go to ``diag``.

    Each value's mark names the file it came from: a relative path in it is later
    resolved against that file's folder.
    """
    own = Diagnostics(default_file=str(path))
    replaced: set[KeyPath] = set()
    data = load_yaml_file(path, own, replaced)
    diag.issues.extend(own.issues)
    if not isinstance(data, dict) or "extends" not in data:
        _take_marks(diag, own.marks)
        return data
    ref = data.pop("extends")
    if not isinstance(ref, str):
        _take_marks(diag, own.marks)
        diag.add(("extends",), f"expected a project file name, found {ref!r}")
        return data
    base_path = (path.parent / ref).resolve()
    if base_path in _seen or len(_seen) >= MAX_DEPTH:
        _take_marks(diag, own.marks)
        diag.add(("extends",), f"expected a chain of at most {MAX_DEPTH} files without "
                               f"cycles, found {ref!r} again")
        return data
    base_diag = Diagnostics(default_file=str(base_path))
    base = load_with_extends(base_path, base_diag, (*_seen, path.resolve()))
    diag.issues.extend(base_diag.issues)
    if not isinstance(base, dict):
        _take_marks(diag, own.marks)
        if base is not None or not base_diag.issues:
            diag.add(("extends",), f"expected a project (a mapping of sections) in {ref!r}, "
                                   f"found {kind_of(base)}")
        return data
    merged = _merge(base, data, (), replaced)
    marks = {p: m for p, m in base_diag.marks.items()
             if not any(p[: len(r)] == r for r in replaced)}
    marks.update(own.marks)
    _take_marks(diag, marks)
    return merged


def _merge(base: dict[str, Any], over: dict[str, Any], path: KeyPath,
           replaced: set[KeyPath]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        kpath = (*path, key)
        if value is None:
            out.pop(key, None)
        elif (isinstance(value, dict) and isinstance(out.get(key), dict)
              and kpath not in replaced):
            out[key] = _merge(out[key], value, kpath, replaced)
        else:
            out[key] = value
    return out


def _take_marks(diag: Diagnostics, marks: dict[KeyPath, Any]) -> None:
    for p, m in marks.items():
        diag.marks[p] = m
