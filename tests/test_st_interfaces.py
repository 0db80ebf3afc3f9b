"""INTERFACEs (TwinCAT 3): blocks that IMPLEMENT several, interface variables that hold
an instance and call its block's methods and properties (dynamic dispatch), 0 and
comparison; what a block must have to implement one; a call through an interface that
holds no instance is a block error naming the ST line."""

from __future__ import annotations

from pathlib import Path

import pytest

from function_blocks.st_runtime.st_block import StRuntimeError
from io_config.structured_text.errors import StCompileError
from io_config.structured_text.st_library import load_library
from runtime.function_block import CycleContext
from tests.st_helpers import library

SHAPES = """\
INTERFACE I_Shape
END_INTERFACE
METHOD Area : REAL
VAR_INPUT scale : REAL; END_VAR
END_METHOD
PROPERTY Name : STRING
GET
END_GET
END_PROPERTY

INTERFACE I_Named EXTENDS I_Shape
END_INTERFACE
METHOD Rename
VAR_INPUT n : STRING; END_VAR
END_METHOD

INTERFACE I_Counted
END_INTERFACE
METHOD Count : INT
END_METHOD

FUNCTION_BLOCK FB_Square IMPLEMENTS I_Shape, I_Counted
VAR_INPUT side : REAL := 2.0; END_VAR
VAR calls : INT; END_VAR
END_FUNCTION_BLOCK
METHOD Area : REAL
VAR_INPUT scale : REAL; END_VAR
calls := calls + 1;
Area := side * side * scale;
END_METHOD
PROPERTY Name : STRING
GET
  Name := 'square';
END_GET
END_PROPERTY
METHOD Count : INT
Count := calls;
END_METHOD

FUNCTION_BLOCK FB_Circle IMPLEMENTS I_Named
VAR r : REAL := 1.0; label : STRING := 'circle'; END_VAR
END_FUNCTION_BLOCK
METHOD Area : REAL
VAR_INPUT scale : REAL; END_VAR
Area := 3.0 * r * r * scale;
END_METHOD
PROPERTY Name : STRING
GET
  Name := label;
END_GET
END_PROPERTY
METHOD Rename
VAR_INPUT n : STRING; END_VAR
label := n;
END_METHOD

FUNCTION_BLOCK FB_BigCircle EXTENDS FB_Circle
END_FUNCTION_BLOCK
METHOD Area : REAL
VAR_INPUT scale : REAL; END_VAR
Area := 100.0 * SUPER^.Area(scale);
END_METHOD

FUNCTION F_Area : REAL
VAR_INPUT s : I_Shape; END_VAR
F_Area := s.Area(1.0);
END_FUNCTION
"""


def _main(body: str, decls: str = "") -> dict[str, object]:
    m = library(SHAPES + f"""
PROGRAM MAIN
VAR
  sq : FB_Square; ci : FB_Circle; big : FB_BigCircle;
  shapes : ARRAY[1..3] OF I_Shape; named : I_Named; empty : I_Shape; c : I_Counted;
  total, fa : REAL; i, n : INT; names : STRING; isnull, same, differ : BOOL;
  {decls}
END_VAR
{body}
END_PROGRAM
""").block("MAIN")("m")
    m.call(CycleContext())
    return m.__dict__


def test_calls_through_interfaces_run_the_method_of_the_instance_s_block() -> None:
    d = _main("""
shapes[1] := sq;
shapes[2] := ci;
shapes[3] := big;
named := ci;
named.Rename('disc');
FOR i := 1 TO 3 DO
  total := total + shapes[i].Area(scale := 10.0);
  names := CONCAT(names, shapes[i].Name);
END_FOR
c := sq;
n := c.Count();
fa := F_Area(s := big);
""")
    # 2 * 2 * 10 + 3 * 10 + 100 * 3 * 10: the override of the derived block, which
    # implements its base's interface.
    assert d["_v_TOTAL"] == pytest.approx(3070.0)
    assert d["_v_NAMES"] == "squaredisccircle"  # ci renamed through I_Named
    assert d["_v_N"] == 1  # the same instance: Area counted its call
    assert d["_v_FA"] == pytest.approx(300.0)


def test_interfaces_start_at_0_and_compare_by_instance() -> None:
    d = _main("""
isnull := empty = 0;
named := ci;
empty := named;
same := empty = named;
shapes[1] := sq;
differ := empty <> shapes[1];
shapes[1] := 0;
n := BOOL_TO_INT(shapes[1] = 0);
""")
    assert (d["_v_ISNULL"], d["_v_SAME"], d["_v_DIFFER"], d["_v_N"]) == (True, True,
                                                                         True, 1)


