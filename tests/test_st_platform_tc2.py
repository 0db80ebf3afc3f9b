"""The ST platform library (io_config/platform/tc2): each Tc2_System, Tc2_Standard and
Tc2_Utilities item on its own, with the values of Beckhoff's documentation (the page
in each docstring), and how the platform joins a compilation."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from function_blocks.st_runtime import platform_log
from io_config.structured_text.errors import StCompileError
from io_config.structured_text.st_library import compile_text
from runtime.function_block import CycleContext


def _fn(decls: str, expr: str, ctx: CycleContext | None = None) -> Any:
    """The value of ``expr`` (of type ``decls``) computed by one call of a block."""
    lib = compile_text(f"FUNCTION_BLOCK FB_T\nVAR_OUTPUT r : {decls}; END_VAR\n"
                       f"r := {expr};\nEND_FUNCTION_BLOCK\n")
    b = lib.block("FB_T")("t")
    b.call(ctx or CycleContext())
    return b.__dict__["r"]


@pytest.fixture
def log() -> Iterator[list[tuple[int, str]]]:
    lines: list[tuple[int, str]] = []
    with platform_log.sink_installed(lambda t, s: lines.append((t, s))):
        yield lines


# -- Tc2_Standard formal names ------------------------------------------------------

def test_string_functions_take_twincats_formal_names() -> None:
    """Infosys, Tc2_Standard: CONCAT(STR1, STR2), LEN(STR), LEFT/RIGHT(STR, SIZE),
    MID(STR, LEN, POS), FIND(STR1, STR2), INSERT(STR1, STR2, POS), DELETE(STR, LEN, POS),
    REPLACE(STR1, STR2, L, P) ('SUXYSI', 'K', 2, 2 gives 'SKYSI': tcplclib_tc2_standard/
    74421771.html)."""
    s = "STRING"
    assert _fn(s, "CONCAT(STR1 := 'ab', STR2 := 'cd')") == "abcd"
    assert _fn("INT", "LEN(STR := 'SUSI')") == 4
    assert _fn(s, "LEFT(STR := 'SUSI', SIZE := 3)") == "SUS"
    assert _fn(s, "RIGHT(STR := 'SUSI', SIZE := 3)") == "USI"
    assert _fn(s, "MID(STR := 'SUSI', LEN := 2, POS := 2)") == "US"
    assert _fn("INT", "FIND(STR1 := 'abcdef', STR2 := 'de')") == 4
    assert _fn(s, "INSERT(STR1 := 'SUSI', STR2 := 'XY', POS := 2)") == "SUXYSI"
    assert _fn(s, "DELETE(STR := 'SUXYSI', LEN := 2, POS := 3)") == "SUSI"
    assert _fn(s, "REPLACE(STR1 := 'SUXYSI', STR2 := 'K', L := 2, P := 2)") == "SKYSI"
    # The IEC names stay.
    assert _fn(s, "LEFT(IN := 'SUSI', L := 2)") == "SU"
    with pytest.raises(StCompileError, match="LEFT has no input"):
        _fn(s, "LEFT(STR := 'SUSI', L := 2)")


# -- Tc2_System ---------------------------------------------------------------------

def test_adslogstr_puts_the_argument_at_percent_s_into_the_run_log(
        log: list[tuple[int, str]]) -> None:
    """Infosys, Tc2_System, ADSLOGSTR (tcplclib_tc2_system/31033611.html): the format
    string's %s is replaced by strArg; returns 0; the message is at most 253 bytes."""
    assert _fn("DINT", "ADSLOGSTR(msgCtrlMask := ADSLOG_MSGTYPE_HINT OR ADSLOG_MSGTYPE_LOG,"
               " msgFmtStr := 'SFC error in step %s', strArg := 'Step3')") == 0
    assert log == [(0x11, "SFC error in step Step3")]
    _fn("DINT", "ADSLOGSTR(ADSLOG_MSGTYPE_ERROR, CONCAT('%s', LEFT("
        "'0123456789012345678901234567890123456789012345678901234567890123456789', 60)),"
        " 'x')")
    _fn("DINT", "ADSLOGSTR(ADSLOG_MSGTYPE_WARN, '%s', 'no placeholder twice %s')")
    assert log[1] == (4, "x" + "0123456789" * 6)
    assert log[2] == (2, "no placeholder twice %s")


