"""ST operators: integer wrap-around per type, truncating division and MOD, precedence,
bit strings, shifts and rotations, REAL vs LREAL, TIME arithmetic, conversions."""

from __future__ import annotations

import math
import struct

import pytest

from tests.st_helpers import out


def _int(t: str, expr: str, extra: str = "") -> int:
    return int(out(f"VAR_OUTPUT r : {t}; END_VAR VAR a : {t}; b : {t}; {extra} END_VAR",
                   expr))


@pytest.mark.parametrize(("t", "start", "expected"), [
    ("SINT", 127, -128), ("INT", 32767, -32768), ("DINT", 2147483647, -2147483648),
    ("LINT", 2**63 - 1, -(2**63)), ("USINT", 255, 0), ("UINT", 65535, 0),
    ("UDINT", 2**32 - 1, 0), ("ULINT", 2**64 - 1, 0), ("BYTE", 255, 0),
    ("WORD", 65535, 0), ("DWORD", 2**32 - 1, 0), ("LWORD", 2**64 - 1, 0),
])
def test_addition_wraps_at_the_type_width(t: str, start: int, expected: int) -> None:
    assert _int(t, f"a := {start}; r := a + 1;") == expected


@pytest.mark.parametrize(("t", "expected"), [("SINT", 127), ("USINT", 255), ("INT", 32767),
                                             ("UINT", 65535)])
def test_subtraction_below_the_minimum_wraps(t: str, expected: int) -> None:
    lo = {"SINT": -128, "USINT": 0, "INT": -32768, "UINT": 0}[t]
    assert _int(t, f"a := {lo}; r := a - 1;") == expected


def test_multiplication_wraps_on_store_and_intermediates_are_64_bit() -> None:
    assert _int("INT", "a := 300; r := a * 300;") == (90000 + 32768) % 65536 - 32768
    # TwinCAT computes (a + a) in a 64-bit register: no INT overflow before the division
    assert _int("INT", "a := 20000; r := (a + a) / 2;") == 20000
    # ... and wraps at 64 bits: 2**62 * 4 is 0 there
    assert _int("LINT", "a := 4611686018427387904; r := (a * 4) / 4;") == 0


def test_negation_of_the_minimum_wraps() -> None:
    assert _int("SINT", "a := -128; r := -a;") == -128


@pytest.mark.parametrize(("a", "b", "q", "m"), [(7, 2, 3, 1), (-7, 2, -3, -1), (7, -2, -3, 1),
                                                (-7, -2, 3, -1)])
def test_integer_division_truncates_and_mod_takes_the_dividend_sign(
        a: int, b: int, q: int, m: int) -> None:
    assert _int("DINT", f"a := {a}; b := {b}; r := a / b;") == q
    assert _int("DINT", f"a := {a}; b := {b}; r := a MOD b;") == m


def test_constant_folding_truncates_too() -> None:
    assert _int("DINT", "r := -7 / 2;") == -3
    assert _int("DINT", "r := -7 MOD 2;") == -1


def test_dint_min_divided_by_minus_one_wraps() -> None:
    assert _int("DINT", "a := -2147483648; b := -1; r := a / b;") == -2147483648


@pytest.mark.parametrize(("expr", "expected"), [
    ("2 + 3 * 4", 14), ("(2 + 3) * 4", 20), ("10 - 4 - 3", 3), ("100 / 10 / 5", 2),
    ("2 + 7 MOD 4 * 2", 8), ("-2 * 3", -6), ("- (2 + 3) * 2", -10), ("17 MOD 5 MOD 3", 2),
])
def test_arithmetic_precedence(expr: str, expected: int) -> None:
    assert _int("DINT", f"r := {expr};") == expected


@pytest.mark.parametrize(("expr", "expected"), [
    ("TRUE OR FALSE AND FALSE", True),      # AND binds tighter than OR
    ("TRUE XOR TRUE OR TRUE", True),        # XOR tighter than OR
    ("FALSE AND TRUE XOR TRUE", True),      # AND tighter than XOR
    ("NOT FALSE AND FALSE", False),         # NOT binds tightest
    ("1 + 2 = 3 AND 2 < 3", True),          # comparisons tighter than AND
    ("3 > 2 = TRUE", True),                 # < > tighter than = (IEC table)
])
def test_boolean_precedence(expr: str, expected: bool) -> None:
    assert out("VAR_OUTPUT r : BOOL; END_VAR", f"r := {expr};") is expected


def test_bit_string_operators() -> None:
    assert _int("BYTE", "a := 16#F0; r := NOT a;") == 0x0F
    assert _int("WORD", "a := 16#FF00; r := a AND 16#0FF0 OR 16#0001;") == 0x0F01
    assert _int("DWORD", "a := 16#FFFF0000; r := a XOR 16#FFFFFFFF;") == 0x0000FFFF
    assert _int("INT", "a := 5; r := NOT a;") == -6


