"""ST errors: every compile error as FILE:LINE:COL (syntax, unknown identifier, type
mismatch, JMP, assignment to a constant, missing END_*), all at once, from the
compiler, from ``plc validate`` and ``plc st check``; run-time errors name the ST line."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from function_blocks.st_runtime.st_block import StRuntimeError
from io_config.project import load_project
from io_config.structured_text.errors import StCompileError
from io_config.structured_text.st_library import compile_text
from runtime.errors import ConfigError
from runtime.function_block import CycleContext
from tools.cli import main

BROKEN = """\
FUNCTION_BLOCK FB_Broken
VAR_INPUT x : INT; END_VAR
VAR_OUTPUT y : INT; ok : BOOL; END_VAR
VAR s : STRING; END_VAR
VAR CONSTANT K : INT := 3; END_VAR
y := x + unknown_var;
JMP done;
ok := y + 1;
y := s;
y := NO_SUCH_FN(1);
K := 4;
END_FUNCTION_BLOCK

FUNCTION_BLOCK FB_Syntax
VAR_OUTPUT y : INT; END_VAR
y := 2 +;
END_FUNCTION_BLOCK

FUNCTION_BLOCK FB_NoEnd
VAR_OUTPUT y : INT; END_VAR
IF y > 1 THEN
  y := 1;