def test_adslogstr_message_is_cut_to_253_characters(log: list[tuple[int, str]]) -> None:
    """Infosys, Tc2_System, ADSLOGSTR: "The length of the message is limited to 253
    bytes"."""
    lib = compile_text("FUNCTION_BLOCK FB_T\nVAR s : T_MaxString; i : INT; END_VAR\n"
                       "FOR i := 1 TO 255 DO s := CONCAT(s, 'a'); END_FOR\n"
                       "ADSLOGSTR(ADSLOG_MSGTYPE_ERROR, s, '');\nEND_FUNCTION_BLOCK\n")
    lib.block("FB_T")("t").call(CycleContext())
    assert log == [(4, "a" * 253)]


def test_adslogdint_puts_the_number_at_percent_d(log: list[tuple[int, str]]) -> None:
    """Infosys, Tc2_System, ADSLOGDINT (tcplclib_tc2_system/31030539.html): the format
    string's %d is replaced by dintArg; returns 0."""
    assert _fn("DINT", "ADSLOGDINT(msgCtrlMask := ADSLOG_MSGTYPE_WARN, "
               "msgFmtStr := 'Error %d in step', dintArg := -42)") == 0
    assert log == [(2, "Error -42 in step")]


def test_adslog_msgtype_constants() -> None:
    """Infosys, Tc2_System, ADSLOGDINT: the control mask bits HINT, WARN, ERROR, LOG,
    MSGBOX, RESOURCE, STRING (16#01, 16#02, 16#04, 16#10, 16#20, 16#40, 16#80)."""
    assert _fn("DWORD", "ADSLOG_MSGTYPE_HINT OR ADSLOG_MSGTYPE_WARN OR ADSLOG_MSGTYPE_ERROR"
               " OR ADSLOG_MSGTYPE_LOG OR ADSLOG_MSGTYPE_MSGBOX OR ADSLOG_MSGTYPE_RESOURCE"
               " OR ADSLOG_MSGTYPE_STRING") == 0xF7
    assert _fn("DWORD", "ADSLOG_MSGTYPE_ERROR") == platform_log.ADSLOG_MSGTYPE_ERROR


def test_getcpucounter_gives_100ns_ticks_of_the_task_clock_in_two_halves() -> None:
    """Infosys, Tc2_System, GETCPUCOUNTER (tcplclib_tc2_system/30963979.html): a 64-bit
    count of 100 ns units as cpuCntLoDW and cpuCntHiDW (UDINT)."""
    lib = compile_text("FUNCTION_BLOCK FB_T\nVAR_OUTPUT lo, hi : UDINT; END_VAR\n"
                       "VAR c : GETCPUCOUNTER; END_VAR\nc();\nlo := c.cpuCntLoDW;\n"
                       "hi := c.cpuCntHiDW;\nEND_FUNCTION_BLOCK\n")
    b = lib.block("FB_T")("t")
    b.call(CycleContext(now_s=1000.0))
    ticks = b.__dict__["hi"] * 2**32 + b.__dict__["lo"]
    assert ticks == 1000 * 10_000_000 and b.__dict__["hi"] == 2
    b.call(CycleContext(now_s=1000.0123456))
    assert b.__dict__["hi"] * 2**32 + b.__dict__["lo"] - ticks == 123456


def test_getcurtaskindex_and_the_task_info_of_the_calling_task() -> None:
    """Infosys, Tc2_System, GETCURTASKINDEX (tcplclib_tc2_system/30957963.html): index
    of the calling task; TC3 PLC, PlcTaskSystemInfo (tc3_plc_intro/714821259.html):
    _TaskInfo[index].CycleTime in 100 ns, CycleCount, FirstCycle."""
    lib = compile_text(
        "FUNCTION_BLOCK FB_T\nVAR_OUTPUT i : BYTE; ct, cc : UDINT; first : BOOL; x : DINT;"
        " END_VAR\nVAR t : GETCURTASKINDEX; END_VAR\nt();\ni := t.index;\n"
        "ct := TwinCAT_SystemInfoVarList._TaskInfo[t.index].CycleTime;\n"
        "cc := TwinCAT_SystemInfoVarList._TaskInfo[t.index].CycleCount;\n"
        "first := TwinCAT_SystemInfoVarList._TaskInfo[t.index].FirstCycle;\n"
        "x := GETCURTASKINDEXEX();\nEND_FUNCTION_BLOCK\n")
    b = lib.block("FB_T")("t")
    seen = []
    for k in range(3):
        b.call(CycleContext(now_s=k * 0.002, dt_s=0.002, cycle=k))
        seen.append(tuple(b.__dict__[n] for n in ("i", "ct", "cc", "first", "x")))
    assert seen == [(1, 20_000, 0, True, 1), (1, 20_000, 1, False, 1),
                    (1, 20_000, 2, False, 1)]


