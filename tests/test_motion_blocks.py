"""The PLCopen block rules on an ideal drive: Execute edges, outputs, aborts, ErrorIDs."""

from __future__ import annotations

from typing import Any

import pytest
from motion_rig import AxisRig, make_rig, powered_rig

from function_blocks.motion import (
    MOTION_BLOCKS,
    MC_Halt,
    MC_Home,
    MC_MoveAbsolute,
    MC_MoveRelative,
    MC_MoveVelocity,
    MC_Power,
    MC_ReadActualPosition,
    MC_ReadActualVelocity,
    MC_ReadAxisError,
    MC_ReadStatus,
    MC_Reset,
    MC_SetPosition,
    MC_Stop,
)
from function_blocks.motion.execute_block import ExecuteBlock, MotionBlock
from io_config.block_types import resolve_block_type
from runtime.errors import OutOfRangeError
from runtime.function_block import CycleContext
from runtime.motion.error_ids import McErrorId


def bound(rig: AxisRig, cls: type[Any], **inputs: Any) -> Any:
    block = cls(cls.__name__, {"Axis": "x"})
    block.bind_axis(rig.axis)
    for key, value in inputs.items():
        setattr(block, key, value)
    rig.blocks.append(block)
    return block


def ends(block: ExecuteBlock) -> list[str]:
    names = ["Busy", "Done", "Error"]
    if isinstance(block, MotionBlock):
        names.append("CommandAborted")
    return [n for n in names if getattr(block, n)]


class Watch:
    """Checks the exclusivity rule on every cycle of a rig."""

    def __init__(self, rig: AxisRig) -> None:
        self.rig = rig

    def cycle(self, n: int = 1) -> None:
        for _ in range(n):
            self.rig.cycle()
            for block in self.rig.blocks:
                if isinstance(block, ExecuteBlock):
                    assert len(ends(block)) <= 1, (block.name, ends(block))
                    assert (block.ErrorID != 0) == block.Error


def test_every_motion_block_resolves_by_its_plcopen_name() -> None:
    for name, cls in MOTION_BLOCKS.items():
        assert resolve_block_type(name) is cls
    assert len(MOTION_BLOCKS) == 16


def test_power_enables_and_reports_status() -> None:
    rig = make_rig()
    power = bound(rig, MC_Power, Enable=True)
    rig.cycle()
    assert power.Valid and not power.Status
    rig.cycle(2)
    assert power.Status and rig.axis.state.name == "STANDSTILL"
    power.Enable = False
    rig.cycle(2)
    assert not power.Status and rig.axis.state.name == "DISABLED"


def test_execute_latches_the_inputs_on_its_rising_edge() -> None:
    rig = powered_rig()
    move = bound(rig, MC_MoveAbsolute, Execute=True, Position=10.0, Velocity=50.0)
    watch = Watch(rig)
    watch.cycle()
    move.Position = 90.0  # ignored: not an edge
    watch.cycle(200)
    assert move.Done
    assert rig.setpoints[-1] == 10000


def test_done_is_held_while_execute_stays_true_then_reset() -> None:
    rig = powered_rig()
    move = bound(rig, MC_MoveRelative, Execute=True, Distance=1.0, Velocity=50.0)
    watch = Watch(rig)
    watch.cycle()
    assert move.Busy and move.Active and ends(move) == ["Busy"]
    while not move.Done:
        watch.cycle()
    watch.cycle(5)
    assert ends(move) == ["Done"] and not move.Active
    move.Execute = False
    watch.cycle()
    assert ends(move) == []


def test_done_lasts_one_cycle_when_execute_fell_before() -> None:
    rig = powered_rig()
    move = bound(rig, MC_MoveRelative, Execute=True, Distance=2.0, Velocity=50.0)
    watch = Watch(rig)
    watch.cycle()
    move.Execute = False
    seen = []
    for _ in range(100):
        watch.cycle()
        seen.append(tuple(ends(move)))
    assert seen.count(("Done",)) == 1
    k = seen.index(("Done",))
    assert set(seen[:k]) == {("Busy",)} and set(seen[k + 1:]) == {()}


def test_a_newer_move_aborts_the_running_one() -> None:
    rig = powered_rig()
    first = bound(rig, MC_MoveAbsolute, Execute=True, Position=100.0, Velocity=50.0)
    second = bound(rig, MC_MoveAbsolute, Position=-10.0, Velocity=50.0)
    watch = Watch(rig)
    watch.cycle(20)
    second.Execute = True
    watch.cycle()
    assert ends(second) == ["Busy"] and second.Active
    # The first block, called before the second, shows the abort at its next call.
    assert ends(first) == ["Busy"]
    watch.cycle()
    assert ends(first) == ["CommandAborted"] and not first.Active
    first.Execute = False
    watch.cycle()
    assert ends(first) == []
    while not second.Done:
        watch.cycle()
    assert rig.setpoints[-1] == -10000


