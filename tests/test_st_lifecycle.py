"""FB_init and FB_exit (Beckhoff Infosys, "FB_init, FB_reinit, FB_exit"): FB_init runs
once an instance has its initial values, before its first cycle, with bInitRetains
TRUE and bInCopyCode FALSE, the instances it holds first and, in a derived block, the
base's FB_init before its own; FB_exit runs before a cold start (reset), the block's
own before its base's; their signatures are checked."""

from __future__ import annotations

import pytest

from io_config.structured_text.errors import StCompileError
from runtime.function_block import CycleContext
from tests.st_helpers import library

BLOCKS = """\
VAR_GLOBAL g_exits : DINT; END_VAR
PROGRAM MAIN
VAR_OUTPUT seen : DINT; END_VAR
seen := g_exits;
END_PROGRAM
FUNCTION_BLOCK FB_Inner
VAR_OUTPUT ready : INT; END_VAR
END_FUNCTION_BLOCK
METHOD FB_init : BOOL
VAR_INPUT bInitRetains : BOOL; bInCopyCode : BOOL; END_VAR
ready := ready + 1;
END_METHOD

FUNCTION_BLOCK FB_Base
VAR_OUTPUT trace : DINT; retains, copy : BOOL; seen_inner : INT; END_VAR
VAR inner : FB_Inner; start : INT := 7; END_VAR
trace := trace * 10 + 9;
END_FUNCTION_BLOCK
METHOD FB_init : BOOL
VAR_INPUT bInitRetains : BOOL; bInCopyCode : BOOL; gain : INT := 2; END_VAR
trace := trace * 10 + start / 7 * gain;
retains := bInitRetains;
copy := bInCopyCode;
seen_inner := inner.ready;
END_METHOD
METHOD FB_exit : BOOL
VAR_INPUT bInCopyCode : BOOL; END_VAR
g_exits := g_exits * 10 + 1;
END_METHOD

FUNCTION_BLOCK FB_Derived EXTENDS FB_Base
END_FUNCTION_BLOCK
METHOD FB_init : BOOL
VAR_INPUT bInitRetains : BOOL; bInCopyCode : BOOL; gain : INT := 2; END_VAR
trace := trace * 10 + 3;
END_METHOD
METHOD FB_exit : BOOL
VAR_INPUT bInCopyCode : BOOL; END_VAR
g_exits := g_exits * 10 + 4;
END_METHOD
"""


def test_fb_init_runs_at_instantiation_inner_instances_and_bases_first() -> None:
    block = library(BLOCKS).block("FB_Derived")("d")
    d = block.__dict__
    # The base's FB_init (start is already 7: 7 / 7 * 2), then the derived one's.
    assert d["trace"] == 23
    assert (d["retains"], d["copy"], d["seen_inner"]) == (True, False, 1)
    block.call(CycleContext())
    assert d["trace"] == 23  # FB_init ran once; the derived body (empty) replaces the base's


def test_fb_exit_runs_before_a_cold_start_then_fb_init_again() -> None:
    lib = library(BLOCKS)
    block = lib.block("FB_Derived")("d")
    block.__dict__["trace"] = 5
    block.reset()
    main = lib.block("MAIN")("m")
    main.call(CycleContext())
    # FB_exit of the derived block (4), then the base's (1); then the initial values
    # and FB_init again.
    assert main.__dict__["seen"] == 41
    assert block.__dict__["trace"] == 23


def test_fb_init_and_fb_exit_must_have_twincat_s_signature() -> None:
    with pytest.raises(StCompileError) as info:
        library("""FUNCTION_BLOCK FB_A
END_FUNCTION_BLOCK
METHOD FB_init : BOOL
VAR_INPUT retain : BOOL; END_VAR
END_METHOD
METHOD FB_exit : BOOL
END_METHOD
""")
    assert info.value.issues == [
        "test.st:3:1: METHOD FB_init must start with VAR_INPUT bInitRetains : BOOL; "
        "bInCopyCode : BOOL; END_VAR (further inputs scalar, at their initial values; no "
        "VAR_IN_OUT)",
        "test.st:6:1: METHOD FB_exit must start with VAR_INPUT bInCopyCode : BOOL; END_VAR "
        "(further inputs scalar, at their initial values; no VAR_IN_OUT)"]
