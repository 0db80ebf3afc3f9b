"""PLCopen axes in profile position and profile velocity on simulated Modbus CiA 402
drives (pymodbus on 127.0.0.1), on the virtual clock: the profile objects written in
every cycle's exchange (``profile_ready`` once the drive answered one that carried
them), the set-point handshake, target reached, halt; the same axis code as on
CANopen."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

from test_modbus_drive_wire import DT_S, Rig

from function_blocks.motion import (
    MC_Halt,
    MC_MoveAbsolute,
    MC_MoveVelocity,
    MC_Power,
)
from runtime.drivers.cia402.roles import DriveVariables
from runtime.faults import Fault, Severity
from runtime.function_block import CycleContext, FunctionBlock
from runtime.motion.axis import McAxis
from runtime.motion.axis_config import AxisConfig, OperatingMode
from runtime.motion.error_ids import McErrorId
from runtime.motion.state_diagram import AxisState
from tools.sim.drive_profiles import PP_MODE, PV_MODE

S = AxisState
CPU = 1000.0


@dataclass
class ModbusLine:
    rig: Rig
    axis: McAxis
    blocks: list[FunctionBlock] = field(default_factory=list)

    def add(self, cls: type[FunctionBlock], **inputs: object) -> FunctionBlock:
        block = cls(cls.__name__, {"Axis": "winch2"})
        block.bind_axis(self.axis)  # type: ignore[attr-defined]
        for key, value in inputs.items():
            setattr(block, key, value)
        self.blocks.append(block)
        return block

    def cycle(self, n: int = 1) -> None:
        rig = self.rig
        for _ in range(n):
            now = rig.cycle * DT_S
            assert rig.driver.await_inputs(2.0)
            rig.sim.step(DT_S)
            rig.driver.read_inputs(now)
            self.axis.cycle(rig.cycle, DT_S)
            for block in self.blocks:
                block.call(CycleContext(now, DT_S, rig.cycle))
            rig.driver.write_outputs(now)
            rig.cycle += 1

    def until(self, condition: Callable[[], object], limit: int = 400) -> None:
        for _ in range(limit):
            if condition():
                return
            self.cycle()
        raise AssertionError(f"not reached in {limit} cycles")

    def errors(self) -> list[str]:
        faults: list[Fault] = self.rig.faults
        return [f.code for f in faults if f.severity >= Severity.ERROR]


@contextmanager
def modbus_line(mode: OperatingMode) -> Iterator[ModbusLine]:
    rig = Rig(mode=mode.value)
    try:
        rig.driver.open()
        axis = McAxis("winch2", DriveVariables.resolve(rig.image, "drives", "winch2"),
                      AxisConfig(counts_per_unit=CPU, velocity=100.0, acceleration=1000.0,
                                 deceleration=1000.0, jerk=20000.0, mode=mode))
        ln = ModbusLine(rig, axis)
        ln.add(MC_Power, Enable=True)
        ln.until(lambda: axis.state is S.STANDSTILL, limit=30)
        yield ln
    finally:
        rig.close()


def test_profile_position_on_a_modbus_drive_lands_on_the_count_and_halts() -> None:
    with modbus_line(OperatingMode.PP) as ln:
        model = ln.rig.sim.model("winch2")
        assert model.mode_display == PP_MODE
        move = ln.add(MC_MoveAbsolute, Execute=True, Position=42.5, Velocity=80.0)
        ln.until(lambda: move.Done)  # type: ignore[attr-defined]
        assert model.position_actual_counts == 42500
        assert model.profile.profile_velocity_counts_s == 80_000.0
        assert ln.axis.state is S.STANDSTILL
        ln.add(MC_MoveAbsolute, Execute=True, Position=-30.0, Velocity=100.0)
        ln.cycle(20)
        halt = ln.add(MC_Halt, Execute=True)
        ln.until(lambda: halt.Done, limit=100)  # type: ignore[attr-defined]
        stood = model.position_actual_counts
        ln.cycle(20)
        assert model.position_actual_counts == stood and model.velocity_counts_s == 0.0
        assert ln.errors() == []


def test_profile_velocity_on_a_modbus_drive_reaches_its_velocity_and_halts() -> None:
    with modbus_line(OperatingMode.PV) as ln:
        model = ln.rig.sim.model("winch2")
        assert model.mode_display == PV_MODE
        run = ln.add(MC_MoveVelocity, Execute=True, Velocity=50.0)
        ln.until(lambda: run.InVelocity, limit=100)  # type: ignore[attr-defined]
        assert model.velocity_counts_s == 50_000.0
        halt = ln.add(MC_Halt, Execute=True)
        ln.until(lambda: halt.Done, limit=100)  # type: ignore[attr-defined]
        assert model.velocity_counts_s == 0.0 and ln.axis.state is S.STANDSTILL
        refused = ln.add(MC_MoveAbsolute, Execute=True, Position=1.0, Velocity=10.0)
        ln.cycle()
        assert refused.ErrorID == McErrorId.MODE_REFUSED  # type: ignore[attr-defined]
        assert ln.errors() == []