def _filled_lengths(prefix: str, appends: int) -> tuple[int, int]:
    """The lengths a T_MaxString and a T_AmsNetId keep after ``appends`` characters
    each, compiled after ``prefix``."""
    lib = compile_text(prefix + "FUNCTION_BLOCK FB_T\nVAR_OUTPUT s : T_MaxString; "
                       "n : T_AmsNetId; END_VAR\nVAR i : INT; END_VAR\n"
                       f"FOR i := 1 TO {appends} DO s := CONCAT(s, 'a'); "
                       "n := CONCAT(n, 'b'); END_FOR\nEND_FUNCTION_BLOCK\n")
    b = lib.block("FB_T")("t")
    b.call(CycleContext())
    return len(b.__dict__["s"]), len(b.__dict__["n"])


def test_system_types() -> None:
    """Infosys, Tc2_System: T_MaxString is STRING(255), T_AmsNetId STRING(23)."""
    assert _filled_lengths("", 300) == (255, 23)


# -- Tc2_Utilities ------------------------------------------------------------------

def test_f_ltrim_and_f_rtrim() -> None:
    """Infosys, Tc2_Utilities, F_LTrim (tcplclib_tc2_utilities/35126795.html):
    ' <trim ' gives '<trim ', ' <trim' '<trim', '' ''; F_RTrim the same on the right."""
    assert _fn("T_MaxString", "F_LTrim(' <trim ')") == "<trim "
    assert _fn("T_MaxString", "F_LTrim(in := ' <trim')") == "<trim"
    assert _fn("T_MaxString", "F_LTrim('<trim')") == "<trim"
    assert _fn("T_MaxString", "F_LTrim('')") == ""
    assert _fn("T_MaxString", "F_RTrim(' trim> ')") == " trim>"
    assert _fn("T_MaxString", "F_RTrim('   ')") == ""
    assert _fn("T_MaxString", "F_LTrim(F_RTrim('  a b  '))") == "a b"


def test_f_tolcase_and_f_toucase_in_code_page_1252() -> None:
    """Infosys, Tc2_Utilities, F_ToLCase (tcplclib_tc2_utilities/35131403.html):
    'TO LOWER CASE 1234567890 ÄÖÜß' gives 'to lower case 1234567890 äöüß'."""
    assert _fn("T_MaxString", "F_ToLCase('TO LOWER CASE 1234567890 ÄÖÜß')") == \
        "to lower case 1234567890 äöüß"
    assert _fn("T_MaxString", "F_ToUCase(in := 'to upper case 1234567890 äöüß')") == \
        "TO UPPER CASE 1234567890 ÄÖÜß"


