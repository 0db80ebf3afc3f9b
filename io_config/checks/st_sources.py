"""The ``st_sources`` check: every glob matches a file, the files compile together."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from io_config.checks.context import CheckContext
from io_config.structured_text.errors import StCompileError


@dataclass(frozen=True)
class StSources:
    """The Structured Text files whose FUNCTION_BLOCKs are block types.

    Attributes
    ----------
    files
        The matched files, sorted per glob, each once.
    broken
        True when they do not compile (the compiler's issues are reported).
    """

    files: tuple[Path, ...]
    broken: bool

    @property
    def usable(self) -> list[Path]:
        """The files block types may come from: none when they do not compile, so a
        block of theirs is not reported a second time as an unknown type."""
        return [] if self.broken else list(self.files)


def check_st_sources(ctx: CheckContext) -> StSources:
    """Find the files of ``st_sources`` (globs relative to the project file) and compile them.

    Parameters
    ----------
    ctx
        The shared check state.
    """
    # The compiler imports blark and lark; a project without ST need not load them.
    from io_config.structured_text.st_library import load_library

    files = _matched_files(ctx)
    if files:
        try:
            load_library(files)
        except StCompileError as err:
            ctx.diag.issues.extend(err.issues)
            return StSources(tuple(files), broken=True)
    return StSources(tuple(files), broken=False)


def _matched_files(ctx: CheckContext) -> list[Path]:
    """The files of ``st_sources``, sorted per glob; a glob without a match is reported."""
    files: list[Path] = []
    for i, pattern in enumerate(ctx.data.get("st_sources", []) or []):
        base = ctx.folder_of(("st_sources", i))
        hits = sorted(base.glob(pattern)) if not Path(pattern).is_absolute() else sorted(
            Path(pattern).parent.glob(Path(pattern).name))
        if not hits:
            ctx.diag.add(("st_sources", i), f"no ST file matches {pattern!r}")
        files.extend(h for h in hits if h not in files)
    return files
