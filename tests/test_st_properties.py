"""PROPERTYs of function blocks (TwinCAT 3): ``GET`` called where the property is
read, ``SET`` where it is assigned (the property's name holds the value in both), from
outside (``fb.P``) and inside the block (``P``, ``THIS^.P``); read-only and write-only
properties, access specifiers of the property and of each accessor, and what a
property is not (a variable to pass to a VAR_IN_OUT, a struct to assign a field of)."""

from __future__ import annotations

from pathlib import Path

import pytest

from io_config.structured_text.errors import StCompileError
from io_config.structured_text.st_library import load_library
from runtime.function_block import CycleContext
from tests.st_helpers import library

TANK = """\
TYPE ST_P : STRUCT a : INT; b : INT; END_STRUCT END_TYPE
FUNCTION_BLOCK FB_Tank
VAR_OUTPUT
  sets : INT;
END_VAR
VAR
  level : REAL;
  gets : INT;
  p : ST_P;
END_VAR
Level_mm := Level_mm + 1.0;
THIS^.Level_mm := THIS^.Level_mm + 1.0;
END_FUNCTION_BLOCK

PROPERTY Level_mm : REAL
GET
  VAR k : INT := 2; END_VAR
  gets := gets + 1;
  k := k + 1;
  Level_mm := level * 1000.0 + k;
END_GET
SET
  sets := sets + 1;
  level := Level_mm / 1000.0;
END_SET
END_PROPERTY

PROPERTY ReadOnly : INT
GET
  ReadOnly := gets;
END_GET
END_PROPERTY

PROPERTY WriteOnly : INT
SET PRIVATE
  gets := WriteOnly;
END_SET
END_PROPERTY

PROPERTY Pt : ST_P
GET
  Pt := p;
END_GET
SET
  p := Pt;
END_SET
END_PROPERTY
"""


def _issues(text: str) -> list[str]:
    with pytest.raises(StCompileError) as info:
        library(text)
    return info.value.issues


def test_get_and_set_run_where_the_property_is_read_and_assigned() -> None:
    m = library(TANK + """
PROGRAM MAIN
VAR t : FB_Tank; r : REAL; n : INT; q : ST_P; END_VAR
t();
r := t.Level_mm;
t.Level_mm := 500.0;
n := t.ReadOnly;
q.a := 7;
t.Pt := q;
q.a := 8;
n := n * 100 + t.Pt.a;
END_PROGRAM
""").block("MAIN")("m")
    m.call(CycleContext())
    d = m.__dict__
    t = d["_v_T"].__dict__
    # t(): GET gives 0 * 1000 + 3 (k starts at 2 on every GET), + 1 -> SET: level 0.004;
    # THIS^.Level_mm: GET 4 + 3, + 1 -> SET: level 0.008. r: GET 8 + 3.
    assert d["_v_R"] == pytest.approx(11.0, abs=1e-4)
    assert t["sets"] == 3 and t["_v_LEVEL"] == 0.5
    assert d["_v_N"] == 3 * 100 + 7  # three GETs of Level_mm before; the SET copied q
    assert t["_v_P"].f_A == 7


def test_a_property_the_block_uses_in_place_with_its_variables() -> None:
    text = TANK + """
FUNCTION_BLOCK FB_User
VAR_OUTPUT seen : INT; END_VAR
VAR g : INT; END_VAR
g := 5;
Twice := 21;
seen := g + Twice;
END_FUNCTION_BLOCK
PROPERTY Twice : INT
GET
  Twice := 2 * g;
END_GET
SET
  g := Twice;
END_SET
END_PROPERTY
"""
    b = library(text).block("FB_User")("u")
    b.call(CycleContext())
    assert b.__dict__["seen"] == 21 + 42  # the SET changed g; the body reads it after