_RING = """FUNCTION_BLOCK FB_T
VAR_OUTPUT ok : ARRAY[1..8] OF BOOL; n, size, got : UDINT; END_VAR
VAR rb : FB_MemRingBuffer; buf : ARRAY[0..29] OF BYTE; s : STRING(20);
    res : ARRAY[1..4] OF STRING(20); END_VAR
s := 'one';
rb.A_AddTail(pWrite := ADR(s), cbWrite := LEN(s) + 1, pBuffer := ADR(buf),
             cbBuffer := SIZEOF(buf));
ok[1] := rb.bOk;
s := 'two2';
rb.A_AddTail(pWrite := ADR(s), cbWrite := LEN(s) + 1, pBuffer := ADR(buf),
             cbBuffer := SIZEOF(buf));
ok[2] := rb.bOk;
s := 'three3333';
rb.A_AddTail(pWrite := ADR(s), cbWrite := LEN(s) + 1, pBuffer := ADR(buf),
             cbBuffer := SIZEOF(buf));
ok[3] := rb.bOk;
n := rb.nCount;
size := rb.cbSize;
rb.A_RemoveHead(pRead := ADR(res[1]), cbRead := SIZEOF(res[1]), pBuffer := ADR(buf),
                cbBuffer := SIZEOF(buf));
got := rb.cbReturn;
s := 'four44444';
rb.A_AddTail(pWrite := ADR(s), cbWrite := LEN(s) + 1, pBuffer := ADR(buf),
             cbBuffer := SIZEOF(buf));
ok[4] := rb.bOk;
rb.A_GetHead(pRead := ADR(res[2]), cbRead := SIZEOF(res[2]), pBuffer := ADR(buf),
             cbBuffer := SIZEOF(buf));
rb.A_RemoveHead();
rb.A_RemoveHead(pRead := ADR(res[3]), cbRead := SIZEOF(res[3]), pBuffer := ADR(buf),
                cbBuffer := SIZEOF(buf));
ok[5] := rb.bOk;
rb.A_RemoveHead(pRead := ADR(res[4]), cbRead := SIZEOF(res[4]), pBuffer := ADR(buf),
                cbBuffer := SIZEOF(buf));
ok[6] := rb.bOk;
rb.A_AddTail(pWrite := ADR(s), cbWrite := LEN(s) + 1, pBuffer := ADR(buf),
             cbBuffer := SIZEOF(buf));
rb.A_Reset();
ok[7] := rb.bOk AND rb.nCount = 0 AND rb.cbSize = 0;
END_FUNCTION_BLOCK
"""


def test_fb_memringbuffer_is_a_fifo_of_records_in_the_callers_buffer() -> None:
    """Infosys, Tc2_Utilities, FB_MemRingBuffer (tcplclib_tc2_utilities/35010187.html):
    A_AddTail writes a record of cbWrite bytes (bOk FALSE when it does not fit),
    A_GetHead reads the oldest without removing it, A_RemoveHead reads and removes it
    (cbReturn its size; bOk FALSE when empty), A_Reset empties; nCount records, cbSize
    bytes in use. A record here takes its bytes and 4 for its length; the fourth record
    wraps around the end of the 30-byte buffer."""
    b = compile_text(_RING).block("FB_T")("t")
    b.call(CycleContext())
    assert [bool(x) for x in b.__dict__["ok"][:7]] == [True, True, False, True, True, False,
                                                        True]
    assert (b.__dict__["n"], b.__dict__["size"], b.__dict__["got"]) == (2, 17, 4)
    assert b.__dict__["_v_RES"] == ["one", "two2", "four44444", ""]


def test_hexstr_functions() -> None:
    """Infosys, Tc2_Utilities, DWORD_TO_HEXSTR (tcplclib_tc2_utilities/35088395.html):
    43981 at precision 1 gives 'ABCD', with bLoCase 'abcd'; 15 at 4 '000F'; 0 at 0 ''.
    BYTE_, WORD_ and LWORD_TO_HEXSTR (934060555.html, 934165003.html) alike."""
    t = "T_MaxString"
    assert _fn(t, "DWORD_TO_HEXSTR(43981, 1, FALSE)") == "ABCD"
    assert _fn(t, "DWORD_TO_HEXSTR(in := 43981, iPrecision := 1, bLoCase := TRUE)") == "abcd"
    assert _fn(t, "DWORD_TO_HEXSTR(15, 4, FALSE)") == "000F"
    assert _fn(t, "DWORD_TO_HEXSTR(0, 0, FALSE)") == ""
    assert _fn(t, "BYTE_TO_HEXSTR(in := 16#A, iPrecision := 2)") == "0A"
    assert _fn(t, "WORD_TO_HEXSTR(16#BEEF, 2, TRUE)") == "beef"
    assert _fn(t, "LWORD_TO_HEXSTR(16#123456789ABCDEF0, 0, FALSE)") == "123456789ABCDEF0"


def test_wlen() -> None:
    """Infosys, Tc2_Standard, WLEN (tcplclib_tc2_standard/2260773387.html):
    WLEN("SUSI") is 4; its input is STR."""
    assert _fn("INT", 'WLEN("SUSI")') == 4
    assert _fn("INT", 'WLEN(STR := "SUSI")') == 4


# -- Tc2_System file blocks -----------------------------------------------------------

