"""Files named in a device's settings, read in by the loader for the driver.

A driver lists the settings that may name a file (``Driver.named_files``: key path and
file kind); the loader replaces each such name by the file's content before the
driver's schema checks it, so the runtime never reads YAML and the loader knows file
kinds, not drivers.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from io_config.register_map_files import load_register_map
from runtime.schema_walk import KeyPath

FileReader = Callable[[str, Path], dict[str, Any]]
"""Reads one named file (a name or a path relative to the project) into settings."""

FILE_READERS: dict[str, FileReader] = {
    "register_map": load_register_map,
}
"""File kind -> its reader (a shipped name or a path, relative to the project)."""


def resolve_named_files(settings: Mapping[str, Any], named: tuple[tuple[str, str], ...],
                        folder_of: Callable[[KeyPath], Path]) -> dict[str, Any]:
    """A copy of ``settings`` with every file named at one of ``named``'s paths read in.

    Parameters
    ----------
    settings
        A device's own settings, as written.
    named
        ``(key path, file kind)`` pairs (``Driver.named_files``); ``*`` matches every
        key of a mapping. A value that is not a string (a map written inline) stays.
    folder_of
        Key path in ``settings`` -> the folder a relative file name there is relative
        to (that of the file it was written in).

    Raises
    ------
    ConfigError
        From the reader, when a named file does not exist or does not parse.
    """
    out = dict(settings)
    for path, kind in named:
        out = _resolve(out, path.split("."), FILE_READERS[kind], folder_of, ())
    return out


def _resolve(node: dict[str, Any], parts: list[str], read: FileReader,
             folder_of: Callable[[KeyPath], Path], at: KeyPath) -> dict[str, Any]:
    head, rest = parts[0], parts[1:]
    keys = list(node) if head == "*" else [head]
    out = dict(node)
    for key in keys:
        value = out.get(key)
        if not rest:
            if isinstance(value, str):
                out[key] = read(value, folder_of((*at, key)))
        elif isinstance(value, Mapping):
            out[key] = _resolve(dict(value), rest, read, folder_of, (*at, key))
    return out
