"""Reading ST source files with blark, syntax errors as ``FILE:LINE:COL: message``.

blark stops at the first syntax error of a text. To report every broken POU of a file
at once, a file that does not parse is cut at the lines that open a POU or a TYPE
(outside comments, pragmas and strings, which a cut would break) and each piece is
parsed alone (padded with blank lines so that line numbers stay right). Whatever the
parser raises becomes an error at a line of the file: one odd file never stops the
others from being checked.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import lark
from blark import parse_source_code
from blark import transform as tf

from io_config.structured_text import grammar, grammar_nodes
from io_config.structured_text.errors import StDiagnostics

_POU_START = re.compile(
    r"^\s*(FUNCTION_BLOCK|FUNCTION|PROGRAM|TYPE|INTERFACE|METHOD|PROPERTY)\b",
    re.IGNORECASE | re.MULTILINE
)
_POU_END = re.compile(r"\bEND_(FUNCTION_BLOCK|PROGRAM|INTERFACE)\b", re.IGNORECASE)
_TOKEN_WORDS = {
    "SEMICOLON": "';'", "LPAR": "'('", "RPAR": "')'", "ASSIGNMENT": "':='",
    "IDENTIFIER": "a name", "COLON": "':'", "COMMA": "','",
}


@dataclass
class StSource:
    """One parsed ST file: its path, text and blark's transformed items."""

    path: str
    text: str
    items: list[Any]
    #: The namespace of the library the file belongs to (``TcUnit``), '' for a
    #: project's own files; a platform file may open several, space-separated
    #: (``SysFile SysTypes``).
    namespace: str = ""


def read_source(path: str | Path, diag: StDiagnostics, text: str | None = None,
                cache_text: bool = False) -> StSource:
    """Parse one ``.st`` file; syntax errors go to ``diag`` and their POUs are skipped.

    Parameters
    ----------
    path
        The file (also the name used in messages).
    diag
        Where problems are recorded.
    text
        The source text, when it is not to be read from ``path``.
    cache_text
        Keep the parse of a given ``text`` in the cache too (a file's text made
        another way, a TwinCAT file's; not for texts that are made once, as tests do).
    """
    name = str(path)
    if text is None:
        try:
            text = Path(path).read_text(encoding="utf-8-sig", errors="replace")
        except OSError as err:
            diag.add(name, 1, 1, f"cannot read the ST file: {err.strerror or err}")
            return StSource(name, "", [])
        cache_text = True
    cache = _cache_file(name, text) if cache_text else None
    cached = _read_cache(cache)
    if cached is not None:
        return StSource(name, text, cached)
    items = _parse(text, name, diag)
    if items is not None and cache is not None:
        _write_cache(cache, items)
    if items is not None:
        return StSource(name, text, items)
    good: list[Any] = []
    masked = mask_comments(text)
    starts = _pou_starts(masked)
    if starts[0] != 0 and masked[: starts[0]].strip():
        starts.insert(0, 0)
    for i, start in enumerate(starts):
        end = starts[i + 1] if i + 1 < len(starts) else len(text)
        chunk = "\n" * text.count("\n", 0, start) + text[start:end]
        part = _parse(chunk, name, diag, report=True)
        good.extend(part or [])
    return StSource(name, text, good)


def mask_comments(text: str) -> str:
    """``text`` with the inside of comments, pragmas and string literals blanked (line
    breaks kept), so that a search for keywords finds only code.

    ``(* *)`` comments nest as in TwinCAT; ``//`` runs to the end of the line; ``{ }``
    is a pragma; ``'...'`` and ``"..."`` are strings with ``$`` escapes.
    """
    out = list(text)
    i, n = 0, len(text)

    def blank(a: int, b: int) -> None:
        for k in range(a, min(b, n)):
            if out[k] != "\n":
                out[k] = " "

    while i < n:
        c = text[i]
        if text.startswith("(*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("(*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*)", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            blank(i, j)
            i = j
        elif text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            blank(i, j)
            i = j
        elif c == "{":
            j = text.find("}", i)
            j = n if j < 0 else j + 1
            blank(i, j)
            i = j
        elif c in "'\"":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "$" else 1
            blank(i, j + 1)
            i = j + 1
        else:
            i += 1
    return "".join(out)


def _cache_file(name: str, text: str) -> Path | None:
    """Where the parse of a file is kept: blark's Earley parser takes seconds per file.

    ``PLC_ST_CACHE`` names the folder (empty: no cache); default
    ``~/.cache/capsule-plc/st``. The key is the text and everything the parse depends
    on (blark's version, the grammar with its additions, the code of the new nodes).
    """
    folder = os.environ.get("PLC_ST_CACHE", str(Path.home() / ".cache" / "capsule-plc" / "st"))
    if not folder:
        return None
    key = hashlib.sha256(f"{grammar.digest()}\0{name}\0{text}".encode()).hexdigest()[:32]
    return Path(folder) / f"{key}.pickle"


def _read_cache(cache: Path | None) -> list[Any] | None:
    if cache is None or not cache.is_file():
        return None
    try:
        with cache.open("rb") as f:
            items = pickle.load(f)
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError):
        return None
    return items if isinstance(items, list) else None


