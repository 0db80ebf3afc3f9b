"""The motion blocks from Structured Text: ``Axis := winch1``, an ``AXIS_REF`` global
naming an axis of the project, through a user FB's ``VAR_IN_OUT Axis : AXIS_REF``."""

from __future__ import annotations

import pytest
from motion_rig import make_rig

from io_config.structured_text.errors import StCompileError
from io_config.structured_text.st_library import compile_text
from runtime.motion.error_ids import McErrorId

SOURCE = """
VAR_GLOBAL
    x : AXIS_REF := (AxisName := 'x');
    nowhere : AXIS_REF := (AxisName := 'y');
END_VAR

FUNCTION_BLOCK FB_GoTo
VAR_IN_OUT
    Axis : AXIS_REF;
END_VAR
VAR_INPUT
    target : LREAL;
END_VAR
VAR_OUTPUT
    done : BOOL;
    error_id : WORD;
END_VAR
VAR
    power : MC_Power;
    move : MC_MoveAbsolute;
END_VAR
power(Axis := Axis, Enable := TRUE);
move(Axis := Axis, Execute := power.Status, Position := target, Velocity := 20.0);
done := move.Done;
error_id := move.ErrorID;
END_FUNCTION_BLOCK

PROGRAM MAIN
VAR_OUTPUT
    done : BOOL;
    lost_error : WORD;
    status : BOOL;
END_VAR
VAR
    goto : FB_GoTo;
    lost : MC_MoveRelative;
    read : MC_ReadStatus;
END_VAR
goto(Axis := x, target := 12.5, done => done);
lost(Axis := nowhere, Execute := TRUE, Distance := 1.0, Velocity := 1.0);
lost_error := lost.ErrorID;
read(Axis := x, Enable := TRUE, Standstill => status);
END_PROGRAM
"""


def test_an_st_program_powers_and_moves_the_axis_its_axis_ref_names() -> None:
    library = compile_text(SOURCE, "motion.st")
    rig = make_rig()
    main = library.block("MAIN")("main")
    rig.blocks.append(main)
    rig.until(lambda: bool(main.__dict__["done"]), limit=300)
    assert rig.setpoints[-1] == 12500
    assert main.__dict__["status"] is True
    # An AXIS_REF naming no axis of the task: the block's error, not an exception.
    assert main.__dict__["lost_error"] == McErrorId.NO_AXIS


def test_axis_ref_is_checked_as_a_var_in_out() -> None:
    bad = SOURCE.replace("goto(Axis := x,", "goto(Axis := done,")
    with pytest.raises(StCompileError, match="VAR_IN_OUT Axis"):
        compile_text(bad, "motion.st")
