"""ST libraries compiled in another process, handed over as data.

An online change compiles the edited ST files in a process of its own (parsing them
with blark and compiling the generated Python take seconds of CPU, which in the PLC's
process would compete with the cycle for the interpreter lock). That process sends
back, per set of files, a :class:`PrebuiltLibrary`: the generated module's text, its
code object and the names of its POUs. Installed here with :func:`install`, the next
:func:`~io_config.structured_text.st_library.load_library` of the same files (same
paths, same modification times) runs that code instead of compiling: no parse, no
``compile()``. A set of files that did not compile comes as its error messages.

The code object travels as :mod:`marshal` data, valid only between processes of the
same interpreter version (the child is started with ``sys.executable``).
"""

from __future__ import annotations

import marshal
from dataclasses import dataclass
from types import CodeType
from typing import Any

LibraryKey = tuple[tuple[str, float], ...]
"""The files of a library with their modification times (``st_mtime``, s)."""


@dataclass(frozen=True)
class PrebuiltLibrary:
    """A compiled ST library's module, ready to be executed.

    Attributes
    ----------
    files
        The ST files, as given to ``load_library``.
    source
        The generated Python module.
    filename
        Its name in tracebacks (``<st DIGEST>``).
    module_name
        Its ``__name__`` (``st_generated_DIGEST``).
    code
        ``compile(source, filename, "exec")``.
    line_map
        Generated line -> (ST file, ST line), for run-time errors.
    spans
        POU name (upper case) -> its (first, end) lines in ``source``.
    python_functions
        Module-level name -> ``module:function`` of the platform functions it calls.
    blocks
        FUNCTION_BLOCK name (upper case) -> (class name in the module, declared name).
    functions
        FUNCTION name (upper case) -> (function name in the module, declared name).
    """

    files: tuple[str, ...]
    source: str
    filename: str
    module_name: str
    code: CodeType
    line_map: dict[int, tuple[str, int]]
    spans: dict[str, tuple[int, int]]
    python_functions: dict[str, str]
    blocks: dict[str, tuple[str, str]]
    functions: dict[str, tuple[str, str]]


Outcome = PrebuiltLibrary | tuple[str, ...]
"""A compiled library, or the ``FILE:LINE:COL: message`` errors of its files."""

_INSTALLED: dict[LibraryKey, Outcome] = {}
_MADE: dict[LibraryKey, Outcome] = {}
"""What this process compiled or failed to compile (read by :func:`made`)."""


def install(outcomes: dict[LibraryKey, Outcome]) -> None:
    """Use these libraries at the next loads of their files (until the next install)."""
    _INSTALLED.clear()
    _INSTALLED.update(outcomes)


def take_prebuilt(key: LibraryKey) -> Outcome | None:
    """The installed outcome for these files at these times, or None (a failed one is
    asked for again by the next check that names the same files)."""
    return _INSTALLED.get(key)


def record_made(key: LibraryKey, outcome: Outcome) -> None:
    """Note what this process compiled for ``key`` (the other process's answer); the
    entry of older versions of the same files goes."""
    files = [f for f, _ in key]
    for old in [k for k in _MADE if [f for f, _ in k] == files]:
        del _MADE[old]
    _MADE[key] = outcome


def record_failure(key: LibraryKey, issues: list[str]) -> None:
    """Note that the files of ``key`` do not compile, with their errors."""
    record_made(key, tuple(issues))


def made() -> dict[LibraryKey, Outcome]:
    """Every library compiled (or refused) by this process, by files and times."""
    return dict(_MADE)


def to_wire(outcomes: dict[LibraryKey, Outcome]) -> bytes:
    """``outcomes`` as :mod:`marshal` bytes (plain containers and code objects)."""
    items: list[Any] = []
    for key, outcome in outcomes.items():
        if isinstance(outcome, PrebuiltLibrary):
            items.append((key, {
                "files": outcome.files, "source": outcome.source,
                "filename": outcome.filename, "module_name": outcome.module_name,
                "code": outcome.code, "line_map": outcome.line_map, "spans": outcome.spans,
                "python_functions": outcome.python_functions, "blocks": outcome.blocks,
                "functions": outcome.functions}))
        else:
            items.append((key, tuple(outcome)))
    return marshal.dumps(items)


def from_wire(data: bytes) -> dict[LibraryKey, Outcome]:
    """The outcomes :func:`to_wire` wrote.

    Raises
    ------
    ValueError
        ``data`` is not what :func:`to_wire` writes.
    """
    try:
        items = marshal.loads(data)
    except (EOFError, ValueError, TypeError) as err:
        raise ValueError(f"not a compiled ST library: {err}") from err
    out: dict[LibraryKey, Outcome] = {}
    try:
        for key, value in items:
            stamp: LibraryKey = tuple((str(f), float(t)) for f, t in key)
            if isinstance(value, dict):
                if not isinstance(value["code"], CodeType):
                    raise TypeError("no code object")
                out[stamp] = PrebuiltLibrary(**value)
            else:
                out[stamp] = tuple(str(v) for v in value)
    except (TypeError, KeyError, ValueError) as err:
        raise ValueError(f"not a compiled ST library: {err}") from err
    return out