_FILE_FB = """FUNCTION_BLOCK FB_T
VAR_INPUT go : BOOL; path : T_MaxString; mode : DWORD; text : T_MaxString; END_VAR
VAR_OUTPUT err : ARRAY[1..4] OF BOOL; id : ARRAY[1..4] OF UDINT; h : UINT; cb : UDINT;
END_VAR
VAR o : FB_FileOpen; w : FB_FileWrite; p : FB_FilePuts; c : FB_FileClose; END_VAR
o(sPathName := path, nMode := mode, bExecute := go);
err[1] := o.bError; id[1] := o.nErrId; h := o.hFile;
w(hFile := h, pWriteBuff := ADR(text), cbWriteLen := LEN(text), bExecute := go);
err[2] := w.bError; id[2] := w.nErrId; cb := w.cbWrite;
p(hFile := h, sLine := '$N', bExecute := go);
err[3] := p.bError; id[3] := p.nErrId;
c(hFile := h, bExecute := go);
err[4] := c.bError; id[4] := c.nErrId;
END_FUNCTION_BLOCK
"""


def _file_run(path: str, mode: str, text: str, cycles: int = 1) -> Any:
    lib = compile_text(_FILE_FB)
    b = lib.block("FB_T")("t")
    b.path, b.text = path, text  # type: ignore[attr-defined]
    b.mode = _fn("DWORD", mode)  # type: ignore[attr-defined]
    for k in range(cycles):
        b.go = True  # type: ignore[attr-defined]
        b.call(CycleContext(cycle=2 * k))
        b.go = False  # type: ignore[attr-defined]
        b.call(CycleContext(cycle=2 * k + 1))
    return b


def test_file_open_write_puts_close_on_a_rising_edge(files: Path) -> None:
    """Infosys, Tc2_System, FB_FileOpen (tcplclib_tc2_system/30977547.html): a rising
    edge of bExecute opens sPathName in nMode (FOPEN_MODEWRITE "w" overwrites,
    FOPEN_MODEAPPEND "a" appends); FB_FileWrite writes cbWriteLen bytes at pWriteBuff
    and gives cbWrite; FB_FilePuts writes a string; FB_FileClose closes hFile."""
    b = _file_run("logs/report.txt", "FOPEN_MODEWRITE OR FOPEN_MODETEXT", "first", 2)
    assert list(b.__dict__["err"]) == [False] * 4 and list(b.__dict__["id"]) == [0] * 4
    assert b.__dict__["h"] >= 1 and b.__dict__["cb"] == 5
    assert (files / "logs" / "report.txt").read_bytes() == b"first\n"  # overwritten
    _file_run("logs/report.txt", "FOPEN_MODEAPPEND", "second")
    assert (files / "logs" / "report.txt").read_bytes() == b"first\nsecond\n"


@pytest.mark.parametrize("path", ["../outside.txt", "/etc/passwd", "C:\\TwinCAT\\x.txt",
                                  "a/../../outside.txt"])
def test_file_open_outside_the_allowed_folder_is_refused(files: Path, path: str) -> None:
    """A path outside the allowed folder: bError with nErrId 1796 (ADS "reading/writing
    not permitted", Infosys ADS Return Codes), no file, no exception; the later blocks
    report the unknown handle (1795, 0x703, as Tc2_System's FB_EOF page lists it)."""
    b = _file_run(path, "FOPEN_MODEWRITE", "x")
    assert list(b.__dict__["err"]) == [True] * 4
    assert list(b.__dict__["id"]) == [1796, 1795, 1795, 1795] and b.__dict__["h"] == 0
    assert not (files.parent / "outside.txt").exists()


def test_file_open_for_reading_a_missing_file_reports_not_found(files: Path) -> None:
    """FOPEN_MODEREAD: "An error is returned if the file cannot be found" (FB_FileOpen);
    ADS 1804 "not found (files, ...)"."""
    b = _file_run("missing.txt", "FOPEN_MODEREAD", "")
    assert b.__dict__["id"][0] == 1804 and bool(b.__dict__["err"][0])


