"""ACTIONs (TwinCAT 3): a body of its block's, on the block's variables, called as
``fb.A();`` from outside and ``A();`` inside the block, inherited by the blocks that
extend it; a .TcPOU's ``Action`` children."""

from __future__ import annotations

from pathlib import Path

import pytest

from io_config.structured_text.errors import StCompileError
from io_config.structured_text.st_library import load_library
from runtime.function_block import CycleContext
from tests.st_helpers import library

MOTOR = """\
FUNCTION_BLOCK FB_Motor
VAR_INPUT speed : INT; END_VAR
VAR_OUTPUT running : BOOL; starts : INT; END_VAR
IF speed > 0 THEN Start(); END_IF
END_FUNCTION_BLOCK
ACTION Start:
  IF NOT running THEN starts := starts + 1; END_IF
  running := TRUE;
END_ACTION
ACTION Stop:
  running := FALSE;
END_ACTION
FUNCTION_BLOCK FB_Pump EXTENDS FB_Motor
VAR_OUTPUT stops : INT; END_VAR
SUPER^();
IF speed < 0 THEN Stop(); stops := stops + 1; END_IF
END_FUNCTION_BLOCK
"""


def test_actions_run_on_their_block_s_variables() -> None:
    m = library(MOTOR + """
PROGRAM MAIN
VAR m : FB_Motor; p : FB_Pump; END_VAR
m(speed := 5);
m.Stop();
m(speed := 5);
m.Start();
p(speed := 1);
p(speed := -1);
p.Start();
END_PROGRAM
""").block("MAIN")("m")
    m.call(CycleContext())
    motor = m.__dict__["_v_M"].__dict__
    pump = m.__dict__["_v_P"].__dict__
    assert (motor["running"], motor["starts"]) == (True, 2)
    assert (pump["running"], pump["starts"], pump["stops"]) == (True, 2, 1)


def test_bad_actions_and_action_calls() -> None:
    with pytest.raises(StCompileError) as info:
        library("ACTION Lost:\nEND_ACTION\n" + MOTOR + """
ACTION Start:
END_ACTION
PROGRAM MAIN
VAR m : FB_Motor; END_VAR
m.Start(1);
m.Jump();
END_PROGRAM
""")
    assert info.value.issues == [
        "test.st:1:1: ACTION Lost: no FUNCTION_BLOCK before it to belong to (write it "
        "after its block, or ACTION Block.Name)",
        "test.st:25:9: too many arguments for Start (it takes 0)",
        "test.st:26:1: FB_Motor has no METHOD or ACTION 'Jump'"]


TCPOU = """<?xml version="1.0" encoding="utf-8"?>
<TcPlcObject Version="1.1.0.1" ProductVersion="3.1.4024.12">
  <POU Name="FB_Lamp" Id="{00000000-0000-0000-0000-000000000001}" SpecialFunc="None">
    <Declaration><![CDATA[FUNCTION_BLOCK FB_Lamp
VAR_OUTPUT
  on : BOOL;
  toggles : INT;
END_VAR]]></Declaration>
    <Implementation>
      <ST><![CDATA[]]></ST>
    </Implementation>
    <Action Name="Toggle" Id="{00000000-0000-0000-0000-000000000002}">
      <Implementation>
        <ST><![CDATA[on := NOT on;
toggles := toggles + 1;]]></ST>
      </Implementation>
    </Action>
  </POU>
</TcPlcObject>
"""


def test_the_actions_of_a_twincat_pou_file(tmp_path: Path) -> None:
    (tmp_path / "FB_Lamp.TcPOU").write_text(TCPOU, encoding="utf-8")
    (tmp_path / "main.st").write_text("PROGRAM MAIN\nVAR l : FB_Lamp; END_VAR\n"
                                      "l.Toggle();\nl.Toggle();\nl.Toggle();\nEND_PROGRAM\n",
                                      encoding="utf-8")
    m = load_library([tmp_path / "FB_Lamp.TcPOU", tmp_path / "main.st"]).block("MAIN")("m")
    m.call(CycleContext())
    lamp = m.__dict__["_v_L"].__dict__
    assert (lamp["on"], lamp["toggles"]) == (True, 3)


def test_a_comment_before_a_twincat_pou_s_keyword_does_not_choose_its_end(
        tmp_path: Path) -> None:
    text = TCPOU.replace("<![CDATA[FUNCTION_BLOCK FB_Lamp", "<![CDATA[(* This function "
                         "block switches a lamp *)\nFUNCTION_BLOCK FB_Lamp")
    (tmp_path / "FB_Lamp.TcPOU").write_text(text, encoding="utf-8")
    (tmp_path / "main.st").write_text("PROGRAM MAIN\nVAR l : FB_Lamp; END_VAR\n"
                                      "l.Toggle();\nEND_PROGRAM\n", encoding="utf-8")
    m = load_library([tmp_path / "FB_Lamp.TcPOU", tmp_path / "main.st"]).block("MAIN")("m")
    m.call(CycleContext())
    assert m.__dict__["_v_L"].__dict__["toggles"] == 1
