"""METHODs of function blocks (IEC 61131-3 3rd edition 6.6.5, TwinCAT 3): inputs,
outputs, in-outs and the result; VAR re-initialised on every call, VAR_INST kept;
calls as statements and in expressions, from outside (``fb.M()``) and inside the block
(``M()``, ``THIS^.M()``), ``THIS^.x``; access specifiers checked at compile time."""

from __future__ import annotations

from pathlib import Path

import pytest

from function_blocks.st_runtime.st_block import StRuntimeError
from io_config.structured_text.errors import StCompileError
from io_config.structured_text.st_library import load_library
from runtime.function_block import CycleContext
from tests.st_helpers import library

COUNTER = """\
FUNCTION_BLOCK FB_Counter
VAR_INPUT
  step : INT := 1;
END_VAR
VAR_OUTPUT
  count : INT;
  last : INT;
END_VAR
VAR
  total : INT;
END_VAR
count := count + step;
END_FUNCTION_BLOCK

METHOD Add : INT
VAR_INPUT
  n : INT;
  k : INT := 10;
END_VAR
VAR_OUTPUT
  doubled : INT;
END_VAR
VAR_IN_OUT
  acc : DINT;
END_VAR
VAR
  tmp : INT := 5;
END_VAR
VAR_INST
  calls : INT;
END_VAR
calls := calls + 1;
tmp := tmp + n;
doubled := 2 * n;
acc := acc + k;
last := tmp;
total := total + n;
Add := count + n + calls * 100;
END_METHOD

METHOD PRIVATE Secret : INT
Secret := 42;
END_METHOD

METHOD PROTECTED Guarded
total := 0;
END_METHOD
"""


def _run(text: str, name: str = "MAIN", cycles: int = 1) -> dict[str, object]:
    block = library(text).block(name)("m")
    for k in range(cycles):
        block.call(CycleContext(now_s=k * 0.01, dt_s=0.01, cycle=k))
    return block.__dict__


def _issues(text: str) -> list[str]:
    with pytest.raises(StCompileError) as info:
        library(text)
    return info.value.issues


def test_a_method_takes_inputs_in_outs_and_gives_its_result_and_outputs() -> None:
    d = _run(COUNTER + """
PROGRAM MAIN
VAR c : FB_Counter; r1, r2, d1 : INT; a : DINT := 1000; END_VAR
c(step := 3);
r1 := c.Add(n := 1, doubled => d1, acc := a);
r2 := c.Add(4, 20, a);
END_PROGRAM
""")
    c = d["_v_C"].__dict__  # type: ignore[attr-defined]
    # count = 3; first call: calls = 1, 3 + 1 + 100; second: calls = 2, 3 + 4 + 200.
    assert (d["_v_R1"], d["_v_D1"], d["_v_R2"]) == (104, 2, 207)
    assert d["_v_A"] == 1000 + 10 + 20  # the in-out, k at its default 10, then 20
    assert c["last"] == 9  # tmp starts at 5 on every call: 5 + 4
    assert c["_v_TOTAL"] == 5 and c["count"] == 3


def test_var_inst_is_kept_between_calls_and_cycles_and_var_is_not() -> None:
    d = _run(COUNTER + """
PROGRAM MAIN
VAR c : FB_Counter; r : INT; a : DINT; END_VAR
r := c.Add(n := 0, acc := a);
END_PROGRAM
""", cycles=3)
    assert d["_v_R"] == 300  # calls = 3 after three cycles, count = 0
    assert d["_v_C"].__dict__["last"] == 5  # type: ignore[attr-defined]


def test_a_method_called_as_a_statement_and_its_outputs() -> None:
    d = _run(COUNTER + """
PROGRAM MAIN
VAR c : FB_Counter; d1 : INT; a : DINT; END_VAR
c.Add(n := 7, doubled => d1, acc := a);
END_PROGRAM
""")
    assert d["_v_D1"] == 14 and d["_v_C"].__dict__["_v_TOTAL"] == 7  # type: ignore


SELF_CALLS = """\
FUNCTION_BLOCK FB_Self
VAR_OUTPUT
  q : INT;
  seen : INT;
  via_this : INT;
END_VAR
VAR
  x : INT := 1;
END_VAR
x := x + 1;
seen := Bump(10) + x;
via_this := THIS^.Bump(100);
THIS^.q := THIS^.x + q;
END_FUNCTION_BLOCK

METHOD Bump : INT
VAR_INPUT
  dx : INT;
END_VAR
VAR
  x : INT := 1000;
END_VAR
THIS^.x := THIS^.x + dx;
Bump := x;
END_METHOD
"""


def test_the_body_calls_its_own_methods_and_sees_what_they_changed() -> None:
    d = _run(SELF_CALLS, "FB_Self")
    # x: 1 -> 2, Bump(10): x = 12, returns its own x (1000), + x (12) read after the call
    # (left to right: Bump is called before x is read) -> 1012.
    assert d["seen"] == 1012
    assert d["via_this"] == 1000 and d["_v_X"] == 112
    assert d["q"] == 112  # THIS^.q := THIS^.x + q with q = 0


