"""Load ST sources: parse, check, generate one Python module, execute it.

The result, :class:`StLibrary`, maps POU names to the generated FunctionBlock classes
and functions and keeps the generated text of each POU (``plc st show``). Libraries are
cached by their files' paths and modification times, so a project that names the same
sources for several blocks compiles them once; a library compiled by another process
(:mod:`io_config.structured_text.prebuilt`, an online change's) is only executed.
"""

from __future__ import annotations

import hashlib
import linecache
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from io_config.structured_text.checked_store_code import CHECKED_RUNTIME_IMPORTS
from io_config.structured_text.code_generation import PouCode
from io_config.structured_text.errors import StCompileError, StDiagnostics
from io_config.structured_text.platform_library import with_platform
from io_config.structured_text.pointer_code import RUNTIME_IMPORTS as POINTER_RUNTIME_IMPORTS
from io_config.structured_text.pou_compiler import LibraryCompiler
from io_config.structured_text.prebuilt import (
    LibraryKey,
    PrebuiltLibrary,
    record_failure,
    record_made,
    take_prebuilt,
)
from io_config.structured_text.source import StSource, read_source
from io_config.structured_text.standard_calls import RUNTIME_IMPORTS
from io_config.structured_text.twincat_files import twincat_to_st
from io_config.structured_text.types import StructType
from runtime.function_block import FunctionBlock

_HEADER = """\
# Python generated from Structured Text by capsule-plc (io_config/structured_text).
import copy as _copy
from math import inf, nan  # a folded REAL constant that overflowed reads as inf, -inf, nan
from function_blocks.st_runtime.st_block import StRuntimeError as _StRuntimeError
from function_blocks.standard import STANDARD_BLOCKS as _STANDARD_BLOCKS
from function_blocks.motion import MOTION_BLOCKS as _MOTION_BLOCKS


class _GlobalVariables:  # VAR_GLOBAL of the library (fields f_NAME), shared by its POUs
    pass


_G = _GlobalVariables()
"""


def _with_inputs(block: Any, values: list[tuple[str, Any]]) -> Any:
    """An FB instance whose inputs start at the declaration's values.

    For ``t : TON := (PT := T#1s)`` and ``t : TON(PT := T#1s)``.
    """
    for key, value in values:
        block.__dict__[key] = value
    return block


@dataclass
class StLibrary:
    """Compiled POUs of a set of ST sources.

    Attributes
    ----------
    blocks
        FUNCTION_BLOCK and PROGRAM classes by upper-case name.
    functions
        FUNCTIONs by upper-case name, each ``f(ctx, *inputs)``.
    source
        The whole generated module.
    pou_sources
        Generated text of each POU by upper-case name.
    files
        The ST files it was made from.
    """

    blocks: dict[str, type[FunctionBlock]] = field(default_factory=dict)
    functions: dict[str, Any] = field(default_factory=dict)
    source: str = ""
    pou_sources: dict[str, str] = field(default_factory=dict)
    files: list[str] = field(default_factory=list)
    names: dict[str, str] = field(default_factory=dict)
    #: The library's VAR_GLOBALs (attributes ``f_NAME``; ``f_GVL__NAME`` for those of
    #: a ``qualified_only`` GVL), as the generated code holds them.
    global_variables: Any = None
    built: PrebuiltLibrary | None = None
    """What :func:`instantiate` made it from (the compiled module, for another process)."""
    namespace: dict[str, Any] = field(default_factory=dict)
    """The generated module's globals (its classes by their Python names)."""

    def block(self, name: str) -> type[FunctionBlock]:
        """The FunctionBlock class of a FUNCTION_BLOCK, by name (any case).

        Raises
        ------
        KeyError
            Naming the blocks that exist.
        """
        cls = self.blocks.get(name.upper())
        if cls is None:
            known = ", ".join(sorted(self.names.get(k, k) for k in self.blocks)) or "(none)"
            raise KeyError(f"no FUNCTION_BLOCK {name!r} in {', '.join(self.files)}; "
                           f"found: {known}")
        return cls


_CACHE: dict[LibraryKey, StLibrary] = {}


