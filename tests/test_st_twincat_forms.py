"""TwinCAT forms the real TcUnit is written in (issue 23): an FB instance of a GVL
called, and one reached through a pointer (``GVL.p^()``), ``p^.x[i]``, an informal
argument after formal ones, an instance's inputs given in its declaration, TwinCAT's
subranges (checked at run time only with the POUs for implicit checks), CODESYS's
SysFile under its namespaces. Semantics from Beckhoff Infosys (TwinCAT 3 PLC: "Subrange
types", "POUs for implicit checks", "Function block call", "Pointer") and the CODESYS
SysFile library's documentation."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from function_blocks.st_runtime.st_block import StRuntimeError
from io_config.structured_text.st_library import load_library
from runtime.function_block import CycleContext, FunctionBlock
from tests.st_helpers import library

_GVL = """<?xml version="1.0" encoding="utf-8"?>
<TcPlcObject Version="1.1.0.1" ProductVersion="3.1.4024.12">
  <GVL Name="GVL_A" Id="{00000000-0000-0000-0000-000000000002}">
    <Declaration><![CDATA[{attribute 'qualified_only'}
VAR_GLOBAL
    t : TON;
    p : POINTER TO FB_X;
    x : FB_X;
END_VAR]]></Declaration>
  </GVL>
</TcPlcObject>
"""

_POU = """<?xml version="1.0" encoding="utf-8"?>
<TcPlcObject Version="1.1.0.1" ProductVersion="3.1.4024.12">
  <POU Name="FB_Range" Id="{00000000-0000-0000-0000-000000000003}" SpecialFunc="None">
    <Declaration><![CDATA[FUNCTION_BLOCK FB_Range
VAR
    k : UINT(1..10);
    seen : UINT;
END_VAR]]></Declaration>
    <Implementation>
      <ST><![CDATA[k := seen;
seen := k + 1;]]></ST>
    </Implementation>
  </POU>