def test_a_method_of_an_element_of_an_array_of_instances() -> None:
    d = _run(COUNTER + """
PROGRAM MAIN
VAR cs : ARRAY[1..3] OF FB_Counter; i : INT := 2; r : INT; a : DINT; END_VAR
cs[i](step := 5);
r := cs[i].Add(n := 1, acc := a) + cs[1].Add(n := 1, acc := a);
END_PROGRAM
""")
    assert d["_v_R"] == (5 + 1 + 100) + (0 + 1 + 100)


def test_a_method_named_with_its_block_and_a_program_s_method() -> None:
    d = _run("""
PROGRAM MAIN
VAR r : INT; END_VAR
r := Twice(4) + THIS^.Twice(1);
END_PROGRAM
FUNCTION_BLOCK FB_A
END_FUNCTION_BLOCK
METHOD MAIN.Twice : INT
VAR_INPUT v : INT; END_VAR
Twice := 2 * v;
END_METHOD
""")
    assert d["_v_R"] == 10


def test_array_inputs_are_copied_and_an_error_names_the_method_line() -> None:
    text = """
FUNCTION_BLOCK FB_Arr
VAR_OUTPUT s : INT; END_VAR
END_FUNCTION_BLOCK
METHOD Sum : INT
VAR_INPUT a : ARRAY[1..3] OF INT; d : INT; END_VAR
VAR i : INT; END_VAR
FOR i := 1 TO 3 DO
  Sum := Sum + a[i];
  a[i] := 0;
END_FOR
Sum := Sum / d;
END_METHOD
PROGRAM MAIN
VAR f : FB_Arr; v : ARRAY[1..3] OF INT := [2, 4, 6]; r : INT; z : INT; END_VAR
r := f.Sum(v, 2);
END_PROGRAM
"""
    d = _run(text)
    assert d["_v_R"] == 6 and list(d["_v_V"]) == [2, 4, 6]  # type: ignore[call-overload]
    with pytest.raises(StRuntimeError) as info:
        _run(text.replace("f.Sum(v, 2)", "f.Sum(v, z)"))
    assert info.value.st_line == 12 and "division by zero" in str(info.value)


def test_private_and_protected_methods_are_refused_outside_their_block() -> None:
    issues = _issues(COUNTER + """
PROGRAM MAIN
VAR c : FB_Counter; r : INT; END_VAR
r := c.Secret();
c.Guarded();
r := c.Nope(1);
END_PROGRAM
""")
    assert issues == [
        "test.st:51:6: the METHOD FB_Counter.Secret is PRIVATE: it can only be called "
        "inside FB_Counter",
        "test.st:52:1: the METHOD FB_Counter.Guarded is PROTECTED: it can only be called "
        "inside FB_Counter and the blocks that extend it",
        "test.st:53:6: FB_Counter has no METHOD or ACTION 'Nope'"]


def test_private_methods_are_called_inside_their_block() -> None:
    d = _run(COUNTER.replace("count := count + step;",
                             "count := Secret() + step; Guarded();") + """
PROGRAM MAIN
VAR c : FB_Counter; END_VAR
c(step := 1);
END_PROGRAM
""")
    assert d["_v_C"].__dict__["count"] == 43  # type: ignore[attr-defined]


def test_bad_methods_and_bad_calls_are_errors_at_their_position() -> None:
    issues = _issues(COUNTER + """
METHOD Add : INT
Add := 1;
END_METHOD
FUNCTION_BLOCK FB_B
VAR_INST v : INT; END_VAR
END_FUNCTION_BLOCK
PROGRAM MAIN
VAR c : FB_Counter; r : INT; a : DINT; END_VAR
r := c.Add(1, 2, a, 4);
r := c.Add(n := 1);
r := c.Add(n := TRUE, acc := a);
END_PROGRAM
""")
    assert issues == [
        "test.st:49:1: METHOD FB_Counter.Add is declared twice",
        "test.st:53:1: VAR_INST is only allowed in a METHOD",
        "test.st:57:21: too many arguments for Add (it takes 3)",
        "test.st:58:6: missing argument ACC of Add",  # an in-out must be given
        "test.st:59:17: type mismatch in argument N: expected INT, found BOOL"]


def test_a_method_before_any_block_is_an_error() -> None:
    assert _issues("METHOD Lost : INT\nLost := 1;\nEND_METHOD\n") == [
        "test.st:1:1: METHOD Lost: no FUNCTION_BLOCK before it to belong to (write it "
        "after its block, or METHOD Block.Name)"]