def load_library(paths: Iterable[str | Path],
                 namespaces: dict[str, str] | None = None) -> StLibrary:
    """Compile the ST files ``paths`` together (they may use each other's POUs).

    Parameters
    ----------
    namespaces
        The library namespace of files that belong to a library, by path as given
        (``TcUnit``: its POUs are also ``TcUnit.Name``).

    Raises
    ------
    StCompileError
        With every problem of every file, each ``FILE:LINE:COL: message``.
    """
    files = [str(p) for p in paths]
    spaces = {str(k): v for k, v in (namespaces or {}).items()}
    stamp = []
    for f in files:
        try:
            stamp.append((f, Path(f).stat().st_mtime))
        except OSError:
            stamp.append((f, -1.0))
    stamp.extend((f"<namespace {spaces[f]}>", 0.0) for f in files if f in spaces)
    key: LibraryKey = tuple(stamp)
    if key in _CACHE:
        return _CACHE[key]
    prebuilt = take_prebuilt(key)
    if isinstance(prebuilt, PrebuiltLibrary):
        lib = instantiate(prebuilt)
    elif prebuilt is not None:  # the other process's compile errors
        raise StCompileError(list(prebuilt))
    else:
        diag = StDiagnostics()
        sources = [_read(f, diag) for f in files]
        for src in sources:
            src.namespace = spaces.get(src.path, "")
        try:
            lib = compile_sources(sources, diag)
        except StCompileError as err:
            record_failure(key, err.issues)
            raise
        if lib.built is not None:
            record_made(key, lib.built)
    # One library per set of files: the one of their older versions goes (a running
    # PLC's online changes compile the same files again and again).
    for old in [k for k in _CACHE if [f for f, _ in k] == [f for f, _ in key]]:
        del _CACHE[old]
    _CACHE[key] = lib
    return lib


def read_st_file(path: str, diag: StDiagnostics) -> StSource:
    """One ST file parsed (a TwinCAT file's ST), its problems in ``diag``."""
    return _read(path, diag)


def adopt(key: LibraryKey, built: PrebuiltLibrary) -> StLibrary:
    """Execute a library another process compiled from the files and times of ``key``
    and cache it as :func:`load_library` would have (no parsing, no compiling)."""
    lib = instantiate(built)
    files = [f for f, _ in key]
    for old in [k for k in _CACHE if [f for f, _ in k] == files]:
        del _CACHE[old]
    _CACHE[key] = lib
    return lib


def _read(path: str, diag: StDiagnostics) -> StSource:
    """A plain ST file, or a TwinCAT 3 file (``.TcPOU``, ``.TcDUT``, ``.TcGVL``,
    ``.TcIO``)."""
    if Path(path).suffix in (".TcPOU", ".TcDUT", ".TcGVL", ".TcIO"):
        try:
            return read_source(path, diag, text=twincat_to_st(path), cache_text=True)
        except ValueError as err:
            diag.add(path, 1, 1, str(err))
            return StSource(path, "", [])
    return read_source(path, diag)


def compile_text(text: str, name: str = "<st>", platform: bool = True) -> StLibrary:
    """Compile ST given as text (tests, ``plc st`` on stdin).

    Parameters
    ----------
    platform
        Add the platform library's items the text names (:mod:`platform_library`).

    Raises
    ------
    StCompileError
        With every problem found.
    """
    diag = StDiagnostics()
    return compile_sources([read_source(name, diag, text=text)], diag, platform=platform)


def compile_sources(sources: list[StSource], diag: StDiagnostics,
                    partial: bool = False, platform: bool = True) -> StLibrary:
    """Check and compile parsed sources; raise with every issue when any.

    Parameters
    ----------
    partial
        Leave out the POUs of files with errors instead of raising (library
        surveys); ``diag`` keeps the issues.
    platform
        Add the platform library's files that the sources need (TwinCAT's
        ``T_MaxString``, ``ADSLOGSTR``, ... by their bare names; see
        :mod:`io_config.structured_text.platform_library`).

    Raises
    ------
    StCompileError
        With every problem found (unless ``partial``).
    """
    if platform:
        sources = with_platform(sources, diag)
    comp = LibraryCompiler(sources, diag)
    comp.collect()
    comp.compile_all()
    if partial:
        bad = {i.file for i in diag.issues}
        comp.codes = [c for c in comp.codes if c.file not in bad and _valid_python(c, diag)]
        _drop_dependents(comp, diag)
    else:
        diag.raise_if_any()
    files = [s.path for s in sources]
    digest = hashlib.sha1("\0".join(files).encode()).hexdigest()[:10]
    filename = f"<st {digest}>"
    text, line_map, spans = _assemble(comp, files)
    built = PrebuiltLibrary(
        files=tuple(files), source=text, filename=filename,
        module_name=f"st_generated_{digest}", code=compile(text, filename, "exec"),
        line_map=line_map, spans=spans, python_functions=dict(comp.python_functions),
        blocks={name: (fb.py_name, fb.name) for name, fb in comp.library.fb_types.items()
                if fb.py_name.startswith("_fb_")},
        functions={name: (sig.py_name, sig.name)
                   for name, sig in comp.library.functions.items()})
    return instantiate(built)


