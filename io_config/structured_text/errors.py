"""Diagnostics of the ST compiler: every problem as ``FILE:LINE:COL: message``."""

from __future__ import annotations

from dataclasses import dataclass, field

from runtime.errors import ConfigError


@dataclass(frozen=True)
class StIssue:
    """One problem found in an ST source, 1-based line and column."""

    file: str
    line: int
    column: int
    message: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}: {self.message}"


class StCompileError(ConfigError):
    """ST sources that do not compile; ``issues`` lists every problem found."""


@dataclass
class StDiagnostics:
    """Collects issues so that all of them are reported at once."""

    issues: list[StIssue] = field(default_factory=list)

    def add(self, file: str, line: int | None, column: int | None, message: str) -> None:
        """Record one problem (unknown positions count as 1:1)."""
        self.issues.append(StIssue(file, line or 1, column or 1, message))

    def raise_if_any(self) -> None:
        """Raise :class:`StCompileError` with every issue, in file and line order (the
        issues of one position in the order they were found).

        Raises
        ------
        StCompileError
            When at least one issue was recorded.
        """
        if self.issues:
            ordered = sorted(dict.fromkeys(self.issues), key=lambda i: (i.file, i.line,
                                                                         i.column))
            raise StCompileError([str(i) for i in ordered])


class StSemanticError(Exception):
    """Internal: aborts the compilation of one statement or declaration.

    The compiler catches it, records the issue and goes on with the next statement,
    so one file reports all its errors. Never leaves the compiler.
    """

    def __init__(self, message: str, meta: object = None) -> None:
        super().__init__(message)
        self.message = message
        self.meta = meta
