"""Settings checked against a :mod:`runtime.schema` declaration, with defaults filled in.

The project loader checks YAML against the same schema, by the same walk
(:func:`runtime.schema_walk.walk`), and reports file:line:col; this is what a driver
applies to the mapping it is given (from the loader, a test or a script), so that a
driver built without the loader is checked by the same rules and sees every default.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from runtime.errors import ConfigError
from runtime.schema import Record
from runtime.schema_walk import INVALID, KeyPath, format_path, walk


@dataclass
class _KeyPathIssues:
    """Problems as ``key.path: message`` (no file: the mapping came from code)."""

    issues: list[str] = field(default_factory=list)

    def add(self, path: KeyPath, message: str) -> None:
        self.issues.append(f"{format_path(path)}: {message}")

    def folder_of(self, path: KeyPath, default: Path) -> Path:
        return default

    def trial(self) -> _KeyPathIssues:
        return _KeyPathIssues()


def resolve_settings(
    schema: Record, settings: Mapping[str, Any], where: str = ""
) -> dict[str, Any]:
    """Return ``settings`` with defaults filled in, every value checked.

    Parameters
    ----------
    schema
        The driver's declaration.
    settings
        The given mapping.
    where
        Key path prefix for messages (the device name).

    Raises
    ------
    ConfigError
        With one ``key.path: message`` issue per problem, all at once.
    """
    report = _KeyPathIssues()
    path: KeyPath = (where,) if where else ()
    out = walk(schema, dict(settings) if isinstance(settings, Mapping) else settings, path,
               report)
    if report.issues:
        raise ConfigError(report.issues)
    assert out is not INVALID and isinstance(out, dict)
    return out
