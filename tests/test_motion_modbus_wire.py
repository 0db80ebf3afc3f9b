"""A PLCopen axis on a simulated Modbus CiA 402 drive (pymodbus on 127.0.0.1), on the
virtual clock: the same axis code as on CANopen, through the shared cia402 roles."""

from __future__ import annotations

from test_modbus_drive_wire import DT_S, Rig

from function_blocks.motion import MC_MoveAbsolute, MC_Power, MC_Reset
from runtime.drivers.cia402.roles import DriveVariables
from runtime.drivers.cia402.state import Cia402State
from runtime.function_block import CycleContext, FunctionBlock
from runtime.motion.axis import McAxis
from runtime.motion.axis_config import AxisConfig
from runtime.motion.error_ids import McErrorId
from runtime.motion.state_diagram import AxisState


def test_power_move_fault_and_reset_on_a_modbus_drive() -> None:
    rig = Rig()
    try:
        rig.driver.open()
        axis = McAxis("winch2", DriveVariables.resolve(rig.image, "drives", "winch2"),
                      AxisConfig(counts_per_unit=1000.0, velocity=100.0, acceleration=1000.0,
                                 deceleration=1000.0, jerk=20000.0,
                                 following_error_window=5.0))
        blocks: list[FunctionBlock] = []

        def add(cls: type[FunctionBlock], **inputs: object) -> FunctionBlock:
            block = cls(cls.__name__, {"Axis": "winch2"})
            block.bind_axis(axis)  # type: ignore[attr-defined]
            for key, value in inputs.items():
                setattr(block, key, value)
            blocks.append(block)
            return block

        def cycle(n: int = 1) -> None:
            for _ in range(n):
                now = rig.cycle * DT_S
                assert rig.driver.await_inputs(2.0)
                rig.sim.step(DT_S)
                rig.driver.read_inputs(now)
                axis.cycle(rig.cycle, DT_S)
                for block in blocks:
                    block.call(CycleContext(now, DT_S, rig.cycle))
                rig.driver.write_outputs(now)
                rig.cycle += 1

        def until(condition: object, limit: int = 300) -> None:
            for _ in range(limit):
                if condition():  # type: ignore[operator]
                    return
                cycle()
            raise AssertionError(f"not reached in {limit} cycles")

        power = add(MC_Power, Enable=True)
        until(lambda: axis.state is AxisState.STANDSTILL, limit=30)
        assert power.Status  # type: ignore[attr-defined]
        move = add(MC_MoveAbsolute, Execute=True, Position=42.5, Velocity=80.0)
        until(lambda: move.Done)  # type: ignore[attr-defined]
        cycle(3)
        assert rig.sim.model("winch2").position_actual_counts == 42500
        assert axis.error_id is McErrorId.NONE
        rig.sim.inject_fault("winch2", 0x2310)
        until(lambda: axis.state is AxisState.ERROR_STOP, limit=5)
        assert axis.error_id is McErrorId.DRIVE_FAULT
        cycle(10)
        reset = add(MC_Reset, Execute=True)
        until(lambda: reset.Done, limit=30)  # type: ignore[attr-defined]
        until(lambda: axis.state is AxisState.STANDSTILL, limit=30)
        assert rig.state("winch2") is Cia402State.OPERATION_ENABLED
    finally:
        rig.close()
