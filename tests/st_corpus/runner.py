"""Run the ST cross-check corpus: compile each case, run it, compare with its expectation.

A case file (``cases/*.st``) holds cases one after the other, each opened by directives
in comments of the form ``(*@ ... *)``::

    (*@ case division_truncates  from: rusty tests/correctness/math_operators/division.rs *)
    (*@ expect main = 300 *)
    FUNCTION main : DINT
        main := (10 / 3) * 100;
    END_FUNCTION

Directives:

``case NAME [from: WHERE]``
    Starts a case; ``WHERE`` names the upstream test that inspired it.
``expect TARGET = VALUE`` / ``expect TARGET ~= VALUE``
    ``main`` is the result of ``FUNCTION main`` called once; ``P.x`` (``P.x.y``) a
    variable of the PROGRAM or FUNCTION_BLOCK ``P`` after ``cycles`` calls (an array is
    the list of its elements). ``VALUE`` is an integer, a real (``inf``, ``nan`` too),
    ``TRUE``/``FALSE``, a quoted string or a ``[...]`` list of these; ``~=`` compares
    reals within 1e-6 relative (1e-9 absolute).
``cycles N``
    Calls of each PROGRAM/FUNCTION_BLOCK named in an expectation (default 1).
``fails``
    The program must compile and then stop with ``StRuntimeError`` (a division by zero...).
``na REASON``
    Not applicable (another dialect's extension, or a rule where TwinCAT differs): not run,
    counted apart with its reason.

``python -m tests.st_corpus.runner [DIR ...]`` prints one line per case that does not agree
and the totals; exit 0 when every applicable case agrees.
"""

from __future__ import annotations

import ast
import math
import re
import sys
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

from function_blocks.st_runtime.st_block import StRuntimeError
from io_config.structured_text.errors import StCompileError
from io_config.structured_text.st_library import StLibrary, compile_text
from runtime.function_block import CycleContext

CASES_DIR = Path(__file__).parent / "cases"
_DIRECTIVE = re.compile(r"\(\*@\s*(\w+)\s*(.*?)\s*\*\)")
_EXPECT = re.compile(r"^([A-Za-z_][\w.]*?)\s*(~?=)\s*(.+)$")


class Outcome(Enum):
    """How one case compares with its expectation."""

    AGREES = "agrees"
    WRONG_VALUE = "wrong value"
    REFUSED = "refused"
    RUNTIME_ERROR = "run-time error"
    NOT_APPLICABLE = "not applicable"


@dataclass
class Expectation:
    """One ``expect`` directive: ``target`` compared with ``value``."""

    target: str
    value: Any
    approx: bool


@dataclass
class Case:
    """One program of the corpus with what it must give."""

    name: str
    origin: str
    file: str
    line: int
    text: str = ""
    expects: list[Expectation] = field(default_factory=list)
    cycles: int = 1
    fails: bool = False
    na: str = ""


@dataclass
class Result:
    """The outcome of one case and, when it does not agree, why."""

    case: Case
    outcome: Outcome
    detail: str = ""


def parse_cases(path: Path) -> list[Case]:
    """The cases of one case file, in order.

    Raises
    ------
    ValueError
        Naming the file and line of a malformed directive.
    """
    cases: list[Case] = []
    body: list[str] = []
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        match = _DIRECTIVE.fullmatch(line.strip())
        if match is None:
            body.append(line)
            continue
        verb, rest = match.group(1), match.group(2)
        if verb == "case":
            if cases:
                cases[-1].text = "\n".join(body) + "\n"
            body = []
            name, _, origin = rest.partition("from:")
            cases.append(Case(name.strip(), origin.strip(), str(path), number))
            continue
        if not cases:
            raise ValueError(f"{path}:{number}: '{verb}' before the first 'case'")
        _directive(cases[-1], verb, rest, f"{path}:{number}")
    if cases:
        cases[-1].text = "\n".join(body) + "\n"
    return cases


def _directive(case: Case, verb: str, rest: str, where: str) -> None:
    if verb == "expect":
        match = _EXPECT.match(rest)
        if match is None:
            raise ValueError(f"{where}: expected 'expect TARGET = VALUE', found {rest!r}")
        case.expects.append(Expectation(match.group(1).replace(" ", ""),
                                        _value(match.group(3), where), match.group(2) == "~="))
    elif verb == "cycles":
        case.cycles = int(rest)
    elif verb == "fails":
        case.fails = True
    elif verb == "na":
        case.na = rest or "not applicable"
    else:
        raise ValueError(f"{where}: unknown directive {verb!r}")


def _value(text: str, where: str) -> Any:
    text = re.sub(r"\bTRUE\b", "True", re.sub(r"\bFALSE\b", "False", text))
    if text.strip() in ("inf", "-inf", "nan"):
        return float(text)
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError) as err:
        raise ValueError(f"{where}: cannot read the value {text!r}") from err


