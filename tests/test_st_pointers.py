"""Pointers and references in ST (issue 23 item 2): ``POINTER TO``, ``REFERENCE TO``,
``ADR``, ``REF=``, ``^``, ``__ISVALIDREF``, pointer arithmetic and comparison, ``SIZEOF``,
``MEMCPY``/``MEMSET``/``MEMCMP``; values from Beckhoff's TwinCAT 3 documentation where
it gives them, misuse at compile time and bad dereferences at run time."""

from __future__ import annotations

import struct
import textwrap

import pytest

from function_blocks.st_runtime.st_block import StRuntimeError
from io_config.structured_text.errors import StCompileError
from runtime.function_block import CycleContext
from tests.st_helpers import library, run_body


def _issues(text: str) -> list[str]:
    with pytest.raises(StCompileError) as info:
        library(textwrap.dedent(text))
    return [str(i) for i in info.value.issues]


def test_pointer_to_int_adr_and_dereference() -> None:
    """Beckhoff Infosys, TwinCAT 3 PLC, "POINTER": ``pt := ADR(var_int1); var_int2 :=
    pt^;`` gives var_int2 = 5."""
    b = run_body("VAR pt : POINTER TO INT; var_int1 : INT := 5; var_int2 : INT; END_VAR",
                 "pt := ADR(var_int1);\nvar_int2 := pt^;\npt^ := 7;")
    assert b.__dict__["_v_VAR_INT2"] == 5
    assert b.__dict__["_v_VAR_INT1"] == 7  # written through the pointer


def test_reference_to_int_ref_assignment() -> None:
    """Beckhoff Infosys, TwinCAT 3 PLC, "Reference": ``ref_int REF= a; ref_int := 12;``
    (a is 12) ``b := ref_int * 2;`` (b is 24) ``ref_int REF= b; ref_int := a / 2;`` (b
    is 6)."""
    b = run_body("VAR ref_int : REFERENCE TO INT; a : INT; b : INT; seen_b : INT; END_VAR",
                 "ref_int REF= a;\nref_int := 12;\nb := ref_int * 2;\nseen_b := b;\n"
                 "ref_int REF= b;\nref_int := a / 2;")
    d = b.__dict__
    assert (d["_v_A"], d["_v_SEEN_B"], d["_v_B"]) == (12, 24, 6)


def test_isvalidref() -> None:
    """Beckhoff Infosys, TwinCAT 3 PLC, "__ISVALIDREF": TRUE for a reference assigned
    with REF=, FALSE for one never assigned."""
    b = run_body("VAR iRef1, iRef2 : REFERENCE TO INT; iA : INT; b1, b2 : BOOL; END_VAR",
                 "iRef1 REF= iA;\nb1 := __ISVALIDREF(iRef1);\nb2 := __ISVALIDREF(iRef2);")
    assert (b.__dict__["_v_B1"], b.__dict__["_v_B2"]) == (True, False)


def test_reference_to_struct_assigns_values() -> None:
    """Beckhoff Infosys, TwinCAT 3 PLC, "Reference": ``refA := refB`` assigns the value
    (both are dereferenced implicitly); ``refB REF= stB2`` rebinds refB only."""
    lib = library(textwrap.dedent("""\
        TYPE ST_Sample : STRUCT x : INT; y : LREAL; END_STRUCT END_TYPE
        FUNCTION_BLOCK FB_T
        VAR refA, refB : REFERENCE TO ST_Sample; stA, stB1, stB2 : ST_Sample; END_VAR
        stB1.x := 3; stB1.y := 1.5; stB2.x := 9;
        refA REF= stA;
        refB REF= stB1;
        refA := refB;
        refB REF= stB2;
        refB.x := refB.x + 1;
        END_FUNCTION_BLOCK
        """))
    b = lib.block("FB_T")("t")
    b.call(CycleContext())
    d = b.__dict__
    assert (d["_v_STA"].f_X, d["_v_STA"].f_Y) == (3, 1.5)
    assert d["_v_STB2"].f_X == 10 and d["_v_STB1"].f_X == 3


