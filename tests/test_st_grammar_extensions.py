"""The ST constructs blark's grammar lacks (issue 22): ``**``, partial access, ``E#Value``,
``VAR_TEMP`` in a FUNCTION, ``AND(...)``/``OR``/``XOR``/``NOT``/``MOD`` as functions,
CHAR/WCHAR/WSTRING with their literals and conversions. Expected values are the ones
IEC 61131-3 (3rd ed.) and IEEE 754 define; the library is compiled once (a parse costs)."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path
from typing import Any

import blark
import numpy as np
import pytest

from io_config.structured_text import grammar, source
from io_config.structured_text.errors import StCompileError
from io_config.structured_text.st_library import StLibrary, compile_text
from runtime.function_block import CycleContext
from tests.st_reference.program import (
    Assign,
    AssignPart,
    Binary,
    Call,
    Lit,
    PartRead,
    Program,
    Unary,
    Var,
    program_text,
)
from tests.st_reference.semantics import run

LIBRARY = """\
TYPE E_Color : (Red, Green := 5, Blue); END_TYPE

FUNCTION F_Temp : INT
VAR_INPUT x : INT; END_VAR
VAR_TEMP t : INT := 5; END_VAR
t := t + x;
F_Temp := t;
END_FUNCTION

FUNCTION F_IsBlue : BOOL
VAR_INPUT c : E_Color; END_VAR
F_IsBlue := c = E_Color#Blue;
END_FUNCTION

FUNCTION_BLOCK FB_Power
VAR_OUTPUT neg_sq, sum, left_to_right, of_int, of_real_l, ovf, zero_neg, nan : LREAL;
  of_real : REAL; END_VAR
VAR x : LREAL := 2.0; r : REAL := 0.1; END_VAR
neg_sq := -x ** 2;
sum := 1.0 + x ** 2.0 * 3.0;
left_to_right := x ** 3.0 ** 2.0;
of_int := 2 ** 10;
of_real := r ** 2;
of_real_l := r ** 2;
ovf := (-x) ** 1025.0;
zero_neg := 0.0 ** -1.0;
nan := (-8.0) ** (1.0 / 3.0);
END_FUNCTION_BLOCK

FUNCTION_BLOCK FB_Parts
VAR_OUTPUT hi, lo : BYTE; w1, w, wb : WORD; d1 : DWORD; x2, l56 : BOOL; i, j : INT;
  si : SINT; l : LWORD; END_VAR
VAR src : WORD := 16#1234; dw : DWORD := 16#12345678; lw : LWORD := 16#0123456789ABCDEF;
  END_VAR
hi := src.%B1;
lo := src.%B0;
w1 := dw.%W1;
d1 := lw.%D1;
x2 := src.%X2;
l56 := lw.%X56;
w := 16#1234;
w.%B1 := 16#AB;
i := -1;
i.%B1 := 0;
j := -1;
j.%X15 := FALSE;
si := 0;
si.%B0 := 16#80;
l := 0;
l.%D1 := 16#FFFFFFFF;
l.%W0 := 16#1;
wb := 0;
wb.%B1.%X0 := TRUE;
wb.%X15 := TRUE;
END_FUNCTION_BLOCK

