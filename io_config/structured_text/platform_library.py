"""The ST platform library: the Tc2_System, Tc2_Standard and Tc2_Utilities items that
TwinCAT code names without declaring (``T_MaxString``, ``ADSLOGSTR``,
``GETCPUCOUNTER``, ``F_LTrim``, ...), shipped as ST files in io_config/platform/tc2.

A TwinCAT project references those libraries; here they resolve by their bare names
whenever a library is compiled. Each platform file joins the compilation when the
sources name something it declares (and the files it needs in turn), so a library that
uses none of them compiles exactly as before. A file is left out when the sources
declare one of its POUs or types themselves: the project's own definition wins.
What needs the host (the log, the task clock, files) is an ST declaration whose body is
a Python function, by the ``{attribute 'python' := 'module:function'}`` pragma.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from io_config.structured_text.errors import StDiagnostics
from io_config.structured_text.source import StSource, read_source

#: Folder of the platform's ST files.
PLATFORM_DIR = Path(__file__).resolve().parent.parent / "platform" / "tc2"

_WORD = re.compile(r"[A-Za-z_]\w*")
_DECLARED = re.compile(
    r"\b(?:FUNCTION_BLOCK|FUNCTION|PROGRAM|INTERFACE)\s+(?:(?:ABSTRACT|FINAL|PUBLIC|"
    r"INTERNAL)\s+)*([A-Za-z_]\w*)|\bTYPE\s+([A-Za-z_]\w*)", re.IGNORECASE)
_GLOBAL_BLOCK = re.compile(r"\bVAR_GLOBAL\b(.*?)\bEND_VAR\b", re.IGNORECASE | re.DOTALL)
_GLOBAL_NAME = re.compile(r"^\s*([A-Za-z_]\w*)\s*:", re.MULTILINE)
_COMMENT = re.compile(r"\(\*.*?\*\)|//[^\n]*", re.DOTALL)


#: A first line ``// platform namespaces: SysFile SysTypes``: the library namespaces
#: whose names reach the file's items (``SysFile.SysFileOpen`` is ``SysFileOpen``).
_NAMESPACES = re.compile(r"\A//\s*platform namespaces:([^\n]*)")


@dataclass(frozen=True)
class PlatformFile:
    """One platform ST file: what it declares and the words it uses (upper case), and
    the namespaces it opens (space-separated, as :attr:`StSource.namespace` holds)."""

    path: Path
    pous: frozenset[str]
    globals: frozenset[str]
    words: frozenset[str]
    namespaces: str = ""


def declared_pous(text: str) -> set[str]:
    """Upper-case names of the POUs and types that ``text`` declares."""
    code = _COMMENT.sub(" ", text)
    return {(m.group(1) or m.group(2)).upper() for m in _DECLARED.finditer(code)}


def _scan(path: Path) -> PlatformFile:
    text = path.read_text(encoding="utf-8")
    code = _COMMENT.sub(" ", text)
    names = {n.upper() for block in _GLOBAL_BLOCK.findall(code)
             for n in _GLOBAL_NAME.findall(block)}
    spaces = _NAMESPACES.match(text)
    return PlatformFile(path, frozenset(declared_pous(text)), frozenset(names),
                        frozenset(w.upper() for w in _WORD.findall(code)),
                        " ".join(spaces.group(1).split()) if spaces else "")


_FILES: list[PlatformFile] = []


def platform_files() -> list[PlatformFile]:
    """Every platform file, scanned once per process."""
    if not _FILES:
        _FILES.extend(_scan(p) for p in sorted(PLATFORM_DIR.glob("*.st")))
    return _FILES


def with_platform(sources: list[StSource], diag: StDiagnostics) -> list[StSource]:
    """``sources`` and the platform files they need, those files first."""
    own = set().union(*(declared_pous(s.text) for s in sources)) if sources else set()
    wanted = {w.upper() for s in sources for w in _WORD.findall(s.text)}
    candidates = [f for f in platform_files() if not f.pous & own]
    chosen: list[PlatformFile] = []
    while True:
        new = [f for f in candidates if f not in chosen and (f.pous | f.globals) & wanted]
        if not new:
            break
        chosen.extend(new)
        for f in new:
            wanted |= f.words
    chosen.sort(key=lambda f: f.path.name)
    platform = []
    for f in chosen:
        src = read_source(f.path, diag)
        src.namespace = f.namespaces
        platform.append(src)
    return [*platform, *sources]