def test_sizeof_elementary_array_string_and_struct_alignment() -> None:
    """Beckhoff Infosys, TwinCAT 3 PLC, "SIZEOF": ``SIZEOF(arr1)`` of ``ARRAY[0..4] OF
    INT`` is 10. STRING(n) takes n + 1 bytes; a struct's fields are aligned to their
    size (at most 8) and the struct padded to its largest alignment (x64)."""
    lib = library(textwrap.dedent("""\
        TYPE ST_A : STRUCT b : BYTE; d : DINT; END_STRUCT END_TYPE
        TYPE ST_B : STRUCT b : BYTE; r : LREAL; w : WORD; END_STRUCT END_TYPE
        TYPE ST_C : STRUCT b : BOOL; s : STRING(5); i : INT; END_STRUCT END_TYPE
        FUNCTION_BLOCK FB_T
        VAR_OUTPUT n : ARRAY[1..9] OF UDINT; END_VAR
        VAR arr1 : ARRAY[0..4] OF INT; s : STRING(10); p : POINTER TO BYTE; END_VAR
        n[1] := SIZEOF(arr1); n[2] := SIZEOF(s); n[3] := SIZEOF(ST_A); n[4] := SIZEOF(ST_B);
        n[5] := SIZEOF(ST_C); n[6] := SIZEOF(LREAL); n[7] := SIZEOF(p);
        n[8] := SIZEOF(WSTRING); n[9] := SIZEOF(BOOL);
        END_FUNCTION_BLOCK
        """))
    b = lib.block("FB_T")("t")
    b.call(CycleContext())
    assert list(b.__dict__["n"]) == [10, 11, 8, 24, 10, 8, 8, 162, 1]


def test_pointer_to_byte_walks_a_string_and_writes_it() -> None:
    """A string's byte image is its characters and a NUL (TwinCAT's STRING), as OSCAT's
    CODE and MIRROR read and write it through ``POINTER TO BYTE``."""
    b = run_body("VAR s : STRING(10) := 'abc'; p : POINTER TO BYTE; q : POINTER TO "
                 "ARRAY[1..255] OF BYTE; c1, c4 : BYTE; END_VAR",
                 "p := ADR(s);\nc1 := p^;\nq := ADR(s);\nc4 := q^[4];\n"
                 "p := p + 1;\np^ := 66;\np := p + 2;\np^ := 100;\np := p + 1;\np^ := 0;")
    d = b.__dict__
    assert (d["_v_C1"], d["_v_C4"]) == (97, 0)
    assert d["_v_S"] == "aBcd"


def test_pointer_arithmetic_over_an_array_and_comparison() -> None:
    """TwinCAT's pointer arithmetic counts bytes: ``p + SIZEOF(x)`` is the next element;
    pointers compare equal when they name the same place, and 0 is the null pointer."""
    b = run_body("VAR a : ARRAY[1..4] OF DINT := [10, 20, 30, 40]; p, e : POINTER TO DINT;"
                 " sum : DINT; eq, null, lt : BOOL; n : LINT; END_VAR",
                 "p := ADR(a[1]);\ne := ADR(a[4]);\nWHILE p <> e + 4 DO\n"
                 "  sum := sum + p^;\n  p := p + SIZEOF(DINT);\nEND_WHILE;\n"
                 "eq := ADR(a[3]) = ADR(a) + 8;\nnull := e = 0;\nlt := ADR(a[1]) < e;\n"
                 "n := e - ADR(a);")
    d = b.__dict__
    assert d["_v_SUM"] == 100
    assert (d["_v_EQ"], d["_v_NULL"], d["_v_LT"], d["_v_N"]) == (True, False, True, 12)


