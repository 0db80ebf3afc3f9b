"""``UNION`` (issue 23 item 2), as Beckhoff documents it (TwinCAT 3 PLC, "UNION"): its
components share one memory, at offset 0; its size is its largest component's."""

from __future__ import annotations

import struct
import textwrap

import pytest

from io_config.structured_text.errors import StCompileError
from runtime.function_block import CycleContext
from tests.st_helpers import library


def test_components_overlay_one_byte_image() -> None:
    """Writing one component changes the others: an LREAL's bits read as an LINT, a
    REAL's as a DWORD and its bytes (little-endian); assignment copies the whole union;
    SIZEOF is the largest component's."""
    lib = library(textwrap.dedent("""\
        TYPE U_Name : UNION a : LREAL; b : LINT; END_UNION END_TYPE
        TYPE U_Data : UNION r : REAL; d : DWORD; bytes4 : ARRAY[0..3] OF BYTE; w : WORD;
        END_UNION END_TYPE
        TYPE ST_Frame : STRUCT id : BYTE; data : U_Data; END_STRUCT END_TYPE
        FUNCTION_BLOCK FB_T
        VAR_OUTPUT bits : LINT; d : DWORD; b3 : BYTE; w : WORD; r2 : REAL;
            n1, n2, n3 : UDINT; eq : BOOL; END_VAR
        VAR un : U_Name; u, u2 : U_Data; f : ST_Frame; raw : ARRAY[0..7] OF BYTE; END_VAR
        un.a := 1.0;
        bits := un.b;
        u.r := 1.0;
        d := u.d;
        b3 := u.bytes4[3];
        u.bytes4[0] := 16#FF;
        w := u.w;
        u2 := u;
        eq := u2.d = u.d;
        u2.d := 16#40490FDB;
        r2 := u2.r;
        f.id := 7; f.data.d := 16#11223344;
        MEMCPY(ADR(raw), ADR(f), SIZEOF(f));
        n1 := SIZEOF(un); n2 := SIZEOF(u); n3 := SIZEOF(f);
        END_FUNCTION_BLOCK
        """))
    b = lib.block("FB_T")("t")
    b.call(CycleContext())
    d = b.__dict__
    assert d["bits"] == struct.unpack("<q", struct.pack("<d", 1.0))[0]
    assert (d["d"], d["b3"], d["w"], d["eq"]) == (0x3F800000, 0x3F, 0x00FF, True)
    assert d["r2"] == struct.unpack("<f", struct.pack("<I", 0x40490FDB))[0]
    assert (d["n1"], d["n2"], d["n3"]) == (8, 4, 8)
    assert d["_v_RAW"] == [7, 0, 0, 0, 0x44, 0x33, 0x22, 0x11]


def test_misuse_is_a_compile_error() -> None:
    with pytest.raises(StCompileError) as info:
        library(textwrap.dedent("""\
            TYPE U_Bad : UNION t : TON; x : INT; END_UNION END_TYPE
            TYPE U_Ok : UNION x : INT; y : WORD; END_UNION END_TYPE
            FUNCTION_BLOCK FB_T
            VAR u : U_Ok := (x := 1); n : INT; END_VAR
            n := u.z;
            END_FUNCTION_BLOCK
            """))
    assert [str(i) for i in info.value.issues] == [
        "test.st:1:24: unknown type 'TON'",  # types are known before blocks
        "test.st:4:5: an initial value of the UNION U_Ok is not supported: assign a member "
        "in the body",
        "test.st:5:7: U_Ok has no field 'z'",
    ]