def instantiate(built: PrebuiltLibrary) -> StLibrary:
    """Run a compiled library's module (it only defines classes and functions) and
    collect its POUs: no parsing, no compiling.

    Raises
    ------
    StCompileError
        A platform function it names cannot be imported.
    """
    namespace: dict[str, Any] = {"__name__": built.module_name, "_FILE": built.filename,
                                 "_LINES": built.line_map, "_with_inputs": _with_inputs}
    for py_name, target in built.python_functions.items():
        namespace[py_name] = _python_function(target)
    text = built.source
    linecache.cache[built.filename] = (len(text), None, text.splitlines(True),
                                       built.filename)
    exec(built.code, namespace)
    lib = StLibrary(source=text, files=list(built.files), global_variables=namespace["_G"],
                    built=built, namespace=namespace)
    for name, (py_name, display) in built.blocks.items():
        if py_name in namespace:
            lib.blocks[name] = namespace[py_name]
            lib.names[name] = display
    for name, (py_name, display) in built.functions.items():
        if py_name in namespace:
            lib.functions[name] = namespace[py_name]
            lib.names[name] = display
    lines = text.splitlines()
    for name, (a, b) in built.spans.items():
        lib.pou_sources[name] = "\n".join(lines[a:b]) + "\n"
    for name, cls in lib.blocks.items():
        cls.st_source = lib.pou_sources.get(name, "")  # type: ignore[attr-defined]
    return lib


def _assemble(comp: LibraryCompiler, files: list[str]
              ) -> tuple[str, dict[int, tuple[str, int]], dict[str, tuple[int, int]]]:
    out = [_HEADER, RUNTIME_IMPORTS, POINTER_RUNTIME_IMPORTS, CHECKED_RUNTIME_IMPORTS]
    for name in sorted(comp.std_used | {fb.name for fb in comp.library.fb_types.values()
                                        if fb.py_name.startswith("_std_")}):
        table = "_MOTION_BLOCKS" if name.upper().startswith("MC_") else "_STANDARD_BLOCKS"
        out.append(f"_std_{name.upper()} = {table}[{name!r}]\n")
    text_lines = "".join(out).splitlines()
    line_map: dict[int, tuple[str, int]] = {}
    spans: dict[str, tuple[int, int]] = {}
    for code in comp.codes:
        text_lines.append("")
        start = len(text_lines)
        if code.file:
            text_lines.append(f"# {code.kind} {code.name} from {code.file}")
        for level, text, st_line in code.lines:
            text_lines.append("    " * level + text)
            if code.file and st_line:
                line_map[len(text_lines)] = (code.file, st_line)
        spans[code.name.upper()] = (start, len(text_lines))
    return "\n".join(text_lines) + "\n", line_map, spans


def _drop_dependents(comp: LibraryCompiler, diag: StDiagnostics) -> None:
    """Leave out, to a fixed point, the POUs that use a POU left out (partial mode)."""
    import re
    defined = {f"_fb_{k}" for k in comp.library.fb_types} | {
        f.py_name for f in comp.library.functions.values()} | {
        t.py_name for t in comp.library.types.values() if isinstance(t, StructType)}
    while True:
        kept = {re.match(r"(?:class|def) (\w+)", c.lines[0][1]).group(1)  # type: ignore[union-attr]
                for c in comp.codes if c.lines and re.match(r"(?:class|def) \w+", c.lines[0][1])}
        kept |= set(comp.python_functions)
        missing = defined - kept
        dropped = False
        for c in list(comp.codes):
            text = " ".join(line for _, line, _ in c.lines)
            used = set(re.findall(r"\b_(?:fb|fn|st)_\w+", text)) & missing
            if used:
                comp.codes.remove(c)
                diag.add(c.file, 1, 1, f"uses {sorted(used)[0].split('_', 2)[2]}, which does "
                         "not compile")
                dropped = True
        if not dropped:
            return


def _valid_python(code: PouCode, diag: StDiagnostics) -> bool:
    """Whether a POU's generated text compiles alone (a compiler bug otherwise)."""
    text = "\n".join("    " * level + line for level, line, _ in code.lines)
    try:
        compile(text, "<check>", "exec")
    except SyntaxError as err:
        diag.add(code.file, 1, 1, f"internal: generated Python does not compile: {err}")
        return False
    return True


def _python_function(target: str) -> Any:
    """The Python callable named by ``{attribute 'python' := 'module:function'}``."""
    import importlib
    module_name, _, attr = target.partition(":")
    try:
        return getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError) as err:
        raise StCompileError([f"<st>:1:1: cannot import the platform function {target!r}: "
                              f"{err}"]) from err