def test_pointer_to_array_over_a_smaller_array_in_a_function() -> None:
    """OSCAT's ARRAY_AVG idiom: ``pt : POINTER TO ARRAY[0..32000] OF REAL`` over the
    caller's array with its SIZEOF; the elements past its end are never reached."""
    lib = library(textwrap.dedent("""\
        FUNCTION F_Avg : REAL
        VAR_INPUT pt : POINTER TO ARRAY[0..32000] OF REAL; size : UINT; END_VAR
        VAR i, stop : UINT; END_VAR
        stop := SHR(size, 2) - 1;
        F_Avg := pt^[0];
        FOR i := 1 TO stop DO F_Avg := F_Avg + pt^[i]; END_FOR;
        F_Avg := F_Avg / UINT_TO_REAL(stop + 1);
        END_FUNCTION
        FUNCTION_BLOCK FB_T
        VAR_OUTPUT avg : REAL; END_VAR
        VAR_INPUT extra : UINT; END_VAR
        VAR arr : ARRAY[1..4] OF REAL := [1.0, 2.0, 3.0, 6.0]; END_VAR
        avg := F_Avg(ADR(arr), SIZEOF(arr) + extra);
        END_FUNCTION_BLOCK
        """))
    b = lib.block("FB_T")("t")
    b.call(CycleContext())
    assert b.__dict__["avg"] == 3.0
    b.__dict__["extra"] = 4  # one REAL past the end: a block error at the ST line
    with pytest.raises(StRuntimeError, match=r"test.st:6: invalid pointer: 4 bytes at "
                                             r"offset 16 are outside the 16 bytes"):
        b.call(CycleContext())


def test_null_dereference_is_a_block_error_naming_the_line() -> None:
    with pytest.raises(StRuntimeError, match=r"test.st:3: invalid pointer: dereference of "
                                             r"a null pointer \(0\)"):
        run_body("VAR p : POINTER TO INT; x : INT; END_VAR", "x := p^;")
    with pytest.raises(StRuntimeError, match=r"test.st:3: invalid pointer"):
        run_body("VAR r : REFERENCE TO INT; END_VAR", "r := 3;")


def test_pointer_kept_between_cycles_in_a_block() -> None:
    b = run_body("VAR p : POINTER TO INT; n : INT; first : BOOL := TRUE; END_VAR",
                 "IF first THEN p := ADR(n); first := FALSE; END_IF;\np^ := p^ + 1;",
                 cycles=3)
    assert b.__dict__["_v_N"] == 3


def test_memset_memcpy_memcmp_over_byte_images() -> None:
    """Tc2_System "MEMSET", "MEMCPY", "MEMCMP": n bytes from address to address;
    MEMCMP gives 0 when equal, else the sign of the first differing byte. A DWORD's
    bytes are little-endian (x64); a struct's padding holds nothing."""
    lib = library(textwrap.dedent("""\
        TYPE ST_P : STRUCT b : BYTE; d : DINT; r : REAL; END_STRUCT END_TYPE
        FUNCTION_BLOCK FB_T
        VAR
            dw : ARRAY[0..1] OF DWORD := [16#11223344, 16#55667788];
            by8 : ARRAY[0..7] OF BYTE;
            st1, st2 : ST_P;
            c_eq, c_lt, c_gt : DINT;
            s : STRING(5) := 'hello';
        END_VAR
        MEMCPY(ADR(by8), ADR(dw), SIZEOF(dw));
        st1.b := 1; st1.d := -2; st1.r := 1.5;
        MEMCPY(ADR(st2), ADR(st1), SIZEOF(ST_P));
        c_eq := MEMCMP(ADR(st1), ADR(st2), SIZEOF(ST_P));
        st2.d := -1;
        c_lt := MEMCMP(ADR(st1), ADR(st2), SIZEOF(ST_P));
        c_gt := MEMCMP(ADR(st2), ADR(st1), SIZEOF(ST_P));
        MEMSET(ADR(st1), 0, SIZEOF(st1));
        MEMSET(ADR(s) + 2, 16#41, 2);
        END_FUNCTION_BLOCK
        """))
    b = lib.block("FB_T")("t")
    b.call(CycleContext())
    d = b.__dict__
    assert d["_v_BY8"] == list(struct.pack("<II", 0x11223344, 0x55667788))
    assert (d["_v_C_EQ"], d["_v_C_LT"], d["_v_C_GT"]) == (0, -1, 1)
    assert (d["_v_ST2"].f_B, d["_v_ST2"].f_D, d["_v_ST2"].f_R) == (1, -1, 1.5)
    assert (d["_v_ST1"].f_B, d["_v_ST1"].f_D, d["_v_ST1"].f_R) == (0, 0, 0.0)
    assert d["_v_S"] == "heAAo"