END_FUNCTION_BLOCK
"""

EXPECTED = [
    "broken.st:6:10: unknown identifier 'unknown_var'",
    "broken.st:7:1: JMP is not supported: structured control flow only (IF, CASE, loops, "
    "EXIT)",
    "broken.st:8:7: type mismatch in assignment: expected BOOL, found INT",
    "broken.st:9:6: type mismatch in assignment: expected INT, found STRING(80)",
    "broken.st:10:6: unknown function 'NO_SUCH_FN'",
    "broken.st:11:1: cannot assign to the constant 'K'",
    "broken.st:16:9: syntax error: expected an expression, found ';'",
    "broken.st:23:1: missing END_IF before 'END_FUNCTION_BLOCK'",
]


def _issues(text: str, name: str = "broken.st") -> list[str]:
    with pytest.raises(StCompileError) as info:
        compile_text(text, name)
    return info.value.issues


def test_every_error_of_a_file_at_once_with_line_and_column() -> None:
    assert _issues(BROKEN) == EXPECTED


@pytest.mark.parametrize(("body", "message"), [
    ("y := TRUE;", "6:1: type mismatch in assignment: expected INT, found BOOL"),
    ("IF y THEN y := 1; END_IF", "6:4: type mismatch: IF condition must be BOOL, found INT"),
    ("y := y + 'a';", "6:6: type mismatch: + needs numbers, found INT and STRING(1)"),
    ("y := 1.5 MOD 2;", "6:6: type mismatch: MOD needs integers"),
    ("b := y AND TRUE;", "6:6: type mismatch: AND needs two BOOL or two bit strings"),
    ("a[4] := 1;", "6:1: index 4 outside the bounds [0..3]"),
    ("y := a[TRUE];", "6:6: type mismatch: array index must be an integer, found BOOL"),
    ("t(IN := 5);", "6:3: type mismatch in input IN: expected BOOL, found ANY_INT"),
    ("t(XX := TRUE);", "6:3: TON has no input or output 'XX'"),
    ("t(Q := TRUE);", "6:3: 'Q' of TON is an output: use Q => variable"),
    ("t.Q := TRUE;", "6:1: cannot assign to the output 'Q' of an instance"),
    ("y := LIMIT(1, 2);", "6:6: LIMIT takes 3 argument(s), found 2"),
    ("EXIT;", "6:1: EXIT outside a loop"),
    ("CONTINUE;", "6:1: CONTINUE outside a loop"),
    ("y := p^;", "6:6: cannot dereference p^: ^ needs a POINTER, found INT"),
    ("p := ADR(K);", "6:6: ADR of the constant K: a constant has no address"),
])
def test_semantic_error_classes(body: str, message: str) -> None:
    text = textwrap.dedent(f"""\
        FUNCTION_BLOCK FB_T
        VAR_OUTPUT y : INT; b : BOOL; END_VAR
        VAR a : ARRAY[0..3] OF INT; t : TON; p : INT; END_VAR
        VAR CONSTANT K : INT := 3; END_VAR
        (* body *)
        {body}
        END_FUNCTION_BLOCK
        """)
    issues = _issues(text, "t.st")
    assert len(issues) == 1 and issues[0].startswith("t.st:" + message.split(":")[0] + ":")
    assert message.split(": ", 1)[1] in issues[0], issues


def test_declaration_errors() -> None:
    issues = _issues(textwrap.dedent("""\
        FUNCTION_BLOCK FB_T
        VAR a : NO_SUCH_TYPE; b : INT; b : INT; c : POINTER TO NO_TYPE_2; END_VAR
        END_FUNCTION_BLOCK
        """), "d.st")
    text = "\n".join(issues)
    assert "d.st:2:9: unknown type 'NO_SUCH_TYPE'" in text
    assert "'b' is declared twice" in text
    assert "d.st:2:56: unknown type 'NO_TYPE_2'" in text


def test_division_by_zero_at_run_time_names_the_st_line() -> None:
    lib = compile_text(textwrap.dedent("""\
        FUNCTION F_Div : INT
        VAR_INPUT a, b : INT; END_VAR
        F_Div := a / b;
        END_FUNCTION
        FUNCTION_BLOCK FB_T
        VAR_INPUT d : INT; END_VAR
        VAR_OUTPUT r : INT; END_VAR
        r := F_Div(10, d);
        END_FUNCTION_BLOCK
        """), "rt.st")
    block = lib.block("FB_T")("t")
    with pytest.raises(StRuntimeError) as info:
        block.call(CycleContext())
    assert (info.value.st_file, info.value.st_line) == ("rt.st", 3)
    assert str(info.value) == "rt.st:3: division by zero: integer division or modulo by zero"


def test_index_out_of_bounds_at_run_time_names_the_st_line() -> None:
    lib = compile_text(textwrap.dedent("""\
        FUNCTION_BLOCK FB_T
        VAR_INPUT i : INT; END_VAR
        VAR_OUTPUT r : INT; END_VAR
        VAR a : ARRAY[1..3] OF INT; END_VAR
        r := 1;
        r := a[i] + a[i + 1];
        END_FUNCTION_BLOCK
        """), "ix.st")
    block = lib.block("FB_T")("t")
    block.__dict__["i"] = 3
    with pytest.raises(StRuntimeError) as info:
        block.call(CycleContext())
    assert str(info.value) == "ix.st:6: index out of bounds: index 4 outside [1..3]"
    block.__dict__["i"] = 0
    with pytest.raises(StRuntimeError, match=r"ix.st:6: index out of bounds: index 0"):
        block.call(CycleContext())
    assert block.__dict__["r"] == 1  # what ran before the error was kept


PROJECT = """\
tasks:
  main: {interval_ms: 10}