@pytest.mark.parametrize(("t", "expr", "expected"), [
    ("BYTE", "SHL(a, 1)", 0x02), ("BYTE", "SHL(a, 8)", 0), ("BYTE", "SHR(a, 1)", 0x40),
    ("BYTE", "ROL(a, 1)", 0x03), ("BYTE", "ROR(a, 1)", 0xC0), ("WORD", "ROL(a, 4)", 0x0018),
    ("DWORD", "ROR(a, 4)", 0x10000008),
])
def test_shifts_and_rotations_work_at_the_type_width(t: str, expr: str, expected: int) -> None:
    start = 0x81 if t != "WORD" and t != "DWORD" else 0x8001
    if t == "DWORD":
        start = 0x00000081
    assert _int(t, f"a := {start}; r := {expr};") == expected


def test_real_rounds_to_float32_and_lreal_does_not() -> None:
    r = out("VAR_OUTPUT r : REAL; END_VAR VAR a : REAL; END_VAR", "a := 0.1; r := a * 3.0;")
    f = struct.unpack("f", struct.pack("f", 0.1))[0]
    expected = struct.unpack("f", struct.pack("f", f * 3.0))[0]
    assert r == expected and r != 0.1 * 3.0
    lr = out("VAR_OUTPUT r : LREAL; END_VAR VAR a : LREAL; END_VAR", "a := 0.1; r := a * 3.0;")
    assert lr == 0.1 * 3.0


def test_real_accumulation_loses_precision_as_float32() -> None:
    body = "FOR i := 1 TO 1000 DO r := r + 0.1; END_FOR"
    r = out("VAR_OUTPUT r : REAL; END_VAR VAR i : INT; END_VAR", body)
    acc = 0.0
    for _ in range(1000):
        acc = struct.unpack("f", struct.pack("f", acc + struct.unpack(
            "f", struct.pack("f", 0.1))[0]))[0]
    assert r == pytest.approx(acc, abs=1e-4) and abs(r - 100.0) > 1e-4


def test_integer_to_real_mixes() -> None:
    assert out("VAR_OUTPUT r : LREAL; END_VAR VAR a : INT; END_VAR", "a := 7; r := a / 2.0;") \
        == 3.5


def test_time_literals_and_arithmetic() -> None:
    decls = "VAR_OUTPUT r : TIME; ms : DINT; END_VAR"
    block_r = out(decls, "r := T#1s500ms + T#250ms * 2 - TIME#1m / 60;")
    assert block_r == pytest.approx(1.5 + 0.5 - 1.0)
    assert out("VAR_OUTPUT r : DINT; END_VAR", "r := TIME_TO_DINT(T#1h2m3s4ms);") == \
        3_723_004
    assert out("VAR_OUTPUT r : TIME; END_VAR", "r := DINT_TO_TIME(2500);") == 2.5
    assert out("VAR_OUTPUT r : TIME; END_VAR", "r := T#-1.5s;") == -1.5


@pytest.mark.parametrize(("expr", "t", "expected"), [
    # Beckhoff: LTIME counts nanoseconds, TIME milliseconds (found by the differential
    # test: LTIME_TO_LINT gave ms, UDINT_TO_LTIME read ms).
    ("LTIME_TO_LINT(LTIME#1d11h21m44s790ms)", "LINT", 127_304_790_000_000),
    ("LTIME_TO_ULINT(LTIME#2us5ns)", "ULINT", 2005), ("TIME_TO_LINT(T#2s)", "LINT", 2000),
    ("LTIME_TO_LINT(LTIME#1s2ms3us4ns)", "LINT", 1_002_003_004),
    ("LTIME_TO_LREAL(LTIME#3ns)", "LREAL", 3.0),
    ("LTIME_TO_LINT(UDINT_TO_LTIME(8))", "LINT", 8),
    ("LTIME_TO_LINT(TIME_TO_LTIME(T#1s))", "LINT", 1_000_000_000),
    # DATE and DT count seconds since 1970, TOD ms since midnight (DT_TO_DATE kept the
    # time of day, DT_TO_TOD gave the seconds since 1970).
    ("DATE_TO_UDINT(DT_TO_DATE(DT#2020-02-03-04:05:06))", "UDINT", 1_580_688_000),
    ("TOD_TO_UDINT(DT_TO_TOD(DT#2020-02-03-04:05:06))", "UDINT", 14_706_000),
    ("DT_TO_UDINT(DATE_TO_DT(D#2020-02-03))", "UDINT", 1_580_688_000),
])
def test_time_and_calendar_conversions_count_their_units(expr: str, t: str,
                                                         expected: object) -> None:
    assert out(f"VAR_OUTPUT r : {t}; END_VAR", f"r := {expr};") == expected