</TcPlcObject>
"""


def _call(block: FunctionBlock, cycles: int = 1) -> FunctionBlock:
    for k in range(cycles):
        block.call(CycleContext(now_s=k * 0.01, dt_s=0.01, cycle=k))
    return block


def test_gvl_instances_called_directly_and_through_a_pointer(tmp_path: Path) -> None:
    (tmp_path / "GVL_A.TcGVL").write_text(_GVL, encoding="utf-8")
    (tmp_path / "main.st").write_text(textwrap.dedent("""
    FUNCTION_BLOCK FB_X
    VAR_INPUT n : INT; END_VAR
    VAR count : INT; END_VAR
    count := count + 1;
    END_FUNCTION_BLOCK
    METHOD Calls : INT
    Calls := count;
    END_METHOD
    PROGRAM MAIN
    VAR q : BOOL; direct : INT; via : INT; END_VAR
    GVL_A.t(IN := TRUE, PT := T#15MS);
    q := GVL_A.t.Q;
    GVL_A.p := ADR(GVL_A.x);
    GVL_A.p^();
    GVL_A.x();
    direct := GVL_A.x.Calls();
    via := GVL_A.p^.Calls();
    END_PROGRAM
    """), encoding="utf-8")
    main = _call(load_library([tmp_path / "GVL_A.TcGVL", tmp_path / "main.st"]).block(
        "MAIN")("m"), cycles=3)
    assert main.__dict__["_v_Q"] is True  # the GVL's TON ran 20 ms of its 15
    assert (main.__dict__["_v_DIRECT"], main.__dict__["_v_VIA"]) == (6, 6)


def test_dereference_before_a_field_with_an_index() -> None:
    """``p^.values[2]``: blark puts the ``^`` on the field selector; it applies before."""
    b = library("""
    TYPE ST_Pair : STRUCT values : ARRAY[1..2] OF INT; END_STRUCT END_TYPE
    FUNCTION_BLOCK FB_T
    VAR s : ST_Pair; p : POINTER TO ST_Pair; r : INT; END_VAR
    s.values[2] := 7;
    p := ADR(s);
    r := p^.values[2];
    p^.values[1] := 3;
    END_FUNCTION_BLOCK
    """).block("FB_T")("t")
    _call(b)
    assert b.__dict__["_v_R"] == 7
    assert b.__dict__["_v_S"].f_VALUES == [3, 7]  # type: ignore[attr-defined]


def test_an_informal_argument_after_formal_ones_takes_its_position() -> None:
    """CODESYS binds an argument without a name to the input at its place in the list:
    ``Scale(k := 2, 5)`` gives 5 to the second input."""
    b = library("""
    FUNCTION Scale : INT
    VAR_INPUT k : INT; v : INT; END_VAR
    Scale := k * v;
    END_FUNCTION
    FUNCTION_BLOCK FB_T
    VAR r : INT; END_VAR
    r := Scale(k := 2, 5);
    END_FUNCTION_BLOCK
    """).block("FB_T")("t")
    assert _call(b).__dict__["_v_R"] == 10


def test_declared_inputs_and_structure_values_of_three_fields() -> None:
    """``t : TON := (IN := TRUE, PT := T#10MS)`` starts the timer's inputs there (the
    timer runs from the first call); ``(a := 1, b := 2, c := 3)`` gives every field."""
    b = library("""
    TYPE ST_Three : STRUCT a : INT; b : INT; c : INT; END_STRUCT END_TYPE
    FUNCTION_BLOCK FB_T
    VAR CONSTANT WAIT : TIME := T#10MS; END_VAR
    VAR
        t : TON := (IN := TRUE, PT := WAIT);
        s : ST_Three := (a := 1, b := 2, c := 3);
        q : BOOL; sum : INT;
    END_VAR
    t();
    q := t.Q;
    sum := s.a * 100 + s.b * 10 + s.c;
    END_FUNCTION_BLOCK
    """).block("FB_T")("t")
    _call(b, cycles=2)
    assert (b.__dict__["_v_Q"], b.__dict__["_v_SUM"]) == (True, 123)


def test_subranges_of_twincat_files_are_checked_only_with_check_pous(
        tmp_path: Path) -> None:
    """TwinCAT stores 0 in a UINT(1..10) unless the project has CheckRangeUnsigned; the
    same code in a ``.st`` file follows IEC 61131-3 (a run-time error)."""
    pou = tmp_path / "FB_Range.TcPOU"
    pou.write_text(_POU, encoding="utf-8")
    b = _call(load_library([pou]).block("FB_Range")("r"))
    assert b.__dict__["_v_K"] == 0
    st = tmp_path / "range.st"
    st.write_text("FUNCTION_BLOCK FB_Plain\nVAR k : UINT(1..10); seen : UINT; END_VAR\n"
                  "k := seen;\nEND_FUNCTION_BLOCK\n", encoding="utf-8")
    with pytest.raises(StRuntimeError, match=r"range.st:3: value out of range"):
        _call(load_library([st]).block("FB_Plain")("p"))
    checks = tmp_path / "checks.st"
    checks.write_text("FUNCTION CheckRangeUnsigned : UDINT\nVAR_INPUT value, lower, upper "
                      ": UDINT; END_VAR\nCheckRangeUnsigned := value;\nEND_FUNCTION\n",
                      encoding="utf-8")
    with pytest.raises(StRuntimeError, match=r"FB_Range.TcPOU:\d+: value out of range"):
        _call(load_library([pou, checks]).block("FB_Range")("r"))


def test_sysfile_under_its_namespaces(files: Path) -> None:
    """SysFile.SysFileOpen / Write / Close / Read / Delete with the results where
    pResult points, as TcUnit's FB_FileControl calls them."""
    b = library("""
    FUNCTION_BLOCK FB_T
    VAR
        h : SysFile.SysTypes.RTS_IEC_HANDLE;
        res : ARRAY[1..6] OF SysFile.SysTypes.RTS_IEC_RESULT;
        text : STRING := 'hello';
        back : STRING;
        written : SysFile.SysTypes.RTS_IEC_SIZE;
        got : SysFile.SysTypes.RTS_IEC_SIZE;
        invalid : BOOL; ok : BOOL; missing : BOOL;
    END_VAR
    h := SysFile.SysFileOpen(szFile := 'out/a.txt', am := SysFile.AM_WRITE_PLUS,
                             pResult := ADR(res[1]));
    written := SysFile.SysFileWrite(hFile := h, pbyBuffer := ADR(text), ulSize := 5,
                                    pResult := ADR(res[2]));
    res[3] := SysFile.SysFileClose(hFile := h);
    h := SysFile.SysFileOpen(szFile := 'out/a.txt', am := SysFile.ACCESS_MODE.AM_READ,
                             pResult := ADR(res[4]));
    got := SysFile.SysFileRead(hFile := h, pbyBuffer := ADR(back), ulSize := 80,
                               pResult := ADR(res[5]));
    SysFile.SysFileClose(hFile := h);
    ok := SysFile.SysFileDelete(szFileName := 'out/a.txt') = SysDir.CmpErrors.Errors.ERR_OK;
    missing := SysFile.SysFileDelete(szFileName := 'out/a.txt') <> Errors.ERR_OK;
    h := SysFile.SysFileOpen(szFile := 'C:/elsewhere.txt', am := SysFile.AM_READ,
                             pResult := ADR(res[6]));
    invalid := h = SysFile.SysTypes.RTS_INVALID_HANDLE;
    END_FUNCTION_BLOCK
    """).block("FB_T")("t")
    d = _call(b).__dict__
    assert d["_v_RES"][:5] == [0, 0, 0, 0, 0]
    assert (d["_v_WRITTEN"], d["_v_GOT"], d["_v_BACK"]) == (5, 5, "hello")
    assert (d["_v_OK"], d["_v_MISSING"], d["_v_INVALID"]) == (True, True, True)
    assert d["_v_RES"][5] != 0
    assert not (files / "out" / "a.txt").exists()


@pytest.mark.parametrize(("mode", "size"), [("0", 8), ("1", 8), ("2", 10), ("4", 12),
                                            ("8", 12), ("", 12)])
def test_pack_mode_sizes_from_beckhoffs_sample(mode: str, size: int) -> None:
    """Beckhoff Infosys, "Attribute 'pack_mode'": str_Test (BYTE, DINT, BYTE, INT) is 8
    bytes with pack mode 0, 10 with 2, 12 with 4; 8 changes nothing (12, the default)."""
    pragma = f"{{attribute 'pack_mode' := '{mode}'}}\n" if mode else ""
    b = library(pragma + """TYPE str_Test :
    STRUCT
        byTest1 : BYTE; iTest : DINT; byTest2 : BYTE; nValue : INT;
    END_STRUCT
    END_TYPE
    FUNCTION_BLOCK FB_T
    VAR s : str_Test; n : DINT; back : str_Test; bytes : ARRAY[0..11] OF BYTE; END_VAR
    s.iTest := 16#01020304;
    s.nValue := -2;
    n := SIZEOF(s);
    MEMCPY(ADR(bytes), ADR(s), SIZEOF(s));
    MEMCPY(ADR(back), ADR(bytes), SIZEOF(s));
    END_FUNCTION_BLOCK
    """).block("FB_T")("t")
    d = _call(b).__dict__
    assert d["_v_N"] == size
    back = d["_v_BACK"]
    assert (back.f_ITEST, back.f_NVALUE) == (0x01020304, -2)  # type: ignore[attr-defined]
    assert d["_v_BYTES"][1 if size == 8 else (2 if size == 10 else 4)] == 4  # low byte


def test_a_bad_pack_mode_is_an_error() -> None:
    from io_config.structured_text.errors import StCompileError

    with pytest.raises(StCompileError, match=r"test.st:2:6: pack_mode '3': expected 0, 1, "
                                             r"2, 4 or 8"):
        library("{attribute 'pack_mode' := '3'}\nTYPE S : STRUCT a : BYTE; END_STRUCT "
                "END_TYPE\n")
