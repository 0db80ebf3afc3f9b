"""ST library surveys: TwinCAT files read as ST, a partial compile that leaves out the
POUs with errors and their users, and (opt-in, ``OSCAT_BASIC_DIR`` set to a copy of
OSCAT BASIC for TwinCAT 3) the share of OSCAT BASIC that compiles and the behaviour of
some of its blocks against their documentation."""

from __future__ import annotations

import math
import os
import struct
from pathlib import Path

import pytest

from io_config.structured_text.errors import StDiagnostics
from io_config.structured_text.source import read_source
from io_config.structured_text.st_library import compile_sources
from io_config.structured_text.twincat_files import twincat_to_st
from runtime.function_block import CycleContext
from tools.commands.st_survey import survey

TCPOU = """\
<?xml version="1.0" encoding="utf-8"?>
<TcPlcObject Version="1.1.0.1" ProductVersion="3.1.4024.9">
  <POU Name="{name}" Id="{{00000000-0000-0000-0000-000000000000}}" SpecialFunc="None">
    <Declaration><![CDATA[{decl}]]></Declaration>
    <Implementation>
      <ST><![CDATA[{body}]]></ST>
    </Implementation>
  </POU>
</TcPlcObject>
"""


def _tcpou(folder: Path, name: str, decl: str, body: str) -> Path:
    p = folder / f"{name}.TcPOU"
    p.write_text(TCPOU.format(name=name, decl=decl, body=body), encoding="utf-8")
    return p


def test_twincat_pou_becomes_st_with_its_end_keyword(tmp_path: Path) -> None:
    p = _tcpou(tmp_path, "FB_Add", "FUNCTION_BLOCK FB_Add\nVAR_INPUT a : INT; END_VAR\n"
               "VAR_OUTPUT q : INT; END_VAR", "q := a + 1;")
    text = twincat_to_st(p)
    assert text.rstrip().endswith("END_FUNCTION_BLOCK")
    diag = StDiagnostics()
    lib = compile_sources([read_source(p, diag, text=text)], diag)
    b = lib.block("FB_Add")("x")
    b.__dict__["a"] = 2
    b.call(CycleContext())
    assert b.__dict__["q"] == 3


def test_survey_counts_failures_by_cause_and_leaves_out_users(tmp_path: Path) -> None:
    _tcpou(tmp_path, "F_Ok", "FUNCTION F_Ok : INT\nVAR_INPUT a : INT; END_VAR", "F_Ok := a;")
    _tcpou(tmp_path, "F_Ptr", "FUNCTION F_Ptr : INT\nVAR_INPUT p : POINTER TO PVOID; END_VAR",
           "F_Ptr := 1;")
    _tcpou(tmp_path, "F_User", "FUNCTION F_User : INT\nVAR_INPUT a : INT; END_VAR",
           "F_User := F_Ptr(0) + F_Ok(a);")
    _tcpou(tmp_path, "FB_Bad", "FUNCTION_BLOCK FB_Bad\nVAR_OUTPUT q : BOOL; END_VAR",
           "q := nothing;")
    result = survey(tmp_path)
    assert result["pous"] == 4 and result["compiled"] == 1
    assert result["failed_by_cause"] == {"pointers or references": 1,
                                         "uses a POU that failed": 1, "other": 1}
    assert result["share"] == 0.25


OSCAT = os.environ.get("OSCAT_BASIC_DIR", "")
needs_oscat = pytest.mark.skipif(not OSCAT or not Path(OSCAT).is_dir(),
                                 reason="set OSCAT_BASIC_DIR to OSCAT BASIC for TwinCAT 3")


@needs_oscat
def test_oscat_basic_share_and_documented_behaviour() -> None:
    result = survey(OSCAT)
    # Measured on OSCAT BASIC 3.33 for TwinCAT 3: 546 of 548 POUs; the other two
    # (_BUFFER_CLEAR, _BUFFER_INIT) take a pointer as an integer address (PVOID, a
    # Tc2_System type, and its alignment bits), which a typed handle does not have.
    assert result["share"] >= 0.99
    assert result["share_without_pointers"] == 1.0
    assert set(result["failed_by_cause"]) <= {"pointers or references"}


def _f32(x: float) -> float:
    return float(struct.unpack("f", struct.pack("f", x))[0])