def test_a_refused_command_is_an_error_of_its_block() -> None:
    rig = make_rig()  # Disabled
    move = bound(rig, MC_MoveAbsolute, Execute=True, Position=1.0, Velocity=1.0)
    Watch(rig).cycle()
    assert ends(move) == ["Error"]
    assert move.ErrorID == McErrorId.STATE_REFUSED == 0x4100
    move.Execute = False
    rig.cycle()
    assert ends(move) == [] and move.ErrorID == 0


def test_buffer_modes_other_than_aborting_are_refused() -> None:
    rig = powered_rig()
    move = bound(rig, MC_MoveAbsolute, Execute=True, Position=1.0, Velocity=1.0, BufferMode=1)
    rig.cycle()
    assert move.Error and move.ErrorID == McErrorId.BUFFER_MODE_UNSUPPORTED


def test_an_unbound_block_reports_no_axis() -> None:
    move = MC_MoveAbsolute("m", {"Axis": "nowhere"})
    move.Execute = True
    move.call(CycleContext())
    assert move.Error and move.ErrorID == McErrorId.NO_AXIS
    power = MC_Power("p", {"Axis": "nowhere"})
    power.call(CycleContext())
    assert power.Error and not power.Valid


def test_the_axis_parameter_cannot_change_while_running() -> None:
    move = MC_MoveAbsolute("m", {"Axis": "a"})
    with pytest.raises(OutOfRangeError, match="fixed"):
        move.validate_param("Axis", "b")
    assert move.validate_param("Axis", "a") == "a"


def test_velocity_then_stop_then_standstill() -> None:
    rig = powered_rig()
    run = bound(rig, MC_MoveVelocity, Execute=True, Velocity=30.0, Direction=1)
    stop = bound(rig, MC_Stop)
    status = bound(rig, MC_ReadStatus, Enable=True)
    watch = Watch(rig)
    while not run.InVelocity:
        watch.cycle()
    assert run.Busy and run.Active and status.ContinuousMotion
    stop.Execute = True
    watch.cycle()
    assert stop.Busy and status.Stopping
    watch.cycle()
    assert run.CommandAborted
    while not stop.Done:
        watch.cycle()
    watch.cycle(3)
    assert status.Stopping and stop.Done  # held while Execute stays TRUE
    run.Execute = False
    watch.cycle()
    run.Execute = True  # refused while the stop is held
    watch.cycle()
    assert run.Error and run.ErrorID == McErrorId.STATE_REFUSED
    stop.Execute = False
    watch.cycle()
    assert not stop.Done
    watch.cycle()  # the axis leaves Stopping in its next cycle
    assert status.Standstill


def test_halt_can_be_aborted_by_a_move() -> None:
    rig = powered_rig()
    run = bound(rig, MC_MoveVelocity, Execute=True, Velocity=30.0)
    halt = bound(rig, MC_Halt)
    move = bound(rig, MC_MoveAbsolute, Position=0.0, Velocity=30.0)
    watch = Watch(rig)
    watch.cycle(30)
    halt.Execute = True
    watch.cycle(2)
    assert run.CommandAborted and halt.Busy
    move.Execute = True
    watch.cycle(2)
    assert halt.CommandAborted and move.Busy
    while not move.Done:
        watch.cycle()
    assert rig.setpoints[-1] == 0


def test_drive_fault_then_reset_through_the_blocks() -> None:
    rig = make_rig()
    power = bound(rig, MC_Power, Enable=True)
    move = bound(rig, MC_MoveAbsolute, Position=50.0, Velocity=50.0)
    reset = bound(rig, MC_Reset)
    error = bound(rig, MC_ReadAxisError, Enable=True)
    status = bound(rig, MC_ReadStatus, Enable=True)
    watch = Watch(rig)
    watch.cycle(3)
    move.Execute = True
    watch.cycle(10)
    rig.drive.faulted = True
    watch.cycle()
    assert status.ErrorStop and move.Error and move.ErrorID == McErrorId.DRIVE_FAULT
    assert error.AxisErrorID == McErrorId.DRIVE_FAULT and not power.Status
    reset.Execute = True
    while not reset.Done:
        watch.cycle()
    assert not status.ErrorStop and error.AxisErrorID == 0
    watch.cycle(2)
    assert status.Standstill and power.Status


def test_set_position_home_and_the_read_blocks() -> None:
    rig = powered_rig(start_counts=2500)
    position = bound(rig, MC_ReadActualPosition, Enable=True)
    velocity = bound(rig, MC_ReadActualVelocity, Enable=True)
    setter = bound(rig, MC_SetPosition, Execute=True, Position=1.0, Relative=True)
    home = bound(rig, MC_Home)
    rig.cycle()
    assert setter.Done
    rig.cycle()
    assert position.Valid and position.Position == pytest.approx(3.5)
    home.Execute = True
    rig.cycle(2)
    assert home.Done and position.Position == pytest.approx(0.0)
    move = bound(rig, MC_MoveRelative, Execute=True, Distance=20.0, Velocity=40.0)
    rig.cycle(25)
    assert velocity.Velocity == pytest.approx(40.0, abs=0.5)
    position.Enable = False
    rig.cycle()
    assert not position.Valid and position.Position == 0.0
    assert move.Busy