st_sources: [logic/*.st]
variables:
  go: {type: BOOL}
  q: {type: BOOL}
  n: {type: INT}
blocks:
  blink:
    type: FB_Count
    params: {limit: 3}
    inputs: {go: go}
    outputs: {n: n}
  other:
    type: "st:logic/count.st:FB_Count"
    inputs: {go: q}
"""

COUNT = """\
FUNCTION_BLOCK FB_Count
VAR_INPUT go : BOOL; {attribute 'parameter'} limit : INT := 10; END_VAR
VAR_OUTPUT n : INT; END_VAR
IF go AND n < limit THEN n := n + 1; END_IF
END_FUNCTION_BLOCK
"""


def _project(tmp_path: Path, st_text: str, yaml_text: str = PROJECT) -> Path:
    (tmp_path / "logic").mkdir()
    (tmp_path / "logic" / "count.st").write_text(st_text)
    p = tmp_path / "project.yaml"
    p.write_text(yaml_text)
    return p


def test_project_loads_st_blocks_by_st_sources_and_st_prefix(tmp_path: Path) -> None:
    project = load_project(_project(tmp_path, COUNT))
    spec = project.blocks["blink"]
    assert spec.cls.__name__ == "FB_Count" and spec.params == {"limit": 3}
    assert project.blocks["other"].cls is spec.cls


def test_validate_of_a_project_with_broken_st_prints_every_error_no_traceback(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _project(tmp_path, BROKEN.replace("FB_Broken", "FB_Count"))
    with pytest.raises(ConfigError):
        load_project(path)
    rc = main(["validate", str(path)])
    err = capsys.readouterr().err
    assert rc == 2
    assert "Traceback" not in err
    st_file = str(tmp_path / "logic" / "count.st")
    lines = err.strip().splitlines()
    assert lines == [f"{st_file}:{e.split(':', 1)[1]}" for e in EXPECTED], lines


def test_unknown_st_block_type_is_a_yaml_error(tmp_path: Path) -> None:
    text = PROJECT.replace("type: FB_Count", "type: FB_Nope")
    with pytest.raises(ConfigError) as info:
        load_project(_project(tmp_path, COUNT, text))
    assert any("blocks.blink.type" in i and "FB_Nope" in i for i in info.value.issues)


def test_st_check_and_show_commands(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                    ) -> None:
    f = tmp_path / "count.st"
    f.write_text(COUNT)
    assert main(["st", "check", str(f)]) == 0
    assert main(["st", "show", f"{f}:FB_Count"]) == 0
    out = capsys.readouterr().out
    assert "class _fb_FB_COUNT(_StFunctionBlock):" in out and "def call(self, ctx):" in out
    bad = tmp_path / "bad.st"
    bad.write_text(BROKEN)
    assert main(["st", "check", str(bad)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == len(EXPECTED)



def test_a_run_time_error_in_st_is_a_task_fault_naming_the_st_line() -> None:
    from runtime.binding import BlockCall
    from runtime.faults import Fault
    from runtime.task import Task, TaskConfig

    lib = compile_text(textwrap.dedent("""\
        FUNCTION_BLOCK FB_Div
        VAR_INPUT d : INT; END_VAR
        VAR_OUTPUT q : INT; END_VAR
        VAR n : INT; END_VAR
        n := n + 1;
        IF n > 3 THEN
            q := 100 / d;
        END_IF
        END_FUNCTION_BLOCK
        """), "logic/div.st")
    faults: list[Fault] = []
    task = Task(TaskConfig("main", 0.01), [], [BlockCall(lib.block("FB_Div")("div"), [], [])],
                faults.append)
    for k in range(5):
        task.run_cycle(k * 0.01, 0.0, True, True)
    assert len(faults) == 2  # cycles 4 and 5
    assert faults[0].message == ("block div raised StRuntimeError: logic/div.st:7: division "
                                 "by zero: integer division or modulo by zero")


def test_a_syntax_error_beside_a_block_with_methods_inside_is_the_only_issue() -> None:
    # the file is parsed again POU by POU; a METHOD inside its FUNCTION_BLOCK (IEC 3rd
    # ed.) stays with it, so the block is not cut into pieces that fail too
    text = ("FUNCTION_BLOCK FB_A\nVAR x : INT; END_VAR\n  METHOD M : INT\n    M := x;\n"
            "  END_METHOD\nx := M();\nEND_FUNCTION_BLOCK\n"
            "FUNCTION_BLOCK FB_B\nVAR y : INT; END_VAR\ny := ;\nEND_FUNCTION_BLOCK\n")
    issues = _issues(text)
    assert len(issues) == 1 and issues[0].startswith("broken.st:10:"), issues
