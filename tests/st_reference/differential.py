"""Run programs both ways, compiled by the project and evaluated by the reference, and
compare every variable after one call."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from function_blocks.st_runtime.st_block import StRuntimeError
from io_config.structured_text.errors import StCompileError, StDiagnostics
from io_config.structured_text.source import StSource, read_source
from io_config.structured_text.st_library import StLibrary, compile_sources
from runtime.function_block import CycleContext
from tests.st_reference.composites import split_dims
from tests.st_reference.program import PRELUDE, Program, program_text
from tests.st_reference.semantics import StError, TooLong, run
from tests.st_reference.time_values import Undefined

_FAILED = "failed"  # the reference's outcome of a program that fails at run time
_prelude: list[StSource] = []


def _compile(text: str) -> StLibrary:
    """``text`` compiled with the prelude's functions (parsed once: parses cost)."""
    if not _prelude:
        _prelude.append(read_source("prelude.st", StDiagnostics(), text=PRELUDE))
    diag = StDiagnostics()
    return compile_sources([_prelude[0], read_source("diff.st", diag, text=text)], diag)


@dataclass
class Tally:
    """Counts of a run of the differential test, and what disagreed."""

    compared: int = 0
    skipped: int = 0  # too long for the reference's budget
    undefined: int = 0  # a TIME where TwinCAT and the project's documented rule part
    findings: list[str] = field(default_factory=list)


#: Counts per second of the types the compiled code holds in seconds (TIME, LTIME).
_PER_SECOND = {"TIME": 1000, "LTIME": 10**9}


def as_reference(got: Any, t: str, program: Program) -> Any:
    """A compiled value in the reference's form, by its declared type: a TIME or LTIME
    (seconds) as its count of ms or ns (when on that grid; else as it is, which then
    disagrees), a struct's fields as a dict, an array's elements."""
    dims = split_dims(t)
    if dims is not None and isinstance(got, list):
        depth, elem = len(dims[0]), dims[1]

        def nested(items: Any, level: int) -> Any:
            if level == depth:
                return as_reference(items, elem, program)
            return [nested(x, level + 1) for x in items] if isinstance(items, list) else items

        return nested(got, 0)
    struct = next((s for s in program.structs if s.name == t), None)
    if struct is not None:
        return {f: as_reference(getattr(got, f"f_{f.upper()}", None), ft, program)
                for f, ft, _ in struct.fields}
    if t in _PER_SECOND and isinstance(got, (int, float)) and not isinstance(got, bool):
        count = got * _PER_SECOND[t]
        whole = round(count)
        # On the grid when within the double's own error (a few units in its last place).
        return whole if abs(count - whole) <= 1e-3 + abs(count) * 1e-15 else got
    return got


def _same(ref: Any, got: Any) -> bool:
    if isinstance(ref, dict):
        return (isinstance(got, dict) and ref.keys() == got.keys()
                and all(_same(ref[k], got[k]) for k in ref))
    if isinstance(ref, list):
        return (isinstance(got, list) and len(ref) == len(got)
                and all(_same(a, b) for a, b in zip(ref, got, strict=True)))
    if isinstance(ref, bool) or isinstance(got, bool):
        return isinstance(ref, bool) and isinstance(got, bool) and ref == got
    if isinstance(ref, int):
        return isinstance(got, int) and ref == got
    if isinstance(ref, str):
        return isinstance(got, str) and ref == got
    r, g = float(ref), float(got)
    if math.isnan(r) or math.isnan(g):
        return math.isnan(r) and math.isnan(g)
    return r == g and math.copysign(1.0, r) == math.copysign(1.0, g)


def _expected(program: Program) -> dict[str, Any] | str | Undefined | None:
    """The reference's variables, ``_FAILED``, None when it ran out of budget, or the
    :class:`Undefined` it raised."""
    try:
        return run(program)
    except StError:
        return _FAILED
    except TooLong:
        return None
    except Undefined as err:
        return err


def _check(block_cls: Any, expected: dict[str, Any] | str, program: Program,
           shared: Any) -> str | None:
    block = block_cls("t")
    try:
        block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    except StRuntimeError as err:
        return None if expected == _FAILED else f"compiled failed ({err}), reference ran"
    if not isinstance(expected, dict):
        return "the reference failed (division by zero), the compiled program ran"
    state = block.__dict__

    declared = program.types()

    def compiled(name: str) -> Any:  # an input is a port, under its own name
        if name in program.globals:
            got = getattr(shared, f"f_{name.upper()}")
        else:
            got = state[name] if name in program.inputs else state[f"_v_{name.upper()}"]
        return as_reference(got, declared[name], program)

    diffs = [f"{name}: reference {ref!r}, compiled {compiled(name)!r}"
             for name, ref in expected.items() if not _same(ref, compiled(name))]
    return "; ".join(diffs) or None


def compare_batch(programs: list[Program], tally: Tally) -> None:
    """Compile ``programs`` as one ST file (one FUNCTION_BLOCK each: blark's parse is
    the cost), run each block once and compare with the reference into ``tally``."""
    outcomes = [(p, _expected(p)) for p in programs]
    tally.skipped += sum(1 for _, e in outcomes if e is None)
    tally.undefined += sum(1 for _, e in outcomes if isinstance(e, Undefined))
    cases = [(p, e) for p, e in outcomes if e is not None and not isinstance(e, Undefined)]
    texts = [program_text(p, f"FB_T{i}") for i, (p, _) in enumerate(cases)]
    try:
        lib = _compile("".join(texts))
    except Exception:  # refusal or crash: each program again alone, to name it
        lib = None
    for i, (program, expected) in enumerate(cases):
        assert expected is not None
        tally.compared += 1
        try:
            own = lib or _compile(texts[i])
            problem = _check(own.block(f"FB_T{i}"), expected, program,
                             own.global_variables)
        except StCompileError as err:
            problem = f"refused: {err}"
        except Exception as err:  # a crash of the compiler or its code is a finding too
            problem = f"crashed: {type(err).__name__}: {err}"
        if problem is not None:
            tally.findings.append(f"{problem}\n{texts[i]}")