@pytest.mark.parametrize(("expr", "t", "expected"), [
    ("REAL_TO_INT(2.5)", "INT", 3), ("REAL_TO_INT(-2.5)", "INT", -3),
    ("REAL_TO_INT(1.4)", "INT", 1), ("TRUNC(-2.7)", "DINT", -2),
    ("LREAL_TO_SINT(200.0)", "SINT", -56), ("INT_TO_BYTE(-1)", "BYTE", 255),
    ("DINT_TO_INT(70000)", "INT", 4464), ("BOOL_TO_INT(TRUE)", "INT", 1),
    ("STRING_TO_INT('42')", "INT", 42), ("INT_TO_STRING(-7)", "STRING", "-7"),
    ("BOOL_TO_STRING(TRUE)", "STRING", "TRUE"), ("TIME_TO_STRING(T#1m2s5ms)", "STRING",
                                                 "T#1m2s5ms"),
    ("REAL_TO_STRING(1.5)", "STRING", "1.5"), ("INT_TO_BOOL(3)", "BOOL", True),
    # As TwinCAT prints them (the messages TcUnit's own verifier expects of TwinCAT):
    # a REAL by its float32 digits, a whole LREAL with its decimal point, the calendar
    # types and LTIME as their literals.
    ("REAL_TO_STRING(REAL#1234.4)", "STRING", "1234.4"),
    ("REAL_TO_STRING(REAL#44.4)", "STRING", "44.4"),
    ("LREAL_TO_STRING(-23.0)", "STRING", "-23.0"),
    ("LREAL_TO_STRING(1.0E20)", "STRING", "1E+20"),
    ("DATE_TO_STRING(D#1996-05-06)", "STRING", "D#1996-05-06"),
    ("DT_TO_STRING(DT#1996-05-06-15:36:30)", "STRING", "DT#1996-05-06-15:36:30"),
    ("TOD_TO_STRING(TOD#15:36:30.123)", "STRING", "TOD#15:36:30.123"),
    ("TOD_TO_STRING(TOD#15:36:30)", "STRING", "TOD#15:36:30"),
    ("LTIME_TO_STRING(LTIME#1d2h3m4s5ms6us7ns)", "STRING", "LTIME#1d2h3m4s5ms6us7ns"),
    ("LTIME_TO_STRING(LTIME#0s)", "STRING", "LTIME#0ms"),
    ("TIME_TO_STRING(T#0s)", "STRING", "T#0ms"),
    ("TO_DINT(3.7)", "DINT", 4),
])
def test_type_conversions(expr: str, t: str, expected: object) -> None:
    assert out(f"VAR_OUTPUT r : {t}; END_VAR", f"r := {expr};") == expected


def test_implicit_real_to_int_assignment_rounds() -> None:
    assert out("VAR_OUTPUT r : INT; END_VAR VAR x : LREAL; END_VAR", "x := 2.6; r := x;") == 3


@pytest.mark.parametrize(("expr", "expected"), [
    ("ABS(-3.5)", 3.5), ("SQRT(16.0)", 4.0), ("LN(1.0)", 0.0), ("LOG(100.0)", 2.0),
    ("EXP(0.0)", 1.0), ("SIN(0.0)", 0.0), ("COS(0.0)", 1.0), ("ATAN(1.0)", math.pi / 4),
    ("EXPT(2.0, 10)", 1024.0), ("MIN(3.0, 1.0, 2.0)", 1.0), ("MAX(3.0, 1.0, 2.0)", 3.0),
    ("LIMIT(0.0, 5.0, 2.0)", 2.0), ("LIMIT(MN := 0.0, IN := -1.0, MX := 2.0)", 0.0),
    ("SEL(TRUE, 1.0, 2.0)", 2.0), ("SEL(G := FALSE, IN0 := 1.0, IN1 := 2.0)", 1.0),
    ("MUX(2, 1.0, 2.0, 3.0)", 3.0), ("SQRT(-1.0)", math.nan),
])
def test_numeric_standard_functions(expr: str, expected: float) -> None:
    r = out("VAR_OUTPUT r : LREAL; END_VAR", f"r := {expr};")
    if math.isnan(expected):
        assert math.isnan(r)
    else:
        assert r == pytest.approx(expected, rel=1e-12, abs=1e-15)


def test_abs_of_the_minimum_integer_wraps() -> None:
    assert _int("INT", "a := -32768; r := ABS(a);") == -32768


@pytest.mark.parametrize(("expr", "expected"), [
    ("LEN('hello')", 5), ("FIND('hello', 'll')", 3), ("FIND('hello', 'x')", 0),
])
def test_string_functions_returning_integers(expr: str, expected: int) -> None:
    assert out("VAR_OUTPUT r : INT; END_VAR", f"r := {expr};") == expected


@pytest.mark.parametrize(("expr", "expected"), [
    ("LEFT('hello', 2)", "he"), ("RIGHT('hello', 3)", "llo"), ("MID('hello', 3, 2)", "ell"),
    ("CONCAT('ab', 'cd', 'e')", "abcde"), ("INSERT('hello', 'XY', 2)", "heXYllo"),
    ("DELETE('hello', 2, 2)", "hlo"), ("REPLACE('hello', 'XY', 2, 2)", "hXYlo"),
    ("'it$'s $$5'", "it's $5"),
])
def test_string_functions(expr: str, expected: str) -> None:
    assert out("VAR_OUTPUT r : STRING; END_VAR", f"r := {expr};") == expected


def test_string_length_is_enforced_on_assignment() -> None:
    r = out("VAR_OUTPUT r : STRING(3); END_VAR VAR s : STRING; END_VAR",
            "s := 'abcdef'; r := s;")
    assert r == "abc"
