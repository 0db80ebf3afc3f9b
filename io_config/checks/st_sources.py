"""The ``st_sources`` check: every glob matches a file, every ``st_libraries`` entry is a
library folder, the files compile together (a library's POUs also as
``Namespace.Name``)."""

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
        The matched files, sorted per glob, each once, then the libraries' files.
    broken
        True when they do not compile (the compiler's issues are reported).
    namespaces
        (file, namespace) of the files of ``st_libraries``.
    """

    files: tuple[Path, ...]
    broken: bool
    namespaces: tuple[tuple[str, str], ...] = ()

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
    namespaces = _library_files(ctx, files)
    if files:
        try:
            load_library(files, dict(namespaces))
        except StCompileError as err:
            ctx.diag.issues.extend(err.issues)
            return StSources(tuple(files), True, namespaces)
    return StSources(tuple(files), False, namespaces)


def _library_files(ctx: CheckContext, files: list[Path]) -> tuple[tuple[str, str], ...]:
    """Add the files of each ``st_libraries`` folder to ``files``; (file, namespace) of
    each. A folder that does not exist, or holds no ST file, is reported."""
    from io_config.structured_text.st_folders import library_folder

    namespaces: list[tuple[str, str]] = []
    for i, entry in enumerate(ctx.data.get("st_libraries", []) or []):
        folder = Path(entry)
        if not folder.is_absolute():
            folder = ctx.folder_of(("st_libraries", i)) / folder
        try:
            lib = library_folder(folder)
        except ValueError as err:
            ctx.diag.add(("st_libraries", i), str(err))
            continue
        for f in lib.files:
            if f not in files:
                files.append(f)
                namespaces.append((str(f), lib.namespace))
    return tuple(namespaces)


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