def test_a_call_through_an_interface_without_instance_names_the_line() -> None:
    with pytest.raises(StRuntimeError) as info:
        _main("total := 1.0;\ntotal := empty.Area(1.0);")
    assert info.value.st_line == 77  # the second line of the body
    assert "unassigned interface: the I_Shape variable holds no instance" in str(
        info.value)


def _issues(text: str) -> list[str]:
    with pytest.raises(StCompileError) as info:
        library(text)
    return info.value.issues


def test_what_an_interface_allows_is_checked_at_compile_time() -> None:
    issues = _issues(SHAPES + """
INTERFACE I_Bad
VAR_INPUT x : INT; END_VAR
END_INTERFACE
METHOD Go
x := 1;
END_METHOD
FUNCTION_BLOCK FB_Half IMPLEMENTS I_Named, I_Nothing
END_FUNCTION_BLOCK
METHOD Area : LREAL
VAR_INPUT scale : REAL; END_VAR
END_METHOD
PROGRAM MAIN
VAR s : I_Shape; nm : I_Named; sq : FB_Square; k : INT; END_VAR
nm := s;
s := k;
nm := sq;
k := s.Perimeter();
IF s < s THEN k := 1; END_IF
END_PROGRAM
""")
    assert issues == [
        "test.st:69:1: INTERFACE I_Bad: an interface declares methods and properties "
        "only, no variables",
        "test.st:72:1: METHOD I_Bad.Go: a member of an INTERFACE has no body",
        "test.st:75:1: FB_Half IMPLEMENTS I_Nothing: there is no INTERFACE I_Nothing",
        "test.st:75:1: FB_Half IMPLEMENTS I_Named but has another signature for the "
        "METHOD I_Shape.Area",
        "test.st:75:1: FB_Half IMPLEMENTS I_Named but has no METHOD I_Named.Rename",
        "test.st:75:1: FB_Half IMPLEMENTS I_Named but has no PROPERTY Name : STRING(80) "
        "with its GET",
        "test.st:82:7: type mismatch: I_Shape is not I_Named and does not EXTEND it",
        "test.st:83:6: type mismatch: an I_Shape holds an instance of a block that "
        "implements it (or 0), found INT",
        "test.st:84:7: type mismatch: FB_Square does not IMPLEMENT I_Named",
        "test.st:85:6: I_Shape has no METHOD or ACTION 'Perimeter'",
        "test.st:86:4: type mismatch: interfaces are compared with = and <> only, not <"]


TCIO = """<?xml version="1.0" encoding="utf-8"?>
<TcPlcObject Version="1.1.0.1" ProductVersion="3.1.4024.12">
  <Itf Name="I_Lamp" Id="{00000000-0000-0000-0000-000000000001}">
    <Declaration><![CDATA[INTERFACE I_Lamp]]></Declaration>
    <Method Name="Switch" Id="{00000000-0000-0000-0000-000000000002}">
      <Declaration><![CDATA[METHOD Switch : BOOL
VAR_INPUT
  value : BOOL;
END_VAR]]></Declaration>
    </Method>
  </Itf>
</TcPlcObject>
"""


def test_an_interface_of_a_twincat_tcio_file(tmp_path: Path) -> None:
    (tmp_path / "I_Lamp.TcIO").write_text(TCIO, encoding="utf-8")
    (tmp_path / "main.st").write_text("""
FUNCTION_BLOCK FB_Lamp IMPLEMENTS I_Lamp
VAR on : BOOL; END_VAR
END_FUNCTION_BLOCK
METHOD Switch : BOOL
VAR_INPUT value : BOOL; END_VAR
Switch := on <> value;
on := value;
END_METHOD
PROGRAM MAIN
VAR l : FB_Lamp; i : I_Lamp; a, b : BOOL; END_VAR
i := l;
a := i.Switch(TRUE);
b := i.Switch(TRUE);
END_PROGRAM
""", encoding="utf-8")
    lib = load_library([tmp_path / "I_Lamp.TcIO", tmp_path / "main.st"])
    m = lib.block("MAIN")("m")
    m.call(CycleContext())
    assert (m.__dict__["_v_A"], m.__dict__["_v_B"]) == (True, False)


