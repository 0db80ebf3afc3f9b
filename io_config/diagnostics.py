"""Configuration diagnostics: every problem of a file, each with file, line and key path."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from runtime.errors import ConfigError
from runtime.schema_walk import KeyPath, format_path


@dataclass(frozen=True)
class Location:
    """Where a value came from: a file position (1-based line and column).

    ``in_file`` is False for a value given on the command line (``--set``), whose
    ``file`` names the option, not a file.
    """

    file: str
    line: int
    column: int
    in_file: bool = True


@dataclass
class Diagnostics:
    """Collects problems and formats them as ``FILE:LINE:COL: key.path: message``.

    Parameters
    ----------
    marks
        Location of every key path seen in the source document(s).
    default_file
        File named when a path has no recorded location.
    """

    marks: dict[KeyPath, Location] = field(default_factory=dict)
    default_file: str = "<config>"
    issues: list[str] = field(default_factory=list)

    def locate(self, path: KeyPath) -> Location:
        """The location of ``path`` or of its nearest recorded ancestor."""
        p = tuple(path)
        while p:
            if p in self.marks:
                return self.marks[p]
            p = p[:-1]
        return self.marks.get((), Location(self.default_file, 1, 1))

    def folder_of(self, path: KeyPath, default: Path) -> Path:
        """The folder of the file the value at ``path`` was written in.

        A relative path in a project of an ``extends:`` chain is relative to the file
        it is written in (as in compose files and kustomize), so that an overlay kept
        elsewhere still finds its base's files. ``default`` (the folder of the file
        given on the command line) for a value of ``--set`` or of no known file.
        """
        p = tuple(path)
        while True:
            loc = self.marks.get(p)
            if loc is not None:
                return Path(loc.file).parent if loc.in_file else default
            if not p:
                return default
            p = p[:-1]

    def add(self, path: KeyPath, message: str) -> None:
        """Record one problem at ``path``."""
        loc = self.locate(path)
        self.issues.append(f"{loc.file}:{loc.line}:{loc.column}: {format_path(path)}: {message}")

    def trial(self) -> Diagnostics:
        """An empty collector over the same locations (to try one form of several)."""
        return Diagnostics(self.marks, self.default_file)

    def raise_if_any(self) -> None:
        """Raise one ConfigError carrying every problem, in file order."""
        if self.issues:
            raise ConfigError(sorted(set(self.issues), key=_sort_key))

    def __bool__(self) -> bool:
        return bool(self.issues)


def _sort_key(issue: str) -> tuple[str, int, int, str]:
    parts = issue.split(":", 3)
    try:
        return (parts[0], int(parts[1]), int(parts[2]), issue)
    except (IndexError, ValueError):
        return (issue, 0, 0, issue)