def test_memcpy_past_the_end_is_a_block_error() -> None:
    with pytest.raises(StRuntimeError, match=r"test.st:3: invalid pointer: 9 bytes at "
                                             r"offset 0 are outside the 8 bytes"):
        run_body("VAR a, b : ARRAY[0..1] OF DWORD; END_VAR",
                 "MEMCPY(ADR(a), ADR(b), SIZEOF(b) + 1);")


def test_pointer_to_struct_and_a_field() -> None:
    lib = library(textwrap.dedent("""\
        TYPE ST_V : STRUCT x : INT; y : INT; END_STRUCT END_TYPE
        FUNCTION F_Inc : BOOL
        VAR_INPUT p : POINTER TO ST_V; END_VAR
        p^.x := p^.x + 1;
        F_Inc := TRUE;
        END_FUNCTION
        FUNCTION_BLOCK FB_T
        VAR v : ST_V; py : POINTER TO INT; ok : BOOL; END_VAR
        ok := F_Inc(ADR(v));
        py := ADR(v.y);
        py^ := 5;
        END_FUNCTION_BLOCK
        """))
    b = lib.block("FB_T")("t")
    b.call(CycleContext())
    assert (b.__dict__["_v_V"].f_X, b.__dict__["_v_V"].f_Y) == (1, 5)


def test_misuse_is_a_compile_error_at_file_line_col() -> None:
    issues = _issues("""\
        FUNCTION_BLOCK FB_T
        VAR x : INT; p : POINTER TO INT; r : REFERENCE TO INT; END_VAR
        VAR CONSTANT K : INT := 3; END_VAR
        p := ADR(K);
        x := x^;
        p := 5;
        p := ADR(x + 1);
        x := p;
        x REF= x;
        p := p * 2;
        IF p = 3 THEN x := 1; END_IF;
        r REF= K;
        r REF= p;
        END_FUNCTION_BLOCK
        """)
    assert issues == [
        "test.st:4:10: ADR of the constant K: a constant has no address",
        "test.st:5:6: cannot dereference x^: ^ needs a POINTER, found INT",
        "test.st:6:6: type mismatch: a POINTER TO INT holds ADR(...), another pointer or 0,"
        " found ANY_INT",
        "test.st:7:10: ADR needs a variable, found x + 1",
        "test.st:8:6: type mismatch in assignment: expected INT, found POINTER TO INT",
        "test.st:9:1: REF= needs a REFERENCE TO variable on its left, found INT",
        "test.st:10:6: type mismatch: pointer arithmetic is pointer + integer, pointer - "
        "integer or pointer - pointer, found POINTER TO INT * ANY_INT",
        "test.st:11:4: type mismatch: a pointer compares with a pointer or 0, found ANY_INT",
        "test.st:12:8: REF= of the constant K: a constant has no address",
        "test.st:13:8: type mismatch in REF=: REFERENCE TO INT cannot refer to POINTER TO INT",
    ]


def test_function_result_string_length_is_kept() -> None:
    """``FUNCTION F : STRING(255)`` (blark reads the length as a parameter) holds 255
    characters, and ADR(F) points to 256 bytes (was 80 and 81)."""
    lib = library(textwrap.dedent("""\
        FUNCTION F : STRING(255)
        VAR_INPUT n : INT; END_VAR
        VAR i : INT; p : POINTER TO ARRAY[0..255] OF BYTE; END_VAR
        FOR i := 1 TO n DO F := CONCAT(F, 'x'); END_FOR;
        p := ADR(F);
        p^[n - 1] := 89;
        END_FUNCTION
        """))
    assert lib.functions["F"](CycleContext(), 100) == "x" * 99 + "Y"


