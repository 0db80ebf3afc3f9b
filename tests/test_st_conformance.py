"""Regressions of issue 22: ST programs that compiled to wrong values, each at its cause."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from function_blocks.st_runtime.st_block import StRuntimeError
from io_config.structured_text.errors import StCompileError, StDiagnostics
from io_config.structured_text.source import mask_comments, read_source
from io_config.structured_text.st_library import compile_sources, compile_text
from runtime.function_block import CycleContext
from tests.st_helpers import out, run_body

_R = " VAR_OUTPUT r : LINT; END_VAR"


def _r(decls: str, body: str) -> object:
    return out(decls + _R, body)


def test_wrapped_signed_intermediates_keep_their_precedence() -> None:
    assert _r("VAR b : DINT := 2; c : DINT := 3; END_VAR", "r := (b + 1) * (c + 1);") == 12
    assert _r("VAR b : DINT := 2; END_VAR", "r := (b - 1) * 2;") == 2
    assert _r("VAR x, y, z : INT := 1; END_VAR", "r := (x + 1) * (y + 1) * (z + 1);") == 8


@pytest.mark.parametrize(("expr", "value"), [
    ("SHR(BYTE#16#11, 3)", 2), ("ROL(BYTE#16#81, 3)", 12), ("WORD#8#17", 15),
    ("BYTE#2#1010", 10), ("INT#16#7F", 127)])
def test_typed_literals_with_a_base(expr: str, value: int) -> None:
    assert _r("", f"r := {expr};") == value


def test_strings_keep_their_declared_length() -> None:
    long = "x" * 152
    assert _r("VAR s : STRING; END_VAR", f"s := '{long}'; r := LEN(s);") == 80
    assert _r("VAR s : STRING[5]; END_VAR", "s := 'abcdefgh'; r := LEN(s);") == 5
    assert _r("VAR s : STRING(3) := 'abcdef'; END_VAR", "r := LEN(s);") == 3
    assert _r("VAR s : STRING[4]; t : STRING := 'abcdefg'; END_VAR",
              "s := CONCAT(t, t); r := LEN(s);") == 4
    lib = compile_text(f"""
FUNCTION F_Len : INT
VAR_INPUT s : STRING; END_VAR
F_Len := LEN(s);
END_FUNCTION
FUNCTION_BLOCK FB_T
VAR_OUTPUT r : INT; END_VAR
r := F_Len('{long}');
END_FUNCTION_BLOCK
""", "t.st")
    block = lib.block("FB_T")("t")
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert block.__dict__["r"] == 80


def test_real_literals_are_float32() -> None:
    assert _r("", "r := REAL_TO_LINT(REAL#9.2233714871e+18);") == 9223371487098961920
    assert out("VAR_OUTPUT r : LREAL; END_VAR", "r := REAL#0.1;") == pytest.approx(
        0.10000000149011612, abs=0.0)


def test_constants_folded_to_infinity_or_nan_compile() -> None:
    # IEEE 754: a REAL product past 3.4e38 is infinite (found by the differential
    # campaign: the folded constant was written into the Python as a bare ``inf``).
    b = run_body("VAR_OUTPUT r : REAL; l : LREAL; n : BOOL; END_VAR",
                 "r := -(-31193.0E+18 * REAL#-63181.0E+18);\nl := 1.0E308 * 10.0 - 1.0E308 * 10.0;"
                 "\nn := l = l;")
    assert b.__dict__["r"] == -math.inf
    assert math.isnan(b.__dict__["l"]) and b.__dict__["n"] is False


def test_bit_writes_are_read_modify_write_of_the_variable() -> None:
    b = run_body("VAR v : BYTE; END_VAR" + _R, "v.3 := TRUE; r := v;")
    assert b.__dict__["r"] == 8 and b.__dict__["_v_V"] == 8
    lib = compile_text("""
FUNCTION_BLOCK FB_Q
VAR_OUTPUT Q : BOOL; END_VAR
Q := TRUE;
END_FUNCTION_BLOCK
FUNCTION_BLOCK FB_T
VAR inner : FB_Q; flags : BYTE := 16#03; END_VAR
VAR_OUTPUT r : BYTE; END_VAR
inner(Q => flags.4);
r := flags;
END_FUNCTION_BLOCK
""", "t.st")
    block = lib.block("FB_T")("t")
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert block.__dict__["r"] == 0x13


def test_initial_values_of_derived_types() -> None:
    lib = compile_text("""