def test_queryinterface_finds_the_interfaces_of_the_instance_s_block() -> None:
    d = _main("""
shapes[1] := ci;
shapes[2] := sq;
isnull := __QUERYINTERFACE(shapes[1], named);
same := __QUERYINTERFACE(shapes[2], c);
differ := __QUERYINTERFACE(shapes[2], named);
named.Rename('q');
names := shapes[1].Name;
n := c.Count();
""")
    # ci implements I_Named (which extends I_Shape); sq implements I_Counted, not
    # I_Named: named keeps ci.
    assert (d["_v_ISNULL"], d["_v_SAME"], d["_v_DIFFER"]) == (True, True, False)
    assert d["_v_NAMES"] == "q" and d["_v_N"] == 0


def test_queryinterface_needs_interfaces() -> None:
    assert _issues(SHAPES + """
PROGRAM MAIN
VAR s : I_Shape; k : INT; ok : BOOL; END_VAR
ok := __QUERYINTERFACE(k, s);
ok := __QUERYINTERFACE(s, k);
ok := __QUERYINTERFACE(s);
END_PROGRAM
""") == [
        "test.st:71:7: __QUERYINTERFACE: the source must be an interface or an instance, "
        "found INT",
        "test.st:72:7: __QUERYINTERFACE: the destination must be an interface variable, "
        "found INT",
        "test.st:73:7: __QUERYINTERFACE takes two arguments: the source interface and the "
        "destination interface variable"]


def test_a_block_called_back_through_an_interface_sees_what_the_call_changed() -> None:
    m = library("""
INTERFACE I_Listener
END_INTERFACE
METHOD Notify
END_METHOD
FUNCTION_BLOCK FB_Child
VAR_INPUT cb : I_Listener; END_VAR
IF cb <> 0 THEN cb.Notify(); END_IF
END_FUNCTION_BLOCK
FUNCTION_BLOCK FB_Parent IMPLEMENTS I_Listener
VAR_OUTPUT count : INT; END_VAR
VAR child : FB_Child; END_VAR
count := count + 1;
child();
count := count + 1;
END_FUNCTION_BLOCK
METHOD Notify
count := count + 10;
END_METHOD
METHOD Attach
VAR_INPUT l : I_Listener; END_VAR
child.cb := l;
END_METHOD
PROGRAM MAIN
VAR p : FB_Parent; me : I_Listener; END_VAR
me := p;
p.Attach(me);
p();
END_PROGRAM
""").block("MAIN")("m")
    m.call(CycleContext())
    assert m.__dict__["_v_P"].__dict__["count"] == 12  # 1, + 10 by the call back, + 1


def test_a_struct_field_of_an_interface_type_is_copied_as_a_reference() -> None:
    m = library("""
INTERFACE I_V
END_INTERFACE
METHOD V : INT
END_METHOD
TYPE ST_H : STRUCT h : I_V; k : INT; END_STRUCT END_TYPE
FUNCTION_BLOCK FB_A IMPLEMENTS I_V
VAR n : INT; END_VAR
END_FUNCTION_BLOCK
METHOD V : INT
n := n + 1;
V := n;
END_METHOD
PROGRAM MAIN
VAR a : FB_A; s, t : ST_H; r : INT; ok : BOOL; END_VAR
ok := s.h = 0;
s.h := a;
t := s;
r := t.h.V() + s.h.V() * 10;
END_PROGRAM
""").block("MAIN")("m")
    m.call(CycleContext())
    d = m.__dict__
    assert d["_v_OK"] is True and d["_v_R"] == 1 + 2 * 10  # one instance, called twice
    assert d["_v_T"].f_H is d["_v_A"]


def test_an_interface_and_blocks_with_their_methods_inside() -> None:
    # IEC 61131-3 3rd ed. form (RuSTy's lit test polymorphism/interfaces/basic.st):
    # INTERFACE ... METHOD ... END_METHOD ... END_INTERFACE, the same as TwinCAT's
    text = """INTERFACE I_Id
    METHOD Id : INT
    END_METHOD
END_INTERFACE
FUNCTION_BLOCK FB_One IMPLEMENTS I_Id
    METHOD Id : INT
        Id := 1;
    END_METHOD
END_FUNCTION_BLOCK
FUNCTION_BLOCK FB_Two IMPLEMENTS I_Id
    METHOD Id : INT
        Id := 2;
    END_METHOD
END_FUNCTION_BLOCK
FUNCTION_BLOCK FB_T
VAR a : FB_One; b : FB_Two; ref : I_Id; END_VAR
VAR_OUTPUT r : INT; END_VAR
ref := a; r := ref.Id() * 10;
ref := b; r := r + ref.Id();
END_FUNCTION_BLOCK
"""
    block = library(text).block("FB_T")("t")
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert block.__dict__["r"] == 12
