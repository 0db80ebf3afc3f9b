"""``plc st survey DIR``: how much of an ST library (plain ``.st`` or TwinCAT 3
``.TcPOU/.TcDUT/.TcGVL`` files) loads and compiles, and why the rest does not.

Every file is parsed, all are compiled together (POUs use each other), the files with
errors are left out and the remaining module is executed; each FUNCTION_BLOCK is then
instantiated. A POU counts as compiled when its file has no error and its code runs.
Failures are sorted by their first cause: pointers and references (those the compiler
refuses, such as a pointer used as an integer address), a missing platform item, use of another POU
that failed, or another reason.
"""

from __future__ import annotations

import argparse
import collections
import re
import time
from pathlib import Path
from typing import Any

from io_config.structured_text.errors import StDiagnostics, StIssue
from io_config.structured_text.source import StSource, read_source
from io_config.structured_text.st_library import compile_sources
from io_config.structured_text.twincat_files import twincat_to_st
from runtime.function_block import CycleContext, FunctionBlock

_SUFFIXES = (".st", ".TcPOU", ".TcDUT", ".TcGVL", ".TcIO")
_POINTER = re.compile(r"POINTER|pointers|REFERENCE|ADR|SIZEOF|PVOID", re.I)

def _read(path: Path, diag: StDiagnostics) -> StSource:
    if path.suffix == ".st":
        return read_source(path, diag)
    try:
        text = twincat_to_st(path)
    except ValueError as err:
        diag.add(str(path), 1, 1, str(err))
        return StSource(str(path), "", [])
    return read_source(path, diag, text=text, cache_text=True)


def survey(root: str | Path, platform: str = "") -> dict[str, Any]:
    """Compile every ST file under ``root`` and count the POUs that made it.

    TwinCAT's system items (``T_MaxString``, ``ADSLOGSTR``, ...) come from the platform
    library (:mod:`io_config.structured_text.platform_library`); ``platform`` is more
    ST to compile with the library (a shim of what else it names but does not declare).

    Returns
    -------
    dict
        ``pous``, ``compiled``, ``share`` (compiled / pous), ``share_without_pointers``
        (the same, POUs failing on pointers left out), ``failed_by_cause``,
        ``blocks_instantiated``, ``blocks_ran_3_cycles`` (with default inputs),
        ``first_messages`` (most frequent causes),
        ``parse_s`` and ``compile_s``.
    """
    files = sorted(p for p in Path(root).rglob("*") if p.suffix in _SUFFIXES)
    diag = StDiagnostics()
    t0 = time.perf_counter()
    sources = [_read(p, diag) for p in files]
    result = survey_sources(sources, diag, platform)
    result.update({"root": str(root), "parse_s": round(time.perf_counter() - t0, 1)})
    return result


def survey_sources(sources: list[StSource], diag: StDiagnostics,
                   platform: str = "") -> dict[str, Any]:
    """:func:`survey` of sources already parsed (``diag`` holds their syntax errors)."""
    sources = [*sources, read_source("<platform>.st", diag, text=platform)]
    t1 = time.perf_counter()
    lib = compile_sources(sources, diag, partial=True)
    t2 = time.perf_counter()
    by_file: dict[str, list[StIssue]] = collections.defaultdict(list)
    for issue in diag.issues:
        by_file[issue.file].append(issue)
    pou_files = [s for s in sources if s.path != "<platform>.st" and _is_pou_file(s)]
    causes: collections.Counter[str] = collections.Counter()
    messages: collections.Counter[str] = collections.Counter()
    for s in pou_files:
        issues = by_file.get(s.path)
        if not issues:
            continue
        causes[_cause(issues)] += 1
        messages[re.sub(r"'[^']*'", "'…'", issues[0].message)] += 1
    instantiated = 0
    ran = 0
    broken: list[str] = []
    run_errors: list[str] = []
    for name, cls in lib.blocks.items():
        try:  # a survey counts failures, it does not stop at one
            block = _instantiate(cls)
            instantiated += 1
        except Exception as err:
            broken.append(f"{name}: {type(err).__name__}: {err}")
            continue
        try:
            for k in range(3):  # default inputs, a 10 ms task on the virtual clock
                block.call(CycleContext(now_s=k * 0.01, dt_s=0.01, cycle=k))
            ran += 1
        except Exception as err:
            run_errors.append(f"{name}: {err}")
    n = len(pou_files)
    compiled = n - sum(causes.values())
    pointer_fail = causes.get("pointers or references", 0)
    return {
        "files": len(sources) - 1, "pous": n, "compiled": compiled,
        "share": round(compiled / n, 4) if n else 0.0,
        "share_without_pointers": round(compiled / (n - pointer_fail), 4)
        if n - pointer_fail else 0.0,
        "failed_by_cause": dict(causes.most_common()),
        "blocks_compiled": len(lib.blocks), "functions_compiled": len(lib.functions),
        "blocks_instantiated": instantiated, "blocks_broken": broken[:20],
        "blocks_ran_3_cycles": ran, "block_run_errors": run_errors[:20],
        "first_messages": dict(messages.most_common(15)),
        "compile_s": round(t2 - t1, 2),
    }


def _is_pou_file(s: StSource) -> bool:
    from blark import transform as tf
    if s.path.endswith(".TcPOU"):
        return True
    return any(isinstance(i, (tf.FunctionBlock, tf.Function, tf.Program)) for i in s.items)


def _cause(issues: list[StIssue]) -> str:
    text = " ".join(i.message for i in issues)
    if _POINTER.search(text):
        return "pointers or references"
    if any(i.message.startswith("syntax error") or i.message.startswith("missing END_")
           for i in issues):
        return "syntax (blark grammar)"
    if all(i.message.startswith("uses ") for i in issues):
        return "uses a POU that failed"
    return "other"


def _instantiate(cls: type[FunctionBlock]) -> FunctionBlock:
    return cls("survey")


def st_survey(args: argparse.Namespace) -> int:
    """CLI: print the survey of ``args.root`` (and write it as JSON with ``--json``)."""
    import json

    result = survey(args.root)
    text = json.dumps(result, indent=2)
    if args.json:
        Path(args.json).write_text(text + "\n")
    print(text)
    return 0