TYPE MyInt : DINT := 7; END_TYPE
TYPE MyBool : BOOL := TRUE; END_TYPE
TYPE MyReal : REAL := 1.5; END_TYPE
TYPE MyEnum : (red, green, blue) := green; END_TYPE
FUNCTION_BLOCK FB_T
VAR m : MyInt; a : ARRAY[0..1] OF MyInt; e : MyEnum; n : MyInt := 3; END_VAR
VAR_OUTPUT r : LINT; ok : BOOL; x : REAL; END_VAR
VAR b : MyBool; y : MyReal; END_VAR
r := m * 1000 + a[1] * 100 + n * 10 + TO_INT(e);
ok := b;
x := y;
END_FUNCTION_BLOCK
""", "t.st")
    block = lib.block("FB_T")("t")
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert (block.__dict__["r"], block.__dict__["ok"], block.__dict__["x"]) == (7731, True,
                                                                               1.5)


def test_for_with_a_negative_step_over_an_unsigned_counter() -> None:
    decls = "VAR i : USINT; n : INT; k : SINT := -2; END_VAR"
    assert _r(decls, "FOR i := 10 TO 0 BY -1 DO n := n + 1; END_FOR r := n * 1000 + i;") \
        == 11 * 1000 + 255
    assert _r(decls, "FOR i := 10 TO 0 BY k DO n := n + 1; END_FOR r := n * 1000 + i;") \
        == 6 * 1000 + 254
    assert _r(decls, "FOR i := 1 TO 9 BY k + 4 DO IF i = 3 THEN CONTINUE; END_IF "
                     "n := n + 1; END_FOR r := n;") == 4


@pytest.mark.parametrize(("decls", "body", "value"), [
    ("VAR w : WORD := 65535; d : DWORD; END_VAR", "d := w + 1; r := d;", 65536),
    ("VAR u : USINT; END_VAR", "r := BOOL_TO_LINT(u - 1 <> 255);", 1),
    ("VAR u : USINT; END_VAR", "r := BOOL_TO_LINT(u - 1 < 0);", 1),
    ("VAR u : USINT; END_VAR", "u := u - 1; r := u;", 255),
    ("VAR i : INT := 32767; END_VAR", "r := USINT_TO_LINT(INT_TO_USINT(i + 1));", 0),
    ("VAR s : SINT := -128; END_VAR", "s := SHR(s, 1); r := s;", -64),
    ("VAR s : SINT := -128; END_VAR", "r := SHR(s, 9);", -1),
    ("VAR b : BYTE := 200; END_VAR", "r := SHL(b + b, 1);", 0x20),
    ("VAR b : BYTE := 16#0F; END_VAR", "r := NOT b;", 0xF0),
    ("VAR a : ULINT := 0; END_VAR", "r := ULINT_TO_LINT(a - 1);", -1),
    ("VAR a : UDINT := 4294967295; END_VAR", "r := MAX(a + 1, 5);", 5),
])
def test_intermediates_are_64_bit_and_narrowed_on_store(decls: str, body: str,
                                                         value: int) -> None:
    assert _r(decls, body) == value


def test_mux_and_sel_of_arrays_nested_struct_initialisers_function_statements() -> None:
    decls = ("VAR a : ARRAY[0..2] OF DINT := [1, 2, 3]; b : ARRAY[0..2] OF DINT := [4, 5, 6];"
             " c : ARRAY[0..2] OF DINT; END_VAR")
    assert _r(decls, "c := MUX(1, a, b); r := c[2];") == 6
    assert _r(decls, "c := SEL(FALSE, a, b); r := c[2];") == 3
    lib = compile_text("""