def test_sizeof_has_the_smallest_unsigned_type_of_its_value() -> None:
    """Beckhoff Infosys, TwinCAT 3 PLC, "SIZEOF": the constant is a USINT below 256, a
    UINT below 65536, else a UDINT (XSIZEOF: ULINT on x64); so ``NOT`` works at that
    width."""
    b = run_body("VAR arr1 : ARRAY[0..4] OF INT; big : ARRAY[0..199] OF INT; "
                 "n1, n2, n3 : ULINT; END_VAR",
                 "n1 := NOT SIZEOF(arr1);\nn2 := NOT SIZEOF(big);\nn3 := NOT XSIZEOF(arr1);")
    d = b.__dict__
    assert (d["_v_N1"], d["_v_N2"], d["_v_N3"]) == (255 - 10, 65535 - 400, 2**64 - 1 - 10)


def test_a_bit_of_a_dereferenced_pointer_is_written_in_place() -> None:
    b = run_body("VAR w : WORD := 16#00F0; p : POINTER TO WORD; r : REFERENCE TO WORD; "
                 "END_VAR",
                 "p := ADR(w);\np^.0 := TRUE;\nr REF= w;\nr.%B1 := 16#AB;")
    assert b.__dict__["_v_W"] == 0xABF1


def test_reference_to_a_base_block_runs_the_instances_overrides() -> None:
    lib = library(textwrap.dedent("""\
        FUNCTION_BLOCK FB_Base
        END_FUNCTION_BLOCK
        METHOD Scale : INT
        VAR_INPUT x : INT; END_VAR
        Scale := x;
        END_METHOD
        FUNCTION_BLOCK FB_Double EXTENDS FB_Base
        END_FUNCTION_BLOCK
        METHOD Scale : INT
        VAR_INPUT x : INT; END_VAR
        Scale := 2 * x;
        END_METHOD
        FUNCTION_BLOCK FB_T
        VAR_OUTPUT y, z : INT; END_VAR
        VAR d : FB_Double; r : REFERENCE TO FB_Base; p : POINTER TO FB_Base; END_VAR
        r REF= d;
        y := r.Scale(21);
        p := ADR(d);
        z := p^.Scale(5);
        END_FUNCTION_BLOCK
        """))
    b = lib.block("FB_T")("t")
    b.call(CycleContext())
    assert (b.__dict__["y"], b.__dict__["z"]) == (42, 10)


def test_extensible_comparison_takes_references_and_variables_in_place() -> None:
    """``GT(a, r, c)``: the middle inputs are read twice, which a reference, p^ and a
    variable kept in the instance (a block that takes an address) allow."""
    b = run_body("VAR a : INT := 3; m : INT := 2; c : INT := 1; r : REFERENCE TO INT; "
                 "q1, q2 : BOOL; END_VAR",
                 "r REF= m;\nq1 := GT(a, r, c);\nq2 := GT(a, m, c, 5);")
    assert (b.__dict__["_v_Q1"], b.__dict__["_v_Q2"]) == (True, False)


def test_isvalidref_of_an_interface() -> None:
    """Beckhoff Infosys, TwinCAT 3 PLC, "__ISVALIDREF": also for an interface variable,
    TRUE once it holds an instance."""
    lib = library(textwrap.dedent("""\
        INTERFACE I_Run
        END_INTERFACE
        METHOD Go : INT
        END_METHOD
        FUNCTION_BLOCK FB_R IMPLEMENTS I_Run
        END_FUNCTION_BLOCK
        METHOD Go : INT
        Go := 1;
        END_METHOD
        FUNCTION_BLOCK FB_T
        VAR r : FB_R; i : I_Run; before, after : BOOL; END_VAR
        before := __ISVALIDREF(i);
        i := r;
        after := __ISVALIDREF(i);
        END_FUNCTION_BLOCK
        """))
    b = lib.block("FB_T")("t")
    b.call(CycleContext())
    assert (b.__dict__["_v_BEFORE"], b.__dict__["_v_AFTER"]) == (False, True)


def test_adr_of_a_dereference_is_the_pointer() -> None:
    b = run_body("VAR a : ARRAY[0..3] OF INT; p, q : POINTER TO INT; i : INT := 2; "
                 "same : BOOL; END_VAR",
                 "p := ADR(a);\nq := ADR(p[i]);\nq^ := 9;\nsame := q = p + 4;")
    assert b.__dict__["_v_A"] == [0, 0, 9, 0] and b.__dict__["_v_SAME"] is True