def test_var_stat_of_methods_is_refused() -> None:
    # (An FB instance as a METHOD's result is allowed: tests/test_st_instance_values.py.)
    assert _issues("""FUNCTION_BLOCK FB_A
END_FUNCTION_BLOCK
METHOD M : TON
END_METHOD
METHOD N
VAR_STAT s : INT; END_VAR
END_METHOD
""") == ["test.st:6:1: VAR_STAT in a METHOD is not supported: use VAR_INST (kept in the "
         "instance between calls)"]


TCPOU = """<?xml version="1.0" encoding="utf-8"?>
<TcPlcObject Version="1.1.0.1" ProductVersion="3.1.4024.12">
  <POU Name="FB_Lamp" Id="{00000000-0000-0000-0000-000000000001}" SpecialFunc="None">
    <Declaration><![CDATA[FUNCTION_BLOCK FB_Lamp
VAR_OUTPUT
  on : BOOL;
END_VAR]]></Declaration>
    <Implementation>
      <ST><![CDATA[]]></ST>
    </Implementation>
    <Method Name="Switch" Id="{00000000-0000-0000-0000-000000000002}">
      <Declaration><![CDATA[METHOD PUBLIC Switch : BOOL
VAR_INPUT
  value : BOOL;
END_VAR]]></Declaration>
      <Implementation>
        <ST><![CDATA[Switch := on <> value;
on := value;]]></ST>
      </Implementation>
    </Method>
    <LineIds Name="FB_Lamp">
      <LineId Id="1" Count="0" />
    </LineIds>
  </POU>
</TcPlcObject>
"""


def test_the_methods_of_a_twincat_pou_file(tmp_path: Path) -> None:
    (tmp_path / "FB_Lamp.TcPOU").write_text(TCPOU, encoding="utf-8")
    (tmp_path / "main.st").write_text("PROGRAM MAIN\nVAR l : FB_Lamp; a, b : BOOL; "
                                      "END_VAR\na := l.Switch(TRUE);\nb := l.Switch(TRUE);"
                                      "\nEND_PROGRAM\n", encoding="utf-8")
    lib = load_library([tmp_path / "FB_Lamp.TcPOU", tmp_path / "main.st"])
    m = lib.block("MAIN")("m")
    m.call(CycleContext())
    assert (m.__dict__["_v_A"], m.__dict__["_v_B"]) == (True, False)
    assert m.__dict__["_v_L"].__dict__["on"] is True


def test_a_method_of_an_unknown_instance_names_the_unknown_name() -> None:
    assert _issues("PROGRAM MAIN\nVAR r : INT; END_VAR\nnofb.M();\nr := nofb.M();\n"
                   "END_PROGRAM\n") == ["test.st:3:1: unknown identifier 'nofb'",
                                        "test.st:4:6: unknown identifier 'nofb'"]


def test_a_method_in_another_file_than_its_block_is_an_error(tmp_path: Path) -> None:
    (tmp_path / "a.st").write_text("FUNCTION_BLOCK FB_A\nEND_FUNCTION_BLOCK\n",
                                   encoding="utf-8")
    (tmp_path / "b.st").write_text("METHOD FB_A.M : INT\nM := 1;\nEND_METHOD\n",
                                   encoding="utf-8")
    with pytest.raises(StCompileError) as info:
        load_library([tmp_path / "a.st", tmp_path / "b.st"])
    assert info.value.issues == [f"{tmp_path / 'b.st'}:1:1: METHOD FB_A.M: it must be in "
                                 f"the file of FB_A ({tmp_path / 'a.st'})"]


NESTED = """\
FUNCTION_BLOCK FB_Acc
VAR total : DINT := 40; END_VAR
VAR_OUTPUT seen : DINT; END_VAR
    METHOD Add : DINT
    VAR_INPUT n : INT := 2; END_VAR
        total := total + n;
        Add := total;
    END_METHOD
    PROPERTY Sum : DINT
    GET
        Sum := total;
    END_GET
    END_PROPERTY
Add();
seen := total;
END_FUNCTION_BLOCK

PROGRAM P_Main
VAR acc : FB_Acc; r1, r2, r3 : DINT; END_VAR
    METHOD Twice : DINT
    VAR_INPUT x : DINT; END_VAR
        Twice := 2 * x;
    END_METHOD
acc();
r1 := acc.seen;
r2 := Twice(acc.Add(8));
r3 := acc.Sum;
END_PROGRAM
"""


def test_methods_and_properties_declared_inside_their_block() -> None:
    # IEC 61131-3 3rd ed. (and RuSTy's, CODESYS's text): members inside the POU,
    # before its body; they are the same as members that follow it
    prog = library(NESTED).block("P_Main")("p")
    prog.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert (prog.__dict__["_v_R1"], prog.__dict__["_v_R2"], prog.__dict__["_v_R3"]) == (
        42, 100, 50)


def test_an_error_inside_a_nested_method_names_its_own_line() -> None:
    text = NESTED.replace("Add := total;", "Add := missing;")
    with pytest.raises(StCompileError, match=r"test\.st:7:16: unknown identifier 'missing'"):
        library(text)