TYPE P : STRUCT x : INT; y : INT; END_STRUCT END_TYPE
TYPE Q : STRUCT p : P; z : INT; END_STRUCT END_TYPE
FUNCTION F_Fill : BOOL
VAR_IN_OUT a : ARRAY[0..2] OF INT; END_VAR
a[1] := 42;
F_Fill := TRUE;
END_FUNCTION
FUNCTION_BLOCK FB_T
VAR q : Q := (p := (x := 1, y := 2), z := 3); arr : ARRAY[0..2] OF INT; END_VAR
VAR_OUTPUT r : LINT; END_VAR
F_Fill(arr);
r := q.p.x * 1000 + q.p.y * 100 + q.z * 10 + arr[1];
END_FUNCTION_BLOCK
""", "t.st")
    block = lib.block("FB_T")("t")
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert block.__dict__["r"] == 1000 + 200 + 30 + 42



@pytest.mark.parametrize("init", ["(x := 11, s := (f0 := 2), a := [7, 8])",
                                  "(x:=11,s:=(f0:=2,f1:=5),a:=[7,8])",
                                  "(a := [7, 8], x := 11, s := (f0 := 2))"])
def test_a_struct_initialiser_with_a_nested_struct_before_an_array(init: str) -> None:
    # blark reads ``x := 11, s := (...)`` as a bracketless array of two elements, the
    # second an assignment (found by the differential test: refused as "an array
    # initialization is not supported in expressions").
    lib = compile_text(f"""
TYPE S0 : STRUCT f0 : INT; f1 : INT; END_STRUCT END_TYPE
TYPE S1 : STRUCT x : INT; s : S0; a : ARRAY[0..1] OF INT; END_STRUCT END_TYPE
FUNCTION_BLOCK FB_T
VAR st : S1 := {init}; END_VAR
VAR_OUTPUT r : LINT; END_VAR
r := st.x * 10000 + st.s.f0 * 1000 + st.a[0] * 10 + st.a[1];
END_FUNCTION_BLOCK
""", "t.st")
    block = lib.block("FB_T")("t")
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert block.__dict__["r"] == 110000 + 2000 + 78



def test_an_array_of_structs_initialised_with_several_fields_each() -> None:
    # blark nests ``f0 := 0, f2 := FALSE, f3 := ...`` as bracketless arrays in arrays.
    lib = compile_text("""