def run_case(case: Case) -> Result:
    """Compile and run one case; compare each expectation."""
    if case.na:
        return Result(case, Outcome.NOT_APPLICABLE, case.na)
    try:
        lib = compile_text(case.text, f"{Path(case.file).stem}.{case.name}.st")
    except StCompileError as err:
        first = err.issues[0] if getattr(err, "issues", None) else err  # type: ignore[attr-defined]
        return Result(case, Outcome.REFUSED, str(first).splitlines()[0])
    ctx = CycleContext(now_s=0.0, dt_s=0.01, cycle=0)
    try:
        actual = _run(lib, case, ctx)
    except StRuntimeError as err:
        if case.fails:
            return Result(case, Outcome.AGREES)
        return Result(case, Outcome.RUNTIME_ERROR, str(err))
    if case.fails:
        return Result(case, Outcome.WRONG_VALUE, "ran without the run-time error expected")
    wrong = [f"{e.target}: expected {e.value!r}, got {actual[e.target]!r}"
             for e in case.expects if not _same(actual[e.target], e.value, e.approx)]
    if wrong:
        return Result(case, Outcome.WRONG_VALUE, "; ".join(wrong))
    return Result(case, Outcome.AGREES)


def _run(lib: StLibrary, case: Case, ctx: CycleContext) -> dict[str, Any]:
    values: dict[str, Any] = {}
    instances: dict[str, Any] = {}
    for pou in dict.fromkeys(e.target.split(".")[0] for e in case.expects):
        if pou.upper() in lib.blocks:
            block = lib.block(pou)(pou)
            for k in range(case.cycles):
                block.call(CycleContext(now_s=k * ctx.dt_s, dt_s=ctx.dt_s, cycle=k))
            instances[pou] = block
    if not case.expects and "MAIN" in lib.blocks:
        block = lib.block("main")("main")
        for k in range(case.cycles):
            block.call(CycleContext(now_s=k * ctx.dt_s, dt_s=ctx.dt_s, cycle=k))
    for e in case.expects:
        head = e.target.split(".")[0]
        if head in instances:
            values[e.target] = _path(instances[head], e.target)
        else:
            result = lib.functions[head.upper()](ctx)
            values[e.target] = result[0] if isinstance(result, tuple) else result
    return values


def _path(obj: Any, rest: str) -> Any:
    for field_name in rest.split(".")[1:]:
        obj = _field(obj, field_name)
    return obj


def _field(obj: Any, name: str) -> Any:
    fields = dict(vars(obj)) if hasattr(obj, "__dict__") else {}
    for slot in getattr(type(obj), "__slots__", ()):
        fields[slot] = getattr(obj, slot)
    for key in (name, f"_v_{name.upper()}", f"f_{name.upper()}", name.upper()):
        if key in fields:
            return fields[key]
    lower = {k.lower(): v for k, v in fields.items()}
    for key in (name.lower(), f"_v_{name.lower()}", f"f_{name.lower()}"):
        if key in lower:
            return lower[key]
    raise KeyError(f"no variable {name!r} (has {', '.join(sorted(fields))})")


def _same(actual: Any, expected: Any, approx: bool) -> bool:
    if isinstance(expected, list):
        if hasattr(actual, "tolist"):  # an array port is a numpy array
            actual = actual.tolist()
        actual = list(actual) if isinstance(actual, (list, tuple)) else actual
        return (isinstance(actual, list) and len(actual) == len(expected)
                and all(_same(a, b, approx) for a, b in zip(actual, expected, strict=True)))
    if isinstance(expected, bool) or isinstance(actual, bool):
        return bool(actual) == bool(expected) and not isinstance(actual, float)
    if approx:
        return math.isclose(float(actual), float(expected), rel_tol=1e-6, abs_tol=1e-9)
    if isinstance(expected, float) and isinstance(actual, float) and math.isnan(expected):
        return math.isnan(actual)
    return bool(actual == expected)


def run_all(dirs: list[Path]) -> list[Result]:
    """Every case of every ``*.st`` file under ``dirs``, in file order."""
    results: list[Result] = []
    for folder in dirs:
        for path in sorted(folder.rglob("*.st")):
            results.extend(run_case(case) for case in parse_cases(path))
    return results


def main(argv: list[str]) -> int:
    """Run the corpus, print what disagrees and the totals."""
    dirs = [Path(a) for a in argv] or [CASES_DIR]
    results = run_all(dirs)
    counts = {o: 0 for o in Outcome}
    for r in results:
        counts[r.outcome] += 1
        if r.outcome is not Outcome.AGREES:
            where = f"{Path(r.case.file).name}:{r.case.line}"
            print(f"{where}: {r.case.name}: {r.outcome.value}: {r.detail}")
    applicable = len(results) - counts[Outcome.NOT_APPLICABLE]
    print(f"{len(results)} cases, {applicable} applicable: "
          + ", ".join(f"{o.value} {n}" for o, n in counts.items()))
    return 0 if counts[Outcome.AGREES] == applicable else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