def test_file_read_up_to_cbreadlen_and_eof(files: Path) -> None:
    """Infosys, Tc2_System, FB_FileRead (tcplclib_tc2_system/30980619.html): reads up to
    cbReadLen bytes to pReadBuff of a file opened with FOPEN_MODEREAD; cbRead the bytes
    read, bEOF at the end of the file."""
    files.mkdir(parents=True, exist_ok=True)
    (files / "in.txt").write_bytes(b"abcdefgh")
    lib = compile_text(
        "FUNCTION_BLOCK FB_T\nVAR_OUTPUT n1, n2 : UDINT; eof1, eof2, e : BOOL;"
        " s1, s2 : STRING(10); END_VAR\n"
        "VAR o : FB_FileOpen; r1, r2 : FB_FileRead; END_VAR\n"
        "o(sPathName := 'in.txt', nMode := FOPEN_MODEREAD OR FOPEN_MODEBINARY,"
        " bExecute := TRUE);\n"
        "r1(hFile := o.hFile, pReadBuff := ADR(s1), cbReadLen := 5, bExecute := TRUE);\n"
        "r2(hFile := o.hFile, pReadBuff := ADR(s2), cbReadLen := 5, bExecute := TRUE);\n"
        "n1 := r1.cbRead; eof1 := r1.bEOF; n2 := r2.cbRead; eof2 := r2.bEOF;"
        " e := o.bError OR r1.bError OR r2.bError;\nEND_FUNCTION_BLOCK\n")
    b = lib.block("FB_T")("t")
    b.call(CycleContext())
    d = b.__dict__
    assert (d["e"], d["n1"], d["eof1"], d["n2"], d["eof2"]) == (False, 5, False, 3, True)
    assert (d["s1"], d["s2"]) == ("abcde", "fgh")


def test_file_delete(files: Path) -> None:
    """Infosys, Tc2_System, FB_FileDelete: deletes sPathName; a missing file is 1804."""
    (files / "d.txt").parent.mkdir(parents=True, exist_ok=True)
    (files / "d.txt").write_text("x")
    lib = compile_text("FUNCTION_BLOCK FB_T\nVAR_OUTPUT e : BOOL; n : UDINT; END_VAR\n"
                       "VAR d : FB_FileDelete; END_VAR\n"
                       "d(sPathName := 'd.txt', bExecute := TRUE);\ne := d.bError;\n"
                       "n := d.nErrId;\nEND_FUNCTION_BLOCK\n")
    b = lib.block("FB_T")("t")
    b.call(CycleContext())
    assert (b.__dict__["e"], b.__dict__["n"]) == (False, 0) and not (files / "d.txt").exists()
    b2 = lib.block("FB_T")("t2")
    b2.call(CycleContext())
    assert (b2.__dict__["e"], b2.__dict__["n"]) == (True, 1804)


# -- how the platform joins a compilation ---------------------------------------------

def test_platform_files_join_only_when_named() -> None:
    lib = compile_text("FUNCTION_BLOCK FB_T\nVAR_OUTPUT r : INT; END_VAR\nr := 1;\n"
                       "END_FUNCTION_BLOCK\n")
    assert set(lib.blocks) == {"FB_T"} and not lib.functions
    lib = compile_text("FUNCTION_BLOCK FB_T\nVAR_OUTPUT r : T_MaxString; END_VAR\n"
                       "r := F_LTrim(' a');\nEND_FUNCTION_BLOCK\n")
    assert "GETCPUCOUNTER" not in lib.blocks and "F_LTRIM" in lib.functions


def test_a_projects_own_definition_replaces_the_platforms() -> None:
    lib = compile_text("FUNCTION F_LTrim : STRING\nVAR_INPUT in : STRING; END_VAR\n"
                       "F_LTrim := 'mine';\nEND_FUNCTION\n"
                       "FUNCTION_BLOCK FB_T\nVAR_OUTPUT r : STRING; END_VAR\n"
                       "r := F_LTrim(' a');\nEND_FUNCTION_BLOCK\n")
    b = lib.block("FB_T")("t")
    b.call(CycleContext())
    assert b.__dict__["r"] == "mine"


def test_a_projects_own_type_replaces_only_the_file_that_declares_it() -> None:
    """An OSCAT-like shim that declares T_MaxString itself keeps T_AmsNetId of the
    platform (each platform type is a file of its own)."""
    assert _filled_lengths("TYPE T_MaxString : STRING(80); END_TYPE\n", 100) == (80, 23)


def test_without_the_platform_the_names_are_unknown() -> None:
    with pytest.raises(StCompileError, match="unknown type 'T_MaxString'"):
        compile_text("FUNCTION_BLOCK FB_T\nVAR_OUTPUT r : T_MaxString; END_VAR\n"
                     "END_FUNCTION_BLOCK\n", platform=False)