@needs_oscat
def test_oscat_hysteresis_filter_pi_and_ramp_against_their_documentation() -> None:
    from io_config.structured_text.twincat_files import twincat_to_st as to_st

    root = Path(OSCAT)
    names = ("HYST_1", "FT_PT1", "T_PLC_US", "T_PLC_MS", "FT_PI", "FT_INT", "INTEGRATE",
             "FT_RMP")
    files = [next(root.rglob(f"{n}.TcPOU")) for n in names]
    diag = StDiagnostics()
    sources = [read_source(f, diag, text=to_st(f)) for f in files]
    lib = compile_sources(sources, diag)
    # HYST_1: Q rises above HIGH, falls below LOW; WIN between them.
    h = lib.block("HYST_1")("h")
    h.__dict__.update(high=2.0, low=1.0)
    seen = []
    for x in (0.0, 1.5, 2.5, 1.5, 0.5, 1.5):
        h.__dict__["In"] = x
        h.call(CycleContext())
        seen.append((h.__dict__["Q"], h.__dict__["win"]))
    assert seen == [(False, False), (False, True), (True, False), (True, True),
                    (False, False), (False, True)]
    # FT_PT1: first-order lag out += (K*in - out) * dt / T, in REAL, on the task clock.
    p = lib.block("FT_PT1")("p")
    p.__dict__.update(T=0.1, K=1.0)
    ref = 0.0
    for k in range(60):
        x = 1.0 if k else 0.0
        p.__dict__["in"] = x
        p.call(CycleContext(now_s=k * 0.01, dt_s=0.01, cycle=k))
        ref = _f32(x) if k == 0 else _f32(ref + (x - ref) * 0.1)
        assert p.__dict__["out"] == pytest.approx(ref, rel=1e-6)
    assert p.__dict__["out"] == pytest.approx(1 - math.exp(-0.59 / 0.1), abs=5e-3)

    # FT_PI: Y = KP * IN + KI * (trapezoidal integral of IN), in REAL, ms resolution.
    pi = lib.block("FT_PI")("pi")
    pi.__dict__.update(IN=0.5, KP=2.0, KI=4.0)
    integ = 0.0
    for k in range(100):
        pi.call(CycleContext(now_s=k * 0.01, dt_s=0.01, cycle=k))
        if k:
            integ = _f32(_f32(_f32(_f32(_f32(0.5 + 0.5) * _f32(0.5e-3)) * 10.0) * 4.0) + integ)
        assert pi.__dict__["Y"] == _f32(_f32(2.0 * 0.5) + integ)
    assert pi.__dict__["Y"] == pytest.approx(1.0 + 4.0 * 0.5 * 0.99, rel=1e-6)
    # FT_RMP: follows IN with a ramp of KF units/s down (KR up); BUSY while ramping.
    r = lib.block("FT_RMP")("r")
    r.__dict__.update(KR=5.0, KF=2.0)
    for k in range(400):
        r.__dict__["in"] = 10.0 if k < 300 else 0.0
        r.call(CycleContext(now_s=k * 0.01, dt_s=0.01, cycle=k))
        if k >= 300:
            assert r.__dict__["out"] == pytest.approx(10.0 - 2.0 * (k - 299) * 0.01, abs=1e-4)
            assert r.__dict__["busy"] is True

def test_load_library_reads_twincat_files_beside_st(tmp_path: Path) -> None:
    from io_config.structured_text.st_library import load_library

    pou = _tcpou(tmp_path, "F_Twice", "FUNCTION F_Twice : INT\nVAR_INPUT a : INT; END_VAR",
                 "F_Twice := a * 2;")
    st = tmp_path / "user.st"
    st.write_text("FUNCTION_BLOCK FB_U\nVAR_OUTPUT q : INT; END_VAR\nq := F_Twice(21);\n"
                  "END_FUNCTION_BLOCK\n")
    b = load_library([st, pou]).block("FB_U")("u")
    b.call(CycleContext())
    assert b.__dict__["q"] == 42


@needs_oscat
def test_oscat_pointer_users_against_their_documentation() -> None:
    """OSCAT BASIC 3.33's manual: CODE(STR, POS) is the code of the character at POS,
    MIRROR reverses a string, CHR_TO_STRING(C) is the one-character string, FILL(C, L)
    L characters C; ARRAY_AVG/MAX/SUM take ADR and SIZEOF of an ARRAY OF REAL,
    _ARRAY_SORT sorts it in place, ascending."""
    from function_blocks.st_runtime.pointers import VALUE, address
    from io_config.structured_text.twincat_files import twincat_to_st as to_st

    root = Path(OSCAT)
    names = ("CODE", "MIRROR", "CHR_TO_STRING", "FILL", "ARRAY_AVG", "ARRAY_MAX",
             "ARRAY_SUM", "_ARRAY_SORT")
    files = [next(root.rglob(f"{n}.TcPOU")) for n in names]
    diag = StDiagnostics()
    sources = [read_source(f, diag, text=to_st(f)) for f in files]
    fn = compile_sources(sources, diag).functions
    ctx = CycleContext()
    assert fn["CODE"](ctx, "abc", 2) == 98
    assert fn["MIRROR"](ctx, "Hello") == "olleH"
    assert fn["CHR_TO_STRING"](ctx, 65) == "A"
    assert fn["FILL"](ctx, 120, 3) == "xxx"
    values = [1.0, 5.0, -2.0, 3.0]
    p = address(values, None, VALUE, ("A", ("F", 4), 4))  # ADR(values) of ST
    assert (fn["ARRAY_AVG"](ctx, p, 16), fn["ARRAY_MAX"](ctx, p, 16),
            fn["ARRAY_SUM"](ctx, p, 16)) == (1.75, 5.0, 6.0)
    assert fn["_ARRAY_SORT"](ctx, p, 16) is True and values == [-2.0, 1.0, 3.0, 5.0]
