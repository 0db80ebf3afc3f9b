"""Generic inputs ``ANY``, ``ANY_NUM``, ... with ``__SYSTEM.AnyType`` and
``__SYSTEM.TYPE_CLASS`` (issue 23 item 2), as Beckhoff documents them (TwinCAT 3 PLC,
"ANY and ANY_<type>")."""

from __future__ import annotations

import textwrap

import pytest

from function_blocks.st_runtime.st_block import StRuntimeError
from io_config.structured_text.errors import StCompileError
from runtime.function_block import CycleContext
from tests.st_helpers import library

_FUNCTIONS = """\
FUNCTION F_AnyCompare : BOOL
VAR_INPUT any1 : ANY; any2 : ANY; END_VAR
VAR icount: DINT; END_VAR
F_AnyCompare := FALSE;
IF any1.TypeClass <> any2.TypeClass THEN RETURN; END_IF
IF any1.diSize <> any2.diSize THEN RETURN; END_IF
FOR icount := 0 TO any1.diSize - 1 DO
    IF any1.pValue[icount] <> any2.pValue[icount] THEN RETURN; END_IF
END_FOR
F_AnyCompare := TRUE;
END_FUNCTION
FUNCTION F_Kind : DINT
VAR_INPUT v : ANY_NUM; END_VAR
F_Kind := v.TypeClass;
IF v.TypeClass = __SYSTEM.TYPE_CLASS.TYPE_INT THEN F_Kind := -1; END_IF
END_FUNCTION
FUNCTION F_Zero : BOOL
VAR_INPUT v : ANY; END_VAR
MEMSET(v.pValue, 0, v.diSize);
F_Zero := TRUE;
END_FUNCTION
FUNCTION F_Past : BYTE
VAR_INPUT v : ANY; END_VAR
F_Past := v.pValue[v.diSize];
END_FUNCTION
"""


def test_any_compare_type_class_and_writing_through_pvalue() -> None:
    """Beckhoff's F_AnyCompare: equal when TypeClass, diSize and every byte of pValue
    agree (INT 5 and DINT 5 differ in class; two STRING(10) 'ab' agree). TypeClass is
    TYPE_INT for an INT, TYPE_REAL (14) for a REAL, TYPE_DINT (8) for an untyped
    literal; pValue of a variable is its address (F_Zero clears the caller's array)."""
    lib = library(_FUNCTIONS + textwrap.dedent("""\
        FUNCTION_BLOCK FB_T
        VAR_OUTPUT b1, b2, b3, b4, z : BOOL; k1, k2, k3 : DINT; END_VAR
        VAR i1 : INT := 5; i2 : INT := 5; d : DINT := 5; r : REAL; s1, s2 : STRING(10) := 'ab';
            arr : ARRAY[0..2] OF INT := [1, 2, 3]; END_VAR
        b1 := F_AnyCompare(i1, i2);
        b2 := F_AnyCompare(i1, d);
        b3 := F_AnyCompare(s1, s2);
        b4 := F_AnyCompare(i1, INT#5);
        k1 := F_Kind(i1); k2 := F_Kind(r); k3 := F_Kind(7);
        z := F_Zero(arr);
        END_FUNCTION_BLOCK
        """))
    b = lib.block("FB_T")("t")
    b.call(CycleContext())
    d = b.__dict__
    assert [d[k] for k in ("b1", "b2", "b3", "b4", "z")] == [True, False, True, True, True]
    assert (d["k1"], d["k2"], d["k3"]) == (-1, 14, 8)
    assert d["_v_ARR"] == [0, 0, 0]


def test_reading_past_the_argument_is_a_block_error() -> None:
    lib = library(_FUNCTIONS + textwrap.dedent("""\
        FUNCTION_BLOCK FB_T
        VAR_OUTPUT c : BYTE; END_VAR
        VAR w : WORD := 16#1234; END_VAR
        c := F_Past(w);
        END_FUNCTION_BLOCK
        """))
    with pytest.raises(StRuntimeError, match=r"test.st:24: invalid pointer: 1 bytes at "
                                             r"offset 2 are outside the 2 bytes"):
        lib.block("FB_T")("t").call(CycleContext())


def test_misuse_is_a_compile_error() -> None:
    with pytest.raises(StCompileError) as info:
        library(_FUNCTIONS + textwrap.dedent("""\
            FUNCTION_BLOCK FB_T
            VAR x : ANY; s : STRING; n : DINT; t : TON; END_VAR
            n := F_Kind(s);
            n := F_Kind(t);
            END_FUNCTION_BLOCK
            """))
    assert [str(i) for i in info.value.issues] == [
        "test.st:27:5: ANY is only allowed as a VAR_INPUT of a FUNCTION or METHOD",
        "test.st:28:13: type mismatch in argument V: ANY_NUM does not take STRING(80)",
        "test.st:29:13: expected a value, found the FB instance 't'",
    ]