TYPE S0 : STRUCT f0 : INT; f1 : INT; f2 : BOOL; f3 : TIME; END_STRUCT END_TYPE
FUNCTION_BLOCK FB_T
VAR sa : ARRAY[1..2] OF S0 := [(f0 := 4, f2 := TRUE, f3 := T#30m, f1 := 3), (f1 := 5)];
END_VAR
VAR_OUTPUT r : LREAL; END_VAR
r := sa[1].f0 * 1000 + sa[1].f1 * 100 + sa[2].f1 * 10 + BOOL_TO_INT(sa[1].f2)
     + TIME_TO_DINT(sa[1].f3) * 10000 + TIME_TO_DINT(sa[2].f3);
END_FUNCTION_BLOCK
""", "t.st")
    block = lib.block("FB_T")("t")
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert block.__dict__["r"] == 4000 + 300 + 50 + 1 + 1_800_000 * 10000


_BROKEN = """\
(* A comment whose lines look like POU starts:
FUNCTION F_Old : INT
FUNCTION_BLOCK FB_Old
*)
FUNCTION_BLOCK FB_Broken
VAR x : INT; END_VAR
x := ;
END_FUNCTION_BLOCK
"""
_GOOD = """\
FUNCTION_BLOCK FB_Good
VAR_OUTPUT y : INT; END_VAR
y := 1;
END_FUNCTION_BLOCK
"""


def test_a_file_that_does_not_parse_gives_file_line_errors_and_others_compile(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PLC_ST_CACHE", "")
    broken = tmp_path / "broken.st"
    good = tmp_path / "good.st"
    broken.write_text(_BROKEN)
    good.write_text(_GOOD)
    diag = StDiagnostics()
    sources = [read_source(broken, diag), read_source(good, diag)]
    with pytest.raises(StCompileError):
        compile_sources(sources, diag)
    messages = [str(i) for i in diag.issues]
    assert messages and all(m.startswith(f"{broken}:7:") for m in messages), messages
    lib = compile_sources(sources, StDiagnostics(), partial=True)
    assert "FB_GOOD" in {k.upper() for k in lib.pou_sources}


def test_comment_masking_keeps_lines_and_blanks_comments_pragmas_and_strings() -> None:
    text = "a (* b (* c *) FUNCTION\n *) d // FUNCTION\n{x} 'FUNCTION' e"
    masked = mask_comments(text)
    assert len(masked) == len(text) and masked.count("\n") == 2
    assert "FUNCTION" not in masked and masked.split() == ["a", "d", "e"]


@pytest.mark.parametrize(("expr", "value"), [
    ("ADD(a, 2, 3)", 6), ("MUL(a, 2, 3)", 6), ("SUB(a, 3)", -2), ("DIV(7, a + 1)", 3),
    ("BOOL_TO_LINT(GT(3, a, 0))", 1), ("BOOL_TO_LINT(GT(3, a, 1))", 0),
    ("BOOL_TO_LINT(EQ(a, 1))", 1), ("BOOL_TO_LINT(NE(a, 1))", 0),
    ("ADD(USINT#255, a)", 256)])
def test_the_operators_as_functions(expr: str, value: int) -> None:
    assert _r("VAR a : INT := 1; END_VAR", f"r := {expr};") == value


def test_operator_functions_refuse_with_the_reason() -> None:
    with pytest.raises(StCompileError, match=r"test.st:\d+:\d+: SUB takes 2 inputs"):
        _r("VAR a : INT; END_VAR", "r := SUB(a, 1, 2);")


def test_function_outputs_and_scalar_in_outs_are_stored_after_the_call() -> None:
    lib = compile_text("""
FUNCTION F_Split : INT
VAR_INPUT x : DINT; END_VAR
VAR_OUTPUT hi, lo : INT; END_VAR
hi := DINT_TO_INT(x / 1000);
lo := DINT_TO_INT(x MOD 1000);
F_Split := 1;
END_FUNCTION
FUNCTION F_Inc : BOOL
VAR_IN_OUT n : INT; END_VAR
VAR_INPUT step : INT := 1; END_VAR
n := n + step;
F_Inc := n > 2;
END_FUNCTION
FUNCTION_BLOCK FB_T
VAR h, l, k : INT; w : WORD; END_VAR
VAR_OUTPUT r, s : LINT; big : BOOL; END_VAR
r := F_Split(x := 12345, hi => h, lo => l) + h;
F_Inc(k);
big := F_Inc(n := k, step := 2);
s := k;
END_FUNCTION_BLOCK
""", "t.st")
    block = lib.block("FB_T")("t")
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    d = block.__dict__
    assert (d["r"], d["_v_L"], d["s"], d["big"]) == (13, 345, 3, True)
    # A scalar in-out that is an element: passed in, and stored back into the element.
    lib = compile_text("""
FUNCTION F_Inc : BOOL
VAR_IN_OUT n : INT; END_VAR
n := n + 1;
END_FUNCTION
FUNCTION_BLOCK FB_T
VAR a : ARRAY[0..1] OF INT; END_VAR
F_Inc(a[1]);
F_Inc(a[1]);
END_FUNCTION_BLOCK
""", "t.st")
    block = lib.block("FB_T")("t")
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert block.__dict__["_v_A"] == [0, 2]


def test_a_real_divisor_that_rounds_to_zero_fails_at_run_time_not_in_the_compiler() -> None:
    with pytest.raises(StRuntimeError, match="division by zero"):
        out("VAR_OUTPUT r : REAL; END_VAR", "r := REAL#1.0 / 1.0E-50;")


def test_real_constants_fold_beside_a_zero() -> None:
    assert out("VAR_OUTPUT r : LREAL; END_VAR", "r := 1.5 + 0.0;") == 1.5


def test_for_bounds_may_be_enumeration_values_or_reals() -> None:
    lib = compile_text("""
TYPE E : (a, b, c); END_TYPE
FUNCTION_BLOCK FB_T
VAR i : INT; END_VAR
VAR_OUTPUT r : INT; END_VAR
FOR i := 0 TO E.c DO r := r + 1; END_FOR
FOR i := 0 TO 2.6 DO r := r + 10; END_FOR
END_FUNCTION_BLOCK
""", "t.st")
    block = lib.block("FB_T")("t")
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert block.__dict__["r"] == 3 + 40


@pytest.mark.parametrize(("body", "value"), [
    ("r := BOOL_TO_DINT((t * 3) = T#300ms);", 1),
    ("r := BOOL_TO_DINT(t + T#200ms = T#0.3s);", 1),
    ("r := BOOL_TO_DINT(T#1.1s = T#1s100ms);", 1),
    ("r := TIME_TO_DINT(t / 3);", 33),
    ("r := T#1s / t;", 10), ("r := T#-1s / T#300ms;", -3),
    ("r := BOOL_TO_DINT(DINT_TO_TIME(300) = T#300ms);", 1)])
def test_time_is_exact_on_the_nanosecond_grid(body: str, value: int) -> None:
    assert out("VAR_OUTPUT r : DINT; END_VAR VAR t : TIME := T#100ms; END_VAR", body) == value


@pytest.mark.parametrize(("expr", "value"), [
    ("MIN(i, u)", -5), ("MAX(s, b)", 200), ("SEL(TRUE, i, u)", 3), ("SHL(i + u, 1)", -4)])
def test_mixed_signedness_at_one_width_takes_the_wider_signed_type(expr: str,
                                                                 value: int) -> None:
    decls = "VAR i : INT := -5; u : UINT := 3; s : SINT := -1; b : BYTE := 200; END_VAR"
    assert _r(decls, f"r := {expr};") == value


@pytest.mark.parametrize(("decls", "body", "value"), [
    # LIMIT is MAX(MN, MIN(IN, MX)): MN wins when MN > MX
    ("VAR a : INT := 0; END_VAR", "r := LIMIT(a, a, -4);", 0),
    # FOR stores its start before it evaluates the end (which may read the control),
    # and evaluates the end again before each pass, as TwinCAT does: 2..6, not 2..10
    ("VAR i : INT; n : INT; END_VAR", "FOR i := 2 TO 12 - i DO n := n + 1; END_FOR r := n;", 5),
    # a comparison function evaluates all its inputs (the third divides by zero)
    ("VAR z : INT; b : BOOL; END_VAR", "b := LE(1, 0, 1 / z); r := 1;", None),
    # an integer compared with a REAL is converted to REAL first
    ("VAR x : REAL := 16777216.0; d : DINT := 16777217; END_VAR",
     "r := BOOL_TO_LINT(x = d);", 1),
    ("VAR x : REAL := REAL#0.1; END_VAR", "r := BOOL_TO_LINT(x = 0.1);", 1),
    # ... and in a REAL operation (16777217 is no REAL: it becomes 16777216)
    ("VAR x : REAL := 1.0; d : DINT := 16777217; END_VAR", "r := REAL_TO_LINT(d + x);",
     16777216),
    # an integer above 2**53 converted to REAL is rounded once
    ("VAR q : LINT := 9007199791611905; END_VAR", "r := REAL_TO_LINT(LINT_TO_REAL(q));",
     9007200328482816),
    # round half away from zero, exactly
    ("VAR x : LREAL := 0.49999999999999994; END_VAR", "r := LREAL_TO_LINT(x);", 0),
    ("VAR x : LREAL := 4503599627370497.0; END_VAR", "r := LREAL_TO_LINT(x);",
     4503599627370497),
    # writing the sign bit makes a signed integer negative
    ("VAR s : SINT := 5; END_VAR", "s.7 := TRUE; r := s;", -123),
])
def test_what_the_differential_campaign_found(decls: str, body: str,
                                              value: int | None) -> None:
    if value is None:
        with pytest.raises(StRuntimeError, match="division by zero"):
            _r(decls, body)
    else:
        assert _r(decls, body) == value


def test_comparisons_of_constants_are_constants() -> None:
    # RuSTy's constants.rs: cB : BOOL := (cI - 5 = 5) in a VAR_GLOBAL CONSTANT
    text = ("VAR_GLOBAL CONSTANT cI : DINT := 2 * 5; cB : BOOL := (cI - 5 = 5);\n"
            "cR : BOOL := REAL#0.5 < cI; cS : BOOL := 'ab' <> 'ab'; END_VAR\n"
            "FUNCTION_BLOCK FB_T VAR_OUTPUT b, r, s : BOOL; END_VAR\n"
            "b := cB; r := cR; s := cS;\nEND_FUNCTION_BLOCK\n")
    block = compile_text(text, "t.st").block("FB_T")("t")
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert (block.__dict__["b"], block.__dict__["r"], block.__dict__["s"]) == (True, True, False)


def test_an_array_type_with_an_initial_value_starts_there() -> None:
    # RuSTy's lit test init/array_multiplied_mixed_init.st: [5(10), 3(20), 99, 100]
    text = ("TYPE T10 : ARRAY[0..9] OF DINT := [5(10), 3(20), 99, 100]; END_TYPE\n"
            "TYPE T10b : T10; END_TYPE\n"
            "FUNCTION_BLOCK FB_T VAR_OUTPUT r : LINT; END_VAR VAR a : T10; b : T10b; END_VAR\n"
            "r := a[0] + a[4] * 10 + a[5] * 1000 + a[8] * 100000 + b[9] * 10000000;\n"
            "a[0] := 0;\nEND_FUNCTION_BLOCK\n")
    block = compile_text(text, "t.st").block("FB_T")("t")
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert block.__dict__["r"] == 10 + 100 + 20000 + 9900000 + 1000000000
    block.reset()
    block.call(CycleContext(now_s=0.0, dt_s=0.01, cycle=0))
    assert block.__dict__["r"] == 10 + 100 + 20000 + 9900000 + 1000000000


def test_an_initial_value_of_a_struct_alias_type_is_refused_not_ignored() -> None:
    text = ("TYPE P : STRUCT x : INT; END_STRUCT END_TYPE\nTYPE P2 : P := (x := 3); END_TYPE\n"
            "FUNCTION_BLOCK FB_T VAR p : P2; END_VAR\nEND_FUNCTION_BLOCK\n")
    with pytest.raises(StCompileError, match=r"t\.st:2:6: an initial value of the TYPE P2"):
        compile_text(text, "t.st")


@pytest.mark.parametrize(("expr", "value"), [
    ("REAL_TRUNC_SINT(5.6)", 5), ("REAL_TRUNC_UDINT(5.6)", 5), ("REAL_TRUNC_INT(-5.6)", -5),
    ("LREAL_TRUNC_LINT(LREAL#-7.9)", -7), ("LREAL_TRUNC_DINT(2.5E9)", -1794967296),
    ("REAL_TRUNC_INT(LREAL#70000.9)", 4464)])
def test_typed_truncations(expr: str, value: int) -> None:
    # IEC 61131-3 3rd ed. table 22 (RuSTy's lit test conversion/real_trunc_int.st); the
    # result is narrowed to its type like every conversion
    assert _r("", f"r := {expr};") == value


@pytest.mark.parametrize(("body", "value"), [
    ("r := TIME_TO_DINT(ADD_TIME(t, T#3s));", 3100),
    ("r := TIME_TO_DINT(SUB_TIME(t, T#1s));", -900),
    ("r := TIME_TO_DINT(MUL_TIME(t, 3));", 300), ("r := TIME_TO_DINT(DIV_TIME(T#1s, 4));", 250),
    ("r := BOOL_TO_DINT(ADD_TIME(t, T#200ms) = T#0.3s);", 1)])
def test_the_time_functions_of_table_30(body: str, value: int) -> None:
    # ADD_TIME, SUB_TIME, MUL_TIME, DIV_TIME: the operators on TIME (RuSTy's lit test
    # builtin/datetime_arithmetic_time.st)
    assert out("VAR_OUTPUT r : DINT; END_VAR VAR t : TIME := T#100ms; END_VAR", body) == value


def test_add_time_of_a_number_is_a_type_mismatch() -> None:
    with pytest.raises(StCompileError, match=r"ADD_TIME needs \(TIME, TIME\), found TIME and"):
        out("VAR_OUTPUT r : TIME; END_VAR VAR t : TIME; END_VAR", "r := ADD_TIME(t, 5);")