def _write_cache(cache: Path, items: list[Any]) -> None:
    try:
        cache.parent.mkdir(parents=True, exist_ok=True)
        tmp = cache.with_suffix(f".{os.getpid()}.tmp")
        with tmp.open("wb") as f:
            pickle.dump(items, f, protocol=pickle.HIGHEST_PROTOCOL)
        tmp.replace(cache)
    except (OSError, pickle.PicklingError, RecursionError):
        pass  # a cache that cannot be written only costs time


def _parse(text: str, name: str, diag: StDiagnostics, report: bool = False
           ) -> list[Any] | None:
    """blark's items of ``text``; None when it does not parse (reported when
    ``report``). An exception of the parser or the transformer itself (not a syntax
    error: a bug or a limit of blark) is reported the same way, at ``text``'s first
    line of code, instead of ending the whole check."""
    try:
        result = parse_source_code(text, fn=name, parser=grammar.parser())
        if result.exception is not None:
            if report:
                _syntax_issue(result.exception, text, name, diag)
            return None
        return _items(grammar_nodes.transform(result))
    except Exception as err:  # any failure of blark is an error of the file
        if not report:
            return None  # the file is parsed again POU by POU, which reports it
        line = getattr(err, "line", None)
        if not isinstance(line, int) or line < 1:
            stripped = text.lstrip()
            line = text.count("\n", 0, len(text) - len(stripped)) + 1
        diag.add(name, line, 1, f"the parser failed on this part of the file: "
                 f"{type(err).__name__}: {err}")
        return []


def _items(code: Any) -> list[Any]:
    if isinstance(code, tf.SourceCode):
        return list(code.items)
    return [code]


def _syntax_issue(exc: Exception, text: str, name: str, diag: StDiagnostics) -> None:
    line = getattr(exc, "line", 1) or 1
    column = getattr(exc, "column", 1) or 1
    expected = set(getattr(exc, "expected", None) or getattr(exc, "allowed", None) or ())
    if isinstance(exc, lark.UnexpectedEOF) or line < 1:
        line = max(text.count("\n"), 1)
        column = 1
    lines = text.splitlines()
    found = ""
    if 0 < line <= len(lines):
        rest = lines[line - 1][column - 1:]
        m = re.match(r"\s*(\w+|\S)", rest)
        found = m.group(1) if m else ""
    ends = sorted(e.lstrip("_") for e in expected if e.lstrip("_").startswith("END_"))
    after = "\n".join(lines[line - 1:]).upper()
    if ends and (not found or found.upper().startswith("END_") or found.upper() in
                 ("FUNCTION_BLOCK", "FUNCTION", "PROGRAM", "TYPE")
                 or not any(re.search(rf"\b{e}\b", after) for e in ends)):
        message = f"missing {' or '.join(ends)} before {found or 'the end of the file'!r}"
    elif {"IDENTIFIER", "INTEGER"} <= expected:
        message = f"syntax error: expected an expression, found {found or 'end of file'!r}"
    else:
        words = sorted({_TOKEN_WORDS.get(e, e.lstrip("_")) for e in expected})
        shown = ", ".join(words[:8]) + (", ..." if len(words) > 8 else "")
        message = f"syntax error: unexpected {found or 'end of file'!r}; expected {shown}"
    diag.add(name, line, column, message)


def _pou_starts(masked: str) -> list[int]:
    """Where the POUs of a text (comments masked) start, to parse them one by one; a
    METHOD or PROPERTY declared inside its FUNCTION_BLOCK, PROGRAM or INTERFACE (closed by
    its END_ before the next POU) stays with it."""
    found = list(_POU_START.finditer(masked))
    starts: list[int] = []
    container: tuple[str, int] | None = None  # the open POU that may hold members
    for k, m in enumerate(found):
        kind = m.group(1).upper()
        if kind in ("METHOD", "PROPERTY") and container is not None and _closed_after(
                masked, container, m.start(), found, k):
            continue
        container = (kind, m.start()) if kind in ("FUNCTION_BLOCK", "PROGRAM",
                                                  "INTERFACE") else None
        starts.append(m.start())
    return starts or [0]


def _closed_after(masked: str, container: tuple[str, int], at: int,
                  found: list[re.Match[str]], k: int) -> bool:
    """Whether ``container``'s END_ comes after position ``at`` and before the next POU
    that is no member (so that what is at ``at`` lies inside it)."""
    kind, _ = container
    nxt = next((m.start() for m in found[k + 1:]
                if m.group(1).upper() not in ("METHOD", "PROPERTY")), len(masked))
    return any(end.group(1).upper() == kind for end in _POU_END.finditer(masked, at, nxt))