FUNCTION_BLOCK FB_Enum
VAR_OUTPUT v, arm, temp1, temp2 : INT; blue : BOOL; END_VAR
VAR c : E_Color := E_Color#Green; END_VAR
v := E_Color#Blue;
CASE c OF
E_Color#Red: arm := 1;
E_Color#Green, E_Color#Blue: arm := 2;
END_CASE
blue := F_IsBlue(E_Color#Blue) AND NOT F_IsBlue(c);
temp1 := F_Temp(1);
temp2 := F_Temp(1);
END_FUNCTION_BLOCK

FUNCTION_BLOCK FB_Temp
VAR_OUTPUT r : INT; END_VAR
VAR_TEMP t : INT := 5; END_VAR
t := t + 1;
r := t;
END_FUNCTION_BLOCK

FUNCTION_BLOCK FB_Ops
VAR_OUTPUT a3, o3, x3, n1, af : BOOL; ab, nb : BYTE; m, mn : INT; END_VAR
VAR t : BOOL := TRUE; f : BOOL; END_VAR
a3 := AND(t, t, f);
o3 := OR(f, f, t);
x3 := XOR(t, t, t);
n1 := NOT(f);
ab := AND(BYTE#16#F0, BYTE#16#3C) OR BYTE#16#01;
nb := NOT(BYTE#16#0F);
m := MOD(7, 3);
mn := MOD(-7, 3);
af := AND(IN1 := t, IN2 := NOT(IN := f));
END_FUNCTION_BLOCK

FUNCTION_BLOCK FB_Chars
VAR_OUTPUT code, n : INT; b, z : BYTE; wcode : WORD; s, s2, esc : STRING;
  ws, wesc : WSTRING; ws3 : WSTRING[3]; eq, lt : BOOL; END_VAR
VAR c : CHAR := 'A'; wc : WCHAR := WCHAR#"$20AC"; d : CHAR; END_VAR
code := CHAR_TO_INT(c);
b := CHAR_TO_BYTE(BYTE_TO_CHAR(66));
wcode := WCHAR_TO_WORD(wc);
s := CONCAT(CHAR_TO_STRING(c), STRING#'bc');
ws := CONCAT(STRING_TO_WSTRING('x$E4'), "$20AC$"$'");
n := LEN(ws);
ws3 := "abcdef";
eq := c = 'A';
lt := c < CHAR#'B' AND WCHAR_TO_CHAR(wc) = CHAR#'?';
s2 := WSTRING_TO_STRING("$20AC1");
z := CHAR_TO_BYTE(d);
esc := '$N$L$R$T$$$'$"$0a';
wesc := "$N$T$$$'$"$000a$00E4";
END_FUNCTION_BLOCK
"""


@pytest.fixture(scope="module")
def lib() -> StLibrary:
    return compile_text(LIBRARY, "ext.st")


def _outputs(lib: StLibrary, name: str) -> dict[str, Any]:
    block = lib.block(name)("t")
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    return block.__dict__


def _f32(x: float) -> float:
    return float(np.float32(x))


def test_exponent_binds_below_unary_and_above_multiplication(lib: StLibrary) -> None:
    v = _outputs(lib, "FB_Power")
    assert v["neg_sq"] == 4.0  # (-x) ** 2: unary minus first (table 71)
    assert v["sum"] == 13.0  # 1 + ((x ** 2) * 3)
    assert v["left_to_right"] == 64.0  # (x ** 3) ** 2: equal precedence, left to right
    assert v["of_int"] == 1024.0


def test_exponent_has_the_type_rules_of_expt(lib: StLibrary) -> None:
    v = _outputs(lib, "FB_Power")
    # REAL ** n is a REAL: the double power of the REAL 0.1, rounded to float32 once.
    expected = _f32(float(np.float32(0.1)) ** 2)
    assert v["of_real"] == expected and v["of_real_l"] == expected
    assert v["of_real_l"] != float(np.float32(0.1)) ** 2
    # IEEE 754 pow: an odd power of a negative number overflows to -inf; 0 ** -1 = +inf.
    assert v["ovf"] == -math.inf and v["zero_neg"] == math.inf and math.isnan(v["nan"])


def test_partial_access_reads_the_parts_of_the_bit_pattern(lib: StLibrary) -> None:
    v = _outputs(lib, "FB_Parts")
    assert (v["hi"], v["lo"]) == (0x12, 0x34)
    assert v["w1"] == 0x1234 and v["d1"] == 0x01234567
    assert v["x2"] is True and v["l56"] is True


def test_partial_access_writes_only_its_part(lib: StLibrary) -> None:
    v = _outputs(lib, "FB_Parts")
    assert v["w"] == 0xAB34
    assert v["i"] == 0x00FF  # -1 is 16#FFFF; its high byte cleared
    assert v["j"] == 32767  # the sign bit of -1 cleared
    assert v["si"] == -128  # 16#80 in the only byte of a SINT
    assert v["l"] == 0xFFFFFFFF00000001
    assert v["wb"] == 0x8100  # bit 0 of byte 1 is bit 8


def test_typed_enumeration_values_in_expressions_and_case(lib: StLibrary) -> None:
    v = _outputs(lib, "FB_Enum")
    assert v["v"] == 6  # Blue follows Green := 5
    assert v["arm"] == 2 and v["blue"] is True


def test_var_temp_starts_at_its_initial_value_on_every_call(
        lib: StLibrary) -> None:
    v = _outputs(lib, "FB_Enum")
    assert (v["temp1"], v["temp2"]) == (6, 6)
    block = lib.block("FB_Temp")("t")  # and of a FUNCTION_BLOCK
    for k in range(2):
        block.call(CycleContext(now_s=k * 0.01, dt_s=0.01, cycle=k))
        assert block.__dict__["r"] == 6


def test_keyword_operators_called_as_functions(lib: StLibrary) -> None:
    v = _outputs(lib, "FB_Ops")
    assert (v["a3"], v["o3"], v["x3"], v["n1"], v["af"]) == (False, True, True, True, True)
    assert v["ab"] == 0x31 and v["nb"] == 0xF0
    assert (v["m"], v["mn"]) == (1, -1)  # MOD has the dividend's sign


def test_characters_wide_strings_and_their_conversions(lib: StLibrary) -> None:
    v = _outputs(lib, "FB_Chars")
    assert (v["code"], v["b"], v["wcode"]) == (65, 66, 0x20AC)
    assert v["s"] == "Abc"
    assert v["ws"] == "x\xe4\u20ac\"'" and v["n"] == 5
    assert v["ws3"] == "abc"  # WSTRING[3] keeps three characters
    assert v["eq"] is True and v["lt"] is True
    assert v["s2"] == "?1"  # a character a STRING cannot hold
    assert v["z"] == 0  # a CHAR starts at '$00'
    assert v["esc"] == "\n\n\r\t$'\"\n"
    assert v["wesc"] == "\n\t$'\"\n\xe4"


def _issues(text: str) -> str:
    with pytest.raises(StCompileError) as info:
        compile_text(textwrap.dedent(text), "bad.st")
    return "\n".join(info.value.issues)


def test_refusals_name_the_construct_and_the_place() -> None:
    issues = _issues("""\
        TYPE E_Color : (Red, Green); END_TYPE
        FUNCTION_BLOCK FB_Bad
        VAR s : STRING; ws : WSTRING; c : CHAR; bt : BYTE; w : WORD; r : REAL; i : INT;
        END_VAR
        s := ws;
        c := 'ab';
        c := CHAR#'ab';
        i := bt.%W0;
        i := w.%B2;
        w.%X16 := TRUE;
        i := r.%B0;
        i := MOD(1, 2, 3);
        i := NOT(1, 2);
        i := E_Color#Pink;
        r := CHAR_TO_REAL(c);
        FOR w.%B0 := 1 TO 2 DO i := 1; END_FOR
        i S= TRUE;
        END_FUNCTION_BLOCK
        """)
    for line, message in [
            (5, "type mismatch in assignment: expected STRING(80), found WSTRING(80)"),
            (6, "type mismatch in assignment: expected CHAR, found STRING(2)"),
            (7, "CHAR# needs one character, found 2"),
            (8, "%W0 is outside BYTE (8 bits)"), (9, "%B2 is outside WORD (16 bits)"),
            (10, "%X16 is outside WORD (16 bits)"),
            (11, "needs an integer or bit-string variable, found REAL"),
            (12, "MOD takes 2 inputs, found 3"), (13, "NOT takes 1 input, found 2"),
            (14, "E_Color has no value 'Pink'"), (15, "cannot convert CHAR to REAL"),
            (16, "a FOR control variable must be a whole variable"),
            (17, "type mismatch in S=: expected INT, found BOOL")]:
        assert any(i.startswith(f"bad.st:{line}:") and message in i
                   for i in issues.splitlines()), (line, message, issues)


def test_the_grammar_is_blarks_installed_one_extended() -> None:
    assert grammar.grammar_text().startswith(blark.GRAMMAR_FILENAME.read_text())
    assert "%override expression_term" in grammar.grammar_text()


def test_a_grammar_change_invalidates_cached_parses(tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PLC_ST_CACHE", str(tmp_path))
    before = source._cache_file("a.st", "x := 1;")
    monkeypatch.setattr(grammar, "digest", lambda: "another grammar")
    assert source._cache_file("a.st", "x := 1;") != before


def test_the_reference_evaluates_the_new_constructs_as_the_standard_says() -> None:
    # Independent of the compiler: the differential test's evaluator on its own tree.
    program = Program(
        [("w", "WORD", Lit("16#1234")), ("i", "INT", Lit("-1")), ("b", "BYTE", None),
         ("p", "LREAL", Lit("3.0")), ("q", "LREAL", None), ("n", "LREAL", None)],
        [AssignPart("w", 8, 1, Lit("16#AB")), AssignPart("i", 1, 15, Lit("FALSE")),
         AssignPart("b", 8, 0, Binary("+", PartRead("w", 8, 0), Lit("1"))),
         AssignPart("b", 1, 7, Call("XOR", (Lit("TRUE"), Lit("TRUE"), Lit("TRUE")))),
         AssignPart("i", 8, 0, Call("MOD", (Lit("-7"), Lit("3")))),
         AssignPart("w", 1, 0, Call("NOT", (Lit("FALSE"),))),
         Assign("q", Binary("**", Unary("-", Var("p")), Lit("2.0"))),
         Assign("n", Unary("-", Binary("**", Var("p"), Lit("2.0"))))])
    text = program_text(program)
    assert "w.%B1:=16#AB;" in text and "q:=-p**2.0;" in text and "n:=-(p**2.0);" in text
    values = run(program)
    assert values["w"] == 0xAB35 and values["i"] == 0x7FFF and values["b"] == 0xB5
    assert values["q"] == 9.0 and values["n"] == -9.0


@pytest.mark.parametrize(("decls", "body", "value"), [
    # & is the standard's other spelling of AND (table 71), on BOOL and on bit strings
    ("VAR a : BOOL := TRUE; c : BOOL; END_VAR", "r := BOOL_TO_LREAL(a & NOT c & a);", 1.0),
    ("VAR w : WORD := 16#0FF0; END_VAR", "r := WORD_TO_LREAL(w & 16#00FF);", 240.0),
    ("VAR a, c : BOOL := TRUE; END_VAR", "r := BOOL_TO_LREAL(FALSE OR a & c);", 1.0),
    # a typed real literal written as an integer has the integer's value, typed
    ("", "r := (REAL#10 / 3) * 100;", float(np.float32(np.float32(10.0) / 3) * 100)),
    ("", "r := LREAL#-3 + REAL#2;", -1.0),
    ("", "r := LREAL#3 ** REAL#0.2;", 3.0 ** float(np.float32(0.2))),
])
def test_ampersand_and_integer_typed_reals(decls: str, body: str, value: float) -> None:
    lib = compile_text(f"FUNCTION_BLOCK FB_T\n{decls}\nVAR_OUTPUT r : LREAL; END_VAR\n"
                       f"{body}\nEND_FUNCTION_BLOCK\n", "t.st")
    block = lib.block("FB_T")("t")
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert block.__dict__["r"] == value


@pytest.mark.parametrize(("k", "value"), [(16, 3), (12, 4), (8, 2), (3, 1), (7, 0), (5, 5)])
def test_case_labels_may_be_constant_sums_and_products(k: int, value: int) -> None:
    # IEC 61131-3 3rd ed.: Case_List_Elem : Subrange | Constant_Expr (RuSTy's
    # constants.rs checks the same labels)
    text = ("VAR_GLOBAL CONSTANT n2 : DINT := 4; n3 : DINT := 8; END_VAR\n"
            "FUNCTION_BLOCK FB_T VAR_INPUT k : DINT; END_VAR VAR_OUTPUT r : DINT; END_VAR\n"
            "CASE k OF 1, 2, 3, 4: r := 1; n3: r := 2; 2 * n3: r := 3; n2 + n3: r := 4;\n"
            "n3 - n2 + 1: r := 5; ELSE r := 0; END_CASE\nEND_FUNCTION_BLOCK\n")
    block = compile_text(text, "t.st").block("FB_T")("t")
    block.__dict__["k"] = k
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert block.__dict__["r"] == value


def test_a_case_label_that_is_no_constant_is_refused_by_position() -> None:
    with pytest.raises(StCompileError, match=r"t\.st:3:\d+: expected a constant integer"):
        compile_text("FUNCTION_BLOCK FB_T VAR_INPUT k, a : DINT; END_VAR\n"
                      "VAR_OUTPUT r : DINT; END_VAR\n"
                      "CASE k OF a + 1: r := 1; END_CASE\nEND_FUNCTION_BLOCK\n", "t.st")
