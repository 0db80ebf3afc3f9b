"""Tc2_Utilities' FB_FormatString and the F_DINT / F_STRING / F_LREAL / ... functions
that make its T_Arg arguments, in the ST platform library (Beckhoff Infosys,
Tc2_Utilities: FB_FormatString, "Format specification", "Format error codes")."""

from __future__ import annotations

import pytest

from runtime.function_block import CycleContext
from tests.st_helpers import library


def _format(fmt: str, args: str) -> tuple[str, int, bool]:
    """(sOut, nErrId, bError) of one call with ``sFormat := fmt`` and ``args``."""
    block = library(f"""
FUNCTION_BLOCK FB_T
VAR
    fmt : FB_FormatString;
    x : DINT := -42; u : UINT := 255; s : STRING := 'abc'; r : LREAL := 3.14159;
    b : BYTE := 65; big : LREAL := 1.0E308;
    out : T_MaxString; err : UDINT; failed : BOOL;
END_VAR
fmt(sFormat := '{fmt}'{', ' if args else ''}{args});
out := fmt.sOut; err := fmt.nErrId; failed := fmt.bError;
END_FUNCTION_BLOCK
""").block("FB_T")("t")
    block.call(CycleContext())
    d = block.__dict__
    return d["_v_OUT"], d["_v_ERR"], d["_v_FAILED"]


@pytest.mark.parametrize(("fmt", "args", "out"), [
    ("x=%d", "arg1 := F_DINT(x)", "x=-42"),
    ("%+5d|%-5d|%05d", "arg1 := F_DINT(x), arg2 := F_DINT(x), arg3 := F_DINT(x)",
     "  -42|-42  |-0042"),
    ("%s and %5s", "arg1 := F_STRING(s), arg2 := F_STRING(s)", "abc and   abc"),
    ("%.2f %e", "arg1 := F_LREAL(r), arg2 := F_LREAL(r)", "3.14 3.141590e+00"),
    ("%X %x %04X %o %b", "arg1 := F_UINT(u), arg2 := F_UINT(u), arg3 := F_UINT(u), "
     "arg4 := F_UINT(u), arg5 := F_UINT(u)", "FF ff 00FF 377 11111111"),
    ("%u %X", "arg1 := F_DINT(x), arg2 := F_DINT(x)", "4294967254 FFFFFFD6"),
    ("%c!", "arg1 := F_BYTE(b)", "A!"),
    ("100%% of %d", "arg1 := F_DINT(x)", "100% of -42"),
    ("%f", "arg1 := F_LREAL(big * 10.0)", "#INF"),
    ("no arguments", "", "no arguments"),
])
def test_format_specifications(fmt: str, args: str, out: str) -> None:
    assert _format(fmt, args) == (out, 0, False)


@pytest.mark.parametrize(("fmt", "args", "err"), [
    ("%d %s", "arg1 := F_DINT(x), arg2 := F_DINT(x)", 0x1002),
    ("%d %d", "arg1 := F_DINT(x)", 0x2002),  # no second argument
    ("%q", "arg1 := F_DINT(x)", 0x801),  # no such type
    ("%c", "arg1 := F_DINT(x)", 0x1001),  # %c takes BYTE or USINT
])
def test_format_errors(fmt: str, args: str, err: int) -> None:
    assert _format(fmt, args) == ("", err, True)
