"""``ARRAY[*]`` in a VAR_IN_OUT with ``LOWER_BOUND`` / ``UPPER_BOUND`` (issue 23 item 2),
as Beckhoff documents them (TwinCAT 3 PLC, "ARRAY with variable length")."""

from __future__ import annotations

import textwrap

import pytest

from function_blocks.st_runtime.st_block import StRuntimeError
from io_config.structured_text.errors import StCompileError
from runtime.function_block import CycleContext
from tests.st_helpers import library

_FUNCTIONS = """\
FUNCTION F_CalcSum1DimArrayOfInt : DINT
VAR_IN_OUT aData : ARRAY[*] OF INT; END_VAR
VAR i : DINT; nSum : DINT; END_VAR
FOR i := LOWER_BOUND(aData, 1) TO UPPER_BOUND(aData, 1) DO
    nSum := nSum + aData[i];
END_FOR
F_CalcSum1DimArrayOfInt := nSum;
END_FUNCTION
FUNCTION F_Pass : DINT
VAR_IN_OUT a : ARRAY[*] OF INT; END_VAR
F_Pass := F_CalcSum1DimArrayOfInt(a);
END_FUNCTION
FUNCTION F_Corner : DINT
VAR_IN_OUT m : ARRAY[*, *] OF REAL; END_VAR
F_Corner := UPPER_BOUND(m, 2) - LOWER_BOUND(m, 2) + 1;
m[UPPER_BOUND(m, 1), UPPER_BOUND(m, 2)] := 7.5;
END_FUNCTION
FUNCTION F_At : INT
VAR_INPUT i : DINT; END_VAR
VAR_IN_OUT a : ARRAY[*] OF INT; END_VAR
F_At := a[i];
END_FUNCTION
"""


def test_variable_length_arrays_sum_pass_on_and_two_dimensions() -> None:
    """Beckhoff's example: F_CalcSum1DimArrayOfInt sums any ARRAY OF INT between its
    LOWER_BOUND and UPPER_BOUND; the in-out is the caller's array (written in place)."""
    lib = library(_FUNCTIONS + textwrap.dedent("""\
        FUNCTION_BLOCK FB_T
        VAR_OUTPUT s1, s2, cols, lo, hi : DINT; END_VAR
        VAR a : ARRAY[2..5] OF INT := [1, 2, 3, 4]; b : ARRAY[-1..1] OF INT := [10, 20, 30];
            m : ARRAY[1..2, 0..2] OF REAL; END_VAR
        s1 := F_CalcSum1DimArrayOfInt(a);
        s2 := F_Pass(b);
        cols := F_Corner(m);
        lo := LOWER_BOUND(b, 1);
        hi := UPPER_BOUND(m, 2);
        END_FUNCTION_BLOCK
        """))
    b = lib.block("FB_T")("t")
    b.call(CycleContext())
    d = b.__dict__
    assert (d["s1"], d["s2"], d["cols"], d["lo"], d["hi"]) == (10, 60, 3, -1, 2)
    assert d["_v_M"] == [[0.0, 0.0, 0.0], [0.0, 0.0, 7.5]]


def test_index_outside_the_callers_bounds_names_the_line() -> None:
    lib = library(_FUNCTIONS + textwrap.dedent("""\
        FUNCTION_BLOCK FB_T
        VAR_INPUT i : DINT; END_VAR
        VAR_OUTPUT r : INT; END_VAR
        VAR a : ARRAY[2..5] OF INT := [1, 2, 3, 4]; END_VAR
        r := F_At(i, a);
        END_FUNCTION_BLOCK
        """))
    b = lib.block("FB_T")("t")
    b.__dict__["i"] = 5
    b.call(CycleContext())
    assert b.__dict__["r"] == 4
    b.__dict__["i"] = 1
    with pytest.raises(StRuntimeError, match=r"test.st:21: index out of bounds: index 1 "
                                             r"outside \[2..5\]"):
        b.call(CycleContext())


def test_misuse_is_a_compile_error() -> None:
    text = _FUNCTIONS + textwrap.dedent("""\
        FUNCTION_BLOCK FB_T
        VAR x : ARRAY[*] OF INT; r : REAL; n : DINT; s : ARRAY[1..3] OF REAL; END_VAR
        n := F_Pass(s);
        n := LOWER_BOUND(r, 1);
        n := LOWER_BOUND(s, 2);
        END_FUNCTION_BLOCK
        """)
    with pytest.raises(StCompileError) as info:
        library(text)
    assert [str(i) for i in info.value.issues] == [
        "test.st:24:5: ARRAY[*] is only allowed in the VAR_IN_OUT of a FUNCTION or METHOD "
        "(its bounds are the caller's array's)",
        "test.st:25:13: type mismatch in VAR_IN_OUT A: expected ARRAY[*] OF INT, found "
        "ARRAY[1..3] OF REAL",
        "test.st:26:18: LOWER_BOUND needs an array, found REAL",
        "test.st:27:21: LOWER_BOUND: the dimension must be a constant 1..1",
    ]