def test_what_a_property_cannot_do_is_an_error_at_its_position() -> None:
    assert _issues(TANK + """
FUNCTION F_Inc : INT
VAR_IN_OUT x : REAL; END_VAR
x := x + 1;
END_FUNCTION
PROGRAM MAIN
VAR t : FB_Tank; n : INT; END_VAR
t.ReadOnly := 1;
n := t.WriteOnly;
t.WriteOnly := 2;
t.Pt.a := 3;
n := F_Inc(x := t.Level_mm);
END_PROGRAM
""") == [
        "test.st:55:1: the PROPERTY FB_Tank.ReadOnly has no SET: it cannot be assigned",
        "test.st:56:7: the PROPERTY FB_Tank.WriteOnly has no GET: it cannot be read",
        "test.st:57:2: the PROPERTY FB_Tank.WriteOnly is PRIVATE: it can only be called "
        "inside FB_Tank",
        "test.st:58:1: cannot assign to a part of a PROPERTY: assign the whole property",
        "test.st:59:12: a PROPERTY cannot be passed to a VAR_IN_OUT: it is no variable"]


def test_bad_property_declarations() -> None:
    assert _issues("""FUNCTION_BLOCK FB_A
VAR v : INT; END_VAR
END_FUNCTION_BLOCK
PROPERTY Plain : INT
Plain := 1;
END_PROPERTY
PROPERTY P : INT
GET
VAR_INPUT i : INT; END_VAR
P := i;
END_GET
END_PROPERTY
PROPERTY P : INT
GET P := 1; END_GET
END_PROPERTY
""") == [
        "test.st:4:1: PROPERTY Plain: write its accessors, PROPERTY P : T GET ... END_GET "
        "SET ... END_SET END_PROPERTY",
        "test.st:9:11: the GET of PROPERTY P declares VAR_INPUT i: an accessor has VAR "
        "sections only",
        "test.st:13:1: PROPERTY FB_A.P is declared twice"]


TCPOU = """<?xml version="1.0" encoding="utf-8"?>
<TcPlcObject Version="1.1.0.1" ProductVersion="3.1.4024.12">
  <POU Name="FB_Gain" Id="{00000000-0000-0000-0000-000000000001}" SpecialFunc="None">
    <Declaration><![CDATA[FUNCTION_BLOCK FB_Gain
VAR
  k : LREAL := 1.0;
END_VAR]]></Declaration>
    <Implementation>
      <ST><![CDATA[]]></ST>
    </Implementation>
    <Property Name="Gain" Id="{00000000-0000-0000-0000-000000000002}">
      <Declaration><![CDATA[PROPERTY PUBLIC Gain : LREAL]]></Declaration>
      <Get Name="Get" Id="{00000000-0000-0000-0000-000000000003}">
        <Declaration><![CDATA[VAR
END_VAR]]></Declaration>
        <Implementation>
          <ST><![CDATA[Gain := k;]]></ST>
        </Implementation>
      </Get>
      <Set Name="Set" Id="{00000000-0000-0000-0000-000000000004}">
        <Declaration><![CDATA[VAR
END_VAR]]></Declaration>
        <Implementation>
          <ST><![CDATA[k := LIMIT(0.0, Gain, 10.0);]]></ST>
        </Implementation>
      </Set>
    </Property>
  </POU>
</TcPlcObject>
"""


def test_the_properties_of_a_twincat_pou_file(tmp_path: Path) -> None:
    (tmp_path / "FB_Gain.TcPOU").write_text(TCPOU, encoding="utf-8")
    (tmp_path / "main.st").write_text("PROGRAM MAIN\nVAR g : FB_Gain; a, b : LREAL; "
                                      "END_VAR\na := g.Gain;\ng.Gain := 42.0;\n"
                                      "b := g.Gain;\nEND_PROGRAM\n", encoding="utf-8")
    lib = load_library([tmp_path / "FB_Gain.TcPOU", tmp_path / "main.st"])
    m = lib.block("MAIN")("m")
    m.call(CycleContext())
    assert (m.__dict__["_v_A"], m.__dict__["_v_B"]) == (1.0, 10.0)
